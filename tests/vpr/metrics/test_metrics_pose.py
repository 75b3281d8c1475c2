"""Relative-pose error and runtime metrics (paper 001 definitions): hand cases and properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from vpr.metrics.pose import (
    angular_error,
    bearing_errors,
    bin_by_distance,
    call_totals,
    orientation_errors,
    runtime_stats,
    summarize,
    wrap_angle,
)

angles = st.floats(-50.0, 50.0, allow_nan=False)


def test_wrap_hand():
    np.testing.assert_allclose(wrap_angle([0.0, np.pi, -np.pi, 3 * np.pi / 2, -3 * np.pi / 2]),
                               [0.0, -np.pi, -np.pi, -np.pi / 2, np.pi / 2])


def test_errors_hand():
    deg = np.deg2rad
    assert np.rad2deg(orientation_errors(deg(350.0), deg(10.0))) == pytest.approx(20.0)
    assert np.rad2deg(angular_error(deg(-170.0), deg(170.0))) == pytest.approx(20.0)
    assert np.rad2deg(angular_error(deg(90.0), deg(-90.0))) == pytest.approx(180.0)


def test_bearing_excluded_below_5cm():
    err = bearing_errors([0.1, 0.1, 0.1, 0.1], [0.0, 0.0, 0.0, 0.0], [0.0, 0.049, 0.05, 0.3])
    assert np.isnan(err[0]) and np.isnan(err[1])
    np.testing.assert_allclose(err[2:], [0.1, 0.1])
    # 5 cm computed from grid coordinates (rounding below 0.05) still counts
    assert np.isfinite(bearing_errors(0.1, 0.0, np.hypot(0.03, 0.04))).all()


def test_summarize_hand():
    s = summarize([1.0, 2.0, 3.0, 4.0, np.nan])
    assert (s.mean, s.median, s.p95, s.count) == pytest.approx((2.5, 2.5, 3.85, 4))
    assert s.scaled(2.0).p95 == pytest.approx(7.7)
    empty = summarize([np.nan])
    assert empty.count == 0 and np.isnan(empty.median)


def test_bins_hand():
    d = np.array([0.0, 0.04, 0.05, 0.149, 0.15, 0.26, 3 * 0.05])  # 3*0.05 = 0.15000000000000002
    e = np.array([1.0, 2.0, 3.0, 5.0, 7.0, 9.0, 11.0])
    b = bin_by_distance(d, e, min_count=1)
    np.testing.assert_allclose(b.centers, [0.0, 0.1, 0.2, 0.3])
    np.testing.assert_array_equal(b.count, [2, 2, 2, 1])
    np.testing.assert_allclose(b.mean, [1.5, 4.0, 9.0, 9.0])
    # a 15 cm grid neighbour lands in the 0.2 bin whether rounding put it above or below 0.15
    assert bin_by_distance([0.44999999999999996 - 0.3], [1.0], min_count=1).centers[0] == pytest.approx(0.2)


def test_bins_leave_out_small_bins_and_nan():
    d = np.r_[np.full(100, 0.1), np.full(99, 0.5), 0.5]
    e = np.r_[np.ones(100), np.ones(99), np.nan]  # the NaN (excluded bearing) does not count
    b = bin_by_distance(d, e)
    np.testing.assert_allclose(b.centers, [0.1])
    assert bin_by_distance([0.1], [np.nan], min_count=1).centers.size == 0


def test_runtime_stats_hand():
    rows = runtime_stats({"stack": [1.0, 2.0, 3.0, 4.0, 100.0], "search": [2.0]})
    assert [r.stage for r in rows] == ["stack", "search"]
    assert (rows[0].median_ms, rows[0].p95_ms, rows[0].count) == pytest.approx((3.0, 80.8, 5))
    with pytest.raises(ValueError, match="no runtime samples"):
        runtime_stats({"x": []})


def test_call_totals_sum_stages_call_by_call():
    tot = call_totals({"extraction": [1.0, 2.0, 3.0], "matching": [0.5, 0.25, 0.125], "none": []})
    np.testing.assert_allclose(tot, [1.5, 2.25, 3.125])
    np.testing.assert_allclose(call_totals({"a": [1.0, 2.0, 3.0], "b": [1.0]}), [2.0])  # first n calls
    assert call_totals({}).size == 0 and call_totals({"a": []}).size == 0


def test_validation():
    with pytest.raises(ValueError, match="same length"):
        bin_by_distance([0.1, 0.2], [1.0])
    with pytest.raises(ValueError, match=">= 0"):
        bin_by_distance([-0.1], [1.0])


@settings(max_examples=200, deadline=None)
@given(angles, angles, st.integers(-3, 3))
def test_error_properties(a, b, k):
    e = float(angular_error(a, b))
    assert 0.0 <= e <= np.pi
    assert e == pytest.approx(float(angular_error(b, a)), abs=1e-9)
    assert e == pytest.approx(float(angular_error(a + 2 * np.pi * k, b)), abs=1e-8)
    w = float(wrap_angle(a))
    assert -np.pi <= w < np.pi
    assert np.cos(w) == pytest.approx(np.cos(a), abs=1e-9) and np.sin(w) == pytest.approx(np.sin(a), abs=1e-9)


@settings(max_examples=60, deadline=None)
@given(hnp.arrays(np.float64, st.integers(1, 50), elements=st.floats(0, 3.14159)))
def test_summary_order(values):
    s = summarize(values)
    assert values.min() - 1e-12 <= s.median <= s.p95 + 1e-12 <= values.max() + 1e-9
    assert values.min() - 1e-9 <= s.mean <= values.max() + 1e-9


@settings(max_examples=60, deadline=None)
@given(hnp.arrays(np.float64, st.integers(1, 80), elements=st.floats(0, 2.0)), st.data())
def test_bins_partition_the_pairs(d, data):
    e = data.draw(hnp.arrays(np.float64, d.shape, elements=st.floats(0, 3.0)))
    b = bin_by_distance(d, e, min_count=1)
    assert int(b.count.sum()) == d.size
    assert np.all(np.diff(b.centers) > 0)
