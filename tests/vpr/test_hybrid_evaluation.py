"""Evaluation plug-ins: hybrid runs and the retrieval network as registered methods."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from hybrid_data import tiny_hybrid_config, write_training_dataset

import vpr.hybrid.evaluation  # noqa: F401  (registers the plug-ins)
from vpr.evaluation.config import MethodConfig
from vpr.evaluation.data import open_images
from vpr.evaluation.methods import build_method, build_retrieval, method_kinds, retrieval_kinds
from vpr.hybrid.runs import atomic_save
from vpr.hybrid.train import train_hybrid
from vpr.retrieval.model import MODEL_DEFAULTS, RetrievalModel


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    root = tmp_path_factory.mktemp("eval")
    data = write_training_dataset(root / "data")
    train_hybrid(tiny_hybrid_config("compass", epochs=1, batches=1), data, root / "vc", progress=False)
    torch.manual_seed(0)
    ret = RetrievalModel("resnet18")
    atomic_save(
        {
            "kind": "retrieval",
            "epoch": 1,
            "config": {"model": dict(MODEL_DEFAULTS)},
            "model": ret.state_dict(),
        },
        root / "ret" / "best.pt",
    )
    return data, root


def test_registered_kinds():
    assert {"hybrid-vc", "hybrid-mw", "hybrid-mw-rpe", "cosplace"} <= set(method_kinds())
    assert "cosplace" in retrieval_kinds()


def test_hybrid_method_distances_and_pose(setup):
    data, root = setup
    images = open_images(data)
    m = build_method(MethodConfig("hvc", "hybrid-vc", {"run": str(root / "vc")}), images.fmt)
    maps = images.stack(np.arange(5))
    d = m.distances(images.load(7), maps)
    assert d.shape == (5,) and np.all((d >= 0) & (d <= 1))
    torch_m = build_method(
        MethodConfig("hvc", "hybrid-vc", {"run": str(root / "vc"), "backend": "torch"}), images.fmt
    )
    np.testing.assert_allclose(torch_m.distances(images.load(7), maps), d, atol=6e-3)
    est = m.estimate(maps[0], maps[1])
    assert np.isnan(est.alpha) and -np.pi <= est.psi < np.pi


def test_hybrid_method_errors(setup):
    data, root = setup
    fmt = open_images(data).fmt
    with pytest.raises(ValueError, match="needs minwarping / 'triplet'"):
        build_method(MethodConfig("h", "hybrid-mw", {"run": str(root / "vc")}), fmt)
    with pytest.raises(ValueError, match="params.run .* is required"):
        build_method(MethodConfig("h", "hybrid-vc", {}), fmt)
    with pytest.raises(ValueError, match="unknown parameter\\(s\\) \\['runn'\\]"):
        build_method(MethodConfig("h", "hybrid-vc", {"runn": 1}), fmt)


def test_cosplace_retrieval_and_method(setup):
    data, root = setup
    images = open_images(data)
    r = build_retrieval(MethodConfig("cosplace", "cosplace", {"run": str(root / "ret")}), images.fmt)
    sim = r.similarity(images.stack(np.arange(3)), images.stack(np.arange(6)))
    assert sim.shape == (3, 6) and np.all(sim <= 1 + 1e-5)
    m = build_method(
        MethodConfig("cp", "cosplace", {"run": str(root / "ret"), "circular": False}), images.fmt
    )
    d = m.distances(images.load(0), images.stack(np.arange(4)))
    assert d.shape == (4,) and d[0] == pytest.approx(0.0, abs=1e-5)
    with pytest.raises(ValueError, match="exactly one of params.run"):
        build_retrieval(MethodConfig("c", "cosplace", {}), images.fmt)


def test_report_figures(setup, tmp_path):
    from vpr.hybrid.figures import preprocessing_figure, retrieval_recall_figure

    data, root = setup
    info = preprocessing_figure(data, {"hybrid VC": root / "vc"}, tmp_path / "pre.png", split="validation")
    assert info["rows"] == ["raw", "edge filter", "hybrid VC"] and len(info["variants"]) == 2
    assert (tmp_path / "pre.png").stat().st_size > 1000
    rec = retrieval_recall_figure(data, root / "ret", tmp_path / "rec.png", max_k=16)
    assert len(rec["circular padding"]) == 16 and rec["circular padding"][-1] == pytest.approx(1.0)
    assert (tmp_path / "rec.png").is_file()
