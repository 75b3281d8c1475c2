"""The 7x7 averaging prefilter of paper 001, applied where the real pipeline applies it.

Paper 001 (Sec. 2.2.1, Table B.19) averages the *camera image* with a 7 x 7 box before unfolding it
into the 288 x 48 panorama (nearest neighbour). The camera image is already 8-bit, so the average
runs over clipped, quantised sensor values: a lamp that saturates stays a lamp-sized plateau; it
does not bleed its radiance into the neighbourhood as a blur of linear radiance would.

The simulator renders panoramas directly, so :class:`FootprintPrefilter` averages each panorama
pixel over the footprint the box has there: ``size`` camera pixels radially (elevation) and
``size`` camera pixels tangentially (azimuth), converted to panorama pixels through the camera
model's projection. Near the horizon of the default 185 deg equidistant 480 x 480 camera the box
spans about 1.7 columns, at 75 deg elevation about 10 (the image circle is small there); radially
it spans about 1.7 rows of ``pano288``. A box of fractional width is integrated exactly over the
piecewise-constant image (prefix sums, linear within a pixel), wrapping in azimuth and repeating
the first / last row in elevation.

Applied to uint8 / uint16 frames (the camera path: after exposure, response and quantisation) or
to float images; :meth:`FootprintPrefilter.__call__` keeps the dtype (integers rounded).
"""

from __future__ import annotations

import numpy as np
from scipy import sparse

from vpr.data.camera_models import CameraModel
from vpr.data.formats import PanoramaFormat

__all__ = ["FootprintPrefilter", "PREFILTER_SIZE", "camera_pixels", "footprint_widths"]

PREFILTER_SIZE = 7  # camera pixels per side (paper 001 Table B.19)


def camera_pixels(camera: CameraModel, elevation: np.ndarray, azimuth: np.ndarray) -> np.ndarray:
    """float64 ``[..., 2]``: the camera's pixel of each (elevation, azimuth) direction of the
    mount frame (radians; the arrays broadcast)."""
    e, a = np.broadcast_arrays(np.asarray(elevation, np.float64), np.asarray(azimuth, np.float64))
    d = np.stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)], axis=-1)
    return camera.project(d.reshape(-1, 3)).reshape(*e.shape, 2)


def footprint_widths(fmt: PanoramaFormat, camera: CameraModel, size: int = PREFILTER_SIZE
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Half-widths of a ``size`` x ``size`` camera-pixel box in panorama pixels, per row.

    Returns:
        float64 ``[h]`` each: ``(half_azimuth, half_elevation)`` in columns and rows of ``fmt``
        (``size / 2`` camera pixels divided by the camera's pixels per panorama pixel there).
    """
    el = np.asarray(fmt.elevations, dtype=np.float64)
    d_az = 2.0 * np.pi / fmt.width
    d_el = np.abs(np.gradient(el)) if el.size > 1 else np.array([d_az])
    eps = 1e-4

    def pix(e: np.ndarray, a: float) -> np.ndarray:
        return camera_pixels(camera, e, np.float64(a))

    # pixels per radian along azimuth and along elevation (central differences at azimuth 0)
    tang = np.linalg.norm(pix(el, eps) - pix(el, -eps), axis=1) / (2 * eps)
    rad = np.linalg.norm(pix(el + eps, 0.0) - pix(el - eps, 0.0), axis=1) / (2 * eps)
    with np.errstate(divide="ignore", invalid="ignore"):
        h_az = (size / 2.0) / (tang * d_az)
        h_el = (size / 2.0) / (rad * d_el)
    h_az = np.where(np.isfinite(h_az) & (h_az > 0), h_az, 0.5)
    h_el = np.where(np.isfinite(h_el) & (h_el > 0), h_el, 0.5)
    return np.minimum(h_az, fmt.width / 2.0), h_el


def _box_weights(n: int, half: np.ndarray, wrap: bool) -> sparse.csr_matrix:
    """``[n, n]`` operator: output ``j`` = mean of the input over ``[j - half[j], j + half[j]]``
    (pixel ``k`` covers ``[k - 0.5, k + 0.5]``; wrapped, or the end pixels repeated)."""
    reach = int(np.ceil(half.max() + 0.5))
    off = np.arange(-reach, reach + 1, dtype=np.float64)
    j = np.arange(n)[:, None]
    lo = np.maximum(off[None, :] - 0.5, -half[:, None])
    hi = np.minimum(off[None, :] + 0.5, half[:, None])
    wgt = np.clip(hi - lo, 0.0, None) / (2.0 * half[:, None])
    k = j + off[None, :].astype(np.int64)
    k = np.mod(k, n) if wrap else np.clip(k, 0, n - 1)
    rows = np.broadcast_to(j, k.shape)
    keep = wgt > 0
    m = sparse.coo_matrix((wgt[keep], (rows[keep], k[keep])), shape=(n, n))
    return m.tocsr()  # duplicates (wrap / repeated ends) are summed


class FootprintPrefilter:
    """Average panoramas of ``fmt`` over the footprint of a ``size`` x ``size`` box of camera pixels.

    Args:
        fmt: the panorama format of the images filtered (its rows' elevations; a padded format for
            images rendered with margin rows).
        camera: the fisheye camera whose pixels the box counts.
        size: box side in camera pixels (paper 001: 7); 1 = identity.
    """

    def __init__(self, fmt: PanoramaFormat, camera: CameraModel, size: int = PREFILTER_SIZE) -> None:
        if int(size) != size or size < 1:
            raise ValueError(f"prefilter size must be a positive integer of camera pixels, got {size!r}")
        self.fmt = fmt
        self.size = int(size)
        self.half_azimuth, self.half_elevation = footprint_widths(fmt, camera, self.size)
        h, w = fmt.height, fmt.width
        # separable: along each row (its own azimuth half-width), then along each column (the
        # output row's elevation half-width); one sparse [h*w, h*w] operator, float32
        horiz = sparse.block_diag([_box_weights(w, np.full(w, self.half_azimuth[r]), wrap=True)
                                   for r in range(h)], format="csr")
        vert = sparse.kron(_box_weights(h, self.half_elevation, wrap=False), sparse.identity(w),
                           format="csr")
        self._operator = (vert @ horiz).astype(np.float32).tocsr()

    def __call__(self, image: np.ndarray) -> np.ndarray:
        """Filtered copy of ``image`` (``[h, w]`` or ``[h, w, c]`` of ``fmt``; uint8, uint16 or float)."""
        img = np.asarray(image)
        h, w = self.fmt.height, self.fmt.width
        if img.shape[:2] != (h, w):
            raise ValueError(f"image must be [{h}, {w}(, c)] for format {self.fmt.name!r}, got {img.shape}")
        if self.size == 1:
            return img.copy()
        c = 1 if img.ndim == 2 else img.shape[2]
        out = self._operator @ img.reshape(h * w, c).astype(np.float32)
        out = np.asarray(out).reshape(img.shape)
        if np.issubdtype(img.dtype, np.integer):
            info = np.iinfo(img.dtype)
            return np.clip(np.rint(out), info.min, info.max).astype(img.dtype)
        return out.astype(img.dtype)
