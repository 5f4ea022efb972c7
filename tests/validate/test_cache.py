"""The reference cache: keyed by content (not spp), reused, extended with more samples, safe
against interruption and against two concurrent runs.

Tiny: one 16×8 latlong Case at 16 spp, extended to 40 spp, the same interrupted and resumed;
everything else uses a fake renderer (the cache's behaviour, not Mitsuba's, is under test here).
"""

import json
import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import skyref.validate.cache as cache_module
from skyref.scenes.case import Case
from skyref.scenes.reference import read_reference
from skyref.scenes.job import finished_passes
from skyref.scenes.render import (DEFAULT_INTEGRATOR, Rendered, combined, pass_plan, pass_seed, relative_error_p95,
                                  render_case)
from skyref.scenes.suite import suite_case
from skyref.validate.cache import ReferenceCache, cache_key, kept_passes, render_missing, rendered_from

FIRST_SPP, TOTAL_SPP = 16, 40  # extension: 24 more spp, so the two parts weigh 0.4 and 0.6


def tiny(sun: float = 20.0, **changes) -> Case:
    spec = dict(atmosphere="earth-bruneton", turbidity=None, sun=sun, altitude=2.0, projection="latlong",
                mode="rgb", width=16, spp=FIRST_SPP)
    spec.update(changes)
    return suite_case(**spec).case


def fake_render(calls: list, case, spp, integrator, max_depth, seed, first_pass, aovs, deterministic) -> Rendered:
    """A flat image of 0.5, the call recorded in ``calls``."""
    calls.append({"spp": spp, "seed": seed, "first_pass": first_pass, "integrator": integrator,
                  "max_depth": max_depth, "aovs": aovs, "deterministic": deterministic})
    shape = (case.camera["height"], case.camera["width"], 3)
    return Rendered(np.full(shape, 0.5), np.full(shape, 0.01), None,
                    {"integrator": integrator, "spp": spp, "passes": pass_plan(spp), "seed": seed,
                     "max_depth": max_depth, "seconds": 0.0})


@pytest.fixture
def calls(monkeypatch) -> list:
    """The renders asked for: ``render_job`` (the cache's renders here) and ``render_case`` (on a
    cluster: ``render_missing``) replaced by ``fake_render``."""
    made = []

    def job(case, job_dir, integrator, max_depth, seed, spp, first_pass, aovs, deterministic, progress):
        return fake_render(made, case, spp, integrator, max_depth, seed, first_pass, aovs, deterministic)

    def whole(case, spp, integrator, max_depth, seed, first_pass, aovs, deterministic=True):
        return fake_render(made, case, spp, integrator, max_depth, seed, first_pass, aovs, deterministic)

    monkeypatch.setattr(cache_module, "render_job", job)
    monkeypatch.setattr(cache_module, "render_case", whole)
    return made


def exr_files(folder: Path) -> list[str]:
    """Every file in the folder but the lock files."""
    return sorted(p.name for p in folder.iterdir() if not p.name.endswith(".lock"))


@pytest.fixture(scope="module")
def extended(tmp_path_factory):
    """A reference rendered at 16 spp, then extended to 40; the calls the cache made and
    what it returned each time."""
    folder = tmp_path_factory.mktemp("cache")
    cache = ReferenceCache(folder)
    case = tiny()
    calls = []
    original = cache_module.render_job

    def spy(*args, **kwargs):
        calls.append((args, kwargs))
        return original(*args, **kwargs)

    cache_module.render_job = spy
    try:
        first, first_what = cache.reference(case, FIRST_SPP)
        first_copy = read_reference(first.path)  # before the extension replaces the file
        second, second_what = cache.reference(case, TOTAL_SPP)
    finally:
        cache_module.render_job = original
    return {"folder": folder, "cache": cache, "case": case, "calls": calls, "first": first_copy,
            "first_what": first_what, "second": second, "second_what": second_what}


def test_first_request_renders_and_the_same_request_is_cached(extended, monkeypatch):
    assert extended["first_what"] == "rendered"
    assert extended["first"].render["spp"] == FIRST_SPP
    assert exr_files(extended["folder"]) == [extended["second"].path.name]

    def no_render(*args, **kwargs):
        raise AssertionError("a cached reference was rendered again")

    monkeypatch.setattr(cache_module, "render_job", no_render)
    for spp in (TOTAL_SPP, FIRST_SPP, 8):  # as many samples or fewer: reused as is
        again, what = extended["cache"].reference(tiny(), spp)  # an equal Case, another object
        assert what == "cached"
        assert again.path == extended["second"].path
        assert again.render["spp"] == TOTAL_SPP
        np.testing.assert_array_equal(again.radiance, extended["second"].radiance)


def test_the_key_is_the_content_without_the_sample_count():
    case = tiny()
    key = cache_key(case, "volpathmis", -1, 0)
    assert key == cache_key(tiny(), "volpathmis", -1, 0)
    assert key == cache_key(tiny(spp=1024), "volpathmis", -1, 0)  # spp is not in the key
    assert len({key, cache_key(tiny(sun=20.5), "volpathmis", -1, 0),
                cache_key(tiny(altitude=10e3), "volpathmis", -1, 0),
                cache_key(tiny(width=32), "volpathmis", -1, 0), cache_key(tiny(mode="spectral"), "volpathmis", -1, 0),
                cache_key(tiny(atmosphere="mars"), "volpathmis", -1, 0),
                cache_key(tiny(atmosphere="earth-preetham", turbidity=5.0), "volpathmis", -1, 0),
                cache_key(case, "volpath", -1, 0), cache_key(case, "volpathmis", 2, 0),
                cache_key(case, "volpathmis", -1, 1)}) == 10


def test_a_different_case_gets_its_own_file(tmp_path, calls):
    cache = ReferenceCache(tmp_path)
    a, what_a = cache.reference(tiny(sun=20.0), 16)
    b, what_b = cache.reference(tiny(sun=40.0), 16)
    assert (what_a, what_b) == ("rendered", "rendered") and len(calls) == 2
    assert a.path != b.path and len(exr_files(tmp_path)) == 2
    assert a.case["sun"]["elevation_deg"] == pytest.approx(20.0)
    assert b.case["sun"]["elevation_deg"] == pytest.approx(40.0)
    assert not any(call["aovs"] for call in calls)          # a sky Case needs no AOVs; aerial ones do


def test_more_samples_extend_with_continuing_passes(extended):
    assert extended["second_what"] == "extended"
    (args1, kwargs1), (args2, kwargs2) = [(list(a), k) for a, k in extended["calls"]]
    assert len(extended["calls"]) == 2
    # render_job(case, job_dir, integrator, max_depth, seed, spp=..., first_pass=..., ...)
    assert kwargs1["spp"] == FIRST_SPP and args1[4] == 0 and kwargs1["first_pass"] == 0
    assert kwargs2["spp"] == TOTAL_SPP - FIRST_SPP and args2[4] == 0  # only the missing samples, same seed
    assert args1[1] == args2[1] == extended["cache"].job_folder(cache_key(extended["case"], DEFAULT_INTEGRATOR, -1, 0))
    first_passes = pass_plan(FIRST_SPP)
    assert kwargs2["first_pass"] == len(first_passes)  # the passes continue after the first render's
    record = extended["second"].render
    assert record["spp"] == TOTAL_SPP
    assert record["passes"] == first_passes + pass_plan(TOTAL_SPP - FIRST_SPP)
    assert record["seed"] == 0
    seeds_used = {pass_seed(0, i) for i in range(len(record["passes"]))}
    assert len(seeds_used) == len(record["passes"])  # no pass seed used twice


def test_the_extended_mean_and_stderr_combine_the_two_renders(extended):
    """Two direct renders with the seeds the cache should have used, combined by hand."""
    case = extended["case"]
    one = render_case(case, FIRST_SPP, seed=0)
    two = render_case(case, TOTAL_SPP - FIRST_SPP, seed=0, first_pass=len(pass_plan(FIRST_SPP)))
    # bitwise what render_case gives (and gave before references were rendered in job folders)
    np.testing.assert_array_equal(extended["first"].radiance, one.radiance.astype(np.float32))
    np.testing.assert_array_equal(extended["first"].stderr, one.stderr.astype(np.float32))
    w1, w2 = FIRST_SPP / TOTAL_SPP, (TOTAL_SPP - FIRST_SPP) / TOTAL_SPP
    # the two parts differ (different seeds), so the weighting is actually tested
    assert np.abs(one.radiance - two.radiance).max() > 1e-3 * np.abs(one.radiance).max()
    got = extended["second"]
    np.testing.assert_allclose(got.radiance, w1 * one.radiance + w2 * two.radiance, rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(got.stderr, np.sqrt((w1 * one.stderr) ** 2 + (w2 * two.stderr) ** 2),
                               rtol=1e-5, atol=1e-9)
    # an unweighted average would be measurably different
    assert np.abs(got.radiance - 0.5 * (one.radiance + two.radiance)).max() > 1e-4 * np.abs(got.radiance).max()


def test_combined_weights_by_samples():
    shape = (1, 2, 3)
    a = Rendered(np.full(shape, 1.0), np.full(shape, 0.3), None,
                 {"spp": 10, "passes": [5, 5], "seconds": 1.0, "seed": 0})
    b = Rendered(np.full(shape, 4.0), np.full(shape, 0.4), None,
                 {"spp": 30, "passes": [10, 10, 10], "seconds": 2.0, "seed": 2})
    c = combined(a, b)
    np.testing.assert_allclose(c.radiance, 0.25 * 1.0 + 0.75 * 4.0)
    np.testing.assert_allclose(c.stderr, math.hypot(0.25 * 0.3, 0.75 * 0.4))
    assert c.record["spp"] == 40 and c.record["passes"] == [5, 5, 10, 10, 10]
    assert c.record["seconds"] == 3.0 and c.record["seed"] == 0
    # records without wall seconds (cached before they had them): their seconds
    assert c.record["wall_seconds"] == 3.0 and c.record["target_error"] is None
    assert c.record["relative_error_p95"] == relative_error_p95(c.radiance, c.stderr)


def test_every_route_writes_the_record_of_skyref_render(extended, tmp_path):
    """Rendered here (``render_job``'s record), extended (``combined``) or on a cluster
    (``render_case``): the same keys; the wall time summed, the error that of the combined estimate."""
    first, second = extended["first"].render, extended["second"].render
    assert set(first) >= {"wall_seconds", "relative_error_p95", "target_error", "seconds", "versions"}
    assert set(second) == set(first) and second["target_error"] is None
    assert second["wall_seconds"] > first["wall_seconds"] > 0
    extended_error = relative_error_p95(extended["second"].radiance.astype(np.float64), extended["second"].stderr)
    assert second["relative_error_p95"] == pytest.approx(extended_error, rel=1e-4)
    cluster, case = ReferenceCache(tmp_path), extended["case"]
    assert cluster.add(case, render_missing(case.to_dict(), FIRST_SPP, DEFAULT_INTEGRATOR, -1, 0, 0)) == "rendered"
    on_cluster = read_reference(cluster.path(cache_key(case, DEFAULT_INTEGRATOR, -1, 0)))
    assert set(on_cluster.render) == set(first)
    np.testing.assert_array_equal(on_cluster.radiance, extended["first"].radiance)  # the same pixels either way


def test_rendered_from_round_trips_a_cached_file(extended):
    back = rendered_from(extended["second"])
    assert back.record["spp"] == TOTAL_SPP and back.xyz is None
    np.testing.assert_array_equal(back.radiance, extended["second"].radiance)


class Interrupted(BaseException):
    """What a Ctrl-C or a kill in the middle of a write looks like to the writer."""


def _interrupt_replace(monkeypatch):
    """os.replace truncates the half-written temporary file, then the process 'dies'."""

    def replace(source, target):
        with open(source, "r+b") as handle:
            handle.truncate(os.path.getsize(source) // 2)
        raise Interrupted()

    monkeypatch.setattr(os, "replace", replace)


def test_an_interrupted_write_leaves_no_file_and_the_next_run_renders_cleanly(tmp_path, monkeypatch, calls):
    cache = ReferenceCache(tmp_path)
    with monkeypatch.context() as patch:
        _interrupt_replace(patch)
        with pytest.raises(Interrupted):
            cache.reference(tiny(), 16)
    assert exr_files(tmp_path) == []  # neither the target nor a temporary file
    reference, what = cache.reference(tiny(), 16)
    assert what == "rendered" and len(calls) == 2
    assert exr_files(tmp_path) == [reference.path.name]
    assert read_reference(reference.path).render["spp"] == 16


def test_an_interrupted_extension_keeps_the_old_reference(tmp_path, monkeypatch, calls):
    cache = ReferenceCache(tmp_path)
    old, _ = cache.reference(tiny(), 16)
    with monkeypatch.context() as patch:
        _interrupt_replace(patch)
        with pytest.raises(Interrupted):
            cache.reference(tiny(), 32)
    assert exr_files(tmp_path) == [old.path.name]
    assert read_reference(old.path).render["spp"] == 16
    again, what = cache.reference(tiny(), 32)
    assert what == "extended" and again.render["spp"] == 32
    assert [(c["seed"], c["first_pass"]) for c in calls] == [(0, 0), (0, 4), (0, 4)]


def test_a_failed_render_leaves_nothing_and_releases_the_lock(tmp_path, monkeypatch):
    import skyref.scenes.job as job_module

    def broken(*args, **kwargs):
        raise RuntimeError("renderer crashed")

    render_pass = job_module.render_pass
    monkeypatch.setattr(job_module, "render_pass", broken)
    cache = ReferenceCache(tmp_path)
    with pytest.raises(RuntimeError):
        cache.reference(tiny(), 16)
    assert exr_files(tmp_path) == []  # no job folder either: no pass was saved
    monkeypatch.setattr(job_module, "render_pass", render_pass)
    assert cache.reference(tiny(), 16)[1] == "rendered"  # the lock was released


CHILD = textwrap.dedent("""
    import json, sys, time
    from pathlib import Path

    import numpy as np

    import skyref.validate.cache as cache_module
    from skyref.scenes.render import Rendered, pass_plan
    from skyref.scenes.suite import suite_case

    folder, marker, barrier, me, other = sys.argv[1:6]
    value = {"a": 0.25, "b": 0.75}[me]

    def render(case, job_dir, integrator, max_depth, seed, spp, **ignored):
        with open(marker, "a") as handle:
            handle.write(me + "\\n")
        time.sleep(0.5)  # long enough for the other process to ask meanwhile
        shape = (case.camera["height"], case.camera["width"], 3)
        return Rendered(np.full(shape, value), np.full(shape, 0.01), None,
                        {"integrator": integrator, "spp": spp, "passes": pass_plan(spp), "seed": seed,
                         "max_depth": max_depth, "seconds": 0.5})

    cache_module.render_job = render
    case = suite_case("earth-bruneton", None, 20.0, 2.0, "latlong", "rgb", 16, 16).case
    Path(barrier, me).touch()
    deadline = time.monotonic() + 60
    while not Path(barrier, other).exists():  # both ask at the same moment
        if time.monotonic() > deadline:
            sys.exit("the other process never started")
        time.sleep(0.005)
    reference, what = cache_module.ReferenceCache(folder).reference(case, 16)
    print(json.dumps({"what": what, "path": str(reference.path), "mean": float(reference.radiance.mean())}))
""")


def test_two_concurrent_runs_render_a_reference_once(tmp_path):
    folder, barrier = tmp_path / "cache", tmp_path / "barrier"
    barrier.mkdir()
    marker = tmp_path / "renders.txt"
    script = tmp_path / "child.py"
    script.write_text(CHILD)
    children = [subprocess.Popen([sys.executable, str(script), str(folder), str(marker), str(barrier), me, other],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                for me, other in (("a", "b"), ("b", "a"))]
    outputs = []
    for child in children:
        out, err = child.communicate(timeout=120)
        assert child.returncode == 0, err
        outputs.append(json.loads(out.strip().splitlines()[-1]))
    assert len(marker.read_text().split()) == 1  # one render between them
    assert sorted(o["what"] for o in outputs) == ["cached", "rendered"]
    assert outputs[0]["path"] == outputs[1]["path"]
    assert outputs[0]["mean"] == outputs[1]["mean"]  # both read the one render's file
    assert exr_files(folder) == [Path(outputs[0]["path"]).name]


def test_a_small_extension_still_extends(tmp_path, calls):
    cache = ReferenceCache(tmp_path)
    cache.reference(tiny(), 16)
    reference, what = cache.reference(tiny(), 18)
    assert what == "extended" and reference.render["spp"] >= 18


def test_an_aerial_case_is_rendered_with_its_aovs_here_and_on_a_cluster(tmp_path, calls):
    from skyref.scenes.suite import QUICK_AERIAL, aerial_suite_case

    case = aerial_suite_case(*QUICK_AERIAL, size=(16, 4), spp=16).case
    cache_module.render_missing(case.to_dict(), 16, "fast", -1, 0, 0)   # what a dask worker runs
    cache_module.render_missing(tiny().to_dict(), 16, "fast", -1, 0, 0)
    ReferenceCache(tmp_path).reference(case, 16)
    ReferenceCache(tmp_path).reference(tiny(), 16)
    assert [call["aovs"] for call in calls] == [True, False, True, False]


def test_references_render_on_one_thread_unless_asked_for_all(tmp_path, calls):
    ReferenceCache(tmp_path / "one").reference(tiny(), 16)
    ReferenceCache(tmp_path / "all", deterministic=False).reference(tiny(), 16)
    assert [c["deterministic"] for c in calls] == [True, False]


def test_an_interrupted_reference_keeps_its_passes_and_resumes_to_the_same_bits(extended, tmp_path):
    """Ctrl-C after the first pass of a reference, then of its extension: the finished passes are
    kept in the job folder beside the cache entry, and the resumed references are bitwise those of
    the uninterrupted renders."""
    cache, case = ReferenceCache(tmp_path), extended["case"]
    job = cache.job_folder(cache_key(case, DEFAULT_INTEGRATOR, -1, 0))
    assert kept_passes(tmp_path) == "" and kept_passes(tmp_path / "none") == ""

    def stop_after_one(done: int, total: int) -> None:
        if done == 1:
            raise KeyboardInterrupt

    for spp, what, uninterrupted in ((FIRST_SPP, "rendered", extended["first"]),
                                     (TOTAL_SPP, "extended", extended["second"])):
        with pytest.raises(KeyboardInterrupt):
            cache.reference(case, spp, progress=stop_after_one)
        assert finished_passes(job) == [0]
        assert kept_passes(tmp_path) == f"1 finished pass of the reference in progress kept in {job}"
        reports = []
        reference, done = cache.reference(case, spp, progress=lambda *report: reports.append(report))
        assert done == what and reports == [(2, 4), (3, 4), (4, 4)]  # pass 0 not rendered again
        np.testing.assert_array_equal(reference.radiance, uninterrupted.radiance)
        np.testing.assert_array_equal(reference.stderr, uninterrupted.stderr)
        assert reference.render["passes"] == uninterrupted.render["passes"]
        assert not job.exists() and kept_passes(tmp_path) == ""


def test_a_job_folder_of_another_request_is_replaced(extended, tmp_path):
    """Passes kept from a request for more samples (larger passes) are not those of a smaller one:
    the folder is emptied and the reference rendered afresh, as without it."""
    cache = ReferenceCache(tmp_path)

    def stop(done: int, total: int) -> None:
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        cache.reference(extended["case"], TOTAL_SPP - FIRST_SPP, progress=stop)  # passes of 6 spp
    reference, what = cache.reference(extended["case"], FIRST_SPP)               # passes of 4 spp
    assert what == "rendered" and reference.render["passes"] == extended["first"].render["passes"]
    np.testing.assert_array_equal(reference.radiance, extended["first"].radiance)
    assert exr_files(tmp_path) == [reference.path.name]
