"""Relative-pose and runtime metrics exactly as paper 001 defines them.

Definitions (paper 001, Sections 2.4.1 and 3.1; DESIGN.md "Metrics"):

- **Orientation error** ``|wrap(psi_est - psi_true)|`` and **bearing error**
  ``|wrap(alpha_est - alpha_true)|``, radians in ``[0, pi]``; ``wrap`` maps to ``[-pi, pi)``.
- Summaries: mean, median and 95th percentile (numpy's linear interpolation) over all image pairs.
- **Bearing excluded below 5 cm**: at (nearly) the same position the bearing is undefined, so pairs
  whose capture distance is below ``min_bearing_distance = 0.05 m`` carry no bearing error (NaN).
- **Binning by capture distance**: bins of 10 cm centred on multiples of 10 cm, so the bin plotted
  at 0.1 m holds the pairs from 5 cm to 15 cm (paper 001: "The first bin, with the value appearing at
  0.1 m in the plots, thus contains image pairs with a distance of 5 cm to 15 cm"); bin 0 holds the
  pairs below 5 cm. Bins with fewer than ``min_count`` pairs are left out (paper: 100).
- **Runtimes**: median and 95th percentile per stage (Tables 5-9).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from vpr.data.angles import wrap_angle

__all__ = [
    "MIN_BEARING_DISTANCE",
    "BIN_WIDTH",
    "DISTANCE_TOLERANCE",
    "wrap_angle",
    "angular_error",
    "orientation_errors",
    "bearing_errors",
    "ErrorSummary",
    "summarize",
    "DistanceBins",
    "bin_by_distance",
    "RuntimeStats",
    "runtime_stats",
    "call_totals",
]

MIN_BEARING_DISTANCE = 0.05  # metres
BIN_WIDTH = 0.10  # metres
# Distances computed from grid coordinates land on bin edges (a 15 cm grid puts its neighbours exactly
# on the 5-15 / 15-25 cm edge) up to rounding: within this tolerance (metres) a distance counts as
# lying on the edge, which belongs to the upper bin, and as reaching the bearing limit.
DISTANCE_TOLERANCE = 1e-9


def angular_error(estimate: np.ndarray | float, truth: np.ndarray | float) -> np.ndarray:
    """``|wrap(estimate - truth)|`` in ``[0, pi]`` (radians); float64, broadcast shape."""
    return np.abs(wrap_angle(np.asarray(estimate, np.float64) - np.asarray(truth, np.float64)))


def orientation_errors(psi_est: np.ndarray, psi_true: np.ndarray) -> np.ndarray:
    """Orientation errors ``|wrap(psi_est - psi_true)|``, float64 ``[n]`` radians in ``[0, pi]``."""
    return angular_error(psi_est, psi_true)


def bearing_errors(alpha_est: np.ndarray, alpha_true: np.ndarray, distance: np.ndarray,
                   min_distance: float = MIN_BEARING_DISTANCE) -> np.ndarray:
    """Bearing errors ``|wrap(alpha_est - alpha_true)|``, NaN where the bearing is undefined.

    Args:
        alpha_est: float ``[n]`` estimated bearing (radians).
        alpha_true: float ``[n]`` true bearing (radians).
        distance: float ``[n]`` capture distance of each pair (metres).
        min_distance: pairs closer than this (metres) get NaN (paper 001: 5 cm); a distance within
            ``DISTANCE_TOLERANCE`` of the limit counts as reaching it.

    Returns:
        float64 ``[n]``, radians in ``[0, pi]`` or NaN.
    """
    err = angular_error(alpha_est, alpha_true)
    dist = np.broadcast_to(np.asarray(distance, dtype=np.float64), err.shape)
    return np.where(dist < min_distance - DISTANCE_TOLERANCE, np.nan, err)


@dataclass(frozen=True)
class ErrorSummary:
    """Mean, median and 95th percentile of a set of errors (same unit as the input).

    ``count`` is the number of finite values used; all statistics are NaN when it is 0.
    """

    mean: float
    median: float
    p95: float
    count: int

    def scaled(self, factor: float) -> ErrorSummary:
        """The summary with every statistic multiplied by ``factor`` (e.g. ``180/pi`` for degrees)."""
        return ErrorSummary(self.mean * factor, self.median * factor, self.p95 * factor, self.count)

    def as_dict(self) -> dict[str, float | int]:
        """``{"mean", "median", "p95", "count"}``."""
        return {"mean": self.mean, "median": self.median, "p95": self.p95, "count": self.count}


def summarize(values: np.ndarray | Sequence[float]) -> ErrorSummary:
    """Mean, median and 95th percentile of the finite entries of ``values`` (NaN entries ignored)."""
    v = np.asarray(values, dtype=np.float64).ravel()
    v = v[np.isfinite(v)]
    if v.size == 0:
        return ErrorSummary(float("nan"), float("nan"), float("nan"), 0)
    return ErrorSummary(float(v.mean()), float(np.median(v)), float(np.percentile(v, 95.0)), int(v.size))


@dataclass(frozen=True)
class DistanceBins:
    """Error statistics per capture-distance bin.

    Attributes:
        centers: float64 ``[B]`` bin centres in metres (multiples of the bin width).
        count: int64 ``[B]`` number of finite errors per bin.
        mean, median, p95: float64 ``[B]`` statistics per bin (input unit).
    """

    centers: np.ndarray
    count: np.ndarray
    mean: np.ndarray
    median: np.ndarray
    p95: np.ndarray


def bin_by_distance(distance: np.ndarray, errors: np.ndarray, bin_width: float = BIN_WIDTH,
                    min_count: int = 100) -> DistanceBins:
    """Bin errors by capture distance (bins centred on multiples of ``bin_width``).

    Args:
        distance: float ``[n]`` capture distance per pair (metres, >= 0).
        errors: float ``[n]`` error per pair; NaN entries (e.g. bearing below 5 cm) are ignored.
        bin_width: bin width in metres (paper 001: 0.1). Bin ``k`` holds
            ``[(k - 0.5) * bin_width, (k + 0.5) * bin_width)``; a distance within
            ``DISTANCE_TOLERANCE`` below an edge counts as on it (upper bin).
        min_count: bins with fewer finite errors are left out (paper 001: 100).

    Returns:
        :class:`DistanceBins` of the kept bins, increasing distance.
    """
    d = np.asarray(distance, dtype=np.float64).ravel()
    e = np.asarray(errors, dtype=np.float64).ravel()
    if d.shape != e.shape:
        raise ValueError(f"distance and errors must have the same length, got {d.shape} and {e.shape}")
    if bin_width <= 0:
        raise ValueError(f"bin_width must be > 0, got {bin_width}")
    if np.any(d < 0) or not np.all(np.isfinite(d)):
        raise ValueError("distances must be finite and >= 0")
    keep = np.isfinite(e)
    d, e = d[keep], e[keep]
    index = np.floor((d + DISTANCE_TOLERANCE) / bin_width + 0.5).astype(np.int64)
    rows = []
    for k in np.unique(index):
        sel = e[index == k]
        if sel.size < max(int(min_count), 1):
            continue
        s = summarize(sel)
        rows.append((k * bin_width, s.count, s.mean, s.median, s.p95))
    if not rows:
        empty = np.zeros(0)
        return DistanceBins(empty, np.zeros(0, np.int64), empty, empty.copy(), empty.copy())
    cols = list(zip(*rows, strict=True))
    return DistanceBins(np.array(cols[0]), np.array(cols[1], dtype=np.int64), np.array(cols[2]),
                        np.array(cols[3]), np.array(cols[4]))


@dataclass(frozen=True)
class RuntimeStats:
    """Median and 95th percentile of one stage's wall-clock times (milliseconds)."""

    stage: str
    median_ms: float
    p95_ms: float
    count: int


def runtime_stats(samples: Mapping[str, Sequence[float] | np.ndarray]) -> list[RuntimeStats]:
    """Runtime table rows: median and 95th percentile per stage.

    Args:
        samples: stage name -> wall-clock times in milliseconds (one per call), in table order.

    Returns:
        One :class:`RuntimeStats` per stage, in the order of ``samples``.
    """
    rows = []
    for stage, times in samples.items():
        t = np.asarray(times, dtype=np.float64).ravel()
        if t.size == 0:
            raise ValueError(f"stage {stage!r} has no runtime samples")
        if np.any(t < 0) or not np.all(np.isfinite(t)):
            raise ValueError(f"stage {stage!r}: runtimes must be finite and >= 0")
        rows.append(RuntimeStats(stage, float(np.median(t)), float(np.percentile(t, 95.0)), int(t.size)))
    return rows


def call_totals(samples: Mapping[str, Sequence[float] | np.ndarray]) -> np.ndarray:
    """float64 ``[n]`` milliseconds per call: the stages' times summed call by call.

    Args:
        samples: stage name -> wall-clock times in milliseconds, one per call and in call order
            (stages without samples are left out).

    Returns:
        The totals of the first ``n`` calls, ``n`` = the fewest samples of a stage that has any;
        empty when no stage has samples.
    """
    parts = [np.asarray(v, dtype=np.float64).ravel() for v in samples.values() if len(v)]
    n = min((p.size for p in parts), default=0)
    return np.sum([p[:n] for p in parts], axis=0) if n else np.zeros(0)
