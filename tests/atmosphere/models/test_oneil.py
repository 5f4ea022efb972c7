"""O'Neil 2005: the demo's shaders line by line, the scale function's fit, exact single scattering.

The model is checked three ways: against a transcription of the demo's four vertex shaders and its
fragment shader in the demo's own units (inner radius 10, outer 10.25, E_sun = 20), which it must
reproduce to rounding; its scale function against ``optical_depth.column``, close at the chapter's
design point and far off at earth-bruneton's scale height (measured, see ``benchmarks/README.md``,
"Model tables: build times and accuracy"); and its sky against ``nishita`` (exact single
scattering): within the fit error (≤ 3 %) when the ray march is fine, 15 % low (median) with the
shaders' 2 samples at the design point, and 2–3× off on earth-bruneton.
"""

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import quad

from skyref.atmosphere.atmosphere import Atmosphere
from skyref.atmosphere.density import ExponentialDensity, LayeredDensity
from skyref.validate.registry import get_model
from skyref.atmosphere.models.base import AERIAL, SKY, SUN, NotCovered
from skyref.atmosphere.models.nishita import MODEL as NISHITA
from skyref.atmosphere.models.oneil import (MODEL, Oneil2005, demo_pixel, design_atmosphere, scale,
                                            shader_parameters)
from skyref.atmosphere.optical_depth import column, sun_transmittance, view_distance
from skyref.atmosphere.phase import CornetteShanks
from skyref.atmosphere.presets import load_atmosphere
from skyref.scenes.case import Case, sun_direction
from skyref.scenes.projection import pixel_directions

EARTH = load_atmosphere("earth-bruneton")
DESIGN = design_atmosphere()


def unit(views) -> np.ndarray:
    return np.array([sun_direction(math.radians(e), math.radians(a)) for e, a in views])


#: Sky directions above the horizon (elevation, azimuth in degrees; the sun is at azimuth 0).
SKY_VIEWS = [(e, a) for e in (2, 5, 10, 20, 45, 70, 89) for a in (0, 60, 120, 180)]


# --- the demo's shaders, transcribed (GLSL semantics, the demo's units) -------------------------

INNER, OUTER = 10.0, 10.25                       # fInnerRadius, fOuterRadius
SCALE_DEPTH = 0.25                               # fScaleDepth
SCALE_OVER_SCALE_DEPTH = 1 / (OUTER - INNER) / SCALE_DEPTH
KR, KM, ESUN, G, EXPOSURE = 0.0025, 0.0010, 20.0, -0.990, 2.0
INV_WAVELENGTH = 1 / np.array([0.680, 0.550, 0.440]) ** 4   # v3InvWavelength at the Case's rgb wavelengths (µm)
EXTINCTION = INV_WAVELENGTH * KR * 4 * math.pi + KM * 4 * math.pi


def shader_scale(cos: float) -> float:
    x = 1.0 - cos
    return SCALE_DEPTH * math.exp(-0.00287 + x * (0.459 + x * (3.83 + x * (-6.80 + x * 5.25))))


def shader_phase(cos: float, g: float) -> float:
    return 1.5 * ((1.0 - g * g) / (2.0 + g * g)) * (1.0 + cos * cos) / (1.0 + g * g - 2.0 * g * cos) ** 1.5


def entry(camera: np.ndarray, ray: np.ndarray) -> float:
    """getNearIntersection with the outer sphere."""
    b = 2.0 * np.dot(camera, ray)
    c = np.dot(camera, camera) - OUTER * OUTER
    return 0.5 * (-b - math.sqrt(max(0.0, b * b - 4.0 * c)))


def sky_shader(camera: np.ndarray, light: np.ndarray, vertex: np.ndarray, samples: int) -> np.ndarray:
    """SkyFromAtmosphere / SkyFromSpace vertex shader + SkyFromAtmosphere fragment shader: colour."""
    ray = vertex - camera
    far = np.linalg.norm(ray)
    ray = ray / far
    height = np.linalg.norm(camera)
    if height < OUTER:
        start = camera
        offset = math.exp(SCALE_OVER_SCALE_DEPTH * (INNER - height)) * shader_scale(np.dot(ray, start) / height)
    else:
        near = entry(camera, ray)
        start, far = camera + ray * near, far - near
        offset = math.exp(-1.0 / SCALE_DEPTH) * shader_scale(np.dot(ray, start) / OUTER)
    length = far / samples
    point, front = start + ray * length * 0.5, np.zeros(3)
    for _ in range(samples):
        h = np.linalg.norm(point)
        depth = math.exp(SCALE_OVER_SCALE_DEPTH * (INNER - h))
        scatter = offset + depth * (shader_scale(np.dot(light, point) / h) - shader_scale(np.dot(ray, point) / h))
        front += np.exp(-scatter * EXTINCTION) * depth * length * (1 / (OUTER - INNER))
        point = point + ray * length
    back = camera - vertex                                               # the fragment's v3Direction
    cos = np.dot(light, back) / np.linalg.norm(back)
    return shader_phase(cos, 0.0) * front * INV_WAVELENGTH * KR * ESUN + shader_phase(cos, G) * front * KM * ESUN


def ground_shader(camera: np.ndarray, light: np.ndarray, vertex: np.ndarray, samples: int) -> np.ndarray:
    """GroundFromAtmosphere / GroundFromSpace vertex shader: the in-scattered colour (gl_FrontColor).

    The shipped shaders write the start density as exp((fInnerRadius − height)/fScaleDepth), which is
    exp(−h/H) only in units where the thickness is 1 (not the demo's 0.25); written here, as in the sky
    shaders and the model, with fScaleOverScaleDepth."""
    ray = vertex - camera
    far = np.linalg.norm(ray)
    ray = ray / far
    height = np.linalg.norm(camera)
    start = camera
    if height >= OUTER:
        near = entry(camera, ray)
        start, far, height = camera + ray * near, far - near, OUTER
    start_depth = math.exp(SCALE_OVER_SCALE_DEPTH * (INNER - height))
    camera_scale = shader_scale(np.dot(-ray, vertex) / np.linalg.norm(vertex))
    light_scale = shader_scale(np.dot(light, vertex) / np.linalg.norm(vertex))
    length = far / samples
    point, front = start + ray * length * 0.5, np.zeros(3)
    for _ in range(samples):
        depth = math.exp(SCALE_OVER_SCALE_DEPTH * (INNER - np.linalg.norm(point)))
        scatter = depth * (light_scale + camera_scale) - start_depth * camera_scale
        front += np.exp(-scatter * EXTINCTION) * depth * length * (1 / (OUTER - INNER))
        point = point + ray * length
    return front * (INV_WAVELENGTH * KR * ESUN + KM * ESUN)


def shader_vertex(camera: np.ndarray, ray: np.ndarray) -> tuple[np.ndarray, bool]:
    """(where the ray meets the ground sphere, if it does, else leaves the outer sphere; ground?)."""
    b, c_inner = np.dot(camera, ray), np.dot(camera, camera) - INNER * INNER
    if b < 0 and b * b - c_inner >= 0:
        return camera + ray * (-b - math.sqrt(b * b - c_inner)), True
    return camera + ray * (-b + math.sqrt(b * b - np.dot(camera, camera) + OUTER * OUTER)), False


@pytest.mark.parametrize("height, samples", [(10.0005, 2), (10.08, 3), (11.0, 2)])
@pytest.mark.parametrize("sun_elevation", [60.0, 8.0, -3.0])
def test_the_model_is_the_demos_shaders(height, samples, sun_elevation):
    # design_atmosphere at the demo's size (R_g = 10 m) is the demo's parameters; the model's radiance per
    # unit irradiance is the shaders' colour over E_sun, and demo_pixel their HDR pass.
    views = [(89, 10), (30, 40), (5, 170), (1, 0), (-2, 0), (-30, 200), (-90, 0)]
    if height > OUTER:
        views = [(-21.5, 0), (-23, 90), (-24.5, 180), (-45, 10), (-90, 0)]   # the limb, through the air, the ground
    case = Case(design_atmosphere(INNER), math.radians(sun_elevation), observer_altitude=height - INNER)
    camera, light = np.array([0.0, 0.0, height]), case.sun_direction
    model = Oneil2005(samples=samples)
    directions = unit(views)
    colours, kinds = [], []
    for d in directions:
        vertex, ground = shader_vertex(camera, d)
        colours.append((ground_shader if ground else sky_shader)(camera, light, vertex, samples))
        kinds.append(ground)
    assert any(kinds) and not all(kinds)
    radiance = model.sky_radiance(case, directions)
    np.testing.assert_allclose(radiance, np.array(colours) / ESUN, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(demo_pixel(radiance), 1 - np.exp(-EXPOSURE * np.array(colours)), rtol=1e-9, atol=1e-15)


# --- the scale function ---------------------------------------------------------------------------

def scale_function_error(ground_radius: float, thickness: float, scale_height: float, h: np.ndarray,
                         mu: np.ndarray) -> np.ndarray:
    """L·exp(−h/H)·scale(μ)/column − 1 toward the top of the atmosphere (ignoring the ground)."""
    mu, h = np.broadcast_arrays(mu, h)
    atmosphere = Atmosphere("shell", ground_radius, ground_radius + thickness, 0.0, ())
    to_top = view_distance(atmosphere, h + 1e-9, np.abs(mu))   # μ = 0 from h = 0: the grazing ray to the top
    exact, _ = column(ExponentialDensity(scale_height), h, mu, to_top, ground_radius)
    fit = thickness * np.exp(-h / scale_height) * scale(mu, scale_height / thickness)
    return fit / exact - 1


def test_the_scale_function_fits_the_optical_depth_at_its_design_point():
    R = 6360e3
    L = 0.025 * R
    mu = np.linspace(0.05, 1.0, 20)[:, None]
    error = scale_function_error(R, L, 0.25 * L, np.array([0.0, 0.05 * L, 0.1 * L]), mu)
    assert np.max(np.abs(error)) < 0.03                               # measured 0.027
    assert 0.0 < error[-1, 0] < 0.02                                  # the sun overhead: +1.6 %
    assert abs(scale_function_error(R, L, 0.25 * L, np.array(0.0), np.array(0.0))) < 0.03   # the horizon


def test_the_scale_function_degrades_at_earths_scale_height():
    # 8 km of a 60 km atmosphere on a 6360 km planet: the shape fitted for H = 0.25 L, R = 40 L is too flat.
    error = scale_function_error(6360e3, 60e3, 8e3, np.array(0.0), np.array([1.0, 0.1, 0.05, 0.0]))
    assert abs(error[0]) < 0.01                                       # the zenith: the prefactor s is right
    assert error[1] < -0.15 and error[2] < -0.3 and error[3] < -0.5   # measured −18 %, −32 %, −56 %


def test_sun_optical_depth_at_the_design_point():
    for elevation in (90.0, 30.0, 5.0):
        case = Case(DESIGN, math.radians(elevation))
        exact = sun_transmittance(DESIGN, case.wavelengths, case.observer_altitude, math.sin(math.radians(elevation)))
        np.testing.assert_allclose(np.log(MODEL.sun_transmittance(case)), np.log(exact), rtol=0.03)   # fit: ≤ 2.4 %


# --- against exact single scattering --------------------------------------------------------------

def sky_error(atmosphere: Atmosphere, elevation: float, model=MODEL) -> np.ndarray:
    case = Case(atmosphere, math.radians(elevation))
    directions = unit(SKY_VIEWS)
    return np.abs(model.sky_radiance(case, directions) / NISHITA.sky_radiance(case, directions) - 1)


@pytest.mark.parametrize("elevation", [45.0, 10.0])
def test_design_point_against_exact_single_scattering(elevation):
    fine = sky_error(DESIGN, elevation, Oneil2005(samples=256))
    assert np.max(fine) < 0.04                                        # the fit alone: measured ≤ 2.8 %
    shader = sky_error(DESIGN, elevation)
    assert 0.08 < np.median(shader) < 0.2 and np.max(shader) < 0.4    # 2 samples: measured 11–15 %, ≤ 35 %


def test_earth_bruneton_is_far_off():
    # Mie at the Rayleigh scale height (8 km, not 1.2 km), horizontal columns 2.3× too small, 2 samples.
    error = sky_error(EARTH, 45.0)                                    # measured up to 2.45 (3.45×)
    assert np.max(error) > 1.5 and np.max(error) > 4 * np.max(sky_error(DESIGN, 45.0))


def test_no_shadow_test_below_the_horizon():
    case = Case(EARTH, math.radians(-2.0))
    assert np.all(MODEL.sun_transmittance(case) > 0)                 # light "through" the planet
    zenith = unit([(90, 0)])
    assert np.all(MODEL.sky_radiance(case, zenith) > 2 * NISHITA.sky_radiance(case, zenith))


# --- the mapping, limits and modes ----------------------------------------------------------------

def test_the_chapters_mie_phase_is_cornette_shanks_normalised_to_4_pi():
    # F(θ, g) with the chapter's θ (sun vs the direction back to the camera, cos θ = −μ) and g = −0.99.
    total, _ = quad(lambda c: 2 * math.pi * shader_phase(c, G), -1.0, 1.0, points=[-1.0 + 1e-3], limit=200)
    assert total == pytest.approx(4 * math.pi, rel=1e-6)
    mu = np.linspace(-1, 1, 41)
    np.testing.assert_allclose(4 * math.pi * CornetteShanks(-G)(mu), [shader_phase(-m, G) for m in mu], rtol=1e-12)


def test_shader_parameters_of_earth_bruneton():
    p = shader_parameters(EARTH)
    assert p.scale_depth == pytest.approx(8 / 60) and p.g == pytest.approx(0.8)
    assert p.rayleigh == pytest.approx(33.1e-6 * (440 / 550) ** 4) and p.mie == pytest.approx(3.996e-6)
    np.testing.assert_allclose(p.scattering(np.array([440.0]))[0], [33.1e-6])
    assert shader_parameters(EARTH, scale_depth=0.25).scale_depth == 0.25
    design = shader_parameters(DESIGN)
    assert design.scale_depth == pytest.approx(0.25) and design.g == pytest.approx(0.99)
    assert design.rayleigh * design.thickness == pytest.approx(4 * math.pi * KR / 0.55 ** 4)


def test_a_layered_rayleigh_profile_is_not_covered():
    rayleigh = replace(EARTH.constituents[0], density=LayeredDensity((0.0, 6e4), (1.0, 0.0)))
    layered = replace(EARTH, constituents=(rayleigh,))
    with pytest.raises(NotCovered, match="exponential"):
        MODEL.sky_radiance(Case(layered, 0.5), unit([(45, 0)]))


def test_without_air_the_sky_is_black_and_transmittance_is_one(black_without_air):
    # No shadow test: the sun's full light below the horizon too.
    black_without_air(MODEL, EARTH, unit(SKY_VIEWS + [(-1, 0), (-60, 90)]), suns=((30.0, 2.0, 1.0), (-3.0, 2.0, 1.0)))


@pytest.mark.parametrize("altitude", [2.0, 3e3, 100e3])
def test_aerial_perspective_limits(altitude):
    case = Case(EARTH, math.radians(20.0), observer_altitude=altitude)
    directions = unit([(60, 0), (1, 90), (-0.5, 0), (-10, 180), (-90, 0)])
    t, inscatter = MODEL.aerial_perspective(case, directions, 0.0)
    np.testing.assert_array_equal(t, 1.0)
    np.testing.assert_array_equal(inscatter, 0.0)
    # Beyond the atmosphere or the ground: the sky (rising rays) or the ground form (descending ones).
    _, far = MODEL.aerial_perspective(case, directions, 1e8)
    np.testing.assert_allclose(far, MODEL.sky_radiance(case, directions), rtol=1e-12)
    t, _ = MODEL.aerial_perspective(case, directions, 2e4)
    assert np.all((t > 0) & (t <= 1))


@pytest.mark.parametrize("mode", ["rgb", "spectral"])
def test_images_in_both_modes(mode):
    directions, _ = pixel_directions({"projection": "latlong", "width": 32, "height": 16})
    case = Case(EARTH, math.radians(20.0), mode=mode)
    image = MODEL.sky_radiance(case, directions)
    assert image.shape == (16, 32, 3)
    assert np.all(np.isfinite(image)) and np.all(image[:8] > 0) and np.all(image >= 0)
    t, inscatter = MODEL.aerial_perspective(case, directions, 1e4)
    assert np.all((t > 0) & (t <= 1)) and np.all(inscatter >= 0)


def test_interface():
    assert get_model("oneil-2005") is MODEL
    assert get_model("skyref.atmosphere.models.oneil:MODEL") is MODEL
    assert MODEL.name == "oneil-2005" and MODEL.capabilities == frozenset({SKY, AERIAL, SUN})
    assert "O'Neil" in MODEL.description and "scale function" in MODEL.description
