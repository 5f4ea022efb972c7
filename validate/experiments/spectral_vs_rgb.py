"""Experiment ``spectral-vs-rgb``: the error of rendering a sky at three wavelengths, not the spectrum.

The error of rendering a sky at three wavelengths instead of over the whole spectrum, per Case.

A real-time model works at three wavelengths (680, 550, 440 nm here, the rgb mode: radiance for
unit top-of-atmosphere irradiance in each channel, ``scenes.case.UNITS``) and turns
the result into a colour by multiplying each channel by the sun's colour. The same Case rendered
in spectral mode (5 nm bands over 360–830 nm, the ASTM G173 extraterrestrial sun, reduced to
CIE XYZ and linear Rec.709) is what that shortcut approximates. The rgb render becomes a colour
image as an engine makes one, L_709,c = L_rgb,c · E_709,c, with E_709 the linear Rec.709 of the
G173 sun (W m⁻², ``scenes.render.sun_rec709``), and is scored against the spectral render with
the suite's metrics (``validate.metrics.score``, spectral mode, no FLIP): rrmse, the mean signed
luminance error, the mean u′v′ distance and CIEDE2000, each with its noise floor. Both renders
have Monte Carlo noise, so the floors (and the significance tests) use the two renders' standard
errors combined, √(σ_spectral² + σ_rgb²·E_709²), as the reference's.

Control: in a grey atmosphere (``grey_atmosphere``: every coefficient constant at its 550 nm
value) the shortcut would be exact if both modes integrated the sun's spectrum alike; what the
grey Case still shows, measured here, is the offset between the two modes' radiometry, not an
error of three wavelengths. It is rendered at one sun elevation (:data:`GREY_SUN_DEG`), reported
beside the Cases and drawn as a line in the luminance panel.
"""

import dataclasses
from dataclasses import replace
from typing import Any

import numpy as np
from matplotlib.figure import Figure as MplFigure

from skyref.atmosphere.atmosphere import Atmosphere
from skyref.atmosphere.coefficients import ConstantCoefficient
from skyref.atmosphere.presets import load_atmosphere
from skyref.scenes.case import Case
from skyref.scenes.reference import Reference
from skyref.scenes.render import sun_rec709
from skyref.scenes.suite import atmosphere_name
from skyref.validate.cache import ReferenceCache
from skyref.validate import plots
from skyref.validate.evaluate import scored_pixels
from skyref.validate.experiments import sky
from skyref.validate.experiments.figures import image_grid
from skyref.validate.experiments.result import ExperimentResult, Figure, figure_png
from skyref.validate.experiments.scores import quoted
from skyref.validate.metrics import score

NAME = "spectral-vs-rgb"
TITLE = "Spectral vs RGB: the error of three wavelengths instead of a spectrum"
ATMOSPHERES = (("earth-bruneton", None), ("earth-preetham", 5.0))
#: The metrics reported, each with its noise floor (``validate.metrics``).
METRICS = ("rrmse", "luminance_err", "delta_uv_mean", "delta_e2000_mean")
GREY_SUN_DEG = 20.0
"""Sun elevation (degrees) of the grey control Case."""
GREY_WAVELENGTH_NM = 550.0
#: variant → (sun elevations in degrees, latlong width, samples per pixel).
SETTINGS = {"quick": ((5.0, 40.0), 32, 1024),
            "full": ((2.0, 5.0, 10.0, 20.0, 40.0, 70.0), 64, 2048)}


def grey_atmosphere(atmosphere: Atmosphere) -> Atmosphere:
    """``atmosphere`` with every coefficient constant at its :data:`GREY_WAVELENGTH_NM` value: no colour.

    Every constituent's scattering and absorption coefficients (m⁻¹); the same geometry and phase
    functions.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.

    Returns
    -------
    Atmosphere
        Named ``<name>-grey``.
    """
    at = np.array([GREY_WAVELENGTH_NM])
    constituents = tuple(replace(c, scattering=ConstantCoefficient(float(c.scattering(at)[0])),
                                 absorption=ConstantCoefficient(float(c.absorption(at)[0])))
                         for c in atmosphere.constituents)
    return replace(atmosphere, name=f"{atmosphere.name}-grey", constituents=constituents)


def rgb_as_rec709(radiance: np.ndarray) -> np.ndarray:
    """An rgb-mode image as the colour an engine makes of it: each channel times the G173 sun's Rec.709.

    Parameters
    ----------
    radiance : numpy.ndarray
        (..., 3) per unit top-of-atmosphere irradiance at 680/550/440 nm (sr⁻¹).

    Returns
    -------
    numpy.ndarray
        (..., 3) linear Rec.709 (W m⁻² sr⁻¹).
    """
    return np.asarray(radiance, dtype=np.float64) * sun_rec709()


def comparison(image: np.ndarray, image_stderr: np.ndarray, spectral: Reference, case: Case) -> dict[str, Any]:
    """``METRICS`` of a linear Rec.709 image against the spectral reference of ``case`` over its sky pixels.

    With ``noise_floor_*`` and ``significant_*``, the two images' errors combined.

    Parameters
    ----------
    image : numpy.ndarray
        (H, W, 3) linear Rec.709 (W m⁻² sr⁻¹).
    image_stderr : numpy.ndarray
        Its standard error, same shape and units.
    spectral : Reference
        The spectral reference.
    case : Case
        Its Case.

    Returns
    -------
    dict
        The quoted metrics, and ``luminance_ratio`` ± ``luminance_ratio_stderr``: the solid-angle-weighted
        mean Y of ``image`` over that of the reference, minus 1 (dimensionless).
    """
    directions, valid = scored_pixels(case.camera)
    stderr = np.hypot(spectral.stderr.astype(np.float64), image_stderr)
    metrics = score(image, spectral.radiance, stderr, directions, valid, case.sun_direction, "spectral", flip=False)
    weights, mask = sky.solid_angles(case), sky.region_masks(case)["sky"]
    y, y_ref = (sky.region_mean(sky.luminance_channel(a), weights, mask)[0] for a in (image, spectral.radiance))
    sigma, sigma_ref = (sky.region_stderr(sky.luminance_channel(a), weights, mask)[0]
                        for a in (image_stderr, spectral.stderr))
    return {**quoted(metrics, METRICS), "luminance_ratio": float(y / y_ref - 1.0),
            "luminance_ratio_stderr": float(y / y_ref * np.hypot(sigma / y, sigma_ref / y_ref))}


def _metrics_plot(rows: list[dict], suns: tuple[float, ...], grey: dict) -> bytes:
    """Plot of rrmse, signed luminance error and mean Δu′v′ against sun elevation.

    One line per atmosphere, the noise floors dotted, the grey control's luminance error a grey line.
    """
    figure = MplFigure(figsize=(11, 3.4))
    axes = figure.subplots(1, 3, sharex=True)
    for axis, metric, label in zip(axes, ("rrmse", "luminance_err", "delta_uv_mean"),
                                   ("rrmse", "mean luminance error (rgb vs spectral)", "mean Δu′v′")):
        for atmosphere, group in sky.grouped(rows).items():
            mine = [r["metrics"] for r in group]
            line, = axis.plot(suns, [m[metric] for m in mine], marker="o", label=atmosphere)
            axis.plot(suns, [m[f"noise_floor_{metric}"] for m in mine], ":", color=line.get_color())
        if metric == "luminance_err":
            offset = grey["metrics"]["luminance_err"]
            axis.axhline(offset, color="grey", linewidth=3, alpha=0.5, label=f"grey control {100 * offset:+.2f} %")
            axis.legend(fontsize=8)
        axis.set_title(label, fontsize=9)
        axis.set_xlabel("sun elevation [deg]")
        axis.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    return figure_png(figure)


def compared_case(cache, atmosphere: Atmosphere, label: str, sun: float, width: int, spp: int,
                  progress: sky.Progress) -> tuple[dict[str, Any], tuple[str, list]]:
    """One Case rendered (or reused) in both modes.

    Its row ({"atmosphere", "sun_elevation_deg", "metrics": ``comparison``}) and its row of images for
    ``image_grid`` (upper hemisphere).

    Parameters
    ----------
    cache : ReferenceCache
        The reference cache.
    atmosphere : Atmosphere
        The atmosphere.
    label : str
        Its name in the rows.
    sun : float
        Sun elevation (deg).
    width : int
        Latlong width (pixels).
    spp : int
        Samples per pixel of each render.
    progress : sky.Progress
        Gets one line per reference.

    Returns
    -------
    tuple
        (row, image row).
    """
    rgb_case = sky.sky_case(atmosphere, sun, width, "rgb")
    spectral_case = dataclasses.replace(rgb_case, mode="spectral")
    rgb = sky.reference(cache, rgb_case, spp, f"{label} sun {sun:+g} rgb", progress)
    spectral = sky.reference(cache, spectral_case, spp, f"{label} sun {sun:+g} spectral", progress)
    image = rgb_as_rec709(rgb.radiance)
    metrics = comparison(image, rgb_as_rec709(rgb.stderr), spectral, spectral_case)
    half, error = width // 4, plots.signed_relative_error(image, spectral.radiance,
                                                          scored_pixels(spectral_case.camera)[1])
    panels = [("spectral", spectral.radiance[:half]), ("rgb × sun", image[:half]), ("error", error[:half])]
    return ({"atmosphere": label, "sun_elevation_deg": sun, "metrics": metrics},
            (f"{label}, sun {sun:g}°", panels))


def run(cache: ReferenceCache, variant: str, progress: sky.Progress) -> ExperimentResult:
    """Render (or reuse) each Case and the grey control in both modes and compare them (module docstring).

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
    compared = [compared_case(cache, load_atmosphere(preset, turbidity), atmosphere_name(preset, turbidity), sun,
                              width, spp, progress)
                for preset, turbidity in ATMOSPHERES for sun in suns]
    rows = [row for row, _ in compared]
    grey, grey_images = compared_case(cache, grey_atmosphere(load_atmosphere(ATMOSPHERES[0][0])),
                                      f"{ATMOSPHERES[0][0]}-grey", GREY_SUN_DEG, width, spp, progress)
    return ExperimentResult(
        NAME, TITLE, variant, findings(rows, grey),
        {"columns": ["atmosphere", "sun [deg]", "rrmse %", "luminance err %", "sky Y ratio − 1 %", "± %",
                     "Δu′v′ ×10⁻³", "ΔE2000", "noise floor rrmse %"],
         "rows": [[r["atmosphere"], r["sun_elevation_deg"], 100 * r["metrics"]["rrmse"],
                   100 * r["metrics"]["luminance_err"], 100 * r["metrics"]["luminance_ratio"],
                   100 * r["metrics"]["luminance_ratio_stderr"],
                   1e3 * r["metrics"]["delta_uv_mean"], r["metrics"]["delta_e2000_mean"],
                   100 * r["metrics"]["noise_floor_rrmse"]] for r in [*rows, grey]]},
        {"camera": sky.latlong_camera(width), "spp": spp,
         "observer_altitude_m": sky.OBSERVER_ALTITUDE, "cases": rows,
         "grey_control": grey},
        [Figure("metrics", "The rgb render times the sun's Rec.709 against the spectral render, over the sky "
                           "pixels: rrmse, mean signed luminance error and mean u′v′ distance (dotted: the "
                           "two renders' noise floor; grey line: the grey control's luminance error).",
                _metrics_plot(rows, suns, grey)),
         Figure("images", "Upper hemisphere of each Case and of the grey control: spectral render, rgb render × "
                          "sun (same exposure), and the relative luminance error of the rgb one (±10 %).",
                image_grid([image for _, image in compared] + [grey_images]))])


def findings(rows: list[dict], grey: dict) -> list[str]:
    """Sentences on the largest rrmse, luminance and chromaticity errors per atmosphere, and on the grey control.

    Parameters
    ----------
    rows : list of dict
        The experiment's rows (``run``).
    grey : dict
        The grey control's row.

    Returns
    -------
    list of str
        The sentences.
    """
    g = grey["metrics"]
    sentences = [f"Grey control ({grey['atmosphere']}, sun {grey['sun_elevation_deg']:g}°): luminance error "
                 f"{100 * g['luminance_err']:+.2f} % (whole-sky Y {100 * g['luminance_ratio']:+.2f} ± "
                 f"{100 * g['luminance_ratio_stderr']:.2f} %), rrmse {100 * g['rrmse']:.2f} % (noise floor "
                 f"{100 * g['noise_floor_rrmse']:.2f} %), Δu′v′ {1e3 * g['delta_uv_mean']:.2f}×10⁻³."]
    for atmosphere, mine in sky.grouped(rows).items():
        worst = max(mine, key=lambda r: r["metrics"]["rrmse"])
        m = worst["metrics"]
        bias = [r["metrics"]["luminance_err"] for r in mine]
        sentences.append(f"{atmosphere}: three wavelengths are off by rrmse {100 * m['rrmse']:.1f} % at worst "
                         f"(sun {worst['sun_elevation_deg']:g}°, noise floor {100 * m['noise_floor_rrmse']:.1f} %), "
                         f"mean luminance error {100 * min(bias):+.1f}…{100 * max(bias):+.1f} %, "
                         f"mean Δu′v′ up to {1e3 * max(r['metrics']['delta_uv_mean'] for r in mine):.1f}×10⁻³.")
    return sentences
