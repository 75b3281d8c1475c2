"""Recall@K, PR curves and PR AUC (paper 000 definitions): hand cases, properties, scikit-learn."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from vpr.metrics.retrieval import (
    VariantPairScores,
    macro_average,
    pr_auc,
    pr_curve,
    precision_recall,
    recall_at_k,
    recall_at_ks,
    subset_thresholds,
    top_k,
)

SIM = np.array([[0.9, 0.1, 0.5], [0.2, 0.3, 0.8], [0.4, 0.6, 0.7]])


# ---------------------------------------------------------------- hand-computed cases
def test_recall_at_k_hand():
    pos = np.eye(3, dtype=bool)
    # query 0: positive ranked 1st, query 1: 2nd, query 2: 1st
    assert recall_at_k(SIM, pos, 1) == pytest.approx(2 / 3)
    np.testing.assert_allclose(recall_at_ks(SIM, pos, [1, 2, 3, 10]), [2 / 3, 1, 1, 1])


def test_recall_counts_positive_pairs_not_queries():
    # two positives for query 0 (two map images at its node): |P| = 2 + 1
    pos = np.array([[True, True, False], [False, False, True], [False, False, False]])
    assert recall_at_k(SIM, pos, 1) == pytest.approx(2 / 3)  # q0 finds map 0, q1 finds map 2
    assert np.isnan(recall_at_k(SIM, np.zeros((3, 3), bool), 1))


def test_top_k_ties_lower_index_first():
    np.testing.assert_array_equal(top_k(np.zeros((2, 4)), 3), [[0, 1, 2], [0, 1, 2]])
    np.testing.assert_array_equal(top_k(SIM, 2), [[0, 2], [2, 1], [2, 1]])
    with pytest.raises(ValueError, match="k must be"):
        top_k(SIM, 0)


def test_precision_recall_hand():
    pair = VariantPairScores("A", [0.9, 0.8, 0.6, 0.1], [True, False, True, False], n_positives=3)
    prec, rec = precision_recall(pair, [0.1, 0.6, 0.85, 0.95])
    np.testing.assert_allclose(rec, [2 / 3, 2 / 3, 1 / 3, 0])
    np.testing.assert_allclose(prec, [0.5, 2 / 3, 1.0, 1.0])


def test_precision_is_one_at_zero_recall_even_with_false_positives():
    pair = VariantPairScores("A", [0.9, 0.5], [False, True], n_positives=1)
    prec, rec = precision_recall(pair, [0.7])
    assert rec[0] == 0 and prec[0] == 1.0  # one false positive, no true positive: still P := 1


def test_macro_average_settings_then_pairs():
    # setting A: pairs 1.0 and 0.0 -> 0.5; setting B: 0.25 -> (0.5 + 0.25) / 2, not the pair mean
    assert float(macro_average([1.0, 0.0, 0.25], ["A", "A", "B"])) == pytest.approx(0.375)
    np.testing.assert_allclose(macro_average([[1, 0], [0, 0], [0.5, 1]], ["A", "A", "B"]), [0.5, 0.5])
    with pytest.raises(ValueError, match="one row per variant pair"):
        macro_average([1.0, 2.0], ["A"])


def test_thresholds_span_the_whole_subset():
    pairs = [VariantPairScores("A", [0.0, 1.0], [True, False], 1),
             VariantPairScores("B", [3.0], [True], 1)]
    thr = subset_thresholds(pairs)
    assert thr.size == 100 and thr[0] == 0.0 and thr[-1] == 3.0
    np.testing.assert_allclose(np.diff(thr), 3.0 / 99)


def test_pr_auc_hand_and_anchor():
    assert pr_auc([1.0, 0.5], [0.5, 1.0]) == pytest.approx(0.5 + 0.5 * 0.75)
    assert pr_auc([1.0, 0.5], [0.5, 1.0], anchor=False) == pytest.approx(0.375)
    # order of the points does not matter
    assert pr_auc([0.5, 1.0], [1.0, 0.5]) == pytest.approx(0.875)


def test_perfect_separation_scores_one():
    pair = VariantPairScores("A", [0.9, 0.8, 0.1, 0.2], [True, True, False, False], 2)
    assert pr_curve([pair]).auc() == pytest.approx(1.0)
    assert pr_curve([pair]).auc(anchor=False) == pytest.approx(0.5)  # bare curve starts at R = 0.5


def test_unretrieved_positives_cap_recall():
    sim = np.array([[0.9, 0.1], [0.8, 0.2]])
    pos = np.eye(2, dtype=bool)
    cand = np.array([[True, False], [True, False]])  # retrieval returned map 0 only
    pair = VariantPairScores.from_matrix("A", sim, pos, cand)
    assert pair.n_positives == 2 and pair.scores.size == 2
    assert pr_curve([pair]).recall.max() == pytest.approx(0.5)


def test_validation_messages():
    with pytest.raises(ValueError, match="same length"):
        VariantPairScores("A", [1.0, 2.0], [True], 1)
    with pytest.raises(ValueError, match="n_positives"):
        VariantPairScores("A", [1.0, 2.0], [True, True], 1)
    with pytest.raises(ValueError, match="2-D"):
        recall_at_k(np.zeros(3), np.zeros(3, bool), 1)


# ---------------------------------------------------------------- properties
scores_st = hnp.arrays(np.float64, st.integers(1, 30), elements=st.floats(-5, 5, allow_nan=False))


@st.composite
def variant_pairs(draw):
    out = []
    for i in range(draw(st.integers(1, 4))):
        s = draw(scores_st)
        lab = draw(hnp.arrays(bool, s.shape))
        extra = draw(st.integers(0, 3))
        out.append(VariantPairScores(draw(st.sampled_from("AB")) + "", s, lab, int(lab.sum()) + extra,
                                     name=str(i)))
    return out


@settings(max_examples=60, deadline=None)
@given(hnp.arrays(np.float64, hnp.array_shapes(min_dims=2, max_dims=2, max_side=8),
                  elements=st.floats(-1, 1, allow_nan=False)), st.data())
def test_recall_monotone_in_k(sim, data):
    pos = data.draw(hnp.arrays(bool, sim.shape))
    pos[0, 0] = True
    r = recall_at_ks(sim, pos, range(1, sim.shape[1] + 1))
    assert np.all(np.diff(r) >= 0) and np.all((r >= 0) & (r <= 1))
    assert r[-1] == pytest.approx(1.0)  # exhaustive: every positive is within the whole map


@settings(max_examples=60, deadline=None)
@given(variant_pairs())
def test_pr_curve_properties(pairs):
    curve = pr_curve(pairs)
    assert curve.thresholds.size == 100
    assert np.all((curve.precision >= 0) & (curve.precision <= 1))
    assert np.all((curve.recall >= 0) & (curve.recall <= 1))
    assert np.all(np.diff(curve.recall) <= 1e-12)  # recall never rises with the threshold
    auc = curve.auc()
    assert 0.0 <= auc <= 1.0 and 0.0 <= curve.auc(anchor=False) <= auc + 1e-12
    # exact rescaling by 2 keeps every comparison, so the area is unchanged
    doubled = [VariantPairScores(p.setting, 2 * p.scores, p.labels, p.n_positives) for p in pairs]
    assert pr_curve(doubled).auc() == pytest.approx(auc)
    assert pr_curve(pairs[::-1]).auc() == pytest.approx(auc)  # pair order does not matter


# ---------------------------------------------------------------- scikit-learn
sklearn_metrics = pytest.importorskip("sklearn.metrics")


@pytest.mark.parametrize("seed", range(8))
def test_agrees_with_sklearn_where_definitions_coincide(seed):
    rng = np.random.default_rng(seed)
    n = 60
    labels = rng.random(n) < 0.3
    labels[:2] = [True, False]
    scores = rng.normal(size=n) + 1.5 * labels
    if seed % 2:
        scores[1] = scores.max() + 1.0  # the best-scored candidate is a negative
    pair = VariantPairScores("A", scores, labels, int(labels.sum()))
    sk_p, sk_r, sk_t = sklearn_metrics.precision_recall_curve(labels, scores)
    prec, rec = precision_recall(pair, sk_t)
    np.testing.assert_allclose(rec, sk_r[:-1])
    has_tp = rec > 0
    np.testing.assert_allclose(prec[has_tp], sk_p[:-1][has_tp])
    # where recall is 0 sklearn reports the true precision (0: only false positives); we report 1
    np.testing.assert_array_equal(prec[~has_tp], 1.0)
    assert np.all(sk_p[:-1][~has_tp] == 0.0)
    for t in sk_t[::7]:
        pred = scores >= t
        p1, r1 = precision_recall(pair, [t])
        assert r1[0] == pytest.approx(sklearn_metrics.recall_score(labels, pred))
        if r1[0] > 0:
            assert p1[0] == pytest.approx(sklearn_metrics.precision_score(labels, pred))
    # same thresholds: the area equals sklearn's auc(recall, precision) exactly when the best-scored
    # candidate is a positive; otherwise sklearn's curve drops to (0, 0) and ours stays at (0, 1)
    ours = pr_curve([pair], thresholds=sk_t).auc()
    theirs = sklearn_metrics.auc(sk_r, sk_p)
    top_is_positive = bool(labels[np.argmax(scores)])
    if top_is_positive:
        assert ours == pytest.approx(theirs)
    else:
        r1 = rec[has_tp][-1]  # smallest positive recall, reached at the next lower threshold
        p1 = prec[has_tp][-1]
        assert ours - theirs == pytest.approx(0.5 * r1 * (p1 + 1.0) - 0.5 * r1 * p1)


def test_fixed_100_thresholds_differ_from_all_score_thresholds():
    # positives at 1.0 and 0.5, negatives at 0.501 and 0.0: the 100 equally spaced thresholds never
    # separate 0.5 from 0.501, the scores themselves do
    labels = np.array([True, False, True, False])
    scores = np.array([1.0, 0.501, 0.5, 0.0])
    pair = VariantPairScores("A", scores, labels, 2)
    sk_p, sk_r, sk_t = sklearn_metrics.precision_recall_curve(labels, scores)
    assert sklearn_metrics.auc(sk_r, sk_p) == pytest.approx(19 / 24)
    assert pr_curve([pair], thresholds=sk_t).auc() == pytest.approx(19 / 24)
    assert pr_curve([pair]).auc() == pytest.approx(11 / 12)  # the paper's 100 thresholds
    # and neither is sklearn's average precision (a step sum, not a trapezoid)
    assert sklearn_metrics.average_precision_score(labels, scores) == pytest.approx(5 / 6)
