"""Tests of the numpy reference (vpr.holistic.reference) against the contract written as loops."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vpr.holistic import reference as ref
from vpr.holistic.distances import column_distances
from vpr.holistic.scale_planes import (
    SIDE_CURRENT,
    SIDE_SNAPSHOT,
    magnification_tables,
    magnify,
    minwarping_scales,
)
from vpr.holistic.template import build_template

H, W = 7, 16
ELEV = np.deg2rad(np.linspace(60.0, 2.0, H))


def _setup(w: int = W, rho_min: float = 0.0):
    scales = minwarping_scales()
    return magnification_tables(ELEV, scales), build_template(w, scales, rho_min=rho_min)


def _loop_score(stack, tpl, ac, pc):
    w = stack.shape[1]
    total = 0.0
    for i in range(w):
        shifts, planes = tpl.entries((i - ac) % w)
        if len(shifts):
            total += min(stack[k, i, (i + y - pc) % w] for y, k in zip(shifts, planes, strict=True))
    return total


@pytest.mark.parametrize("distance", ["nsad", "nsada", "mean"])
def test_stack_matches_definition(distance):
    rng = np.random.default_rng(0)
    tables, _ = _setup()
    s, c = rng.normal(size=(H, W, 2)), rng.normal(size=(H, W, 2))
    stack = ref.scale_plane_stack(s, c, tables, distance)
    assert stack.shape == (9, W, W) and stack.dtype == np.float64
    for k, side in enumerate(tables.side):
        a = magnify(s, tables, k) if side == SIDE_SNAPSHOT else s
        b = magnify(c, tables, k) if side == SIDE_CURRENT else c
        np.testing.assert_allclose(stack[k], column_distances(a, b, distance))
    assert set(tables.side.tolist()) == {0, 1, 2}


def test_compass_sums_match_loop():
    rng = np.random.default_rng(1)
    stack = rng.random((3, W, W))
    sums = ref.compass_sums(stack)
    for s in range(W):
        want = sum(stack[:, i, (i - s) % W].min() for i in range(W))
        assert sums[s] == pytest.approx(want)


@given(st.integers(0, 2**31 - 1), st.sampled_from([(8, 8), (16, 8), (4, 16), (16, 16)]),
       st.sampled_from([0.0, 0.2]))
@settings(max_examples=25, deadline=None)
def test_search_matches_loop(seed, grid, rho_min):
    n_alpha, n_psi = grid
    rng = np.random.default_rng(seed)
    _, tpl = _setup(rho_min=rho_min)
    stack = rng.integers(0, 8, (9, W, W)) / 8.0  # exact sums: ties are real ties
    a, p, score, g = ref.search(stack, tpl, n_alpha, n_psi)
    want = np.array([[_loop_score(stack, tpl, ai * W // n_alpha, pi * W // n_psi) for pi in range(n_psi)]
                     for ai in range(n_alpha)])
    np.testing.assert_allclose(g, want, atol=1e-9)
    fa, fp = np.unravel_index(np.argmin(want), want.shape)  # first in row-major order on ties
    assert (a, p) == (fa, fp) and score == pytest.approx(want[fa, fp])
    pairs = rng.integers(-40, 40, (10, 2))
    np.testing.assert_allclose(ref.scores_at(stack, tpl, pairs),
                               [_loop_score(stack, tpl, x % W, y % W) for x, y in pairs], atol=1e-9)


def test_keep_psi_searches_best_compass_steps():
    rng = np.random.default_rng(3)
    _, tpl = _setup()
    stack = rng.random((9, W, W))
    _, _, _, full = ref.search(stack, tpl, 8, 8)
    a, p, score, g = ref.search(stack, tpl, 8, 8, keep_psi=3)
    coarse = ref.compass_sums(stack)[ref.grid_columns(W, 8)]
    kept = np.argsort(coarse, kind="stable")[:3]
    assert np.isfinite(g[:, kept]).all() and np.isinf(np.delete(g, kept, axis=1)).all()
    np.testing.assert_allclose(g[:, kept], full[:, kept])
    assert p in kept and score == pytest.approx(g[:, kept].min())
    with pytest.raises(ValueError, match="keep_psi"):
        ref.search(stack, tpl, 8, 8, keep_psi=9)
    with pytest.raises(ValueError, match="multiple"):
        ref.search(stack, tpl, 5, 8)


def test_realistic_pair_speed_shape():
    from vpr.data.formats import get_format
    from vpr.holistic.preprocessing import edge_filter
    from vpr.holistic.synthetic import smooth_noise_panorama

    elev = get_format("pano288").edge_filtered().elevations
    scales = minwarping_scales()
    tables, tpl = magnification_tables(elev, scales), build_template(288, scales)
    img = smooth_noise_panorama(np.random.default_rng(0))
    s, c = edge_filter(img), edge_filter(np.roll(img, -30, axis=1))
    stack = ref.scale_plane_stack(s, c, tables)
    a, p, score, g = ref.search(stack, tpl, 96, 96)
    assert g.shape == (96, 96) and p * 3 == 30 and score == pytest.approx(0.0, abs=1e-6)
    assert int(np.argmin(ref.compass_sums(stack))) == 30
