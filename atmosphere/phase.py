"""Phase functions: the angular distribution of singly scattered light.

Angle convention, used by every function here and by the Mitsuba plugins:
μ = cos θ, where θ is the scattering angle between the direction the light was
travelling before scattering and the direction it travels after. μ = +1 is
forward scattering (the light goes on undeflected), μ = −1 is back-scattering.
An asymmetry g > 0 means forward-peaked, as in Mitsuba's ``hg`` (whose ``wi``
points back along the incoming ray, so there μ = dot(−wi, wo)).

Every phase function Φ is per steradian and normalised over the sphere,
∫Φ dω = 2π∫Φ(μ) dμ = 1 (Hoffman & Preetham 2002, Eq. 10). Each one is a class, the single source for the
numpy API and the Mitsuba plugins (``skyref.plugins.phase``), with its kernels written once
against an array namespace ``xp`` (``skyref.atmosphere.arrays``: numpy or Dr.Jit):

- ``value(xp, mu)``: Φ(μ), sr⁻¹; ``phase(mu)`` is its numpy form;
- ``cosine(xp, u)``: μ from uniform u in [0, 1), a deterministic map with no rejection loop;
  the azimuth is uniform;
- ``sampling_pdf(xp, mu)``: the pdf of ``cosine``'s draws, sr⁻¹ (the pdf over μ alone is 2π
  times it): Φ unless the class samples another lobe;
- ``phase.sample(u)``: (μ, pdf) in numpy; ``phase.pdf(mu)``: that pdf;
- ``phase.mean_cosine``: ⟨μ⟩ = 2π∫Φ(μ) μ dμ; ``phase.isotropic``: Φ is the same everywhere;
  ``phase.lobe_asymmetry``: g of the Henyey–Greenstein lobe of its forward peak, or None;
- ``matrix(xp, mu)``: the phase matrix (``PhaseMatrix``: P11 = Φ, P12, P22, P33, P34, P44, sr⁻¹)
  that scatters Stokes vectors (``skyref.atmosphere.stokes`` for the frames): Rayleigh's own
  (Hansen & Travis 1974); for a phase function that defines no polarisation (Henyey–Greenstein,
  Cornette–Shanks, isotropic, a scalar table) Φ times the identity: it creates no polarisation and
  keeps the polarisation it is given, as a large sphere does at the small angles where a
  forward-peaked phase function scatters most of its light; a ``TabulatedPhase`` with the ratios
  ``p12``, ``p33``, ``p34`` (a Mie table, ``skyref.atmosphere.mie``) has a sphere's matrix;
- ``phase.to_dict()``: its TOML table, read back by ``phase_from_dict``.

A new phase function is one frozen dataclass subclassing ``PhaseFunction`` with its TOML type as
``kind`` (``class Foo(PhaseFunction, kind="foo")``): defining it registers it in ``PHASES``, so
the TOML loader and the plugins take it. ``TabulatedPhase`` looks its table up in float64 in
both namespaces (closely spaced forward nodes keep their spacing).
"""

import math
from dataclasses import asdict, dataclass
from functools import cached_property
from typing import Any, ClassVar, NamedTuple

import numpy as np

from skyref.atmosphere.arrays import NUMPY
from skyref.atmosphere.kinds import register_kind
from skyref.errors import InputError, finite, in_range, table, typed_from_dict

#: 1/(4π), sr⁻¹: the isotropic phase function.
INV_FOUR_PI = 1 / (4 * np.pi)

#: A table whose ∫Φ dω is this close to 1 is kept as given, not rescaled, so that ``to_dict`` →
#: ``phase_from_dict`` gives back an equal table (rescaling by 1 ± rounding would change its last bits).
NORMALISED_TOLERANCE = 1e-12

#: A table's polarisation ratios may pass their bounds, |ratio| ≤ 1 and P12² + P33² + P34² ≤ P11², by this
#: much (rounding in the amplitudes they were computed from).
POLARISATION_TOLERANCE = 1e-9

#: The ``TabulatedPhase`` fields of its polarisation ratios P12/P11, P33/P11, P34/P11.
POLARISATION_FIELDS = ("p12", "p33", "p34")

#: The phase function classes by TOML ``type``, filled by defining ``PhaseFunction`` subclasses.
PHASES: dict[str, type] = {}


def _array(x: np.ndarray) -> np.ndarray:
    """``x`` as a float64 numpy array."""
    return np.asarray(x, dtype=float)


class PhaseMatrix(NamedTuple):
    """The six independent elements (sr⁻¹) of a phase matrix, Stokes vectors referred to the scattering plane.

    The symmetry is that of randomly oriented, mirror-symmetric scatterers:
    F = [[P11, P12, 0, 0], [P12, P22, 0, 0], [0, 0, P33, P34], [0, 0, −P34, P44]] (Hansen & Travis
    1974, Space Sci. Rev. 16, 527, §2); P11 = Φ, so ∫P11 dω = 1. The Stokes reference vector
    of the incident and of the scattered light lies in the scattering plane (``skyref.atmosphere.stokes``).
    """

    p11: Any
    p12: Any
    p22: Any
    p33: Any
    p34: Any
    p44: Any


class PhaseFunction:
    """A phase function Φ(μ): the base class of every phase function (see the module docstring)."""

    #: The phase function's TOML ``type``.
    kind: ClassVar[str]

    def __init_subclass__(cls, kind: str, **kwargs):
        """Register the subclass in ``PHASES``.

        Parameters
        ----------
        kind : str
            Its TOML ``type``, unique among phase functions (TypeError otherwise).
        **kwargs
            Passed on to ``object.__init_subclass__``.
        """
        super().__init_subclass__(**kwargs)
        register_kind(PHASES, cls, kind, "phase function")

    def value(self, xp, mu):
        """Phase function Φ(μ), in the namespace ``xp``'s arrays.

        Parameters
        ----------
        xp : namespace
            Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
        mu : array
            Cosines μ of the scattering angle, in [−1, 1], an array of ``xp``.

        Returns
        -------
        array
            Φ(μ) (sr⁻¹), an array of ``xp`` of μ's shape.
        """
        raise NotImplementedError

    def cosine(self, xp, u):
        """Cosine μ drawn from uniform u in [0, 1), a deterministic map; the azimuth is uniform.

        Parameters
        ----------
        xp : namespace
            Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
        u : array
            Uniform numbers in [0, 1), an array of ``xp``.

        Returns
        -------
        array
            μ in [−1, 1], an array of ``xp`` of u's shape.
        """
        raise NotImplementedError

    def sampling_pdf(self, xp, mu):
        """Pdf of ``cosine``'s draws at μ: Φ, for a phase function sampled exactly.

        Parameters
        ----------
        xp : namespace
            Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
        mu : array
            Cosines μ of the scattering angle, in [−1, 1], an array of ``xp``.

        Returns
        -------
        array
            The pdf (sr⁻¹; over μ alone 2π times it), an array of ``xp`` of μ's shape.
        """
        return self.value(xp, mu)

    def __call__(self, mu: np.ndarray) -> np.ndarray:
        """Phase function Φ(μ) in numpy, float64.

        Parameters
        ----------
        mu : array_like
            Cosines μ of the scattering angle, in [−1, 1], any shape.

        Returns
        -------
        numpy.ndarray
            Φ(μ) (sr⁻¹), float64, the shape of ``mu``.
        """
        return self.value(NUMPY, _array(mu))

    def sample(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Cosines drawn from uniform numbers, with their pdf, in numpy (float64).

        Parameters
        ----------
        u : array_like
            Uniform numbers in [0, 1), any shape.

        Returns
        -------
        mu : numpy.ndarray
            μ in [−1, 1], the shape of ``u``.
        pdf : numpy.ndarray
            The pdf of the draw (sr⁻¹), ``pdf(mu)``.
        """
        mu = self.cosine(NUMPY, _array(u))
        return mu, self.pdf(mu)

    def pdf(self, mu: np.ndarray) -> np.ndarray:
        """Pdf of ``sample``'s draws at μ, in numpy (float64).

        Parameters
        ----------
        mu : array_like
            Cosines μ of the scattering angle, in [−1, 1], any shape.

        Returns
        -------
        numpy.ndarray
            The pdf (sr⁻¹; over μ alone 2π times it), the shape of ``mu``.
        """
        return self.sampling_pdf(NUMPY, _array(mu))

    def matrix(self, xp, mu) -> PhaseMatrix:
        """Phase matrix for a phase function that defines no polarisation: Φ times the identity.

        It creates no polarisation (P12 = 0) and keeps the polarisation it is given (P22 = P33 =
        P44 = P11, P34 = 0), as a large sphere does at the small scattering angles where a
        forward-peaked phase function scatters most of its light.

        Parameters
        ----------
        xp : namespace
            Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
        mu : array
            Cosines μ of the scattering angle, in [−1, 1], an array of ``xp``.

        Returns
        -------
        PhaseMatrix
            The elements (sr⁻¹), arrays of ``xp`` of μ's shape.
        """
        phi = self.value(xp, mu)
        zero = 0 * phi
        return PhaseMatrix(phi, zero, phi, phi, zero, phi)

    @property
    def mean_cosine(self) -> float:
        """Mean cosine ⟨μ⟩ = 2π∫Φ(μ) μ dμ, dimensionless."""
        raise NotImplementedError

    @property
    def isotropic(self) -> bool:
        """True where Φ is the same in every direction."""
        return False

    @property
    def lobe_asymmetry(self) -> float | None:
        """Asymmetry g of a Henyey–Greenstein lobe that follows Φ's forward peak, or None.

        The fast integrator draws directions toward the sun from that lobe; None where Φ has no
        such lobe.
        """
        return None

    def to_dict(self) -> dict[str, Any]:
        """The TOML table: the type and the fields (tuples as lists)."""
        fields = {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}
        return {"type": self.kind, **fields}


def _asymmetry(g: Any) -> float:
    """g as a float after checking it lies in (−1, 1) (InputError)."""
    return in_range("phase.g", g, -1, 1, open_ends=True)


def hg_value(xp, g: float, mu):
    """Henyey–Greenstein phase function Φ(μ) = (1−g²)/(4π t^{3/2}), t = 1+g²−2gμ (Hoffman & Preetham 2002, Eq. 18).

    t is written (1−g)² + 2g(1−μ): no cancellation near μ = 1, where Φ peaks.

    Hoffman & Preetham 2002, Eq. 18 prints (1−g)² in the numerator, an erratum: (1−g²) is what
    makes ∫Φ dω = 1 (Henyey & Greenstein 1941, ApJ 93, 70). g > 0 is forward-peaked, as in
    Mitsuba's ``hg``.

    Parameters
    ----------
    xp : namespace
        Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
    g : float
        Asymmetry, dimensionless, in (−1, 1); g > 0 is forward-peaked.
    mu : array
        Cosines μ of the scattering angle, in [−1, 1], an array of ``xp``.

    Returns
    -------
    array
        Φ(μ) (sr⁻¹), an array of ``xp`` of μ's shape.
    """
    t = (1 - g) ** 2 + 2 * g * (1 - mu)
    return INV_FOUR_PI * (1 - g * g) / (t * xp.sqrt(t))


def hg_cosine(xp, g: float, u):
    """Cosine μ = F⁻¹(u) drawn from the Henyey–Greenstein phase function.

    The CDF over μ is F(μ) = (1−g²)/(2g)·[(1+g²−2gμ)^{−1/2} − (1+g)^{−1}].
    The textbook inverse μ = (1+g²−s²)/(2g), s = (1−g²)/(1+gξ), ξ = 2u−1, is 0/0
    at g = 0; the same expression expanded,
    μ = (ξ+g)/(1+gξ) + g(1−g²)(1−ξ²)/(2(1+gξ)²),
    is exact for every |g| < 1 and becomes the isotropic μ = ξ at g = 0
    (below, 1−ξ² is written 4u(1−u)).

    Parameters
    ----------
    xp : namespace
        Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
    g : float
        Asymmetry, dimensionless, in (−1, 1); g > 0 is forward-peaked.
    u : array
        Uniform numbers in [0, 1), an array of ``xp``.

    Returns
    -------
    array
        μ in [−1, 1], an array of ``xp`` of u's shape.
    """
    xi = 2 * u - 1
    d = 1 + g * xi
    return xp.clip((xi + g) / d + 2 * g * (1 - g * g) * u * (1 - u) / (d * d), -1.0, 1.0)


@dataclass(frozen=True)
class RayleighPhase(PhaseFunction, kind="rayleigh"):
    """Rayleigh scattering by molecules with depolarisation factor ρ ∈ [0, 0.5).

    Φ(μ) = 3/(16π)·(1+3γ+(1−γ)μ²)/(1+2γ), γ = ρ/(2−ρ), sr⁻¹
    (Chandrasekhar 1950, *Radiative Transfer* §18; Bucholtz 1995, Appl. Opt. 34(15)),
    which is 3/(16π)(1+μ²) (Hoffman & Preetham 2002, Eq. 17) at ρ = 0. Earth's air has ρ ≈ 0.03.
    """

    depolarisation: float = 0.0

    def __post_init__(self):
        """Check that ρ is finite and in [0, 0.5) (InputError)."""
        rho = finite("phase.depolarisation", self.depolarisation)
        if not 0 <= rho < 0.5:
            raise InputError("phase.depolarisation", self.depolarisation, "must lie in [0, 0.5)")
        object.__setattr__(self, "depolarisation", rho)

    @property
    def gamma(self) -> float:
        """γ = ρ/(2−ρ), dimensionless (Chandrasekhar's depolarisation term)."""
        return self.depolarisation / (2 - self.depolarisation)

    def value(self, xp, mu):
        """Rayleigh phase function Φ(μ) = 3/(16π)·(1+3γ+(1−γ)μ²)/(1+2γ).

        Parameters
        ----------
        xp : namespace
            Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
        mu : array
            Cosines μ of the scattering angle, in [−1, 1], an array of ``xp``.

        Returns
        -------
        array
            Φ(μ) (sr⁻¹), an array of ``xp`` of μ's shape.
        """
        gamma = self.gamma
        return 3 / (16 * np.pi) * (1 + 3 * gamma + (1 - gamma) * mu * mu) / (1 + 2 * gamma)

    def cosine(self, xp, u):
        """Cosine μ drawn from Φ by exact inversion of its CDF.

        With a = 1+3γ, b = 1−γ the CDF is F(μ) = 3/(8(1+2γ))·[a(μ+1) + b(μ³+1)/3];
        F(μ) = u is the depressed cubic μ³ + pμ + q = 0 with p = 3a/b > 0 and
        q = 1 + 3a/b − 8(1+2γ)u/b, whose one real root is
        μ = −2√(p/3)·sinh(⅓ arsinh(3q/(2p)·√(3/p)))  (hyperbolic form of Cardano's formula).

        Parameters
        ----------
        xp : namespace
            Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
        u : array
            Uniform numbers in [0, 1), an array of ``xp``.

        Returns
        -------
        array
            μ in [−1, 1], an array of ``xp`` of u's shape.
        """
        gamma = self.gamma
        p = 3 * (1 + 3 * gamma) / (1 - gamma)
        q = 1 + p - 8 * (1 + 2 * gamma) * u / (1 - gamma)
        root = math.sqrt(p / 3)
        return xp.clip(-2 * root * xp.sinh(xp.asinh(1.5 * q / (p * root)) / 3), -1.0, 1.0)

    def matrix(self, xp, mu) -> PhaseMatrix:
        """Rayleigh's phase matrix with depolarisation ρ (Hansen & Travis 1974, Eq. 2.15, divided by 4π).

        With Δ = (1−ρ)/(1+ρ/2) and Δ' = (1−2ρ)/(1−ρ):
        P11 = [¾Δ(1+μ²) + 1 − Δ]/(4π) (= Φ), P12 = −¾Δ(1−μ²)/(4π), P22 = ¾Δ(1+μ²)/(4π),
        P33 = (3/2)Δμ/(4π), P44 = (3/2)ΔΔ'μ/(4π), P34 = 0. Unpolarised light scattered at 90° is
        polarised perpendicular to the scattering plane with degree −P12/P11 = (1−ρ)/(1+ρ).

        Parameters
        ----------
        xp : namespace
            Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
        mu : array
            Cosines μ of the scattering angle, in [−1, 1], an array of ``xp``.

        Returns
        -------
        PhaseMatrix
            The elements (sr⁻¹), arrays of ``xp`` of μ's shape.
        """
        rho = self.depolarisation
        delta = (1 - rho) / (1 + rho / 2)
        delta_prime = (1 - 2 * rho) / (1 - rho)
        scale = INV_FOUR_PI * 0.75 * delta
        p22 = scale * (1 + mu * mu)
        p33 = 2 * scale * mu
        return PhaseMatrix(p22 + INV_FOUR_PI * (1 - delta), -scale * (1 - mu * mu), p22, p33, 0 * mu,
                           delta_prime * p33)

    @property
    def mean_cosine(self) -> float:
        """0: Φ is even in μ."""
        return 0.0


@dataclass(frozen=True)
class HenyeyGreenstein(PhaseFunction, kind="henyey_greenstein"):
    """Henyey–Greenstein phase function Φ(μ) = (1−g²)/(4π(1+g²−2gμ)^{3/2}) sr⁻¹ with |g| < 1.

    Hoffman & Preetham 2002, Eq. 18, with its (1−g)² erratum corrected to (1−g²), the
    normalisation that makes ∫Φ dω = 1; g > 0 is forward-peaked, as in Mitsuba's ``hg``.
    """

    g: float

    def __post_init__(self):
        """Check that g lies in (−1, 1) (InputError)."""
        object.__setattr__(self, "g", _asymmetry(self.g))

    def value(self, xp, mu):
        """Henyey–Greenstein phase function Φ(μ) (``hg_value``).

        Parameters
        ----------
        xp : namespace
            Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
        mu : array
            Cosines μ of the scattering angle, in [−1, 1], an array of ``xp``.

        Returns
        -------
        array
            Φ(μ) (sr⁻¹), an array of ``xp`` of μ's shape.
        """
        return hg_value(xp, self.g, mu)

    def cosine(self, xp, u):
        """Cosine μ drawn from Φ by exact inversion of the CDF (``hg_cosine``).

        Parameters
        ----------
        xp : namespace
            Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
        u : array
            Uniform numbers in [0, 1), an array of ``xp``.

        Returns
        -------
        array
            μ in [−1, 1], an array of ``xp`` of u's shape.
        """
        return hg_cosine(xp, self.g, u)

    @property
    def mean_cosine(self) -> float:
        """g."""
        return self.g

    @property
    def isotropic(self) -> bool:
        """True where g = 0."""
        return self.g == 0

    @property
    def lobe_asymmetry(self) -> float:
        """g: Φ is itself the lobe."""
        return self.g


@dataclass(frozen=True)
class CornetteShanks(PhaseFunction, kind="cornette_shanks"):
    """Cornette–Shanks phase function Φ(μ) = 3/(8π)·(1−g²)(1+μ²)/((2+g²)(1+g²−2gμ)^{3/2}) sr⁻¹, |g| < 1.

    Cornette & Shanks 1992, Appl. Opt. 31(16), 3152: a Henyey–Greenstein lobe times a
    Rayleigh-like (1+μ²), closer to Mie theory for small g. Its mean cosine is not g.

    Sampling draws μ from the Henyey–Greenstein lobe with the same g, so ``sample`` and
    ``pdf`` return the HG pdf, not Φ; the weight Φ/pdf = 3(1+μ²)/(2(2+g²)) ≤ 3/(2+g²).
    """

    g: float

    def __post_init__(self):
        """Check that g lies in (−1, 1) (InputError)."""
        object.__setattr__(self, "g", _asymmetry(self.g))

    def value(self, xp, mu):
        """Cornette–Shanks phase function Φ(μ) = HG(g, μ)·3(1+μ²)/(2(2+g²)).

        Parameters
        ----------
        xp : namespace
            Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
        mu : array
            Cosines μ of the scattering angle, in [−1, 1], an array of ``xp``.

        Returns
        -------
        array
            Φ(μ) (sr⁻¹), an array of ``xp`` of μ's shape.
        """
        return hg_value(xp, self.g, mu) * (1.5 / (2 + self.g * self.g)) * (1 + mu * mu)

    def cosine(self, xp, u):
        """Cosine μ drawn from the HG lobe with the same g (``hg_cosine``), not from Φ.

        Parameters
        ----------
        xp : namespace
            Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
        u : array
            Uniform numbers in [0, 1), an array of ``xp``.

        Returns
        -------
        array
            μ in [−1, 1], an array of ``xp`` of u's shape.
        """
        return hg_cosine(xp, self.g, u)

    def sampling_pdf(self, xp, mu):
        """Pdf of ``cosine``'s draws: the HG lobe's, ``hg_value(xp, g, mu)``.

        Parameters
        ----------
        xp : namespace
            Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
        mu : array
            Cosines μ of the scattering angle, in [−1, 1], an array of ``xp``.

        Returns
        -------
        array
            The pdf (sr⁻¹; over μ alone 2π times it), an array of ``xp`` of μ's shape.
        """
        return hg_value(xp, self.g, mu)

    @property
    def mean_cosine(self) -> float:
        """⟨μ⟩ = 3g(4+g²)/(5(2+g²)) (closed form of 2π∫Φ μ dμ)."""
        g = self.g
        return 3 * g * (4 + g * g) / (5 * (2 + g * g))

    @property
    def lobe_asymmetry(self) -> float:
        """g: Φ is its HG lobe times 3(1+μ²)/(2(2+g²))."""
        return self.g


@dataclass(frozen=True)
class IsotropicPhase(PhaseFunction, kind="isotropic"):
    """Φ = 1/(4π) sr⁻¹: every direction alike."""

    def value(self, xp, mu):
        """Isotropic phase function Φ(μ) = 1/(4π).

        Parameters
        ----------
        xp : namespace
            Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
        mu : array
            Cosines μ of the scattering angle, in [−1, 1], an array of ``xp``.

        Returns
        -------
        array
            Φ(μ) (sr⁻¹), an array of ``xp`` of μ's shape.
        """
        return xp.full(mu, INV_FOUR_PI)

    def cosine(self, xp, u):
        """Cosine μ = 2u − 1, exact.

        Parameters
        ----------
        xp : namespace
            Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
        u : array
            Uniform numbers in [0, 1), an array of ``xp``.

        Returns
        -------
        array
            μ in [−1, 1], an array of ``xp`` of u's shape.
        """
        return 2 * u - 1

    @property
    def mean_cosine(self) -> float:
        """0."""
        return 0.0

    @property
    def isotropic(self) -> bool:
        """True."""
        return True


@dataclass(frozen=True)
class TabulatedPhase(PhaseFunction, kind="tabulated"):
    """A measured or computed (e.g. Mie) phase function given at scattering angles, optionally polarising.

    ``angles`` are in degrees, strictly increasing from 0 to 180; ``values`` (≥ 0, any
    scale) are Φ at those angles. Between the nodes Φ is linear in μ = cos θ. The
    values are rescaled at construction so that the exact integral of that
    piecewise-linear function is ∫Φ dω = 1 (a table already normalised to
    ``NORMALISED_TOLERANCE`` is kept as given, so ``to_dict`` → ``phase_from_dict`` gives
    back an equal table).

    ``p12``, ``p33`` and ``p34``, given together or not at all, are the ratios P12/P11, P33/P11
    and P34/P11 (dimensionless) at the same angles of a scatterer with the symmetry of a sphere,
    P22 = P11 and P44 = P33 (Bohren & Huffman 1983, *Absorption and Scattering of Light by Small
    Particles*, §4.4.4, Eq. 4.77; the frame of ``PhaseMatrix``). Each lies in [−1, 1] and
    (P12² + P33² + P34²)/P11² ≤ 1 (Hovenier, van der Mee & Domke 2004, §2.7), both to
    ``POLARISATION_TOLERANCE``; equality is a single sphere, less a mixture. The ratios are linear
    in μ between the nodes, so the inequality holds there too (the unit ball is convex). Without
    them (None) the matrix is Φ times the identity (``PhaseFunction.matrix``).
    """

    angles: tuple[float, ...]
    values: tuple[float, ...]
    p12: tuple[float, ...] | None = None
    p33: tuple[float, ...] | None = None
    p34: tuple[float, ...] | None = None

    def __post_init__(self):
        """Check the table and its ratios (InputError) and normalise it to ∫Φ dω = 1."""
        angles, values = table("phase.angles", self.angles, "phase.values", self.values)
        if angles[0] != 0 or angles[-1] != 180:
            raise InputError("phase.angles", list(self.angles), "must run from 0 to 180 degrees")
        mu, phi = _nodes(angles, values)
        total = 2 * np.pi * float(np.sum(_segment_integrals(mu, phi)))
        if total <= 0:
            raise InputError("phase.values", list(self.values), "must not all be zero")
        if abs(total - 1) > NORMALISED_TOLERANCE:
            values = tuple(v / total for v in values)
        object.__setattr__(self, "angles", angles)
        object.__setattr__(self, "values", values)
        for name, ratios in zip(POLARISATION_FIELDS, _ratio_tables(self.p12, self.p33, self.p34, angles)):
            object.__setattr__(self, name, ratios)

    @cached_property
    def _table(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Nodes μ_i (ascending), Φ_i (sr⁻¹) and the CDF over μ at the nodes."""
        mu, phi = _nodes(self.angles, self.values)
        cdf = np.concatenate([[0.0], np.cumsum(2 * np.pi * _segment_integrals(mu, phi))])
        return mu, phi, cdf

    @cached_property
    def _ratios(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """P12/P11, P33/P11 and P34/P11 at the nodes μ_i (ascending), or None without them."""
        if self.p12 is None:
            return None
        return tuple(np.asarray(r, dtype=float)[::-1] for r in (self.p12, self.p33, self.p34))

    @property
    def polarising(self) -> bool:
        """True where the table has the ratios ``p12``, ``p33``, ``p34``."""
        return self.p12 is not None

    def _segment(self, xp, mu):
        """Index i of the node interval holding μ and the fraction t ∈ [0, 1] of the way across it."""
        nodes = self._table[0]
        x = xp.clip(xp.wide(mu), -1.0, 1.0)
        i = xp.interval(nodes, x)
        m0, m1 = xp.lookup(nodes, i), xp.lookup(nodes, i + 1)
        return i, xp.clip((x - m0) / (m1 - m0), 0.0, 1.0)

    @staticmethod
    def _linear(xp, column: np.ndarray, i, t):
        """The column's values linear between the nodes i and i + 1, at the fraction t."""
        y0, y1 = xp.lookup(column, i), xp.lookup(column, i + 1)
        return y0 + t * (y1 - y0)

    def value(self, xp, mu):
        """Tabulated phase function Φ(μ), linear in μ between the nodes.

        The nodes are looked up and interpolated in float64 in either namespace, so that closely
        spaced forward nodes (cos θ ≈ 1) keep their spacing.

        Parameters
        ----------
        xp : namespace
            Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
        mu : array
            Cosines μ of the scattering angle, in [−1, 1], an array of ``xp``.

        Returns
        -------
        array
            Φ(μ) (sr⁻¹), a float64 array of ``xp`` of μ's shape.
        """
        i, t = self._segment(xp, mu)
        return self._linear(xp, self._table[1], i, t)

    def matrix(self, xp, mu) -> PhaseMatrix:
        """Phase matrix of the table: Φ times the ratios, each linear in μ between the nodes.

        P11 = P22 = Φ, P12 = Φ·(P12/P11), P33 = P44 = Φ·(P33/P11), P34 = Φ·(P34/P11) (the
        symmetry of a sphere: Bohren & Huffman 1983, §4.4.4), with Φ from ``value`` and the ratios
        interpolated like it, in float64 in either namespace. Without ratios, Φ times the identity
        (``PhaseFunction.matrix``).

        Parameters
        ----------
        xp : namespace
            Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
        mu : array
            Cosines μ of the scattering angle, in [−1, 1], an array of ``xp``.

        Returns
        -------
        PhaseMatrix
            The elements (sr⁻¹), float64 arrays of ``xp`` of μ's shape.
        """
        if self._ratios is None:
            return super().matrix(xp, mu)
        i, t = self._segment(xp, mu)
        phi = self._linear(xp, self._table[1], i, t)
        p12, p33, p34 = (phi * self._linear(xp, ratio, i, t) for ratio in self._ratios)
        return PhaseMatrix(phi, p12, phi, p33, p34, p33)

    def cosine(self, xp, u):
        """Cosine μ drawn by exact inversion of the piecewise-quadratic CDF.

        In the segment holding the target mass s above its left node μ_i, the pdf
        over μ is a + c·x (a = 2πΦ_i, c its slope, x = μ − μ_i), so s = ax + cx²/2 and
        x = 2s/(a + √(a² + 2cs)), the root that stays finite as c → 0 (float64 in either namespace).

        Parameters
        ----------
        xp : namespace
            Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
        u : array
            Uniform numbers in [0, 1), an array of ``xp``.

        Returns
        -------
        array
            μ in [−1, 1], a float64 array of ``xp`` of u's shape.
        """
        nodes, phi, cdf = self._table
        target = xp.wide(u) * float(cdf[-1])
        i = xp.interval(cdf, target)
        m0, m1 = xp.lookup(nodes, i), xp.lookup(nodes, i + 1)
        p0, p1 = xp.lookup(phi, i), xp.lookup(phi, i + 1)
        width = m1 - m0
        a, c = 2 * np.pi * p0, 2 * np.pi * (p1 - p0) / width
        s = target - xp.lookup(cdf, i)
        denominator = a + xp.sqrt(xp.maximum(a * a + 2 * c * s, 0.0))
        x = xp.where(denominator > 0, 2 * s / xp.where(denominator > 0, denominator, 1.0), 0.0)
        return m0 + xp.clip(x, 0.0, width)

    @property
    def mean_cosine(self) -> float:
        """Mean cosine ⟨μ⟩ of the piecewise-linear Φ, exact.

        ⟨μ⟩ = 2π Σ h(Φ₀(2μ₀+μ₁) + Φ₁(μ₀+2μ₁))/6, summed over the segments [μ₀, μ₁] of width h.
        """
        mu, phi, _ = self._table
        m0, m1, p0, p1 = mu[:-1], mu[1:], phi[:-1], phi[1:]
        return float(2 * np.pi * np.sum((m1 - m0) * (p0 * (2 * m0 + m1) + p1 * (m0 + 2 * m1)) / 6))

    def to_dict(self) -> dict[str, Any]:
        """The TOML table: the type, the angles and values, and the ratios where given (TOML has no null)."""
        return {k: v for k, v in super().to_dict().items() if v is not None}


def _ratio_tables(p12: Any, p33: Any, p34: Any, angles: tuple[float, ...]) -> tuple[tuple[float, ...] | None, ...]:
    """The ratios P12/P11, P33/P11, P34/P11 as float tuples, one per angle, checked (InputError), or all None.

    All three or none; each finite, of one value per angle, in [−1, 1]; their squares summing to at
    most 1; both bounds to ``POLARISATION_TOLERANCE``.
    """
    given = [name for name, r in zip(POLARISATION_FIELDS, (p12, p33, p34)) if r is not None]
    if not given:
        return None, None, None
    if len(given) < 3:
        missing = next(name for name in POLARISATION_FIELDS if name not in given)
        raise InputError(f"phase.{missing}", None, "must be given with the other ratios (p12, p33, p34: all or none)")
    n, checked = len(angles), []
    for name, ratios in zip(POLARISATION_FIELDS, (p12, p33, p34)):
        field = f"phase.{name}"
        if isinstance(ratios, str | bytes) or not hasattr(ratios, "__len__"):
            raise InputError(field, ratios, "must be a list of numbers, one per angle")
        r = tuple(finite(field, x) for x in ratios)
        if len(r) != n:
            raise InputError(field, list(ratios), f"needs one value per angle ({n})")
        outside = [k for k, x in enumerate(r) if abs(x) > 1 + POLARISATION_TOLERANCE]
        if outside:
            k = outside[0]
            raise InputError(field, r[k], f"at {angles[k]!r} degrees: must lie in [-1, 1] (a ratio to P11)")
        checked.append(r)
    squares = np.sum(np.square(checked), axis=0)
    if np.any(squares > 1 + POLARISATION_TOLERANCE):
        k = int(np.argmax(squares))
        raise InputError("phase.p12", checked[0][k], f"with p33 = {checked[1][k]!r} and p34 = {checked[2][k]!r} at "
                         f"{angles[k]!r} degrees, p12² + p33² + p34² = {squares[k]:.9g} must not exceed 1")
    return tuple(checked)


def _nodes(angles: tuple[float, ...], values: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
    """μ = cos θ of the angles (degrees), ascending, and the values in that order."""
    return np.cos(np.radians(angles))[::-1], np.asarray(values, dtype=float)[::-1]


def _segment_integrals(mu: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """∫Φ dμ over each segment of a piecewise-linear Φ (trapezoid rule, exact)."""
    return np.diff(mu) * (phi[:-1] + phi[1:]) / 2


def phase_from_dict(data: dict[str, Any], where: str = "phase") -> PhaseFunction:
    """Phase function built from its TOML/JSON table, dispatching on ``type`` (``PHASES``).

    Parameters
    ----------
    data : dict
        The table, e.g. ``{"type": "henyey_greenstein", "g": 0.8}``.
    where : str
        The table's path in error messages (``errors.typed_from_dict``).

    Returns
    -------
    PhaseFunction
        The phase function.

    Raises
    ------
    InputError
        If the type is unknown or a field is missing, unknown or invalid.
    """
    return typed_from_dict(data, PHASES, where)
