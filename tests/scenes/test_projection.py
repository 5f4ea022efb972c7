import math

import drjit as dr
import numpy as np
import pytest

from skyref.atmosphere.arrays import NUMPY, drjit_namespace
from skyref.errors import InputError
from skyref.scenes.projection import (Directions, Fisheye, LatLong, Perspective, pixel_directions, pixel_grid,
                                      pixel_solid_angles, projection, sky_scanner_directions)

RNG = np.random.default_rng(7)
#: float32 precision of a unit vector or a film position after a few float32 operations
#: (φ = 2πu alone carries 2π·2⁻²⁴ ≈ 4e-7): 1e-6 is about 17 float32 ulps of 1.
FLOAT32_TOLERANCE = 1e-6


def random_directions(n: int, upper: bool = False) -> np.ndarray:
    d = RNG.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    if upper:
        d[:, 2] = np.abs(d[:, 2])
    return d


def components(d: np.ndarray) -> tuple:
    return d[:, 0], d[:, 1], d[:, 2]


def elevation_azimuth(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.arcsin(d[..., 2]), np.mod(np.arctan2(d[..., 1], d[..., 0]), 2 * math.pi)


@pytest.mark.parametrize("grid", [LatLong(16, 8), Fisheye(12, 10)])
def test_direction_to_film_to_direction_round_trips(grid):
    d = random_directions(1000, upper=isinstance(grid, Fisheye))
    back, sky = grid.direction(NUMPY, *grid.film_position(NUMPY, components(d)))
    assert np.all(sky)
    np.testing.assert_allclose(np.stack(back, axis=-1), d, rtol=0, atol=1e-12)


def test_film_to_direction_to_film_round_trips():
    latlong, fisheye = LatLong(16, 8), Fisheye(12, 10)
    u, v = RNG.uniform(1e-6, 1 - 1e-6, size=(2, 1000))
    d, _ = latlong.direction(NUMPY, u, v)
    np.testing.assert_allclose(latlong.film_position(NUMPY, d), (u, v), rtol=0, atol=1e-12)
    right, up = fisheye.offset(u, v)
    inside = np.hypot(right, up) < 1
    d, _ = fisheye.direction(NUMPY, u[inside], v[inside])
    np.testing.assert_allclose(fisheye.film_position(NUMPY, d), (u[inside], v[inside]), rtol=0, atol=1e-12)


def test_latlong_pixel_centres_have_the_stated_elevations_and_azimuths():
    width, height = 8, 4
    d, mask = pixel_directions({"projection": "latlong", "width": width, "height": height})
    elevation, azimuth = elevation_azimuth(d)
    x, y = np.meshgrid(np.arange(width), np.arange(height))
    np.testing.assert_allclose(elevation, math.pi / 2 - math.pi * (y + 0.5) / height, rtol=0, atol=1e-12)
    np.testing.assert_allclose(azimuth, 2 * math.pi * (x + 0.5) / width, rtol=0, atol=1e-12)
    assert d.shape == (height, width, 3) and mask.all()


def test_latlong_edges_are_azimuth_zero_left_zenith_top_nadir_bottom():
    grid = LatLong(8, 4)
    d, _ = grid.direction(NUMPY, np.array([0.0, 0.25, 0.5, 0.25]), np.array([0.5, 0.5, 0.0, 1.0]))
    np.testing.assert_allclose(np.stack(d, axis=-1), [[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, -1]],
                               atol=1e-15)


def test_fisheye_zenith_is_the_centre_and_the_horizon_the_inscribed_circle():
    grid = Fisheye(12, 10)  # horizon radius 5 pixels: 5/12 of the width, 1/2 of the height
    u = np.array([0.5, 0.5 + 5 / 12, 0.5, 0.5 - 5 / 12, 0.5, 0.5 + 2.5 / 12])
    v = np.array([0.5, 0.5, 0.0, 0.5, 1.0, 0.5])
    d, sky = grid.direction(NUMPY, u, v)
    expected = [[0, 0, 1], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0],
                [math.sqrt(0.5), 0, math.sqrt(0.5)]]  # equidistant: half way out is 45°
    np.testing.assert_allclose(np.stack(d, axis=-1), expected, atol=1e-15)
    assert sky[0] and sky[-1]  # on the circle itself, rounding decides


def test_fisheye_mask_is_the_pixel_centres_inside_the_circle_and_nan_outside():
    width, height = 12, 10
    d, mask = pixel_directions({"projection": "fisheye", "width": width, "height": height})
    x, y = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    np.testing.assert_array_equal(mask, np.hypot(x - width / 2, y - height / 2) <= 5)
    assert np.all(np.isnan(d[~mask])) and not np.any(np.isnan(d[mask]))
    np.testing.assert_allclose(np.linalg.norm(d[mask], axis=-1), 1, atol=1e-15)
    assert np.all(d[mask][:, 2] >= 0)


def test_fisheye_beyond_the_circle_is_the_horizon_at_the_same_azimuth():
    (x, y, z), sky = Fisheye(10, 10).direction(NUMPY, np.array([0.97]), np.array([0.03]))
    assert not sky[0] and z[0] == pytest.approx(0, abs=1e-15)
    assert math.atan2(y[0], x[0]) == pytest.approx(math.pi / 4)


def test_directions_pixels_are_the_listed_directions_normalised():
    listed = [[0, 0, 2], [3, 4, 0], [-1, -1, -1]]
    d, mask = pixel_directions({"projection": "directions", "directions": listed, "width": 3, "height": 1})
    np.testing.assert_allclose(d[0], [[0, 0, 1], [0.6, 0.8, 0], [-1 / math.sqrt(3)] * 3], atol=1e-15)
    assert d.shape == (1, 3, 3) and mask.all()


def test_directions_film_position_is_the_nearest_listed_direction():
    grid = Directions(sky_scanner_directions())
    nearby = grid.directions + 0.01 * random_directions(len(grid.directions))
    u, v = grid.film_position(NUMPY, components(nearby))
    np.testing.assert_allclose(u, (np.arange(grid.width) + 0.5) / grid.width, atol=1e-15)
    assert np.all(v == 0.5)


def test_sky_scanner_is_nine_elevation_bands_by_nine_azimuths():
    d = sky_scanner_directions()
    elevation, azimuth = elevation_azimuth(d)
    np.testing.assert_allclose(elevation, np.repeat(np.radians(np.arange(5, 90, 10)), 9), atol=1e-12)
    np.testing.assert_allclose(azimuth, np.tile(np.radians(np.arange(0, 360, 40)), 9), atol=1e-12)
    assert sky_scanner_directions(2, 3).shape == (6, 3)


def test_latlong_solid_angles_are_exact_rows_summing_to_4_pi():
    omega = pixel_solid_angles({"projection": "latlong", "width": 6, "height": 3})
    band = 2 * math.pi * (math.sin(math.pi / 2) - math.sin(math.pi / 6)) / 6  # top row: 90°..30°
    np.testing.assert_allclose(omega[0], band, rtol=1e-14)
    assert omega.sum() == pytest.approx(4 * math.pi, rel=1e-14)


def test_fisheye_solid_angle_density_is_the_jacobian_of_the_map():
    grid, h = Fisheye(12, 10), 1e-6
    u, v = RNG.uniform(0.1, 0.9, size=(2, 200))
    inside = np.hypot(*grid.offset(u, v)) < 0.99
    u, v = u[inside], v[inside]

    def d(du, dv):
        return np.stack(grid.direction(NUMPY, u + du, v + dv)[0], axis=-1)

    d_u, d_v = (d(h, 0) - d(-h, 0)) / (2 * h), (d(0, h) - d(0, -h)) / (2 * h)
    per_pixel_squared = np.linalg.norm(np.cross(d_u, d_v), axis=-1) / (grid.width * grid.height)
    np.testing.assert_allclose(grid.solid_angle_density(u, v), per_pixel_squared, rtol=1e-7)


@pytest.mark.parametrize("width, height", [(64, 64), (64, 48), (31, 31)])
def test_fisheye_solid_angles_sum_to_2_pi_less_the_rim_slivers(width, height):
    omega = pixel_solid_angles({"projection": "fisheye", "width": width, "height": height})
    _, mask = pixel_directions({"projection": "fisheye", "width": width, "height": height})
    radius = min(width, height) / 2
    # Sky outside the mask lies within half a pixel diagonal of the horizon: elevations
    # below (π/2)·(√2/2)/radius. The midpoint rule adds a far smaller error.
    rim = 2 * math.pi * math.sin(math.pi / 2 * math.sqrt(0.5) / radius)
    assert 2 * math.pi - rim < omega[mask].sum() < 2 * math.pi + 1e-3
    assert np.all(omega[~mask] == 0) and np.all(omega[mask] > 0)


@pytest.mark.parametrize("grid", [LatLong(16, 8), Fisheye(12, 10), Directions(sky_scanner_directions())])
def test_numpy_and_drjit_evaluate_the_same_mapping(grid):
    Float = dr.llvm.Float
    u, v = RNG.uniform(0, 1, size=(2, 1000)).astype(np.float32)
    d_np, sky_np = grid.direction(NUMPY, u.astype(np.float64), v.astype(np.float64))
    d_dr, sky_dr = grid.direction(drjit_namespace(), Float(u), Float(v))
    np.testing.assert_allclose(np.stack([np.array(c) for c in d_dr], -1), np.stack(d_np, -1),
                               rtol=0, atol=FLOAT32_TOLERANCE)
    np.testing.assert_array_equal(np.broadcast_to(np.array(sky_dr), u.shape), np.broadcast_to(sky_np, u.shape))

    d = random_directions(1000).astype(np.float32)
    film_np = grid.film_position(NUMPY, components(d.astype(np.float64)))
    film_dr = grid.film_position(drjit_namespace(), tuple(Float(c) for c in components(d)))
    np.testing.assert_allclose([np.array(c) for c in film_dr], film_np, rtol=0, atol=FLOAT32_TOLERANCE)


@pytest.mark.parametrize("camera, field", [
    ({"projection": "cube", "width": 4, "height": 4}, "projection"),
    ({"projection": "latlong", "width": 0, "height": 4}, "width"),
    ({"projection": "latlong", "width": 4, "height": 2.5}, "height"),
    ({"projection": "fisheye", "width": True, "height": 4}, "width"),
    ({"projection": "fisheye", "width": "8", "height": 4}, "width"),
    ({"projection": "fisheye", "height": 4}, "width"),
    ({"projection": "directions", "directions": [[0, 0, 0]]}, "directions"),
    ({"projection": "directions", "directions": [[0, 0, math.nan]]}, "directions"),
    ({"projection": "directions", "directions": [[0, 1]]}, "directions"),
    ({"projection": "directions", "directions": []}, "directions"),
    ({"projection": "directions", "directions": "up"}, "directions"),
    ({"projection": "directions", "directions": [[0, 0, 1]], "width": 2}, "width"),
    ({"projection": "perspective", "width": 4}, "height"),
    ({"projection": "perspective", "width": 4, "height": 4, "fov_deg": 0.0}, "fov_deg"),
    ({"projection": "perspective", "width": 4, "height": 4, "fov_deg": 180.0}, "fov_deg"),
    ({"projection": "perspective", "width": 4, "height": 4, "fov_deg": "wide"}, "fov_deg"),
    ({"projection": "perspective", "width": 4, "height": 4, "azimuth_deg": math.inf}, "azimuth_deg"),
    ({"projection": "perspective", "width": 4, "height": 4, "elevation_deg": 90.5}, "elevation_deg"),
])
def test_bad_camera_metadata_raises_input_error_naming_the_field(camera, field):
    with pytest.raises(InputError) as error:
        pixel_directions(camera)
    assert error.value.field == field


def test_directions_have_no_pixel_solid_angle_and_scanner_sizes_are_checked():
    with pytest.raises(InputError):
        pixel_solid_angles({"projection": "directions", "directions": [[0, 0, 1]]})
    with pytest.raises(InputError):
        sky_scanner_directions(0, 9)


def test_projection_reads_the_camera_metadata():
    assert projection({"projection": "fisheye", "width": 8, "height": 6}) == Fisheye(8, 6)
    assert projection({"projection": "latlong", "width": 8, "height": 4}) == LatLong(8, 4)
    assert projection({"projection": "perspective", "width": 8, "height": 4}) == Perspective(8, 4)
    camera = {"projection": "perspective", "width": 8, "height": 4, "fov_deg": 40, "azimuth_deg": -30,
              "elevation_deg": 10}
    assert projection(camera) == Perspective(8, 4, math.radians(40), math.radians(-30), math.radians(10))


#: A perspective view that is neither square nor level nor along +X.
PERSPECTIVE = Perspective(16, 10, math.radians(70.0), math.radians(30.0), math.radians(-20.0))


def test_perspective_film_to_direction_to_film_round_trips():
    u, v = RNG.uniform(0, 1, size=(2, 1000))
    d, valid = PERSPECTIVE.direction(NUMPY, u, v)
    assert valid is True
    np.testing.assert_allclose(np.linalg.norm(np.stack(d, -1), axis=-1), 1, atol=1e-15)
    np.testing.assert_allclose(PERSPECTIVE.film_position(NUMPY, d), (u, v), rtol=0, atol=1e-12)


def test_perspective_direction_to_film_to_direction_round_trips_ahead_and_marks_behind():
    d = random_directions(1000)
    forward = np.array(PERSPECTIVE.axes()[0])
    ahead = d @ forward > 0.05   # the pinhole map extends beyond the film to every direction ahead
    u, v = PERSPECTIVE.film_position(NUMPY, components(d))
    back, _ = PERSPECTIVE.direction(NUMPY, u[ahead], v[ahead])
    np.testing.assert_allclose(np.stack(back, -1), d[ahead], rtol=0, atol=1e-12)
    behind = d @ forward <= 0
    assert np.all(u[behind] == -1) and np.all(v[behind] == -1)


def test_perspective_looks_along_its_axis_with_the_horizontal_field_of_view_and_right_toward_minus_y():
    grid = Perspective(8, 4, math.radians(60.0), 0.0, 0.0)
    d, _ = grid.direction(NUMPY, np.array([0.5, 1.0, 0.0, 0.5]), np.array([0.5, 0.5, 0.5, 0.0]))
    top = math.atan(math.tan(math.radians(30.0)) / 2)   # square pixels: half as high as wide on the film
    np.testing.assert_allclose(np.stack(d, -1), [[1, 0, 0], [math.cos(math.pi / 6), -0.5, 0],
                                                 [math.cos(math.pi / 6), 0.5, 0], [math.cos(top), 0, math.sin(top)]],
                               atol=1e-15)
    forward, right, up = PERSPECTIVE.axes()
    np.testing.assert_allclose(forward, [math.cos(math.radians(-20)) * math.cos(math.radians(30)),
                                         math.cos(math.radians(-20)) * math.sin(math.radians(30)),
                                         math.sin(math.radians(-20))], atol=1e-15)
    assert right[2] == 0 and up[2] > 0 and abs(np.dot(up, forward)) < 1e-15


def test_perspective_solid_angles_are_the_jacobian_and_sum_to_the_frustum():
    """Each pixel's solid angle against the midpoint rule on the finite-difference Jacobian
    |∂d/∂u × ∂d/∂v|, and their sum against the pyramid's 4·asin(sin(α/2)·sin(β/2))."""
    omega = PERSPECTIVE.solid_angles()
    n, h = 16, 1e-6
    total = np.zeros_like(omega)
    for dy in (np.arange(n) + 0.5) / n:
        for dx in (np.arange(n) + 0.5) / n:
            u, v = pixel_grid(PERSPECTIVE.width, PERSPECTIVE.height, dx, dy)

            def d(du, dv):
                return np.stack(PERSPECTIVE.direction(NUMPY, u + du, v + dv)[0], axis=-1)

            d_u, d_v = (d(h, 0) - d(-h, 0)) / (2 * h), (d(0, h) - d(0, -h)) / (2 * h)
            total += np.linalg.norm(np.cross(d_u, d_v), axis=-1) / (PERSPECTIVE.width * PERSPECTIVE.height)
    np.testing.assert_allclose(omega, total / n ** 2, rtol=1e-4)
    alpha = PERSPECTIVE.fov
    beta = 2 * math.atan(math.tan(alpha / 2) * PERSPECTIVE.height / PERSPECTIVE.width)
    assert omega.sum() == pytest.approx(4 * math.asin(math.sin(alpha / 2) * math.sin(beta / 2)), rel=1e-13)
    assert pixel_solid_angles({"projection": "perspective", "width": 16, "height": 10, "fov_deg": 70.0,
                               "azimuth_deg": 30.0, "elevation_deg": -20.0}).sum() == pytest.approx(omega.sum())


def test_perspective_numpy_and_drjit_evaluate_the_same_mapping_on_the_film():
    Float = dr.llvm.Float
    u, v = RNG.uniform(0, 1, size=(2, 1000)).astype(np.float32)
    d_np, _ = PERSPECTIVE.direction(NUMPY, u.astype(np.float64), v.astype(np.float64))
    d_dr, _ = PERSPECTIVE.direction(drjit_namespace(), Float(u), Float(v))
    np.testing.assert_allclose(np.stack([np.array(c) for c in d_dr], -1), np.stack(d_np, -1),
                               rtol=0, atol=FLOAT32_TOLERANCE)
    d = np.stack(d_np, -1).astype(np.float32)
    film_dr = PERSPECTIVE.film_position(drjit_namespace(), tuple(Float(c) for c in components(d)))
    np.testing.assert_allclose([np.array(c) for c in film_dr], (u, v), rtol=0, atol=FLOAT32_TOLERANCE)
