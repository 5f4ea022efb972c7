"""A tone-mapped 8-bit PNG beside a reference EXR, for looking at, never for scoring.

The tone map, per pixel and channel c of the radiance L (mode's units):

1. negative values (out-of-gamut colour) are clipped to 0;
2. x_c = k·L_c with the exposure k (same units as 1/L);
3. Reinhard's curve, display value d_c = x_c / (1 + x_c), monotone, never > 1;
4. the sRGB transfer function, then rounding to 8 bits.

Unless given, k is chosen so that the 95th percentile of the Rec.709 luminance
Y = 0.2126 R + 0.7152 G + 0.0722 B, taken over the pixels with Y > 0 (black,
masked pixels do not count), ends at :data:`TARGET` (0.8 of full scale, sRGB
encoded) for a grey pixel; an image without a lit pixel gets k = 1. The result
does not depend on the radiance's overall scale.

A polarised reference also gets ``polarisation_preview``: the degree of linear polarisation of the
luminance-weighted Stokes vector as brightness and its angle as hue (``polarisation_path``).
"""


import os
from pathlib import Path

import numpy as np
from PIL import Image

from skyref.errors import InputError, positive
from skyref.files import atomic_output

#: Rec.709 luminance weights of linear R, G, B: Y = 0.2126 R + 0.7152 G + 0.0722 B.
LUMINANCE_WEIGHTS = np.array([0.2126, 0.7152, 0.0722])
#: The luminance percentile the automatic exposure places: a high one rather than the maximum,
#: so that a few very bright pixels do not darken the whole image.
PREVIEW_PERCENTILE = 95.0
#: Where that percentile ends for a grey pixel, sRGB encoded, as a fraction of full scale: below
#: 1, so that the brighter 5 % still show gradation on Reinhard's curve.
TARGET = 0.8


def preview_path(exr_path: str | os.PathLike) -> Path:
    """The preview PNG's path: the EXR's path with the suffix ``.png``.

    Parameters
    ----------
    exr_path : str or os.PathLike
        The reference EXR.

    Returns
    -------
    Path
        The PNG's path.
    """
    return Path(exr_path).with_suffix(".png")


def write_preview(path: str | os.PathLike, radiance: np.ndarray, exposure: float | None = None) -> float:
    """Write the tone-mapped radiance as an 8-bit RGB PNG, atomically.

    Parameters
    ----------
    path : str or os.PathLike
        The PNG to write.
    radiance : numpy.ndarray
        Linear RGB radiance in the mode's units, finite, shape (H, W, 3), H, W ≥ 1.
    exposure : float, optional
        The exposure k (1/radiance units), > 0; by default ``auto_exposure``.

    Returns
    -------
    float
        The exposure k used (1/radiance units).

    Raises
    ------
    InputError
        If the radiance is not a finite (H, W, 3) array or the exposure is not positive.
    """
    rgb = _radiance(radiance)
    k = auto_exposure(rgb) if exposure is None else positive("exposure", exposure)
    with atomic_output(Path(path), ".png") as temporary:
        Image.fromarray(tone_mapped(rgb, k)).save(temporary, format="PNG")
    return k


def auto_exposure(radiance: np.ndarray) -> float:
    """The exposure that puts the ``PREVIEW_PERCENTILE`` luminance of the lit pixels at ``TARGET`` after the tone map.

    Parameters
    ----------
    radiance : numpy.ndarray
        Linear RGB radiance, shape (H, W, 3).

    Returns
    -------
    float
        The exposure k (1/radiance units); 1 if no pixel is lit (Y > 0).
    """
    y = rgb_luminance(radiance)
    lit = y[y > 0]
    if lit.size == 0:
        return 1.0
    return float(reinhard_inverse(srgb_decoded(TARGET)) / np.percentile(lit, PREVIEW_PERCENTILE))


def tone_mapped(radiance: np.ndarray, exposure: float) -> np.ndarray:
    """The 8-bit sRGB image of radiance at an exposure (the tone map of the module docstring).

    Parameters
    ----------
    radiance : numpy.ndarray
        Linear RGB radiance, shape (H, W, 3).
    exposure : float
        The exposure k (1/radiance units).

    Returns
    -------
    numpy.ndarray
        The image, uint8, shape (H, W, 3).
    """
    display = reinhard(exposure * np.clip(radiance, 0.0, None))
    return np.round(255.0 * srgb_encoded(display)).astype(np.uint8)


def rgb_luminance(radiance: np.ndarray) -> np.ndarray:
    """Rec.709 luminance of linear RGB, negative channels clipped to 0.

    Parameters
    ----------
    radiance : numpy.ndarray
        Linear RGB, shape (H, W, 3).

    Returns
    -------
    numpy.ndarray
        Y in the radiance's units, shape (H, W).
    """
    return np.clip(radiance, 0.0, None) @ LUMINANCE_WEIGHTS


def reinhard(x: np.ndarray) -> np.ndarray:
    """Reinhard's curve x / (1 + x): [0, ∞) → [0, 1), monotone.

    Parameters
    ----------
    x : numpy.ndarray
        Exposed value, dimensionless, ≥ 0.

    Returns
    -------
    numpy.ndarray
        Display value, dimensionless in [0, 1).
    """
    return x / (1.0 + x)


def reinhard_inverse(d: float) -> float:
    """The x ≥ 0 with reinhard(x) = d: d / (1 − d).

    Parameters
    ----------
    d : float
        Display value, dimensionless in [0, 1).

    Returns
    -------
    float
        x, dimensionless, ≥ 0.
    """
    return d / (1.0 - d)


def srgb_encoded(linear: np.ndarray) -> np.ndarray:
    """The sRGB transfer function (IEC 61966-2-1): linear [0, 1] → encoded [0, 1].

    Parameters
    ----------
    linear : numpy.ndarray
        Linear value, dimensionless in [0, 1].

    Returns
    -------
    numpy.ndarray
        Encoded value, dimensionless in [0, 1].
    """
    return np.where(linear <= 0.0031308, 12.92 * linear,
                    1.055 * np.power(np.maximum(linear, 0.0031308), 1.0 / 2.4) - 0.055)


def srgb_decoded(encoded: float) -> float:
    """The inverse sRGB transfer function: encoded [0, 1] → linear [0, 1].

    Parameters
    ----------
    encoded : float
        Encoded value, dimensionless in [0, 1].

    Returns
    -------
    float
        Linear value, dimensionless in [0, 1].
    """
    return encoded / 12.92 if encoded <= 0.04045 else ((encoded + 0.055) / 1.055) ** 2.4


def _radiance(radiance: np.ndarray) -> np.ndarray:
    """``radiance`` as a float64 (H, W, 3) array, checked: H, W >= 1 and finite."""
    try:
        rgb = np.asarray(radiance, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("radiance", type(radiance).__name__, "must be an array of numbers") from None
    if rgb.ndim != 3 or rgb.shape[2] != 3 or 0 in rgb.shape:
        raise InputError("radiance", rgb.shape, "must have shape (H, W, 3) with H, W >= 1")
    if not np.isfinite(rgb).all():
        raise InputError("radiance", float(rgb[~np.isfinite(rgb)][0]), "must be finite")
    return rgb


def polarisation_path(exr_path: str | os.PathLike) -> Path:
    """The polarisation preview's path: the EXR's path with the suffix ``.polarisation.png``.

    Parameters
    ----------
    exr_path : str or os.PathLike
        The reference EXR.

    Returns
    -------
    Path
        The PNG's path.
    """
    return Path(exr_path).with_suffix(".polarisation.png")


def linear_polarisation(radiance: np.ndarray, q: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The degree and angle of linear polarisation of the luminance-weighted Stokes vector.

    (I, Q, U) = Σ_c w_c (R_c, Q_c, U_c), w the Rec.709 weights (``LUMINANCE_WEIGHTS``): the degree
    √(Q² + U²)/I clipped to [0, 1] (0 where I ≤ 0) and the angle ½ atan2(U, Q) from the reference "up"
    toward the image's left (``skyref.atmosphere.stokes``).

    Parameters
    ----------
    radiance : numpy.ndarray
        Intensity R, G, B (the mode's units), shape (H, W, 3).
    q, u : numpy.ndarray
        Stokes Q and U per channel, same units and shape.

    Returns
    -------
    tuple of numpy.ndarray
        (degree, dimensionless in [0, 1]; angle (rad) in (−π/2, π/2]), each shape (H, W).
    """
    i, q, u = (np.asarray(x, dtype=float) @ LUMINANCE_WEIGHTS for x in (radiance, q, u))
    with np.errstate(divide="ignore", invalid="ignore"):
        degree = np.where(i > 0, np.clip(np.hypot(q, u) / i, 0.0, 1.0), 0.0)
    return degree, 0.5 * np.arctan2(u, q)


def polarisation_image(radiance: np.ndarray, q: np.ndarray, u: np.ndarray) -> np.ndarray:
    """The degree and angle of linear polarisation as an 8-bit RGB image.

    Of the luminance-weighted Stokes vector (``linear_polarisation``): value (brightness) the degree,
    hue the angle from the reference "up" toward the image's left, 0° red, 60° green, 120° blue, back
    to red at 180° (``skyref.atmosphere.stokes``), saturation 1.

    Parameters
    ----------
    radiance : numpy.ndarray
        Intensity R, G, B (the mode's units), shape (H, W, 3).
    q, u : numpy.ndarray
        Stokes Q and U per channel, same units and shape.

    Returns
    -------
    numpy.ndarray
        uint8, shape (H, W, 3).
    """
    degree, angle = linear_polarisation(radiance, q, u)
    sector = 6 * np.mod(angle, np.pi) / np.pi     # hue in sixths of the circle
    # Saturated HSV → RGB: red falls from sector 1 to 2 and rises from 4 to 5; green peaks on
    # sectors 1–3, blue on 3–5.
    rgb = np.clip(np.stack([np.abs(sector - 3) - 1, 2 - np.abs(sector - 2), 2 - np.abs(sector - 4)], axis=-1),
                  0.0, 1.0)
    return np.round(255 * degree[..., None] * rgb).astype(np.uint8)


def write_polarisation_preview(path: str | os.PathLike, radiance: np.ndarray, q: np.ndarray, u: np.ndarray) -> None:
    """Write ``polarisation_image`` as a PNG, atomically.

    Parameters
    ----------
    path : str or os.PathLike
        The PNG to write.
    radiance, q, u : numpy.ndarray
        Intensity and Stokes Q, U per channel (the mode's units), shape (H, W, 3).
    """
    with atomic_output(Path(path), ".png") as temporary:
        Image.fromarray(polarisation_image(radiance, q, u)).save(temporary, format="PNG")
