import math

import numpy as np
import pytest

from skyref.atmosphere.atmosphere import coefficient_from_dict
from skyref.atmosphere.rayleigh import (STANDARD_NUMBER_DENSITY, RayleighAir, depolarisation_ratio,
                                        king_factor, number_density, rayleigh_cross_section,
                                        refractive_index_air)
from skyref.errors import InputError

VISIBLE = np.linspace(360.0, 830.0, 95)

# Bucholtz 1995, "Rayleigh-scattering calculations for the terrestrial atmosphere", Appl. Opt. 34,
# 2765, Table 2 (standard air, 1013.25 hPa, 288.15 K): cross-section (cm²) and volume-scattering
# coefficient (km⁻¹) at 450, 550, 650 nm.
BUCHOLTZ_NM = np.array([450.0, 550.0, 650.0])
BUCHOLTZ_SIGMA_CM2 = np.array([1.027e-26, 4.509e-27, 2.284e-27])
BUCHOLTZ_BETA_PER_KM = np.array([2.616e-2, 1.149e-2, 5.819e-3])


def bodhaine_column(pressure_pa=101325.0, latitude_deg=45.0, altitude_m=0.0, co2_ppm=360.0):
    """Molecules per m² above a site: P·A/(m_a·g), Bodhaine et al. 1999 (τ = σPA/(m_a g)), with
    m_a = 15.0556·[CO2] + 28.9595 g/mol ([CO2] by volume), A = 6.0221367e23 /mol, and g of
    List 1968 as used there: g0 = 980.6160(1 − 0.0026373 cos2φ + 0.0000059 cos²2φ) cm/s²,
    corrected to the mass-weighted column height z_c = 0.73737 z + 5517.56 m."""
    cos2phi = math.cos(math.radians(2.0 * latitude_deg))
    z = 0.73737 * altitude_m + 5517.56
    g_cgs = (980.6160 * (1.0 - 0.0026373 * cos2phi + 0.0000059 * cos2phi**2)
             - (3.085462e-4 + 2.27e-7 * cos2phi) * z + (7.254e-11 + 1.0e-13 * cos2phi) * z**2
             - (1.517e-17 + 6.0e-20 * cos2phi) * z**3)
    molar_mass_kg = (15.0556 * co2_ppm * 1e-6 + 28.9595) * 1e-3
    return pressure_pa * 6.0221367e23 / (molar_mass_kg * g_cgs * 1e-2)


def bodhaine_eq30_optical_depth(wavelength_nm):
    """Bodhaine et al. 1999 Eq. (30): their rational fit to τ_R for 1013.25 hPa, 45° N, sea level,
    360 ppm CO2 (λ in µm), τ = 0.0021520 (1.0455996 − 341.29061λ⁻² − 0.90230850λ²) /
    (1 + 0.0027059889λ⁻² − 85.968563λ²)."""
    lam = np.asarray(wavelength_nm) * 1e-3
    return (0.0021520 * (1.0455996 - 341.29061 * lam**-2 - 0.90230850 * lam**2)
            / (1.0 + 0.0027059889 * lam**-2 - 85.968563 * lam**2))


def test_cross_section_matches_bucholtz_table():
    sigma_m2 = rayleigh_cross_section(BUCHOLTZ_NM, co2_ppm=360.0)
    np.testing.assert_allclose(sigma_m2 * 1e4, BUCHOLTZ_SIGMA_CM2, rtol=0.01)
    assert abs(sigma_m2[1] * 1e4 / 4.509e-27 - 1) < 0.001  # in fact within 0.1 % at 550 nm


def test_sea_level_coefficient_matches_bucholtz_table():
    beta = RayleighAir(pressure=101325.0, temperature=288.15, co2_ppm=360.0)(BUCHOLTZ_NM)
    np.testing.assert_allclose(beta * 1e3, BUCHOLTZ_BETA_PER_KM, rtol=0.01)


def test_optical_depth_of_the_standard_atmosphere_matches_bodhaine():
    tau = rayleigh_cross_section(VISIBLE, co2_ppm=360.0) * bodhaine_column()
    np.testing.assert_allclose(tau, bodhaine_eq30_optical_depth(VISIBLE), rtol=2e-3)
    tau_550 = float(rayleigh_cross_section(550.0, co2_ppm=360.0) * bodhaine_column())
    assert tau_550 == pytest.approx(0.0971, rel=0.01)  # Bodhaine Eq. (30) at 550 nm: 0.09707
    # Hansen & Travis 1974 (Space Sci. Rev. 16, 527), τ = 0.008569λ⁻⁴(1 + 0.0113λ⁻² + 0.00013λ⁻⁴)
    # at 1013.25 hPa gives 0.0973 at 550 nm; an independent older value.
    assert tau_550 == pytest.approx(0.0973, rel=0.01)


def test_lambda_to_the_minus_four_apart_from_dispersion():
    n2 = (1 + refractive_index_air(VISIBLE)) ** 2
    dispersion = (n2 - 1) ** 2 / (n2 + 2) ** 2 * king_factor(VISIBLE)
    reduced = RayleighAir()(VISIBLE) * VISIBLE**4 / dispersion
    np.testing.assert_allclose(reduced, reduced[0], rtol=1e-12)

    beta_440, beta_680 = RayleighAir()(np.array([440.0, 680.0]))
    n2_440, n2_680 = (1 + refractive_index_air(np.array([440.0, 680.0]))) ** 2
    factor = ((n2_440 - 1) ** 2 / (n2_440 + 2) ** 2 * king_factor(440.0)
              / ((n2_680 - 1) ** 2 / (n2_680 + 2) ** 2 * king_factor(680.0)))
    assert beta_440 / beta_680 == pytest.approx((680 / 440) ** 4 * factor, rel=1e-12)
    assert 1.02 < factor < 1.05  # the blue is ~3.4 % more than λ⁻⁴ alone


def test_refractive_index_and_co2_correction():
    # Peck & Reeder 1972 at 300 ppm: (n − 1) ≈ 2.78e-4 at 550 nm; Bodhaine Eq. (19) scales with CO2.
    assert refractive_index_air(550.0, co2_ppm=300.0) == pytest.approx(2.780e-4, rel=1e-3)
    ratio = refractive_index_air(550.0, co2_ppm=400.0) / refractive_index_air(550.0, co2_ppm=300.0)
    assert ratio == pytest.approx(1 + 0.54 * 1e-4, rel=1e-12)


def test_king_factor_and_depolarisation():
    rho = depolarisation_ratio(VISIBLE)
    np.testing.assert_allclose((6 + 3 * rho) / (6 - 7 * rho), king_factor(VISIBLE), rtol=1e-12)
    assert 1.047 < king_factor(550.0) < 1.050  # Bates 1984 / Bodhaine: F_air(550 nm) ≈ 1.049
    assert RayleighAir().depolarisation == pytest.approx(float(depolarisation_ratio(550.0)))
    assert 0.027 < RayleighAir().depolarisation < 0.030


def test_number_density_and_state_scaling():
    assert number_density(101325.0, 288.15) == pytest.approx(STANDARD_NUMBER_DENSITY, rel=1e-5)
    sea_level, thin = RayleighAir(), RayleighAir(pressure=50662.5, temperature=216.65)
    np.testing.assert_allclose(thin(VISIBLE) / sea_level(VISIBLE), 0.5 * 288.15 / 216.65, rtol=1e-12)


def test_round_trip_through_the_coefficient_table():
    air = RayleighAir(pressure=90000.0, temperature=280.0, co2_ppm=415.0)
    assert air.to_dict() == {"type": "rayleigh_air", "pressure": 90000.0, "temperature": 280.0,
                             "co2_ppm": 415.0}
    assert coefficient_from_dict(air.to_dict()) == air
    assert coefficient_from_dict({"type": "rayleigh_air"}) == RayleighAir()


@pytest.mark.parametrize("fields, field", [
    ({"pressure": -1.0}, "coefficient.pressure"),
    ({"pressure": float("nan")}, "coefficient.pressure"),
    ({"temperature": 0.0}, "coefficient.temperature"),
    ({"temperature": float("nan")}, "coefficient.temperature"),
    ({"co2_ppm": -5.0}, "coefficient.co2_ppm"),
    ({"co2_ppm": "lots"}, "coefficient.co2_ppm"),
])
def test_bad_state_raises_input_error(fields, field):
    with pytest.raises(InputError) as error:
        RayleighAir(**fields)
    assert error.value.field == field


@pytest.mark.parametrize("wavelength", [float("nan"), -550.0, 100.0, 5000.0])
def test_bad_wavelength_raises_input_error(wavelength):
    with pytest.raises(InputError) as error:
        RayleighAir()(np.array([550.0, wavelength]))
    assert error.value.field == "wavelength"
