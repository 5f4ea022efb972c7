"""Regression verdicts: whether a model got worse than a baseline scores JSON.

A metric regresses when it gets worse (grows, or for a signed metric grows in magnitude:
its registry entry's ``worse``) by more than its tolerance, ``max(relative · |old|, k ·
noise_floor)``: a change smaller than the references' own noise (the metric's
``noise_floor_*``) or than a small relative slack is not a regression. The metrics checked
are those of ``metrics.REGISTRY`` marked ``regression``. Works on the JSON of ``skyref score``
(one reference) and of ``skyref suite`` (many).

Scores against a polarised reference's intensity and against the scalar one differ by the few per
cent polarisation makes, which is not a change of the model: ``check_comparable`` refuses a baseline of
the other kind, read from the Cases the scores JSON records (``"case"``'s ``"polarized"``).
"""

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from skyref.errors import InputError
from skyref.validate import metrics as metrics_module


def checked_metrics() -> tuple[metrics_module.Metric, ...]:
    """The registered metrics that regression checks, in registry order."""
    return tuple(metric for metric in metrics_module.REGISTRY if metric.regression)


#: Names of the metrics checked (derived from the registry).
METRICS = tuple(metric.name for metric in checked_metrics())
#: Relative slack of the tolerance: a change under 2 % of the old value is not a regression (module docstring).
RELATIVE = 0.02
#: Noise slack of the tolerance, × the baseline's noise floor: a change within the references' own noise is none.
NOISE_FACTOR = 2.0
#: How ``check_comparable`` names the intensity of references that are polarised (True) or not.
INTENSITY_KIND = {False: "scalar", True: "polarised"}


@dataclass(frozen=True)
class Regression:
    """One metric of one model on one Case that got worse than its baseline by more than ``tolerance``.

    ``old`` and ``new`` are the baseline's and the current value (in the metric's units; new = inf
    when the model or Case is missing), ``tolerance`` max(RELATIVE·|old|, NOISE_FACTOR·noise floor).
    """

    case: str
    model: str
    metric: str
    old: float
    new: float
    tolerance: float

    def __str__(self) -> str:
        """One line: case, model, metric, old → new and the tolerance."""
        return (f"{self.case}: {self.model} {self.metric} {self.old:.4g} -> {self.new:.4g} "
                f"(tolerance {self.tolerance:.2g})")


def load_scores(path: str | Path, field: str = "scores") -> dict[str, Any]:
    """The scores JSON at ``path`` (of ``skyref score`` or ``skyref suite``), checked to be one.

    The command line loads a ``--baseline`` with it before any work, so a bad one fails at once.

    Parameters
    ----------
    path : str or Path
        The file.
    field : str
        The name the error gives the file (a command-line option).

    Returns
    -------
    dict
        The scores JSON.

    Raises
    ------
    InputError
        Naming ``field`` and the file if it is missing, unreadable or not such a JSON.
    """
    if not Path(path).is_file():
        raise InputError(field, str(path), "no such file" if not Path(path).exists() else "is not a file")
    try:
        scores = json.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise InputError(field, str(path), f"cannot be read as scores JSON ({error})") from None
    if not isinstance(scores, dict) or not ("cases" in scores or "models" in scores):
        raise InputError(field, str(path), "is not the scores JSON of skyref score or skyref suite")
    return scores


def scores_polarized(scores: dict[str, Any]) -> set[bool]:
    """Whether the references of a scores JSON are polarised, for each kind among its Cases.

    Parameters
    ----------
    scores : dict
        A scores JSON (``load_scores``); a Case without ``"polarized"`` is scalar, as in files written
        before scores could be polarised.

    Returns
    -------
    set of bool
        {False}, {True}, both, or empty for a JSON without Cases.
    """
    cases = [entry.get("case") for entry in scores["cases"]] if "cases" in scores else [scores.get("case")]
    return {bool((case or {}).get("polarized", False)) for case in cases}


def check_comparable(baseline: dict[str, Any], polarized: bool, field: str = "baseline",
                     path: str | Path | None = None) -> None:
    """Check that ``baseline`` scores the same intensity as a run whose references are ``polarized``.

    Parameters
    ----------
    baseline : dict
        The baseline scores JSON.
    polarized : bool
        Whether this run's references are polarised.
    field : str
        The name the error gives the baseline (a command-line option).
    path : str or Path, optional
        The baseline's file, for the error (default: "scores JSON").

    Raises
    ------
    InputError
        If the baseline holds references of the other kind: the scores would differ by polarisation, not
        by the model.
    """
    kinds = scores_polarized(baseline)
    if kinds - {polarized}:
        theirs, ours = " and ".join(INTENSITY_KIND[kind] for kind in sorted(kinds)), INTENSITY_KIND[polarized]
        raise InputError(field, str(path or "scores JSON"),
                         f"scores the {theirs} intensity and this run the {ours} one: a regression check needs a "
                         f"baseline scored against the {ours} intensity too")


def _by_case(scores: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """case id → {model: entry}, for single-reference and suite scores alike."""
    if "cases" in scores:
        return {c["id"]: c["models"] for c in scores["cases"]}
    if "models" in scores:  # one reference: keyed by its id (the file's stem), not the path as typed
        return {scores.get("id") or Path(str(scores.get("reference", "reference"))).stem: scores["models"]}
    raise InputError("scores", sorted(scores)[:3], "neither a score nor a suite scores JSON")


def regressions(scores: dict[str, Any], baseline: dict[str, Any]) -> list[Regression]:
    """Every (case, model, metric) of ``baseline`` that got worse in ``scores``.

    Models or Cases missing from ``scores`` are regressions of every metric (reported with new = inf).

    Parameters
    ----------
    scores : dict
        The current scores JSON (``load_scores``).
    baseline : dict
        The baseline scores JSON.

    Returns
    -------
    list of Regression
        In the baseline's order of Cases, models and :data:`METRICS`.

    Raises
    ------
    InputError
        If either is neither a score nor a suite scores JSON, or they score different intensities
        (``check_comparable``).
    """
    check_comparable(baseline, scores_polarized(scores) == {True})
    found = []
    current = _by_case(scores)
    for case, models in _by_case(baseline).items():
        for model, old_entry in models.items():
            old = old_entry.get("metrics")
            if not old:
                continue
            new = current.get(case, {}).get(model, {}).get("metrics") or {}
            for metric in checked_metrics():
                name = metric.name
                if old.get(name) is None:
                    continue
                tolerance = max(RELATIVE * abs(old[name]), NOISE_FACTOR * (old.get(f"noise_floor_{name}") or 0.0))
                value = new.get(name)
                value = float("inf") if value is None else value
                if metric.badness(value) - metric.badness(old[name]) > tolerance:
                    found.append(Regression(case, model, name, old[name], value, tolerance))
    return found
