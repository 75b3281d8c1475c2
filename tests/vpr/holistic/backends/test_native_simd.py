"""The vectorised parts of the native kernel against the scalar path and exact integer references:
fine-search scores, the swapped stack of the symmetric search, the shared query of batches, and the
ISA chosen per kernel object."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from vpr import _native
from vpr.data.formats import get_format
from vpr.holistic import reference as ref
from vpr.holistic.backends.base import swapped_stack
from vpr.holistic.backends.native import NativeWarp, cpu_features
from vpr.holistic.bench import bench_pairs
from vpr.holistic.preprocessing import edge_filter
from vpr.holistic.scale_planes import ScaleSet, magnification_tables, minwarping_scales
from vpr.holistic.template import build_template

ISAS = cpu_features().split()
DISTANCES = ("nsad", "nsada", "mean")


def _elev(h: int) -> np.ndarray:
    return np.deg2rad(np.linspace(70.0, -5.0, h))


def _pair(rng, h, w, c, shift=5):
    s = rng.standard_normal((h, w, c)).astype(np.float32)
    cur = np.roll(s, shift, axis=1) + 0.2 * rng.standard_normal((h, w, c)).astype(np.float32)
    return s, cur.astype(np.float32)


def _pano_pair(seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    s, c = bench_pairs(1, seed)[0]
    return edge_filter(s), edge_filter(c)


def _clustered(rng, a0: int, p0: int, n: int, std: float) -> np.ndarray:
    """int64 [n, 2] hypotheses around (a0, p0) like the fine search, some far outside [0, w)."""
    return np.rint(np.stack([rng.normal(a0, std, n), rng.normal(p0, std, n)], axis=1)).astype(np.int64)


def _integer_planes(stack) -> np.ndarray:
    """float64 [K, w, w] quantised plane values q (exact integers) of a native stack."""
    raw = stack._raw
    q = np.rint(raw.planes().astype(np.float64) * stack._owner.qscale)
    np.testing.assert_allclose(q / stack._owner.qscale, raw.planes(), rtol=1e-6)
    return q


# ------------------------------------------------------------------------------------ fine search


@pytest.mark.parametrize("distance", DISTANCES)
@pytest.mark.parametrize("c", [1, 3])
def test_fine_scores_are_exact_integer_sums_on_every_isa(distance, c):
    rng = np.random.default_rng(11)
    h, w, n = 9, 24, 8  # alpha step 3: three residues per psi
    s, cur = _pair(rng, h, w, c)
    pairs = np.concatenate([_clustered(rng, 7, 20, 300, 4.0), rng.integers(-50, 80, (200, 2))])
    outs = []
    for isa in ISAS:
        k = NativeWarp(_elev(h), w, c, n_alpha=n, n_psi=n, distance=distance, isa=isa)
        st = k.stack(s, cur)
        got = st.scores(pairs)
        want = ref.scores_at(_integer_planes(st), k.template, pairs % w)  # exact integer sums
        np.testing.assert_array_equal(np.rint(got * c * k.qscale), want)
        outs.append(got)
    for o in outs[1:]:
        np.testing.assert_array_equal(o, outs[0])  # every ISA equals the first (best) and the scalar one


def test_fine_scores_equal_the_coarse_grid_at_pano288_size():
    rng = np.random.default_rng(3)
    s, c = _pano_pair(2)
    elev = get_format("pano288").edge_filtered().elevations
    grids, fines = [], []
    pairs = None
    for isa in ISAS:
        st = NativeWarp(elev, 288, 1, isa=isa).stack(s, c)
        r = st.search(None, True)
        grids.append(r.grid)
        # 1024 samples around the optimum (the fine search) plus every grid step of one psi
        if pairs is None:
            pairs = _clustered(rng, r.alpha_col, r.psi_col, 1024, 0.03 * 288)
        fines.append(st.scores(pairs))
        on_grid = np.stack([np.arange(96) * 3, np.full(96, r.psi_col)], axis=1)
        np.testing.assert_array_equal(st.scores(on_grid), r.grid[:, r.psi_col // 3])
        assert st.scores(np.array([[r.alpha_col, r.psi_col]]))[0] == r.score
    for g, f in zip(grids[1:], fines[1:], strict=True):
        np.testing.assert_array_equal(g, grids[0])
        np.testing.assert_array_equal(f, fines[0])


# ---------------------------------------------------------------------------------- swapped stack


@pytest.mark.parametrize("distance", DISTANCES)
@pytest.mark.parametrize("c", [1, 3])
def test_swapped_stack_is_bit_identical_to_the_swapped_pair(distance, c):
    rng = np.random.default_rng(4)
    h, w, n = 10, 24, 12
    s, cur = _pair(rng, h, w, c)
    pairs = rng.integers(0, w, (100, 2))
    for isa in ISAS:
        k = NativeWarp(_elev(h), w, c, n_alpha=n, n_psi=n, distance=distance, isa=isa)
        st = k.stack(s, cur)
        assert st.swappable
        sw, want = st.swapped(), k.stack(cur, s)
        np.testing.assert_array_equal(sw.planes(), want.planes())
        np.testing.assert_array_equal(sw.compass_sums(), want.compass_sums())
        np.testing.assert_array_equal(sw.search(None, True).grid, want.search(None, True).grid)
        np.testing.assert_array_equal(sw.search(4, True).grid, want.search(4, True).grid)
        np.testing.assert_array_equal(sw.scores(pairs), want.scores(pairs))
        # the swapped stack's planes are the transposed planes of the mirrored scale
        np.testing.assert_array_equal(sw.planes(), st.planes()[::-1].transpose(0, 2, 1))
        np.testing.assert_array_equal(sw.swapped().planes(), st.planes())


def test_swapped_stack_at_pano288_size():
    s, c = _pano_pair(5)
    k = NativeWarp(get_format("pano288").edge_filtered().elevations, 288, 1)
    st = k.stack(s, c)
    np.testing.assert_array_equal(st.swapped().search(None, True).grid, k.stack(c, s).search(None, True).grid)


def test_asymmetric_scales_are_not_swappable_and_fall_back():
    rng = np.random.default_rng(8)
    h, w = 8, 16
    s, cur = _pair(rng, h, w, 1)
    sig = np.array([0.5, 1.0, 1.5])  # not inversion-symmetric: plane 2 is not plane 0 mirrored
    scales = ScaleSet(sigmas=sig, thresholds=np.sqrt(sig[:-1] * sig[1:]), max_threshold=2.5)
    k = NativeWarp(_elev(h), w, 1, scales=scales, n_alpha=8, n_psi=8)
    st = k.stack(s, cur)
    assert not st.swappable
    with pytest.raises(ValueError, match="swapped"):
        st.swapped()
    # the protocol helper builds the swapped pair from the images instead
    np.testing.assert_array_equal(swapped_stack(k, st, s, cur).planes(), k.stack(cur, s).planes())


# --------------------------------------------------------------------------------------- batches


@pytest.mark.parametrize("q_snap", [True, False])
@pytest.mark.parametrize("distance", ["nsad", "mean"])
def test_batch_shared_query_equals_per_pair_stacks(q_snap, distance):
    """Maps on the query's 1/255 grid share its quantised variants; an off-grid map and one with a
    larger maximum need their own; every result equals the pair's own stack."""
    rng = np.random.default_rng(12)
    h, w, n = 8, 24, 12
    raw = rng.integers(0, 120, size=(7, h + 1, w, 1)) / 255.0
    imgs = np.diff(raw, axis=1).astype(np.float32)
    query, maps = imgs[0], imgs[1:].copy()
    maps[2] += np.float32(1e-3)  # off the grid: the pair's scale is 127 / max
    maps[4] *= np.float32(3.0)  # more than 1% of the values saturate: scale 127 / max
    k = NativeWarp(_elev(h), w, 1, n_alpha=n, n_psi=n, distance=distance)
    for keep in (None, 4):
        b = k.search_batch(query, maps, q_snap, keep, threads=2)
        for i, m in enumerate(maps):
            st = k.stack(query, m) if q_snap else k.stack(m, query)
            r = st.search(keep)
            assert (r.alpha_col, r.psi_col) == (b.alpha_col[i], b.psi_col[i])
            assert np.float32(r.score / w) == np.float32(b.distance[i])
    cb = k.compass_batch(query, maps, q_snap, threads=2)
    for i, m in enumerate(maps):
        sums = (k.stack(query, m) if q_snap else k.stack(m, query)).compass_sums()
        assert int(np.argmin(sums)) == cb.psi_col[i]


def test_batch_rejects_a_non_finite_query_naming_it():
    h, w = 6, 12
    k = NativeWarp(_elev(h), w, 1, n_alpha=6, n_psi=6)
    maps = np.zeros((2, h, w), np.float32)
    q = np.zeros((h, w), np.float32)
    q[0, 0] = np.nan
    with pytest.raises(ValueError, match="query"):
        k.search_batch(q, maps)


# ------------------------------------------------------------------------------------------- ISA


def test_isa_is_chosen_per_kernel_object():
    assert not hasattr(_native, "set_isa") and not hasattr(_native, "get_isa")
    kernels = [NativeWarp(_elev(6), 12, 1, n_alpha=6, n_psi=6, isa=isa) for isa in ISAS]
    assert [k.isa for k in kernels] == ISAS  # side by side, each keeps its own
    assert NativeWarp(_elev(6), 12, 1, n_alpha=6, n_psi=6).isa == ISAS[0]
    rng = np.random.default_rng(1)
    s, cur = _pair(rng, 6, 12, 1)
    grids = [k.stack(s, cur).search(None, True).grid for k in kernels]
    for g in grids[1:]:
        np.testing.assert_array_equal(g, grids[0])


# --------------------------------------------------------------------------- the previous kernel

#: SHA-256 prefixes of planes, compass sums, full and compass-pruned grids and 1024 fine scores at
#: pano288 size, computed with the kernel before the vector-traits rewrite (main at 7aa1765)
PREVIOUS_KERNEL = {
    ("nsad", 1): "c5eedbf768b89dfc",
    ("nsada", 1): "d6631407097122d6",
    ("mean", 1): "c879fcbcd6edd26f",
    ("mean", 3): "cff0528471828b56",
}


@pytest.mark.parametrize(("distance", "c"), sorted(PREVIOUS_KERNEL))
def test_every_isa_reproduces_the_previous_kernel_bit_for_bit(distance, c):
    """Integer inputs and tables rounded to 1/64 (exact whatever the libm), so the digest depends on
    the kernel alone."""
    scales = minwarping_scales()
    tables = magnification_tables(np.deg2rad(75.0 * (1 - (np.arange(47) + 0.5) / 47)), scales)
    frac = (np.round(tables.frac * 64) / 64).astype(np.float32)
    tmpl = build_template(288, scales)
    raw = np.random.default_rng(7).integers(0, 256, (2, 48, 288, 3))
    s, cur = (np.diff(raw, axis=1) / 255.0).astype(np.float32)
    pairs = (np.arange(2048, dtype=np.int32).reshape(1024, 2) * 37) % 288
    side, row0 = np.ascontiguousarray(tables.side, np.int8), np.ascontiguousarray(tables.row0, np.int32)
    entries = (tmpl.offsets.astype(np.int32), tmpl.shift.astype(np.int32), tmpl.plane.astype(np.int32))
    for isa in ISAS:
        k = _native.WarpKernel(47, 288, c, side, row0, frac, *entries, 96, 96, DISTANCES.index(distance), isa)
        st = k.stack(np.ascontiguousarray(s[..., :c]), np.ascontiguousarray(cur[..., :c]))
        digest = hashlib.sha256()
        grids = (st.search(0, True)[3], st.search(29, True)[3])
        for arr in (st.planes(), st.compass_sums(), *grids, st.scores(pairs)):
            digest.update(np.ascontiguousarray(arr).tobytes())
        assert digest.hexdigest()[:16] == PREVIOUS_KERNEL[(distance, c)], isa
