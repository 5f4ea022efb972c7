"""The vector plane-parallel solver (validate/plane_parallel_vector.py) against published vector results,
the scalar solver, its frames (``atmosphere/stokes.py``) and physical identities."""

import math

import numpy as np
import pytest

from skyref.atmosphere.phase import HenyeyGreenstein, RayleighPhase
from skyref.atmosphere.stokes import scattered_stokes
from skyref.errors import InputError
from skyref.validate import plane_parallel
from skyref.validate.coulson_tables import MU_SUN, TABLES, TAU, reflected_stokes, transmitted_stokes
from skyref.validate.plane_parallel_vector import Layer, Slab, meridian_matrix, solve

RAYLEIGH, AIR, HAZE = RayleighPhase(0.0), RayleighPhase(0.03), HenyeyGreenstein(0.7)


class Circular:
    """Rayleigh's phase matrix with a made-up P34 = 0.2·(1 − μ²)/(4π), 0 at Θ = 0 and π (which creates V)."""

    def __call__(self, mu):
        return RAYLEIGH(mu)

    def matrix(self, xp, mu):
        elements = RAYLEIGH.matrix(xp, mu)
        return elements._replace(p34=0.2 * (1 - mu * mu) / (4 * math.pi))


CIRCULAR = Circular()

def direction(u: np.ndarray, azimuth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(d, e₁): the unit direction of travel at cosine u and ``azimuth``, and its meridian reference vector ∂d/∂θ."""
    u, azimuth = np.broadcast_arrays(np.asarray(u, dtype=float), np.asarray(azimuth, dtype=float))
    s = np.sqrt(1 - u * u)
    d = np.stack([s * np.cos(azimuth), s * np.sin(azimuth), u], axis=-1)
    return d, np.stack([u * np.cos(azimuth), u * np.sin(azimuth), -s], axis=-1)


@pytest.fixture(scope="module", params=sorted(TABLES), ids=lambda a: f"albedo{a}")
def coulson(request):
    """(albedo, the solved Coulson slab): 20 streams and Δτ ≤ 0.000625, finer than the defaults for the
    grazing μ = 0.02 (the defaults, 32 streams and Δτ ≤ 0.005, are 1.1e-4 off there, the depth grid's error)."""
    slab = Slab((Layer(TAU, 1.0, RAYLEIGH),), request.param)
    return request.param, solve(slab, MU_SUN, streams=20, max_step=0.000625, azimuths=16)


def test_coulson_tables_are_reproduced(coulson):
    """Published (I, Q, U) = π·(I, −Q, U) of ours at the same azimuth (module docstring), each within 1e-5 of
    its I (measured: 1.8e-6 absolute, 4.9e-6 of I, at μ = 0.02; at most 2.1e-7 elsewhere; 24 streams and
    Δτ ≤ 0.0003125 give 4.4e-7 and 1.2e-6); V is 0 (P34 = 0: nothing creates circular polarisation)."""
    albedo, solution = coulson
    mu, azimuth, published = reflected_stokes(albedo)
    stokes = solution.reflected_stokes(mu, azimuth)
    assert np.all(np.abs(stokes[:, :3] - published) <= 1e-5 * published[:, :1])
    assert np.all(stokes[:, 3] == 0)
    if albedo == 0.0:   # and the diffuse light at the black ground (Natraj, Li & Yung's Tables 2, 4, 6)
        mu, azimuth, published = transmitted_stokes()
        stokes = solution.sky_stokes(mu, azimuth)
        assert np.all(np.abs(stokes[:, :3] - published) <= 1e-5 * published[:, :1]), stokes[:, :3] - published


def test_principal_plane_has_no_u_or_v():
    """U = V = 0 at Δφ = 0 and π (the beam's vertical plane is a mirror plane of the slab), at the top
    and the ground, over a reflecting ground; off it U ≠ 0, V stays 0 (Rayleigh has P34 = 0)."""
    solution = solve(Slab((Layer(0.3, 0.95, AIR),), 0.25), 0.6, streams=8, azimuths=16)
    mu = np.array([0.1, 0.5, 0.9, 1.0])
    for stokes in (solution.reflected_stokes, solution.sky_stokes):
        for azimuth in (0.0, math.pi):
            values = stokes(mu, azimuth)
            assert np.all(values[:, 0] > 0)
            np.testing.assert_allclose(values[:, 2:], 0.0, atol=1e-15)
        off = stokes(mu[:3], 1.0)
        assert np.all(np.abs(off[:, 2]) > 1e-3 * off[:, 0]) and np.all(off[:, 3] == 0)


def test_without_polarisation_i_is_the_scalar_solution():
    """Φ·identity (a plain callable Φ; HG's default ``matrix``): I is the scalar solver's on the same grid
    and Q = U = V = 0, for a mixed layer over a reflecting ground, at the top and at the ground."""
    slab = Slab((Layer.mixture([(0.2, 0.2, lambda mu: RAYLEIGH(mu)), (0.1, 0.09, HAZE)]),), 0.3)
    vector = solve(slab, 0.6, streams=8, azimuths=256)
    scalar = plane_parallel.solve(slab, 0.6, streams=8, azimuths=256)
    views = np.array([0.3, 0.8, 1.0]), np.array([0.5, 2.0, math.pi])
    for stokes, radiance in ((vector.reflected_stokes, scalar.reflected_radiance),
                             (vector.sky_stokes, scalar.sky_radiance)):
        values = stokes(*views)
        np.testing.assert_allclose(values[:, 0], radiance(*views), rtol=1e-10)
        np.testing.assert_allclose(values[:, 1:], 0.0, atol=1e-15)
    assert vector.reflected_flux() == pytest.approx(scalar.reflected_flux(), rel=1e-10)


@pytest.mark.parametrize("phase", [AIR, CIRCULAR], ids=["rayleigh0.03", "p34"])
@pytest.mark.parametrize("mu_sun", [0.3, 0.8])
def test_conservative_slab_over_a_black_ground_conserves_energy(mu_sun, phase):
    """ω = 1, polarised Rayleigh, and with a P34 that makes V: reflected + diffusely transmitted + direct
    flux = μ0 E, to the O(Δτ²) of the depth grid (Δτ ≤ 0.005)."""
    tau = 0.5
    solution = solve(Slab((Layer(tau, 1.0, phase),)), mu_sun, streams=8, azimuths=16)
    i, _, _, v = solution.reflected_stokes(np.array([0.3, 0.9]), 1.0).T     # V from the second order on
    assert np.all(v == 0) if phase is AIR else np.all(np.abs(v) > 1e-4 * i)
    total = solution.reflected_flux() + solution.transmitted_flux() + math.exp(-tau / mu_sun)
    assert total == pytest.approx(1.0, abs=1e-4)


def test_thin_slab_is_single_scattering_of_the_stokes_module():
    """τ → 0: S = ω·``scattered_stokes``(beam → view, unpolarised, meridian frame of the view) times the
    closed-form attenuation ∫ e^{−t/μ0} e^{∓t/μ} dt/μ, at the top and at the ground, for views on and off the
    principal plane and straight up (O(τ) multiple scattering: within 1e-3 of I)."""
    tau, omega, mu_sun = 1e-4, 0.9, 0.6
    solution = solve(Slab((Layer(tau, omega, AIR),)), mu_sun, streams=8, azimuths=16)
    beam, _ = direction(-mu_sun, 0.0)
    mu, azimuth = np.array([0.3, 0.7, 1.0, 0.5, 0.2]), np.array([0.0, 1.0, 2.0, math.pi, 4.0])
    for upward, stokes in ((True, solution.reflected_stokes), (False, solution.sky_stokes)):
        d, e = direction(mu if upward else -mu, azimuth)
        single = scattered_stokes(AIR, np.broadcast_to(beam, d.shape), np.broadcast_to([0.0, 1.0, 0.0], d.shape),
                                  d, e, np.array([1.0, 0.0, 0.0, 0.0]))
        if upward:
            path = mu_sun / (mu_sun + mu) * -np.expm1(-tau * (1 / mu_sun + 1 / mu))
        else:
            path = mu_sun / (mu_sun - mu) * (np.exp(-tau / mu_sun) - np.exp(-tau / mu))
        expected = omega * single * path[:, None]
        values = stokes(mu, azimuth)
        assert np.all(np.abs(values - expected) <= 1e-3 * expected[:, :1]), values - expected
        polarised = np.hypot(values[:, 1], values[:, 2]) > 0.05 * values[:, 0]     # but near back scattering
        assert np.count_nonzero(polarised) >= 4


@pytest.mark.parametrize("phase", [AIR, CIRCULAR, HAZE], ids=["rayleigh0.03", "p34", "hg0.7"])
def test_meridian_matrix_is_the_stokes_modules_chain(phase):
    """Z(u_out, u_in, Δφ) S = ``scattered_stokes`` with the meridian reference vectors, for polarised
    incident light, random directions (up and down, μ = ±1 included) and forward scattering; and back
    scattering for Rayleigh (Φ·identity is not a limit there, P33 = P22, so no frame is preferred)."""
    rng = np.random.default_rng(17)
    u_out, u_in = rng.uniform(-1, 1, 40), rng.uniform(-1, 1, 40)
    u_out[:2], u_in[2:4] = [1.0, -1.0], [1.0, -1.0]
    azimuth = rng.uniform(-math.pi, math.pi, 40)
    special = [(0.4, 0.4, 0.0), (-0.7, -0.7, 0.0)]                                     # forward
    special += [(0.3, -0.3, math.pi)] if phase is not HAZE else []                        # back
    u_out, u_in, azimuth = (np.concatenate([x, column]) for x, column in zip((u_out, u_in, azimuth), zip(*special)))
    stokes = np.concatenate([np.ones((len(u_out), 1)), rng.uniform(-0.5, 0.5, (len(u_out), 3))], axis=1)
    d_in, e_in = direction(u_in, 0.0)
    d_out, e_out = direction(u_out, azimuth)
    expected = scattered_stokes(phase, d_in, e_in, d_out, e_out, stokes)
    z = meridian_matrix(phase, u_out, u_in, azimuth)
    np.testing.assert_allclose(np.einsum("ijn,nj->ni", z, stokes), expected, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("call", [
    lambda: solve(Slab((Layer(0.1, 1.0, RAYLEIGH),)), 0.0),
    lambda: solve(Slab((Layer(0.1, 1.0, RAYLEIGH),)), 0.5, azimuths=4),
    lambda: solve(Slab((Layer(0.1, 1.0, RAYLEIGH),)), 0.5, max_step=0.0),
    lambda: solve(Slab((Layer(0.1, 1.0, RAYLEIGH),)), 0.5, streams=4, azimuths=16).sky_stokes(0.0, 0.0),
])
def test_bad_input_raises_input_error(call):
    with pytest.raises(InputError):
        call()


@pytest.mark.parametrize("tau, low, high", [(0.04, 0.020, 0.026), (0.097, 0.040, 0.048), (0.24, 0.065, 0.080)])
def test_the_scalar_approximation_overestimates_the_sky_90_degrees_from_the_sun(tau, low, high):
    """Air (ρ = 0.0279) of the optical depth of 680, 550 and 440 nm over a black ground, sun at 20°: the
    scalar intensity 90° from the sun in the anti-solar principal plane is a few per cent too bright
    (the neglect of polarisation: Mishchenko, Lacis & Travis 1994, JQSRT 51, 491), the README's figures."""
    slab = Slab((Layer(tau, 1.0, RayleighPhase(0.0279)),), 0.0)
    mu_sun, mu_view, away = math.sin(math.radians(20)), math.cos(math.radians(20)), math.pi
    scalar = plane_parallel.solve(slab, mu_sun, streams=16, azimuths=64).sky_radiance(mu_view, away)
    vector = solve(slab, mu_sun, streams=16, azimuths=16).sky_stokes(mu_view, away)[..., 0]
    assert low < float(scalar / vector - 1) < high


def _principal_plane_neutral_points(tau: float, sun_elevation: float) -> np.ndarray:
    """Elevations (degrees, measured over the sky from the horizon below the sun, through the zenith, to the
    opposite horizon at 180) where Q changes sign along the principal plane of an air layer over a black ground."""
    slab = Slab((Layer(tau, 1.0, RayleighPhase(0.0279)),), 0.0)
    solution = solve(slab, math.sin(math.radians(sun_elevation)), streams=16, azimuths=16)
    elevation = np.linspace(0.5, 179.5, 1437)
    q = solution.sky_stokes(np.sin(np.radians(elevation)), np.where(elevation <= 90, 0.0, math.pi))[..., 1]
    return elevation[:-1][np.sign(q[:-1]) != np.sign(q[1:])]


def test_the_neutral_points_of_a_clear_sky_are_where_observers_find_them():
    """Multiple scattering leaves three unpolarised points on the principal plane of a clear sky (Können 1985,
    *Polarized Light in Nature*, ch. 3): Babinet's above the sun and Brewster's below it, each some 10–25°
    away, and Arago's 10–30° above the antisolar point; all move away as the optical depth grows."""
    babinet, arago = _principal_plane_neutral_points(0.1, 10.0)     # Brewster's is below the horizon
    assert 10 < babinet - 10.0 < 25                                     # degrees above the sun
    assert 10 < (180.0 - arago) + 10.0 < 30                             # above the antisolar point, 10° down
    brewster, _ = _principal_plane_neutral_points(0.1, 30.0)
    assert 10 < 30.0 - brewster < 25                                    # below the sun
    assert _principal_plane_neutral_points(0.5, 10.0)[0] > babinet
