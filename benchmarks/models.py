"""How fast each sky model is: its precomputation, then a 256×128 sky and a 256×128 aerial image per frame.

Run from the repository root::

    .venv/bin/python benchmarks/models.py [--repeats N] [--model NAME ...] [--mode rgb|spectral ...] [--strict]

For every registered model (``skyref.validate.registry.model_names``), in each mode (rgb and
spectral by default):

- ``precomputation`` (models with tables, ``model.tables(case)``: Bruneton 2017, Hillaire 2020):
  a cold build, with ``$SKYREF_TABLES`` pointed at a fresh empty folder and the tables the model
  modules keep in memory forgotten (:func:`forget_tables_in_memory`), then the same tables read
  back from that disk cache. Goal: the cold build within 30 s.
- ``sky``: ``sky_radiance(case, directions)`` on all 256×128 pixel directions of a latlong
  ``earth-bruneton`` Case (sun 30° above the horizon, observer at 2 m); the lower half of the
  image is below the horizon, as in a reference. A model that does not cover that Case
  (Preetham 1999: the Bruneton aerosol is outside its turbidity range) is timed on the same Case
  over ``earth-preetham`` at turbidity 3 instead, and the line says so.
- ``aerial`` (models with the "aerial" capability): ``aerial_perspective(case, directions,
  distance)`` on the same 256×128 directions, the distance growing geometrically from 100 m
  (left column) to 50 km (right column).
- A model that fits itself to a reference (``needs_reference``: fog-best-fit) is timed on its
  fit to a synthetic image plus the evaluation of the fitted model.

Per-frame times come after the model's tables are in memory. Every call is a new frame: the sun
rises by :data:`FRAME_STEP_DEG` per call, so what a model builds per frame (Hillaire's sky-view
LUT and aerial-perspective froxels, which depend on the sun) is built in every call, as in a
game with a moving sun. ``first`` is the first frame in this process (with anything else built
on first use: caches, Dr.Jit kernels), ``best`` the fastest of ``--repeats`` further frames.
Machines are noisy, so every time is also printed as a ratio to a baseline measured in the
same process: computing the 256×128 latlong pixel directions themselves
(``scenes.projection.pixel_directions``, best of 20), a trivial numpy job of the same size.
Goal per frame (the ``best`` time): 1 s per image, 5 s for Hosek–Wilkie 2012, whose evaluation
includes a Mitsuba render. Missed goals are flagged and listed at the end; ``--strict`` also
makes the exit status 1 then.
"""

import argparse
import math
import os
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any, Callable

import numpy as np

from skyref.atmosphere.models import bruneton, hillaire
from skyref.validate.registry import get_model, model_names
from skyref.atmosphere.models.base import AERIAL, SKY, NotCovered
from skyref.atmosphere.models.fog import EXP
from skyref.atmosphere.presets import load_atmosphere
from skyref.scenes.case import MODES, Case
from skyref.scenes.projection import pixel_directions

#: Size of every timed image (pixels).
WIDTH, HEIGHT = 256, 128
#: The sun's elevation in frame 0 (deg).
SUN_ELEVATION_DEG = 30.0
#: The sun rises this much per frame (deg), so each frame rebuilds what depends on the sun.
FRAME_STEP_DEG = 0.1
#: The aerial image's distances (m), from the left column to the right, growing geometrically.
DISTANCE_RANGE_M = (100.0, 50_000.0)
#: Goal for a model's cold table build (s).
PRECOMPUTATION_GOAL_S = 30.0
#: Goal per frame, the best time (s).
FRAME_GOAL_S = 1.0
#: Per-model goals per frame (s): Hosek–Wilkie 2012's evaluation includes a Mitsuba render.
FRAME_GOALS_S = {"hosek-wilkie-2012": 5.0}
#: Runs of the baseline, of which the fastest counts.
BASELINE_REPEATS = 20
HEADER = f"{'model':<22} {'mode':<8} {'what':<7} {'first s':>8} {'x':>7} {'best s':>8} {'x':>7} {'goal':>6}  verdict"


def case_for(mode: str, atmosphere: str = "earth-bruneton", turbidity: float | None = None) -> Case:
    """The timed latlong Case: sun at SUN_ELEVATION_DEG, observer at 2 m.

    Parameters
    ----------
    mode : str
        "rgb" or "spectral".
    atmosphere : str
        The preset.
    turbidity : float, optional
        The preset's turbidity.

    Returns
    -------
    Case
        The Case, WIDTH × HEIGHT pixels.
    """
    return Case(load_atmosphere(atmosphere, turbidity), math.radians(SUN_ELEVATION_DEG),
                camera={"projection": "latlong", "width": WIDTH, "height": HEIGHT}, mode=mode)


def frame(case: Case, index: int) -> Case:
    """Frame ``index`` of a moving sun: ``case`` with the sun ``index``·FRAME_STEP_DEG higher.

    Parameters
    ----------
    case : Case
        Frame 0.
    index : int
        The frame.

    Returns
    -------
    Case
        The frame's Case.
    """
    return replace(case, sun_elevation=case.sun_elevation + math.radians(index * FRAME_STEP_DEG))


def seconds(job: Callable[[], Any]) -> float:
    """Wall-clock time (s) of one run of ``job``.

    Parameters
    ----------
    job : callable
        Called with no argument.

    Returns
    -------
    float
        Seconds.
    """
    start = time.perf_counter()
    job()
    return time.perf_counter() - start


def best_of(job: Callable[[], Any], repeats: int) -> float:
    """The fastest of ``repeats`` runs of ``job`` (s).

    Parameters
    ----------
    job : callable
        Called with no argument.
    repeats : int
        Runs.

    Returns
    -------
    float
        Seconds.
    """
    return min(seconds(job) for _ in range(repeats))


def timed_frames(job: Callable[[int], Any], repeats: int) -> tuple[float, float]:
    """Seconds of frame 0 and the fastest of frames 1 … ``repeats``.

    Parameters
    ----------
    job : callable
        ``job(k)`` renders frame k.
    repeats : int
        Frames after the first.

    Returns
    -------
    tuple of (float, float)
        (first, best), s.
    """
    first = seconds(lambda: job(0))
    return first, min(seconds(lambda: job(k)) for k in range(1, repeats + 1))


def forget_tables_in_memory() -> None:
    """Empty the in-memory caches of the models' tables.

    Bruneton's table cache and Hillaire's sun-independent tables, sky-view LUTs and froxels
    (``functools.lru_cache``).
    """
    bruneton._MEMORY.clear()
    for cached in (hillaire.model_tables, hillaire._sky_view_lut, hillaire._aerial_volume):
        cached.cache_clear()


def precomputation(model: Any, case: Case, folder: Path) -> tuple[float, float]:
    """Seconds of the cold build of ``model.tables(case)`` and of its read back from the disk cache.

    Parameters
    ----------
    model : object
        A model with tables.
    case : Case
        The Case.
    folder : Path
        The disk cache ``$SKYREF_TABLES``, empty.

    Returns
    -------
    tuple of (float, float)
        (cold build, read back from the disk cache), s.
    """
    os.environ["SKYREF_TABLES"] = str(folder)
    forget_tables_in_memory()
    cold = seconds(lambda: model.tables(case))
    forget_tables_in_memory()
    return cold, seconds(lambda: model.tables(case))


def synthetic_sky(case: Case, directions: np.ndarray) -> np.ndarray:
    """A smooth, sun-dependent sky for the fitted fog: default exp fog brightened toward the sun.

    Parameters
    ----------
    case : Case
        The Case.
    directions : numpy.ndarray
        (H, W, 3) unit view directions.

    Returns
    -------
    numpy.ndarray
        (H, W, 3) radiance in the Case's units.
    """
    with np.errstate(invalid="ignore"):
        glow = 1.0 + 2.0 * np.clip(directions @ case.sun_direction, 0.0, None)[..., None] ** 8
    return EXP.sky_radiance(case, directions) * glow


def synthetic_aerial(case: Case, directions: np.ndarray, distance: np.ndarray, surface: np.ndarray) -> np.ndarray:
    """A synthetic aerial image.

    A grey surface seen through the default exp fog, its in-scatter brightened toward the sun.

    Parameters
    ----------
    case : Case
        The Case.
    directions : numpy.ndarray
        (H, W, 3) unit view directions.
    distance : numpy.ndarray
        (H, W) distances (m).
    surface : numpy.ndarray
        (H, W, 3) surface radiance, the Case's units.

    Returns
    -------
    numpy.ndarray
        (H, W, 3) radiance in the Case's units.
    """
    transmittance, inscatter = EXP.aerial_perspective(case, directions, distance)
    glow = 1.0 + 2.0 * np.clip(directions @ case.sun_direction, 0.0, None)[..., None] ** 8
    return surface * transmittance + inscatter * glow


def sky_job(model: Any, case: Case, directions: np.ndarray) -> Callable[[int], Any]:
    """The sky of frame k (the fitted fog: fitted to a synthetic sky of ``case``, then evaluated).

    Parameters
    ----------
    model : object
        A sky model.
    case : Case
        The Case.
    directions : numpy.ndarray
        (H, W, 3) unit view directions.

    Returns
    -------
    callable
        ``job(k)``.
    """
    if getattr(model, "needs_reference", False):
        reference = synthetic_sky(case, directions)
        return lambda k: model.fitted_to(reference, case, directions).sky_radiance(frame(case, k), directions)
    return lambda k: model.sky_radiance(frame(case, k), directions)


def aerial_job(model: Any, case: Case, directions: np.ndarray, distance: np.ndarray) -> Callable[[int], Any]:
    """The aerial perspective of frame k (the fitted fog: fitted to a synthetic aerial image first).

    Parameters
    ----------
    model : object
        A model with aerial perspective.
    case : Case
        The Case.
    directions : numpy.ndarray
        (H, W, 3) unit view directions.
    distance : numpy.ndarray
        (H, W) distances (m).

    Returns
    -------
    callable
        ``job(k)``.
    """
    if getattr(model, "needs_reference", False):
        surface = np.full(directions.shape, 0.05)
        reference = synthetic_aerial(case, directions, distance, surface)

        def fitted(k: int) -> Any:
            fog = model.fitted_to(reference, case, directions, distance=distance, surface=surface)
            return fog.aerial_perspective(frame(case, k), directions, distance)
        return fitted
    return lambda k: model.aerial_perspective(frame(case, k), directions, distance)


def row(name: str, mode: str, what: str, first: float, best: float, baseline: float, goal: float,
        judged: float, note: str = "") -> str:
    """One line of the table; ``judged`` (s) is the time held against ``goal`` (s).

    Parameters
    ----------
    name, mode, what : str
        The model, the mode and what was timed.
    first, best : float
        The first and the best time (s).
    baseline : float
        The baseline's time (s).
    goal, judged : float
        The goal and the time held against it (s).
    note : str
        A note at the end of the line.

    Returns
    -------
    str
        The line.
    """
    verdict = "met" if judged <= goal else "MISSED"
    return (f"{name:<22} {mode:<8} {what:<7} {first:8.3f} {first / baseline:7.0f} {best:8.3f} "
            f"{best / baseline:7.0f} {goal:5.0f}s  {verdict}" + (f"  [{note}]" if note else ""))


def precomputation_row(model: Any, mode: str, baseline: float, folder: Path, missed: list[str]) -> str:
    """The cold build (first) and the disk read (best) of the model's tables.

    A build over :data:`PRECOMPUTATION_GOAL_S` is appended to ``missed``.

    Parameters
    ----------
    model : object
        A model with tables.
    mode : str
        "rgb" or "spectral".
    baseline : float
        The baseline's time (s).
    folder : Path
        A folder for the disk caches.
    missed : list of str
        The missed goals so far.

    Returns
    -------
    str
        The line.
    """
    cold, disk = precomputation(model, case_for(mode), folder / f"{model.name}-{mode}")
    if cold > PRECOMPUTATION_GOAL_S:
        missed.append(f"{model.name} {mode} tables")
    return row(model.name, mode, "tables", cold, disk, baseline, PRECOMPUTATION_GOAL_S, cold,
               "first: cold build; best: read from the disk cache")


def frame_jobs(model: Any, mode: str) -> list[tuple[str, list[Callable[[int], Any]]]]:
    """(image, [job on the earth-bruneton Case, job on the fallback]) per capability of the model.

    Parameters
    ----------
    model : object
        The model.
    mode : str
        "rgb" or "spectral".

    Returns
    -------
    list of (str, list of callable)
        Per capability its jobs.
    """
    cases = [case_for(mode), case_for(mode, "earth-preetham", 3.0)]
    directions, _ = pixel_directions(cases[0].camera)
    distance = np.broadcast_to(np.geomspace(*DISTANCE_RANGE_M, WIDTH)[None, :], (HEIGHT, WIDTH)).copy()
    jobs = []
    if SKY in model.capabilities:
        jobs.append(("sky", [sky_job(model, case, directions) for case in cases]))
    if AERIAL in model.capabilities:
        jobs.append(("aerial", [aerial_job(model, cases[0], directions, distance)]))
    return jobs


def frame_row(model: Any, mode: str, what: str, candidates: list[Callable[[int], Any]], baseline: float,
              repeats: int, missed: list[str]) -> str:
    """The first and best frame of the first candidate job the model covers.

    A best frame over the model's goal is appended to ``missed``.

    Parameters
    ----------
    model : object
        The model.
    mode, what : str
        The mode and the image ("sky", "aerial").
    candidates : list of callable
        The jobs, in order of preference.
    baseline : float
        The baseline's time (s).
    repeats : int
        Frames after the first.
    missed : list of str
        The missed goals so far.

    Returns
    -------
    str
        The line.
    """
    reasons = []
    for job in candidates:
        try:
            first, best = timed_frames(job, repeats)
            break
        except NotCovered as reason:
            reasons.append(reason.reason)
    else:
        return f"{model.name:<22} {mode:<8} {what:<7} not covered: {'; '.join(reasons)}"
    note = ("fit to a synthetic image + evaluation: a best case" if getattr(model, "needs_reference", False)
            else f"on earth-preetham T=3; earth-bruneton not covered: {reasons[0]}" if reasons else "")
    goal = FRAME_GOALS_S.get(model.name, FRAME_GOAL_S)
    if best > goal:
        missed.append(f"{model.name} {mode} {what}")
    return row(model.name, mode, what, first, best, baseline, goal, best, note)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark (module docstring).

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default: the command line's).

    Returns
    -------
    int
        The exit status: 1 with ``--strict`` if a goal is missed, else 0.
    """
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=3, help="timed frames after the first (default 3)")
    parser.add_argument("--model", action="append", metavar="NAME", help="only these models (repeatable)")
    parser.add_argument("--mode", action="append", choices=MODES, help="only these modes (repeatable; default both)")
    parser.add_argument("--strict", action="store_true", help="exit status 1 if a goal is missed")
    args = parser.parse_args(argv)
    names = args.model or model_names()

    camera = case_for("rgb").camera
    baseline = best_of(lambda: pixel_directions(camera), BASELINE_REPEATS)
    print(f"skyref model timings: {WIDTH}x{HEIGHT} latlong, sun {SUN_ELEVATION_DEG:g} deg (+{FRAME_STEP_DEG:g} deg "
          f"per frame), observer 2 m; first call and best of {args.repeats}")
    print(f"baseline: pixel_directions of the {WIDTH}x{HEIGHT} latlong image, "
          f"{1e3 * baseline:.2f} ms (best of {BASELINE_REPEATS}); x = time / baseline")
    print(HEADER)
    print("-" * len(HEADER))
    missed: list[str] = []
    with tempfile.TemporaryDirectory(prefix="skyref-tables-") as folder:
        os.environ["SKYREF_TABLES"] = folder  # never the user's cache, read or written
        for mode in args.mode or MODES:
            for name in names:
                model = get_model(name)
                if hasattr(model, "tables"):  # its frames then find the tables in memory
                    print(precomputation_row(model, mode, baseline, Path(folder), missed), flush=True)
                for what, candidates in frame_jobs(model, mode):
                    print(frame_row(model, mode, what, candidates, baseline, args.repeats, missed), flush=True)
    print(f"goals missed: {', '.join(missed)}" if missed else "every goal met")
    return 1 if missed and args.strict else 0


if __name__ == "__main__":
    sys.exit(main())
