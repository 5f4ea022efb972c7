"""The report's "Research experiments" section: the experiments found in an output folder.

One sub-section per experiment JSON (``result.read_results``), in the order of
``validate.experiments.EXPERIMENTS`` (any other name after them): its title, variant and run
time, its findings, its table and its figures (embedded as base64 PNG by the report's own
``img`` function). Every string from the JSON goes through ``html.escape``; a figure whose file
is missing or not a PNG is named, not shown.
"""

from collections.abc import Callable
from html import escape
from typing import Any

from skyref.validate.experiments import EXPERIMENTS

#: ``img(png, alt, css_class)``: an ``<img>`` with the PNG embedded (``validate.report._img``).
ImageTag = Callable[[bytes, str, str], str]


def ordered(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """``results`` in the order of ``EXPERIMENTS``, the unknown names after them.

    Parameters
    ----------
    results : list of dict
        Experiment JSONs (``result.read_results``).

    Returns
    -------
    list of dict
        The same, sorted.
    """
    rank = {name: i for i, name in enumerate(EXPERIMENTS)}
    return sorted(results, key=lambda r: (rank.get(r.get("name"), len(rank)), str(r.get("name"))))


def section(results: list[dict[str, Any]], img: ImageTag) -> str:
    """The section's HTML; "" when there are no results.

    Parameters
    ----------
    results : list of dict
        Experiment JSONs (``result.read_results``).
    img : ImageTag
        Embeds a figure's PNG.

    Returns
    -------
    str
        HTML.
    """
    if not results:
        return ""
    parts = ['<section id="experiments"><h2>Research experiments</h2>',
             '<p class="small">Each ran from <code>skyref experiment NAME</code> (README, "Research experiments"); '
             "its figures and numbers are in <code>experiments/NAME.json</code> beside this report.</p>"]
    parts += [_experiment(result, img) for result in ordered(results)]
    parts.append("</section>")
    return "\n".join(parts)


def _experiment(result: dict[str, Any], img: ImageTag) -> str:
    name = escape(str(result.get("name", "?")))
    seconds = result.get("seconds")
    when = f"{seconds:.0f} s" if isinstance(seconds, (int, float)) else "?"
    parts = [f'<h3 id="experiment-{name}">{escape(str(result.get("title", name)))}</h3>',
             f'<p class="meta"><code>skyref experiment {name}</code>, {escape(str(result.get("variant", "?")))} '
             f"variant, {when}</p>"]
    findings = result.get("findings") or []
    if findings:
        parts.append("<ul>" + "".join(f"<li>{escape(str(f))}</li>" for f in findings) + "</ul>")
    parts.append(_table(result.get("table") or {}))
    for figure in result.get("figures") or []:
        caption = escape(str(figure.get("caption", "")))
        if figure.get("png"):
            parts.append(img(figure["png"], str(figure.get("caption", name)), "plot")
                         + f'<p class="small">{caption}</p>')
        else:
            parts.append(f'<p class="small">figure {escape(str(figure.get("file", "?")))} is missing: {caption}</p>')
    return "\n".join(parts)


def _table(table: dict[str, Any]) -> str:
    columns, rows = table.get("columns") or [], table.get("rows") or []
    if not columns:
        return ""
    head = "".join(f"<th>{escape(str(c))}</th>" for c in columns)
    body = "".join("<tr>" + "".join(f'<td class="num">{_cell(v)}</td>' for v in row) + "</tr>" for row in rows)
    return (f'<div class="scroll"><table class="board experiment"><thead><tr>{head}</tr></thead>'
            f'<tbody>{body}</tbody></table></div>')


def _cell(value: Any) -> str:
    if value is None:
        return "—"
    if isinstance(value, float):
        return f"{value:.4g}"
    return escape(str(value))
