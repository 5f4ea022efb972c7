"""The Dr.Jit Mueller kernels of ``plugins.polarisation`` against the numpy conventions of ``atmosphere.stokes``.

Each test evaluates its Dr.Jit outputs at once (one kernel) on a few lanes of random geometry with the
special cases added: forward and back scattering, directions straight up and down.
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

from skyref.atmosphere.phase import HenyeyGreenstein, PhaseMatrix, RayleighPhase, TabulatedPhase
from skyref.atmosphere.stokes import (basis_angle, meridian_basis, perpendicular, rotation_matrix,
                                      scattered_stokes, scattering_frames)
from skyref.plugins import polarisation as pol
from skyref.plugins import variant_of

#: The mixture of the tests: Rayleigh with Earth's depolarisation and a forward Henyey–Greenstein lobe.
PHASES = (RayleighPhase(depolarisation=0.03), HenyeyGreenstein(0.7))
#: A made-up sphere's table with every element of the phase matrix (P34 ≠ 0 too).
TABLE = TabulatedPhase(angles=(0.0, 30.0, 60.0, 90.0, 120.0, 150.0, 180.0),
                       values=(40.0, 6.0, 2.0, 1.0, 0.8, 1.0, 1.5),
                       p12=(0.0, -0.2, -0.5, -0.6, -0.4, -0.1, 0.0),
                       p33=(1.0, 0.9, 0.6, 0.3, -0.2, -0.7, -1.0),
                       p34=(0.0, 0.3, 0.5, 0.5, 0.5, 0.3, 0.0))
#: Tolerances of float32 results of order one (a few ulp through products and sums of four).
ATOL = 2e-6
RTOL = 2e-5
Z = np.array([0.0, 0.0, 1.0])


def set_mode(mode: str) -> None:
    """Mitsuba's llvm variant of ``mode``: the kernels need no registered plugin (``use_mode`` imports them all)."""
    mi.set_variant(variant_of(mode))


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def random_directions(rng, n: int) -> np.ndarray:
    return unit(rng.normal(size=(n, 3)))


def perpendicular_to(rng, d: np.ndarray) -> np.ndarray:
    """Random unit vectors ⟂ each row of d."""
    return unit(np.cross(d, rng.normal(size=d.shape)))


def vector3d(a: np.ndarray) -> mi.Vector3d:
    return mi.Vector3d(*(mi.Float64(np.ascontiguousarray(a[:, k])) for k in range(3)))


def spectrum(a: np.ndarray) -> mi.UnpolarizedSpectrum:
    """Spectrum of an (N, channels) array."""
    return mi.UnpolarizedSpectrum(*(mi.Float(np.ascontiguousarray(a[:, k], dtype=np.float32))
                                    for k in range(a.shape[1])))


def matrix_of(a: np.ndarray) -> tuple:
    """Mueller tuple of an (N, channels, 4, 4) array."""
    return tuple(spectrum(a[:, :, i, j]) for i in range(4) for j in range(4))


def array_of(entries) -> np.ndarray:
    """(N, channels, k) array of a tuple of k spectra (16 for (N, channels, 4, 4): reshape)."""
    return np.stack([np.asarray(e, dtype=float).T for e in entries], axis=-1)


def as_matrix(entries) -> np.ndarray:
    a = array_of(entries)
    return a.reshape(a.shape[:-1] + (4, 4))


def vectors(v) -> np.ndarray:
    return np.asarray(v, dtype=float).T


class Mixture:
    """Numpy phase function of one channel's mixture Σ w_c F_c / Σ w_c Φ_c (for ``scattered_stokes``)."""

    def __init__(self, phases, weights: list[np.ndarray]):
        self.phases, self.weights = phases, weights

    def matrix(self, xp, mu):
        sums = [sum(w * np.asarray(phase.matrix(xp, mu)[k]) for w, phase in zip(self.weights, self.phases))
                for k in range(6)]
        return PhaseMatrix(*(s / sums[0] for s in sums))


def numpy_scattered(weights: list[np.ndarray], d_in, e_in, d_out, e_out, stokes, phases=PHASES) -> np.ndarray:
    """(N, channels, 4): ``scattered_stokes`` of each channel's normalised mixture.

    ``weights``: (N, channels) per phase; ``stokes``: (N, 4) or (N, channels, 4)."""
    stokes = np.asarray(stokes, dtype=float)
    channels = weights[0].shape[1]
    return np.stack([scattered_stokes(Mixture(phases, [w[:, k] for w in weights]), d_in, e_in, d_out, e_out,
                                      stokes if stokes.ndim == 2 else stokes[:, k]) for k in range(channels)],
                    axis=1)


def special_directions(rng, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(d_in, d_out), n random pairs then forward, back, and ±z cases."""
    d_in, d_out = random_directions(rng, n), random_directions(rng, n)
    r = random_directions(rng, 4)
    extra_in = [r[0], r[1], Z, Z, -Z, -Z, Z, r[2], unit(np.array([1.0, 0.0, 1e-9]))]
    extra_out = [r[0], -r[1], r[3], -Z, r[2], -Z, Z, Z, unit(np.array([1.0, 0.0, 1e-9]))]
    return np.concatenate([d_in, extra_in]), np.concatenate([d_out, extra_out])


def weights_of(rng, n: int, count: int = 2) -> list[np.ndarray]:
    """Channel-dependent weights of ``count`` phases, (N, channels) each: only the second phase (the
    Henyey–Greenstein lobe) in the first lane, only the first (Rayleigh) in the second."""
    channels = dr.size_v(mi.UnpolarizedSpectrum)
    weights = [rng.uniform(0.0, 1.0, size=(n, channels)) for _ in range(count)]
    for i, w in enumerate(weights):
        w[0] *= i == 1
        w[1] *= i == 0
    return weights


def test_mueller_algebra_and_loop_state():
    set_mode("rgb")
    rng = np.random.default_rng(1)
    n, channels = 5, 3
    a, b = rng.normal(size=(2, n, channels, 4, 4))
    v = rng.normal(size=(n, channels, 4))
    steps = np.array([0, 1, 2, 3, 3])
    ma, mb = matrix_of(a), matrix_of(b)
    vs = tuple(spectrum(v[:, :, i]) for i in range(4))

    def body(i, p, ground):
        """p ← p·a, and p·depolariser instead at the second step."""
        p = dr.select(i == 1, pol.product(p, pol.depolariser(n)), pol.product(p, ma))
        return i + 1, p, ground

    count = mi.UInt32(steps)
    _, power, _ = dr.while_loop((mi.UInt32(0), pol.identity(n), mi.Bool(False)),
                                lambda i, p, ground: i < count, body)
    outputs = (pol.product(ma, mb), pol.apply(ma, vs), pol.first_column(ma), pol.product(pol.identity(n), ma),
               pol.product(pol.depolariser(n), ma), power)
    dr.eval(outputs)
    ab, av, first, ia, da, power = outputs
    np.testing.assert_allclose(as_matrix(ab), a @ b, rtol=RTOL, atol=1e-5)
    np.testing.assert_allclose(array_of(av), np.einsum("ncij,ncj->nci", a, v), rtol=RTOL, atol=1e-5)
    np.testing.assert_allclose(array_of(first), a[..., 0], rtol=1e-6)
    np.testing.assert_allclose(as_matrix(ia), a, rtol=1e-6)
    depolarised = np.zeros_like(a)
    depolarised[..., 0, :] = a[..., 0, :]
    np.testing.assert_allclose(as_matrix(da), depolarised, rtol=1e-6)
    expected = []
    for lane, k in enumerate(steps):
        p = np.broadcast_to(np.eye(4), (channels, 4, 4))
        for i in range(k):
            p = p @ (np.diag([1.0, 0.0, 0.0, 0.0]) if i == 1 else a[lane])
        expected.append(p)
    np.testing.assert_allclose(as_matrix(power), np.array(expected), rtol=RTOL, atol=1e-5)


def test_frames_match_numpy():
    set_mode("rgb")
    rng = np.random.default_rng(2)
    d_in, d_out = special_directions(rng, 8)
    all_d = np.concatenate([d_in, d_out, [Z, -Z, unit(np.array([1e-7, 0.0, 1.0])), unit(np.array([0, 1e-7, -1.0]))]])
    e_from = perpendicular_to(rng, all_d)
    e_to = perpendicular_to(rng, all_d)
    e_to[:3] = e_from[:3]  # α = 0
    e_to[3:6] = -e_from[3:6]  # α = π: L = identity too
    e_to[6] = np.cross(all_d[6], e_from[6])  # α = π/2
    d64 = vector3d(all_d)
    outputs = (pol.perpendicular(d64), pol.meridian_vector(d64), pol.frame_rotation(d64, vector3d(e_from),
                                                                                     vector3d(e_to)),
               mi.coordinate_system(mi.Vector3f(d64))[0], pol.perpendicular(mi.Vector3f(d64)))
    dr.eval(outputs)
    perp, meridian, rotation, mitsuba_perp, perp32 = outputs
    np.testing.assert_allclose(vectors(perp), perpendicular(all_d), atol=1e-15)
    np.testing.assert_allclose(vectors(perp32), perpendicular(all_d), atol=1e-6)
    np.testing.assert_allclose(vectors(mitsuba_perp), perpendicular(all_d), atol=1e-6)
    np.testing.assert_allclose(vectors(meridian), meridian_basis(all_d), atol=1e-15)
    expected = rotation_matrix(basis_angle(all_d, e_from, e_to))
    np.testing.assert_allclose(as_matrix(rotation), np.broadcast_to(expected[:, None], (len(all_d), 3, 4, 4)),
                               atol=1e-6)


def test_scattering_plane_vectors_match_numpy():
    set_mode("rgb")
    d_in, d_out = special_directions(np.random.default_rng(5), 8)
    e_in, e_out = pol.scattering_plane_vectors(vector3d(d_in), vector3d(d_out))
    dr.eval(e_in, e_out)
    np_in, np_out = scattering_frames(d_in, d_out)
    np.testing.assert_allclose(vectors(e_in), np_in, atol=1e-14)
    np.testing.assert_allclose(vectors(e_out), np_out, atol=1e-14)


@pytest.mark.parametrize("mode, phases", [("rgb", PHASES), ("spectral", PHASES), ("rgb", PHASES + (TABLE,))],
                         ids=["rgb", "spectral", "rgb-table"])
def test_vertex_matrix_of_a_mixture(mode, phases):
    set_mode(mode)
    rng = np.random.default_rng(3)
    d_in, d_out = special_directions(rng, 8)
    n = len(d_in)
    basis_in, target = perpendicular_to(rng, d_in), perpendicular_to(rng, d_out)
    weights = weights_of(rng, n, len(phases))
    w = [spectrum(x) for x in weights]
    din64, dout64 = vector3d(d_in), vector3d(d_out)
    m, e_in = pol.vertex_matrix(din64, dout64, vector3d(target), phases, w)
    # M̂ takes light referred to e_in: refer basis_in's to it first, as scattered_stokes does.
    chain = pol.product(m, pol.frame_rotation(din64, vector3d(basis_in), e_in))
    column = pol.unpolarised_column(din64, dout64, vector3d(target), phases, w)
    nothing = pol.normalised_phase_matrix(phases, [0 * x for x in w], mi.Float(np.linspace(-1, 1, n)))
    outputs = (m, e_in, chain, column, nothing)
    dr.eval(outputs)
    m, e_in, chain, column, nothing = outputs
    np.testing.assert_allclose(vectors(e_in), scattering_frames(d_in, d_out)[0], atol=1e-14)
    expected = np.stack([numpy_scattered(weights, d_in, basis_in, d_out, target, np.eye(4)[j][None].repeat(n, 0),
                                         phases) for j in range(4)], axis=-1)
    np.testing.assert_allclose(as_matrix(chain), expected, rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(array_of(column), expected[..., 0], rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(array_of(column), as_matrix(m)[..., 0], rtol=1e-6, atol=1e-7)
    assert np.all(as_matrix(m)[..., 0, 0] == 1.0)
    assert np.all(as_matrix(nothing) == 0.0)
    # Rayleigh alone polarises, Henyey–Greenstein alone only turns the frame.
    hg = expected[0]
    assert np.allclose(hg[:, 0, 1:], 0.0, atol=1e-12) and np.allclose(np.abs(np.linalg.det(hg)), 1.0)
    assert np.hypot(expected[1, :, 1, 0], expected[1, :, 2, 0]).max() > 0.01


@pytest.mark.parametrize("mode", ["rgb", "spectral"])
def test_two_vertices_chain_like_numpy(mode):
    set_mode(mode)
    rng = np.random.default_rng(4)
    n = 8
    sun, d_mid, view = random_directions(rng, n), random_directions(rng, n), random_directions(rng, n)
    view[0], view[1] = Z, -Z  # looking straight up and down
    d_mid[2] = -sun[2]  # forward at the sun's vertex
    d_mid[3] = sun[3]  # back there
    d_mid[4] = -view[4]  # forward toward the camera
    d_sun, d_cam = -sun, -view  # directions of travel of the light
    weights_far, weights_near = weights_of(rng, n), weights_of(rng, n)
    far, near = [spectrum(x) for x in weights_far], [spectrum(x) for x in weights_near]
    dsun64, dmid64, dcam64 = vector3d(d_sun), vector3d(d_mid), vector3d(d_cam)
    camera = pol.meridian_vector(dcam64)
    # From the camera: the vertex near it, whose incident light's reference is the next segment's.
    m_near, e_mid = pol.vertex_matrix(dmid64, dcam64, camera, PHASES, near)
    m_far, _ = pol.vertex_matrix(dsun64, dmid64, e_mid, PHASES, far)
    path = pol.product(pol.product(pol.identity(n), m_near), m_far)
    nee = pol.apply(m_near, pol.unpolarised_column(dsun64, dmid64, e_mid, PHASES, far))
    outputs = (pol.first_column(path), nee)
    dr.eval(outputs)
    via_product, via_nee = outputs
    once = numpy_scattered(weights_far, d_sun, perpendicular(d_sun), d_mid, meridian_basis(d_mid),
                           np.array([[1.0, 0.0, 0.0, 0.0]]).repeat(n, 0))
    twice = numpy_scattered(weights_near, d_mid, meridian_basis(d_mid), d_cam, meridian_basis(d_cam), once)
    np.testing.assert_allclose(array_of(via_product), twice, rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(array_of(via_nee), twice, rtol=RTOL, atol=ATOL)
    assert np.hypot(twice[..., 1], twice[..., 2]).max() > 0.05
