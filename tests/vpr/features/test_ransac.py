"""Two-point and five-point RANSAC on synthetic bearings with a known pose (issue 12 "Must show")."""

from __future__ import annotations

import numpy as np
import pytest

from vpr.data.camera_models import EquidistantFisheye
from vpr.features.geometry import UPRIGHT, planar_pose, reprojection_errors
from vpr.features.ransac import RansacParams, estimate_relative_pose
from vpr.features.solvers import five_point, two_point
from vpr.features.synthetic import synthetic_pair

# an 880-pixel image disc like paper 001's camera: 1 px ~ 0.2 deg
CAMERA = EquidistantFisheye(size=(960, 960), fov_deg=185.0)


def _errors(pair, result) -> tuple[float, float]:
    """(|psi error|, angle between estimated and true translation direction), degrees."""
    dpsi = abs((result.psi - pair.psi + np.pi) % (2 * np.pi) - np.pi)
    pos = -result.R.T @ result.t
    true = pair.position / np.linalg.norm(pair.position)
    return float(np.degrees(dpsi)), float(np.degrees(np.arccos(np.clip(pos @ true, -1.0, 1.0))))


@pytest.mark.parametrize("solver,tilt", [("2pt", (0.0, 0.0)), ("5pt", (0.0, 0.0)), ("5pt", (3.0, 0.0)),
                                         ("5pt", (0.0, 3.0))])
def test_recovers_pose_with_noise_and_outliers(solver: str, tilt: tuple[float, float]) -> None:
    """1 px noise, 30% outliers: psi within 0.1 deg, translation direction within 0.5 deg."""
    for seed in range(4):
        pair = synthetic_pair(CAMERA, n=500, alpha=-2.5 + 1.3 * seed, psi=2.9 - 1.7 * seed, distance=0.5,
                              tilt_deg=tilt, noise_px=1.0, outliers=0.3, seed=seed)
        r = estimate_relative_pose(pair.x1, pair.x2, RansacParams(solver=solver, refine=True), seed=seed)
        assert r.ok and r.reason == ""
        dpsi, dt = _errors(pair, r)
        assert dpsi < 0.1 and dt < 0.5, (solver, tilt, seed, dpsi, dt)
        # the inliers are (nearly all) true correspondences, and most true ones are found
        assert (r.inliers & ~pair.inlier).sum() <= 3
        assert r.n_inliers >= 0.7 * pair.inlier.sum()


def test_two_point_breaks_under_tilt_five_point_does_not() -> None:
    """3 deg tilt violates the planar model: the two-point bearing is off, the five-point one is not."""
    err2, err5 = [], []
    for seed in range(4):
        pair = synthetic_pair(CAMERA, n=500, alpha=0.4 + seed, psi=1.0, distance=0.5, tilt_deg=(3.0, 0.0),
                              seed=seed)
        for solver, errs in (("2pt", err2), ("5pt", err5)):
            r = estimate_relative_pose(pair.x1, pair.x2, RansacParams(solver=solver), seed=seed)
            errs.append(abs((r.alpha - pair.alpha + np.pi) % (2 * np.pi) - np.pi))
    assert np.degrees(np.median(err5)) < 2.0
    assert np.median(err2) > 2.0 * np.median(err5)


def test_minimal_solvers_return_the_true_pose_without_noise() -> None:
    pair = synthetic_pair(CAMERA, n=5, noise_px=0.0, outliers=0.0, seed=3, tilt_deg=(2.0, -1.0))
    assert any(np.allclose(R, pair.R, atol=1e-8) and np.allclose(t, pair.t, atol=1e-8)
               for R, t in five_point(pair.x1, pair.x2))
    planar = synthetic_pair(CAMERA, n=2, noise_px=0.0, outliers=0.0, seed=4)
    sols = two_point(planar.x1, planar.x2)
    assert any(np.allclose(R, planar.R, atol=1e-8) and np.allclose(t, planar.t, atol=1e-8) for R, t in sols)
    # the upright mapping is a rotation taking mount z (up) to poselib's y axis
    assert np.allclose(UPRIGHT @ UPRIGHT.T, np.eye(3)) and np.allclose(UPRIGHT @ [0, 0, 1], [0, 1, 0])


def test_planar_pose_follows_design_conventions() -> None:
    """C 1 m to S's left, turned by +90 deg: alpha = +90 deg, psi = +90 deg."""
    Rc = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # C's orientation in S
    c = np.array([0.0, 1.0, 0.0])
    alpha, psi = planar_pose(Rc.T, -Rc.T @ c)
    assert np.isclose(alpha, np.pi / 2) and np.isclose(psi, np.pi / 2)


def test_no_estimate_is_a_result_not_an_exception() -> None:
    pair = synthetic_pair(CAMERA, n=5, seed=0)
    for solver, n in (("2pt", 2), ("5pt", 5)):
        r = estimate_relative_pose(pair.x1[:n], pair.x2[:n], RansacParams(solver=solver))
        assert not r.ok and r.reason == "too few matches" and np.isnan(r.alpha) and np.isnan(r.psi)
        assert r.n_inliers == 0
    r = estimate_relative_pose(np.zeros((0, 3)), np.zeros((0, 3)))
    assert not r.ok


def test_same_seed_same_result_and_bad_input() -> None:
    pair = synthetic_pair(CAMERA, n=200, seed=5)
    p = RansacParams(solver="5pt")
    a, b = (estimate_relative_pose(pair.x1, pair.x2, p, seed=9) for _ in range(2))
    assert a.alpha == b.alpha and a.psi == b.psi and np.array_equal(a.inliers, b.inliers)
    with pytest.raises(ValueError, match=r"\[n, 3\]"):
        estimate_relative_pose(pair.x1[:, :2], pair.x2[:, :2])
    with pytest.raises(ValueError, match="solver"):
        RansacParams(solver="7pt")
    with pytest.raises(ValueError, match="epsilon"):
        RansacParams(epsilon=2.0)


def _opengv_error(R: np.ndarray, t: np.ndarray, f1: np.ndarray, f2: np.ndarray) -> float:
    """OpenGV's ``triangulate2`` + reprojection score of one pair, written out step by step."""
    R12, t12 = R.T, -R.T @ t                     # C's orientation and position in S's frame
    f2u = R12 @ f2
    A = np.array([[f1 @ f1, -(f1 @ f2u)], [f1 @ f2u, -(f2u @ f2u)]])
    lam = np.linalg.solve(A, np.array([t12 @ f1, t12 @ f2u]))
    p = (lam[0] * f1 + t12 + lam[1] * f2u) / 2.0
    r1 = p / np.linalg.norm(p)
    p2 = R12.T @ (p - t12)
    return float((1.0 - f1 @ r1) + (1.0 - f2 @ (p2 / np.linalg.norm(p2))))


def test_reprojection_errors_match_opengv_and_enforce_cheirality() -> None:
    pair = synthetic_pair(CAMERA, n=40, noise_px=1.0, outliers=0.3, seed=2, tilt_deg=(1.0, 2.0))
    R = np.stack([pair.R, pair.R])
    t = np.stack([pair.t, -pair.t])              # the true pose and its mirrored translation
    err = reprojection_errors(R, t, pair.x1, pair.x2)
    want = [[_opengv_error(R[k], t[k], a, b) for a, b in zip(pair.x1, pair.x2, strict=True)]
            for k in range(2)]
    assert err.shape == (2, 40) and np.allclose(err, want, rtol=1e-9, atol=1e-12)
    # true correspondences with 1 px noise (~0.2 deg) pass paper 000's 3e-4; outliers do not
    assert np.all(err[0][pair.inlier] < 3e-4) and np.mean(err[0][~pair.inlier] < 3e-4) < 0.1
    # the same epipolar geometry with the translation reversed puts the points behind the cameras
    assert np.all(err[1][pair.inlier] > 0.5)
