"""The BoB robotics / ant-world grid database layout.

``SRC/database_metadata.yaml`` is an OpenCV FileStorage file: its first line ``%YAML:1.0`` is not
YAML 1.1 and is skipped, the rest is read as YAML (``!!opencv-matrix`` nodes become mappings).
Used from it, when present: ``metadata.grid.separationMM`` (x and y node spacing, millimetres;
``--spacing`` overrides) and ``metadata.camera.resolution`` (``[width, height]``, checked against
the images).

``SRC/database_entries.csv`` has the columns ``X [mm], Y [mm], Z [mm], Heading [degrees],
Filename, Grid X, Grid Y, Grid Z`` (a space after each comma), one row per image: the position
in millimetres, the heading in degrees (taken as counter-clockwise), the image file relative to
``SRC`` and the integer grid node. One ``Grid Z`` plane per database. The node spacing comes from
the YAML or ``--spacing``; positions are kept as measured (metres relative to node (0, 0), whose
world position, the setting's origin, is taken from the first row). One variant ``default``;
``--vert-res`` and ``--horizon`` give the row geometry.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import yaml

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

__all__ = ["read_bob_grid", "CSV_COLUMNS", "read_opencv_yaml"]

LAYOUT = "bob-grid"
CSV_COLUMNS = ("X [mm]", "Y [mm]", "Z [mm]", "Heading [degrees]", "Filename", "Grid X", "Grid Y",
               "Grid Z")


class _OpenCVLoader(yaml.SafeLoader):
    """Safe YAML loader that reads OpenCV's ``!!opencv-matrix`` (and similar) nodes as mappings."""


def _opencv_node(loader: yaml.SafeLoader, suffix: str, node: yaml.Node) -> Any:
    return loader.construct_mapping(node, deep=True) if isinstance(node, yaml.MappingNode) else None


_OpenCVLoader.add_multi_constructor("tag:yaml.org,2002:opencv-", _opencv_node)


def read_opencv_yaml(path: Path) -> dict[str, Any]:
    """Parse an OpenCV FileStorage YAML file (first line ``%YAML:1.0`` skipped) into a dict.

    Raises:
        ValueError: missing file, no ``%YAML`` first line, malformed YAML or not a mapping.
    """
    if not path.is_file():
        raise ValueError(f"{path}: file missing")
    lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    if not lines or not lines[0].startswith("%YAML"):
        raise ValueError(f"{path}: expected the OpenCV first line '%YAML:1.0', got "
                         f"{(lines[0] if lines else '')!r}")
    try:
        doc = yaml.load("\n".join(lines[1:]), Loader=_OpenCVLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as err:
        raise ValueError(f"{path}: malformed YAML: {err}") from None
    if not isinstance(doc, dict):
        raise ValueError(f"{path}: expected a YAML mapping, got {type(doc).__name__}")
    return doc


def _meta_spacing(meta: dict[str, Any], path: Path) -> float | None:
    sep = ((meta.get("metadata") or {}).get("grid") or {}).get("separationMM")
    if sep is None:
        return None
    try:
        sx, sy = float(sep[0]), float(sep[1])
    except (TypeError, ValueError, IndexError, KeyError):
        raise ValueError(f"{path}: metadata.grid.separationMM: expected [x, y, z] millimetres, "
                         f"got {sep!r}") from None
    if not (sx > 0 and math.isclose(sx, sy)):
        raise ValueError(f"{path}: metadata.grid.separationMM {sep!r}: expected equal x and y spacing "
                         f"> 0 (panonav grids are square); give --spacing to override")
    return sx / 1000.0


def _resolution(meta: dict[str, Any], path: Path) -> tuple[int, int] | None:
    res = ((meta.get("metadata") or {}).get("camera") or {}).get("resolution")
    if res is None:
        return None
    try:
        return int(res[0]), int(res[1])
    except (TypeError, ValueError, IndexError, KeyError):
        raise ValueError(f"{path}: metadata.camera.resolution: expected [width, height], "
                         f"got {res!r}") from None


def read_bob_grid(src: Path, opts: ImportOptions) -> SourceDatabase:
    """Parse a ``bob-grid`` database folder (see the module docstring)."""
    src = Path(src)
    if not src.is_dir():
        raise ValueError(f"{src}: no such folder")
    yml, table = src / "database_metadata.yaml", src / "database_entries.csv"
    meta = read_opencv_yaml(yml)
    rows = read_csv_table(table, CSV_COLUMNS)
    if not rows:
        raise ValueError(f"{table}: no image rows")
    spacing = opts.spacing or _meta_spacing(meta, yml)
    spacing = require(spacing, "--spacing METRES", LAYOUT, f"{yml.name} has no metadata.grid.separationMM")
    vert_res = require(opts.vert_res, "--vert-res RAD_PER_ROW", LAYOUT, "the layout has no row geometry")
    horizon = require(opts.horizon, "--horizon ROW", LAYOUT, "the layout has no row geometry")
    parsed = []
    for n, r in enumerate(rows, start=2):
        where = f"{table}: line {n}"
        xyz = [parse_float(r[c], c, where) / 1000.0 for c in CSV_COLUMNS[:3]]
        hdg = parse_float(r["Heading [degrees]"], "Heading [degrees]", where)
        g = [parse_int(r[c], c, where) for c in CSV_COLUMNS[5:]]
        if not r["Filename"]:
            raise ValueError(f"{where}: empty Filename")
        parsed.append((src / r["Filename"], xyz, hdg, g))
    planes = sorted({p[3][2] for p in parsed})
    if len(planes) > 1:
        raise ValueError(f"{table}: several Grid Z planes {planes}; panonav grids are planar")
    xmin, ymin, nx, ny = grid_extent([(p[3][0], p[3][1]) for p in parsed])
    _, (x0, y0, _), _, (gx0, gy0, _) = parsed[0]
    origin = (round(x0 - (gx0 - xmin) * spacing, 9), round(y0 - (gy0 - ymin) * spacing, 9))
    setting = opts.setting or src.name
    images = []
    for path, (x, y, _), hdg, (gx, gy, _) in parsed:
        yaw, heading = yaw_of(hdg)
        images.append(SourceImage(path, setting, "default", gx - xmin, gy - ymin, heading,
                                  round(x - origin[0], 9), round(y - origin[1], 9), yaw))
    s = SourceSetting(setting, spacing, nx, ny, origin, (VariantInfo("default", "default"),))
    res = _resolution(meta, yml)
    return SourceDatabase(LAYOUT, src, [s], images, vert_res, horizon, (opts.azimuth or "ccw") == "cw",
                          width=res[0] if res else None, height=res[1] if res else None,
                          notes={"grid_z": planes[0], "camera_resolution": list(res) if res else None})
