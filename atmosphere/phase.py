"""Phase functions: the angular distribution of singly scattered light.

Angle convention, used by every function here and by the Mitsuba plugins:
μ = cos θ, where θ is the scattering angle between the direction the light was
travelling before scattering and the direction it travels after. μ = +1 is
forward scattering (the light goes on undeflected), μ = −1 is back-scattering.
An asymmetry g > 0 means forward-peaked, as in Mitsuba's ``hg`` (whose ``wi``
points back along the incoming ray, so there μ = dot(−wi, wo)).

Every phase function Φ is per steradian and normalised over the sphere,
∫Φ dω = 2π∫Φ(μ) dμ = 1 (seed Eq. 10). Each one offers:

- ``phase(mu)``: Φ(μ), sr⁻¹, vectorised;
- ``phase.sample(u)``: (μ, pdf) from uniform u in [0, 1), a deterministic map
  with no rejection loop (so a Mitsuba plugin can mirror it); the azimuth is
  uniform and the pdf is per steradian;
- ``phase.pdf(mu)``: that pdf, sr⁻¹ (the pdf over μ alone is 2π times it);
- ``phase.mean_cosine``: ⟨μ⟩ = 2π∫Φ(μ) μ dμ;
- ``phase.to_dict()``: its TOML table, read back by ``phase_from_dict``.
"""

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Protocol

import numpy as np

from skyref.errors import InputError, finite, in_range, table, typed_from_dict


class PhaseFunction(Protocol):
    """What the renderer and the models need of a phase function (see the module docstring)."""

    def __call__(self, mu: np.ndarray) -> np.ndarray: ...

    def sample(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...

    def pdf(self, mu: np.ndarray) -> np.ndarray: ...

    @property
    def mean_cosine(self) -> float: ...

    def to_dict(self) -> dict[str, Any]: ...


def _array(x: np.ndarray) -> np.ndarray:
    return np.asarray(x, dtype=float)


def _asymmetry(g: Any) -> float:
    return in_range("phase.g", g, -1, 1, open_ends=True)


def _hg_value(g: float, mu: np.ndarray) -> np.ndarray:
    """Henyey–Greenstein Φ(μ) = (1−g²)/(4π(1+g²−2gμ)^{3/2}), sr⁻¹ (seed Eq. 18).

    The seed prints (1−g)² in the numerator, an erratum: (1−g²) is what makes
    ∫Φ dω = 1 (Henyey & Greenstein 1941, ApJ 93, 70)."""
    return (1 - g * g) / (4 * np.pi * (1 + g * g - 2 * g * _array(mu)) ** 1.5)


def _hg_cosine(g: float, u: np.ndarray) -> np.ndarray:
    """μ = F⁻¹(u) for Henyey–Greenstein, whose CDF over μ is
    F(μ) = (1−g²)/(2g)·[(1+g²−2gμ)^{−1/2} − (1+g)^{−1}].

    The textbook inverse μ = (1+g²−s²)/(2g), s = (1−g²)/(1+gξ), ξ = 2u−1, is 0/0
    at g = 0; the same expression expanded,
    μ = (ξ+g)/(1+gξ) + g(1−g²)(1−ξ²)/(2(1+gξ)²),
    is exact for every |g| < 1 and becomes the isotropic μ = ξ at g = 0
    (below, 1−ξ² is written 4u(1−u))."""
    u = _array(u)
    xi, d = 2 * u - 1, 1 + g * (2 * u - 1)
    return np.clip((xi + g) / d + 2 * g * (1 - g * g) * u * (1 - u) / (d * d), -1.0, 1.0)


@dataclass(frozen=True)
class IsotropicPhase:
    """Φ = 1/(4π) sr⁻¹: every direction alike."""

    def __call__(self, mu: np.ndarray) -> np.ndarray:
        return np.full(np.shape(mu), 1 / (4 * np.pi))

    def sample(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """μ = 2u − 1, exact; pdf = Φ."""
        mu = 2 * _array(u) - 1
        return mu, self(mu)

    def pdf(self, mu: np.ndarray) -> np.ndarray:
        return self(mu)

    @property
    def mean_cosine(self) -> float:
        return 0.0

    def to_dict(self) -> dict[str, Any]:
        return {"type": "isotropic"}


@dataclass(frozen=True)
class RayleighPhase:
    """Rayleigh scattering by molecules with depolarisation factor ρ ∈ [0, 0.5):

    Φ(μ) = 3/(16π)·(1+3γ+(1−γ)μ²)/(1+2γ), γ = ρ/(2−ρ), sr⁻¹
    (Chandrasekhar 1950, *Radiative Transfer* §18; Bucholtz 1995, Appl. Opt. 34(15)),
    which is the seed's 3/(16π)(1+μ²) (Eq. 17) at ρ = 0. Earth's air has ρ ≈ 0.03."""

    depolarisation: float = 0.0

    def __post_init__(self):
        rho = finite("phase.depolarisation", self.depolarisation)
        if not 0 <= rho < 0.5:
            raise InputError("phase.depolarisation", self.depolarisation, "must lie in [0, 0.5)")
        object.__setattr__(self, "depolarisation", rho)

    @property
    def gamma(self) -> float:
        """γ = ρ/(2−ρ), dimensionless (Chandrasekhar's depolarisation term)."""
        return self.depolarisation / (2 - self.depolarisation)

    def __call__(self, mu: np.ndarray) -> np.ndarray:
        gamma, mu = self.gamma, _array(mu)
        return 3 / (16 * np.pi) * (1 + 3 * gamma + (1 - gamma) * mu * mu) / (1 + 2 * gamma)

    def sample(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Exact inversion; pdf = Φ.

        With a = 1+3γ, b = 1−γ the CDF is F(μ) = 3/(8(1+2γ))·[a(μ+1) + b(μ³+1)/3];
        F(μ) = u is the depressed cubic μ³ + pμ + q = 0 with p = 3a/b > 0 and
        q = 1 + 3a/b − 8(1+2γ)u/b, whose one real root is
        μ = −2√(p/3)·sinh(⅓ arsinh(3q/(2p)·√(3/p)))  (hyperbolic form of Cardano's formula)."""
        gamma = self.gamma
        p = 3 * (1 + 3 * gamma) / (1 - gamma)
        q = 1 + p - 8 * (1 + 2 * gamma) * _array(u) / (1 - gamma)
        root = math.sqrt(p / 3)
        mu = np.clip(-2 * root * np.sinh(np.arcsinh(1.5 * q / (p * root)) / 3), -1.0, 1.0)
        return mu, self(mu)

    def pdf(self, mu: np.ndarray) -> np.ndarray:
        return self(mu)

    @property
    def mean_cosine(self) -> float:
        return 0.0

    def to_dict(self) -> dict[str, Any]:
        return {"type": "rayleigh", "depolarisation": self.depolarisation}


@dataclass(frozen=True)
class HenyeyGreenstein:
    """Henyey–Greenstein, Φ(μ) = (1−g²)/(4π(1+g²−2gμ)^{3/2}) sr⁻¹ with |g| < 1 (seed Eq. 18,
    with its (1−g)² erratum corrected to (1−g²)); g > 0 is forward-peaked."""

    g: float

    def __post_init__(self):
        object.__setattr__(self, "g", _asymmetry(self.g))

    def __call__(self, mu: np.ndarray) -> np.ndarray:
        return _hg_value(self.g, mu)

    def sample(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Exact inversion of the CDF; pdf = Φ."""
        mu = _hg_cosine(self.g, u)
        return mu, self(mu)

    def pdf(self, mu: np.ndarray) -> np.ndarray:
        return self(mu)

    @property
    def mean_cosine(self) -> float:
        return self.g

    def to_dict(self) -> dict[str, Any]:
        return {"type": "henyey_greenstein", "g": self.g}


@dataclass(frozen=True)
class CornetteShanks:
    """Cornette–Shanks, Φ(μ) = 3/(8π)·(1−g²)(1+μ²)/((2+g²)(1+g²−2gμ)^{3/2}) sr⁻¹, |g| < 1
    (Cornette & Shanks 1992, Appl. Opt. 31(16), 3152): a Henyey–Greenstein lobe times a
    Rayleigh-like (1+μ²), closer to Mie theory for small g. Its mean cosine is not g.

    Sampling draws μ from the Henyey–Greenstein lobe with the same g, so ``sample`` and
    ``pdf`` return the HG pdf, not Φ; the weight Φ/pdf = 3(1+μ²)/(2(2+g²)) ≤ 3/(2+g²)."""

    g: float

    def __post_init__(self):
        object.__setattr__(self, "g", _asymmetry(self.g))

    def __call__(self, mu: np.ndarray) -> np.ndarray:
        mu = _array(mu)
        return _hg_value(self.g, mu) * 1.5 * (1 + mu * mu) / (2 + self.g * self.g)

    def sample(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """μ from the HG lobe with the same g; returns the HG pdf."""
        mu = _hg_cosine(self.g, u)
        return mu, self.pdf(mu)

    def pdf(self, mu: np.ndarray) -> np.ndarray:
        return _hg_value(self.g, mu)

    @property
    def mean_cosine(self) -> float:
        """⟨μ⟩ = 3g(4+g²)/(5(2+g²)) (closed form of 2π∫Φ μ dμ)."""
        g = self.g
        return 3 * g * (4 + g * g) / (5 * (2 + g * g))

    def to_dict(self) -> dict[str, Any]:
        return {"type": "cornette_shanks", "g": self.g}


@dataclass(frozen=True)
class TabulatedPhase:
    """A measured or computed (e.g. Mie) phase function given at scattering angles.

    ``angles`` are in degrees, strictly increasing from 0 to 180; ``values`` (≥ 0, any
    scale) are Φ at those angles. Between the nodes Φ is linear in μ = cos θ. The
    values are rescaled at construction so that the exact integral of that
    piecewise-linear function is ∫Φ dω = 1 (a table already normalised to 1e-12 is
    kept as given, so ``to_dict`` → ``phase_from_dict`` gives back an equal table)."""

    angles: tuple[float, ...]
    values: tuple[float, ...]

    def __post_init__(self):
        angles, values = table("phase.angles", self.angles, "phase.values", self.values)
        if angles[0] != 0 or angles[-1] != 180:
            raise InputError("phase.angles", list(self.angles), "must run from 0 to 180 degrees")
        mu, phi = _nodes(angles, values)
        total = 2 * np.pi * float(np.sum(_segment_integrals(mu, phi)))
        if total <= 0:
            raise InputError("phase.values", list(self.values), "must not all be zero")
        if abs(total - 1) > 1e-12:
            values = tuple(v / total for v in values)
        object.__setattr__(self, "angles", angles)
        object.__setattr__(self, "values", values)

    @cached_property
    def _table(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Nodes μ_i (ascending), Φ_i (sr⁻¹) and the CDF over μ at the nodes."""
        mu, phi = _nodes(self.angles, self.values)
        cdf = np.concatenate([[0.0], np.cumsum(2 * np.pi * _segment_integrals(mu, phi))])
        return mu, phi, cdf

    def __call__(self, mu: np.ndarray) -> np.ndarray:
        nodes, phi, _ = self._table
        return np.interp(_array(mu), nodes, phi)

    def sample(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Exact inversion of the piecewise-quadratic CDF; pdf = Φ.

        In the segment holding the target mass s above its left node μ_i, the pdf
        over μ is a + c·x (a = 2πΦ_i, c its slope, x = μ − μ_i), so s = ax + cx²/2 and
        x = 2s/(a + √(a² + 2cs)), the root that stays finite as c → 0."""
        nodes, phi, cdf = self._table
        target = _array(u) * cdf[-1]
        i = np.clip(np.searchsorted(cdf, target, side="right") - 1, 0, len(nodes) - 2)
        width = nodes[i + 1] - nodes[i]
        a, c = 2 * np.pi * phi[i], 2 * np.pi * (phi[i + 1] - phi[i]) / width
        s = target - cdf[i]
        denominator = a + np.sqrt(np.maximum(a * a + 2 * c * s, 0.0))
        x = np.divide(2 * s, denominator, out=np.zeros_like(s), where=denominator > 0)
        mu = nodes[i] + np.clip(x, 0.0, width)
        return mu, self(mu)

    def pdf(self, mu: np.ndarray) -> np.ndarray:
        return self(mu)

    @property
    def mean_cosine(self) -> float:
        """⟨μ⟩ = 2π Σ h(Φ₀(2μ₀+μ₁) + Φ₁(μ₀+2μ₁))/6, exact, summed over the segments
        [μ₀, μ₁] of width h."""
        mu, phi, _ = self._table
        m0, m1, p0, p1 = mu[:-1], mu[1:], phi[:-1], phi[1:]
        return float(2 * np.pi * np.sum((m1 - m0) * (p0 * (2 * m0 + m1) + p1 * (m0 + 2 * m1)) / 6))

    def to_dict(self) -> dict[str, Any]:
        return {"type": "tabulated", "angles": list(self.angles), "values": list(self.values)}


def _nodes(angles: tuple[float, ...], values: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
    """μ = cos θ of the angles (degrees), ascending, and the values in that order."""
    return np.cos(np.radians(angles))[::-1], np.asarray(values, dtype=float)[::-1]


def _segment_integrals(mu: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """∫Φ dμ over each segment of a piecewise-linear Φ (trapezoid rule, exact)."""
    return np.diff(mu) * (phi[:-1] + phi[1:]) / 2


_PHASES = {"rayleigh": RayleighPhase, "henyey_greenstein": HenyeyGreenstein,
           "cornette_shanks": CornetteShanks, "isotropic": IsotropicPhase, "tabulated": TabulatedPhase}


def phase_from_dict(data: dict[str, Any], where: str = "phase") -> PhaseFunction:
    """Build a phase function from its TOML/JSON table, e.g. ``{"type": "henyey_greenstein", "g": 0.8}``;
    ``where`` is the table's path in error messages (``errors.typed_from_dict``)."""
    return typed_from_dict(data, _PHASES, where)
