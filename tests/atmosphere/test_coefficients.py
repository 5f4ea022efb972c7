import numpy as np
import pytest

from skyref.atmosphere.atmosphere import coefficient_from_dict
from skyref.atmosphere.coefficients import ConstantCoefficient, PowerLawCoefficient, TabulatedCoefficient
from skyref.errors import InputError


def test_power_law_reproduces_bruneton_rayleigh():
    # Bruneton 2017: 5.802, 13.558, 33.1 e-6 m^-1 at 680, 550, 440 nm is a lambda^-4 law.
    beta = PowerLawCoefficient(33.1e-6, 440.0, 4.0)
    np.testing.assert_allclose(beta(np.array([680.0, 550.0, 440.0])), [5.802e-6, 13.558e-6, 33.1e-6], rtol=2e-4)


def test_tabulated_interpolates_linearly_and_refuses_to_extrapolate():
    table = TabulatedCoefficient((400.0, 500.0), (1.0, 3.0))
    assert table(np.array([450.0]))[0] == pytest.approx(2.0)
    with pytest.raises(InputError, match="wavelength"):
        table(np.array([600.0]))


@pytest.mark.parametrize("coefficient", [ConstantCoefficient(2e-6), PowerLawCoefficient(1e-5, 550.0, 1.3),
                                         TabulatedCoefficient((400.0, 500.0, 700.0), (1.0, 2.0, 0.5))])
def test_round_trip(coefficient):
    data = coefficient.to_dict()
    assert coefficient_from_dict({k: (list(v) if isinstance(v, tuple) else v) for k, v in data.items()}) == coefficient


@pytest.mark.parametrize("table, field", [
    ({"type": "constant", "value": -1.0}, "coefficient.value"),
    ({"type": "power_law", "value": 1.0, "wavelength": 0.0, "exponent": 4.0}, "coefficient.wavelength"),
    ({"type": "tabulated", "wavelengths": [500.0, 400.0], "values": [1.0, 1.0]}, "coefficient.wavelengths"),
    ({"type": "magic"}, "coefficient.type"),
    ({"type": "constant", "valu": 1.0}, "coefficient.valu"),
])
def test_bad_coefficients_name_the_field(table, field):
    with pytest.raises(InputError) as error:
        coefficient_from_dict(table)
    assert error.value.field == field
