"""Precomputed ``cv2.remap`` maps from the five-face cube buffer to panoramas and fisheye images.

A map is computed once per (target, face size, fovy) and cached; a render is then one
``cv2.remap`` of the cube buffer. Targets:

- an unfolded panorama format (:class:`vpr.data.formats.PanoramaFormat`): row ``r`` at elevation
  ``fmt.elevations[r]``, column ``j`` at azimuth ``2*pi*j/w`` counter-clockwise from forward (+x);
- a fisheye image through a :class:`~sim.camera.models.CameraModel` (pixels outside the field of
  view map outside the buffer and come out black / zero).

Maps address the buffer exactly as ``mjr_readPixels`` returns it (row 0 = bottom), so the read
buffer is never flipped.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from sim.camera.models import CameraModel
from sim.render.cube_rig import DEFAULT_FOVY_DEG, face_pixel
from vpr.data.formats import PanoramaFormat

__all__ = ["RemapMap", "fisheye_directions", "build_map", "padded_format",
           "MapCache", "face_read_rects"]


@dataclass(frozen=True)
class RemapMap:
    """One precomputed map.

    Attributes:
        map1, map2: fixed-point maps for ``cv2.remap`` (``CV_16SC2`` and ``CV_16UC1``), ``[h, w]``.
        x, y: float32 ``[h, w]`` buffer coordinates (for nearest-neighbour lookups: depth, ids).
        shape: output ``(h, w)``.
    """

    map1: np.ndarray
    map2: np.ndarray
    x: np.ndarray
    y: np.ndarray
    shape: tuple[int, int]

    def remap(self, buffer: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Bilinear resample of ``buffer`` (``[S, 5S]`` or ``[S, 5S, c]``) to ``[h, w(, c)]``."""
        return cv2.remap(buffer, self.map1, self.map2, cv2.INTER_LINEAR, dst=out,
                         borderMode=cv2.BORDER_CONSTANT, borderValue=0)

    def remap_nearest(self, buffer: np.ndarray) -> np.ndarray:
        """Nearest-neighbour lookup (depth in metres, integer ids); outside = buffer's -1/0 rule."""
        h, w = buffer.shape[:2]
        xi = np.rint(self.x).astype(np.intp)
        yi = np.rint(self.y).astype(np.intp)
        ok = (xi >= 0) & (xi < w) & (yi >= 0) & (yi < h)
        out = np.zeros(self.shape, dtype=buffer.dtype)
        out[ok] = buffer[yi[ok], xi[ok]]
        return out


def face_read_rects(map1: np.ndarray, face_size: int) -> np.ndarray:
    """int64 ``[5, 4]``: per face ``k``, the rectangle ``(c0, c1, r0, r1)`` (half open, pixels
    within the face: columns ``c0 <= c < c1``, rows ``r0 <= r < r1`` counted from the bottom as in
    the buffer) that holds every buffer pixel a bilinear ``cv2.remap`` with the fixed-point map
    ``map1`` (``CV_16SC2`` ``[h, w, 2]``: the top-left tap; the taps are it and its right, upper
    and upper-right neighbours) reads from that face; all zeros for a face it reads nothing from.
    Taps outside the buffer read the border value, not a pixel."""
    s = int(face_size)
    xy = np.asarray(map1, dtype=np.int64).reshape(-1, 2)
    xs = np.concatenate([xy[:, 0], xy[:, 0] + 1, xy[:, 0], xy[:, 0] + 1])
    ys = np.concatenate([xy[:, 1], xy[:, 1], xy[:, 1] + 1, xy[:, 1] + 1])
    ok = (xs >= 0) & (xs < 5 * s) & (ys >= 0) & (ys < s)
    xs, ys = xs[ok], ys[ok]
    face = xs // s
    out = np.zeros((5, 4), dtype=np.int64)
    for k in range(5):
        sel = face == k
        if sel.any():
            col, row = xs[sel] - k * s, ys[sel]
            out[k] = col.min(), col.max() + 1, row.min(), row.max() + 1
    return out


def fisheye_directions(camera: CameraModel) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors ``[H, W, 3]`` (float64) of the fisheye pixels and bool ``[H, W]`` in-view mask."""
    w, h = camera.size
    u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    px = np.stack([u.ravel(), v.ravel()], axis=1)
    d = camera.unproject(px)
    valid = camera.in_fov(d) & np.all(np.isfinite(d), axis=1)
    return d.reshape(h, w, 3), valid.reshape(h, w)


def padded_format(fmt: PanoramaFormat, pad: int) -> PanoramaFormat:
    """``fmt`` with ``pad`` extra rows above and below (elevation step extrapolated, clipped to
    +-89.9 deg): render this, filter, then crop ``pad`` rows from each end."""
    if pad <= 0:
        return fmt
    e = fmt.elevations
    k = np.arange(pad, 0, -1)
    top = e[0] + (e[0] - e[1]) * k
    if top[0] >= np.deg2rad(89.95):  # near the zenith: squeeze the padding below 90 deg
        top = e[0] + (np.pi / 2 - e[0]) * k / (pad + 1)
    bottom = e[-1] - (e[-2] - e[-1]) * np.arange(1, pad + 1)
    bottom = np.maximum(bottom, -np.pi / 2 + (np.pi / 2 + e[-1]) * (1 - np.arange(1, pad + 1) / (pad + 1)))
    elev = np.concatenate([top, e, bottom])
    return fmt.with_height(elev, name=f"{fmt.name}-pad{pad}")


def build_map(directions: np.ndarray, face_size: int, fovy_deg: float = DEFAULT_FOVY_DEG,
              valid: np.ndarray | None = None) -> RemapMap:
    """Map from output pixel directions (float64 ``[h, w, 3]``) to the cube buffer."""
    h, w = directions.shape[:2]
    x, y, _ = face_pixel(directions.reshape(-1, 3), face_size, fovy_deg)
    x = x.reshape(h, w).astype(np.float32)
    y = y.reshape(h, w).astype(np.float32)
    if valid is not None:
        x[~valid] = -10.0
        y[~valid] = -10.0
    bad = ~(np.isfinite(x) & np.isfinite(y))
    x[bad] = -10.0
    y[bad] = -10.0
    map1, map2 = cv2.convertMaps(x, y, cv2.CV_16SC2)
    return RemapMap(map1, map2, x, y, (h, w))


class MapCache:
    """Maps keyed by target; one cache per renderer (face size and fovy fixed)."""

    def __init__(self, face_size: int, fovy_deg: float = DEFAULT_FOVY_DEG) -> None:
        self.face_size = int(face_size)
        self.fovy_deg = float(fovy_deg)
        self._maps: dict[tuple, RemapMap] = {}

    def panorama(self, fmt: PanoramaFormat, pad: int = 0) -> RemapMap:
        """Map for panorama format ``fmt`` with ``pad`` extra rows each end (for prefiltering)."""
        key = ("pano", fmt.name, fmt.width, fmt.elevations.tobytes(), pad)
        if key not in self._maps:
            dirs = padded_format(fmt, pad).directions()
            self._maps[key] = build_map(dirs, self.face_size, self.fovy_deg)
        return self._maps[key]

    def fisheye(self, camera: CameraModel) -> RemapMap:
        """Map for the raw fisheye image of ``camera``."""
        key = ("fisheye", repr(camera))
        if key not in self._maps:
            dirs, valid = fisheye_directions(camera)
            self._maps[key] = build_map(dirs, self.face_size, self.fovy_deg, valid)
        return self._maps[key]
