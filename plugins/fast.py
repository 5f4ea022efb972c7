"""A fast path tracer for optically thin spherical atmospheres: plugin ``skyref_fast``.

Estimator (Lambertian ground)
-----------------------------
Geometry is float64 and planet-centred: a point is q = p − c (c the planet centre of
the observer frame), and a ray (q, d) is described as the numpy physics describes it, by the
altitude h0 = |q| − R_g of its start and the cosine μ = q·d/|q| of its zenith angle there:
radii, crossings and segments come from the kernels of ``skyref.atmosphere.planet``
(``radius_after``, ``line_crossings``, ``air_segment``, ``ground_hit``), the same code the numpy
optical depth and the models run, here in Dr.Jit's float64. Each segment is the part of the ray
inside the top sphere, ended by the ground sphere if it hits it (the Mitsuba ground mesh and top
sphere are never intersected).

Every segment [0, L] is cut at t* and where it crosses the altitude levels (each density
profile's ``levels``: its breakpoints, and for an exponential one a level every 6 scale
heights): inside a piece the altitude is monotone and no density has a kink. Optical depth
τ_λ is integrated piece by piece by ``NODES``-point Gauss–Legendre (error bound tested in
``tests/plugins/test_fast.py`` against ``skyref.atmosphere.optical_depth``).

Collision forcing ("always scatter"). The radiance along a segment with a black end is
L(0, −d) = ∫_0^L T(0,t) σs(t) L_s(t) dt, L_s = ∫Φ L_in = L_sun + L_more: the sun's light
scattered once at t (next-event estimation, below) and everything else. The two parts are
estimated with two distance samples on the same segment (``FastCore.collide``), each unbiased:

- the **sun's collision** t₁ ~ p₁ carries the next-event estimate T σs Φ T_sun E / p₁(t₁), with
  p₁ = (1 − α)·lit + α·mean_λ optical_λ (α = ``DEFENSIVE``; α = 1 where no point of the segment is
  lit). *lit* follows the channel mean of ℓ_λ·T_λ, ℓ = Σ_c σs,c Φ_c(d·s) T̃_sun V (the air's sunlight
  scattered along the ray), T̃_sun from a table of the columns of air toward the sun
  (``plugins.sun_columns``; used for the proposal only, never in an estimate), V = 0 in the planet's
  shadow, whose boundary crossings (the shadow cylinder of radius R behind the planet) are extra
  piece ends, so twilight samples land in the sunlit air. *optical_λ* is the optical-depth
  proposal of channel λ (``plugins.distance.OpticalDepth``), the defensive part: its weight is
  bounded by the single-scattering albedo where an exponential fit of a thick piece can be off by
  orders of magnitude.
- the **next collision** t₂, where the path goes on and estimates L_more recursively, is drawn
  from the scattering-depth proposal of a hero channel h (σ̃s e^{−τ̃s} on the pieces, with the exact
  Δτs of each piece; weight T_λσs,λ/p_h ≤ e^{−τ_abs}, never above 1).

Spectral MIS over the whole path: h is drawn uniformly once per path and every distance and
direction of the path is drawn with channel h's proposals; ρ_λ = Π_events p_λ/p_h (the path pdf
of channel λ relative to the hero's) is tracked, and every contribution is weighted by
throughput_λ/mean_k ρ_k = f_λ/((1/n)Σ_k p_k(path)), the one-sample balance heuristic over the n
channels' techniques (Veach 1997 §9.2; the hero-wavelength MIS of Wilkie et al. 2014): a channel's
weight stays within n times its own single-channel weight, so chromatic extinction (blue against
red in haze) cannot compound over the orders. The sun collision's pdf is the same for every
channel (channel means), so it enters no ρ.

Each pdf is exact for the way its samples are drawn (``plugins.distance``), and T_λ(0,t) at a
sample comes from the exact piece-end depths plus a Gauss–Legendre of the partial piece, so the
estimator is unbiased whatever the fits' quality.

L_s(t) = ∫Φ L_in: next-event estimation to the (delta, directional) sun adds
Φ(d·s)·T_sun·E at the sun's collision, T_sun by the same quadrature along s to the top and 0 if the
sun ray hits the ground sphere (float64 test); at the next collision a direction is drawn from the
mixture phase function with the hero's weights (``phase.MixturePhase.sample_channel``: constituent c
with probability w_c(h)) or, with probability ``SUN_LOBE_SHARE``, from a Henyey–Greenstein lobe
about the sun (``sun_lobe``: the aerosol's forward peak as seen from the next vertex), one-sample
MIS of the two with the balance heuristic (every channel's pdf is (1 − β)·Σ_c w_c(λ)pdf_c + β·HG);
the path continues with the next segment, up to ``max_depth`` (Mitsuba's convention: 2 is single
scattering) with Russian roulette from ``rr_depth`` (survival min(max W/``ROULETTE_THROUGHPUT``,
``MAX_SURVIVAL``) of the MIS-weighted throughput W, the path's weight divided by it: unbiased). A ray
that misses the atmosphere adds nothing (the sun disk is a delta, never seen).

Splitting (``split`` K, default ``split_count``): the camera segment's next collision x₁ (or its
ground point, where it took the ground branch; not a scene shape's) starts K continuations instead
of one, each drawn afresh from x₁ (direction, then the rest of the path) with the path's throughput
at x₁ divided by K, one after the other in the same lane; the camera segment's sun estimate is
counted once. The average of K independent, identically distributed estimates of
L_more(x₁) is unbiased. Russian roulette compares K·W, the throughput the path would have without
the split, so a continuation is ended no sooner than an unsplit path would be. Forced collisions
give every path about ``rr_depth`` segments whatever it carries, so a continuation costs about as
much as a path; K spends a clear Earth sample's time on atmospheres whose segments are cheap, where
light scattered more than once carries most of the radiance and most of its variance (Mars's dust).

``proposal`` "density" (integrator name ``fast-density``) is the simpler estimator, kept for
comparison (``benchmarks/efficiency.py``): one collision serves both parts, drawn from an exponential
fit of the channel mean of σs·T between the piece ends, no shadow cuts, no sun lobe, and the
channel-mean phase mixture (every channel's pdf the same, so no ρ).

Ground (``ground_albedo`` a, default 0): a segment that ends on the ground sphere has
L(0, −d) = ∫_0^L T σs L_s dt + T(L)·L_ground. With a > 0 one branch is drawn: the medium (both
collisions) with probability q = clip(1 − T̄(L), ``MEDIUM_FLOOR``, ``MEDIUM_CEILING``) (q = 0 where the
medium cannot be sampled), their weights divided by q, else the ground with weight T_λ(L)/(1 − q):
unbiased per channel. At the ground point (moved to ``GROUND_OFFSET`` above the sphere along the
exact normal, float64) NEE adds a/π·max(n·s, 0)·T_sun·E and the path goes on
in a cosine-weighted direction about n (float64 frame), throughput × a; the ground event
counts as one interaction for ``max_depth``. With a = 0 the estimator and its random
stream are the black-ground ones.

Scene shapes (any Mitsuba geometry with a BSDF inside the atmosphere, in the observer
frame; the scene holds no top sphere or ground mesh for this integrator): each segment is
first traced against them in float32 (``scene.ray_intersect``, accurate near the observer
where such geometry lives) and ends at the first hit if it comes before the atmosphere's
end; the hit is a surface event like the ground's (the same branch probabilities), with
NEE f_s·cos·T_sun·E (``bsdf.eval``) and a ``bsdf.sample`` continuation. Every NEE is
shadowed by the shapes (``scene.ray_test`` toward the sun), so shapes cast shadows on the
ground, the air and each other. Emitters other than the sun are ignored.

Polarisation (``polarized`` true; a polarised ``Case``): the same paths, random numbers and scalar
weights, with each contribution multiplied by the Stokes vector it carries to the camera
(``plugins.polarisation``, the conventions of ``atmosphere.stokes``). At every scattering vertex the
path's normalised Mueller product P = M̂₁M̂₂… takes M̂ = L(α)·Ẑ, Ẑ = Σ_c βsc,c F_c/Σ_c βsc,c Φ_c the
mixture's phase matrix over the phase function the scalar estimator samples and weighs with (so
Ẑ₀₀ = 1), L(α) the rotation from the scattering plane into the reference the path already uses for
that light; the Lambertian ground and scene shapes depolarise. Next-event estimation adds the scalar
contribution times P·c, c the column the vertex scatters the unpolarised sun into. The camera's
reference is the meridian of the light reaching it (``atmosphere.stokes.meridian_basis``: "up" in the
image). R, G, B are the intensity P·c's first component brings, and ``STOKES_AOVS`` S1, S2, S3 are
Q, U, V, unbiased like the intensity (the same estimator times a bounded factor).

AOVs (``aovs`` true; ``AOVS``, ``aov_names``): the radiance split by the number of
interactions of its path (1, 2, 3 or more), by what the camera segment did (``surface``: the
radiance leaving the first surface toward the camera, its contributions divided by the camera
segment's T, an unbiased estimate since that branch carries T/(1 − q); ``inscatter``: the
rest), the camera segment's transmittance (times the sun's irradiance, so that spectral
variants can reduce it by the sun's colour) and its length to the first surface (inf if
none). Per sample R = order1 + order2 + order3 = surface·T + inscatter.

Mitsuba dictionary::

    {"type": "skyref_fast", "atmosphere": atmosphere_property(atmosphere),
     "observer_altitude": 2.0, "max_depth": -1, "rr_depth": 3, "ground_albedo": 0.0,
     "aovs": False, "proposal": "sunlit",   # or "density"
     "split": 0}                            # 0: ``split_count``

Diagnostics (``FastCore.diagnostics`` True; ``validate.fireflies``): per path the largest of each
of ``FACTORS`` over its events and channels, in ``FastCore.factors`` after ``radiance``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import drjit as dr
import mitsuba as mi
import numpy as np

from skyref.atmosphere.arrays import drjit_namespace
from skyref.atmosphere.optical_depth import column as vertical_column
from skyref.atmosphere.planet import air_segment, ground_hit, line_crossings, radius_after
from skyref.errors import InputError
from skyref.plugins.jit_atmosphere import JitAtmosphere, density
from skyref.plugins.distance import Exponential, OpticalDepth, Segment, inserted, pick
from skyref.atmosphere.phase import HenyeyGreenstein
from skyref.plugins.phase import JitLobe, MixturePhase, channel_count, channel_mean, channel_of, jit_lobe
from skyref.plugins.polarisation import (apply, depolariser, first_column, identity, meridian_vector, perpendicular,
                                         unpolarised_column, vertex_matrix)
from skyref.plugins.polarisation import product as product_of
from skyref.plugins.sun_columns import SunColumns

PLUGIN = "skyref_fast"
#: A ground event restarts the path this far (m) above the ground sphere (float64): far above the rounding of a
#: planet-scale radius (1e-9 m), so the continuation never meets the sphere again at t ≈ 0, and far below the
#: scale heights over which the air's density changes.
GROUND_OFFSET = 0.05
#: Gauss–Legendre nodes per piece (pieces have a monotone altitude and no density kink; the error bound
#: is tested in ``tests/plugins/test_fast.py`` against ``skyref.atmosphere.optical_depth``).
NODES = 6
#: The sunlit proposal's share of samples drawn in proportion to σs·T alone (the defensive part:
#: light scattered more than once also reaches the air the sun does not light).
DEFENSIVE = 0.3
#: The largest share of continuation directions drawn from the lobe about the sun (``sun_lobe_share``).
SUN_LOBE_SHARE = 0.3
#: Russian roulette: a path survives with probability min(W/this, ``MAX_SURVIVAL``), W its MIS-weighted
#: throughput (``FastCore.radiance``) ...
ROULETTE_THROUGHPUT = 1.0 / 3.0
#: ... never above this, so that every path ends.
MAX_SURVIVAL = 0.95
#: ``split_count``'s budget: density evaluations per Gauss–Legendre node of a clear Earth segment
#: (earth-bruneton: 16 level pieces and 2 shadow cuts, 3 constituents) ...
SPLIT_BUDGET = 54
#: ... and the most continuations it gives.
MAX_SPLIT = 4
#: Distance proposals: "sunlit" (the default) and "density" (σs·T at the piece ends only).
PROPOSALS = ("sunlit", "density")
#: Where a segment ends on a lit surface, the medium branch's probability q = 1 − T̄ is at least this:
#: the in-scattering carries most of a near surface's radiance in blue, where T̄ alone is set by red.
MEDIUM_FLOOR = 0.5
#: ... and at most this, so that the surface branch's weight T/(1 − q) stays within 20 T.
MEDIUM_CEILING = 0.95
#: 1 − (d·s)² below which a segment runs along the axis of the planet's shadow cylinder (crossing it nowhere).
ALONG_SHADOW_AXIS = 1e-12


def altitude_levels(atmosphere) -> np.ndarray:
    """Altitudes that cut segments into pieces: 0, the top and every profile's own ``levels``.

    A profile's ``levels`` (``skyref.atmosphere.density``) are its breakpoints and the levels a steep
    profile needs.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.

    Returns
    -------
    numpy.ndarray
        The altitudes (m), ascending, unique, from 0 to the top, shape (levels,).
    """
    top = atmosphere.thickness
    return np.array(sorted({0.0, top}.union(*(c.density.levels(top) for c in atmosphere.constituents))))


@dataclass
class Collisions:
    """A segment's forced collisions (``FastCore.collide``).

    ``ok`` where the medium can be sampled; the sun's collision at ``t_sun`` (m) with weight T·σs/p
    (per channel) and its per-constituent βsc (m⁻¹); the next one, where the path goes on, at
    ``t_next`` (m) with weight T·σs/p_hero, every channel's pdf ``pdfs`` of it (m⁻¹) and its βsc (the
    density proposal: one collision, both roles, pdfs 1); whether the segment ``ends`` on a surface,
    its end ``t_end`` (m) and its ``transmittance``.
    """

    ok: mi.Bool
    t_sun: mi.Float64
    sun_weight: mi.UnpolarizedSpectrum
    sun_constituents: list
    t_next: mi.Float64
    next_weight: mi.UnpolarizedSpectrum
    pdfs: mi.UnpolarizedSpectrum
    next_constituents: list
    ends: mi.Bool
    t_end: mi.Float64
    transmittance: mi.UnpolarizedSpectrum


def _forward(constituent) -> bool:
    """Whether a constituent's phase function has a forward lobe (``PhaseFunction.lobe_asymmetry``)."""
    return constituent.phase is not None and constituent.phase.lobe_asymmetry is not None


def sun_lobe(atmosphere) -> JitLobe | None:
    """Lobe about the sun of the continuation directions.

    Henyey–Greenstein with the largest ``lobe_asymmetry`` g of the atmosphere's forward-scattering
    (HG, Cornette–Shanks) constituents, so that paths turn toward the aerosol's forward peak as seen
    from the next vertex.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.

    Returns
    -------
    JitLobe or None
        The lobe; None without a forward-scattering constituent (or with g ≤ 0).
    """
    gs = [c.phase.lobe_asymmetry for c in atmosphere.constituents if _forward(c)]
    return jit_lobe(HenyeyGreenstein(max(gs))) if gs and max(gs) > 0 else None


def sun_lobe_share(atmosphere) -> float:
    """Share of the continuation directions drawn from the lobe about the sun.

    ``SUN_LOBE_SHARE`` times the forward scatterers' (HG, Cornette–Shanks) share of the vertical
    scattering optical depth at 550 nm: 0.3 on Mars's dust, about 0.01 on a clear Earth sky,
    where the lobe only costs samples. With the sun below the horizon the share is at least
    ``SUN_LOBE_SHARE`` (``FastCore.radiance``): in twilight only the air toward the sun is lit
    (the measurements: ``benchmarks/README.md``).

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.

    Returns
    -------
    float
        The share, in [0, ``SUN_LOBE_SHARE``]; 0 where nothing scatters.
    """
    wavelength = np.array([550.0])
    column = [float(c.scattering(wavelength)[0]) * float(vertical_column(c.density, 0.0, 1.0, atmosphere.thickness,
                                                                       atmosphere.ground_radius)[0])
              for c in atmosphere.constituents]
    forward = [x for x, c in zip(column, atmosphere.constituents) if _forward(c)]
    return SUN_LOBE_SHARE * sum(forward) / sum(column) if sum(column) > 0 else 0.0


def split_count(atmosphere) -> int:
    """Continuations from the camera segment's next collision (module docstring, "Splitting").

    As many as make a sample cost about a clear Earth one, ⌈``SPLIT_BUDGET``/(pieces × constituents)⌉
    at most ``MAX_SPLIT``, pieces those of a segment (two per altitude level and the shadow's two
    cuts). 1 on the Earth presets; 4 on Mars (6 + 2 pieces, 2 constituents), whose dust scatters
    light many times.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.

    Returns
    -------
    int
        K, in [1, ``MAX_SPLIT``].
    """
    pieces = 2 * len(altitude_levels(atmosphere)) + 2
    return max(1, min(MAX_SPLIT, math.ceil(SPLIT_BUDGET / (pieces * len(atmosphere.constituents)))))


class FastCore:
    """The variant-independent estimator (see the module docstring).

    Parameters
    ----------
    atmosphere : JitAtmosphere
        The atmosphere and the observer altitude.
    max_depth : int
        Longest path in interactions (Mitsuba's convention: 2 is single scattering); −1 unbounded.
    rr_depth : int
        Depth from which Russian roulette runs, ≥ 1.
    ground_albedo : float
        Lambertian albedo a of the ground sphere, in [0, 1] (0: black).
    aovs : bool
        Whether ``radiance`` fills the AOVs (``AOVS``).
    proposal : str
        One of ``PROPOSALS``: "sunlit" or "density".
    split : int
        Continuations K from the camera segment's next collision; 0: ``split_count``.
    polarized : bool
        Whether ``radiance`` solves for polarised light (module docstring, "Polarisation"): R, G, B
        its intensity and the Stokes components in ``STOKES_AOVS``; only with the "sunlit" proposal.

    Raises
    ------
    InputError
        If an argument is outside the ranges above.
    """

    def __init__(self, atmosphere: JitAtmosphere, max_depth: int = -1, rr_depth: int = 3,
                 ground_albedo: float = 0.0, aovs: bool = False, proposal: str = "sunlit", split: int = 0,
                 polarized: bool = False):
        if proposal not in PROPOSALS:
            raise InputError("proposal", proposal, f"must be one of {', '.join(PROPOSALS)}")
        if polarized and proposal != "sunlit":
            raise InputError("polarized", polarized, "needs the sunlit proposal (integrator fast)")
        if split < 0:
            raise InputError("split", split, "must be 0 (split_count) or >= 1")
        if rr_depth < 1:
            raise InputError("rr_depth", rr_depth, "must be >= 1")
        if max_depth == 0 or max_depth < -1:
            raise InputError("max_depth", max_depth, "must be -1 (unbounded) or >= 1")
        if not 0.0 <= ground_albedo <= 1.0:
            raise InputError("ground_albedo", ground_albedo, "must lie in [0, 1]")
        self.albedo = float(ground_albedo)
        self.aovs = bool(aovs)
        self.polarized = bool(polarized)
        self.diagnostics = False
        self.atm = atmosphere
        self.phase = MixturePhase(atmosphere)
        self.sunlit = proposal == "sunlit"
        self.sun_lobe = sun_lobe(atmosphere.atmosphere) if self.sunlit else None
        self.sun_lobe_share = sun_lobe_share(atmosphere.atmosphere) if self.sun_lobe is not None else 0.0
        self.sun_columns = SunColumns(atmosphere.atmosphere) if self.sunlit else None
        self.split_count = (split or split_count(atmosphere.atmosphere)) if self.sunlit else 1
        self.max_depth = max_depth if max_depth > 0 else 2 ** 31 - 1
        self.rr_depth = rr_depth
        a = atmosphere.atmosphere
        self.R = float(a.ground_radius)
        self.top = float(a.thickness)
        self.r0 = float(atmosphere.r0)
        self.levels = [float(h) for h in altitude_levels(a)]
        self.xp = drjit_namespace()
        x, w = np.polynomial.legendre.leggauss(NODES)
        self.gl = list(zip(x.tolist(), w.tolist()))

    # -- coefficients ------------------------------------------------------------------
    def betas(self, wavelengths):
        """Per-constituent (βsc, βex) spectra (m⁻¹ at unit density) at the lanes' wavelengths (nm)."""
        return ([b(wavelengths) for b in self.atm.scattering], [b(wavelengths) for b in self.atm.extinction])

    def rhos(self, h):
        """Density ρ_c of every constituent (dimensionless) at altitudes h (m), evaluated at max(h, 0)."""
        h = mi.Float(dr.maximum(h, 0.0))
        return [density(p, h) for p in self.atm.profiles]

    def sigma(self, rhos, betas):
        """Coefficient Σ_c ρ_c β_c (m⁻¹) of densities ``rhos`` and per-constituent spectra ``betas``."""
        return sum(r * b for r, b in zip(rhos, betas))

    # -- geometry --------------------------------------------------------------------
    def line(self, q, d):
        """Start altitude and zenith cosine of a ray, the arguments of ``skyref.atmosphere.planet``'s kernels.

        Parameters
        ----------
        q : mi.Vector3d
            Ray origin relative to the planet centre (m).
        d : mi.Vector3d
            Unit direction.

        Returns
        -------
        tuple of mi.Float64
            (h0, μ): the altitude of q (m) and the cosine of d's zenith angle there.
        """
        r0 = dr.norm(q)
        return r0 - self.R, dr.dot(q, d) / r0

    def segment(self, q, d):
        """Segment of a ray inside the atmosphere (``planet.air_segment`` and ``planet.ground_hit``).

        Parameters
        ----------
        q : mi.Vector3d
            Ray origin relative to the planet centre (m).
        d : mi.Vector3d
            Unit direction.

        Returns
        -------
        tuple
            (inside, t_in (m), t_out (m), hits_ground, h0 (m), μ), distances from q; t_out is the
            ground hit where the ray meets the ground sphere.
        """
        h0, mu = self.line(q, d)
        t_in, t_out = air_segment(self.xp, h0, mu, self.R, self.top)
        t_ground = ground_hit(self.xp, h0, mu, self.R)
        inside = t_out > t_in
        return inside, t_in, t_out, inside & (t_ground <= t_out), h0, mu

    def cuts(self, h0, mu, t_in, t_out):
        """Piece ends of a segment: t* = −r0 μ (the lowest point) and the crossings of every level.

        The crossings come from ``planet.line_crossings`` (t* for a level the line misses).

        Parameters
        ----------
        h0 : mi.Float64
            Start altitude (m).
        mu : mi.Float64
            Cosine of the zenith angle at the start.
        t_in, t_out : mi.Float64
            The segment (m from the start).

        Returns
        -------
        list of mi.Float64
            The piece ends (m), in order, clipped to [t_in, t_out], 2·levels + 1 of them.
        """
        tstar = -(self.R + h0) * mu
        crossings = [line_crossings(self.xp, h0, mu, level, self.R) for level in self.levels]
        near = [dr.select(dr.isnan(t), tstar, t) for t, _ in reversed(crossings)]
        far = [dr.select(dr.isnan(t), tstar, t) for _, t in crossings]
        return [dr.clip(p, t_in, t_out) for p in near + [tstar] + far]

    def shadow_cuts(self, q, d, s64, t_in, t_out) -> list:
        """Distances where the segment crosses the boundary of the planet's shadow.

        The roots of |p_⊥|² = R² with p·s < 0, p = q + t d, p_⊥ = p − (p·s)s (the shadow is the
        cylinder of radius R behind the planet). |p_⊥|² = A t² + B t + C with A = 1 − (d·s)²,
        B = 2(q·d − (q·s)(d·s)), C = |q|² − (q·s)² − R².

        Parameters
        ----------
        q : mi.Vector3d
            Ray origin relative to the planet centre (m).
        d : mi.Vector3d
            Unit direction of the ray.
        s64 : mi.Vector3d
            Unit direction toward the sun.
        t_in, t_out : mi.Float64
            The segment (m from q).

        Returns
        -------
        list of mi.Float64
            The two crossings (m), clipped to [t_in, t_out]; t_in where the segment does not cross
            (or runs along the cylinder's axis, ``ALONG_SHADOW_AXIS``).
        """
        qs, ds = dr.dot(q, s64), dr.dot(d, s64)
        a = 1.0 - ds * ds
        b = 2.0 * (dr.dot(q, d) - qs * ds)
        c = dr.dot(q, q) - qs * qs - self.R ** 2
        disc = b * b - 4.0 * a * c
        root = dr.sqrt(dr.maximum(disc, 0.0))
        safe_a = dr.select(a > ALONG_SHADOW_AXIS, a, 1.0)
        cuts = []
        for sign in (-1.0, 1.0):
            t = (-b + sign * root) / (2.0 * safe_a)
            crosses = (a > ALONG_SHADOW_AXIS) & (disc > 0) & (qs + t * ds < 0)
            cuts.append(dr.select(crosses, dr.clip(t, t_in, t_out), t_in))
        return cuts

    def altitude(self, h0, mu, t):
        """Altitude (m, float64) at distance t (m) along the ray (h0, μ): r(t) − R_g (``planet.radius_after``).

        float64 rounds it to ~1e-9 m, far below any density's scale, without ``rise_after``'s division
        at every node.
        """
        return radius_after(self.xp, self.R + h0, mu, t) - self.R

    def depth(self, h0, mu, a, b, beta_t):
        """Optical depth (dimensionless, per channel) over [a, b] (m) of one piece, by Gauss–Legendre.

        ``beta_t`` holds the per-constituent extinction spectra (m⁻¹ at unit density).
        """
        return self.depths(h0, mu, a, b, [beta_t])[0]

    @dr.syntax
    def depths(self, h0, mu, a, b, coefficients: list) -> list:
        """Integrals ∫σ dt over one piece [a, b] of several coefficients σ = Σ_c ρ_c β_c, the densities shared.

        Gauss–Legendre per channel; 0 where the piece is empty. A piece empty in every lane of a SIMD
        packet costs nothing there (Dr.Jit skips the branch): the half of the pieces a rising ray
        never crosses, on the camera segments (a packet holds one pixel's samples) and the sun rays.

        Parameters
        ----------
        h0 : mi.Float64
            Start altitude of the ray (m).
        mu : mi.Float64
            Cosine of its zenith angle at the start.
        a, b : mi.Float64
            The piece (m from the start).
        coefficients : list
            Per-constituent β lists (spectra, m⁻¹ at unit density), one per coefficient.

        Returns
        -------
        list of mi.UnpolarizedSpectrum
            The optical depths (dimensionless), one per coefficient.
        """
        totals = [dr.zeros(mi.UnpolarizedSpectrum, dr.width(a)) for _ in coefficients]
        if b > a:
            totals = self.quadrature(h0, mu, a, b, coefficients)
        return totals

    def quadrature(self, h0, mu, a, b, coefficients: list) -> list:
        """``depths`` over a non-empty piece, by ``NODES``-point Gauss–Legendre (same arguments and result)."""
        half, mid = (b - a) * 0.5, (a + b) * 0.5
        totals = [dr.zeros(mi.UnpolarizedSpectrum, dr.width(a)) for _ in coefficients]
        for x, w in self.gl:
            rhos = self.rhos(self.altitude(h0, mu, mid + half * x))
            totals = [total + w * self.sigma(rhos, beta) for total, beta in zip(totals, coefficients)]
        return [total * mi.Float(half) for total in totals]

    def transmittance_along(self, q, d, beta_t):
        """Transmittance from a point along a ray to the top of the atmosphere.

        Parameters
        ----------
        q : mi.Vector3d
            Ray origin relative to the planet centre (m).
        d : mi.Vector3d
            Unit direction.
        beta_t : list of mi.UnpolarizedSpectrum
            Per-constituent extinction spectra (m⁻¹ at unit density).

        Returns
        -------
        mi.UnpolarizedSpectrum
            T, dimensionless in [0, 1]; 0 where the ray hits the ground, 1 where it misses the air.
        """
        inside, t_in, t_out, ground, h0, mu = self.segment(q, d)
        points = self.cuts(h0, mu, t_in, t_out)
        tau = dr.zeros(mi.UnpolarizedSpectrum, dr.width(t_in))
        for a, b in zip(points[:-1], points[1:]):
            tau += self.depth(h0, mu, a, b, beta_t)
        return dr.select(ground, 0.0, dr.select(inside, dr.exp(-tau), 1.0))

    # -- the forced collision --------------------------------------------------------
    def sun_phase(self, mu: mi.Float) -> list[mi.Float]:
        """Phase function Φ_c(μ) of each constituent at the cosine μ = d·s between the segment and the sun.

        μ is constant along a straight segment.

        Parameters
        ----------
        mu : mi.Float
            μ = d·s, in [−1, 1].

        Returns
        -------
        list of mi.Float
            Φ_c(μ) (sr⁻¹), one per constituent; 0 for a constituent without a phase function.
        """
        values = [mi.Float(0.0)] * len(self.atm.profiles)
        for index, lobe in zip(self.phase.indices, self.phase.lobes):
            values[index] = lobe.value(mu)
        return values

    def lighting(self, rhos, beta_s, beta_t, sun_phase, r2, rmu) -> mi.UnpolarizedSpectrum:
        """Sunlight ℓ = Σ_c σs,c Φ_c(μ)·T̃_sun·V that the air at a point scatters along the segment.

        T̃_sun is the tabulated sun transmittance (``sun_columns``), V whether the sun is above the
        point's horizon (0 in the planet's shadow).

        Parameters
        ----------
        rhos : list of mi.Float
            Densities ρ_c at the point (dimensionless).
        beta_s, beta_t : list of mi.UnpolarizedSpectrum
            Per-constituent scattering and extinction spectra (m⁻¹ at unit density).
        sun_phase : list of mi.Float
            Φ_c(d·s) (sr⁻¹, ``sun_phase``).
        r2 : mi.Float64
            Squared radius of the point (m², from the planet centre).
        rmu : mi.Float64
            r·μ_s (m), μ_s the cosine of the sun's zenith angle at the point.

        Returns
        -------
        mi.UnpolarizedSpectrum
            ℓ (m⁻¹ sr⁻¹, per channel).
        """
        columns = self.sun_columns.columns(r2, rmu)
        tau_sun = sum(n * b for n, b in zip(columns, beta_t))
        lit = sum(r * b * f for r, b, f in zip(rhos, beta_s, sun_phase)) * dr.exp(-tau_sun)
        return dr.select(self.sun_columns.visible(r2, rmu), lit, 0.0)

    def collide(self, q, d, s64, u_sun, u_next, hero, beta_s, beta_t, sun_phase, t_shape) -> "Collisions":
        """The segment's two forced collisions (module docstring, "Collision forcing").

        The segment is ended by the ground sphere or by a scene shape at ``t_shape``, whichever comes first.

        Parameters
        ----------
        q : mi.Vector3d
            Segment start relative to the planet centre (m).
        d : mi.Vector3d
            Unit direction.
        s64 : mi.Vector3d
            Unit direction toward the sun.
        u_sun, u_next : mi.Float
            Uniform numbers of the sun's and the next collision.
        hero : mi.UInt32
            The hero channel per lane.
        beta_s, beta_t : list of mi.UnpolarizedSpectrum
            Per-constituent scattering and extinction spectra (m⁻¹ at unit density).
        sun_phase : list of mi.Float
            Φ_c(d·s) (sr⁻¹, ``sun_phase``).
        t_shape : mi.Float
            Distance to the first scene shape (m), inf where none.

        Returns
        -------
        Collisions
            The collisions, their weights and pdfs, and the segment's end and transmittance.
        """
        inside, t_in, t_out, ground, h0, mu = self.segment(q, d)
        shape = mi.Float64(t_shape) < t_out
        ground |= shape
        t_out = dr.select(shape, mi.Float64(t_shape), t_out)
        points = self.cuts(h0, mu, t_in, t_out)
        if self.sunlit:
            for cut in self.shadow_cuts(q, d, s64, t_in, t_out):
                points = inserted(points, cut)
        segment = Segment(points)
        ends = [self.rhos(self.altitude(h0, mu, p)) for p in points]
        taus = [dr.zeros(mi.UnpolarizedSpectrum, dr.width(t_in))]
        scattering = [dr.zeros(mi.UnpolarizedSpectrum, dr.width(t_in))]
        for a, b in zip(points[:-1], points[1:]):
            tau, tau_s = self.depths(h0, mu, a, b, [beta_t, beta_s])
            taus.append(taus[-1] + tau)
            scattering.append(scattering[-1] + tau_s)
        ok = inside & (channel_mean(scattering[-1]) > 0)
        t_segment = dr.select(inside, dr.exp(-taus[-1]), 1.0)
        # The sun's collision: the lit proposal mixed with the optical-depth one, channel means.
        lit = Exponential(segment, [channel_mean(self.light(r, p, q, d, s64, h0, mu, beta_s, beta_t, sun_phase)
                                                   * dr.exp(-tau)) for r, p, tau in zip(ends, points, taus)])
        optical = OpticalDepth(segment, [mi.UnpolarizedSpectrum(channel_mean(t)) for t in taus],
                               [mi.UnpolarizedSpectrum(channel_mean(self.sigma(r, beta_t))) for r in ends])
        t_sun, pdf_sun = self.sample_sun_collision(segment, lit, optical, mi.Float64(u_sun))
        sun = self.collision(h0, mu, segment, taus, t_sun, beta_s, beta_t)
        sun_weight = sun[1] / mi.Float(dr.select(pdf_sun > 0, pdf_sun, 1.0))
        if not self.sunlit:
            return Collisions(ok & (pdf_sun > 0), t_sun, sun_weight, sun[2], t_sun, sun_weight,
                              mi.UnpolarizedSpectrum(1.0), sun[2], inside & ground, t_out, t_segment)
        # The next collision: each channel's scattering-depth proposal, drawn with the hero's.
        depth = OpticalDepth(segment, scattering, [self.sigma(r, beta_s) for r in ends])
        t_next = depth.sample(hero, mi.Float64(u_next))
        j, _, f = segment.place(t_next)
        pdfs = mi.UnpolarizedSpectrum([mi.Float(p) for p in depth.pdfs(j, f)])
        pdf = channel_of(pdfs, hero)
        _, value, per_next = self.collision(h0, mu, segment, taus, t_next, beta_s, beta_t)
        next_weight = value / dr.select(pdf > 0, pdf, 1.0)
        return Collisions(ok & (pdf_sun > 0) & (pdf > 0), t_sun, sun_weight, sun[2], t_next, next_weight, pdfs,
                          per_next, inside & ground, t_out, t_segment)

    def light(self, rhos, p, q, d, s64, h0, mu, beta_s, beta_t, sun_phase) -> mi.UnpolarizedSpectrum:
        """What the lit proposal follows at distance p (m) along the segment, before the factor T.

        ``lighting`` (m⁻¹ sr⁻¹); σs (m⁻¹) with the density proposal.
        """
        if not self.sunlit:
            return self.sigma(rhos, beta_s)
        return self.lighting(rhos, beta_s, beta_t, sun_phase, dr.square(radius_after(self.xp, self.R + h0, mu, p)),
                             dr.dot(q, s64) + p * dr.dot(d, s64))

    def sample_sun_collision(self, segment, lit, optical, u):
        """Sun's collision drawn from the mixture (1 − α)·lit + α·optical, and its pdf.

        α = ``DEFENSIVE`` (1 where lit is 0 everywhere; 0 with the density proposal), optical that of
        the channel-mean τ̄ and σ̄t. One uniform number picks the component and, rescaled, the distance.

        Parameters
        ----------
        segment : Segment
            The segment's pieces.
        lit : Exponential
            The lit proposal (the density proposal's σs·T with ``proposal`` "density").
        optical : OpticalDepth
            The channel-mean optical-depth proposal.
        u : mi.Float64
            Uniform number in [0, 1).

        Returns
        -------
        tuple of mi.Float64
            (t (m), p(t) (m⁻¹)).
        """
        if not self.sunlit:
            t = lit.sample(u)
            j, _, f = segment.place(t)
            return t, lit.pdf(j, f)
        alpha = dr.select(lit.total > 0, DEFENSIVE, 1.0)
        use_optical = u < alpha
        u = dr.select(use_optical, u / alpha, (u - alpha) / dr.select(alpha < 1, 1.0 - alpha, 1.0))
        t = dr.select(use_optical, optical.sample(mi.UInt32(0), u), lit.sample(u))
        j, _, f = segment.place(t)
        return t, (1.0 - alpha) * lit.pdf(j, f) + alpha * optical.pdfs(j, f, channels=1)[0]

    def collision(self, h0, mu, segment, taus, t, beta_s, beta_t):
        """Collision value T_λ(0, t)·σs,λ(t) at distance t of a segment.

        T from the exact τ at t's piece start and Gauss–Legendre over the rest.

        Parameters
        ----------
        h0, mu : mi.Float64
            Start altitude (m) and zenith cosine of the segment.
        segment : Segment
            The segment's pieces.
        taus : list of mi.UnpolarizedSpectrum
            Optical depths at the piece ends (dimensionless).
        t : mi.Float64
            The collision's distance (m).
        beta_s, beta_t : list of mi.UnpolarizedSpectrum
            Per-constituent scattering and extinction spectra (m⁻¹ at unit density).

        Returns
        -------
        tuple
            (t (m), T_λ(0, t)·σs,λ(t) (m⁻¹), per-constituent βsc at t (m⁻¹)).
        """
        j, start, _ = segment.place(t)
        tau = pick(j, taus[:-1]) + self.depth(h0, mu, start, t, beta_t)
        rhos = self.rhos(self.altitude(h0, mu, t))
        per_constituent = [r * b for r, b in zip(rhos, beta_s)]
        return t, dr.exp(-tau) * sum(per_constituent), per_constituent

    # -- the ground ------------------------------------------------------------------
    def split(self, sampler, shapes: bool, ok, ground, t_segment):
        """Branch between the medium events and a lit surface at a segment's end.

        Where a segment ends on a lit surface (``ground``: a shape, or the ground sphere if its albedo
        is not 0), the medium events with probability q = clip(1 − T̄, ``MEDIUM_FLOOR``,
        ``MEDIUM_CEILING``) (their weights times 1/q), else the surface with weight T/(1 − q), per
        channel; q = 0 where the medium cannot be sampled. A black ground without shapes keeps the
        medium estimator and the random stream unchanged.

        Parameters
        ----------
        sampler : mi.Sampler
            The sampler (one number where a branch is drawn).
        shapes : bool
            Whether the scene has shapes.
        ok : mi.Bool
            Where the medium can be sampled.
        ground : mi.Bool
            Where the segment ends on a lit surface.
        t_segment : mi.UnpolarizedSpectrum
            The segment's transmittance T.

        Returns
        -------
        tuple
            (medium, on_surface, 1/q, surface weight T/(1 − q)).
        """
        if self.albedo <= 0.0 and not shapes:
            return ok, dr.zeros(mi.Bool, dr.width(ok)), mi.Float(1.0), mi.UnpolarizedSpectrum(0.0)
        q = dr.clip(1.0 - channel_mean(t_segment), MEDIUM_FLOOR, MEDIUM_CEILING)
        q = dr.select(ground, dr.select(ok, q, 0.0), 1.0)
        on_ground = ground & (sampler.next_1d() >= q)
        medium = ok & ~on_ground
        return (medium, on_ground, dr.select(q > 0, dr.rcp(q), 0.0),
                mi.UnpolarizedSpectrum(dr.select(on_ground, t_segment / dr.select(q < 1, 1.0 - q, 1.0), 0.0)))

    def cosine_direction(self, n, u):
        """Cosine-weighted unit direction about the unit normal n (float64 frame), from u ∈ [0, 1)²."""
        ux, uy = mi.Float64(u.x), mi.Float64(u.y)
        r = dr.sqrt(ux)
        sp, cp = dr.sincos(2 * dr.pi * uy)
        z = dr.sqrt(dr.maximum(1.0 - ux, 0.0))
        sign = dr.select(n.z >= 0, 1.0, -1.0)
        a = -1.0 / (sign + n.z)
        b = n.x * n.y * a
        s = mi.Vector3d(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x)
        t = mi.Vector3d(b, sign + n.y * n.y * a, -n.y)
        return dr.normalize(s * (r * cp) + t * (r * sp) + n * z)

    # -- phase -----------------------------------------------------------------------
    def phase_weights(self, per_constituent):
        """Lobe weights w_c of the mixture from every constituent's βsc (``MixturePhase.weights_of``)."""
        return self.phase.weights_of(per_constituent, dr.width(per_constituent[0]))

    def sample_phase(self, weights, d, hero, sun32, share, u1, u2):
        """Continuation direction drawn from the mixture around the forward direction d.

        Drawn with the hero channel's weights (the density proposal: with the channel-mean weights,
        the same pdf for every channel). ``share`` of the directions come from the lobe about the sun
        ``sun32`` (``sun_lobe``).

        Parameters
        ----------
        weights : list of mi.UnpolarizedSpectrum
            Lobe weights w_c (dimensionless).
        d : mi.Vector3f
            Unit direction of travel.
        hero : mi.UInt32
            The hero channel per lane.
        sun32 : mi.Vector3f
            Unit direction toward the sun.
        share : mi.Float
            Share of the directions drawn from the sun lobe, in [0, 1).
        u1 : mi.Float
            Uniform number that picks the lobe or the component.
        u2 : mi.Point2f
            Uniform numbers of μ and the azimuth.

        Returns
        -------
        tuple
            (wo, value/pdf of the hero channel (dimensionless), every channel's pdf of wo (sr⁻¹)).
        """
        if not self.sunlit:
            wo, weight, pdf = self.phase.sample_direction(weights, d, u1, u2)
            return wo, weight, mi.UnpolarizedSpectrum(pdf)
        toward_sun = u1 < share
        u1 = dr.select(toward_sun, 0.0, (u1 - share) / (1.0 - share))
        wo, value, pdfs = self.phase.sample_channel(weights, d, hero, u1, u2)
        if self.sun_lobe is not None:
            wo[toward_sun] = self.phase.direction(sun32, self.sun_lobe.cosine(u2.x), u2.y)
            value, pdfs = self.phase.channel_values(weights, dr.dot(d, wo))
            lobe = self.sun_lobe.pdf(dr.dot(wo, sun32))
            pdfs = (1.0 - share) * pdfs + share * lobe
        pdf = channel_of(pdfs, hero)
        return wo, dr.select(pdf > 0, value / dr.select(pdf > 0, pdf, 1.0), 0.0), pdfs

    # -- spectral MIS over the whole path -----------------------------------------------
    def hero_channel(self, sampler, width: int) -> mi.UInt32:
        """Hero channel per lane: the channel whose proposals draw the whole path, uniform over the channels.

        Always 0, and no random number, with the density proposal, whose pdfs are the same for every
        channel.
        """
        if not self.sunlit:
            return dr.zeros(mi.UInt32, width)
        n = channel_count()
        return dr.minimum(mi.UInt32(sampler.next_1d() * n), n - 1)

    def next_sample(self, sampler) -> mi.Float:
        """Uniform number of the next collision (none with the density proposal, whose next collision is the sun's)."""
        return sampler.next_1d() if self.sunlit else mi.Float(0.0)

    def mis_ratios(self, ratios, active, pdfs, hero):
        """Path-pdf ratios ρ_λ·p_λ/p_hero after an event, where ``active``.

        ρ_λ = Π_events p_λ/p_hero is each channel's path pdf relative to the hero's (unchanged with
        the density proposal); ``pdfs`` are the event's pdfs p_λ of every channel.
        """
        if not self.sunlit:
            return ratios
        p = channel_of(pdfs, hero)
        ok = active & (p > 0)
        return mi.UnpolarizedSpectrum(dr.select(ok, ratios * pdfs / dr.select(ok, p, 1.0), ratios))

    def mis_weight(self, throughput, ratios):
        """Path weight f_λ/((1/n)Σ_k p_k) = throughput_λ/mean_k ρ_k (balance heuristic over the channels' proposals)."""
        if not self.sunlit:
            return throughput
        mean = channel_mean(ratios)
        return dr.select(mean > 0, throughput / dr.select(mean > 0, mean, 1.0), 0.0)

    # -- scene shapes (any Mitsuba geometry inside the atmosphere, observer frame) ---------
    def observer_point(self, q):
        """The float32 observer-frame point of the planet-centred float64 q."""
        return mi.Point3f(q - mi.Vector3d(0.0, 0.0, self.r0))

    def shape_hit(self, scene, shapes: bool, q, d64, active):
        """(distance (m, inf where none), surface interaction) of the first scene shape on the ray from q along d64."""
        if not shapes:
            return dr.full(mi.Float, dr.inf, dr.width(active)), dr.zeros(mi.SurfaceInteraction3f, dr.width(active))
        si = scene.ray_intersect(mi.Ray3f(self.observer_point(q), mi.Vector3f(d64)), active)
        return dr.select(si.is_valid(), si.t, dr.inf), si

    def visible(self, scene, shapes: bool, origin: mi.Point3f, direction: mi.Vector3f, active):
        """Whether no scene shape blocks the ray from ``origin`` along ``direction`` (always, without shapes)."""
        if not shapes:
            return mi.Bool(True)
        return ~scene.ray_test(mi.Ray3f(origin, direction), active)

    def shape_origin(self, si, direction64):
        """The planet-centred float64 origin of a ray leaving the shape hit ``si`` (Mitsuba's offset)."""
        return mi.Vector3d(si.spawn_ray(mi.Vector3f(direction64)).o) + mi.Vector3d(0.0, 0.0, self.r0)

    def shape_light(self, shapes: bool, si, d32, sun32, on_shape, value, q):
        """NEE value at a shape hit and the origin of its sun ray: (value, origin).

        At a shape hit the BSDF toward the sun (cosine included) and the offset hit point, elsewhere
        ``value`` and ``q`` unchanged.
        """
        if not shapes:
            return value, q
        si.wi = si.to_local(-d32)
        bsdf_value = si.bsdf().eval(mi.BSDFContext(), si, si.to_local(sun32), on_shape)
        return (dr.select(on_shape, mi.UnpolarizedSpectrum(bsdf_value), value),
                dr.select(on_shape, self.shape_origin(si, mi.Vector3d(sun32)), q))

    def shape_bounce(self, shapes: bool, si, u1, u2, on_shape, wo, weight):
        """Continuation at a shape hit: (direction, weight, alive).

        At a shape hit a BSDF sample (its value·cos/pdf), elsewhere ``wo`` and ``weight`` unchanged;
        dead where the BSDF sample failed.
        """
        if not shapes:
            return wo, weight, mi.Bool(True)
        bs, bsdf_weight = si.bsdf().sample(mi.BSDFContext(), si, u1, u2, on_shape)
        return (dr.select(on_shape, si.to_world(bs.wo), wo),
                dr.select(on_shape, mi.UnpolarizedSpectrum(bsdf_weight), weight), ~on_shape | (bs.pdf > 0))

    # -- AOVs ------------------------------------------------------------------------------
    def camera_aovs(self, camera, view_t_now, ends, t_end, on_surface, t_seg, view_t, first_depth, surface_scale):
        """Camera segment's AOV state, set where ``camera``.

        Its T × irradiance, its length to a surface (m), the 1/T that turns later contributions into
        surface radiance where it took the surface branch; unchanged (and so dropped from the loop)
        without AOVs.
        """
        if not self.aovs:
            return view_t, first_depth, surface_scale
        scale = dr.select(on_surface & (t_seg > 0), dr.rcp(t_seg), 0.0)
        return (mi.UnpolarizedSpectrum(dr.select(camera, view_t_now, view_t)),
                dr.select(camera, dr.select(ends, mi.Float(t_end), dr.inf), first_depth),
                mi.UnpolarizedSpectrum(dr.select(camera, scale, surface_scale)))

    def tally(self, depth, contribution, surface_scale, order1, order2, order3, surface, inscatter):
        """The AOVs after adding ``contribution`` of the interaction ``depth`` (unchanged without AOVs)."""
        if not self.aovs:
            return order1, order2, order3, surface, inscatter
        none = mi.UnpolarizedSpectrum(0.0)
        return (order1 + dr.select(depth == 1, contribution, none), order2 + dr.select(depth == 2, contribution, none),
                order3 + dr.select(depth >= 3, contribution, none), surface + contribution * surface_scale,
                inscatter + mi.UnpolarizedSpectrum(dr.select(surface_scale == 0.0, contribution, none)))

    # -- polarisation ------------------------------------------------------------------
    def scatterers(self, per_constituent: list) -> tuple[list, list]:
        """(phase functions, weights) of the constituents that scatter, for ``plugins.polarisation``.

        Parameters
        ----------
        per_constituent : list of mi.UnpolarizedSpectrum
            βsc,c at a vertex (m⁻¹), one per constituent.

        Returns
        -------
        tuple of list
            The constituents' phase functions and their βsc, those without a phase function left out.
        """
        pairs = [(c.phase, w) for c, w in zip(self.atm.atmosphere.constituents, per_constituent) if c.phase is not None]
        return [p for p, _ in pairs], [w for _, w in pairs]

    def polarised_start(self, d64, width: int) -> tuple:
        """The polarised state of camera paths: empty without ``polarized``.

        Parameters
        ----------
        d64 : mi.Vector3d
            The camera rays' directions.
        width : int
            Number of lanes.

        Returns
        -------
        tuple
            (the sums of Q, U, V: zeros; the Mueller product: the identity; the reference of the light
            reaching the camera: the meridian of −d; the state saved for splitting: the same and d), or
            four empty tuples.
        """
        if not self.polarized:
            return (), (), (), ()
        frame = meridian_vector(-d64)
        return (tuple(dr.zeros(mi.UnpolarizedSpectrum, width) for _ in STOKES_AOVS), identity(width), frame,
                (identity(width), mi.Vector3d(frame), mi.Vector3d(d64)))

    @staticmethod
    def polarised_state(where, state: tuple, values: tuple) -> tuple:
        """The polarised path state (Mueller product, reference, direction) ``state``, ``values`` where ``where``.

        Splitting saves it at the camera segment's next collision and restores it to start a
        continuation, as ``path_state`` does the scalar state.

        Parameters
        ----------
        where : mi.Bool
            The lanes that take ``values``.
        state, values : tuple
            (P: 16 mi.UnpolarizedSpectrum, reference: mi.Vector3d, direction: mi.Vector3d).

        Returns
        -------
        tuple
            The selected state.
        """
        (product, frame, direction), (new_product, new_frame, new_direction) = state, values
        return (tuple(dr.select(where, a, b) for a, b in zip(new_product, product)),
                dr.select(where, new_frame, frame), dr.select(where, new_direction, direction))

    def sun_stokes(self, product, frame, d64, s64, per_constituent, on_surface, active, contribution,
                   totals) -> tuple:
        """The Stokes sums and the intensity after a next-event estimate's scalar contribution.

        The estimate carries contribution × P·c to the camera, P the path's normalised Mueller product
        and c the column the vertex scatters unpolarised sunlight into, referred to ``frame`` (the light
        leaves along −d): ``polarisation.unpolarised_column`` in the medium, (1, 0, 0, 0) from a surface,
        which depolarises.

        Parameters
        ----------
        product : tuple of mi.UnpolarizedSpectrum
            P, 16 entries row-major.
        frame : mi.Vector3d
            Reference vector of the light leaving the vertex toward the camera, ⟂ d.
        d64, s64 : mi.Vector3d
            The path's direction on this segment and the direction toward the sun.
        per_constituent : list of mi.UnpolarizedSpectrum
            βsc,c at the sun's collision (m⁻¹).
        on_surface : mi.Bool
            Whether the vertex is a surface (the ground or a shape).
        active : mi.Bool
            The lanes whose estimate counts: elsewhere the collision's βsc may be NaN, and 0 × NaN is not 0.
        contribution : mi.UnpolarizedSpectrum
            The scalar estimator's contribution (the irradiance's unit per sr).
        totals : tuple of mi.UnpolarizedSpectrum
            The sums of Q, U, V so far.

        Returns
        -------
        tuple
            (the sums of Q, U, V with this estimate's; its intensity), in the contribution's unit.
        """
        column = unpolarised_column(-s64, -d64, frame, *self.scatterers(per_constituent))
        surface = first_column(identity(dr.width(d64)))
        carried = apply(product, tuple(dr.select(on_surface, a, b) for a, b in zip(surface, column)))
        carried = tuple(mi.UnpolarizedSpectrum(dr.select(active, k, 0.0)) for k in carried)
        return tuple(total + contribution * k for total, k in zip(totals, carried[1:])), contribution * carried[0]

    def polarised_vertex(self, product, frame, d64, new_d64, per_constituent, on_surface, active) -> tuple:
        """The path's Mueller product and reference after the vertex that turns the path from d to d'.

        P ← P·M̂ with M̂ = ``polarisation.vertex_matrix`` (light arriving along −d', leaving along −d
        in ``frame``) in the medium and the depolariser on a surface; the new reference is the
        scattering plane's for the arriving light (``perpendicular(−d')`` after a surface).

        Parameters
        ----------
        product : tuple of mi.UnpolarizedSpectrum
            P, 16 entries row-major.
        frame : mi.Vector3d
            Reference vector of the light leaving the vertex along −d.
        d64, new_d64 : mi.Vector3d
            The path's directions before and after the vertex.
        per_constituent : list of mi.UnpolarizedSpectrum
            βsc,c at the vertex (m⁻¹).
        on_surface, active : mi.Bool
            Whether the vertex is a surface; the lanes that go on.

        Returns
        -------
        tuple
            (P', its reference vector, mi.Vector3d).
        """
        matrix, frame_in = vertex_matrix(-new_d64, -d64, frame, *self.scatterers(per_constituent))
        surface = depolariser(dr.width(d64))
        matrix = tuple(dr.select(on_surface, a, b) for a, b in zip(surface, matrix))
        frame_in = dr.select(on_surface, perpendicular(-new_d64), frame_in)
        new_product = product_of(product, matrix)
        return (tuple(dr.select(active, a, b) for a, b in zip(new_product, product)),
                dr.select(active, frame_in, frame))

    # -- splitting ---------------------------------------------------------------------
    @staticmethod
    def path_state(where, state: tuple, values: tuple) -> tuple:
        """Path state ``state`` with ``values`` where ``where``.

        The state is (point, incoming direction, throughput, ratios, per-constituent βsc): this saves
        the camera segment's next collision for its continuations and restores it to start one
        (``radiance``).
        """
        *vectors, constituents = state
        *new_vectors, new_constituents = values
        return (*(dr.select(where, new, old) for new, old in zip(new_vectors, vectors)),
                [dr.select(where, new, old) for new, old in zip(new_constituents, constituents)])

    # -- diagnostics -------------------------------------------------------------------
    def largest(self, largest: list, kind: int, active, factor) -> list:
        """Diagnostics ``largest`` with entry ``kind`` raised to the largest channel of ``factor`` where ``active``.

        Unchanged, and so dropped from the loop, without diagnostics.
        """
        if not self.diagnostics:
            return largest
        largest = list(largest)
        value = dr.max(factor) if dr.size_v(factor) > 1 else factor
        largest[kind] = dr.select(active, dr.maximum(largest[kind], mi.Float(value)), largest[kind])
        return largest

    # -- the path ----------------------------------------------------------------------
    @dr.syntax
    def radiance(self, scene, sampler, o, d, wavelengths, sun, irradiance, active):
        """Radiance along camera rays (module docstring).

        Parameters
        ----------
        scene : mi.Scene
            The scene (its shapes; emitters other than the sun are ignored).
        sampler : mi.Sampler
            The sampler.
        o : mi.Point3f
            Ray origins in the observer frame (m).
        d : mi.Vector3f
            Unit ray directions.
        wavelengths : Mitsuba wavelengths
            The lanes' wavelengths (nm; ignored in RGB variants).
        sun : mi.Vector3f
            Unit direction toward the sun.
        irradiance : mi.UnpolarizedSpectrum
            The sun's irradiance (W m⁻² nm⁻¹ in spectral variants; the emitter's unit).
        active : mi.Bool
            Active lanes.

        Returns
        -------
        tuple
            (radiance, in the irradiance's unit per sr; the spectrum AOVs of ``AOVS``; the camera
            segment's length to the first surface (m, inf if none)).
        """
        beta_s, beta_t = self.betas(wavelengths)
        shapes = len(scene.shapes()) > 0
        width = dr.width(active)
        q = mi.Vector3d(o) + mi.Vector3d(0.0, 0.0, self.r0)
        d64 = dr.normalize(mi.Vector3d(d))
        s64 = dr.normalize(mi.Vector3d(sun))
        sun32 = mi.Vector3f(sun)
        lobe_share = dr.select(sun32.z < 0.0, max(self.sun_lobe_share, SUN_LOBE_SHARE), self.sun_lobe_share)
        throughput = dr.full(mi.UnpolarizedSpectrum, 1.0, width)
        result = dr.zeros(mi.UnpolarizedSpectrum, width)
        order1, order2, order3 = (mi.UnpolarizedSpectrum(result), mi.UnpolarizedSpectrum(result),
                                  mi.UnpolarizedSpectrum(result))
        surface, inscatter, view_t = (mi.UnpolarizedSpectrum(result), mi.UnpolarizedSpectrum(result),
                                      mi.UnpolarizedSpectrum(result))
        surface_scale = dr.zeros(mi.UnpolarizedSpectrum, width)
        first_depth = dr.full(mi.Float, dr.inf, width)
        depth = mi.UInt32(0)
        largest = [dr.zeros(mi.Float, width) for _ in FACTORS] if self.diagnostics else []
        hero = self.hero_channel(sampler, width)
        ratios = dr.full(mi.UnpolarizedSpectrum, 1.0, width)
        active = mi.Bool(active)
        splits = dr.zeros(mi.UInt32, width)
        split_path = dr.zeros(mi.Bool, width)
        first_ground = dr.zeros(mi.Bool, width)
        first = (dr.zeros(mi.Vector3d, width), dr.zeros(mi.Vector3f, width), mi.UnpolarizedSpectrum(throughput),
                 mi.UnpolarizedSpectrum(ratios), [dr.zeros(mi.UnpolarizedSpectrum, width) for _ in self.atm.profiles])
        stokes, mueller, frame, first_polarised = self.polarised_start(d64, width)
        while active | (splits > 0):
            camera = depth == 0
            t_shape, si = self.shape_hit(scene, shapes, q, d64, active)
            d32 = mi.Vector3f(d64)
            c = self.collide(q, d64, s64, sampler.next_1d(), self.next_sample(sampler), hero, beta_s, beta_t,
                             self.sun_phase(dr.dot(d32, sun32)), t_shape)
            shape_end = c.ends & (mi.Float(c.t_end) >= t_shape)
            lit_end = shape_end | (c.ends & (self.albedo > 0.0))
            medium, on_surface, inv_q, surface_weight = self.split(sampler, shapes, c.ok, lit_end, c.transmittance)
            view_t, first_depth, surface_scale = self.camera_aovs(depth == 0, c.transmittance * irradiance, c.ends,
                                                                 c.t_end, on_surface, c.transmittance, view_t,
                                                                 first_depth, surface_scale)
            active &= medium | on_surface
            on_surface &= active
            on_shape = on_surface & shape_end
            on_ground = on_surface & ~on_shape
            depth[active] += 1
            # Next-event estimation to the sun, from the sun's collision or the surface.
            q_sun = q + dr.select(on_surface, c.t_end, c.t_sun) * d64
            normal = dr.normalize(q_sun)
            q_sun[on_ground] = normal * (self.R + GROUND_OFFSET)
            value, _ = self.phase.mixture(self.phase_weights(c.sun_constituents), dr.dot(d32, sun32))
            lambert = mi.Float(self.albedo / dr.pi * dr.maximum(dr.dot(normal, s64), 0.0))
            value = dr.select(on_ground, lambert, value * c.sun_weight * inv_q)
            value, q_light = self.shape_light(shapes, si, d32, sun32, on_shape, value, q_sun)
            value = dr.select(on_surface, value * surface_weight, value)
            lit = self.visible(scene, shapes, self.observer_point(q_light), sun32, active)
            t_sun = dr.select(lit, self.transmittance_along(q_light, s64, beta_t), 0.0)
            weight = self.mis_weight(throughput, ratios)
            contribution = mi.UnpolarizedSpectrum(dr.select(active, weight * value * t_sun * irradiance, 0.0))
            if dr.hint(self.polarized, mode="scalar"):
                stokes, contribution = self.sun_stokes(mueller, frame, d64, s64, c.sun_constituents, on_surface,
                                                       active, contribution, stokes)
            result += contribution
            order1, order2, order3, surface, inscatter = self.tally(depth, contribution, surface_scale, order1, order2,
                                                                    order3, surface, inscatter)
            largest = self.largest(largest, 0, active & ~on_surface, c.sun_weight * inv_q)
            # The path goes on from the next collision or the surface.
            throughput[active] *= dr.select(on_surface, surface_weight, c.next_weight * inv_q)
            ratios = self.mis_ratios(ratios, active & ~on_surface, c.pdfs, hero)
            largest = self.largest(largest, 1, active, dr.select(on_surface, surface_weight, c.next_weight * inv_q))
            q[active] = q + dr.select(on_surface, c.t_end, c.t_next) * d64
            q[on_ground] = normal * (self.R + GROUND_OFFSET)
            active &= depth + 1 < self.max_depth
            constituents = c.next_constituents
            if self.split_count > 1:
                vertex = active & camera & ~on_shape
                throughput[vertex] *= 1.0 / self.split_count
                splits[vertex] = self.split_count - 1
                split_path |= vertex
                first_ground = dr.select(vertex, on_ground, first_ground)
                first = self.path_state(vertex, first, (q, d32, throughput, ratios, constituents))
                if dr.hint(self.polarized, mode="scalar"):
                    first_polarised = self.polarised_state(vertex, first_polarised, (mueller, frame, d64))
                restart = ~active & (splits > 0)
                splits[restart] -= 1
                q, d32, throughput, ratios, constituents = self.path_state(restart, (q, d32, throughput, ratios,
                                                                                     constituents), first)
                if dr.hint(self.polarized, mode="scalar"):
                    mueller, frame, d64 = self.polarised_state(restart, (mueller, frame, d64), first_polarised)
                depth[restart] = 1
                on_ground = dr.select(restart, first_ground, on_ground)
                on_surface = dr.select(restart, first_ground, on_surface)
                on_shape &= ~restart
                normal[restart] = dr.normalize(q)
                active |= restart
            u1 = sampler.next_1d()
            u2 = sampler.next_2d()
            wo, pw, pdfs = self.sample_phase(self.phase_weights(constituents), d32, hero, sun32,
                                             lobe_share, u1, u2)
            pw = dr.select(on_ground, self.albedo, pw)
            wo, pw, alive = self.shape_bounce(shapes, si, u1, u2, on_shape, wo, pw)
            active &= alive
            throughput[active] *= pw
            ratios = self.mis_ratios(ratios, active & ~on_surface, pdfs, hero)
            largest = self.largest(largest, 2, active, pw)
            new_d64 = dr.select(on_ground, self.cosine_direction(normal, u2), dr.normalize(mi.Vector3d(wo)))
            if dr.hint(self.polarized, mode="scalar"):
                mueller, frame = self.polarised_vertex(mueller, frame, d64, new_d64, constituents, on_surface, active)
            d64[active] = new_d64
            q[on_shape] = self.shape_origin(si, d64)
            if depth >= self.rr_depth:
                unsplit = dr.max(self.mis_weight(throughput, ratios)) * dr.select(split_path, self.split_count, 1.0)
                survive = dr.minimum(unsplit / ROULETTE_THROUGHPUT, MAX_SURVIVAL)
                active &= sampler.next_1d() < survive
                throughput[active] /= dr.select(survive > 0, survive, 1.0)
                largest = self.largest(largest, 3, active, dr.select(survive > 0, dr.rcp(survive), 0.0))
            largest = self.largest(largest, 4, active, self.mis_weight(throughput, ratios))
        self.factors = largest
        return result, (order1, order2, order3, view_t, surface, inscatter), first_depth, stokes


#: What ``FastCore.diagnostics`` records per path (the largest over its events and channels, in
#: ``FastCore.factors`` after ``radiance``): the forced-collision weight T·σs/p of a medium event,
#: the branch weight of a surface event, the phase or BSDF sample's value/pdf, Russian roulette's
#: 1/survival, and the throughput itself.
FACTORS = ("sun_collision", "continuation", "direction", "roulette", "throughput")

#: The integrator's AOVs, three channels each (``FastCore.radiance``), then ``depth.Z`` (m).
AOVS = ("order1", "order2", "order3", "transmittance", "surface", "inscatter")
#: A polarised render's Stokes components Q, U, V (``atmosphere.stokes``), three channels each, after the AOVs.
STOKES_AOVS = ("S1", "S2", "S3")


def aov_names(aovs: bool = True, polarized: bool = False) -> list[str]:
    """Film channels of the AOVs (then ``depth.Z``) and of the Stokes components.

    R, G, B in rgb variants; X, Y, Z (Mitsuba's relative XYZ, as the film's own channels) in spectral variants.

    Parameters
    ----------
    aovs : bool
        Whether the channels of ``AOVS`` and ``depth.Z`` are there.
    polarized : bool
        Whether those of ``STOKES_AOVS`` are there.

    Returns
    -------
    list of str
        The channel names, in the film's order.
    """
    components = "XYZ" if mi.is_spectral else "RGB"
    names = [f"{name}.{c}" for name in AOVS for c in components] + ["depth.Z"] if aovs else []
    return names + ([f"{name}.{c}" for name in STOKES_AOVS for c in components] if polarized else [])


def film_channels(value: mi.UnpolarizedSpectrum, wavelengths) -> list[mi.Float]:
    """Three film channels of a spectrum AOV.

    Spectral: XYZ of value × 1/p(λ), p the density the sky sensors sample wavelengths with
    (``sample_rgb_spectrum``), which is the weight the film applies to the radiance itself, so an AOV
    and R, G, B add up alike.

    Parameters
    ----------
    value : mi.UnpolarizedSpectrum
        The AOV's spectrum.
    wavelengths : Mitsuba wavelengths
        The lanes' wavelengths (nm; ignored in RGB variants).

    Returns
    -------
    list of mi.Float
        R, G, B (rgb variants) or X, Y, Z (spectral variants).
    """
    if not mi.is_spectral:
        return [value[0], value[1], value[2]]
    pdf = mi.pdf_rgb_spectrum(wavelengths)
    xyz = mi.spectrum_to_xyz(value * dr.select(pdf > 0, dr.rcp(pdf), 0.0), wavelengths)
    return [xyz.x, xyz.y, xyz.z]


def sun_of(scene):
    """The scene's directional (delta) emitter, or None."""
    for emitter in scene.emitters():
        if mi.has_flag(emitter.flags(), mi.EmitterFlags.DeltaDirection):
            return emitter
    return None


@cache
def _integrator_class(variant: str) -> type:
    """Integrator class subclassing the current variant's ``mi.SamplingIntegrator``; ``variant`` keys the cache."""

    class FastIntegrator(mi.SamplingIntegrator):
        """Collision-forced single/multiple scattering with sun NEE (see ``plugins.fast``)."""

        def __init__(self, props: mi.Properties):
            mi.SamplingIntegrator.__init__(self, props)
            self.core = FastCore(JitAtmosphere.from_props(props), int(props.get("max_depth", -1)),
                                 int(props.get("rr_depth", 3)), float(props.get("ground_albedo", 0.0)),
                                 bool(props.get("aovs", False)), str(props.get("proposal", "sunlit")),
                                 int(props.get("split", 0)), bool(props.get("polarized", False)))

        def sample(self, scene, sampler, ray, medium=None, active=True):
            """(radiance, valid, AOV channels) along the camera ray (``FastCore.radiance``); 0 without a sun."""
            sun = sun_of(scene)
            width = dr.width(ray.o)
            if sun is None:
                return dr.zeros(mi.Spectrum, width), mi.Bool(True), [dr.zeros(mi.Float, width)] * len(self.aov_names())
            it = dr.zeros(mi.Interaction3f, width)
            it.p = ray.o
            it.wavelengths = ray.wavelengths
            ds, irradiance = sun.sample_direction(it, mi.Point2f(0.5, 0.5), active)
            L, aovs, first_depth, stokes = self.core.radiance(scene, sampler, ray.o, ray.d, ray.wavelengths, ds.d,
                                                              mi.UnpolarizedSpectrum(irradiance), mi.Bool(active))
            channels = []
            if self.core.aovs:
                channels = [c for value in aovs for c in film_channels(value, ray.wavelengths)] + [first_depth]
            if self.core.polarized:
                channels += [c for value in stokes for c in film_channels(value, ray.wavelengths)]
            return mi.Spectrum(L), mi.Bool(True), channels

        def aov_names(self):
            """The AOV channel names (``aov_names``), none without ``aovs`` or ``polarized``."""
            return aov_names(self.core.aovs, self.core.polarized)

        def to_string(self):
            """Mitsuba's description of the integrator."""
            return (f"FastIntegrator[max_depth={self.core.max_depth}, rr_depth={self.core.rr_depth}, "
                    f"ground_albedo={self.core.albedo}, split={self.core.split_count}]")

    return FastIntegrator


def integrator_class() -> type:
    """The ``FastIntegrator`` class of Mitsuba's current variant."""
    return _integrator_class(mi.variant())


def register_fast() -> None:
    """Register ``skyref_fast`` for the current variant (idempotent)."""
    cls = integrator_class()
    mi.register_integrator(PLUGIN, lambda props: cls(props))
