"""Gradients of the torch backend: float64 gradchecks on tiny inputs, subgradients, backward paths."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torch.autograd import gradcheck

from vpr.data.formats import get_format
from vpr.holistic.backends import torch_planes as wt
from vpr.holistic.backends import torch_search as wts
from vpr.holistic.backends.torch_modules import MinWarpingDistance
from vpr.holistic.scale_planes import compass_scales, magnification_tables, minwarping_scales
from vpr.holistic.template import build_template

W = 8


def _tables(h: int, scales=None):
    return magnification_tables(np.linspace(1.2, -0.05, h), scales or minwarping_scales())


def _pair(seed: int, b: int = 1, c: int = 2, h: int = 4, w: int = W):
    g = torch.Generator().manual_seed(seed)
    s = torch.randn(b, c, h, w, generator=g, dtype=torch.float64, requires_grad=True)
    cur = torch.randn(b, c, h, w, generator=g, dtype=torch.float64, requires_grad=True)
    return s, cur


def _stack(seed: int, b: int = 2, w: int = W) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    return torch.rand(b, 9, w, w, generator=g, dtype=torch.float64, requires_grad=True)


@pytest.mark.parametrize("distance", ["nsad", "nsada", "mean"])
def test_gradcheck_stack(distance):
    s, c = _pair(0)
    tab = _tables(4)
    assert gradcheck(lambda a, b: wt.scale_plane_stack(a, b, tab, distance), (s, c))


def _explicit_stack(a: torch.Tensor, b: torch.Tensor, tab) -> torch.Tensor:
    """NSAD stack by explicit broadcasting (no cdist), for the subgradient comparison."""
    spec_s, spec_c = wt._magnify_tensors(tab, a.shape[2], a.device, a.dtype)
    pa, pb = wt._planes(a, spec_s), wt._planes(b, spec_c)  # [B, K, c, w, h]
    num = (pa[..., :, None, :] - pb[..., None, :, :]).abs().sum(-1)
    den = pa.abs().sum(-1)[..., :, None] + pb.abs().sum(-1)[..., None, :] + wt.EPS
    return (num / den).mean(2)


def test_cdist_subgradient_at_equal_columns():
    """S == C makes many differences exactly 0: cdist's gradient there is the subgradient 0 (as |x|')."""
    tab = _tables(4)
    s, _ = _pair(1)
    c = s.detach().clone().requires_grad_(True)
    wgt = torch.rand(1, 9, W, W, dtype=torch.float64)
    g1 = torch.autograd.grad((wt.scale_plane_stack(s, c, tab) * wgt).sum(), (s, c))
    s2, c2 = s.detach().clone().requires_grad_(True), c.detach().clone().requires_grad_(True)
    g2 = torch.autograd.grad((_explicit_stack(s2, c2, tab) * wgt).sum(), (s2, c2))
    for x, y in zip(g1, g2, strict=True):
        assert torch.isfinite(x).all()
        torch.testing.assert_close(x, y)


@pytest.mark.parametrize("temperature", [None, 0.1, (0.05, 0.5)])
def test_gradcheck_compass_distance(temperature):
    s, c = _pair(2)
    tab = _tables(4, compass_scales())
    assert gradcheck(lambda a, b: wt.compass(a, b, tab, "nsad", temperature)[1], (s, c))


@pytest.mark.parametrize("sparse", [True, False])
@pytest.mark.parametrize(("n_alpha", "n_psi", "keep"), [(4, 8, None), (8, 4, 2), (3, 5, None)])
def test_gradcheck_hard_search(monkeypatch, sparse, n_alpha, n_psi, keep):
    """Hard min away from ties (random stack): the forward is locally linear, so gradcheck holds."""
    if not sparse:
        monkeypatch.setattr(wts, "_SPARSE_CELLS", -1)  # force the full-grid backward
    tpl = build_template(W, minwarping_scales())
    stack = _stack(3)
    with torch.no_grad():
        finite = torch.isfinite(wts.search(stack, tpl, n_alpha, n_psi, keep)[3])
    wgt = torch.rand(finite.shape, dtype=torch.float64)

    def f(x):
        _, _, score, grid = wts.search(x, tpl, n_alpha, n_psi, keep)
        return score, (grid * wgt)[finite]

    assert gradcheck(f, (stack,))


@pytest.mark.parametrize("keep", [None, 3])
def test_gradcheck_soft_search(keep):
    tpl = build_template(W, minwarping_scales())
    stack = _stack(4)
    with torch.no_grad():
        finite = torch.isfinite(wts.search(stack, tpl, 4, 8, keep, 0.1)[3])

    def f(x):
        _, _, score, grid = wts.search(x, tpl, 4, 8, keep, (0.1, 0.3))
        return score, grid[finite]

    assert gradcheck(f, (stack,))


@pytest.mark.parametrize("temperature", [None, 0.2])
def test_gradcheck_scores_at(temperature):
    tpl = build_template(W, minwarping_scales())
    pairs = torch.tensor([[0, 0], [3, 1], [-2, 7], [5, 5]])
    assert gradcheck(lambda x: wts.scores_at(x, tpl, pairs, temperature), (_stack(5),))


def test_gradcheck_soft_argmin_pose():
    g = torch.Generator().manual_seed(6)
    grid = torch.rand(2, 4, 6, generator=g, dtype=torch.float64, requires_grad=True)
    assert gradcheck(lambda x: wts.soft_argmin_pose(x, 0.3, width=12), (grid,))


def test_gradcheck_images_through_soft_search():
    s, c = _pair(7, c=1, h=3)
    tab, tpl = _tables(3), build_template(W, minwarping_scales())

    def f(a, b):
        return wts.search(wt.scale_plane_stack(a, b, tab), tpl, 4, 4, temperature=0.1)[2]

    assert gradcheck(f, (s, c))


def test_full_and_sparse_backward_agree(monkeypatch):
    tpl = build_template(16, minwarping_scales())
    stack = _stack(8, b=3, w=16)
    wgt = torch.zeros(3, 8, 16, dtype=torch.float64)
    wgt[0, 1, 2], wgt[1, 7, 15], wgt[2, 0, 0] = 1.0, -2.0, 0.5
    sparse = torch.autograd.grad((wts.search(stack, tpl, 8, 16)[3] * wgt).sum(), stack)[0]
    monkeypatch.setattr(wts, "_SPARSE_CELLS", -1)
    full = torch.autograd.grad((wts.search(stack, tpl, 8, 16)[3] * wgt).sum(), stack)[0]
    torch.testing.assert_close(sparse, full)
    # the winning entries of one hypothesis: exactly one per column, each weighted by the cell's grad
    assert int((sparse[0] != 0).sum()) == 16 and float(sparse[0].sum()) == pytest.approx(16.0)


def test_realistic_size_batch_trains():
    """A batch of 2 pairs at 288 x 47 through the default module: finite gradients for both images."""
    torch.manual_seed(9)
    fmt = get_format("pano288").edge_filtered()
    assert fmt.height == 47
    s = (torch.rand(2, 3, 47, 288) - 0.5).requires_grad_(True)
    c = (torch.rand(2, 3, 47, 288) - 0.5).requires_grad_(True)
    out = MinWarpingDistance()(s, c)
    out.distance.sum().backward()
    for x in (s, c):
        assert x.grad is not None and torch.isfinite(x.grad).all() and x.grad.abs().sum() > 0
