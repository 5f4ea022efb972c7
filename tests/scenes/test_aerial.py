"""The aerial scenes (scenes/aerial.py): the distance ladder's layout and visibility, the terrain's
determinism and heights, the default views (their framing, what they see by float64 ray casting,
the CLI's defaults) and the convergence measure, the float32 Mitsuba meshes against float64 ray
casting, a smoke render, and the Case's ``scene`` field."""

from __future__ import annotations

import math

import mitsuba as mi
import numpy as np
import pytest

from skyref.atmosphere import load_atmosphere
from skyref.atmosphere.optical_depth import sun_transmittance
from skyref.atmosphere.planet import horizon_dip
from skyref.errors import InputError
from skyref.plugins import use_mode
from skyref.plugins.fast import aov_names
from skyref.plugins.sensors import sensor_properties
from skyref.scenes import aerial
from skyref.scenes.case import AERIAL_SCENES, Case
from skyref.atmosphere.arrays import NUMPY, drjit_namespace
from skyref.scenes.projection import Perspective, pixel_directions, pixel_grid, projection
from skyref.scenes.sky import sky_scene

EARTH = load_atmosphere("earth-bruneton")
R = EARTH.ground_radius
ALTITUDES = [2.0, 100.0, 1e3, 3e3, 10e3]


def case_at(altitude: float, scene: str = "distance-ladder", **kwargs) -> Case:
    return Case(EARTH, math.radians(15.0), math.radians(180.0), observer_altitude=altitude, scene=scene, **kwargs)


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle [rad] between vectors (..., 3), accurate at small angles."""
    a, b = unit(a), unit(b)
    return 2 * np.arctan2(np.linalg.norm(a - b, axis=-1), np.linalg.norm(a + b, axis=-1))


def ground_hit(altitude: float, d: np.ndarray) -> np.ndarray:
    """Distance [m] along unit rays (n, 3) from the observer to the float64 ground sphere, inf if none."""
    q = np.array([0.0, 0.0, R + altitude])
    tstar = -(d @ q)
    closest2 = np.sum((q + tstar[:, None] * d) ** 2, axis=-1)
    t = tstar - np.sqrt(np.maximum(R * R - closest2, 0.0))
    return np.where((closest2 < R * R) & (t > 0), t, np.inf)


def ray_cast(vertices: np.ndarray, faces: np.ndarray, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(t, triangle) of the nearest hit of rays (n, 3) from the origin on the triangles, float64
    Möller–Trumbore on both faces; inf and −1 where none. Broad phase: a ray from the origin meets
    only triangles whose azimuth interval holds its azimuth (the triangles here never straddle the
    z axis or azimuth ±180°)."""
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    vertex_azimuth = np.arctan2(vertices[:, 1], vertices[:, 0])[faces]
    low, high = vertex_azimuth.min(1), vertex_azimuth.max(1)
    assert np.all(high - low < math.pi)
    order = np.argsort(low)
    sorted_low, widest = low[order], (high - low).max()
    t_best, best = np.full(len(directions), np.inf), np.full(len(directions), -1)
    for i, d in enumerate(directions):
        phi = math.atan2(d[1], d[0])
        k = order[np.searchsorted(sorted_low, phi - widest):np.searchsorted(sorted_low, phi, side="right")]
        k = k[high[k] >= phi]
        e1, e2 = b[k] - a[k], c[k] - a[k]
        p = np.cross(d, e2)
        det = np.sum(e1 * p, axis=1)
        inv = 1.0 / np.where(det != 0, det, np.inf)
        s = -a[k]
        u = np.sum(s * p, axis=1) * inv
        q = np.cross(s, e1)
        v = (q @ d) * inv
        t = np.sum(e2 * q, axis=1) * inv
        t = np.where((det != 0) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0), t, np.inf)
        if len(t) and np.isfinite(t.min()):
            t_best[i], best[i] = t.min(), k[np.argmin(t)]
    return t_best, best


def mitsuba_cast(shapes: dict, directions32: np.ndarray):
    """(t, triangle, hit point (n, 3)) from Mitsuba's float32 ray_intersect of rays from the origin."""
    scene = mi.load_dict({"type": "scene", **shapes})
    zero = mi.Float(np.zeros(len(directions32), dtype=np.float32))
    ray = mi.Ray3f(mi.Point3f(zero, zero, zero), mi.Vector3f(*(mi.Float(c) for c in directions32.T)))
    si = scene.ray_intersect(ray)
    valid = np.array(si.is_valid())
    return (np.where(valid, np.array(si.t, dtype=np.float64), np.inf), np.where(valid, np.array(si.prim_index), -1),
            np.array(si.p, dtype=np.float64).T)


def panel_samples(panel: aerial.Panel, n: int = 5, inset: float = 0.9) -> np.ndarray:
    """Points (n², 3) [m] on a panel, an n × n grid over ``inset`` of its side."""
    x, y = np.meshgrid(*(np.linspace(-inset, inset, n),) * 2)
    return panel.centre + panel.half_side * (x.reshape(-1, 1) * panel.right + y.reshape(-1, 1) * panel.up)


# -- the distance ladder ----------------------------------------------------------------------
@pytest.mark.parametrize("altitude", ALTITUDES)
def test_ladder_panels_have_their_distances_albedos_and_equal_angles(altitude):
    panels = aerial.ladder_panels(case_at(altitude))
    assert [(p.distance, p.albedo) for p in panels] == [(d, a) for d in aerial.LADDER_DISTANCES
                                                        for a in aerial.LADDER_ALBEDOS]
    for p in panels:
        corners = p.corners
        # Facing the observer: the centre's line of sight is the normal; edge to edge through the
        # centre (both ways) the panel subtends PANEL_ANGLE.
        np.testing.assert_allclose(np.cross(corners[1] - corners[0], corners[2] - corners[1]) @ unit(p.centre),
                                   -(2 * p.half_side) ** 2, rtol=1e-12)
        edges = [(corners[0] + corners[3]) / 2, (corners[1] + corners[2]) / 2,
                 (corners[0] + corners[1]) / 2, (corners[2] + corners[3]) / 2]
        assert angle_between(edges[0], edges[1]) == pytest.approx(aerial.PANEL_ANGLE, rel=1e-12)
        assert angle_between(edges[2], edges[3]) == pytest.approx(aerial.PANEL_ANGLE, rel=1e-12)
    for k in range(len(aerial.LADDER_DISTANCES)):
        column = panels[4 * k:4 * k + 4]
        for left, right in zip(column[:-1], column[1:]):   # neighbours share their vertical edge
            np.testing.assert_allclose(left.corners[[1, 2]], right.corners[[0, 3]], rtol=0, atol=1e-6)
        ranges = [p.slant_range for p in column]
        assert max(ranges) - min(ranges) < 1e-6 * ranges[0]


@pytest.mark.parametrize("altitude", ALTITUDES)
def test_ladder_columns_stand_on_the_ground_or_are_lifted_beyond_the_horizon(altitude):
    panels = aerial.ladder_panels(case_at(altitude))
    horizon = R * float(horizon_dip(altitude, R))
    for k, distance in enumerate(aerial.LADDER_DISTANCES):
        column = panels[4 * k:4 * k + 4]
        assert (column[0].lift > 0) == (distance >= horizon)
        heights = aerial.heights_above_ground(R, altitude, np.concatenate([p.corners for p in column]))
        assert heights.min() == pytest.approx(column[0].lift, abs=5e-3)
        # The foot, at the middle of the column, is at the column's ground distance along the ground.
        foot = (column[1].corners[1] + column[2].corners[0]) / 2
        along = R * math.atan2(math.hypot(foot[0], foot[1]), R + altitude + foot[2])
        assert along == pytest.approx(distance, rel=1e-3)
    if altitude == 2.0:   # the horizon is 5 km away: the columns from 10 km on are lifted
        assert sum(p.lift > 0 for p in panels) == 16


@pytest.mark.parametrize("altitude", ALTITUDES)
def test_every_ladder_panel_is_seen_whole_above_the_horizon_and_unhidden(altitude):
    """Rays to 25 points on each panel (90 % of its side) meet the float64 ground sphere only beyond
    the point, and no other panel; a lifted panel is seen wholly above the horizon (the others,
    nearer than the horizon, may be seen against the ground)."""
    panels = aerial.ladder_panels(case_at(altitude))
    dip = float(horizon_dip(altitude, R))
    for i, p in enumerate(panels):
        points = panel_samples(p)
        d = unit(points)
        assert np.all(ground_hit(altitude, d) > np.linalg.norm(points, axis=1))
        assert np.all(aerial.panel_index(panels, d) == i)
        assert np.all(sum(aerial.panel_index([other], d) == 0 for other in panels) == 1)
        if p.lift > 0:
            elevations = np.arcsin(unit(p.corners)[:, 2])
            assert elevations.min() > -dip + 0.9 * aerial.HORIZON_CLEARANCE


def test_panel_index_marks_the_pixels_of_each_panel():
    panels = aerial.ladder_panels(case_at(2.0))
    d, _ = pixel_directions({"projection": "perspective", "width": 512, "height": 64, "fov_deg": 60.0,
                             "elevation_deg": 0.0})
    index = aerial.panel_index(panels, d)
    assert set(np.unique(index)) == set(range(-1, len(panels)))
    assert aerial.panel_index(panels, unit(panels[5].centre)) == 5


def test_ladder_metadata_is_json_ready():
    record = aerial.ladder_panels(case_at(2.0))[-1].to_dict()
    assert record["albedo"] == 0.9 and record["ground_distance_m"] == 100e3 and record["lift_m"] > 700
    assert record["angular_size_deg"] == pytest.approx(1.5) and len(record["direction"]) == 3


# -- the terrain ------------------------------------------------------------------------------
def test_terrain_is_deterministic_from_foothills_to_peaks_of_1_to_4_km_over_2_to_150_km():
    heights = aerial.terrain_heights()
    np.testing.assert_array_equal(heights, aerial.terrain_heights(aerial.TERRAIN_SEED))
    assert not np.array_equal(heights, aerial.terrain_heights(aerial.TERRAIN_SEED + 1))
    distance, azimuth = aerial.terrain_grid()
    assert (distance[0], distance[-1]) == aerial.TERRAIN_RANGE == (2e3, 150e3)
    envelope = aerial.terrain_envelope(distance)[:, None]
    assert heights.min() == pytest.approx(-aerial.TERRAIN_BURY) and heights.max() <= 4e3
    assert np.all(heights <= np.maximum(envelope, aerial.TERRAIN_FLOOR) + 1e-9)
    assert 300 < heights[distance < 5e3].max() < heights[distance < 10e3].max() < 1e3   # foothills rising
    for near, far in [(20e3, 50e3), (50e3, 100e3), (100e3, 150e3)]:   # peaks of 1–4 km at every distance
        assert 1e3 < heights[(distance >= near) & (distance < far)].max() < 4e3
    assert heights[distance > 100e3].max() > 3e3
    near_edge, far_edge, side_edge = aerial.TERRAIN_EDGES   # inside the edge zones: on the floor or above
    rings = (distance >= 2e3 + near_edge) & (distance <= 150e3 - far_edge)
    spokes = np.abs(azimuth - aerial.TERRAIN_AZIMUTH) <= aerial.TERRAIN_HALF_WIDTH - side_edge
    assert heights[np.ix_(rings, spokes)].min() >= aerial.TERRAIN_FLOOR - 1e-9


def test_the_default_observer_sees_the_envelope_top_rise_with_distance():
    """From the terrain's default observer (2 km up), 0.7 of the envelope (about the highest the
    noise reaches) is seen at elevations that rise with distance out to beyond 100 km and stay
    within 0.05° of their highest to the far edge, so the farther ranges show over the nearer."""
    distance, _ = aerial.terrain_grid()
    altitude = aerial.DEFAULT_VIEWS["terrain"].altitude
    x, _, z = aerial.surface_points(R, altitude, distance, 0.0, 0.7 * aerial.terrain_envelope(distance)).T
    elevation = np.degrees(np.arctan2(z, x))
    highest = np.argmax(elevation)
    assert distance[highest] > 100e3 and np.all(np.diff(elevation[:highest + 1]) > 0)
    assert elevation[highest] - elevation[highest:].min() < 0.05
    assert elevation[np.searchsorted(distance, 5e3)] < -15   # the near foothills well below


def test_terrain_mesh_is_deterministic_curved_with_the_planet_and_faces_up():
    vertices, normals, faces = aerial.terrain_mesh(R, 2.0)
    again, _, _ = aerial.terrain_mesh(R, 2.0)
    np.testing.assert_array_equal(vertices, again)
    assert len(faces) <= 500_000 and faces.max() == len(vertices) - 1
    np.testing.assert_allclose(aerial.heights_above_ground(R, 2.0, vertices), aerial.terrain_heights().ravel(),
                               rtol=0, atol=1e-6)
    up = unit(vertices + [0.0, 0.0, R + 2.0])
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1, atol=1e-12)
    assert np.all(np.sum(normals * up, axis=1) > 0)
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    assert np.all(np.sum(np.cross(b - a, c - a) * up[faces[:, 0]], axis=1) > 0)


def test_terrain_reflectance_is_the_table_at_the_rgb_wavelengths():
    spectrum = aerial.terrain_reflectance(case_at(2.0, "terrain"))
    assert spectrum["type"] == "rgb"
    np.testing.assert_allclose(spectrum["value"], [0.17 + 0.6 * 0.03, 0.12, 0.06 + 80 / 90 * 0.02])
    assert aerial.terrain_reflectance(case_at(2.0, "terrain", mode="spectral"))["type"] == "irregular"


# -- the default views ------------------------------------------------------------------------------
def terrain_camera(altitude: float, width: int = 64, height: int = 32) -> dict:
    """The terrain's default perspective camera for an observer at ``altitude`` [m]."""
    return {"projection": "perspective", "width": width, "height": height,
            **aerial.DEFAULT_VIEWS["terrain"].camera(R, altitude, height / width)}


def test_the_default_camera_keeps_the_horizon_in_place_and_the_plain_out_of_view():
    """The terrain's horizon is on the same film row from 2 km and from 10 km, 40 % from the top;
    from 2 m (where that framing would show the empty plain short of the range) the camera tilts
    up until the frame's lower edge sees the ground at the range's near edge."""
    rows = []
    for altitude in (2e3, 10e3):
        grid = projection(terrain_camera(altitude))
        dip = float(horizon_dip(altitude, R))
        azimuth = math.radians(aerial.DEFAULT_VIEWS["terrain"].azimuth_deg)
        horizon = [math.cos(dip) * math.cos(azimuth), math.cos(dip) * math.sin(azimuth), -math.sin(dip)]
        rows.append(grid.film_position(NUMPY, horizon)[1])
    assert rows[0] == pytest.approx(rows[1], abs=1e-12) and rows[0] == pytest.approx(0.4, abs=0.01)
    grid = projection(terrain_camera(2.0))
    lowest = grid.direction(NUMPY, 0.5, 1.0)[0]
    edge = aerial.surface_points(R, 2.0, aerial.TERRAIN_RANGE[0], 0.0, 0.0)
    assert math.asin(lowest[2]) == pytest.approx(math.atan2(edge[2], edge[0]), abs=1e-12)
    assert aerial.DEFAULT_VIEWS["distance-ladder"].camera(R, 2.0, 0.5)["elevation_deg"] == pytest.approx(
        0.8 - math.degrees(float(horizon_dip(2.0, R))))


def view_fractions(altitude: float) -> dict[str, float]:
    """Fractions of the pixels of the terrain's default 64 × 32 view, from a float64 ray cast at
    the pixel centres: "sky", "ground" (the ground sphere first) and the terrain by ground distance."""
    d, _ = pixel_directions(terrain_camera(altitude))
    d = d.reshape(-1, 3)
    vertices, _, faces = aerial.terrain_mesh(R, altitude)
    t, _ = ray_cast(vertices, faces, d)
    ground = ground_hit(altitude, d)
    terrain = t < ground
    p = np.where(terrain, t, 0.0)[:, None] * d
    distance = np.where(terrain, R * np.arctan2(np.hypot(p[:, 0], p[:, 1]), R + altitude + p[:, 2]), np.nan)
    fractions = {"sky": float(np.mean(~terrain & np.isinf(ground))),
                 "ground": float(np.mean(~terrain & np.isfinite(ground)))}
    for near, far in [(2e3, 10e3), (10e3, 50e3), (50e3, 100e3), (100e3, 150e3)]:
        fractions[f"{near / 1e3:g}-{far / 1e3:g} km"] = float(np.mean((distance >= near) & (distance < far)))
    return fractions


@pytest.mark.parametrize("altitude, least", [
    (2e3, {"sky": 0.3, "2-10 km": 0.1, "10-50 km": 0.3, "50-100 km": 0.03, "100-150 km": 0.005}),
    (10e3, {"sky": 0.3, "10-50 km": 0.1, "50-100 km": 0.1, "100-150 km": 0.03}),
    (2.0, {"sky": 0.5, "2-10 km": 0.15})])
def test_the_default_terrain_view_shows_the_ranges_under_the_sky(altitude, least):
    """By float64 ray casting (measured: from the default 2 km, 35 % sky and the terrain at 2–10,
    10–50, 50–100 and 100–150 km in 20, 39, 5.2 and 1.2 % of the pixels; from 10 km 41 % sky,
    20, 27 and 8.8 % at 10–150 km and 3.4 % ground beyond the range's far edge; from 2 m 81 % sky
    over foothills at 2–10 km, 19 %)."""
    fractions = view_fractions(altitude)
    print(f"h {altitude} m: {fractions}")
    assert all(fractions[name] >= value for name, value in least.items())
    assert fractions["ground"] <= (0.05 if altitude == 10e3 else 0.0)


def test_render_aerial_terrain_defaults_to_the_scene_s_observer_camera_and_samples(monkeypatch, tmp_path):
    """``skyref render aerial --scene terrain`` without --altitude, --width, camera angles or --spp
    asks for the scene's defaults (render_job stubbed: nothing is rendered)."""
    from skyref import cli
    from skyref.scenes import job

    class Planned(Exception):
        pass

    def planned(case, *args, **kwargs):
        raise Planned(case, kwargs["spp"])

    monkeypatch.setattr(job, "render_job", planned)
    command = ["render", "aerial", "--scene", "terrain", "--atmosphere", "earth-bruneton", "--sun-elevation", "15",
               "--output", str(tmp_path / "terrain.exr")]
    defaults = aerial.DEFAULT_VIEWS["terrain"]
    for extra, altitude in (([], defaults.altitude), (["--altitude", "2"], 2.0)):
        with pytest.raises(Planned) as planned_render:
            cli.main(command + extra)
        case, spp = planned_render.value.args
        assert case.observer_altitude == altitude and spp == defaults.spp == 2048
        assert case.camera == {"projection": "perspective", "width": 160, "height": 80,
                               **defaults.camera(R, altitude, 0.5)}


def test_median_relative_errors_by_pixel_group_and_the_convergence_verdict():
    depth = np.array([[[1e3], [np.inf]], [[2e3], [np.inf]]])
    radiance = np.ones((2, 2, 3))
    stderr = np.full((2, 2, 3), 0.01)
    stderr[:, 1] = 0.03   # the sky
    surface = (np.full((2, 2, 3), 0.5), np.full((2, 2, 3), 0.01))
    inscatter = (np.zeros((2, 2, 3)), np.zeros((2, 2, 3)))
    aovs = {"depth": (depth, np.zeros_like(depth)), "surface": surface, "inscatter": inscatter}
    medians = aerial.median_relative_errors(radiance, stderr, aovs)
    assert set(medians) == set(aerial.CONVERGED)
    np.testing.assert_allclose(medians["surface pixels"], 0.01)
    np.testing.assert_allclose(medians["sky pixels"], 0.03)
    np.testing.assert_allclose(medians["surface AOV"], 0.02)
    assert np.all(np.isinf(medians["inscatter AOV"]))   # a zero mean: no relative precision
    assert not aerial.is_converged(medians)
    del medians["inscatter AOV"]
    medians["sky pixels"] = np.full(3, 0.02)
    assert aerial.is_converged(medians)
    everywhere = {"depth": (np.ones_like(depth), np.zeros_like(depth)), "surface": surface, "inscatter": surface}
    assert set(aerial.median_relative_errors(radiance, stderr, everywhere)) == {"surface pixels", "surface AOV",
                                                                                 "inscatter AOV"}


# -- float32 tracing against float64 -------------------------------------------------------------
def float32_directions(grid: Perspective) -> np.ndarray:
    """The perspective's float32 (Dr.Jit) unit directions (n, 3) at the pixel centres."""
    u, v = (mi.Float(c.ravel().astype(np.float32)) for c in pixel_grid(grid.width, grid.height))
    d, _ = grid.direction(drjit_namespace(), u, v)
    return np.stack([np.array(c) for c in d], axis=-1)


@pytest.mark.parametrize("altitude, fov, elevation", [(2e3, 40.0, terrain_camera(2e3)["elevation_deg"]),
                                                      (10e3, 60.0, -8.0)])
def test_float32_terrain_hits_agree_with_float64_ray_casting(altitude, fov, elevation):
    """Pixel-centre rays of a 96 × 48 perspective view along the terrain's centre line (from 2 km
    the default view): where the float64 cast meets the terrain before the ground sphere,
    Mitsuba's float32 hit is on the same triangle but at edges, its distance within 20 cm (with
    the same float32 ray), its point within 5 cm of the float64 plane (measured: 1.9 cm
    and 7.8 mm from 2 km, hits to 141 km; 2.5 cm and 7.0 mm from 10 km, hits to 147 km)."""
    use_mode("rgb")
    case = case_at(altitude, "terrain")
    vertices, _, faces = aerial.terrain_mesh(R, altitude)
    d32 = float32_directions(Perspective(96, 48, math.radians(fov), aerial.TERRAIN_AZIMUTH, math.radians(elevation)))
    d64 = d32.astype(np.float64)
    t64, tri64 = ray_cast(vertices, faces, d64)
    t32, tri32, p32 = mitsuba_cast(aerial.aerial_shapes("terrain", case), d32)
    seen = np.isfinite(t64) & (t64 < ground_hit(altitude, unit(d64)))
    same = seen & (tri32 == tri64)
    assert seen.sum() > 500 and same.sum() > 0.97 * seen.sum()
    error = np.abs(t32[same] - t64[same])
    a, b, c = (vertices[faces[tri64[same], k]] for k in range(3))
    off_plane = np.abs(np.sum(unit(np.cross(b - a, c - a)) * (p32[same] - a), axis=1))
    far = t64[same] > 100e3
    print(f"h {altitude} m: {same.sum()} hits, {far.sum()} beyond 100 km (to {t64[same].max() / 1e3:.0f} km); "
          f"|Δt| max {error.max():.4f} m (beyond 100 km {error[far].max() if far.any() else 0:.4f} m), "
          f"off-plane max {off_plane.max():.4f} m")
    assert error.max() < 0.2 and off_plane.max() < 0.05
    assert far.sum() > 20


@pytest.mark.parametrize("altitude", [2.0, 10e3])
def test_float32_ladder_hits_agree_with_float64_ray_casting(altitude):
    """Rays to 9 points of every panel: Mitsuba's float32 distance within 5 cm of the float64 one
    (measured: 1 cm at 100 km, about one float32 step of the distance)."""
    use_mode("rgb")
    case = case_at(altitude)
    panels = aerial.ladder_panels(case)
    vertices = np.concatenate([p.corners for p in panels])
    faces = np.concatenate([4 * i + np.array([[0, 1, 2], [0, 2, 3]]) for i in range(len(panels))])
    d32 = unit(np.concatenate([panel_samples(p, 3, 0.8) for p in panels])).astype(np.float32)
    t64, _ = ray_cast(vertices, faces, d32.astype(np.float64))
    t32, _, _ = mitsuba_cast(aerial.aerial_shapes("distance-ladder", case), d32)
    assert np.all(np.isfinite(t64))
    print(f"h {altitude} m: ladder |Δt| max {np.abs(t32 - t64).max():.5f} m to {t64.max() / 1e3:.0f} km")
    assert np.abs(t32 - t64).max() < 0.05


# -- a smoke render -------------------------------------------------------------------------------
def test_the_ladder_renders_lit_panels_with_the_fast_integrator():
    """64 × 32 px, 16 spp, single scattering, sun 15° behind the observer, a 10° view of the
    500 m column: on its panels' inner pixels the surface AOV over a/π·(n·s) is the same for the
    four, the sun's float64 transmittance, and the depth is the distance to the panel."""
    use_mode("rgb")
    panels = aerial.ladder_panels(case_at(2.0))[:4]
    axis = unit(panels[1].corners[1] + panels[1].corners[2])   # the column's middle
    camera = {"projection": "perspective", "width": 64, "height": 32, "fov_deg": 10.0,
              "azimuth_deg": math.degrees(math.atan2(axis[1], axis[0])),
              "elevation_deg": math.degrees(math.asin(axis[2]))}
    case = case_at(2.0, camera=camera)
    scene = sky_scene(case, {"type": "skyref_fast", "max_depth": 2, "aovs": True},
                      aerial.aerial_shapes("distance-ladder", case))
    sensor = mi.load_dict({"type": "skyref_perspective", **sensor_properties(camera),
                           "film": {"type": "hdrfilm", "width": 64, "height": 32, "rfilter": {"type": "box"}},
                           "sampler": {"type": "multijitter", "sample_count": 16}})
    image = np.array(mi.render(scene, sensor=sensor, seed=3), dtype=np.float64)
    names = ["R", "G", "B"] + aov_names()
    surface = image[..., [names.index(f"surface.{c}") for c in "RGB"]]
    depth = image[..., names.index("depth.Z")]
    sun = sun_transmittance(EARTH, case.wavelengths, 2.0, math.sin(case.sun_elevation))
    grid = projection(camera)
    index = [aerial.panel_index(panels, np.stack(grid.direction(NUMPY, *pixel_grid(64, 32, dx, dy))[0], -1))
             for dx in (0, 1) for dy in (0, 1)]   # at the pixels' corners
    for i, p in enumerate(panels):
        inner = np.all([k == i for k in index], axis=0)
        assert inner.sum() >= 20
        lambert = p.albedo / math.pi * (-unit(p.centre) @ case.sun_direction)
        per_lambert = surface[inner].mean(0) / lambert   # the sun's transmittance, the same for all four
        print(f"{p.name}: {inner.sum()} px, surface/(a/π·n·s) {np.round(per_lambert, 5).tolist()}")
        if i == 0:
            reference = per_lambert
        assert np.allclose(per_lambert, reference, rtol=0.01)
        assert np.allclose(per_lambert, sun, rtol=0.02)   # the panels stand 0–13 m high, T_sun is at 2 m
        assert np.allclose(depth[inner], p.slant_range, rtol=0.01)


# -- the Case's scene -------------------------------------------------------------------------------
def test_case_scene_round_trips_and_a_sky_case_has_no_scene_key():
    sky = Case(EARTH, 0.3)
    assert sky.scene is None and "scene" not in sky.to_dict()
    assert Case.from_dict(sky.to_dict()).scene is None
    aerial_case = case_at(2.0, "terrain")
    assert aerial_case.to_dict()["scene"] == "terrain"
    assert Case.from_dict(aerial_case.to_dict()).to_dict() == aerial_case.to_dict()
    with pytest.raises(InputError) as error:
        Case(EARTH, 0.3, scene="city")
    assert error.value.field == "scene"
    with pytest.raises(InputError):
        aerial.aerial_shapes("city", sky)
    assert AERIAL_SCENES == ("distance-ladder", "terrain")


def test_an_aerial_reference_decomposes_and_its_transmittance_is_the_exact_one():
    """A distance-ladder reference (``render_case`` with AOVs, the directions camera at the centre
    of the 0.5, 5 and 50 km panels of albedo 0.5, one sky view): per direction R = surface·T +
    inscatter (T is exact per direction, so this holds for the pass means too), T against the
    float64 transmittance over the AOV's depth to 1e-5, and depth the panel's slant range."""
    from skyref.atmosphere.optical_depth import transmittance
    from skyref.scenes.render import render_case

    use_mode("rgb")
    base = case_at(2.0)
    panels = [p for p in aerial.ladder_panels(base) if p.albedo == 0.5 and p.distance in (500.0, 5e3, 50e3)]
    directions = [unit(p.centre).tolist() for p in panels] + [[0.0, 0.0, 1.0]]
    case = Case(base.atmosphere, math.radians(15.0), math.radians(180.0), 2.0,
                {"projection": "directions", "width": len(directions), "height": 1, "directions": directions},
                scene="distance-ladder")
    rendered = render_case(case, 64, aovs=True, max_depth=4)
    t, s, i = (rendered.aovs[name][0][0] for name in ("transmittance", "surface", "inscatter"))
    depth = rendered.aovs["depth"][0][0, :, 0]
    np.testing.assert_allclose(s * t + i, rendered.radiance[0], rtol=1e-4)
    assert np.all(s[:-1] > 0) and np.all(s[-1] == 0) and np.isinf(depth[-1])
    np.testing.assert_allclose(depth[:-1], [p.slant_range for p in panels], rtol=1e-5)
    mus = np.array(directions)[:-1, 2]
    exact = np.array([transmittance(case.atmosphere, case.wavelengths, 2.0, mu, d) for mu, d in zip(mus, depth[:-1])])
    assert np.all(np.abs(t[:-1] - exact) < 1e-5), (t[:-1], exact)
