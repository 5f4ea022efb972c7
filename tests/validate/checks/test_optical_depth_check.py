"""The optical-depth check: its own quad reference against closed forms and skyref's geometry."""

import math

import pytest

from skyref.atmosphere import load_atmosphere
from skyref.atmosphere.density import ExponentialDensity
from skyref.atmosphere.planet import atmosphere_segment
from skyref.validate.checks.optical_depth import check, inside, quad_column, rays

EARTH = load_atmosphere("earth-bruneton")


def test_quad_column_matches_the_vertical_closed_form():
    """∫ e^{−h/H} dh from h0 to the top = H (e^{−h0/H} − e^{−top/H}), and the same column downward."""
    H, top, R = 1200.0, EARTH.thickness, EARTH.ground_radius
    for h0 in (0.0, 500.0, 20e3):
        expected = H * (math.exp(-h0 / H) - math.exp(-top / H))
        assert quad_column(ExponentialDensity(H), h0, 1.0, 0.0, top - h0, R) == pytest.approx(expected, rel=1e-10)
    assert quad_column(ExponentialDensity(H), top, -1.0, 0.0, top, R) == pytest.approx(H * -math.expm1(-top / H),
                                                                                      rel=1e-10)


@pytest.mark.parametrize("name", ["earth-bruneton", "mars"])
def test_the_rays_segments_agree_with_skyrefs_geometry(name):
    """``inside`` (the check's own crossings) against ``planet.atmosphere_segment``, on every ray."""
    atmosphere = load_atmosphere(name)
    families = rays(atmosphere, 20)
    assert len(families["grazing"]) == 18 and len(families["space"]) == 7
    for family in families.values():
        for h0, mu, _ in family:
            enter, leave = (float(x)
                            for x in atmosphere_segment(h0, mu, atmosphere.ground_radius, atmosphere.top_radius))
            segment = inside(atmosphere, h0, mu)
            if segment is None:
                assert not math.isfinite(enter)
            else:
                assert segment == pytest.approx((enter, leave), rel=1e-12, abs=1e-6)


def test_the_space_family_hits_the_ground_crosses_the_limb_and_misses():
    space = rays(EARTH, 1)["space"]
    segments = [inside(EARTH, h0, mu) for h0, mu, _ in space]
    assert segments[-1] is None and all(s is not None for s in segments[:-1])
    assert any(s[1] < 1e6 for s in segments[:-1])                     # ends on the ground


def test_the_quick_check_passes():
    result = check("quick")
    assert result.passed and result.figure < 1e-9, result.details
    assert len(result.details) == 9
