"""Tests of vpr.holistic.minwarping.MinWarping: geometry on analytic scenes, backends, options, errors."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vpr.data.angles import wrap_angle
from vpr.holistic.minwarping import PRESETS, MinWarping, MinWarpingParams
from vpr.holistic.synthetic import random_scene, relative_pose, render, smooth_noise_panorama

STEP = 2 * np.pi / 96


def scene_pairs(n: int, seed: int) -> list[tuple[np.ndarray, np.ndarray, float, float]]:
    """Well-conditioned pairs: landmarks all around at 1.5-3 m, 0.2-0.5 m apart, random headings."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        scene = random_scene(seed=seed * 1000 + k)
        ps = (0.0, 0.0, rng.uniform(-np.pi, np.pi))
        r, th = rng.uniform(0.2, 0.5), rng.uniform(-np.pi, np.pi)
        pc = (r * np.cos(th), r * np.sin(th), rng.uniform(-np.pi, np.pi))
        out.append((render(scene, *ps), render(scene, *pc), *relative_pose(ps, pc)))
    return out


@pytest.fixture(scope="module")
def pairs():
    return scene_pairs(12, seed=1)


@pytest.fixture(scope="module")
def native_results(pairs):
    mw = MinWarping()
    return [mw.estimate(s, c, return_grid=True) for s, c, _, _ in pairs]


@pytest.fixture(scope="module")
def numpy_results(pairs):
    mw = MinWarping(backend="numpy")
    return [mw.estimate(s, c, return_grid=True) for s, c, _, _ in pairs]


def _errors(results, pairs):
    ea = [abs(wrap_angle(r.alpha - a)) for r, (_, _, a, _) in zip(results, pairs, strict=True)]
    ep = [abs(wrap_angle(r.psi - p)) for r, (_, _, _, p) in zip(results, pairs, strict=True)]
    return np.array(ea), np.array(ep)


@pytest.mark.parametrize("which", ["native", "numpy"])
def test_geometry_on_analytic_scenes(which, pairs, native_results, numpy_results):
    """psi within one search step, alpha within two, on well-conditioned configurations."""
    results = native_results if which == "native" else numpy_results
    ea, ep = _errors(results, pairs)
    assert np.all(ep <= STEP + 1e-9), np.degrees(ep)
    assert np.all(ea <= 2 * STEP + 1e-9), np.degrees(ea)
    for r in results:
        assert r.home_vector == pytest.approx(wrap_angle(r.alpha + np.pi - r.psi))
        assert -np.pi <= r.alpha < np.pi and -np.pi <= r.psi < np.pi
        assert 0.0 < r.distance < 1.0 and r.grid.shape == (96, 96)
        assert r.distance == pytest.approx(r.grid.min())


def test_torch_agrees_with_numpy(pairs, numpy_results):
    mw = MinWarping(backend="torch")
    for (s, c, _, _), ref in zip(pairs[:3], numpy_results, strict=False):
        r = mw.estimate(s, c)
        assert (r.alpha_col, r.psi_col) == (ref.alpha_col, ref.psi_col)
        assert r.distance == pytest.approx(ref.distance, rel=1e-4)


def test_native_close_to_numpy(native_results, numpy_results):
    """The native kernel quantises (8-bit inputs, 8-bit planes, see vpr.holistic.backends.native):
    regression guard."""
    same = np.mean([(a.alpha_col, a.psi_col) == (b.alpha_col, b.psi_col)
                    for a, b in zip(native_results, numpy_results, strict=True)])
    psi_same = np.mean([a.psi_col == b.psi_col for a, b in zip(native_results, numpy_results, strict=True)])
    rel = np.array([abs(a.distance - b.distance) / b.distance
                    for a, b in zip(native_results, numpy_results, strict=True)])
    assert psi_same >= 0.9 and same >= 0.75 and np.median(rel) < 0.05


def test_native_meets_agreement_target(native_results, numpy_results):
    same = np.mean([(a.alpha_col, a.psi_col) == (b.alpha_col, b.psi_col)
                    for a, b in zip(native_results, numpy_results, strict=True)])
    rel = max(abs(a.distance - b.distance) / b.distance
              for a, b in zip(native_results, numpy_results, strict=True))
    assert same >= 0.95 and rel < 0.01


def test_compass_acceleration_and_presets(pairs):
    s, c, alpha, psi = pairs[0]
    fast = MinWarping.preset("fast", backend="numpy")
    assert fast.keep_psi == 29 and fast.params.compass_fraction == 0.3
    r = fast.estimate(s, c, return_grid=True)
    assert np.isfinite(r.grid).any(axis=0).sum() == 29 and r.distance == pytest.approx(np.min(r.grid))
    assert abs(wrap_angle(r.psi - psi)) <= STEP + 1e-9
    assert set(PRESETS) >= {"default", "fleer", "offermann", "fast"}
    assert MinWarping.preset("offermann").params.fine_search
    assert replace(MinWarpingParams.preset("fleer"), n_psi=48).n_psi == 48
    assert MinWarping.preset("fleer", format="pano384").geometry.fmt.name == "pano384"
    with pytest.raises(ValueError, match="expected one of"):
        MinWarping.preset("warp9000")


def test_presets_differ_and_follow_the_papers():
    """Every preset is its own configuration; ``fleer`` is paper 001 Table B.19 as published."""
    params = list(PRESETS.values())
    assert len(set(params)) == len(params)
    fleer = PRESETS["fleer"]
    assert (fleer.n_alpha, fleer.n_psi, fleer.n_planes, fleer.max_factor, fleer.max_threshold) == (
        96, 96, 9, 2.0, 2.5)  # fmt: skip
    assert (fleer.compass_fraction, fleer.distance, fleer.fine_search) == (0.3, "mean", False)
    assert (fleer.rho_min, fleer.rho_max) == (0.0, 100.0)
    # Sec. 2.2.1: histogram equalisation; Table B.19: edge values saturate at the pixel scale
    assert fleer.equalize and fleer.edge_clip == pytest.approx(127 / 2310.72)
    assert PRESETS["default"] == MinWarpingParams()
    fast = PRESETS["fast"]
    assert fast.compass_fraction == 0.3 and fast.distance == "nsad" and not fast.symmetric
    assert PRESETS["offermann"].symmetric and PRESETS["offermann"].fine_search


def test_edge_clip_agrees_across_backends(pairs):
    """The saturation is preprocessing: every backend searches the same clipped images."""
    s, c, _, _ = pairs[1]
    p = replace(PRESETS["fleer"], compass_fraction=None)
    ref = MinWarping(p, backend="numpy").estimate(s, c)
    nat = MinWarping(p, backend="native").estimate(s, c)
    assert (nat.alpha, nat.psi) == pytest.approx((ref.alpha, ref.psi), abs=1e-6)
    assert nat.distance == pytest.approx(ref.distance, rel=0.02)
    plain = MinWarping(replace(p, edge_clip=None), backend="numpy").estimate(s, c)
    assert plain.distance != pytest.approx(ref.distance, rel=1e-4)  # the clip reaches the search


def test_fine_search_improves_and_is_seeded(pairs):
    s, c, alpha, psi = pairs[2]
    coarse = MinWarping(backend="numpy").estimate(s, c)
    fine = MinWarping(MinWarpingParams(fine_search=True, seed=3), backend="numpy")
    r1, r2 = fine.estimate(s, c), fine.estimate(s, c)
    assert r1 == r2 and r1.distance <= coarse.distance
    assert abs(wrap_angle(r1.psi - psi)) <= STEP and abs(wrap_angle(r1.alpha - alpha)) <= 2 * STEP
    rn = MinWarping(MinWarpingParams(fine_search=True, seed=3)).estimate(s, c)
    assert abs(wrap_angle(rn.psi - r1.psi)) <= STEP


def test_symmetric_search_is_role_consistent(pairs):
    s, c, alpha, psi = pairs[3]
    mw = MinWarping(MinWarpingParams(symmetric=True), backend="numpy")
    fwd, bwd = mw.estimate(s, c), mw.estimate(c, s)
    # swapped roles: (alpha', psi') = (alpha + pi - psi, -psi)
    assert bwd.psi == pytest.approx(wrap_angle(-fwd.psi))
    assert bwd.alpha == pytest.approx(wrap_angle(fwd.alpha + np.pi - fwd.psi))
    assert bwd.distance == pytest.approx(fwd.distance)
    assert abs(wrap_angle(fwd.psi - psi)) <= STEP and abs(wrap_angle(fwd.alpha - alpha)) <= 2 * STEP
    rn = MinWarping(MinWarpingParams(symmetric=True, fine_search=True)).estimate(s, c)
    assert abs(wrap_angle(rn.psi - psi)) <= STEP


def _offermann_from_scratch(mw: MinWarping, s: np.ndarray, c: np.ndarray) -> tuple[int, int, float]:
    """The symmetric + fine search spelled out: two stacks built from the images, fresh draws."""
    a, b = mw.geometry.pair(s, c)
    fwd, bwd = mw.backend.stack(a, b), mw.backend.stack(b, a)
    prm, w = mw.params, mw.width
    grid = fwd.search(None, True).grid
    g2 = bwd.search(None, True).grid
    a2, p2 = np.meshgrid(np.arange(prm.n_alpha), np.arange(prm.n_psi), indexing="ij")
    ac2, pc2 = (a2 * 3 + w // 2 - p2 * 3) % w, (-p2 * 3) % w
    total = grid + g2[np.rint(ac2 / 3).astype(int) % prm.n_alpha, np.rint(pc2 / 3).astype(int) % prm.n_psi]
    ai, pi = divmod(int(np.argmin(total)), prm.n_psi)
    ac, pc, score = ai * 3, pi * 3, float(total[ai, pi])
    rng = np.random.default_rng(prm.seed)
    std, n = prm.fine_std * w, prm.fine_samples
    extra = np.stack([np.rint(rng.normal(ac, std, n)), np.rint(rng.normal(pc, std, n))], axis=1)
    extra = extra.astype(int) % w
    swapped = np.stack([(extra[:, 0] + w // 2 - extra[:, 1]) % w, (-extra[:, 1]) % w], axis=1)
    sc = fwd.scores(extra) + bwd.scores(swapped)
    best = int(np.argmin(sc))
    if sc[best] < score:
        ac, pc, score = int(extra[best, 0]), int(extra[best, 1]), float(sc[best])
    return ac, pc, score / (2 * w)


def test_offermann_preset_equals_the_search_from_scratch(pairs):
    """The swapped stack (transposed planes) and the fine-search draws made once change nothing."""
    mw = MinWarping.preset("offermann")
    for s, c, _, _ in pairs[:4]:
        r = mw.estimate(s, c)
        assert (r.alpha_col, r.psi_col, r.distance) == _offermann_from_scratch(mw, s, c)


@pytest.mark.parametrize(
    ("symmetric", "fine", "fraction"),
    [(True, False, 0.3), (True, True, 0.3), (False, True, None), (False, True, 0.3)],
)
def test_native_whole_search_equals_the_python_search(pairs, symmetric, fine, fraction):
    """Stack.estimate / estimate_batch (one native call) against search_stacks on stacks built from
    the images (compass acceleration: the swapped pair's compass sums are shared, reversed)."""
    prm = MinWarpingParams(symmetric=symmetric, fine_search=fine, compass_fraction=fraction)
    mw = MinWarping(prm)
    for s, c, _, _ in pairs[:3]:
        a, b = mw.geometry.pair(s, c)
        want = mw.search_stacks(mw.backend.stack(a, b), mw.backend.stack(b, a) if symmetric else None)
        assert mw.estimate(s, c) == want
        # with its grid (one native call when symmetric): the same estimate and grid, bit for bit
        got = mw.estimate(s, c, return_grid=True)
        full = mw.search_stacks(mw.backend.stack(a, b), mw.backend.stack(b, a) if symmetric else None, True)
        assert (got.alpha_col, got.psi_col, got.distance) == (full.alpha_col, full.psi_col, full.distance)
        assert np.array_equal(got.grid, full.grid) and got.grid.shape == (prm.n_alpha, prm.n_psi)
    d, alpha, psi = mw.distances(pairs[0][1], np.stack([p[0] for p in pairs[:4]]), return_pose=True)
    for i, (s, _, _, _) in enumerate(pairs[:4]):
        r = mw.estimate(s, pairs[0][1])
        assert (d[i], alpha[i], psi[i]) == (np.float32(r.distance), r.alpha, r.psi)


def test_estimate_with_grid_needs_the_symmetric_search(pairs):
    mw = MinWarping(MinWarpingParams(fine_search=True))
    a, b = mw.geometry.pair(pairs[0][0], pairs[0][1])
    with pytest.raises(ValueError, match="needs the symmetric search"):
        mw.backend.stack(a, b).estimate_with_grid(mw.search_plan())


@pytest.mark.parametrize("backend", ["native", "numpy"])
def test_batch_distances_match_estimate(backend, pairs):
    mw = MinWarping(backend=backend, threads=2)
    q = pairs[0][1]
    n = 4 if backend == "native" else 2
    maps = np.stack([p[0] for p in pairs[:n]])
    d, alpha, psi = mw.distances(q, maps, return_pose=True)
    assert d.dtype == np.float32 and d.shape == (n,)
    for n, m in enumerate(maps):
        r = mw.estimate(m, q)
        assert r.distance == pytest.approx(d[n], rel=1e-5, abs=1e-6)
        assert r.alpha == pytest.approx(alpha[n]) and r.psi == pytest.approx(psi[n])
    ds = mw.distances(q, maps, query_role="snapshot")
    np.testing.assert_allclose(ds, [mw.estimate(q, m).distance for m in maps], rtol=1e-5, atol=1e-6)
    assert d[0] == d.min()  # the map taken at the same place is the closest


def test_torch_batch(pairs):
    mw = MinWarping(backend="torch")
    q, maps = pairs[0][1], np.stack([p[0] for p in pairs[:2]])
    d = mw.distances(q, maps)
    np.testing.assert_allclose(d, [mw.estimate(m, q).distance for m in maps], rtol=1e-5)


@pytest.mark.parametrize("backend", ["native", "torch", "numpy"])
def test_constant_and_zero_images(backend):
    mw = MinWarping(backend=backend)
    zero = np.zeros((48, 288), np.uint8)
    flat = np.full((48, 288), 0.7, np.float32)
    img = smooth_noise_panorama(np.random.default_rng(0))
    cases = ((zero, zero), (flat, zero), (flat, flat))
    for a, b in cases[1:] if backend == "torch" else cases:
        r = mw.estimate(a, b)
        assert (r.alpha_col, r.psi_col, r.distance) == (0, 0, 0.0)
    r = mw.estimate(zero, img) if backend != "torch" else r
    assert np.isfinite(r.distance) and 0.0 <= r.distance <= 1.0


def test_parameters_and_errors():
    assert MinWarpingParams().n_alpha == 96 and MinWarpingParams().distance == "nsad"
    good = np.zeros((48, 288), np.uint8)
    with pytest.raises(TypeError, match="n_alfa"):
        MinWarpingParams(n_alfa=96)
    with pytest.raises(TypeError, match="params: expected MinWarpingParams"):
        MinWarping({"n_alpha": 96})
    with pytest.raises(ValueError, match="multiple of n_alpha"):
        MinWarping(MinWarpingParams(n_alpha=100))
    with pytest.raises(ValueError, match="multiple of n_psi"):
        MinWarping(MinWarpingParams(n_psi=7), backend="numpy")
    with pytest.raises(ValueError, match="compass_fraction"):
        MinWarping(MinWarpingParams(compass_fraction=1.5))
    with pytest.raises(ValueError, match="unknown panorama format"):
        MinWarping(MinWarpingParams(format="pano1000"))
    with pytest.raises(ValueError, match=r"backend 'cuda'; expected one of \['native', 'torch', 'numpy'\]"):
        MinWarping(backend="cuda")
    with pytest.raises(ValueError, match="threads"):
        MinWarping(backend="numpy", threads=-2)
    with pytest.raises(TypeError, match="device"):
        MinWarping(backend="numpy", device=0)
    mw = MinWarping(backend="numpy")
    with pytest.raises(ValueError, match="argument 'current'"):
        mw.estimate(good, np.zeros((48, 287), np.uint8))
    with pytest.raises(ValueError, match="argument 'snapshot'"):
        mw.estimate(np.zeros((47, 288), np.uint8), good)
    nan = np.zeros((48, 288), np.float32)
    nan[0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        MinWarping().estimate(good, nan)
    with pytest.raises(ValueError, match="dtype"):
        mw.estimate(good.astype(np.int16), good)
    with pytest.raises(TypeError, match="numpy array"):
        mw.estimate("snapshot.png", good)


def test_custom_elevations_and_width():
    """A custom format: 144 columns, 24 rows; grid must divide the width."""
    from vpr.data.formats import PanoramaFormat

    elev = np.deg2rad(np.linspace(70, 0, 24))
    fmt = PanoramaFormat("small", 144, 1, elev)
    scene = random_scene(seed=5)
    s, c = render(scene, 0, 0, 0, fmt=fmt), render(scene, 0.3, 0.0, 0.5, fmt=fmt)
    for b in ("native", "numpy"):
        r = MinWarping(MinWarpingParams(format=fmt, n_alpha=48, n_psi=48), backend=b).estimate(s, c)
        assert abs(wrap_angle(r.psi - 0.5)) <= 2 * np.pi / 48
    elev = tuple(np.deg2rad(75 * (1 - np.arange(48) / 47)))
    r2 = MinWarping(MinWarpingParams(elevations=elev), backend="numpy")
    assert r2.geometry.fmt.height == 48


def test_colour_backends_agree():
    rng = np.random.default_rng(0)
    s = np.stack([smooth_noise_panorama(rng, 64, 384) for _ in range(3)], axis=-1)
    c = np.roll(s, 17, axis=1)
    c[..., 1] = np.roll(c[..., 1], 2, axis=0)
    colour = MinWarpingParams(format="pano384")
    ref = MinWarping(colour, backend="numpy").estimate(s, c)
    for b in ("native", "torch"):
        r = MinWarping(colour, backend=b).estimate(s, c)
        assert (r.alpha_col, r.psi_col) == (ref.alpha_col, ref.psi_col)
        assert r.distance == pytest.approx(ref.distance, rel=0.01)  # channels averaged, D in [0, 1]


def test_torch_device_cuda(request):
    torch = pytest.importorskip("torch")
    if not torch.cuda.is_available():
        pytest.skip("no CUDA device")
    pairs, numpy_results = request.getfixturevalue("pairs"), request.getfixturevalue("numpy_results")
    s, c, _, _ = pairs[0]
    r = MinWarping(backend="torch", device="cuda").estimate(s, c)
    assert (r.alpha_col, r.psi_col) == (numpy_results[0].alpha_col, numpy_results[0].psi_col)
    assert r.distance == pytest.approx(numpy_results[0].distance, rel=1e-4)


def _small_format():
    from vpr.data.formats import PanoramaFormat

    return PanoramaFormat("tiny", 16, 1, np.deg2rad(np.linspace(60.0, 0.0, 7)))


@given(
    st.sampled_from(["random", "zero", "constant", "rolled"]),
    st.integers(0, 2**31 - 1),
    st.sampled_from(["nsad", "nsada", "mean"]),
)
@settings(max_examples=30, deadline=None)
def test_small_images_never_crash_and_track_reference(kind, seed, distance):
    """Hypothesis: tiny random / degenerate images through every backend, against the numpy reference."""
    rng = np.random.default_rng(seed)
    s = rng.integers(0, 256, (7, 16), dtype=np.uint8)
    c = {
        "random": rng.integers(0, 256, (7, 16), dtype=np.uint8),
        "zero": np.zeros_like(s),
        "constant": np.full_like(s, int(rng.integers(256))),
        "rolled": np.roll(s, 2 * int(rng.integers(8)), 1),
    }[kind]
    fmt = _small_format()
    prm = MinWarpingParams(format=fmt, n_alpha=8, n_psi=8, distance=distance)
    ref = MinWarping(prm, backend="numpy").estimate(s, c, True)
    for b in ("native", "torch"):
        r = MinWarping(prm, backend=b).estimate(s, c, True)
        assert 0 <= r.alpha_col < 16 and 0 <= r.psi_col < 16 and 0.0 <= r.distance <= 1.0
        tol = 1e-5 if b == "torch" else 0.03  # native: 8-bit inputs and planes
        np.testing.assert_allclose(r.grid, ref.grid, atol=tol)
        if kind == "rolled":
            assert r.psi_col == ref.psi_col and r.distance == pytest.approx(0.0, abs=1e-6)


def test_missing_native_extension_is_a_clear_error(monkeypatch):
    import sys

    from vpr.holistic.compass import VisualCompass

    monkeypatch.setitem(sys.modules, "vpr.holistic.backends.native", None)  # import raises ImportError
    with pytest.raises(ValueError, match="backend 'native' is unavailable.*pip install"):
        MinWarping()
    with pytest.raises(ValueError, match="backend='numpy'"):
        VisualCompass()
    assert MinWarping(backend="numpy").options.backend == "numpy"


@pytest.mark.slow
def test_mujoco_renders_geometry():
    """MuJoCo renders of the Computer Lab (rig camera, random headings, 0.4-0.8 m apart).

    Measured (30 pairs, seed 0): default bearing median 5.6 deg / p95 37 deg, psi median 1.7 / p95
    7.8 deg; symmetric: bearing 2.1 / 7.1 deg, psi 1.1 / 2.0 deg. On the 12 pairs asserted here:
    psi within one step 67% (default) / 100% (symmetric), bearing median 9.9 / 2.6 deg.
    """
    mujoco = pytest.importorskip("mujoco")
    try:
        from sim.render.renderer import PanoramaRenderer
        from sim.world.builder import build_scene

        scene = build_scene("computer_lab")
        data = mujoco.MjData(scene.model)
        mujoco.mj_forward(scene.model, data)
        renderer = PanoramaRenderer(scene.model, list(scene.camera_names), face_size=128)
    except Exception as exc:  # no GL context on this machine, or the scene API moved
        pytest.skip(f"MuJoCo rendering unavailable: {exc}")
    x0, y0, _ = scene.default_pose
    rng = np.random.default_rng(0)
    mw, mws = MinWarping(), MinWarping(MinWarpingParams(symmetric=True))
    err = []
    with renderer:
        while len(err) < 12:
            ps = (x0, y0, rng.uniform(-3, 3))
            d, th = rng.uniform(0.4, 0.8), rng.uniform(-np.pi, np.pi)
            pc = (x0 + d * np.cos(th), y0 + d * np.sin(th), rng.uniform(-3, 3))
            try:
                scene.check_pose(pc[0], pc[1])
            except ValueError:
                continue
            imgs = []
            for pose in (ps, pc):
                scene.set_rig_pose(data, *pose)
                imgs.append(renderer.render(data, "pano288"))
            alpha, psi = relative_pose(ps, pc)
            row = []
            for m in (mw, mws):
                r = m.estimate(*imgs)
                row += [abs(wrap_angle(r.alpha - alpha)), abs(wrap_angle(r.psi - psi))]
            err.append(row)
    e = np.degrees(np.array(err))
    assert np.mean(e[:, 1] <= 3.75) >= 0.5 and np.median(e[:, 0]) <= 15.0  # default
    assert np.mean(e[:, 3] <= 3.75) >= 0.75 and np.median(e[:, 2]) <= 7.5  # symmetric


@pytest.mark.parametrize("edge_filter", [True, False])
def test_fused_native_estimate_equals_the_grid_path(pairs, edge_filter):
    # the homing agent's mirror check takes the fused search and asks for the grid only sometimes:
    # both paths must give the same estimate, bit for bit
    mw = MinWarping(MinWarpingParams(symmetric=True, edge_filter=edge_filter))
    for s, c, _, _ in pairs:
        fused, full = mw.estimate(s, c), mw.estimate(s, c, return_grid=True)
        assert fused.grid is None and full.grid is not None
        assert (fused.alpha_col, fused.psi_col, fused.distance, fused.home_vector, fused.psi) == (
            full.alpha_col, full.psi_col, full.distance, full.home_vector, full.psi)  # fmt: skip
