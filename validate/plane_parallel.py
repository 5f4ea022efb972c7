"""An independent plane-parallel radiative-transfer solver: successive orders of scattering.

It shares nothing with the path tracer but the phase functions it is given, and it is
the yardstick of the plane-parallel check (``validate.checks.plane_parallel``).

Problem (scalar: no polarisation). A slab of homogeneous layers (optical depth τ measured
down from the top, 0 ≤ τ ≤ τ*), each with a single-scattering albedo ω and a phase
function Φ(cos Θ) (sr⁻¹, ∫Φ dΩ = 1, Θ between the directions of travel; a layer of mixed
constituents has the mixture Φ = Σ_c w_c Φ_c, ``PhaseMixture``), over a Lambertian
ground of albedo a, lit at the top by a collimated beam of irradiance E = 1 on a surface
normal to it, travelling down with cos zenith μ0. With u the cosine of a direction of
travel (u > 0 up) the radiance obeys (Chandrasekhar 1960, *Radiative Transfer*, §1, §72)

    u dI/dτ = I − J,   J(τ, u, φ) = ω ∫ Φ I dΩ' + ω Φ(Θ0) E e^{−τ/μ0},

with no diffuse light entering at the top and I↑(τ*) = (a/π)·(downward flux at the ground).
Units: radiance per unit irradiance of the beam, sr⁻¹ (skyref's ``rgb`` mode).

Method.
- Azimuth: I = Σ_m I^m(τ, u) cos mΔφ, Δφ the azimuth of travel relative to the beam's.
  Φ^m(u, u') = (1/2π)∫Φ(cos Θ) cos mΔφ dΔφ, cos Θ = uu' + √(1−u²)√(1−u'²) cos Δφ, by the
  trapezoid rule on ``azimuths`` points (spectral for a periodic function), so that any
  phase function works (Rayleigh: m ≤ 2; Henyey–Greenstein: modes until |Φ^m| < 1e-10
  of Φ^0); then J^m = 2πω ∫ Φ^m(u, u') I^m(u') du'. The modes are linear in Φ, so they are
  computed once per distinct constituent phase function Φ_c of the slab and each layer weighs
  them by s_c = ω w_c = τ_s,c/τ (the part of its extinction that is scattering by constituent c):
  a slab of many layers costs what a slab of one costs, per depth interval.
- Directions: double Gauss–Legendre, ``streams`` nodes on each hemisphere.
- Depth: each layer is cut into intervals of at most ``max_step`` in τ; along each interval
  the formal solution I(τ_a) = I(τ_b) e^{−Δ/μ} + ∫ J e^{−(t−τ_a)/μ} dt/μ (and its downward
  twin) is integrated exactly for a source linear in τ.
- Orders: the first order (single scattering, and the direct beam reflected by the ground)
  is exact: its source ∝ e^{−τ/μ0} is integrated in closed form, at the nodes per mode and
  at any output direction with the exact Φ(Θ) (so the forward peak needs no modes). Order
  n ≥ 2 takes its source from order n − 1 at the nodes, and its ground term
  2a Σ w μ I↓^0(τ*) from order n − 1's downward flux; orders are added until one is below
  ``tolerance`` of the sum.
- Output at any direction: the exact first order plus the orders ≥ 2 of the formal
  solution along that direction with the source from the summed node field (Nakajima &
  Tanaka 1988's idea of exact single scattering on top of a quadrature for the rest).

Tested in ``tests/validate/test_plane_parallel.py`` against the thin-slab limit, energy
conservation, van de Hulst's (1980) isotropic tables, DISORT's Henyey–Greenstein test problem
(g = 0.75), the Lambertian-ground formula of Chandrasekhar §72, reciprocity, an absorbing
layer's exact attenuation, and mixed layers solved per constituent as they are per layer.
"""

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.special import exprel

from skyref.errors import InputError, in_range, positive

#: A phase function: Φ(cos Θ) (sr⁻¹) of an array of cosines.
Phase = Callable[[np.ndarray], np.ndarray]
#: Azimuthal modes are kept while max|Φ^m| exceeds this fraction of max|Φ^0|: below the orders' default
#: tolerance (1e-9), so the truncated modes add less than the truncated orders.
MODE_FLOOR = 1e-10
#: Orders after which ``solve`` gives up with a RuntimeError rather than loop on a slab that does not converge.
MAX_ORDERS = 5000
#: Depth levels per stacked matrix product (``mode_products``): OpenBLAS runs a product of fewer than
#: 4·65536 multiply-adds on one thread, and its threads, spinning, make a threaded one slower when the
#: machine's other cores are busy.
LEVEL_BLOCK = 32


@dataclass(frozen=True)
class PhaseMixture:
    """Φ(cos Θ) = Σ_c w_c Φ_c(cos Θ) (sr⁻¹).

    Constituents mixed in one volume, ``parts`` the pairs (w_c, Φ_c) with w_c the constituent's share of
    the scattering (Σ w_c = 1).
    """

    parts: tuple[tuple[float, Phase], ...]

    def __call__(self, mu: np.ndarray) -> np.ndarray:
        """Φ(cos Θ) (sr⁻¹) at the cosines ``mu``, their shape."""
        return sum(w * phase(mu) for w, phase in self.parts)


def _components(phase: Phase) -> tuple[tuple[float, Phase], ...]:
    """(w_c, Φ_c) of a phase function: a mixture's parts, or the function itself with weight 1."""
    return phase.parts if isinstance(phase, PhaseMixture) else ((1.0, phase),)


@dataclass(frozen=True)
class Layer:
    """A homogeneous layer.

    ``optical_depth`` τ (extinction), ``single_scattering_albedo`` ω, ``phase`` Φ(cos Θ) in sr⁻¹ with ∫Φ
    dΩ = 1.
    """

    optical_depth: float
    single_scattering_albedo: float
    phase: Phase

    def __post_init__(self):
        """Check τ > 0 and ω in [0, 1] (InputError otherwise)."""
        positive("layer.optical_depth", self.optical_depth)
        in_range("layer.single_scattering_albedo", self.single_scattering_albedo, 0.0, 1.0)

    @classmethod
    def mixture(cls, parts: Sequence[tuple[float, float, Phase | None]]) -> "Layer":
        """The layer of constituents (extinction τ_c, scattering τ_s,c, Φ_c) mixed in one volume.

        τ = Σ τ_c, ω = Σ τ_s,c / τ, Φ = Σ τ_s,c Φ_c / Σ τ_s,c (coefficients add, Hoffman & Preetham 2002,
        Eqs. 4, 8).

        Parameters
        ----------
        parts : sequence of (float, float, Phase or None)
            Per constituent (τ_c, τ_s,c, Φ_c), optical depths dimensionless; Φ_c may be None for a
            constituent that only absorbs (τ_s,c = 0).

        Returns
        -------
        Layer
            The mixed layer.

        Raises
        ------
        InputError
            If the parts have no extinction or no scattering.
        """
        extinction = float(sum(p[0] for p in parts))
        scattering = float(sum(p[1] for p in parts))
        if extinction <= 0 or scattering <= 0:
            raise InputError("layer.mixture", [p[:2] for p in parts], "needs some extinction and scattering")
        phases = tuple((float(p[1]) / scattering, p[2]) for p in parts if p[1] > 0)
        return cls(extinction, scattering / extinction, PhaseMixture(phases))


@dataclass(frozen=True)
class Slab:
    """Layers from the top down over a Lambertian ground of albedo ``ground_albedo``."""

    layers: tuple[Layer, ...]
    ground_albedo: float = 0.0

    def __post_init__(self):
        """Check the layers and the albedo (InputError otherwise)."""
        if not self.layers:
            raise InputError("slab.layers", self.layers, "needs at least one layer")
        object.__setattr__(self, "layers", tuple(self.layers))
        in_range("slab.ground_albedo", self.ground_albedo, 0.0, 1.0)

    @property
    def optical_depth(self) -> float:
        """τ* of the whole slab."""
        return float(sum(layer.optical_depth for layer in self.layers))

    def scatterers(self) -> tuple[list[Phase], np.ndarray]:
        """The distinct constituent phase functions of the layers and each one's weight per layer.

        Each layer scatters ω·Φ = Σ_c s_c Φ_c.

        Returns
        -------
        tuple of (list of Phase, numpy.ndarray)
            (the distinct Φ_c, s_c per layer = ω·w_c, shape (len(Φ_c), len(layers)), dimensionless).
        """
        phases: list[Phase] = []
        rows: list[np.ndarray] = []
        for L, layer in enumerate(self.layers):
            for weight, phase in _components(layer.phase):
                if phase not in phases:
                    phases.append(phase)
                    rows.append(np.zeros(len(self.layers)))
                rows[phases.index(phase)][L] += layer.single_scattering_albedo * weight
        return phases, np.array(rows)


def _phase_modes(phase: Phase, u_out: np.ndarray, u_in: np.ndarray, azimuths: int) -> np.ndarray:
    """Φ^m(u_out, u_in), shape (azimuths // 2 + 1, len(u_out), len(u_in)) (sr⁻¹), trapezoid in Δφ.

    C-contiguous: the stacked matrix products of ``_sources`` are much slower on the FFT's mode-last
    layout.
    """
    delta = 2 * np.pi * np.arange(azimuths) / azimuths
    sines = np.sqrt((1 - u_out) * (1 + u_out))[:, None, None] * np.sqrt((1 - u_in) * (1 + u_in))[None, :, None]
    cosine = np.clip(u_out[:, None, None] * u_in[None, :, None] + sines * np.cos(delta), -1.0, 1.0)
    return np.ascontiguousarray(np.moveaxis(np.fft.rfft(phase(cosine), axis=-1).real / azimuths, -1, 0))


def _mode_count(modes: list[np.ndarray]) -> int:
    """The number of azimuthal modes above MODE_FLOOR in any phase function."""
    peak = np.array([np.abs(m).max(axis=(1, 2)) for m in modes]).max(axis=0)
    return int(np.nonzero(peak > MODE_FLOOR * peak[0])[0].max()) + 1


def mode_products(kernel: np.ndarray, field: np.ndarray) -> np.ndarray:
    """kernel^m @ field^m for every mode m: (modes, rows, n) @ (modes, n, levels), ``LEVEL_BLOCK`` levels at a time."""
    blocks = range(0, field.shape[-1], LEVEL_BLOCK)
    return np.concatenate([kernel @ field[..., k:k + LEVEL_BLOCK] for k in blocks], axis=-1)


def attenuation(step: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """e^{−Δ/μ} per direction and interval, shape (len(mu), len(step))."""
    return np.exp(-step[None, :] / mu[:, None])


def linear_weights(step: np.ndarray, mu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(near, far) weights of ∫_0^Δ J(s) e^{−s/μ} ds/μ for J linear from J_near (s = 0) to J_far (s = Δ).

    With x = Δ/μ, far = (1 − e^{−x} − x e^{−x})/x and near = 1 − e^{−x} − far.
    """
    x = step[None, :] / mu[:, None]
    loss = -np.expm1(-x)
    far = (loss - x * np.exp(-x)) / x
    return loss - far, far


def march(transmission: np.ndarray, sources: np.ndarray, start: np.ndarray, upward: bool) -> np.ndarray:
    """Radiance at every level from I(next) = I(previous)·transmission + source.

    Interval by interval from the bottom (upward) or the top; shapes (..., n, K) → (..., n, K + 1).
    """
    levels = np.empty(sources.shape[:-1] + (sources.shape[-1] + 1,))
    order = range(sources.shape[-1] - 1, -1, -1) if upward else range(sources.shape[-1])
    index = -1 if upward else 0
    levels[..., index] = start
    for k in order:
        previous, following = (k + 1, k) if upward else (k, k + 1)
        levels[..., following] = levels[..., previous] * transmission[:, k] + sources[..., k]
    return levels


@dataclass(frozen=True)
class _Grid:
    """Levels (τ at each interval end), the layer of each interval and its step Δ."""

    tau: np.ndarray
    layer: np.ndarray
    step: np.ndarray


def grid(slab: Slab, max_step: float) -> _Grid:
    """Each layer cut into at least 2 equal intervals of at most ``max_step``."""
    edges, owners = [0.0], []
    for index, layer in enumerate(slab.layers):
        count = max(2, int(np.ceil(layer.optical_depth / max_step)))
        edges.extend((edges[-1] + layer.optical_depth * np.arange(1, count + 1) / count).tolist())
        owners.extend([index] * count)
    return _Grid(np.array(edges), np.array(owners), np.diff(edges))


class PlaneParallelSolution:
    """The solved slab for one sun.

    Radiance leaving the top or reaching the ground in any direction, and fluxes. Build it with ``solve``.
    """

    def __init__(self, slab: Slab, mu_sun: float, streams: int, max_step: float, azimuths: int,
                 tolerance: float):
        self.slab, self.mu_sun, self.azimuths = slab, mu_sun, azimuths
        x, w = np.polynomial.legendre.leggauss(streams)
        self.mu, self.weights = 0.5 * (x + 1), 0.5 * w        # Gauss on (0, 1), Σ w = 1
        self.u = np.concatenate([self.mu, -self.mu])           # up, then down
        self.grid = grid(slab, max_step)
        self.phases, strength = slab.scatterers()
        self.strength = strength[:, self.grid.layer]                 # s_c per interval
        self.kernels = [_phase_modes(phase, self.u, self.u, azimuths) for phase in self.phases]
        self.modes = _mode_count(self.kernels)
        self.kernels = [k[:self.modes] for k in self.kernels]
        self.field = self._orders(tolerance)

    # -- the first order -----------------------------------------------------------------
    def _first_order(self, mu: np.ndarray, phase_values: list[np.ndarray]):
        """The first order along the directions of travel +mu and −mu.

        (upward, downward) at every level, shapes (..., len(mu), K + 1). ``phase_values[c]`` is Φ_c (or its
        modes) for the upward and the downward directions stacked, shape (2, ..., len(mu)); the source Σ_c
        s_c Φ_c e^{−τ/μ0} is integrated over each interval in closed form (``exprel``), and the upward light
        starts at the ground as the direct beam reflected there, (a/π)μ0 e^{−τ*/μ0}, in the first entry of
        the leading axis (mode 0, or the one physical-azimuth value).
        """
        g, mu0, slab = self.grid, self.mu_sun, self.slab
        top = np.exp(-g.tau[:-1] / mu0)
        strength = sum(values[..., None] * s for values, s in zip(phase_values, self.strength))  # (2, ..., n, K)
        up = strength[0] * top * (g.step / mu[:, None]) * exprel(-g.step * (1 / mu[:, None] + 1 / mu0))
        down = strength[1] * np.exp(-g.tau[1:] / mu0) * (g.step / mu[:, None]) * \
            exprel(-g.step * (1 / mu[:, None] - 1 / mu0))
        start = np.zeros(up.shape[:-1])
        start[0] = slab.ground_albedo / np.pi * mu0 * np.exp(-slab.optical_depth / mu0)
        transmission = attenuation(g.step, mu)
        return march(transmission, up, start, True), march(transmission, down, np.zeros_like(start), False)

    def _first_order_nodes(self) -> np.ndarray:
        """I_1^m at the nodes and levels, shape (modes, 2·streams, K + 1)."""
        n = len(self.mu)
        beam = np.array([-self.mu_sun])
        per_phase = []
        for phase in self.phases:
            modes = _phase_modes(phase, self.u, beam, self.azimuths)[:self.modes, :, 0]
            modes[1:] *= 2                                         # cos-series: (2 − δ_m0) Φ^m
            per_phase.append(np.stack([modes[:, :n], modes[:, n:]]))
        return np.concatenate(self._first_order(self.mu, per_phase), axis=1)

    # -- orders n >= 2 -------------------------------------------------------------------
    def _sources(self, kernels: list[np.ndarray], node_field: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(J at each interval's top, J at its bottom), shape (modes, n_out, K).

        J^m = 2π Σ_c s_c Σ_j w_j Φ_c^m(u, u_j) I^m(u_j) with each interval's own layer's s_c; ``kernels[c]``
        is Φ_c^m.
        """
        weights = 2 * np.pi * np.concatenate([self.weights, self.weights])
        top = np.zeros((self.modes, kernels[0].shape[1], len(self.grid.step)))
        bottom = np.zeros_like(top)
        for kernel, strength in zip(kernels, self.strength):
            levels = mode_products(kernel * weights, node_field)
            top += strength * levels[..., :-1]
            bottom += strength * levels[..., 1:]
        return top, bottom

    def _ground_term(self, node_field: np.ndarray) -> float:
        """I↑ at the ground of the next order from this field's downward flux: 2a Σ_j w_j μ_j I↓^0(τ*, μ_j)."""
        n = len(self.mu)
        return 2 * self.slab.ground_albedo * float(np.sum(self.weights * self.mu * node_field[0, n:, -1]))

    def _next_order(self, kernels: list[np.ndarray], node_field: np.ndarray, mu: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
        """(upward, downward) levels of the order whose source is ``node_field`` along directions ±mu.

        Shapes (modes, len(mu), K + 1); ``kernels`` hold Φ^m(±mu, u_j) stacked up then down.
        """
        n, step = len(mu), self.grid.step
        top, bottom = self._sources(kernels, node_field)
        near, far = linear_weights(step, mu)
        transmission = attenuation(step, mu)
        start = np.zeros((self.modes, n))
        start[0] = self._ground_term(node_field)
        upward = march(transmission, top[:, :n] * near + bottom[:, :n] * far, start, True)
        downward = march(transmission, bottom[:, n:] * near + top[:, n:] * far, np.zeros((self.modes, n)), False)
        return upward, downward

    def _orders(self, tolerance: float) -> np.ndarray:
        """Σ_n I_n^m at the nodes and levels."""
        order = self._first_order_nodes()
        total = order.copy()
        for _ in range(MAX_ORDERS):
            upward, downward = self._next_order(self.kernels, order, self.mu)
            order = np.concatenate([upward, downward], axis=1)
            total += order
            if np.abs(order).max() <= tolerance * np.abs(total).max():
                return total
        raise RuntimeError(f"successive orders did not converge in {MAX_ORDERS} orders")

    # -- output ----------------------------------------------------------------------------
    def _radiance(self, mu_view: ArrayLike, azimuth: ArrayLike, upward: bool) -> np.ndarray:
        """Radiance leaving the top (``upward``) or reaching the ground along views at ``mu_view``, ``azimuth``."""
        mu_view, azimuth = np.broadcast_arrays(np.asarray(mu_view, dtype=float), np.asarray(azimuth, dtype=float))
        if np.any(~(mu_view > 0) | (mu_view > 1)):
            raise InputError("mu_view", mu_view.tolist(), "must lie in (0, 1]")
        mu = mu_view.ravel()
        u = mu if upward else -mu
        sun = -self.mu_sun
        cosine = u * sun + np.sqrt((1 - u * u) * (1 - sun * sun)) * np.cos(azimuth.ravel())
        single = [phase(cosine)[None, :] for phase in self.phases]
        first_up, first_down = self._first_order(mu, [np.stack([s, s]) for s in single])
        kernels = [_phase_modes(phase, np.concatenate([mu, -mu]), self.u, self.azimuths)[:self.modes]
                   for phase in self.phases]
        rest_up, rest_down = self._next_order(kernels, self.field, mu)
        harmonics = np.cos(np.arange(self.modes)[:, None] * azimuth.ravel()[None, :])
        if upward:
            first, rest = first_up[0, :, 0], rest_up[..., 0]
        else:
            first, rest = first_down[0, :, -1], rest_down[..., -1]
        return (first + np.sum(harmonics * rest, axis=0)).reshape(mu_view.shape)

    def reflected_radiance(self, mu_view: ArrayLike, azimuth: ArrayLike) -> np.ndarray:
        """Radiance leaving the top of the slab toward an observer above it who looks down.

        The observer looks down at an angle arccos(``mu_view``) from the nadir, at ``azimuth`` = the
        view's azimuth minus the sun's (cos Θ of single scattering = sun·view).

        Parameters
        ----------
        mu_view : array_like
            Cosine of the view's angle from the nadir, in (0, 1].
        azimuth : array_like
            The view's azimuth minus the sun's (rad), broadcast with ``mu_view``.

        Returns
        -------
        numpy.ndarray
            Radiance (sr⁻¹ per unit beam irradiance), the broadcast shape.

        Raises
        ------
        InputError
            If a ``mu_view`` lies outside (0, 1].
        """
        return self._radiance(mu_view, azimuth, True)

    def sky_radiance(self, mu_view: ArrayLike, azimuth: ArrayLike) -> np.ndarray:
        """Diffuse radiance reaching the ground from a view up.

        The view is at arccos(``mu_view``) from the zenith and ``azimuth`` = view azimuth minus sun azimuth.

        Parameters
        ----------
        mu_view : array_like
            Cosine of the view's angle from the zenith, in (0, 1].
        azimuth : array_like
            The view's azimuth minus the sun's (rad), broadcast with ``mu_view``.

        Returns
        -------
        numpy.ndarray
            Radiance (sr⁻¹ per unit beam irradiance), the broadcast shape.

        Raises
        ------
        InputError
            If a ``mu_view`` lies outside (0, 1].
        """
        return self._radiance(mu_view, azimuth, False)

    def reflected_flux(self) -> float:
        """Upward flux at the top over the beam's μ0·E (the slab's plane albedo, dimensionless)."""
        n = len(self.mu)
        return 2 * np.pi * float(np.sum(self.weights * self.mu * self.field[0, :n, 0])) / self.mu_sun

    def transmitted_flux(self) -> float:
        """Diffuse downward flux at the ground over μ0·E (dimensionless; the direct beam adds e^{−τ*/μ0})."""
        n = len(self.mu)
        return 2 * np.pi * float(np.sum(self.weights * self.mu * self.field[0, n:, -1])) / self.mu_sun


def solve(slab: Slab, mu_sun: float, streams: int = 32, max_step: float = 0.005, azimuths: int = 512,
          tolerance: float = 1e-9) -> PlaneParallelSolution:
    """Solve ``slab`` lit by a beam of unit irradiance from a sun at cos zenith ``mu_sun`` (0, 1].

    See the module docstring for the method.

    Parameters
    ----------
    slab : Slab
        The slab.
    mu_sun : float
        Cosine of the sun's zenith angle, in (0, 1].
    streams : int
        Gauss nodes per hemisphere, ≥ 2.
    max_step : float
        Largest depth interval in τ (dimensionless), > 0.
    azimuths : int
        Points of the trapezoid rule for the azimuthal modes, ≥ 8.
    tolerance : float
        Orders are added until the last is below this fraction of the sum.

    Returns
    -------
    PlaneParallelSolution
        The solved slab.

    Raises
    ------
    InputError
        If an argument is outside its range.
    RuntimeError
        If the orders do not converge within :data:`MAX_ORDERS`.
    """
    check_settings(mu_sun, streams, max_step, azimuths)
    return PlaneParallelSolution(slab, float(mu_sun), int(streams), float(max_step), int(azimuths), tolerance)


def check_settings(mu_sun: float, streams: int, max_step: float, azimuths: int) -> None:
    """Check a solve's settings (the scalar solver's and ``validate.plane_parallel_vector``'s).

    Parameters
    ----------
    mu_sun : float
        Cosine of the beam's zenith angle, in (0, 1].
    streams : int
        Gauss–Legendre nodes per hemisphere, ≥ 2.
    max_step : float
        Largest optical-depth step of the depth grid, > 0.
    azimuths : int
        Trapezoid points of the azimuthal modes, ≥ 8.

    Raises
    ------
    InputError
        If a setting is outside its range.
    """
    if not 0 < mu_sun <= 1:
        raise InputError("mu_sun", mu_sun, "must lie in (0, 1]")
    if streams < 2 or azimuths < 8:
        raise InputError("streams", (streams, azimuths), "need >= 2 streams and >= 8 azimuths")
    if not max_step > 0:
        raise InputError("max_step", max_step, "must be > 0")
