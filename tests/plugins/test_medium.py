"""The ``skyref_atmosphere`` medium (plugins/medium.py, plugins/jit_atmosphere.py)
against the float64 numpy atmosphere (atmosphere/atmosphere.py) and planet
geometry (atmosphere/planet.py), in the observer-local frame of DESIGN.md
("Numerics": observer at the origin, planet centre at (0, 0, −(R_g + h_obs))).

Points and rays are made in float64, rounded to float32 (what Mitsuba holds) and
the references are computed in float64 from the rounded values, so the only
differences left are the plugin's own float32 arithmetic.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from functools import cache

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

from skyref.atmosphere.atmosphere import Atmosphere
from skyref.atmosphere.planet import altitude_of_point, horizon_dip, sphere_distances, top_distance
from skyref.atmosphere.presets import load_atmosphere, preset_names
from skyref.atmosphere.spectrum import RGB_WAVELENGTHS
from skyref.plugins import use_mode
from skyref.plugins.jit_atmosphere import TABLE_WAVELENGTHS, JitAtmosphere, atmosphere_property
from skyref.plugins.medium import TOP_MARGIN

PRESETS = preset_names()
#: Observer altitudes (m): on the ground, eye height, an aircraft, and space for the
#: 60 km presets (the top of the 100 km ones).
OBSERVER_ALTITUDES = (0.5, 2.0, 10e3, 100e3)
CASES = [(name, h) for name in PRESETS for h in OBSERVER_ALTITUDES]
CASE_IDS = [f"{name}-h{h:g}" for name, h in CASES]

#: Relative tolerance of a float32 coefficient. The plugin rounds the (float64) altitude
#: to float32 (relative 6e-8) and evaluates exp(−h/H) in float32: relative error
#: ≈ (h/H + 2)·1.2e-7, 3.6e-6 at h/H = 28 where ρ = 7e-13, below which ATOL takes over.
RTOL = 1e-5
#: Absolute tolerance as a fraction of the channel's majorant (σ at ρ ≈ 1e-12, where
#: float32 exp of a large argument and denormals lose their relative precision).
ATOL_FRACTION = 1e-12


@pytest.fixture(scope="module", autouse=True)
def rgb():
    use_mode("rgb")


@cache
def atmosphere(name: str) -> Atmosphere:
    return load_atmosphere(name)


def medium_dict(atmosphere: Atmosphere, observer_altitude: float) -> dict:
    """The plugin's dictionary (module docstring of plugins/medium.py), phase left out."""
    return {"type": "skyref_atmosphere", "atmosphere": atmosphere_property(atmosphere),
            "observer_altitude": observer_altitude}


def points_at(atmosphere: Atmosphere, observer_altitude: float, h, s, phi) -> np.ndarray:
    """Points (n, 3) at altitude h (m), great-circle distance s (m) from below the observer,
    azimuth φ, in the observer frame. z = r cos θ − r0 is written (h − h_obs) − 2 r sin²(θ/2)
    so that it is exact to float64 near the observer."""
    r = atmosphere.ground_radius + h
    theta = s / atmosphere.ground_radius
    z = (h - observer_altitude) - 2 * r * np.sin(theta / 2) ** 2
    return np.stack([r * np.sin(theta) * np.cos(phi), r * np.sin(theta) * np.sin(phi), z], axis=-1)


def unit_vectors(rng: np.random.Generator, n: int) -> np.ndarray:
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def sample_points(atmosphere: Atmosphere, observer_altitude: float, seed: int) -> np.ndarray:
    """float32 points (n, 3): random directions × distances 1 m–2000 km, points near the
    observer, near and just below the ground (h ∈ [−10, 100] m, up to 1000 km away) and
    around the top of the atmosphere (±100 m, up to 2000 km away)."""
    rng = np.random.default_rng(seed)
    n = 400
    far = unit_vectors(rng, n) * np.exp(rng.uniform(np.log(1.0), np.log(2e6), n))[:, None]
    far[:3] = [[0.0, 0.0, 2e6], [2e6, 0.0, 0.0], [0.0, 0.0, -2e6]]  # zenith, horizontal, nadir (in the planet)
    near = unit_vectors(rng, n) * rng.uniform(0, 100, n)[:, None]
    ground_h = np.concatenate([[-10.0, -10.0, -1e-3, 0.0, 0.0, 1e-3], rng.uniform(-10, 100, n - 6)])
    ground = points_at(atmosphere, observer_altitude, ground_h, rng.uniform(0, 1e6, n), rng.uniform(0, 2 * np.pi, n))
    top_h = atmosphere.thickness + rng.uniform(-100, 100, n)
    top = points_at(atmosphere, observer_altitude, top_h, rng.uniform(0, 2e6, n), rng.uniform(0, 2 * np.pi, n))
    return np.concatenate([far, near, ground, top]).astype(np.float32)


def reference_altitude(atmosphere: Atmosphere, observer_altitude: float, p32: np.ndarray) -> np.ndarray:
    """float64 altitude of the float32 points."""
    return altitude_of_point(p32.astype(np.float64), observer_altitude, atmosphere.ground_radius)


def reference_coefficients(atmosphere: Atmosphere, h: np.ndarray, wavelengths: np.ndarray):
    """(σs, σt), shape (n, len(wavelengths)), at max(h, 0) as the plugin evaluates densities."""
    h = np.maximum(h, 0.0)
    return atmosphere.scattering_coefficient(h, wavelengths), atmosphere.extinction_coefficient(h, wavelengths)


def reference_majorant(atmosphere: Atmosphere, wavelengths: np.ndarray) -> np.ndarray:
    """Σ_c max_{h ≥ 0} ρ_c(h)·βex,c(λ), the max found on a fine grid including the breakpoints."""
    grid = np.concatenate([np.linspace(0.0, 2 * atmosphere.thickness, 20001),
                           *[c.density.breakpoints for c in atmosphere.constituents]])
    grid = grid[grid >= 0]
    return sum(np.max(c.density(grid)) * per_sample(c.extinction, wavelengths) for c in atmosphere.constituents)


def per_sample(values_at, wavelengths: np.ndarray) -> np.ndarray:
    """A coefficient β(λ) evaluated at wavelengths of any shape."""
    return values_at(np.ravel(wavelengths)).reshape(np.shape(wavelengths))


def evaluate(medium: mi.Medium, p32: np.ndarray, wavelengths: np.ndarray | None = None, active=True):
    """(σs, σn, σt, majorant) of the medium at p32, each (n, channels) float64."""
    mei = dr.zeros(mi.MediumInteraction3f, len(p32))
    mei.p = mi.Point3f(*(mi.Float(p32[:, k]) for k in range(3)))
    if wavelengths is not None:
        mei.wavelengths = mi.Spectrum(*(mi.Float(wavelengths[:, k]) for k in range(wavelengths.shape[1])))
    sigma_s, sigma_n, sigma_t = medium.get_scattering_coefficients(mei, active)
    majorant = medium.get_majorant(mei)
    dr.eval(sigma_s, sigma_n, sigma_t, majorant)
    sigma_s, sigma_n, sigma_t, majorant = (np.array(x, dtype=np.float64).T
                                           for x in (sigma_s, sigma_n, sigma_t, majorant))
    return sigma_s, sigma_n, sigma_t, np.broadcast_to(majorant, sigma_t.shape)  # a constant majorant has width 1


def assert_close(got: np.ndarray, expected: np.ndarray, rtol: np.ndarray | float, atol: np.ndarray, what: str):
    error = np.abs(got - expected)
    bound = rtol * np.abs(expected) + atol
    bad = error > bound
    assert not bad.any(), (f"{what}: {bad.sum()} of {bad.size} off, worst ratio {np.max(error / bound):.3g} "
                           f"at {np.unravel_index(np.argmax(error / bound), bad.shape)}")


# ---- 1. RGB: σs, σt against numpy, σn = majorant − σt ≥ 0 --------------------------------------

@pytest.fixture(scope="module")
def rgb_results():
    """For each case: points, float64 altitudes, and the medium's (σs, σn, σt, majorant)."""
    results = {}
    for seed, (name, h_obs) in enumerate(CASES):
        a = atmosphere(name)
        p32 = sample_points(a, h_obs, seed)
        results[name, h_obs] = (p32, reference_altitude(a, h_obs, p32),
                                evaluate(mi.load_dict(medium_dict(a, h_obs)), p32))
    return results


@pytest.mark.parametrize("name, h_obs", CASES, ids=CASE_IDS)
def test_rgb_coefficients_match_numpy_at_float64_altitude(rgb_results, name, h_obs):
    a = atmosphere(name)
    p32, h, (sigma_s, _, sigma_t, majorant) = rgb_results[name, h_obs]
    wavelengths = np.array(RGB_WAVELENGTHS)
    expected_s, expected_t = reference_coefficients(a, h, wavelengths)
    atol = ATOL_FRACTION * reference_majorant(a, wavelengths)
    assert_close(sigma_s, expected_s, RTOL, atol, "sigma_s")
    assert_close(sigma_t, expected_t, RTOL, atol, "sigma_t")
    # The comparison has power: the 0.5 m float32 quantisation of a radius (DESIGN.md) would
    # fail it at the ground points.
    ground = np.abs(h) < 100
    _, shifted_t = reference_coefficients(a, h[ground] + 0.5, wavelengths)
    assert np.any(np.abs(shifted_t - expected_t[ground]) > RTOL * expected_t[ground] + atol)
    # The sample covers what it should.
    assert h.min() < -5 and np.any(np.abs(h) < 0.1) and np.any(np.abs(h - a.thickness) < 10) and h.max() > 1.9e6


@pytest.mark.parametrize("name, h_obs", CASES, ids=CASE_IDS)
def test_rgb_null_coefficient_is_majorant_minus_extinction_and_non_negative(rgb_results, name, h_obs):
    a = atmosphere(name)
    _, h, (_, sigma_n, sigma_t, majorant) = rgb_results[name, h_obs]
    expected_majorant = reference_majorant(a, np.array(RGB_WAVELENGTHS))
    np.testing.assert_allclose(majorant[0], expected_majorant, rtol=1e-6)
    assert np.all(sigma_n >= 0), f"sigma_n < 0 at h = {h[np.any(sigma_n < 0, axis=1)][:5]}"
    np.testing.assert_allclose(sigma_n, majorant - sigma_t, rtol=0, atol=1e-6 * expected_majorant.max())
    # Below the ground (h < 0) the densities are those of h = 0: σn = majorant − σt(0).
    below = h < 0
    assert below.sum() >= 2
    _, ground_t = reference_coefficients(a, np.zeros(1), np.array(RGB_WAVELENGTHS))
    np.testing.assert_allclose(sigma_t[below], np.broadcast_to(ground_t, sigma_t[below].shape), rtol=RTOL)


def test_inactive_lanes_get_zero_coefficients():
    a = atmosphere("earth-bruneton")
    p32 = (unit_vectors(np.random.default_rng(99), 64) * 50.0).astype(np.float32)  # near the observer: σ > 0
    active = np.arange(64) % 2 == 0
    medium = mi.load_dict(medium_dict(a, 2.0))
    masked = evaluate(medium, p32, active=mi.Bool(active))[:3]
    for sigma, full in zip(masked, evaluate(medium, p32)[:3]):
        assert np.all(full > 0)  # so the zeros below come from the mask
        assert np.all(sigma[~active] == 0) and np.array_equal(sigma[active], full[active])


# ---- 2. Spectral variant, in a subprocess (the other modules use the rgb variant) -------------

#: Reads cases from argv[1] (JSON) and points/wavelengths from argv[2] (npz), writes the
#: medium's (σs, σn, σt, majorant) per case to argv[3] (npz).
SPECTRAL_SCRIPT = textwrap.dedent("""
    import json, sys
    import drjit as dr, mitsuba as mi, numpy as np
    from skyref.plugins import use_mode
    use_mode("spectral")
    from skyref.atmosphere.presets import load_atmosphere
    from skyref.plugins.jit_atmosphere import atmosphere_property
    cases, data, out = json.loads(sys.argv[1]), np.load(sys.argv[2]), {}
    for i, (name, h_obs) in enumerate(cases):
        medium = mi.load_dict({"type": "skyref_atmosphere", "observer_altitude": h_obs,
                               "atmosphere": atmosphere_property(load_atmosphere(name))})
        p, lam = data[f"p{i}"], data[f"lam{i}"]
        mei = dr.zeros(mi.MediumInteraction3f, len(p))
        mei.p = mi.Point3f(*(mi.Float(p[:, k]) for k in range(3)))
        mei.wavelengths = mi.Spectrum(*(mi.Float(lam[:, k]) for k in range(lam.shape[1])))
        sigma_s, sigma_n, sigma_t = medium.get_scattering_coefficients(mei)
        majorant = medium.get_majorant(mei)
        dr.eval(sigma_s, sigma_n, sigma_t, majorant)
        for key, x in zip("sntm", (sigma_s, sigma_n, sigma_t, majorant)):
            out[f"{key}{i}"] = np.array(x, dtype=np.float64).T
    out["channels"] = np.array(dr.size_v(mi.Spectrum))
    np.savez(sys.argv[3], **out)
""")


def spectral_wavelengths(rng: np.random.Generator, n: int) -> np.ndarray:
    """float32 wavelengths (n, 4) uniform in 360–830 nm, the table's ends and knots included."""
    lam = rng.uniform(TABLE_WAVELENGTHS[0], TABLE_WAVELENGTHS[-1], (n, 4))
    lam[:3] = [[360.0, 830.0, 550.0, 440.5], [360.25, 829.75, 680.0, 400.0], [361.0, 829.0, 500.5, 700.0]]
    return lam.astype(np.float32)


def interpolation_rtol(wavelengths: np.ndarray) -> np.ndarray:
    """Bound on the relative error of linear interpolation in the 1 nm table.

    For a smooth β the error is ≤ (Δλ)²/8·|β''| with Δλ = 1 nm; for a power law λ^−α,
    β''/β = α(α + 1)/λ², so the bound is α(α + 1)/(8 λ²): 2.5/λ² for Rayleigh's α = 4
    (1.9e-5 at 360 nm); 3/λ² leaves room for α up to 4.4 (RayleighAir's effective
    exponent is ≈ 4.1). Tabulated coefficients (ozone, Mars) are piecewise linear with
    knots at whole nanometres, which the 1 nm table reproduces exactly.
    """
    return 3.0 / wavelengths.astype(np.float64) ** 2


@pytest.fixture(scope="module")
def spectral_results(tmp_path_factory):
    directory = tmp_path_factory.mktemp("spectral_medium")
    rng = np.random.default_rng(7)
    inputs = {}
    for i, (name, h_obs) in enumerate(CASES):
        p32 = sample_points(atmosphere(name), h_obs, 100 + i)[::2]
        inputs[f"p{i}"], inputs[f"lam{i}"] = p32, spectral_wavelengths(rng, len(p32))
    np.savez(directory / "in.npz", **inputs)
    run = subprocess.run([sys.executable, "-c", SPECTRAL_SCRIPT, json.dumps(CASES), str(directory / "in.npz"),
                          str(directory / "out.npz")], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    out = np.load(directory / "out.npz")
    assert int(out["channels"]) == 4
    return {case: (inputs[f"p{i}"], inputs[f"lam{i}"], *(out[f"{k}{i}"] for k in "snt"),
                   np.broadcast_to(out[f"m{i}"], out[f"t{i}"].shape)) for i, case in enumerate(CASES)}


@pytest.mark.parametrize("name, h_obs", CASES, ids=CASE_IDS)
def test_spectral_coefficients_match_numpy_at_sampled_wavelengths(spectral_results, name, h_obs):
    a = atmosphere(name)
    p32, lam32, sigma_s, sigma_n, sigma_t, majorant = spectral_results[name, h_obs]
    lam = lam32.astype(np.float64)
    h = np.maximum(reference_altitude(a, h_obs, p32), 0.0)
    rhos = [c.density(h)[:, None] for c in a.constituents]

    def total(coefficient_of, interpolate: bool) -> np.ndarray:
        if interpolate:  # float64 linear interpolation of the plugin's 1 nm table
            return sum(rho * np.interp(lam, TABLE_WAVELENGTHS, coefficient_of(c)(TABLE_WAVELENGTHS))
                       for rho, c in zip(rhos, a.constituents))
        return sum(rho * per_sample(coefficient_of(c), lam) for rho, c in zip(rhos, a.constituents))

    def scattering(c):
        return c.scattering

    def extinction(c):
        return c.extinction

    expected_majorant = reference_majorant(a, lam)
    atol = ATOL_FRACTION * expected_majorant
    for got, of, what in ((sigma_s, scattering, "sigma_s"), (sigma_t, extinction, "sigma_t")):
        # The table interpolation itself, to float32 precision ...
        assert_close(got, total(of, interpolate=True), RTOL, atol, f"{what} vs 1 nm table")
        # ... and the exact coefficient at λ, within the interpolation bound.
        assert_close(got, total(of, interpolate=False), RTOL + interpolation_rtol(lam), atol, f"{what} vs β(λ)")
    assert_close(majorant, expected_majorant, 1e-6 + interpolation_rtol(lam), 0.0, "majorant")
    assert np.all(sigma_n >= 0)
    np.testing.assert_allclose(sigma_n, majorant - sigma_t, rtol=0, atol=1e-6 * expected_majorant.max())


# ---- 3. Altitude without cancellation ---------------------------------------------------------

def test_altitude_near_observer_is_exact_where_naive_float32_is_not():
    a, h_obs = atmosphere("earth-bruneton"), 2.0
    rng = np.random.default_rng(11)
    p32 = (unit_vectors(rng, 2000) * rng.uniform(0, 100, 2000)[:, None]).astype(np.float32)
    p32[:2] = [[0, 0, 0], [0, 0, -h_obs]]  # the observer and the ground below it
    expected = reference_altitude(a, h_obs, p32)
    jit = JitAtmosphere(a, h_obs)
    got = np.array(jit.altitude(mi.Point3f(*(mi.Float(p32[:, k]) for k in range(3)))), dtype=np.float64)
    assert np.max(np.abs(got - expected)) < 1e-3
    assert abs(got[0] - h_obs) < 1e-6 and abs(got[1]) < 1e-6
    # The naive float32 formula |p − c| − R_g is off by up to a quarter metre here.
    c = np.float32(-(a.ground_radius + h_obs))
    naive = np.sqrt(p32[:, 0] ** 2 + p32[:, 1] ** 2 + (p32[:, 2] - c) ** 2) - np.float32(a.ground_radius)
    assert naive.dtype == np.float32
    assert np.max(np.abs(naive.astype(np.float64) - expected)) > 1e-2


def test_altitude_300_km_along_the_ground():
    a, h_obs = atmosphere("earth-bruneton"), 2.0
    rng = np.random.default_rng(12)
    n = 1000
    h = np.concatenate([[0.0], rng.uniform(0, 10, n - 1)])
    p32 = points_at(a, h_obs, h, 3e5 + rng.uniform(-1e3, 1e3, n), rng.uniform(0, 2 * np.pi, n)).astype(np.float32)
    expected = reference_altitude(a, h_obs, p32)
    assert np.all(np.abs(expected - h) < 0.1)  # the points really are near the ground
    got = np.array(JitAtmosphere(a, h_obs).altitude(mi.Point3f(*(mi.Float(p32[:, k]) for k in range(3)))),
                   dtype=np.float64)
    assert np.max(np.abs(got - expected)) < 0.05


# ---- 4. Ray segment with the top of the atmosphere --------------------------------------------

def ray_directions(rng: np.random.Generator, mu: np.ndarray) -> np.ndarray:
    """float32 unit directions with z = μ and random azimuths."""
    phi = rng.uniform(0, 2 * np.pi, mu.size)
    sin = np.sqrt(np.maximum((1 - mu) * (1 + mu), 0))
    return np.stack([sin * np.cos(phi), sin * np.sin(phi), mu], axis=-1).astype(np.float32)


def grazing_offsets() -> np.ndarray:
    small = 10.0 ** -np.arange(2, 9)
    return np.concatenate([-small, [0.0], small])


def segments(medium: mi.Medium, d32: np.ndarray):
    """(hit, t_enter, t_exit) of rays from the observer (the origin) along d32."""
    ray = mi.Ray3f(mi.Point3f(0.0, 0.0, 0.0), mi.Vector3f(*(mi.Float(d32[:, k]) for k in range(3))))
    hit, t_enter, t_exit = medium.intersect_aabb(ray)
    dr.eval(hit, t_enter, t_exit)
    return np.array(hit), np.array(t_enter, dtype=np.float64), np.array(t_exit, dtype=np.float64)


def float64_mu(d32: np.ndarray) -> np.ndarray:
    d = d32.astype(np.float64)
    return np.clip(d[:, 2] / np.linalg.norm(d, axis=-1), -1, 1)


INSIDE = [(name, h) for name in PRESETS for h in (2.0, 10e3)]


def medium_top(a) -> float:
    """Radius (m) of the medium's bounding sphere: the top of the atmosphere plus TOP_MARGIN."""
    return a.top_radius * (1 + TOP_MARGIN)


@pytest.mark.parametrize("name, h_obs", INSIDE, ids=[f"{n}-h{h:g}" for n, h in INSIDE])
def test_top_segment_from_inside_the_atmosphere(name, h_obs):
    a = atmosphere(name)
    rng = np.random.default_rng(21)
    dip = -np.sin(horizon_dip(h_obs, a.ground_radius))  # ground horizon: grazing the ground
    mu = np.concatenate([[1.0, -1.0, 0.0], rng.uniform(-1, 1, 500), dip + grazing_offsets(), grazing_offsets()])
    d32 = ray_directions(rng, mu)
    hit, t_enter, t_exit = segments(mi.load_dict(medium_dict(a, h_obs)), d32)
    expected_exit = top_distance(h_obs, float64_mu(d32), a.ground_radius, medium_top(a))
    assert hit.all()
    assert np.all(t_enter == 0)  # never clipped at the start (see top_segment)
    np.testing.assert_allclose(t_exit, expected_exit, rtol=1e-6)
    assert np.all(t_exit >= top_distance(h_obs, float64_mu(d32), a.ground_radius, a.top_radius))


#: From space, 40 km above the top: earth-bruneton and earth-preetham are the 100 km above a 60 km atmosphere.
SPACE = [(name, atmosphere(name).thickness + 40e3) for name in PRESETS]


@pytest.mark.parametrize("name, h_obs", SPACE, ids=[f"{n}-h{h:g}" for n, h in SPACE])
def test_top_segment_from_space(name, h_obs):
    a = atmosphere(name)
    rng = np.random.default_rng(22)
    r0, top = a.ground_radius + h_obs, medium_top(a)
    tangent = -np.sqrt((r0 - top) * (r0 + top)) / r0  # grazing the medium's sphere
    mu = np.concatenate([[1.0, -1.0, 0.0], rng.uniform(-1, 1, 500), tangent + grazing_offsets()])
    d32 = ray_directions(rng, mu)
    hit, t_enter, t_exit = segments(mi.load_dict(medium_dict(a, h_obs)), d32)
    mu64 = float64_mu(d32)
    near, far = sphere_distances(h_obs, mu64, top - a.ground_radius, a.ground_radius)
    expected_hit = np.isfinite(far)
    assert np.array_equal(expected_hit, np.isfinite(top_distance(h_obs, mu64, a.ground_radius, top)))
    assert np.array_equal(hit, expected_hit)
    assert 100 < expected_hit.sum() < len(mu) - 100  # both kinds of ray are there
    grazing = np.abs(mu64 - tangent) < 1e-3
    assert hit[grazing].any() and (~hit[grazing]).any()
    assert np.all(t_enter[hit] == 0)
    np.testing.assert_allclose(t_exit[hit], far[hit], rtol=1e-6)
    assert np.all(t_enter[~hit] == np.inf) and np.all(t_exit[~hit] == -np.inf)


def test_top_exit_from_points_inside_the_atmosphere():
    """Rays leaving scattering vertices (up to 1000 km from the observer, 1 m–50 km high).

    Up to 50 km: near the top c = (h − H)(|q| + R_t) is ill-conditioned for the float32 origin."""
    a, h_obs = atmosphere("earth-bruneton"), 2.0
    rng = np.random.default_rng(23)
    n = 2000
    h = np.exp(rng.uniform(0, np.log(50e3), n))
    o32 = points_at(a, h_obs, h, rng.uniform(0, 1e6, n), rng.uniform(0, 2 * np.pi, n)).astype(np.float32)
    d32 = unit_vectors(rng, n).astype(np.float32)
    ray = mi.Ray3f(mi.Point3f(*(mi.Float(o32[:, k]) for k in range(3))),
                   mi.Vector3f(*(mi.Float(d32[:, k]) for k in range(3))))
    hit, t_enter, t_exit = mi.load_dict(medium_dict(a, h_obs)).intersect_aabb(ray)
    o, d = (o32.astype(np.float64),
            d32.astype(np.float64) / np.linalg.norm(d32.astype(np.float64), axis=-1, keepdims=True))
    q = o + [0.0, 0.0, a.ground_radius + h_obs]
    mu = np.clip(np.sum(q * d, axis=-1) / np.linalg.norm(q, axis=-1), -1, 1)
    expected = top_distance(reference_altitude(a, h_obs, o32), mu, a.ground_radius, medium_top(a))
    assert np.array(hit).all() and np.all(np.array(t_enter) == 0)
    np.testing.assert_allclose(np.array(t_exit, dtype=np.float64), expected, rtol=1e-6)
