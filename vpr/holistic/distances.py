"""Normalised image distances NSAD, NSADA and their mean, per column pair and per image.

For two columns ``a`` (of A) and ``b`` (of B), ``h`` rows, one channel (DESIGN.md "Holistic methods")::

    nsad(a, b)  = sum_r |a_r - b_r| / (sum_r (|a_r| + |b_r|) + 1e-7)
    nsada(a, b) = nsad(|a|, |b|)            (for signed, edge-filtered images)
    mean(a, b)  = (nsad + nsada) / 2

Every one lies in [0, 1], is 0 for identical columns, symmetric, and invariant to a common scale
of ``a`` and ``b`` (up to the 1e-7). Colour images average the per-channel distances. The
denominator is separable (``sum|a| + sum|b|``), so for all ``w x w`` column pairs only the
numerator needs a pairwise computation: a batched L1 distance (``scipy.spatial.distance.cdist``
here, ``torch.cdist(p=1)`` in the torch backend).

Whole-image distances (:func:`image_distance`) are the mean over columns of the column distance of
aligned columns, i.e. the Visual Compass sum at zero shift on a single plane, divided by ``w``.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.distance import cdist

from vpr.checks import check_choice, check_panorama, check_same_geometry
from vpr.holistic.preprocessing import as_hwc

__all__ = ["DISTANCES", "EPS", "check_distance", "column_distances", "image_distance", "nsad", "nsada"]

#: valid distance names
DISTANCES: tuple[str, ...] = ("nsad", "nsada", "mean")
#: the additive constant of the denominator
EPS = 1e-7


def check_distance(distance: str) -> str:
    """Return ``distance`` if valid, else ``ValueError`` listing :data:`DISTANCES`."""
    return check_choice("distance", distance, DISTANCES)


def _nsad_columns(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """float64 ``[w_a, w_b]``: per-channel-averaged NSAD of every column pair of ``[h, w, c]`` arrays."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    out = np.zeros((a.shape[1], b.shape[1]))
    for ch in range(a.shape[2]):
        ac, bc = a[:, :, ch].T, b[:, :, ch].T  # [w, h]: one row per column
        num = cdist(ac, bc, metric="cityblock")
        den = np.abs(ac).sum(axis=1)[:, None] + np.abs(bc).sum(axis=1)[None, :] + EPS
        out += num / den
    return out / a.shape[2]


def column_distances(a: np.ndarray, b: np.ndarray, distance: str = "nsad") -> np.ndarray:
    """Distance of every column of ``a`` to every column of ``b``.

    Args:
        a: float ``[h, w_a, c]`` (or ``[h, w_a]``), e.g. the (magnified) snapshot columns.
        b: float ``[h, w_b, c]`` (or ``[h, w_b]``), same ``h`` and ``c``.
        distance: ``"nsad"``, ``"nsada"`` or ``"mean"``.

    Returns:
        float64 ``[w_a, w_b]`` in [0, 1]; entry ``(i, j)`` compares column ``i`` of ``a`` with column
        ``j`` of ``b``.

    Example:
        >>> x = np.random.default_rng(0).normal(size=(5, 4, 1))
        >>> bool(np.allclose(np.diag(column_distances(x, x)), 0.0))
        True
    """
    check_distance(distance)
    a, b = as_hwc(np.asarray(a)), as_hwc(np.asarray(b))
    if a.shape[0] != b.shape[0] or a.shape[2] != b.shape[2]:
        raise ValueError(f"column_distances: got shapes {a.shape} and {b.shape}; expected the same h and c")
    if distance == "nsad":
        return _nsad_columns(a, b)
    if distance == "nsada":
        return _nsad_columns(np.abs(a), np.abs(b))
    return 0.5 * (_nsad_columns(a, b) + _nsad_columns(np.abs(a), np.abs(b)))


def image_distance(a: np.ndarray, b: np.ndarray, distance: str = "nsad") -> float:
    """Mean over columns of the distance between aligned columns of two panoramas.

    Args:
        a, b: ``[h, w]`` or ``[h, w, c]``, same shape, uint8 or float32 (used as given: preprocess
            first if the edge filter is wanted).
        distance: ``"nsad"``, ``"nsada"`` or ``"mean"``.

    Returns:
        float in [0, 1].
    """
    check_distance(distance)
    a = as_hwc(check_panorama("a", a)).astype(np.float64)
    b = as_hwc(check_panorama("b", b)).astype(np.float64)
    check_same_geometry("a", a, "b", b)

    def per_column(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        num = np.abs(x - y).sum(axis=0)
        den = np.abs(x).sum(axis=0) + np.abs(y).sum(axis=0) + EPS
        return (num / den).mean(axis=-1)  # [w], channels averaged

    if distance == "nsad":
        d = per_column(a, b)
    elif distance == "nsada":
        d = per_column(np.abs(a), np.abs(b))
    else:
        d = 0.5 * (per_column(a, b) + per_column(np.abs(a), np.abs(b)))
    return float(d.mean())


def nsad(a: np.ndarray, b: np.ndarray) -> float:
    """:func:`image_distance` with ``"nsad"``."""
    return image_distance(a, b, "nsad")


def nsada(a: np.ndarray, b: np.ndarray) -> float:
    """:func:`image_distance` with ``"nsada"``."""
    return image_distance(a, b, "nsada")
