"""A density profile and a phase function added in one place reach every path (issue 16). Each is
one class defined here: the profile loads from an atmosphere TOML, integrates in numpy (optical
depth, a sun model), evaluates in the Mitsuba medium plugin and cuts the fast integrator's
quadrature at its own levels; the phase function loads, is normalised in numpy and evaluates and
samples in the Mitsuba phase plugin."""

import math
from dataclasses import dataclass

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import erf

from skyref.atmosphere.density import PROFILES, DensityProfile
from skyref.atmosphere.models.sun_transmittance import CHAPMAN_MODEL
from skyref.atmosphere.optical_depth import column, sun_transmittance
from skyref.atmosphere.phase import INV_FOUR_PI, PHASES, PhaseFunction
from skyref.atmosphere.presets import atmosphere_from_toml, atmosphere_to_toml
from skyref.atmosphere.spectrum import RGB_WAVELENGTHS
from skyref.plugins import use_mode
from skyref.plugins.fast import FastCore, altitude_levels
from skyref.plugins.jit_atmosphere import JitAtmosphere, atmosphere_property
from skyref.plugins.phase import phase_dict
from skyref.scenes.case import Case


def define_types() -> tuple[type, type]:
    """The new types, one class each: defining them registers their TOML types (inside a function,
    so that only the tests here see them)."""

    @dataclass(frozen=True)
    class GaussianLayer(DensityProfile, kind="test_gaussian"):
        """ρ(h) = exp(−x²/2), x = (h − c)/w: a layer centred at c (m) of width w (m)."""

        centre: float
        width: float

        def rho(self, xp, h):
            x = (h - self.centre) / self.width
            return xp.exp(-0.5 * x * x)

        @property
        def peak(self) -> float:
            return 1.0 if self.centre >= 0 else math.exp(-0.5 * (self.centre / self.width) ** 2)

        def levels(self, top: float) -> tuple[float, ...]:
            """Every width from c − 3w to c + 3w: ρ falls by e^{-4} over the outer ones."""
            return tuple(h for k in range(-3, 4) if 0 < (h := self.centre + k * self.width) < top)

    @dataclass(frozen=True)
    class LinearPhase(PhaseFunction, kind="test_linear"):
        """Φ(μ) = (1 + bμ)/(4π), |b| ≤ 1, sampled from the isotropic μ = 2u − 1 (pdf 1/(4π))."""

        b: float

        def value(self, xp, mu):
            return INV_FOUR_PI * (1 + self.b * mu)

        def cosine(self, xp, u):
            return 2 * u - 1

        def sampling_pdf(self, xp, mu):
            return xp.full(mu, INV_FOUR_PI)

        @property
        def mean_cosine(self) -> float:
            return self.b / 3

    return GaussianLayer, LinearPhase


TOML = """
name = "gaussian-test"
[planet]
ground_radius = 6360000.0
top_radius = 6420000.0
ground_albedo = 0.0
[[constituents]]
name = "dust"
density = { type = "test_gaussian", centre = 20000.0, width = 3000.0 }
scattering = { type = "constant", value = 2e-5 }
absorption = { type = "constant", value = 1e-5 }
phase = { type = "test_linear", b = 0.5 }
"""
BETA_T = 3e-5


@pytest.fixture(scope="module")
def types():
    """(GaussianLayer, LinearPhase), registered for this module's tests only."""
    gaussian, linear = define_types()
    yield gaussian, linear
    PROFILES.pop(gaussian.kind)
    PHASES.pop(linear.kind)


@pytest.fixture(scope="module")
def atmosphere(types):
    return atmosphere_from_toml(TOML)


@pytest.fixture(scope="module")
def layer(types):
    return types[0](20e3, 3e3)


def test_the_toml_loader_takes_the_new_types(atmosphere, types, layer):
    assert atmosphere.constituents[0].density == layer
    assert atmosphere.constituents[0].phase == types[1](0.5)
    assert atmosphere_from_toml(atmosphere_to_toml(atmosphere)) == atmosphere


def test_numpy_optical_depth_and_a_sun_model_use_the_profile(atmosphere, layer):
    top = atmosphere.thickness
    edges = np.array([-layer.centre, top - layer.centre]) / (layer.width * math.sqrt(2))
    exact = layer.width * math.sqrt(math.pi / 2) * (erf(edges[1]) - erf(edges[0]))  # ∫_0^top ρ dh
    value, _ = column(layer, 0.0, 1.0, top, atmosphere.ground_radius)
    assert value == pytest.approx(exact, rel=1e-10)
    case = Case(atmosphere, math.radians(30.0), observer_altitude=0.0)
    expected = sun_transmittance(atmosphere, case.wavelengths, 0.0, 0.5)
    assert np.allclose(CHAPMAN_MODEL.sun_transmittance(case), expected, rtol=1e-5)  # a shell at its mean altitude: 2e-6


def test_the_medium_plugin_evaluates_the_profile(atmosphere, layer):
    use_mode("rgb")
    medium = mi.load_dict({"type": "skyref_atmosphere", "atmosphere": atmosphere_property(atmosphere),
                           "observer_altitude": 0.0})
    h = np.array([0.0, 10e3, 17e3, 20e3, 26e3, 50e3])
    mei = dr.zeros(mi.MediumInteraction3f, len(h))
    mei.p = mi.Point3f(np.zeros_like(h), np.zeros_like(h), h)  # straight up: z is the altitude
    _, _, sigma_t = medium.get_scattering_coefficients(mei)
    assert np.allclose(np.array(sigma_t)[1], BETA_T * layer(h), rtol=1e-5, atol=1e-18)
    assert np.allclose(np.array(medium.get_majorant(mei))[1], BETA_T * layer.peak, rtol=1e-6)


def test_the_fast_integrator_cuts_at_the_profiles_levels(atmosphere):
    use_mode("rgb")
    assert altitude_levels(atmosphere).tolist() == [0.0, 11e3, 14e3, 17e3, 20e3, 23e3, 26e3, 29e3, atmosphere.thickness]
    core = FastCore(JitAtmosphere(atmosphere, 2.0))
    mus = np.array([1.0, 0.2, 0.01, 0.0])
    d = mi.Vector3d(np.sqrt(1 - mus ** 2), np.zeros_like(mus), mus)
    q = mi.Vector3d(np.zeros_like(mus), np.zeros_like(mus), np.full_like(mus, core.r0))
    _, beta_t = core.betas(mi.UnpolarizedSpectrum(0.0))
    got = np.array(core.transmittance_along(q, d, beta_t)).T
    expected = np.array([sun_transmittance(atmosphere, np.array(RGB_WAVELENGTHS), 2.0, mu) for mu in mus])
    assert np.allclose(got, expected, rtol=1e-4, atol=1e-6)  # 3e-5; without the levels T is 3× off


def test_the_phase_plugin_evaluates_and_samples_the_phase_function(atmosphere):
    phase = atmosphere.constituents[0].phase
    assert 2 * math.pi * quad(phase, -1.0, 1.0)[0] == pytest.approx(1.0, rel=1e-12)
    use_mode("rgb")
    plugin = mi.load_dict(phase_dict(atmosphere, 0.0))
    mu = np.array([-1.0, -0.3, 0.0, 0.6, 1.0])
    mei = dr.zeros(mi.MediumInteraction3f, len(mu))
    mei.p = mi.Point3f(0.0, 0.0, 1e3)
    mei.wi = mi.Vector3f(0.0, 0.0, -1.0)  # travelling up: μ = wo·z
    wo = mi.Vector3f(np.sqrt(1 - mu ** 2), np.zeros_like(mu), mu)
    value, pdf = plugin.eval_pdf(mi.PhaseFunctionContext(), mei, wo)
    assert np.allclose(np.array(value)[1], phase(mu), rtol=1e-6)
    assert np.allclose(np.array(pdf), INV_FOUR_PI, rtol=1e-6)
    u = np.array([0.1, 0.5, 0.9])
    mei = dr.zeros(mi.MediumInteraction3f, len(u))
    mei.p, mei.wi = mi.Point3f(0.0, 0.0, 1e3), mi.Vector3f(0.0, 0.0, -1.0)
    wo, weight, _ = plugin.sample(mi.PhaseFunctionContext(), mei, mi.Float(0.5), mi.Point2f(u, 0.25))
    assert np.allclose(np.array(wo)[2], 2 * u - 1, atol=1e-6)
    assert np.allclose(np.array(weight)[1], 1 + 0.5 * (2 * u - 1), rtol=1e-5)  # Φ/pdf
