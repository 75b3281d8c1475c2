"""``panonav train hybrid|retrieval``: registration, arguments and error paths of the commands."""

from __future__ import annotations

import argparse

import pytest
import torch

from vpr.learning import cli as learning_cli


def _parse(argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="panonav")
    learning_cli.register(p.add_subparsers(dest="command"))
    return p.parse_args(argv)


def test_arguments():
    a = _parse(["train", "hybrid", "hybrid-vc-small", "--dataset", "D", "--out", "R", "--resume", "--json"])
    assert (a.config, a.dataset, a.out, a.device, a.resume, a.json) == (
        "hybrid-vc-small",
        "D",
        "R",
        "cpu",
        True,
        True,
    )
    a = _parse(["train", "retrieval", "retrieval-small", "--dataset", "D", "--out", "R", "--device", "cuda"])
    assert a.device == "cuda" and a.func.__name__ == "train_retrieval_command"
    with pytest.raises(SystemExit):
        _parse(["train", "hybrid", "x", "--out", "R"])  # --dataset is required


def test_unknown_preset_is_a_clear_error(tmp_path):
    a = _parse(["train", "hybrid", "hybrid-xx", "--dataset", str(tmp_path), "--out", str(tmp_path / "r")])
    with pytest.raises(
        ValueError, match="unknown hybrid training preset 'hybrid-xx'; presets: .*hybrid-mw-small"
    ):
        a.func(a)
    a = _parse(["train", "retrieval", "nope", "--dataset", str(tmp_path), "--out", str(tmp_path / "r")])
    with pytest.raises(
        ValueError, match="unknown retrieval training preset 'nope'; presets: .*retrieval-small"
    ):
        a.func(a)


def test_missing_dataset_is_a_clear_error(tmp_path):
    a = _parse(
        ["train", "hybrid", "hybrid-vc-small", "--dataset", str(tmp_path / "none"), "--out", str(tmp_path)]
    )
    with pytest.raises(FileNotFoundError, match="not a dataset folder"):
        a.func(a)


@pytest.mark.skipif(torch.cuda.is_available(), reason="a CUDA GPU is present: the error path does not apply")
def test_cuda_without_gpu(tmp_path):
    a = _parse(
        [
            "train",
            "retrieval",
            "retrieval-small",
            "--dataset",
            str(tmp_path),
            "--out",
            str(tmp_path / "r"),
            "--device",
            "cuda",
        ]
    )
    with pytest.raises(ValueError, match="no CUDA GPU is available to torch"):
        a.func(a)


def test_training_yaml_without_model_is_an_error(tmp_path):
    """Issue 17: a training YAML without ``model:`` silently used the defaults."""
    cfg = tmp_path / "nomodel.yaml"
    cfg.write_text("kind: hybrid\ntraining: {epochs: 1}\n")
    a = _parse(["train", "hybrid", str(cfg), "--dataset", str(tmp_path), "--out", str(tmp_path / "r")])
    with pytest.raises(ValueError, match="nomodel.yaml: model: missing required section"):
        a.func(a)


def test_train_help_lists_every_preset_with_its_description(capsys):
    """``panonav train --help`` (and ``train hybrid|retrieval --help``) list the presets, one line each."""
    from agents.cli import main
    from vpr.learning.runs import preset_names

    assert main(["train", "--help"]) == 0
    out = capsys.readouterr().out
    lines = {ln.split()[0]: ln for ln in out.splitlines() if ln.startswith("  ") and ln.split()
             and ln.split()[0] in preset_names()}
    assert set(lines) == set(preset_names()) and len(lines) >= 9
    assert "(hybrid) paper 000 hybrid Visual Compass" in lines["hybrid-vc"]
    assert "(retrieval)" in lines["retrieval-small"]
    for kind in ("hybrid", "retrieval"):
        assert main(["train", kind, "--help"]) == 0
        listed = {ln.split()[0] for ln in capsys.readouterr().out.splitlines()
                  if ln.startswith("  ") and ln.split() and ln.split()[0] in preset_names()}
        assert listed == set(preset_names(kind))


def test_seed_option_replaces_the_training_seed():
    from vpr.learning.cli import _with_seed
    from vpr.learning.runs import load_config

    a = _parse(["train", "hybrid", "hybrid-vc-medium", "--dataset", "D", "--out", "R", "--seed", "7"])
    assert a.seed == 7
    assert _parse(["train", "retrieval", "retrieval-medium", "--dataset", "D", "--out", "R"]).seed is None
    cfg = load_config("hybrid-vc-medium", "hybrid")
    seeded = _with_seed(cfg, 7)
    assert seeded["training"]["seed"] == 7 and cfg["training"]["seed"] == 0  # the preset is not changed
    assert {k: v for k, v in seeded["training"].items() if k != "seed"} == {
        k: v for k, v in cfg["training"].items() if k != "seed"}
    assert _with_seed(cfg, None) is cfg
    with pytest.raises(SystemExit):
        _parse(["train", "hybrid", "x", "--dataset", "D", "--out", "R", "--seed", "-1"])
