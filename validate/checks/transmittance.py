"""Check: the fast integrator's transmittance against the float64 optical depths.

Two routes through ``plugins/fast.py`` (Mitsuba llvm rgb variant, channels 680/550/440 nm):

- ``FastCore.transmittance_along``: T from an observer to the top of the atmosphere (0 where
  the ray hits the ground) by the integrator's level-cut Gauss–Legendre quadrature, for views
  from zenith to grazing and below the horizon, from 2 m and from space (1.5 × the top's
  altitude: down to the ground, through the limb, past it), against
  ``skyref.atmosphere.sun_transmittance`` (itself checked against ``scipy.integrate.quad`` by
  ``validate.checks.optical_depth``);
- the ``transmittance`` AOV of a tiny render (a ``directions`` camera, 4 spp: the AOV is exact
  per direction, so noise-free) against ``transmittance`` over the view segment (to the ground
  hit or out of the atmosphere, ``optical_depth.view_distance``), from 2 m.

The figure is the largest |ΔT| over views and channels; tolerance 1e-5 (absolute, the bound
``tests/plugins/test_fast.py`` holds the integrator to). Quick: earth-bruneton only; full:
earth-bruneton, earth-preetham and mars.
"""

import math

import numpy as np

from skyref.atmosphere import load_atmosphere, sun_transmittance, transmittance, view_distance
from skyref.atmosphere.spectrum import RGB_WAVELENGTHS
from skyref.scenes.case import Case
from skyref.validate.checks.optical_depth import tangent_cosine
from skyref.validate.checks.result import CheckResult

NAME = "fast-transmittance"
TOLERANCE = 1e-5
PRESETS = {"quick": ("earth-bruneton",), "full": ("earth-bruneton", "earth-preetham", "mars")}
#: Views from inside the atmosphere, as cos zenith: zenith to grazing and just below the horizon.
GROUND_COSINES = (1.0, 0.5, 0.2, 0.05, 0.01, 0.002, 0.0, -2e-4, -0.05, -0.15)
#: Render views from 2 m, as cos zenith: the sky, the horizon and the ground.
AOV_COSINES = (1.0, 0.34, 0.05, -0.02, -0.5)


def view_cosines(atmosphere, altitude: float) -> np.ndarray:
    """Cos zenith of the views from ``altitude``.

    ``GROUND_COSINES`` inside the atmosphere; from above it, the zenith, the nadir and fractions of the
    way from the ground's horizon to the top's (below 0: the ground; past 1: the ray misses the
    atmosphere).

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    altitude : float
        Observer altitude above the ground (m).

    Returns
    -------
    numpy.ndarray
        Cosines of the views' zenith angles, in [−1, 1], shape (n,).
    """
    if altitude < atmosphere.thickness:
        return np.array(GROUND_COSINES)
    R = atmosphere.ground_radius
    mu_ground, mu_top = tangent_cosine(altitude, R, R), tangent_cosine(altitude, R, R + atmosphere.thickness)
    return np.array([1.0, 0.3, 0.0, -0.9] + [mu_ground + f * (mu_top - mu_ground)
                                             for f in (-0.5, 0.001, 0.3, 0.7, 0.999, 1.001)])


def core_error(atmosphere, altitude: float) -> float:
    """Largest |T_fast − T_float64| of ``transmittance_along`` over ``view_cosines``.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    altitude : float
        Observer altitude above the ground (m).

    Returns
    -------
    float
        The largest difference of transmittance, dimensionless, over views and channels.
    """
    import mitsuba as mi

    from skyref.plugins.fast import FastCore
    from skyref.plugins.jit_atmosphere import JitAtmosphere

    core = FastCore(JitAtmosphere(atmosphere, altitude))
    mus = view_cosines(atmosphere, altitude)
    zeros = np.zeros_like(mus)
    d = mi.Vector3d(np.sqrt((1 - mus) * (1 + mus)), zeros, mus)
    q = mi.Vector3d(zeros, zeros, np.full_like(mus, core.r0))
    _, beta_t = core.betas(mi.UnpolarizedSpectrum(0.0))
    got = np.array(core.transmittance_along(q, d, beta_t)).T
    expected = sun_transmittance(atmosphere, np.array(RGB_WAVELENGTHS), altitude, mus)
    return float(np.abs(got - expected).max())


def aov_error(atmosphere) -> float:
    """Largest |T_AOV − T_float64| of a 4 spp ``directions`` render from 2 m (``AOV_COSINES``).

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.

    Returns
    -------
    float
        The largest difference of transmittance, dimensionless, over views and channels.
    """
    from skyref.scenes.render import render_case

    mus = np.array(AOV_COSINES)
    directions = np.stack([np.sqrt((1 - mus) * (1 + mus)), np.zeros_like(mus), mus], axis=1)
    case = Case(atmosphere, math.radians(30.0), camera={"projection": "directions", "width": len(mus),
                                                        "height": 1, "directions": directions.tolist()})
    got = render_case(case, 4, pass_spp=1, aovs=True).aovs["transmittance"][0][0]
    distance = view_distance(atmosphere, case.observer_altitude, mus)
    expected = transmittance(atmosphere, case.wavelengths, case.observer_altitude, mus, distance)
    return float(np.abs(got - expected).max())


def check(variant: str) -> CheckResult:
    """Check record of the fast integrator's transmittance (module docstring).

    Parameters
    ----------
    variant : str
        "quick" or "full" (:data:`PRESETS`).

    Returns
    -------
    CheckResult
        The largest |ΔT| against :data:`TOLERANCE`.
    """
    from skyref.plugins import use_mode

    use_mode("rgb")
    details = {}
    for name in PRESETS[variant]:
        atmosphere = load_atmosphere(name)
        space = 1.5 * atmosphere.thickness
        details[name] = {"transmittance_along_2m": core_error(atmosphere, 2.0),
                         f"transmittance_along_{space / 1e3:g}km": core_error(atmosphere, space),
                         "aov_render_2m": aov_error(atmosphere)}
    worst = max(max(d.values()) for d in details.values())
    return CheckResult(NAME, "fast integrator transmittance (transmittance_along and the transmittance AOV) vs "
                             f"float64 quadrature, {', '.join(PRESETS[variant])}",
                       "max |ΔT|", worst, TOLERANCE, details=details)
