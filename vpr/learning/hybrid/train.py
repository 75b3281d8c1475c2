"""Training of hybrid models (paper 000): triplet loss through the Visual Compass or MinWarping.

``train_hybrid(config, dataset, out)`` runs ``training.epochs`` epochs of ``training.batches``
batches (paper: 30 x 200) with Adam; after each epoch it computes the validation estimate of
:mod:`vpr.learning.validation` (PR AUC of reranked candidates, the baseline with edge filtering on
the same draw) and writes a checkpoint (model + optimiser state_dicts, config, metrics, per-batch
losses, RNG states) atomically, plus ``metrics.csv``, ``losses.csv`` and ``curves.png`` (layout:
:mod:`vpr.learning.runs`). The model of the last epoch is the result (paper 000 keeps epoch 30).

Exact resume: everything random comes from one numpy ``Generator`` (sampling) and torch's global
RNG (fine-search draws), both saved per epoch; ``resume=True`` restores the last checkpoint and
continues with the next epoch, giving the same losses as an uninterrupted run with the same seed
(same device and thread count).

The config (YAML or a preset of ``configs/training``) has the sections of :data:`DEFAULTS`;
``model`` is checked by :func:`vpr.learning.hybrid.models.resolve_model_conf`; ``objective: pose`` selects the
relative-pose variant (:mod:`vpr.learning.hybrid.pose_training`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml

from vpr.evaluation.data import open_images
from vpr.learning import runs
from vpr.learning.hybrid.models import HybridModel, resolve_model_conf
from vpr.learning.triplets import SplitImages, TripletSampler, batch_distances, load_split, triplet_loss
from vpr.learning.validation import baseline_pr_auc, draw_validation, feature_distances, pr_auc_of

__all__ = ["DEFAULTS", "resolve_config", "train_hybrid", "TripletObjective", "load_hybrid"]

DEFAULTS: dict[str, Any] = {
    "kind": "hybrid",
    "name": "hybrid",
    "description": "",
    "objective": "triplet",  # "triplet" (VPR) or "pose" (relative-pose variant)
    "format": "auto",
    "model": {},  # vpr.learning.hybrid.models.MODEL_DEFAULTS
    "loss": {"margin": 0.2},
    "sampling": {"triplets": 4, "negatives": 2, "negative_min_spacings": 1.5},
    "pose": {"pairs": 8, "max_node_distance": 3.0, "temperature": 2.0, "min_bearing_distance": 0.05},
    "training": {"epochs": 30, "batches": 200, "lr": 1e-3, "seed": 0, "threads": 2},
    "validation": {"positions": 100, "top_k": 10, "seed": 0, "retrieval": None, "baseline": True},
    "sweep": {},  # {key: "loss.margin", values: [...]} (the CLI runs one training per value)
}

OBJECTIVES = ("triplet", "pose")


def resolve_config(data: Mapping[str, Any]) -> dict[str, Any]:
    """Merge ``data`` over :data:`DEFAULTS` and check it (``ValueError`` on unknown keys/values)."""
    cfg = runs.merge_config(data, DEFAULTS)
    if cfg["objective"] not in OBJECTIVES:
        raise ValueError(
            f"training config 'objective': expected one of {list(OBJECTIVES)}, got {cfg['objective']!r}"
        )
    cfg["model"] = resolve_model_conf(cfg["model"])
    if cfg["objective"] == "pose" and cfg["model"]["method"] != "minwarping":
        raise ValueError("objective 'pose' needs model.method 'minwarping' (the compass gives no bearing)")
    t = cfg["training"]
    for key in ("epochs", "batches", "threads"):
        if not isinstance(t[key], int) or t[key] < 1:
            raise ValueError(f"training config training.{key}: expected a positive integer, got {t[key]!r}")
    return cfg


class TripletObjective:
    """Paper 000's triplet objective: ``sample(rng)`` a :class:`Batch`, ``loss(model, batch)``."""

    def __init__(self, cfg: Mapping[str, Any], images: SplitImages, device: torch.device) -> None:
        s = cfg["sampling"]
        self.sampler = TripletSampler(images, s["triplets"], s["negatives"], s["negative_min_spacings"])
        self.images, self.device, self.margin = images, device, float(cfg["loss"]["margin"])
        self.items_per_batch = s["triplets"]

    def sample(self, rng: np.random.Generator):
        return self.sampler.sample(rng)

    def loss(self, model: HybridModel, batch) -> torch.Tensor:
        uniq, q, p, n = batch.unique()
        imgs = self.images.images(uniq).to(self.device)
        d_pos, d_neg = batch_distances(model, imgs, batch, q, p, n)
        return triplet_loss(d_pos, d_neg, self.margin)


def _objective(cfg, images, device):
    if cfg["objective"] == "pose":
        from vpr.learning.hybrid.pose_training import PoseObjective

        return PoseObjective(cfg, images, device)
    return TripletObjective(cfg, images, device)


def _retrieval_fn(run: str | None, images: SplitImages):
    """Similarity function of a trained retrieval run (None: no retrieval stage)."""
    if run is None:
        return None
    from vpr.learning.retrieval.model import load_retrieval_model

    model = load_retrieval_model(run)
    cache: dict[int, np.ndarray] = {}

    def desc(idx: np.ndarray) -> np.ndarray:
        miss = [int(i) for i in idx if int(i) not in cache]
        if miss:
            for i, d in zip(miss, model.describe(images.raw(np.array(miss))), strict=True):
                cache[i] = d
        return np.stack([cache[int(i)] for i in idx])

    return lambda q, m: desc(q) @ desc(m).T


def load_hybrid(path: str | Path, device: str = "cpu") -> HybridModel:
    """A trained :class:`HybridModel` from a run folder or checkpoint (eval mode).

    Raises:
        ValueError: the checkpoint is not a hybrid one, or its weights do not fit its config.
    """
    ckpt = runs.read_checkpoint(path, "hybrid")
    from vpr.data.formats import PanoramaFormat

    f = ckpt["format"]
    fmt = PanoramaFormat(f["name"], f["width"], f["channels"], np.asarray(f["elevations"]))
    model = HybridModel(ckpt["config"]["model"], fmt)
    _load_weights(model, ckpt["model"], str(path))
    return model.to(device).eval()


def _load_weights(model: torch.nn.Module, state: Mapping[str, Any], where: str) -> None:
    own = model.state_dict()
    missing = sorted(set(own) - set(state))
    unexpected = sorted(set(state) - set(own))
    shapes = [k for k in set(own) & set(state) if tuple(own[k].shape) != tuple(state[k].shape)]
    if missing or unexpected or shapes:
        raise ValueError(
            f"{where}: the checkpoint's weights do not fit this model: missing keys "
            f"{missing[:8]}, unexpected keys {unexpected[:8]}, shape mismatches "
            f"{sorted(shapes)[:8]}"
        )
    model.load_state_dict(state)


def _validate(model: HybridModel, val: SplitImages, draw) -> float:
    idx = draw.images()
    feats = model.feature_images(val.images(idx))
    return pr_auc_of(
        draw, feature_distances(model.native_method(), dict(zip(idx.tolist(), feats, strict=True)))
    )


def train_hybrid(
    config: Mapping[str, Any],
    dataset: str | Path,
    out: str | Path,
    device: str = "cpu",
    resume: bool = False,
    progress: bool = True,
) -> dict[str, Any]:
    """Train (or resume) a hybrid model; returns the summary (also ``out/summary.json``).

    Raises:
        ValueError: bad config, device, dataset content (e.g. no illumination variants), an existing
            run without ``resume``, or a checkpoint of another model.
    """
    from tqdm import tqdm

    cfg = resolve_config(config)
    dev = runs.check_device(device)
    out = Path(out)
    t_cfg, v_cfg = cfg["training"], cfg["validation"]
    rng = runs.start_run(out, resume, t_cfg)
    table = open_images(dataset, cfg["format"])
    train, val = load_split(table, "training"), load_split(table, "validation")
    objective = _objective(cfg, train, dev)
    model = HybridModel(cfg["model"], table.fmt).to(dev)
    opt = torch.optim.Adam(model.parameters(), lr=float(t_cfg["lr"]))
    draw = draw_validation(
        val, v_cfg["positions"], v_cfg["top_k"], v_cfg["seed"], _retrieval_fn(v_cfg["retrieval"], val)
    )
    history: list[dict[str, Any]] = []
    losses: list[dict[str, Any]] = []
    start, baseline = 1, None
    if resume and (out / "last.pt").exists():
        ckpt = runs.read_checkpoint(out, "hybrid")
        if ckpt["config"]["model"] != cfg["model"] or ckpt["config"]["objective"] != cfg["objective"]:
            raise ValueError(
                f"{out}: the checkpoint is of a different model (its model config "
                f"{ckpt['config']['model']}, objective {ckpt['config']['objective']!r}); "
                f"this config has {cfg['model']}, objective {cfg['objective']!r}"
            )
        _load_weights(model, ckpt["model"], str(out / "last.pt"))
        opt.load_state_dict(ckpt["optimizer"])
        runs.set_rng_state(rng, ckpt["rng"])
        history, losses, baseline = ckpt["metrics"], ckpt["losses"], ckpt.get("baseline")
        start = int(ckpt["epoch"]) + 1
    out.mkdir(parents=True, exist_ok=True)
    runs.atomic_write_bytes(out / "config.yaml", yaml.safe_dump(cfg, sort_keys=False).encode("utf-8"))
    if baseline is None and v_cfg["baseline"]:
        baseline = baseline_pr_auc(val, draw, cfg["model"]["method"])
    fmt = {
        "name": table.fmt.name,
        "width": table.fmt.width,
        "channels": table.fmt.channels,
        "elevations": table.fmt.elevations.tolist(),
    }
    # Load the training images once, so the timing measures training and not PNG decoding.
    train.images(np.arange(len(train)))
    for epoch in range(start, t_cfg["epochs"] + 1):
        model.train()
        t0, ep_losses = time.perf_counter(), []
        bar = runs.epoch_batches(epoch, t_cfg, progress)
        for b in bar:
            batch = objective.sample(rng)
            loss = objective.loss(model, batch)
            ep_losses.append(runs.optimizer_step(opt, loss))
            losses.append({"epoch": epoch, "batch": b, "loss": ep_losses[-1]})
            bar.set_postfix(loss=f"{ep_losses[-1]:.4f}")
        seconds = time.perf_counter() - t0
        val_auc = _validate(model, val, draw)
        history.append({
            "epoch": epoch, "train_loss": float(np.mean(ep_losses)), "val_pr_auc": val_auc,
            "baseline_val_pr_auc": math.nan if baseline is None else baseline,
            "items_per_s": objective.items_per_batch * t_cfg["batches"] / seconds, "train_seconds": seconds,
        })  # fmt: skip
        ckpt = {
            "kind": "hybrid",
            "epoch": epoch,
            "config": cfg,
            "format": fmt,
            "model": model.state_dict(),
            "optimizer": opt.state_dict(),
            "rng": runs.rng_state(rng),
            "metrics": history,
            "losses": losses,
            "baseline": baseline,
        }
        runs.atomic_save(ckpt, out / "checkpoints" / f"epoch_{epoch:03d}.pt")
        runs.atomic_save(ckpt, out / "last.pt")
        runs.write_csv(out / "metrics.csv", history)
        runs.write_csv(out / "losses.csv", losses)
        runs.plot_curves(
            out / "curves.png", history, ["train_loss", "val_pr_auc", "items_per_s"], cfg["name"]
        )
        if progress:
            tqdm.write(
                f"epoch {epoch}: loss {history[-1]['train_loss']:.4f}, val PR AUC {val_auc:.3f} "
                f"(baseline {baseline if baseline is not None else float('nan'):.3f})"
            )
    last = history[-1] if history else {}
    summary = {
        "name": cfg["name"], "objective": cfg["objective"], "method": cfg["model"]["method"],
        "val_pr_auc": last.get("val_pr_auc"), "baseline_val_pr_auc": baseline,
        "triplets_per_s": float(np.mean([h["items_per_s"] for h in history])) if history else None,
        "epochs": len(history), "device": str(dev), "threads": t_cfg["threads"], "run_dir": str(out),
        "validation_positions": int(draw.query.size),
    }  # fmt: skip
    runs.summary_json(out / "summary.json", summary)
    return summary
