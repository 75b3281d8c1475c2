"""Smoke test of ``panonav bench hybrid`` (figures are printed, never asserted on)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from agents.cli import main
from vpr.learning.hybrid.bench import PHASES, conv_gflop, format_report, reference_conv_s
from vpr.learning.hybrid.cnn import PreprocessingCNN


def test_bench_hybrid_json_smoke(capsys):
    args = ["bench", "hybrid", "--json", "--presets", "hybrid-mw-tiny,hybrid-vc-tiny", "--format", "pano288",
            "--batches", "1", "--threads", "1"]  # fmt: skip
    assert main(args) == 0
    fig = json.loads(capsys.readouterr().out)
    assert [r["preset"] for r in fig["presets"]] == ["hybrid-mw-tiny", "hybrid-vc-tiny"]
    for r in fig["presets"]:
        assert r["triplets"] == 4 and r["threads"] == 1 and r["format"] == "pano288"
        assert r["cnn_precision"] == "float32"  # the tiny presets' default
        assert np.isfinite(r["triplets_per_s"]) and r["triplets_per_s"] > 0
        assert all(r[p] >= 0 for p in PHASES)
        # the phases partition the batch: their sum is its time (up to the stamps' overhead)
        assert sum(r[p] for p in PHASES) <= r["batch_s"] + 1e-6
        # every figure also as a ratio to the in-run reference
        assert r["reference_s"] > 0
        for p in (*PHASES, "batch_s"):
            assert r[p[:-2] + "_refs"] == r[p] / r["reference_s"]
        assert np.isclose(r["triplets_per_ref"], r["triplets_per_s"] * r["reference_s"])
        assert r["cnn_bound_triplets_per_s"] > 0
        # the tiny presets. CNN (3 layers of 16 filters, 7 x K) on 4x4-pooled grey pano288 (12 x 72): the
        # batch's distinct images (4 to 16) times one image's flop
        k = 5 if r["preset"] == "hybrid-mw-tiny" else 3
        one = 3 * 2 * 12 * 72 * (1 * 16 * 7 * k + 2 * 16 * 16 * 7 * k + 16 * 3) / 1e9
        n_images = r["cnn_gflop"] / one
        assert 4 <= round(n_images) <= 16 and np.isclose(n_images, round(n_images)), n_images
        assert np.isclose(r["cnn_vs_reference_rate"], r["cnn_gflop_per_s"] / r["reference_gflop_per_s"])
    text = format_report(fig)
    assert "triplets/s" in text and "hybrid-vc-tiny" in text and "[x ref]" in text and "GFLOP/s" in text


def test_bench_hybrid_cnn_precision_override(capsys):
    args = ["bench", "hybrid", "--json", "--presets", "hybrid-vc-tiny", "--format", "pano288",
            "--batches", "1", "--threads", "1", "--cnn-precision", "bfloat16"]  # fmt: skip
    assert main(args) == 0
    (r,) = json.loads(capsys.readouterr().out)["presets"]
    assert r["cnn_precision"] == "bfloat16" and r["triplets_per_s"] > 0
    assert main(["bench", "hybrid", "--cnn-precision", "float16"]) == 2
    assert "--cnn-precision" in capsys.readouterr().err


def test_conv_gflop_counts_the_paper_cnn():
    # 6 hidden 7x5 layers (3 -> 40, then 40 -> 40) and the 1x1 head (40 -> 3), 2 flop per
    # multiply-add, forward + backward = 3 x forward
    net = PreprocessingCNN.from_preset("mw")
    fwd = 2 * 64 * 384 * (3 * 40 * 35 + 5 * 40 * 40 * 35 + 40 * 3)
    assert np.isclose(conv_gflop(net, 64, 384, images=2), 3 * fwd * 2 / 1e9)
    narrow = PreprocessingCNN.from_preset("vc")  # kernel 7 x 3: fewer flop
    assert conv_gflop(narrow, 64, 384) < conv_gflop(net, 64, 384)


def test_reference_conv_restores_threads_and_rejects_bad_input():
    import torch

    before = torch.get_num_threads()
    assert reference_conv_s(1, repeat=1) > 0
    assert torch.get_num_threads() == before
    with pytest.raises(ValueError, match="threads and repeat"):
        reference_conv_s(0)


def test_bench_hybrid_rejects_bad_input(capsys):
    assert main(["bench", "hybrid", "--presets", ","]) == 2
    assert "panonav: error:" in capsys.readouterr().err
    assert main(["bench", "hybrid", "--presets", "hybrid-mw-rpe-small"]) == 2  # the pose objective
    assert "expected 'triplet'" in capsys.readouterr().err
