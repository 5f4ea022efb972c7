"""The G-buffer of a Case: what an engine needs, besides the Case's JSON, to render the same image.

Per pixel, at the pixel's centre (where the models are evaluated: ``scenes.projection.pixel_directions``):

``direction.X/Y/Z``
    the unit view direction in the observer frame (+Z zenith, azimuth from +X toward +Y); 0 where
    the pixel is not part of the image (outside the fisheye circle).

and for an aerial Case (``case.scene``), of the first surface the view ray meets (the scene's
shapes, ``scenes.aerial``, or the ground sphere of radius R_g about (0, 0, −(R_g + h_obs))):

``depth.Z``
    its distance from the observer (m), +inf where the pixel sees sky;
``normal.X/Y/Z``
    its unit shading normal in the observer frame (the terrain's interpolated vertex normal),
    turned toward the observer; 0 on sky pixels;
``albedo.R/G/B``
    its Lambertian reflectance at the rgb channels' wavelengths (680/550/440 nm), in either mode;
    0 on sky pixels.

The reference's own ``depth.Z`` AOV is the mean over each pixel's footprint (the box filter), so
the two agree on pixels that see one surface and differ where a pixel spans two (a panel's edge).
The EXR's ``skyref`` header attribute holds ``{"id", "gbuffer": CONVENTIONS}``.
"""

from dataclasses import replace
from pathlib import Path

import numpy as np

from skyref.scenes.case import Case
from skyref.scenes.projection import pixel_directions

#: The G-buffer's file name after the Case id (``skyref suite --export-cases``): ``<case id>.gbuffer.exr``.
GBUFFER_SUFFIX = ".gbuffer.exr"

#: What the channels mean (written into the EXR header).
CONVENTIONS = {
    "direction": "unit view direction at the pixel centre, observer frame (+Z zenith, azimuth from +X toward +Y); "
                 "0 outside the image",
    "depth": "distance (m) from the observer to the first surface (scene or ground sphere) at the pixel centre; "
             "+inf for sky",
    "normal": "unit shading normal of that surface, observer frame, facing the observer; 0 for sky",
    "albedo": "Lambertian reflectance of that surface at 680/550/440 nm; 0 for sky",
}


def gbuffer(case: Case) -> dict[str, np.ndarray]:
    """The G-buffer channels of a Case (module docstring).

    Parameters
    ----------
    case : Case
        The Case; an aerial one (``case.scene``) gets the surface channels too.

    Returns
    -------
    dict of str to numpy.ndarray
        Channel name (``direction.X`` ...) → float64 array of shape (H, W); depth in m, the
        rest dimensionless.
    """
    directions, mask = pixel_directions(case.camera)
    directions = np.where(mask[..., None], directions, 0.0)
    channels = _components("direction", "XYZ", directions)
    if case.scene is not None:
        depth, normal, albedo = surface_hits(case, directions)
        channels |= {"depth.Z": depth} | _components("normal", "XYZ", normal) | _components("albedo", "RGB", albedo)
    return channels


def _components(name: str, components: str, values: np.ndarray) -> dict[str, np.ndarray]:
    """Split (..., k) values into the channels ``<name>.<component>``, one per letter of ``components``."""
    return {f"{name}.{c}": values[..., i] for i, c in enumerate(components)}


def surface_hits(case: Case, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Depth, shading normal and rgb albedo of the first surface along each view direction.

    The nearer of the scene's shapes (traced by Mitsuba in float32, relative to the observer) and
    the ground sphere (float64); the normal is turned toward the observer.

    Parameters
    ----------
    case : Case
        An aerial Case.
    directions : numpy.ndarray
        Unit view directions from the observer (observer frame), shape (..., 3); 0 for none.

    Returns
    -------
    tuple of numpy.ndarray
        Depth (m; +inf for none), shape (...); unit shading normal, shape (..., 3); albedo at the
        rgb channels' wavelengths, dimensionless, shape (..., 3); normal and albedo 0 for none.
    """
    depth, normal, albedo = _shape_hits(case, directions)
    ground, ground_normal = _ground_hits(case, directions)
    on_ground = ground < depth
    depth = np.where(on_ground, ground, depth)
    normal = np.where(on_ground[..., None], ground_normal, normal)
    albedo = np.where(on_ground[..., None], case.atmosphere.ground_albedo, albedo)
    facing = np.sum(normal * directions, axis=-1, keepdims=True) > 0
    normal = np.where(facing, -normal, normal)
    sky = ~np.isfinite(depth)
    return depth, np.where(sky[..., None], 0.0, normal), np.where(sky[..., None], 0.0, albedo)


def _ground_hits(case: Case, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance (m; +inf for a miss) to the ground sphere and its outward unit normal there."""
    from skyref.atmosphere.planet import ground_distance

    radius, altitude = case.atmosphere.ground_radius, case.observer_altitude
    with np.errstate(invalid="ignore"):
        t = ground_distance(np.full(directions.shape[:-1], altitude), np.clip(directions[..., 2], -1.0, 1.0), radius)
    finite = np.isfinite(t)
    point = np.where(finite[..., None], t[..., None] * directions, 0.0) + [0.0, 0.0, radius + altitude]
    return t, point / radius


def _shape_hits(case: Case, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Depth, shading normal and rgb albedo of the first of the scene's shapes along each direction.

    Mitsuba's rgb variant: the shapes' reflectances at the rgb channels' wavelengths.
    """
    import mitsuba as mi

    from skyref.plugins import use_mode
    from skyref.scenes.aerial import aerial_shapes

    use_mode("rgb")
    scene = mi.load_dict({"type": "scene", **aerial_shapes(case.scene, replace(case, mode="rgb"))})
    d = np.asarray(directions, dtype=np.float32).reshape(-1, 3)
    ray = mi.Ray3f(mi.Point3f(0.0), mi.Vector3f(*(mi.Float(np.ascontiguousarray(c)) for c in d.T)))
    hit = scene.ray_intersect(ray)
    valid = np.asarray(hit.is_valid()) & np.any(d != 0, axis=-1)
    depth = np.where(valid, np.asarray(hit.t, dtype=np.float64), np.inf)
    normal = np.asarray(hit.sh_frame.n, dtype=np.float64).reshape(3, -1).T
    albedo = np.asarray(hit.bsdf().eval_diffuse_reflectance(hit), dtype=np.float64).reshape(3, -1).T
    shape = directions.shape
    return depth.reshape(shape[:-1]), normal.reshape(shape), np.where(valid[:, None], albedo, 0.0).reshape(shape)


def write_gbuffer(path: str | Path, case_id: str, case: Case) -> Path:
    """Write the G-buffer of a Case as a float32 EXR, atomically.

    Parameters
    ----------
    path : str or Path
        The EXR to write.
    case_id : str
        The Case's id, stored in the ``skyref`` header attribute.
    case : Case
        The Case.

    Returns
    -------
    Path
        ``path``.
    """
    import json

    import OpenEXR

    from skyref.files import atomic_output

    channels = {name: np.ascontiguousarray(values, dtype=np.float32) for name, values in gbuffer(case).items()}
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage,
              "skyref": json.dumps({"id": case_id, "gbuffer": CONVENTIONS})}
    with atomic_output(path, ".exr") as temporary:
        OpenEXR.File(header, channels).write(str(temporary))
    return Path(path)
