"""Single-scattered sky radiance by direct quadrature: an independent check of renders.

The in-scattering integral of Hoffman & Preetham 2002 (Eq. 15) with one scattering event, for a
point sun of unit irradiance per wavelength (the ``rgb`` mode's units, sr⁻¹):

    L1(d, λ) = ∫_0^t_max T(0, t) Σ_c βsc,c(h(t), λ) Φ_c(μ_s) T_sun(p(t)) dt,

over the part of the view ray inside the atmosphere, with h(t) the altitude, μ_s = cos of the scattering angle
between the sunlight's direction of travel (−s) and the scattered light's (−d):
μ_s = s·d, T(0, t) the view-ray transmittance and T_sun the transmittance from
p(t) to the top of the atmosphere toward the sun (0 in the planet's shadow), both
from ``skyref.atmosphere.optical_depth``. The integral over t is done with
``scipy.integrate.quad_vec`` (vectorised over wavelengths), split at the
altitudes where a density profile has a kink. Slow (seconds per direction): for
tests and validation, not for images.
"""

import numpy as np
from scipy.integrate import quad_vec

from skyref.atmosphere.atmosphere import Atmosphere
from skyref.atmosphere.optical_depth import sun_transmittance, transmittance
from skyref.atmosphere.planet import altitude_along_ray, atmosphere_segment, sphere_distances


def _sun_cosine_at(t: float, observer_altitude: float, ground_radius: float, view: np.ndarray,
                   sun: np.ndarray) -> float:
    """cos of the sun's zenith angle at the point t along the view ray (observer frame)."""
    r0 = ground_radius + observer_altitude
    p_from_centre = np.array([0.0, 0.0, r0]) + t * view
    return float(np.dot(sun, p_from_centre) / np.linalg.norm(p_from_centre))


def single_scattering_radiance(atmosphere: Atmosphere, observer_altitude: float, sun: np.ndarray,
                               view: np.ndarray, wavelength: np.ndarray, epsrel: float = 1e-6) -> np.ndarray:
    """Single-scattered radiance L1 seen along a view (module docstring).

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    observer_altitude : float
        Observer altitude above the ground (m).
    sun : numpy.ndarray
        (3,) unit vector toward the sun (observer frame, +Z zenith).
    view : numpy.ndarray
        (3,) unit view direction (observer frame).
    wavelength : array_like
        Wavelengths (nm), shape (L,).
    epsrel : float
        Relative tolerance of ``quad_vec``.

    Returns
    -------
    numpy.ndarray
        L1 (sr⁻¹ per unit solar irradiance), shape (L,); 0 where the view misses the atmosphere.
    """
    wavelength = np.asarray(wavelength, dtype=float)
    mu_view = float(view[2])
    R = atmosphere.ground_radius
    t_enter, t_exit = (float(t) for t in atmosphere_segment(observer_altitude, mu_view, R, atmosphere.top_radius))
    if not np.isfinite(t_enter):  # the ray misses the atmosphere
        return np.zeros_like(wavelength)
    mu_scatter = float(np.dot(sun, view))
    phases = [(c, c.phase(np.array(mu_scatter))) for c in atmosphere.constituents if c.phase is not None]

    def integrand(t: float) -> np.ndarray:
        h = float(altitude_along_ray(observer_altitude, mu_view, t, R))
        inscatter = sum(c.scattering_coefficient(h, wavelength) * phase for c, phase in phases)
        t_sun = sun_transmittance(atmosphere, wavelength, h, _sun_cosine_at(t, observer_altitude, R, view, sun))
        return transmittance(atmosphere, wavelength, observer_altitude, mu_view, t) * inscatter * t_sun

    points = _kinks(atmosphere, observer_altitude, mu_view, t_enter, t_exit)
    value, _ = quad_vec(integrand, t_enter, t_exit, epsrel=epsrel, points=points)
    return value


def _kinks(atmosphere: Atmosphere, h0: float, mu: float, t_enter: float, t_exit: float) -> list[float]:
    """Distances along the ray where it crosses a profile breakpoint altitude or grazes lowest."""
    R = atmosphere.ground_radius
    altitudes = sorted({b for c in atmosphere.constituents for b in c.density.breakpoints})
    points = [-(R + h0) * mu]  # the tangent point t* = −r0 μ
    for a in altitudes:
        points.extend(float(x) for x in sphere_distances(h0, mu, a, R))
    return sorted(p for p in points if np.isfinite(p) and t_enter < p < t_exit)
