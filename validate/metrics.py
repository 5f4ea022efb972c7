"""Noise-aware image metrics of a model image against a path-traced reference.

How far a model image is from a reference, and whether that distance is more than the
reference's own Monte Carlo noise.

Notation: ``m`` the model image, ``r`` the reference radiance, ``s`` the reference's
per-pixel standard error, all (H, W, 3) in the Case's units (``skyref.scenes.case.UNITS``:
sr⁻¹ per unit top-of-atmosphere irradiance in ``rgb`` mode, W m⁻² sr⁻¹ CIE-weighted in
``spectral`` mode); sums and means run over the pixels of a mask (``validate.masks``) and, where
written Σ_c, over the three channels. Every pixel weighs the same (no solid-angle weight):
the metrics describe the image as it is sampled.

Colour conventions
------------------
- ``spectral`` mode: the channels are linear Rec.709 RGB; XYZ = M·RGB with colour-science's
  'ITU-R BT.709' matrix (its D65 white), and Y is luminance up to the factor 683.002.
- ``rgb`` mode: the channels are radiance at 680/550/440 nm, not colours. By convention they
  are treated as if they were linear Rec.709 RGB: the same matrix gives a luminance-like
  Y = 0.2126 R + 0.7152 G + 0.0722 B and the XYZ used for u′v′, CIEDE2000 and FLIP. The
  numbers then rank models by a perceptual proxy, not by a true colour.

Metrics (over a mask)
---------------------
``rrmse``
    sqrt(Σ Σ_c (m − r)²) / sqrt(Σ Σ_c r²).
``mean_rel_err``, ``p95_rel_err``
    mean and 95th percentile of |Y_m − Y_r| / Y_r over the mask's *lit* pixels:
    Y_r > :data:`DARK_FRACTION` (1e-6) × the 95th percentile of Y_r over the main mask.
    Darker pixels (Y_r ≈ 0: night sky, a black ground) are excluded; ``details.rel_err_pixels``
    counts the pixels used.
``luminance_err``
    mean of (Y_m − Y_r) / Y_r over the lit pixels: the signed bias (+0.1 = 10 % too bright).
``delta_uv_mean``
    mean of the CIE 1976 chromaticity distance sqrt((u′_m − u′_r)² + (v′_m − v′_r)²) over the
    lit pixels where both chromaticities are defined (X + 15Y + 3Z > 0).
``delta_e2000_mean``
    mean CIEDE2000 over the mask, after one common exposure of both images: XYZ is divided
    by the 95th percentile of Y_r over the main mask (that Y maps to L* = 100, brighter pixels
    exceed 100), then XYZ → CIELAB with the D65 white (colour-science, CIE 1931 2°).
``flip_mean``
    HDR-FLIP (flip-evaluator, default 67 pixels per degree, automatic exposures from the
    reference) of the whole image as linear sRGB, negatives clipped to 0; pixels that are not
    valid are set to the reference in both images, so they add no error of their own (FLIP's
    spatial filters still see their neighbours); the FLIP map is averaged over the mask.

Noise floors (``noise_floor_<metric>``)
---------------------------------------
What the metric reads for a *perfect* model, whose only distance from the reference is the
reference's noise: the metric between ``r + s·ε`` and ``r``. Closed forms, to first order in
s/r, where one exists:

- ``rrmse``: sqrt(Σ Σ_c s²) / sqrt(Σ Σ_c r²), the root of the expected squared rrmse (exact);
  :func:`rrmse_noise_floor`, which the benchmarks report too.
- luminance metrics, with σ_Y = Σ_c w_c s_c the standard error of Y (w the Rec.709 Y weights;
  the channels' errors are correlated in a path tracer by an unknown amount, and this sum is
  the upper bound, so the floors are conservative) and t = σ_Y / Y_r per lit pixel:
  ``mean_rel_err``: sqrt(2/π)·mean(t) (the mean of |N(0, t)|);
  ``p95_rel_err``: the q with mean(P(|N(0, t)| ≤ q)) = 0.95 (95th percentile of the mixture);
  ``luminance_err``: sqrt(Σ t²) / n, the standard error of the bias (its expectation is 0).
- ``delta_uv_mean``, ``delta_e2000_mean``, ``flip_mean``: one realisation r + s·ε with ε ~
  N(0, 1) independent per pixel and channel, from a fixed seed (:data:`NOISE_SEED`), so
  scores are reproducible. Independent channels are the conservative choice for colour.

Significance (``significant_<metric>``)
---------------------------------------
- ``rrmse``: a test of H0 "m − r is the reference's noise": under H0 Σ Σ_c (m − r)² is a sum of
  s²·χ²₁ terms, approximated by c·χ²_ν with c = Σs⁴/Σs², ν = (Σs²)²/Σs⁴ (Satterthwaite);
  ``details.p_value_rrmse`` is its upper tail. Significant when p < :data:`SIGNIFICANCE_ALPHA` (1e-3)
  *and* rrmse > :data:`RRMSE_MARGIN` (1.1) × its noise floor: the margin covers a standard
  error that is itself estimated from a few passes.
- ``luminance_err``: |bias| > z·SE with z = 3.29 (two-sided α = 1e-3), SE its noise floor.
- every other metric: metric > :data:`SIGNIFICANCE_FACTOR` (2) × its noise floor.
With a noise-free reference (s = 0) any error above float round-off (:data:`ROUNDOFF`,
1e-9) is significant; a metric at or below it never is.

``resolvable`` is False when ``noise_floor_rrmse`` > :data:`MAX_NOISE_RRMSE` (5 %): the
reference is too noisy to tell models apart on that mask, and :func:`score` says so in its
``warnings``. A metric that cannot be computed is None, with the reason in ``undefined``.

The registry
------------
:data:`REGISTRY` holds one :class:`Metric` per metric: its name, description (with units),
value and noise-floor functions, significance rule (:data:`CHI2_TEST`, :data:`Z_TEST` or
:data:`FACTOR_RULE`), the direction of "worse", and whether the leaderboards and regression
checks use it. :func:`score`, :data:`METRICS`, ``leaderboard.MAIN_METRICS``/``AERIAL_METRICS``,
``regression.METRICS`` and the report's metric columns are derived from it: a new metric is one
entry there.
"""

import hashlib
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import optimize, special, stats

from skyref.atmosphere.models.base import negative_radiance, rec709_to_xyz_matrix
from skyref.errors import InputError
from skyref.scenes.case import MODES
from skyref.validate import masks as masks_module

DARK_FRACTION = 1.0e-6
"""Pixels with Y_r ≤ this × the 95th percentile of Y_r over the main mask are left out of the
relative (luminance and chromaticity) errors."""

EXPOSURE_PERCENTILE = 95.0
"""Percentile of the reference's Y (main mask) that maps to L* = 100 for CIEDE2000."""

SIGNIFICANCE_ALPHA = 1.0e-3
"""Level of the tests behind ``significant_rrmse`` and ``significant_luminance_err``."""

RRMSE_MARGIN = 1.1
"""``significant_rrmse`` also needs rrmse > this × its noise floor."""

SIGNIFICANCE_FACTOR = 2.0
"""Metrics without a test are significant when above this × their noise floor."""

MAX_NOISE_RRMSE = 0.05
"""A mask whose ``noise_floor_rrmse`` exceeds this is not ``resolvable``."""

ROUNDOFF = 1.0e-9
"""A metric at or below this is float round-off, never significant (all metrics are ≳ 1e-4 when real)."""

NOISE_SEED = 0x5C7EF
"""Seed of the noise realisation behind the realised noise floors."""

AERIAL_PARTS = {"final": "the final image on the surface pixels",
                "transmittance": "the transmittance on the surface pixels",
                "inscatter": "the in-scattering on the surface pixels"}
"""The parts of an aerial Case's score (``leaderboard.aerial_metrics``), in the aerial leaderboard's
column order, and what each scores."""

WORSE = ("larger", "magnitude")
"""How a metric gets worse: as it grows, or as its magnitude grows (a signed bias)."""


class Undefined(Exception):
    """A metric cannot be computed on a mask; its message is the reason (``undefined``)."""


@dataclass(frozen=True)
class Significance:
    """How a metric is judged significant against the reference's noise.

    ``decide(images, mask, value, floor)`` → (significant, p-value or None); with ``p_value`` the block
    reports the p-value as ``details.p_value_<metric>``.
    """

    decide: Callable[["Images", np.ndarray, float, float], tuple[bool, float | None]]
    p_value: bool = False


@dataclass(frozen=True)
class Metric:
    """One metric of :func:`score`.

    Everything the scoring, the leaderboards, regression checks, the report and the scores JSON know
    of it (:data:`REGISTRY`).

    ``value(images, mask)`` computes it from an :class:`Images` over a mask (raising
    :class:`Undefined` with the reason where it cannot); ``floor(images, mask)`` its noise floor,
    computed only where the value is defined (None when it cannot be); ``significance`` the rule of
    ``significant_<name>``; ``worse`` one of :data:`WORSE`; ``leaderboard`` whether it is a column of
    the sky leaderboard (and of each Case's metrics table), ``regression`` whether ``--baseline``
    checks it, ``aerial`` the parts of :data:`AERIAL_PARTS` whose version of it is a column of the
    aerial leaderboard (``final_<name>``, ...).
    """

    name: str
    description: str
    value: Callable[["Images", np.ndarray], float]
    floor: Callable[["Images", np.ndarray], float | None]
    significance: Significance
    worse: str = "larger"
    leaderboard: bool = False
    regression: bool = False
    aerial: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        """Check ``worse`` and ``aerial`` (ValueError when they name an unknown rule or part)."""
        if self.worse not in WORSE:
            raise ValueError(f"metric {self.name}: worse must be one of {WORSE}, not {self.worse!r}")
        if not set(self.aerial) <= set(AERIAL_PARTS):
            raise ValueError(f"metric {self.name}: aerial parts {self.aerial} not all in {tuple(AERIAL_PARTS)}")

    def badness(self, value: float) -> float:
        """``value`` on the scale where larger is worse: itself, or its magnitude.

        Parameters
        ----------
        value : float
            A value of this metric, in its units.

        Returns
        -------
        float
            ``value`` if :attr:`worse` is "larger", ``abs(value)`` if it is "magnitude".
        """
        return abs(value) if self.worse == "magnitude" else value


def check_model_image(image: Any, reference_radiance: Any, mode: str, valid: Any) -> np.ndarray:
    """The model image as float64 (H, W, 3), checked against its reference.

    It must have the reference's shape (H, W, 3) and be finite on every valid pixel; in
    ``rgb`` mode no channel of a valid pixel may be negative; in ``spectral`` mode no valid
    pixel may have a negative X, Y or Z (a non-negative spectrum never has: the colour
    matching functions are ≥ 0), beyond a round-off tolerance of
    ``atmosphere.models.base.NEGATIVE_TOLERANCE`` × (|R| + |G| + |B|) (``negative_radiance``, the
    rule a model's output is held to). Negative Rec.709 components alone are allowed (out-of-gamut
    colours). Pixels that are not valid are not checked (NaN is the usual value there).

    Parameters
    ----------
    image : array_like
        The model image, (H, W, 3) in the mode's units (``skyref.scenes.case.UNITS``).
    reference_radiance : array_like
        The reference radiance, (H, W, 3), same units.
    mode : str
        "rgb" or "spectral".
    valid : numpy.ndarray
        (H, W) bool, the pixels that are checked.

    Returns
    -------
    numpy.ndarray
        The model image as float64, (H, W, 3).

    Raises
    ------
    InputError
        If the mode is unknown, a shape is wrong, ``valid`` is not bool, or a valid pixel is not
        finite or negative (as above), naming the first such pixel.
    """
    _check_mode(mode)
    reference = np.asarray(reference_radiance)
    if reference.ndim != 3 or reference.shape[2] != 3:
        raise InputError("reference radiance", reference.shape, "must have shape (H, W, 3)")
    try:
        model = np.array(image, dtype=float)
    except (TypeError, ValueError):
        raise InputError("model image", type(image).__name__, "must be an array of numbers") from None
    if model.shape != reference.shape:
        raise InputError("model image", model.shape, f"must have the reference's shape {reference.shape}")
    valid = _check_valid(valid, reference.shape[:2])
    not_finite = valid & ~np.all(np.isfinite(model), axis=-1)
    if not_finite.any():
        row, col = np.argwhere(not_finite)[0]
        raise InputError("model image", model[row, col].tolist(),
                         f"NaN or inf on valid pixel (row {row}, column {col}); "
                         f"{int(not_finite.sum())} valid pixels are not finite")
    negative = valid & negative_radiance(model, mode)
    what = "negative radiance" if mode == "rgb" else "negative CIE X, Y or Z (no spectrum has them)"
    if negative.any():
        row, col = np.argwhere(negative)[0]
        raise InputError("model image", model[row, col].tolist(),
                         f"{what} on valid pixel (row {row}, column {col}); "
                         f"{int(negative.sum())} valid pixels are negative")
    return model


def score(model_image: Any, reference_radiance: Any, reference_stderr: Any, directions: Any,
          valid: Any, sun_direction: Any, mode: str, depth: Any = None, *,
          flip: bool = True, seed: int = NOISE_SEED) -> dict[str, Any]:
    """Every metric of a model image against its reference, with noise floors and significance.

    The formulas and rules are in the module docstring.

    Parameters
    ----------
    model_image : array_like
        The model image, (H, W, 3) in the mode's units (``skyref.scenes.case.UNITS``).
    reference_radiance : array_like
        The reference radiance r, (H, W, 3), same units.
    reference_stderr : array_like
        The reference's per-pixel standard error s, (H, W, 3), same units, ≥ 0.
    directions : array_like
        (H, W, 3) unit view directions (observer frame), NaN where not a pixel.
    valid : array_like
        (H, W) bool, the scored pixels.
    sun_direction : array_like
        (3,) unit vector toward the sun (observer frame).
    mode : str
        "rgb" or "spectral".
    depth : array_like or None
        (H, W) distance to the surface (m, +inf: no surface) for aerial references, else None.
    flip : bool
        False skips FLIP (its values are then None).
    seed : int
        Seed of the noise realisation behind the realised noise floors.

    Returns
    -------
    dict
        JSON-serialisable: the main mask's block at the top level (mask ``sky`` for
        a sky reference, ``all`` for an aerial one, named under ``mask``), ``warnings`` (list of
        str), and ``by_mask`` {mask name: block} for every mask of ``validate.masks.masks``, the
        main one included. A block holds each metric of :data:`REGISTRY` (in its order),
        ``noise_floor_<metric>``, ``significant_<metric>``, ``resolvable``, ``undefined`` ({metric:
        reason} for each metric that is None) and ``details`` ({``pixels``, ``rel_err_pixels``,
        ``p_value_<metric>`` for each metric whose test has one (``p_value_rrmse``), ``exposure_y``,
        ``dark_threshold_y``}; kept in a sub-dict so that the only numbers at a
        block's top level are metrics and noise floors).

    Raises
    ------
    InputError
        If an input has the wrong shape or type, the mode is unknown, the model image fails
        :func:`check_model_image`, or the reference is not finite or has a negative standard error
        on a valid pixel.
    """
    _check_mode(mode)
    model = check_model_image(model_image, reference_radiance, mode, valid)
    reference, stderr = _check_reference(reference_radiance, reference_stderr, valid)
    directions, valid = masks_module.check_geometry(directions, valid)
    if directions.shape != reference.shape:
        raise InputError("directions", directions.shape, f"must have the reference's shape {reference.shape}")
    all_masks = masks_module.masks(directions, sun_direction, valid, depth)
    main_name = masks_module.main_mask_name(depth)
    scored = all_masks["all"]

    # Whole images, with every pixel that is not scored set to the reference (and its
    # error to 0), so no NaN travels and FLIP sees no difference there.
    model = np.where(scored[..., None], model, reference)
    stderr = np.where(scored[..., None], stderr, 0.0)
    noise = reference + stderr * np.random.default_rng(seed).standard_normal(reference.shape)
    images = Images(model, reference, stderr, noise, all_masks[main_name], flip)

    warnings = list(images.warnings)
    by_mask = {name: _block(images, mask) for name, mask in all_masks.items()}
    for name, block in by_mask.items():
        if block["details"]["pixels"] and not block["resolvable"]:
            floor = block["noise_floor_rrmse"]
            if floor is None:
                warnings.append(f"mask {name!r}: the reference is zero there, so rrmse and its noise "
                                "floor are undefined")
            else:
                warnings.append(f"mask {name!r}: the reference is too noisy to resolve the metrics "
                                f"(noise_floor_rrmse = {floor:.3g} > {MAX_NOISE_RRMSE:g})")
    if not by_mask[main_name]["details"]["pixels"]:
        warnings.append(f"main mask {main_name!r} is empty: no metric is defined")
    return {"mask": main_name, **by_mask[main_name], "warnings": warnings, "by_mask": by_mask}


class Images:
    """Per-pixel quantities of the whole image, computed once and averaged over each mask.

    The metrics of :data:`REGISTRY` read them: ``model``, ``reference``, ``stderr``, (H, W, 3) in the mode's units
    (the reference and a zero stderr on the pixels not scored); ``y_m``, ``y_r``, ``sigma_y`` (H, W)
    the luminance-like Y of model and reference and the standard error of Y_r; ``lit`` (H, W) bool
    (Y_r > ``dark_threshold_y``); ``exposure_y`` the Y that maps to L* = 100; ``delta_uv``,
    ``delta_e``, ``flip`` (H, W) the per-pixel Δu′v′ (NaN where undefined), CIEDE2000 and FLIP maps,
    each with its ``*_noise`` map of the noise realisation (``delta_e``, ``flip`` None with their
    ``*_reason`` when not computed).
    """

    def __init__(self, model, reference, stderr, noise, main_mask, flip):
        self.warnings: list[str] = []
        self.model, self.reference, self.stderr = model, reference, stderr
        matrix = rec709_to_xyz_matrix()
        weights = matrix[1]
        xyz_m, xyz_r, xyz_n = model @ matrix.T, reference @ matrix.T, noise @ matrix.T
        self.y_m, self.y_r = xyz_m[..., 1], xyz_r[..., 1]
        self.sigma_y = stderr @ weights
        y_main = self.y_r[main_mask]
        scale = float(np.percentile(y_main, EXPOSURE_PERCENTILE)) if y_main.size else 0.0
        self.exposure_y = scale
        self.dark_threshold_y = max(DARK_FRACTION * scale, 0.0)
        self.lit = self.y_r > self.dark_threshold_y
        uv_m, uv_r, uv_n = (_chromaticity(x) for x in (xyz_m, xyz_r, xyz_n))
        self.delta_uv = np.linalg.norm(uv_m - uv_r, axis=-1)  # NaN where undefined
        self.delta_uv_noise = np.linalg.norm(uv_n - uv_r, axis=-1)
        if scale > 0.0:
            self.delta_e = delta_e2000(xyz_m / scale, xyz_r / scale)
            self.delta_e_noise = delta_e2000(xyz_n / scale, xyz_r / scale)
            self.delta_e_reason = None
        else:
            self.delta_e = self.delta_e_noise = None
            self.delta_e_reason = "the reference is black on the main mask (no exposure)"
        self.flip = self.flip_noise = None
        self.flip_reason = None if flip else "FLIP not requested"
        if flip:
            self.flip = _flip_map(reference, model)
            self.flip_noise = _cached_noise_flip_map(reference, noise)


def _block(images: Images, mask: np.ndarray) -> dict[str, Any]:
    """Metrics, noise floors and significance over one mask (see the module docstring)."""
    details: dict[str, Any] = {"pixels": int(mask.sum()), "rel_err_pixels": int((mask & images.lit).sum())}
    details |= {f"p_value_{metric.name}": None for metric in REGISTRY if metric.significance.p_value}
    details |= {"exposure_y": images.exposure_y, "dark_threshold_y": images.dark_threshold_y}
    names = [metric.name for metric in REGISTRY]
    values: dict[str, float | None] = dict.fromkeys(names)
    floors: dict[str, float | None] = dict.fromkeys(names)
    significant: dict[str, bool | None] = dict.fromkeys(names)
    undefined: dict[str, str] = {}
    for metric in REGISTRY:
        if not details["pixels"]:
            undefined[metric.name] = "empty mask"
            continue
        try:
            value = values[metric.name] = metric.value(images, mask)
        except Undefined as reason:
            undefined[metric.name] = str(reason)
            continue
        floor = floors[metric.name] = metric.floor(images, mask)
        if floor is not None:
            significant[metric.name], p_value = metric.significance.decide(images, mask, value, floor)
            if metric.significance.p_value:
                details[f"p_value_{metric.name}"] = p_value
    block: dict[str, Any] = dict(values)
    block |= {f"noise_floor_{name}": floors[name] for name in names}
    block |= {f"significant_{name}": significant[name] for name in names}
    floor = floors["rrmse"]
    block["resolvable"] = bool(floor is not None and floor <= MAX_NOISE_RRMSE)
    block["undefined"] = undefined
    block["details"] = details
    return block


# --- the metrics: value and noise floor of each over a mask ----------------------------------

def rrmse_noise_floor(radiance: Any, stderr: Any, mask: Any) -> float:
    """Relative noise floor of a reference over a mask: the rrmse of a perfect model.

    sqrt(Σ Σ_c s²) / sqrt(Σ Σ_c r²) over the mask's pixels and every channel, the root of the
    expected squared rrmse between ``r + s·ε`` (ε ~ N(0, 1) per pixel and channel) and ``r``
    (exact, not a first-order approximation). It counts only the reference's noise: the model image
    is taken as noise-free. The ``rrmse`` metric's ``noise_floor_rrmse`` is this function, and the
    benchmarks (``benchmarks/hard_skies.py``, ``benchmarks/suite_cost.py``) report it, so they
    print exactly what the scores use.

    Parameters
    ----------
    radiance : array_like
        The reference radiance r, (H, W, 3) in the Case's units (``skyref.scenes.case.UNITS``).
    stderr : array_like
        The reference's per-pixel standard error s, (H, W, 3), same units.
    mask : array_like
        (H, W) bool, the pixels summed over.

    Returns
    -------
    float
        The noise floor, dimensionless (a fraction, like rrmse); +inf where Σ r² = 0 < Σ s², NaN
        where both are 0 (an empty mask or a black, noise-free reference).
    """
    radiance2 = np.sum(np.asarray(radiance, dtype=float)[mask] ** 2)
    variance = np.sum(np.asarray(stderr, dtype=float)[mask] ** 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        return float(np.sqrt(np.float64(variance) / np.float64(radiance2)))


def _rrmse_sums(images: Images, mask: np.ndarray) -> tuple[float, float, np.ndarray]:
    """(Σ Σ_c (m − r)², Σ Σ_c r², s² per pixel and channel) over the mask."""
    error2 = float(np.sum((images.model[mask] - images.reference[mask]) ** 2))
    reference2 = float(np.sum(images.reference[mask] ** 2))
    return error2, reference2, images.stderr[mask] ** 2


def _rrmse(images: Images, mask: np.ndarray) -> float:
    """Relative RMS error over the mask; Undefined where the reference is zero on it."""
    error2, reference2, _ = _rrmse_sums(images, mask)
    if reference2 <= 0.0:
        raise Undefined("the reference is zero on the mask")
    return math.sqrt(error2 / reference2)


def _rrmse_floor(images: Images, mask: np.ndarray) -> float:
    """Noise floor of rrmse over the mask: :func:`rrmse_noise_floor` of the reference."""
    return rrmse_noise_floor(images.reference, images.stderr, mask)


def _relative_luminance(images: Images, mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """((Y_m − Y_r) / Y_r, σ_Y / Y_r) on the mask's lit pixels; Undefined if none is lit."""
    lit = mask & images.lit
    if not lit.any():
        raise Undefined(f"no pixel with reference Y above {DARK_FRACTION:g} × its 95th percentile")
    y_r = images.y_r[lit]
    return (images.y_m[lit] - y_r) / y_r, images.sigma_y[lit] / y_r


def _mean_rel_err(images: Images, mask: np.ndarray) -> float:
    return float(np.mean(np.abs(_relative_luminance(images, mask)[0])))


def _mean_rel_err_floor(images: Images, mask: np.ndarray) -> float:
    return float(math.sqrt(2.0 / math.pi) * np.mean(_relative_luminance(images, mask)[1]))


def _p95_rel_err(images: Images, mask: np.ndarray) -> float:
    return float(np.percentile(np.abs(_relative_luminance(images, mask)[0]), 95.0))


def _p95_rel_err_floor(images: Images, mask: np.ndarray) -> float:
    return _half_normal_mixture_quantile(_relative_luminance(images, mask)[1], 0.95)


def _luminance_err(images: Images, mask: np.ndarray) -> float:
    return float(np.mean(_relative_luminance(images, mask)[0]))


def _luminance_err_floor(images: Images, mask: np.ndarray) -> float:
    spread = _relative_luminance(images, mask)[1]
    return float(math.sqrt(np.sum(spread**2)) / spread.size)


def _delta_uv_mean(images: Images, mask: np.ndarray) -> float:
    usable = mask & images.lit & np.isfinite(images.delta_uv)
    if not usable.any():
        raise Undefined("no lit pixel with a defined chromaticity in both images")
    return float(np.mean(images.delta_uv[usable]))


def _delta_uv_mean_floor(images: Images, mask: np.ndarray) -> float | None:
    noisy = mask & images.lit & np.isfinite(images.delta_uv_noise)
    return float(np.mean(images.delta_uv_noise[noisy])) if noisy.any() else None


def _map_mean(error_map: np.ndarray | None, reason: str | None, mask: np.ndarray) -> float:
    """Mean of a per-pixel map over the mask; Undefined(``reason``) without a map."""
    if error_map is None:
        raise Undefined(reason)
    return float(np.mean(error_map[mask]))


def _delta_e2000_mean(images: Images, mask: np.ndarray) -> float:
    return _map_mean(images.delta_e, images.delta_e_reason, mask)


def _delta_e2000_mean_floor(images: Images, mask: np.ndarray) -> float:
    return _map_mean(images.delta_e_noise, images.delta_e_reason, mask)


def _flip_mean(images: Images, mask: np.ndarray) -> float:
    return _map_mean(images.flip, images.flip_reason, mask)


def _flip_mean_floor(images: Images, mask: np.ndarray) -> float:
    return _map_mean(images.flip_noise, images.flip_reason, mask)


# --- significance ------------------------------------------------------------------------

def _chi2_test(images: Images, mask: np.ndarray, value: float, floor: float) -> tuple[bool, float]:
    """rrmse's Satterthwaite χ² test of "m − r is the reference's noise", and the rrmse margin."""
    error2, _, variances = _rrmse_sums(images, mask)
    variance = float(np.sum(variances))
    if variance > 0.0:
        fourth = float(np.sum(variances**2))
        scale, dof = fourth / variance, variance**2 / fourth
        p_value = float(stats.chi2.sf(error2 / scale, dof))
    else:
        p_value = 0.0 if error2 > 0.0 else 1.0
    return bool(p_value < SIGNIFICANCE_ALPHA and value > max(RRMSE_MARGIN * floor, ROUNDOFF)), p_value


def _z_test(images: Images, mask: np.ndarray, value: float, floor: float) -> tuple[bool, None]:
    """A signed bias against its standard error ``floor``, two-sided at :data:`SIGNIFICANCE_ALPHA`."""
    z = float(stats.norm.isf(SIGNIFICANCE_ALPHA / 2.0))
    return bool(abs(value) > max(z * floor, ROUNDOFF)), None


def _factor_rule(images: Images, mask: np.ndarray, value: float, floor: float) -> tuple[bool, None]:
    """Above :data:`SIGNIFICANCE_FACTOR` × the noise floor."""
    return bool(value > max(SIGNIFICANCE_FACTOR * floor, ROUNDOFF)), None


CHI2_TEST = Significance(_chi2_test, p_value=True)
Z_TEST = Significance(_z_test)
FACTOR_RULE = Significance(_factor_rule)

REGISTRY: tuple[Metric, ...] = (
    Metric("rrmse", "relative RMS error over pixels and channels, √ΣΣ_c(m−r)² / √ΣΣ_c r² (fraction)",
           _rrmse, _rrmse_floor, CHI2_TEST, leaderboard=True, regression=True,
           aerial=("final", "transmittance", "inscatter")),
    Metric("mean_rel_err", "mean relative luminance error |Y_m−Y_r| / Y_r over the lit pixels (fraction)",
           _mean_rel_err, _mean_rel_err_floor, FACTOR_RULE, leaderboard=True, regression=True,
           aerial=("final", "inscatter")),
    Metric("p95_rel_err", "95th percentile of |Y_m−Y_r| / Y_r over the lit pixels (fraction)",
           _p95_rel_err, _p95_rel_err_floor, FACTOR_RULE, leaderboard=True, regression=True),
    Metric("luminance_err", "mean signed luminance error (Y_m−Y_r) / Y_r over the lit pixels (fraction, "
           "+ = too bright)", _luminance_err, _luminance_err_floor, Z_TEST, worse="magnitude"),
    Metric("delta_uv_mean", "mean CIE 1976 chromaticity distance Δu′v′ over the lit pixels (u′v′ units)",
           _delta_uv_mean, _delta_uv_mean_floor, FACTOR_RULE),
    Metric("delta_e2000_mean", "mean CIEDE2000 colour difference after one common exposure (ΔE₀₀)",
           _delta_e2000_mean, _delta_e2000_mean_floor, FACTOR_RULE, leaderboard=True, regression=True),
    Metric("flip_mean", "mean HDR-FLIP error of the image (0 identical … 1)",
           _flip_mean, _flip_mean_floor, FACTOR_RULE, leaderboard=True, regression=True),
)
"""Every metric :func:`score` reports, in the order of its output: a new metric is one entry here."""

METRICS = tuple(metric.name for metric in REGISTRY)
"""Every metric :func:`score` reports, each with ``noise_floor_<metric>`` and ``significant_<metric>``
(derived from :data:`REGISTRY`)."""


def _half_normal_mixture_quantile(spread: np.ndarray, level: float) -> float:
    """q with mean_i P(|N(0, spread_i)| ≤ q) = level: a quantile of the mixture of half-normals."""
    spread = np.asarray(spread, dtype=float)
    zero = spread <= 0.0
    if np.mean(zero) >= level:
        return 0.0
    positive = spread[~zero]
    weight = 1.0 / spread.size

    def excess(q: float) -> float:
        return weight * (np.sum(zero) + np.sum(special.erf(q / (positive * math.sqrt(2.0))))) - level

    high = 4.0 * float(positive.max())  # P(|N(0, t)| ≤ 4t) > 0.9999 for every pixel
    return float(optimize.brentq(excess, 0.0, high, xtol=1e-12 * high, rtol=1e-10))


def _chromaticity(xyz: np.ndarray) -> np.ndarray:
    """CIE 1976 (u′, v′), (..., 2); NaN where X + 15Y + 3Z ≤ 0 (undefined or unphysical)."""
    denominator = xyz[..., 0] + 15.0 * xyz[..., 1] + 3.0 * xyz[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = np.stack([4.0 * xyz[..., 0], 9.0 * xyz[..., 1]], axis=-1) / denominator[..., None]
    return np.where(denominator[..., None] > 0.0, uv, np.nan)


def delta_e2000(xyz_test: np.ndarray, xyz_reference: np.ndarray) -> np.ndarray:
    """CIEDE2000 per pixel between two exposed XYZ images (Y = 1 ↔ L* = 100, D65 white).

    Parameters
    ----------
    xyz_test : numpy.ndarray
        CIE XYZ of the test image, (..., 3), exposed so that Y = 1 maps to L* = 100 (dimensionless).
    xyz_reference : numpy.ndarray
        CIE XYZ of the reference image, same shape and exposure.

    Returns
    -------
    numpy.ndarray
        ΔE₀₀ per pixel, shape (...), ≥ 0.
    """
    import colour

    with colour.utilities.domain_range_scale("reference"):
        lab_test = colour.XYZ_to_Lab(xyz_test)
        lab_reference = colour.XYZ_to_Lab(xyz_reference)
        return np.asarray(colour.delta_E(lab_reference, lab_test, method="CIE 2000"), dtype=float)


def _flip_map(reference: np.ndarray, test: np.ndarray) -> np.ndarray:
    """HDR-FLIP error map (H, W) of ``test`` against ``reference``, both linear sRGB, negatives clipped."""
    import flip_evaluator

    error_map, _, _ = flip_evaluator.evaluate(
        np.ascontiguousarray(np.clip(reference, 0.0, None), dtype=np.float32),
        np.ascontiguousarray(np.clip(test, 0.0, None), dtype=np.float32),
        "HDR", inputsRGB=False, applyMagma=False)
    return np.asarray(error_map, dtype=float).reshape(reference.shape[:2])


_NOISE_FLIP_CACHE: dict[bytes, np.ndarray] = {}
#: References whose noise FLIP map is kept: the suite scores many models against one reference, so a few
#: suffice, and each map is one (H, W) float64 image.
_NOISE_FLIP_CACHE_SIZE = 4


def _cached_noise_flip_map(reference: np.ndarray, noise: np.ndarray) -> np.ndarray:
    """:func:`_flip_map` of the noise realisation, remembered for the last few references.

    The suite scores many models against one reference, and this map depends on the reference only.
    """
    digest = hashlib.blake2b(digest_size=16)
    for array in (reference, noise):
        digest.update(repr(array.shape).encode())
        digest.update(np.ascontiguousarray(array).tobytes())
    key = digest.digest()
    if key not in _NOISE_FLIP_CACHE:
        if len(_NOISE_FLIP_CACHE) >= _NOISE_FLIP_CACHE_SIZE:
            _NOISE_FLIP_CACHE.pop(next(iter(_NOISE_FLIP_CACHE)))
        _NOISE_FLIP_CACHE[key] = _flip_map(reference, noise)
        _NOISE_FLIP_CACHE[key].flags.writeable = False
    return _NOISE_FLIP_CACHE[key]


def _check_mode(mode: Any) -> None:
    if mode not in MODES:
        raise InputError("mode", mode, f"must be one of {', '.join(MODES)}")


def _check_valid(valid: Any, shape: tuple[int, int]) -> np.ndarray:
    valid = np.asarray(valid)
    if valid.shape != shape:
        raise InputError("valid", valid.shape, f"must have shape {shape}")
    if valid.dtype != bool:
        raise InputError("valid", str(valid.dtype), "must be a bool array")
    return valid


def _check_reference(radiance: Any, stderr: Any, valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Reference radiance and standard error as float64 (H, W, 3), checked.

    Finite on valid pixels, s ≥ 0; 0 where not valid and not finite.
    """
    radiance = np.asarray(radiance, dtype=float)
    stderr = np.asarray(stderr, dtype=float)
    if stderr.shape != radiance.shape:
        raise InputError("reference stderr", stderr.shape, f"must have the radiance's shape {radiance.shape}")
    for field, array in (("reference radiance", radiance), ("reference stderr", stderr)):
        if not np.all(np.isfinite(array[valid])):
            raise InputError(field, "NaN/inf", "must be finite on every valid pixel")
    if np.any(stderr[valid] < 0.0):
        raise InputError("reference stderr", float(stderr[valid].min()), "must be >= 0")
    return (np.where(np.isfinite(radiance), radiance, 0.0), np.where(np.isfinite(stderr), stderr, 0.0))
