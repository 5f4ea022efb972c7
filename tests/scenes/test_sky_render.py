"""Path-traced skies against independent computations (issue: plugins and reference skies).

These test the stock route (``volpathmis`` with our medium, phase function, ground mesh and
sensors; ``STOCK``); the fast integrator has its own tests (tests/plugins/test_fast.py).
Few, small scenes: each render is a handful of pixels from the ``directions`` sensor,
so the Monte Carlo noise can be pushed below 1 % cheaply.
"""

import math

import mitsuba as mi
import numpy as np
import pytest
from scipy.stats import chi2

from skyref.atmosphere import load_atmosphere
from skyref.atmosphere.atmosphere import Atmosphere, Constituent
from skyref.atmosphere.density import ExponentialDensity
from skyref.atmosphere.coefficients import ConstantCoefficient
from skyref.atmosphere.phase import HenyeyGreenstein, IsotropicPhase
from skyref.atmosphere.spectrum import SPECTRAL_WAVELENGTHS, cie_xyz, solar_irradiance
from skyref.atmosphere.planet import ground_distance, horizon_dip
from skyref.plugins import use_mode
from skyref.scenes.case import Case, sun_direction
from skyref.scenes.render import render_case
from skyref.scenes.sky import sky_scene
from skyref.validate.single_scattering import single_scattering_radiance

EARTH = load_atmosphere("earth-bruneton")
STOCK = "volpathmis"
GREY = Atmosphere("grey", EARTH.ground_radius, EARTH.top_radius, 0.0, (
    Constituent("haze", ExponentialDensity(3000.0), scattering=ConstantCoefficient(2e-5),
                phase=HenyeyGreenstein(0.5)),))
#: (elevation, azimuth) in degrees: zenith, near-sun, near-horizon, anti-solar, and between.
VIEWS = [(90, 0), (45, 0), (15, 5), (10, 20), (3, 0), (1, 90), (0.5, 180), (20, 180), (30, 270), (60, 45),
         (5, 120), (2, 300)]


def directions_case(atmosphere: Atmosphere, views, altitude: float = 2.0, sun_elevation: float = 10.0) -> Case:
    directions = [sun_direction(math.radians(e), math.radians(a)).tolist() for e, a in views]
    camera = {"projection": "directions", "width": len(directions), "height": 1, "directions": directions}
    return Case(atmosphere, math.radians(sun_elevation), observer_altitude=altitude, camera=camera)


def single_scattering_render(case: Case, spp: int, integrator: str = STOCK, seed: int = 7):
    """(single-scattering render (N, 3), its standard errors, the exact quadrature (N, 3))."""
    rendered = render_case(case, spp=spp, max_depth=2, pass_spp=spp // 64, seed=seed, integrator=integrator)
    reference = np.array([single_scattering_radiance(case.atmosphere, case.observer_altitude, case.sun_direction,
                                                     np.array(d), case.wavelengths)
                          for d in case.camera["directions"]])
    return rendered.radiance[0], rendered.stderr[0], reference


def single_scattering_z(case: Case, spp: int, integrator: str = "volpathmis", seed: int = 7):
    """(z-scores of the render against the quadrature, relative standard errors), (N, 3) each."""
    radiance, stderr, reference = single_scattering_render(case, spp, integrator, seed)
    return (radiance - reference) / stderr, stderr / reference


@pytest.fixture(scope="module")
def single_scattering_views():
    case = directions_case(EARTH, VIEWS)
    return case, single_scattering_render(case, spp=2 ** 18)


@pytest.fixture(scope="module")
def single_scattering(single_scattering_views):
    _, (radiance, stderr, reference) = single_scattering_views
    return (radiance - reference) / stderr, stderr / reference


def agrees(z: np.ndarray) -> bool:
    """Each value within 3.5 sigma (for 36 values 3 sigma fails by chance 9 % of the time,
    3.5 sigma 1.7 %) and together as spread as their noise says (64 passes: nearly normal)."""
    return bool(np.all(np.abs(z) < 3.5) and chi2.sf(np.sum(z ** 2), z.size) > 1e-3)


def test_single_scattering_render_is_precise_enough_to_mean_something(single_scattering):
    _, relative_error = single_scattering
    assert np.all(relative_error <= 0.01)


def test_single_scattering_render_agrees_with_quadrature(single_scattering):
    z, _ = single_scattering
    assert agrees(z), z


def test_a_3_percent_bias_would_fail(single_scattering):
    z, relative_error = single_scattering
    assert not agrees(z - 0.03 / relative_error)


def test_nishita_agrees_with_the_single_scattering_render(single_scattering_views):
    """The Nishita 1993 model (exact single scattering) within the render's noise at 12 directions."""
    from skyref.validate.registry import get_model

    case, (radiance, stderr, _) = single_scattering_views
    model = get_model("nishita-1993").sky_radiance(case, np.array(case.camera["directions"]))
    assert agrees((radiance - model) / stderr)


def test_twilight_single_scattering_sees_the_planet_shadow():
    case = directions_case(EARTH, [(5, 0), (20, 0), (45, 0), (80, 90)], sun_elevation=-3.0)
    z, relative_error = single_scattering_z(case, spp=2 ** 19)
    assert np.all(relative_error <= 0.03) and agrees(z), z


def test_single_scattering_seen_from_space():
    # 100 km up, above the 60 km atmosphere, looking at the limb and down through the air; a black
    # ground so that single scattering is all there is.
    case = directions_case(EARTH.with_albedo(0.0), [(-9, 0), (-9.5, 30), (-10.5, 300), (-20, 180), (-90, 0), (-45, 90)],
                           altitude=100e3, sun_elevation=30.0)
    z, relative_error = single_scattering_z(case, spp=2 ** 18)
    assert np.all(relative_error <= 0.01) and agrees(z), z


def test_plain_volpath_agrees_in_a_grey_atmosphere():
    # Plain volpath samples distances by one channel's extinction; with chromatic extinction it is
    # badly under-converged (DESIGN.md), so it is checked where extinction is grey.
    case = directions_case(GREY, [(45, 0), (10, 20), (3, 0), (30, 270)])
    z, relative_error = single_scattering_z(case, spp=2 ** 17, integrator="volpath")
    assert np.all(relative_error <= 0.02) and agrees(z), z


@pytest.mark.parametrize("altitude", [0.5, 2.0, 30.0])
def test_the_horizon_lies_at_the_geometric_dip(altitude):
    dip = math.degrees(float(horizon_dip(altitude, EARTH.ground_radius)))
    # Steps of 5 % of the dip (0.0023° at 2 m, far finer than a 0.05° pixel), none on the tangent.
    elevations = (np.arange(-80, 80) + 0.5) * 0.05 * dip
    case = directions_case(EARTH, [(e, 33.0) for e in elevations], altitude)
    use_mode("rgb")
    depth = np.array(mi.render(sky_scene(case, {"type": "aov", "aovs": "dd:depth"}), spp=1))[0, :, 0]
    sees_ground = depth < 0.5 * EARTH.thickness
    assert np.array_equal(sees_ground, elevations < -dip)
    # Distances too, away from the tangent where they are ill-conditioned (dt/dh → ∞).
    below = elevations < -1.2 * dip
    mu = np.sin(np.radians(elevations[below]))
    np.testing.assert_allclose(depth[below], ground_distance(altitude, mu, EARTH.ground_radius), rtol=1e-3)


def test_without_air_the_sky_is_black_and_the_ground_sees_the_whole_sun():
    void = Atmosphere("void", EARTH.ground_radius, EARTH.top_radius, 0.6,
                      (Constituent("nothing", ExponentialDensity(8000.0), phase=IsotropicPhase()),))
    views = [(30, 0), (1, 90), (-90, 0), (-30, 45), (-5, 200)]
    case = directions_case(void, views)
    rendered = render_case(case, spp=16, seed=1, integrator=STOCK)
    sky, ground = rendered.radiance[0, :2], rendered.radiance[0, 2:]
    assert np.all(sky == 0.0)
    d = np.array(case.camera["directions"][2:])
    t = ground_distance(case.observer_altitude, d[:, 2], void.ground_radius)
    r0 = void.ground_radius + case.observer_altitude
    normal = d * t[:, None] + [0.0, 0.0, r0]
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    expected = 0.6 / np.pi * np.clip(normal @ case.sun_direction, 0.0, None)
    np.testing.assert_allclose(ground, np.repeat(expected[:, None], 3, axis=1), rtol=1e-4)


def test_rgb_and_spectral_agree_for_a_grey_atmosphere():

    rgb_case = directions_case(GREY, [(90, 0), (20, 10), (5, 180)])
    rgb = render_case(rgb_case, spp=2 ** 17, pass_spp=2 ** 12, seed=3, integrator=STOCK)
    spectral = render_case(Case(GREY, rgb_case.sun_elevation, camera=rgb_case.camera, mode="spectral"),
                           spp=2 ** 17, pass_spp=2 ** 12, seed=4, integrator=STOCK)
    # Grey: every rgb channel is the same unit-irradiance radiance L, so XYZ = L·XYZ(sun).
    assert np.allclose(rgb.radiance[0], rgb.radiance[0, :, :1], rtol=1e-5)
    sun_y = cie_xyz(solar_irradiance(SPECTRAL_WAVELENGTHS), SPECTRAL_WAVELENGTHS)[1]
    expected, expected_err = rgb.radiance[0, :, 1] * sun_y, rgb.stderr[0, :, 1] * sun_y
    y = spectral.xyz[0, :, 1]
    # Y's standard error from the Rec.709 channels' (Y = 0.2126 R + 0.7152 G + 0.0722 B), ignoring
    # their correlation; the two renders' noises are independent.
    y_err = np.sqrt(np.sum((np.array([0.2126, 0.7152, 0.0722]) * spectral.stderr[0]) ** 2, axis=1))
    z = (y - expected) / np.hypot(expected_err, y_err)
    assert np.all(np.abs(z) < 3.5), z
    assert np.all(np.hypot(expected_err, y_err) < 0.02 * expected)


@pytest.mark.parametrize("sun_elevation", [30.0, 5.0])
def test_sunlit_ground_matches_the_closed_form(sun_elevation):
    """Looking straight down from 2 m: L = a/π·(T_sun·μ_sun + E_sky), with E_sky the cosine-weighted
    integral of the rendered sky (full multiple scattering, 64×32 latlong). The stock route
    with a planet-centred origin was 1–4 % (30°) to 22 % (5°) too bright (DESIGN.md)."""
    from skyref.atmosphere.optical_depth import sun_transmittance

    sky_case = Case(EARTH, math.radians(sun_elevation), camera={"projection": "latlong", "width": 64, "height": 32})
    sky = render_case(sky_case, spp=1024, seed=11, integrator=STOCK)
    rows = np.radians(90.0 - 180.0 * np.arange(33) / 32)              # row edges, elevation
    weight = (2 * np.pi / 64) * (np.sin(rows[:-1]) ** 2 - np.sin(rows[1:]) ** 2) / 2   # ∫cos(zenith) dΩ per pixel
    upper = slice(0, 16)
    e_sky = np.einsum("r,rwc->c", weight[upper], sky.radiance[upper])
    e_sky_err = np.sqrt(np.einsum("r,rwc->c", weight[upper] ** 2, sky.stderr[upper] ** 2))
    mu_sun = math.sin(math.radians(sun_elevation))
    direct = sun_transmittance(EARTH, sky_case.wavelengths, 0.0, mu_sun) * mu_sun
    expected = EARTH.ground_albedo / np.pi * (direct + e_sky)
    expected_err = EARTH.ground_albedo / np.pi * e_sky_err
    nadir = render_case(directions_case(EARTH, [(-90, 0)], sun_elevation=sun_elevation), spp=2 ** 18,
                         pass_spp=2 ** 12, seed=12, integrator=STOCK)
    z = (nadir.radiance[0, 0] - expected) / np.hypot(nadir.stderr[0, 0], expected_err)
    assert np.all(np.hypot(nadir.stderr[0, 0], expected_err) < 0.01 * expected)
    assert np.all(np.abs(z) < 3.5), (nadir.radiance[0, 0], expected, z)


def upward_flux_ratio(constituents) -> tuple[np.ndarray, np.ndarray]:
    """(upward flux / μ_sun·E, its relative standard error) per channel just above a conservative
    atmosphere over a white ground on a nearly flat planet (R = 1e9 m, H/R ~ 1e-5), sun at 60°.
    64 latlong rows: the per-row ∫|cos| dΩ weights of pixel means are then exact to ~0.02 %
    (16 rows: 0.3 %); 8 columns suffice, as the weights do not depend on azimuth."""
    radius, rows_count = 1e9, 64
    conservative = Atmosphere("conservative", radius, radius + 60e3, 1.0, constituents)
    case = Case(conservative, math.radians(60.0), observer_altitude=61e3,
                camera={"projection": "latlong", "width": 8, "height": rows_count})
    view = render_case(case, spp=1024, seed=5, integrator=STOCK)
    half = rows_count // 2
    assert np.all(view.radiance[:half] == 0.0)               # above the top: only the (invisible) sun
    rows = np.radians(90.0 - 180.0 * np.arange(rows_count + 1) / rows_count)
    weight = (2 * np.pi / 8) * np.abs(np.sin(rows[:-1]) ** 2 - np.sin(rows[1:]) ** 2) / 2   # ∫|cos| dΩ
    flux = np.einsum("r,rwc->c", weight[half:], view.radiance[half:])
    flux_err = np.sqrt(np.einsum("r,rwc->c", weight[half:] ** 2, view.stderr[half:] ** 2))
    return flux / math.sin(math.radians(60.0)), flux_err / flux


def test_energy_is_conserved_over_a_white_ground():
    """No absorption and a white ground: every photon leaves through the top, so the upward flux
    above the atmosphere equals the incident μ_sun·E (plane-parallel energy balance: the net flux
    is constant with height and zero at the ground). Earth's chromatic Rayleigh (λ⁻⁴) and its
    HG aerosol. This caught a 1.5–2 % chromatic bias: a medium start (mint) beyond the float32
    top sphere's hit gave Mitsuba transmittances above 1 (see plugins.medium.top_segment)."""
    from dataclasses import replace

    conservative = tuple(replace(c, absorption=ConstantCoefficient(0.0))
                         for c in EARTH.constituents if c.phase is not None)
    ratio, relative_error = upward_flux_ratio(conservative)
    assert np.all(relative_error < 0.005)
    assert np.all(np.abs(ratio - 1.0) < 3.5 * relative_error), (ratio, relative_error)


@pytest.mark.parametrize("altitude", [1.0, 100e3])
def test_deep_twilight_renders_from_the_ground_and_from_space(altitude):
    """Sun 10° below the horizon: the zenith's single-scattering source is in the planet's shadow
    (the shadow is ~98 km high there, above the 60 km top), but the sky toward the sun is still
    lit by air far away; from 1 m and from 100 km (above the atmosphere) it renders sanely."""
    views = [(2, 0), (2, 180), (90, 0)] if altitude < 1e3 else [(-10.5, 0), (-10.5, 180), (-30, 0)]
    rendered = render_case(directions_case(EARTH, views, altitude, sun_elevation=-10.0), spp=2 ** 17,
                           pass_spp=2 ** 11, seed=9, integrator=STOCK)
    radiance, stderr = rendered.radiance[0], rendered.stderr[0]
    assert np.all(np.isfinite(radiance)) and np.all(radiance >= 0)
    toward, away = radiance[0].sum(), radiance[1].sum()
    assert toward > away + 3 * np.hypot(stderr[0], stderr[1]).sum()
