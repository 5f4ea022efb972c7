"""Optical depth and transmittance along rays through a spherical atmosphere.

Transmittance is T = exp(−τ) with τ = ∫ βex dt (Hoffman & Preetham 2002, Eqs. 14–16), and
extinction adds over constituents with βex,c(h, λ) = ρ_c(h)·βex,c(λ) (Hoffman & Preetham 2002,
Eqs. 4, 8 and 9), so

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
n is doubled for the rays not within ``rtol`` (up to 8·2⁶ sub-intervals per piece).
"""

from typing import TYPE_CHECKING

import numpy as np

from skyref.atmosphere.density import DensityProfile
from skyref.atmosphere.arrays import NUMPY
from skyref.atmosphere.planet import (air_segment, checked_altitude, checked_cosine, checked_distance, cosine_after,
                                      distance_to_rise, ground_hit, line_crossings, rise_after)
from skyref.errors import InputError, positive

if TYPE_CHECKING:
    from skyref.atmosphere.atmosphere import Atmosphere

#: Gauss–Legendre points per sub-interval: exact for polynomials of degree 15 on each.
_GAUSS_POINTS = 8
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(_GAUSS_POINTS)
#: Sub-intervals per piece at the first level.
_FIRST_INTERVALS = 8
#: Doublings of the sub-intervals after the first comparison, so at most 8·2⁶ sub-intervals per piece.
_LEVELS = 6
#: δ (m): sub-intervals are graded geometrically in altitude above it, evenly below it.
_GRADING_HEIGHT = 100.0
#: Relative floor of the error bound: the rounding of ρ and h in float64, which no refinement removes.
_ROUNDING = 1e-13
#: Quadrature nodes evaluated at once, which bounds the memory of the node arrays.
_NODES_PER_BLOCK = 1 << 20


def _pieces(profile: DensityProfile, h0, mu, t_start, t_end, ground_radius: float):
    """Cut each ray's [t_start, t_end] at the tangent point and the breakpoint crossings.

    Returns per piece: ray index, low-end altitude (m), |μ| at the low end, and length (m).
    """
    r0 = ground_radius + h0
    cuts = [-r0 * mu] + [t for h in profile.breakpoints for t in line_crossings(NUMPY, h0, mu, h, ground_radius)]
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
    r, m = r0[ray], mu[ray]
    return ray, h0[ray] + rise_after(NUMPY, r, m, low), np.abs(cosine_after(NUMPY, r, m, low)), end - start


def _piece_integrals(profile: DensityProfile, h_low, mu_low, length, ground_radius: float, n: int):
    """∫ρ dt (m) over each piece with n graded sub-intervals of ``_GAUSS_POINTS``-point Gauss–Legendre."""
    r = (ground_radius + h_low)[:, None]
    mu = mu_low[:, None]
    gain = rise_after(NUMPY, r[:, 0], mu_low, length)
    k = np.arange(1, n) / n
    inner = distance_to_rise(NUMPY, r, mu, _GRADING_HEIGHT * np.expm1(k * np.log1p(gain / _GRADING_HEIGHT)[:, None]))
    edges = np.concatenate([np.zeros_like(r), np.minimum(inner, length[:, None]), length[:, None]], axis=1)
    half = 0.5 * np.diff(edges, axis=1)[..., None]
    s = edges[:, :-1, None] + half * (_NODES + 1)
    altitude = h_low[:, None, None] + rise_after(NUMPY, r[..., None], mu[..., None], s)
    return np.sum(half * _WEIGHTS * profile(altitude), axis=(1, 2))


def _integrals(profile: DensityProfile, pieces, ground_radius: float, n: int) -> np.ndarray:
    """``_piece_integrals`` in blocks of at most ``_NODES_PER_BLOCK`` nodes."""
    _, h_low, mu_low, length = pieces
    step = max(1, _NODES_PER_BLOCK // (n * len(_NODES)))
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
    """Checked altitudes (m), cosines and distances (m), broadcast to one shape (InputError if invalid)."""
    h0, mu, distance = np.broadcast_arrays(checked_altitude("h0", h0), checked_cosine("mu", mu),
                                           checked_distance("distance", distance))
    return h0, mu, distance


def column(profile: DensityProfile, h0, mu, distance, ground_radius: float, rtol: float = 1e-8):
    """Column ∫_0^distance ρ(h(t)) dt of a density profile along rays, with an error bound.

    The profile is integrated as given, also above the top of the atmosphere or below the
    ground if the ray gets there.

    Parameters
    ----------
    profile : DensityProfile
        The density profile ρ(h).
    h0 : array_like
        Start altitude above the ground (m), ≥ 0.
    mu : array_like
        Cosine of the ray's zenith angle at the start, in [−1, 1].
    distance : array_like
        Length of the ray (m), ≥ 0; h0, mu and distance broadcast.
    ground_radius : float
        Radius of the ground sphere (m), > 0.
    rtol : float
        Relative tolerance of the column, > 0.

    Returns
    -------
    value : numpy.ndarray
        The column (m), shape broadcast(h0, mu, distance).
    error : numpy.ndarray
        A bound on |value − exact| (m), same shape, within ``rtol``·value unless the ray did not
        converge in 8·2⁶ sub-intervals per piece.

    Raises
    ------
    InputError
        If an altitude or distance is negative or not finite, a cosine lies outside [−1, 1], or
        ``ground_radius`` or ``rtol`` is not positive.
    """
    h0, mu, distance = _rays(h0, mu, distance)
    radius = positive("ground_radius", ground_radius)
    value, error = _column(profile, h0.ravel(), mu.ravel(), np.zeros(h0.size), distance.ravel(), radius,
                           positive("rtol", rtol))
    return value.reshape(h0.shape), error.reshape(h0.shape)


def _wavelengths(wavelength) -> np.ndarray:
    """Wavelengths (nm) as a 1-D float64 array after checking they are finite and > 0 (InputError)."""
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
    """Optical depth τ(λ) of the air on the first ``distance`` of each ray.

    τ(λ) = Σ_c βex,c(λ) ∫ ρ_c(h(t)) dt, where only the part of the ray inside the atmosphere
    and before its ground hit (``planet.atmosphere_segment``) counts. Each column is within
    ``rtol`` (relative).

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    wavelength : array_like
        Vacuum wavelengths λ (nm), finite and > 0, a number or 1-D.
    h0 : array_like
        Start altitude above the ground (m), ≥ 0.
    mu : array_like
        Cosine of the ray's zenith angle at the start, in [−1, 1].
    distance : array_like
        Length of the ray (m), ≥ 0; h0, mu and distance broadcast.
    rtol : float
        Relative tolerance of each column ∫ρ dt, > 0.

    Returns
    -------
    numpy.ndarray
        τ, dimensionless, ≥ 0, shape broadcast(h0, mu, distance) + (len(wavelength),).

    Raises
    ------
    InputError
        If a wavelength is not finite and > 0, an altitude or distance is negative or not finite,
        a cosine lies outside [−1, 1], or ``rtol`` is not positive.
    """
    wavelength = _wavelengths(wavelength)
    h0, mu, distance = _rays(h0, mu, distance)
    enter, leave = air_segment(NUMPY, h0, mu, atmosphere.ground_radius, atmosphere.thickness)
    return _optical_depth(atmosphere, wavelength, h0, mu, np.minimum(enter, distance), np.minimum(leave, distance),
                          positive("rtol", rtol))


def transmittance(atmosphere: "Atmosphere", wavelength, h0, mu, distance, rtol: float = 1e-8) -> np.ndarray:
    """Transmittance T(λ) = exp(−τ(λ)) over the first ``distance`` of each ray.

    T = exp(−∫βex dt) (Hoffman & Preetham 2002, Eq. 14), τ as in ``optical_depth``: only the
    air before the ground hit counts.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    wavelength : array_like
        Vacuum wavelengths λ (nm), finite and > 0, a number or 1-D.
    h0 : array_like
        Start altitude above the ground (m), ≥ 0.
    mu : array_like
        Cosine of the ray's zenith angle at the start, in [−1, 1].
    distance : array_like
        Length of the ray (m), ≥ 0; h0, mu and distance broadcast.
    rtol : float
        Relative tolerance of each column ∫ρ dt, > 0.

    Returns
    -------
    numpy.ndarray
        T, dimensionless in [0, 1], shape broadcast(h0, mu, distance) + (len(wavelength),).

    Raises
    ------
    InputError
        If a wavelength is not finite and > 0, an altitude or distance is negative or not finite,
        a cosine lies outside [−1, 1], or ``rtol`` is not positive.
    """
    return np.exp(-optical_depth(atmosphere, wavelength, h0, mu, distance, rtol))


def sun_transmittance(atmosphere: "Atmosphere", wavelength, h0, mu_sun, rtol: float = 1e-8) -> np.ndarray:
    """Transmittance T(λ) of sunlight from the top of the atmosphere down to altitude h0.

    T is exactly 0 where the ray towards the sun hits the ground (Earth's shadow) and exactly 1
    where it never crosses the atmosphere (a point in space looking away from it).

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    wavelength : array_like
        Vacuum wavelengths λ (nm), finite and > 0, a number or 1-D.
    h0 : array_like
        Altitude of the point above the ground (m), ≥ 0.
    mu_sun : array_like
        Cosine of the sun's zenith angle at the point, in [−1, 1]; broadcasts with h0.
    rtol : float
        Relative tolerance of each column ∫ρ dt, > 0.

    Returns
    -------
    numpy.ndarray
        T, dimensionless in [0, 1], shape broadcast(h0, mu_sun) + (len(wavelength),).

    Raises
    ------
    InputError
        If a wavelength is not finite and > 0, an altitude is negative or not finite,
        a cosine lies outside [−1, 1], or ``rtol`` is not positive.
    """
    wavelength = _wavelengths(wavelength)
    h0, mu_sun = np.broadcast_arrays(checked_altitude("h0", h0), checked_cosine("mu_sun", mu_sun))
    enter, leave = air_segment(NUMPY, h0, mu_sun, atmosphere.ground_radius, atmosphere.thickness)
    shadow = np.isfinite(ground_hit(NUMPY, h0, mu_sun, atmosphere.ground_radius))
    start = np.where(np.isfinite(enter), enter, 0.0)
    end = np.where(shadow | ~np.isfinite(leave), start, leave)
    tau = _optical_depth(atmosphere, wavelength, h0, mu_sun, start, end, positive("rtol", rtol))
    return np.where(shadow[..., None], 0.0, np.exp(-tau))


def view_distance(atmosphere: "Atmosphere", h0, mu) -> np.ndarray:
    """Distance to the ground hit or to leaving the atmosphere, whichever comes first.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    h0 : array_like
        Start altitude above the ground (m), ≥ 0.
    mu : array_like
        Cosine of the ray's zenith angle at the start, in [−1, 1]; broadcasts with h0.

    Returns
    -------
    numpy.ndarray
        The distance (m), shape broadcast(h0, mu); inf for a ray from space that never enters
        the atmosphere (``planet.atmosphere_segment``).

    Raises
    ------
    InputError
        If an altitude is negative or not finite, or a cosine lies outside [−1, 1].
    """
    h0, mu = np.broadcast_arrays(checked_altitude("h0", h0), checked_cosine("mu", mu))
    return air_segment(NUMPY, h0, mu, atmosphere.ground_radius, atmosphere.thickness)[1]
