"""Resumable, distributed renders in a job folder (issue: convergence and jobs).

Tiny Cases (a few ``directions`` pixels), a few samples per pass: each pass is milliseconds.
"""

import math
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from skyref.atmosphere import load_atmosphere
from skyref.errors import InputError
from skyref.scenes.case import Case, sun_direction
import skyref.scenes.job as job_module
from skyref.scenes.job import (MIN_PASSES, JobConflict, JobProgress, PassJob, finished_passes, load_passes,
                               merge_passes, pass_path, relative_error_p95, render_job, render_pass, save_pass)
from skyref.scenes.render import render_case

EARTH = load_atmosphere("earth-bruneton")
VIEWS = [(90, 0), (45, 0), (10, 20), (3, 0), (20, 180), (60, 45)]


def tiny_case(mode: str = "rgb") -> Case:
    directions = [sun_direction(math.radians(e), math.radians(a)).tolist() for e, a in VIEWS]
    camera = {"projection": "directions", "width": len(directions), "height": 1, "directions": directions}
    return Case(EARTH, math.radians(10.0), camera=camera, mode=mode)


CASE = tiny_case()


def assert_same(a, b):
    assert np.array_equal(a.radiance, b.radiance)
    assert np.array_equal(a.stderr, b.stderr)
    assert (a.xyz is None) == (b.xyz is None)
    if a.xyz is not None:
        assert np.array_equal(a.xyz, b.xyz)
    assert a.record["passes"] == b.record["passes"]


def pass_files(job_dir):
    return sorted(p.name for p in job_dir.iterdir() if p.name.startswith("pass_"))


def assert_close(a, b):
    """Equal but for the last float32 bits of the film (``render_case`` uses every thread)."""
    assert np.allclose(a.radiance, b.radiance, rtol=1e-5, atol=0)
    assert np.allclose(a.stderr, b.stderr, rtol=1e-3, atol=1e-12)
    assert a.record["passes"] == b.record["passes"]


def test_fixed_spp_job_equals_render_case(tmp_path):
    """The same passes, seeds and merge as ``render_case``; bitwise the same in another folder."""
    reports = []
    job = render_job(CASE, tmp_path / "job", seed=3, spp=64, pass_spp=16, progress=reports.append)
    assert_close(job, render_case(CASE, 64, seed=3, pass_spp=16))
    assert_same(job, render_job(CASE, tmp_path / "other", seed=3, spp=64, pass_spp=16))
    assert job.record["spp"] == 64 and job.record["passes"] == [16] * 4
    assert pass_files(tmp_path / "job") == [f"pass_{i:05d}.npz" for i in range(4)]
    assert [r.passes for r in reports] == [1, 2, 3, 4] and reports[0].estimate is None
    assert reports[-1].planned == 4 and reports[-1].eta == 0 and "pass 4/4" in reports[-1].line()
    # Done: a rerun renders nothing and gives the same result.
    again = render_job(CASE, tmp_path / "job", seed=3, spp=64, pass_spp=16, progress=reports.append)
    assert_same(again, job) and len(reports) == 4


def test_spectral_job(tmp_path):
    case = tiny_case("spectral")
    job = render_job(case, tmp_path / "job", seed=1, spp=8, pass_spp=2)
    assert job.xyz is not None and job.xyz.shape == job.radiance.shape
    assert_close(job, render_case(case, 8, seed=1, pass_spp=2))
    assert_same(job, render_job(case, tmp_path / "other", seed=1, spp=8, pass_spp=2))


def test_interrupted_job_resumes_to_the_same_result(tmp_path):
    full = render_job(CASE, tmp_path / "full", seed=5, spp=96, pass_spp=16)

    def stop_after_two(report: JobProgress) -> None:
        if report.passes == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        render_job(CASE, tmp_path / "job", seed=5, spp=96, pass_spp=16, progress=stop_after_two)
    assert sorted(p.name for p in (tmp_path / "job").iterdir()) == [".lock", "job.json", "pass_00000.npz",
                                                                    "pass_00001.npz"]
    assert_same(render_job(CASE, tmp_path / "job", seed=5, spp=96, pass_spp=16), full)
    # A lost pass in the middle is rendered again, the same.
    pass_path(tmp_path / "job", 3).unlink()
    assert_same(render_job(CASE, tmp_path / "job", seed=5, spp=96, pass_spp=16), full)


def test_sigkill_mid_job_then_rerun(tmp_path):
    """A process killed with SIGKILL while rendering leaves only complete passes."""
    job_dir = tmp_path / "job"
    PASSES = 100
    script = (
        "import sys; sys.path.insert(0, {tests!r}); from test_job import CASE; "
        "from skyref.scenes.job import render_job; "
        "render_job(CASE, {job!r}, seed=2, spp={passes} * 16, pass_spp=16)"
    ).format(tests=os.path.dirname(__file__), job=str(job_dir), passes=PASSES)
    process = subprocess.Popen([sys.executable, "-c", script])
    try:
        deadline = time.monotonic() + 60
        while not pass_path(job_dir, 1).exists():
            assert process.poll() is None, "the render ended before it could be killed"
            assert time.monotonic() < deadline
            time.sleep(0.01)
        os.kill(process.pid, signal.SIGKILL)
        assert process.wait(timeout=30) == -signal.SIGKILL
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    done = load_passes(job_dir, seed=2)
    assert 2 <= len(done) < PASSES
    resumed = render_job(CASE, job_dir, seed=2, spp=PASSES * 16, pass_spp=16)
    assert not [p for p in job_dir.iterdir() if p.name.endswith(".tmp")]
    assert_same(resumed, render_job(CASE, tmp_path / "uninterrupted", seed=2, spp=PASSES * 16, pass_spp=16))


def test_target_error_converges_and_refines(tmp_path):
    """With volpathmis: noisy enough that the targets take several passes (fast meets them in 4)."""
    coarse_reports = []
    coarse = render_job(CASE, tmp_path / "job", seed=7, target_error=0.5, pass_spp=36, integrator="volpathmis",
                        progress=coarse_reports.append)
    assert coarse.record["relative_error_p95"] <= 0.5 * (1 + 1e-9)
    assert coarse.record["relative_error_p95"] == relative_error_p95(coarse.radiance, coarse.stderr)
    assert len(coarse.record["passes"]) >= MIN_PASSES and set(coarse.record["passes"]) == {36}
    assert coarse_reports[-1].estimate <= 0.5 < coarse_reports[-2].estimate or len(coarse_reports) == MIN_PASSES
    assert all(r.target == 0.5 for r in coarse_reports) and coarse_reports[-1].eta is not None
    first_passes = {name: (tmp_path / "job" / name).read_bytes() for name in pass_files(tmp_path / "job")}

    fine = render_job(CASE, tmp_path / "job", seed=7, target_error=0.25, pass_spp=36, integrator="volpathmis")
    assert fine.record["relative_error_p95"] <= 0.25 * (1 + 1e-9)
    assert len(fine.record["passes"]) > len(coarse.record["passes"])
    assert all((tmp_path / "job" / name).read_bytes() == data for name, data in first_passes.items())
    # Refining gives what a fresh render to the smaller target gives; asking for the coarse
    # target again gives the coarse result (the shortest prefix that meets it).
    assert_same(fine, render_job(CASE, tmp_path / "fresh", seed=7, target_error=0.25, pass_spp=36,
                                 integrator="volpathmis"))
    assert_same(coarse, render_job(CASE, tmp_path / "job", seed=7, target_error=0.5, pass_spp=36,
                                   integrator="volpathmis"))
    # A fixed spp that is a multiple of pass_spp reuses the same passes.
    spp = 32 * len(fine.record["passes"])
    assert_same(fine, render_job(CASE, tmp_path / "job", seed=7, spp=spp, pass_spp=36, integrator="volpathmis"))


def test_job_folder_of_another_job_or_plan_is_refused_in_one_line_with_the_remedy(tmp_path):
    job = tmp_path / "job"
    render_job(CASE, job, seed=1, spp=16, pass_spp=4)

    def refused(pattern: str, **request) -> str:
        with pytest.raises(JobConflict, match=pattern) as error:
            render_job(request.pop("case", CASE), job, **request)
        assert "\n" not in str(error.value) and isinstance(error.value, InputError)
        return str(error.value)

    message = refused("another job", seed=2, spp=16, pass_spp=4)
    assert message == (f"job folder = {str(job)!r}: holds another job (its seed is 1, this run's 2): use another job "
                       "folder (--job), delete it, or rerun with the settings it holds")
    assert "its Case differs in sun; its integrator is 'fast', this run's 'volpathmis'" in \
        refused("another job", case=Case(EARTH, math.radians(20.0), camera=CASE.camera), seed=1, spp=16, pass_spp=4,
                integrator="volpathmis")
    message = refused("plan", seed=1, spp=24, pass_spp=8)
    assert message == (f"job folder = {str(job)!r}: its passes are of 4 spp, but this run's plan (spp=24, "
                       "pass_spp=8) has passes of 6: rerun with --spp 16 --pass-spp 4 (its passes), use another "
                       "job folder (--job) or delete it")
    render_job(CASE, job, seed=1, spp=16, pass_spp=4)  # the remedy works
    # A pass of another job (here: of seed 2) in the folder.
    render_job(CASE, tmp_path / "other", seed=2, spp=16, pass_spp=4)
    shutil.copy(pass_path(tmp_path / "other", 3), pass_path(job, 3))
    assert refused("pass file", seed=1, spp=16, pass_spp=4) == (
        f"pass file = {str(pass_path(job, 3))!r}: is pass 3 of Mitsuba seed 131075, not of this job: delete it (that "
        "pass is rendered again) or use another job folder (--job)")
    with pytest.raises(InputError):
        render_job(CASE, job, seed=1)
    with pytest.raises(InputError):
        render_job(CASE, job, seed=1, target_error=0.0)
    with pytest.raises(InputError, match="spp"):
        render_job(CASE, tmp_path / "bad", seed=1, spp=2)
    assert not (tmp_path / "bad").exists()  # nothing written for a bad request
    (tmp_path / "file").write_text("")
    with pytest.raises(InputError, match="is a file, not a job folder"):
        render_job(CASE, tmp_path / "file", spp=16)


def _no_scheduler(monkeypatch, job):
    monkeypatch.setattr(job_module, "SCHEDULER_TIMEOUT", 0.5)
    return render_job(CASE, job, spp=16, pass_spp=4, scheduler="tcp://127.0.0.1:9")


def _failing_pass(error: BaseException):
    """A run whose first pass raises ``error``."""
    def fail(pass_job):
        raise error

    def run(monkeypatch, job):
        monkeypatch.setattr(job_module, "render_pass", fail)
        return render_job(CASE, job, spp=16, pass_spp=4)
    return run


@pytest.mark.parametrize("run, error", [
    (_failing_pass(RuntimeError("plugin crashed")), RuntimeError),   # a model or plugin that raises
    (_failing_pass(InputError("x", 1, "bad")), InputError),            # bad input found while rendering
    (_failing_pass(KeyboardInterrupt()), KeyboardInterrupt),           # Ctrl-C before the first pass
    (_no_scheduler, InputError),                                       # no cluster at the address
])
def test_a_run_that_saves_no_pass_leaves_no_job_folder_it_made(run, error, tmp_path, monkeypatch):
    with pytest.raises(error):
        run(monkeypatch, tmp_path / "new" / "job")
    assert list((tmp_path / "new").iterdir()) == []
    (tmp_path / "mine").mkdir()  # a folder that was there before is kept, and so are passes
    with pytest.raises(error):
        run(monkeypatch, tmp_path / "mine")
    assert sorted(p.name for p in (tmp_path / "mine").iterdir()) == [".lock", "job.json"]


def test_a_failure_after_a_pass_keeps_the_folder_and_its_passes(tmp_path, monkeypatch):
    def fail_on_the_second(pass_job):
        if pass_job.index == 1:
            raise RuntimeError("plugin crashed")
        return render_pass(pass_job)

    monkeypatch.setattr(job_module, "render_pass", fail_on_the_second)
    with pytest.raises(RuntimeError):
        render_job(CASE, tmp_path / "job", spp=16, pass_spp=4)
    assert finished_passes(tmp_path / "job") == [0] and finished_passes(tmp_path / "none") == []


def test_a_job_that_continues_an_earlier_render_uses_the_next_pass_seeds(tmp_path):
    job = render_job(CASE, tmp_path / "job", seed=3, spp=16, pass_spp=4, first_pass=4)
    assert_same(job, render_case(CASE, 16, seed=3, pass_spp=4, first_pass=4))
    assert int(np.load(pass_path(tmp_path / "job", 0))["seed"]) == 3 * 65536 + 4
    assert len(load_passes(tmp_path / "job", 3, first_pass=4)) == 4
    with pytest.raises(JobConflict, match="its first_pass is 4, this run's 8"):
        render_job(CASE, tmp_path / "job", seed=3, spp=16, pass_spp=4, first_pass=8)


@pytest.mark.parametrize("seed", [65536, -1])
def test_a_seed_outside_the_range_is_refused_before_the_folder_is_made(seed, tmp_path):
    for request in ({"spp": 16, "pass_spp": 4}, {"target_error": 0.1}):
        with pytest.raises(InputError, match=r"seed = .*\[0, 65535\]"):
            render_job(CASE, tmp_path / "job", seed=seed, **request)
    with pytest.raises(InputError, match="passes"):
        PassJob(CASE.to_dict(), "fast", -1, 0, 65536, 1).mitsuba_seed  # a target error's 65537th pass
    assert list(tmp_path.iterdir()) == []


def test_merge_and_estimate():
    images = [np.full((1, 2, 3), v) for v in (1.0, 2.0, 3.0)]
    mean, stderr, xyz = merge_passes([1, 1, 2], images, images)
    assert np.allclose(mean, 2.25) and np.array_equal(xyz, mean)
    assert np.allclose(stderr, math.sqrt((0.25 * 1.25 ** 2 + 0.25 * 0.25 ** 2 + 0.5 * 0.75 ** 2) / 2))
    radiance = np.array([[[1.0, 1.0, 1e-9]]]).repeat(4, axis=1)
    assert relative_error_p95(radiance, 0.1 * np.ones_like(radiance)) == pytest.approx(0.1)  # the dark channel left out
    assert relative_error_p95(np.zeros((1, 1, 3)), np.zeros((1, 1, 3))) == 0.0


def test_running_estimate_matches_the_merge():
    """The stopping estimate (running sums) is the merge's, for any prefix, asked in any order."""
    from skyref.scenes.job import Pass, _Plan

    rng = np.random.default_rng(0)
    passes = {i: Pass(rng.uniform(1.0, 2.0, (2, 3, 3)), None, n, i, 0.0) for i, n in enumerate([8, 8, 5, 8, 3, 8])}
    plan = _Plan(None, 0.01, 8, passes)
    for length in (5, 3, 6, 2):
        prefix = [passes[i] for i in range(length)]
        mean, stderr, _ = merge_passes([p.spp for p in prefix], [p.radiance for p in prefix])
        assert plan.estimate(length) == pytest.approx(relative_error_p95(mean, stderr), rel=1e-9)
    assert plan.estimate(1) is None and plan.met() is None and plan.predicted() > 6


def test_render_pass_is_deterministic_and_picklable():
    import pickle

    job = PassJob(CASE.to_dict(), "volpathmis", -1, 4, 9, 8)
    assert pickle.loads(pickle.dumps(job)) == job
    a, _, _, _ = render_pass(job)
    b, _, _, _ = render_pass(pickle.loads(pickle.dumps(job)))
    assert np.array_equal(a, b) and a.shape == (1, len(VIEWS), 3)


def test_dask_cluster_equals_local(tmp_path):
    import dask.distributed as distributed
    local_fixed = render_job(CASE, tmp_path / "local-fixed", seed=11, spp=8 * 16, pass_spp=16)
    local_target = render_job(CASE, tmp_path / "local-target", seed=11, target_error=0.4, pass_spp=36)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) \
            as cluster:
        reports = []
        fixed = render_job(CASE, tmp_path / "dask-fixed", seed=11, spp=8 * 16, pass_spp=16,
                           scheduler=cluster.scheduler_address, progress=reports.append)
        target = render_job(CASE, tmp_path / "dask-target", seed=11, target_error=0.4, pass_spp=36,
                            scheduler=cluster.scheduler_address)
    assert_same(fixed, local_fixed)
    assert_same(target, local_target)
    assert len(reports) == 8


def test_a_non_finite_pass_is_not_saved_and_one_on_disk_is_named_with_its_remedy(tmp_path):
    """A NaN pass is a renderer's bug: it is reported with its seed and not saved, so the folder stays usable;
    a pass file holding one (an earlier version's) is exit 2 naming the file and saying to delete it."""
    job = PassJob(CASE.to_dict(), "fast", -1, 0, 2, 8)
    radiance = np.ones((1, 4, 3))
    radiance[0, 3, 1] = np.nan
    with pytest.raises(RuntimeError, match=r"pass 2 \(Mitsuba seed 2\) rendered a NaN in radiance at pixel \(0, 3\)"):
        save_pass(tmp_path, job, radiance, None, {}, 1.0)
    assert finished_passes(tmp_path) == []
    depth = np.full((1, 4, 1), np.inf)          # +inf depth (no surface) is finite enough
    save_pass(tmp_path, job, np.ones((1, 4, 3)), None, {"depth": depth}, 1.0)
    assert finished_passes(tmp_path) == [2]
    with np.load(tmp_path / "pass_00002.npz") as data:
        arrays = dict(data)
    arrays["aov_depth"] = np.full((1, 4, 1), np.nan)
    np.savez(tmp_path / "pass_00002.npz", **arrays)
    with pytest.raises(JobConflict, match="pass_00002.npz.*holds a NaN in depth at pixel .0, 0.*delete it"):
        load_passes(tmp_path, 0)
