"""torch ``Dataset`` adapters over :class:`vpr.data.dataset.GridDataset`.

- :class:`TripletDataset`: one item per query image: the query, a positive (same grid node, a
  variant with other illumination) and ``n_negatives`` negatives (nodes at least 2 nodes away:
  farther than 1.5 grid spacings, i.e. beyond the 8-neighbourhood of a square grid and the
  6-neighbourhood of a triangle grid), as used to train the hybrid models (DESIGN.md "Learning").
- :class:`NodeClassificationDataset`: one item per image, labelled with its grid node's class
  index within its setting (CosPlace-style, one classifier head per setting).

Images become float32 tensors ``[C, H, W]`` in [0, 1] (uint8 / 255, uint16 / 65535). Sampling is
deterministic: item ``i`` of epoch ``e`` draws from an RNG seeded by ``(seed, e, i)``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import torch
from torch.utils.data import Dataset

from vpr.data.dataset import GridDataset

__all__ = ["to_tensor", "TripletDataset", "NodeClassificationDataset"]

NEGATIVE_MIN_SPACINGS = 1.5


def to_tensor(image: np.ndarray) -> torch.Tensor:
    """uint8/uint16 ``[h, w]`` or ``[h, w, c]`` -> float32 ``[c, h, w]`` in [0, 1]."""
    if image.dtype not in (np.uint8, np.uint16):
        raise ValueError(f"expected a uint8 or uint16 image, got {image.dtype}")
    scale = 1.0 / (255.0 if image.dtype == np.uint8 else 65535.0)
    arr = image.astype(np.float32) * np.float32(scale)
    arr = arr[None] if arr.ndim == 2 else arr.transpose(2, 0, 1)
    return torch.from_numpy(np.ascontiguousarray(arr))


def _default_variants(ds: GridDataset, setting: str) -> list[str]:
    return [v.name for v in ds.variants(setting) if v.upright and not v.rearranged]


class TripletDataset(Dataset):
    """Triplets (query, positive, negatives) from the illumination variants of some settings.

    Args:
        dataset: the grid dataset.
        settings: settings to draw from (default: all).
        fmt: image format (default: the dataset's first).
        variants: variant names allowed per setting (default: upright, not rearranged).
        subsample: grid subsampling factor (paper 000 rule).
        n_negatives: negatives per query.
        seed: sampling seed; call :meth:`set_epoch` to draw new triplets each epoch.
        transform: applied to every image tensor.

    Item: ``{"query": [C, H, W], "positive": [C, H, W], "negatives": [n, C, H, W]`` (float32),
    ``"query_row", "positive_row"`` (int), ``"negative_rows"`` (int64 ``[n]``)``}``.
    """

    def __init__(self, dataset: GridDataset, settings: Sequence[str] | None = None,
                 fmt: str | None = None, variants: dict[str, list[str]] | None = None,
                 subsample: int = 1, n_negatives: int = 2, seed: int = 0,
                 transform: Callable[[torch.Tensor], torch.Tensor] | None = None) -> None:
        if n_negatives < 1:
            raise ValueError(f"n_negatives must be >= 1, got {n_negatives}")
        self.ds, self.fmt = dataset, fmt or dataset.formats[0]
        self.n_negatives, self.seed, self.epoch, self.transform = n_negatives, seed, 0, transform
        self._queries: list[tuple[int, int, int]] = []  # (row, group, node)
        self._positives: dict[int, np.ndarray] = {}
        self._groups: list[tuple[list[np.ndarray], list[np.ndarray]]] = []  # (rows by node, far)
        idx = dataset.index
        for s in settings or dataset.settings:
            names = (variants or {}).get(s) or _default_variants(dataset, s)
            illum = {v.name: v.illumination for v in dataset.variants(s)}
            rows = np.concatenate([dataset.select(s, v, self.fmt, subsample) for v in names])
            nodes, node_of = np.unique(dataset.nodes(rows), axis=0, return_inverse=True)
            node_of = node_of.reshape(-1)
            first = np.array([rows[np.flatnonzero(node_of == k)[0]] for k in range(len(nodes))])
            xy = np.stack([idx["x"][first], idx["y"][first]], axis=1)
            limit = NEGATIVE_MIN_SPACINGS * float(dataset.grid(s)["spacing"]) * (1 - 1e-9)
            far = [np.flatnonzero(np.linalg.norm(xy - xy[k], axis=1) > limit) for k in range(len(nodes))]
            by_node = [rows[node_of == k] for k in range(len(nodes))]
            ill = np.array([illum[v] for v in idx["variant"][rows]], dtype=object)
            g = len(self._groups)
            self._groups.append((by_node, far))
            for k, r in enumerate(rows):
                same = node_of == node_of[k]
                pos = rows[same & (ill != ill[k])]
                if pos.size and far[node_of[k]].size:
                    self._queries.append((int(r), g, int(node_of[k])))
                    self._positives[int(r)] = pos
        if not self._queries:
            raise ValueError("no triplets: every query needs a same-node image with other "
                             "illumination and nodes at least 2 nodes away")

    def set_epoch(self, epoch: int) -> None:
        """Draw a fresh set of positives/negatives (deterministic per epoch)."""
        self.epoch = int(epoch)

    def __len__(self) -> int:
        return len(self._queries)

    def _load(self, row: int) -> torch.Tensor:
        t = to_tensor(self.ds.image(row))
        return self.transform(t) if self.transform else t

    def rows(self, i: int) -> tuple[int, int, np.ndarray]:
        """``(query_row, positive_row, negative_rows)`` of item ``i`` in the current epoch."""
        q, g, node = self._queries[i]
        rng = np.random.default_rng([self.seed, self.epoch, i])
        pos = int(rng.choice(self._positives[q]))
        by_node, far = self._groups[g]
        picked = rng.choice(far[node], size=self.n_negatives, replace=far[node].size < self.n_negatives)
        neg = np.array([rng.choice(by_node[k]) for k in picked], dtype=np.int64)
        return q, pos, neg

    def __getitem__(self, i: int) -> dict[str, torch.Tensor | int]:
        q, p, n = self.rows(i)
        return {"query": self._load(q), "positive": self._load(p),
                "negatives": torch.stack([self._load(int(r)) for r in n]),
                "query_row": q, "positive_row": p, "negative_rows": torch.from_numpy(n)}


class NodeClassificationDataset(Dataset):
    """Images labelled by grid node: class = index of ``(ix, iy)`` within its setting.

    Args:
        dataset, settings, fmt, variants, subsample, transform: as for :class:`TripletDataset`
            (``variants`` default here: every variant).

    Item: ``(image [C, H, W] float32, label int, setting_index int)``. ``num_classes[s]`` is the
    number of nodes of setting ``s``; ``class_nodes[s]`` the ``(ix, iy)`` of each class.
    """

    def __init__(self, dataset: GridDataset, settings: Sequence[str] | None = None,
                 fmt: str | None = None, variants: dict[str, list[str]] | None = None,
                 subsample: int = 1,
                 transform: Callable[[torch.Tensor], torch.Tensor] | None = None) -> None:
        self.ds, self.fmt, self.transform = dataset, fmt or dataset.formats[0], transform
        self.settings = list(settings or dataset.settings)
        self.num_classes: dict[str, int] = {}
        self.class_nodes: dict[str, np.ndarray] = {}
        items: list[tuple[int, int, int]] = []
        for si, s in enumerate(self.settings):
            names = (variants or {}).get(s) or [v.name for v in dataset.variants(s)]
            rows = np.concatenate([dataset.select(s, v, self.fmt, subsample) for v in names])
            nodes = dataset.nodes(rows)
            uniq, labels = np.unique(nodes, axis=0, return_inverse=True)
            self.num_classes[s], self.class_nodes[s] = int(uniq.shape[0]), uniq
            items.extend((int(r), int(lab), si) for r, lab in zip(rows, labels.reshape(-1), strict=True))
        if not items:
            raise ValueError("no images selected")
        self._items = items

    def __len__(self) -> int:
        return len(self._items)

    def labels(self) -> np.ndarray:
        """int64 ``[n]`` class label of every item."""
        return np.array([lab for _, lab, _ in self._items], dtype=np.int64)

    def __getitem__(self, i: int) -> tuple[torch.Tensor, int, int]:
        row, label, si = self._items[i]
        t = to_tensor(self.ds.image(row))
        return (self.transform(t) if self.transform else t), label, si
