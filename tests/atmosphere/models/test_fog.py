"""Hardware fog: formulas by hand, limits, the Case-derived defaults, the best fit and bad input."""

import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.integrate import quad

from skyref.validate.registry import get_model
from skyref.atmosphere.models.base import AERIAL, SKY, NotCovered
from skyref.atmosphere.models.fog import (BEST_FIT, EXP, EXP2, LINEAR, Fog, FogFit, NeedsReference,
                                          default_colour, default_density, fog_transmittance)
from skyref.atmosphere.models.hoffman_preetham import MODEL as HP
from skyref.atmosphere.optical_depth import sun_transmittance, view_distance
from skyref.atmosphere.presets import load_atmosphere
from skyref.errors import InputError
from skyref.scenes.case import Case

BRUNETON = load_atmosphere("earth-bruneton")
CASE = Case(BRUNETON, math.radians(30.0), 0.5)
COLOUR = (0.05, 0.04, 0.03)


def directions(elevations_deg, azimuths_deg) -> np.ndarray:
    e, a = np.meshgrid(np.radians(elevations_deg), np.radians(azimuths_deg), indexing="ij")
    return np.stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)], axis=-1)


SKY_VIEWS = directions(np.linspace(0.5, 89.5, 40), np.linspace(0.0, 350.0, 8))


def test_registry_and_interface():
    assert get_model("fog-linear") is LINEAR
    assert get_model("fog-exp") is EXP
    assert get_model("fog-exp2") is EXP2
    assert get_model("fog-best-fit") is BEST_FIT
    for model in (LINEAR, EXP, EXP2, BEST_FIT):
        assert model.capabilities == frozenset({SKY, AERIAL})
        assert "fog" in model.description.lower()
    assert (LINEAR.name, EXP.name, EXP2.name, BEST_FIT.name) == ("fog-linear", "fog-exp", "fog-exp2", "fog-best-fit")
    assert "BEST CASE" in BEST_FIT.description


def test_formulas_by_hand():
    view = np.array([0.0, 0.0, 1.0])
    # exp: F = exp(−1e-4 · 5000) = exp(−0.5)
    t, i = Fog("exp", density=1e-4, colour=COLOUR).aerial_perspective(CASE, view, 5000.0)
    np.testing.assert_allclose(t, [math.exp(-0.5)] * 3, rtol=1e-15)
    np.testing.assert_allclose(i, np.array(COLOUR) * (1 - math.exp(-0.5)), rtol=1e-15)
    # exp2: F = exp(−(1e-4 · 5000)²) = exp(−0.25)
    t, _ = Fog("exp2", density=1e-4, colour=COLOUR).aerial_perspective(CASE, view, 5000.0)
    np.testing.assert_allclose(t, [math.exp(-0.25)] * 3, rtol=1e-15)
    # linear 1 km .. 5 km: F = 1 before start, (5000 − 3000)/4000 = 0.5 at 3 km, 0 beyond end
    linear = Fog("linear", start=1000.0, end=5000.0, colour=COLOUR)
    t, _ = linear.aerial_perspective(CASE, np.stack([view] * 4), [500.0, 3000.0, 5000.0, 9000.0])
    np.testing.assert_allclose(t[:, 0], [1.0, 0.5, 0.0, 0.0], rtol=0, atol=1e-15)


def test_sky_is_fog_in_front_of_black_at_the_sky_distance():
    fog = Fog("exp", density=2e-5, colour=COLOUR)
    views = directions([-10.0, 0.0, 5.0, 45.0, 90.0], [0.0, 120.0])
    d = view_distance(BRUNETON, CASE.observer_altitude, views[..., 2])
    np.testing.assert_allclose(fog.sky_radiance(CASE, views), np.array(COLOUR) * (1 - np.exp(-2e-5 * d))[..., None],
                               rtol=1e-14)
    capped = Fog("exp", density=2e-5, colour=COLOUR, sky_distance_cap=1e4)
    np.testing.assert_allclose(capped.sky_radiance(CASE, views),
                               np.array(COLOUR) * (1 - np.exp(-2e-5 * np.minimum(d, 1e4)))[..., None], rtol=1e-14)


@pytest.mark.parametrize("fog", [Fog("exp", density=0.0, colour=COLOUR), Fog("exp2", density=0.0, colour=COLOUR),
                                 Fog("linear", start=0.0, end=math.inf, colour=COLOUR)])
def test_zero_density_passes_the_surface_unchanged(fog):
    views = directions([-20.0, 0.0, 30.0, 90.0], [0.0, 200.0])
    distance = np.array([[0.0, 1e3], [5e4, 1e9], [np.inf, 1.0], [3e5, 7.0]])
    transmittance, inscatter = fog.aerial_perspective(CASE, views, distance)
    np.testing.assert_array_equal(transmittance, 1.0)
    np.testing.assert_array_equal(inscatter, 0.0)
    np.testing.assert_array_equal(fog.sky_radiance(CASE, views), 0.0)


@pytest.mark.parametrize("mode", ["rgb", "spectral"])
def test_defaults_in_an_empty_atmosphere_are_no_fog(mode, void, black_without_air):
    case = Case(void(BRUNETON, albedo=0.1), math.radians(30.0), mode=mode)
    assert default_density(case) == 0.0
    np.testing.assert_array_equal(default_colour(case), 0.0)
    for fog in (LINEAR, EXP, EXP2):
        black_without_air(fog, BRUNETON, SKY_VIEWS, suns=((30.0, 2.0, None),), albedo=0.1, modes=(mode,),
                          distances=(1e5,))


@pytest.mark.parametrize("fog", [Fog("exp", density=3e-5, colour=COLOUR), Fog("exp2", density=3e-5, colour=COLOUR),
                                 Fog("linear", start=100.0, end=2e4, colour=COLOUR), EXP, EXP2, LINEAR])
def test_infinitely_far_surface_sees_only_fog(fog):
    views = directions([-5.0, 10.0, 80.0], [0.0, 90.0])
    transmittance, inscatter = fog.aerial_perspective(CASE, views, 1e9)
    np.testing.assert_array_equal(transmittance, 0.0)
    colour = np.array(fog.resolved(CASE).colour)
    np.testing.assert_allclose(inscatter, np.broadcast_to(colour, inscatter.shape), rtol=1e-15)


def test_default_density_is_the_mean_extinction_at_the_observer():
    # earth-bruneton at 2 m: Rayleigh 33.1e-6 (440/λ)⁴ e^(−2/8000), aerosol (3.996 + 0.444)e-6 e^(−2/1200), ozone 0
    rayleigh = 33.1e-6 * (440.0 / np.array([680.0, 550.0, 440.0])) ** 4 * math.exp(-2 / 8000)
    expected = float(np.mean(rayleigh + 4.44e-6 * math.exp(-2 / 1200)))
    assert default_density(CASE) == pytest.approx(expected, rel=1e-12)
    assert EXP.resolved(CASE).density == pytest.approx(expected, rel=1e-12)


def test_defaults_share_the_mean_free_path():
    """∫₀^∞ F dd = 1/k̄ for the three defaults."""
    k = default_density(CASE)
    for fog in (LINEAR, EXP, EXP2):
        resolved = fog.resolved(CASE)
        integral, _ = quad(lambda d: float(resolved.transmittance(CASE, d)), 0, 50 / k, limit=200, epsrel=1e-10)
        assert integral == pytest.approx(1 / k, rel=1e-8), fog.name


def test_default_colour_is_the_hoffman_preetham_asymptote_averaged_over_the_sphere():
    """C = ω E_sun/(4π) = (1/2)∫ (βR(θ)+βM(θ))/βex E_sun dμ, by 400-point Gauss–Legendre in μ."""
    mu, weights = np.polynomial.legendre.leggauss(400)
    coefficients = HP.coefficients(CASE)
    e_sun = sun_transmittance(BRUNETON, CASE.wavelengths, 2.0, math.sin(CASE.sun_elevation))
    average = 0.5 * weights @ coefficients.angular_scattering(mu) / coefficients.extinction * e_sun
    np.testing.assert_allclose(default_colour(CASE), average, rtol=1e-9)
    np.testing.assert_allclose(EXP.resolved(CASE).colour, average, rtol=1e-9)


def test_spectral_mode_defaults_are_finite():
    case = Case(BRUNETON, math.radians(30.0), mode="spectral")
    for fog in (LINEAR, EXP, EXP2):
        sky = fog.sky_radiance(case, SKY_VIEWS)
        assert np.all(np.isfinite(sky)) and np.all(sky > 0)


# --- best fit -----------------------------------------------------------------------------------

TRUE_K, TRUE_COLOUR = 1.3e-5, np.array([0.052, 0.041, 0.029])


def aerial_scene(kind: str = "exp", k: float = TRUE_K):
    """Directions, distances (some sky = inf), surfaces and the truth's radiance."""
    rng = np.random.default_rng(7)
    n = 3000
    elevation = np.radians(rng.uniform(-10, 40, n))
    azimuth = rng.uniform(0, 2 * np.pi, n)
    views = np.stack([np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)], -1)
    distance = np.where(elevation > math.radians(25), np.inf, rng.uniform(200.0, 8e4, n))
    surface = rng.uniform(0.0, 0.2, (n, 3))
    truth = (Fog("linear", start=0.0, end=1 / k, colour=tuple(TRUE_COLOUR)) if kind == "linear"
             else Fog(kind, density=k, colour=tuple(TRUE_COLOUR)))
    transmittance, inscatter = truth.aerial_perspective(CASE, views, distance)
    radiance = np.where(np.isinf(distance)[:, None], truth.sky_radiance(CASE, views),
                        surface * transmittance + inscatter)
    return views, distance, surface, radiance


def test_fit_recovers_a_sky_exactly():
    truth = Fog("exp", density=TRUE_K, colour=tuple(TRUE_COLOUR))
    fitted = BEST_FIT.fit(truth.sky_radiance(CASE, SKY_VIEWS), CASE, SKY_VIEWS)
    assert isinstance(fitted, Fog) and fitted.best_fit and fitted.name == "fog-best-fit"
    assert "BEST CASE" in fitted.description
    assert fitted.density == pytest.approx(TRUE_K, rel=1e-6)
    np.testing.assert_allclose(fitted.colour, TRUE_COLOUR, rtol=1e-6)


@pytest.mark.parametrize("kind", ["exp", "exp2", "linear"])
def test_fit_recovers_an_aerial_scene_exactly(kind):
    views, distance, surface, radiance = aerial_scene(kind)
    fitted = FogFit(kind).fit(radiance, CASE, views, distance=distance, surface=surface)
    assert fitted.kind == kind and fitted.name == ("fog-best-fit" if kind == "exp" else f"fog-{kind}-best-fit")
    k = 1 / fitted.end if kind == "linear" else fitted.density
    assert k == pytest.approx(TRUE_K, rel=1e-6)
    np.testing.assert_allclose(fitted.colour, TRUE_COLOUR, rtol=1e-6)


def test_fit_with_one_percent_noise_is_within_a_few_percent():
    views, distance, surface, radiance = aerial_scene()
    noisy = radiance * (1 + 0.01 * np.random.default_rng(3).standard_normal(radiance.shape))
    fitted = BEST_FIT.fit(noisy, CASE, views, distance=distance, surface=surface)
    assert fitted.density == pytest.approx(TRUE_K, rel=0.03)
    np.testing.assert_allclose(fitted.colour, TRUE_COLOUR, rtol=0.03)
    # the fit is not the truth: it can be told apart
    assert fitted.density != TRUE_K


def test_fitted_to_a_reference_object_uses_its_depth_and_surface_channels():
    views, distance, surface, radiance = aerial_scene()
    channels = {"depth.Z": distance, "surface.R": surface[:, 0], "surface.G": surface[:, 1],
                "surface.B": surface[:, 2]}
    reference = SimpleNamespace(radiance=radiance, channels=channels)
    fitted = BEST_FIT.fitted_to(reference, CASE, views)
    assert fitted.density == pytest.approx(TRUE_K, rel=1e-6)
    sky_only = BEST_FIT.fitted_to(radiance[np.isinf(distance)], CASE, views[np.isinf(distance)])
    assert sky_only.density == pytest.approx(TRUE_K, rel=1e-6)


def test_fit_ignores_nan_pixels_and_scores_like_a_fog():
    truth = Fog("exp", density=TRUE_K, colour=tuple(TRUE_COLOUR))
    radiance = truth.sky_radiance(CASE, SKY_VIEWS)
    radiance[0, :3] = np.nan
    fitted = BEST_FIT.fitted_to(radiance, CASE, SKY_VIEWS)
    np.testing.assert_allclose(fitted.sky_radiance(CASE, SKY_VIEWS)[1:], truth.sky_radiance(CASE, SKY_VIEWS)[1:],
                               rtol=1e-6)


def test_best_fit_without_a_reference_says_so():
    with pytest.raises(NotCovered, match="fitted_to"):
        BEST_FIT.sky_radiance(CASE, SKY_VIEWS)
    with pytest.raises(NeedsReference):
        BEST_FIT.aerial_perspective(CASE, SKY_VIEWS, 1e3)
    assert BEST_FIT.needs_reference


# --- bad input ----------------------------------------------------------------------------------

def test_bad_input():
    with pytest.raises(InputError):
        Fog("exp", density=-1e-5)
    with pytest.raises(InputError):
        Fog("exp2", density=-1.0)
    with pytest.raises(InputError):
        Fog("linear", start=100.0, end=100.0)
    with pytest.raises(InputError):
        Fog("linear", start=200.0, end=100.0)
    with pytest.raises(InputError):
        Fog("linear", start=-1.0, end=100.0)
    with pytest.raises(InputError):
        Fog("linear", density=1e-5)
    with pytest.raises(InputError):
        Fog("exp", start=0.0, end=10.0)
    with pytest.raises(InputError):
        Fog("fog")
    with pytest.raises(InputError):
        Fog("exp", colour=(1.0, 2.0))
    with pytest.raises(InputError):
        FogFit("cubic")
    with pytest.raises(InputError):
        EXP.aerial_perspective(CASE, SKY_VIEWS[0, 0], -1.0)
    with pytest.raises(InputError):
        BEST_FIT.fit(np.zeros((3, 3)), CASE, SKY_VIEWS[:3, 0], distance=np.full(3, 10.0))  # no surface
    assert np.isnan(fog_transmittance("exp", np.array([np.nan]), density=1e-5)[0])  # NaN propagates
