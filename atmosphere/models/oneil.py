"""O'Neil 2005: single scattering with a fitted optical-depth "scale function" and a 2-sample ray march.

S. O'Neil, "Accurate Atmospheric Scattering", GPU Gems 2, chapter 16 (M. Pharr, ed.,
Addison-Wesley 2005), and the shaders of its demo (SkyFromAtmosphere, SkyFromSpace,
GroundFromAtmosphere, GroundFromSpace). The chapter evaluates Nishita et al. 1993 in a
vertex shader. Its equations, with phase.py's angle convention (μ = sun·d):

- out-scattering, t(Pa, Pb, λ) = 4πK(λ) ∫ρ(h) ds with one exponential density
  ρ(h) = exp(−h/H) for Rayleigh and Mie alike (the shader's single fScaleDepth);
- in-scattering, I_v(λ) = I_s(λ) K(λ) F(θ, g) ∫ρ(h) exp(−t(P, P_sun, λ) − t(P, P_c, λ)) ds,
  with K = K_R/λ⁴ + K_M;
- the phase function F(θ, g) = 3(1 − g²)/(2(2 + g²)) · (1 + cos²θ)/(1 + g² − 2g cos θ)^{3/2},
  normalised to ∫F dω = 4π, not 1; g = 0 is the Rayleigh phase 0.75(1 + cos²θ). The
  chapter's θ is the angle between the sun and the direction back toward the camera, so its
  cos θ = −μ and its g = −0.990 is our forward g = +0.990. F/(4π) is phase.py's
  ``CornetteShanks(−g)`` (and ``RayleighPhase()`` for g = 0), which this model uses;
- scale(cos θ) = s·exp(−0.00287 + x(0.459 + x(3.83 + x(−6.80 + 5.25x)))), x = 1 − cos θ: the
  column ∫ρ ds from a point along a direction with that cos zenith to the top, in units of the
  atmosphere's thickness L = R_t − R_g and of the density at the point, so that the column is
  C(h, μ) = L·ρ(h)·scale(μ) (m). The chapter fitted it to its optical-depth table for
  s = H/L = 0.25 (``SCALE_DEPTH``) and R_t = 1.025 R_g (``OUTER_RATIO``); the shader's
  prefactor is fScaleDepth, so another s changes the zenith value only, not the shape.

Each ray's part in the atmosphere, from the camera (or where it enters the atmosphere from
space) to where it leaves it, hits the ground or reaches the aerial distance, is sampled at
the midpoints of ``samples`` equal steps (nSamples = 2 in the shaders; the chapter's CPU
version and the demo's m_nSamples use 3), and the view and sun columns at a sample P come
from the scale function, never from an integral:

- sky form (SkyFromAtmosphere, SkyFromSpace: rays that rise where they end), angles taken
  at P: view column C(start, μ_start) − C(P, μ_P), sun column C(P, μ_sun,P), and
  radiance (βR(λ)Φ_R(μ) + βM Φ_M(μ)) Σ ρ(P)·T(P)·Δs;
- ground form (GroundFromAtmosphere, GroundFromSpace: rays that descend where they end,
  e.g. onto the ground), angles frozen at the end point E and the view column measured
  back along −d, where the scale function is valid: C(P, −μ_E) − C(start, −μ_E), sun column
  C(P, μ_sun,E), and radiance (βR(λ) + βM)/(4π) Σ ρ(P)·T(P)·Δs. The ground shader has no
  phase function (F = 1: isotropic).

with T(P) = exp(−(βR(λ) + βM)·(view + sun column)). The view transmittance to the end of the
ray is the same form's view column at E. ``sun_transmittance`` is exp(−(βR + βM) C(h_obs, μ_sun))
(from space: the column from where the sun ray enters the atmosphere, as SkyFromSpace's
fStartOffset). There is no shadow test: a sample whose sun is below its horizon gets the
scale function at x > 1, a large but finite column, so part of the sunlight passes "through"
the planet (the twilight sky is far too bright; ``sun_transmittance`` > 0 below the
horizon). A ray from space that misses the atmosphere gives 0 radiance and T = 1. The
shaders compute per vertex and interpolate; the model evaluates per pixel (a dome
tessellated to the pixel).

Mapping an atmosphere onto the shader's uniforms (``shader_parameters``), as a game engine
user would: fInnerRadius = R_g, fOuterRadius = R_t (whatever their ratio); the scale depth
s = H_R/L from the exponential density of the atmosphere's Rayleigh-phase constituent
(``scale_depth`` overrides it; the chapter's 0.25 when the atmosphere has no Rayleigh
constituent), used for the Mie density too, as the shader does; 4πK_R/λ⁴ = βR(λ_ref)(λ_ref/λ)⁴
and 4πK_M = βM(λ_ref), the sea-level scattering coefficients of the Rayleigh-phase and the other
scattering constituents at λ_ref = 550 nm (``REFERENCE_WAVELENGTH``; Mie is grey, as fKm4PI);
g = the β-weighted g (or mean cosine) of the non-Rayleigh phases. Absorption (ozone, absorbing
aerosol) is ignored: the chapter's extinction is its scattering. The Case's units follow from
the normalisation of F: the shader's colour is E_sun·K·F·∫ρT ds' (ds' in units of L) =
E_sun·βΦ∫ρT ds, so colour/E_sun is the radiance per unit top-of-atmosphere irradiance
(sr⁻¹), the rgb mode's units, at any length unit; the demo's E_sun = 20 and its HDR pass
1 − exp(−exposure·colour) (exposure 2) act after that and are not applied (``demo_pixel``
gives the demo's displayed value). ``design_atmosphere`` is the chapter's own design point as
an Atmosphere (K_R = 0.0025, K_M = 0.0010 per unit thickness with λ in µm as in the demo;
the chapter's wavelengths 650/570/475 nm only set the 1/λ⁴ law, evaluated at the Case's
wavelengths), so the suite can score the model where its fit is valid.

Measured against a transcription of the demo's shaders, ``optical_depth.column`` and ``nishita``, at the
chapter's design point and on earth-bruneton, and the model's frame times: ``benchmarks/README.md``,
"Model tables: build times and accuracy" (``tests/atmosphere/models/test_oneil.py`` pins them). Its
errors come from the scale function fitted for one geometry (R_t = 1.025 R_g, s = 0.25), the
shaders' 2-sample midpoint rule and the single density shared by Rayleigh and Mie.

Deviations from the shipped shaders: GroundFromAtmosphere/GroundFromSpace write the start
density as exp((R_g − r)/fScaleDepth), which is exp(−h/H) only in units where L = 1 (in the
demo's units, L = 0.25, it is e^{−1} instead of e^{−4} at the top); the model uses ρ(h) as the
sky shaders do, so that it does not depend on the length unit. Their secondary colour (the
ground's multiplier) is the attenuation of the last sample including its sunlight; the model's
aerial transmittance is the view part only, at the target, because the surface radiance it
multiplies is already lit.

Choices: NaN directions or distances give NaN; directions below the horizon give the
ground form's in-scattering up to the ground (black ground, as ``nishita``); an aerial
target the ray reaches while rising (above the camera's horizon, e.g. a mountain) uses the
sky form cut at the target: GroundFromAtmosphere's reversed-ray columns are valid only for
targets the ray descends onto (the demo's ground sphere), and elsewhere its view column
turns negative (T > 1). Spectral mode: radiance per band (the 1/λ⁴ law, grey Mie), reduced
with ``mode_radiance``; the aerial transmittance as in ``nishita``: rgb(E_TOA·T)/rgb(E_TOA)
(``base.aerial_in_mode``).
"""

from dataclasses import dataclass
from typing import Any

import numpy as np

from skyref.atmosphere.atmosphere import Atmosphere, Constituent
from skyref.atmosphere.coefficients import ConstantCoefficient, PowerLawCoefficient
from skyref.atmosphere.density import ExponentialDensity
from skyref.atmosphere.models.base import (AERIAL, SKY, SUN, SpectralModel, require, unit_directions,
                                           valid_directions)
from skyref.atmosphere.models.common import checked_distances, observer_coefficients
from skyref.atmosphere.phase import CornetteShanks, RayleighPhase
from skyref.atmosphere.arrays import NUMPY
from skyref.atmosphere.planet import cosine_after, radius_after, rise_after, air_segment
from skyref.errors import InputError, positive

NAME = "oneil-2005"

SCALE_DEPTH = 0.25              # fScaleDepth = H/(R_t − R_g) of the chapter's fit
OUTER_RATIO = 1.025             # fOuterRadius/fInnerRadius of the fit (the demo's 10.25/10)
KR, KM = 0.0025, 0.0010         # the demo's K_R and K_M (per unit thickness, λ in µm)
MIE_G = 0.990                   # the demo's g = −0.990, forward: +0.990 in phase.py's convention
DEMO_ESUN, DEMO_EXPOSURE = 20.0, 2.0
REFERENCE_WAVELENGTH = 550.0    # nm: where the Case's coefficients set the 1/λ⁴ and grey laws
_FIT = (-0.00287, 0.459, 3.83, -6.80, 5.25)   # scale(): the polynomial in x = 1 − cos θ, rising powers
_RAYS_PER_BLOCK = 1 << 16       # rays evaluated at once (memory)


def scale(mu: Any, scale_depth: float = SCALE_DEPTH) -> np.ndarray:
    """The chapter's scale(cos θ) (dimensionless).

    The column ∫ρ ds (in units of the thickness, per unit density at the start) toward cos zenith μ,
    s·exp(−0.00287 + x(0.459 + x(3.83 + x(−6.80 + 5.25x)))), x = 1 − μ; fitted for s = 0.25 and R_t = 1.025
    R_g.

    Parameters
    ----------
    mu : array_like
        Cosine of the zenith angle, cos θ.
    scale_depth : float
        s = H/L, the prefactor.

    Returns
    -------
    numpy.ndarray
        The column in units of L·ρ, dimensionless, mu's shape.
    """
    return scale_depth * np.exp(np.polynomial.polynomial.polyval(1.0 - np.asarray(mu, dtype=float), _FIT))


@dataclass(frozen=True)
class ShaderParameters:
    """The shader's uniforms in SI units.

    ``ground_radius`` and ``thickness`` (m), ``scale_depth`` s = H/thickness, sea-level ``rayleigh`` βR at
    REFERENCE_WAVELENGTH and grey ``mie`` βM (m⁻¹; the chapter's 4πK_R/λ⁴ and 4πK_M per unit thickness,
    divided by the thickness) and the Mie ``g`` (phase.py's convention, g > 0 forward).
    """

    ground_radius: float
    thickness: float
    scale_depth: float
    rayleigh: float
    mie: float
    g: float

    def scattering(self, wavelengths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(βR(λ) = βR·(λ_ref/λ)⁴, βM) (nλ,) m⁻¹: the shader's v3InvWavelength·fKr4PI and fKm4PI.

        Parameters
        ----------
        wavelengths : numpy.ndarray
            Wavelengths (nm), shape (nλ,).

        Returns
        -------
        rayleigh, mie : numpy.ndarray
            Sea-level scattering coefficients (m⁻¹), shape (nλ,).
        """
        wavelengths = np.asarray(wavelengths, dtype=float)
        return self.rayleigh * (REFERENCE_WAVELENGTH / wavelengths) ** 4, np.full(wavelengths.shape, self.mie)

    def density(self, h: np.ndarray) -> np.ndarray:
        """ρ(h) = exp(−h/(s·L)) (the shader's fDepth).

        Parameters
        ----------
        h : numpy.ndarray
            Altitude (m).

        Returns
        -------
        numpy.ndarray
            ρ, dimensionless.
        """
        return np.exp(-h / (self.scale_depth * self.thickness))

    def column(self, h: np.ndarray, mu: np.ndarray) -> np.ndarray:
        """C(h, μ) = L·ρ(h)·scale(μ) (m): the scale function's column from altitude h (m) toward cos zenith μ.

        Parameters
        ----------
        h : numpy.ndarray
            Altitude (m).
        mu : numpy.ndarray
            Cosine of the zenith angle.

        Returns
        -------
        numpy.ndarray
            C (m).
        """
        return self.thickness * self.density(h) * scale(mu, self.scale_depth)


def _rayleigh_scale_depth(atmosphere: Any) -> float:
    """H/L of the first Rayleigh-phase constituent's exponential density; SCALE_DEPTH if there is none."""
    for constituent in atmosphere.constituents:
        if isinstance(constituent.phase, RayleighPhase):
            require(NAME, isinstance(constituent.density, ExponentialDensity),
                    f"the shader has one exponential density; {constituent.name!r} has "
                    f"{type(constituent.density).__name__}")
            return constituent.density.scale_height / atmosphere.thickness
    return SCALE_DEPTH


def shader_parameters(atmosphere: Any, scale_depth: float | None = None) -> ShaderParameters:
    """The shader's uniforms for ``atmosphere`` (module docstring, "Mapping").

    ``scale_depth`` (H/L) overrides the Rayleigh density's.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    scale_depth : float or None
        s = H/L, dimensionless; None: from the Rayleigh-phase constituent's density.

    Returns
    -------
    ShaderParameters
        The uniforms, in SI units.

    Raises
    ------
    NotCovered
        If the Rayleigh density is not exponential.
    """
    coefficients = observer_coefficients(atmosphere, 0.0, np.array([REFERENCE_WAVELENGTH]))
    mie = [(float(beta[0]), phase) for beta, phase in coefficients.scatterers if not isinstance(phase, RayleighPhase)]
    weight = sum(beta for beta, _ in mie)
    g = sum(beta * getattr(phase, "g", phase.mean_cosine) for beta, phase in mie) / weight if weight > 0 else MIE_G
    s = _rayleigh_scale_depth(atmosphere) if scale_depth is None else scale_depth
    return ShaderParameters(float(atmosphere.ground_radius), float(atmosphere.thickness), float(s),
                            float(coefficients.rayleigh[0]), float(coefficients.mie[0]), float(g))


def design_atmosphere(ground_radius: float = 6360e3) -> Atmosphere:
    """The chapter's design point as an Atmosphere.

    R_t = 1.025 R_g, one density with H = 0.25 L for Rayleigh (4πK_R/(λ_µm⁴ L), K_R = 0.0025) and grey Mie
    (4πK_M/L, K_M = 0.0010, Cornette–Shanks g = 0.990 forward), black ground.

    Parameters
    ----------
    ground_radius : float
        R_g (m).

    Returns
    -------
    Atmosphere
        The design-point atmosphere.
    """
    top = OUTER_RATIO * positive("ground_radius", ground_radius)
    thickness = top - ground_radius
    density = ExponentialDensity(SCALE_DEPTH * thickness)
    rayleigh = PowerLawCoefficient(4 * np.pi * KR / (0.650 ** 4 * thickness), 650.0, 4.0)
    mie = ConstantCoefficient(4 * np.pi * KM / thickness)
    return Atmosphere("oneil-2005-design", float(ground_radius), top, 0.0, (
        Constituent("rayleigh", density, rayleigh, phase=RayleighPhase()),
        Constituent("mie", density, mie, phase=CornetteShanks(MIE_G))),
        description="O'Neil 2005 design point: R_t = 1.025 R_g, H = 0.25 (R_t - R_g) for Rayleigh and Mie, "
                    "Kr = 0.0025, Km = 0.0010, g = 0.99",
        references=("S. O'Neil, Accurate Atmospheric Scattering, GPU Gems 2, chapter 16, 2005",))


def demo_pixel(radiance: Any, exposure: float = DEMO_EXPOSURE, e_sun: float = DEMO_ESUN) -> np.ndarray:
    """The demo's displayed value 1 − exp(−exposure·E_sun·L) of rgb radiance L (sr⁻¹ per unit irradiance).

    Parameters
    ----------
    radiance : array_like
        rgb radiance L (sr⁻¹ per unit irradiance).
    exposure : float
        The demo's exposure.
    e_sun : float
        The demo's E_sun.

    Returns
    -------
    numpy.ndarray
        The displayed value in [0, 1).
    """
    return -np.expm1(-exposure * e_sun * np.asarray(radiance, dtype=float))


# --- the ray march ------------------------------------------------------------------------------

def _sun_cosine(r0: float, mu: np.ndarray, b: np.ndarray, sun_z: float, t: np.ndarray) -> np.ndarray:
    """Cos of the sun's zenith angle at t (m) along a ray (radius r0 m, cos zenith μ, b = d·sun).

    (r0·sun_z + t b)/r(t).
    """
    return (r0 * sun_z + t * b) / radius_after(NUMPY, r0, mu, t)


def _march(p: ShaderParameters, wavelengths: np.ndarray, h0: float, sun: np.ndarray, d: np.ndarray,
           limit: np.ndarray, samples: int) -> tuple[np.ndarray, np.ndarray]:
    """(view transmittance (n, nλ), radiance (n, nλ) sr⁻¹ per unit irradiance) of unit directions d (n, 3).

    Up to ``limit`` (n,) m (module docstring: sky form or ground form per ray).
    """
    R, L = p.ground_radius, p.thickness
    r0, mu0, b = R + h0, d[:, 2], d @ sun
    enter, leave = air_segment(NUMPY, np.full(mu0.shape, h0), mu0, R, L)
    reaches = np.isfinite(enter)
    start = np.where(reaches, enter, 0.0)
    end = np.where(reaches, np.maximum(np.minimum(leave, limit), start), 0.0)
    h_start, h_end = h0 + rise_after(NUMPY, r0, mu0, start), h0 + rise_after(NUMPY, r0, mu0, end)
    mu_end = cosine_after(NUMPY, r0, mu0, end)
    ground = mu_end < 0
    # Sky form: angles along the ray; ground form: frozen at the end, the view looking back (−d).
    a_start = np.where(ground, -mu_end, cosine_after(NUMPY, r0, mu0, start))
    sign = np.where(ground, -1.0, 1.0)
    step = (end - start) / samples
    t = start[:, None] + step[:, None] * (np.arange(samples) + 0.5)                 # (n, k) midpoints
    h = h0 + rise_after(NUMPY, r0, mu0[:, None], t)
    a = np.where(ground[:, None], -mu_end[:, None], cosine_after(NUMPY, r0, mu0[:, None], t))
    mu_sun_end = _sun_cosine(r0, mu0, b, sun[2], end)
    mu_sun = np.where(ground[:, None], mu_sun_end[:, None], _sun_cosine(r0, mu0[:, None], b[:, None], sun[2], t))
    start_column = p.column(h_start, a_start)
    view = sign[:, None] * (start_column[:, None] - p.column(h, a))
    rayleigh, mie = p.scattering(wavelengths)
    extinction = rayleigh + mie
    attenuation = np.exp(-(view + p.column(h, mu_sun))[..., None] * extinction)     # (n, k, nλ)
    integral = np.einsum("nk,nkl->nl", p.density(h) * step[:, None], attenuation)
    mu_scatter = np.clip(b, -1.0, 1.0)
    phased = (RayleighPhase()(mu_scatter)[:, None] * rayleigh + CornetteShanks(p.g)(mu_scatter)[:, None] * mie)
    angular = np.where(ground[:, None], extinction / (4 * np.pi), phased)
    view_end = sign * (start_column - p.column(h_end, np.where(ground, -mu_end, mu_end)))
    return np.exp(-view_end[:, None] * extinction), angular * integral


def single_scattering(p: ShaderParameters, observer_altitude: float, sun: np.ndarray, directions: np.ndarray,
                      wavelengths: np.ndarray, distance: Any = None, samples: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """View transmittance and radiance of the chapter's shaders along each view ray (module docstring).

    The ray ends at the top, the ground or ``distance``. NaN rows give NaN.

    Parameters
    ----------
    p : ShaderParameters
        The shader's uniforms (``shader_parameters``).
    observer_altitude : float
        Altitude of the observer above the ground (m).
    sun : numpy.ndarray
        Unit vector toward the sun in the observer frame (+Z zenith), shape (3,).
    directions : numpy.ndarray
        Unit view vectors in the observer frame, shape (..., 3).
    wavelengths : numpy.ndarray
        Wavelengths (nm), shape (nλ,).
    distance : array_like or None
        Where the ray ends (m), broadcast to (...); None: no limit.
    samples : int
        Midpoint samples per ray (the shaders' nSamples).

    Returns
    -------
    transmittance : numpy.ndarray
        View transmittance, dimensionless, shape (..., nλ).
    radiance : numpy.ndarray
        sr⁻¹ per unit top-of-atmosphere irradiance, shape (..., nλ).

    Raises
    ------
    InputError
        If a distance is negative or does not broadcast.
    """
    shape = directions.shape[:-1]
    limit = np.broadcast_to(np.inf, shape) if distance is None else checked_distances(distance, shape)
    ok = valid_directions(directions) & ~np.isnan(limit)
    transmittance = np.full(shape + wavelengths.shape, np.nan)
    radiance = np.full(shape + wavelengths.shape, np.nan)
    d, d_limit = directions[ok], limit[ok]
    t_ok, l_ok = np.empty((len(d),) + wavelengths.shape), np.empty((len(d),) + wavelengths.shape)
    for i in range(0, len(d), _RAYS_PER_BLOCK):
        block = slice(i, i + _RAYS_PER_BLOCK)
        t_ok[block], l_ok[block] = _march(p, wavelengths, float(observer_altitude), sun, d[block], d_limit[block],
                                          samples)
    transmittance[ok], radiance[ok] = t_ok, l_ok
    return transmittance, radiance


# --- the model ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class Oneil2005(SpectralModel):
    """O'Neil 2005 (module docstring).

    ``samples`` midpoint samples per ray (the shaders' nSamples = 2); ``scale_depth`` H/L for every Case
    (None: the Rayleigh density's, the chapter's 0.25 without one).
    """

    samples: int = 2
    scale_depth: float | None = None

    name = NAME
    description = (
        "O'Neil 2005 (\"Accurate Atmospheric Scattering\", GPU Gems 2 ch. 16): Nishita-style single scattering "
        "with the chapter's fitted scale function for the optical depths (fit for H = 0.25 of the thickness "
        "and R_t = 1.025 R_g), one exponential density for Rayleigh and Mie (the Rayleigh scale height), a "
        "2-sample midpoint ray march, Cornette-Shanks Mie phase, 1/lambda^4 Rayleigh and grey Mie from the "
        "atmosphere's sea-level coefficients at 550 nm; no absorption, no shadow test, isotropic in-scattering "
        "toward the ground (GroundFromAtmosphere), no multiple scattering, black ground.")
    capabilities = frozenset({SKY, AERIAL, SUN})

    def __post_init__(self):
        """Check the settings: ``InputError`` for a sample count < 1 or a non-positive scale depth."""
        if not (isinstance(self.samples, int) and self.samples >= 1):
            raise InputError("samples", self.samples, "must be an integer >= 1")
        if self.scale_depth is not None:
            object.__setattr__(self, "scale_depth", positive("scale_depth", self.scale_depth))

    def parameters(self, case: Any) -> ShaderParameters:
        """The shader's uniforms for ``case.atmosphere``.

        Parameters
        ----------
        case : CaseLike
            The Case.

        Returns
        -------
        ShaderParameters
            The uniforms (``shader_parameters``).
        """
        return shader_parameters(case.atmosphere, self.scale_depth)

    def spectral(self, case: Any, directions: Any, distance: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """(view transmittance (..., nλ), radiance (..., nλ) sr⁻¹ per unit irradiance) at case.wavelengths.

        Parameters
        ----------
        case : CaseLike
            The Case.
        directions : array_like
            Unit view vectors in the observer frame, shape (..., 3).
        distance : array_like or None
            Distance to the surface (m), ≥ 0 or inf, broadcast to (...); None for the sky.

        Returns
        -------
        transmittance : numpy.ndarray
            View transmittance, dimensionless, shape (..., nλ) at ``case.wavelengths``.
        radiance : numpy.ndarray
            sr⁻¹ per unit irradiance, shape (..., nλ).
        """
        return single_scattering(self.parameters(case), case.observer_altitude, case.sun_direction,
                                 unit_directions(directions), case.wavelengths, distance, self.samples)

    def sun_transmittance(self, case: Any) -> np.ndarray:
        """Transmittance exp(−(βR + βM)·C) of the scale function's column C toward the sun.

        From the observer (from space: from where the sun ray enters the atmosphere; 1 where it misses it).

        Parameters
        ----------
        case : CaseLike
            The Case.

        Returns
        -------
        numpy.ndarray
            Dimensionless at ``case.wavelengths``, shape (nλ,); > 0 below the horizon (no shadow test).
        """
        p = self.parameters(case)
        h0, mu = float(case.observer_altitude), float(np.clip(np.sin(case.sun_elevation), -1.0, 1.0))
        enter, _ = air_segment(NUMPY, np.array(h0), np.array(mu), p.ground_radius, p.thickness)
        rayleigh, mie = p.scattering(case.wavelengths)
        if not np.isfinite(enter):
            return np.ones_like(rayleigh)
        h = h0 + rise_after(NUMPY, p.ground_radius + h0, mu, enter)
        column = p.column(h, cosine_after(NUMPY, p.ground_radius + h0, mu, enter))
        return np.exp(-column * (rayleigh + mie))


MODEL = Oneil2005()

__all__ = ["MODEL", "NAME", "Oneil2005", "ShaderParameters", "demo_pixel", "design_atmosphere", "scale",
           "shader_parameters", "single_scattering"]
