from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from dataclasses import replace

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

from skyref.atmosphere.atmosphere import Atmosphere, Constituent
from skyref.atmosphere.coefficients import ConstantCoefficient
from skyref.atmosphere.density import ConstantDensity, ExponentialDensity, LayeredDensity
from skyref.atmosphere.phase import (CornetteShanks, HenyeyGreenstein, IsotropicPhase, RayleighPhase,
                                     TabulatedPhase)
from skyref.atmosphere.presets import load_atmosphere
from skyref.atmosphere.spectrum import RGB_WAVELENGTHS
from skyref.errors import InputError
from skyref.plugins import phase as phase_plugin
from skyref.plugins.jit_atmosphere import JitAtmosphere
from skyref.plugins.phase import MixturePhase, jit_lobe, phase_dict, register_phase

#: Observer altitude of most scenes here (m): positions are p = (0, 0, h − H_OBS).
H_OBS = 200.0
#: A tilted incident direction (Mitsuba's wi, pointing back along the incoming ray).
WI = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
#: Relative float32 tolerance of Φ and the pdf (a few ulp through sqrt, powers, sums).
RTOL = 3e-6

TABLE = TabulatedPhase(
    angles=(0.0, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 40.0, 60.0, 90.0, 120.0, 150.0, 170.0, 180.0),
    values=(90.0, 80.0, 60.0, 40.0, 20.0, 8.0, 3.0, 1.2, 0.4, 0.15, 0.05, 0.0, 0.0, 0.03, 0.06))
LOBES = {
    "isotropic": IsotropicPhase(),
    "rayleigh": RayleighPhase(),
    "rayleigh_depolarised": RayleighPhase(depolarisation=0.0279),
    "hg_0": HenyeyGreenstein(0.0),
    "hg_0.8": HenyeyGreenstein(0.8),
    "hg_-0.3": HenyeyGreenstein(-0.3),
    "hg_0.001": HenyeyGreenstein(1e-3),
    "cornette_shanks_0.6": CornetteShanks(0.6),
    "tabulated": TABLE,
}


@pytest.fixture(scope="module", autouse=True)
def rgb():
    mi.set_variant("llvm_ad_rgb")
    register_phase()


def earth(aerosol_phase=None, rayleigh_phase=None) -> Atmosphere:
    """earth-bruneton (Rayleigh + aerosol + absorbing ozone) with the phases replaced."""
    atmosphere = load_atmosphere("earth-bruneton")
    rayleigh, aerosol, ozone = atmosphere.constituents
    rayleigh = replace(rayleigh, phase=rayleigh_phase or rayleigh.phase)
    aerosol = replace(aerosol, phase=aerosol_phase or aerosol.phase)
    return replace(atmosphere, constituents=(rayleigh, aerosol, ozone))


def load(atmosphere: Atmosphere, observer_altitude: float = H_OBS):
    return mi.load_dict(phase_dict(atmosphere, observer_altitude))


def interactions(n: int, altitude: float, wi=WI, observer_altitude: float = H_OBS) -> mi.MediumInteraction3f:
    mei = dr.zeros(mi.MediumInteraction3f, n)
    mei.wi = mi.Vector3f(*(float(c) for c in wi))
    mei.sh_frame = mi.Frame3f(mei.wi)
    mei.p = mi.Point3f(0.0, 0.0, altitude - observer_altitude)
    return mei


def directions(mu: np.ndarray, wi=WI, phi: float = 0.7) -> mi.Vector3f:
    """Directions wo with dot(−wi, wo) = μ."""
    sin = np.sqrt(np.maximum(1 - mu * mu, 0))
    local = mi.Vector3f(mi.Float(sin * np.cos(phi)), mi.Float(sin * np.sin(phi)), mi.Float(mu))
    return mi.Frame3f(mi.Vector3f(*(-float(c) for c in wi))).to_world(local)


def mu_of(wo: mi.Vector3f, wi=WI) -> np.ndarray:
    """dot(−wi, wo) in float64 of the float32 directions."""
    return -np.asarray(wo, dtype=np.float64).T @ np.asarray(np.float32(wi), dtype=np.float64)


def numpy_mixture(atmosphere: Atmosphere, altitude: float, mu: np.ndarray, wavelengths=RGB_WAVELENGTHS):
    """float64 reference: value (len(mu), channels), pdf (len(mu),) and weights (c, channels)."""
    scattering = [c for c in atmosphere.constituents if c.phase is not None]
    beta = np.array([c.scattering_coefficient(altitude, np.array(wavelengths)) for c in scattering])
    weights = beta / beta.sum(axis=0)
    value = sum(w[None, :] * c.phase(mu)[:, None] for w, c in zip(weights, scattering))
    pdf = sum(w.mean() * c.phase.pdf(mu) for w, c in zip(weights, scattering))
    return value, pdf, weights


def as_numpy(spectrum) -> np.ndarray:
    return np.asarray(spectrum, dtype=np.float64).T


def test_registration_is_idempotent_and_builds_the_plugin():
    register_phase()
    phase = load(earth())
    assert isinstance(phase, phase_plugin.AtmospherePhase)
    assert phase.flags() == mi.PhaseFunctionFlags.Anisotropic
    assert "rayleigh" in str(phase) and "aerosol" in str(phase) and "ozone" not in str(phase)


def test_a_medium_dict_can_nest_the_phase_dict():
    medium = mi.load_dict({"type": "homogeneous", "sigma_t": 1.0, "albedo": 0.5, "phase": phase_dict(earth())})
    assert isinstance(medium.phase_function(), phase_plugin.AtmospherePhase)


@pytest.mark.parametrize("name", LOBES)
def test_drjit_lobes_equal_the_numpy_phase_functions(name):
    phase = LOBES[name]
    lobe = jit_lobe(phase)
    mu = np.concatenate([np.linspace(-1, 1, 4001), 1 - np.geomspace(1e-7, 1e-1, 200), [-1, 1]])
    mu = np.float32(mu).astype(np.float64)
    np.testing.assert_allclose(np.asarray(lobe.value(mi.Float(mu))), phase(mu), rtol=RTOL, atol=0)
    np.testing.assert_allclose(np.asarray(lobe.pdf(mi.Float(mu))), phase.pdf(mu), rtol=RTOL, atol=0)


@pytest.mark.parametrize("name", LOBES)
def test_drjit_sampling_inverts_like_the_numpy_phase_functions(name):
    phase = LOBES[name]
    u = np.float32(np.concatenate([np.linspace(0, 1, 2001, endpoint=False), 1 - np.geomspace(1e-7, 1e-2, 50)]))
    u = u.astype(np.float64)
    mu = np.asarray(jit_lobe(phase).cosine(mi.Float(u)), dtype=np.float64)
    expected, _ = phase.sample(u)
    np.testing.assert_allclose(mu, expected, rtol=0, atol=2e-6)
    assert np.all(np.abs(mu) <= 1)


@pytest.mark.parametrize("altitude", [0.0, 1200.0, 8000.0, 30000.0])
def test_eval_pdf_equals_the_numpy_mixture(altitude):
    atmosphere = earth(CornetteShanks(0.6), RayleighPhase(0.0279))
    phase = load(atmosphere)
    mu = np.float32(np.linspace(-1, 1, 1001)).astype(np.float64)
    # wi = +z makes dot(−wi, wo) = −wo.z exact, so both sides see the same μ.
    wi = np.array([0.0, 0.0, 1.0])
    value, pdf = phase.eval_pdf(mi.PhaseFunctionContext(), interactions(mu.size, altitude, wi), directions(mu, wi))
    expected_value, expected_pdf, weights = numpy_mixture(atmosphere, altitude, mu)
    np.testing.assert_allclose(as_numpy(value), expected_value, rtol=RTOL * 3, atol=0)
    np.testing.assert_allclose(np.asarray(pdf), expected_pdf, rtol=RTOL * 3, atol=0)
    jit_weights = [as_numpy(w)[0] for w in phase.weights(interactions(1, altitude, wi))]
    np.testing.assert_allclose(jit_weights, weights, rtol=1e-5, atol=1e-12)


def test_the_aerosol_share_falls_with_altitude_and_the_rayleigh_share_with_wavelength():
    phase = load(earth())
    shares = np.array([as_numpy(phase.weights(interactions(1, h))[1])[0] for h in (0.0, 1200.0, 8000.0)])
    assert np.all(np.diff(shares, axis=0) < 0)
    rayleigh = as_numpy(phase.weights(interactions(1, 0.0))[0])[0]
    assert rayleigh[2] > rayleigh[1] > rayleigh[0]  # 440 nm > 550 nm > 680 nm


def sphere_integrals(phase, altitude: float, breakpoints: np.ndarray) -> tuple[np.ndarray, float]:
    """(∫ value dω per channel, ∫ pdf dω) by composite 8-point Gauss–Legendre over μ."""
    x, w = np.polynomial.legendre.leggauss(8)
    breakpoints = np.unique(np.concatenate([np.linspace(-1, 1, 257), breakpoints]))
    a, b = breakpoints[:-1, None], breakpoints[1:, None]
    mu = ((a + b) / 2 + (b - a) / 2 * x).ravel()
    weights = ((b - a) / 2 * w).ravel() * 2 * np.pi
    value, pdf = phase.eval_pdf(mi.PhaseFunctionContext(), interactions(mu.size, altitude), directions(mu))
    return weights @ as_numpy(value), float(weights @ np.asarray(pdf))


@pytest.mark.parametrize("aerosol", [HenyeyGreenstein(0.8), HenyeyGreenstein(-0.3), CornetteShanks(0.7), TABLE],
                         ids=["hg_0.8", "hg_-0.3", "cornette_shanks", "tabulated"])
def test_value_and_pdf_integrate_to_one_over_the_sphere(aerosol):
    phase = load(earth(aerosol, RayleighPhase(0.0279)))
    nodes = TABLE._table[0] if aerosol is TABLE else np.array([])
    for altitude in (0.0, 3000.0):
        value, pdf = sphere_integrals(phase, altitude, nodes)
        np.testing.assert_allclose(value, 1.0, rtol=0, atol=2e-6)
        assert pdf == pytest.approx(1.0, abs=2e-6)


def test_g_above_zero_is_forward_scattering_as_in_mitsubas_hg():
    g = 0.6
    phase = load(earth(HenyeyGreenstein(g)))
    hg_only = load(Atmosphere("hg", 6.36e6, 6.42e6, 0.0, (
        Constituent("aerosol", ExponentialDensity(1200.0), ConstantCoefficient(1e-5), phase=HenyeyGreenstein(g)),)))
    hg = mi.load_dict({"type": "hg", "g": g})
    rng = np.random.default_rng(1)
    wo = rng.normal(size=(3, 500))
    wo = mi.Vector3f(wo / np.linalg.norm(wo, axis=0))
    ctx, mei = mi.PhaseFunctionContext(), interactions(500, 0.0)
    ours, theirs = hg_only.eval_pdf(ctx, mei, wo), hg.eval_pdf(ctx, mei, wo)
    np.testing.assert_allclose(as_numpy(ours[0]), as_numpy(theirs[0]), rtol=1e-5)
    np.testing.assert_allclose(np.asarray(ours[1]), np.asarray(theirs[1]), rtol=1e-5)
    for plugin, ratio in ((hg_only, 60), (phase, 1.5)):
        # HG alone: Φ(1)/Φ(−1) = ((1+g)/(1−g))³ = 64; the mixture with Rayleigh less so.
        forward, backward = (as_numpy(plugin.eval_pdf(ctx, interactions(1, 0.0),
                                                      mi.Vector3f(*(float(c) for c in s * WI)))[0])
                             for s in (-1, 1))
        assert np.all(forward > ratio * backward)


@pytest.fixture(scope="module")
def samples():
    """Samples of the earth-like phase at 500 m: the draws, and what sample and eval_pdf return."""
    phase, n = load(earth()), 1 << 16
    rng = np.random.default_rng(7)
    u = rng.random((3, n))
    ctx, mei = mi.PhaseFunctionContext(), interactions(n, 500.0)
    wo, weight, pdf = phase.sample(ctx, mei, mi.Float(u[0]), mi.Point2f(mi.Float(u[1]), mi.Float(u[2])))
    value, eval_pdf = phase.eval_pdf(ctx, mei, wo)
    return {key: np.asarray(v, dtype=np.float64) for key, v in
            dict(u=u, wo=wo, weight=weight, pdf=pdf, value=value, eval_pdf=eval_pdf).items()}


def test_sample_returns_value_over_pdf_as_eval_pdf_gives_them(samples):
    np.testing.assert_allclose(np.linalg.norm(samples["wo"], axis=0), 1.0, atol=1e-6)
    assert np.all(samples["pdf"] > 0)
    np.testing.assert_allclose(samples["pdf"], samples["eval_pdf"], rtol=2e-5)
    np.testing.assert_allclose(samples["weight"], samples["value"] / samples["eval_pdf"], rtol=2e-5)


def test_the_mean_sample_weight_is_the_integral_of_the_value(samples):
    # E[value/pdf] = ∫ value dω = 1 per channel, within 5 standard errors.
    weight = samples["weight"]
    error = weight.std(axis=1, ddof=1) / np.sqrt(weight.shape[1])
    assert np.all(error > 0)
    assert np.all(np.abs(weight.mean(axis=1) - 1) < 5 * error)


def test_the_sampled_component_follows_the_channel_mean_weights(samples):
    # At sample2.x = u the Rayleigh and the HG draws differ; which one came out must
    # match sample1 < w̄_rayleigh.
    phase = load(earth())
    rayleigh = float(as_numpy(phase.weights(interactions(1, 500.0))[0]).mean())
    mu = mu_of(mi.Vector3f(samples["wo"]))
    u = samples["u"]
    rayleigh_mu, _ = RayleighPhase().sample(u[1])
    hg_mu, _ = HenyeyGreenstein(0.8).sample(u[1])
    distinct = np.abs(rayleigh_mu - hg_mu) > 1e-3
    chose_rayleigh = np.abs(mu - rayleigh_mu) < np.abs(mu - hg_mu)
    np.testing.assert_array_equal(chose_rayleigh[distinct], (u[0] < rayleigh)[distinct])


def chi2_functions(phase, altitude: float, wrong_pdf=None):
    """sample_func / pdf_func for mitsuba.chi2 with mei.p at ``altitude`` and mei.wi = WI
    (mitsuba.chi2.PhaseFunctionAdapter puts every query at the origin)."""
    ctx = mi.PhaseFunctionContext()

    def sample_func(sample):
        wo, _, pdf = phase.sample(ctx, interactions(dr.width(sample), altitude), sample[0],
                                  mi.Point2f(sample[1], sample[2]))
        return wo, dr.select(pdf > 0, 1.0, 0.0)

    def pdf_func(wo):
        mei = interactions(dr.width(wo), altitude)
        if wrong_pdf is not None:
            return wrong_pdf(dr.dot(-mei.wi, wo))
        return phase.eval_pdf(ctx, mei, wo)[1]

    return sample_func, pdf_func


def chi2_test(phase, altitude: float, wrong_pdf=None, sample_count: int = 1_000_000):
    from mitsuba.chi2 import ChiSquareTest, SphericalDomain

    sample_func, pdf_func = chi2_functions(phase, altitude, wrong_pdf)
    test = ChiSquareTest(domain=SphericalDomain(), sample_func=sample_func, pdf_func=pdf_func,
                         sample_dim=3, sample_count=sample_count, res=101)
    return test.run(quiet=True), test.messages


@pytest.mark.parametrize("g", [0.0, 0.5, 0.8, -0.3])
@pytest.mark.parametrize("altitude", [0.0, 1200.0, 8000.0, 30000.0])
def test_chi2_sampling_matches_the_pdf(altitude, g):
    passed, messages = chi2_test(load(earth(HenyeyGreenstein(g), RayleighPhase(0.0279))), altitude)
    assert passed, messages


@pytest.mark.parametrize("aerosol", [CornetteShanks(0.7), TABLE], ids=["cornette_shanks", "tabulated"])
def test_chi2_of_the_other_aerosol_phase_functions(aerosol):
    passed, messages = chi2_test(load(earth(aerosol)), 500.0)
    assert passed, messages


def test_chi2_rejects_a_wrong_pdf():
    # The Rayleigh-only pdf ignores the aerosol's forward peak (w̄ ≈ 0.25 at the ground).
    passed, _ = chi2_test(load(earth(HenyeyGreenstein(0.8))), 0.0, wrong_pdf=jit_lobe(RayleighPhase()).pdf)
    assert not passed


def test_equal_weights_where_nothing_scatters():
    layer = LayeredDensity((0.0, 1000.0), (1.0, 0.0))
    atmosphere = Atmosphere("layer", 6.36e6, 6.42e6, 0.0, (
        Constituent("air", layer, ConstantCoefficient(1e-5), phase=RayleighPhase()),
        Constituent("haze", layer, ConstantCoefficient(3e-5), phase=HenyeyGreenstein(0.7))))
    phase = load(atmosphere, 0.0)
    low = [as_numpy(w)[0] for w in phase.weights(interactions(1, 500.0, observer_altitude=0.0))]
    high = [as_numpy(w)[0] for w in phase.weights(interactions(1, 5000.0, observer_altitude=0.0))]
    np.testing.assert_allclose(low, [[0.25] * 3, [0.75] * 3], rtol=1e-6)
    np.testing.assert_allclose(high, [[0.5] * 3, [0.5] * 3], rtol=0)
    mu = np.float32(np.linspace(-1, 1, 101)).astype(np.float64)
    wi = np.array([0.0, 0.0, 1.0])
    value, pdf = phase.eval_pdf(mi.PhaseFunctionContext(), interactions(mu.size, 5000.0, wi, 0.0), directions(mu, wi))
    expected = 0.5 * RayleighPhase()(mu) + 0.5 * HenyeyGreenstein(0.7)(mu)
    np.testing.assert_allclose(np.asarray(pdf), expected, rtol=RTOL)
    np.testing.assert_allclose(as_numpy(value), expected[:, None] * np.ones(3), rtol=RTOL)


def test_an_atmosphere_without_scatterers_scatters_isotropically():
    atmosphere = Atmosphere("dark", 6.36e6, 6.42e6, 0.0, (
        Constituent("soot", ExponentialDensity(8000.0), absorption=ConstantCoefficient(1e-5)),))
    phase = load(atmosphere)
    assert phase.flags() == mi.PhaseFunctionFlags.Isotropic
    ctx, mei = mi.PhaseFunctionContext(), interactions(8, 0.0)
    wo, weight, pdf = phase.sample(ctx, mei, mi.Float(np.linspace(0, 0.9, 8)), mi.Point2f(0.3, 0.6))
    np.testing.assert_allclose(as_numpy(weight), 1.0, rtol=1e-6)
    np.testing.assert_allclose(np.asarray(pdf), 1 / (4 * np.pi), rtol=1e-6)


def test_a_scattering_constituent_without_a_phase_function_is_refused():
    atmosphere = Atmosphere("bad", 6.36e6, 6.42e6, 0.0, (
        Constituent("air", ExponentialDensity(8000.0), ConstantCoefficient(1e-5)),))
    with pytest.raises(InputError, match="phase"):
        MixturePhase(JitAtmosphere(atmosphere, 0.0))


def medium_ball(phase: dict) -> mi.Scene:
    """A unit ball of homogeneous medium with ``phase``, lit by a sun and a constant sky."""
    look = mi.ScalarTransform4f().look_at([0, -4, 0.3], [0, 0, 0], [0, 0, 1])
    return mi.load_dict({
        "type": "scene",
        "sensor": {"type": "perspective", "fov": 40, "to_world": look,
                   "film": {"type": "hdrfilm", "width": 16, "height": 16, "pixel_format": "rgb"},
                   "sampler": {"type": "independent"}},
        "sun": {"type": "directional", "direction": [0.3, 0.8, -0.5], "irradiance": 1.0},
        "sky": {"type": "constant", "radiance": 0.2},
        "ball": {"type": "sphere", "bsdf": {"type": "null"},
                 "interior": {"type": "homogeneous", "sigma_t": 1.0, "albedo": 0.9, "phase": phase}}})


def pass_means(scene: mi.Scene, integrator: str, passes: int = 6) -> tuple[float, float]:
    """Mean image value over independent passes and its standard error."""
    renderer = mi.load_dict({"type": integrator, "max_depth": 8})
    means = [float(np.mean(mi.render(scene, integrator=renderer, seed=seed, spp=128))) for seed in range(passes)]
    return float(np.mean(means)), float(np.std(means, ddof=1) / np.sqrt(passes))


@pytest.mark.parametrize("integrator", ["volpath", "volpathmis"])
def test_volpath_renders_the_mixture_as_mitsubas_blendphase(integrator):
    # Constant densities and grey coefficients make the weights constant (0.7 Rayleigh,
    # 0.3 HG), which Mitsuba's blendphase can express; volpathmis also uses eval_pdf.
    atmosphere = Atmosphere("grey", 6.36e6, 6.42e6, 0.0, (
        Constituent("air", ConstantDensity(), ConstantCoefficient(0.7), phase=RayleighPhase()),
        Constituent("haze", ConstantDensity(), ConstantCoefficient(0.3), phase=HenyeyGreenstein(0.7))))

    def blend(weight):
        return {"type": "blendphase", "weight": weight, "a": {"type": "rayleigh"}, "b": {"type": "hg", "g": 0.7}}

    ours, ours_error = pass_means(medium_ball(phase_dict(atmosphere)), integrator)
    theirs, theirs_error = pass_means(medium_ball(blend(0.3)), integrator)
    rayleigh, rayleigh_error = pass_means(medium_ball(blend(0.0)), integrator)
    assert abs(ours - theirs) < 5 * np.hypot(ours_error, theirs_error)
    assert abs(ours - rayleigh) > 5 * np.hypot(ours_error, rayleigh_error)  # the comparison has power


SPECTRAL_CHECK = textwrap.dedent("""
    import json
    import drjit as dr, mitsuba as mi, numpy as np
    mi.set_variant("llvm_ad_spectral")
    from mitsuba.chi2 import ChiSquareTest, SphericalDomain
    from skyref.atmosphere.presets import load_atmosphere
    from skyref.plugins.phase import phase_dict, register_phase
    register_phase()
    atmosphere = load_atmosphere("earth-bruneton")
    phase = mi.load_dict(phase_dict(atmosphere, 0.0))
    wavelengths = [440.0, 550.0, 680.0, 500.0]

    def interactions(n):
        mei = dr.zeros(mi.MediumInteraction3f, n)
        mei.wi = mi.Vector3f(0, 0, 1)
        mei.p = mi.Point3f(0, 0, 300.0)
        mei.wavelengths = mi.UnpolarizedSpectrum(wavelengths)
        return mei

    ctx = mi.PhaseFunctionContext()
    mu = np.linspace(-1, 1, 41)
    wo = mi.Vector3f(mi.Float(np.sqrt(1 - mu * mu)), 0.0, mi.Float(-mu))
    value, pdf = phase.eval_pdf(ctx, interactions(mu.size), wo)
    u = np.random.default_rng(3).random((3, 4096))
    wo_s, weight, pdf_s = phase.sample(ctx, interactions(4096), mi.Float(u[0]),
                                       mi.Point2f(mi.Float(u[1]), mi.Float(u[2])))
    value_s, pdf_e = phase.eval_pdf(ctx, interactions(4096), wo_s)

    def sample_func(s):
        wo, _, p = phase.sample(ctx, interactions(dr.width(s)), s[0], mi.Point2f(s[1], s[2]))
        return wo, dr.select(p > 0, 1.0, 0.0)

    def pdf_func(w):
        return phase.eval_pdf(ctx, interactions(dr.width(w)), w)[1]

    chi2 = ChiSquareTest(domain=SphericalDomain(), sample_func=sample_func, pdf_func=pdf_func,
                         sample_dim=3, sample_count=200_000, res=41)
    print(json.dumps({
        "weights": [np.asarray(w).ravel().tolist() for w in phase.weights(interactions(1))],
        "value": np.asarray(value).tolist(), "pdf": np.asarray(pdf).tolist(),
        "weight": np.asarray(weight).tolist(), "ratio": (np.asarray(value_s) / np.asarray(pdf_e)).tolist(),
        "chi2": bool(chi2.run(quiet=True))}))
""")


def test_spectral_variant_weights_follow_the_sampled_wavelengths():
    run = subprocess.run([sys.executable, "-c", SPECTRAL_CHECK], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout.strip().splitlines()[-1])
    wavelengths = [440.0, 550.0, 680.0, 500.0]
    mu = np.linspace(-1, 1, 41)
    expected_value, expected_pdf, weights = numpy_mixture(load_atmosphere("earth-bruneton"), 300.0, mu, wavelengths)
    rayleigh = np.array(result["weights"][0])
    np.testing.assert_allclose(np.array(result["weights"]), weights, rtol=1e-5)
    assert rayleigh[0] > rayleigh[3] > rayleigh[1] > rayleigh[2]  # 440 > 500 > 550 > 680 nm
    np.testing.assert_allclose(np.array(result["value"]).T, expected_value, rtol=1e-5)
    np.testing.assert_allclose(result["pdf"], expected_pdf, rtol=1e-5)
    np.testing.assert_allclose(result["weight"], result["ratio"], rtol=2e-5)
    assert result["chi2"]
