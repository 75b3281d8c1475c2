"""What every importer of a published panoramic database shares: options, the parsed source, checks.

An importer (one module per layout) reads the layout's text files and lists its images as
:class:`SourceImage` entries of a :class:`SourceDatabase`; it reads no pixels.
:func:`vpr.data.importers.convert.write_imported` then reads every image once, checks it and writes
the panonav dataset. Every error is a ``ValueError`` whose message starts with the file it is about.

Row elevations: row ``r`` of an imported image lies at elevation ``(horizon - r) * vert_res``
(radians; ``vert_res`` in radians per pixel row, ``horizon`` the row index of the horizon, row 0
the top row), from the layout's own files where it has them (``moeller-db``, ``tiltsearch``) or
from the command line (``--vert-res``, ``--horizon``).
"""

from __future__ import annotations

import csv
import math
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vpr.data.dataset import VariantInfo

__all__ = ["ImportOptions", "SourceImage", "SourceSetting", "SourceDatabase", "row_elevations",
           "read_image", "mirror_azimuth", "read_csv_table", "require", "yaw_of", "staged_output",
           "grid_extent", "check_new_output", "parse_int", "parse_float"]

AZIMUTHS = ("ccw", "cw")


@dataclass(frozen=True)
class ImportOptions:
    """Command-line choices of an import (``None``: the layout's own value, or required).

    Attributes:
        spacing: metres between neighbouring grid nodes (layouts that store grid indices only).
        yaw_deg: orientation of every image, degrees counter-clockwise from the world x axis
            (layouts without a per-image heading: ``moeller-db``, ``vardy``).
        vert_res: radians per pixel row (layouts without it in their files).
        horizon: row index of the horizon (row 0 = top row; may be fractional).
        setting: setting name (default: from the source's names).
        split: the settings' split (``test`` by default: ``offermann-vpr`` evaluates it).
        azimuth: ``"ccw"`` or ``"cw"``: the direction in which the source images' azimuth
            increases (default: ``cw`` for ``moeller-db``, ``ccw`` otherwise); ``cw`` images are
            mirrored into panonav's counter-clockwise convention (column 0 stays forward).
        bw: ``moeller-db``: the ``bw<bw>`` images to take when a folder holds several.
        poses: ``folder``: the CSV of poses (default ``SRC/poses.csv``).
        name: the dataset name (default: the output folder's name).
    """

    spacing: float | None = None
    yaw_deg: float = 0.0
    vert_res: float | None = None
    horizon: float | None = None
    setting: str | None = None
    split: str = "test"
    azimuth: str | None = None
    bw: int | None = None
    poses: Path | None = None
    name: str | None = None

    def __post_init__(self) -> None:
        if self.spacing is not None and not (math.isfinite(self.spacing) and self.spacing > 0):
            raise ValueError(f"--spacing: expected metres > 0, got {self.spacing!r}")
        if self.vert_res is not None and not (math.isfinite(self.vert_res) and self.vert_res > 0):
            raise ValueError(f"--vert-res: expected radians per row > 0, got {self.vert_res!r}")
        if self.azimuth is not None and self.azimuth not in AZIMUTHS:
            raise ValueError(f"--azimuth: expected one of {AZIMUTHS}, got {self.azimuth!r}")
        if self.split not in ("training", "validation", "test"):
            raise ValueError(f"--split: expected training, validation or test, got {self.split!r}")


@dataclass(frozen=True)
class SourceImage:
    """One image of the source: its file and pose (metres relative to node (0, 0), radians)."""

    path: Path
    setting: str
    variant: str
    ix: int
    iy: int
    heading: int
    x: float
    y: float
    yaw: float
    tilt_x: float = 0.0
    tilt_y: float = 0.0

    @property
    def key(self) -> tuple[str, str, int, int, int]:
        return (self.setting, self.variant, self.ix, self.iy, self.heading)


@dataclass(frozen=True)
class SourceSetting:
    """A setting of the source: square grid of ``nx`` x ``ny`` nodes, ``spacing`` metres apart,
    node (0, 0) at world ``origin`` (metres); its variants in order."""

    name: str
    spacing: float
    nx: int
    ny: int
    origin: tuple[float, float]
    variants: tuple[VariantInfo, ...]


@dataclass
class SourceDatabase:
    """A parsed source database (no pixels read yet).

    Attributes:
        layout: the layout name.
        source: the path the user gave.
        settings: the settings in order.
        images: every image.
        vert_res, horizon: the row geometry (see the module docstring).
        clockwise: the images' azimuth increases clockwise (mirrored on import).
        width, height: the image size the layout's files state (checked), or ``None``.
        notes: layout-specific facts recorded in ``metadata.json`` (``source.notes``).
    """

    layout: str
    source: Path
    settings: list[SourceSetting]
    images: list[SourceImage]
    vert_res: float
    horizon: float
    clockwise: bool
    width: int | None = None
    height: int | None = None
    notes: dict[str, object] = field(default_factory=dict)

    def check(self) -> None:
        """Every image of a known setting and variant, inside its grid, and no two on one key."""
        if not self.images:
            raise ValueError(f"{self.source}: no images found")
        known = {s.name: {v.name for v in s.variants} for s in self.settings}
        grids = {s.name: s for s in self.settings}
        seen: dict[tuple, Path] = {}
        for im in self.images:
            if im.variant not in known.get(im.setting, ()):  # pragma: no cover - importer bug
                raise ValueError(f"{im.path}: variant {im.variant!r} of setting {im.setting!r} not listed")
            g = grids[im.setting]
            if not (0 <= im.ix < g.nx and 0 <= im.iy < g.ny):
                raise ValueError(f"{im.path}: grid node ({im.ix}, {im.iy}) outside the {g.nx} x {g.ny} grid")
            if im.key in seen:
                raise ValueError(f"{im.path}: same setting, variant, node and heading as {seen[im.key]}")
            seen[im.key] = im.path


def grid_extent(nodes: list[tuple[int, int]]) -> tuple[int, int, int, int]:
    """``(xmin, ymin, nx, ny)`` of integer grid positions ``[(x, y), ...]`` (non-empty)."""
    xs, ys = [n[0] for n in nodes], [n[1] for n in nodes]
    return min(xs), min(ys), max(xs) - min(xs) + 1, max(ys) - min(ys) + 1


def parse_int(text: str, what: str, source: str) -> int:
    """An integer field (``"3"``, ``"3.0"``) or a ``ValueError`` naming ``source`` and ``what``."""
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{source}: {what}: expected an integer, got {text!r}") from None
    if not value.is_integer():
        raise ValueError(f"{source}: {what}: expected an integer grid position, got {text!r}")
    return int(value)


def parse_float(text: str, what: str, source: str) -> float:
    """A finite real field or a ``ValueError`` naming ``source`` and ``what``."""
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{source}: {what}: expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"{source}: {what}: expected a finite number, got {text!r}")
    return value


def require(value: float | None, option: str, layout: str, why: str) -> float:
    """``value`` if given, else a ``ValueError`` asking for the command-line ``option``."""
    if value is None:
        raise ValueError(f"{layout}: {option} is required ({why})")
    return value


def yaw_of(deg: float) -> tuple[float, int]:
    """Degrees counter-clockwise -> (yaw radians in ``[0, 2*pi)``, nominal heading in whole degrees)."""
    yaw = math.fmod(math.radians(deg), 2.0 * math.pi)
    if yaw < 0:
        yaw += 2.0 * math.pi
    return yaw, int(round(deg)) % 360


def row_elevations(vert_res: float, horizon: float, height: int, source: str) -> np.ndarray:
    """float64 ``[height]``: elevation of each row, ``(horizon - r) * vert_res`` radians.

    Raises:
        ValueError: ``vert_res <= 0`` or a row at or beyond +-90 degrees (names ``source``).
    """
    if not (math.isfinite(vert_res) and vert_res > 0 and math.isfinite(horizon)):
        raise ValueError(f"{source}: vertical resolution must be > 0 rad/row and the horizon finite, "
                         f"got vertRes={vert_res!r}, horizon={horizon!r}")
    elev = (horizon - np.arange(height, dtype=np.float64)) * vert_res
    if np.any(np.abs(elev) >= np.pi / 2):
        raise ValueError(f"{source}: vertRes={vert_res!r} rad/row and horizon={horizon!r} put rows of a "
                         f"{height}-row image at {np.degrees(elev[0]):.1f} .. {np.degrees(elev[-1]):.1f} "
                         f"deg, outside (-90, 90): vertRes must be in radians per row")
    return elev


def read_image(path: Path) -> np.ndarray:
    """Read a source image (PGM, PNG, JPEG): uint8/uint16 ``[h, w]`` grey or ``[h, w, 3]`` RGB.

    Raises:
        ValueError: missing, unreadable or of an unsupported kind (names the file).
    """
    import cv2

    if not path.is_file():
        raise ValueError(f"{path}: file missing")
    img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if img is None or img.size == 0:
        raise ValueError(f"{path}: not a readable image (corrupt or truncated?)")
    if img.dtype not in (np.uint8, np.uint16):
        raise ValueError(f"{path}: expected 8- or 16-bit pixels, got {img.dtype}")
    if img.ndim == 3:
        if img.shape[2] != 3:
            raise ValueError(f"{path}: expected grey or RGB, got {img.shape[2]} channels")
        img = cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
    return img


def mirror_azimuth(image: np.ndarray) -> np.ndarray:
    """Mirror ``[h, w(, c)]`` columns: column ``j`` <- column ``(-j) mod w`` (column 0 stays).

    Turns an image whose azimuth increases clockwise into panonav's counter-clockwise convention
    and back (it is its own inverse).
    """
    w = image.shape[1]
    return np.ascontiguousarray(image[:, (-np.arange(w)) % w])


def read_csv_table(path: Path, required: tuple[str, ...], optional: tuple[str, ...] = ()
                   ) -> list[dict[str, str]]:
    """Rows of a CSV file with a header row (blanks after the commas are skipped).

    Raises:
        ValueError: missing file, a missing required column, or a row with another number of
            fields than the header (names the file and line).
    """
    if not path.is_file():
        raise ValueError(f"{path}: file missing")
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f, skipinitialspace=True))
    if not rows:
        raise ValueError(f"{path}: empty file (expected a header row: {', '.join(required)})")
    header = [h.strip() for h in rows[0]]
    missing = [c for c in required if c not in header]
    if missing:
        raise ValueError(f"{path}: missing column(s) {', '.join(repr(c) for c in missing)}; "
                         f"expected columns: {', '.join(required)}")
    unknown = [c for c in header if c not in required and c not in optional]
    if unknown:
        raise ValueError(f"{path}: unknown column(s) {unknown}; valid: {', '.join(required + optional)}")
    out = []
    for n, r in enumerate(rows[1:], start=2):
        if not r or all(not c.strip() for c in r):
            continue
        if len(r) != len(header):
            raise ValueError(f"{path}: line {n}: {len(r)} fields, the header has {len(header)}")
        out.append({h: c.strip() for h, c in zip(header, r, strict=True)})
    return out


def check_new_output(out: Path) -> None:
    """``ValueError`` unless ``out`` is absent or an empty folder (nothing is overwritten)."""
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ValueError(f"{out}: exists and is not an empty folder (refusing to overwrite)")


@contextmanager
def staged_output(out: Path) -> Iterator[Path]:
    """Write a new folder ``out`` completely or not at all.

    Yields a fresh staging folder beside ``out``; when the block ends without an error it is
    renamed to ``out`` in one step, on an error it is deleted. ``out`` must not exist or be empty.
    """
    out = Path(out)
    check_new_output(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(stage, 0o777 & ~umask)  # mkdtemp makes it private; the dataset is an ordinary folder
    try:
        yield stage
        os.replace(stage, out)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
