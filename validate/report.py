"""The HTML report: one self-contained file that opens offline.

Every picture is embedded as a base64 PNG ``data:`` URI, the comparison's radiance as a JSON
data block (``validate.compare``); there are no external resources, and the page's
Content-Security-Policy forbids fetching any (only ``data:`` images, the inline style, and the
inline scripts of :data:`SCRIPTS` by their hashes). Every user-controlled string (model names and
descriptions, reasons, case ids, atmosphere names, paths, the title, metric names) goes through
``html.escape`` (or, in the data block, JSON with ``<``, ``>``, ``&`` escaped, set as text by the
script). Numbers are shown to 3 significant digits (integers whole). Every table of scores sorts
by a column when its header is clicked (:data:`SORT_SCRIPT`).

Contents, below the statement of which intensity the scores are against (``<p id="intensity">``:
the scalar one of the literature, or that of polarised references, ``results.INTENSITY``):

1. the leaderboard (``validate.leaderboard``): models × main metrics, mean over the
   Cases covered with the worst Case and the mean noise floor; values that were not
   significant against the reference's noise on some Case are greyed and marked ≈; the
   sky Cases in one table and, when there are aerial Cases, the aerial perspective in a
   second (final image on the surfaces, transmittance, in-scattering; and the composite floor);
   then, given the model objects, a table of the models: name, capabilities, description;
2. when the results hold daytime earth-bruneton Cases over a black ground in rgb mode, the RMSE
   of Bruneton 2017 and Hillaire 2020 next to Hillaire's published figure for Bruneton's model
   (``validate.paper_figures``);
3. the gallery, one block per Case: the reference's thumbnail (tone-mapped, ``scenes.preview``)
   with the heat maps' colour bar first, for a polarised reference its degree and angle of linear
   polarisation next (``plots.polarisation_images``), then for each model its thumbnail at the reference's
   exposure and its signed relative-error heat map (``validate.plots``), or its reason when it does
   not cover the Case, wrapped to the window's width (the reference always leads its block);
   then the interactive comparison of one Case at a time (``validate.compare``);
4. per Case: radiance along the solar almucantar and the principal plane with the
   reference's ±2·stderr band, maps of the reference's luminance and u′v′, and every
   model's metrics; for an aerial Case instead of the curves and maps, the distance plot
   of the distance ladder (in-scattering and transmittance against distance, ±2·stderr
   band, ``plots.distance_plot``) or the image rows of the terrain (the reference, each
   model's final image at its exposure, the relative error of the final image, of the
   transmittance and of the in-scattering), and two tables, each captioned: the final image
   over every pixel it scores, and the aerial terms on the surface pixels only;
5. error against sun elevation per group of Cases that share atmosphere and observer;
6. given the suite's sunlight scores (``validate.sunlight``), the sun models against the exact
   direct sun and the horizontal irradiance of the sky Cases (``validate.sunlight_report``);
7. the research experiments found beside the report (``skyref experiment``: their findings, tables
   and figures, ``validate.experiments.report``);
8. given a ``validation.json`` of ``skyref validate``, each check's figure, tolerance, verdict and
   seconds (``validate.validation_report``).

The page carries :data:`IMAGE_CHECK_SCRIPT`, which marks ``<body>`` with
``data-images-ok="true"`` once every image has decoded (``"false"`` otherwise), so a
headless browser can verify the file (tests/validate/test_report.py).
"""

import base64
import datetime
import hashlib
import math
import os
from collections.abc import Sequence
from html import escape
from pathlib import Path
from typing import Any

import numpy as np

from skyref.files import atomic_output
from skyref.validate import compare, paper_figures, plots, sunlight_report, validation_report
from skyref.validate.aerial import surface_pixels
from skyref.validate.experiments import report as experiments_report
from skyref.validate.experiments.result import read_results
from skyref.validate.leaderboard import (NOISE_FLOOR_PREFIX, NOT_SCORED, SIGNIFICANT_PREFIX, aerial_leaderboard,
                                         aerial_metrics, leaderboard, main_metrics, number)
from skyref.validate.leaderboard import description as metric_description
from skyref.validate.results import INTENSITY, polarized

REPORT_NAME = "report.html"
"""The file name used when ``write_report`` is given a folder."""

#: Sets data-images-ok on <body> after the load event: "true" if every <img> decoded
#: (complete with a natural width > 0), else "false"; data-images-bad counts the failures.
#: Only for automated checks; it changes nothing a reader sees.
IMAGE_CHECK_SCRIPT = (
    "window.addEventListener('load',function(){var b=0,i,m=document.images;"
    "for(i=0;i<m.length;i++){if(!(m[i].complete&&m[i].naturalWidth>0))b++;}"
    "document.body.setAttribute('data-images-bad',String(b));"
    "document.body.setAttribute('data-images-ok',b===0?'true':'false');});"
)

#: Makes every ``table.sortable`` sort its body rows by a column when that header is clicked (a header's
#: own title, a metric's description, is kept, with "(click to sort)" after it):
#: ascending first, then descending; by ``data-value`` as numbers where the cell has one (an empty
#: one, no value, sorts last either way), else by the cell's text.
SORT_SCRIPT = r"""(function(){
function key(cell){if(!cell)return null;var v=cell.getAttribute('data-value');
 if(v===null)return cell.textContent.trim().toLowerCase();return v===''?null:parseFloat(v);}
function sort(table,column,th){var body=table.tBodies[0],rows=Array.prototype.slice.call(body.rows),
 up=th.getAttribute('aria-sort')!=='ascending';
 rows.sort(function(a,b){var x=key(a.cells[column]),y=key(b.cells[column]);
  if(x===null||y===null)return (x===null)-(y===null);
  return (x<y?-1:x>y?1:0)*(up?1:-1);});
 rows.forEach(function(row){body.appendChild(row);});
 Array.prototype.forEach.call(th.parentNode.cells,function(h){h.removeAttribute('aria-sort');});
 th.setAttribute('aria-sort',up?'ascending':'descending');}
Array.prototype.forEach.call(document.querySelectorAll('table.sortable'),function(table){
 Array.prototype.forEach.call(table.tHead.rows[0].cells,function(th,column){
  th.title=th.title?th.title+' (click to sort)':'sort by this column';
  th.addEventListener('click',function(){sort(table,column,th);});});});})();"""

STYLE = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;margin:1.5em;color:#222;background:#fff}
h1{margin-bottom:.2em} h2{margin-top:1.6em;border-bottom:1px solid #ccc}
.meta{color:#555;font-size:.9em}
table{border-collapse:collapse;margin:.5em 0}
th,td{border:1px solid #ccc;padding:.25em .5em;vertical-align:top}
th{background:#f3f3f3}
table.board td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
.floor{color:#777;font-size:.8em}
.ns{color:#999;font-style:italic}
td.nc,p.nc{color:#a33;font-style:italic;max-width:18em}
.scroll{overflow-x:auto}
img.thumb{width:256px;height:auto;image-rendering:pixelated;display:block}
img.plot{max-width:100%;height:auto;display:block;margin:.3em 0}
img.bar{width:auto;max-width:100%;height:auto;display:block}
table.sortable th{cursor:pointer}
th[aria-sort=ascending]::after{content:" ▲"} th[aria-sort=descending]::after{content:" ▼"}
table caption{text-align:left;font-size:.9em;font-weight:bold;padding:.2em 0}
.case-block{margin:.8em 0 1.4em}
.case-block h3{margin:.2em 0}
.tiles{display:flex;flex-wrap:wrap;gap:.6em}
figure.tile{margin:0;width:256px;overflow-wrap:anywhere}
figure.tile figcaption{font-weight:bold;font-size:.9em}
figure.ref{outline:2px solid #444;outline-offset:2px}
table.models td:first-child{white-space:nowrap} td.description{font-size:.85em}
.small{font-size:.8em}
.figure-row{display:flex;flex-wrap:wrap;gap:1em}
details{margin:.3em 0}
code{font-size:.9em}
.pass{color:#176a1e;font-weight:bold} .fail{color:#a33;font-weight:bold}
pre{white-space:pre-wrap;max-height:24em;overflow:auto}
""" + compare.STYLE

SCRIPTS = (IMAGE_CHECK_SCRIPT, SORT_SCRIPT, compare.SCRIPT)
"""The page's inline scripts, each allowed by its hash in the Content-Security-Policy."""


def _csp_hash(text: str) -> str:
    return "'sha256-" + base64.b64encode(hashlib.sha256(text.encode("utf-8")).digest()).decode("ascii") + "'"


CONTENT_SECURITY_POLICY = (f"default-src 'none'; img-src data:; style-src {_csp_hash(STYLE)}; "
                           f"script-src {' '.join(_csp_hash(script) for script in SCRIPTS)}; base-uri 'none'; "
                           "form-action 'none'")


def write_report(path: str | os.PathLike, results: list, title: str = "skyref report",
                 sunlight: dict[str, Any] | None = None, experiments: list[dict[str, Any]] | None = None,
                 validation: dict[str, Any] | None = None, models: Sequence[Any] | None = None) -> Path:
    """Write the HTML report of ``results`` (``CaseResult``s) to ``path`` atomically and return its path.

    Parameters
    ----------
    path : str or os.PathLike
        The file; if it is an existing folder the file is ``path/report.html``.
    results : list of CaseResult
        The run's results.
    title : str
        The page's title.
    sunlight : dict, optional
        The suite's sunlight scores (``validate.sunlight.sunlight_scores``), shown in a section of their
        own.
    experiments : list of dict, optional
        Research experiment results (``validate.experiments.result.read_results``); by default those
        found in ``experiments/`` beside the report.
    validation : dict, optional
        A ``validation.json`` document of ``skyref validate`` (``validate.checks.read_validation``), shown
        in a section of its own.
    models : sequence, optional
        The model objects scored (``name``, ``description``, ``capabilities``), for the table of models and
        the leaderboards' tooltips; without them no descriptions are shown.

    Returns
    -------
    Path
        The file written.
    """
    path = Path(path)
    if path.is_dir():
        path = path / REPORT_NAME
    text = report_html(results, title, sunlight, read_results(path.parent) if experiments is None else experiments,
                       validation, models)
    with atomic_output(path, ".html") as temporary:
        temporary.write_text(text, encoding="utf-8")
    return path


def report_html(results: list, title: str = "skyref report", sunlight: dict[str, Any] | None = None,
                experiments: list[dict[str, Any]] | None = None, validation: dict[str, Any] | None = None,
                models: Sequence[Any] | None = None) -> str:
    """The report as one HTML string (module docstring).

    Parameters
    ----------
    results, title, sunlight, experiments, validation, models
        As for ``write_report`` (``experiments`` None: none).

    Returns
    -------
    str
        The page.
    """
    board, aerial_board = leaderboard(results), aerial_leaderboard(results)
    order = [entry["name"] for entry in board["models"]]
    order += [entry["name"] for entry in aerial_board["models"] if entry["name"] not in order]
    described = {str(model.name): model for model in reversed(models or [])}  # the first of a name wins
    descriptions = {name: str(getattr(model, "description", "")) for name, model in described.items()}
    anchors = {id(result): f"case-{i}" for i, result in enumerate(results)}
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    comparison = compare.section(results, order)
    scored = [
        _leaderboard_section(board, "leaderboard", "Leaderboard", SKY_BOARD_NOTE, descriptions)
        if board["cases"] or not aerial_board["cases"] else "",
        _leaderboard_section(aerial_board, "aerial-leaderboard", "Aerial perspective", _aerial_board_note(aerial_board),
                             descriptions) if aerial_board["cases"] else "",
        _models_section(described, order),
        _paper_section(paper_figures.hillaire_2020_comparison(results)),
        _gallery_section(results, order, anchors),
        comparison,
        _cases_section(results, order, anchors),
        _trend_section(results, order),
    ] if results or not (experiments or validation) else []  # a page of experiments or checks only has no Cases
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f'<meta http-equiv="Content-Security-Policy" content="{escape(CONTENT_SECURITY_POLICY)}">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{escape(str(title))}</title>",
        f"<style>{STYLE}</style></head>",
        "<body>",
        f"<h1>{escape(str(title))}</h1>",
        f'<p class="meta">{len(results)} case(s), {len(order)} model(s); generated {stamp}. '
        f"Radiance is in each Case's mode units: in rgb mode {plots.radiance_unit('rgb')}, each channel at "
        f"its wavelength; in spectral mode linear Rec.709 of the ASTM G173 sun, {plots.radiance_unit('spectral')}. "
        "Relative metrics are fractions (0.01 = 1 %). Click a table's header to sort by it.</p>"
        + _intensity_statement(results) if scored else f'<p class="meta">Generated {stamp}.</p>',
        *scored,
        sunlight_report.section(sunlight, _img, order),
        experiments_report.section(experiments or [], _img),
        validation_report.section(validation),
        *(f"<script>{script}</script>" for script in SCRIPTS if script is not compare.SCRIPT or comparison),
        "</body></html>",
    ]
    return "\n".join(parts) + "\n"


# --- sections ------------------------------------------------------------------------

#: What the references' intensity is, after ``results.INTENSITY`` (HTML text), by whether they are polarised.
INTENSITY_NOTE = {False: "each reference solves the scalar radiative transfer equation, without polarisation "
                         "(skyref suite --polarized scores against polarised references).",
                  True: "each reference solves the vector radiative transfer equation for the Stokes vector "
                        "(skyref suite --polarized, or a polarised reference); its R, G, B are the intensity I, "
                        "a few per cent from the scalar solution. The images section shows each Case's degree "
                        "and angle of linear polarisation beside its reference."}


def _intensity_statement(results: list) -> str:
    """Which intensity the scores are against: ``<p id="intensity" data-intensity="scalar|polarised">``."""
    polarised = polarized(r.case for r in results)
    return (f'<p id="intensity" class="meta" data-intensity="{"polarised" if polarised else "scalar"}">'
            f"<strong>Scores against {escape(INTENSITY[polarised])}</strong>: {INTENSITY_NOTE[polarised]}</p>")


SKY_BOARD_NOTE = ("Mean over the sky Cases each model covers (sorted by mean rrmse), the worst Case, and the mean "
                  "noise floor: the same metric for the reference's own Monte Carlo noise, below which a difference "
                  "cannot be resolved.")


def _aerial_board_note(board: dict[str, Any]) -> str:
    """What the aerial leaderboard's columns are (plain text, to be escaped)."""
    floor = board["composite_floor"]
    return ("Mean over the aerial Cases each model covers (sorted by mean final_rrmse). final_*: the model's "
            "final image on the surface pixels, the reference's surface radiance through the model's "
            "transmittance plus its in-scattering (what an engine with a G-buffer computes), against the "
            "reference radiance; transmittance_*, inscatter_*: the two terms against the reference's "
            "transmittance and in-scattering channels. Composite floor: the reference's own "
            "surface·transmittance + inscatter against its radiance, the final_rrmse of a perfect model "
            f"(mean {_number(floor['rrmse'])}, worst Case {_number(floor['max_rrmse'])}); in spectral mode it "
            "holds the reduction of the product to Rec.709.")


def _leaderboard_section(board: dict[str, Any], section_id: str, title: str, note: str,
                         descriptions: dict[str, str]) -> str:
    """A leaderboard table (sortable) with its notes; a model's description is its name's tooltip."""
    metrics = board["metrics"]
    head = "".join(_metric_th(m) for m in metrics)
    rows = []
    for rank, entry in enumerate(board["models"], start=1):
        name = str(entry["name"])
        cells = [_num_td(rank, str(rank)), _name_td(name, descriptions),
                 _num_td(entry["covered"], f'{entry["covered"]}/{entry["covered"] + entry["not_covered"]}')]
        for metric in metrics:
            mean, worst = entry["mean"].get(metric), entry["max"].get(metric)
            floor = entry["noise_floor"].get(metric)
            significant = entry["significant"].get(metric)
            text = _value(mean, significant is False)
            if worst is not None and entry["counted"].get(metric, 0) > 1:
                text += f' <span class="floor">max {_number(worst)}</span>'
            if floor is not None:
                text += f'<br><span class="floor">noise {_number(floor)}</span>'
            if entry["significant_cases"].get(metric, 0) < entry["known_cases"].get(metric, 0):
                text += (f'<br><span class="floor">significant {entry["significant_cases"][metric]}'
                         f'/{entry["known_cases"][metric]}</span>')
            cells.append(_num_td(mean, text))
        cells.append(_num_td(entry["seconds"], _number(entry["seconds"])))
        rows.append("<tr>" + "".join(cells) + "</tr>")
    missing = [f"<li>{escape(str(entry['name']))}: "
               + "; ".join(f"{escape(str(c['case']))} ({escape(str(c['reason']))})" for c in entry["not_covered_cases"])
               + "</li>" for entry in board["models"] if entry["not_covered"]]
    return "\n".join([
        f'<section id="{section_id}"><h2>{escape(title)}</h2>',
        '<table class="board sortable"><thead><tr><th>#</th><th>model</th><th>cases</th>' + head
        + "<th>seconds</th></tr></thead><tbody>",
        *(rows or [f'<tr><td colspan="{len(metrics) + 4}">no models scored</td></tr>']),
        "</tbody></table>",
        f'<p class="small">{escape(note)} <span class="ns">≈ grey values</span> were not significant '
        "against that noise on at least one Case.</p>",
        ("<p class=\"small\">Not covered:</p><ul class=\"small\">" + "".join(missing) + "</ul>") if missing else "",
        "</section>",
    ])


def _models_section(models: dict[str, Any], order: list[str]) -> str:
    """The table of the models (name → model object).

    Columns name, capabilities, description; those of the report's ``order`` first; "" without models.
    """
    if not models:
        return ""
    rows = []
    for name in [n for n in order if n in models] + [n for n in models if n not in order]:
        capabilities = ", ".join(sorted(str(c) for c in getattr(models[name], "capabilities", ()) or ())) or "—"
        rows.append(f"<tr><td>{escape(name)}</td><td>{escape(capabilities)}</td>"
                    f'<td class="description">{escape(str(getattr(models[name], "description", "")))}</td></tr>')
    return "\n".join(['<section id="models"><h2>Models</h2>',
                      '<table class="models"><thead><tr><th>model</th><th>capabilities</th><th>description</th>'
                      "</tr></thead><tbody>", *rows, "</tbody></table></section>"])


PAPER_SECTION_TITLE = "Bruneton 2017 and Hillaire 2020 against Hillaire's published figure"

STATUS_TEXT = {"agrees": "agrees", "higher": "higher", "lower": "lower", "unresolved": "reference too noisy"}
"""How each channel's status (``paper_figures.channel_status``) reads in the report."""


def _paper_section(comparison: dict[str, Any] | None) -> str:
    """``paper_figures.hillaire_2020_comparison`` next to the paper's RMSE; "" without matching Cases."""
    if comparison is None:
        return ""
    names = list(comparison["models"])
    head = "".join(f"<th>{escape(n)}</th>" for n in names)
    return "\n".join([
        f'<section id="paper-hillaire-2020"><h2>{escape(PAPER_SECTION_TITLE)}</h2>',
        f'<p class="small">{_paper_definition(comparison)}</p>',
        '<table class="board"><thead><tr><th>model</th><th>cases</th><th>RMSE ×10⁻³</th>'
        "<th>noise-corrected ×10⁻³</th><th>reference noise ×10⁻³</th><th>paper ×10⁻³</th><th>agreement</th>"
        "</tr></thead><tbody>",
        *(_paper_model_row(name, summary, comparison["paper"]) for name, summary in comparison["models"].items()),
        "</tbody></table>",
        f'<p class="small">{escape(paper_figures.SETUP_DIFFERENCES)}</p>',
        '<details><summary>RMSE per Case (×10⁻³, R, G, B)</summary><table class="board"><thead><tr>'
        f"<th>case</th><th>sun [deg]</th><th>reference noise</th>{head}</tr></thead><tbody>",
        *(_paper_case_row(case, names) for case in comparison["cases"]),
        "</tbody></table></details>",
        "</section>"])


def _paper_definition(comparison: dict[str, Any]) -> str:
    """What the paper reports, what we compute, and what agreement means (HTML text)."""
    factor = comparison["factor"]
    return ("Hillaire 2020 (\u201cA Scalable and Production Ready Sky and Atmosphere Rendering Technique\u201d, "
            "EGSR 2020) reports the daytime RMSE of Bruneton's model against his path tracer as "
            f"({_milli(comparison['paper'])})×10⁻³ in R, G, B. Ours, on the {len(comparison['cases'])} Case(s) "
            "of this run with his setup (rgb mode, earth-bruneton over a black ground, sun at least "
            f"{paper_figures.DAYTIME_SUN_DEG:g}° high, a ground view): per channel, the root mean square of "
            "model − reference over the sky pixels the metrics use (elevation ≥ 0, each pixel the same weight), "
            "in the rgb mode's units (radiance per unit top-of-atmosphere solar irradiance, sr⁻¹: the paper's "
            "normalised sun; no exposure), averaged over the Cases. The reference's own noise "
            "N = √mean(stderr²) is what a perfect model would read; the noise-corrected RMSE is "
            f"√max(RMSE² − N², 0). Ours agrees when the noise-corrected RMSE is within a factor {factor:g} of "
            f"the paper's value in every channel; a channel whose noise N is at least the paper's value/{factor:g} "
            "cannot confirm that (render the reference with more samples).")


def _paper_model_row(name: str, summary: dict[str, Any], paper: list[float]) -> str:
    statuses = ", ".join(f"{c} {STATUS_TEXT[s]}" for c, s in zip("RGB", summary["status"]))
    cells = [str(summary["cases"]), _milli(summary["rmse"]), _milli(summary["corrected"]), _milli(summary["noise"]),
             _milli(paper)]
    return (f"<tr><td>{escape(name)}</td>" + "".join(f'<td class="num">{cell}</td>' for cell in cells)
            + f"<td>{escape(summary['verdict'])} ({statuses})</td></tr>")


def _paper_case_row(case: dict[str, Any], names: list[str]) -> str:
    cells = [_milli(case["models"][n]["rmse"]) if n in case["models"] else "—" for n in names]
    return (f"<tr><td>{escape(str(case['case_id']))}</td><td class=\"num\">{_number(case['sun_elevation_deg'])}</td>"
            + "".join(f'<td class="num">{cell}</td>' for cell in [_milli(case["noise"]), *cells]) + "</tr>")


def _gallery_section(results: list, order: list[str], anchors: dict[int, str]) -> str:
    """The Images section: one block per Case (:func:`_gallery_block`)."""
    bar = _img(plots.heat_colour_bar(), "colour bar of the relative-error heat maps", "bar")
    return "\n".join([
        '<section id="gallery"><h2>Images</h2>',
        '<p class="small">Each model at the reference\'s exposure, and below it the signed relative error '
        "of its luminance-like value (0.2126 R + 0.7152 G + 0.0722 B), (model − ref)/ref, clipped at "
        f"±{100 * plots.HEAT_LIMIT:g} %: red too bright, blue too dark, grey not scored.</p>",
        *(_gallery_block(result, order, anchors[id(result)], bar) for result in results),
        "</section>"])


def _gallery_block(result, order: list[str], anchor: str, bar: str) -> str:
    """One Case's gallery block: its link and summary, then its tiles.

    Its link and summary, then its tiles wrapped to the window: the reference (with its exposure and the
    colour ``bar``) first, then each model of ``order``.
    """
    exposure = plots.reference_exposure(result)
    reference = _tile("reference", _img(plots.thumbnail(result.reference.radiance, exposure),
                                        f"reference of {result.case_id}", "thumb")
                      + f'<span class="small">exposure {_number(exposure)}</span>' + bar, "ref")
    tiles = [reference, *_polarisation_tiles(result), *(_model_tile(result, name, exposure) for name in order)]
    return (f'<div class="case-block"><h3><a href="#{anchor}">{escape(str(result.case_id))}</a></h3>'
            f'<p class="small">{escape(_case_summary(result.case))}</p>'
            f'<div class="tiles">{"".join(tiles)}</div></div>')


def _polarisation_tiles(result) -> list[str]:
    """A polarised reference's degree and angle of linear polarisation tiles (``plots.polarisation_images``).

    None for a scalar reference.
    """
    images = plots.polarisation_images(result)
    if images is None:
        return []
    degree, angle, largest = images
    return [_tile("DoLP", _img(degree, f"degree of linear polarisation of {result.case_id}", "thumb")
                  + f'<span class="small">degree of linear polarisation, black 0 to white 1; largest '
                    f"{_number(largest)}</span>", "pol"),
            _tile("AoLP", _img(angle, f"angle of linear polarisation of {result.case_id}", "thumb")
                  + '<span class="small">angle of linear polarisation from the image\'s up toward its left: '
                    "hue 0° red, 60° green, 120° blue; brightness the degree</span>", "pol")]


def _tile(caption: str, body: str, css_class: str = "") -> str:
    """A gallery tile: ``caption`` (plain text) over ``body`` (HTML)."""
    return f'<figure class="tile {css_class}"><figcaption>{escape(caption)}</figcaption>{body}</figure>'


def _no_image(result, model) -> str | None:
    """Why ``model`` (a ModelResult or None) has no image to show on ``result``'s Case (HTML), or None."""
    if model is None:
        return NOT_SCORED
    if model.not_covered is not None or model.image is None:
        reason = model.not_covered if model.not_covered is not None else "no image"
        return f"not covered: {escape(str(reason))}"
    if np.shape(model.image) != np.shape(result.reference.radiance):
        return (f"image shape {escape(str(np.shape(model.image)))} differs from the reference's "
                f"{escape(str(np.shape(result.reference.radiance)))}")
    return None


def _model_tile(result, name: str, exposure: float) -> str:
    """A model's tile: its thumbnail at ``exposure``, its heat map and rrmse, or why it has none."""
    model = result.models.get(name)
    reason = _no_image(result, model)
    if reason is not None:
        return _tile(name, f'<p class="nc">{reason}</p>', "nc")
    error = plots.relative_error(result, model.image)
    rrmse = number((model.metrics or {}).get("rrmse"))
    text = "" if rrmse is None else (
        f'<span class="small">rrmse {_value(rrmse, model.metrics.get(SIGNIFICANT_PREFIX + "rrmse") is False)}</span>')
    return _tile(name, _img(plots.thumbnail(model.image, exposure), f"{name} on {result.case_id}", "thumb")
                 + _img(plots.heat_map(error), f"relative error of {name} on {result.case_id}", "thumb") + text)


def _cases_section(results: list, order: list[str], anchors: dict[int, str]) -> str:
    parts = ['<section id="cases"><h2>Cases</h2>']
    for result in results:
        reference = result.reference
        render = (getattr(reference, "metadata", None) or {}).get("render") or {}
        record = ", ".join(f"{escape(str(k))} {_text(render[k])}"
                           for k in ("integrator", "spp", "passes", "seed", "max_depth", "seconds") if k in render)
        parts += [f'<h3 id="{anchors[id(result)]}">{escape(str(result.case_id))}</h3>',
                  f'<p class="meta">{escape(_case_summary(result.case))}<br>reference '
                  f"<code>{escape(str(getattr(reference, 'path', '')))}</code>"
                  + (f"<br>render: {record}" if record else "") + "</p>"]
        if result.aerial is None:
            parts.append(_sky_figures(result, order))
        else:
            parts.append(_aerial_figures(result, order))
        parts.append(_metrics_table(result, order))
        if result.aerial is not None:
            parts.append(_aerial_terms_table(result, order))
    parts.append("</section>")
    return "\n".join(parts)


def _sky_figures(result, order: list[str]) -> str:
    """The curves along the almucantar and the principal plane, and the reference's maps."""
    parts = []
    for curve, where in (("almucantar", "the solar almucantar"), ("principal", "the principal plane")):
        png = plots.curve_plot(result, curve, order)
        parts.append(_img(png, f"radiance along {where}, {result.case_id}", "plot") if png
                     else f'<p class="small">No scored pixel on {where}.</p>')
    maps = plots.reference_maps(result)
    if maps:
        parts.append(_img(maps, f"luminance and chromaticity of the reference, {result.case_id}", "plot"))
    return "\n".join(parts)


def _aerial_figures(result, order: list[str]) -> str:
    """The distance plot of a distance-ladder Case, the image rows of a terrain Case."""
    if result.case.scene == "distance-ladder":
        png = plots.distance_plot(result, order)
        return (_img(png, f"in-scattering and transmittance against distance, {result.case_id}", "plot") if png
                else '<p class="small">No pixel sees a whole ladder panel.</p>')
    if result.case.scene == "terrain":
        return _aerial_image_rows(result, order)
    return ""


def _aerial_image_rows(result, order: list[str]) -> str:
    """The rows of an aerial Case's images: the reference's, then each model's.

    The reference (image, transmittance, in-scattering), then per model its final image at the
    reference's exposure and the relative errors of its final image, transmittance and in-scattering on
    the heat maps' scale.
    """
    exposure = plots.reference_exposure(result)
    buffers = result.aerial
    surfaces = surface_pixels(result)
    bar = _img(plots.heat_colour_bar(), "colour bar of the relative-error heat maps", "bar")
    rows = ["<tr><td>reference</td><td>" + _img(plots.thumbnail(result.reference.radiance, exposure),
                                                f"reference of {result.case_id}", "thumb") + "</td><td></td><td>"
            + _img(plots.thumbnail(buffers.transmittance[0], 1.0), f"reference transmittance, {result.case_id}",
                   "thumb") + "</td><td>"
            + _img(plots.thumbnail(buffers.inscatter[0], exposure), f"reference in-scattering, {result.case_id}",
                   "thumb") + "</td></tr>"]
    for name in order:
        model = result.models.get(name)
        if model is None:
            continue
        if model.not_covered is not None or model.image is None:
            rows.append(f'<tr><td>{escape(str(name))}</td><td class="nc" colspan="4">not covered: '
                        f"{escape(str(model.not_covered or 'no image'))}</td></tr>")
            continue
        maps = {"final image": plots.relative_error(result, model.image)}
        if model.aerial is not None:  # an engine's image comes without its terms
            maps["transmittance"] = plots.signed_relative_error(model.aerial.transmittance, buffers.transmittance[0],
                                                                surfaces)
            maps["in-scattering"] = plots.signed_relative_error(model.aerial.inscatter, buffers.inscatter[0], surfaces)
        cells = ["<td>" + _img(plots.heat_map(error), f"relative error of the {label} of {name}", "thumb") + "</td>"
                 for label, error in maps.items()]
        rows.append(f"<tr><td>{escape(str(name))}</td><td>"
                    + _img(plots.thumbnail(model.image, exposure), f"{name} on {result.case_id}", "thumb") + "</td>"
                    + "".join(cells) + "<td></td>" * (3 - len(cells)) + "</tr>")
    return "\n".join([
        '<div class="scroll aerial-images"><table><thead><tr><th></th><th>image</th><th>error</th>'
        "<th>transmittance error</th><th>in-scattering error</th></tr></thead><tbody>",
        *rows, "</tbody></table></div>", bar,
        '<p class="small">Each model\'s final image (the reference\'s surface radiance through the model\'s '
        "transmittance plus its in-scattering; its sky where it has one) at the reference's exposure, and the "
        "signed relative error of the luminance-like value of the final image, of the transmittance and of the "
        "in-scattering, on the scale of the gallery's heat maps; grey is not scored. The reference's "
        "transmittance is shown at exposure 1.</p>"])


def _aerial_terms_table(result, order: list[str]) -> str:
    """The aerial terms table of a Case: per covering model its scores on the surfaces.

    Which pixels its final image scores, the final image's rrmse on the surfaces and the rrmse and mean
    relative error of its transmittance and in-scattering, with noise floors; and the Case's composite
    floor.
    """
    head = ("<th>model</th><th>final image covers</th><th>final rrmse</th><th>transmittance rrmse</th>"
            "<th>in-scattering rrmse</th><th>in-scattering mean_rel_err</th>")
    rows = []
    for name in order:
        model = result.models.get(name)
        if model is None or model.not_covered is not None or model.aerial is None:
            continue
        flat = aerial_metrics(model)
        cells = [f"<td>{escape(str(name))}</td>", f'<td class="small">{escape(model.aerial.final_covers)}</td>']
        cells += [_num_td(flat.get(key), _metric_cell(flat, key))
                  for key in ("final_rrmse", "transmittance_rrmse", "inscatter_rrmse", "inscatter_mean_rel_err")]
        rows.append("<tr>" + "".join(cells) + "</tr>")
    floor = ("Composite floor of this Case: the reference's own surface·transmittance + inscatter against its "
             f"radiance on the surfaces, rrmse {_metric_cell(result.composite_floor or {}, 'rrmse')}.")
    if not rows:
        return f'<p class="small">{floor}</p>'
    return ('<table class="board sortable aerial-terms"><caption>On the surface pixels only: the final image and '
            "the aerial perspective's two terms</caption><thead><tr>" + head + "</tr></thead><tbody>"
            + "".join(rows) + '</tbody></table><p class="small">The first table scores the final image on every '
            "pixel it covers, sky included where the model draws one; this one only the surface pixels, where an "
            f"engine composites the terms (the aerial leaderboard's final_*). {floor}</p>")


def _metric_cell(metrics: dict[str, Any], key: str) -> str:
    """A metric with its noise floor below it, greyed when not significant (HTML)."""
    text = _value(metrics.get(key), metrics.get(SIGNIFICANT_PREFIX + key) is False)
    floor = number(metrics.get(NOISE_FLOOR_PREFIX + key))
    return text if floor is None else text + f'<br><span class="floor">noise {_number(floor)}</span>'


def _metrics_table(result, order: list[str]) -> str:
    covered = [name for name in order if name in result.models
               and result.models[name].not_covered is None and result.models[name].image is not None]
    if not covered:
        return '<p class="small">No model covers this Case.</p>'
    columns = main_metrics()
    head = "<th>model</th>" + "".join(_metric_th(m) for m in columns) + "<th>seconds</th>"
    rows, details = [], []
    for name in covered:
        model = result.models[name]
        metrics = model.metrics or {}
        cells = [f"<td>{escape(str(name))}</td>"]
        cells += [_num_td(metrics.get(metric), _metric_cell(metrics, metric)) for metric in columns]
        cells.append(_num_td(model.seconds, _number(model.seconds)))
        rows.append("<tr>" + "".join(cells) + "</tr>")
        details.append(f"<details><summary>all metrics of {escape(str(name))}</summary>"
                       f"{_all_metrics(metrics)}</details>")
    caption = ("Over the whole image: the final image on every pixel it scores (surfaces and sky, see below)"
               if result.aerial is not None else "Over the sky pixels scored")
    return (f'<table class="board sortable"><caption>{caption}</caption><thead><tr>' + head + "</tr></thead><tbody>"
            + "".join(rows) + "</tbody></table>" + "".join(details))


def _all_metrics(metrics: dict[str, Any]) -> str:
    """Every metric key and value, nested dicts (``by_mask``) as nested lists."""
    items = []
    for key, value in metrics.items():
        if isinstance(value, dict):
            items.append(f"<li>{escape(str(key))}: {_all_metrics(value)}</li>")
        else:
            items.append(f"<li>{escape(str(key))}: {_text(value)}</li>")
    return '<ul class="small">' + "".join(items) + "</ul>"


def _trend_section(results: list, order: list[str]) -> str:
    parts = []
    for label, group in plots.sun_elevation_groups(results):
        if len({r.case.sun_elevation for r in group}) < 2:
            continue
        png = plots.error_vs_sun_elevation_plot(group, "rrmse", label, order)
        if png:
            parts.append(f"<h3>{escape(label)}</h3>" + _img(png, f"rrmse against sun elevation, {label}", "plot"))
    if not parts:
        parts = ['<p class="small">No group of Cases differs only in the sun elevation.</p>']
    return '<section id="trends"><h2>Error against sun elevation</h2>\n' + "\n".join(parts) + "\n</section>"


# --- helpers -------------------------------------------------------------------------

def _case_summary(case) -> str:
    """One line: atmosphere, sun, observer, camera, mode (plain text, to be escaped)."""
    try:
        atmosphere = f"{case.atmosphere.name}, ground albedo {case.atmosphere.ground_albedo:g}"
    except AttributeError:
        atmosphere = "?"
    camera = getattr(case, "camera", {}) or {}
    if camera.get("projection") == "directions":
        size = f"({len(camera.get('directions') or [])})"
    else:
        size = f"{camera.get('width', '?')}×{camera.get('height', '?')}"
    return (f"{atmosphere}; sun elevation {math.degrees(case.sun_elevation):.2f}°, azimuth "
            f"{math.degrees(case.sun_azimuth):.1f}°; observer {case.observer_altitude:g} m; "
            f"{camera.get('projection', '?')} {size}; {case.mode} mode")


def _milli(values: list[float]) -> str:
    """Values in units of 10⁻³, two decimals, e.g. "1.40, 2.30, 6.10"."""
    return ", ".join(f"{1e3 * v:.2f}" for v in values)


def _img(png: bytes, alt: str, css_class: str) -> str:
    data = base64.b64encode(png).decode("ascii")
    return f'<img class="{css_class}" alt="{escape(str(alt))}" src="data:image/png;base64,{data}">'


def _number(value: Any) -> str:
    """``value`` as the page prints it.

    An integer whole, another number to 3 significant digits without an exponent from 0.001 to 10⁶
    (5.877978 → "5.88", 1234.5 → "1230"), "—" for none.
    """
    finite = number(value)
    if finite is None:
        return "—"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    return f"{float(f'{finite:.3g}'):g}"


def _text(value: Any) -> str:
    """A number as :func:`_number`, anything else escaped (HTML)."""
    return _number(value) if number(value) is not None else escape(str(value))


def _num_td(value: Any, html: str) -> str:
    """A numeric table cell showing ``html``, sorted by ``value`` ("" when it has none: sorts last)."""
    finite = number(value)
    return f'<td class="num" data-value="{"" if finite is None else repr(finite)}">{html}</td>'


def _metric_th(key: str) -> str:
    """A metric's column head, its registry description (``leaderboard.description``) as the tooltip."""
    description = metric_description(key)
    title = f' title="{escape(description)}"' if description else ""
    return f"<th{title}>{escape(key)}</th>"


def _name_td(name: str, descriptions: dict[str, str]) -> str:
    """A model's name cell, its description as the tooltip when known."""
    description = descriptions.get(name)
    title = f' title="{escape(description)}"' if description else ""
    return f"<td{title}>{escape(name)}</td>"


def _value(value: Any, not_significant: bool) -> str:
    """A metric value, greyed and marked ≈ when not significant."""
    text = _number(value)
    if not_significant and number(value) is not None:
        return f'<span class="ns" title="not significant against the reference\'s noise">≈{text}</span>'
    return text
