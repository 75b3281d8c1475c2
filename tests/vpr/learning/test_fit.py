"""The shared training loop ``vpr.learning.fit.fit`` with a small regression task of its own."""

from __future__ import annotations

import csv
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
from hybrid_data import write_training_dataset

from vpr.learning.fit import fit
from vpr.learning.images import SplitImages
from vpr.learning.runs import read_checkpoint


class _Regression:
    """Fit ``y = x @ [1, -2]`` with a linear layer; batches drawn from the run's numpy generator."""

    kind, rate_key, best_key, best_mode, loss_format = "retrieval", "samples_per_s", "val_score", "max", ".3f"
    curve_keys = ("train_loss", "val_score")
    items_per_batch = 8

    def __init__(self, cfg: Mapping[str, Any], train: SplitImages, val: SplitImages, dev: torch.device):
        self.cfg, self.n_train = cfg, len(train)
        self.model = torch.nn.Linear(2, 1, bias=cfg["model"]["bias"]).to(dev)
        self.optimizer = torch.optim.SGD(self.model.parameters(), lr=cfg["training"]["lr"])
        self.prepared = 0
        g = np.random.default_rng(123)
        self.val_x = torch.from_numpy(g.normal(size=(32, 2)).astype(np.float32))

    @staticmethod
    def target(x: torch.Tensor) -> torch.Tensor:
        return x @ torch.tensor([[1.0], [-2.0]])

    def restore(self, ckpt: Mapping[str, Any], where: Path) -> None:
        if ckpt["config"]["model"] != self.cfg["model"]:
            raise ValueError(f"{where}: the checkpoint is of a different model")
        self.model.load_state_dict(ckpt["model"])

    def prepare(self) -> None:
        self.prepared += 1

    def batch_loss(self, rng: np.random.Generator) -> tuple[torch.Tensor, dict[str, Any]]:
        x = torch.from_numpy(rng.normal(size=(self.items_per_batch, 2)).astype(np.float32))
        x = x + 0.01 * torch.randn(x.shape)  # torch's global RNG is part of the run's state too
        return torch.mean((self.model(x) - self.target(x)) ** 2), {"draw": int(rng.integers(100))}

    def validate(self) -> dict[str, float]:
        with torch.no_grad():
            return {"val_score": -float(torch.mean((self.model(self.val_x) - self.target(self.val_x)) ** 2))}

    def checkpoint_entries(self) -> dict[str, Any]:
        return {"model": self.model.state_dict()}

    def epoch_message(self, row: Mapping[str, Any]) -> str:
        return f"epoch {row['epoch']}: score {row['val_score']:.3f}"

    def summary(self, history: list[dict[str, Any]], out: Path) -> dict[str, Any]:
        return {"epochs": len(history), "train_images": self.n_train, "prepared": self.prepared}


def _cfg(epochs: int, bias: bool = True) -> dict[str, Any]:
    return {
        "name": "regression",
        "format": "auto",
        "model": {"bias": bias},
        "training": {"epochs": epochs, "batches": 5, "lr": 0.05, "seed": 3, "threads": 1},
    }


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def _untimed(rows: list[dict[str, str]]) -> list[dict[str, str]]:
    return [{k: v for k, v in r.items() if not k.endswith(("_per_s", "_seconds"))} for r in rows]


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    return write_training_dataset(tmp_path_factory.mktemp("fit-data"))


def test_run_files_best_epoch_and_exact_resume(dataset, tmp_path, capsys):
    full = fit(_Regression, _cfg(4), dataset, tmp_path / "full", progress=True)
    assert full["epochs"] == 4 and full["train_images"] > 0 and full["prepared"] == 1
    assert "epoch 4: score" in capsys.readouterr().out
    run = tmp_path / "full"
    assert json.loads((run / "summary.json").read_text()) == full
    for name in ("config.yaml", "last.pt", "best.pt", "metrics.csv", "losses.csv", "curves.png"):
        assert (run / name).is_file(), name
    assert sorted(p.name for p in (run / "checkpoints").iterdir()) == [f"epoch_00{i}.pt" for i in range(1, 5)]
    metrics = _rows(run / "metrics.csv")
    assert list(metrics[0]) == ["epoch", "train_loss", "val_score", "samples_per_s", "train_seconds"]
    losses = _rows(run / "losses.csv")
    assert list(losses[0]) == ["epoch", "batch", "draw", "loss"] and len(losses) == 20
    assert float(losses[-1]["loss"]) < float(losses[0]["loss"])
    scores = [float(r["val_score"]) for r in metrics]
    best = read_checkpoint(run / "best.pt", "retrieval")
    assert best["epoch"] == 1 + int(np.argmax(scores)) and best["best"] == pytest.approx(max(scores))
    assert read_checkpoint(run, "retrieval")["epoch"] == 4

    part = tmp_path / "part"
    fit(_Regression, _cfg(2), dataset, part, progress=False)
    resumed = fit(_Regression, _cfg(4), dataset, part, resume=True, progress=False)
    assert resumed["epochs"] == 4
    assert (part / "losses.csv").read_text() == (run / "losses.csv").read_text()
    assert _untimed(_rows(part / "metrics.csv")) == _untimed(metrics)
    a, b = read_checkpoint(part, "retrieval")["model"], read_checkpoint(run, "retrieval")["model"]
    assert all(torch.equal(a[k], b[k]) for k in a)


def test_existing_run_other_model_and_other_kind(dataset, tmp_path):
    run = tmp_path / "r"
    fit(_Regression, _cfg(1), dataset, run, progress=False)
    with pytest.raises(ValueError, match="already holds a training run; pass --resume"):
        fit(_Regression, _cfg(2), dataset, run, progress=False)
    with pytest.raises(ValueError, match="different model"):
        fit(_Regression, _cfg(2, bias=False), dataset, run, resume=True, progress=False)
    with pytest.raises(ValueError, match="a 'retrieval' checkpoint, expected a 'hybrid' one"):
        read_checkpoint(run, "hybrid")
    with pytest.raises(ValueError, match="device"):
        fit(_Regression, _cfg(1), dataset, tmp_path / "d", device="gpu", progress=False)


def test_resume_refuses_an_empty_folder_and_another_config(dataset, tmp_path):
    """Issue 17: ``--resume`` into an empty folder or with a changed config no longer restarts or
    carries on without a word."""
    with pytest.raises(ValueError, match="--resume: .* holds no training run to continue"):
        fit(_Regression, _cfg(1), dataset, tmp_path / "fresh", resume=True, progress=False)
    run = tmp_path / "r"
    fit(_Regression, _cfg(1), dataset, run, progress=False)
    other = _cfg(2)
    other["training"] = {**other["training"], "lr": other["training"]["lr"] * 2}
    with pytest.raises(ValueError, match=r"--resume: the config differs .* at training\.lr"):
        fit(_Regression, other, dataset, run, resume=True, progress=False)
    assert fit(_Regression, _cfg(2), dataset, run, resume=True, progress=False)["epochs"] == 2


class _Scripted(_Regression):
    """Validation scores scripted per epoch: best at epoch 2, worse afterwards."""

    SCORES = (0.1, 0.5, 0.4, 0.3, 0.2, 0.1, 0.0, -0.1)

    def validate(self) -> dict[str, float]:
        self.calls = getattr(self, "calls", 0) + 1
        return {"val_score": self.SCORES[self.calls - 1]}

    def restore(self, ckpt: Mapping[str, Any], where: Path) -> None:
        super().restore(ckpt, where)
        self.calls = int(ckpt["epoch"])


def test_early_stopping_keeps_the_best_epoch_and_resumes_to_nothing(dataset, tmp_path, capsys):
    from vpr.learning.fit import epochs_since_best

    cfg = _cfg(8)
    cfg["training"]["patience"] = 2
    run = tmp_path / "es"
    out = fit(_Scripted, cfg, dataset, run, progress=True)
    assert out["epochs"] == 4  # epochs 3 and 4 did not beat epoch 2: stop before epoch 5
    assert "early stop before epoch 5: val_score has not improved for 2 epochs (best: epoch 2)" in \
        capsys.readouterr().out
    assert read_checkpoint(run / "best.pt", "retrieval")["epoch"] == 2
    assert read_checkpoint(run, "retrieval")["epoch"] == 4
    again = fit(_Scripted, cfg, dataset, run, resume=True, progress=False)
    assert again["epochs"] == 4 and len(_rows(run / "metrics.csv")) == 4
    cfg["training"]["patience"] = None
    assert fit(_Scripted, cfg, dataset, tmp_path / "all", progress=False)["epochs"] == 8
    rows = [{"s": v} for v in (0.1, 0.3, 0.3, float("nan"), 0.2)]
    assert epochs_since_best(rows, "s") == 3 and epochs_since_best(rows[:2], "s") == 0
    assert epochs_since_best([], "s") == 0
    assert epochs_since_best(rows, "s", "min") == 4 and epochs_since_best(rows[:3], "s", "min") == 2
    with pytest.raises(ValueError, match="mode must be 'max' or 'min'"):
        epochs_since_best(rows, "s", "lowest")


class _ScriptedError(_Scripted):
    """Scripted figures read as an error (smaller is better): best at epoch 2 (as a score, epoch 1)."""

    SCORES = (0.5, 0.2, 0.3, 0.4, 0.0, 0.0, 0.0, 0.0)
    best_mode = "min"


def test_early_stopping_on_an_error_keeps_the_smallest(dataset, tmp_path):
    cfg = _cfg(8)
    cfg["training"]["patience"] = 2
    out = fit(_ScriptedError, cfg, dataset, tmp_path / "min", progress=False)
    assert out["epochs"] == 4  # epochs 3 and 4 did not go below epoch 2's 0.2: stop before epoch 5
    assert read_checkpoint(tmp_path / "min" / "best.pt", "retrieval")["epoch"] == 2
    assert read_checkpoint(tmp_path / "min" / "best.pt", "retrieval")["best"] == pytest.approx(0.2)
