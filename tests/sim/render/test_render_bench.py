"""``bench render``: the benchmark runs, returns the documented keys, and its parser works."""

from __future__ import annotations

import argparse
import json

import pytest

from sim.render.bench import _print_table, add_bench_render_parser, run_render_benchmark

KEYS = {"pano288_per_s", "pano384_per_s", "pano384_shadows_per_s", "fisheye_per_s", "cube_ms",
        "read_ms", "remap_pano288_ms", "remap_pano384_ms", "remap_fisheye_ms", "pano288_camera_per_s"}


@pytest.mark.slow
def test_benchmark_keys_and_cli_json(capsys):
    parser = argparse.ArgumentParser(prog="panonav bench")
    add_bench_render_parser(parser.add_subparsers())
    args = parser.parse_args(["render", "--json", "--seconds", "0.05"])
    assert args.func(args) == 0
    res = json.loads(capsys.readouterr().out)
    assert KEYS <= set(res)
    assert all(res[k] > 0 for k in KEYS)  # figures only; tests never assert on speed
    _print_table(res)
    assert "pano384 + shadows" in capsys.readouterr().out


def test_bench_unknown_scene_is_an_error():
    with pytest.raises(ValueError, match="unknown scene 'kitchen'"):
        run_render_benchmark(0.01, scene="kitchen")


def test_one_core_pins_and_restores_the_thread_settings(monkeypatch):
    import os

    import cv2
    import torch

    from sim.render.bench import one_core

    monkeypatch.setenv("LP_NUM_THREADS", "4")
    before = (cv2.getNumThreads(), torch.get_num_threads())
    with one_core():
        assert os.environ["LP_NUM_THREADS"] == "1"
        assert cv2.getNumThreads() == 1 and torch.get_num_threads() == 1
    assert os.environ["LP_NUM_THREADS"] == "4"
    assert (cv2.getNumThreads(), torch.get_num_threads()) == before
