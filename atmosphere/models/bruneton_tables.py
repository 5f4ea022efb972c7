"""The precomputed tables of Bruneton's atmosphere model and their lookups.

E. Bruneton, F. Neyret, "Precomputed Atmospheric Scattering", Computer Graphics Forum 27(4)
(EGSR 2008), as improved in E. Bruneton's 2017 open-source implementation
(github.com/ebruneton/precomputed_atmospheric_scattering, ``atmosphere/functions.glsl`` and
``model.cc``). Function names below follow ``functions.glsl``; the paper's Sect. 2.2 writes
the radiance as L = L0 + R[L] + S[L] (ground reflection R, in-scattering S[L] = ∫ T J[L],
J[L] = ∫ Σ_c βsc,c Φ_c L dω) and Sect. 4 sums the series of scattering orders L1, L2, ...
precomputed in tables. A ray is described as in the implementation: radius r (m) from the
planet centre, μ = cos of its zenith angle, μs = cos of the sun's zenith angle at the point
and ν = cos of the angle between the ray and the sun (the scattering cosine of phase.py).

Tables (sizes are settings; the defaults are the implementation's):

- transmittance T(r, μ) to the top of the atmosphere, 256 (μ) × 64 (r), each texel a
  500-interval trapezoid of the columns ∫ρ_p (``ComputeTransmittanceToTopAtmosphereBoundary``);
- single scattering without its phase function, Rayleigh-like and Mie-like kept apart,
  and the orders 2..N summed into the Rayleigh table divided by the Rayleigh phase
  ("scattering" and "single_mie"), 32 (r) × 128 (μ) × 32 (μs) × 8 (ν), stored as the
  implementation's 3D texture of width ν·μs, height μ and depth r;
- ground irradiance of the orders 1..N−1 on a horizontal surface, 64 (μs) × 16 (r).

Parameterisations (``GetTransmittanceTextureUvFromRMu``, ``GetScatteringTextureUvwzFromRMuMuSNu``,
``GetIrradianceTextureUvFromRMuS``): r through ρ/H (ρ = √(r² − R_g²) the distance to the horizon,
H = √(R_t² − R_g²)); μ through the distance d to the nearest boundary relative to its extremes
(the scattering table's lower half for rays that hit the ground, upper half for the others);
μs through the distance to the top from the ground along the sun, x = max(1 − a/A, 0)/(1 + a)
with A fixed by μs_min = cos(max sun zenith angle), 120°; ν linearly. The implementation maps a
unit-range coordinate x to the texture coordinate 0.5/n + x(1 − 1/n), so that hardware linear
filtering interpolates between texel centres placed at x = j/(n − 1). Here each table is the
array of those texels and a lookup interpolates linearly in x between them, clamping at the
ends: the same numbers. The reference's two 3D lookups lerped over ν (``GetScattering``) are
one quadrilinear interpolation of the same array viewed as (r, μ, ν, μs), which is how it is
done here.

Precomputation (``model.cc``'s order loop): transmittance; direct irradiance (the first
order's ground irradiance, not stored); single scattering (50-interval trapezoid,
``ComputeSingleScattering``); then for each order n = 2..N the scattering density J_n
(``ComputeScatteringDensity``: 16 × 32 incident directions, each the order-(n−1) radiance
plus, for directions toward the ground, the ground's Lambertian reflection of the
order-(n−2) ground irradiance with the atmosphere's albedo), the indirect ground irradiance
of order n−1 (``ComputeIndirectIrradiance``, 16 × 64 directions over the upper hemisphere)
and the order-n radiance (``ComputeMultipleScattering``, 50-interval trapezoid of J_n·T).

One deviation, for speed in numpy (the implementation evaluates every texel in a shader):
the reference sums J_n's 16 × 32 incident directions in a frame tied to each texel's view
direction. Here the incident grid is tied to the sun (the same 16 × 32 midpoint rule), which
makes the incident radiance depend only on (r, μs): it is looked up once per (r, μs), on the
half φ < π (the field is symmetric about the sun's plane), convolved with each scattering
group's phase function by one matrix product onto a grid of 129 × 33 view directions (θ, and
φ from the sun's plane), and interpolated bilinearly to each texel's view direction. The
grid's orientation does not matter (the 32-point midpoint rule in φ is exact for the smooth
azimuthal dependence); the interpolation is this deviation's only error, checked against the
reference's per-texel sum by ``tests/atmosphere/models/test_bruneton.py``. The ray
integrals are arranged so that what depends only on (r, μ, sample) (transmittance rows,
densities, the r and μ interpolation, a sparse matrix of λ-independent weights times a table
stored with λ last) is computed once per sample, not once per texel; the texels' lookups in
those per-sample rows and the sums over their samples are compiled loops (``bruneton_sums``)
over every wavelength at once (the same sums as a direct evaluation); the radii run on
a thread per core. Build times and the measured errors: ``benchmarks/README.md``, "Model tables:
build times and accuracy".

Generality (the implementation has one Rayleigh and one Mie constituent with fixed density
layers): every constituent's own density profile is evaluated; extinction sums over all
constituents; scatterers with a ``RayleighPhase`` form the Rayleigh group, the others the Mie
group, and each group's phase function is its constituents' own, evaluated at render time for
single scattering and inside J for the higher orders (the implementation hard-codes
3/(16π)(1 + ν²) and Cornette–Shanks). An atmosphere whose groups hold more than one distinct
phase function is not covered. An atmosphere without constituents (no air) is tabulated as one
exponential profile of zero coefficients: a black sky, transmittance 1, the sunlit ground.
"""

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

from skyref.atmosphere.density import ExponentialDensity
from skyref.atmosphere.models.base import NotCovered
from skyref.atmosphere.models.bruneton_sums import bilinear_sample_sums, linear_sample_sums
from skyref.atmosphere.models.common import Optics, profile_optics
from skyref.atmosphere.phase import IsotropicPhase, PhaseFunction, RayleighPhase

NAME = "bruneton-2017"

TRANSMITTANCE_INTERVALS = 500   # ComputeOpticalLengthToTopAtmosphereBoundary's SAMPLE_COUNT
SCATTERING_INTERVALS = 50       # ComputeSingleScattering's and ComputeMultipleScattering's
DENSITY_DIRECTIONS = 16         # ComputeScatteringDensity's: 16 θ × 32 φ incident directions
IRRADIANCE_DIRECTIONS = 32      # ComputeIndirectIrradiance's: 16 θ × 64 φ, upper hemisphere
VIEW_GRID = (129, 33)           # (θ, φ) nodes of the view directions J is convolved onto
_VALUES_PER_BLOCK = 1 << 22     # values per array in the chunked ray integrals (memory)


def quadrature() -> dict[str, Any]:
    """The precomputation's fixed sample counts and view grid (part of the tables' cache key)."""
    return {"transmittance": TRANSMITTANCE_INTERVALS, "scattering": SCATTERING_INTERVALS,
            "density": DENSITY_DIRECTIONS, "irradiance": IRRADIANCE_DIRECTIONS, "view_grid": list(VIEW_GRID)}


@dataclass(frozen=True)
class Sizes:
    """Table sizes: transmittance (μ, r), scattering (r, μ, μs, ν), irradiance (μs, r)."""

    transmittance: tuple[int, int] = (256, 64)
    scattering: tuple[int, int, int, int] = (32, 128, 32, 8)
    irradiance: tuple[int, int] = (64, 16)


@dataclass(frozen=True, eq=False)
class Parameters:
    """The atmosphere as the model sees it (``AtmosphereParameters``) at ``wavelengths`` (nm).

    Coefficients are per distinct density profile p at unit density (m⁻¹), (nλ, P):
    ``extinction`` of all constituents, ``rayleigh``/``mie`` the scattering of each group,
    whose phase functions are ``rayleigh_phase``/``mie_phase``. Radii in m, angle in rad.
    """

    bottom_radius: float
    top_radius: float
    ground_albedo: float
    mu_s_min: float
    sun_angular_radius: float
    wavelengths: np.ndarray
    profiles: tuple[Any, ...]
    extinction: np.ndarray
    rayleigh: np.ndarray
    mie: np.ndarray
    rayleigh_phase: PhaseFunction
    mie_phase: PhaseFunction
    sizes: Sizes

    @property
    def horizon(self) -> float:
        """H = √(R_t² − R_g²) (m): the distance to the top along the horizontal at the ground."""
        return float(np.sqrt(self.top_radius ** 2 - self.bottom_radius ** 2))

    def coefficient(self, coefficients: np.ndarray, r: np.ndarray) -> np.ndarray:
        """Σ_p β[λ, p]·ρ_p(r) (nλ, ...) at radius r (m) for per-profile ``coefficients`` (nλ, P).

        Parameters
        ----------
        coefficients : numpy.ndarray
            Per-profile coefficients (m⁻¹ at unit density), shape (nλ, P).
        r : array_like
            Radius from the planet's centre (m).

        Returns
        -------
        numpy.ndarray
            The coefficient (m⁻¹), shape (nλ, ...).
        """
        h = np.asarray(r, dtype=float) - self.bottom_radius
        return np.tensordot(coefficients, np.stack([profile(h) for profile in self.profiles]), axes=1)


def _group_phase(phases: list, default: PhaseFunction, group: str) -> PhaseFunction:
    distinct = [phase for i, phase in enumerate(phases) if phase not in phases[:i]]
    if len(distinct) > 1:
        raise NotCovered(NAME, f"the model has one {group} phase function; the atmosphere's {group} "
                               f"group has {len(distinct)} ({', '.join(str(p) for p in distinct)})")
    return distinct[0] if distinct else default


def parameters(atmosphere: Any, wavelengths: np.ndarray, sizes: Sizes, max_sun_zenith_angle: float,
               sun_angular_radius: float) -> Parameters:
    """``Parameters`` of ``atmosphere`` at ``wavelengths`` (nm); angles in rad.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    wavelengths : numpy.ndarray
        Wavelengths (nm), shape (nλ,).
    sizes : Sizes
        The table sizes.
    max_sun_zenith_angle : float
        The largest sun zenith angle tabulated (rad).
    sun_angular_radius : float
        Angular radius of the sun's disc (rad), 0 for a point sun.

    Returns
    -------
    bruneton_tables.Parameters
        The atmosphere as the model sees it.

    Raises
    ------
    NotCovered
        When a scattering group has more than one distinct phase function.
    """
    wavelengths = np.asarray(wavelengths, dtype=float)
    optics = profile_optics(atmosphere, wavelengths)
    if not optics.profiles:  # no air: the tables need one profile (module docstring)
        optics = Optics((ExponentialDensity(8000.0),), np.zeros((1, len(wavelengths))), (), np.array([]))
    groups = {"Rayleigh": [], "Mie": []}
    for p, beta, phase in optics.scatterers:
        groups["Rayleigh" if isinstance(phase, RayleighPhase) else "Mie"].append((p, beta, phase))
    coefficients = {}
    for group, members in groups.items():
        coefficients[group] = np.zeros_like(optics.extinction)
        for p, beta, _ in members:
            coefficients[group][p] += beta
    return Parameters(float(atmosphere.ground_radius), float(atmosphere.top_radius), float(atmosphere.ground_albedo),
                      float(np.cos(max_sun_zenith_angle)), float(sun_angular_radius), wavelengths, optics.profiles,
                      optics.extinction.T, coefficients["Rayleigh"].T, coefficients["Mie"].T,
                      _group_phase([m[2] for m in groups["Rayleigh"]], RayleighPhase(), "Rayleigh"),
                      _group_phase([m[2] for m in groups["Mie"]], IsotropicPhase(), "Mie"), sizes)


# --- geometry (r, μ) ----------------------------------------------------------------------------

def _safe_sqrt(a: np.ndarray) -> np.ndarray:
    return np.sqrt(np.maximum(a, 0.0))


def distance_to_top(p: Parameters, r: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """Distance (m) from radius r ≤ R_t along μ to the top.

    −rμ + √(r²(μ² − 1) + R_t²) (``DistanceToTopAtmosphereBoundary``).

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).
    r : array_like
        Radius from the planet's centre (m).
    mu : array_like
        Cosine of the ray's zenith angle.

    Returns
    -------
    numpy.ndarray
        Distance (m), ≥ 0.
    """
    return np.maximum(-r * mu + _safe_sqrt(r * r * (mu * mu - 1) + p.top_radius ** 2), 0.0)


def distance_to_bottom(p: Parameters, r: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """Distance (m) from radius r along μ to the ground, for a ray that hits it.

    −rμ − √(r²(μ² − 1) + R_g²) (``DistanceToBottomAtmosphereBoundary``).

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).
    r : array_like
        Radius from the planet's centre (m).
    mu : array_like
        Cosine of the ray's zenith angle.

    Returns
    -------
    numpy.ndarray
        Distance (m), ≥ 0.
    """
    return np.maximum(-r * mu - _safe_sqrt(r * r * (mu * mu - 1) + p.bottom_radius ** 2), 0.0)


def intersects_ground(p: Parameters, r: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """Whether the ray (r, μ) hits the ground: μ < 0 and r²(μ² − 1) + R_g² ≥ 0 (``RayIntersectsGround``).

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).
    r : array_like
        Radius from the planet's centre (m).
    mu : array_like
        Cosine of the ray's zenith angle.

    Returns
    -------
    numpy.ndarray of bool
        Whether the ray hits the ground.
    """
    return (mu < 0) & (r * r * (mu * mu - 1) + p.bottom_radius ** 2 >= 0)


def distance_to_boundary(p: Parameters, r: np.ndarray, mu: np.ndarray, ground: np.ndarray) -> np.ndarray:
    """Distance (m) to the ground if ``ground`` else to the top (``DistanceToNearestAtmosphereBoundary``).

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).
    r : array_like
        Radius from the planet's centre (m).
    mu : array_like
        Cosine of the ray's zenith angle.
    ground : array_like of bool
        Whether the ray hits the ground.

    Returns
    -------
    numpy.ndarray
        Distance (m), ≥ 0.
    """
    return np.where(ground, distance_to_bottom(p, r, mu), distance_to_top(p, r, mu))


def radius_along(p: Parameters, r: np.ndarray, mu: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Radius r_d = √(d² + 2rμd + r²) (m) after a distance d (m) along (r, μ), clamped to [R_g, R_t].

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).
    r : array_like
        Radius from the planet's centre (m).
    mu : array_like
        Cosine of the ray's zenith angle.
    d : array_like
        Distance along the ray (m).

    Returns
    -------
    numpy.ndarray
        r_d (m).
    """
    return np.clip(np.sqrt(d * d + 2 * r * mu * d + r * r), p.bottom_radius, p.top_radius)


def cosine_along(r: np.ndarray, cosine: np.ndarray, nu: np.ndarray, d: np.ndarray, r_d: np.ndarray) -> np.ndarray:
    """Cosine of a fixed direction's zenith angle seen from the point at distance d along a ray.

    (r·cosine + d·ν)/r_d, written so that d = 0 gives ``cosine`` exactly (μ_d with ν = 1, μs_d with the
    ray–sun ν).

    Parameters
    ----------
    r : array_like
        Radius of the ray's start (m).
    cosine : array_like
        Cosine of the direction's zenith angle at r.
    nu : array_like
        Cosine of the angle between the ray and the direction.
    d : array_like
        Distance along the ray (m).
    r_d : array_like
        Radius at distance d (m), ``radius_along``.

    Returns
    -------
    numpy.ndarray
        The cosine at the point, in [−1, 1] (the arguments broadcast).
    """
    return np.clip(cosine * (r / r_d) + nu * (d / r_d), -1.0, 1.0)


# --- interpolation ------------------------------------------------------------------------------

def _cell(position: np.ndarray, low: Any, high: Any) -> tuple[np.ndarray, np.ndarray]:
    """(i0, f) of linear interpolation at texel ``position`` clamped to [low, high] (i0 ≤ high − 1)."""
    position = np.clip(position, low, high)
    i0 = np.minimum(position.astype(np.intp), np.asarray(high) - 1)
    return i0, np.subtract(position, i0, dtype=position.dtype)


def _axis(x: Any, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(i0, f) at unit-range coordinate x on n texels placed at x = j/(n − 1), clamped to the ends.

    f in x's floating-point type.
    """
    return _cell(np.asarray(x) * (n - 1.0), 0, n - 1)


def _interpolate(table: np.ndarray, axes: list) -> np.ndarray:
    """Multilinear interpolation of ``table`` (C, *lead, *kept) over ``lead`` (``len(axes)`` axes).

    An axis is an integer index array (taken exactly) or a pair (i0, f) for
    table[i0] + f·(table[i0 + 1] − table[i0]). Index arrays broadcast; the result is (C, *broadcast shape,
    *kept), in the table's dtype (the precomputed tables are float32, as the implementation's textures).
    """
    lead = table.shape[1:1 + len(axes)]
    flat = table.reshape((table.shape[0], -1) + table.shape[1 + len(axes):])
    kept = (1,) * (table.ndim - 1 - len(axes))
    strides = np.cumprod((1,) + lead[:0:-1])[::-1]
    base, pairs = 0, []
    for axis, stride in zip(axes, strides):
        if isinstance(axis, tuple):
            base = base + axis[0] * int(stride)
            f = np.asarray(axis[1], dtype=table.dtype)
            pairs.append((int(stride), f.reshape(f.shape + kept)))
        else:
            base = base + np.asarray(axis) * int(stride)

    def corners(offset: int, level: int) -> np.ndarray:
        if level == len(pairs):
            return np.take(flat, base + offset, axis=1)
        stride, f = pairs[level]
        low, high = corners(offset, level + 1), corners(offset + stride, level + 1)
        high -= low
        high *= f
        high += low
        return high

    return corners(0, 0)


def smoothstep(low: Any, high: Any, x: np.ndarray) -> np.ndarray:
    """GLSL's smoothstep: 0 below ``low``, 1 above ``high``, 3t² − 2t³ between.

    Parameters
    ----------
    low, high : float or array_like
        The edges.
    x : numpy.ndarray
        Where to evaluate it.

    Returns
    -------
    numpy.ndarray
        In [0, 1], x's shape.
    """
    t = np.clip((x - low) / (high - low), 0.0, 1.0)
    return t * t * (3 - 2 * t)


# --- transmittance ------------------------------------------------------------------------------

def transmittance_coordinates(p: Parameters, r: np.ndarray, mu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(x_μ, x_r) ∈ [0, 1] of the transmittance table (``GetTransmittanceTextureUvFromRMu``).

    x_r = ρ/H, x_μ = (d − d_min)/(d_max − d_min), d the distance to the top, d_min = R_t − r, d_max = ρ + H
    (the horizon ray). x_r depends on r only (it has r's shape).

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).
    r : array_like
        Radius from the planet's centre (m).
    mu : array_like
        Cosine of the ray's zenith angle.

    Returns
    -------
    x_mu, x_r : numpy.ndarray
        The unit-range coordinates, dimensionless.
    """
    H = p.horizon
    rho = _safe_sqrt(r * r - p.bottom_radius ** 2)
    d_min, d_max = p.top_radius - r, rho + H
    return (distance_to_top(p, r, mu) - d_min) / (d_max - d_min), rho / H


def transmittance_texels(p: Parameters) -> tuple[np.ndarray, np.ndarray]:
    """(r (H, 1), μ (H, W)) of the transmittance table's texels (``GetRMuFromTransmittanceTextureUv``).

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).

    Returns
    -------
    r : numpy.ndarray
        Radii (m), shape (H, 1).
    mu : numpy.ndarray
        Cosines of the zenith angle, shape (H, W).
    """
    width, height = p.sizes.transmittance
    H = p.horizon
    rho = H * np.linspace(0.0, 1.0, height)[:, None]
    r = np.sqrt(rho * rho + p.bottom_radius ** 2)
    d_min, d_max = p.top_radius - r, rho + H
    d = d_min + np.linspace(0.0, 1.0, width) * (d_max - d_min)
    with np.errstate(invalid="ignore", divide="ignore"):
        mu = np.where(d == 0, 1.0, (H * H - rho * rho - d * d) / (2 * r * d))
    return r, np.clip(mu, -1.0, 1.0)


def transmittance_table(p: Parameters) -> np.ndarray:
    """T (nλ, H, W) to the top at the texels.

    exp(−Σ_p βex,p ∫ρ_p), each column a trapezoid of ``TRANSMITTANCE_INTERVALS`` intervals
    (``ComputeTransmittanceToTopAtmosphereBoundary``).

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).

    Returns
    -------
    numpy.ndarray
        T, dimensionless, float32, shape (nλ, H, W).
    """
    r, mu = transmittance_texels(p)
    n = TRANSMITTANCE_INTERVALS
    length = distance_to_top(p, r, mu)
    d = length[..., None] * (np.arange(n + 1) / n)
    weights = np.full(n + 1, 1.0 / n)
    weights[[0, -1]] *= 0.5
    r_i = np.sqrt(d * d + 2 * (r * mu)[..., None] * d + (r * r)[..., None])
    columns = np.stack([length * (profile(r_i - p.bottom_radius) @ weights) for profile in p.profiles])
    return np.exp(-np.tensordot(p.extinction, columns, axes=1)).astype(np.float32)


def transmittance_to_top(p: Parameters, table: np.ndarray, r: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """T(r, μ) (nλ, ...) to the top, from the table (``GetTransmittanceToTopAtmosphereBoundary``).

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).
    table : numpy.ndarray
        The transmittance table, shape (nλ, H, W).
    r : array_like
        Radius from the planet's centre (m).
    mu : array_like
        Cosine of the ray's zenith angle.

    Returns
    -------
    numpy.ndarray
        T, dimensionless, shape (nλ, ...).
    """
    width, height = p.sizes.transmittance
    x_mu, x_r = transmittance_coordinates(p, r, mu)
    return _interpolate(table, [_axis(x_r, height), _axis(x_mu, width)])


def transmittance_along(p: Parameters, table: np.ndarray, r: np.ndarray, mu: np.ndarray, d: np.ndarray,
                        ground: np.ndarray) -> np.ndarray:
    """T (nλ, ...) over the first d (m) of the ray (r, μ).

    A ratio of two lookups toward the boundary the ray does not hit, capped at 1 (``GetTransmittance``).

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).
    table : numpy.ndarray
        The transmittance table, shape (nλ, H, W).
    r : array_like
        Radius from the planet's centre (m).
    mu : array_like
        Cosine of the ray's zenith angle.
    d : array_like
        Distance along the ray (m).
    ground : array_like of bool
        Whether the ray hits the ground.

    Returns
    -------
    numpy.ndarray
        T in [0, 1], shape (nλ, ...).
    """
    r_d = radius_along(p, r, mu, d)
    mu_d = cosine_along(r, mu, 1.0, d, r_d)
    sign = np.where(ground, -1.0, 1.0)
    here, there = transmittance_to_top(p, table, r, sign * mu), transmittance_to_top(p, table, r_d, sign * mu_d)
    numerator, denominator = np.where(ground, there, here), np.where(ground, here, there)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(denominator > 0, np.minimum(numerator / denominator, 1.0), 0.0)


def horizon_cosine(p: Parameters, r: np.ndarray) -> np.ndarray:
    """Cos of the zenith angle of the horizon seen from radius r: −√(1 − (R_g/r)²).

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).
    r : array_like
        Radius from the planet's centre (m).

    Returns
    -------
    numpy.ndarray
        The cosine, ≤ 0.
    """
    return -_safe_sqrt(1 - (p.bottom_radius / r) ** 2)


def sun_visibility(p: Parameters, r: np.ndarray, mu_s: np.ndarray) -> np.ndarray:
    """Visible fraction of the sun's disc above the horizon.

    A smoothstep over ±α·R_g/r around the horizon's cos (``GetTransmittanceToSun``); a step for a point
    sun (α = 0).

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).
    r : array_like
        Radius from the planet's centre (m).
    mu_s : array_like
        Cosine of the sun's zenith angle.

    Returns
    -------
    numpy.ndarray
        Fraction in [0, 1].
    """
    sin_h, cos_h = p.bottom_radius / r, horizon_cosine(p, r)
    alpha = p.sun_angular_radius
    if alpha == 0:
        return (mu_s > cos_h).astype(float)
    return smoothstep(-sin_h * alpha, sin_h * alpha, mu_s - cos_h)


def transmittance_to_sun(p: Parameters, table: np.ndarray, r: np.ndarray, mu_s: np.ndarray) -> np.ndarray:
    """T (nλ, ...) from radius r to the sun at cos zenith μs (``GetTransmittanceToSun``).

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).
    table : numpy.ndarray
        The transmittance table, shape (nλ, H, W).
    r : array_like
        Radius from the planet's centre (m).
    mu_s : array_like
        Cosine of the sun's zenith angle.

    Returns
    -------
    numpy.ndarray
        T in [0, 1] times the sun's visible fraction, shape (nλ, ...).
    """
    return transmittance_to_top(p, table, r, mu_s) * sun_visibility(p, r, mu_s)


# --- scattering table ---------------------------------------------------------------------------

def _sun_coordinate_bound(p: Parameters) -> float:
    """A = (D − d_min)/(d_max − d_min), D the ground's distance to the top along μs_min."""
    d_min = p.top_radius - p.bottom_radius
    return float((distance_to_top(p, p.bottom_radius, p.mu_s_min) - d_min) / (p.horizon - d_min))


def scattering_coordinates(p: Parameters, r, mu, mu_s, nu, ground) -> list:
    """The lookup axes of a scattering table viewed as (r, μ, ν, μs) (``GetScatteringTextureUvwzFromRMuMuSNu``).

    x_r = ρ/H; x_μ = (d − d_min)/(d_max − d_min) with d = −rμ ∓ √Δ, Δ = r²μ² − r² + R_g² (+ H² above), to the
    ground (d_min = r − R_g, d_max = ρ; lower half, texel 0 at the horizon) or to the top (d_min = R_t − r,
    d_max = ρ + H; upper half); x_μs = max(1 − a/A, 0)/(1 + a), a the ground's distance to the top along μs,
    relative; x_ν = (ν + 1)/2. Each axis depends only on its own arguments (r; r, μ, ground; ν; μs) and keeps
    their shape.

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, table sizes).
    r : array_like
        Radius (m).
    mu : array_like
        Cosine of the view ray's zenith angle.
    mu_s : array_like
        Cosine of the sun's zenith angle.
    nu : array_like
        Cosine of the angle between the view ray and the sun.
    ground : array_like of bool
        Whether the ray hits the ground.

    Returns
    -------
    list
        Four (i0, f) pairs, the r, μ, ν and μs axes, for ``_interpolate``.
    """
    n_r, n_mu, n_mu_s, n_nu = p.sizes.scattering
    H, R = p.horizon, p.bottom_radius
    rho = _safe_sqrt(r * r - R * R)
    r_mu = r * mu
    discriminant = r_mu * r_mu - r * r + R * R
    with np.errstate(invalid="ignore", divide="ignore"):
        x_ground = np.where(rho > r - R, (-r_mu - _safe_sqrt(discriminant) - (r - R)) / (rho - (r - R)), 0.0)
    x_sky = (-r_mu + _safe_sqrt(discriminant + H * H) - (p.top_radius - r)) / (rho + H - (p.top_radius - r))
    half = n_mu // 2
    low = np.where(ground, 0, half)
    mu_position = np.where(ground, (half - 1) * (1 - np.clip(x_ground, 0, 1)),
                           half + (half - 1) * np.clip(x_sky, 0, 1))
    d_min = p.top_radius - R
    a = (distance_to_top(p, R, mu_s) - d_min) / (H - d_min)
    x_mu_s = np.maximum(1 - a / _sun_coordinate_bound(p), 0.0) / (1 + a)
    return [_axis(rho / H, n_r), _cell(mu_position, low, low + half - 1), _axis((nu + 1) / 2, n_nu),
            _axis(x_mu_s, n_mu_s)]


def scattering_radii(p: Parameters) -> np.ndarray:
    """r (R,) of the scattering texels (m): ρ = H·l/(R − 1).

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).

    Returns
    -------
    numpy.ndarray
        Radii (m), shape (R,).
    """
    rho = p.horizon * np.linspace(0.0, 1.0, p.sizes.scattering[0])
    return np.sqrt(rho * rho + p.bottom_radius ** 2)


def scattering_view_cosines(p: Parameters, r: float) -> tuple[np.ndarray, np.ndarray]:
    """(μ (MU,), ground (MU,)) of the texels at radius r.

    The lower half hits the ground (from the horizon, texel 0, down to the nadir), the upper half does not
    (zenith up to the horizon).

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).
    r : float
        Radius of the texels (m).

    Returns
    -------
    mu : numpy.ndarray
        Cosines of the view zenith angle, shape (MU,).
    ground : numpy.ndarray of bool
        Whether each ray hits the ground, shape (MU,).
    """
    half = p.sizes.scattering[1] // 2
    R, H = p.bottom_radius, p.horizon
    rho = np.sqrt(max(r * r - R * R, 0.0))
    x = np.linspace(0.0, 1.0, half)
    d_ground = (r - R) + (rho - (r - R)) * x[::-1]
    d_sky = (p.top_radius - r) + (rho + H - (p.top_radius - r)) * x
    with np.errstate(invalid="ignore", divide="ignore"):
        mu_ground = np.where(d_ground == 0, -1.0, -(rho * rho + d_ground * d_ground) / (2 * r * d_ground))
        mu_sky = np.where(d_sky == 0, 1.0, (H * H - rho * rho - d_sky * d_sky) / (2 * r * d_sky))
    return np.clip(np.concatenate([mu_ground, mu_sky]), -1.0, 1.0), np.arange(2 * half) < half


def scattering_sun_cosines(p: Parameters) -> np.ndarray:
    """μs (MU_S,) of the texels: the inverse of x = max(1 − a/A, 0)/(1 + a).

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).

    Returns
    -------
    numpy.ndarray
        Cosines of the sun's zenith angle, shape (MU_S,).
    """
    x = np.linspace(0.0, 1.0, p.sizes.scattering[2])
    A = _sun_coordinate_bound(p)
    a = (A - x * A) / (1 + x * A)
    d_min = p.top_radius - p.bottom_radius
    d = d_min + np.minimum(a, A) * (p.horizon - d_min)
    with np.errstate(invalid="ignore", divide="ignore"):
        mu_s = np.where(d == 0, 1.0, (p.horizon ** 2 - d * d) / (2 * p.bottom_radius * d))
    return np.clip(mu_s, -1.0, 1.0)


def scattering_nus(p: Parameters, mu: Any, mu_s: np.ndarray) -> np.ndarray:
    """ν (..., NU, MU_S) of the texels for μ (...) and μs (MU_S,).

    The nodes −1 + 2t/(NU − 1) clamped to the range μμs ± √((1 − μ²)(1 − μs²)) the directions allow.

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).
    mu : array_like
        Cosines of the view zenith angle, shape (...).
    mu_s : numpy.ndarray
        Cosines of the sun's zenith angle, shape (MU_S,).

    Returns
    -------
    numpy.ndarray
        ν, shape (..., NU, MU_S).
    """
    nu = np.linspace(-1.0, 1.0, p.sizes.scattering[3])[:, None]
    mu = np.asarray(mu)[..., None, None]
    spread = np.sqrt((1 - mu * mu) * (1 - mu_s * mu_s))
    return np.clip(nu, mu * mu_s - spread, mu * mu_s + spread)


def scattering_at(p: Parameters, table: np.ndarray, axes: list) -> np.ndarray:
    """A scattering table (nλ, R, MU, NU·MU_S) at the ``scattering_coordinates`` ``axes``: (nλ, ...).

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).
    table : numpy.ndarray
        A scattering table, shape (nλ, R, MU, NU·MU_S).
    axes : list
        The four (i0, f) axes of ``scattering_coordinates``.

    Returns
    -------
    numpy.ndarray
        The interpolated values, shape (nλ, ...).
    """
    n_r, n_mu, n_mu_s, n_nu = p.sizes.scattering
    return _interpolate(table.reshape(-1, n_r, n_mu, n_nu, n_mu_s), axes)


def scattering_lookup(p: Parameters, table: np.ndarray, r, mu, mu_s, nu, ground) -> np.ndarray:
    """A scattering table (nλ, R, MU, NU·MU_S) at (r, μ, μs, ν, ground) (``GetScattering``): (nλ, ...).

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).
    table : numpy.ndarray
        A scattering table, shape (nλ, R, MU, NU·MU_S).
    r, mu, mu_s, nu : array_like
        Radius (m) and the cosines μ, μs and ν.
    ground : array_like of bool
        Whether the ray hits the ground.

    Returns
    -------
    numpy.ndarray
        The interpolated values, shape (nλ, ...).
    """
    return scattering_at(p, table, scattering_coordinates(p, r, mu, mu_s, nu, ground))


@dataclass(frozen=True)
class OrderRadiance:
    """The radiance of one scattering order, Σ_k table_k(r, μ, μs, ν)·Φ_k(ν) over ``parts`` (table, phase or None).

    Single scattering's two groups with their phases, or one order ≥ 2.
    """

    parts: tuple[tuple[np.ndarray, Any], ...]

    def __call__(self, p: Parameters, r, mu, mu_s, nu, ground) -> np.ndarray:
        """The order's radiance, Σ_k table_k(r, μ, μs, ν)·Φ_k(ν).

        Parameters
        ----------
        p : Parameters
            The model's parameters.
        r, mu, mu_s, nu : array_like
            Radius (m) and the cosines μ, μs and ν (``scattering_coordinates``).
        ground : array_like of bool
            Whether the ray hits the ground.

        Returns
        -------
        numpy.ndarray
            sr⁻¹ per unit solar irradiance, shape (nλ, ...).
        """
        total = 0.0
        for table, phase in self.parts:
            value = scattering_lookup(p, table, r, mu, mu_s, nu, ground)
            total = total + (value if phase is None else value * np.asarray(phase(nu)))
        return total


# --- ray integrals (single and multiple scattering) ---------------------------------------------

@dataclass(frozen=True)
class _TexelRays:
    """The scattering texels' rays at radius r with view cosines μ (K,), ``ground`` (K,), sampled by the trapezoid rule.

    Distances d and weights w (m), radii r_d and cosines μ_d (K, I), and T(r, μ, d) (nλ, K, I).
    """

    r: float
    mu: np.ndarray
    ground: np.ndarray
    d: np.ndarray
    w: np.ndarray
    r_d: np.ndarray
    mu_d: np.ndarray
    transmittance: np.ndarray

    def sun_cosines(self, mu_s: np.ndarray, nu: np.ndarray) -> np.ndarray:
        """μs_d (K, M, I) at the samples for the texels' μs (1, M, 1) and ν (K, M, 1) (``cosine_along``).

        In their dtype (float32 in the ray integrals: texture coordinates need no more).

        Parameters
        ----------
        mu_s : numpy.ndarray
            The texels' sun cosines, shape (1, M, 1).
        nu : numpy.ndarray
            The texels' view–sun cosines, shape (K, M, 1).

        Returns
        -------
        numpy.ndarray
            The sun cosines at the samples, in [−1, 1], shape (K, M, I).
        """
        ratio, advance = (self.r / self.r_d).astype(mu_s.dtype), (self.d / self.r_d).astype(mu_s.dtype)
        return np.clip(mu_s * ratio[:, None, :] + nu * advance[:, None, :], -1.0, 1.0)

    def sample_axes(self) -> tuple[np.ndarray, np.ndarray]:
        """Exact (ray, sample) axes (K, 1, 1), (1, 1, I) into per-sample rows, for ``_interpolate``."""
        return np.arange(self.d.shape[0])[:, None, None], np.arange(self.d.shape[1])[None, None, :]


def _rays(p: Parameters, t_table: np.ndarray, r: float, mu: np.ndarray, ground: np.ndarray) -> _TexelRays:
    """``_TexelRays`` of ``SCATTERING_INTERVALS`` trapezoid intervals from r along each μ to its boundary."""
    n = SCATTERING_INTERVALS
    dx = distance_to_boundary(p, r, mu, ground) / n
    d = dx[:, None] * np.arange(n + 1)
    w = dx[:, None] * np.where((np.arange(n + 1) == 0) | (np.arange(n + 1) == n), 0.5, 1.0)
    r_d = radius_along(p, r, mu[:, None], d)
    mu_d = cosine_along(r, mu[:, None], 1.0, d, r_d)
    return _TexelRays(r, mu, ground, d, w, r_d, mu_d,
                      transmittance_along(p, t_table, r, mu[:, None], d, ground[:, None]))


def _rows(axis: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """A lookup axis of shape (K, 1, I), which depends on the sample and not the texel, as (K, I)."""
    return axis[0][:, 0, :], np.asarray(axis[1])[:, 0, :]


def _wavelengths_last(table: np.ndarray) -> np.ndarray:
    """A table (nλ, *axes) as (*axes, nλ), contiguous: each texel's values over λ side by side."""
    return np.ascontiguousarray(np.moveaxis(table, 0, -1))


def _linear(axis: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """(columns (..., 2) int32, weights (..., 2) float32) of linear interpolation at the (i0, f) ``axis``."""
    i0, f = np.broadcast_arrays(np.asarray(axis[0], dtype=np.int32), np.asarray(axis[1], dtype=np.float32))
    return np.stack([i0, i0 + 1], -1), np.stack([1 - f, f], -1)


def _bilinear(outer: tuple[np.ndarray, np.ndarray], stride: int,
              inner: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """(columns (..., 4) int32, weights (..., 4) float32) of bilinear interpolation in a flattened table.

    The table has ``stride`` entries per ``outer`` texel; the interpolation is at the (i0, f) axes ``outer``
    and ``inner``.
    """
    (i, f), (j, g) = _linear(outer), _linear(inner)
    return ((i[..., :, None] * stride + j[..., None, :]).reshape(np.broadcast_shapes(i.shape, j.shape)[:-1] + (4,)),
            (f[..., :, None] * g[..., None, :]).reshape(np.broadcast_shapes(f.shape, g.shape)[:-1] + (4,)))


def _weighted_rows(values: np.ndarray, columns: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Σ_j weights[n, j]·values[columns[n, j]] (N, ...) for values (V, ...), columns and weights (N, J).

    A sparse matrix (its weights do not depend on λ) times the values, so that every wavelength's values are
    gathered at once, in scipy's compiled loop (which releases the GIL).
    """
    from scipy.sparse import csr_matrix

    n, j = columns.shape
    matrix = csr_matrix((weights.ravel().astype(np.float32), columns.ravel().astype(np.int32),
                         np.arange(0, n * j + 1, j, dtype=np.int32)), shape=(n, len(values)))
    return (matrix @ values.reshape(len(values), -1)).reshape((n,) + values.shape[1:])


def _texel_integrals(p: Parameters, t_table: np.ndarray, integrand, groups: int) -> np.ndarray:
    """Tables (G, nλ, R, MU, NU·MU_S) of each scattering texel's integral over its ray.

    ``integrand(rays, mu_s (1, M, 1), nu (K, M, 1))`` returns the sums (K, M, G·nλ) for a block of
    view cosines at one radius, M = NU·MU_S texels (ν, μs) each in the table's ν-major order
    (``bruneton_sums``). The radii run on a thread per core (numpy, scipy and the compiled sums
    release the GIL).
    """
    n_r, n_mu, n_mu_s, n_nu = p.sizes.scattering
    n_lambda = len(p.wavelengths)
    mu_s = np.tile(scattering_sun_cosines(p), n_nu)[None, :, None].astype(np.float32)
    out = np.zeros((groups, n_lambda, n_r, n_mu, n_nu * n_mu_s), dtype=np.float32)
    step = max(1, _VALUES_PER_BLOCK // (n_nu * n_mu_s * (SCATTERING_INTERVALS + 1) * n_lambda))

    def radius(l: int, r: float) -> None:
        mu, ground = scattering_view_cosines(p, r)
        for k in range(0, n_mu, step):
            rays = _rays(p, t_table, r, mu[k:k + step], ground[k:k + step])
            nu = scattering_nus(p, rays.mu, scattering_sun_cosines(p)).reshape(len(rays.mu), -1, 1).astype(np.float32)
            sums = integrand(rays, mu_s, nu).reshape(len(rays.mu), -1, groups, n_lambda)
            out[:, :, l, k:k + step] = np.moveaxis(sums, (2, 3), (0, 1))

    with ThreadPoolExecutor(max_workers=os.cpu_count()) as pool:
        list(pool.map(radius, range(n_r), scattering_radii(p)))
    return out


def single_scattering_tables(p: Parameters, t_table: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(Rayleigh, Mie) single scattering without phase function (nλ, R, MU, NU·MU_S), per unit solar irradiance.

    ∫ T(p, q)·T_sun(q)·βsc,group(q) dt over the ray to its boundary, trapezoid of ``SCATTERING_INTERVALS``
    intervals (``ComputeSingleScattering``). The transmittance table's row at each sample's r_d is
    interpolated once per sample, then along μs_d per texel.

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).
    t_table : numpy.ndarray
        The transmittance table, shape (nλ, H, W).

    Returns
    -------
    rayleigh, mie : numpy.ndarray
        sr⁻¹ per unit solar irradiance before the phase function, float32, shape (nλ, R, MU, NU·MU_S).
    """
    width, height = p.sizes.transmittance
    table = _wavelengths_last(t_table)                                                    # (H, W, nλ)
    scatterers = [k for k in range(len(p.profiles)) if np.any(p.rayleigh[:, k]) or np.any(p.mie[:, k])]
    groups = np.stack([p.rayleigh[:, scatterers], p.mie[:, scatterers]]).astype(np.float32)   # (2, nλ, P')
    if not scatterers:                                                                    # no air: no light
        empty = np.zeros((len(p.wavelengths),) + p.sizes.scattering[:2] + (np.prod(p.sizes.scattering[2:]),),
                         dtype=np.float32)
        return empty, empty.copy()

    def integrand(rays: _TexelRays, mu_s: np.ndarray, nu: np.ndarray) -> np.ndarray:
        r_d = rays.r_d[:, None, :]
        mu_s_d = rays.sun_cosines(mu_s, nu)
        x_mu, x_r = transmittance_coordinates(p, r_d, mu_s_d)
        columns, weights = _linear(_rows(_axis(x_r, height)))
        rows = _weighted_rows(table, columns.reshape(-1, 2), weights.reshape(-1, 2))      # (K·I, W, nλ)
        rows *= np.moveaxis(rays.w * rays.transmittance, 0, -1).reshape(-1, 1, rows.shape[-1]).astype(np.float32)
        b, f_b = _axis(x_mu.astype(np.float32), width)
        densities = np.stack([p.profiles[k](rays.r_d - p.bottom_radius) for k in scatterers], -1)   # (K, I, P')
        sums = linear_sample_sums(rows.reshape(rays.d.shape + rows.shape[1:]), b.astype(np.int32), f_b,
                                  sun_visibility(p, r_d, mu_s_d).astype(np.float32), densities.astype(np.float32))
        return np.einsum("glp,kpml->kmgl", groups, sums)                               # (K, M, 2, nλ)

    rayleigh, mie = _texel_integrals(p, t_table, integrand, 2)
    return rayleigh, mie


def multiple_scattering_table(p: Parameters, t_table: np.ndarray, density: np.ndarray) -> np.ndarray:
    """The order-n radiance (nλ, R, MU, NU·MU_S).

    ∫ J_n(q)·T(p, q) dt over the ray to its boundary, trapezoid of ``SCATTERING_INTERVALS`` intervals
    (``ComputeMultipleScattering``). J_n's table is interpolated in (r, μ) once per sample, then in (ν, μs)
    per texel.

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).
    t_table : numpy.ndarray
        The transmittance table, shape (nλ, H, W).
    density : numpy.ndarray
        J_n (m⁻¹ sr⁻¹ per unit solar irradiance), shape (nλ, R, MU, NU·MU_S).

    Returns
    -------
    numpy.ndarray
        L_n, sr⁻¹ per unit solar irradiance, float32, shape (nλ, R, MU, NU·MU_S).
    """
    n_r, n_mu, n_mu_s, n_nu = p.sizes.scattering
    table = _wavelengths_last(density).reshape(n_r * n_mu, n_nu * n_mu_s, -1)              # (R·MU, NU·MU_S, nλ)

    def integrand(rays: _TexelRays, mu_s: np.ndarray, nu: np.ndarray) -> np.ndarray:
        mu_s_d = rays.sun_cosines(mu_s, nu)
        r_axis, mu_axis, nu_axis, mu_s_axis = scattering_coordinates(
            p, rays.r_d[:, None, :], rays.mu_d[:, None, :], mu_s_d, nu, rays.ground[:, None, None])
        columns, weights = _bilinear(_rows(r_axis), n_mu, _rows(mu_axis))
        rows = _weighted_rows(table, columns.reshape(-1, 4), weights.reshape(-1, 4))       # (K·I, NU·MU_S, nλ)
        rows *= np.moveaxis(rays.w * rays.transmittance, 0, -1).reshape(-1, 1, rows.shape[-1]).astype(np.float32)
        (a, f_a), (b, f_b) = nu_axis, mu_s_axis
        return bilinear_sample_sums(rows.reshape(rays.d.shape + rows.shape[1:]), a[..., 0].astype(np.int32),
                                    np.asarray(f_a[..., 0], dtype=np.float32), b.astype(np.int32),
                                    np.asarray(f_b, dtype=np.float32), n_mu_s)

    return _texel_integrals(p, t_table, integrand, 1)[0]


# --- scattering density -------------------------------------------------------------------------

def _midpoint_directions(n: int, hemisphere: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(θ (A,), φ (B,), dω (A,) sr) of the implementation's midpoint rule with steps π/n.

    θ over [0, π] (or [0, π/2]), φ over [0, 2π].
    """
    step = np.pi / n
    theta = (np.arange(n // 2 if hemisphere else n) + 0.5) * step
    phi = (np.arange(2 * n) + 0.5) * step
    return theta, phi, step * step * np.sin(theta)


def _sun_frame_cosines(theta: np.ndarray, phi: np.ndarray, mu_s: Any) -> np.ndarray:
    """ν = ω·ω_s (..., A, B) for the directions ω (θ (A,), φ (B,)) in the sun's frame.

    The sun is ω_s = (√(1 − μs²), 0, μs) there, μs (...).
    """
    mu_s = np.asarray(mu_s)[..., None, None]
    return np.sqrt(1 - mu_s * mu_s) * np.sin(theta)[:, None] * np.cos(phi) + mu_s * np.cos(theta)[:, None]


def _incident_radiance(p: Parameters, t_table: np.ndarray, previous: OrderRadiance, ground_irradiance: np.ndarray,
                       theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """L_{n−1} (nλ, R, MU_S, A, B) arriving at the texels' (r, μs) from the incident directions.

    The previous order's radiance plus, toward the ground, the ground's reflection of the irradiance E_{n−2},
    T·α/π·E (``ComputeScatteringDensity``).
    """
    r = scattering_radii(p)[:, None, None, None]
    mu_s = scattering_sun_cosines(p)[:, None, None]
    mu = np.cos(theta)[:, None]
    nu = _sun_frame_cosines(theta, phi, mu_s[:, 0, 0])
    ground = intersects_ground(p, r, mu)
    radiance = previous(p, r, mu, mu_s, nu, ground)
    d = np.where(ground, distance_to_bottom(p, r, mu), 0.0)
    mu_s_ground = cosine_along(r, mu_s, nu, d, radius_along(p, r, mu, d))
    reflected = (transmittance_along(p, t_table, r, mu, d, ground) * (p.ground_albedo / np.pi)
                 * irradiance_lookup(p, ground_irradiance, p.bottom_radius, mu_s_ground))
    return radiance + np.where(ground, reflected, 0.0)


def _phase_matrix(phase: PhaseFunction, theta: np.ndarray, phi: np.ndarray, solid_angle: np.ndarray) -> np.ndarray:
    """Φ(ω_v·ω_i)·dω_i (V, A·B) from the half grid's incident directions to the ``VIEW_GRID`` nodes.

    The half grid φ < π: each direction stands for itself and its mirror image 2π − φ, which sees the same
    radiance; the view nodes have θ_v and φ_v in [0, π], φ_v from the sun's plane.
    """
    theta_v = np.linspace(0.0, np.pi, VIEW_GRID[0])[:, None, None, None]
    phi_v = np.linspace(0.0, np.pi, VIEW_GRID[1])[:, None, None]
    value = 0.0
    for mirror in (phi, -phi):
        cosine = (np.sin(theta_v) * np.sin(theta)[:, None] * np.cos(phi_v - mirror)
                  + np.cos(theta_v) * np.cos(theta)[:, None])
        value = value + np.asarray(phase(np.clip(cosine, -1.0, 1.0)))
    return (value * solid_angle[:, None]).reshape(VIEW_GRID[0] * VIEW_GRID[1], -1)


def _convolution(phase: PhaseFunction, theta: np.ndarray, phi: np.ndarray,
                 solid_angle: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """Factors (F (A·B, k), G (k, V) or None) of Σ_i Φ(ω_v·ω_i) L(ω_i) dω_i at the ``VIEW_GRID`` nodes.

    L @ F (@ G) for the incident radiance L (N, A·B) on the half grid (``_phase_matrix``). A Rayleigh phase is
    a quadratic a + b·c² in the cosine, so the sum is a + b·ω_vᵀ S ω_v with the radiance's moments S = Σ_i ω_i
    ω_iᵀ L_i dω_i (the mirror images cancel the xy and yz ones): the same sums through 5 moments instead of V
    columns. Float32.
    """
    if not isinstance(phase, RayleighPhase):
        return _phase_matrix(phase, theta, phi, solid_angle).T.astype(np.float32), None
    a, b = (float(np.asarray(phase(np.array(c)))) for c in (0.0, 1.0))
    b -= a
    sin_theta = np.sin(theta)[:, None]
    x, y, z = sin_theta * np.cos(phi), sin_theta * np.sin(phi), np.cos(theta)[:, None] + 0 * phi
    weight = 2 * solid_angle[:, None]                                                   # itself and its mirror
    moments = np.stack([weight + 0 * phi, weight * x * x, weight * y * y, weight * z * z, 2 * weight * x * z], -1)
    theta_v = np.linspace(0.0, np.pi, VIEW_GRID[0])[:, None]
    phi_v = np.linspace(0.0, np.pi, VIEW_GRID[1])
    vx, vy, vz = np.sin(theta_v) * np.cos(phi_v), np.sin(theta_v) * np.sin(phi_v), np.cos(theta_v) + 0 * phi_v
    view = np.stack([a + 0 * vx, b * vx * vx, b * vy * vy, b * vz * vz, b * vx * vz]).reshape(5, -1)
    return moments.reshape(-1, 5).astype(np.float32), view.astype(np.float32)


def scattering_density_table(p: Parameters, t_table: np.ndarray, previous: OrderRadiance,
                             ground_irradiance: np.ndarray) -> np.ndarray:
    """J_n (nλ, R, MU, NU·MU_S) (m⁻¹ sr⁻¹ per unit solar irradiance).

    ∫ Σ_group βsc,group(r) Φ_group(ω·ω_i) L_{n−1}(ω_i) dω_i on the 16 × 32 midpoint grid tied to the sun
    (module docstring; the radiance is looked up on its half φ < π), convolved onto the view grid by matrix
    products (``_convolution``) and interpolated to the texels, one radius at a time.

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).
    t_table : numpy.ndarray
        The transmittance table, shape (nλ, H, W).
    previous : OrderRadiance
        The order-(n−1) radiance.
    ground_irradiance : numpy.ndarray
        E_{n−2} on the ground, shape (nλ, H, W).

    Returns
    -------
    numpy.ndarray
        J_n (m⁻¹ sr⁻¹ per unit solar irradiance), float32, shape (nλ, R, MU, NU·MU_S).
    """
    n_r, n_mu, n_mu_s, n_nu = p.sizes.scattering
    theta, phi, solid_angle = _midpoint_directions(DENSITY_DIRECTIONS, hemisphere=False)
    phi = phi[:len(phi) // 2]
    incident = _incident_radiance(p, t_table, previous, ground_irradiance, theta, phi)
    n_lambda = incident.shape[0]
    incident = np.moveaxis(incident, 1, 0).astype(np.float32)                          # (R, nλ, MU_S, A, B)
    radii = scattering_radii(p)
    groups = [(p.coefficient(coefficient, radii).astype(np.float32), _convolution(phase, theta, phi, solid_angle))
              for coefficient, phase in ((p.rayleigh, p.rayleigh_phase), (p.mie, p.mie_phase))]
    mu_s = scattering_sun_cosines(p)
    out = np.empty((n_lambda, n_r, n_mu, n_nu * n_mu_s), dtype=np.float32)
    for l, r in enumerate(radii):                  # one radius at a time: its view grid stays small
        rows = incident[l].reshape(n_lambda * n_mu_s, -1)
        grid = sum((rows @ f if g is None else (rows @ f) @ g).reshape(n_lambda, n_mu_s, -1)
                   * scattering[:, l, None, None] for scattering, (f, g) in groups)
        mu = scattering_view_cosines(p, r)[0][:, None, None]
        spread = np.sqrt((1 - mu * mu) * (1 - mu_s * mu_s))
        with np.errstate(invalid="ignore", divide="ignore"):
            cos_phi = np.where(spread > 0, (scattering_nus(p, mu[:, 0, 0], mu_s) - mu * mu_s) / spread, 1.0)
        axes = [np.arange(n_mu_s), _axis(np.arccos(mu) / np.pi, VIEW_GRID[0]),
                _axis(np.arccos(np.clip(cos_phi, -1.0, 1.0)) / np.pi, VIEW_GRID[1])]
        out[:, l] = _interpolate(grid.reshape(n_lambda, n_mu_s, *VIEW_GRID), axes).reshape(n_lambda, n_mu, -1)
    return out


# --- ground irradiance --------------------------------------------------------------------------

def irradiance_texels(p: Parameters) -> tuple[np.ndarray, np.ndarray]:
    """(r (H, 1), μs (1, W)) of the irradiance texels, both linear (``GetRMuSFromIrradianceTextureUv``).

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).

    Returns
    -------
    r : numpy.ndarray
        Radii (m), shape (H, 1).
    mu_s : numpy.ndarray
        Cosines of the sun's zenith angle, shape (1, W).
    """
    width, height = p.sizes.irradiance
    r = p.bottom_radius + np.linspace(0.0, 1.0, height)[:, None] * (p.top_radius - p.bottom_radius)
    return r, np.linspace(-1.0, 1.0, width)[None, :]


def irradiance_lookup(p: Parameters, table: np.ndarray, r: Any, mu_s: Any) -> np.ndarray:
    """An irradiance table (nλ, H, W) at (r, μs) (``GetIrradiance``): (nλ, ...).

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).
    table : numpy.ndarray
        An irradiance table, shape (nλ, H, W).
    r : array_like
        Radius from the planet's centre (m).
    mu_s : array_like
        Cosine of the sun's zenith angle.

    Returns
    -------
    numpy.ndarray
        Irradiance per unit solar irradiance, shape (nλ, ...).
    """
    width, height = p.sizes.irradiance
    x_r = (np.asarray(r, dtype=float) - p.bottom_radius) / (p.top_radius - p.bottom_radius)
    return _interpolate(table, [_axis(x_r, height), _axis((np.asarray(mu_s) + 1) / 2, width)])


def average_cosine(mu_s: np.ndarray, alpha: float) -> np.ndarray:
    """The mean of μs over the visible part of a sun disc of angular radius α (rad), ``ComputeDirectIrradiance``'s.

    Parameters
    ----------
    mu_s : numpy.ndarray
        Cosine of the zenith angle of the sun's centre.
    alpha : float
        Angular radius of the sun's disc (rad), 0 for a point sun.

    Returns
    -------
    numpy.ndarray
        ⟨μs⟩, ≥ 0, mu_s's shape.
    """
    if alpha == 0:
        return np.maximum(mu_s, 0.0)
    return np.where(mu_s < -alpha, 0.0, np.where(mu_s > alpha, mu_s, (mu_s + alpha) ** 2 / (4 * alpha)))


def direct_irradiance_table(p: Parameters, t_table: np.ndarray) -> np.ndarray:
    """E_0 (nλ, H, W) on a horizontal surface per unit solar irradiance: T(r, μs)·⟨μs⟩ (``ComputeDirectIrradiance``).

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).
    t_table : numpy.ndarray
        The transmittance table, shape (nλ, H, W).

    Returns
    -------
    numpy.ndarray
        E_0, dimensionless, float32, shape (nλ, H, W).
    """
    r, mu_s = irradiance_texels(p)
    irradiance = transmittance_to_top(p, t_table, r, mu_s) * average_cosine(mu_s, p.sun_angular_radius)
    return irradiance.astype(np.float32)


def indirect_irradiance_table(p: Parameters, radiance: OrderRadiance) -> np.ndarray:
    """E_n (nλ, H, W) on a horizontal surface from the order-n sky radiance.

    ∫ L_n cos θ dω over the upper hemisphere, 16 × 64 midpoint directions (``ComputeIndirectIrradiance``); the
    directions at φ and 2π − φ see the same ν, so half of them are summed twice.

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).
    radiance : OrderRadiance
        The order-n sky radiance.

    Returns
    -------
    numpy.ndarray
        E_n, dimensionless, float32, shape (nλ, H, W).
    """
    theta, phi, solid_angle = _midpoint_directions(IRRADIANCE_DIRECTIONS, hemisphere=True)
    phi = phi[:len(phi) // 2]
    r, mu_s = irradiance_texels(p)
    r, mu_s = r[..., None, None], mu_s[..., None, None]
    nu = _sun_frame_cosines(theta, phi, mu_s[..., 0, 0])
    values = radiance(p, r, np.cos(theta)[:, None], mu_s, nu, np.zeros((1, 1, 1, 1), dtype=bool))
    return (2 * np.einsum("lhwab,a->lhw", values, np.cos(theta) * solid_angle)).astype(np.float32)


# --- all tables ---------------------------------------------------------------------------------

def texel_rayleigh_phase(p: Parameters) -> np.ndarray:
    """Φ_Rayleigh(ν) (R, MU, NU·MU_S) at the scattering texels' ν: what the orders ≥ 2 are divided by.

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).

    Returns
    -------
    numpy.ndarray
        Φ_Rayleigh (sr⁻¹), shape (R, MU, NU·MU_S).
    """
    mu = np.stack([scattering_view_cosines(p, r)[0] for r in scattering_radii(p)])
    nu = scattering_nus(p, mu, scattering_sun_cosines(p))
    return np.asarray(p.rayleigh_phase(nu)).reshape(mu.shape + (-1,))


def precompute(p: Parameters, orders: int) -> dict[str, np.ndarray]:
    """The model's tables with ``orders`` ≥ 1 scattering orders (``Model::Precompute``), one texture per wavelength.

    "transmittance" (nλ, H, W); "scattering" = single Rayleigh + Σ_{n=2..N} L_n/Φ_Rayleigh(ν) and "single_mie"
    (nλ, R, MU, NU·MU_S); "irradiance" = Σ_{n=1..N−1} E_n (nλ, H, W).

    Parameters
    ----------
    p : Parameters
        The model's parameters (radii, coefficients, table sizes).
    orders : int
        Scattering orders N, ≥ 1.

    Returns
    -------
    dict of str to numpy.ndarray
        The four float32 tables.
    """
    t_table = transmittance_table(p)
    rayleigh, mie = single_scattering_tables(p, t_table)
    order = OrderRadiance(((rayleigh, p.rayleigh_phase), (mie, p.mie_phase)))
    ground = direct_irradiance_table(p, t_table)
    scattering, irradiance = rayleigh.copy(), np.zeros_like(ground)
    for _ in range(2, orders + 1):
        density = scattering_density_table(p, t_table, order, ground)
        ground = indirect_irradiance_table(p, order)
        irradiance += ground
        radiance = multiple_scattering_table(p, t_table, density)
        scattering += radiance / texel_rayleigh_phase(p).astype(np.float32)
        order = OrderRadiance(((radiance, None),))
    return {"transmittance": t_table, "scattering": scattering, "single_mie": mie, "irradiance": irradiance}
