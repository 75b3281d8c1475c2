"""Brute-force descriptor matching (paper 001 Section 2.3.1): exact nearest neighbours.

- ``cross``: mutual nearest neighbours (feature A matches B only if B's nearest neighbour is A),
  the paper's setting;
- ``ratio``: Lowe's ratio test on the two nearest neighbours (``d1 < ratio * d2``).

Norms: L2 for float descriptors (SIFT, SURF), Hamming for binary ones (ORB, BRISK, AKAZE).
Returns int64 ``[m, 2]`` index pairs ``(i in the first image, j in the second)``, sorted by ``i``;
an empty ``[0, 2]`` array when either side has no features.

Float descriptors are searched with one matrix product per block of rows (BLAS) instead of
OpenCV's ``BFMatcher``: squared L2 distances ``|a|^2 + |b|^2 - 2 a.b``. OpenCV's SIFT descriptors
hold whole numbers up to 255, so these float32 sums are exact and the matches are ``BFMatcher``'s
exactly, ties going to the lowest index as there (the tests compare both); for other float
descriptors (SURF) they agree up to float32 rounding. Measured on one core here for about 1000 SIFT
features per image: 4.6 ms against 23 ms (mutual check). Binary descriptors are searched by the
native kernel ``vpr._native.hamming_match`` (XOR + hardware popcount on 64-bit words, one pass
giving both directions and the two nearest distances): the same matches as ``BFMatcher``'s
Hamming search (the tests compare both) at about a seventh of its time (one core, load ~8: ORB-500
0.6 ms against 8.5 ms, ORB-1500 13 ms against 97 ms).
"""

from __future__ import annotations

import numpy as np

from vpr._native import hamming_match
from vpr.features.extractors import Features

__all__ = ["MATCHERS", "match_features"]

MATCHERS = ("cross", "ratio")
_BLOCK = 2048   # rows per matrix product: bounds the scratch memory to _BLOCK x n float32


def _nearest(a: np.ndarray, b: np.ndarray, two: bool
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Exact L2 nearest neighbours between float descriptors ``a [n, d]`` and ``b [m, d]``.

    Returns ``(j1 [n], d1 [n], d2 [n], i_of_col [m])``: every row's nearest column and its squared
    distance, the second nearest squared distance (only with ``two``, else ``inf``) and every
    column's nearest row.
    """
    xa, xb = a.astype(np.float32, copy=False), b.astype(np.float32, copy=False)
    na, nb = np.einsum("nd,nd->n", xa, xa), np.einsum("nd,nd->n", xb, xb)
    n, m = xa.shape[0], xb.shape[0]
    j1 = np.empty(n, np.int64)
    d1 = np.empty(n, np.float32)
    d2 = np.full(n, np.inf, np.float32)
    col_best = np.full(m, np.inf, np.float32)
    col_arg = np.zeros(m, np.int64)
    for s in range(0, n, _BLOCK):
        e = min(n, s + _BLOCK)
        d = xa[s:e] @ xb.T
        d *= -2.0
        d += nb[None, :]
        d += na[s:e, None]
        j = np.argmin(d, axis=1)
        j1[s:e] = j
        d1[s:e] = d[np.arange(e - s), j]
        if two and m >= 2:
            d2[s:e] = np.partition(d, 1, axis=1)[:, 1]
        i = np.argmin(d, axis=0)
        v = d[i, np.arange(m)]
        better = v < col_best          # strict: ties keep the earlier (lower) row, as argmin does
        col_best[better], col_arg[better] = v[better], i[better] + s
    return j1, d1, d2, col_arg


def match_features(a: Features, b: Features, mode: str = "cross", ratio: float = 0.8) -> np.ndarray:
    """Matches between the features of two images (see the module docstring).

    Raises:
        ValueError: unknown ``mode``, ``ratio`` outside (0, 1], or descriptors of different kinds.
    """
    if mode not in MATCHERS:
        raise ValueError(f"unknown matcher mode {mode!r}; valid: {list(MATCHERS)}")
    if not 0.0 < ratio <= 1.0:
        raise ValueError(f"ratio must lie in (0, 1], got {ratio}")
    if a.binary != b.binary:
        raise ValueError("cannot match binary with float descriptors")
    if len(a) == 0 or len(b) == 0:
        return np.zeros((0, 2), np.int64)
    if a.descriptors.shape[1] != b.descriptors.shape[1]:
        raise ValueError(f"descriptor sizes differ: {a.descriptors.shape[1]} and {b.descriptors.shape[1]}")
    if mode == "ratio" and len(b) < 2:
        return np.zeros((0, 2), np.int64)
    if a.binary:
        return _match_binary(a.descriptors, b.descriptors, mode, ratio)
    j1, d1, d2, col_arg = _nearest(a.descriptors, b.descriptors, two=mode == "ratio")
    rows = np.arange(len(a))
    if mode == "cross":
        keep = col_arg[j1] == rows
    else:  # Lowe's test on the distances (square roots of the squared sums)
        keep = np.sqrt(np.maximum(d1, 0.0)) < ratio * np.sqrt(np.maximum(d2, 0.0))
    return np.stack([rows[keep], j1[keep]], axis=1).astype(np.int64)


def _match_binary(a: np.ndarray, b: np.ndarray, mode: str, ratio: float) -> np.ndarray:
    """Brute-force Hamming matching of uint8 bit strings ``a [n, bytes]``, ``b [m, bytes]``."""
    j1, d1, d2, col_arg = hamming_match(np.ascontiguousarray(a, dtype=np.uint8),
                                        np.ascontiguousarray(b, dtype=np.uint8))
    rows = np.arange(a.shape[0])
    if mode == "cross":
        keep = col_arg[j1] == rows
    else:  # Lowe's test, as OpenCV's knnMatch + ratio (d2 is INT32_MAX with one column)
        keep = d1.astype(np.float64) < ratio * d2.astype(np.float64)
    return np.stack([rows[keep], j1[keep].astype(np.int64)], axis=1).astype(np.int64)
