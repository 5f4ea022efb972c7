"""Resumable, optionally distributed renders of a Case: passes accumulated in a job folder.

A job is a Case with its render settings (integrator, max_depth, seed, and ``first_pass``,
0 unless the job extends another render of the same seed). Its passes are numbered 0, 1, …;
pass ``i`` of ``n_i`` samples per pixel is one ``mi.render`` with the seed
``pass_seed(seed, first_pass + i)`` (``scenes.render``), so a pass image depends only on the job
and ``(i, n_i)``, never on where or when it was rendered.

The job folder holds
- ``job.json``: the job (``Case.to_dict()``, integrator, max_depth, seed, aovs, and first_pass
  when not 0); a folder of another job is refused (``JobConflict``, saying what differs);
- ``pass_00012.npz``: one finished pass (``radiance`` (H, W, 3) float64, ``xyz`` in
  spectral mode, ``spp``, ``index``, ``seed`` — the Mitsuba seed —, ``seconds``), written
  to a temporary file and moved into place (``os.replace``), so a killed process (SIGINT
  or SIGKILL) leaves only complete passes; stale temporary files are removed.
A lock (``fcntl.flock`` on ``.lock``, released by the kernel when the process dies) keeps
two processes from rendering the same job at once. A run that fails before it saves a pass
removes the folder if it made it (then holding only its ``job.json`` and ``.lock``).

``render_job`` loads the finished passes, renders the missing ones and merges them
(``merge_passes``: the sample-weighted mean and the standard error
Σ w_i (x_i − x̄)²/(P − 1), w_i = n_i/N, of ``render_case``). What it merges is a
deterministic function of the job and the request:
- ``spp=N``: the passes of ``pass_plan(N, pass_spp)``; the passes already in the folder
  must be a prefix of that plan (a folder rendered to a target error is one, for N a
  multiple of its pass size), else ``JobConflict``;
- ``target_error=REL``: the shortest prefix 0..k−1 of the passes, k ≥ ``MIN_PASSES``,
  whose error estimate (``relative_error_p95``: the 95th percentile of stderr/radiance over
  the pixel channels with radiance above ``NEGLIGIBLE`` × the median positive radiance)
  is ≤ REL; passes beyond the folder's are of ``pass_size(pass_spp)`` samples (the largest
  count ≤ pass_spp that the sampler takes). A rerun with a smaller target keeps every pass
  and adds more (refinement).
So an interrupted run, rerun, gives bitwise the result of an uninterrupted one, and a
distributed run (``scheduler``: a ``dask.distributed`` scheduler address) the result of
a local one: workers get only ``PassJob`` descriptions (plain data) and run
``render_pass``, which builds the scene in the worker process (once per process per job).
"""

from __future__ import annotations

import json
import math
import re
import shutil
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from skyref.errors import InputError, one_line
from skyref.scenes.case import Case
from skyref.files import atomic_output, locked
from skyref.scenes.render import (DEFAULT_INTEGRATOR, DEFAULT_PASS_SPP, ERROR_PERCENTILE, MIN_PASSES, Rendered,
                                  check_pass_size, merge_aovs, merge_passes, pass_image, pass_plan, pass_size,
                                  pass_seed, relative_error_p95, render_record, single_thread)

#: The job's description in its folder (``Case.to_dict()`` and the render settings).
JOB_FILE = "job.json"
_LOCK_FILE = ".lock"
_PASS_FILE = re.compile(r"^pass_(\d{5,})\.npz$")
_AOV_PREFIX = "aov_"


@dataclass(frozen=True)
class PassJob:
    """One pass of a job, as plain (picklable) data: what a worker gets.

    Attributes
    ----------
    case : dict of str to Any
        The Case (``Case.to_dict()``).
    integrator : str
        The integrator's name (``scenes.sky.INTEGRATORS``).
    max_depth : int
        Its longest path (−1: unbounded).
    seed : int
        The job's base seed.
    index : int
        The pass's index within the job.
    spp : int
        Its samples per pixel.
    deterministic : bool
        Render on one Dr.Jit thread (``scenes.render.single_thread``).
    device : str
        "llvm" or "cuda".
    aovs : bool
        Ask the fast integrator for its AOVs.
    first_pass : int
        Passes of the render this job extends; the pass seeds continue after them.
    """

    case: dict[str, Any]
    integrator: str
    max_depth: int
    seed: int
    index: int
    spp: int
    deterministic: bool = True
    device: str = "llvm"
    aovs: bool = False
    first_pass: int = 0

    @property
    def mitsuba_seed(self) -> int:
        """The pass's Mitsuba seed: ``pass_seed(seed, first_pass + index)``."""
        return pass_seed(self.seed, self.first_pass + self.index)


@dataclass(frozen=True)
class Pass:
    """A finished pass.

    Attributes
    ----------
    radiance : numpy.ndarray
        Radiance in the mode's units, shape (H, W, 3).
    xyz : numpy.ndarray or None
        Absolute XYZ in spectral mode, shape (H, W, 3); None in rgb mode.
    spp : int
        Its samples per pixel.
    index : int
        Its index within the job.
    seconds : float
        Time it took to render (s).
    aovs : dict of str to numpy.ndarray
        The integrator's AOVs (``scenes.render.aov_layers``).
    """

    radiance: np.ndarray
    xyz: np.ndarray | None
    spp: int
    index: int
    seconds: float
    aovs: dict[str, np.ndarray] = field(default_factory=dict)


@dataclass(frozen=True)
class JobProgress:
    """A job's progress, reported after each new pass.

    Attributes
    ----------
    passes : int
        Passes finished (the contiguous prefix).
    planned : int or None
        Passes planned; None under a target error.
    spp : int
        Samples per pixel of the finished passes together.
    estimate : float or None
        Their error estimate (``scenes.render.relative_error_p95``), dimensionless; None below 2 passes.
    target : float or None
        The target error, or None.
    eta : float or None
        Estimated time to finish (s); None when unknown.
    """

    passes: int
    planned: int | None
    spp: int
    estimate: float | None
    target: float | None
    eta: float | None

    def line(self) -> str:
        """A one-line summary, e.g. for the CLI."""
        of = f"/{self.planned}" if self.planned else ""
        text = f"pass {self.passes}{of} ({self.spp} spp)"
        if self.estimate is not None:
            text += f", p{ERROR_PERCENTILE:g} relative stderr {self.estimate:.4g}"
            if self.target is not None:
                text += f" (target {self.target:g})"
        if self.eta is not None:
            text += f", ETA {self.eta:.0f} s"
        return text


class JobConflict(InputError):
    """A job folder that holds another job, passes of another plan or a pass file of another job.

    Exit code 2, as any InputError; its reason says what differs and the remedy.
    """


# --------------------------------------------------------------------------- worker side

_SCENES: dict[str, Any] = {}  # the scene of the last job a process rendered, by job key


def _scene_key(job: PassJob) -> str:
    """The key of a job's scene in ``_SCENES``: the JSON of what the scene depends on."""
    return json.dumps({"case": job.case, "integrator": job.integrator, "max_depth": job.max_depth, "aovs": job.aovs},
                      sort_keys=True)


def render_pass(job: PassJob) -> tuple[np.ndarray, np.ndarray | None, dict[str, np.ndarray], float]:
    """Render one pass of a job: what workers run.

    The scene is built in this process and kept for the next pass of the same job.

    Parameters
    ----------
    job : PassJob
        The pass.

    Returns
    -------
    tuple
        (radiance in the mode's units, shape (H, W, 3); absolute XYZ (H, W, 3) or None; AOVs by
        name; seconds of rendering (s)).
    """
    import mitsuba as mi

    from skyref.plugins import use_mode, variant_of
    from skyref.scenes.sky import integrator_dict, polarized_variant, sky_scene

    case = Case.from_dict(job.case)
    key = _scene_key(job)
    polarized = polarized_variant(case, job.integrator)
    if key not in _SCENES or mi.variant() != variant_of(case.mode, job.device, polarized):
        _SCENES.clear()
        use_mode(case.mode, job.device, polarized)
        _SCENES[key] = sky_scene(case, integrator_dict(job.integrator, job.max_depth, job.aovs))
    start = time.perf_counter()
    with single_thread(job.deterministic):
        radiance, xyz, aovs = pass_image(_SCENES[key], job.spp, job.mitsuba_seed, case)
    return radiance, xyz, aovs, time.perf_counter() - start


# --------------------------------------------------------------------------- the job folder

def _description(case: Case, integrator: str, max_depth: int, seed: int, aovs: bool, first_pass: int) -> dict[str, Any]:
    """What ``job.json`` holds (``first_pass`` only when not 0, so that folders without it stay valid)."""
    description = {"case": case.to_dict(), "integrator": integrator, "max_depth": max_depth, "seed": seed, "aovs": aovs}
    return description | ({"first_pass": first_pass} if first_pass else {})


def pass_path(job_dir: Path, index: int) -> Path:
    """The file of a pass in a job folder, ``pass_<index, 5 digits>.npz``.

    Parameters
    ----------
    job_dir : Path
        The job folder.
    index : int
        The pass's index.

    Returns
    -------
    Path
        The pass file's path.
    """
    return Path(job_dir) / f"pass_{index:05d}.npz"


def non_finite(radiance: np.ndarray, aovs: dict[str, np.ndarray]) -> str | None:
    """Where a pass holds a value that is not finite (``depth``'s +inf, no surface, allowed), or None.

    Parameters
    ----------
    radiance : numpy.ndarray
        The pass's radiance, shape (H, W, 3).
    aovs : dict of str to numpy.ndarray
        Its AOVs by name, shape (H, W, C).

    Returns
    -------
    str or None
        E.g. "a NaN in radiance at pixel (6, 16)" (row, column).
    """
    for name, layer in {"radiance": radiance, **aovs}.items():
        bad = np.isnan(layer) if name == "depth" else ~np.isfinite(layer)
        if bad.any():
            row, column = np.argwhere(bad.any(axis=-1))[0]
            value = float(layer[row, column][bad[row, column]][0])
            return f"{'a NaN' if math.isnan(value) else f'an {value:+}'} in {name} at pixel ({row}, {column})"
    return None


def save_pass(job_dir: Path, job: PassJob, radiance: np.ndarray, xyz: np.ndarray | None,
              aovs: dict[str, np.ndarray], seconds: float) -> Pass:
    """Save a finished pass in the job folder, atomically; a pass with a non-finite value is not saved.

    Parameters
    ----------
    job_dir : Path
        The job folder.
    job : PassJob
        The pass.
    radiance : numpy.ndarray
        Its radiance in the mode's units, shape (H, W, 3).
    xyz : numpy.ndarray or None
        Its absolute XYZ in spectral mode, shape (H, W, 3).
    aovs : dict of str to numpy.ndarray
        Its AOVs by name.
    seconds : float
        Time it took to render (s).

    Returns
    -------
    Pass
        The pass, float64.

    Raises
    ------
    RuntimeError
        If the pass holds a value that is not finite (``non_finite``): a renderer's bug, reported with the
        pass and its seed rather than kept, so the folder stays usable.
    """
    found = non_finite(radiance, aovs)
    if found:
        raise RuntimeError(f"pass {job.index} (Mitsuba seed {job.mitsuba_seed}) rendered {found}, not saved: a "
                           f"renderer bug; please report it with {Path(job_dir) / 'job.json'}")
    arrays = {"radiance": np.asarray(radiance, dtype=np.float64), "spp": job.spp, "index": job.index,
              "seed": job.mitsuba_seed, "seconds": seconds}
    if xyz is not None:
        arrays["xyz"] = np.asarray(xyz, dtype=np.float64)
    arrays.update({_AOV_PREFIX + name: np.asarray(layer, dtype=np.float64) for name, layer in aovs.items()})
    with atomic_output(pass_path(job_dir, job.index), ".tmp") as temporary, open(temporary, "wb") as handle:
        np.savez(handle, **arrays)
    return Pass(arrays["radiance"], arrays.get("xyz"), job.spp, job.index, seconds, dict(aovs))


def finished_passes(job_dir: str | Path) -> list[int]:
    """The sorted indices of the pass files in a job folder.

    The files are neither read nor checked (``load_passes``).

    Parameters
    ----------
    job_dir : str or Path
        The job folder.

    Returns
    -------
    list of int
        The indices; none if there is no folder.
    """
    job_dir = Path(job_dir)
    names = [path.name for path in job_dir.iterdir()] if job_dir.is_dir() else []
    return sorted(int(match.group(1)) for match in map(_PASS_FILE.match, names) if match)


def load_passes(job_dir: Path, seed: int, first_pass: int = 0) -> dict[int, Pass]:
    """The finished passes of a job folder, by index; temporary files of killed runs are removed.

    Parameters
    ----------
    job_dir : Path
        The job folder.
    seed : int
        The job's base seed.
    first_pass : int, optional
        Passes of the render the job extends (default 0).

    Returns
    -------
    dict of int to Pass
        The passes by index.

    Raises
    ------
    JobConflict
        For a pass file of another job or pass, or one holding a value that is not finite (``non_finite``).
    """
    passes = {}
    for path in Path(job_dir).iterdir():
        if path.name.endswith(".tmp"):
            path.unlink(missing_ok=True)
            continue
        match = _PASS_FILE.match(path.name)
        if not match:
            continue
        with np.load(path) as data:
            index = int(data["index"])
            if index != int(match.group(1)) or int(data["seed"]) != pass_seed(seed, first_pass + index):
                raise JobConflict("pass file", str(path), f"is pass {index} of Mitsuba seed {int(data['seed'])}, not "
                                  f"of this job: delete it (that pass is rendered again) or use another job folder "
                                  "(--job)")
            aovs = {key[len(_AOV_PREFIX):]: data[key] for key in data.files if key.startswith(_AOV_PREFIX)}
            found = non_finite(data["radiance"], aovs)
            if found:
                raise JobConflict("pass file", str(path), f"holds {found} (written by an earlier version): delete it "
                                  "(that pass is rendered again)")
            passes[index] = Pass(data["radiance"], data["xyz"] if "xyz" in data else None, int(data["spp"]),
                                 index, float(data["seconds"]), aovs)
    return passes


def _open_job(job_dir: Path, description: dict[str, Any]) -> None:
    """Make the job folder, or check that it holds this job (``JobConflict`` saying what differs)."""
    if job_dir.exists() and not job_dir.is_dir():
        raise InputError("job folder", str(job_dir), "is a file, not a job folder: name a folder (--job)")
    job_dir.mkdir(parents=True, exist_ok=True)
    path = job_dir / JOB_FILE
    if path.is_file():
        held = json.loads(path.read_text())
        differences = _differences(held, json.loads(json.dumps(description)))
        if differences:
            raise JobConflict("job folder", str(job_dir), f"holds another job ({'; '.join(differences)}): use "
                              "another job folder (--job), delete it, or rerun with the settings it holds")
    else:
        with atomic_output(path, ".tmp") as temporary:
            temporary.write_text(json.dumps(description, indent=2, sort_keys=True))


def _differences(held: dict[str, Any], wanted: dict[str, Any]) -> list[str]:
    """What differs between the job a folder holds and this run's.

    E.g. "its seed is 0, this run's 3" or "its Case differs in camera, sun".
    """
    differences = []
    for key in sorted(held.keys() | wanted.keys()):
        theirs, ours = held.get(key), wanted.get(key)
        if theirs == ours:
            continue
        if key == "case" and isinstance(theirs, dict):
            parts = sorted(k for k in theirs.keys() | ours.keys() if theirs.get(k) != ours.get(k))
            differences.append(f"its Case differs in {', '.join(parts)}")
        else:
            differences.append(f"its {key} is {theirs!r}, this run's {ours!r}")
    return differences


@contextmanager
def _job_folder(job_dir: Path, description: dict[str, Any]) -> Iterator[None]:
    """The job folder opened (``_open_job``) for the block.

    If the block fails and this call made the folder, the folder is removed unless it holds more
    than this run's ``job.json`` and ``.lock``: a run that saved no pass leaves nothing behind,
    and passes are never removed.
    """
    made = not job_dir.exists()
    try:
        _open_job(job_dir, description)
        yield
    except BaseException:
        if made and job_dir.is_dir() and {p.name for p in job_dir.iterdir()} <= {JOB_FILE, _LOCK_FILE}:
            shutil.rmtree(job_dir, ignore_errors=True)
        raise


# --------------------------------------------------------------------------- planning

class _Plan:
    """Which passes a request (a fixed spp or a target error) needs, given those done.

    ``spp_of(index)`` is the spp of a pass, ``met()`` the length of the prefix that answers the
    request or None, ``progress()`` the ``JobProgress``.
    """

    def __init__(self, spp: int | None, target_error: float | None, pass_spp: int, passes: dict[int, Pass]):
        if (spp is None) == (target_error is None):
            raise InputError("spp/target_error", (spp, target_error), "give exactly one")
        if target_error is not None and not (math.isfinite(target_error) and target_error > 0):
            raise InputError("target_error", target_error, "must be a positive number")
        if not isinstance(pass_spp, int) or pass_spp < 1:
            raise InputError("pass_spp", pass_spp, "must be a positive integer")
        self.target, self.pass_spp = target_error, pass_size(pass_spp)
        self.plan = None if spp is None else pass_plan(spp, pass_spp)
        self.passes = passes
        self.estimates: dict[int, float] = {}  # prefix length → estimate
        # Running Σ n_i, Σ n_i x_i, Σ n_i x_i² of the first ``summed`` passes (float64).
        self.summed, self.sums = 0, [0, 0.0, 0.0]
        self.parallel = 1  # passes rendered at once (a cluster's worker threads), for the ETA

    def check_folder(self, job_dir: Path, spp: int | None, pass_spp: int) -> None:
        """JobConflict unless the passes in ``job_dir`` are those of a fixed plan (pass i of ``plan[i]`` spp).

        The remedy names the --spp and --pass-spp of the folder's passes.
        """
        clash = next((i for i in sorted(self.passes) if self.plan and i < len(self.plan)
                      and self.passes[i].spp != self.plan[i]), None)
        if clash is None:
            return
        size = self.passes[clash].spp
        raise JobConflict("job folder", str(job_dir), f"its passes are of {size} spp, but this run's plan "
                          f"(spp={spp}, pass_spp={pass_spp}) has passes of {self.plan[clash]}: rerun with --spp "
                          f"{max(len(self.passes), MIN_PASSES) * size} --pass-spp {size} (its passes), use another "
                          "job folder (--job) or delete it")

    def spp_of(self, index: int) -> int:
        """Samples per pixel of pass ``index``: the finished pass's, the plan's, or the pass size."""
        if index in self.passes:
            return self.passes[index].spp
        return self.plan[index] if self.plan is not None else self.pass_spp

    def estimate(self, length: int) -> float | None:
        """The error estimate of the prefix of ``length`` passes (all of them finished)."""
        if length < 2:
            return None
        # Σ w_i (x_i − x̄)² = Σ w_i x_i² − x̄² from running sums, every prefix in turn: O(pixels) a
        # pass, not O(passes × pixels) as a merge would be (the final merge is ``merge_passes``).
        while self.summed < length:
            done = self.passes[self.summed]
            self.sums = [self.sums[0] + done.spp, self.sums[1] + done.spp * done.radiance,
                         self.sums[2] + done.spp * done.radiance ** 2]
            self.summed += 1
            if self.summed >= 2:
                total, first, second = self.sums
                mean = first / total
                variance = np.maximum(second / total - mean ** 2, 0.0) / (self.summed - 1)
                self.estimates[self.summed] = relative_error_p95(mean, np.sqrt(variance))
        return self.estimates[length]

    def contiguous(self) -> int:
        """The number of finished passes 0, 1, … without a gap."""
        length = 0
        while length in self.passes:
            length += 1
        return length

    def met(self) -> int | None:
        """The length of the prefix that answers the request, once it is finished, else None."""
        if self.plan is not None:
            return len(self.plan) if self.contiguous() >= len(self.plan) else None
        for length in range(MIN_PASSES, self.contiguous() + 1):
            if self.estimate(length) <= self.target:
                return length
        return None

    def predicted(self) -> int:
        """How many passes the request probably needs in all (the plan, or 1/√N scaling)."""
        if self.plan is not None:
            return len(self.plan)
        length = self.contiguous()
        estimate = self.estimate(length)
        if estimate is None or length < MIN_PASSES:
            return max(MIN_PASSES, length + 1)
        return max(length + 1, math.ceil(length * (estimate / self.target) ** 2))

    def progress(self) -> JobProgress:
        """The progress of the finished prefix, with an ETA from the mean seconds of its passes."""
        length = self.contiguous()
        seconds = [self.passes[i].seconds for i in range(length)]
        remaining = max(self.predicted() - length, 0)
        eta = remaining * float(np.mean(seconds)) / self.parallel if seconds else None
        return JobProgress(length, None if self.plan is None else len(self.plan),
                           sum(self.passes[i].spp for i in range(length)), self.estimate(length), self.target, eta)


# --------------------------------------------------------------------------- rendering

def render_job(case: Case, job_dir: str | Path, integrator: str = DEFAULT_INTEGRATOR, max_depth: int = -1,
               seed: int = 0, spp: int | None = None, target_error: float | None = None,
               pass_spp: int = DEFAULT_PASS_SPP, scheduler: Any = None,
               progress: Callable[[JobProgress], None] | None = None, deterministic: bool = True,
               device: str = "llvm", aovs: bool = False, first_pass: int = 0) -> Rendered:
    """Render a Case in a job folder to a number of samples or to a target error, reusing its finished passes.

    See the module docstring for what is merged. For a cluster, run one single-threaded worker
    process per core.

    Parameters
    ----------
    case : Case
        The Case.
    job_dir : str or Path
        The job folder.
    integrator : str, optional
        One of ``scenes.sky.INTEGRATORS`` (default ``DEFAULT_INTEGRATOR``).
    max_depth : int, optional
        Longest path, −1 (default): unbounded.
    seed : int, optional
        The base seed, default 0.
    spp : int, optional
        Samples per pixel; give exactly one of ``spp`` and ``target_error``.
    target_error : float, optional
        The error estimate (``scenes.render.relative_error_p95``, dimensionless) to reach, > 0.
    pass_spp : int, optional
        Most samples per pixel of a pass (default ``DEFAULT_PASS_SPP``).
    scheduler : Any, optional
        None (default) renders in this process; a ``dask.distributed`` scheduler address (or a
        ``Client``) renders the missing passes on that cluster.
    progress : callable, optional
        Called with a ``JobProgress`` after each new pass.
    deterministic : bool, optional
        True (default) renders each pass on one Dr.Jit thread (``scenes.render.single_thread``),
        so that a pass is bitwise the same wherever and whenever it is rendered; False uses every
        thread, and a pass rendered again may differ in its last float32 bits.
    device : str, optional
        "llvm" (default) or "cuda".
    aovs : bool, optional
        Ask the fast integrator for its AOVs.
    first_pass : int, optional
        The pass seeds continue another render of the same seed that had that many passes
        (``scenes.render.render_case``'s ``first_pass``); default 0.

    Returns
    -------
    Rendered
        The merged passes and the record.

    Raises
    ------
    InputError
        If a setting is invalid or no scheduler answers.
    JobConflict
        If the folder holds another job, or passes of another plan or job.
    """
    from skyref.plugins import use_mode
    from skyref.scenes.sky import check_integrator, integrator_dict, polarized_variant

    integrator_dict(integrator, max_depth, aovs)  # validate before anything is written
    check_integrator(case, integrator)
    planned = _Plan(spp, target_error, pass_spp, {}).plan
    pass_seed(seed, first_pass + (len(planned) - 1 if planned else 0))  # the seed (and a fixed plan's passes) checked
    check_pass_size(case.camera, max(planned) if planned else pass_size(pass_spp))
    use_mode(case.mode, device, polarized_variant(case, integrator))  # a missing device fails before the folder is made
    job_dir = Path(job_dir)
    description = _description(case, integrator, max_depth, seed, aovs, first_pass)
    start = time.perf_counter()
    with _job_folder(job_dir, description), locked(job_dir / _LOCK_FILE):
        plan = _Plan(spp, target_error, pass_spp, load_passes(job_dir, seed, first_pass))
        plan.check_folder(job_dir, spp, pass_spp)
        job = {"case": description["case"], "integrator": integrator, "max_depth": max_depth, "seed": seed,
               "aovs": aovs, "first_pass": first_pass}

        def pass_job(index: int) -> PassJob:
            return PassJob(**job, index=index, spp=plan.spp_of(index), deterministic=deterministic, device=device)

        def finished(index: int, result: tuple[np.ndarray, np.ndarray | None, dict, float]) -> None:
            plan.passes[index] = save_pass(job_dir, pass_job(index), *result)
            if progress:
                progress(plan.progress())

        if scheduler is None:
            while (length := plan.met()) is None:
                index = plan.contiguous()
                finished(index, render_pass(pass_job(index)))
        else:
            length = _render_distributed(scheduler, plan, pass_job, finished)
        prefix = [plan.passes[i] for i in range(length)]
    spp = [p.spp for p in prefix]
    mean, stderr, xyz = merge_passes(spp, [p.radiance for p in prefix],
                                     None if case.mode == "rgb" else [p.xyz for p in prefix])
    record = render_record(integrator, max_depth, seed, aovs, spp, sum(p.seconds for p in prefix),
                           time.perf_counter() - start, relative_error_p95(mean, stderr), target_error)
    return Rendered(mean, stderr, xyz, record, merge_aovs(spp, [p.aovs for p in prefix]))


#: Seconds to wait for a ``dask.distributed`` scheduler to answer before giving up (dask's own
#: default is 30 s); a scheduler on a reachable machine answers in well under a second.
SCHEDULER_TIMEOUT = 5.0


@contextmanager
def cluster_client(scheduler: Any, field: str = "scheduler") -> Iterator[Any]:
    """A ``dask.distributed`` Client for a scheduler; a Client made here is closed on leaving.

    Parameters
    ----------
    scheduler : Any
        An address (tcp://HOST:PORT), or a Client used as it is.
    field : str, optional
        The name the error message gives the scheduler (default "scheduler").

    Yields
    ------
    distributed.Client
        The client.

    Raises
    ------
    InputError
        Naming ``field`` when no scheduler answers at the address within ``SCHEDULER_TIMEOUT`` seconds.
    """
    from dask.distributed import Client

    if isinstance(scheduler, Client):
        yield scheduler
        return
    try:
        client = Client(scheduler, timeout=SCHEDULER_TIMEOUT)
    except (OSError, TimeoutError, ValueError, TypeError) as error:
        detail = "" if "timed out" in str(error).lower() else f" ({one_line(error, 120)})"
        raise InputError(field, scheduler, f"no dask scheduler answered within {SCHEDULER_TIMEOUT:g} s{detail}: "
                                           "start one there, or check the address (tcp://HOST:PORT)") from None
    try:
        yield client
    finally:
        client.close()


def _render_distributed(scheduler: Any, plan: _Plan, pass_job: Callable[[int], PassJob],
                        finished: Callable[[int, Any], None]) -> int:
    """Render the missing passes on a dask cluster; the length of the prefix that meets the request.

    Under a target error at most one round of idle workers runs past the request.
    """
    from dask.distributed import as_completed

    with cluster_client(scheduler) as client:
        slots = max(1, sum(client.nthreads().values()))
        plan.parallel = slots
        futures = {}

        def submit_more(pending: as_completed) -> None:
            # A fixed plan: every missing pass at once; a target error: keep each worker thread busy.
            limit = len(plan.plan) if plan.plan is not None else None
            busy = set(futures.values())
            index = 0
            while (index < limit) if limit is not None else len(futures) < slots:
                if index not in plan.passes and index not in busy:
                    future = client.submit(render_pass, pass_job(index), pure=False)
                    futures[future] = index
                    pending.add(future)
                index += 1

        pending = as_completed()
        submit_more(pending)
        while (length := plan.met()) is None:
            future = next(pending)
            finished(futures.pop(future), future.result())
            if plan.met() is None:
                submit_more(pending)
        for future in futures:
            future.cancel()
        return length

