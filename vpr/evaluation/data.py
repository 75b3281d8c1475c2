"""The images of one panorama format of a grid dataset, as the evaluation runners see them.

A thin view over :class:`vpr.data.dataset.GridDataset` (the reader owns the on-disk format, the
appearance subsets, variant pairs and subsampling of paper 000): the index columns of one format as
arrays, a cached image loader that returns what the methods accept (uint8, or float32 in [0, 1]
for 16-bit HDR PNGs), and small lookups by setting and variant.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vpr.data.dataset import GridDataset, VariantInfo, open_dataset
from vpr.data.formats import PanoramaFormat, get_format

__all__ = ["ImageTable", "open_images"]


@dataclass
class ImageTable:
    """All images of one format of a dataset.

    Attributes:
        dataset: the opened dataset.
        fmt: the panorama format.
        rows: int64 ``[n]`` rows of the dataset index that hold this format (index order).
        columns: index columns restricted to ``rows``: ``setting``, ``variant``, ``path`` (str),
            ``ix``, ``iy``, ``heading`` (int64), ``x``, ``y`` (metres), ``yaw``, ``tilt_x``,
            ``tilt_y`` (radians, float64); positions in these arrays are the *image numbers* used
            everywhere in the evaluation.
    """

    dataset: GridDataset
    fmt: PanoramaFormat
    rows: np.ndarray
    columns: dict[str, np.ndarray]
    _cache: dict[int, np.ndarray] = field(default_factory=dict, repr=False)

    def __len__(self) -> int:
        return int(self.rows.size)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    @property
    def root(self) -> Path:
        """The dataset folder."""
        return Path(self.dataset.root or ".")

    @property
    def settings(self) -> list[str]:
        """Settings that have images of this format, in metadata order."""
        present = set(self.columns["setting"].tolist())
        return [s for s in self.dataset.settings if s in present]

    def variants(self, setting: str) -> list[str]:
        """Variant names of ``setting`` with images of this format, in metadata order."""
        present = set(self.columns["variant"][self.columns["setting"] == setting].tolist())
        return [v.name for v in self.dataset.variants(setting) if v.name in present]

    def info(self, setting: str, variant: str) -> VariantInfo:
        """Illumination, arrangement and tilt of a variant (from the metadata)."""
        for v in self.dataset.variants(setting):
            if v.name == variant:
                return v
        raise ValueError(f"unknown variant {variant!r} of setting {setting!r}")

    def indices(self, setting: str, variant: str | None = None) -> np.ndarray:
        """int64 ``[m]`` image numbers of ``setting`` (and ``variant``)."""
        sel = self.columns["setting"] == setting
        if variant is not None:
            sel &= self.columns["variant"] == variant
        return np.flatnonzero(sel)

    def load(self, i: int) -> np.ndarray:
        """Image ``i``: uint8 ``[h, w]`` / ``[h, w, 3]`` RGB, or float32 in [0, 1] for 16-bit PNGs."""
        i = int(i)
        img = self._cache.get(i)
        if img is None:
            raw = self.dataset.image(int(self.rows[i]))
            img = raw.astype(np.float32) / np.float32(65535.0) if raw.dtype == np.uint16 else raw
            if img.shape[:2] != (self.fmt.height, self.fmt.width):
                raise ValueError(f"{self.dataset.path(int(self.rows[i]))}: image shape {img.shape} does "
                                 f"not match format {self.fmt.name} {self.fmt.shape}")
            self._cache[i] = img
        return img

    def stack(self, idx: np.ndarray) -> np.ndarray:
        """Images ``idx`` stacked: ``[m, h, w(, c)]``."""
        return np.stack([self.load(i) for i in np.asarray(idx).ravel()])


def open_images(root: str | Path, fmt: str = "auto") -> ImageTable:
    """Open the images of format ``fmt`` (``"auto"``: the dataset's first panorama format).

    Raises:
        FileNotFoundError: no dataset at ``root``.
        ValueError: unreadable dataset, or the format is not in it (the message lists those that are).
    """
    root = Path(root)
    if not (root / "metadata.json").is_file():
        raise FileNotFoundError(f"{root}: not a dataset folder (no metadata.json); generate one with "
                                f"'panonav dataset generate PRESET --out DIR'")
    ds = open_dataset(root)
    present = [f for f in ds.formats if f != "fisheye"]
    name = present[0] if fmt == "auto" and present else fmt
    if name not in present:
        raise ValueError(f"{root}: format {fmt!r} is not in the dataset; panorama formats: "
                         f"{', '.join(present) or 'none'}")
    rows = np.flatnonzero(ds.index["format"] == name)
    if rows.size == 0:
        raise ValueError(f"{root}: the index has no images of format {name!r}")
    cols = {c: ds.index[c][rows] for c in ("setting", "variant", "path", "ix", "iy", "heading", "x", "y",
                                           "yaw", "tilt_x", "tilt_y")}
    return ImageTable(ds, get_format(name), rows, cols)
