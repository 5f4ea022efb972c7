"""Pass planning (scenes/render.py) against the sampler Mitsuba actually runs, and the pass seeds."""

import math

import mitsuba as mi
import pytest

from skyref.atmosphere import load_atmosphere
from skyref.errors import InputError
from skyref.plugins import use_mode
from skyref.scenes.case import Case
from skyref.scenes.render import (MIN_PASSES, PASS_LIMIT, SEED_LIMIT, check_seed, pass_plan, pass_seed,
                                  pass_size, render_case, sampler_count)
from skyref.scenes.sky import SAMPLER


def test_sampler_count_is_what_mitsuba_uses():
    use_mode("rgb")
    sampler = mi.load_dict({"type": SAMPLER, "sample_count": 4})
    for n in range(1, 300):
        sampler.set_sample_count(n)
        assert sampler.sample_count() == sampler_count(n), n


@pytest.mark.parametrize("spp, pass_spp, plan", [(256, 64, [64] * 4), (100, 64, [25] * 4), (1000, 64, [64] * 16),
                                                 (8, 2, [2] * 4), (96, 16, [16] * 6), (4, 64, [1] * 4),
                                                 (70, 61, [16] * 5)])
def test_passes_are_equal_sampler_sizes_covering_the_request(spp, pass_spp, plan):
    assert pass_plan(spp, pass_spp) == plan
    assert all(sampler_count(n) == n for n in plan)


def test_pass_size_is_the_largest_count_the_sampler_keeps():
    assert pass_size(64) == 64 and pass_size(61) == 56 and pass_size(1) == 1
    assert all(sampler_count(pass_size(n)) == pass_size(n) <= n for n in range(1, 500))


def test_too_few_samples_are_refused():
    with pytest.raises(InputError):
        pass_plan(MIN_PASSES - 1)


def test_pass_seeds_keep_their_formula():
    """seed·2¹⁶ + pass: existing references and caches depend on it bitwise."""
    assert pass_seed(0, 0) == 0 and pass_seed(3, 5) == 3 * 65536 + 5
    assert pass_seed(SEED_LIMIT - 1, PASS_LIMIT - 1) == 2 ** 32 - 1  # the largest of the range, no wrap


@pytest.mark.parametrize("seed", [SEED_LIMIT, -1, 2 ** 63, 1.0, True, "3"])
def test_a_seed_outside_the_range_is_refused(seed):
    with pytest.raises(InputError, match=r"seed = .*: must be an integer in \[0, 65535\]"):
        pass_seed(seed, 0)
    with pytest.raises(InputError, match=r"^--seed = "):
        check_seed(seed, "--seed")


def test_more_passes_than_the_seeds_allow_are_refused():
    with pytest.raises(InputError, match="65536 passes"):
        pass_seed(0, PASS_LIMIT)
    assert len(pass_plan(PASS_LIMIT * 64, 64)) == PASS_LIMIT
    with pytest.raises(InputError, match=r"^spp = .*needs 65537 passes"):
        pass_plan(PASS_LIMIT * 64 + 1, 64)
    with pytest.raises(InputError, match="passes"):
        pass_plan(10 ** 18)  # refused before a list of 10¹⁶ passes is made


def test_render_case_checks_the_seed_before_any_work(monkeypatch):
    import skyref.scenes.sky as sky

    monkeypatch.setattr(sky, "sky_scene", lambda *args: pytest.fail("a scene was built"))
    case = Case(load_atmosphere("earth-bruneton"), math.radians(10.0), camera={"projection": "latlong", "width": 4,
                                                                               "height": 2})
    for seed in (SEED_LIMIT, -1):
        with pytest.raises(InputError, match="seed"):
            render_case(case, 4, seed=seed)
    with pytest.raises(InputError, match="passes"):  # a continuation past the last pass seed
        render_case(case, 4, seed=0, first_pass=PASS_LIMIT - 3)


def test_the_largest_seed_renders():
    case = Case(load_atmosphere("earth-bruneton"), math.radians(10.0), camera={"projection": "latlong", "width": 4,
                                                                               "height": 2})
    rendered = render_case(case, 4, seed=SEED_LIMIT - 1, max_depth=2)
    assert rendered.radiance.shape == (2, 4, 3) and rendered.record["seed"] == SEED_LIMIT - 1


def test_aovs_are_cleared_off_the_fisheye_circle_as_the_radiance_is():
    """Pixels off the sky mask get rays of weight zero, which Mitsuba applies to R, G, B only: every AOV (the
    Stokes components of a polarised render included) is 0 there and depth +inf; on the mask the orders still
    add up to R, G, B."""
    import numpy as np

    from skyref.scenes.projection import pixel_directions

    camera = {"projection": "fisheye", "width": 8, "height": 8}
    case = Case(load_atmosphere("earth-bruneton"), math.radians(20.0), camera=camera, polarized=True)
    rendered = render_case(case, 16, seed=1, aovs=True)
    sky = pixel_directions(camera)[1]
    assert not sky.all() and sky.any()
    assert np.all(rendered.radiance[~sky] == 0)
    for name, (mean, stderr) in rendered.aovs.items():
        off = np.inf if name == "depth" else 0.0   # depth: +inf and its stderr +inf, as in the sky's pixels
        assert np.all(mean[~sky] == off) and np.all(stderr[~sky] == off), name
    orders = sum(rendered.aovs[f"order{k}"][0] for k in (1, 2, 3))
    np.testing.assert_allclose(orders[sky], rendered.radiance[sky], rtol=1e-5, atol=1e-9)
    assert np.any(rendered.aovs["S1"][0][sky] != 0)
