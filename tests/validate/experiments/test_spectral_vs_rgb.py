"""spectral-vs-rgb: a Case against itself scores exactly 0, three wavelengths do not; the grey
control is grey. One tiny Case (earth-bruneton, sun 5°, 32×16, 256 spp) in both modes."""

import dataclasses

import numpy as np
import pytest

from skyref.atmosphere.presets import load_atmosphere
from skyref.validate.experiments import sky, spectral_vs_rgb

WAVELENGTHS = np.array([400.0, 550.0, 700.0])


@pytest.fixture(scope="module")
def renders(tmp_path_factory):
    cache = sky.reference_cache(tmp_path_factory.mktemp("modes"))
    rgb_case = sky.sky_case(load_atmosphere("earth-bruneton"), 5.0, 32)
    spectral_case = dataclasses.replace(rgb_case, mode="spectral")
    return (sky.reference(cache, rgb_case, 256, "rgb", print),
            sky.reference(cache, spectral_case, 256, "spectral", print), spectral_case)


def test_a_case_against_itself_is_exactly_zero(renders):
    _, spectral, case = renders
    same = spectral_vs_rgb.comparison(spectral.radiance, np.zeros_like(spectral.stderr), spectral, case)
    assert same["rrmse"] == 0.0 and same["luminance_err"] == 0.0 and same["delta_uv_mean"] == 0.0
    assert same["luminance_ratio"] == 0.0


def test_three_wavelengths_differ_significantly_at_a_low_sun(renders):
    rgb, spectral, case = renders
    found = spectral_vs_rgb.comparison(spectral_vs_rgb.rgb_as_rec709(rgb.radiance),
                                       spectral_vs_rgb.rgb_as_rec709(rgb.stderr), spectral, case)
    assert found["rrmse"] > 2 * found["noise_floor_rrmse"] > 0
    assert found["significant_rrmse"] is True


def test_rgb_as_rec709_is_the_sun_colour_for_unit_radiance():
    from skyref.scenes.render import sun_rec709

    np.testing.assert_allclose(spectral_vs_rgb.rgb_as_rec709(np.ones((1, 1, 3)))[0, 0], sun_rec709())


def test_the_grey_control_has_no_colour_but_the_same_optical_depth_at_550_nm():
    earth = load_atmosphere("earth-bruneton")
    grey = spectral_vs_rgb.grey_atmosphere(earth)
    for original, flat in zip(earth.constituents, grey.constituents):
        for name in ("scattering", "absorption"):
            values = getattr(flat, name)(WAVELENGTHS)
            assert np.all(values == values[1])
            assert values[1] == pytest.approx(getattr(original, name)(WAVELENGTHS)[1], rel=1e-12)
    assert grey.name == "earth-bruneton-grey"
