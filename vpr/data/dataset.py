"""Read grid datasets (the on-disk contract written by ``panonav dataset generate``).

A dataset folder holds ``metadata.json``, ``index.parquet``/``index.csv`` (one row per image:
setting, variant, ix, iy, heading, x, y, yaw, tilt_x, tilt_y, shift, format, path, sha256) and
the PNG images. This module needs neither ``sim`` nor panonav's renderer: any producer (simulation,
hardware capture) that writes the format can be read.

Paper 000's evaluation design, as implemented here:

- **Positives**: images of the same grid node ``(ix, iy)`` (any heading).
- **Variant pairs** ``(map, query)``: ordered; the first variant is the map, the second the query;
  a pair with the same variant twice is excluded (no environmental change).
- **Appearance subsets** (per setting; a subset without pairs is left out):
  ``illumination`` -- both variants upright with the default arrangement, different illumination;
  ``tilt<a>-constant`` / ``tilt<a>-mixed`` -- one variant upright, the other tilted by ``a``
  degrees (5 or 10 in the paper), both with the default arrangement; the upright one has an
  illumination that was also recorded tilted; constant = same illumination, mixed = different;
  a variant whose images each have their own random tilt of at most ``r`` degrees
  (``random_tilt_deg`` in its metadata) gives ``tilt-random<r>-constant`` / ``-mixed`` the same way;
  ``rearranged-constant`` / ``rearranged-mixed`` -- both upright, different object arrangements
  (at least one rearranged), same or different illumination.
- **Subsampling** by ``f`` (2x/4x/8x = 10/20/40 cm from a 5 cm grid), applied to map and query
  alike: rows ``iy % f == 0``; in a square grid columns ``ix % f == 0``; in a triangle grid the
  kept nodes form the triangle grid of spacing ``f*d`` (subsampled row ``k = iy/f`` keeps
  ``ix = m*f + ((k % 2)*f - iy % 2)/2``); then every row is cut to the shortest row's length by
  dropping the nodes farthest from the origin in x, so all rows hold the same number of images.
"""

from __future__ import annotations

import csv
import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from vpr.data.formats import FORMATS, PanoramaFormat, format_from_info

__all__ = ["REQUIRED_COLUMNS", "VariantInfo", "VariantPair", "GridDataset", "open_dataset",
           "subsample_mask", "load_png"]

REQUIRED_COLUMNS: dict[str, str] = {
    "setting": "string", "variant": "string", "ix": "int64", "iy": "int64", "heading": "int64",
    "x": "float64", "y": "float64", "yaw": "float64", "tilt_x": "float64", "tilt_y": "float64",
    "shift": "int64", "format": "string", "path": "string", "sha256": "string"}


@dataclass(frozen=True)
class VariantInfo:
    """An appearance variant: illumination label, object arrangement, camera tilt (degrees)."""

    name: str
    illumination: str
    arrangement: str = "default"
    tilt_x_deg: float = 0.0
    tilt_y_deg: float = 0.0
    random_tilt_deg: float = 0.0

    @property
    def tilt_deg(self) -> float:
        """Magnitude of the variant's fixed tilt in degrees (0 = none)."""
        return float(np.hypot(self.tilt_x_deg, self.tilt_y_deg))

    @property
    def upright(self) -> bool:
        """Neither a fixed tilt nor a random tilt per image (the index holds each image's tilt)."""
        return self.tilt_deg == 0.0 and self.random_tilt_deg == 0.0

    @property
    def tilt_label(self) -> str:
        """``tilt<a>`` (fixed tilt of ``a`` deg), ``tilt-random<r>`` (random per image, at most
        ``r`` deg) or ``tilt<a>-random<r>``; ``""`` when upright."""
        if self.upright:
            return ""
        fixed = f"{round(self.tilt_deg, 6):g}" if self.tilt_deg else ""
        rnd = f"-random{round(self.random_tilt_deg, 6):g}" if self.random_tilt_deg else ""
        return f"tilt{fixed}{rnd}"

    @property
    def rearranged(self) -> bool:
        return self.arrangement != "default"


@dataclass(frozen=True)
class VariantPair:
    """One evaluation pair: images of ``map`` form the map, images of ``query`` are the queries."""

    setting: str
    map: str
    query: str
    subset: str


def subsample_mask(layout: str, ix: np.ndarray, iy: np.ndarray, factor: int) -> np.ndarray:
    """bool ``[n]``: which nodes ``(ix, iy)`` (int arrays ``[n]``) survive subsampling by ``factor``.

    See the module docstring for the rule; every kept row holds the same number of nodes.
    """
    if not isinstance(factor, int | np.integer) or factor < 1:
        raise ValueError(f"subsampling factor must be an integer >= 1, got {factor!r}")
    if layout not in ("square", "triangle"):
        raise ValueError(f"grid layout must be 'square' or 'triangle', got {layout!r}")
    ix, iy = np.asarray(ix, dtype=np.int64), np.asarray(iy, dtype=np.int64)
    f = int(factor)
    keep = iy % f == 0
    if layout == "square":
        keep &= ix % f == 0
    else:
        k = iy // f
        offset = ((k % 2) * f - iy % 2) // 2  # exact: the numerator is even on kept rows
        keep &= (ix - offset) % f == 0
    rows = np.unique(iy[keep])
    if rows.size == 0:
        return keep
    per_row = {int(r): np.sort(ix[keep & (iy == r)]) for r in rows}
    length = min(v.size for v in per_row.values())
    for r, cols in per_row.items():
        keep &= ~((iy == r) & np.isin(ix, cols[length:]))
    return keep


def load_png(path: str | Path, sha256: str | None = None) -> np.ndarray:
    """Read a dataset PNG as stored: uint8/uint16 ``[h, w]`` grey or ``[h, w, 3]`` RGB.

    ``sha256`` (hex): the file's expected checksum; a mismatch raises ``ValueError``.

    Raises:
        FileNotFoundError: the file is missing.
        ValueError: undecodable, or the checksum differs.
    """
    import cv2

    try:
        data = Path(path).read_bytes()
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: image file missing (run `panonav dataset verify`)") from None
    if sha256 is not None:
        got = hashlib.sha256(data).hexdigest()
        if got != sha256:
            raise ValueError(f"{path}: sha256 {got[:12]}... differs from the index ({sha256[:12]}...); "
                             "the file was changed (run `panonav dataset verify`)")
    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise ValueError(f"{path}: not a readable image")
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB) if img.ndim == 3 else img


def _read_index(root: Path) -> tuple[dict[str, np.ndarray], str]:
    pq_path, csv_path = root / "index.parquet", root / "index.csv"
    if pq_path.is_file():
        try:
            import pyarrow.parquet as pq
        except ImportError:
            pq = None
        if pq is not None:
            table = pq.read_table(pq_path)
            cols = {}
            for name in table.column_names:
                col = table.column(name).to_numpy(zero_copy_only=False)
                cols[name] = col.astype(object) if col.dtype.kind in "OUS" else col
            return cols, str(pq_path)
    if not csv_path.is_file():
        raise ValueError(f"{root}: no index.parquet or index.csv")
    with open(csv_path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError(f"{csv_path}: empty file (expected a header row)")
    header, body = rows[0], rows[1:]
    cols = {}
    for j, name in enumerate(header):
        values = [r[j] for r in body]
        kind = REQUIRED_COLUMNS.get(name, "string")
        try:
            cols[name] = (np.array(values, dtype=np.int64) if kind == "int64" else
                          np.array(values, dtype=np.float64) if kind == "float64" else
                          np.array(values, dtype=object))
        except ValueError as err:
            raise ValueError(f"{csv_path}: column {name!r}: expected {kind} values: {err}") from None
    return cols, str(csv_path)


def _check_index(cols: dict[str, np.ndarray], source: str) -> dict[str, np.ndarray]:
    n = None
    out = {}
    for name, kind in REQUIRED_COLUMNS.items():
        if name not in cols:
            raise ValueError(f"{source}: missing column {name!r}; required: {', '.join(REQUIRED_COLUMNS)}")
        col = np.asarray(cols[name])
        want = {"int64": "iu", "float64": "fiu", "string": "OU"}[kind]
        if col.dtype.kind not in want or (kind == "string" and not all(isinstance(v, str) for v in col)):
            raise ValueError(f"{source}: column {name!r}: expected {kind}, got {col.dtype}")
        if n is not None and col.shape[0] != n:
            raise ValueError(f"{source}: column {name!r} has {col.shape[0]} rows, expected {n}")
        n = col.shape[0]
        if name in ("ix", "iy") and n and int(col.min()) < 0:
            raise ValueError(f"{source}: column {name!r}: grid indices must be >= 0")
        out[name] = (col.astype(np.int64) if kind == "int64" else col.astype(np.float64)
                     if kind == "float64" else col.astype(object))
    return out


class GridDataset:
    """A grid dataset: metadata + index table; images load lazily from ``root``.

    Args:
        metadata: parsed ``metadata.json`` (needs ``settings`` with ``split``, ``grid``
            {``layout``, ``spacing``, ``nx``, ``ny``} and ``variants``, and ``formats``).
        index: index columns (see :data:`REQUIRED_COLUMNS`) as arrays of equal length.
        root: the dataset folder (``None`` for an in-memory table: no images).
        source: name of the index for error messages.
        verify: check every image read against the index's ``sha256``. Off by default: it adds
            about a tenth to each read (a 10 kB pano288 PNG here: decode 1.6 ms, sha256 0.17 ms)
            and training epochs read every image many times; ``panonav dataset verify`` checks a
            whole dataset once. The shape is always checked against the row's format.
    """

    def __init__(self, metadata: dict[str, Any], index: dict[str, np.ndarray],
                 root: Path | None = None, source: str = "<index>", verify: bool = False) -> None:
        self.root = root
        self.verify = bool(verify)
        self.metadata = metadata
        self.index = _check_index(index, source)
        meta_src = str(root / "metadata.json") if root else "metadata"
        try:
            settings = metadata["settings"]
            self._variants = {s: {v["name"]: VariantInfo(v["name"], v["illumination"],
                                                         v.get("arrangement", "default"),
                                                         float(v.get("tilt_x_deg", 0.0)),
                                                         float(v.get("tilt_y_deg", 0.0)),
                                                         float(v.get("random_tilt_deg", 0.0)))
                                  for v in d["variants"]} for s, d in settings.items()}
            self._grids = {s: d["grid"] for s, d in settings.items()}
            self._splits = {s: d["split"] for s, d in settings.items()}
            self.formats = list(metadata["formats"])
        except (KeyError, TypeError) as err:
            raise ValueError(f"{meta_src}: missing or malformed key {err}") from None
        for col, known in (("setting", self._variants), ("format", self.formats)):
            bad = sorted(set(self.index[col]) - set(known))
            if bad:
                raise ValueError(f"{source}: column {col!r}: values {bad[:5]} not in {meta_src}")
        for s, variants in self._variants.items():
            rows = self.index["setting"] == s
            bad = sorted(set(self.index["variant"][rows]) - set(variants))
            if bad:
                raise ValueError(f"{source}: column 'variant': {bad[:5]} not variants of setting {s!r}")

    @classmethod
    def open(cls, root: str | Path, verify: bool = False) -> GridDataset:
        """Open the dataset folder ``root``; ``ValueError`` names the bad file and column.
        ``verify``: check each image's sha256 when it is read (see :class:`GridDataset`)."""
        root = Path(root)
        meta_path = root / "metadata.json"
        try:
            metadata = json.loads(meta_path.read_text(encoding="utf-8"))
        except OSError as err:
            raise ValueError(f"{meta_path}: cannot read: {err.strerror or err}") from None
        except ValueError as err:
            raise ValueError(f"{meta_path}: malformed JSON: {err}") from None
        cols, source = _read_index(root)
        return cls(metadata, cols, root, source, verify=verify)

    # ---------------------------------------------------------------- structure
    @property
    def settings(self) -> list[str]:
        """Setting names in metadata order."""
        return list(self._variants)

    def split(self, name: str) -> list[str]:
        """Settings of split ``name`` (``training``, ``validation``, ``test``)."""
        return [s for s, sp in self._splits.items() if sp == name]

    def grid(self, setting: str) -> dict[str, Any]:
        """The grid of ``setting``: ``layout``, ``spacing`` (m), ``nx``, ``ny``, ``origin``."""
        self._setting(setting)
        return dict(self._grids[setting])

    def panorama_format(self, name: str) -> PanoramaFormat:
        """The panorama format ``name`` of this dataset: a built-in one, or (an imported database)
        the geometry its ``metadata.json`` states (width, channels, ``row_elevations_deg``)."""
        if name not in self.formats:
            raise ValueError(f"unknown format {name!r}; valid: {', '.join(self.formats)}")
        meta_src = str(self.root / "metadata.json") if self.root else "metadata"
        formats = self.metadata["formats"]
        return format_from_info(name, formats.get(name) if isinstance(formats, dict) else None, meta_src)

    def variants(self, setting: str) -> list[VariantInfo]:
        """Variants of ``setting`` in metadata order."""
        return list(self._setting(setting).values())

    def _setting(self, setting: str) -> dict[str, VariantInfo]:
        if setting not in self._variants:
            raise ValueError(f"unknown setting {setting!r}; valid: {', '.join(self._variants)}")
        return self._variants[setting]

    # ---------------------------------------------------------------- pairs and subsets
    def appearance_subsets(self, setting: str) -> dict[str, list[VariantPair]]:
        """Paper 000's appearance subsets of ``setting`` (module docstring); empty ones left out."""
        vs = self.variants(setting)
        plain = [v for v in vs if v.upright and not v.rearranged]
        tilted = [v for v in vs if not v.upright and not v.rearranged]
        tilt_illum = {v.illumination for v in tilted}
        out: dict[str, list[VariantPair]] = {}

        def add(name: str, a: VariantInfo, b: VariantInfo) -> None:
            if a.name != b.name:
                out.setdefault(name, []).append(VariantPair(setting, a.name, b.name, name))

        for a in plain:
            for b in plain:
                if a.illumination != b.illumination:
                    add("illumination", a, b)
        for t in sorted(tilted, key=lambda v: (v.tilt_deg, v.random_tilt_deg)):
            for u in (v for v in plain if v.illumination in tilt_illum):
                kind = "constant" if u.illumination == t.illumination else "mixed"
                add(f"{t.tilt_label}-{kind}", u, t)
                add(f"{t.tilt_label}-{kind}", t, u)
        upright = [v for v in vs if v.upright]
        for a in upright:
            for b in upright:
                if a.arrangement != b.arrangement:
                    kind = "constant" if a.illumination == b.illumination else "mixed"
                    add(f"rearranged-{kind}", a, b)
        order = {v.name: i for i, v in enumerate(vs)}
        return {k: sorted(p, key=lambda q: (order[q.map], order[q.query])) for k, p in out.items()}

    def variant_pairs(self, setting: str, subset: str | None = None,
                      include_same: bool = False) -> list[VariantPair]:
        """Variant pairs of ``setting``: of one appearance subset, or of all of them (``None``).

        ``include_same=True`` (all subsets only) adds every ordered pair of variants including
        ``(v, v)`` -- paper 001's within-database pairs -- under the subset name ``"all"``.
        """
        if include_same:
            names = [v.name for v in self.variants(setting)]
            return [VariantPair(setting, a, b, "all") for a in names for b in names]
        subsets = self.appearance_subsets(setting)
        if subset is None:
            seen, out = set(), []
            for pairs in subsets.values():
                for p in pairs:
                    if (p.map, p.query) not in seen:
                        seen.add((p.map, p.query))
                        out.append(p)
            return out
        if subset not in subsets:
            raise ValueError(f"setting {setting!r} has no appearance subset {subset!r}; "
                             f"valid: {', '.join(subsets)}")
        return subsets[subset]

    # ---------------------------------------------------------------- rows
    def select(self, setting: str, variant: str | None = None, fmt: str | None = None,
               subsample: int = 1, heading: int | None = None) -> np.ndarray:
        """int64 ``[n]`` index rows of ``setting`` (optionally one variant, format, heading),
        subsampled by ``subsample``, ordered by (variant, iy, ix, heading, format)."""
        vs = self._setting(setting)
        if variant is not None and variant not in vs:
            raise ValueError(f"unknown variant {variant!r} of setting {setting!r}; valid: {', '.join(vs)}")
        if fmt is not None and fmt not in self.formats:
            raise ValueError(f"unknown format {fmt!r}; valid: {', '.join(self.formats)}")
        ix, iy = self.index["ix"], self.index["iy"]
        m = self.index["setting"] == setting
        if variant is not None:
            m &= self.index["variant"] == variant
        if fmt is not None:
            m &= self.index["format"] == fmt
        if heading is not None:
            m &= self.index["heading"] == int(heading)
        rows = np.flatnonzero(m)
        if subsample != 1:
            rows = rows[self._node_mask(setting, subsample)[iy[rows], ix[rows]]]
        order = {v: i for i, v in enumerate(vs)}
        vkey = np.array([order[v] for v in self.index["variant"][rows]], dtype=np.int64)
        fkey = np.array([self.formats.index(f) for f in self.index["format"][rows]], dtype=np.int64)
        return rows[np.lexsort((fkey, self.index["heading"][rows], ix[rows], iy[rows], vkey))]

    def _node_mask(self, setting: str, factor: int) -> np.ndarray:
        """bool ``[H, W]`` over node indices (``[iy, ix]``): nodes kept by subsampling; the grid's
        ``nx``/``ny`` (enlarged to the largest index present) define the rows."""
        g = self._grids[setting]
        rows = self.index["setting"] == setting
        nx = max(int(g["nx"]), int(self.index["ix"][rows].max(initial=-1)) + 1)
        ny = max(int(g["ny"]), int(self.index["iy"][rows].max(initial=-1)) + 1)
        iy, ix = np.meshgrid(np.arange(ny), np.arange(nx), indexing="ij")
        return subsample_mask(g["layout"], ix.ravel(), iy.ravel(), factor).reshape(ny, nx)

    def nodes(self, rows: np.ndarray) -> np.ndarray:
        """int64 ``[n, 2]``: the ``(ix, iy)`` node of each row."""
        rows = np.asarray(rows, dtype=np.int64)
        return np.stack([self.index["ix"][rows], self.index["iy"][rows]], axis=1)

    def positives(self, query_rows: np.ndarray, map_rows: np.ndarray) -> np.ndarray:
        """bool ``[n_query, n_map]``: True where query and map image share the node ``(ix, iy)``."""
        q, m = self.nodes(query_rows), self.nodes(map_rows)
        return (q[:, None, 0] == m[None, :, 0]) & (q[:, None, 1] == m[None, :, 1])

    def pair_rows(self, pair: VariantPair, fmt: str, subsample: int = 1
                  ) -> tuple[np.ndarray, np.ndarray]:
        """``(map_rows, query_rows)`` of a variant pair in format ``fmt``, subsampled alike."""
        return (self.select(pair.setting, pair.map, fmt, subsample),
                self.select(pair.setting, pair.query, fmt, subsample))

    def path(self, row: int) -> Path:
        """Absolute path of the image of ``row``."""
        if self.root is None:
            raise ValueError("this dataset has no root folder (built from in-memory tables)")
        return self.root / str(self.index["path"][int(row)])

    def image(self, row: int) -> np.ndarray:
        """The image of ``row`` as stored (uint8 or uint16, ``[h, w]`` or ``[h, w, 3]`` RGB).

        Raises:
            FileNotFoundError: the file is missing.
            ValueError: its shape is not that of the row's panorama format, or (``verify``) its
                sha256 differs from the index.
        """
        row = int(row)
        path = self.path(row)
        img = load_png(path, str(self.index["sha256"][row]) if self.verify else None)
        fmt = FORMATS.get(str(self.index["format"][row]))
        if fmt is not None and img.shape != fmt.shape:
            raise ValueError(f"{path}: image of shape {img.shape}; expected {fmt.shape} for format "
                             f"{fmt.name!r}")
        return img

    def __len__(self) -> int:
        return int(self.index["path"].shape[0])


def open_dataset(root: str | Path, verify: bool = False) -> GridDataset:
    """Open the dataset folder ``root`` (see :class:`GridDataset`; ``verify``: sha256 per read)."""
    return GridDataset.open(root, verify=verify)
