"""Retrieval network: circular padding, GeM, LMCL, weight loading, search, training."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from hybrid_data import write_training_dataset

from vpr.learning.retrieval.loss import MarginCosineProduct, SettingHeads, lmcl_logits
from vpr.learning.retrieval.model import GeM, RetrievalModel, gem, load_retrieval_model, load_user_weights
from vpr.learning.retrieval.search import DescriptorIndex, faiss_available
from vpr.learning.retrieval.train import resolve_config, train_retrieval


@pytest.fixture(scope="module")
def model() -> RetrievalModel:
    torch.manual_seed(0)
    return RetrievalModel("resnet18").eval()


def test_descriptor_shape_and_norm(model):
    with torch.no_grad():
        d = model(torch.rand(2, 3, 64, 128))
    assert d.shape == (2, 512)
    torch.testing.assert_close(d.norm(dim=1), torch.ones(2))


def test_every_padded_layer_is_circular(model):
    padded = [m for m in model.backbone.modules() if hasattr(m, "_pano_padding")]
    convs = [
        m for m in model.backbone.modules() if isinstance(m, torch.nn.Conv2d) and m.kernel_size != (1, 1)
    ]
    assert len(padded) == len(convs) + 1  # every 3x3 / 7x7 conv and the stem max pool
    assert all(m.padding == (0, 0) and m._pano_circular for m in padded)
    model.set_circular(False)
    assert all(m.padding == m._pano_padding for m in padded)
    model.set_circular(True)


def test_rolling_by_the_stride_leaves_the_descriptor_unchanged(model):
    x = torch.rand(1, 3, 64, 256)
    with torch.no_grad():
        d0 = model(x)
        d1 = model(torch.roll(x, 32 * 3, dims=-1))
        fm0 = model.backbone(x)
        fm1 = model.backbone(torch.roll(x, 32, dims=-1))
    torch.testing.assert_close(d1, d0, atol=1e-5, rtol=1e-4)
    torch.testing.assert_close(fm1, torch.roll(fm0, 1, dims=-1), atol=1e-5, rtol=1e-4)
    model.set_circular(False)
    with torch.no_grad():
        z0, z1 = model(x), model(torch.roll(x, 32 * 3, dims=-1))
    model.set_circular(True)
    assert float((z0 - z1).abs().max()) > 1e-4  # zero padding is not equivariant


def test_gem_pooling():
    x = torch.rand(2, 4, 3, 5) + 0.1
    torch.testing.assert_close(gem(x, torch.tensor([1.0]))[..., 0, 0], x.mean((2, 3)))
    big = gem(x, torch.tensor([50.0]))[..., 0, 0]
    assert torch.all(big <= x.amax((2, 3)) + 1e-5) and torch.all(big > 0.9 * x.amax((2, 3)))
    g = GeM()
    assert g.p.shape == (1,) and float(g.p.detach()) == 3.0


def test_lmcl():
    x = torch.nn.functional.normalize(torch.randn(4, 8), dim=1)
    w = torch.randn(5, 8)
    y = torch.tensor([0, 1, 2, 3])
    logits = lmcl_logits(x, w, y, s=30.0, m=0.4)
    cos = x @ torch.nn.functional.normalize(w, dim=1).T
    expected = 30 * cos
    expected[torch.arange(4), y] -= 30 * 0.4
    torch.testing.assert_close(logits, expected)
    head = MarginCosineProduct(8, 5)
    assert head(x, y).shape == (4, 5)
    heads = SettingHeads({"a": 5, "b": 3}, 8)
    assert heads.loss("b", x, torch.tensor([0, 1, 2, 0])).ndim == 0
    with pytest.raises(ValueError, match="no classifier head for setting 'c'"):
        heads.loss("c", x, y)


def test_state_dict_loading_and_errors(model, tmp_path):
    other = RetrievalModel("resnet18")
    torch.save(
        {"model_state_dict": {f"module.{k}": v for k, v in model.state_dict().items()}}, tmp_path / "w.pth"
    )
    load_user_weights(other, tmp_path / "w.pth")
    for k, v in model.state_dict().items():
        torch.testing.assert_close(other.state_dict()[k], v)
    sd = dict(model.state_dict())
    sd.pop("aggregation.3.weight")
    sd["extra.weight"] = torch.zeros(1)
    with pytest.raises(
        ValueError,
        match=r"1 missing key\(s\) \['aggregation.3.weight'\], 1 unexpected "
        r"key\(s\) "
        r"\['extra.weight'\]",
    ):
        other.load_state_dict(sd)
    torch.save(RetrievalModel("resnet18", fc_dim=256).state_dict(), tmp_path / "small.pth")
    with pytest.raises(ValueError, match="shape mismatches.*aggregation.3.weight"):
        load_user_weights(other, tmp_path / "small.pth")
    with pytest.raises(FileNotFoundError):
        load_user_weights(other, tmp_path / "none.pth")
    with pytest.raises(ValueError, match="retrieval backbone"):
        RetrievalModel("vgg16")


def test_resnet50_keys_match_cosplace_layout():
    keys = set(RetrievalModel("resnet50").state_dict())
    assert {
        "backbone.0.weight",
        "backbone.7.2.conv3.weight",
        "aggregation.1.p",
        "aggregation.3.weight",
    } <= keys


def test_search_exact_and_faiss():
    rng = np.random.default_rng(0)
    maps = rng.normal(size=(300, 16)).astype(np.float32)
    q = rng.normal(size=(7, 16)).astype(np.float32)
    sim, idx = DescriptorIndex(maps, backend="numpy").search(q, 10)
    assert idx.shape == (7, 10)
    np.testing.assert_array_equal(idx, np.argsort(-(q @ maps.T), axis=1)[:, :10])
    assert DescriptorIndex(maps).backend == "numpy"  # below the threshold
    if not faiss_available():
        pytest.skip("faiss-cpu is not installed")
    fs, fi = DescriptorIndex(maps, backend="faiss").search(q, 10)
    np.testing.assert_array_equal(fi, idx)
    np.testing.assert_allclose(fs, sim, rtol=1e-5, atol=1e-5)
    assert DescriptorIndex(maps, faiss_threshold=100).backend == "faiss"


def test_search_errors():
    with pytest.raises(ValueError, match="expected a float array"):
        DescriptorIndex(np.zeros(3))
    with pytest.raises(ValueError, match=r"\[N x 4\]"):
        DescriptorIndex(np.zeros((3, 4))).search(np.zeros((1, 5)))


@pytest.mark.slow
def test_training_resume_and_best_epoch(tmp_path):
    root = write_training_dataset(tmp_path / "data")
    cfg = {
        "name": "tiny-ret",
        "training": {"epochs": 2, "batches": 2, "batch_size": 4, "lr": 1e-3, "seed": 0, "threads": 2},
    }
    s = train_retrieval(cfg, root, tmp_path / "run", progress=False)
    assert {"val_recall_at_10", "val_recall_at_10_no_circular_padding", "images_per_s"} <= set(s)
    assert 0 <= s["val_recall_at_10"] <= 1 and s["images_per_s"] > 0 and s["epochs"] == 2
    m = load_retrieval_model(tmp_path / "run")
    assert m.describe(np.zeros((2, 48, 288), np.uint8)).shape == (2, 512)
    json.loads((tmp_path / "run" / "summary.json").read_text())
    cfg2 = {**cfg, "training": {**cfg["training"], "epochs": 3}}
    s3 = train_retrieval(cfg2, root, tmp_path / "run", resume=True, progress=False)
    assert s3["epochs"] == 3
    with pytest.raises(ValueError, match="different model"):
        train_retrieval(
            {**cfg2, "model": {"backbone": "resnet50"}}, root, tmp_path / "run", resume=True, progress=False
        )
    with pytest.raises(ValueError, match=r"training\.batchsize: unknown key; valid keys: epochs"):
        resolve_config({"training": {"batchsize": 3}})
