"""Spectra and colour: wavelength grids, the solar spectrum, CIE XYZ and Rec.709.

Two radiometric modes:

``rgb``
    Channels R, G, B are radiance at :data:`RGB_WAVELENGTHS` (680, 550,
    440 nm) for a top-of-atmosphere solar spectral irradiance of 1 at that
    same wavelength, so their unit is W m⁻² sr⁻¹ nm⁻¹ per W m⁻² nm⁻¹ = sr⁻¹.
    They are not colours: no colour matching is applied, which keeps a
    real-time model's algorithmic error apart from spectral-to-RGB error.

``spectral``
    Spectral radiance L(λ) in W m⁻² sr⁻¹ nm⁻¹ for the ASTM G173-03
    extraterrestrial solar spectrum, on bands of :data:`SPECTRAL_WAVELENGTHS`,
    reduced to absolute CIE 1931 XYZ (W m⁻² sr⁻¹, colour-matching weighted),
    luminance (cd m⁻²) and linear Rec.709 RGB (same unit as XYZ).

Band convention: a grid of wavelengths is a list of band centres, and
:func:`band_edges` puts the edges halfway between neighbours. A spectral value
on the grid is the mean of the spectrum over its band, and integrals are band
sums Σ f̄ᵢ Δλᵢ. Tables (solar, colour matching functions) are averaged over
each band exactly, as integrals of their linear interpolants.

Mitsuba's ``hdrfilm`` in spectral mode stores relative XYZ, normalised so that
a flat unit spectrum has Y = 1. Ours is absolute: a flat unit spectral radiance
over 360–830 nm has Y = ∫ȳ dλ = :func:`cie_y_normalisation` ≈ 106.857 nm, so
``xyz_ours = cie_y_normalisation() · xyz_mitsuba`` for the same L(λ).
"""

from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike

from skyref.errors import InputError, positive

RGB_WAVELENGTHS = (680.0, 550.0, 440.0)
"""Wavelengths (nm) of the ``rgb`` mode's R, G, B channels, as real-time models use."""

VISIBLE_RANGE_NM = (360.0, 830.0)
"""Span (nm) of the CIE 1931 colour matching functions as tabulated by CIE 15."""

K_M = 683.002
"""Maximum luminous efficacy (lm W⁻¹) for photopic ȳ = V(λ) peaking at 555 nm.

The SI candela fixes 683 lm W⁻¹ at 540 THz (555.016 nm in standard air);
683 / V(555.016 nm) = 683.002 lm W⁻¹ at the V(λ) maximum (CIE 15:2004, §3.1).
"""

CMFS_NAME = "CIE 1931 2 Degree Standard Observer"
"""colour-science's name of the colour matching functions used (``colour.MSDS_CMFS``)."""


#: Slack (nm) in checking that a band width divides 470 nm: a width computed as 470/n, times n, may
#: miss 470 by rounding (37 × (470/37) = 470.00000000000006).
DIVIDES_SLACK_NM = 1e-9


def wavelength_grid(step_nm: float) -> np.ndarray:
    """Band centres (nm) of equal bands of width ``step_nm`` tiling 360–830 nm.

    The edges fall on 360, 360 + step, ..., 830, so band sums integrate exactly
    over the CIE range; ``step_nm`` must divide 470 nm.

    Parameters
    ----------
    step_nm : float
        Band width (nm), > 0, dividing 470 nm into at least 2 bands.

    Returns
    -------
    numpy.ndarray
        Band centres (nm), shape (470/step_nm,).

    Raises
    ------
    InputError
        If ``step_nm`` is not positive or does not divide 470 nm into at least 2 bands.
    """
    step = positive("step_nm", step_nm)
    low, high = VISIBLE_RANGE_NM
    count = round((high - low) / step)
    if count < 2 or not np.isclose(count * step, high - low, rtol=0.0, atol=DIVIDES_SLACK_NM):
        raise InputError("step_nm", step_nm, "must divide 470 nm into at least 2 bands")
    return low + step * (np.arange(count) + 0.5)


SPECTRAL_WAVELENGTHS = wavelength_grid(5.0)
"""Default ``spectral`` grid: 94 bands of 5 nm, centres 362.5–827.5 nm.

5 nm is the interval CIE 15:2004 (§7.2) recommends for colorimetric sums. With
the CMFs and the sun averaged exactly over each band, the G173 sun's
chromaticity differs from a 1 nm grid's by Δu′v′ ≈ 5e-6 and its Y by 3e-5
(10 nm bands: 4e-5 and 1e-4), far below a visible difference (Δu′v′ ~ 1e-3),
at 94 bands per pixel.
"""


def band_edges(wavelength_nm: ArrayLike) -> np.ndarray:
    """Edges (nm), shape (n + 1,), of the bands centred on ``wavelength_nm`` (n,).

    Inner edges lie halfway between neighbouring centres; the outer edges lie
    half the neighbouring spacing beyond the first and last centres.

    Parameters
    ----------
    wavelength_nm : array_like
        Band centres (nm), 1-D, at least 2, finite, > 0 and strictly increasing.

    Returns
    -------
    numpy.ndarray
        Edges (nm), shape (n + 1,).

    Raises
    ------
    InputError
        If ``wavelength_nm`` is not such a list of centres.
    """
    centres = _wavelengths(wavelength_nm)
    midpoints = 0.5 * (centres[1:] + centres[:-1])
    first = centres[0] - (midpoints[0] - centres[0])
    last = centres[-1] + (centres[-1] - midpoints[-1])
    return np.concatenate([[first], midpoints, [last]])


def band_widths(wavelength_nm: ArrayLike) -> np.ndarray:
    """Widths Δλᵢ (nm), shape (n,), of the bands centred on ``wavelength_nm``.

    Parameters
    ----------
    wavelength_nm : array_like
        Band centres (nm), 1-D, at least 2, finite, > 0 and strictly increasing.

    Returns
    -------
    numpy.ndarray
        Δλᵢ (nm), shape (n,).

    Raises
    ------
    InputError
        If ``wavelength_nm`` is not such a list of centres.
    """
    return np.diff(band_edges(wavelength_nm))


def solar_irradiance(wavelength_nm: ArrayLike) -> np.ndarray:
    """Extraterrestrial solar spectral irradiance E(λ) (W m⁻² nm⁻¹) at 1 au.

    ASTM G173-03 extraterrestrial column (Gueymard 2004 spectrum, via
    ``pvlib.spectrum.get_reference_spectra``), averaged over each band of
    ``wavelength_nm`` rather than sampled at the centre, so Σ Eᵢ Δλᵢ is the
    integral of the table over the bands. The table spans 280–4000 nm and
    integrates to 1347.9 W m⁻²; the rest of G173's 1366.1 W m⁻² solar constant
    lies outside that span. Bands reaching outside it raise InputError.

    Parameters
    ----------
    wavelength_nm : array_like
        Band centres (nm), 1-D, at least 2, finite, > 0 and strictly increasing.

    Returns
    -------
    numpy.ndarray
        Eᵢ, the band means of E (W m⁻² nm⁻¹), shape (n,).

    Raises
    ------
    InputError
        If ``wavelength_nm`` is not such a list of centres or a band reaches outside 280–4000 nm.
    """
    edges = band_edges(wavelength_nm)
    table_nm, table_e = _g173_extraterrestrial()
    if edges[0] < table_nm[0] or edges[-1] > table_nm[-1]:
        raise InputError(
            "wavelength_nm",
            wavelength_nm,
            f"bands {edges[0]:g}–{edges[-1]:g} nm reach outside the ASTM G173 table "
            f"({table_nm[0]:g}–{table_nm[-1]:g} nm)",
        )
    return _band_means(table_nm, table_e[:, None], edges)[:, 0]


def cie_xyz(spectral_radiance: ArrayLike, wavelength_nm: ArrayLike) -> np.ndarray:
    """CIE 1931 tristimulus values X, Y, Z (W m⁻² sr⁻¹, CMF-weighted), shape (..., 3).

    X = ∫ L(λ) x̄(λ) dλ (CIE 15:2004, eq. 7.1, without the normalising k), as
    the band sum Σ Lᵢ x̄ᵢ Δλᵢ with x̄ᵢ the CMF's mean over band i; likewise Y
    and Z. CMFs: colour-science's 1 nm CIE 1931 2° table, zero outside
    360–830 nm. ``spectral_radiance`` (W m⁻² sr⁻¹ nm⁻¹) has the spectral axis
    last, of the same length as ``wavelength_nm``.

    Parameters
    ----------
    spectral_radiance : array_like
        Band means Lᵢ of L(λ) (W m⁻² sr⁻¹ nm⁻¹), shape (..., n).
    wavelength_nm : array_like
        Band centres (nm), 1-D, at least 2, finite, > 0 and strictly increasing.

    Returns
    -------
    numpy.ndarray
        X, Y, Z (W m⁻² sr⁻¹), shape (..., 3).

    Raises
    ------
    InputError
        If ``wavelength_nm`` is not such a list of centres or the last axis of
        ``spectral_radiance`` does not have n values.
    """
    radiance = np.asarray(spectral_radiance, dtype=float)
    weights = _cmf_band_means(wavelength_nm) * band_widths(wavelength_nm)[:, None]
    if radiance.ndim == 0 or radiance.shape[-1] != weights.shape[0]:
        raise InputError(
            "spectral_radiance",
            radiance.shape,
            f"last axis must have one value per wavelength ({weights.shape[0]})",
        )
    return radiance @ weights


def luminance(spectral_radiance: ArrayLike, wavelength_nm: ArrayLike) -> np.ndarray:
    """Luminance Lv = K_m ∫ L(λ) ȳ(λ) dλ (cd m⁻²), shape (...,).

    K_m = 683.002 lm W⁻¹ (:data:`K_M`) with the CIE 1931 ȳ = V(λ)
    (CIE 15:2004, eq. 7.1 with k = K_m).

    Parameters
    ----------
    spectral_radiance : array_like
        Band means Lᵢ of L(λ) (W m⁻² sr⁻¹ nm⁻¹), shape (..., n).
    wavelength_nm : array_like
        Band centres (nm), 1-D, at least 2, finite, > 0 and strictly increasing.

    Returns
    -------
    numpy.ndarray
        Lv (cd m⁻²), shape (...,).

    Raises
    ------
    InputError
        As :func:`cie_xyz`.
    """
    return K_M * cie_xyz(spectral_radiance, wavelength_nm)[..., 1]


def cie_y_normalisation() -> float:
    """∫ȳ(λ) dλ over 360–830 nm (nm): Y of a flat unit spectrum, ≈ 106.857.

    Dividing our absolute XYZ by this gives Mitsuba ``hdrfilm``'s relative
    XYZ (flat unit spectrum → Y = 1).

    Returns
    -------
    float
        ∫ȳ dλ (nm), the trapezoid rule on the 1 nm CMF table.
    """
    table_nm, table_cmfs = _cmfs_table()
    return float(np.trapezoid(table_cmfs[:, 1], table_nm))


def xyz_to_rec709(xyz: ArrayLike) -> np.ndarray:
    """Linear Rec.709 (sRGB primaries, D65 white) RGB of CIE 1931 XYZ, shape (..., 3).

    colour-science's 'ITU-R BT.709' colourspace: its own D65 white, so no
    chromatic adaptation, and no transfer function. Out-of-gamut colours keep
    their negative components. Same unit as ``xyz``.

    Parameters
    ----------
    xyz : array_like
        CIE 1931 X, Y, Z, any unit, shape (..., 3).

    Returns
    -------
    numpy.ndarray
        Linear R, G, B, the unit of ``xyz``, shape (..., 3).

    Raises
    ------
    InputError
        If the last axis does not have length 3.
    """
    import colour  # imported here: colour-science takes a second to import

    return colour.XYZ_to_RGB(
        _triples("xyz", xyz),
        "ITU-R BT.709",
        illuminant=None,
        chromatic_adaptation_transform=None,
        apply_cctf_encoding=False,
    )


def rec709_to_xyz(rgb: ArrayLike) -> np.ndarray:
    """CIE 1931 XYZ of linear Rec.709 RGB, shape (..., 3); inverse of :func:`xyz_to_rec709`.

    Parameters
    ----------
    rgb : array_like
        Linear R, G, B, any unit, shape (..., 3).

    Returns
    -------
    numpy.ndarray
        X, Y, Z, the unit of ``rgb``, shape (..., 3).

    Raises
    ------
    InputError
        If the last axis does not have length 3.
    """
    import colour

    return colour.RGB_to_XYZ(
        _triples("rgb", rgb),
        "ITU-R BT.709",
        illuminant=None,
        chromatic_adaptation_transform=None,
        apply_cctf_decoding=False,
    )


def chromaticity_uv(xyz: ArrayLike) -> np.ndarray:
    """CIE 1976 UCS chromaticity (u′, v′), shape (..., 2); NaN where X + 15Y + 3Z = 0.

    u′ = 4X / (X + 15Y + 3Z), v′ = 9Y / (X + 15Y + 3Z) (CIE 15:2004, eq. 8.1).

    Parameters
    ----------
    xyz : array_like
        CIE 1931 X, Y, Z, any unit, shape (..., 3).

    Returns
    -------
    numpy.ndarray
        (u′, v′), dimensionless, shape (..., 2).

    Raises
    ------
    InputError
        If the last axis does not have length 3.
    """
    x, y, z = np.moveaxis(_triples("xyz", xyz), -1, 0)
    denominator = x + 15.0 * y + 3.0 * z
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = np.stack([4.0 * x, 9.0 * y], axis=-1) / denominator[..., None]
    return np.where(denominator[..., None] != 0.0, uv, np.nan)


def _wavelengths(wavelength_nm: ArrayLike) -> np.ndarray:
    """``wavelength_nm`` as a 1-D float array of at least 2 finite, increasing values (nm)."""
    centres = np.asarray(wavelength_nm, dtype=float)
    if centres.ndim != 1 or centres.size < 2:
        raise InputError("wavelength_nm", wavelength_nm, "must be a 1-D list of at least 2 wavelengths")
    if not np.all(np.isfinite(centres)) or np.any(centres <= 0.0):
        raise InputError("wavelength_nm", wavelength_nm, "must be finite and > 0")
    if np.any(np.diff(centres) <= 0.0):
        raise InputError("wavelength_nm", wavelength_nm, "must be strictly increasing")
    return centres


def _triples(field: str, values: ArrayLike) -> np.ndarray:
    """``values`` as a float array whose last axis has length 3."""
    array = np.asarray(values, dtype=float)
    if array.ndim == 0 or array.shape[-1] != 3:
        raise InputError(field, array.shape, "last axis must have length 3")
    return array


def _band_means(table_x: np.ndarray, table_y: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Mean over each band [edgesᵢ, edgesᵢ₊₁] of the linear interpolant of a table.

    ``table_y`` has shape (m, k) for k columns; the interpolant is zero outside
    ``table_x``. Result shape (n, k). Exact: the edges are inserted as nodes
    before the trapezoid cumulative integral.
    """
    nodes = np.union1d(table_x, edges)
    values = np.column_stack(
        [np.interp(nodes, table_x, column, left=0.0, right=0.0) for column in table_y.T]
    )
    steps = 0.5 * (values[1:] + values[:-1]) * np.diff(nodes)[:, None]
    cumulative = np.concatenate([np.zeros((1, values.shape[1])), np.cumsum(steps, axis=0)])
    at_edges = cumulative[np.searchsorted(nodes, edges)]
    return np.diff(at_edges, axis=0) / np.diff(edges)[:, None]


def _cmf_band_means(wavelength_nm: ArrayLike) -> np.ndarray:
    """Means of x̄, ȳ, z̄ (dimensionless) over the bands of ``wavelength_nm``, shape (n, 3)."""
    table_nm, table_cmfs = _cmfs_table()
    return _band_means(table_nm, table_cmfs, band_edges(wavelength_nm))


@lru_cache(maxsize=1)
def _g173_extraterrestrial() -> tuple[np.ndarray, np.ndarray]:
    """ASTM G173-03 table: wavelength (nm) and extraterrestrial E (W m⁻² nm⁻¹), read-only."""
    import pvlib  # imported here: pvlib takes a second to import

    table = pvlib.spectrum.get_reference_spectra(standard="ASTM G173-03")
    return _read_only(table.index.to_numpy(dtype=float)), _read_only(
        table["extraterrestrial"].to_numpy(dtype=float)
    )


@lru_cache(maxsize=1)
def _cmfs_table() -> tuple[np.ndarray, np.ndarray]:
    """CIE 1931 2° table: wavelength (nm), shape (m,), and x̄ȳz̄, shape (m, 3), read-only."""
    import colour

    cmfs = colour.MSDS_CMFS[CMFS_NAME]
    return _read_only(np.array(cmfs.wavelengths, dtype=float)), _read_only(
        np.array(cmfs.values, dtype=float)
    )


def _read_only(array: np.ndarray) -> np.ndarray:
    """``array`` marked read-only, so cached tables cannot be changed by callers."""
    array.flags.writeable = False
    return array
