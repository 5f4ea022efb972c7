"""The metric registry (``metrics.REGISTRY``): the derived metric lists are today's, and a made-up
metric added as one entry (monkeypatched in, no other code changed) reaches ``score``'s output with
its noise floor and significance, the leaderboards, regression verdicts and the report's tables."""

import copy
import math
from html import escape
from types import SimpleNamespace

import numpy as np
import pytest

from skyref.atmosphere.presets import load_atmosphere
from skyref.scenes.case import Case
from skyref.scenes.projection import pixel_directions
from skyref.validate import leaderboard as leaderboard_module
from skyref.validate import metrics, regression
from skyref.validate.evaluate import case_result
from skyref.validate.leaderboard import aerial_main_metrics, format_leaderboard, leaderboard, main_metrics
from skyref.validate.regression import regressions
from skyref.validate.report import report_html

CAMERA = {"projection": "latlong", "width": 32, "height": 16}
SLOPE = 0.3
"""The model is the reference × (1 + SLOPE·z²), z the view direction's height: Y_m / Y_r − 1 = SLOPE·z²."""


def _lit(images: metrics.Images, mask: np.ndarray) -> np.ndarray:
    lit = mask & images.lit
    if not lit.any():
        raise metrics.Undefined("no lit pixel")
    return lit


def max_rel_err(images: metrics.Images, mask: np.ndarray) -> float:
    lit = _lit(images, mask)
    return float(np.max(np.abs(images.y_m[lit] - images.y_r[lit]) / images.y_r[lit]))


def max_rel_err_floor(images: metrics.Images, mask: np.ndarray) -> float:
    lit = _lit(images, mask)
    return float(np.max(images.sigma_y[lit] / images.y_r[lit]))


MAX_REL_ERR = metrics.Metric("max_rel_err", "largest |Y_m−Y_r| / Y_r over the lit pixels (fraction)",
                             max_rel_err, max_rel_err_floor, metrics.FACTOR_RULE,
                             leaderboard=True, regression=True, aerial=("final",))


class Scaled:
    name = "scaled"
    description = "the reference brightened toward the zenith"
    capabilities = frozenset({"sky"})

    def __init__(self, sky):
        self.sky = sky

    def sky_radiance(self, case, directions):
        return self.sky(directions) * (1.0 + SLOPE * directions[:, 2:3] ** 2)


def scored(tmp_path):
    """One sky Case (latlong, 32 × 16) with a made-up reference (stderr 1 %), the ``Scaled`` model scored."""
    case = Case(load_atmosphere("earth-bruneton"), sun_elevation=math.radians(30.0), camera=dict(CAMERA))

    def sky(directions):
        brightness = 0.05 + 0.02 * np.clip(directions @ case.sun_direction, 0.0, None)
        return brightness[..., None] * np.array([0.3, 0.6, 1.0])

    directions, _ = pixel_directions(case.camera)
    radiance = np.where(directions[..., 2:3] < 0.0, 0.01, sky(directions))
    reference = SimpleNamespace(path=tmp_path / "c.exr", radiance=radiance, stderr=0.01 * radiance, channels={},
                                metadata={"case": case.to_dict(), "render": {"spp": 64}})
    return case_result("c", case, reference, [Scaled(sky)])


def test_the_derived_lists_are_todays():
    assert metrics.METRICS == ("rrmse", "mean_rel_err", "p95_rel_err", "luminance_err", "delta_uv_mean",
                               "delta_e2000_mean", "flip_mean")
    assert leaderboard_module.MAIN_METRICS == regression.METRICS == main_metrics() == (
        "rrmse", "mean_rel_err", "p95_rel_err", "delta_e2000_mean", "flip_mean")
    assert leaderboard_module.AERIAL_METRICS == aerial_main_metrics() == (
        "final_rrmse", "final_mean_rel_err", "transmittance_rrmse", "inscatter_rrmse", "inscatter_mean_rel_err")
    assert all(metric.description for metric in metrics.REGISTRY)
    assert [m.name for m in metrics.REGISTRY if m.worse == "magnitude"] == ["luminance_err"]


def test_an_entry_is_checked():
    with pytest.raises(ValueError, match="worse"):
        metrics.Metric("x", "x", MAX_REL_ERR.value, MAX_REL_ERR.floor, metrics.FACTOR_RULE, worse="smaller")
    with pytest.raises(ValueError, match="aerial"):
        metrics.Metric("x", "x", MAX_REL_ERR.value, MAX_REL_ERR.floor, metrics.FACTOR_RULE, aerial=("sky",))


def test_a_new_metric_is_one_registry_entry(tmp_path, monkeypatch):
    before = scored(tmp_path)
    monkeypatch.setattr(metrics, "REGISTRY", metrics.REGISTRY + (MAX_REL_ERR,))
    result = scored(tmp_path)
    new = result.models["scaled"].metrics
    old = before.models["scaled"].metrics

    # score: the value, its noise floor and significance, on every mask; nothing else moved
    sky = result.valid & (result.directions[..., 2] >= 0.0)
    assert new["max_rel_err"] == pytest.approx(SLOPE * np.max(result.directions[sky, 2] ** 2), rel=1e-9)
    assert new["max_rel_err"] > new["mean_rel_err"]
    assert new["noise_floor_max_rel_err"] == pytest.approx(0.01, rel=1e-9)   # σ_Y / Y_r with stderr = 1 %
    assert new["significant_max_rel_err"] is True
    assert all("max_rel_err" in block and "noise_floor_max_rel_err" in block for block in new["by_mask"].values())
    added = {"max_rel_err", "noise_floor_max_rel_err", "significant_max_rel_err"}
    assert {k: v for k, v in new.items() if k not in added | {"by_mask"}} == {k: v for k, v in old.items()
                                                                            if k != "by_mask"}

    # the leaderboards: a column with its mean and noise floor
    board = leaderboard([result])
    assert board["metrics"] == [*leaderboard_module.MAIN_METRICS, "max_rel_err"]
    (entry,) = board["models"]
    assert entry["mean"]["max_rel_err"] == new["max_rel_err"]
    assert entry["noise_floor"]["max_rel_err"] == new["noise_floor_max_rel_err"]
    assert entry["significant"]["max_rel_err"] is True
    assert "max_rel_err (noise)" in format_leaderboard(board).splitlines()[0]
    assert aerial_main_metrics()[:3] == ("final_rrmse", "final_mean_rel_err", "final_max_rel_err")

    # regression: a worse max_rel_err is flagged, and only with the entry registered
    baseline = {"id": "c", "models": {"scaled": {"metrics": new}}}
    worse = copy.deepcopy(baseline)
    worse["models"]["scaled"]["metrics"]["max_rel_err"] *= 2.0
    assert [r.metric for r in regressions(worse, baseline)] == ["max_rel_err"]

    # the report: a column of the leaderboard and of the Case's metrics table, its description the head's title
    html = report_html([result])
    head = f'<th title="{escape(MAX_REL_ERR.description)}">max_rel_err</th>'
    section = html.split('<section id="leaderboard">')[1].split("</section>")[0]
    assert head in section
    assert html.count(head) == 2

    monkeypatch.undo()
    assert regressions(worse, baseline) == []
