"""Torch backend (vpr.holistic.backends.torch_planes*) against the numpy reference and a direct-loop
oracle."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from vpr.data.formats import get_format
from vpr.holistic import reference as ref
from vpr.holistic.backends import torch_planes as wt
from vpr.holistic.backends import torch_search as wts
from vpr.holistic.backends.torch_modules import CompassDistance, MinWarpingDistance
from vpr.holistic.preprocessing import edge_filter
from vpr.holistic.scale_planes import compass_scales, magnification_tables, minwarping_scales
from vpr.holistic.synthetic import random_scene, render
from vpr.holistic.template import build_template


def _tables(h: int, scales=None):
    return magnification_tables(np.linspace(1.2, -0.05, h), scales or minwarping_scales())


def _images(rng: np.random.Generator, b: int, h: int, w: int, c: int) -> np.ndarray:
    return rng.standard_normal((b, h, w, c)).astype(np.float32)


def _t(x: np.ndarray) -> torch.Tensor:
    """numpy ``[B, h, w, c]`` -> torch ``[B, c, h, w]``."""
    return torch.from_numpy(np.ascontiguousarray(x.transpose(0, 3, 1, 2)))


def _oracle_grid(stack: np.ndarray, template, alphas, psis) -> np.ndarray:
    """Direct loops over the definition: ``[len(alphas), len(psis)]``."""
    w = stack.shape[-1]
    out = np.zeros((len(alphas), len(psis)))
    for ia, ac in enumerate(alphas):
        for ip, pc in enumerate(psis):
            for i in range(w):
                sh, pl = template.entries((i - ac) % w)
                if sh.size:
                    out[ia, ip] += stack[pl, i, (i + sh - pc) % w].min()
    return out


# ------------------------------------------------------------------------------------------ stack


@pytest.mark.parametrize("distance", ["nsad", "nsada", "mean"])
@pytest.mark.parametrize(("h", "w", "c"), [(3, 8, 1), (5, 12, 3), (8, 16, 1), (6, 24, 2)])
def test_stack_matches_reference(distance, h, w, c):
    rng = np.random.default_rng(h * w + c)
    tab = _tables(h)
    s, cur = _images(rng, 2, h, w, c), _images(rng, 2, h, w, c)
    got = wt.scale_plane_stack(_t(s), _t(cur), tab, distance)
    assert got.shape == (2, 9, w, w) and got.dtype == torch.float32
    for b in range(2):
        want = ref.scale_plane_stack(s[b], cur[b], tab, distance)
        np.testing.assert_allclose(got[b].numpy(), want, atol=1e-5)
    assert float(got.min()) >= 0 and float(got.max()) <= 1 + 1e-6


def test_stack_float64_follows_input():
    rng = np.random.default_rng(1)
    tab = _tables(4)
    s, c = _t(_images(rng, 1, 4, 8, 1)).double(), _t(_images(rng, 1, 4, 8, 1)).double()
    got = wt.scale_plane_stack(s, c, tab)
    assert got.dtype == torch.float64
    want = ref.scale_plane_stack(s[0].permute(1, 2, 0).numpy(), c[0].permute(1, 2, 0).numpy(), tab)
    np.testing.assert_allclose(got[0].numpy(), want, atol=1e-12)


def test_stack_all_zero_images_are_defined():
    tab = _tables(4)
    z = torch.zeros(1, 1, 4, 8)
    assert torch.all(wt.scale_plane_stack(z, z, tab) == 0)


# ------------------------------------------------------------------------------------- compass


@pytest.mark.parametrize("w", [8, 12, 16, 24])
def test_compass_matches_reference(w):
    rng = np.random.default_rng(w)
    tab = _tables(5, compass_scales())
    s, c = _images(rng, 3, 5, w, 1), _images(rng, 3, 5, w, 1)
    stack = wt.scale_plane_stack(_t(s), _t(c), tab)
    sums = wt.compass_sums(stack)
    psi, dist = wt.compass(_t(s), _t(c), tab)
    for b in range(3):
        want = ref.compass_sums(ref.scale_plane_stack(s[b], c[b], tab))
        np.testing.assert_allclose(sums[b].numpy(), want, atol=1e-4)
        assert int(psi[b]) == int(np.argmin(want))
        assert float(dist[b]) == pytest.approx(want.min() / w, abs=1e-6)


def test_compass_recovers_every_rotation():
    rng = np.random.default_rng(3)
    w = 24
    tab = _tables(6, compass_scales())
    s = _images(rng, 1, 6, w, 1)
    shifted = np.stack([np.roll(s[0], -k, axis=1) for k in range(w)])  # C(j) = S(j + k): psi = k
    psi, dist = wt.compass(_t(np.repeat(s, w, 0)), _t(shifted), tab)
    assert psi.tolist() == list(range(w))
    assert torch.all(dist < 1e-6)


# -------------------------------------------------------------------------------------- search


@pytest.mark.parametrize(("w", "n_alpha", "n_psi"), [(8, 8, 8), (12, 6, 12), (16, 8, 16), (24, 12, 8)])
def test_search_matches_reference(w, n_alpha, n_psi):
    rng = np.random.default_rng(w + n_alpha)
    tab, tpl = _tables(5), build_template(w, minwarping_scales())
    s, c = _images(rng, 3, 5, w, 1), _images(rng, 3, 5, w, 1)
    stacks = np.stack([ref.scale_plane_stack(s[b], c[b], tab) for b in range(3)])
    a, p, score, grid = wts.search(torch.from_numpy(stacks), tpl, n_alpha, n_psi)
    a32, p32, _, grid32 = wts.search(wt.scale_plane_stack(_t(s), _t(c), tab), tpl, n_alpha, n_psi)
    for b in range(3):
        ra, rp, rs, rg = ref.search(stacks[b], tpl, n_alpha, n_psi)
        np.testing.assert_allclose(grid[b].numpy(), rg, atol=1e-10)
        # float32 (on the CPU the native float kernel): image distances d = score / w within 1e-5
        np.testing.assert_allclose(grid32[b].numpy() / w, rg / w, atol=1e-5)
        assert (int(a[b]), int(p[b])) == (ra, rp) == (int(a32[b]), int(p32[b]))
        assert float(score[b]) == pytest.approx(rs, abs=1e-10)


@pytest.mark.slow
def test_float32_search_at_benchmark_size_equals_reference():
    """288 x 48 (pano288 after the edge filter), 96 x 96, 9 planes, float32 on the CPU (the native
    float kernels: stack, grid and fine-search pairs) against the numpy reference: stack and image
    distances d = score / w within 1e-5, the same optimum."""
    from vpr.holistic.bench import bench_pairs

    tab = magnification_tables(get_format("pano288").edge_filtered().elevations, minwarping_scales())
    tpl = build_template(288, minwarping_scales())
    for raw_s, raw_c in bench_pairs(2, seed=3):
        s, c = edge_filter(raw_s), edge_filter(raw_c)  # float32 [47, 288, 1]
        want_stack = ref.scale_plane_stack(s, c, tab)
        stack = wt.scale_plane_stack(_t(s[None]), _t(c[None]), tab)
        np.testing.assert_allclose(stack[0].numpy(), want_stack, atol=1e-5)
        ra, rp, rs, rg = ref.search(want_stack, tpl, 96, 96)
        a, p, score, grid = wts.search(stack, tpl, 96, 96)
        np.testing.assert_allclose(grid[0].numpy() / 288, rg / 288, atol=1e-5)
        assert (int(a[0]), int(p[0])) == (ra, rp)
        pairs = torch.tensor([[ra * 3 + 1, rp * 3 - 2], [5, 100], [287, 0]])
        full = ref.search(want_stack, tpl, 288, 288)[3]  # every (alpha_col, psi_col)
        want = [full[int(x), int(y) % 288] for x, y in pairs]
        np.testing.assert_allclose(wts.scores_at(stack, tpl, pairs)[0].numpy() / 288, np.array(want) / 288,
                                   atol=1e-5)  # fmt: skip


@pytest.mark.parametrize("keep", [1, 3, 8])
def test_compass_acceleration_matches_reference(keep):
    rng = np.random.default_rng(keep)
    w = 16
    tab, tpl = _tables(4), build_template(w, minwarping_scales())
    stacks = np.stack([ref.scale_plane_stack(*_images(rng, 2, 4, w, 1), tab) for _ in range(2)])
    a, p, score, grid = wts.search(torch.from_numpy(stacks), tpl, 8, 8, keep_psi=keep)
    for b in range(2):
        ra, rp, rs, rg = ref.search(stacks[b], tpl, 8, 8, keep_psi=keep)
        np.testing.assert_array_equal(np.isinf(grid[b].numpy()), np.isinf(rg))
        np.testing.assert_allclose(grid[b].numpy()[np.isfinite(rg)], rg[np.isfinite(rg)], atol=1e-10)
        assert (int(a[b]), int(p[b])) == (ra, rp)


def test_search_grid_not_dividing_width_matches_oracle():
    rng = np.random.default_rng(5)
    w = 12
    tpl = build_template(w, minwarping_scales())
    stack = rng.random((1, 9, w, w))
    _, _, _, grid = wts.search(torch.from_numpy(stack), tpl, 5, 7)
    want = _oracle_grid(stack[0], tpl, [a * w // 5 for a in range(5)], [p * w // 7 for p in range(7)])
    np.testing.assert_allclose(grid[0].numpy(), want, atol=1e-10)


def test_compass_acceleration_grid_not_dividing_width():
    rng = np.random.default_rng(12)
    w = 12
    tpl = build_template(w, minwarping_scales())
    stack = rng.random((2, 9, w, w))
    for temperature in (None, 1e-9):
        _, _, _, grid = wts.search(torch.from_numpy(stack), tpl, 5, 7, keep_psi=3, temperature=temperature)
        for b in range(2):
            psis = [p * w // 7 for p in range(7)]
            coarse = ref.compass_sums(stack[b])[psis]
            kept = np.argsort(coarse, kind="stable")[:3]
            want = _oracle_grid(stack[b], tpl, [a * w // 5 for a in range(5)], psis)
            got = grid[b].numpy()
            assert np.isfinite(got[:, kept]).all() and np.isinf(np.delete(got, kept, axis=1)).all()
            np.testing.assert_allclose(got[:, kept], want[:, kept], atol=1e-6)


def test_scores_at_matches_reference():
    rng = np.random.default_rng(6)
    w = 16
    tpl = build_template(w, minwarping_scales())
    stacks = rng.random((2, 9, w, w))
    pairs = rng.integers(-40, 40, size=(50, 2))
    got = wts.scores_at(torch.from_numpy(stacks), tpl, torch.from_numpy(pairs))
    for b in range(2):
        np.testing.assert_allclose(got[b].numpy(), ref.scores_at(stacks[b], tpl, pairs), atol=1e-10)


def test_empty_template_columns_contribute_zero():
    rng = np.random.default_rng(7)
    w = 16
    tpl = build_template(w, minwarping_scales(), rho_min=0.3, rho_max=0.5)
    assert np.any(np.diff(tpl.offsets) == 0)
    stack = rng.random((9, w, w))
    _, _, _, grid = wts.search(torch.from_numpy(stack[None]), tpl, 8, 8)
    np.testing.assert_allclose(grid[0].numpy(), ref.search(stack, tpl, 8, 8)[3], atol=1e-10)


def test_batch_equals_single_pairs():
    rng = np.random.default_rng(8)
    w = 24
    tab, tpl = _tables(6), build_template(w, minwarping_scales())
    s, c = _t(_images(rng, 4, 6, w, 1)), _t(_images(rng, 4, 6, w, 1))
    stack = wt.scale_plane_stack(s, c, tab)
    batch = wts.search(stack, tpl, 12, 12, keep_psi=5)
    for b in range(4):
        single = wts.search(wt.scale_plane_stack(s[b : b + 1], c[b : b + 1], tab), tpl, 12, 12, keep_psi=5)
        for x, y in zip(batch, single, strict=True):
            torch.testing.assert_close(x[b : b + 1], y, atol=1e-5, rtol=0)


def test_temperature_to_zero_approaches_hard_min():
    rng = np.random.default_rng(9)
    w = 16
    tpl = build_template(w, minwarping_scales())
    stack = torch.from_numpy(rng.random((2, 9, w, w)))
    _, _, hard, hard_grid = wts.search(stack, tpl, 8, 8)
    errs = []
    for t in (1e-1, 1e-2, 1e-3, 1e-4):
        _, _, soft, soft_grid = wts.search(stack, tpl, 8, 8, temperature=t)
        assert torch.all(soft <= hard + 1e-12)  # a soft-min never exceeds the hard min
        errs.append(float((soft_grid - hard_grid).abs().max()))
    assert errs == sorted(errs, reverse=True) and errs[-1] < w * 1e-3


def test_soft_argmin_pose():
    grid = torch.full((3, 8, 16), 10.0)
    grid[0, 2, 3] = 0.0
    grid[1, 0, 15] = 0.0
    grid[2, 7, 8] = 0.0
    alpha, psi = wts.soft_argmin_pose(grid, 0.01)
    torch.testing.assert_close(alpha, torch.tensor([2, 0, 7]) * 2 * math.pi / 8)
    torch.testing.assert_close(psi, torch.tensor([3, -1, -8]) * 2 * math.pi / 16)
    # two equal cells either side of alpha = 0: the circular mean is 0, not pi
    grid = torch.full((1, 8, 4), 10.0)
    grid[0, 1, 0] = grid[0, 7, 0] = 0.0
    alpha, _ = wts.soft_argmin_pose(grid, 0.01)
    assert min(float(alpha), 2 * math.pi - float(alpha)) < 1e-5


def test_realistic_pairs_match_reference():
    fmt = get_format("pano288")
    tab = magnification_tables(fmt.edge_filtered().elevations, minwarping_scales())
    tpl = build_template(288, minwarping_scales())
    scene = random_scene(seed=2)
    poses = [
        ((0.0, 0.0, 0.0), (0.3, 0.1, 0.4)),
        ((0.1, -0.2, 1.0), (-0.2, 0.2, -2.0)),
        ((0, 0, 0), (0, 0.25, 3.0)),
    ]
    snaps = np.stack([edge_filter(render(scene, *ps)) for ps, _ in poses])
    curs = np.stack([edge_filter(render(scene, *pc)) for _, pc in poses])
    stack = wt.scale_plane_stack(_t(snaps), _t(curs), tab)
    a, p, score, _ = wts.search(stack, tpl, 96, 96)
    for b in range(len(poses)):
        rstack = ref.scale_plane_stack(snaps[b], curs[b], tab)
        np.testing.assert_allclose(stack[b].numpy(), rstack, atol=1e-5)
        ra, rp, rs, _ = ref.search(rstack, tpl, 96, 96)
        assert (int(a[b]), int(p[b])) == (ra, rp)
        assert float(score[b]) == pytest.approx(rs, rel=1e-5)


@settings(max_examples=25, deadline=None)
@given(
    h=st.integers(3, 8),
    w=st.sampled_from([8, 12, 16, 24]),
    c=st.sampled_from([1, 3]),
    seed=st.integers(0, 2**31 - 1),
    distance=st.sampled_from(["nsad", "nsada", "mean"]),
)
def test_property_stack_and_argmin_match_reference(h, w, c, seed, distance):
    rng = np.random.default_rng(seed)
    tab, tpl = _tables(h), build_template(w, minwarping_scales())
    s, cur = _images(rng, 1, h, w, c), _images(rng, 1, h, w, c)
    stack = wt.scale_plane_stack(_t(s), _t(cur), tab, distance)
    rstack = ref.scale_plane_stack(s[0], cur[0], tab, distance)
    np.testing.assert_allclose(stack[0].numpy(), rstack, atol=1e-5)
    a, p, _, grid = wts.search(stack.double(), tpl, w // 2, w)
    ra, rp, _, rg = ref.search(rstack, tpl, w // 2, w)
    np.testing.assert_allclose(grid[0].numpy(), rg, atol=1e-4)
    if np.sort(rg.ravel())[1] - rg.min() > 1e-4:  # argmin compared where it is not a near-tie
        assert (int(a[0]), int(p[0])) == (ra, rp)


# ------------------------------------------------------------------------------------- modules


def test_modules_default_geometry():
    rng = np.random.default_rng(10)
    s, c = _t(_images(rng, 2, 47, 288, 1)), _t(_images(rng, 2, 47, 288, 1))
    out = CompassDistance()(s, c)
    assert out.psi_col.shape == (2,) and out.distance.shape == (2,)
    mw = MinWarpingDistance(n_alpha=24, n_psi=24, keep_psi=7)
    res = mw(s, c)
    assert res.grid.shape == (2, 24, 24) and res.distance.shape == (2,)
    assert torch.equal(res.alpha_col, res.a * 12) and torch.equal(res.psi_col, res.p * 12)
    torch.testing.assert_close(res.distance, res.grid.flatten(1).amin(1) / 288)
    assert "grid=24x24" in repr(mw)


# ---------------------------------------------------------------------------------- bad inputs


def test_bad_inputs_raise_clear_errors():
    tab, tpl = _tables(4), build_template(8, minwarping_scales())
    ok = torch.zeros(1, 1, 4, 8)
    with pytest.raises(ValueError, match=r"snapshot: expected shape \[B x c x h x w\].*\(4, 8\)"):
        wt.scale_plane_stack(torch.zeros(4, 8), ok, tab)
    with pytest.raises(ValueError, match="current: expected a floating-point"):
        wt.scale_plane_stack(ok, ok.to(torch.uint8), tab)
    with pytest.raises(ValueError, match=r"current: expected the snapshot's shape"):
        wt.scale_plane_stack(ok, torch.zeros(1, 1, 4, 10), tab)
    with pytest.raises(ValueError, match="tables: row0 has shape"):
        wt.scale_plane_stack(torch.zeros(1, 1, 5, 8), torch.zeros(1, 1, 5, 8), tab)
    with pytest.raises(ValueError, match="distance: unknown 'l2'"):
        wt.scale_plane_stack(ok, ok, tab, "l2")
    with pytest.raises(TypeError, match="snapshot: expected a torch.Tensor"):
        wt.scale_plane_stack(np.zeros((1, 1, 4, 8)), ok, tab)
    stack = torch.zeros(1, 9, 8, 8)
    with pytest.raises(ValueError, match=r"stack: expected shape \[B x K x w x w\]"):
        wts.search(torch.zeros(9, 8, 8), tpl, 4, 4)
    with pytest.raises(ValueError, match=r"n_alpha: expected an integer in \[1, 8\]"):
        wts.search(stack, tpl, 0, 4)
    with pytest.raises(ValueError, match=r"keep_psi: expected None or an integer in \[1, n_psi=4\]"):
        wts.search(stack, tpl, 4, 4, keep_psi=5)
    with pytest.raises(ValueError, match="template: built for width 8"):
        wts.search(torch.zeros(1, 9, 12, 12), tpl, 4, 4)
    with pytest.raises(ValueError, match=r"template: uses plane \d+, the stack has 3 planes"):
        wts.search(torch.zeros(1, 3, 8, 8), tpl, 4, 4)
    with pytest.raises(ValueError, match=r"temperature: expected positive"):
        wts.search(stack, tpl, 4, 4, temperature=-1.0)
    with pytest.raises(ValueError, match=r"pairs: expected an integer tensor \[n x 2\]"):
        wts.scores_at(stack, tpl, torch.zeros(3, 2))
    with pytest.raises(ValueError, match=r"grid: expected a float tensor \[B x n_alpha x n_psi\]"):
        wts.soft_argmin_pose(torch.zeros(4, 4), 1.0)
    with pytest.raises(ValueError, match="distance: unknown"):
        MinWarpingDistance(distance="nope")


def test_nan_input_propagates_without_crash():
    tab, tpl = _tables(4), build_template(8, minwarping_scales())
    s = torch.zeros(1, 1, 4, 8)
    s[0, 0, 1, 2] = float("nan")
    stack = wt.scale_plane_stack(s, torch.rand(1, 1, 4, 8), tab)
    assert torch.isnan(stack).any()
    wts.search(stack, tpl, 4, 4)  # defined (NaN scores), no exception


# ---------------------------------------------------------------------------------------- CUDA


@pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA device available")
def test_cuda_matches_cpu():
    rng = np.random.default_rng(11)
    w = 24
    tab, tpl = _tables(6), build_template(w, minwarping_scales())
    s, c = _t(_images(rng, 3, 6, w, 1)), _t(_images(rng, 3, 6, w, 1))
    for temp in (None, 0.05):
        cpu = wts.search(wt.scale_plane_stack(s, c, tab), tpl, 12, 12, temperature=temp)
        sg, cg = s.cuda().requires_grad_(True), c.cuda().requires_grad_(True)
        gpu = wts.search(wt.scale_plane_stack(sg, cg, tab), tpl, 12, 12, temperature=temp)
        for x, y in zip(cpu, gpu, strict=True):
            torch.testing.assert_close(x, y.cpu(), atol=1e-4, rtol=0)
        gpu[2].sum().backward()
        assert sg.grad.device.type == "cuda" and torch.isfinite(sg.grad).all()
    psi, d = wt.compass(s.cuda(), c.cuda(), _tables(6, compass_scales()))
    assert psi.device.type == "cuda" and d.device.type == "cuda"
    pairs = torch.tensor([[1, 2], [5, -3]])
    torch.testing.assert_close(
        wts.scores_at(wt.scale_plane_stack(s, c, tab), tpl, pairs),
        wts.scores_at(wt.scale_plane_stack(s.cuda(), c.cuda(), tab), tpl, pairs.cuda()).cpu(),
        atol=1e-4,
        rtol=0,
    )
