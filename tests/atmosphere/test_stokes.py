"""Stokes frames and phase matrices against closed forms, Mitsuba's conventions and physical identities."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from skyref.atmosphere.arrays import NUMPY, drjit_namespace
from skyref.atmosphere.phase import (CornetteShanks, HenyeyGreenstein, IsotropicPhase, RayleighPhase,
                                     TabulatedPhase)
from skyref.atmosphere.stokes import (angle_of_linear_polarisation, basis_angle, degree_of_linear_polarisation,
                                      linear_stokes, meridian_basis, mueller_matrix, perpendicular, rotation_matrix,
                                      scattered_stokes, scattering_frames)
from skyref.errors import InputError

RNG = np.random.default_rng(17)
UNPOLARISED = np.array([1.0, 0.0, 0.0, 0.0])
DEPOLARISATIONS = [0.0, 0.0279, 0.1, 0.3]
UNPOLARISING = [HenyeyGreenstein(0.76), CornetteShanks(0.7), IsotropicPhase(),
                TabulatedPhase((0.0, 90.0, 180.0), (3.0, 1.0, 2.0))]


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def random_directions(n: int) -> np.ndarray:
    return unit(RNG.normal(size=(n, 3)))


@pytest.mark.parametrize("rho", DEPOLARISATIONS)
def test_rayleigh_p11_is_the_phase_function_and_integrates_to_one(rho):
    phase = RayleighPhase(rho)
    mu = np.linspace(-1, 1, 41)
    np.testing.assert_allclose(phase.matrix(NUMPY, mu).p11, phase(mu), rtol=1e-14)
    total = 2 * np.pi * quad(lambda m: float(phase.matrix(NUMPY, np.array(m)).p11), -1, 1)[0]
    assert total == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("rho", DEPOLARISATIONS)
def test_rayleigh_polarises_light_scattered_at_90_degrees_to_the_limit_of_its_depolarisation(rho):
    """Single scattering of unpolarised light at 90°: degree (1 − ρ)/(1 + ρ), the most at any angle."""
    m = RayleighPhase(rho).matrix(NUMPY, np.linspace(-1, 1, 2001))
    degree = -m.p12 / m.p11
    assert degree[1000] == pytest.approx((1 - rho) / (1 + rho), rel=1e-12)
    assert degree.max() == pytest.approx(degree[1000], rel=1e-12) and np.all(degree >= -1e-15)


def test_rayleigh_without_depolarisation_is_the_dipole_of_two_amplitudes():
    """ρ = 0: the Mueller matrix of the amplitudes S∥ = cos θ, S⊥ = 1 (Bohren & Huffman 1983, §5.1:
    S11 = (|S∥|² + |S⊥|²)/2, S12 = (|S∥|² − |S⊥|²)/2, S33 = S44 = Re(S∥ S⊥*)), scaled to ∫P11 dω = 1."""
    mu = np.linspace(-1, 1, 11)
    s_par, s_perp = mu, np.ones_like(mu)
    scale = 3 / (8 * np.pi)                        # 2π ∫ (μ² + 1)/2 dμ = 8π/3
    m = RayleighPhase(0.0).matrix(NUMPY, mu)
    expected = scale * np.array([(s_par ** 2 + s_perp ** 2) / 2, (s_par ** 2 - s_perp ** 2) / 2,
                                 (s_par ** 2 + s_perp ** 2) / 2, s_par * s_perp, 0 * mu, s_par * s_perp])
    np.testing.assert_allclose(np.array(m), expected, rtol=1e-14, atol=1e-17)


@pytest.mark.parametrize("rho", DEPOLARISATIONS)
def test_rayleigh_matrix_obeys_the_inequalities_of_a_physical_scatterer(rho):
    """|P_ij| ≤ P11 and P11² ≥ P12² + P33² + P34² (Hovenier, van der Mee & Domke 2004, §2.7), with
    equality (no depolarisation) at ρ = 0."""
    m = RayleighPhase(rho).matrix(NUMPY, np.linspace(-1, 1, 101))
    for element in (m.p12, m.p22, m.p33, m.p44):
        assert np.all(np.abs(element) <= m.p11 * (1 + 1e-14))
    slack = m.p11 ** 2 - m.p12 ** 2 - m.p33 ** 2 - m.p34 ** 2
    assert np.all(slack >= -1e-14 * m.p11 ** 2)
    if rho == 0:
        np.testing.assert_allclose(slack, 0.0, atol=1e-14 * np.max(m.p11) ** 2)


@pytest.mark.parametrize("phase", UNPOLARISING, ids=lambda p: p.kind)
def test_phase_functions_without_polarisation_scale_the_identity(phase):
    mu = np.linspace(-1, 1, 9)
    m = phase.matrix(NUMPY, mu)
    np.testing.assert_allclose(np.array([m.p11, m.p22, m.p33, m.p44]), np.broadcast_to(phase(mu), (4, 9)), rtol=1e-14)
    assert not np.any(m.p12) and not np.any(m.p34)


@pytest.mark.parametrize("phase", [RayleighPhase(0.0279), HenyeyGreenstein(0.5)], ids=lambda p: p.kind)
def test_the_drjit_matrix_is_the_numpy_one(phase):
    from drjit.llvm import Float

    mu = np.linspace(-1, 1, 17)
    jit = phase.matrix(drjit_namespace(), Float(mu))
    np.testing.assert_allclose(np.array([np.asarray(x) for x in jit]), np.array(phase.matrix(NUMPY, mu)),
                               rtol=1e-6, atol=1e-9)


def test_the_sign_of_p34_does_not_touch_single_scattered_linear_polarisation():
    """A Mie table and its mirror with −P34: light with V = 0 scatters to the same I, Q, U; only V flips.
    Unpolarised light gets the degree |P12|/P11 and no V."""
    from skyref.atmosphere.mie import mie_phase

    phase = mie_phase(0.4, 1.5 - 0.02j, 550.0, n_angles=91)
    mirror = TabulatedPhase(phase.angles, phase.values, p12=phase.p12, p33=phase.p33,
                            p34=tuple(-r for r in phase.p34))
    d_in, d_out = random_directions(50), random_directions(50)
    basis_in, basis_out = perpendicular(d_in), perpendicular(d_out)
    linear = linear_stokes(RNG.uniform(0, np.pi, 50)) * np.array([1.0, 0.6, 0.6, 1.0])
    ours, theirs = (scattered_stokes(p, d_in, basis_in, d_out, basis_out, linear) for p in (phase, mirror))
    np.testing.assert_allclose(ours[:, :3], theirs[:, :3], rtol=1e-13, atol=1e-16)
    np.testing.assert_allclose(ours[:, 3], -theirs[:, 3], rtol=1e-13, atol=1e-16)
    assert np.max(np.abs(ours[:, 3])) > 1e-3 * np.max(ours[:, 0])      # V is made: P34 matters there
    unpolarised = scattered_stokes(phase, d_in, basis_in, d_out, basis_out, UNPOLARISED)
    m = phase.matrix(NUMPY, np.sum(d_in * d_out, axis=-1))
    np.testing.assert_allclose(degree_of_linear_polarisation(unpolarised), np.abs(m.p12) / m.p11, rtol=1e-12)
    np.testing.assert_allclose(unpolarised[:, 3], 0.0, atol=1e-17)


def test_rotation_turns_the_polarisation_angle_back():
    chi, alpha = RNG.uniform(-np.pi, np.pi, 50), RNG.uniform(-np.pi, np.pi, 50)
    rotated = np.einsum("...ij,...j->...i", rotation_matrix(alpha), linear_stokes(chi))
    np.testing.assert_allclose(rotated, linear_stokes(chi - alpha), atol=1e-14)
    np.testing.assert_allclose(rotation_matrix(alpha) @ rotation_matrix(-alpha), np.broadcast_to(np.eye(4), (50, 4, 4)),
                               atol=1e-14)


def test_basis_angle_measures_from_e1_toward_d_cross_e1():
    d = random_directions(40)
    e = perpendicular(d)
    alpha = RNG.uniform(-3, 3, 40)
    turned = np.cos(alpha)[:, None] * e + np.sin(alpha)[:, None] * np.cross(d, e)
    np.testing.assert_allclose(basis_angle(d, e, turned), alpha, atol=1e-12)
    np.testing.assert_allclose(np.sum(e * d, axis=-1), 0.0, atol=1e-15)


def test_the_frame_conventions_are_mitsubas():
    """Our L(basis_angle(d, e, e')) is ``mitsuba.mueller.rotate_stokes_basis(d, e, e')``."""
    import mitsuba as mi

    m = mi.scalar_spectral_polarized
    d = random_directions(5)
    e = perpendicular(d)
    e_new = unit(np.cross(d, RNG.normal(size=(5, 3))))
    for di, ei, fi in zip(d, e, e_new):
        theirs = np.array(m.mueller.rotate_stokes_basis(m.Vector3f(*di), m.Vector3f(*ei), m.Vector3f(*fi)))
        np.testing.assert_allclose(rotation_matrix(basis_angle(di, ei, fi)), theirs, atol=2e-6)
    for di in np.concatenate([d, [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]]):
        np.testing.assert_allclose(perpendicular(di), np.array(m.mueller.stokes_basis(m.Vector3f(*di))), atol=2e-6)


def test_scattering_frames_lie_in_the_plane():
    d_in, d_out = random_directions(30), random_directions(30)
    e_in, e_out = scattering_frames(d_in, d_out)
    normal = np.cross(d_in, d_out)
    for e, d in ((e_in, d_in), (e_out, d_out)):
        np.testing.assert_allclose(np.sum(e * normal, axis=-1), 0.0, atol=1e-12)
        np.testing.assert_allclose(np.sum(e * d, axis=-1), 0.0, atol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(e, axis=-1), 1.0, rtol=1e-12)
    forward = scattering_frames(d_in, d_in)[0]
    np.testing.assert_allclose(np.sum(forward * d_in, axis=-1), 0.0, atol=1e-12)


def test_skylight_scattered_once_is_polarised_perpendicular_to_the_scattering_plane():
    """Unpolarised sunlight scattered by air molecules: the polarisation vector p = cos χ e₁ + sin χ e₂
    is along the normal of the plane through the sun and the view, with degree −P12/P11."""
    phase = RayleighPhase(0.0279)
    d_in, d_out = random_directions(200), random_directions(200)
    basis = perpendicular(d_out)
    stokes = scattered_stokes(phase, d_in, perpendicular(d_in), d_out, basis, UNPOLARISED)
    chi = angle_of_linear_polarisation(stokes)
    p = np.cos(chi)[:, None] * basis + np.sin(chi)[:, None] * np.cross(d_out, basis)
    normal = unit(np.cross(d_in, d_out))
    np.testing.assert_allclose(np.abs(np.sum(p * normal, axis=-1)), 1.0, atol=1e-9)
    m = phase.matrix(NUMPY, np.sum(d_in * d_out, axis=-1))
    np.testing.assert_allclose(degree_of_linear_polarisation(stokes), -m.p12 / m.p11, rtol=1e-12)
    np.testing.assert_allclose(stokes[:, 0], m.p11, rtol=1e-12)
    np.testing.assert_allclose(stokes[:, 3], 0.0, atol=1e-15)


def test_the_result_does_not_depend_on_the_reference_vectors_but_through_their_rotation():
    phase = RayleighPhase(0.1)
    d_in, d_out = random_directions(20), random_directions(20)
    a_in, b_in = perpendicular(d_in), unit(np.cross(d_in, RNG.normal(size=(20, 3))))
    a_out, b_out = perpendicular(d_out), unit(np.cross(d_out, RNG.normal(size=(20, 3))))
    incoming = linear_stokes(RNG.uniform(0, np.pi, 20)) * np.array([1.0, 0.7, 0.7, 1.0])
    in_b = np.einsum("...ij,...j->...i", rotation_matrix(basis_angle(d_in, a_in, b_in)), incoming)
    direct = scattered_stokes(phase, d_in, b_in, d_out, b_out, in_b)
    via_a = np.einsum("...ij,...j->...i", rotation_matrix(basis_angle(d_out, a_out, b_out)),
                      scattered_stokes(phase, d_in, a_in, d_out, a_out, incoming))
    np.testing.assert_allclose(direct, via_a, atol=1e-14)


def test_in_the_principal_plane_single_scattering_has_no_u():
    """Sun and view in one vertical plane, Stokes vectors referred to that plane: U = V = 0."""
    zenith = np.array([0.0, 0.0, 1.0])
    sun_elevation = math.radians(30)
    d_in = -np.array([math.cos(sun_elevation), 0.0, math.sin(sun_elevation)])      # sunlight travels away from the sun
    elevations = np.radians(np.linspace(1, 179, 37))
    d_out = -np.stack([np.cos(elevations), np.zeros_like(elevations), np.sin(elevations)], axis=-1)  # toward the eye
    meridian = unit(np.cross(np.cross(d_out, zenith), d_out))
    incident_meridian = unit(np.cross(np.cross(d_in, zenith), d_in))
    stokes = scattered_stokes(RayleighPhase(0.0279), d_in, incident_meridian, d_out, meridian, UNPOLARISED)
    np.testing.assert_allclose(stokes[:, 2:], 0.0, atol=1e-15)


def test_mueller_matrix_layout_and_a_bad_reference_vector():
    m = mueller_matrix(RayleighPhase(0.0).matrix(NUMPY, np.array([0.3])))[0]
    assert m[0, 1] == m[1, 0] and m[2, 3] == -m[3, 2] and m[0, 2] == m[1, 3] == 0
    with pytest.raises(InputError):
        scattered_stokes(RayleighPhase(), [0, 0, 1], [0, 0, 1], [1, 0, 0], [0, 1, 0], UNPOLARISED)


def test_the_meridian_basis_points_up_in_the_vertical_plane():
    d = np.concatenate([random_directions(50), [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]])
    e = meridian_basis(d)
    np.testing.assert_allclose(np.linalg.norm(e, axis=-1), 1.0, rtol=1e-12)
    np.testing.assert_allclose(np.sum(e * d, axis=-1), 0.0, atol=1e-12)
    tilted = d[:50]
    np.testing.assert_allclose(np.sum(np.cross(tilted, [0.0, 0.0, 1.0]) * e[:50], axis=-1), 0.0, atol=1e-12)
    assert np.all(e[:50, 2] > 0)
    np.testing.assert_allclose(meridian_basis(-tilted), e[:50], atol=1e-15)
    view = np.array([0.0, 1.0, 0.0])                   # a camera looks north, x to its right
    np.testing.assert_allclose(np.cross(-view, meridian_basis(-view)), [-1.0, 0.0, 0.0], atol=1e-15)
