"""Hillaire 2020: the sky and aerial perspective of Unreal Engine, from four small LUTs.

S. Hillaire, "A Scalable and Production Ready Sky and Atmosphere Rendering Technique",
Computer Graphics Forum 39(4) (EGSR 2020); reference repository sebh/UnrealEngineSkyAtmosphere
(RenderSkyRayMarching.hlsl, RenderSkyCommon.hlsl), whose sizes, sample counts and mappings
this module reproduces. Every table is a ray march of the single-scattering integral
L = ∫ T(0, t) Σ_c βsc,c(t) Φ_c(μ) T_sun(t) dt (Hoffman & Preetham 2002, Eq. 14–16), for a point sun
of unit top-of-atmosphere irradiance per wavelength (the rgb mode's units, sr⁻¹), with the
constituents' own coefficients, density profiles and phase functions (the paper: Rayleigh, Mie with
Cornette–Shanks, ozone absorption; any list of constituents here) and μ = cos(sun, view) in
phase.py's convention. Ψ_ms adds the multiple scattering.

The march (the repository's IntegrateScatteredLuminance). Along a ray, sample s sits at t_s and
stands for a step dt_s; σ_t is taken constant over the step, the source
S = Σ βsc,c Φ_c(μ) T_sun + σ_s Ψ_ms (T_sun from the transmittance LUT, 0 in the planet's shadow)
is integrated over it analytically, S (1 − e^{−σ_t dt})/σ_t, and attenuated by the steps before.
Fixed count N: t_s = ℓ(s + 0.3)/N and dt_s = t_s − t_{s−1} ("exact difference"), a
right-endpoint rule (first order; the last 0.7 step is dropped). Variable count (the sky):
N = 4 + 10·min(1, ℓ/100 km) steps spaced as the square of their index, sampled at 0.3 of each.

LUTs (texel centres and filtering as the repository: bilinear, clamp to edge):
- Transmittance, 256 × 64 (sun-independent, cached with ``tables.cached_tables``): Bruneton's
  mapping x_r = ρ/H, x_μ = (d − d_min)/(d_max − d_min) (ρ = √(r² − R_g²), H = √(R_t² − R_g²), d the
  distance to the top, d_min = R_t − r, d_max = ρ + H), texels at (i + ½)/n, 40 fixed steps.
- Multiple scattering, 32 × 32 (sun-independent, cached): altitude h/(R_t − R_g) and
  μ_sun/2 + ½, texels at i/31. Each holds Ψ_ms = L_2nd-order/(1 − f_ms) (Eq. 9–10): L_2nd-order
  (Eq. 5–6, light scattered once with the isotropic phase 1/4π, plus the sunlit Lambertian ground
  with ``ground_albedo``) and f_ms (Eq. 7–8, ∫σ_s T dt with unit source) averaged over 64
  directions, 20 fixed steps each.
- Sky view, 192 × 108 (per frame: observer altitude and sun zenith): azimuth from the sun's
  vertical plane with cos φ = 1 − 2u² (dense toward the sun; the sky is symmetric about that
  plane, so it wraps continuously at ±180°), view zenith ζ = ζ_h(1 − (1 − 2v)²) above the geometric
  horizon ζ_h = π/2 + dip and ζ_h + β(2v − 1)² below it (β = π/2 − dip), the horizon between rows 53
  and 54 at ±ζ_h/107² ≈ 0.008°; texels at i/(n − 1); variable steps, to the top or the ground.
- Aerial perspective, 32³ froxels (per frame): slice k centred at ((k + ½)/32)²·32·4 km (the
  repository's AP_KM_PER_SLICE = 4: 31 m to 124 km), 2(k + 1) fixed steps to it; a centre within
  10 m of the ground, or below it, is moved radially to 10 m and the ray aimed at it (the
  repository's trick, which keeps the froxels of rays toward the ground meaningful). Lookup at
  slice coordinate s = distance/4 km, texel depth √(s/32)·32 − ½; below s = ½ (2 km) the
  radiance and the opacity 1 − T are faded by 2s; beyond 124 km the last slice is used.

Per-pixel paths: observers inside the atmosphere read the sky from the sky-view LUT (the
repository's FASTSKY path); observers at or above the top ray-march every pixel with the variable
step count from where the ray enters the atmosphere (per-pixel marching, as the paper does for
views from space; the repository's shader takes the LUT only inside the atmosphere, and its
default froxel permutation would cut a space view at 128 km); aerial perspective always reads the
froxels, from space marched from the entry point (empty before it). Below the horizon the
sky-view LUT and the march end on a black ground, as in the repository (the ground bounce exists
only inside the multiple-scattering LUT); no sun disc, no refraction.

Direction sampling of the multiple-scattering LUT. As published, the 64 directions are an
8 × 8 grid of azimuth 2π(a + ½)/8 and polar angle φ = π(b + ½)/8, each weighted 4π/64: uniform
in angle, not in solid angle, so the poles (zenith, nadir) weigh too much and the horizon, where
the longest rays give the largest L_f, too little: f_ms and L_2nd-order come out low. The
repository's code has φ = arccos(1 − 2(b + ½)/8) instead (uniform in cos φ, "uniform
distribution", the published line kept as "bad non uniform"). ``MODEL`` uses the corrected sampling;
``MODEL_ORIGINAL`` ("hillaire-2020-original", ``original_ms_sampling=True``) the published one.

Deviations from the repository, and why: geometry in float64 with the cancellation-free
formulas of planet.py, per-wavelength values in float32 (as the GPU's textures); the planet's
shadow is the exact one (the repository shifts the planet 10 m toward each sample, which shadows
every sample below 10 m: all the first samples of a 2 m observer); rays enter the atmosphere at
its top (not 10 m inside); the multiple-scattering LUT's rows are at 10 m + v(R_t − R_g − 10 m)
(the repository adds its 0.01 km offset to the unit coordinate v, putting the lowest row at
600 m on Earth); lookups invert the texel mapping exactly (the repository's fromUnitToSubUvs is
off its inverse by ≤ 0.01 texel); the froxels' x, y are the sky-view parameterisation at 32 × 32
instead of a perspective camera's screen, because a Case asks by direction (a latlong view is
the whole sphere), and they keep the transmittance per wavelength (the repository stores the
mean of RGB in alpha for blending); the constituents' phase functions replace the fixed
Rayleigh/Cornette–Shanks pair; ``MultipleScatteringFactor`` is 1.

Cost: geometry per sample in numpy (float64), the per-wavelength loops of the march and of the
lookups compiled with numba (``hillaire_march``, equal to the numpy formulation to float32 rounding),
blocks of rays marched in :data:`THREADS` threads; the sun-independent tables are built once per
atmosphere and read back from the disk cache, the sky-view LUT and the froxels once per frame
(observer altitude and sun). Measured accuracy (transmittance LUT, single and multiple scattering,
aerial perspective, the two direction samplings) and build and frame times: ``benchmarks/README.md``,
"Model tables: build times and accuracy".

Spectral mode: every table is computed at all the Case's bands and the radiance reduced with
``mode_radiance``; the aerial transmittance is reduced as rgb(E_TOA·T)/rgb(E_TOA), the
top-of-atmosphere sun's colour through the segment (``base.aerial_in_mode``, as every model).
"""

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Any

import numpy as np

from skyref.atmosphere.models.base import (AERIAL, SKY, SUN, aerial_in_mode, mode_radiance, unit_directions,
                                           valid_directions)
from skyref.atmosphere.models.common import Optics, checked_distances, profile_optics
from skyref.atmosphere.models.hillaire_march import bilinear_lookups, scattered_luminance, trilinear_lookups
from skyref.atmosphere.models.tables import cached_tables
from skyref.atmosphere.arrays import NUMPY
from skyref.atmosphere.planet import ground_hit, line_crossings, radius_after, rise_after, air_segment
from skyref.errors import InputError

NAME = "hillaire-2020"
ORIGINAL_NAME = "hillaire-2020-original"

# Sizes and sample counts of the reference repository (sebh/UnrealEngineSkyAtmosphere).
TRANSMITTANCE_SIZE = (64, 256)      # texels (r, μ)
TRANSMITTANCE_SAMPLES = 40          # uniform ray-march steps per texel
MS_SIZE = (32, 32)                  # texels (altitude, μ_sun)
MS_SAMPLES = 20                     # uniform steps per direction
MS_DIRECTIONS = 8                   # √ of the 64 directions integrated per texel
PLANET_OFFSET = 10.0                # m: PLANET_RADIUS_OFFSET (0.01 km), the MS LUT's lowest row, the froxels' ground
SKY_VIEW_SIZE = (108, 192)          # texels (view zenith, azimuth to the sun)
VARIABLE_SAMPLES = (4.0, 14.0)      # min, max steps of the sky's ray march (RayMarchMinMaxSPP)
VARIABLE_SAMPLES_LENGTH = 100e3     # m of ray at which the step count reaches its maximum (tMax·0.01 per km)
AERIAL_SIZE = (32, 32, 32)          # froxels (depth slice, view zenith, azimuth to the sun)
AERIAL_SLICE_DEPTH = 4e3            # m per unit of the slice coordinate (AP_KM_PER_SLICE)
SAMPLE_OFFSET = 0.3                 # position of a sample inside its step (SampleSegmentT)

_VALUES_PER_BLOCK = 1 << 21         # ray-march values (rays × steps × channels) evaluated at once (memory)
THREADS = os.cpu_count() or 1       # blocks of rays marched at once
#: m above PLANET_OFFSET that a froxel centre at or below it is moved to (the repository's 0.001 km): strictly
#: above the offset, so that the moved centre is no longer "low".
_FROXEL_LIFT = 1e-3


# --- texture filtering ---------------------------------------------------------------------------

def _texel_corners(shape: tuple[int, ...], coordinates: tuple[np.ndarray, ...]) -> tuple[list, list]:
    """(lowest texel index per axis, fraction toward the next per axis) of a clamp-to-edge linear filter.

    At continuous texel indices (one array per axis, broadcast) of a table of ``shape``: each index clamped
    to [0, n_i − 1], its lowest texel at most n_i − 2.
    """
    lows, fractions = [], []
    for c, n in zip(np.broadcast_arrays(*coordinates), shape):
        c = np.clip(c, 0.0, n - 1.0)
        low = np.minimum(c.astype(np.intp), n - 2)
        lows.append(low)
        fractions.append(c - low)
    return lows, fractions


def _filtered(table: np.ndarray, coordinates: tuple[np.ndarray, ...], scale: np.ndarray | None = None) -> np.ndarray:
    """Bilinear or trilinear interpolation of a float32 ``table`` at continuous texel indices.

    The table is (rows, columns, nλ) or (slices, rows, columns, nλ), the indices one array per axis,
    broadcast, clamped to [0, n_i − 1]: a GPU's linear filter with clamp-to-edge addressing, as nested lerps
    a + f(b − a) along the last axis first (exact on constant tables; compiled, ``hillaire_march``). Returns
    (..., nλ) float32, times ``scale`` (...) if given.
    """
    lows, fractions = _texel_corners(table.shape[:-1], coordinates)
    shape = lows[0].shape
    scale = np.ones(shape) if scale is None else np.broadcast_to(scale, shape)
    lookup = {3: bilinear_lookups, 4: trilinear_lookups}[table.ndim]
    values = lookup(table, *(low.ravel() for low in lows), *(f.ravel().astype(np.float32) for f in fractions),
                    scale.astype(np.float32).ravel())
    return values.reshape(shape + table.shape[-1:])


def _bilinear_texels(table: np.ndarray, coordinates: tuple[np.ndarray, np.ndarray]) -> tuple:
    """(table, lowest row, lowest column, row fraction, column fraction) of a 2-D ``table`` lookup.

    The table (rows, columns, nλ) at continuous texel indices: ``_filtered``'s lookup as the arguments of
    ``hillaire_march.scattered_luminance`` (fractions float32).
    """
    (row, column), (fy, fx) = _texel_corners(table.shape[:2], coordinates)
    return table, row, column, fy.astype(np.float32), fx.astype(np.float32)


# --- the sun-independent tables --------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class HillaireLuts:
    """The atmosphere at the model's wavelengths and its two sun-independent LUTs.

    ``extinction`` and ``scattering`` (P, nλ) are Σ βex and Σ βsc (m⁻¹ at unit density) of the
    constituents on each density profile of ``optics``; ``transmittance`` (64, 256, nλ) is the
    transmittance LUT, ``multiple`` (32, 32, nλ) the multiple-scattering LUT Ψ_ms (sr⁻¹), None when
    multiple scattering is off. Per-wavelength values are float32, as a GPU's textures.
    """

    optics: Optics
    extinction: np.ndarray
    scattering: np.ndarray
    ground_radius: float
    top_altitude: float
    albedo: float
    transmittance: np.ndarray
    multiple: np.ndarray | None = None

    @property
    def horizon_length(self) -> float:
        """H = √(R_t² − R_g²) (m): the distance from the ground to the top along the horizon."""
        return float(np.sqrt(self.top_altitude * (2 * self.ground_radius + self.top_altitude)))

    def transmittance_texels(self, h: np.ndarray, mu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Continuous texel indices (row, column) of the transmittance LUT (Bruneton's mapping).

        A ray below the horizon reads the horizon's column.

        Parameters
        ----------
        h : numpy.ndarray
            Altitude (m), clamped to the atmosphere.
        mu : numpy.ndarray
            Cosine of the ray's zenith angle.

        Returns
        -------
        row, column : numpy.ndarray
            Texel indices, the arguments' broadcast shape.
        """
        R, top, H = self.ground_radius, self.top_altitude, self.horizon_length
        h = np.clip(h, 0.0, top)
        rho = np.sqrt(h * (2 * R + h))
        d = line_crossings(NUMPY, h, np.clip(mu, -1.0, 1.0), top, R)[1]
        d_min, d_max = top - h, rho + H
        x_mu, x_r = (d - d_min) / (d_max - d_min), rho / H
        rows, columns = self.transmittance.shape[:2]
        return x_r * rows - 0.5, x_mu * columns - 0.5

    def transmittance_to_top(self, h: np.ndarray, mu: np.ndarray, scale: np.ndarray | None = None) -> np.ndarray:
        """The LUT's transmittance from altitude h toward cos zenith μ up to the top, ignoring the ground.

        A ray below the horizon reads the horizon's column.

        Parameters
        ----------
        h : numpy.ndarray
            Altitude (m), in the atmosphere.
        mu : numpy.ndarray
            Cosine of the ray's zenith angle.
        scale : numpy.ndarray or None
            A factor per ray (...), if given.

        Returns
        -------
        numpy.ndarray
            T, dimensionless (times ``scale``), float32, shape (..., nλ).
        """
        return _filtered(self.transmittance, self.transmittance_texels(h, mu), scale)

    def sun_visibility(self, h: np.ndarray, mu_sun: np.ndarray) -> np.ndarray:
        """1 where the sun at cos zenith μ_sun is above the planet seen from altitude h (m), else 0.

        Parameters
        ----------
        h : numpy.ndarray
            Altitude (m).
        mu_sun : numpy.ndarray
            Cosine of the sun's zenith angle.

        Returns
        -------
        numpy.ndarray
            1 or 0, the arguments' broadcast shape.
        """
        shadow = np.isfinite(ground_hit(NUMPY, np.maximum(h, 0.0), np.clip(mu_sun, -1.0, 1.0), self.ground_radius))
        return np.where(shadow, 0.0, 1.0)

    def sun_transmittance(self, h: np.ndarray, mu_sun: np.ndarray) -> np.ndarray:
        """Transmittance (..., nλ) of sunlight at altitude h (m, in the atmosphere) with cos sun zenith μ_sun.

        The LUT's, and 0 where the planet hides the sun.

        Parameters
        ----------
        h : numpy.ndarray
            Altitude (m), in the atmosphere.
        mu_sun : numpy.ndarray
            Cosine of the sun's zenith angle.

        Returns
        -------
        numpy.ndarray
            Dimensionless, float32, shape (..., nλ).
        """
        return self.transmittance_to_top(h, mu_sun, self.sun_visibility(h, mu_sun))

    def multiple_texels(self, h: np.ndarray, mu_sun: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Continuous texel indices (row, column) of the multiple-scattering LUT.

        Parameters
        ----------
        h : numpy.ndarray
            Altitude (m).
        mu_sun : numpy.ndarray
            Cosine of the sun's zenith angle.

        Returns
        -------
        row, column : numpy.ndarray
            Texel indices, the arguments' broadcast shape.
        """
        rows, columns = self.multiple.shape[:2]
        return h / self.top_altitude * (rows - 1), (0.5 * mu_sun + 0.5) * (columns - 1)


def _profile_densities(optics: Optics, h: np.ndarray) -> np.ndarray:
    """ρ_p(h) (..., P) of the optics' density profiles."""
    densities = [profile(h) for profile in optics.profiles]
    return np.stack(densities, axis=-1) if densities else np.zeros(np.shape(h) + (0,))


def _profile_scattering(optics: Optics) -> np.ndarray:
    """Σ βsc (P, nλ), m⁻¹ at unit density, of the scatterers on each profile."""
    total = np.zeros_like(optics.extinction)
    for p, beta, _ in optics.scatterers:
        total[p] += beta
    return total


def _uniform_steps(length: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(t, dt) (k, n) m of the repository's fixed-count march over [0, length].

    Sample s at t_s = length·(s + 0.3)/n, weighted by dt_s = t_s − t_{s−1} (t_{−1} = 0), so the first step is
    0.3 of the others and the last 0.7 of a step is not covered ("exact difference").
    """
    t = length[:, None] * (np.arange(n) + SAMPLE_OFFSET) / n
    return t, np.diff(t, axis=1, prepend=0.0)


def _variable_steps(length: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(t, dt) (k, 14) m of the repository's variable-count march over [0, length].

    N = 4 + 10·min(1, length/100 km) steps (fractional), step s over [T_f (s/F)², T_f ((s + 1)/F)²] with
    F = ⌊N⌋ and T_f = length·F/N, the last (fractional) step up to ``length``, each sampled at 0.3 of its width.
    Unused steps have dt = 0.
    """
    low, high = VARIABLE_SAMPLES
    count = low + (high - low) * np.clip(length / VARIABLE_SAMPLES_LENGTH, 0.0, 1.0)
    floor = np.floor(count)
    s = np.arange(int(high))
    floor_length = (length * floor / count)[:, None]
    t0 = floor_length * (s / floor[:, None]) ** 2
    end = ((s + 1) / floor[:, None]) ** 2
    t1 = np.where(end > 1.0, length[:, None], floor_length * end)
    used = s < count[:, None]
    return np.where(used, t0 + SAMPLE_OFFSET * (t1 - t0), 0.0), np.where(used, t1 - t0, 0.0)


@dataclass(frozen=True)
class _MarchRays:
    """Rays from their first sample point.

    Altitude h0 (m), cos zenith μ, ν = cos(ray, sun), cos sun zenith μ_sun at h0, the length (m) to march and
    ``ground`` (the march ends on the ground).
    """

    h0: np.ndarray
    mu: np.ndarray
    nu: np.ndarray
    mu_sun: np.ndarray
    length: np.ndarray
    ground: np.ndarray

    def take(self, index: Any) -> "_MarchRays":
        return _MarchRays(*(getattr(self, f)[index] for f in self.__dataclass_fields__))


def _rays(tables: HillaireLuts, h0: Any, mu: np.ndarray, nu: np.ndarray, mu_sun: Any,
          limit: np.ndarray | float = np.inf) -> tuple[_MarchRays, np.ndarray]:
    """(rays, reaches) from an observer at altitude h0 (m) along cos zenith ``mu``, ν = ``nu``.

    The sun is at cos zenith ``mu_sun``. Each ray starts where it enters the atmosphere (at the observer
    inside it) and ends on the ground, at the top or at ``limit`` (m from the observer), whichever is
    first. ``reaches`` is False where the ray misses the atmosphere or ``limit`` ends it before.
    """
    R, top = tables.ground_radius, tables.top_altitude
    mu = np.clip(mu, -1.0, 1.0)
    h0 = np.broadcast_to(np.asarray(h0, dtype=float), mu.shape)
    enter, leave = air_segment(NUMPY, h0, mu, R, top)
    reaches = np.isfinite(enter) & (limit > enter)
    start = np.where(reaches, enter, 0.0)
    end = np.where(reaches, np.minimum(leave, limit), 0.0)
    r0 = R + h0
    h_start = h0 + rise_after(NUMPY, r0, mu, start)
    r_start = R + h_start
    ground = reaches & np.isfinite(ground_hit(NUMPY, h0, mu, R)) & (leave <= limit)
    rays = _MarchRays(h_start, np.clip((r0 * mu + start) / r_start, -1.0, 1.0), nu,
                 np.clip((r0 * mu_sun + start * nu) / r_start, -1.0, 1.0), end - start, ground)
    return rays, reaches


def _march_block(tables: HillaireLuts, rays: _MarchRays, t: np.ndarray, dt: np.ndarray, phase: bool,
                 ground: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """IntegrateScatteredLuminance of the repository for (k,) rays with steps (t, dt) (k, n).

    (L (k, nλ) sr⁻¹, transmittance (k, nλ), L_f (k, nλ), the paper's Eq. 8).

    Per step, the source S = σ_s,Φ T_sun + σ_s Ψ_ms (σ_s,Φ = Σ βsc,c Φ_c(ν) with ``phase``, else
    σ_s/4π) is integrated analytically over the step with constant σ_t, ∫e^{−σ_t s} ds =
    (1 − e^{−σ_t dt})/σ_t (Frostbite's (S − S e^{−σ_t dt})/σ_t), and attenuated by the steps before;
    with ``ground``, rays that end on the ground add the sunlit Lambertian ground
    T_sun T max(μ_sun, 0) a/π. Geometry in float64 here, per sample; the per-wavelength arithmetic in
    float32, in ``hillaire_march.scattered_luminance`` (numba) but for e^{−σ_t dt} − 1 (numpy's expm1).
    """
    R = tables.ground_radius
    r0 = (R + rays.h0)[:, None]
    h = np.maximum(rays.h0[:, None] + rise_after(NUMPY, r0, rays.mu[:, None], t), 0.0)
    mu_sun = np.clip((r0 * rays.mu_sun[:, None] + t * rays.nu[:, None]) / (R + h), -1.0, 1.0)
    density = _profile_densities(tables.optics, h).astype(np.float32)          # (k, n, P)
    dt = dt.astype(np.float32)
    lost = (density * dt[..., None]) @ -tables.extinction                      # −σ_t dt (k, n, nλ)
    np.expm1(lost, out=lost)                                                   # e^{−σ_t dt} − 1
    angular = tables.optics.angular_scattering(rays.nu).astype(np.float32) if phase else None
    multiple = None if tables.multiple is None else _bilinear_texels(tables.multiple, tables.multiple_texels(h, mu_sun))
    radiance, transmittance, scattered = scattered_luminance(
        lost, dt, density, tables.extinction, tables.scattering, angular,
        _bilinear_texels(tables.transmittance, tables.transmittance_texels(h, mu_sun)),
        tables.sun_visibility(h, mu_sun).astype(np.float32), multiple)
    if ground and np.any(rays.ground):
        g = np.flatnonzero(rays.ground)
        mu_ground = np.clip(((R + rays.h0[g]) * rays.mu_sun[g] + rays.length[g] * rays.nu[g]) / R, -1.0, 1.0)
        lambert = np.maximum(mu_ground, 0.0) * tables.albedo / np.pi
        radiance[g] += tables.transmittance_to_top(np.zeros(len(g)), mu_ground, lambert) * transmittance[g]
    return radiance, transmittance, scattered


def _march(tables: HillaireLuts, rays: _MarchRays, steps: Any, phase: bool = True,
           ground: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``_march_block`` in blocks of rays, at least one per thread (:data:`THREADS`).

    Numpy and the compiled loop release the GIL; ``steps(length)`` gives (t, dt) per ray.
    """
    n_lambda = tables.transmittance.shape[-1]
    width = max(n_lambda, len(tables.optics.profiles))
    size = len(rays.h0)
    results = [np.zeros((size, n_lambda)) for _ in range(3)]
    if size == 0:
        return tuple(results)
    n_steps = steps(rays.length[:1])[0].shape[1]
    block = max(1, min(_VALUES_PER_BLOCK // (n_steps * width), -(-size // THREADS)))

    def march(i: int) -> None:
        part = rays.take(slice(i, i + block))
        t, dt = steps(part.length)
        for result, value in zip(results, _march_block(tables, part, t, dt, phase, ground)):
            result[i:i + block] = value

    with ThreadPoolExecutor(THREADS) as pool:
        list(pool.map(march, range(0, size, block)))
    return tuple(results)


# --- LUT builds ----------------------------------------------------------------------------------

def _transmittance_lut(optics: Optics, ground_radius: float, top_altitude: float,
                       samples: int = TRANSMITTANCE_SAMPLES) -> np.ndarray:
    """The transmittance LUT (64, 256, nλ).

    Texel (j, i) at x_r = (j + ½)/64, x_μ = (i + ½)/256 holds T to the top from r = √(ρ² + R_g²), ρ = H x_r,
    along the μ whose distance to the top is d = d_min + x_μ (d_max − d_min), d_min = R_t − r, d_max = ρ + H
    (Bruneton's mapping, rays that reach the top only), by a uniform march of ``samples`` steps (40).
    """
    R, top = ground_radius, top_altitude
    rows, columns = TRANSMITTANCE_SIZE
    H = np.sqrt(top * (2 * R + top))
    rho = H * (np.arange(rows) + 0.5)[:, None] / rows
    h = rho * rho / (np.sqrt(rho * rho + R * R) + R)
    r = R + h
    d_min, d_max = top - h, rho + H
    d = d_min + (np.arange(columns) + 0.5) / columns * (d_max - d_min)
    mu = np.clip(((top - h) * (R + top + r) - d * d) / (2 * r * d), -1.0, 1.0)   # (R_t² − r² − d²)/(2rd)
    h, r, mu, d = (np.broadcast_to(x, d.shape).ravel() for x in (h, r, mu, d))
    t, dt = _uniform_steps(d, samples)
    columns_m = np.einsum("kn,knp->kp", dt,
                          _profile_densities(optics, h[:, None] + rise_after(NUMPY, r[:, None], mu[:, None], t)))
    return np.exp(-columns_m @ optics.extinction).reshape(rows, columns, -1).astype(np.float32)


def direction_set(original: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Directions and weights of the multiple-scattering LUT's integral over the sphere.

    (1/4π)∫f dω ≈ Σ w f: an 8 × 8 grid of azimuths 2π(a + ½)/8 and polar angles arccos(1 − 2(b + ½)/8)
    (uniform in cos, the corrected repository), or π(b + ½)/8 (``original``: uniform in angle, as
    published), each with weight 1/64.

    Parameters
    ----------
    original : bool
        The published direction set (uniform in polar angle) instead of the corrected one.

    Returns
    -------
    directions : numpy.ndarray
        Unit vectors (+Z up), shape (64, 3).
    weights : numpy.ndarray
        Dimensionless, each 1/64, shape (64,).
    """
    n = MS_DIRECTIONS
    centres = (np.arange(n) + 0.5) / n
    azimuth = np.repeat(2 * np.pi * centres, n)
    polar = np.tile(np.pi * centres if original else np.arccos(1 - 2 * centres), n)
    directions = np.stack([np.cos(azimuth) * np.sin(polar), np.sin(azimuth) * np.sin(polar), np.cos(polar)], axis=-1)
    return directions, np.full(n * n, 1.0 / (n * n))


def second_order(tables: HillaireLuts, altitudes: np.ndarray, mu_suns: np.ndarray, directions: np.ndarray,
                 weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """L_2nd-order and f_ms of the multiple-scattering LUT (Hillaire 2020, Eq. 5–8).

    Eq. 5–6: light scattered once, isotropic phase, plus the sunlit ground; Eq. 7–8: f_ms, ∫σ_s T dt with
    unit source; each ray marched in 20 uniform steps (``MS_SAMPLES``).

    Parameters
    ----------
    tables : HillaireLuts
        The atmosphere and its transmittance LUT.
    altitudes : numpy.ndarray
        Altitudes (m), shape (a,).
    mu_suns : numpy.ndarray
        Cosines of the sun's zenith angle, shape (s,).
    directions : numpy.ndarray
        Unit vectors to integrate over (+Z up), shape (m, 3).
    weights : numpy.ndarray
        Their weights, Σ w f ≈ (1/4π)∫f dω, shape (m,).

    Returns
    -------
    second : numpy.ndarray
        L_2nd-order, sr⁻¹ per unit solar irradiance, shape (a, s, nλ).
    f_ms : numpy.ndarray
        Dimensionless, shape (a, nλ).
    """
    a, s = len(altitudes), len(mu_suns)
    h = np.broadcast_to(np.asarray(altitudes, float)[:, None, None], (a, s, len(weights))).ravel()
    mu_sun = np.broadcast_to(np.asarray(mu_suns, float)[None, :, None], (a, s, len(weights))).ravel()
    y, z = (np.broadcast_to(c, (a, s, len(weights))).ravel() for c in directions.T[1:])
    nu = y * np.sqrt(np.maximum(1 - mu_sun * mu_sun, 0.0)) + z * mu_sun       # the sun at (0, sin θ_s, cos θ_s)
    rays, _ = _rays(tables, h, z, nu, mu_sun)
    radiance, _, scattered = _march(tables, rays, lambda length: _uniform_steps(length, MS_SAMPLES), phase=False,
                                    ground=True)
    shape = (a, s, len(weights), -1)
    return (np.einsum("asml,m->asl", radiance.reshape(shape), weights),
            np.einsum("aml,m->al", scattered.reshape(shape)[:, 0], weights))


def _multiple_scattering_lut(tables: HillaireLuts, original: bool) -> np.ndarray:
    """Ψ_ms = L_2nd-order/(1 − f_ms) (32, 32, nλ) (paper Eq. 9–10).

    Rows at altitudes 10 m + j/31 (R_t − R_g − 10 m), columns at cos sun zenith 2i/31 − 1.
    """
    rows, columns = MS_SIZE
    altitudes = PLANET_OFFSET + np.arange(rows) / (rows - 1) * (tables.top_altitude - PLANET_OFFSET)
    second, f_ms = second_order(tables, altitudes, np.arange(columns) / (columns - 1) * 2 - 1,
                                *direction_set(original))
    return (second / (1 - f_ms[:, None, :])).astype(np.float32)


@lru_cache(maxsize=8)
def model_tables(atmosphere: Any, wavelengths: tuple[float, ...], multiple_scattering: bool = True,
                 original_ms_sampling: bool = False) -> HillaireLuts:
    """The sun-independent LUTs of ``atmosphere``, from the disk cache (``tables.cached_tables``) when present.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    wavelengths : tuple of float
        Wavelengths (nm).
    multiple_scattering : bool
        Build the Ψ_ms LUT too (else ``multiple`` is None).
    original_ms_sampling : bool
        Integrate Ψ_ms over the published direction set (``direction_set``).

    Returns
    -------
    HillaireLuts
        The transmittance LUT and, with ``multiple_scattering``, the Ψ_ms LUT.
    """
    optics = profile_optics(atmosphere, np.array(wavelengths, dtype=float))
    R, top = float(atmosphere.ground_radius), float(atmosphere.thickness)
    settings = {"wavelengths": list(wavelengths), "transmittance": [*TRANSMITTANCE_SIZE, TRANSMITTANCE_SAMPLES]}
    transmittance = cached_tables(f"{NAME}-transmittance", atmosphere, settings, lambda: {
        "transmittance": _transmittance_lut(optics, R, top)})["transmittance"]
    tables = HillaireLuts(optics, optics.extinction.astype(np.float32),
                          _profile_scattering(optics).astype(np.float32), R, top, float(atmosphere.ground_albedo),
                          transmittance)
    if not multiple_scattering:
        return tables
    settings |= {"multiple_scattering": [*MS_SIZE, MS_SAMPLES, MS_DIRECTIONS, PLANET_OFFSET],
                 "sampling": "original" if original_ms_sampling else "uniform"}
    multiple = cached_tables(f"{NAME}-multiple-scattering", atmosphere, settings, lambda: {
        "multiple": _multiple_scattering_lut(tables, original_ms_sampling)})["multiple"]
    return replace(tables, multiple=multiple)


# --- the per-frame LUTs (sky view, aerial perspective) --------------------------------------------

def _horizon(ground_radius: float, h0: float) -> tuple[float, float]:
    """(ζ_h, β) (rad) of the geometric horizon seen from altitude h0.

    The zenith angle of the geometric horizon seen from altitude h0 (m), π/2 + dip, and the angle
    β = π/2 − dip between the horizon and the nadir.
    """
    dip = float(np.arctan2(np.sqrt(h0 * (2 * ground_radius + h0)), ground_radius))
    return np.pi / 2 + dip, np.pi / 2 - dip


def _zenith_of_row(v: np.ndarray, horizon: float, beta: float) -> np.ndarray:
    """View zenith angle (rad) at the sky-view coordinate v ∈ [0, 1].

    ζ_h(1 − (1 − 2v)²) above the horizon (v < ½), ζ_h + β(2v − 1)² below it, dense at the horizon.
    """
    return np.where(v < 0.5, horizon * (1 - (1 - 2 * v) ** 2), horizon + beta * (2 * v - 1) ** 2)


def _row_of_zenith(zenith: np.ndarray, horizon: float, beta: float) -> np.ndarray:
    """The inverse of ``_zenith_of_row``: v (…) for view zenith angles (rad)."""
    above = 0.5 * (1 - np.sqrt(np.clip(1 - zenith / horizon, 0.0, 1.0)))
    below = 0.5 + 0.5 * np.sqrt(np.clip((zenith - horizon) / beta, 0.0, 1.0))
    return np.where(zenith <= horizon, above, below)


def _view_grid(tables: HillaireLuts, h0: float, rows: int, columns: int) -> tuple[np.ndarray, np.ndarray]:
    """(μ, cos φ) (rows·columns,) of the texel centres of a (view zenith × azimuth to the sun) table.

    Rows at v = j/(rows − 1) (``_zenith_of_row``), columns at u = i/(columns − 1) with cos of the azimuth φ
    from the sun's vertical plane 1 − 2u² (dense toward the sun).
    """
    zenith = _zenith_of_row(np.arange(rows) / (rows - 1), *_horizon(tables.ground_radius, h0))
    cos_azimuth = 1 - 2 * (np.arange(columns) / (columns - 1)) ** 2
    mu, cos_azimuth = np.meshgrid(np.cos(zenith), cos_azimuth, indexing="ij")
    return mu.ravel(), cos_azimuth.ravel()


def _scattering_cosine(mu: np.ndarray, cos_azimuth: np.ndarray, mu_sun: float) -> np.ndarray:
    """ν = cos(ray, sun) of rays with cos zenith μ at azimuth φ (cos φ) from the sun at cos zenith μ_sun."""
    return np.sqrt((1 - mu) * (1 + mu)) * cos_azimuth * np.sqrt(max(1 - mu_sun * mu_sun, 0.0)) + mu * mu_sun


def _view_texels(tables: HillaireLuts, h0: float, sun: np.ndarray, d: np.ndarray, rows: int,
                 columns: int) -> tuple[np.ndarray, np.ndarray]:
    """Texel indices (y, x) of unit directions d (n, 3) in a (rows × columns) ``_view_grid`` table."""
    horizon, beta = _horizon(tables.ground_radius, h0)
    v = _row_of_zenith(np.arccos(np.clip(d[:, 2], -1.0, 1.0)), horizon, beta)
    across = np.hypot(d[:, 0], d[:, 1]) * np.hypot(sun[0], sun[1])
    with np.errstate(invalid="ignore", divide="ignore"):
        cos_azimuth = np.where(across > 1e-12, (d[:, 0] * sun[0] + d[:, 1] * sun[1]) / across, 1.0)
    u = np.sqrt(np.clip(0.5 - 0.5 * cos_azimuth, 0.0, 1.0))
    return v * (rows - 1), u * (columns - 1)


@lru_cache(maxsize=4)
def _sky_view_lut(tables: HillaireLuts, h0: float, mu_sun: float) -> np.ndarray:
    """The sky-view LUT (108, 192, nλ) sr⁻¹ for an observer inside the atmosphere.

    Each texel's ray marched with the variable step count, the constituents' phase functions and Ψ_ms, to the
    top or the (black) ground.
    """
    mu, cos_azimuth = _view_grid(tables, h0, *SKY_VIEW_SIZE)
    rays, _ = _rays(tables, h0, mu, _scattering_cosine(mu, cos_azimuth, mu_sun), mu_sun)
    radiance, _, _ = _march(tables, rays, _variable_steps)
    return radiance.reshape(*SKY_VIEW_SIZE, -1).astype(np.float32)


def _slice_depth(k: np.ndarray) -> np.ndarray:
    """Distance (m) of the centre of aerial slice k: ((k + ½)/32)²·32·4 km (square distribution)."""
    n = AERIAL_SIZE[0]
    return ((k + 0.5) / n) ** 2 * n * AERIAL_SLICE_DEPTH


def _froxel_targets(tables: HillaireLuts, h0: float, mu: np.ndarray, depth: float) -> tuple[np.ndarray, np.ndarray]:
    """(μ, distance m) from the observer (altitude h0 m) of the froxel centres at ``depth`` (m) along cos zenith ``mu``.

    A centre at most 10 m above the ground (or below it) is moved radially to 10.001 m and the ray aimed at
    it, as the repository does.
    """
    R = tables.ground_radius
    r0 = R + h0
    low = h0 + rise_after(NUMPY, r0, mu, depth) <= PLANET_OFFSET
    scale = (R + PLANET_OFFSET + _FROXEL_LIFT) / radius_after(NUMPY, r0, mu, depth)
    across, up = depth * np.sqrt((1 - mu) * (1 + mu)) * scale, (r0 + depth * mu) * scale - r0
    distance = np.hypot(across, up)
    return np.where(low, up / distance, mu), np.where(low, distance, depth)


@lru_cache(maxsize=4)
def _aerial_volume(tables: HillaireLuts, h0: float, mu_sun: float) -> tuple[np.ndarray, np.ndarray]:
    """(in-scattered radiance, opacity 1 − T) (32, 32, 32, nλ) of the froxels (slice, view zenith, azimuth to the sun).

    Slice k marched in 2(k + 1) uniform steps from the observer (or where its ray enters the atmosphere) to
    its centre (``_froxel_targets`` at ``_slice_depth(k)``), or to the ground or the top if nearer; a slice
    that ends before the atmosphere is empty (0, 1).
    """
    slices, rows, columns = AERIAL_SIZE
    mu, cos_azimuth = _view_grid(tables, h0, rows, columns)
    radiance = np.zeros((slices, len(mu), tables.transmittance.shape[-1]))
    opacity = np.zeros_like(radiance)
    for k in range(slices):
        target, distance = _froxel_targets(tables, h0, mu, float(_slice_depth(k)))
        rays, reaches = _rays(tables, h0, target, _scattering_cosine(target, cos_azimuth, mu_sun), mu_sun, distance)
        L, T, _ = _march(tables, rays.take(reaches), lambda length: _uniform_steps(length, 2 * (k + 1)))
        radiance[k, reaches], opacity[k, reaches] = L, 1 - T
    shape = (slices, rows, columns, -1)
    return radiance.reshape(shape).astype(np.float32), opacity.reshape(shape).astype(np.float32)


def _aerial_lookup(tables: HillaireLuts, h0: float, sun: np.ndarray, d: np.ndarray,
                   distance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(transmittance, radiance) (n, nλ) from the froxels at unit directions d (n, 3) and distances (n,) m.

    Slice coordinate s = distance/4 km, texel depth √(s/32)·32 − ½; below s = ½ the first froxels are faded
    toward the observer by the weight 2s (radiance and opacity 1 − T alike).
    """
    radiance, opacity = _aerial_volume(tables, h0, float(sun[2]))
    slices, rows, columns = AERIAL_SIZE
    s = distance / AERIAL_SLICE_DEPTH
    weight = np.clip(2 * s, 0.0, 1.0)
    depth = np.sqrt(np.maximum(s, 0.5) / slices) * slices - 0.5
    y, x = _view_texels(tables, h0, sun, d, rows, columns)
    return 1 - _filtered(opacity, (depth, y, x), weight), _filtered(radiance, (depth, y, x), weight)


def _marched_sky(tables: HillaireLuts, h0: float, sun: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Radiance (n, nλ) sr⁻¹ of the per-pixel march (observers at or above the top).

    From where each ray enters the atmosphere, variable step count, 0 for rays that miss it.
    """
    rays, reaches = _rays(tables, h0, d[:, 2], np.clip(d @ sun, -1.0, 1.0), float(sun[2]))
    radiance = np.zeros((len(d), tables.transmittance.shape[-1]))
    radiance[reaches], _, _ = _march(tables, rays.take(reaches), _variable_steps)
    return radiance


def _observer_sun_transmittance(tables: HillaireLuts, h0: float, mu_sun: float) -> np.ndarray:
    """(nλ,) transmittance of direct sunlight at the observer.

    The LUT from where the sun ray enters the atmosphere (the observer inside it), 0 behind the planet, 1 for
    a sun ray from space that misses the atmosphere.
    """
    rays, reaches = _rays(tables, h0, np.array([mu_sun]), np.array([1.0]), mu_sun)
    if not reaches[0]:
        return np.ones(tables.transmittance.shape[-1])
    return tables.sun_transmittance(rays.h0, rays.mu)[0]


# --- the model ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class Hillaire2020:
    """Hillaire 2020 (module docstring).

    ``original_ms_sampling``: integrate the multiple-scattering LUT over the published, biased direction set
    (uniform in polar angle); ``multiple_scattering``: False sets Ψ_ms = 0 (single scattering through the same
    LUTs, for tests).
    """

    original_ms_sampling: bool = False
    multiple_scattering: bool = True

    capabilities = frozenset({SKY, AERIAL, SUN})

    def __post_init__(self):
        """Check the switches: ``InputError`` unless each is True or False."""
        for field in ("original_ms_sampling", "multiple_scattering"):
            if not isinstance(getattr(self, field), bool):
                raise InputError(field, getattr(self, field), "must be True or False")

    @property
    def name(self) -> str:
        """``hillaire-2020`` or ``hillaire-2020-original``, ``-single-scattering`` appended without Ψ_ms."""
        name = ORIGINAL_NAME if self.original_ms_sampling else NAME
        return name if self.multiple_scattering else f"{name}-single-scattering"

    @property
    def description(self) -> str:
        """One paragraph: the LUTs, their sizes, the direction sampling and what the model ignores."""
        sampling = ("the published direction sampling of the multiple-scattering LUT (uniform in polar "
                    "angle, biased)" if self.original_ms_sampling else
                    "the repository's corrected, uniform direction sampling of the multiple-scattering LUT")
        return ("Hillaire 2020 (\"A Scalable and Production Ready Sky and Atmosphere Rendering Technique\", "
                "EGSR 2020), as in sebh/UnrealEngineSkyAtmosphere: transmittance LUT 256x64, isotropic "
                "multiple-scattering LUT 32x32 (Psi_ms = L2/(1-f_ms), 64 directions, ground bounce), sky-view "
                "LUT 192x108 per frame for observers in the atmosphere, per-pixel ray march from space, "
                f"aerial-perspective froxels 32^3 over 128 km; {sampling}. "
                + ("" if self.multiple_scattering else "Multiple scattering off (Psi_ms = 0). ")
                + "Black ground below the horizon, no refraction, no sun disc.")

    def tables(self, case: Any) -> HillaireLuts:
        """The sun-independent tables at ``case.wavelengths`` (built once, cached on disk).

        Parameters
        ----------
        case : CaseLike
            The Case.

        Returns
        -------
        HillaireLuts
            The atmosphere at ``case.wavelengths`` and its sun-independent LUTs.
        """
        return model_tables(case.atmosphere, tuple(float(w) for w in case.wavelengths), self.multiple_scattering,
                            self.original_ms_sampling)

    def spectral_sky(self, case: Any, directions: Any) -> np.ndarray:
        """Sky radiance (..., nλ) in sr⁻¹ per unit solar irradiance at case.wavelengths.

        The sky-view LUT inside the atmosphere, the per-pixel march from space.

        Parameters
        ----------
        case : CaseLike
            The Case.
        directions : array_like
            Unit view vectors in the observer frame, shape (..., 3).

        Returns
        -------
        numpy.ndarray
            sr⁻¹ per unit solar irradiance, shape (..., nλ); NaN for NaN directions.
        """
        v = unit_directions(directions)
        ok = valid_directions(v)
        tables = self.tables(case)
        h0, sun = float(case.observer_altitude), case.sun_direction
        radiance = np.full(v.shape[:-1] + (len(case.wavelengths),), np.nan)
        if h0 < tables.top_altitude:
            y, x = _view_texels(tables, h0, sun, v[ok], *SKY_VIEW_SIZE)
            radiance[ok] = _filtered(_sky_view_lut(tables, h0, float(sun[2])), (y, x))
        else:
            radiance[ok] = _marched_sky(tables, h0, sun, v[ok])
        return radiance

    def spectral_aerial(self, case: Any, directions: Any, distance: Any) -> tuple[np.ndarray, np.ndarray]:
        """Transmittance and in-scattered radiance per wavelength from the aerial-perspective froxels.

        Parameters
        ----------
        case : CaseLike
            The Case.
        directions : array_like
            Unit view vectors in the observer frame, shape (..., 3).
        distance : array_like
            Distance to the surface (m), ≥ 0 or inf, broadcast to (...).

        Returns
        -------
        transmittance : numpy.ndarray
            Dimensionless, shape (..., nλ) at ``case.wavelengths``.
        radiance : numpy.ndarray
            sr⁻¹ per unit solar irradiance, shape (..., nλ).

        Raises
        ------
        InputError
            If a distance is negative or does not broadcast.
        """
        v = unit_directions(directions)
        s = checked_distances(distance, v.shape[:-1])
        ok = valid_directions(v) & ~np.isnan(s)
        tables = self.tables(case)
        shape = v.shape[:-1] + (len(case.wavelengths),)
        transmittance, radiance = np.full(shape, np.nan), np.full(shape, np.nan)
        transmittance[ok], radiance[ok] = _aerial_lookup(tables, float(case.observer_altitude), case.sun_direction,
                                                         v[ok], s[ok])
        return transmittance, radiance

    def sky_radiance(self, case: Any, directions: Any) -> np.ndarray:
        """Sky radiance (..., 3) in the mode's units (black ground below the horizon).

        Parameters
        ----------
        case : CaseLike
            The Case.
        directions : array_like
            Unit view vectors in the observer frame, shape (..., 3).

        Returns
        -------
        numpy.ndarray
            Radiance in the mode's units, shape (..., 3).
        """
        return mode_radiance(case, self.spectral_sky(case, directions))

    def aerial_perspective(self, case: Any, directions: Any, distance: Any) -> tuple[np.ndarray, np.ndarray]:
        """Transmittance and in-scattered radiance to a surface at ``distance`` along ``directions``.

        Parameters
        ----------
        case : CaseLike
            The Case.
        directions : array_like
            Unit view vectors in the observer frame, shape (..., 3).
        distance : array_like
            Distance to the surface (m), ≥ 0 or inf, broadcast to (...).

        Returns
        -------
        transmittance : numpy.ndarray
            Dimensionless, shape (..., 3).
        inscatter : numpy.ndarray
            In-scattered radiance in the mode's units, shape (..., 3): the surface is seen as
            surface·transmittance + inscatter.
        """
        transmittance, radiance = self.spectral_aerial(case, directions, distance)
        return aerial_in_mode(case, transmittance, radiance)

    def sun_transmittance(self, case: Any) -> np.ndarray:
        """(nλ,) transmittance of direct sunlight to the observer, from the transmittance LUT.

        Parameters
        ----------
        case : CaseLike
            The Case.

        Returns
        -------
        numpy.ndarray
            Dimensionless in [0, 1], shape (nλ,): 0 behind the planet, 1 for a sun ray from space that misses the
            atmosphere.
        """
        mu_sun = float(np.clip(np.sin(case.sun_elevation), -1.0, 1.0))
        return _observer_sun_transmittance(self.tables(case), float(case.observer_altitude), mu_sun)


MODEL = Hillaire2020()
MODEL_ORIGINAL = Hillaire2020(original_ms_sampling=True)

__all__ = ["Hillaire2020", "HillaireLuts", "MODEL", "MODEL_ORIGINAL", "NAME", "ORIGINAL_NAME", "direction_set",
           "model_tables", "second_order"]
