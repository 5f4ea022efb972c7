"""Preetham, Shirley & Smits 1999, "A Practical Analytic Model for Daylight" (SIGGRAPH 99).

The sky is the Perez et al. (1993) all-weather distribution fitted, per channel of CIE
xyY, to a simulated sky as a function of Preetham's turbidity T:

    F(θ, γ) = (1 + A·e^(B/cos θ))·(1 + C·e^(D·γ) + E·cos²γ)
    Y(θ, γ) = Y_z·F_Y(θ, γ)/F_Y(0, θ_s),  likewise x and y with x_z, y_z,

θ the view's zenith angle, γ its angle to the sun, θ_s the sun's zenith angle; A…E are
linear in T, Y_z (kcd/m²) and x_z, y_z are the zenith formulae of the paper's Appendix A.
The sun is the extraterrestrial beam times the spectral transmittances of the paper's
sunlight appendix (Rayleigh, Ångström aerosol, ozone, mixed gases, water vapour, after
Iqbal 1983). Everything here is numpy, vectorised over directions (..., 3).

Sources, and what was trusted where they disagree:

- Perez coefficients and zenith formulae: the paper, as transcribed identically by several
  independent reimplementations (e.g. a Rust and a TypeScript port, HLSL and GLSL shaders).
  Preetham's own reference code, as ported to Mitsuba 0.x (``src/luminaires/sky.cpp``) and
  A. Jaffer's slib ``daylight.scm``, has the same numbers with one more digit in A…E (0.17872
  vs 0.1787) and differs by one in the fifth decimal in a few chromaticity entries (0.00165
  vs 0.00166, 0.25885 vs 0.25886): < 1e-3 relative, the paper's values are used.
- Errata seen in reimplementations and avoided: the chromaticity rows multiply
  [θ_s³, θ_s², θ_s, 1] (highest power first; the reversed order gives x_z ≈ 0.06 for a sun
  at the zenith instead of ≈ 0.27); Y_z is in kcd/m² (×1000 to cd/m²; ports that treat it
  as cd/m² or normalise it away lose the absolute scale); one port has 0.00216 for 0.00166.
- Sun transmittance: the paper prints the air mass m inside the exponent of λ for Rayleigh
  and aerosol (λ^(−4.08·m)); the reference code, Mitsuba 0.x, LuxRender and Jaffer (who notes
  "paper and program disagree ... font-size typo in paper") multiply the optical depth by m
  (Beer–Lambert), as here. β = 0.04608365822050·T − 0.04586025928522 (the paper rounds to
  0.04608, 0.04586). Tables k_o, k_g, k_wa: ``data/preetham_sun_tables.csv``.

Choices of this implementation (documented in ``Preetham``'s description too):

- Turbidity: ``turbidity.turbidity`` of the Case's atmosphere over its whole columns, from the
  ground (the model describes the sky seen from there, whatever the observer's altitude): the T of
  its ``TurbidityAerosol`` when that is its only haze, otherwise the equivalent T = (τ_m + τ_h)/τ_m
  (Preetham's definition) of the vertical optical depths at 550 nm of the molecular (Rayleigh-phase)
  and the other scattering constituents. Several turbidity aerosols with different T are NotCovered.
- Covered: T in [2, 10] (the range of the fit), sun at or above the horizon, observer at most
  1 km above the ground (the model describes the sky seen from the ground; at 1 km the molecular
  column is 12 % thinner), and an Earth-like molecular column (τ_m(550 nm) within ±50 % of
  Earth's 0.0971). Otherwise NotCovered. View directions below the horizon give NaN (the model
  has no ground).
- spectral mode: Y (cd/m²) → radiometric XYZ = (x/y, 1, (1−x−y)/y)·Y/K_m (K_m = 683.002 lm/W)
  → linear Rec.709, the units of the spectral references.
- rgb mode: the spectrum is rebuilt from (x, y) with the CIE daylight basis, L(λ) ∝ S0 + M1·S1 +
  M2·S2 (as Preetham does), scaled so that its luminance is Y, averaged over a 10 nm band
  around each channel wavelength and divided by the ASTM G173 extraterrestrial irradiance
  averaged over the same band (sr⁻¹).
- Absolute scale: Y_z is Preetham's fit to his own simulation, lit by his own extraterrestrial
  sun (the reference code's radiance table over a 0.267° disc is within about 2 % of G173 in
  380–750 nm on average, 5–7 % off at some wavelengths). Nothing rescales it, so the scoring
  shows the model's absolute error as it is.
- Known weakness kept as is: with a low sun and low T the horizon's chromaticity leaves the
  Rec.709 gamut (x, y ≈ 0.46, 0.49 at T = 2, sun on the horizon; cf. Zotti, Wilkie & Purgathofer
  2007, "A Critical Review of the Preetham Skylight Model"), so some Rec.709 components are < 0.
"""

from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from skyref.atmosphere.models.base import SKY, SUN, require, unit_directions
from skyref.atmosphere.models.turbidity import aerosol_turbidities, vertical_depths_550
from skyref.atmosphere.models.turbidity import turbidity as atmosphere_turbidity
from skyref.atmosphere.spectrum import (K_M, SPECTRAL_WAVELENGTHS, band_edges, cie_xyz, solar_irradiance,
                                        xyz_to_rec709)
from skyref.errors import InputError

NAME = "preetham-1999"

TURBIDITY_RANGE = (2.0, 10.0)
"""Turbidities the model covers: the range its coefficients were fitted over (Preetham et al. 1999)."""

MAX_OBSERVER_ALTITUDE = 1000.0
"""Highest observer altitude (m) the model covers: it describes the sky seen from the ground."""

EARTH_MOLECULAR_DEPTH_550 = 0.0971
"""Vertical Rayleigh optical depth of Earth's sea-level atmosphere at 550 nm (Bodhaine et al. 1999, Eq. 30)."""

MOLECULAR_DEPTH_RANGE = (0.5 * EARTH_MOLECULAR_DEPTH_550, 1.5 * EARTH_MOLECULAR_DEPTH_550)
"""Molecular optical depths at 550 nm accepted as Earth-like (the model is a fit for Earth)."""

OZONE_CM = 0.35
"""l, ozone column (cm at NTP) of Preetham's sun (350 Dobson units)."""

WATER_VAPOUR_CM = 2.0
"""w, precipitable water vapour (cm) of Preetham's sun ("standard = 2" in the reference code)."""

ANGSTROM_ALPHA = 1.3
"""α, Ångström's wavelength exponent of Preetham's aerosol transmittance."""

RGB_BAND_NM = 10.0
"""Width (nm) of the band around each rgb wavelength over which rgb mode averages L(λ) and E(λ)."""

# Perez distribution coefficients (A, B, C, D, E), each (slope, intercept) of a line in T:
# Preetham, Shirley & Smits 1999, Appendix A (distribution coefficients for luminance Y and
# chromaticities x, y), cross-checked against several independent transcriptions.
PEREZ_LUMINANCE = ((0.1787, -1.4630), (-0.3554, 0.4275), (-0.0227, 5.3251), (0.1206, -2.5771), (-0.0670, 0.3703))
PEREZ_X = ((-0.0193, -0.2592), (-0.0665, 0.0008), (-0.0004, 0.2125), (-0.0641, -0.8989), (-0.0033, 0.0452))
PEREZ_Y = ((-0.0167, -0.2608), (-0.0950, 0.0092), (-0.0079, 0.2102), (-0.0441, -1.6537), (-0.0109, 0.0529))

# Zenith chromaticity, Preetham et al. 1999 Appendix A:
#   x_z = [T², T, 1] · ZENITH_X · [θ_s³, θ_s², θ_s, 1]ᵀ (θ_s in radians), likewise y_z.
ZENITH_X = ((0.00166, -0.00375, 0.00209, 0.0),
            (-0.02903, 0.06377, -0.03202, 0.00394),
            (0.11693, -0.21196, 0.06052, 0.25886))
ZENITH_Y = ((0.00275, -0.00610, 0.00317, 0.0),
            (-0.04214, 0.08970, -0.04153, 0.00516),
            (0.15346, -0.26756, 0.06670, 0.26688))

SUN_TABLES_FILE = Path(__file__).resolve().parent.parent / "data" / "preetham_sun_tables.csv"


# --- the sky ------------------------------------------------------------------------------

def perez_coefficients(turbidity: float) -> np.ndarray:
    """A…E (dimensionless), shape (3, 5): rows Y, x, y (Preetham et al. 1999, Appendix A).

    Parameters
    ----------
    turbidity : float
        Preetham's turbidity T.

    Returns
    -------
    numpy.ndarray
        Shape (3, 5).
    """
    table = np.array([PEREZ_LUMINANCE, PEREZ_X, PEREZ_Y])
    return table[..., 0] * float(turbidity) + table[..., 1]


def perez(coefficients: np.ndarray, cos_theta: np.ndarray, gamma: np.ndarray) -> np.ndarray:
    """F(θ, γ) = (1 + A e^(B/cos θ))(1 + C e^(Dγ) + E cos²γ) (Perez et al. 1993), dimensionless.

    ``coefficients`` are (A, B, C, D, E); ``cos_theta`` ≥ 0 (at cos θ = 0 the first factor is its
    limit 1 for B < 0, as for every T in the covered range); γ in radians.

    Parameters
    ----------
    coefficients : numpy.ndarray
        (A, B, C, D, E), shape (5,).
    cos_theta : numpy.ndarray
        Cosine of the view zenith angle, ≥ 0.
    gamma : numpy.ndarray
        Angle between the view and the sun (rad).

    Returns
    -------
    numpy.ndarray
        F, dimensionless.
    """
    a, b, c, d, e = coefficients
    cos_theta, gamma = np.asarray(cos_theta, dtype=float), np.asarray(gamma, dtype=float)
    with np.errstate(divide="ignore"):
        gradation = 1.0 + a * np.exp(b / cos_theta)
    return gradation * (1.0 + c * np.exp(d * gamma) + e * np.cos(gamma) ** 2)


def zenith_luminance(turbidity: float, sun_zenith: float) -> float:
    """Zenith luminance Y_z (cd/m²) (Preetham et al. 1999, Appendix A).

    1000 × [(4.0453 T − 4.9710) tan χ − 0.2155 T + 2.4192] kcd/m², χ = (4/9 − T/120)(π − 2θ_s) (Preetham et
    al. 1999, Appendix A).

    Parameters
    ----------
    turbidity : float
        Preetham's turbidity T.
    sun_zenith : float
        The sun's zenith angle θ_s (rad).

    Returns
    -------
    float
        Y_z (cd/m²).
    """
    t = float(turbidity)
    chi = (4.0 / 9.0 - t / 120.0) * (np.pi - 2.0 * float(sun_zenith))
    return 1000.0 * ((4.0453 * t - 4.9710) * np.tan(chi) - 0.2155 * t + 2.4192)


def zenith_chromaticity(turbidity: float, sun_zenith: float) -> tuple[float, float]:
    """(x_z, y_z), CIE 1931: [T², T, 1]·M·[θ_s³, θ_s², θ_s, 1]ᵀ (Preetham et al. 1999, Appendix A).

    Parameters
    ----------
    turbidity : float
        Preetham's turbidity T.
    sun_zenith : float
        The sun's zenith angle θ_s (rad).

    Returns
    -------
    x_z, y_z : float
        CIE 1931 chromaticity, dimensionless.
    """
    t, s = float(turbidity), float(sun_zenith)
    turbidities, angles = np.array([t * t, t, 1.0]), np.array([s ** 3, s ** 2, s, 1.0])
    return (float(turbidities @ np.array(ZENITH_X) @ angles), float(turbidities @ np.array(ZENITH_Y) @ angles))


def sky_xyY(turbidity: float, sun_zenith: float, cos_theta: np.ndarray, gamma: np.ndarray):
    """(x, y, Y) of the sky, Y in cd/m²: each zenith value × F(θ, γ)/F(0, θ_s).

    Parameters
    ----------
    turbidity : float
        Preetham's turbidity T.
    sun_zenith : float
        The sun's zenith angle θ_s (rad).
    cos_theta : numpy.ndarray
        Cosine of the view zenith angle, ≥ 0.
    gamma : numpy.ndarray
        Angle between the view and the sun (rad).

    Returns
    -------
    x, y : numpy.ndarray
        CIE 1931 chromaticity.
    Y : numpy.ndarray
        Luminance (cd/m²).
    """
    coefficients = perez_coefficients(turbidity)
    x_z, y_z = zenith_chromaticity(turbidity, sun_zenith)
    zenith = (zenith_luminance(turbidity, sun_zenith), x_z, y_z)
    Y, x, y = (value * perez(c, cos_theta, gamma) / perez(c, 1.0, sun_zenith)
               for value, c in zip(zenith, coefficients))
    return x, y, Y


# --- spectra from chromaticity (rgb mode) -------------------------------------------------

def daylight_m1_m2(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """M1, M2 of the CIE daylight basis for chromaticity (x, y), unrounded.

    CIE 15:2004 §3.1 (Preetham et al. 1999 use the same formulae):
    M1 = (−1.3515 − 1.7703x + 5.9114y)/M, M2 = (0.0300 − 31.4424x + 30.0717y)/M,
    M = 0.0241 + 0.2562x − 0.7341y.

    Parameters
    ----------
    x, y : numpy.ndarray
        CIE 1931 chromaticity, dimensionless.

    Returns
    -------
    m1, m2 : numpy.ndarray
        Dimensionless, the arguments' broadcast shape.
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    m = 0.0241 + 0.2562 * x - 0.7341 * y
    return (-1.3515 - 1.7703 * x + 5.9114 * y) / m, (0.0300 - 31.4424 * x + 30.0717 * y) / m


@cache
def _daylight_basis() -> tuple[np.ndarray, np.ndarray]:
    """S0, S1, S2 (relative, shape (3, m)) on their 5 nm wavelengths (nm, 300–830).

    colour-science's CIE daylight basis (CIE 15:2004 Table T.2), interpolated linearly between rows.
    """
    from colour.colorimetry import SDS_BASIS_FUNCTIONS_CIE_ILLUMINANT_D_SERIES as basis

    wavelengths = np.array(basis["S0"].wavelengths, dtype=float)
    values = np.array([basis[name].values for name in ("S0", "S1", "S2")], dtype=float)
    return wavelengths, values


def _interval_means(table_x: np.ndarray, table_y: np.ndarray, low, high) -> np.ndarray:
    """Means over [low, high] of the linear interpolants of the rows of ``table_y`` (k, m) on ``table_x`` (m,), exactly.

    Shape (k, n). The intervals must lie inside the table.
    """
    low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
    if np.any(low < table_x[0]) or np.any(high > table_x[-1]) or np.any(high <= low):
        raise InputError("wavelength", (float(np.min(low)), float(np.max(high))),
                         f"bands must lie inside {table_x[0]:g}–{table_x[-1]:g} nm")
    steps = 0.5 * (table_y[:, 1:] + table_y[:, :-1]) * np.diff(table_x)
    nodes = np.concatenate([np.zeros((len(table_y), 1)), np.cumsum(steps, axis=1)], axis=1)

    def integral(t):
        i = np.clip(np.searchsorted(table_x, t, side="right") - 1, 0, len(table_x) - 2)
        dt = t - table_x[i]
        slope = (table_y[:, i + 1] - table_y[:, i]) / (table_x[i + 1] - table_x[i])
        return nodes[:, i] + dt * (table_y[:, i] + 0.5 * slope * dt)

    return (integral(high) - integral(low)) / (high - low)


@cache
def _basis_luminance_weights() -> np.ndarray:
    """∫S_i ȳ dλ (nm) for S0, S1, S2 over 360–830 nm, shape (3,).

    Band sums on the 5 nm spectral grid, the same colour matching as ``spectrum.luminance``.
    """
    edges = band_edges(SPECTRAL_WAVELENGTHS)
    means = _interval_means(*_daylight_basis(), edges[:-1], edges[1:])
    return cie_xyz(means, SPECTRAL_WAVELENGTHS)[:, 1]


def daylight_spectral_radiance(x, y, luminance, band_low_nm, band_high_nm) -> np.ndarray:
    """CIE daylight spectral radiance L(λ) = k·(S0 + M1 S1 + M2 S2), averaged over bands.

    M1, M2 from (x, y) (``daylight_m1_m2``); k is chosen so that K_m ∫L ȳ dλ (over 360–830 nm) equals
    ``luminance``. Far from the daylight locus the spectrum can go negative.

    Parameters
    ----------
    x, y : array_like
        CIE 1931 chromaticity, dimensionless.
    luminance : array_like
        Luminance (cd/m²).
    band_low_nm, band_high_nm : array_like
        Band edges (nm), shape (n,).

    Returns
    -------
    numpy.ndarray
        L (W m⁻² sr⁻¹ nm⁻¹), shape broadcast(x, y, luminance) + (n,).
    """
    m1, m2 = daylight_m1_m2(x, y)
    means = _interval_means(*_daylight_basis(), band_low_nm, band_high_nm)
    weights = _basis_luminance_weights()
    scale = np.asarray(luminance, dtype=float) / (K_M * (weights[0] + m1 * weights[1] + m2 * weights[2]))
    return scale[..., None] * (means[0] + m1[..., None] * means[1] + m2[..., None] * means[2])


@cache
def _rgb_bands(wavelengths: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(band lows, band highs, G173 irradiance means (W m⁻² nm⁻¹)) of RGB_BAND_NM bands centred on each wavelength.

    ``solar_irradiance`` of centres (λ − b, λ, λ + b) has the middle band λ ± b/2.
    """
    centres = np.array(wavelengths)
    half = 0.5 * RGB_BAND_NM
    irradiance = np.array([solar_irradiance([c - RGB_BAND_NM, c, c + RGB_BAND_NM])[1] for c in centres])
    return centres - half, centres + half, irradiance


# --- the sun ------------------------------------------------------------------------------

def relative_air_mass(sun_zenith: float) -> float:
    """m = 1/(cos θ_s + 0.15 (93.885 − θ_s[°])^−1.253) (Kasten 1966), as in Preetham et al. 1999.

    Parameters
    ----------
    sun_zenith : float
        The sun's zenith angle θ_s (rad).

    Returns
    -------
    float
        m, dimensionless.
    """
    zenith = float(sun_zenith)
    return 1.0 / (np.cos(zenith) + 0.15 * (93.885 - np.degrees(zenith)) ** -1.253)


def angstrom_beta(turbidity: float) -> float:
    """Ångström's turbidity coefficient β = 0.04608365822050 T − 0.04586025928522.

    Preetham's reference code; the paper prints 0.04608 T − 0.04586.

    Parameters
    ----------
    turbidity : float
        Preetham's turbidity T, dimensionless.

    Returns
    -------
    float
        β, dimensionless.
    """
    return 0.04608365822050 * float(turbidity) - 0.04586025928522


@cache
def _sun_tables() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """{table name: (wavelengths (nm), values (cm⁻¹))} from ``data/preetham_sun_tables.csv``."""
    rows = [line.split(",") for line in SUN_TABLES_FILE.read_text().splitlines()
            if line and not line.startswith("#")][1:]
    tables = {}
    for name in ("k_o", "k_g", "k_wa"):
        wavelengths, values = (np.array([float(r[i]) for r in rows if r[0] == name]) for i in (1, 2))
        wavelengths.flags.writeable = values.flags.writeable = False
        tables[name] = (wavelengths, values)
    return tables


def _absorption(name: str, wavelength_nm: np.ndarray) -> np.ndarray:
    wavelengths, values = _sun_tables()[name]
    return np.interp(wavelength_nm, wavelengths, values, left=0.0, right=0.0)


def sun_spectral_transmittance(wavelength_nm, turbidity: float, sun_zenith: float,
                               ozone_cm: float = OZONE_CM, water_cm: float = WATER_VAPOUR_CM) -> np.ndarray:
    """Transmittance τ(λ) = τ_R τ_a τ_o τ_g τ_wa of the direct sun at the ground.

    Preetham et al. 1999, sunlight appendix, after Iqbal 1983. With λ in µm:

    τ_R  = exp(−0.008735 λ^−4.08 m)                      Rayleigh
    τ_a  = exp(−β λ^−α m), α = 1.3, β from T               aerosol (Ångström)
    τ_o  = exp(−k_o l m), l = ozone_cm                     ozone
    τ_g  = exp(−1.41 k_g m/(1 + 118.93 k_g m)^0.45)        mixed gases
    τ_wa = exp(−0.2385 k_wa w m/(1 + 20.07 k_wa w m)^0.45), w = water_cm   water vapour

    with m = ``relative_air_mass(sun_zenith)``.

    Parameters
    ----------
    wavelength_nm : array_like
        Wavelengths (nm).
    turbidity : float
        Preetham's turbidity T.
    sun_zenith : float
        The sun's zenith angle (rad).
    ozone_cm : float
        Ozone column l (cm at STP).
    water_cm : float
        Precipitable water w (cm).

    Returns
    -------
    numpy.ndarray
        τ, dimensionless in [0, 1], the shape of ``wavelength_nm``.
    """
    wavelength_nm = np.asarray(wavelength_nm, dtype=float)
    m = relative_air_mass(sun_zenith)
    micrometres = wavelength_nm / 1000.0
    k_o, k_g, k_wa = (_absorption(name, wavelength_nm) for name in ("k_o", "k_g", "k_wa"))
    depth = (0.008735 * micrometres ** -4.08 * m
             + angstrom_beta(turbidity) * micrometres ** -ANGSTROM_ALPHA * m
             + k_o * ozone_cm * m
             + 1.41 * k_g * m / (1.0 + 118.93 * k_g * m) ** 0.45
             + 0.2385 * k_wa * water_cm * m / (1.0 + 20.07 * k_wa * water_cm * m) ** 0.45)
    return np.exp(-depth)


def sun_band_transmittance(edges_nm, turbidity: float, sun_zenith: float) -> np.ndarray:
    """Means of ``sun_spectral_transmittance`` over the bands between consecutive ``edges_nm`` (n + 1,), shape (n,).

    Trapezoid on 0.1 nm nodes that include the edges and the table rows (the O2 and H2O bands are narrower
    than a 5 nm band).

    Parameters
    ----------
    edges_nm : array_like
        Band edges (nm), shape (n + 1,).
    turbidity : float
        Preetham's turbidity T.
    sun_zenith : float
        The sun's zenith angle θ_s (rad).

    Returns
    -------
    numpy.ndarray
        Dimensionless in [0, 1], shape (n,).
    """
    edges = np.asarray(edges_nm, dtype=float)
    table_nodes = np.concatenate([w for w, _ in _sun_tables().values()])
    nodes = np.union1d(np.union1d(edges, np.arange(edges[0], edges[-1], 0.1)),
                       table_nodes[(table_nodes > edges[0]) & (table_nodes < edges[-1])])
    values = sun_spectral_transmittance(nodes, turbidity, sun_zenith)
    cumulative = np.concatenate([[0.0], np.cumsum(0.5 * (values[1:] + values[:-1]) * np.diff(nodes))])
    return np.diff(cumulative[np.searchsorted(nodes, edges)]) / np.diff(edges)


# --- the model ----------------------------------------------------------------------------

DESCRIPTION = (
    "Preetham, Shirley & Smits 1999, 'A Practical Analytic Model for Daylight' (SIGGRAPH 99): "
    "Perez et al. 1993 distributions of luminance and CIE x, y with coefficients linear in "
    "turbidity, zenith Y_z (kcd/m², taken ×1000 to cd/m²), x_z, y_z from the paper's Appendix A, "
    "and the sun's spectral transmittance of its sunlight appendix (Rayleigh, Ångström aerosol with "
    "α = 1.3, β = 0.04608T − 0.04586, 0.35 cm ozone, mixed gases, 2 cm water vapour, Kasten air "
    "mass). Turbidity is the atmosphere's turbidity aerosol's when that is its only haze, otherwise "
    "(τ_m + τ_h)/τ_m of its vertical columns from the ground at 550 nm. Covers T in [2, 10], the sun "
    "at or above the horizon, observers up to 1 km and Earth-like molecular columns; the sky below "
    "the horizon is NaN (no ground). Spectral mode: xyY → XYZ/683.002 → linear Rec.709; rgb mode: "
    "spectrum rebuilt from x, y with the CIE daylight basis (as the paper does), 10 nm band means "
    "divided by the G173 sun's. The absolute scale is Preetham's own fit, made with his "
    "extraterrestrial sun, and is not adjusted.")


@dataclass(frozen=True)
class Preetham:
    """The Preetham 1999 sky and sun (see the module docstring for sources and choices)."""

    name: str = NAME
    description: str = DESCRIPTION
    capabilities: frozenset[str] = frozenset({SKY, SUN})

    def turbidity(self, case: Any) -> float:
        """Preetham's T for the Case (``turbidity.turbidity`` from the ground).

        Parameters
        ----------
        case : CaseLike
            The Case.

        Returns
        -------
        float
            T, dimensionless.

        Raises
        ------
        NotCovered
            When the model does not describe the Case.
        """
        require(self.name, case.sun_elevation >= 0.0,
                f"sun {np.degrees(case.sun_elevation):.3g}° below the horizon (the model is a daylight fit)")
        require(self.name, case.observer_altitude <= MAX_OBSERVER_ALTITUDE,
                f"observer at {case.observer_altitude:g} m; the model describes the sky from the ground "
                f"(up to {MAX_OBSERVER_ALTITUDE:g} m)")
        atmosphere = case.atmosphere
        molecular, _ = vertical_depths_550(atmosphere)
        low, high = MOLECULAR_DEPTH_RANGE
        require(self.name, low <= molecular <= high,
                f"molecular optical depth {molecular:.3g} at 550 nm is not Earth's ({EARTH_MOLECULAR_DEPTH_550} "
                f"± 50 %); the model is a fit for Earth")
        given = aerosol_turbidities(atmosphere)
        require(self.name, len(given) <= 1, f"several turbidity aerosols with different T {list(given)}")
        turbidity, _ = atmosphere_turbidity(atmosphere)
        require(self.name, TURBIDITY_RANGE[0] <= turbidity <= TURBIDITY_RANGE[1],
                f"turbidity {turbidity:.3g} outside the fitted range [{TURBIDITY_RANGE[0]:g}, {TURBIDITY_RANGE[1]:g}]")
        return turbidity

    def sky_xyY(self, case: Any, directions: np.ndarray):
        """(x, y, Y (cd/m²)) per direction (..., 3); NaN below the horizon and for NaN directions.

        Parameters
        ----------
        case : CaseLike
            The Case.
        directions : array_like
            Unit view vectors in the observer frame, shape (..., 3).

        Returns
        -------
        x, y : numpy.ndarray
            CIE 1931 chromaticity, shape (...).
        Y : numpy.ndarray
            Luminance (cd/m²), shape (...).

        Raises
        ------
        NotCovered
            When the model does not describe the Case.
        """
        turbidity = self.turbidity(case)
        directions = unit_directions(directions)
        sun = case.sun_direction
        cos_theta = directions[..., 2]
        cos_theta = np.where(cos_theta >= 0.0, np.abs(cos_theta), np.nan)  # below the horizon, NaN → NaN; −0 → +0
        gamma = np.arctan2(np.linalg.norm(np.cross(directions, sun), axis=-1), directions @ sun)
        return sky_xyY(turbidity, 0.5 * np.pi - case.sun_elevation, cos_theta, gamma)

    def sky_radiance(self, case: Any, directions: np.ndarray) -> np.ndarray:
        """Radiance (..., 3) in the Case's mode units (the README, "Radiometry").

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

        Raises
        ------
        NotCovered
            When the model does not describe the Case.
        """
        x, y, Y = self.sky_xyY(case, directions)
        if case.mode == "spectral":
            xyz = np.stack([x / y * Y, Y, (1.0 - x - y) / y * Y], axis=-1) / K_M
            return xyz_to_rec709(xyz)
        low, high, irradiance = _rgb_bands(tuple(float(w) for w in case.wavelengths))
        return daylight_spectral_radiance(x, y, Y, low, high) / irradiance

    def sun_transmittance(self, case: Any) -> np.ndarray:
        """(nλ,) transmittance of direct sunlight at ``case.wavelengths``.

        At the wavelengths in rgb mode, means over the spectral bands in spectral mode.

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
            When the model does not describe the Case.
        """
        turbidity = self.turbidity(case)
        zenith = 0.5 * np.pi - case.sun_elevation
        if case.mode == "rgb":
            return sun_spectral_transmittance(case.wavelengths, turbidity, zenith)
        return sun_band_transmittance(band_edges(case.wavelengths), turbidity, zenith)


MODEL = Preetham()
