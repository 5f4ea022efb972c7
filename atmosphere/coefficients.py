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


class Coefficient(Protocol):
    def __call__(self, wavelength: np.ndarray) -> np.ndarray: ...

    def to_dict(self) -> dict[str, Any]: ...


@dataclass(frozen=True)
class ConstantCoefficient:
    """β(λ) = value (m⁻¹), grey."""

    value: float

    def __post_init__(self):
        non_negative("coefficient.value", self.value)

    def __call__(self, wavelength: np.ndarray) -> np.ndarray:
        return np.full(np.shape(wavelength), float(self.value))

    def to_dict(self) -> dict[str, Any]:
        return {"type": "constant", "value": self.value}


@dataclass(frozen=True)
class PowerLawCoefficient:
    """β(λ) = value·(λ/wavelength)^(−exponent): Ångström's law for aerosols
    (exponent α ≈ 0–2) and the λ⁻⁴ law of Rayleigh scattering (exponent 4)."""

    value: float
    wavelength: float
    exponent: float

    def __post_init__(self):
        non_negative("coefficient.value", self.value)
        positive("coefficient.wavelength", self.wavelength)
        finite("coefficient.exponent", self.exponent)

    def __call__(self, wavelength: np.ndarray) -> np.ndarray:
        return self.value * (np.asarray(wavelength, dtype=float) / self.wavelength) ** (-self.exponent)

    def to_dict(self) -> dict[str, Any]:
        return {"type": "power_law", "value": self.value, "wavelength": self.wavelength,
                "exponent": self.exponent}


@dataclass(frozen=True)
class TabulatedCoefficient:
    """β(λ) linearly interpolated in a table (nm, m⁻¹); asking outside the table is an error."""

    wavelengths: tuple[float, ...]
    values: tuple[float, ...]

    def __post_init__(self):
        wavelengths, values = table("coefficient.wavelengths", self.wavelengths, "coefficient.values",
                                    self.values, minimum=1, x_check=positive)
        object.__setattr__(self, "wavelengths", wavelengths)
        object.__setattr__(self, "values", values)

    def __call__(self, wavelength: np.ndarray) -> np.ndarray:
        wavelength = np.asarray(wavelength, dtype=float)
        low, high = self.wavelengths[0], self.wavelengths[-1]
        outside = (wavelength < low - 1e-9) | (wavelength > high + 1e-9)
        if np.any(outside):
            raise InputError("wavelength", float(wavelength[outside].flat[0]),
                             f"outside the tabulated range [{low}, {high}] nm")
        return np.interp(wavelength, self.wavelengths, self.values)

    def to_dict(self) -> dict[str, Any]:
        return {"type": "tabulated", "wavelengths": list(self.wavelengths), "values": list(self.values)}
