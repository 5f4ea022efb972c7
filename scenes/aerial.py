"""Aerial scenes: surfaces seen through the atmosphere, built to be traced in float32 out to 150 km.

Both scenes live in the observer-local frame of ``scenes.sky`` (observer at the origin, +Z
zenith, planet centre c = (0, 0, −(R_g + h_obs))). Every vertex is computed in float64 from
its ground distance s (arc length from the observer's nadir), azimuth φ and height h above
the ground sphere (``surface_points``),

    (ρ cos φ, ρ sin φ, h − h_obs − 2(R_g + h) sin²(s/2R_g)),   ρ = (R_g + h) sin(s/R_g),

free of the cancellation in (R_g + h) cos(s/R_g) − (R_g + h_obs), then stored as float32
relative to the observer, where float32 rounds a coordinate by at most 8 mm out to 150 km.
The ground itself stays the integrator's float64 sphere. Call
``skyref.plugins.use_mode(case.mode)`` before ``aerial_shapes``.

``distance-ladder``
    Square Lambertian panels of the albedos ``LADDER_ALBEDOS`` in one column per ground distance
    of ``LADDER_DISTANCES``. Every panel faces the observer and subtends ``PANEL_ANGLE`` edge to
    edge through its centre. A column is four panels side by side, albedo increasing to the
    right, on a faceted cylinder about the column's up axis through the observer: they share
    their vertical edges and lie at one distance, so they see the same air. Columns are
    ``COLUMN_SPACING`` apart in azimuth, centred on +X, the nearest at the image's left
    (azimuth +24.5°, since +Y is left looking along +X) and the farthest at its right (−24.5°),
    all inside a 60° wide view along +X. A column stands on the ground at its distance (its
    lowest corner on the ground) or, where the ground there is beyond the horizon, is lifted
    straight up until the observer sees its foot ``HORIZON_CLEARANCE`` above the horizon (from
    2 m the columns from 10 km on; from 10 km, none). Seen from high up, the near columns lie
    almost flat, facing up at the observer. ``ladder_panels`` gives each panel's albedo,
    distances and geometry; ``panel_index`` which panel a view direction sees.

``terrain``
    A mountain range on the curved ground, ground distances ``TERRAIN_RANGE`` and azimuths
    within ``TERRAIN_HALF_WIDTH`` of ``TERRAIN_AZIMUTH`` (−Y, so that the default sun, at
    azimuth 0, lights the default view from the left), as one heightfield mesh on a polar grid
    about the nadir (rings spaced in proportion to their distance, so triangles subtend about the
    same angle everywhere). Heights (``terrain_heights``): ridged fractal value noise with a fixed
    seed in log-polar coordinates (so that hills too span about the same angle at every
    distance), scaled by an envelope that rises more slowly than distance (``terrain_envelope``),
    from foothills of a few hundred metres near to peaks of 1 to 3.8 km from 20 km on; standing
    on a ``TERRAIN_FLOOR`` plain (so that it never coincides with the ground sphere) and sinking
    ``TERRAIN_BURY`` below the ground at the grid's edges (so that no edge shows). Lambertian
    with the reflectance ``TERRAIN_REFLECTANCE``; vertex normals from the float64 triangles.
    Its default observer is 2 km up, looking along the range's centre line down over the
    layered ranges to the horizon (``DEFAULT_VIEWS``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from skyref.atmosphere.planet import horizon_dip
from skyref.errors import InputError
from skyref.scenes.case import AERIAL_SCENES, Case

#: Ground distances (m) of the ladder's columns, nearest first.
LADDER_DISTANCES = (500.0, 1e3, 2e3, 5e3, 10e3, 20e3, 50e3, 100e3)
#: The albedos of a column's panels, left to right.
LADDER_ALBEDOS = (0.05, 0.2, 0.5, 0.9)
#: The angle every panel subtends, edge to edge through its centre (rad).
PANEL_ANGLE = math.radians(1.5)
#: Azimuth between neighbouring columns (rad): 4 panels of 1.5° leave 1° of sky between columns.
COLUMN_SPACING = math.radians(7.0)
#: How far above the horizon a lifted column's foot is seen (rad).
HORIZON_CLEARANCE = math.radians(0.05)

#: The terrain's ground distances (m), the azimuth of its centre line (−Y, so that the sun at its
#: default azimuth 0 lights the default view from the left) and its half-width about it (rad).
TERRAIN_RANGE = (2e3, 150e3)
TERRAIN_AZIMUTH = math.radians(-90.0)
TERRAIN_HALF_WIDTH = math.radians(40.0)
#: Rings (ground distances) and spokes (azimuths) of its grid: 2·859·279 = 479,322 triangles,
#: each about 0.5 % of its distance across (10 m at 2 km, 750 m at 150 km).
TERRAIN_RINGS = 860
TERRAIN_SPOKES = 280
#: The height envelope E(s) = TERRAIN_PEAK·(s/s_far)^TERRAIN_POWER [m], the highest the terrain
#: can be at ground distance s (the noise reaches 0.7–0.9 of it): foothills rising to 400 m
#: within 5 km and 700 m within 10 km, peaks of 1 km by 20 km, 1.9, 3.0 and 3.8 km highest in
#: 20–50, 50–100 and 100–150 km. Seen from the default observer (``DEFAULT_VIEWS``, 2 km up),
#: 0.7 of it rises with distance from 19° below the horizontal at 5 km to its highest beyond
#: 100 km and stays within 0.05° of that to the far edge, so the farther ranges show layered
#: over the nearer ones up to the horizon.
TERRAIN_PEAK = 5.4e3
TERRAIN_POWER = 0.7
#: The plain the range stands on, and how deep its edges sink below the ground (m).
TERRAIN_FLOOR = 20.0
TERRAIN_BURY = 50.0
#: Widths (m, m, rad) of the edge zones at the near, the far and the side edges.
TERRAIN_EDGES = (2e3, 10e3, math.radians(5.0))
#: The random seed of the terrain's noise: fixed, so that the terrain is the same in every run.
TERRAIN_SEED = 2026
#: Value-noise octaves: the angle the largest spans seen from the nadir (rad), the count (each
#: half the last), the amplitude ratio of successive octaves.
NOISE_ANGLE = math.radians(14.0)
NOISE_OCTAVES = 6
NOISE_GAIN = 0.5
#: The ridged noise's average r̄ (5–95 %: 0.39–0.85, at most 0.98) maps to the fraction
#: ((r̄ − lo)/(hi − lo))² of the envelope, clipped to [0, 1]: hi = 1 leaves the peaks pointed.
NOISE_RANGE = (0.45, 1.0)
#: Reflectance of the terrain (wavelength nm, reflectance), linear in between: an illustrative
#: dry rock-and-soil curve rising toward the red (not a measurement).
TERRAIN_REFLECTANCE = ((360.0, 0.06), (450.0, 0.08), (550.0, 0.12), (650.0, 0.17), (700.0, 0.20),
                       (830.0, 0.28))


#: Converged: the median over pixels of the relative standard error stderr/|mean| at most these
#: in every channel, of R, G, B over the pixels that see a surface and over those that see sky,
#: and of the surface and inscatter AOVs over the surface pixels (``median_relative_errors``;
#: the terrain's default samples meet it).
CONVERGED = {"surface pixels": 0.02, "sky pixels": 0.02, "surface AOV": 0.03, "inscatter AOV": 0.03}


@dataclass(frozen=True)
class View:
    """A scene's default observer, perspective camera and samples (``skyref render aerial``).

    The camera's axis is set by its elevation above the observer's horizon, which frames the scene
    alike from any altitude, raised where needed so that the frame's lower edge sees no ground
    nearer than ``nearest_ground`` (the empty plain short of the terrain, seen from low down).

    Attributes
    ----------
    altitude : float
        The observer's altitude above the ground (m).
    fov_deg : float
        The camera's horizontal field of view (deg).
    azimuth_deg : float
        The camera's azimuth, from +X toward +Y (deg).
    above_horizon_deg : float
        The elevation of the camera's axis above the observer's horizon (deg).
    nearest_ground : float
        The nearest ground distance the frame's lower edge may see (m).
    width : int
        The film's width (px).
    spp : int
        The samples per pixel that converge it (``CONVERGED``).
    """

    altitude: float
    fov_deg: float
    azimuth_deg: float
    above_horizon_deg: float
    nearest_ground: float
    width: int
    spp: int

    def camera(self, ground_radius: float, observer_altitude: float, aspect: float = 0.5) -> dict[str, float]:
        """The camera's angles for an observer above a ground sphere.

        Parameters
        ----------
        ground_radius : float
            Radius of the ground sphere (m).
        observer_altitude : float
            The observer's altitude above the ground (m), ≥ 0.
        aspect : float, optional
            The film's height/width, dimensionless (default 0.5: the perspective camera's 2:1 film).

        Returns
        -------
        dict of str to float
            ``fov_deg``, ``azimuth_deg`` and ``elevation_deg`` (deg).

        Raises
        ------
        InputError
            If the altitude is negative or not a number.
        """
        dip = float(horizon_dip(observer_altitude, ground_radius))
        half_height = math.atan(math.tan(math.radians(self.fov_deg) / 2) * aspect)
        x, _, z = surface_points(ground_radius, observer_altitude, self.nearest_ground, 0.0, 0.0)
        elevation = max(math.radians(self.above_horizon_deg) - dip, math.atan2(z, x) + half_height)
        return {"fov_deg": self.fov_deg, "azimuth_deg": self.azimuth_deg, "elevation_deg": math.degrees(elevation)}


#: scene → its View: the ladder from 2 m along +X, 256 px wide, 256 spp; the terrain
#: from 2 km up along its centre line, the horizon 40 % from the top of the frame and the ranges
#: filling 65 % of it, 160 × 80 px at 2048 spp, which meets ``CONVERGED`` with a margin.
DEFAULT_VIEWS = {"distance-ladder": View(2.0, 60.0, 0.0, 0.8, 0.0, 256, 256),
                 "terrain": View(2e3, 40.0, math.degrees(TERRAIN_AZIMUTH), -2.0, TERRAIN_RANGE[0], 160, 2048)}


def median_relative_errors(radiance: np.ndarray, stderr: np.ndarray,
                           aovs: dict[str, tuple[np.ndarray, np.ndarray]]) -> dict[str, np.ndarray]:
    """Medians over pixels of the relative standard error stderr/|mean| per channel.

    By the names of ``CONVERGED`` (a group without pixels left out): of the radiance over the
    surface pixels (a finite ``depth`` AOV) and the sky pixels, of the surface and inscatter AOVs
    over the surface pixels; a zero mean counts as an infinite error.

    Parameters
    ----------
    radiance : numpy.ndarray
        Mean radiance, in the mode's units, shape (H, W, 3).
    stderr : numpy.ndarray
        Its standard error, same units and shape.
    aovs : dict of str to (numpy.ndarray, numpy.ndarray)
        (mean, stderr) by AOV name, as ``scenes.render.Rendered.aovs``; needs ``depth``,
        ``surface`` and ``inscatter``.

    Returns
    -------
    dict of str to numpy.ndarray
        Group name → medians, dimensionless, shape (3,).
    """
    surface = np.isfinite(aovs["depth"][0][..., 0])
    groups = {"surface pixels": (radiance, stderr, surface), "sky pixels": (radiance, stderr, ~surface),
              "surface AOV": (*aovs["surface"], surface), "inscatter AOV": (*aovs["inscatter"], surface)}
    medians = {}
    for name, (mean, error, pixels) in groups.items():
        if pixels.any():
            mean, error = np.abs(mean[pixels]), error[pixels]
            medians[name] = np.median(np.where(mean > 0, error / np.where(mean > 0, mean, 1.0), np.inf), axis=0)
    return medians


def is_converged(medians: dict[str, np.ndarray]) -> bool:
    """Whether ``median_relative_errors`` are within ``CONVERGED``.

    Parameters
    ----------
    medians : dict of str to numpy.ndarray
        Group name → medians (3,), dimensionless, from ``median_relative_errors``.

    Returns
    -------
    bool
        True if every median is at most its group's bound.
    """
    return all(np.all(values <= CONVERGED[name]) for name, values in medians.items())


# -- geometry on the curved ground -------------------------------------------------------------
def surface_points(ground_radius: float, observer_altitude: float, distance, azimuth, height) -> np.ndarray:
    """Observer-frame points at a ground distance, azimuth and height above the ground sphere.

    (ρ cos φ, ρ sin φ, h − h_obs − 2(R_g + h) sin²(s/2R_g)), ρ = (R_g + h) sin(s/R_g), free of
    cancellation (module docstring).

    Parameters
    ----------
    ground_radius : float
        Radius R_g of the ground sphere (m).
    observer_altitude : float
        The observer's altitude h_obs above the ground (m).
    distance : array_like
        Ground distance s (arc length) from the observer's nadir (m).
    azimuth : array_like
        Azimuth φ from +X toward +Y (rad).
    height : array_like
        Height h above the ground sphere (m); the three broadcast together.

    Returns
    -------
    numpy.ndarray
        The points (m, observer frame), float64, shape (..., 3).
    """
    angle = np.asarray(distance, dtype=np.float64) / ground_radius
    radius = ground_radius + np.asarray(height, dtype=np.float64)
    horizontal = radius * np.sin(angle)
    z = np.asarray(height, dtype=np.float64) - observer_altitude - 2 * radius * np.sin(angle / 2) ** 2
    return np.stack(np.broadcast_arrays(horizontal * np.cos(azimuth), horizontal * np.sin(azimuth), z), axis=-1)


def heights_above_ground(ground_radius: float, observer_altitude: float, points: np.ndarray) -> np.ndarray:
    """Height above the ground sphere of observer-frame points, without cancellation.

    With p relative to the nadir, h = (|p|² + 2R p_z)/(|p − c| + R), c = (0, 0, −R).

    Parameters
    ----------
    ground_radius : float
        Radius R of the ground sphere (m).
    observer_altitude : float
        The observer's altitude above the ground (m).
    points : numpy.ndarray
        Points (m, observer frame), shape (..., 3).

    Returns
    -------
    numpy.ndarray
        h (m), float64, shape (...).
    """
    p = np.asarray(points, dtype=np.float64) + [0.0, 0.0, observer_altitude]
    from_centre = np.linalg.norm(p + [0.0, 0.0, ground_radius], axis=-1)
    return (np.sum(p * p, axis=-1) + 2 * ground_radius * p[..., 2]) / (from_centre + ground_radius)


def lift_to_elevation(ground_radius: float, observer_altitude: float, distance: float, elevation: float) -> float:
    """Height above the ground, at a ground distance, of the point the observer sees at an elevation.

    z = ρ·tan e solved for the height b: b = (h + R k)/(cos θ − sin θ tan e) with
    k = 2 sin²(θ/2) + sin θ tan e, θ = s/R.

    Parameters
    ----------
    ground_radius : float
        Radius R of the ground sphere (m).
    observer_altitude : float
        The observer's altitude h above the ground (m).
    distance : float
        Ground distance s from the observer's nadir (m).
    elevation : float
        Elevation e of the line of sight above the horizontal (rad).

    Returns
    -------
    float
        b (m).
    """
    angle = distance / ground_radius
    slope = math.tan(elevation)
    k = 2 * math.sin(angle / 2) ** 2 + math.sin(angle) * slope
    return (observer_altitude + ground_radius * k) / (math.cos(angle) - math.sin(angle) * slope)


# -- the distance ladder ---------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Panel:
    """A ladder panel: a square facing the observer (its normal is −centre/|centre|).

    Attributes
    ----------
    name : str
        The shape's name, ``panel_<distance>m_<albedo>pct``.
    albedo : float
        Lambertian albedo, dimensionless.
    distance : float
        Its column's ground distance (m).
    lift : float
        Height above the ground of its column's lowest corner (m); 0: standing on the ground.
    centre : numpy.ndarray
        The square's centre (m, observer frame), shape (3,).
    right, up : numpy.ndarray
        Unit vectors spanning the square, shape (3,).
    half_side : float
        Half the square's side (m).
    """

    name: str
    albedo: float
    distance: float
    lift: float
    centre: np.ndarray
    right: np.ndarray
    up: np.ndarray
    half_side: float

    @property
    def slant_range(self) -> float:
        """Straight-line distance from the observer to the centre (m)."""
        return float(np.linalg.norm(self.centre))

    @property
    def corners(self) -> np.ndarray:
        """Corners (m, observer frame), shape (4, 3).

        Bottom left, bottom right, top right, top left: counter-clockwise as seen by the observer.
        """
        r, u = self.half_side * self.right, self.half_side * self.up
        return self.centre + np.array([-r - u, r - u, r + u, u - r])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready metadata: albedo, distances (m), the centre's unit direction, the angular size (deg)."""
        return {"name": self.name, "albedo": self.albedo, "ground_distance_m": self.distance,
                "slant_range_m": self.slant_range, "lift_m": self.lift,
                "direction": (self.centre / self.slant_range).tolist(),
                "angular_size_deg": math.degrees(PANEL_ANGLE)}


def column_azimuths() -> np.ndarray:
    """Azimuth (rad) of each ladder column, nearest first: +24.5° down to −24.5°, shape (columns,)."""
    return (len(LADDER_DISTANCES) - 1) / 2 * COLUMN_SPACING - COLUMN_SPACING * np.arange(len(LADDER_DISTANCES))


def foot_height(ground_radius: float, observer_altitude: float, distance: float) -> float:
    """Height above the ground of a column's lowest corner.

    0, or, where the ground at ``distance`` is beyond the horizon, the height of the point there
    that the observer sees ``HORIZON_CLEARANCE`` above the horizon. The horizon's dip below the
    horizontal, acos(R/(R + h)) (``skyref.atmosphere.planet.horizon_dip``), is also the arc (in
    radians of the planet) from the nadir to the horizon, so the ground at s is beyond it where
    s ≥ R·dip.

    Parameters
    ----------
    ground_radius : float
        Radius of the ground sphere (m).
    observer_altitude : float
        The observer's altitude above the ground (m), ≥ 0.
    distance : float
        The column's ground distance from the observer's nadir (m).

    Returns
    -------
    float
        The height (m), ≥ 0.
    """
    dip = float(horizon_dip(observer_altitude, ground_radius))
    if distance < ground_radius * dip:
        return 0.0
    return lift_to_elevation(ground_radius, observer_altitude, distance, HORIZON_CLEARANCE - dip)


def column_panels(ground_radius: float, observer_altitude: float, distance: float, azimuth: float,
                  foot_lift: float) -> list[Panel]:
    """The panels of a column, left to right, with their foot at a height above the ground.

    The foot is the middle of the bottom edge of a panel facing the observer straight on. Centres
    at D = |foot|·cos(α/2) in the direction e_foot + α/2, turned about the column's up axis by
    (j − 1.5)·α, sides 2D·tan(α/2), α = PANEL_ANGLE; ``lift`` is left 0.

    Parameters
    ----------
    ground_radius : float
        Radius of the ground sphere (m).
    observer_altitude : float
        The observer's altitude above the ground (m).
    distance : float
        The column's ground distance from the observer's nadir (m).
    azimuth : float
        The column's azimuth (rad).
    foot_lift : float
        Height of the foot above the ground (m).

    Returns
    -------
    list of Panel
        One panel per ``LADDER_ALBEDOS``, left to right.
    """
    foot = surface_points(ground_radius, observer_altitude, distance, azimuth, foot_lift)
    reach = float(np.linalg.norm(foot))
    elevation = math.asin(foot[2] / reach) + PANEL_ANGLE / 2
    forward = np.array([math.cos(elevation) * math.cos(azimuth), math.cos(elevation) * math.sin(azimuth),
                        math.sin(elevation)])
    right = np.array([math.sin(azimuth), -math.cos(azimuth), 0.0])
    up = np.cross(right, forward)
    centre_distance = reach * math.cos(PANEL_ANGLE / 2)
    panels = []
    for j, albedo in enumerate(LADDER_ALBEDOS):
        turn = (j - (len(LADDER_ALBEDOS) - 1) / 2) * PANEL_ANGLE
        direction = math.cos(turn) * forward + math.sin(turn) * right
        panels.append(Panel(f"panel_{distance:.0f}m_{100 * albedo:.0f}pct", albedo, distance, 0.0,
                            centre_distance * direction, math.cos(turn) * right - math.sin(turn) * forward, up,
                            centre_distance * math.tan(PANEL_ANGLE / 2)))
    return panels


def lowest_corner(ground_radius: float, observer_altitude: float, panels: list[Panel]) -> float:
    """Height above the ground of the panels' lowest corner.

    Parameters
    ----------
    ground_radius : float
        Radius of the ground sphere (m).
    observer_altitude : float
        The observer's altitude above the ground (m).
    panels : list of Panel
        The panels.

    Returns
    -------
    float
        The height (m).
    """
    corners = np.concatenate([p.corners for p in panels])
    return float(heights_above_ground(ground_radius, observer_altitude, corners).min())


def ladder_column(ground_radius: float, observer_altitude: float, distance: float, azimuth: float) -> list[Panel]:
    """A ladder column levelled so that its lowest corner is at its ``foot_height``.

    The panels' bottom edges tilt with the column's up axis (seen from 1–10 km up, their corners
    rise by up to 5 % of a side; from 2 m by under 0.1 %): the foot is moved once by the lowest
    corner's offset from that height, which leaves a few millimetres at most.

    Parameters
    ----------
    ground_radius : float
        Radius of the ground sphere (m).
    observer_altitude : float
        The observer's altitude above the ground (m), ≥ 0.
    distance : float
        The column's ground distance from the observer's nadir (m).
    azimuth : float
        The column's azimuth (rad).

    Returns
    -------
    list of Panel
        The column's panels, left to right, ``lift`` set to the foot height.
    """
    base = foot_height(ground_radius, observer_altitude, distance)
    first = column_panels(ground_radius, observer_altitude, distance, azimuth, base)
    foot_lift = 2 * base - lowest_corner(ground_radius, observer_altitude, first)
    return [replace(panel, lift=base)
            for panel in column_panels(ground_radius, observer_altitude, distance, azimuth, foot_lift)]


def ladder_panels(case: Case) -> list[Panel]:
    """Every panel of the distance ladder for the Case's planet and observer.

    Parameters
    ----------
    case : Case
        Gives the ground radius and the observer's altitude.

    Returns
    -------
    list of Panel
        Column by column (nearest first), left to right within a column.
    """
    radius, altitude = case.atmosphere.ground_radius, case.observer_altitude
    return [panel for distance, azimuth in zip(LADDER_DISTANCES, column_azimuths())
            for panel in ladder_column(radius, altitude, distance, float(azimuth))]


def panel_index(panels: list[Panel], directions: np.ndarray) -> np.ndarray:
    """Index in ``panels`` of the panel each view direction from the observer meets.

    The first, on a shared edge. The ground is not tested: the layout keeps every panel in view.

    Parameters
    ----------
    panels : list of Panel
        The panels.
    directions : numpy.ndarray
        Unit view directions (observer frame), shape (..., 3).

    Returns
    -------
    numpy.ndarray
        Indices, −1 for none, shape (...).
    """
    d = np.asarray(directions, dtype=np.float64)
    index = np.full(d.shape[:-1], -1)
    for i, panel in enumerate(panels):
        normal = panel.centre / panel.slant_range
        facing = d @ normal
        t = np.where(facing > 0, panel.slant_range / np.where(facing > 0, facing, 1.0), np.nan)
        offset = t[..., None] * d - panel.centre
        inside = (np.abs(offset @ panel.right) <= panel.half_side) & (np.abs(offset @ panel.up) <= panel.half_side)
        index = np.where((index < 0) & inside, i, index)
    return index


# -- the terrain -----------------------------------------------------------------------------
def terrain_grid() -> tuple[np.ndarray, np.ndarray]:
    """The terrain's polar grid: its rings' ground distances and its spokes' azimuths.

    Returns
    -------
    tuple of numpy.ndarray
        Ground distances (m), geometric from the near to the far edge, shape (TERRAIN_RINGS,);
        azimuths (rad), even across TERRAIN_AZIMUTH ± TERRAIN_HALF_WIDTH, increasing
        (counter-clockwise seen from above), shape (TERRAIN_SPOKES,).
    """
    near, far = TERRAIN_RANGE
    return (np.geomspace(near, far, TERRAIN_RINGS),
            np.linspace(TERRAIN_AZIMUTH - TERRAIN_HALF_WIDTH, TERRAIN_AZIMUTH + TERRAIN_HALF_WIDTH, TERRAIN_SPOKES))


def value_noise(u: np.ndarray, v: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Lattice value noise in [0, 1] at lattice coordinates u, v ≥ 0.

    Uniform random values on the integer nodes, blended with the quintic fade 6t⁵ − 15t⁴ + 10t³
    (C²-smooth).

    Parameters
    ----------
    u, v : numpy.ndarray
        Lattice coordinates, dimensionless, ≥ 0, of one shape.
    rng : numpy.random.Generator
        Draws the node values.

    Returns
    -------
    numpy.ndarray
        The noise, dimensionless in [0, 1], shape of u.
    """
    nodes = rng.random((math.ceil(np.max(u)) + 2, math.ceil(np.max(v)) + 2))
    iu, iv = np.floor(u).astype(int), np.floor(v).astype(int)
    fu, fv = (f * f * f * (f * (6 * f - 15) + 10) for f in (u - iu, v - iv))
    bottom = nodes[iu, iv] + fu * (nodes[iu + 1, iv] - nodes[iu, iv])
    top = nodes[iu, iv + 1] + fu * (nodes[iu + 1, iv + 1] - nodes[iu, iv + 1])
    return bottom + fv * (top - bottom)


def ridged_noise(distance: np.ndarray, azimuth: np.ndarray, seed: int) -> np.ndarray:
    """Ridged fractal noise in [0, 1] on the terrain's grid, in log-polar coordinates.

    The amplitude-weighted mean of NOISE_OCTAVES ridged octaves 1 − |2n − 1| of ``value_noise`` in
    the lattice coordinates (ln(s/s_near), φ − φ_min)·2^k/NOISE_ANGLE (amplitudes NOISE_GAIN^k).
    The map (ln s, φ) is conformal, so a feature is as long as it is wide and, like the grid's
    triangles, spans about the same angle seen from the nadir at every distance: a hill of an
    octave is s·NOISE_ANGLE/2^k across (1.2 km at 5 km, 37 km at 150 km for the largest).

    Parameters
    ----------
    distance : numpy.ndarray
        Ground distance s from the nadir (m), within TERRAIN_RANGE.
    azimuth : numpy.ndarray
        Azimuth φ (rad), within TERRAIN_AZIMUTH ± TERRAIN_HALF_WIDTH, shape of ``distance``.
    seed : int
        The random seed of the node values.

    Returns
    -------
    numpy.ndarray
        The noise, dimensionless in [0, 1], shape of ``distance``.
    """
    rng = np.random.default_rng(seed)
    u = np.log(distance / TERRAIN_RANGE[0]) / NOISE_ANGLE
    v = (azimuth - TERRAIN_AZIMUTH + TERRAIN_HALF_WIDTH) / NOISE_ANGLE
    total = np.zeros(np.shape(distance))
    for k in range(NOISE_OCTAVES):
        total += NOISE_GAIN ** k * (1 - np.abs(2 * value_noise(2 ** k * u, 2 ** k * v, rng) - 1))
    return total / sum(NOISE_GAIN ** k for k in range(NOISE_OCTAVES))


def smooth_ramp(t: np.ndarray) -> np.ndarray:
    """Smooth ramp 3t² − 2t³ of t clipped to [0, 1]: 0 for t ≤ 0, 1 for t ≥ 1.

    Parameters
    ----------
    t : numpy.ndarray
        Position along the ramp, dimensionless.

    Returns
    -------
    numpy.ndarray
        The ramp, dimensionless in [0, 1], shape of t.
    """
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3 - 2 * t)


def terrain_envelope(distance: np.ndarray) -> np.ndarray:
    """The highest the terrain can be at a ground distance: E(s) = TERRAIN_PEAK·(s/s_far)^TERRAIN_POWER.

    Parameters
    ----------
    distance : numpy.ndarray
        Ground distance s from the nadir (m).

    Returns
    -------
    numpy.ndarray
        E (m), shape of ``distance``.
    """
    return TERRAIN_PEAK * (distance / TERRAIN_RANGE[1]) ** TERRAIN_POWER


def terrain_heights(seed: int = TERRAIN_SEED) -> np.ndarray:
    """Heights above the ground at the ``terrain_grid`` nodes, the same on any planet.

    w·(F + (E(s) − F)·m) − (1 − w)·TERRAIN_BURY with F = TERRAIN_FLOOR, where
    m = ((r̄ − lo)/(hi − lo))² clipped to [0, 1] of the ridged noise r̄ (NOISE_RANGE),
    E = max(``terrain_envelope``, F), and the edge weight w goes from 0 at the grid's edges to 1
    across TERRAIN_EDGES (``smooth_ramp``).

    Parameters
    ----------
    seed : int, optional
        The random seed of the noise (default TERRAIN_SEED).

    Returns
    -------
    numpy.ndarray
        Heights (m), shape (TERRAIN_RINGS, TERRAIN_SPOKES).
    """
    distance, azimuth = terrain_grid()
    s, phi = np.meshgrid(distance, azimuth, indexing="ij")
    (near, far), (low, high) = TERRAIN_RANGE, NOISE_RANGE
    shape = np.clip((ridged_noise(s, phi, seed) - low) / (high - low), 0.0, 1.0) ** 2
    envelope = np.maximum(terrain_envelope(s), TERRAIN_FLOOR)
    near_edge, far_edge, side_edge = TERRAIN_EDGES
    weight = (smooth_ramp((s - near) / near_edge) * smooth_ramp((far - s) / far_edge)
              * smooth_ramp((TERRAIN_HALF_WIDTH - np.abs(phi - TERRAIN_AZIMUTH)) / side_edge))
    return weight * (TERRAIN_FLOOR + (envelope - TERRAIN_FLOOR) * shape) - (1 - weight) * TERRAIN_BURY


def grid_faces(rings: int, spokes: int) -> np.ndarray:
    """Triangles of a rings × spokes grid (vertex i·spokes + j).

    Counter-clockwise seen from above (normals up) when rings go outward and spokes counter-clockwise.

    Parameters
    ----------
    rings, spokes : int
        The grid's size.

    Returns
    -------
    numpy.ndarray
        Vertex indices, uint32, shape (2·(rings − 1)·(spokes − 1), 3).
    """
    i, j = np.meshgrid(np.arange(rings - 1), np.arange(spokes - 1), indexing="ij")
    a = (i * spokes + j).ravel()
    b, c, d = a + spokes, a + spokes + 1, a + 1
    return np.concatenate([np.stack([a, b, c], -1), np.stack([a, c, d], -1)]).astype(np.uint32)


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Unit vertex normals: the area-weighted sum of the adjacent faces' normals, float64.

    Parameters
    ----------
    vertices : numpy.ndarray
        Vertex positions (m), shape (n, 3).
    faces : numpy.ndarray
        Vertex indices of the triangles, shape (m, 3).

    Returns
    -------
    numpy.ndarray
        Unit normals, dimensionless, shape (n, 3).
    """
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    face_normals = np.cross(b - a, c - a)
    normals = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(normals, faces[:, k], face_normals)
    return normals / np.linalg.norm(normals, axis=1, keepdims=True)


def terrain_mesh(ground_radius: float, observer_altitude: float,
                 seed: int = TERRAIN_SEED) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The terrain's mesh, outward facing.

    Parameters
    ----------
    ground_radius : float
        Radius of the ground sphere (m).
    observer_altitude : float
        The observer's altitude above the ground (m).
    seed : int, optional
        The random seed of the heights' noise (default TERRAIN_SEED).

    Returns
    -------
    tuple of numpy.ndarray
        Vertices (m, observer frame), float64, shape (n, 3); unit normals, shape (n, 3);
        faces, uint32, shape (m, 3).
    """
    distance, azimuth = terrain_grid()
    s, phi = np.meshgrid(distance, azimuth, indexing="ij")
    vertices = surface_points(ground_radius, observer_altitude, s, phi, terrain_heights(seed)).reshape(-1, 3)
    faces = grid_faces(TERRAIN_RINGS, TERRAIN_SPOKES)
    return vertices, vertex_normals(vertices, faces), faces


def terrain_reflectance(case: Case) -> dict[str, Any]:
    """TERRAIN_REFLECTANCE as a Mitsuba spectrum.

    Parameters
    ----------
    case : Case
        Gives the mode and the rgb channels' wavelengths.

    Returns
    -------
    dict of str to Any
        A Mitsuba spectrum dict: the values at the rgb channels' wavelengths (rgb mode), the
        tabulated curve (spectral mode); reflectance dimensionless.
    """
    wavelengths, values = np.array(TERRAIN_REFLECTANCE).T
    if case.mode == "rgb":
        return {"type": "rgb", "value": np.interp(case.wavelengths, wavelengths, values).tolist()}
    return {"type": "irregular", "wavelengths": ", ".join(f"{w:g}" for w in wavelengths),
            "values": ", ".join(f"{v:g}" for v in values)}


# -- Mitsuba shapes -------------------------------------------------------------------------------
def float32_mesh(name: str, vertices: np.ndarray, faces: np.ndarray, reflectance: dict[str, Any],
                 normals: np.ndarray | None = None):
    """A Lambertian ``mi.Mesh`` of float64 vertices stored as float32.

    Parameters
    ----------
    name : str
        The mesh's name.
    vertices : numpy.ndarray
        Vertex positions (m, observer frame), float64, shape (n, 3).
    faces : numpy.ndarray
        Vertex indices, uint32, shape (m, 3).
    reflectance : dict of str to Any
        A Mitsuba spectrum dict for the diffuse BSDF's reflectance.
    normals : numpy.ndarray, optional
        Unit vertex normals, shape (n, 3); none if not given.

    Returns
    -------
    mitsuba.Mesh
        The mesh.
    """
    import mitsuba as mi

    props = mi.Properties()
    props["bsdf"] = mi.load_dict({"type": "diffuse", "reflectance": reflectance})
    mesh = mi.Mesh(name, len(vertices), len(faces), props, has_vertex_normals=normals is not None)
    parameters = mi.traverse(mesh)
    parameters["vertex_positions"] = mi.Float(vertices.astype(np.float32).ravel())
    if normals is not None:
        parameters["vertex_normals"] = mi.Float(normals.astype(np.float32).ravel())
    parameters["faces"] = mi.UInt32(faces.ravel())
    parameters.update()
    return mesh


def aerial_shapes(name: str, case: Case) -> dict[str, Any]:
    """The Mitsuba shapes of an aerial scene, for ``scenes.sky.sky_scene(case, integrator, shapes)``.

    Parameters
    ----------
    name : str
        The scene, one of ``skyref.scenes.case.AERIAL_SCENES``.
    case : Case
        Gives the planet, the observer and the mode.

    Returns
    -------
    dict of str to mitsuba.Mesh
        Shape name → mesh (observer frame).

    Raises
    ------
    InputError
        If ``name`` is not an aerial scene.
    """
    if name == "distance-ladder":
        square = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.uint32)
        return {p.name: float32_mesh(p.name, p.corners, square, {"type": "spectrum", "value": p.albedo})
                for p in ladder_panels(case)}
    if name == "terrain":
        vertices, normals, faces = terrain_mesh(case.atmosphere.ground_radius, case.observer_altitude)
        return {"terrain": float32_mesh("terrain", vertices, faces, terrain_reflectance(case), normals)}
    raise InputError("scene", name, f"must be one of {', '.join(AERIAL_SCENES)}")
