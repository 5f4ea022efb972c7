import numpy as np
import pytest

from skyref.atmosphere.atmosphere import coefficient_from_dict
from skyref.atmosphere.density import LayeredDensity
from skyref.atmosphere.ozone import (CROSS_SECTION_FILE, DOBSON_UNIT, OzoneAbsorption, ozone_cross_section,
                                     peak_number_density)
from skyref.errors import InputError

TENT = LayeredDensity((10e3, 25e3, 40e3), (0.0, 1.0, 0.0))


def test_table_is_bruneton_kozonecrosssection():
    rows = [r for r in CROSS_SECTION_FILE.read_text().splitlines() if not r.startswith("#")]
    assert rows[0] == "wavelength_nm,cross_section_m2"
    wavelengths, values = np.loadtxt(rows[1:], delimiter=",", unpack=True)
    np.testing.assert_array_equal(wavelengths, np.arange(360.0, 831.0, 10.0))
    # First, Chappuis-peak and last entries of kOzoneCrossSection in Bruneton's demo.cc.
    assert (values[0], values[24], values[-1]) == (1.18e-27, 5.019e-25, 7.105e-27)
    assert wavelengths[np.argmax(values)] == 600.0
    np.testing.assert_array_equal(ozone_cross_section(wavelengths), values)


def test_bruneton_preset_values_to_three_significant_figures():
    # Bruneton 2017 demo: 300 DU over the 10-25-40 km tent (∫ρ dh = 15 km) gives
    # 0.650, 1.881, 0.085 (1e-6 m⁻¹) at 680, 550, 440 nm.
    ozone = OzoneAbsorption.from_column(300.0, 15000.0)
    assert ozone.number_density == pytest.approx(300 * 2.687e20 / 15000, rel=1e-15)
    beta = ozone(np.array([680.0, 550.0, 440.0]))
    assert [f"{b:.3g}" for b in beta] == ["6.5e-07", "1.88e-06", "8.5e-08"]
    np.testing.assert_allclose(beta, [0.650e-6, 1.881e-6, 0.0850e-6], rtol=5e-4)


def test_column_of_the_tent_is_the_dobson_amount():
    altitudes = np.linspace(0.0, 50e3, 5001)  # the tent is piecewise linear: trapezoids are exact
    thickness = np.trapezoid(TENT(altitudes), altitudes)
    assert thickness == pytest.approx(15000.0, rel=1e-12)
    column = OzoneAbsorption.from_column(320.0, thickness).number_density * thickness
    assert column / DOBSON_UNIT == pytest.approx(320.0, rel=1e-12)
    assert peak_number_density(0.0, thickness) == 0.0


def test_linear_interpolation_between_table_entries():
    expected = 0.5 * (ozone_cross_section(550.0) + ozone_cross_section(560.0))
    assert float(ozone_cross_section(555.0)) == pytest.approx(float(expected), rel=1e-12)


def test_round_trip_through_the_coefficient_table():
    ozone = OzoneAbsorption(5.374e18)
    assert ozone.to_dict() == {"type": "ozone", "number_density": 5.374e18}
    assert coefficient_from_dict(ozone.to_dict()) == ozone


@pytest.mark.parametrize("wavelength", [359.0, 831.0, float("nan")])
def test_outside_the_table_raises_input_error(wavelength):
    with pytest.raises(InputError) as error:
        OzoneAbsorption(5.374e18)(np.array([550.0, wavelength]))
    assert error.value.field == "wavelength"


@pytest.mark.parametrize("number_density", [-1.0, float("nan"), "thick"])
def test_bad_number_density_raises_input_error(number_density):
    with pytest.raises(InputError) as error:
        OzoneAbsorption(number_density)
    assert error.value.field == "coefficient.number_density"


@pytest.mark.parametrize("dobson, thickness, field", [
    (-300.0, 15000.0, "coefficient.dobson"),
    (300.0, 0.0, "coefficient.profile_thickness_m"),
    (300.0, float("nan"), "coefficient.profile_thickness_m"),
])
def test_bad_column_raises_input_error(dobson, thickness, field):
    with pytest.raises(InputError) as error:
        OzoneAbsorption.from_column(dobson, thickness)
    assert error.value.field == field
