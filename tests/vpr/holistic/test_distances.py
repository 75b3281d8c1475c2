"""Tests of vpr.holistic.distances: NSAD / NSADA / mean properties and column-distance matrices."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from vpr.holistic.distances import DISTANCES, column_distances, image_distance, nsad, nsada

floats = st.floats(-1.0, 1.0, allow_nan=False, width=32)
images = st.integers(2, 6).flatmap(
    lambda h: st.tuples(*(arrays(np.float32, (h, 5, 2), elements=floats) for _ in range(2)))
)


@given(images, st.sampled_from(DISTANCES))
@settings(max_examples=60, deadline=None)
def test_properties(pair, distance):
    a, b = pair
    d = column_distances(a, b, distance)
    assert d.shape == (5, 5)
    assert np.all(d >= 0.0) and np.all(d <= 1.0 + 1e-12)
    np.testing.assert_allclose(d, column_distances(b, a, distance).T, atol=1e-12)  # symmetric
    np.testing.assert_allclose(np.diag(column_distances(a, a, distance)), 0.0, atol=1e-12)
    if np.abs(a).sum(axis=0).min() > 0.1 and np.abs(b).sum(axis=0).min() > 0.1:
        np.testing.assert_allclose(column_distances(3.5 * a, 3.5 * b, distance), d, atol=1e-5)  # scale
    v = image_distance(a, b, distance)
    assert 0.0 <= v <= 1.0
    np.testing.assert_allclose(v, np.diag(d).mean(), atol=1e-9)


def test_explicit_values():
    a = np.array([[1.0], [2.0]])[:, :, None]  # one column (1, 2)
    b = np.array([[-1.0], [2.0]])[:, :, None]
    # nsad: (2 + 0) / (3 + 3); nsada on |.|: 0
    assert column_distances(a, b, "nsad")[0, 0] == pytest.approx(2 / 6)
    assert column_distances(a, b, "nsada")[0, 0] == pytest.approx(0.0)
    assert column_distances(a, b, "mean")[0, 0] == pytest.approx(1 / 6)


def test_matrix_matches_loop_grey_and_colour():
    rng = np.random.default_rng(0)
    for c in (1, 3):
        a, b = rng.normal(size=(7, 6, c)), rng.normal(size=(7, 9, c))
        d = column_distances(a, b)
        assert d.shape == (6, 9)
        for i in range(6):
            for j in range(9):
                per = [np.abs(a[:, i, k] - b[:, j, k]).sum() / (np.abs(a[:, i, k]).sum()
                       + np.abs(b[:, j, k]).sum() + 1e-7) for k in range(c)]
                assert d[i, j] == pytest.approx(np.mean(per))


def test_zero_images_and_errors():
    z = np.zeros((4, 3, 1), np.float32)
    assert np.all(column_distances(z, z) == 0.0)
    assert nsad(z[:, :, 0], z[:, :, 0]) == 0.0 and nsada(z, z) == 0.0
    with pytest.raises(ValueError, match="expected one of"):
        column_distances(z, z, "l2")
    with pytest.raises(ValueError, match="differ"):
        image_distance(np.zeros((4, 3), np.float32), np.zeros((4, 4), np.float32))
    with pytest.raises(ValueError, match="same h"):
        column_distances(z, np.zeros((5, 3, 1)))
