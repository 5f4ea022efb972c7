"""Air-mass models of the direct sun's transmittance: the slant path as a multiple of the vertical.

Each model scales the atmosphere's exact vertical optical depth above the observer,
τ_v,c(λ) = βex,c(λ)·∫_{h0}^{top} ρ_c dh per constituent c (``optical_depth.column``, float64),
by a relative air mass m_c (slant column / vertical column, dimensionless) and returns

    T(λ) = exp(−Σ_c m_c·τ_v,c(λ))      (Beer–Lambert along the slant path)

at ``case.wavelengths`` for the sun at zenith angle z = 90° − ``case.sun_elevation``:

- ``beer-lambert-flat``: m = 1/cos z, exact for a plane-parallel atmosphere of any profile;
  infinite at the horizon (T = 0 there) and undefined below it (NotCovered).
- ``kasten-young-1989``: m = 1/(cos z + 0.50572·(96.07995° − z)^−1.6364), z in degrees in the
  bracket (Kasten & Young 1989), for every constituent and any observer altitude. A fit to the air
  mass of the ISO standard atmosphere at sea level, refraction included: it is Earth's
  (Rayleigh-like, H ≈ 8 km) profile and ray bending, not this atmosphere's, so its error grows
  toward the horizon where real air mass depends on both (m(90°) = 37.92 against 35.4 for a
  straight ray in an exponential atmosphere of H = 8 km). Fitted for z ≤ 90°: NotCovered below
  the horizon.
- ``chapman``: per constituent. An exponential profile of scale height H gets the Chapman
  function Ch(x, z) of x = (R_g + h0)/H (``chapman_function``: Chapman's 1931 asymptotic form
  with the standard identity below the horizon); any other profile (ozone layers) the air mass
  of a thin shell at the column-weighted altitude h̄ of its part above the observer,
  m = 1/sqrt(1 − (r0 sin z/(R_g + h̄))²) (``shell_air_mass``, the ozone air mass of Dobson
  practice: Komhyr 1980, WMO Global Ozone Research and Monitoring Project Report No. 6). Valid
  below the horizon; T = 0 where the ray toward the sun hits the ground, as the exact one.

Their measured errors against the exact transmittance (zenith to horizon, earth-bruneton):
``benchmarks/README.md``, "Model tables: build times and accuracy" (pinned by
``tests/atmosphere/models/test_sun_transmittance.py``).

All three need an observer inside the atmosphere (the vertical column is measured from it).
Refraction is ignored by the exact references they are scored against
(``scenes.sunlight``); only Kasten–Young's fit contains it.

References: F. Kasten & A. T. Young, "Revised optical air mass tables and approximation
formula", Applied Optics 28(22), 4735–4738 (1989). S. Chapman, "The absorption and
dissociative or ionizing effect of monochromatic radiation in an atmosphere on a rotating
earth, part II. Grazing incidence", Proc. Phys. Soc. 43(5), 483–501 (1931). D. L. Huestis,
"Accurate evaluation of the Chapman function for atmospheric attenuation", JQSRT 69(6),
709–721 (2001) (the asymptotic form and the identity below the horizon).
"""

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
from scipy.special import erfcx

from skyref.atmosphere.density import ExponentialDensity
from skyref.atmosphere.models.base import SUN, require
from skyref.atmosphere.optical_depth import column
from skyref.atmosphere.planet import ground_distance

BEER_LAMBERT_FLAT = "beer-lambert-flat"
KASTEN_YOUNG_1989 = "kasten-young-1989"
CHAPMAN = "chapman"

SHELL_NODES = 4001
"""Altitude nodes of the trapezoid rule for a shell's column-weighted altitude h̄ (plus the profile's breakpoints)."""


def vertical_depths(atmosphere: Any, wavelengths: np.ndarray, h0: float) -> np.ndarray:
    """Vertical optical depths τ_v,c(λ) of the constituents above the observer.

    Each constituent's optical depth straight up from altitude h0 (m) to the top, βex,c(λ)·∫_{h0}^{top} ρ_c dh
    (exact quadrature, ``optical_depth.column``).

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    wavelengths : numpy.ndarray
        Wavelengths (nm), shape (nλ,).
    h0 : float
        The observer's altitude (m).

    Returns
    -------
    numpy.ndarray
        τ_v,c, dimensionless, shape (constituents, nλ).
    """
    height = atmosphere.thickness - h0
    return np.array([column(c.density, h0, 1.0, height, atmosphere.ground_radius)[0] * c.extinction(wavelengths)
                     for c in atmosphere.constituents]).reshape(len(atmosphere.constituents), len(wavelengths))


def flat_air_mass(cos_z: float) -> float:
    """m = 1/cos z of a plane-parallel atmosphere (inf at the horizon, cos z = 0).

    Parameters
    ----------
    cos_z : float
        Cosine of the sun's zenith angle.

    Returns
    -------
    float
        m, dimensionless.
    """
    return np.inf if cos_z == 0.0 else 1.0 / cos_z


def kasten_young_air_mass(zenith: float) -> float:
    """m = 1/(cos z + 0.50572·(96.07995 − z[°])^−1.6364) (Kasten & Young 1989); z in rad, ≤ 90°.

    Parameters
    ----------
    zenith : float
        The sun's zenith angle z (rad), ≤ π/2.

    Returns
    -------
    float
        m, dimensionless.
    """
    return 1.0 / (np.cos(zenith) + 0.50572 * (96.07995 - np.degrees(zenith)) ** -1.6364)


def chapman_function(x: float, cos_z: float) -> float:
    """The Chapman function Ch(x, z).

    Slant column / vertical column above a point of an exponential atmosphere extending to infinity, x = r/H
    (point radius over scale height), for a ray that does not hit the ground.

    z ≤ 90°: Ch ≈ sqrt(πx/2)·exp(y²)·erfc(y), y = sqrt(x/2)·cos z (Chapman 1931's asymptotic form for
    large x). z > 90°: Ch(x, z) = 2·exp(x − x_t)·Ch(x_t, 90°) − Ch(x, 180° − z), x_t = x·sin z the tangent
    point's (the reflection identity, e.g. Huestis 2001). Relative error about −1/x near the zenith and
    −3/(8x) at the horizon (−1.3e-3 and −4.7e-4 for x = 795, Rayleigh on Earth; tested against quadrature).

    Parameters
    ----------
    x : float
        r/H, dimensionless.
    cos_z : float
        Cosine of the ray's zenith angle z.

    Returns
    -------
    float
        Ch, dimensionless.
    """
    def upper(x_, cos_):
        return np.sqrt(0.5 * np.pi * x_) * erfcx(np.sqrt(0.5 * x_) * cos_)

    if cos_z >= 0.0:
        return upper(x, cos_z)
    sin_z = np.sqrt((1.0 - cos_z) * (1.0 + cos_z))
    x_tangent = x * sin_z
    rise = x * cos_z * cos_z / (1.0 + sin_z)  # x − x_t = x(1 − sin z) without cancellation
    return 2.0 * np.exp(rise) * upper(x_tangent, 0.0) - upper(x, -cos_z)


def column_weighted_altitude(profile: Any, h0: float, top: float) -> float:
    """h̄ = ∫ h ρ dh / ∫ ρ dh over [h0, top] (m): trapezoid on SHELL_NODES nodes and the breakpoints.

    Parameters
    ----------
    profile : DensityProfile
        The density profile.
    h0 : float
        Lower bound (m).
    top : float
        Upper bound (m).

    Returns
    -------
    float
        h̄ (m).
    """
    nodes = np.union1d(np.linspace(h0, top, SHELL_NODES), [b for b in profile.breakpoints if h0 < b < top])
    density = profile(nodes)
    mass = np.trapezoid(density, nodes)
    return float(np.trapezoid(nodes * density, nodes) / mass) if mass > 0 else h0


def shell_air_mass(r0: float, shell_radius: float, cos_z: float) -> float:
    """Air mass m = 1/cos z_s of a thin shell crossed by a ray (Komhyr 1980's ozone air mass).

    sin z_s = r0 sin z/shell_radius.

    Parameters
    ----------
    r0 : float
        Radius of the ray's start (m).
    shell_radius : float
        Radius of the shell (m), ≥ r0.
    cos_z : float
        Cosine of the ray's zenith angle z at r0.

    Returns
    -------
    float
        m, dimensionless, ≥ 1.
    """
    sin_shell = r0 * np.sqrt((1.0 - cos_z) * (1.0 + cos_z)) / shell_radius
    return 1.0 / np.sqrt((1.0 - sin_shell) * (1.0 + sin_shell))


def _chapman_air_mass(atmosphere: Any, constituent: Any, h0: float, cos_z: float) -> float:
    """The ``chapman`` model's m_c of one constituent (module docstring)."""
    r0 = atmosphere.ground_radius + h0
    if isinstance(constituent.density, ExponentialDensity):
        return chapman_function(r0 / constituent.density.scale_height, cos_z)
    shell = column_weighted_altitude(constituent.density, h0, atmosphere.thickness)
    return shell_air_mass(r0, atmosphere.ground_radius + shell, cos_z)


@dataclass(frozen=True)
class AirMassModel:
    """A SUN-only model T = exp(−Σ_c m_c τ_v,c) with ``air_masses(case)`` → m_c per constituent.

    ``air_masses`` returns None where no direct sunlight arrives (T = 0: the ground hides the sun, a flat
    earth's horizon).
    """

    name: str
    description: str
    air_masses: Callable[[Any], np.ndarray | None]
    capabilities: frozenset[str] = frozenset({SUN})

    def sun_transmittance(self, case: Any) -> np.ndarray:
        """(nλ,) transmittance of direct sunlight from the top of the atmosphere to the observer.

        Parameters
        ----------
        case : CaseLike
            The Case.

        Returns
        -------
        numpy.ndarray
            Dimensionless in [0, 1], shape (nλ,).

        Raises
        ------
        NotCovered
            Where the air mass is undefined (e.g. below the horizon) or the observer is above the atmosphere.
        """
        require(self.name, case.observer_altitude < case.atmosphere.thickness,
                f"observer at {case.observer_altitude:g} m is above the top of the atmosphere")
        depths = vertical_depths(case.atmosphere, case.wavelengths, case.observer_altitude)
        air_masses = self.air_masses(case)
        if air_masses is None:
            return np.zeros(len(case.wavelengths))
        return np.exp(-np.einsum("c,cl->l", np.asarray(air_masses, dtype=float), depths))


def _cos_zenith(case: Any) -> float:
    return float(np.sin(case.sun_elevation))


def _above_horizon(name: str, case: Any) -> float:
    """cos z of the sun, NotCovered below the horizon."""
    require(name, case.sun_elevation >= 0.0,
            f"sun {np.degrees(case.sun_elevation):.3g}° below the horizon (no air mass there)")
    return _cos_zenith(case)


def _flat_air_masses(case: Any) -> np.ndarray | None:
    m = flat_air_mass(_above_horizon(BEER_LAMBERT_FLAT, case))
    return None if np.isinf(m) else np.full(len(case.atmosphere.constituents), m)


def _kasten_young_air_masses(case: Any) -> np.ndarray:
    _above_horizon(KASTEN_YOUNG_1989, case)
    return np.full(len(case.atmosphere.constituents), kasten_young_air_mass(0.5 * np.pi - case.sun_elevation))


def _chapman_air_masses(case: Any) -> np.ndarray | None:
    atmosphere, h0, cos_z = case.atmosphere, case.observer_altitude, _cos_zenith(case)
    if np.isfinite(ground_distance(h0, cos_z, atmosphere.ground_radius)):  # the ground hides the sun
        return None
    return np.array([_chapman_air_mass(atmosphere, c, h0, cos_z) for c in atmosphere.constituents])


_VERTICAL = "the atmosphere's exact vertical optical depth τ_v(λ) above the observer"

BEER_LAMBERT_MODEL = AirMassModel(
    BEER_LAMBERT_FLAT,
    f"Flat-earth Beer–Lambert sun: T = exp(−τ_v/cos z), {_VERTICAL}; exact for a plane-parallel "
    "atmosphere, T = 0 at the horizon, NotCovered below it.",
    _flat_air_masses)

KASTEN_YOUNG_MODEL = AirMassModel(
    KASTEN_YOUNG_1989,
    f"Kasten & Young 1989 air mass m = 1/(cos z + 0.50572 (96.07995° − z)^−1.6364) times {_VERTICAL} "
    "(Applied Optics 28(22), 4735): a fit for Earth's sea-level ISO atmosphere with refraction "
    "included, so it describes Earth's profile and refracted rays, not this atmosphere's straight ones. "
    "Fitted for z ≤ 90°: NotCovered below the horizon.",
    _kasten_young_air_masses)

CHAPMAN_MODEL = AirMassModel(
    CHAPMAN,
    f"Chapman-function sun: per constituent, {_VERTICAL} times Ch(x, z), x = (R_g + h0)/H of its "
    "exponential profile, Ch ≈ sqrt(πx/2)·exp(y²)erfc(y), y = sqrt(x/2) cos z (Chapman 1931's asymptotic "
    "form), below the horizon 2 e^(x − x sin z) Ch(x sin z, 90°) − Ch(x, 180° − z) (Huestis 2001); other "
    "profiles (ozone layers) the air mass of a thin shell at their column-weighted altitude (Komhyr 1980). "
    "Valid below the horizon; T = 0 where the ground hides the sun.",
    _chapman_air_masses)

MODELS = (BEER_LAMBERT_MODEL, KASTEN_YOUNG_MODEL, CHAPMAN_MODEL)
