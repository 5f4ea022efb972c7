"""Nishita et al. 1993: single scattering by numerical integration along the view ray.

T. Nishita, T. Sirai, K. Tadamura, E. Nakamae, "Display of the Earth Taking into
Account Atmospheric Scattering", SIGGRAPH 93 (Computer Graphics Proceedings,
Annual Conference Series, 1993, pp. 175–182). The paper integrates, along each
view ray, the sunlight scattered once towards the eye (its Eq. 1–4; Hoffman & Preetham
2002, Eq. 15, with one scattering event):

    L1(d, λ) = ∫ T(0, t) Σ_c βsc,c(h(t), λ) Φ_c(μ_s) T_sun(h(t), μ_sun(t)) dt,

for a point sun of unit top-of-atmosphere irradiance per wavelength (the rgb
mode's units, sr⁻¹), with T(0, t) the view-ray transmittance, βsc,c = ρ_c(h)·βsc,c(λ)
per scattering constituent, μ_s = sun·d the cos of the scattering angle (phase.py's
convention: sunlight travels along −sun, the scattered light along −d), and T_sun
the transmittance from the point to the top of the atmosphere toward the sun (0 in
the planet's shadow). Nishita's speed-up, kept here: the sun's optical depth comes
from a precomputed table instead of a second integral per sample point.

This is the suite's "exact single scattering" baseline; what it ignores is named in
``MODEL.description``: multiple scattering and light reflected by the ground (the
ground is black; rays below the horizon are integrated up to the ground). Refraction
and the sun's finite disc are ignored too, as by the path tracer.

Sun optical-depth table (``SunColumnTable``). Per density profile ρ_p (the
constituents' extinctions then combine the columns per wavelength, τ(λ) = Σ_c βex,c(λ) C_c,
Hoffman & Preetham 2002, Eq. 4, 8, 9):
the column C_p(h, μ) = ∫ρ_p dt (m) from altitude h along the direction with cos
zenith μ to the top of the atmosphere. It is stored for μ ≥ 0 only, as the mean
density m = C/ℓ (ℓ the exact geometric distance to the top: m stays finite, → ρ(h_top),
where C → 0 at the top), on 256 altitudes × 64 values of x = √μ (dense at the
horizon, where C changes fastest). log m is nearly linear in h for exponential
profiles and is interpolated linearly in h and by a cubic spline in x (m itself for
profiles that reach zero, e.g. the ozone tent). Profile breakpoints (the ozone tent's
10, 25, 40 km) are grid rows, and the rows are graded toward each from below, where
columns of near-horizontal rays vary as (h_b − h)^{3/2}. Every entry comes from
``optical_depth.column``. A direction below the local horizontal (μ < 0) uses the
symmetry of the line about its tangent point at altitude h_t:
C(h, μ) = 2 C(h_t, 0) − C(h, −μ); below the geometric horizon, μ < −√(1 − (R_g/r)²),
the ray hits the planet and T_sun = 0 (Earth's shadow). The table is built once per
(profiles, planet) and cached (``sun_column_table``).

View-ray quadrature. Each ray's part inside the atmosphere ([t_enter, t_exit] of
``planet.atmosphere_segment``, or up to the aerial ``distance``) is cut where the
integrand is not smooth: at the tangent point (lowest altitude), where the ray
enters and leaves the planet's shadow cylinder (T_sun jumps to 0 there) and where
the sun ray's own tangent point crosses a breakpoint altitude (a cylinder of radius
R_g + h_b; the ozone column of grazing sunlight has a kink there). On each piece the
altitude is monotone. A piece is split into sub-intervals graded in altitude above
its low end, boundaries at gains a_k = δ((1 + Δh/δ)^{k/n} − 1), δ = 100 m (as in
``optical_depth``: short where the air is dense, resolving grazing rays), with
n = ``sub_intervals`` (4) for a piece that rises through the whole atmosphere and
fewer, at the same grading ratio, for pieces that rise less (1 for a ray from 2 m
to the ground), plus a boundary at every breakpoint altitude the piece crosses; each
sub-interval gets ``order``-point (6) Gauss–Legendre: 24 + 6 per crossing nodes for
a piece through the whole atmosphere. T(0, t) at every node comes from a cumulative
quadrature on the same nodes (the Gauss nodes' Lagrange interpolant integrated up
to each node, exact for degree < order), carried over sub-intervals and pieces in
column space (∫ρ_p dt per profile), so that the wavelengths enter only through one
matrix product per node. Pieces inside the shadow contribute extinction only.
The table's and the quadrature's measured errors (against ``optical_depth.sun_transmittance`` and
``validate.single_scattering``) and the table's build time: ``benchmarks/README.md``, "Model tables:
build times and accuracy".

Choices: directions below the horizon integrate to the ground (black, no ground
reflection); the sun may be below the horizon (shadowed points give 0, twilight
works); an observer in space integrates the part of the ray inside the atmosphere
and a ray that misses it gives 0 radiance and transmittance 1. NaN directions give
NaN. A constituent without a phase function only absorbs.

Spectral mode: radiance is computed at every band and reduced with
``mode_radiance``. The aerial transmittance is reduced as the ratio
rgb(E_TOA·T)/rgb(E_TOA), the top-of-atmosphere sun's colour through the segment
(``base.aerial_in_mode``, as every model).
"""

from dataclasses import dataclass
from functools import cached_property, lru_cache
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline

from skyref.atmosphere.density import DensityProfile
from skyref.atmosphere.models.base import AERIAL, SKY, SUN, SpectralModel
from skyref.atmosphere.models.common import Optics, profile_optics
from skyref.atmosphere.optical_depth import column
from skyref.atmosphere.quadrature import cumulative_matrix
from skyref.atmosphere.optical_depth import sun_transmittance as _exact_sun_transmittance
from skyref.atmosphere.arrays import NUMPY
from skyref.atmosphere.planet import distance_to_rise, radius_after, rise_after, air_segment
from skyref.errors import InputError

NAME = "nishita-1993"

_GRADING_HEIGHT = 100.0   # δ (m) of the altitude grading of sub-intervals
_TABLE_ALTITUDES = 256    # rows of the sun column table (altitude)
_GRID_POWER = 1.5         # grading of the table's rows toward each breakpoint from below
_TABLE_COSINES = 64       # columns of the sun column table (uniform in x = √μ)
_TABLE_RTOL = 1e-7        # relative accuracy of the table's columns (optical_depth.column)
_VALUES_PER_BLOCK = 1 << 22  # node·(profiles + wavelengths) values evaluated at once (memory)


@lru_cache(maxsize=8)
def _gauss_legendre(order: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(nodes, weights, cumulative matrix) of the ``order``-point Gauss–Legendre rule on [−1, 1]."""
    nodes, weights = np.polynomial.legendre.leggauss(order)
    return nodes, weights, cumulative_matrix(nodes)


# --- sun column table ---------------------------------------------------------------------------

def _distance_to_top(r: np.ndarray, mu: np.ndarray, top_radius: float, h: np.ndarray, top: float) -> np.ndarray:
    """Distance ℓ ≥ 0 (m) from radius r (altitude h ≤ top) along cos zenith μ ≥ 0 to the top radius.

    The positive root of t² + 2 r μ t − c = 0, c = R_t² − r² = (top − h)(R_t + r), as c/q (stable).
    """
    c = np.maximum(top - h, 0.0) * (top_radius + r)
    q = r * mu + np.sqrt((r * mu) ** 2 + c)
    return np.where(q > 0, c / np.where(q > 0, q, 1.0), 0.0)


def _altitude_grid(profiles: tuple[DensityProfile, ...], top_altitude: float, n: int) -> np.ndarray:
    """About n altitudes (m) from 0 to the top.

    The profiles' breakpoints are grid lines (a column is not smooth in altitude there); between them the rows
    are graded toward the upper end, h = high − (high − low)(1 − u)^p, u uniform, p = _GRID_POWER, because the
    column of a near-horizontal ray from just below a breakpoint h_b varies as (h_b − h)^{3/2}.
    """
    ends = sorted({0.0, top_altitude} | {float(b) for p in profiles for b in p.breakpoints if 0 < b < top_altitude})
    pieces = [high - (high - low) * (1 - np.linspace(0.0, 1.0, max(2, round(n * (high - low) / top_altitude) + 1)))
              ** _GRID_POWER for low, high in zip(ends, ends[1:])]
    pieces = [piece[:-1] for piece in pieces]
    return np.concatenate(pieces + [np.array([top_altitude])])


@dataclass(frozen=True, eq=False)
class SunColumnTable:
    """Columns ∫ρ_p dt (m) of density profiles from a point to the top of the atmosphere (module docstring).

    The mean density m (or log m where ``logarithmic[p]``) of profile p is tabulated at
    ``altitudes`` (m; uniform between the profiles' breakpoints, which are grid lines, and
    graded toward each breakpoint from below, where the columns of near-horizontal rays are not
    smooth in altitude) × ``root_cosines`` x = √μ (uniform), and interpolated linearly in
    altitude and by a cubic spline in x (clamped, dm/dx = 0, at x = 0: m is a smooth function of
    μ = x²). ``cells[i, j]`` holds the spline coefficients (rows i and i + 1, powers 3..0 of
    x − x_j, profiles) of cell (i, j).
    """

    profiles: tuple[DensityProfile, ...]
    ground_radius: float
    top_altitude: float
    altitudes: np.ndarray
    root_cosines: np.ndarray
    cells: np.ndarray
    logarithmic: np.ndarray

    @classmethod
    def build(cls, profiles: tuple[DensityProfile, ...], ground_radius: float, top_altitude: float,
              n_altitudes: int = _TABLE_ALTITUDES, n_cosines: int = _TABLE_COSINES) -> "SunColumnTable":
        """The table of ``profiles`` on a planet, every entry from ``optical_depth.column``.

        Parameters
        ----------
        profiles : tuple of DensityProfile
            The density profiles, one column each.
        ground_radius : float
            R_g (m).
        top_altitude : float
            Thickness of the atmosphere (m).
        n_altitudes : int
            Rows: altitudes, graded toward each breakpoint from below.
        n_cosines : int
            Columns: values of x = √μ in [0, 1].

        Returns
        -------
        SunColumnTable
            The table.
        """
        altitudes = _altitude_grid(profiles, top_altitude, n_altitudes)
        root_cosines = np.linspace(0.0, 1.0, n_cosines)
        h, x = np.meshgrid(altitudes, root_cosines, indexing="ij")
        mu = x * x
        r = ground_radius + h
        length = _distance_to_top(r, mu, ground_radius + top_altitude, h, top_altitude)
        values, logarithmic = [], []
        for profile in profiles:
            total, _ = column(profile, h, mu, length, ground_radius, rtol=_TABLE_RTOL)
            with np.errstate(invalid="ignore", divide="ignore"):
                mean = np.where(length > 0, total / np.where(length > 0, length, 1.0), profile(h))
            mean = np.maximum(mean, 0.0)
            positive = bool(np.all(mean > 1e-300))
            values.append(np.log(mean) if positive else mean)
            logarithmic.append(positive)
        values = np.stack(values, axis=-1)                                    # (n_h, n_x, P)
        flat_start = (1, np.zeros((len(altitudes), len(profiles))))
        spline = CubicSpline(root_cosines, values, axis=1, bc_type=(flat_start, "not-a-knot"))
        c = np.transpose(spline.c, (2, 1, 0, 3))                               # (n_h, n_x − 1, 4, P)
        cells = np.stack([c[:-1], c[1:]], axis=2)                              # (n_h − 1, n_x − 1, 2, 4, P)
        return cls(tuple(profiles), float(ground_radius), float(top_altitude), altitudes, root_cosines,
                   np.ascontiguousarray(cells), np.array(logarithmic))

    def _mean_density(self, h: np.ndarray, x: np.ndarray) -> np.ndarray:
        """The table at flat altitudes h (m) and x = √μ: (n, P) mean densities."""
        n_h, n_x = len(self.altitudes), len(self.root_cosines)
        u = np.interp(h, self.altitudes, np.arange(n_h, dtype=float))
        v = np.clip(x, 0.0, 1.0) * (n_x - 1)
        i = np.minimum(u.astype(np.intp), n_h - 2)
        j = np.minimum(v.astype(np.intp), n_x - 2)
        cell = i * (n_x - 1) + j
        dx = ((v - j) / (n_x - 1))[:, None]
        powers = self._powers
        rows = np.take(powers[0], cell, axis=0)                                # (n, 2P): rows i, i + 1
        for coefficients in powers[1:]:                                        # Horner in x − x_j
            rows *= dx
            rows += np.take(coefficients, cell, axis=0)
        P = len(self.profiles)
        value = rows[:, :P]
        value += (u - i)[:, None] * (rows[:, P:] - value)
        value[:, self.logarithmic] = np.exp(value[:, self.logarithmic])
        return value

    @cached_property
    def _powers(self) -> tuple[np.ndarray, ...]:
        """The cells' spline coefficients by power (3, 2, 1, 0), each ((n_h − 1)(n_x − 1), 2P) contiguous."""
        n_cells = self.cells.shape[0] * self.cells.shape[1]
        return tuple(np.ascontiguousarray(self.cells[:, :, :, k, :].reshape(n_cells, -1)) for k in range(4))

    def _length(self, h: np.ndarray, mu: np.ndarray) -> np.ndarray:
        return _distance_to_top(self.ground_radius + h, mu, self.ground_radius + self.top_altitude, h,
                                self.top_altitude)

    def _upward(self, h: np.ndarray, mu: np.ndarray) -> np.ndarray:
        """Columns (n, P) for flat h (m) and μ ≥ 0: ℓ·m."""
        return self._length(h, mu)[:, None] * self._mean_density(h, np.sqrt(mu))

    def _horizontal(self, h: np.ndarray) -> np.ndarray:
        """Columns (n, P) for flat h (m) and μ = 0 (the table's x = 0 line, linear in altitude)."""
        values = self.cells[:, 0, 0, 3, :]                                     # (n_h − 1, P): rows 0..n_h − 2
        values = np.concatenate([values, self.cells[-1:, 0, 1, 3, :]])         # ... and the last row
        mean = np.stack([np.interp(h, self.altitudes, values[:, p]) for p in range(values.shape[1])], axis=-1)
        mean[:, self.logarithmic] = np.exp(mean[:, self.logarithmic])
        return self._length(h, np.zeros_like(h))[:, None] * mean

    def columns(self, h: Any, mu: Any) -> tuple[np.ndarray, np.ndarray]:
        """(columns (..., P) in m, shadow (...) bool) from altitude h (m, 0 ≤ h ≤ top) toward cos zenith μ.

        Where ``shadow`` the ray hits the planet and the columns are 0 (meaningless).

        Parameters
        ----------
        h : array_like
            Altitude (m), 0 ≤ h ≤ top.
        mu : array_like
            Cosine of the ray's zenith angle.

        Returns
        -------
        columns : numpy.ndarray
            ∫ρ_p dt per profile (m), shape (..., P).
        shadow : numpy.ndarray of bool
            Whether the ray hits the planet, shape (...).
        """
        h, mu = np.broadcast_arrays(np.asarray(h, dtype=float), np.asarray(mu, dtype=float))
        shape = h.shape
        h = np.clip(h.ravel(), 0.0, self.top_altitude)
        mu = np.clip(mu.ravel(), -1.0, 1.0)
        R = self.ground_radius
        r = R + h
        clearance = h * (2 * R + h) - (r * mu) ** 2      # r²(1 − μ²) − R_g²: > 0 iff the line misses the planet
        shadow = (mu <= 0) & (clearance <= 0)             # as optical_depth: from the ground, μ = 0 hits it
        result = self._upward(h, np.abs(mu))
        down = np.flatnonzero((mu < 0) & ~shadow)
        if len(down):
            # The line's tangent point: altitude (r √(1 − μ²) − R_g) = clearance / (r √(1 − μ²) + R_g).
            if len(down) > 0.3 * len(h):
                tangent = np.maximum(clearance, 0.0) / (r * np.sqrt((1 - mu) * (1 + mu)) + R)
                result = np.where(((mu < 0) & ~shadow)[:, None], 2 * self._horizontal(tangent) - result, result)
            else:
                rd, mud = r[down], mu[down]
                tangent = clearance[down] / (rd * np.sqrt((1 - mud) * (1 + mud)) + R)
                result[down] = 2 * self._horizontal(tangent) - result[down]
        result = np.where(shadow[:, None], 0.0, result)
        return result.reshape(shape + (len(self.profiles),)), shadow.reshape(shape)


@lru_cache(maxsize=16)
def sun_column_table(profiles: tuple[DensityProfile, ...], ground_radius: float,
                     top_altitude: float) -> SunColumnTable:
    """The cached ``SunColumnTable`` of these profiles on this planet.

    Parameters
    ----------
    profiles : tuple of DensityProfile
        The density profiles.
    ground_radius : float
        R_g (m).
    top_altitude : float
        Thickness of the atmosphere (m).

    Returns
    -------
    SunColumnTable
        The table, built on first use.
    """
    return SunColumnTable.build(profiles, ground_radius, top_altitude)


# --- view-ray geometry --------------------------------------------------------------------------

def _cylinder_interval(r0: float, mu: np.ndarray, b: np.ndarray, sun: np.ndarray, ground_radius: float,
                       altitude: float = 0.0):
    """(t1, t2) of the view rays' part in the shadow cylinder of an altitude.

    The part of each view ray where the ray toward the sun passes below ``altitude`` (m) ahead of the point
    (for altitude 0: the planet's shadow); t1 = t2 = inf where there is none.

    With p(t) = (0, 0, r0) + t d from the planet centre, a = p(0)·s and b = d·s, that is
    |p|² − (p·s)² < (R_g + altitude)² (inside the cylinder of that radius along the sun) and
    p·s < 0 (the sun ray's tangent point lies ahead). The first is A t² + 2 B t + C < 0 with
    A = 1 − b², B = r0 μ − a b, C = r0² − (R_g + altitude)² − a², solved with the stable
    quadratic formula; a ray (nearly) parallel to the sun (A < 1e-12) is inside the cylinder
    everywhere or nowhere (B = 0 there), according to the sign of C.
    """
    a = r0 * sun[2]
    A = (1 - b) * (1 + b)
    B = r0 * mu - a * b
    C = (r0 - ground_radius - altitude) * (r0 + ground_radius + altitude) - a * a
    disc = B * B - A * C
    parallel = A < 1e-12
    q = -(B + np.copysign(np.sqrt(np.maximum(disc, 0.0)), B))
    with np.errstate(divide="ignore", invalid="ignore"):
        roots = np.stack([q / np.where(parallel, 1.0, A), np.where(q != 0, C / np.where(q != 0, q, 1.0), 0.0)])
    t1 = np.where(parallel, -np.inf, np.min(roots, axis=0))
    t2 = np.where(parallel, np.inf, np.max(roots, axis=0))
    in_cylinder = np.where(parallel, C < 0, disc > 0)
    # The half-space a + b t < 0.
    crossing = -a / np.where(b != 0, b, 1.0)
    low = np.where(b < 0, crossing, -np.inf)
    high = np.where(b > 0, crossing, np.where((b == 0) & (a >= 0), -np.inf, np.inf))
    t1, t2 = np.maximum(t1, low), np.minimum(t2, high)
    empty = ~in_cylinder | ~(t1 < t2)
    return np.where(empty, np.inf, t1), np.where(empty, np.inf, t2)


def _pieces(r0: float, mu: np.ndarray, b: np.ndarray, sun: np.ndarray, start: np.ndarray, end: np.ndarray,
            ground_radius: float, breakpoints: np.ndarray):
    """Each ray's [start, end] cut where the integrand is not smooth.

    At the tangent point, where it enters and leaves the planet's shadow, and where the sun ray's tangent
    point crosses a profile breakpoint altitude. Returns (starts, ends, shadowed) (n, m), ascending, with
    zero-length pieces where a cut falls outside; ``shadowed`` marks the pieces inside the planet's shadow.
    """
    s1, s2 = _cylinder_interval(r0, mu, b, sun, ground_radius)
    cuts = [-r0 * mu, s1, s2]
    for altitude in breakpoints:
        cuts.extend(_cylinder_interval(r0, mu, b, sun, ground_radius, float(altitude)))
    cuts = np.stack(cuts, axis=-1)
    inside = (cuts > start[:, None]) & (cuts < end[:, None])
    cuts = np.sort(np.concatenate([start[:, None], np.where(inside, cuts, start[:, None]), end[:, None]], axis=1),
                   axis=1)
    starts, ends = cuts[:, :-1], cuts[:, 1:]
    middle = 0.5 * (starts + ends)
    return starts, ends, (middle > s1[:, None]) & (middle < s2[:, None])


@dataclass(frozen=True)
class _Pieces:
    """Ray pieces on which the altitude is monotone, described from their low end.

    The ray index, cos zenith μ of the ray, start a and end e (m along the ray), ``rising`` (the low end is
    a), the low end's altitude (m), radius (m) and |cos zenith|, the length (m) and altitude gain (m) along
    the piece, and ``lit`` (outside the planet's shadow).
    """

    ray: np.ndarray
    mu: np.ndarray
    start: np.ndarray
    end: np.ndarray
    rising: np.ndarray
    h_low: np.ndarray
    r_low: np.ndarray
    mu_low: np.ndarray
    length: np.ndarray
    gain: np.ndarray
    lit: np.ndarray

    def take(self, index: np.ndarray) -> "_Pieces":
        return _Pieces(*(getattr(self, f)[index] for f in self.__dataclass_fields__))


def _described(h0: float, r0: float, ray: np.ndarray, mu: np.ndarray, a: np.ndarray, e: np.ndarray,
               lit: np.ndarray, ground_radius: float) -> _Pieces:
    rising = r0 * mu + 0.5 * (a + e) >= 0
    t_low = np.where(rising, a, e)
    h_low = h0 + rise_after(NUMPY, r0, mu, t_low)
    r_low = ground_radius + h_low
    mu_low = np.abs(r0 * mu + t_low) / radius_after(NUMPY, r0, mu, t_low)
    length = e - a
    return _Pieces(ray, mu, a, e, rising, h_low, r_low, mu_low, length, rise_after(NUMPY, r_low, mu_low, length), lit)


def _sub_interval_counts(pieces: _Pieces, n_sub: int, top: float, breakpoints: np.ndarray):
    """(graded sub-intervals, breakpoint crossings, the crossings' altitude gains sorted, inf-padded) per piece.

    A piece rising through the whole atmosphere gets ``n_sub`` graded sub-intervals; one rising less
    gets as many as keep the same geometric grading ratio (at least 1), e.g. 1 for a ray from 2 m
    to the ground; plus one sub-interval per breakpoint altitude it crosses.
    """
    full = np.log1p(top / _GRADING_HEIGHT)
    graded = np.clip(np.ceil(n_sub * np.log1p(pieces.gain / _GRADING_HEIGHT) / full - 1e-9), 1, n_sub).astype(int)
    crossing = breakpoints[None, :] - pieces.h_low[:, None]
    crossed = (crossing > 0) & (crossing < pieces.gain[:, None])
    return graded, crossed.sum(axis=1), np.sort(np.where(crossed, crossing, np.inf), axis=1)


def _nodes(pieces: _Pieces, n_graded: int, crossings: np.ndarray, gauss_nodes: np.ndarray):
    """(t (k, n, g) m along the ray, half-widths (k, n) m) of the Gauss nodes of pieces.

    Each piece has ``n_graded`` graded sub-intervals (geometric in altitude gain from the low end, module
    docstring) and one more per breakpoint crossing (gains ``crossings`` (k, c) m), running from the low end.
    """
    log_gain = np.log1p(pieces.gain / _GRADING_HEIGHT)[:, None]
    graded = _GRADING_HEIGHT * np.expm1(np.arange(1, n_graded) / n_graded * log_gain)
    rise = np.sort(np.concatenate([graded, crossings], axis=1), axis=1)
    r, m, length = pieces.r_low[:, None], pieces.mu_low[:, None], pieces.length[:, None]
    inner = np.minimum(distance_to_rise(NUMPY, r, m, rise), length)
    edges = np.concatenate([np.zeros_like(r), inner, length], axis=1)
    half = 0.5 * np.diff(edges, axis=1)
    s = edges[:, :-1, None] + half[..., None] * (gauss_nodes + 1)
    low = np.where(pieces.rising, pieces.start, pieces.end)[:, None, None]
    return np.where(pieces.rising[:, None, None], low + s, low - s), half


# --- the integral -------------------------------------------------------------------------------

def _ray_block(optics: Optics, table: SunColumnTable, h0: float, sun: np.ndarray, d: np.ndarray,
               limit: np.ndarray, n_sub: int, order: int) -> tuple[np.ndarray, np.ndarray]:
    """(column ∫ρ_p dt over the whole ray (n, P) m, radiance (n, nλ) sr⁻¹) for unit directions d (n, 3)."""
    R, top = table.ground_radius, table.top_altitude
    r0 = R + h0
    mu = np.clip(d[:, 2], -1.0, 1.0)
    b = np.clip(d @ sun, -1.0, 1.0)
    enter, leave = air_segment(NUMPY, np.full(mu.shape, h0), mu, R, top)
    reaches = np.isfinite(enter)
    start = np.where(reaches, enter, 0.0)
    end = np.where(reaches, np.maximum(np.minimum(leave, limit), start), 0.0)
    starts, ends, shadowed = _pieces(r0, mu, b, sun, start, end, R, optics.breakpoints)
    keep = ends > starts
    ray = np.broadcast_to(np.arange(len(mu))[:, None], keep.shape)[keep]
    pieces = _described(h0, r0, ray, mu[ray], starts[keep], ends[keep], ~shadowed[keep], R)
    P, n_lambda = optics.extinction.shape
    gauss_nodes, gauss_weights, cumulative = _gauss_legendre(order)
    n_graded, n_crossed, crossings = _sub_interval_counts(pieces, n_sub, top, optics.breakpoints)
    # Pass 1, per group of pieces with equal sub-interval counts: nodes, densities, view columns
    # from the low end (earlier sub-intervals + the part of the node's own) and piece totals.
    piece_total = np.zeros((len(ray), P))
    groups = []
    for g in np.unique(n_graded * (len(optics.breakpoints) + 1) + n_crossed):
        index = np.flatnonzero(n_graded * (len(optics.breakpoints) + 1) + n_crossed == g)
        group = pieces.take(index)
        c = int(n_crossed[index[0]])
        t, half = _nodes(group, int(n_graded[index[0]]), crossings[index, :c], gauss_nodes)
        h = h0 + rise_after(NUMPY, r0, group.mu[:, None, None], t)
        density = np.stack([p(h) for p in optics.profiles], axis=-1)         # (k, n, g, P)
        sub_totals = half[..., None] * np.einsum("j,knjp->knp", gauss_weights, density)
        from_low = (np.cumsum(sub_totals, axis=1) - sub_totals)[:, :, None, :] + half[..., None, None] * (
            cumulative @ density)
        piece_total[index] = np.sum(sub_totals, axis=1)
        groups.append((index, group, t, half, h, density, from_low))
    dense = np.zeros(keep.shape + (P,))
    dense[keep] = piece_total
    before = (np.cumsum(dense, axis=1) - dense)[keep]                          # columns of earlier pieces
    # Pass 2: in-scattering on the lit pieces, T counted from the observer.
    piece_radiance = np.zeros((len(ray), n_lambda))
    scattering = optics.angular_scattering(b)                                  # (n, P, nλ)
    for index, group, t, half, h, density, from_low in groups:
        lit = group.lit
        if not np.any(lit):
            continue
        index, group, t, half, h, density, from_low = (index[lit], group.take(lit), t[lit], half[lit], h[lit],
                                                       density[lit], from_low[lit])
        total = piece_total[index][:, None, None, :]
        view = before[index][:, None, None, :] + np.where(group.rising[:, None, None, None], from_low,
                                                          total - from_low)
        mu_sun = (r0 * sun[2] + t * b[group.ray][:, None, None]) / radius_after(NUMPY, r0, group.mu[:, None, None], t)
        sun_columns, shadow = table.columns(h, mu_sun)
        attenuation = np.exp(-(view + sun_columns) @ optics.extinction)       # (k, n, g, nλ)
        attenuation[shadow] = 0.0
        weighted = density * (half[..., None, None] * gauss_weights[:, None])
        k, nodes = len(index), t.shape[1] * t.shape[2]
        # Σ_nodes w ρ_p T (k, P, nλ), then Σ_p with the ray's βsc,p Φ_p.
        moments = np.matmul(weighted.reshape(k, nodes, P).transpose(0, 2, 1), attenuation.reshape(k, nodes, n_lambda))
        piece_radiance[index] = np.sum(moments * scattering[group.ray], axis=1)
    radiance = np.zeros((len(mu), n_lambda))
    np.add.at(radiance, ray, piece_radiance)
    return dense.sum(axis=1), radiance


def single_scattering(atmosphere: Any, observer_altitude: float, sun: Any, directions: Any, wavelengths: Any,
                      distance: Any = None, sub_intervals: int = 4, order: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """Transmittance and single-scattered radiance along each view ray (module docstring).

    The ray ends where it leaves the atmosphere or hits the ground, or at ``distance`` if that comes first.
    NaN directions or distances give NaN.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    observer_altitude : float
        Altitude of the observer above the ground (m), ≥ 0.
    sun : array_like
        Unit vector toward the sun in the observer frame (+Z zenith), shape (3,).
    directions : array_like
        Unit view vectors in the observer frame, shape (..., 3).
    wavelengths : array_like
        Wavelengths (nm), shape (nλ,).
    distance : array_like or None
        Where the ray ends (m), broadcast to the directions' shape; None or inf: no limit.
    sub_intervals : int
        Graded sub-intervals of a piece that rises through the whole atmosphere, ≥ 1.
    order : int
        Gauss–Legendre nodes per sub-interval, ≥ 1.

    Returns
    -------
    transmittance : numpy.ndarray
        T(0, t_end), dimensionless, shape (..., nλ).
    radiance : numpy.ndarray
        Single-scattered radiance, sr⁻¹ per unit top-of-atmosphere solar irradiance, shape (..., nλ).

    Raises
    ------
    InputError
        If ``directions`` is not of shape (..., 3) or a distance is negative.
    """
    wavelengths = np.atleast_1d(np.asarray(wavelengths, dtype=float))
    v = np.asarray(directions, dtype=float)
    if v.ndim == 0 or v.shape[-1] != 3:
        raise InputError("directions", v.shape, "must have shape (..., 3)")
    shape = v.shape[:-1]
    with np.errstate(invalid="ignore", divide="ignore"):
        v = v / np.linalg.norm(v, axis=-1, keepdims=True)
    sun = np.asarray(sun, dtype=float)
    sun = sun / np.linalg.norm(sun)
    limit = np.broadcast_to(np.inf if distance is None else np.asarray(distance, dtype=float), shape)
    if np.any(limit < 0):
        raise InputError("distance", float(limit[limit < 0].flat[0]), "must be >= 0 m")
    h0 = float(observer_altitude)
    if not (np.isfinite(h0) and h0 >= 0):
        raise InputError("observer_altitude", observer_altitude, "must be finite and >= 0 m")
    ok = np.all(np.isfinite(v), axis=-1) & ~np.isnan(limit)
    optics = profile_optics(atmosphere, wavelengths)
    transmittance = np.full(shape + wavelengths.shape, np.nan)
    radiance = np.full(shape + wavelengths.shape, np.nan)
    if not optics.profiles:
        transmittance[ok], radiance[ok] = 1.0, 0.0
        return transmittance, radiance
    table = sun_column_table(optics.profiles, float(atmosphere.ground_radius), float(atmosphere.thickness))
    d, d_limit = v[ok], limit[ok]
    P, n_lambda = optics.extinction.shape
    # Rays per block: most rays have 1 or 2 pieces (up to 3 + 2B cuts at low sun).
    step = max(1, _VALUES_PER_BLOCK
               // (2 * (sub_intervals + len(optics.breakpoints)) * order * (3 * P + 2 * n_lambda)))
    columns, values = np.zeros((len(d), P)), np.zeros((len(d), n_lambda))
    for i in range(0, len(d), step):
        columns[i:i + step], values[i:i + step] = _ray_block(optics, table, h0, sun, d[i:i + step],
                                                             d_limit[i:i + step], sub_intervals, order)
    transmittance[ok] = np.exp(-columns @ optics.extinction)
    radiance[ok] = values
    return transmittance, radiance


def sun_transmittance_at(atmosphere: Any, altitude: Any, mu_sun: Any, wavelengths: Any) -> np.ndarray:
    """T_sun (..., nλ) from the cached table at altitude (m, inside the atmosphere) and cos sun zenith μ_sun.

    What the sky integral uses at each sample point (0 in the planet's shadow).

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    altitude : array_like
        Altitude (m), inside the atmosphere.
    mu_sun : array_like
        Cosine of the sun's zenith angle.
    wavelengths : array_like
        Wavelengths (nm), shape (nλ,).

    Returns
    -------
    numpy.ndarray
        T_sun, dimensionless in [0, 1], shape (..., nλ).
    """
    wavelengths = np.atleast_1d(np.asarray(wavelengths, dtype=float))
    optics = profile_optics(atmosphere, wavelengths)
    h, mu = np.broadcast_arrays(np.asarray(altitude, dtype=float), np.asarray(mu_sun, dtype=float))
    if not optics.profiles:
        return np.ones(h.shape + wavelengths.shape)
    table = sun_column_table(optics.profiles, float(atmosphere.ground_radius), float(atmosphere.thickness))
    columns, shadow = table.columns(h, mu)
    return np.where(shadow[..., None], 0.0, np.exp(-columns @ optics.extinction))


# --- the model ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class Nishita1993(SpectralModel):
    """Nishita et al. 1993 single scattering (module docstring).

    ``sub_intervals`` graded sub-intervals of ``order``-point Gauss–Legendre for a ray piece through the whole
    atmosphere (fewer for shorter pieces), plus one per breakpoint it crosses.
    """

    sub_intervals: int = 4
    order: int = 6

    name = NAME
    description = (
        "Nishita, Sirai, Tadamura, Nakamae 1993 (\"Display of the Earth Taking into Account Atmospheric "
        "Scattering\", SIGGRAPH 93): exact single scattering by graded Gauss-Legendre integration along the "
        "view ray (cut at the tangent point, Earth's shadow and the layers' breakpoints), sun optical depth "
        "from a precomputed (altitude, sun angle) table; Rayleigh, aerosols and absorbers, Earth's "
        "curvature and shadow, twilight, observers in space. Ignores multiple scattering and ground "
        "reflection (black ground below the horizon), refraction and the sun's disc.")
    capabilities = frozenset({SKY, AERIAL, SUN})

    def __post_init__(self):
        """Check the quadrature settings: ``InputError`` unless each is an integer ≥ 1."""
        for field, value in (("sub_intervals", self.sub_intervals), ("order", self.order)):
            if not (isinstance(value, int) and value >= 1):
                raise InputError(field, value, "must be an integer >= 1")

    def spectral(self, case: Any, directions: Any, distance: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """(transmittance (..., nλ), radiance (..., nλ) sr⁻¹ per unit solar irradiance) at case.wavelengths.

        Parameters
        ----------
        case : CaseLike
            The Case.
        directions : array_like
            Unit view vectors in the observer frame, shape (..., 3).
        distance : array_like or None
            Distance to the surface (m), ≥ 0 or inf, broadcast to (...); None for the sky.

        Returns
        -------
        transmittance : numpy.ndarray
            Dimensionless, shape (..., nλ) at ``case.wavelengths``.
        radiance : numpy.ndarray
            sr⁻¹ per unit solar irradiance, shape (..., nλ).
        """
        return single_scattering(case.atmosphere, case.observer_altitude, case.sun_direction, directions,
                                 case.wavelengths, distance, self.sub_intervals, self.order)

    def sun_transmittance(self, case: Any) -> np.ndarray:
        """(nλ,) transmittance of direct sunlight to the observer.

        The table's inside the atmosphere, ``optical_depth.sun_transmittance`` for an observer above it.

        Parameters
        ----------
        case : CaseLike
            The Case.

        Returns
        -------
        numpy.ndarray
            Dimensionless in [0, 1], shape (nλ,).
        """
        mu_sun = float(np.clip(np.sin(case.sun_elevation), -1.0, 1.0))
        if case.observer_altitude >= case.atmosphere.thickness:
            return _exact_sun_transmittance(case.atmosphere, case.wavelengths, case.observer_altitude, mu_sun)
        return sun_transmittance_at(case.atmosphere, case.observer_altitude, mu_sun, case.wavelengths)


MODEL = Nishita1993()

__all__ = ["MODEL", "NAME", "Nishita1993", "SunColumnTable", "single_scattering", "sun_column_table",
           "sun_transmittance_at"]
