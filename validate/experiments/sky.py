"""The sky Cases the experiments render, their references, and the parts of the sky they average.

Every experiment looks at the sky from :data:`OBSERVER_ALTITUDE` (2 m), the sun at azimuth 0,
through a latlong camera (``scenes.projection``: equal-angle pixels over the whole sphere, each
weighted by its exact solid angle, ``pixel_solid_angles``). References come from the
reference cache in ``<output>/references`` (``validate.cache.ReferenceCache``, the folder the
suite uses), so a rerun renders nothing and a suite run in the same folder shares them.

Regions of the upper hemisphere (elevation e of the pixel centre, degrees): ``sky`` e ≥ 0,
``zenith`` e ≥ :data:`ZENITH_MIN_ELEVATION_DEG`, ``horizon`` 0 ≤ e < :data:`HORIZON_MAX_ELEVATION_DEG`.
A region's mean is weighted by solid angle.
"""

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from skyref.atmosphere.atmosphere import Atmosphere
from skyref.errors import InputError
from skyref.scenes.case import Case
from skyref.scenes.preview import LUMINANCE_WEIGHTS
from skyref.scenes.projection import pixel_solid_angles
from skyref.scenes.reference import Reference
from skyref.validate.cache import ReferenceCache
from skyref.validate.evaluate import scored_pixels
from skyref.validate.masks import elevation

OBSERVER_ALTITUDE = 2.0
"""m above the ground."""
ZENITH_MIN_ELEVATION_DEG = 60.0
"""Lowest elevation (degrees) of the ``zenith`` region."""
HORIZON_MAX_ELEVATION_DEG = 10.0
"""The ``horizon`` region is 0 ≤ elevation < this (degrees)."""
REGIONS = ("sky", "zenith", "horizon")
"""The regions of the upper hemisphere (module docstring)."""

Progress = Callable[[str], None]
"""Takes one line of progress."""


def latlong_camera(width: int) -> dict:
    """The experiments' latlong camera, ``width`` × ``width``/2 pixels.

    Parameters
    ----------
    width : int
        Width (pixels), even.

    Returns
    -------
    dict
        The camera (``scenes.projection``).
    """
    return {"projection": "latlong", "width": width, "height": width // 2}


def sky_case(atmosphere: Atmosphere, sun_elevation_deg: float, width: int, mode: str = "rgb") -> Case:
    """The latlong sky of ``atmosphere`` seen from :data:`OBSERVER_ALTITUDE`, the sun at azimuth 0.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    sun_elevation_deg : float
        Sun elevation above the horizon (deg).
    width : int
        Width of the camera (``latlong_camera(width)``, pixels).
    mode : str
        "rgb" or "spectral".

    Returns
    -------
    Case
        The Case.
    """
    return Case(atmosphere, math.radians(sun_elevation_deg), 0.0, OBSERVER_ALTITUDE, latlong_camera(width), mode)


def grouped(rows: list[dict], key: str = "atmosphere") -> dict:
    """Rows grouped by the value of ``key``, in the order the values first appear.

    Parameters
    ----------
    rows : list of dict
        The rows.
    key : str
        The key grouped by.

    Returns
    -------
    dict
        value → the rows that have it.
    """
    groups: dict = {}
    for row in rows:
        groups.setdefault(row[key], []).append(row)
    return groups


def reference_cache(output: str | Path, deterministic: bool = True) -> ReferenceCache:
    """The reference cache of an output folder, ``<output>/references``.

    Parameters
    ----------
    output : str or Path
        The output folder.
    deterministic : bool
        False: rendering on every Dr.Jit thread.

    Returns
    -------
    ReferenceCache
        The cache.
    """
    return ReferenceCache(Path(output) / "references", deterministic)


def reference(cache: ReferenceCache, case: Case, spp: int, label: str, progress: Progress,
              aovs: bool = False) -> Reference:
    """The cached reference of ``case`` with ≥ ``spp`` samples per pixel.

    Parameters
    ----------
    cache : ReferenceCache
        The cache.
    case : Case
        The Case.
    spp : int
        Samples per pixel.
    label : str
        The Case's name in the progress line.
    progress : Progress
        Gets one line, ``label`` and what the cache did.
    aovs : bool
        With the fast integrator's AOVs.

    Returns
    -------
    Reference
        The reference.
    """
    found, what = cache.reference(case, spp, aovs=aovs)
    progress(f"  {label}: {what} ({found.render['spp']} spp, {found.render['seconds']:.1f} s of rendering)")
    return found


def solid_angles(case: Case) -> np.ndarray:
    """Solid angle of each pixel of the ``case``'s view that lies on or above the horizon.

    Parameters
    ----------
    case : Case
        A latlong Case of :func:`sky_case`.

    Returns
    -------
    numpy.ndarray
        (H, W) sr (``scenes.projection.pixel_solid_angles``), 0 elsewhere.
    """
    return np.where(scored_pixels(case.camera)[1], pixel_solid_angles(case.camera), 0.0)


def region_masks(case: Case) -> dict[str, np.ndarray]:
    """Masks of :data:`REGIONS` (module docstring) for the latlong ``case``.

    Parameters
    ----------
    case : Case
        A latlong Case of :func:`sky_case`.

    Returns
    -------
    dict
        region → (H, W) bool.
    """
    directions, valid = scored_pixels(case.camera)
    degrees = np.degrees(elevation(directions))
    return {"sky": valid, "zenith": valid & (degrees >= ZENITH_MIN_ELEVATION_DEG),
            "horizon": valid & (degrees < HORIZON_MAX_ELEVATION_DEG)}


def luminance_channel(image: np.ndarray) -> np.ndarray:
    """Luminance-like channel Y = 0.2126 R + 0.7152 G + 0.0722 B of an image (``scenes.preview``).

    In rgb mode only a fixed weighting of the 680/550/440 nm channels.

    Parameters
    ----------
    image : numpy.ndarray
        (…, 3).

    Returns
    -------
    numpy.ndarray
        (…, 1) float64, in the image's units.
    """
    return np.asarray(image, dtype=np.float64) @ LUMINANCE_WEIGHTS[:, None]


def region_mean(image: np.ndarray, weights: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """The ``weights``-weighted mean of the (H, W, C) ``image`` over ``mask``, shape (C,).

    Parameters
    ----------
    image : numpy.ndarray
        (H, W, C); NaN counts as 0.
    weights : numpy.ndarray
        (H, W) pixel weights (solid angles, sr).
    mask : numpy.ndarray
        (H, W) bool, the region.

    Returns
    -------
    numpy.ndarray
        (C,) in the image's units.

    Raises
    ------
    InputError
        If the mask holds no pixel of positive weight (too coarse a camera for the region).
    """
    w = np.where(mask, weights, 0.0)
    if not w.sum() > 0:
        raise InputError("region", int(np.count_nonzero(mask)), "has no pixel of positive weight at this resolution")
    return np.tensordot(w, np.nan_to_num(image), axes=([0, 1], [0, 1])) / w.sum()


def region_stderr(stderr: np.ndarray, weights: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """The standard error of ``region_mean`` from the pixels' independent standard errors.

    Parameters
    ----------
    stderr : numpy.ndarray
        (H, W, C) per-pixel standard errors.
    weights, mask : numpy.ndarray
        As for ``region_mean``.

    Returns
    -------
    numpy.ndarray
        (C,) in the units of ``stderr``.
    """
    w = np.where(mask, weights, 0.0)
    return np.sqrt(np.tensordot(w ** 2, np.nan_to_num(stderr) ** 2, axes=([0, 1], [0, 1]))) / w.sum()
