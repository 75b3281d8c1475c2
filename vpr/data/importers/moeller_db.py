"""The Möller-group grid database layout (Bielefeld robot databases), in and out.

Layout (one setting per ``.db`` file)::

    <base>_<suffix>.db                      one line: w xmin xmax ymin ymax vertRes horizon
    <base><variant><suffix>/cv_<x>_<y>_bw<bw>.pgm    one folder per illumination variant

- ``w``: image width; ``xmin xmax ymin ymax``: the integer grid positions (inclusive), every one
  of which has an image in every variant folder; ``vertRes``: radians per pixel row;
  ``horizon``: the row index of the horizon (row 0 at the top): row ``r`` is at elevation
  ``(horizon - r) * vertRes``.
- ``base`` is the ``.db`` name up to its last ``_``, ``suffix`` the rest. A variant folder's
  ``<variant>`` (leading/trailing ``_``/``-`` removed; ``default`` if empty) names the variant
  and its illumination; variants are taken in name order.
- Azimuth: column ``j`` of these images is at azimuth ``2*pi*j/w`` measured **clockwise** seen
  from above. panonav's columns run counter-clockwise, so the importer mirrors every image
  (column ``j`` <- column ``(-j) mod w``; column 0, straight ahead, stays) and the exporter mirrors
  back. ``--azimuth ccw`` imports a database whose images already run counter-clockwise.
- The layout stores neither the node spacing nor the orientation: ``--spacing`` (metres) is
  required, ``--yaw-deg`` gives every image's heading (default 0, images aligned with world x).
  Node ``(x, y)`` becomes ``ix = x - xmin``, ``iy = y - ymin`` at ``(ix, iy) * spacing``; the
  setting's origin is ``(xmin, ymin) * spacing``.

The exporter writes one ``<setting>_<suffix>.db`` and one folder per variant of each setting of
a panonav dataset: grey images of one panorama format whose rows are evenly spaced in elevation,
on a square grid, one heading, one yaw per setting. Tilt and yaw are not part of the layout.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from vpr.data.dataset import GridDataset, VariantInfo
from vpr.data.importers.base import (
    ImportOptions,
    SourceDatabase,
    SourceImage,
    SourceSetting,
    mirror_azimuth,
    require,
    staged_output,
    yaw_of,
)
from vpr.data.store import atomic_write_bytes

__all__ = ["read_moeller_db", "export_moeller_db", "parse_db_line"]

LAYOUT = "moeller-db"
DB_FIELDS = "w xmin xmax ymin ymax vertRes horizon"
_IMAGE = re.compile(r"cv_(-?\d+)_(-?\d+)_bw(\d+)\.pgm")


def parse_db_line(path: Path) -> tuple[int, int, int, int, int, float, float]:
    """``(w, xmin, xmax, ymin, ymax, vertRes, horizon)`` of the ``.db`` file ``path``.

    Raises:
        ValueError: not exactly one line of 7 numbers (5 integers, 2 reals) with
            ``w > 0``, ``xmin <= xmax``, ``ymin <= ymax``, ``vertRes > 0`` (names the file).
    """
    try:
        lines = [ln.strip() for ln in path.read_text(encoding="utf-8").splitlines() if ln.strip()]
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"{path}: cannot read: {err}") from None
    if len(lines) != 1:
        raise ValueError(f"{path}: expected one line '{DB_FIELDS}', got {len(lines)} non-empty lines")
    parts = lines[0].split()
    try:
        if len(parts) != 7:
            raise ValueError(f"{len(parts)} fields")
        w, xmin, xmax, ymin, ymax = (int(p) for p in parts[:5])
        vert_res, horizon = float(parts[5]), float(parts[6])
    except ValueError as err:
        raise ValueError(f"{path}: expected '{DB_FIELDS}' (5 integers, then 2 numbers), got "
                         f"{lines[0]!r} ({err})") from None
    if w < 2 or xmin > xmax or ymin > ymax or not (math.isfinite(vert_res) and vert_res > 0) \
            or not math.isfinite(horizon):
        raise ValueError(f"{path}: expected w >= 2, xmin <= xmax, ymin <= ymax, vertRes > 0 (rad/row), "
                         f"got {lines[0]!r}")
    return w, xmin, xmax, ymin, ymax, vert_res, horizon


def _db_files(src: Path) -> list[Path]:
    if src.is_file():
        if src.suffix != ".db":
            raise ValueError(f"{src}: expected a <base>_<suffix>.db file or a folder holding them")
        return [src]
    if not src.is_dir():
        raise ValueError(f"{src}: no such file or folder")
    dbs = sorted(src.glob("*.db"))
    if not dbs:
        raise ValueError(f"{src}: no <base>_<suffix>.db file in this folder")
    return dbs


def _split_name(db: Path) -> tuple[str, str]:
    if "_" not in db.stem or db.stem.startswith("_") or db.stem.endswith("_"):
        raise ValueError(f"{db}: expected a file name <base>_<suffix>.db")
    base, suffix = db.stem.rsplit("_", 1)
    return base, suffix


def _variant_folders(db: Path, base: str, suffix: str, bases: list[str]) -> dict[str, Path]:
    """Variant name -> folder; a folder belongs to the longest ``base`` of ``bases`` it starts with."""
    out: dict[str, Path] = {}
    for d in sorted(p for p in db.parent.iterdir() if p.is_dir()):
        n = d.name
        if not (n.startswith(base) and n.endswith(suffix) and len(n) >= len(base) + len(suffix)):
            continue
        if any(len(b) > len(base) and n.startswith(b) for b in bases):
            continue
        name = n[len(base):len(n) - len(suffix)].strip("_-") or "default"
        if name in out:
            raise ValueError(f"{d}: variant {name!r} again (also {out[name]})")
        out[name] = d
    if not out:
        raise ValueError(f"{db}: no variant folder {base}<variant>{suffix}/ beside it")
    return out


def _variant_images(folder: Path, bw: int | None) -> dict[tuple[int, int], Path]:
    found: dict[int, dict[tuple[int, int], Path]] = {}
    for p in sorted(folder.iterdir()):
        m = _IMAGE.fullmatch(p.name)
        if m:
            found.setdefault(int(m.group(3)), {})[(int(m.group(1)), int(m.group(2)))] = p
    if bw is not None:
        if bw not in found:
            raise ValueError(f"{folder}: no cv_<x>_<y>_bw{bw}.pgm images (bw values here: {sorted(found)})")
        return found[bw]
    if len(found) > 1:
        raise ValueError(f"{folder}: images with several bw values {sorted(found)}; choose one with --bw")
    if not found:
        raise ValueError(f"{folder}: no cv_<x>_<y>_bw<bw>.pgm images")
    return next(iter(found.values()))


def read_moeller_db(src: Path, opts: ImportOptions) -> SourceDatabase:
    """Parse a ``moeller-db`` database: ``src`` is a ``.db`` file or a folder of them (one setting
    each). See the module docstring."""
    dbs = _db_files(Path(src))
    spacing = require(opts.spacing, "--spacing METRES", LAYOUT, "the layout stores grid indices only")
    yaw, heading = yaw_of(opts.yaw_deg)
    names = [_split_name(db) for db in dbs]
    if opts.setting is not None and len(dbs) > 1:
        raise ValueError(f"{src}: --setting names one setting, but there are {len(dbs)} .db files")
    geometry, settings, images = None, [], []
    for db, (base, suffix) in zip(dbs, names, strict=True):
        w, xmin, xmax, ymin, ymax, vert_res, horizon = parse_db_line(db)
        if geometry is None:
            geometry = (db, w, vert_res, horizon)
        elif (w, vert_res, horizon) != geometry[1:]:
            raise ValueError(f"{db}: w, vertRes, horizon {w, vert_res, horizon} differ from "
                             f"{geometry[0]} {geometry[1:]} (one image geometry per dataset)")
        setting = opts.setting or base
        folders = _variant_folders(db, base, suffix, [b for b, _ in names])
        for variant, folder in folders.items():
            files = _variant_images(folder, opts.bw)
            for (gx, gy), p in files.items():
                if not (xmin <= gx <= xmax and ymin <= gy <= ymax):
                    raise ValueError(f"{p}: grid position ({gx}, {gy}) outside the range "
                                     f"x {xmin}..{xmax}, y {ymin}..{ymax} of {db}")
            bw = int(_IMAGE.fullmatch(next(iter(files.values())).name).group(3))
            for gy in range(ymin, ymax + 1):
                for gx in range(xmin, xmax + 1):
                    if (gx, gy) not in files:
                        raise ValueError(f"{folder / f'cv_{gx}_{gy}_bw{bw}.pgm'}: file missing "
                                         f"(grid x {xmin}..{xmax}, y {ymin}..{ymax} in {db})")
                    ix, iy = gx - xmin, gy - ymin
                    images.append(SourceImage(files[(gx, gy)], setting, variant, ix, iy, heading,
                                              round(ix * spacing, 9), round(iy * spacing, 9), yaw))
        settings.append(SourceSetting(setting, spacing, xmax - xmin + 1, ymax - ymin + 1,
                                      (round(xmin * spacing, 9), round(ymin * spacing, 9)),
                                      tuple(VariantInfo(v, v) for v in folders)))
    assert geometry is not None
    clockwise = (opts.azimuth or "cw") == "cw"
    return SourceDatabase(LAYOUT, Path(src), settings, images, geometry[2], geometry[3], clockwise,
                          width=geometry[1], notes={"db_files": [db.name for db in dbs]})


# ------------------------------------------------------------------------------------ export
def _linear_rows(elev: np.ndarray, fmt: str) -> tuple[float, float]:
    """``(vertRes, horizon)`` of rows evenly spaced in elevation (``ValueError`` otherwise)."""
    vert_res = float(elev[0] - elev[-1]) / (elev.size - 1)
    horizon = float(elev[0]) / vert_res
    if np.max(np.abs(elev - (horizon - np.arange(elev.size)) * vert_res)) > 1e-9:
        raise ValueError(f"format {fmt!r}: rows are not evenly spaced in elevation; the moeller-db "
                         f"layout describes rows by vertRes and horizon only")
    return vert_res, horizon


def export_moeller_db(dataset: Path, out: Path, fmt: str | None = None, heading: int | None = None,
                      suffix: str = "unf", bw: int = 0) -> list[Path]:
    """Write the panonav dataset ``dataset`` in the ``moeller-db`` layout into the new folder ``out``.

    Args:
        dataset: a panonav dataset folder.
        out: the output folder (must not exist or be empty; appears complete or not at all).
        fmt: the panorama format to export (default: the dataset's only grey panorama format).
        heading: the nominal heading to export (default: the dataset's only one).
        suffix: the ``<suffix>`` of the file names; ``bw``: the ``bw<bw>`` file name part.

    Returns:
        The ``.db`` files written (one per setting).

    Raises:
        ValueError: what the layout cannot hold (colour, uneven rows, a triangle grid, a missing
            node, several headings or yaws), naming the dataset.
    """
    import cv2

    ds = GridDataset.open(dataset)
    grey = [f for f in ds.formats if f != "fisheye" and ds.panorama_format(f).channels == 1]
    if fmt is None:
        if len(grey) != 1:
            raise ValueError(f"{dataset}: choose the format to export with --format (grey panorama "
                             f"formats: {', '.join(grey) or 'none'})")
        fmt = grey[0]
    pf = ds.panorama_format(fmt)
    if pf.channels != 1:
        raise ValueError(f"{dataset}: format {fmt!r} is colour; moeller-db holds grey PGM images")
    vert_res, horizon = _linear_rows(pf.elevations, fmt)
    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9._-]*", suffix):
        raise ValueError(f"--suffix: expected letters, digits, '.', '_' or '-', got {suffix!r}")
    headings = sorted({int(h) for h in ds.index["heading"][ds.index["format"] == fmt]})
    if heading is None:
        if len(headings) != 1:
            raise ValueError(f"{dataset}: several headings {headings}; the layout holds one: choose "
                             f"it with --heading")
        heading = headings[0]
    written = []
    with staged_output(Path(out)) as stage:
        for setting in ds.settings:
            g = ds.grid(setting)
            if g["layout"] != "square":
                raise ValueError(f"{dataset}: setting {setting!r} has a {g['layout']} grid; moeller-db "
                                 f"grids are square")
            rows = ds.select(setting, fmt=fmt, heading=heading)
            yaws = np.unique(ds.index["yaw"][rows])
            if yaws.size > 1:
                raise ValueError(f"{dataset}: setting {setting!r}: images of heading {heading} have "
                                 f"{yaws.size} different yaws; moeller-db images share one orientation")
            nx, ny = int(g["nx"]), int(g["ny"])
            db = stage / f"{setting}_{suffix}.db"
            atomic_write_bytes(db, f"{pf.width} 0 {nx - 1} 0 {ny - 1} {vert_res!r} {horizon!r}\n".encode())
            written.append(Path(out) / db.name)
            for v in ds.variants(setting):
                have = {(int(ds.index["ix"][r]), int(ds.index["iy"][r])): int(r)
                        for r in rows if ds.index["variant"][r] == v.name}
                for iy in range(ny):
                    for ix in range(nx):
                        if (ix, iy) not in have:
                            raise ValueError(f"{dataset}: setting {setting!r}, variant {v.name!r}: no "
                                             f"image of node ({ix}, {iy}) at heading {heading}")
                        ok, buf = cv2.imencode(".pgm", mirror_azimuth(ds.image(have[(ix, iy)])))
                        if not ok:  # pragma: no cover - OpenCV failure
                            raise RuntimeError("PGM encoding failed")
                        name = f"{setting}{v.name}{suffix}/cv_{ix}_{iy}_bw{bw}.pgm"
                        atomic_write_bytes(stage / name, buf.tobytes())
    return written
