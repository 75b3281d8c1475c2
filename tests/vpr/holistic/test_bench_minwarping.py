"""Smoke test of ``panonav bench minwarping`` (figures are printed, never asserted on)."""

from __future__ import annotations

import json

import numpy as np

from agents.cli import main
from vpr.holistic.bench import WARPINGSIMD_YARDSTICKS, bench_pairs, format_report, yardstick_ms

KEYS = ("native_stack_ms", "native_search_ms", "native_total_ms", "native_compass_total_ms",
        "torch_total_ms", "torch_forward_backward_ms", "numpy_total_ms", "batch_pairs_per_s",
        "yardstick_ms", "offermann_ms", "batch_pairs_per_cpu_s",
        "torch_thread_forward_backward_ms", "torch_thread_soft_forward_backward_ms", "torch_soft_vs_hard")
#: every figure of issue 16's "Must show" as a ratio to the in-run reference (the yardstick)
RATIOS = ("native_total_yardsticks", "native_total_vs_warpingsimd", "native_compass_total_vs_warpingsimd",
          "offermann_yardsticks", "offermann_vs_warpingsimd", "batch_pairs_per_yardstick",
          "torch_forward_backward_yardsticks", "batch_compass_pairs_per_yardstick",
          "batch_cpu_pairs_per_yardstick",
          "torch_thread_forward_backward_yardsticks", "torch_thread_soft_forward_backward_yardsticks")


def test_bench_json_smoke(capsys):
    assert main(["bench", "minwarping", "--json", "--pairs", "2", "--maps", "20"]) == 0
    cap = capsys.readouterr()
    fig = json.loads(cap.out)
    for key in KEYS:
        assert key in fig and np.isfinite(fig[key]) and fig[key] > 0
    assert fig["native_total_vs_numpy"] > 0
    for key in RATIOS:
        assert np.isfinite(fig[key]) and fig[key] > 0, key
    # the ratios are the figures over the same in-run reference
    assert fig["offermann_yardsticks"] == fig["offermann_ms"] / fig["yardstick_ms"]
    ws = WARPINGSIMD_YARDSTICKS["single"]
    assert fig["native_total_vs_warpingsimd"] == fig["native_total_yardsticks"] / ws
    text = format_report(fig)
    assert "native stack" in text and "pairs/s" in text and "offermann" in text and "x WarpingSIMD" in text
    assert fig["torch_cpu_path"] == "native float kernels"
    assert "torch (native float kernels), one thread" in text
    # every printed figure comes with its ratio to the yardstick
    assert f"[{fig['torch_thread_forward_backward_yardsticks']:.1f}]" in text
    assert f"{fig['batch_compass_pairs_per_yardstick']:.3f} pairs per yardstick" in text
    assert "[1/8] yardstick" in cap.err


def test_yardstick_is_positive_for_any_seed():
    a, b = yardstick_ms(repeat=3, seed=0), yardstick_ms(repeat=3, seed=1)
    assert a > 0 and b > 0


def test_bench_pairs_are_seeded():
    a, b = bench_pairs(3, seed=4), bench_pairs(3, seed=4)
    assert all(np.array_equal(x[0], y[0]) and np.array_equal(x[1], y[1]) for x, y in zip(a, b, strict=True))
    assert a[0][0].shape == (48, 288) and a[0][0].dtype == np.uint8


def test_bench_rejects_bad_counts(capsys):
    assert main(["bench", "minwarping", "--pairs", "0"]) == 2
    assert "panonav: error:" in capsys.readouterr().err
