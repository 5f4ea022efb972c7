"""Ozone: absorption only, from a tabulated cross-section.

The cross-section table (``data/ozone_cross_section.csv``, 360-830 nm every 10 nm, m²
per molecule) is the one of Bruneton's 2017 precomputed_atmospheric_scattering demo
(``atmosphere/demo/demo.cc``, ``kOzoneCrossSection``), itself binned from the IUP
Bremen reference spectra (Serdyuchenko et al. 2014, Gorshelev et al. 2014). It is
interpolated linearly; asking outside it is an error.
"""

from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from skyref.atmosphere.coefficients import TABLE_SLACK_NM
from skyref.errors import InputError, non_negative, positive

DOBSON_UNIT = 2.687e20
"""Molecules per m² in a column of one Dobson unit (the value of Bruneton's demo.cc)."""

#: The cross-section table (module docstring).
CROSS_SECTION_FILE = Path(__file__).parent / "data" / "ozone_cross_section.csv"


@cache
def _table() -> tuple[np.ndarray, np.ndarray]:
    """(wavelengths [nm], cross-sections [m²]) from the CSV, read-only.

    The file has '#' comment lines, a header ``wavelength_nm,cross_section_m2``, then one row
    per wavelength.
    """
    rows = [line for line in CROSS_SECTION_FILE.read_text().splitlines() if not line.startswith("#")]
    wavelengths, cross_sections = np.loadtxt(rows[1:], delimiter=",", unpack=True)
    wavelengths.flags.writeable = cross_sections.flags.writeable = False
    return wavelengths, cross_sections


def ozone_cross_section(wavelength_nm: np.ndarray) -> np.ndarray:
    """Ozone absorption cross-section σ_O3(λ), interpolated linearly in the table.

    Parameters
    ----------
    wavelength_nm : array_like
        Vacuum wavelengths λ (nm), any shape, inside the table's 360–830 nm.

    Returns
    -------
    numpy.ndarray
        σ_O3 (m² per molecule), the shape of ``wavelength_nm``.

    Raises
    ------
    InputError
        If a wavelength lies outside the table or is NaN.
    """
    wavelength_nm = np.asarray(wavelength_nm, dtype=float)
    wavelengths, cross_sections = _table()
    low, high = wavelengths[0], wavelengths[-1]
    outside = ~((wavelength_nm >= low - TABLE_SLACK_NM) & (wavelength_nm <= high + TABLE_SLACK_NM))  # also NaN
    if np.any(outside):
        raise InputError("wavelength", float(wavelength_nm[outside].flat[0]),
                         f"outside the ozone cross-section table [{low:g}, {high:g}] nm")
    return np.interp(wavelength_nm, wavelengths, cross_sections)


def peak_number_density(dobson: float, profile_thickness_m: float) -> float:
    """Peak number density N_max = dobson·DU / ∫ρ dh of an ozone column.

    The column of ``dobson`` Dobson units is spread over a profile ρ(h) ≤ 1 whose integral is
    ``profile_thickness_m`` (15 km for the 10-25-40 km tent; Bruneton's demo.cc,
    ``kMaxOzoneNumberDensity``); DU = ``DOBSON_UNIT``.

    Parameters
    ----------
    dobson : float
        Column amount (Dobson units), ≥ 0.
    profile_thickness_m : float
        ∫ρ dh of the density profile (m), > 0.

    Returns
    -------
    float
        N_max (m⁻³), the number density where ρ = 1.

    Raises
    ------
    InputError
        If ``dobson`` is negative or ``profile_thickness_m`` not positive.
    """
    return (non_negative("coefficient.dobson", dobson) * DOBSON_UNIT
            / positive("coefficient.profile_thickness_m", profile_thickness_m))


@dataclass(frozen=True)
class OzoneAbsorption:
    """Ozone absorption β_ab(λ) = σ_O3(λ)·N (m⁻¹) at unit density.

    N = ``number_density`` is the ozone number density (m⁻³) where the density profile is 1.
    """

    number_density: float

    def __post_init__(self):
        """Check that the number density is ≥ 0 (InputError)."""
        object.__setattr__(self, "number_density", non_negative("coefficient.number_density",
                                                                self.number_density))

    @classmethod
    def from_column(cls, dobson: float, profile_thickness_m: float) -> "OzoneAbsorption":
        """Ozone of a column of Dobson units over a profile of thickness ∫ρ dh.

        Parameters
        ----------
        dobson : float
            Column amount (Dobson units), ≥ 0.
        profile_thickness_m : float
            ∫ρ dh of the density profile (m), > 0.

        Returns
        -------
        OzoneAbsorption
            With N = ``peak_number_density(dobson, profile_thickness_m)``.
        """
        return cls(peak_number_density(dobson, profile_thickness_m))

    def __call__(self, wavelength: np.ndarray) -> np.ndarray:
        """β_ab(λ) = σ_O3(λ)·N, m⁻¹, the shape of ``wavelength`` (nm); InputError outside 360–830 nm."""
        return ozone_cross_section(wavelength) * self.number_density

    def to_dict(self) -> dict[str, Any]:
        """TOML table of the coefficient, ``{"type": ..., field: value, ...}``."""
        return {"type": "ozone", "number_density": self.number_density}
