"""Scale factors and magnification in elevation (DESIGN.md "Scale planes")."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from vpr.data.formats import get_format
from vpr.holistic.scale_planes import (
    SIDE_CURRENT,
    SIDE_NONE,
    SIDE_SNAPSHOT,
    compass_scales,
    magnification_tables,
    magnify,
    minwarping_scales,
)


def test_minwarping_factors_and_thresholds():
    s = minwarping_scales()
    assert np.allclose(s.sigmas, 2.0 ** ((np.arange(9) - 4) / 4))
    assert np.allclose(s.sigmas * s.sigmas[::-1], 1.0)
    assert np.allclose(s.thresholds, np.sqrt(s.sigmas[:-1] * s.sigmas[1:]))
    assert s.identity_plane == 4 and s.max_threshold == 2.5


def test_compass_factors():
    s = compass_scales()
    assert s.n_planes == 7
    assert np.isclose(s.sigmas[0], 0.5) and np.isclose(s.sigmas[-1], 2.0)


def test_plane_of_bins_and_limits():
    s = minwarping_scales()
    assert s.plane_of(1.0) == 4
    assert s.plane_of(0.01) == 0  # no lower limit
    assert s.plane_of(2.4) == 8
    assert s.plane_of(2.6) == -1  # above the largest threshold
    assert s.plane_of(s.thresholds[2]) == 3  # a threshold belongs to the upper plane


@given(st.floats(0.05, 2.5))
def test_plane_of_is_nearest_in_log(sigma):
    s = minwarping_scales()
    k = int(s.plane_of(sigma))
    d = np.abs(np.log(s.sigmas) - np.log(sigma))
    assert d[k] <= d.min() + 1e-9


def test_sides():
    t = magnification_tables(get_format("pano288").edge_filtered().elevations, minwarping_scales())
    assert list(t.side[:4]) == [SIDE_SNAPSHOT] * 4
    assert t.side[4] == SIDE_NONE
    assert list(t.side[5:]) == [SIDE_CURRENT] * 4


def test_identity_plane_is_identity():
    fmt = get_format("pano288").edge_filtered()
    t = magnification_tables(fmt.elevations, minwarping_scales())
    img = np.random.default_rng(0).random((fmt.height, 16)).astype(np.float32)
    assert np.allclose(magnify(img, t, 4), img)


@given(st.floats(1.05, 3.0), st.integers(0, 46))
def test_magnified_row_samples_atan_tan_over_m(m, row):
    """Row at elevation e takes the value found at elevation atan(tan(e)/m) (not a row offset)."""
    fmt = get_format("pano288").edge_filtered()
    s = minwarping_scales(n_planes=3, max_factor=m, max_threshold=max(2.5, m))
    t = magnification_tables(fmt.elevations, s)
    # An image whose value is its own elevation: magnifying must return the source elevation.
    img = np.repeat(fmt.elevations[:, None], 4, axis=1)
    out = magnify(img, t, 2)  # plane 2: sigma = m, current magnified by m
    expect = np.arctan(np.tan(fmt.elevations[row]) / m)
    expect = max(expect, fmt.elevations[-1])
    assert out[row, 0] == pytest.approx(expect, abs=1e-6)


def test_bad_elevations():
    with pytest.raises(ValueError, match="decreasing"):
        magnification_tables(np.array([0.0, 0.5, 1.0]), minwarping_scales())


def test_bad_plane_count():
    with pytest.raises(ValueError, match="odd"):
        minwarping_scales(n_planes=8)
