"""Hybrid models: differentiable distances, and the native inference path against the torch path."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from vpr.data.formats import get_format
from vpr.holistic.synthetic import random_scene, render
from vpr.learning.hybrid.models import HybridModel, feature_format, resolve_model_conf

FMT = get_format("pano288")
RANK_TOL = 2e-3  # vpr.learning.hybrid.models: rankings agree where torch distances differ by more than this
SMALL = {"downsample": 4, "cnn": {"filters": 6, "layers": 2}, "n_alpha": 24, "n_psi": 24, "fine_samples": 16}


def _images(n: int, seed: int = 0) -> np.ndarray:
    scene = random_scene(seed)
    rng = np.random.default_rng(seed)
    return np.stack([render(scene, *rng.uniform(-0.5, 0.5, 2), rng.uniform(0, 6.28)) for _ in range(n)])


@pytest.mark.parametrize("method", ["compass", "minwarping"])
def test_distance_shape_range_and_gradient(method):
    torch.manual_seed(0)
    model = HybridModel({"method": method, **SMALL}, FMT)
    x = torch.from_numpy(_images(4).astype(np.float32) / 255)[:, None]
    d = model(x[:2], x[2:])
    assert d.shape == (2,) and float(d.detach().min()) >= 0 and float(d.detach().max()) <= 1
    d.sum().backward()
    grads = [p.grad for p in model.cnn.parameters()]
    assert all(g is not None for g in grads) and any(float(g.abs().sum()) > 0 for g in grads)


@pytest.mark.parametrize("method", ["compass", "minwarping"])
def test_bfloat16_cnn_close_to_float32_deterministic_and_trains(method):
    x = torch.from_numpy(_images(4).astype(np.float32) / 255)[:, None]
    runs = []
    for precision in ("float32", "bfloat16", "bfloat16"):
        torch.manual_seed(0)
        model = HybridModel({"method": method, **SMALL, "cnn_precision": precision}, FMT)
        feat = model.features(x)
        assert feat.dtype == torch.float32
        d = model(x[:2], x[2:])
        d.sum().backward()
        grad = model.cnn.head.weight.grad
        runs.append((feat.detach(), d.detach(), grad.clone()))
    (f32, d32, g32), (fb, db, gb), (fb2, db2, gb2) = runs
    # bfloat16 keeps 8 significant bits: outputs in (0, 1) close, not equal
    diff = (f32 - fb).abs()
    assert 0 < float(diff.mean()) < 5e-3 and float(diff.max()) < 5e-2
    torch.testing.assert_close(db, d32, atol=2e-2, rtol=0)
    assert float(gb.abs().sum()) > 0
    torch.testing.assert_close(gb, g32, atol=0.1 * float(g32.abs().max()), rtol=0)
    # same seed, same result, bit for bit
    assert torch.equal(fb, fb2) and torch.equal(db, db2) and torch.equal(gb, gb2)


def test_feature_format_elevations():
    ff = feature_format(FMT, 4, 3)
    assert (ff.height, ff.width, ff.channels) == (12, 72, 3)
    np.testing.assert_allclose(ff.elevations[0], FMT.elevations[:4].mean())


def test_model_config_errors():
    with pytest.raises(ValueError, match="unknown hybrid model key"):
        resolve_model_conf({"methd": "compass"})
    with pytest.raises(ValueError, match="'method'"):
        resolve_model_conf({"method": "sift"})
    with pytest.raises(ValueError, match="'cnn_precision'"):
        resolve_model_conf({"cnn_precision": "float16"})
    with pytest.raises(ValueError, match="must divide the feature width"):
        HybridModel({"method": "minwarping", "downsample": 4, "n_alpha": 50}, FMT)


@pytest.mark.parametrize("method", ["compass", "minwarping"])
def test_native_rankings_match_torch_within_quantisation(method):
    """CNN-like outputs (3 channels in [0, 1] with structure) through both paths: distances within the
    documented quantisation, identical order wherever the torch distances are clearly apart."""
    model = HybridModel({"method": method, **SMALL}, FMT).eval()
    h, w = model.feat_fmt.height, model.feat_fmt.width
    raw = _images(12, 3).astype(np.float32) / 255
    small = raw.reshape(12, h, 4, w, 4).mean((2, 4))
    feats = np.ascontiguousarray(np.stack([small, small**2, 1 - small], -1), dtype=np.float32)
    native = model.native_method().distances(feats[0], feats[1:])
    with torch.no_grad():
        ft = torch.from_numpy(feats).permute(0, 3, 1, 2)
        ref = model.feature_distance(ft[1:], ft[:1].expand(len(ft) - 1, -1, -1, -1)).numpy()
    qscale = min(255, 65535 // w) / 3
    tol = 0.5 / qscale
    err = np.abs(native - ref)
    assert np.max(err) <= tol, err
    i, j = np.triu_indices(len(ref), 1)
    clear = np.abs(ref[i] - ref[j]) > RANK_TOL
    assert clear.sum() >= 5, (ref, tol, err)
    assert np.all(np.sign(native[i] - native[j])[clear] == np.sign(ref[i] - ref[j])[clear])


def test_cnn_outputs_feed_the_native_backend():
    torch.manual_seed(0)
    model = HybridModel({"method": "minwarping", **SMALL}, FMT).eval()
    feats = model.feature_images(_images(3))
    assert feats.shape == (3, 12, 72, 3) and feats.dtype == np.float32
    d = model.native_method().distances(feats[0], feats[1:])
    assert d.shape == (2,) and np.all((d >= 0) & (d <= 1))


def test_fine_search_scores_repeated_draws_once_with_the_same_value_and_gradient(monkeypatch):
    """The fine search scores each distinct rounded draw once: the distance and its gradient equal
    scoring all draws (repeats included) as the search did before."""
    from vpr.holistic.backends import torch_search as wts

    scored = []
    real = wts.scores_at

    def spy(stack, template, pairs):
        scored.append(pairs.shape[-2])  # [n x 2] shared or [B x n x 2] per item
        return real(stack, template, pairs)

    torch.manual_seed(1)
    model = HybridModel({"method": "minwarping", **SMALL, "fine_samples": 200}, FMT).train()
    h, w = model.feat_fmt.height, model.feat_fmt.width
    g = torch.Generator().manual_seed(2)
    a0, b0 = torch.rand(2, 3, h, w, generator=g), torch.rand(2, 3, h, w, generator=g)
    a, b = a0.clone().requires_grad_(True), b0.clone().requires_grad_(True)
    monkeypatch.setattr(wts, "scores_at", spy)
    d = model.feature_distance(a, b, torch.Generator().manual_seed(5))
    monkeypatch.setattr(wts, "scores_at", real)
    d.sum().backward()
    # all draws, repeats included (std 0.03 w = 2.2 columns: 200 draws hold many repeats)
    c = model.conf
    ra, rb = a0.clone().requires_grad_(True), b0.clone().requires_grad_(True)
    st = model.stack(ra, rb)
    al, ps, score, _ = wts.search(st, model.template, c["n_alpha"], c["n_psi"])
    ac, pc = (al * w // c["n_alpha"]).tolist(), (ps * w // c["n_psi"]).tolist()
    gen = torch.Generator().manual_seed(5)
    noise = torch.randn((2, c["fine_samples"]), generator=gen, dtype=torch.float64)
    offsets = torch.round(noise * (c["fine_std"] * w)).long().T % w
    assert scored == [len(torch.unique(offsets, dim=0))] and scored[0] < len(offsets) - 50
    rolled = torch.stack([st[i].roll((-ac[i], pc[i] - ac[i]), (1, 2)) for i in range(2)])
    ref = torch.minimum(score, wts.scores_at(rolled, model.template, offsets).amin(1)) / w
    ref.sum().backward()
    torch.testing.assert_close(d, ref, rtol=0, atol=1e-6)  # float32 row sums in another order
    torch.testing.assert_close(a.grad, ra.grad, rtol=1e-6, atol=1e-7)
    torch.testing.assert_close(b.grad, rb.grad, rtol=1e-6, atol=1e-7)
    assert float(a.grad.abs().sum()) > 0

