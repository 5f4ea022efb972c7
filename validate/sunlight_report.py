"""The report's sunlight section: the sun models' direct sun and the sky Cases' horizontal irradiance.

The sun models against the exact direct sun, and the horizontal irradiance of the sky Cases
(``validate.sunlight``'s scores).

- ``transmittance_plot``: per atmosphere (its rgb-mode groups), the transmittance of the direct sun
  at 550 nm (the G channel) against the sun's elevation, the exact curve and every model's, one
  column per observer altitude, with the signed relative error below (symmetric-log axes, so the
  few per cent near the zenith and the −100 % at the horizon both show);
- a table of the errors at low sun (≤ :data:`LOW_SUN_DEG`): per model and elevation the worst signed
  relative error over atmospheres, observers, modes and channels, the worst ΔE2000 of the sun's
  colour, and where the exact sun is hidden by the ground the worst absolute error, labelled so;
- per group, the full table (every elevation and channel), and the horizontal irradiance per Case,
  each folded in a ``<details>``.

``section`` returns the HTML; it embeds its PNGs with the report's ``image(png, alt, css_class)``.
"""

from collections.abc import Callable, Sequence
from html import escape
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import NullLocator

from skyref.validate import plots

LOW_SUN_DEG = 5.0
"""The table of errors at low sun shows the elevations up to this (degrees)."""

PLOTTED_CHANNEL = 1
"""The channel of the rgb mode plotted: G, 550 nm."""

ERROR_LIMITS_PERCENT = (-100.0, 1e4)
"""The plotted relative errors (%) are clipped to these (the low-sun table has the values)."""

ELEVATION_TICKS = (-1, 0, 1, 2, 5, 10, 20, 45, 90)
"""Labelled sun elevations (degrees) of the plot's symmetric-log axis."""


def _percent(value: float | None) -> str:
    return "—" if value is None else f"{100 * value:+.3g} %"


def _number(value: float | None) -> str:
    """``value`` to 3 significant digits, "—" for none."""
    return "—" if value is None else f"{value:.3g}"


def model_order(direct: dict[str, Any], order: Sequence[str] = ()) -> list[str]:
    """The scored sun models: those of ``order`` (the report's) first, then the others as scored.

    Parameters
    ----------
    direct : dict
        The ``direct_sun`` scores (``validate.sunlight.direct_sun_scores``).
    order : sequence of str
        The report's model order.

    Returns
    -------
    list of str
        The models' names.
    """
    names = list(direct["summary"])
    return [n for n in order if n in names] + [n for n in names if n not in order]


def _series(values: list, channel: int) -> np.ndarray:
    """One channel of per-elevation rows (None rows or values → NaN)."""
    return np.array([np.nan if row is None or row[channel] is None else row[channel] for row in values], dtype=float)


def transmittance_plot(direct: dict[str, Any], atmosphere: str, names: Sequence[str]) -> bytes | None:
    """PNG (module docstring) of ``atmosphere``'s rgb groups; None if it has none.

    Parameters
    ----------
    direct : dict
        The ``direct_sun`` scores (``validate.sunlight.direct_sun_scores``).
    atmosphere : str
        The atmosphere's label.
    names : sequence of str
        The sun models shown, in order (``model_order``).

    Returns
    -------
    bytes or None
        PNG.
    """
    groups = [g for g in direct["groups"] if g["atmosphere"] == atmosphere and g["mode"] == "rgb"]
    if not groups:
        return None
    elevations = np.array(direct["sun_elevation_deg"], dtype=float)
    figure = Figure(figsize=(3 + 3.6 * len(groups), 6), dpi=plots.DPI)
    figure.subplots_adjust(left=0.1, right=0.8, bottom=0.09, top=0.86, hspace=0.08, wspace=0.3)
    axes = figure.subplots(2, len(groups), squeeze=False, sharex=True)
    for column, group in enumerate(groups):
        top, bottom = axes[0, column], axes[1, column]
        hidden = elevations[np.array(group["hidden"], dtype=bool)]
        for ax in (top, bottom):
            if hidden.size:
                ax.axvspan(elevations[0], hidden.max(), color="0.9", zorder=0)
            ax.set_xscale("symlog", linthresh=2.0, linscale=1.5)
            ax.set_xticks(ELEVATION_TICKS, [f"{e:g}" for e in ELEVATION_TICKS])
            ax.xaxis.set_minor_locator(NullLocator())
            ax.grid(True, color="0.85", linewidth=0.5)
        top.plot(elevations, _series(group["exact"], PLOTTED_CHANNEL), color="0.25", linewidth=5, alpha=0.5,
                 label="exact", zorder=1)
        for i, name in enumerate(names):
            scores = group["models"][name]
            style = plots.model_style(i)
            top.plot(elevations, _series(scores["values"], PLOTTED_CHANNEL), markersize=3,
                     linewidth=1.2, label=plots.plot_label(name), zorder=2, **style)
            bottom.plot(elevations, np.clip(100 * _series(scores["relative_error"], PLOTTED_CHANNEL),
                                            *ERROR_LIMITS_PERCENT), markersize=3, linewidth=1.2, **style)
        top.set_yscale("log")
        top.set_title(f"observer {group['observer_altitude_m']:g} m", fontsize=9)
        bottom.set_yscale("symlog", linthresh=1.0)
        bottom.set_ylim(ERROR_LIMITS_PERCENT[0] * 1.5, ERROR_LIMITS_PERCENT[1] * 1.5)
        bottom.axhline(0.0, color="black", linewidth=0.8)
        bottom.set_xlabel("sun elevation [deg]")
    axes[0, 0].set_ylabel("transmittance at 550 nm")
    axes[1, 0].set_ylabel(f"relative error [%], clipped at {ERROR_LIMITS_PERCENT[1]:g}")
    figure.suptitle(plots.plot_text(f"{atmosphere}: the direct sun in rgb mode, G channel\ngrey: the ground hides "
                                    "the sun (exact 0, not on the log axis)"), fontsize=9)
    figure.legend(*axes[0, 0].get_legend_handles_labels(), loc="center right", fontsize=7, frameon=False)
    return plots.figure_png(figure)


def _low_sun_cell(summary: dict[str, Any], k: int) -> str:
    relative, colour, hidden = (summary[key][k] for key in ("relative_error", "delta_e2000", "hidden_absolute_error"))
    if relative is None and hidden is None:
        return '<td class="nc">not covered</td>'
    text = _percent(relative) + (f'<br><span class="floor">ΔE {_number(colour)}</span>' if colour is not None else "")
    if hidden is not None:
        text += f'<br><span class="floor">hidden: abs {_number(hidden)}</span>'
    return f'<td class="num">{text}</td>'


def low_sun_table(direct: dict[str, Any], names: Sequence[str]) -> str:
    """The table of errors at low sun (module docstring), HTML.

    Parameters
    ----------
    direct : dict
        The ``direct_sun`` scores (``validate.sunlight.direct_sun_scores``).
    names : sequence of str
        The sun models shown, in order (``model_order``).

    Returns
    -------
    str
        HTML.
    """
    low = [k for k, e in enumerate(direct["sun_elevation_deg"]) if e <= LOW_SUN_DEG]
    head = "".join(f"<th>{direct['sun_elevation_deg'][k]:g}°</th>" for k in low)
    rows = []
    for name in names:
        summary = direct["summary"][name]
        rows.append(f"<tr><td>{escape(name)}</td><td class=\"num\">{summary['covered']}/{summary['rows']}</td>"
                    + "".join(_low_sun_cell(summary, k) for k in low) + "</tr>")
    return ('<table class="board"><thead><tr><th>model</th><th>rows covered</th>' + head + "</tr></thead><tbody>"
            + "".join(rows) + "</tbody></table>")


def _reasons(direct: dict[str, Any], names: Sequence[str]) -> str:
    """The distinct reasons each model gave for rows it does not cover (HTML list, "" if none)."""
    items = []
    for name in names:
        reasons = sorted({r for g in direct["groups"] for r in g["models"][name]["not_covered"] if r is not None})
        if reasons:
            items.append(f"<li>{escape(name)}: {'; '.join(escape(r) for r in reasons)}</li>")
    return ('<p class="small">Not covered:</p><ul class="small">' + "".join(items) + "</ul>") if items else ""


def _group_cell(scores: dict[str, Any], hidden: bool, k: int) -> str:
    if scores["not_covered"][k] is not None:
        return '<td class="nc">—</td>'
    if hidden:
        return '<td class="num">abs ' + ", ".join(_number(v) for v in scores["absolute_error"][k]) + "</td>"
    return ('<td class="num">' + ", ".join(_percent(v) for v in scores["relative_error"][k])
            + f'<br><span class="floor">ΔE {_number(scores["delta_e2000"][k])}</span></td>')


def group_table(direct: dict[str, Any], group: dict[str, Any], names: Sequence[str]) -> str:
    """Every elevation of one group: the exact values and each model's errors per channel (HTML).

    Parameters
    ----------
    direct : dict
        The ``direct_sun`` scores (``validate.sunlight.direct_sun_scores``).
    group : dict
        One entry of ``direct["groups"]``.
    names : sequence of str
        The sun models shown, in order (``model_order``).

    Returns
    -------
    str
        HTML.
    """
    channels = ", ".join(group["channels"])
    head = "".join(f"<th>{escape(n)}</th>" for n in names)
    rows = []
    for k, elevation in enumerate(direct["sun_elevation_deg"]):
        hidden = group["hidden"][k]
        exact = "0 (hidden)" if hidden else ", ".join(_number(v) for v in group["exact"][k])
        rows.append(f'<tr><td class="num">{elevation:g}°</td><td class="num">{exact}</td>'
                    + "".join(_group_cell(group["models"][n], hidden, k) for n in names) + "</tr>")
    return (f"<details><summary>{escape(group['atmosphere'])}, observer {group['observer_altitude_m']:g} m, "
            f"{escape(group['mode'])} mode ({escape(channels)})</summary>"
            f'<table class="board"><thead><tr><th>sun</th><th>exact {escape(channels)}</th>{head}</tr></thead>'
            "<tbody>" + "".join(rows) + "</tbody></table></details>")


def irradiance_table(entries: list[dict[str, Any]], names: Sequence[str]) -> str:
    """The horizontal irradiance per sky Case: the reference's and each model's diffuse error (HTML).

    Parameters
    ----------
    entries : list of dict
        ``validate.sunlight.horizontal_irradiance_scores``.
    names : sequence of str
        The sun models shown, in order (``model_order``).

    Returns
    -------
    str
        HTML.
    """
    if not entries:
        return ""
    names = list(dict.fromkeys([n for n in names if any(n in e["models"] for e in entries)]
                               + [n for e in entries for n in e["models"]]))
    head = "".join(f"<th>{escape(n)}</th>" for n in names)
    rows = []
    for entry in entries:
        cells = []
        for name in names:
            model = entry["models"].get(name)
            if model is None or "not_covered" in model:
                cells.append('<td class="nc">—</td>')
            else:
                cells.append('<td class="num">' + ", ".join(_percent(v) for v in model["relative_error"]) + "</td>")
        rows.append(f"<tr><td>{escape(entry['id'])}</td>"
                    f'<td class="num">{", ".join(_number(v) for v in entry["global"])}</td>'
                    f'<td class="num">{", ".join(_number(v) for v in entry["diffuse"])}'
                    f'<br><span class="floor">± {", ".join(_number(v) for v in entry["stderr"])}</span></td>'
                    + "".join(cells) + "</tr>")
    return ("<details><summary>Horizontal irradiance of the sky Cases</summary>"
            '<p class="small">Global and diffuse irradiance on a horizontal surface at the observer from the '
            "reference (its sky integrated with cos θ over its pixels, ± its standard error, plus the exact direct "
            "sun), per channel in the mode's irradiance units; for each model the relative error of the diffuse "
            "irradiance of its image on the same pixels, per channel.</p>"
            '<div class="scroll"><table class="board"><thead><tr><th>case</th><th>global</th><th>diffuse</th>'
            f"{head}</tr></thead><tbody>" + "".join(rows) + "</tbody></table></div></details>")


def section(sunlight: dict[str, Any] | None, image: Callable[[bytes, str, str], str],
            order: Sequence[str] = ()) -> str:
    """The sunlight section (module docstring); "" without scores.

    Parameters
    ----------
    sunlight : dict or None
        The suite's sunlight scores (``validate.sunlight.sunlight_scores``).
    image : callable
        ``image(png, alt, css_class)``: an ``<img>`` with the PNG embedded.
    order : sequence of str
        The report's model order.

    Returns
    -------
    str
        HTML.
    """
    if sunlight is None:
        return ""
    direct = sunlight["direct_sun"]
    names = model_order(direct, order)
    atmospheres = list(dict.fromkeys(g["atmosphere"] for g in direct["groups"]))
    figures = []
    for atmosphere in atmospheres:
        png = transmittance_plot(direct, atmosphere, names)
        if png:
            figures.append(image(png, f"direct sun against sun elevation, {atmosphere}", "plot"))
    return "\n".join([
        '<section id="sunlight"><h2>Sunlight</h2>',
        '<p class="small">The sun models against the exact direct sun: float64 transmittance from the top of the '
        "atmosphere to the observer along straight rays (refraction ignored), deterministic, at sun elevations "
        f"{', '.join(f'{e:g}' for e in direct['sun_elevation_deg'])}° and observers at "
        f"{', '.join(f'{h:g}' for h in direct['observer_altitude_m'])} m. Channels: the rgb mode's R, G, B "
        "(transmittance at 680, 550, 440 nm); in spectral mode the CIE X, Y, Z of the attenuated ASTM G173 sun "
        "(its Rec.709 blue is negative for a low sun). Relative error (model − exact)/|exact|; where the ground "
        "hides the sun the exact value is 0 and the score is the absolute error (\"hidden: abs\"). ΔE: CIEDE2000 "
        "of the sun's colour with the exact sun at L* = 100.</p>",
        *figures,
        f"<h3>Errors at low sun (≤ {LOW_SUN_DEG:g}°), worst over atmospheres, observers, modes and channels</h3>",
        low_sun_table(direct, names),
        _reasons(direct, names),
        *(group_table(direct, group, names) for group in direct["groups"]),
        irradiance_table(sunlight["horizontal_irradiance"], order),
        "</section>"])
