"""Bootstrap confidence intervals over queries for PR AUC and Recall@K (seeded, paired), and of
the mean or median of per-item errors (:func:`statistic_replicates`: the pose report's pairs).

A replicate draws, for every variant pair of an appearance subset, as many queries as the pair has,
uniformly with replacement (``counts ~ Multinomial(n_query, 1/n_query)``); every candidate of a
query then counts ``counts[query]`` times, and so do its positives (``|P|`` included). The metrics
are recomputed on each replicate exactly as :mod:`vpr.metrics.retrieval` defines them: the 100
thresholds between the minimum and the maximum similarity of the candidates drawn, precision and
recall macro-averaged over variant pairs within a setting, then over settings, PR AUC with the
``(0, 1)`` anchor; Recall@K ``= sum_q c_q TP_K(q) / sum_q c_q |P(q)|`` per variant pair, macro-averaged.

Replicates are **paired**: the counts depend only on the seed and on the number of queries of every
variant pair, so every method evaluated on the same pairs sees the same resampled queries, and the
interval of a difference of two methods (or of a mean over training seeds) is the percentile
interval of that difference (mean) over the same replicates. The same seed gives the same intervals.

Intervals are percentile intervals ``[q_(1-level)/2, q_(1+level)/2]`` of the replicates.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from vpr.metrics.retrieval import (
    N_THRESHOLDS,
    VariantPairScores,
    macro_average,
    pr_auc,
    recall_from_hits,
    weighted_precision_recall,
)

__all__ = ["Interval", "QueryRecall", "draw_counts", "pr_auc_replicates", "recall_replicates",
           "statistic_replicates", "percentile_interval", "interval", "mean_interval"]


@dataclass(frozen=True)
class Interval:
    """A measured value with its bootstrap interval.

    Attributes:
        value: the metric on the data as measured (for a mean over members: the mean of theirs).
        low, high: the percentile interval of the replicates.
        level: the confidence level, e.g. 0.95.
        replicates: the number of bootstrap replicates.
    """

    value: float
    low: float
    high: float
    level: float
    replicates: int

    def format(self, digits: int = 2) -> str:
        """``"0.83 [0.79, 0.86]"``."""
        return f"{self.value:.{digits}f} [{self.low:.{digits}f}, {self.high:.{digits}f}]"


@dataclass(frozen=True)
class QueryRecall:
    """Per-query Recall@K counts of one variant pair (:func:`vpr.metrics.retrieval.query_hits`).

    Attributes:
        setting: the setting (macro-averaging key).
        hits: int64 ``[n_query, K]``, positives among each query's top K, for every K.
        n_pos: int64 ``[n_query]``, ``|P|`` of every query.
    """

    setting: str
    hits: np.ndarray
    n_pos: np.ndarray

    def __post_init__(self) -> None:
        hits = np.asarray(self.hits, dtype=np.int64)
        n_pos = np.asarray(self.n_pos, dtype=np.int64).ravel()
        if hits.ndim != 2 or hits.shape[0] != n_pos.size:
            raise ValueError(f"QueryRecall: hits must be [n_query, K] with n_query = {n_pos.size}, got "
                             f"shape {hits.shape}")
        object.__setattr__(self, "hits", hits)
        object.__setattr__(self, "n_pos", n_pos)

    def recall(self) -> np.ndarray:
        """Recall@K of the pair (:func:`~vpr.metrics.retrieval.recall_from_hits`): float64 ``[K]``."""
        return recall_from_hits(self.hits, self.n_pos)


def draw_counts(n_queries: Sequence[int], replicates: int, seed: int) -> list[np.ndarray]:
    """The query multiplicities of every replicate, for every variant pair.

    Args:
        n_queries: the number of queries of each variant pair, in a fixed order.
        replicates: ``B >= 1``.
        seed: numpy ``Generator`` seed; the result depends only on it, ``n_queries`` and ``B``.

    Returns:
        One int64 ``[B, n_query_i]`` per variant pair; every row sums to ``n_query_i``.
    """
    if int(replicates) < 1:
        raise ValueError(f"bootstrap replicates must be >= 1, got {replicates}")
    rng = np.random.default_rng(int(seed))
    out = []
    for n in n_queries:
        n = int(n)
        if n < 0:
            raise ValueError(f"a variant pair cannot have {n} queries")
        out.append(rng.multinomial(n, np.full(n, 1.0 / n), size=int(replicates)).astype(np.int64)
                   if n else np.zeros((int(replicates), 0), dtype=np.int64))
    return out


def _check_counts(n_items: int, counts: Sequence[np.ndarray]) -> int:
    if len(counts) != n_items:
        raise ValueError(f"expected one count array per variant pair ({n_items}), got {len(counts)}")
    sizes = {np.asarray(c).shape[0] for c in counts}
    if len(sizes) != 1:
        raise ValueError(f"every count array needs the same number of replicates, got {sorted(sizes)}")
    return sizes.pop()


def pr_auc_replicates(pairs: Sequence[VariantPairScores], counts: Sequence[np.ndarray],
                      n_thresholds: int = N_THRESHOLDS) -> np.ndarray:
    """PR AUC of an appearance subset on every replicate.

    Args:
        pairs: the subset's variant pairs, built with per-query data
            (:meth:`VariantPairScores.from_matrix` records it).
        counts: :func:`draw_counts` for ``[p.n_queries for p in pairs]``.
        n_thresholds: thresholds per replicate (paper: 100), between the minimum and maximum
            similarity of the candidates drawn.

    Returns:
        float64 ``[B]``.
    """
    b = _check_counts(len(pairs), counts)
    if not pairs or int(n_thresholds) < 2:
        raise ValueError(f"need at least one variant pair and >= 2 thresholds, got {len(pairs)} and "
                         f"{n_thresholds}")
    lo = np.full(b, np.inf)
    hi = np.full(b, -np.inf)
    for p, c in zip(pairs, counts, strict=True):
        c = np.asarray(c, dtype=np.int64)
        if c.shape != (b, p.n_queries):
            raise ValueError(f"variant pair {p.name!r}: counts must be [{b}, {p.n_queries}], got {c.shape}")
        if p.scores.size:
            # the extremes over the drawn candidates = over the drawn queries of each query's own
            # extremes ([B, n_queries], not [B, n_candidates])
            q_lo = np.full(p.n_queries, np.inf)
            q_hi = np.full(p.n_queries, -np.inf)
            np.minimum.at(q_lo, p.query, p.scores)
            np.maximum.at(q_hi, p.query, p.scores)
            lo = np.minimum(lo, np.where(c > 0, q_lo[None], np.inf).min(axis=1))
            hi = np.maximum(hi, np.where(c > 0, q_hi[None], -np.inf).max(axis=1))
    if not np.all(np.isfinite(lo)):
        raise ValueError("a bootstrap replicate drew no scored candidate (every variant pair empty?)")
    thr = lo[:, None] + (hi - lo)[:, None] * np.linspace(0.0, 1.0, int(n_thresholds))[None]
    precs, recs = [], []
    for p, c in zip(pairs, counts, strict=True):
        w = np.asarray(c, dtype=np.int64)[:, p.query].astype(np.float64)  # [B, n], one pair at a time
        prec, rec = weighted_precision_recall(p, w, thr, np.asarray(c) @ p.query_positives)
        precs.append(prec)
        recs.append(rec)
    settings = [p.setting for p in pairs]
    prec = macro_average(np.stack(precs), settings)  # [B, T]
    rec = macro_average(np.stack(recs), settings)
    return np.array([pr_auc(rec[i], prec[i]) for i in range(b)])


def recall_replicates(recalls: Sequence[QueryRecall], counts: Sequence[np.ndarray]) -> np.ndarray:
    """Macro-averaged Recall@K on every replicate.

    Args:
        recalls: per-query counts of every variant pair of the subset.
        counts: :func:`draw_counts` for ``[r.n_pos.size for r in recalls]``.

    Returns:
        float64 ``[B, K]`` (NaN where a replicate drew no positive of some variant pair).
    """
    b = _check_counts(len(recalls), counts)
    if not recalls:
        raise ValueError("recall_replicates needs at least one variant pair")
    per = []
    for r, c in zip(recalls, counts, strict=True):
        c = np.asarray(c, dtype=np.float64)
        if c.shape != (b, r.n_pos.size):
            raise ValueError(f"counts must be [{b}, {r.n_pos.size}], got {c.shape}")
        with np.errstate(divide="ignore", invalid="ignore"):
            per.append((c @ r.hits) / (c @ r.n_pos)[:, None])  # [B, K]
    return macro_average(np.stack(per), [r.setting for r in recalls])


def statistic_replicates(values: np.ndarray | Sequence[float], counts: np.ndarray, statistic: str
                         ) -> np.ndarray:
    """The mean or median of ``values`` in every replicate, each item counted as often as drawn.

    Args:
        values: float ``[n]``; NaN entries (e.g. a bearing error not measured) are left out.
        counts: int ``[B, n]`` multiplicities (:func:`draw_counts` rows, one column per item).
        statistic: ``"mean"`` or ``"median"`` (of the replicate's multiset, exactly as ``np.mean`` /
            ``np.median`` of the items repeated: the middle two averaged for an even count).

    Returns:
        float64 ``[B]``; NaN where a replicate drew no finite value.
    """
    v = np.asarray(values, dtype=np.float64).ravel()
    c = np.asarray(counts)
    if c.ndim != 2 or c.shape[1] != v.size:
        raise ValueError(f"counts must be [B, {v.size}] (one column per value), got shape {c.shape}")
    if statistic not in ("mean", "median"):
        raise ValueError(f"statistic must be 'mean' or 'median', got {statistic!r}")
    keep = np.isfinite(v)
    v, c = v[keep], c[:, keep].astype(np.int64)
    total = c.sum(axis=1)
    out = np.full(c.shape[0], np.nan)
    drawn = total > 0
    if not drawn.any():
        return out
    if statistic == "mean":
        out[drawn] = (c[drawn] @ v) / total[drawn]
        return out
    order = np.argsort(v, kind="stable")
    ranked = v[order]
    cum = np.cumsum(c[drawn][:, order], axis=1)  # [B', n]: items up to each rank
    t = total[drawn]
    lo = np.minimum((cum <= ((t - 1) // 2)[:, None]).sum(axis=1), v.size - 1)
    hi = np.minimum((cum <= (t // 2)[:, None]).sum(axis=1), v.size - 1)
    out[drawn] = 0.5 * (ranked[lo] + ranked[hi])
    return out


def percentile_interval(samples: np.ndarray, level: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
    """``(low, high)`` percentiles of ``samples`` ``[B, ...]`` along axis 0 (NaN replicates ignored)."""
    if not 0.0 < float(level) < 1.0:
        raise ValueError(f"confidence level must lie in (0, 1), got {level}")
    s = np.asarray(samples, dtype=np.float64)
    q = [50.0 * (1.0 - level), 50.0 * (1.0 + level)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # an all-NaN slice gives NaN
        low, high = np.nanpercentile(s, q, axis=0)
    return low, high


def interval(value: float, samples: np.ndarray, level: float = 0.95) -> Interval:
    """:class:`Interval` of one metric from its value and replicates ``[B]``."""
    s = np.asarray(samples, dtype=np.float64).ravel()
    low, high = percentile_interval(s, level)
    return Interval(float(value), float(low), float(high), float(level), int(s.size))


def mean_interval(values: Sequence[float], samples: Sequence[np.ndarray], level: float = 0.95) -> Interval:
    """Mean over members (e.g. training seeds; a difference passes its paired differences as one
    member) and the interval of the mean over paired replicates.

    Args:
        values: the members' measured values ``[M]``.
        samples: the members' replicates, ``M`` arrays ``[B]`` drawn with the same counts.
    """
    if len(values) == 0 or len(values) != len(samples):
        raise ValueError(f"mean_interval needs as many value as sample arrays (>= 1), got {len(values)} "
                         f"and {len(samples)}")
    return interval(float(np.mean(values)), np.mean(np.stack([np.ravel(s) for s in samples]), axis=0),
                    level)
