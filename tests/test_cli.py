import os
import subprocess
import sys

import numpy as np
import pytest

from skyref.atmosphere.presets import preset_names
from skyref.cli import main


def test_presets_lists_every_preset_with_its_coefficients(capsys):
    assert main(["presets"]) == 0
    out = capsys.readouterr().out
    for name in preset_names():
        assert f"{name}:" in out
    assert "13.558" in out and "3.996" in out and "1.881" in out  # earth-bruneton at 550 nm
    assert "vertical optical depth" in out


def test_presets_toml_prints_a_loadable_file(capsys, tmp_path):
    assert main(["presets", "--toml", "mars"]) == 0
    path = tmp_path / "mine.toml"
    path.write_text(capsys.readouterr().out)
    assert main(["presets", "--toml", str(path)]) == 0


def test_unknown_preset_is_one_line_and_exit_2(capsys):
    assert main(["presets", "--toml", "venus"]) == 2
    err = capsys.readouterr().err
    assert "'venus'" in err and len(err.strip().splitlines()) == 1


def test_unknown_command_is_one_line_and_exit_2(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["nonsense"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "nonsense" in err and len(err.strip().splitlines()) == 1


def test_the_console_script_exits_2_without_a_traceback(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[planet\n")
    run = subprocess.run([sys.executable, "-m", "skyref", "presets", "--toml", str(bad)],
                         capture_output=True, text=True)
    assert run.returncode == 2
    assert "Traceback" not in run.stderr and "malformed TOML" in run.stderr


def test_a_reader_that_stops_early_gets_no_traceback():
    """``skyref models | head -1``: when the pipe closes, writing raises BrokenPipeError (raised here
    directly, since a real pipe's timing decides whether the write fails); the console script ends
    with status 1 and no traceback."""
    script = ("import skyref.cli as cli\n"
              "def closed():\n    raise BrokenPipeError\n"
              "cli.main = closed\ncli.console()\n")
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert run.returncode == 1 and "Traceback" not in run.stderr, run.stderr


def test_models_lists_every_model_with_its_capabilities(capsys):
    """``skyref models``: one entry per registered model, the real-time ones of issue 8 included."""
    from skyref.validate.registry import model_names

    assert main(["models"]) == 0
    out = capsys.readouterr().out
    starts = [line.split()[0] for line in out.splitlines() if line and not line[0].isspace()]
    assert set(model_names()) <= set(starts)
    assert {"oneil-2005", "bruneton-2017", "hillaire-2020", "hillaire-2020-original"} <= set(starts)


RENDER = ["render", "sky", "--atmosphere", "earth-bruneton", "--sun-elevation", "10", "--width", "16",
          "--height", "8", "--spp", "8", "--quiet"]


def test_render_sky_writes_a_reference_and_a_preview_reproducibly(tmp_path):
    from skyref.scenes.reference import read_reference

    first, second = tmp_path / "a.exr", tmp_path / "b.exr"
    assert main(RENDER + ["--output", str(first)]) == 0
    assert main(RENDER + ["--output", str(second)]) == 0
    a, b = read_reference(first), read_reference(second)
    assert a.radiance.shape == (8, 16, 3) and np.all(a.stderr >= 0)
    np.testing.assert_array_equal(a.radiance, b.radiance)  # same seed, bitwise identical
    assert a.case["sun"]["elevation_deg"] == pytest.approx(10.0) and a.case["mode"] == "rgb"
    assert a.render["spp"] == 8 and a.render["integrator"] == "fast"
    assert "order1.R" not in a.channels
    with_aovs = tmp_path / "c.exr"
    assert main(RENDER + ["--aovs", "--output", str(with_aovs)]) == 0
    c = read_reference(with_aovs)
    np.testing.assert_array_equal(a.radiance, c.radiance)  # the same estimate, AOVs besides
    assert "order1.R" in c.channels and "stderr.transmittance.B" in c.channels and "depth.Z" in c.channels
    assert set(a.render["versions"]) == {"skyref", "mitsuba", "drjit"}
    assert (tmp_path / "a.png").is_file()


def test_render_sky_polarized_writes_the_stokes_channels(tmp_path, capsys):
    from skyref.scenes.reference import read_reference

    output = tmp_path / "p.exr"
    assert main(RENDER + ["--polarized", "--output", str(output)]) == 0
    p = read_reference(output)
    assert p.case["polarized"] is True
    assert p.metadata["stokes"]["channels"] == {"S1": "Q", "S2": "U", "S3": "V"}
    assert "e1 = the zenith projected" in p.metadata["stokes"]["frame"]
    assert {f"{s}.{c}" for s in ("S1", "S2", "S3") for c in "RGB"} <= set(p.channels)
    assert {f"stderr.{s}.{c}" for s in ("S1", "S2", "S3") for c in "RGB"} <= set(p.channels)
    sky = p.radiance[:4]
    degree = np.hypot(p.channels["S1.G"][:4], p.channels["S2.G"][:4]) / sky[..., 1]
    assert 0.3 < degree.max() <= 1.0 and np.all(degree <= 1.0 + 1e-3)
    assert (tmp_path / "p.polarisation.png").is_file()
    assert main(RENDER + ["--polarized", "--integrator", "volpathmis", "--output", str(tmp_path / "v.exr")]) == 2
    assert "polarised Case needs the fast integrator" in capsys.readouterr().err
    assert not (tmp_path / "v.exr").exists()


def test_all_threads_renders_the_same_samples_on_every_thread(tmp_path, monkeypatch):
    """--all-threads: passes without the one-thread restriction, the same estimate up to the order
    of float32 sums (the same seeds and samples)."""
    import skyref.scenes.job as job_module
    from skyref.scenes.reference import read_reference

    seen = []
    render_pass = job_module.render_pass
    monkeypatch.setattr(job_module, "render_pass", lambda job: seen.append(job.deterministic) or render_pass(job))
    one, every = tmp_path / "one.exr", tmp_path / "every.exr"
    assert main(RENDER + ["--output", str(one)]) == 0
    assert main(RENDER + ["--all-threads", "--output", str(every)]) == 0
    half = len(seen) // 2  # the passes of each render
    assert half > 0 and seen == [True] * half + [False] * half
    a, b = read_reference(one), read_reference(every)
    np.testing.assert_allclose(b.radiance, a.radiance, rtol=1e-5)


@pytest.mark.parametrize("change, needle", [
    (["--output", "sky.txt"], "--output"),
    (["--output", "/nonexistent/dir/sky.exr"], "--output"),
    (["--sun-elevation", "95", "--output", "x.exr"], "--sun-elevation"),
    (["--albedo", "1.5", "--output", "x.exr"], "--albedo"),
    (["--spp", "2", "--output", "x.exr"], "spp"),
    (["--seed", "65536", "--output", "x.exr"], "--seed = 65536: must be an integer in [0, 65535]"),
    (["--seed", "-1", "--output", "x.exr"], "--seed = -1: must be an integer in [0, 65535]"),
])
def test_render_sky_bad_input_is_one_line_and_exit_2(change, needle, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = RENDER.copy()
    for flag, value in zip(change[::2], change[1::2]):
        if flag in argv:
            argv[argv.index(flag) + 1] = value
        else:
            argv += [flag, value]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("command", [["presets", "--toml"], RENDER + ["--output", "x.exr", "--atmosphere"]])
def test_an_unknown_key_in_an_atmosphere_file_is_one_line_and_exit_2(command, capsys, tmp_path, monkeypatch):
    """Strict TOML (issue 15): the typo ``ground_albdo`` once rendered with albedo 0 and exit 0."""
    mine = tmp_path / "mine.toml"
    assert main(["presets", "--toml", "earth-bruneton"]) == 0
    mine.write_text(capsys.readouterr().out.replace("ground_albedo", "ground_albdo"))
    monkeypatch.chdir(tmp_path)
    assert main(command + [str(mine)]) == 2
    captured = capsys.readouterr()
    assert captured.err == ("skyref: error: planet.ground_albdo = 0.1: unknown key "
                            "(did you mean ground_albedo?)\n") and captured.out == ""
    assert list(tmp_path.iterdir()) == [mine]


def test_a_missing_cuda_device_is_one_line_and_exit_2(capsys, tmp_path):
    import mitsuba as mi

    try:
        mi.set_variant("cuda_ad_rgb")
        pytest.skip("a CUDA device is present")
    except Exception:
        pass
    output = tmp_path / "x.exr"
    assert main(RENDER + ["--device", "cuda", "--output", str(output)]) == 2
    err = capsys.readouterr().err
    assert "device" in err and "cuda" in err and len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_a_missing_llvm_is_one_line_not_an_llvm_dump(tmp_path):
    env = dict(os.environ, DRJIT_LIBLLVM_PATH="/nonexistent/libLLVM.so")
    run = subprocess.run([sys.executable, "-m", "skyref", *RENDER, "--output", str(tmp_path / "x.exr")],
                         env=env, capture_output=True, text=True)
    assert run.returncode == 1
    assert "Traceback" not in run.stderr and "libllvm19" in run.stderr
    assert not (tmp_path / "x.exr").exists()


def test_render_aerial_writes_the_decomposition(tmp_path):
    from skyref.scenes.reference import read_reference

    output = tmp_path / "ladder.exr"
    assert main(["render", "aerial", "--scene", "distance-ladder", "--atmosphere", "earth-bruneton",
                 "--sun-elevation", "15", "--sun-azimuth", "180", "--width", "32", "--height", "8", "--spp", "4",
                 "--quiet", "--output", str(output)]) == 0
    reference = read_reference(output)
    assert reference.case["scene"] == "distance-ladder" and reference.case["camera"]["projection"] == "perspective"
    for name in ("depth.Z", "transmittance.R", "surface.G", "inscatter.B", "stderr.surface.R"):
        assert name in reference.channels
    depth = reference.channels["depth.Z"]
    assert np.isfinite(depth).any() and np.all(depth[np.isfinite(depth)] > 0)   # panels and ground seen
    assert main(["render", "aerial", "--scene", "terrain", "--atmosphere", "earth-bruneton", "--sun-elevation",
                 "15", "--integrator", "volpathmis", "--spp", "4", "--output", str(tmp_path / "t.exr")]) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ladder.exr", "ladder.exr.job", "ladder.png"]


def test_the_integrator_choices_are_the_scenes_ones():
    from skyref.cli import CLI_INTEGRATORS
    from skyref.scenes.sky import INTEGRATORS

    assert sorted(CLI_INTEGRATORS) == sorted(INTEGRATORS)
