"""The metrics the experiments quote.

A few of ``validate.metrics.score``'s, each with its noise floor and significance, for one image or for
every model of a ``CaseResult``.
"""

from typing import Any

from skyref.validate.leaderboard import NOISE_FLOOR_PREFIX, SIGNIFICANT_PREFIX


def quoted(metrics: dict[str, Any], names: tuple[str, ...]) -> dict[str, Any]:
    """``names`` of a metrics block with their ``noise_floor_*`` and ``significant_*``.

    Parameters
    ----------
    metrics : dict
        A metrics block (``validate.metrics.score``).
    names : tuple of str
        The metrics quoted.

    Returns
    -------
    dict
        Each name, ``noise_floor_<name>`` and ``significant_<name>``.
    """
    return {prefix + name: metrics[prefix + name] for name in names
            for prefix in ("", NOISE_FLOOR_PREFIX, SIGNIFICANT_PREFIX)}


def model_scores(result: Any, names: tuple[str, ...]) -> dict[str, Any]:
    """The ``quoted`` metrics of each model of a ``CaseResult`` on its main mask.

    Parameters
    ----------
    result : CaseResult
        The Case.
    names : tuple of str
        The metrics quoted.

    Returns
    -------
    dict
        model name → ``quoted`` metrics, or {"not_covered": reason}.
    """
    return {name: {"not_covered": model.not_covered} if model.not_covered is not None
            else quoted(model.metrics, names) for name, model in result.models.items()}
