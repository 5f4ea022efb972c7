"""The Hosek–Wilkie 2012 adapter (``skyref.plugins.hosek_wilkie``) around Mitsuba's ``sunsky``.

Every model evaluation below passes :data:`N` directions, so each (node, film width) kernel
is compiled once and then comes from Dr.Jit's cache.
"""

import math
from dataclasses import replace

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

from skyref.validate.registry import get_model
from skyref.atmosphere.models.base import SKY, NotCovered
from skyref.atmosphere.models.turbidity import turbidity
from skyref.atmosphere.presets import load_atmosphere
from skyref.atmosphere.spectrum import (SPECTRAL_WAVELENGTHS, cie_xyz, cie_y_normalisation, rec709_to_xyz,
                                        solar_irradiance)
from skyref.errors import InputError
from skyref.plugins import use_mode
from skyref.plugins import hosek_wilkie as hw
from skyref.plugins.sensors import directions_property
from skyref.scenes.case import Case, sun_direction

N = 8
SUN_ELEVATION = math.radians(30.0)
SUN_AZIMUTH = math.radians(60.0)  # off the axes: a swapped or mirrored azimuth convention shows


def case(turbidity=3.0, mode="rgb", elevation=SUN_ELEVATION, azimuth=SUN_AZIMUTH, **kwargs):
    return Case(atmosphere=load_atmosphere("earth-preetham", turbidity=turbidity), sun_elevation=elevation,
                sun_azimuth=azimuth, mode=mode, **kwargs)


def directions(*elevation_azimuth_deg):
    """N unit directions: the given (elevation, azimuth) in degrees, padded with the zenith."""
    rows = [sun_direction(math.radians(e), math.radians(a)) for e, a in elevation_azimuth_deg]
    assert len(rows) <= N
    return np.array(rows + [[0.0, 0.0, 1.0]] * (N - len(rows)))


def emitter_eval(sunsky: dict, dirs: np.ndarray, wavelengths) -> np.ndarray:
    """(N, 4) radiance of ``sunsky`` from its own ``Emitter.eval`` at 4 fixed wavelengths (spectral)."""
    use_mode("spectral")
    emitter = mi.load_dict(sunsky)
    d = np.asarray(dirs, dtype=np.float32)
    si = dr.zeros(mi.SurfaceInteraction3f, len(d))
    si.wi = -mi.Vector3f(d[:, 0], d[:, 1], d[:, 2])
    si.wavelengths = mi.Spectrum(*[mi.Float(np.full(len(d), w, dtype=np.float32)) for w in wavelengths])
    return np.array(emitter.eval(si), dtype=np.float64).T


def test_registry_and_interface():
    model = get_model("hosek-wilkie-2012")
    assert model is hw.MODEL and model.name == "hosek-wilkie-2012" and model.capabilities == {SKY}
    assert "Hosek" in model.description and "ACM TOG 31(4)" in model.description
    with pytest.raises(InputError):
        hw.HosekWilkie(sun="blackbody")


def test_symmetric_about_the_solar_meridian_and_brightest_near_the_sun():
    offsets = [(20.0, 30.0), (50.0, 75.0), (5.0, 120.0)]  # (elevation, azimuth offset from the sun)
    dirs = directions(*[(e, 60.0 + s * da) for e, da in offsets for s in (1, -1)],
                      (30.0, 70.0), (30.0, 240.0))
    r = hw.MODEL.sky_radiance(case(), dirs)
    plus, minus = r[0:6:2], r[1:6:2]
    # sunsky depends on cos θ and γ only; mirrored directions differ only by float32 rounding.
    np.testing.assert_allclose(plus, minus, rtol=1e-5)
    assert not np.allclose(r[0], r[2], rtol=1e-2)  # the pairs themselves differ: a real check
    circumsolar, antisolar = r[6], r[7]  # 10° from the sun, and opposite it, at the sun's elevation
    assert np.all(circumsolar > 1.5 * antisolar)


def test_turbidity_response_is_monotone():
    """Circumsolar radiance (5° from the sun) grows with T: it is the aerosols' forward-scattering
    peak, and Preetham's T = (τ_R + τ_A)/τ_R makes the aerosol optical depth (T − 1)·τ_R. The
    zenith's blue/red ratio falls with T: haze scatters about as λ⁻², molecules as λ⁻⁴."""
    dirs = directions((30.0, 65.0), (90.0, 0.0))
    rows = np.array([hw.MODEL.sky_radiance(case(turbidity=t), dirs)[:2] for t in (2.0, 4.0, 8.0)])
    circumsolar, zenith = rows[:, 0], rows[:, 1]
    assert np.all(np.diff(circumsolar, axis=0) > 0)
    blue_over_red = zenith[:, 2] / zenith[:, 0]
    assert np.all(np.diff(blue_over_red) < 0)


def test_not_covered():
    dirs = directions()
    for elevation in (math.radians(-5.0), 0.0):
        with pytest.raises(NotCovered, match="horizon"):
            hw.MODEL.sky_radiance(case(elevation=elevation), dirs)
    with pytest.raises(NotCovered, match="turbidity"):
        hw.MODEL.sky_radiance(case(turbidity=12.0), dirs)
    with pytest.raises(NotCovered, match="Earth"):
        hw.MODEL.sky_radiance(Case(atmosphere=load_atmosphere("mars"), sun_elevation=0.5), dirs)
    with pytest.raises(NotCovered, match="altitude"):
        hw.MODEL.sky_radiance(case(observer_altitude=5000.0), dirs)


def test_nan_and_below_horizon_directions_pass_through_as_nan():
    dirs = directions((10.0, 0.0), (45.0, 200.0), (-10.0, 0.0), (30.0, 65.0))
    dirs[1] = np.nan
    r = hw.MODEL.sky_radiance(case(), dirs.reshape(2, 4, 3))
    assert r.shape == (2, 4, 3)
    r = r.reshape(N, 3)
    assert np.all(np.isnan(r[1])) and np.all(np.isnan(r[2]))
    others = np.delete(r, [1, 2], axis=0)
    assert np.all(np.isfinite(others)) and np.all(others > 0)


@pytest.mark.parametrize("mode", ["rgb", "spectral"])
def test_both_modes_give_finite_non_negative_values(mode):
    dirs = directions((0.0, 0.0), (2.0, 150.0), (30.0, 62.0), (45.0, 300.0), (70.0, 100.0), (89.0, 10.0))
    r = hw.MODEL.sky_radiance(case(mode=mode), dirs)
    assert r.shape == (N, 3) and r.dtype == np.float64
    assert np.all(np.isfinite(r)) and np.all(r > 0)
    if mode == "spectral":
        assert np.all(rec709_to_xyz(r) > 0)


def test_variant_is_restored():
    use_mode("rgb")
    hw.MODEL.sky_radiance(case(), directions())
    assert mi.variant() == "llvm_ad_rgb"


def test_rendered_nodes_are_the_emitters_own_radiance():
    """The pipeline (sensor, path integrator, one-band specfilm / 2⁻⁸ nm) returns what sunsky's
    ``eval`` gives at the node wavelengths (W m⁻² sr⁻¹ nm⁻¹); 720 nm is evaluated just below it,
    where sunsky's spectrum ends."""
    c = case(turbidity=4.0, elevation=math.radians(45.0))
    dirs = directions((5.0, 0.0), (40.0, 55.0), (45.0, 240.0), (80.0, 120.0), (15.0, 300.0))
    rendered = hw.node_radiance(c, dirs, SPECTRAL_WAVELENGTHS)
    nodes = np.array(hw.NODES_NM)
    probe = np.where(nodes == 720.0, 720.0 - 2.0 ** -9, nodes)
    direct = np.concatenate([emitter_eval(hw.sunsky_dict(c), dirs, probe[k:k + 4]) for k in (1, 5, 7)],
                            axis=1)[:, [0, 1, 2, 3, 4, 5, 6, 7, 10, 11]]
    assert np.all(direct > 0)
    np.testing.assert_allclose(rendered[:, 1:], direct[:, :10], rtol=2e-4)
    assert np.all(rendered[:, 0] == 0)  # 320 nm: interpolated from by no wavelength in 360–830 nm

    # rgb: L(λ) interpolated between the nodes, per unit smoothed ASTM G173 irradiance.
    rgb = hw.MODEL.sky_radiance(c, dirs)
    expected = np.stack([direct[:, 8], 0.25 * direct[:, 4] + 0.75 * direct[:, 5], direct[:, 2]], axis=-1)
    np.testing.assert_allclose(rgb * hw.smoothed_solar_irradiance([680.0, 550.0, 440.0]), expected, rtol=3e-4)


def test_spectral_units_agree_with_mitsubas_hdrfilm_xyz():
    """Mitsuba's spectral hdrfilm (relative XYZ, Monte Carlo over wavelength) times ∫ȳ dλ is our
    absolute XYZ of the same sky: within 4 standard errors plus 2e-3 for the CMFs (our 5 nm band
    sums against Mitsuba's continuous CIE 1931 tables, measured ≈ 8e-4 in Y)."""
    c = case(mode="spectral", elevation=math.radians(45.0))
    dirs = directions((90.0, 0.0), (40.0, 55.0), (45.0, 240.0), (10.0, 150.0))
    ours = rec709_to_xyz(hw.MODEL.sky_radiance(c, dirs))
    use_mode("spectral")
    scene = mi.load_dict({"type": "scene", "integrator": dict(hw.INTEGRATOR), "sky": hw.sunsky_dict(c),
                          "sensor": {"type": "skyref_directions", "directions": directions_property(dirs),
                                     "sampler": {"type": "independent"},
                                     "film": {"type": "hdrfilm", "width": N, "height": 1,
                                              "rfilter": {"type": "box"}, "pixel_format": "xyz"}}})
    passes = np.array([np.array(mi.render(scene, spp=16384, seed=s))[0, :, :3] for s in range(8)])
    xyz = passes * cie_y_normalisation()
    mean, stderr = xyz.mean(axis=0), xyz.std(axis=0, ddof=1) / math.sqrt(len(xyz))
    assert np.all(np.abs(mean - ours) <= 4 * stderr + 2e-3 * ours)


def test_zenith_luminance_magnitude_against_rayleigh_single_scattering():
    """Zenith luminance for a 45° sun, T = 3, against the single scattering of the molecular
    column alone (plane-parallel, G173 sun, τ_R(λ) of the preset's Rayleigh constituent):
    L = E·Φ_R(45°)·e^(−τ)·(1 − e^(−τ(1/μs − 1)))/(1/μs − 1) for a zenith view. That is a floor
    (aerosol and multiple scattering only add more than aerosol extinction removes at 45° from the
    sun); aerosol single scattering (≈ 1.5× at T = 3), multiple scattering (+30–50 %) and the 0.1
    ground keep the ratio below 4. A lost π, 683 lm/W or ∫ȳ dλ = 106.9 nm would leave [1, 4]."""
    from skyref.atmosphere.optical_depth import optical_depth

    c = case(mode="spectral", elevation=math.radians(45.0))
    y_model = rec709_to_xyz(hw.MODEL.sky_radiance(c, directions((90.0, 0.0))))[0, 1]
    wavelengths = SPECTRAL_WAVELENGTHS
    atmosphere = c.atmosphere
    molecules = replace(atmosphere, constituents=(atmosphere.constituent("rayleigh"),))
    tau = optical_depth(molecules, wavelengths, 0.0, 1.0, 1e6)
    mu_s = math.sin(math.radians(45.0))
    phase = 3.0 / (16.0 * math.pi) * (1.0 + mu_s ** 2)  # scattering angle 45° between sun and zenith
    k = 1.0 / mu_s - 1.0
    single = solar_irradiance(wavelengths) * phase * np.exp(-tau) * -np.expm1(-tau * k) / k
    y_single = cie_xyz(single, wavelengths)[1]
    assert 1.0 < y_model / y_single < 4.0
    assert 1500.0 < 683.002 * y_model < 8000.0  # cd/m²: clear-sky zenith at a 45° sun is a few kcd/m²


def test_turbidity_is_the_atmospheres_above_the_observer():
    # The definition is tested in tests/atmosphere/models/test_turbidity.py; the model takes the columns
    # above the observer.
    assert hw.turbidity(load_atmosphere("earth-preetham", turbidity=6.5)) == 6.5
    earth = load_atmosphere("earth-physical")  # no turbidity aerosol: its equivalent T
    for altitude in (0.0, 500.0):
        assert hw.turbidity(earth, observer_altitude=altitude) == turbidity(earth, altitude)[0]
    assert hw.turbidity(earth, observer_altitude=500.0) < hw.turbidity(earth)  # the haze is lower than the air
    with pytest.raises(NotCovered, match="Rayleigh"):
        hw.turbidity(replace(earth, constituents=(earth.constituent("aerosol"),)))


def test_own_sun_option_differs_by_the_solar_spectra():
    """sun="hosek-wilkie" divides by the model's sun instead of G173; in rgb mode the two differ by
    the ratio of those irradiances (within 7 % at 680/550/440 nm)."""
    dirs = directions((30.0, 65.0), (60.0, 200.0))
    ours = hw.MODEL.sky_radiance(case(), dirs)
    own = hw.HosekWilkie(sun="hosek-wilkie").sky_radiance(case(), dirs)
    ratio = own / ours
    assert np.all(np.abs(ratio - 1.0) < 0.07)
    e_g173 = hw.smoothed_solar_irradiance([680.0, 440.0])
    expected = e_g173 / hw.hosek_solar_irradiance([680.0, 440.0])
    np.testing.assert_allclose(ratio[:, [0, 2]], np.broadcast_to(expected, (N, 2)), rtol=1e-9)
