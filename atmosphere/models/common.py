"""Helpers that several models share: aerial distances, the atmosphere's coefficients, the sky's length.

- ``checked_distances(distance, shape)``: the ``distance`` argument of ``aerial_perspective``
  (m) checked (≥ 0 or +inf, NaN allowed) and broadcast to the directions' shape.
- ``Optics`` / ``profile_optics(atmosphere, wavelengths)``: the atmosphere's constituents grouped
  by density profile, the form in which models that integrate columns (Nishita, Bruneton,
  Hillaire) take the coefficients.
- ``ObserverCoefficients`` / ``observer_coefficients(atmosphere, altitude, wavelengths)``: the
  Rayleigh, Mie and absorption coefficients at one altitude, the form in which the constant-density
  models (Hoffman & Preetham, the fogs' defaults, O'Neil's mapping) take them.
- ``sky_distance(case, directions, cap)``: the length of the view ray to the top of the atmosphere
  or the ground; ``sun_irradiance_at_observer(case)``: the real atmosphere's transmittance of
  direct sunlight to the observer.
"""

from dataclasses import dataclass
from typing import Any

import numpy as np

from skyref.atmosphere.density import DensityProfile
from skyref.atmosphere.models.base import valid_directions
from skyref.atmosphere.optical_depth import sun_transmittance as _real_sun_transmittance
from skyref.atmosphere.optical_depth import view_distance
from skyref.atmosphere.phase import RayleighPhase
from skyref.errors import InputError


def checked_distances(distance: Any, shape: tuple[int, ...]) -> np.ndarray:
    """Distances (m) broadcast to ``shape``: ≥ 0 or +inf; NaN allowed (a pixel with no value).

    Parameters
    ----------
    distance : array_like
        The ``distance`` argument of ``aerial_perspective`` (m).
    shape : tuple of int
        The directions' shape (...).

    Returns
    -------
    numpy.ndarray
        Distances (m), float64, broadcast to ``shape`` (read-only).

    Raises
    ------
    InputError
        If ``distance`` is not numbers, is negative or does not broadcast to ``shape``.
    """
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
    """The atmosphere reduced to its distinct density profiles p.

    Extinction βex[p, λ] (m⁻¹ at unit density, summed over the constituents sharing p), the scatterers (p, βsc
    (nλ,), phase) and the profiles' breakpoint altitudes (m) strictly inside the atmosphere, ascending.
    """

    profiles: tuple[DensityProfile, ...]
    extinction: np.ndarray
    scatterers: tuple[tuple[int, np.ndarray, Any], ...]
    breakpoints: np.ndarray

    def angular_scattering(self, mu_scatter: np.ndarray) -> np.ndarray:
        """B[n, p, λ] = Σ_{c on p} βsc,c(λ) Φ_c(μ_s[n]) (m⁻¹ sr⁻¹ at unit density).

        Parameters
        ----------
        mu_scatter : numpy.ndarray
            Cosines of the scattering angle (phase.py's convention), shape (N,).

        Returns
        -------
        numpy.ndarray
            B (m⁻¹ sr⁻¹ at unit density), shape (N, P, nλ).
        """
        total = np.zeros(mu_scatter.shape + self.extinction.shape)
        for p, beta, phase in self.scatterers:
            total[:, p, :] += np.asarray(phase(mu_scatter))[:, None] * beta
        return total


def profile_optics(atmosphere: Any, wavelengths: np.ndarray) -> Optics:
    """The atmosphere's constituents grouped by density profile (``Optics``).

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    wavelengths : numpy.ndarray
        Wavelengths (nm), 1-D.

    Returns
    -------
    Optics
        The profiles in the order the constituents first use them, with their coefficients at
        ``wavelengths``.
    """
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


def sky_distance(case: Any, directions: np.ndarray, cap: float | None = None) -> np.ndarray:
    """Distance from the observer to the top of the atmosphere, or to the ground, along each direction.

    ``optical_depth.view_distance``: to the ground for rays that hit it.

    Parameters
    ----------
    case : CaseLike
        The Case: its atmosphere and observer altitude.
    directions : numpy.ndarray
        Unit view vectors in the observer frame, shape (..., 3).
    cap : float or None
        Upper limit of the distance (m), if given.

    Returns
    -------
    numpy.ndarray
        Distance (m), shape (...): NaN for NaN directions, inf for a ray from space that misses the
        atmosphere.
    """
    ok = valid_directions(directions)
    mu = np.clip(np.where(ok, directions[..., 2], 0.0), -1.0, 1.0)
    d = view_distance(case.atmosphere, case.observer_altitude, mu)
    if cap is not None:
        d = np.minimum(d, cap)
    return np.where(ok, d, np.nan)


@dataclass(frozen=True)
class ObserverCoefficients:
    """The atmosphere's coefficients at the observer's altitude (m⁻¹), at ``wavelengths`` (nm).

    ``scatterers`` pairs each scattering constituent's βsc (nλ,) with its phase function;
    ``rayleigh``/``mie`` are the sums over the Rayleigh-phase and the other scatterers,
    ``absorption`` the total βab.
    """

    wavelengths: np.ndarray
    rayleigh: np.ndarray
    mie: np.ndarray
    absorption: np.ndarray
    scatterers: tuple[tuple[np.ndarray, Any], ...]

    @property
    def scattering(self) -> np.ndarray:
        """βsc = βR + βM (nλ,), m⁻¹."""
        return self.rayleigh + self.mie

    @property
    def extinction(self) -> np.ndarray:
        """βex = βR + βM + βab (nλ,), m⁻¹ (Hoffman & Preetham 2002, Eq. 9)."""
        return self.rayleigh + self.mie + self.absorption

    def angular_scattering(self, mu: np.ndarray) -> np.ndarray:
        """βR(θ) + βM(θ) = Σ βsc,c·Φ_c(μ) (..., nλ), m⁻¹ sr⁻¹, μ = cos θ (phase.py convention).

        Parameters
        ----------
        mu : array_like
            μ = cos θ, shape (...).

        Returns
        -------
        numpy.ndarray
            m⁻¹ sr⁻¹, shape (..., nλ).
        """
        mu = np.asarray(mu, dtype=float)
        total = np.zeros(mu.shape + self.wavelengths.shape)
        for beta, phase in self.scatterers:
            total = total + np.asarray(phase(mu))[..., None] * beta
        return total


def observer_coefficients(atmosphere: Any, altitude: float, wavelengths: np.ndarray) -> ObserverCoefficients:
    """``ObserverCoefficients`` of ``atmosphere`` at ``altitude`` (m) and ``wavelengths`` (nm).

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    altitude : float
        Altitude above the ground (m).
    wavelengths : numpy.ndarray
        Wavelengths (nm), shape (nλ,).

    Returns
    -------
    ObserverCoefficients
        The coefficients (m⁻¹) at that altitude.
    """
    wavelengths = np.atleast_1d(np.asarray(wavelengths, dtype=float))
    rayleigh, mie = np.zeros(wavelengths.shape), np.zeros(wavelengths.shape)
    absorption = np.zeros(wavelengths.shape)
    scatterers = []
    for constituent in atmosphere.constituents:
        absorption = absorption + constituent.absorption_coefficient(altitude, wavelengths)
        if constituent.phase is None:
            continue
        beta = constituent.scattering_coefficient(altitude, wavelengths)
        scatterers.append((beta, constituent.phase))
        if isinstance(constituent.phase, RayleighPhase):
            rayleigh = rayleigh + beta
        else:
            mie = mie + beta
    return ObserverCoefficients(wavelengths, rayleigh, mie, absorption, tuple(scatterers))


def sun_irradiance_at_observer(case: Any) -> np.ndarray:
    """E_sun/E_TOA (nλ,): the real atmosphere's transmittance of direct sunlight to the observer.

    Parameters
    ----------
    case : CaseLike
        The Case: atmosphere, wavelengths, observer altitude and sun elevation.

    Returns
    -------
    numpy.ndarray
        Dimensionless in [0, 1], shape (nλ,) at ``case.wavelengths``: 0 where the planet hides the sun.
    """
    return _real_sun_transmittance(case.atmosphere, case.wavelengths, case.observer_altitude,
                                   np.clip(np.sin(case.sun_elevation), -1.0, 1.0))


__all__ = ["ObserverCoefficients", "Optics", "checked_distances", "observer_coefficients", "profile_optics",
           "sky_distance", "sun_irradiance_at_observer"]
