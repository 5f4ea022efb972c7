"""Density profiles: the relative amount of a constituent at an altitude.

A profile maps altitude above the ground ``h`` (m) to a dimensionless factor
that multiplies the constituent's sea-level coefficients (m⁻¹). Each profile is
one class, the single source for every path that evaluates it:

- ``rho(xp, h)``: ρ(h), written once against an array namespace (``skyref.atmosphere.arrays``):
  numpy for the physics API (``profile(h)``), Dr.Jit for the Mitsuba medium and phase plugins
  and the fast integrator;
- ``peak``: max over h ≥ 0 of ρ(h), for the plugins' majorant;
- ``breakpoints``: the altitudes (m) where it is not smooth, so that quadrature can split a
  ray there (``optical_depth``, the models);
- ``levels(top)``: the altitudes (m) where the fast integrator cuts a segment into pieces: the
  breakpoints, plus the levels a steep smooth profile needs (an exponential gets one every
  ``SCALE_HEIGHTS_PER_LEVEL`` scale heights);
- ``to_dict()``: its TOML table, ``{"type": kind, field: value, ...}``.

A new profile is one frozen dataclass subclassing ``DensityProfile`` with its TOML type as
``kind``, ``class GaussianLayer(DensityProfile, kind="gaussian")``: defining it registers it in
``PROFILES``, so the TOML loader (``density_from_dict``), the plugins and the fast integrator
all take it. It defines ``rho`` and ``peak``, and ``breakpoints`` or ``levels`` where it has
kinks or is steep.
"""

from dataclasses import asdict, dataclass
from typing import Any, ClassVar

import numpy as np

from skyref.atmosphere.arrays import NUMPY
from skyref.atmosphere.kinds import register_kind
from skyref.errors import positive, table, typed_from_dict

#: Exponential profiles get a level every this many scale heights ...
SCALE_HEIGHTS_PER_LEVEL = 6.0
#: ... up to this many scale heights (above it the density is < e⁻¹⁴ of its base).
NEGLIGIBLE_SCALE_HEIGHTS = 14.0

#: The profile classes by TOML ``type``, filled by defining ``DensityProfile`` subclasses.
PROFILES: dict[str, type] = {}


class DensityProfile:
    """A density profile ρ(h): the base class of every profile (see the module docstring)."""

    #: The profile's TOML ``type``.
    kind: ClassVar[str]

    def __init_subclass__(cls, kind: str, **kwargs):
        """Register the subclass in ``PROFILES``.

        Parameters
        ----------
        kind : str
            Its TOML ``type``, unique among profiles (TypeError otherwise).
        **kwargs
            Passed on to ``object.__init_subclass__``.
        """
        super().__init_subclass__(**kwargs)
        register_kind(PROFILES, cls, kind, "density profile")

    def rho(self, xp, h):
        """Density ρ(h) at altitudes h, in the namespace ``xp``'s arrays.

        Parameters
        ----------
        xp : namespace
            Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
        h : array
            Altitudes above the ground (m), an array of ``xp``.

        Returns
        -------
        array
            ρ(h), dimensionless, an array of ``xp`` of h's shape.
        """
        raise NotImplementedError

    def __call__(self, altitude: np.ndarray) -> np.ndarray:
        """Density ρ(h) in numpy, float64.

        Parameters
        ----------
        altitude : array_like
            Altitudes h above the ground (m), any shape.

        Returns
        -------
        numpy.ndarray
            ρ(h), dimensionless, float64, the shape of ``altitude``.
        """
        return self.rho(NUMPY, np.asarray(altitude, dtype=float))

    @property
    def peak(self) -> float:
        """Maximum of ρ(h) over h ≥ 0, dimensionless."""
        raise NotImplementedError

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Altitudes (m) where ρ is not smooth."""
        return ()

    def levels(self, top: float) -> tuple[float, ...]:
        """Altitudes where the fast integrator cuts segments: the breakpoints in (0, top).

        Parameters
        ----------
        top : float
            Height of the top of the atmosphere above the ground (m).

        Returns
        -------
        tuple of float
            Altitudes (m) in (0, top).
        """
        return tuple(b for b in self.breakpoints if 0 < b < top)

    def to_dict(self) -> dict[str, Any]:
        """The TOML table: the type and the fields (tuples as lists)."""
        fields = {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}
        return {"type": self.kind, **fields}


@dataclass(frozen=True)
class ExponentialDensity(DensityProfile, kind="exponential"):
    """ρ(h) = exp(−h/H), H the scale height in m (Hoffman & Preetham 2002: Rayleigh H ≈ 8 km, Mie H ≈ 1.2 km)."""

    scale_height: float

    def __post_init__(self):
        """Check that H > 0 (InputError)."""
        positive("density.scale_height", self.scale_height)

    def rho(self, xp, h):
        """Density ρ(h) = exp(−h/H).

        Parameters
        ----------
        xp : namespace
            Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
        h : array
            Altitudes above the ground (m), an array of ``xp``.

        Returns
        -------
        array
            ρ(h), dimensionless, an array of ``xp`` of h's shape.
        """
        return xp.exp(-h / self.scale_height)

    @property
    def peak(self) -> float:
        """1, at the ground."""
        return 1.0

    def levels(self, top: float) -> tuple[float, ...]:
        """Altitudes where the fast integrator cuts segments: one every ``SCALE_HEIGHTS_PER_LEVEL``·H.

        The multiples of ``SCALE_HEIGHTS_PER_LEVEL``·H below min(top, ``NEGLIGIBLE_SCALE_HEIGHTS``·H).

        Parameters
        ----------
        top : float
            Height of the top of the atmosphere above the ground (m).

        Returns
        -------
        tuple of float
            Altitudes (m) in (0, top), increasing.
        """
        step = SCALE_HEIGHTS_PER_LEVEL * self.scale_height
        end = min(top, NEGLIGIBLE_SCALE_HEIGHTS * self.scale_height)
        return super().levels(top) + tuple(np.arange(step, end, step).tolist())


@dataclass(frozen=True)
class ConstantDensity(DensityProfile, kind="constant"):
    """ρ(h) = 1 at every altitude (a homogeneous shell)."""

    def rho(self, xp, h):
        """Density ρ(h) = 1.

        Parameters
        ----------
        xp : namespace
            Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
        h : array
            Altitudes above the ground (m), an array of ``xp``.

        Returns
        -------
        array
            ρ(h), dimensionless, an array of ``xp`` of h's shape.
        """
        return xp.full(h, 1.0)

    @property
    def peak(self) -> float:
        """1."""
        return 1.0


@dataclass(frozen=True)
class LayeredDensity(DensityProfile, kind="layers"):
    """Piecewise-linear ρ(h) through the points (altitudes [m], values).

    Held constant beyond the first and last point. The ozone tent (0 at 10 km, 1 at 25 km,
    0 at 40 km) is ``LayeredDensity((10e3, 25e3, 40e3), (0, 1, 0))``.
    """

    altitudes: tuple[float, ...]
    values: tuple[float, ...]

    def __post_init__(self):
        """Check the table (≥ 2 points, altitudes strictly increasing, values ≥ 0; InputError), store tuples."""
        altitudes, values = table("density.altitudes", self.altitudes, "density.values", self.values)
        object.__setattr__(self, "altitudes", altitudes)
        object.__setattr__(self, "values", values)

    def rho(self, xp, h):
        """Density ρ(h) interpolated linearly between the points.

        Parameters
        ----------
        xp : namespace
            Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
        h : array
            Altitudes above the ground (m), an array of ``xp``.

        Returns
        -------
        array
            ρ(h), dimensionless, an array of ``xp`` of h's shape.
        """
        return xp.interp(h, self.altitudes, self.values)

    @property
    def peak(self) -> float:
        """The largest value."""
        return max(self.values)

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """The altitudes of the points (m)."""
        return self.altitudes


def density_from_dict(data: dict[str, Any], where: str = "density") -> DensityProfile:
    """Density profile built from its TOML/JSON table, dispatching on ``type`` (``PROFILES``).

    Parameters
    ----------
    data : dict
        The table, e.g. ``{"type": "exponential", "scale_height": 8000}``.
    where : str
        The table's path in error messages (``errors.typed_from_dict``).

    Returns
    -------
    DensityProfile
        The profile.

    Raises
    ------
    InputError
        If the type is unknown or a field is missing, unknown or invalid.
    """
    return typed_from_dict(data, PROFILES, where)
