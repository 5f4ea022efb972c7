"""A stock integrator's polarised output in skyref's per-pixel meridian frame: plugin ``skyref_stokes``.

In Mitsuba's polarised variants an integrator's ``sample`` returns the Mueller matrix of the whole
path, from the emitter to the camera; the sun is unpolarised, so the Stokes vector reaching the
camera is its first column (``polarisation.mitsuba_stokes``). Mitsuba refers it to the implicit frame
``mueller.stokes_basis(−d)`` of the light's direction of travel −d, d the camera ray's direction
(``src/integrators/stokes.cpp`` says so and rotates it to the sensor's x axis; it also writes sRGB).
This integrator nests one of Mitsuba's integrators (``volpath``), re-refers that Stokes vector per
sample, along that sample's own ray, to the meridian reference ``meridian_vector(−d)`` of
``atmosphere.stokes.meridian_basis`` (L(α) of ``polarisation.frame_rotation``), and writes Q, U, V
as the AOVs ``S1``, ``S2``, ``S3`` of the fast integrator (``plugins.fast.STOKES_AOVS``, through its
``film_channels``: X, Y, Z over the sensors' wavelength density), so the two renders are read alike
(docs/CONTRACT.md). R, G, B are the film's intensity, which the rotation leaves as it is.

Mitsuba dictionary::

    {"type": "skyref_stokes", "nested": {"type": "volpath", "max_depth": -1}}

Polarised variants only (Mitsuba 3.9's ``volpathmis`` refuses them; ``volpath`` takes them).
Python subclasses of ``mi.SamplingIntegrator`` belong to the variant that was current when the class
was made, so the class is made once per variant.
"""

from __future__ import annotations

from functools import cache

import drjit as dr
import mitsuba as mi

from skyref.errors import InputError
from skyref.plugins.fast import aov_names, film_channels
from skyref.plugins.polarisation import apply, frame_rotation, meridian_vector, mitsuba_stokes, perpendicular

#: The Mitsuba plugin name.
PLUGIN = "skyref_stokes"


def meridian_stokes(path: mi.Spectrum, d: mi.Vector3f) -> tuple:
    """The Stokes vector a camera ray's path matrix brings, re-referred to the meridian.

    Parameters
    ----------
    path : mi.Spectrum
        The Mueller matrix a polarised integrator returns for the ray (emitter to camera).
    d : mi.Vector3f
        The camera ray's unit direction (the light travels along −d).

    Returns
    -------
    tuple of mi.UnpolarizedSpectrum
        (I, Q, U, V) of unit unpolarised emitted light, referred to ``meridian_vector(−d)``.
    """
    toward_camera = -d
    rotation = frame_rotation(toward_camera, perpendicular(toward_camera), meridian_vector(toward_camera))
    return apply(rotation, mitsuba_stokes(path))


@cache
def _integrator_class(variant: str) -> type:
    """Integrator class subclassing the current variant's ``mi.SamplingIntegrator``; ``variant`` keys the cache."""

    class StokesIntegrator(mi.SamplingIntegrator):
        """A nested Mitsuba integrator with Q, U, V in the meridian frame (see ``plugins.stokes``)."""

        def __init__(self, props: mi.Properties):
            mi.SamplingIntegrator.__init__(self, props)
            if not mi.is_polarized:
                raise InputError("variant", mi.variant(), "skyref_stokes needs a polarised variant")
            self.nested = props.get("nested", None)
            if not isinstance(self.nested, mi.SamplingIntegrator):
                raise InputError("nested", self.nested, "must be a sampling integrator")

        def sample(self, scene, sampler, ray, medium=None, active=True):
            """(path matrix, valid, S1–S3 channels) of the nested integrator along the camera ray."""
            path, valid, _ = self.nested.sample(scene, sampler, ray, medium, active)
            stokes = meridian_stokes(path, ray.d)
            channels = [c for value in stokes[1:] for c in film_channels(value, ray.wavelengths)]
            return path, valid, [dr.select(active, c, 0.0) for c in channels]

        def aov_names(self):
            """The Stokes channels S1–S3 (``plugins.fast.aov_names``)."""
            return aov_names(aovs=False, polarized=True)

        def to_string(self):
            """Mitsuba's description of the integrator."""
            return f"StokesIntegrator[nested={self.nested}]"

    return StokesIntegrator


def register_stokes() -> None:
    """Register ``skyref_stokes`` for the current variant (idempotent)."""
    cls = _integrator_class(mi.variant())
    mi.register_integrator(PLUGIN, lambda props: cls(props))
