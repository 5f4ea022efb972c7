"""What a research experiment produces, and how it is stored in its output folder.

An experiment writes into ``<output>/experiments/``: one PNG per figure,
``<name>-<figure>.png``, and ``<name>.json`` (layout in docs/CONTRACT.md) holding its
title, variant, run time, a few sentences of findings, one table for the report and every
number it measured. Each file is written atomically (``skyref.files.atomic_output``), the
JSON last, so a JSON found there names figures that exist. ``read_results`` reads them
back for the report (``validate.experiments.report``).
"""

import io
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure as MplFigure

from skyref.files import atomic_output

#: The sub-folder of an output folder that holds the experiments' files.
FOLDER = "experiments"
#: The first bytes of every PNG file: ``read_results`` takes only files that start with them.
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_NAME = re.compile(r"[a-z0-9][a-z0-9-]*")


@dataclass(frozen=True)
class Figure:
    """One figure: a short ``name`` (lower case, digits, hyphens), a caption and its PNG bytes."""

    name: str
    caption: str
    png: bytes


@dataclass
class ExperimentResult:
    """An experiment's outcome.

    ``findings`` (sentences), ``table`` ({"columns": [...], "rows": [[...], ...]}, the headline
    numbers), ``numbers`` (everything measured, JSON-ready), ``figures``; ``seconds`` of wall time (set
    by ``run_experiment``); ``variant`` "quick" or "full".
    """

    name: str
    title: str
    variant: str
    findings: list[str]
    table: dict[str, list]
    numbers: dict[str, Any]
    figures: list[Figure] = field(default_factory=list)
    seconds: float = 0.0

    def to_json(self) -> dict[str, Any]:
        """The experiment's JSON document (docs/CONTRACT.md), strict JSON, figures by file name."""
        return json_ready({"name": self.name, "title": self.title, "variant": self.variant, "seconds": self.seconds,
                           "findings": self.findings, "table": self.table, "numbers": self.numbers,
                           "figures": [{"file": figure_file(self.name, f.name), "caption": f.caption}
                                       for f in self.figures]})


def json_ready(value: Any) -> Any:
    """``value`` as strict JSON data.

    Numpy arrays and scalars become lists and Python numbers, tuples lists, and NaN or ±inf None
    (strict JSON has no such numbers).

    Parameters
    ----------
    value : object
        Nested dicts, lists, tuples, arrays and numbers.

    Returns
    -------
    object
        The same structure, JSON-ready.
    """
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [json_ready(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def figure_file(experiment: str, figure: str) -> str:
    """The file name of a figure, ``<experiment>-<figure>.png``.

    Parameters
    ----------
    experiment, figure : str
        The names (lower case, digits, hyphens).

    Returns
    -------
    str
        The file name.

    Raises
    ------
    ValueError
        If a name has other characters.
    """
    if not (_NAME.fullmatch(experiment) and _NAME.fullmatch(figure)):
        raise ValueError(f"experiment and figure names are lower case, digits and hyphens: {experiment!r}, {figure!r}")
    return f"{experiment}-{figure}.png"


def figure_png(figure: MplFigure, dpi: int = 100) -> bytes:
    """A matplotlib ``Figure`` as PNG bytes.

    Agg canvas, no global state; panels spaced by the constrained layout, so that tick labels do not
    overlap a neighbour.

    Parameters
    ----------
    figure : matplotlib.figure.Figure
        The figure.
    dpi : int
        Pixels per inch.

    Returns
    -------
    bytes
        PNG.
    """
    FigureCanvasAgg(figure)
    figure.set_layout_engine("constrained")
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=dpi, bbox_inches="tight")
    return buffer.getvalue()


def write_result(output: str | Path, result: ExperimentResult) -> Path:
    """Write ``result``'s PNGs and then its JSON into ``output/experiments/``, each atomically.

    Parameters
    ----------
    output : str or Path
        The output folder (``experiments/`` in it is created if missing).
    result : ExperimentResult
        The result.

    Returns
    -------
    Path
        The JSON's path.
    """
    folder = Path(output) / FOLDER
    folder.mkdir(parents=True, exist_ok=True)
    for figure in result.figures:
        with atomic_output(folder / figure_file(result.name, figure.name), ".png") as temporary:
            temporary.write_bytes(figure.png)
    path = folder / f"{result.name}.json"
    with atomic_output(path, ".json") as temporary:
        temporary.write_text(json.dumps(result.to_json(), indent=1, allow_nan=False) + "\n")
    return path


def read_results(output: str | Path) -> list[dict[str, Any]]:
    """The experiment JSONs in ``output/experiments/``, sorted by file name, with their figures' PNG bytes.

    A figure's file is looked up by its bare name inside that folder only.

    Parameters
    ----------
    output : str or Path
        The output folder.

    Returns
    -------
    list of dict
        Each JSON document, with each figure's PNG bytes under ``figure["png"]`` (None for a figure whose
        file is missing or not a PNG); empty without the folder.
    """
    folder = Path(output) / FOLDER
    results = []
    for path in sorted(folder.glob("*.json")) if folder.is_dir() else []:
        data = json.loads(path.read_text(encoding="utf-8"))
        for figure in data.get("figures", []):
            png = folder / Path(str(figure.get("file", ""))).name
            data_png = png.read_bytes() if png.is_file() else b""
            figure["png"] = data_png if data_png.startswith(PNG_SIGNATURE) else None
        results.append(data)
    return results
