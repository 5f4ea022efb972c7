"""Helpers that several models share: checked aerial distances and an atmosphere reduced to its
density profiles.

- ``checked_distances(distance, shape)``: the ``distance`` argument of ``aerial_perspective``
  (m) checked (≥ 0 or +inf, NaN allowed) and broadcast to the directions' shape.
- ``Optics`` / ``profile_optics(atmosphere, wavelengths)``: the atmosphere's constituents grouped
  by density profile, the form in which models that integrate columns (Nishita, Bruneton,
  Hillaire) take the coefficients.
"""

from dataclasses import dataclass
from typing import Any

import numpy as np

from skyref.atmosphere.density import DensityProfile
from skyref.errors import InputError


def checked_distances(distance: Any, shape: tuple[int, ...]) -> np.ndarray:
    """Distances (m) broadcast to ``shape``: ≥ 0 or +inf; NaN allowed (a pixel with no value)."""
    try:
        d = np.asarray(distance, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("distance", distance, "must be an array of numbers (m)") from None
    if np.any(d < 0):
        raise InputError("distance", float(d[d < 0].flat[0]), "must be >= 0 m")
    try:
        return np.broadcast_to(d, shape)
    except ValueError:
        raise InputError("distance", d.shape, f"does not broadcast to the directions' shape {shape}") from None


@dataclass(frozen=True, eq=False)
class Optics:
    """The atmosphere reduced to its distinct density profiles p: extinction βex[p, λ] (m⁻¹ at unit
    density, summed over the constituents sharing p), the scatterers (p, βsc (nλ,), phase) and the
    profiles' breakpoint altitudes (m) strictly inside the atmosphere, ascending."""

    profiles: tuple[DensityProfile, ...]
    extinction: np.ndarray
    scatterers: tuple[tuple[int, np.ndarray, Any], ...]
    breakpoints: np.ndarray

    def angular_scattering(self, mu_scatter: np.ndarray) -> np.ndarray:
        """B[n, p, λ] = Σ_{c on p} βsc,c(λ) Φ_c(μ_s[n]) (m⁻¹ sr⁻¹ at unit density)."""
        total = np.zeros(mu_scatter.shape + self.extinction.shape)
        for p, beta, phase in self.scatterers:
            total[:, p, :] += np.asarray(phase(mu_scatter))[:, None] * beta
        return total


def profile_optics(atmosphere: Any, wavelengths: np.ndarray) -> Optics:
    """``Optics`` of ``atmosphere`` at ``wavelengths`` (nm, 1-D); profiles in the order the
    constituents first use them."""
    profiles: list[DensityProfile] = []
    for constituent in atmosphere.constituents:
        if constituent.density not in profiles:
            profiles.append(constituent.density)
    extinction = np.zeros((len(profiles), len(wavelengths)))
    scatterers = []
    for constituent in atmosphere.constituents:
        p = profiles.index(constituent.density)
        extinction[p] += constituent.extinction(wavelengths)
        if constituent.phase is not None:
            scatterers.append((p, np.asarray(constituent.scattering(wavelengths), dtype=float), constituent.phase))
    breakpoints = sorted({float(b) for p in profiles for b in p.breakpoints if 0 < b < atmosphere.thickness})
    return Optics(tuple(profiles), extinction, tuple(scatterers), np.array(breakpoints))


__all__ = ["Optics", "checked_distances", "profile_optics"]
