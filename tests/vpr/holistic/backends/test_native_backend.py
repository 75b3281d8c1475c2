"""Native MinWarping / Visual Compass kernels against the numpy reference and an exact emulation."""

from __future__ import annotations

import numpy as np
import pytest
from native_emulation import emulate_planes, normalised, tables_for

from vpr.holistic import reference as ref
from vpr.holistic.backends.native import NativeCompass, NativeWarp, cpu_features
from vpr.holistic.scale_planes import compass_scales, minwarping_scales
from vpr.holistic.template import build_template

ISAS = cpu_features().split()
DISTANCES = ("nsad", "nsada", "mean")


def _elev(h: int) -> np.ndarray:
    return np.deg2rad(np.linspace(70.0, -5.0, h))


def _pair(rng, h, w, c, shift=5, noise=0.1, signed=True):
    s = rng.standard_normal((h, w, c)).astype(np.float32)
    if not signed:
        s = np.abs(s)
    cur = np.roll(s, shift, axis=1) + noise * rng.standard_normal((h, w, c)).astype(np.float32)
    return s, (np.abs(cur) if not signed else cur).astype(np.float32)


def _warp(h, w, c, n=None, distance="nsad", isa=None):
    n = n or w // 2
    return NativeWarp(_elev(h), w, c, n_alpha=n, n_psi=n, distance=distance, isa=isa)


def _ref_stack(s, c, h, distance):
    a, b = normalised(s, c)
    return ref.scale_plane_stack(a, b, tables_for(h), distance)


def _search(st, keep=None, grid=False):
    r = st.search(keep, grid)
    return r.alpha_col, r.psi_col, r.score, r.grid


# --------------------------------------------------------------------------------------------- ISA


def test_cpu_features_lists_scalar_and_default_isa():
    assert "scalar" in ISAS
    k = _warp(5, 8, 1)
    assert k.isa == ISAS[0]
    with pytest.raises(ValueError, match="isa"):
        _warp(5, 8, 1, isa="neon")


@pytest.mark.parametrize("distance", DISTANCES)
@pytest.mark.parametrize("c", [1, 3])
def test_all_isas_bit_identical(distance, c):
    rng = np.random.default_rng(3)
    h, w = 11, 24
    s, cur = _pair(rng, h, w, c)
    outs = []
    for isa in ISAS:
        st = _warp(h, w, c, 12, distance, isa).stack(s, cur)
        a, p, score, grid = _search(st, None, True)
        outs.append((st.planes(), st.compass_sums(), grid, (a, p, score), st.search(5, True).grid))
    for o in outs[1:]:
        for x, y in zip(outs[0], o, strict=True):
            np.testing.assert_array_equal(np.asarray(x), np.asarray(y))


# ------------------------------------------------------------------------------------------ planes


@pytest.mark.parametrize("distance", DISTANCES)
@pytest.mark.parametrize("c,signed", [(1, True), (1, False), (3, True)])
def test_planes_equal_emulation_and_match_reference(distance, c, signed):
    rng = np.random.default_rng(1)
    h, w = 47, 24
    s, cur = _pair(rng, h, w, c, signed=signed)
    got = _warp(h, w, c, 12, distance).stack(s, cur).planes()
    assert got.shape == (9, w, w) and got.dtype == np.float32
    # the kernel sums the channels; the wrapper returns the mean like every backend
    np.testing.assert_allclose(got * c, emulate_planes(s, cur, tables_for(h), distance), atol=1e-6)
    # Float reference: quantisation error is 0.5 / qscale plus a few input quanta (documented).
    err = np.abs(got - _ref_stack(s, cur, h, distance))
    assert err.max() <= 0.5 / 255 + 0.02
    assert err.mean() <= 0.006


@pytest.mark.parametrize("distance", DISTANCES)
def test_inputs_from_8bit_images_are_quantised_losslessly(distance):
    """Edge-filtered 8-bit images (multiples of 1/255 within 127 steps): only the plane rounding remains."""
    rng = np.random.default_rng(9)
    h, w = 20, 24
    raw = rng.integers(0, 100, size=(2, h + 1, w, 1)) / 255.0
    s, cur = np.diff(raw, axis=1).astype(np.float32)
    err = np.abs(_warp(h, w, 1, 12, distance).stack(s, cur).planes() - _ref_stack(s, cur, h, distance))
    assert err[4].max() <= 0.5 / 255 + 1e-6  # identity plane: exact inputs, only the plane rounding
    # magnified planes interpolate between grid values, which are then rounded to the grid
    assert np.mean(err <= 0.5 / 255 + 1e-6) > 0.6 and err.max() <= 0.02


def test_planes_at_pano288_size_use_uint16_safe_scale():
    rng = np.random.default_rng(2)
    h, w = 47, 288
    s, cur = _pair(rng, h, w, 1, shift=30)
    k = NativeWarp(_elev(h), w, 1)
    assert k.qscale == pytest.approx(227.0)  # 65535 // 288
    got = k.stack(s, cur).planes()
    assert got.max() <= 1.0 + 1e-6
    err = np.abs(got - _ref_stack(s, cur, h, "nsad"))
    assert err.max() <= 0.5 / 227 + 0.02 and err.mean() <= 0.006


def test_zero_and_constant_images_give_defined_planes():
    h, w = 6, 8
    k = _warp(h, w, 1, 4)
    z = np.zeros((h, w), np.float32)
    st = k.stack(z, z)
    assert np.all(st.planes() == 0)
    assert st.search().score == 0.0
    const = np.full((h, w), 3.5, np.float32)
    np.testing.assert_allclose(k.stack(const, const).planes(), 0.0, atol=1e-6)
    # one side zero: every column pair is maximally different
    np.testing.assert_allclose(k.stack(const, z).planes(), 1.0, atol=1e-6)


# ------------------------------------------------------------------------------- compass / search


@pytest.mark.parametrize("distance", DISTANCES)
def test_compass_sums_and_search_match_reference_on_native_planes(distance):
    rng = np.random.default_rng(4)
    h, w, n = 9, 24, 12
    s, cur = _pair(rng, h, w, 1)
    k = _warp(h, w, 1, n, distance)
    stack = k.stack(s, cur)
    st = stack.planes().astype(np.float64)
    np.testing.assert_allclose(stack.compass_sums(), ref.compass_sums(st), rtol=1e-5, atol=1e-4)
    for keep in (None, 4):
        a, p, score, grid = _search(stack, keep, True)
        ra, rp, rscore, rgrid = ref.search(st, k.template, n, n, keep)
        np.testing.assert_allclose(grid, rgrid, rtol=1e-5, atol=1e-4)
        assert score == pytest.approx(rscore, abs=1e-4)
        # same optimum; on an exact tie of quantised scores both pick the lowest (a, p)
        assert grid[a // 2, p // 2] == pytest.approx(rgrid.min(), abs=1e-4)
        assert (a // 2, p // 2) == (ra, rp) or np.isclose(rgrid[ra, rp], rgrid[a // 2, p // 2], atol=1e-4)
    pairs = np.stack([rng.integers(-30, 60, 50), rng.integers(-30, 60, 50)], axis=1)
    want = ref.scores_at(st, k.template, pairs)
    np.testing.assert_allclose(stack.scores(pairs), want, rtol=1e-5, atol=1e-4)
    np.testing.assert_allclose(stack.scores(np.array([[a, p]])), [score], atol=1e-4)


def _landmark_pair(w: int, h: int, shift: int):
    """Structured pair: bars of different heights, current rotated by ``shift`` columns."""
    rng = np.random.default_rng(7)
    raw = np.zeros((h + 1, w), np.float32)
    for j in range(0, w, 3):
        raw[rng.integers(2, h) :, j : j + 2] = rng.uniform(0.2, 1.0)
    s = np.diff(raw, axis=0)
    return s[..., None].astype(np.float32), np.roll(s, shift, axis=1)[..., None].astype(np.float32)


def test_search_argmin_matches_reference_stack_on_rotation():
    h, w, n = 15, 48, 24
    for shift in (0, 6, 20, 38):
        s, cur = _landmark_pair(w, h, shift)
        a, p, score, _ = _search(_warp(h, w, 1, n).stack(s, cur))
        st = _ref_stack(s, cur, h, "nsad")
        ra, rp, _, rgrid = ref.search(st, build_template(w, minwarping_scales()), n, n)
        assert p == (-shift) % w == rp * 2  # psi in columns: C column i - psi matches S column i
        assert score == pytest.approx(rgrid.min(), abs=0.02 * w) and score < 0.05


def test_compass_kernel_recovers_every_shift():
    h, w = 10, 32
    k = NativeCompass(_elev(h), w, 1)
    for shift in range(w):
        s, cur = _landmark_pair(w, h, shift)
        sums = k.stack(s, cur).compass_sums()
        assert int(np.argmin(sums)) == (-shift) % w and sums.min() == 0.0
    stack = k.stack(s, cur)
    assert stack.planes().shape == (7, w, w)
    st = ref.scale_plane_stack(*normalised(s, cur), tables_for(h, compass_scales()), "nsad")
    np.testing.assert_allclose(stack.compass_sums(), ref.compass_sums(st), atol=0.01 * w)
    with pytest.raises(ValueError, match="NativeWarp"):
        stack.search()


# ---------------------------------------------------------------------------------------- batches


@pytest.mark.parametrize("q_snap", [True, False])
@pytest.mark.parametrize("keep", [None, 5])
def test_search_batch_equals_per_pair_and_threads_agree(q_snap, keep):
    rng = np.random.default_rng(5)
    h, w, n = 8, 24, 12
    k = _warp(h, w, 1, n)
    query = rng.standard_normal((h, w)).astype(np.float32)
    maps = np.stack([np.roll(query, j, axis=1) + 0.3 * rng.standard_normal((h, w)) for j in range(7)])
    maps = maps.astype(np.float32)
    b1 = k.search_batch(query, maps, q_snap, keep, threads=1)
    b2 = k.search_batch(query, maps, q_snap, keep, threads=2)
    a1, p1, d1 = b1.alpha_col, b1.psi_col, b1.distance
    np.testing.assert_array_equal(a1, b2.alpha_col)
    np.testing.assert_array_equal(p1, b2.psi_col)
    np.testing.assert_array_equal(d1, b2.distance)
    for i, m in enumerate(maps):
        st = k.stack(query, m) if q_snap else k.stack(m, query)
        a, p, score, _ = _search(st, keep)
        assert (a, p) == (a1[i], p1[i]) and np.float32(score / w) == pytest.approx(d1[i], rel=1e-6)
    assert k.search_batch(query, maps[:0], q_snap).alpha_col.shape == (0,)


def test_compass_batch_equals_per_pair():
    rng = np.random.default_rng(6)
    h, w = 8, 16
    k = NativeCompass(_elev(h), w, 3, distance="mean")
    query = rng.random((h, w, 3)).astype(np.float32)
    maps = rng.random((5, h, w, 3)).astype(np.float32)
    b1, b2 = k.compass_batch(query, maps, False, 1), k.compass_batch(query, maps, False, 0)
    assert b1.alpha_col is None
    np.testing.assert_array_equal(b1.psi_col, b2.psi_col)
    np.testing.assert_array_equal(b1.distance, b2.distance)
    for i, m in enumerate(maps):
        sums = k.stack(m, query).compass_sums()
        assert int(np.argmin(sums)) == b1.psi_col[i]
        assert sums.min() / w == pytest.approx(b1.distance[i], rel=1e-6)


# ------------------------------------------------------------------------------------- validation


def test_validation_errors_name_the_argument():
    h, w = 6, 8
    k = _warp(h, w, 1, 4)
    good = np.zeros((h, w), np.float32)
    with pytest.raises(ValueError, match="snapshot.*float32"):
        k.stack(good.astype(np.float64), good)
    with pytest.raises(ValueError, match="current.*\\(6, 7\\)"):
        k.stack(good, good[:, :7])
    bad = good.copy()
    bad[1, 2] = np.nan
    with pytest.raises(ValueError, match="current.*finite"):
        k.stack(good, bad)
    with pytest.raises(ValueError, match="maps.*finite"):
        k.search_batch(good, np.stack([good, bad]))
    with pytest.raises(ValueError, match="query"):
        k.search_batch(good[None], np.stack([good]))
    with pytest.raises(ValueError, match="n_alpha"):
        NativeWarp(_elev(h), w, 1, n_alpha=3, n_psi=4)
    with pytest.raises(ValueError, match="distance"):
        NativeWarp(_elev(h), w, 1, n_alpha=4, n_psi=4, distance="l2")
    with pytest.raises(ValueError, match="fmt_or_elevations"):
        NativeWarp(_elev(h)[::-1], w, 1, n_alpha=4, n_psi=4)
    st = k.stack(good, good)
    with pytest.raises(ValueError, match="keep_psi"):
        st.search(5)
    with pytest.raises(ValueError, match="pairs"):
        st.scores(np.zeros((3, 3), np.int32))
    with pytest.raises(ValueError, match="threads"):
        k.search_batch(good, good[None], threads=-1)


def test_raw_kernel_rejects_non_finite_and_bad_shapes():
    h, w = 6, 8
    k = _warp(h, w, 1, 4)
    raw = k._kernel
    good = np.zeros((h, w, 1), np.float32)
    bad = good.copy()
    bad[0, 0, 0] = np.inf
    with pytest.raises(ValueError):
        raw.stack(good, bad)
    with pytest.raises(ValueError):
        raw.stack(good, np.zeros((h, w + 1, 1), np.float32))
    with pytest.raises(TypeError):
        raw.stack(good, np.zeros((h, w, 1), np.float64))  # no silent conversion


def test_restricted_template_with_empty_columns_matches_reference():
    rng = np.random.default_rng(8)
    h, w, n = 7, 24, 12
    tmpl = build_template(w, minwarping_scales(), rho_min=3.0, rho_max=4.0)
    assert (np.diff(tmpl.offsets) == 0).any()  # some columns have no admissible entry
    k = NativeWarp(_elev(h), w, 1, template=tmpl, n_alpha=n, n_psi=n)
    s, cur = _pair(rng, h, w, 1)
    stack = k.stack(s, cur)
    st = stack.planes().astype(np.float64)
    grid = stack.search(None, True).grid
    np.testing.assert_allclose(grid, ref.search(st, tmpl, n, n)[3], rtol=1e-5, atol=1e-4)
    pairs = np.array([[0, 0], [5, 7], [23, 1]])
    np.testing.assert_allclose(stack.scores(pairs), ref.scores_at(st, tmpl, pairs), rtol=1e-5, atol=1e-4)
