"""Model faults and exit codes (issue 15): 3 for a model that raised or returned bad values, 2 for an
object that is not a model, a misspelt capability or two models of one name (checked before any
reference is rendered), 130 for Ctrl-C, which says what was kept and how to resume; one line each.

The stub models live in a module made here (``skyref_test_stubs``, put in ``sys.modules``), so
``--model skyref_test_stubs:NAME`` imports them; the reference is a made-up 8-direction EXR (a
``directions`` camera), so nothing is rendered except where a test interrupts a render.
"""

import math
import sys
import types
from types import SimpleNamespace

import numpy as np
import pytest

import skyref.validate.registry as models_module
import skyref.scenes.job as job_module
import skyref.validate.suite as runner_module
from skyref.validate.registry import get_model, register
from skyref.atmosphere.models.base import checked_output
from skyref.atmosphere.presets import load_atmosphere
from skyref.cli import main
from skyref.errors import EXIT_CODES, InputError, Interrupted, ModelError
from skyref.scenes.case import Case, sun_direction
from skyref.scenes.sunlight import model_direct_sun
from skyref.validate.aerial import model_terms

STUBS = "skyref_test_stubs"
VIEWS = [(90, 0), (60, 45), (45, 180), (30, 270), (20, 90), (10, 180), (5, 120), (3, 300)]


class Stub:
    """A sky model whose ``sky_radiance`` returns ``output(n)`` for n directions."""

    description = "a stub"

    def __init__(self, name, output, capabilities=frozenset({"sky"})):
        self.name, self.output, self.capabilities = name, output, capabilities

    def sky_radiance(self, case, directions):
        return self.output(len(directions))


def _raises(n):
    raise ZeroDivisionError("boom\nand a second line")


def _some(value, count):
    def output(n):
        values = np.full((n, 3), 0.1)
        values.flat[:count] = value
        return values
    return output


class NoMethods:
    name, description, capabilities = "no-methods", "a stub without its method", frozenset({"sky"})


STUB_OBJECTS = {
    "WIDE": Stub("wide", lambda n: np.ones((n, 4))),
    "FLAT": Stub("flat", lambda n: np.ones(n)),
    "TRANSPOSED": Stub("transposed", lambda n: np.ones((3, n))),
    "NAN": Stub("nan", _some(np.nan, 2)),
    "NEGATIVE": Stub("negative", _some(-0.5, 3)),
    "RAISES": Stub("raises", _raises),
    "TYPO": Stub("typo", _some(0.1, 0), frozenset({"Sky"})),
    "STRING": Stub("string", _some(0.1, 0), "sky"),
    "FAKE_FOG": Stub("fog-exp", _some(0.1, 0)),
    "NO_METHODS": NoMethods(),
    "FUNCTION": _raises,
    "CLASS": Stub,
}


@pytest.fixture(autouse=True)
def stubs(monkeypatch):
    module = types.ModuleType(STUBS)
    module.__dict__.update(STUB_OBJECTS)
    monkeypatch.setitem(sys.modules, STUBS, module)
    monkeypatch.setattr(models_module, "_registered", {})


@pytest.fixture(scope="module")
def reference(made_up_reference):
    """``ref.exr``: 8 sky directions of earth-bruneton, sun 20°, a smooth made-up radiance."""
    directions = [sun_direction(math.radians(e), math.radians(a)).tolist() for e, a in VIEWS]
    camera = {"projection": "directions", "width": len(directions), "height": 1, "directions": directions}
    case = Case(load_atmosphere("earth-bruneton"), math.radians(20.0), camera=camera)
    return made_up_reference("ref", case, np.linspace(0.05, 0.2, len(directions))[None, :, None]
                             * np.array([0.3, 0.6, 1.0]))


def score(reference, *models: str) -> int:
    argv = ["score", "--reference", str(reference)]
    for model in models:
        argv += ["--model", model if ":" in model or model == "fog-exp" else f"{STUBS}:{model}"]
    return main(argv)


def test_each_error_type_has_its_exit_code():
    assert EXIT_CODES == {InputError: 2, ModelError: 3, Interrupted: 130}


@pytest.mark.parametrize("stub, what", [
    ("WIDE", "sky_radiance returned shape (8, 4), expected (8, 3)"),
    ("FLAT", "sky_radiance returned shape (8,), expected (8, 3)"),
    ("TRANSPOSED", "sky_radiance returned shape (3, 8), expected (8, 3)"),
    ("NAN", "sky_radiance returned 2 NaN or infinite values of 24"),
    ("NEGATIVE", "sky_radiance returned 3 negative values of 24, e.g. -0.5"),
    ("RAISES", "sky_radiance raised ZeroDivisionError: boom / and a second line"),
])
def test_a_faulty_model_exits_3_naming_the_model_the_case_and_the_fault(reference, one_line_error, stub, what):
    assert score(reference, "fog-exp", stub) == 3
    err = one_line_error()
    assert err == f"skyref: error: model {STUB_OBJECTS[stub].name} on Case ref: {what}\n"


@pytest.mark.parametrize("stub, needles", [
    ("FUNCTION", ["skyref_test_stubs:FUNCTION", "is a function, not a model",
                  "(it has no name, description, capabilities)"]),
    ("CLASS", ["skyref_test_stubs:CLASS", "is the class Stub", "instance"]),
    ("NO_METHODS", ["has the sky capability but no sky_radiance method"]),
    ("TYPO", ["skyref_test_stubs:TYPO.capabilities = 'Sky'", "did you mean sky?", "valid: sky, aerial, sun"]),
    ("STRING", ["skyref_test_stubs:STRING.capabilities = 'sky'", "must be a set"]),
])
def test_an_object_that_is_not_a_model_exits_2_with_one_line(reference, one_line_error, stub, needles):
    assert score(reference, stub) == 2
    err = one_line_error()
    assert all(needle in err for needle in needles), err


@pytest.mark.parametrize("models, needle", [
    (["fog-exp", "FAKE_FOG"], "--model = 'fog-exp': names two different models"),
    (["fog-exp", "fog-exp"], "--model = 'fog-exp': is given twice"),
])
def test_two_models_of_one_name_exit_2(reference, one_line_error, models, needle):
    assert score(reference, *models) == 2
    assert needle in one_line_error()


def test_a_changed_copy_scored_alone_may_keep_the_built_in_name(reference, capsys):
    """The regression recipe: a copy of a built-in model under its name, scored without it."""
    assert score(reference, "FAKE_FOG") == 0
    assert "fog-exp" in capsys.readouterr().out


def test_register_refuses_a_built_in_name_another_models_name_and_a_non_model():
    with pytest.raises(InputError, match="is a built-in model's"):
        register(STUB_OBJECTS["FAKE_FOG"])
    register(STUB_OBJECTS["WIDE"])
    register(STUB_OBJECTS["WIDE"])  # the same object again: harmless
    with pytest.raises(InputError, match="already registered"):
        register(Stub("wide", _some(0.1, 0)))
    with pytest.raises(InputError, match="did you mean sky"):
        register(STUB_OBJECTS["TYPO"])
    assert get_model("wide") is STUB_OBJECTS["WIDE"]


@pytest.mark.parametrize("argv, needle", [
    (["--model", f"{STUBS}:TYPO"], "'Sky'"),
    (["--model", "fog-exp", "--model", f"{STUBS}:FAKE_FOG"], "two different models"),
    (["--model", "fog-exp", "--model-images", "IMAGES/fog-exp"], "rename the folder or give --engine-name"),
    (["--model", "fog-exp", "--model-images", "IMAGES", "--engine-name", "fog-exp"], "choose another"),
    (["--model-images", "IMAGES", "--engine-name", " "], "must not be empty"),
    (["--engine-name", "mine"], "give --model-images DIR"),
    (["--no-builtin"], "leaves nothing to score"),
])
def test_suite_checks_the_models_before_rendering_anything(tmp_path, one_line_error, no_render, argv, needle):
    argv = [arg.replace("IMAGES", str(tmp_path)) for arg in argv]
    assert main(["suite", "--quick", "--out", str(tmp_path / "out"), *argv]) == 2
    assert needle in one_line_error()
    assert not (tmp_path / "out").exists()


def test_a_faulty_sun_model_stops_the_suite_before_any_render(tmp_path, one_line_error, monkeypatch, forbid_renders):
    """The direct-sun scores need no reference, so they are made first: a sun model's fault costs no render."""
    forbid_renders(monkeypatch)
    sys.modules[STUBS].BROKEN_SUN = SunStub(lambda n: 1 / 0)
    assert main(["suite", "--quick", "--quiet", "--out", str(tmp_path / "out"), "--model", f"{STUBS}:BROKEN_SUN"]) == 3
    assert "model sun-stub on Case sunlight" in one_line_error()
    assert not list((tmp_path / "out").glob("references/*.exr"))


def test_an_aerial_only_model_is_scored_not_dropped(reference, capsys):
    """A model named with --model that draws no sky is kept: not covered on a sky Case, with the reason."""
    sys.modules[STUBS].AERIAL_ONLY = AerialStub(lambda n: (np.ones((n, 3)), np.zeros((n, 3))))
    assert score(reference, "AERIAL_ONLY") == 0
    assert "aerial-stub" in capsys.readouterr().out


def test_a_sun_only_model_cannot_be_scored_on_an_image(reference, one_line_error):
    sys.modules[STUBS].SUN_ONLY = SunStub(lambda n: np.ones(n))
    assert score(reference, "SUN_ONLY") == 2
    assert "gives the sun's transmittance only" in one_line_error()


MODEL_FILE = """
import numpy as np


class Grey:
    name, description, capabilities = "file-grey", "a grey sky from a file", frozenset({"sky"})

    def sky_radiance(self, case, directions):
        return np.full((len(directions), 3), 0.1)


MODEL = Grey()
"""


def test_a_model_named_by_its_python_file_is_scored(reference, tmp_path, capsys, monkeypatch):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "grey.py").write_text(MODEL_FILE)
    monkeypatch.chdir(tmp_path)
    assert main(["score", "--reference", str(reference), "--model", "mine/grey.py:MODEL"]) == 0
    assert "file-grey" in capsys.readouterr().out
    assert get_model(f"{tmp_path}/mine/grey.py:MODEL") is get_model("mine/grey.py:MODEL")  # one module per file


@pytest.mark.parametrize("content, spec, needle", [
    (MODEL_FILE, "missing.py:MODEL", "no such Python file missing.py"),
    (MODEL_FILE, "grey.py:NOPE", "cannot be imported"),
    (MODEL_FILE, "grey.py", "names a file, not the model in it: give grey.py:ATTRIBUTE"),
    (MODEL_FILE, ":MODEL", "must be package.module:attribute or path/to/file.py:attribute"),
    ("raise ValueError('bad config')", "grey.py:MODEL", "its module raised ValueError on import: bad config"),
    ("MODEL = 3", "grey.py:MODEL", "not a model"),
])
def test_a_bad_model_file_exits_2_with_one_line(reference, tmp_path, one_line_error, monkeypatch, content, spec,
                                                needle):
    (tmp_path / "grey.py").write_text(content)
    monkeypatch.chdir(tmp_path)
    assert main(["score", "--reference", str(reference), "--model", spec]) == 2
    assert needle in one_line_error()


# --- faults on the other calls: aerial terms, the sun, spectral radiance ----------------------

class AerialStub:
    name, description, capabilities = "aerial-stub", "a stub", frozenset({"aerial"})

    def __init__(self, terms):
        self.terms = terms

    def aerial_perspective(self, case, directions, distance):
        return self.terms(len(directions))


def aerial_result(mode="rgb"):
    """A stand-in for an aerial ``CaseResult``: 2 × 2 pixels, 3 of them on surfaces."""
    depth = np.array([[100.0, 200.0], [300.0, np.inf]])
    directions = np.tile(np.array([0.0, 0.6, 0.8]), (2, 2, 1))
    aerial = SimpleNamespace(depth=depth, surfaces=np.isfinite(depth))
    return SimpleNamespace(case=SimpleNamespace(mode=mode), case_id="aerial-1", directions=directions,
                           valid=np.ones((2, 2), bool), aerial=aerial)


@pytest.mark.parametrize("terms, what", [
    (lambda n: np.ones((n, 3)), "aerial_perspective returned a ndarray, expected a pair (transmittance, inscatter)"),
    (lambda n: (np.ones((n, 3)), np.ones(n)), "aerial_perspective's inscatter returned shape (3,), expected (3, 3)"),
    (lambda n: (np.full((n, 3), -0.1), np.ones((n, 3))),
     "aerial_perspective's transmittance returned 9 negative values of 9"),
    (lambda n: (np.ones((n, 3)), np.full((n, 3), np.nan)), "aerial_perspective's inscatter returned 9 NaN"),
])
def test_bad_aerial_terms_are_a_model_error(terms, what):
    with pytest.raises(ModelError) as error:
        model_terms(AerialStub(terms), aerial_result())
    assert str(error.value).startswith(f"model aerial-stub on Case aerial-1: {what}")


class SunStub:
    name, description, capabilities = "sun-stub", "a stub", frozenset({"sun"})

    def __init__(self, values):
        self.values = values

    def sun_transmittance(self, case):
        return self.values(len(case.wavelengths))


@pytest.mark.parametrize("values, what", [
    (lambda n: np.ones((n, 1)), "sun_transmittance returned shape (3, 1), expected (3,)"),
    (lambda n: -np.ones(n), "sun_transmittance returned 3 negative values of 3, e.g. -1.0"),
    (lambda n: 1 / 0, "sun_transmittance raised ZeroDivisionError: division by zero"),
])
def test_a_bad_sun_transmittance_is_a_model_error_naming_the_sunlight_case(values, what):
    with pytest.raises(ModelError) as error:
        model_direct_sun(SunStub(values), load_atmosphere("earth-bruneton"), [10.0], 2.0)
    assert str(error.value) == f"model sun-stub on Case sunlight earth-bruneton rgb, sun 10°, observer 2 m: {what}"


def test_spectral_radiance_may_leave_the_gamut_but_not_have_negative_xyz():
    inside = np.array([[-0.05, 1.0, 0.1], [0.2, 0.2, 0.2]])  # negative Rec.709 red, positive X, Y, Z
    assert checked_output(Stub("s", None), "c", "sky_radiance", inside, (2, 3), "spectral").shape == (2, 3)
    with pytest.raises(ModelError, match="1 of 2 radiances with a negative CIE X, Y or Z"):
        checked_output(Stub("s", None), "c", "sky_radiance", [[0.0, 0.0, -0.5], [0.2, 0.2, 0.2]], (2, 3), "spectral")


# --- Ctrl-C: exit 130, what was kept and how to resume ----------------------------------------

RENDER = ["render", "sky", "--atmosphere", "earth-bruneton", "--sun-elevation", "10", "--width", "16",
          "--height", "8", "--spp", "8", "--quiet"]


def _mitsuba_interrupt():
    """What Ctrl-C inside ``mi.render`` gives: a RuntimeError caused by the KeyboardInterrupt."""
    try:
        raise KeyboardInterrupt
    except KeyboardInterrupt as interrupt:
        raise RuntimeError("drjit.custom(<mitsuba.python.util._RenderOp>): error while performing a custom "
                           "differentiable operation. (see above).") from interrupt


@pytest.mark.parametrize("interrupt", [KeyboardInterrupt, _mitsuba_interrupt])
def test_an_interrupted_render_exits_130_saying_which_passes_it_kept_and_resumes(tmp_path, one_line_error, monkeypatch,
                                                                                 interrupt):
    render_pass, calls = job_module.render_pass, []

    def interrupted_pass(job):
        calls.append(job.index)
        if len(calls) > 1 and isinstance(interrupt, type):
            raise interrupt
        if len(calls) > 1:
            interrupt()
        return render_pass(job)

    monkeypatch.setattr(job_module, "render_pass", interrupted_pass)
    output = tmp_path / "sky.exr"
    assert main(RENDER + ["--output", str(output)]) == 130
    assert one_line_error() == (f"skyref: interrupted; 1 finished pass (pass 0) kept in {output}.job; "
                                      "rerun the same command to resume from them\n")
    assert not output.exists()
    monkeypatch.setattr(job_module, "render_pass", lambda job: calls.append(job.index) or render_pass(job))
    assert main(RENDER + ["--output", str(output)]) == 0
    assert calls == [0, 1, 1, 2, 3] and output.is_file()  # pass 0 was not rendered again


def test_an_interrupted_suite_exits_130_saying_which_references_it_kept(tmp_path, one_line_error, monkeypatch):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(runner_module, "run_suite", interrupted)
    out = tmp_path / "out"
    assert main(["suite", "--quick", "--out", str(out), "--model", "fog-exp"]) == 130
    assert one_line_error() == (f"skyref: interrupted; 0 finished references kept in {out / 'references'}; "
                                      "rerun the same command to resume: the kept references and passes are reused\n")


def test_an_interrupted_suite_keeps_the_passes_of_the_case_in_progress_and_resumes(tmp_path, one_line_error,
                                                                                   monkeypatch):
    import skyref.scenes.suite as suite_module
    from skyref.scenes.suite import suite_case

    case = suite_case("earth-bruneton", None, 20.0, 2.0, "latlong", "rgb", 8, 256)  # 4 passes of 64 spp
    monkeypatch.setattr(suite_module, "quick_suite", lambda: [case])
    render_pass, calls = job_module.render_pass, []

    def interrupted_pass(job):
        calls.append(job.index)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return render_pass(job)

    monkeypatch.setattr(job_module, "render_pass", interrupted_pass)
    out = tmp_path / "out"
    argv = ["suite", "--quick", "--quiet", "--out", str(out), "--model", "fog-exp"]
    assert main(argv) == 130
    job_dir = next((out / "references").glob("*.job"))
    assert one_line_error() == (f"skyref: interrupted; 0 finished references kept in {out / 'references'}, and 2 "
                                f"finished passes of the reference in progress kept in {job_dir}; rerun the same "
                                "command to resume: the kept references and passes are reused\n")
    assert main(argv) == 0
    assert calls == [0, 1, 2, 2, 3] and not job_dir.exists()  # passes 0 and 1 were not rendered again


def test_an_interrupted_score_kept_nothing(reference, one_line_error, monkeypatch):
    import skyref.validate.evaluate as evaluate_module

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(evaluate_module, "case_result", interrupted)
    assert score(reference, "fog-exp") == 130
    assert one_line_error() == "skyref: interrupted; nothing was kept; rerun the command\n"


def test_every_built_in_model_passes_the_model_checks():
    for name, path in models_module.BUILT_IN.items():
        assert get_model(path) is get_model(name)
