"""The stock route of a polarised Case (Mitsuba's ``volpath`` in ``llvm_ad_spectral_polarized``, nested in
``plugins.stokes``, with skyref's medium, phase plugin, ground, sun and sensors) against the fast
integrator's polarised estimate (plugins/fast.py), and the pieces that route adds."""

import dataclasses
import math

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

from skyref.atmosphere.atmosphere import Atmosphere, Constituent
from skyref.atmosphere.coefficients import ConstantCoefficient
from skyref.atmosphere.density import ExponentialDensity
from skyref.atmosphere.phase import HenyeyGreenstein, RayleighPhase
from skyref.atmosphere.stokes import basis_angle, meridian_basis, perpendicular, rotation_matrix, scattered_stokes
from skyref.errors import InputError
from skyref.plugins import use_mode
from skyref.scenes.case import Case, sun_direction
from skyref.scenes.render import render_case
from skyref.scenes.sky import atmosphere_medium, check_integrator, ground, integrator_dict, sky_scene

#: A grey atmosphere (plain volpath, without volpathmis's spectral MIS, converges slowly under chromatic
#: extinction: README, "stock"), thick enough that most camera rays scatter (vertical τ = 1 of depolarised
#: Rayleigh, 0.1 of a Henyey–Greenstein haze whose share falls with altitude), over a black ground (the
#: stock route's ground is trusted only black).
GREY = Atmosphere("grey-polarising", 6360e3, 6420e3, 0.0, (
    Constituent("air", ExponentialDensity(8e3), scattering=ConstantCoefficient(1.0 / 8e3), phase=RayleighPhase(0.03)),
    Constituent("haze", ExponentialDensity(1.2e3), scattering=ConstantCoefficient(0.1 / 1.2e3),
                phase=HenyeyGreenstein(0.7))))
#: (elevation, azimuth from the sun) of the views (degrees) for the sun at 25°: the first is 90° from the sun.
VIEWS = [(65, 180), (30, 90), (40, 240), (15, 30)]
SUN_ELEVATION = 25.0
#: Largest |difference|/combined standard error allowed (33 passes each, 32 degrees of freedom).
K = 4.5


@pytest.fixture(scope="module", autouse=True)
def variant_restored():
    """The variant of the tests before, restored after this module's polarised one."""
    previous = mi.variant()
    yield
    if previous is not None:
        mi.set_variant(previous)


def spectral_case() -> Case:
    """The polarised spectral Case of a ``directions`` camera of ``VIEWS``, the observer 2 m up."""
    directions = [sun_direction(math.radians(e), math.radians(a)).tolist() for e, a in VIEWS]
    camera = {"projection": "directions", "width": len(directions), "height": 1, "directions": directions}
    return Case(GREY, math.radians(SUN_ELEVATION), camera=camera, mode="spectral", polarized=True)


def stokes_of(rendered) -> tuple[np.ndarray, np.ndarray]:
    """(I, Q, U) of a render in Rec.709 and their standard errors, shape (views, 3 channels, 3 components)."""
    layers = [(rendered.radiance, rendered.stderr)] + [rendered.aovs[name] for name in ("S1", "S2")]
    return tuple(np.stack([layer[k][0] for layer in layers], axis=-1) for k in (0, 1))


@pytest.fixture(scope="module")
def renders():
    """(fast, volpath) renders of the spectral polarised Case, double scattering (max_depth 3)."""
    case = spectral_case()
    fast = render_case(case, 16384, "fast", max_depth=3, pass_spp=512, seed=1)
    volpath = render_case(case, 65536, "volpath", max_depth=3, pass_spp=2048, seed=2)
    return fast, volpath


def z_scores(fast, volpath) -> np.ndarray:
    """(fast − volpath)/√(σf² + σv²) of I, Q, U, shape (views, channels, 3)."""
    (f, ef), (v, ev) = stokes_of(fast), stokes_of(volpath)
    return (f - v) / np.hypot(ef, ev)


def relative_bias_z(fast_stokes, fast_error, volpath_stokes, volpath_error, component: int) -> float:
    """The relative bias b of fast over volpath in one Stokes component, fitted over the views (G channel)
    as fast − volpath = b·volpath by weighted least squares, over its standard error (the views are
    independent pixels; the channels of one pixel share their paths, so only one is used)."""
    f, v, s = (x[:, 1, component] for x in (fast_stokes, volpath_stokes, np.hypot(fast_error, volpath_error)))
    return float(np.sum((f - v) * v / s ** 2) / np.sqrt(np.sum((v / s) ** 2)))


def test_volpath_and_fast_agree_on_i_q_u(renders):
    """Every view, channel and component within K combined standard errors, and no relative bias of I or Q
    beyond K of its own: both routes refer Q and U to the same meridian."""
    fast, volpath = renders
    z = z_scores(fast, volpath)
    assert np.all(np.abs(z) < K), np.round(z, 2)
    (f, ef), (v, ev) = stokes_of(fast), stokes_of(volpath)
    for component in (0, 1):                                             # I and Q
        assert abs(relative_bias_z(f, ef, v, ev, component)) < K
    dolp = np.hypot(v[0, :, 1], v[0, :, 2]) / v[0, :, 0]
    assert np.all(dolp > 0.6), dolp                                      # 90° from the sun: strongly polarised


def test_the_comparison_sees_a_two_percent_bias_and_a_sign(renders):
    """The comparison has power: fast's I or Q made 2 % larger, or Q of the other sign, fails it."""
    fast, volpath = renders
    (f, ef), (v, ev) = stokes_of(fast), stokes_of(volpath)
    for component in (0, 1):                                             # I or Q 2 % too large
        scaled = f.copy()
        scaled[..., component] *= 1.02
        assert abs(relative_bias_z(scaled, ef, v, ev, component)) > K
    flipped = f.copy()
    flipped[..., 1] *= -1
    assert np.max(np.abs((flipped - v) / np.hypot(ef, ev))) > K


def test_neither_route_makes_circular_polarisation(renders):
    """V = 0: the phase matrices here have P34 = 0, so no path turns linear polarisation circular."""
    for rendered in renders:
        mean, _ = rendered.aovs["S3"]
        assert np.all(np.abs(mean) <= 1e-6 * np.abs(rendered.radiance)), mean


def test_the_phase_plugin_returns_the_mixtures_mueller_matrix_in_mitsubas_frames():
    """eval_pdf's value is Σ_c w_c L(α_out) F_c L(α_in) from Mitsuba's stokes_basis(−wo) to stokes_basis(wi)
    (``atmosphere.stokes.perpendicular``, tested against it), the numpy ``scattered_stokes`` of each
    constituent weighted by its share of βsc at the point; sample's weight is that over the pdf."""
    use_mode("spectral", polarized=True)
    altitude, wavelengths = 900.0, [450.0, 520.0, 610.0, 700.0]
    phase = atmosphere_medium(dataclasses.replace(spectral_case(), observer_altitude=0.0)).phase_function()
    n = 64
    rng = np.random.default_rng(7)
    wi, wo = (v / np.linalg.norm(v, axis=1, keepdims=True) for v in rng.normal(size=(2, n, 3)))
    mei = dr.zeros(mi.MediumInteraction3f, n)
    mei.wi = mi.Vector3f(*(mi.Float(c) for c in wi.T))
    mei.p = mi.Point3f(0.0, 0.0, altitude)
    mei.wavelengths = mi.UnpolarizedSpectrum(wavelengths)
    ctx = mi.PhaseFunctionContext()
    value, pdf = phase.eval_pdf(ctx, mei, mi.Vector3f(*(mi.Float(c) for c in wo.T)))
    ours = np.array([[np.asarray(value[i][j])[0] for j in range(4)] for i in range(4)])   # first wavelength
    betas = np.array([c.scattering_coefficient(np.array([altitude]), 500.0).ravel()[0] for c in GREY.constituents])
    d_in, d_out = -wo, wi
    columns = [sum(beta / betas.sum() * scattered_stokes(c.phase, d_in, perpendicular(d_in), d_out,
                                                         perpendicular(d_out), np.eye(4)[j])
                   for beta, c in zip(betas, GREY.constituents)) for j in range(4)]
    expected = np.stack(columns, axis=-1)                                # (n, 4, 4)
    np.testing.assert_allclose(np.moveaxis(ours, -1, 0), expected, rtol=1e-4, atol=1e-6)
    u = rng.random((3, n))
    wo_s, weight, pdf_s = phase.sample(ctx, mei, mi.Float(u[0]), mi.Point2f(mi.Float(u[1]), mi.Float(u[2])))
    value_s, _ = phase.eval_pdf(ctx, mei, wo_s)
    for i in range(4):
        for j in range(4):
            np.testing.assert_allclose(np.asarray(weight[i][j] * pdf_s), np.asarray(value_s[i][j]), rtol=1e-4,
                                       atol=1e-7)


def test_the_stokes_wrapper_refers_mitsubas_frame_to_the_meridian():
    from skyref.plugins.stokes import meridian_stokes

    use_mode("spectral", polarized=True)
    d = np.array([[0.3, -0.5, 0.8], [0.9, 0.1, -0.2], [0.0, 0.6, 0.8]])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    stokes = np.array([1.0, 0.3, -0.4, 0.1])
    path = dr.zeros(mi.Spectrum, len(d))
    for i in range(4):
        path[i][0] = mi.UnpolarizedSpectrum(stokes[i])
    ours = np.array([np.asarray(s)[0] for s in meridian_stokes(path, mi.Vector3f(*(mi.Float(c) for c in d.T)))]).T
    alpha = basis_angle(-d, perpendicular(-d), meridian_basis(-d))
    np.testing.assert_allclose(ours, rotation_matrix(alpha) @ stokes, atol=1e-6)


def test_a_polarised_case_needs_fast_or_volpath_in_spectral_mode():
    case = spectral_case()
    for name in ("fast", "volpath"):
        check_integrator(case, name)
    for name in ("volpathmis", "fast-density"):
        with pytest.raises(InputError, match="polarised Case needs the fast integrator"):
            check_integrator(case, name)
    with pytest.raises(InputError, match="needs --mode spectral"):
        check_integrator(dataclasses.replace(case, mode="rgb"), "volpath")
    use_mode("spectral")
    with pytest.raises(InputError, match="polarized=True"):
        sky_scene(case, integrator_dict("volpath", 3))


def test_the_ground_depolarises_in_the_polarised_variant():
    use_mode("spectral", polarized=True)
    case = dataclasses.replace(spectral_case(), atmosphere=GREY.with_albedo(0.3))
    bsdf = ground(case, atmosphere_medium(case)).bsdf()
    si = dr.zeros(mi.SurfaceInteraction3f, 1)
    si.wi = mi.Vector3f(0.3, 0.0, math.sqrt(1 - 0.09))
    si.wavelengths = mi.UnpolarizedSpectrum([450.0, 520.0, 610.0, 700.0])
    value = bsdf.eval(mi.BSDFContext(), si, mi.Vector3f(-0.6, 0.0, 0.8))
    entries = np.array([[np.asarray(value[i][j]).ravel()[0] for j in range(4)] for i in range(4)])
    assert entries[0, 0] > 0 and np.all(entries.ravel()[1:] == 0.0)          # diag(f, 0, 0, 0): a depolariser
