"""The standard suite: the Cases every model is scored on, and the quick subset.

Full suite: atmospheres earth-bruneton,
earth-preetham at turbidity 2, 5 and 10, and mars; sun elevations −4, −2, 0, 2, 5, 10,
20, 40, 70 and 90°; observers at 2 m and 10 km; latlong and fisheye views; rgb and
spectral modes — 400 sky Cases; plus five daytime earth-bruneton Cases over a black
ground (sun 10, 20, 40, 70 and 90°, observer 2 m, latlong, rgb), the setup of Hillaire
2020's comparison of Bruneton's model with a path tracer (``validate.paper_figures``);
and 80 aerial Cases (``aerial_suite_case``): the distance ladder from 2 m and the terrain
from 2 m, 2 km (its default view) and 10 km, earth-bruneton and earth-preetham at turbidity 5, five suns (5, 15 and
40° to the left of the view, 5° in front of it: forward glow, 15° behind it: back-scatter),
rgb and spectral, each with the perspective camera of its scene's default view
(``scenes.aerial.DEFAULT_VIEWS``) — 485 in all. The quick subset is a handful of them at low
resolution, one of them aerial, for ``skyref demo`` and CI. ``polarized_suite`` makes every Case of
either polarised (``skyref suite --polarized``): the same ids, other Cases, so other references.
"""

import math
from dataclasses import dataclass, replace
from itertools import product

from skyref.atmosphere.presets import load_atmosphere
from skyref.scenes.aerial import DEFAULT_VIEWS
from skyref.scenes.case import MODES, Case

#: (preset, turbidity or None) of the sky Cases' atmospheres.
ATMOSPHERES = (("earth-bruneton", None), ("earth-preetham", 2.0), ("earth-preetham", 5.0),
               ("earth-preetham", 10.0), ("mars", None))
#: Sun elevations (degrees) of the sky Cases: twilight below the horizon to the zenith.
SUN_ELEVATIONS = (-4.0, -2.0, 0.0, 2.0, 5.0, 10.0, 20.0, 40.0, 70.0, 90.0)
#: Observer altitudes (m) of the sky Cases: on the ground and at airliner height.
ALTITUDES = (2.0, 10e3)
#: Projections of the sky Cases (a subset of ``scenes.projection.PROJECTIONS``).
SKY_PROJECTIONS = ("latlong", "fisheye")
#: The sun's azimuth (degrees) in the sky Cases.
SUN_AZIMUTH = 0.0
#: Sun elevations (degrees) of the black-ground earth-bruneton Cases (:func:`black_ground_case`).
BLACK_GROUND_SUN_ELEVATIONS = (10.0, 20.0, 40.0, 70.0, 90.0)

#: (preset, turbidity or None) of the aerial Cases' atmospheres.
AERIAL_ATMOSPHERES = (("earth-bruneton", None), ("earth-preetham", 5.0))
#: Where the sun is seen from the camera of an aerial Case: its azimuth (degrees) from the view's.
SUN_SIDES = {"front": 0.0, "left": 90.0, "behind": 180.0}
#: (sun elevation in degrees, side of :data:`SUN_SIDES`) of the aerial Cases.
AERIAL_SUNS = ((5.0, "left"), (15.0, "left"), (40.0, "left"), (5.0, "front"), (15.0, "behind"))
#: Observer altitudes (m) per aerial scene: from 10 km no perspective view holds the whole ladder
#: (its columns lie 6° to 87° below the horizontal), so it is seen from the ground only.
AERIAL_ALTITUDES = {"distance-ladder": (2.0,), "terrain": (2.0, 2e3, 10e3)}
#: Camera size (width, height) per aerial scene in the standard suite: the ladder's 1.5° panels in
#: a strip of the 60° view about the horizon (6 pixels across), the terrain in its whole view.
AERIAL_SIZES = {"distance-ladder": (512, 32), "terrain": (128, 64)}


@dataclass(frozen=True)
class SuiteCase:
    """A named Case with the sample budget of its reference.

    Attributes
    ----------
    case_id : str
        Its stable name (``case_id``, ``aerial_case_id``).
    case : Case
        The Case.
    spp : int
        Samples per pixel of its reference.
    """

    case_id: str
    case: Case
    spp: int


def case_id(atmosphere: str, turbidity: float | None, sun: float, altitude: float, projection: str,
            mode: str, albedo: float | None = None) -> str:
    """A stable, readable name of a sky Case, e.g. ``earth-preetham-T5_sun+05_h2m_latlong_rgb``.

    A ground albedo other than the preset's adds ``-albedo<A>``, e.g.
    ``earth-bruneton-albedo0_sun+40_h2m_latlong_rgb``.

    Parameters
    ----------
    atmosphere : str
        The preset's name.
    turbidity : float or None
        Its turbidity, or None.
    sun : float
        The sun's elevation (deg).
    altitude : float
        The observer's altitude (m).
    projection : str
        The camera's projection.
    mode : str
        "rgb" or "spectral".
    albedo : float, optional
        A ground albedo other than the preset's, dimensionless.

    Returns
    -------
    str
        The name.
    """
    name = atmosphere_name(atmosphere, turbidity)
    if albedo is not None:
        name += f"-albedo{albedo:g}"
    return f"{name}_sun{sun:+03.0f}_h{_height(altitude)}_{projection}_{mode}"


def aerial_case_id(scene: str, atmosphere: str, turbidity: float | None, sun: float, side: str, altitude: float,
                   mode: str) -> str:
    """A stable, readable name of an aerial Case.

    E.g. ``aerial-terrain_earth-preetham-T5_sun+15-behind_h10km_spectral``.

    Parameters
    ----------
    scene : str
        The aerial scene.
    atmosphere : str
        The preset's name.
    turbidity : float or None
        Its turbidity, or None.
    sun : float
        The sun's elevation (deg).
    side : str
        Where the sun is seen from the camera, a key of :data:`SUN_SIDES`.
    altitude : float
        The observer's altitude (m).
    mode : str
        "rgb" or "spectral".

    Returns
    -------
    str
        The name.
    """
    return (f"aerial-{scene}_{atmosphere_name(atmosphere, turbidity)}_sun{sun:+03.0f}-{side}"
            f"_h{_height(altitude)}_{mode}")


def atmosphere_name(atmosphere: str, turbidity: float | None) -> str:
    """A preset's name with its turbidity, e.g. ``earth-preetham-T5``, or just ``earth-bruneton``.

    Parameters
    ----------
    atmosphere : str
        The preset's name.
    turbidity : float or None
        Its turbidity, or None.

    Returns
    -------
    str
        The name.
    """
    return atmosphere if turbidity is None else f"{atmosphere}-T{turbidity:g}"


def _height(altitude: float) -> str:
    """An altitude (m) as a name's part: ``2m``, ``10km``."""
    return f"{altitude:g}m" if altitude < 1e3 else f"{altitude / 1e3:g}km"


def suite_case(atmosphere: str, turbidity: float | None, sun: float, altitude: float, projection: str,
               mode: str, width: int, spp: int, albedo: float | None = None) -> SuiteCase:
    """A sky Case of a preset, named by ``case_id``.

    The camera is ``width`` pixels wide, half as high for latlong, square for fisheye; the sun
    at azimuth ``SUN_AZIMUTH``.

    Parameters
    ----------
    atmosphere : str
        The preset's name.
    turbidity : float or None
        Its turbidity, or None.
    sun : float
        The sun's elevation above the horizon (deg).
    altitude : float
        The observer's altitude (m).
    projection : str
        "latlong" or "fisheye".
    mode : str
        "rgb" or "spectral".
    width : int
        The film's width (px).
    spp : int
        Samples per pixel of its reference.
    albedo : float, optional
        A ground albedo instead of the preset's, dimensionless.

    Returns
    -------
    SuiteCase
        The named Case.
    """
    camera = {"projection": projection, "width": width, "height": width // 2 if projection == "latlong" else width}
    air = load_atmosphere(atmosphere, turbidity)
    if albedo is not None:
        air = air.with_albedo(albedo)
    case = Case(air, math.radians(sun), math.radians(SUN_AZIMUTH), altitude, camera, mode)
    return SuiteCase(case_id(atmosphere, turbidity, sun, altitude, projection, mode, albedo), case, spp)


def aerial_suite_case(scene: str, atmosphere: str, turbidity: float | None, sun: float, side: str, altitude: float,
                      mode: str, size: tuple[int, int], spp: int) -> SuiteCase:
    """An aerial Case, with its scene's default view's perspective camera, named by ``aerial_case_id``.

    The camera is that of ``DEFAULT_VIEWS`` (framed alike from any altitude).

    Parameters
    ----------
    scene : str
        The aerial scene (``scenes.aerial``).
    atmosphere : str
        The preset's name.
    turbidity : float or None
        Its turbidity, or None.
    sun : float
        The sun's elevation above the horizon (deg).
    side : str
        Where the sun is seen from the camera, a key of :data:`SUN_SIDES`.
    altitude : float
        The observer's altitude (m).
    mode : str
        "rgb" or "spectral".
    size : tuple of int
        The film's (width, height) (px).
    spp : int
        Samples per pixel of its reference.

    Returns
    -------
    SuiteCase
        The named Case.
    """
    air = load_atmosphere(atmosphere, turbidity)
    view = DEFAULT_VIEWS[scene]
    camera = {"projection": "perspective", "width": size[0], "height": size[1],
              **view.camera(air.ground_radius, altitude)}
    case = Case(air, math.radians(sun), math.radians(view.azimuth_deg + SUN_SIDES[side]), altitude, camera, mode,
                scene)
    return SuiteCase(aerial_case_id(scene, atmosphere, turbidity, sun, side, altitude, mode), case, spp)


def aerial_suite(spp: int = 256) -> list[SuiteCase]:
    """The standard suite's 80 aerial Cases (module docstring), at :data:`AERIAL_SIZES`.

    Parameters
    ----------
    spp : int, optional
        Samples per pixel of their references (default 256).

    Returns
    -------
    list of SuiteCase
        The Cases.
    """
    return [aerial_suite_case(scene, a, t, sun, side, h, m, AERIAL_SIZES[scene], spp)
            for scene, altitudes in AERIAL_ALTITUDES.items()
            for (a, t), (sun, side), h, m in product(AERIAL_ATMOSPHERES, AERIAL_SUNS, altitudes, MODES)]


def black_ground_case(sun: float, width: int, spp: int) -> SuiteCase:
    """A daytime earth-bruneton Case over a black ground (albedo 0), observer 2 m, latlong, rgb.

    The setup of Hillaire 2020's RMSE of Bruneton's model (``validate.paper_figures``).

    Parameters
    ----------
    sun : float
        The sun's elevation (deg).
    width : int
        The film's width (px).
    spp : int
        Samples per pixel of its reference.

    Returns
    -------
    SuiteCase
        The named Case.
    """
    return suite_case("earth-bruneton", None, sun, 2.0, "latlong", "rgb", width, spp, albedo=0.0)


def standard_suite(width: int = 128, spp: int = 256) -> list[SuiteCase]:
    """The full standard suite (485 Cases).

    Parameters
    ----------
    width : int, optional
        The sky Cases' film width (px), default 128; aerial Cases are at :data:`AERIAL_SIZES`.
    spp : int, optional
        Samples per pixel of every reference (default 256).

    Returns
    -------
    list of SuiteCase
        The Cases.
    """
    return ([suite_case(a, t, s, h, p, m, width, spp)
             for (a, t), s, h, p, m in product(ATMOSPHERES, SUN_ELEVATIONS, ALTITUDES, SKY_PROJECTIONS, MODES)]
            + [black_ground_case(s, width, spp) for s in BLACK_GROUND_SUN_ELEVATIONS] + aerial_suite(spp))


#: (atmosphere, turbidity, sun elevation, altitude, projection, mode) of the quick subset.
QUICK = (("earth-bruneton", None, 5.0, 2.0, "latlong", "rgb"),
         ("earth-bruneton", None, 40.0, 2.0, "latlong", "rgb"),
         ("earth-preetham", 5.0, 20.0, 2.0, "latlong", "rgb"),
         ("earth-bruneton", None, 10.0, 2.0, "fisheye", "spectral"),
         ("mars", None, 40.0, 2.0, "latlong", "rgb"))
#: Sun elevation (degrees) of the quick subset's black-ground Case.
QUICK_BLACK_GROUND_SUN = 40.0
#: (scene, atmosphere, turbidity, sun elevation, side, altitude, mode) and camera size of the quick
#: subset's aerial Case: the distance ladder in a 128 × 8 strip (8 rows of 0.47° about the horizon,
#: each panel about 3 pixels across), small enough for CI.
QUICK_AERIAL = ("distance-ladder", "earth-bruneton", None, 15.0, "behind", 2.0, "rgb")
QUICK_AERIAL_SIZE = (128, 8)


def quick_suite(width: int = 48, spp: int = 1024) -> list[SuiteCase]:
    """The quick subset at low resolution, for ``skyref demo`` and CI.

    The five Cases of :data:`QUICK` and one black-ground Case, ``width`` pixels wide, and the
    aerial Case :data:`QUICK_AERIAL`.

    Parameters
    ----------
    width : int, optional
        The sky Cases' film width (px), default 48.
    spp : int, optional
        Samples per pixel of every reference (default 1024).

    Returns
    -------
    list of SuiteCase
        The Cases.
    """
    return ([suite_case(*spec, width=width, spp=spp) for spec in QUICK]
            + [black_ground_case(QUICK_BLACK_GROUND_SUN, width, spp),
               aerial_suite_case(*QUICK_AERIAL, size=QUICK_AERIAL_SIZE, spp=spp)])


def polarized_suite(cases: list[SuiteCase]) -> list[SuiteCase]:
    """The same Cases solved for polarised light (``Case.polarized``), under the same ids and spp.

    Their Case JSON adds ``"polarized": true``, so their references are cached under other keys; the
    ids stay, so an engine's images ``<case id>.exr`` are scored against the polarised intensity.

    Parameters
    ----------
    cases : list of SuiteCase
        The Cases (of ``standard_suite`` or ``quick_suite``).

    Returns
    -------
    list of SuiteCase
        The polarised Cases, in order.
    """
    return [replace(c, case=replace(c.case, polarized=True)) for c in cases]
