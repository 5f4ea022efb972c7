"""The physical description of a planetary atmosphere.

An ``Atmosphere`` is a planet (ground and top-of-atmosphere radii, Lambertian
ground albedo) and a list of ``Constituent``s. Each constituent has sea-level
scattering and absorption coefficients β(λ) (m⁻¹), a density profile ρ(h) and a
phase function; its local coefficients are ρ(h)·β(λ). Coefficients add over
constituents (seed Eq. 4, 8) and extinction is βex = βab + βsc (seed Eq. 9).

Shapes: ``altitude`` broadcasts; ``wavelength`` is 1-D (nm); results have shape
``altitude.shape + (len(wavelength),)``.
"""

from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from skyref.atmosphere.aerosol import TurbidityAerosol
from skyref.atmosphere.coefficients import (Coefficient, ConstantCoefficient, PowerLawCoefficient,
                                          TabulatedCoefficient)
from skyref.atmosphere.density import DensityProfile, density_from_dict
from skyref.atmosphere.ozone import OzoneAbsorption
from skyref.atmosphere.phase import PhaseFunction, phase_from_dict
from skyref.atmosphere.rayleigh import RayleighAir
from skyref.errors import InputError, checked_keys, in_range, positive, typed_from_dict

#: The keys of an atmosphere file's top level and of its ``[planet]`` table.
_FILE_KEYS = ("name", "description", "references", "planet", "constituents")
_PLANET_KEYS = ("ground_radius", "top_radius", "ground_albedo")


def _profile(density: DensityProfile, altitude: np.ndarray) -> np.ndarray:
    return density(np.asarray(altitude, dtype=float))[..., None]


def _spectrum(coefficient: Coefficient, wavelength: np.ndarray) -> np.ndarray:
    return coefficient(np.atleast_1d(np.asarray(wavelength, dtype=float)))


def coefficient_from_dict(data: dict[str, Any], where: str = "coefficient") -> Coefficient:
    """Build a coefficient from its TOML table, dispatching on ``type``; ``where`` is the table's
    path in error messages (``errors.typed_from_dict``)."""
    kinds = {"constant": ConstantCoefficient, "power_law": PowerLawCoefficient,
             "tabulated": TabulatedCoefficient, "rayleigh_air": RayleighAir,
             "turbidity": TurbidityAerosol, "ozone": OzoneAbsorption}
    return typed_from_dict(data, kinds, where)


@dataclass(frozen=True)
class Constituent:
    """One kind of matter: air molecules, aerosols, ozone, dust.

    ``scattering`` and ``absorption`` are β(λ) at unit density (m⁻¹); ``phase`` is
    None for a purely absorbing constituent.
    """

    name: str
    density: DensityProfile
    scattering: Coefficient = field(default_factory=lambda: ConstantCoefficient(0.0))
    absorption: Coefficient = field(default_factory=lambda: ConstantCoefficient(0.0))
    phase: PhaseFunction | None = None

    def scattering_coefficient(self, altitude: np.ndarray, wavelength: np.ndarray) -> np.ndarray:
        """βsc(h, λ) = ρ(h)·βsc(λ), m⁻¹."""
        return _profile(self.density, altitude) * _spectrum(self.scattering, wavelength)

    def absorption_coefficient(self, altitude: np.ndarray, wavelength: np.ndarray) -> np.ndarray:
        """βab(h, λ) = ρ(h)·βab(λ), m⁻¹."""
        return _profile(self.density, altitude) * _spectrum(self.absorption, wavelength)

    def extinction(self, wavelength: np.ndarray) -> np.ndarray:
        """βex(λ) = βsc(λ) + βab(λ) at unit density, m⁻¹ (seed Eq. 9)."""
        return _spectrum(self.scattering, wavelength) + _spectrum(self.absorption, wavelength)

    def to_dict(self) -> dict[str, Any]:
        data = {"name": self.name, "density": self.density.to_dict(),
                "scattering": self.scattering.to_dict(), "absorption": self.absorption.to_dict()}
        if self.phase is not None:
            data["phase"] = self.phase.to_dict()
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any], where: str = "constituent") -> "Constituent":
        """The constituent of a ``[[constituents]]`` table; ``where`` is its path in error messages
        (``constituents[1]``), every key checked (``errors.checked_keys``)."""
        checked_keys(data, [f.name for f in fields(cls)], where)
        if "name" not in data or "density" not in data:
            raise InputError(where, data, "needs a name and a density")
        zero = {"type": "constant", "value": 0.0}
        phase = data.get("phase")
        constituent = cls(name=str(data["name"]), density=density_from_dict(data["density"], f"{where}.density"),
                          scattering=coefficient_from_dict(data.get("scattering", zero), f"{where}.scattering"),
                          absorption=coefficient_from_dict(data.get("absorption", zero), f"{where}.absorption"),
                          phase=None if phase is None else phase_from_dict(phase, f"{where}.phase"))
        if constituent.phase is None and data.get("scattering", zero) != zero:
            raise InputError(f"constituents.{constituent.name}.phase", None,
                             "a scattering constituent needs a phase function")
        return constituent


@dataclass(frozen=True)
class Atmosphere:
    """A spherical planet with a layered atmosphere. Radii in m, albedo in [0, 1]."""

    name: str
    ground_radius: float
    top_radius: float
    ground_albedo: float
    constituents: tuple[Constituent, ...]
    description: str = ""
    references: tuple[str, ...] = ()

    def __post_init__(self):
        positive("planet.ground_radius", self.ground_radius)
        if not positive("planet.top_radius", self.top_radius) > self.ground_radius:
            raise InputError("planet.top_radius", self.top_radius,
                             f"must exceed ground_radius ({self.ground_radius})")
        in_range("planet.ground_albedo", self.ground_albedo, 0.0, 1.0)
        names = [c.name for c in self.constituents]
        if len(set(names)) != len(names):
            raise InputError("constituents.name", names, "names must be unique")
        object.__setattr__(self, "constituents", tuple(self.constituents))
        object.__setattr__(self, "references", tuple(self.references))

    @property
    def thickness(self) -> float:
        """Height of the top of the atmosphere above the ground, m."""
        return self.top_radius - self.ground_radius

    def constituent(self, name: str) -> Constituent:
        for c in self.constituents:
            if c.name == name:
                return c
        raise InputError("constituent", name, f"not in atmosphere {self.name!r}")

    def scattering_coefficient(self, altitude: np.ndarray, wavelength: np.ndarray) -> np.ndarray:
        """Total βsc(h, λ), m⁻¹ (seed Eq. 8)."""
        return sum(c.scattering_coefficient(altitude, wavelength) for c in self.constituents)

    def absorption_coefficient(self, altitude: np.ndarray, wavelength: np.ndarray) -> np.ndarray:
        """Total βab(h, λ), m⁻¹."""
        return sum(c.absorption_coefficient(altitude, wavelength) for c in self.constituents)

    def extinction_coefficient(self, altitude: np.ndarray, wavelength: np.ndarray) -> np.ndarray:
        """Total βex(h, λ) = βsc + βab, m⁻¹ (seed Eq. 9)."""
        return self.scattering_coefficient(altitude, wavelength) + self.absorption_coefficient(altitude, wavelength)

    def with_albedo(self, albedo: float) -> "Atmosphere":
        return replace(self, ground_albedo=albedo)

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "description": self.description, "references": list(self.references),
                "planet": {"ground_radius": self.ground_radius, "top_radius": self.top_radius,
                           "ground_albedo": self.ground_albedo},
                "constituents": [c.to_dict() for c in self.constituents]}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "Atmosphere":
        """The atmosphere of a TOML/JSON document (``to_dict``'s layout); an unknown key in any
        table is an InputError naming it and the nearest valid key (``errors.checked_keys``)."""
        checked_keys(data, _FILE_KEYS, "")
        planet = data.get("planet")
        if not isinstance(planet, dict):
            raise InputError("planet", planet, "missing [planet] table")
        checked_keys(planet, _PLANET_KEYS, "planet")
        for key in ("ground_radius", "top_radius"):
            if key not in planet:
                raise InputError(f"planet.{key}", None, "missing")
        constituents = data.get("constituents", [])
        if not isinstance(constituents, list):
            raise InputError("constituents", constituents, "must be an array of tables")
        return cls(name=str(data.get("name", "custom")),
                   ground_radius=planet["ground_radius"], top_radius=planet["top_radius"],
                   ground_albedo=planet.get("ground_albedo", 0.0),
                   constituents=tuple(Constituent.from_dict(c, f"constituents[{i}]")
                                      for i, c in enumerate(constituents)),
                   description=str(data.get("description", "")),
                   references=tuple(data.get("references", ())))

