"""What the standard suite costs: time per class of Case to the suite's precision.

Run from the repository root::

    .venv/bin/python benchmarks/suite_cost.py                          # 10 pilots, 256 spp
    .venv/bin/python benchmarks/suite_cost.py --workers 8 32 128 --cores 2
    .venv/bin/python benchmarks/suite_cost.py --quick --classes mars   # smoke test: 64-spp rgb pilots

Every Case of ``skyref.scenes.suite.standard_suite()`` (485) falls in one class (``case_class``):
``aerial`` (an aerial scene), ``mars`` (the mars preset), ``twilight`` (an Earth preset, sun below
the horizon), ``haze`` (earth-preetham at turbidity 5 or 10, sun ≥ 0) or ``clear`` (earth-bruneton
and earth-preetham T = 2 with the sun ≥ 0, the black-ground Cases included), each in rgb or
spectral mode. Each (class, mode) is measured on one representative Case of the suite itself
(``REPRESENTATIVES``): clear earth-bruneton and haze earth-preetham T = 5 at sun 20°, twilight
earth-bruneton at −4°, Mars at 2°, all from 2 m in the suite's 128×64 latlong; aerial the terrain
from 2 km, sun 15° to the left, earth-bruneton, in its suite camera (128×64 perspective). Haze at
T = 10 has a higher noise floor than its T = 5 representative at equal samples (``benchmarks/hard_skies.py``),
so the haze rows are a lower bound.

A pilot per representative: the ``fast`` integrator's kernels compiled first with a throw-away
pass of the pilot's pass size (``scenes.render.compile_kernels``; for an aerial Case with the
integrator's AOVs, which the suite renders it with, ``validate.cache.render_completion``), then
``render_case(case, --spp, "fast", seed=7)`` on one Dr.Jit thread; its time is the render
record's seconds (scene build and passes). The columns:

- ``Cases``: the suite's Cases of the class and mode.
- ``pilot s``: the pilot's seconds at ``--spp`` (default 256).
- ``floor``: the pilot's noise floor √Σstderr²/√ΣL² over the pixels a reference is scored on
  (``validate.masks``: ``sky``, elevation ≥ 0, for a sky Case; ``all``, every view pixel, for an
  aerial one), every channel (``validate.metrics.rrmse_noise_floor``, as ``benchmarks/hard_skies.py``).
- ``spp``: the samples per pixel to reach the suite's precision, the noise floor of the clear rgb
  representative at the suite's own budget (``SuiteCase.spp``, 256): the floor falls as 1/√spp, so
  spp = pilot spp × (floor/target)², rounded up to the passes the renderer runs
  (``scenes.render.pass_plan``: whole passes of ``DEFAULT_PASS_SPP``); clear rgb needs 256 by
  definition.
- ``s/Case``: the representative's seconds at that spp, pilot seconds × spp / pilot spp.
- ``class h``: the class's hours on one core: each Case its representative's seconds scaled by its
  pixel count (the suite's skies are 128×64 latlong and 128×128 fisheye, its aerial Cases the
  512×32 distance ladder and the 128×64 terrain).

Then the suite's totals: core-hours, and the wall-clock hours on one machine running one render
per core (``--cores``, default 2: two renders at a time) and on a Dask cluster of N one-thread
workers (``--workers``, default 8 32 128), each as the ideal total/N and as the schedule of whole
Cases (``skyref suite --scheduler`` sends each missing reference to a worker) longest first to the
least loaded worker. Not included: Dr.Jit's kernel compilation on each worker, the transfers, and
the slowdown of two renders sharing one machine's memory bandwidth. With ``--classes``/``--modes``
only the measured cells count, and the totals say how many of the 485 Cases they cover.
"""

import argparse
import heapq
import math
import sys

import numpy as np

from skyref.scenes.case import Case
from skyref.scenes.projection import pixel_directions
from skyref.scenes.render import MIN_PASSES, compile_kernels, pass_plan, render_case
from skyref.scenes.suite import SuiteCase, aerial_case_id, atmosphere_name, case_id, standard_suite
from skyref.validate.masks import masks
from skyref.validate.metrics import rrmse_noise_floor

#: The classes of Case (module docstring).
CLASSES = ("clear", "haze", "twilight", "mars", "aerial")
#: The render modes measured.
MODES = ("rgb", "spectral")
#: The sky presets (``suite.atmosphere_name``) of the ``haze`` class.
HAZE = {atmosphere_name("earth-preetham", t) for t in (5.0, 10.0)}
#: class → the case id, given the mode, of its representative in the standard suite.
REPRESENTATIVES = {
    "clear": lambda mode: case_id("earth-bruneton", None, 20.0, 2.0, "latlong", mode),
    "haze": lambda mode: case_id("earth-preetham", 5.0, 20.0, 2.0, "latlong", mode),
    "twilight": lambda mode: case_id("earth-bruneton", None, -4.0, 2.0, "latlong", mode),
    "mars": lambda mode: case_id("mars", None, 2.0, 2.0, "latlong", mode),
    "aerial": lambda mode: aerial_case_id("terrain", "earth-bruneton", None, 15.0, "left", 2e3, mode),
}
#: The pilots' random seed.
SEED = 7


def case_class(suite_case: SuiteCase) -> str:
    """The class of a suite Case (module docstring).

    Parameters
    ----------
    suite_case : SuiteCase
        The Case.

    Returns
    -------
    str
        One of :data:`CLASSES`.
    """
    case = suite_case.case
    if case.scene is not None:
        return "aerial"
    if case.atmosphere.name == "mars":
        return "mars"
    if case.sun_elevation < 0:
        return "twilight"
    return "haze" if suite_case.case_id.split("_")[0] in HAZE else "clear"


def pixels(case: Case) -> int:
    """The pixel count of ``case``'s camera."""
    return case.camera["width"] * case.camera["height"]


def scored_pixels(case: Case) -> np.ndarray:
    """The pixels a reference of ``case`` is scored on (``validate.masks``: sky, or all for aerial).

    Parameters
    ----------
    case : Case
        The Case.

    Returns
    -------
    numpy.ndarray
        (H, W) bool.
    """
    directions, valid = pixel_directions(case.camera)
    return masks(directions, case.sun_direction, valid)["sky" if case.scene is None else "all"]


def pilot(case: Case, spp: int) -> tuple[float, float]:
    """Seconds and noise floor of a ``spp`` render of ``case`` after its kernels are compiled.

    Parameters
    ----------
    case : Case
        The representative Case.
    spp : int
        Samples per pixel.

    Returns
    -------
    tuple of (float, float)
        (seconds, ``validate.metrics.rrmse_noise_floor`` over ``scored_pixels``).
    """
    aovs = case.scene is not None  # the suite renders aerial references with the AOVs
    compile_kernels(case, "fast", pass_spp=pass_plan(spp)[0], aovs=aovs)
    rendered = render_case(case, spp, "fast", seed=SEED, aovs=aovs)
    return rendered.record["seconds"], rrmse_noise_floor(rendered.radiance, rendered.stderr, scored_pixels(case))


def spp_to_target(pilot_spp: int, floor: float, target: float) -> int:
    """The spp, rounded up to the renderer's passes, at which a ``pilot_spp`` floor falls to ``target``.

    Parameters
    ----------
    pilot_spp : int
        The pilot's samples per pixel.
    floor : float
        The pilot's noise floor.
    target : float
        The floor to reach.

    Returns
    -------
    int
        pilot spp × (floor/target)², at least MIN_PASSES, in whole passes (``pass_plan``).
    """
    return sum(pass_plan(max(MIN_PASSES, math.ceil(pilot_spp * (floor / target) ** 2))))


def schedule_hours(seconds: list[float], slots: int) -> float:
    """Hours until ``slots`` one-thread workers finish ``seconds``, each job to the least loaded, longest first.

    Parameters
    ----------
    seconds : list of float
        The jobs' seconds.
    slots : int
        The workers.

    Returns
    -------
    float
        Hours.
    """
    loads = [0.0] * slots
    for s in sorted(seconds, reverse=True):
        heapq.heappush(loads, heapq.heappop(loads) + s)
    return max(loads) / 3600


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark (module docstring).

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default: the command line's).

    Returns
    -------
    int
        The exit status, 0.
    """
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--spp", type=int, default=None, help="pilot samples per pixel (default 256; quick 64)")
    parser.add_argument("--classes", nargs="+", default=list(CLASSES), choices=CLASSES,
                        help="classes to measure (clear rgb, which sets the target, always is)")
    parser.add_argument("--modes", nargs="+", default=None, choices=MODES, help="default both; quick rgb")
    parser.add_argument("--cores", type=int, default=2, help="renders at a time on one machine")
    parser.add_argument("--workers", nargs="+", type=int, default=[8, 32, 128], help="Dask cluster sizes")
    parser.add_argument("--quick", action="store_true", help="64-spp pilots, rgb only (a smoke test)")
    args = parser.parse_args(argv)
    pilot_spp = args.spp or (64 if args.quick else 256)
    modes = args.modes or (["rgb"] if args.quick else list(MODES))

    suite = standard_suite()
    by_id = {c.case_id: c for c in suite}
    members = {(k, m): [c for c in suite if case_class(c) == k and c.case.mode == m] for k in CLASSES for m in MODES}
    counts = {cell: len(cases) for cell, cases in members.items()}
    print(f"standard suite: {len(suite)} Cases; per class rgb/spectral: "
          + ", ".join(f"{k} {counts[k, 'rgb']}/{counts[k, 'spectral']}" for k in CLASSES)
          + f" (sum {sum(counts.values())})")
    cells = [("clear", "rgb")] + [(k, m) for k in args.classes for m in modes if (k, m) != ("clear", "rgb")]
    suite_spp = by_id[REPRESENTATIVES["clear"]("rgb")].spp
    print(f"pilots: fast, {pilot_spp} spp, seed {SEED}, one Dr.Jit thread; target: the clear rgb floor at "
          f"{suite_spp} spp" + (" [--quick]" if args.quick else ""))
    print(f"{'class':<9} {'mode':<8} {'Cases':>5} {'representative':<56} {'pilot s':>7} {'floor':>7} "
          f"{'spp':>6} {'s/Case':>8} {'class h':>8}")
    target, seconds = None, []
    for k, mode in cells:
        rep = by_id[REPRESENTATIVES[k](mode)]
        pilot_seconds, floor = pilot(rep.case, pilot_spp)
        target = target or floor * math.sqrt(pilot_spp / suite_spp)
        spp = spp_to_target(pilot_spp, floor, target)
        per_case = pilot_seconds * spp / pilot_spp
        cell = [per_case * pixels(c.case) / pixels(rep.case) for c in members[k, mode]]
        seconds += cell
        print(f"{k:<9} {mode:<8} {len(cell):>5} {rep.case_id:<56} {pilot_seconds:7.1f} {floor:7.4f} "
              f"{spp:>6} {per_case:8.1f} {sum(cell) / 3600:8.3f}", flush=True)
    total = sum(seconds) / 3600
    print(f"\nsuite: {len(seconds)} of {len(suite)} Cases measured, {total:.2f} core-hours "
          f"(target floor {target:.4f}); wall-clock hours, ideal total/N and scheduled per Case:")
    for label, n in [(f"one machine, {args.cores} renders at a time", args.cores)] + [
            (f"Dask, {w} one-thread workers", w) for w in args.workers]:
        print(f"  {label:<36} {total / n:8.3f} {schedule_hours(seconds, n):8.3f}")
    print("not included: Dr.Jit kernel compilation on each worker, transfers")
    return 0


if __name__ == "__main__":
    sys.exit(main())
