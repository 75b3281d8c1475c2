"""Tilt compensation of panoramas: resample a view taken by a tilted camera as the upright view.

A robot standing on a rug's edge, a ramp or a bump tilts by a few degrees; the panorama its camera
takes is then rotated against the upright one, and an image distance (MinWarping, the Visual
Compass) between two views with different tilts stays high even at the same place. With the
direction of world up in the camera frame (what an accelerometer at rest measures) the view is
resampled onto the upright panorama grid: upright pixel direction ``u`` (azimuth of its column,
elevation of its row, DESIGN.md "Conventions") looks up the tilted image at ``Q u``, ``Q`` the
smallest rotation taking ``+z`` to the measured up vector. Only the tilt is undone; the yaw about
the vertical stays (the smallest rotation adds none), so MinWarping's ``psi`` keeps its meaning.
Upright pixels whose tilted direction lies outside the format's rows (below its lowest or above
its highest row) repeat the nearest row.

Example:
    >>> import numpy as np
    >>> lev = Leveller("pano288")
    >>> img = np.random.default_rng(0).integers(0, 255, (48, 288), dtype=np.uint8)
    >>> bool(np.array_equal(lev.level(img, (0.0, 0.0, 1.0)), img))
    True
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import cv2
import numpy as np

from vpr.data.formats import PanoramaFormat, get_format

__all__ = ["Leveller", "tilt_rotation"]

#: upright vectors further than this from +z (rad) are rejected: no robot on the floor tilts so far
MAX_TILT = math.radians(30.0)


def tilt_rotation(up: Sequence[float] | np.ndarray) -> np.ndarray:
    """The smallest rotation ``Q`` (float64 ``[3, 3]``) with ``Q @ (0, 0, 1) = up / |up|``.

    Args:
        up: world up in the camera frame (x forward, y left, z up), any non-zero length.

    Raises:
        ValueError: not three finite numbers, zero length, or tilted more than 30 degrees.
    """
    u = np.asarray(up, dtype=np.float64).ravel()
    if u.shape != (3,) or not np.all(np.isfinite(u)) or np.linalg.norm(u) == 0:
        raise ValueError("up: expected three finite numbers (world up in the camera frame), not all "
                         f"zero, got {up!r}")
    u = u / np.linalg.norm(u)
    tilt = math.acos(min(1.0, float(u[2])))
    if tilt > MAX_TILT:
        raise ValueError(f"up {u.tolist()}: tilted {math.degrees(tilt):.1f} deg, "
                         f"expected at most {math.degrees(MAX_TILT):.0f} deg")
    axis = np.array([-u[1], u[0], 0.0])  # (0, 0, 1) x u
    s, c = float(np.linalg.norm(axis)), float(u[2])
    if s < 1e-12:
        return np.eye(3)
    k = axis / s
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + s * kx + (1.0 - c) * kx @ kx


class Leveller:
    """Tilt compensation for panoramas of one format (see the module docstring).

    Args:
        fmt: a format name of :mod:`vpr.data.formats` or a :class:`PanoramaFormat`.
    """

    def __init__(self, fmt: str | PanoramaFormat) -> None:
        self.fmt = get_format(fmt) if isinstance(fmt, str) else fmt
        #: float64 ``[h, w, 3]`` unit direction of every upright pixel (camera frame)
        self._dirs = self.fmt.directions()
        self._pad = self.fmt.width // 4

    def maps(self, up: Sequence[float] | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``cv2.remap`` maps (float32 ``[h, w]`` columns, rows) of the upright grid into the image
        padded by ``width // 4`` wrapped columns on each side."""
        return self._maps(tilt_rotation(up))

    def _maps(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`maps` of the rotation ``q`` (float64 ``[3, 3]``, :func:`tilt_rotation`)."""
        d = self._dirs @ q.T
        el = np.arcsin(np.clip(d[..., 2], -1.0, 1.0))
        az = np.mod(np.arctan2(d[..., 1], d[..., 0]), 2.0 * math.pi)
        h, w = self.fmt.height, self.fmt.width
        rows = np.interp(-el, -self.fmt.elevations, np.arange(h, dtype=np.float64))
        cols = az * (w / (2.0 * math.pi)) + self._pad
        return cols.astype(np.float32), rows.astype(np.float32)

    def level(self, image: np.ndarray, up: Sequence[float] | np.ndarray) -> np.ndarray:
        """The upright view of ``image`` (``[h, w]`` or ``[h, w, c]`` of the format, uint8 or float32;
        the same shape and dtype back) taken with world up at ``up`` in the camera frame.

        Raises:
            ValueError: an image that is not of the format's size, or a bad ``up``.
        """
        img = np.asarray(image)
        h, w = self.fmt.height, self.fmt.width
        if img.ndim not in (2, 3) or img.shape[:2] != (h, w):
            raise ValueError(f"image: expected a {self.fmt.name} panorama of {h} x {w} pixels, "
                             f"got shape {img.shape}")
        q = tilt_rotation(up)  # checks up
        if np.array_equal(q, np.eye(3)):  # upright: nothing to resample
            return img.copy()
        cols, rows = self._maps(q)
        p = self._pad
        padded = np.concatenate([img[:, -p:], img, img[:, :p]], axis=1)
        out = cv2.remap(padded, cols, rows, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        return out.reshape(img.shape)
