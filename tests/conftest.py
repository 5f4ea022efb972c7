"""Session-wide test settings (model tables are cached in a per-run folder, never in ~/.cache) and
the helpers of the command-line tests: a made-up reference EXR, the one-line error check and
``no_render``."""

import numpy as np
import pytest


@pytest.fixture(autouse=True, scope="session")
def _model_tables_folder(tmp_path_factory):
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("SKYREF_TABLES", str(tmp_path_factory.mktemp("tables")))
        yield


@pytest.fixture(scope="session")
def made_up_reference(tmp_path_factory):
    """``write(name, case, radiance)``: the path of a made-up but well-formed reference EXR
    ``NAME.exr`` of ``case`` with ``radiance`` (H, W, 3) and a 2 % standard error, recorded as 16 spp
    of volpathmis in 4 passes; nothing is rendered."""
    from skyref.scenes.render import Rendered, write_rendered

    def write(name: str, case, radiance: np.ndarray):
        record = {"integrator": "volpathmis", "spp": 16, "passes": [4, 4, 4, 4], "seed": 0, "max_depth": -1,
                  "seconds": 0.0, "versions": {}}
        path = tmp_path_factory.mktemp(name) / f"{name}.exr"
        write_rendered(path, case, Rendered(radiance, 0.02 * radiance, None, record))
        return path
    return write


@pytest.fixture
def one_line_error(capsys):
    """``read()``: stderr so far, checked to be one line without a traceback."""
    def read() -> str:
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
        return err
    return read


def _nothing_renders(*args, **kwargs):
    raise AssertionError("rendered despite a bad input")


def _forbid_renders(patch: pytest.MonkeyPatch) -> None:
    """Any reference render (the cache's, through a job folder or whole, or a pass) fails the test."""
    import skyref.scenes.job as job_module
    import skyref.validate.cache as cache_module

    patch.setattr(job_module, "render_pass", _nothing_renders)
    patch.setattr(cache_module, "render_case", _nothing_renders)
    patch.setattr(cache_module, "render_job", _nothing_renders)


@pytest.fixture(scope="session")
def forbid_renders():
    """``forbid_renders(monkeypatch)``: from then on any reference render fails the test (for
    module-scoped fixtures, which cannot take ``no_render``)."""
    return _forbid_renders


@pytest.fixture
def no_render(monkeypatch):
    """Rendering or running a suite fails the test; the value is the failing function, for
    replacing others."""
    import skyref.scenes.job as job_module
    import skyref.validate.suite as runner_module

    _forbid_renders(monkeypatch)
    monkeypatch.setattr(job_module, "render_job", _nothing_renders)
    monkeypatch.setattr(runner_module, "run_suite", _nothing_renders)
    return _nothing_renders


def _write_engine_exr(path, image: np.ndarray) -> None:
    """What an engine writes: a plain float32 R, G, B EXR."""
    import OpenEXR

    image = np.asarray(image, dtype=np.float32)
    channels = {c: np.ascontiguousarray(image[..., i]) for i, c in enumerate("RGB")}
    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}, channels).write(str(path))


@pytest.fixture(scope="session")
def write_engine_exr():
    """``write_engine_exr(path, image)``: write an (H, W, 3) image as an engine would (float32 R, G, B)."""
    return _write_engine_exr
