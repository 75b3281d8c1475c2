"""Write the files of a grid dataset: PNG encoding, checksums, the index tables and metadata.json.

The on-disk format is described in :mod:`sim.capture.writer` (which adds the capture jobs'
sidecar records and resuming on top of these functions); the reader is
:mod:`vpr.data.dataset`. Every producer of datasets -- the renderer, the hardware capture and
the importers of published databases (:mod:`vpr.data.importers`) -- writes through this module,
so they all produce the same files. Every write is atomic (:mod:`vpr.data.atomic`).
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import os
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from vpr.data.atomic import atomic_write_bytes, is_temporary

__all__ = ["INDEX_COLUMNS", "FORMAT_NAME", "FORMAT_VERSION", "PNG_PARAMS", "atomic_write_bytes",
           "encode_png", "sha256_bytes", "sha256_file", "remove_stale_temp", "write_index",
           "write_metadata", "read_metadata", "panonav_version"]

FORMAT_NAME = "panonav-grid-dataset"
FORMAT_VERSION = 1
INDEX_COLUMNS: tuple[tuple[str, str], ...] = (
    ("setting", "string"), ("variant", "string"), ("ix", "int64"), ("iy", "int64"),
    ("heading", "int64"), ("x", "float64"), ("y", "float64"), ("yaw", "float64"),
    ("tilt_x", "float64"), ("tilt_y", "float64"), ("shift", "int64"), ("format", "string"),
    ("path", "string"), ("sha256", "string"))
PNG_PARAMS = [cv2.IMWRITE_PNG_COMPRESSION, 3]


def panonav_version() -> str:
    """Installed panonav version (``"unknown"`` if not installed)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("panonav")
    except PackageNotFoundError:
        return "unknown"


def encode_png(image: np.ndarray) -> bytes:
    """PNG bytes of a uint8/uint16 ``[h, w]`` grey or ``[h, w, 3]`` RGB image (deterministic)."""
    if image.dtype not in (np.uint8, np.uint16) or image.ndim not in (2, 3) or (
            image.ndim == 3 and image.shape[2] != 3):
        raise ValueError(f"expected a uint8/uint16 [h, w] or [h, w, 3] image, got {image.dtype} "
                         f"{image.shape}")
    img = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_RGB2BGR)
    ok, buf = cv2.imencode(".png", np.ascontiguousarray(img), PNG_PARAMS)
    if not ok:  # pragma: no cover - OpenCV failure
        raise RuntimeError("PNG encoding failed")
    return buf.tobytes()


def sha256_bytes(data: bytes) -> str:
    """Hex SHA-256 of ``data``."""
    return hashlib.sha256(data).hexdigest()


def sha256_file(path: Path) -> str:
    """Hex SHA-256 of the file at ``path``."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def remove_stale_temp(out: Path) -> int:
    """Delete temporary files left by a killed run under ``out``; return how many."""
    n = 0
    for sub in ("images", "records", "."):
        root = out / sub
        if not root.is_dir():
            continue
        walker = os.walk(root) if sub != "." else [(str(root), [], os.listdir(root))]
        for folder, _, files in walker:
            for name in files:
                if is_temporary(name):
                    os.unlink(os.path.join(folder, name))
                    n += 1
    return n


def _csv_bytes(rows: list[dict[str, Any]]) -> bytes:
    buf = io.StringIO()
    names = [c for c, _ in INDEX_COLUMNS]
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(names)
    for r in rows:
        w.writerow([repr(r[c]) if isinstance(r[c], float) else r[c] for c in names])
    return buf.getvalue().encode("utf-8")


def _parquet_bytes(rows: list[dict[str, Any]]) -> bytes:
    import pyarrow as pa
    import pyarrow.parquet as pq

    types = {"string": pa.string(), "int64": pa.int64(), "float64": pa.float64()}
    schema = pa.schema([(c, types[t]) for c, t in INDEX_COLUMNS])
    table = pa.table({c: [r[c] for r in rows] for c, _ in INDEX_COLUMNS}, schema=schema)
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink, compression="zstd")
    return sink.getvalue().to_pybytes()


def write_index(out: Path, rows: list[dict[str, Any]]) -> None:
    """Write ``index.parquet`` and ``index.csv`` atomically from ``rows`` (dicts keyed by the
    :data:`INDEX_COLUMNS` names, in the dataset's canonical order)."""
    atomic_write_bytes(out / "index.parquet", _parquet_bytes(rows))
    atomic_write_bytes(out / "index.csv", _csv_bytes(rows))


def write_metadata(out: Path, meta: dict[str, Any]) -> None:
    """Write ``metadata.json`` atomically (keys in insertion order: settings in spec order)."""
    atomic_write_bytes(out / "metadata.json", (json.dumps(meta, indent=2) + "\n").encode())


def read_metadata(out: Path) -> dict[str, Any] | None:
    """Parsed ``metadata.json`` of ``out``, ``None`` if absent; ``ValueError`` if unreadable."""
    p = out / "metadata.json"
    if not p.exists():
        return None
    try:
        meta = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise ValueError(f"{p}: cannot read dataset metadata: {err}") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT_NAME:
        raise ValueError(f"{p}: not a panonav grid dataset (key 'format' != {FORMAT_NAME!r})")
    return meta
