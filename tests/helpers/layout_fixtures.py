"""Small databases in the published layouts, written from analytic panoramas (vpr.holistic.synthetic).

Each writer renders a few panoramas of a landmark scene in a non-built-in geometry (96 x 24 grey,
3 degrees per row, horizon at row 20) and writes them with the layout's exact names and file
types. It returns the expected import: ``{(setting, variant, ix, iy, heading): (pose, pixels)}``
with ``pose = (x, y, yaw, tilt_x, tilt_y)`` and the panorama in panonav's counter-clockwise
convention, so a test compares what the importer gives back.
"""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np

from vpr.data.formats import PanoramaFormat
from vpr.holistic.synthetic import random_scene, render

VERT_RES = math.radians(3.0)
HORIZON = 20.0
FMT = PanoramaFormat("fixture", 96, 1, (HORIZON - np.arange(24)) * VERT_RES)
SPACING = 0.1
SCENE = random_scene(seed=5, distance=(1.0, 2.0))

Expected = dict[tuple[str, str, int, int, int], tuple[tuple[float, ...], np.ndarray]]


def pano(x: float, y: float, yaw: float, bright: float = 1.0) -> np.ndarray:
    """uint8 ``[24, 96]`` panorama of the fixture scene at ``(x, y, yaw)`` (counter-clockwise)."""
    img = render(SCENE, x - 0.1, y - 0.1, yaw, fmt=FMT, supersample=1).astype(np.float64)
    return np.clip(np.rint(img * bright), 0, 255).astype(np.uint8)


def clockwise(img: np.ndarray) -> np.ndarray:
    """The same panorama with azimuth increasing clockwise: column j shows ccw column -j mod w."""
    return img[:, (-np.arange(img.shape[1])) % img.shape[1]].copy()


def write_moeller(root: Path, base: str = "lab", suffix: str = "unf", nx: int = 3, ny: int = 2,
                  xmin: int = 2, ymin: int = 5) -> Expected:
    """``<base>_<suffix>.db`` + folders ``<base>day<suffix>``, ``<base>night<suffix>`` of clockwise PGMs."""
    root.mkdir(parents=True, exist_ok=True)
    (root / f"{base}_{suffix}.db").write_text(
        f"{FMT.width} {xmin} {xmin + nx - 1} {ymin} {ymin + ny - 1} {VERT_RES!r} {HORIZON!r}\n")
    out: Expected = {}
    for variant, bright in (("day", 1.0), ("night", 0.4)):
        folder = root / f"{base}{variant}{suffix}"
        folder.mkdir()
        for iy in range(ny):
            for ix in range(nx):
                img = pano(ix * SPACING, iy * SPACING, 0.0, bright)
                cv2.imwrite(str(folder / f"cv_{xmin + ix}_{ymin + iy}_bw3.pgm"), clockwise(img))
                out[(base, variant, ix, iy, 0)] = ((round(ix * SPACING, 9), round(iy * SPACING, 9),
                                                    0.0, 0.0, 0.0), img)
    return out


def write_vardy(root: Path, yaw_deg: float = 90.0) -> Expected:
    """Sub-folders ``arboreal`` and ``original`` of ``<i>_<j>.pgm`` (i 1..3, j 0..1), one node missing."""
    out: Expected = {}
    yaw = math.radians(yaw_deg)
    for variant, bright in (("arboreal", 0.7), ("original", 1.0)):
        (root / variant).mkdir(parents=True)
        for j in range(2):
            for i in range(1, 4):
                if (variant, i, j) == ("arboreal", 3, 1):
                    continue  # Vardy's grids may miss nodes
                img = pano((i - 1) * SPACING, j * SPACING, yaw, bright)
                cv2.imwrite(str(root / variant / f"{i}_{j}.pgm"), img)
                out[(root.name, variant, i - 1, j, int(yaw_deg))] = (
                    (round((i - 1) * SPACING, 9), round(j * SPACING, 9), yaw, 0.0, 0.0), img)
    return out


def write_tiltsearch(root: Path) -> Expected:
    """``<name>.pgm`` + ``<name>.txt`` pairs: four upright images and two tilted by 5 deg about x."""
    root.mkdir(parents=True)
    out: Expected = {}
    shots = [(0, 0, 0.0, 0.0), (1, 0, 0.0, 0.0), (0, 1, 0.0, 0.0), (1, 1, 0.0, 0.0),
             (0, 0, 5.0, 90.0), (1, 1, 5.0, 90.0)]
    for k, (gx, gy, dx, dr) in enumerate(shots):
        name = f"img{k:03d}"
        yaw = math.radians(dr)
        img = pano(gx * SPACING, gy * SPACING, yaw)
        cv2.imwrite(str(root / f"{name}.pgm"), img)
        (root / f"{name}.txt").write_text(
            "filename pos_X pos_Y delta_X delta_Y delta_R verticalResolution horizon\n"
            f"{name}.pgm {gx + 4} {gy + 7} {dx:g} 0 {dr:g} {VERT_RES!r} {HORIZON!r}\n")
        variant = "upright" if dx == 0 else "tilt-x5-y0"
        out[(root.name, variant, gx, gy, int(dr))] = (
            (round(gx * SPACING, 9), round(gy * SPACING, 9), yaw, math.radians(dx), 0.0), img)
    return out


YAML = """%YAML:1.0
---
metadata:
   camera:
      name: "fixture"
      resolution: [ 96, 24 ]
      isPanoramic: 1
   needsUnwrapping: 0
   isGreyscale: 1
   type: grid
   grid:
      beginAtMM: [ 1500., 2500., 0. ]
      separationMM: [ 100., 100., 0. ]
      size: [ 3, 2, 1 ]
   calibration: !!opencv-matrix
      rows: 1
      cols: 2
      dt: d
      data: [ 1., 2. ]
"""


def write_bob(root: Path) -> Expected:
    """``database_metadata.yaml`` (OpenCV header) + ``database_entries.csv`` (", " separated) + PNGs."""
    root.mkdir(parents=True)
    (root / "database_metadata.yaml").write_text(YAML)
    lines = ["X [mm], Y [mm], Z [mm], Heading [degrees], Filename, Grid X, Grid Y, Grid Z"]
    out: Expected = {}
    for gy in range(2):
        for gx in range(3):
            heading = 45.0 * (gx + gy)
            img = pano(gx * SPACING, gy * SPACING, math.radians(heading))
            name = f"image_{gx:03d}_{gy:03d}.png"
            cv2.imwrite(str(root / name), img)
            lines.append(f"{1500 + 100 * gx}, {2500 + 100 * gy}, 0, {heading:g}, {name}, {gx}, {gy}, 0")
            out[(root.name, "default", gx, gy, int(heading))] = (
                (round(gx * SPACING, 9), round(gy * SPACING, 9), math.radians(heading), 0.0, 0.0), img)
    (root / "database_entries.csv").write_text("\n".join(lines) + "\n")
    return out


def write_folder(root: Path) -> Expected:
    """PNGs in a sub-folder plus ``poses.csv`` (rows in a shuffled order, two variants, grid from 1)."""
    (root / "shots").mkdir(parents=True)
    rows, out = [], {}
    for variant, bright in (("bright", 1.0), ("dim", 0.5)):
        for iy in range(2):
            for ix in range(2):
                yaw_deg = 30.0 * ix
                x, y = ix * SPACING + 0.01, iy * SPACING  # measured, off the nominal node
                img = pano(x, y, math.radians(yaw_deg), bright)
                name = f"shots/{variant}-{ix}{iy}.png"
                cv2.imwrite(str(root / name), img)
                rows.append(f"{name}, {ix + 1}, {iy + 1}, {x + SPACING!r}, {y + SPACING!r}, {yaw_deg:g}, "
                            f"{variant}")
                out[("room", variant, ix, iy, int(yaw_deg))] = (
                    (round(x, 9), round(y, 9), math.radians(yaw_deg), 0.0, 0.0), img)
    rows = rows[::-1]
    (root / "poses.csv").write_text("file, ix, iy, x, y, yaw_deg, variant\n" + "\n".join(rows) + "\n")
    return out
