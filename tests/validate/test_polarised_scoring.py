"""Scoring against polarised references (``skyref suite --polarized``, ``skyref score`` of a polarised
EXR): their own cache entries, scores against the intensity I that differ from the scalar ones,
``"polarized"`` in the scores JSON, the report's statement and DoLP/AoLP images, and a regression
check between a scalar and a polarised run refused (exit 2, before any work).

Tiny: one 16×8 latlong Case at 16 spp (sun +20°), rendered scalar and polarised once for the module
into one cache, scored by Nishita.
"""

import json
from pathlib import Path

import numpy as np
import pytest

import skyref.scenes.suite as suite_module
import skyref.validate.suite as runner_module
from skyref.cli import main
from skyref.errors import InputError
from skyref.scenes.reference import read_reference
from skyref.scenes.suite import polarized_suite, suite_case
from skyref.validate.cache import cache_key
from skyref.validate.registry import get_model
from skyref.validate.regression import check_comparable, regressions
from skyref.validate.suite import export_cases, run_suite

MODEL = "nishita-1993"
DOLP_ALT = "degree of linear polarisation of"
AOLP_ALT = "angle of linear polarisation of"


@pytest.fixture(scope="module")
def scalar_case():
    return suite_case("earth-bruneton", None, 20.0, 2.0, "latlong", "rgb", 16, 16)


@pytest.fixture(scope="module")
def runs(tmp_path_factory, scalar_case):
    """The scalar, then the polarised run in one out folder: each run's progress, scores, report and results."""
    out = tmp_path_factory.mktemp("polarised-suite")
    runs = {}
    for kind, cases in (("scalar", [scalar_case]), ("polarised", polarized_suite([scalar_case]))):
        progress = []
        results = run_suite(cases, out, [get_model(MODEL)], sun_models=[],
                            progress=lambda case_id, what: progress.append(what))
        scores_path = tmp_path_factory.mktemp(kind) / "scores.json"
        scores_path.write_text((out / "scores.json").read_text())
        runs[kind] = {"progress": progress, "results": results, "scores": json.loads(scores_path.read_text()),
                      "scores_path": scores_path, "report": (out / "report.html").read_text(), "cases": cases}
    runs["out"] = out
    return runs


def test_polarised_cases_keep_their_ids_and_get_references_of_their_own(runs, scalar_case):
    polarised = runs["polarised"]["cases"][0]
    assert polarised.case_id == scalar_case.case_id and polarised.spp == scalar_case.spp
    assert polarised.case.polarized and not scalar_case.case.polarized
    assert cache_key(polarised.case, "fast", -1, 0) != cache_key(scalar_case.case, "fast", -1, 0)
    assert runs["scalar"]["progress"] == ["rendered"] and runs["polarised"]["progress"] == ["rendered"]
    assert len(list((runs["out"] / "references").glob("*.exr"))) == 2
    reference = read_reference(runs["polarised"]["scores"]["cases"][0]["reference"])
    assert reference.case["polarized"] is True and {"S1.R", "S2.G", "stderr.S3.B"} <= set(reference.channels)


def test_the_scores_json_says_whether_the_references_were_polarised(runs):
    scalar, polarised = runs["scalar"]["scores"], runs["polarised"]["scores"]
    assert scalar["polarized"] is False and polarised["polarized"] is True
    assert "polarized" not in scalar["cases"][0]["case"] and polarised["cases"][0]["case"]["polarized"] is True


def test_the_models_are_scored_against_the_polarised_intensity(runs):
    """The two references share their paths and random numbers, so they differ by polarisation (a few per
    cent), and so do the model's scores; the score is the metric of the polarised reference's R, G, B."""
    scalar, polarised = (runs[kind]["results"][0] for kind in ("scalar", "polarised"))
    sky = scalar.valid
    difference = np.abs(polarised.reference.radiance - scalar.reference.radiance)[sky] / scalar.reference.radiance[sky]
    assert 0.005 < np.median(difference) < 0.2
    old, new = (r.models[MODEL].metrics for r in (scalar, polarised))
    assert abs(new["mean_rel_err"] - old["mean_rel_err"]) > 0.002
    assert new["rrmse"] != pytest.approx(old["rrmse"], rel=1e-3)


def test_the_report_states_the_intensity_and_shows_dolp_and_aolp_of_polarised_cases(runs):
    scalar, polarised = runs["scalar"]["report"], runs["polarised"]["report"]
    assert 'data-intensity="scalar"' in scalar and "Scores against the scalar intensity" in scalar
    assert 'data-intensity="polarised"' in polarised and "Scores against the polarised intensity" in polarised
    assert DOLP_ALT not in scalar and AOLP_ALT not in scalar
    gallery = polarised[polarised.index('<section id="gallery">'):polarised.index('id="compare"')]
    reference, dolp, aolp = (gallery.index(alt) for alt in ("reference of", DOLP_ALT, AOLP_ALT))
    assert reference < dolp < aolp < gallery.index(f"{MODEL} on ")


def test_mixing_scalar_and_polarised_cases_in_one_run_is_refused_before_any_work(scalar_case, tmp_path, no_render):
    with pytest.raises(InputError, match="a run scores one intensity"):
        run_suite([scalar_case, *polarized_suite([scalar_case])], tmp_path / "out", [get_model(MODEL)])
    assert not (tmp_path / "out").exists()


@pytest.fixture
def cached_suite(monkeypatch, runs, scalar_case, forbid_renders):
    """``skyref suite --quick`` runs the module's Case, whose references are cached (renders fail the test);
    its report is a stand-in (tested above)."""
    monkeypatch.setattr(suite_module, "quick_suite", lambda *args, **kwargs: [scalar_case])
    monkeypatch.setattr(runner_module, "write_report", lambda path, *args, **kwargs: path)
    forbid_renders(monkeypatch)
    return ["suite", "--quick", "--out", str(runs["out"]), "--model", MODEL, "--quiet"]


@pytest.mark.parametrize("run, baseline", [("polarised", "scalar"), ("scalar", "polarised")])
def test_a_baseline_of_the_other_intensity_is_refused_before_any_work(cached_suite, runs, run, baseline, monkeypatch,
                                                                    one_line_error):
    def refuse(*args, **kwargs):
        raise AssertionError("the suite ran")

    monkeypatch.setattr(runner_module, "run_suite", refuse)
    path = runs[baseline]["scores_path"]
    assert main([*cached_suite, "--baseline", str(path), *(["--polarized"] if run == "polarised" else [])]) == 2
    error = one_line_error()
    assert f"--baseline = '{path}'" in error
    assert f"scores the {baseline} intensity and this run the {run} one" in error


def test_a_polarised_suite_reuses_its_references_and_passes_its_own_baseline(cached_suite, runs, capsys):
    baseline = runs["polarised"]["scores_path"]
    assert main([*cached_suite, "--polarized", "--baseline", str(baseline)]) == 0
    out = capsys.readouterr().out
    assert "scores against the polarised intensity" in out and "0 regression(s)" in out
    scores = json.loads((runs["out"] / "scores.json").read_text())
    assert scores["polarized"] is True
    assert scores["cases"][0]["models"][MODEL]["metrics"]["rrmse"] == \
        runs["polarised"]["scores"]["cases"][0]["models"][MODEL]["metrics"]["rrmse"]


@pytest.mark.parametrize("kind", ["scalar", "polarised"])
def test_skyref_score_scores_a_polarised_reference_against_its_intensity(runs, kind, tmp_path, capsys, no_render):
    reference = runs[kind]["scores"]["cases"][0]["reference"]
    out = tmp_path / "scores.json"
    assert main(["score", "--reference", reference, "--model", MODEL, "--json", str(out)]) == 0
    assert f"scores against the {kind} intensity" in capsys.readouterr().out
    scores = json.loads(out.read_text())
    assert scores["polarized"] is (kind == "polarised")
    assert scores["models"][MODEL]["metrics"]["rrmse"] == \
        runs[kind]["scores"]["cases"][0]["models"][MODEL]["metrics"]["rrmse"]


def test_skyref_score_refuses_a_baseline_of_the_other_intensity(runs, one_line_error, no_render):
    reference = runs["polarised"]["scores"]["cases"][0]["reference"]
    baseline = runs["scalar"]["scores_path"]
    assert main(["score", "--reference", reference, "--model", MODEL, "--baseline", str(baseline)]) == 2
    assert "scores the scalar intensity and this run the polarised one" in one_line_error()


def test_regressions_refuse_scores_of_another_intensity_and_read_older_files_as_scalar(runs):
    scalar, polarised = runs["scalar"]["scores"], runs["polarised"]["scores"]
    with pytest.raises(InputError, match="scores the scalar intensity"):
        regressions(polarised, scalar)
    older = {key: value for key, value in scalar.items() if key != "polarized"}   # before "polarized" was written
    assert regressions(scalar, older) == []
    check_comparable({"models": {}, "case": {"mode": "rgb"}}, False)              # a score JSON of a scalar one
    with pytest.raises(InputError, match="scalar and polarised intensity"):
        check_comparable({"cases": [*scalar["cases"], *polarised["cases"]]}, True)


def test_exported_polarised_cases_say_so(scalar_case, tmp_path):
    path, = export_cases(polarized_suite([scalar_case]), tmp_path)
    assert json.loads(Path(path).read_text())["polarized"] is True
