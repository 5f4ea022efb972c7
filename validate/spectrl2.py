"""pvlib's SPECTRL2 (Bird & Riordan 1986) configured to a skyref atmosphere, in spectral-mode units.

SPECTRL2 (R. E. Bird, C. Riordan, "Simple solar spectral model for direct and diffuse irradiance
on horizontal and tilted planes at the earth's surface for cloudless atmospheres", J. Climate
Appl. Meteor. 25, 87–97, 1986; SERI/TR-215-2436, 1984; ``pvlib.spectrum.spectrl2``) gives
direct normal and diffuse horizontal spectral irradiance at the ground from a handful of column
quantities. ``spectrl2_inputs`` derives them from an atmosphere (straight rays, refraction
ignored, as in the renders):

- surface pressure (Pa): the weight of the molecular column, P = N_col·m_a·g
  (``surface_pressure``; SPECTRL2 scales its Rayleigh optical depth by P/101300 Pa, Eq. 2-4);
- ozone (atm-cm): the ozone column in Dobson units / 1000 (``ozone_column``);
- precipitable water 0 cm: skyref's atmospheres hold no water vapour;
- aerosol: the haze's vertical optical depth at 500 nm, its Ångström exponent between 440 and
  870 nm (AERONET's pair), its single-scattering albedo at 400 nm, the wavelength variation
  factor of SPECTRL2's Eq. 3-16 from the albedo at 400 and 700 nm, and the mean cosine of its
  phase function as the asymmetry factor (``aerosol_inputs``);
- relative air mass: the molecular slant column over the vertical column of the atmosphere's
  own spherical geometry (``relative_airmass``), not an empirical formula (Kasten–Young 1989
  includes refraction);
- ground albedo: the atmosphere's.

What cannot be configured: SPECTRL2's Rayleigh optical depth is its own fit (Eq. 2-4), its ozone
absorption coefficients and ozone air mass (peak at 22 km, Eq. 2-10) its own, and it always
applies its uniformly mixed gas absorption (O2 bands at 690 and 762 nm, Eq. 2-11), which
skyref's atmospheres lack.

Extraterrestrial spectrum: SPECTRL2 has its own (122 wavelengths, 300–4000 nm) scaled by the
Earth–Sun distance of the day. ``spectrl2_irradiance`` divides each component by SPECTRL2's own
top-of-atmosphere spectrum (so the day cancels), interpolates the ratio to the Case's wavelengths
and multiplies by the ASTM G173 sun the renders use (``atmosphere.models.base.mode_radiance``):
both sides see the same sun, and ``extraterrestrial_ratio`` reports how SPECTRL2's own sun differs.
"""

from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from skyref.atmosphere.atmosphere import Atmosphere, Constituent
from skyref.atmosphere.models.base import mode_radiance
from skyref.atmosphere.models.turbidity import scatterers
from skyref.atmosphere.optical_depth import column, optical_depth
from skyref.atmosphere.ozone import DOBSON_UNIT, OzoneAbsorption
from skyref.atmosphere.rayleigh import RayleighAir, number_density
from skyref.atmosphere.spectrum import solar_irradiance
from skyref.errors import InputError

AVOGADRO = 6.02214076e23
"""N_A, mol⁻¹ (exact in the 2019 SI)."""

STANDARD_GRAVITY = 9.80665
"""g_n, m s⁻² (CGPM 1901)."""

DAY_OF_YEAR = 1
"""The day given to SPECTRL2; its Earth–Sun distance factor cancels (module docstring)."""

ANGSTROM_PAIR_NM = (440.0, 870.0)
"""Wavelengths (nm) of the two-wavelength Ångström exponent (AERONET's 440–870 nm pair)."""

ALBEDO_PAIR_NM = (400.0, 700.0)
"""Wavelengths (nm) of the single-scattering albedo that fix SPECTRL2's Eq. 3-16."""

AIRMASS_WAVELENGTH_NM = 550.0
"""Wavelength (nm) of the molecular optical depths whose ratio is the relative air mass."""


@dataclass(frozen=True)
class Spectrl2Inputs:
    """The arguments of ``pvlib.spectrum.spectrl2`` for a horizontal surface.

    Its names and units: degrees, Pa, cm, atm-cm, dimensionless.
    """

    apparent_zenith: float
    ground_albedo: float
    surface_pressure: float
    relative_airmass: float
    precipitable_water: float
    ozone: float
    aerosol_turbidity_500nm: float
    alpha: float
    scattering_albedo_400nm: float
    wavelength_variation_factor: float
    aerosol_asymmetry_factor: float


def _rayleigh_air(atmosphere: Atmosphere) -> tuple[Constituent, ...]:
    """The molecular constituents (``turbidity.scatterers``); InputError unless all are ``rayleigh_air``."""
    molecular = scatterers(atmosphere)[0]
    if not molecular or not all(isinstance(c.scattering, RayleighAir) for c in molecular):
        raise InputError("atmosphere", atmosphere.name,
                         "needs rayleigh_air molecular scattering for a surface pressure")
    return molecular


def _vertical_column(atmosphere: Atmosphere, constituent: Constituent) -> float:
    """∫ρ dh (m) of the constituent's density profile from the ground to the top."""
    return float(column(constituent.density, 0.0, 1.0, atmosphere.thickness, atmosphere.ground_radius)[0])


def molar_mass_dry_air(co2_ppm: float) -> float:
    """Molar mass of dry air m_a = (15.0556·[CO2] + 28.9595) g mol⁻¹, [CO2] by volume.

    Bodhaine et al. 1999, J. Atmos. Oceanic Technol. 16, 1854.

    Parameters
    ----------
    co2_ppm : float
        CO2 (ppm by volume).

    Returns
    -------
    float
        m_a (kg mol⁻¹).
    """
    return (15.0556 * co2_ppm * 1e-6 + 28.9595) * 1e-3


def surface_pressure(atmosphere: Atmosphere) -> float:
    """Surface pressure P = N_col·(m_a/N_A)·g_n.

    The weight of the molecular column above the ground, N_col = N(p, T)·∫ρ dh molecules m⁻² of each
    ``rayleigh_air`` constituent (Bodhaine et al. 1999's τ = σ·P·N_A/(m_a·g), solved for P; standard
    gravity instead of their latitude's g).

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.

    Returns
    -------
    float
        P (Pa).

    Raises
    ------
    InputError
        If the molecular constituents are not all ``rayleigh_air``.
    """
    return sum(number_density(c.scattering.pressure, c.scattering.temperature) * _vertical_column(atmosphere, c)
               * molar_mass_dry_air(c.scattering.co2_ppm) / AVOGADRO * STANDARD_GRAVITY
               for c in _rayleigh_air(atmosphere))


def ozone_column(atmosphere: Atmosphere) -> float:
    """The ozone column (atm-cm = 1000 Dobson units) of the ``OzoneAbsorption`` constituents.

    N·∫ρ dh / (2.687e20 m⁻² per DU) / 1000.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.

    Returns
    -------
    float
        The column (atm-cm); 0 without ozone.
    """
    dobson = sum(c.absorption.number_density * _vertical_column(atmosphere, c) / DOBSON_UNIT
                 for c in atmosphere.constituents if isinstance(c.absorption, OzoneAbsorption))
    return dobson / 1000.0


def _haze(atmosphere: Atmosphere) -> tuple[Constituent, ...]:
    """The haze constituents (``turbidity.scatterers``: scattering without a Rayleigh phase)."""
    haze = scatterers(atmosphere)[1]
    if not haze:
        raise InputError("atmosphere", atmosphere.name, "has no aerosol (SPECTRL2 needs a turbidity)")
    return haze


def haze_optical_depths(atmosphere: Atmosphere, wavelength_nm) -> tuple[np.ndarray, np.ndarray]:
    """Scattering and extinction vertical optical depths τ(λ) of the haze from the ground to the top.

    τ(λ) = Σ_c ∫ρ_c dh·β_c(λ).

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    wavelength_nm : array_like
        Wavelengths (nm).

    Returns
    -------
    tuple of numpy.ndarray
        (scattering, extinction) τ, dimensionless, shape (L,).

    Raises
    ------
    InputError
        If the atmosphere has no aerosol.
    """
    wavelength = np.atleast_1d(np.asarray(wavelength_nm, dtype=float))
    haze = _haze(atmosphere)
    columns = [_vertical_column(atmosphere, c) for c in haze]
    return (sum(n * c.scattering(wavelength) for n, c in zip(columns, haze)),
            sum(n * c.extinction(wavelength) for n, c in zip(columns, haze)))


def angstrom_exponent(tau_1: float, tau_2: float, wavelength_1: float, wavelength_2: float) -> float:
    """Ångström exponent α = −ln(τ₂/τ₁)/ln(λ₂/λ₁), of τ(λ) ∝ λ^(−α) through two points.

    Parameters
    ----------
    tau_1, tau_2 : float
        Optical depths at the two wavelengths, > 0.
    wavelength_1, wavelength_2 : float
        The wavelengths (any one unit, nm here).

    Returns
    -------
    float
        α, dimensionless.
    """
    return -float(np.log(tau_2 / tau_1) / np.log(wavelength_2 / wavelength_1))


def wavelength_variation_factor(albedo_400: float, albedo_700: float) -> float:
    """Wavelength variation factor ω′ of SPECTRL2's ω(λ) = ω₄₀₀·exp(−ω′·ln²(λ/400 nm)).

    Bird & Riordan 1986, Eq. 3-16, through the albedo at 400 and 700 nm: ω′ = −ln(ω₇₀₀/ω₄₀₀)/ln²(700/400).

    Parameters
    ----------
    albedo_400, albedo_700 : float
        Single-scattering albedo at 400 and 700 nm, in (0, 1].

    Returns
    -------
    float
        ω′, dimensionless.
    """
    return -float(np.log(albedo_700 / albedo_400) / np.log(700.0 / 400.0) ** 2)


def aerosol_inputs(atmosphere: Atmosphere) -> dict[str, float]:
    """SPECTRL2's aerosol arguments (module docstring).

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.

    Returns
    -------
    dict
        ``aerosol_turbidity_500nm`` τ_a(500 nm), ``alpha``, ``scattering_albedo_400nm``,
        ``wavelength_variation_factor`` and ``aerosol_asymmetry_factor`` (the haze phase functions' mean
        cosine ⟨μ⟩, weighted by their scattering optical depth at 550 nm), all dimensionless.

    Raises
    ------
    InputError
        If the atmosphere has no aerosol.
    """
    wavelengths = np.array([500.0, *ANGSTROM_PAIR_NM, *ALBEDO_PAIR_NM])
    scattering, extinction = haze_optical_depths(atmosphere, wavelengths)
    albedo = scattering / extinction
    haze = _haze(atmosphere)
    weights = np.array([_vertical_column(atmosphere, c) * float(c.scattering(np.array([550.0]))[0]) for c in haze])
    cosines = np.array([c.phase.mean_cosine for c in haze])
    return {"aerosol_turbidity_500nm": float(extinction[0]),
            "alpha": angstrom_exponent(extinction[1], extinction[2], *ANGSTROM_PAIR_NM),
            "scattering_albedo_400nm": float(albedo[3]),
            "wavelength_variation_factor": wavelength_variation_factor(albedo[3], albedo[4]),
            "aerosol_asymmetry_factor": float(np.sum(weights * cosines) / np.sum(weights))}


def relative_airmass(atmosphere: Atmosphere, sun_elevation_deg: float) -> float:
    """Relative air mass m = τ_m(slant)/τ_m(vertical) at 550 nm.

    The molecular column toward the sun from the ground over the vertical one, straight rays through the
    atmosphere's sphere (≈ 1/sin e high up).

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    sun_elevation_deg : float
        Sun elevation e (deg).

    Returns
    -------
    float
        m, dimensionless, ≥ 1.
    """
    molecular = replace(atmosphere, constituents=scatterers(atmosphere)[0])
    mu = np.sin(np.radians(sun_elevation_deg))
    slant, vertical = optical_depth(molecular, [AIRMASS_WAVELENGTH_NM], 0.0, np.array([mu, 1.0]), 1e12)[:, 0]
    return float(slant / vertical)


def spectrl2_inputs(atmosphere: Atmosphere, sun_elevation_deg: float) -> Spectrl2Inputs:
    """SPECTRL2's arguments for the sun at ``sun_elevation_deg`` over ``atmosphere``'s ground.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    sun_elevation_deg : float
        Sun elevation (deg), in (0, 90].

    Returns
    -------
    Spectrl2Inputs
        The arguments.

    Raises
    ------
    InputError
        If the sun is not above the horizon, the molecules are not ``rayleigh_air`` or there is no aerosol.
    """
    if not 0.0 < sun_elevation_deg <= 90.0:
        raise InputError("sun_elevation_deg", sun_elevation_deg,
                         "must be in (0, 90] (SPECTRL2 needs a sun above the horizon)")
    return Spectrl2Inputs(apparent_zenith=90.0 - sun_elevation_deg, ground_albedo=atmosphere.ground_albedo,
                          surface_pressure=surface_pressure(atmosphere),
                          relative_airmass=relative_airmass(atmosphere, sun_elevation_deg), precipitable_water=0.0,
                          ozone=ozone_column(atmosphere), **aerosol_inputs(atmosphere))


@dataclass(frozen=True)
class Spectrl2Irradiance:
    """SPECTRL2 on a horizontal surface, linear Rec.709 (3,) W m⁻² for the G173 sun (module docstring).

    ``global_horizontal`` = ``direct_horizontal`` + ``diffuse_horizontal``; ``extraterrestrial_ratio``
    (3,) SPECTRL2's own sun (at 1 au) over G173, on the Case's bands.
    """

    inputs: Spectrl2Inputs
    global_horizontal: np.ndarray
    direct_horizontal: np.ndarray
    diffuse_horizontal: np.ndarray
    extraterrestrial_ratio: np.ndarray

    def to_json(self) -> dict[str, Any]:
        """The inputs and every component as JSON-ready lists."""
        return {"inputs": asdict(self.inputs), **{k: getattr(self, k).tolist() for k in (
            "global_horizontal", "direct_horizontal", "diffuse_horizontal", "extraterrestrial_ratio")}}


def spectrl2_irradiance(case: Any) -> Spectrl2Irradiance:
    """SPECTRL2 configured to a spectral Case's atmosphere and sun (``spectrl2_inputs``).

    Each component per unit of SPECTRL2's top-of-atmosphere spectrum, interpolated to
    ``case.wavelengths`` and reduced with the G173 sun by ``mode_radiance``.

    Parameters
    ----------
    case : Case
        A spectral-mode Case with the sun above the horizon.

    Returns
    -------
    Spectrl2Irradiance
        The components, linear Rec.709 (3,) W m⁻² (CIE-weighted).

    Raises
    ------
    InputError
        If the Case is not spectral, or its atmosphere cannot be configured (``spectrl2_inputs``).
    """
    from pvlib.irradiance import get_extra_radiation
    from pvlib.spectrum import spectrl2

    if case.mode != "spectral":
        raise InputError("mode", case.mode, "must be spectral (SPECTRL2 is reduced with the G173 sun)")
    inputs = spectrl2_inputs(case.atmosphere, float(np.degrees(case.sun_elevation)))
    arguments = asdict(inputs)
    out = spectrl2(aoi=inputs.apparent_zenith, surface_tilt=0.0, dayofyear=DAY_OF_YEAR, **arguments)
    top = out["dni_extra"].ravel()
    cos_zenith = np.cos(np.radians(inputs.apparent_zenith))
    per_unit = {name: np.interp(case.wavelengths, out["wavelength"], value.ravel() / top)
                for name, value in (("direct", out["dni"] * cos_zenith), ("diffuse", out["dhi"]))}
    direct, diffuse = mode_radiance(case, per_unit["direct"]), mode_radiance(case, per_unit["diffuse"])
    own_sun = np.interp(case.wavelengths, out["wavelength"], top) / get_extra_radiation(
        DAY_OF_YEAR, method="spencer", solar_constant=1.0)
    ones = np.ones(len(case.wavelengths))
    ratio = mode_radiance(case, own_sun / solar_irradiance(case.wavelengths)) / mode_radiance(case, ones)
    return Spectrl2Irradiance(inputs, direct + diffuse, direct, diffuse, ratio)
