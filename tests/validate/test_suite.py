"""The suite runner: references from the cache, every applicable model scored, scores.json
(CONTRACT.md) and report.html written; Cases exported for an engine, and the engine's EXR
folder scored as one more model (the real-time engine recipe, end to end).

Tiny: two 16×8 latlong Cases at 16 spp (sun +20°, which every model covers, and −2°, which
Hoffman–Preetham does not), rendered once for the module.
"""

import json
import shutil
from pathlib import Path

import numpy as np
import OpenEXR
import pytest

import skyref.scenes.suite as suite_module
import skyref.validate.suite as runner_module
from skyref.validate.registry import get_model
from skyref.cli import main
from skyref.errors import InputError
from skyref.scenes.case import Case
from skyref.scenes.projection import pixel_directions
from skyref.scenes.reference import read_exr
from skyref.scenes.suite import suite_case
from skyref.validate.cache import cache_key
from skyref.validate.regression import METRICS
from skyref.validate.suite import export_cases, run_suite

MODELS = ("nishita-1993", "hoffman-preetham-2002")
CONTRACT_METRICS = ("rrmse", "mean_rel_err", "p95_rel_err", "delta_e2000_mean", "flip_mean", "noise_floor_rrmse")
ENGINE = "my-engine"


def strict_json(text: str):
    """JSON as a strict parser reads it (no NaN/Infinity tokens)."""

    def reject(token):
        raise ValueError(f"non-standard JSON token {token}")

    return json.loads(text, parse_constant=reject)


@pytest.fixture(scope="module")
def cases():
    return [suite_case("earth-bruneton", None, sun, 2.0, "latlong", "rgb", 16, 16) for sun in (20.0, -2.0)]


@pytest.fixture(scope="module")
def suite_run(tmp_path_factory, cases):
    out = tmp_path_factory.mktemp("suite")
    progress = []
    results = run_suite(cases, out, [get_model(name) for name in MODELS],
                        progress=lambda case_id, what: progress.append((case_id, what)))
    return {"out": out, "results": results, "progress": progress,
            "text": (out / "scores.json").read_text()}


def quick_report(path, results, title="skyref report", sunlight=None, validation=None, models=None):
    """Stands in for the HTML report (its matplotlib figures cost about a second each)."""
    Path(path).write_text("<!doctype html>" + " ".join(r.case_id for r in results))
    return Path(path)


def engine_render(case_json: dict) -> np.ndarray:
    """'The engine': Nishita on the pixels of an exported Case, from the exported JSON only;
    below-horizon pixels get an arbitrary ground colour (they are not scored)."""
    case = Case.from_dict(case_json)
    directions, _ = pixel_directions(case_json["camera"])
    sky = directions[..., 2] >= 0.0
    image = np.tile(np.array([0.3, 0.2, 0.1]), directions.shape[:2] + (1,))
    image[sky] = get_model("nishita-1993").sky_radiance(case, directions[sky])
    return image


@pytest.fixture(scope="module")
def exported(tmp_path_factory, cases):
    folder = tmp_path_factory.mktemp("cases")
    return folder, export_cases(cases, folder)


@pytest.fixture(scope="module")
def engine_run(tmp_path_factory, suite_run, cases, exported, write_engine_exr, forbid_renders):
    """The recipe: export the Cases, render them in the engine (all but the second Case),
    score the folder; in the suite's out folder, so the references must all be reused."""
    _, paths = exported
    engine = tmp_path_factory.mktemp("images") / ENGINE
    engine.mkdir()
    first = json.loads(paths[0].read_text())
    write_engine_exr(engine / f"{first['id']}.exr", engine_render(first))
    progress = []
    with pytest.MonkeyPatch.context() as patch:
        forbid_renders(patch)  # the references are cached
        patch.setattr(runner_module, "write_report", quick_report)  # the report is tested above
        results = run_suite(cases, suite_run["out"], [get_model(name) for name in MODELS], images=engine,
                            progress=lambda case_id, what: progress.append((case_id, what)))
    return {"results": results, "progress": progress, "engine": engine,
            "scores": strict_json((suite_run["out"] / "scores.json").read_text())}


def test_run_suite_writes_scores_json_in_the_contract_layout(suite_run, cases):
    assert [what for _, what in suite_run["progress"]] == ["rendered", "rendered"]
    scores = strict_json(suite_run["text"])
    assert set(scores) >= {"cases", "leaderboard"}
    assert [c["id"] for c in scores["cases"]] == [c.case_id for c in cases]
    for entry, suite_case_ in zip(scores["cases"], cases):
        assert Path(entry["reference"]).is_file()
        assert Path(entry["reference"]).parent == suite_run["out"] / "references"
        assert entry["case"] == json.loads(json.dumps(suite_case_.case.to_dict()))
        assert set(entry["models"]) == set(MODELS)
    for entry in scores["cases"]:
        for name, model in entry["models"].items():
            if "not_covered" in model:
                continue
            assert set(model) >= {"metrics", "seconds"}
            assert model["seconds"] >= 0.0
            for metric in CONTRACT_METRICS:
                value = model["metrics"][metric]
                assert isinstance(value, float) and np.isfinite(value) and value >= 0.0, (name, metric)
    # every model scored where it applies; the one that does not says why
    covered = scores["cases"][0]["models"]
    assert all("metrics" in covered[name] for name in MODELS)
    below = scores["cases"][1]["models"]
    assert "metrics" in below["nishita-1993"]
    assert set(below["hoffman-preetham-2002"]) == {"not_covered"}
    assert "horizon" in below["hoffman-preetham-2002"]["not_covered"]
    board = {m["name"]: m for m in scores["leaderboard"]["models"]}
    assert set(board) == set(MODELS)
    assert board["nishita-1993"]["covered"] == 2 and board["hoffman-preetham-2002"]["covered"] == 1


def test_run_suite_writes_the_report(suite_run, cases):
    html = (suite_run["out"] / "report.html").read_text()
    assert html.lstrip().lower().startswith("<!doctype html")
    for name in MODELS:
        assert name in html
    assert cases[0].case_id in html


def test_run_suite_scores_the_sun_models_on_the_sunlight_cases(suite_run, cases):
    """Nishita is the one model here with a sun; the sunlight Cases are earth-bruneton rgb from 2 m and
    10 km; both sky Cases get their horizontal irradiance, with each model that covers them."""
    sunlight = strict_json(suite_run["text"])["sunlight"]
    direct = sunlight["direct_sun"]
    assert list(direct["summary"]) == ["nishita-1993"]
    assert [(g["atmosphere"], g["mode"], g["observer_altitude_m"]) for g in direct["groups"]] == [
        ("earth-bruneton", "rgb", 2.0), ("earth-bruneton", "rgb", 10e3)]
    assert all(abs(e) < 1e-3 for e in direct["summary"]["nishita-1993"]["relative_error"])   # its exact sun table
    irradiance = sunlight["horizontal_irradiance"]
    assert [e["id"] for e in irradiance] == [c.case_id for c in cases]
    assert set(irradiance[0]["models"]) == set(MODELS) and "not_covered" in irradiance[1]["models"][MODELS[1]]
    assert '<section id="sunlight">' in (suite_run["out"] / "report.html").read_text()


def test_the_returned_results_match_the_json(suite_run):
    scores = strict_json(suite_run["text"])
    for result, entry in zip(suite_run["results"], scores["cases"]):
        assert result.case_id == entry["id"]
        assert result.models["nishita-1993"].metrics["rrmse"] == entry["models"]["nishita-1993"]["metrics"]["rrmse"]


def test_a_rerun_reuses_the_references(engine_run, cases):
    assert engine_run["progress"] == [(c.case_id, "cached") for c in cases]


def test_export_cases_writes_what_an_engine_needs(exported, cases):
    folder, paths = exported
    assert sorted(p.name for p in folder.iterdir()) == sorted(f"{c.case_id}{suffix}" for c in cases
                                                              for suffix in (".json", ".gbuffer.exr"))
    for path, suite_case_ in zip(paths, cases):
        data = strict_json(path.read_text())
        assert data["id"] == suite_case_.case_id
        assert set(data) >= {"camera", "sun", "observer", "atmosphere", "mode"}
        assert data["camera"] == {"projection": "latlong", "width": 16, "height": 8}
        assert data["sun"]["elevation_deg"] == pytest.approx(np.degrees(suite_case_.case.sun_elevation))
        assert len(data["sun"]["direction"]) == 3
        assert data["observer"]["altitude_m"] == 2.0 and data["mode"] == "rgb"
        # the JSON is the whole Case: rebuilt, it is the same reference (same cache key)
        rebuilt = Case.from_dict(data)
        assert cache_key(rebuilt, "volpathmis", -1, 0) == cache_key(suite_case_.case, "volpathmis", -1, 0)


def test_the_exported_gbuffer_of_a_sky_case_holds_its_pixel_directions(exported, cases):
    folder, _ = exported
    channels, header = read_exr(folder / f"{cases[0].case_id}.gbuffer.exr", "G-buffer")
    assert set(channels) == {"direction.X", "direction.Y", "direction.Z"}
    assert json.loads(header["skyref"])["id"] == cases[0].case_id
    directions, _ = pixel_directions(cases[0].case.camera)
    stored = np.stack([channels[f"direction.{c}"] for c in "XYZ"], axis=-1)
    assert np.allclose(stored, directions, atol=1e-7)


def test_the_engine_folder_is_scored_as_a_model(engine_run, cases):
    first, second = engine_run["scores"]["cases"]
    engine = first["models"][ENGINE]
    nishita = first["models"]["nishita-1993"]
    for metric in METRICS + ("noise_floor_rrmse",):
        # the engine's images are Nishita's, stored as float32
        assert engine["metrics"][metric] == pytest.approx(nishita["metrics"][metric], rel=1e-4, abs=1e-6), metric
    assert ENGINE in {m["name"] for m in engine_run["scores"]["leaderboard"]["models"]}
    result = engine_run["results"][0].models[ENGINE]
    sky = engine_run["results"][0].valid
    assert np.isnan(result.image[~sky]).all()  # the engine's ground is not scored


def test_a_missing_engine_image_is_not_covered_with_a_reason(engine_run, cases):
    second = engine_run["scores"]["cases"][1]["models"][ENGINE]
    assert set(second) == {"not_covered"}
    assert f"{cases[1].case_id}.exr" in second["not_covered"]


@pytest.fixture
def bad_engine(tmp_path, suite_run, cases):
    """A fresh out folder holding the suite's references, and an engine folder to spoil."""
    out = tmp_path / "out"
    shutil.copytree(suite_run["out"] / "references", out / "references")
    engine = tmp_path / ENGINE
    engine.mkdir()
    good = engine_render(json.loads(json.dumps({"id": cases[0].case_id, **cases[0].case.to_dict()})))
    return out, engine, good


def _spoilt(kind: str, good: np.ndarray) -> np.ndarray:
    image = good.copy()
    if kind == "nan":
        image[1, 3] = [np.nan, 0.1, 0.1]  # row 1 of 8: sky
    elif kind == "inf":
        image[2, 5, 2] = np.inf
    elif kind == "negative":
        image[0, 0, 1] = -0.01
    elif kind == "shape":
        image = image[:4, :8]
    return image


@pytest.mark.parametrize("kind", [
    "nan", "inf", "negative",
    "shape",
])
def test_a_bad_engine_image_is_an_input_error(bad_engine, cases, kind, write_engine_exr):
    out, engine, good = bad_engine
    write_engine_exr(engine / f"{cases[0].case_id}.exr", _spoilt(kind, good))
    with pytest.raises(InputError) as error:
        run_suite(cases[:1], out, [], images=engine)
    assert "model image" in str(error.value) and "\n" not in str(error.value)


@pytest.mark.parametrize("kind", [
    "nan", "negative",
    "shape",
    "no-blue",
    "not-exr",
])
def test_skyref_suite_with_a_bad_engine_image_exits_2_with_one_line(bad_engine, cases, kind, monkeypatch, capsys,
                                                                   write_engine_exr, forbid_renders):
    out, engine, good = bad_engine
    path = engine / f"{cases[0].case_id}.exr"
    if kind == "no-blue":
        OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                     {c: np.ascontiguousarray(good[..., i], dtype=np.float32)
                      for i, c in enumerate("RG")}).write(str(path))
    elif kind == "not-exr":
        path.write_text("not an image")
    else:
        write_engine_exr(path, _spoilt(kind, good))
    monkeypatch.setattr(suite_module, "quick_suite", lambda *args, **kwargs: cases[:1])
    forbid_renders(monkeypatch)  # the references are all in the cache
    monkeypatch.setattr(runner_module, "write_report", quick_report)
    code = main(["suite", "--quick", "--out", str(out), "--model", "fog-exp", "--model-images", str(engine),
                 "--quiet"])
    err = capsys.readouterr().err
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert "model image" in err


def test_missing_references_render_on_a_dask_cluster_as_they_would_here(suite_run, cases, tmp_path):
    """``run_suite(scheduler=...)`` on a 2-worker LocalCluster: each missing reference is one task,
    rendered on a worker and written here, bitwise the local render (same seeds, one thread)."""
    import dask.distributed as distributed

    from skyref.scenes.reference import read_reference

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) \
            as cluster:
        progress = []
        run_suite(cases, tmp_path, [get_model(MODELS[0])], scheduler=cluster.scheduler_address,
                  progress=lambda case_id, what: progress.append(what))
    assert progress == ["rendered", "rendered"]
    for path in (suite_run["out"] / "references").glob("*.exr"):
        local, remote = read_reference(path), read_reference(tmp_path / "references" / path.name)
        assert np.array_equal(local.radiance, remote.radiance) and np.array_equal(local.stderr, remote.stderr)
