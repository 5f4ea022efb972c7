"""Experiment ``other-planets``: Hillaire 2020 and Bruneton 2017 off Earth, against the references.

Both real-time models were built and tuned for Earth. Hillaire 2020 (EGSR, "A Scalable and
Production Ready Sky and Atmosphere Rendering Technique") shows a Mars-like blue sunset and a tiny
planet, and his multiple-scattering term assumes second-order light that is isotropic and a
neighbourhood lit alike, which holds less as higher orders dominate; Bruneton's precomputed tables
(Bruneton & Neyret 2008; the 2017 implementation) are parameterised for a thin shell around a
large planet. So each is scored (``validate.evaluate.case_result``, the suite's metrics) on:

- ``earth-bruneton`` (the control: the atmosphere both were tuned for);
- ``mars`` (the preset: CO₂ Rayleigh, dust of τ(550) = 0.5 with H = 10.9 km, g = 0.71; a blue
  sunset aureole and a dusty, butterscotch daytime sky);
- :data:`SMALL_DENSE_PLANET`: a 1000 km planet with a 100 km thick Rayleigh atmosphere five times
  as dense as Earth's at the ground (H = 10 km; vertical optical depth 1.66 at 440 nm, 0.29 at
  680 nm, against Earth's 0.26 and 0.046): a strongly curved shell where multiple scattering
  dominates. Its blue is slow to converge (many orders), so it gets :data:`SPP_FACTOR` × the
  samples.

Skies are latlong from 2 m in rgb mode (``validate.experiments.sky``), scored on the sky pixels.
"""

from typing import Any

import numpy as np
from matplotlib.figure import Figure as MplFigure

from skyref.atmosphere.atmosphere import Atmosphere
from skyref.validate.registry import get_model
from skyref.atmosphere.presets import load_atmosphere
from skyref.validate.cache import ReferenceCache
from skyref.validate import plots
from skyref.validate.evaluate import case_result
from skyref.validate.experiments import sky
from skyref.validate.experiments.figures import image_grid
from skyref.validate.experiments.result import ExperimentResult, Figure, figure_png
from skyref.validate.experiments.scores import model_scores

NAME = "other-planets"
TITLE = "Other planets: Hillaire 2020 and Bruneton 2017 on Mars and a small dense planet"
MODELS = ("hillaire-2020", "bruneton-2017")
#: The metrics reported per model (``validate.metrics``), each with its noise floor.
METRICS = ("rrmse", "luminance_err", "delta_uv_mean")
SMALL_DENSE_PLANET = {
    "name": "small-dense-planet",
    "description": "1000 km planet, 100 km thick Rayleigh atmosphere 5x Earth's density at the ground, H = 10 km",
    "references": ["skyref experiment other-planets (a test planet, not a real one)"],
    "planet": {"ground_radius": 1.0e6, "top_radius": 1.1e6, "ground_albedo": 0.1},
    "constituents": [{"name": "rayleigh", "density": {"type": "exponential", "scale_height": 10000.0},
                      "scattering": {"type": "power_law", "value": 165.5e-6, "wavelength": 440.0, "exponent": 4.0},
                      "phase": {"type": "rayleigh"}}],
}
"""The small dense planet as an atmosphere table (``Atmosphere.from_dict``): 5 × earth-bruneton's
Rayleigh coefficient (33.1e-6 m⁻¹ at 440 nm, λ⁻⁴) over a 10 km scale height."""
SPP_FACTOR = {"mars": 4, "small-dense-planet": 8}
"""Atmospheres rendered with this many times the variant's samples per pixel."""
#: variant → (sun elevations in degrees, latlong width, samples per pixel).
SETTINGS = {"quick": ((2.0, 40.0), 32, 512),
            "full": ((2.0, 5.0, 10.0, 20.0, 40.0, 70.0), 64, 2048)}


def atmospheres() -> dict[str, Atmosphere]:
    """name → atmosphere: the control, Mars and the small dense planet (module docstring).

    Returns
    -------
    dict
        name → Atmosphere.
    """
    found = [load_atmosphere("earth-bruneton"), load_atmosphere("mars"), Atmosphere.from_dict(SMALL_DENSE_PLANET)]
    return {a.name: a for a in found}


def _rrmse_plot(rows: list[dict], suns: tuple[float, ...]) -> bytes:
    """Per atmosphere, each model's rrmse against sun elevation, the reference's noise floor dotted."""
    groups = sky.grouped(rows)
    figure = MplFigure(figsize=(3.6 * len(groups), 3.4))
    axes = figure.subplots(1, len(groups), squeeze=False)[0]
    for axis, (atmosphere, mine) in zip(axes, groups.items()):
        for model in MODELS:
            scores = [r["models"].get(model, {}) for r in mine]
            line, = axis.semilogy(suns, [s.get("rrmse", np.nan) for s in scores], marker="o", label=model)
            axis.semilogy(suns, [s.get("noise_floor_rrmse", np.nan) for s in scores], ":", color=line.get_color())
        axis.set_title(atmosphere, fontsize=9)
        axis.set_xlabel("sun elevation [deg]")
        axis.grid(alpha=0.3, which="both")
    axes[0].set_ylabel("rrmse over the sky")
    axes[0].legend(fontsize=8)
    return figure_png(figure)


def run(cache: ReferenceCache, variant: str, progress: sky.Progress) -> ExperimentResult:
    """Render (or reuse) each planet's skies and score the models on them (module docstring).

    Parameters
    ----------
    cache : ReferenceCache
        The output folder's reference cache (``sky.reference_cache``).
    variant : str
        "quick" or "full" (:data:`SETTINGS`).
    progress : sky.Progress
        Gets one line per reference.

    Returns
    -------
    ExperimentResult
        The findings, table, numbers and figures (``seconds`` set by ``run_experiment``).
    """
    suns, width, spp = SETTINGS[variant]
    models = [get_model(name) for name in MODELS]
    rows, images = [], []
    for name, atmosphere in atmospheres().items():
        for sun in suns:
            case = sky.sky_case(atmosphere, sun, width)
            reference = sky.reference(cache, case, spp * SPP_FACTOR.get(name, 1), f"{name} sun {sun:+g}", progress)
            result = case_result(f"{name}_sun{sun:+g}", case, reference, models)
            rows.append({"atmosphere": name, "sun_elevation_deg": sun, "models": model_scores(result, METRICS)})
            if sun == suns[0]:
                images.append((f"{name}, sun {sun:g}°", _image_panels(result, width // 4)))
    return ExperimentResult(
        NAME, TITLE, variant, findings(rows),
        {"columns": ["atmosphere", "sun [deg]", "model", "rrmse %", "noise floor %", "luminance err %",
                     "Δu′v′ ×10⁻³"],
         "rows": [[r["atmosphere"], r["sun_elevation_deg"], model, *_table_cells(s)]
                  for r in rows for model, s in r["models"].items()]},
        {"camera": sky.latlong_camera(width), "spp": spp,
         "observer_altitude_m": sky.OBSERVER_ALTITUDE, "mode": "rgb", "small_dense_planet": SMALL_DENSE_PLANET,
         "spp_factor": SPP_FACTOR,
         "cases": rows},
        [Figure("rrmse", "Each model's rrmse over the sky against sun elevation (dotted: the reference's noise "
                         "floor), per planet.", _rrmse_plot(rows, suns)),
         Figure("images", f"Upper hemisphere at sun {suns[0]:g}°: the reference, each model at its exposure, and "
                          "each model's relative luminance error (±10 %).", image_grid(images))])


def _image_panels(result, rows: int) -> list[tuple[str, np.ndarray]]:
    """The top ``rows`` rows of the reference, each covering model's image and its relative error."""
    reference = result.reference.radiance.astype(np.float64)
    panels = [("reference", reference[:rows])]
    covered = [(n, m.image) for n, m in result.models.items() if m.not_covered is None]
    panels += [(name, image[:rows]) for name, image in covered]
    panels += [(f"{name} error", plots.relative_error(result, image)[:rows]) for name, image in covered]
    return panels


def _table_cells(scores: dict[str, Any]) -> list:
    if "not_covered" in scores:
        return [f"not covered: {scores['not_covered']}", None, None, None]
    return [100 * scores["rrmse"], 100 * scores["noise_floor_rrmse"], 100 * scores["luminance_err"],
            1e3 * scores["delta_uv_mean"]]


def findings(rows: list[dict]) -> list[str]:
    """Per atmosphere and model, the rrmse range over the sun elevations.

    Parameters
    ----------
    rows : list of dict
        The experiment's rows (``run``).

    Returns
    -------
    list of str
        The sentences.
    """
    sentences = []
    for atmosphere, mine in sky.grouped(rows).items():
        parts = []
        for model in MODELS:
            values = [r["models"][model]["rrmse"] for r in mine if "rrmse" in r["models"].get(model, {})]
            parts.append(f"{model} {100 * min(values):.1f}–{100 * max(values):.1f} %" if values
                         else f"{model} not covered")
        sentences.append(f"{atmosphere}: rrmse over sun elevations {mine[0]['sun_elevation_deg']:g}…"
                         f"{mine[-1]['sun_elevation_deg']:g}°: {', '.join(parts)}.")
    return sentences
