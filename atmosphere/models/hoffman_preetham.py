"""Hoffman & Preetham 2002: constant-density aerial perspective and sky, a lecture model.

N. Hoffman, A. J. Preetham, "Rendering Outdoor Light Scattering in Real Time",
ATI Technologies / Game Developers Conference 2002 (also the SIGGRAPH 2002/2003
course notes of the same title). The radiance of a surface at distance s is

    L(s, θ) = L0·F_ex(s) + L_in(s, θ),
    F_ex(s) = exp(−(βR + βM)·s),
    L_in(s, θ) = (βR(θ) + βM(θ)) / (βR + βM) · E_sun · (1 − F_ex(s)),

the closed form of the single-scattering integral (Hoffman & Preetham 2002, Eq. 14–16) for a medium of
constant density along the view ray, lit by a sun that is not attenuated further
inside it. Here:

- the coefficients are those of the Case's atmosphere at the observer's altitude:
  βR = Σ βsc of the constituents with a Rayleigh phase, βM = Σ βsc of the other
  scattering constituents (Henyey–Greenstein, Cornette–Shanks, tabulated, isotropic),
  and the angular forms βR(θ) = Σ βsc,c·Φ_c(μ) (m⁻¹ sr⁻¹, Hoffman & Preetham 2002, Eq. 17, 18) over the
  same constituents;
- absorption (ozone, absorbing aerosol) is included in the extinction:
  βex = βR + βM + βab (Hoffman & Preetham 2002, Eq. 9), in F_ex and in the denominator of L_in, so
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
from skyref.atmosphere.models.common import (ObserverCoefficients, checked_distances, observer_coefficients,
                                             sky_distance, sun_irradiance_at_observer)
from skyref.errors import positive

NAME = "hoffman-preetham-2002"


# --- helpers ------------------------------------------------------------------------------------

def optical_path_factor(beta_ex: np.ndarray, s: np.ndarray) -> np.ndarray:
    """(1 − exp(−βex·s))/βex (m), written −expm1(−βex s)/βex and s where βex = 0; → 1/βex as s → ∞.

    Parameters
    ----------
    beta_ex : array_like
        βex (m⁻¹), ≥ 0.
    s : array_like
        Path length (m), ≥ 0 or inf.

    Returns
    -------
    numpy.ndarray
        The factor (m), the arguments' broadcast shape.
    """
    beta_ex, s = np.broadcast_arrays(np.asarray(beta_ex, float), np.asarray(s, float))
    positive_beta = beta_ex > 0
    safe = np.where(positive_beta, beta_ex, 1.0)
    with np.errstate(invalid="ignore", over="ignore"):
        return np.where(positive_beta, -np.expm1(-safe * s) / safe, s)


# --- the model ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class HoffmanPreetham:
    """Hoffman & Preetham 2002 (see the module docstring).

    ``sky_distance_cap`` (m, optional) limits the path length used for the sky; None uses the distance to the
    top of the atmosphere (or to the ground below the horizon).
    """

    sky_distance_cap: float | None = None

    name = NAME
    description = (
        "Hoffman & Preetham 2002 (\"Rendering Outdoor Light Scattering in Real Time\", ATI/GDC 2002, "
        "a lecture model): the atmosphere's Rayleigh and Mie coefficients at the observer's "
        "altitude held constant along the view, F_ex = exp(-(bR+bM+bab)s), L_in = (bR(t)+bM(t))/"
        "(bR+bM+bab)*E_sun*(1-F_ex) with the sun attenuated to the observer by the real atmosphere; "
        "single scattering, no Earth shadow; the sky uses s = the distance to the top of the "
        "atmosphere (optionally capped), the ground below the horizon is black.")
    capabilities = frozenset({SKY, AERIAL})

    def __post_init__(self):
        """Check the cap: ``InputError`` unless it is None or a positive number of metres."""
        if self.sky_distance_cap is not None:
            object.__setattr__(self, "sky_distance_cap", positive("sky_distance_cap", self.sky_distance_cap))

    def _require_sun(self, case: Any) -> None:
        require(self.name, case.sun_elevation >= 0,
                f"sun {np.degrees(case.sun_elevation):.3g} deg below the horizon: the model has no Earth "
                "shadow or twilight")

    def coefficients(self, case: Any) -> ObserverCoefficients:
        """The constant coefficients the model uses for ``case`` (at ``case.wavelengths``).

        Parameters
        ----------
        case : CaseLike
            The Case.

        Returns
        -------
        ObserverCoefficients
            βR, βM, βab (m⁻¹) at the observer's altitude.
        """
        return observer_coefficients(case.atmosphere, case.observer_altitude, case.wavelengths)

    def spectral_aerial(self, case: Any, directions: Any, distance: Any) -> tuple[np.ndarray, np.ndarray]:
        """F_ex and L_in per wavelength for a surface at ``distance`` along ``directions``.

        Parameters
        ----------
        case : CaseLike
            The Case; the sun must be above the horizon.
        directions : array_like
            Unit view vectors in the observer frame, shape (..., 3).
        distance : array_like
            Distance to the surface (m), ≥ 0 or inf, broadcast to (...).

        Returns
        -------
        transmittance : numpy.ndarray
            F_ex, dimensionless, shape (..., nλ).
        radiance : numpy.ndarray
            L_in, sr⁻¹ per unit top-of-atmosphere solar irradiance, shape (..., nλ).

        Raises
        ------
        NotCovered
            If the sun is below the horizon.
        """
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
        """Transmittance and in-scattered radiance to a surface at ``distance`` along ``directions``.

        Parameters
        ----------
        case : CaseLike
            The Case; the sun must be above the horizon.
        directions : array_like
            Unit view vectors in the observer frame, shape (..., 3).
        distance : array_like
            Distance to the surface (m), ≥ 0 or inf, broadcast to (...).

        Returns
        -------
        transmittance : numpy.ndarray
            F_ex, dimensionless, shape (..., 3).
        inscatter : numpy.ndarray
            L_in in the mode's units, shape (..., 3): the surface is seen as surface·transmittance + inscatter.

        Raises
        ------
        NotCovered
            If the sun is below the horizon.
        InputError
            If a distance is negative or does not broadcast.
        """
        return aerial_in_mode(case, *self.spectral_aerial(case, directions, distance))

    def sky_radiance(self, case: Any, directions: Any) -> np.ndarray:
        """Radiance (..., 3) in the mode's units: L_in over the sky distance (module docstring).

        Parameters
        ----------
        case : CaseLike
            The Case.
        directions : array_like
            Unit view vectors in the observer frame, shape (..., 3).

        Returns
        -------
        numpy.ndarray
            Radiance in the mode's units, shape (..., 3).

        Raises
        ------
        NotCovered
            If the sun is below the horizon.
        """
        self._require_sun(case)
        v = unit_directions(directions)
        _, l_in = self.spectral_aerial(case, v, sky_distance(case, v, self.sky_distance_cap))
        return mode_radiance(case, l_in)

    def sun_transmittance(self, case: Any) -> np.ndarray:
        """(nλ,) the real atmosphere's transmittance to the observer (the model's input E_sun/E_TOA).

        Parameters
        ----------
        case : CaseLike
            The Case.

        Returns
        -------
        numpy.ndarray
            Dimensionless in [0, 1], shape (nλ,).
        """
        self._require_sun(case)
        return sun_irradiance_at_observer(case)


MODEL = HoffmanPreetham()

__all__ = ["HoffmanPreetham", "MODEL", "optical_path_factor"]
