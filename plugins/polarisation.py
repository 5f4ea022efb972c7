"""Mueller matrices and Stokes vectors in Dr.Jit: the kernels of the polarised estimates.

Those of the fast integrator, and of the phase plugin and ``plugins.stokes`` in Mitsuba's polarised
variants (the last section).

The conventions are those of ``skyref.atmosphere.stokes`` (its module docstring): a Stokes vector
S = (I, Q, U, V) of light travelling along the unit direction d is referred to a unit reference
vector e₁ ⟂ d, with e₂ = d × e₁ (Mitsuba's); re-referring it to e₁' = cos α e₁ + sin α e₂ is
S' = L(α) S (``rotation_matrix``); a phase matrix acts on Stokes vectors referred to the
scattering plane (``scattering_frames``). Each kernel here is the Dr.Jit twin of a numpy function
there, and the tests hold them to it.

Representation, chosen to be Dr.Jit loop state and ``dr.select`` operands as they are (PyTrees of
Dr.Jit arrays: Dr.Jit 1.5 rebuilds loop state by assignment, which a frozen dataclass refuses and
a ``NamedTuple`` is not traversed at all):

- a Mueller matrix is a tuple of 16 ``mi.UnpolarizedSpectrum`` in row-major order, entry (i, j)
  at index 4i + j, dimensionless here (the matrices are normalised: the scalar estimator carries
  the magnitudes); each channel (R, G, B or a sampled wavelength) and lane has its own matrix;
- a Stokes vector is a tuple of 4 ``mi.UnpolarizedSpectrum`` (I, Q, U, V);
- reference vectors and directions are Dr.Jit 3-vectors of any precision (``mi.Vector3d`` in the
  integrator: frames of nearly parallel directions lose digits in float32); the rotation terms are
  rounded to the spectra's float32 at the end.

Precision: with ``mi.Vector3d`` directions the matrices match the float64 numpy ones to float32
rounding (a few 1e-7) at every angle down to 1e-9 rad from forward or back scattering. Near
back scattering the answer itself is ill-conditioned for a phase function whose matrix is Φ times
the identity (``PhaseFunction.matrix``, e.g. Henyey–Greenstein): L(α_out)·Φ·L(α_in) depends on the
scattering plane there (a sphere's own matrix, P33 = −P22 at 180°, would not), so rounding the
directions to float32 moves it by ~1e-4 at 1e-3 rad from θ = π and ~1e-2 at 1e-5 rad; near forward
scattering it does not matter.

``dr.select(mask, a, b)`` selects between two matrices (or vectors) entry by entry.

The estimate these serve (issue 17): at every scattering vertex M̂ = L(α_out)·Ẑ, where
Ẑ = Σ_c w_c F_c(μ) / Σ_c w_c Φ_c(μ) is the mixture's phase matrix over its phase function
(``normalised_phase_matrix``) and L(α_out) turns the scattering plane's reference of the scattered
light into the reference the path already uses for it (``vertex_matrix``); the path's product
P = M̂₁M̂₂…M̂_k is accumulated from the camera (``product``), the Lambertian ground and surfaces
depolarise (``depolariser``), and next-event estimation to the unpolarised sun adds
P·(L(α_out)·Ẑ_sun)[:, 0] (``unpolarised_column``, ``apply``) times the scalar contribution.
Directions here are those of travel of the light, the reverse of the camera path's.
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi

from skyref.atmosphere.arrays import drjit_namespace
from skyref.atmosphere.stokes import PARALLEL

#: A Mueller matrix: 16 ``mi.UnpolarizedSpectrum``, row-major (entry (i, j) at 4i + j).
Mueller = tuple
#: A Stokes vector: 4 ``mi.UnpolarizedSpectrum`` (I, Q, U, V).
Stokes = tuple


# ---------------------------------------------------------------------------
# Mueller algebra
# ---------------------------------------------------------------------------

def _diagonal(values, width: int) -> Mueller:
    """The diagonal Mueller matrix of four numbers.

    Parameters
    ----------
    values : sequence of float
        The diagonal (d₀₀, d₁₁, d₂₂, d₃₃), dimensionless.
    width : int
        Number of lanes.

    Returns
    -------
    tuple of mi.UnpolarizedSpectrum
        16 entries, row-major, each of ``width`` lanes.
    """
    return tuple(dr.full(mi.UnpolarizedSpectrum, float(values[i // 4]) if i % 5 == 0 else 0.0, width)
                 for i in range(16))


def identity(width: int) -> Mueller:
    """The identity Mueller matrix (the empty product of a path that has not scattered yet).

    Parameters
    ----------
    width : int
        Number of lanes.

    Returns
    -------
    tuple of mi.UnpolarizedSpectrum
        16 entries, row-major.
    """
    return _diagonal((1.0, 1.0, 1.0, 1.0), width)


def depolariser(width: int) -> Mueller:
    """The ideal depolariser diag(1, 0, 0, 0) of a Lambertian ground or surface.

    It passes the intensity and nothing else, in any reference frame: the frames on either side of
    it do not matter.

    Parameters
    ----------
    width : int
        Number of lanes.

    Returns
    -------
    tuple of mi.UnpolarizedSpectrum
        16 entries, row-major.
    """
    return _diagonal((1.0, 0.0, 0.0, 0.0), width)


def product(a: Mueller, b: Mueller) -> Mueller:
    """Matrix product a·b of two Mueller matrices, per lane and channel.

    Parameters
    ----------
    a, b : tuple of mi.UnpolarizedSpectrum
        16 entries each, row-major (b acts first on a Stokes vector).

    Returns
    -------
    tuple of mi.UnpolarizedSpectrum
        The 16 entries of a·b, row-major.
    """
    return tuple(a[4 * i] * b[j] + a[4 * i + 1] * b[4 + j] + a[4 * i + 2] * b[8 + j] + a[4 * i + 3] * b[12 + j]
                 for i in range(4) for j in range(4))


def apply(m: Mueller, v: Stokes) -> Stokes:
    """Mueller matrix times a Stokes vector (a column), per lane and channel.

    Parameters
    ----------
    m : tuple of mi.UnpolarizedSpectrum
        16 entries, row-major.
    v : tuple of mi.UnpolarizedSpectrum
        (I, Q, U, V) in the frame m acts on.

    Returns
    -------
    tuple of mi.UnpolarizedSpectrum
        m·v, (I, Q, U, V) in the frame m leads to.
    """
    return tuple(m[4 * i] * v[0] + m[4 * i + 1] * v[1] + m[4 * i + 2] * v[2] + m[4 * i + 3] * v[3]
                 for i in range(4))


def first_column(m: Mueller) -> Stokes:
    """First column of a Mueller matrix: what it makes of unit unpolarised light (1, 0, 0, 0).

    Parameters
    ----------
    m : tuple of mi.UnpolarizedSpectrum
        16 entries, row-major.

    Returns
    -------
    tuple of mi.UnpolarizedSpectrum
        (m₀₀, m₁₀, m₂₀, m₃₀).
    """
    return m[0], m[4], m[8], m[12]


def rotated(m: Mueller, cos2, sin2) -> Mueller:
    """L(α)·m: the result of m re-referred to a frame rotated by α (only rows 1 and 2 change).

    Parameters
    ----------
    m : tuple of mi.UnpolarizedSpectrum
        16 entries, row-major.
    cos2, sin2 : mi.Float
        cos 2α and sin 2α per lane (``rotation_terms``).

    Returns
    -------
    tuple of mi.UnpolarizedSpectrum
        The 16 entries of L(α)·m: row 1 is cos 2α·m₁ + sin 2α·m₂, row 2 is −sin 2α·m₁ + cos 2α·m₂.
    """
    row1 = tuple(cos2 * m[4 + j] + sin2 * m[8 + j] for j in range(4))
    row2 = tuple(cos2 * m[8 + j] - sin2 * m[4 + j] for j in range(4))
    return tuple(m[:4]) + row1 + row2 + tuple(m[12:])


# ---------------------------------------------------------------------------
# Reference frames
# ---------------------------------------------------------------------------

def rotation_terms(d, e_from, e_to) -> tuple[mi.Float, mi.Float]:
    """cos 2α and sin 2α of the rotation about d that takes the reference e_from to e_to, without atan2.

    cos α ∝ e·e', sin α ∝ (e × e')·d (``atmosphere.stokes.basis_angle``), so cos 2α = (c² − s²)/(c² + s²)
    and sin 2α = 2cs/(c² + s²): dividing by c² + s² makes it exact for unit vectors and as
    insensitive to their lengths as atan2 is. α = 0 where c = s = 0 (atan2(0, 0) = 0).

    Parameters
    ----------
    d : Dr.Jit 3-vector
        Unit direction of travel (``mi.Vector3d`` or ``mi.Vector3f``).
    e_from, e_to : Dr.Jit 3-vectors of d's type
        Reference vectors ⟂ d.

    Returns
    -------
    tuple of mi.Float
        (cos 2α, sin 2α) per lane, dimensionless, rounded to float32.
    """
    c = dr.dot(e_from, e_to)
    s = dr.dot(dr.cross(e_from, e_to), d)
    r2 = c * c + s * s
    ok = r2 > 0
    inv = dr.select(ok, dr.rcp(dr.select(ok, r2, 1.0)), 0.0)
    return mi.Float(dr.select(ok, (c * c - s * s) * inv, 1.0)), mi.Float(2.0 * c * s * inv)


def frame_rotation(d, e_from, e_to) -> Mueller:
    """Mueller matrix L(α) that re-refers a Stokes vector from the reference e_from to e_to.

    ``atmosphere.stokes.rotation_matrix(basis_angle(d, e_from, e_to))``, the same for every channel.

    Parameters
    ----------
    d : Dr.Jit 3-vector
        Unit direction of travel (``mi.Vector3d`` or ``mi.Vector3f``).
    e_from, e_to : Dr.Jit 3-vectors of d's type
        Unit reference vectors ⟂ d.

    Returns
    -------
    tuple of mi.UnpolarizedSpectrum
        16 entries, row-major.
    """
    cos2, sin2 = rotation_terms(d, e_from, e_to)
    return rotated(identity(dr.width(d)), cos2, sin2)


def perpendicular(d):
    """The default reference vector of a unit direction: ``atmosphere.stokes.perpendicular``.

    The first vector of Duff et al. 2017's orthonormal basis (Mitsuba's ``coordinate_system``, whose
    result is float32 even for ``mi.Vector3d``): with σ = 1 where d_z ≥ 0 (−0 included) and −1
    otherwise, a = −1/(σ + d_z), e = (1 + σ d_x² a, σ d_x d_y a, −σ d_x).

    Parameters
    ----------
    d : Dr.Jit 3-vector
        Unit directions (``mi.Vector3d`` or ``mi.Vector3f``).

    Returns
    -------
    Dr.Jit 3-vector
        Unit vectors ⟂ d, of d's type.
    """
    Float = type(d.z)
    sign = dr.select(d.z >= 0, Float(1.0), Float(-1.0))
    a = -1.0 / (sign + d.z)
    return type(d)(1.0 + sign * d.x * d.x * a, sign * d.x * d.y * a, -sign * d.x)


def meridian_vector(d):
    """The meridian reference vector of light travelling along d: ``atmosphere.stokes.meridian_basis``.

    e₁ = (ẑ − d_z d)/|ẑ − d_z d|, the zenith projected ⟂ d ("up" in a sky image, the same for d
    and −d); ``perpendicular(d)`` where |ẑ − d_z d| ≤ ``PARALLEL`` (straight up or down).

    Parameters
    ----------
    d : Dr.Jit 3-vector
        Unit directions of travel (``mi.Vector3d`` or ``mi.Vector3f``).

    Returns
    -------
    Dr.Jit 3-vector
        Unit reference vectors ⟂ d, of d's type.
    """
    e = type(d)(0.0, 0.0, 1.0) - d.z * d
    length = dr.norm(e)
    ok = length > PARALLEL
    return dr.select(ok, e / dr.select(ok, length, 1.0), perpendicular(d))


def scattering_plane_vectors(d_in, d_out) -> tuple:
    """Reference vectors in the scattering plane of d_in and d_out: ``atmosphere.stokes.scattering_frames``.

    n = d_in × d_out/|d_in × d_out| (``perpendicular(d_in)`` where |d_in × d_out| ≤ ``PARALLEL``:
    forward and back scattering), e_in = n × d_in and e_out = n × d_out, normalised, so that
    e₂ = d × e₁ is n for both.

    Parameters
    ----------
    d_in, d_out : Dr.Jit 3-vectors
        Unit directions of travel before and after scattering, of one type (``mi.Vector3d`` or
        ``mi.Vector3f``).

    Returns
    -------
    tuple of Dr.Jit 3-vectors
        (e_in, e_out), unit vectors of d_in's type.
    """
    n = dr.cross(d_in, d_out)
    length = dr.norm(n)
    ok = length > PARALLEL
    n = dr.select(ok, n / dr.select(ok, length, 1.0), perpendicular(d_in))
    return dr.normalize(dr.cross(n, d_in)), dr.normalize(dr.cross(n, d_out))


# ---------------------------------------------------------------------------
# Scattering
# ---------------------------------------------------------------------------

def normalised_phase_matrix(phases, weights, mu: mi.Float) -> Mueller:
    """Ẑ = Σ_c w_c F_c(μ) / Σ_c w_c Φ_c(μ): the mixture's phase matrix over its phase function, per channel.

    F_c is ``phase.matrix(drjit_namespace(), mu)`` (``atmosphere.phase.PhaseMatrix``, referred to the
    scattering plane), Φ_c its P11. Ẑ₀₀ = 1 exactly, so the intensity is the scalar estimator's;
    Ẑ = 0 where Σ_c w_c Φ_c = 0.

    Parameters
    ----------
    phases : sequence of PhaseFunction
        The constituents' phase functions (``skyref.atmosphere.phase``).
    weights : sequence of mi.UnpolarizedSpectrum
        w_c of each, ≥ 0: scattering coefficients (m⁻¹) or their shares (dimensionless; only
        their ratios matter).
    mu : mi.Float
        μ = cos θ = d_in·d_out, in [−1, 1] (+1 forward).

    Returns
    -------
    tuple of mi.UnpolarizedSpectrum
        16 entries, row-major, dimensionless: [[1, Ẑ₁₂, 0, 0], [Ẑ₁₂, Ẑ₂₂, 0, 0], [0, 0, Ẑ₃₃, Ẑ₃₄],
        [0, 0, −Ẑ₃₄, Ẑ₄₄]].
    """
    xp = drjit_namespace()
    sums = [0.0] * 6
    for phase, w in zip(phases, weights):
        elements = phase.matrix(xp, mu)
        sums = [total + w * mi.Float(x) for total, x in zip(sums, elements)]
    width = max([dr.width(mu)] + [dr.width(w) for w in weights])
    sums = [mi.UnpolarizedSpectrum(x) + dr.zeros(mi.UnpolarizedSpectrum, width) for x in sums]
    zero = dr.zeros(mi.UnpolarizedSpectrum, width)
    ok = sums[0] > 0   # a mask of the spectrum's channels: selecting with it gives a plain array, hence the casts
    inv = mi.UnpolarizedSpectrum(dr.select(ok, dr.rcp(dr.select(ok, sums[0], 1.0)), zero))
    one = mi.UnpolarizedSpectrum(dr.select(ok, dr.full(mi.UnpolarizedSpectrum, 1.0, width), zero))
    p12, p22, p33, p34, p44 = (x * inv for x in sums[1:])
    return (one, p12, zero, zero,
            p12, p22, zero, zero,
            zero, zero, p33, p34,
            zero, zero, -p34, p44)


def vertex_matrix(d_in, d_out, e_out_target, phases, weights) -> tuple[Mueller, object]:
    """Normalised Mueller matrix M̂ = L(α_out)·Ẑ of a scattering vertex, and the incident light's reference.

    The incident Stokes vector is referred to the scattering plane's e_in (the reference the path
    takes for the next segment, toward the light: the vertex before supplies light in that frame);
    the result is referred to e_out_target, the reference the path uses for the scattered light.
    ``scattered_stokes(phase, d_in, e_in, d_out, e_out_target, S)/Φ`` of ``atmosphere.stokes`` is
    M̂·S. μ = d_in·d_out is computed in the directions' precision, then rounded to float32.

    Parameters
    ----------
    d_in, d_out : Dr.Jit 3-vectors
        Unit directions of travel of the light before and after scattering, of one type
        (``mi.Vector3d`` in the integrator).
    e_out_target : Dr.Jit 3-vector of d_out's type
        Unit reference vector ⟂ d_out of the scattered light.
    phases : sequence of PhaseFunction
        The constituents' phase functions.
    weights : sequence of mi.UnpolarizedSpectrum
        Their weights w_c (``normalised_phase_matrix``).

    Returns
    -------
    tuple
        (M̂: 16 ``mi.UnpolarizedSpectrum``, row-major, dimensionless; e_in: the unit reference
        vector ⟂ d_in of the incident light, of d_in's type).
    """
    e_in, e_out = scattering_plane_vectors(d_in, d_out)
    mu = mi.Float(dr.clip(dr.dot(d_in, d_out), -1.0, 1.0))
    cos2, sin2 = rotation_terms(d_out, e_out, e_out_target)
    return rotated(normalised_phase_matrix(phases, weights, mu), cos2, sin2), e_in


def unpolarised_column(d_in, d_out, e_out_target, phases, weights) -> Stokes:
    """Stokes vector that a vertex scatters from unit unpolarised light: the first column of L(α_out)·Ẑ.

    Next-event estimation to the sun: (1, Ẑ₁₂ cos 2α, −Ẑ₁₂ sin 2α, 0) referred to e_out_target,
    which ``apply(P, ·)`` carries to the camera; no reference of the incident light is needed.

    Parameters
    ----------
    d_in, d_out : Dr.Jit 3-vectors
        Unit directions of travel before (from the sun) and after scattering, of one type.
    e_out_target : Dr.Jit 3-vector of d_out's type
        Unit reference vector ⟂ d_out of the scattered light.
    phases : sequence of PhaseFunction
        The constituents' phase functions.
    weights : sequence of mi.UnpolarizedSpectrum
        Their weights w_c (``normalised_phase_matrix``).

    Returns
    -------
    tuple of mi.UnpolarizedSpectrum
        (I, Q, U, V) per unit intensity, dimensionless (I = 1 where the mixture's Φ > 0).
    """
    return first_column(vertex_matrix(d_in, d_out, e_out_target, phases, weights)[0])


# ---------------------------------------------------------------------------
# Mitsuba's polarised variants
# ---------------------------------------------------------------------------

def scattering_matrix(d_in, e_in_source, d_out, e_out_target, phases, weights) -> Mueller:
    """Normalised Mueller matrix L(α_out)·Ẑ·L(α_in) of a scattering vertex between two given references.

    ``scattered_stokes(phase, d_in, e_in_source, d_out, e_out_target, S)/Φ`` of ``atmosphere.stokes``:
    L(α_in) re-refers the incident Stokes vector from e_in_source to the scattering plane,
    ``vertex_matrix`` does the rest.

    Parameters
    ----------
    d_in, d_out : Dr.Jit 3-vectors
        Unit directions of travel of the light before and after scattering, of one type.
    e_in_source : Dr.Jit 3-vector of d_in's type
        Unit reference vector ⟂ d_in of the incident light.
    e_out_target : Dr.Jit 3-vector of d_out's type
        Unit reference vector ⟂ d_out of the scattered light.
    phases : sequence of PhaseFunction
        The constituents' phase functions.
    weights : sequence of mi.UnpolarizedSpectrum
        Their weights w_c (``normalised_phase_matrix``).

    Returns
    -------
    tuple of mi.UnpolarizedSpectrum
        16 entries, row-major, dimensionless (entry (0, 0) is 1 where the mixture's Φ > 0).
    """
    m, e_in = vertex_matrix(d_in, d_out, e_out_target, phases, weights)
    return product(m, frame_rotation(d_in, e_in_source, e_in))


def mitsuba_mueller(m: Mueller) -> mi.Spectrum:
    """A Mueller matrix as the ``mi.Spectrum`` of Mitsuba's polarised variants.

    Parameters
    ----------
    m : tuple of mi.UnpolarizedSpectrum
        16 entries, row-major.

    Returns
    -------
    mi.Spectrum
        The same matrix (a Mitsuba Mueller matrix of spectra), for a polarised variant only.
    """
    return mi.Spectrum(*m)


def mitsuba_stokes(m: mi.Spectrum) -> Stokes:
    """The Stokes vector of a Mitsuba Mueller matrix applied to unit unpolarised light: its first column.

    What a polarised integrator's path matrix makes of an unpolarised emitter's light.

    Parameters
    ----------
    m : mi.Spectrum
        A Mueller matrix of a polarised variant.

    Returns
    -------
    tuple of mi.UnpolarizedSpectrum
        (I, Q, U, V), entries (0, 0) … (3, 0).
    """
    return tuple(mi.UnpolarizedSpectrum(m[i][0]) for i in range(4))
