"""Density profiles: the relative amount of a constituent at an altitude.

A profile maps altitude above the ground ``h`` (m) to a dimensionless factor
that multiplies the constituent's sea-level coefficients (m⁻¹). Each profile
lists its ``breakpoints``: the altitudes where it is not smooth, so that
quadrature can split a ray there (see ``optical_depth``).
"""

from dataclasses import dataclass
from typing import Any

import numpy as np

from skyref.errors import positive, table, typed_from_dict


@dataclass(frozen=True)
class ExponentialDensity:
    """ρ(h) = exp(−h/H), H the scale height in m (seed: Rayleigh H ≈ 8 km, Mie H ≈ 1.2 km)."""

    scale_height: float

    def __post_init__(self):
        positive("density.scale_height", self.scale_height)

    def __call__(self, altitude: np.ndarray) -> np.ndarray:
        return np.exp(-np.asarray(altitude, dtype=float) / self.scale_height)

    @property
    def breakpoints(self) -> tuple[float, ...]:
        return ()

    def to_dict(self) -> dict[str, Any]:
        return {"type": "exponential", "scale_height": self.scale_height}


@dataclass(frozen=True)
class ConstantDensity:
    """ρ(h) = 1 at every altitude (a homogeneous shell)."""

    def __call__(self, altitude: np.ndarray) -> np.ndarray:
        return np.ones_like(np.asarray(altitude, dtype=float))

    @property
    def breakpoints(self) -> tuple[float, ...]:
        return ()

    def to_dict(self) -> dict[str, Any]:
        return {"type": "constant"}


@dataclass(frozen=True)
class LayeredDensity:
    """Piecewise-linear ρ(h) through the points (altitudes [m], values), held constant
    beyond the first and last point. The ozone tent (0 at 10 km, 1 at 25 km, 0 at 40 km)
    is ``LayeredDensity((10e3, 25e3, 40e3), (0, 1, 0))``."""

    altitudes: tuple[float, ...]
    values: tuple[float, ...]

    def __post_init__(self):
        altitudes, values = table("density.altitudes", self.altitudes, "density.values", self.values)
        object.__setattr__(self, "altitudes", altitudes)
        object.__setattr__(self, "values", values)

    def __call__(self, altitude: np.ndarray) -> np.ndarray:
        return np.interp(np.asarray(altitude, dtype=float), self.altitudes, self.values)

    @property
    def breakpoints(self) -> tuple[float, ...]:
        return self.altitudes

    def to_dict(self) -> dict[str, Any]:
        return {"type": "layers", "altitudes": list(self.altitudes), "values": list(self.values)}


DensityProfile = ExponentialDensity | ConstantDensity | LayeredDensity


_PROFILES = {"exponential": ExponentialDensity, "constant": ConstantDensity, "layers": LayeredDensity}


def density_from_dict(data: dict[str, Any], where: str = "density") -> DensityProfile:
    """Build a profile from its TOML/JSON table, e.g. ``{"type": "exponential", "scale_height": 8000}``;
    ``where`` is the table's path in error messages (``errors.typed_from_dict``)."""
    return typed_from_dict(data, _PROFILES, where)
