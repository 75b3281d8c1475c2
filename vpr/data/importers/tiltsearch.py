"""The TiltSearch database layout: ``<name>.pgm`` with ``<name>.txt`` beside it.

Each ``.txt`` holds one line (an optional header line starting with ``filename`` is skipped)::

    filename pos_X pos_Y delta_X delta_Y delta_R verticalResolution horizon

read as: ``filename`` = the image's file name (must be ``<name>.pgm``); ``pos_X pos_Y`` = the
integer grid position; ``delta_X delta_Y`` = the camera tilt about the x and y axes, degrees;
``delta_R`` = the heading, degrees counter-clockwise; ``verticalResolution`` = radians per pixel
row and ``horizon`` = the horizon's row index (row 0 at the top), the same for every image.

Variants by tilt: images with ``delta_X = delta_Y = 0`` form the variant ``upright``, every other
tilt its own variant ``tilt-x<dx>-y<dy>`` (tilt recorded in degrees), all with illumination
``default`` -- so paper 000's ``tilt<a>-constant`` subsets come out of ``offermann-vpr``. Grid:
``ix = pos_X - min``, ``iy = pos_Y - min`` at ``(ix, iy) * --spacing`` metres. Azimuth is taken as
counter-clockwise (``--azimuth cw`` mirrors).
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
    require,
    yaw_of,
)

__all__ = ["read_tiltsearch", "TXT_FIELDS"]

LAYOUT = "tiltsearch"
TXT_FIELDS = ("filename", "pos_X", "pos_Y", "delta_X", "delta_Y", "delta_R", "verticalResolution",
              "horizon")


def _read_txt(txt: Path) -> dict[str, str]:
    try:
        lines = [ln.split() for ln in txt.read_text(encoding="utf-8").splitlines() if ln.strip()]
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"{txt}: cannot read: {err}") from None
    if lines and lines[0][0] == "filename":
        lines = lines[1:]
    if len(lines) != 1 or len(lines[0]) != len(TXT_FIELDS):
        got = " | ".join(" ".join(ln) for ln in lines) or "nothing"
        raise ValueError(f"{txt}: expected one line '{' '.join(TXT_FIELDS)}' ({len(TXT_FIELDS)} fields), "
                         f"got {got!r}")
    return dict(zip(TXT_FIELDS, lines[0], strict=True))


def _variant(dx: float, dy: float) -> VariantInfo:
    if dx == 0 and dy == 0:
        return VariantInfo("upright", "default")
    return VariantInfo(f"tilt-x{dx:g}-y{dy:g}", "default", tilt_x_deg=dx, tilt_y_deg=dy)


def read_tiltsearch(src: Path, opts: ImportOptions) -> SourceDatabase:
    """Parse a ``tiltsearch`` database folder (see the module docstring)."""
    src = Path(src)
    if not src.is_dir():
        raise ValueError(f"{src}: no such folder")
    spacing = require(opts.spacing, "--spacing METRES", LAYOUT, "pos_X / pos_Y are grid indices")
    pgms = {p.stem: p for p in sorted(src.glob("*.pgm"))}
    txts = {p.stem: p for p in sorted(src.glob("*.txt"))}
    for stem in sorted(set(pgms) ^ set(txts)):
        have = pgms.get(stem) or txts[stem]
        want = src / f"{stem}{'.txt' if stem in pgms else '.pgm'}"
        raise ValueError(f"{want}: file missing (its partner {have.name} is there)")
    if not pgms:
        raise ValueError(f"{src}: no <name>.pgm + <name>.txt pairs")
    entries, geometry, variants = [], None, {}
    for stem, pgm in pgms.items():
        txt = txts[stem]
        f = _read_txt(txt)
        if f["filename"] != pgm.name:
            raise ValueError(f"{txt}: filename {f['filename']!r} is not {pgm.name!r}")
        gx, gy = (parse_int(f[k], k, str(txt)) for k in ("pos_X", "pos_Y"))
        dx, dy, dr, vres, hor = (parse_float(f[k], k, str(txt)) for k in
                                 ("delta_X", "delta_Y", "delta_R", "verticalResolution", "horizon"))
        if geometry is None:
            geometry = (txt, vres, hor)
        elif (vres, hor) != geometry[1:]:
            raise ValueError(f"{txt}: verticalResolution, horizon ({vres!r}, {hor!r}) differ from "
                             f"{geometry[0]} {geometry[1:]} (one image geometry per dataset)")
        v = _variant(dx, dy)
        variants.setdefault(v.name, v)
        entries.append((pgm, v.name, gx, gy, dr, math.radians(dx), math.radians(dy)))
    assert geometry is not None
    setting = opts.setting or src.name
    xmin, ymin, nx, ny = grid_extent([(e[2], e[3]) for e in entries])
    images = []
    for pgm, variant, gx, gy, dr, tx, ty in entries:
        yaw, heading = yaw_of(dr)
        ix, iy = gx - xmin, gy - ymin
        images.append(SourceImage(pgm, setting, variant, ix, iy, heading, round(ix * spacing, 9),
                                  round(iy * spacing, 9), yaw, tx, ty))
    order = sorted(variants, key=lambda n: (n != "upright", n))
    s = SourceSetting(setting, spacing, nx, ny, (round(xmin * spacing, 9), round(ymin * spacing, 9)),
                      tuple(variants[n] for n in order))
    return SourceDatabase(LAYOUT, src, [s], images, geometry[1], geometry[2],
                          (opts.azimuth or "ccw") == "cw")
