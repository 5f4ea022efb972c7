"""The leaderboard: every model's scores summarised over the Cases of a suite.

Input: the ``CaseResult``s of a run (``validate.results``). For each model and each
main metric m (:func:`main_metrics`: the ``leaderboard`` metrics of ``metrics.REGISTRY``), over
the Cases the model covers:

- ``mean[m]``, ``max[m]``: mean and maximum of ``metrics[m]`` (Cases where the value
  is None or not finite are left out of both, and ``counted[m]`` says how many were used);
- ``noise_floor[m]``: mean of ``metrics["noise_floor_" + m]``, the same metric computed
  for the reference's own Monte Carlo noise on the same pixels: a model cannot be
  scored more finely than this;
- ``significant_cases[m]`` / ``known_cases[m]``: on how many Cases the model's difference
  was significant (``metrics["significant_" + m]`` is True) out of those that said;
  ``significant[m]`` is True if it was significant on every Case that said, False if
  it was not on at least one, None if no Case said.

A model "covers" a Case when it has an image there; it does not when it reported a
reason (``ModelResult.not_covered``) or was not run on it at all ("not scored").
Models are sorted by mean rrmse (lowest first), models without one last, then by name.

Other numeric top-level metric keys are averaged too (in ``mean``/``max``, after the
main ones); ``by_mask`` and other non-numeric values are ignored here.

Sky and aerial Cases are ranked apart, because they score different things: ``leaderboard``
holds the sky Cases and ``aerial_leaderboard`` the aerial ones (``validate.aerial``), whose
metrics are those of ``aerial_metrics`` (:func:`aerial_main_metrics`, from each registered
metric's ``aerial`` parts): the final image on the surface pixels (``final_*``, from its
``by_mask["surfaces"]`` block, so that models with and without a sky compare on the same
pixels), and the transmittance and in-scattering terms (``transmittance_*``, ``inscatter_*``).
Its ``composite_floor`` is the mean over the Cases of the final image's floor
(``CaseResult.composite_floor``), the rrmse a perfect model would read.
"""

import math
from collections.abc import Callable
from typing import Any

from skyref.validate import metrics as metrics_module
from skyref.validate.results import INTENSITY, polarized


def main_metrics() -> tuple[str, ...]:
    """The metrics of the leaderboard, in column order.

    Those of ``metrics.REGISTRY`` marked ``leaderboard``, in its order.
    """
    return tuple(metric.name for metric in metrics_module.REGISTRY if metric.leaderboard)


def aerial_main_metrics() -> tuple[str, ...]:
    """The metrics of the aerial leaderboard, in column order.

    Per part of ``metrics.AERIAL_PARTS``, ``<part>_<name>`` for each metric of ``metrics.REGISTRY`` that
    lists the part in its ``aerial``.
    """
    return tuple(f"{part}_{metric.name}" for part in metrics_module.AERIAL_PARTS
                 for metric in metrics_module.REGISTRY if part in metric.aerial)


MAIN_METRICS = main_metrics()
"""The metrics of the leaderboard, in column order (docs/CONTRACT.md, "Scores JSON"); derived from the registry."""

AERIAL_METRICS = aerial_main_metrics()
"""The metrics of the aerial leaderboard, in column order (``aerial_metrics``); derived from the registry."""

NOISE_FLOOR_PREFIX = "noise_floor_"
"""Prefix of a metric's noise floor key in a scores block."""
SIGNIFICANT_PREFIX = "significant_"
"""Prefix of a metric's significance flag in a scores block."""
NOT_SCORED = "not scored"
"""The reason shown for a model that is absent from a Case's results."""

NOT_SIGNIFICANT_MARK = "~"
"""Marks a value in :func:`format_leaderboard` that is not significant on some Case."""


def number(value: Any) -> float | None:
    """``value`` as a finite float, or None.

    Parameters
    ----------
    value : object
        Anything.

    Returns
    -------
    float or None
        None for None, bools, non-numbers, NaN and ±inf.
    """
    if value is None or isinstance(value, bool):
        return None
    try:
        result = float(value)
    except (TypeError, ValueError):
        return None
    return result if math.isfinite(result) else None


def description(key: str) -> str:
    """What a leaderboard column holds, with its units.

    Parameters
    ----------
    key : str
        A column: a metric's name, or an aerial one's ``<part>_<name>``.

    Returns
    -------
    str
        The registered metric's description, for an aerial one (``final_rrmse``) prefixed by its part's;
        "" for a metric not registered.
    """
    described = {metric.name: metric.description for metric in metrics_module.REGISTRY}
    if key in described:
        return described[key]
    part, _, name = key.partition("_")
    if part in metrics_module.AERIAL_PARTS and name in described:
        return f"{metrics_module.AERIAL_PARTS[part]}: {described[name]}"
    return ""


def metric_names(metrics: dict[str, Any], main: tuple[str, ...] | None = None) -> list[str]:
    """The numeric top-level metric keys of one model's metrics, the ``main`` ones first.

    Neither noise floors nor significance flags.

    Parameters
    ----------
    metrics : dict
        One model's metrics (a scores block).
    main : tuple of str, optional
        The main metrics (default :func:`main_metrics`).

    Returns
    -------
    list of str
        ``main``, then the other keys sorted.
    """
    main = main_metrics() if main is None else main
    extra = [key for key, value in metrics.items()
             if isinstance(key, str) and key not in main and number(value) is not None
             and not key.startswith((NOISE_FLOOR_PREFIX, SIGNIFICANT_PREFIX))]
    return list(main) + sorted(extra)


def aerial_metrics(model: Any) -> dict[str, Any]:
    """One model's metrics on an aerial Case as the aerial leaderboard reads them.

    Each key k of the final image's ``surfaces`` block, of its transmittance's and of its
    in-scattering's metrics as ``final_k``, ``transmittance_k``, ``inscatter_k``
    (``noise_floor_final_k`` for ``noise_floor_k``, ``significant_final_k`` for ``significant_k``); an
    image without its terms (an engine's) has the final ones only.

    Parameters
    ----------
    model : ModelResult
        The model's result on an aerial Case.

    Returns
    -------
    dict
        The flattened metrics.
    """
    final, transmittance, inscatter = metrics_module.AERIAL_PARTS
    parts = {final: (model.metrics.get("by_mask") or {}).get("surfaces") or {}}
    if model.aerial is not None:
        parts |= {transmittance: model.aerial.transmittance_metrics, inscatter: model.aerial.inscatter_metrics}
    flat = {}
    for part, metrics in parts.items():
        for key, value in metrics.items():
            prefix = next((p for p in (NOISE_FLOOR_PREFIX, SIGNIFICANT_PREFIX) if key.startswith(p)), "")
            flat[f"{prefix}{part}_{key[len(prefix):]}"] = value
    return flat


def leaderboard(results: list) -> dict[str, Any]:
    """Summarise the sky Cases of ``results`` per model (module docstring).

    Parameters
    ----------
    results : list of CaseResult
        The run's results.

    Returns
    -------
    dict
        ``{"cases": number of Cases, "metrics": list(main_metrics()), "models": [entry, ...]}``,
        each entry ``{"name", "covered", "not_covered", "not_covered_cases": [{"case", "reason"}],
        "mean", "max", "counted", "noise_floor", "significant", "significant_cases",
        "known_cases", "seconds"}``, sorted by mean rrmse.
    """
    return _board([r for r in results if r.aerial is None], main_metrics(), lambda model: model.metrics or {})


def aerial_leaderboard(results: list) -> dict[str, Any]:
    """Summarise the aerial Cases of ``results`` per model as ``leaderboard`` does.

    Parameters
    ----------
    results : list of CaseResult
        The run's results.

    Returns
    -------
    dict
        The board with the metrics of ``aerial_metrics`` (:func:`aerial_main_metrics` first), sorted by
        mean ``final_rrmse``, and ``composite_floor`` ({"rrmse", "max_rrmse"}: mean and maximum over the
        Cases of the rrmse of ``CaseResult.composite_floor``, None without Cases).
    """
    aerial = [r for r in results if r.aerial is not None]
    board = _board(aerial, aerial_main_metrics(), aerial_metrics)
    floors = [v for v in (number((r.composite_floor or {}).get("rrmse")) for r in aerial) if v is not None]
    board["composite_floor"] = {"rrmse": sum(floors) / len(floors) if floors else None,
                                "max_rrmse": max(floors) if floors else None}
    return board


def _board(results: list, main: tuple[str, ...], metrics_of: Callable[[Any], dict[str, Any]]) -> dict[str, Any]:
    """The board of ``results`` over the ``main`` metrics, sorted by the mean of the first.

    A covered model's metrics are ``metrics_of(ModelResult)``.
    """
    names: list[str] = []
    for result in results:
        names.extend(name for name in result.models if name not in names)
    entries = [_entry(name, results, main, metrics_of) for name in names]
    first = main[0]
    entries.sort(key=lambda e: (e["mean"].get(first) is None, e["mean"].get(first) or 0.0, e["name"]))
    return {"cases": len(results), "metrics": list(main), "models": entries}


def _entry(name: str, results: list, main: tuple[str, ...], metrics_of: Callable[[Any], dict[str, Any]]
           ) -> dict[str, Any]:
    """The board entry of model ``name`` over ``results`` (``leaderboard``'s entries)."""
    covered, missing, seconds = [], [], 0.0
    for result in results:
        model = result.models.get(name)
        if model is None or model.not_covered is not None or model.image is None:
            reason = NOT_SCORED if model is None else (model.not_covered or "no image")
            missing.append({"case": result.case_id, "reason": reason})
        else:
            covered.append(metrics_of(model))
            seconds += number(model.seconds) or 0.0
    keys: list[str] = list(main)
    for metrics in covered:
        keys.extend(key for key in metric_names(metrics, main) if key not in keys)
    entry: dict[str, Any] = {"name": name, "covered": len(covered), "not_covered": len(missing),
                             "not_covered_cases": missing, "mean": {}, "max": {}, "counted": {},
                             "noise_floor": {}, "significant": {}, "significant_cases": {},
                             "known_cases": {}, "seconds": seconds}
    for key in keys:
        values = [v for v in (number(m.get(key)) for m in covered) if v is not None]
        floors = [v for v in (number(m.get(NOISE_FLOOR_PREFIX + key)) for m in covered) if v is not None]
        flags = [m[SIGNIFICANT_PREFIX + key] for m in covered
                 if isinstance(m.get(SIGNIFICANT_PREFIX + key), bool)]
        entry["mean"][key] = sum(values) / len(values) if values else None
        entry["max"][key] = max(values) if values else None
        entry["counted"][key] = len(values)
        entry["noise_floor"][key] = sum(floors) / len(floors) if floors else None
        entry["significant_cases"][key] = sum(flags)
        entry["known_cases"][key] = len(flags)
        entry["significant"][key] = all(flags) if flags else None
    return entry


def format_leaderboard(board: dict[str, Any]) -> str:
    """A plain-text table of :func:`leaderboard`'s result for the terminal.

    One row per model, in the board's order: rank, name, Cases covered out of all, then
    per main metric "mean (noise floor)", then the worst Case's value of the first metric (rrmse).
    A value followed by ``~`` was not significant (within the reference's noise) on at least one Case.

    Parameters
    ----------
    board : dict
        A board of :func:`leaderboard` or :func:`aerial_leaderboard`.

    Returns
    -------
    str
        The table and its notes, lines joined by newlines.
    """
    metrics = board.get("metrics", list(main_metrics()))
    header = ["#", "model", "cases"] + [f"{m} (noise)" for m in metrics] + [f"max {metrics[0]}"]
    rows = []
    for rank, entry in enumerate(board.get("models", []), start=1):
        row = [str(rank), _printable(entry["name"]), f"{entry['covered']}/{entry['covered'] + entry['not_covered']}"]
        for metric in metrics:
            cell = _short(entry["mean"].get(metric))
            if entry["significant"].get(metric) is False:
                cell += NOT_SIGNIFICANT_MARK
            floor = entry["noise_floor"].get(metric)
            row.append(cell if floor is None else f"{cell} ({_short(floor)})")
        row.append(_short(entry["max"].get(metrics[0])))
        rows.append(row)
    widths = [max(len(line[i]) for line in [header] + rows) for i in range(len(header))]
    lines = ["  ".join(text.ljust(width) if i < 2 else text.rjust(width)
                       for i, (text, width) in enumerate(zip(line, widths))).rstrip()
             for line in [header] + rows]
    lines.insert(1, "  ".join("-" * width for width in widths))
    notes = [f"{board.get('cases', 0)} cases; mean over the cases each model covers; "
             "(noise) = the reference's own noise floor for that metric"]
    if any(entry["significant"].get(m) is False for entry in board.get("models", []) for m in metrics):
        notes.append(f"{NOT_SIGNIFICANT_MARK} = not significant against the reference's noise on some case")
    for entry in board.get("models", []):
        if entry["not_covered"]:
            reasons = "; ".join(f"{_printable(c['case'])}: {_printable(c['reason'])}"
                                for c in entry["not_covered_cases"])
            notes.append(f"{_printable(entry['name'])} does not cover {entry['not_covered']} case(s): {reasons}")
    if not rows:
        notes.insert(0, "no models scored")
    floor = (board.get("composite_floor") or {}).get("rrmse")
    if floor is not None:
        notes.append(f"composite floor (the reference's own surface*transmittance + inscatter against its "
                     f"radiance, the final_rrmse of a perfect model): {_short(floor)}")
    return "\n".join(lines + notes)


def format_leaderboards(results: list) -> str:
    """The terminal tables of ``results``, below the line that says which intensity they score.

    "scores against the scalar intensity (...)" or "... the polarised intensity (...)"
    (``results.INTENSITY``), then the sky leaderboard, and the aerial one after it when there are aerial
    Cases (the sky table is left out when there are only aerial Cases).

    Parameters
    ----------
    results : list of CaseResult
        The run's results.

    Returns
    -------
    str
        The line and the tables, the tables separated by a blank line.
    """
    aerial = aerial_leaderboard(results)
    sky = leaderboard(results)
    tables = [format_leaderboard(sky)] if sky["cases"] or not aerial["cases"] else []
    if aerial["cases"]:
        tables.append("aerial perspective (final image on the surfaces, its transmittance and in-scattering):\n"
                      + format_leaderboard(aerial))
    return f"scores against {INTENSITY[polarized(r.case for r in results)]}\n" + "\n\n".join(tables)


def _short(value: Any) -> str:
    """A number in 4 significant digits, or "n/a"."""
    value = number(value)
    return "n/a" if value is None else f"{value:.4g}"


def _printable(text: Any) -> str:
    """``text`` with control characters replaced, so a name cannot garble the terminal."""
    return "".join(c if c.isprintable() else "?" for c in str(text))
