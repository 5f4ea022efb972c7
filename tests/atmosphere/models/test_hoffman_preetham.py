"""Hoffman & Preetham 2002: a hand-computed pixel, limits, symmetry, modes and bad input."""

import math

import numpy as np
import pytest

from skyref.validate.registry import get_model
from skyref.atmosphere.models.base import AERIAL, SKY, NotCovered
from skyref.atmosphere.models.hoffman_preetham import MODEL, HoffmanPreetham
from skyref.atmosphere.optical_depth import sun_transmittance, view_distance
from skyref.atmosphere.presets import load_atmosphere
from skyref.scenes.case import Case
from skyref.errors import InputError

BRUNETON = load_atmosphere("earth-bruneton")
RGB = np.array([680.0, 550.0, 440.0])


def direction(elevation_deg: float, azimuth_deg: float) -> np.ndarray:
    e, a = math.radians(elevation_deg), math.radians(azimuth_deg)
    return np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])


def directions(elevations_deg, azimuths_deg) -> np.ndarray:
    e, a = np.meshgrid(np.radians(elevations_deg), np.radians(azimuths_deg), indexing="ij")
    return np.stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)], axis=-1)


def test_registry_and_interface():
    assert get_model("hoffman-preetham-2002") is MODEL
    assert MODEL.name == "hoffman-preetham-2002"
    assert MODEL.capabilities == frozenset({SKY, AERIAL})
    assert "Hoffman" in MODEL.description and "2002" in MODEL.description


def test_hand_computed_aerial_pixel():
    """earth-bruneton at the observer (h = 2 m), sun at 30° elevation, azimuth 0; view at 10°
    elevation, azimuth 40°; a surface 10 km away."""
    case = Case(BRUNETON, math.radians(30.0), 0.0, observer_altitude=2.0)
    view = direction(10.0, 40.0)
    s = 10e3
    # μ = sun·view = cos30 cos10 cos(40° − 0°) + sin30 sin10
    mu = math.cos(math.radians(30)) * math.cos(math.radians(10)) * math.cos(math.radians(40)) \
        + math.sin(math.radians(30)) * math.sin(math.radians(10))
    # Preset numbers at h = 2 m: Rayleigh 33.1e-6·(440/λ)⁴ m⁻¹ with exp(−2/8000);
    # aerosol scattering 3.996e-6 and absorption 0.444e-6 m⁻¹ with exp(−2/1200); ozone 0 below 10 km.
    beta_r = 33.1e-6 * (440.0 / RGB) ** 4 * math.exp(-2.0 / 8000.0)
    beta_m = 3.996e-6 * math.exp(-2.0 / 1200.0)
    beta_ab = 0.444e-6 * math.exp(-2.0 / 1200.0)
    beta_ex = beta_r + beta_m + beta_ab
    # Φ_R = 3/(16π)(1+μ²) (depolarisation 0 in this preset); Φ_HG = (1−g²)/(4π(1+g²−2gμ)^1.5), g = 0.8
    phi_r = 3.0 / (16.0 * math.pi) * (1.0 + mu * mu)
    phi_m = (1.0 - 0.64) / (4.0 * math.pi * (1.0 + 0.64 - 1.6 * mu) ** 1.5)
    # E_sun: the real transmittance of sunlight to the observer (the model's input), unit TOA irradiance.
    e_sun = sun_transmittance(BRUNETON, RGB, 2.0, math.sin(math.radians(30)))
    f_ex = np.exp(-beta_ex * s)
    l_in = (beta_r * phi_r + beta_m * phi_m) / beta_ex * e_sun * (1.0 - f_ex)

    transmittance, inscatter = MODEL.aerial_perspective(case, view, s)
    np.testing.assert_allclose(transmittance, f_ex, rtol=1e-10, atol=0)
    np.testing.assert_allclose(inscatter, l_in, rtol=1e-10, atol=0)
    # sanity of the numbers themselves: green extinction ≈ 1.8e-5 m⁻¹ gives F_ex ≈ 0.835 at 10 km
    assert 0.83 < transmittance[1] < 0.84


def test_sky_is_aerial_perspective_of_black_at_the_sky_distance():
    case = Case(BRUNETON, math.radians(20.0), 0.3)
    views = directions([-5.0, 0.5, 10.0, 60.0, 90.0], [0.0, 100.0, 250.0])
    d = view_distance(BRUNETON, case.observer_altitude, views[..., 2])
    np.testing.assert_allclose(MODEL.sky_radiance(case, views), MODEL.aerial_perspective(case, views, d)[1],
                               rtol=1e-13)
    capped = HoffmanPreetham(sky_distance_cap=8000.0)
    np.testing.assert_allclose(capped.sky_radiance(case, views),
                               MODEL.aerial_perspective(case, views, np.minimum(d, 8000.0))[1], rtol=1e-13)
    # the 8 km cap makes the zenith darker than the 60 km column
    assert np.all(capped.sky_radiance(case, views[4, 0]) < MODEL.sky_radiance(case, views[4, 0]))


@pytest.mark.parametrize("mode", ["rgb", "spectral"])
def test_zero_density_is_black_and_transparent(mode, black_without_air):
    views = directions([-20.0, 0.0, 5.0, 45.0, 90.0], [0.0, 90.0, 200.0])
    black_without_air(MODEL, BRUNETON, views, suns=((40.0, 2.0, None),), albedo=0.1, modes=(mode,),
                      distances=(np.full(views.shape[:-1], 3e4), np.inf))


def test_infinitely_far_surface_reaches_the_asymptote():
    case = Case(BRUNETON, math.radians(25.0), 1.0)
    views = directions([-30.0, 2.0, 30.0, 80.0], [0.0, 57.0, 180.0])
    transmittance, inscatter = MODEL.aerial_perspective(case, views, 1e9)
    coefficients = MODEL.coefficients(case)
    mu = views @ case.sun_direction
    asymptote = coefficients.angular_scattering(mu) / coefficients.extinction * \
        sun_transmittance(BRUNETON, case.wavelengths, case.observer_altitude, math.sin(case.sun_elevation))
    np.testing.assert_array_equal(transmittance, 0.0)
    np.testing.assert_allclose(inscatter, asymptote, rtol=1e-13)
    # and a nearby surface sees much less than that
    assert np.all(MODEL.aerial_perspective(case, views, 100.0)[1] < 0.01 * asymptote)


def test_symmetric_about_the_sun_azimuth():
    sun_azimuth = 0.7
    case = Case(BRUNETON, math.radians(15.0), sun_azimuth)
    offsets = np.array([3.0, 20.0, 75.0, 140.0])
    elevations = [-3.0, 1.0, 15.0, 40.0, 85.0]
    left = directions(elevations, math.degrees(sun_azimuth) - offsets)
    right = directions(elevations, math.degrees(sun_azimuth) + offsets)
    np.testing.assert_allclose(MODEL.sky_radiance(case, left), MODEL.sky_radiance(case, right), rtol=1e-12)
    np.testing.assert_allclose(MODEL.aerial_perspective(case, left, 5e3)[1],
                               MODEL.aerial_perspective(case, right, 5e3)[1], rtol=1e-12)


def test_brighter_toward_the_sun():
    """Forward Mie (g = 0.8 > 0): looking 5° from the sun beats looking away at the same elevation."""
    case = Case(BRUNETON, math.radians(10.0), 0.4)
    sun_az = math.degrees(0.4)
    toward = direction(10.0, sun_az + 5.0)
    away = direction(10.0, sun_az + 180.0)
    assert np.all(MODEL.sky_radiance(case, toward) > 2 * MODEL.sky_radiance(case, away))
    assert np.all(MODEL.aerial_perspective(case, toward, 2e3)[1] > 2 * MODEL.aerial_perspective(case, away, 2e3)[1])


@pytest.mark.parametrize("preset", ["earth-bruneton", "earth-preetham"])
def test_rgb_and_spectral_modes_are_finite_and_non_negative(preset):
    atmosphere = load_atmosphere(preset)
    views = directions([-10.0, 0.0, 3.0, 30.0, 89.0], [0.0, 45.0, 180.0, 300.0])
    results = {}
    for mode in ("rgb", "spectral"):
        case = Case(atmosphere, math.radians(35.0), 0.2, mode=mode)
        sky = MODEL.sky_radiance(case, views)
        transmittance, inscatter = MODEL.aerial_perspective(case, views, 1e4)
        assert sky.shape == views.shape and transmittance.shape == views.shape
        for value in (sky, transmittance, inscatter):
            assert np.all(np.isfinite(value)) and np.all(value >= 0)
        assert np.all(transmittance <= 1.0) and np.all(sky[1:] > 0)
        results[mode] = sky
    # spectral mode is in W m^-2 sr^-1 (solar irradiance ~ 1.9 W m^-2 nm^-1 times ~100 nm of CMF): much larger
    assert np.all(results["spectral"][2:] > 10 * results["rgb"][2:])


def test_sun_below_the_horizon_is_not_covered():
    case = Case(BRUNETON, math.radians(-2.0))
    view = direction(10.0, 0.0)
    with pytest.raises(NotCovered, match="below the horizon"):
        MODEL.sky_radiance(case, view)
    with pytest.raises(NotCovered):
        MODEL.aerial_perspective(case, view, 1e3)


def test_sun_transmittance_is_the_real_one():
    case = Case(BRUNETON, math.radians(30.0))
    np.testing.assert_array_equal(MODEL.sun_transmittance(case),
                                  sun_transmittance(BRUNETON, RGB, 2.0, math.sin(math.radians(30.0))))


def test_bad_input():
    case = Case(BRUNETON, math.radians(30.0))
    with pytest.raises(InputError):
        HoffmanPreetham(sky_distance_cap=-1.0)
    with pytest.raises(InputError):
        MODEL.aerial_perspective(case, direction(10.0, 0.0), -5.0)
    with pytest.raises(InputError):
        MODEL.sky_radiance(case, np.zeros((4, 2)))
