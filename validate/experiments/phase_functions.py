"""Experiment ``phase-functions``: Henyey–Greenstein vs Cornette–Shanks vs exact Mie for one aerosol.

Henyey–Greenstein vs Cornette–Shanks vs exact Mie for the same aerosol, and what the choice does to
the circumsolar sky and to each model's score.

The aerosol is earth-preetham's at turbidity 5 (Preetham 1999's turbidity coefficients,
H = 1.2 km; about ten times earth-bruneton's, whose thin aerosol hardly shows an aureole): the
same optical depth in every variant; only its phase function changes:

- ``mie``: Lorenz–Mie theory (miepython, ``atmosphere.mie.lognormal_mie_phase``) for a log-normal
  number distribution of spheres, :data:`MIE_AEROSOL` (median radius 0.2 µm, σg = 1.6,
  m = 1.5 − 0.005i) at 550 nm, tabulated at 0.1° (1801 angles) into ``TabulatedPhase``, which the
  phase plugin samples exactly (``TabulatedPhase.cosine``); the same table at every wavelength;
- ``henyey-greenstein``: HG with g = the Mie table's mean cosine ⟨μ⟩;
- ``cornette-shanks``: Cornette & Shanks 1992 with the g that gives the same ⟨μ⟩.

So the three share the optical depth and the asymmetry and differ only in the shape: HG and CS
have a rounder forward peak than Mie and a different back-scatter.

Measured: (1) the circumsolar sky, a perspective view centred on the sun (:data:`AUREOLE_FOV_DEG`
wide), its luminance-like Y against the angle from the sun for each phase function, and the
HG and CS skies scored against the Mie sky (``validate.metrics.score``, both renders' errors
combined) on the whole sky and within 15° of the sun (the ``circumsolar`` mask); (2) Hillaire
2020 and Bruneton 2017, which evaluate the constituents' own phase functions, scored on each
variant's latlong sky, to see whether a model's error depends on the phase function it is given.
"""

from dataclasses import replace
from typing import Any

import numpy as np
from matplotlib.figure import Figure as MplFigure
from scipy.optimize import brentq

from skyref.atmosphere.atmosphere import Atmosphere
from skyref.atmosphere.mie import lognormal_mie_phase
from skyref.validate.registry import get_model
from skyref.atmosphere.phase import CornetteShanks, HenyeyGreenstein, PhaseFunction
from skyref.atmosphere.presets import load_atmosphere
from skyref.scenes.case import Case
from skyref.scenes.reference import Reference
from skyref.scenes.suite import atmosphere_name
from skyref.validate.cache import ReferenceCache
from skyref.validate.evaluate import case_result, scored_pixels
from skyref.validate.experiments import sky
from skyref.validate.experiments.result import ExperimentResult, Figure, figure_png
from skyref.validate.experiments.scores import model_scores, quoted
from skyref.validate.masks import sun_angle
from skyref.validate.metrics import score

NAME = "phase-functions"
TITLE = "Phase functions: Henyey–Greenstein, Cornette–Shanks and exact Mie for the same aerosol"
PRESET, TURBIDITY = "earth-preetham", 5.0
AEROSOL = "aerosol"
MIE_AEROSOL = {"median_radius_um": 0.2, "geometric_std": 1.6, "refractive_index": complex(1.5, -0.005),
               "wavelength_nm": 550.0}
"""The log-normal aerosol of the Mie table (``lognormal_mie_phase``'s converged example)."""
MIE_ANGLES = 1801
MODELS = ("hillaire-2020", "bruneton-2017")
#: The metrics reported (``validate.metrics``), each with its noise floor.
METRICS = ("rrmse", "luminance_err")
AUREOLE_FOV_DEG = 40.0
PROFILE_BIN_DEG = 1.0
#: variant → (sun elevations in degrees, latlong width, samples per pixel, aureole view width).
SETTINGS = {"quick": ((30.0,), 32, 512, 32),
            "full": ((10.0, 30.0, 60.0), 64, 1024, 64)}


def aerosol_mie_phase() -> PhaseFunction:
    """The tabulated Mie phase function of :data:`MIE_AEROSOL` (sr⁻¹).

    Returns
    -------
    PhaseFunction
        A ``TabulatedPhase`` at 0.1° (sr⁻¹, ∫Φ dΩ = 1).
    """
    a = MIE_AEROSOL
    return lognormal_mie_phase(a["median_radius_um"], a["geometric_std"], a["refractive_index"], a["wavelength_nm"],
                               n_angles=MIE_ANGLES)


def cornette_shanks_g(mean_cosine: float) -> float:
    """The Cornette–Shanks g whose ⟨μ⟩ = 3g(4+g²)/(5(2+g²)) is ``mean_cosine`` (0 ≤ ⟨μ⟩ < 1).

    Parameters
    ----------
    mean_cosine : float
        ⟨μ⟩, in [0, 1).

    Returns
    -------
    float
        g, dimensionless.
    """
    return brentq(lambda g: CornetteShanks(g).mean_cosine - mean_cosine, 0.0, 1.0 - 1e-9, xtol=1e-12)


def phase_variants() -> dict[str, PhaseFunction]:
    """name → phase function: ``mie``, ``henyey-greenstein`` and ``cornette-shanks`` with one ⟨μ⟩.

    Returns
    -------
    dict
        name → PhaseFunction (sr⁻¹).
    """
    mie = aerosol_mie_phase()
    g = mie.mean_cosine
    return {"mie": mie, "henyey-greenstein": HenyeyGreenstein(g),
            "cornette-shanks": CornetteShanks(cornette_shanks_g(g))}


def with_aerosol_phase(atmosphere: Atmosphere, name: str, phase: PhaseFunction) -> Atmosphere:
    """``atmosphere`` with its ``aerosol`` constituent's phase function replaced (named ``<name>-<variant>``).

    Parameters
    ----------
    atmosphere : Atmosphere
        An atmosphere with an ``aerosol`` constituent.
    name : str
        The variant's name.
    phase : PhaseFunction
        The aerosol's new phase function.

    Returns
    -------
    Atmosphere
        The variant.

    Raises
    ------
    InputError
        If it has no aerosol constituent.
    """
    atmosphere.constituent(AEROSOL)  # an error if it has none
    constituents = tuple(replace(c, phase=phase) if c.name == AEROSOL else c for c in atmosphere.constituents)
    return replace(atmosphere, name=f"{atmosphere.name}-{name}", constituents=constituents)


def aureole_case(atmosphere: Atmosphere, sun_elevation_deg: float, width: int) -> Case:
    """A square perspective view of :data:`AUREOLE_FOV_DEG`, centred on the sun, from 2 m.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    sun_elevation_deg : float
        Sun elevation (deg).
    width : int
        Width and height (pixels).

    Returns
    -------
    Case
        The rgb Case.
    """
    camera = {"projection": "perspective", "width": width, "height": width, "fov_deg": AUREOLE_FOV_DEG,
              "azimuth_deg": 0.0, "elevation_deg": sun_elevation_deg}
    return Case(atmosphere, np.radians(sun_elevation_deg), 0.0, sky.OBSERVER_ALTITUDE, camera)


def aureole_profile(reference: Reference, case: Case) -> dict[str, list[float]]:
    """Y (the Rec.709 weighting of the rgb channels) against the angle γ from the sun.

    The mean over the view's sky pixels in bins of :data:`PROFILE_BIN_DEG`, ``angle_deg`` the bins'
    centres.

    Parameters
    ----------
    reference : Reference
        The render of an ``aureole_case``.
    case : Case
        Its Case.

    Returns
    -------
    dict
        {"angle_deg": bin centres (deg), "y": mean Y per bin (sr⁻¹ per unit top-of-atmosphere irradiance)}.
    """
    directions, valid = scored_pixels(case.camera)
    gamma = np.degrees(sun_angle(directions, case.sun_direction))
    y = sky.luminance_channel(reference.radiance)[..., 0]
    edges = np.arange(0.0, AUREOLE_FOV_DEG / 2 + PROFILE_BIN_DEG / 2, PROFILE_BIN_DEG)
    index = np.digitize(gamma, edges) - 1
    keep = [k for k in range(len(edges) - 1) if np.any(valid & (index == k))]
    return {"angle_deg": [float(edges[k] + PROFILE_BIN_DEG / 2) for k in keep],
            "y": [float(y[valid & (index == k)].mean()) for k in keep]}


def sky_difference(image: Reference, mie: Reference, case: Case) -> dict[str, Any]:
    """rrmse and mean signed luminance error of one variant's sky against the Mie sky, with noise floors.

    Both renders' errors combined, on the sky and on its ``circumsolar`` mask.

    Parameters
    ----------
    image : Reference
        The variant's render.
    mie : Reference
        The Mie render of the same Case.
    case : Case
        The Case.

    Returns
    -------
    dict
        {"sky", "circumsolar"}: each the quoted metrics (``METRICS``, dimensionless fractions).
    """
    directions, valid = scored_pixels(case.camera)
    metrics = score(image.radiance, mie.radiance, np.hypot(image.stderr, mie.stderr), directions, valid,
                    case.sun_direction, case.mode, flip=False)
    return {"sky": quoted(metrics, METRICS), "circumsolar": quoted(metrics["by_mask"]["circumsolar"], METRICS)}


def _aureole_plot(rows: list[dict]) -> bytes:
    """Per sun elevation, Y against the angle from the sun (log) and its ratio to the Mie sky's."""
    by_sun = sky.grouped(rows, "sun_elevation_deg")
    figure = MplFigure(figsize=(4.2 * len(by_sun), 6.0))
    axes = figure.subplots(2, len(by_sun), squeeze=False, sharex=True)
    for column, (sun, group) in enumerate(by_sun.items()):
        mine = {r["phase"]: r["aureole"] for r in group}
        for phase, profile in mine.items():
            axes[0][column].semilogy(profile["angle_deg"], profile["y"], marker=".", label=phase)
            ratio = np.array(profile["y"]) / np.array(mine["mie"]["y"])
            axes[1][column].plot(profile["angle_deg"], ratio, marker=".", label=phase)
        axes[0][column].set_title(f"sun {sun:g}°", fontsize=9)
        axes[1][column].set_xlabel("angle from the sun [deg]")
        for axis in axes[:, column]:
            axis.grid(alpha=0.3, which="both")
    axes[0][0].set_ylabel("Y (rgb mode, sr⁻¹)")
    axes[1][0].set_ylabel("Y / Y(Mie)")
    axes[0][0].legend(fontsize=8)
    return figure_png(figure)


def run(cache: ReferenceCache, variant: str, progress: sky.Progress) -> ExperimentResult:
    """Render (or reuse) each phase variant's skies, compare them and score the models (module docstring).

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
    suns, width, spp, aureole_width = SETTINGS[variant]
    phases = phase_variants()
    base = load_atmosphere(PRESET, TURBIDITY)
    atmospheres = {name: with_aerosol_phase(base, name, phase) for name, phase in phases.items()}
    models = [get_model(name) for name in MODELS]
    rows = []
    for sun in suns:
        skies, aureoles = {}, {}
        for name, atmosphere in atmospheres.items():
            case = sky.sky_case(atmosphere, sun, width)
            skies[name] = (case, sky.reference(cache, case, spp, f"{name} sun {sun:+g}", progress))
            view = aureole_case(atmosphere, sun, aureole_width)
            aureoles[name] = aureole_profile(sky.reference(cache, view, spp, f"{name} sun {sun:+g} aureole", progress),
                                             view)
        for name, (case, reference) in skies.items():
            result = case_result(f"{name}_sun{sun:+g}", case, reference, models)
            rows.append({"phase": name, "sun_elevation_deg": sun, "aureole": aureoles[name],
                         "against_mie": sky_difference(reference, skies["mie"][1], case),
                         "models": model_scores(result, METRICS)})
    mean_cosine = phases["mie"].mean_cosine
    return ExperimentResult(
        NAME, TITLE, variant, findings(rows),
        {"columns": ["phase", "sun [deg]", "rrmse vs Mie % (sky)", "rrmse vs Mie % (≤15° of sun)",
                     "Y vs Mie % (≤15°)", *[f"{m} rrmse %" for m in MODELS]],
         "rows": [[r["phase"], r["sun_elevation_deg"], 100 * r["against_mie"]["sky"]["rrmse"],
                   100 * r["against_mie"]["circumsolar"]["rrmse"],
                   100 * r["against_mie"]["circumsolar"]["luminance_err"],
                   *[100 * r["models"][m]["rrmse"] if "rrmse" in r["models"][m] else None for m in MODELS]]
                  for r in rows]},
        {"atmosphere": atmosphere_name(PRESET, TURBIDITY), "mie_aerosol": {
            **MIE_AEROSOL, "refractive_index": [MIE_AEROSOL["refractive_index"].real,
                                                MIE_AEROSOL["refractive_index"].imag]},
         "mean_cosine": mean_cosine, "mie_angles": MIE_ANGLES,
         "phases": {name: p.to_dict() for name, p in phases.items() if name != "mie"},
         "camera": sky.latlong_camera(width), "spp": spp,
         "aureole_camera": aureole_case(base, suns[0], aureole_width).camera, "cases": rows},
        [Figure("aureole", f"Circumsolar sky, luminance-like Y against the angle from the sun ({PROFILE_BIN_DEG:g}° "
                           f"bins) for the three phase functions of one aerosol (⟨μ⟩ = {mean_cosine:.3f}), and "
                           "their ratio to the Mie sky.", _aureole_plot(rows))])


def findings(rows: list[dict]) -> list[str]:
    """Sentences on how far HG and CS skies are from the Mie sky near the sun, and on the models' scores.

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
    for name in ("henyey-greenstein", "cornette-shanks"):
        mine = [r for r in rows if r["phase"] == name]
        near = [r["against_mie"]["circumsolar"] for r in mine]
        sentences.append(f"{name} instead of Mie: the sky within 15° of the sun is off by rrmse "
                         f"{100 * min(n['rrmse'] for n in near):.1f}–{100 * max(n['rrmse'] for n in near):.1f} % "
                         f"(mean luminance {100 * min(n['luminance_err'] for n in near):+.1f}…"
                         f"{100 * max(n['luminance_err'] for n in near):+.1f} %; noise floor of the rrmse "
                         f"{100 * max(n['noise_floor_rrmse'] for n in near):.1f} % at most), the whole sky by "
                         f"{100 * max(r['against_mie']['sky']['rrmse'] for r in mine):.1f} % at most (noise floor "
                         f"{100 * max(r['against_mie']['sky']['noise_floor_rrmse'] for r in mine):.1f} %).")
    for model in MODELS:
        parts = [f"{r['phase']} {100 * r['models'][model]['rrmse']:.1f} %" for r in rows
                 if "rrmse" in r["models"][model] and r["sun_elevation_deg"] == rows[0]["sun_elevation_deg"]]
        sentences.append(f"{model} rrmse at sun {rows[0]['sun_elevation_deg']:g}° by phase function: "
                         f"{', '.join(parts)}.")
    return sentences
