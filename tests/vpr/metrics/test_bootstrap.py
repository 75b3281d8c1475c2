"""Bootstrap over queries (vpr.metrics.bootstrap): properties against the plain metrics."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vpr.metrics.bootstrap import (
    QueryRecall,
    draw_counts,
    interval,
    mean_interval,
    pr_auc_replicates,
    recall_replicates,
    statistic_replicates,
)
from vpr.metrics.retrieval import VariantPairScores, macro_average, pr_curve, query_hits, recall_at_ks, top_k

KS = (1, 2, 5)


@st.composite
def variant_pairs(draw, max_pairs: int = 3):
    """Random variant pairs: similarity [n_q, n_m] (ties likely), positives (each query has >= 1),
    optional top-k candidates, two settings."""
    out = []
    for i in range(draw(st.integers(1, max_pairs))):
        n_q, n_m = draw(st.integers(1, 6)), draw(st.integers(2, 7))
        sim = np.array(draw(st.lists(st.integers(0, 6), min_size=n_q * n_m, max_size=n_q * n_m)),
                       dtype=np.float64).reshape(n_q, n_m) / 6.0
        node = np.array(draw(st.lists(st.integers(0, n_m - 1), min_size=n_q, max_size=n_q)))
        pos = np.zeros((n_q, n_m), dtype=bool)
        pos[np.arange(n_q), node] = True
        flags = draw(st.lists(st.booleans(), min_size=n_q * n_m, max_size=n_q * n_m))
        extra = np.array(flags).reshape(n_q, n_m)
        pos |= extra & draw(st.booleans())
        k = draw(st.one_of(st.none(), st.integers(1, n_m)))
        cand = None
        if k is not None:
            cand = np.zeros_like(pos)
            np.put_along_axis(cand, top_k(sim, k), True, axis=1)
        out.append((f"s{i % 2}", sim, pos, cand))
    return out


def _scores(pairs):
    return [VariantPairScores.from_matrix(s, sim, pos, cand, name=str(i))
            for i, (s, sim, pos, cand) in enumerate(pairs)]


def _recalls(pairs):
    return [QueryRecall(s, *query_hits(sim, pos, KS)) for s, sim, pos, _ in pairs]


def _materialised(pairs, counts_row):
    """The resample built explicitly: query rows repeated counts times (queries drawn 0 times dropped)."""
    out = []
    for (s, sim, pos, cand), c in zip(pairs, counts_row, strict=True):
        rows = np.repeat(np.arange(sim.shape[0]), c)
        if rows.size == 0:
            continue
        out.append((s, sim[rows], pos[rows], None if cand is None else cand[rows]))
    return out


@settings(max_examples=60, deadline=None)
@given(variant_pairs())
def test_every_query_once_is_the_measured_value(pairs):
    ps = _scores(pairs)
    ones = [np.ones((2, p.n_queries), dtype=np.int64) for p in ps]
    np.testing.assert_allclose(pr_auc_replicates(ps, ones), pr_curve(ps).auc(), rtol=0, atol=1e-12)
    measured = macro_average(np.stack([recall_at_ks(sim, pos, KS) for _, sim, pos, _ in pairs]),
                             [s for s, *_ in pairs])
    np.testing.assert_allclose(recall_replicates(_recalls(pairs), ones), np.stack([measured] * 2),
                               atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(variant_pairs(), st.integers(0, 2**31 - 1))
def test_replicate_equals_the_explicitly_resampled_data(pairs, seed):
    ps = _scores(pairs)
    counts = draw_counts([p.n_queries for p in ps], 3, seed)
    auc = pr_auc_replicates(ps, counts)
    rec = recall_replicates(_recalls(pairs), counts)
    for b in range(3):
        res = _materialised(pairs, [c[b] for c in counts])
        # a pair whose queries were all left out leaves the average (weights 0, no positives)
        if len(res) != len(pairs):
            continue
        np.testing.assert_allclose(auc[b], pr_curve(_scores(res)).auc(), atol=1e-12)
        direct = macro_average(np.stack([recall_at_ks(sim, pos, KS) for _, sim, pos, _ in res]),
                               [s for s, *_ in res])
        np.testing.assert_allclose(rec[b], direct, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.integers(0, 30), min_size=1, max_size=5), st.integers(1, 20), st.integers(0, 10**6))
def test_counts_are_seeded_and_draw_every_query_count(n_queries, replicates, seed):
    a = draw_counts(n_queries, replicates, seed)
    b = draw_counts(n_queries, replicates, seed)
    for n, x, y in zip(n_queries, a, b, strict=True):
        assert x.shape == (replicates, n)
        np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(x.sum(axis=1), n)


def test_another_seed_draws_other_queries():
    a, b = draw_counts([50], 20, 0)[0], draw_counts([50], 20, 1)[0]
    assert not np.array_equal(a, b)


@settings(max_examples=40, deadline=None)
@given(variant_pairs(), st.integers(0, 1000))
def test_interval_brackets_and_paired_difference_of_equal_methods_is_zero(pairs, seed):
    ps = _scores(pairs)
    counts = draw_counts([p.n_queries for p in ps], 50, seed)
    samples = pr_auc_replicates(ps, counts)
    iv = interval(pr_curve(ps).auc(), samples)
    assert 0.0 <= iv.low <= iv.high <= 1.0
    assert iv.replicates == 50
    diff = mean_interval([0.0], [samples - pr_auc_replicates(ps, counts)])
    assert diff.low == diff.high == 0.0


def test_perfect_ranking_has_a_point_interval_and_a_noisy_one_does_not():
    rng = np.random.default_rng(3)
    n = 40
    pos = np.eye(n, dtype=bool)
    perfect = VariantPairScores.from_matrix("s", np.where(pos, 1.0, 0.0) + 0.01 * rng.random((n, n)), pos)
    noisy_sim = np.where(pos, 0.6, 0.4) + 0.3 * rng.standard_normal((n, n))
    noisy = VariantPairScores.from_matrix("s", noisy_sim, pos)
    counts = draw_counts([n], 200, 0)
    iv = interval(1.0, pr_auc_replicates([perfect], counts))
    assert iv.low == iv.high == pytest.approx(1.0)
    iv = interval(pr_curve([noisy]).auc(), pr_auc_replicates([noisy], counts))
    assert iv.low < iv.value < iv.high


def test_mismatched_counts_are_rejected():
    p = VariantPairScores.from_matrix("s", np.eye(3), np.eye(3, dtype=bool))
    with pytest.raises(ValueError, match="counts must be"):
        pr_auc_replicates([p], [np.ones((4, 2), dtype=np.int64)])
    with pytest.raises(ValueError, match="one count array per variant pair"):
        pr_auc_replicates([p, p], [np.ones((4, 3), dtype=np.int64)])
    with pytest.raises(ValueError, match="replicates must be >= 1"):
        draw_counts([3], 0, 0)
    with pytest.raises(ValueError, match="per-query data"):
        _ = VariantPairScores("s", [0.1], [True], 1).n_queries
    with pytest.raises(ValueError, match="query_positives must"):
        VariantPairScores("s", [0.1], [True], 1, query=[0], query_positives=[2])


@settings(max_examples=60, deadline=None)
@given(st.lists(st.one_of(st.floats(-1e3, 1e3), st.just(float("nan"))), min_size=1, max_size=12),
       st.integers(1, 6), st.integers(0, 2**31 - 1))
def test_statistic_replicates_equal_the_statistic_of_the_repeated_items(values, replicates, seed):
    v = np.asarray(values)
    counts = draw_counts([v.size], replicates, seed)[0]
    for name, fn in (("mean", np.mean), ("median", np.median)):
        got = statistic_replicates(v, counts, name)
        for row, c in zip(got, counts, strict=True):
            drawn = np.repeat(v, c)
            drawn = drawn[np.isfinite(drawn)]
            if drawn.size == 0:
                assert np.isnan(row)
            else:
                assert row == pytest.approx(fn(drawn), rel=1e-12, abs=1e-9)
    ones = np.ones((1, v.size), dtype=np.int64)  # every item once: the measured statistic
    finite = v[np.isfinite(v)]
    if finite.size:
        assert statistic_replicates(v, ones, "median")[0] == np.median(finite)


def test_statistic_replicates_reject_bad_input():
    with pytest.raises(ValueError, match=r"counts must be \[B, 3\]"):
        statistic_replicates([1.0, 2.0, 3.0], np.ones((2, 2), dtype=np.int64), "median")
    with pytest.raises(ValueError, match="statistic must be 'mean' or 'median'"):
        statistic_replicates([1.0], np.ones((1, 1), dtype=np.int64), "p95")
