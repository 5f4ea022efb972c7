"""Check: the fast integrator in the plane-parallel limit against the successive-orders solver.

The atmosphere is a homogeneous slab ``THICKNESS`` thick on a planet of radius ``PLANET_RADIUS``
= 1e9 m (H/R = 1e-5: along the views used, zenith angles ≤ 75°, sphericity changes path lengths
by < 2e-4): Rayleigh scattering without depolarisation (τ = τ550·(550/λ)⁴) and optionally a grey
Henyey–Greenstein aerosol, over a black or Lambertian ground, every coefficient constant with
height. ``validate.plane_parallel`` solves the same slab (one ``Layer.mixture`` per channel:
680, 550, 440 nm) for a beam of unit irradiance; the fast integrator renders it in ``rgb`` mode
(unit top-of-atmosphere irradiance per channel), unbounded path depth:

- sky radiance at the ground: views up from 0 m;
- radiance reflected at the top: views down from 1 km above the slab.

Each value must lie within 1 % + 3 standard errors of the solver's (the solver's own error is
≤ 2e-4, ``tests/validate/test_plane_parallel.py``). The figure is the largest
|L_fast − L_solver| / (0.01·L_solver + 3σ) over views and channels; tolerance 1.

Quick: the hazy slab over a ground of albedo 0.3, sun 40°, 4 views up and 4 down, 2¹⁷ samples.
Full: pure Rayleigh and hazy, black and albedo 0.3 grounds, sun 20°, 45° and 70°, 6 views up and
6 down, 2¹⁹ samples each.
"""

import math
from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np

from skyref.atmosphere.atmosphere import Atmosphere, Constituent
from skyref.atmosphere.coefficients import ConstantCoefficient, PowerLawCoefficient
from skyref.atmosphere.density import ConstantDensity
from skyref.atmosphere.phase import HenyeyGreenstein, RayleighPhase
from skyref.scenes.case import Case, sun_direction
from skyref.validate.checks.result import CheckResult, agreement
from skyref.validate.plane_parallel import Layer, Slab, solve

NAME = "plane-parallel"
#: Planet radius (m): H/R = 1e-5, so sphericity changes the views' path lengths by < 2e-4.
PLANET_RADIUS = 1e9
#: Thickness of the slab (m).
THICKNESS = 10e3
#: Altitude of the observer of the views down (m): 1 km above the slab.
TOP_OBSERVER = THICKNESS + 1e3
#: Relative tolerance of each value, besides 3 standard errors: 50× the solver's own error (≤ 2e-4).
RELATIVE_TOLERANCE = 0.01


@dataclass(frozen=True)
class SlabSky:
    """A homogeneous slab.

    Rayleigh optical depth ``rayleigh_tau`` at 550 nm (λ⁻⁴), a grey HG aerosol of optical depth
    ``aerosol_tau``, single-scattering albedo ``aerosol_albedo`` and asymmetry ``aerosol_g``, over a
    Lambertian ground of albedo ``ground_albedo``.
    """

    name: str
    rayleigh_tau: float
    aerosol_tau: float = 0.0
    aerosol_albedo: float = 1.0
    aerosol_g: float = 0.0
    ground_albedo: float = 0.0

    def atmosphere(self) -> Atmosphere:
        """The slab as a skyref atmosphere (coefficients in m⁻¹ = τ/THICKNESS)."""
        constituents = [Constituent("rayleigh", ConstantDensity(),
                                    scattering=PowerLawCoefficient(self.rayleigh_tau / THICKNESS, 550.0, 4.0),
                                    phase=RayleighPhase(0.0))]
        if self.aerosol_tau > 0:
            beta = self.aerosol_tau / THICKNESS
            constituents.append(Constituent("aerosol", ConstantDensity(),
                                            scattering=ConstantCoefficient(beta * self.aerosol_albedo),
                                            absorption=ConstantCoefficient(beta * (1 - self.aerosol_albedo)),
                                            phase=HenyeyGreenstein(self.aerosol_g)))
        return Atmosphere(self.name, PLANET_RADIUS, PLANET_RADIUS + THICKNESS, self.ground_albedo,
                          tuple(constituents))

    def slab(self, wavelength_nm: float) -> Slab:
        """The same slab for the solver at one wavelength ``wavelength_nm`` (nm)."""
        tau = self.rayleigh_tau * (550.0 / wavelength_nm) ** 4
        parts = [(tau, tau, RayleighPhase(0.0))]
        if self.aerosol_tau > 0:
            parts.append((self.aerosol_tau, self.aerosol_tau * self.aerosol_albedo, HenyeyGreenstein(self.aerosol_g)))
        return Slab((Layer.mixture(parts),), self.ground_albedo)


CLEAR = SlabSky("rayleigh", 0.1)
HAZY = SlabSky("rayleigh+hg", 0.1, aerosol_tau=0.1, aerosol_albedo=0.9, aerosol_g=0.7)
#: (sky, sun elevations (deg), views up (elevation, azimuth from the sun, deg), views down, spp)
VARIANTS = {
    "quick": ([(HAZY, 0.3)], (40.0,), [(90, 0), (60, 180), (30, 90), (20, 0)],
              [(-90, 0), (-60, 0), (-45, 90), (-30, 180)], 2 ** 17),
    "full": ([(CLEAR, 0.0), (CLEAR, 0.3), (HAZY, 0.0), (HAZY, 0.3)], (20.0, 45.0, 70.0),
             [(90, 0), (60, 180), (45, 30), (30, 90), (20, 0), (15, 180)],
             [(-90, 0), (-70, 180), (-60, 0), (-45, 90), (-30, 180), (-20, 45)], 2 ** 19),
}


def directions(views: list[tuple[float, float]]) -> list[list[float]]:
    """Unit view vectors (observer frame, the sun at azimuth 0) of (elevation, azimuth) in degrees.

    Parameters
    ----------
    views : list of (float, float)
        (elevation, azimuth from the sun) per view (deg).

    Returns
    -------
    list of list of float
        One unit vector (3,) per view.
    """
    return [sun_direction(math.radians(e), math.radians(a)).tolist() for e, a in views]


def rendered_views(atmosphere: Atmosphere, sun_elevation: float, altitude: float, views, spp: int, seed: int,
                   polarized: bool = False) -> tuple:
    """The Case of ``views`` (a directions camera) and its render by the fast integrator.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    sun_elevation : float
        Sun elevation (deg).
    altitude : float
        Observer altitude (m).
    views : list of (float, float)
        (elevation, azimuth from the sun) per view (deg).
    spp : int
        Samples per view, rendered in 16 passes.
    seed : int
        Random seed.
    polarized : bool
        Render polarised light (``Case.polarized``: the Stokes AOVs ``S1``–``S3``).

    Returns
    -------
    tuple
        (the Case, its ``scenes.render.Rendered``: one row of ``len(views)`` pixels).
    """
    from skyref.scenes.render import render_case

    case = Case(atmosphere, math.radians(sun_elevation), observer_altitude=altitude, polarized=polarized,
                camera={"projection": "directions", "width": len(views), "height": 1, "directions": directions(views)})
    return case, render_case(case, spp, pass_spp=spp // 16, seed=seed)


def rendered(atmosphere: Atmosphere, sun_elevation: float, altitude: float, views, spp: int, seed: int):
    """Radiance and standard error of the fast integrator along ``views`` (``rendered_views``).

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    sun_elevation : float
        Sun elevation (deg).
    altitude : float
        Observer altitude (m).
    views : list of (float, float)
        (elevation, azimuth from the sun) per view (deg).
    spp : int
        Samples per view, rendered in 16 passes.
    seed : int
        Random seed.

    Returns
    -------
    tuple
        (radiance, stderr), each (views, 3) in sr⁻¹ per unit top-of-atmosphere irradiance, and the
        Case's wavelengths (nm).
    """
    case, result = rendered_views(atmosphere, sun_elevation, altitude, views, spp, seed)
    return result.radiance[0], result.stderr[0], case.wavelengths


class SolvedSky(Protocol):
    """What the solver needs of a sky: its slab at a wavelength (``SlabSky``, or a layered one)."""

    def slab(self, wavelength_nm: float) -> Slab:
        """The sky at ``wavelength_nm`` (nm) as a slab."""
        ...


def solved(sky: SolvedSky, sun_elevation: float, wavelengths, views_up, views_down) -> tuple[np.ndarray, np.ndarray]:
    """Sky and reflected radiance of the solver for a beam of unit irradiance.

    Parameters
    ----------
    sky : SolvedSky
        The sky.
    sun_elevation : float
        Sun elevation (deg).
    wavelengths : array_like
        The channels' wavelengths (nm).
    views_up, views_down : list of (float, float)
        Views up from the ground and down from the top, as (elevation, azimuth from the sun) (deg).

    Returns
    -------
    tuple of numpy.ndarray
        (sky radiance (views_up, 3), reflected radiance (views_down, 3)), sr⁻¹ per unit beam irradiance.
    """
    mu_sun = math.sin(math.radians(sun_elevation))
    up, down = (np.radians(np.array(views, dtype=float).reshape(-1, 2)) for views in (views_up, views_down))
    sky_values, top_values = [], []
    for wavelength in wavelengths:
        solution = solve(sky.slab(float(wavelength)), mu_sun)
        sky_values.append(solution.sky_radiance(np.sin(up[:, 0]), up[:, 1]))
        top_values.append(solution.reflected_radiance(np.sin(-down[:, 0]), down[:, 1]))
    return np.array(sky_values).T, np.array(top_values).T


def compared(sky: SolvedSky, atmosphere: Atmosphere, sun_elevation: float, views_up, views_down, spp: int,
             seed: int, top_altitude: float) -> dict:
    """Fast integrator against solver for one sky and sun.

    The fast integrator's sky radiance at the ground (``views_up``, seed ``seed``) and reflected
    radiance at ``top_altitude`` (``views_down``, seed ``seed`` + 1000; none rendered where there are
    none) against the solver's for ``sky``.

    Parameters
    ----------
    sky : SolvedSky
        The sky as the solver sees it.
    atmosphere : Atmosphere
        The same sky as the fast integrator renders it.
    sun_elevation : float
        Sun elevation (deg).
    views_up, views_down : list of (float, float)
        Views up from the ground and down from the top, as (elevation, azimuth from the sun) (deg).
    spp : int
        Samples per view.
    seed : int
        Random seed of the views up.
    top_altitude : float
        Altitude of the observer of the views down (m).

    Returns
    -------
    dict
        A details entry whose ``score`` is their ``agreement``, with the largest relative difference and
        standard error, the largest |z| and every value.
    """
    ground, ground_err, wavelengths = rendered(atmosphere, sun_elevation, 0.0, views_up, spp, seed)
    top, top_err = (rendered(atmosphere, sun_elevation, top_altitude, views_down, spp, seed + 1000)[:2]
                    if views_down else (np.empty((0, 3)), np.empty((0, 3))))
    got, stderr = np.concatenate([ground, top]), np.concatenate([ground_err, top_err])
    expected = np.concatenate(solved(sky, sun_elevation, wavelengths, views_up, views_down))
    return {"score": agreement(got, stderr, expected, RELATIVE_TOLERANCE),
            "max_relative_difference": float(np.max(np.abs(got / expected - 1))),
            "max_relative_stderr": float(np.max(stderr / expected)),
            "max_abs_z": float(np.max(np.abs(got - expected) / stderr)),
            "views": [list(v) for v in list(views_up) + list(views_down)], "fast": got.tolist(),
            "stderr": stderr.tolist(), "solver": expected.tolist()}


def check(variant: str) -> CheckResult:
    """Check record of the fast integrator against the solver on homogeneous slabs (module docstring).

    Parameters
    ----------
    variant : str
        "quick" or "full" (:data:`VARIANTS`).

    Returns
    -------
    CheckResult
        The largest |ΔL|/(1 % + 3σ) against 1.
    """
    skies, suns, views_up, views_down, spp = VARIANTS[variant]
    details, seed = {}, 0
    for base, albedo in skies:
        sky = replace(base, ground_albedo=albedo)
        atmosphere = sky.atmosphere()
        for sun in suns:
            seed += 1
            details[f"{sky.name}, ground {albedo:g}, sun {sun:g}°"] = compared(
                sky, atmosphere, sun, views_up, views_down, spp, seed, TOP_OBSERVER)
    return CheckResult(NAME, "fast integrator (R = 1e9 m homogeneous slab) vs the successive-orders plane-parallel "
                             "solver: sky radiance at the ground and reflected radiance at the top, Rayleigh and "
                             "Rayleigh+HG, black and Lambertian grounds",
                       "max |ΔL|/(1 % + 3σ)", max(d["score"] for d in details.values()), 1.0, details=details)
