"""The atmosphere's mixture phase function as a Mitsuba ``PhaseFunction``.

Light scattered at a point p of the atmosphere follows the mixture of the
constituents' phase functions weighted by their local share of the scattering
coefficient (Hoffman & Preetham 2002, Eq. 8 applied to the in-scattering integral, Eq. 14–16):

    Φ(λ, p, μ) = Σ_c w_c(λ, p) Φ_c(μ),   w_c(λ, p) = βsc,c(p, λ) / Σ_k βsc,k(p, λ),

summed over the scattering constituents (those with a phase function). The
weights change with altitude and wavelength, which is why Mitsuba's
``blendphase`` (one scalar weight) cannot express this.

Angle convention (``skyref.atmosphere.phase``): μ = cos θ = dot(−wi, wo), since
Mitsuba's ``mei.wi`` points back along the incoming ray; μ = +1 is forward.

- ``eval_pdf`` returns (Σ_c w_c(λ)Φ_c(μ), Σ_c w̄_c pdf_c(μ)): a spectrum and a
  scalar pdf (sr⁻¹), where w̄_c is w_c averaged over the channels (R, G, B, or
  the sampled wavelengths), so Σ_c w̄_c = 1.
- ``sample`` picks a constituent c with probability w̄_c (``sample1``), draws μ
  from it with ``sample2.x`` by the same inversions as the numpy phase functions
  (Cornette–Shanks through its Henyey–Greenstein lobe), the azimuth 2π·``sample2.y``
  around −wi, and returns ``(wo, value/pdf, pdf)`` with value and pdf of the
  whole mixture at wo (one-sample MIS over the components: the weight is bounded
  wherever the mixture pdf is), as Mitsuba 3.9's ``hg`` returns ``(wo, 1, pdf)``.

Where no constituent scatters (Σ_k βsc,k = 0 in a channel: e.g. above a layer
that ends, or where an exponential density underflows float32) the weights of
that channel are all 1/n, so the phase function stays normalised and samplable
(the medium's σs is zero there, so the choice never shows in a rendering). An
atmosphere without scattering constituents gets the isotropic phase function.

Mitsuba dictionary (the same two properties as the medium plugin's)::

    {"type": "skyref_atmosphere_phase",
     "atmosphere": atmosphere_property(atmosphere),   # JSON string
     "observer_altitude": 0.0}                        # m

``mei.p`` is a position in the observer-local frame (``jit_atmosphere``);
``mei.wavelengths`` (nm) matter in spectral variants. ``ctx`` is ignored, as Mitsuba's
``hg`` ignores it: a Python phase function cannot fill Mitsuba's per-component
flag list (only ``m_flags`` is bound), so ``component_count()`` is 0 and
``ctx.component`` has nothing to select.

Polarised variants (``llvm_ad_spectral_polarized``, for Mitsuba's stock integrators): the value and
the weight are Mueller matrices, the scalar ones times M̂ = L(α_out)·Ẑ·L(α_in)
(``polarisation.scattering_matrix``), Ẑ = Σ_c w_c F_c/Σ_c w_c Φ_c the mixture's phase matrix over its
phase function (the scattering-weighted sum of the constituents' ``PhaseFunction.matrix`` at the
point). They act as Mitsuba's BSDFs' do once ``to_world_mueller`` has them in world space: from
the Stokes frame ``mueller.stokes_basis(d_in)`` of the light arriving along d_in = −wo to
``stokes_basis(d_out)`` of the light scattered along d_out = ``mei.wi`` (toward the camera), so
L(α_in) turns the incident reference into the scattering plane and L(α_out) the plane into the
outgoing one (``polarisation.perpendicular`` is ``stokes_basis``). Mitsuba's own ``rayleigh`` is
unpolarised in every variant, so it offers no convention of its own to follow.

Python subclasses of ``mi.PhaseFunction`` belong to the variant that was current
when the class was created, so the class is made once per variant
(:func:`phase_class`); ``AtmospherePhase`` is looked up for the current variant.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import Callable

import drjit as dr
import mitsuba as mi
import numpy as np

from skyref.atmosphere.arrays import drjit_namespace
from skyref.atmosphere.atmosphere import Atmosphere
from skyref.atmosphere.phase import IsotropicPhase, PhaseFunction
from skyref.atmosphere.spectrum import RGB_WAVELENGTHS
from skyref.errors import InputError
from skyref.plugins.jit_atmosphere import TABLE_WAVELENGTHS, JitAtmosphere, atmosphere_property
from skyref.plugins.polarisation import mitsuba_mueller, perpendicular, scattering_matrix

#: The Mitsuba plugin name.
PLUGIN = "skyref_atmosphere_phase"


def phase_dict(atmosphere: Atmosphere, observer_altitude: float = 0.0) -> dict:
    """Mitsuba dictionary of the mixture phase function of an atmosphere.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    observer_altitude : float
        Observer altitude above the ground (m), ≥ 0.

    Returns
    -------
    dict
        ``{"type": "skyref_atmosphere_phase", "atmosphere": JSON string, "observer_altitude": m}``.
    """
    return {"type": PLUGIN, "atmosphere": atmosphere_property(atmosphere),
            "observer_altitude": float(observer_altitude)}


# ---------------------------------------------------------------------------
# One phase function in Dr.Jit: Φ(μ), its sampling pdf and the inversion μ(u)
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class JitLobe:
    """A phase function of ``skyref.atmosphere.phase`` in Dr.Jit (float32 in, float32 out).

    ``value(μ)`` is Φ(μ) and ``pdf(μ)`` the pdf of ``cosine`` (both sr⁻¹, per steradian
    of wo); ``cosine(u)`` maps u ∈ [0, 1) to μ exactly as the numpy ``sample(u)`` does.
    """

    value: Callable[[mi.Float], mi.Float]
    pdf: Callable[[mi.Float], mi.Float]
    cosine: Callable[[mi.Float], mi.Float]
    isotropic: bool = False


def jit_lobe(phase: PhaseFunction) -> JitLobe:
    """Dr.Jit form of a phase function of ``skyref.atmosphere.phase``.

    Its own kernels (``value``, ``sampling_pdf``, ``cosine``) in the Dr.Jit namespace, rounded to
    float32 (a ``TabulatedPhase`` computes in float64).

    Parameters
    ----------
    phase : PhaseFunction
        The phase function.

    Returns
    -------
    JitLobe
        Its value, pdf (sr⁻¹) and inversion u → μ in Dr.Jit.
    """
    xp = drjit_namespace()
    return JitLobe(lambda mu: mi.Float(phase.value(xp, mu)), lambda mu: mi.Float(phase.sampling_pdf(xp, mu)),
                   lambda u: mi.Float(phase.cosine(xp, u)), isotropic=phase.isotropic)


# ---------------------------------------------------------------------------
# The mixture
# ---------------------------------------------------------------------------

def channel_count() -> int:
    """Number of channels of the current variant's spectra (3 in RGB, 4 sampled wavelengths in spectral)."""
    return dr.size_v(mi.UnpolarizedSpectrum)


def channel_mean(spectrum: mi.UnpolarizedSpectrum) -> mi.Float:
    """Mean of a spectrum over its channels (R, G, B or the sampled wavelengths), per lane."""
    n = channel_count()
    return sum(spectrum[k] for k in range(n)) / n


def channel_of(spectrum: mi.UnpolarizedSpectrum, channel: mi.UInt32) -> mi.Float:
    """Component of a spectrum in each lane's channel.

    Parameters
    ----------
    spectrum : mi.UnpolarizedSpectrum
        The spectrum.
    channel : mi.UInt32
        Channel per lane, in [0, ``channel_count()``) (the last where past the end).

    Returns
    -------
    mi.Float
        spectrum[channel] per lane.
    """
    value = spectrum[channel_count() - 1]
    for k in range(channel_count() - 2, -1, -1):
        value = dr.select(channel == k, spectrum[k], value)
    return value


def _scatters(coefficient) -> bool:
    """Whether a scattering coefficient is non-zero at any wavelength of the spectral table or the rgb mode."""
    wavelengths = np.concatenate([TABLE_WAVELENGTHS, RGB_WAVELENGTHS])
    return bool(np.any(np.asarray(coefficient(wavelengths)) != 0))


def scattering_constituents(atmosphere: Atmosphere) -> list[int]:
    """Indices of an atmosphere's constituents that have a phase function.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.

    Returns
    -------
    list of int
        Indices into ``atmosphere.constituents``, ascending.

    Raises
    ------
    InputError
        If a constituent scatters without a phase function.
    """
    indices = []
    for i, c in enumerate(atmosphere.constituents):
        if c.phase is not None:
            indices.append(i)
        elif _scatters(c.scattering):
            raise InputError(f"constituents.{c.name}.phase", None, "a scattering constituent needs a phase function")
    return indices


class MixturePhase:
    """The variant-independent part of the plugin: the weights and the mixture in Dr.Jit."""

    def __init__(self, atmosphere: JitAtmosphere):
        self.atmosphere = atmosphere
        self.indices = scattering_constituents(atmosphere.atmosphere)
        constituents = atmosphere.atmosphere.constituents
        self.names = [constituents[i].name for i in self.indices]
        self.phases = [constituents[i].phase for i in self.indices] or [IsotropicPhase()]
        self.lobes = [jit_lobe(phase) for phase in self.phases]

    def weights(self, mei: mi.MediumInteraction3f) -> list[mi.UnpolarizedSpectrum]:
        """Lobe weights w_c(λ, p) = βsc,c/Σ_k βsc,k at a medium interaction.

        Parameters
        ----------
        mei : mi.MediumInteraction3f
            The interaction (``p`` in the observer-local frame, m; ``wavelengths``, nm).

        Returns
        -------
        list of mi.UnpolarizedSpectrum
            w_c for each lobe, dimensionless; 1/n where Σ_k βsc,k = 0.
        """
        return self.weights_of(self.atmosphere.scattering_coefficients(mei.p, mei.wavelengths), dr.width(mei.p))

    def weights_of(self, per_constituent: list[mi.UnpolarizedSpectrum], width: int) -> list[mi.UnpolarizedSpectrum]:
        """Lobe weights w_c from every constituent's local βsc.

        Parameters
        ----------
        per_constituent : list of mi.UnpolarizedSpectrum
            βsc,c of every constituent (m⁻¹, ``JitAtmosphere.scattering_coefficients``).
        width : int
            Number of lanes.

        Returns
        -------
        list of mi.UnpolarizedSpectrum
            w_c for each lobe, dimensionless; 1/n where Σ_k βsc,k = 0 (1 for the isotropic lobe of
            an atmosphere without scattering constituents).
        """
        n = len(self.lobes)
        if not self.indices:
            return [dr.full(mi.UnpolarizedSpectrum, 1.0, width)]
        betas = [per_constituent[i] for i in self.indices]
        total = sum(betas)
        positive = total > 0
        safe_total = dr.select(positive, total, 1.0)
        return [dr.select(positive, beta / safe_total, 1.0 / n) for beta in betas]

    def mixture(self, weights, mu: mi.Float) -> tuple[mi.UnpolarizedSpectrum, mi.Float]:
        """Mixture value and its sampling pdf at a cosine.

        Parameters
        ----------
        weights : list of mi.UnpolarizedSpectrum
            Lobe weights w_c (dimensionless).
        mu : mi.Float
            μ = cos θ, in [−1, 1] (+1 forward).

        Returns
        -------
        tuple of (mi.UnpolarizedSpectrum, mi.Float)
            (Σ_c w_c Φ_c(μ), Σ_c w̄_c pdf_c(μ)), sr⁻¹, w̄_c the channel mean of w_c.
        """
        value = sum(w * lobe.value(mu) for w, lobe in zip(weights, self.lobes))
        pdf = sum(channel_mean(w) * lobe.pdf(mu) for w, lobe in zip(weights, self.lobes))
        return mi.UnpolarizedSpectrum(value), mi.Float(pdf)

    def eval_pdf(self, mei, wo, active=True):
        """(value, pdf) at wo (sr⁻¹, module docstring), 0 where not ``active``."""
        weights = self.weights(mei)
        value, pdf = self.mixture(weights, dr.dot(-mei.wi, wo))
        return self.spectrum(weights, dr.select(active, value, 0.0), mei.wi, wo), dr.select(active, pdf, 0.0)

    def sample(self, mei, sample1, sample2, active=True):
        """(wo, value/pdf, pdf) drawn around the direction of travel −``mei.wi`` (``sample_direction``)."""
        weights = self.weights(mei)
        wo, weight, pdf = self.sample_direction(weights, -mei.wi, sample1, sample2, active)
        return wo, self.spectrum(weights, weight, mei.wi, wo), pdf

    def spectrum(self, weights, scalar: mi.UnpolarizedSpectrum, wi: mi.Vector3f, wo: mi.Vector3f):
        """A value or weight of the mixture as the variant's ``mi.Spectrum``.

        Parameters
        ----------
        weights : list of mi.UnpolarizedSpectrum
            Lobe weights w_c (dimensionless).
        scalar : mi.UnpolarizedSpectrum
            The unpolarised value (sr⁻¹) or weight (dimensionless).
        wi, wo : mi.Vector3f
            ``mei.wi`` (toward the camera) and the direction toward the light (unit vectors).

        Returns
        -------
        mi.Spectrum
            ``scalar`` (unpolarised variants), or ``scalar`` times M̂ = L(α_out)·Ẑ·L(α_in) from
            Mitsuba's Stokes frame of −wo to that of wi (polarised variants; module docstring).
        """
        if not mi.is_polarized:
            return scalar
        m = scattering_matrix(-wo, perpendicular(-wo), wi, perpendicular(wi), self.phases, weights)
        return mitsuba_mueller(tuple(scalar * x for x in m))

    def sample_direction(self, weights, forward: mi.Vector3f, sample1: mi.Float, sample2: mi.Point2f,
                         active=True) -> tuple[mi.Vector3f, mi.UnpolarizedSpectrum, mi.Float]:
        """Direction drawn from the mixture, the component with probability w̄_c (``sample_cosine``).

        Parameters
        ----------
        weights : list of mi.UnpolarizedSpectrum
            Lobe weights w_c (dimensionless).
        forward : mi.Vector3f
            Unit direction of travel (μ = +1).
        sample1 : mi.Float
            Uniform number that picks the component.
        sample2 : mi.Point2f
            Uniform numbers of μ (x) and the azimuth (y).
        active : mi.Bool
            Active lanes.

        Returns
        -------
        tuple of (mi.Vector3f, mi.UnpolarizedSpectrum, mi.Float)
            (wo, value/pdf (dimensionless), pdf (sr⁻¹)) of the whole mixture at wo; weight and pdf 0
            where not active or the pdf is 0.
        """
        mu = self.sample_cosine([channel_mean(w) for w in weights], sample1, sample2.x)
        wo = self.direction(forward, mu, sample2.y)
        value, pdf = self.mixture(weights, mu)
        ok = active & (pdf > 0)
        weight = dr.select(ok, value / dr.select(ok, pdf, 1.0), 0.0)
        return wo, weight, dr.select(ok, pdf, 0.0)

    def sample_channel(self, weights, forward: mi.Vector3f, channel: mi.UInt32, sample1: mi.Float,
                       sample2: mi.Point2f) -> tuple[mi.Vector3f, mi.UnpolarizedSpectrum, mi.UnpolarizedSpectrum]:
        """Direction drawn with the weights of each lane's ``channel``, with every channel's value and pdf.

        The one-sample spectral MIS of ``plugins.fast``: the pdf of channel λ is that of drawing wo as
        channel λ would.

        Parameters
        ----------
        weights : list of mi.UnpolarizedSpectrum
            Lobe weights w_c (dimensionless).
        forward : mi.Vector3f
            Unit direction of travel (μ = +1).
        channel : mi.UInt32
            Channel per lane whose weights draw wo.
        sample1 : mi.Float
            Uniform number that picks the component.
        sample2 : mi.Point2f
            Uniform numbers of μ (x) and the azimuth (y).

        Returns
        -------
        tuple of (mi.Vector3f, mi.UnpolarizedSpectrum, mi.UnpolarizedSpectrum)
            (wo, value Σ_c w_c(λ)Φ_c, pdf Σ_c w_c(λ) pdf_c of each channel λ), value and pdf sr⁻¹.
        """
        chosen = [channel_of(w, channel) for w in weights]
        mu = self.sample_cosine(chosen, sample1, sample2.x)
        return (self.direction(forward, mu, sample2.y),) + self.channel_values(weights, mu)

    def channel_values(self, weights, mu: mi.Float) -> tuple[mi.UnpolarizedSpectrum, mi.UnpolarizedSpectrum]:
        """Mixture value and pdf of each channel λ at a cosine.

        Parameters
        ----------
        weights : list of mi.UnpolarizedSpectrum
            Lobe weights w_c (dimensionless).
        mu : mi.Float
            μ = cos θ, in [−1, 1].

        Returns
        -------
        tuple of mi.UnpolarizedSpectrum
            (Σ_c w_c(λ)Φ_c(μ), Σ_c w_c(λ) pdf_c(μ)) per channel λ, sr⁻¹.
        """
        value = sum(w * lobe.value(mu) for w, lobe in zip(weights, self.lobes))
        pdf = sum(w * lobe.pdf(mu) for w, lobe in zip(weights, self.lobes))
        return mi.UnpolarizedSpectrum(value), mi.UnpolarizedSpectrum(pdf)

    def sample_cosine(self, probabilities: list[mi.Float], sample1: mi.Float, sample2: mi.Float) -> mi.Float:
        """Cosine μ drawn from the lobe c chosen with probability p_c.

        c is the first lobe with sample1 < Σ_{k≤c} p_k (the last one takes whatever rounding leaves over).

        Parameters
        ----------
        probabilities : list of mi.Float
            p_c of each lobe, summing to 1.
        sample1 : mi.Float
            Uniform number that picks the lobe.
        sample2 : mi.Float
            Uniform number of μ (the lobe's ``cosine``).

        Returns
        -------
        mi.Float
            μ, in [−1, 1].
        """
        mu = self.lobes[-1].cosine(sample2)
        cumulative = [mi.Float(0.0)]
        for p in probabilities[:-1]:
            cumulative.append(cumulative[-1] + p)
        for c in range(len(self.lobes) - 2, -1, -1):
            mu = dr.select(sample1 < cumulative[c + 1], self.lobes[c].cosine(sample2), mu)
        return mu

    @staticmethod
    def direction(forward: mi.Vector3f, mu: mi.Float, sample: mi.Float) -> mi.Vector3f:
        """Unit direction at cosine μ from ``forward``, at azimuth 2π·sample about it.

        Parameters
        ----------
        forward : mi.Vector3f
            Unit axis.
        mu : mi.Float
            Cosine of the angle to the axis, in [−1, 1].
        sample : mi.Float
            Uniform number in [0, 1) of the azimuth.

        Returns
        -------
        mi.Vector3f
            The unit direction.
        """
        sin_theta = dr.safe_sqrt(1 - mu * mu)
        sin_phi, cos_phi = dr.sincos(2 * dr.pi * sample)
        return mi.Frame3f(forward).to_world(mi.Vector3f(sin_theta * cos_phi, sin_theta * sin_phi, mu))


@cache
def _phase_class(variant: str) -> type:
    """Plugin class subclassing the current variant's ``mi.PhaseFunction``; ``variant`` keys the cache."""

    class AtmospherePhase(mi.PhaseFunction):
        """Mixture Σ_c w_c(λ, p)Φ_c(μ) of an atmosphere's phase functions (skyref_atmosphere_phase)."""

        def __init__(self, props: mi.Properties):
            mi.PhaseFunction.__init__(self, props)
            self.mixture = MixturePhase(JitAtmosphere.from_props(props))
            isotropic = all(lobe.isotropic for lobe in self.mixture.lobes)
            self.m_flags = mi.PhaseFunctionFlags.Isotropic if isotropic else mi.PhaseFunctionFlags.Anisotropic

        def weights(self, mei: mi.MediumInteraction3f) -> list[mi.UnpolarizedSpectrum]:
            """The local weights w_c(λ, p), one spectrum per scattering constituent."""
            return self.mixture.weights(mei)

        def eval_pdf(self, ctx, mei, wo, active=True):
            """(value, pdf) of the mixture at wo (sr⁻¹); ``ctx`` is ignored."""
            return self.mixture.eval_pdf(mei, wo, active)

        def sample(self, ctx, mei, sample1, sample2, active=True):
            """(wo, value/pdf, pdf) of the mixture; ``ctx`` is ignored."""
            return self.mixture.sample(mei, sample1, sample2, active)

        def to_string(self) -> str:
            """Mitsuba's description of the phase function."""
            atmosphere = self.mixture.atmosphere
            return (f"AtmospherePhase[atmosphere={atmosphere.atmosphere.name!r}, "
                    f"observer_altitude={atmosphere.observer_altitude}, constituents={self.mixture.names}]")

    return AtmospherePhase


def phase_class() -> type:
    """The ``AtmospherePhase`` class of Mitsuba's current variant."""
    return _phase_class(mi.variant())


def __getattr__(name: str) -> type:
    """``AtmospherePhase``: the class of Mitsuba's current variant."""
    if name == "AtmospherePhase":
        return phase_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def register_phase() -> None:
    """Register ``skyref_atmosphere_phase`` with Mitsuba's current variant; calling again is harmless.

    Call it after ``mi.set_variant`` and again after switching variants.
    """
    mi.register_phase(PLUGIN, phase_class())
