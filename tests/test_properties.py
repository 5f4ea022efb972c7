"""Property-based tests (issue 15 item 7): random invalid atmospheres and command-line arguments.

Each atmosphere is a preset's ``to_dict()`` with one random mutation (an unknown key in a random
table, a required key deleted, a number replaced by a wrong type, NaN, infinity, a negative or an
out-of-range value). Loading it must raise ``InputError`` with a one-line message; the command line
given it (or a bad numeric argument) must exit 2 with one line on stderr and write nothing. Nothing
renders: the render and suite functions are replaced by ones that fail the test (``no_render``).
"""

import copy
import math

import pytest
import tomli_w
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

from skyref.atmosphere.atmosphere import Atmosphere
from skyref.atmosphere.presets import load_atmosphere, preset_names
from skyref.cli import main
from skyref.errors import InputError

SETTINGS = settings(max_examples=150, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
PRESETS = {name: load_atmosphere(name).to_dict() for name in preset_names()}

# Numbers that must be positive, and those that must lie in [lo, hi] (planet.ground_albedo, g).
POSITIVE = {"ground_radius", "top_radius", "scale_height", "pressure", "temperature", "wavelength"}
RANGES = {"ground_albedo": (0.0, 1.0), "g": (-1.0, 1.0), "depolarisation": (0.0, 1.0)}
# Keys that every table of their kind needs.
REQUIRED = {("planet", "ground_radius"), ("planet", "top_radius"), ("constituent", "name"),
            ("constituent", "density"), ("typed", "type")}


def _tables(data, path=()):
    """(path, kind) of every table in an atmosphere dict: the top level, planet, constituents and
    their typed sub-tables."""
    yield path, "top"
    yield path + ("planet",), "planet"
    for i, constituent in enumerate(data.get("constituents", [])):
        yield path + ("constituents", i), "constituent"
        for key, value in constituent.items():
            if isinstance(value, dict):
                yield path + ("constituents", i, key), "typed"


def _get(data, path):
    for part in path:
        data = data[part]
    return data


def _numbers(data):
    """(path, key, value) of every finite real number directly in a table (not in a list)."""
    for path, _ in _tables(data):
        for key, value in _get(data, path).items():
            if isinstance(value, float | int) and not isinstance(value, bool):
                yield path, key, value


@st.composite
def invalid_atmospheres(draw):
    """A preset's dict with one mutation that makes it invalid, and a word saying which."""
    data = copy.deepcopy(PRESETS[draw(st.sampled_from(sorted(PRESETS)))])
    tables = list(_tables(data))
    kind = draw(st.sampled_from(["unknown key", "deleted", "wrong type", "nan", "inf", "negative",
                                 "out of range"]))
    if kind == "unknown key":
        path, _ = draw(st.sampled_from(tables))
        table = _get(data, path)
        key = draw(st.text("abcdefghijklmnopqrstuvwxyz_", min_size=1, max_size=12).filter(lambda k: k not in table))
        table[key] = draw(st.one_of(st.floats(allow_nan=False), st.text(max_size=5), st.booleans()))
        return data, kind
    if kind == "deleted":
        choices = [(path, key) for path, table_kind in tables for (k, key) in REQUIRED
                   if k == table_kind and key in _get(data, path)]
        path, key = draw(st.sampled_from(choices))
        del _get(data, path)[key]
        return data, kind
    numbers = list(_numbers(data))
    if kind in ("wrong type", "nan", "inf"):
        path, key, _ = draw(st.sampled_from(numbers))
        bad = {"nan": st.just(math.nan),
               "inf": st.sampled_from([math.inf, -math.inf]),
               "wrong type": st.one_of(st.text(max_size=6), st.lists(st.floats(0, 1), max_size=2),
                                       st.just({"x": 1.0}), st.booleans())}[kind]
    elif kind == "negative":
        path, key, _ = draw(st.sampled_from([n for n in numbers if n[1] in POSITIVE]))
        bad = st.floats(max_value=-1e-6, allow_nan=False, allow_infinity=False) | st.just(0.0)
    else:
        path, key, _ = draw(st.sampled_from([n for n in numbers if n[1] in RANGES]))
        lo, hi = RANGES[key]
        bad = (st.floats(max_value=lo, exclude_max=True, allow_nan=False, allow_infinity=False)
               | st.floats(min_value=hi, exclude_min=True, allow_nan=False, allow_infinity=False))
    _get(data, path)[key] = draw(bad)
    return data, kind


def _mutated(preset, path, key, value):
    data = copy.deepcopy(PRESETS[preset])
    _get(data, path)[key] = value
    return data, "wrong type"


# Found by these properties: TOML's booleans and numeric strings passed as numbers (float(False) is
# 0.0, float("1e3") 1000.0), so `ground_albedo = false` silently meant 0.0 (fixed in errors.finite).
REGRESSIONS = [_mutated("earth-bruneton", ("planet",), "ground_albedo", False),
               _mutated("earth-bruneton", ("planet",), "top_radius", "6420000.0"),
               _mutated("mars", ("constituents", 1, "phase"), "g", False)]


def test_the_presets_themselves_load():
    for data in PRESETS.values():
        Atmosphere.from_dict(copy.deepcopy(data))


@SETTINGS
@given(invalid_atmospheres())
@example(REGRESSIONS[0])
@example(REGRESSIONS[1])
@example(REGRESSIONS[2])
def test_an_invalid_atmosphere_is_an_input_error_of_one_line(drawn):
    data, kind = drawn
    event(kind)
    with pytest.raises(InputError) as error:
        Atmosphere.from_dict(data)
    assert len(str(error.value).splitlines()) == 1, (kind, str(error.value))


def _exit_code(argv) -> int:
    try:
        return main(argv)
    except SystemExit as stop:  # argparse's usage errors
        return stop.code


def _one_line_and_nothing_written(capsys, folder):
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].strip() and "Traceback" not in err, err
    assert [p.name for p in folder.iterdir()] == ["in"]


def _toml(data) -> str | None:
    """The TOML text of ``data``, or None where TOML cannot hold it (None values)."""
    try:
        return tomli_w.dumps(data)
    except TypeError:
        return None


@SETTINGS
@given(drawn=invalid_atmospheres(), command=st.sampled_from(["render", "presets"]))
@example(drawn=REGRESSIONS[0], command="render")
@example(drawn=REGRESSIONS[1], command="presets")
def test_the_command_line_given_an_invalid_atmosphere_exits_2_with_one_line(drawn, command, no_render, capsys,
                                                                            tmp_path_factory):
    text = _toml(drawn[0])
    if text is None:
        return
    folder = tmp_path_factory.mktemp("run")
    (folder / "in").mkdir()
    atmosphere = folder / "in" / "sky.toml"
    atmosphere.write_text(text)
    capsys.readouterr()
    if command == "render":
        argv = ["render", "sky", "--atmosphere", str(atmosphere), "--sun-elevation", "10", "--width", "16",
                "--height", "8", "--spp", "8", "--quiet", "--output", str(folder / "out.exr")]
    else:
        argv = ["presets", "--toml", str(atmosphere)]
    assert _exit_code(argv) == 2
    _one_line_and_nothing_written(capsys, folder)


_BAD_INTEGER = st.one_of(st.integers(max_value=0), st.sampled_from(["nan", "inf", "1.5", "x", ""]))
_NOT_FINITE = st.sampled_from(["nan", "inf", "-inf", "x", ""])
BAD_ARGUMENTS = st.one_of(
    st.tuples(st.just("--width"), _BAD_INTEGER),
    st.tuples(st.just("--height"), _BAD_INTEGER),
    st.tuples(st.just("--spp"), _BAD_INTEGER),
    st.tuples(st.just("--seed"), st.one_of(st.integers(max_value=-1), st.integers(min_value=2**63),
                                           st.sampled_from(["nan", "1.5", "x"]))),
    st.tuples(st.just("--sun-elevation"), st.one_of(_NOT_FINITE, st.floats(min_value=90, exclude_min=True,
                                                                          allow_infinity=False),
                                                    st.floats(max_value=-90, exclude_max=True,
                                                              allow_infinity=False))),
    st.tuples(st.just("--fov"), st.one_of(_NOT_FINITE, st.floats(max_value=0, allow_infinity=False),
                                          st.floats(min_value=180, allow_infinity=False))),
)


@SETTINGS
@given(argument=BAD_ARGUMENTS)
def test_a_bad_numeric_argument_exits_2_with_one_line(argument, no_render, capsys, tmp_path_factory):
    option, value = argument
    folder = tmp_path_factory.mktemp("run")
    (folder / "in").mkdir()
    value = str(value)
    argv = ["render", "sky", "--atmosphere", "earth-bruneton", "--sun-elevation", "10", "--width", "16",
            "--height", "8", "--spp", "8", "--quiet", "--projection", "perspective",
            "--output", str(folder / "out.exr"), f"{option}={value}"]  # '=': a value may start with '-'
    capsys.readouterr()
    assert _exit_code(argv) == 2, argv
    _one_line_and_nothing_written(capsys, folder)
