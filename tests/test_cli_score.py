"""`skyref score` and `skyref suite` on the command line: the scores JSON of CONTRACT.md, the
report, and one-line exit-2 errors for bad input.

The reference is a made-up but well-formed sky EXR (a real Case in its header; smooth positive
radiance with a 2 % standard error), so nothing is rendered here.
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from skyref.cli import main
from skyref.scenes.reference import read_reference
from skyref.scenes.suite import quick_suite, suite_case
from skyref.validate.evaluate import scored_pixels

CONTRACT_METRICS = ("rrmse", "mean_rel_err", "p95_rel_err", "delta_e2000_mean", "flip_mean", "noise_floor_rrmse")


def strict_json(text: str):
    def reject(token):
        raise ValueError(f"non-standard JSON token {token}")

    return json.loads(text, parse_constant=reject)


@pytest.fixture(scope="module")
def reference(made_up_reference) -> Path:
    case = suite_case("earth-bruneton", None, 20.0, 2.0, "latlong", "rgb", 16, 16).case
    directions, _ = scored_pixels(case.camera)
    cosine = directions @ case.sun_direction
    sky = (0.05 * (1.0 + cosine ** 2) + 0.1 * np.exp(-(1.0 - cosine) * 10.0))[..., None] * np.array([0.3, 0.6, 1.0])
    return made_up_reference("sky", case, np.where(directions[..., 2:3] >= 0.0, sky, 0.01))


def test_score_writes_the_contract_json_and_the_report(reference, tmp_path, capsys):
    out, report = tmp_path / "OUT.json", tmp_path / "report"  # the report folder does not exist yet
    assert main(["score", "--reference", str(reference), "--model", "nishita-1993", "--model", "fog-exp",
                 "--json", str(out), "--report", str(report)]) == 0
    stdout = capsys.readouterr().out
    assert "nishita-1993" in stdout and "fog-exp" in stdout  # the leaderboard
    assert str(report / "report.html") in stdout
    scores = strict_json(out.read_text())
    assert set(scores) == {"id", "reference", "case", "models", "polarized"}
    assert scores["polarized"] is False
    assert scores["reference"] == str(reference)
    assert scores["case"] == read_reference(reference).case
    assert set(scores["models"]) == {"nishita-1993", "fog-exp"}
    for name, entry in scores["models"].items():
        assert set(entry) == {"metrics", "seconds"}
        assert entry["seconds"] >= 0.0
        for metric in CONTRACT_METRICS:
            assert isinstance(entry["metrics"][metric], float) and math.isfinite(entry["metrics"][metric])
    # the reference's own noise: 2 % per pixel and channel
    assert scores["models"]["nishita-1993"]["metrics"]["noise_floor_rrmse"] == pytest.approx(0.02, rel=1e-3)
    html = (report / "report.html").read_text()
    assert "nishita-1993" in html and "fog-exp" in html


def test_score_without_json_or_report_only_prints(reference, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["score", "--reference", str(reference), "--model", "fog-exp"]) == 0
    assert "fog-exp" in capsys.readouterr().out
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("bad", ["missing.exr", "not-an-exr.exr"])
def test_a_bad_reference_exits_2_with_one_line(tmp_path, one_line_error, bad):
    path = tmp_path / bad
    if bad == "not-an-exr.exr":
        path.write_text("hello")
    assert main(["score", "--reference", str(path), "--model", "nishita-1993"]) == 2
    assert bad in one_line_error()


@pytest.mark.parametrize("spoil, needle", [
    (lambda sky: np.where(np.arange(16)[None, :, None] == 3, -sky, sky), "has 8 pixels of negative radiance (the "
                                                                        "first at row 0, column 3: -0.1, -0.1, -0.1)"),
    (lambda sky: -sky, "has 128 pixels of negative radiance"),
    (lambda sky: sky[:, :8], "has 8 × 8 pixels, but the camera in its own header is 16 × 8"),
])
def test_a_reference_with_impossible_pixels_exits_2_naming_the_file(tmp_path, one_line_error, spoil, needle):
    """Once FLIP's "Start exposure must be smaller than stop exposure!" (exit 255), or blamed on the model."""
    from skyref.scenes.render import Rendered, write_rendered

    case = suite_case("earth-bruneton", None, 20.0, 2.0, "latlong", "rgb", 16, 16).case
    radiance = spoil(np.full((8, 16, 3), 0.1))
    record = {"integrator": "fast", "spp": 16, "passes": [4, 4, 4, 4], "seed": 0, "max_depth": -1, "seconds": 0.0}
    path = tmp_path / "spoilt.exr"
    write_rendered(path, case, Rendered(radiance, 0.02 * np.abs(radiance), None, record))
    assert main(["score", "--reference", str(path), "--model", "fog-exp"]) == 2
    error = one_line_error()
    assert f"reference = '{path}'" in error and needle in error


@pytest.mark.parametrize("model", ["no-such-model", "no_such_module:MODEL", "skyref.atmosphere.models.fog:NOPE"])
def test_an_unknown_model_exits_2_with_one_line(reference, one_line_error, model):
    assert main(["score", "--reference", str(reference), "--model", model]) == 2
    assert model in one_line_error()


def test_a_report_folder_that_is_a_file_exits_2_before_scoring(reference, tmp_path, one_line_error):
    (tmp_path / "taken").write_text("a file")
    assert main(["score", "--reference", str(reference), "--model", "fog-exp",
                 "--report", str(tmp_path / "taken")]) == 2
    assert "--report" in one_line_error()


def test_a_json_path_in_a_missing_folder_exits_2(reference, tmp_path, one_line_error):
    target = tmp_path / "no" / "such" / "OUT.json"
    assert main(["score", "--reference", str(reference), "--model", "fog-exp", "--json", str(target)]) == 2
    assert "OUT.json" in one_line_error()


def test_score_requires_a_reference(one_line_error):
    with pytest.raises(SystemExit) as exit_:
        main(["score", "--model", "fog-exp"])
    assert exit_.value.code == 2
    assert "--reference" in one_line_error()


def test_suite_export_cases_works_without_out(tmp_path, capsys, no_render):
    folder = tmp_path / "cases"
    assert main(["suite", "--quick", "--export-cases", str(folder)]) == 0
    ids = [c.case_id for c in quick_suite()]
    assert sorted(p.name for p in folder.iterdir()) == sorted(f"{i}{end}" for i in ids
                                                              for end in (".json", ".gbuffer.exr"))
    assert f"{len(ids)} Cases written to {folder} (<case id>.json and <case id>.gbuffer.exr)" in capsys.readouterr().out
    for path in folder.glob("*.json"):
        data = strict_json(path.read_text())
        assert data["id"] == path.stem
        assert set(data) >= {"camera", "sun", "observer", "atmosphere", "mode"}
    assert not (tmp_path / "references").exists()


def test_suite_without_out_or_export_cases_exits_2(tmp_path, one_line_error, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["suite", "--quick"]) == 2
    assert "--out" in one_line_error()
    assert list(tmp_path.iterdir()) == []


class _Terminal:
    """A stderr that says it is a terminal (so the pass bars show) and keeps what was written."""

    def __init__(self):
        self.text = ""

    def write(self, text: str) -> int:
        self.text += text
        return len(text)

    def flush(self) -> None:
        pass

    def isatty(self) -> bool:
        return True


@pytest.fixture
def small_suite(monkeypatch):
    """``skyref suite --quick`` runs ``cases`` (tiny sky Cases; fewer with ``cases[:] = ...``)."""
    import skyref.scenes.suite as suite_module

    cases = [suite_case("earth-bruneton", None, sun, 2.0, "latlong", "rgb", 8, 256) for sun in (20.0, 40.0)]
    monkeypatch.setattr(suite_module, "quick_suite", lambda: list(cases))
    return cases


def test_suite_prints_a_plan_and_a_numbered_line_per_case(small_suite, tmp_path, capsys, monkeypatch):
    out = tmp_path / "out"
    first, second = small_suite
    small_suite[:] = [first]
    assert main(["suite", "--quick", "--out", str(out), "--model", "fog-exp"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("plan: 1 Case, 0 references cached, 1 to render (estimate: ~")
    assert "estimate" in lines[0] and "s a sample" in lines[0]
    assert lines[1].startswith(f"[1/1] {first.case_id}: reference rendered, scored (") and lines[1].endswith(" s)")
    small_suite[:] = [first, second]
    terminal = _Terminal()
    monkeypatch.setattr("sys.stderr", terminal)
    assert main(["suite", "--quick", "--out", str(out), "--model", "fog-exp"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("plan: 2 Cases, 1 reference cached, 1 to render (estimate: ~")
    assert lines[1].startswith(f"[1/2] {first.case_id}: reference cached, scored (")
    assert lines[2].startswith(f"[2/2] {second.case_id}: reference rendered, scored (")
    assert f"{second.case_id} passes" in terminal.text and "/4 [" in terminal.text  # its 4 passes, on the bar


def test_suite_quiet_prints_no_plan_progress_or_bar(small_suite, tmp_path, capsys, monkeypatch):
    terminal = _Terminal()
    monkeypatch.setattr("sys.stderr", terminal)
    assert main(["suite", "--quick", "--out", str(tmp_path / "out"), "--model", "fog-exp", "--quiet"]) == 0
    output = capsys.readouterr().out
    assert "plan:" not in output and "[1/2]" not in output and terminal.text == ""


def test_suite_off_a_terminal_keeps_the_per_case_lines_but_no_bar(small_suite, tmp_path, capsys):
    assert main(["suite", "--quick", "--out", str(tmp_path / "out"), "--model", "fog-exp"]) == 0
    captured = capsys.readouterr()
    assert "[2/2]" in captured.out and "passes" not in captured.err


def test_suite_scores_an_engine_alone_under_its_engine_name(small_suite, tmp_path, capsys, write_engine_exr):
    """``--no-builtin --model-images DIR --engine-name NAME``: the engine is the only model, named NAME
    whatever its folder is called (so that renaming the folder keeps its baseline entries)."""
    small_suite[:] = small_suite[:1]
    case = small_suite[0]
    out, baseline = tmp_path / "out", tmp_path / "baseline.json"
    for folder in ("images-v1", "images-v2"):
        (tmp_path / folder).mkdir()
        shape = (case.case.camera["height"], case.case.camera["width"], 3)
        write_engine_exr(tmp_path / folder / f"{case.case_id}.exr", np.full(shape, 0.05))
        extra = ["--baseline", str(baseline)] if baseline.exists() else []
        assert main(["suite", "--quick", "--quiet", "--out", str(out), "--no-builtin", "--model-images",
                     str(tmp_path / folder), "--engine-name", "my-engine", *extra]) == 0
        scores = json.loads((out / "scores.json").read_text())
        assert list(scores["cases"][0]["models"]) == ["my-engine"]
        assert [m["name"] for m in scores["leaderboard"]["models"]] == ["my-engine"]
        baseline.write_text(json.dumps(scores))
    assert "0 regression(s)" in capsys.readouterr().out
