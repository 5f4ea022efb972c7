"""Check: the fast integrator against Mitsuba's stock ``volpathmis``, per pixel, over a sky image.

Both render the same latlong sky (``rgb`` mode, earth-bruneton over a black ground, sun 20°,
``MAX_DEPTH`` 4: up to three scattering events, so both estimate the same truncated sum) with our
medium, phase function, ground mesh and sensor; each in 16 passes, whose spread gives a per-pixel
standard error (``scenes.render``). Per compared pixel z = (fast − stock)/√(σ_fast² + σ_stock²).

Compared pixels (``compared``): lit in every channel in both images, in the rows wholly above the
horizon. The rows below it are left out: there volpathmis's estimate of the faint air between the
observer and the black ground is so heavy-tailed that its pass spread understates its error where it
misses the rare bright paths. So is the first row below the horizon: the
observer at 2 m sees sky down to a 0.045° dip, a sliver of the row that few samples hit and that
carries most of its radiance, so both integrators' pass means are heavy-tailed there.

Each σ² is estimated from the spread of 16 passes, so z is not normal but Student-t with the
Welch–Satterthwaite degrees of freedom ν = (σ_f² + σ_s²)²/(σ_f⁴/15 + σ_s⁴/15), 15 ≤ ν ≤ 30
(``welch_dof``; Welch 1947): E[z²] = ν/(ν − 2) ≈ 1.1, so Σ z² would read ~10 % high against χ².
Each z is therefore mapped
to the normal score of the same tail probability, u = Φ⁻¹(F_t,ν(z)) (``normal_scores``), and the
statistic is χ² = Σ u², χ²-distributed with one degree of freedom per value. It is taken over the
green channel only: the three channels share every path, so their z are nearly one number, not
three independent draws. The figure is χ²/dof; the tolerance the χ²/dof whose upper tail is
``P_VALUE`` = 1e-3 for that dof (``chi_square_limit``), i.e. the check passes when p > 1e-3.
``details`` give p, dof, the raw Σ z²/dof and the largest |z|.

Quick: 16×8 pixels (64 compared), 1024 and 16384 spp; full: 32×16 (256 compared), the same spp:
the same power against a uniform bias, finer against a local one (e.g. around the sun).
"""

import math

import numpy as np
from scipy.stats import chi2, norm
from scipy.stats import t as student_t

from skyref.atmosphere import load_atmosphere
from skyref.scenes.case import Case
from skyref.validate.checks.result import CheckResult

NAME = "integrators-chi2"
PRESET = "earth-bruneton"
SUN_ELEVATION_DEG = 20.0
#: Path depth of both integrators: up to three scattering events, so both estimate the same truncated sum.
MAX_DEPTH = 4
#: Passes per render, whose spread gives the per-pixel standard error (ν ≥ PASSES − 1 = 15).
PASSES = 16
#: The check fails below this p-value: one false alarm in a thousand runs.
P_VALUE = 1e-3
#: (width, height, fast spp, volpathmis spp) per variant.
VARIANTS = {"quick": (16, 8, 1024, 16384), "full": (32, 16, 1024, 16384)}
#: The channel of the χ² (module docstring): G.
CHANNEL = 1


def sky_case(width: int, height: int) -> Case:
    """The compared sky: PRESET over a black ground, sun at SUN_ELEVATION_DEG, a latlong camera.

    Parameters
    ----------
    width, height : int
        The latlong image's size (pixels).

    Returns
    -------
    Case
        The rgb Case.
    """
    return Case(load_atmosphere(PRESET).with_albedo(0.0), math.radians(SUN_ELEVATION_DEG),
                camera={"projection": "latlong", "width": width, "height": height})


def rendered(case: Case, integrator: str, spp: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Radiance and standard error of ``integrator`` at depth MAX_DEPTH in PASSES passes.

    Parameters
    ----------
    case : Case
        The Case.
    integrator : str
        "fast" or a Mitsuba integrator ("volpathmis").
    spp : int
        Samples per pixel, a multiple of PASSES.
    seed : int
        Random seed.

    Returns
    -------
    tuple of numpy.ndarray
        (radiance, stderr), each (H, W, 3) in the Case's units.
    """
    from skyref.scenes.render import render_case

    result = render_case(case, spp, integrator, max_depth=MAX_DEPTH, seed=seed, pass_spp=spp // PASSES)
    return result.radiance, result.stderr


def compared(fast: np.ndarray, stock: np.ndarray) -> np.ndarray:
    """Mask of the compared pixels of a latlong image of even height (module docstring).

    Lit in every channel in both images, in the rows above the horizon.

    Parameters
    ----------
    fast, stock : numpy.ndarray
        The two integrators' radiance, (H, W, 3).

    Returns
    -------
    numpy.ndarray
        (H, W) bool.
    """
    mask = np.all((fast > 0) & (stock > 0), axis=-1)
    mask[fast.shape[0] // 2:] = False
    return mask


def z_scores(fast: np.ndarray, fast_err: np.ndarray, stock: np.ndarray, stock_err: np.ndarray,
             mask: np.ndarray) -> np.ndarray:
    """z-scores z = (fast − stock)/√(σ_fast² + σ_stock²) on the ``mask`` (``compared``) pixels.

    Parameters
    ----------
    fast, fast_err, stock, stock_err : numpy.ndarray
        Radiance and standard error of each integrator, (H, W, 3), same units.
    mask : numpy.ndarray
        (H, W) bool, the compared pixels.

    Returns
    -------
    numpy.ndarray
        z, dimensionless, (N, 3) for the N pixels of the mask.
    """
    return ((fast - stock) / np.hypot(fast_err, stock_err))[mask]


def welch_dof(fast_err: np.ndarray, stock_err: np.ndarray, passes: int = PASSES) -> np.ndarray:
    """Welch–Satterthwaite degrees of freedom ν = (σ_f² + σ_s²)²/((σ_f⁴ + σ_s⁴)/(passes − 1)).

    The degrees of freedom of the sum of two variances each estimated from ``passes`` passes (Welch
    1947, Biometrika 34, 28).

    Parameters
    ----------
    fast_err, stock_err : numpy.ndarray
        The standard errors σ_f, σ_s, same shape and units.
    passes : int
        Passes behind each estimate.

    Returns
    -------
    numpy.ndarray
        ν, the shape of the inputs.
    """
    fast_var, stock_var = fast_err ** 2, stock_err ** 2
    return (fast_var + stock_var) ** 2 * (passes - 1) / (fast_var ** 2 + stock_var ** 2)


def normal_scores(z: np.ndarray, dof: np.ndarray) -> np.ndarray:
    """Normal scores u = Φ⁻¹(F_t,ν(z)).

    The standard normal value with the tail probability that z has under Student's t with ``dof``
    degrees of freedom (computed from the upper tail, sign restored).

    Parameters
    ----------
    z : numpy.ndarray
        Student-t values.
    dof : numpy.ndarray
        Their degrees of freedom ν, same shape.

    Returns
    -------
    numpy.ndarray
        u, the shape of ``z``.
    """
    return np.sign(z) * norm.isf(student_t.sf(np.abs(z), dof))


def chi_square(z: np.ndarray) -> tuple[float, int, float]:
    """χ² statistic of standard normal values, with its degrees of freedom and p-value.

    Parameters
    ----------
    z : numpy.ndarray
        Standard normal values under the null hypothesis, 1-D.

    Returns
    -------
    tuple of (float, int, float)
        (χ² = Σ z², dof = their count, p = P(χ²_dof ≥ χ²)).
    """
    statistic = float(np.sum(z ** 2))
    return statistic, z.size, float(chi2.sf(statistic, z.size))


def chi_square_limit(dof: int) -> float:
    """The χ²/dof above which p < P_VALUE for ``dof`` degrees of freedom.

    Parameters
    ----------
    dof : int
        Degrees of freedom.

    Returns
    -------
    float
        The limit on χ²/dof.
    """
    return float(chi2.isf(P_VALUE, dof)) / dof


def result(z: np.ndarray, welch: np.ndarray, details: dict) -> CheckResult:
    """The check's record from the z-scores of the compared pixels.

    Parameters
    ----------
    z : numpy.ndarray
        z-scores (N, 3) of the compared pixels (``z_scores``).
    welch : numpy.ndarray
        Their ``welch_dof``, (N, 3).
    details : dict
        Entries that open the record's ``details``.

    Returns
    -------
    CheckResult
        χ²/dof of the green channel's normal scores against ``chi_square_limit``.
    """
    statistic, dof, p = chi_square(normal_scores(z[:, CHANNEL], welch[:, CHANNEL]))
    details = {**details, "pixels": dof, "chi2": statistic, "dof": dof, "p_value": p,
               "raw_chi2_per_dof": float(np.mean(z[:, CHANNEL] ** 2)), "min_welch_dof": float(welch.min()),
               "max_abs_z": float(np.abs(z).max()), "mean_z": float(z[:, CHANNEL].mean())}
    return CheckResult(NAME, f"fast integrator vs Mitsuba's volpathmis (same medium, phase, ground, sensor): per-pixel "
                             f"χ² over a latlong sky, {PRESET}, black ground, sun {SUN_ELEVATION_DEG:g}°, "
                             f"max_depth {MAX_DEPTH}, green channel",
                       "χ²/dof", statistic / dof, chi_square_limit(dof), details=details)


def check(variant: str) -> CheckResult:
    """Check record of the fast integrator against volpathmis on one sky (module docstring).

    Parameters
    ----------
    variant : str
        "quick" or "full" (:data:`VARIANTS`).

    Returns
    -------
    CheckResult
        χ²/dof against its p = 1e-3 point.
    """
    width, height, fast_spp, stock_spp = VARIANTS[variant]
    case = sky_case(width, height)
    fast, fast_err = rendered(case, "fast", fast_spp, seed=1)
    stock, stock_err = rendered(case, "volpathmis", stock_spp, seed=2)
    mask = compared(fast, stock)
    details = {"image": f"{width}x{height} latlong", "fast_spp": fast_spp, "volpathmis_spp": stock_spp,
               "max_relative_stderr": float(np.max(np.hypot(fast_err, stock_err)[mask] / stock[mask]))}
    return result(z_scores(fast, fast_err, stock, stock_err, mask), welch_dof(fast_err, stock_err)[mask], details)
