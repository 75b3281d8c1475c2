"""Image preprocessing for the holistic methods: edge filter, equalisation, Sobel, conversions.

Panoramas are ``[h, w]`` (grey) or ``[h, w, c]``, uint8 or float32 in [0, 1] (DESIGN.md
"Conventions"). The methods (:mod:`vpr.holistic.compass`, :mod:`vpr.holistic.minwarping`) turn every input
into float32 ``[h', w, c]`` with :class:`Preprocessing` and hand that to a backend. The default is the
vertical edge filter of paper 000 / Möller et al.: kernel ``[-1, +1]`` along the rows,
``out[r] = in[r + 1] - in[r]``, signed, one row fewer; filtered row ``r`` lies between raw rows
``r`` and ``r + 1`` (its elevation is that of ``PanoramaFormat.edge_filtered()``).

Example:
    >>> import numpy as np
    >>> edge_filter(np.array([[0, 255], [255, 0]], np.uint8)).ravel().tolist()
    [1.0, -1.0]
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from vpr.checks import check_panorama

__all__ = [
    "to_float",
    "to_uint8",
    "as_hwc",
    "edge_filter",
    "FLEER_EDGE_CLIP",
    "equalize_hist",
    "sobel",
    "box_filter",
    "average_pool",
    "Preprocessing",
]

#: paper 001 Table B.19's edge saturation: int8 edge values at pixel scale 2310.72 (images in [0, 1])
FLEER_EDGE_CLIP = 127.0 / 2310.72


def to_float(image: np.ndarray) -> np.ndarray:
    """uint8 ``[...]`` -> float32 in [0, 1] (``/ 255``); float input is returned as float32."""
    if image.dtype == np.uint8:
        return image.astype(np.float32) * np.float32(1.0 / 255.0)
    return image.astype(np.float32, copy=False)


def to_uint8(image: np.ndarray) -> np.ndarray:
    """float in [0, 1] -> uint8 (rounded, clipped); uint8 input is returned unchanged."""
    if image.dtype == np.uint8:
        return image
    return np.clip(np.rint(np.asarray(image, np.float64) * 255.0), 0, 255).astype(np.uint8)


def as_hwc(image: np.ndarray) -> np.ndarray:
    """``[h, w]`` -> ``[h, w, 1]``; ``[h, w, c]`` unchanged (a view where possible)."""
    return image[:, :, None] if image.ndim == 2 else image


def edge_filter(image: np.ndarray) -> np.ndarray:
    """Vertical edge filter ``[-1, +1]``: row ``r + 1`` minus row ``r``.

    Args:
        image: ``[h, w]`` or ``[h, w, c]``, uint8 (converted to [0, 1] first) or float.

    Returns:
        float32 ``[h - 1, w, c]``, signed, in [-1, 1] for inputs in [0, 1].
    """
    f = as_hwc(to_float(image))
    return np.ascontiguousarray(f[1:] - f[:-1], dtype=np.float32)


def _per_channel(image: np.ndarray, fn) -> np.ndarray:
    img = as_hwc(image)
    out = np.stack([fn(np.ascontiguousarray(img[:, :, ch])) for ch in range(img.shape[2])], axis=2)
    return out if image.ndim == 3 else out[:, :, 0]


def equalize_hist(image: np.ndarray) -> np.ndarray:
    """Histogram equalisation (``cv2.equalizeHist``) of each channel; same shape and dtype kind.

    uint8 in, uint8 out; float in [0, 1] is equalised on its 8-bit version and returned as float32.
    """
    out = _per_channel(to_uint8(image), cv2.equalizeHist)
    return out if image.dtype == np.uint8 else to_float(out)


def sobel(image: np.ndarray, dx: int = 0, dy: int = 1, ksize: int = 3) -> np.ndarray:
    """Sobel derivative of each channel (``cv2.Sobel``, border reflect), float32, same shape.

    Args:
        image: ``[h, w]`` or ``[h, w, c]``; uint8 is scaled to [0, 1] first.
        dx, dy: derivative orders along columns / rows (default: vertical derivative).
        ksize: kernel size (1, 3, 5 or 7).
    """
    f = to_float(image)
    return _per_channel(f, lambda ch: cv2.Sobel(ch, cv2.CV_32F, dx, dy, ksize=ksize))


def box_filter(image: np.ndarray, size: int) -> np.ndarray:
    """``size x size`` averaging prefilter (paper 001 Table B.19: 7x7), wrapping in azimuth.

    Returns float32 of the same shape; uint8 is scaled to [0, 1] first.
    """
    f = as_hwc(to_float(image))
    pad = size // 2
    wrapped = np.concatenate([f[:, -pad:], f, f[:, :pad]], axis=1) if pad else f
    out = _per_channel(wrapped, lambda ch: cv2.blur(ch, (size, size), borderType=cv2.BORDER_REPLICATE))
    out = as_hwc(out)[:, pad : pad + f.shape[1]]
    return np.ascontiguousarray(out if image.ndim == 3 else out[:, :, 0])


def average_pool(images: np.ndarray, factor: int) -> np.ndarray:
    """``factor x factor`` block means of panoramas, as the hybrid models pool their input
    (``torch.nn.functional.avg_pool2d``, no padding).

    Args:
        images: ``[..., h, w, c]`` (any leading batch axes; a grey image as ``[h, w, 1]``), uint8
            (scaled to [0, 1] first) or float; ``factor`` must divide ``h`` and ``w``.
        factor: block side in pixels, >= 1.

    Returns:
        float32 ``[..., h / factor, w / factor, c]``.

    Raises:
        ValueError: ``factor`` is not a positive integer dividing the image size, or ``images`` has
            fewer than 3 axes.
    """
    if isinstance(factor, bool) or not isinstance(factor, int | np.integer) or factor < 1:
        raise ValueError(f"average_pool: factor must be a positive integer, got {factor!r}")
    if images.ndim < 3:
        raise ValueError(f"average_pool: expected images [..., h, w, c], got shape {images.shape}")
    *lead, h, w, c = images.shape
    if h % factor or w % factor:
        raise ValueError(f"average_pool: factor {factor} must divide the image size {h} x {w}")
    f = to_float(images)
    if factor == 1:
        return np.ascontiguousarray(f)
    blocks = f.reshape(*lead, h // factor, factor, w // factor, factor, c)
    return np.ascontiguousarray(blocks.mean(axis=(-4, -2), dtype=np.float64), dtype=np.float32)


@dataclass(frozen=True)
class Preprocessing:
    """What a method does to a raw panorama before the distances (applied in this order).

    Attributes:
        equalize: histogram equalisation of each channel.
        prefilter: side of a box averaging filter (0 = off; Table B.19 uses 7x7 while unfolding).
        edge_filter: the vertical ``[-1, +1]`` edge filter (default on: DESIGN.md).
        edge_clip: saturate the edge-filtered values at ``+-edge_clip`` (intensity units, images
            in [0, 1]; None = off). Paper 001's WarpingSIMD converts edge images to integers
            with its "pixel scale" (Table B.19: 2310.72) and saturates: :data:`FLEER_EDGE_CLIP`
            = 127 / 2310.72, about 14 grey levels. A lamp or window edge then weighs no more
            than any other strong edge.
    """

    equalize: bool = False
    prefilter: int = 0
    edge_filter: bool = True
    edge_clip: float | None = None

    def __post_init__(self) -> None:
        if self.prefilter < 0 or (self.prefilter and self.prefilter % 2 == 0):
            raise ValueError(f"prefilter must be 0 (off) or an odd size, got {self.prefilter}")
        if self.edge_clip is not None:
            if not self.edge_filter:
                raise ValueError("edge_clip needs edge_filter=True (it saturates edge values)")
            if not (isinstance(self.edge_clip, int | float) and np.isfinite(self.edge_clip)
                    and 0 < self.edge_clip <= 1):
                raise ValueError(f"edge_clip must be None or a number in (0, 1], got {self.edge_clip!r}")

    def output_elevations(self, elevations: np.ndarray) -> np.ndarray:
        """float64 ``[h']``: row elevations after preprocessing (midpoints if edge filtered)."""
        elev = np.asarray(elevations, dtype=np.float64)
        return 0.5 * (elev[:-1] + elev[1:]) if self.edge_filter else elev

    def __call__(self, image: np.ndarray, name: str = "image") -> np.ndarray:
        """Validate and preprocess one panorama.

        Args:
            image: ``[h, w]`` or ``[h, w, c]``, uint8 or float32 in [0, 1].
            name: argument name used in error messages.

        Returns:
            float32 ``[h', w, c]`` C-contiguous (``h' = h - 1`` with the edge filter).
        """
        img = check_panorama(name, image, unit_range=True)
        if self.equalize:
            img = equalize_hist(img)
        if self.prefilter > 1:
            img = box_filter(img, self.prefilter)
        out = edge_filter(img) if self.edge_filter else as_hwc(to_float(img))
        if self.edge_clip is not None:
            out = np.clip(out, -self.edge_clip, self.edge_clip)
        return np.ascontiguousarray(out, dtype=np.float32)

    def batch(self, images: np.ndarray) -> np.ndarray:
        """Preprocess a validated batch ``[N, h, w(, c)]`` -> float32 ``[N, h', w, c]``."""
        if not self.equalize and self.prefilter <= 1:
            f = to_float(images)
            f = f[..., None] if f.ndim == 3 else f
            out = f[:, 1:] - f[:, :-1] if self.edge_filter else f
            if self.edge_clip is not None:
                out = np.clip(out, -self.edge_clip, self.edge_clip)
            return np.ascontiguousarray(out, dtype=np.float32)
        return np.stack([self(img) for img in images])
