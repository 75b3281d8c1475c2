"""Tests of vpr.holistic.compass.VisualCompass: pure rotations, backends, inputs and errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vpr.data.angles import column_angle, wrap_angle
from vpr.holistic.compass import CompassParams, VisualCompass
from vpr.holistic.synthetic import random_scene, render, smooth_noise_panorama

BACKENDS = ["native", "torch", "numpy"]


@pytest.fixture(scope="module")
def scene_image() -> np.ndarray:
    return render(random_scene(seed=11), 0.1, -0.2, 0.3)


@pytest.fixture(scope="module")
def compasses() -> dict[str, VisualCompass]:
    return {b: VisualCompass(backend=b) for b in BACKENDS}


def test_all_shifts_recovered_native(scene_image, compasses):
    """Pure rotation by k columns (np.roll): psi_col = -k mod w for every one of the w shifts."""
    w = scene_image.shape[1]
    maps = np.stack([np.roll(scene_image, k, axis=1) for k in range(w)])
    d, psi = compasses["native"].distances(scene_image, maps, query_role="snapshot", return_psi=True)
    want = column_angle(-np.arange(w), w)
    np.testing.assert_allclose(psi, want, atol=1e-12)
    np.testing.assert_allclose(d, 0.0, atol=1e-6)


@pytest.mark.parametrize("backend", ["torch", "numpy"])
def test_shifts_recovered_other_backends(scene_image, compasses, backend):
    for k in (0, 1, 47, 144, 200, 287):
        r = compasses[backend].estimate(scene_image, np.roll(scene_image, k, axis=1))
        assert r.psi_col == (-k) % 288 and r.distance == pytest.approx(0.0, abs=1e-6)
        assert r.psi == pytest.approx(wrap_angle(-2 * np.pi * k / 288))


@given(st.integers(0, 287), st.integers(0, 2**31 - 1))
@settings(max_examples=15, deadline=None)
def test_rolled_noise_property(k, seed):
    img = smooth_noise_panorama(np.random.default_rng(seed))
    r = VisualCompass(backend="native").estimate(np.roll(img, k, axis=1), img)
    assert r.psi_col == k


def test_backends_agree_on_realistic_pairs(compasses):
    rng = np.random.default_rng(4)
    same, rel = [], []
    for n in range(8):
        scene = random_scene(seed=100 + n)
        s = render(scene, 0.0, 0.0, rng.uniform(-3, 3))
        c = render(scene, rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-3, 3))
        ref = compasses["numpy"].estimate(s, c)
        for b in ("native", "torch"):
            r = compasses[b].estimate(s, c)
            same.append(r.psi_col == ref.psi_col)
            if b == "torch":
                rel.append(abs(r.distance - ref.distance) / ref.distance)
    assert np.mean(same) >= 0.95
    assert max(rel) < 0.01


def test_batch_matches_single_and_roles(compasses):
    rng = np.random.default_rng(5)
    q = smooth_noise_panorama(rng)
    maps = np.stack([np.roll(q, 3 * k, axis=1) for k in range(4)] + [smooth_noise_panorama(rng)])
    for b in ("native", "numpy"):
        vc = compasses[b]
        d, psi = vc.distances(q, maps, return_psi=True)
        assert d.dtype == np.float32 and d.shape == (5,)
        for n, m in enumerate(maps):
            r = vc.estimate(m, q)
            assert r.psi == pytest.approx(psi[n]) and r.distance == pytest.approx(d[n], abs=1e-6)
        d2 = vc.distances(q, list(maps), query_role="snapshot")
        np.testing.assert_allclose(d2, [vc.estimate(q, m).distance for m in maps], atol=1e-6)


@pytest.mark.parametrize("backend", BACKENDS)
def test_constant_zero_and_float_inputs(backend):
    vc = VisualCompass(backend=backend)
    zero = np.zeros((48, 288), np.uint8)
    flat = np.full((48, 288), 0.5, np.float32)
    for a, b in ((zero, zero), (flat, flat), (zero, flat)):
        r = vc.estimate(a, b)
        assert r.psi_col == 0 and r.distance == pytest.approx(0.0, abs=1e-6)
    img = smooth_noise_panorama(np.random.default_rng(0))
    r8 = vc.estimate(img, np.roll(img, 9, axis=1))
    rf = vc.estimate(img.astype(np.float32) / 255, np.roll(img, 9, axis=1).astype(np.float32) / 255)
    assert r8.psi_col == rf.psi_col == 279


def test_colour_format():
    scene = random_scene(seed=2)
    img = render(scene, 0.0, 0.0, 0.0, fmt="pano384")
    assert img.shape == (64, 384, 3)
    for b in ("native", "numpy"):
        r = VisualCompass(CompassParams(format="pano384"), backend=b).estimate(img, np.roll(img, 20, axis=1))
        assert r.psi_col == 364 and r.distance == pytest.approx(0.0, abs=1e-6)


def test_errors():
    vc = VisualCompass(backend="numpy")
    good = np.zeros((48, 288), np.uint8)
    with pytest.raises(TypeError, match="planes"):
        CompassParams(planes=7)
    with pytest.raises(TypeError, match="params: expected CompassParams"):
        VisualCompass({"n_planes": 7})
    with pytest.raises(ValueError, match=r"backend 'cuda'; expected one of \['native', 'torch', 'numpy'\]"):
        VisualCompass(backend="cuda")
    with pytest.raises(ValueError, match="threads"):
        VisualCompass(backend="numpy", threads=-1)
    with pytest.raises(ValueError, match="distance"):
        VisualCompass(CompassParams(distance="l2"))
    with pytest.raises(ValueError, match="argument 'current'.*shape"):
        vc.estimate(good, np.zeros((48, 287), np.uint8))
    with pytest.raises(ValueError, match="argument 'snapshot'.*dtype"):
        vc.estimate(good.astype(np.float64), good)
    bad = good.astype(np.float32)
    bad[3, 4] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        vc.estimate(good, bad)
    with pytest.raises(ValueError, match="channel"):
        vc.estimate(np.zeros((48, 288, 3), np.uint8), good)
    with pytest.raises(ValueError, match="maps"):
        vc.distances(good, np.zeros((2, 48, 100), np.uint8))
    with pytest.raises(ValueError, match="query_role"):
        vc.distances(good, good[None], query_role="map")
