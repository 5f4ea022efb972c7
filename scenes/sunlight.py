"""Sunlight references: the direct sun at the observer and the irradiance on a horizontal surface.

Geometry is the spherical planet of the Case with straight rays: **refraction is ignored**. (On
Earth it lifts the sun at the horizon by about 0.57° and shortens its path; the exact references
here, like the renders, do not bend rays.) The sun is a point (a delta direction), as in the renders.

Direct sun (``direct_sun``): per sun elevation, the exact float64 transmittance T(λ) from the top of
the atmosphere to the observer (``optical_depth.sun_transmittance``: 0 where the ground hides the
sun, e.g. at −1° from 2 m, where the horizon dips only 0.045°; > 0 at −1° from 10 km, where it dips
3.2°) and the sun's irradiance at normal incidence in the mode's units: rgb, T itself (per unit
top-of-atmosphere irradiance per channel); spectral, linear Rec.709 of E_G173(λ)·T(λ) (W m⁻²,
CIE-weighted), with its CIE 1976 u′v′ chromaticity (in rgb mode the channels are taken as Rec.709,
the convention of ``validate.metrics``). ``model_direct_sun`` gives the same for a SUN model.

Horizontal irradiance (``horizontal_irradiance``): on an upward-facing horizontal surface at the
observer, diffuse E_d = ∫_{upper hemisphere} L cos θ dΩ of a rendered latlong or fisheye sky
(Σ_pixels L·w, w = ∫_pixel cos θ dΩ, ``horizontal_weights``), direct E_b = E_sun·T·max(sin e, 0)
and global E_g = E_b + E_d, in the mode's irradiance units (rgb: per unit top-of-atmosphere
irradiance, dimensionless; spectral: Rec.709 W m⁻²). ``irradiancemeter_diffuse`` cross-checks E_d
with Mitsuba's ``irradiancemeter`` sensor at the observer: it sees the sky only, since a camera path
never hits the delta sun (the meter is a sensor, so no next-event estimation happens at it).
"""

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from skyref.atmosphere.models.base import NotCovered, checked_output, mode_radiance, model_call
from skyref.atmosphere.optical_depth import sun_transmittance
from skyref.atmosphere.spectrum import chromaticity_uv, cie_y_normalisation, rec709_to_xyz, xyz_to_rec709
from skyref.errors import InputError
from skyref.scenes.case import Case, sun_direction
from skyref.scenes.projection import pixel_directions, pixel_solid_angles
from skyref.scenes.render import mean_and_stderr, pass_plan, pass_seed, single_thread

#: How the sunlight references treat refraction, stored with them.
REFRACTION = "ignored: straight rays through the spherical atmosphere (on Earth it lifts the horizon sun ~0.57°)"

#: Radius (m) of the disk at the observer that carries the irradiance meter.
METER_RADIUS = 1e-3
#: Passes of an irradiance-meter render (its one pixel takes many samples per pass).
METER_PASSES = 16


@dataclass(frozen=True)
class DirectSun:
    """The direct sun per elevation; rows are NaN where a model does not cover the elevation.

    Attributes
    ----------
    sun_elevation_deg : numpy.ndarray
        Sun elevations (deg), shape (n,).
    observer_altitude : float
        The observer's altitude (m).
    mode : str
        "rgb" or "spectral".
    wavelengths : numpy.ndarray
        The mode's wavelengths (nm), shape (nλ,).
    transmittance : numpy.ndarray
        T, dimensionless in [0, 1], shape (n, nλ).
    irradiance : numpy.ndarray
        Irradiance at normal incidence in the mode's units (rgb: per unit top-of-atmosphere
        irradiance; spectral: Rec.709 W m⁻²), shape (n, 3).
    chromaticity : numpy.ndarray
        Its CIE 1976 u′v′, shape (n, 2); NaN where no sunlight arrives.
    refraction : str
        How refraction is treated (``REFRACTION``).
    not_covered : tuple of (str or None)
        A model's reason per elevation (None where it covers it); empty for the exact sun.
    """

    sun_elevation_deg: np.ndarray
    observer_altitude: float
    mode: str
    wavelengths: np.ndarray
    transmittance: np.ndarray
    irradiance: np.ndarray
    chromaticity: np.ndarray
    refraction: str = REFRACTION
    not_covered: tuple[str | None, ...] = ()


@dataclass(frozen=True)
class HorizontalIrradiance:
    """Irradiance on a horizontal surface at the observer: global = direct + diffuse.

    In the mode's units (rgb: per unit top-of-atmosphere irradiance, dimensionless; spectral:
    Rec.709 W m⁻²), each shape (3,).

    Attributes
    ----------
    global_horizontal : numpy.ndarray
        E_g = E_b + E_d.
    direct_horizontal : numpy.ndarray
        E_b, exact.
    diffuse_horizontal : numpy.ndarray
        E_d, from the rendered sky.
    stderr : numpy.ndarray
        The standard error of diffuse and global.
    """

    global_horizontal: np.ndarray
    direct_horizontal: np.ndarray
    diffuse_horizontal: np.ndarray
    stderr: np.ndarray


def sunlight_case(atmosphere: Any, sun_elevation_deg: float, observer_altitude: float = 2.0,
                  mode: str = "rgb") -> Case:
    """The Case of the direct sun: the sun at azimuth 0 and a one-pixel camera looking at it.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    sun_elevation_deg : float
        The sun's elevation (deg), in [−90, 90].
    observer_altitude : float, optional
        The observer's altitude (m), default 2.
    mode : str, optional
        "rgb" (default) or "spectral".

    Returns
    -------
    Case
        The Case, with a ``directions`` camera.

    Raises
    ------
    InputError
        If a value is invalid (``Case``).
    """
    elevation = math.radians(sun_elevation_deg)
    return Case(atmosphere, elevation, 0.0, observer_altitude, mode=mode,
                camera={"projection": "directions", "directions": [sun_direction(elevation, 0.0).tolist()]})


def _direct_sun(cases: list[Case], transmittance: np.ndarray, not_covered: tuple[str | None, ...] = ()) -> DirectSun:
    """DirectSun of the Cases (one atmosphere, altitude and mode) and their transmittances (n, nλ)."""
    first = cases[0]
    irradiance = mode_radiance(first, transmittance)
    return DirectSun(np.array([math.degrees(c.sun_elevation) for c in cases]), first.observer_altitude, first.mode,
                     first.wavelengths, transmittance, irradiance, chromaticity_uv(rec709_to_xyz(irradiance)),
                     not_covered=not_covered)


def _elevations(sun_elevations_deg) -> np.ndarray:
    """Sun elevations (deg) as a non-empty 1-D float array, or InputError."""
    elevations = np.atleast_1d(np.asarray(sun_elevations_deg, dtype=float))
    if elevations.ndim != 1 or elevations.size == 0:
        raise InputError("sun_elevations_deg", sun_elevations_deg, "must be a non-empty list of degrees")
    return elevations


def direct_sun(atmosphere: Any, sun_elevations_deg, observer_altitude: float = 2.0, mode: str = "rgb") -> DirectSun:
    """The exact direct sun (float64, refraction ignored) at each sun elevation.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    sun_elevations_deg : array_like
        Sun elevations (deg), in [−90, 90], shape (n,).
    observer_altitude : float, optional
        The observer's altitude (m), default 2.
    mode : str, optional
        "rgb" (default) or "spectral".

    Returns
    -------
    DirectSun
        Transmittance, irradiance and chromaticity per elevation.

    Raises
    ------
    InputError
        If the elevations are not a non-empty list of degrees in range, or another value is invalid.
    """
    cases = [sunlight_case(atmosphere, e, observer_altitude, mode) for e in _elevations(sun_elevations_deg)]
    mu_sun = np.array([math.sin(c.sun_elevation) for c in cases])
    return _direct_sun(cases, sun_transmittance(atmosphere, cases[0].wavelengths, observer_altitude, mu_sun))


def model_direct_sun(model: Any, atmosphere: Any, sun_elevations_deg, observer_altitude: float = 2.0,
                     mode: str = "rgb") -> DirectSun:
    """``direct_sun`` from a SUN model's ``sun_transmittance(case)``.

    Parameters
    ----------
    model : Any
        A SUN model.
    atmosphere : Atmosphere
        The atmosphere.
    sun_elevations_deg : array_like
        Sun elevations (deg), in [−90, 90], shape (n,).
    observer_altitude : float, optional
        The observer's altitude (m), default 2.
    mode : str, optional
        "rgb" (default) or "spectral".

    Returns
    -------
    DirectSun
        NaN rows where the model is NotCovered, with its reasons in ``not_covered``.

    Raises
    ------
    InputError
        If an input is invalid.
    ModelError
        If the model raises or returns anything but (nλ,) finite values ≥ 0, naming the sunlight
        Case as "sunlight ATMOSPHERE MODE, sun E°, observer A m".
    """
    elevations = _elevations(sun_elevations_deg)
    cases = [sunlight_case(atmosphere, e, observer_altitude, mode) for e in elevations]

    def row(case: Case, elevation: float) -> tuple[np.ndarray, str | None]:
        case_id = f"sunlight {getattr(atmosphere, 'name', 'atmosphere')} {mode}, sun {elevation:g}°, " \
                  f"observer {observer_altitude:g} m"
        try:
            with model_call(model, case_id, "sun_transmittance"):
                values = model.sun_transmittance(case)
        except NotCovered as reason:
            return np.full(len(case.wavelengths), np.nan), reason.reason
        return checked_output(model, case_id, "sun_transmittance", values, (len(case.wavelengths),)), None

    rows = [row(c, e) for c, e in zip(cases, elevations)]
    return _direct_sun(cases, np.array([r[0] for r in rows]), tuple(r[1] for r in rows))


def horizontal_weights(camera: dict) -> np.ndarray:
    """Cosine-weighted solid angle w = ∫_pixel cos θ dΩ of each pixel over the upper hemisphere.

    latlong (even height, so the horizon is a row edge): exact, Δφ(sin²e_top − sin²e_bottom)/2 =
    Ω_pixel·sin e_centre·cos(Δe/2), Δe = π/H; a row's weights are equal, so any width is exact in
    azimuth. fisheye: Ω_pixel·cos θ_centre (midpoint in cos θ). A pixel value is a mean over the
    pixel, so Σ L·w is exact only where L is constant within each row (latlong) or pixel: the sky
    brightening toward the horizon inside the lowest rows biases it high, falling as 1/rows²
    (benchmarks/README.md).

    Parameters
    ----------
    camera : dict
        A latlong (even height) or fisheye camera.

    Returns
    -------
    numpy.ndarray
        w (sr), shape (H, W); 0 below the horizon and outside the fisheye circle.

    Raises
    ------
    InputError
        If the projection is neither latlong nor fisheye, or a latlong height is odd.
    """
    if camera.get("projection") not in ("latlong", "fisheye"):
        raise InputError("projection", camera.get("projection"), "must be latlong or fisheye (the upper hemisphere)")
    directions, sky = pixel_directions(camera)
    cos_zenith = np.where(sky, directions[..., 2], 0.0)
    weights = pixel_solid_angles(camera) * np.maximum(cos_zenith, 0.0)
    if camera["projection"] == "latlong":
        if camera["height"] % 2:
            raise InputError("height", camera["height"], "must be even (the horizon must be a row edge)")
        return weights * math.cos(0.5 * math.pi / camera["height"])
    return weights


def diffuse_horizontal(weights: np.ndarray, radiance: np.ndarray) -> np.ndarray:
    """The irradiance Σ w·L on a horizontal surface of a sky image.

    Pixels of weight 0 (below the horizon, outside a fisheye) are left out, whatever they hold (a
    model's image may be NaN there).

    Parameters
    ----------
    weights : numpy.ndarray
        ``horizontal_weights`` (sr), shape (H, W).
    radiance : numpy.ndarray
        The sky's radiance in the mode's units, shape (H, W, 3).

    Returns
    -------
    numpy.ndarray
        E_d, the radiance's units × sr, shape (3,).
    """
    return np.einsum("hw,hwc->c", weights, np.where(weights[..., None] > 0, radiance, 0.0))


def horizontal_irradiance(case: Case, rendered: Any) -> HorizontalIrradiance:
    """Global, direct and diffuse irradiance on a horizontal surface at the observer (module docstring).

    Parameters
    ----------
    case : Case
        The Case of the rendered sky, latlong (even height) or fisheye.
    rendered : Any
        A rendered latlong or fisheye sky (``Rendered``: radiance and stderr, shape (H, W, 3)).

    Returns
    -------
    HorizontalIrradiance
        E_g, E_b, E_d and the standard error, in the mode's irradiance units.

    Raises
    ------
    InputError
        If the camera is neither latlong nor fisheye, or a latlong height is odd.
    """
    weights = horizontal_weights(case.camera)
    diffuse = diffuse_horizontal(weights, rendered.radiance)
    stderr = np.sqrt(np.einsum("hw,hwc->c", weights ** 2, rendered.stderr ** 2))
    mu_sun = math.sin(case.sun_elevation)
    transmittance = sun_transmittance(case.atmosphere, case.wavelengths, case.observer_altitude, mu_sun)
    direct = mode_radiance(case, transmittance) * max(mu_sun, 0.0)
    return HorizontalIrradiance(direct + diffuse, direct, diffuse, stderr)


def _meter(case: Case, medium: Any) -> dict[str, Any]:
    """A disk of METER_RADIUS at the observer facing up, carrying an irradiancemeter (1×1 film).

    Inside ``medium`` (its interior and exterior, and the sensor's) and invisible (null BSDF).
    ``medium`` is a second instance of the scene's atmosphere (``sky_scene`` keeps its own): a path
    leaves it through the top sphere into vacuum or continues in the scene's instance after a ground
    bounce, the same air.
    """
    import mitsuba as mi

    from skyref.scenes.sky import SAMPLER, film

    return {"type": "disk", "to_world": mi.ScalarTransform4f().scale(METER_RADIUS), "bsdf": {"type": "null"},
            "interior": medium, "exterior": medium,
            "sensor": {"type": "irradiancemeter", "film": film(case), "sampler": {"type": SAMPLER},
                       "medium": medium}}


def _irradiance_in_mode(image: np.ndarray, mode: str) -> np.ndarray:
    """The film's pixel (3,) in the mode's units.

    As it is in rgb mode; Rec.709 of Mitsuba's relative XYZ × ∫ȳ dλ in spectral mode (as
    ``scenes.render`` does).
    """
    pixel = image.reshape(-1)[:3]
    return pixel if mode == "rgb" else xyz_to_rec709(pixel * cie_y_normalisation())


def irradiancemeter_diffuse(case: Case, spp: int, integrator: str = "volpathmis", seed: int = 0
                            ) -> tuple[np.ndarray, np.ndarray]:
    """Diffuse irradiance at the observer from Mitsuba's ``irradiancemeter``, a cross-check of E_d.

    The meter is a tiny upward disk at the observer, in the sky scene of ``scenes.sky.sky_scene``.
    Only the sky: camera paths never hit the delta sun.

    Parameters
    ----------
    case : Case
        The Case; the observer must be inside the atmosphere.
    spp : int
        Samples, in METER_PASSES passes, seeded as ``scenes.render`` seeds them.
    integrator : str, optional
        One of ``scenes.sky.INTEGRATORS`` (default the stock ``volpathmis``).
    seed : int, optional
        The base seed, default 0.

    Returns
    -------
    tuple of numpy.ndarray
        (E_d, its standard error), in the mode's irradiance units, each shape (3,).

    Raises
    ------
    InputError
        If the observer is not inside the atmosphere, or a setting is invalid.
    """
    import mitsuba as mi

    from skyref.plugins import use_mode
    from skyref.scenes.sky import atmosphere_medium, integrator_dict, sky_scene

    if case.observer_altitude >= case.atmosphere.thickness:
        raise InputError("altitude", case.observer_altitude, "the irradiance meter must be inside the atmosphere")
    use_mode(case.mode)
    meter_case = replace(case, camera={"projection": "latlong", "width": 1, "height": 1})
    scene = sky_scene(meter_case, integrator_dict(integrator), {"meter": _meter(meter_case, atmosphere_medium(case))})
    sensor = next(s for s in scene.sensors() if "IrradianceMeter" in str(s))
    plan = pass_plan(spp, max(1, spp // METER_PASSES))
    with single_thread():
        passes = [_irradiance_in_mode(np.array(mi.render(scene, spp=n, seed=pass_seed(seed, i), sensor=sensor),
                                               dtype=np.float64), case.mode)
                  for i, n in enumerate(plan)]
    mean, stderr = mean_and_stderr(plan, [p[None, None, :] for p in passes])
    return mean[0, 0], stderr[0, 0]
