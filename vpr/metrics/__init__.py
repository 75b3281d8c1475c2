"""Evaluation metrics of both papers, in one namespace.

- :mod:`vpr.metrics.retrieval`: Recall@K, macro-averaged PR curves with 100 thresholds and
  ``precision := 1`` at zero recall, PR AUC (paper 000).
- :mod:`vpr.metrics.pose`: orientation and bearing errors, mean / median / 95th percentile, binning by
  capture distance, runtime statistics (paper 001).
"""

from __future__ import annotations

from vpr.metrics.pose import (
    BIN_WIDTH,
    MIN_BEARING_DISTANCE,
    DistanceBins,
    ErrorSummary,
    RuntimeStats,
    angular_error,
    bearing_errors,
    bin_by_distance,
    orientation_errors,
    runtime_stats,
    summarize,
    wrap_angle,
)
from vpr.metrics.retrieval import (
    N_THRESHOLDS,
    PRCurve,
    VariantPairScores,
    macro_average,
    pr_auc,
    pr_curve,
    precision_recall,
    recall_at_k,
    recall_at_ks,
    subset_thresholds,
    top_k,
)

__all__ = [
    "BIN_WIDTH", "MIN_BEARING_DISTANCE", "N_THRESHOLDS", "DistanceBins", "ErrorSummary", "PRCurve",
    "RuntimeStats", "VariantPairScores", "angular_error", "bearing_errors", "bin_by_distance",
    "macro_average", "orientation_errors", "pr_auc", "pr_curve", "precision_recall", "recall_at_k",
    "recall_at_ks", "runtime_stats", "subset_thresholds", "summarize", "top_k", "wrap_angle",
]
