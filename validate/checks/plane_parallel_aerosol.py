"""Check: the fast integrator in the plane-parallel limit with a stratified aerosol.

Against the successive-orders solver on many layers.

The atmosphere is earth-bruneton's (``atmosphere/presets/earth-bruneton.toml``) up to its own top,
60 km, on a planet of radius ``PLANET_RADIUS`` = 1e9 m: Rayleigh scattering (λ⁻⁴, scale height
8 km), a grey Henyey–Greenstein aerosol (g = 0.8, single-scattering albedo 0.9, scale height 1.2 km)
and the absorbing ozone tent (10–25–40 km), over a Lambertian ground. Along the views used (zenith
angles ≤ 60°) and the sun's rays (elevation ≥ 30°), at most 122 km through the air, the sphere
departs from the plane by t²/2R ≤ 8 m, against 1.2 km for the thinnest profile.

``validate.stratified_slab`` cuts it, per channel (680, 550, 440 nm), into ``LAYERS`` homogeneous
layers of equal optical depth plus the ozone tent's corners, each with the exact column of every
constituent, its own single-scattering albedo and its Rayleigh + HG mixture phase function;
``validate.plane_parallel`` solves the slab for a beam of unit irradiance (32 streams, exact single
scattering at the output directions, every azimuthal mode above 1e-10: 101 for g = 0.8). The
solver's own error (more layers, more streams) is far below the 1 % tolerance
(``tests/validate/checks/test_plane_parallel_aerosol_check.py`` bounds the change from doubling
``LAYERS``). The fast
integrator renders the same atmosphere in ``rgb`` mode (unit top-of-atmosphere irradiance per
channel), unbounded path depth:

- sky radiance at the ground: views up from 0 m, one of them 5° above the sun (the aureole, where
  light the aerosol scattered is 69 % of the red sky and 23 % of the blue, per the solver);
- radiance reflected at the top: views down from 1 km above it (zenith angles from the nadir ≤ 60°).

Each value must lie within 1 % + 3 standard errors of the solver's (``agreement``). The figure is
the largest |L_fast − L_solver| / (0.01·L_solver + 3σ) over views and channels; tolerance 1.

Quick: ground albedo 0.1 (the preset's), sun 30°, 4 views up (no view down: its kernel would
add compiling time on a cold Dr.Jit cache), 2¹⁵ samples. Full: grounds 0 and 0.1, suns 30° and
60°, 6 views up and 5 down, 2¹⁷ samples each.
"""

from dataclasses import dataclass, replace

from skyref.atmosphere.atmosphere import Atmosphere
from skyref.atmosphere.presets import load_atmosphere
from skyref.validate.checks.plane_parallel import PLANET_RADIUS, compared
from skyref.validate.checks.result import CheckResult
from skyref.validate.plane_parallel import Slab
from skyref.validate.stratified_slab import stratified_slab

NAME = "plane-parallel-aerosol"
PRESET = "earth-bruneton"
#: Homogeneous layers per channel: enough that the solver's own error is far below the tolerance.
LAYERS = 64
TOP_OBSERVER_ABOVE = 1e3
"""Height (m) above the top of the atmosphere of the observer of the views down."""
AUREOLE = 5.0
"""Degrees above the sun of the aureole view."""

#: (ground albedos, sun elevations (deg), views up (elevation, azimuth from the sun, deg) besides
#: the aureole, views down, spp)
VARIANTS = {
    "quick": ((0.1,), (30.0,), [(90, 0), (60, 180), (45, 90)], [], 2 ** 15),
    "full": ((0.0, 0.1), (30.0, 60.0), [(90, 0), (70, 180), (60, 0), (45, 90), (30, 180)],
             [(-90, 0), (-70, 180), (-60, 0), (-45, 90), (-30, 180)], 2 ** 17),
}


def flat_atmosphere(ground_albedo: float) -> Atmosphere:
    """The preset's constituents and thickness on a planet of radius ``PLANET_RADIUS`` (m).

    Parameters
    ----------
    ground_albedo : float
        Lambertian ground albedo, dimensionless in [0, 1].

    Returns
    -------
    Atmosphere
        The flattened atmosphere.
    """
    atmosphere = load_atmosphere(PRESET)
    return replace(atmosphere, ground_radius=PLANET_RADIUS, top_radius=PLANET_RADIUS + atmosphere.thickness,
                   ground_albedo=ground_albedo)


@dataclass(frozen=True)
class LayeredSky:
    """An atmosphere as the solver sees it: ``layers`` layers per wavelength (``stratified_slab``)."""

    atmosphere: Atmosphere
    layers: int = LAYERS

    def slab(self, wavelength_nm: float) -> Slab:
        """The atmosphere at ``wavelength_nm`` (nm) as a slab of ``layers`` layers (``stratified_slab``)."""
        return stratified_slab(self.atmosphere, wavelength_nm, self.layers)


def views_up(sun_elevation: float, views: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """``views`` and the aureole view ``AUREOLE``° above the sun (same azimuth).

    Parameters
    ----------
    sun_elevation : float
        Sun elevation (deg).
    views : list of (float, float)
        Views up as (elevation, azimuth from the sun) (deg).

    Returns
    -------
    list of (float, float)
        ``views`` followed by the aureole view (deg).
    """
    return [*views, (sun_elevation + AUREOLE, 0.0)]


def check(variant: str) -> CheckResult:
    """Check record of the fast integrator against the layered solver (module docstring).

    Parameters
    ----------
    variant : str
        "quick" or "full" (:data:`VARIANTS`).

    Returns
    -------
    CheckResult
        The largest |ΔL|/(1 % + 3σ) against 1.
    """
    albedos, suns, up, down, spp = VARIANTS[variant]
    details, seed = {}, 0
    for albedo in albedos:
        sky = LayeredSky(flat_atmosphere(albedo))
        for sun in suns:
            seed += 1
            details[f"{PRESET}, ground {albedo:g}, sun {sun:g}°"] = compared(
                sky, sky.atmosphere, sun, views_up(sun, up), down, spp, seed,
                sky.atmosphere.thickness + TOP_OBSERVER_ABOVE)
    compares = "sky radiance at the ground" + (" and reflected radiance at the top" if down else "")
    return CheckResult(NAME, f"fast integrator ({PRESET}: Rayleigh + HG g 0.8 aerosol + ozone, exponential "
                             "profiles, R = 1e9 m) vs the successive-orders plane-parallel solver on "
                             f"{LAYERS} layers: {compares}, views ≤ 60° from the vertical",
                       "max |ΔL|/(1 % + 3σ)", max(d["score"] for d in details.values()), 1.0, details=details)
