"""Smoke test of ``panonav bench hybrid`` (figures are printed, never asserted on)."""

from __future__ import annotations

import json

import numpy as np

from agents.cli import main
from vpr.learning.hybrid.bench import PHASES, format_report


def test_bench_hybrid_json_smoke(capsys):
    args = ["bench", "hybrid", "--json", "--presets", "hybrid-mw-tiny,hybrid-vc-tiny", "--format", "pano288",
            "--batches", "1", "--threads", "1"]  # fmt: skip
    assert main(args) == 0
    fig = json.loads(capsys.readouterr().out)
    assert [r["preset"] for r in fig["presets"]] == ["hybrid-mw-tiny", "hybrid-vc-tiny"]
    for r in fig["presets"]:
        assert r["triplets"] == 4 and r["threads"] == 1 and r["format"] == "pano288"
        assert np.isfinite(r["triplets_per_s"]) and r["triplets_per_s"] > 0
        assert all(r[p] >= 0 for p in PHASES)
        # the phases partition the batch: their sum is its time (up to the stamps' overhead)
        assert sum(r[p] for p in PHASES) <= r["batch_s"] + 1e-6
    text = format_report(fig)
    assert "triplets/s" in text and "hybrid-vc-tiny" in text


def test_bench_hybrid_rejects_bad_input(capsys):
    assert main(["bench", "hybrid", "--presets", ","]) == 2
    assert "panonav: error:" in capsys.readouterr().err
    assert main(["bench", "hybrid", "--presets", "hybrid-mw-rpe-small"]) == 2  # the pose objective
    assert "expected 'triplet'" in capsys.readouterr().err
