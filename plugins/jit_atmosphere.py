"""The atmosphere evaluated in Dr.Jit, shared by the medium and phase plugins.

Positions are in the observer-local frame: observer at the origin, +Z the local
zenith, planet centre at c = (0, 0, −r0) with r0 = R_g + h_obs. Altitude is
computed without cancellation, in float64, by ``skyref.atmosphere.planet.point_altitude``:

    h = h_obs + (|p|² + 2 r0 p_z) / (|p − c| + r0).

Spectral coefficients: in RGB variants the channels are the ``rgb`` mode's
wavelengths (680, 550, 440 nm); in spectral variants β(λ) is tabulated every
1 nm over Mitsuba's 360–830 nm and linearly interpolated at the sampled
wavelengths. Densities are evaluated at max(h, 0), so points a hair below the
tessellated ground never exceed the majorant.

Plugins receive the atmosphere as a JSON string property ``atmosphere``
(``Atmosphere.to_dict()``) and the observer altitude ``observer_altitude`` (m).
"""

from __future__ import annotations

import json

import drjit as dr
import mitsuba as mi
import numpy as np

from skyref.atmosphere.arrays import drjit_namespace
from skyref.atmosphere.atmosphere import Atmosphere
from skyref.atmosphere.density import DensityProfile
from skyref.atmosphere.planet import point_altitude
from skyref.atmosphere.spectrum import RGB_WAVELENGTHS
from skyref.errors import InputError, non_negative

#: Wavelength table of spectral variants (nm): Mitsuba samples 360–830 nm.
TABLE_WAVELENGTHS = np.arange(360.0, 831.0, 1.0)


def atmosphere_property(atmosphere: Atmosphere) -> str:
    """The ``atmosphere`` plugin property: the atmosphere as a JSON string (``Atmosphere.to_dict()``)."""
    return json.dumps(atmosphere.to_dict())


def is_spectral() -> bool:
    """True in Mitsuba's spectral variants (radiance at sampled wavelengths)."""
    return "spectral" in mi.variant()


def density(profile: DensityProfile, h: mi.Float) -> mi.Float:
    """Density ρ(h) of a profile, by the profile's own kernel in Dr.Jit.

    Parameters
    ----------
    profile : DensityProfile
        The density profile.
    h : mi.Float
        Altitudes above the ground (m), ≥ 0.

    Returns
    -------
    mi.Float
        ρ(h), dimensionless.
    """
    return profile.rho(drjit_namespace(), h)


class SpectralTable:
    """One coefficient β(λ) as Mitsuba spectra.

    Constant in RGB variants (the ``rgb`` mode's wavelengths), a 1 nm table interpolated at the ray's
    wavelengths in spectral variants.
    """

    def __init__(self, values_at):
        if is_spectral():
            self.table = mi.Float(values_at(TABLE_WAVELENGTHS))
        else:
            self.rgb = mi.ScalarColor3f(values_at(np.array(RGB_WAVELENGTHS)))

    def __call__(self, wavelengths) -> mi.UnpolarizedSpectrum:
        """β at the lanes' wavelengths (nm; ignored in RGB variants), in the coefficient's unit (m⁻¹)."""
        if not is_spectral():
            return mi.UnpolarizedSpectrum(self.rgb)
        channels = dr.size_v(mi.UnpolarizedSpectrum)
        return mi.UnpolarizedSpectrum([self.interpolated(wavelengths[k]) for k in range(channels)])

    def interpolated(self, wavelength: mi.Float) -> mi.Float:
        """Table linearly interpolated at one channel's wavelengths.

        Parameters
        ----------
        wavelength : mi.Float
            Wavelengths (nm), clipped to the table's 360–830 nm.

        Returns
        -------
        mi.Float
            β(λ), in the coefficient's unit (m⁻¹).
        """
        x = dr.clip(wavelength - TABLE_WAVELENGTHS[0], 0.0, len(TABLE_WAVELENGTHS) - 1.0001)
        i = mi.UInt32(dr.floor(x))
        low, high = dr.gather(mi.Float, self.table, i), dr.gather(mi.Float, self.table, i + 1)
        return dr.lerp(low, high, x - dr.floor(x))


class JitAtmosphere:
    """Local scattering and extinction coefficients of an ``Atmosphere`` in Dr.Jit."""

    def __init__(self, atmosphere: Atmosphere, observer_altitude: float):
        self.atmosphere = atmosphere
        self.observer_altitude = non_negative("observer_altitude", observer_altitude)
        self.r0 = atmosphere.ground_radius + self.observer_altitude
        self.profiles = [c.density for c in atmosphere.constituents]
        self.scattering = [SpectralTable(c.scattering) for c in atmosphere.constituents]
        self.extinction = [SpectralTable(c.extinction) for c in atmosphere.constituents]

    @classmethod
    def from_props(cls, props: mi.Properties) -> "JitAtmosphere":
        """The atmosphere of a plugin's properties.

        Parameters
        ----------
        props : mi.Properties
            ``atmosphere`` (JSON string, ``atmosphere_property``) and ``observer_altitude`` (m, default 0).

        Returns
        -------
        JitAtmosphere
            The atmosphere in Dr.Jit.

        Raises
        ------
        InputError
            If ``atmosphere`` is missing or the observer altitude is negative.
        """
        if "atmosphere" not in props:
            raise InputError("atmosphere", None, "the plugin needs an 'atmosphere' JSON string")
        atmosphere = Atmosphere.from_dict(json.loads(props["atmosphere"]))
        return cls(atmosphere, props.get("observer_altitude", 0.0))

    def altitude64(self, p: mi.Point3f) -> mi.Float64:
        """Altitude above the ground of points, in float64 (``planet.point_altitude``).

        Parameters
        ----------
        p : mi.Point3f
            Points in the observer-local frame (m).

        Returns
        -------
        mi.Float64
            h (m).
        """
        x, y, z = (mi.Float64(c) for c in (p.x, p.y, p.z))
        return point_altitude(drjit_namespace(), x, y, z, self.observer_altitude, self.atmosphere.ground_radius)

    def altitude(self, p: mi.Point3f) -> mi.Float:
        """Altitude above the ground (m, float32) of points in the observer-local frame (m)."""
        return mi.Float(self.altitude64(p))

    def densities(self, p: mi.Point3f) -> list[mi.Float]:
        """Density ρ_c at points p (observer-local frame, m) of each constituent, dimensionless, at max(h, 0)."""
        h = dr.maximum(self.altitude(p), 0.0)
        return [density(profile, h) for profile in self.profiles]

    def scattering_coefficients(self, p: mi.Point3f, wavelengths) -> list[mi.UnpolarizedSpectrum]:
        """Scattering coefficient βsc,c(h, λ) = ρ_c(h)·βsc,c(λ) of each constituent.

        Parameters
        ----------
        p : mi.Point3f
            Points in the observer-local frame (m).
        wavelengths : Mitsuba wavelengths
            The lanes' wavelengths (nm; ignored in RGB variants).

        Returns
        -------
        list of mi.UnpolarizedSpectrum
            βsc,c (m⁻¹), one per constituent.
        """
        return [rho * beta(wavelengths) for rho, beta in zip(self.densities(p), self.scattering)]

    def coefficients(self, p: mi.Point3f, wavelengths) -> tuple[mi.UnpolarizedSpectrum, mi.UnpolarizedSpectrum]:
        """Total scattering and extinction coefficients at points.

        βsc(h, λ) = Σ_c ρ_c(h)·βsc,c(λ) (Hoffman & Preetham 2002, Eq. 8) and
        βex(h, λ) = Σ_c ρ_c(h)·βex,c(λ) = βsc + βab (Eq. 9).

        Parameters
        ----------
        p : mi.Point3f
            Points in the observer-local frame (m).
        wavelengths : Mitsuba wavelengths
            The lanes' wavelengths (nm; ignored in RGB variants).

        Returns
        -------
        tuple of mi.UnpolarizedSpectrum
            (βsc, βex), m⁻¹.
        """
        rhos = self.densities(p)
        sigma_s = sum(rho * beta(wavelengths) for rho, beta in zip(rhos, self.scattering))
        sigma_t = sum(rho * beta(wavelengths) for rho, beta in zip(rhos, self.extinction))
        return sigma_s, sigma_t

    def majorant(self, wavelengths) -> mi.UnpolarizedSpectrum:
        """Majorant Σ_c max_h ρ_c · βex,c(λ) ≥ βex(h, λ) everywhere, m⁻¹, at the lanes' wavelengths (nm)."""
        return sum(profile.peak * beta(wavelengths)
                   for profile, beta in zip(self.profiles, self.extinction))
