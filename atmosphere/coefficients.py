"""Wavelength-dependent coefficients of a constituent at unit density.

A coefficient is a callable ``c(wavelength_nm) -> m⁻¹`` (vectorised over numpy
arrays) with a ``to_dict()`` for TOML. The simple shapes live here; the physical
ones (Rayleigh from the refractive index of air, aerosols from turbidity, ozone
from its cross-section) live in their own modules; the atmosphere loader builds any of them
from its TOML table (``skyref.atmosphere.atmosphere.coefficient_from_dict``).
"""

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from skyref.errors import InputError, finite, non_negative, positive, table

#: Slack (nm) at a table's ends: a wavelength computed to be an end (a band centre or edge) may
#: miss it by rounding, and must not be refused for it.
TABLE_SLACK_NM = 1e-9


class Coefficient(Protocol):
    """A wavelength-dependent coefficient β(λ) at unit density (the module docstring)."""

    def __call__(self, wavelength: np.ndarray) -> np.ndarray:
        """β(λ) at unit density, m⁻¹.

        Parameters
        ----------
        wavelength : numpy.ndarray
            Vacuum wavelengths λ (nm), any shape.

        Returns
        -------
        numpy.ndarray
            β(λ) (m⁻¹) at unit density, the shape of ``wavelength``.
        """
        ...

    def to_dict(self) -> dict[str, Any]:
        """TOML table of the coefficient, ``{"type": ..., field: value, ...}``."""
        ...


@dataclass(frozen=True)
class ConstantCoefficient:
    """β(λ) = value (m⁻¹), grey."""

    value: float

    def __post_init__(self):
        """Check that the value is ≥ 0 (InputError)."""
        non_negative("coefficient.value", self.value)

    def __call__(self, wavelength: np.ndarray) -> np.ndarray:
        """β(λ) = value, m⁻¹, the shape of ``wavelength`` (nm)."""
        return np.full(np.shape(wavelength), float(self.value))

    def to_dict(self) -> dict[str, Any]:
        """TOML table of the coefficient, ``{"type": ..., field: value, ...}``."""
        return {"type": "constant", "value": self.value}


@dataclass(frozen=True)
class PowerLawCoefficient:
    """Power law β(λ) = value·(λ/wavelength)^(−exponent).

    Ångström's law for aerosols (exponent α ≈ 0–2) and the λ⁻⁴ law of Rayleigh scattering
    (exponent 4); ``value`` in m⁻¹, ``wavelength`` (the reference λ) in nm, ``exponent``
    dimensionless.
    """

    value: float
    wavelength: float
    exponent: float

    def __post_init__(self):
        """Check the fields: value ≥ 0, wavelength > 0, exponent finite (InputError)."""
        non_negative("coefficient.value", self.value)
        positive("coefficient.wavelength", self.wavelength)
        finite("coefficient.exponent", self.exponent)

    def __call__(self, wavelength: np.ndarray) -> np.ndarray:
        """β(λ) = value·(λ/wavelength)^(−exponent), m⁻¹, the shape of ``wavelength`` (nm)."""
        return self.value * (np.asarray(wavelength, dtype=float) / self.wavelength) ** (-self.exponent)

    def to_dict(self) -> dict[str, Any]:
        """TOML table of the coefficient, ``{"type": ..., field: value, ...}``."""
        return {"type": "power_law", "value": self.value, "wavelength": self.wavelength,
                "exponent": self.exponent}


@dataclass(frozen=True)
class TabulatedCoefficient:
    """β(λ) linearly interpolated in a table of wavelengths (nm) and values (m⁻¹).

    Asking outside the table (beyond ``TABLE_SLACK_NM``) is an error.
    """

    wavelengths: tuple[float, ...]
    values: tuple[float, ...]

    def __post_init__(self):
        """Check the table and store it as float tuples.

        Wavelengths > 0 and strictly increasing, values ≥ 0, one per wavelength; InputError otherwise.
        """
        wavelengths, values = table("coefficient.wavelengths", self.wavelengths, "coefficient.values",
                                    self.values, minimum=1, x_check=positive)
        object.__setattr__(self, "wavelengths", wavelengths)
        object.__setattr__(self, "values", values)

    def __call__(self, wavelength: np.ndarray) -> np.ndarray:
        """β(λ) interpolated linearly in the table.

        Parameters
        ----------
        wavelength : numpy.ndarray
            Vacuum wavelengths λ (nm), any shape.

        Returns
        -------
        numpy.ndarray
            β(λ) (m⁻¹) at unit density, the shape of ``wavelength``.

        Raises
        ------
        InputError
            If a wavelength lies outside the table.
        """
        wavelength = np.asarray(wavelength, dtype=float)
        low, high = self.wavelengths[0], self.wavelengths[-1]
        outside = (wavelength < low - TABLE_SLACK_NM) | (wavelength > high + TABLE_SLACK_NM)
        if np.any(outside):
            raise InputError("wavelength", float(wavelength[outside].flat[0]),
                             f"outside the tabulated range [{low}, {high}] nm")
        return np.interp(wavelength, self.wavelengths, self.values)

    def to_dict(self) -> dict[str, Any]:
        """TOML table of the coefficient, ``{"type": ..., field: value, ...}``."""
        return {"type": "tabulated", "wavelengths": list(self.wavelengths), "values": list(self.values)}
