"""The results of scoring: what the runner produces and the report and JSON read.

A ``CaseResult`` is one reference with every model's image and metrics; the
runner (``validate.suite``/``skyref score``) builds them, ``validate.report``
draws them, and ``to_json`` writes the scores JSON of docs/CONTRACT.md. On an aerial
Case (``validate.aerial``) a model's image is its final image, composited on the
reference's G-buffer, and ``ModelResult.aerial`` holds its two terms.

The scores are against the references' intensity: the scalar radiative transfer of the literature,
or a polarised reference's I (``Case.polarized``); ``polarized`` says which for a run's Cases, and
``INTENSITY`` how the report and the command line word it.
"""

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from skyref.errors import InputError

#: What the scores are against, by whether the references are polarised (``polarized``): the words of
#: the report's statement and of the command line's line above the leaderboards.
INTENSITY = {False: "the scalar intensity (scalar radiative transfer, as in the literature)",
             True: "the polarised intensity (vector radiative transfer: the I of the Stokes vector)"}


def polarized(cases: Iterable[Any]) -> bool:
    """Whether the references of ``cases`` are polarised: every one (True) or none (False).

    Parameters
    ----------
    cases : iterable of Case
        A run's Cases (``scenes.case.Case``); none: False.

    Returns
    -------
    bool
        True if every Case is polarised.

    Raises
    ------
    InputError
        If some are polarised and some not: their scores would share one leaderboard and one verdict
        though they are against different intensities.
    """
    kinds = {bool(case.polarized) for case in cases}
    if len(kinds) > 1:
        raise InputError("cases", "polarised and scalar", "a run scores one intensity: score them in two runs")
    return kinds == {True}


@dataclass
class AerialTerms:
    """A model's aerial perspective on an aerial Case.

    Its ``transmittance`` and in-scattered radiance ``inscatter`` (H, W, 3, the Case's units), NaN off
    the reference's surface pixels; their metrics against the reference's ``transmittance.*`` and
    ``inscatter.*`` (``validate.metrics.score``); and ``final_covers``, which pixels the final image
    scores: "surfaces and sky", or "surfaces only: REASON".
    """

    transmittance: np.ndarray
    inscatter: np.ndarray
    transmittance_metrics: dict[str, Any]
    inscatter_metrics: dict[str, Any]
    final_covers: str

    def to_json(self) -> dict[str, Any]:
        """The terms' entry of the scores JSON: ``final_covers`` and both terms' metrics."""
        return {"final_covers": self.final_covers, "transmittance": self.transmittance_metrics,
                "inscatter": self.inscatter_metrics}


@dataclass
class ModelResult:
    """One model on one Case.

    ``image`` (H, W, 3) is radiance in the Case's units, NaN where the pixel is not sky/valid (on an
    aerial Case: the final image, NaN where not scored); ``metrics`` from ``validate.metrics.score`` of
    that image; ``not_covered`` is the model's reason when it does not cover the Case (then image and
    metrics are None/empty); ``aerial`` its terms on an aerial Case, else None.
    """

    name: str
    image: np.ndarray | None
    metrics: dict[str, Any] = field(default_factory=dict)
    seconds: float = 0.0
    not_covered: str | None = None
    aerial: AerialTerms | None = None

    def to_json(self) -> dict[str, Any]:
        """The model's entry of the scores JSON: {"not_covered"}, or its metrics, seconds and aerial terms."""
        if self.not_covered is not None:
            return {"not_covered": self.not_covered}
        data = {"metrics": self.metrics, "seconds": self.seconds}
        if self.aerial is not None:
            data["aerial"] = self.aerial.to_json()
        return data


@dataclass
class CaseResult:
    """One reference Case and the models scored on it.

    ``case_id``: a short stable name; ``case``: the ``scenes.case.Case``; ``reference``: the
    ``scenes.reference.Reference`` (radiance, stderr, metadata); ``directions`` (H, W, 3) unit
    view directions in the observer frame (NaN where not a pixel of the view) and ``valid``
    (H, W) the pixels scored (on an aerial Case every pixel of the view; a model without a sky
    is scored on the surfaces). On an aerial Case ``aerial`` is the reference's decomposition
    (``validate.aerial.AerialReference``) and ``composite_floor`` the metrics of that
    decomposition recomposited, surface·transmittance + inscatter, against the radiance on the
    surface pixels: the error a G-buffer composite cannot avoid; both None on a sky Case.
    """

    case_id: str
    case: Any
    reference: Any
    directions: np.ndarray
    valid: np.ndarray
    models: dict[str, ModelResult] = field(default_factory=dict)
    aerial: Any = None
    composite_floor: dict[str, Any] | None = None

    def to_json(self) -> dict[str, Any]:
        """The Case's entry of the scores JSON: id, reference path, Case, models, composite floor."""
        data = {"id": self.case_id, "reference": str(self.reference.path), "case": self.case.to_dict(),
                "models": {name: result.to_json() for name, result in self.models.items()}}
        if self.composite_floor is not None:
            data["composite_floor"] = self.composite_floor
        return data
