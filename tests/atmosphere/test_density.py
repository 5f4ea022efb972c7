import numpy as np
import pytest
from scipy.integrate import quad

from skyref.atmosphere.density import (PROFILES, ConstantDensity, DensityProfile, ExponentialDensity, LayeredDensity,
                                       density_from_dict)
from skyref.errors import InputError


def test_exponential_is_one_at_ground_and_decays_by_e_per_scale_height():
    rho = ExponentialDensity(8000.0)
    assert rho(0.0) == 1.0
    np.testing.assert_allclose(rho(np.array([8000.0, 16000.0])), [np.exp(-1), np.exp(-2)], rtol=1e-15)


def test_ozone_tent_integrates_to_15_km():
    tent = LayeredDensity((10e3, 25e3, 40e3), (0.0, 1.0, 0.0))
    column, _ = quad(tent, 0.0, 60e3, points=tent.breakpoints)
    assert column == pytest.approx(15e3, rel=1e-12)
    assert tent(25e3) == 1.0 and tent(5e3) == 0.0 and tent(50e3) == 0.0
    assert tent(17.5e3) == pytest.approx(0.5)


def test_constant_density():
    assert np.all(ConstantDensity()(np.array([0.0, 1e5])) == 1.0)


def test_peaks_are_the_maxima_above_the_ground():
    assert ExponentialDensity(8000.0).peak == ConstantDensity().peak == 1.0
    assert LayeredDensity((0.0, 1e3, 2e3), (0.5, 2.0, 0.0)).peak == 2.0


def test_quadrature_levels():
    """An exponential profile: every 6 scale heights below 14 (or the top); a layered one: its corners inside."""
    assert ExponentialDensity(8000.0).levels(60e3) == (48e3,)
    assert ExponentialDensity(1000.0).levels(60e3) == (6e3, 12e3)
    assert ConstantDensity().levels(60e3) == ()
    assert LayeredDensity((0.0, 10e3, 25e3, 70e3), (0.0, 1.0, 0.0, 0.0)).levels(60e3) == (10e3, 25e3)


def test_the_toml_types_are_the_classes():
    assert PROFILES == {"exponential": ExponentialDensity, "constant": ConstantDensity, "layers": LayeredDensity}
    with pytest.raises(TypeError, match="already"):
        type("Again", (DensityProfile,), {}, kind="layers")


@pytest.mark.parametrize("profile", [ExponentialDensity(1200.0), ConstantDensity(),
                                     LayeredDensity((0.0, 1e3), (2.0, 0.5))])
def test_round_trip(profile):
    assert density_from_dict(profile.to_dict()) == profile


@pytest.mark.parametrize("table, field", [
    ({"type": "exponential", "scale_height": -8000.0}, "density.scale_height"),
    ({"type": "exponential", "scale_height": float("nan")}, "density.scale_height"),
    ({"type": "layers", "altitudes": [0.0, 0.0], "values": [1.0, 1.0]}, "density.altitudes"),
    ({"type": "layers", "altitudes": [0.0, 1.0], "values": [1.0, -1.0]}, "density.values"),
    ({"type": "cubic"}, "density.type"),
    ({"type": "exponential"}, "density"),
])
def test_bad_profiles_name_the_field(table, field):
    with pytest.raises(InputError) as error:
        density_from_dict(table)
    assert error.value.field == field
    assert field in str(error.value)
