"""Experiment ``scattering-orders``: the sky's single, double and triple-or-higher scattering.

How much of the sky's radiance is single, double and triple-or-higher scattering, against sun
elevation and turbidity.

This is the quantity every "multiple scattering approximation" approximates: a model that
computes single scattering exactly and adds the rest by a cheap term is as good as that term,
and its error is bounded by the share of light it approximates.

Method: the fast integrator's order AOVs (``plugins.fast``: the radiance of paths with 1, 2, 3 or
more interactions, a ground reflection counting as one; per sample order1 + order2 + order3 = R)
on latlong skies from 2 m (``validate.experiments.sky``), rgb mode (680, 550, 440 nm), the
preset's ground albedo (0.1). The fraction of order k over a region is
f_k = Σ Ω_p L_k,p / Σ Ω_p L_p (Ω_p the pixel's solid angle, L = Σ_k L_k), per channel and for the
luminance-like Y = 0.2126 R + 0.7152 G + 0.0722 B of the three channels (``scenes.preview``);
its standard error is σ(Σ Ω L_k)/Σ Ω L, the pixels' errors taken as independent and the
error of the denominator neglected.

Atmospheres: earth-preetham at turbidity 2, 5 and 10 (Preetham, Shirley & Smits 1999,
Appendix A) and earth-bruneton (Bruneton 2017; its aerosol is about turbidity 1.05).
"""


import numpy as np
from matplotlib.figure import Figure as MplFigure

from skyref.atmosphere.presets import load_atmosphere
from skyref.scenes.reference import Reference
from skyref.scenes.suite import atmosphere_name
from skyref.validate.cache import ReferenceCache, channel_aovs
from skyref.validate.experiments import sky
from skyref.validate.experiments.result import ExperimentResult, Figure, figure_png

NAME = "scattering-orders"
TITLE = "Scattering orders: single, double and higher-order shares of the sky's radiance"
#: (preset, turbidity or None) of the atmospheres compared, from clear to hazy.
ATMOSPHERES = (("earth-bruneton", None), ("earth-preetham", 2.0), ("earth-preetham", 5.0), ("earth-preetham", 10.0))
ORDERS = ("order1", "order2", "order3")
ORDER_LABELS = ("single", "double", "triple and more")
CHANNELS = ("R", "G", "B", "Y")
#: variant → (sun elevations in degrees, latlong width, samples per pixel).
SETTINGS = {"quick": ((2.0, 10.0, 40.0), 32, 256),
            "full": ((-2.0, 2.0, 5.0, 10.0, 20.0, 40.0, 70.0), 64, 1024)}


def with_luminance(image: np.ndarray) -> np.ndarray:
    """An image with its luminance-like channel: (…, 3) R, G, B → (…, 4) R, G, B, Y.

    Y is the Rec.709 weighting of the three channels.

    Parameters
    ----------
    image : numpy.ndarray
        (…, 3).

    Returns
    -------
    numpy.ndarray
        (…, 4), in the image's units.
    """
    return np.concatenate([image, sky.luminance_channel(image)], axis=-1)


def order_fractions(reference: Reference, weights: np.ndarray, mask: np.ndarray) -> dict[str, np.ndarray]:
    """Per order (``ORDERS``) its fraction of the radiance over ``mask`` and that fraction's standard error.

    Parameters
    ----------
    reference : Reference
        A reference with the scattering orders' AOVs.
    weights : numpy.ndarray
        (H, W) pixel solid angles Ω (sr).
    mask : numpy.ndarray
        (H, W) bool, the region.

    Returns
    -------
    dict
        {"order1": f, "stderr.order1": σ, ...}, each (4,) for R, G, B, Y, dimensionless; and "closure",
        the relative difference (Σ_k Σ Ω L_k − Σ Ω L)/Σ Ω L with L the reference radiance (0 up to
        rounding: the orders add up to the radiance).
    """
    aovs = channel_aovs(reference.channels)
    total = sky.region_mean(with_luminance(reference.radiance.astype(np.float64)), weights, mask)
    found = {}
    for order in ORDERS:
        mean, stderr = aovs[order]
        found[order] = sky.region_mean(with_luminance(mean), weights, mask) / total
        found[f"stderr.{order}"] = sky.region_stderr(with_luminance(stderr), weights, mask) / total
    found["closure"] = sum(found[o] for o in ORDERS) - 1.0
    return found


def case_fractions(reference: Reference, case) -> dict[str, dict[str, np.ndarray]]:
    """``order_fractions`` for each region of ``sky.REGIONS``.

    Parameters
    ----------
    reference : Reference
        A reference with the scattering orders' AOVs.
    case : Case
        Its latlong Case.

    Returns
    -------
    dict
        region → ``order_fractions``.
    """
    weights = sky.solid_angles(case)
    return {region: order_fractions(reference, weights, mask) for region, mask in sky.region_masks(case).items()}


def _fractions_plot(rows: list[dict], suns: tuple[float, ...]) -> bytes:
    """Plot of the whole sky's Y fraction per order against sun elevation, one line per atmosphere.

    Three panels: single, double, triple+.
    """
    figure = MplFigure(figsize=(11, 3.4))
    axes = figure.subplots(1, 3, sharex=True)
    for k, (order, label) in enumerate(zip(ORDERS, ORDER_LABELS)):
        for atmosphere, mine in sky.grouped(rows).items():
            values = [r["regions"]["sky"][order][3] for r in mine]
            axes[k].plot(suns, values, marker="o", label=atmosphere)
        axes[k].set_title(f"{label} scattering")
        axes[k].set_xlabel("sun elevation [deg]")
        axes[k].grid(alpha=0.3)
    axes[0].set_ylabel("fraction of the sky's Y")
    axes[0].legend(fontsize=8)
    return figure_png(figure)


def _zenith_horizon_plot(rows: list[dict], suns: tuple[float, ...]) -> bytes:
    """Plot of the single-scattering fraction at the zenith and the horizon against sun elevation.

    Per atmosphere, the zenith solid and the horizon dashed, in each channel (R, G, B drawn in red,
    green, blue).
    """
    groups = sky.grouped(rows)
    figure = MplFigure(figsize=(3.2 * len(groups), 3.4))
    axes = figure.subplots(1, len(groups), sharey=True, squeeze=False)[0]
    for axis, (atmosphere, mine) in zip(axes, groups.items()):
        for c, colour in enumerate(("tab:red", "tab:green", "tab:blue")):
            for region, style in (("zenith", "-"), ("horizon", "--")):
                axis.plot(suns, [r["regions"][region]["order1"][c] for r in mine], style, color=colour,
                          label=f"{CHANNELS[c]} {region}")
        axis.set_title(atmosphere, fontsize=9)
        axis.set_xlabel("sun elevation [deg]")
        axis.grid(alpha=0.3)
    axes[0].set_ylabel("single-scattering fraction")
    axes[0].legend(fontsize=7)
    return figure_png(figure)


def run(cache: ReferenceCache, variant: str, progress: sky.Progress) -> ExperimentResult:
    """Render (or reuse) every Case and measure the order fractions (module docstring).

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
    rows = []
    for preset, turbidity in ATMOSPHERES:
        atmosphere, label = load_atmosphere(preset, turbidity), atmosphere_name(preset, turbidity)
        for sun in suns:
            case = sky.sky_case(atmosphere, sun, width)
            reference = sky.reference(cache, case, spp, f"{label} sun {sun:+g}", progress, aovs=True)
            rows.append({"atmosphere": label, "sun_elevation_deg": sun, "regions": case_fractions(reference, case)})
    table_rows = [[r["atmosphere"], r["sun_elevation_deg"]]
                  + [round(100 * r["regions"]["sky"][o][3], 1) for o in ORDERS]
                  + [round(100 * r["regions"][region]["order1"][3], 1) for region in ("zenith", "horizon")]
                  for r in rows]
    return ExperimentResult(
        NAME, TITLE, variant, findings(rows),
        {"columns": ["atmosphere", "sun [deg]", "single % (sky Y)", "double %", "triple+ %",
                     "single % zenith", "single % horizon"], "rows": table_rows},
        {"camera": sky.latlong_camera(width), "spp": spp,
         "observer_altitude_m": sky.OBSERVER_ALTITUDE, "mode": "rgb", "channels": list(CHANNELS),
         "regions": {"zenith_min_elevation_deg": sky.ZENITH_MIN_ELEVATION_DEG,
                     "horizon_max_elevation_deg": sky.HORIZON_MAX_ELEVATION_DEG},
         "cases": rows},
        [Figure("fractions", "Share of the whole sky's luminance-like Y (solid-angle weighted) in single, double "
                             "and triple-or-higher scattering against sun elevation.", _fractions_plot(rows, suns)),
         Figure("zenith-horizon", f"Single-scattering fraction per channel (680/550/440 nm) at the zenith (elevation ≥ "
                                  f"{sky.ZENITH_MIN_ELEVATION_DEG:g}°, solid) and near the horizon (< "
                                  f"{sky.HORIZON_MAX_ELEVATION_DEG:g}°, dashed).", _zenith_horizon_plot(rows, suns))])


def findings(rows: list[dict]) -> list[str]:
    """Sentences on the measured fractions.

    The range of the whole sky's single-scattering share per atmosphere, and where it is smallest.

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
        single = [r["regions"]["sky"]["order1"][3] for r in mine]
        lowest = mine[int(np.argmin(single))]
        blue = lowest["regions"]["horizon"]["order1"][2]
        sentences.append(f"{atmosphere}: single scattering carries {100 * min(single):.0f}–{100 * max(single):.0f} % "
                         f"of the sky's Y over sun elevations {mine[0]['sun_elevation_deg']:g}…"
                         f"{mine[-1]['sun_elevation_deg']:g}°, least at {lowest['sun_elevation_deg']:g}° "
                         f"(near the horizon in blue there: {100 * blue:.0f} %).")
    return sentences
