"""The fast integrator's polarised estimate (plugins/fast.py, "Polarisation") against the float64 polarised
single-scattering quadrature (its multiple scattering against the corrected Coulson, Dave & Sekera tables:
tests/validate/checks/test_coulson_check.py)."""

import dataclasses
import math

import numpy as np
import pytest

from skyref.atmosphere.presets import load_atmosphere
from skyref.scenes.case import Case, sun_direction
from skyref.scenes.render import render_case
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


@pytest.mark.parametrize("sun_zenith, depolarisation", [(0.0, 0.0), (30.0, 0.03), (30.0, 0.1)])
def test_a_depolarising_layer_agrees_with_the_vector_solver(sun_zenith, depolarisation):
    """The IPRT case A1 set-ups (Emde et al. 2015, JQSRT 164, 8: one Rayleigh layer, τ = 0.5, black surface;
    the sun overhead without depolarisation, 30° from the zenith with depolarisation 0.03 and 0.1; azimuths from
    the sun's): sky views at the bottom and views down at the top, rendered in the plane-parallel limit, against
    ``validate.plane_parallel_vector`` — I within 0.5 % + 3σ, Q/I and U/I within 0.005 + 3σ, the
    ``coulson-vector`` check's tolerances."""
    from skyref.atmosphere.phase import RayleighPhase
    from skyref.validate.checks.coulson import in_solver_frame, score, slab_atmosphere
    from skyref.validate.checks.plane_parallel import TOP_OBSERVER
    from skyref.validate.plane_parallel_vector import Layer, Slab, solve

    slab = slab_atmosphere(0.0, tau=0.5, depolarisation=depolarisation)
    solution = solve(Slab((Layer(0.5, 1.0, RayleighPhase(depolarisation)),), 0.0),
                     math.cos(math.radians(sun_zenith)), streams=16, azimuths=16)
    for altitude, views, expected in (
            (0.0, [(60, 40), (30, 110), (80, 200)], solution.sky_stokes),
            (TOP_OBSERVER, [(-60, 40), (-30, 110), (-75, 200)], solution.reflected_stokes)):
        case = directions_case(slab, views, 90.0 - sun_zenith, altitude=altitude)
        rendered = render_case(case, 2 ** 15, pass_spp=2 ** 11, seed=21)
        stokes, stderr = (x[:, 1] for x in stokes_of(rendered))
        mu = np.sin(np.radians(np.abs([e for e, _ in views])))
        reference = expected(mu, np.radians([a for _, a in views]))[:, :3]
        stokes, stderr = in_solver_frame(-np.array(case.camera["directions"]), np.radians([a for _, a in views]),
                                         stokes, stderr)
        assert score(reference, stokes, stderr) <= 1.0, (reference, stokes, stderr)
