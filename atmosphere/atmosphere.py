"""The physical description of a planetary atmosphere.

An ``Atmosphere`` is a planet (ground and top-of-atmosphere radii, Lambertian
ground albedo) and a list of ``Constituent``s. Each constituent has sea-level
scattering and absorption coefficients β(λ) (m⁻¹), a density profile ρ(h) and a
phase function; its local coefficients are ρ(h)·β(λ). Coefficients add over
constituents (Hoffman & Preetham 2002, Eqs. 4 and 8) and extinction is βex = βab + βsc
(Hoffman & Preetham 2002, Eq. 9).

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
    """ρ(h) with a trailing wavelength axis of length 1, to multiply a spectrum."""
    return density(np.asarray(altitude, dtype=float))[..., None]


def _spectrum(coefficient: Coefficient, wavelength: np.ndarray) -> np.ndarray:
    """β(λ) (m⁻¹) on the wavelengths (nm) as a 1-D array."""
    return coefficient(np.atleast_1d(np.asarray(wavelength, dtype=float)))


def coefficient_from_dict(data: dict[str, Any], where: str = "coefficient") -> Coefficient:
    """Coefficient built from its TOML table, dispatching on ``type``.

    Parameters
    ----------
    data : dict
        The table: ``type`` (``constant``, ``power_law``, ``tabulated``, ``rayleigh_air``,
        ``turbidity`` or ``ozone``) and that class's fields.
    where : str
        The table's path in error messages (``errors.typed_from_dict``).

    Returns
    -------
    Coefficient
        The coefficient, β(λ) in m⁻¹ at unit density.

    Raises
    ------
    InputError
        If the type is unknown or a field is missing, unknown or invalid.
    """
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
        """Scattering coefficient βsc(h, λ) = ρ(h)·βsc(λ) of the constituent.

        Parameters
        ----------
        altitude : array_like
            Altitudes h above the ground (m), any shape.
        wavelength : array_like
            Vacuum wavelengths λ (nm), a number or 1-D.

        Returns
        -------
        numpy.ndarray
            βsc (m⁻¹), shape ``altitude.shape + (len(wavelength),)``.
        """
        return _profile(self.density, altitude) * _spectrum(self.scattering, wavelength)

    def absorption_coefficient(self, altitude: np.ndarray, wavelength: np.ndarray) -> np.ndarray:
        """Absorption coefficient βab(h, λ) = ρ(h)·βab(λ) of the constituent.

        Parameters
        ----------
        altitude : array_like
            Altitudes h above the ground (m), any shape.
        wavelength : array_like
            Vacuum wavelengths λ (nm), a number or 1-D.

        Returns
        -------
        numpy.ndarray
            βab (m⁻¹), shape ``altitude.shape + (len(wavelength),)``.
        """
        return _profile(self.density, altitude) * _spectrum(self.absorption, wavelength)

    def extinction(self, wavelength: np.ndarray) -> np.ndarray:
        """Extinction coefficient βex(λ) = βsc(λ) + βab(λ) at unit density (Hoffman & Preetham 2002, Eq. 9).

        Parameters
        ----------
        wavelength : array_like
            Vacuum wavelengths λ (nm), a number or 1-D.

        Returns
        -------
        numpy.ndarray
            βex (m⁻¹), shape (len(wavelength),).
        """
        return _spectrum(self.scattering, wavelength) + _spectrum(self.absorption, wavelength)

    def to_dict(self) -> dict[str, Any]:
        """TOML table of the constituent (a ``[[constituents]]`` entry); no ``phase`` key if it has none."""
        data = {"name": self.name, "density": self.density.to_dict(),
                "scattering": self.scattering.to_dict(), "absorption": self.absorption.to_dict()}
        if self.phase is not None:
            data["phase"] = self.phase.to_dict()
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any], where: str = "constituent") -> "Constituent":
        """Constituent of a ``[[constituents]]`` table, every key checked (``errors.checked_keys``).

        Parameters
        ----------
        data : dict
            The table: ``name``, ``density``, optional ``scattering``, ``absorption`` (default
            zero) and ``phase``.
        where : str
            Its path in error messages (``constituents[1]``).

        Returns
        -------
        Constituent
            The constituent.

        Raises
        ------
        InputError
            If a key is unknown, ``name`` or ``density`` is missing, a sub-table is invalid, or a
            scattering constituent has no phase function.
        """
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
    """A spherical planet with a layered atmosphere.

    Radii in m (``top_radius`` > ``ground_radius`` > 0), Lambertian ground albedo in [0, 1],
    constituents with unique names.
    """

    name: str
    ground_radius: float
    top_radius: float
    ground_albedo: float
    constituents: tuple[Constituent, ...]
    description: str = ""
    references: tuple[str, ...] = ()

    def __post_init__(self):
        """Check the radii, the albedo and that constituent names are unique (InputError); store tuples."""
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
        """Constituent of a name.

        Parameters
        ----------
        name : str
            The constituent's name.

        Returns
        -------
        Constituent
            The constituent.

        Raises
        ------
        InputError
            If the atmosphere has no constituent of that name.
        """
        for c in self.constituents:
            if c.name == name:
                return c
        raise InputError("constituent", name, f"not in atmosphere {self.name!r}")

    def scattering_coefficient(self, altitude: np.ndarray, wavelength: np.ndarray) -> np.ndarray:
        """Total scattering coefficient βsc(h, λ) = Σ_c ρ_c(h)·βsc,c(λ) (Hoffman & Preetham 2002, Eq. 8).

        Parameters
        ----------
        altitude : array_like
            Altitudes h above the ground (m), any shape.
        wavelength : array_like
            Vacuum wavelengths λ (nm), a number or 1-D.

        Returns
        -------
        numpy.ndarray
            βsc (m⁻¹), shape ``altitude.shape + (len(wavelength),)``.
        """
        return sum(c.scattering_coefficient(altitude, wavelength) for c in self.constituents)

    def absorption_coefficient(self, altitude: np.ndarray, wavelength: np.ndarray) -> np.ndarray:
        """Total absorption coefficient βab(h, λ) = Σ_c ρ_c(h)·βab,c(λ).

        Parameters
        ----------
        altitude : array_like
            Altitudes h above the ground (m), any shape.
        wavelength : array_like
            Vacuum wavelengths λ (nm), a number or 1-D.

        Returns
        -------
        numpy.ndarray
            βab (m⁻¹), shape ``altitude.shape + (len(wavelength),)``.
        """
        return sum(c.absorption_coefficient(altitude, wavelength) for c in self.constituents)

    def extinction_coefficient(self, altitude: np.ndarray, wavelength: np.ndarray) -> np.ndarray:
        """Total extinction coefficient βex(h, λ) = βsc + βab (Hoffman & Preetham 2002, Eq. 9).

        Parameters
        ----------
        altitude : array_like
            Altitudes h above the ground (m), any shape.
        wavelength : array_like
            Vacuum wavelengths λ (nm), a number or 1-D.

        Returns
        -------
        numpy.ndarray
            βex (m⁻¹), shape ``altitude.shape + (len(wavelength),)``.
        """
        return self.scattering_coefficient(altitude, wavelength) + self.absorption_coefficient(altitude, wavelength)

    def with_albedo(self, albedo: float) -> "Atmosphere":
        """Copy of the atmosphere with another ground albedo.

        Parameters
        ----------
        albedo : float
            Lambertian ground albedo, dimensionless, in [0, 1].

        Returns
        -------
        Atmosphere
            The copy.

        Raises
        ------
        InputError
            If the albedo lies outside [0, 1].
        """
        return replace(self, ground_albedo=albedo)

    def to_dict(self) -> dict[str, Any]:
        """TOML/JSON document of the atmosphere, read back by ``from_dict``."""
        return {"name": self.name, "description": self.description, "references": list(self.references),
                "planet": {"ground_radius": self.ground_radius, "top_radius": self.top_radius,
                           "ground_albedo": self.ground_albedo},
                "constituents": [c.to_dict() for c in self.constituents]}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "Atmosphere":
        """Atmosphere of a TOML/JSON document in ``to_dict``'s layout.

        Parameters
        ----------
        data : dict
            The document: ``name``, ``description``, ``references``, a ``planet`` table
            (``ground_radius`` and ``top_radius`` in m, ``ground_albedo`` default 0) and the
            ``constituents`` array of tables.

        Returns
        -------
        Atmosphere
            The atmosphere.

        Raises
        ------
        InputError
            If a table or key is missing or invalid; an unknown key in any table names it and the
            nearest valid key (``errors.checked_keys``).
        """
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

