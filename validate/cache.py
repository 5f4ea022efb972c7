"""A cache of reference renders, keyed by the content of their Case and render settings.

The key is a SHA-256 of the canonical JSON of the Case (``Case.to_dict()``) and of the
settings that change the estimate (integrator, max_depth, seed) — not the sample
count: asking for more samples than a cached reference has *extends* it with an
independent render (its passes numbered after the ones already done, so no seed repeats) and combines the two
(``scenes.render.combined``). An aerial Case is rendered with the integrator's AOVs, which
extensions combine too; a sky Case has them when asked for (``aovs``, then part of the key).
Writes are atomic and each key is locked while it is rendered (``fcntl.flock``), so an
interrupted run leaves no half file and two concurrent runs render a reference once.

A reference rendered here is rendered pass by pass in a job folder beside its file,
``<key>.job`` (``scenes.job.render_job``), removed once the reference is written: an interrupted
run keeps the finished passes there, and the next request picks them up (bitwise the result of
an uninterrupted render). References rendered on a cluster (``render_missing``) come back whole.
"""

import hashlib
import json
import shutil
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

from skyref.scenes.case import Case
from skyref.files import locked
from skyref.scenes.job import JobConflict, finished_passes, render_job
from skyref.scenes.reference import Reference, read_reference
from skyref.scenes.render import DEFAULT_INTEGRATOR, MIN_PASSES, Rendered, combined, render_case, write_rendered


def cache_key(case: Case, integrator: str, max_depth: int, seed: int, aovs: bool = False) -> str:
    """Hex SHA-256 of the canonical JSON of what determines a reference, apart from its spp.

    ``aovs`` (a sky Case with the integrator's AOVs) adds ``"aovs": true``, so keys without it are
    unchanged.

    Parameters
    ----------
    case : Case
        The Case.
    integrator : str
        The integrator ("fast" or a Mitsuba one).
    max_depth : int
        Path depth (−1: unbounded).
    seed : int
        Random seed.
    aovs : bool
        Whether a sky Case's reference has the integrator's AOVs.

    Returns
    -------
    str
        64 hexadecimal digits.
    """
    content = {"case": case.to_dict(), "integrator": integrator, "max_depth": max_depth, "seed": seed}
    if aovs and case.scene is None:
        content["aovs"] = True
    return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()


def channel_aovs(channels: Mapping[str, np.ndarray]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The AOVs in a reference's channels, as (mean, stderr) pairs.

    Parameters
    ----------
    channels : Mapping
        The reference's channels, name → (H, W) array.

    Returns
    -------
    dict
        name → (mean, stderr) as float64, (H, W, 3) from ``NAME.R/G/B`` or (H, W, 1) from ``NAME.Z``
        (``depth``), the stderr from ``stderr.NAME.*``.
    """
    names = {c.split(".")[0] for c in channels if "." in c and not c.startswith("stderr.")}
    aovs = {}
    for name in names:
        components = [c for c in ("R", "G", "B", "Z") if f"{name}.{c}" in channels]
        aovs[name] = tuple(np.stack([channels[f"{prefix}{name}.{c}"] for c in components], axis=-1).astype(np.float64)
                           for prefix in ("", "stderr."))
    return aovs


def rendered_from(reference: Reference) -> Rendered:
    """A reference read back from its file, as a ``Rendered`` that can be extended.

    Parameters
    ----------
    reference : Reference
        The reference.

    Returns
    -------
    Rendered
        Its radiance, stderr, XYZ (spectral mode, else None), render record and AOVs (from the
        ``NAME.*`` and ``stderr.NAME.*`` channels), float64.
    """
    channels = reference.channels
    xyz = np.stack([channels[c] for c in "XYZ"], axis=-1).astype(np.float64) if "X" in channels else None
    return Rendered(reference.radiance.astype(np.float64), reference.stderr.astype(np.float64), xyz,
                    dict(reference.render), channel_aovs(channels))


def with_aovs(case: Case, aovs: bool = False) -> bool:
    """Whether the reference of ``case`` is rendered with the integrator's AOVs.

    Always for an aerial Case (its scoring needs them: ``validate.aerial``), for a sky Case when
    ``aovs`` is asked for.

    Parameters
    ----------
    case : Case
        The Case.
    aovs : bool
        Whether a sky Case's AOVs are asked for.

    Returns
    -------
    bool
        Whether the render has the AOVs.
    """
    return aovs or case.scene is not None


def render_missing(case: dict, spp: int, integrator: str, max_depth: int, seed: int, first_pass: int) -> Rendered:
    """The render that completes a cached reference (``ReferenceCache.missing``).

    ``spp`` more samples from pass ``first_pass`` on, from plain data: what a ``dask.distributed``
    worker runs.

    Parameters
    ----------
    case : dict
        The Case as ``Case.to_dict()``.
    spp : int
        Samples per pixel to render.
    integrator : str
        The integrator ("fast" or a Mitsuba one).
    max_depth : int
        Path depth (−1: unbounded).
    seed : int
        Random seed.
    first_pass : int
        Number of the first pass (the passes already in the cache).

    Returns
    -------
    Rendered
        The extension (with the AOVs where ``with_aovs``).
    """
    case = Case.from_dict(case)
    return render_case(case, spp, integrator, max_depth, seed, first_pass=first_pass, aovs=with_aovs(case))


def render_resumable(case: Case, spp: int, integrator: str, max_depth: int, seed: int, first_pass: int,
                     job_dir: Path, progress: Callable[[int, int], None] | None = None, aovs: bool = False,
                     deterministic: bool = True) -> Rendered:
    """What ``render_missing`` renders (bitwise, on one Dr.Jit thread), pass by pass in a job folder.

    The job folder ``job_dir`` (``scenes.job.render_job``): an interrupted render keeps its finished
    passes there and the next call resumes from them; a folder left by another request (another first
    pass or pass size) is emptied first.

    Parameters
    ----------
    case : Case
        The Case.
    spp : int
        Samples per pixel to render.
    integrator : str
        The integrator ("fast" or a Mitsuba one).
    max_depth : int
        Path depth (−1: unbounded).
    seed : int
        Random seed.
    first_pass : int
        Number of the first pass.
    job_dir : Path
        The job folder.
    progress : callable, optional
        ``progress(done, total)`` in passes.
    aovs : bool
        Whether a sky Case's AOVs are asked for (``with_aovs``).
    deterministic : bool
        False renders on every Dr.Jit thread (``scenes.render.single_thread``).

    Returns
    -------
    Rendered
        The render.
    """
    def render() -> Rendered:
        return render_job(case, job_dir, integrator, max_depth, seed, spp=spp, first_pass=first_pass,
                          aovs=with_aovs(case, aovs), deterministic=deterministic,
                          progress=None if progress is None else lambda state: progress(state.passes, state.planned))
    try:
        return render()
    except JobConflict:
        shutil.rmtree(job_dir)
        return render()


def kept_passes(folder: str | Path) -> str:
    """One line on the finished passes kept in a cache folder's job folders.

    Those are the references in progress when a run was interrupted.

    Parameters
    ----------
    folder : str or Path
        The cache folder.

    Returns
    -------
    str
        E.g. "3 finished passes of the reference in progress kept in FOLDER/KEY.job"; "" when there are
        none.
    """
    folder = Path(folder)
    counts = {job: len(finished_passes(job)) for job in sorted(folder.glob("*.job"))} if folder.is_dir() else {}
    counts = {job: count for job, count in counts.items() if count}
    if not counts:
        return ""
    total = sum(counts.values())
    where = next(iter(counts)) if len(counts) == 1 else f"{len(counts)} job folders in {folder}"
    return (f"{total} finished pass{'es' * (total != 1)} of the reference{'s' * (len(counts) != 1)} in progress "
            f"kept in {where}")


class ReferenceCache:
    """References in ``folder``, one EXR per key (``<key>.exr``).

    Rendered here on one Dr.Jit thread (bitwise reproducible) or, with ``deterministic`` False, on
    every thread (faster; the last bits of the sums vary from run to run).
    """

    def __init__(self, folder: str | Path, deterministic: bool = True):
        self.folder = Path(folder)
        self.deterministic = deterministic
        self.folder.mkdir(parents=True, exist_ok=True)

    def path(self, key: str) -> Path:
        """The EXR of the reference of ``key``."""
        return self.folder / f"{key[:24]}.exr"

    def job_folder(self, key: str) -> Path:
        """The job folder of the reference of ``key`` while it is rendered here (``render_resumable``)."""
        return self.folder / f"{key[:24]}.job"

    def _lock(self, key: str):
        """The lock held while the reference of ``key`` is rendered or written."""
        return locked(self.folder / f".{key[:24]}.lock")

    def _cached(self, path: Path) -> Reference | None:
        """The reference at ``path``, None if there is none."""
        return read_reference(path) if path.is_file() else None

    @staticmethod
    def _todo(cached: Reference | None, spp: int) -> tuple[int, int] | None:
        """(first pass, spp) still to render for ``spp`` samples, None if ``cached`` has them."""
        if cached is None:
            return 0, spp
        record = cached.render
        if record["spp"] >= spp:
            return None
        return len(record["passes"]), max(spp - record["spp"], MIN_PASSES)

    def missing(self, case: Case, spp: int, integrator: str = DEFAULT_INTEGRATOR, max_depth: int = -1,
                seed: int = 0) -> tuple[int, int] | None:
        """The render still missing for ``case`` at ``spp`` samples per pixel.

        Parameters
        ----------
        case : Case
            The Case.
        spp : int
            Samples per pixel asked for.
        integrator : str
            The integrator ("fast" or a Mitsuba one).
        max_depth : int
            Path depth (−1: unbounded).
        seed : int
            Random seed.

        Returns
        -------
        tuple of (int, int) or None
            None if the cache holds ``case`` with at least ``spp`` samples, else (first pass, spp) of
            the render that completes it (``render_missing``).
        """
        return self._todo(self._cached(self.path(cache_key(case, integrator, max_depth, seed))), spp)

    def add(self, case: Case, more: Rendered, integrator: str = DEFAULT_INTEGRATOR, max_depth: int = -1,
            seed: int = 0) -> str:
        """Store ``more`` (from ``render_missing``).

        ``more`` is the reference, or its extension combined with the cached passes.

        Parameters
        ----------
        case : Case
            The Case.
        more : Rendered
            The render.
        integrator : str
            The integrator ("fast" or a Mitsuba one).
        max_depth : int
            Path depth (−1: unbounded).
        seed : int
            Random seed.

        Returns
        -------
        str
            "rendered" or "extended".
        """
        key = cache_key(case, integrator, max_depth, seed)
        with self._lock(key):
            return self._store(key, case, more, self._cached(self.path(key)))

    def reference(self, case: Case, spp: int, integrator: str = DEFAULT_INTEGRATOR, max_depth: int = -1,
                  seed: int = 0, progress: Callable[[int, int], None] | None = None,
                  aovs: bool = False) -> tuple[Reference, str]:
        """The reference of ``case`` with at least ``spp`` samples per pixel, and what was done.

        Parameters
        ----------
        case : Case
            The Case.
        spp : int
            Samples per pixel asked for.
        integrator : str
            The integrator ("fast" or a Mitsuba one).
        max_depth : int
            Path depth (−1: unbounded).
        seed : int
            Random seed.
        progress : callable, optional
            ``progress(done, total)`` in passes of a render here.
        aovs : bool
            With the integrator's AOV channels (fast only).

        Returns
        -------
        tuple of (Reference, str)
            The reference, and "cached", "rendered" or "extended".
        """
        key = cache_key(case, integrator, max_depth, seed, aovs)
        path = self.path(key)
        with self._lock(key):
            cached = self._cached(path)
            todo = self._todo(cached, spp)
            if todo is None:
                return cached, "cached"
            first_pass, more_spp = todo
            more = render_resumable(case, more_spp, integrator, max_depth, seed, first_pass, self.job_folder(key),
                                    progress, aovs, self.deterministic)
            what = self._store(key, case, more, cached)
            return read_reference(path), what

    def _store(self, key: str, case: Case, more: Rendered, cached: Reference | None) -> str:
        """Write the reference of ``key`` (``more``, or ``cached`` extended by it), then remove its job folder.

        The job folder's passes are in the reference now (or, after a cluster's render, outdated).
        """
        write_rendered(self.path(key), case, more if cached is None else combined(rendered_from(cached), more))
        shutil.rmtree(self.job_folder(key), ignore_errors=True)
        return "rendered" if cached is None else "extended"
