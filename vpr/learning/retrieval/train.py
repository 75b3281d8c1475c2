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

import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml

from vpr.evaluation.data import open_images
from vpr.learning import runs
from vpr.learning.retrieval.loss import SettingHeads
from vpr.learning.retrieval.model import MODEL_DEFAULTS, RetrievalModel, load_user_weights
from vpr.learning.triplets import SplitImages, load_split
from vpr.learning.validation import applicable
from vpr.metrics.retrieval import macro_average, recall_at_ks

__all__ = ["DEFAULTS", "resolve_config", "train_retrieval", "validation_recall", "validation_recalls"]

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


def validation_recalls(
    model: RetrievalModel, images: SplitImages, ks: list[int], spacing: float = 0.2
) -> np.ndarray:
    """Macro-averaged recall@K ``[len(ks)]`` over every ordered variant pair of the applicable
    validation images (upright, on a ``spacing`` grid)."""
    ok = applicable(images, spacing)
    idx = np.flatnonzero(ok)
    desc = dict(zip(idx.tolist(), model.describe(images.images(idx)), strict=True))
    values, settings = [], []
    for s in images.spacing:
        variants = list(dict.fromkeys(images.variant[ok & (images.setting == s)]))
        for mv in variants:
            maps = np.flatnonzero(ok & (images.setting == s) & (images.variant == mv))
            for qv in (v for v in variants if v != mv):
                qs = np.flatnonzero(ok & (images.setting == s) & (images.variant == qv))
                sim = np.stack([desc[i] for i in qs]) @ np.stack([desc[i] for i in maps]).T
                pos = (images.ix[qs][:, None] == images.ix[maps][None]) & (
                    images.iy[qs][:, None] == images.iy[maps][None]
                )
                r = recall_at_ks(sim, pos, ks)
                if np.all(np.isfinite(r)):
                    values.append(r)
                    settings.append(s)
    if not values:
        raise ValueError("validation: no validation setting has two upright variants with shared nodes")
    return macro_average(np.stack(values), settings)


def validation_recall(model: RetrievalModel, images: SplitImages, k: int = 10, spacing: float = 0.2) -> float:
    """Recall@k of :func:`validation_recalls`."""
    return float(validation_recalls(model, images, [k], spacing)[0])


def _jitter(cfg: Mapping[str, Any]):
    from torchvision.transforms import v2

    a = cfg["augmentation"]
    return v2.ColorJitter(
        brightness=a["brightness"], contrast=a["contrast"], saturation=a["saturation"], hue=a["hue"]
    )


def train_retrieval(
    config: Mapping[str, Any],
    dataset: str | Path,
    out: str | Path,
    device: str = "cpu",
    resume: bool = False,
    progress: bool = True,
) -> dict[str, Any]:
    """Train (or resume) the retrieval network; returns the summary (also ``out/summary.json``)."""
    from tqdm import tqdm

    cfg = resolve_config(config)
    dev = runs.check_device(device)
    out = Path(out)
    t_cfg, m_cfg = cfg["training"], dict(cfg["model"])
    rng = runs.start_run(out, resume, t_cfg)
    table = open_images(dataset, cfg["format"])
    train, val = load_split(table, "training"), load_split(table, "validation")
    counts, labels = _classes(train)
    init = m_cfg.pop("init_weights")
    model = RetrievalModel(**m_cfg)
    if init:
        load_user_weights(model, init)
    model.to(dev)
    heads = SettingHeads(counts, m_cfg["fc_dim"], cfg["loss"]["s"], cfg["loss"]["m"]).to(dev)
    opt = torch.optim.Adam(
        [
            {"params": model.parameters(), "lr": float(t_cfg["lr"])},
            {"params": heads.parameters(), "lr": float(t_cfg["classifier_lr"])},
        ]
    )
    jitter = _jitter(cfg)
    history: list[dict[str, Any]] = []
    losses: list[dict[str, Any]] = []
    start, best = 1, -1.0
    if resume and (out / "last.pt").exists():
        ckpt = runs.read_checkpoint(out, "retrieval")
        if ckpt["config"]["model"] != cfg["model"]:
            raise ValueError(
                f"{out}: the checkpoint is of a different model ({ckpt['config']['model']}); "
                f"this config has {cfg['model']}"
            )
        model.load_state_dict(ckpt["model"])
        heads.load_state_dict(ckpt["heads"])
        opt.load_state_dict(ckpt["optimizer"])
        runs.set_rng_state(rng, ckpt["rng"])
        history, losses, best = ckpt["metrics"], ckpt["losses"], float(ckpt["best"])
        start = int(ckpt["epoch"]) + 1
    out.mkdir(parents=True, exist_ok=True)
    runs.atomic_write_bytes(out / "config.yaml", yaml.safe_dump(cfg, sort_keys=False).encode("utf-8"))
    per_setting = {s: np.flatnonzero(train.setting == s) for s in counts}
    names = list(counts)
    train.images(np.arange(len(train)))
    for epoch in range(start, t_cfg["epochs"] + 1):
        model.train()
        t0, ep_losses = time.perf_counter(), []
        bar = runs.epoch_batches(epoch, t_cfg, progress)
        for b in bar:
            s = names[int(rng.integers(len(names)))]
            idx = rng.choice(per_setting[s], size=t_cfg["batch_size"])
            x = train.images(idx)
            if x.shape[1] == 1:
                x = x.expand(-1, 3, -1, -1)
            x = torch.stack([jitter(img) for img in x]).to(dev)
            y = torch.from_numpy(labels[idx]).to(dev)
            loss = heads.loss(s, model(RetrievalModel.normalise(x)), y)
            ep_losses.append(runs.optimizer_step(opt, loss))
            losses.append({"epoch": epoch, "batch": b, "setting": s, "loss": ep_losses[-1]})
            bar.set_postfix(loss=f"{ep_losses[-1]:.3f}")
        seconds = time.perf_counter() - t0
        recall = validation_recall(model, val, cfg["validation"]["top_k"], cfg["validation"]["spacing"])
        history.append(
            {
                "epoch": epoch,
                "train_loss": float(np.mean(ep_losses)),
                "val_recall_at_10": recall,
                "images_per_s": t_cfg["batch_size"] * t_cfg["batches"] / seconds,
                "train_seconds": seconds,
            }
        )
        improved = recall > best
        best = max(best, recall)
        ckpt = {
            "kind": "retrieval",
            "epoch": epoch,
            "config": cfg,
            "model": model.state_dict(),
            "heads": heads.state_dict(),
            "optimizer": opt.state_dict(),
            "rng": runs.rng_state(rng),
            "metrics": history,
            "losses": losses,
            "best": best,
        }
        runs.atomic_save(ckpt, out / "checkpoints" / f"epoch_{epoch:03d}.pt")
        if improved:
            runs.atomic_save(ckpt, out / "best.pt")
        runs.atomic_save(ckpt, out / "last.pt")
        runs.write_csv(out / "metrics.csv", history)
        runs.write_csv(out / "losses.csv", losses)
        runs.plot_curves(
            out / "curves.png", history, ["train_loss", "val_recall_at_10", "images_per_s"], cfg["name"]
        )
        if progress:
            tqdm.write(f"epoch {epoch}: loss {history[-1]['train_loss']:.3f}, val recall@10 {recall:.3f}")
    best_ckpt = runs.read_checkpoint(out / "best.pt", "retrieval")
    kept = RetrievalModel(**m_cfg)
    kept.load_state_dict(best_ckpt["model"])
    kept.to(dev)
    k, sp = cfg["validation"]["top_k"], cfg["validation"]["spacing"]
    no_circ = validation_recall(kept.set_circular(False), val, k, sp) if m_cfg["circular"] else None
    summary = {
        "name": cfg["name"], "val_recall_at_10": float(best_ckpt["best"]),
        "best_epoch": int(best_ckpt["epoch"]),
        "val_recall_at_10_no_circular_padding": no_circ,
        "images_per_s": float(np.mean([h["images_per_s"] for h in history])) if history else None,
        "epochs": len(history), "device": str(dev), "threads": t_cfg["threads"], "run_dir": str(out),
    }  # fmt: skip
    runs.summary_json(out / "summary.json", summary)
    return summary
