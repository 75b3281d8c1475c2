"""Cross-checks of the torch backend's fast paths against its general paths (same definitions):
the slot-gather grid search (hard and soft) against the chunked gathers, the native float grid
kernels (hard and soft min) against the slot gathers, the native NSAD planes against the eager
ones, the stack's sparse backward against the dense one, per-item fine-search pairs against one
call per item, and the compiled kernel against its eager form."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from vpr.data.formats import get_format
from vpr.holistic.backends import torch_planes as wt
from vpr.holistic.backends import torch_search as wts
from vpr.holistic.scale_planes import magnification_tables, minwarping_scales
from vpr.holistic.template import build_template


def _stack(seed: int, b: int, w: int, dtype=torch.float64) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    return torch.rand(b, 9, w, w, generator=g, dtype=dtype)


def _general(stack: torch.Tensor, template, n_alpha: int, n_psi: int, t: float | None) -> torch.Tensor:
    """The grid through the general (chunked gather) path: the same hypotheses, not marked fast."""
    w = stack.shape[-1]
    alpha = wts.hypothesis_columns(n_alpha, w)
    hyp = wts._Hyp(alpha, wts.hypothesis_columns(n_psi, w)[None], True, w)
    hyp.fast = False
    return wts._template_scores(stack, template, hyp, t)


@pytest.mark.parametrize(("w", "n_alpha", "n_psi"), [(48, 24, 16), (48, 48, 48), (36, 12, 36)])
@pytest.mark.parametrize("temperature", [None, 0.05])
def test_fast_grid_equals_general_path_with_gradients(w, n_alpha, n_psi, temperature):
    tpl = build_template(w, minwarping_scales())
    stack = _stack(w + n_alpha, 2, w).requires_grad_(True)
    g = torch.Generator().manual_seed(1)
    wgt = torch.rand(2, n_alpha, n_psi, generator=g, dtype=torch.float64)
    fast = wts.search(stack, tpl, n_alpha, n_psi, temperature=temperature)[3]
    (g_fast,) = torch.autograd.grad((fast * wgt).sum(), stack)
    slow = _general(stack, tpl, n_alpha, n_psi, temperature)
    (g_slow,) = torch.autograd.grad((slow * wgt).sum(), stack)
    torch.testing.assert_close(fast, slow, atol=1e-10, rtol=0)
    torch.testing.assert_close(g_fast, g_slow, atol=1e-10, rtol=0)


def test_fast_grid_float32_realistic_width():
    """288 columns, 96 x 96, float32: the fast grid equals the general path to float rounding."""
    tpl = build_template(288, minwarping_scales())
    stack = _stack(3, 1, 288, torch.float32)
    with torch.no_grad():
        fast = wts.search(stack, tpl, 96, 96)[3]
        slow = _general(stack, tpl, 96, 96, None)
    torch.testing.assert_close(fast, slow, atol=2e-4, rtol=1e-6)  # column sums up to ~288


def test_grid_plan_covers_every_window_entry_once():
    tpl = build_template(48, minwarping_scales())
    plan = wts._grid_plan(tpl, 24, 16, True, torch.device("cpu"))
    win = wts._windows(tpl)
    assert sum(n for n, _ in plan.slots) == sum(len(b) for b in win.bank)
    sizes = [n for n, _ in plan.slots]
    assert sizes == sorted(sizes, reverse=True)  # prefixes of the offsets, most entries first
    assert sorted(plan.perm.tolist()) == list(range(48))  # every column offset has entries here


def _grid_and_grads(base: torch.Tensor, tpl, n_alpha: int, n_psi: int, native: str, monkeypatch):
    """Grid, gradient of the best score and gradient of a weighted grid sum, with the native float
    kernel on (``"1"``) or off (``"0"``: the eager slot gathers)."""
    monkeypatch.setenv(wt.NATIVE_ENV, native)
    stack = base.clone().requires_grad_(True)
    a, p, score, grid = wts.search(stack, tpl, n_alpha, n_psi)
    wgt = torch.rand(grid.shape, generator=torch.Generator().manual_seed(1))
    (g_best,) = torch.autograd.grad(score.sum(), stack, retain_graph=True)
    (g_dense,) = torch.autograd.grad((grid * wgt).sum(), stack)
    return a, p, grid.detach(), g_best, g_dense


@pytest.mark.parametrize(
    ("w", "n_alpha", "n_psi", "rho"),
    [(48, 24, 16, (0.0, 100.0)), (36, 12, 36, (0.0, 100.0)), (48, 48, 24, (0.4, 0.6)),
     (20, 5, 20, (0.0, 100.0)), (24, 1, 1, (0.0, 100.0))],
)  # fmt: skip
def test_native_grid_equals_eager_slot_gathers_with_gradients(w, n_alpha, n_psi, rho, monkeypatch):
    """The native float kernel (forward and winners) against the eager slot gathers, float32,
    including template columns without entries (a narrow rho range) and a psi grid narrower than
    one vector."""
    tpl = build_template(w, minwarping_scales(), *rho)
    if rho[0] > 0:
        assert min(len(tpl.entries(x)[0]) for x in range(w)) == 0  # offsets without entries contribute 0
    base = _stack(w + n_alpha, 2, w, torch.float32)
    hyp = wts._Hyp(wts.hypothesis_columns(n_alpha, w), wts.hypothesis_columns(n_psi, w)[None], True, w)
    monkeypatch.setenv(wt.NATIVE_ENV, "1")
    assert wts._native_search(base, hyp) and not wts._native_search(base.double(), hyp)
    nat = _grid_and_grads(base, tpl, n_alpha, n_psi, "1", monkeypatch)
    eager = _grid_and_grads(base, tpl, n_alpha, n_psi, "0", monkeypatch)
    torch.testing.assert_close(nat[2], eager[2], atol=1e-5, rtol=0)  # column sums of w values
    assert torch.equal(nat[0], eager[0]) and torch.equal(nat[1], eager[1])
    torch.testing.assert_close(nat[3], eager[3], atol=0, rtol=0)  # the same winners
    torch.testing.assert_close(nat[4], eager[4], atol=1e-5, rtol=1e-6)  # summation order only


@pytest.mark.slow
def test_native_grid_equals_eager_at_realistic_width(monkeypatch):
    """288 columns, 96 x 96, a stack of the benchmark's kind (random planes): grids to float rounding,
    the best cell and its gradient identical."""
    tpl = build_template(288, minwarping_scales())
    base = _stack(5, 1, 288, torch.float32)
    nat = _grid_and_grads(base, tpl, 96, 96, "1", monkeypatch)
    eager = _grid_and_grads(base, tpl, 96, 96, "0", monkeypatch)
    torch.testing.assert_close(nat[2], eager[2], atol=2e-4, rtol=1e-6)  # column sums up to ~288
    assert torch.equal(nat[0], eager[0]) and torch.equal(nat[1], eager[1])
    torch.testing.assert_close(nat[3], eager[3], atol=0, rtol=0)


def test_native_grid_kernels_reject_bad_input():
    from vpr import _native as _kernels

    tpl = build_template(24, minwarping_scales())
    offsets, level, plane, shift = wts._native_csr(tpl, "min")
    stack = _stack(1, 1, 24, torch.float32)
    with pytest.raises(ValueError, match="n_alpha and n_psi must divide the width 24"):
        _kernels.grid_min_scores(stack, offsets, level, plane, shift, 5, 4)
    with pytest.raises(ValueError, match="offsets must be int32"):
        _kernels.grid_min_scores(stack, offsets[:-1], level, plane, shift, 4, 4)
    bad = plane.copy()
    bad[0] = 9  # the stack has planes 0..8
    with pytest.raises(ValueError, match="template entry 0 out of range"):
        _kernels.grid_min_scores(stack, offsets, level, bad, shift, 4, 4)
    cols = torch.zeros((2, 3), dtype=torch.int64)  # batch 2 against a stack of 1
    raw = wts._native_csr(tpl, "raw")
    with pytest.raises(ValueError, match="alpha_col and psi_col must be int64"):
        _kernels.grid_winners(stack, raw[0], raw[2], raw[3], cols, cols)


def _soft_grid_and_grad(base: torch.Tensor, tpl, n_alpha: int, n_psi: int, t: float, native: str,
                        monkeypatch):  # fmt: skip
    monkeypatch.setenv(wt.NATIVE_ENV, native)
    stack = base.clone().requires_grad_(True)
    grid = wts.search(stack, tpl, n_alpha, n_psi, temperature=t)[3]
    wgt = torch.rand(grid.shape, generator=torch.Generator().manual_seed(1))
    (g,) = torch.autograd.grad((grid * wgt).sum(), stack)
    return grid.detach(), g


@pytest.mark.parametrize(
    ("w", "n_alpha", "n_psi", "rho", "t", "scale"),
    [(48, 24, 16, (0.0, 100.0), 0.05, 1.0), (36, 12, 36, (0.0, 100.0), 0.05, 1.0),
     (48, 48, 24, (0.4, 0.6), 0.1, 1.0), (20, 5, 20, (0.0, 100.0), 0.02, 1.0),
     (24, 1, 1, (0.0, 100.0), 0.05, 1.0), (48, 24, 16, (0.0, 100.0), 0.01, 10.0)],
)  # fmt: skip
def test_native_soft_grid_equals_eager_with_gradients(w, n_alpha, n_psi, rho, t, scale, monkeypatch):
    """The native soft-min grid (sliding sums of exp, the transposed sums in its backward) against
    the eager slot gathers over the raw entries, float32: offsets without entries, a psi grid
    narrower than one vector, and values 1000 T apart (scale 10, T 0.01), whose window sums
    underflow and are recomputed from the raw entries."""
    tpl = build_template(w, minwarping_scales(), *rho)
    base = _stack(w + n_alpha + 7, 2, w, torch.float32) * scale
    grid, g = _soft_grid_and_grad(base, tpl, n_alpha, n_psi, t, "1", monkeypatch)
    grid0, g0 = _soft_grid_and_grad(base, tpl, n_alpha, n_psi, t, "0", monkeypatch)
    assert grid.shape == (2, n_alpha, n_psi) and torch.isfinite(grid).all()
    torch.testing.assert_close(grid, grid0, atol=2e-5 * scale, rtol=1e-6)  # column sums of w values
    # float32 rounding of v - M is amplified by 1 / T in the weights exp((soft - v) / T)
    torch.testing.assert_close(g, g0, atol=2e-5 * scale, rtol=1e-5 * scale)


def test_native_soft_grid_at_realistic_width(monkeypatch):
    """288 columns, 96 x 96, T = 0.05: the native soft grid and its gradient equal the eager path to
    float rounding, and the soft grid lies below the hard one (a soft min is at most the min)."""
    tpl = build_template(288, minwarping_scales())
    base = _stack(11, 1, 288, torch.float32)
    grid, g = _soft_grid_and_grad(base, tpl, 96, 96, 0.05, "1", monkeypatch)
    grid0, g0 = _soft_grid_and_grad(base, tpl, 96, 96, 0.05, "0", monkeypatch)
    torch.testing.assert_close(grid, grid0, atol=1e-4, rtol=1e-6)
    torch.testing.assert_close(g, g0, atol=1e-4, rtol=1e-5)
    with torch.no_grad():
        hard = wts.search(base, tpl, 96, 96)[3]
    assert bool((grid <= hard + 1e-4).all())


def test_sum_windows_hold_every_raw_entry_once():
    """The native soft kernel's template: per column offset, disjoint power-of-two windows whose
    shifts are exactly the raw entries (as a multiset of (plane, shift mod w))."""
    tpl = build_template(48, minwarping_scales(), 0.1, 50.0)
    offsets, level, plane, shift = wts._native_csr(tpl, "sum")
    for x in range(48):
        sh, pl = tpl.entries(x)
        raw = sorted((int(k), int(y) % 48) for y, k in zip(sh, pl, strict=True))
        got = sorted((int(plane[e]), (int(shift[e]) + s) % 48)
                     for e in range(offsets[x], offsets[x + 1])
                     for s in range(1 << int(level[e])))  # fmt: skip
        assert got == raw
    with pytest.raises(ValueError, match="kind: expected"):
        wts._native_csr(tpl, "max")


def test_native_soft_grid_kernels_reject_bad_input():
    from vpr import _native as _kernels

    tpl = build_template(24, minwarping_scales())
    offsets, level, plane, shift = wts._native_csr(tpl, "sum")
    stack = _stack(1, 1, 24, torch.float32).numpy()
    for t in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(ValueError, match="temperature must be a positive finite float"):
            _kernels.grid_softmin_scores(stack, offsets, level, plane, shift, 4, 4, t)
    with pytest.raises(ValueError, match="multiple of n_alpha and n_psi"):
        _kernels.grid_softmin_scores(stack, offsets, level, plane, shift, 5, 4, 0.05)
    with pytest.raises(ValueError, match="grad must be float32"):
        bad = np.zeros((1, 4, 3), np.float32)  # [B, n_alpha, n_psi] expected
        _kernels.grid_softmin_grad(stack, offsets, level, plane, shift, 4, 4, 0.05, bad)


@pytest.mark.parametrize(("c", "w"), [(1, 288), (3, 50), (1, 7)])
@pytest.mark.parametrize("distance", ["nsad", "nsada", "mean"])
def test_native_stack_equals_eager(c, w, distance, monkeypatch):
    """The native NSAD planes (CPU float32) against the eager torch ops: widths that are and are not
    whole vectors, colour (the channel mean), every distance; the gradient (the shared sparse
    backward) is the same."""
    tab = magnification_tables(get_format("pano288").edge_filtered().elevations, minwarping_scales())
    g = torch.Generator().manual_seed(c * w)
    s, cur = (torch.randn(2, c, 47, w, generator=g) for _ in range(2))
    out = {}
    for flag in ("1", "0"):
        monkeypatch.setenv(wt.NATIVE_ENV, flag)
        a, b = s.clone().requires_grad_(True), cur.clone().requires_grad_(True)
        stack = wt.scale_plane_stack(a, b, tab, distance)
        pick = stack.detach().flatten(1).argmin(1)  # one entry per pair, as a hard min sends
        loss = stack.flatten(1).gather(1, pick[:, None]).sum()
        out[flag] = (stack.detach(), *torch.autograd.grad(loss, (a, b)))
    torch.testing.assert_close(out["1"][0], out["0"][0], atol=1e-6, rtol=0)
    for x, y in zip(out["1"][1:], out["0"][1:], strict=True):
        torch.testing.assert_close(x, y, atol=1e-5, rtol=1e-5)


def test_native_stack_rejects_bad_shapes():
    from vpr import _native

    a = torch.zeros(4, 8, 5)
    with pytest.raises(ValueError, match="same shape"):
        _native.nsad_planes(a, torch.zeros(4, 8, 6), 1, 1e-7)
    with pytest.raises(ValueError, match="positive multiple of channels"):
        _native.nsad_planes(a, a, 3, 1e-7)


def test_native_nonzero_equals_torch_nonzero(monkeypatch):
    """The stack backward's nonzero scan: positions in row-major order, -0 counted as zero and NaN as
    nonzero as ``torch.nonzero`` does, including a tail shorter than one vector."""
    g = torch.Generator().manual_seed(4)
    x = torch.zeros(2, 3, 7, 11)
    pos = torch.randperm(x.numel(), generator=g)[:40]
    x.view(-1)[pos[:30]] = torch.randn(30, generator=g)
    x.view(-1)[pos[30:35]] = -0.0
    x.view(-1)[pos[35:]] = math.nan
    monkeypatch.setenv(wt.NATIVE_ENV, "1")
    got = wt._nonzero(x)
    assert torch.equal(got, torch.nonzero(x)) and got.shape == (35, 4)
    assert wt._nonzero(torch.zeros(5, 5)).shape == (0, 2)


def test_sparse_stack_backward_equals_dense(monkeypatch):
    g = torch.Generator().manual_seed(4)
    tab = magnification_tables(np.linspace(1.2, -0.05, 6), minwarping_scales())
    s = torch.randn(2, 3, 6, 16, generator=g, dtype=torch.float64, requires_grad=True)
    c = torch.randn(2, 3, 6, 16, generator=g, dtype=torch.float64, requires_grad=True)
    c.data[0, :, :, 3] = s.data[0, :, :, 3]  # equal columns: the subgradient 0 on both paths
    wgt = torch.zeros(2, 9, 16, 16, dtype=torch.float64)
    wgt[0, 4, 3, 3], wgt[1, 0, 5, 9], wgt[1, 8, 15, 0], wgt[0, 2, 1, 1] = 1.0, -2.0, 0.5, 3.0
    for distance in ("nsad", "nsada", "mean"):
        sparse = torch.autograd.grad((wt.scale_plane_stack(s, c, tab, distance) * wgt).sum(), (s, c))
        with monkeypatch.context() as m:
            m.setattr(wt, "_SPARSE_GRAD", -1.0)  # force the dense backward
            dense = torch.autograd.grad((wt.scale_plane_stack(s, c, tab, distance) * wgt).sum(), (s, c))
        for x, y in zip(sparse, dense, strict=True):
            torch.testing.assert_close(x, y, atol=1e-12, rtol=0)
        assert float(sparse[0].abs().sum()) > 0


def test_scores_at_per_item_pairs_equal_one_call_per_item(monkeypatch):
    tpl = build_template(24, minwarping_scales())
    stack = _stack(5, 3, 24).requires_grad_(True)
    g = torch.Generator().manual_seed(6)
    pairs = torch.randint(-30, 30, (3, 40, 2), generator=g)
    got = wts.scores_at(stack, tpl, pairs)
    (g_got,) = torch.autograd.grad(got.min(1).values.sum(), stack)
    want = torch.cat([wts.scores_at(stack[b : b + 1], tpl, pairs[b]) for b in range(3)])
    (g_want,) = torch.autograd.grad(want.min(1).values.sum(), stack)
    torch.testing.assert_close(got, want, atol=1e-12, rtol=0)
    torch.testing.assert_close(g_got, g_want, atol=1e-12, rtol=0)
    with monkeypatch.context() as m:
        m.setattr(wts, "_SPARSE_CELLS", -1)  # the backward over every pair, not just the best ones
        (g_full,) = torch.autograd.grad(wts.scores_at(stack, tpl, pairs).min(1).values.sum(), stack)
    torch.testing.assert_close(g_got, g_full, atol=1e-12, rtol=0)
    with pytest.raises(ValueError, match=r"\[B=3 x n x 2\]"):
        wts.scores_at(stack, tpl, pairs[:2])


@pytest.mark.parametrize(("w", "rho", "per_item"), [(24, (0.0, 100.0), True), (48, (0.4, 0.6), False),
                                                   (36, (0.0, 100.0), False)])  # fmt: skip
def test_native_pairs_equal_eager_with_gradients(w, rho, per_item, monkeypatch):
    """The native pair scores (the fine search on a CPU float32 stack) against the eager chunked
    gathers: per-item and shared pairs, template columns without entries; the gradient of each
    item's best pair (sparse backward) and of a weighted sum over all pairs."""
    tpl = build_template(w, minwarping_scales(), *rho)
    base = _stack(w, 3, w, torch.float32)
    g = torch.Generator().manual_seed(w)
    pairs = torch.randint(-2 * w, 2 * w, (3, 50, 2) if per_item else (50, 2), generator=g)
    wgt = torch.rand(3, 50, generator=g)
    out = {}
    for flag in ("1", "0"):
        monkeypatch.setenv(wt.NATIVE_ENV, flag)
        stack = base.clone().requires_grad_(True)
        sc = wts.scores_at(stack, tpl, pairs)
        (g_best,) = torch.autograd.grad(sc.min(1).values.sum(), stack, retain_graph=True)
        (g_all,) = torch.autograd.grad((sc * wgt).sum(), stack)
        out[flag] = sc.detach(), g_best, g_all
    torch.testing.assert_close(out["1"][0], out["0"][0], atol=1e-5, rtol=0)
    torch.testing.assert_close(out["1"][1], out["0"][1], atol=0, rtol=0)
    torch.testing.assert_close(out["1"][2], out["0"][2], atol=1e-5, rtol=1e-6)


@pytest.mark.slow
def test_compiled_l1_numerators_equal_cdist(monkeypatch):
    """torch.compile's kernel (compiled once per process, dynamic shapes) against torch.cdist."""
    monkeypatch.setenv(wt.COMPILE_ENV, "1")
    g = torch.Generator().manual_seed(7)
    for n, w, h in ((4, 96, 47), (3, 64, 5)):
        a, b = torch.randn(n, w, h, generator=g), torch.randn(n, w, h, generator=g)
        torch.testing.assert_close(wt.l1_numerators(a, b), torch.cdist(a, b, p=1), atol=1e-4, rtol=1e-6)


def test_compile_can_be_switched_off_and_falls_back(monkeypatch):
    g = torch.Generator().manual_seed(8)
    a, b = torch.randn(2, 80, 7, generator=g), torch.randn(2, 80, 7, generator=g)
    monkeypatch.setenv(wt.COMPILE_ENV, "0")
    assert not wt.compile_enabled()
    torch.testing.assert_close(wt.l1_numerators(a, b), torch.cdist(a, b, p=1))

    def broken(*_args, **_kwargs):
        raise RuntimeError("no C++ compiler")

    monkeypatch.setenv(wt.COMPILE_ENV, "1")
    monkeypatch.setattr(wt, "_COMPILED", {})
    monkeypatch.setattr(torch, "compile", broken)
    with pytest.warns(RuntimeWarning, match="torch.compile failed"):
        out = wt.l1_numerators(a, b)
    torch.testing.assert_close(out, torch.cdist(a, b, p=1))
    assert not wt.compile_enabled()  # off for the rest of the process (this test's monkeypatched state)


def test_rolled_stack_scores_offsets_around_a_centre():
    """The identity the hybrid fine search uses: score(ac + da, pc + dp) of S equals score(da, dp) of
    S rolled by -ac along rows and by pc - ac along columns."""
    w = 24
    tpl = build_template(w, minwarping_scales())
    stack = _stack(9, 2, w)
    g = torch.Generator().manual_seed(10)
    offsets = torch.randint(-6, 7, (30, 2), generator=g)
    centres = [(5, 17), (22, 3)]
    for b, (ac, pc) in enumerate(centres):
        rolled = stack[b : b + 1].roll((-ac, pc - ac), (2, 3))
        want = wts.scores_at(stack[b : b + 1], tpl, offsets + torch.tensor([ac, pc]))
        torch.testing.assert_close(wts.scores_at(rolled, tpl, offsets % w), want, atol=1e-12, rtol=0)


@pytest.mark.parametrize("dtype", [torch.float64, torch.float32])
def test_scores_around_equals_per_item_pairs_with_gradients(dtype, monkeypatch):
    """The fine search around per-item centres: float64 (the rolled stacks, shared pairs) and float32
    (the native per-item pairs) against scores_at of each item's own pairs; the rolled stack's
    gradient equals the per-item roll's."""
    w = 24
    tpl = build_template(w, minwarping_scales())
    base = _stack(12, 3, w, dtype)
    g = torch.Generator().manual_seed(13)
    offsets = torch.randint(-6, 7, (30, 2), generator=g)
    centres = torch.tensor([[5, 17], [22, 3], [0, 0]])
    monkeypatch.setenv(wt.NATIVE_ENV, "1")
    stack = base.clone().requires_grad_(True)
    got = wts.scores_around(stack, tpl, centres, offsets)
    (g_got,) = torch.autograd.grad(got.amin(1).sum(), stack)
    stack = base.clone().requires_grad_(True)
    want = wts.scores_at(stack, tpl, centres[:, None, :] + offsets[None])
    (g_want,) = torch.autograd.grad(want.amin(1).sum(), stack)
    tol = 1e-12 if dtype == torch.float64 else 1e-5
    torch.testing.assert_close(got, want, atol=tol, rtol=0)
    torch.testing.assert_close(g_got, g_want, atol=tol, rtol=0)
    rolled = wts._roll_items(stack, centres[:, 0], centres[:, 1])
    loop = torch.stack([stack[b].roll((-int(centres[b, 0]), int(centres[b, 1] - centres[b, 0])), (1, 2))
                        for b in range(3)])  # fmt: skip
    assert torch.equal(rolled, loop)
    wgt = torch.rand(rolled.shape, generator=g, dtype=dtype)
    assert torch.equal(*(torch.autograd.grad((x * wgt).sum(), stack)[0] for x in (rolled, loop)))
    with pytest.raises(ValueError, match=r"centres: expected an integer tensor \[B=3 x 2\]"):
        wts.scores_around(stack, tpl, centres[:2], offsets)
    with pytest.raises(ValueError, match=r"offsets: expected an integer tensor \[n x 2\]"):
        wts.scores_around(stack, tpl, centres, offsets.float())
