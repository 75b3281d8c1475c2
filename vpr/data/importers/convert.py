"""Write a parsed source database as a panonav grid dataset (all or nothing).

The output has exactly the files ``panonav dataset generate`` writes (:mod:`vpr.data.store`:
``metadata.json``, ``index.parquet``, ``index.csv``, ``images/<setting>/<variant>/<format>/
<ix>_<iy>_<heading>.png`` with a SHA-256 per image) minus the capture jobs' sidecar records, and
``metadata.json`` records where it came from under ``source`` instead of a generation ``spec``.
Rows are in the generator's order: settings and variants in source order, then ``iy``, ``ix``,
``heading``. The images are the source's pixels (8 or 16 bit, grey or RGB) as PNG, mirrored
when the source's azimuth runs clockwise; nothing is written outside the output folder.

The panorama format is a built-in one when the geometry matches it exactly (same width, channels
and row elevations within 1e-9 rad: a ``pano288`` database exported to ``moeller-db`` comes back as
``pano288``), otherwise ``<layout>-<w>x<h>`` with the row elevations in ``metadata.json``.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from vpr.data.formats import PanoramaFormat, builtin_match, format_info
from vpr.data.importers.base import (
    ImportOptions,
    SourceDatabase,
    mirror_azimuth,
    read_image,
    row_elevations,
    staged_output,
)
from vpr.data.store import (
    FORMAT_NAME,
    FORMAT_VERSION,
    atomic_write_bytes,
    encode_png,
    panonav_version,
    sha256_bytes,
    write_index,
    write_metadata,
)

__all__ = ["ImportResult", "write_imported"]

UNITS = {"x": "m", "y": "m", "yaw": "rad", "tilt_x": "rad", "tilt_y": "rad", "heading": "deg",
         "origin": "m", "spacing": "m"}


@dataclass(frozen=True)
class ImportResult:
    """What an import wrote: ``images`` PNGs of format ``format`` (``height`` x ``width``,
    ``channels``) in ``out``, ``settings`` and ``variants`` (total over settings)."""

    out: str
    layout: str
    images: int
    format: str
    width: int
    height: int
    channels: int
    settings: int
    variants: int

    def summary(self) -> str:
        return (f"imported {self.images} images ({self.layout}, {self.settings} setting(s), "
                f"{self.variants} variant(s)) into {self.out} as format {self.format} "
                f"({self.width}x{self.height}, {self.channels} channel(s))")


def _ordered(db: SourceDatabase) -> list:
    s_order = {s.name: k for k, s in enumerate(db.settings)}
    v_order = {(s.name, v.name): k for s in db.settings for k, v in enumerate(s.variants)}
    return sorted(db.images, key=lambda im: (s_order[im.setting], v_order[(im.setting, im.variant)],
                                             im.iy, im.ix, im.heading))


def _format(db: SourceDatabase, first: np.ndarray, path: Path) -> PanoramaFormat:
    h, w = first.shape[:2]
    ch = 1 if first.ndim == 2 else 3
    if db.width is not None and w != db.width:
        raise ValueError(f"{path}: image width {w} differs from the width {db.width} the layout states")
    if db.height is not None and h != db.height:
        raise ValueError(f"{path}: image height {h} differs from the height {db.height} the layout states")
    elev = row_elevations(db.vert_res, db.horizon, h, str(db.source))
    name = builtin_match(w, ch, elev) or f"{db.layout}-{w}x{h}"
    return PanoramaFormat(name, w, ch, elev)


def _metadata(db: SourceDatabase, fmt: PanoramaFormat, bits: int, opts: ImportOptions, name: str,
              headings: list[int]) -> dict[str, Any]:
    settings = {s.name: {"scene": f"imported:{db.layout}", "split": opts.split,
                         "grid": {"layout": "square", "spacing": s.spacing, "nx": s.nx, "ny": s.ny},
                         "origin": list(s.origin), "variants": [asdict(v) for v in s.variants]}
                for s in db.settings}
    for s in settings.values():
        for v in s["variants"]:
            v["tilt_x_deg"], v["tilt_y_deg"] = float(v["tilt_x_deg"]), float(v["tilt_y_deg"])
    options = {k: (str(v) if isinstance(v, Path) else v) for k, v in asdict(opts).items()}
    source = {"layout": db.layout, "path": str(db.source.resolve()), "options": options,
              "vert_res_rad": db.vert_res, "horizon_row": db.horizon,
              "azimuth": "clockwise in the source, mirrored" if db.clockwise else "counter-clockwise",
              "notes": db.notes}
    meta = {"format": FORMAT_NAME, "format_version": FORMAT_VERSION, "panonav_version": panonav_version(),
            "name": name, "seed": None, "source": source, "camera": None,
            "formats": {fmt.name: format_info(fmt, bits)}, "settings": settings, "shift_steps": 1,
            "headings_deg": headings, "hdr": bits == 16, "units": UNITS}
    return json.loads(json.dumps(meta))


def write_imported(db: SourceDatabase, out: Path, opts: ImportOptions) -> ImportResult:
    """Read every image of ``db`` once, check it and write the dataset folder ``out``.

    ``out`` appears complete or not at all (:func:`~vpr.data.importers.base.staged_output`).

    Raises:
        ValueError: a missing, unreadable or inconsistent image (naming the file), or ``out``
            exists and is not empty.
    """
    out = Path(out)
    db.check()
    images = _ordered(db)
    rows: list[dict[str, Any]] = []
    with staged_output(out) as stage:
        first = read_image(images[0].path)
        fmt = _format(db, first, images[0].path)
        for k, im in enumerate(images):
            img = first if k == 0 else read_image(im.path)
            if img.shape != first.shape or img.dtype != first.dtype:
                raise ValueError(f"{im.path}: {img.dtype} {img.shape} image; {images[0].path} is "
                                 f"{first.dtype} {first.shape} (all images must match)")
            if db.clockwise:
                img = mirror_azimuth(img)
            data = encode_png(img)
            rel = f"images/{im.setting}/{im.variant}/{fmt.name}/{im.ix}_{im.iy}_{im.heading}.png"
            atomic_write_bytes(stage / rel, data)
            rows.append({"setting": im.setting, "variant": im.variant, "ix": im.ix, "iy": im.iy,
                         "heading": im.heading, "x": float(im.x), "y": float(im.y), "yaw": float(im.yaw),
                         "tilt_x": float(im.tilt_x), "tilt_y": float(im.tilt_y), "shift": 0,
                         "format": fmt.name, "path": rel, "sha256": sha256_bytes(data)})
        bits = 16 if first.dtype == np.uint16 else 8
        headings = sorted({im.heading for im in images})
        write_index(stage, rows)
        write_metadata(stage, _metadata(db, fmt, bits, opts, opts.name or out.name, headings))
    return ImportResult(str(out), db.layout, len(rows), fmt.name, fmt.width, fmt.height, fmt.channels,
                        len(db.settings), sum(len(s.variants) for s in db.settings))
