"""Panorama formats: row elevations as DESIGN.md states them."""

import numpy as np
import pytest

from vpr.data.formats import PanoramaFormat, format_names, get_format


def test_pano288_rows():
    fmt = get_format("pano288")
    assert fmt.shape == (48, 288)
    assert np.isclose(np.rad2deg(fmt.elevations[0]), 75.0)
    assert np.isclose(fmt.elevations[-1], 0.0)
    r = 10
    assert np.isclose(np.rad2deg(fmt.elevations[r]), 75.0 * (1 - r / 47))


def test_pano288_edge_filtered_midpoints():
    edge = get_format("pano288").edge_filtered()
    assert edge.height == 47
    r = np.arange(47)
    assert np.allclose(np.rad2deg(edge.elevations), 75.0 * (1 - (r + 0.5) / 47))


def test_pano384_crop():
    fmt = get_format("pano384")
    assert fmt.shape == (64, 384, 3)
    assert np.isclose(np.rad2deg(fmt.elevations[-1]), -2.5)
    assert 56.0 < np.rad2deg(fmt.elevations[0]) < 58.0
    full = get_format("pano384full")
    assert full.height == 99
    assert np.allclose(full.elevations[-64:], fmt.elevations)


def test_azimuths_counter_clockwise_from_forward():
    az = get_format("pano288").azimuths
    assert az[0] == 0.0 and np.isclose(az[72], np.pi / 2)


def test_unknown_format_lists_valid_names():
    with pytest.raises(ValueError, match="pano288"):
        get_format("pano999")
    assert "pano288" in format_names()


@pytest.mark.parametrize(
    "elevations",
    [np.array([0.1]), np.array([0.1, 0.2]), np.array([2.0, 0.0])],
)
def test_bad_elevations_rejected(elevations):
    with pytest.raises(ValueError, match="elevations"):
        PanoramaFormat("bad", 8, 1, elevations)


def test_pooled_format_averages_row_elevations():
    fmt = get_format("pano384")
    half = fmt.pooled(2)
    assert (half.name, half.width, half.height, half.channels) == ("pano384-pool2", 192, 32, 3)
    np.testing.assert_allclose(half.elevations, 0.5 * (fmt.elevations[0::2] + fmt.elevations[1::2]))
    assert fmt.pooled(4, channels=1, name="x").channels == 1
    assert fmt.pooled(1).elevations.tolist() == fmt.elevations.tolist()
    for bad in (0, 5):
        with pytest.raises(ValueError, match="pooling factor .* dividing the image size 64 x 384"):
            fmt.pooled(bad)
