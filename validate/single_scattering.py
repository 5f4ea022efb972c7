"""Single-scattered sky radiance by direct quadrature: an independent check of renders.

The in-scattering integral of Hoffman & Preetham 2002 (Eq. 15) with one scattering event, for a
point sun of unit irradiance per wavelength (the ``rgb`` mode's units, sr⁻¹):

    L1(d, λ) = ∫_0^t_max T(0, t) Σ_c βsc,c(h(t), λ) Φ_c(μ_s) T_sun(p(t)) dt,

over the part of the view ray inside the atmosphere, with h(t) the altitude, μ_s = cos of the scattering angle
between the sunlight's direction of travel (−s) and the scattered light's (−d):
μ_s = s·d, T(0, t) the view-ray transmittance and T_sun the transmittance from
p(t) to the top of the atmosphere toward the sun (0 in the planet's shadow), both
from ``skyref.atmosphere.optical_depth``. The integral over t is done with
``scipy.integrate.quad_vec`` (vectorised over constituents and wavelengths), split at the
altitudes where a density profile has a kink. Slow (seconds per direction): for
tests and validation, not for images.

``single_scattering_stokes`` gives the same light's Stokes vector (I, Q, U), referred to the
meridian plane (``skyref.atmosphere.stokes``): each constituent's L1,c polarised by its phase
matrix's −P12/P11 at the scattering angle, perpendicular to the plane of the sun and the view.
"""

import numpy as np
from scipy.integrate import quad_vec

from skyref.atmosphere.arrays import NUMPY
from skyref.atmosphere.atmosphere import Atmosphere
from skyref.atmosphere.optical_depth import sun_transmittance, transmittance
from skyref.atmosphere.planet import altitude_along_ray, atmosphere_segment, sphere_distances
from skyref.atmosphere.stokes import basis_angle, meridian_basis, scattering_frames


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
    return np.sum(_constituent_radiances(atmosphere, observer_altitude, sun, view, wavelength, epsrel)[1], axis=0)


def single_scattering_stokes(atmosphere: Atmosphere, observer_altitude: float, sun: np.ndarray,
                             view: np.ndarray, wavelength: np.ndarray, epsrel: float = 1e-6) -> np.ndarray:
    """Single-scattered Stokes vector (I, Q, U) seen along a view, referred to the meridian.

    Unpolarised sunlight scattered once by constituent c leaves with the Stokes vector
    L1,c·(1, P12,c/P11,c, 0) referred to the scattering plane (``skyref.atmosphere.phase.PhaseMatrix``),
    and the scattering angle, so the ratio, is the same all along the straight view ray. The sum
    over constituents is turned into the frame of ``skyref.atmosphere.stokes.meridian_basis`` of the
    light's direction of travel −view by the rotation L(α) of ``atmosphere.stokes``. V is 0.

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
        (I, Q, U) (sr⁻¹ per unit solar irradiance), shape (L, 3); I is ``single_scattering_radiance``.
    """
    constituents, radiances = _constituent_radiances(atmosphere, observer_altitude, sun, view, wavelength, epsrel)
    mu = np.array(float(np.dot(sun, view)))
    ratios = [float(m.p12 / m.p11) if m.p11 > 0 else 0.0
              for m in (c.phase.matrix(NUMPY, mu) for c in constituents)]
    intensity = np.sum(radiances, axis=0)
    polarised = np.sum(np.array(ratios)[:, None] * radiances, axis=0)
    d_in, d_out = -np.asarray(sun, dtype=float), -np.asarray(view, dtype=float)
    _, e_out = scattering_frames(d_in, d_out)
    alpha = basis_angle(d_out, e_out, meridian_basis(d_out))
    return np.stack([intensity, polarised * np.cos(2 * alpha), -polarised * np.sin(2 * alpha)], axis=-1)


def _constituent_radiances(atmosphere: Atmosphere, observer_altitude: float, sun: np.ndarray, view: np.ndarray,
                           wavelength: np.ndarray, epsrel: float) -> tuple[list, np.ndarray]:
    """The scattering constituents and each one's single-scattered radiance L1,c, shape (C, L) (module docstring)."""
    wavelength = np.asarray(wavelength, dtype=float)
    constituents = [c for c in atmosphere.constituents if c.phase is not None]
    mu_view = float(view[2])
    R = atmosphere.ground_radius
    t_enter, t_exit = (float(t) for t in atmosphere_segment(observer_altitude, mu_view, R, atmosphere.top_radius))
    if not np.isfinite(t_enter) or not constituents:  # the ray misses the atmosphere, or nothing scatters
        return constituents, np.zeros((len(constituents), len(wavelength)))
    phases = [c.phase(np.array(float(np.dot(sun, view)))) for c in constituents]

    def integrand(t: float) -> np.ndarray:
        h = float(altitude_along_ray(observer_altitude, mu_view, t, R))
        t_sun = sun_transmittance(atmosphere, wavelength, h, _sun_cosine_at(t, observer_altitude, R, view, sun))
        along = transmittance(atmosphere, wavelength, observer_altitude, mu_view, t) * t_sun
        return np.stack([c.scattering_coefficient(h, wavelength) * phase * along
                         for c, phase in zip(constituents, phases)])

    points = _kinks(atmosphere, observer_altitude, mu_view, t_enter, t_exit)
    value, _ = quad_vec(integrand, t_enter, t_exit, epsrel=epsrel, points=points)
    return constituents, value


def _kinks(atmosphere: Atmosphere, h0: float, mu: float, t_enter: float, t_exit: float) -> list[float]:
    """Distances along the ray where it crosses a profile breakpoint altitude or grazes lowest."""
    R = atmosphere.ground_radius
    altitudes = sorted({b for c in atmosphere.constituents for b in c.density.breakpoints})
    points = [-(R + h0) * mu]  # the tangent point t* = −r0 μ
    for a in altitudes:
        points.extend(float(x) for x in sphere_distances(h0, mu, a, R))
    return sorted(p for p in points if np.isfinite(p) and t_enter < p < t_exit)
