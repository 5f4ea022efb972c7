"""Rayleigh scattering of dry air, from its refractive index and King factor.

Follows Bodhaine, Wood, Dutton & Slusser 1999, "On Rayleigh Optical Depth
Calculations", J. Atmos. Oceanic Technol. 16, 1854-1861 (here "B99"): the
refractive index of standard air from Peck & Reeder 1972 with B99's CO2
correction, the King factor of Bates 1984 mixed over N2, O2, Ar and CO2, and the
cross-section of B99 Eq. (2).

Units: wavelengths in nm at the interface (µm or m inside a formula, as stated),
cross-sections in m² per molecule, number densities in m⁻³, coefficients in m⁻¹.
"""

from dataclasses import dataclass
from typing import Any

import numpy as np

from skyref.errors import InputError, in_range, positive

BOLTZMANN = 1.380649e-23
"""k_B, J/K (exact in the 2019 SI)."""

STANDARD_NUMBER_DENSITY = 2.546899e25
"""N_s, m⁻³: molecules of standard air at 288.15 K and 1013.25 hPa, the density the
refractive index of ``refractive_index_air`` refers to (B99, text below Eq. 2)."""

VALID_WAVELENGTHS_NM = (240.0, 1690.0)
"""Where Peck & Reeder's 1972 dispersion of air is a fit to measurements (240-1690 nm,
as documented by eradiate's ``air_refractive_index``); beyond it is extrapolation."""

DEPOLARISATION_WAVELENGTH_NM = 550.0
"""Wavelength at which ``RayleighAir.depolarisation`` is evaluated for the phase function.

The phase function takes one ρ for every wavelength; 550 nm is mid-visible and the green
channel of the ``rgb`` mode.
"""


def _wavelength_um(wavelength_nm: np.ndarray) -> np.ndarray:
    """λ in µm, after checking it lies where the dispersion formula holds."""
    wavelength_nm = np.asarray(wavelength_nm, dtype=float)
    low, high = VALID_WAVELENGTHS_NM
    bad = ~((wavelength_nm >= low) & (wavelength_nm <= high))  # also catches NaN
    if np.any(bad):
        raise InputError("wavelength", float(wavelength_nm[bad].flat[0]),
                         f"Rayleigh scattering of air is defined for [{low}, {high}] nm")
    return wavelength_nm * 1e-3


def _co2_fraction(co2_ppm: float) -> float:
    """CO2 in parts per volume."""
    return in_range("coefficient.co2_ppm", co2_ppm, 0.0, 1e6) * 1e-6


def refractive_index_air(wavelength_nm: np.ndarray, co2_ppm: float = 400.0) -> np.ndarray:
    """(n − 1) of dry standard air (288.15 K, 1013.25 hPa) with ``co2_ppm`` of CO2, dimensionless.

    10⁸(n₃₀₀ − 1) = 8060.51 + 2480990/(132.274 − λ⁻²) + 17455.7/(39.32957 − λ⁻²), λ in µm
    (Peck & Reeder 1972 as written in B99 Eq. 4, for 300 ppm CO2), scaled to other CO2
    amounts by (n_CO2 − 1)/(n₃₀₀ − 1) = 1 + 0.54([CO2] − 0.0003), [CO2] in parts per
    volume (B99 Eq. 19).

    Parameters
    ----------
    wavelength_nm : array_like
        Vacuum wavelengths λ (nm), in ``VALID_WAVELENGTHS_NM``, any shape.
    co2_ppm : float
        CO2 of the air (ppm by volume), in [0, 1e6].

    Returns
    -------
    numpy.ndarray
        n − 1, dimensionless, the shape of ``wavelength_nm``.

    Raises
    ------
    InputError
        If a wavelength lies outside ``VALID_WAVELENGTHS_NM`` or ``co2_ppm`` outside [0, 1e6].
    """
    inverse_square = _wavelength_um(wavelength_nm) ** -2
    n300 = 1e-8 * (8060.51 + 2480990.0 / (132.274 - inverse_square) + 17455.7 / (39.32957 - inverse_square))
    return n300 * (1.0 + 0.54 * (_co2_fraction(co2_ppm) - 0.0003))


def king_factor(wavelength_nm: np.ndarray, co2_ppm: float = 400.0) -> np.ndarray:
    """F_air(λ) = (6+3ρ)/(6−7ρ), the depolarisation correction of air, dimensionless.

    F(N2) = 1.034 + 3.17e-4 λ⁻², F(O2) = 1.096 + 1.385e-3 λ⁻² + 1.448e-4 λ⁻⁴ (λ in µm),
    F(Ar) = 1.00, F(CO2) = 1.15 (Bates 1984), averaged with the volume percentages
    78.084 N2, 20.946 O2, 0.934 Ar and C_CO2 (B99 Eqs. 23-24).

    Parameters
    ----------
    wavelength_nm : array_like
        Vacuum wavelengths λ (nm), in ``VALID_WAVELENGTHS_NM``, any shape.
    co2_ppm : float
        CO2 of the air (ppm by volume), in [0, 1e6].

    Returns
    -------
    numpy.ndarray
        F_air, dimensionless, the shape of ``wavelength_nm``.

    Raises
    ------
    InputError
        If a wavelength lies outside ``VALID_WAVELENGTHS_NM`` or ``co2_ppm`` outside [0, 1e6].
    """
    inverse_square = _wavelength_um(wavelength_nm) ** -2
    f_n2 = 1.034 + 3.17e-4 * inverse_square
    f_o2 = 1.096 + 1.385e-3 * inverse_square + 1.448e-4 * inverse_square**2
    co2 = 100.0 * _co2_fraction(co2_ppm)  # percent by volume
    return (78.084 * f_n2 + 20.946 * f_o2 + 0.934 * 1.00 + co2 * 1.15) / (78.084 + 20.946 + 0.934 + co2)


def depolarisation_ratio(wavelength_nm: np.ndarray, co2_ppm: float = 400.0) -> np.ndarray:
    """Depolarisation ratio ρ(λ) of air: F = (6+3ρ)/(6−7ρ) solved for ρ, ρ = 6(F − 1)/(3 + 7F).

    F is ``king_factor``.

    Parameters
    ----------
    wavelength_nm : array_like
        Vacuum wavelengths λ (nm), in ``VALID_WAVELENGTHS_NM``, any shape.
    co2_ppm : float
        CO2 of the air (ppm by volume), in [0, 1e6].

    Returns
    -------
    numpy.ndarray
        ρ, dimensionless, the shape of ``wavelength_nm``.

    Raises
    ------
    InputError
        If a wavelength lies outside ``VALID_WAVELENGTHS_NM`` or ``co2_ppm`` outside [0, 1e6].
    """
    f = king_factor(wavelength_nm, co2_ppm)
    return 6.0 * (f - 1.0) / (3.0 + 7.0 * f)


def rayleigh_cross_section(wavelength_nm: np.ndarray, co2_ppm: float = 400.0) -> np.ndarray:
    """σ(λ) = 24π³(n²−1)² / (λ⁴ N_s² (n²+2)²) · F_air(λ), m² per molecule (B99 Eq. 2).

    n is the refractive index at the density N_s it refers to; since (n²−1)/(n²+2) is
    proportional to density (Lorentz-Lorenz), σ is the same at every pressure and
    temperature. With n²+2 ≈ 3 this is σ = 8π³(n²−1)²/(3N_s²λ⁴)·(6+3ρ)/(6−7ρ), so
    β = σN is the textbook β = 8π³(n²−1)²/(3Nλ⁴)·(6+3ρ)/(6−7ρ) at N = N_s.

    Parameters
    ----------
    wavelength_nm : array_like
        Vacuum wavelengths λ (nm), in ``VALID_WAVELENGTHS_NM``, any shape.
    co2_ppm : float
        CO2 of the air (ppm by volume), in [0, 1e6].

    Returns
    -------
    numpy.ndarray
        σ (m² per molecule), the shape of ``wavelength_nm``.

    Raises
    ------
    InputError
        If a wavelength lies outside ``VALID_WAVELENGTHS_NM`` or ``co2_ppm`` outside [0, 1e6].
    """
    n_squared = (1.0 + refractive_index_air(wavelength_nm, co2_ppm)) ** 2
    wavelength_m = np.asarray(wavelength_nm, dtype=float) * 1e-9
    return (24.0 * np.pi**3 * (n_squared - 1.0) ** 2
            / (wavelength_m**4 * STANDARD_NUMBER_DENSITY**2 * (n_squared + 2.0) ** 2)
            * king_factor(wavelength_nm, co2_ppm))


def number_density(pressure_pa: float, temperature_k: float) -> float:
    """Number density N = p/(k_B T) of an ideal gas.

    Parameters
    ----------
    pressure_pa : float
        Pressure p (Pa), > 0.
    temperature_k : float
        Temperature T (K), > 0.

    Returns
    -------
    float
        N (molecules per m³).

    Raises
    ------
    InputError
        If the pressure or the temperature is not positive.
    """
    pressure = positive("coefficient.pressure", pressure_pa)
    return pressure / (BOLTZMANN * positive("coefficient.temperature", temperature_k))


@dataclass(frozen=True)
class RayleighAir:
    """Rayleigh scattering coefficient β(λ) = σ(λ)·N(p, T) (m⁻¹) of dry air.

    At pressure ``pressure`` (Pa), temperature ``temperature`` (K) and ``co2_ppm`` of CO2
    (ppm by volume). The defaults give the sea-level coefficient of the standard atmosphere
    (101325 Pa, 288.15 K).
    """

    pressure: float = 101325.0
    temperature: float = 288.15
    co2_ppm: float = 400.0

    def __post_init__(self):
        """Check that p, T > 0 and CO2 in [0, 1e6] ppm (InputError)."""
        object.__setattr__(self, "pressure", positive("coefficient.pressure", self.pressure))
        object.__setattr__(self, "temperature", positive("coefficient.temperature", self.temperature))
        object.__setattr__(self, "co2_ppm", in_range("coefficient.co2_ppm", self.co2_ppm, 0.0, 1e6))

    def __call__(self, wavelength: np.ndarray) -> np.ndarray:
        """β(λ) = σ(λ)·N (m⁻¹), the shape of ``wavelength`` (nm, in ``VALID_WAVELENGTHS_NM``, else InputError)."""
        return rayleigh_cross_section(wavelength, self.co2_ppm) * number_density(self.pressure, self.temperature)

    @property
    def depolarisation(self) -> float:
        """ρ at 550 nm, for the Rayleigh phase function with depolarisation (``phase.RayleighPhase``)."""
        return float(depolarisation_ratio(DEPOLARISATION_WAVELENGTH_NM, self.co2_ppm))

    def to_dict(self) -> dict[str, Any]:
        """TOML table of the coefficient, ``{"type": "rayleigh_air", field: value, ...}``."""
        return {"type": "rayleigh_air", "pressure": self.pressure, "temperature": self.temperature,
                "co2_ppm": self.co2_ppm}
