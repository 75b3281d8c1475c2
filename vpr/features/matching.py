"""Brute-force descriptor matching (paper 001 Section 2.3.1): exact nearest neighbours.

- ``cross``: mutual nearest neighbours (feature A matches B only if B's nearest neighbour is A),
  the paper's setting;
- ``ratio``: Lowe's ratio test on the two nearest neighbours (``d1 < ratio * d2``).

Norms: L2 for float descriptors (SIFT, SURF), Hamming for binary ones (ORB, BRISK, AKAZE).
Returns int64 ``[m, 2]`` index pairs ``(i in the first image, j in the second)``, sorted by ``i``;
an empty ``[0, 2]`` array when either side has no features.
"""

from __future__ import annotations

import cv2
import numpy as np

from vpr.features.extractors import Features

__all__ = ["MATCHERS", "match_features"]

MATCHERS = ("cross", "ratio")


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
    norm = cv2.NORM_HAMMING if a.binary else cv2.NORM_L2
    if mode == "cross":
        found = cv2.BFMatcher(norm, crossCheck=True).match(a.descriptors, b.descriptors)
        pairs = [(m.queryIdx, m.trainIdx) for m in found]
    else:
        if len(b) < 2:
            return np.zeros((0, 2), np.int64)
        knn = cv2.BFMatcher(norm, crossCheck=False).knnMatch(a.descriptors, b.descriptors, k=2)
        pairs = [(m[0].queryIdx, m[0].trainIdx) for m in knn
                 if len(m) == 2 and m[0].distance < ratio * m[1].distance]
    out = np.array(pairs, dtype=np.int64).reshape(-1, 2)
    return out[np.argsort(out[:, 0], kind="stable")]
