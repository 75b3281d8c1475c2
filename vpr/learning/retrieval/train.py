"""Training of the CosPlace-style retrieval network on a panonav grid dataset (paper 000).

One class per grid node of each training setting, one LMCL head per setting
(:mod:`vpr.learning.retrieval.loss`);
a batch (``batch_size`` 32 in the paper) is drawn from one setting at a time (uniformly), its images
uniformly from that setting's images (any variant), with colour jitter (brightness, contrast, saturation
0.2, no hue). Adam on the network (``lr``) and the heads (``classifier_lr``), like CosPlace. After each
epoch recall@10 on the validation split (upright images on a 20 cm grid, every ordered variant pair of
a setting, macro-averaged) decides the kept model (``best.pt``); ``last.pt`` is what ``--resume`` reads.
``model.init_weights`` starts from a user's state_dict (fine-tuning, e.g. official CosPlace weights).

Resume is exact as for the hybrid trainer (numpy ``Generator`` for sampling, torch RNG for the
jitter, both in every checkpoint). ``val_recall_at_10_no_circular_padding`` evaluates the kept
weights with the backbone's padding switched back to zeros (:meth:`RetrievalModel.set_circular`).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch

from vpr.learning import runs
from vpr.learning.fit import fit
from vpr.learning.images import SplitImages
from vpr.learning.retrieval.loss import SettingHeads
from vpr.learning.retrieval.model import MODEL_DEFAULTS, RetrievalModel, load_user_weights
from vpr.learning.validation import validation_recall

__all__ = ["DEFAULTS", "resolve_config", "train_retrieval"]

DEFAULTS: dict[str, Any] = {
    "kind": "retrieval",
    "name": "retrieval",
    "description": "",
    "format": "auto",
    "model": {**MODEL_DEFAULTS, "init_weights": None},
    "loss": {"s": 30.0, "m": 0.4},
    "augmentation": {"brightness": 0.2, "contrast": 0.2, "saturation": 0.2, "hue": 0.0},
    "training": {
        "epochs": 100,
        "batches": 200,
        "batch_size": 32,
        "lr": 1e-4,
        "classifier_lr": 1e-2,
        "seed": 0,
        "threads": 2,
        "patience": None,
    },
    "validation": {"top_k": 10, "spacing": 0.2},
}


def resolve_config(data: Mapping[str, Any]) -> dict[str, Any]:
    """Merge over :data:`DEFAULTS`; unknown keys raise ``ValueError``."""
    cfg = runs.merge_config(data, DEFAULTS)
    for key in ("epochs", "batches", "batch_size", "threads"):
        v = cfg["training"][key]
        if not isinstance(v, int) or v < 1:
            raise ValueError(f"training config training.{key}: expected a positive integer, got {v!r}")
    runs.check_patience(cfg["training"]["patience"])
    return cfg


def _classes(images: SplitImages) -> tuple[dict[str, int], np.ndarray]:
    """Classes per setting and the class label of every image (its node within the setting)."""
    labels = np.zeros(len(images), dtype=np.int64)
    counts: dict[str, int] = {}
    for s in images.spacing:
        sel = np.flatnonzero(images.setting == s)
        keys = [f"{a}_{b}" for a, b in zip(images.ix[sel], images.iy[sel], strict=True)]
        uniq = {k: n for n, k in enumerate(dict.fromkeys(keys))}
        labels[sel] = [uniq[k] for k in keys]
        counts[s] = len(uniq)
    return counts, labels


def _jitter(cfg: Mapping[str, Any]):
    from torchvision.transforms import v2

    a = cfg["augmentation"]
    return v2.ColorJitter(
        brightness=a["brightness"], contrast=a["contrast"], saturation=a["saturation"], hue=a["hue"]
    )


class _RetrievalTask:
    """The retrieval specifics of :func:`vpr.learning.fit.fit`: per-setting heads, jitter, recall@10."""

    kind, rate_key, loss_format = "retrieval", "images_per_s", ".3f"
    best_key, best_mode = "val_recall_at_10", "max"
    curve_keys = ("train_loss", "val_recall_at_10", "images_per_s")

    def __init__(
        self, cfg: Mapping[str, Any], train: SplitImages, val: SplitImages, dev: torch.device
    ) -> None:
        t_cfg, self.m_cfg = cfg["training"], dict(cfg["model"])
        self.cfg, self.train, self.val, self.dev = cfg, train, val, dev
        counts, self.labels = _classes(train)
        init = self.m_cfg.pop("init_weights")
        self.model = RetrievalModel(**self.m_cfg)
        if init:
            load_user_weights(self.model, init)
        self.model.to(dev)
        self.heads = SettingHeads(counts, self.m_cfg["fc_dim"], cfg["loss"]["s"], cfg["loss"]["m"]).to(dev)
        self.optimizer = torch.optim.Adam(
            [
                {"params": self.model.parameters(), "lr": float(t_cfg["lr"])},
                {"params": self.heads.parameters(), "lr": float(t_cfg["classifier_lr"])},
            ]
        )
        self.jitter = _jitter(cfg)
        self.items_per_batch = t_cfg["batch_size"]
        self.per_setting = {s: np.flatnonzero(train.setting == s) for s in counts}
        self.names = list(counts)

    def restore(self, ckpt: Mapping[str, Any], where: Path) -> None:
        if ckpt["config"]["model"] != self.cfg["model"]:
            raise ValueError(
                f"{where}: the checkpoint is of a different model ({ckpt['config']['model']}); "
                f"this config has {self.cfg['model']}"
            )
        self.model.load_state_dict(ckpt["model"])
        self.heads.load_state_dict(ckpt["heads"])

    def prepare(self) -> None:
        self.train.images(np.arange(len(self.train)))

    def batch_loss(self, rng: np.random.Generator) -> tuple[torch.Tensor, dict[str, Any]]:
        s = self.names[int(rng.integers(len(self.names)))]
        idx = rng.choice(self.per_setting[s], size=self.items_per_batch)
        x = self.train.images(idx)
        if x.shape[1] == 1:
            x = x.expand(-1, 3, -1, -1)
        x = torch.stack([self.jitter(img) for img in x]).to(self.dev)
        y = torch.from_numpy(self.labels[idx]).to(self.dev)
        return self.heads.loss(s, self.model(RetrievalModel.normalise(x)), y), {"setting": s}

    def validate(self) -> dict[str, float]:
        v = self.cfg["validation"]
        return {"val_recall_at_10": validation_recall(self.model, self.val, v["top_k"], v["spacing"])}

    def checkpoint_entries(self) -> dict[str, Any]:
        return {"model": self.model.state_dict(), "heads": self.heads.state_dict()}

    def epoch_message(self, row: Mapping[str, Any]) -> str:
        r = row
        return f"epoch {r['epoch']}: loss {r['train_loss']:.3f}, val recall@10 {r['val_recall_at_10']:.3f}"

    def summary(self, history: list[dict[str, Any]], out: Path) -> dict[str, Any]:
        best_ckpt = runs.read_checkpoint(out / "best.pt", "retrieval")
        kept = RetrievalModel(**self.m_cfg)
        kept.load_state_dict(best_ckpt["model"])
        kept.to(self.dev)
        k, sp = self.cfg["validation"]["top_k"], self.cfg["validation"]["spacing"]
        no_circ = None
        if self.m_cfg["circular"]:
            no_circ = validation_recall(kept.set_circular(False), self.val, k, sp)
        return {
            "name": self.cfg["name"], "val_recall_at_10": float(best_ckpt["best"]),
            "best_epoch": int(best_ckpt["epoch"]),
            "val_recall_at_10_no_circular_padding": no_circ,
            "images_per_s": float(np.mean([h["images_per_s"] for h in history])) if history else None,
            "epochs": len(history), "device": str(self.dev), "threads": self.cfg["training"]["threads"],
            "run_dir": str(out),
        }  # fmt: skip


def train_retrieval(
    config: Mapping[str, Any], dataset: str | Path, out: str | Path, device: str = "cpu",
    resume: bool = False, progress: bool = True,
) -> dict[str, Any]:  # fmt: skip
    """Train (or resume) the retrieval network with :func:`vpr.learning.fit.fit`; returns the
    summary (also ``out/summary.json``)."""
    cfg = resolve_config(config)
    return fit(_RetrievalTask, cfg, dataset, out, device=device, resume=resume, progress=progress)
