"""The spherical atmosphere as a Python ``mi.Medium``: plugin ``skyref_atmosphere``.

A heterogeneous, chromatic medium filling the sphere of the top of the atmosphere
(radius R_t around the planet centre c = (0, 0, −(R_g + h_obs)) of the observer-local
frame). At a point p it returns the atmosphere's local coefficients summed over
constituents (``JitAtmosphere``), with a constant majorant
Σ_c max_h ρ_c · βex,c(λ), so that σn = majorant − σt ≥ 0 everywhere. The ground
is not part of the medium: the scene builder adds it as a surface.

Mitsuba dictionary (XML takes the same names)::

    {"type": "skyref_atmosphere",
     "atmosphere": atmosphere_property(atmosphere),   # JSON string
     "observer_altitude": 2.0,                         # m
     "phase": {"type": "skyref_atmosphere_phase",
               "atmosphere": ..., "observer_altitude": 2.0}}

Works with ``volpath`` and ``volpathmis`` (the latter's spectral MIS matters for
chromatic extinction: it is the fair stock baseline there, README, "stock" integrators).
"""

from __future__ import annotations

from functools import cache

import drjit as dr
import mitsuba as mi

from skyref.plugins.jit_atmosphere import JitAtmosphere


#: Safety margin (relative to R_t) of the medium's bounding sphere over Mitsuba's float32 top
#: sphere, whose hits are off by tens of metres at planetary radii (R_t * 2^-24 and more).
TOP_MARGIN = 1e-5


def top_segment(atmosphere: JitAtmosphere, ray: mi.Ray3f) -> tuple[mi.Bool, mi.Float, mi.Float]:
    """Segment of a ray inside a sphere slightly larger than the top of the atmosphere.

    Computed in float64 with c = |q|² − R² = (h(o) − H)(|q| + R) free of cancellation, q the ray
    origin relative to the planet centre, R and H the enlarged sphere's radius and altitude
    (``TOP_MARGIN``).

    The start is never clipped (mint = 0): Mitsuba's Medium.transmittance_eval_pdf uses
    t = min(mei.t, si.t) − mint without clamping, so a surface met before mint (the float32
    top sphere re-hit just after entry, which happens for most entering rays) gives
    tr = pdf = exp(+majorant·(mint − si.t)) > 1 per channel, harmless for a grey majorant but a
    chromatic bias in volpathmis's spectral MIS. The exit uses the enlarged sphere so that
    maxt ≥ the shape's exit (else the sampled pass probability would not match tr).

    Parameters
    ----------
    atmosphere : JitAtmosphere
        The atmosphere (its top radius and the observer's r0).
    ray : mi.Ray3f
        Rays in the observer-local frame (m).

    Returns
    -------
    tuple of (mi.Bool, mi.Float, mi.Float)
        (hit, mint, maxt): where hit, mint = 0 and maxt the far crossing (m); elsewhere inf and −inf.
    """
    margin = TOP_MARGIN * atmosphere.atmosphere.top_radius
    r_top = atmosphere.atmosphere.top_radius + margin
    height = atmosphere.atmosphere.thickness + margin
    o = mi.Vector3d(ray.o)
    d = dr.normalize(mi.Vector3d(ray.d))
    q = o + mi.Vector3d(0.0, 0.0, atmosphere.r0)
    b = dr.dot(q, d)
    c = (atmosphere.altitude64(ray.o) - height) * (dr.norm(q) + r_top)
    discriminant = b * b - c
    hit = discriminant >= 0
    root = dr.sqrt(dr.maximum(discriminant, 0.0))
    # Stable far root of t² + 2bt + c = 0.
    far = dr.select(b <= 0, -b + root, c / (-b - root))
    hit &= far > 0
    return hit, mi.Float(dr.select(hit, 0.0, dr.inf)), mi.Float(dr.select(hit, far, -dr.inf))


@cache
def _medium_class(variant: str) -> type:
    """The medium class for ``variant`` (Python plugins belong to one variant)."""

    class AtmosphereMedium(mi.Medium):
        """Spherical atmosphere medium; see the module docstring."""

        def __init__(self, props: mi.Properties):
            mi.Medium.__init__(self, props)
            self.atmosphere = JitAtmosphere.from_props(props)
            self.m_is_homogeneous = False
            self.m_has_spectral_extinction = True

        def intersect_aabb(self, ray: mi.Ray3f):
            """(hit, mint, maxt) of the ray with the medium's bounding sphere (``top_segment``)."""
            return top_segment(self.atmosphere, ray)

        def get_majorant(self, mei: mi.MediumInteraction3f, active: mi.Bool = True):
            """The constant majorant Σ_c max_h ρ_c · βex,c(λ) (m⁻¹)."""
            return self.atmosphere.majorant(mei.wavelengths)

        def get_scattering_coefficients(self, mei: mi.MediumInteraction3f, active: mi.Bool = True):
            """(σs, σn, σt) at ``mei.p`` (m⁻¹), σn = majorant − σt."""
            sigma_s, sigma_t = self.atmosphere.coefficients(mei.p, mei.wavelengths)
            sigma_n = self.get_majorant(mei, active) - sigma_t
            zero = dr.zeros(mi.UnpolarizedSpectrum)
            return (dr.select(active, sigma_s, zero), dr.select(active, sigma_n, zero),
                    dr.select(active, sigma_t, zero))

        def to_string(self) -> str:
            """Mitsuba's description of the medium."""
            return f"AtmosphereMedium[{self.atmosphere.atmosphere.name}]"

    return AtmosphereMedium


def register_medium() -> None:
    """Register ``skyref_atmosphere`` for the current variant (idempotent)."""
    cls = _medium_class(mi.variant())
    mi.register_medium("skyref_atmosphere", lambda props: cls(props))
