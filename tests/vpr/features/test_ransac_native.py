"""The native RANSAC path (``vpr._native``) against the numpy / poselib reference path."""

from __future__ import annotations

import numpy as np
import pytest

from vpr._native import opengv_errors, planar_two_point, ransac_two_point
from vpr.data.camera_models import EquidistantFisheye
from vpr.features.geometry import reprojection_errors
from vpr.features.ransac import RansacParams, _samples, estimate_relative_pose
from vpr.features.solvers import five_point, two_point
from vpr.features.synthetic import synthetic_pair

CAMERA = EquidistantFisheye(size=(960, 960), fov_deg=185.0)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def test_opengv_errors_match_numpy() -> None:
    """Same errors as the numpy reference (to rounding), including the inf of parallel rays."""
    pair = synthetic_pair(CAMERA, n=400, outliers=0.3, tilt_deg=(2.0, 1.0), seed=5)
    hyps = [h for i in range(0, 60, 5) for h in five_point(pair.x1[i:i + 5], pair.x2[i:i + 5])]
    R = np.ascontiguousarray(np.stack([np.eye(3)] + [h[0] for h in hyps]))
    t = np.ascontiguousarray(np.stack([np.array([1.0, 0.0, 0.0])] + [h[1] for h in hyps]))
    x1, x2 = pair.x1.copy(), pair.x2.copy()
    x1[0] = x2[0] = (0.0, 0.0, 1.0)   # parallel rays under hypothesis 0 (R = I): no triangulation
    ref = reprojection_errors(R, t, x1, x2)
    got = opengv_errors(R, t, x1, x2)
    assert got.shape == ref.shape == (len(hyps) + 1, 400)
    assert np.array_equal(np.isinf(got), np.isinf(ref)) and np.isinf(got[0, 0])
    fin = np.isfinite(ref)
    np.testing.assert_allclose(got[fin], ref[fin], rtol=1e-9, atol=1e-12)
    assert np.array_equal(got < 3e-5, ref < 3e-5)


def test_planar_two_point_matches_poselib() -> None:
    """Exact samples (and noisy ones whose constraint has an exact solution): poselib's poses."""
    rng = np.random.default_rng(0)
    checked = 0
    for trial in range(300):
        th, ph = rng.uniform(-np.pi, np.pi, 2)
        R = np.array([[np.cos(th), -np.sin(th), 0.0], [np.sin(th), np.cos(th), 0.0], [0.0, 0.0, 1.0]])
        t = np.array([np.cos(ph), np.sin(ph), 0.0])
        X = 3.0 * rng.normal(size=(2, 3))
        x1, x2 = _unit(X), _unit(X @ R.T + t)
        if trial % 2:
            x2 = _unit(x2 + 0.003 * rng.normal(size=x2.shape))
        ref = two_point(x1, x2)
        Rn, tn = planar_two_point(x1, x2)
        if trial % 2 == 0:  # noise-free: the true pose is among the solutions
            assert any(np.allclose(Rn[j], R, atol=1e-9) and np.allclose(tn[j], t, atol=1e-9)
                       for j in range(len(Rn)))
        if len(ref) == 2 or trial % 2 == 0:  # two roots: the line meets the circle, no closest point
            assert len(Rn) == len(ref), trial
            for Rp, tp in ref:
                assert min(np.abs(Rp - Rn[j]).max() + np.abs(tp - tn[j]).max() for j in range(len(Rn))) < 1e-8
            checked += 1
    assert checked > 150
    with pytest.raises(ValueError, match="exactly 2"):
        planar_two_point(np.zeros((3, 3)), np.zeros((3, 3)))


@pytest.mark.parametrize("noise_px", [0.0, 1.0])
def test_native_two_point_ransac_matches_numpy(noise_px: float) -> None:
    """Same samples -> same samples drawn, inliers and pose (noise-free inliers: exactly; 1 px noise:
    the same pose within the test tolerances of issue 12). No translation along an axis: there
    (e.g. alpha = 0) poselib's solver inverts a singular matrix and returns inexact poses."""
    for seed in range(4):
        pair = synthetic_pair(CAMERA, n=300, alpha=-2.3 + 1.1 * seed, psi=1.5 - seed, distance=0.4,
                              noise_px=noise_px, outliers=0.3, seed=seed)
        nat = estimate_relative_pose(pair.x1, pair.x2, RansacParams(backend="native", batch=7), seed=seed)
        ref = estimate_relative_pose(pair.x1, pair.x2, RansacParams(backend="numpy", batch=7), seed=seed)
        assert nat.ok and ref.ok
        if noise_px == 0.0:
            assert nat.iterations == ref.iterations
            assert np.array_equal(nat.inliers, ref.inliers)
            np.testing.assert_allclose(nat.R, ref.R, atol=1e-9)
            np.testing.assert_allclose(nat.t, ref.t, atol=1e-9)
        else:
            assert abs(np.degrees((nat.psi - ref.psi + np.pi) % (2 * np.pi) - np.pi)) < 0.1
            assert abs(np.degrees((nat.alpha - ref.alpha + np.pi) % (2 * np.pi) - np.pi)) < 0.5
            assert abs(nat.n_inliers - ref.n_inliers) <= 0.05 * ref.n_inliers


def test_stopping_rule() -> None:
    """batch = 1 (OpenGV's rule): the loop stops at the first sample where the count drawn reaches
    log(1 - 0.99) / log(1 - w^2) of the best inlier ratio w (far fewer than 1000 here); otherwise
    the rule is checked after every batch-th sample. Native and numpy agree on both."""
    pair = synthetic_pair(CAMERA, n=300, noise_px=0.0, outliers=0.3, seed=2)
    one = estimate_relative_pose(pair.x1, pair.x2, RansacParams(backend="numpy", batch=1), seed=1)
    w = one.n_inliers / 300
    assert one.iterations <= int(np.ceil(np.log(0.01) / np.log1p(-w * w))) and one.iterations < 16
    for backend in ("native", "numpy"):
        assert estimate_relative_pose(pair.x1, pair.x2, RansacParams(backend=backend, batch=1),
                                      seed=1).iterations == one.iterations
        default = estimate_relative_pose(pair.x1, pair.x2, RansacParams(backend=backend), seed=1)
        assert default.iterations == 16
        assert estimate_relative_pose(pair.x1, pair.x2, RansacParams(backend=backend, batch=5),
                                      seed=1).iterations == 5 * int(np.ceil(one.iterations / 5))
        assert estimate_relative_pose(pair.x1, pair.x2, RansacParams(backend=backend, max_iterations=5),
                                      seed=1).iterations == 5


def test_five_point_native_scoring_matches_numpy() -> None:
    pair = synthetic_pair(CAMERA, n=300, noise_px=1.0, outliers=0.3, tilt_deg=(3.0, 0.0), seed=7)
    a = estimate_relative_pose(pair.x1, pair.x2, RansacParams(solver="5pt", backend="native"), seed=3)
    b = estimate_relative_pose(pair.x1, pair.x2, RansacParams(solver="5pt", backend="numpy"), seed=3)
    assert a.iterations == b.iterations and np.array_equal(a.inliers, b.inliers)
    np.testing.assert_allclose(a.R, b.R, atol=1e-12)


def test_native_input_checks() -> None:
    x = np.zeros((4, 3))
    with pytest.raises(ValueError, match="out of range"):
        ransac_two_point(x, x, np.array([[0, 4]], dtype=np.int32), 3e-5, np.log(0.01), 16)
    with pytest.raises(ValueError, match="same shape"):
        opengv_errors(np.eye(3)[None], np.zeros((1, 3)), x, np.zeros((3, 3)))
    with pytest.raises(ValueError, match="backend"):
        RansacParams(backend="cuda")
    with pytest.raises(ValueError, match="every"):
        ransac_two_point(x, x, np.array([[0, 1]], dtype=np.int32), 3e-5, np.log(0.01), 0)


def test_samples_are_distinct_and_uniform() -> None:
    s = _samples(np.random.default_rng(0), 3, 2, 30000)
    assert np.all(s[:, 0] != s[:, 1]) and s.min() == 0 and s.max() == 2
    tuples, counts = np.unique(s, axis=0, return_counts=True)
    assert len(tuples) == 6 and np.all(np.abs(counts / 30000 - 1 / 6) < 0.01)
    s5 = _samples(np.random.default_rng(1), 7, 5, 20000)
    assert np.all(np.diff(np.sort(s5, axis=1), axis=1) > 0)
    assert np.all(np.abs(np.bincount(s5[:, 4], minlength=7) / 20000 - 1 / 7) < 0.015)
