"""The report's pictures, each returned as PNG bytes (never written to a file here).

Drawn with matplotlib's object-oriented API on the Agg canvas (``Figure`` +
``FigureCanvasAgg``), so importing this module changes no global matplotlib state
and needs no display. Images are thumbnails and heat maps of ``CaseResult``s
(``validate.results``) and a polarised reference's degree and angle of linear
polarisation; plots are curves along the solar almucantar and principal plane, error
against sun elevation, maps of the reference's luminance and chromaticity, and for the
distance ladder in-scattering and transmittance against distance.

Conventions:

- Luminance-like value of an image: Y = 0.2126 R + 0.7152 G + 0.0722 B of its
  channels (``scenes.preview.rgb_luminance``). In spectral mode the channels are linear
  Rec.709, so Y is the CIE luminance (relative); in rgb mode they are radiances at
  680/550/440 nm, so Y is only a fixed weighting of them.
- Signed relative error of a model image m against the reference r: (Y(m) − Y(r)) / Y(r)
  per pixel, shown clipped to ±:data:`HEAT_LIMIT` on a diverging map (red: model too
  bright, blue: too dark); grey where the pixel is not scored or Y(r) ≤ 0.
- Units: radiance is in the Case's mode units (:func:`radiance_unit`): in rgb mode per unit
  top-of-atmosphere solar irradiance at each channel's wavelength (sr⁻¹), in spectral mode the
  linear Rec.709 radiance of the ASTM G173 sun (W m⁻² sr⁻¹).
- Text is at least :data:`FONT_SIZE` points, 11 px at :data:`DPI` when a figure is shown at its
  own size (the report shows plots at most that wide, colour bars at their size).
- Curves sample the images at the pixel nearest to each direction of the curve
  (``CaseResult.directions``), and plot each pixel at its own angle along the curve.
  A direction further than :data:`NEAREST_LIMIT` pixel spacings from every scored
  pixel has no sample.
"""

import io
import json
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.colors import LogNorm, Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from PIL import Image

from skyref.scenes.preview import auto_exposure, linear_polarisation, polarisation_image, rgb_luminance, tone_mapped

HEAT_LIMIT = 0.5
"""Relative errors are shown clipped to ±HEAT_LIMIT (±50 %)."""

HEAT_COLORMAP = "RdBu_r"
"""The heat maps' diverging colour map: blue too dark, red too bright, white right."""
INVALID_RGB = (160, 160, 160)
"""Colour of pixels that are not scored (heat maps)."""

THUMBNAIL_MAX_WIDTH = 512
"""Images wider than this (pixels) are box-filtered down for the report."""

CURVE_SAMPLES = 1441
"""Directions sampled along a curve (every 0.25°)."""

NEAREST_LIMIT = 1.5
"""A curve's direction takes the nearest scored pixel only within this many typical
pixel spacings (median nearest-neighbour angle between pixel centres)."""

LABEL_LENGTH = 28
"""Legend labels longer than this are shortened."""

DPI = 100
"""Pixels per inch of every figure."""
FONT_SIZE = 8
"""Points: the smallest text of every figure (11 px at DPI)."""

BAR_WIDTH = 256
"""Pixels: the colour bar's width, the report's thumbnail width, so it is shown at its own size."""

MARKERS = ("o", "s", "^", "D", "v", "P", "X")
"""The models' markers; 7 and the 10 colours are coprime, so 70 models get distinct pairs."""

LUMINOUS_EFFICACY = 683.002
"""lm/W: luminance = 683.002·Y cd/m² in spectral mode (``atmosphere.spectrum.K_M``)."""


# --- images ------------------------------------------------------------------------

def png_bytes(pixels: np.ndarray) -> bytes:
    """An (H, W, 3|4) uint8 array as PNG bytes, box-filtered to at most :data:`THUMBNAIL_MAX_WIDTH` pixels wide.

    Parameters
    ----------
    pixels : numpy.ndarray
        (H, W, 3) RGB or (H, W, 4) RGBA, uint8.

    Returns
    -------
    bytes
        PNG.
    """
    image = Image.fromarray(np.ascontiguousarray(pixels))
    if image.width > THUMBNAIL_MAX_WIDTH:
        height = max(1, round(image.height * THUMBNAIL_MAX_WIDTH / image.width))
        image = image.resize((THUMBNAIL_MAX_WIDTH, height), Image.Resampling.BOX)
    buffer = io.BytesIO()
    image.save(buffer, format="PNG")
    return buffer.getvalue()


def finite_image(image: np.ndarray) -> np.ndarray:
    """``image`` as float64 with NaN/±inf replaced by 0.

    Parameters
    ----------
    image : numpy.ndarray
        Any shape.

    Returns
    -------
    numpy.ndarray
        float64, the same shape.
    """
    return np.nan_to_num(np.asarray(image, dtype=np.float64), nan=0.0, posinf=0.0, neginf=0.0)


def reference_exposure(result) -> float:
    """The exposure of the reference's thumbnail (``scenes.preview.auto_exposure``).

    Every model's thumbnail of the same Case uses it too.

    Parameters
    ----------
    result : CaseResult
        The Case and its reference.

    Returns
    -------
    float
        The exposure (1/radiance units).
    """
    return auto_exposure(finite_image(result.reference.radiance))


def thumbnail(image: np.ndarray, exposure: float) -> bytes:
    """PNG of the tone-mapped (H, W, 3) ``image`` at ``exposure`` (``scenes.preview.tone_mapped``).

    Parameters
    ----------
    image : numpy.ndarray
        (H, W, 3) in the Case's units.
    exposure : float
        The exposure (1/radiance units, ``reference_exposure``).

    Returns
    -------
    bytes
        PNG.
    """
    return png_bytes(tone_mapped(finite_image(image), exposure))


def stokes_image(reference, component: str) -> np.ndarray | None:
    """A reference's Stokes component ``component`` (``S1``: Q, ``S2``: U) as an (H, W, 3) image, or None.

    Parameters
    ----------
    reference : Reference
        The reference (``scenes.reference``); a polarised one has ``S1.R/G/B`` … channels.
    component : str
        "S1", "S2" or "S3".

    Returns
    -------
    numpy.ndarray or None
        float64, the Case's units, non-finite values 0; None without those channels.
    """
    names = [f"{component}.{c}" for c in "RGB"]
    channels = getattr(reference, "channels", None) or {}
    if not all(name in channels for name in names):
        return None
    return finite_image(np.stack([channels[name] for name in names], axis=-1))


def polarisation_images(result) -> tuple[bytes, bytes, float] | None:
    """A polarised reference's degree and angle of linear polarisation as PNGs, or None for a scalar one.

    Both of the luminance-weighted Stokes vector (``scenes.preview.linear_polarisation``): the degree
    as grey, 0 black to 1 white; the angle as ``scenes.preview.polarisation_image`` draws it (hue the
    angle, brightness the degree).

    Parameters
    ----------
    result : CaseResult
        The Case and its reference.

    Returns
    -------
    tuple or None
        (degree PNG, angle PNG, the largest degree on the scored pixels, dimensionless; NaN if none), or
        None if the reference has no ``S1``/``S2`` channels.
    """
    q, u = stokes_image(result.reference, "S1"), stokes_image(result.reference, "S2")
    if q is None or u is None:
        return None
    radiance = finite_image(result.reference.radiance)
    degree, _ = linear_polarisation(radiance, q, u)
    grey = np.repeat(np.round(255 * degree)[..., None], 3, axis=-1).astype(np.uint8)
    scored = degree[np.asarray(result.valid, dtype=bool)]
    return (png_bytes(grey), png_bytes(polarisation_image(radiance, q, u)),
            float(scored.max()) if scored.size else math.nan)


def relative_error(result, model_image: np.ndarray) -> np.ndarray:
    """Signed relative error (Y(m) − Y(r)) / Y(r) of the luminance-like values against the reference radiance.

    Parameters
    ----------
    result : CaseResult
        The Case and its reference.
    model_image : numpy.ndarray
        (H, W, 3) the model's image, in the Case's units.

    Returns
    -------
    numpy.ndarray
        (H, W), dimensionless; NaN where the pixel is not scored, the model is not finite, or Y(r) ≤ 0.
    """
    return signed_relative_error(model_image, result.reference.radiance, result.valid)


def signed_relative_error(image: np.ndarray, reference: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Signed relative error (Y(m) − Y(r)) / Y(r) of the luminance-like values of ``image``.

    Parameters
    ----------
    image, reference : numpy.ndarray
        (H, W, 3) in the same units.
    valid : numpy.ndarray
        (H, W) bool, the scored pixels.

    Returns
    -------
    numpy.ndarray
        (H, W), dimensionless; NaN off ``valid``, where the image is not finite, or Y(r) ≤ 0.
    """
    y_reference = rgb_luminance(finite_image(reference))
    image = np.asarray(image, dtype=np.float64)
    y_image = rgb_luminance(finite_image(image))
    ok = np.asarray(valid, dtype=bool) & (y_reference > 0) & np.isfinite(image).all(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(ok, (y_image - y_reference) / y_reference, np.nan)


def heat_map(error: np.ndarray) -> bytes:
    """PNG of an (H, W) signed relative error on the diverging map, clipped to ±HEAT_LIMIT.

    Parameters
    ----------
    error : numpy.ndarray
        (H, W) signed relative error, dimensionless, NaN where not scored (grey).

    Returns
    -------
    bytes
        PNG.
    """
    cmap = colormaps[HEAT_COLORMAP]
    scaled = (np.clip(np.nan_to_num(error), -HEAT_LIMIT, HEAT_LIMIT) + HEAT_LIMIT) / (2 * HEAT_LIMIT)
    rgb = np.round(255 * cmap(scaled)[..., :3]).astype(np.uint8)
    rgb[~np.isfinite(error)] = INVALID_RGB
    return png_bytes(rgb)


def heat_colour_bar() -> bytes:
    """PNG of the heat maps' colour bar (−HEAT_LIMIT … +HEAT_LIMIT, in %), :data:`BAR_WIDTH` pixels wide.

    Returns
    -------
    bytes
        PNG.
    """
    figure = Figure(figsize=(BAR_WIDTH / DPI, 0.85), dpi=DPI, layout="constrained")
    axes = figure.add_subplot()
    norm = Normalize(-100 * HEAT_LIMIT, 100 * HEAT_LIMIT)
    bar = figure.colorbar(ScalarMappable(norm=norm, cmap=colormaps[HEAT_COLORMAP]), cax=axes,
                          orientation="horizontal", extend="both")
    bar.set_label("(model − ref) / ref, luminance-like [%]", fontsize=FONT_SIZE)
    bar.ax.tick_params(labelsize=FONT_SIZE)
    return figure_png(figure)


# --- curves ------------------------------------------------------------------------

def almucantar_directions(elevation: float, azimuth: float, n: int = CURVE_SAMPLES) -> tuple[np.ndarray, np.ndarray]:
    """Unit directions on the solar almucantar (elevation = the sun's) and their azimuth from the sun.

    Parameters
    ----------
    elevation, azimuth : float
        The sun's elevation and azimuth (rad).
    n : int
        Number of directions.

    Returns
    -------
    tuple of numpy.ndarray
        (directions (n, 3), azimuth relative to the sun (n,) in rad, −π … π).
    """
    relative = np.linspace(-math.pi, math.pi, n)
    phi = azimuth + relative
    ce = math.cos(elevation)
    return np.stack([ce * np.cos(phi), ce * np.sin(phi), np.full(n, math.sin(elevation))], axis=-1), relative


def principal_plane_directions(azimuth: float, n: int = CURVE_SAMPLES) -> tuple[np.ndarray, np.ndarray]:
    """Unit directions on the great circle through the zenith and the sun's azimuth.

    Parameters
    ----------
    azimuth : float
        The sun's azimuth (rad).
    n : int
        Number of directions.

    Returns
    -------
    tuple of numpy.ndarray
        (directions (n, 3), signed zenith angle (n,) in rad, −π … π; positive toward the sun's side).
    """
    zenith = np.linspace(-math.pi, math.pi, n)
    return np.stack([np.sin(zenith) * math.cos(azimuth), np.sin(zenith) * math.sin(azimuth),
                     np.cos(zenith)], axis=-1), zenith


def nearest_pixels(result, directions: np.ndarray) -> np.ndarray:
    """Flat indices of the scored pixels nearest to each direction (n, 3), deduplicated in the order met.

    Directions beyond NEAREST_LIMIT pixel spacings get none.

    Parameters
    ----------
    result : CaseResult
        The Case and its reference.
    directions : numpy.ndarray
        (n, 3) unit directions.

    Returns
    -------
    numpy.ndarray
        Flat pixel indices (int).
    """
    from scipy.spatial import cKDTree

    pixels = np.asarray(result.directions, dtype=np.float64).reshape(-1, 3)
    usable = np.flatnonzero(np.asarray(result.valid, dtype=bool).ravel() & np.isfinite(pixels).all(axis=1))
    if usable.size == 0:
        return np.zeros(0, dtype=np.intp)
    tree = cKDTree(pixels[usable])
    if usable.size > 1:
        spacing, _ = tree.query(pixels[usable], k=2)
        limit = NEAREST_LIMIT * float(np.median(spacing[:, 1]))
    else:
        limit = math.inf
    distance, index = tree.query(directions, k=1)
    hits = usable[index[distance <= limit]]
    _, first = np.unique(hits, return_index=True)
    return hits[np.sort(first)]


def curve_samples(result, curve: str) -> tuple[np.ndarray, np.ndarray] | None:
    """The scored pixels along ``curve`` and their angle along it, sorted by angle.

    Parameters
    ----------
    result : CaseResult
        The Case and its reference.
    curve : str
        "almucantar" or "principal".

    Returns
    -------
    tuple of numpy.ndarray or None
        (flat pixel indices, angle along the curve in degrees), or None if no scored pixel lies on it.
    """
    case = result.case
    pixels = np.asarray(result.directions, dtype=np.float64).reshape(-1, 3)
    if curve == "almucantar":
        directions, _ = almucantar_directions(case.sun_elevation, case.sun_azimuth)
    else:
        directions, _ = principal_plane_directions(case.sun_azimuth)
    index = nearest_pixels(result, directions)
    if index.size == 0:
        return None
    d = pixels[index]
    if curve == "almucantar":
        angle = np.arctan2(d[:, 1], d[:, 0]) - case.sun_azimuth
        angle = (angle + math.pi) % (2 * math.pi) - math.pi
    else:
        toward_sun = d[:, 0] * math.cos(case.sun_azimuth) + d[:, 1] * math.sin(case.sun_azimuth)
        angle = np.arctan2(toward_sun, d[:, 2])
    order = np.argsort(angle, kind="stable")
    return index[order], np.degrees(angle[order])


def channel_names(case) -> list[str]:
    """Labels of the three radiance channels: wavelengths in rgb mode, R/G/B otherwise.

    Parameters
    ----------
    case : Case
        The Case.

    Returns
    -------
    list of str
        Three labels.
    """
    if getattr(case, "mode", "rgb") == "rgb":
        try:
            return [f"{w:g} nm" for w in case.wavelengths]
        except (AttributeError, TypeError, ValueError):
            pass
    return ["R", "G", "B"]


def curve_plot(result, curve: str, models: Sequence[str] | None = None) -> bytes | None:
    """Plot of radiance along a curve of the sky: the reference (±2·stderr band) and every covering model.

    ``curve`` "almucantar": vs azimuth from the sun; "principal": vs signed view zenith angle in the
    sun's vertical plane; one panel per channel.

    Parameters
    ----------
    result : CaseResult
        The Case and its reference.
    curve : str
        "almucantar" or "principal".
    models : sequence of str, optional
        The models drawn, in order (default: every covering model of the result).

    Returns
    -------
    bytes or None
        PNG; None without samples.
    """
    samples = curve_samples(result, curve)
    if samples is None:
        return None
    index, angle = samples
    reference = np.asarray(result.reference.radiance, dtype=np.float64).reshape(-1, 3)[index]
    stderr = np.asarray(result.reference.stderr, dtype=np.float64).reshape(-1, 3)[index]
    names = list(result.models) if models is None else [m for m in models if m in result.models]
    curves = {}
    for i, name in enumerate(names):
        model = result.models[name]
        if (model.not_covered is None and model.image is not None
                and np.shape(model.image) == result.reference.radiance.shape):
            curves[name] = (i, np.asarray(model.image, dtype=np.float64).reshape(-1, 3)[index])
    figure = Figure(figsize=(11, 3.3), dpi=DPI)
    figure.subplots_adjust(left=0.085, right=0.83, bottom=0.16, top=0.84, wspace=0.28)
    panels = figure.subplots(1, 3, sharex=True)
    positive = bool(np.all(reference > 0))
    for c, (axes, label) in enumerate(zip(panels, channel_names(result.case))):
        low, high = reference[:, c] - 2 * stderr[:, c], reference[:, c] + 2 * stderr[:, c]
        if positive:
            low = np.maximum(low, 0.5 * reference[:, c])
        axes.fill_between(angle, low, high, color="0.75", step="mid", label="reference ±2σ", linewidth=0)
        axes.plot(angle, reference[:, c], color="black", linewidth=1.2, label="reference")
        for name, (i, values) in curves.items():
            axes.plot(angle, values[:, c], linewidth=1.0, label=plot_label(name), markevery=0.1, markersize=3,
                      **model_style(i))
        if positive:
            axes.set_yscale("log")
        if curve == "almucantar":
            axes.axvline(0.0, color="0.45", linewidth=0.8, linestyle=":")
            axes.set_xlabel("azimuth from the sun [deg]")
        else:
            axes.axvline(90.0 - math.degrees(result.case.sun_elevation), color="0.45", linewidth=0.8, linestyle=":")
            axes.axvspan(90.0, 180.0, color="0.9", linewidth=0)
            axes.axvspan(-180.0, -90.0, color="0.9", linewidth=0)
            axes.set_xlim(float(angle.min()) - 1.0, float(angle.max()) + 1.0)
            axes.set_xlabel("view zenith angle, + toward the sun [deg]")
        axes.set_title(label, fontsize=9)
        axes.tick_params(which="both", labelsize=FONT_SIZE)
    panels[0].set_ylabel(f"radiance\n[{radiance_unit(result.case.mode)}]", fontsize=9)
    handles, labels = panels[0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="center right", fontsize=FONT_SIZE, frameon=False)
    figure.suptitle(f"{'solar almucantar' if curve == 'almucantar' else 'principal plane'}"
                    f" (sun elevation {math.degrees(result.case.sun_elevation):.1f}°)", fontsize=10)
    return figure_png(figure)


# --- the distance ladder ---------------------------------------------------------------

#: The distance plot's terms: (name of the reference's AOV and of ``AerialTerms``, axis label).
DISTANCE_TERMS = (("inscatter", "in-scattered radiance"), ("transmittance", "transmittance"))


def distance_plot(result, models: Sequence[str] | None = None, k: float = 2.0) -> bytes | None:
    """Plot of a distance-ladder Case's aerial terms against distance.

    In-scattered radiance (top) and transmittance (bottom) against the ladder's ground distance (log
    axis), one panel per channel, averaged over the pixels of each column
    (``validate.aerial.ladder_columns``): the reference with its ±k·stderr band of the mean, one line
    per covering model.

    Parameters
    ----------
    result : CaseResult
        A distance-ladder Case.
    models : sequence of str, optional
        The models drawn, in order (default: every covering model of the result).
    k : float
        Half-width of the reference's band, in standard errors of the mean.

    Returns
    -------
    bytes or None
        PNG; None without a column pixel.
    """
    from skyref.scenes.aerial import LADDER_DISTANCES
    from skyref.validate.aerial import column_means, column_stderr, ladder_columns

    columns = ladder_columns(result.case, result.directions, result.aerial.depth)
    if not np.any(columns >= 0):
        return None
    distance = np.array(LADDER_DISTANCES) / 1e3
    names = list(result.models) if models is None else [m for m in models if m in result.models]
    figure = Figure(figsize=(11, 5.6), dpi=DPI)
    figure.subplots_adjust(left=0.085, right=0.83, bottom=0.09, top=0.9, wspace=0.28, hspace=0.3)
    panels = figure.subplots(2, 3, sharex=True)
    for row, (term, label) in zip(panels, DISTANCE_TERMS):
        mean, stderr = getattr(result.aerial, term)
        reference, band = column_means(columns, mean), k * column_stderr(columns, stderr)
        for c, (axes, channel) in enumerate(zip(row, channel_names(result.case))):
            axes.fill_between(distance, reference[:, c] - band[:, c], reference[:, c] + band[:, c], color="0.75",
                              label=f"reference ±{k:g}σ", linewidth=0)
            axes.plot(distance, reference[:, c], color="black", linewidth=1.2, marker="o", markersize=3,
                      label="reference")
            for i, name in enumerate(names):
                model = result.models[name]
                if model.aerial is not None:
                    values = column_means(columns, getattr(model.aerial, term))
                    axes.plot(distance, values[:, c], linewidth=1.0, label=plot_label(name), markersize=4,
                              **model_style(i))
            axes.set_xscale("log")
            axes.set_title(f"{label}, {channel}", fontsize=9)
            axes.tick_params(which="both", labelsize=FONT_SIZE)
        unit = radiance_unit(result.case.mode) if term == "inscatter" else "1"
        row[0].set_ylabel(f"{label}\n[{unit}]", fontsize=9)
    for axes in panels[-1]:
        axes.set_xlabel("ground distance [km]", fontsize=9)
    handles, labels = panels[0][0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="center right", fontsize=FONT_SIZE, frameon=False)
    figure.suptitle(f"distance ladder (sun elevation {math.degrees(result.case.sun_elevation):.1f}°, "
                    f"pixels of each column averaged)", fontsize=10)
    return figure_png(figure)


# --- error against sun elevation -----------------------------------------------------

def case_group(case) -> tuple[str, str]:
    """Group of the Cases that differ from ``case`` only in the sun's elevation.

    They share an atmosphere, observer, mode, camera, aerial scene and sun azimuth.

    Parameters
    ----------
    case : Case
        The Case.

    Returns
    -------
    tuple of (str, str)
        (key, label) of the group.
    """
    atmosphere = case.atmosphere.to_dict()
    key = json.dumps([atmosphere, case.observer_altitude, case.mode, case.camera, case.scene, case.sun_azimuth],
                     sort_keys=True, default=str)
    label = (f"{atmosphere.get('name', 'atmosphere')}, ground albedo {atmosphere['planet']['ground_albedo']:g}, "
             f"observer {case.observer_altitude:g} m, "
             f"{case.mode} mode, {case.camera.get('projection', '?')}")
    if case.scene is not None:
        label += f", {case.scene}, sun azimuth {math.degrees(case.sun_azimuth):g}°"
    return key, label


def sun_elevation_groups(results: Sequence) -> list[tuple[str, list]]:
    """[(label, results)] of Cases grouped by :func:`case_group`, in order of first appearance.

    Parameters
    ----------
    results : sequence of CaseResult
        The run's results.

    Returns
    -------
    list of (str, list)
        (label, the group's results) per group.
    """
    groups: dict[str, tuple[str, list]] = {}
    for result in results:
        key, label = case_group(result.case)
        groups.setdefault(key, (label, []))[1].append(result)
    return list(groups.values())


def error_vs_sun_elevation_plot(results: Sequence, metric: str = "rrmse", title: str = "",
                                models: Sequence[str] | None = None) -> bytes | None:
    """Plot of a metric per model against the sun's elevation over the Cases of one group.

    Each model a solid line with its colour and marker (``model_style``), its noise floor dashed in its
    colour (the only dashed lines), hollow markers where the difference is not significant, and legend
    entries for both.

    Parameters
    ----------
    results : sequence of CaseResult
        Cases of one group (:func:`sun_elevation_groups`).
    metric : str
        The metric.
    title : str
        The figure's title.
    models : sequence of str, optional
        The models drawn, in order (default: every covering model of the result).

    Returns
    -------
    bytes or None
        PNG; None if no model has two values to join.
    """
    from skyref.validate.leaderboard import NOISE_FLOOR_PREFIX, SIGNIFICANT_PREFIX, number

    names: list[str] = list(models) if models is not None else []
    if models is None:
        for result in results:
            names.extend(n for n in result.models if n not in names)
    series = {}
    for i, name in enumerate(names):
        points = []
        for result in results:
            model = result.models.get(name)
            if model is None or model.not_covered is not None:
                continue
            value = number((model.metrics or {}).get(metric))
            if value is not None:
                points.append((math.degrees(result.case.sun_elevation), value,
                               number(model.metrics.get(NOISE_FLOOR_PREFIX + metric)),
                               model.metrics.get(SIGNIFICANT_PREFIX + metric)))
        if points:
            series[name] = (i, sorted(points, key=lambda p: p[0]))
    if not any(len(points) >= 2 for _, points in series.values()):
        return None
    figure = Figure(figsize=(8, 3.6), dpi=DPI)
    figure.subplots_adjust(left=0.09, right=0.72, bottom=0.14, top=0.84)
    axes = figure.add_subplot()
    all_positive = all(p[1] > 0 for _, points in series.values() for p in points)
    for name, (i, points) in series.items():
        style = model_style(i)
        axes.plot([p[0] for p in points], [p[1] for p in points], linewidth=1.2, markersize=5,
                  label=plot_label(name), **style)
        hollow = [p for p in points if p[3] is False]
        if hollow:
            axes.plot([p[0] for p in hollow], [p[1] for p in hollow], linestyle="none", marker=style["marker"],
                      color=style["color"], markerfacecolor="white", markersize=5)
        floors = [(p[0], p[2]) for p in points if p[2] is not None]
        if floors:
            all_positive = all_positive and all(f > 0 for _, f in floors)
            axes.plot([f[0] for f in floors], [f[1] for f in floors], color=style["color"], linewidth=0.8,
                      linestyle="--")
    if all_positive:
        axes.set_yscale("log")
    axes.set_xlabel("sun elevation [deg]", fontsize=9)
    axes.set_ylabel(metric, fontsize=9)
    axes.tick_params(labelsize=FONT_SIZE)
    axes.set_title(plot_text(title), fontsize=9)
    handles, labels = axes.get_legend_handles_labels()
    handles += [Line2D([], [], color="0.4", linewidth=0.8, linestyle="--"),
                Line2D([], [], color="0.4", linestyle="none", marker="o", markerfacecolor="white")]
    labels += ["noise floor (model's colour)", "not significant"]
    figure.legend(handles, labels, loc="center right", fontsize=FONT_SIZE, frameon=False)
    return figure_png(figure)


# --- maps of the reference ---------------------------------------------------------

def reference_xyz(result) -> np.ndarray:
    """(H, W, 3) CIE XYZ of the reference.

    Its X, Y, Z channels if it has them, else ``rec709_to_xyz`` of its radiance (in rgb mode a
    pseudo-colour, not a colour).

    Parameters
    ----------
    result : CaseResult
        The Case and its reference.

    Returns
    -------
    numpy.ndarray
        (H, W, 3) XYZ in the Case's units.
    """
    channels = getattr(result.reference, "channels", None) or {}
    if all(name in channels for name in "XYZ"):
        return np.stack([np.asarray(channels[name], dtype=np.float64) for name in "XYZ"], axis=-1)
    from skyref.atmosphere.spectrum import rec709_to_xyz

    return rec709_to_xyz(finite_image(result.reference.radiance))


def reference_maps(result) -> bytes | None:
    """Maps of the reference's luminance (log scale) and chromaticity u′ and v′ (CIE 1976).

    Grey where not scored.

    Parameters
    ----------
    result : CaseResult
        The Case and its reference.

    Returns
    -------
    bytes or None
        PNG; None for a camera without a 2-D image (the ``directions`` projection).
    """
    from skyref.atmosphere.spectrum import chromaticity_uv

    camera = getattr(result.case, "camera", {}) or {}
    projection = camera.get("projection")
    if projection not in ("latlong", "fisheye"):
        return None
    xyz = reference_xyz(result)
    valid = np.asarray(result.valid, dtype=bool)
    spectral = getattr(result.case, "mode", "rgb") == "spectral"
    y = xyz[..., 1] * (LUMINOUS_EFFICACY if spectral else 1.0)
    uv = chromaticity_uv(xyz)
    lit = valid & (y > 0) & np.isfinite(uv).all(axis=-1)
    figure = Figure(figsize=(11, 2.9 if projection == "latlong" else 3.6), dpi=DPI)
    figure.subplots_adjust(left=0.05, right=0.97, bottom=0.17, top=0.88, wspace=0.3)
    panels = figure.subplots(1, 3)
    extent = (0.0, 360.0, -90.0, 90.0) if projection == "latlong" else None
    grey = colormaps["viridis"].with_extremes(bad="0.6")
    values = [np.where(lit, y, np.nan), np.where(lit, uv[..., 0], np.nan), np.where(lit, uv[..., 1], np.nan)]
    luminance_label = "luminance [cd/m²]" if spectral else "Rec.709-weighted radiance (rgb mode) [sr⁻¹]"
    labels = [luminance_label, "u′" if spectral else "u′ of the channels as Rec.709",
              "v′" if spectral else "v′ of the channels as Rec.709"]
    for i, (axes, data, label) in enumerate(zip(panels, values, labels)):
        finite = data[np.isfinite(data)]
        if i == 0 and finite.size and finite.max() > finite.min():
            norm = LogNorm(finite.min(), finite.max())
        elif finite.size:
            norm = Normalize(finite.min(), finite.max())
        else:
            norm = Normalize(0.0, 1.0)
        shown = axes.imshow(np.ma.masked_invalid(data), cmap=grey, norm=norm, extent=extent,
                            aspect="auto" if projection == "latlong" else "equal", interpolation="nearest")
        bar = figure.colorbar(shown, ax=axes, fraction=0.08, pad=0.03)
        bar.ax.tick_params(labelsize=FONT_SIZE)
        axes.set_title(label, fontsize=9)
        axes.tick_params(labelsize=FONT_SIZE)
        if projection == "latlong":
            axes.set_xlabel("azimuth [deg]", fontsize=FONT_SIZE)
            if i == 0:
                axes.set_ylabel("elevation [deg]", fontsize=FONT_SIZE)
        else:
            axes.set_xticks([])
            axes.set_yticks([])
            axes.set_xlabel("map view: right +X, up +Y", fontsize=FONT_SIZE)
    return figure_png(figure)


# --- helpers -----------------------------------------------------------------------

def model_style(i: int) -> dict[str, Any]:
    """Colour and marker of the i-th model (in the report's model order), the same in every plot.

    A solid line, the ten tab10 colours and the :data:`MARKERS` in turn (dashed lines are noise floors).

    Parameters
    ----------
    i : int
        The model's index, ≥ 0.

    Returns
    -------
    dict
        matplotlib line keywords: ``color``, ``marker``, ``linestyle``.
    """
    return {"color": colormaps["tab10"](i % 10), "marker": MARKERS[i % len(MARKERS)], "linestyle": "-"}


def radiance_unit(mode: str) -> str:
    """The unit of radiance in ``mode`` ("rgb" or "spectral"; module docstring).

    Parameters
    ----------
    mode : str
        "rgb" or "spectral".

    Returns
    -------
    str
        The unit, for labels.
    """
    return "W m⁻² sr⁻¹" if mode == "spectral" else "sr⁻¹, per unit TOA irradiance"


def plot_text(text: Any) -> str:
    """``text`` safe for matplotlib: ``$`` would start mathtext, so it is escaped.

    Parameters
    ----------
    text : object
        Anything, as ``str``.

    Returns
    -------
    str
        The escaped text.
    """
    return str(text).replace("$", r"\$")


def plot_label(name: Any) -> str:
    """A legend label for ``name``.

    Shortened to :data:`LABEL_LENGTH` characters, :func:`plot_text`, and a leading ``_`` (which
    matplotlib would hide from the legend) kept visible.

    Parameters
    ----------
    name : object
        A model's name.

    Returns
    -------
    str
        The label.
    """
    text = str(name)
    if len(text) > LABEL_LENGTH:
        text = text[:LABEL_LENGTH - 1] + "…"
    text = plot_text(text)
    return "\u200b" + text if text.startswith("_") else text


def figure_png(figure: Figure) -> bytes:
    """The figure rendered by Agg to PNG bytes (no software metadata).

    Parameters
    ----------
    figure : matplotlib.figure.Figure
        The figure.

    Returns
    -------
    bytes
        PNG.
    """
    FigureCanvasAgg(figure)
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=DPI, metadata={"Software": None})
    return buffer.getvalue()
