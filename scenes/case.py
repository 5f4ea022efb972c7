"""A Case: everything that defines one reference image, and nothing about how it is rendered.

Atmosphere (with its ground albedo), sun, observer, camera, mode, and for an aerial
reference its scene (``AERIAL_SCENES``, built by ``skyref.scenes.aerial``; None for a
sky). The renderer and every model read their geometry, sun, atmosphere and units from
it, and the EXR metadata stores it whole (``to_dict``), so a reference can be re-scored or
re-rendered later. Angles are radians inside; ``to_dict`` writes degrees with
``_deg`` in the key, for people reading the JSON.
"""

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from skyref.atmosphere.atmosphere import Atmosphere
from skyref.atmosphere.spectrum import RGB_WAVELENGTHS, SPECTRAL_WAVELENGTHS
from skyref.errors import InputError, finite, in_range, non_negative
from skyref.scenes.projection import check_camera

#: The radiometric modes: three rgb channels, or the spectral bands mapped to linear Rec.709.
MODES = ("rgb", "spectral")
#: The aerial scenes of ``skyref.scenes.aerial`` (kept here so that a Case needs no Mitsuba).
AERIAL_SCENES = ("distance-ladder", "terrain")

#: What the radiance channels mean in each mode (``skyref.atmosphere.spectrum``; the README's "Physics API").
UNITS = {"rgb": "radiance at 680/550/440 nm for unit top-of-atmosphere solar irradiance per channel (sr^-1)",
         "spectral": "linear Rec.709 of the spectral radiance for the ASTM G173 extraterrestrial sun "
                     "(W m^-2 sr^-1, CIE-weighted); X, Y, Z absolute; luminance = 683.002 Y cd/m^2"}


def sun_direction(elevation: float, azimuth: float) -> np.ndarray:
    """Unit vector toward the sun in the observer frame (+Z zenith, azimuth from +X toward +Y).

    Parameters
    ----------
    elevation : float
        The sun's elevation above the horizontal (rad).
    azimuth : float
        The sun's azimuth, from +X toward +Y (rad).

    Returns
    -------
    numpy.ndarray
        The unit vector, dimensionless, shape (3,).
    """
    return np.array([math.cos(elevation) * math.cos(azimuth), math.cos(elevation) * math.sin(azimuth),
                     math.sin(elevation)])


@dataclass(frozen=True)
class Case:
    """One reference: atmosphere, sun, observer, camera, mode and scene.

    Construction checks every field (InputError naming the first bad one).

    Attributes
    ----------
    atmosphere : Atmosphere
        The atmosphere, with its ground albedo.
    sun_elevation : float
        The sun's elevation (rad), in [−π/2, π/2].
    sun_azimuth : float
        The sun's azimuth, from +X toward +Y (rad).
    observer_altitude : float
        The observer's altitude above the ground (m), ≥ 0.
    camera : dict of str to Any
        The projection dict of ``skyref.scenes.projection`` ({"projection", "width", "height"[, ...]}).
    mode : str
        "rgb" or "spectral" (``MODES``).
    scene : str or None
        One of ``AERIAL_SCENES``, or None (a sky: atmosphere and ground only).
    polarized : bool
        Whether the reference solves for polarised light (the Stokes vector; R, G, B its intensity),
        or the scalar radiative transfer of the literature (False).
    """

    atmosphere: Atmosphere
    sun_elevation: float
    sun_azimuth: float = 0.0
    observer_altitude: float = 2.0
    camera: dict[str, Any] = field(default_factory=lambda: {"projection": "latlong", "width": 256, "height": 128})
    mode: str = "rgb"
    scene: str | None = None
    polarized: bool = False

    def __post_init__(self):
        """Check every field: InputError naming the first bad one."""
        in_range("sun_elevation", math.degrees(finite("sun_elevation", self.sun_elevation)), -90.0, 90.0)
        finite("sun_azimuth", self.sun_azimuth)
        non_negative("altitude", self.observer_altitude)
        check_camera(self.camera)  # kept as given: a directions camera's width and height stay optional
        if self.mode not in MODES:
            raise InputError("mode", self.mode, f"must be one of {', '.join(MODES)}")
        if self.scene is not None and self.scene not in AERIAL_SCENES:
            raise InputError("scene", self.scene, f"must be one of {', '.join(AERIAL_SCENES)}")
        if not isinstance(self.polarized, bool):
            raise InputError("polarized", self.polarized, "must be true or false")

    @property
    def sun_direction(self) -> np.ndarray:
        """Unit vector toward the sun in the observer frame, shape (3,) (``sun_direction``)."""
        return sun_direction(self.sun_elevation, self.sun_azimuth)

    @property
    def wavelengths(self) -> np.ndarray:
        """The mode's wavelengths (nm): the three rgb channels (R, G, B order) or the spectral bands."""
        return np.array(RGB_WAVELENGTHS) if self.mode == "rgb" else SPECTRAL_WAVELENGTHS

    def to_dict(self) -> dict[str, Any]:
        """The Case as JSON-ready metadata (angles in degrees, keys ending in ``_deg``).

        "scene" is there only for an aerial Case and "polarized" only for a polarised one, so a
        scalar sky Case's dict, and the cache key made from it, has neither key.

        Returns
        -------
        dict of str to Any
            atmosphere, sun, observer, camera, mode, units[, scene][, polarized].
        """
        data = {"atmosphere": self.atmosphere.to_dict(),
                "sun": {"elevation_deg": math.degrees(self.sun_elevation),
                        "azimuth_deg": math.degrees(self.sun_azimuth),
                        "direction": self.sun_direction.tolist()},
                "observer": {"altitude_m": self.observer_altitude,
                             "frame": "+Z zenith, azimuth from +X toward +Y"},
                "camera": dict(self.camera), "mode": self.mode, "units": UNITS[self.mode]}
        if self.scene is not None:
            data["scene"] = self.scene
        if self.polarized:
            data["polarized"] = True
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "Case":
        """The Case that ``to_dict`` wrote.

        Parameters
        ----------
        data : dict of str to Any
            Metadata as written by ``to_dict``.

        Returns
        -------
        Case
            The Case, checked.

        Raises
        ------
        InputError
            If a key is missing or a value invalid.
        """
        try:
            return cls(atmosphere=Atmosphere.from_dict(data["atmosphere"]),
                       sun_elevation=math.radians(data["sun"]["elevation_deg"]),
                       sun_azimuth=math.radians(data["sun"]["azimuth_deg"]),
                       observer_altitude=data["observer"]["altitude_m"],
                       camera=dict(data["camera"]), mode=data["mode"], scene=data.get("scene"),
                       polarized=data.get("polarized", False))
        except (KeyError, TypeError) as error:
            raise InputError("case", str(error), "incomplete case metadata") from None
