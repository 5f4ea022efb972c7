"""Bruneton 2017: precomputed atmospheric scattering, its runtime lookups.

E. Bruneton, F. Neyret, "Precomputed Atmospheric Scattering", Computer Graphics Forum 27(4)
(EGSR 2008), as improved in E. Bruneton's 2017 open-source implementation
(github.com/ebruneton/precomputed_atmospheric_scattering: ``atmosphere/functions.glsl``,
``model.cc``, ``demo/demo.glsl``). The tables (transmittance, single and multiple scattering,
ground irradiance) and how they are built are described in ``bruneton_tables``; this module
reads them as the implementation's shaders do, for a point sun of unit top-of-atmosphere
irradiance per wavelength (the rgb mode's units, sr⁻¹):

- sky (``GetSkyRadiance``): an observer in space is first moved along the view to where it
  enters the atmosphere (a ray that misses it sees nothing, transmittance 1); then
  L = S(r, μ, μs, ν)·Φ_R(ν) + S_Mie(r, μ, μs, ν)·Φ_M(ν), S the Rayleigh single scattering
  plus the orders 2..N divided by Φ_R, S_Mie the single Mie scattering (paper Sect. 4,
  phase functions applied at render time for angular precision);
- aerial perspective (``GetSkyRadianceToPoint``): the scattering between the observer and a
  point at distance d is the difference of two lookups, S(x) − T(x, x_d)·S(x_d) (paper
  Eq. 17 without light shafts), T the ratio of two transmittance lookups. With the
  implementation's two hacks: a ray that does not hit the ground has its μ raised to at
  least μ_horizon + 0.004 (the fix of the white stripe at the horizon, pull request 32), and
  the single Mie term is faded by smoothstep(0, 0.01, μs) (artifacts with the sun below the
  horizon). The distance is clamped to the part of the ray inside the atmosphere and before
  the ground;
- the ground below the horizon (``demo.glsl``): a Lambertian ground of the atmosphere's
  albedo lit by ``GetSunAndSkyIrradiance`` (direct sun T_sun·max(n·s, 0), sky irradiance from
  the table, times (1 + n·up)/2), seen through the aerial perspective to it;
- sun transmittance (``GetTransmittanceToSun``): the table at the observer, or, for an
  observer in space, at the point where the ray toward the sun enters the atmosphere.

The sun's disc (``sun_angular_radius``, the demo's 0.004675 rad) is 0 by default: the
references have a point sun. The implementation's default settings are kept: 4 scattering
orders, μs tabulated down to a sun zenith angle of 120° (the demo's value at full precision).

Measured accuracy (default sizes, earth-bruneton, rgb; ``tests/atmosphere/models/test_bruneton.py``):
- transmittance table against ``optical_depth``: |ΔT| ≤ 3e-3 along random rays (the worst just
  above the ozone layer's 40 km kink, near the horizontal), ≤ 6.4e-4 within 2° above the
  horizon; sun transmittance of the Case ≤ 2.5e-4; aerial transmittance (a ratio of two
  lookups) ≤ 1e-3 from 3° of elevation up, ≤ 9e-3 near and below the horizon, except within
  the horizon hack's band (0.18° from 2 m), where it is that of a ray raised above the horizon;
- one scattering order against the exact single scattering of ``nishita``: from 2 m with the
  sun at 30° and 5°, ≤ 4.3 % (median 0.2–0.6 %), most of it the implementation's 50-interval
  trapezoid (the Mie peak near the sun, blue near the horizon: a direct 50-interval sum makes
  the same error, 2000 intervals leave ≤ 1.3 % near the horizon); from 10 km ≤ 0.35 %; the limb
  from 100 km ≤ 0.15 %; twilight (sun at −2°) ≤ 11 % (median 1.6 %), the μs parameterisation's;
- the orders: each adds light, the second 5–28 % of the total (the most in blue), the fourth
  0.05–4 %, successive additions shrinking by ≤ 0.4 (sun at 30° and 5°); with 4 orders the
  zenith is 1.17/1.24/1.39 (R/G/B) times the single-scattering one with the sun at 60°,
  1.16/1.28/1.57 at 10°;
- the second order against an independent one (∫ T·J_2 with J_2 = Σ βsc ∫ Φ·L1 dω from the exact
  single scattering of ``nishita``, fine quadrature; it matches the path tracer's order-2 AOV toward
  the zenith to 0.2 %): at the ground's zenith, sun 25.5°, −8/−4/−1 % (R/G/B) on earth-bruneton
  (the 16 × 32 incident grid is fixed to the local zenith, so its θ nodes straddle the bright band
  of single-scattered light along the horizon: J_2 is 20 % low at 5 km and 47 % high at 36 km in
  red, where the air is thinnest and the band sharpest) and +26/+22/+16 % in earth-preetham haze at
  T = 5 (aerosol scale height 1.2 km): the same grid makes J_2 6–8 % too large (the Mie peak) and
  the implementation's 50-interval trapezoid along the ray, steps of at least one scale height,
  another 9–17 %, compounding from order to order. Both are the implementation's own sums
  (``tests/atmosphere/models/test_bruneton.py`` checks each against it and pins the haze split),
  so the model's error in thick haze is the method's, as published.

Cost: the default tables take 5.6 s to build for the rgb mode on 2 cores, 15 s for the spectral
mode (``bruneton_tables``); a 256 × 128 sky or aerial-perspective image
then takes 0.02 s (rgb) or 0.14 s (spectral).

Spectral mode: the tables are computed at the centres of the implementation's 15 bands over
360–830 nm (``model.cc``, which sums them into luminance with the CIE functions at the band
centres), evaluated per wavelength; each of the Case's bands takes the value of the band it
falls in, and ``mode_radiance`` reduces them as for every model. Measured on the exact single
scattering of ``nishita`` (15 bands against the Case's 94): luminance within 1.4 %, Rec.709
channels within 0.8 % with the sun at 30°, 4 % at 3°, 8.5 % at −2° (linear interpolation in λ
instead: luminance 3 %, channels 21 %). The aerial transmittance is reduced as in ``nishita``,
rgb(E_TOA·T)/rgb(E_TOA) (``base.aerial_in_mode``).

NaN directions give NaN. Precomputed tables are cached on disk (``tables.cached_tables``) and
in memory.
"""

import math
from collections import OrderedDict
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from skyref.atmosphere.models import bruneton_tables as bt
from skyref.atmosphere.models.base import AERIAL, SKY, SUN, SpectralModel, unit_directions, valid_directions
from skyref.atmosphere.models.common import checked_distances
from skyref.atmosphere.models.tables import cached_tables, table_key
from skyref.atmosphere.planet import air_segment
from skyref.atmosphere.spectrum import VISIBLE_RANGE_NM
from skyref.errors import InputError

NAME = bt.NAME

#: Bump when the tables' layout or computation changes in a way the settings do not describe.
TABLES_VERSION = 1
_MEMORY_TABLES = 4          # tables kept in memory (most recently used)
_HORIZON_OFFSET = 0.004     # GetSkyRadianceToPoint's μ ≥ μ_horizon + 0.004
_MIE_FADE = 0.01            # ... and its smoothstep(0, 0.01, μs) on single Mie


@dataclass(frozen=True, eq=False)
class Tables:
    """The precomputed tables of one atmosphere, one texture per wavelength (``bruneton_tables.precompute``)."""

    parameters: bt.Parameters
    transmittance: np.ndarray
    scattering: np.ndarray
    single_mie: np.ndarray
    irradiance: np.ndarray


# --- the shaders' functions, on (r, μ, μs, ν); results (nλ, ...) --------------------------------

def combined_scattering(tables: Tables, r, mu, mu_s, nu, ground) -> tuple[np.ndarray, np.ndarray]:
    """(S, S_Mie) (nλ, ...): the two scattering tables at one set of coordinates (``GetCombinedScattering``)."""
    p = tables.parameters
    axes = bt.scattering_coordinates(p, r, mu, mu_s, nu, ground)
    return bt.scattering_at(p, tables.scattering, axes), bt.scattering_at(p, tables.single_mie, axes)


def _phased(p: bt.Parameters, scattering: np.ndarray, mie: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """S·Φ_R(ν) + S_Mie·Φ_M(ν) (nλ, ...), sr⁻¹."""
    return scattering * np.asarray(p.rayleigh_phase(nu)) + mie * np.asarray(p.mie_phase(nu))


def sky(tables: Tables, r, mu, mu_s, nu) -> tuple[np.ndarray, np.ndarray]:
    """(radiance sr⁻¹, transmittance) (nλ, ...) of the sky seen from radius r ≤ R_t along μ,
    sun at μs and ν (``GetSkyRadiance``, after its move into the atmosphere); the transmittance
    of a ray that hits the ground is 0."""
    p = tables.parameters
    ground = bt.intersects_ground(p, r, mu)
    transmittance = np.where(ground, 0.0, bt.transmittance_to_top(p, tables.transmittance, r, mu))
    return _phased(p, *combined_scattering(tables, r, mu, mu_s, nu, ground), nu), transmittance


def sky_to_point(tables: Tables, r, mu, mu_s, nu, d) -> tuple[np.ndarray, np.ndarray]:
    """(in-scattered radiance sr⁻¹, transmittance) (nλ, ...) between radius r ≤ R_t and the point
    at distance d (m) along μ (``GetSkyRadianceToPoint`` without light shafts, with its horizon
    and Mie hacks)."""
    p = tables.parameters
    ground = bt.intersects_ground(p, r, mu)
    mu = np.where(ground, mu, np.maximum(mu, bt.horizon_cosine(p, r) + _HORIZON_OFFSET))
    transmittance = bt.transmittance_along(p, tables.transmittance, r, mu, d, ground)
    scattering, mie = combined_scattering(tables, r, mu, mu_s, nu, ground)
    r_p = bt.radius_along(p, r, mu, d)
    scattering_p, mie_p = combined_scattering(tables, r_p, bt.cosine_along(r, mu, 1.0, d, r_p),
                                              bt.cosine_along(r, mu_s, nu, d, r_p), nu, ground)
    scattering = scattering - transmittance * scattering_p
    mie = (mie - transmittance * mie_p) * bt.smoothstep(0.0, _MIE_FADE, mu_s)
    return _phased(p, scattering, mie, nu), transmittance


def sun_and_sky_irradiance(tables: Tables, r, mu_s, normal_up, normal_sun) -> tuple[np.ndarray, np.ndarray]:
    """(sun, sky) irradiance (nλ, ...) per unit solar irradiance on a surface at radius r with the sun
    at μs, its normal at cos ``normal_up`` to the zenith and ``normal_sun`` to the sun
    (``GetSunAndSkyIrradiance``: the sky's irradiance table is for a horizontal surface and is
    scaled by (1 + n·up)/2)."""
    p = tables.parameters
    sky_irradiance = bt.irradiance_lookup(p, tables.irradiance, r, mu_s) * (1 + np.asarray(normal_up)) / 2
    sun = bt.transmittance_to_sun(p, tables.transmittance, r, mu_s) * np.maximum(normal_sun, 0.0)
    return sun, sky_irradiance


def ground_radiance(tables: Tables, mu_s) -> np.ndarray:
    """Radiance (nλ, ...) sr⁻¹ of the Lambertian ground, albedo/π·(sun + sky irradiance), with the sun
    at μs (``demo.glsl``)."""
    p = tables.parameters
    sun, sky_irradiance = sun_and_sky_irradiance(tables, p.bottom_radius, mu_s, 1.0, mu_s)
    return p.ground_albedo / np.pi * (sun + sky_irradiance)


# --- the observer's rays ------------------------------------------------------------------------

@dataclass(frozen=True)
class _ViewRays:
    """View rays from the Case's observer that enter the atmosphere, moved to where they do:
    radius r, cosines μ and μs there, ν; ``enter`` and ``leave`` (m from the observer, the exit
    at the ground or the top)."""

    r: np.ndarray
    mu: np.ndarray
    mu_s: np.ndarray
    nu: np.ndarray
    enter: np.ndarray
    leave: np.ndarray


def _observer_rays(p: bt.Parameters, case: Any, directions: np.ndarray) -> tuple[_ViewRays, np.ndarray]:
    """(``_ViewRays``, enters (n,)) for unit ``directions`` (n, 3): a ray from space that misses the
    atmosphere does not enter (``GetSkyRadiance``'s move to the top, with ``planet``'s crossings)."""
    h0 = float(case.observer_altitude)
    r0 = p.bottom_radius + h0
    sun = np.asarray(case.sun_direction, dtype=float)
    mu0 = np.clip(directions[:, 2], -1.0, 1.0)
    enter, leave = air_segment(np.full(mu0.shape, h0), mu0, p.bottom_radius, p.top_radius - p.bottom_radius)
    enters = np.isfinite(enter)
    mu0, enter, leave = mu0[enters], enter[enters], leave[enters]
    nu = np.clip(directions[enters] @ sun, -1.0, 1.0)
    r = np.where(enter > 0, p.top_radius, min(r0, p.top_radius))
    return _ViewRays(r, bt.cosine_along(r0, mu0, 1.0, enter, r), bt.cosine_along(r0, sun[2], nu, enter, r), nu,
                 enter, leave), enters


def _sky_along(tables: Tables, rays: _ViewRays) -> tuple[np.ndarray, np.ndarray]:
    """(radiance sr⁻¹, transmittance) (nλ, n) along ``rays``: the sky (``sky``) and, for rays that hit
    the ground, the lit ground seen through the aerial perspective to it (``demo.glsl``)."""
    p = tables.parameters
    radiance, transmittance = sky(tables, rays.r, rays.mu, rays.mu_s, rays.nu)
    ground = bt.intersects_ground(p, rays.r, rays.mu)
    r, mu, mu_s, nu = rays.r[ground], rays.mu[ground], rays.mu_s[ground], rays.nu[ground]
    d = bt.distance_to_bottom(p, r, mu)
    inscatter, t = sky_to_point(tables, r, mu, mu_s, nu, d)
    mu_s_ground = bt.cosine_along(r, mu_s, nu, d, bt.radius_along(p, r, mu, d))
    radiance[:, ground] = inscatter + t * ground_radiance(tables, mu_s_ground)
    return radiance, transmittance


def _aerial_along(tables: Tables, rays: _ViewRays, distance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(in-scattered radiance sr⁻¹, transmittance) (nλ, n) up to ``distance`` (m from the observer)
    along ``rays``, the distance clamped to the part of the ray inside the atmosphere."""
    d = np.maximum(np.minimum(distance, rays.leave) - rays.enter, 0.0)
    return sky_to_point(tables, rays.r, rays.mu, rays.mu_s, rays.nu, d)


# --- the model ----------------------------------------------------------------------------------

_MEMORY: "OrderedDict[str, Tables]" = OrderedDict()


@dataclass(frozen=True)
class Bruneton2017(SpectralModel):
    """Bruneton 2017 (module docstring): ``scattering_orders`` orders (≥ 1), table ``sizes``,
    ``spectral_wavelengths`` precomputed band centres over 360–830 nm in spectral mode,
    ``max_sun_zenith_angle`` (rad) the lowest sun tabulated, ``sun_angular_radius`` (rad) of
    the sun's disc (0: a point sun, as the references)."""

    scattering_orders: int = 4
    sizes: bt.Sizes = field(default_factory=bt.Sizes)
    spectral_wavelengths: int = 15
    max_sun_zenith_angle: float = math.radians(120.0)
    sun_angular_radius: float = 0.0

    name = NAME
    description = (
        "Bruneton & Neyret 2008 (\"Precomputed Atmospheric Scattering\", EGSR 2008) as in Bruneton's 2017 "
        "implementation: transmittance (256x64), single and multiple scattering (4 orders, 32x128x32x8 in "
        "r, mu, mu_s, nu, single Mie kept apart) and ground irradiance (64x16) tables precomputed from the "
        "atmosphere, ground reflection included in the higher orders; sky, aerial perspective as the "
        "difference of two lookups (with the implementation's horizon and Mie hacks), a Lambertian "
        "ground below the horizon, twilight, observers in space. Interpolation error of the 4D table, "
        "a point sun, no refraction; one Rayleigh and one Mie phase function.")
    capabilities = frozenset({SKY, AERIAL, SUN})

    def __post_init__(self):
        if not (isinstance(self.scattering_orders, int) and self.scattering_orders >= 1):
            raise InputError("scattering_orders", self.scattering_orders, "must be an integer >= 1")
        if not (isinstance(self.spectral_wavelengths, int) and self.spectral_wavelengths >= 2):
            raise InputError("spectral_wavelengths", self.spectral_wavelengths, "must be an integer >= 2")
        for field_name, sizes in asdict(self.sizes).items():
            if not all(isinstance(n, int) and n >= 2 for n in sizes):
                raise InputError(f"sizes.{field_name}", sizes, "must be integers >= 2")
        if self.sizes.scattering[1] % 2 or self.sizes.scattering[1] < 4:
            raise InputError("sizes.scattering", self.sizes.scattering, "the mu size must be even and >= 4")
        if not 0 < self.max_sun_zenith_angle <= math.pi:
            raise InputError("max_sun_zenith_angle", self.max_sun_zenith_angle, "must lie in (0, pi]")
        if not 0 <= self.sun_angular_radius < 0.1:
            raise InputError("sun_angular_radius", self.sun_angular_radius, "must lie in [0, 0.1) rad")

    def wavelengths(self, case: Any) -> np.ndarray:
        """The wavelengths (nm) the tables are computed at: the Case's in rgb mode, else the band
        centres 360 + (i + ½)·470/n nm (``model.cc``)."""
        if case.mode == "rgb":
            return np.asarray(case.wavelengths, dtype=float)
        low, high = VISIBLE_RANGE_NM
        return low + (np.arange(self.spectral_wavelengths) + 0.5) * (high - low) / self.spectral_wavelengths

    def tables(self, case: Any) -> Tables:
        """The precomputed tables for the Case's atmosphere and mode (memory, then disk cache, then built)."""
        wavelengths = self.wavelengths(case)
        p = bt.parameters(case.atmosphere, wavelengths, self.sizes, self.max_sun_zenith_angle,
                          self.sun_angular_radius)
        settings = {"version": TABLES_VERSION, "orders": self.scattering_orders, "sizes": asdict(self.sizes),
                    "wavelengths": wavelengths.tolist(), "max_sun_zenith_angle": self.max_sun_zenith_angle,
                    "sun_angular_radius": self.sun_angular_radius, "quadrature": bt.quadrature()}
        key = table_key(NAME, case.atmosphere, settings)
        if key not in _MEMORY:
            arrays = cached_tables(NAME, case.atmosphere, settings, lambda: bt.precompute(p, self.scattering_orders))
            _MEMORY[key] = Tables(p, **arrays)
            while len(_MEMORY) > _MEMORY_TABLES:
                _MEMORY.popitem(last=False)
        _MEMORY.move_to_end(key)
        return _MEMORY[key]

    def _per_case_wavelength(self, case: Any, values: np.ndarray) -> np.ndarray:
        """(nλ_model, ...) → (..., nλ_case): in spectral mode each of the Case's bands takes the value
        of the precomputed band it falls in (the implementation's band sum, on the Case's grid)."""
        values = np.moveaxis(np.asarray(values, dtype=float), 0, -1)
        if case.mode == "rgb":
            return values
        low, high = VISIBLE_RANGE_NM
        band = np.floor((np.asarray(case.wavelengths) - low) / (high - low) * self.spectral_wavelengths)
        return values[..., np.clip(band.astype(int), 0, self.spectral_wavelengths - 1)]

    def spectral(self, case: Any, directions: Any, distance: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """(transmittance, radiance sr⁻¹ per unit solar irradiance) (..., nλ) at case.wavelengths
        along ``directions`` (..., 3): the sky (with the lit ground below the horizon) when
        ``distance`` is None, else the aerial perspective of a surface at ``distance`` (m)."""
        v = unit_directions(directions)
        shape = v.shape[:-1]
        limit = None if distance is None else checked_distances(distance, shape)
        ok = valid_directions(v) & (True if limit is None else ~np.isnan(limit))
        tables = self.tables(case)
        rays, enters = _observer_rays(tables.parameters, case, v[ok])
        n = (len(tables.parameters.wavelengths), len(enters))
        transmittance, radiance = np.ones(n), np.zeros(n)
        if limit is None:
            radiance[:, enters], transmittance[:, enters] = _sky_along(tables, rays)
        else:
            radiance[:, enters], transmittance[:, enters] = _aerial_along(tables, rays, limit[ok][enters])
        out = np.full((2,) + shape + (len(case.wavelengths),), np.nan)
        out[0][ok] = self._per_case_wavelength(case, transmittance)
        out[1][ok] = self._per_case_wavelength(case, radiance)
        return out[0], out[1]

    def sun_transmittance(self, case: Any) -> np.ndarray:
        """(nλ,) transmittance of direct sunlight to the observer at case.wavelengths (``GetTransmittanceToSun``
        at the observer, or where the ray toward the sun enters the atmosphere)."""
        tables = self.tables(case)
        p = tables.parameters
        rays, enters = _observer_rays(p, case, np.asarray(case.sun_direction, dtype=float)[None, :])
        if not enters[0]:
            return self._per_case_wavelength(case, np.ones((len(p.wavelengths), 1)))[0]
        return self._per_case_wavelength(case, bt.transmittance_to_sun(p, tables.transmittance, rays.r, rays.mu))[0]

    def irradiance(self, case: Any) -> tuple[np.ndarray, np.ndarray]:
        """(direct sun, sky) irradiance (nλ,) on a horizontal surface at the observer (inside the
        atmosphere) per unit solar irradiance at case.wavelengths (``GetSunAndSkyIrradiance``)."""
        tables = self.tables(case)
        p = tables.parameters
        r = np.array([min(p.bottom_radius + case.observer_altitude, p.top_radius)])
        mu_s = np.array([np.clip(case.sun_direction[2], -1.0, 1.0)])
        sun, sky_irradiance = sun_and_sky_irradiance(tables, r, mu_s, 1.0, mu_s)
        return self._per_case_wavelength(case, sun)[0], self._per_case_wavelength(case, sky_irradiance)[0]


MODEL = Bruneton2017()

__all__ = ["Bruneton2017", "MODEL", "NAME", "Tables", "combined_scattering", "ground_radiance", "sky",
           "sky_to_point", "sun_and_sky_irradiance"]
