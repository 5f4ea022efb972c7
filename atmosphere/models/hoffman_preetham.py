"""Hoffman & Preetham 2002: constant-density aerial perspective and sky, the seed's lecture model.

N. Hoffman, A. J. Preetham, "Rendering Outdoor Light Scattering in Real Time",
ATI Technologies / Game Developers Conference 2002 (also the SIGGRAPH 2002/2003
course notes of the same title). The radiance of a surface at distance s is

    L(s, θ) = L0·F_ex(s) + L_in(s, θ),
    F_ex(s) = exp(−(βR + βM)·s),
    L_in(s, θ) = (βR(θ) + βM(θ)) / (βR + βM) · E_sun · (1 − F_ex(s)),

the closed form of the single-scattering integral (seed Eq. 14–16) for a medium of
constant density along the view ray, lit by a sun that is not attenuated further
inside it. Here:

- the coefficients are those of the Case's atmosphere at the observer's altitude:
  βR = Σ βsc of the constituents with a Rayleigh phase, βM = Σ βsc of the other
  scattering constituents (Henyey–Greenstein, Cornette–Shanks, tabulated, isotropic),
  and the angular forms βR(θ) = Σ βsc,c·Φ_c(μ) (m⁻¹ sr⁻¹, seed Eq. 17, 18) over the
  same constituents;
- absorption (ozone, absorbing aerosol) is included in the extinction:
  βex = βR + βM + βab (seed Eq. 9), in F_ex and in the denominator of L_in, so
  L_in → (βR(θ)+βM(θ))/βex·E_sun, the single-scattering albedo times the phase, as
  s → ∞. (1 − F_ex)/βex is evaluated as −expm1(−βex s)/βex, which tends to s as
  βex → 0, so an empty atmosphere gives exactly zero in-scattering;
- E_sun is the solar irradiance at the observer: ``optical_depth.sun_transmittance``
  of the real atmosphere at the observer's altitude (per wavelength) times unit
  top-of-atmosphere irradiance; ``mode_radiance`` then gives the mode's units;
- μ = cos θ = sun_direction·view: the sunlight travels along −sun, the light
  reaching the eye along −view, and phase.py's convention takes their dot product.

Choices this implementation makes (the lecture leaves them open):

- Sky (``sky_radiance``): s is the distance along the view to the top of the
  atmosphere (``optical_depth.view_distance``), or ``sky_distance_cap`` (m) if that is
  smaller. The default (no cap) has no free parameter and makes the sky exactly the
  aerial perspective of a black surface at the end of the atmosphere; the
  constant-density assumption then over-estimates the optical depth (60 km of
  sea-level air at the zenith instead of the ≈ 8 km scale height) and the sky is too
  bright overhead: that error is what the suite should measure. A cap reproduces a
  demo's sky dome of fixed radius (e.g. the Rayleigh scale height, 8000 m).
- Directions below the horizon (for ``sky_radiance``): the view ray ends on the
  ground, and the model returns the in-scattering over that distance with a black
  ground (the model knows no albedo); this is ``aerial_perspective`` for a surface of
  radiance 0 at the ground distance. NaN directions give NaN.
- Sun below the horizon (elevation < 0): ``NotCovered`` (no Earth shadow, no
  twilight).
- ``sun_transmittance`` returns the real transmittance, the model's input, not a
  constant-density estimate; SUN is therefore not among its capabilities (scoring
  it would compare the reference with itself).
- Spectral mode: in-scattering is computed per wavelength and reduced with
  ``mode_radiance``. The transmittance is reduced as a ratio of Rec.709 values,
  rgb(E_TOA·F_ex)/rgb(E_TOA): the top-of-atmosphere sun's colour through the segment
  (``base.aerial_in_mode``; exact per wavelength in rgb mode).
"""

from dataclasses import dataclass
from typing import Any

import numpy as np

from skyref.atmosphere.models.base import (AERIAL, SKY, aerial_in_mode, mode_radiance, require, unit_directions,
                                          valid_directions)
from skyref.atmosphere.models.common import checked_distances
from skyref.atmosphere.optical_depth import sun_transmittance as _real_sun_transmittance
from skyref.atmosphere.optical_depth import view_distance
from skyref.atmosphere.phase import RayleighPhase
from skyref.errors import positive

NAME = "hoffman-preetham-2002"


# --- helpers (also used by fog.py) -------------------------------------------------------------

def sky_distance(case: Any, directions: np.ndarray, cap: float | None = None) -> np.ndarray:
    """Distance (m) along unit ``directions`` (..., 3) from the observer to the top of the
    atmosphere, or to the ground for rays that hit it (``optical_depth.view_distance``),
    limited to ``cap`` (m) if given; NaN for NaN directions, inf for a ray from space that
    misses the atmosphere."""
    ok = valid_directions(directions)
    mu = np.clip(np.where(ok, directions[..., 2], 0.0), -1.0, 1.0)
    d = view_distance(case.atmosphere, case.observer_altitude, mu)
    if cap is not None:
        d = np.minimum(d, cap)
    return np.where(ok, d, np.nan)


def optical_path_factor(beta_ex: np.ndarray, s: np.ndarray) -> np.ndarray:
    """(1 − exp(−βex·s))/βex (m), written −expm1(−βex s)/βex and s where βex = 0; → 1/βex as s → ∞."""
    beta_ex, s = np.broadcast_arrays(np.asarray(beta_ex, float), np.asarray(s, float))
    positive_beta = beta_ex > 0
    safe = np.where(positive_beta, beta_ex, 1.0)
    with np.errstate(invalid="ignore", over="ignore"):
        return np.where(positive_beta, -np.expm1(-safe * s) / safe, s)


@dataclass(frozen=True)
class ObserverCoefficients:
    """The atmosphere's coefficients at the observer's altitude (m⁻¹), at ``wavelengths`` (nm).

    ``scatterers`` pairs each scattering constituent's βsc (nλ,) with its phase function;
    ``rayleigh``/``mie`` are the sums over the Rayleigh-phase and the other scatterers,
    ``absorption`` the total βab."""

    wavelengths: np.ndarray
    rayleigh: np.ndarray
    mie: np.ndarray
    absorption: np.ndarray
    scatterers: tuple[tuple[np.ndarray, Any], ...]

    @property
    def scattering(self) -> np.ndarray:
        """βsc = βR + βM (nλ,), m⁻¹."""
        return self.rayleigh + self.mie

    @property
    def extinction(self) -> np.ndarray:
        """βex = βR + βM + βab (nλ,), m⁻¹ (seed Eq. 9)."""
        return self.rayleigh + self.mie + self.absorption

    def angular_scattering(self, mu: np.ndarray) -> np.ndarray:
        """βR(θ) + βM(θ) = Σ βsc,c·Φ_c(μ) (..., nλ), m⁻¹ sr⁻¹, μ = cos θ (phase.py convention)."""
        mu = np.asarray(mu, dtype=float)
        total = np.zeros(mu.shape + self.wavelengths.shape)
        for beta, phase in self.scatterers:
            total = total + np.asarray(phase(mu))[..., None] * beta
        return total


def observer_coefficients(atmosphere: Any, altitude: float, wavelengths: np.ndarray) -> ObserverCoefficients:
    """``ObserverCoefficients`` of ``atmosphere`` at ``altitude`` (m) and ``wavelengths`` (nm)."""
    wavelengths = np.atleast_1d(np.asarray(wavelengths, dtype=float))
    rayleigh, mie = np.zeros(wavelengths.shape), np.zeros(wavelengths.shape)
    absorption = np.zeros(wavelengths.shape)
    scatterers = []
    for constituent in atmosphere.constituents:
        absorption = absorption + constituent.absorption_coefficient(altitude, wavelengths)
        if constituent.phase is None:
            continue
        beta = constituent.scattering_coefficient(altitude, wavelengths)
        scatterers.append((beta, constituent.phase))
        if isinstance(constituent.phase, RayleighPhase):
            rayleigh = rayleigh + beta
        else:
            mie = mie + beta
    return ObserverCoefficients(wavelengths, rayleigh, mie, absorption, tuple(scatterers))


def sun_irradiance_at_observer(case: Any) -> np.ndarray:
    """E_sun/E_TOA (nλ,): the real atmosphere's transmittance of direct sunlight to the observer."""
    return _real_sun_transmittance(case.atmosphere, case.wavelengths, case.observer_altitude,
                                   np.clip(np.sin(case.sun_elevation), -1.0, 1.0))


# --- the model ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class HoffmanPreetham:
    """Hoffman & Preetham 2002 (see the module docstring). ``sky_distance_cap`` (m, optional)
    limits the path length used for the sky; None uses the distance to the top of the
    atmosphere (or to the ground below the horizon)."""

    sky_distance_cap: float | None = None

    name = NAME
    description = (
        "Hoffman & Preetham 2002 (\"Rendering Outdoor Light Scattering in Real Time\", ATI/GDC 2002, "
        "the seed's lecture model): the atmosphere's Rayleigh and Mie coefficients at the observer's "
        "altitude held constant along the view, F_ex = exp(-(bR+bM+bab)s), L_in = (bR(t)+bM(t))/"
        "(bR+bM+bab)*E_sun*(1-F_ex) with the sun attenuated to the observer by the real atmosphere; "
        "single scattering, no Earth shadow; the sky uses s = the distance to the top of the "
        "atmosphere (optionally capped), the ground below the horizon is black.")
    capabilities = frozenset({SKY, AERIAL})

    def __post_init__(self):
        if self.sky_distance_cap is not None:
            object.__setattr__(self, "sky_distance_cap", positive("sky_distance_cap", self.sky_distance_cap))

    def _require_sun(self, case: Any) -> None:
        require(self.name, case.sun_elevation >= 0,
                f"sun {np.degrees(case.sun_elevation):.3g} deg below the horizon: the model has no Earth "
                "shadow or twilight")

    def coefficients(self, case: Any) -> ObserverCoefficients:
        """The constant coefficients the model uses for ``case`` (at ``case.wavelengths``)."""
        return observer_coefficients(case.atmosphere, case.observer_altitude, case.wavelengths)

    def spectral_aerial(self, case: Any, directions: Any, distance: Any) -> tuple[np.ndarray, np.ndarray]:
        """Per wavelength: (F_ex (..., nλ), L_in (..., nλ) in sr⁻¹ per unit top-of-atmosphere solar
        irradiance) for unit ``directions`` (..., 3) at ``distance`` (...) m."""
        self._require_sun(case)
        v = unit_directions(directions)
        s = checked_distances(distance, v.shape[:-1])
        coefficients = self.coefficients(case)
        beta_ex = coefficients.extinction
        ok = valid_directions(v) & ~np.isnan(s)
        mu = np.where(ok, np.clip(v @ case.sun_direction, -1.0, 1.0), 0.0)
        s_ok = np.where(ok, s, 0.0)[..., None]
        with np.errstate(invalid="ignore", over="ignore"):
            f_ex = np.where(beta_ex > 0, np.exp(-np.where(beta_ex > 0, beta_ex, 0.0) * s_ok), 1.0)
        beta_theta = coefficients.angular_scattering(mu)
        with np.errstate(invalid="ignore"):
            l_in = np.where(beta_theta > 0, beta_theta * optical_path_factor(beta_ex, s_ok), 0.0)
        l_in = l_in * sun_irradiance_at_observer(case)
        nan = ~ok[..., None]
        return np.where(nan, np.nan, f_ex), np.where(nan, np.nan, l_in)

    def aerial_perspective(self, case: Any, directions: Any, distance: Any) -> tuple[np.ndarray, np.ndarray]:
        """(transmittance (..., 3), in-scattered radiance (..., 3) in the mode's units) of a surface
        at ``distance`` (m) along ``directions``: surface·transmittance + inscatter."""
        return aerial_in_mode(case, *self.spectral_aerial(case, directions, distance))

    def sky_radiance(self, case: Any, directions: Any) -> np.ndarray:
        """Radiance (..., 3) in the mode's units: L_in over the sky distance (module docstring)."""
        self._require_sun(case)
        v = unit_directions(directions)
        _, l_in = self.spectral_aerial(case, v, sky_distance(case, v, self.sky_distance_cap))
        return mode_radiance(case, l_in)

    def sun_transmittance(self, case: Any) -> np.ndarray:
        """(nλ,) the real atmosphere's transmittance to the observer (the model's input E_sun/E_TOA)."""
        self._require_sun(case)
        return sun_irradiance_at_observer(case)


MODEL = HoffmanPreetham()

__all__ = ["HoffmanPreetham", "MODEL", "ObserverCoefficients", "observer_coefficients",
           "optical_path_factor", "sky_distance", "sun_irradiance_at_observer"]
