"""Check: the polarised fast integrator against the corrected Coulson, Dave & Sekera tables.

The published Stokes vectors of a Rayleigh layer (``validate.coulson_tables``: τ = 0.5, no
depolarisation, μ0 = 0.2; Natraj, Li & Yung 2009) — reflected at the top over grounds of albedo 0 and
0.8, and reaching the black ground — against a polarised render of the same layer in the
plane-parallel limit: the grey slab of the plane-parallel check (``validate.checks.plane_parallel``:
``THICKNESS`` on a planet of radius ``PLANET_RADIUS`` = 1e9 m), views down from ``TOP_OBSERVER`` and
up from the ground, those that do not graze it (μ ≥ ``MIN_MU``). The rendered (Q, U), referred to
each pixel's meridian ("up"), are turned into the tables' meridian reference
(``validate.plane_parallel_vector.observer_reference``: the nadir side, ∂d/∂θ), a turn of 0 or 180°
except straight up or down, where the tables' meridian is the plane of their azimuth.

Each value must agree within 0.5 % + 3σ in I and 0.005 + 3σ in Q/I and U/I. The figure is the
largest of |ΔI|/(0.005·I + 3σ_I) and |Δ(Q/I)|/(0.005 + 3σ_Q/I), |Δ(U/I)|/(0.005 + 3σ_U/I) over
the views; tolerance 1.

Quick: 2¹⁵ samples per view; full: 2¹⁸.
"""

import math

import numpy as np

from skyref.atmosphere.atmosphere import Atmosphere, Constituent
from skyref.atmosphere.coefficients import ConstantCoefficient
from skyref.atmosphere.density import ConstantDensity
from skyref.atmosphere.phase import RayleighPhase
from skyref.atmosphere.stokes import basis_angle, meridian_basis, rotation_matrix
from skyref.validate.checks.plane_parallel import PLANET_RADIUS, THICKNESS, TOP_OBSERVER, rendered_views
from skyref.validate.checks.result import STANDARD_ERRORS, CheckResult
from skyref.validate.coulson_tables import MU_SUN, TAU, reflected_stokes, transmitted_stokes
from skyref.validate.plane_parallel_vector import observer_reference

NAME = "coulson-vector"
#: The published views down to this μ are compared: grazing views would see the 1e9 m planet's curvature.
MIN_MU = 0.4
#: Relative tolerance of I and absolute tolerance of Q/I and U/I, besides 3 standard errors (issue 17).
INTENSITY_TOLERANCE = 0.005
RATIO_TOLERANCE = 0.005
#: Samples per view by variant.
SPP = {"quick": 2 ** 15, "full": 2 ** 18}
#: The published sets compared: name → (ground albedo, "top" (reflected) or "bottom" (at the ground)).
SETS = {"ground 0, top": (0.0, "top"), "ground 0, bottom": (0.0, "bottom"), "ground 0.8, top": (0.8, "top")}


def slab_atmosphere(albedo: float, tau: float = TAU, depolarisation: float = 0.0) -> Atmosphere:
    """A grey Rayleigh layer on the plane-parallel check's planet: by default the tables' layer.

    Parameters
    ----------
    albedo : float
        Ground albedo, in [0, 1].
    tau : float
        Vertical optical depth of the layer, > 0.
    depolarisation : float
        Rayleigh's depolarisation factor ρ, in [0, 0.5).

    Returns
    -------
    Atmosphere
        One constituent scattering with β = τ/``THICKNESS`` (m⁻¹) at every wavelength, Rayleigh's phase
        matrix with depolarisation ρ.
    """
    constituent = Constituent("rayleigh", ConstantDensity(), scattering=ConstantCoefficient(tau / THICKNESS),
                              phase=RayleighPhase(depolarisation))
    return Atmosphere("coulson", PLANET_RADIUS, PLANET_RADIUS + THICKNESS, albedo, (constituent,))


def rendered_stokes(albedo: float, level: str, spp: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The published and the rendered Stokes vectors of one set (``SETS``), in the tables' frame.

    Parameters
    ----------
    albedo : float
        Ground albedo: 0 or 0.8 at the "top", 0 at the "bottom".
    level : str
        "top" (views down from ``TOP_OBSERVER``) or "bottom" (views up from the ground).
    spp : int
        Samples per view, rendered in 16 passes.
    seed : int
        Random seed.

    Returns
    -------
    tuple of numpy.ndarray
        (published (I, Q, U), rendered (I, Q, U), their standard errors), each (views, 3), sr⁻¹ per unit
        beam irradiance (the green channel: the slab is grey).
    """
    mu, azimuth, published = reflected_stokes(albedo) if level == "top" else transmitted_stokes()
    keep = mu >= MIN_MU
    mu, azimuth, published = mu[keep], azimuth[keep], published[keep]
    sign, altitude = (-1.0, TOP_OBSERVER) if level == "top" else (1.0, 0.0)
    views = [(sign * math.degrees(math.asin(m)), math.degrees(a)) for m, a in zip(mu, azimuth)]
    case, result = rendered_views(slab_atmosphere(albedo), math.degrees(math.asin(MU_SUN)), altitude, views, spp, seed,
                                  polarized=True)
    stokes = np.stack([result.radiance[0, :, 1]] + [result.aovs[n][0][0, :, 1] for n in ("S1", "S2")], axis=-1)
    stderr = np.stack([result.stderr[0, :, 1]] + [result.aovs[n][1][0, :, 1] for n in ("S1", "S2")], axis=-1)
    stokes, stderr = in_solver_frame(-np.array(case.camera["directions"]), azimuth, stokes, stderr)
    return published, stokes, stderr


def in_solver_frame(light: np.ndarray, view_azimuth: np.ndarray, stokes: np.ndarray,
                    stderr: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rendered (I, Q, U) and their standard errors referred to the solver's and the tables' frame.

    From each pixel's meridian reference (``atmosphere.stokes.meridian_basis``) to
    ``validate.plane_parallel_vector.observer_reference``: a turn of 0 or 180° (the same Q and U) except
    for vertical light, where the tables' meridian is the plane of the view's azimuth.

    Parameters
    ----------
    light : numpy.ndarray
        Unit directions of travel of the light reaching the camera, shape (N, 3).
    view_azimuth : numpy.ndarray
        The views' azimuths from the sun's (rad), shape (N,).
    stokes, stderr : numpy.ndarray
        (I, Q, U) and their standard errors as rendered, shape (N, 3).

    Returns
    -------
    tuple of numpy.ndarray
        The same in the solver's frame.
    """
    turn = rotation_matrix(basis_angle(light, meridian_basis(light), observer_reference(light, view_azimuth)))
    turn = turn[:, 1:3, 1:3]
    turned = np.concatenate([stokes[:, :1], np.einsum("nij,nj->ni", turn, stokes[:, 1:])], axis=-1)
    errors = np.concatenate([stderr[:, :1], np.sqrt(np.einsum("nij,nj->ni", turn ** 2, stderr[:, 1:] ** 2))], axis=-1)
    return turned, errors


def score(published: np.ndarray, stokes: np.ndarray, stderr: np.ndarray) -> float:
    """The check's figure for one albedo (module docstring): ≤ 1 where every value agrees.

    Parameters
    ----------
    published, stokes, stderr : numpy.ndarray
        As ``rendered_stokes`` returns them, shape (views, 3).

    Returns
    -------
    float
        The largest ratio of a difference to its allowance, dimensionless.
    """
    intensity = published[:, 0]
    i_score = np.abs(stokes[:, 0] - intensity) / (INTENSITY_TOLERANCE * intensity + STANDARD_ERRORS * stderr[:, 0])
    ratios = np.abs(stokes[:, 1:] / stokes[:, :1] - published[:, 1:] / intensity[:, None])
    ratio_score = ratios / (RATIO_TOLERANCE + STANDARD_ERRORS * stderr[:, 1:] / intensity[:, None])
    return float(max(i_score.max(), ratio_score.max()))


def check(variant: str) -> CheckResult:
    """Check record of the polarised fast integrator against the corrected Coulson tables (module docstring).

    Parameters
    ----------
    variant : str
        "quick" or "full".

    Returns
    -------
    CheckResult
        The largest score over the sets (``SETS``) against 1.
    """
    details = {}
    for seed, (name, (albedo, level)) in enumerate(SETS.items(), start=1):
        published, stokes, stderr = rendered_stokes(albedo, level, SPP[variant], seed)
        details[name] = {"score": score(published, stokes, stderr), "published": published.tolist(),
                         "rendered": stokes.tolist(), "stderr": stderr.tolist()}
    return CheckResult(NAME, "polarised fast integrator (R = 1e9 m slab) vs the corrected Coulson, Dave & Sekera "
                             "tables (Natraj, Li & Yung 2009): I, Q, U of a τ = 0.5 Rayleigh layer, μ0 = 0.2, "
                             "reflected at the top over grounds of albedo 0 and 0.8 and at the black ground",
                       "max of |ΔI|/(0.5 % + 3σ), |Δ(Q/I)|, |Δ(U/I)|/(0.005 + 3σ)",
                       max(d["score"] for d in details.values()), 1.0, details=details)
