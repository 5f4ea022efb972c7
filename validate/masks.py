"""Pixel masks: which pixels of a reference a metric is averaged over.

Every mask is an (H, W) bool array built from the per-pixel unit view
directions (observer frame, +Z zenith; NaN where a film position is not a
pixel of the view), the sun direction, the scored pixels ``valid`` and, for
aerial references, the depth channel ``depth.Z`` (metres, +inf where the ray
sees no surface). Elevation is e = asin(d_z) of the unit direction d; the angle
to the sun is γ = acos(d·s).

Masks (:func:`masks` returns all of them, empty ones included, so that a
metric over an empty mask is reported as undefined rather than left out):

``all``
    every valid pixel (the main mask of an aerial reference).
``sky``
    valid pixels at or above the horizon, e ≥ 0 (the main mask of a sky
    reference); with a depth channel, only those that see no surface
    (depth not finite).
``above_10deg``
    sky pixels with e ≥ :data:`HIGH_SKY_DEG` (10°): the sky away from the
    horizon, where most models claim to work.
``near_horizon``
    sky pixels with 0 ≤ e < :data:`HORIZON_BAND_DEG` (5°): grazing rays, long
    optical paths and the planet's curvature.
``circumsolar``
    sky pixels with γ < :data:`CIRCUMSOLAR_DEG` (15°): the aerosol forward
    peak (the sun's disc itself, if the reference draws it, is inside).
``ground``
    valid pixels below the horizon, e < 0.

With a depth channel (aerial references) also:

``surfaces``
    valid pixels that see a surface (finite depth);
``near``, ``mid``, ``far``
    surface pixels with depth < :data:`NEAR_DEPTH_M` (1 km), in
    [1 km, :data:`FAR_DEPTH_M` = 10 km) and ≥ 10 km: aerial perspective is weak,
    moderate and dominant.
"""

import math

import numpy as np

from skyref.errors import InputError

HIGH_SKY_DEG = 10.0
"""Lowest elevation (degrees) of the ``above_10deg`` mask."""

HORIZON_BAND_DEG = 5.0
"""The ``near_horizon`` mask is 0 ≤ elevation < this (degrees)."""

CIRCUMSOLAR_DEG = 15.0
"""The ``circumsolar`` mask is the sky within this angle (degrees) of the sun's centre."""

NEAR_DEPTH_M = 1.0e3
"""Surfaces closer than this (m) form the ``near`` mask."""

FAR_DEPTH_M = 1.0e4
"""Surfaces at least this far (m) form the ``far`` mask; between the two, ``mid``."""

SKY_MASKS = ("all", "sky", "above_10deg", "near_horizon", "circumsolar", "ground")
"""Names of the masks every reference has, in report order."""

DEPTH_MASKS = ("surfaces", "near", "mid", "far")
"""Names of the further masks of a reference with a depth channel (aerial)."""


def elevation(directions: np.ndarray) -> np.ndarray:
    """Elevation asin(d_z) of unit directions.

    Parameters
    ----------
    directions : numpy.ndarray
        (H, W, 3) unit view directions (observer frame, +Z zenith), NaN where not a pixel.

    Returns
    -------
    numpy.ndarray
        e (rad), in [−π/2, π/2], shape (H, W); NaN where d is NaN.
    """
    z = np.asarray(directions, dtype=float)[..., 2]
    with np.errstate(invalid="ignore"):
        return np.arcsin(np.clip(z, -1.0, 1.0))


def sun_angle(directions: np.ndarray, sun_direction: np.ndarray) -> np.ndarray:
    """Angle γ = acos(d·s) between each unit direction and the sun.

    Parameters
    ----------
    directions : numpy.ndarray
        (H, W, 3) unit view directions (observer frame, +Z zenith), NaN where not a pixel.
    sun_direction : numpy.ndarray
        (3,) vector toward the sun, normalised here.

    Returns
    -------
    numpy.ndarray
        γ (rad), in [0, π], shape (H, W); NaN where d is NaN.

    Raises
    ------
    InputError
        If ``sun_direction`` is not a finite, non-zero 3-vector.
    """
    sun = _unit_sun(sun_direction)
    cosine = np.asarray(directions, dtype=float) @ sun
    with np.errstate(invalid="ignore"):
        return np.arccos(np.clip(cosine, -1.0, 1.0))


def main_mask_name(depth: np.ndarray | None = None) -> str:
    """The mask the top-level scores use: ``sky`` for a sky reference, ``all`` with a depth channel.

    Parameters
    ----------
    depth : numpy.ndarray or None
        The reference's depth channel (m), or None for a sky reference.

    Returns
    -------
    str
        "sky" or "all".
    """
    return "sky" if depth is None else "all"


def masks(directions: np.ndarray, sun_direction: np.ndarray, valid: np.ndarray,
          depth: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """All masks of one reference (see the module docstring), empty ones too.

    Parameters
    ----------
    directions : numpy.ndarray
        (H, W, 3) unit view directions (observer frame, +Z zenith), NaN where not a pixel.
    sun_direction : numpy.ndarray
        (3,) vector toward the sun (normalised here).
    valid : numpy.ndarray
        (H, W) bool, the scored pixels (a pixel without a finite direction is never valid).
    depth : numpy.ndarray or None
        (H, W) distance to the surface (m), +inf where no surface, or None for a sky reference (then
        the depth masks are absent).

    Returns
    -------
    dict
        name → (H, W) bool mask, in the order of :data:`SKY_MASKS` then :data:`DEPTH_MASKS`.

    Raises
    ------
    InputError
        If a shape or type is wrong, the sun direction is not a finite non-zero 3-vector, or a depth
        is NaN or negative on a valid pixel.
    """
    directions, valid = check_geometry(directions, valid)
    valid = valid & np.all(np.isfinite(directions), axis=-1)
    e = elevation(directions)
    gamma = sun_angle(directions, sun_direction)
    with np.errstate(invalid="ignore"):
        up = valid & (e >= 0.0)
        down = valid & (e < 0.0)
        result = {"all": valid.copy()}
        if depth is None:
            sky = up
        else:
            depth = _check_depth(depth, valid)
            surface = valid & np.isfinite(depth)
            sky = up & ~surface
        result["sky"] = sky
        result["above_10deg"] = sky & (e >= math.radians(HIGH_SKY_DEG))
        result["near_horizon"] = sky & (e < math.radians(HORIZON_BAND_DEG))
        result["circumsolar"] = sky & (gamma < math.radians(CIRCUMSOLAR_DEG))
        result["ground"] = down
        if depth is not None:
            result["surfaces"] = surface
            result["near"] = surface & (depth < NEAR_DEPTH_M)
            result["mid"] = surface & (depth >= NEAR_DEPTH_M) & (depth < FAR_DEPTH_M)
            result["far"] = surface & (depth >= FAR_DEPTH_M)
    return result


def check_geometry(directions, valid) -> tuple[np.ndarray, np.ndarray]:
    """``directions`` as a float (H, W, 3) array and ``valid`` as a bool (H, W) array, checked.

    Parameters
    ----------
    directions : array_like
        (H, W, 3) unit view directions.
    valid : array_like
        (H, W) bool, the scored pixels.

    Returns
    -------
    tuple of numpy.ndarray
        (directions as float, valid).

    Raises
    ------
    InputError
        If a shape is wrong or ``valid`` is not bool.
    """
    directions = np.asarray(directions, dtype=float)
    if directions.ndim != 3 or directions.shape[2] != 3:
        raise InputError("directions", directions.shape, "must have shape (H, W, 3)")
    valid = np.asarray(valid)
    if valid.shape != directions.shape[:2]:
        raise InputError("valid", valid.shape, f"must have the directions' shape {directions.shape[:2]}")
    if valid.dtype != bool:
        raise InputError("valid", str(valid.dtype), "must be a bool array")
    return directions, valid


def _check_depth(depth, valid: np.ndarray) -> np.ndarray:
    """``depth`` as a float (H, W) array of ``valid``'s shape, or InputError.

    Neither NaN nor negative on a valid pixel.
    """
    depth = np.asarray(depth, dtype=float)
    if depth.shape != valid.shape:
        raise InputError("depth", depth.shape, f"must have shape {valid.shape}")
    with np.errstate(invalid="ignore"):
        bad = valid & (np.isnan(depth) | (depth < 0.0))
    if bad.any():
        raise InputError("depth", float(depth[bad][0]), "must be >= 0 (metres, +inf where no surface) "
                         f"on every valid pixel ({int(bad.sum())} pixels are not)")
    return depth


def _unit_sun(sun_direction) -> np.ndarray:
    """``sun_direction`` as a finite unit 3-vector, or InputError."""
    sun = np.asarray(sun_direction, dtype=float)
    if sun.shape != (3,) or not np.all(np.isfinite(sun)):
        raise InputError("sun_direction", sun.tolist() if sun.ndim else sun, "must be a finite 3-vector")
    norm = float(np.linalg.norm(sun))
    if norm == 0.0:
        raise InputError("sun_direction", sun.tolist(), "must not be zero")
    return sun / norm
