"""The suite runner: references from the cache, every applicable model scored, scores JSON and HTML report written.

``run_suite`` renders what the cache lacks, scores each model on each Case
(``evaluate.case_result``), and writes ``scores.json`` (docs/CONTRACT.md, one entry per
Case plus the sky and the aerial leaderboards) and ``report.html`` into the output folder. Images from an
engine (``images``: a folder of ``<case id>.exr`` with R, G, B channels) are scored as
one more model. With a ``scheduler`` (a ``dask.distributed`` address or Client) the
missing references are rendered on the cluster first, one task per Case: workers get
the Case as plain data and return the arrays (``cache.render_missing``), this process
writes the cache, so workers need no shared filesystem. The sun models are then scored on the
sunlight Cases of the suite's atmospheres (``validate.sunlight``): ``scores.json`` gains its
``"sunlight"`` entry and the report its sunlight section. The Cases are all scalar or all polarised
(``results.polarized``; ``scenes.suite.polarized_suite``): the models, and the engine's images, are
scored against the references' intensity, and ``scores.json`` says which (``"polarized"``).
"""

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from skyref.atmosphere.models.base import AERIAL, SKY, SUN
from skyref.errors import InputError
from skyref.files import write_json
from skyref.scenes.gbuffer import GBUFFER_SUFFIX, write_gbuffer
from skyref.scenes.job import cluster_client
from skyref.scenes.reference import read_exr
from skyref.scenes.render import DEFAULT_INTEGRATOR
from skyref.scenes.suite import SuiteCase
from skyref.validate.cache import ReferenceCache, render_missing
from skyref.validate.evaluate import case_result, model_result
from skyref.validate.leaderboard import aerial_leaderboard, leaderboard
from skyref.validate.metrics import check_model_image
from skyref.validate.report import write_report
from skyref.validate.results import CaseResult, ModelResult, polarized
from skyref.validate.sunlight import sunlight_scores


def engine_image(folder: Path, case_id: str) -> np.ndarray | None:
    """The R, G, B image ``<folder>/<case_id>.exr`` from an engine, or None if it is missing.

    Parameters
    ----------
    folder : Path
        The engine's folder.
    case_id : str
        The Case.

    Returns
    -------
    numpy.ndarray or None
        (H, W, 3) float64 in the Case's units, or None if the file is missing.

    Raises
    ------
    InputError
        Naming the file if it is unreadable, truncated or lacks R, G or B (``scenes.reference.read_exr``).
    """
    path = folder / f"{case_id}.exr"
    if not path.is_file():
        return None
    channels, _ = read_exr(path, "model image")
    if not set("RGB") <= set(channels):
        raise InputError("model image", str(path), f"lacks R, G, B channels (has {', '.join(channels)})")
    return np.stack([np.asarray(channels[c], dtype=np.float64) for c in "RGB"], axis=-1)


def check_engine_folder(folder: str | os.PathLike, case_ids: list[str], field: str = "--model-images") -> Path:
    """The folder of an engine's images as a Path, checked before any work.

    Parameters
    ----------
    folder : str or os.PathLike
        The folder.
    case_ids : list of str
        The run's Cases.
    field : str
        The option the error names.

    Returns
    -------
    Path
        The folder.

    Raises
    ------
    InputError
        Naming ``field`` unless it is a folder holding the image ``<case id>.exr`` of at least one of
        ``case_ids`` (else every Case would be "not covered" and a CI run would pass on nothing).
    """
    path = Path(folder)
    if not path.is_dir():
        raise InputError(field, str(folder), "no such folder" if not path.exists() else "is not a folder")
    if not any((path / f"{case_id}.exr").is_file() for case_id in case_ids):
        example = f" (e.g. {case_ids[0]}.exr)" if case_ids else ""
        raise InputError(field, str(folder), f"holds none of the {len(case_ids)} Cases' images <case id>.exr"
                                             f"{example}: `skyref suite --export-cases DIR` lists the Cases")
    return path


def checked_engine_name(folder: Path, name: str | None, models: list[Any]) -> str:
    """The name the engine images in ``folder`` are scored under.

    Parameters
    ----------
    folder : Path
        The engine's folder.
    name : str or None
        ``--engine-name``; None: the folder's name.
    models : list
        The models scored with the images.

    Returns
    -------
    str
        The name.

    Raises
    ------
    InputError
        If it is empty or is the name of a model scored with them (one row would replace the other; give
        the engine a stable ``--engine-name`` so that renaming the folder keeps its baseline entries).
    """
    field = "--model-images" if name is None else "--engine-name"
    name = (folder.name or "engine") if name is None else name
    if not name.strip():
        raise InputError("--engine-name", name, "must not be empty")
    if name in {model.name for model in models}:
        remedy = "rename the folder or give --engine-name" if field == "--model-images" else "choose another"
        raise InputError(field, name, f"is the engine's name and the name of a model scored with it: {remedy}")
    return name


class _EngineImages:
    """A folder of engine images scored as a model named ``name``."""

    def __init__(self, folder: Path, name: str):
        """The images of ``folder`` under the model name ``name``."""
        self.folder = folder
        self.name = name
        self.description = f"an engine's images from {folder}, scored on each Case it has an image for"
        self.capabilities = frozenset({SKY, AERIAL})

    def result(self, result: CaseResult) -> ModelResult:
        """The engine's image scored on one Case, or not covered without one (InputError if it is bad)."""
        image = engine_image(self.folder, result.case_id)
        if image is None:
            return ModelResult(self.name, None, not_covered=f"no {result.case_id}.exr in {self.folder}")
        path = str(self.folder / f"{result.case_id}.exr")
        expected = result.reference.radiance.shape
        if image.shape != expected:
            raise InputError("model image", path, f"has shape {image.shape}, the Case needs {expected}")
        try:
            check_model_image(image, result.reference.radiance, result.case.mode, result.valid)
        except InputError as error:  # its message names the pixel; this one names the file too
            raise InputError("model image", path, f"{error.reason}; the first is {error.value}") from None
        image = np.where(result.valid[..., None], image, np.nan)
        return model_result(self, result, image)


def suite_scores(results: list[CaseResult]) -> dict[str, Any]:
    """The scores JSON of a suite run (docs/CONTRACT.md): every Case, the sky and the aerial leaderboards.

    Parameters
    ----------
    results : list of CaseResult
        The run's results.

    Returns
    -------
    dict
        {"polarized", "cases", "leaderboard", "aerial_leaderboard"}, JSON-ready; "polarized" whether the
        scores are against polarised references' intensity (``results.polarized``).
    """
    return {"polarized": polarized(r.case for r in results), "cases": [r.to_json() for r in results],
            "leaderboard": leaderboard(results), "aerial_leaderboard": aerial_leaderboard(results)}


def render_on_cluster(cases: list[SuiteCase], cache: ReferenceCache, scheduler: Any) -> dict[str, str]:
    """Render the references ``cache`` lacks on a dask cluster.

    Parameters
    ----------
    cases : list of SuiteCase
        The suite's Cases.
    cache : ReferenceCache
        The cache, written here as the renders come back.
    scheduler : str or dask.distributed.Client
        The cluster.

    Returns
    -------
    dict
        case id → "rendered" or "extended", for each Case rendered.
    """
    from dask.distributed import as_completed

    with cluster_client(scheduler) as client:
        futures = {}
        for suite_case in cases:
            todo = cache.missing(suite_case.case, suite_case.spp)
            if todo is not None:
                first_pass, spp = todo
                future = client.submit(render_missing, suite_case.case.to_dict(), spp, DEFAULT_INTEGRATOR, -1, 0,
                                       first_pass, pure=False)
                futures[future] = suite_case
        return {futures[f].case_id: cache.add(futures[f].case, f.result()) for f in as_completed(futures)}


#: Estimated seconds per sample (one sample of one pixel) of a reference render, by mode: the fast
#: integrator on one thread, ~4.7e-6 s a sample in rgb and 1.3× that in spectral, from the pilots of
#: ``benchmarks/suite_cost.py`` (timings in benchmarks/README.md). An estimate of this kind of machine.
SECONDS_PER_SAMPLE = {"rgb": 4.7e-6, "spectral": 1.3 * 4.7e-6}


def suite_plan(cases: list[SuiteCase], out: str | os.PathLike) -> dict[str, int]:
    """The samples per pixel still to render for each Case's reference in ``out``'s cache.

    Reads the cache, renders nothing.

    Parameters
    ----------
    cases : list of SuiteCase
        The suite's Cases.
    out : str or os.PathLike
        The output folder (its cache is ``out/references``).

    Returns
    -------
    dict
        case id → spp still to render (0: cached).
    """
    folder = Path(out) / "references"
    cache = ReferenceCache(folder) if folder.is_dir() else None  # (creating no folder)
    plan = {}
    for suite_case in cases:
        todo = (0, suite_case.spp) if cache is None else cache.missing(suite_case.case, suite_case.spp)
        plan[suite_case.case_id] = 0 if todo is None else todo[1]
    return plan


def estimated_seconds(cases: list[SuiteCase], plan: dict[str, int]) -> float:
    """The estimated render time of ``plan`` (``suite_plan``): spp × pixels × ``SECONDS_PER_SAMPLE``.

    Parameters
    ----------
    cases : list of SuiteCase
        The suite's Cases.
    plan : dict
        case id → spp to render.

    Returns
    -------
    float
        Seconds on one thread.
    """
    return sum(plan[c.case_id] * c.case.camera["width"] * c.case.camera["height"] * SECONDS_PER_SAMPLE[c.case.mode]
               for c in cases)


def plan_line(cases: list[SuiteCase], out: str | os.PathLike) -> str:
    """One line on the plan of a run.

    How many Cases, how many references are cached and how many will be rendered, and the estimated
    render time (``estimated_seconds``).

    Parameters
    ----------
    cases : list of SuiteCase
        The suite's Cases.
    out : str or os.PathLike
        The output folder.

    Returns
    -------
    str
        The line.
    """
    plan = suite_plan(cases, out)
    todo = sum(1 for spp in plan.values() if spp)
    seconds = estimated_seconds(cases, plan)
    return (f"plan: {len(cases)} Case{'s' * (len(cases) != 1)}, {len(cases) - todo} reference"
            f"{'s' * (len(cases) - todo != 1)} cached, {todo} to render (estimate: ~{_duration(seconds)} "
            f"on one thread at {SECONDS_PER_SAMPLE['rgb']:.2g} s a sample, spectral ×1.3)")


def _duration(seconds: float) -> str:
    """``seconds`` in s, min or h, whichever reads best."""
    if seconds < 60:
        return f"{seconds:.0f} s"
    if seconds < 3600:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def run_suite(cases: list[SuiteCase], out: str | os.PathLike, models: list[Any], images: Path | None = None,
              progress: Callable[[str, str], None] | None = None, scheduler: Any = None,
              sun_models: list[Any] | None = None, validation: dict[str, Any] | None = None,
              deterministic: bool = True,
              pass_progress: Callable[[str, int, int], None] | None = None,
              engine_name: str | None = None) -> list[CaseResult]:
    """Score ``models`` on every Case.

    Write ``scores.json`` and ``report.html`` into ``out``.

    Parameters
    ----------
    cases : list of SuiteCase
        The suite's Cases.
    out : str or os.PathLike
        The output folder (created if missing; its cache is ``out/references``).
    models : list
        The models.
    images : Path, optional
        A folder of engine images scored as one more model.
    progress : callable, optional
        ``progress(case_id, what)`` after each Case ("cached", "rendered" or "extended").
    scheduler : str or dask.distributed.Client, optional
        Missing references are rendered on its cluster when one is given.
    sun_models : list, optional
        Scored on the sunlight Cases (default: those of ``models`` with the sun capability).
    validation : dict, optional
        A ``validation.json`` document of ``skyref validate``, for the report's section.
    deterministic : bool
        False renders the references missing here on every Dr.Jit thread (``ReferenceCache``).
    pass_progress : callable, optional
        ``pass_progress(case_id, done, total)`` after each pass of a reference rendered here.
    engine_name : str, optional
        The name the engine's ``images`` are scored under (default: their folder's name).

    Returns
    -------
    list of CaseResult
        One per Case, in order.

    Raises
    ------
    InputError
        If the engine's name or an engine image is bad, or the Cases mix polarised and scalar ones
        (before any work).
    ModelError
        If a model raises or returns bad values.
    """
    polarized(c.case for c in cases)  # one intensity a run: InputError before any work
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cache = ReferenceCache(out / "references", deterministic)
    engine = _EngineImages(images, checked_engine_name(images, engine_name, models)) if images else None
    sunlight = sunlight_scores([c.case for c in cases], [m for m in models if SUN in m.capabilities]
                               if sun_models is None else sun_models)
    on_cluster = render_on_cluster(cases, cache, scheduler) if scheduler is not None else {}
    results = []
    for suite_case in cases:
        passes = None if pass_progress is None else \
            (lambda done, total, case_id=suite_case.case_id: pass_progress(case_id, done, total))
        reference, what = cache.reference(suite_case.case, suite_case.spp, progress=passes)
        what = on_cluster.get(suite_case.case_id, what)
        result = case_result(suite_case.case_id, suite_case.case, reference, models)
        if engine:
            result.models[engine.name] = engine.result(result)
        results.append(result)
        if progress:
            progress(suite_case.case_id, what)
    sunlight = sunlight(results)
    write_json(out / "scores.json", {**suite_scores(results), "sunlight": sunlight})
    write_report(out / "report.html", results, sunlight=sunlight, validation=validation,
                 models=[*models, *([engine] if engine else []), *(sun_models or [])])
    return results


def export_cases(cases: list[SuiteCase], folder: str | os.PathLike) -> list[Path]:
    """Write each Case and its G-buffer: what an engine needs to render the same images.

    Each Case as ``<case id>.json`` (camera, sun, observer, atmosphere, mode, units) and its G-buffer
    ``<case id>.gbuffer.exr`` (per-pixel directions; an aerial Case's depth, normals and albedos:
    ``scenes.gbuffer``).

    Parameters
    ----------
    cases : list of SuiteCase
        The suite's Cases.
    folder : str or os.PathLike
        The folder (created if missing).

    Returns
    -------
    list of Path
        The JSON paths.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for suite_case in cases:
        path = folder / f"{suite_case.case_id}.json"
        write_json(path, {"id": suite_case.case_id, **suite_case.case.to_dict()})
        write_gbuffer(folder / f"{suite_case.case_id}{GBUFFER_SUFFIX}", suite_case.case_id, suite_case.case)
        paths.append(path)
    return paths
