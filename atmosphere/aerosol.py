"""Aerosol (Mie) scattering coefficients: from turbidity (Preetham 1999) or Ångström's law.

Both give β(λ) at unit density, i.e. at the ground (h = 0), in m⁻¹. The vertical
profile is the constituent's density, chosen by the preset: an exponential with the
aerosol scale height, 1.2 km (Hoffman & Preetham 2002). With that scale height
the turbidity aerosol reproduces Preetham's definition of turbidity,
T = (τ_m + τ_h)/τ_m (molecular and haze optical thickness), to within 4 % at 550 nm.
"""

from dataclasses import dataclass
from typing import Any

import numpy as np

from skyref.atmosphere.coefficients import PowerLawCoefficient
from skyref.errors import InputError, finite, non_negative, positive

JUNGE_EXPONENT = 4.0
"""v, the exponent of the Junge size distribution that Preetham, Shirley & Smits 1999
(Appendix A.3) use for haze."""

K_WAVELENGTHS_NM = (450.0, 550.0, 680.0)
"""Wavelengths (nm) of the ``K_VALUES`` nodes."""
K_VALUES = (0.666, 0.678, 0.686)
"""K(λ) for v = 4, the wavelength-dependent factor of Preetham et al. 1999 (Appendix A.3),
at the three primaries where reimplementations quote it (e.g. the three.js Sky shader
lineage of Preetham's model: K = (0.686, 0.678, 0.666) at 680, 550, 450 nm). Preetham's
own code reads a 300-800 nm curve (K.spectrum) that is not published; between these
points K is interpolated linearly and beyond them held constant (it varies by < 3 %)."""


def concentration_factor(turbidity: float) -> float:
    """Concentration factor c(T) = (0.6544 T − 0.6510)·10⁻¹⁶ of haze (Preetham et al. 1999 Appendix A.3).

    Its unit is cm^(v−3) (cm for v = 4): the unit that Preetham's reference implementation
    (B. Smits, RiAtmConstants.C, "unit correction for c") converts to SI with the factor 0.01^(v−3).

    Parameters
    ----------
    turbidity : float
        Preetham's turbidity T, dimensionless, ≥ 1.

    Returns
    -------
    float
        c(T), cm^(v−3).

    Raises
    ------
    InputError
        If T is not finite or T < 1.
    """
    return (0.6544 * _turbidity(turbidity) - 0.6510) * 1e-16


def mie_k_factor(wavelength_nm: np.ndarray) -> np.ndarray:
    """Wavelength-dependent factor K(λ) of Preetham's haze scattering (see ``K_VALUES``).

    Parameters
    ----------
    wavelength_nm : array_like
        Vacuum wavelengths λ (nm), finite and > 0, any shape.

    Returns
    -------
    numpy.ndarray
        K(λ), dimensionless, the shape of ``wavelength_nm``.

    Raises
    ------
    InputError
        If a wavelength is not finite or not > 0.
    """
    return np.interp(_wavelength_nm(wavelength_nm), K_WAVELENGTHS_NM, K_VALUES)


def turbidity_scattering(wavelength_nm: np.ndarray, turbidity: float) -> np.ndarray:
    """Haze scattering coefficient β_M(λ) at the ground for Preetham's turbidity.

    β_M(λ) = 0.434 c π (2π/λ)^(v−2) K(λ), λ in m (Preetham et al. 1999 Appendix A.3), with
    c = ``concentration_factor(T)`` converted from cm^(v−3) to m^(v−3) by 0.01^(v−3) and
    v = ``JUNGE_EXPONENT``.

    Parameters
    ----------
    wavelength_nm : array_like
        Vacuum wavelengths λ (nm), finite and > 0, any shape.
    turbidity : float
        Preetham's turbidity T, dimensionless, ≥ 1.

    Returns
    -------
    numpy.ndarray
        β_M (m⁻¹) at the ground, the shape of ``wavelength_nm``.

    Raises
    ------
    InputError
        If a wavelength is not finite and > 0, or T < 1.
    """
    wavelength_m = _wavelength_nm(wavelength_nm) * 1e-9
    concentration_si = concentration_factor(turbidity) * 0.01 ** (JUNGE_EXPONENT - 3.0)
    return (0.434 * concentration_si * np.pi * (2.0 * np.pi / wavelength_m) ** (JUNGE_EXPONENT - 2.0)
            * mie_k_factor(wavelength_nm))


def _turbidity(turbidity: float) -> float:
    """The turbidity as a float after checking it is finite and ≥ 1 (InputError)."""
    t = finite("coefficient.turbidity", turbidity)
    if t < 1.0:
        raise InputError("coefficient.turbidity", turbidity, "must be >= 1 (T = 1 is air without haze)")
    return t


def _wavelength_nm(wavelength_nm: np.ndarray) -> np.ndarray:
    """The wavelengths (nm) as a float array after checking they are finite and > 0 (InputError)."""
    wavelength_nm = np.asarray(wavelength_nm, dtype=float)
    bad = ~(np.isfinite(wavelength_nm) & (wavelength_nm > 0))
    if np.any(bad):
        raise InputError("wavelength", float(wavelength_nm[bad].flat[0]), "must be finite and > 0 nm")
    return wavelength_nm


@dataclass(frozen=True)
class TurbidityAerosol:
    """β_M(λ) of haze at the ground for Preetham's turbidity T ≥ 1 (m⁻¹), see ``turbidity_scattering``."""

    turbidity: float

    def __post_init__(self):
        """Check that T is finite and ≥ 1 (InputError)."""
        object.__setattr__(self, "turbidity", _turbidity(self.turbidity))

    def __call__(self, wavelength: np.ndarray) -> np.ndarray:
        """β_M(λ) (m⁻¹) at the ground, the shape of ``wavelength`` (nm); see ``turbidity_scattering``."""
        return turbidity_scattering(wavelength, self.turbidity)

    def to_dict(self) -> dict[str, Any]:
        """TOML table of the coefficient, ``{"type": ..., field: value, ...}``."""
        return {"type": "turbidity", "turbidity": self.turbidity}


def angstrom_coefficient(tau_ref: float, alpha: float, wavelength_ref_nm: float = 1000.0,
                         scale_height_m: float = 1200.0) -> PowerLawCoefficient:
    """Aerosol coefficient β(λ) = (τ_ref/H)·(λ/λ_ref)^(−α) at the ground, from Ångström's law.

    For an exponential layer of scale height H = ``scale_height_m`` whose optical depth follows
    Ångström's turbidity law τ(λ) = τ_ref·(λ/λ_ref)^(−α) (Ångström 1929; with λ_ref = 1 µm,
    τ_ref is his β). The column of an exponential layer is ∫β0 e^(−h/H) dh = β0·H, hence
    β0 = τ_ref/H.

    Parameters
    ----------
    tau_ref : float
        Vertical optical depth τ_ref at λ_ref, dimensionless, ≥ 0.
    alpha : float
        Ångström exponent α, dimensionless, finite.
    wavelength_ref_nm : float
        Reference wavelength λ_ref (nm), > 0.
    scale_height_m : float
        Scale height H of the layer's exponential profile (m), > 0.

    Returns
    -------
    PowerLawCoefficient
        β(λ) (m⁻¹) at the ground, value τ_ref/H at λ_ref, exponent α.

    Raises
    ------
    InputError
        If a parameter is out of its range.
    """
    scale_height = positive("coefficient.scale_height", scale_height_m)
    return PowerLawCoefficient(value=non_negative("coefficient.tau_ref", tau_ref) / scale_height,
                               wavelength=positive("coefficient.wavelength_ref", wavelength_ref_nm),
                               exponent=finite("coefficient.alpha", alpha))
