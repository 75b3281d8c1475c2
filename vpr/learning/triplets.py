"""Training images of a grid dataset, triplet sampling and the triplet loss (paper 000).

Sampling (paper 000, "Illumination tolerance using hybrid models"): a batch holds ``m = 4`` triplets
``(Q_i, P_i, {N_i1 .. N_in})``, ``n = 2``. ``Q`` is any training image; the positive ``P`` was taken
at the same grid node under a *different illumination* (the variant's ``illumination`` label in the
dataset metadata) with the default arrangement, upright; each negative ``N`` comes from the same
setting, any variant, at a node "at least 2 nodes away": farther than ``negative_min_spacings = 1.5``
grid spacings (Euclidean), the definition of :mod:`vpr.data.torch_adapters` (beyond the 8-neighbourhood
of a square grid, the 6-neighbourhood of a triangle grid). Queries are upright images with the
default arrangement. With ``tilted_positives`` (not in the paper, which trains on upright images
only) a positive may also be a *tilted* image of the same node with the default arrangement, under
any illumination, so a training split with tilted variants teaches tilt tolerance as well.
Everything else is uniform at random from a seeded numpy ``Generator``.

Loss: ``L = sum_i sum_j max(0, d(Q_i, P_i) + delta - d(Q_i, N_ij))`` with ``delta = 0.2`` by default,
``d`` the hybrid model's ``d_min`` in ``[0, 1]`` (the paper's "distance image / 3w").

The images come from :mod:`vpr.learning.images` (:class:`~vpr.learning.images.SplitImages`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import Tensor

from vpr.data.torch_adapters import NEGATIVE_MIN_SPACINGS
from vpr.learning.images import SplitImages

__all__ = ["Batch", "TripletSampler", "triplet_loss", "batch_distances"]


@dataclass(frozen=True)
class Batch:
    """Indices into a :class:`SplitImages` for ``m`` triplets: ``query``, ``positive`` int64 ``[m]``,
    ``negatives`` int64 ``[m x n]``."""

    query: np.ndarray
    positive: np.ndarray
    negatives: np.ndarray

    def unique(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Distinct images and, per role, positions into them: ``(images, q, p, n [m x n])``."""
        allidx = np.concatenate([self.query, self.positive, self.negatives.ravel()])
        uniq, inv = np.unique(allidx, return_inverse=True)
        m = self.query.size
        return uniq, inv[:m], inv[m : 2 * m], inv[2 * m :].reshape(self.negatives.shape)


class TripletSampler:
    """Draws :class:`Batch` es of triplets as paper 000 (see the module docstring).

    Args:
        images: the training split.
        triplets: ``m`` per batch; negatives: ``n`` per triplet; negative_min_spacings: negatives lie
            farther than this many grid spacings from the query's node.
        tilted_positives: tilted images of the query's node (any illumination) are positives too.

    Raises:
        ValueError: no image has a positive (no setting has two illuminations at one node), or no
            negative at the required distance exists.
    """

    def __init__(
        self,
        images: SplitImages,
        triplets: int = 4,
        negatives: int = 2,
        negative_min_spacings: float = NEGATIVE_MIN_SPACINGS,
        tilted_positives: bool = False,
    ) -> None:
        if triplets < 1 or negatives < 1:
            raise ValueError(f"triplets and negatives must be >= 1, got {triplets} and {negatives}")
        self.images, self.m, self.n = images, int(triplets), int(negatives)
        self.positives: list[np.ndarray] = []
        self.negatives: list[np.ndarray] = []
        keys = np.array(
            [f"{s}|{a:.6f}|{b:.6f}" for s, (a, b) in zip(images.setting, images.node, strict=True)]
        )
        plain = images.upright & images.default_arrangement
        tilted = ~images.upright & images.default_arrangement if tilted_positives else np.zeros_like(plain)
        for i in range(len(images)):
            other = ((images.illumination != images.illumination[i]) & plain) | tilted
            same = (keys == keys[i]) & other
            self.positives.append(np.flatnonzero(same))
            in_setting = images.setting == images.setting[i]
            far = np.linalg.norm(images.node - images.node[i], axis=1) > negative_min_spacings
            self.negatives.append(np.flatnonzero(in_setting & far))
        ok = plain & np.array(
            [p.size > 0 and q.size > 0 for p, q in zip(self.positives, self.negatives, strict=True)]
        )
        if not ok.any():
            labels = {s: sorted(set(images.illumination[images.setting == s])) for s in images.spacing}
            if all(len(v) < 2 for v in labels.values()):
                raise ValueError(
                    "the training split has no illumination variants for positives (paper 000 needs the "
                    f"same node under another illumination); illuminations per setting: {labels}"
                )
            raise ValueError(
                f"no training image has both a positive and a negative farther than "
                f"{negative_min_spacings} grid spacings (grids too small?)"
            )
        self.queries = np.flatnonzero(ok)

    def sample(self, rng: np.random.Generator) -> Batch:
        """One batch of ``m`` triplets (advances ``rng``)."""
        q = rng.choice(self.queries, size=self.m)
        p = np.array([rng.choice(self.positives[i]) for i in q])
        n = np.array([rng.choice(self.negatives[i], size=self.n) for i in q])
        return Batch(q.astype(np.int64), p.astype(np.int64), n.astype(np.int64).reshape(self.m, self.n))


def triplet_loss(d_pos: Tensor, d_neg: Tensor, margin: float = 0.2) -> Tensor:
    """``sum_i sum_j max(0, d_pos[i] + margin - d_neg[i, j])``.

    Args:
        d_pos: ``[m]`` distances query-positive; d_neg: ``[m x n]`` query-negatives.
        margin: ``delta`` (paper 000: 0.2).

    Returns:
        scalar tensor.
    """
    if d_neg.ndim != 2 or d_pos.shape != d_neg.shape[:1]:
        raise ValueError(
            f"triplet_loss: expected d_pos [m] and d_neg [m x n], got {tuple(d_pos.shape)} "
            f"and {tuple(d_neg.shape)}"
        )
    return torch.clamp(d_pos[:, None] + margin - d_neg, min=0).sum()


def batch_distances(
    model, images: Tensor, batch: Batch, q: np.ndarray, p: np.ndarray, n: np.ndarray
) -> tuple[Tensor, Tensor]:
    """``d(Q, P)`` ``[m]`` and ``d(Q, N)`` ``[m x n]`` with the map images (P, N) as snapshots.

    Args:
        model: a :class:`vpr.learning.hybrid.models.HybridModel`.
        images: raw ``[U x c x h x w]`` of the batch's distinct images (``Batch.unique``).
    """
    feats = model.features(images)
    m, k = n.shape
    snaps = np.concatenate([p, n.ravel()])
    currs = np.concatenate([q, np.repeat(q, k)])
    d = model.feature_distance(feats[torch.from_numpy(snaps)], feats[torch.from_numpy(currs)])
    return d[:m], d[m:].view(m, k)
