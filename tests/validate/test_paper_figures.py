"""Hillaire 2020's published RMSE of Bruneton's model: our equivalent from synthetic Case results with
known errors, the agreement rules, the suite's matching Cases and the report's section."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from skyref.atmosphere.presets import load_atmosphere
from skyref.scenes.case import Case
from skyref.scenes.suite import quick_suite, standard_suite
from skyref.validate.evaluate import scored_pixels
from skyref.validate.paper_figures import (PAPER_RMSE, channel_status, hillaire_2020_comparison, matches_paper,
                                           paper_atmosphere, verdict)
from skyref.validate.report import PAPER_SECTION_TITLE, report_html
from skyref.validate.results import CaseResult, ModelResult

CAMERA = {"projection": "latlong", "width": 16, "height": 8}
SKY = np.array([0.01, 0.02, 0.04])        # reference radiance per channel, sr⁻¹
STDERR = np.array([1e-4, 2e-4, 5e-4])     # its standard error per channel
ERROR = np.array([1.5e-3, 2.0e-3, 7.0e-3])


def paper_case(sun_deg: float = 40.0, **changes) -> Case:
    return Case(changes.pop("atmosphere", paper_atmosphere()), math.radians(sun_deg), camera=dict(CAMERA), **changes)


def result_with(case: Case, errors: dict[str, np.ndarray | None], seed: int = 1) -> CaseResult:
    """A flat reference and, per model, the reference ± ``error`` (a random sign per pixel and channel,
    so the RMSE is |error| and the mean error is not), NaN off the sky; None: not covered."""
    directions, valid = scored_pixels(case.camera)
    shape = directions.shape
    reference = SimpleNamespace(path="ref.exr", radiance=np.broadcast_to(SKY, shape).copy(),
                                stderr=np.broadcast_to(STDERR, shape).copy(), channels={}, metadata={})
    result = CaseResult(f"case-{seed}", case, reference, directions, valid)
    signs = np.random.default_rng(seed).choice([-1.0, 1.0], size=shape)
    for name, error in errors.items():
        if error is None:
            result.models[name] = ModelResult(name, None, not_covered="not here")
        else:
            image = np.where(valid[..., None], reference.radiance + signs * error, np.nan)
            result.models[name] = ModelResult(name, image, {"rrmse": 0.1})
    return result


def test_known_errors_give_the_known_rmse_noise_and_noise_corrected_rmse():
    comparison = hillaire_2020_comparison([result_with(paper_case(), {"bruneton-2017": ERROR, "other": 2 * ERROR})])
    assert comparison["paper"] == list(PAPER_RMSE)
    (case,) = comparison["cases"]
    assert case["sun_elevation_deg"] == pytest.approx(40.0)
    np.testing.assert_allclose(case["noise"], STDERR, rtol=1e-12)
    np.testing.assert_allclose(case["models"]["bruneton-2017"]["rmse"], ERROR, rtol=1e-12)
    np.testing.assert_allclose(case["models"]["bruneton-2017"]["corrected"], np.sqrt(ERROR**2 - STDERR**2), rtol=1e-12)
    assert set(comparison["models"]) == {"bruneton-2017"}         # only the paper's two models; hillaire absent
    summary = comparison["models"]["bruneton-2017"]
    assert summary["cases"] == 1 and summary["status"] == ["agrees"] * 3 and summary["verdict"] == "agrees"


def test_the_mean_runs_over_the_cases_each_model_covers():
    results = [result_with(paper_case(20.0), {"bruneton-2017": ERROR, "hillaire-2020": None}, seed=1),
               result_with(paper_case(70.0), {"bruneton-2017": 3 * ERROR, "hillaire-2020": 10 * ERROR}, seed=2)]
    models = hillaire_2020_comparison(results)["models"]
    assert models["bruneton-2017"]["cases"] == 2
    np.testing.assert_allclose(models["bruneton-2017"]["rmse"], 2 * ERROR, rtol=1e-12)
    np.testing.assert_allclose(models["bruneton-2017"]["noise"], STDERR, rtol=1e-12)
    assert models["hillaire-2020"]["cases"] == 1
    assert models["hillaire-2020"]["status"] == ["higher"] * 3 and models["hillaire-2020"]["verdict"] == "differs"


@pytest.mark.parametrize("case", [
    paper_case(atmosphere=load_atmosphere("earth-bruneton")),               # the preset's albedo 0.1
    paper_case(atmosphere=load_atmosphere("earth-preetham").with_albedo(0.0)),
    paper_case(mode="spectral"),
    paper_case(5.0),                                                        # not daytime
    paper_case(observer_altitude=10e3),                                     # not a ground view
    paper_case(polarized=True),                                             # his path tracer is scalar
])
def test_other_setups_do_not_match(case):
    assert not matches_paper(case)
    assert hillaire_2020_comparison([result_with(case, {"bruneton-2017": ERROR})]) is None


def test_channel_status_and_verdict():
    paper = 2e-3
    assert channel_status(4.1e-3, 0.0, paper) == "higher"
    assert channel_status(4.1e-3, 5e-3, paper) == "higher"       # a resolved excess, whatever the noise
    assert channel_status(1.0e-3, 0.9e-3, paper) == "agrees"
    assert channel_status(3.9e-3, 1.0e-3, paper) == "unresolved"  # noise at the band's lower edge
    assert channel_status(0.9e-3, 0.1e-3, paper) == "lower"
    assert channel_status(0.0, 2e-3, paper) == "unresolved"
    assert verdict(["agrees"] * 3) == "agrees"
    assert verdict(["agrees", "unresolved", "agrees"]) == "unresolved"
    assert verdict(["unresolved", "lower", "agrees"]) == "differs"


def test_the_suites_hold_distinct_black_ground_daytime_cases():
    quick = [c for c in quick_suite() if matches_paper(c.case)]
    assert [c.case_id for c in quick] == ["earth-bruneton-albedo0_sun+40_h2m_latlong_rgb"]
    standard = standard_suite()
    matching = [c for c in standard if matches_paper(c.case)]
    assert [round(math.degrees(c.case.sun_elevation)) for c in matching] == [10, 20, 40, 70, 90]
    assert len({c.case_id for c in standard}) == len(standard) == 485


def test_the_report_has_the_section_only_with_matching_cases():
    errors = {"bruneton-2017": ERROR, "hillaire-2020": 0.5 * ERROR}
    with_section = report_html([result_with(paper_case(), errors)])
    assert PAPER_SECTION_TITLE.replace("'", "&#x27;") in with_section
    assert "1.40, 2.30, 6.10" in with_section and "1.50, 2.00, 7.00" in with_section   # paper's, ours (×10⁻³)
    without = report_html([result_with(paper_case(atmosphere=load_atmosphere("earth-bruneton")), errors)])
    assert "paper-hillaire-2020" not in without


def test_the_paper_atmosphere_is_earth_bruneton_over_a_black_ground():
    atmosphere = paper_atmosphere()
    assert atmosphere.ground_albedo == 0.0
    assert atmosphere.constituents == load_atmosphere("earth-bruneton").constituents
