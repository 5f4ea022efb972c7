"""Experiment ``ozone``: the blue of the zenith after sunset, with and without ozone.

After sunset the zenith is lit by sunlight that crossed the atmosphere tangentially, through the
ozone layer (10–40 km, peak 25 km here). Ozone's Chappuis band (500–700 nm, peak near 600 nm)
absorbs orange and red along that long path, which keeps the twilight zenith blue; Rayleigh
scattering alone would leave it much less blue (Hulburt 1953, "Explanation of the brightness and
color of the sky, particularly the twilight sky", JOSA 43(2), 113).

Method: earth-bruneton (300 DU, ``atmosphere.ozone`` cross-sections) and the same atmosphere
without its ``ozone`` constituent, spectral mode (CIE XYZ of the G173 sun), latlong skies from
2 m with the sun a few degrees below the horizon. The zenith colour is the solid-angle-weighted
mean CIE XYZ over the zenith cap (elevation ≥ 60°, ``validate.experiments.sky``): its u′v′ (CIE
1976), its correlated colour temperature and Duv (Ohno 2013, colour-science, from CIE 1960 uv;
bluer is hotter; None outside the method's 1000–100 000 K table), the ratio B/R of its linear
Rec.709 (with a standard error from the pixels' independent errors) and its luminance
683.002·Y cd/m² for the G173 sun.
"""

from dataclasses import replace
from typing import Any

import colour
import numpy as np
from matplotlib.figure import Figure as MplFigure

from skyref.atmosphere.atmosphere import Atmosphere
from skyref.atmosphere.presets import load_atmosphere
from skyref.atmosphere.spectrum import K_M, chromaticity_uv
from skyref.scenes.case import Case
from skyref.scenes.reference import Reference
from skyref.validate.cache import ReferenceCache
from skyref.validate.experiments import sky
from skyref.validate.experiments.figures import image_grid
from skyref.validate.experiments.result import ExperimentResult, Figure, figure_png

NAME = "ozone"
TITLE = "Ozone: the blue of the zenith after sunset"
PRESET = "earth-bruneton"
OZONE = "ozone"
#: variant → (sun elevations in degrees, latlong width, samples per pixel).
CCT_DOMAIN_K = (1000.0, 100000.0)
"""The temperatures Ohno 2013's Planckian table spans in colour-science (K)."""
SETTINGS = {"quick": ((-2.0, -4.0, -6.0), 32, 512),
            "full": ((-2.0, -3.0, -4.0, -5.0, -6.0), 64, 2048)}


def without_ozone(atmosphere: Atmosphere) -> Atmosphere:
    """``atmosphere`` without its ``ozone`` constituent (named ``<name>-no-ozone``).

    Parameters
    ----------
    atmosphere : Atmosphere
        An atmosphere with an ``ozone`` constituent.

    Returns
    -------
    Atmosphere
        The atmosphere without it.

    Raises
    ------
    InputError
        If it has no ozone constituent.
    """
    atmosphere.constituent(OZONE)  # an error if it has none
    return replace(atmosphere, name=f"{atmosphere.name}-no-ozone",
                   constituents=tuple(c for c in atmosphere.constituents if c.name != OZONE))


def zenith_colour(reference: Reference, case: Case) -> dict[str, Any]:
    """The zenith cap's mean colour of a spectral reference.

    ``xyz`` (absolute CIE XYZ, W m⁻² sr⁻¹), ``uv`` (u′, v′), ``cct_k`` (None outside
    :data:`CCT_DOMAIN_K`) and ``duv`` (Ohno 2013), ``luminance_cd_m2``, ``blue_red`` the ratio of its
    linear Rec.709 B to R and ``blue_red_stderr``.

    Parameters
    ----------
    reference : Reference
        A spectral reference.
    case : Case
        Its latlong Case.

    Returns
    -------
    dict
        The colour, as above.
    """
    xyz_image = np.stack([reference.channels[c] for c in "XYZ"], axis=-1).astype(np.float64)
    weights, mask = sky.solid_angles(case), sky.region_masks(case)["zenith"]
    xyz = sky.region_mean(xyz_image, weights, mask)
    rgb = sky.region_mean(reference.radiance.astype(np.float64), weights, mask)
    rgb_stderr = sky.region_stderr(reference.stderr.astype(np.float64), weights, mask)
    u, v = chromaticity_uv(xyz)
    cct, duv = colour.temperature.uv_to_CCT(np.array([u, 2.0 * v / 3.0]), method="Ohno 2013")
    blue_red = float(rgb[2] / rgb[0])
    return {"xyz": xyz, "uv": [u, v], "cct_k": float(cct) if CCT_DOMAIN_K[0] <= cct <= CCT_DOMAIN_K[1] else None,
            "duv": float(duv), "luminance_cd_m2": float(K_M * xyz[1]), "blue_red": blue_red,
            "blue_red_stderr": blue_red * float(np.hypot(rgb_stderr[2] / rgb[2], rgb_stderr[0] / rgb[0]))}


def _colour_plot(rows: list[dict], suns: tuple[float, ...]) -> bytes:
    """Zenith CCT and B/R against sun elevation, with and without ozone."""
    figure = MplFigure(figsize=(10, 3.4))
    axes = figure.subplots(1, 3)
    for atmosphere, style in (("with ozone", "-o"), ("without ozone", "--s")):
        mine = [r["zenith"] for r in rows if r["atmosphere"] == atmosphere]
        axes[0].plot(suns, [np.nan if z["cct_k"] is None else z["cct_k"] for z in mine], style, label=atmosphere)
        axes[1].plot(suns, [z["blue_red"] for z in mine], style, label=atmosphere)
        axes[2].semilogy(suns, [z["luminance_cd_m2"] for z in mine], style, label=atmosphere)
    for axis, label in zip(axes, ("zenith CCT [K] (Ohno 2013)", "zenith Rec.709 B / R", "zenith luminance [cd/m²]")):
        axis.set_xlabel("sun elevation [deg]")
        axis.set_title(label, fontsize=9)
        axis.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    return figure_png(figure)


def run(cache: ReferenceCache, variant: str, progress: sky.Progress) -> ExperimentResult:
    """Render (or reuse) the twilight skies with and without ozone and measure the zenith's colour.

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
    atmospheres = {"with ozone": load_atmosphere(PRESET)}
    atmospheres["without ozone"] = without_ozone(atmospheres["with ozone"])
    rows, images = [], []
    for sun in suns:
        panels = []
        for label, atmosphere in atmospheres.items():
            case = sky.sky_case(atmosphere, sun, width, "spectral")
            reference = sky.reference(cache, case, spp, f"{atmosphere.name} sun {sun:+g}", progress)
            rows.append({"atmosphere": label, "sun_elevation_deg": sun, "zenith": zenith_colour(reference, case)})
            panels.append((label, reference.radiance[:width // 4]))
        images.append((f"sun {sun:g}°", panels))
    return ExperimentResult(
        NAME, TITLE, variant, findings(rows, suns),
        {"columns": ["atmosphere", "sun [deg]", "zenith CCT [K]", "Duv", "u′", "v′", "B/R", "± B/R",
                     "zenith cd/m²"],
         "rows": [[r["atmosphere"], r["sun_elevation_deg"], _kelvin(r["zenith"]["cct_k"]), r["zenith"]["duv"],
                   r["zenith"]["uv"][0], r["zenith"]["uv"][1], r["zenith"]["blue_red"],
                   r["zenith"]["blue_red_stderr"], r["zenith"]["luminance_cd_m2"]] for r in rows]},
        {"atmosphere": PRESET, "camera": sky.latlong_camera(width),
         "spp": spp, "observer_altitude_m": sky.OBSERVER_ALTITUDE, "mode": "spectral",
         "zenith_min_elevation_deg": sky.ZENITH_MIN_ELEVATION_DEG, "cases": rows},
        [Figure("zenith", f"The zenith cap (elevation ≥ {sky.ZENITH_MIN_ELEVATION_DEG:g}°) after sunset in "
                          f"{PRESET} with and without its ozone: correlated colour temperature, Rec.709 blue/red "
                          "ratio and luminance.", _colour_plot(rows, suns)),
         Figure("images", "Upper hemisphere (sun at the left and right edges) with and without ozone, each pair at "
                          "the exposure of the ozone sky.", image_grid(images))])


def _kelvin(cct: float | None) -> str:
    """A CCT for people: "14640 K", or "> 100000 K" beyond the method's table."""
    return f"> {CCT_DOMAIN_K[1]:.0f} K" if cct is None else f"{cct:.0f} K"


def findings(rows: list[dict], suns: tuple[float, ...]) -> list[str]:
    """Sentences on the zenith's CCT and B/R with and without ozone at each sun elevation.

    Parameters
    ----------
    rows : list of dict
        The experiment's rows (``run``).
    suns : tuple of float
        The sun elevations (deg).

    Returns
    -------
    list of str
        The sentences.
    """
    by = {(r["atmosphere"], r["sun_elevation_deg"]): r["zenith"] for r in rows}
    parts = [f"{sun:g}°: {_kelvin(by['with ozone', sun]['cct_k'])} vs {_kelvin(by['without ozone', sun]['cct_k'])} "
             f"(B/R {by['with ozone', sun]['blue_red']:.2f} vs {by['without ozone', sun]['blue_red']:.2f})"
             for sun in suns]
    dimmer = [1 - by["with ozone", sun]["luminance_cd_m2"] / by["without ozone", sun]["luminance_cd_m2"]
              for sun in suns]
    return [f"Zenith colour temperature with vs without ozone, sun at {'; '.join(parts)}.",
            f"Ozone dims the zenith by {100 * min(dimmer):.0f}–{100 * max(dimmer):.0f} % over these sun elevations."]
