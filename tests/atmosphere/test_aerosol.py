from dataclasses import replace

import numpy as np
import pytest

from skyref.atmosphere.aerosol import (JUNGE_EXPONENT, TurbidityAerosol, angstrom_coefficient,
                                       concentration_factor, mie_k_factor)
from skyref.atmosphere.atmosphere import coefficient_from_dict
from skyref.atmosphere.coefficients import PowerLawCoefficient
from skyref.errors import InputError

VISIBLE = np.linspace(360.0, 830.0, 48)
MIE_SCALE_HEIGHT = 1200.0  # m, the aerosol scale height of the seed paper and DESIGN.md


def test_coefficient_at_550_nm_by_hand():
    # Preetham, Shirley & Smits 1999, Appendix A.3, v = 4, K(550 nm) = 0.678:
    # T = 2: c = (0.6544·2 − 0.6510)e-16 = 0.6578e-16 cm = 0.6578e-18 m;
    #        (2π/550e-9 m)² = (1.142397e7)² = 1.305071e14 m⁻²;
    #        β = 0.434·π·0.6578e-18·1.305071e14·0.678 = 1.363451·8.584757e-5·0.678 = 7.93592e-5 m⁻¹.
    # T = 5: c = (3.2720 − 0.6510)e-16 = 2.6210e-16 cm,
    #        so β = 7.93592e-5·2.6210/0.6578 = 7.93592e-5·3.984494 = 3.16206e-4 m⁻¹.
    assert float(TurbidityAerosol(2.0)(550.0)) == pytest.approx(7.93592e-5, rel=1e-5)
    assert float(TurbidityAerosol(5.0)(550.0)) == pytest.approx(3.16206e-4, rel=1e-5)
    assert concentration_factor(2.0) == pytest.approx(0.6578e-16, rel=1e-12)


def test_wavelength_dependence_is_junge_modulo_k():
    beta = TurbidityAerosol(3.0)(VISIBLE)
    reduced = beta * VISIBLE ** (JUNGE_EXPONENT - 2.0) / mie_k_factor(VISIBLE)
    np.testing.assert_allclose(reduced, reduced[0], rtol=1e-12)
    np.testing.assert_allclose(mie_k_factor(np.array([450.0, 550.0, 680.0])), [0.666, 0.678, 0.686])
    assert np.all(np.diff(beta) < 0)  # bluer light is scattered more


@pytest.mark.parametrize("turbidity", [2.0, 3.0, 5.0, 8.0, 10.0])
def test_turbidity_is_the_ratio_of_optical_depths(turbidity):
    # Preetham et al. 1999 define T = (τ_m + τ_h)/τ_m. With τ_m(550 nm) = 0.0971 (Bodhaine et al. 1999
    # Eq. 30, sea level) and the 1.2 km haze layer, τ_h = β_M·H should be (T − 1)·τ_m.
    tau_haze = float(TurbidityAerosol(turbidity)(550.0)) * MIE_SCALE_HEIGHT
    assert tau_haze == pytest.approx((turbidity - 1.0) * 0.0971, rel=0.04)


def test_optical_depths_are_sane_and_grow_with_turbidity():
    tau = [float(TurbidityAerosol(t)(550.0)) * MIE_SCALE_HEIGHT for t in range(2, 11)]
    assert 0.05 < tau[0] < 0.15  # T = 2: a clear day
    assert tau[-1] > 5 * tau[0]  # T = 10: thick haze
    assert np.all(np.diff(tau) > 0)
    assert float(TurbidityAerosol(1.0)(550.0)) * MIE_SCALE_HEIGHT < 1e-3  # T = 1: (almost) no haze


def test_angstrom_helper_round_trips_tau():
    coefficient = angstrom_coefficient(tau_ref=0.1, alpha=1.3, wavelength_ref_nm=500.0, scale_height_m=1500.0)
    assert isinstance(coefficient, PowerLawCoefficient)
    assert float(coefficient(500.0)) * 1500.0 == pytest.approx(0.1, rel=1e-12)
    np.testing.assert_allclose(coefficient(VISIBLE) * 1500.0, 0.1 * (VISIBLE / 500.0) ** -1.3, rtol=1e-12)
    # Ångström's β is τ at 1 µm: the defaults take λ_ref = 1000 nm and H = 1.2 km.
    assert float(angstrom_coefficient(0.04, 0.8)(1000.0)) * 1200.0 == pytest.approx(0.04, rel=1e-12)


def test_round_trip_and_replace():
    haze = TurbidityAerosol(3)
    assert haze.to_dict() == {"type": "turbidity", "turbidity": 3.0}
    assert coefficient_from_dict(haze.to_dict()) == haze
    assert replace(haze, turbidity=6.0) == TurbidityAerosol(6.0)


@pytest.mark.parametrize("turbidity", [0.99, 0.0, -2.0, float("nan"), float("inf"), "hazy"])
def test_bad_turbidity_raises_input_error(turbidity):
    with pytest.raises(InputError) as error:
        TurbidityAerosol(turbidity)
    assert error.value.field == "coefficient.turbidity"


@pytest.mark.parametrize("wavelength", [float("nan"), -550.0, 0.0])
def test_bad_wavelength_raises_input_error(wavelength):
    with pytest.raises(InputError) as error:
        TurbidityAerosol(2.0)(np.array([550.0, wavelength]))
    assert error.value.field == "wavelength"


@pytest.mark.parametrize("arguments, field", [
    ((-0.1, 1.3), "coefficient.tau_ref"),
    ((0.1, float("nan")), "coefficient.alpha"),
    ((0.1, 1.3, 0.0), "coefficient.wavelength_ref"),
    ((0.1, 1.3, 500.0, -1200.0), "coefficient.scale_height"),
])
def test_bad_angstrom_arguments_raise_input_error(arguments, field):
    with pytest.raises(InputError) as error:
        angstrom_coefficient(*arguments)
    assert error.value.field == field
