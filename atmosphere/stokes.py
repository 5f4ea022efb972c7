"""Stokes vectors and their reference frames: the conventions of skyref's polarised radiance.

A Stokes vector S = (I, Q, U, V) describes light travelling along the unit direction d with
respect to a reference unit vector e₁ ⟂ d; e₂ = d × e₁ completes the frame. With I(p) the
irradiance a perfect linear polariser along p would pass,

    Q = I(e₁) − I(e₂),   U = I((e₁ + e₂)/√2) − I((e₁ − e₂)/√2),

so light linearly polarised at the angle χ from e₁ toward e₂ is I·(1, cos 2χ, sin 2χ, 0). These are
Mitsuba's conventions (``mitsuba.mueller.rotate_stokes_basis``: e₂ = d × e₁). V, the circular part,
follows Mitsuba too; single scattering by Rayleigh molecules creates none.

Changing the reference vector from e₁ to e₁' = cos α e₁ + sin α e₂ (a rotation by α about d, from
e₁ toward e₂) turns χ into χ − α: S' = L(α) S with ``rotation_matrix`` L(α). A phase matrix
(``skyref.atmosphere.phase.PhaseMatrix``) acts on Stokes vectors referred to the scattering plane:
e₁ in the plane of the incident and scattered directions, e₂ = n = d_in × d_out/|d_in × d_out|
its normal, for both (``scattering_frames``); ``scattered_stokes`` rotates into that frame,
scatters and rotates out.
"""

import numpy as np
from numpy.typing import ArrayLike

from skyref.atmosphere.arrays import NUMPY
from skyref.atmosphere.phase import PhaseMatrix
from skyref.errors import InputError

#: |d·e| above which a reference vector e counts as not perpendicular to its direction d (rounding allows ~1e-16).
PERPENDICULAR_TOLERANCE = 1e-9
#: Below this |d_in × d_out| the scattering plane is taken from another vector (forward and back
#: scattering, where every plane through d holds both directions).
PARALLEL = 1e-12


def linear_stokes(angle: ArrayLike) -> np.ndarray:
    """Stokes vector of unit, fully linearly polarised light at ``angle`` from the reference vector.

    Parameters
    ----------
    angle : array_like
        χ (rad), measured from e₁ toward e₂ = d × e₁.

    Returns
    -------
    numpy.ndarray
        (1, cos 2χ, sin 2χ, 0), shape (..., 4).
    """
    chi = np.asarray(angle, dtype=float)
    return np.stack([np.ones_like(chi), np.cos(2 * chi), np.sin(2 * chi), np.zeros_like(chi)], axis=-1)


def rotation_matrix(angle: ArrayLike) -> np.ndarray:
    """Mueller matrix L(α) that re-expresses a Stokes vector in a reference frame rotated by α.

    The new reference vector is e₁' = cos α e₁ + sin α e₂: Q' = Q cos 2α + U sin 2α,
    U' = −Q sin 2α + U cos 2α; I and V are unchanged.

    Parameters
    ----------
    angle : array_like
        α (rad), from e₁ toward e₂.

    Returns
    -------
    numpy.ndarray
        L(α), shape (..., 4, 4).
    """
    alpha = np.asarray(angle, dtype=float)
    c, s = np.cos(2 * alpha), np.sin(2 * alpha)
    matrix = np.zeros(alpha.shape + (4, 4))
    matrix[..., 0, 0] = matrix[..., 3, 3] = 1.0
    matrix[..., 1, 1] = matrix[..., 2, 2] = c
    matrix[..., 1, 2], matrix[..., 2, 1] = s, -s
    return matrix


def basis_angle(direction: ArrayLike, basis_from: ArrayLike, basis_to: ArrayLike) -> np.ndarray:
    """Angle α (rad) of the rotation about ``direction`` that takes one reference vector to another.

    α = atan2((e × e')·d, e·e'), positive from e toward d × e.

    Parameters
    ----------
    direction : array_like
        Unit direction of travel d, shape (..., 3).
    basis_from, basis_to : array_like
        Unit reference vectors e and e' perpendicular to d, shape (..., 3).

    Returns
    -------
    numpy.ndarray
        α in (−π, π], shape (...).
    """
    d, e, e_new = (np.asarray(x, dtype=float) for x in (direction, basis_from, basis_to))
    return np.arctan2(np.sum(np.cross(e, e_new) * d, axis=-1), np.sum(e * e_new, axis=-1))


def perpendicular(direction: ArrayLike) -> np.ndarray:
    """The default reference vector of each unit ``direction``: Mitsuba's ``mueller.stokes_basis``.

    The first vector of the orthonormal basis of Duff et al. 2017 (JCGT 6(1), "Building an
    orthonormal basis, revisited"): with σ = sign(d_z), a = −1/(σ + d_z), b = d_x d_y a,
    e = (1 + σ d_x² a, σ b, −σ d_x).

    Parameters
    ----------
    direction : array_like
        Unit directions, shape (..., 3).

    Returns
    -------
    numpy.ndarray
        Unit vectors ⟂ d, shape (..., 3).
    """
    x, y, z = np.moveaxis(np.asarray(direction, dtype=float), -1, 0)
    sign = np.where(z >= 0, 1.0, -1.0)
    a = -1.0 / (sign + z)
    return np.stack([1.0 + sign * x * x * a, sign * x * y * a, -sign * x], axis=-1)


def meridian_basis(direction: ArrayLike) -> np.ndarray:
    """The meridian reference vector of light travelling along ``direction``: "up" in a sky image.

    e₁ = (ẑ − (ẑ·d) d)/|ẑ − (ẑ·d) d|, the zenith ẑ = (0, 0, 1) of the observer frame projected
    perpendicular to d: it lies in the vertical plane through d (the meridian plane) on the
    zenith's side, the same for d and −d. For light reaching a camera, e₂ = d × e₁ points to the
    image's left, so the angle of polarisation runs counter-clockwise from the image's up as the
    camera sees it. Straight up or down (|d_z| within ``PARALLEL`` of 1) it is ``perpendicular(d)``.

    Parameters
    ----------
    direction : array_like
        Unit directions of travel, shape (..., 3).

    Returns
    -------
    numpy.ndarray
        Unit reference vectors ⟂ d, shape (..., 3).
    """
    d = np.asarray(direction, dtype=float)
    e = np.array([0.0, 0.0, 1.0]) - d[..., 2:3] * d
    length = np.linalg.norm(e, axis=-1, keepdims=True)
    return np.where(length > PARALLEL, e / np.where(length > PARALLEL, length, 1.0), perpendicular(d))


def scattering_frames(d_in: ArrayLike, d_out: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Reference vectors in the scattering plane of the incident and the scattered direction.

    n = d_in × d_out/|d_in × d_out| is the plane's normal; e_in = n × d_in and e_out = n × d_out lie
    in the plane, so that e₂ = d × e₁ is n for both. For forward or back scattering (|d_in × d_out|
    below ``PARALLEL``) n is ``perpendicular(d_in)``.

    Parameters
    ----------
    d_in, d_out : array_like
        Unit directions of travel before and after scattering, shape (..., 3).

    Returns
    -------
    tuple of numpy.ndarray
        (e_in, e_out), unit vectors, shape (..., 3).
    """
    d_in, d_out = np.broadcast_arrays(np.asarray(d_in, dtype=float), np.asarray(d_out, dtype=float))
    n = np.cross(d_in, d_out)
    length = np.linalg.norm(n, axis=-1, keepdims=True)
    n = np.where(length > PARALLEL, n / np.where(length > PARALLEL, length, 1.0), perpendicular(d_in))
    return np.cross(n, d_in), np.cross(n, d_out)


def mueller_matrix(matrix: PhaseMatrix) -> np.ndarray:
    """The 4 × 4 phase matrix of its six elements (sr⁻¹).

    Parameters
    ----------
    matrix : PhaseMatrix
        P11, P12, P22, P33, P34, P44 (numpy arrays or numbers of one shape).

    Returns
    -------
    numpy.ndarray
        [[P11, P12, 0, 0], [P12, P22, 0, 0], [0, 0, P33, P34], [0, 0, −P34, P44]], shape (..., 4, 4).
    """
    p11, p12, p22, p33, p34, p44 = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in matrix))
    zero = np.zeros_like(p11)
    rows = [[p11, p12, zero, zero], [p12, p22, zero, zero], [zero, zero, p33, p34], [zero, zero, -p34, p44]]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def scattered_stokes(phase, d_in: ArrayLike, basis_in: ArrayLike, d_out: ArrayLike, basis_out: ArrayLike,
                     stokes: ArrayLike) -> np.ndarray:
    """Stokes vector scattered per unit solid angle from d_in into d_out (sr⁻¹ times the incident one).

    S_out = L(α_out) F(d_in·d_out) L(α_in) S_in: L(α_in) refers the incident vector to the scattering
    plane, F is the phase matrix there and L(α_out) refers the result to ``basis_out``.

    Parameters
    ----------
    phase : PhaseFunction
        The phase function (``skyref.atmosphere.phase``), whose ``matrix`` is used.
    d_in, basis_in : array_like
        Unit incident direction of travel and the reference vector of ``stokes``, shape (..., 3).
    d_out, basis_out : array_like
        Unit scattered direction of travel and the reference vector of the result, shape (..., 3).
    stokes : array_like
        Incident Stokes vectors (I, Q, U, V), shape (..., 4).

    Returns
    -------
    numpy.ndarray
        Scattered Stokes vectors, shape (..., 4), in the units of ``stokes`` per steradian.

    Raises
    ------
    InputError
        If a reference vector is not perpendicular to its direction.
    """
    d_in, basis_in, d_out, basis_out = (np.asarray(x, dtype=float) for x in (d_in, basis_in, d_out, basis_out))
    for name, d, e in (("basis_in", d_in, basis_in), ("basis_out", d_out, basis_out)):
        if np.any(np.abs(np.sum(d * e, axis=-1)) > PERPENDICULAR_TOLERANCE):
            raise InputError(name, "not perpendicular", "must be perpendicular to its direction")
    e_in, e_out = scattering_frames(d_in, d_out)
    mu = np.clip(np.sum(d_in * d_out, axis=-1), -1.0, 1.0)
    chain = (rotation_matrix(basis_angle(d_out, e_out, basis_out)) @ mueller_matrix(phase.matrix(NUMPY, mu))
             @ rotation_matrix(basis_angle(d_in, basis_in, e_in)))
    return np.einsum("...ij,...j->...i", chain, np.asarray(stokes, dtype=float))


def degree_of_linear_polarisation(stokes: ArrayLike) -> np.ndarray:
    """Degree of linear polarisation √(Q² + U²)/I, dimensionless in [0, 1]; NaN where I = 0.

    Parameters
    ----------
    stokes : array_like
        Stokes vectors (I, Q, U, V), shape (..., 4).

    Returns
    -------
    numpy.ndarray
        The degree, shape (...).
    """
    s = np.asarray(stokes, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(s[..., 0] > 0, np.hypot(s[..., 1], s[..., 2]) / s[..., 0], np.nan)


def angle_of_linear_polarisation(stokes: ArrayLike) -> np.ndarray:
    """Angle of linear polarisation χ = ½ atan2(U, Q) (rad), from e₁ toward e₂, in (−π/2, π/2].

    Parameters
    ----------
    stokes : array_like
        Stokes vectors (I, Q, U, V), shape (..., 4).

    Returns
    -------
    numpy.ndarray
        χ, shape (...).
    """
    s = np.asarray(stokes, dtype=float)
    return 0.5 * np.arctan2(s[..., 2], s[..., 1])
