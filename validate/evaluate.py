"""Evaluate a model on the pixels of a reference and score it.

A sky reference is scored on its sky pixels (valid view pixels at or above the
horizon): sky models define no ground. An aerial reference (``case.scene``) is scored
term by term on its G-buffer (``validate.aerial``). A model that does not cover the
Case is recorded with its reason; one that fits itself to the reference
(``needs_reference``, the best-fit fog) is fitted on the same pixels first and labelled
a best case by its own description. A model that raises, or returns values that break its
interface (shape, NaN, negative radiance: ``atmosphere.models.base.checked_output``), is a
``ModelError`` naming the model and the Case as soon as it returns.
"""

import time
from typing import Any

import numpy as np

from skyref.atmosphere.models.base import SKY, NotCovered, checked_output, lacking, model_call, negative_radiance
from skyref.errors import InputError
from skyref.scenes.projection import pixel_directions, projection
from skyref.validate.aerial import aerial_case, aerial_model_result
from skyref.validate.metrics import check_model_image, score
from skyref.validate.results import CaseResult, ModelResult


def scored_pixels(camera: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """The view's pixels at or above the horizon.

    Parameters
    ----------
    camera : dict
        The Case's camera (``scenes.projection``).

    Returns
    -------
    tuple of numpy.ndarray
        (directions (H, W, 3) unit view directions in the observer frame, NaN where not a pixel;
        valid (H, W) bool).
    """
    directions, mask = pixel_directions(camera)
    return directions, mask & (np.nan_to_num(directions[..., 2], nan=-1.0) >= 0.0)


def model_image(model: Any, case: Any, reference: Any, directions: np.ndarray, valid: np.ndarray,
                case_id: str = "(no id)") -> np.ndarray:
    """The model's image of the Case, NaN off ``valid``.

    Parameters
    ----------
    model : object
        A sky model (``atmosphere.models``); one with ``needs_reference`` is fitted first.
    case : Case
        The Case.
    reference : Reference
        Its reference (what a fitted model is fitted to).
    directions : numpy.ndarray
        (H, W, 3) unit view directions (observer frame).
    valid : numpy.ndarray
        (H, W) bool, the pixels to evaluate.
    case_id : str
        The Case's name in errors.

    Returns
    -------
    numpy.ndarray
        (H, W, 3) radiance in the Case's units, NaN off ``valid``.

    Raises
    ------
    ModelError
        Naming ``case_id`` if the model raises or returns bad values (module docstring).
    """
    fitted = model
    if getattr(model, "needs_reference", False):
        with model_call(model, case_id, "fitted_to"):
            fitted = model.fitted_to(reference.radiance[valid], case, directions[valid])
    image = np.full(directions.shape, np.nan)
    with model_call(model, case_id, "sky_radiance"):
        values = fitted.sky_radiance(case, directions[valid])
    image[valid] = checked_output(model, case_id, "sky_radiance", values, directions[valid].shape, case.mode)
    return image


def model_result(model: Any, result: CaseResult, image: np.ndarray | None = None) -> ModelResult:
    """Score one model on one Case.

    Parameters
    ----------
    model : object
        The model (its ``name`` names the result).
    result : CaseResult
        The Case, its reference and its scored pixels.
    image : numpy.ndarray, optional
        An image to score instead of the model's (e.g. from an engine), (H, W, 3) in the Case's units,
        against the reference radiance on every valid pixel.

    Returns
    -------
    ModelResult
        Its image, metrics (``validate.metrics.score``) and seconds, or its reason for not covering.

    Raises
    ------
    ModelError
        If the model raises or returns bad values.
    InputError
        If a given ``image`` breaks ``validate.metrics.check_model_image``.
    """
    if image is None and result.aerial is not None:
        return aerial_model_result(model, result)
    if image is None and lacking(model, SKY):
        return ModelResult(model.name, None, not_covered=lacking(model, SKY))
    case, reference = result.case, result.reference
    start = time.perf_counter()
    try:
        if image is None:
            image = model_image(model, case, reference, result.directions, result.valid, result.case_id)
    except NotCovered as reason:
        return ModelResult(model.name, None, not_covered=reason.reason)
    seconds = time.perf_counter() - start
    check_model_image(image, reference.radiance, case.mode, result.valid)
    depth = None if result.aerial is None else result.aerial.depth
    metrics = score(image, reference.radiance, reference.stderr, result.directions, result.valid,
                    case.sun_direction, case.mode, depth)
    return ModelResult(model.name, image, metrics, seconds)


def checked_reference(case: Any, reference: Any) -> Any:
    """``reference``, checked against its Case.

    Its pixels must fit its Case's camera and no radiance may be one no spectrum gives
    (``atmosphere.models.base.negative_radiance``: a negative channel in rgb mode, a negative CIE
    X, Y or Z in spectral mode).

    Parameters
    ----------
    case : Case
        The Case.
    reference : Reference
        Its reference.

    Returns
    -------
    Reference
        ``reference``.

    Raises
    ------
    InputError
        Naming the file and the first such pixel otherwise.
    """
    where = str(getattr(reference, "path", "reference"))
    camera = projection(case.camera)
    if reference.radiance.shape[:2] != (camera.height, camera.width):
        height, width = reference.radiance.shape[:2]
        raise InputError("reference", where, f"has {width} × {height} pixels, but the camera in its own header "
                                             f"is {camera.width} × {camera.height}: the file is damaged or was "
                                             "written by another tool")
    negative = negative_radiance(np.nan_to_num(reference.radiance), case.mode)
    if negative.any():
        row, column = np.argwhere(negative)[0]
        count, values = int(negative.sum()), ", ".join(f"{v:.4g}" for v in reference.radiance[row, column])
        raise InputError("reference", where, f"has {count} pixel{'s' * (count != 1)} of negative radiance (the "
                                             f"first at row {row}, column {column}: {values}): no light path gives one")
    return reference


def case_result(case_id: str, case: Any, reference: Any, models: list[Any]) -> CaseResult:
    """Every model scored on one reference (``checked_reference`` first).

    Parameters
    ----------
    case_id : str
        The Case's name.
    case : Case
        The Case.
    reference : Reference
        Its reference.
    models : list
        The models to score.

    Returns
    -------
    CaseResult
        The Case with each model's ``ModelResult``.

    Raises
    ------
    InputError
        If the reference does not fit its Case.
    ModelError
        If a model raises or returns bad values.
    """
    checked_reference(case, reference)
    if case.scene is not None:
        result = aerial_case(case_id, case, reference)
    else:
        result = CaseResult(case_id, case, reference, *scored_pixels(case.camera))
    for model in models:
        result.models[model.name] = model_result(model, result)
    return result
