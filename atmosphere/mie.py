"""Mie theory for spherical aerosol particles, computed with miepython 3.x (Prahl).

Units: radii in µm, vacuum wavelengths in nm, cross-sections in m². The particle
sits in air, taken as index 1. The refractive index is m = n − iκ with κ ≥ 0 the
absorption (miepython's convention); the sign of the imaginary part passed in is
ignored, because published tables use both n + iκ and n − iκ.

Efficiencies are Q = σ/(πr²): cross-section over the geometric cross-section πr²
(Hoffman & Preetham 2002 print another area, an erratum). For a large sphere
Q_ext → 2, the extinction paradox (Bohren & Huffman 1983, *Absorption and
Scattering of Light by Small Particles*, ch. 4). Aerosol coefficients follow as
β = N·σ, N the number density (m⁻³).

Phase functions come back as ``TabulatedPhase`` on angles evenly spaced over
0–180°. The forward peak of a sphere is about 1/x rad wide (x the size
parameter), so keep the node spacing 180°/(n_angles − 1) well below it.

The tables carry the sphere's phase matrix as the ratios P12/P11, P33/P11, P34/P11 (``p12``,
``p33``, ``p34``; P22 = P11, P44 = P33), from the amplitudes S₁, S₂ (``miepython.S1_S2``) by
Bohren & Huffman 1983, §4.4.4, Eq. 4.77, referred to skyref's frame (``_matrix_elements``).
"""

import math
from typing import Any

import miepython
import numpy as np

from skyref.atmosphere.phase import TabulatedPhase
from skyref.errors import InputError, finite, positive

#: The lognormal rule's nodes reach this many standard deviations beyond the peaks of its weights
#: n(r)·r^k (``_lognormal_nodes``): the tails beyond hold < 1e-6 of a weight.
TAIL_DEVIATIONS = 5.0
#: The largest power k of r whose weighted peak the nodes cover: σ ∝ r⁶ for Rayleigh scattering.
LARGEST_RADIUS_POWER = 6.0
#: Radii whose weight (number × σ_sca) is below this fraction of the largest are left out of the
#: phase average: each costs a Mie phase evaluation, and together they hold at most ``n_radii``
#: times this fraction of the weight.
NEGLIGIBLE_WEIGHT = 1e-9


def _index(refractive_index: Any) -> complex:
    """m = n − i|κ| as miepython wants it."""
    try:
        m = complex(refractive_index)
    except (TypeError, ValueError):
        raise InputError("mie.refractive_index", refractive_index, "must be a complex number") from None
    if not (math.isfinite(m.real) and math.isfinite(m.imag) and m.real > 0):
        raise InputError("mie.refractive_index", refractive_index, "needs a finite real part > 0")
    return complex(m.real, -abs(m.imag))


def _radii(radius_um: Any) -> np.ndarray:
    """Radii (µm) as a float array after checking they are finite and > 0 (InputError)."""
    r = np.asarray(radius_um, dtype=float)
    if r.size == 0 or not np.all(np.isfinite(r) & (r > 0)):
        raise InputError("mie.radius_um", radius_um, "must be finite and > 0")
    return r


def _count(field: str, value: Any, minimum: int) -> int:
    """``value`` as an int after checking it is an integer ≥ ``minimum`` (InputError)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise InputError(field, value, f"must be an integer >= {minimum}")
    return int(value)


def size_parameter(radius_um: np.ndarray, wavelength_nm: float) -> np.ndarray:
    """Size parameter x = 2πr/λ of a sphere.

    Parameters
    ----------
    radius_um : array_like
        Sphere radii r (µm), finite and > 0, any shape.
    wavelength_nm : float
        Vacuum wavelength λ (nm), > 0.

    Returns
    -------
    numpy.ndarray
        x, dimensionless, the shape of ``radius_um``.

    Raises
    ------
    InputError
        If a radius or the wavelength is not finite and > 0.
    """
    return 2 * np.pi * _radii(radius_um) * 1e3 / positive("mie.wavelength_nm", wavelength_nm)


def mie_efficiencies(radius_um: np.ndarray, refractive_index: complex,
                     wavelength_nm: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Extinction and scattering efficiencies and asymmetry parameter of a sphere.

    Q = σ/(πr²) and g = ⟨cos θ⟩, vectorised over the radius.

    Parameters
    ----------
    radius_um : array_like
        Sphere radii r (µm), finite and > 0, any shape.
    refractive_index : complex
        m = n − iκ relative to air (n > 0; the sign of the imaginary part is ignored).
    wavelength_nm : float
        Vacuum wavelength λ (nm), > 0.

    Returns
    -------
    q_ext, q_sca : numpy.ndarray
        Q_ext and Q_sca, dimensionless, the shape of ``radius_um``.
    g : numpy.ndarray
        The asymmetry parameter, dimensionless, same shape.

    Raises
    ------
    InputError
        If a radius, the refractive index or the wavelength is out of its range.
    """
    q_ext, q_sca, _, g = miepython.efficiencies_mx(_index(refractive_index),
                                                   size_parameter(radius_um, wavelength_nm))
    return q_ext, q_sca, g


def mie_cross_sections(radius_um: np.ndarray, refractive_index: complex,
                       wavelength_nm: float) -> tuple[np.ndarray, np.ndarray]:
    """Extinction and scattering cross-sections σ = Q·πr² of a sphere, vectorised over the radius.

    Parameters
    ----------
    radius_um : array_like
        Sphere radii r (µm), finite and > 0, any shape.
    refractive_index : complex
        m = n − iκ relative to air (n > 0; the sign of the imaginary part is ignored).
    wavelength_nm : float
        Vacuum wavelength λ (nm), > 0.

    Returns
    -------
    sigma_ext, sigma_sca : numpy.ndarray
        σ_ext and σ_sca (m²), the shape of ``radius_um``.

    Raises
    ------
    InputError
        If a radius, the refractive index or the wavelength is out of its range.
    """
    q_ext, q_sca, _ = mie_efficiencies(radius_um, refractive_index, wavelength_nm)
    area = np.pi * (_radii(radius_um) * 1e-6) ** 2
    return q_ext * area, q_sca * area


def _angles(n_angles: int) -> np.ndarray:
    """Scattering angles in degrees, evenly spaced over [0, 180]."""
    return np.linspace(0.0, 180.0, _count("mie.n_angles", n_angles, 2))


def _matrix_elements(radius_um: float, m: complex, wavelength_nm: float, angles: np.ndarray) -> np.ndarray:
    """Phase-matrix elements P11, P12, P33, P34 of one sphere at the angles (degrees), sr⁻¹, shape (4, n).

    P11 = Φ = (|S₁|² + |S₂|²)/2, normalised to ∫Φ dω = 1 (miepython's ``norm="one"``), and, in the same
    units, P12 = (|S₂|² − |S₁|²)/2, P33 = Re(S₂S₁*) and P34 = Im(S₂S₁*) of miepython's amplitudes
    (Bohren & Huffman 1983, §4.4.4, Eq. 4.77: S11, S12, S33, S34).

    The sign of P34 is skyref's, that is Mitsuba's. miepython (m = n − iκ, fields ∝ exp(+iωt))
    returns the complex conjugates of Bohren & Huffman's amplitudes (m = n + iκ, exp(−iωt)): its
    Mie coefficients aₙ, bₙ are theirs and it conjugates the sums. Bohren & Huffman's frame is ours
    with e₂ = −e⊥ (their e⊥ × e∥ = e_r; our e₂ = d × e₁ = n), so their U is −U and their V,
    i(E∥E⊥* − E⊥E∥*) with exp(−iωt), is our V: both are > 0 for a field turning from e₂ toward e₁,
    clockwise seen looking toward the source, as Mitsuba's (its ``linear_retarder(π/2)``, fast axis
    e₁, turns U = 1 into V = −1, a field turning from e₁ toward e₂; its ``right_circular_polarizer``
    passes V > 0; Goldstein 2011 and Chipman et al. 2018). Flipping U flips the element that
    couples U and V: P34 = −S34(B&H) = −Im(S₂S₁*)(B&H) = Im(S₂S₁*)(miepython), which is also
    ``miepython.phase_matrix``'s [2, 3]. P34 only turns U into V and V into U: light that is
    unpolarised or linearly polarised (V = 0) gets the same I, Q, U in single scattering whatever its
    sign, so it does not touch the degree or angle of linear polarisation of single scattering.
    """
    x = float(size_parameter(radius_um, wavelength_nm))
    s1, s2 = miepython.S1_S2(m, x, np.cos(np.radians(angles)), norm="one")
    perpendicular, parallel = np.abs(s1) ** 2, np.abs(s2) ** 2
    cross = s2 * np.conj(s1)
    return np.stack([(perpendicular + parallel) / 2, (parallel - perpendicular) / 2, cross.real, cross.imag])


def _polarised_table(angles: np.ndarray, elements: np.ndarray) -> TabulatedPhase:
    """The ``TabulatedPhase`` of elements P11, P12, P33, P34 (shape (4, n), any common scale) at the angles.

    The ratios to P11 are clipped to [−1, 1] against rounding; 0 where P11 = 0.
    """
    p11 = elements[0]
    ratios = np.divide(elements[1:], p11, out=np.zeros_like(elements[1:]), where=p11 > 0)
    p12, p33, p34 = (tuple(np.clip(r, -1.0, 1.0)) for r in ratios)
    return TabulatedPhase(tuple(angles), tuple(p11), p12=p12, p33=p33, p34=p34)


def mie_phase(radius_um: float, refractive_index: complex, wavelength_nm: float,
              n_angles: int = 1801) -> TabulatedPhase:
    """Phase function and phase matrix of one sphere, tabulated.

    Φ = (|S₁|² + |S₂|²)/2 normalised to ∫Φ dω = 1, with the ratios P12/P11, P33/P11 and P34/P11 of
    its matrix (``TabulatedPhase.p12``, ``p33``, ``p34``; Bohren & Huffman 1983, §4.4.4, Eq. 4.77;
    the sign of P34 as in ``_matrix_elements``). A single sphere does not depolarise:
    P12² + P33² + P34² = P11² to rounding.

    Parameters
    ----------
    radius_um : float
        Sphere radius r (µm), > 0.
    refractive_index : complex
        m = n − iκ relative to air (n > 0; the sign of the imaginary part is ignored).
    wavelength_nm : float
        Vacuum wavelength λ (nm), > 0.
    n_angles : int
        Number of scattering angles, evenly spaced over 0–180°, ≥ 2.

    Returns
    -------
    TabulatedPhase
        Φ (sr⁻¹) at the angles, normalised to ∫Φ dω = 1, and the ratios (dimensionless) there.

    Raises
    ------
    InputError
        If the radius, ``n_angles``, the refractive index or the wavelength is out of its range.
    """
    angles = _angles(n_angles)
    elements = _matrix_elements(positive("mie.radius_um", radius_um), _index(refractive_index),
                                wavelength_nm, angles)
    return _polarised_table(angles, elements)


def _lognormal_nodes(median_radius_um: float, geometric_std: float,
                     n_radii: int) -> tuple[np.ndarray, np.ndarray]:
    """Radii and weights of the trapezoid rule for a lognormal number distribution.

    Radii in µm, weights summing to 1, for dN/d ln r ∝ exp(−z²/2), z = ln(r/r_m)/ln σg.

    The nodes span z ∈ [−5, 5 + 6 ln σg]: a weight n(r)·r^k peaks at z = k ln σg, and
    k runs from 0 (number) through 2 (large spheres, σ ∝ r²) to 6 (Rayleigh scattering,
    σ ∝ r⁶), so every such peak lies at least ``TAIL_DEVIATIONS`` standard deviations inside
    (k ≤ ``LARGEST_RADIUS_POWER``).
    """
    r_m = positive("mie.median_radius_um", median_radius_um)
    if finite("mie.geometric_std", geometric_std) <= 1:
        raise InputError("mie.geometric_std", geometric_std, "must be > 1")
    s = math.log(geometric_std)
    z = np.linspace(-TAIL_DEVIATIONS, TAIL_DEVIATIONS + LARGEST_RADIUS_POWER * s, _count("mie.n_radii", n_radii, 2))
    weights = np.exp(-0.5 * z * z)
    weights[[0, -1]] *= 0.5
    return r_m * np.exp(s * z), weights / weights.sum()


def lognormal_mie_cross_sections(median_radius_um: float, geometric_std: float,
                                 refractive_index: complex, wavelength_nm: float,
                                 n_radii: int = 1000) -> tuple[float, float]:
    """Extinction and scattering cross-sections averaged over a lognormal number distribution.

    The distribution has median radius r_m (µm) and geometric standard deviation σg > 1, so that
    β = N·σ̄ for N particles per m³. The rule on ``n_radii`` radii samples the resonance ripple
    of large spheres; if absorption is weak and σg broad, check that doubling ``n_radii``
    changes nothing that matters.

    Parameters
    ----------
    median_radius_um : float
        Median radius r_m (µm), > 0.
    geometric_std : float
        Geometric standard deviation σg, dimensionless, > 1.
    refractive_index : complex
        m = n − iκ relative to air (n > 0; the sign of the imaginary part is ignored).
    wavelength_nm : float
        Vacuum wavelength λ (nm), > 0.
    n_radii : int
        Radii of the trapezoid rule, ≥ 2.

    Returns
    -------
    sigma_ext, sigma_sca : float
        σ̄_ext and σ̄_sca (m²).

    Raises
    ------
    InputError
        If a parameter is out of its range.
    """
    radii, weights = _lognormal_nodes(median_radius_um, geometric_std, n_radii)
    ext, sca = mie_cross_sections(radii, refractive_index, wavelength_nm)
    return float(weights @ ext), float(weights @ sca)


def lognormal_mie_phase(median_radius_um: float, geometric_std: float, refractive_index: complex,
                        wavelength_nm: float, n_angles: int = 1801,
                        n_radii: int = 200) -> TabulatedPhase:
    """Phase function and phase matrix of a lognormal number distribution of spheres, tabulated.

    Median radius r_m in µm, geometric standard deviation σg > 1; each sphere is weighted by
    number × scattering cross-section: Φ̄(μ) = ∫n(r)σ_sca(r)Φ(μ; r)dr / ∫n(r)σ_sca(r)dr.
    Radii whose weight is below ``NEGLIGIBLE_WEIGHT`` (1e-9) of the largest are left out.
    The other elements P12, P33, P34 of each sphere (``mie_phase``) are averaged with the same
    weights, P̄ij = ∫n σ_sca Pij dr / ∫n σ_sca dr, and the table holds their ratios to P̄11
    (Hansen & Travis 1974, Space Sci. Rev. 16, 527, §2); the mixture depolarises:
    P̄12² + P̄33² + P̄34² ≤ P̄11².

    Each radius costs one Mie phase evaluation, so ``n_radii`` is kept modest. With
    the default, ⟨μ⟩ is within 1e-4 of a converged rule for r_m = 0.2 µm, σg = 1.6,
    m = 1.5 − 0.005i at 550 nm, but a broad distribution of non-absorbing spheres
    (r_m = 0.5 µm, σg = 2, m = 1.5) is off by 7e-3, from the unresolved resonance
    ripple: there, raise ``n_radii`` until ⟨μ⟩ settles.

    Parameters
    ----------
    median_radius_um : float
        Median radius r_m (µm), > 0.
    geometric_std : float
        Geometric standard deviation σg, dimensionless, > 1.
    refractive_index : complex
        m = n − iκ relative to air (n > 0; the sign of the imaginary part is ignored).
    wavelength_nm : float
        Vacuum wavelength λ (nm), > 0.
    n_angles : int
        Number of scattering angles, evenly spaced over 0–180°, ≥ 2.
    n_radii : int
        Radii of the trapezoid rule, ≥ 2.

    Returns
    -------
    TabulatedPhase
        Φ̄ (sr⁻¹) at the angles, normalised to ∫Φ̄ dω = 1, and the ratios P̄ij/P̄11 (dimensionless) there.

    Raises
    ------
    InputError
        If a parameter is out of its range.
    """
    m, angles = _index(refractive_index), _angles(n_angles)
    radii, weights = _lognormal_nodes(median_radius_um, geometric_std, n_radii)
    weights = weights * mie_cross_sections(radii, m, wavelength_nm)[1]
    keep = weights > NEGLIGIBLE_WEIGHT * weights.max()
    elements = sum(w * _matrix_elements(r, m, wavelength_nm, angles) for r, w in zip(radii[keep], weights[keep]))
    return _polarised_table(angles, elements)
