"""Bearing vectors and relative-pose geometry of the sparse-feature baselines.

Frames (DESIGN.md conventions): the camera mount frame has x = robot forward, y = left, z = up.
Keypoints of a raw fisheye image become unit bearing vectors through the camera model stored in
the dataset (:mod:`vpr.data.camera_models`); keypoints of an unfolded panorama through the format's
row elevations and column azimuths.

A relative pose is ``(R, t)`` with ``x_C = R x_S + t`` for the bearings ``x_S`` of the snapshot S
and ``x_C`` of the current view C (poselib's convention ``x2 = R x1 + t``, scale-free ``t``). Then
C's position in S's frame is ``-R^T t`` and C's orientation in S's frame is ``R^T``: the planar
pose of DESIGN.md is ``alpha = atan2`` of that position's (y, x), ``psi`` = the yaw of ``R^T``.
"""

from __future__ import annotations

import numpy as np

from vpr.data.camera_models import CameraModel
from vpr.data.formats import PanoramaFormat

__all__ = ["fisheye_mask", "mask_roi", "fisheye_bearings", "panorama_bearings", "planar_pose",
           "essential", "reprojection_errors", "threshold_from_opengv", "UPRIGHT"]

#: maps mount-frame bearings to poselib's "upright" frame (vertical = camera y): ``b' = M b``
UPRIGHT = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


def fisheye_mask(camera: CameraModel, min_elevation_deg: float = 0.0) -> np.ndarray:
    """uint8 ``[h, w]`` detection mask of a raw fisheye image: 255 where features may be detected.

    Paper 001 Section 2.3.1: the disc of the image above the horizon; pixels that see below
    ``min_elevation_deg`` (the floor and the robot chassis around the lens) or lie outside the
    field of view are 0.
    """
    w, h = camera.size
    v, u = np.mgrid[0:h, 0:w]
    dirs = camera.unproject(np.stack([u.ravel(), v.ravel()], axis=1).astype(np.float64))
    elev = np.arcsin(np.clip(dirs[:, 2], -1.0, 1.0))
    ok = camera.in_fov(dirs) & (elev >= np.deg2rad(min_elevation_deg))
    # unproject is the model's inverse only inside the image circle: check the round trip
    back = camera.project(dirs)
    ok &= np.hypot(back[:, 0] - u.ravel(), back[:, 1] - v.ravel()) < 0.5
    return np.where(ok, 255, 0).astype(np.uint8).reshape(h, w)


def mask_roi(mask: np.ndarray, margin: int = 32) -> tuple[slice, slice]:
    """``(rows, cols)`` slices of the bounding box of a detection mask's nonzero pixels, widened by
    ``margin`` pixels on every side and clipped to the image.

    Detecting inside this region of interest instead of the full frame skips the pixels that no
    feature can come from (a camera frame larger than its image circle, e.g. paper 001's
    1280x1024 frame around an 880-pixel disc). The margin keeps the pixels that detectors read
    around a keypoint (ORB's 31-pixel edge threshold and patch, SIFT's first blur radii).

    Raises:
        ValueError: ``mask`` is not 2-D, or ``margin`` is negative.
    """
    m = np.asarray(mask)
    if m.ndim != 2 or margin < 0:
        raise ValueError(f"mask must be 2-D and margin >= 0, got shape {m.shape}, margin {margin}")
    rows, cols = np.nonzero(m.any(axis=1))[0], np.nonzero(m.any(axis=0))[0]
    if rows.size == 0:
        return slice(0, 0), slice(0, 0)
    h, w = m.shape
    return (slice(max(0, int(rows[0]) - margin), min(h, int(rows[-1]) + 1 + margin)),
            slice(max(0, int(cols[0]) - margin), min(w, int(cols[-1]) + 1 + margin)))


def fisheye_bearings(camera: CameraModel, keypoints: np.ndarray) -> np.ndarray:
    """float64 ``[n, 3]`` unit bearings (mount frame) of float ``[n, 2]`` pixel keypoints ``(u, v)``."""
    kp = np.asarray(keypoints, dtype=np.float64).reshape(-1, 2)
    return camera.unproject(kp)


def panorama_bearings(fmt: PanoramaFormat, keypoints: np.ndarray) -> np.ndarray:
    """float64 ``[n, 3]`` unit bearings of ``[n, 2]`` keypoints ``(column, row)`` of a panorama.

    Column ``j`` is azimuth ``2*pi*j/w``, rows interpolate the format's row elevations linearly.
    """
    kp = np.asarray(keypoints, dtype=np.float64).reshape(-1, 2)
    az = 2.0 * np.pi * kp[:, 0] / fmt.width
    rows = np.arange(fmt.height, dtype=np.float64)
    el = np.interp(kp[:, 1], rows, fmt.elevations)
    ce = np.cos(el)
    return np.stack([ce * np.cos(az), ce * np.sin(az), np.sin(el)], axis=1)


def planar_pose(R: np.ndarray, t: np.ndarray) -> tuple[float, float]:
    """``(alpha, psi)`` radians in ``[-pi, pi)`` of a pose ``x_C = R x_S + t`` projected on the floor.

    ``alpha`` is NaN when the translation has no horizontal component.
    """
    pos = -np.asarray(R).T @ np.asarray(t, dtype=np.float64)
    rt = np.asarray(R).T
    psi = float(np.arctan2(rt[1, 0], rt[0, 0]))
    alpha = float(np.arctan2(pos[1], pos[0])) if np.hypot(pos[0], pos[1]) > 1e-12 else float("nan")
    wrap = lambda a: float((a + np.pi) % (2 * np.pi) - np.pi)  # noqa: E731
    return wrap(alpha), wrap(psi)


def essential(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """float64 ``[..., 3, 3]`` essential matrices ``[t]_x R`` of ``R [..., 3, 3]``, ``t [..., 3]``."""
    t = np.asarray(t, dtype=np.float64)
    tx = np.zeros(t.shape[:-1] + (3, 3))
    tx[..., 0, 1], tx[..., 0, 2] = -t[..., 2], t[..., 1]
    tx[..., 1, 0], tx[..., 1, 2] = t[..., 2], -t[..., 0]
    tx[..., 2, 0], tx[..., 2, 1] = -t[..., 1], t[..., 0]
    return tx @ np.asarray(R, dtype=np.float64)


def reprojection_errors(R: np.ndarray, t: np.ndarray, x1: np.ndarray, x2: np.ndarray) -> np.ndarray:
    """OpenGV's RANSAC error of every pair under every pose hypothesis (papers 000 and 001).

    OpenGV's ``CentralRelativePoseSacProblem`` triangulates each pair with ``triangulate2`` (the
    midpoint of the closest points of the two rays), reprojects the point into both cameras and
    scores ``(1 - f1.r1) + (1 - f2.r2)`` for the bearings ``f`` and the reprojected unit vectors
    ``r``; a pair is an inlier when the score is below the threshold (paper 001: 3e-5, paper 000:
    3e-4). A point that triangulates behind a camera reprojects to the opposite direction, so the
    test also enforces cheirality. Parallel rays (no triangulation) give ``inf``.

    Args:
        R: float64 ``[k, 3, 3]`` rotations, ``t``: float64 ``[k, 3]`` translations of ``k``
            hypotheses ``x_C = R x_S + t``.
        x1, x2: float64 ``[n, 3]`` unit bearings of the snapshot S and the current view C.

    Returns:
        float64 ``[k, n]`` scores in ``[0, 4]`` (or ``inf``).
    """
    R = np.asarray(R, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64)
    t12 = -np.einsum("kji,kj->ki", R, t)                 # C's position in S: -R^T t
    f2u = np.einsum("kji,nj->kni", R, x2)                # C's bearings in S's axes: R^T x2
    c = np.einsum("ni,kni->kn", x1, f2u)
    b0 = x1 @ t12.T                                      # [n, k]
    b1 = np.einsum("ki,kni->kn", t12, f2u)
    with np.errstate(divide="ignore", invalid="ignore"):
        det = c * c - 1.0                                # det of [[1, -c], [c, -1]]
        l0 = (c * b1 - b0.T) / det
        l1 = (b1 - c * b0.T) / det
        p = 0.5 * (l0[..., None] * x1[None] + t12[:, None, :] + l1[..., None] * f2u)
        e1 = 1.0 - np.einsum("ni,kni->kn", x1, p) / np.linalg.norm(p, axis=2)
        q = p - t12[:, None, :]
        e2 = 1.0 - np.einsum("kni,kni->kn", f2u, q) / np.linalg.norm(q, axis=2)
        err = e1 + e2
    return np.where(np.isfinite(err), err, np.inf)


def threshold_from_opengv(epsilon: float = 3e-5) -> float:
    """Angular inlier threshold (radians) equivalent to OpenGV's ``1 - cos(angle) <= epsilon``.

    Paper 001 Section 2.3.2 uses ``epsilon = 3e-5`` (about 0.44 degrees).
    """
    if not 0.0 < epsilon < 1.0:
        raise ValueError(f"epsilon must lie in (0, 1), got {epsilon}")
    return float(np.arccos(1.0 - epsilon))
