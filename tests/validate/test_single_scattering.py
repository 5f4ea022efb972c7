"""The single-scattering Stokes quadrature against the identities of singly scattered skylight."""

import dataclasses
import math

import numpy as np
import pytest

from skyref.atmosphere.arrays import NUMPY
from skyref.atmosphere.presets import load_atmosphere
from skyref.atmosphere.spectrum import RGB_WAVELENGTHS
from skyref.atmosphere.stokes import angle_of_linear_polarisation, degree_of_linear_polarisation, meridian_basis
from skyref.validate.single_scattering import single_scattering_radiance, single_scattering_stokes

WAVELENGTHS = np.array(RGB_WAVELENGTHS)
PHYSICAL = load_atmosphere("earth-physical")          # depolarised Rayleigh (ρ = 0.0283), aerosols, ozone
AIR = dataclasses.replace(PHYSICAL, constituents=tuple(c for c in PHYSICAL.constituents if c.name == "rayleigh"))
SUN = np.array([math.cos(math.radians(20)), 0.0, math.sin(math.radians(20))])


def direction(elevation_deg: float, azimuth_deg: float) -> np.ndarray:
    e, a = math.radians(elevation_deg), math.radians(azimuth_deg)
    return np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])


def stokes(atmosphere, view: np.ndarray) -> np.ndarray:
    return single_scattering_stokes(atmosphere, 2.0, SUN, view, WAVELENGTHS)


def test_air_alone_polarises_light_at_90_degrees_from_the_sun_to_its_limit():
    rho = AIR.constituents[0].phase.depolarisation
    view = np.cross(SUN, [0.0, 1.0, 0.0])
    view /= np.linalg.norm(view)                                    # 90° from the sun, in the principal plane
    np.testing.assert_allclose(degree_of_linear_polarisation(stokes(AIR, view)), (1 - rho) / (1 + rho), rtol=1e-10)


def test_the_intensity_is_the_scalar_single_scattering():
    view = direction(35.0, 120.0)
    np.testing.assert_allclose(stokes(PHYSICAL, view)[:, 0],
                               single_scattering_radiance(PHYSICAL, 2.0, SUN, view, WAVELENGTHS), rtol=1e-12)


@pytest.mark.parametrize("elevation", [5.0, 60.0, 150.0])
def test_in_the_principal_plane_u_is_zero_and_the_polarisation_is_horizontal(elevation):
    """Referred to the meridian (here the plane of the sun), the polarisation is perpendicular to it: Q < 0."""
    s = stokes(PHYSICAL, direction(elevation, 0.0))
    np.testing.assert_allclose(s[:, 2], 0.0, atol=1e-12 * np.max(s[:, 0]))
    assert np.all(s[:, 1] < 0)


def test_the_polarisation_is_perpendicular_to_the_plane_of_the_sun_and_the_view():
    view = direction(40.0, 75.0)
    s = stokes(PHYSICAL, view)
    d = -view
    e1 = meridian_basis(d)
    chi = angle_of_linear_polarisation(s)
    p = np.cos(chi)[:, None] * e1 + np.sin(chi)[:, None] * np.cross(d, e1)
    normal = np.cross(SUN, view) / np.linalg.norm(np.cross(SUN, view))
    np.testing.assert_allclose(np.abs(p @ normal), 1.0, atol=1e-12)


def test_aerosols_dilute_the_polarisation_of_the_air():
    """The mixture's degree is the air's −P12/P11 times the air's share of the scattered light: below it."""
    view = direction(40.0, 75.0)
    s = stokes(PHYSICAL, view)
    air = PHYSICAL.constituents[0].phase.matrix(NUMPY, np.array(float(SUN @ view)))
    degree = degree_of_linear_polarisation(s)
    assert np.all(degree < -air.p12 / air.p11) and np.all(degree > 0.05)
