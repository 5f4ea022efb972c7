"""Check: the Rayleigh optics of the ``earth-physical`` preset against Bodhaine et al. 1999.

Published values: B. A. Bodhaine, N. B. Wood, E. G. Dutton, J. R. Slusser, "On Rayleigh
Optical Depth Calculations", J. Atmos. Oceanic Technol. 16, 1854–1861 (1999), for dry air
with 360 ppm CO2, 1013.25 hPa at sea level and 45° latitude:

- ``TABLE_3_OPTICAL_DEPTH``: the Rayleigh optical depths τ_R of their Table 3 at 350–850 nm
  (as quoted in public sources; they agree with the paper's own fit, Eq. (30),
  τ = 0.0021520·(1.0455996 − 341.29061λ⁻² − 0.90230850λ²)/(1 + 0.0027059889λ⁻² − 85.968563λ²),
  λ in µm, to ≤ 1.5e-4, i.e. to their five printed digits).
- Cross-sections σ from their Eq. (29), the same rational function in units of 10⁻²⁸ cm²: the
  authors' fit to the cross-sections of their Table 3 (whose σ column was not available here).

Compared: σ(λ) = β_R(λ)/N(p, T) of the preset's ``rayleigh`` constituent (``rayleigh_air``, at
its own 400 ppm CO2: +5e-5 on σ against 360 ppm, B99 Eqs. 19 and 23), and its vertical
optical depth from the ground (sea level) to the top, τ = ∫ β_R ρ dh by
``skyref.atmosphere.optical_depth``. The figure is the largest relative difference of either
at the 11 wavelengths; the tolerance 1 %.

The optical depth also depends on the preset's column: N_s·H·(1 − e^(−top/H)) for its
exponential profile, against Bodhaine's P·A/(m_a g) = τ/σ ≈ 2.15e29 m⁻²; ``details`` gives both
and the scale height that would match.
"""

from dataclasses import replace

import numpy as np

from skyref.atmosphere import Atmosphere, load_atmosphere, optical_depth
from skyref.atmosphere.rayleigh import number_density
from skyref.validate.checks.result import CheckResult

NAME = "rayleigh-bodhaine"
PRESET = "earth-physical"
TOLERANCE = 0.01
TABLE_3_WAVELENGTH_NM = np.arange(350.0, 851.0, 50.0)
TABLE_3_OPTICAL_DEPTH = np.array([0.63031, 0.36022, 0.22111, 0.14336, 0.09707, 0.06809, 0.04919, 0.03642,
                                  0.02755, 0.02123, 0.01662])


def bodhaine_cross_section(wavelength_nm: np.ndarray) -> np.ndarray:
    """Rayleigh cross-section σ(λ) of dry air with 360 ppm CO2.

    Bodhaine et al. 1999 Eq. (29), σ = 1e-28 cm² ·(1.0455996 − 341.29061λ⁻² − 0.90230850λ²)/(1 +
    0.0027059889λ⁻² − 85.968563λ²), λ in µm.

    Parameters
    ----------
    wavelength_nm : array_like
        Wavelengths λ (nm).

    Returns
    -------
    numpy.ndarray
        σ (m² per molecule), the shape of ``wavelength_nm``.
    """
    lam = np.asarray(wavelength_nm, dtype=float) * 1e-3
    fit = (1.0455996 - 341.29061 * lam**-2 - 0.90230850 * lam**2) / (1.0 + 0.0027059889 * lam**-2 - 85.968563 * lam**2)
    return 1e-28 * 1e-4 * fit


def comparison(atmosphere: Atmosphere) -> tuple[float, dict]:
    """Rayleigh cross-sections and optical depths of an atmosphere against Bodhaine's values.

    Parameters
    ----------
    atmosphere : Atmosphere
        An atmosphere whose ``rayleigh`` constituent has a ``rayleigh_air`` coefficient.

    Returns
    -------
    tuple of (float, dict)
        The largest |relative error| of σ and τ (dimensionless) at the Table 3 wavelengths, and the
        per-wavelength details (σ in m², τ, the columns in m⁻², the matching scale height in m).
    """
    rayleigh = atmosphere.constituent("rayleigh")
    air = rayleigh.scattering
    wavelength = TABLE_3_WAVELENGTH_NM
    density = number_density(air.pressure, air.temperature)
    sigma = air(wavelength) / density
    tau = optical_depth(replace(atmosphere, constituents=(rayleigh,)), wavelength, 0.0, 1.0, atmosphere.thickness)
    sigma_error = sigma / bodhaine_cross_section(wavelength) - 1
    tau_error = tau / TABLE_3_OPTICAL_DEPTH - 1
    bodhaine_column = float(np.mean(TABLE_3_OPTICAL_DEPTH / bodhaine_cross_section(wavelength)))
    details = {"wavelength_nm": wavelength.tolist(), "cross_section_m2": sigma.tolist(),
               "cross_section_relative_error": sigma_error.tolist(),
               "optical_depth": tau.tolist(), "table_3_optical_depth": TABLE_3_OPTICAL_DEPTH.tolist(),
               "optical_depth_relative_error": tau_error.tolist(),
               "preset_column_m2": float(np.mean(tau / sigma)), "bodhaine_column_m2": bodhaine_column,
               "matching_scale_height_m": bodhaine_column / density}
    return float(np.max(np.abs(np.concatenate([sigma_error, tau_error])))), details


def check(variant: str) -> CheckResult:
    """Check record of the Rayleigh optics, the same in both variants (it takes milliseconds).

    Parameters
    ----------
    variant : str
        "quick" or "full" (ignored).

    Returns
    -------
    CheckResult
        The largest |relative error| of σ and τ against the tolerance :data:`TOLERANCE`.
    """
    figure, details = comparison(load_atmosphere(PRESET))
    return CheckResult(NAME, f"{PRESET} Rayleigh cross-sections and sea-level optical depths vs Bodhaine et al. "
                             "1999 (Eq. 29, Table 3) at 11 wavelengths 350-850 nm",
                       "max |relative error|", figure, TOLERANCE, details=details)
