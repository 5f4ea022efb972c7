import math
from dataclasses import replace

import numpy as np
import pytest

from skyref.atmosphere.aerosol import TurbidityAerosol
from skyref.validate.registry import get_model
from skyref.atmosphere.models.base import SKY, SUN, NotCovered
from skyref.atmosphere.models.preetham import (MODEL, daylight_spectral_radiance, perez, perez_coefficients, sky_xyY,
                                               sun_band_transmittance, sun_spectral_transmittance, zenith_chromaticity,
                                               zenith_luminance)
from skyref.atmosphere.models.turbidity import turbidity
from skyref.atmosphere.presets import load_atmosphere
from skyref.atmosphere.spectrum import K_M, SPECTRAL_WAVELENGTHS, band_edges, cie_xyz, luminance, rec709_to_xyz
from skyref.scenes.case import Case


def preetham_case(turbidity=2.0, elevation_deg=60.0, azimuth=0.0, mode="rgb", altitude=2.0):
    return Case(load_atmosphere("earth-preetham", turbidity=turbidity), math.radians(elevation_deg), azimuth,
                observer_altitude=altitude, mode=mode)


def hemisphere(n=41):
    """Unit directions on a zenith-angle × azimuth grid of the upper hemisphere, shape (n, 2n, 3)."""
    theta, phi = np.meshgrid(np.linspace(0.0, 0.5 * np.pi, n), np.linspace(-np.pi, np.pi, 2 * n), indexing="ij")
    return np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=-1)


# Zenith values by hand from Preetham et al. 1999, Appendix A (θ_s in radians):
# T = 2, θ_s = 30° = 0.5235988: χ = (4/9 − 2/120)(π − π/3) = 0.4277778·2.0943951 = 0.8959357, tan χ = 1.2496933;
#   Y_z = (4.0453·2 − 4.9710)·1.2496933 + (−0.2155·2 + 2.4192) = 3.1196·1.2496933 + 1.9882 = 5.886743 kcd/m².
#   [θ³, θ², θ, 1] = [0.1435476, 0.2741557, 0.5235988, 1];
#   x rows: 0.00166·0.1435476 − 0.00375·0.2741557 + 0.00209·0.5235988 = 0.0003045,
#           −0.02903·0.1435476 + 0.06377·0.2741557 − 0.03202·0.5235988 + 0.00394 = 0.0004901,
#           0.11693·0.1435476 − 0.21196·0.2741557 + 0.06052·0.5235988 + 0.25886 = 0.2492232;
#   x_z = 4·0.0003045 + 2·0.0004901 + 0.2492232 = 0.2514215; likewise
#   y rows 0.0003822, 0.0019576, 0.2504798 → y_z = 4·0.0003822 + 2·0.0019576 + 0.2504798 = 0.2559238.
# T = 5, θ_s = 60° = 1.0471976: χ = (4/9 − 5/120)(π − 2π/3) = 0.4027778·1.0471976 = 0.4217879, tan χ = 0.4487187;
#   Y_z = 15.2555·0.4487187 + 1.3417 = 8.187128 kcd/m².
#   [θ³, θ², θ, 1] = [1.1483806, 1.0966227, 1.0471976, 1]; x rows −0.0000174, 0.0070029, 0.2240764
#   → x_z = 25·(−0.0000174) + 5·0.0070029 + 0.2240764 = 0.2586563; y rows −0.0002117, 0.0116442, 0.2195462
#   → y_z = 25·(−0.0002117) + 5·0.0116442 + 0.2195462 = 0.2724737.
ZENITH_BY_HAND = [(2.0, 30.0, 5886.743, 0.2514215, 0.2559238),
                  (5.0, 60.0, 8187.128, 0.2586563, 0.2724737)]


@pytest.mark.parametrize("turbidity, sun_zenith_deg, Y_z, x_z, y_z", ZENITH_BY_HAND)
def test_zenith_values_by_hand(turbidity, sun_zenith_deg, Y_z, x_z, y_z):
    theta_s = math.radians(sun_zenith_deg)
    assert zenith_luminance(turbidity, theta_s) == pytest.approx(Y_z, rel=2e-7)  # cd/m² = 1000 × kcd/m²
    assert zenith_chromaticity(turbidity, theta_s) == pytest.approx((x_z, y_z), abs=2e-7)


# Perez ratios by hand, F(θ, γ) = (1 + A e^(B/cos θ))(1 + C e^(Dγ) + E cos²γ):
# T = 2 (A…E = 0.1787·2 − 1.4630, ...): Y: A = −1.1056, B = −0.2833, C = 5.2797, D = −2.3359, E = 0.2363.
#   θ = 60°, γ = 90°: (1 − 1.1056 e^(−0.5666)) (1 + 5.2797 e^(−3.6692) + 0) = 0.3726256·1.1346127 = 0.4227857;
#   θ = 0, γ = θ_s = 30°: (1 − 1.1056 e^(−0.2833)) (1 + 5.2797 e^(−1.2231) + 0.2363·0.75) = 0.1671584·2.7311670
#   = 0.4565375; ratio 0.9260701, so Y = 5886.743·0.9260701 = 5451.537 cd/m².
#   x: A…E = −0.2978, −0.1322, 0.2117, −1.0271, 0.0386: 0.8039215/0.8518544 = 0.9437311, x = 0.2372743.
#   y: A…E = −0.2942, −0.1808, 0.1944, −1.7419, 0.0311: 0.8050902/0.8309735 = 0.9688518, y = 0.2479523.
# T = 5, θ_s = 60°, θ = 45°, γ = 30°: Y: A…E = −0.5695, −1.3495, 5.2116, −1.9741, 0.0353:
#   (0.9155400·2.8802991)/(0.8522888·1.6682508) = 2.6370291/1.4218316 = 1.8546706, Y = 8187.128·1.8546706 = 15184.43;
#   x: 0.8806493/0.7937752 = 1.1094442, x = 0.2869647; y: 0.8734184/0.8023911 = 1.0885195, y = 0.2965930.
PEREZ_BY_HAND = [(2.0, 30.0, 60.0, 90.0, 0.9260701, 0.9437311, 0.9688518, 5451.537, 0.2372743, 0.2479523),
                 (5.0, 60.0, 45.0, 30.0, 1.8546706, 1.1094442, 1.0885195, 15184.43, 0.2869647, 0.2965930)]


@pytest.mark.parametrize("turbidity, ths, th, gm, ratio_Y, ratio_x, ratio_y, Y, x, y", PEREZ_BY_HAND)
def test_perez_and_sky_by_hand(turbidity, ths, th, gm, ratio_Y, ratio_x, ratio_y, Y, x, y):
    theta_s, cos_theta, gamma = math.radians(ths), math.cos(math.radians(th)), math.radians(gm)
    ratios = [float(perez(c, cos_theta, gamma) / perez(c, 1.0, theta_s)) for c in perez_coefficients(turbidity)]
    assert ratios == pytest.approx([ratio_Y, ratio_x, ratio_y], rel=1e-6)
    assert [float(v) for v in sky_xyY(turbidity, theta_s, cos_theta, gamma)] == pytest.approx([x, y, Y], rel=1e-6)


def test_model_geometry_by_hand():
    # Sun at elevation 60° (θ_s = 30°), azimuth 0; the view at zenith angle 60° opposite the sun has γ = 90°.
    case = preetham_case(turbidity=2.0, elevation_deg=60.0)
    view = np.array([-math.sin(math.radians(60.0)), 0.0, 0.5])
    x, y, Y = MODEL.sky_xyY(case, np.stack([view, [0.0, 0.0, 1.0]]))
    np.testing.assert_allclose([x[0], y[0], Y[0]], [0.2372743, 0.2479523, 5451.537], rtol=1e-6)
    np.testing.assert_allclose([x[1], y[1], Y[1]], [0.2514215, 0.2559238, 5886.743], rtol=1e-6)  # zenith


@pytest.mark.parametrize("turbidity", [2.0, 4.5, 10.0])
@pytest.mark.parametrize("elevation_deg", [0.0, 5.0, 37.0, 90.0])
def test_zenith_is_the_zenith_value(turbidity, elevation_deg):
    case = preetham_case(turbidity, elevation_deg)
    x, y, Y = MODEL.sky_xyY(case, np.array([0.0, 0.0, 1.0]))
    theta_s = math.radians(90.0 - elevation_deg)
    assert float(Y) == pytest.approx(zenith_luminance(turbidity, theta_s), rel=1e-12)
    assert (float(x), float(y)) == pytest.approx(zenith_chromaticity(turbidity, theta_s), rel=1e-12)


def test_circumsolar_brightening_at_low_turbidity():
    # Along the sun's almucantar (θ = θ_s) the sky is brightest at the sun and darkens away from it.
    elevation = math.radians(30.0)
    case = preetham_case(turbidity=2.0, elevation_deg=30.0, azimuth=0.4)
    offsets = np.radians(np.linspace(0.0, 180.0, 181))
    azimuth = 0.4 + offsets
    ring = np.stack([math.cos(elevation) * np.cos(azimuth), math.cos(elevation) * np.sin(azimuth),
                     np.full_like(azimuth, math.sin(elevation))], axis=-1)
    _, _, Y = MODEL.sky_xyY(case, ring)
    assert np.argmax(Y) == 0
    assert np.all(np.diff(Y[:91]) < 0)  # 0–90° from the sun
    assert Y[0] / Y[90] > 3.0
    # ... and more so than in a hazy sky, whose aureole is broader relative to its background.
    _, _, hazy = MODEL.sky_xyY(preetham_case(turbidity=8.0, elevation_deg=30.0, azimuth=0.4), ring)
    assert Y[5] / Y[90] > hazy[5] / hazy[90]


@pytest.mark.parametrize("mode", ["rgb", "spectral"])
def test_symmetric_about_the_solar_meridian(mode):
    sun_azimuth = 0.7
    case = preetham_case(turbidity=3.0, elevation_deg=25.0, azimuth=sun_azimuth, mode=mode)
    directions = hemisphere(15)
    theta = np.arccos(directions[..., 2])
    phi = np.arctan2(directions[..., 1], directions[..., 0])
    mirrored_phi = 2 * sun_azimuth - phi
    mirrored = np.stack([np.sin(theta) * np.cos(mirrored_phi), np.sin(theta) * np.sin(mirrored_phi),
                         directions[..., 2]], axis=-1)
    first, second = MODEL.sky_radiance(case, directions), MODEL.sky_radiance(case, mirrored)
    np.testing.assert_allclose(first, second, rtol=1e-9)
    assert not np.allclose(first[5, 3], first[5, 20])  # not trivially uniform


@pytest.mark.parametrize("turbidity, elevation_deg", [(2.0, 60.0), (5.0, 30.0), (9.0, 8.0)])
def test_spectral_mode_luminance_and_chromaticity_round_trip(turbidity, elevation_deg):
    case = preetham_case(turbidity, elevation_deg, azimuth=1.1, mode="spectral")
    directions = hemisphere(11)
    x, y, Y = MODEL.sky_xyY(case, directions)
    xyz = rec709_to_xyz(MODEL.sky_radiance(case, directions))
    np.testing.assert_allclose(K_M * xyz[..., 1], Y, rtol=1e-9)
    total = xyz.sum(axis=-1)
    np.testing.assert_allclose(xyz[..., 0] / total, x, rtol=1e-9)
    np.testing.assert_allclose(xyz[..., 1] / total, y, rtol=1e-9)


def test_spectral_mode_zenith_by_hand():
    # T = 2, θ_s = 30°: Y_z = 5886.743 cd/m², so the radiometric Y = 5886.743/683.002 = 8.618924 W m⁻² sr⁻¹.
    case = preetham_case(turbidity=2.0, elevation_deg=60.0, mode="spectral")
    xyz = rec709_to_xyz(MODEL.sky_radiance(case, np.array([0.0, 0.0, 1.0])))
    assert xyz[1] == pytest.approx(8.618924, rel=1e-6)


@pytest.mark.parametrize("xy", [(0.2514215, 0.2559238), (0.31271, 0.32902), (0.2870, 0.2966), (0.38, 0.38)])
def test_daylight_reconstruction_has_the_luminance_and_chromaticity(xy):
    edges = band_edges(SPECTRAL_WAVELENGTHS)
    spectrum = daylight_spectral_radiance(np.array(xy[0]), np.array(xy[1]), np.array(5000.0), edges[:-1], edges[1:])
    assert float(luminance(spectrum, SPECTRAL_WAVELENGTHS)) == pytest.approx(5000.0, rel=1e-9)
    xyz = cie_xyz(spectrum, SPECTRAL_WAVELENGTHS)
    assert (xyz[0] / xyz.sum(), xyz[1] / xyz.sum()) == pytest.approx(xy, abs=2e-3)


def test_rgb_mode_is_a_blue_sky_per_unit_irradiance():
    case = preetham_case(turbidity=2.0, elevation_deg=45.0)
    zenith = MODEL.sky_radiance(case, np.array([[0.0, 0.0, 1.0]]))[0]
    red, green, blue = zenith
    assert 0 < red < green < blue
    # sr⁻¹: a clear-sky zenith scatters a few percent of the sun per steradian.
    assert 0.005 < green < 0.2


# Sun transmittance by hand (λ in µm, m the Kasten air mass):
# θ_s = 0: m = 1/(1 + 0.15·93.885^−1.253) = 1/(1 + 0.15·0.0033755) = 0.9994939.
# T = 2: β = 0.04608365822050·2 − 0.04586025928522 = 0.0463071.
# 550 nm: Rayleigh 0.008735·0.55^−4.08 = 0.008735·11.463579 = 0.1001344; aerosol 0.0463071·0.55^−1.3
#   = 0.0463071·2.1753468 = 0.1007339; ozone k_o(550) l = 0.085·0.35 = 0.02975; no mixed-gas or water band.
#   τ = (0.1001344 + 0.1007339 + 0.02975)·0.9994939 = 0.2305016, transmittance e^−τ = 0.7941352.
# 720 nm: Rayleigh 0.008735·0.72^−4.08 = 0.0333692, aerosol 0.0463071·0.72^−1.3 = 0.0709766, ozone 0.014·0.35
#   = 0.0049; water k_wa = 1, w = 2: 0.2385·2·m/(1 + 20.07·2·m)^0.45 = 0.4767586/41.1197^0.45 = 0.0895316;
#   τ = 0.1092458·0.9994939 + 0.0895316 = 0.1987221, e^−τ = 0.8197777.
# θ_s = 60°: m = 1/(0.5 + 0.15·33.885^−1.253) = 1/(0.5 + 0.0018155) = 1.9927643; 550 nm: τ = 0.2306183·m = 0.4595679,
#   e^−τ = 0.6315565.
def test_sun_transmittance_by_hand():
    assert float(sun_spectral_transmittance(550.0, 2.0, 0.0)) == pytest.approx(0.7941352, rel=1e-6)
    assert float(sun_spectral_transmittance(720.0, 2.0, 0.0)) == pytest.approx(0.8197777, rel=1e-6)
    assert float(sun_spectral_transmittance(550.0, 2.0, math.radians(60.0))) == pytest.approx(0.6315565, rel=1e-6)
    # The model at the zenith sun, rgb mode (680, 550, 440 nm): the 550 nm channel.
    assert MODEL.sun_transmittance(preetham_case(2.0, 90.0))[1] == pytest.approx(0.7941352, rel=1e-6)


def test_sun_transmittance_decreases_with_turbidity_and_air_mass():
    by_turbidity = np.array([MODEL.sun_transmittance(preetham_case(t, 40.0)) for t in (2.0, 3.0, 5.0, 8.0, 10.0)])
    assert np.all(np.diff(by_turbidity, axis=0) < 0)
    by_elevation = np.array([MODEL.sun_transmittance(preetham_case(3.0, e)) for e in (90.0, 60.0, 30.0, 10.0, 2.0)])
    assert np.all(np.diff(by_elevation, axis=0) < 0)
    assert np.all((by_elevation > 0) & (by_elevation < 1))
    assert np.all(np.diff(by_elevation[0]) < 0)  # redder sun: red 680 > green 550 > blue 440 nm


def test_sun_transmittance_spectral_mode_band_means():
    case = preetham_case(3.0, 30.0, mode="spectral")
    transmittance = MODEL.sun_transmittance(case)
    assert transmittance.shape == SPECTRAL_WAVELENGTHS.shape
    assert np.all((transmittance > 0) & (transmittance < 1))
    # Away from the absorption bands a band mean is close to the value at the band centre ...
    at_550 = int(np.argmin(np.abs(SPECTRAL_WAVELENGTHS - 552.5)))
    centre = sun_spectral_transmittance(552.5, 3.0, math.radians(60.0))
    assert transmittance[at_550] == pytest.approx(float(centre), rel=1e-4)
    # ... and the O2 A-band (k_g, 759–771 nm) darkens the 760–765 nm band below its neighbours.
    a_band = int(np.argmin(np.abs(SPECTRAL_WAVELENGTHS - 762.5)))
    assert transmittance[a_band] < 0.9 * min(transmittance[a_band - 3], transmittance[a_band + 3])
    # A band mean of a transmittance lies between its smallest and largest value in the band.
    fine = sun_spectral_transmittance(np.linspace(760.0, 765.0, 501), 3.0, math.radians(60.0))
    mean = sun_band_transmittance([760.0, 765.0], 3.0, math.radians(60.0))[0]
    assert fine.min() < mean < fine.max()
    assert mean == pytest.approx(fine.mean(), rel=2e-3)


def test_below_horizon_directions_are_nan():
    for mode in ("rgb", "spectral"):
        case = preetham_case(3.0, 20.0, mode=mode)
        radiance = MODEL.sky_radiance(case, np.array([[0.3, 0.2, -0.5], [0.0, 0.0, -1.0], [np.nan] * 3,
                                                      [1.0, 0.0, 0.0], [0.0, 0.6, 0.8]]))
        assert np.all(np.isnan(radiance[:3]))
        assert np.all(np.isfinite(radiance[3:])) and np.all(radiance[3:, 1] > 0)  # horizon itself is defined


def test_not_covered():
    directions = np.array([[0.0, 0.0, 1.0]])
    with pytest.raises(NotCovered, match="below the horizon"):
        MODEL.sky_radiance(preetham_case(3.0, -2.0), directions)
    with pytest.raises(NotCovered, match="below the horizon"):
        MODEL.sun_transmittance(preetham_case(3.0, -2.0))
    with pytest.raises(NotCovered, match="ground"):
        MODEL.sky_radiance(preetham_case(3.0, 30.0, altitude=2000.0), directions)
    for outside in (1.5, 12.0):
        with pytest.raises(NotCovered, match="turbidity"):
            MODEL.sky_radiance(preetham_case(outside, 30.0), directions)
    with pytest.raises(NotCovered, match="Earth"):
        MODEL.sky_radiance(Case(load_atmosphere("mars"), math.radians(30.0)), directions)
    # Bruneton's demo atmosphere is nearly haze-free: T ≈ 1.05 < 2.
    with pytest.raises(NotCovered, match="turbidity"):
        MODEL.sun_transmittance(Case(load_atmosphere("earth-bruneton"), math.radians(30.0)))
    atmosphere = load_atmosphere("earth-preetham")
    second = replace(atmosphere.constituent("aerosol"), name="aerosol2", scattering=TurbidityAerosol(5.0))
    with pytest.raises(NotCovered, match="several turbidity aerosols"):
        MODEL.turbidity(Case(replace(atmosphere, constituents=atmosphere.constituents + (second,)), 0.5))


def test_turbidity_is_the_atmospheres_from_the_ground():
    # The definition is tested in test_turbidity.py; the model takes it over the whole columns, whatever
    # the observer's altitude.
    assert MODEL.turbidity(preetham_case(3.7, 30.0)) == 3.7  # the turbidity aerosol's own T
    atmosphere = load_atmosphere("earth-physical")  # no turbidity aerosol: its equivalent T
    for altitude in (0.0, 800.0):
        case = Case(atmosphere, math.radians(30.0), observer_altitude=altitude)
        assert MODEL.turbidity(case) == turbidity(atmosphere)[0]


def test_registry_and_interface():
    model = get_model("preetham-1999")
    assert model is MODEL
    assert model.name == "preetham-1999"
    assert model.capabilities == frozenset({SKY, SUN})
    assert "Preetham" in model.description and "\n" not in model.description
