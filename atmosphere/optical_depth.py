"""Optical depth and transmittance along rays through a spherical atmosphere.

Transmittance is T = exp(−τ) with τ = ∫ βex dt (seed Eq. 14–16), and extinction
adds over constituents with βex,c(h, λ) = ρ_c(h)·βex,c(λ) (seed Eq. 4, 8, 9), so

    τ(λ) = Σ_c βex,c(λ) · ∫ ρ_c(h(t)) dt.

The wavelength-free column ∫ρ dt (m) is computed once per density profile.

Quadrature (``column``): each ray is cut where the integrand is not smooth in t
— at the tangent point t* = −r0 μ (lowest altitude) and wherever the altitude
crosses one of the profile's ``breakpoints`` — so that altitude is monotone and
ρ(h(t)) smooth on each piece. A piece is split into n sub-intervals whose
boundaries gain altitude a_k = δ·((1 + Δh/δ)^(k/n) − 1) above its low end
(δ = 100 m, Δh the altitude the piece gains): geometric where Δh ≫ δ, even where
Δh ≲ δ. This puts short sub-intervals where the density is largest for
exponential profiles and resolves grazing rays (h − h_min ≈ s²/2r near the
tangent) as well as vertical ones. Each sub-interval gets 8-point
Gauss–Legendre. The error is estimated as |I_2n − I_n| summed over pieces and
n is doubled for the rays not within ``rtol`` (up to 8·2⁶ sub-intervals).
"""

from typing import TYPE_CHECKING

import numpy as np

from skyref.atmosphere.density import DensityProfile
from skyref.atmosphere.planet import (cosine_after, ground_hit, line_crossings, rise_after, air_segment,
                                      checked_altitude, checked_cosine, checked_distance)
from skyref.errors import InputError, positive

if TYPE_CHECKING:
    from skyref.atmosphere.atmosphere import Atmosphere

_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(8)
_FIRST_INTERVALS = 8      # sub-intervals per piece at the first level
_LEVELS = 6               # doublings of the sub-intervals after the first comparison
_GRADING_HEIGHT = 100.0   # δ (m): sub-intervals are graded geometrically in altitude above it
_ROUNDING = 1e-13         # relative floor of the error bound: ρ and h rounding
_BLOCK = 1 << 20          # quadrature nodes evaluated at once (memory)


def _pieces(profile: DensityProfile, h0, mu, t_start, t_end, ground_radius: float):
    """Cut each ray's [t_start, t_end] at the tangent point and the breakpoint crossings.

    Returns per piece: ray index, low-end altitude (m), |μ| at the low end, and length (m).
    """
    r0 = ground_radius + h0
    cuts = [-r0 * mu] + [t for h in profile.breakpoints for t in line_crossings(h0, mu, h, ground_radius)]
    cuts = np.stack(cuts, axis=-1)
    inside = (cuts > t_start[:, None]) & (cuts < t_end[:, None])
    cuts = np.sort(np.concatenate([t_start[:, None], np.where(inside, cuts, t_start[:, None]),
                                   t_end[:, None]], axis=1), axis=1)
    start, end = cuts[:, :-1], cuts[:, 1:]
    ray = np.broadcast_to(np.arange(len(h0))[:, None], start.shape)
    keep = end > start
    ray, start, end = ray[keep], start[keep], end[keep]
    rising = r0[ray] * mu[ray] + 0.5 * (start + end) >= 0
    low = np.where(rising, start, end)
    return (ray, h0[ray] + rise_after(r0[ray], mu[ray], low), np.abs(cosine_after(r0[ray], mu[ray], low)), end - start)


def _distance_to_rise(r: np.ndarray, mu: np.ndarray, gain: np.ndarray) -> np.ndarray:
    """Distance s ≥ 0 (m) along a rising ray (radius r, cos zenith μ ≥ 0) to gain altitude ``gain`` (m):
    the positive root of s² + 2 r μ s − a (2r + a) = 0, written as c/q (stable)."""
    c = gain * (2 * r + gain)
    q = r * mu + np.sqrt((r * mu) ** 2 + c)
    return np.where(q > 0, c / np.where(q > 0, q, 1.0), 0.0)


def _piece_integrals(profile: DensityProfile, h_low, mu_low, length, ground_radius: float, n: int):
    """∫ρ dt (m) over each piece with n graded sub-intervals of 8-point Gauss–Legendre."""
    r = (ground_radius + h_low)[:, None]
    mu = mu_low[:, None]
    gain = rise_after(r[:, 0], mu_low, length)
    k = np.arange(1, n) / n
    inner = _distance_to_rise(r, mu, _GRADING_HEIGHT * np.expm1(k * np.log1p(gain / _GRADING_HEIGHT)[:, None]))
    edges = np.concatenate([np.zeros_like(r), np.minimum(inner, length[:, None]), length[:, None]], axis=1)
    half = 0.5 * np.diff(edges, axis=1)[..., None]
    s = edges[:, :-1, None] + half * (_NODES + 1)
    altitude = h_low[:, None, None] + rise_after(r[..., None], mu[..., None], s)
    return np.sum(half * _WEIGHTS * profile(altitude), axis=(1, 2))


def _integrals(profile: DensityProfile, pieces, ground_radius: float, n: int) -> np.ndarray:
    """``_piece_integrals`` in blocks of at most _BLOCK nodes."""
    _, h_low, mu_low, length = pieces
    step = max(1, _BLOCK // (n * len(_NODES)))
    return np.concatenate([np.zeros(0)] + [
        _piece_integrals(profile, h_low[i:i + step], mu_low[i:i + step], length[i:i + step], ground_radius, n)
        for i in range(0, len(length), step)])


def _column(profile: DensityProfile, h0, mu, t_start, t_end, ground_radius: float, rtol: float):
    """(∫_{t_start}^{t_end} ρ(h(t)) dt, error bound) (m) for flat arrays of rays, refined until within rtol."""
    pieces = _pieces(profile, h0, mu, t_start, t_end, ground_radius)
    value, error = np.zeros(len(h0)), np.zeros(len(h0))
    n = _FIRST_INTERVALS
    coarse = _integrals(profile, pieces, ground_radius, n)
    for _ in range(_LEVELS):
        n *= 2
        fine = _integrals(profile, pieces, ground_radius, n)
        ray = pieces[0]
        value[ray] = 0.0
        error[ray] = 0.0
        np.add.at(value, ray, fine)
        np.add.at(error, ray, np.abs(fine - coarse))
        open_rays = error > rtol * np.abs(value)
        again = open_rays[ray]
        if not again.any():
            break
        pieces = tuple(p[again] for p in pieces)
        coarse = fine[again]
    return value, error + _ROUNDING * np.abs(value)


def _rays(h0, mu, distance):
    h0, mu, distance = np.broadcast_arrays(checked_altitude("h0", h0), checked_cosine("mu", mu),
                                           checked_distance("distance", distance))
    return h0, mu, distance


def column(profile: DensityProfile, h0, mu, distance, ground_radius: float, rtol: float = 1e-8):
    """Column ∫_0^distance ρ(h(t)) dt (m) of a density profile along rays, with an error bound (m).

    ``h0`` (m), ``mu`` and ``distance`` (m) broadcast; the profile is integrated as
    given, also above the top of the atmosphere or below the ground if the ray
    gets there. Returns (value, error), error a bound on |value − exact|, within
    ``rtol``·value unless the ray did not converge in 8·2⁶ sub-intervals per piece.
    """
    h0, mu, distance = _rays(h0, mu, distance)
    radius = positive("ground_radius", ground_radius)
    value, error = _column(profile, h0.ravel(), mu.ravel(), np.zeros(h0.size), distance.ravel(), radius,
                           positive("rtol", rtol))
    return value.reshape(h0.shape), error.reshape(h0.shape)


def _wavelengths(wavelength) -> np.ndarray:
    try:
        x = np.atleast_1d(np.asarray(wavelength, dtype=np.float64))
    except (TypeError, ValueError):
        raise InputError("wavelength", wavelength, "must be a number or a 1-D array of numbers") from None
    if x.ndim != 1 or not np.all(np.isfinite(x) & (x > 0)):
        raise InputError("wavelength", wavelength, "must be finite, > 0 nm and at most 1-D")
    return x


def _optical_depth(atmosphere: "Atmosphere", wavelength, h0, mu, t_start, t_end, rtol: float) -> np.ndarray:
    """τ over [t_start, t_end] (arrays of one shape), shape + (nλ,)."""
    columns = {}
    tau = np.zeros(h0.shape + wavelength.shape)
    for constituent in atmosphere.constituents:
        if constituent.density not in columns:
            value, _ = _column(constituent.density, h0.ravel(), mu.ravel(), t_start.ravel(), t_end.ravel(),
                               atmosphere.ground_radius, rtol)
            columns[constituent.density] = value.reshape(h0.shape)
        tau += columns[constituent.density][..., None] * constituent.extinction(wavelength)
    return tau


def optical_depth(atmosphere: "Atmosphere", wavelength, h0, mu, distance, rtol: float = 1e-8) -> np.ndarray:
    """Optical depth τ(λ) (dimensionless) of the air on the first ``distance`` (m) of each ray.

    Only the part of the ray inside the atmosphere and before its ground hit
    (``planet.atmosphere_segment``) counts. ``h0`` (m), ``mu``, ``distance``
    broadcast; ``wavelength`` (nm) is 1-D; the result has shape
    broadcast + (len(wavelength),). Each column is within ``rtol`` (relative).
    """
    wavelength = _wavelengths(wavelength)
    h0, mu, distance = _rays(h0, mu, distance)
    enter, leave = air_segment(h0, mu, atmosphere.ground_radius, atmosphere.thickness)
    return _optical_depth(atmosphere, wavelength, h0, mu, np.minimum(enter, distance), np.minimum(leave, distance),
                          positive("rtol", rtol))


def transmittance(atmosphere: "Atmosphere", wavelength, h0, mu, distance, rtol: float = 1e-8) -> np.ndarray:
    """T(λ) = exp(−τ(λ)) over the first ``distance`` (m) of each ray (seed: T = exp(−∫βex)); see ``optical_depth``."""
    return np.exp(-optical_depth(atmosphere, wavelength, h0, mu, distance, rtol))


def sun_transmittance(atmosphere: "Atmosphere", wavelength, h0, mu_sun, rtol: float = 1e-8) -> np.ndarray:
    """Transmittance T(λ) of sunlight from the top of the atmosphere down to altitude h0 (m).

    ``mu_sun`` is the cos of the sun's zenith angle at the point. T is exactly 0
    where the ray towards the sun hits the ground (Earth's shadow) and exactly 1
    where it never crosses the atmosphere (a point in space looking away from it).
    Shape broadcast(h0, mu_sun) + (len(wavelength),).
    """
    wavelength = _wavelengths(wavelength)
    h0, mu_sun = np.broadcast_arrays(checked_altitude("h0", h0), checked_cosine("mu_sun", mu_sun))
    enter, leave = air_segment(h0, mu_sun, atmosphere.ground_radius, atmosphere.thickness)
    shadow = np.isfinite(ground_hit(h0, mu_sun, atmosphere.ground_radius))
    start = np.where(np.isfinite(enter), enter, 0.0)
    end = np.where(shadow | ~np.isfinite(leave), start, leave)
    tau = _optical_depth(atmosphere, wavelength, h0, mu_sun, start, end, positive("rtol", rtol))
    return np.where(shadow[..., None], 0.0, np.exp(-tau))


def view_distance(atmosphere: "Atmosphere", h0, mu) -> np.ndarray:
    """Distance (m) to the ground hit or to leaving the atmosphere, whichever comes first;
    inf for a ray from space that never enters the atmosphere (``planet.atmosphere_segment``)."""
    h0, mu = np.broadcast_arrays(checked_altitude("h0", h0), checked_cosine("mu", mu))
    return air_segment(h0, mu, atmosphere.ground_radius, atmosphere.thickness)[1]
