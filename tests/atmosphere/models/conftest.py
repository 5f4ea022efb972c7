"""Shared checks of the model tests."""

import math

import numpy as np
import pytest

from skyref.atmosphere.atmosphere import Atmosphere, Constituent
from skyref.atmosphere.density import ExponentialDensity, LayeredDensity
from skyref.atmosphere.phase import IsotropicPhase, RayleighPhase
from skyref.scenes.case import Case


def void_atmosphere(like: Atmosphere, albedo: float = 0.0) -> Atmosphere:
    """An atmosphere with the planet of ``like`` and constituents that neither scatter nor absorb.

    A Rayleigh-phase and an isotropic constituent of zero coefficients (both scattering groups of the
    models that tell them apart) and an absorber of zero density.
    """
    return Atmosphere("void", like.ground_radius, like.top_radius, albedo, (
        Constituent("no rayleigh", ExponentialDensity(8000.0), phase=RayleighPhase()),
        Constituent("nothing", ExponentialDensity(8000.0), phase=IsotropicPhase()),
        Constituent("no layer", LayeredDensity((0.0, 1e4), (0.0, 0.0)))))


#: (sun elevation °, observer altitude m, the sun's transmittance): above the horizon, and
#: below it, where the planet hides the sun.
SUNS = ((30.0, 2.0, 1.0), (-3.0, 2.0, 0.0))


def check_black_without_air(model, like: Atmosphere, directions: np.ndarray, suns=SUNS, albedo: float = 0.0,
                            modes=("rgb",), distances=(5e4,)) -> None:
    """Check a model on air that neither scatters nor absorbs (``void_atmosphere``): the models' no-air test.

    What ``tests/validate/test_contract.py`` does not cover: constituents that are there but empty (the
    contract's airless planet has none), ``directions`` below the horizon, suns below it (``suns``: elevation,
    altitude, expected transmittance, or None to skip it for a model without a sun), an observer in space,
    a ground ``albedo``, exact zeros. Without air: a black sky, aerial transmittance 1 (exact in rgb mode,
    to 1e-13 in spectral mode, a ratio of Rec.709 values) and no inscatter at each of ``distances`` (m),
    in each of ``modes``.
    """
    void = void_atmosphere(like, albedo)
    for mode in modes:
        for elevation, altitude, sun in suns:
            case = Case(void, math.radians(elevation), observer_altitude=altitude, mode=mode)
            np.testing.assert_array_equal(model.sky_radiance(case, directions), 0.0)
            for distance in distances:
                t, inscatter = model.aerial_perspective(case, directions, distance)
                if mode == "rgb":
                    np.testing.assert_array_equal(t, 1.0)
                else:
                    np.testing.assert_allclose(t, 1.0, rtol=1e-13)
                np.testing.assert_array_equal(inscatter, 0.0)
            if sun is not None:
                np.testing.assert_array_equal(model.sun_transmittance(case), sun)


@pytest.fixture
def black_without_air():
    """``check_black_without_air`` as a fixture (test modules are not importable packages)."""
    return check_black_without_air


@pytest.fixture
def void():
    """``void_atmosphere`` as a fixture."""
    return void_atmosphere
