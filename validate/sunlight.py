"""Sunlight scores: the sun models' direct sun and the sky references' horizontal irradiance.

Each sun model's direct sun against the exact one, and the horizontal irradiance of the sky
references.

Direct sun (``direct_sun_scores``). The sunlight Cases are the sun at :data:`SUN_ELEVATIONS_DEG`
(−1° to 90°, dense near the horizon), seen from :data:`OBSERVER_ALTITUDES_M` (2 m and 10 km), in
each atmosphere and mode of a suite's sky Cases (``sunlight_groups``; the ground's albedo does not
change the direct sun). The reference is ``scenes.sunlight.direct_sun``: float64, straight rays
through the spherical atmosphere, **refraction ignored**, deterministic (no Monte Carlo, so no noise
floor). A model is any object with ``sun_transmittance(case)`` (capability SUN), evaluated through
``scenes.sunlight.model_direct_sun``. Per group, elevation and channel (:data:`CHANNELS`) of the
sun's irradiance at normal incidence: rgb mode, the mode's R, G, B (the transmittance at 680/550/440
nm, per unit top-of-atmosphere irradiance); spectral mode, the CIE XYZ of E_G173(λ)·T(λ) (W m⁻²,
CIE-weighted), not its Rec.709, whose blue goes negative for a low sun (outside the gamut: −0.28 at
the horizon from 2 m on earth-bruneton) and crosses zero, where a relative error means nothing:

- ``relative_error`` (m − r)/|r| where the exact r ≠ 0 (−1 = −100 %: a model that gives no sun);
- ``absolute_error`` m − r, always; it is the score where the exact sun is 0, because the ground
  hides it from the observer (from 2 m at −0.5° and −1°: the horizon dips only 0.045°). Those rows
  are ``hidden`` and have no relative error;
- ``delta_e2000``: CIEDE2000 of the sun's colour at one exposure, both XYZ divided by the exact Y
  (the exact sun at L* = 100; D65 white, ``validate.metrics.delta_e2000``); in rgb mode the channels
  taken as Rec.709, the convention of ``validate.metrics``; None where the exact Y ≤ 0;
- ``not_covered``: the model's reason at the elevations it does not cover (its values are None).

``summary`` gives per model and elevation the worst over groups and channels: the signed relative
error of largest magnitude, the largest ΔE2000 and the largest |absolute error| on hidden rows.

Horizontal irradiance (``horizontal_irradiance_scores``): for each sky Case of the suite (latlong or
fisheye), the reference's global, direct and diffuse irradiance on a horizontal surface at the
observer (``scenes.sunlight.horizontal_irradiance``: the rendered sky integrated with cos θ, plus
the exact direct sun; with its standard error) and each covering model's diffuse irradiance from its
image on the same pixels, with its relative error per channel.

Values are in JSON form (lists, None where not finite), as ``scores.json`` stores them (docs/CONTRACT.md).
"""

import json
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from skyref.atmosphere.models.turbidity import aerosol_turbidities
from skyref.atmosphere.spectrum import rec709_to_xyz
from skyref.scenes.sunlight import (REFRACTION, DirectSun, diffuse_horizontal, direct_sun, horizontal_irradiance,
                                    horizontal_weights, model_direct_sun)
from skyref.validate.metrics import delta_e2000

SUN_ELEVATIONS_DEG = (-1.0, -0.5, 0.0, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0, 20.0, 45.0, 90.0)
"""Sun elevations (degrees) of the sunlight Cases."""

OBSERVER_ALTITUDES_M = (2.0, 10e3)
"""Observer altitudes (m) of the sunlight Cases."""

CHANNELS = {"rgb": ("R", "G", "B"), "spectral": ("X", "Y", "Z")}
"""The channels of the direct sun's scores per mode."""

HEMISPHERE_PROJECTIONS = ("latlong", "fisheye")
"""Projections whose images cover the upper hemisphere (``scenes.sunlight.horizontal_weights``)."""


def atmosphere_label(atmosphere: Any) -> str:
    """The atmosphere's name, with ``-T<T>`` for a turbidity aerosol (as the suite's Case ids).

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.

    Returns
    -------
    str
        E.g. "earth-preetham-T5".
    """
    return atmosphere.name + "".join(f"-T{t:g}" for t in aerosol_turbidities(atmosphere))


def sunlight_groups(cases: list[Any]) -> list[tuple[str, Any, str]]:
    """The distinct atmospheres and modes of ``cases``, in order of first appearance.

    Atmospheres that differ only in their ground albedo are one (the first one's).

    Parameters
    ----------
    cases : list of Case
        The Cases.

    Returns
    -------
    list of (str, Atmosphere, str)
        (label, atmosphere, mode) per group.
    """
    groups: dict[str, tuple[str, Any, str]] = {}
    for case in cases:
        air = case.atmosphere.to_dict()
        air["planet"] = {k: v for k, v in air["planet"].items() if k != "ground_albedo"}
        key = json.dumps([air, case.mode], sort_keys=True, default=str)
        groups.setdefault(key, (atmosphere_label(case.atmosphere), case.atmosphere, case.mode))
    return list(groups.values())


def _json(values: np.ndarray) -> list:
    """``values`` as nested lists of floats, None where not finite (strict JSON)."""
    return [_json(v) for v in values] if np.ndim(values) else (float(values) if np.isfinite(values) else None)


def sun_channels(sun: DirectSun) -> np.ndarray:
    """The scored channels of the sun's irradiance (:data:`CHANNELS`).

    Parameters
    ----------
    sun : DirectSun
        A direct sun.

    Returns
    -------
    numpy.ndarray
        (n, 3): the irradiance as it is in rgb mode (per unit top-of-atmosphere irradiance), its CIE XYZ
        in spectral mode (W m⁻², CIE-weighted; ``DirectSun.irradiance`` is linear Rec.709 there).
    """
    return sun.irradiance if sun.mode == "rgb" else rec709_to_xyz(sun.irradiance)


def sun_colour_difference(model: DirectSun, exact: DirectSun) -> np.ndarray:
    """CIEDE2000 of the model's sun colours against the exact ones, both XYZ divided by the exact Y.

    Parameters
    ----------
    model, exact : DirectSun
        The model's and the exact direct sun, at the same elevations.

    Returns
    -------
    numpy.ndarray
        ΔE₀₀ (n,); NaN where the exact Y ≤ 0 or the model's row is NaN.
    """
    xyz_model, xyz_exact = rec709_to_xyz(model.irradiance), rec709_to_xyz(exact.irradiance)
    luminance = xyz_exact[:, 1:2]
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(luminance > 0, 1.0 / luminance, np.nan)
    return np.asarray(delta_e2000(xyz_model * scale, xyz_exact * scale), dtype=float)


def model_sun_scores(model_sun: DirectSun, exact: DirectSun) -> dict[str, Any]:
    """One model's scores against the exact direct sun (module docstring).

    Parameters
    ----------
    model_sun, exact : DirectSun
        The model's and the exact direct sun, at the same elevations.

    Returns
    -------
    dict
        {"values", "relative_error", "absolute_error", "delta_e2000", "not_covered"}, JSON-ready.
    """
    m, r = sun_channels(model_sun), sun_channels(exact)
    with np.errstate(invalid="ignore", divide="ignore"):
        relative = np.where(r != 0, (m - r) / np.abs(r), np.nan)
    return {"values": _json(m), "relative_error": _json(relative), "absolute_error": _json(m - r),
            "delta_e2000": _json(sun_colour_difference(model_sun, exact)), "not_covered": list(model_sun.not_covered)}


def direct_sun_scores(models: list[Any], groups: list[tuple[str, Any, str]],
                      elevations_deg: tuple[float, ...] = SUN_ELEVATIONS_DEG,
                      altitudes_m: tuple[float, ...] = OBSERVER_ALTITUDES_M) -> dict[str, Any]:
    """Every model (capability SUN) against the exact direct sun (module docstring).

    Parameters
    ----------
    models : list
        The sun models.
    groups : list of (str, Atmosphere, str)
        (label, atmosphere, mode) per group (``sunlight_groups``).
    elevations_deg : tuple of float
        Sun elevations (deg).
    altitudes_m : tuple of float
        Observer altitudes (m).

    Returns
    -------
    dict
        {"sun_elevation_deg", "observer_altitude_m", "refraction", "groups": [{"atmosphere",
        "observer_altitude_m", "mode", "channels", "exact", "hidden", "models": {name: {"values",
        "relative_error", "absolute_error", "delta_e2000", "not_covered"}}}], "summary": {name:
        ``sun_summary``}}.
    """
    entries = []
    for label, atmosphere, mode in groups:
        for altitude in altitudes_m:
            exact = direct_sun(atmosphere, elevations_deg, altitude, mode)
            hidden = np.all(exact.irradiance == 0, axis=-1)
            scores = {model.name: model_sun_scores(model_direct_sun(model, atmosphere, elevations_deg, altitude, mode),
                                                   exact) for model in models}
            entries.append({"atmosphere": label, "observer_altitude_m": altitude, "mode": mode,
                            "channels": list(CHANNELS[mode]), "exact": _json(sun_channels(exact)),
                            "hidden": [bool(h) for h in hidden], "models": scores})
    return {"sun_elevation_deg": list(elevations_deg), "observer_altitude_m": list(altitudes_m),
            "refraction": REFRACTION, "groups": entries,
            "summary": {model.name: sun_summary(entries, model.name, len(elevations_deg)) for model in models}}


def _worst(values: list[float], key=abs) -> float | None:
    """The largest of ``values`` by ``key`` (magnitude by default), None if there are none."""
    return max(values, key=key) if values else None


def sun_summary(groups: list[dict[str, Any]], name: str, n_elevations: int) -> dict[str, Any]:
    """Per elevation, the worst of one model over ``groups`` (``direct_sun_scores`` entries) and channels.

    Parameters
    ----------
    groups : list of dict
        ``direct_sun_scores``'s group entries.
    name : str
        The model.
    n_elevations : int
        Number of sun elevations.

    Returns
    -------
    dict
        ``relative_error`` (signed, largest magnitude), ``delta_e2000`` (largest),
        ``hidden_absolute_error`` (largest magnitude on hidden rows), each a list per elevation;
        ``covered`` and ``rows`` count the (group, elevation) rows it covers and all of them.
    """
    relative, colour, hidden = ([[] for _ in range(n_elevations)] for _ in range(3))
    covered = 0
    for group in groups:
        scores = group["models"][name]
        for k in range(n_elevations):
            if scores["not_covered"][k] is not None:
                continue
            covered += 1
            relative[k] += [v for v in scores["relative_error"][k] if v is not None]
            if scores["delta_e2000"][k] is not None:
                colour[k].append(scores["delta_e2000"][k])
            if group["hidden"][k]:
                hidden[k] += [v for v in scores["absolute_error"][k] if v is not None]
    return {"relative_error": [_worst(v) for v in relative], "delta_e2000": [_worst(v, None) for v in colour],
            "hidden_absolute_error": [_worst(v) for v in hidden], "covered": covered,
            "rows": n_elevations * len(groups)}


def horizontal_irradiance_scores(results: list[Any]) -> list[dict[str, Any]]:
    """Horizontal irradiance of each sky Case (latlong or fisheye) and of its models (module docstring).

    Parameters
    ----------
    results : list of CaseResult
        The suite's results; other Cases are skipped.

    Returns
    -------
    list of dict
        Per sky Case {"id", "sun_elevation_deg", "global", "direct", "diffuse", "stderr" (of diffuse and
        global), "models": {name: {"diffuse", "relative_error"} or {"not_covered"}}}, each a (3,) list in
        the mode's irradiance units (per unit top-of-atmosphere irradiance in rgb mode, W m⁻²
        CIE-weighted in spectral mode).
    """
    entries = []
    for result in results:
        case = result.case
        if getattr(case, "scene", None) is not None or case.camera.get("projection") not in HEMISPHERE_PROJECTIONS:
            continue
        reference = horizontal_irradiance(case, result.reference)
        weights = horizontal_weights(case.camera)
        models = {}
        for name, model in result.models.items():
            if model.not_covered is not None or model.image is None:
                models[name] = {"not_covered": model.not_covered or "no image"}
                continue
            diffuse = diffuse_horizontal(weights, model.image)
            with np.errstate(invalid="ignore", divide="ignore"):
                relative = (diffuse - reference.diffuse_horizontal) / reference.diffuse_horizontal
            models[name] = {"diffuse": _json(diffuse), "relative_error": _json(relative)}
        entries.append({"id": result.case_id, "sun_elevation_deg": math.degrees(case.sun_elevation),
                        "global": _json(reference.global_horizontal), "direct": _json(reference.direct_horizontal),
                        "diffuse": _json(reference.diffuse_horizontal), "stderr": _json(reference.stderr),
                        "models": models})
    return entries


def sunlight_scores(cases: list[Any], models: list[Any]) -> Callable[[list[Any]], dict[str, Any]]:
    """The "sunlight" entry of ``scores.json`` in two steps.

    ``direct_sun_scores`` of ``models`` over the atmospheres and modes of ``cases`` now (they need no
    reference: a sun model that fails, fails before any render), the rest once the suite has results.

    Parameters
    ----------
    cases : list of Case
        The suite's Cases.
    models : list
        The sun models.

    Returns
    -------
    callable
        Given the suite's results, returns {"direct_sun": those scores, "horizontal_irradiance":
        ``horizontal_irradiance_scores(results)``}.
    """
    direct = direct_sun_scores(models, sunlight_groups(cases))
    return lambda results: {"direct_sun": direct, "horizontal_irradiance": horizontal_irradiance_scores(results)}
