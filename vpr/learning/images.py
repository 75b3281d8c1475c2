"""The images of a dataset split held in memory for training (hybrid and retrieval trainers).

:func:`load_split` reads the settings of one metadata split (``training``, ``validation``) through
:func:`vpr.evaluation.data.open_images` (the on-disk dataset format) with what sampling and
validation need per image (setting, variant, illumination, grid node, upright, arrangement);
:class:`SplitImages` caches them as 8/16-bit integer tensors and hands out float32 batches.
:func:`images_to_tensor` converts raw panoramas of any stored dtype the same way.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from torch import Tensor

from vpr.evaluation.data import ImageTable, open_images

__all__ = ["SplitImages", "load_split", "images_to_tensor"]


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


def images_to_tensor(images: np.ndarray) -> Tensor:
    """Raw panoramas ``[N, h, w(, c)]`` (uint8, uint16 or float in [0, 1]) -> float32 ``[N x c x h x w]``."""
    arr = np.asarray(images)
    if arr.ndim == 3:
        arr = arr[..., None]
    if arr.dtype == np.uint8:
        arr = arr.astype(np.float32) / 255.0
    elif arr.dtype == np.uint16:
        arr = arr.astype(np.float32) / 65535.0
    return torch.from_numpy(np.ascontiguousarray(arr, dtype=np.float32)).permute(0, 3, 1, 2).contiguous()
