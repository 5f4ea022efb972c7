"""The README's figures, written to ``docs/images/`` (PNG).

Run from the repository root, one figure at a time or all of them::

    .venv/bin/python docs/figures.py                  # every figure
    .venv/bin/python docs/figures.py models_sun45     # one figure (names below)
    .venv/bin/python docs/figures.py --spp 16 --out /tmp/figs   # a quick, noisy look

Figures:

- ``sky_sunset``, ``sky_noon``: path-traced reference skies of ``earth-bruneton``, sun
  2° and 60° above the horizon at azimuth 180° (so the sun is in the middle of the
  image), 256×128 latlong (full sphere: the ground is the lower half), rgb mode,
  ``render_case`` with the fast integrator; tone-mapped with ``scenes.preview`` (its
  automatic exposure), exactly like the PNG beside a ``skyref render sky`` EXR.
- ``models_sun05``, ``models_sun45``: the reference sky of ``earth-preetham`` at
  turbidity 3 (inside every model's range, Preetham 1999 included), sun 5° and 45° at
  azimuth 180°, on the pixel centres of the upper half of a 128×64 latlong (128×32
  directions, elevation 0–90°, rendered with the ``directions`` camera, so no time is
  spent on the ground), next to eight models evaluated on the same directions:
  fog-best-fit (fitted to this reference: a best case), hoffman-preetham-2002,
  preetham-1999, hosek-wilkie-2012, nishita-1993, oneil-2005, bruneton-2017,
  hillaire-2020. Every image is tone-mapped with the
  reference's exposure (``preview.auto_exposure`` of the reference), so brightness
  compares. Each title carries the model's rrmse against the reference
  (``validate.metrics.score``, the suite's number; the reference's own noise floor is
  in the figure title). The right column is the signed relative error of the
  luminance, (Y_model − Y_ref)/Y_ref (Y = 0.2126 R + 0.7152 G + 0.0722 B, the rgb
  channels read as Rec.709 as ``validate.metrics`` does), red too bright, blue too
  dark, clipped at ±100 %; beside the reference, its relative standard error. A model
  that does not cover the Case shows its ``NotCovered`` reason instead.

- ``terrain``: the aerial reference of the command ``skyref
  render aerial --scene terrain --atmosphere earth-bruneton --sun-elevation 15`` (its default
  view: 160×80 perspective from 2 km, 2048 spp, sun 90° to the left of the view), with its
  AOVs, next to the aerial models composited the way an engine does with a G-buffer
  (``validate.aerial``: the reference's ``surface`` times the model's transmittance plus its
  in-scattering, the model's sky above): fog-exp, fog-best-fit (fitted to this reference's
  surfaces: a best case), hoffman-preetham-2002, nishita-1993, bruneton-2017 and
  hillaire-2020; titles give the rrmse over the terrain pixels (the aerial leaderboard's
  number), the right column the signed relative luminance error as above.

References are cached as EXRs in ``--cache`` (default ``build/figures``, ignored by
git) and reused when their Case and samples match; ``--fresh`` renders them again.
Rendering the references takes nearly all the time; the models and the plot take seconds.
The references' noise is in the figures: each comparison's title gives its rrmse noise floor.
"""

import argparse
import math
import sys
import textwrap
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from skyref.validate.registry import get_model
from skyref.atmosphere.models.base import NotCovered
from skyref.atmosphere.presets import load_atmosphere
from skyref.scenes.case import Case
from skyref.scenes.preview import auto_exposure, rgb_luminance, tone_mapped, write_preview
from skyref.scenes.projection import pixel_directions
from skyref.scenes.render import render_case, write_rendered
from skyref.validate.evaluate import model_image
from skyref.validate.metrics import score

ROOT = Path(__file__).resolve().parent.parent
IMAGES = ROOT / "docs" / "images"

#: Sun azimuth (°) of the sky and model figures: 180° puts the sun in the middle of a latlong image.
SUN_AZIMUTH_DEG = 180.0
#: The integrator of every reference: the fast one, which also writes the AOVs the terrain figure needs.
INTEGRATOR = "fast"

#: name → (sun elevation °, samples per pixel) of the two sky references.
SKIES = {"sky_sunset": (2.0, 512), "sky_noon": (60.0, 1024)}
#: The atmosphere preset of the sky references.
SKY_ATMOSPHERE = "earth-bruneton"
#: The sky references' camera: a 256×128 latlong of the full sphere (the ground is the lower half).
SKY_CAMERA = {"projection": "latlong", "width": 256, "height": 128}

#: name → (sun elevation °, samples per pixel) of the model comparisons.
COMPARISONS = {"models_sun05": (5.0, 512), "models_sun45": (45.0, 1024)}
#: The atmosphere preset and turbidity of the model comparisons: turbidity 3 lies inside every model's
#: range, Preetham 1999 included.
COMPARISON_ATMOSPHERE, COMPARISON_TURBIDITY = "earth-preetham", 3.0
#: (width, height) of the compared directions: the upper half of a 128×64 latlong.
STRIP = (128, 32)
#: The sky models of the comparisons, in row order.
MODELS = ("fog-best-fit", "hoffman-preetham-2002", "preetham-1999", "hosek-wilkie-2012", "nishita-1993", "oneil-2005",
          "bruneton-2017", "hillaire-2020")
#: The signed relative luminance error (±100 %) at which the error maps' colour scale clips: a model
#: twice too bright or black reads as saturated, and the scale stays the same in every figure.
ERROR_RANGE = 1.0

#: The terrain figure: sun elevation (°), samples per pixel, and the aerial models beside it.
TERRAIN = {"terrain": (15.0, 2048)}
#: The atmosphere preset of the terrain reference.
TERRAIN_ATMOSPHERE = "earth-bruneton"
#: The aerial models of the terrain figure, in row order.
TERRAIN_MODELS = ("fog-exp", "fog-best-fit", "hoffman-preetham-2002", "nishita-1993", "bruneton-2017", "hillaire-2020")

#: Every figure's name, in the order ``main`` makes them by default.
FIGURES = tuple(SKIES) + tuple(COMPARISONS) + tuple(TERRAIN)


def reference_file(name: str, case: Case, spp: int, cache: Path, fresh: bool, aovs: bool = False) -> Path:
    """The EXR of the rendered reference of ``case``, from the cache if it matches.

    A cached EXR matches when its Case, samples per pixel and integrator are ``case``, ``spp`` and
    ``INTEGRATOR``; otherwise the reference is rendered and written to the cache.

    Parameters
    ----------
    name : str
        The figure's name, the cached file's stem.
    case : Case
        The Case to render.
    spp : int
        Samples per pixel, ≥ 1.
    cache : Path
        The cache folder (created if missing).
    fresh : bool
        Render again even if the cache matches.
    aovs : bool, optional
        Render the fast integrator's AOVs too.

    Returns
    -------
    Path
        The reference EXR, ``cache / f"{name}.exr"``.
    """
    from skyref.scenes.reference import read_reference

    path = cache / f"{name}.exr"
    if path.is_file() and not fresh:
        cached = read_reference(path)
        record = cached.metadata["render"]
        if cached.case == case.to_dict() and record.get("spp") == spp and record.get("integrator") == INTEGRATOR:
            print(f"  {name}: reference from {path}")
            return path
    print(f"  {name}: rendering {spp} spp ...", flush=True)
    rendered = render_case(case, spp, INTEGRATOR, aovs=aovs)
    cache.mkdir(parents=True, exist_ok=True)
    write_rendered(path, case, rendered)
    print(f"  {name}: rendered in {rendered.record['seconds']:.0f} s, cached in {path}")
    return path


def reference(name: str, case: Case, spp: int, cache: Path, fresh: bool) -> SimpleNamespace:
    """The rendered reference of ``case`` (radiance, stderr, record), from the cache if it matches.

    Parameters
    ----------
    name, case, spp, cache, fresh
        As for :func:`reference_file`.

    Returns
    -------
    types.SimpleNamespace
        ``radiance`` in the mode's units (``scenes.case.UNITS``) and its standard error ``stderr``,
        float64, shape (H, W, 3); ``record``, the EXR's render record (dict).
    """
    from skyref.scenes.reference import read_reference

    cached = read_reference(reference_file(name, case, spp, cache, fresh))
    return SimpleNamespace(radiance=np.asarray(cached.radiance, dtype=float),
                           stderr=np.asarray(cached.stderr, dtype=float), record=cached.metadata["render"])


def sky_figure(name: str, spp: int, out: Path, cache: Path, fresh: bool) -> Path:
    """The PNG of the sky reference ``name``, tone-mapped like the preview beside a rendered EXR.

    Parameters
    ----------
    name : str
        A key of ``SKIES``.
    spp : int
        Samples per pixel, ≥ 1.
    out : Path
        The output folder.
    cache, fresh
        As for :func:`reference_file`.

    Returns
    -------
    Path
        The PNG written, ``out / f"{name}.png"``.
    """
    elevation, _ = SKIES[name]
    case = Case(load_atmosphere(SKY_ATMOSPHERE), math.radians(elevation), math.radians(SUN_AZIMUTH_DEG),
                camera=dict(SKY_CAMERA))
    ref = reference(name, case, spp, cache, fresh)
    path = out / f"{name}.png"
    write_preview(path, ref.radiance)
    path.chmod(0o644)  # write_preview's atomic temporary file is private (0600)
    return path


def strip_directions() -> np.ndarray:
    """Pixel-centre directions of the upper half of a 128×64 latlong.

    Returns
    -------
    numpy.ndarray
        Unit vectors, shape (32, 128, 3).
    """
    width, height = STRIP
    directions, _ = pixel_directions({"projection": "latlong", "width": width, "height": 2 * height})
    return directions[:height]


def comparison_case(elevation_deg: float, directions: np.ndarray) -> Case:
    """The Case of a model comparison: the ``directions`` camera over the comparison atmosphere.

    Parameters
    ----------
    elevation_deg : float
        Sun elevation above the horizon (°).
    directions : numpy.ndarray
        Unit view directions, shape (..., 3); flattened into a one-row image.

    Returns
    -------
    Case
        ``COMPARISON_ATMOSPHERE`` at ``COMPARISON_TURBIDITY``, the sun at ``SUN_AZIMUTH_DEG``.
    """
    flat = directions.reshape(-1, 3)
    camera = {"projection": "directions", "directions": flat.tolist(), "width": len(flat), "height": 1}
    return Case(load_atmosphere(COMPARISON_ATMOSPHERE, COMPARISON_TURBIDITY), math.radians(elevation_deg),
                math.radians(SUN_AZIMUTH_DEG), camera=camera)


def relative_error(image: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Signed relative luminance error, (Y_model − Y_ref)/Y_ref.

    Parameters
    ----------
    image : numpy.ndarray
        The model's linear RGB, shape (H, W, 3).
    ref : numpy.ndarray
        The reference's linear RGB, in the same units, shape (H, W, 3).

    Returns
    -------
    numpy.ndarray
        The error, dimensionless, shape (H, W); NaN where Y_ref ≤ 0.
    """
    y_ref = rgb_luminance(ref)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(y_ref > 0, (rgb_luminance(image) - y_ref) / y_ref, np.nan)


def comparison_figure(name: str, spp: int, out: Path, cache: Path, fresh: bool) -> Path:
    """The PNG of the model comparison ``name``: the reference and every model of ``MODELS``.

    Parameters
    ----------
    name : str
        A key of ``COMPARISONS``.
    spp : int
        Samples per pixel of the reference, ≥ 1.
    out : Path
        The output folder.
    cache, fresh
        As for :func:`reference_file`.

    Returns
    -------
    Path
        The PNG written, ``out / f"{name}.png"``.
    """
    elevation, _ = COMPARISONS[name]
    directions = strip_directions()
    shape = directions.shape
    case = comparison_case(elevation, directions)
    ref = reference(name, case, spp, cache, fresh)
    radiance, stderr = ref.radiance.reshape(shape), ref.stderr.reshape(shape)
    valid = np.ones(shape[:2], dtype=bool)
    rows = [("reference", None)]
    for model_name in MODELS:
        model = get_model(model_name)
        start = time.perf_counter()
        try:
            image = model_image(model, case, SimpleNamespace(radiance=radiance), directions, valid)
        except NotCovered as reason:
            rows.append((model_name, reason.reason))
            print(f"  {model_name}: not covered ({reason.reason})")
            continue
        metrics = score(image, radiance, stderr, directions, valid, case.sun_direction, case.mode, flip=False)
        rows.append((model_name, (image, metrics)))
        print(f"  {model_name}: rrmse {metrics['rrmse']:.3f} ({time.perf_counter() - start:.1f} s)")
    floor = score(radiance, radiance, stderr, directions, valid, case.sun_direction, case.mode,
                  flip=False)["noise_floor_rrmse"]

    width, height = STRIP
    title = (f"{COMPARISON_ATMOSPHERE} (turbidity {COMPARISON_TURBIDITY:g}), sun {elevation:g}° above the horizon: "
             f"the upper hemisphere, latlong {width}×{height}, rgb mode, one exposure for all images\n"
             f"rrmse over the sky pixels; the reference's own noise gives rrmse {floor:.1%} (noise floor)")
    return rows_figure(out / f"{name}.png", rows, radiance, stderr, f"reference: path traced ({INTEGRATOR}, {spp} spp)",
                       title, extent=(0.0, 360.0, 0.0, 90.0))


def rows_figure(path: Path, rows: list, radiance: np.ndarray, stderr: np.ndarray, reference_title: str, title: str,
                extent: tuple[float, float, float, float] | None = None) -> Path:
    """A figure of one row per entry of ``rows``, one exposure for every image.

    Each row is the reference and its relative standard error, a model's image and its signed
    relative luminance error, or a model's ``NotCovered`` reason.

    Parameters
    ----------
    path : Path
        The PNG to write.
    rows : list of (str, content)
        (label, content): content None for the reference, (image, metrics) for a model's image
        (linear RGB of shape (H, W, 3) and its ``validate.metrics`` scores), or a str, the model's
        ``NotCovered`` reason.
    radiance : numpy.ndarray
        The reference's radiance, shape (H, W, 3); its ``preview.auto_exposure`` sets the exposure.
    stderr : numpy.ndarray
        Its standard error, same units and shape.
    reference_title : str
        The reference image's title.
    title : str
        The figure's title.
    extent : tuple of float, optional
        (azimuth 0–360°, elevation 0–90°) labels latlong axes; None shows the images as they are.

    Returns
    -------
    Path
        ``path``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    exposure = auto_exposure(radiance)
    aspect = "auto" if extent else "equal"
    fig = plt.figure(figsize=(11.0, (1.5 if extent else 2.9) * len(rows) + 1.0))
    grid = fig.add_gridspec(len(rows) + 1, 2, height_ratios=(1,) * len(rows) + (0.1 if extent else 0.05,),
                            hspace=0.75 if extent else 0.3, wspace=0.08, top=0.93, bottom=0.04)
    axes = np.array([[fig.add_subplot(grid[row, column]) for column in range(2)] for row in range(len(rows))])
    errors = None
    for row, (label, content) in enumerate(rows):
        left, right = axes[row]
        for axis in (left, right):
            if extent:
                axis.set_xticks((0, 90, 180, 270, 360))
                axis.set_yticks((0, 45, 90))
                axis.tick_params(labelsize=7, length=2)
                if row < len(rows) - 1:
                    axis.set_xticklabels([])
            else:
                axis.set_xticks([])
                axis.set_yticks([])
        right.set_yticklabels([])
        if content is None:  # the reference
            left.imshow(tone_mapped(radiance, exposure), extent=extent, aspect=aspect, interpolation="nearest")
            left.set_title(reference_title, fontsize=9, loc="left")
            with np.errstate(divide="ignore", invalid="ignore"):
                noise = rgb_luminance(stderr) / rgb_luminance(radiance)
            errors = right.imshow(noise, extent=extent, aspect=aspect, cmap="RdBu_r", vmin=-ERROR_RANGE,
                                  vmax=ERROR_RANGE, interpolation="nearest")
            right.set_title(f"reference noise: relative standard error (median {np.nanmedian(noise):.0%})",
                            fontsize=9, loc="left")
        elif isinstance(content, str):  # not covered
            for axis in (left, right):
                axis.set_facecolor("0.85")
            left.text(0.5, 0.5, "not covered:\n" + textwrap.fill(content, 70), ha="center", va="center", fontsize=8,
                      transform=left.transAxes)
            left.set_title(label, fontsize=9, loc="left")
            right.set_title(f"{label}: no image", fontsize=9, loc="left")
        else:
            image, metrics = content
            left.imshow(tone_mapped(image, exposure), extent=extent, aspect=aspect, interpolation="nearest")
            note = " (best case: fitted to this reference)" if getattr(get_model(label), "needs_reference",
                                                                        False) else ""
            left.set_title(f"{label}{note}: rrmse {metrics['rrmse']:.1%}", fontsize=9, loc="left")
            right.imshow(relative_error(image, radiance), extent=extent, aspect=aspect, cmap="RdBu_r",
                         vmin=-ERROR_RANGE, vmax=ERROR_RANGE, interpolation="nearest")
            bias = metrics["luminance_err"]
            right.set_title(f"{label}: (Y_model − Y_ref)/Y_ref, mean bias {bias:+.0%}", fontsize=9, loc="left")
        if extent:
            left.set_ylabel("elevation °", fontsize=7)
    if extent:
        for axis in axes[-1]:
            axis.set_xlabel("azimuth ° (sun at 180°)", fontsize=7)
    bar = fig.colorbar(errors, cax=fig.add_subplot(grid[-1, 1]), orientation="horizontal",
                       format=matplotlib.ticker.PercentFormatter(1.0, decimals=0))
    bar.ax.tick_params(labelsize=7)
    bar.set_label("relative luminance error (red: model too bright, blue: too dark; clipped at ±100 %)",
                  fontsize=8)
    fig.suptitle(title, fontsize=10, y=0.995)
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return path


def terrain_case(elevation_deg: float) -> Case:
    """The Case of ``skyref render aerial --scene terrain --atmosphere earth-bruneton --sun-elevation E``.

    It is the scene's default view (``scenes.aerial.DEFAULT_VIEWS``), sun at azimuth 0.

    Parameters
    ----------
    elevation_deg : float
        Sun elevation E above the horizon (°).

    Returns
    -------
    Case
        The terrain Case.
    """
    from skyref.scenes.aerial import DEFAULT_VIEWS

    view = DEFAULT_VIEWS["terrain"]
    air = load_atmosphere(TERRAIN_ATMOSPHERE)
    camera = {"projection": "perspective", "width": view.width, "height": view.width // 2,
              **view.camera(air.ground_radius, view.altitude)}
    return Case(air, math.radians(elevation_deg), 0.0, view.altitude, camera, scene="terrain")


def terrain_figure(name: str, spp: int, out: Path, cache: Path, fresh: bool) -> Path:
    """The PNG of the terrain figure: the aerial reference and the models of ``TERRAIN_MODELS``.

    The models are composited on the reference's G-buffer (``validate.aerial``) and scored over the
    terrain pixels.

    Parameters
    ----------
    name : str
        A key of ``TERRAIN``.
    spp : int
        Samples per pixel of the reference, ≥ 1.
    out : Path
        The output folder.
    cache, fresh
        As for :func:`reference_file`.

    Returns
    -------
    Path
        The PNG written, ``out / f"{name}.png"``.
    """
    from skyref.scenes.reference import read_reference
    from skyref.validate.aerial import aerial_case, aerial_model_result, scored, surface_pixels

    elevation, _ = TERRAIN[name]
    case = terrain_case(elevation)
    reference_exr = read_reference(reference_file(name, case, spp, cache, fresh, aovs=True))
    result = aerial_case(name, case, reference_exr)
    terrain = surface_pixels(result)
    truth = (np.asarray(reference_exr.radiance, dtype=float), np.asarray(reference_exr.stderr, dtype=float))
    rows = [("reference", None)]
    for model_name in TERRAIN_MODELS:
        start = time.perf_counter()
        model = aerial_model_result(get_model(model_name), result)
        if model.not_covered:
            rows.append((model_name, model.not_covered))
            continue
        metrics = scored(result, model.image, truth, terrain, flip=False)
        rows.append((model_name, (model.image, metrics)))
        print(f"  {model_name}: rrmse over the terrain {metrics['rrmse']:.3f} ({time.perf_counter() - start:.1f} s)")
    floor = scored(result, truth[0], truth, terrain, flip=False)["noise_floor_rrmse"]
    view = case.camera
    title = (f"terrain through {TERRAIN_ATMOSPHERE}, sun {elevation:g}° (90° left of the view), observer "
             f"{case.observer_altitude / 1e3:g} km, perspective {view['width']}×{view['height']} "
             f"({view['fov_deg']:g}° wide), rgb mode, one exposure for all images\n"
             f"models composited on the reference's G-buffer (surface·T + L, their sky above); rrmse over the "
             f"terrain pixels (noise floor {floor:.1%}; composite floor {result.composite_floor['rrmse']:.1%})")
    return rows_figure(out / f"{name}.png", rows, *truth,
                       f"reference: path traced ({INTEGRATOR}, {spp} spp, with its AOVs)", title)


def main(argv: list[str] | None = None) -> int:
    """Make the figures named on the command line (all by default).

    Parameters
    ----------
    argv : list of str, optional
        The arguments; None reads ``sys.argv``.

    Returns
    -------
    int
        The exit status, 0 (an unknown figure name exits with argparse's status 2 instead).
    """
    parser = argparse.ArgumentParser(description="Make the README figures in docs/images/.")
    parser.add_argument("figures", nargs="*", metavar="FIGURE",
                        help=f"figures to make (default all: {', '.join(FIGURES)})")
    parser.add_argument("--spp", type=int, help="samples per pixel for every reference (default: per figure)")
    parser.add_argument("--out", default=str(IMAGES), help="output folder (default docs/images)")
    parser.add_argument("--cache", default=str(ROOT / "build" / "figures"), help="reference EXR cache")
    parser.add_argument("--fresh", action="store_true", help="render the references again")
    args = parser.parse_args(argv)
    unknown = [name for name in args.figures if name not in FIGURES]
    if unknown:
        parser.error(f"unknown figure {unknown[0]!r} (figures: {', '.join(FIGURES)})")
    out, cache = Path(args.out), Path(args.cache)
    out.mkdir(parents=True, exist_ok=True)
    for name in args.figures or FIGURES:
        start = time.perf_counter()
        print(f"{name}:", flush=True)
        if name in SKIES:
            path = sky_figure(name, args.spp or SKIES[name][1], out, cache, args.fresh)
        elif name in TERRAIN:
            path = terrain_figure(name, args.spp or TERRAIN[name][1], out, cache, args.fresh)
        else:
            path = comparison_figure(name, args.spp or COMPARISONS[name][1], out, cache, args.fresh)
        print(f"  wrote {path} ({time.perf_counter() - start:.0f} s)", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
