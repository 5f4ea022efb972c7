"""Check: the fast integrator against Mitsuba's stock ``volpathmis``, per pixel, over the hard skies.

``integrators-chi2``'s statistic (``validate.checks.integrators``: its compared pixels, Student-t
z-scores, Welch–Satterthwaite ν, normal scores, χ² over the green channel, p > 1e-3) on latlong
images of the three skies where multiple scattering carries most of the light (``SKIES``, those of
``tests/plugins/test_fast.py``'s per-view ``HARD_SKIES``): thick haze (earth-preetham, turbidity 5,
sun 20°), twilight (earth-bruneton, sun −4°: most of each camera ray in the planet's shadow) and
Mars's dust at a low sun (2°). Each over a black ground (``with_albedo(0.0)``), ``MAX_DEPTH`` 4,
``rgb``, 16 passes per render.

The normal scores of the three skies are pooled into one χ², dof = the compared pixels of all
three; the figure is χ²/dof, the tolerance its p = 1e-3 point (``chi_square_limit``), so the check
passes when p > 1e-3. ``details`` give the pooled p and raw Σ z²/dof, the spp, and per sky its
pixels, χ²/dof, max |z|, mean z (green) and the largest relative standard error of the
difference, √(σ_f² + σ_s²)/stock.

Sizes (``VARIANTS``): quick renders 8×4 images (the 2 rows above the horizon: 16 compared pixels
per sky, 48 pooled) with the samples the per-view test needs (fast 1024 spp; volpathmis 16384 in
haze, 65536 in twilight and on Mars); full 16×8 (the 4 rows above the horizon: 64 per sky, 192
pooled) with twice the volpathmis samples. volpathmis's noise sets the power. At quick,
√(σ_f² + σ_s²)/stock is typically 4 % in haze, 9 % in twilight and 3 % on Mars, so quick cannot buy
a 3 % bias within its budget (noncentrality 30: detected with probability 0.33). It detects a 4 %
bias with probability 0.85 and a 5 % one with probability 0.99 (the bias its test shows failing).
Full (noncentrality 234 for 3 %) detects 2 % with probability 0.91, and 3 %.
"""

import math

import numpy as np

from skyref.atmosphere import load_atmosphere
from skyref.scenes.case import Case
from skyref.validate.checks.integrators import (CHANNEL, MAX_DEPTH, PASSES, chi_square, chi_square_limit, compared,
                                                normal_scores, rendered, welch_dof, z_scores)
from skyref.validate.checks.result import CheckResult

NAME = "integrators-chi2-hard"
#: name → (preset, turbidity or None for the preset's own, sun elevation (deg)).
SKIES = {"haze": ("earth-preetham", 5.0, 20.0), "twilight": ("earth-bruneton", None, -4.0),
         "mars": ("mars", None, 2.0)}
#: (width, height, fast spp, {sky: volpathmis spp}) per variant.
VARIANTS = {"quick": (8, 4, 1024, {"haze": 16384, "twilight": 65536, "mars": 65536}),
            "full": (16, 8, 1024, {"haze": 32768, "twilight": 131072, "mars": 131072})}

#: A sky's renders: (fast, fast stderr, stock, stock stderr), each (H, W, 3).
Renders = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def sky_case(sky: str, width: int, height: int) -> Case:
    """The hard sky ``sky`` of ``SKIES`` over a black ground, seen by a latlong camera.

    Parameters
    ----------
    sky : str
        A key of :data:`SKIES`.
    width, height : int
        The latlong image's size (pixels).

    Returns
    -------
    Case
        The rgb Case.
    """
    preset, turbidity, sun_elevation = SKIES[sky]
    return Case(load_atmosphere(preset, turbidity).with_albedo(0.0), math.radians(sun_elevation),
                camera={"projection": "latlong", "width": width, "height": height})


def render_skies(variant: str) -> dict[str, Renders]:
    """Every sky of ``SKIES`` rendered by both integrators at ``variant``'s size and spp.

    Parameters
    ----------
    variant : str
        "quick" or "full" (:data:`VARIANTS`).

    Returns
    -------
    dict
        sky → its :data:`Renders` (sr⁻¹ per unit top-of-atmosphere irradiance).
    """
    width, height, fast_spp, stock_spp = VARIANTS[variant]
    images = {}
    for sky in SKIES:
        case = sky_case(sky, width, height)
        images[sky] = (*rendered(case, "fast", fast_spp, seed=1), *rendered(case, "volpathmis", stock_spp[sky], seed=2))
    return images


def result(images: dict[str, Renders], details: dict, bias: float = 1.0) -> CheckResult:
    """The check's record from the renders of each sky (``render_skies``).

    Parameters
    ----------
    images : dict
        sky → its :data:`Renders`.
    details : dict
        Entries that open the record's ``details`` (the image size, passes and spp).
    bias : float
        Factor on the fast images (1.0 for the check itself; its test takes 1.05 to show the check's
        power on the same renders), dimensionless.

    Returns
    -------
    CheckResult
        The pooled χ²/dof against its p = 1e-3 point.
    """
    scores, raw, skies = [], [], {}
    for sky, (fast, fast_err, stock, stock_err) in images.items():
        mask = compared(fast, stock)
        z = z_scores(bias * fast, fast_err, stock, stock_err, mask)
        u = normal_scores(z[:, CHANNEL], welch_dof(fast_err, stock_err)[mask][:, CHANNEL])
        scores.append(u)
        raw.append(z[:, CHANNEL])
        skies[sky] = {"pixels": int(mask.sum()), "chi2_per_dof": float(np.mean(u ** 2)),
                      "max_abs_z": float(np.abs(z).max()), "mean_z": float(z[:, CHANNEL].mean()),
                      "max_relative_stderr": float(np.max(np.hypot(fast_err, stock_err)[mask] / stock[mask]))}
    statistic, dof, p = chi_square(np.concatenate(scores))
    details = {**details, "pixels": dof, "chi2": statistic, "dof": dof, "p_value": p,
               "raw_chi2_per_dof": float(np.mean(np.concatenate(raw) ** 2)), "skies": skies}
    return CheckResult(NAME, f"fast integrator vs Mitsuba's volpathmis (same medium, phase, ground, sensor): per-pixel "
                             f"χ² pooled over latlong skies of haze (earth-preetham T = 5, sun 20°), twilight "
                             f"(earth-bruneton, sun −4°) and Mars (sun 2°), black ground, "
                             f"max_depth {MAX_DEPTH}, green channel",
                       "χ²/dof", statistic / dof, chi_square_limit(dof), details=details)


def check(variant: str) -> CheckResult:
    """Check record of the fast integrator against volpathmis over the hard skies (module docstring).

    Parameters
    ----------
    variant : str
        "quick" or "full" (:data:`VARIANTS`).

    Returns
    -------
    CheckResult
        The pooled χ²/dof against its p = 1e-3 point.
    """
    width, height, fast_spp, stock_spp = VARIANTS[variant]
    details = {"image": f"{width}x{height} latlong", "passes": PASSES, "fast_spp": fast_spp,
               "volpathmis_spp": dict(stock_spp)}
    return result(render_skies(variant), details)
