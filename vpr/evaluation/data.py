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
from vpr.data.formats import PanoramaFormat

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
    #: set on a table from :meth:`aligned`: the raw format it loads and that format's ``(h, w)``
    input_format: str | None = None
    input_hw: tuple[int, int] | None = None
    _aligned: dict[str, ImageTable] = field(default_factory=dict, repr=False)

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

    def split_settings(self, split: str | None) -> list[str]:
        """:attr:`settings` of metadata split ``split`` (``training``, ``validation``, ``test``;
        None: all), in metadata order; empty when none has images of this format."""
        if split is None:
            return self.settings
        chosen = set(self.dataset.split(split))
        return [s for s in self.settings if s in chosen]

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
            hw = self.input_hw or (self.fmt.height, self.fmt.width)
            if img.shape[:2] != hw:
                raise ValueError(f"{self.dataset.path(int(self.rows[i]))}: image shape {img.shape} does "
                                 f"not match format {self.input_format or self.fmt.name} {hw}")
            self._cache[i] = img
        return img

    def aligned(self, fmt: str | None) -> ImageTable:
        """The same views (same image numbers and columns) in another stored format, e.g. ``fisheye``.

        ``None`` or this table's own format returns ``self``. A method whose
        :attr:`~vpr.evaluation.methods.EvalMethod.input_format` is set sees its images through it.

        Raises:
            ValueError: the dataset lacks ``fmt``, or some view of this table has no image in it.
        """
        if fmt is None or fmt == (self.input_format or self.fmt.name):
            return self
        if fmt in self._aligned:
            return self._aligned[fmt]
        ds = self.dataset
        info = ds.metadata.get("formats", {}).get(fmt)
        if fmt not in ds.formats or not isinstance(info, dict):
            raise ValueError(f"{self.root}: format {fmt!r} is not in the dataset (formats: "
                             f"{', '.join(ds.formats)}); add it to the dataset spec's 'formats'")
        key_cols = ("setting", "variant", "ix", "iy", "heading")
        rows = np.flatnonzero(ds.index["format"] == fmt)
        keys = list(zip(*(ds.index[c][rows].tolist() for c in key_cols), strict=True))
        lookup = dict(zip(keys, rows.tolist(), strict=True))
        try:
            mapped = np.array([lookup[k] for k in zip(*(self.columns[c].tolist() for c in key_cols),
                                                      strict=True)],
                              dtype=np.int64)
        except KeyError as err:
            raise ValueError(f"{self.root}: view {err.args[0]} has no {fmt!r} image") from None
        table = ImageTable(ds, self.fmt, mapped, self.columns, input_format=fmt,
                           input_hw=(int(info["height"]), int(info["width"])))
        self._aligned[fmt] = table
        return table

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
    return ImageTable(ds, ds.panorama_format(name), rows, cols)
