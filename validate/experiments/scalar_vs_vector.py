"""Experiment ``scalar-vs-vector``: what solving the scalar radiative transfer equation costs the sky's radiance.

Every reference of the field (and skyref's default) solves the scalar equation: light is carried as
an intensity and scattered by the phase function alone. Skylight is polarised, and the polarisation
a first scattering gives changes how much light the next one sends each way, so the scalar
intensity is not the intensity of the vector equation (Chandrasekhar 1950; in a Rayleigh layer
several per cent, largest 90° from the sun: Mishchenko, Lacis & Travis 1994, JQSRT 51, 491).

Each Case is rendered twice by the fast integrator, scalar and polarised (``Case.polarized``:
the same paths, random numbers and weights, the second carrying the normalised Mueller product
along each path), at the same seed through the reference cache. The polarised intensity is the
reference; the scalar image is scored against it with the suite's metrics (``validate.metrics.score``,
rrmse and the mean signed luminance error) and, for comparison, the real-time models are scored
against both references. The sky classes are the standard suite's (``scenes.suite``): clear
(earth-bruneton), haze (earth-preetham, turbidity 5), twilight (earth-bruneton, sun below the
horizon), high altitude (earth-bruneton seen from 10 km) and Mars; each preset's Rayleigh phase
matrix is its own (earth-bruneton's without depolarisation; earth-preetham 0.035, mars 0.079), its
aerosols scatter by Φ·identity (Henyey–Greenstein defines no polarisation, ``atmosphere.phase``).

Noise: the two renders share their random numbers, so their difference is far less noisy than
either; the noise floors quoted combine the two standard errors as if independent,
√(σ_scalar² + σ_vector²), an upper bound on the difference's.

The degree of linear polarisation is that of the luminance-weighted Stokes vector
(``scenes.preview.linear_polarisation``). Errors against the angle from the sun are solid-angle
weighted means over :data:`ANGLE_BIN_DEG`-wide bins of the sky pixels.
"""

import dataclasses
from typing import Any

import numpy as np
from matplotlib.figure import Figure as MplFigure

from skyref.atmosphere.presets import load_atmosphere
from skyref.scenes.case import Case
from skyref.scenes.preview import linear_polarisation, polarisation_image
from skyref.scenes.reference import Reference
from skyref.validate import plots
from skyref.validate.cache import ReferenceCache
from skyref.validate.evaluate import case_result, scored_pixels
from skyref.validate.experiments import sky
from skyref.validate.experiments.figures import image_grid
from skyref.validate.experiments.result import ExperimentResult, Figure, figure_png
from skyref.validate.experiments.scores import model_scores, quoted
from skyref.validate.metrics import score
from skyref.validate.registry import get_model

NAME = "scalar-vs-vector"
TITLE = "Scalar vs vector: the error of ignoring polarisation"
MODELS = ("hillaire-2020", "bruneton-2017")
#: The metrics reported, each with its noise floor (``validate.metrics``).
METRICS = ("rrmse", "luminance_err")
ANGLE_BIN_DEG = 10.0
"""Width (degrees) of the bins of angle from the sun."""
ANGLE_BINS = round(180 / ANGLE_BIN_DEG)
"""Number of those bins, 0–180°."""
HIGH_ALTITUDE = 10e3
"""Observer altitude (m) of the high-altitude class, the suite's (``scenes.suite.ALTITUDES``)."""
#: sky class → (preset, turbidity, observer altitude in m).
CLASSES = {"clear": ("earth-bruneton", None, sky.OBSERVER_ALTITUDE),
           "haze": ("earth-preetham", 5.0, sky.OBSERVER_ALTITUDE),
           "twilight": ("earth-bruneton", None, sky.OBSERVER_ALTITUDE),
           "high altitude": ("earth-bruneton", None, HIGH_ALTITUDE),
           "mars": ("mars", None, sky.OBSERVER_ALTITUDE)}
#: variant → ({sky class: sun elevations in degrees}, latlong width, samples per pixel).
SETTINGS = {"quick": ({"clear": (20.0,), "haze": (20.0,), "twilight": (-4.0,), "high altitude": (20.0,),
                       "mars": (20.0,)}, 32, 1024),
            "full": ({"clear": (5.0, 20.0, 40.0, 70.0), "haze": (5.0, 20.0, 40.0), "twilight": (-2.0, -4.0),
                      "high altitude": (5.0, 20.0, 40.0), "mars": (5.0, 40.0)}, 64, 2048)}


def sky_class_case(name: str, sun: float, width: int) -> Case:
    """The scalar Case of sky class ``name`` (:data:`CLASSES`) with the sun at ``sun`` degrees.

    Parameters
    ----------
    name : str
        A key of :data:`CLASSES`.
    sun : float
        Sun elevation (deg).
    width : int
        Latlong width (pixels).

    Returns
    -------
    Case
        The latlong rgb Case (``sky.sky_case``) from the class's altitude, not polarised.
    """
    preset, turbidity, altitude = CLASSES[name]
    return dataclasses.replace(sky.sky_case(load_atmosphere(preset, turbidity), sun, width),
                               observer_altitude=altitude)


def error_and_degree(scalar: Reference, vector: Reference, case: Case) -> tuple[np.ndarray, np.ndarray]:
    """The scalar render's signed relative luminance error against the polarised one, and the polarised DoLP.

    Parameters
    ----------
    scalar, vector : Reference
        The scalar and the polarised reference of the same Case and seed.
    case : Case
        The (scalar) Case.

    Returns
    -------
    tuple of numpy.ndarray
        (ΔY/Y, ``plots.signed_relative_error``; the degree of linear polarisation,
        ``scenes.preview.linear_polarisation``), each (H, W), dimensionless, NaN off the sky pixels.
    """
    valid = scored_pixels(case.camera)[1]
    q, u = (plots.stokes_image(vector, name) for name in ("S1", "S2"))
    degree = np.where(valid, linear_polarisation(vector.radiance, q, u)[0], np.nan)
    return plots.signed_relative_error(scalar.radiance, vector.radiance, valid), degree


def angles_from_sun(case: Case) -> np.ndarray:
    """Each pixel's angle from the sun (degrees), NaN off the image.

    Parameters
    ----------
    case : Case
        The Case.

    Returns
    -------
    numpy.ndarray
        (H, W) degrees.
    """
    directions = scored_pixels(case.camera)[0]
    return np.degrees(np.arccos(np.clip(directions @ case.sun_direction, -1.0, 1.0)))


def binned(values: np.ndarray, case: Case) -> np.ndarray:
    """The solid-angle-weighted mean of ``values`` over the sky pixels in each bin of angle from the sun.

    Parameters
    ----------
    values : numpy.ndarray
        (H, W), NaN where undefined.
    case : Case
        Its latlong Case.

    Returns
    -------
    numpy.ndarray
        (:data:`ANGLE_BINS`,) in the units of ``values``; NaN for an empty bin.
    """
    weights = np.where(np.isfinite(values), sky.solid_angles(case), 0.0)
    keep = weights > 0
    bins = np.minimum((angles_from_sun(case)[keep] // ANGLE_BIN_DEG).astype(int), ANGLE_BINS - 1)
    total = np.bincount(bins, weights[keep], minlength=ANGLE_BINS)
    summed = np.bincount(bins, weights[keep] * values[keep], minlength=ANGLE_BINS)
    return np.where(total > 0, summed / np.where(total > 0, total, 1.0), np.nan)


def comparison(scalar: Reference, vector: Reference, case: Case) -> dict[str, Any]:
    """The scalar render scored against the polarised one of ``case`` over its sky pixels.

    Parameters
    ----------
    scalar, vector : Reference
        The scalar and the polarised reference of the same Case and seed.
    case : Case
        The (scalar) Case.

    Returns
    -------
    dict
        ``METRICS`` quoted (noise floors from both standard errors, module docstring); ``channel_err``
        (R, G, B): the sky's solid-angle-weighted mean radiance of the scalar over the vector
        render, minus 1, and ``channel_err_stderr``; ``abs_err_p95`` and ``abs_err_max``: the 95th
        percentile and the largest |ΔY/Y| of the sky pixels, ``abs_err_max_angle_deg`` its angle from
        the sun; ``dolp_max`` the largest degree of linear polarisation and ``dolp_max_angle_deg``.
    """
    directions, valid = scored_pixels(case.camera)
    stderr = np.hypot(scalar.stderr.astype(np.float64), vector.stderr.astype(np.float64))
    metrics = score(scalar.radiance, vector.radiance, stderr, directions, valid, case.sun_direction, case.mode,
                    flip=False)
    weights, mask = sky.solid_angles(case), sky.region_masks(case)["sky"]
    means = [sky.region_mean(r.radiance, weights, mask) for r in (scalar, vector)]
    sigmas = [sky.region_stderr(r.stderr, weights, mask) for r in (scalar, vector)]
    ratio = means[0] / means[1]
    error, degree = error_and_degree(scalar, vector, case)
    error = np.abs(error)
    angles = angles_from_sun(case)
    worst, polarised = np.nanargmax(error), np.nanargmax(degree)
    return {**quoted(metrics, METRICS), "channel_err": (ratio - 1.0).tolist(),
            "channel_err_stderr": (ratio * np.hypot(sigmas[0] / means[0], sigmas[1] / means[1])).tolist(),
            "abs_err_p95": float(np.nanpercentile(error, 95)), "abs_err_max": float(error.flat[worst]),
            "abs_err_max_angle_deg": float(angles.flat[worst]), "dolp_max": float(degree.flat[polarised]),
            "dolp_max_angle_deg": float(angles.flat[polarised])}


def compared_class(cache: ReferenceCache, name: str, sun: float, width: int, spp: int, models: list,
                   progress: sky.Progress) -> tuple[dict[str, Any], tuple[str, list]]:
    """One Case of a sky class rendered (or reused) scalar and polarised, compared, and the models scored on both.

    Parameters
    ----------
    cache : ReferenceCache
        The reference cache.
    name : str
        The sky class (:data:`CLASSES`).
    sun : float
        Sun elevation (deg).
    width : int
        Latlong width (pixels).
    spp : int
        Samples per pixel of each render.
    models : list
        The models scored.
    progress : sky.Progress
        Gets one line per reference.

    Returns
    -------
    tuple
        (row: {"sky", "sun_elevation_deg", "metrics": ``comparison``, "error_by_angle", "dolp_by_angle",
        "models": {"scalar": …, "vector": …}}, image row for ``image_grid``).
    """
    case = sky_class_case(name, sun, width)
    polarised = dataclasses.replace(case, polarized=True)
    scalar = sky.reference(cache, case, spp, f"{name} sun {sun:+g} scalar", progress)
    vector = sky.reference(cache, polarised, spp, f"{name} sun {sun:+g} polarised", progress)
    error, degree = error_and_degree(scalar, vector, case)
    scores = {kind: model_scores(case_result(f"{name}_sun{sun:+g}_{kind}", c, r, models), METRICS)
              for kind, c, r in (("scalar", case, scalar), ("vector", polarised, vector))}
    half = width // 4
    q, u = (plots.stokes_image(vector, name) for name in ("S1", "S2"))
    panels = [("polarised I", vector.radiance[:half].astype(np.float64)),
              ("DoLP (brightness), AoLP (hue)", polarisation_image(vector.radiance, q, u)[:half]),
              ("scalar − vector", error[:half])]
    return ({"sky": name, "sun_elevation_deg": sun, "observer_altitude_m": case.observer_altitude,
             "atmosphere": case.atmosphere.name, "metrics": comparison(scalar, vector, case),
             "error_by_angle": binned(error, case).tolist(), "dolp_by_angle": binned(degree, case).tolist(),
             "models": scores},
            (f"{name}, sun {sun:g}°", panels))


def _angle_plot(rows: list[dict]) -> bytes:
    """Per sky class, the mean ΔY/Y (scalar − vector) and the DoLP against the angle from the sun."""
    centres = ANGLE_BIN_DEG * (np.arange(ANGLE_BINS) + 0.5)
    figure = MplFigure(figsize=(11, 3.6))
    error_axis, dolp_axis = figure.subplots(1, 2, sharex=True)
    for row in rows:
        label = f"{row['sky']}, sun {row['sun_elevation_deg']:g}°"
        line, = error_axis.plot(centres, 100 * np.array(row["error_by_angle"]), marker=".", label=label)
        dolp_axis.plot(centres, row["dolp_by_angle"], marker=".", color=line.get_color())
    error_axis.axhline(0.0, color="black", linewidth=0.8)
    error_axis.set_ylabel("scalar − vector, ΔY/Y [%]")
    dolp_axis.set_ylabel("degree of linear polarisation")
    for axis in (error_axis, dolp_axis):
        axis.set_xlabel("angle from the sun [deg]")
        axis.grid(alpha=0.3)
    error_axis.legend(fontsize=7, ncol=2)
    return figure_png(figure)


def run(cache: ReferenceCache, variant: str, progress: sky.Progress) -> ExperimentResult:
    """Render (or reuse) each sky class scalar and polarised and compare them (module docstring).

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
    classes, width, spp = SETTINGS[variant]
    models = [get_model(name) for name in MODELS]
    compared = [compared_class(cache, name, sun, width, spp, models, progress)
                for name, suns in classes.items() for sun in suns]
    rows = [row for row, _ in compared]
    firsts = [images for (row, images) in compared if row["sun_elevation_deg"] == classes[row["sky"]][0]]
    return ExperimentResult(
        NAME, TITLE, variant, findings(rows),
        {"columns": ["sky", "sun [deg]", "rrmse %", "noise floor %", "luminance err %", "R / G / B err %",
                     "p95 |ΔY/Y| %", "max DoLP", *[f"{m} rrmse % scalar → vector" for m in MODELS]],
         "rows": [_table_row(r) for r in rows]},
        {"camera": sky.latlong_camera(width), "spp": spp, "angle_bin_deg": ANGLE_BIN_DEG,
         "classes": {name: list(spec) for name, spec in CLASSES.items()}, "cases": rows},
        [Figure("by-angle", "The scalar render's luminance error against the polarised one (left) and the "
                            "polarised sky's degree of linear polarisation (right), solid-angle-weighted means "
                            f"over {ANGLE_BIN_DEG:g}° bins of angle from the sun.", _angle_plot(rows)),
         Figure("images", "Upper hemisphere of each sky class at its first sun: the polarised intensity, its "
                          "degree (brightness) and angle (hue: red along the meridian) of linear polarisation, "
                          "and the scalar render's relative luminance error (±5 %; red: the scalar sky is "
                          "brighter).", image_grid(firsts, error_limit=0.05))])


def _table_row(row: dict[str, Any]) -> list:
    m = row["metrics"]
    models = [f"{100 * row['models']['scalar'][n]['rrmse']:.2f} → {100 * row['models']['vector'][n]['rrmse']:.2f}"
              if "rrmse" in row["models"]["vector"][n] else "not covered" for n in MODELS]
    return [row["sky"], row["sun_elevation_deg"], 100 * m["rrmse"], 100 * m["noise_floor_rrmse"],
            100 * m["luminance_err"], " / ".join(f"{100 * e:+.2f}" for e in m["channel_err"]),
            100 * m["abs_err_p95"], m["dolp_max"], *models]


def findings(rows: list[dict]) -> list[str]:
    """Per sky class, how wrong the scalar sky is, how polarised the sky is, and what it does to the models.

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
    for name, mine in sky.grouped(rows, "sky").items():
        metric = [r["metrics"] for r in mine]
        worst = max(metric, key=lambda m: m["abs_err_max"])
        suns = ", ".join(f"{r['sun_elevation_deg']:g}" for r in mine)
        sentences.append(
            f"{name} (sun {suns}°): the scalar sky is off by rrmse {_span(metric, 'rrmse')} % (noise floor ≤ "
            f"{100 * max(m['noise_floor_rrmse'] for m in metric):.1f} %), p95 |ΔY/Y| up to "
            f"{100 * max(m['abs_err_p95'] for m in metric):.1f} %, at worst {100 * worst['abs_err_max']:.1f} % "
            f"{worst['abs_err_max_angle_deg']:.0f}° from the sun; mean luminance {_span(metric, 'luminance_err', '+')} "
            f"%, blue {_span([{'blue': m['channel_err'][2]} for m in metric], 'blue', '+')} %; DoLP up to "
            f"{max(m['dolp_max'] for m in metric):.2f}; models' rrmse against the scalar → the polarised reference: "
            f"{'; '.join(_model_shifts(mine)) or 'not covered'}.")
    return sentences


def _span(metrics: list[dict], key: str, sign: str = "") -> str:
    """"a…b" of 100 × ``key`` over ``metrics`` (per cent, one decimal)."""
    low, high = (round(100 * f(m[key] for m in metrics), 1) + 0.0 for f in (min, max))   # + 0.0: no "−0.0"
    return f"{low:{sign}.1f}" if low == high else f"{low:{sign}.1f}…{high:{sign}.1f}"


def _model_shifts(rows: list[dict]) -> list[str]:
    """Per model, its rrmse against the scalar and the polarised reference of each of ``rows``."""
    shifts = []
    for model in MODELS:
        pairs = [(r["models"]["scalar"][model]["rrmse"], r["models"]["vector"][model]["rrmse"]) for r in rows
                 if "rrmse" in r["models"]["vector"][model]]
        if pairs:
            shifts.append(f"{model} " + ", ".join(f"{100 * a:.1f} → {100 * b:.1f}" for a, b in pairs) + " %")
    return shifts
