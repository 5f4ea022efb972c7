"""Hardware fog: the straw man of Hoffman & Preetham 2002, as fixed-function graphics hardware computes it.

    L = L0·(1 − f) + C_fog·f,   f = 1 − F,

with F the fog's transmittance at eye distance d (OpenGL 1.x ``glFog``, OpenGL 1.0
specification §3.9 "Fog", where the fragment weight is F; Direct3D's fixed-function
fog is the same; Hoffman & Preetham 2002 use it as the straw man):

- ``linear``: F = clip((end − d)/(end − start), 0, 1);
- ``exp``:    F = exp(−k·d);
- ``exp2``:   F = exp(−(k·d)²);

one grey extinction for all channels and one view-independent fog colour C_fog (an
RGB triple in the mode's units: sr⁻¹ per unit solar irradiance in rgb mode, Rec.709
W m⁻² sr⁻¹ in spectral mode).

Model interface (``base``):

- ``aerial_perspective(case, directions, distance)`` → (F broadcast to 3 channels,
  C_fog·(1 − F)).
- ``sky_radiance(case, directions)`` = C_fog·(1 − F(d_sky)): a fog has no sky of its
  own, so the sky is fog in front of a black background at d_sky, the distance to the
  top of the atmosphere along the view (``common.sky_distance``), or
  ``sky_distance_cap`` (m) if smaller. Below the horizon d_sky is the distance to the
  ground, which is black (a fog model knows no albedo): the same as
  ``aerial_perspective`` of a surface of radiance 0 there. NaN directions give NaN.

Defaults derived from the Case (a ``Fog`` field left as None), so ``LINEAR``, ``EXP``
and ``EXP2`` evaluate on any Case:

- k̄ = the atmosphere's extinction βex at the observer's altitude, averaged over the
  rgb wavelengths 680, 550, 440 nm (in both modes, so the density does not depend on
  the mode): the fog a user would set up to match the air around the camera.
- All three defaults have the same visibility budget ∫₀^∞ F dd = 1/k̄ (the mean free
  path): ``exp`` k = k̄; ``exp2`` k = k̄·√π/2; ``linear`` start = 0, end = 2/k̄
  (F = 1 everywhere if k̄ = 0).
- C_fog = ``mode_radiance`` of ω(λ)·T_sun(λ)/(4π), ω = βsc/βex the single-scattering
  albedo at the observer and T_sun the real transmittance of sunlight to the observer:
  the radiance of an infinitely deep homogeneous medium lit by that sun (single
  scattering), averaged over all view directions, i.e. Hoffman–Preetham's asymptote
  (βR(θ)+βM(θ))/βex·E_sun averaged over the sphere. It is black with the sun in the
  Earth's shadow.

``BEST_FIT`` (a ``FogFit``) has no parameters of its own: it chooses k and C_fog by
least squares against a given reference image, so its score is a BEST CASE for hardware
fog (it has seen the answer). A suite runner calls
``BEST_FIT.fitted_to(reference, case, directions)`` (``reference`` a radiance array or a
``scenes.reference.Reference``, whose ``depth.Z`` and ``surface.*`` channels are used for
aerial references) and scores the ``Fog`` it returns. Its own ``sky_radiance`` and
``aerial_perspective`` raise ``NeedsReference`` (a ``NotCovered``), and
``needs_reference`` is True, so a runner can tell.
"""

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from skyref.atmosphere.models.base import AERIAL, SKY, NotCovered, mode_radiance, unit_directions, valid_directions
from skyref.atmosphere.models.common import (checked_distances, observer_coefficients, sky_distance,
                                             sun_irradiance_at_observer)
from skyref.atmosphere.spectrum import RGB_WAVELENGTHS
from skyref.errors import InputError, finite, non_negative, positive

KINDS = ("linear", "exp", "exp2")

#: Optical depths k·d the fit's log grid spans, from the farthest pixel's to the nearest's: 1e-3 (no fog
#: anywhere) to 1e3 (every pixel fogged out) brackets every k an image can tell apart.
_FIT_DEPTH_RANGE = (1e-3, 1e3)
#: Points of the fit's log grid over that range: 40 per decade, fine enough that Gauss–Newton starts in
#: the basin of the global minimum.
_FIT_GRID_POINTS = 241
#: Step in log k of the central-difference Jacobian: small against the basin, large against round-off.
_JACOBIAN_STEP = 1e-6
#: Gauss–Newton stops once an iteration moves log k by less than this (round-off of a log).
_CONVERGED_STEP = 1e-14
#: Step halvings per Gauss–Newton iteration before it gives up (2⁻⁴⁰ of the step: no descent left).
_HALVINGS = 40

_DESCRIPTIONS = {
    "linear": "linear, F = clip((end-d)/(end-start), 0, 1)",
    "exp": "exponential, F = exp(-k d)",
    "exp2": "exponential squared, F = exp(-(k d)^2)",
}


def fog_transmittance(kind: str, distance: np.ndarray, density: float | None = None,
                      start: float | None = None, end: float | None = None) -> np.ndarray:
    """The fog's transmittance F(d) (dimensionless) at ``distance`` (m, ≥ 0 or inf).

    ``exp``/``exp2`` use ``density`` k (m⁻¹; k = 0 gives F = 1, also at d = inf); ``linear``
    uses ``start``/``end`` (m; end = inf gives F = 1).

    Parameters
    ----------
    kind : str
        "linear", "exp" or "exp2".
    distance : numpy.ndarray
        Eye distance d (m), ≥ 0 or inf.
    density : float or None
        k (m⁻¹), for ``exp`` and ``exp2``.
    start, end : float or None
        The linear fog's range (m).

    Returns
    -------
    numpy.ndarray
        F, dimensionless in [0, 1], ``distance``'s shape; NaN stays NaN.
    """
    d = np.asarray(distance, dtype=float)
    if kind == "linear":
        if math.isinf(end):
            return np.where(np.isnan(d), np.nan, 1.0)
        with np.errstate(invalid="ignore"):
            return np.clip((end - d) / (end - start), 0.0, 1.0)
    if density == 0:
        return np.where(np.isnan(d), np.nan, 1.0)
    if kind == "exp":
        return np.exp(-density * d)
    return np.exp(-(density * d) ** 2)


def default_density(case: Any) -> float:
    """k̄ (m⁻¹): the extinction at the observer's altitude averaged over 680, 550, 440 nm.

    Parameters
    ----------
    case : CaseLike
        The Case.

    Returns
    -------
    float
        k̄ (m⁻¹), ≥ 0.
    """
    return float(np.mean(case.atmosphere.extinction_coefficient(case.observer_altitude,
                                                                np.array(RGB_WAVELENGTHS))))


def default_colour(case: Any) -> np.ndarray:
    """C_fog (3,) in the mode's units: mode_radiance of ω·T_sun/(4π) (module docstring).

    Parameters
    ----------
    case : CaseLike
        The Case.

    Returns
    -------
    numpy.ndarray
        C_fog in the mode's units, shape (3,).
    """
    coefficients = observer_coefficients(case.atmosphere, case.observer_altitude, case.wavelengths)
    beta_ex = coefficients.extinction
    albedo = np.where(beta_ex > 0, coefficients.scattering / np.where(beta_ex > 0, beta_ex, 1.0), 0.0)
    return np.asarray(mode_radiance(case, albedo * sun_irradiance_at_observer(case) / (4 * np.pi)), dtype=float)


def _colour(value: Any) -> tuple[float, float, float]:
    try:
        values = tuple(np.asarray(value, dtype=float).ravel())
    except (TypeError, ValueError):
        raise InputError("colour", value, "must be 3 numbers") from None
    if len(values) != 3:
        raise InputError("colour", value, "must be 3 numbers (R, G, B in the mode's units)")
    return tuple(finite("colour", v) for v in values)


def _model_name(kind: str, best_fit: bool) -> str:
    if not best_fit:
        return f"fog-{kind}"
    return "fog-best-fit" if kind == "exp" else f"fog-{kind}-best-fit"


def _best_case_note() -> str:
    return ("Its parameters were fitted by least squares to the reference it is scored against, so its "
            "score is a BEST CASE for hardware fog: it has seen the answer.")


@dataclass(frozen=True)
class Fog:
    """Hardware fog of ``kind`` "linear", "exp" or "exp2" (module docstring).

    ``density`` k (m⁻¹, ≥ 0) for exp/exp2; ``start``, ``end`` (m, 0 ≤ start < end, end may be
    inf) for linear; ``colour`` C_fog (R, G, B) in the mode's units. A field left None is
    derived from the Case when evaluated (``resolved``). ``sky_distance_cap`` (m) limits the
    sky distance. ``best_fit`` marks a Fog returned by ``FogFit.fit`` (its name and
    description say so).
    """

    kind: str = "exp"
    density: float | None = None
    start: float | None = None
    end: float | None = None
    colour: tuple[float, float, float] | None = None
    sky_distance_cap: float | None = None
    best_fit: bool = False

    capabilities = frozenset({SKY, AERIAL})

    def __post_init__(self):
        """Check the parameters (``InputError`` naming the first bad one) and normalise them."""
        if self.kind not in KINDS:
            raise InputError("fog.kind", self.kind, f"must be one of {', '.join(KINDS)}")
        if self.kind == "linear":
            if self.density is not None:
                raise InputError("fog.density", self.density, "linear fog takes start and end, not a density")
            start = None if self.start is None else non_negative("fog.start", self.start)
            end = self.end
            if end is not None:
                try:
                    end = float(end)
                except (TypeError, ValueError):
                    raise InputError("fog.end", self.end, "must be a number") from None
                if math.isnan(end):
                    raise InputError("fog.end", self.end, "must be a number")
                if end <= (0.0 if start is None else start):
                    raise InputError("fog.end", self.end, f"must exceed start ({start or 0.0})")
            object.__setattr__(self, "start", start)
            object.__setattr__(self, "end", end)
        else:
            if self.start is not None or self.end is not None:
                raise InputError("fog.start", self.start, f"{self.kind} fog takes a density, not start/end")
            if self.density is not None:
                object.__setattr__(self, "density", non_negative("fog.density", self.density))
        if self.colour is not None:
            object.__setattr__(self, "colour", _colour(self.colour))
        if self.sky_distance_cap is not None:
            object.__setattr__(self, "sky_distance_cap", positive("sky_distance_cap", self.sky_distance_cap))

    @property
    def name(self) -> str:
        """The model's name: ``fog-<kind>``, or ``fog-best-fit`` for a fitted fog."""
        return _model_name(self.kind, self.best_fit)

    @property
    def description(self) -> str:
        """One paragraph: the fog's formula, its source and where its parameters come from."""
        text = (f"Hardware fog, {_DESCRIPTIONS[self.kind]} (OpenGL 1.x glFog / Direct3D fixed-function fog, "
                "the straw man of Hoffman & Preetham 2002): L = L0 F + C_fog (1-F), one grey extinction and "
                "one view-independent colour; the sky is fog in front of black at the distance to the top of "
                "the atmosphere. ")
        if self.best_fit:
            return text + _best_case_note()
        return text + ("Parameters not given are derived from the Case: k = the air's extinction at the "
                       "observer averaged over 680/550/440 nm (exp2 and linear scaled to the same mean free "
                       "path), colour = the single-scattering albedo times the sun at the observer over 4 pi.")

    def resolved(self, case: Any) -> "Fog":
        """The fog with every None parameter of this one filled in from ``case`` (module docstring).

        Parameters
        ----------
        case : CaseLike
            The Case.

        Returns
        -------
        Fog
            A fog with no None parameter.
        """
        fields = {}
        if self.colour is None:
            fields["colour"] = tuple(default_colour(case))
        if self.kind == "linear":
            if self.start is None or self.end is None:
                k = default_density(case)
                start = 0.0 if self.start is None else self.start
                end = self.end if self.end is not None else (start + 2.0 / k if k > 0 else math.inf)
                fields["start"], fields["end"] = start, end
        elif self.density is None:
            k = default_density(case)
            fields["density"] = k if self.kind == "exp" else k * math.sqrt(math.pi) / 2
        if not fields:
            return self
        return Fog(**{**self.__dict__, **fields})

    def transmittance(self, case: Any, distance: Any) -> np.ndarray:
        """F(d) (...) for ``distance`` (...) m (≥ 0 or inf; NaN stays NaN).

        Parameters
        ----------
        case : CaseLike
            The Case.
        distance : array_like
            Eye distance (m), ≥ 0 or inf, shape (...).

        Returns
        -------
        numpy.ndarray
            F, dimensionless, shape (...).
        """
        fog = self.resolved(case)
        d = checked_distances(distance, np.shape(distance))
        return fog_transmittance(fog.kind, d, fog.density, fog.start, fog.end)

    def aerial_perspective(self, case: Any, directions: Any, distance: Any) -> tuple[np.ndarray, np.ndarray]:
        """(F (..., 3), C_fog·(1 − F) (..., 3)) for a surface at ``distance`` (m) along ``directions``.

        Parameters
        ----------
        case : CaseLike
            The Case.
        directions : array_like
            Unit view vectors in the observer frame, shape (..., 3).
        distance : array_like
            Distance to the surface (m), ≥ 0 or inf, broadcast to (...).

        Returns
        -------
        transmittance : numpy.ndarray
            F broadcast to 3 channels, shape (..., 3).
        inscatter : numpy.ndarray
            C_fog·(1 − F) in the mode's units, shape (..., 3).
        """
        fog = self.resolved(case)
        v = unit_directions(directions)
        d = checked_distances(distance, v.shape[:-1])
        d = np.where(valid_directions(v), d, np.nan)
        f = fog_transmittance(fog.kind, d, fog.density, fog.start, fog.end)[..., None]
        return np.broadcast_to(f, f.shape[:-1] + (3,)).copy(), np.asarray(fog.colour) * (1.0 - f)

    def sky_radiance(self, case: Any, directions: Any) -> np.ndarray:
        """C_fog·(1 − F(d_sky)) (..., 3); d_sky to the top of the atmosphere or the (black) ground.

        Parameters
        ----------
        case : CaseLike
            The Case.
        directions : array_like
            Unit view vectors in the observer frame, shape (..., 3).

        Returns
        -------
        numpy.ndarray
            Radiance in the mode's units, shape (..., 3).
        """
        v = unit_directions(directions)
        return self.aerial_perspective(case, v, sky_distance(case, v, self.sky_distance_cap))[1]


LINEAR = Fog("linear")
EXP = Fog("exp")
EXP2 = Fog("exp2")


class NeedsReference(NotCovered):
    """A fitted model was evaluated before it was fitted to a reference."""


def _reference_parts(reference: Any, distance: Any, surface: Any):
    """Radiance, distance and surface from an array or a ``scenes.reference.Reference``."""
    if not hasattr(reference, "radiance"):
        return reference, distance, surface
    channels = getattr(reference, "channels", {}) or {}
    if distance is None and "depth.Z" in channels:
        distance = channels["depth.Z"]
    names = ("surface.R", "surface.G", "surface.B")
    if surface is None and all(n in channels for n in names):
        surface = np.stack([np.asarray(channels[n], dtype=float) for n in names], axis=-1)
    return reference.radiance, distance, surface


def _gauss_newton(residual, x: float, low: float, high: float, iterations: int = 60) -> float:
    """The x in [low, high] that minimises |residual(x)|², by 1-D Gauss–Newton from ``x``.

    A central-difference Jacobian and step halving (numpy sums only: cheap for a whole image).
    """
    r = residual(x)
    cost = float(np.sum(r * r))
    for _ in range(iterations):
        h = _JACOBIAN_STEP
        jacobian = (residual(min(x + h, high)) - residual(max(x - h, low))) / (min(x + h, high) - max(x - h, low))
        curvature = float(np.sum(jacobian * jacobian))
        if curvature == 0 or cost == 0:
            break
        step = -float(np.sum(jacobian * r)) / curvature
        for _ in range(_HALVINGS):
            trial = min(max(x + step, low), high)
            r_trial = residual(trial)
            cost_trial = float(np.sum(r_trial * r_trial))
            if cost_trial <= cost:
                break
            step *= 0.5
        else:
            break
        moved = abs(trial - x)
        x, r, cost = trial, r_trial, cost_trial
        if moved < _CONVERGED_STEP:
            break
    return x


@dataclass(frozen=True)
class FogFit:
    """Hardware fog of ``kind`` whose extinction and colour are fitted to a reference (module docstring).

    For linear fog start is 0 and end = 1/k is fitted.

    ``fit`` minimises Σ |R − (s·F(d) + C·(1 − F(d)))|² over the finite pixels, where R is the
    reference radiance, s the surface radiance (0 for sky pixels) and d the distance (the sky
    distance for sky pixels: ``distance`` None, or inf where the reference has sky). C enters
    linearly, so for each k it is solved in closed form (variable projection); k is chosen on a
    log grid spanning 1e-3/d_max to 1e3/d_min and polished by 1-D Gauss–Newton
    in log k.
    """

    kind: str = "exp"
    sky_distance_cap: float | None = None

    capabilities = frozenset({SKY, AERIAL})
    needs_reference = True

    def __post_init__(self):
        """Check the kind and the cap (``InputError``)."""
        if self.kind not in KINDS:
            raise InputError("fog.kind", self.kind, f"must be one of {', '.join(KINDS)}")
        if self.sky_distance_cap is not None:
            object.__setattr__(self, "sky_distance_cap", positive("sky_distance_cap", self.sky_distance_cap))

    @property
    def name(self) -> str:
        """The model's name, ``fog-best-fit``."""
        return _model_name(self.kind, True)

    @property
    def description(self) -> str:
        """One paragraph: the fog, its fit to the reference and why its score is a best case."""
        return (f"Hardware fog, {_DESCRIPTIONS[self.kind]} (OpenGL 1.x glFog, the straw man of Hoffman & "
                "Preetham 2002), with its extinction and view-independent colour chosen by least squares "
                "against the reference image itself. " + _best_case_note())

    def _fog(self, k: float, colour: np.ndarray) -> Fog:
        if self.kind == "linear":
            end = 1.0 / k if k > 0 else math.inf
            return Fog("linear", start=0.0, end=end, colour=tuple(colour),
                       sky_distance_cap=self.sky_distance_cap, best_fit=True)
        return Fog(self.kind, density=k, colour=tuple(colour), sky_distance_cap=self.sky_distance_cap,
                   best_fit=True)

    def _transmittance(self, k: float, d: np.ndarray) -> np.ndarray:
        if self.kind == "linear":
            return fog_transmittance("linear", d, start=0.0, end=1.0 / k if k > 0 else math.inf)
        return fog_transmittance(self.kind, d, density=k)

    def fit(self, reference_radiance: Any, case: Any, directions: Any, distance: Any = None,
            surface: Any = None) -> Fog:
        """The fog whose extinction k and colour minimise the squared error against a reference.

        Parameters
        ----------
        reference_radiance : array_like
            The reference radiance in the mode's units, shape (..., 3); non-finite pixels are ignored.
        case : CaseLike
            The Case the reference was rendered from.
        directions : array_like
            Unit view vectors of the pixels, shape (..., 3).
        distance : array_like or None
            Distance to the surface of each pixel (m), shape (...), inf for a sky pixel; None for a sky
            reference.
        surface : array_like or None
            The surface radiance of each pixel in the mode's units, shape (..., 3); needed when
            ``distance`` has finite entries.

        Returns
        -------
        Fog
            The fitted fog (``best_fit`` True).

        Raises
        ------
        InputError
            If the shapes disagree, no pixel is finite, every pixel is at distance 0, or an aerial fit has
            no surface radiance.
        """
        radiance = np.asarray(reference_radiance, dtype=float)
        v = unit_directions(directions)
        if radiance.shape != v.shape:
            raise InputError("reference_radiance", radiance.shape, f"must match the directions' shape {v.shape}")
        d_sky = sky_distance(case, v, self.sky_distance_cap)
        if distance is None:
            d, s = d_sky, np.zeros_like(radiance)
        else:
            d = checked_distances(distance, v.shape[:-1])
            sky = np.isinf(d)
            if surface is None:
                if np.any(np.isfinite(d)):
                    raise InputError("surface", None, "an aerial fit needs the surface radiance of its pixels")
                s = np.zeros_like(radiance)
            else:
                s = np.broadcast_to(np.asarray(surface, dtype=float), radiance.shape)
            d = np.where(sky, d_sky, d)
            s = np.where(sky[..., None], 0.0, s)
        ok = np.all(np.isfinite(radiance), axis=-1) & np.isfinite(d) & np.all(np.isfinite(s), axis=-1)
        if not np.any(ok):
            raise InputError("reference_radiance", radiance.shape, "has no finite pixel to fit")
        radiance, d, s = radiance[ok], d[ok], s[ok]

        def colour_and_residual(k: float) -> tuple[np.ndarray, np.ndarray]:
            f = self._transmittance(k, d)
            w = 1.0 - f
            target = radiance - s * f[:, None]
            norm = float(np.sum(w * w))  # sums, not a 1-D BLAS dot, which is slower here (benchmarks/README.md)
            colour = np.sum(w[:, None] * target, axis=0) / norm if norm > 0 else np.zeros(3)
            return colour, (target - w[:, None] * colour).ravel()

        positive_d = d[d > 0]
        if positive_d.size == 0:
            raise InputError("distance", 0.0, "all pixels are at distance 0: the fog cannot be fitted")
        low, high = math.log(_FIT_DEPTH_RANGE[0] / positive_d.max()), math.log(_FIT_DEPTH_RANGE[1] / positive_d.min())
        grid = np.linspace(low, high, _FIT_GRID_POINTS)
        costs = [float(np.sum(colour_and_residual(math.exp(x))[1] ** 2)) for x in grid]
        x = _gauss_newton(lambda x: colour_and_residual(math.exp(x))[1], float(grid[int(np.argmin(costs))]),
                          low, high)
        k = math.exp(x)
        colour, _ = colour_and_residual(k)
        return self._fog(k, colour)

    def fitted_to(self, reference: Any, case: Any, directions: Any, distance: Any = None,
                  surface: Any = None) -> Fog:
        """The fog ``fit`` to a reference image or a reference EXR.

        ``reference`` is a radiance array (..., 3), or an object with ``radiance`` and ``channels`` (a
        ``scenes.reference.Reference``), whose ``depth.Z`` and ``surface.R/G/B`` channels give ``distance``
        and ``surface`` when they are not passed.

        Parameters
        ----------
        reference : array_like or Reference
            The reference radiance (..., 3) in the mode's units, or a ``scenes.reference.Reference``.
        case : CaseLike
            The Case.
        directions : array_like
            Unit view vectors in the observer frame, shape (..., 3).
        distance : array_like or None
            Distance of each pixel's surface (m), inf for sky; from ``depth.Z`` if None.
        surface : array_like or None
            Surface radiance of each pixel (..., 3); from ``surface.R/G/B`` if None.

        Returns
        -------
        Fog
            The fitted fog (``fit``).

        Raises
        ------
        InputError
            As ``fit``.
        """
        radiance, distance, surface = _reference_parts(reference, distance, surface)
        return self.fit(radiance, case, directions, distance=distance, surface=surface)

    def _unfitted(self) -> NeedsReference:
        return NeedsReference(self.name, "fits itself to a reference: score "
                                         "BEST_FIT.fitted_to(reference, case, directions) instead")

    def sky_radiance(self, case: Any, directions: Any) -> np.ndarray:
        """Not defined before a fit: raises ``NeedsReference`` (use ``fitted_to``).

        Parameters
        ----------
        case : CaseLike
            The Case.
        directions : array_like
            Unit view vectors in the observer frame, shape (..., 3).

        Raises
        ------
        NeedsReference
            Always.
        """
        raise self._unfitted()

    def aerial_perspective(self, case: Any, directions: Any, distance: Any) -> tuple[np.ndarray, np.ndarray]:
        """Not defined before a fit: raises ``NeedsReference`` (use ``fitted_to``).

        Parameters
        ----------
        case : CaseLike
            The Case.
        directions : array_like
            Unit view vectors in the observer frame, shape (..., 3).
        distance : array_like
            Distance to the surface (m), ≥ 0 or inf, broadcast to (...).

        Raises
        ------
        NeedsReference
            Always.
        """
        raise self._unfitted()


BEST_FIT = FogFit("exp")

__all__ = ["BEST_FIT", "EXP", "EXP2", "Fog", "FogFit", "KINDS", "LINEAR", "NeedsReference", "default_colour",
           "default_density", "fog_transmittance"]
