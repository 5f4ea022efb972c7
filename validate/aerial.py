"""Aerial references scored term by term, the way an engine with a G-buffer composites them.

An aerial Case (``case.scene``, built by ``scenes.aerial``) has a reference with the AOV channels
of docs/CONTRACT.md: ``depth.Z`` (m, +inf where the pixel sees no surface), ``surface.*`` (radiance
leaving the first surface toward the camera), ``transmittance.*`` of the view segment and
``inscatter.*`` (radiance scattered into it), each with its standard error, and
R = surface·transmittance + inscatter per pixel. Its surface pixels are those with a finite
depth; the others are sky. A model with the AERIAL capability gets each surface pixel's view
direction (``scenes.projection.pixel_directions``) and depth, returns its transmittance T and
in-scattered radiance L there (``aerial_perspective``), and is scored

- on its final image (``ModelResult.image``/``metrics``) against the reference radiance R and its
  stderr: surface·T + L on the surface pixels, with the reference's own ``surface`` (what a
  G-buffer gives an engine), and ``sky_radiance`` on the sky pixels if the model draws skies
  (SKY); otherwise, or where its sky does not cover the Case, on the surface pixels only
  (``AerialTerms.final_covers`` says which);
- on T against ``transmittance.*`` and on L against ``inscatter.*``, each with its stderr, on the
  surface pixels (``AerialTerms``; without FLIP, a measure of images seen, which these terms are not).

Every score gets the depth, so its ``by_mask`` also splits the surfaces into near, mid and far
(``validate.masks``). A model that fits itself to the reference (``needs_reference``, the
best-fit fog) is fitted first, by ``fitted_to`` with the distances and the surface radiance,
to the reference radiance on the surface pixels: the least squares of its final image there,
so that its score is a best case on the surfaces, where the aerial leaderboard ranks models.
(Fitted to the two terms instead, fog's T and L errors would no longer cancel in the composite.)

The Case's composite floor (``CaseResult.composite_floor``) is the reference's own decomposition
recomposited, surface·transmittance + inscatter, scored against R on the surface pixels: the
error that no composite of a model's rgb T and L on this G-buffer avoids, so that a reader can
tell a model's error from it. In spectral mode it holds the reduction to Rec.709 (the product of
two Rec.709 values is not the Rec.709 of the spectral product); in both modes the pixels whose
footprint spans surfaces at different depths (the mean of a product is not the product of the
means), which is all there is in rgb mode: the pixels where a panel's foot meets the ground behind
it.

The distance ladder's profile, for the report's distance plot: ``ladder_columns`` tells which
ladder column (distance) each pixel sees wholly, and ``column_means``/``column_stderr`` average an
image over each column.
"""

import time
from typing import Any

import numpy as np

from skyref.atmosphere.models.base import AERIAL, SKY, NotCovered, checked_output, lacking, model_call
from skyref.errors import InputError, ModelError
from skyref.scenes.aerial import LADDER_ALBEDOS, LADDER_DISTANCES, ladder_panels, panel_index
from skyref.scenes.projection import pixel_directions
from skyref.validate.cache import channel_aovs
from skyref.validate.metrics import score
from skyref.validate.results import AerialTerms, CaseResult, ModelResult

#: The reference's AOVs the scoring reads (each NAME.R/G/B with stderr.NAME.*), besides depth.Z.
TERMS = ("surface", "transmittance", "inscatter")

#: A ladder pixel counts toward its column when its depth is within this fraction of the distance
#: to the panel along its centre's direction: its whole footprint is on the panel, not partly on
#: the ground far behind a lifted column.
PANEL_DEPTH_TOLERANCE = 0.01


class AerialReference:
    """The decomposition of an aerial reference.

    ``depth`` (H, W) m (+inf: sky) and the (mean, stderr) pairs ``surface``, ``transmittance``,
    ``inscatter``, each (H, W, 3) float64 in the Case's units, read from ``reference.channels``.
    """

    def __init__(self, reference: Any):
        """Read the decomposition from ``reference.channels`` (InputError if an AOV is missing)."""
        aovs = channel_aovs(reference.channels)
        missing = [name for name in ("depth",) + TERMS if name not in aovs]
        if missing:
            raise InputError("reference", str(getattr(reference, "path", "")),
                             f"is an aerial reference without its {', '.join(missing)} channels "
                             "(render it with the fast integrator and its AOVs: skyref render aerial)")
        self.depth = aovs["depth"][0][..., 0]
        self.surface, self.transmittance, self.inscatter = (aovs[name] for name in TERMS)

    @property
    def surfaces(self) -> np.ndarray:
        """(H, W) the pixels that see a surface (finite depth)."""
        return np.isfinite(self.depth)

    def composite(self) -> np.ndarray:
        """Recomposited radiance surface·transmittance + inscatter (H, W, 3) of the reference's own means."""
        return self.surface[0] * self.transmittance[0] + self.inscatter[0]


def aerial_case(case_id: str, case: Any, reference: Any) -> CaseResult:
    """The ``CaseResult`` of an aerial reference, before any model.

    Every pixel of the view scored, its decomposition, and its composite floor (module docstring).

    Parameters
    ----------
    case_id : str
        The Case's name.
    case : Case
        The aerial Case.
    reference : Reference
        Its reference, with the AOV channels.

    Returns
    -------
    CaseResult
        With ``aerial`` and ``composite_floor`` set, no model yet.

    Raises
    ------
    InputError
        If the reference lacks an AOV channel.
    """
    directions, valid = pixel_directions(case.camera)
    result = CaseResult(case_id, case, reference, directions, valid, aerial=AerialReference(reference))
    result.composite_floor = scored(result, result.aerial.composite(), (reference.radiance, reference.stderr),
                                    surface_pixels(result))
    return result


def surface_pixels(result: CaseResult) -> np.ndarray:
    """(H, W) the valid pixels of an aerial result that see a surface.

    Parameters
    ----------
    result : CaseResult
        The aerial Case (``aerial_case``).

    Returns
    -------
    numpy.ndarray
        (H, W) bool.
    """
    return result.valid & result.aerial.surfaces


def scored(result: CaseResult, image: np.ndarray, reference: tuple[np.ndarray, np.ndarray],
           valid: np.ndarray, flip: bool = True) -> dict[str, Any]:
    """``validate.metrics.score`` of ``image`` with the aerial reference's depth (its near/mid/far masks).

    Parameters
    ----------
    result : CaseResult
        The aerial Case (``aerial_case``).
    image : numpy.ndarray
        (H, W, 3) the image scored, in the units of ``reference``.
    reference : tuple of numpy.ndarray
        (mean, stderr), each (H, W, 3).
    valid : numpy.ndarray
        (H, W) bool, the scored pixels.
    flip : bool
        False skips FLIP.

    Returns
    -------
    dict
        The scores (``validate.metrics.score``).
    """
    case = result.case
    return score(image, reference[0], reference[1], result.directions, valid, case.sun_direction, case.mode,
                 result.aerial.depth, flip=flip)


def aerial_model_result(model: Any, result: CaseResult) -> ModelResult:
    """Score one model on an aerial Case.

    Its final image, transmittance and in-scattering (module docstring); not covered, with the reason,
    without the AERIAL capability or where it says so.

    Parameters
    ----------
    model : object
        The model.
    result : CaseResult
        The aerial Case (``aerial_case``).

    Returns
    -------
    ModelResult
        Its final image and metrics, with its ``AerialTerms``.

    Raises
    ------
    ModelError
        If the model raises or returns bad values.
    """
    if lacking(model, AERIAL):
        return ModelResult(model.name, None, not_covered=lacking(model, AERIAL))
    reference, buffers = result.reference, result.aerial
    surfaces = surface_pixels(result)
    start = time.perf_counter()
    try:
        fitted = fitted_model(model, result)
        transmittance, inscatter = model_terms(fitted, result)
        image, valid, covers = final_image(fitted, result, transmittance, inscatter)
    except NotCovered as reason:
        return ModelResult(model.name, None, not_covered=reason.reason)
    seconds = time.perf_counter() - start
    terms = AerialTerms(transmittance, inscatter,
                        scored(result, transmittance, buffers.transmittance, surfaces, flip=False),
                        scored(result, inscatter, buffers.inscatter, surfaces, flip=False), covers)
    metrics = scored(result, image, (reference.radiance, reference.stderr), valid)
    return ModelResult(model.name, image, metrics, seconds, aerial=terms)


def fitted_model(model: Any, result: CaseResult) -> Any:
    """``model``, or for a model that fits itself (``needs_reference``) the model it fits.

    It is fitted to the reference radiance on the surface pixels, given their distances and surface
    radiance (``fitted_to(radiance, case, directions, distance=, surface=)``).

    Parameters
    ----------
    model : object
        The model.
    result : CaseResult
        The aerial Case (``aerial_case``).

    Returns
    -------
    object
        The model to evaluate.

    Raises
    ------
    ModelError
        If the fit raises.
    """
    if not getattr(model, "needs_reference", False):
        return model
    surfaces, buffers = surface_pixels(result), result.aerial
    with model_call(model, result.case_id, "fitted_to"):
        return model.fitted_to(result.reference.radiance[surfaces], result.case, result.directions[surfaces],
                               distance=buffers.depth[surfaces], surface=buffers.surface[0][surfaces])


def model_terms(model: Any, result: CaseResult) -> tuple[np.ndarray, np.ndarray]:
    """The model's transmittance and in-scattered radiance at the reference's surface pixels and depths.

    Parameters
    ----------
    model : object
        A model with the AERIAL capability.
    result : CaseResult
        The aerial Case (``aerial_case``).

    Returns
    -------
    tuple of numpy.ndarray
        (transmittance, dimensionless; in-scattered radiance, the Case's units), each (H, W, 3), NaN off
        the surface pixels.

    Raises
    ------
    ModelError
        If the model raises or returns bad values (``checked_output``: the transmittance finite, and ≥ 0
        in rgb mode; the in-scattered radiance as a sky's).
    """
    surfaces, case, case_id = surface_pixels(result), result.case, result.case_id
    transmittance, inscatter = np.full(result.directions.shape, np.nan), np.full(result.directions.shape, np.nan)
    with model_call(model, case_id, "aerial_perspective"):
        terms = model.aerial_perspective(case, result.directions[surfaces], result.aerial.depth[surfaces])
    if not isinstance(terms, (tuple, list)) or len(terms) != 2:
        raise ModelError(model.name, case_id, f"aerial_perspective returned a {type(terms).__name__}, expected "
                                              "a pair (transmittance, inscatter)")
    shape = result.directions[surfaces].shape
    transmittance[surfaces] = checked_output(model, case_id, "aerial_perspective's transmittance", terms[0], shape,
                                             "rgb" if case.mode == "rgb" else None)
    inscatter[surfaces] = checked_output(model, case_id, "aerial_perspective's inscatter", terms[1], shape,
                                         case.mode)
    return transmittance, inscatter


def final_image(model: Any, result: CaseResult, transmittance: np.ndarray,
                inscatter: np.ndarray) -> tuple[np.ndarray, np.ndarray, str]:
    """The model's final image: the reference's surface through its terms, and its sky.

    surface·T + L on the surface pixels, and the model's sky on the sky pixels if it has one that
    covers the Case; NaN where not scored.

    Parameters
    ----------
    model : object
        The (fitted) model.
    result : CaseResult
        The aerial Case (``aerial_case``).
    transmittance, inscatter : numpy.ndarray
        The model's terms (``model_terms``), (H, W, 3).

    Returns
    -------
    tuple
        (image (H, W, 3) in the Case's units, the pixels it scores (H, W) bool, which they are: "surfaces
        and sky" or "surfaces only: REASON").

    Raises
    ------
    ModelError
        If the model's sky raises or returns bad values.
    """
    surfaces = surface_pixels(result)
    image = np.where(surfaces[..., None], result.aerial.surface[0] * transmittance + inscatter, np.nan)
    if SKY not in model.capabilities:
        return image, surfaces, "surfaces only: the model has no sky"
    sky = result.valid & ~surfaces
    try:
        with model_call(model, result.case_id, "sky_radiance"):
            values = model.sky_radiance(result.case, result.directions[sky])
    except NotCovered as reason:
        return image, surfaces, f"surfaces only: its sky does not cover the Case ({reason.reason})"
    image[sky] = checked_output(model, result.case_id, "sky_radiance", values, result.directions[sky].shape,
                                result.case.mode)
    return image, result.valid, "surfaces and sky"


# --- the distance ladder's profile ----------------------------------------------------------

def ladder_columns(case: Any, directions: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """Index of the distance-ladder column each pixel sees wholly.

    A pixel sees a column wholly when its centre's direction meets a panel (``panel_index``) and its
    depth is within PANEL_DEPTH_TOLERANCE of the distance to that panel along that direction.

    Parameters
    ----------
    case : Case
        A distance-ladder Case.
    directions : numpy.ndarray
        (H, W, 3) unit view directions of the pixels' centres.
    depth : numpy.ndarray
        (H, W) the reference's depth (m).

    Returns
    -------
    numpy.ndarray
        (H, W) int, the column (0 … 7: ``scenes.aerial.LADDER_DISTANCES``), −1 elsewhere.
    """
    panels = ladder_panels(case)
    index = panel_index(panels, directions)
    hit = index >= 0
    centres = np.array([panel.centre for panel in panels])
    panel = index[hit]
    along = np.sum(centres[panel] ** 2, axis=-1) / np.sum(directions[hit] * centres[panel], axis=-1)
    columns = np.full(index.shape, -1)
    with np.errstate(invalid="ignore"):
        columns[hit] = np.where(np.abs(depth[hit] / along - 1.0) <= PANEL_DEPTH_TOLERANCE,
                                panel // len(LADDER_ALBEDOS), -1)
    return columns


def column_means(columns: np.ndarray, image: np.ndarray) -> np.ndarray:
    """Mean of an image over the pixels of each ladder column (``ladder_columns``).

    Parameters
    ----------
    columns : numpy.ndarray
        (H, W) int, ``ladder_columns``.
    image : numpy.ndarray
        (H, W, 3), any units.

    Returns
    -------
    numpy.ndarray
        (columns, 3) in the image's units; NaN for a column without a pixel.
    """
    return np.array([np.mean(image[columns == k], axis=0) if np.any(columns == k) else np.full(3, np.nan)
                     for k in range(len(LADDER_DISTANCES))])


def column_stderr(columns: np.ndarray, stderr: np.ndarray) -> np.ndarray:
    """Standard error of ``column_means``, √Σs²/n, the pixels' errors independent.

    Parameters
    ----------
    columns : numpy.ndarray
        (H, W) int, ``ladder_columns``.
    stderr : numpy.ndarray
        (H, W, 3) per-pixel standard errors.

    Returns
    -------
    numpy.ndarray
        (columns, 3) in the units of ``stderr``; NaN for a column without a pixel.
    """
    return np.array([np.sqrt(np.sum(stderr[columns == k] ** 2, axis=0)) / np.sum(columns == k)
                     if np.any(columns == k) else np.full(3, np.nan) for k in range(len(LADDER_DISTANCES))])
