"""The hard-sky integrator cross-check: the three skies' normal scores pooled into one χ², and a real
quick render (haze, twilight, Mars; rendered once for the module) that passes, while the same
renders with the fast images 5 % high fail (quick cannot buy a 3 % bias: ``hard_skies``'s docstring)."""

import numpy as np
import pytest

from skyref.validate.checks import hard_skies
from skyref.validate.checks.integrators import PASSES, chi_square_limit


def noisy_sky(rng, truth: np.ndarray, sigma: float):
    """(fast, fast stderr, stock, stock stderr) of PASSES normal passes per pixel (channels share them)."""
    images = []
    for _ in range(2):
        passes = truth + sigma * rng.normal(size=(PASSES, *truth.shape[:2], 1))
        images += [passes.mean(0), passes.std(0, ddof=1) / np.sqrt(PASSES)]
    return tuple(images)


def test_the_skies_are_pooled_into_one_chi_square():
    """dof = the compared pixels of every sky; per-sky details; a bias in one sky alone shows."""
    rng = np.random.default_rng(5)
    images = {sky: noisy_sky(rng, np.full((2 * h, 2 * h, 3), 0.05), 0.004)
              for sky, h in zip(hard_skies.SKIES, (4, 8, 16))}
    good = hard_skies.result(images, {"fast_spp": 1})
    assert good.name == "integrators-chi2-hard" and good.passed and good.details["fast_spp"] == 1
    assert good.details["dof"] == 4 * 8 + 8 * 16 + 16 * 32 and good.tolerance == chi_square_limit(good.details["dof"])
    assert [good.details["skies"][s]["pixels"] for s in hard_skies.SKIES] == [32, 128, 512]
    assert set(good.details["skies"]["haze"]) == {"pixels", "chi2_per_dof", "max_abs_z", "mean_z",
                                                  "max_relative_stderr"}
    fast, fast_err, stock, stock_err = images["mars"]
    assert not hard_skies.result({**images, "mars": (1.05 * fast, fast_err, stock, stock_err)}, {}).passed


@pytest.fixture(scope="module")
def quick_renders():
    """The quick variant's renders of every sky, once for the module (kernels compile once)."""
    return hard_skies.render_skies("quick")


def test_the_quick_render_passes(quick_renders):
    width, height, _, _ = hard_skies.VARIANTS["quick"]
    good = hard_skies.result(quick_renders, {})
    print({"chi2/dof": good.figure, "limit": good.tolerance, **good.details})
    assert good.passed, good.details
    assert good.details["dof"] == len(hard_skies.SKIES) * width * height // 2, good.details


def test_a_5_percent_bias_of_the_fast_images_fails(quick_renders):
    """Noncentrality ~84 over 48 values at quick's noise: detected with probability 0.99 for any seed."""
    biased = hard_skies.result(quick_renders, {}, bias=1.05)
    print({"chi2/dof": biased.figure, "limit": biased.tolerance, "p": biased.details["p_value"]})
    assert not biased.passed, biased.details
