"""Phase functions: normalisation, sampling against the pdf, convention, tables, bad input."""

import tomllib
from fractions import Fraction

import numpy as np
import pytest
import tomli_w
from scipy import integrate, stats

from skyref.atmosphere import phase as phase_module
from skyref.atmosphere.arrays import NUMPY, drjit_namespace
from skyref.atmosphere.phase import (CornetteShanks, HenyeyGreenstein, IsotropicPhase, PhaseFunction, RayleighPhase,
                                     TabulatedPhase, phase_from_dict)
from skyref.errors import InputError

G_VALUES = (-0.99, -0.95, -0.5, 0.0, 0.3, 0.8, 0.95, 0.99)
TABLE = TabulatedPhase((0, 30, 90, 120, 180), (5, 1, 0, 0, 2))
#: A table with polarisation ratios: P12/P11, P33/P11, P34/P11 at its angles, squares summing to ≤ 1.
POLARISED = TabulatedPhase((0, 60, 120, 180), (4, 1, 1, 2), p12=(0, -0.5, -0.3, 0), p33=(1, 0.6, -0.2, -1),
                           p34=(0, 0.2, -0.1, 0))

PHASES = [IsotropicPhase(), TABLE,
          *(RayleighPhase(rho) for rho in (0.0, 0.0279, 0.2, 0.49)),
          *(HenyeyGreenstein(g) for g in G_VALUES),
          *(CornetteShanks(g) for g in G_VALUES)]


def split_points(phase) -> list[float]:
    """Where quad should split [−1, 1]: table nodes, or the scales of a lobe peaked at μ = ±1."""
    if isinstance(phase, TabulatedPhase):
        return list(np.cos(np.radians(phase.angles[1:-1])))
    g = getattr(phase, "g", 0.0)
    return [np.sign(g) * (1 - k * (1 - abs(g)) ** 2) for k in (1, 10, 100)] if abs(g) > 0.5 else []


def sphere_integral(f, points=(), lower: float = -1, upper: float = 1) -> float:
    """2π∫f(μ)dμ over [lower, upper]: the integral over directions of a function of μ alone."""
    value, _ = integrate.quad(lambda m: float(f(m)), lower, upper, points=points or None,
                              epsabs=1e-13, epsrel=1e-12, limit=400)
    return 2 * np.pi * value


def chi2_pvalue(mu: np.ndarray, pdf, bins: int = 64) -> float:
    """p-value of Pearson's χ² for a μ histogram against 2π∫pdf dμ over each bin
    (bins where the pdf vanishes must stay empty and are left out)."""
    edges = np.linspace(-1, 1, bins + 1)
    observed = np.histogram(mu, edges)[0]
    expected = len(mu) * np.array([sphere_integral(pdf, (), a, b) for a, b in zip(edges[:-1], edges[1:])])
    empty = expected == 0
    assert not observed[empty].any(), "samples where the pdf is zero"
    observed, expected = observed[~empty], expected[~empty]
    assert expected.min() > 5, "bins too sparse for the χ² approximation"
    return stats.chi2.sf(np.sum((observed - expected) ** 2 / expected), len(expected) - 1)


def draws(phase, n: int = 200_000, seed: int = 7):
    return phase.sample(np.random.default_rng(seed).random(n))


@pytest.mark.parametrize("phase", PHASES, ids=repr)
def test_normalised_over_the_sphere(phase):
    assert sphere_integral(phase, split_points(phase)) == pytest.approx(1.0, abs=1e-8)


@pytest.mark.parametrize("phase", PHASES, ids=repr)
def test_mean_cosine_matches_quadrature(phase):
    numeric = sphere_integral(lambda m: m * phase(m), split_points(phase))
    assert phase.mean_cosine == pytest.approx(numeric, abs=1e-8)


SAMPLED = [IsotropicPhase(), RayleighPhase(), RayleighPhase(0.3), TABLE, CornetteShanks(0.7),
           *(HenyeyGreenstein(g) for g in (-0.9, 0.0, 0.5, 0.9))]


@pytest.mark.parametrize("phase", SAMPLED, ids=repr)
def test_samples_follow_the_pdf(phase):
    mu, pdf = draws(phase)
    assert np.all((-1 <= mu) & (mu <= 1))
    np.testing.assert_allclose(pdf, phase.pdf(mu), rtol=1e-13)
    assert chi2_pvalue(mu, phase.pdf) > 1e-3


def test_chi2_check_has_power():
    mu, _ = draws(HenyeyGreenstein(0.5))
    assert chi2_pvalue(mu, HenyeyGreenstein(0.55).pdf) < 1e-10


@pytest.mark.parametrize("phase", [p for p in SAMPLED if not isinstance(p, CornetteShanks)], ids=repr)
def test_exact_samplers_return_the_value_as_pdf(phase):
    mu, pdf = draws(phase, n=1000)
    np.testing.assert_allclose(pdf, phase(mu), rtol=1e-13)
    np.testing.assert_allclose(phase.pdf(mu), phase(mu), rtol=1e-13)


@pytest.mark.parametrize("g", (-0.8, 0.0, 0.6, 0.95))
def test_cornette_shanks_weights_are_bounded_and_unbiased(g):
    phase = CornetteShanks(g)
    mu, pdf = draws(phase)
    weight = phase(mu) / pdf
    assert weight.max() <= 3 / (2 + g * g) * (1 + 1e-12)
    assert abs(weight.mean() - 1) < 4 * weight.std() / np.sqrt(len(weight))   # E[Φ/pdf] = ∫Φ dω = 1


def test_rayleigh_sampling_inverts_its_cdf():
    u = np.linspace(0, 1, 1001)
    for rho in (0.0, 0.0279, 0.45):
        phase = RayleighPhase(rho)
        gamma = rho / (2 - rho)
        a, b = 1 + 3 * gamma, 1 - gamma
        mu, _ = phase.sample(u)
        cdf = 3 / (8 * (1 + 2 * gamma)) * (a * (mu + 1) + b * (mu ** 3 + 1) / 3)
        np.testing.assert_allclose(cdf, u, atol=1e-13)


def test_henyey_greenstein_sampling_matches_the_textbook_inverse_and_its_isotropic_limit():
    u = np.linspace(0, 1, 1001)
    for g in (-0.7, 0.5, 0.99):
        s = (1 - g * g) / (1 - g + 2 * g * u)
        textbook = (1 + g * g - s * s) / (2 * g)
        np.testing.assert_allclose(HenyeyGreenstein(g).sample(u)[0], textbook, atol=1e-12)
    assert np.array_equal(HenyeyGreenstein(0.0).sample(u)[0], 2 * u - 1)
    np.testing.assert_allclose(HenyeyGreenstein(1e-12).sample(u)[0], 2 * u - 1, atol=1e-11)


def test_forward_convention():
    hg = HenyeyGreenstein(0.8)
    assert hg(1.0) > 100 * hg(-1.0)
    assert sphere_integral(lambda m: hg(m) * (m > 0), [0.0]) > 0.9
    assert draws(hg)[0].mean() > 0.79
    assert CornetteShanks(0.8)(1.0) > CornetteShanks(0.8)(-1.0)
    mu = np.linspace(-1, 1, 101)
    for phase in (RayleighPhase(), RayleighPhase(0.1)):
        np.testing.assert_array_equal(phase(mu), phase(-mu))


def test_rayleigh_formulas():
    mu = np.linspace(-1, 1, 11)
    np.testing.assert_allclose(RayleighPhase()(mu), 3 / (16 * np.pi) * (1 + mu ** 2), rtol=1e-15)
    gamma = 0.1 / 1.9
    expected = 3 / (16 * np.pi) * (1 + 3 * gamma + (1 - gamma) * mu ** 2) / (1 + 2 * gamma)
    np.testing.assert_allclose(RayleighPhase(0.1)(mu), expected, rtol=1e-15)


def test_henyey_greenstein_keeps_its_digits_at_a_sharp_forward_peak():
    """t = 1+g²−2gμ written (1−g)² + 2g(1−μ): near μ = 1 at g = 0.99 the direct sum loses
    four digits (1.8e-12 relative); against t in exact rational arithmetic the value holds 1e-14."""
    g, mu = 0.99, 1 - np.logspace(-12, -1, 50)
    t = np.array([float(1 + Fraction(g) ** 2 - 2 * Fraction(g) * Fraction(m)) for m in mu])
    exact = (1 - g * g) / (4 * np.pi * t * np.sqrt(t))
    np.testing.assert_allclose(HenyeyGreenstein(g)(mu), exact, rtol=1e-14)


def test_the_toml_types_are_the_classes():
    assert phase_module.PHASES == {"rayleigh": RayleighPhase, "henyey_greenstein": HenyeyGreenstein,
                                   "cornette_shanks": CornetteShanks, "isotropic": IsotropicPhase,
                                   "tabulated": TabulatedPhase}
    with pytest.raises(TypeError, match="already"):
        type("Again", (PhaseFunction,), {}, kind="isotropic")
    assert [p.lobe_asymmetry for p in (HenyeyGreenstein(0.7), CornetteShanks(-0.2), RayleighPhase(), TABLE)] == [
        0.7, -0.2, None, None]


def test_table_of_henyey_greenstein_reproduces_it():
    hg = HenyeyGreenstein(0.5)
    angles = np.linspace(0, 180, 2000)
    table = TabulatedPhase(tuple(angles), tuple(7.0 * hg(np.cos(np.radians(angles)))))
    mu = np.linspace(-1, 1, 10_001)
    np.testing.assert_allclose(table(mu), hg(mu), rtol=1e-4)
    assert table.mean_cosine == pytest.approx(0.5, abs=1e-5)


def test_table_round_trips_and_is_stored_normalised():
    table = TabulatedPhase((0, 45, 180), (3.0, 1.0, 2.0))
    assert sphere_integral(table, [np.cos(np.pi / 4)]) == pytest.approx(1.0, abs=1e-12)
    data = table.to_dict()
    assert data["type"] == "tabulated" and isinstance(data["angles"], list)
    assert phase_from_dict(data) == table
    assert phase_from_dict(TABLE.to_dict()) == TABLE


def test_polarised_table_round_trips_through_toml_and_a_plain_one_writes_no_ratios():
    data = POLARISED.to_dict()
    assert data["p34"] == [0.0, 0.2, -0.1, 0.0]
    text = tomli_w.dumps({"phase": data})
    assert phase_from_dict(tomllib.loads(text)["phase"]) == POLARISED
    plain = TABLE.to_dict()
    assert not {"p12", "p33", "p34"} & set(plain) and phase_from_dict(tomllib.loads(tomli_w.dumps(plain))) == TABLE
    assert POLARISED.polarising and not TABLE.polarising


def test_polarised_table_matrix_is_the_value_times_ratios_linear_in_mu():
    mu_nodes = np.cos(np.radians(POLARISED.angles))
    m = POLARISED.matrix(NUMPY, mu_nodes)
    np.testing.assert_array_equal(m.p11, POLARISED(mu_nodes))
    np.testing.assert_array_equal(m.p22, m.p11)
    np.testing.assert_array_equal(m.p44, m.p33)
    for element, ratios in ((m.p12, POLARISED.p12), (m.p33, POLARISED.p33), (m.p34, POLARISED.p34)):
        np.testing.assert_allclose(element, m.p11 * np.array(ratios), rtol=1e-15, atol=1e-17)
    between = np.cos(np.radians(90.0))                      # halfway in μ between 60° and 120°
    mid = POLARISED.matrix(NUMPY, np.array([between]))
    assert mid.p12[0] / mid.p11[0] == pytest.approx(-0.4, abs=1e-15)
    assert mid.p33[0] / mid.p11[0] == pytest.approx(0.2, abs=1e-15)
    assert mid.p34[0] / mid.p11[0] == pytest.approx(0.05, abs=1e-15)
    mu = np.linspace(-1, 1, 101)
    dense = POLARISED.matrix(NUMPY, mu)
    assert np.all(dense.p12 ** 2 + dense.p33 ** 2 + dense.p34 ** 2 <= dense.p11 ** 2 * (1 + 1e-14))


def test_polarised_table_allows_rounding_at_its_bounds_and_says_where_it_breaks_them():
    edge = 1 + 1e-12
    table = TabulatedPhase((0, 180), (1, 1), p12=(0, 0), p33=(edge, -edge), p34=(0, 0))
    assert table.p33 == (edge, -edge)
    with pytest.raises(InputError, match=r"phase.p12 = 0.8: with p33 = 0.8 and p34 = 0.0 at 180.0 degrees"):
        TabulatedPhase((0, 180), (1, 1), p12=(0, 0.8), p33=(1, 0.8), p34=(0, 0))


def test_polarised_table_matrix_in_drjit_is_the_numpy_one_in_float64():
    from drjit.llvm import Float

    mu = np.linspace(-1, 1, 23, dtype=np.float32)
    jit = POLARISED.matrix(drjit_namespace(), Float(mu))
    np.testing.assert_allclose(np.array([np.asarray(x) for x in jit]),
                               np.array(POLARISED.matrix(NUMPY, mu.astype(np.float64))), rtol=1e-13, atol=1e-16)


def test_table_sampling_takes_scalars():
    mu, pdf = TABLE.sample(0.0)
    assert mu.shape == () and mu == -1.0 and pdf == TABLE(-1.0)


@pytest.mark.parametrize("phase", PHASES[:8] + PHASES[-2:], ids=repr)
def test_dict_round_trip(phase):
    assert phase_from_dict(phase.to_dict()) == phase


def test_from_dict_examples():
    assert phase_from_dict({"type": "henyey_greenstein", "g": 0.8}) == HenyeyGreenstein(0.8)
    assert phase_from_dict({"type": "rayleigh"}) == RayleighPhase()
    assert phase_from_dict({"type": "tabulated", "angles": [0, 180], "values": [1, 1]}).values == \
        pytest.approx((1 / (4 * np.pi),) * 2, rel=1e-15)


@pytest.mark.parametrize("make, field", [
    (lambda: HenyeyGreenstein(1.0), "phase.g"),
    (lambda: HenyeyGreenstein(-1.0), "phase.g"),
    (lambda: HenyeyGreenstein(float("nan")), "phase.g"),
    (lambda: CornetteShanks(1.2), "phase.g"),
    (lambda: RayleighPhase(0.5), "phase.depolarisation"),
    (lambda: RayleighPhase(-0.01), "phase.depolarisation"),
    (lambda: TabulatedPhase((0, 90, 60, 180), (1, 1, 1, 1)), "phase.angles"),
    (lambda: TabulatedPhase((0, 90), (1, 1)), "phase.angles"),
    (lambda: TabulatedPhase((0, 90, 180), (1, 1)), "phase.angles"),
    (lambda: TabulatedPhase((0, 90, 180), (1, -1, 1)), "phase.values"),
    (lambda: TabulatedPhase((0, 180), (0, 0)), "phase.values"),
    (lambda: TabulatedPhase((0, 180), (1, 1), p12=(0, 0), p34=(0, 0)), "phase.p33"),
    (lambda: TabulatedPhase((0, 180), (1, 1), p12=(0, 0, 0), p33=(1, 1, 1), p34=(0, 0, 0)), "phase.p12"),
    (lambda: TabulatedPhase((0, 180), (1, 1), p12=(0, 0), p33=(1, 1), p34=(0, float("nan"))), "phase.p34"),
    (lambda: TabulatedPhase((0, 180), (1, 1), p12=(0, 0), p33=(1, -1.01), p34=(0, 0)), "phase.p33"),
    (lambda: TabulatedPhase((0, 180), (1, 1), p12=(0, 0.8), p33=(1, 0.8), p34=(0, 0)), "phase.p12"),
    (lambda: TabulatedPhase((0, 180), (1, 1), p12="0 0", p33=(1, 1), p34=(0, 0)), "phase.p12"),
    (lambda: phase_from_dict({"type": "tabulated", "angles": [0, 180], "values": [1, 1], "p12": [0, 0],
                              "p33": [1, 1], "p34": [0, True]}), "phase.p34"),
    (lambda: phase_from_dict({"type": "henyey_greenstein", "g": 1.2}), "phase.g"),
    (lambda: phase_from_dict({"type": "mie"}), "phase.type"),
    (lambda: phase_from_dict({"g": 0.5}), "phase.type"),
    (lambda: phase_from_dict({"type": "henyey_greenstein"}), "phase"),
    (lambda: phase_from_dict({"type": "isotropic", "g": 0.5}), "phase.g"),
    (lambda: phase_from_dict("isotropic"), "phase"),
])
def test_bad_input_names_the_field(make, field):
    with pytest.raises(InputError) as error:
        make()
    assert error.value.field == field


def test_bad_g_message():
    with pytest.raises(InputError, match=r"phase.g = 1.2: must lie in \(-1, 1\)"):
        phase_from_dict({"type": "henyey_greenstein", "g": 1.2})
