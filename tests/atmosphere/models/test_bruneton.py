"""Bruneton 2017 against exact transmittance and single scattering, its own precomputation, and its limits.

Tables are built once per module: the default sizes with one scattering order (the single-scattering
and transmittance checks, whose errors are the default tables' interpolation and the implementation's
50-interval trapezoid), and small tables for the scattering-order series, the precomputation's
texel-exact checks, spectral mode and the presets. The bounds are measured values with a margin (the
measured figures are in ``benchmarks/README.md``, "Model tables: build times and accuracy").
"""

import math

import numpy as np
import pytest

from skyref.atmosphere import load_atmosphere
from skyref.atmosphere.atmosphere import Atmosphere, Constituent
from skyref.atmosphere.coefficients import ConstantCoefficient
from skyref.atmosphere.density import ExponentialDensity
from skyref.atmosphere.models import bruneton_tables as bt
from skyref.atmosphere.models.base import AERIAL, SKY, SUN, NotCovered
from skyref.atmosphere.models.bruneton import MODEL, NAME, Bruneton2017
from skyref.atmosphere.models.bruneton import combined_scattering as bt_combined
from skyref.atmosphere.models.nishita import MODEL as NISHITA
from skyref.atmosphere.optical_depth import sun_transmittance, transmittance
from skyref.atmosphere.phase import HenyeyGreenstein
from skyref.scenes.case import Case, sun_direction
from skyref.scenes.projection import pixel_directions

EARTH = load_atmosphere("earth-bruneton")
SMALL = bt.Sizes(transmittance=(128, 32), scattering=(16, 64, 16, 4), irradiance=(32, 8))
TINY = bt.Sizes(transmittance=(128, 32), scattering=(8, 32, 8, 4), irradiance=(16, 4))
SINGLE = Bruneton2017(scattering_orders=1)
#: Sky views (elevation, azimuth) in degrees, sun at azimuth 0: zenith, near and far from the sun,
#: near the horizon (0.2°, and 0.02° below the horizontal: above the 0.045° dip from 2 m).
VIEWS = [(90, 0), (60, 0), (45, 0), (45, 180), (40, 270), (30, 30), (20, 180), (11, 1), (10, 90), (5, 120), (5, 0),
         (3, 0), (1, 90), (1, 0), (0.2, 180), (-0.02, 30)]
#: Views from 100 km that cross the atmosphere without reaching the ground (the limb), or miss it.
LIMB = [(-9.5, 30), (-9.3, 150)]
MISS = [(-5, 0), (30, 90)]
GROUND = [(-1, 0), (-10, 180), (-60, 90)]


def unit(views) -> np.ndarray:
    return np.array([sun_direction(math.radians(e), math.radians(a)) for e, a in views])


@pytest.fixture(scope="module")
def single_tables():
    """The default-size tables with one order (earth-bruneton, rgb)."""
    return SINGLE.tables(Case(EARTH, math.radians(30.0)))


@pytest.fixture(scope="module")
def orders():
    """Small-table models with 1..4 scattering orders."""
    return {n: Bruneton2017(scattering_orders=n, sizes=SMALL) for n in (1, 2, 3, 4)}


# --- transmittance ------------------------------------------------------------------------------

def _exact_to_top(h, mu):
    return transmittance(EARTH, np.array([680.0, 550.0, 440.0]), h, mu, 1e7)


def test_transmittance_table_matches_the_exact_optical_depth(single_tables):
    p, rng = single_tables.parameters, np.random.default_rng(1)
    R, top = p.bottom_radius, p.top_radius - p.bottom_radius
    random = (rng.uniform(0, top, 2000), rng.uniform(-1, 1, 2000))
    h = np.concatenate([rng.uniform(0, 3000, 1000), rng.uniform(0, top, 1000)])
    grazing = (h, np.sin(-np.arccos(R / (R + h)) + rng.uniform(0, math.radians(2), 2000)))   # 0–2° above the horizon
    for (h, mu), bound in ((random, 3.5e-3), (grazing, 1e-3)):
        sky = ~bt.intersects_ground(p, R + h, mu)
        table = bt.transmittance_to_top(p, single_tables.transmittance, R + h[sky], mu[sky])
        np.testing.assert_allclose(np.moveaxis(table, 0, -1), _exact_to_top(h[sky], mu[sky]), rtol=0, atol=bound)


def test_transmittance_between_points_matches_the_exact_optical_depth(single_tables):
    p, rng = single_tables.parameters, np.random.default_rng(2)
    h, mu = rng.uniform(0, 20e3, 1500), rng.uniform(-1, 1, 1500)
    r = p.bottom_radius + h
    ground = bt.intersects_ground(p, r, mu)
    d = rng.uniform(0, 1, 1500) * bt.distance_to_boundary(p, r, mu, ground)
    table = bt.transmittance_along(p, single_tables.transmittance, r, mu, d, ground)
    exact = transmittance(EARTH, np.array([680.0, 550.0, 440.0]), h, mu, d)
    np.testing.assert_allclose(np.moveaxis(table, 0, -1), exact, rtol=0, atol=7e-3)


@pytest.mark.parametrize("distance", [30.0, 2e3, 4e4, 1e6])
def test_aerial_transmittance_matches_the_exact_optical_depth(single_tables, distance):
    # The ratio of two lookups: measured ≤ 1e-3 from 3° up, ≤ 9e-3 near and below the horizon. The
    # horizon hack replaces rays within 0.18° of the horizon (from 2 m) by rays 0.18° above it, whose
    # transmittance differs (the −0.02° view: 0.13 instead of 0.10 in red at 1000 km): left out here.
    case = Case(EARTH, math.radians(10.0))
    for views, bound in ((VIEWS[:12], 1.5e-3), (VIEWS[12:15] + GROUND, 1.2e-2)):
        t, _ = SINGLE.aerial_perspective(case, unit(views), distance)
        exact = transmittance(EARTH, case.wavelengths, case.observer_altitude, unit(views)[:, 2], distance)
        np.testing.assert_allclose(t, exact, rtol=0, atol=bound)


@pytest.mark.parametrize("altitude, elevation", [(2.0, 30.0), (2.0, 3.0), (2.0, 0.5), (10e3, -1.0), (100e3, 30.0),
                                                 (100e3, -12.0), (100e3, -30.0)])
def test_sun_transmittance_of_the_case(single_tables, altitude, elevation):
    case = Case(EARTH, math.radians(elevation), observer_altitude=altitude)
    exact = sun_transmittance(EARTH, case.wavelengths, altitude, math.sin(math.radians(elevation)))
    np.testing.assert_allclose(SINGLE.sun_transmittance(case), exact, rtol=0, atol=5e-4)   # measured ≤ 2.5e-4


# --- single scattering --------------------------------------------------------------------------

@pytest.mark.parametrize("altitude, elevation, views, bound", [
    (2.0, 30.0, VIEWS, 0.045), (2.0, 5.0, VIEWS, 0.05), (10e3, 10.0, VIEWS, 0.006), (100e3, 30.0, LIMB, 0.006)])
def test_one_order_matches_the_exact_single_scattering(single_tables, altitude, elevation, views, bound):
    # Measured: ≤ 4.3 % (median 0.2–0.6 %) from 2 m, mostly the implementation's 50-interval
    # trapezoid (Mie near the sun, blue near the horizon); ≤ 0.35 % from 10 km and on the limb.
    case = Case(EARTH, math.radians(elevation), observer_altitude=altitude)
    exact = NISHITA.sky_radiance(case, unit(views))
    relative = SINGLE.sky_radiance(case, unit(views)) / exact - 1
    assert np.max(np.abs(relative)) < bound and np.median(np.abs(relative)) < 0.01


def test_one_order_in_twilight_is_close_to_the_exact_single_scattering(single_tables):
    # The μs parameterisation is coarse below the horizon: measured ≤ 11 %, median 1.6 %, sun at −2°.
    case = Case(EARTH, math.radians(-2.0))
    relative = SINGLE.sky_radiance(case, unit(VIEWS[:10])) / NISHITA.sky_radiance(case, unit(VIEWS[:10])) - 1
    assert np.max(np.abs(relative)) < 0.15 and np.median(np.abs(relative)) < 0.03


def test_single_scattering_texels_are_the_implementations_trapezoid():
    # At a texel the table holds ComputeSingleScattering exactly: the per-sample rows and the
    # per-texel interpolation of the transmittance give the same sum as direct lookups.
    p = bt.parameters(EARTH, np.array([680.0, 550.0, 440.0]), SMALL, math.radians(120.0), 0.0)
    t_table = bt.transmittance_table(p)
    rayleigh, mie = bt.single_scattering_tables(p, t_table)
    for l, k, x in _texels(p, 40):
        r, mu, ground, mu_s, nu = _texel(p, l, k, x)
        d, w = _trapezoid(p, r, mu, ground)
        r_d = bt.radius_along(p, r, mu, d)
        seen = bt.transmittance_along(p, t_table, r, mu, d, np.full(d.shape, ground))
        seen = seen * bt.transmittance_to_sun(p, t_table, r_d, bt.cosine_along(r, mu_s, nu, d, r_d))
        for table, coefficient in ((rayleigh, p.rayleigh), (mie, p.mie)):
            direct = (seen * p.coefficient(coefficient, r_d)) @ w
            np.testing.assert_allclose(table[:, l, k, x], direct, rtol=2e-4, atol=1e-7 * direct.max())


def _texels(p, n):
    rng = np.random.default_rng(7)
    n_r, n_mu, n_mu_s, n_nu = p.sizes.scattering
    return zip(rng.integers(0, n_r, n), rng.integers(0, n_mu, n), rng.integers(0, n_nu * n_mu_s, n))


def _texel(p, l, k, x):
    """(r, μ, ground, μs, ν) of the scattering texel [l, k, x]."""
    n_mu_s = p.sizes.scattering[2]
    r = bt.scattering_radii(p)[l]
    mu, ground = bt.scattering_view_cosines(p, r)
    mu_s = bt.scattering_sun_cosines(p)
    return r, mu[k], ground[k], mu_s[x % n_mu_s], bt.scattering_nus(p, mu[k], mu_s)[x // n_mu_s, x % n_mu_s]


def _trapezoid(p, r, mu, ground):
    length = bt.distance_to_boundary(p, r, mu, ground)
    n = bt.SCATTERING_INTERVALS
    w = np.full(n + 1, length / n)
    w[[0, -1]] /= 2
    return np.linspace(0.0, length, n + 1), w


# --- multiple scattering ------------------------------------------------------------------------

def _reference_density(p, t_table, previous, ground_irradiance, r, mu, mu_s, nu):
    """J (nλ, n) at texels (n,) by ``ComputeScatteringDensity``'s own sum: the 16 × 32 midpoint
    grid in each texel's view frame, the incident radiance looked up per direction."""
    theta, phi, solid_angle = bt._midpoint_directions(bt.DENSITY_DIRECTIONS, hemisphere=False)
    sin_theta = np.sin(theta)[:, None]
    incident = np.stack([np.cos(phi) * sin_theta, np.sin(phi) * sin_theta, np.cos(theta)[:, None] + 0 * phi], -1)
    sin_mu = np.sqrt(1 - mu * mu)
    view = np.stack([sin_mu, 0 * mu, mu], -1)
    sun_x = np.where(sin_mu > 0, (nu - mu * mu_s) / np.where(sin_mu > 0, sin_mu, 1.0), 0.0)
    sun = np.stack([sun_x, np.sqrt(np.maximum(1 - sun_x ** 2 - mu_s ** 2, 0.0)), mu_s], -1)
    r_, mu_i = r[:, None, None], incident[..., 2]
    nu_i = np.einsum("abk,nk->nab", incident, sun)
    ground = bt.intersects_ground(p, r_, mu_i)
    radiance = previous(p, r_, mu_i, mu_s[:, None, None], nu_i, ground)
    d = np.where(ground, bt.distance_to_bottom(p, r_, mu_i), 0.0)
    mu_s_ground = bt.cosine_along(r_, mu_s[:, None, None], nu_i, d, bt.radius_along(p, r_, mu_i, d))
    reflected = (bt.transmittance_along(p, t_table, r_, mu_i, d, ground) * p.ground_albedo / np.pi
                 * bt.irradiance_lookup(p, ground_irradiance, p.bottom_radius, mu_s_ground))
    radiance = radiance + np.where(ground, reflected, 0.0)
    cosine = np.einsum("abk,nk->nab", incident, view)
    phase = (p.coefficient(p.rayleigh, r)[..., None, None] * p.rayleigh_phase(cosine)
             + p.coefficient(p.mie, r)[..., None, None] * p.mie_phase(cosine))
    return np.einsum("lnab,lnab,a->ln", radiance, phase, solid_angle)


def test_scattering_density_matches_the_implementations_per_texel_sum(single_tables):
    # The deviation of bruneton_tables (incident grid tied to the sun, convolved onto a view grid and
    # interpolated): measured ≤ 0.25 %, median 5e-5, at the default sizes for the second order.
    p, t_table = single_tables.parameters, single_tables.transmittance
    previous = bt.OrderRadiance(((single_tables.scattering, p.rayleigh_phase), (single_tables.single_mie, p.mie_phase)))
    direct_irradiance = bt.direct_irradiance_table(p, t_table)
    density = bt.scattering_density_table(p, t_table, previous, direct_irradiance)
    texels = np.array(list(_texels(p, 1500)))
    r, mu, _, mu_s, nu = (np.array(v) for v in zip(*(_texel(p, *t) for t in texels)))
    reference = _reference_density(p, t_table, previous, direct_irradiance, r, mu, mu_s, nu)
    table = density[:, texels[:, 0], texels[:, 1], texels[:, 2]]
    significant = reference > 1e-3 * reference.max(axis=1, keepdims=True)
    relative = np.abs(table - reference)[significant] / reference[significant]
    assert relative.max() < 5e-3 and np.median(relative) < 3e-4


def test_multiple_scattering_texels_are_the_implementations_trapezoid():
    # ComputeMultipleScattering at the texels: Σ w_i T(d_i) J(r_i, μ_i, μs_i, ν), J by direct lookups.
    p = bt.parameters(EARTH, np.array([680.0, 550.0, 440.0]), SMALL, math.radians(120.0), 0.0)
    t_table = bt.transmittance_table(p)
    density = np.random.default_rng(5).uniform(0.5, 1.0, (3,) + SMALL.scattering[:2] + (np.prod(SMALL.scattering[2:]),))
    density = density.astype(np.float32)
    radiance = bt.multiple_scattering_table(p, t_table, density)
    for l, k, x in _texels(p, 40):
        r, mu, ground, mu_s, nu = _texel(p, l, k, x)
        d, w = _trapezoid(p, r, mu, ground)
        r_d = bt.radius_along(p, r, mu, d)
        values = bt.scattering_lookup(p, density, r_d, bt.cosine_along(r, mu, 1.0, d, r_d),
                                      bt.cosine_along(r, mu_s, nu, d, r_d), np.full(d.shape, nu),
                                      np.full(d.shape, ground))
        direct = (values * bt.transmittance_along(p, t_table, r, mu, d, np.full(d.shape, ground))) @ w
        np.testing.assert_allclose(radiance[:, l, k, x], direct, rtol=2e-4)


def _independent_zenith_density(air, h, sun, wavelengths):
    """J_2 (nλ,) toward the zenith at altitude h (m) without tables: Σ_c βsc,c ∫ Φ_c(ẑ·ω) L1(h, ω) dω, L1 the
    exact single scattering of ``nishita`` (black ground) on a Gauss–Legendre grid in cos θ (48) and in φ
    clustered toward the sun (48; converged to 1e-5)."""
    from skyref.atmosphere.models.nishita import single_scattering

    x, w = np.polynomial.legendre.leggauss(48)
    u, wu = (x + 1) / 2, w / 2
    phi, w_phi = math.pi * u ** 2, 2 * math.pi * u * wu
    s = np.sqrt(1 - x ** 2)[:, None]
    directions = np.stack([s * np.cos(phi), s * np.sin(phi), x[:, None] + 0 * phi], -1)
    solid_angle = 2 * w[:, None] * w_phi                      # φ over [0, π], mirrored
    radiance = single_scattering(air, h, sun, directions, wavelengths)[1]
    return sum(c.scattering_coefficient(np.array(h), wavelengths).reshape(-1)
               * np.einsum("ab,abl->l", np.asarray(c.phase(directions[..., 2])) * solid_angle, radiance)
               for c in air.constituents if c.phase is not None)


def test_thick_haze_second_order_excess_is_the_implementations_trapezoid():
    # Hazy skies (earth-preetham T = 5: aerosol scale height 1.2 km) come out too bright from the second
    # order on. At the ground's zenith texel the order-2 radiance is ∫ T·J_2 along the vertical; against an
    # independent J_2 (exact single scattering, fine quadrature) the 16 × 32 incident grid makes J_2
    # 2.5–8 % too large, and the implementation's 50-interval trapezoid (steps of 1.2 km, one scale height)
    # another 2–17 % (measured; it grows with the sun's elevation, compounding order after order).
    # A fine rule on the same J_2 removes the second part: what remains is the model's, not ours.
    air = load_atmosphere("earth-preetham", 5.0).with_albedo(0.0)
    tables = SINGLE.tables(Case(air, math.radians(20.0)))
    p, t_table = tables.parameters, tables.transmittance
    previous = bt.OrderRadiance(((tables.scattering, p.rayleigh_phase), (tables.single_mie, p.mie_phase)))
    density = bt.scattering_density_table(p, t_table, previous, bt.direct_irradiance_table(p, t_table))
    r, top = p.bottom_radius, p.top_radius - p.bottom_radius
    x, w = np.polynomial.legendre.leggauss(8)
    edges = np.array([0.0, 500, 1500, 3000, 6000, 12000, 20000, 35000, top])
    fine = ((edges[:-1, None] + edges[1:, None]) / 2 + np.diff(edges)[:, None] / 2 * x).ravel()
    fine_w = (np.diff(edges)[:, None] / 2 * w).ravel()
    trapezoid, trapezoid_w = _trapezoid(p, r, 1.0, False)
    mu_s = bt.scattering_sun_cosines(p)[28]                        # sun 25.5° above the horizon
    sun = np.array([math.sqrt(1 - mu_s ** 2), 0.0, mu_s])

    def zenith_order2(d, weights, values):
        seen = np.stack([transmittance(air, p.wavelengths, 0.0, 1.0, t) for t in d]).reshape(len(d), -1)
        return (weights[:, None] * seen * values).sum(axis=0)

    def table_density(d):
        n = len(d)
        return bt.scattering_lookup(p, density, r + d, np.ones(n), np.full(n, mu_s), np.full(n, mu_s),
                                    np.zeros(n, dtype=bool)).T

    independent = zenith_order2(fine, fine_w, np.array([_independent_zenith_density(air, h, sun, p.wavelengths)
                                                        for h in fine]))
    grid = zenith_order2(fine, fine_w, table_density(fine)) / independent
    implementation = zenith_order2(trapezoid, trapezoid_w, table_density(trapezoid)) / independent
    assert np.all((1.03 < grid) & (grid < 1.10))                 # measured 1.061–1.079
    assert np.all(implementation > grid * 1.08)                  # measured 1.26/1.22/1.16 ≈ grid × 1.09–1.17


def test_scattering_orders_brighten_the_sky_monotonically_and_converge(orders):
    directions, _ = pixel_directions({"projection": "latlong", "width": 24, "height": 12})
    for elevation in (30.0, 5.0):
        case = Case(EARTH, math.radians(elevation))
        sky = np.array([orders[n].sky_radiance(case, directions[:6]) for n in (1, 2, 3, 4)])
        steps = np.diff(sky, axis=0)
        assert np.all(steps > 0)                                  # each order adds light
        assert np.all(steps[1:] < 0.45 * steps[:-1])              # ... less and less (measured ≤ 0.39)
        assert np.all(steps[-1] < 0.05 * sky[-1])                 # the fourth adds ≤ 4.2 % (blue)
        zenith = sky[:, 0, 0]
        assert 0.1 < zenith[1, 2] / zenith[0, 2] - 1 < 0.5       # multiple scattering: tens of % in blue


def test_more_ground_albedo_brightens_the_sky(orders):
    # The ground's reflection enters the second order's scattering density (albedo 0.1 → 0.4: +3–6 %).
    directions = unit(VIEWS[:6])
    dark, bright = (orders[2].sky_radiance(Case(EARTH.with_albedo(albedo), math.radians(20.0)), directions)
                    for albedo in (0.1, 0.4))
    assert np.all(bright > dark * 1.02)


def test_sky_irradiance_is_the_hemispherical_integral_of_the_lower_orders(orders):
    # The irradiance table holds the orders 1..N−1: with N = 2, the single-scattering sky's ∫ L cos θ dω
    # (1 % midpoint quadrature here; ComputeIndirectIrradiance's 16 × 64 directions).
    case = Case(EARTH, math.radians(30.0), observer_altitude=0.0)
    n_theta, n_phi = 90, 180
    theta = (np.arange(n_theta) + 0.5) * (math.pi / 2) / n_theta
    phi = (np.arange(n_phi) + 0.5) * 2 * math.pi / n_phi
    t, f = np.meshgrid(theta, phi, indexing="ij")
    directions = np.stack([np.sin(t) * np.cos(f), np.sin(t) * np.sin(f), np.cos(t)], -1)
    radiance = orders[1].sky_radiance(case, directions)
    solid_angle = np.cos(theta) * np.sin(theta) * (math.pi / 2 / n_theta) * (2 * math.pi / n_phi)
    integral = np.einsum("tfl,t->l", radiance, solid_angle)
    direct, sky = orders[2].irradiance(case)
    np.testing.assert_allclose(sky, integral, rtol=0.02)
    np.testing.assert_allclose(direct, orders[2].sun_transmittance(case) * math.sin(case.sun_elevation), rtol=1e-6)


# --- aerial perspective and the ground ----------------------------------------------------------

@pytest.mark.parametrize("altitude, elevation", [(2.0, 30.0), (2.0, -3.0), (10e3, 10.0), (100e3, 30.0)])
def test_aerial_perspective_at_zero_distance_is_empty(single_tables, altitude, elevation):
    case = Case(EARTH, math.radians(elevation), observer_altitude=altitude)
    t, inscatter = SINGLE.aerial_perspective(case, unit(VIEWS + GROUND + LIMB), 0.0)
    np.testing.assert_array_equal(t, 1.0)
    np.testing.assert_array_equal(inscatter, 0.0)


@pytest.mark.parametrize("altitude, elevation, views", [(2.0, 30.0, VIEWS[:13]), (10e3, 10.0, VIEWS),
                                                        (100e3, 30.0, LIMB + MISS)])
def test_aerial_perspective_to_the_end_of_the_atmosphere_is_the_sky(single_tables, altitude, elevation, views):
    # Away from the horizon hack (μ raised to μ_horizon + 0.004), the second lookup is at the top and empty.
    case = Case(EARTH, math.radians(elevation), observer_altitude=altitude)
    t, inscatter = SINGLE.aerial_perspective(case, unit(views), 1e8)
    np.testing.assert_allclose(inscatter, SINGLE.sky_radiance(case, unit(views)), rtol=1e-6, atol=1e-12)
    sky_t, _ = SINGLE.spectral(case, unit(views))
    np.testing.assert_allclose(t, sky_t, rtol=1e-6)


def test_aerial_perspective_fades_single_mie_with_the_sun_below_the_horizon(single_tables):
    # GetSkyRadianceToPoint's smoothstep(0, 0.01, μs) on single Mie (GetSkyRadiance has none).
    case = Case(EARTH, math.radians(-3.0))
    directions = unit(VIEWS[:13])
    _, inscatter = SINGLE.aerial_perspective(case, directions, 1e8)
    p = single_tables.parameters
    rays = np.clip(directions @ case.sun_direction, -1.0, 1.0)
    r = p.bottom_radius + case.observer_altitude
    _, mie = bt_combined(single_tables, r, directions[:, 2], case.sun_direction[2], rays, np.zeros(len(rays), bool))
    without_mie = SINGLE.sky_radiance(case, directions) - np.moveaxis(mie * p.mie_phase(rays), 0, -1)
    np.testing.assert_allclose(inscatter, without_mie, rtol=1e-5)


def test_the_ground_is_the_aerial_perspective_of_the_lit_ground(single_tables):
    # Below the horizon: sky = inscatter + T·albedo/π·(sun + sky irradiance); from 2 m the ground points
    # lie within 120 m, so their irradiance is the observer's on the ground.
    case = Case(EARTH, math.radians(30.0))
    directions = unit(GROUND)
    t, inscatter = SINGLE.aerial_perspective(case, directions, 1e8)
    ground = (SINGLE.sky_radiance(case, directions) - inscatter) / t
    direct, sky = SINGLE.irradiance(Case(EARTH, case.sun_elevation, observer_altitude=0.0))
    np.testing.assert_allclose(ground, np.broadcast_to(EARTH.ground_albedo / math.pi * (direct + sky), ground.shape),
                               rtol=1e-3)


def test_aerial_perspective_from_space_before_the_atmosphere_is_empty(single_tables):
    case = Case(EARTH, math.radians(30.0), observer_altitude=100e3)
    t, inscatter = SINGLE.aerial_perspective(case, unit([(-90, 0)]), 30e3)
    np.testing.assert_array_equal(t, 1.0)
    np.testing.assert_array_equal(inscatter, 0.0)


# --- limits, modes, presets ---------------------------------------------------------------------

def test_without_air_the_sky_is_black_and_transmittance_is_one(black_without_air):
    black_without_air(Bruneton2017(scattering_orders=2, sizes=SMALL), EARTH, unit(VIEWS[:8]))


def test_spectral_mode_is_finite_positive_and_brighter_than_single_scattering():
    model = Bruneton2017(scattering_orders=2, sizes=TINY)
    case = Case(EARTH, math.radians(20.0), mode="spectral")
    directions = unit(VIEWS[:10])
    sky = model.sky_radiance(case, directions)
    assert np.all(np.isfinite(sky)) and np.all(sky > 0)
    ratio = sky / NISHITA.sky_radiance(case, directions)
    assert np.all((ratio > 1.03) & (ratio < 2.0)) and np.median(ratio) > 1.1
    t, inscatter = model.aerial_perspective(case, directions, 2e4)
    assert np.all((t > 0) & (t <= 1)) and np.all(inscatter > 0)
    assert model.sun_transmittance(case).shape == case.wavelengths.shape


@pytest.mark.parametrize("preset", ["earth-physical", "earth-preetham", "mars"])
def test_presets_give_plausible_skies(preset):
    atmosphere = load_atmosphere(preset)
    model = Bruneton2017(scattering_orders=2, sizes=SMALL)
    case = Case(atmosphere, math.radians(30.0))
    directions, _ = pixel_directions({"projection": "latlong", "width": 16, "height": 8})
    sky = model.sky_radiance(case, directions)
    assert np.all(np.isfinite(sky)) and np.all(sky > 0)
    single = NISHITA.sky_radiance(case, directions[:4])
    assert np.all(sky[:4] > single)                              # the second order adds light


def test_two_mie_phase_functions_are_not_covered():
    two = Atmosphere("two aerosols", EARTH.ground_radius, EARTH.top_radius, 0.1, EARTH.constituents + (
        Constituent("dust", ExponentialDensity(3000.0), scattering=ConstantCoefficient(1e-6),
                    phase=HenyeyGreenstein(0.5)),))
    with pytest.raises(NotCovered, match="Mie"):
        Bruneton2017(sizes=SMALL).sky_radiance(Case(two, 0.5), unit(VIEWS[:2]))


def test_name_capabilities_and_settings():
    assert MODEL.name == NAME == "bruneton-2017"
    assert MODEL.capabilities == frozenset({SKY, AERIAL, SUN})
    assert MODEL.scattering_orders == 4 and MODEL.sizes == bt.Sizes()
    assert MODEL.sizes.scattering == (32, 128, 32, 8) and MODEL.sizes.transmittance == (256, 64)
    assert "Bruneton" in MODEL.description
    with pytest.raises(Exception, match="scattering_orders"):
        Bruneton2017(scattering_orders=0)
