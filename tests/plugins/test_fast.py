"""The collision-forced integrator ``skyref_fast`` (plugins/fast.py): its quadrature
transmittance against the float64 optical depths, its single scattering against the
float64 quadrature, its multiple scattering against stock ``volpathmis`` (black and Lambertian ground), the lit
ground against the closed form a/π·(T_sun μ_sun + E_sky)."""

from __future__ import annotations

import math
import time

import mitsuba as mi
import numpy as np
import pytest
from scipy.stats import chi2
from scipy.stats import t as student_t

from skyref.atmosphere import load_atmosphere
from skyref.atmosphere.optical_depth import sun_transmittance
from skyref.atmosphere.spectrum import RGB_WAVELENGTHS
from skyref.errors import InputError
from skyref.plugins import use_mode
from skyref.plugins.fast import FastCore, register_fast
from skyref.plugins.jit_atmosphere import JitAtmosphere, atmosphere_property
from skyref.scenes.case import Case, sun_direction
from skyref.scenes.sky import integrator_dict, sky_scene
from skyref.validate.checks.integrators import normal_scores
from skyref.validate.single_scattering import single_scattering_radiance

EARTH = load_atmosphere("earth-bruneton").with_albedo(0.0)


def setup_mode(mode: str = "rgb") -> None:
    use_mode(mode)
    register_fast()


def directions_case(views, sun_elevation=10.0, altitude=2.0, mode="rgb", atmosphere=EARTH) -> Case:
    dirs = [sun_direction(math.radians(e), math.radians(a)).tolist() for e, a in views]
    camera = {"projection": "directions", "width": len(dirs), "height": 1, "directions": dirs}
    return Case(atmosphere, math.radians(sun_elevation), observer_altitude=altitude, camera=camera, mode=mode)


def fast_dict(case: Case, max_depth: int) -> dict:
    return {"type": "skyref_fast", "atmosphere": atmosphere_property(case.atmosphere),
            "observer_altitude": case.observer_altitude, "max_depth": max_depth}


def render_image(case: Case, integrator: dict, spp: int, passes: int, seed: int = 1):
    """(mean (H, W, 3), stderr (H, W, 3), seconds excluding the first compile)."""
    scene = sky_scene(case, integrator)
    mi.render(scene, spp=4, seed=10 ** 6)  # compile
    start = time.perf_counter()
    images = np.array([np.array(mi.render(scene, spp=spp, seed=seed * 1000 + i))[:, :, :3] for i in range(passes)],
                      dtype=np.float64)
    return images.mean(0), images.std(0, ddof=1) / math.sqrt(passes), time.perf_counter() - start


def render(case: Case, integrator: dict, spp: int, passes: int, seed: int = 1):
    """(mean (N, 3), stderr (N, 3), seconds excluding the first compile) of the first row."""
    mean, stderr, seconds = render_image(case, integrator, spp, passes, seed)
    return mean[0], stderr[0], seconds


def agrees(z: np.ndarray, passes: int = 16) -> bool:
    """z-scores (views, channels) from ``passes`` passes agree with 0: each within the two-sided
    1e-3 quantile of Student's t (``passes`` − 1 degrees of freedom, Bonferroni over the values;
    the pass means of the fast integrator's low-discrepancy sampler have heavier tails than a
    normal), and the green channel's sum of squares, after mapping each t to the normal score of
    the same tail probability (``validate.checks.integrators.normal_scores``), within the χ² 1e-3
    quantile. The χ² takes one channel per view: the channels share every path, so their z are
    nearly the same number (or its negative), not independent draws."""
    limit = student_t.ppf(1 - 1e-3 / (2 * z.size), passes - 1)
    green = normal_scores(z[:, 1], np.full(len(z), passes - 1))
    return bool(np.all(np.abs(z) < limit) and chi2.sf(np.sum(green ** 2), len(z)) > 1e-3)


@pytest.mark.parametrize("altitude", [2.0, 100e3])
def test_quadrature_transmittance_to_the_top_matches_float64(altitude):
    """Gauss–Legendre on the level pieces: |ΔT| < 1e-5 absolute and < 1e-4 relative where T > 1e-3,
    zenith to grazing (μ down to just above the horizon) and below."""
    setup_mode("rgb")
    core = FastCore(JitAtmosphere(EARTH, altitude))
    mus = np.array([1.0, 0.5, 0.2, 0.05, 0.01, 0.002, 0.0, -0.0002, -0.05, -0.15])
    if altitude > 1e3:
        mus = np.array([1.0, 0.3, 0.0, -0.1, -0.14, -0.16, -0.17, -0.175, -0.5, -0.9])
    d = np.stack([np.sqrt(1 - mus ** 2), np.zeros_like(mus), mus], axis=1)
    q = mi.Vector3d(np.zeros_like(mus), np.zeros_like(mus), np.full_like(mus, core.r0))
    _, beta_t = core.betas(mi.UnpolarizedSpectrum(0.0))
    got = np.array(core.transmittance_along(q, mi.Vector3d(d.T), beta_t)).T
    expected = np.array([sun_transmittance(EARTH, np.array(RGB_WAVELENGTHS), altitude, mu) for mu in mus])
    assert np.all(np.abs(got - expected) < 1e-5), (got, expected)
    big = expected > 1e-3
    assert np.all(np.abs(got - expected)[big] / expected[big] < 1e-4)


#: (elevation, azimuth) of the views, sun at azimuth 0: zenith, near-sun, near-horizon, anti-solar.
SS_VIEWS = [(90, 0), (45, 0), (12, 3), (3, 0), (0.5, 180), (20, 180), (1, 90), (60, 45)]


TWILIGHT_VIEWS = [(5, 0), (20, 0), (45, 0), (80, 90)]


@pytest.mark.parametrize("sun_elevation", [10.0, -3.0])
def test_single_scattering_agrees_with_float64_quadrature(sun_elevation):
    """Sun 10° (8 views) and −3° (twilight: the proposal ignores the planet's shadow, so noisier)."""
    setup_mode("rgb")
    case = directions_case(SS_VIEWS if sun_elevation > 0 else TWILIGHT_VIEWS, sun_elevation)
    radiance, stderr, seconds = render(case, fast_dict(case, 2), spp=1024 if sun_elevation > 0 else 4096, passes=16)
    reference = np.array([single_scattering_radiance(EARTH, case.observer_altitude, case.sun_direction, np.array(d),
                                                     case.wavelengths) for d in case.camera["directions"]])
    z = (radiance - reference) / stderr
    relative = stderr / reference
    print(f"sun {sun_elevation}°: max rel stderr {relative.max():.4f}, {seconds:.2f} s, z {np.round(z, 2).tolist()}")
    assert np.all(relative <= (0.01 if sun_elevation > 0 else 0.03))
    assert agrees(z), z
    assert not agrees(z - 0.03 / relative)  # a 3 % bias would show


def test_single_scattering_is_more_efficient_than_volpathmis():
    """variance × time per pixel and channel, volpathmis over fast (max_depth 2, sun 10°)."""
    setup_mode("rgb")
    case = directions_case([(90, 0), (45, 0), (3, 0), (20, 180)])
    fast = render(case, fast_dict(case, 2), spp=1024, passes=16)
    stock = render(case, integrator_dict("volpathmis", 2), spp=8192, passes=16)
    ratio = (stock[1] ** 2 * stock[2]) / (fast[1] ** 2 * fast[2])
    print(f"efficiency fast/volpathmis (single scattering): median {np.median(ratio):.0f}, min {ratio.min():.1f}",
          np.round(ratio, 1).tolist(), fast[2], stock[2])
    # Measured 1–300× per pixel and channel (least near the horizon, most at the zenith in red).
    assert np.exp(np.mean(np.log(ratio))) > 2


def test_multiple_scattering_agrees_with_volpathmis():
    setup_mode("rgb")
    case = directions_case([(90, 0), (45, 0), (3, 0), (20, 180)])
    fast = render(case, fast_dict(case, 4), spp=1024, passes=16)
    stock = render(case, integrator_dict("volpathmis", 4), spp=16384, passes=16, seed=2)
    z = (fast[0] - stock[0]) / np.hypot(fast[1], stock[1])
    ratio = (stock[1] ** 2 * stock[2]) / (fast[1] ** 2 * fast[2])
    print(f"max_depth 4: z {np.round(z, 2).tolist()}, efficiency median {np.median(ratio):.0f}")
    assert np.all(fast[1] / fast[0] < 0.01)
    assert agrees(z), z


def test_spectral_single_scattering_agrees_with_volpathmis():
    setup_mode("spectral")
    case = directions_case([(45, 0), (3, 0)], mode="spectral")
    fast = render(case, fast_dict(case, 2), spp=512, passes=8)
    stock = render(case, integrator_dict("volpathmis", 2), spp=8192, passes=8, seed=2)
    z = (fast[0] - stock[0]) / np.hypot(fast[1], stock[1])
    print(f"spectral: z {np.round(z, 2).tolist()}")
    assert np.all(np.isfinite(fast[0])) and np.all(fast[1] / fast[0] < 0.02)
    assert agrees(z), z


LIT = EARTH.with_albedo(0.3)
#: Nadir from 2 m, and a sky view at 20° away from the sun (the ground's light scattered back).
GROUND_VIEWS = [(-90, 0), (20, 180)]
GROUND_DEPTH = 8


def test_lit_ground_agrees_with_volpathmis():
    """Albedo 0.3, sun 30°, max_depth 8: nadir and a 20° sky view vs volpathmis; the sky view is
    visibly brighter than over a black ground (so the ground's light into the sky is tested)."""
    setup_mode("rgb")
    case = directions_case(GROUND_VIEWS, 30.0, atmosphere=LIT)
    fast = render(case, fast_dict(case, GROUND_DEPTH), spp=1024, passes=16)
    stock = render(case, integrator_dict("volpathmis", GROUND_DEPTH), spp=8192, passes=16, seed=2)
    black_case = directions_case(GROUND_VIEWS[1:], 30.0)
    black = render(black_case, fast_dict(black_case, GROUND_DEPTH), spp=1024, passes=16, seed=3)
    z = (fast[0] - stock[0]) / np.hypot(fast[1], stock[1])
    ratio = (stock[1] ** 2 * stock[2]) / (fast[1] ** 2 * fast[2])
    print(f"lit ground: z {np.round(z, 2).tolist()}, efficiency {np.round(ratio, 1).tolist()}, "
          f"{fast[2]:.2f} s fast, {stock[2]:.2f} s stock")
    assert np.all(fast[1] / fast[0] < 0.01)
    assert agrees(z), z
    gain = (fast[0][1] - black[0][0]) / np.hypot(fast[1][1], black[1][0])
    assert np.all(gain > 5), gain


def test_lit_ground_matches_the_closed_form():
    """Nadir from 2 m = a/π·(T_sun μ_sun + E_sky), E_sky the cosine-weighted integral of a 16×64
    latlong fast render of the same (lit-ground) sky (64 rows: the per-row ∫cos dΩ weights of
    pixel means are exact to ~0.02 %; 16 rows are off by ~0.3 %, as much as the noise)."""
    setup_mode("rgb")
    sun_elevation, width, height = 30.0, 16, 64
    sky_case = Case(LIT, math.radians(sun_elevation), camera={"projection": "latlong", "width": width,
                                                              "height": height})
    sky, sky_err, sky_seconds = render_image(sky_case, fast_dict(sky_case, GROUND_DEPTH), spp=64, passes=8, seed=4)
    rows = np.radians(90.0 - 180.0 * np.arange(height + 1) / height)
    weight = (2 * np.pi / width) * (np.sin(rows[:-1]) ** 2 - np.sin(rows[1:]) ** 2) / 2
    upper = slice(0, height // 2)
    e_sky = np.einsum("r,rwc->c", weight[upper], sky[upper])
    e_sky_err = np.sqrt(np.einsum("r,rwc->c", weight[upper] ** 2, sky_err[upper] ** 2))
    mu_sun = math.sin(math.radians(sun_elevation))
    direct = sun_transmittance(LIT, sky_case.wavelengths, 0.0, mu_sun) * mu_sun
    expected = LIT.ground_albedo / np.pi * (direct + e_sky)
    expected_err = LIT.ground_albedo / np.pi * e_sky_err
    case = directions_case(GROUND_VIEWS[:1], sun_elevation, atmosphere=LIT)
    nadir, nadir_err, seconds = render(case, fast_dict(case, GROUND_DEPTH), spp=1024, passes=16, seed=5)
    z = (nadir[0] - expected) / np.hypot(nadir_err[0], expected_err)
    print(f"closed form: nadir {nadir[0]}, expected {expected}, z {np.round(z, 2).tolist()}, "
          f"sky {sky_seconds:.2f} s, nadir {seconds:.2f} s")
    assert np.all(np.hypot(nadir_err[0], expected_err) < 0.01 * expected)
    assert np.all(np.abs(z) < 3.5), (nadir[0], expected, z)


# --------------------------------------------------------------------------- AOVs and shapes

AOV_VIEWS = [(90, 0), (20, 180), (3, 0), (-1, 0), (-30, 90)]


def render_passes(scene, spp: int, passes: int, seed: int = 1) -> np.ndarray:
    """(passes, N, channels) of the first film row: R, G, B, then the AOVs."""
    return np.array([np.array(mi.render(scene, spp=spp, seed=seed * 1000 + i))[0] for i in range(passes)],
                    dtype=np.float64)


def aov(images: np.ndarray, name: str) -> np.ndarray:
    """An AOV's channels of ``render_passes`` output."""
    from skyref.plugins.fast import aov_names

    names = ["R", "G", "B"] + aov_names()
    index = [names.index(n) for n in names if n.split(".")[0] == name]
    return images[..., index]


def test_aovs_decompose_the_radiance_and_give_the_view_transmittance():
    """Per pass: orders 1 + 2 + 3+ = R and R = surface·T + inscatter (T is exact per direction);
    T against the float64 transmittance to the top or the ground (1e-5), depth the ground distance."""
    from skyref.atmosphere.optical_depth import transmittance
    from skyref.atmosphere.planet import ground_distance

    setup_mode("rgb")
    case = directions_case(AOV_VIEWS, 30.0, atmosphere=LIT)
    images = render_passes(sky_scene(case, {**fast_dict(case, GROUND_DEPTH), "ground_albedo": 0.3, "aovs": True}),
                           64, 4)
    radiance = images[..., :3]
    orders = aov(images, "order1") + aov(images, "order2") + aov(images, "order3")
    assert np.allclose(orders, radiance, rtol=1e-5, atol=1e-9)
    view_t, surface, inscatter = aov(images, "transmittance"), aov(images, "surface"), aov(images, "inscatter")
    assert np.allclose(surface * view_t + inscatter, radiance, rtol=1e-4, atol=1e-9)
    assert np.all(surface[:, 3:] > 0) and np.all(surface[:, :3] == 0)  # the ground views see the lit ground
    mus = np.sin(np.radians([e for e, _ in AOV_VIEWS]))
    wavelengths = case.wavelengths
    ground = ground_distance(2.0, mus, EARTH.ground_radius)
    expected = np.array([transmittance(EARTH, wavelengths, 2.0, mu, d) if np.isfinite(d)
                         else sun_transmittance(EARTH, wavelengths, 2.0, mu) for mu, d in zip(mus, ground)])
    assert np.all(np.abs(view_t - expected) < 1e-5), (view_t[0], expected)
    depth = aov(images, "depth")[..., 0]
    assert np.all(np.isinf(depth[:, :3])) and np.allclose(depth[:, 3:], ground[3:], rtol=1e-4)


def panel(centre, normal, size: float, albedo: float) -> dict:
    """A square diffuse rectangle of side ``size`` (m) at ``centre`` facing along ``normal``."""
    n = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    return {"type": "rectangle", "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [albedo] * 3}},
            "to_world": mi.ScalarTransform4f().look_at(origin=list(centre), target=list(np.asarray(centre) + n),
                                                       up=[0, 0, 1] if abs(n[2]) < 0.9 else [1, 0, 0])
            @ mi.ScalarTransform4f().scale([size / 2, size / 2, 1])}


def test_scene_shapes_are_seen_lit_and_cast_shadows():
    """A diffuse panel 1 km away facing the observer, sun 30° behind the observer, single
    scattering: its surface AOV is a/π·(n·s)·T_sun·E, its depth and transmittance those of the
    1 km segment; a roof above it makes the panel and the air under the roof dark."""
    from skyref.atmosphere.optical_depth import transmittance

    setup_mode("rgb")
    views = [(0.0, 0.0), (30, 0)]   # the panel's centre, and the sky above it
    case = Case(EARTH, math.radians(30.0), math.radians(180.0), camera={
        "projection": "directions", "width": 2, "height": 1,
        "directions": [sun_direction(math.radians(e), math.radians(a)).tolist() for e, a in views]})
    shapes = {"panel": panel([1000.0, 0.0, 2.0], [-1, 0, 0], 200.0, 0.5)}
    images = render_passes(sky_scene(case, {**fast_dict(case, 2), "aovs": True}, shapes), 1024, 8)
    # The sun seen from the panel's centre, 1 km away: its local zenith is tilted by 1 km/R (the sun's
    # transmittance there is 3e-4 lower in blue than at the observer).
    centre = np.array([1000.0, 0.0, 2.0 + EARTH.ground_radius])
    mu_sun = float(np.dot(case.sun_direction, centre / np.linalg.norm(centre)))
    n_dot_s = math.cos(math.radians(30.0))
    expected = 0.5 / np.pi * n_dot_s * sun_transmittance(EARTH, case.wavelengths,
                                                         np.linalg.norm(centre) - EARTH.ground_radius, mu_sun)
    surface = aov(images, "surface")[:, 0]   # the surface branch is taken with probability 1 − q = 0.5
    mean, stderr = surface.mean(0), surface.std(0, ddof=1) / math.sqrt(len(surface))
    assert np.all(stderr < 0.01 * expected) and np.all(np.abs(mean - expected) < 4 * stderr + 1e-4 * expected), \
        (mean, stderr, expected)
    assert np.allclose(aov(images, "depth")[:, 0, 0], 1000.0, rtol=1e-5)
    assert np.all(np.abs(aov(images, "transmittance")[:, 0] - transmittance(EARTH, case.wavelengths, 2.0, 0.0, 1000.0))
                  < 1e-5)
    roof = {**shapes, "roof": panel([500.0, 0.0, 400.0], [0, 0, -1], 3000.0, 0.0)}
    shaded = render_passes(sky_scene(case, {**fast_dict(case, 2), "aovs": True}, roof), 256, 4)
    assert np.all(aov(shaded, "surface")[:, 0] == 0)
    assert np.all(shaded[:, 0, :3].mean(0) < 0.5 * images[:, 0, :3].mean(0))


def test_a_whole_image_agrees_with_volpathmis():
    """χ² over the sky pixels of a 16×8 latlong image (sun 20°, black ground, max_depth 4): the rows
    wholly above the horizon, chosen by ``validate.checks.integrators.compared`` (whose docstring
    says why the horizon row and the rows below it are left out), as ``skyref validate`` does."""
    from skyref.validate.checks import integrators

    setup_mode("rgb")
    case = integrators.sky_case(16, 8)
    depth = integrators.MAX_DEPTH
    fast, fast_err, _ = render_image(case, fast_dict(case, depth), spp=256, passes=16)
    stock, stock_err, _ = render_image(case, integrator_dict("volpathmis", depth), spp=4096, passes=16, seed=2)
    mask = integrators.compared(fast, stock)
    z = integrators.z_scores(fast, fast_err, stock, stock_err, mask)
    print(f"whole image: {len(z)} pixels, max |z| {np.abs(z).max():.2f}, chi2/dof {np.mean(z[:, 1] ** 2):.2f}")
    assert mask[:4].all()   # the sky rows
    assert agrees(z), z


# --------------------------------------------------------------------------- hard skies (issue 14)

HAZE = load_atmosphere("earth-preetham", 5.0).with_albedo(0.0)
MARS = load_atmosphere("mars").with_albedo(0.0)
#: name → (atmosphere, sun elevation (deg), views, volpathmis spp): thick haze, twilight (most of the
#: camera ray in the planet's shadow) and Mars's dust at a low sun, where multiple scattering carries
#: most of the light. volpathmis gets what it needs for the 3 % bias check (measured: fast is 120×
#: more efficient in haze, 230× in twilight, 2× on Mars).
HARD_SKIES = {
    "haze": (HAZE, 20.0, [(90, 0), (30, 0), (5, 90), (20, 180)], 16384),
    "twilight": (EARTH, -4.0, [(5, 0), (20, 0), (45, 0), (80, 90)], 65536),
    "mars": (MARS, 2.0, [(5, 0), (30, 0), (60, 180)], 65536),
}


@pytest.mark.parametrize("sky", HARD_SKIES)
def test_hard_skies_agree_with_volpathmis(sky):
    """max_depth 4 (orders 1–3), per view and channel within the Student-t/χ² bounds of ``agrees``,
    each side at ≤ 2 % relative standard error; a 3 % bias of the fast side would fail."""
    setup_mode("rgb")
    atmosphere, sun_elevation, views, stock_spp = HARD_SKIES[sky]
    case = directions_case(views, sun_elevation, atmosphere=atmosphere)
    fast = render(case, fast_dict(case, 4), spp=1024, passes=16)
    stock = render(case, integrator_dict("volpathmis", 4), spp=stock_spp, passes=16, seed=2)
    z = (fast[0] - stock[0]) / np.hypot(fast[1], stock[1])
    ratio = (stock[1] ** 2 * stock[2]) / (fast[1] ** 2 * fast[2])
    print(f"{sky}: z {np.round(z, 2).tolist()}, rel {np.round(fast[1] / fast[0], 4).tolist()}, "
          f"efficiency median {np.median(ratio):.1f}, {fast[2]:.1f} s fast, {stock[2]:.1f} s stock")
    assert np.all(fast[1] / fast[0] < 0.02) and np.all(stock[1] / stock[0] < 0.05)
    assert agrees(z), z
    assert not agrees((fast[0] * 1.03 - stock[0]) / np.hypot(fast[1], stock[1]))


# --------------------------------------------------------------------------- splitting

def test_split_count_spends_a_clear_earth_sample_on_cheap_atmospheres():
    """1 on every Earth preset (its segments set the budget), 4 on Mars (8 pieces, 2 constituents)."""
    from skyref.plugins.fast import split_count

    presets = ("earth-bruneton", "earth-preetham", "earth-physical")
    assert [split_count(load_atmosphere(p)) for p in presets] == [1, 1, 1]
    assert split_count(MARS) == 4
    setup_mode("rgb")
    with pytest.raises(InputError, match="split"):
        FastCore(JitAtmosphere(EARTH, 2.0), split=-1)


def test_splitting_keeps_the_estimate():
    """Three continuations per camera sample against one, all orders (Russian roulette on K·W), over a
    lit ground (views down split at the ground point): the same radiance within the Student-t/χ²
    bounds, and the split side's standard error lower per sample (not in every view: near the sun
    single scattering carries the light)."""
    setup_mode("rgb")
    case = directions_case([(5, 0), (30, 90), (60, 180), (85, 0), (-10, 90), (-45, 0)], 10.0,
                           atmosphere=EARTH.with_albedo(0.3))
    lit = {"ground_albedo": 0.3, "max_depth": -1}
    one = render(case, {**fast_dict(case, -1), **lit, "split": 1}, spp=1024, passes=16)
    three = render(case, {**fast_dict(case, -1), **lit, "split": 3}, spp=1024, passes=16, seed=2)
    z = (three[0] - one[0]) / np.hypot(three[1], one[1])
    print(f"split 3 vs 1: z {np.round(z, 2).tolist()}, stderr ratio {np.round(three[1] / one[1], 2).tolist()}")
    assert agrees(z), z
    assert not agrees((three[0] * 1.03 - one[0]) / np.hypot(three[1], one[1]))
    assert np.median(three[1] / one[1]) < 0.85  # each ratio is itself a 16-pass estimate
