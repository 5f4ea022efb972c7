import numpy as np
import pytest

from skyref.atmosphere.atmosphere import Atmosphere, Constituent
from skyref.atmosphere.coefficients import ConstantCoefficient, PowerLawCoefficient
from skyref.atmosphere.density import ExponentialDensity, LayeredDensity
from skyref.atmosphere.phase import HenyeyGreenstein, RayleighPhase
from skyref.errors import InputError

AIR = Constituent("air", ExponentialDensity(8000.0), scattering=PowerLawCoefficient(13.558e-6, 550.0, 4.0),
                  phase=RayleighPhase())
HAZE = Constituent("haze", ExponentialDensity(1200.0), scattering=ConstantCoefficient(4e-6),
                   absorption=ConstantCoefficient(1e-6), phase=HenyeyGreenstein(0.7))
OZONE = Constituent("ozone", LayeredDensity((10e3, 25e3, 40e3), (0.0, 1.0, 0.0)),
                    absorption=ConstantCoefficient(2e-6))
SKY = Atmosphere("test", 6360e3, 6420e3, 0.3, (AIR, HAZE, OZONE))


def test_coefficients_add_over_constituents_with_their_profiles():
    h = np.array([[0.0, 1200.0], [8000.0, 25e3]])
    wavelengths = np.array([440.0, 550.0, 680.0])
    sc = SKY.scattering_coefficient(h, wavelengths)
    ab = SKY.absorption_coefficient(h, wavelengths)
    assert sc.shape == ab.shape == (2, 2, 3)
    expected_sc = (np.exp(-h / 8000.0)[..., None] * 13.558e-6 * (wavelengths / 550.0) ** -4
                   + np.exp(-h / 1200.0)[..., None] * 4e-6)
    expected_ab = (np.exp(-h / 1200.0)[..., None] * 1e-6 + np.interp(h, [10e3, 25e3, 40e3], [0, 1, 0])[..., None] * 2e-6
                   + 0 * wavelengths)
    np.testing.assert_allclose(sc, expected_sc, rtol=1e-14)
    np.testing.assert_allclose(ab, expected_ab, rtol=1e-14)
    np.testing.assert_allclose(SKY.extinction_coefficient(h, wavelengths), sc + ab, rtol=1e-15)


def test_thickness_and_lookup():
    assert SKY.thickness == 60e3
    assert SKY.constituent("haze") is HAZE
    with pytest.raises(InputError, match="'smoke'"):
        SKY.constituent("smoke")


def test_dict_round_trip():
    assert Atmosphere.from_dict(SKY.to_dict()) == SKY


@pytest.mark.parametrize("edit, field", [
    (lambda d: d["planet"].pop("top_radius"), "planet.top_radius"),
    (lambda d: d.update(colour="blue"), "colour"),
    (lambda d: d["constituents"][0].update(colour="blue"), "constituents[0].colour"),
    (lambda d: d["constituents"][1].pop("phase"), "constituents.haze.phase"),
    (lambda d: d["planet"].update(ground_radius=-1.0), "planet.ground_radius"),
])
def test_bad_dicts_name_the_field(edit, field):
    data = SKY.to_dict()
    edit(data)
    with pytest.raises(InputError) as error:
        Atmosphere.from_dict(data)
    assert error.value.field == field
