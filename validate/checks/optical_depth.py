"""Check: ``skyref.atmosphere.optical_depth`` against ``scipy.integrate.quad``, preset by preset.

For each preset (``PRESETS``) and ray family the reference is τ(λ) = Σ_c βex,c(λ)·∫ρ_c(h(t)) dt
by QUADPACK's adaptive quadrature (``quad``, epsrel 1e-11) over the part of the ray inside the
atmosphere and before the ground, with its own geometry: the sphere crossings of
t² + 2r0μt + (h0 − h_s)(r0 + R + h_s) = 0 (r0 = R + h0, the stable root pair q, c/q) and the
altitude h(t) = (t(2r0μ + t) + h0(2R + h0))/(r(t) + R), r(t) = √(r0² + 2r0μt + t²); breakpoints
at the tangent point and at the profiles' kinks. Ray families:

- ``random``: start altitude log-uniform in [0.5 m, top), μ uniform in [−1, 1], a random
  fraction of the way to the ground or the top;
- ``grazing``: from 2 m, 1 km and 10 km, just above and below the horizon (μ = μ_h(1 ± 1e-6),
  μ_h(1 ± 1e-3): tangent rays that barely hit or miss the ground), level and slightly rising;
- ``space``: from 1.5 × the top's altitude, down to the ground, through the limb (between the
  ground's and the top's tangent) and just missing the atmosphere.

The figure is the largest |Δτ|/τ over rays and wavelengths (680, 550, 440 nm); tolerance 1e-6
(``optical_depth`` runs at rtol 1e-8). The full variant has four times the random rays.
"""

import math

import numpy as np
from scipy.integrate import quad

from skyref.atmosphere import load_atmosphere, optical_depth
from skyref.atmosphere.atmosphere import Atmosphere
from skyref.atmosphere.density import DensityProfile
from skyref.atmosphere.spectrum import RGB_WAVELENGTHS
from skyref.validate.checks.result import CheckResult

NAME = "optical-depth-quad"
PRESETS = ("earth-bruneton", "earth-preetham", "mars")
TOLERANCE = 1e-6
#: QUADPACK's relative tolerance: five orders below :data:`TOLERANCE`, so the reference's own error does not count.
QUAD_EPSREL = 1e-11
#: Random rays per preset and variant.
RANDOM_RAYS = {"quick": 12, "full": 48}


def crossings(h0: float, mu: float, sphere_altitude: float, ground_radius: float) -> tuple[float, float] | None:
    """Distances along the ray's line to the sphere of altitude ``sphere_altitude``.

    Parameters
    ----------
    h0 : float
        Start altitude above the ground (m), ≥ 0.
    mu : float
        Cosine of the ray's zenith angle at the start, in [−1, 1].
    sphere_altitude : float
        Altitude of the sphere above the ground (m).
    ground_radius : float
        The planet's radius R (m).

    Returns
    -------
    tuple of (float, float) or None
        The distances t1 ≤ t2 (m, signed: negative behind the start) where the line meets the sphere,
        or None if it misses.
    """
    r0 = ground_radius + h0
    b = r0 * mu
    c = (h0 - sphere_altitude) * (r0 + ground_radius + sphere_altitude)
    disc = b * b - c
    if disc <= 0:
        return None
    q = -(b + math.copysign(math.sqrt(disc), b))
    other = c / q if q != 0 else 0.0
    return min(q, other), max(q, other)


def inside(atmosphere: Atmosphere, h0: float, mu: float) -> tuple[float, float] | None:
    """The ray's part inside the atmosphere, ended by the ground.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    h0 : float
        Start altitude above the ground (m), ≥ 0.
    mu : float
        Cosine of the ray's zenith angle at the start, in [−1, 1].

    Returns
    -------
    tuple of (float, float) or None
        (t_in, t_out) (m) along the ray; None if the ray has no part inside.
    """
    R, top = atmosphere.ground_radius, atmosphere.thickness
    shell = crossings(h0, mu, top, R)
    if shell is None or shell[1] <= 0:
        return None
    t_in, t_out = max(shell[0], 0.0), shell[1]
    ground = crossings(h0, mu, 0.0, R)
    if ground is not None and ground[0] > 0:
        t_out = min(t_out, ground[0])
    return t_in, t_out


def quad_column(profile: DensityProfile, h0: float, mu: float, start: float, end: float,
                ground_radius: float) -> float:
    """Column ∫_start^end ρ(h(t)) dt by ``quad``, split at the tangent point and the kinks.

    Parameters
    ----------
    profile : DensityProfile
        The relative density ρ(h), dimensionless.
    h0 : float
        Start altitude above the ground (m), ≥ 0.
    mu : float
        Cosine of the ray's zenith angle at the start, in [−1, 1].
    start, end : float
        The interval along the ray (m).
    ground_radius : float
        The planet's radius R (m).

    Returns
    -------
    float
        The column (m); 0 if ``end`` ≤ ``start``.
    """
    R, r0 = ground_radius, ground_radius + h0

    def density(t: float) -> float:
        r = math.sqrt(r0 * r0 + 2 * r0 * mu * t + t * t)
        return float(profile((t * (2 * r0 * mu + t) + h0 * (2 * R + h0)) / (r + R)))

    points = [-r0 * mu]
    for altitude in profile.breakpoints:
        points.extend(crossings(h0, mu, altitude, R) or ())
    points = sorted(p for p in points if start < p < end)
    if end <= start:
        return 0.0
    return quad(density, start, end, points=points or None, epsrel=QUAD_EPSREL, epsabs=0.0, limit=500)[0]


def quad_optical_depth(atmosphere: Atmosphere, wavelength: np.ndarray, h0: float, mu: float,
                       distance: float) -> np.ndarray:
    """Reference optical depth τ(λ) over the first ``distance`` of the ray, by ``quad_column``.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    wavelength : numpy.ndarray
        Wavelengths (nm), shape (L,).
    h0 : float
        Start altitude above the ground (m), ≥ 0.
    mu : float
        Cosine of the ray's zenith angle at the start, in [−1, 1].
    distance : float
        Length of the ray (m).

    Returns
    -------
    numpy.ndarray
        τ, dimensionless, shape (L,); 0 where the ray misses the atmosphere.
    """
    segment = inside(atmosphere, h0, mu)
    if segment is None:
        return np.zeros_like(wavelength)
    start, end = segment[0], min(segment[1], distance)
    return sum(c.extinction(wavelength) * quad_column(c.density, h0, mu, start, end, atmosphere.ground_radius)
               for c in atmosphere.constituents)


def tangent_cosine(h0: float, radius: float, sphere_radius: float) -> float:
    """Cosine μ of the ray from altitude h0 tangent to the sphere of radius ``sphere_radius`` below it.

    Parameters
    ----------
    h0 : float
        Start altitude above the ground (m).
    radius : float
        The planet's radius R (m).
    sphere_radius : float
        Radius of the sphere (m), ≤ R + h0.

    Returns
    -------
    float
        μ in [−1, 0].
    """
    return -math.sqrt(max(0.0, 1.0 - (sphere_radius / (radius + h0)) ** 2))


def rays(atmosphere: Atmosphere, random_count: int, seed: int = 20240611) -> dict[str, list[tuple]]:
    """Rays of each family (see the module docstring).

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    random_count : int
        Number of random rays.
    seed : int
        Random seed of the random rays.

    Returns
    -------
    dict
        family → list of (h0 (m), μ, distance (m)).
    """
    R, top = atmosphere.ground_radius, atmosphere.thickness
    rng = np.random.default_rng(seed)
    random = []
    for h0, mu, fraction in zip(np.exp(rng.uniform(math.log(0.5), math.log(top), random_count)),
                                rng.uniform(-1.0, 1.0, random_count), rng.uniform(0.05, 1.0, random_count)):
        random.append((float(h0), float(mu), fraction * inside(atmosphere, h0, mu)[1]))
    grazing = []
    for h0 in (2.0, 1e3, 10e3):
        mu_h = tangent_cosine(h0, R, R)
        for mu in (mu_h * (1 + 1e-3), mu_h * (1 + 1e-6), mu_h * (1 - 1e-6), mu_h * (1 - 1e-3), 0.0, 1e-4):
            grazing.append((h0, mu, inside(atmosphere, h0, mu)[1]))
    h_space = 1.5 * top
    mu_ground, mu_top = tangent_cosine(h_space, R, R), tangent_cosine(h_space, R, R + top)
    space = [(h_space, mu, 1e9) for mu in (-1.0, -0.5, mu_ground * (1 + 1e-6), mu_ground * (1 - 1e-6),
                                             mu_ground + 0.3 * (mu_top - mu_ground),
                                             mu_ground + 0.9 * (mu_top - mu_ground), mu_top * (1 - 1e-9))]
    return {"random": random, "grazing": grazing, "space": space}


def check(variant: str) -> CheckResult:
    """Check record of the optical depths against ``quad`` (module docstring).

    Parameters
    ----------
    variant : str
        "quick" or "full" (:data:`RANDOM_RAYS`).

    Returns
    -------
    CheckResult
        The largest |Δτ|/τ against :data:`TOLERANCE`.
    """
    wavelength = np.array(RGB_WAVELENGTHS)
    worst, details = 0.0, {}
    for name in PRESETS:
        atmosphere = load_atmosphere(name)
        for family, family_rays in rays(atmosphere, RANDOM_RAYS[variant]).items():
            h0, mu, distance = (np.array(v) for v in zip(*family_rays))
            got = optical_depth(atmosphere, wavelength, h0, mu, distance)
            expected = np.array([quad_optical_depth(atmosphere, wavelength, *ray) for ray in family_rays])
            error = np.abs(got - expected) / np.maximum(expected, 1e-300)
            error[(expected == 0) & (got == 0)] = 0.0
            details[f"{name}/{family}"] = {"rays": len(family_rays), "max_relative_error": float(error.max()),
                                           "max_optical_depth": float(expected.max())}
            worst = max(worst, float(error.max()))
    return CheckResult(NAME, "skyref.atmosphere.optical_depth vs scipy.integrate.quad (own geometry): random, "
                             f"grazing and space-to-ground rays, {', '.join(PRESETS)}",
                       "max |Δτ|/τ", worst, TOLERANCE, details=details)
