"""The fast integrator's polarised estimate (plugins/fast.py, "Polarisation") against the float64 polarised
single-scattering quadrature and, in the plane-parallel limit, the corrected Coulson, Dave & Sekera tables."""

import dataclasses
import math

import numpy as np
import pytest

from skyref.atmosphere.atmosphere import Atmosphere, Constituent
from skyref.atmosphere.coefficients import ConstantCoefficient
from skyref.atmosphere.density import ConstantDensity
from skyref.atmosphere.phase import RayleighPhase
from skyref.atmosphere.presets import load_atmosphere
from skyref.atmosphere.stokes import basis_angle, meridian_basis, rotation_matrix
from skyref.scenes.case import Case, sun_direction
from skyref.scenes.render import render_case
from skyref.validate.checks.plane_parallel import PLANET_RADIUS, THICKNESS, TOP_OBSERVER
from skyref.validate.coulson_tables import MU_SUN, TABLES, TAU, reflected_stokes
from skyref.validate.single_scattering import single_scattering_stokes

PHYSICAL = load_atmosphere("earth-physical").with_albedo(0.0)   # depolarised Rayleigh, Cornette–Shanks aerosol
#: (elevation, azimuth from the sun) of the views (degrees).
VIEWS = [(90, 0), (45, 0), (20, 180), (70, 180), (30, 90), (10, 60)]


def directions_case(atmosphere, views, sun_elevation, altitude=2.0, polarized=True) -> Case:
    dirs = [sun_direction(math.radians(e), math.radians(a)).tolist() for e, a in views]
    camera = {"projection": "directions", "width": len(dirs), "height": 1, "directions": dirs}
    return Case(atmosphere, math.radians(sun_elevation), observer_altitude=altitude, camera=camera,
                polarized=polarized)


def stokes_of(rendered) -> tuple[np.ndarray, np.ndarray]:
    """(I, Q, U) and their standard errors, shape (views, 3 channels, 3 components)."""
    means = [rendered.radiance[0]] + [rendered.aovs[name][0][0] for name in ("S1", "S2")]
    errors = [rendered.stderr[0]] + [rendered.aovs[name][1][0] for name in ("S1", "S2")]
    return np.stack(means, axis=-1), np.stack(errors, axis=-1)


def test_single_scattering_is_the_polarised_quadrature():
    case = directions_case(PHYSICAL, VIEWS, 10.0)
    rendered = render_case(case, 4096, max_depth=2, pass_spp=256, seed=3)
    stokes, stderr = stokes_of(rendered)
    expected = np.stack([single_scattering_stokes(PHYSICAL, 2.0, case.sun_direction, np.array(d), case.wavelengths)
                         for d in case.camera["directions"]])
    z = (stokes - expected) / np.maximum(stderr, 1e-7 * expected[..., :1])   # U = 0 exactly in the principal plane
    assert np.all(np.abs(z) < 4.5), np.round(z, 1)
    assert np.all(stderr[..., 0] < 0.01 * expected[..., 0])
    assert "S3" in rendered.aovs and np.allclose(rendered.aovs["S3"][0], 0.0, atol=1e-9)


def test_the_scalar_render_is_unchanged_by_the_option():
    case = directions_case(PHYSICAL, VIEWS[:2], 30.0, polarized=False)
    scalar = render_case(case, 64, max_depth=2, pass_spp=64, seed=5)
    polarised = render_case(dataclasses.replace(case, polarized=True), 64, max_depth=2, pass_spp=64, seed=5)
    assert not scalar.aovs
    # Single scattering of unpolarised sunlight: the intensity is the scalar one, path for path.
    np.testing.assert_allclose(polarised.radiance, scalar.radiance, rtol=1e-6)


def slab_atmosphere(albedo: float) -> Atmosphere:
    """The Coulson layer (``validate.coulson_tables``) as a grey slab on the plane-parallel check's huge planet."""
    constituent = Constituent("rayleigh", ConstantDensity(), scattering=ConstantCoefficient(TAU / THICKNESS),
                              phase=RayleighPhase(0.0))
    return Atmosphere("coulson", PLANET_RADIUS, PLANET_RADIUS + THICKNESS, albedo, (constituent,))


@pytest.mark.parametrize("albedo", sorted(TABLES))
def test_the_corrected_coulson_tables_are_reproduced(albedo):
    """Within 0.5 % + 3σ in I and 0.005 + 3σ in Q/I and U/I (issue 17), the views not grazing (μ ≥ 0.4)."""
    mu, azimuth, published = reflected_stokes(albedo)
    keep = mu >= 0.4
    mu, azimuth, published = mu[keep], azimuth[keep], published[keep]
    views = [(-math.degrees(math.asin(m)), math.degrees(a)) for m, a in zip(mu, azimuth)]
    case = directions_case(slab_atmosphere(albedo), views, math.degrees(math.asin(MU_SUN)), altitude=TOP_OBSERVER)
    stokes, stderr = stokes_of(render_case(case, 2 ** 16, pass_spp=2 ** 12, seed=11))
    stokes, stderr = stokes[:, 1], stderr[:, 1]                       # a grey slab: every channel alike
    light = -np.array(case.camera["directions"])                      # reflected light travels up, to the eye
    published_frame = np.stack([mu * np.cos(azimuth), mu * np.sin(azimuth), -np.sqrt(1 - mu * mu)], axis=-1)
    turn = rotation_matrix(basis_angle(light, meridian_basis(light), published_frame))[:, 1:3, 1:3]
    stokes[:, 1:] = np.einsum("nij,nj->ni", turn, stokes[:, 1:])
    intensity = published[:, 0]
    assert np.all(np.abs(stokes[:, 0] - intensity) <= 0.005 * intensity + 3 * stderr[:, 0])
    ratio_error = np.abs(stokes[:, 1:] / stokes[:, :1] - published[:, 1:] / published[:, :1])
    assert np.all(ratio_error <= 0.005 + 3 * stderr[:, 1:] / intensity[:, None])
    assert np.all(stderr[:, 0] < 0.003 * intensity)
