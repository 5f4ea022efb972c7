"""Aerial Cases scored term by term (validate/aerial.py): the cache renders and extends their AOVs, a
perfect model reads the composite floor, which rgb mode does not have and spectral mode does, the
best-fit fog beats the fixed one, the suite holds the aerial Cases, the distance plot's column means
are what numpy says, and scores.json and ``skyref score`` carry the terms.

Tiny: the quick suite's distance-ladder Case (128 × 8) rendered once for the module at 256 spp and
extended to 512; the composite-floor check on the modes uses a made-up spectral reference."""

import dataclasses
import json
import math
import re
from types import SimpleNamespace

import numpy as np
import pytest

import skyref.scenes.suite as suite_module
import skyref.validate.suite as runner_module
from skyref.validate.registry import get_model
from skyref.atmosphere.models.base import AERIAL, aerial_in_mode, mode_radiance
from skyref.atmosphere.presets import load_atmosphere
from skyref.cli import main
from skyref.scenes.aerial import LADDER_ALBEDOS, LADDER_DISTANCES, ladder_panels, panel_index
from skyref.scenes.case import Case
from skyref.scenes.gbuffer import gbuffer
from skyref.scenes.projection import pixel_directions
from skyref.scenes.reference import read_exr
from skyref.scenes.suite import QUICK_AERIAL_SIZE, quick_suite, standard_suite
from skyref.validate.aerial import (PANEL_DEPTH_TOLERANCE, TERMS, AerialReference, aerial_case, column_means,
                                    column_stderr, ladder_columns)
from skyref.validate.cache import ReferenceCache, cache_key, rendered_from
from skyref.validate.evaluate import case_result
from skyref.validate.leaderboard import format_leaderboards
from skyref.validate.suite import run_suite

SPP = 256
QUICK = next(c for c in quick_suite() if c.case.scene is not None)
CASE = dataclasses.replace(QUICK, spp=SPP)
AOV_CHANNELS = ["depth.Z"] + [f"{prefix}{name}.{c}" for name in TERMS for prefix in ("", "stderr.") for c in "RGB"]
ID = re.compile(r"aerial-(distance-ladder|terrain)_earth-(bruneton|preetham-T5)_sun[+-]\d\d-(front|left|behind)"
                r"_h(2m|2km|10km)_(rgb|spectral)")


def strict_json(text: str):
    """JSON as a strict parser reads it (no NaN/Infinity tokens)."""

    def reject(token):
        raise ValueError(f"non-standard JSON token {token}")

    return json.loads(text, parse_constant=reject)


class Perfect:
    """A 'model' that returns the reference's own transmittance and in-scattering on its surfaces."""

    name = "perfect"
    description = "the reference's own terms"
    capabilities = frozenset({AERIAL})

    def __init__(self, reference):
        buffers = AerialReference(reference)
        surfaces = buffers.surfaces
        self.terms = (buffers.transmittance[0][surfaces], buffers.inscatter[0][surfaces])

    def aerial_perspective(self, case, directions, distance):
        assert len(directions) == len(self.terms[0])   # the surface pixels, in image order
        return self.terms


@pytest.fixture(scope="module")
def cached(tmp_path_factory):
    """The quick aerial Case rendered by the reference cache at SPP, then extended to 2·SPP."""
    out = tmp_path_factory.mktemp("aerial")
    cache = ReferenceCache(out / "references")
    first, rendered = cache.reference(CASE.case, SPP)
    extended, more = cache.reference(CASE.case, 2 * SPP)
    return {"out": out, "first": first, "extended": extended, "what": (rendered, more)}


@pytest.fixture(scope="module")
def result(cached):
    reference = cached["extended"]
    models = [Perfect(reference)] + [get_model(name) for name in ("fog-exp", "fog-best-fit", "preetham-1999")]
    return case_result(CASE.case_id, CASE.case, reference, models)


def test_the_cache_renders_an_aerial_case_with_its_aovs_and_extends_them(cached):
    assert cached["what"] == ("rendered", "extended")
    first, extended = cached["first"], cached["extended"]
    for reference in (first, extended):
        assert set(AOV_CHANNELS) <= set(reference.channels)
        assert reference.render["aovs"] is True
    assert extended.render["spp"] == 2 * SPP
    assert {"depth", *TERMS} <= set(rendered_from(extended).aovs)
    surfaces = AerialReference(first).surfaces & AerialReference(extended).surfaces
    for name in ("transmittance", "inscatter", "surface"):
        ratio = (np.mean(np.asarray(extended.channels[f"stderr.{name}.G"])[surfaces])
                 / np.mean(np.asarray(first.channels[f"stderr.{name}.G"])[surfaces]))
        assert 0.5 < ratio < 0.9, name                # about 1/√2: twice the samples


def test_a_perfect_model_scores_the_composite_floor_which_is_within_noise_in_rgb(result):
    perfect = result.models["perfect"]
    assert perfect.aerial.transmittance_metrics["rrmse"] == 0.0
    assert perfect.aerial.inscatter_metrics["rrmse"] == 0.0
    assert perfect.aerial.final_covers == "surfaces only: the model has no sky"
    surfaces = result.aerial.surfaces
    assert np.all(np.isnan(perfect.image[~surfaces])) and np.all(np.isfinite(perfect.image[surfaces]))
    final, floor = perfect.metrics, result.composite_floor
    assert final["rrmse"] == pytest.approx(floor["rrmse"], rel=1e-12)
    assert final["rrmse"] < final["noise_floor_rrmse"]
    assert final["significant_rrmse"] is False and floor["significant_rrmse"] is False
    assert final["mask"] == "all" and set(final["by_mask"]) >= {"surfaces", "near", "mid", "far"}
    # What is left in rgb mode is the pixels whose footprint spans two depths (a panel's foot and the
    # ground behind it): on the pixels that see one panel wholly the composite is the radiance.
    whole = ladder_columns(CASE.case, result.directions, result.aerial.depth) >= 0
    radiance = result.reference.radiance[whole]
    error = perfect.image[whole] - radiance
    assert np.sqrt(np.sum(error ** 2) / np.sum(radiance ** 2)) < 1e-3 < final["rrmse"]


def made_up_reference(mode: str) -> tuple[Case, SimpleNamespace]:
    """An 8 × 4 terrain Case and a reference whose channels hold a made-up decomposition reduced the
    way a render's are: surface radiance s(λ) of a reddish surface, T(λ) and L(λ) of a bluish haze."""
    camera = {"projection": "perspective", "width": 8, "height": 4, "fov_deg": 20.0, "azimuth_deg": 0.0,
              "elevation_deg": 0.0}
    case = Case(load_atmosphere("earth-bruneton"), math.radians(20.0), 0.0, 2.0, camera, mode, "terrain")
    directions, _ = pixel_directions(camera)
    depth = np.where(directions[..., 2] < 0.0, 2e3 + 4e4 * np.arange(8) / 7, np.inf)
    surfaces = np.isfinite(depth)[..., None]
    blue = (case.wavelengths / 550.0) ** -4
    s = (0.05 + 0.3 * (case.wavelengths - 360.0) / 470.0) / math.pi * (0.8 + 0.2 * blue) * surfaces
    t = np.exp(-np.where(surfaces, depth[..., None], 0.0) * 1e-5 * blue)
    inscatter = 0.01 * blue * np.where(surfaces, 1.0 - t, 1.0)
    transmittance, inscatter_rgb = aerial_in_mode(case, t, inscatter)
    surface_rgb, radiance = mode_radiance(case, s), mode_radiance(case, s * t + inscatter)
    channels = {"depth.Z": depth, "stderr.depth.Z": np.where(surfaces[..., 0], 0.0, np.inf)}
    for name, image in (("surface", surface_rgb), ("transmittance", transmittance), ("inscatter", inscatter_rgb)):
        for k, c in enumerate("RGB"):
            channels[f"{name}.{c}"], channels[f"stderr.{name}.{c}"] = image[..., k], 1e-4 * np.abs(image[..., k])
    return case, SimpleNamespace(path="made-up.exr", radiance=radiance, stderr=1e-4 * radiance, channels=channels)


def test_the_composite_floor_is_zero_in_rgb_mode_and_not_in_spectral_mode():
    floors = {mode: aerial_case("made-up", *made_up_reference(mode)).composite_floor for mode in ("rgb", "spectral")}
    assert floors["rgb"]["rrmse"] < 1e-12                        # each channel's product is exact
    assert floors["spectral"]["rrmse"] > 1e-3                     # rgb(s·T) ≠ rgb(s)·rgb(E·T)/rgb(E)
    assert floors["spectral"]["significant_rrmse"] is True


def test_the_best_fit_fog_beats_the_fixed_fog(result):
    best, fixed = result.models["fog-best-fit"], result.models["fog-exp"]
    # fitted to the final image on the surfaces: a best case there, well below the fixed fog
    assert best.metrics["by_mask"]["surfaces"]["rrmse"] < 0.6 * fixed.metrics["by_mask"]["surfaces"]["rrmse"]
    assert best.aerial.inscatter_metrics["rrmse"] < fixed.aerial.inscatter_metrics["rrmse"]
    surfaces = result.aerial.surfaces
    grey = best.aerial.transmittance[surfaces]
    np.testing.assert_array_equal(grey[:, 0], grey[:, 2])         # a fog's one grey extinction
    assert not np.allclose(grey, fixed.aerial.transmittance[surfaces])
    assert best.aerial.final_covers == "surfaces and sky"


def test_a_model_without_aerial_perspective_is_not_covered(result):
    assert "no aerial perspective" in result.models["preetham-1999"].not_covered


def test_the_case_json_holds_the_composite_floor_and_each_models_terms(result):
    data = strict_json(json.dumps(result.to_json()))
    assert data["composite_floor"]["rrmse"] == pytest.approx(result.composite_floor["rrmse"])
    terms = data["models"]["fog-exp"]["aerial"]
    assert set(terms) == {"final_covers", "transmittance", "inscatter"}
    assert terms["transmittance"]["rrmse"] > 0 and terms["inscatter"]["rrmse"] > 0
    assert data["models"]["fog-exp"]["metrics"]["by_mask"]["surfaces"]["rrmse"] > 0
    assert set(data["models"]["preetham-1999"]) == {"not_covered"}


def test_ladder_columns_and_their_means_are_what_numpy_says(cached):
    case, reference = CASE.case, cached["extended"]
    buffers = AerialReference(reference)
    directions, _ = pixel_directions(case.camera)
    columns = ladder_columns(case, directions, buffers.depth)
    panels = ladder_panels(case)
    index = panel_index(panels, directions)
    (t, t_err), (inscatter, _) = buffers.transmittance, buffers.inscatter
    for k in range(len(LADDER_DISTANCES)):
        pixels = []
        for i, j in np.ndindex(index.shape):
            if index[i, j] >= 0 and index[i, j] // len(LADDER_ALBEDOS) == k:
                panel = panels[index[i, j]]
                along = panel.slant_range / (directions[i, j] @ panel.centre / panel.slant_range)
                if abs(buffers.depth[i, j] / along - 1.0) <= PANEL_DEPTH_TOLERANCE:
                    pixels.append((i, j))
        assert len(pixels) >= 4, k                                 # every column is seen in the quick camera
        assert sorted(map(tuple, np.argwhere(columns == k))) == sorted(pixels)
        np.testing.assert_allclose(column_means(columns, t)[k], np.mean([t[p] for p in pixels], axis=0), rtol=1e-12)
        np.testing.assert_allclose(column_stderr(columns, t_err)[k],
                                   np.sqrt(np.sum([t_err[p] ** 2 for p in pixels], axis=0)) / len(pixels), rtol=1e-12)
    # aerial perspective grows with distance
    assert np.all(np.diff(column_means(columns, t)[:, 2]) < 0)
    assert np.all(np.diff(column_means(columns, inscatter)[:, 2]) > 0)
    assert np.all(columns[~buffers.surfaces] == -1)


def test_the_suites_aerial_cases():
    standard = standard_suite()
    aerial = [c for c in standard if c.case.scene is not None]
    assert len(aerial) == 80 and len({c.case_id for c in standard}) == len(standard) == 485
    assert all(ID.fullmatch(c.case_id) for c in aerial), [c.case_id for c in aerial if not ID.fullmatch(c.case_id)]
    assert {c.case.scene for c in aerial} == {"distance-ladder", "terrain"}
    assert {c.case.observer_altitude for c in aerial if c.case.scene == "terrain"} == {2.0, 2e3, 10e3}
    assert all(c.case.camera["projection"] == "perspective" for c in aerial)
    sky_keys = {cache_key(c.case, "fast", -1, 0) for c in standard if c.case.scene is None}
    aerial_keys = {cache_key(c.case, "fast", -1, 0) for c in aerial}
    assert len(aerial_keys) == 80 and not aerial_keys & sky_keys
    # the same Case without its scene is another reference
    assert cache_key(dataclasses.replace(CASE.case, scene=None), "fast", -1, 0) != cache_key(CASE.case, "fast", -1, 0)
    quick = [c for c in quick_suite() if c.case.scene is not None]
    assert [c.case_id for c in quick] == ["aerial-distance-ladder_earth-bruneton_sun+15-behind_h2m_rgb"]
    assert (quick[0].case.camera["width"], quick[0].case.camera["height"]) == QUICK_AERIAL_SIZE


def test_run_suite_writes_the_aerial_scores_from_the_cache(cached, monkeypatch, forbid_renders):
    forbid_renders(monkeypatch)  # the reference is cached
    monkeypatch.setattr(runner_module, "write_report", lambda path, results, **report: path)
    models = [get_model(name) for name in ("fog-exp", "hoffman-preetham-2002")]
    results = run_suite([dataclasses.replace(CASE, spp=2 * SPP)], cached["out"], models)
    scores = strict_json((cached["out"] / "scores.json").read_text())
    assert scores["leaderboard"]["cases"] == 0 and scores["leaderboard"]["models"] == []
    board = scores["aerial_leaderboard"]
    assert board["cases"] == 1 and board["metrics"][0] == "final_rrmse"
    assert {entry["name"] for entry in board["models"]} == {"fog-exp", "hoffman-preetham-2002"}
    assert board["composite_floor"]["rrmse"] == pytest.approx(scores["cases"][0]["composite_floor"]["rrmse"])
    entry = next(e for e in board["models"] if e["name"] == "fog-exp")
    assert entry["mean"]["transmittance_rrmse"] == pytest.approx(
        scores["cases"][0]["models"]["fog-exp"]["aerial"]["transmittance"]["rrmse"])
    text = format_leaderboards(results)
    assert "aerial perspective" in text and "final_rrmse" in text and "composite floor" in text


def test_skyref_score_of_an_aerial_reference(cached, tmp_path, capsys):
    out = tmp_path / "scores.json"
    assert main(["score", "--reference", str(cached["extended"].path), "--model", "fog-exp", "--json", str(out)]) == 0
    scores = strict_json(out.read_text())
    assert "composite_floor" in scores and "aerial" in scores["models"]["fog-exp"]
    assert "aerial perspective" in capsys.readouterr().out


# --- the engine route: the exported G-buffer, an engine rendering from it, scored alone --------

def test_the_gbuffer_depth_is_the_references_where_a_pixel_sees_one_panel(cached):
    """At the pixel centres: equal to the reference's depth AOV (its mean over the pixel) on the panels,
    below it on the ground (distance is convex in the view angle there), infinite on the same sky."""
    g = gbuffer(CASE.case)
    depth, reference = g["depth.Z"], cached["extended"].channels["depth.Z"]
    panels = panel_index(ladder_panels(CASE.case), pixel_directions(CASE.case.camera)[0])
    whole = ladder_columns(CASE.case, pixel_directions(CASE.case.camera)[0], reference) >= 0
    assert whole.sum() > 100
    relative = np.abs(reference[whole] / depth[whole] - 1)
    assert np.median(relative) < 1e-4 and relative.max() < PANEL_DEPTH_TOLERANCE  # a few pixels touch a foot
    assert np.allclose(g["albedo.G"][whole], np.array(LADDER_ALBEDOS * len(LADDER_DISTANCES))[panels[whole]])
    assert (np.isinf(depth) == np.isinf(reference)).mean() > 0.9
    ground = np.isfinite(depth) & (panels < 0)
    assert ground.sum() > 100 and (reference[ground] >= depth[ground]).all()
    assert np.allclose(g["albedo.R"][ground], CASE.case.atmosphere.ground_albedo)
    normal = np.stack([g[f"normal.{c}"] for c in "XYZ"], axis=-1)
    direction = np.stack([g[f"direction.{c}"] for c in "XYZ"], axis=-1)
    assert np.allclose(np.linalg.norm(normal[np.isfinite(depth)], axis=-1), 1.0, atol=1e-6)
    assert (np.sum(normal * direction, axis=-1)[np.isfinite(depth)] < 0).all()  # facing the camera


def gbuffer_engine(case_json: dict, buffers: dict) -> np.ndarray:
    """'An engine' that renders an exported aerial Case from its JSON and G-buffer alone: Nishita's sky
    on the sky pixels; on the surfaces, Lambertian shading (the sun attenuated to the observer, sky light
    from Nishita's zenith radiance) seen through Nishita's aerial perspective."""
    case = Case.from_dict(case_json)
    nishita = get_model("nishita-1993")
    direction, normal = (np.stack([buffers[f"{name}.{c}"] for c in "XYZ"], axis=-1) for name in ("direction", "normal"))
    albedo, depth = np.stack([buffers[f"albedo.{c}"] for c in "RGB"], axis=-1), buffers["depth.Z"]
    image = np.zeros(direction.shape)
    sky, surface = ~np.isfinite(depth), np.isfinite(depth)
    image[sky] = nishita.sky_radiance(case, direction[sky])
    zenith = nishita.sky_radiance(case, np.array([[0.0, 0.0, 1.0]]))[0]
    lit = nishita.sun_transmittance(case) * np.clip(normal[surface] @ case.sun_direction, 0.0, None)[:, None]
    shaded = albedo[surface] / np.pi * (lit + np.pi * zenith * (1 + normal[surface][:, 2:3]) / 2)
    transmittance, inscatter = nishita.aerial_perspective(case, direction[surface], depth[surface])
    image[surface] = shaded * transmittance + inscatter
    return image


def test_an_engine_is_scored_alone_on_the_aerial_case_from_its_exported_gbuffer(cached, tmp_path, monkeypatch,
                                                                                   write_engine_exr, forbid_renders):
    """``--export-cases`` → the engine renders from the JSON and the G-buffer → ``skyref suite
    --no-builtin --model-images DIR --engine-name NAME``: the engine is the only model, covered, close
    on the surfaces; the same image mirrored (a G-buffer read the wrong way round) scores far worse."""
    quick = dataclasses.replace(CASE, spp=2 * SPP)
    forbid_renders(monkeypatch)  # the reference is cached
    monkeypatch.setattr(runner_module, "write_report", lambda path, results, **report: path)
    monkeypatch.setattr(suite_module, "quick_suite", lambda: [quick])
    assert main(["suite", "--quick", "--export-cases", str(tmp_path / "cases")]) == 0
    case_json = json.loads((tmp_path / "cases" / f"{CASE.case_id}.json").read_text())
    buffers, _ = read_exr(tmp_path / "cases" / f"{CASE.case_id}.gbuffer.exr", "G-buffer")
    image = gbuffer_engine(case_json, buffers)
    surfaces = {}
    for name, engine_image in (("good", image), ("mirrored", image[:, ::-1])):
        (tmp_path / name).mkdir()
        write_engine_exr(tmp_path / name / f"{CASE.case_id}.exr", engine_image)
        assert main(["suite", "--quick", "--quiet", "--out", str(cached["out"]), "--no-builtin",
                     "--model-images", str(tmp_path / name), "--engine-name", "my-engine"]) == 0
        scores = strict_json((cached["out"] / "scores.json").read_text())
        assert list(scores["cases"][0]["models"]) == ["my-engine"]
        surfaces[name] = scores["cases"][0]["models"]["my-engine"]["metrics"]["by_mask"]["surfaces"]["rrmse"]
    assert surfaces["good"] < 0.3 and surfaces["mirrored"] > 3 * surfaces["good"]
