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

Measured accuracy and cost (against ``optical_depth`` and ``nishita``, per order, in thick haze, in
spectral mode; table build and frame times): ``benchmarks/README.md``, "Model tables: build times and
accuracy". Where the model is off in thick haze, the error is the implementation's own sums (the
16 × 32 incident grid fixed to the local zenith, the 50-interval trapezoid along the ray), as
published: ``tests/atmosphere/models/test_bruneton.py`` checks each against it.

Spectral mode: the tables are computed at the centres of the implementation's 15 bands over
360–830 nm (``model.cc``, which sums them into luminance with the CIE functions at the band
centres), evaluated per wavelength; each of the Case's bands takes the value of the band it
falls in, and ``mode_radiance`` reduces them as for every model (closer to the 94-band radiance
than a linear interpolation in λ between the band centres). The aerial transmittance is reduced
as in ``nishita``, rgb(E_TOA·T)/rgb(E_TOA) (``base.aerial_in_mode``).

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
from skyref.atmosphere.arrays import NUMPY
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
class BrunetonTables:
    """The precomputed tables of one atmosphere, one texture per wavelength (``bruneton_tables.precompute``)."""

    parameters: bt.Parameters
    transmittance: np.ndarray
    scattering: np.ndarray
    single_mie: np.ndarray
    irradiance: np.ndarray


# --- the shaders' functions, on (r, μ, μs, ν); results (nλ, ...) --------------------------------

def combined_scattering(tables: BrunetonTables, r, mu, mu_s, nu, ground) -> tuple[np.ndarray, np.ndarray]:
    """(S, S_Mie) (nλ, ...): the two scattering tables at one set of coordinates (``GetCombinedScattering``).

    Parameters
    ----------
    tables : BrunetonTables
        The precomputed tables.
    r, mu, mu_s, nu : array_like
        Radius (m) and the cosines μ, μs and ν (``bruneton_tables.scattering_coordinates``).
    ground : array_like of bool
        Whether the ray hits the ground.

    Returns
    -------
    scattering, single_mie : numpy.ndarray
        sr⁻¹ per unit solar irradiance before the phase functions, shape (nλ, ...).
    """
    p = tables.parameters
    axes = bt.scattering_coordinates(p, r, mu, mu_s, nu, ground)
    return bt.scattering_at(p, tables.scattering, axes), bt.scattering_at(p, tables.single_mie, axes)


def _phased(p: bt.Parameters, scattering: np.ndarray, mie: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """S·Φ_R(ν) + S_Mie·Φ_M(ν) (nλ, ...), sr⁻¹."""
    return scattering * np.asarray(p.rayleigh_phase(nu)) + mie * np.asarray(p.mie_phase(nu))


def sky(tables: BrunetonTables, r, mu, mu_s, nu) -> tuple[np.ndarray, np.ndarray]:
    """Radiance and transmittance of the sky seen from radius r along μ (``GetSkyRadiance``).

    As the shader after its move into the atmosphere; the transmittance of a ray that hits the ground
    is 0.

    Parameters
    ----------
    tables : BrunetonTables
        The precomputed tables.
    r : array_like
        Radius of the start point from the planet's centre (m), ≤ R_t.
    mu : array_like
        Cosine of the view ray's zenith angle at r.
    mu_s : array_like
        Cosine of the sun's zenith angle at r.
    nu : array_like
        Cosine of the angle between the view ray and the sun.

    Returns
    -------
    radiance : numpy.ndarray
        sr⁻¹ per unit solar irradiance, shape (nλ, ...) (the arguments broadcast).
    transmittance : numpy.ndarray
        To the top of the atmosphere, dimensionless, shape (nλ, ...).
    """
    p = tables.parameters
    ground = bt.intersects_ground(p, r, mu)
    transmittance = np.where(ground, 0.0, bt.transmittance_to_top(p, tables.transmittance, r, mu))
    return _phased(p, *combined_scattering(tables, r, mu, mu_s, nu, ground), nu), transmittance


def sky_to_point(tables: BrunetonTables, r, mu, mu_s, nu, d) -> tuple[np.ndarray, np.ndarray]:
    """In-scattered radiance and transmittance between radius r and the point at distance d along μ.

    ``GetSkyRadianceToPoint`` without light shafts, with its horizon and Mie hacks (module docstring).

    Parameters
    ----------
    tables : BrunetonTables
        The precomputed tables.
    r : array_like
        Radius of the start point from the planet's centre (m), ≤ R_t.
    mu : array_like
        Cosine of the view ray's zenith angle at r.
    mu_s : array_like
        Cosine of the sun's zenith angle at r.
    nu : array_like
        Cosine of the angle between the view ray and the sun.
    d : array_like
        Distance to the point along the ray (m), ≥ 0.

    Returns
    -------
    radiance : numpy.ndarray
        In-scattered radiance, sr⁻¹ per unit solar irradiance, shape (nλ, ...).
    transmittance : numpy.ndarray
        Dimensionless, shape (nλ, ...).
    """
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


def sun_and_sky_irradiance(tables: BrunetonTables, r, mu_s, normal_up, normal_sun) -> tuple[np.ndarray, np.ndarray]:
    """Sun and sky irradiance on a surface at radius r (``GetSunAndSkyIrradiance``).

    The sky's irradiance table is for a horizontal surface and is scaled by (1 + n·up)/2.

    Parameters
    ----------
    tables : BrunetonTables
        The precomputed tables.
    r : array_like
        Radius of the surface point from the planet's centre (m).
    mu_s : array_like
        Cosine of the sun's zenith angle there.
    normal_up : array_like
        Cosine between the surface normal and the zenith.
    normal_sun : array_like
        Cosine between the surface normal and the sun.

    Returns
    -------
    sun : numpy.ndarray
        Direct sun irradiance per unit solar irradiance, dimensionless, shape (nλ, ...).
    sky : numpy.ndarray
        Sky irradiance per unit solar irradiance, dimensionless, shape (nλ, ...).
    """
    p = tables.parameters
    sky_irradiance = bt.irradiance_lookup(p, tables.irradiance, r, mu_s) * (1 + np.asarray(normal_up)) / 2
    sun = bt.transmittance_to_sun(p, tables.transmittance, r, mu_s) * np.maximum(normal_sun, 0.0)
    return sun, sky_irradiance


def ground_radiance(tables: BrunetonTables, mu_s) -> np.ndarray:
    """Radiance of the Lambertian ground, albedo/π·(sun + sky irradiance) (``demo.glsl``).

    Parameters
    ----------
    tables : BrunetonTables
        The precomputed tables.
    mu_s : array_like
        Cosine of the sun's zenith angle at the ground point.

    Returns
    -------
    numpy.ndarray
        sr⁻¹ per unit solar irradiance, shape (nλ, ...).
    """
    p = tables.parameters
    sun, sky_irradiance = sun_and_sky_irradiance(tables, p.bottom_radius, mu_s, 1.0, mu_s)
    return p.ground_albedo / np.pi * (sun + sky_irradiance)


# --- the observer's rays ------------------------------------------------------------------------

@dataclass(frozen=True)
class _ViewRays:
    """View rays from the Case's observer that enter the atmosphere, moved to where they do.

    Radius r, cosines μ and μs there, ν; ``enter`` and ``leave`` (m from the observer, the exit at the ground
    or the top).
    """

    r: np.ndarray
    mu: np.ndarray
    mu_s: np.ndarray
    nu: np.ndarray
    enter: np.ndarray
    leave: np.ndarray


def _observer_rays(p: bt.Parameters, case: Any, directions: np.ndarray) -> tuple[_ViewRays, np.ndarray]:
    """(``_ViewRays``, enters (n,)) for unit ``directions`` (n, 3).

    A ray from space that misses the atmosphere does not enter (``GetSkyRadiance``'s move to the top, with
    ``planet``'s crossings).
    """
    h0 = float(case.observer_altitude)
    r0 = p.bottom_radius + h0
    sun = np.asarray(case.sun_direction, dtype=float)
    mu0 = np.clip(directions[:, 2], -1.0, 1.0)
    enter, leave = air_segment(NUMPY, np.full(mu0.shape, h0), mu0, p.bottom_radius, p.top_radius - p.bottom_radius)
    enters = np.isfinite(enter)
    mu0, enter, leave = mu0[enters], enter[enters], leave[enters]
    nu = np.clip(directions[enters] @ sun, -1.0, 1.0)
    r = np.where(enter > 0, p.top_radius, min(r0, p.top_radius))
    return _ViewRays(r, bt.cosine_along(r0, mu0, 1.0, enter, r), bt.cosine_along(r0, sun[2], nu, enter, r), nu,
                 enter, leave), enters


def _sky_along(tables: BrunetonTables, rays: _ViewRays) -> tuple[np.ndarray, np.ndarray]:
    """(radiance sr⁻¹, transmittance) (nλ, n) along ``rays``.

    The sky (``sky``) and, for rays that hit the ground, the lit ground seen through the aerial perspective to
    it (``demo.glsl``).
    """
    p = tables.parameters
    radiance, transmittance = sky(tables, rays.r, rays.mu, rays.mu_s, rays.nu)
    ground = bt.intersects_ground(p, rays.r, rays.mu)
    r, mu, mu_s, nu = rays.r[ground], rays.mu[ground], rays.mu_s[ground], rays.nu[ground]
    d = bt.distance_to_bottom(p, r, mu)
    inscatter, t = sky_to_point(tables, r, mu, mu_s, nu, d)
    mu_s_ground = bt.cosine_along(r, mu_s, nu, d, bt.radius_along(p, r, mu, d))
    radiance[:, ground] = inscatter + t * ground_radiance(tables, mu_s_ground)
    return radiance, transmittance


def _aerial_along(tables: BrunetonTables, rays: _ViewRays, distance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(in-scattered radiance sr⁻¹, transmittance) (nλ, n) up to ``distance`` (m) along ``rays``.

    The distance, from the observer, is clamped to the part of the ray inside the atmosphere.
    """
    d = np.maximum(np.minimum(distance, rays.leave) - rays.enter, 0.0)
    return sky_to_point(tables, rays.r, rays.mu, rays.mu_s, rays.nu, d)


# --- the model ----------------------------------------------------------------------------------

_MEMORY: "OrderedDict[str, BrunetonTables]" = OrderedDict()


@dataclass(frozen=True)
class Bruneton2017(SpectralModel):
    """Bruneton 2017 (module docstring).

    ``scattering_orders`` orders (≥ 1), table ``sizes``, ``spectral_wavelengths`` precomputed band centres
    over 360–830 nm in spectral mode, ``max_sun_zenith_angle`` (rad) the lowest sun tabulated,
    ``sun_angular_radius`` (rad) of the sun's disc (0: a point sun, as the references).
    """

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
        """Check the settings: an ``InputError`` names the first one out of range."""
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
        """The wavelengths (nm) the tables are computed at.

        The Case's in rgb mode, else the band centres 360 + (i + ½)·470/n nm (``model.cc``).

        Parameters
        ----------
        case : CaseLike
            The Case: its mode and wavelengths.

        Returns
        -------
        numpy.ndarray
            Wavelengths (nm), shape (nλ_model,).
        """
        if case.mode == "rgb":
            return np.asarray(case.wavelengths, dtype=float)
        low, high = VISIBLE_RANGE_NM
        return low + (np.arange(self.spectral_wavelengths) + 0.5) * (high - low) / self.spectral_wavelengths

    def tables(self, case: Any) -> BrunetonTables:
        """The precomputed tables for the Case's atmosphere and mode (memory, then disk cache, then built).

        Parameters
        ----------
        case : CaseLike
            The Case: its atmosphere and mode.

        Returns
        -------
        BrunetonTables
            The tables, at ``wavelengths(case)``.

        Raises
        ------
        NotCovered
            If a scattering group of the atmosphere has more than one phase function.
        """
        wavelengths = self.wavelengths(case)
        p = bt.parameters(case.atmosphere, wavelengths, self.sizes, self.max_sun_zenith_angle,
                          self.sun_angular_radius)
        settings = {"version": TABLES_VERSION, "orders": self.scattering_orders, "sizes": asdict(self.sizes),
                    "wavelengths": wavelengths.tolist(), "max_sun_zenith_angle": self.max_sun_zenith_angle,
                    "sun_angular_radius": self.sun_angular_radius, "quadrature": bt.quadrature()}
        key = table_key(NAME, case.atmosphere, settings)
        if key not in _MEMORY:
            arrays = cached_tables(NAME, case.atmosphere, settings, lambda: bt.precompute(p, self.scattering_orders))
            _MEMORY[key] = BrunetonTables(p, **arrays)
            while len(_MEMORY) > _MEMORY_TABLES:
                _MEMORY.popitem(last=False)
        _MEMORY.move_to_end(key)
        return _MEMORY[key]

    def _per_case_wavelength(self, case: Any, values: np.ndarray) -> np.ndarray:
        """(nλ_model, ...) → (..., nλ_case).

        In spectral mode each of the Case's bands takes the value of the precomputed band it falls in (the
        implementation's band sum, on the Case's grid).
        """
        values = np.moveaxis(np.asarray(values, dtype=float), 0, -1)
        if case.mode == "rgb":
            return values
        low, high = VISIBLE_RANGE_NM
        band = np.floor((np.asarray(case.wavelengths) - low) / (high - low) * self.spectral_wavelengths)
        return values[..., np.clip(band.astype(int), 0, self.spectral_wavelengths - 1)]

    def spectral(self, case: Any, directions: Any, distance: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """Transmittance and radiance along ``directions``, per wavelength of the Case.

        The sky (with the lit ground below the horizon) when ``distance`` is None, else the aerial
        perspective of a surface at ``distance``. NaN directions or distances give NaN.

        Parameters
        ----------
        case : CaseLike
            The Case.
        directions : array_like
            Unit view vectors in the observer frame, shape (..., 3).
        distance : array_like or None
            Distance to the surface (m), ≥ 0 or inf, broadcast to (...); None for the sky.

        Returns
        -------
        transmittance : numpy.ndarray
            Dimensionless, shape (..., nλ) at ``case.wavelengths``.
        radiance : numpy.ndarray
            sr⁻¹ per unit solar irradiance, shape (..., nλ).

        Raises
        ------
        InputError
            If ``distance`` is negative or does not broadcast.
        NotCovered
            If a scattering group of the atmosphere has more than one phase function.
        """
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
        """Transmittance of direct sunlight to the observer (``GetTransmittanceToSun``).

        At the observer, or for an observer in space where the ray toward the sun enters the atmosphere.

        Parameters
        ----------
        case : CaseLike
            The Case.

        Returns
        -------
        numpy.ndarray
            Dimensionless in [0, 1] at ``case.wavelengths``, shape (nλ,).
        """
        tables = self.tables(case)
        p = tables.parameters
        rays, enters = _observer_rays(p, case, np.asarray(case.sun_direction, dtype=float)[None, :])
        if not enters[0]:
            return self._per_case_wavelength(case, np.ones((len(p.wavelengths), 1)))[0]
        return self._per_case_wavelength(case, bt.transmittance_to_sun(p, tables.transmittance, rays.r, rays.mu))[0]

    def irradiance(self, case: Any) -> tuple[np.ndarray, np.ndarray]:
        """Direct sun and sky irradiance on a horizontal surface at the observer (``GetSunAndSkyIrradiance``).

        The observer is taken inside the atmosphere (its radius clamped to the top).

        Parameters
        ----------
        case : CaseLike
            The Case.

        Returns
        -------
        sun : numpy.ndarray
            Per unit solar irradiance, dimensionless, shape (nλ,) at ``case.wavelengths``.
        sky : numpy.ndarray
            Per unit solar irradiance, dimensionless, shape (nλ,).
        """
        tables = self.tables(case)
        p = tables.parameters
        r = np.array([min(p.bottom_radius + case.observer_altitude, p.top_radius)])
        mu_s = np.array([np.clip(case.sun_direction[2], -1.0, 1.0)])
        sun, sky_irradiance = sun_and_sky_irradiance(tables, r, mu_s, 1.0, mu_s)
        return self._per_case_wavelength(case, sun)[0], self._per_case_wavelength(case, sky_irradiance)[0]


MODEL = Bruneton2017()

__all__ = ["Bruneton2017", "BrunetonTables", "MODEL", "NAME", "combined_scattering", "ground_radiance", "sky",
           "sky_to_point", "sun_and_sky_irradiance"]
