"""Standard RANSAC on bearing vectors around the minimal solvers (paper 001 Section 2.3.2).

poselib's own RANSAC takes 2D image points only (it divides by z, so bearings past 90 degrees
flip; DESIGN.md "Third-party facts"), so the loop is here: draw minimal samples, solve, count the
pairs whose OpenGV reprojection error (:func:`vpr.features.geometry.reprojection_errors`: triangulate,
reproject into both views, sum of ``1 - cos``; cheirality included) is below ``epsilon``, keep the
hypothesis with most inliers, stop when the estimated probability of having drawn an outlier-free
sample reaches ``confidence`` or after ``max_iterations`` samples (paper 001: 1000 iterations,
``epsilon = 3e-5``; paper 000: 3e-4). The sign of the translation is then fixed by the majority of
inliers in front of both cameras, and an optional Levenberg-Marquardt refinement refits the pose on
the inliers. Same seed -> same result.

All ``max_iterations`` samples are drawn up front (one numpy generator, so the same seed gives the
same samples on both paths) and processed in order; after every ``batch``-th sample the loop stops
once the number drawn reaches the number needed for ``confidence`` at the best inlier ratio so far.
``batch = 1`` is OpenGV's rule (checked after each sample); the default 16 is the granularity of
the batched loop this replaced, so the number of samples drawn is as before: checking after each
sample stops after 8-10 samples on typical pairs, and the best of so few is a less accurate pose
(measured on the 880 px pairs of ``fleer-features-hires``: SIFT two-point bearing median 0.73 ->
0.86 deg upright, BRISK 0.65 -> 0.84, AKAZE 0.42 -> 0.74). Two paths, ``RansacParams.backend``:

- ``native`` (default): the two-point loop runs entirely in the extension
  (``vpr._native.ransac_two_point``: its own planar solver, the same OpenGV error, the same order,
  tie-break and stopping rule); the five-point loop calls poselib from Python and scores the
  hypotheses with ``vpr._native.opengv_errors``;
- ``numpy``: poselib's solvers and :func:`~vpr.features.geometry.reprojection_errors`, the
  reference the tests compare the native path with (on noise-free inliers both give the same
  samples drawn, inliers and pose; the planar solvers differ for samples whose constraint has no
  exact solution, where each returns its own closest pose, and for a translation along the robot's
  x axis, where poselib's solver inverts a singular matrix and returns inexact poses).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vpr._native import opengv_errors, ransac_two_point
from vpr.features.geometry import planar_pose, reprojection_errors, threshold_from_opengv
from vpr.features.solvers import SOLVERS, cheirality, refine

__all__ = ["RansacParams", "RelativePose", "estimate_relative_pose", "NO_ESTIMATE_REASONS", "BACKENDS"]

#: why a pair has no estimate (``RelativePose.reason``)
NO_ESTIMATE_REASONS = ("too few matches", "no hypothesis")
#: RANSAC implementations (see the module docstring)
BACKENDS = ("native", "numpy")


@dataclass(frozen=True)
class RansacParams:
    """RANSAC settings (defaults: paper 001).

    Attributes:
        solver: ``"2pt"`` (planar) or ``"5pt"`` (general).
        max_iterations: sample limit (paper 001: 1000).
        confidence: stop once an outlier-free sample was drawn with this probability (OpenGV's 0.99).
        epsilon: OpenGV's threshold on the summed ``1 - cos`` reprojection errors of both views
            (paper 001: 3e-5, paper 000: 3e-4).
        refine: Levenberg-Marquardt refinement on the inliers (paper 001 Table 4).
        batch: the stopping rule is checked after every ``batch``-th sample (module docstring);
            the Python loop scores the hypotheses of that many samples in one call.
        backend: ``native`` or ``numpy`` (module docstring).
    """

    solver: str = "2pt"
    max_iterations: int = 1000
    confidence: float = 0.99
    epsilon: float = 3e-5
    refine: bool = False
    batch: int = 16
    backend: str = "native"

    def __post_init__(self) -> None:
        if self.solver not in SOLVERS:
            raise ValueError(f"solver must be one of {sorted(SOLVERS)}, got {self.solver!r}")
        if self.max_iterations < 1:
            raise ValueError(f"max_iterations must be >= 1, got {self.max_iterations}")
        if not 0.0 < self.confidence < 1.0:
            raise ValueError(f"confidence must lie in (0, 1), got {self.confidence}")
        threshold_from_opengv(self.epsilon)  # validates
        if self.batch < 1:
            raise ValueError(f"batch must be >= 1, got {self.batch}")
        if self.backend not in BACKENDS:
            raise ValueError(f"backend must be one of {list(BACKENDS)}, got {self.backend!r}")


@dataclass(frozen=True)
class RelativePose:
    """Result of :func:`estimate_relative_pose`.

    Attributes:
        ok: an estimate exists (False: ``reason`` says why; angles are NaN).
        alpha, psi: bearing of C in S's frame and ``yaw_C - yaw_S`` (radians, DESIGN.md).
        R: float64 ``[3, 3]`` rotation with ``x_C = R x_S + t`` (NaN if not ok).
        t: float64 ``[3]`` unit translation direction (NaN if not ok).
        inliers: bool ``[n]`` inlier mask over the input pairs.
        iterations: samples drawn.
        reason: empty when ok, else one of :data:`NO_ESTIMATE_REASONS`.
    """

    ok: bool
    alpha: float
    psi: float
    R: np.ndarray
    t: np.ndarray
    inliers: np.ndarray
    iterations: int
    reason: str = ""

    @property
    def n_inliers(self) -> int:
        """Number of inliers (0 without an estimate)."""
        return int(self.inliers.sum())


def _none(n: int, iterations: int, reason: str) -> RelativePose:
    nan = float("nan")
    return RelativePose(False, nan, nan, np.full((3, 3), nan), np.full(3, nan), np.zeros(n, bool),
                        iterations, reason)


def _samples(rng: np.random.Generator, n: int, k: int, count: int) -> np.ndarray:
    """int ``[count, k]`` samples of ``k`` distinct indices of ``[0, n)``, uniform over ordered
    k-tuples: index ``j`` is drawn from the ``n - j`` values left and shifted past the ones taken."""
    out = np.empty((count, k), dtype=np.int64)
    for j in range(k):
        r = rng.integers(0, n - j, size=count)
        for c in np.sort(out[:, :j], axis=1).T:   # ascending: each shift may enable the next
            r += r >= c
        out[:, j] = r
    return out


def _needed(inlier_ratio: float, k: int, confidence: float, cap: int) -> int:
    if inlier_ratio >= 1.0:
        return 1
    good = inlier_ratio ** k
    if good <= 0.0:
        return cap
    return int(min(cap, np.ceil(np.log(1.0 - confidence) / np.log1p(-good))))


def _loop(x1: np.ndarray, x2: np.ndarray, samples: np.ndarray, solve, errors, params: RansacParams
          ) -> tuple[int, tuple[np.ndarray, np.ndarray, np.ndarray] | None, int]:
    """The RANSAC loop in Python over int ``[m, k]`` samples, ``params.batch`` at a time: ``(best
    inlier count, (R, t, inlier mask) or None, samples processed)``. Within a batch the best is
    updated hypothesis by hypothesis in sample order (as the native loop does)."""
    n, k = x1.shape[0], samples.shape[1]
    eps = params.epsilon
    best_count, best_cost, best = -1, np.inf, None
    needed, drawn = samples.shape[0], 0
    while drawn < needed:
        chunk = samples[drawn:drawn + params.batch]
        drawn += len(chunk)
        hyp = [h for s in chunk for h in solve(x1[s], x2[s])]
        if not hyp:
            continue
        R = np.ascontiguousarray(np.stack([h[0] for h in hyp]))
        t = np.ascontiguousarray(np.stack([h[1] for h in hyp]))
        err = errors(R, t, x1, x2)
        inl = err < eps
        count = inl.sum(axis=1)
        cost = np.where(inl, err, 0.0).sum(axis=1)
        for h in range(len(hyp)):
            if count[h] > best_count or (count[h] == best_count and cost[h] < best_cost):
                best_count, best_cost, best = int(count[h]), float(cost[h]), (R[h], t[h], inl[h])
                needed = _needed(best_count / n, k, params.confidence, samples.shape[0])
    return best_count, best, drawn


def estimate_relative_pose(x1: np.ndarray, x2: np.ndarray, params: RansacParams = RansacParams(),
                           seed: int = 0) -> RelativePose:
    """Relative pose of C (bearings ``x2``) w.r.t. S (bearings ``x1``) by RANSAC.

    Args:
        x1, x2: float64 ``[n, 3]`` unit bearing vectors (mount frame) of matched features.
        params: solver and RANSAC settings.
        seed: seed of the sampling.

    Returns:
        A :class:`RelativePose`; ``ok=False`` (never an exception) with fewer matches than the
        solver needs (its minimal sample plus one for disambiguation) or without any hypothesis.

    Raises:
        ValueError: ``x1``/``x2`` not ``[n, 3]`` arrays of the same shape.
    """
    x1 = np.ascontiguousarray(x1, dtype=np.float64)
    x2 = np.ascontiguousarray(x2, dtype=np.float64)
    if x1.ndim != 2 or x1.shape[1:] != (3,) or x1.shape != x2.shape:
        raise ValueError(f"x1 and x2 must be float [n, 3] arrays of the same shape, got {x1.shape} "
                         f"and {x2.shape}")
    n = x1.shape[0]
    k, solve = SOLVERS[params.solver]
    if n < k + 1:
        return _none(n, 0, NO_ESTIMATE_REASONS[0])
    eps = params.epsilon
    thr = threshold_from_opengv(eps)   # the angle of one view's error at the threshold (refinement)
    samples = _samples(np.random.default_rng(seed), n, k, params.max_iterations)
    native = params.backend == "native"
    errors = opengv_errors if native else reprojection_errors
    if native and params.solver == "2pt":
        found, R, t, inl, drawn, best_count, _ = ransac_two_point(
            x1, x2, samples.astype(np.int32), eps, float(np.log(1.0 - params.confidence)),
            params.batch)
        best = (R, t, inl) if found else None
    else:
        best_count, best, drawn = _loop(x1, x2, samples, solve, errors, params)
    if best is None or best_count < k:
        return _none(n, drawn, NO_ESTIMATE_REASONS[1])
    R, t, inl = best
    front = cheirality(R, t, x1[inl], x2[inl])
    if 2 * int(front.sum()) < int(inl.sum()):
        t = -t
    if params.refine:  # refit on the pairs near the threshold, then reselect; a few rounds
        for _ in range(3):
            near = errors(R[None], t[None], x1, x2)[0] < 9.0 * eps  # 3x the angle
            R, t = refine(R, t, x1[near], x2[near], params.solver == "2pt", thr)
            R, t = np.ascontiguousarray(R), np.ascontiguousarray(t)
        inl = errors(R[None], t[None], x1, x2)[0] < eps
    alpha, psi = planar_pose(R, t)
    return RelativePose(True, alpha, psi, R, t, inl, drawn)
