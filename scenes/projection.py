"""Pixel <-> view-direction mappings: the one place that defines what a pixel sees.

Observer-local frame (docs/CONTRACT.md): +Z is the zenith, azimuth φ is measured from
+X toward +Y, elevation e is the angle above the horizontal plane, and the unit
view direction is d = (cos e cos φ, cos e sin φ, sin e). Angles are radians.

Film positions (u, v) ∈ [0, 1)² span the whole film: u grows to the right
(column x covers [x/W, (x+1)/W)), v grows downward (row 0 is the top).

Projections:

- :class:`LatLong`: equirectangular full sphere. φ = 2π·u (φ = 0 at the left
  edge, increasing to the right); e = π/2 − π·v (+90° at the top edge, −90° at
  the bottom edge).
- :class:`Fisheye`: hemispherical equidistant. The zenith is at the film centre,
  the horizon is the inscribed circle (radius min(W, H)/2 pixels), and the zenith
  angle is proportional to the distance from the centre. Orientation is the
  *map* view, the sky dome seen from above: image right is +X, image up (toward
  row 0) is +Y. An observer lying on the ground looking up sees it mirrored
  left-right. A pixel is sky when its centre lies inside or on the circle
  (``mask``); a film position beyond the circle maps to the horizon direction at
  its azimuth, so every sample of a sky pixel is a sky direction.
- :class:`Perspective`: a pinhole camera with no roll. Its optical axis f points at
  azimuth φ₀ and elevation e₀; image right is r = (sin φ₀, −cos φ₀, 0) (horizontal)
  and image up is t = r × f (toward the zenith). The film lies on the plane at unit
  distance along f and spans the horizontal field of view: film position (u, v) is the
  point f + x·r + y·t with x = (2u − 1)·tan(fov/2), y = (1 − 2v)·tan(fov/2)·H/W (square
  pixels). Every pixel is valid.
- :class:`Directions`: an explicit list of N unit directions, an N×1 film with
  one pixel per direction, in list order.

Each projection has the pair ``direction(xp, u, v)`` and ``film_position(xp, d)``,
written once against the array namespace ``xp`` of ``skyref.atmosphere.arrays``: ``NUMPY``
(float64, the sky models) or ``drjit_namespace()`` (the Mitsuba sensors in
``skyref.plugins.sensors``). A direction is a tuple ``(x, y, z)`` of arrays.
"""

import math
from dataclasses import dataclass
from numbers import Integral
from types import SimpleNamespace
from typing import Any

import numpy as np

from skyref.atmosphere.arrays import NUMPY
from skyref.errors import InputError, checked_keys, finite, in_range

#: A direction or point (x, y, z) as a tuple of arrays of the namespace ``xp``.
Vector = tuple[Any, Any, Any]

#: Sub-pixel samples per axis for the fisheye pixel solid angles (midpoint rule).
FISHEYE_SOLID_ANGLE_SUBSAMPLES = 8
#: The perspective camera's angles [deg] where the camera metadata leaves them out: a 60° wide
#: view along +X, its axis 5° above the horizontal, so the horizon and the terrain fill the view.
PERSPECTIVE_DEFAULTS = {"fov_deg": 60.0, "azimuth_deg": 0.0, "elevation_deg": 5.0}


def unit_vector(xp: SimpleNamespace, elevation, azimuth) -> Vector:
    """Unit direction (cos e cos φ, cos e sin φ, sin e) for elevation e and azimuth φ.

    Parameters
    ----------
    xp : SimpleNamespace
        Array namespace of ``skyref.atmosphere.arrays`` (``NUMPY`` or ``drjit_namespace()``).
    elevation : array_like
        Elevation e above the horizontal (rad).
    azimuth : array_like
        Azimuth φ from +X toward +Y (rad).

    Returns
    -------
    Vector
        The unit direction (x, y, z), dimensionless.
    """
    horizontal = xp.cos(elevation)
    return horizontal * xp.cos(azimuth), horizontal * xp.sin(azimuth), xp.sin(elevation)


def pixel_count(field: str, value: Any) -> int:
    """``value`` as a film size in pixels.

    Parameters
    ----------
    field : str
        The name the error message gives the value.
    value : Any
        The size to check.

    Returns
    -------
    int
        The size (px), ≥ 1.

    Raises
    ------
    InputError
        Unless ``value`` is an integer ≥ 1 (a bool is not).
    """
    if isinstance(value, bool) or not isinstance(value, Integral) or value < 1:
        raise InputError(field, value, "must be a positive integer")
    return int(value)


def checked_unit_directions(directions: Any) -> np.ndarray:
    """The given directions, checked and normalised to unit length.

    Unlike ``skyref.atmosphere.models.base.unit_directions``, which lets NaN through for the
    models, this refuses anything but finite, non-zero directions.

    Parameters
    ----------
    directions : array_like
        A list of [x, y, z] (observer frame, any length > 0), shape (N, 3), N ≥ 1.

    Returns
    -------
    numpy.ndarray
        Unit directions, dimensionless, float64, shape (N, 3).

    Raises
    ------
    InputError
        Unless there is at least one direction and every one is three finite numbers with a
        non-zero length.
    """
    try:
        table = np.array(directions, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("directions", directions, "must be a list of [x, y, z]") from None
    if table.ndim != 2 or table.shape[1] != 3 or len(table) == 0:
        raise InputError("directions", directions, "must be a non-empty list of [x, y, z]")
    if not np.all(np.isfinite(table)):
        raise InputError("directions", directions, "must be finite")
    length = np.linalg.norm(table, axis=1, keepdims=True)
    if np.any(length == 0):
        raise InputError("directions", directions, "must be non-zero")
    return table / length


@dataclass(frozen=True)
class LatLong:
    """Equirectangular full sphere, ``width`` × ``height`` pixels."""

    width: int
    height: int

    def __post_init__(self):
        """Check the film size: InputError unless width and height are integers ≥ 1."""
        pixel_count("width", self.width)
        pixel_count("height", self.height)

    def direction(self, xp: SimpleNamespace, u, v) -> tuple[Vector, Any]:
        """Unit direction at a film position, and True (every pixel is sky).

        φ = 2π·u, e = π/2 − π·v.

        Parameters
        ----------
        xp : SimpleNamespace
            Array namespace of ``skyref.atmosphere.arrays`` (``NUMPY`` or ``drjit_namespace()``).
        u, v : array_like
            Film position, dimensionless in [0, 1): u to the right, v downward.

        Returns
        -------
        tuple of (Vector, bool)
            The unit direction (x, y, z), dimensionless, and True.
        """
        return unit_vector(xp, math.pi / 2 - math.pi * v, 2 * math.pi * u), True

    def film_position(self, xp: SimpleNamespace, d: Vector) -> tuple[Any, Any]:
        """Film position of a direction.

        Parameters
        ----------
        xp : SimpleNamespace
            Array namespace of ``skyref.atmosphere.arrays`` (``NUMPY`` or ``drjit_namespace()``).
        d : tuple of array_like
            Direction (x, y, z) in the observer frame, any length > 0.

        Returns
        -------
        tuple of array_like
            (u, v), dimensionless in [0, 1]².
        """
        x, y, z = d
        turns = xp.atan2(y, x) / (2 * math.pi)
        elevation = xp.atan2(z, xp.sqrt(x * x + y * y))
        return xp.where(turns < 0, turns + 1, turns), 0.5 - elevation / math.pi

    def solid_angles(self) -> np.ndarray:
        """Solid angle of each pixel, exact: Δφ·(sin e_top − sin e_bottom).

        Returns
        -------
        numpy.ndarray
            Solid angles (sr), shape (H, W), summing to 4π.
        """
        edges = math.pi / 2 - math.pi * np.arange(self.height + 1) / self.height
        row = 2 * math.pi / self.width * -np.diff(np.sin(edges))
        return np.repeat(row[:, None], self.width, axis=1)


@dataclass(frozen=True)
class Fisheye:
    """Hemispherical equidistant fisheye (map orientation), ``width`` × ``height`` pixels."""

    width: int
    height: int

    def __post_init__(self):
        """Check the film size: InputError unless width and height are integers ≥ 1."""
        pixel_count("width", self.width)
        pixel_count("height", self.height)

    @property
    def radius(self) -> float:
        """Radius of the horizon circle (px): min(W, H)/2."""
        return min(self.width, self.height) / 2

    def offset(self, u, v) -> tuple[Any, Any]:
        """Film position relative to the centre, in horizon radii.

        Parameters
        ----------
        u, v : array_like
            Film position, dimensionless in [0, 1): u to the right, v downward.

        Returns
        -------
        tuple of array_like
            (right, up), in horizon radii (dimensionless).
        """
        return (u - 0.5) * (self.width / self.radius), (0.5 - v) * (self.height / self.radius)

    def direction(self, xp: SimpleNamespace, u, v) -> tuple[Vector, Any]:
        """Unit direction at a film position, and whether the position is inside the horizon.

        Beyond the horizon circle the direction is the horizon at the same azimuth.

        Parameters
        ----------
        xp : SimpleNamespace
            Array namespace of ``skyref.atmosphere.arrays`` (``NUMPY`` or ``drjit_namespace()``).
        u, v : array_like
            Film position, dimensionless in [0, 1): u to the right, v downward.

        Returns
        -------
        tuple of (Vector, array_like)
            The unit direction (x, y, z), dimensionless, and the mask (True inside or on the circle).
        """
        right, up = self.offset(u, v)
        distance = xp.sqrt(right * right + up * up)
        zenith_angle = math.pi / 2 * xp.minimum(distance, 1.0)
        return unit_vector(xp, math.pi / 2 - zenith_angle, xp.atan2(up, right)), distance <= 1

    def film_position(self, xp: SimpleNamespace, d: Vector) -> tuple[Any, Any]:
        """Film position of a direction; below the horizon it lies outside the circle.

        Parameters
        ----------
        xp : SimpleNamespace
            Array namespace of ``skyref.atmosphere.arrays`` (``NUMPY`` or ``drjit_namespace()``).
        d : tuple of array_like
            Direction (x, y, z) in the observer frame, any length > 0.

        Returns
        -------
        tuple of array_like
            (u, v), dimensionless.
        """
        x, y, z = d
        distance = xp.atan2(xp.sqrt(x * x + y * y), z) / (math.pi / 2)
        azimuth = xp.atan2(y, x)
        return (0.5 + distance * xp.cos(azimuth) * (self.radius / self.width),
                0.5 - distance * xp.sin(azimuth) * (self.radius / self.height))

    def solid_angle_density(self, u, v) -> np.ndarray:
        """Solid angle per film area dΩ/dA of the equidistant map, zero beyond the horizon.

        With r the distance from the centre in horizon radii and θ = π/2·r:
        dΩ = sin θ dθ dφ and dA = R² r dr dφ, so dΩ/dA = (π/2)·sin(π r/2)/(r R²).

        Parameters
        ----------
        u, v : numpy.ndarray
            Film position, dimensionless in [0, 1).

        Returns
        -------
        numpy.ndarray
            dΩ/dA (sr px⁻²), shape of u.
        """
        right, up = self.offset(u, v)
        distance = np.hypot(right, up)
        density = (math.pi / 2) ** 2 * np.sinc(distance / 2) / self.radius ** 2
        return np.where(distance <= 1, density, 0.0)

    def solid_angles(self) -> np.ndarray:
        """Solid angle of each sky pixel's part inside the horizon; 0 off the mask.

        Midpoint rule on FISHEYE_SOLID_ANGLE_SUBSAMPLES² points per pixel. Pixels whose
        centre is beyond the circle are not sky, so the sum over the mask falls short of
        2π by their slivers of sky (at most the ring within half a pixel diagonal of
        the horizon).

        Returns
        -------
        numpy.ndarray
            Solid angles (sr), shape (H, W).
        """
        n = FISHEYE_SOLID_ANGLE_SUBSAMPLES
        total = np.zeros((self.height, self.width))
        for dy in (np.arange(n) + 0.5) / n:
            for dx in (np.arange(n) + 0.5) / n:
                u, v = pixel_grid(self.width, self.height, dx, dy)
                total += self.solid_angle_density(u, v)
        _, sky = self.direction(NUMPY, *pixel_grid(self.width, self.height))
        return np.where(sky, total / n ** 2, 0.0)


@dataclass(frozen=True)
class Perspective:
    """Pinhole camera with no roll, ``width`` × ``height`` pixels.

    Attributes
    ----------
    width, height : int
        Film size (px), ≥ 1.
    fov : float
        Horizontal field of view (rad), in (0, π).
    azimuth : float
        Azimuth of the optical axis (rad).
    elevation : float
        Elevation of the optical axis (rad), in [−π/2, π/2].
    """

    width: int
    height: int
    fov: float = math.radians(PERSPECTIVE_DEFAULTS["fov_deg"])
    azimuth: float = math.radians(PERSPECTIVE_DEFAULTS["azimuth_deg"])
    elevation: float = math.radians(PERSPECTIVE_DEFAULTS["elevation_deg"])

    def __post_init__(self):
        """Check the film size and angles.

        InputError unless width and height are integers ≥ 1, fov in (0, π), azimuth finite and
        elevation in [−π/2, π/2].
        """
        pixel_count("width", self.width)
        pixel_count("height", self.height)
        in_range("fov_deg", math.degrees(finite("fov_deg", self.fov)), 0.0, 180.0, open_ends=True)
        finite("azimuth_deg", self.azimuth)
        in_range("elevation_deg", math.degrees(finite("elevation_deg", self.elevation)), -90.0, 90.0)

    def axes(self) -> tuple[list[float], list[float], list[float]]:
        """The camera's unit vectors in the observer frame.

        Returns
        -------
        tuple of list of float
            (forward f, right r, up t), each [x, y, z], dimensionless.
        """
        forward = np.array(unit_vector(NUMPY, self.elevation, self.azimuth))
        right = np.array([math.sin(self.azimuth), -math.cos(self.azimuth), 0.0])
        return forward.tolist(), right.tolist(), np.cross(right, forward).tolist()

    def half_extent(self) -> tuple[float, float]:
        """Half the film's width and height on the plane at unit distance: tan(fov/2), tan(fov/2)·H/W.

        Returns
        -------
        tuple of float
            (half width, half height), dimensionless (per unit distance).
        """
        half_width = math.tan(self.fov / 2)
        return half_width, half_width * self.height / self.width

    def direction(self, xp: SimpleNamespace, u, v) -> tuple[Vector, Any]:
        """Unit direction through a film position, and True (every pixel is valid).

        Parameters
        ----------
        xp : SimpleNamespace
            Array namespace of ``skyref.atmosphere.arrays`` (``NUMPY`` or ``drjit_namespace()``).
        u, v : array_like
            Film position, dimensionless in [0, 1): u to the right, v downward.

        Returns
        -------
        tuple of (Vector, bool)
            The unit direction (x, y, z), dimensionless, and True.
        """
        forward, right, up = self.axes()
        half_width, half_height = self.half_extent()
        x, y = (2 * u - 1) * half_width, (1 - 2 * v) * half_height
        d = [f + x * r + y * w for f, r, w in zip(forward, right, up)]
        length = xp.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        return (d[0] / length, d[1] / length, d[2] / length), True

    def film_position(self, xp: SimpleNamespace, d: Vector) -> tuple[Any, Any]:
        """Film position of a direction.

        Parameters
        ----------
        xp : SimpleNamespace
            Array namespace of ``skyref.atmosphere.arrays`` (``NUMPY`` or ``drjit_namespace()``).
        d : tuple of array_like
            Direction (x, y, z) in the observer frame, any length > 0.

        Returns
        -------
        tuple of array_like
            (u, v), dimensionless; (−1, −1), off the film, for a direction that does not point
            ahead of the camera (d·f ≤ 0).
        """
        forward, right, up = self.axes()
        depth, x, y = (sum(c * a for c, a in zip(d, axis)) for axis in (forward, right, up))
        ahead = depth > 0
        depth = xp.where(ahead, depth, 1.0)
        half_width, half_height = self.half_extent()
        return (xp.where(ahead, 0.5 + x / depth / (2 * half_width), -1.0),
                xp.where(ahead, 0.5 - y / depth / (2 * half_height), -1.0))

    def solid_angles(self) -> np.ndarray:
        """Solid angle of each pixel, exact.

        With F(x, y) = atan(x·y/√(1 + x² + y²)), the solid angle of the film rectangle
        [0, x] × [0, y], a pixel's is the difference of F at its four corners.

        Returns
        -------
        numpy.ndarray
            Solid angles (sr), shape (H, W).
        """
        half_width, half_height = self.half_extent()
        x = (2 * np.arange(self.width + 1) / self.width - 1) * half_width
        y = (1 - 2 * np.arange(self.height + 1) / self.height) * half_height
        xx, yy = np.meshgrid(x, y)
        f = np.arctan(xx * yy / np.sqrt(1 + xx * xx + yy * yy))
        return f[:-1, 1:] - f[:-1, :-1] - f[1:, 1:] + f[1:, :-1]


class Directions:
    """An explicit list of view directions, one pixel each on an N × 1 film."""

    def __init__(self, directions: Any):
        self.directions = checked_unit_directions(directions)
        self.width = len(self.directions)
        self.height = 1

    def direction(self, xp: SimpleNamespace, u, v) -> tuple[Vector, Any]:
        """The listed direction of the pixel containing a film position, and True.

        Parameters
        ----------
        xp : SimpleNamespace
            Array namespace of ``skyref.atmosphere.arrays`` (``NUMPY`` or ``drjit_namespace()``).
        u, v : array_like
            Film position, dimensionless in [0, 1): u to the right, v downward.

        Returns
        -------
        tuple of (Vector, bool)
            The unit direction (x, y, z), dimensionless, and True.
        """
        return xp.take(self.directions, xp.index(u * self.width, self.width)), True

    def film_position(self, xp: SimpleNamespace, d: Vector) -> tuple[Any, Any]:
        """Film position (pixel centre) of the listed direction nearest to a direction.

        Parameters
        ----------
        xp : SimpleNamespace
            Array namespace of ``skyref.atmosphere.arrays`` (``NUMPY`` or ``drjit_namespace()``).
        d : tuple of array_like
            Direction (x, y, z) in the observer frame, any length > 0.

        Returns
        -------
        tuple of array_like
            (u, v), dimensionless; v is 0.5.
        """
        x, y, z = d
        best_cosine, best = x * 0 - math.inf, x * 0
        for i, (tx, ty, tz) in enumerate(self.directions.tolist()):
            cosine = x * tx + y * ty + z * tz
            closer = cosine > best_cosine
            best_cosine = xp.where(closer, cosine, best_cosine)
            best = xp.where(closer, i, best)
        return (best + 0.5) / self.width, best * 0 + 0.5

    def solid_angles(self) -> np.ndarray:
        """Refuse: point directions have no pixel solid angle.

        Raises
        ------
        InputError
            Always.
        """
        raise InputError("projection", "directions", "point directions have no pixel solid angle")


#: Any of the projections ``projection`` builds.
Projection = LatLong | Fisheye | Perspective | Directions


def sky_scanner_directions(n_elevation: int = 9, n_azimuth: int = 9) -> np.ndarray:
    """Unit directions of a sky-scanner pattern.

    Elevations are the centres of n_elevation equal bands of [0, π/2] (for 9:
    5°, 15°, …, 85°), so neither the horizon nor the zenith is sampled; azimuths are
    2π·j/n_azimuth from +X toward +Y. Ordered by elevation from the horizon up,
    then by azimuth.

    Parameters
    ----------
    n_elevation, n_azimuth : int, optional
        Number of elevations and of azimuths, each ≥ 1 (default 9).

    Returns
    -------
    numpy.ndarray
        Unit directions, dimensionless, shape (n_elevation·n_azimuth, 3).

    Raises
    ------
    InputError
        If a count is not an integer ≥ 1.
    """
    rows = pixel_count("n_elevation", n_elevation)
    columns = pixel_count("n_azimuth", n_azimuth)
    elevation = np.repeat((np.arange(rows) + 0.5) * (math.pi / 2) / rows, columns)
    azimuth = np.tile(np.arange(columns) * (2 * math.pi) / columns, rows)
    return np.stack(unit_vector(NUMPY, elevation, azimuth), axis=-1)


def pixel_grid(width: int, height: int, dx: float = 0.5, dy: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """Film positions of the point (dx, dy) inside every pixel.

    Parameters
    ----------
    width, height : int
        Film size W, H (px).
    dx, dy : float, optional
        Position inside a pixel, in pixels (default 0.5: the centre).

    Returns
    -------
    tuple of numpy.ndarray
        (u, v), dimensionless in [0, 1), each shape (H, W).
    """
    return np.meshgrid((np.arange(width) + dx) / width, (np.arange(height) + dy) / height)


def projection(camera: dict) -> Projection:
    """The projection described by camera metadata.

    Parameters
    ----------
    camera : dict
        {"projection": "latlong" | "fisheye" | "perspective" | "directions", "width": W,
        "height": H, "directions": [[x, y, z], ...] (directions only; then W = N and
        H = 1, both optional), "fov_deg", "azimuth_deg", "elevation_deg" (deg; perspective only,
        each optional: ``PERSPECTIVE_DEFAULTS``)}.

    Returns
    -------
    Projection
        The projection.

    Raises
    ------
    InputError
        If the kind is unknown or a size, angle or direction is invalid.
    """
    kind = camera.get("projection")
    if kind == "directions":
        result = Directions(camera.get("directions"))
        for field, size in (("width", result.width), ("height", result.height)):
            if field in camera and camera[field] != size:
                raise InputError(field, camera[field], f"must be {size} for {result.width} directions")
        return result
    if kind in ("latlong", "fisheye"):
        kind_class = LatLong if kind == "latlong" else Fisheye
        return kind_class(camera.get("width"), camera.get("height"))
    if kind == "perspective":
        angles = (math.radians(finite(key, camera.get(key, default))) for key, default in PERSPECTIVE_DEFAULTS.items())
        return Perspective(camera.get("width"), camera.get("height"), *angles)
    raise InputError("projection", kind, "must be one of latlong, fisheye, perspective, directions")


#: The projections a camera may name (``projection``'s docstring).
PROJECTIONS = ("latlong", "fisheye", "perspective", "directions")
#: The keys a camera of each projection may have (``check_camera``: any other is an error).
CAMERA_KEYS = {"latlong": ("projection", "width", "height"), "fisheye": ("projection", "width", "height"),
               "perspective": ("projection", "width", "height", *PERSPECTIVE_DEFAULTS),
               "directions": ("projection", "width", "height", "directions")}


def check_camera(camera: Any, names: dict[str, str] | None = None) -> dict[str, Any]:
    """The camera metadata checked, before any scene is built.

    The one check of a camera: ``Case`` runs it on construction and the command line before it
    builds its Case, so a bad camera never reaches Mitsuba's plugin loader. It checks the
    projection kind, a width and height that are integers ≥ 1 (a missing one is an error, never a
    default), a perspective ``fov_deg`` in (0, 180) and ``elevation_deg`` in [−90, 90] (degrees,
    as given: ``Perspective``), finite angles, valid directions.

    Parameters
    ----------
    camera : Any
        The camera metadata (``projection``'s ``camera``).
    names : dict of str to str, optional
        Camera key → the name the message gives it (the command line's ``--fov``, ...).

    Returns
    -------
    dict of str to Any
        A new dict, with ``width`` and ``height`` filled in for a ``directions`` camera (N and 1).

    Raises
    ------
    InputError
        Naming the first bad value.
    """
    names = names or {}

    def named(key: str) -> str:
        return names.get(key, key)

    if not isinstance(camera, dict):
        raise InputError(named("camera"), camera, "must be a table of projection, width, height, ...")
    kind = camera.get("projection")
    if kind not in PROJECTIONS:
        raise InputError(named("projection"), kind, f"must be one of {', '.join(PROJECTIONS)}")
    checked_keys(camera, CAMERA_KEYS[kind], "camera")
    checked = dict(camera)
    if kind == "directions":
        count = len(checked_unit_directions(camera.get("directions")))
        checked.setdefault("width", count)
        checked.setdefault("height", 1)
    for key in ("width", "height"):
        if key not in checked:
            raise InputError(named(key), None, f"missing: a {kind} camera needs a width and a height in pixels")
        pixel_count(named(key), checked[key])
    if kind == "perspective":
        for key in PERSPECTIVE_DEFAULTS:
            finite(named(key), checked.get(key, PERSPECTIVE_DEFAULTS[key]))
        in_range(named("fov_deg"), checked.get("fov_deg", PERSPECTIVE_DEFAULTS["fov_deg"]), 0.0, 180.0,
                 open_ends=True)
        in_range(named("elevation_deg"), checked.get("elevation_deg", PERSPECTIVE_DEFAULTS["elevation_deg"]),
                 -90.0, 90.0)
    try:
        projection(checked)
    except InputError as error:
        raise InputError(named(error.field), error.value, error.reason) from None
    return checked


def pixel_directions(camera: dict) -> tuple[np.ndarray, np.ndarray]:
    """Unit view directions at the pixel centres and the sky mask.

    Parameters
    ----------
    camera : dict
        Camera metadata (``projection``).

    Returns
    -------
    tuple of numpy.ndarray
        Directions, dimensionless, shape (H, W, 3), NaN for pixels off the mask (outside the
        fisheye circle); the mask, bool, shape (H, W).

    Raises
    ------
    InputError
        If the camera is invalid.
    """
    grid = projection(camera)
    u, v = pixel_grid(grid.width, grid.height)
    d, sky = grid.direction(NUMPY, u, v)
    mask = np.broadcast_to(sky, u.shape).copy()
    directions = np.stack(d, axis=-1)
    directions[~mask] = np.nan
    return directions, mask


def pixel_solid_angles(camera: dict) -> np.ndarray:
    """Solid angle of each pixel.

    Parameters
    ----------
    camera : dict
        Camera metadata (``projection``).

    Returns
    -------
    numpy.ndarray
        Solid angles (sr), shape (H, W): summing to 4π (latlong), ≈ 2π over the fisheye mask,
        the frustum's 4·asin(sin(α/2)·sin(β/2)) (perspective, α and β the full fields of view).

    Raises
    ------
    InputError
        For the directions projection, whose pixels are points, or an invalid camera.
    """
    return projection(camera).solid_angles()
