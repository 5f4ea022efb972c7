"""Hillaire 2020 against exact optical depth, Nishita's exact single scattering and its own limits.

The model reproduces the reference repository's LUT sizes and step counts, so it is not exact: its
40-step transmittance LUT is off by up to 0.034 in T on earth-bruneton and its sky (4–14 steps) by
up to 13 % in single scattering (``benchmarks/README.md``, "Model tables: build times and
accuracy"). The bounds below are those measured figures with a small margin, so a wrong mapping or a
broken march fails them; that the remainder is the step counts is shown by refining them
(``test_a_refined_march_converges_to_nishita``).
"""

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import quad

from skyref.atmosphere import load_atmosphere
from skyref.atmosphere.atmosphere import Atmosphere, Constituent
from skyref.atmosphere.coefficients import ConstantCoefficient
from skyref.atmosphere.density import ConstantDensity
from skyref.atmosphere.models.base import AERIAL, SKY, SUN
from skyref.atmosphere.models.hillaire import (MODEL, MODEL_ORIGINAL, MS_SAMPLES, Hillaire2020, _march, _rays,
                                               _transmittance_lut, _uniform_steps, direction_set, model_tables,
                                               second_order)
from skyref.atmosphere.models.nishita import MODEL as NISHITA
from skyref.atmosphere.optical_depth import sun_transmittance, transmittance, view_distance
from skyref.atmosphere.phase import IsotropicPhase
from skyref.atmosphere.planet import atmosphere_segment, horizon_dip
from skyref.errors import InputError
from skyref.scenes.case import Case, sun_direction

EARTH = load_atmosphere("earth-bruneton")
RGB = (680.0, 550.0, 440.0)
SINGLE = Hillaire2020(multiple_scattering=False)
#: (elevation, azimuth) in degrees, sun at azimuth 0: zenith, near-sun, anti-sun, low and between.
VIEWS = [(90, 0), (45, 0), (20, 180), (5, 0), (1, 90), (0.3, 180), (10, 30), (60, 120), (3, 0)]


def unit(views) -> np.ndarray:
    return np.array([sun_direction(math.radians(e), math.radians(a)) for e, a in views])


def case_at(elevation: float, altitude: float = 2.0, **kwargs) -> Case:
    return Case(EARTH, math.radians(elevation), observer_altitude=altitude, **kwargs)


@pytest.fixture(scope="module")
def earth_single():
    """The transmittance-only tables of earth-bruneton at the rgb wavelengths."""
    return model_tables(EARTH, RGB, False)


# --- transmittance -------------------------------------------------------------------------------

@pytest.mark.parametrize("preset, bound", [("earth-bruneton", 0.04), ("mars", 0.045)])
def test_the_transmittance_lut_matches_the_exact_optical_depth(preset, bound):
    atmosphere = load_atmosphere(preset)
    tables = model_tables(atmosphere, RGB, False)
    R, top = tables.ground_radius, tables.top_altitude
    rng = np.random.default_rng(3)
    h = np.concatenate([rng.uniform(0, top, 1500), rng.uniform(0, 3000, 500)])
    lowest = -np.sin(horizon_dip(h, R))
    mu = np.concatenate([rng.uniform(lowest[:1500], 1), rng.uniform(lowest[1500:], 0.1)])
    exact = transmittance(atmosphere, np.array(RGB), h, mu, view_distance(atmosphere, h, mu))
    error = np.abs(tables.transmittance_to_top(h, mu) - exact)
    assert error.max() < bound
    assert error.max() > 0.5 * bound   # the measured figure, not a loose bound


def test_the_sun_transmittance_matches_the_exact_one():
    for altitude, elevation in [(2.0, 30.0), (2.0, 5.0), (2.0, 0.5), (10e3, 5.0), (100e3, 10.0), (100e3, -30.0)]:
        case = case_at(elevation, altitude)
        exact = sun_transmittance(EARTH, case.wavelengths, altitude, math.sin(math.radians(elevation)))
        np.testing.assert_allclose(MODEL.sun_transmittance(case), exact, rtol=0, atol=0.035)
    np.testing.assert_array_equal(MODEL.sun_transmittance(case_at(-3.0)), 0.0)    # behind the planet


# --- single scattering against Nishita -----------------------------------------------------------

@pytest.mark.parametrize("altitude, elevation, bound", [(2.0, 30.0, 0.14), (10e3, 10.0, 0.10)])
def test_single_scattering_matches_nishita_within_the_march_error(altitude, elevation, bound):
    case, directions = case_at(elevation, altitude), unit(VIEWS)
    error = np.abs(SINGLE.sky_radiance(case, directions) / NISHITA.sky_radiance(case, directions) - 1)
    assert error.max() < bound and np.median(error) > 0.02


def test_a_refined_march_converges_to_nishita(earth_single):
    # A 400-step transmittance LUT and a fixed march of n steps: the error falls as 1/n (first order).
    tables = replace(earth_single, transmittance=_transmittance_lut(
        earth_single.optics, earth_single.ground_radius, earth_single.top_altitude, 400).astype(np.float32))
    case, directions = case_at(10.0), unit(VIEWS)
    exact = NISHITA.spectral(case, directions)[1]
    rays, _ = _rays(tables, 2.0, directions[:, 2], directions @ case.sun_direction, case.sun_direction[2])
    errors = [np.abs(_march(tables, rays, lambda length: _uniform_steps(length, n))[0] / exact - 1).max()
              for n in (100, 400)]
    assert errors[1] < 0.035 and errors[1] < 0.4 * errors[0]


def test_multiple_scattering_brightens_the_sky_plausibly():
    case, directions = case_at(30.0), unit(VIEWS)
    ratio = MODEL.sky_radiance(case, directions) / SINGLE.sky_radiance(case, directions)
    assert np.all(ratio > 1.03) and np.all(ratio < 2.0)
    assert np.all(ratio[:, 0] < ratio[:, 1]) and np.all(ratio[:, 1] < ratio[:, 2])   # more in the blue


# --- the multiple-scattering LUT's direction sampling --------------------------------------------

def test_the_corrected_directions_are_uniform_on_the_sphere():
    # (1/4π)∫|μ| dω = 1/2, (1/4π)∫μ² dω = 1/3: the corrected set is the midpoint rule on 8 equal
    # bands of μ (exact for |μ|, 1.6 % for μ²); the published one weighs the poles too much.
    for original in (False, True):
        d, w = direction_set(original)
        np.testing.assert_allclose(np.sum(w), 1.0, rtol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, rtol=1e-12)
        np.testing.assert_allclose(np.sum(w[:, None] * d, axis=0), 0.0, atol=1e-12)
        moments = np.sum(w * np.abs(d[:, 2])) / 0.5 - 1, np.sum(w * d[:, 2] ** 2) * 3 - 1
        if original:
            assert min(moments) > 0.25
        else:
            assert abs(moments[0]) < 1e-12 and abs(moments[1]) < 0.02


@pytest.mark.parametrize("altitude", [10.0, 5000.0, 30000.0])
def test_the_corrected_sampling_is_unbiased_in_a_homogeneous_shell(altitude):
    # Constant σ_s, σ_t: the march telescopes, L_f(μ) = ω(1 − exp(−σ_t ℓ(μ)(N − 0.7)/N)), so
    # f_ms = ½∫L_f dμ to quadrature accuracy (ℓ to the ground or the top, a kink at the horizon).
    beta, absorption = 2e-5, 1e-5
    shell = Atmosphere("shell", 6360e3, 6420e3, 0.0, (Constituent(
        "haze", ConstantDensity(), ConstantCoefficient(beta), ConstantCoefficient(absorption), IsotropicPhase()),))
    tables = model_tables(shell, (550.0,), False)
    sigma = beta + absorption

    def marched(mu):
        _, length = atmosphere_segment(altitude, mu, shell.ground_radius, shell.top_radius)
        return beta / sigma * -np.expm1(-sigma * length * (MS_SAMPLES - 0.7) / MS_SAMPLES)

    horizon = -math.sin(horizon_dip(altitude, shell.ground_radius))
    exact = 0.5 * (quad(marched, -1, horizon, epsabs=1e-12)[0] + quad(marched, horizon, 1, epsabs=1e-12)[0])
    corrected, original = (second_order(tables, np.array([altitude]), np.array([0.5]), *direction_set(o))[1][0, 0]
                           for o in (False, True))
    assert abs(corrected / exact - 1) < 0.01
    assert original / exact - 1 < -0.03 and abs(original / exact - 1) > 4 * abs(corrected / exact - 1)


def test_the_original_sampling_gives_a_different_model():
    case = case_at(20.0)
    corrected, original = MODEL.tables(case).multiple, MODEL_ORIGINAL.tables(case).multiple
    lit = corrected > 0
    ratio = original[lit] / corrected[lit]
    assert np.max(ratio) < 0.95 and np.median(ratio) < 0.85      # f_ms and L_2nd-order both too low
    assert MODEL.name == "hillaire-2020" and MODEL_ORIGINAL.name == "hillaire-2020-original"
    assert np.all(MODEL_ORIGINAL.sky_radiance(case, unit(VIEWS)) < MODEL.sky_radiance(case, unit(VIEWS)))


# --- continuity across the LUTs' seams -----------------------------------------------------------

@pytest.mark.parametrize("altitude, sides", [(2.0, [4, 5]), (10e3, [0, 1, 4, 5])])
def test_the_sky_is_continuous_across_the_horizon(altitude, sides):
    # The radiance jumps at the geometric horizon (a black ground ends the rays below it, even from
    # 10 km for the red light beyond the tangent point); the LUT, whose rows 53 and 54 lie 0.008°
    # above and below it, blends the two sides without a seam and matches Nishita outside the blend
    # (from 2 m only above it: below, the ground nears from 5 to 2 km within 0.03°, faster than the
    # rows follow, and the LUT is off by up to 30 % there).
    dip = math.degrees(horizon_dip(altitude, EARTH.ground_radius))
    offsets = np.array([-0.03, -0.01, -1e-10, 1e-10, 0.01, 0.03])     # v ∝ √ of the angle to the horizon
    case = case_at(10.0, altitude)
    directions = unit([(-dip + o, 60) for o in offsets])
    radiance = MODEL.sky_radiance(case, directions)
    np.testing.assert_allclose(radiance[2], radiance[3], rtol=1e-3)
    low, high = np.minimum(radiance[1], radiance[4]), np.maximum(radiance[1], radiance[4])
    assert np.all((radiance[2] >= low) & (radiance[2] <= high))
    ratio = SINGLE.sky_radiance(case, directions) / NISHITA.sky_radiance(case, directions)
    outside = ratio[sides]
    assert np.all(np.abs(outside - 1) < 0.14)
    np.testing.assert_allclose(outside[0::2], outside[1::2], rtol=0.01)    # no artefact near the rows


def test_the_sky_wraps_around_the_azimuth_and_is_symmetric_about_the_sun():
    case = case_at(15.0, sun_azimuth=math.radians(40))
    for elevation in (30.0, 2.0, -5.0):
        pairs = unit([(elevation, 40 + a) for a in (179.999, -179.999, 0.001, -0.001, 100, -100)])
        radiance = MODEL.sky_radiance(case, pairs)
        np.testing.assert_allclose(radiance[0::2], radiance[1::2], rtol=1e-6)


def test_the_sky_from_space_continues_the_sky_from_inside():
    # Just below the top the sky-view LUT, just above it the per-pixel march.
    directions = unit([(-5, 0), (-20, 180), (-60, 90), (-3.5, 40)])
    inside, outside = (MODEL.sky_radiance(case_at(20.0, altitude), directions) for altitude in (59.9e3, 60.1e3))
    np.testing.assert_allclose(outside, inside, rtol=0.1)


def test_aerial_perspective_is_continuous_in_distance():
    # Sampled every 100 m and every 10 m over all 32 slices (and the fade below 2 km): the largest
    # change between neighbours shrinks with the spacing, so there is no jump at any slice.
    case, directions = case_at(20.0), unit([(1, 0), (1, 180), (10, 90), (45, 0), (-1, 30)])
    largest = []
    for spacing in (100.0, 10.0):
        distance = np.arange(0.0, 140e3, spacing)
        shape = (len(directions), len(distance))
        t, inscatter = MODEL.aerial_perspective(case, np.broadcast_to(directions[:, None], shape + (3,)),
                                                np.broadcast_to(distance, shape))
        np.testing.assert_array_equal(inscatter[:, 0], 0.0)
        np.testing.assert_array_equal(t[:, 0], 1.0)
        assert np.all((t > 0) & (t <= 1)) and np.all(inscatter >= 0)
        largest.append(np.max(np.abs(np.diff(inscatter, axis=1)) / inscatter.max(axis=1, keepdims=True)))
    assert largest[1] < 0.15 * largest[0]


@pytest.mark.parametrize("distance, bound", [(3e3, 0.06), (1e4, 0.06), (1e5, 0.1)])
def test_aerial_single_scattering_matches_nishita(distance, bound):
    # Below 2 km the repository fades the 2 km froxels linearly (−18 % at 1 km up a 45° ray).
    case, directions = case_at(20.0), unit([(1, 0), (1, 180), (10, 90), (45, 0), (0.2, 30)])
    t, inscatter = SINGLE.aerial_perspective(case, directions, distance)
    t_exact, inscatter_exact = NISHITA.aerial_perspective(case, directions, distance)
    np.testing.assert_allclose(inscatter, inscatter_exact, rtol=bound)
    np.testing.assert_allclose(t, t_exact, rtol=0, atol=0.02)


def test_aerial_perspective_toward_the_ground_matches_nishita():
    # Froxels below the ground are re-aimed at the ground, as in the repository: surfaces on the
    # ground (at most at the ground distance) still read sensible values.
    case, views = case_at(20.0, 1000.0), [(-10, 45), (-3, 0), (-1.5, 180)]
    directions = unit(views)
    ground = 1000.0 / np.sin(np.radians([-e for e, _ in views]))
    for fraction in (0.05, 0.5, 1.0):
        np.testing.assert_allclose(SINGLE.aerial_perspective(case, directions, fraction * ground)[1],
                                   NISHITA.aerial_perspective(case, directions, fraction * ground)[1], rtol=0.07)


# --- limits and modes ----------------------------------------------------------------------------

def test_without_air_the_sky_is_black_and_transmittance_is_one(black_without_air):
    black_without_air(MODEL, EARTH, unit(VIEWS + [(-10, 0)]), albedo=0.3,
                      suns=((30.0, 2.0, 1.0), (-3.0, 2.0, 0.0), (30.0, 100e3, 1.0)))


def test_from_space_a_ray_that_misses_the_atmosphere_is_black():
    case = case_at(30.0, 100e3)
    radiance = MODEL.sky_radiance(case, unit([(10, 0), (-9.5, 30), (-90, 0)]))
    np.testing.assert_array_equal(radiance[0], 0.0)
    assert np.all(radiance[1:] > 0)
    t, inscatter = MODEL.aerial_perspective(case, unit([(-90, 0)]), 30e3)   # still above the top
    np.testing.assert_array_equal(t, 1.0)
    np.testing.assert_array_equal(inscatter, 0.0)


def test_twilight_is_finite_and_non_negative():
    directions = unit([(e, a) for e in (-30, -1, 0.5, 5, 30, 89) for a in (0, 90, 180)])
    image = MODEL.sky_radiance(case_at(-6.0), directions)
    assert np.all(np.isfinite(image)) and np.all(image >= 0) and np.any(image > 0)


def test_spectral_mode_gives_finite_positive_rec709():
    # The sky from the ground (sky-view LUT), the sky and aerial perspective from space (the march
    # and froxels that start where the rays enter the atmosphere: cheaper at 94 bands).
    image = MODEL.sky_radiance(case_at(20.0, mode="spectral"), unit(VIEWS))
    assert image.shape == (len(VIEWS), 3) and np.all(np.isfinite(image)) and np.all(image > 0)
    assert image[0, 2] > image[0, 0]                                        # a blue zenith
    space, down = case_at(20.0, 100e3, mode="spectral"), unit([(-90, 0), (-60, 0), (-45, 180)])
    assert np.all(np.isfinite(MODEL.sky_radiance(space, down))) and np.all(MODEL.sky_radiance(space, down) > 0)
    t, inscatter = MODEL.aerial_perspective(space, down, [80e3, 100e3, 120e3])
    assert np.all((t > 0.5) & (t < 1)) and np.all(inscatter > 0)


def test_capabilities_and_description():
    assert MODEL.capabilities == frozenset({SKY, AERIAL, SUN})
    assert "Hillaire" in MODEL.description and "biased" in MODEL_ORIGINAL.description
    with pytest.raises(InputError):
        Hillaire2020(original_ms_sampling="yes")
