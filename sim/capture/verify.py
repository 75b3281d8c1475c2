"""Inspect a dataset folder: ``dataset info`` (a summary) and ``dataset verify`` (integrity).

:func:`verify_dataset` checks, against the format of :mod:`sim.capture.writer`:

- ``metadata.json`` readable; ``index.parquet`` and ``index.csv`` present, with the index
  columns, and holding the same rows;
- every index row points at an existing file whose SHA-256 matches (a mismatch is reported as a
  corrupted file, with "not a readable PNG" when OpenCV cannot decode it);
- no duplicate paths; no extra files under ``images/``; the rows are exactly those of the
  dataset's plan (expanded from the spec stored in ``metadata.json``), or, for a dataset imported
  from a published database (``source`` instead of ``spec`` in ``metadata.json``), rows the
  reader accepts: known settings, variants and formats, nodes inside their grids.
"""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sim.capture import writer

__all__ = ["VerifyReport", "read_index_rows", "verify_dataset", "dataset_info"]

_INT = {c for c, t in writer.INDEX_COLUMNS if t == "int64"}
_FLOAT = {c for c, t in writer.INDEX_COLUMNS if t == "float64"}
_NAMES = [c for c, _ in writer.INDEX_COLUMNS]


@dataclass
class VerifyReport:
    """Result of :func:`verify_dataset`: ``problems`` is empty when the dataset is intact."""

    out: str
    images: int = 0
    problems: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems


def _parquet_rows(path: Path) -> list[dict[str, Any]]:
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    missing = [c for c in _NAMES if c not in table.column_names]
    if missing:
        raise ValueError(f"{path}: missing columns {missing}; expected {_NAMES}")
    return table.select(_NAMES).to_pylist()


def _csv_rows(path: Path) -> list[dict[str, Any]]:
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.DictReader(f)
        missing = [c for c in _NAMES if c not in (reader.fieldnames or [])]
        if missing:
            raise ValueError(f"{path}: missing columns {missing}; expected {_NAMES}")
        rows = []
        for n, r in enumerate(reader, start=2):
            try:
                rows.append({c: int(r[c]) if c in _INT else float(r[c]) if c in _FLOAT else r[c]
                             for c in _NAMES})
            except (TypeError, ValueError) as err:
                raise ValueError(f"{path}: line {n}: {err}") from None
        return rows


def read_index_rows(out: Path, which: str = "parquet") -> list[dict[str, Any]]:
    """Rows of ``index.parquet`` (``which="parquet"``) or ``index.csv`` as dicts.

    Raises:
        ValueError: missing file or column, unparsable value (naming the file).
    """
    path = Path(out) / f"index.{which}"
    if not path.is_file():
        raise ValueError(f"{path}: index file missing")
    return _parquet_rows(path) if which == "parquet" else _csv_rows(path)


def _check_file(out: Path, row: dict[str, Any], n: int) -> str | None:
    import cv2

    rel = str(row["path"])
    p = out / rel
    if rel.startswith("/") or ".." in Path(rel).parts or not rel.startswith("images/"):
        return f"index row {n}: path {rel!r} points outside images/"
    if not p.is_file():
        return f"index row {n}: {rel}: file missing (the row points nowhere)"
    if writer.sha256_file(p) != row["sha256"]:
        data = np.frombuffer(p.read_bytes(), dtype=np.uint8)
        bad = cv2.imdecode(data, cv2.IMREAD_UNCHANGED) is None if data.size else True
        why = "; not a readable PNG" if bad else ""
        return f"index row {n}: {rel}: checksum mismatch (corrupted file{why})"
    return None


def _plan_keys(meta: dict[str, Any]) -> set[tuple[str, ...]]:
    from sim.capture.plan import plan_table
    from sim.capture.spec import spec_from_dict

    t = plan_table(spec_from_dict(meta["spec"]))
    return set(zip(t["setting"], t["variant"], t["format"], t["path"], strict=True))


def _index_dataset(out: Path, meta: dict[str, Any], rows: list[dict[str, Any]]):
    from vpr.data.dataset import GridDataset

    return GridDataset(meta, {c: np.asarray([r[c] for r in rows], dtype=object if t == "string" else t)
                              for c, t in writer.INDEX_COLUMNS}, out, str(out / "index"))


def _imported_problems(out: Path, meta: dict[str, Any], rows: list[dict[str, Any]]) -> list[str]:
    """An imported dataset has no plan: its rows must satisfy the reader and lie inside the grids."""
    try:
        ds = _index_dataset(out, meta, rows)
        for f in ds.formats:
            ds.panorama_format(f)
    except ValueError as err:
        return [str(err)]
    problems = []
    for n, r in enumerate(rows):
        g = ds.grid(r["setting"])
        if not (r["ix"] < int(g["nx"]) and r["iy"] < int(g["ny"])):
            problems.append(f"index row {n}: node ({r['ix']}, {r['iy']}) outside the {g['nx']} x "
                            f"{g['ny']} grid of setting {r['setting']!r}")
    return problems


def verify_dataset(out: str | Path) -> VerifyReport:
    """Check the dataset in ``out``; the report lists every problem found (see module doc).

    Raises:
        ValueError: ``out`` is not a dataset folder at all (no folder, or none of metadata.json,
            index.parquet, index.csv in it), as :func:`dataset_info` does.
    """
    out = Path(out)
    if not out.is_dir() or not any((out / n).exists() for n in ("metadata.json", "index.parquet",
                                                                 "index.csv")):
        raise ValueError(f"{out}: not a dataset folder (no metadata.json, index.parquet or index.csv)")
    rep = VerifyReport(str(out))
    try:
        meta = writer.read_metadata(out)
        if meta is None:
            rep.problems.append(f"{out / 'metadata.json'}: missing (not a dataset folder?)")
    except ValueError as err:
        meta = None
        rep.problems.append(str(err))
    tables = {}
    for which in ("parquet", "csv"):
        try:
            tables[which] = read_index_rows(out, which)
        except ValueError as err:
            rep.problems.append(str(err))
        except Exception as err:  # noqa: BLE001 - a corrupt parquet file raises arrow errors
            rep.problems.append(f"{out / ('index.' + which)}: unreadable: {err}")
    if len(tables) == 2 and tables["parquet"] != tables["csv"]:
        rep.problems.append("index.parquet and index.csv differ")
    rows = tables.get("parquet", tables.get("csv", []))
    rep.images = len(rows)
    seen: set[str] = set()
    for n, row in enumerate(rows):
        if row["path"] in seen:
            rep.problems.append(f"index row {n}: duplicate path {row['path']}")
        seen.add(row["path"])
        msg = _check_file(out, row, n)
        if msg:
            rep.problems.append(msg)
    images = out / "images"
    if images.is_dir():
        for folder, _, files in os.walk(images):
            for name in sorted(files):
                rel = Path(folder, name).relative_to(out).as_posix()
                if rel not in seen:
                    rep.problems.append(f"{rel}: extra file (not in the index)")
    if meta is not None and rows and "spec" not in meta and isinstance(meta.get("source"), dict):
        problems = _imported_problems(out, meta, rows)
        rep.problems.extend(problems)
    elif meta is not None and rows:
        try:
            plan = _plan_keys(meta)
        except (KeyError, TypeError, ValueError) as err:
            rep.problems.append(f"{out / 'metadata.json'}: key 'spec' is not a valid spec: {err}")
        else:
            have = {(r["setting"], r["variant"], r["format"], r["path"]) for r in rows}
            for k in sorted(have - plan):
                rep.problems.append(f"index row for {k[3]}: not in the dataset's plan")
            for k in sorted(plan - have):
                rep.problems.append(f"{k[3]}: planned image has no index row")
    return rep


def dataset_info(out: str | Path) -> dict[str, Any]:
    """Summary of the dataset in ``out``: ``name``, ``images``, ``settings``, ``variants`` (all
    names), ``formats``, ``splits``, per-setting details (with the number of variant pairs of
    each paper-000 appearance subset), ``hdr``, ``seed``, ``bytes``, ``missing_images`` (index
    rows whose file is gone; ``panonav dataset verify`` lists them).

    Raises:
        ValueError: not a dataset folder, unreadable index.
    """
    out = Path(out)
    meta = writer.read_metadata(out)
    if meta is None:
        raise ValueError(f"{out}: not a dataset folder (no metadata.json)")
    rows = read_index_rows(out, "parquet" if (out / "index.parquet").is_file() else "csv")
    settings: dict[str, Any] = {}
    for name, s in meta["settings"].items():
        mine = [r for r in rows if r["setting"] == name]
        settings[name] = {"split": s["split"], "scene": s["scene"], "grid": s["grid"],
                          "origin": s["origin"], "variants": [v["name"] for v in s["variants"]],
                          "images": len(mine)}
    ds = _index_dataset(out, meta, rows)
    for name in settings:
        settings[name]["subsets"] = {k: len(v) for k, v in ds.appearance_subsets(name).items()}
    variants = sorted({v for s in settings.values() for v in s["variants"]})
    present = [(out / r["path"]).is_file() for r in rows]
    size = sum((out / r["path"]).stat().st_size for r, ok in zip(rows, present, strict=True) if ok)
    return {"name": meta["name"], "path": str(out), "images": len(rows),
            "settings": list(meta["settings"]), "variants": variants,
            "formats": list(meta["formats"]), "format_details": meta["formats"],
            "splits": {sp: [k for k, s in settings.items() if s["split"] == sp]
                       for sp in ("training", "validation", "test")},
            "headings_deg": meta["headings_deg"], "hdr": meta["hdr"], "seed": meta["seed"],
            "panonav_version": meta["panonav_version"], "bytes": size,
            "missing_images": present.count(False), "setting_details": settings,
            "source": meta.get("source")}
