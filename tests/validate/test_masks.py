"""Masks select the pixels they name, for directions whose elevation and sun angle are known."""

import math

import numpy as np
import pytest

from skyref.errors import InputError
from skyref.validate.masks import DEPTH_MASKS, SKY_MASKS, main_mask_name, masks


def directions_at(elevations_deg, azimuths_deg=None):
    """(1, N, 3) unit directions at the given elevations (and azimuths, default 0)."""
    e = np.radians(np.asarray(elevations_deg, dtype=float))
    a = np.radians(np.zeros_like(e) if azimuths_deg is None else np.asarray(azimuths_deg, dtype=float))
    return np.stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)], axis=-1)[None]


SUN_ZENITH = np.array([0.0, 0.0, 1.0])


def test_elevation_masks_select_known_directions():
    elevations = [-30.0, -0.1, 0.0, 4.9, 5.1, 9.9, 10.0, 45.0, 90.0]
    result = masks(directions_at(elevations), SUN_ZENITH, np.ones((1, len(elevations)), bool))
    assert list(result) == list(SKY_MASKS)
    assert result["all"][0].tolist() == [True] * 9
    assert result["sky"][0].tolist() == [False, False, True, True, True, True, True, True, True]
    assert result["ground"][0].tolist() == [True, True, False, False, False, False, False, False, False]
    assert result["near_horizon"][0].tolist() == [False, False, True, True, False, False, False, False, False]
    assert result["above_10deg"][0].tolist() == [False, False, False, False, False, False, True, True, True]
    assert result["circumsolar"][0].tolist() == [False] * 8 + [True]


def test_circumsolar_follows_the_sun_and_stays_above_the_horizon():
    sun_elevation, sun_azimuth = math.radians(5.0), math.radians(120.0)
    sun = np.array([math.cos(sun_elevation) * math.cos(sun_azimuth),
                    math.cos(sun_elevation) * math.sin(sun_azimuth), math.sin(sun_elevation)])
    # 14° and 16° from the sun along the azimuth, 14° above it, and 14° below the sun (under the horizon).
    d = directions_at([5.0, 5.0, 19.0, -9.0, 5.0], [134.0, 136.0, 120.0, 120.0, 300.0])
    result = masks(d, sun, np.ones((1, 5), bool))
    angles = np.degrees(np.arccos(np.clip(d[0] @ sun, -1, 1)))
    assert angles[0] < 15 < angles[1]
    assert result["circumsolar"][0].tolist() == [True, False, True, False, False]


def test_invalid_and_nan_pixels_are_in_no_mask():
    d = directions_at([20.0, 20.0, -20.0])
    d[0, 2] = np.nan
    valid = np.array([[True, False, True]])
    result = masks(d, SUN_ZENITH, valid)
    for name, mask in result.items():
        assert not mask[0, 1] and not mask[0, 2], name
    assert result["sky"][0, 0]


def test_depth_masks_for_aerial_references():
    d = directions_at([10.0, -5.0, -5.0, -5.0, -5.0, 30.0])
    depth = np.array([[np.inf, 500.0, 999.0, 5000.0, 2e4, 300.0]])
    result = masks(d, SUN_ZENITH, np.ones((1, 6), bool), depth)
    assert list(result) == list(SKY_MASKS) + list(DEPTH_MASKS)
    # A surface above the horizon is no sky.
    assert result["sky"][0].tolist() == [True, False, False, False, False, False]
    assert result["surfaces"][0].tolist() == [False, True, True, True, True, True]
    assert result["near"][0].tolist() == [False, True, True, False, False, True]
    assert result["mid"][0].tolist() == [False, False, False, True, False, False]
    assert result["far"][0].tolist() == [False, False, False, False, True, False]
    assert main_mask_name(depth) == "all" and main_mask_name(None) == "sky"


def test_empty_masks_are_returned():
    result = masks(directions_at([30.0, 60.0]), np.array([0.0, 0.0, -1.0]), np.ones((1, 2), bool))
    assert not result["ground"].any() and not result["circumsolar"].any() and not result["near_horizon"].any()


@pytest.mark.parametrize("directions, valid, sun, depth", [
    (np.zeros((2, 3)), np.ones((2,), bool), SUN_ZENITH, None),
    (directions_at([1.0, 2.0]), np.ones((1, 3), bool), SUN_ZENITH, None),
    (directions_at([1.0, 2.0]), np.ones((1, 2), int), SUN_ZENITH, None),
    (directions_at([1.0, 2.0]), np.ones((1, 2), bool), np.zeros(3), None),
    (directions_at([1.0, 2.0]), np.ones((1, 2), bool), np.array([0.0, np.nan, 1.0]), None),
    (directions_at([1.0, 2.0]), np.ones((1, 2), bool), SUN_ZENITH, np.array([[1.0, -1.0]])),
    (directions_at([1.0, 2.0]), np.ones((1, 2), bool), SUN_ZENITH, np.array([[1.0, np.nan]])),
    (directions_at([1.0, 2.0]), np.ones((1, 2), bool), SUN_ZENITH, np.ones((2, 2))),
])
def test_bad_geometry_raises(directions, valid, sun, depth):
    with pytest.raises(InputError):
        masks(directions, sun, valid, depth)
