"""Scale factors of the scale-plane stack and the vertical magnification tables.

Plane ``k`` of a stack holds ``D_k(i, j)``, the distance between column ``i`` of the snapshot S and
column ``j`` of the current view C after vertical magnification by the scale factor ``sigma_k``
(DESIGN.md "Holistic methods"): for ``sigma_k < 1`` S's column is magnified by ``m = 1/sigma_k``,
for ``sigma_k > 1`` C's column by ``m = sigma_k``; one is always magnified, never shrunk.

Magnification works in *elevation*: the magnified column's row at elevation ``e`` takes the source
value at elevation ``atan(tan(e) / m)``, looked up through the format's row-to-elevation table with
linear interpolation. :func:`magnification_tables` turns this into, per plane and output row, a
source row ``row0`` and a weight ``frac`` so that ``out[r] = (1-frac) * src[row0] + frac * src[row0+1]``.
The numpy reference, the torch backend and the native kernel all use these same tables.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "ScaleSet",
    "minwarping_scales",
    "compass_scales",
    "MagnificationTables",
    "magnification_tables",
    "magnify",
    "SIDE_NONE",
    "SIDE_SNAPSHOT",
    "SIDE_CURRENT",
]

SIDE_NONE, SIDE_SNAPSHOT, SIDE_CURRENT = 0, 1, 2


@dataclass(frozen=True)
class ScaleSet:
    """Discrete scale factors of a scale-plane stack and the bins that map a sigma to a plane.

    Attributes:
        sigmas: float64 ``[K]``, increasing, inversion-symmetric (``sigmas[k] * sigmas[K-1-k] == 1``).
        thresholds: float64 ``[K-1]``, geometric means of neighbours; sigma in
            ``[thresholds[k-1], thresholds[k])`` uses plane ``k``. There is no lower limit.
        max_threshold: sigmas above this are not admissible (paper 001 Table B.19: 2.5).
    """

    sigmas: np.ndarray = field(repr=False)
    thresholds: np.ndarray = field(repr=False)
    max_threshold: float

    @property
    def n_planes(self) -> int:
        """Number of planes ``K``."""
        return int(self.sigmas.size)

    @property
    def identity_plane(self) -> int:
        """Index of the plane with ``sigma == 1``."""
        return int(np.argmin(np.abs(np.log(self.sigmas))))

    def plane_of(self, sigma: np.ndarray | float) -> np.ndarray:
        """int64 plane index for each sigma (> 0); ``-1`` where sigma exceeds ``max_threshold``."""
        sigma = np.asarray(sigma, dtype=np.float64)
        k = np.searchsorted(self.thresholds, sigma, side="right")
        return np.where(sigma > self.max_threshold, -1, k)


def _geometric_scales(n: int, max_factor: float, max_threshold: float) -> ScaleSet:
    if n < 1 or n % 2 == 0:
        raise ValueError(f"n_planes must be a positive odd number, got {n}")
    if max_factor < 1.0:
        raise ValueError(f"max scale factor must be >= 1, got {max_factor}")
    half = (n - 1) // 2
    exps = np.arange(-half, half + 1) / max(half, 1)
    sigmas = max_factor**exps
    thresholds = np.sqrt(sigmas[:-1] * sigmas[1:])
    if n > 1 and max_threshold < sigmas[-1]:
        raise ValueError(f"max_threshold {max_threshold} is below the largest scale factor {sigmas[-1]}")
    return ScaleSet(sigmas=sigmas, thresholds=thresholds, max_threshold=float(max_threshold))


def minwarping_scales(n_planes: int = 9, max_factor: float = 2.0, max_threshold: float = 2.5) -> ScaleSet:
    """MinWarping defaults: 9 factors ``2^((k-4)/4)``, k = 0..8 (0.5 .. 2.0), max threshold 2.5."""
    return _geometric_scales(n_planes, max_factor, max_threshold)


def compass_scales(n_planes: int = 7, max_factor: float = 2.0) -> ScaleSet:
    """Visual Compass defaults: 7 geometric factors from 0.5 to 2.0 (no threshold limit)."""
    return _geometric_scales(n_planes, max_factor, np.inf)


@dataclass(frozen=True)
class MagnificationTables:
    """Per-plane vertical magnification as linear-interpolation lookups.

    Attributes:
        side: int8 ``[K]``: ``SIDE_SNAPSHOT`` (magnify S), ``SIDE_CURRENT`` (magnify C) or
            ``SIDE_NONE`` (identity plane).
        row0: int32 ``[K, h]``: lower source row of each output row, in ``[0, h-2]``.
        frac: float32 ``[K, h]``: weight of row ``row0 + 1``, in ``[0, 1]``.
    """

    side: np.ndarray
    row0: np.ndarray
    frac: np.ndarray


def magnification_tables(elevations: np.ndarray, scales: ScaleSet) -> MagnificationTables:
    """Build the magnification lookups for an image with the given row elevations.

    Args:
        elevations: float64 ``[h]``, elevation of each row in radians, strictly decreasing.
        scales: the stack's scale factors.
    """
    elev = np.asarray(elevations, dtype=np.float64)
    h = elev.size
    if elev.ndim != 1 or h < 2 or not np.all(np.diff(elev) < 0):
        raise ValueError(f"elevations must be a strictly decreasing 1-D array of >= 2 rows, got {elev.shape}")
    k_planes = scales.n_planes
    side = np.zeros(k_planes, dtype=np.int8)
    row0 = np.zeros((k_planes, h), dtype=np.int32)
    frac = np.zeros((k_planes, h), dtype=np.float32)
    rows = np.arange(h, dtype=np.float64)
    for k, sigma in enumerate(scales.sigmas):
        if np.isclose(sigma, 1.0):
            side[k], m = SIDE_NONE, 1.0
        elif sigma < 1.0:
            side[k], m = SIDE_SNAPSHOT, 1.0 / sigma
        else:
            side[k], m = SIDE_CURRENT, float(sigma)
        src_elev = np.arctan(np.tan(elev) / m)
        # np.interp needs increasing x: elevations decrease with the row index.
        src_row = np.interp(src_elev, elev[::-1], rows[::-1])
        r0 = np.clip(np.floor(src_row), 0, h - 2)
        row0[k] = r0.astype(np.int32)
        frac[k] = np.clip(src_row - r0, 0.0, 1.0).astype(np.float32)
    return MagnificationTables(side=side, row0=row0, frac=frac)


def magnify(image: np.ndarray, tables: MagnificationTables, plane: int) -> np.ndarray:
    """Apply plane ``plane``'s row lookup to ``image`` (float ``[h, w]`` or ``[h, w, c]``)."""
    r0 = tables.row0[plane]
    f = tables.frac[plane].astype(image.dtype)
    f = f.reshape((-1,) + (1,) * (image.ndim - 1))
    return image[r0] * (1 - f) + image[r0 + 1] * f
