"""Property tests of the native kernels on small random images (hypothesis)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from native_emulation import emulate_planes, normalised, tables_for

from vpr.holistic import reference as ref
from vpr.holistic.backends.native import NativeCompass, NativeWarp, cpu_features
from vpr.holistic.scale_planes import compass_scales

ISAS = cpu_features().split()
SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def problems(draw):
    """(h, w, c, n, distance, snapshot, current) with zeros, constants and extreme magnitudes."""
    h = draw(st.integers(3, 10))
    w = draw(st.sampled_from([8, 12, 16, 24]))
    c = draw(st.sampled_from([1, 1, 3]))
    n = draw(st.sampled_from([d for d in (2, 4, 6, 8, 12) if w % d == 0 and d <= w]))
    distance = draw(st.sampled_from(["nsad", "nsada", "mean"]))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    scale = draw(st.sampled_from([1.0, 1e-30, 1e-6, 1e6, 1e30]))

    def image():
        kind = draw(st.sampled_from(["normal", "positive", "zeros", "constant", "sparse"]))
        if kind == "zeros":
            return np.zeros((h, w, c))
        if kind == "constant":
            return np.full((h, w, c), rng.uniform(-2, 2))
        x = rng.standard_normal((h, w, c))
        if kind == "positive":
            x = np.abs(x)
        if kind == "sparse":
            x = x * (rng.random((h, w, c)) < 0.2)
        return x

    grid = draw(st.sampled_from([None, 60, 200, 255]))  # 8-bit sources: multiples of 1/255
    if grid is not None:
        raw = rng.integers(0, grid + 1, size=(2, h + 1, w, c)) / 255.0
        s, cur = (np.diff(raw, axis=1) if draw(st.booleans()) else raw[:, 1:]).astype(np.float32)
        return h, w, c, n, distance, s, cur
    s = (image() * scale).astype(np.float32)
    cur = (image() * scale).astype(np.float32)
    return h, w, c, n, distance, s, cur


def _elev(h):
    return np.deg2rad(np.linspace(70.0, -5.0, h))


@given(problems())
@SETTINGS
def test_warp_planes_exact_emulation_isas_identical_and_search_consistent(prob):
    h, w, c, n, distance, s, cur = prob
    results = []
    for isa in ISAS:
        k = NativeWarp(_elev(h), w, c, n_alpha=n, n_psi=n, distance=distance, isa=isa)
        st = k.stack(s, cur)
        r = st.search(None, True)
        results.append((st.planes(), st.compass_sums(), r.grid, r.alpha_col, r.psi_col, r.score))
    planes, sums, grid, a, p, score = results[0]
    for other in results[1:]:
        for x, y in zip(results[0], other, strict=True):
            np.testing.assert_array_equal(np.asarray(x), np.asarray(y))
    # exact emulation of the quantised kernel
    # exact emulation of the quantised kernel (which sums the channels; the wrapper averages them)
    np.testing.assert_allclose(planes * c, emulate_planes(s, cur, tables_for(h), distance), atol=1e-5)
    assert np.all(planes >= 0) and np.all(planes <= 1 + 1e-6)
    # search and compass are exact on the kernel's own planes
    st64 = planes.astype(np.float64)
    np.testing.assert_allclose(sums, ref.compass_sums(st64), rtol=1e-5, atol=1e-4)
    ra, rp, rscore, rgrid = ref.search(st64, k.template, n, n)
    np.testing.assert_allclose(grid, rgrid, rtol=1e-5, atol=1e-4)
    assert score == pytest.approx(rscore, abs=1e-4)
    assert grid[a // (w // n), p // (w // n)] == pytest.approx(rgrid.min(), abs=1e-4)


@given(problems())
@SETTINGS
def test_warp_planes_close_to_float_reference(prob):
    h, w, c, n, distance, s, cur = prob
    k = NativeWarp(_elev(h), w, c, n_alpha=n, n_psi=n, distance=distance)
    want = ref.scale_plane_stack(*normalised(s, cur), tables_for(h), distance)
    err = np.abs(k.stack(s, cur).planes() - want)
    # per column pair: 0.5 / qscale from the plane quantisation plus about 2 h input quanta relative
    # to the quantised denominator (documented in vpr.holistic.backends.native); this bound is loose on faint
    # columns, so check it on average and bound the worst case by the largest possible distance
    assert err.max() <= 1 + 1e-6
    dense = not (np.count_nonzero(s) < s.size or np.count_nonzero(cur) < cur.size)
    if dense:
        assert err.mean() <= 0.2


@given(problems(), st.integers(1, 6))
@SETTINGS
def test_compass_acceleration_and_batches(prob, keep):
    h, w, c, n, distance, s, cur = prob
    keep = min(keep, n)
    k = NativeWarp(_elev(h), w, c, n_alpha=n, n_psi=n, distance=distance)
    st = k.stack(s, cur)
    r = st.search(keep, True)
    # the reference runs on the kernel's integer plane values, so compass-sum ties (which decide the
    # psi steps kept) are exact ties there too, as in the kernel's integer sums
    unit = c * k.qscale
    q = np.rint(st.planes().astype(np.float64) * unit)
    ra, rp, rscore, rgrid = ref.search(q, k.template, n, n, keep)
    np.testing.assert_allclose(r.grid, rgrid / unit, rtol=1e-5, atol=1e-4)
    assert np.isfinite(r.grid).sum(axis=1).max() == keep
    maps = np.stack([cur, s, cur])
    b = k.search_batch(s, maps, True, keep, threads=2)
    assert (b.alpha_col[0], b.psi_col[0]) == (r.alpha_col, r.psi_col)
    assert b.distance[0] == pytest.approx(r.distance, rel=1e-6, abs=1e-9)
    comp = NativeCompass(_elev(h), w, c, distance=distance)
    cst = comp.stack(s, cur)
    sums = cst.compass_sums()
    psi = int(np.argmin(sums))
    np.testing.assert_allclose(
        cst.planes() * c, emulate_planes(s, cur, tables_for(h, compass_scales()), distance), atol=1e-5
    )
    cb = comp.compass_batch(cur, np.stack([s, s]), False, 2)
    cb_swapped = comp.compass_batch(s, np.stack([cur, cur]), True, 2)
    assert list(cb_swapped.psi_col) == [psi, psi]
    assert cb_swapped.distance[0] == pytest.approx(sums.min() / w, rel=1e-6, abs=1e-9)
    assert list(cb.psi_col) == [psi, psi]
