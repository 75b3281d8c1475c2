"""Training of hybrid models (paper 000): triplet loss through the Visual Compass or MinWarping.

``train_hybrid(config, dataset, out)`` runs ``training.epochs`` epochs of ``training.batches``
batches (paper: 30 x 200) with Adam (``training.patience``: stop early once the validation PR AUC
has not improved for that many epochs, and keep the best epoch as ``best.pt``, the checkpoint the
evaluation then loads); after each epoch it computes the validation estimate of
:mod:`vpr.learning.validation` (PR AUC of reranked candidates, the baseline with edge filtering on
the same draw) and writes a checkpoint (model + optimiser state_dicts, config, metrics, per-batch
losses, RNG states) atomically; with ``training.bn_recalibration: N`` (the medium presets) the
CNN's batch-norm statistics are first recomputed over N fixed training images
(:func:`recalibration_images`), so the validation and the checkpoint use the statistics of the
trained weights rather than running averages that still hold most of their initial values, plus
``metrics.csv``, ``losses.csv`` and ``curves.png`` (layout:
:mod:`vpr.learning.runs`). The model of the last epoch is the result (paper 000 keeps epoch 30).

Exact resume: everything random comes from one numpy ``Generator`` (sampling) and torch's global
RNG (fine-search draws), both saved per epoch; ``resume=True`` restores the last checkpoint and
continues with the next epoch, giving the same losses as an uninterrupted run with the same seed
(same device and thread count).

The config (YAML or a preset of ``configs/training``) has the sections of :data:`DEFAULTS`;
``model`` is checked by :func:`vpr.learning.hybrid.models.resolve_model_conf`; ``objective: pose`` selects the
relative-pose variant (:mod:`vpr.learning.hybrid.pose_training`), which is validated on what it is
trained for instead: MinWarping's pose errors on ``validation.positions`` fixed pairs of the validation
split (``val_pose_error_deg``, the mean of the median rotation and bearing errors, with
``val_rotation_error_deg`` and ``val_bearing_error_deg``; the baseline is MinWarping with edge
filtering on the same pairs), and early stopping keeps the epoch with the *smallest* pose error.
``training.init: RUN_OR_CHECKPOINT`` starts the CNN from another hybrid training's CNN
(:func:`init_cnn`), e.g. a pose training from a triplet-trained preprocessing, or a full-resolution
run from a half-resolution one.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch

from vpr.learning import runs
from vpr.learning.fit import fit
from vpr.learning.hybrid.models import HybridModel, resolve_model_conf
from vpr.learning.images import SplitImages
from vpr.learning.triplets import TripletSampler, batch_distances, triplet_loss
from vpr.learning.validation import (
    baseline_method,
    baseline_pr_auc,
    draw_validation,
    feature_distances,
    pr_auc_of,
)

__all__ = [
    "DEFAULTS", "resolve_config", "train_hybrid", "TripletObjective", "load_hybrid", "init_cnn",
    "recalibration_images", "recalibrate_checkpoint",
]

DEFAULTS: dict[str, Any] = {
    "kind": "hybrid",
    "name": "hybrid",
    "description": "",
    "objective": "triplet",  # "triplet" (VPR) or "pose" (relative-pose variant)
    "format": "auto",
    "model": {},  # vpr.learning.hybrid.models.MODEL_DEFAULTS
    "loss": {"margin": 0.2},
    "sampling": {"triplets": 4, "negatives": 2, "negative_min_spacings": 1.5, "tilted_positives": False},
    "pose": {"pairs": 8, "max_node_distance": 3.0, "temperature": 2.0, "min_bearing_distance": 0.05,
             "tilted_pairs": False},
    "training": {"epochs": 30, "batches": 200, "lr": 1e-3, "seed": 0, "threads": 2, "patience": None,
                 "bn_recalibration": 0, "init": None},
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
    runs.check_patience(t["patience"])
    n = t["bn_recalibration"]
    if not isinstance(n, int) or isinstance(n, bool) or n < 0:
        raise ValueError(
            f"training config training.bn_recalibration: expected a number of training images >= 0 "
            f"(0 = off), got {n!r}"
        )
    if t["init"] is not None and not isinstance(t["init"], str):
        raise ValueError(
            f"training config training.init: expected null or the path of a hybrid run folder or "
            f"checkpoint (.pt), got {t['init']!r}"
        )
    return cfg


def init_cnn(model: HybridModel, source: str | Path) -> Path:
    """Start ``model``'s CNN from the CNN of another hybrid training (``training.init``).

    ``source`` is a run folder (its kept checkpoint: ``best.pt`` where there is one, else
    ``last.pt``) or a ``.pt`` file. Only the CNN's weights and batch-norm statistics are copied, so
    the source may differ in objective (a triplet-trained CNN fine-tuned for pose), holistic method,
    search grid or ``downsample`` (the CNN is fully convolutional); its ``cnn_preset``, ``cnn`` and
    input channels must match.

    Returns:
        the checkpoint file read.

    Raises:
        FileNotFoundError, ValueError: no checkpoint there, not a hybrid one, or another CNN.
    """
    path = runs.kept_checkpoint(source)
    ckpt = runs.read_checkpoint(path, "hybrid")
    theirs = resolve_model_conf(ckpt["config"]["model"])
    ours = model.conf
    diff = [k for k in ("cnn_preset", "cnn") if theirs[k] != ours[k]]
    if diff:
        raise ValueError(
            f"training.init {str(path)!r}: its CNN differs from this config's at "
            f"{', '.join(f'model.{k} ({theirs[k]!r} there, {ours[k]!r} here)' for k in diff)}"
        )
    state = {k[len("cnn."):]: v for k, v in ckpt["model"].items() if k.startswith("cnn.")}
    _load_weights(model.cnn, state, f"training.init {str(path)!r}")
    return path


def recalibration_images(images: SplitImages, n: int, seed: int) -> np.ndarray:
    """int64 ``[min(n, len(images))]``: the training images whose batch-norm statistics every
    checkpoint stores (``training.bn_recalibration``; drawn once without replacement from a generator
    of its own, seeded by ``seed``, so the triplet sampling's generator is untouched)."""
    rng = np.random.default_rng([int(seed), 0x626E])
    return rng.choice(len(images), size=min(int(n), len(images)), replace=False).astype(np.int64)


def recalibrate_checkpoint(
    path: str | Path, dataset: str | Path, out: str | Path, images: int = 64, device: str = "cpu"
) -> Path:
    """Write a copy of a hybrid checkpoint whose batch-norm statistics are recomputed over
    ``images`` training images of ``dataset`` (what ``training.bn_recalibration: images`` stores
    after that epoch: training-mode outputs, hence the weights and losses, do not depend on the
    running statistics). The copy's config records ``training.bn_recalibration``.

    Args:
        path: run folder (its kept checkpoint) or ``.pt`` file; out: the new ``.pt`` file.

    Raises:
        ValueError: ``images`` < 1, or the checkpoint is not a hybrid one.
    """
    if images < 1:
        raise ValueError(f"recalibrate_checkpoint: images must be >= 1, got {images}")
    from vpr.learning.images import load_split

    src = runs.kept_checkpoint(path)
    ckpt = runs.read_checkpoint(src, "hybrid")
    model = load_hybrid(src, device)
    train = load_split(dataset, "training")
    idx = recalibration_images(train, images, int(ckpt["config"]["training"]["seed"]))
    model.recalibrate_batch_norm(train.images(idx))
    ckpt["model"] = {k: v.cpu() for k, v in model.state_dict().items()}
    training = {**ckpt["config"]["training"], "bn_recalibration": images}
    ckpt["config"] = {**ckpt["config"], "training": training}
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    runs.atomic_save(ckpt, Path(out))
    return Path(out)


class TripletObjective:
    """Paper 000's triplet objective: ``sample(rng)`` a :class:`Batch`, ``loss(model, batch)``."""

    def __init__(self, cfg: Mapping[str, Any], images: SplitImages, device: torch.device) -> None:
        s = cfg["sampling"]
        self.sampler = TripletSampler(images, s["triplets"], s["negatives"], s["negative_min_spacings"],
                                      s["tilted_positives"])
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
    """A trained :class:`HybridModel` from a run folder (its ``best.pt`` where early stopping kept
    one, else ``last.pt``) or checkpoint (eval mode).

    Raises:
        ValueError: the checkpoint is not a hybrid one, or its weights do not fit its config.
    """
    ckpt = runs.read_checkpoint(runs.kept_checkpoint(path), "hybrid")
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


class _PrAucValidation:
    """Validation of the triplet objective: PR AUC of the reranked draw (:mod:`vpr.learning.validation`),
    the larger the better; the baseline is the method with edge filtering on the same draw."""

    key, mode, label = "val_pr_auc", "max", "val PR AUC"

    def __init__(self, cfg: Mapping[str, Any], val: SplitImages) -> None:
        v = cfg["validation"]
        self.cfg, self.val = cfg, val
        retrieval = _retrieval_fn(v["retrieval"], val)
        self.draw = draw_validation(val, v["positions"], v["top_k"], v["seed"], retrieval)
        self.positions = int(self.draw.query.size)

    def baseline(self) -> float:
        return baseline_pr_auc(self.val, self.draw, self.cfg["model"]["method"])

    def figures(self, model: HybridModel) -> dict[str, float]:
        idx = self.draw.images()
        feats = model.feature_images(self.val.images(idx))
        dist = feature_distances(model.native_method(), dict(zip(idx.tolist(), feats, strict=True)))
        return {"val_pr_auc": pr_auc_of(self.draw, dist)}


class _PoseErrorValidation:
    """Validation of the pose objective (:class:`vpr.learning.hybrid.pose_training.PoseValidation`):
    the mean of the median rotation and bearing errors in degrees, the smaller the better; the
    baseline is MinWarping with edge filtering on the same pairs."""

    key, mode, label = "val_pose_error_deg", "min", "val pose error (deg)"

    def __init__(self, cfg: Mapping[str, Any], val: SplitImages) -> None:
        from vpr.learning.hybrid.pose_training import PoseValidation

        self.val, self.pairs = val, PoseValidation(cfg, val)
        self.positions = int(self.pairs.batch.snapshot.size)

    def baseline(self) -> float:
        idx = self.pairs.image_indices()
        raw = dict(zip(idx.tolist(), self.val.raw(idx), strict=True))
        return self.pairs.errors(baseline_method("minwarping", self.val.table.fmt.name), raw)["pose"]

    def figures(self, model: HybridModel) -> dict[str, float]:
        idx = self.pairs.image_indices()
        feats = model.feature_images(self.val.images(idx))
        e = self.pairs.errors(model.native_method(), dict(zip(idx.tolist(), feats, strict=True)))
        return {"val_pose_error_deg": e["pose"], "val_rotation_error_deg": e["rotation"],
                "val_bearing_error_deg": e["bearing"]}  # fmt: skip


class _HybridTask:
    """The hybrid specifics of :func:`vpr.learning.fit.fit`: objective, validation, baseline."""

    kind, rate_key, loss_format = "hybrid", "items_per_s", ".4f"

    def __init__(
        self, cfg: Mapping[str, Any], train: SplitImages, val: SplitImages, dev: torch.device
    ) -> None:
        self.cfg, self.train, self.val, self.dev = cfg, train, val, dev
        self.objective = _objective(cfg, train, dev)
        self.items_per_batch = self.objective.items_per_batch
        pose = cfg["objective"] == "pose"
        self.validation = (_PoseErrorValidation if pose else _PrAucValidation)(cfg, val)
        v = self.validation
        # early stopping needs the best epoch: keep it (best.pt) only then, as before otherwise
        self.best_key = v.key if cfg["training"]["patience"] is not None else None
        self.best_mode = v.mode
        self.curve_keys = ("train_loss", v.key, "items_per_s")
        self.model = HybridModel(cfg["model"], train.table.fmt).to(dev)
        self.restored = False  # prepare() starts the CNN from training.init only in a fresh run
        self.optimizer = torch.optim.Adam(self.model.parameters(), lr=float(cfg["training"]["lr"]))
        self.baseline: float | None = None
        t_cfg = cfg["training"]
        self.recal = recalibration_images(train, t_cfg["bn_recalibration"], t_cfg["seed"])

    def restore(self, ckpt: Mapping[str, Any], where: Path) -> None:
        cfg = self.cfg
        if ckpt["config"]["model"] != cfg["model"] or ckpt["config"]["objective"] != cfg["objective"]:
            raise ValueError(
                f"{where}: the checkpoint is of a different model (its model config "
                f"{ckpt['config']['model']}, objective {ckpt['config']['objective']!r}); "
                f"this config has {cfg['model']}, objective {cfg['objective']!r}"
            )
        history = ckpt.get("metrics") or []
        if history and self.validation.key not in history[-1]:
            raise ValueError(
                f"{where}: the run's metrics have no {self.validation.key!r} column (a pose run written "
                "before the pose objective was validated on pose errors); start a new run"
            )
        _load_weights(self.model, ckpt["model"], str(where / "last.pt"))
        self.restored = True
        self.baseline = ckpt.get("baseline")
        # runs written before training.bn_recalibration existed had it off: resume them as such
        training = ckpt["config"].get("training")
        if isinstance(training, dict):
            training.setdefault("bn_recalibration", 0)
            training.setdefault("init", None)
        # pose runs written before pose.tilted_pairs existed drew tilted images too: resume them as
        # such; a triplet run never reads the pose section, so it resumes under today's default
        pose = ckpt["config"].get("pose")
        if isinstance(pose, dict):
            pose.setdefault("tilted_pairs", ckpt["config"].get("objective") == "pose")

    def prepare(self) -> None:
        if self.cfg["training"]["init"] is not None and not self.restored:
            init_cnn(self.model, self.cfg["training"]["init"])
        if self.baseline is None and self.cfg["validation"]["baseline"]:
            self.baseline = self.validation.baseline()
        # Load the training images once, so the timing measures training and not PNG decoding.
        self.train.images(np.arange(len(self.train)))

    def batch_loss(self, rng: np.random.Generator) -> tuple[torch.Tensor, dict[str, Any]]:
        return self.objective.loss(self.model, self.objective.sample(rng)), {}

    def validate(self) -> dict[str, float]:
        if self.recal.size:  # the checkpoint written after this stores these statistics too
            self.model.recalibrate_batch_norm(self.train.images(self.recal))
        base = math.nan if self.baseline is None else self.baseline
        return {**self.validation.figures(self.model), f"baseline_{self.validation.key}": base}

    def checkpoint_entries(self) -> dict[str, Any]:
        f = self.train.table.fmt
        fmt = {"name": f.name, "width": f.width, "channels": f.channels, "elevations": f.elevations.tolist()}
        return {"format": fmt, "model": self.model.state_dict(), "baseline": self.baseline}

    def epoch_message(self, row: Mapping[str, Any]) -> str:
        base = self.baseline if self.baseline is not None else float("nan")
        v = self.validation
        return (
            f"epoch {row['epoch']}: loss {row['train_loss']:.4f}, {v.label} {row[v.key]:.3f} "
            f"(baseline {base:.3f})"
        )

    def summary(self, history: list[dict[str, Any]], out: Path) -> dict[str, Any]:
        cfg, last, key = self.cfg, (history[-1] if history else {}), self.validation.key
        return {
            "name": cfg["name"], "objective": cfg["objective"], "method": cfg["model"]["method"],
            key: last.get(key), f"baseline_{key}": self.baseline,
            "triplets_per_s": float(np.mean([h["items_per_s"] for h in history])) if history else None,
            "epochs": len(history), "device": str(self.dev), "threads": cfg["training"]["threads"],
            "run_dir": str(out), "validation_positions": self.validation.positions,
            **self._best(history),
        }  # fmt: skip

    def _best(self, history: list[dict[str, Any]]) -> dict[str, Any]:
        """``best_epoch`` / ``best_<validation key>`` (the kept ``best.pt``) with early stopping."""
        if self.best_key is None or not history:
            return {}
        from vpr.learning.fit import epochs_since_best

        i = len(history) - 1 - epochs_since_best(history, self.best_key, self.best_mode)
        return {
            "best_epoch": int(history[i]["epoch"]), f"best_{self.best_key}": float(history[i][self.best_key]),
            "stopped_early": len(history) < int(self.cfg["training"]["epochs"]),
        }  # fmt: skip


def train_hybrid(
    config: Mapping[str, Any], dataset: str | Path, out: str | Path, device: str = "cpu",
    resume: bool = False, progress: bool = True,
) -> dict[str, Any]:  # fmt: skip
    """Train (or resume) a hybrid model with :func:`vpr.learning.fit.fit`; returns the summary
    (also ``out/summary.json``).

    Raises:
        ValueError: bad config, device, dataset content (e.g. no illumination variants), an existing
            run without ``resume``, or a checkpoint of another model.
    """
    cfg = resolve_config(config)
    return fit(_HybridTask, cfg, dataset, out, device=device, resume=resume, progress=progress)
