"""``skyref validate``: lines, validation.json, exit codes (stub checks; the real quick run once)."""

import json

import pytest

from skyref.cli import main
from skyref.validate import checks
from skyref.validate.checks.result import CheckResult


def stub(figure: float):
    return lambda variant: CheckResult(f"stub-{variant}", "a with b", "max |x|", figure, 1.0)


@pytest.mark.parametrize("figures, code", [((0.1, 0.9), 0), ((0.1, 1.5), 1)])
def test_exit_code_is_1_when_a_check_fails(monkeypatch, capsys, tmp_path, figures, code):
    monkeypatch.setattr(checks, "CHECKS", tuple(stub(f) for f in figures))
    assert main(["validate", "--quick", "--output", str(tmp_path / "out")]) == code
    out = capsys.readouterr().out.splitlines()
    assert out[1].startswith("stub-quick") and "PASS" in out[1]
    assert ("FAIL" in out[2]) == (code == 1)
    data = json.loads((tmp_path / "out" / "validation.json").read_text())
    assert data["variant"] == "quick" and data["passed"] == (code == 0) and len(data["checks"]) == 2


def test_full_is_the_default_and_json_picks_the_file(monkeypatch, tmp_path):
    monkeypatch.setattr(checks, "CHECKS", (stub(0.0),))
    assert main(["validate", "--json", str(tmp_path / "mine.json")]) == 0
    assert json.loads((tmp_path / "mine.json").read_text())["checks"][0]["name"] == "stub-full"


@pytest.mark.parametrize("arguments", [["--output", "FILE"], ["--json", "missing/out.json"]])
def test_bad_output_is_exit_2_before_any_check(monkeypatch, capsys, tmp_path, arguments):
    def never(variant):
        raise AssertionError("ran a check")

    monkeypatch.setattr(checks, "CHECKS", (never,))
    (tmp_path / "FILE").write_text("")
    arguments = [str(tmp_path / a) if a != arguments[0] else a for a in arguments]
    assert main(["validate", "--quick", *arguments]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_quick_and_full_exclude_each_other():
    with pytest.raises(SystemExit) as exit_:
        main(["validate", "--quick", "--full"])
    assert exit_.value.code == 2


def test_the_real_quick_validation_runs_every_check(tmp_path, capsys):
    """The CI command itself: every check runs and the exit code says whether all passed."""
    code = main(["validate", "--quick", "--output", str(tmp_path)])
    data = json.loads((tmp_path / "validation.json").read_text())
    assert [c["name"] for c in data["checks"]] == ["optical-depth-quad", "fast-transmittance", "rayleigh-bodhaine",
                                                  "plane-parallel", "plane-parallel-aerosol", "coulson-vector",
                                                  "clear-sky-spectrl2", "integrators-chi2", "integrators-chi2-hard"]
    assert code == (0 if data["passed"] else 1)
    assert data["seconds"] < 120  # measured on one core: 81 s, 53 of them integrators-chi2-hard
