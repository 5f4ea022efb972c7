"""Planet geometry against an exact 50-digit reference (mpmath) from the same float64 inputs."""

import math

import mpmath
import numpy as np
import pytest

from skyref.atmosphere.planet import (altitude_along_ray, altitude_of_point, atmosphere_segment, ground_distance,
                                      horizon_dip, mu_along_ray, sphere_distances, top_distance)
from skyref.errors import InputError

R_G, R_T = 6360e3, 6420e3
OBSERVERS = [0.5, 2.0, 1e3, 100e3]                                   # m; 100 km is above the 60 km atmosphere
DIPS = [0.0, 0.001, 0.01, 0.03, 0.05, 0.1, 1.0, 10.0, 90.0]           # degrees below horizontal
ELEVATIONS = [0.001, 0.1, 1.0, 45.0, 90.0]                            # degrees above horizontal
MUS = [-math.sin(math.radians(d)) for d in DIPS] + [math.sin(math.radians(e)) for e in ELEVATIONS]
SPHERES = [0.0, 10e3, 25e3, 60e3]                                     # sphere altitudes, m


def exact_crossings(h0: float, mu: float, sphere_altitude: float) -> list[float]:
    """Crossings t ≥ 0 of the ray with the sphere R_g + h_s, in 50 digits, near first."""
    with mpmath.workdps(50):
        r0 = mpmath.mpf(R_G) + mpmath.mpf(h0)
        rs = mpmath.mpf(R_G) + mpmath.mpf(sphere_altitude)
        b = r0 * mpmath.mpf(mu)
        disc = b * b - (r0 * r0 - rs * rs)
        if disc < 0:
            return []
        return [float(t) for t in (-b - mpmath.sqrt(disc), -b + mpmath.sqrt(disc)) if t >= 0]


def exact_altitude(h0: float, mu: float, t: float) -> float:
    with mpmath.workdps(50):
        r0 = mpmath.mpf(R_G) + mpmath.mpf(h0)
        t = mpmath.mpf(t)
        return float(mpmath.sqrt(r0 * r0 + 2 * r0 * mpmath.mpf(mu) * t + t * t) - R_G)


def exact_horizon_dip(h0: float) -> float:
    with mpmath.workdps(50):
        return float(mpmath.acos(mpmath.mpf(R_G) / (mpmath.mpf(R_G) + mpmath.mpf(h0))))


def assert_distances(actual, expected):
    """Same hit/miss pattern (inf where missed) and 1e-9 relative agreement."""
    actual, expected = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    np.testing.assert_array_equal(np.isfinite(actual), np.isfinite(expected))
    hit = np.isfinite(expected)
    np.testing.assert_allclose(actual[hit], expected[hit], rtol=1e-9, atol=0)


@pytest.mark.parametrize("h0", OBSERVERS)
def test_test_rays_are_not_nearly_tangent(h0):
    """The chosen dips stay well away from the exact horizon, so hit/miss is well posed."""
    for dip in DIPS:
        assert abs(math.radians(dip) - exact_horizon_dip(h0)) > 1e-6


@pytest.mark.parametrize("h0", OBSERVERS)
def test_ground_distance_matches_exact(h0):
    expected = [(exact_crossings(h0, mu, 0.0) or [math.inf])[0] for mu in MUS]
    assert_distances(ground_distance(h0, np.array(MUS), R_G), expected)


@pytest.mark.parametrize("h0", OBSERVERS)
@pytest.mark.parametrize("sphere", SPHERES)
def test_sphere_distances_match_exact(h0, sphere):
    near, far = sphere_distances(h0, np.array(MUS), sphere, R_G)
    for mu, n, f in zip(MUS, near, far):
        roots = exact_crossings(h0, mu, sphere)
        expected = [math.nan] * (2 - len(roots)) + roots      # a crossing behind the start is missing
        np.testing.assert_array_equal(np.isnan([n, f]), np.isnan(expected))
        np.testing.assert_allclose([n, f], expected, rtol=1e-9, atol=0, equal_nan=True)


@pytest.mark.parametrize("h0", OBSERVERS)
def test_top_distance_and_segment_match_exact(h0):
    top, ground, inside = [], [], h0 < R_T - R_G
    for mu in MUS:
        roots = exact_crossings(h0, mu, R_T - R_G)
        top.append(roots[0] if roots else math.inf)
        ground.append((exact_crossings(h0, mu, 0.0) or [math.inf])[0])
    assert_distances(top_distance(h0, np.array(MUS), R_G, R_T), top)

    enter, leave = atmosphere_segment(h0, np.array(MUS), R_G, R_T)
    if inside:
        np.testing.assert_array_equal(enter, 0.0)
        assert_distances(leave, np.minimum(top, ground))
    else:
        exits = [(exact_crossings(h0, mu, R_T - R_G) or [math.inf])[-1] for mu in MUS]
        assert_distances(enter, top)
        assert_distances(leave, np.minimum(exits, ground))
        assert np.isinf(enter[np.array(MUS) >= 0]).all()     # looking up from space never enters


def test_ray_from_the_ground():
    """On the ground a ray pointing down (or level) hits at t = 0 and one pointing up misses."""
    np.testing.assert_array_equal(ground_distance(0.0, [-0.5, 0.0, 1e-12, 0.5], R_G), [0.0, 0.0, np.inf, np.inf])


def test_horizon_dip_matches_exact():
    heights = np.array([0.0, 1e-3, 0.5, 2.0, 1e3, 60e3, 100e3, 36e6])
    expected = [exact_horizon_dip(h) for h in heights]
    np.testing.assert_allclose(horizon_dip(heights, R_G), expected, rtol=1e-13, atol=0)


def test_horizon_dip_separates_hits_from_misses():
    h0 = np.array([0.5, 2.0, 1e3, 10e3])
    dip = horizon_dip(h0, R_G)
    assert np.isfinite(ground_distance(h0, -np.sin(dip * (1 + 1e-6)), R_G)).all()
    assert np.isinf(ground_distance(h0, -np.sin(dip * (1 - 1e-6)), R_G)).all()


@pytest.mark.parametrize("h0", OBSERVERS)
def test_altitude_along_ray_matches_exact(h0):
    t = np.concatenate([[0.0], np.geomspace(1e-3, 2e6, 30)])
    for mu in MUS:
        expected = np.array([exact_altitude(h0, mu, x) for x in t])
        actual = altitude_along_ray(h0, mu, t, R_G)
        assert np.all(np.abs(actual - expected) <= 1e-12 * np.maximum(np.abs(expected), 1.0))


def test_altitude_test_catches_cancellation():
    """The naive r(t) − R_g misses the tolerance above by ~1000×: the test can fail."""
    h0, mu, t = 2.0, -math.sin(math.radians(0.01)), np.geomspace(1.0, 2e6, 30)
    r0 = R_G + h0
    naive = np.sqrt(r0 * r0 + 2 * r0 * mu * t + t * t) - R_G
    expected = np.array([exact_altitude(h0, mu, x) for x in t])
    assert np.any(np.abs(naive - expected) > 1e-12 * np.maximum(np.abs(expected), 1.0))


@pytest.mark.parametrize("h0", OBSERVERS)
def test_mu_along_ray_matches_exact(h0):
    t = np.geomspace(1e-2, 2e6, 25)
    for mu in MUS:
        with mpmath.workdps(50):
            r0, m = mpmath.mpf(R_G) + mpmath.mpf(h0), mpmath.mpf(mu)
            expected = [float((r0 * m + x) / mpmath.sqrt(r0 * r0 + 2 * r0 * m * x + x * x))
                        for x in map(mpmath.mpf, t)]
        np.testing.assert_allclose(mu_along_ray(h0, mu, t, R_G), expected, rtol=0, atol=1e-14)


def test_mu_along_ray_is_zero_at_tangent_point():
    h0, mu = 10e3, -0.05
    assert mu_along_ray(h0, mu, -(R_G + h0) * mu, R_G) == 0.0


@pytest.mark.parametrize("h0", OBSERVERS)
def test_altitude_of_point_matches_exact(h0):
    """Points on rays in the observer-local frame (+Z zenith) have the altitude of the ray."""
    t = np.geomspace(1e-2, 2e6, 25)
    for mu in MUS:
        direction = np.array([math.sqrt((1 - mu) * (1 + mu)), 0.0, mu])
        points = t[:, None] * direction
        expected = np.array([exact_altitude(h0, mu, x) for x in t])
        actual = altitude_of_point(points, h0, R_G)
        assert np.all(np.abs(actual - expected) <= 1e-12 * np.maximum(np.abs(expected), 1.0) + 1e-12 * t)


def test_functions_broadcast():
    h0 = np.array([[2.0], [1e3]])
    mu = np.array([-1.0, 0.0, 0.5])
    assert altitude_along_ray(h0, mu, 10.0, R_G).shape == (2, 3)
    assert ground_distance(h0, mu, R_G).shape == (2, 3)
    assert all(x.shape == (2, 3) for x in atmosphere_segment(h0, mu, R_G, R_T))
    assert altitude_of_point(np.zeros((4, 5, 3)), 2.0, R_G).shape == (4, 5)


@pytest.mark.parametrize("call, field", [
    (lambda: ground_distance(np.nan, 0.0, R_G), "h0"),
    (lambda: ground_distance(-1.0, 0.0, R_G), "h0"),
    (lambda: ground_distance(2.0, 1.5, R_G), "mu"),
    (lambda: ground_distance(2.0, [0.0, np.nan], R_G), "mu"),
    (lambda: ground_distance(2.0, 0.0, -1.0), "ground_radius"),
    (lambda: altitude_along_ray(2.0, 0.0, -1.0, R_G), "t"),
    (lambda: altitude_along_ray(2.0, 0.0, np.inf, R_G), "t"),
    (lambda: top_distance(2.0, 0.0, R_G, R_G - 1.0), "top_radius"),
    (lambda: sphere_distances(2.0, 0.0, -2 * R_G, R_G), "sphere_altitude"),
    (lambda: altitude_of_point(np.zeros((4, 2)), 2.0, R_G), "p"),
    (lambda: altitude_of_point(np.zeros(3), -5.0, R_G), "observer_altitude"),
    (lambda: horizon_dip("high", R_G), "h0"),
])
def test_bad_input_names_the_field(call, field):
    with pytest.raises(InputError) as error:
        call()
    assert error.value.field == field


def _stacked(value) -> np.ndarray:
    """A kernel's result (an array or a tuple of arrays, numpy or Dr.Jit) as one numpy array."""
    return np.stack([np.asarray(x) for x in value]) if isinstance(value, tuple) else np.asarray(value)


def test_the_drjit_kernels_are_the_numpy_ones():
    """The kernels the fast integrator runs in Dr.Jit's float64 give the numpy values (the same code)."""
    from drjit.llvm import Float64

    from skyref.atmosphere.arrays import NUMPY, drjit_namespace
    from skyref.atmosphere.planet import (air_segment, cosine_after, distance_to_rise, ground_hit, line_crossings,
                                          point_altitude, radius_after, rise_after)

    h0, mu = (x.ravel() for x in np.meshgrid(np.array(OBSERVERS), np.array(MUS)))
    t = np.linspace(0.0, 3e5, h0.size)
    r0 = R_G + h0
    cases = [(radius_after, (r0, mu, t)), (rise_after, (r0, mu, t)), (cosine_after, (r0, mu, t)),
             (distance_to_rise, (r0, np.abs(mu), t)), (line_crossings, (h0, mu, 25e3, R_G)),
             (ground_hit, (h0, mu, R_G)), (air_segment, (h0, mu, R_G, R_T - R_G)),
             (point_altitude, (t, -t, mu * t, h0, R_G))]
    for kernel, args in cases:
        jit_args = [Float64(a) if isinstance(a, np.ndarray) else a for a in args]
        np.testing.assert_allclose(_stacked(kernel(drjit_namespace(), *jit_args)), _stacked(kernel(NUMPY, *args)),
                                   rtol=1e-12, atol=1e-9, err_msg=kernel.__name__)
