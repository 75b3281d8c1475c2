"""A user's own panoramas: any folder of images (PGM, PNG, JPEG) plus a CSV of poses.

The CSV (``SRC/poses.csv`` or ``--poses FILE``; header row, ``,`` separated, blanks after commas
allowed) has one row per image with the columns

=============  ========  ==================================================================
file           required  image path relative to ``SRC``
ix, iy         required  integer grid node (column along x, row along y); positives share it
x, y           required  position, metres, relative to grid node (0, 0)
yaw_deg        required  heading of the image's column 0, degrees counter-clockwise from x
setting        optional  setting name (default ``--setting`` or the folder's name)
variant        optional  appearance variant (default ``default``)
illumination   optional  the variant's illumination label (default: the variant name)
arrangement    optional  the variant's object arrangement (default ``default``)
tilt_x_deg,    optional  camera tilt about x then y, degrees (constant within a variant)
tilt_y_deg
=============  ========  ==================================================================

Grid indices are shifted so that the smallest ``ix`` / ``iy`` of each setting is 0 (positions
shift along); ``--spacing`` (the grid's node spacing, metres), ``--vert-res`` and ``--horizon``
are required. Rows of images are ordered like a generated dataset whatever the CSV's order.
"""

from __future__ import annotations

import math
from pathlib import Path

from vpr.data.dataset import VariantInfo
from vpr.data.importers.base import (
    ImportOptions,
    SourceDatabase,
    SourceImage,
    SourceSetting,
    grid_extent,
    parse_float,
    parse_int,
    read_csv_table,
    require,
    yaw_of,
)

__all__ = ["read_folder", "REQUIRED", "OPTIONAL"]

LAYOUT = "folder"
REQUIRED = ("file", "ix", "iy", "x", "y", "yaw_deg")
OPTIONAL = ("setting", "variant", "illumination", "arrangement", "tilt_x_deg", "tilt_y_deg")


def read_folder(src: Path, opts: ImportOptions) -> SourceDatabase:
    """Parse a ``folder`` database (see the module docstring)."""
    src = Path(src)
    if not src.is_dir():
        raise ValueError(f"{src}: no such folder")
    table = Path(opts.poses) if opts.poses is not None else src / "poses.csv"
    rows = read_csv_table(table, REQUIRED, OPTIONAL)
    if not rows:
        raise ValueError(f"{table}: no image rows")
    spacing = require(opts.spacing, "--spacing METRES", LAYOUT, "the grid's node spacing")
    vert_res = require(opts.vert_res, "--vert-res RAD_PER_ROW", LAYOUT, "the row geometry")
    horizon = require(opts.horizon, "--horizon ROW", LAYOUT, "the row geometry")
    default_setting = opts.setting or src.name
    parsed: list[tuple] = []
    variants: dict[str, dict[str, VariantInfo]] = {}
    for n, r in enumerate(rows, start=2):
        where = f"{table}: line {n}"
        setting, variant = r.get("setting") or default_setting, r.get("variant") or "default"
        tilt = [parse_float(r.get(c) or "0", c, where) for c in ("tilt_x_deg", "tilt_y_deg")]
        info = VariantInfo(variant, r.get("illumination") or variant, r.get("arrangement") or "default",
                           tilt[0], tilt[1])
        known = variants.setdefault(setting, {}).setdefault(variant, info)
        if known != info:
            raise ValueError(f"{where}: variant {variant!r} of setting {setting!r} has other illumination, "
                             f"arrangement or tilt than on an earlier line")
        if not r["file"]:
            raise ValueError(f"{where}: empty file")
        ix, iy = (parse_int(r[c], c, where) for c in ("ix", "iy"))
        x, y, yaw_deg = (parse_float(r[c], c, where) for c in ("x", "y", "yaw_deg"))
        parsed.append((src / r["file"], setting, variant, ix, iy, x, y, yaw_deg,
                       math.radians(tilt[0]), math.radians(tilt[1])))
    settings, images = [], []
    for setting, vs in variants.items():
        mine = [p for p in parsed if p[1] == setting]
        xmin, ymin, nx, ny = grid_extent([(p[3], p[4]) for p in mine])
        ox, oy = xmin * spacing, ymin * spacing
        for path, _, variant, ix, iy, x, y, yaw_deg, tx, ty in mine:
            yaw, heading = yaw_of(yaw_deg)
            images.append(SourceImage(path, setting, variant, ix - xmin, iy - ymin, heading,
                                      round(x - ox, 9), round(y - oy, 9), yaw, tx, ty))
        settings.append(SourceSetting(setting, spacing, nx, ny, (round(ox, 9), round(oy, 9)),
                                      tuple(vs.values())))
    return SourceDatabase(LAYOUT, src, settings, images, vert_res, horizon, (opts.azimuth or "ccw") == "cw",
                          notes={"poses": str(table)})
