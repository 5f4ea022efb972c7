"""Mitsuba scenes of a sky Case: observer, atmosphere, ground, sun.

The scene lives in the observer-local frame (observer at the origin, +Z zenith,
planet centre at (0, 0, −(R_g + h_obs))):
- the atmosphere medium (``skyref_atmosphere``) inside a null-BSDF sphere at the top
  of the atmosphere; the sensor sits in it unless the observer is above the top;
- the ground: the float64-built mesh of ``scenes.ground`` with a Lambertian BSDF of
  the atmosphere's albedo, the atmosphere outside it;
- the sun: a ``directional`` emitter (a point sun, its disk never seen directly) with
  unit irradiance per channel in ``rgb`` mode and the ASTM G173 extraterrestrial
  spectrum (W m⁻² nm⁻¹) in ``spectral`` mode.
Call ``skyref.plugins.use_mode(case.mode, polarized=polarized_variant(case, integrator))`` first: a
polarised Case rendered by a stock integrator (``STOCK_POLARIZED``) is in Mitsuba's polarised
variant, the integrator nested in ``skyref_stokes`` (``plugins.stokes``), which refers its Stokes
output to the meridian as the fast integrator's; the ground's ``diffuse`` BSDF and the
``directional`` sun are Mitsuba's own, a depolariser and unpolarised there.
"""

from __future__ import annotations

from typing import Any

import mitsuba as mi
import numpy as np

from skyref.atmosphere.spectrum import solar_irradiance
from skyref.errors import InputError
from skyref.plugins import variant_of
from skyref.plugins.jit_atmosphere import TABLE_WAVELENGTHS, atmosphere_property
from skyref.plugins.sensors import sensor_properties
from skyref.scenes.case import Case
from skyref.scenes.ground import ground_mesh
from skyref.scenes.projection import check_camera

#: The sensors' sampler: Mitsuba's correlated multi-jittered sampler, each 2D dimension a
#: jittered k × m grid whose 1D projections are stratified too, each dimension shuffled by its
#: own per-pixel permutation (so samples are uniform and dimensions independent: unbiased, and
#: passes with distinct seeds are independent), with a lower error than ``independent`` at equal
#: spp for the fast integrator, mostly on the pixels the horizon crosses (benchmarks/README.md).
#: (``ldsampler`` is not used: its 1D dimensions share one scramble, so they are not independent.)
SAMPLER = "multijitter"
#: Mitsuba's stock volumetric path tracers, and ours (``plugins.fast``, Lambertian ground):
#: ``fast`` with its default distance proposal, ``fast-density`` with the σs·T (density) one.
INTEGRATORS = ("volpathmis", "volpath", "fast", "fast-density")
#: The fast integrator's names and their distance proposals (``plugins.fast.PROPOSALS``).
FAST_PROPOSALS = {"fast": "sunlit", "fast-density": "density"}
#: The stock integrator that renders a polarised Case (spectral mode, Mitsuba's polarised variant,
#: nested in ``plugins.stokes``): Mitsuba 3.9's volpathmis refuses polarised variants.
STOCK_POLARIZED = "volpath"


def sun_irradiance(case: Case) -> dict[str, Any]:
    """The sun's top-of-atmosphere irradiance as a Mitsuba spectrum.

    Parameters
    ----------
    case : Case
        Gives the mode.

    Returns
    -------
    dict of str to Any
        Unit irradiance per channel (rgb mode), or the ASTM G173 extraterrestrial spectrum
        (W m⁻² nm⁻¹) on ``TABLE_WAVELENGTHS`` (spectral mode).
    """
    if case.mode == "rgb":
        return {"type": "rgb", "value": [1.0, 1.0, 1.0]}
    values = solar_irradiance(TABLE_WAVELENGTHS)
    return {"type": "regular", "wavelength_min": float(TABLE_WAVELENGTHS[0]),
            "wavelength_max": float(TABLE_WAVELENGTHS[-1]), "values": ", ".join(f"{v:.6g}" for v in values)}


def film(case: Case) -> dict[str, Any]:
    """An hdrfilm of the camera's size, box filter, float32; XYZ in spectral mode (converted to Rec.709 by us).

    Parameters
    ----------
    case : Case
        Gives the camera and the mode.

    Returns
    -------
    dict of str to Any
        The Mitsuba film dict.
    """
    camera = check_camera(case.camera)  # width and height filled in for a directions camera
    width, height = camera["width"], camera["height"]
    return {"type": "hdrfilm", "width": width, "height": height, "rfilter": {"type": "box"},
            "pixel_format": "rgb" if case.mode == "rgb" else "xyz", "component_format": "float32"}


def sensor(case: Case, medium: mi.Medium | None) -> dict[str, Any]:
    """The sensor of the Case's camera (``skyref_<projection>`` of ``plugins.sensors``).

    Parameters
    ----------
    case : Case
        Gives the camera and the mode.
    medium : mitsuba.Medium or None
        The medium the sensor sits in; None for an observer above the atmosphere.

    Returns
    -------
    dict of str to Any
        The Mitsuba sensor dict, with ``film`` and the ``SAMPLER``.
    """
    projection = case.camera["projection"]
    data = {"type": f"skyref_{projection}", "film": film(case), "sampler": {"type": SAMPLER},
            **sensor_properties(case.camera)}
    if medium is not None:
        data["medium"] = medium
    return data


def atmosphere_medium(case: Case) -> mi.Medium:
    """The medium plugin (``skyref_atmosphere``) with its mixture phase function, for a Case.

    Parameters
    ----------
    case : Case
        Gives the atmosphere and the observer's altitude.

    Returns
    -------
    mitsuba.Medium
        The medium.
    """
    properties = {"atmosphere": atmosphere_property(case.atmosphere), "observer_altitude": case.observer_altitude}
    return mi.load_dict({"type": "skyref_atmosphere", **properties,
                         "phase": {"type": "skyref_atmosphere_phase", **properties}}, parallel=False)


def ground(case: Case, medium: mi.Medium) -> mi.Mesh:
    """The ground mesh (``scenes.ground``) with a Lambertian BSDF, the atmosphere outside it.

    Parameters
    ----------
    case : Case
        Gives the ground radius and albedo and the observer's altitude.
    medium : mitsuba.Medium
        The atmosphere, the mesh's exterior.

    Returns
    -------
    mitsuba.Mesh
        The mesh, vertices float32 relative to the observer.
    """
    vertices, normals, faces = ground_mesh(case.atmosphere.ground_radius, case.observer_altitude)
    props = mi.Properties()
    props["bsdf"] = mi.load_dict({"type": "diffuse",
                                  "reflectance": {"type": "spectrum", "value": case.atmosphere.ground_albedo}})
    props["exterior"] = medium
    mesh = mi.Mesh("ground", len(vertices), len(faces), props, has_vertex_normals=True)
    parameters = mi.traverse(mesh)
    parameters["vertex_positions"] = mi.Float(vertices.astype(np.float32).ravel())
    parameters["vertex_normals"] = mi.Float(normals.astype(np.float32).ravel())
    parameters["faces"] = mi.UInt32(faces.ravel())
    parameters.update()
    return mesh


def integrator_dict(name: str = "volpathmis", max_depth: int = -1, aovs: bool = False) -> dict[str, Any]:
    """The Mitsuba dict of an integrator of ``INTEGRATORS``.

    Parameters
    ----------
    name : str, optional
        One of ``INTEGRATORS`` (default ``volpathmis``).
    max_depth : int, optional
        Longest path, −1 (default) for unbounded, else ≥ 1; 2 is single scattering.
    aovs : bool, optional
        Ask the fast integrator for its AOVs (``plugins.fast.AOVS``; the stock ones have none).

    Returns
    -------
    dict of str to Any
        The integrator dict.

    Raises
    ------
    InputError
        If the name is unknown, ``max_depth`` is 0 or below −1, or AOVs are asked of a stock integrator.
    """
    if name not in INTEGRATORS:
        raise InputError("integrator", name, f"must be one of {', '.join(INTEGRATORS)}")
    if max_depth == 0 or max_depth < -1:
        raise InputError("max_depth", max_depth, "must be -1 (unbounded) or >= 1")
    if aovs and name not in FAST_PROPOSALS:
        raise InputError("aovs", name, "only the fast integrator has AOVs")
    if name in FAST_PROPOSALS:
        return {"type": "skyref_fast", "max_depth": max_depth, "aovs": aovs, "proposal": FAST_PROPOSALS[name]}
    return {"type": name, "max_depth": max_depth}


def check_integrator(case: Case, name: str) -> None:
    """Check that an integrator can render a Case.

    Aerial scenes need the fast integrator; a polarised Case needs ``fast`` or ``STOCK_POLARIZED``
    in spectral mode (Mitsuba's polarised variant, ``polarized_variant``).

    Parameters
    ----------
    case : Case
        The Case.
    name : str
        The integrator's name (``INTEGRATORS``).

    Raises
    ------
    InputError
        If the Case has an aerial scene and the integrator is not the fast one, or is polarised
        and the integrator is neither ``fast`` nor a stock one that Mitsuba runs polarised, or that
        stock one in rgb mode.
    """
    if case.scene is not None and name not in FAST_PROPOSALS:
        raise InputError("integrator", name, "aerial scenes need the fast integrator")
    if case.polarized and name not in ("fast", STOCK_POLARIZED):
        raise InputError("integrator", name, f"a polarised Case needs the fast integrator (fast) or {STOCK_POLARIZED} "
                                             "in spectral mode (Mitsuba 3.9's volpathmis has no polarised mode)")
    if polarized_variant(case, name):
        variant_of(case.mode, polarized=True)  # the rgb mode refused: no rgb polarised variant


def polarized_variant(case: Case, name: str) -> bool:
    """Whether a Case renders in Mitsuba's polarised variant: polarised, with a stock integrator.

    Parameters
    ----------
    case : Case
        The Case.
    name : str
        The integrator's name (``INTEGRATORS``).

    Returns
    -------
    bool
        True for a polarised Case and an integrator other than the fast one (which carries its own
        Mueller products in the ordinary variants).
    """
    return case.polarized and name not in FAST_PROPOSALS


def sky_scene(case: Case, integrator: dict[str, Any], shapes: dict[str, Any] | None = None) -> mi.Scene:
    """The Mitsuba scene of a Case with an integrator.

    It holds the Case's aerial scene's shapes (``scenes.aerial``; only the fast integrator traces
    them) and any ``shapes`` inside the atmosphere.

    Parameters
    ----------
    case : Case
        The Case.
    integrator : dict of str to Any
        The integrator dict (``integrator_dict``).
    shapes : dict of str to Any, optional
        Name → Mitsuba shape dict or object (observer frame).

    Returns
    -------
    mitsuba.Scene
        The loaded scene.

    Raises
    ------
    InputError
        If the integrator cannot render the Case (``check_integrator``).
    """
    name = "fast" if integrator["type"] == "skyref_fast" else integrator["type"]
    check_integrator(case, name)
    if case.scene is not None:
        from skyref.scenes.aerial import aerial_shapes

        shapes = {**aerial_shapes(case.scene, case), **(shapes or {})}
    if name == "fast":
        integrator = {**integrator, "atmosphere": atmosphere_property(case.atmosphere),
                      "observer_altitude": case.observer_altitude,
                      "ground_albedo": float(case.atmosphere.ground_albedo), "polarized": case.polarized}
    if polarized_variant(case, name):
        if not mi.is_polarized:
            raise InputError("variant", mi.variant(), "a polarised Case with a stock integrator renders in "
                                                      "use_mode(mode, polarized=True)")
        integrator = {"type": "skyref_stokes", "nested": integrator}
    medium = atmosphere_medium(case)
    inside = case.observer_altitude < case.atmosphere.thickness
    r0 = case.atmosphere.ground_radius + case.observer_altitude
    scene = {"type": "scene", "integrator": integrator, "sensor": sensor(case, medium if inside else None),
             "sun": {"type": "directional", "direction": (-case.sun_direction).tolist(),
                     "irradiance": sun_irradiance(case)}}
    if name != "fast":  # ours traces the top and the ground sphere itself, in float64; shapes are scene content
        scene["top"] = {"type": "sphere", "center": [0.0, 0.0, -r0], "radius": case.atmosphere.top_radius,
                        "bsdf": {"type": "null"}, "interior": medium}
        scene["ground"] = ground(case, medium)
    # Serial loading: our Python plugins (sensors, medium, phase, integrator) need the GIL in
    # whichever thread Mitsuba instantiates them, and parallel loading of a scene with two
    # sensors (the sunlight irradiancemeter's) deadlocks on it.
    return mi.load_dict({**scene, **(shapes or {})}, parallel=False)
