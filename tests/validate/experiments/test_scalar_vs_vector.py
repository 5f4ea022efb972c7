"""scalar-vs-vector: a reference against itself scores exactly 0; the scalar clear sky is too bright 90° from the
sun and too dark toward it and away from it, where the sky is polarised most and least (Mishchenko, Lacis &
Travis 1994); the hazy sky (whose render once had a NaN sun pixel) is finite. Tiny Cases: 16×8, 256 spp."""

import dataclasses

import numpy as np
import pytest

from skyref.validate.experiments import scalar_vs_vector as experiment
from skyref.validate.experiments import sky
from skyref.validate.plots import signed_relative_error


@pytest.fixture(scope="module")
def clear(tmp_path_factory):
    cache = sky.reference_cache(tmp_path_factory.mktemp("polarisation"))
    case = experiment.sky_class_case("clear", 20.0, 16)
    scalar = sky.reference(cache, case, 256, "scalar", print)
    vector = sky.reference(cache, dataclasses.replace(case, polarized=True), 256, "polarised", print)
    return scalar, vector, case


def test_a_reference_against_itself_is_exactly_zero(clear):
    _, vector, case = clear
    same = experiment.comparison(vector, vector, case)
    assert same["rrmse"] == 0.0 and same["luminance_err"] == 0.0 and same["abs_err_max"] == 0.0
    assert same["channel_err"] == [0.0, 0.0, 0.0]


def test_the_scalar_sky_errs_where_polarisation_says(clear):
    scalar, vector, case = clear
    found = experiment.comparison(scalar, vector, case)
    error = experiment.binned(signed_relative_error(scalar.radiance, vector.radiance, sky.region_masks(case)["sky"]),
                              case)
    centres = experiment.ANGLE_BIN_DEG * (np.arange(len(error)) + 0.5)
    near_90 = error[(centres > 70) & (centres < 110)]
    assert np.all(near_90 > 0.01) and np.all(near_90 < 0.06), near_90       # +2.5 % in the quick variant
    assert np.nanmean(error[centres < 40]) < -0.005, error
    degree = experiment.binned(experiment.error_and_degree(scalar, vector, case)[1], case)
    assert 70 < centres[np.nanargmax(degree)] < 110 and np.nanmax(degree) > 0.6, degree
    assert found["dolp_max"] > 0.6 and 60 < found["dolp_max_angle_deg"] < 120


def test_binned_means_are_solid_angle_weighted_means():
    case = experiment.sky_class_case("clear", 20.0, 16)
    ones = np.ones((8, 16))
    assert np.allclose(experiment.binned(ones, case)[np.isfinite(experiment.binned(ones, case))], 1.0)
    angles = experiment.angles_from_sun(case)
    means = experiment.binned(angles, case)
    centres = experiment.ANGLE_BIN_DEG * (np.arange(len(means)) + 0.5)
    filled = np.isfinite(means)
    assert np.all(np.abs(means[filled] - centres[filled]) <= experiment.ANGLE_BIN_DEG / 2)


def test_the_hazy_polarised_sky_is_finite(tmp_path):
    """The Case and pass size whose sun pixel was NaN: NEE lanes that do not count carried NaN βsc."""
    case = dataclasses.replace(experiment.sky_class_case("haze", 20.0, 32), polarized=True)
    vector = sky.reference(sky.reference_cache(tmp_path), case, 1024, "haze", print)
    assert np.isfinite(vector.radiance).all()
