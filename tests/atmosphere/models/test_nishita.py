"""Nishita 1993 single scattering against the independent scipy quadrature and its own limits.

The model integrates each view ray with 4 graded sub-intervals of 6-point Gauss–Legendre per
smooth piece (cut at the tangent point, the shadow and the breakpoint crossings) and takes the
sun's optical depth from a table; measured, it agrees with ``validate.single_scattering`` to
≤ 6e-5 relative in every case below. The tolerance, 1e-3, leaves a margin of >10× for the
quadrature error yet sits well below the ~1 % noise of the path-traced references it is compared
with; a coarse rule (one sub-interval of 2 points a piece) misses it by far
(``test_a_coarse_quadrature_would_fail``).
"""

import math

import numpy as np
import pytest

from skyref.atmosphere import load_atmosphere
from skyref.validate.registry import get_model
from skyref.atmosphere.models.base import AERIAL, SKY, SUN
from skyref.atmosphere.models.nishita import MODEL, Nishita1993, single_scattering, sun_transmittance_at
from skyref.atmosphere.optical_depth import sun_transmittance, transmittance
from skyref.scenes.case import Case, sun_direction
from skyref.validate.single_scattering import single_scattering_radiance

EARTH = load_atmosphere("earth-bruneton")
WAVELENGTHS = np.array([680.0, 550.0, 440.0])   # the rgb mode's
RTOL = 1e-3
#: (elevation, azimuth) in degrees, sun at azimuth 0: zenith, near-sun, anti-sun, near the horizon
#: (3°, 1°, 0.2°, 0.02° below the horizontal: above the 0.045° dip from 2 m), below the horizon
#: (the ground), and between.
VIEWS = [(90, 0), (45, 0), (11, 1), (20, 180), (3, 0), (1, 90), (0.2, 180), (-0.02, 30), (-1, 0), (-10, 180),
         (5, 120), (40, 270)]
#: Observers in space (100 km, above the 60 km atmosphere): the limb, down through the air, a miss.
SPACE_VIEWS = [(-9.5, 30), (-20, 180), (-90, 0), (-5, 0)]
#: name: (observer altitude m, sun elevation deg, views); the quadrature runs in the test.
CASES = {"2 m, sun 10°": (2.0, 10.0, VIEWS), "10 km, sun 10°": (10e3, 10.0, VIEWS),
         "100 km, sun 30°": (100e3, 30.0, SPACE_VIEWS)}
#: Twilight: ``single_scattering_radiance`` (epsrel 1e-6) stored, because quad_vec needs 1–2 s per
#: direction to resolve the jump at the shadow's edge; ``test_stored_twilight_values_are_current``
#: recomputes a few of them. Regenerate with ``exact_radiance(case)`` if the preset changes.
TWILIGHT = {
    "2 m, sun -2°": (2.0, -2.0, {
        (90, 0): (4.421893111e-04, 2.940306867e-04, 4.579060935e-04),
        (45, 0): (9.490278945e-04, 6.430058257e-04, 9.589382601e-04),
        (11, 1): (4.623667642e-03, 2.732372886e-03, 2.433121854e-03),
        (20, 180): (1.831466731e-03, 8.945937830e-04, 9.615173751e-04),
        (3, 0): (1.185677750e-02, 4.015398066e-03, 7.857925353e-04),
        (1, 90): (1.919116875e-03, 2.393721425e-04, 7.916987849e-06),
        (0.2, 180): (0.0, 0.0, 0.0),            # all in Earth's shadow
        (-0.02, 30): (6.529623160e-03, 7.554857312e-04, 5.200584039e-06),
        (-1, 0): (0.0, 0.0, 0.0),               # the ground 115 m away, in the shadow
        (-10, 180): (0.0, 0.0, 0.0),
        (5, 120): (2.120650753e-03, 5.111308572e-04, 1.519124096e-04),
        (40, 270): (6.677543387e-04, 4.268501163e-04, 6.123466268e-04)}),
    "10 km, sun -4°": (10e3, -4.0, {
        (90, 0): (8.601657746e-05, 4.937767890e-05, 1.032611666e-04),
        (45, 0): (1.915608199e-04, 1.179581548e-04, 2.513414360e-04),
        (11, 1): (1.182399594e-03, 7.916778980e-04, 1.615381369e-03),
        (20, 180): (3.035790070e-04, 1.162662533e-04, 1.923955904e-04),
        (3, 0): (4.216120625e-03, 2.589034801e-03, 3.835839991e-03),
        (1, 90): (7.897960291e-04, 2.004447853e-04, 1.732715223e-04),
        (0.2, 180): (0.0, 0.0, 0.0),
        (-0.02, 30): (7.737588810e-03, 3.423782383e-03, 1.819754725e-03)}),
}


def unit(views) -> np.ndarray:
    return np.array([sun_direction(math.radians(e), math.radians(a)) for e, a in views])


def exact_radiance(altitude: float, elevation: float, views, epsrel: float = 1e-6) -> np.ndarray:
    """The independent quadrature (n, 3) at the rgb wavelengths, sun at azimuth 0."""
    sun = sun_direction(math.radians(elevation), 0.0)
    return np.array([single_scattering_radiance(EARTH, altitude, sun, d, WAVELENGTHS, epsrel=epsrel)
                     for d in unit(views)])


@pytest.fixture(scope="module")
def quadrature():
    """name: (observer altitude, sun elevation, views, exact single scattering (n, 3))."""
    result = {name: (altitude, elevation, views, exact_radiance(altitude, elevation, views))
              for name, (altitude, elevation, views) in CASES.items()}
    for name, (altitude, elevation, values) in TWILIGHT.items():
        result[name] = (altitude, elevation, list(values), np.array(list(values.values())))
    return result


def model_radiance(case_data, model=MODEL) -> np.ndarray:
    altitude, elevation, views, _ = case_data
    return model.sky_radiance(Case(EARTH, math.radians(elevation), observer_altitude=altitude), unit(views))


@pytest.mark.parametrize("name", list(CASES) + list(TWILIGHT))
def test_agrees_with_the_exact_quadrature(quadrature, name):
    exact = quadrature[name][3]
    np.testing.assert_allclose(model_radiance(quadrature[name]), exact, rtol=RTOL, atol=1e-12)


def test_the_cases_cover_shadow_ground_and_misses(quadrature):
    # Twilight puts some directions fully in Earth's shadow (exactly 0), the 2 m views include
    # ground hits, and from space one view misses the atmosphere: the comparison sees all of them.
    twilight = quadrature["2 m, sun -2°"][3]
    assert np.any(np.all(twilight == 0, axis=1)) and np.sum(np.all(twilight > 0, axis=1)) >= 8
    space = quadrature["100 km, sun 30°"][3]
    assert np.all(space[-1] == 0) and np.all(space[:-1] > 0)


def test_a_coarse_quadrature_would_fail(quadrature):
    coarse = Nishita1993(sub_intervals=1, order=2)
    for name in ("2 m, sun 10°", "2 m, sun -2°", "10 km, sun -4°"):
        exact = quadrature[name][3]
        lit = exact > 0
        assert np.max(np.abs(model_radiance(quadrature[name], coarse)[lit] / exact[lit] - 1)) > 3 * RTOL


@pytest.mark.parametrize("name, views", [("2 m, sun -2°", [(90, 0), (0.2, 180), (-1, 0)]),
                                         ("10 km, sun -4°", [(0.2, 180)])])
def test_stored_twilight_values_are_current(name, views):
    altitude, elevation, values = TWILIGHT[name]
    stored = np.array([values[v] for v in views])
    np.testing.assert_allclose(exact_radiance(altitude, elevation, views, epsrel=1e-5), stored, rtol=1e-4, atol=1e-15)


def test_the_sun_table_matches_the_exact_sun_transmittance():
    rng = np.random.default_rng(5)
    top = EARTH.thickness
    # Everywhere, near the ground at grazing sun (horizon, shadow edge), and just below the breakpoints.
    h = np.concatenate([rng.uniform(0, top, 800), rng.uniform(0, 3000, 500), rng.uniform(20e3, 40e3, 300), [0, 0, 5e3]])
    mu = np.concatenate([rng.uniform(-1, 1, 800), rng.uniform(-0.06, 0.08, 500), rng.uniform(-0.12, 0.02, 300),
                         [0.0, 1e-4, -0.03]])
    table = sun_transmittance_at(EARTH, h, mu, WAVELENGTHS)
    exact = sun_transmittance(EARTH, WAVELENGTHS, h, mu)
    assert np.any(exact == 0) and np.any((exact > 0.01) & (exact < 0.5))
    np.testing.assert_array_equal(table == 0, exact == 0)          # the same shadow
    np.testing.assert_allclose(table, exact, rtol=0, atol=1e-4)


@pytest.mark.parametrize("altitude, elevation", [(2.0, 10.0), (2.0, 0.5), (10e3, -1.0), (100e3, 30.0), (100e3, -20.0)])
def test_sun_transmittance_of_the_case(altitude, elevation):
    case = Case(EARTH, math.radians(elevation), observer_altitude=altitude)
    exact = sun_transmittance(EARTH, case.wavelengths, altitude, math.sin(math.radians(elevation)))
    np.testing.assert_allclose(MODEL.sun_transmittance(case), exact, rtol=0, atol=1e-4)


def test_without_air_the_sky_is_black_and_transmittance_is_one(black_without_air):
    black_without_air(MODEL, EARTH, unit(VIEWS))


@pytest.mark.parametrize("altitude, elevation", [(2.0, 10.0), (2.0, -2.0), (100e3, 30.0)])
def test_aerial_perspective_beyond_the_atmosphere_is_the_sky(altitude, elevation):
    case = Case(EARTH, math.radians(elevation), observer_altitude=altitude)
    directions = unit(VIEWS if altitude < EARTH.thickness else SPACE_VIEWS)
    sky = MODEL.sky_radiance(case, directions)
    t, inscatter = MODEL.aerial_perspective(case, directions, 1e8)
    np.testing.assert_allclose(inscatter, sky, rtol=1e-12, atol=0)
    # ... and it grows with the distance up to there.
    previous = np.zeros_like(sky)
    for distance in (1e2, 1e3, 1e4, 1e5, 1e6):
        _, partial = MODEL.aerial_perspective(case, directions, distance)
        assert np.all(partial >= previous - 1e-15) and np.all(partial <= sky * (1 + 1e-12) + 1e-15)
        previous = partial


@pytest.mark.parametrize("distance", [30.0, 2e3, 4e4, 1e6])
def test_aerial_transmittance_matches_the_exact_optical_depth(distance):
    case = Case(EARTH, math.radians(10.0))
    directions = unit(VIEWS)
    t, _ = MODEL.aerial_perspective(case, directions, distance)
    exact = transmittance(EARTH, case.wavelengths, case.observer_altitude, directions[:, 2], distance)
    np.testing.assert_allclose(t, exact, rtol=1e-6, atol=1e-12)


def test_aerial_perspective_from_space_before_the_atmosphere_is_empty():
    case = Case(EARTH, math.radians(30.0), observer_altitude=100e3)
    t, inscatter = MODEL.aerial_perspective(case, unit([(-90, 0)]), 30e3)    # 30 km: still above the top
    np.testing.assert_array_equal(t, 1.0)
    np.testing.assert_array_equal(inscatter, 0.0)


@pytest.mark.parametrize("mode", ["rgb", "spectral"])
def test_images_in_both_modes(mode):
    width, height = 24, 12
    elevation = math.pi / 2 - (np.arange(height) + 0.5) / height * math.pi
    azimuth = (np.arange(width) + 0.5) / width * 2 * math.pi
    e, a = np.meshgrid(elevation, azimuth, indexing="ij")
    directions = np.stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)], axis=-1)
    image = MODEL.sky_radiance(Case(EARTH, math.radians(10.0), mode=mode), directions)
    assert image.shape == (height, width, 3)
    assert np.all(np.isfinite(image)) and np.all(image >= 0) and np.all(image[: height // 2] > 0)
    t, inscatter = MODEL.aerial_perspective(Case(EARTH, math.radians(10.0), mode=mode), directions, 1e4)
    assert t.shape == inscatter.shape == (height, width, 3)
    assert np.all((t > 0) & (t <= 1)) and np.all(inscatter >= 0)


def test_rgb_twilight_image_is_finite_and_non_negative():
    directions = unit([(e, a) for e in (-30, -1, 0.5, 5, 30, 89) for a in (0, 90, 180)])
    image = MODEL.sky_radiance(Case(EARTH, math.radians(-6.0)), directions)
    assert np.all(np.isfinite(image)) and np.all(image >= 0) and np.any(image > 0)


def test_spectral_and_per_wavelength_agree():
    # single_scattering at arbitrary wavelengths is what both modes reduce.
    sun, directions = sun_direction(math.radians(10.0), 0.0), unit(VIEWS[:4])
    both = single_scattering(EARTH, 2.0, sun, directions, [440.0, 550.0])[1]
    one = single_scattering(EARTH, 2.0, sun, directions, [550.0])[1]
    np.testing.assert_allclose(both[:, 1:], one, rtol=1e-12)


def test_registry_and_description():
    assert get_model("nishita-1993") is MODEL
    assert MODEL.capabilities == frozenset({SKY, AERIAL, SUN})
    assert "Nishita" in MODEL.description and "multiple scattering" in MODEL.description
