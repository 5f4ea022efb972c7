"""Noise floors of the hard skies: haze, twilight and Mars against the clear day.

Run from the repository root::

    .venv/bin/python benchmarks/hard_skies.py                 # the five Cases, fast integrator
    .venv/bin/python benchmarks/hard_skies.py --estimator density --estimator sunlit

Every Case is a 64×32 latlong sky (``--width``, ``--height``), the preset's ground albedo,
``--spp`` 1024 in passes of 64, seed 7, on one Dr.Jit thread, and one aerial Case (``AERIAL``:
the ground and scene shapes) in a perspective camera of that size. Per Case it prints the noise
floor √Σstderr²/√ΣL² over the sky pixels (elevation ≥ 0; every pixel of the aerial view), every channel
(``validate.metrics.rrmse_noise_floor``, the rrmse metric's own floor), the median per-pixel relative standard
error per channel, the worst pixel's, and the render's seconds with their ratio to the clear earth-bruneton
render of the same run (the goal: ≤ 3×).
"""

import argparse
import math
import sys

import numpy as np

from skyref.atmosphere.presets import load_atmosphere
from skyref.scenes.case import Case
from skyref.scenes.projection import pixel_directions
from skyref.scenes.render import compile_kernels, render_case
from skyref.scenes.suite import aerial_suite_case
from skyref.validate.masks import elevation
from skyref.validate.metrics import rrmse_noise_floor

#: (label, preset, turbidity, sun elevation (deg), the noise-floor goal or None); "aerial" is
#: the suite's aerial representative (``AERIAL``) in a camera of ``--width``×``--height``.
CASES = [
    ("earth-bruneton (clear)", "earth-bruneton", None, 20.0, None),
    ("earth-preetham T = 5", "earth-preetham", 5.0, 20.0, 0.02),
    ("earth-preetham T = 10", "earth-preetham", 10.0, 20.0, 0.05),
    ("earth-bruneton, sun -4 (twilight)", "earth-bruneton", None, -4.0, 0.025),
    ("mars, sun 2", "mars", None, 2.0, 0.02),
    ("aerial terrain from 2 km, sun 15 left", "aerial", None, 15.0, None),
]
#: The aerial Case: the terrain seen from 2 km, earth-bruneton, the sun 15° up to the left of the view
#: (``scenes.suite.aerial_suite_case``): the ground and shape branches, every pixel scored.
AERIAL = ("terrain", "earth-bruneton", None, 15.0, "left", 2e3)


def hard_case(index: int, width: int, height: int, mode: str) -> tuple[Case, np.ndarray]:
    """CASES[index] as a Case and the mask of its scored pixels.

    Parameters
    ----------
    index : int
        Index in :data:`CASES`.
    width, height : int
        The image's size (pixels).
    mode : str
        "rgb" or "spectral".

    Returns
    -------
    tuple of (Case, numpy.ndarray)
        The Case and its (H, W) bool mask: a sky's elevation ≥ 0; every pixel of the aerial view.
    """
    _, preset, turbidity, sun, _ = CASES[index]
    if preset == "aerial":
        case = aerial_suite_case(*AERIAL, mode, (width, height), 0).case
        return case, np.ones((height, width), dtype=bool)
    case = Case(load_atmosphere(preset, turbidity), math.radians(sun),
                camera={"projection": "latlong", "width": width, "height": height}, mode=mode)
    return case, elevation(pixel_directions(case.camera)[0]) >= 0


def sky_statistics(radiance: np.ndarray, stderr: np.ndarray, sky: np.ndarray) -> dict:
    """Noise floor, median relative stderr per channel and the worst pixel's, over ``sky``.

    Parameters
    ----------
    radiance, stderr : numpy.ndarray
        The render and its standard error, (H, W, 3).
    sky : numpy.ndarray
        (H, W) bool, the scored pixels.

    Returns
    -------
    dict
        {"floor": ``validate.metrics.rrmse_noise_floor``, "median": (3,), "worst"}, dimensionless.
    """
    L, s = radiance[sky], stderr[sky]
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(L > 0, s / L, np.nan)
    return {"floor": rrmse_noise_floor(radiance, stderr, sky),
            "median": np.nanmedian(rel, axis=0), "worst": float(np.nanmax(rel))}


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark (module docstring).

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default: the command line's).

    Returns
    -------
    int
        The exit status: 1 if a Case misses its goal, else 0.
    """
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--width", type=int, default=64)
    parser.add_argument("--height", type=int, default=32)
    parser.add_argument("--spp", type=int, default=1024)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--mode", default="rgb", choices=["rgb", "spectral"])
    parser.add_argument("--integrator", default="fast")
    parser.add_argument("--only", nargs="*", type=int, help="indices of CASES to run (0 = clear is always run)")
    args = parser.parse_args(argv)
    print(f"hard skies: {args.width}x{args.height} latlong, {args.spp} spp, seed {args.seed}, {args.mode}, "
          f"{args.integrator}, one Dr.Jit thread")
    print(f"{'sky':<36} {'floor':>7} {'goal':>6} {'median rel. R/G/B (%)':>22} {'worst':>6} {'s':>6} {'x clear':>7}")
    clear_seconds, ok = None, True
    chosen = [0] + [i for i in (args.only or range(1, len(CASES))) if i != 0]
    for index in chosen:
        label, goal = CASES[index][0], CASES[index][4]
        case, scored = hard_case(index, args.width, args.height, args.mode)
        compile_kernels(case, args.integrator)
        rendered = render_case(case, args.spp, args.integrator, seed=args.seed)
        stats = sky_statistics(rendered.radiance, rendered.stderr, scored)
        seconds = rendered.record["seconds"]
        clear_seconds = clear_seconds or seconds
        met = goal is None or (stats["floor"] <= goal and seconds <= 3 * clear_seconds)
        ok &= met
        median = " / ".join(f"{100 * m:.2f}" for m in stats["median"])
        print(f"{label:<36} {stats['floor']:7.4f} {'' if goal is None else f'{goal:g}':>6} {median:>22} "
              f"{100 * stats['worst']:5.0f}% {seconds:6.1f} {seconds / clear_seconds:7.2f}"
              f"{'' if met else '  NOT MET'}", flush=True)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
