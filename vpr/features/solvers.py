"""Minimal relative-pose solvers on bearing vectors (poselib 2.0.5) and their refinement.

- ``two_point``: planar motion (rotation about the vertical z axis, translation in the floor
  plane), poselib's ``relpose_upright_planar_2pt`` in its "upright" frame (vertical = camera y):
  bearings go in as ``M b``, poses come back as ``R = M^T R' M``, ``t = M^T t'``
  (:data:`vpr.features.geometry.UPRIGHT`; DESIGN.md "Third-party facts").
- ``five_point``: general motion, poselib's ``relpose_5pt`` (Nister / Stewenius), which accepts
  bearings below the equator (z < 0).

Both return ``list[(R [3, 3], t [3])]`` with ``x_C = R x_S + t`` and ``|t| = 1``.
:func:`refine` is the non-linear refit of one pose on its inliers (paper 001 Table 4 uses OpenGV's
Levenberg-Marquardt; here scipy's trust-region least squares with a robust loss), with the planar
solver's two degrees of freedom kept planar.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import poselib
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from vpr.features.geometry import UPRIGHT, essential

__all__ = ["Pose", "two_point", "five_point", "SOLVERS", "refine", "cheirality"]

Pose = tuple[np.ndarray, np.ndarray]


def _poses(found) -> list[Pose]:
    out = []
    for p in found:
        t = np.asarray(p.t, dtype=np.float64)
        n = np.linalg.norm(t)
        if n > 1e-12 and np.all(np.isfinite(p.R)):
            out.append((np.asarray(p.R, dtype=np.float64), t / n))
    return out


def two_point(x1: np.ndarray, x2: np.ndarray) -> list[Pose]:
    """Planar-motion poses from 2 bearing pairs (float64 ``[2, 3]`` each, mount frame)."""
    found = poselib.relpose_upright_planar_2pt(x1 @ UPRIGHT.T, x2 @ UPRIGHT.T)
    return [(UPRIGHT.T @ R @ UPRIGHT, UPRIGHT.T @ t) for R, t in _poses(found)]


def five_point(x1: np.ndarray, x2: np.ndarray) -> list[Pose]:
    """General poses from 5 bearing pairs (float64 ``[5, 3]`` each, mount frame)."""
    return _poses(poselib.relpose_5pt(x1, x2))


#: solver name -> (minimal sample size, solver)
SOLVERS: dict[str, tuple[int, Callable[[np.ndarray, np.ndarray], list[Pose]]]] = {
    "2pt": (2, two_point),
    "5pt": (5, five_point),
}


def cheirality(R: np.ndarray, t: np.ndarray, x1: np.ndarray, x2: np.ndarray) -> np.ndarray:
    """bool ``[n]``: the pair triangulates in front of both cameras (positive depths).

    Least-squares depths of ``l2 x2 = l1 R x1 + t`` for unit bearings ``x1, x2 [n, 3]``.
    """
    a = x1 @ R.T
    c = np.einsum("ni,ni->n", a, x2)
    at, bt = a @ t, x2 @ t
    det = np.maximum(1.0 - c * c, 1e-12)
    l1 = (-at + c * bt) / det
    l2 = (bt - c * at) / det
    return (l1 > 0) & (l2 > 0)


def _residuals(E: np.ndarray, x1: np.ndarray, x2: np.ndarray) -> np.ndarray:
    ex1, etx2 = x1 @ E.T, x2 @ E
    num = np.einsum("ni,ni->n", ex1, x2)
    return num / np.sqrt(np.maximum(np.sum(ex1 ** 2, 1) + np.sum(etx2 ** 2, 1), 1e-30))


def _unit(az: float, el: float) -> np.ndarray:
    return np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])


def refine(R: np.ndarray, t: np.ndarray, x1: np.ndarray, x2: np.ndarray, planar: bool,
           scale: float, max_iterations: int = 50) -> Pose:
    """Robust least-squares refit of ``(R, t)`` on candidate pairs ``x1, x2 [n, 3]``.

    Minimises the Sampson-type epipolar residual ``x2.E x1 / sqrt(|E x1|^2 + |E^T x2|^2)`` (about
    the angular error, radians) with a soft-L1 loss of scale ``scale`` (radians), so that pairs
    just outside the RANSAC threshold still pull and outliers do not. Planar: yaw and translation
    azimuth only; otherwise rotation vector plus translation direction. The pose is returned
    unchanged when there are too few pairs or the fit does not lower the cost.
    """
    n_par = 2 if planar else 5
    if x1.shape[0] < n_par + 1:
        return R, t
    if planar:
        p0 = np.array([np.arctan2(R[1, 0], R[0, 0]), np.arctan2(t[1], t[0])])

        def pose(p: np.ndarray) -> Pose:
            return Rotation.from_euler("z", p[0]).as_matrix(), _unit(p[1], 0.0)
    else:
        p0 = np.concatenate([Rotation.from_matrix(R).as_rotvec(),
                             [np.arctan2(t[1], t[0]), np.arcsin(np.clip(t[2], -1.0, 1.0))]])

        def pose(p: np.ndarray) -> Pose:
            return Rotation.from_rotvec(p[:3]).as_matrix(), _unit(p[3], p[4])

    def fun(p: np.ndarray) -> np.ndarray:
        Rp, tp = pose(p)
        return _residuals(essential(Rp, tp), x1, x2)

    fit0 = least_squares(fun, p0, method="trf", loss="soft_l1", f_scale=scale, max_nfev=1)
    fit = least_squares(fun, p0, method="trf", loss="soft_l1", f_scale=scale,
                        max_nfev=max_iterations)
    if not np.all(np.isfinite(fit.x)) or fit.cost > fit0.cost:
        return R, t
    Rn, tn = pose(fit.x)
    if np.dot(tn, t) < 0:  # keep the hemisphere of the RANSAC translation
        tn = -tn
    return Rn, tn
