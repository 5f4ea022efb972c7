"""Resumable, optionally distributed renders of a Case: passes accumulated in a job folder.

A job is a Case with its render settings (integrator, max_depth, seed). Its passes are
numbered 0, 1, …; pass ``i`` of ``n_i`` samples per pixel is one ``mi.render`` with the
seed ``pass_seed(seed, i)`` (``scenes.render``), so a pass image depends only on the job
and ``(i, n_i)``, never on where or when it was rendered.

The job folder holds
- ``job.json``: the job (``Case.to_dict()``, integrator, max_depth, seed); a folder of
  another job is refused;
- ``pass_00012.npz``: one finished pass (``radiance`` (H, W, 3) float64, ``xyz`` in
  spectral mode, ``spp``, ``index``, ``seed`` — the Mitsuba seed —, ``seconds``), written
  to a temporary file and moved into place (``os.replace``), so a killed process (SIGINT
  or SIGKILL) leaves only complete passes; stale temporary files are removed.
A lock (``fcntl.flock`` on ``.lock``, released by the kernel when the process dies) keeps
two processes from rendering the same job at once.

``render_job`` loads the finished passes, renders the missing ones and merges them
(``merge_passes``: the sample-weighted mean and the standard error
Σ w_i (x_i − x̄)²/(P − 1), w_i = n_i/N, of ``render_case``). What it merges is a
deterministic function of the job and the request:
- ``spp=N``: the passes of ``pass_plan(N, pass_spp)``; the passes already in the folder
  must be a prefix of that plan (a folder rendered to a target error is one, for N a
  multiple of its pass size);
- ``target_error=REL``: the shortest prefix 0..k−1 of the passes, k ≥ ``MIN_PASSES``,
  whose error estimate (``relative_error``: the 95th percentile of stderr/radiance over
  the pixel channels with radiance above ``NEGLIGIBLE`` × the median positive radiance)
  is ≤ REL; passes beyond the folder's are of ``pass_size(pass_spp)`` samples (the largest
  count ≤ pass_spp that the sampler takes). A smaller target
  later keeps every pass and adds more (refinement).
So an interrupted run, rerun, gives bitwise the result of an uninterrupted one, and a
distributed run (``scheduler``: a ``dask.distributed`` scheduler address) the result of
a local one: workers get only ``PassJob`` descriptions (plain data) and run
``render_pass``, which builds the scene in the worker process (once per process per job).
"""

from __future__ import annotations

import json
import math
import re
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
from skyref.scenes.render import (DEFAULT_INTEGRATOR, DEFAULT_PASS_SPP, MIN_PASSES, Rendered, _pass_image, check_pass_size,
                                  merge_aovs, merge_passes, pass_plan, pass_size, pass_seed, single_thread)

#: Pixel channels with radiance at most this fraction of the median positive radiance are
#: left out of the error estimate (their relative error is meaningless, e.g. a black ground).
NEGLIGIBLE = 1e-3
#: The percentile of the per-pixel-channel relative standard error that must reach the target.
PERCENTILE = 95.0
JOB_FILE = "job.json"
_PASS_FILE = re.compile(r"^pass_(\d{5,})\.npz$")
_AOV_PREFIX = "aov_"


@dataclass(frozen=True)
class PassJob:
    """One pass of a job, as plain (picklable) data: what a worker gets."""

    case: dict[str, Any]
    integrator: str
    max_depth: int
    seed: int
    index: int
    spp: int
    deterministic: bool = True
    device: str = "llvm"
    aovs: bool = False

    @property
    def mitsuba_seed(self) -> int:
        return pass_seed(self.seed, self.index)


@dataclass(frozen=True)
class Pass:
    """A finished pass: ``radiance`` (H, W, 3), ``xyz`` or None, its samples, index, seconds
    and the integrator's AOVs (``render.aov_layers``)."""

    radiance: np.ndarray
    xyz: np.ndarray | None
    spp: int
    index: int
    seconds: float
    aovs: dict[str, np.ndarray] = field(default_factory=dict)


@dataclass(frozen=True)
class JobProgress:
    """Reported after each new pass: ``passes`` finished (of ``planned``, None under a target
    error), their ``spp``, the ``estimate`` (``relative_error``, None below 2 passes), the
    ``target`` error (or None) and the ``eta`` in seconds (None when unknown)."""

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
            text += f", p{PERCENTILE:g} relative stderr {self.estimate:.4g}"
            if self.target is not None:
                text += f" (target {self.target:g})"
        if self.eta is not None:
            text += f", ETA {self.eta:.0f} s"
        return text


# --------------------------------------------------------------------------- merging

def relative_error(radiance: np.ndarray, stderr: np.ndarray) -> float:
    """The ``PERCENTILE``th percentile of stderr/radiance over the pixel channels whose
    radiance exceeds ``NEGLIGIBLE`` × the median positive radiance (0 for a black image)."""
    positive = radiance[radiance > 0]
    if positive.size == 0:
        return 0.0
    mask = radiance > NEGLIGIBLE * np.median(positive)
    return float(np.percentile(stderr[mask] / radiance[mask], PERCENTILE))


# --------------------------------------------------------------------------- worker side

_SCENES: dict[str, Any] = {}  # the scene of the last job a process rendered, by job key


def _scene_key(job: PassJob) -> str:
    return json.dumps({"case": job.case, "integrator": job.integrator, "max_depth": job.max_depth, "aovs": job.aovs},
                      sort_keys=True)


def render_pass(job: PassJob) -> tuple[np.ndarray, np.ndarray | None, dict[str, np.ndarray], float]:
    """(radiance (H, W, 3), xyz or None, AOVs, seconds) of one pass; what workers run. The scene
    is built in this process and kept for the next pass of the same job."""
    import mitsuba as mi

    from skyref.plugins import use_mode, variant_of
    from skyref.scenes.sky import integrator_dict, sky_scene

    case = Case.from_dict(job.case)
    key = _scene_key(job)
    if key not in _SCENES or mi.variant() != variant_of(case.mode, job.device):
        _SCENES.clear()
        use_mode(case.mode, job.device)
        _SCENES[key] = sky_scene(case, integrator_dict(job.integrator, job.max_depth, job.aovs))
    start = time.perf_counter()
    with single_thread(job.deterministic):
        radiance, xyz, aovs = _pass_image(_SCENES[key], job.spp, job.mitsuba_seed, case.mode)
    return radiance, xyz, aovs, time.perf_counter() - start


# --------------------------------------------------------------------------- the job folder

def _description(case: Case, integrator: str, max_depth: int, seed: int, aovs: bool) -> dict[str, Any]:
    return {"case": case.to_dict(), "integrator": integrator, "max_depth": max_depth, "seed": seed, "aovs": aovs}


def pass_path(job_dir: Path, index: int) -> Path:
    return Path(job_dir) / f"pass_{index:05d}.npz"


def save_pass(job_dir: Path, job: PassJob, radiance: np.ndarray, xyz: np.ndarray | None,
              aovs: dict[str, np.ndarray], seconds: float) -> Pass:
    arrays = {"radiance": np.asarray(radiance, dtype=np.float64), "spp": job.spp, "index": job.index,
              "seed": job.mitsuba_seed, "seconds": seconds}
    if xyz is not None:
        arrays["xyz"] = np.asarray(xyz, dtype=np.float64)
    arrays.update({_AOV_PREFIX + name: np.asarray(layer, dtype=np.float64) for name, layer in aovs.items()})
    with atomic_output(pass_path(job_dir, job.index), ".tmp") as temporary, open(temporary, "wb") as handle:
        np.savez(handle, **arrays)
    return Pass(arrays["radiance"], arrays.get("xyz"), job.spp, job.index, seconds, dict(aovs))


def load_passes(job_dir: Path, seed: int) -> dict[int, Pass]:
    """The finished passes of a job folder, by index (temporary files of killed runs removed)."""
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
            if index != int(match.group(1)) or int(data["seed"]) != pass_seed(seed, index):
                raise InputError("job folder", str(path), "pass file of another job or pass")
            aovs = {key[len(_AOV_PREFIX):]: data[key] for key in data.files if key.startswith(_AOV_PREFIX)}
            passes[index] = Pass(data["radiance"], data["xyz"] if "xyz" in data else None, int(data["spp"]),
                                 index, float(data["seconds"]), aovs)
    return passes


def _open_job(job_dir: Path, description: dict[str, Any]) -> None:
    job_dir.mkdir(parents=True, exist_ok=True)
    path = job_dir / JOB_FILE
    if path.is_file():
        if json.loads(path.read_text()) != json.loads(json.dumps(description)):
            raise InputError("job folder", str(job_dir), "holds another job (Case or render settings differ)")
    else:
        with atomic_output(path, ".tmp") as temporary:
            temporary.write_text(json.dumps(description, indent=2, sort_keys=True))


# --------------------------------------------------------------------------- planning

class _Plan:
    """Which passes a request needs, given those done: ``wanted(index)`` the spp of pass
    ``index`` (None once the request is met), ``done(passes)`` the merged prefix length or None."""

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
        if self.plan is not None:
            for index, done in passes.items():
                if index < len(self.plan) and done.spp != self.plan[index]:
                    raise InputError("job folder", f"pass {index} has {done.spp} spp",
                                     f"the plan of spp={spp}, pass_spp={pass_spp} needs {self.plan[index]}; "
                                     "use a new folder or the same --spp/--pass-spp")

    def spp_of(self, index: int) -> int:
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
                self.estimates[self.summed] = relative_error(mean, np.sqrt(variance))
        return self.estimates[length]

    def contiguous(self) -> int:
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
        length = self.contiguous()
        seconds = [self.passes[i].seconds for i in range(length)]
        remaining = max(self.predicted() - length, 0)
        eta = remaining * float(np.mean(seconds)) / self.parallel if seconds else None
        return JobProgress(length, None if self.plan is None else len(self.plan),
                           sum(self.passes[i].spp for i in range(length)), self.estimate(length), self.target, eta)


# --------------------------------------------------------------------------- rendering

def render_job(case: Case, job_dir: str | Path, integrator: str = DEFAULT_INTEGRATOR, max_depth: int = -1, seed: int = 0,
               spp: int | None = None, target_error: float | None = None, pass_spp: int = DEFAULT_PASS_SPP,
               scheduler: Any = None, progress: Callable[[JobProgress], None] | None = None,
               deterministic: bool = True, device: str = "llvm", aovs: bool = False) -> Rendered:
    """Render ``case`` in the job folder ``job_dir`` to ``spp`` samples per pixel or to a
    ``target_error`` (module docstring), reusing its finished passes; ``progress`` after each
    new pass. ``scheduler``: None renders in this process; a ``dask.distributed`` scheduler
    address (or a ``Client``) renders the missing passes on that cluster. ``deterministic``
    renders each pass on one Dr.Jit thread (``scenes.render.single_thread``), so that a pass is bitwise
    the same wherever and whenever it is rendered; False uses every thread, and a pass
    rendered again may differ in its last float32 bits. (For a cluster, run one
    single-threaded worker process per core.)"""
    from skyref.plugins import use_mode
    from skyref.scenes.sky import check_integrator, integrator_dict

    integrator_dict(integrator, max_depth, aovs)  # validate before anything is written
    check_integrator(case, integrator)
    planned = _Plan(spp, target_error, pass_spp, {}).plan
    pass_seed(seed, len(planned) - 1 if planned else 0)  # the seed (and a fixed plan's passes) checked
    check_pass_size(case.camera, max(planned) if planned else pass_size(pass_spp))
    use_mode(case.mode, device)  # a device that is missing here fails before the folder is made
    job_dir = Path(job_dir)
    description = _description(case, integrator, max_depth, seed, aovs)
    start = time.perf_counter()
    _open_job(job_dir, description)
    with locked(job_dir / ".lock"):
        plan = _Plan(spp, target_error, pass_spp, load_passes(job_dir, seed))
        job = {"case": description["case"], "integrator": integrator, "max_depth": max_depth, "seed": seed,
               "aovs": aovs}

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
    return Rendered(mean, stderr, xyz, _record(description, prefix, relative_error(mean, stderr), target_error,
                                               time.perf_counter() - start), merge_aovs(spp, [p.aovs for p in prefix]))


#: Seconds to wait for a ``dask.distributed`` scheduler to answer before giving up (dask's own
#: default is 30 s); a scheduler on a reachable machine answers in well under a second.
SCHEDULER_TIMEOUT = 5.0


@contextmanager
def cluster_client(scheduler: Any, field: str = "scheduler") -> Iterator[Any]:
    """A ``dask.distributed`` Client for ``scheduler`` (an address, or a Client used as it is);
    a Client made here is closed on leaving. InputError naming ``field`` when no scheduler answers
    at the address within ``SCHEDULER_TIMEOUT`` seconds."""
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
    """Render the missing passes on a dask cluster (at most one round of idle workers past
    the request under a target error); the length of the prefix that meets the request."""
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


def _record(description: dict[str, Any], passes: list[Pass], estimate: float, target: float | None,
            seconds: float) -> dict[str, Any]:
    import drjit as dr
    import mitsuba as mi

    from skyref import __version__

    return {"integrator": description["integrator"], "spp": sum(p.spp for p in passes),
            "passes": [p.spp for p in passes], "seed": description["seed"], "max_depth": description["max_depth"],
            "aovs": description["aovs"],
            "seconds": sum(p.seconds for p in passes), "wall_seconds": seconds,
            "relative_error_p95": estimate, "target_error": target,
            "versions": {"skyref": __version__, "mitsuba": mi.__version__, "drjit": dr.__version__},
            "ground": "float64-built triangle mesh in the observer frame (scenes.ground)"}
