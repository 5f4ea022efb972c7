"""The model contract: the rules of ``base`` (its protocols) checked on a few small Cases.

``check_contract(model)`` → one ``Check`` per rule and method; ``contract_failures(model)`` the
lines of those that failed (a pytest helper: ``assert not contract_failures(MODEL)``);
``skyref check-model SPEC`` prints them all. The Cases, each with :data:`DIRECTIONS` (five views
above the horizon, the third NaN) and, for aerial perspective, :data:`DISTANCES` (the fifth
NaN), sun 30° above the horizon, observer at 2 m:

- **base**: the first of :data:`EARTHS` whose rgb Case the model covers with every capability,
  in rgb and in spectral mode. Rules: shapes (N, 3) (the sun's (nλ,)), finite, non-negative
  radiance (``base.checked_output``); a NaN direction (or distance) gives NaN in its row and only
  there; the spectral and rgb results agree in luminance (below).
- **no air** (:func:`airless`, no constituents): a black sky, aerial transmittance 1 and no
  inscatter, the sun's transmittance 1, within :data:`AIRLESS_TOLERANCE`; or ``NotCovered``
  (a fit for Earth may not describe an airless planet).
- **Mars** (the ``mars`` preset): ``NotCovered``, or a real answer: finite, not all zero (a
  model that does not describe a planet must say so rather than return a black sky).

Spectral and rgb consistency: the rgb mode is the radiance per unit solar irradiance at 680,
550 and 440 nm, the spectral mode the Rec.709 of the radiance under the ASTM G173 sun. The rgb
result times the sun's Rec.709 (``mode_radiance`` of a unit spectrum) estimates the spectral one;
their CIE Y (luminance / 683) must agree within :data:`LUMINANCE_TOLERANCE` (relative) for every
sky radiance, aerial inscatter, aerial transmittance (Y of the sun through the segment over the
sun's) and the sun's transmittance. Three samples do not give a spectrum's integral exactly: the
built-in models differ by up to 7 % (the sky near the horizon, Hosek–Wilkie's own sun) on these
Cases, so the tolerance is 15 %: twice that, and far below the factor of 683, π or E_TOA that a
model reporting the wrong units is off by.

A model that fits itself to a reference (``needs_reference``) must raise ``NotCovered`` unfitted
and is checked fitted, on each Case, to a made-up reference: the Hoffman–Preetham 2002 sky of
that Case (physical, consistent between modes, black without air). Without air its fitted
extinction is not checked (a black reference cannot tell the fog's density).
"""

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from skyref.atmosphere.atmosphere import Atmosphere
from skyref.atmosphere.models.base import (AERIAL, METHODS, SKY, SUN, NotCovered, checked_output, mode_radiance,
                                           model_call, model_name, rec709_to_xyz_matrix)
from skyref.atmosphere.presets import load_atmosphere
from skyref.errors import InputError, ModelError
from skyref.scenes.case import Case

#: The Earth atmospheres of the base Case, in order of preference.
EARTHS = ("earth-bruneton", "earth-preetham")
#: The atmosphere a model may not cover.
OTHER_PLANET = "mars"
#: The sun's elevation in every Case of the contract (rad): 30°, well above the horizon.
SUN_ELEVATION = math.radians(30.0)
#: How errors name the contract's Cases.
CASE_ID = "contract"


def _view(elevation_deg: float, azimuth_deg: float) -> list[float]:
    """Unit view vector (observer frame) at an elevation and azimuth in degrees."""
    e, a = math.radians(elevation_deg), math.radians(azimuth_deg)
    return [math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)]


#: (5, 3) unit view directions, all above the horizon; row 2 is NaN.
DIRECTIONS = np.array([_view(89.0, 0.0), _view(40.0, 20.0), [math.nan] * 3, _view(8.0, 180.0), _view(20.0, 90.0)])
#: (5,) aerial distances (m); row 4 is NaN.
DISTANCES = np.array([1e3, 2e4, 5e3, 5e3, math.nan])
#: The rows each method must give NaN in (and only there).
NAN_ROWS = {SKY: [2], AERIAL: [2, 4]}
#: What each capability's output must be on the base Case and without air.
VALID = {SKY: "shape (5, 3), finite, non-negative", AERIAL: "shapes (5, 3), finite, non-negative",
         SUN: "shape (nλ,), finite, >= 0"}
#: What each capability's output must be without air.
AIRLESS = {SKY: "black sky", AERIAL: "transmittance 1, no inscatter", SUN: "transmittance 1"}

AIRLESS_TOLERANCE = 1e-9
"""No air: |sky radiance| and |inscatter| ≤ this (mode units), |transmittance − 1| ≤ this."""
LUMINANCE_TOLERANCE = 0.15
"""Spectral vs rgb: |Y_spectral / Y_rgb − 1| ≤ this (module docstring)."""


@dataclass(frozen=True)
class Check:
    """One rule checked on one method: ``name`` (what), ``passed``, ``detail`` (why, or what was seen)."""

    name: str
    passed: bool
    detail: str

    def line(self) -> str:
        """The check's line: PASS or FAIL, its name and detail."""
        return f"{'PASS' if self.passed else 'FAIL'} {self.name}: {self.detail}"


def airless(like: Atmosphere) -> Atmosphere:
    """The planet of ``like`` (radii, albedo 0) with no constituents: no air.

    Parameters
    ----------
    like : Atmosphere
        The atmosphere whose planet is kept.

    Returns
    -------
    Atmosphere
        "no air", with no constituents.
    """
    return Atmosphere("no air", like.ground_radius, like.top_radius, 0.0, ())


def _case(atmosphere: Atmosphere, mode: str = "rgb") -> Case:
    """The contract's Case of ``atmosphere`` in ``mode``: sun at SUN_ELEVATION, observer at 2 m."""
    return Case(atmosphere, SUN_ELEVATION, mode=mode)


# --- calling the model ------------------------------------------------------------------------

def _fitted(model: Any, case: Case) -> Any:
    """``model`` itself, or fitted to the made-up reference of ``case`` (module docstring)."""
    if not getattr(model, "needs_reference", False):
        return model
    from skyref.atmosphere.models.hoffman_preetham import MODEL as MADE_UP_REFERENCE

    valid = DIRECTIONS[np.all(np.isfinite(DIRECTIONS), axis=-1)]
    return model.fitted_to(MADE_UP_REFERENCE.sky_radiance(case, valid), case, valid)


def _call(model: Any, case: Case, capability: str, fit: bool = True) -> Any:
    """What ``capability``'s method of ``model`` returns on ``case`` (``fit``: fitted first, if it needs one)."""
    target = _fitted(model, case) if fit else model
    if capability == SKY:
        return target.sky_radiance(case, DIRECTIONS)
    if capability == AERIAL:
        return target.aerial_perspective(case, DIRECTIONS, DISTANCES)
    return target.sun_transmittance(case)


def _per_direction(model: Any, method: str, values: Any, capability: str, negative: str | None) -> np.ndarray:
    """``values`` (N, 3) as float64, its rows other than NAN_ROWS checked by ``base.checked_output``."""
    try:
        array = np.array(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise ModelError(model_name(model), CASE_ID, f"{method} returned a {type(values).__name__}, not an "
                                                     "array of numbers") from None
    if array.shape != DIRECTIONS.shape:
        raise ModelError(model_name(model), CASE_ID, f"{method} returned shape {array.shape}, expected "
                                                     f"{DIRECTIONS.shape}")
    rows = np.ones(len(DIRECTIONS), bool)
    rows[NAN_ROWS[capability]] = False
    checked_output(model, CASE_ID, method, array[rows], (int(rows.sum()), 3), negative)
    return array


def _checked(model: Any, case: Case, capability: str, values: Any) -> dict[str, np.ndarray]:
    """The named outputs of ``values``.

    {"radiance"}, {"transmittance", "inscatter"} or {"sun"}, checked (``base.checked_output``;
    ModelError if they break its rules).
    """
    method, mode = METHODS[capability], case.mode
    if capability == SUN:
        return {"sun": checked_output(model, CASE_ID, method, values, (len(case.wavelengths),))}
    if capability == SKY:
        return {"radiance": _per_direction(model, method, values, SKY, mode)}
    if not (isinstance(values, tuple | list) and len(values) == 2):
        raise ModelError(model_name(model), CASE_ID, f"{method} returned a {type(values).__name__}, not "
                                                     "(transmittance, inscatter)")
    return {"transmittance": _per_direction(model, f"{method} transmittance", values[0], AERIAL,
                                            "rgb" if mode == "rgb" else None),
            "inscatter": _per_direction(model, f"{method} inscatter", values[1], AERIAL, mode)}


@dataclass(frozen=True)
class _Outcome:
    """One method on one Case: its checked outputs, or the NotCovered reason, or the error."""

    values: dict[str, np.ndarray] | None = None
    not_covered: str | None = None
    error: str | None = None


def _outcome(model: Any, case: Case, capability: str, fit: bool = True) -> _Outcome:
    """The ``_Outcome`` of ``capability``'s method of ``model`` on ``case``."""
    try:
        with model_call(model, CASE_ID, METHODS[capability]):
            values = _call(model, case, capability, fit)
        return _Outcome(values=_checked(model, case, capability, values))
    except NotCovered as error:
        return _Outcome(not_covered=error.reason)
    except (ModelError, InputError) as error:
        return _Outcome(error=str(error))


# --- the rules --------------------------------------------------------------------------------

def _nan_rows(capability: str, values: dict[str, np.ndarray]) -> str | None:
    """Why the NaN rows are wrong (None if only the NaN inputs' rows are NaN, in every channel)."""
    expected = np.zeros(len(DIRECTIONS), bool)
    expected[NAN_ROWS[capability]] = True
    for part, array in values.items():
        nan = np.isnan(array)
        if not np.all(nan[expected]):
            return f"{part} is not NaN in row(s) {np.flatnonzero(~np.all(nan, axis=-1) & expected).tolist()} " \
                   "of a NaN direction or distance"
    return None


def _airless(values: dict[str, np.ndarray], fitted: bool) -> str | None:
    """Why an airless result is wrong (None if black, transmittance 1)."""
    for part, array in values.items():
        if part == "transmittance" and fitted:
            continue
        target = 1.0 if part in ("transmittance", "sun") else 0.0
        finite = array[np.isfinite(array)]
        off = float(np.max(np.abs(finite - target), initial=0.0))
        if off > AIRLESS_TOLERANCE:
            worst = finite.ravel()[np.argmax(np.abs(finite - target))]
            return f"{part} should be {target:g} without air, is {worst:.6g}"
    return None


def _missing_answer(values: dict[str, np.ndarray]) -> str | None:
    """Why a result looks like a missing answer rather than one (None if it does not)."""
    for part in ("radiance", "inscatter", "sun"):
        array = values.get(part)
        if array is not None and not np.any(array[np.isfinite(array)] != 0.0):
            return f"{part} is all zero: raise NotCovered if the model does not describe this Case"
    return None


def _luminance_ratios(rgb: dict[str, np.ndarray], spectral: dict[str, np.ndarray],
                      atmosphere: Atmosphere) -> dict[str, np.ndarray]:
    """Y_spectral / Y_rgb of each output (module docstring), where both are finite and Y_rgb > 0."""
    spectral_case = _case(atmosphere, "spectral")
    sun = mode_radiance(spectral_case, np.ones(len(spectral_case.wavelengths)))   # the sun's Rec.709
    y = rec709_to_xyz_matrix()[1]
    ratios = {}
    for part, values in rgb.items():
        if part == "sun":
            pair = mode_radiance(spectral_case, spectral[part]) @ y, (values * sun) @ y
        elif part == "transmittance":
            pair = (spectral[part] * sun) @ y, (values * sun) @ y
        else:
            pair = spectral[part] @ y, (values * sun) @ y
        numerator, denominator = np.atleast_1d(pair[0]), np.atleast_1d(pair[1])
        ok = np.isfinite(numerator) & np.isfinite(denominator) & (denominator > 0)
        ratios[part] = numerator[ok] / denominator[ok]
    return ratios


def _consistency(rgb: dict[str, np.ndarray], spectral: dict[str, np.ndarray],
                 atmosphere: Atmosphere) -> tuple[bool, str]:
    """Whether every spectral/rgb luminance ratio is within LUMINANCE_TOLERANCE of 1, with the worst one.

    Returns (agree, detail).
    """
    ratios = _luminance_ratios(rgb, spectral, atmosphere)
    worst = max(((part, float(r)) for part, ratio in ratios.items() for r in ratio), key=lambda pr: abs(pr[1] - 1.0),
                default=("nothing", 1.0))
    agree = abs(worst[1] - 1.0) <= LUMINANCE_TOLERANCE
    return agree, (f"spectral Y / rgb Y of the {worst[0]} {worst[1]:.3f}, " +
                   ("within" if agree else "outside") + f" 1 ± {LUMINANCE_TOLERANCE:g}")


def _verdict(name: str, outcome: _Outcome, rule, passed_detail: str, covered_passes: bool = False) -> Check:
    """The Check of ``rule(values)`` (a failure reason or None) on ``outcome``."""
    if outcome.error is not None:
        return Check(name, False, outcome.error)
    if outcome.not_covered is not None:
        return Check(name, covered_passes, f"not covered ({outcome.not_covered})")
    failure = rule(outcome.values)
    return Check(name, failure is None, failure or passed_detail)


def _base_atmosphere(model: Any, capabilities: list[str]) -> tuple[Atmosphere | None, dict[str, _Outcome], str]:
    """The first of EARTHS the model covers with every capability in rgb mode.

    Returns it (None if none), its rgb outcomes and the reasons it did not cover the others.
    """
    reasons = []
    outcomes = {}
    for name in EARTHS:
        atmosphere = load_atmosphere(name)
        outcomes = {c: _outcome(model, _case(atmosphere), c) for c in capabilities}
        uncovered = [o.not_covered for o in outcomes.values() if o.not_covered is not None]
        if not uncovered:
            return atmosphere, outcomes, "; ".join(reasons)
        reasons.append(f"{name}: {uncovered[0]}")
    return None, outcomes, "; ".join(reasons)


def check_contract(model: Any) -> list[Check]:
    """The contract's checks of ``model`` (module docstring), in a fixed order.

    Per capability the base Case's rules in rgb and spectral mode, then no air, then Mars.

    Parameters
    ----------
    model : object
        A model (``atmosphere.models.base``'s protocols) with its ``capabilities``.

    Returns
    -------
    list of Check
        Every check, passed or not; a model's errors are failed checks, not exceptions.
    """
    capabilities = [c for c in (SKY, AERIAL, SUN) if c in model.capabilities]
    fitted = bool(getattr(model, "needs_reference", False))
    checks = [_unfitted(model, capabilities[0])] if fitted else []
    atmosphere, rgb, reasons = _base_atmosphere(model, capabilities)
    if atmosphere is None:
        return checks + [Check("base Case", False, f"covers none of {', '.join(EARTHS)} at sun 30 deg ({reasons})")]
    spectral_case = _case(atmosphere, "spectral")
    for capability in capabilities:
        method = METHODS[capability]
        spectral = _outcome(model, spectral_case, capability)
        for mode, outcome in (("rgb", rgb[capability]), ("spectral", spectral)):
            checks.append(_verdict(f"{method} {mode} {atmosphere.name}", outcome, lambda v: None,
                                   VALID[capability]))
            if capability in NAN_ROWS:
                checks.append(_verdict(f"{method} {mode} NaN", outcome, lambda v: _nan_rows(capability, v),
                                       "NaN in, NaN out, in that row only"))
        if rgb[capability].values is not None and spectral.values is not None:
            checks.append(Check(f"{method} spectral vs rgb",
                                *_consistency(rgb[capability].values, spectral.values, atmosphere)))
        elif spectral.not_covered is not None:
            checks.append(Check(f"{method} spectral vs rgb", False, f"covered in rgb mode, not in spectral mode "
                                                                    f"({spectral.not_covered})"))
    no_air = _case(airless(atmosphere))
    for capability in capabilities:
        checks.append(_verdict(f"{METHODS[capability]} no air", _outcome(model, no_air, capability),
                               lambda v: _airless(v, fitted), AIRLESS[capability],
                               covered_passes=True))
    other = _case(load_atmosphere(OTHER_PLANET))
    for capability in capabilities:
        checks.append(_verdict(f"{METHODS[capability]} {OTHER_PLANET}", _outcome(model, other, capability),
                               _missing_answer, "an answer (finite, not all zero)", covered_passes=True))
    return checks


def _unfitted(model: Any, capability: str) -> Check:
    """A model that needs a reference must raise NotCovered before it is fitted."""
    outcome = _outcome(model, _case(load_atmosphere(EARTHS[0])), capability, fit=False)
    detail = outcome.error or ("raises NotCovered" if outcome.not_covered is not None else
                               "needs_reference, yet answers before it is fitted")
    return Check(f"{METHODS[capability]} unfitted", outcome.not_covered is not None, detail)


def contract_failures(model: Any) -> list[str]:
    """The lines of the failed checks of ``check_contract(model)``, each naming the model.

    Use ``assert not contract_failures(MY_MODEL)`` in a test.

    Parameters
    ----------
    model : object
        A model.

    Returns
    -------
    list of str
        Empty if the model keeps the contract.
    """
    return [f"{model_name(model)}: {check.line()}" for check in check_contract(model) if not check.passed]


__all__ = ["AIRLESS_TOLERANCE", "Check", "DIRECTIONS", "DISTANCES", "LUMINANCE_TOLERANCE", "airless",
           "check_contract", "contract_failures"]
