"""A published figure the suite reproduces: Hillaire 2020's RMSE of Bruneton's model.

S. Hillaire, "A Scalable and Production Ready Sky and Atmosphere Rendering Technique",
Computer Graphics Forum 39(4) (EGSR 2020), compares Bruneton's model (his port of Bruneton's
2017 implementation) and his own with his volumetric path tracer on an Earth daytime view and
gives the RMSE of Bruneton's model per channel, about (1.4, 2.3, 6.1)·10⁻³ in R, G, B
(:data:`PAPER_RMSE`). His setup, from the paper and its repository sebh/UnrealEngineSkyAtmosphere
(``SkyAtmosphereCommon.cpp``, ``RenderSkyPathTracing.hlsl``):

- the atmosphere of Bruneton's demo (our ``earth-bruneton``: the same Rayleigh, Mie and ozone
  coefficients at 680/550/440 nm and profiles), 100 km thick (top at 6460 km; ours 60 km: the
  layer between holds ~0.05 % of the air), over a black ground (albedo 0);
- a sun of unit irradiance per channel ("a normalised sun illuminance ... the LUTs act as a
  transfer factor"): radiance per unit top-of-atmosphere irradiance, sr⁻¹, the rgb mode's units;
- the reference: his GPU path tracer (delta tracking, the sun a delta light, Rayleigh and
  Henyey–Greenstein g = 0.8 phase functions), on the demo's perspective camera;
  Bruneton's tables in 16-bit floats (the repository's default texture format).

The equivalent here, :func:`hillaire_2020_comparison`, uses the Cases of ``results`` that
match his: rgb mode, scalar (not polarised: his path tracer is scalar), exactly ``earth-bruneton``
with a black ground (:func:`paper_atmosphere`), the sun at least :data:`DAYTIME_SUN_DEG` above the
horizon, an observer within :data:`GROUND_OBSERVER_M` of the ground. Per Case and per channel c, over
the sky pixels of the metrics (mask ``sky`` of ``validate.masks``: elevation ≥ 0), every pixel weighing the same:

- RMSE_c = √mean((m_c − r_c)²), absolute, in the mode's units (m the model, r the reference);
- the reference's own noise, N_c = √mean(s_c²) (s its standard error): the RMSE a perfect model
  would read against this reference, since E[RMSE²] = (true RMSE)² + N²;
- the noise-corrected RMSE, √max(RMSE_c² − N_c², 0), the estimate of the true RMSE.

Each is then averaged over the matching Cases a model covers. Agreement with the paper, per
channel, on the averaged noise-corrected RMSE: above :data:`AGREEMENT_FACTOR` (2) × the paper's
value is "higher"; otherwise, a reference noise N_c of at least paper/2 (the band's lower edge)
cannot confirm a value inside the band, whose estimate then depends on how well the noise itself
is known ("unresolved"); else within a factor 2 "agrees", below the band "lower". A model agrees
when every channel does.

What differs from his setup is :data:`SETUP_DIFFERENCES` (shown in the report).
"""

import math
from typing import Any

import numpy as np

from skyref.atmosphere.atmosphere import Atmosphere
from skyref.atmosphere.presets import load_atmosphere
from skyref.validate.masks import main_mask_name, masks

PAPER_RMSE = (1.4e-3, 2.3e-3, 6.1e-3)
"""Hillaire 2020's daytime RMSE of Bruneton's model against his path tracer, R, G, B (sr⁻¹ per
unit solar irradiance)."""

MODELS = ("bruneton-2017", "hillaire-2020")
"""The models compared with :data:`PAPER_RMSE`."""

AGREEMENT_FACTOR = 2.0
"""Ours agrees with the paper in a channel when within this factor of its value."""

DAYTIME_SUN_DEG = 10.0
"""Lowest sun elevation (degrees) of a daytime Case."""

GROUND_OBSERVER_M = 100.0
"""Highest observer altitude (m) of a ground view."""

SETUP_DIFFERENCES = (
    "What differs from his setup (the paper and its repository sebh/UnrealEngineSkyAtmosphere): his figure "
    "is measured on the demo's perspective camera at a daytime sun, ours is the mean over full upper "
    "hemispheres (latlong, each pixel the same weight, so the zenith weighs more than in a perspective frame) "
    "at several sun elevations; his atmosphere is 100 km thick, ours 60 km (the layer between holds ~0.05 % "
    "of the air); his Bruneton tables are 16-bit GPU textures, ours float32 numpy arrays; the references come "
    "from two independent path tracers (his on the GPU, ours with Mitsuba). The paper's figure is for "
    "Bruneton's model; Hillaire 2020 is shown next to the same value for scale.")
"""Plain text: how our equivalent of :data:`PAPER_RMSE` differs from the paper's measurement."""


def paper_atmosphere() -> Atmosphere:
    """The atmosphere of the paper's comparison: ``earth-bruneton`` over a black ground.

    Returns
    -------
    Atmosphere
        The atmosphere.
    """
    return load_atmosphere("earth-bruneton").with_albedo(0.0)


def matches_paper(case: Any) -> bool:
    """Whether a Case is the paper's setup: rgb, scalar, :func:`paper_atmosphere`, daytime, a ground view.

    Scalar: his path tracer solves the scalar equation, so a polarised reference is not his.

    Parameters
    ----------
    case : Case
        The Case.

    Returns
    -------
    bool
        Whether it matches.
    """
    return (case.mode == "rgb" and not case.polarized and case.atmosphere.to_dict() == paper_atmosphere().to_dict()
            and math.degrees(case.sun_elevation) >= DAYTIME_SUN_DEG
            and case.observer_altitude <= GROUND_OBSERVER_M)


def channel_rmse(values: np.ndarray) -> np.ndarray:
    """RMSE √mean(v²) per channel of (n, 3) values, shape (3,), in their units.

    Parameters
    ----------
    values : numpy.ndarray
        (n, 3) differences, any units.

    Returns
    -------
    numpy.ndarray
        (3,), same units.
    """
    return np.sqrt(np.mean(np.square(values), axis=0))


def noise_corrected(rmse: np.ndarray, noise: np.ndarray) -> np.ndarray:
    """Noise-corrected RMSE √max(RMSE² − N², 0): the RMSE against a noise-free reference, estimated.

    Parameters
    ----------
    rmse : numpy.ndarray
        RMSE per channel, (3,).
    noise : numpy.ndarray
        The reference's noise N per channel (RMS standard error), (3,), same units.

    Returns
    -------
    numpy.ndarray
        (3,), same units.
    """
    return np.sqrt(np.maximum(np.square(rmse) - np.square(noise), 0.0))


def case_rmse(result: Any) -> dict[str, Any]:
    """RMSE per channel of each of :data:`MODELS` on one Case (``CaseResult``), over the sky pixels.

    Parameters
    ----------
    result : CaseResult
        The Case.

    Returns
    -------
    dict
        ``{"case_id", "sun_elevation_deg", "noise": [3], "models": {name: {"rmse": [3], "corrected":
        [3]}}}`` (rgb units, sr⁻¹ per unit top-of-atmosphere irradiance); a model absent or not covering
        the Case is left out.
    """
    case, reference = result.case, result.reference
    sky = masks(result.directions, case.sun_direction, result.valid)[main_mask_name()]
    radiance = np.asarray(reference.radiance, dtype=float)[sky]
    noise = channel_rmse(np.asarray(reference.stderr, dtype=float)[sky])
    models = {}
    for name in MODELS:
        model = result.models.get(name)
        if model is None or model.not_covered is not None or model.image is None:
            continue
        rmse = channel_rmse(np.asarray(model.image, dtype=float)[sky] - radiance)
        models[name] = {"rmse": rmse.tolist(), "corrected": noise_corrected(rmse, noise).tolist()}
    return {"case_id": result.case_id, "sun_elevation_deg": math.degrees(case.sun_elevation),
            "noise": noise.tolist(), "models": models}


def channel_status(corrected: float, noise: float, paper: float) -> str:
    """A channel's status against the paper's RMSE (module docstring).

    Parameters
    ----------
    corrected : float
        The noise-corrected RMSE.
    noise : float
        The reference's noise.
    paper : float
        The paper's RMSE, same units.

    Returns
    -------
    str
        "agrees", "higher", "lower" or "unresolved".
    """
    low = paper / AGREEMENT_FACTOR
    if corrected > paper * AGREEMENT_FACTOR:
        return "higher"
    if noise >= low:
        return "unresolved"
    return "agrees" if corrected >= low else "lower"


def verdict(statuses: list[str]) -> str:
    """A model's verdict from its channels.

    "agrees", "unresolved" (some channel cannot tell, none is outside the band) or "differs".

    Parameters
    ----------
    statuses : list of str
        Each channel's ``channel_status``.

    Returns
    -------
    str
        The verdict.
    """
    if all(s == "agrees" for s in statuses):
        return "agrees"
    return "differs" if any(s in ("higher", "lower") for s in statuses) else "unresolved"


def model_summary(cases: list[dict[str, Any]], name: str) -> dict[str, Any] | None:
    """Mean RMSE, noise-corrected RMSE and reference noise of model ``name`` over the Cases it covers.

    Parameters
    ----------
    cases : list of dict
        :func:`case_rmse` entries.
    name : str
        The model.

    Returns
    -------
    dict or None
        {"cases", "rmse", "corrected", "noise", "status" (per channel, against :data:`PAPER_RMSE`),
        "verdict"}; None if it covers none.
    """
    covered = [c for c in cases if name in c["models"]]
    if not covered:
        return None
    rmse = np.mean([c["models"][name]["rmse"] for c in covered], axis=0)
    corrected = np.mean([c["models"][name]["corrected"] for c in covered], axis=0)
    noise = np.mean([c["noise"] for c in covered], axis=0)
    statuses = [channel_status(*values) for values in zip(corrected, noise, PAPER_RMSE)]
    return {"cases": len(covered), "rmse": rmse.tolist(), "corrected": corrected.tolist(),
            "noise": noise.tolist(), "status": statuses, "verdict": verdict(statuses)}


def hillaire_2020_comparison(results: list) -> dict[str, Any] | None:
    """Our equivalent of :data:`PAPER_RMSE` for :data:`MODELS` over the Cases of the paper's setup.

    Parameters
    ----------
    results : list of CaseResult
        The run's results.

    Returns
    -------
    dict or None
        ``{"paper": [3], "factor", "cases": [case_rmse ...], "models": {name: model_summary}}`` (models
        covering no matching Case left out), over the results that match the paper's setup (module
        docstring); None if none does.
    """
    cases = [case_rmse(result) for result in results if matches_paper(result.case)]
    if not cases:
        return None
    summaries = {name: model_summary(cases, name) for name in MODELS}
    return {"paper": list(PAPER_RMSE), "factor": AGREEMENT_FACTOR, "cases": cases,
            "models": {name: summary for name, summary in summaries.items() if summary is not None}}
