"""Regression mode: a model's scores against a baseline, with a tolerance that accounts for the
reference's noise; the real-time engine CI recipe end to end with a deliberately worsened copy
of a model.

One tiny Case: 8 view directions (a ``directions`` camera) rendered at 256 spp twice, with two
seeds, so that a noise-only change of the reference can be told from a worse model.
"""

import json
import math
import shutil
import textwrap
from pathlib import Path

import numpy as np
import OpenEXR
import pytest

import skyref.validate.registry as models_module
import skyref.scenes.suite as suite_module
import skyref.validate.suite as runner_module
from skyref.atmosphere.presets import load_atmosphere
from skyref.cli import main
from skyref.errors import InputError
from skyref.scenes.case import Case, sun_direction
from skyref.scenes.projection import pixel_directions
from skyref.scenes.render import render_case, write_rendered
from skyref.scenes.suite import SuiteCase
from skyref.scenes.render import DEFAULT_INTEGRATOR
from skyref.validate.cache import ReferenceCache, cache_key
from skyref.validate.regression import METRICS, NOISE_FACTOR, RELATIVE, Regression, load_scores, regressions

SPP = 256
WORSE_MODULE = "skyref_test_worse_sky"
WORSE = textwrap.dedent('''
    """A deliberately worsened copy of Nishita 1993, under the same name: half as bright."""
    from skyref.atmosphere.models.nishita import MODEL as _BASE


    class _Worse:
        name = _BASE.name
        description = "Nishita 1993 at half its radiance (a deliberate regression)"
        capabilities = frozenset({"sky"})  # it has only sky_radiance (a model is checked for its methods)

        def sky_radiance(self, case, directions):
            return 0.5 * _BASE.sky_radiance(case, directions)


    WORSE = _Worse()
''')


def directions_case() -> Case:
    views = [(90, 0), (60, 45), (45, 180), (30, 270), (20, 90), (10, 180), (5, 120), (3, 300)]
    directions = [sun_direction(math.radians(e), math.radians(a)).tolist() for e, a in views]
    camera = {"projection": "directions", "width": len(directions), "height": 1, "directions": directions}
    return Case(load_atmosphere("earth-bruneton"), math.radians(20.0), camera=camera)


@pytest.fixture(scope="module")
def references(tmp_path_factory):
    """The same Case rendered with two seeds (only the noise differs), and the worse model's module."""
    folder = tmp_path_factory.mktemp("regression")
    case = directions_case()
    paths = {}
    for seed in (0, 100):
        paths[seed] = folder / f"seed{seed}.exr"
        write_rendered(paths[seed], case, render_case(case, SPP, seed=seed, pass_spp=SPP // 4))
    (folder / f"{WORSE_MODULE}.py").write_text(WORSE)
    return {"folder": folder, "case": case, "paths": paths}


@pytest.fixture
def worse_importable(references, monkeypatch):
    """``skyref_test_worse_sky:WORSE`` importable, and the model registry restored afterwards
    (importing a model by path registers it under its name, which here shadows the built-in)."""
    monkeypatch.syspath_prepend(str(references["folder"]))
    monkeypatch.setattr(models_module, "_registered", {})
    return f"{WORSE_MODULE}:WORSE"


def score(reference: Path, model: str, *extra: str) -> int:
    return main(["score", "--reference", str(reference), "--model", model, *extra])


@pytest.fixture
def baseline(references, tmp_path, capsys):
    """R.exr (seed 0) and the baseline JSON of the unchanged model on it."""
    reference = tmp_path / "R.exr"
    shutil.copy(references["paths"][0], reference)
    old = tmp_path / "OLD.json"
    assert score(reference, "nishita-1993", "--json", str(old)) == 0
    capsys.readouterr()
    return reference, old


def test_a_worse_copy_of_the_model_exits_1_naming_the_case_and_metric(baseline, worse_importable, capsys):
    reference, old = baseline
    assert score(reference, worse_importable, "--baseline", str(old)) == 1
    out = capsys.readouterr().out
    lines = [line for line in out.splitlines() if line.startswith("REGRESSION")]
    assert lines, out
    assert all(f"REGRESSION {reference.stem}: nishita-1993 " in line for line in lines)  # names the Case
    flagged = {line.split("nishita-1993 ")[1].split()[0] for line in lines}
    assert {"rrmse", "mean_rel_err"} <= flagged <= set(METRICS)
    assert f"{len(lines)} regression(s)" in out


def test_the_unchanged_model_exits_0(baseline, capsys):
    reference, old = baseline
    assert score(reference, "nishita-1993", "--baseline", str(old)) == 0
    out = capsys.readouterr().out
    assert "REGRESSION" not in out and "0 regression(s)" in out


def test_a_noise_only_change_of_the_reference_is_not_a_regression(baseline, references, capsys):
    """The same Case re-rendered with another seed in place of R.exr: only the noise changed."""
    reference, old = baseline
    shutil.copy(references["paths"][100], reference)
    new = reference.parent / "NEW.json"
    assert score(reference, "nishita-1993", "--json", str(new), "--baseline", str(old)) == 0
    assert "REGRESSION" not in capsys.readouterr().out
    before = json.loads(old.read_text())["models"]["nishita-1993"]["metrics"]
    after = json.loads(new.read_text())["models"]["nishita-1993"]["metrics"]
    # the metrics did move (a different reference), and some got worse by more than the 2 %
    # slack: only the noise term of the tolerance keeps them from being flagged
    assert all(after[m] != before[m] for m in METRICS)
    assert any(after[m] - before[m] > RELATIVE * before[m] for m in METRICS)


def test_a_missing_baseline_file_exits_2_with_one_line(baseline, capsys, tmp_path):
    reference, _ = baseline
    assert score(reference, "nishita-1993", "--baseline", str(tmp_path / "nope.json")) == 2
    err = capsys.readouterr().err
    assert "nope.json" in err and len(err.strip().splitlines()) == 1


def test_the_same_reference_by_another_path_is_compared(baseline, monkeypatch, capsys):
    reference, old = baseline
    monkeypatch.chdir(reference.parent)
    assert score(Path(reference.name), "nishita-1993", "--baseline", str(old)) == 0


# --- the engine CI recipe: export, render in the engine, score the folder, compare ----------------

def write_engine_exr(path: Path, image: np.ndarray) -> None:
    image = np.asarray(image, dtype=np.float32)
    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                 {c: np.ascontiguousarray(image[..., i]) for i, c in enumerate("RGB")}).write(str(path))


def engine(folder: Path, exported: Path, gain: float) -> Path:
    """An 'engine' rendering every exported Case: Nishita × gain, from the Case JSON alone."""
    from skyref.atmosphere.models.nishita import MODEL

    folder.mkdir(parents=True)
    for path in sorted(exported.glob("*.json")):
        data = json.loads(path.read_text())
        directions, _ = pixel_directions(data["camera"])
        write_engine_exr(folder / f"{data['id']}.exr", gain * MODEL.sky_radiance(Case.from_dict(data), directions))
    return folder


def test_the_engine_ci_recipe_flags_a_worse_engine_build(references, tmp_path, monkeypatch, capsys, forbid_renders):
    case = references["case"]
    suite = [SuiteCase("sky-dirs_sun+20", case, 64)]
    monkeypatch.setattr(suite_module, "quick_suite", lambda *args, **kwargs: suite)
    # the reference is already in the cache (1024 spp ≥ the suite's 64): nothing is rendered
    out = tmp_path / "out"
    cache = ReferenceCache(out / "references")
    shutil.copy(references["paths"][0], cache.path(cache_key(case, DEFAULT_INTEGRATOR, -1, 0)))
    forbid_renders(monkeypatch)
    monkeypatch.setattr(runner_module, "write_report", lambda path, results, **report: Path(path).write_text("-"))

    exported = tmp_path / "cases"
    assert main(["suite", "--quick", "--export-cases", str(exported)]) == 0
    assert sorted(p.name for p in exported.iterdir()) == ["sky-dirs_sun+20.gbuffer.exr", "sky-dirs_sun+20.json"]
    good = engine(tmp_path / "good" / "engine", exported, 1.0)
    worse = engine(tmp_path / "worse" / "engine", exported, 0.5)  # same engine name, worse build
    common = ["suite", "--quick", "--out", str(out), "--model", "nishita-1993", "--quiet"]

    assert main(common + ["--model-images", str(good)]) == 0
    baseline = tmp_path / "baseline.json"
    shutil.copy(out / "scores.json", baseline)
    scores = json.loads(baseline.read_text())["cases"][0]["models"]
    assert scores["engine"]["metrics"]["rrmse"] == pytest.approx(scores["nishita-1993"]["metrics"]["rrmse"],
                                                                  rel=1e-4)
    capsys.readouterr()

    assert main(common + ["--model-images", str(worse), "--baseline", str(baseline)]) == 1
    lines = [l for l in capsys.readouterr().out.splitlines() if l.startswith("REGRESSION")]
    assert lines and all(l.startswith("REGRESSION sky-dirs_sun+20: engine ") for l in lines)
    assert any(" rrmse " in l for l in lines)


# --- regressions(): the rule --------------------------------------------------------------------

def metrics(value: float = 0.1, noise: float = 0.0, **changes) -> dict:
    entry = {m: value for m in METRICS} | {f"noise_floor_{m}": noise for m in METRICS}
    return {"metrics": entry | changes, "seconds": 0.1}


def single(models: dict, reference: str = "R.exr") -> dict:
    return {"reference": reference, "case": {}, "models": models}


def suite(cases: dict) -> dict:
    return {"cases": [{"id": k, "reference": f"{k}.exr", "case": {}, "models": v} for k, v in cases.items()],
            "leaderboard": {}}


def test_constants_are_the_documented_rule():
    assert RELATIVE == 0.02 and NOISE_FACTOR == 2.0
    assert set(METRICS) == {"rrmse", "mean_rel_err", "p95_rel_err", "delta_e2000_mean", "flip_mean"}


@pytest.mark.parametrize("old, noise, new, flagged", [
    (0.5, 0.001, 0.509, False),   # relative slack 0.01 dominates
    (0.5, 0.001, 0.511, True),
    (0.1, 0.01, 0.119, False),    # noise 2 × 0.01 = 0.02 dominates
    (0.1, 0.01, 0.121, True),
    (0.1, 0.0, 0.1019, False),    # noise-free reference: 2 % still
    (0.1, 0.0, 0.1021, True),
    (0.3, 0.05, 0.0, False),      # better is never a regression
    (0.0, 0.0, 1e-12, True),      # from perfect, any worsening counts
])
def test_the_tolerance_is_the_larger_of_2_percent_and_twice_the_noise_floor(old, noise, new, flagged):
    base = single({"m": metrics(0.2, noise, rrmse=old)})
    now = single({"m": metrics(0.2, noise, rrmse=new)})
    found = regressions(now, base)
    assert [r.metric for r in found] == (["rrmse"] if flagged else [])
    if flagged:
        (r,) = found
        assert (r.case, r.model, r.old, r.new) == ("R", "m", old, new)
        assert r.tolerance == pytest.approx(max(RELATIVE * old, NOISE_FACTOR * noise))


def test_the_baseline_noise_floor_sets_the_tolerance():
    """A noisier new reference does not loosen the check: the baseline's floor is used."""
    base = single({"m": metrics(0.1, 0.001)})
    now = single({"m": metrics(0.1, 0.5, rrmse=0.13)})
    assert [r.metric for r in regressions(now, base)] == ["rrmse"]


def test_a_missing_model_or_case_regresses_every_metric():
    base = suite({"a": {"m": metrics(), "n": metrics()}, "b": {"m": metrics()}})
    now = suite({"a": {"m": metrics()}})
    found = regressions(now, base)
    assert {(r.case, r.model) for r in found} == {("a", "n"), ("b", "m")}
    assert sorted(r.metric for r in found if (r.case, r.model) == ("a", "n")) == sorted(METRICS)
    assert all(r.new == math.inf for r in found)


def test_a_model_no_longer_covering_a_case_regresses():
    base = single({"m": metrics()})
    now = single({"m": {"not_covered": "sun below the horizon"}})
    assert len(regressions(now, base)) == len(METRICS)


def test_what_the_baseline_did_not_score_is_not_checked():
    base = single({"m": {"not_covered": "no"}, "n": metrics(rrmse=None)})
    now = single({"n": metrics(rrmse=9.0), "new-model": metrics(9.0)})
    assert regressions(now, base) == []


def test_a_metric_gone_from_the_new_scores_regresses():
    base = single({"m": metrics()})
    now = single({"m": metrics(flip_mean=None)})
    (r,) = regressions(now, base)
    assert r.metric == "flip_mean" and r.new == math.inf


def test_only_error_metrics_are_checked():
    """Signed or auxiliary numbers (luminance_err, delta_uv_mean, noise floors) are not verdicts."""
    base = single({"m": metrics()})
    base["models"]["m"]["metrics"] |= {"luminance_err": 0.0, "delta_uv_mean": 0.0}
    now = single({"m": metrics(noise_floor_rrmse=1.0, luminance_err=5.0, delta_uv_mean=5.0)})
    assert regressions(now, base) == []


def test_suite_and_single_layouts_are_keyed_by_case_id_and_reference():
    base = suite({"sky-1": {"m": metrics()}, "sky-2": {"m": metrics()}})
    now = suite({"sky-2": {"m": metrics(rrmse=0.5)}, "sky-1": {"m": metrics()}})  # order does not matter
    (r,) = regressions(now, base)
    assert (r.case, r.metric) == ("sky-2", "rrmse")
    assert [r.case for r in regressions(single({"m": metrics(rrmse=0.5)}), single({"m": metrics()}))] == ["R"]


def test_the_message_names_case_model_metric_values_and_tolerance():
    text = str(Regression("sky-2", "nishita-1993", "rrmse", 0.1, 0.2, 0.02))
    assert text.startswith("sky-2: nishita-1993 rrmse ")
    assert "0.1" in text and "0.2" in text and "0.02" in text


def test_bad_scores_are_input_errors(tmp_path):
    with pytest.raises(InputError):
        regressions({"leaderboard": {}}, single({}))
    with pytest.raises(InputError):
        regressions(single({}), {"something": 1})
    with pytest.raises(InputError, match="nope.json"):
        load_scores(tmp_path / "nope.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(InputError, match="bad.json"):
        load_scores(bad)
    good = tmp_path / "good.json"
    good.write_text(json.dumps(single({"m": metrics()})))
    assert load_scores(good)["models"]["m"]["metrics"]["rrmse"] == 0.1
