"""``skyref check-model SPEC``: one PASS/FAIL line per check of the model contract; exit 0 when all
pass, 1 when one fails (naming it), 2 for a spec that names no model (one line)."""

from pathlib import Path

import pytest

from skyref.cli import main

STUBS = Path(__file__).parent / "validate" / "stub_models.py"


def test_a_good_model_passes(capsys):
    assert main(["check-model", f"{STUBS}:GOOD"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert all(line.startswith("PASS ") for line in lines[:-1]) and len(lines) > 5
    assert lines[-1] == f"stub-good: {len(lines) - 1}/{len(lines) - 1} checks passed"


@pytest.mark.parametrize("stub, failed", [("ZEROS", "FAIL sky_radiance mars: radiance is all zero: raise NotCovered"),
                                          ("NO_NAN", "FAIL sky_radiance rgb NaN: radiance is not NaN in row(s) [2]")])
def test_a_broken_model_fails_naming_the_check(capsys, stub, failed):
    assert main(["check-model", f"{STUBS}:{stub}"]) == 1
    assert any(line.startswith(failed) for line in capsys.readouterr().out.splitlines())


@pytest.mark.parametrize("spec", ["no-such-model", f"{STUBS}:MISSING", "missing.py:MODEL"])
def test_a_spec_that_names_no_model_is_exit_2(spec, one_line_error):
    assert main(["check-model", spec]) == 2
    assert "model" in one_line_error()
