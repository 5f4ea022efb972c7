"""Sky sensors: Mitsuba sensors that see the projections of ``skyref.scenes.projection``.

Each sensor emits rays from the observer (``origin``, default the origin of the
observer-local frame) in the direction that the film position maps to, with no
far clip. Every pixel that the projection's mask marks as sky is rendered, all
of it (samples of a fisheye rim pixel that fall beyond the circle see the
horizon); the others (centre outside the fisheye circle) get rays of weight zero
and render black, so the rendered pixels are exactly ``pixel_directions``' mask.

Mitsuba dictionaries (XML takes the same names; ``origin`` is optional, a
``point`` in XML)::

    {"type": "skyref_latlong", "origin": [0, 0, 0],
     "film": {"type": "hdrfilm", "width": W, "height": H, "rfilter": {"type": "box"}}}
    {"type": "skyref_fisheye", "film": {...}}
    {"type": "skyref_perspective", "fov_deg": 60.0, "azimuth_deg": 0.0, "elevation_deg": 5.0,
     "film": {...}}
    {"type": "skyref_directions", "directions": "x y z, x y z, ...",
     "film": {"type": "hdrfilm", "width": N, "height": 1, "rfilter": {"type": "box"}}}

The perspective angles (degrees, each optional: ``projection.PERSPECTIVE_DEFAULTS``) are
those of the camera metadata. ``directions`` is a string because Mitsuba properties hold
no lists; :func:`directions_property` writes it from an (N, 3) array, and
:func:`sensor_properties` gives a camera's extra properties, whatever its projection.
Film positions follow the film's crop window. The film's reconstruction filter must be ``box`` so that
a pixel averages only its own directions (Mitsuba's default, ``gaussian``, is
refused). In spectral variants the wavelengths are sampled
as Mitsuba's own sensors do (``Sensor.sample_wavelengths``: the response function
of a ``specfilm``, otherwise the RGB-spectrum importance density), so ``hdrfilm``
gives Y = 1 for a flat unit spectrum. Rays carry no differentials. ``to_world`` is
refused: the observer frame is the world frame.

Python subclasses of ``mi.Sensor`` belong to the variant that was current when
the class was created, so the classes are made once per variant
(:func:`sensor_classes`); ``LatLongSensor``, ``FisheyeSensor``, ``PerspectiveSensor``
and ``DirectionsSensor`` are looked up for the current variant.
"""

from __future__ import annotations

from functools import cache

import drjit as dr
import mitsuba as mi
import numpy as np

from skyref.errors import InputError, finite, finite_text
from skyref.atmosphere.arrays import drjit_namespace
from skyref.scenes.projection import PERSPECTIVE_DEFAULTS, Directions, Fisheye, LatLong, Projection
from skyref.scenes.projection import projection as camera_projection

#: Mitsuba plugin name → sensor class name.
PLUGINS = {"skyref_latlong": "LatLongSensor", "skyref_fisheye": "FisheyeSensor",
           "skyref_perspective": "PerspectiveSensor", "skyref_directions": "DirectionsSensor"}


def directions_property(directions) -> str:
    """The ``directions`` property string "x y z, x y z, ..." of an array of directions.

    Parameters
    ----------
    directions : array_like
        Directions in the observer frame, shape (N, 3).

    Returns
    -------
    str
        "x y z, x y z, ...", each component written exactly (``repr`` of its float).
    """
    return ", ".join(" ".join(repr(float(c)) for c in row) for row in np.asarray(directions))


def sensor_properties(camera: dict) -> dict:
    """Sensor properties that camera metadata needs besides its film.

    Parameters
    ----------
    camera : dict
        Camera metadata (``projection`` and, by projection, ``directions`` or the perspective angles).

    Returns
    -------
    dict
        ``directions`` (directions projection), the angles it gives (perspective, degrees), none
        (latlong, fisheye).

    Raises
    ------
    InputError
        If a perspective angle is not finite.
    """
    if camera.get("projection") == "directions":
        return {"directions": directions_property(camera["directions"])}
    if camera.get("projection") == "perspective":
        return {key: finite(key, camera[key]) for key in PERSPECTIVE_DEFAULTS if key in camera}
    return {}


def parsed_directions(text) -> list[list[float]]:
    """Directions in a "x y z, x y z, ..." property string.

    Parameters
    ----------
    text : str
        The ``directions`` property.

    Returns
    -------
    list of list of float
        The directions, N rows of 3 components.

    Raises
    ------
    InputError
        If ``text`` is not a string of comma-separated triples of finite numbers.
    """
    rows = [row.split() for row in text.split(",")] if isinstance(text, str) else [[]]
    if any(len(row) != 3 for row in rows):
        raise InputError("directions", text, 'must be a string "x y z, x y z, ..."')
    return [[finite_text("directions", c) for c in row] for row in rows]


def observer(props: mi.Properties) -> mi.ScalarPoint3f:
    """The ``origin`` property of a sensor.

    Parameters
    ----------
    props : mi.Properties
        The sensor's properties.

    Returns
    -------
    mi.ScalarPoint3f
        The origin (m, observer frame), default (0, 0, 0).

    Raises
    ------
    InputError
        If a component is not finite.
    """
    return mi.ScalarPoint3f([finite("origin", c) for c in props.get("origin", [0.0, 0.0, 0.0])])


def film_size(film: mi.Film) -> tuple[int, int]:
    """Full film size (W, H) in pixels (not the crop window's)."""
    width, height = film.size()
    return int(width), int(height)


def film_position(film: mi.Film, sample: mi.Point2f) -> tuple[mi.Float, mi.Float]:
    """Position on the full film of a sample of the crop window.

    Parameters
    ----------
    film : mi.Film
        The sensor's film.
    sample : mi.Point2f
        Sample in [0, 1)² of the crop window.

    Returns
    -------
    tuple of (mi.Float, mi.Float)
        (u, v) in [0, 1)² of the full film.
    """
    size, crop, offset = (mi.ScalarVector2f(a) for a in (film.size(), film.crop_size(), film.crop_offset()))
    position = (offset + sample * crop) / size
    return position.x, position.y


def pixel_centre(film: mi.Film, u: mi.Float, v: mi.Float) -> tuple[mi.Float, mi.Float]:
    """Film position of the centre of the pixel that contains a film position.

    Parameters
    ----------
    film : mi.Film
        The sensor's film.
    u, v : mi.Float
        Position on the full film, in [0, 1).

    Returns
    -------
    tuple of (mi.Float, mi.Float)
        (u, v) of the pixel's centre.
    """
    width, height = film_size(film)
    return (dr.floor(u * width) + 0.5) / width, (dr.floor(v * height) + 0.5) / height


def sampled_wavelengths(sensor: mi.Sensor, sample: mi.Float, active: mi.Bool):
    """Wavelengths and their importance weight, as Mitsuba's sensors sample them.

    RGB variants have no wavelengths and weight 1.

    Parameters
    ----------
    sensor : mi.Sensor
        The sensor (its film's response in spectral variants).
    sample : mi.Float
        Uniform number in [0, 1).
    active : mi.Bool
        Active lanes.

    Returns
    -------
    tuple
        (wavelengths (nm), weight: dimensionless spectrum).
    """
    if mi.is_spectral:
        return sensor.sample_wavelengths(dr.zeros(mi.SurfaceInteraction3f), sample, active)
    return mi.Color0f(), mi.Spectrum(1.0)


def sky_ray(sensor: mi.Sensor, projection: Projection, origin: mi.ScalarPoint3f,
            time: mi.Float, sample1: mi.Float, sample2: mi.Point2f, active: mi.Bool):
    """Ray from the observer through a film position, and its weight.

    Parameters
    ----------
    sensor : mi.Sensor
        The sensor (its film).
    projection : Projection
        Film position → direction (``skyref.scenes.projection``).
    origin : mi.ScalarPoint3f
        Ray origin (m, observer frame).
    time : mi.Float
        Ray time.
    sample1 : mi.Float
        Uniform number of the wavelengths.
    sample2 : mi.Point2f
        Sample in [0, 1)² of the crop window.
    active : mi.Bool
        Active lanes.

    Returns
    -------
    tuple of (mi.RayDifferential3f, spectrum)
        (the ray, without differentials; its weight: the wavelengths' weight, 0 where the pixel is
        off the sky mask).
    """
    xp = drjit_namespace()
    u, v = film_position(sensor.film(), sample2)
    direction, _ = projection.direction(xp, u, v)
    _, sky = projection.direction(xp, *pixel_centre(sensor.film(), u, v))
    wavelengths, weight = sampled_wavelengths(sensor, sample1, active)
    ray = mi.RayDifferential3f(mi.Point3f(origin), mi.Vector3f(*direction), time, wavelengths)
    return ray, dr.select(sky, weight, 0.0)


def latlong_projection(props: mi.Properties, film: mi.Film) -> Projection:
    """The equirectangular full-sphere projection of the film's size (``props`` unused)."""
    return LatLong(*film_size(film))


def fisheye_projection(props: mi.Properties, film: mi.Film) -> Projection:
    """The hemispherical equidistant fisheye of the film's size (``props`` unused)."""
    return Fisheye(*film_size(film))


def perspective_projection(props: mi.Properties, film: mi.Film) -> Projection:
    """Pinhole view of a sensor's angle properties.

    Parameters
    ----------
    props : mi.Properties
        ``fov_deg``, ``azimuth_deg``, ``elevation_deg`` (degrees; ``PERSPECTIVE_DEFAULTS`` where missing).
    film : mi.Film
        The sensor's film (its size).

    Returns
    -------
    Projection
        The perspective projection.
    """
    width, height = film_size(film)
    angles = {key: props[key] for key in PERSPECTIVE_DEFAULTS if key in props}
    return camera_projection({"projection": "perspective", "width": width, "height": height, **angles})


def directions_projection(props: mi.Properties, film: mi.Film) -> Projection:
    """Projection of a sensor's listed ``directions``, one pixel each.

    Parameters
    ----------
    props : mi.Properties
        The ``directions`` property ("x y z, x y z, ...").
    film : mi.Film
        The sensor's film, N × 1 for N directions.

    Returns
    -------
    Projection
        The directions projection.

    Raises
    ------
    InputError
        If the directions are malformed or the film is not N × 1.
    """
    projection = Directions(parsed_directions(props.get("directions", None)))
    if film_size(film) != (projection.width, 1):
        raise InputError("film", "x".join(map(str, film_size(film))),
                         f"must be {projection.width}x1 for {projection.width} directions")
    return projection


@cache
def _sensor_classes(variant: str) -> dict[str, type]:
    """Sensor classes subclassing the current variant's ``mi.Sensor``; ``variant`` keys the cache."""
    class SkySensor(mi.Sensor):
        """A sensor at ``origin`` whose film maps to directions by ``make_projection``."""

        def __init__(self, props: mi.Properties):
            mi.Sensor.__init__(self, props)
            if "to_world" in props:
                raise InputError("to_world", "given", "sky sensors use the observer frame; set origin")
            if not self.film().rfilter().is_box_filter():
                raise InputError("rfilter", self.film().rfilter().class_name(),
                                 "sky sensors need the box filter: a pixel averages its own directions")
            self.origin = observer(props)
            self.projection = type(self).make_projection(props, self.film())

        def sample_ray_differential(self, time, sample1, sample2, sample3, active=True):
            """Ray (without differentials) through film position ``sample2``, and its weight (``sky_ray``)."""
            return sky_ray(self, self.projection, self.origin, time, sample1, sample2, active)

        def sample_ray(self, time, sample1, sample2, sample3, active=True):
            """Ray through film position ``sample2``, and its weight (``sky_ray``)."""
            ray, weight = sky_ray(self, self.projection, self.origin, time, sample1, sample2, active)
            return mi.Ray3f(ray), weight

        def to_string(self) -> str:
            """Mitsuba's description of the sensor."""
            width, height = film_size(self.film())
            return f"{type(self).__name__}[origin={list(self.origin)}, film={width}x{height}]"

    def subclass(name: str, make_projection, doc: str) -> type:
        return type(name, (SkySensor,), {"make_projection": staticmethod(make_projection), "__doc__": doc})

    return {
        "LatLongSensor": subclass("LatLongSensor", latlong_projection,
                                  "Equirectangular full-sphere sensor (skyref_latlong)."),
        "FisheyeSensor": subclass("FisheyeSensor", fisheye_projection,
                                  "Hemispherical equidistant fisheye, map orientation (skyref_fisheye)."),
        "PerspectiveSensor": subclass("PerspectiveSensor", perspective_projection,
                                      "Pinhole camera without roll or far clip (skyref_perspective)."),
        "DirectionsSensor": subclass("DirectionsSensor", directions_projection,
                                     "One pixel per listed direction on an N x 1 film (skyref_directions)."),
    }


def sensor_classes() -> dict[str, type]:
    """The sensor classes (class name → class) of Mitsuba's current variant."""
    return _sensor_classes(mi.variant())


def __getattr__(name: str) -> type:
    """The sensor class ``name`` of Mitsuba's current variant (``LatLongSensor`` …)."""
    if name in PLUGINS.values():
        return sensor_classes()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def register_sensors() -> None:
    """Register the sky sensors with Mitsuba's current variant; calling again is harmless.

    Call it after ``mi.set_variant`` and again after switching variants.
    """
    classes = sensor_classes()
    for plugin, name in PLUGINS.items():
        mi.register_sensor(plugin, classes[name])
