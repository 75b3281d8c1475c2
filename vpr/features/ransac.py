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

Samples are drawn and scored ``batch`` at a time, so at least ``batch`` samples are drawn (more
than OpenGV, which can stop after a handful at high inlier rates; RANSAC is not the slow stage).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vpr.features.geometry import planar_pose, reprojection_errors, threshold_from_opengv
from vpr.features.solvers import SOLVERS, cheirality, refine

__all__ = ["RansacParams", "RelativePose", "estimate_relative_pose", "NO_ESTIMATE_REASONS"]

#: why a pair has no estimate (``RelativePose.reason``)
NO_ESTIMATE_REASONS = ("too few matches", "no hypothesis")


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
        batch: samples scored together (at least this many are drawn).
    """

    solver: str = "2pt"
    max_iterations: int = 1000
    confidence: float = 0.99
    epsilon: float = 3e-5
    refine: bool = False
    batch: int = 16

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
    """int ``[count, k]`` samples of ``k`` distinct indices of ``[0, n)``."""
    out = np.empty((0, k), dtype=np.int64)
    while out.shape[0] < count:
        s = rng.integers(0, n, size=(2 * count, k))
        srt = np.sort(s, axis=1)
        s = s[np.all(srt[:, 1:] != srt[:, :-1], axis=1)]
        out = np.concatenate([out, s])
    return out[:count]


def _needed(inlier_ratio: float, k: int, confidence: float, cap: int) -> int:
    if inlier_ratio >= 1.0:
        return 1
    good = inlier_ratio ** k
    if good <= 0.0:
        return cap
    return int(min(cap, np.ceil(np.log(1.0 - confidence) / np.log1p(-good))))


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
    x1, x2 = np.asarray(x1, dtype=np.float64), np.asarray(x2, dtype=np.float64)
    if x1.ndim != 2 or x1.shape[1:] != (3,) or x1.shape != x2.shape:
        raise ValueError(f"x1 and x2 must be float [n, 3] arrays of the same shape, got {x1.shape} "
                         f"and {x2.shape}")
    n = x1.shape[0]
    k, solve = SOLVERS[params.solver]
    if n < k + 1:
        return _none(n, 0, NO_ESTIMATE_REASONS[0])
    eps = params.epsilon
    thr = threshold_from_opengv(eps)   # the angle of one view's error at the threshold (refinement)
    rng = np.random.default_rng(seed)
    best_count, best_err, best = -1, np.inf, None
    needed, drawn = params.max_iterations, 0
    while drawn < min(needed, params.max_iterations):
        m = min(params.batch, params.max_iterations - drawn)
        hyp = []
        for s in _samples(rng, n, k, m):
            hyp.extend(solve(x1[s], x2[s]))
        drawn += m
        if not hyp:
            continue
        R = np.stack([h[0] for h in hyp])
        t = np.stack([h[1] for h in hyp])
        err = reprojection_errors(R, t, x1, x2)
        inl = err < eps
        count = inl.sum(axis=1)
        cost = np.where(inl, err, 0.0).sum(axis=1)
        j = int(np.lexsort((cost, -count))[0])
        if count[j] > best_count or (count[j] == best_count and cost[j] < best_err):
            best_count, best_err, best = int(count[j]), float(cost[j]), (R[j], t[j], inl[j])
            needed = _needed(best_count / n, k, params.confidence, params.max_iterations)
    if best is None or best_count < k:
        return _none(n, drawn, NO_ESTIMATE_REASONS[1])
    R, t, inl = best
    front = cheirality(R, t, x1[inl], x2[inl])
    if 2 * int(front.sum()) < int(inl.sum()):
        t = -t
    if params.refine:  # refit on the pairs near the threshold, then reselect; a few rounds
        for _ in range(3):
            near = reprojection_errors(R[None], t[None], x1, x2)[0] < 9.0 * eps  # 3x the angle
            R, t = refine(R, t, x1[near], x2[near], params.solver == "2pt", thr)
        inl = reprojection_errors(R[None], t[None], x1, x2)[0] < eps
    alpha, psi = planar_pose(R, t)
    return RelativePose(True, alpha, psi, R, t, inl, drawn)
