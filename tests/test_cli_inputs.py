"""Bad inputs caught before any work (issue 15): each is one line naming the value and exit 2, from
the one check of its kind (``check_camera``, ``check_pass_size``, ``output_file``, ``load_scores``,
``check_engine_folder``, ``cluster_client``, ``read_exr``). Nothing here renders: the render and
suite functions that a command would reach are replaced by ones that fail the test.
"""

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import OpenEXR
import pytest

import skyref.scenes.job as job_module
import skyref.validate.suite as runner_module
from skyref.atmosphere.presets import load_atmosphere
from skyref.cli import main
from skyref.errors import InputError
from skyref.scenes.case import Case
from skyref.scenes.projection import check_camera
from skyref.scenes.reference import read_exr, read_reference
from skyref.scenes.render import BYTES_PER_LANE, check_pass_size
from skyref.scenes.suite import quick_suite

RENDER = ["render", "sky", "--atmosphere", "earth-bruneton", "--sun-elevation", "10", "--width", "16",
          "--height", "8", "--spp", "8", "--quiet"]


@pytest.mark.parametrize("change, message", [
    (["--projection", "perspective", "--fov", "0"], "--fov = 0.0: must lie in (0.0, 180.0)"),
    (["--projection", "perspective", "--fov", "200"], "--fov = 200.0: must lie in (0.0, 180.0)"),
    (["--projection", "perspective", "--view-elevation", "200"], "--view-elevation = 200.0: must lie in [-90.0, 90.0]"),
    (["--projection", "perspective", "--view-azimuth", "nan"], "--view-azimuth = nan: must be finite"),
    (["--height", "0"], "--height = 0: must be a positive integer"),
    (["--width", "-4"], "--width = -4: must be a positive integer"),
    (["--width", "100000", "--height", "50000"], "image size = '100000x50000': a pass of 2 spp is 1e+10 paths"),
    (["--width", "8192", "--height", "4096", "--spp", "256"], "image size = '8192x4096': a pass of 64 spp is "
                                                              "2.15e+09 paths at once, about 64 GiB at 32 bytes "
                                                              "each, over the 16 GiB limit"),
])
def test_a_bad_camera_or_size_is_one_line_before_any_render(change, message, no_render, one_line_error, tmp_path,
                                                            monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(RENDER + change + ["--output", "x.exr"]) == 2  # a repeated option: the last one counts
    assert f"skyref: error: {message}" in one_line_error()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("camera, message", [
    ({"projection": "perspective", "width": 8, "height": 4, "fov_deg": 180}, "fov_deg = 180: must lie in (0.0, 180.0)"),
    ({"projection": "perspective", "width": 8, "height": 4, "elevation_deg": -91},
     "elevation_deg = -91: must lie in [-90.0, 90.0]"),
    ({"projection": "latlong", "width": 8}, "height = None: missing"),
    ({"projection": "fisheye", "width": 8, "height": 0}, "height = 0: must be a positive integer"),
    ({"projection": "latlong", "width": 8.0, "height": 4}, "width = 8.0: must be a positive integer"),
    ({"projection": "mercator", "width": 8, "height": 4}, "projection = 'mercator': must be one of"),
    ({"projection": "directions"}, "directions = None: must be a non-empty list"),
    ({"projection": "directions", "directions": [[0, 0, 1]], "width": 2}, "width = 2: must be 1 for 1 directions"),
    ({"projection": "perspective", "width": 8, "height": 4, "fov": 30}, "camera.fov = 30: unknown key (did you mean "
                                                                         "fov_deg?)"),
    ({"projection": "latlong", "width": 8, "height": 4, "fov_deg": 30}, "camera.fov_deg = 30: unknown key (valid keys: "
                                                                         "height, projection, width)"),
])
def test_a_case_checks_its_camera(camera, message):
    with pytest.raises(InputError) as error:
        Case(load_atmosphere("earth-bruneton"), math.radians(20.0), camera=camera)
    assert str(error.value).startswith(message)


def test_a_directions_camera_needs_no_width_or_height():
    """Once a KeyError in ``scenes.sky``: the film of N directions is N × 1, the Case kept as given."""
    from skyref.scenes.sky import film

    camera = {"projection": "directions", "directions": [[0, 0, 1], [1, 0, 0.2], [0, 1, 0.5]]}
    case = Case(load_atmosphere("earth-bruneton"), math.radians(20.0), camera=camera)
    assert (film(case)["width"], film(case)["height"]) == (3, 1)
    assert case.camera == camera and "width" not in case.to_dict()["camera"]
    assert check_camera(camera)["width"] == 3


def test_the_pass_memory_estimate_and_its_limit(monkeypatch):
    camera = {"projection": "latlong", "width": 4096, "height": 2048}
    assert check_pass_size(camera, 64) == 4096 * 2048 * 64  # 16 GiB at 32 bytes a lane: just allowed
    with pytest.raises(InputError, match="over the 16 GiB limit"):
        check_pass_size(camera, 65)
    monkeypatch.setenv("SKYREF_PASS_MEMORY_GIB", "64")
    assert check_pass_size(camera, 256) * BYTES_PER_LANE == 64 * 2 ** 30
    with pytest.raises(InputError, match="more than the 4.29e\\+09 Dr.Jit can index"):
        check_pass_size({"projection": "latlong", "width": 100000, "height": 50000}, 1)
    monkeypatch.setenv("SKYREF_PASS_MEMORY_GIB", "lots")
    with pytest.raises(InputError, match="SKYREF_PASS_MEMORY_GIB = 'lots'"):
        check_pass_size(camera, 1)


@pytest.mark.parametrize("output, message", [
    ("folder.exr", "--output = 'folder.exr': is a folder: name a file to write"),
    ("missing/x.exr", "--output = 'missing/x.exr': its folder missing does not exist"),
    ("x.txt", "--output = 'x.txt': must end in .exr"),
    ("shadow.exr", "--output = 'shadow.png': is a folder"),  # its preview
])
def test_a_bad_output_path_is_one_line_before_any_render(output, message, no_render, one_line_error, tmp_path,
                                                         monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "folder.exr").mkdir()
    (tmp_path / "shadow.png").mkdir()
    assert main(RENDER + ["--output", output]) == 2
    assert f"skyref: error: {message}" in one_line_error()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["folder.exr", "shadow.png"]


SUITE = ["suite", "--quick", "--model", "fog-exp", "--quiet"]


@pytest.mark.parametrize("make, change, message", [
    (None, ["--baseline", "old.json"], "--baseline = 'old.json': no such file"),
    ("[1, 2]", ["--baseline", "old.json"], "--baseline = 'old.json': is not the scores JSON"),
    (None, ["--model-images", "engine"], "--model-images = 'engine': no such folder"),
    ("", ["--model-images", "engine"], "--model-images = 'engine': is not a folder"),
    ("dir", ["--model-images", "engine"], "--model-images = 'engine': holds none of the"),
])
def test_suite_checks_its_files_before_rendering_anything(make, change, message, no_render, one_line_error, tmp_path,
                                                          monkeypatch):
    monkeypatch.chdir(tmp_path)
    name = change[1]
    if make == "dir":
        (tmp_path / name).mkdir()
        (tmp_path / name / "not-a-case.exr").write_text("")
    elif make is not None:
        (tmp_path / name).write_text(make)
    assert main(SUITE + ["--out", "out"] + change) == 2
    err = one_line_error()
    assert f"skyref: error: {message}" in err
    if make == "dir":
        assert f"e.g. {quick_suite()[0].case_id}.exr" in err
    assert not (tmp_path / "out").exists()


def test_score_reads_its_baseline_and_json_folder_before_scoring(no_render, one_line_error, tmp_path, monkeypatch):
    import skyref.validate.evaluate as evaluate_module

    monkeypatch.setattr(evaluate_module, "case_result", no_render)
    reference = tmp_path / "ref.exr"
    assert main(["score", "--reference", str(reference), "--baseline", str(tmp_path / "old.json")]) == 2
    assert "--baseline" in one_line_error()
    assert main(["score", "--reference", str(reference), "--json", str(tmp_path / "no" / "x.json")]) == 2
    assert "--json" in one_line_error()


@pytest.mark.parametrize("command", [RENDER + ["--output", "x.exr"], SUITE + ["--out", "out"]])
def test_an_unreachable_scheduler_is_one_line_after_a_short_timeout(command, no_render, one_line_error, tmp_path,
                                                                    monkeypatch):
    import time

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(job_module, "SCHEDULER_TIMEOUT", 0.5)
    start = time.perf_counter()
    assert main(command + ["--scheduler", "tcp://127.0.0.1:1"]) == 2
    assert time.perf_counter() - start < 10
    assert ("skyref: error: --scheduler = 'tcp://127.0.0.1:1': no dask scheduler answered within 0.5 s: "
            "start one there") in one_line_error()
    assert list(tmp_path.iterdir()) == []


def test_the_scheduler_timeout_is_a_few_seconds():
    assert 1 <= job_module.SCHEDULER_TIMEOUT <= 10


def _exr(path: Path, image: np.ndarray) -> Path:
    channels = {c: np.ascontiguousarray(image[..., i], dtype=np.float32) for i, c in enumerate("RGB")}
    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}, channels).write(str(path))
    return path


@pytest.mark.parametrize("cut", [0.3, 0.7])
def test_a_truncated_exr_is_one_line_naming_the_file(cut, tmp_path, capfd):
    """Once ``ValueError: Invalid part index '0'`` (and OpenEXR's own lines on stdout and stderr)."""
    whole = _exr(tmp_path / "whole.exr", np.random.default_rng(0).random((64, 32, 3)))
    data = whole.read_bytes()
    truncated = tmp_path / "sky-1.exr"
    truncated.write_bytes(data[:int(cut * len(data))])
    with pytest.raises(InputError) as error:
        runner_module.engine_image(tmp_path, "sky-1")
    assert str(error.value).startswith(f"model image = '{truncated}': truncated or damaged OpenEXR file (")
    assert "\n" not in str(error.value)
    with pytest.raises(InputError, match="reference = .*sky-1.exr': truncated or damaged"):
        read_reference(truncated)
    assert capfd.readouterr() == ("", "")  # OpenEXR's warnings kept out of the terminal
    assert set(read_exr(whole, "x")[0]) == {"R", "G", "B"}


def test_a_nan_engine_pixel_names_the_file_row_and_column(tmp_path):
    image = np.full((4, 8, 3), 0.1)
    image[2, 5] = [0.1, np.nan, 0.1]
    path = _exr(tmp_path / "sky-1.exr", image)
    result = SimpleNamespace(case_id="sky-1", case=SimpleNamespace(mode="rgb"), valid=np.ones((4, 8), bool),
                             reference=SimpleNamespace(radiance=np.full((4, 8, 3), 0.1)))
    with pytest.raises(InputError) as error:
        runner_module._EngineImages(tmp_path, "engine").result(result)
    assert str(error.value) == (f"model image = '{path}': NaN or inf on valid pixel (row 2, column 5); 1 valid "
                                "pixels are not finite; the first is [0.10000000149011612, nan, 0.10000000149011612]")
