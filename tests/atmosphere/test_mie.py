"""Mie theory: published values, the large- and small-particle limits, size distributions."""

import miepython
import numpy as np
import pytest
from scipy import integrate

from skyref.atmosphere.arrays import NUMPY
from skyref.atmosphere.mie import (lognormal_mie_cross_sections, lognormal_mie_phase, mie_cross_sections,
                                   mie_efficiencies, mie_phase, size_parameter)
from skyref.atmosphere.phase import RayleighPhase, TabulatedPhase, phase_from_dict
from skyref.errors import InputError


def test_bohren_huffman_appendix_a_example():
    # Bohren & Huffman (1983), Appendix A, BHMIE sample run: m = 1.55, r = 0.525 µm, λ = 0.6328 µm
    # (x = 5.213) gives QEXT = QSCA = 3.10543.
    q_ext, q_sca, _ = mie_efficiencies(0.525, 1.55, 632.8)
    assert size_parameter(0.525, 632.8) == pytest.approx(5.213, abs=5e-4)
    assert q_ext == pytest.approx(3.10543, abs=5e-6)
    assert q_sca == pytest.approx(3.10543, abs=5e-6)


@pytest.mark.parametrize("m", [1.5, 1.5 - 0.1j])
def test_large_sphere_extinguishes_twice_its_shadow(m):
    radius = 1000 * 550e-3 / (2 * np.pi)                 # x = 1000 at 550 nm
    q_ext, q_sca, _ = mie_efficiencies(radius, m, 550.0)
    assert q_ext == pytest.approx(2.0, abs=0.03)
    assert (q_sca == q_ext) == (m.imag == 0)


@pytest.mark.parametrize("m", [1.5, 1.33 - 0.01j])
def test_small_sphere_scatters_like_rayleigh(m):
    x = size_parameter(0.001, 550.0)
    polarisability = abs((m * m - 1) / (m * m + 2)) ** 2
    _, q_sca, g = mie_efficiencies(0.001, m, 550.0)
    assert q_sca == pytest.approx(8 / 3 * x ** 4 * polarisability, rel=1e-3)   # Bohren & Huffman Eq. 5.8
    assert abs(g) < 1e-3


def test_small_sphere_phase_is_rayleigh():
    phase = mie_phase(0.001, 1.5, 550.0, n_angles=181)
    mu = np.cos(np.radians(phase.angles))
    np.testing.assert_allclose(phase.values, RayleighPhase()(mu), rtol=1e-3)


def ratios(phase: TabulatedPhase) -> np.ndarray:
    """P12/P11, P33/P11, P34/P11 of a table at its angles, shape (3, n)."""
    return np.array([phase.p12, phase.p33, phase.p34])


def test_small_sphere_matrix_is_rayleigh_without_depolarisation():
    """x ≪ 1: −P12/P11 = (1−μ²)/(1+μ²), P33/P11 = 2μ/(1+μ²), P34 = 0, to O(x²)."""
    x = float(size_parameter(0.001, 550.0))
    phase = mie_phase(0.001, 1.5 - 0.01j, 550.0, n_angles=19)
    mu = np.cos(np.radians(phase.angles))
    p12, p33, p34 = ratios(phase)
    np.testing.assert_allclose(-p12, (1 - mu ** 2) / (1 + mu ** 2), atol=x ** 2)
    np.testing.assert_allclose(p33, 2 * mu / (1 + mu ** 2), atol=x ** 2)
    np.testing.assert_allclose(p34, 0.0, atol=x ** 2)
    rayleigh = RayleighPhase(0.0).matrix(NUMPY, mu)       # and so the matrix, P11 aside (a coarse table's scale)
    mie = phase.matrix(NUMPY, mu)
    np.testing.assert_allclose(np.array(mie) / mie.p11, np.array(rayleigh) / rayleigh.p11, atol=x ** 2)


@pytest.mark.parametrize("radius, m", [(0.05, 1.33), (0.5, 1.5 - 0.01j), (1.2, 1.45 - 0.1j)])
def test_one_sphere_does_not_depolarise(radius, m):
    """A single sphere is a pure scatterer: P12² + P33² + P34² = P11², to rounding."""
    r = ratios(mie_phase(radius, m, 550.0, n_angles=37))
    np.testing.assert_allclose(np.sum(r ** 2, axis=0), 1.0, atol=1e-12)
    assert np.all(np.abs(r) <= 1)
    np.testing.assert_allclose(r[:, [0, -1]], [[0, 0], [1, -1], [0, 0]], atol=1e-12)  # forward, back: S₁ = ±S₂


def bohren_huffman_amplitudes(m: complex, x: float, mu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """S₁, S₂ of Bohren & Huffman 1983 (Eq. 4.74, fields ∝ exp(−iωt)) from miepython's aₙ, bₙ,
    with their πₙ, τₙ recurrences (§4.8): no miepython sum, no conjugation."""
    a, b = miepython.an_bn(m, x)
    s1, s2 = np.zeros_like(mu, dtype=complex), np.zeros_like(mu, dtype=complex)
    pi_before, pi_n = np.zeros_like(mu), np.ones_like(mu)
    for n in range(1, len(a) + 1):
        tau_n = n * mu * pi_n - (n + 1) * pi_before
        scale = (2 * n + 1) / (n * (n + 1))
        s1 += scale * (a[n - 1] * pi_n + b[n - 1] * tau_n)
        s2 += scale * (a[n - 1] * tau_n + b[n - 1] * pi_n)
        pi_before, pi_n = pi_n, ((2 * n + 1) * mu * pi_n - (n + 1) * pi_before) / n
    return s1, s2


def test_matrix_is_bohren_and_huffmans_in_skyrefs_frame():
    """P12, P33 are B&H's S12, S33 over S11 (Eq. 4.77); P34 = −S34 because B&H's e⊥ is −e₂ (their U is
    −U, their V ours). From miepython's conjugated amplitudes it is Im(S₂S₁*), miepython.phase_matrix's [2, 3]."""
    m, radius = 1.5 - 0.02j, 0.4
    phase = mie_phase(radius, m, 550.0, n_angles=13)
    mu = np.cos(np.radians(phase.angles))
    s1, s2 = bohren_huffman_amplitudes(m, float(size_parameter(radius, 550.0)), mu)
    s11 = (abs(s2) ** 2 + abs(s1) ** 2) / 2
    expected = np.array([(abs(s2) ** 2 - abs(s1) ** 2) / 2, (s2 * s1.conj()).real, -(s2 * s1.conj()).imag]) / s11
    np.testing.assert_allclose(ratios(phase), expected, atol=1e-12)
    assert np.ptp(expected[2]) > 0.1                        # P34 is not negligible here: the sign is tested
    theirs = miepython.phase_matrix(m, float(size_parameter(radius, 550.0)), mu, norm="one")
    np.testing.assert_allclose(ratios(phase)[2], theirs[2, 3] / theirs[0, 0], atol=1e-12)


def test_lognormal_average_depolarises_and_keeps_its_ratios_bounded():
    phase = lognormal_mie_phase(MEDIAN, GSTD, M, WAVELENGTH, n_angles=19, n_radii=40)
    r = ratios(phase)
    squares = np.sum(r ** 2, axis=0)
    assert np.all(np.abs(r) <= 1) and np.all(squares <= 1 + 1e-12)
    assert squares.min() < 0.9                              # a mixture depolarises light scattered sideways
    np.testing.assert_allclose(squares[[0, -1]], 1.0, atol=1e-12)   # but not forward or backward
    assert phase_from_dict(phase.to_dict()) == phase


def test_narrow_lognormal_matrix_tends_to_one_sphere():
    narrow = lognormal_mie_phase(0.2, 1.001, 1.5 - 0.01j, 550.0, n_angles=19, n_radii=20)
    np.testing.assert_allclose(ratios(narrow), ratios(mie_phase(0.2, 1.5 - 0.01j, 550.0, n_angles=19)), atol=1e-4)


def test_phase_is_a_normalised_table_with_the_mie_asymmetry():
    phase = mie_phase(0.3, 1.5 - 0.01j, 550.0)
    assert isinstance(phase, TabulatedPhase) and len(phase.angles) == 1801
    assert phase(1.0) > 10 * phase(-1.0)                  # forward-peaked: μ = +1 is forward
    _, _, g = mie_efficiencies(0.3, 1.5 - 0.01j, 550.0)
    assert phase.mean_cosine == pytest.approx(g, abs=1e-5)


def test_sign_of_the_absorption_index_is_ignored():
    np.testing.assert_array_equal(mie_efficiencies(0.4, 1.5 + 0.02j, 500.0),
                                  mie_efficiencies(0.4, 1.5 - 0.02j, 500.0))
    q_ext, q_sca, _ = mie_efficiencies(0.4, 1.5 + 0.02j, 500.0)
    assert q_ext > q_sca


def test_cross_sections_are_efficiency_times_geometric_area():
    radii = np.array([0.1, 1.0, 3.0])
    q_ext, q_sca, _ = mie_efficiencies(radii, 1.45 - 0.001j, 440.0)
    ext, sca = mie_cross_sections(radii, 1.45 - 0.001j, 440.0)
    np.testing.assert_allclose(ext, q_ext * np.pi * (radii * 1e-6) ** 2, rtol=1e-15)
    np.testing.assert_allclose(sca, q_sca * np.pi * (radii * 1e-6) ** 2, rtol=1e-15)


M, WAVELENGTH, MEDIAN, GSTD = 1.5 - 0.005j, 550.0, 0.2, 1.6


@pytest.fixture(scope="module")
def averages() -> dict[str, float]:
    """σ̄_ext, σ̄_sca (m²) and the σ_sca-weighted g of the lognormal above, by adaptive
    quadrature over z = ln(r/r_m)/ln σg of (σ_ext, σ_sca, σ_sca·g)·exp(−z²/2)/√(2π)."""
    s = np.log(GSTD)

    def integrand(z):
        r = MEDIAN * np.exp(s * z)
        q_ext, q_sca, g = mie_efficiencies(r, M, WAVELENGTH)
        density = np.exp(-0.5 * z * z) / np.sqrt(2 * np.pi)
        return np.pi * (r * 1e-6) ** 2 * np.array([q_ext, q_sca, q_sca * g]) * density

    (ext, sca, sca_g), _ = integrate.quad_vec(integrand, -8, 8 + 6 * s, epsabs=0, epsrel=1e-9, limit=1000)
    return {"ext": ext, "sca": sca, "g": sca_g / sca}


def test_lognormal_cross_sections_match_quadrature(averages):
    ext, sca = lognormal_mie_cross_sections(MEDIAN, GSTD, M, WAVELENGTH)
    assert ext == pytest.approx(averages["ext"], rel=1e-6)
    assert sca == pytest.approx(averages["sca"], rel=1e-6)


def test_lognormal_phase_weights_by_scattering_cross_section(averages):
    # ⟨μ⟩ of the mixture = ∫n σ_sca g dr / ∫n σ_sca dr, with g from miepython's efficiencies
    phase = lognormal_mie_phase(MEDIAN, GSTD, M, WAVELENGTH, n_angles=361)
    assert phase.mean_cosine == pytest.approx(averages["g"], abs=1e-4)


def test_narrow_lognormal_tends_to_one_sphere():
    narrow = lognormal_mie_phase(0.2, 1.001, 1.5, 550.0, n_angles=181)
    np.testing.assert_allclose(narrow.values, mie_phase(0.2, 1.5, 550.0, n_angles=181).values, rtol=1e-4)


@pytest.mark.parametrize("call, field", [
    (lambda: mie_efficiencies(0.0, 1.5, 550.0), "mie.radius_um"),
    (lambda: mie_efficiencies([0.1, float("nan")], 1.5, 550.0), "mie.radius_um"),
    (lambda: mie_efficiencies(0.1, 1.5, -550.0), "mie.wavelength_nm"),
    (lambda: mie_efficiencies(0.1, -1.5, 550.0), "mie.refractive_index"),
    (lambda: mie_efficiencies(0.1, "glass", 550.0), "mie.refractive_index"),
    (lambda: mie_phase(0.1, 1.5, 550.0, n_angles=1), "mie.n_angles"),
    (lambda: mie_phase(0.1, 1.5, 550.0, n_angles=10.5), "mie.n_angles"),
    (lambda: lognormal_mie_phase(0.1, 1.0, 1.5, 550.0), "mie.geometric_std"),
    (lambda: lognormal_mie_cross_sections(-0.1, 1.5, 1.5, 550.0), "mie.median_radius_um"),
])
def test_bad_input_names_the_field(call, field):
    with pytest.raises(InputError) as error:
        call()
    assert error.value.field == field
