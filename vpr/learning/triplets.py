"""Training images of a grid dataset, triplet sampling and the triplet loss (paper 000).

Sampling (paper 000, "Illumination tolerance using hybrid models"): a batch holds ``m = 4`` triplets
``(Q_i, P_i, {N_i1 .. N_in})``, ``n = 2``. ``Q`` is any training image; the positive ``P`` was taken
at the same grid node under a *different illumination* (the variant's ``illumination`` label in the
dataset metadata) with the default arrangement, upright; each negative ``N`` comes from the same
setting, any variant, at a node "at least 2 nodes away": farther than ``negative_min_spacings = 1.5``
grid spacings (Euclidean), the definition of :mod:`vpr.data.torch_adapters` (beyond the 8-neighbourhood
of a square grid, the 6-neighbourhood of a triangle grid). Queries are upright images with the
default arrangement. Everything else is uniform at random from a seeded numpy ``Generator``.

Loss: ``L = sum_i sum_j max(0, d(Q_i, P_i) + delta - d(Q_i, N_ij))`` with ``delta = 0.2`` by default,
``d`` the hybrid model's ``d_min`` in ``[0, 1]`` (the paper's "distance image / 3w").

Images are read with :func:`vpr.evaluation.data.open_images` (the on-disk dataset format) and held
in memory as float32 tensors.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from torch import Tensor

from vpr.data.torch_adapters import NEGATIVE_MIN_SPACINGS
from vpr.evaluation.data import ImageTable, open_images

__all__ = ["SplitImages", "Batch", "TripletSampler", "triplet_loss", "batch_distances", "load_split"]


@dataclass
class SplitImages:
    """Images of the settings of one split, with what sampling needs per image.

    Attributes:
        table: the dataset's :class:`ImageTable`.
        rows: int64 ``[n]`` rows of ``table`` in this split.
        setting, variant, illumination: str ``[n]``.
        node: float64 ``[n x 2]`` grid position in units of the setting's spacing (``x / s, y / s``).
        ix, iy: int64 ``[n]`` grid indices.
        upright, default_arrangement: bool ``[n]``.
        spacing: metres per setting; layout: ``square`` / ``triangle`` per setting.
    """

    table: ImageTable
    rows: np.ndarray
    setting: np.ndarray
    variant: np.ndarray
    illumination: np.ndarray
    node: np.ndarray
    ix: np.ndarray
    iy: np.ndarray
    upright: np.ndarray
    default_arrangement: np.ndarray
    spacing: dict[str, float]
    layout: dict[str, str]
    _tensors: dict[int, Tensor] | None = None

    def __len__(self) -> int:
        return int(self.rows.size)

    def images(self, idx: np.ndarray) -> Tensor:
        """float32 ``[len(idx) x c x h x w]`` in [0, 1].

        Images are cached as 8/16-bit integers (float panoramas of 16-bit PNGs are ``k / 65535`` and
        round-trip exactly), a quarter / half of the float32 memory.
        """
        if self._tensors is None:
            self._tensors = {}
        out = []
        for i in np.asarray(idx, dtype=np.int64).ravel():
            t = self._tensors.get(int(i))
            if t is None:
                img = self.table.load(self.rows[i])
                if img.dtype != np.uint8:
                    img = np.rint(np.asarray(img, np.float64) * 65535.0).astype(np.uint16)
                t = self._tensors[int(i)] = torch.from_numpy(np.ascontiguousarray(img))
            out.append(t)
        stacked = torch.stack(out)
        scale = 255.0 if stacked.dtype == torch.uint8 else 65535.0
        x = stacked.to(torch.float32) / scale
        return (x[:, None] if x.ndim == 3 else x.permute(0, 3, 1, 2)).contiguous()

    def raw(self, idx: np.ndarray) -> np.ndarray:
        """Raw panoramas ``[len(idx), h, w(, c)]`` as the dataset stores them (float32 / uint8)."""
        return self.table.stack(self.rows[np.asarray(idx, dtype=np.int64)])


def load_split(root: str | Path | ImageTable, split: str, fmt: str = "auto") -> SplitImages:
    """The images of every setting whose metadata split is ``split`` (via :mod:`vpr.data.dataset`).

    Raises:
        ValueError: no setting of the dataset has that split (the message lists the splits present).
    """
    table = root if isinstance(root, ImageTable) else open_images(root, fmt)
    ds = table.dataset
    settings = [s for s in ds.split(split) if s in table.settings]
    if not settings:
        present = sorted({sp for sp in ("training", "validation", "test") if ds.split(sp)})
        raise ValueError(f"{table.root}: no setting has split {split!r}; splits present: {present}")
    rows = np.concatenate([table.indices(s) for s in settings])
    col = table.columns
    spacing = {s: float(ds.grid(s).get("spacing") or 1.0) for s in settings}
    infos = [table.info(s, v) for s, v in zip(col["setting"][rows], col["variant"][rows], strict=True)]
    sp = np.array([spacing[s] for s in col["setting"][rows]])
    node = np.stack([col["x"][rows] / sp, col["y"][rows] / sp], axis=1)
    return SplitImages(
        table=table, rows=rows, setting=col["setting"][rows], variant=col["variant"][rows],
        illumination=np.array([i.illumination for i in infos], dtype=object), node=node,
        ix=col["ix"][rows], iy=col["iy"][rows], upright=np.array([i.upright for i in infos], dtype=bool),
        default_arrangement=np.array([not i.rearranged for i in infos], dtype=bool), spacing=spacing,
        layout={s: str(ds.grid(s).get("layout", "square")) for s in settings},
    )  # fmt: skip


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
        for i in range(len(images)):
            same = (keys == keys[i]) & (images.illumination != images.illumination[i]) & plain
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
