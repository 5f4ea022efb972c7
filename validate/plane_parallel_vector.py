"""An independent vector (polarised) plane-parallel solver: successive orders of scattering.

The polarised twin of ``skyref.validate.plane_parallel`` (same slab, same depth grid and formal
solution, whose helpers it imports), the yardstick of the polarised path tracer.

Problem. The scalar solver's slab (``Layer``, ``Slab``: homogeneous layers of optical depth τ,
single-scattering albedo ω and phase functions or mixtures, over a Lambertian ground of albedo a
that reflects unpolarised light), lit at the top by an unpolarised collimated beam of irradiance
E = 1 on a surface normal to it, travelling down with cos zenith μ0, solved for the Stokes vector
S = (I, Q, U, V) (sr⁻¹ per unit beam irradiance) of

    u dS/dτ = S − J,   J(τ, u, φ) = ω ∫ Z(u, u', φ − φ') S dΩ' + ω Z(u, −μ0, φ) (E, 0, 0, 0) e^{−τ/μ0}.

A layer's phase function contributes its phase matrix ``phase.matrix(NUMPY, cos Θ)``
(``skyref.atmosphere.phase.PhaseMatrix``: Rayleigh with depolarisation, Hansen & Travis 1974); a
plain callable Φ (no ``matrix``) scatters as Φ·identity, as ``PhaseFunction.matrix`` does for the
phase functions that define no polarisation. V is kept: it stays exactly 0 where P34 = 0 (Rayleigh,
Φ·identity) and the sources are unpolarised, and is solved for where P34 ≠ 0.

Frames. z is the zenith; a direction of travel with cosine u (> 0 up) and azimuth φ (counter-
clockwise seen from above, right-handed about z) is d = (sin θ cos φ, sin θ sin φ, u). Its Stokes
reference vector is e₁ = ∂d/∂θ = (u cos φ, u sin φ, −sin θ): in the meridian plane (vertical and d),
on its nadir side (e₁·z = −sin θ ≤ 0), with e₂ = d × e₁ = (−sin φ, cos φ, 0) horizontal: the
conventions of ``skyref.atmosphere.stokes`` with basis vector e₁ (so Q = I(e₁) − I(e₂) =
I_l − I_r, l in the meridian plane). At u = ±1 e₁ is this limit at the given φ. Azimuths are those
of the directions of travel relative to the beam's (the beam travels at φ = 0; equivalently the view's
azimuth minus the sun's). The corrected Coulson, Dave & Sekera (1960) tables of Natraj, Li & Yung
(2009), as sasktran2 quotes them, are π·(I, −Q, U) of this frame at their φ = Δφ (π: their incident
flux πF, F = 1): their Q is I_r − I_l, their U ours, i.e. their reference vector is e₂ and their second
e₁ (a frame right-handed about the line of sight −d); checked on the published values in
``tests/validate/test_plane_parallel_vector.py``. (Single scattering straight up, μ = 1, φ = 0, is
polarised across the principal plane, I_l < I_r, where the quoted Q is > 0.)

Method.
- Phase matrix in meridian frames (Chandrasekhar 1950 §17; Hovenier, van der Mee & Domke 2004 §2.3):
  Z(u, u', Δφ) = L(α2) F(Θ) L(α1), ``stokes.rotation_matrix`` L, α1 the rotation about d' from its
  meridian e₁ to the scattering plane's n × d' and α2 from n × d to d's meridian e₁, n = d' × d/|d' × d|
  (``meridian_matrix``: the closed forms of the dot products). Forward and back scattering take
  n = e₂ of d': any plane through both directions gives the same Z where P12 = P34 = 0 and P33 = ±P22
  there, as for physical matrices (Φ·identity has P33 = +P22 at back scattering, so there it depends on
  the plane, as ``stokes.scattering_frames``'s other choice does).
- Azimuth: I, Q = Σ_m S^m(τ, u) cos mΔφ, U, V = Σ_m S^m sin mΔφ (the slab is mirror-symmetric
  about the beam's vertical plane). With a_m, b_m the trapezoid-rule cosine and sine coefficients
  (1/N)Σ_k Z(Δφ_k) (cos, sin) mΔφ_k on ``azimuths`` points, the source of mode m is
  J^m = 2π ∫ K^m S^m du', K^m = [[a_m, −b_m], [b_m, a_m]] in blocks (I, Q | U, V); modes are
  kept while some |a_m|, |b_m| exceeds ``MODE_FLOOR`` of max|a_0| of P11 (Rayleigh: m ≤ 2, exact from
  8 azimuths; Φ·identity's Q, U block Φ·L(α1 + α2) turns sharply near Δφ = π between grazing
  directions, so it keeps nearly all ``azimuths // 2 + 1`` modes: slower, and I, decoupled by P12 = 0,
  is the scalar solver's whatever the modes).
- Directions, depth, orders, output: as the scalar solver: double Gauss–Legendre streams, the
  formal solution for sources linear in τ on intervals of at most ``max_step``, exact first order
  (closed form in τ at the nodes per mode and at any output direction with the exact Z), orders
  until one is below ``tolerance`` of the sum, the ground adding (a/π)·(downward flux) to I only.
  The depth grid's O(Δτ²) error grows as Δτ/μ along grazing views: on the published cases (μ down to
  0.02) the defaults are within 3e-4 of I, 20 streams with Δτ ≤ 0.000625 within 5e-6, 24 with
  Δτ ≤ 0.0003125 within 1.2e-6.

Tested in ``tests/validate/test_plane_parallel_vector.py``: the corrected Coulson tables (Natraj
et al. 2009), the scalar solver with polarisation switched off, U = V = 0 in the principal plane,
energy conservation, single scattering against ``stokes.scattered_stokes``.
"""

import numpy as np
from numpy.typing import ArrayLike
from scipy.special import exprel

from skyref.atmosphere.arrays import NUMPY
from skyref.atmosphere.phase import PhaseMatrix
from skyref.errors import InputError
from skyref.validate.plane_parallel import (MAX_ORDERS, MODE_FLOOR, Layer, Phase, PhaseMixture, Slab, attenuation,
                                            check_settings, grid, linear_weights, march, mode_products)

__all__ = ["Layer", "PhaseMixture", "Slab", "VectorSolution", "meridian_matrix", "observer_reference", "phase_matrix",
           "solve"]

#: Stokes components solved for: I, Q (cosine series in azimuth), U, V (sine series).
STOKES = 4
#: Below this |d' × d|² the directions are parallel and the scattering plane is taken as any plane through them.
PARALLEL = 1e-24
#: Output directions of the node kernel computed at a time (bounds its memory to ~16·rows·2n·azimuths floats).
ROW_BLOCK = 8


def observer_reference(light: ArrayLike, view_azimuth: ArrayLike) -> np.ndarray:
    """The solver's Stokes reference vector e₁ = ∂d/∂θ of light travelling along ``light``, in skyref's frame.

    In the observer frame (+Z zenith, the sun at azimuth 0, so the beam travels toward azimuth π),
    e₁ = (d_z d_x/s, d_z d_y/s, −s), s = |(d_x, d_y)|: in the meridian plane, on the nadir side. For
    vertical light it is the limit at the view's azimuth a (the light's travel azimuth a + π),
    (−d_z cos a, −d_z sin a, 0), as the solver and the Coulson tables take it. Away from the vertical
    it is −``atmosphere.stokes.meridian_basis``, which gives the same Q and U.

    Parameters
    ----------
    light : array_like
        Unit directions of travel (observer frame), shape (N, 3).
    view_azimuth : array_like
        The views' azimuths (rad) from the sun's, shape (N,).

    Returns
    -------
    numpy.ndarray
        Unit reference vectors ⟂ ``light``, shape (N, 3).
    """
    d = np.asarray(light, dtype=float)
    a = np.asarray(view_azimuth, dtype=float)
    s = np.hypot(d[:, 0], d[:, 1])
    safe = np.where(s > 0, s, 1.0)
    tilted = np.stack([d[:, 2] * d[:, 0] / safe, d[:, 2] * d[:, 1] / safe, -s], axis=-1)
    vertical = np.stack([-d[:, 2] * np.cos(a), -d[:, 2] * np.sin(a), np.zeros_like(a)], axis=-1)
    return np.where((s > 0)[:, None], tilted, vertical)


def phase_matrix(phase: Phase, cosine: np.ndarray) -> PhaseMatrix:
    """The phase matrix's elements of ``phase`` at the scattering cosines ``cosine``.

    Parameters
    ----------
    phase : Phase
        A ``PhaseFunction`` (its ``matrix``) or any callable Φ(cos Θ) (sr⁻¹), which scatters as Φ·identity.
    cosine : numpy.ndarray
        cos Θ, in [−1, 1].

    Returns
    -------
    PhaseMatrix
        P11, P12, P22, P33, P34, P44 (sr⁻¹), numpy arrays of ``cosine``'s shape.
    """
    if hasattr(phase, "matrix"):
        elements = phase.matrix(NUMPY, cosine)
    else:
        phi = np.asarray(phase(cosine), dtype=float)
        elements = (phi, 0 * phi, phi, phi, 0 * phi, phi)
    return PhaseMatrix(*(np.broadcast_to(np.asarray(x, dtype=float), cosine.shape) for x in elements))


def _rotations(c: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(cos 2α, sin 2α) of the angle α with (cos α, sin α) ∝ (c, s)."""
    norm = c * c + s * s
    return (c * c - s * s) / norm, 2 * c * s / norm


def meridian_matrix(phase: Phase, u_out: ArrayLike, u_in: ArrayLike, azimuth: ArrayLike) -> np.ndarray:
    """Phase matrix Z(u_out, u_in, Δφ) from and to Stokes vectors referred to meridian planes.

    Z = L(α2) F(Θ) L(α1) (module docstring), the incident direction at azimuth 0 and the scattered one at
    ``azimuth``. With s = √(1 − u²) and N = d_in × d_out: cos Θ = s_in s_out cos Δφ + u_in u_out,
    (N·e₂_in, −N·e₁_in) = (u_in s_out cos Δφ − s_in u_out, s_out sin Δφ) ∝ (cos α1, sin α1) and
    (N·e₂_out, N·e₁_out) = (u_in s_out − s_in u_out cos Δφ, −s_in sin Δφ) ∝ (cos α2, sin α2); where
    |N|² < ``PARALLEL`` n = e₂_in: (1, 0) and (cos Δφ, u_out sin Δφ).

    Parameters
    ----------
    phase : Phase
        A ``PhaseFunction`` or a callable Φ (Φ·identity, ``phase_matrix``).
    u_out, u_in : array_like
        Cosines of the scattered and the incident direction of travel from the zenith, in [−1, 1].
    azimuth : array_like
        Δφ (rad): the scattered direction's azimuth minus the incident one's; broadcast with the cosines.

    Returns
    -------
    numpy.ndarray
        Z (sr⁻¹), shape (4, 4) + the broadcast shape; Z[i, j] takes component j in to component i out.
    """
    u_out, u_in, delta = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (u_out, u_in, azimuth)))
    s_out, s_in = np.sqrt((1 - u_out) * (1 + u_out)), np.sqrt((1 - u_in) * (1 + u_in))
    cos_d, sin_d = np.cos(delta), np.sin(delta)
    cosine = np.clip(s_in * s_out * cos_d + u_in * u_out, -1.0, 1.0)
    c1, s1 = u_in * s_out * cos_d - s_in * u_out, s_out * sin_d
    c2, s2 = u_in * s_out - s_in * u_out * cos_d, -s_in * sin_d
    parallel = c1 * c1 + s1 * s1 < PARALLEL
    c1, s1 = np.where(parallel, 1.0, c1), np.where(parallel, 0.0, s1)
    c2, s2 = np.where(parallel, cos_d, c2), np.where(parallel, u_out * sin_d, s2)
    (c1, s1), (c2, s2) = _rotations(c1, s1), _rotations(c2, s2)
    p11, p12, p22, p33, p34, p44 = phase_matrix(phase, cosine)
    zero = np.zeros_like(cosine)
    rows = [[p11, p12 * c1, p12 * s1, zero],
            [c2 * p12, c2 * p22 * c1 - s2 * p33 * s1, c2 * p22 * s1 + s2 * p33 * c1, s2 * p34],
            [-s2 * p12, -s2 * p22 * c1 - c2 * p33 * s1, -s2 * p22 * s1 + c2 * p33 * c1, c2 * p34],
            [zero, p34 * s1, -p34 * c1, p44]]
    return np.array(rows)


def _matrix_modes(phase: Phase, u_out: np.ndarray, u_in: np.ndarray, azimuths: int) -> np.ndarray:
    """Trapezoid-rule Fourier coefficients of Z in Δφ: a_m + i b_m, shape (modes, 4, 4, len(u_out), len(u_in)).

    a_m = (1/N)Σ_k Z(Δφ_k) cos mΔφ_k, b_m = (1/N)Σ_k Z(Δφ_k) sin mΔφ_k; ``ROW_BLOCK`` output directions at a
    time, each block's modes cut where they fall below ``MODE_FLOOR`` of its own largest a_0 of P11 (a
    cut at least as late as the global one of ``_mode_count``), then padded to the longest.
    """
    delta = 2 * np.pi * np.arange(azimuths) / azimuths
    blocks = []
    for start in range(0, len(u_out), ROW_BLOCK):
        rows = u_out[start:start + ROW_BLOCK]
        z = meridian_matrix(phase, rows[:, None, None], u_in[None, :, None], delta)
        spectrum = np.moveaxis(np.conj(np.fft.rfft(z, axis=-1)) / azimuths, -1, 0)
        peak = np.abs(spectrum.real).max(axis=(1, 2, 3, 4)) + np.abs(spectrum.imag).max(axis=(1, 2, 3, 4))
        reference = np.abs(spectrum[0, 0, 0].real).max()
        blocks.append(spectrum[:int(np.nonzero(peak > MODE_FLOOR * reference)[0].max()) + 1])
    modes = max(len(b) for b in blocks)
    padded = [np.concatenate([b, np.zeros((modes - len(b),) + b.shape[1:], dtype=b.dtype)]) for b in blocks]
    return np.concatenate(padded, axis=3)


def _mode_count(spectra: list[np.ndarray]) -> int:
    """The number of azimuthal modes with some |a_m| or |b_m| above MODE_FLOOR of max|a_0| of P11."""
    count = max(len(s) for s in spectra)
    peak = np.zeros(count)
    for s in spectra:
        peak[:len(s)] = np.maximum(peak[:len(s)], (np.abs(s.real) + np.abs(s.imag)).max(axis=(1, 2, 3, 4)))
    reference = max(np.abs(s[0, 0, 0].real).max() for s in spectra)
    return int(np.nonzero(peak > MODE_FLOOR * reference)[0].max()) + 1


#: Signs of the coefficients in K^m: +a where the components' series match, −b (I, Q ← U, V), +b (U, V ← I, Q).
_SAME = np.array([[1, 1, 0, 0], [1, 1, 0, 0], [0, 0, 1, 1], [0, 0, 1, 1]], dtype=bool)
_CROSS = np.array([[0, 0, -1, -1], [0, 0, -1, -1], [1, 1, 0, 0], [1, 1, 0, 0]], dtype=float)


def _kernel(spectrum: np.ndarray, modes: int) -> np.ndarray:
    """K^m = [[a, −b], [b, a]] per mode, rows (direction, component), shape (modes, 4·n_out, 4·n_in)."""
    s = spectrum[:modes]
    if len(s) < modes:
        s = np.concatenate([s, np.zeros((modes - len(s),) + s.shape[1:], dtype=s.dtype)])
    k = np.where(_SAME[:, :, None, None], s.real, _CROSS[:, :, None, None] * s.imag)
    m, _, _, n_out, n_in = k.shape
    return np.ascontiguousarray(np.transpose(k, (0, 3, 1, 4, 2)).reshape(m, n_out * STOKES, n_in * STOKES))


def _beam_modes(spectrum: np.ndarray, modes: int) -> np.ndarray:
    """Series coefficients of Z(u, −μ0, Δφ)(1, 0, 0, 0): (2 − δ_m0) a_m for I, Q and 2 b_m for U, V.

    Shape (modes, 4·n_out), rows (direction, component).
    """
    column = np.zeros((modes,) + spectrum.shape[1:2] + spectrum.shape[3:4])
    count = min(modes, len(spectrum))
    column[:count, :2] = spectrum[:count, :2, 0, :, 0].real
    column[:count, 2:] = spectrum[:count, 2:, 0, :, 0].imag
    column[1:] *= 2
    return np.transpose(column, (0, 2, 1)).reshape(modes, -1)


class VectorSolution:
    """The solved slab for one sun: Stokes vectors leaving the top or reaching the ground, and fluxes.

    Build it with ``solve``.
    """

    def __init__(self, slab: Slab, mu_sun: float, streams: int, max_step: float, azimuths: int,
                 tolerance: float):
        self.slab, self.mu_sun, self.azimuths = slab, mu_sun, azimuths
        x, w = np.polynomial.legendre.leggauss(streams)
        self.mu, self.weights = 0.5 * (x + 1), 0.5 * w        # Gauss on (0, 1), Σ w = 1
        self.u = np.concatenate([self.mu, -self.mu])           # up, then down
        self.grid = grid(slab, max_step)
        self.phases, strength = slab.scatterers()
        self.strength = strength[:, self.grid.layer]           # s_c per interval
        spectra = [_matrix_modes(phase, self.u, self.u, azimuths) for phase in self.phases]
        beams = [_matrix_modes(phase, self.u, np.array([-mu_sun]), azimuths) for phase in self.phases]
        self.modes = _mode_count(spectra + beams)
        self.kernels = [_kernel(s, self.modes) for s in spectra]
        self.field = self._orders([_beam_modes(b, self.modes) for b in beams], tolerance)

    # -- transport along a set of directions ------------------------------------------------
    def _first_order(self, mu: np.ndarray, values: list[np.ndarray], upward: bool) -> np.ndarray:
        """Singly scattered light (and the reflected beam) at every level along ±mu, rows (direction, component).

        ``values[c]`` is constituent c's Z(u, −μ0)(1, 0, 0, 0) or its series coefficients, shape (lead, 4·n);
        returns shape (lead, 4·n, K + 1). The source Σ_c s_c values_c e^{−τ/μ0} is integrated over each
        interval in closed form, as the scalar solver does, and the upward light starts at the ground as
        the beam reflected there, (a/π)μ0 e^{−τ*/μ0} in I of the first lead entry.
        """
        g, mu0, slab = self.grid, self.mu_sun, self.slab
        rows = np.repeat(mu, STOKES)[:, None]
        strength = sum(v[..., None] * s for v, s in zip(values, self.strength))
        if upward:
            source = strength * np.exp(-g.tau[:-1] / mu0) * (g.step / rows) * exprel(-g.step * (1 / rows + 1 / mu0))
        else:
            source = strength * np.exp(-g.tau[1:] / mu0) * (g.step / rows) * exprel(-g.step * (1 / rows - 1 / mu0))
        start = np.zeros(source.shape[:-1])
        if upward:
            start[0, 0::STOKES] = slab.ground_albedo / np.pi * mu0 * np.exp(-slab.optical_depth / mu0)
        return march(attenuation(g.step, rows[:, 0]), source, start, upward)

    def _next_order(self, kernels: list[np.ndarray], field: np.ndarray, mu: np.ndarray, upward: bool) -> np.ndarray:
        """The order whose source is the node ``field`` (modes, 4·2n, K + 1), along ±mu: (modes, 4·len(mu), K + 1).

        J^m = 2π Σ_c s_c Σ_j w_j K_c^m S^m(u_j) with each interval's own layer's s_c (``kernels[c]``, rows
        along ±mu); the upward light starts at the ground with 2a Σ_j w_j μ_j I↓^0(τ*, μ_j) in I.
        """
        weights = 2 * np.pi * np.repeat(np.concatenate([self.weights, self.weights]), STOKES)
        top = np.zeros((self.modes, kernels[0].shape[1], len(self.grid.step)))
        bottom = np.zeros_like(top)
        for kernel, strength in zip(kernels, self.strength):
            levels = mode_products(kernel * weights, field)
            top += strength * levels[..., :-1]
            bottom += strength * levels[..., 1:]
        near, far = linear_weights(self.grid.step, np.repeat(mu, STOKES))
        start = np.zeros(top.shape[:-1])
        sources = top * near + bottom * far if upward else bottom * near + top * far
        if upward:
            n = len(self.mu)
            downward = field[0, STOKES * n::STOKES, -1]
            start[0, 0::STOKES] = 2 * self.slab.ground_albedo * float(np.sum(self.weights * self.mu * downward))
        return march(attenuation(self.grid.step, np.repeat(mu, STOKES)), sources, start, upward)

    def _orders(self, beams: list[np.ndarray], tolerance: float) -> np.ndarray:
        """Σ_n S_n^m at the nodes and levels, shape (modes, 4·2·streams, K + 1)."""
        rows = STOKES * len(self.mu)
        order = np.concatenate([self._first_order(self.mu, [b[:, :rows] for b in beams], True),
                                self._first_order(self.mu, [b[:, rows:] for b in beams], False)], axis=1)
        total = order.copy()
        up = [k[:, :rows] for k in self.kernels]
        down = [k[:, rows:] for k in self.kernels]
        for _ in range(MAX_ORDERS):
            order = np.concatenate([self._next_order(up, order, self.mu, True),
                                    self._next_order(down, order, self.mu, False)], axis=1)
            total += order
            if np.abs(order).max() <= tolerance * np.abs(total).max():
                return total
        raise RuntimeError(f"successive orders did not converge in {MAX_ORDERS} orders")

    # -- output ----------------------------------------------------------------------------
    def _stokes(self, mu_view: ArrayLike, azimuth: ArrayLike, upward: bool) -> np.ndarray:
        """Stokes vectors leaving the top (``upward``) or reaching the ground along ``mu_view``, ``azimuth``."""
        mu_view, azimuth = np.broadcast_arrays(np.asarray(mu_view, dtype=float), np.asarray(azimuth, dtype=float))
        if np.any(~(mu_view > 0) | (mu_view > 1)):
            raise InputError("mu_view", mu_view.tolist(), "must lie in (0, 1]")
        mu, phi = mu_view.ravel(), azimuth.ravel()
        u = mu if upward else -mu
        single = [meridian_matrix(phase, u, -self.mu_sun, phi)[:, 0].T.reshape(1, -1) for phase in self.phases]
        first = self._first_order(mu, single, upward)[0]
        kernels = [_kernel(_matrix_modes(phase, u, self.u, self.azimuths), self.modes) for phase in self.phases]
        rest = self._next_order(kernels, self.field, mu, upward)
        level = 0 if upward else -1
        m = np.arange(self.modes)[:, None, None] * phi[None, :, None]
        harmonics = np.concatenate([np.cos(m), np.cos(m), np.sin(m), np.sin(m)], axis=-1)
        rest = np.sum(harmonics * rest[..., level].reshape(self.modes, len(mu), STOKES), axis=0)
        return (first[:, level].reshape(len(mu), STOKES) + rest).reshape(mu_view.shape + (STOKES,))

    def reflected_stokes(self, mu_view: ArrayLike, azimuth: ArrayLike) -> np.ndarray:
        """Stokes vector leaving the top of the slab toward an observer above it who looks down.

        The light travels up at arccos(``mu_view``) from the zenith (the observer looks down at that angle
        from the nadir), at the azimuth of travel minus the beam's ``azimuth`` (= the view's azimuth minus
        the sun's), referred to its meridian plane (module docstring).

        Parameters
        ----------
        mu_view : array_like
            Cosine of the view's angle from the nadir, in (0, 1].
        azimuth : array_like
            The view's azimuth minus the sun's (rad), counterclockwise seen from above, broadcast with ``mu_view``.

        Returns
        -------
        numpy.ndarray
            (I, Q, U, V) (sr⁻¹ per unit beam irradiance), shape (broadcast shape, 4).

        Raises
        ------
        InputError
            If a ``mu_view`` lies outside (0, 1].
        """
        return self._stokes(mu_view, azimuth, True)

    def sky_stokes(self, mu_view: ArrayLike, azimuth: ArrayLike) -> np.ndarray:
        """Stokes vector of the diffuse light reaching the ground from a view up.

        The light travels down at arccos(``mu_view``) from the nadir (the view is at that angle from the
        zenith), at the azimuth of travel minus the beam's ``azimuth`` (= the view's azimuth minus the
        sun's), referred to its meridian plane (module docstring).

        Parameters
        ----------
        mu_view : array_like
            Cosine of the view's angle from the zenith, in (0, 1].
        azimuth : array_like
            The view's azimuth minus the sun's (rad), counterclockwise seen from above, broadcast with ``mu_view``.

        Returns
        -------
        numpy.ndarray
            (I, Q, U, V) (sr⁻¹ per unit beam irradiance), shape (broadcast shape, 4).

        Raises
        ------
        InputError
            If a ``mu_view`` lies outside (0, 1].
        """
        return self._stokes(mu_view, azimuth, False)

    def reflected_flux(self) -> float:
        """Upward flux at the top over the beam's μ0·E (the slab's plane albedo, dimensionless)."""
        n = len(self.mu)
        return 2 * np.pi * float(np.sum(self.weights * self.mu * self.field[0, 0:STOKES * n:STOKES, 0])) / self.mu_sun

    def transmitted_flux(self) -> float:
        """Diffuse downward flux at the ground over μ0·E (dimensionless; the direct beam adds e^{−τ*/μ0})."""
        n = len(self.mu)
        return 2 * np.pi * float(np.sum(self.weights * self.mu * self.field[0, STOKES * n::STOKES, -1])) / self.mu_sun


def solve(slab: Slab, mu_sun: float, streams: int = 32, max_step: float = 0.005, azimuths: int = 512,
          tolerance: float = 1e-9) -> VectorSolution:
    """Solve ``slab`` for the Stokes vector, lit by an unpolarised beam of unit irradiance at cos zenith ``mu_sun``.

    See the module docstring for the problem, the frames and the method.

    Parameters
    ----------
    slab : Slab
        The slab (``skyref.validate.plane_parallel.Slab``); its phase functions' ``matrix`` is used.
    mu_sun : float
        Cosine of the sun's zenith angle, in (0, 1].
    streams : int
        Gauss nodes per hemisphere, ≥ 2.
    max_step : float
        Largest depth interval in τ (dimensionless), > 0.
    azimuths : int
        Points of the trapezoid rule for the azimuthal modes, ≥ 8 (Rayleigh needs m ≤ 2: 8 is exact;
        a forward-peaked phase function needs more than twice its modes).
    tolerance : float
        Orders are added until the last is below this fraction of the sum.

    Returns
    -------
    VectorSolution
        The solved slab.

    Raises
    ------
    InputError
        If an argument is outside its range.
    RuntimeError
        If the orders do not converge within :data:`MAX_ORDERS`.
    """
    check_settings(mu_sun, streams, max_step, azimuths)
    return VectorSolution(slab, float(mu_sun), int(streams), float(max_step), int(azimuths), tolerance)
