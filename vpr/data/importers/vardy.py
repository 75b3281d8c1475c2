"""Vardy's panoramic image database layout: ``<dir>/<i>_<j>.pgm`` (or ``.png`` / ``.jpg``).

- ``i``, ``j``: integer grid coordinates along x and y. The nodes present define the grid:
  ``ix = i - min(i)``, ``iy = j - min(j)``, node ``(ix, iy)`` at ``(ix, iy) * spacing`` metres, the
  setting's origin at ``(min(i), min(j)) * spacing``. Nodes may be missing (not every node of
  the bounding rectangle needs an image).
- ``SRC`` holding such images is one variant named after the folder; a ``SRC`` whose sub-folders
  hold them (e.g. Vardy's ``original``, ``arboreal``, ``day``, ...) gives one variant per
  sub-folder (name order), each named after its folder and taken as its illumination.
- The layout stores neither spacing nor orientation nor the row geometry: ``--spacing``,
  ``--yaw-deg`` (default 0), ``--vert-res`` and ``--horizon`` come from the command line.
  Azimuth is taken as counter-clockwise (``--azimuth cw`` mirrors).
"""

from __future__ import annotations

import re
from pathlib import Path

from vpr.data.dataset import VariantInfo
from vpr.data.importers.base import (
    ImportOptions,
    SourceDatabase,
    SourceImage,
    SourceSetting,
    grid_extent,
    require,
    yaw_of,
)

__all__ = ["read_vardy", "vardy_images"]

LAYOUT = "vardy"
_IMAGE = re.compile(r"(-?\d+)_(-?\d+)\.(pgm|png|jpe?g)", re.IGNORECASE)


def vardy_images(folder: Path) -> dict[tuple[int, int], Path]:
    """``(i, j) -> file`` of the ``<i>_<j>.<ext>`` images directly in ``folder``.

    Raises:
        ValueError: two files of one node (e.g. ``3_4.pgm`` and ``3_4.png``), naming both.
    """
    out: dict[tuple[int, int], Path] = {}
    for p in sorted(folder.iterdir()):
        m = _IMAGE.fullmatch(p.name)
        if m and p.is_file():
            key = (int(m.group(1)), int(m.group(2)))
            if key in out:
                raise ValueError(f"{p}: node {key} again (also {out[key]})")
            out[key] = p
    return out


def read_vardy(src: Path, opts: ImportOptions) -> SourceDatabase:
    """Parse a ``vardy`` database folder (see the module docstring)."""
    src = Path(src)
    if not src.is_dir():
        raise ValueError(f"{src}: no such folder")
    spacing = require(opts.spacing, "--spacing METRES", LAYOUT, "the layout stores grid indices only")
    vert_res = require(opts.vert_res, "--vert-res RAD_PER_ROW", LAYOUT, "the layout has no row geometry")
    horizon = require(opts.horizon, "--horizon ROW", LAYOUT, "the layout has no row geometry")
    yaw, heading = yaw_of(opts.yaw_deg)
    variants = {src.name: vardy_images(src)}
    if not variants[src.name]:
        variants = {d.name: imgs for d in sorted(p for p in src.iterdir() if p.is_dir())
                    if (imgs := vardy_images(d))}
    if not variants:
        raise ValueError(f"{src}: no <i>_<j>.pgm / .png / .jpg images in it or its sub-folders")
    setting = opts.setting or src.name
    xmin, ymin, nx, ny = grid_extent([n for imgs in variants.values() for n in imgs])
    images = [SourceImage(p, setting, v, i - xmin, j - ymin, heading, round((i - xmin) * spacing, 9),
                          round((j - ymin) * spacing, 9), yaw)
              for v, imgs in variants.items() for (i, j), p in imgs.items()]
    s = SourceSetting(setting, spacing, nx, ny, (round(xmin * spacing, 9), round(ymin * spacing, 9)),
                      tuple(VariantInfo(v, v) for v in variants))
    return SourceDatabase(LAYOUT, src, [s], images, vert_res, horizon, (opts.azimuth or "ccw") == "cw")
