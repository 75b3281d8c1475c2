"""Smoke test of ``panonav bench minwarping`` (figures are printed, never asserted on)."""

from __future__ import annotations

import json

import numpy as np

from agents.cli import main
from vpr.holistic.bench import bench_pairs, format_report

KEYS = ("native_stack_ms", "native_search_ms", "native_total_ms", "native_compass_total_ms",
        "torch_total_ms", "torch_forward_backward_ms", "numpy_total_ms", "batch_pairs_per_s",
        "torch_thread_forward_backward_ms", "torch_thread_soft_forward_backward_ms", "torch_soft_vs_hard")


def test_bench_json_smoke(capsys):
    assert main(["bench", "minwarping", "--json", "--pairs", "2", "--maps", "20"]) == 0
    fig = json.loads(capsys.readouterr().out)
    for key in KEYS:
        assert key in fig and np.isfinite(fig[key]) and fig[key] > 0
    assert fig["native_total_vs_numpy"] > 0
    text = format_report(fig)
    assert "native stack" in text and "pairs/s" in text and "torch, one thread" in text


def test_bench_pairs_are_seeded():
    a, b = bench_pairs(3, seed=4), bench_pairs(3, seed=4)
    assert all(np.array_equal(x[0], y[0]) and np.array_equal(x[1], y[1]) for x, y in zip(a, b, strict=True))
    assert a[0][0].shape == (48, 288) and a[0][0].dtype == np.uint8


def test_bench_rejects_bad_counts(capsys):
    assert main(["bench", "minwarping", "--pairs", "0"]) == 2
    assert "panonav: error:" in capsys.readouterr().err
