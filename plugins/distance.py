"""Distance proposals of the fast integrator's forced collisions (``plugins.fast``).

A segment [0, L] of a ray through the atmosphere is cut into pieces [p_j, p_{j+1}]
(``FastCore.cuts``: monotone altitude, no density kink inside); at the piece ends the integrator
knows the exact optical depth τ_λ(p_j) of every channel λ (Gauss–Legendre, ``FastCore.depth``).
On these pieces this module builds closed-form pdfs over t ∈ [0, L], samples them and evaluates
them, in float64:

- **exponential** (``Exponential``): values g_j ≥ 0 at the piece ends; piece j is drawn with
  probability W_j/W, W_j = L_j(g_j + g_{j+1})/2, and within it t with density ∝ e^{k_j f}
  (f = (t − p_j)/L_j, k_j = log(g_{j+1}/g_j)). With g = σs·T it is the density proposal (σs·T at the piece ends), with
  g = ℓ·T, ℓ = Σ_c σs,c Φ_c(μ)·T_sun·V the air's sunlight scattered along the ray, the lit one.
- **optical depth** (``OpticalDepth``): σ̃_λ(t) = c_j e^{k_j f} on each piece, k_j the log ratio
  of σt,λ at its ends and c_j such that ∫σ̃_λ over the piece is the exact Δτ_λ; so τ̃_λ equals
  τ_λ at every piece end, and the pdf σ̃_λ e^{−τ̃_λ}/(1 − e^{−τ_λ(L)}) is sampled by inverting
  τ̃_λ = −log(1 − u(1 − e^{−τ_λ(L)})). Whatever the fit, its weight σs,λT_λ/p is close to the
  single-scattering albedo times 1 − e^{−τ_λ(L)}: it is the defensive part of the mixture, where an
  exponential fit of σs·T itself can miss a peak inside a thick piece by orders of magnitude.

Every pdf is exact for the way its samples are drawn, so an estimator that divides by it is
unbiased whatever the fits' quality; the fits only set the variance.
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi

from skyref.plugins.phase import channel_of

#: Below this |k| the exponential pieces are evaluated as their linear limits.
TINY_RATE = 1e-6
#: |k| beyond this is clipped (e^k stays finite in float64).
MAX_RATE = 600.0
#: Floor of the arguments of float64 logarithms: keeps the log finite (≈ −690.8) where its argument
#: rounds to 0, far below any value that matters, and above float64's smallest normal number (2.2e-308).
LOG_FLOOR = 1e-300


def _safe(k):
    """(|k| < ``TINY_RATE``, k with those lanes replaced by 1): a divisor that is never 0."""
    small = dr.abs(k) < TINY_RATE
    return small, dr.select(small, 1.0, k)


def exponential_mean(k):
    """Mean of e^{k s} over s ∈ [0, 1]: (e^k − 1)/k = ∫_0^1 e^{k s} ds (1 + k/2 where |k| is tiny).

    Parameters
    ----------
    k : mi.Float64
        Rate, dimensionless (per unit fraction of a piece).

    Returns
    -------
    mi.Float64
        (e^k − 1)/k, dimensionless, > 0.
    """
    small, safe = _safe(k)
    return dr.select(small, 1.0 + 0.5 * k, (dr.exp(safe) - 1.0) / safe)


def exponential_density(k, f):
    """Density of the fraction f on [0, 1]: d/df of ``exponential_share``, k e^{k f}/(e^k − 1).

    Parameters
    ----------
    k : mi.Float64
        Rate, dimensionless.
    f : mi.Float64
        Fraction of the piece, in [0, 1].

    Returns
    -------
    mi.Float64
        The density per unit fraction, dimensionless.
    """
    return dr.exp(k * f) / exponential_mean(k)


def exponential_share(k, f):
    """Share of ∫_0^1 e^{k s} ds below f: (e^{k f} − 1)/(e^k − 1) (f where |k| is tiny).

    Parameters
    ----------
    k : mi.Float64
        Rate, dimensionless.
    f : mi.Float64
        Fraction of the piece, in [0, 1].

    Returns
    -------
    mi.Float64
        The share, in [0, 1].
    """
    small, safe = _safe(k)
    return dr.select(small, f, (dr.exp(safe * f) - 1.0) / (dr.exp(safe) - 1.0))


def exponential_inverse(k, share):
    """Inverse of ``exponential_share``: the fraction f with ``exponential_share``(k, f) = share.

    f = log(1 + share·(e^k − 1))/k (share where |k| is tiny), clipped to [0, 1].

    Parameters
    ----------
    k : mi.Float64
        Rate, dimensionless.
    share : mi.Float64
        Share of the piece's mass, in [0, 1].

    Returns
    -------
    mi.Float64
        f, in [0, 1].
    """
    small, safe = _safe(k)
    f = dr.log(dr.maximum(1.0 + share * (dr.exp(safe) - 1.0), LOG_FLOOR)) / safe
    return dr.clip(dr.select(small, share, f), 0.0, 1.0)


def pick(index: mi.UInt32, values: list):
    """Per-lane element ``values[index]`` of a list of Dr.Jit values.

    Parameters
    ----------
    index : mi.UInt32
        Index per lane.
    values : list
        Dr.Jit values (or Python numbers) of one type.

    Returns
    -------
    Dr.Jit value
        values[index] per lane; the last value where index is past the end.
    """
    chosen = values[-1]
    for k in range(len(values) - 2, -1, -1):
        chosen = dr.select(index == k, values[k], chosen)
    return chosen


def count_below(x, bounds: list) -> mi.UInt32:
    """Count of the ascending ``bounds`` that are ≤ x, per lane.

    Parameters
    ----------
    x : mi.Float64
        Value per lane.
    bounds : list
        Ascending bounds (per lane or scalars), in the unit of x.

    Returns
    -------
    mi.UInt32
        The count, in [0, len(bounds)].
    """
    return sum((dr.select(x >= b, mi.UInt32(1), mi.UInt32(0)) for b in bounds), mi.UInt32(0))


def locate(target, cumulative: list) -> tuple[mi.UInt32, mi.Float64]:
    """Piece holding ``target`` in the cumulative masses c_0 ≤ … ≤ c_n of pieces, and its share below it.

    j is the first piece with target < c_{j+1} (the last one takes the rest).

    Parameters
    ----------
    target : mi.Float64
        Cumulative mass to locate, in [c_0, c_n].
    cumulative : list of mi.Float64
        Ascending cumulative masses c_0 ≤ … ≤ c_n of the n pieces.

    Returns
    -------
    tuple of (mi.UInt32, mi.Float64)
        (piece j, the share of piece j's mass below ``target``, in [0, 1]; 0 for an empty piece).
    """
    j = dr.minimum(count_below(target, cumulative[1:-1]), len(cumulative) - 2)
    low, high = pick(j, cumulative[:-1]), pick(j, cumulative[1:])
    share = dr.select(high > low, (target - low) / dr.select(high > low, high - low, 1.0), 0.0)
    return j, dr.clip(share, 0.0, 1.0)


def inserted(points: list, x) -> list:
    """Ascending ``points`` with x inserted in order, per lane.

    out_0 = min(p_0, x), out_k = max(p_{k−1}, min(p_k, x)), out_n = max(p_{n−1}, x).

    Parameters
    ----------
    points : list of mi.Float64
        Ascending points p_0 ≤ … ≤ p_{n−1} (m).
    x : mi.Float64
        Point to insert (m).

    Returns
    -------
    list of mi.Float64
        The n + 1 ascending points.
    """
    return ([dr.minimum(points[0], x)] + [dr.maximum(a, dr.minimum(b, x)) for a, b in zip(points[:-1], points[1:])]
            + [dr.maximum(points[-1], x)])


class Segment:
    """The pieces of one segment: ``points`` p_0 ≤ … ≤ p_n (m, float64, from the segment start)."""

    def __init__(self, points: list):
        self.points = points
        self.lengths = [b - a for a, b in zip(points[:-1], points[1:])]

    def piece_of(self, t) -> mi.UInt32:
        """Piece holding distance t (the last one at or past the end).

        Parameters
        ----------
        t : mi.Float64
            Distance from the segment start (m).

        Returns
        -------
        mi.UInt32
            The piece's index j.
        """
        return dr.minimum(count_below(t, self.points[1:-1]), len(self.lengths) - 1)

    def place(self, t) -> tuple[mi.UInt32, mi.Float64, mi.Float64]:
        """Piece, piece start and fraction of distance t: f = (t − p_j)/L_j.

        Parameters
        ----------
        t : mi.Float64
            Distance from the segment start (m).

        Returns
        -------
        tuple of (mi.UInt32, mi.Float64, mi.Float64)
            (piece j, its start p_j (m), the fraction f, in [0, 1]; 0 on an empty piece).
        """
        j = self.piece_of(t)
        a, length = pick(j, self.points[:-1]), pick(j, self.lengths)
        return j, a, dr.select(length > 0, (t - a) / dr.select(length > 0, length, 1.0), 0.0)

    def at(self, j, f) -> mi.Float64:
        """Distance (m, from the segment start) at fraction f of piece j.

        Parameters
        ----------
        j : mi.UInt32
            Piece index.
        f : mi.Float64
            Fraction of the piece, in [0, 1].

        Returns
        -------
        mi.Float64
            p_j + L_j f (m).
        """
        return pick(j, self.points[:-1]) + pick(j, self.lengths) * f


class Exponential:
    """Piecewise-exponential pdf over a segment from values g_j ≥ 0 at the piece ends.

    Piece j with probability W_j/W, W_j = L_j(g_j + g_{j+1})/2 (trapezoid), and within it the
    density ∝ e^{k_j f}, k_j = log(g_{j+1}/g_j) (clipped to ±``MAX_RATE``):
    pdf(t) = (W_j/W)·k_j e^{k_j f}/((e^{k_j} − 1) L_j). Only the chosen piece's k is ever computed.
    """

    def __init__(self, segment: Segment, values: list):
        self.segment = segment
        self.values = [dr.maximum(mi.Float64(v), 0.0) for v in values]
        self.below = [mi.Float64(0.0)]
        for length, g0, g1 in zip(segment.lengths, self.values[:-1], self.values[1:]):
            self.below.append(self.below[-1] + 0.5 * length * (g0 + g1))
        self.total = self.below[-1]

    def rate(self, j) -> mi.Float64:
        """Rate k_j = log(g_{j+1}/g_j) of piece j (dimensionless, clipped to ±``MAX_RATE``)."""
        return rate(pick(j, self.values[:-1]), pick(j, self.values[1:]))

    def sample(self, u: mi.Float64) -> mi.Float64:
        """Distance drawn with this pdf.

        Parameters
        ----------
        u : mi.Float64
            Uniform number in [0, 1).

        Returns
        -------
        mi.Float64
            The distance from the segment start (m).
        """
        j, share = locate(u * self.total, self.below)
        return self.segment.at(j, exponential_inverse(self.rate(j), share))

    def pdf(self, j, f) -> mi.Float64:
        """Pdf at fraction f of piece j.

        Parameters
        ----------
        j : mi.UInt32
            Piece index.
        f : mi.Float64
            Fraction of the piece, in [0, 1].

        Returns
        -------
        mi.Float64
            The pdf (m⁻¹); 0 where the values are all 0 or the piece is empty.
        """
        length = pick(j, self.segment.lengths)
        weight = pick(j, self.below[1:]) - pick(j, self.below[:-1])
        ok = (self.total > 0) & (length > 0)
        return dr.select(ok, weight * exponential_density(self.rate(j), f)
                         / dr.select(ok, self.total * length, 1.0), 0.0)


class OpticalDepth:
    """Optical-depth pdf σ̃_λ e^{−τ̃_λ}/(1 − e^{−τ_λ(L)}) of each channel λ over a segment.

    Built from the optical depths τ_λ at the piece ends and the coefficients σ_λ there (module
    docstring; a spectrum per piece end).
    """

    def __init__(self, segment: Segment, taus: list, sigmas: list):
        self.segment = segment
        self.taus, self.sigmas = taus, sigmas

    def sample(self, channel: mi.UInt32, u: mi.Float64) -> mi.Float64:
        """Distance drawn with the pdf of channel ``channel`` (per lane): τ̃ = −log(1 − u(1 − e^{−τ(L)})).

        Parameters
        ----------
        channel : mi.UInt32
            Channel per lane.
        u : mi.Float64
            Uniform number in [0, 1).

        Returns
        -------
        mi.Float64
            The distance from the segment start (m).
        """
        taus = [mi.Float64(channel_of(t, channel)) for t in self.taus]
        target = -dr.log(dr.maximum(1.0 - u * (1.0 - dr.exp(-taus[-1])), LOG_FLOOR))
        j, share = locate(target, taus)
        s0, s1 = (mi.Float64(channel_of(pick(j, s), channel)) for s in (self.sigmas[:-1], self.sigmas[1:]))
        return self.segment.at(j, exponential_inverse(rate(s0, s1), share))

    def pdfs(self, j, f, channels: int | None = None) -> list[mi.Float64]:
        """Pdf of each channel at fraction f of piece j.

        Parameters
        ----------
        j : mi.UInt32
            Piece index.
        f : mi.Float64
            Fraction of the piece, in [0, 1].
        channels : int, optional
            Only the first ``channels`` channels (default: all of the spectrum's).

        Returns
        -------
        list of mi.Float64
            The pdf (m⁻¹) of each channel; 0 on a segment without extinction.
        """
        low, high = pick(j, self.taus[:-1]), pick(j, self.taus[1:])
        s0, s1 = pick(j, self.sigmas[:-1]), pick(j, self.sigmas[1:])
        length = pick(j, self.segment.lengths)
        result = []
        for c in range(channels or dr.size_v(mi.UnpolarizedSpectrum)):
            a, b, k = mi.Float64(low[c]), mi.Float64(high[c]), rate(mi.Float64(s0[c]), mi.Float64(s1[c]))
            tau = a + (b - a) * exponential_share(k, f)
            total = 1.0 - dr.exp(-mi.Float64(self.taus[-1][c]))
            ok = (total > 0) & (length > 0)
            density = (b - a) * exponential_density(k, f) * dr.exp(-tau)
            result.append(dr.select(ok, density / dr.select(ok, total * length, 1.0), 0.0))
        return result


def rate(s0: mi.Float64, s1: mi.Float64) -> mi.Float64:
    """Log ratio log(s1/s0) of two values ≥ 0, clipped to ±``MAX_RATE`` (0 where both are 0).

    Parameters
    ----------
    s0, s1 : mi.Float64
        Values at a piece's start and end (≥ 0, in one unit).

    Returns
    -------
    mi.Float64
        The rate k, dimensionless, in [−``MAX_RATE``, ``MAX_RATE``].
    """
    return dr.clip(dr.log(dr.maximum(s1, LOG_FLOOR) / dr.maximum(s0, LOG_FLOOR)), -MAX_RATE, MAX_RATE)
