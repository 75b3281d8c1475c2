"""The per-epoch validation estimates of paper 000: PR AUC of reranked candidates (hybrid models)
and recall@K of every variant pair (retrieval, :func:`validation_recalls`).

Paper 000: "we draw 100 positions from any applicable variant [of the validation partition, upright
images, 20 cm spacing]. We then use the trained model to rerank the top K = 10 images for each drawn
position as retrieved by CosPlace [and] calculate the AUC PR as an estimate of the true AUC PR".

Here (:func:`draw_validation`, fixed seed, the same draw every epoch and for the baseline):

- applicable images: the ``validation`` split, upright (no tilt), on nodes of a 20 cm grid (settings
  with a finer spacing ``s`` are subsampled by ``round(0.2 / s)``, :func:`vpr.data.dataset.subsample_mask`);
- a drawn position is a query image; its map is another applicable variant of the same setting
  (drawn uniformly), i.e. a variant pair (map variant, query variant);
- candidates: the ``top_k`` map images by a retrieval stage's similarity (a trained retrieval run,
  :mod:`vpr.learning.retrieval`) or, without one, every map image of the variant;
- the reranked similarities ``-d`` of all draws, grouped by variant pair, give the PR AUC of
  :mod:`vpr.metrics.retrieval` (positives: same node; every query has one positive in its map).

Distances run on the native backend on the CNN outputs (:meth:`HybridModel.native_method`); the
baseline is the same method with edge filtering on the raw images (full resolution, defaults).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from vpr.data.dataset import subsample_mask
from vpr.learning.images import SplitImages
from vpr.metrics.retrieval import VariantPairScores, macro_average, pr_curve, recall_at_ks

if TYPE_CHECKING:
    from vpr.learning.retrieval.model import RetrievalModel

__all__ = [
    "ValidationDraw",
    "draw_validation",
    "pr_auc_of",
    "baseline_method",
    "validation_recalls",
    "validation_recall",
]

DistanceFn = Callable[[np.ndarray, np.ndarray], np.ndarray]  # (query index, map indices) -> d [N]


@dataclass(frozen=True)
class ValidationDraw:
    """The drawn positions: per draw the query image and its candidate map images.

    Attributes:
        query: int64 ``[D]`` indices into the split's images.
        candidates: list of int64 arrays (map image indices, up to ``top_k``).
        positive: list of bool arrays (same node as the query), aligned with ``candidates``.
        n_positives: int64 ``[D]``: positives of the query in its whole map variant.
        pair: str ``[D]``: ``"setting|map variant|query variant"``.
        setting: str ``[D]``.
    """

    query: np.ndarray
    candidates: list[np.ndarray]
    positive: list[np.ndarray]
    n_positives: np.ndarray
    pair: np.ndarray
    setting: np.ndarray

    def images(self) -> np.ndarray:
        """int64 ``[U]``: every image the draw touches (queries and candidates)."""
        return np.unique(np.concatenate([self.query, *self.candidates]))


def applicable(images: SplitImages, spacing: float = 0.2) -> np.ndarray:
    """bool ``[n]``: upright images on the nodes of a ``spacing`` grid
    (:func:`vpr.data.dataset.subsample_mask`
    with factor ``round(spacing / grid spacing)``)."""
    keep = images.upright.copy()
    for s, sp in images.spacing.items():
        f = max(1, int(round(spacing / sp)))
        sel = images.setting == s
        keep[sel] &= subsample_mask(images.layout[s], images.ix[sel], images.iy[sel], f)
    return keep


def draw_validation(
    images: SplitImages,
    positions: int = 100,
    top_k: int = 10,
    seed: int = 0,
    retrieval: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
) -> ValidationDraw:
    """Draw ``positions`` queries and their candidates (see the module docstring).

    Args:
        retrieval: ``(query indices [Q], map indices [M]) -> similarity [Q x M]`` or None (all maps).

    Raises:
        ValueError: no validation setting has two applicable variants.
    """
    ok = applicable(images)
    settings = [s for s in images.spacing if len(set(images.variant[ok & (images.setting == s)])) >= 2]
    if not settings:
        raise ValueError("validation: no validation setting has two upright variants on a 20 cm grid")
    pool = np.flatnonzero(ok & np.isin(images.setting, settings))
    rng = np.random.default_rng(seed)
    queries = rng.choice(pool, size=min(int(positions), pool.size), replace=False)
    cands, pos, npos, pairs, sets = [], [], [], [], []
    for q in queries:
        s = images.setting[q]
        others = sorted(set(images.variant[ok & (images.setting == s)]) - {images.variant[q]})
        mv = others[int(rng.integers(len(others)))]
        maps = np.flatnonzero(ok & (images.setting == s) & (images.variant == mv))
        same = (images.ix[maps] == images.ix[q]) & (images.iy[maps] == images.iy[q])
        if retrieval is not None and maps.size > top_k:
            sim = np.asarray(retrieval(np.array([q]), maps))[0]
            keep = np.argsort(-sim, kind="stable")[:top_k]
            maps_k, same_k = maps[keep], same[keep]
        else:
            maps_k, same_k = maps, same
        cands.append(maps_k)
        pos.append(same_k)
        npos.append(int(same.sum()))
        pairs.append(f"{s}|{mv}|{images.variant[q]}")
        sets.append(s)
    return ValidationDraw(
        queries.astype(np.int64), cands, pos, np.array(npos), np.array(pairs), np.array(sets)
    )


def pr_auc_of(draw: ValidationDraw, distances: DistanceFn) -> float:
    """PR AUC of the reranked candidates, ``similarity = -distance``, grouped by variant pair."""
    groups: dict[str, list[int]] = {}
    for i, key in enumerate(draw.pair):
        groups.setdefault(str(key), []).append(i)
    pairs = []
    for key, idx in groups.items():
        scores = np.concatenate(
            [-np.asarray(distances(draw.query[i], draw.candidates[i]), np.float64) for i in idx]
        )
        labels = np.concatenate([draw.positive[i] for i in idx])
        pairs.append(
            VariantPairScores(
                str(draw.setting[idx[0]]), scores, labels, int(sum(draw.n_positives[i] for i in idx)), key
            )
        )
    return float(pr_curve(pairs).auc())


def feature_distances(method, feats: dict[int, np.ndarray]) -> DistanceFn:
    """Distance function of precomputed per-image arrays (``[h, w, c]``) through ``method.distances``."""

    def fn(q: int, maps: np.ndarray) -> np.ndarray:
        return method.distances(feats[int(q)], np.stack([feats[int(m)] for m in maps]))

    return fn


def baseline_method(method: str, fmt_name: str):
    """The edge-filtering baseline (native backend, the method's defaults) for raw panoramas."""
    if method == "compass":
        from vpr.holistic.compass import CompassParams, VisualCompass

        return VisualCompass(CompassParams(format=fmt_name))
    from vpr.holistic.minwarping import MinWarping, MinWarpingParams

    return MinWarping(MinWarpingParams(format=fmt_name))


def baseline_pr_auc(images: SplitImages, draw: ValidationDraw, method: str) -> float:
    """PR AUC of the edge-filtering baseline on ``draw``."""
    impl = baseline_method(method, images.table.fmt.name)
    raw = {int(i): images.raw(np.array([i]))[0] for i in draw.images()}
    return pr_auc_of(draw, feature_distances(impl, raw))


def validation_recalls(
    model: RetrievalModel, images: SplitImages, ks: list[int], spacing: float = 0.2
) -> np.ndarray:
    """Macro-averaged recall@K ``[len(ks)]`` over every ordered variant pair of the applicable
    validation images (upright, on a ``spacing`` grid)."""
    ok = applicable(images, spacing)
    idx = np.flatnonzero(ok)
    desc = dict(zip(idx.tolist(), model.describe(images.images(idx)), strict=True))
    values, settings = [], []
    for s in images.spacing:
        variants = list(dict.fromkeys(images.variant[ok & (images.setting == s)]))
        for mv in variants:
            maps = np.flatnonzero(ok & (images.setting == s) & (images.variant == mv))
            for qv in (v for v in variants if v != mv):
                qs = np.flatnonzero(ok & (images.setting == s) & (images.variant == qv))
                sim = np.stack([desc[i] for i in qs]) @ np.stack([desc[i] for i in maps]).T
                pos = (images.ix[qs][:, None] == images.ix[maps][None]) & (
                    images.iy[qs][:, None] == images.iy[maps][None]
                )
                r = recall_at_ks(sim, pos, ks)
                if np.all(np.isfinite(r)):
                    values.append(r)
                    settings.append(s)
    if not values:
        raise ValueError("validation: no validation setting has two upright variants with shared nodes")
    return macro_average(np.stack(values), settings)


def validation_recall(model: RetrievalModel, images: SplitImages, k: int = 10, spacing: float = 0.2) -> float:
    """Recall@k of :func:`validation_recalls`."""
    return float(validation_recalls(model, images, [k], spacing)[0])
