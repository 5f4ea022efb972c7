"""Check: global, direct and diffuse horizontal irradiance at the ground against pvlib's SPECTRL2.

The reference: a spectral render (fast integrator, the G173 sun, 360–830 nm) of the ``PRESET`` sky
seen from 2 m, a latlong image ``WIDTH`` pixels wide (each row's weights are equal, so a narrow
image is exact in azimuth), reduced to irradiance on a horizontal surface by
``scenes.sunlight.horizontal_irradiance``: diffuse Σ L·w over the upper hemisphere ± its standard
error, direct E_sun·T·sin e exact (float64). SPECTRL2 is configured to the same atmosphere and sun
by ``validate.spectrl2`` (pressure, ozone, no water, Ångström aerosol, air mass, ground albedo)
and rescaled to the same G173 sun; both are reduced to linear Rec.709 (W m⁻², CIE-weighted).

Each component must lie within its tolerance of SPECTRL2's (relative) plus 3 standard errors:

- direct 1 %: the same Beer–Lambert law; what differs is SPECTRL2's own coefficients, its
  Rayleigh fit 1.3–1.5 % above Bodhaine et al. 1999 across 400–700 nm, its ozone absorption 10 %
  below Bruneton's cross-sections at 550–600 nm (and none below 450 nm), and its O2 bands at 690
  and 762 nm; at air mass 2 they change T by at most 0.7 %.
- diffuse 10 %: SPECTRL2's diffuse is a parameterisation, not a solution of the transfer
  equation: half of the Rayleigh-scattered beam goes down, with an empirical Tr^0.95 for multiple
  scattering (Eq. 3-5); the aerosol's forward fraction Fs is a fit in its asymmetry factor (Eq.
  3-11, for any phase function with that mean cosine); one sky reflectivity at air mass 1.8
  for the ground–sky reflections (Eqs. 3-7, 3-8); and an empirical factor
  Cs = ((λ + 550 nm)/1000 nm)^1.8 below 450 nm (Eq. 3-17, −1.5 % on blue). Bird & Riordan built
  it by refining Justus & Paris's model against rigorous codes (Dave's spherical harmonics, the
  BRITE Monte Carlo code) and measurements; the Bird family of clear-sky models is quoted to
  agree with such codes within ±10 % (NREL, Bird clear sky model), the budget used here.
- global 5 %: direct + diffuse, a third of it diffuse at most here.

The figure is the largest |E − E_SPECTRL2| / (tolerance·E_SPECTRL2 + 3σ) over components,
channels and sun elevations; tolerance 1. Quick: sun 30°, 4×64 pixels (32 rows per hemisphere:
the row quadrature's horizon bias is ≤ 0.3 %), 256 spp. Full: sun 30° and 60°, 4×128, 1024 spp.
"""

import math
from typing import Any

import numpy as np

from skyref.atmosphere import load_atmosphere
from skyref.scenes.case import Case
from skyref.validate.checks.result import CheckResult, agreement

NAME = "clear-sky-spectrl2"
PRESET = "earth-physical"
#: Latlong width (pixels): each row's weights are equal, so a narrow image is exact in azimuth.
WIDTH = 4
#: Relative tolerance per component (module docstring).
TOLERANCES = {"direct": 0.01, "diffuse": 0.10, "global": 0.05}
#: (sun elevations (deg), latlong height, spp) per variant.
VARIANTS = {"quick": ((30.0,), 64, 256), "full": ((30.0, 60.0), 128, 1024)}


def sky_case(sun_elevation_deg: float, height: int) -> Case:
    """The spectral latlong sky of PRESET from 2 m, the sun at ``sun_elevation_deg``.

    Parameters
    ----------
    sun_elevation_deg : float
        Sun elevation (deg).
    height : int
        Latlong height (pixels); the width is :data:`WIDTH`.

    Returns
    -------
    Case
        The Case.
    """
    return Case(load_atmosphere(PRESET), math.radians(sun_elevation_deg), mode="spectral",
                camera={"projection": "latlong", "width": WIDTH, "height": height})


def components(reference: Any, model: Any) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Global, direct and diffuse horizontal irradiance of the reference and of SPECTRL2, side by side.

    Parameters
    ----------
    reference : scenes.sunlight.HorizontalIrradiance
        The reference's irradiance.
    model : validate.spectrl2.Spectrl2Irradiance
        SPECTRL2's irradiance.

    Returns
    -------
    dict
        component ("global", "direct", "diffuse") → (reference, its stderr, SPECTRL2), each (3,) in the
        mode's units (W m⁻², CIE-weighted linear Rec.709); the direct component's stderr is 0 (exact).
    """
    return {"global": (reference.global_horizontal, reference.stderr, model.global_horizontal),
            "direct": (reference.direct_horizontal, np.zeros_like(reference.stderr), model.direct_horizontal),
            "diffuse": (reference.diffuse_horizontal, reference.stderr, model.diffuse_horizontal)}


def check(variant: str) -> CheckResult:
    """Check record of the horizontal irradiance against SPECTRL2 (module docstring).

    Parameters
    ----------
    variant : str
        "quick" or "full" (:data:`VARIANTS`).

    Returns
    -------
    CheckResult
        The largest |E − E_SPECTRL2| / (tolerance·E_SPECTRL2 + 3σ) against 1.
    """
    from skyref.scenes.render import render_case
    from skyref.scenes.sunlight import horizontal_irradiance
    from skyref.validate.spectrl2 import spectrl2_irradiance

    suns, height, spp = VARIANTS[variant]
    worst, details = 0.0, {}
    for seed, sun in enumerate(suns, start=1):
        case = sky_case(sun, height)
        reference = horizontal_irradiance(case, render_case(case, spp, pass_spp=spp // 16, seed=seed))
        model = spectrl2_irradiance(case)
        entry = {"spectrl2": model.to_json()}
        for name, (got, stderr, expected) in components(reference, model).items():
            agreed = agreement(got, stderr, expected, TOLERANCES[name])
            entry[name] = {"reference": got.tolist(), "stderr": stderr.tolist(), "spectrl2": expected.tolist(),
                           "relative_difference": (got / expected - 1).tolist(), "tolerance": TOLERANCES[name],
                           "score": agreed}
            worst = max(worst, agreed)
        details[f"sun {sun:g}°"] = entry
    tolerances = ", ".join(f"{name} {100 * value:g} %" for name, value in TOLERANCES.items())
    return CheckResult(NAME, f"horizontal irradiance at the ground of a spectral render of {PRESET} (Rec.709, "
                             "360–830 nm, G173 sun) vs pvlib's SPECTRL2 configured to the same atmosphere: "
                             f"global, direct, diffuse; sun {', '.join(f'{s:g}°' for s in suns)}",
                       f"max |ΔE|/(tol·E + 3σ) (tol: {tolerances})", worst, 1.0, details=details)
