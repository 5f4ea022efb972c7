"""What a sky model is: the interface every analytic or real-time model implements.

A model evaluates the same Case a reference was rendered from, on the same pixels,
in the same mode and units (the README, "Radiometry"). What it may read from
the Case is :class:`CaseLike` (``scenes.case.Case`` is one; any object with those
attributes works). What it must have is :class:`Model` (``name``, ``description``,
``capabilities``) and, for each capability, the method of its protocol: :class:`SkyModel`
(``sky_radiance``), :class:`AerialModel` (``aerial_perspective``), :class:`SunModel`
(``sun_transmittance``); numpy, vectorised over pixels. A model that cannot serve a Case
raises ``NotCovered`` with the reason, instead of returning zeros. ``contract.check_contract``
(``skyref check-model``) tests a model against these rules on small Cases.

Checks (``check_model``, ``model_call``, ``checked_output``). An object is a model when it has a
non-empty string ``name``, a string ``description``, ``capabilities`` a set of names from
:data:`CAPABILITIES` (a misspelt one, e.g. ``"Sky"``, is an ``InputError`` naming it and the valid
ones) and the method of each capability (:data:`METHODS`); that is checked before any work. Its
outputs are checked as soon as it returns: one radiance (or transmittance) per direction, shape
(N, 3); finite; radiance non-negative (rgb: every channel; spectral: its CIE X, Y and Z, beyond a
round-off of :data:`NEGATIVE_TOLERANCE` × (|R| + |G| + |B|), since out-of-gamut colours have
negative Rec.709 components); rgb transmittance non-negative; the sun's transmittance (nλ,),
finite and ≥ 0. A model that raises (anything but ``NotCovered``) or breaks these rules is a
``ModelError`` (exit code 3) naming the model, the Case and what was wrong.
"""

from collections.abc import Iterator
from contextlib import contextmanager
from functools import lru_cache
from typing import Any, Protocol, runtime_checkable

import numpy as np

from skyref.atmosphere.atmosphere import Atmosphere
from skyref.atmosphere.spectrum import cie_xyz, rec709_to_xyz, solar_irradiance, xyz_to_rec709
from skyref.errors import InputError, ModelError, interruption, nearest, one_line

SKY = "sky"
AERIAL = "aerial"
SUN = "sun"
CAPABILITIES = (SKY, AERIAL, SUN)

#: The method a model with each capability must have.
METHODS = {SKY: "sky_radiance", AERIAL: "aerial_perspective", SUN: "sun_transmittance"}
#: What a model without each capability lacks, for its not-covered reason (``lacking``).
LACKING = {SKY: "draws no sky", AERIAL: "no aerial perspective", SUN: "no sun transmittance"}

NEGATIVE_TOLERANCE = 1.0e-4
"""Spectral mode: a radiance is negative when its X, Y or Z < −this × (|R| + |G| + |B|)."""


class NotCovered(Exception):
    """A model does not cover a Case (e.g. a sky model with the sun below the horizon)."""

    def __init__(self, model: str, reason: str):
        self.model = model
        self.reason = reason
        super().__init__(f"{model}: {reason}")


@runtime_checkable
class CaseLike(Protocol):
    """What a model reads from a Case (``scenes.case.Case``).

    Nothing about the camera, the scene or the renderer, which only the scoring reads.
    """

    @property
    def atmosphere(self) -> Atmosphere:
        """The planet and its constituents (``atmosphere.atmosphere.Atmosphere``)."""

    @property
    def sun_direction(self) -> np.ndarray:
        """(3,) unit vector toward the sun, observer frame: +Z zenith, azimuth from +X toward +Y."""

    @property
    def sun_elevation(self) -> float:
        """The sun's elevation above the horizon (rad, −π/2..π/2)."""

    @property
    def observer_altitude(self) -> float:
        """The observer's altitude above the ground (m, ≥ 0)."""

    @property
    def mode(self) -> str:
        """The mode, "rgb" or "spectral".

        "rgb": radiance per unit top-of-atmosphere solar irradiance at 680/550/440 nm (sr⁻¹);
        "spectral": linear Rec.709 of the spectral radiance under the ASTM G173 sun (W m⁻² sr⁻¹).
        """

    @property
    def wavelengths(self) -> np.ndarray:
        """(nλ,) the mode's wavelengths (nm): the three rgb channels (R, G, B) or the spectral bands."""


@runtime_checkable
class Model(Protocol):
    """What every model has.

    A non-empty ``name`` (unique among the models scored together), a ``description`` (one paragraph: the
    method, its source, what it ignores) and ``capabilities``, a set of names from :data:`CAPABILITIES`, each
    with its protocol's method. A model that fits itself to a reference also has ``needs_reference = True``
    and ``fitted_to(reference, case, directions)`` → the fitted model (``fog.FogFit``).
    """

    name: str
    description: str
    capabilities: frozenset[str]


@runtime_checkable
class SkyModel(Model, Protocol):
    """The :data:`SKY` capability."""

    def sky_radiance(self, case: CaseLike, directions: np.ndarray) -> np.ndarray:
        """Radiance in the Case's mode units seen along ``directions``.

        A NaN direction (a pixel that is not sky) gives NaN in its row and nothing else changes; a
        direction below the horizon gives what the model sees there (e.g. a black ground) or NaN if it
        defines nothing there.

        Parameters
        ----------
        case : CaseLike
            The Case.
        directions : numpy.ndarray
            Unit view vectors in the observer frame (+Z zenith), shape (..., 3).

        Returns
        -------
        numpy.ndarray
            Radiance in the mode's units (sr⁻¹ per unit solar irradiance in rgb mode, W m⁻² sr⁻¹ in
            spectral mode), shape (..., 3).

        Raises
        ------
        NotCovered
            For a Case the model does not describe (e.g. the sun below the horizon for a model without
            twilight, a planet it was not fitted for), never a black or NaN sky instead.
        """


@runtime_checkable
class AerialModel(Model, Protocol):
    """The :data:`AERIAL` capability."""

    def aerial_perspective(self, case: CaseLike, directions: np.ndarray,
                           distance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Transmittance and in-scattered radiance between the observer and a surface.

        The surface's radiance L0 is seen as L0·transmittance + inscatter. In rgb mode the transmittance
        is the view segment's T at each channel's wavelength; in spectral mode rgb(E_TOA·T)/rgb(E_TOA),
        the Rec.709 of the ASTM G173 top-of-atmosphere sun through the segment over that of the sun
        (``aerial_in_mode``; the references' ``transmittance.*`` channels, docs/CONTRACT.md). A NaN
        direction or distance gives NaN in its row of both. No air: transmittance 1, inscatter 0.

        Parameters
        ----------
        case : CaseLike
            The Case.
        directions : numpy.ndarray
            Unit view vectors in the observer frame (+Z zenith), shape (..., 3).
        distance : array_like
            Distance to the surface (m), ≥ 0 or inf, broadcast to the directions' shape (...).

        Returns
        -------
        transmittance : numpy.ndarray
            Dimensionless, shape (..., 3).
        inscatter : numpy.ndarray
            In-scattered radiance in the mode's units, shape (..., 3).

        Raises
        ------
        NotCovered
            As for ``sky_radiance``.
        """


@runtime_checkable
class SunModel(Model, Protocol):
    """The :data:`SUN` capability."""

    def sun_transmittance(self, case: CaseLike) -> np.ndarray:
        """Transmittance of direct sunlight from the top of the atmosphere to the observer.

        Parameters
        ----------
        case : CaseLike
            The Case.

        Returns
        -------
        numpy.ndarray
            T in [0, 1] at ``case.wavelengths``, shape (nλ,): 0 where the planet hides the sun, 1 without
            air.

        Raises
        ------
        NotCovered
            Where the model is undefined (e.g. an air-mass fit below the horizon).
        """


#: The protocol of each capability.
PROTOCOLS = {SKY: SkyModel, AERIAL: AerialModel, SUN: SunModel}


def mode_radiance(case: Any, per_unit_irradiance: np.ndarray) -> np.ndarray:
    """Radiance in the Case's mode units from radiance per unit solar irradiance.

    Unchanged in rgb mode; in spectral mode multiplied by the ASTM G173 sun and reduced to linear
    Rec.709 (CIE-weighted).

    Parameters
    ----------
    case : CaseLike
        The Case: its ``mode`` and ``wavelengths`` (nm).
    per_unit_irradiance : array_like
        Radiance per unit top-of-atmosphere solar irradiance (sr⁻¹), shape (..., nλ) at
        ``case.wavelengths``.

    Returns
    -------
    numpy.ndarray
        Radiance in the mode's units, shape (..., 3): sr⁻¹ per unit solar irradiance (rgb) or
        W m⁻² sr⁻¹ (spectral).
    """
    if case.mode == "rgb":
        return per_unit_irradiance
    spectral = per_unit_irradiance * solar_irradiance(case.wavelengths)
    return xyz_to_rec709(cie_xyz(spectral, case.wavelengths))


def aerial_in_mode(case: Any, transmittance: np.ndarray, radiance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A spectral aerial perspective in the Case's mode.

    Unchanged in rgb mode; in spectral mode the radiance by ``mode_radiance`` and the transmittance
    reduced as rgb(E_TOA·T)/rgb(E_TOA), the top-of-atmosphere sun's colour through the segment (module
    docstring; the references' ``transmittance.*`` convention).

    Parameters
    ----------
    case : CaseLike
        The Case: its ``mode`` and ``wavelengths`` (nm).
    transmittance : array_like
        Transmittance of the segment, dimensionless, shape (..., nλ) at ``case.wavelengths``.
    radiance : array_like
        In-scattered radiance per unit solar irradiance (sr⁻¹), shape (..., nλ).

    Returns
    -------
    transmittance : numpy.ndarray
        Dimensionless, shape (..., 3).
    radiance : numpy.ndarray
        In-scattered radiance in the mode's units, shape (..., 3).
    """
    if case.mode == "rgb":
        return transmittance, radiance
    return (mode_radiance(case, transmittance) / mode_radiance(case, np.ones(len(case.wavelengths))),
            mode_radiance(case, radiance))


class SpectralModel:
    """Mixin that gives ``sky_radiance`` and ``aerial_perspective`` from a model's ``spectral``.

    The model computes ``spectral(case, directions, distance=None)`` → (transmittance, radiance per
    unit solar irradiance), (..., nλ) at ``case.wavelengths``; the mixin reduces them to the Case's
    mode (``mode_radiance``, ``aerial_in_mode``).
    """

    def sky_radiance(self, case: Any, directions: Any) -> np.ndarray:
        """Sky radiance (..., 3) in the mode's units.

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
        return mode_radiance(case, self.spectral(case, directions)[1])

    def aerial_perspective(self, case: Any, directions: Any, distance: Any) -> tuple[np.ndarray, np.ndarray]:
        """Transmittance and in-scattered radiance to a surface (``AerialModel.aerial_perspective``).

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
            Dimensionless, shape (..., 3).
        inscatter : numpy.ndarray
            In-scattered radiance in the mode's units, shape (..., 3): surface·transmittance + inscatter.
        """
        transmittance, radiance = self.spectral(case, directions, distance)
        return aerial_in_mode(case, transmittance, radiance)


def unit_directions(directions: Any) -> np.ndarray:
    """``directions`` (..., 3) as float64 unit vectors (normalised); NaN rows stay NaN.

    Parameters
    ----------
    directions : array_like
        View vectors, shape (..., 3).

    Returns
    -------
    numpy.ndarray
        Unit vectors, float64, shape (..., 3).

    Raises
    ------
    InputError
        If ``directions`` is not an array of numbers of shape (..., 3).
    """
    try:
        v = np.asarray(directions, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("directions", directions, "must be an array of 3-vectors") from None
    if v.ndim == 0 or v.shape[-1] != 3:
        raise InputError("directions", v.shape, "must have shape (..., 3)")
    with np.errstate(invalid="ignore", divide="ignore"):
        return v / np.linalg.norm(v, axis=-1, keepdims=True)


def valid_directions(directions: np.ndarray) -> np.ndarray:
    """Mask (...) of the directions that are finite (unit vectors from ``unit_directions``).

    Parameters
    ----------
    directions : numpy.ndarray
        Unit vectors, shape (..., 3).

    Returns
    -------
    numpy.ndarray of bool
        Shape (...).
    """
    return np.all(np.isfinite(directions), axis=-1)


def require(model: str, condition: bool, reason: str) -> None:
    """Raise NotCovered(model, reason) unless ``condition``.

    Parameters
    ----------
    model : str
        The model's name.
    condition : bool
        Whether the model covers the Case.
    reason : str
        Why not, for the message.

    Raises
    ------
    NotCovered
        Unless ``condition``.
    """
    if not condition:
        raise NotCovered(model, reason)


# --- checks of a model and of what it returns (module docstring) ------------------------------

def check_model(model: Any, source: str) -> Any:
    """``model`` itself if it is a model (module docstring).

    Parameters
    ----------
    model : object
        The candidate model.
    source : str
        The name or ``package.module:attribute`` it was given by, for the error message.

    Returns
    -------
    object
        ``model``, unchanged.

    Raises
    ------
    InputError
        Naming ``source`` and what the object lacks (a name, a description, a valid capability, a
        capability's method).
    """
    if isinstance(model, type):
        raise InputError("model", source, f"is the class {model.__name__}, not a model: name an instance of it")
    missing = [a for a in ("name", "description", "capabilities") if not hasattr(model, a)]
    if missing:
        raise InputError("model", source, f"is a {type(model).__name__}, not a model (it has no "
                         f"{', '.join(missing)})")
    name, capabilities = model.name, model.capabilities
    if not isinstance(name, str) or not name.strip():
        raise InputError(f"{source}.name", name, "must be a non-empty string")
    if not isinstance(model.description, str):
        raise InputError(f"{source}.description", model.description, "must be a string")
    if isinstance(capabilities, (str, bytes)) or not isinstance(capabilities, (set, frozenset, list, tuple)):
        raise InputError(f"{source}.capabilities", capabilities,
                         f"must be a set of capability names (valid: {', '.join(CAPABILITIES)})")
    if not capabilities:
        raise InputError(f"{source}.capabilities", capabilities, f"is empty (valid: {', '.join(CAPABILITIES)})")
    for capability in sorted(capabilities, key=str):
        if capability not in CAPABILITIES:
            near = nearest(capability, CAPABILITIES) or \
                (nearest(capability.lower(), CAPABILITIES) if isinstance(capability, str) else None)
            hint = f"did you mean {near}? " if near else ""
            raise InputError(f"{source}.capabilities", capability,
                             f"not a capability ({hint}valid: {', '.join(CAPABILITIES)})")
        if not callable(getattr(model, METHODS[capability], None)):
            raise InputError("model", source, f"has the {capability} capability but no {METHODS[capability]} "
                             f"method (add it, or take {capability!r} out of its capabilities)")
    if getattr(model, "needs_reference", False) and not callable(getattr(model, "fitted_to", None)):
        raise InputError("model", source, "needs_reference but has no fitted_to method")
    return model


def lacking(model: Any, capability: str) -> str | None:
    """The reason a model without ``capability`` does not cover a Case that needs it (None if it has it).

    Parameters
    ----------
    model : object
        The model.
    capability : str
        One of :data:`CAPABILITIES`.

    Returns
    -------
    str or None
        The reason, or None if the model has the capability.
    """
    if capability in model.capabilities:
        return None
    return f"{LACKING[capability]} (capabilities: {', '.join(sorted(model.capabilities))})"


def model_name(model: Any) -> str:
    """The model's name for a message (its repr if it has none).

    Parameters
    ----------
    model : object
        The model.

    Returns
    -------
    str
        Its ``name``, or its repr.
    """
    name = getattr(model, "name", None)
    return name if isinstance(name, str) and name else repr(model)


@contextmanager
def model_call(model: Any, case_id: str, method: str) -> Iterator[None]:
    """Run a call of ``model.method`` on Case ``case_id``.

    ``NotCovered``, ``ModelError`` and an interruption (Ctrl-C) pass through; an ``InputError`` (a model
    refusing the Case's input, e.g. a fit without pixels) stays one, with the model and Case named in front of
    its field; any other exception becomes a ``ModelError`` ("sky_radiance raised ValueError: ...").

    Parameters
    ----------
    model : object
        The model.
    case_id : str
        The Case's id, for the message.
    method : str
        The method called, for the message.

    Yields
    ------
    None
        The call runs inside the context.

    Raises
    ------
    ModelError
        For any exception but ``NotCovered``, ``ModelError``, ``InputError`` and an interruption.
    InputError
        The model's own, with the model and Case named in front of its field.
    """
    try:
        yield
    except (NotCovered, ModelError):
        raise
    except InputError as error:
        raise InputError(f"model {model_name(model)} on Case {case_id}: {error.field}", error.value,
                         error.reason) from None
    except Exception as error:
        if interruption(error):  # Ctrl-C inside a model that renders with Mitsuba (Hosek–Wilkie)
            raise
        raise ModelError(model_name(model), case_id,
                         f"{method} raised {type(error).__name__}: {one_line(error) or '(no message)'}") from error


def negative_radiance(values: np.ndarray, mode: str) -> np.ndarray:
    """Mask (...) of the radiances (..., 3) that no spectrum gives in ``mode``.

    In rgb a negative channel; in spectral a CIE X, Y or Z below −NEGATIVE_TOLERANCE × (|R| + |G| + |B|).

    Parameters
    ----------
    values : numpy.ndarray
        Radiances in the mode's units, shape (..., 3).
    mode : str
        "rgb" or "spectral".

    Returns
    -------
    numpy.ndarray of bool
        Shape (...).
    """
    values = np.asarray(values, dtype=float)
    if mode == "rgb":
        return np.any(values < 0.0, axis=-1)
    tolerance = NEGATIVE_TOLERANCE * np.abs(values).sum(axis=-1)
    return np.any(values @ rec709_to_xyz_matrix().T < -tolerance[..., None], axis=-1)


@lru_cache(maxsize=1)
def rec709_to_xyz_matrix() -> np.ndarray:
    """The 3×3 linear Rec.709 → CIE XYZ matrix (rows X, Y, Z), from ``atmosphere.spectrum`` (read-only)."""
    matrix = np.asarray(rec709_to_xyz(np.eye(3)), dtype=float).T
    matrix.flags.writeable = False
    return matrix


def checked_output(model: Any, case_id: str, method: str, values: Any, shape: tuple[int, ...],
                   negative: str | None = "rgb") -> np.ndarray:
    """``values`` that ``model.method`` returned on Case ``case_id``, as float64 of ``shape``, or ModelError.

    Not an array of numbers, another shape, not finite, or negative by the rule ``negative`` (a radiance's is
    its Case's mode): "rgb" (any value < 0), "spectral" (``negative_radiance`` in spectral mode, ``shape`` (N,
    3)) or None (any sign, e.g. a spectral-mode transmittance, whose Rec.709 may be negative).

    Parameters
    ----------
    model : object
        The model, for the message.
    case_id : str
        The Case's id, for the message.
    method : str
        The method that returned ``values``, for the message.
    values : object
        What it returned.
    shape : tuple of int
        The expected shape.
    negative : str or None
        The rule for negative values: "rgb", "spectral" or None.

    Returns
    -------
    numpy.ndarray
        ``values`` as float64, of ``shape``.

    Raises
    ------
    ModelError
        If ``values`` breaks a rule.
    """
    try:
        array = np.array(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise ModelError(model_name(model), case_id, f"{method} returned a {type(values).__name__}, "
                         f"not an array of numbers of shape {shape}") from None
    if array.shape != tuple(shape):
        raise ModelError(model_name(model), case_id, f"{method} returned shape {array.shape}, expected {tuple(shape)}")
    bad = ~np.isfinite(array)
    if bad.any():
        raise ModelError(model_name(model), case_id, f"{method} returned {int(bad.sum())} NaN or infinite "
                         f"values of {array.size}")
    if negative == "spectral":
        below = negative_radiance(array, "spectral")
        if below.any():
            raise ModelError(model_name(model), case_id, f"{method} returned {int(below.sum())} of "
                             f"{below.size} radiances with a negative CIE X, Y or Z (no spectrum has them), "
                             f"e.g. {array[below][0].tolist()}")
    elif negative is not None:
        below = array < 0.0
        if below.any():
            raise ModelError(model_name(model), case_id, f"{method} returned {int(below.sum())} negative values "
                             f"of {array.size}, e.g. {float(array[below][0])!r}")
    return array
