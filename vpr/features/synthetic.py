"""Synthetic bearing correspondences with a known relative pose, through a camera model.

For the solver tests and benchmarks: random scene points around the snapshot camera S (an indoor
room: 0.5-4 m away, above the floor), a current camera C moved in the floor plane and optionally
tilted, the points' pixels in both images (the camera model's projection), pixel noise, a fraction
of outliers (random pixels inside the image circle), and the bearings back through the model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from vpr.data.camera_models import CameraModel

__all__ = ["SyntheticPair", "synthetic_pair"]


@dataclass(frozen=True)
class SyntheticPair:
    """Correspondences of one synthetic image pair.

    Attributes:
        x1, x2: float64 ``[n, 3]`` unit bearings (mount frame) in S and C.
        inlier: bool ``[n]``: True for true correspondences, False for outliers.
        R, t: true pose ``x_C = R x_S + t`` (``t`` unit length).
        alpha, psi: true planar bearing and orientation (radians).
        position: float64 ``[3]`` C's position in S's frame (metres).
    """

    x1: np.ndarray
    x2: np.ndarray
    inlier: np.ndarray
    R: np.ndarray
    t: np.ndarray
    alpha: float
    psi: float
    position: np.ndarray


def synthetic_pair(camera: CameraModel, n: int = 300, alpha: float = 0.7, psi: float = 1.2,
                   distance: float = 0.3, tilt_deg: tuple[float, float] = (0.0, 0.0),
                   noise_px: float = 1.0, outliers: float = 0.3, seed: int = 0) -> SyntheticPair:
    """``n`` correspondences (``outliers`` of them wrong) between S and a moved, rotated C.

    Args:
        camera: the fisheye model (projection and unprojection of both views).
        alpha, psi: true bearing of C in S's frame and ``yaw_C - yaw_S`` (radians).
        distance: |S->C| in metres (in the floor plane).
        tilt_deg: C's extra tilt about its x then y axis, degrees (0: planar motion).
        noise_px: standard deviation of the Gaussian pixel noise on both views.
        outliers: fraction of pairs whose C pixel is random.
    """
    if n < 1 or not 0.0 <= outliers < 1.0:
        raise ValueError(f"need n >= 1 and outliers in [0, 1), got n={n}, outliers={outliers}")
    rng = np.random.default_rng(seed)
    Rc = Rotation.from_euler("z", psi).as_matrix() @ Rotation.from_euler(
        "xy", np.deg2rad(tilt_deg)).as_matrix()          # C's orientation in S's frame
    c = distance * np.array([np.cos(alpha), np.sin(alpha), 0.0])
    pts = np.empty((0, 3))
    while pts.shape[0] < n:                              # points seen by both cameras
        m = 4 * n
        az, el = rng.uniform(0, 2 * np.pi, m), rng.uniform(np.deg2rad(5), np.deg2rad(80), m)
        r = rng.uniform(0.5, 4.0, m)
        p = r[:, None] * np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], 1)
        pc = (p - c) @ Rc                                # R_c^T (p - c), row-wise
        ok = camera.in_fov(p) & camera.in_fov(pc) & (pc[:, 2] > 0.05 * np.linalg.norm(pc, axis=1))
        pts = np.concatenate([pts, p[ok]])
    p = pts[:n]
    pc = (p - c) @ Rc
    u1 = camera.project(p) + rng.normal(0, noise_px, (n, 2))
    u2 = camera.project(pc) + rng.normal(0, noise_px, (n, 2))
    bad = rng.random(n) < outliers
    if bad.any():                                        # random pixels above C's horizon
        az, el = rng.uniform(0, 2 * np.pi, bad.sum()), rng.uniform(0.1, 1.4, bad.sum())
        u2[bad] = camera.project(np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az),
                                           np.sin(el)], 1))
    R = Rc.T
    t = -Rc.T @ c
    return SyntheticPair(camera.unproject(u1), camera.unproject(u2), ~bad, R, t / np.linalg.norm(t),
                         float(alpha), float(psi), c)
