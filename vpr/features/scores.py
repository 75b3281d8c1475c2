"""Place-recognition scores of a feature match (paper 000, Fig. 12 and 20).

- **inlier count**: the number of RANSAC inliers (0 without an estimate);
- **alignment score**: rotate the current view's inlier bearings into the snapshot's frame with the
  estimated rotation and measure how well the two sets coincide,
  ``-log(1e-7 + mean ||p_S - R^T p_C||^2)`` (with ``x_C = R x_S + t``). The translation between
  the views moves points apart (except near the foci of expansion and contraction), so the score
  falls with distance. Without an estimate the score is :data:`WORST_ALIGNMENT`, the value for
  antipodal bearings (``||.||^2 = 4``). Larger = more similar for both.
"""

from __future__ import annotations

import math

import numpy as np

from vpr.features.ransac import RelativePose

__all__ = ["alignment_score", "inlier_score", "WORST_ALIGNMENT", "SCORES"]

WORST_ALIGNMENT = -math.log(1e-7 + 4.0)
SCORES = ("alignment", "inliers")


def alignment_score(x1: np.ndarray, x2: np.ndarray, pose: RelativePose) -> float:
    """Paper 000's alignment score of the inliers of ``pose`` (bearings ``x1, x2 [n, 3]``)."""
    if not pose.ok or pose.n_inliers == 0:
        return WORST_ALIGNMENT
    p1, p2 = x1[pose.inliers], x2[pose.inliers]
    d = p1 - p2 @ pose.R          # rows of R^T p2
    return float(-np.log(1e-7 + np.mean(np.sum(d * d, axis=1))))


def inlier_score(pose: RelativePose) -> float:
    """The inlier count as a float score (0 without an estimate)."""
    return float(pose.n_inliers) if pose.ok else 0.0
