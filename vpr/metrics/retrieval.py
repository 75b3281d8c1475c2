"""Place-recognition metrics exactly as paper 000 defines them: Recall@K, PR curves, PR AUC.

Definitions (paper 000, "Experimental setup" and "Metrics for spatial verification"; DESIGN.md
"Metrics"):

- A **variant pair** (map variant, query variant) of one **setting** is evaluated on its own. An image
  pair (query q, map image m) is a *positive* if both were captured at the same grid node (same x, y).
  ``P`` is the set of all positives of the variant pair, retrieved or not.
- **Recall@K** of a variant pair: ``|TP| / |P|`` where ``TP`` are the positives among the K most
  similar map images of each query (ties broken by the lower map index).
- **PR curve** of an *appearance subset* (all variant pairs of one kind, over all settings): 100
  equally spaced thresholds between the minimum and the maximum of all similarities of the subset; a
  pair is "same place" if ``similarity >= threshold``. Per variant pair ``R = |TP| / |P|`` and
  ``P = |TP| / (|TP| + |FP|)``, with ``P := 1`` whenever ``R = 0``. Both are macro-averaged: first the
  mean over the variant pairs of a setting, then the mean over settings.
- **PR AUC**: trapezoidal area under (recall, precision), ordered by recall. The curve is anchored at
  ``(R, P) = (0, 1)``: that is the value the ``P := 1`` convention gives to every threshold above the
  subset's maximum, and without it a perfectly separating method could not reach the score of 1.0 that
  paper 000 reports (Fig. 15 caption). ``anchor=False`` gives the bare 100-point area.

Similarities follow DESIGN.md: ``similarity = -distance``, larger = more similar. Candidates that a
retrieval stage did not return are simply absent from a pair's scores but still count in ``|P|``.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "VariantPairScores",
    "PRCurve",
    "top_k",
    "recall_at_k",
    "recall_from_hits",
    "recall_at_ks",
    "query_hits",
    "macro_average",
    "subset_thresholds",
    "precision_recall",
    "weighted_precision_recall",
    "pr_curve",
    "pr_auc",
]

N_THRESHOLDS = 100


def _as_matrix(name: str, value: np.ndarray, dtype: type | None = None) -> np.ndarray:
    arr = np.asarray(value) if dtype is None else np.asarray(value, dtype=dtype)
    if arr.ndim != 2:
        raise ValueError(f"{name} must be a 2-D array [n_query, n_map], got shape {arr.shape}")
    return arr


@dataclass(frozen=True)
class VariantPairScores:
    """Similarities of the candidate image pairs of one variant pair.

    Attributes:
        setting: name of the setting the variant pair belongs to (macro-averaging key).
        scores: float64 ``[n]``, similarity of every candidate (query, map) pair; larger = more similar.
        labels: bool ``[n]``, True where the candidate is a positive (same grid node).
        n_positives: ``|P|``, the number of positives of the variant pair, including positives that the
            retrieval stage did not return (so ``n_positives >= labels.sum()``).
        name: optional label of the variant pair (e.g. ``"lights->no_lights"``).
        query: int64 ``[n]``, the query (row of the similarity matrix) of every candidate, or None;
            with ``query_positives`` it lets :mod:`vpr.metrics.bootstrap` resample queries.
        query_positives: int64 ``[n_query]``, ``|P|`` of every query (retrieved or not), or None.
    """

    setting: str
    scores: np.ndarray
    labels: np.ndarray
    n_positives: int
    name: str = ""
    query: np.ndarray | None = None
    query_positives: np.ndarray | None = None

    def __post_init__(self) -> None:
        scores = np.asarray(self.scores, dtype=np.float64).ravel()
        labels = np.asarray(self.labels, dtype=bool).ravel()
        if scores.shape != labels.shape:
            raise ValueError(f"scores and labels must have the same length, got {scores.shape} "
                             f"and {labels.shape}")
        if not np.all(np.isfinite(scores)):
            raise ValueError(f"variant pair {self.name!r}: scores must be finite")
        if int(self.n_positives) < int(labels.sum()):
            raise ValueError(f"variant pair {self.name!r}: n_positives={self.n_positives} is below the "
                             f"{int(labels.sum())} labelled positives among the candidates")
        if (self.query is None) != (self.query_positives is None):
            raise ValueError(f"variant pair {self.name!r}: give both query and query_positives or neither")
        if self.query is not None:
            query = np.asarray(self.query, dtype=np.int64).ravel()
            qpos = np.asarray(self.query_positives, dtype=np.int64).ravel()
            if query.shape != scores.shape or (query.size and (query.min() < 0 or query.max() >= qpos.size)):
                raise ValueError(f"variant pair {self.name!r}: query must hold {scores.shape[0]} indices "
                                 f"into the {qpos.size} queries, got shape {query.shape}")
            if int(qpos.sum()) != int(self.n_positives) or (qpos.size and qpos.min() < 0):
                raise ValueError(f"variant pair {self.name!r}: query_positives must be >= 0 and sum to "
                                 f"n_positives={self.n_positives}, got sum {int(qpos.sum())}")
            object.__setattr__(self, "query", query)
            object.__setattr__(self, "query_positives", qpos)
        object.__setattr__(self, "scores", scores)
        object.__setattr__(self, "labels", labels)
        object.__setattr__(self, "n_positives", int(self.n_positives))

    @property
    def n_queries(self) -> int:
        """Number of queries (needs the per-query data ``query_positives``)."""
        if self.query_positives is None:
            raise ValueError(f"variant pair {self.name!r} was built without per-query data")
        return int(self.query_positives.size)

    @classmethod
    def from_matrix(cls, setting: str, similarity: np.ndarray, positives: np.ndarray,
                    candidates: np.ndarray | None = None, name: str = "") -> VariantPairScores:
        """Build from dense matrices.

        Args:
            setting: setting name.
            similarity: float ``[n_query, n_map]``; entries outside ``candidates`` are ignored (may
                be NaN).
            positives: bool ``[n_query, n_map]``, same grid node.
            candidates: bool ``[n_query, n_map]``, the pairs that were scored (e.g. the top K of a
                retrieval stage); default: all pairs.
            name: variant-pair label.
        """
        sim = _as_matrix("similarity", similarity, np.float64)
        pos = _as_matrix("positives", positives, bool)
        if pos.shape != sim.shape:
            raise ValueError(f"positives must have the shape of similarity {sim.shape}, got {pos.shape}")
        cand = np.ones_like(pos) if candidates is None else _as_matrix("candidates", candidates, bool)
        if cand.shape != sim.shape:
            raise ValueError(f"candidates must have the shape of similarity {sim.shape}, "
                             f"got {cand.shape}")
        rows = np.broadcast_to(np.arange(sim.shape[0])[:, None], sim.shape)
        return cls(setting, sim[cand], pos[cand], int(pos.sum()), name, rows[cand], pos.sum(axis=1))


@dataclass(frozen=True)
class PRCurve:
    """A macro-averaged precision-recall curve.

    Attributes:
        thresholds: float64 ``[T]``, increasing similarity thresholds.
        precision: float64 ``[T]``, macro-averaged precision at each threshold.
        recall: float64 ``[T]``, macro-averaged recall at each threshold (non-increasing).
    """

    thresholds: np.ndarray
    precision: np.ndarray
    recall: np.ndarray

    def auc(self, anchor: bool = True) -> float:
        """PR AUC of this curve (see :func:`pr_auc`)."""
        return pr_auc(self.recall, self.precision, anchor=anchor)


def top_k(similarity: np.ndarray, k: int) -> np.ndarray:
    """Indices of the ``k`` most similar map images of every query.

    Args:
        similarity: float ``[n_query, n_map]``, larger = more similar.
        k: number of candidates, ``1 <= k``; clipped to ``n_map``.

    Returns:
        int64 ``[n_query, min(k, n_map)]``, most similar first, ties broken by the lower map index.
    """
    sim = _as_matrix("similarity", similarity, np.float64)
    if int(k) < 1:
        raise ValueError(f"k must be >= 1, got {k}")
    order = np.argsort(-sim, axis=1, kind="stable")
    return order[:, : min(int(k), sim.shape[1])]


def recall_at_ks(similarity: np.ndarray, positives: np.ndarray, ks: Sequence[int]) -> np.ndarray:
    """Recall@K of one variant pair for several K: ``|TP_K| / |P|``.

    Args:
        similarity: float ``[n_query, n_map]``, larger = more similar.
        positives: bool ``[n_query, n_map]``, True where query and map image share a grid node.
        ks: the values of K (each >= 1).

    Returns:
        float64 ``[len(ks)]`` in [0, 1]; NaN where the pair has no positives at all.
    """
    return recall_from_hits(*query_hits(similarity, positives, ks))


def recall_from_hits(hits: np.ndarray, n_pos: np.ndarray) -> np.ndarray:
    """Recall@K of one variant pair from its per-query counts (:func:`query_hits`: int ``[n_query, K]``
    hits and int ``[n_query]`` positives): float64 ``[K]``, NaN where it has no positives at all."""
    if hits.shape[1] == 0:
        return np.zeros(0)
    if int(n_pos.sum()) == 0:
        return np.full(hits.shape[1], np.nan)
    return hits.sum(axis=0) / int(n_pos.sum())


def query_hits(similarity: np.ndarray, positives: np.ndarray, ks: Sequence[int]
               ) -> tuple[np.ndarray, np.ndarray]:
    """Per query: its positives among its top K (for every K) and its number of positives.

    Recall@K of the variant pair is ``hits[:, k].sum() / n_pos.sum()`` (:func:`recall_at_ks`); a
    bootstrap over queries weights the rows (:mod:`vpr.metrics.bootstrap`).

    Args:
        similarity: float ``[n_query, n_map]``, larger = more similar.
        positives: bool ``[n_query, n_map]``, True where query and map image share a grid node.
        ks: the values of K (each >= 1).

    Returns:
        ``(hits, n_pos)``: int64 ``[n_query, len(ks)]`` and int64 ``[n_query]``.
    """
    sim = _as_matrix("similarity", similarity, np.float64)
    pos = _as_matrix("positives", positives, bool)
    if pos.shape != sim.shape:
        raise ValueError(f"positives must have the shape of similarity {sim.shape}, got {pos.shape}")
    ks = [int(k) for k in ks]
    n_pos = pos.sum(axis=1).astype(np.int64)
    if not ks or sim.shape[1] == 0:
        return np.zeros((sim.shape[0], len(ks)), dtype=np.int64), n_pos
    order = top_k(sim, max(ks))
    cum = np.cumsum(np.take_along_axis(pos, order, axis=1), axis=1)  # [n_query, K_max]
    return cum[:, [min(k, cum.shape[1]) - 1 for k in ks]].astype(np.int64), n_pos


def recall_at_k(similarity: np.ndarray, positives: np.ndarray, k: int) -> float:
    """Recall@K of one variant pair (see :func:`recall_at_ks`)."""
    return float(recall_at_ks(similarity, positives, [k])[0])


def macro_average(values: np.ndarray | Sequence[float], settings: Sequence[str]) -> np.ndarray:
    """Mean over the variant pairs of each setting, then the mean over settings.

    Args:
        values: float ``[n_pairs]`` or ``[n_pairs, T]``, one row per variant pair.
        settings: ``[n_pairs]`` setting name of each variant pair.

    Returns:
        float64 scalar array ``[]`` or ``[T]``: ``1/M sum_i (1/N_i sum_j v_ij)``.
    """
    vals = np.asarray(values, dtype=np.float64)
    if vals.ndim == 0 or vals.shape[0] != len(settings):
        raise ValueError(f"values must have one row per variant pair ({len(settings)}), got shape "
                         f"{vals.shape}")
    if len(settings) == 0:
        raise ValueError("macro_average needs at least one variant pair")
    groups: dict[str, list[int]] = defaultdict(list)
    for i, s in enumerate(settings):
        groups[s].append(i)
    per_setting = np.stack([vals[idx].mean(axis=0) for idx in groups.values()])
    return per_setting.mean(axis=0)


def subset_thresholds(pairs: Sequence[VariantPairScores], n: int = N_THRESHOLDS) -> np.ndarray:
    """``n`` equally spaced thresholds between the min and max similarity of an appearance subset.

    Returns:
        float64 ``[n]``, ``linspace(min, max, n)`` over the scores of all ``pairs``.
    """
    if int(n) < 2:
        raise ValueError(f"the number of thresholds must be >= 2, got {n}")
    nonempty = [p.scores for p in pairs if p.scores.size]
    if not nonempty:
        raise ValueError("the appearance subset has no scored candidates")
    allscores = np.concatenate(nonempty)
    return np.linspace(allscores.min(), allscores.max(), int(n))


def precision_recall(pair: VariantPairScores, thresholds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Precision and recall of one variant pair at each threshold (``similarity >= t`` = same place).

    Args:
        pair: the candidates of one variant pair.
        thresholds: float ``[T]``.

    Returns:
        ``(precision, recall)``, float64 ``[T]`` each; ``precision := 1`` where ``recall == 0``;
        recall is 0 at every threshold when the pair has no positives.
    """
    thr = np.asarray(thresholds, dtype=np.float64).ravel()
    prec, rec = weighted_precision_recall(pair, np.ones((1, pair.scores.size)), thr[None],
                                          np.array([pair.n_positives]))
    return prec[0], rec[0]


def weighted_precision_recall(pair: VariantPairScores, weights: np.ndarray, thresholds: np.ndarray,
                              n_positives: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`precision_recall` for ``B`` weightings of the candidates at once (bootstrap resamples).

    Args:
        pair: the candidates of one variant pair.
        weights: float ``[B, n]`` >= 0, how many times every candidate counts in each weighting.
        thresholds: float ``[B, T]``, the thresholds of each weighting.
        n_positives: ``[B]``, ``|P|`` of each weighting (positives counted with their multiplicity).

    Returns:
        ``(precision, recall)``, float64 ``[B, T]`` each, with the conventions of
        :func:`precision_recall` (a candidate of weight 0 is absent).
    """
    w = np.asarray(weights, dtype=np.float64)
    thr = np.asarray(thresholds, dtype=np.float64)
    npos = np.asarray(n_positives, dtype=np.float64).ravel()
    if w.ndim != 2 or w.shape[1] != pair.scores.size or thr.ndim != 2 or thr.shape[0] != w.shape[0] \
            or npos.shape != (w.shape[0],):
        raise ValueError(f"weights [B, {pair.scores.size}], thresholds [B, T] and n_positives [B] "
                         f"expected, got {w.shape}, {thr.shape} and {npos.shape}")
    order = np.argsort(pair.scores, kind="stable")
    s, lab, w = pair.scores[order], pair.labels[order], w[:, order]
    zero = np.zeros((w.shape[0], 1))
    cum_all = np.concatenate([zero, np.cumsum(w, axis=1)], axis=1)  # [B, n + 1]
    cum_pos = np.concatenate([zero, np.cumsum(w * lab, axis=1)], axis=1)
    # (weighted) number of candidates and of positives with score >= t
    first = np.searchsorted(s, thr.ravel(), side="left").reshape(thr.shape)
    n_pred = cum_all[:, -1:] - np.take_along_axis(cum_all, first, axis=1)
    tp = cum_pos[:, -1:] - np.take_along_axis(cum_pos, first, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        recall = np.where(npos[:, None] > 0, tp / np.maximum(npos[:, None], 1e-300), 0.0)
        precision = np.where(n_pred > 0, tp / np.maximum(n_pred, 1e-300), 1.0)
    precision = np.where(recall == 0, 1.0, precision)
    return precision.astype(np.float64), recall.astype(np.float64)


def pr_curve(pairs: Sequence[VariantPairScores], thresholds: int | np.ndarray = N_THRESHOLDS) -> PRCurve:
    """Macro-averaged PR curve of an appearance subset.

    Args:
        pairs: every variant pair of the subset (all settings).
        thresholds: the number of equally spaced thresholds (paper: 100) or explicit thresholds.

    Returns:
        :class:`PRCurve` with precision and recall macro-averaged over variant pairs within a setting,
        then over settings.
    """
    if not pairs:
        raise ValueError("pr_curve needs at least one variant pair")
    if isinstance(thresholds, (int, np.integer)):
        thr = subset_thresholds(pairs, int(thresholds))
    else:
        thr = np.sort(np.asarray(thresholds, dtype=np.float64).ravel())
    prec, rec = zip(*(precision_recall(p, thr) for p in pairs), strict=True)
    settings = [p.setting for p in pairs]
    return PRCurve(thr, macro_average(np.stack(prec), settings), macro_average(np.stack(rec), settings))


def pr_auc(recall: np.ndarray, precision: np.ndarray, anchor: bool = True) -> float:
    """Trapezoidal area under a precision-recall curve.

    Args:
        recall: float ``[T]`` in [0, 1].
        precision: float ``[T]`` in [0, 1].
        anchor: add the point ``(recall, precision) = (0, 1)`` (see the module docstring).

    Returns:
        The area in [0, 1]. Points are ordered by increasing recall and, at equal recall, by
        decreasing precision: the order of decreasing thresholds (at constant recall a lower threshold
        only adds false positives), so the result does not depend on how the points are passed.
    """
    rec = np.asarray(recall, dtype=np.float64).ravel()
    prec = np.asarray(precision, dtype=np.float64).ravel()
    if rec.shape != prec.shape or rec.size == 0:
        raise ValueError(f"recall and precision must be non-empty and of equal length, got "
                         f"{rec.shape} and {prec.shape}")
    if anchor:
        rec = np.concatenate([[0.0], rec])
        prec = np.concatenate([[1.0], prec])
    order = np.lexsort((-prec, rec))
    r, p = rec[order], prec[order]
    return float(np.sum(np.diff(r) * 0.5 * (p[1:] + p[:-1])))
