"""The model interface's conventions: the spectral aerial transmittance is the one the references use,
rgb(E_TOA·T)/rgb(E_TOA), for every model and whatever the sun does."""

import math

import numpy as np
import pytest

from skyref.validate.registry import get_model
from skyref.atmosphere.models.base import aerial_in_mode
from skyref.atmosphere.presets import load_atmosphere
from skyref.atmosphere.spectrum import SPECTRAL_WAVELENGTHS, cie_xyz, solar_irradiance, xyz_to_rec709
from skyref.scenes.case import Case
from skyref.scenes.render import sun_rec709

EARTH = load_atmosphere("earth-bruneton")
VIEWS = np.array([[1.0, 0.0, 0.0], [0.0, 0.96, 0.28], [-0.6, 0.0, -0.8]])
DISTANCES = np.array([5e3, 3e4, 120.0])


def reference_transmittance(spectral_t: np.ndarray) -> np.ndarray:
    """What a reference's transmittance.* holds for a view segment of transmittance T(λ): the Rec.709
    of the top-of-atmosphere sun attenuated by it over that of the sun (``scenes.render.aov_layers``)."""
    e = solar_irradiance(SPECTRAL_WAVELENGTHS)
    return xyz_to_rec709(cie_xyz(spectral_t * e, SPECTRAL_WAVELENGTHS)) / sun_rec709()


def test_spectral_transmittance_is_the_references_reduction():
    case = Case(EARTH, math.radians(20.0), mode="spectral")
    spectral_t = np.exp(-np.outer([0.1, 0.7], (SPECTRAL_WAVELENGTHS / 550.0) ** -4))
    transmittance, _ = aerial_in_mode(case, spectral_t, np.zeros_like(spectral_t))
    np.testing.assert_allclose(transmittance, reference_transmittance(spectral_t), rtol=1e-12)
    flat = np.ones((1, len(SPECTRAL_WAVELENGTHS)))
    grey, _ = aerial_in_mode(case, 0.3 * flat, 0 * flat)
    np.testing.assert_allclose(grey, 0.3, rtol=1e-12)


def test_rgb_mode_is_unchanged():
    case = Case(EARTH, math.radians(20.0))
    t, inscatter = np.array([[0.9, 0.8, 0.6]]), np.array([[0.01, 0.02, 0.03]])
    assert aerial_in_mode(case, t, inscatter)[0] is t and aerial_in_mode(case, t, inscatter)[1] is inscatter


@pytest.mark.parametrize("name", ["hoffman-preetham-2002", "nishita-1993"])
def test_a_models_spectral_transmittance_does_not_depend_on_the_sun(name):
    # The view segment's T does not involve the sun (Hoffman–Preetham's constant density, Nishita's exact
    # optical depth): weighting the reduction by the sunlight at the observer would make it depend on the
    # sun's elevation, and differ from the reference's.
    model = get_model(name)
    low, high = (model.aerial_perspective(Case(EARTH, math.radians(elevation), mode="spectral"), VIEWS, DISTANCES)[0]
                 for elevation in (2.0, 60.0))
    np.testing.assert_allclose(low, high, rtol=1e-12)
    spectral_t = (model.spectral_aerial if hasattr(model, "spectral_aerial") else model.spectral)(
        Case(EARTH, math.radians(60.0), mode="spectral"), VIEWS, DISTANCES)[0]
    np.testing.assert_allclose(high, reference_transmittance(spectral_t), rtol=1e-12)
