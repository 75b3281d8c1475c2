"""The one training loop of every trainer: epochs of batches, checkpoints, exact resume, curves.

:func:`fit` runs a training whose specifics a :class:`FitTask` supplies (its model, optimiser, the
loss of one batch, the validation after an epoch, the extra checkpoint entries and the summary):

1. :func:`vpr.learning.runs.start_run` (refuse to overwrite a run unless resuming, threads, seeds),
   then the dataset's ``training`` and ``validation`` splits and ``build(cfg, train, val, device)``;
2. with ``resume`` and a ``last.pt`` in ``out``: restore the task (:meth:`FitTask.restore`), the
   optimiser, the RNG states, the metrics and the per-batch losses, and go on with the next epoch;
3. write ``config.yaml``, :meth:`FitTask.prepare`, then per epoch: ``training.batches`` optimiser
   steps on :meth:`FitTask.batch_loss` under a progress bar, :meth:`FitTask.validate`, and the
   checkpoint ``checkpoints/epoch_NNN.pt``, ``best.pt`` (when the task names a ``best_key`` and the
   epoch improved it), ``last.pt``, ``metrics.csv``, ``losses.csv`` and ``curves.png``
   (layout: :mod:`vpr.learning.runs`);
   early stopping: with ``training.patience`` set and a ``best_key``, the training ends before an
   epoch once the best epoch is ``patience`` epochs back (``best.pt`` holds it; a resumed run
   that had stopped trains nothing more);
4. :meth:`FitTask.summary` -> ``summary.json`` (and the return value).

Exact resume: everything random comes from the numpy ``Generator`` that drives the task's
sampling and torch's global RNG, both saved in every checkpoint; a resumed run gives the same
losses as an uninterrupted one with the same seed (same device and thread count).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import torch
import yaml

from vpr.data.config import as_plain
from vpr.learning import runs
from vpr.learning.images import SplitImages, load_split

__all__ = ["FitTask", "fit", "epoch_batches", "optimizer_step", "epochs_since_best"]


class FitTask(Protocol):
    """What a trainer supplies to :func:`fit`.

    Attributes:
        kind: checkpoint kind (``"hybrid"``, ``"retrieval"``; :func:`vpr.learning.runs.read_checkpoint`).
        model: the trained module (``train()`` is called at the start of every epoch).
        optimizer: steps on :meth:`batch_loss`; its state is in every checkpoint.
        items_per_batch: items (triplets, images, pairs) per batch, for the rate column.
        rate_key: name of the rate column of ``metrics.csv`` (items per second of training).
        curve_keys: columns of ``metrics.csv`` drawn in ``curves.png``.
        best_key: a column of :meth:`validate` whose best epoch is kept as ``best.pt``, or None.
        best_mode: ``"max"`` (the largest ``best_key`` is best, e.g. a PR AUC or recall) or ``"min"``
            (the smallest, e.g. a pose error).
        loss_format: format spec of the loss in the progress bar (e.g. ``".4f"``).
    """

    kind: str
    model: torch.nn.Module
    optimizer: torch.optim.Optimizer
    items_per_batch: int
    rate_key: str
    curve_keys: tuple[str, ...]
    best_key: str | None
    best_mode: str
    loss_format: str

    def restore(self, ckpt: Mapping[str, Any], where: Path) -> None:
        """Check that ``ckpt`` (of the run in ``where``) fits this task and load its weights and
        task entries (``ValueError`` if it is of another model)."""

    def prepare(self) -> None:
        """Work done once before the first epoch of this process (after a resume)."""

    def batch_loss(self, rng: np.random.Generator) -> tuple[torch.Tensor, dict[str, Any]]:
        """Sample one batch with ``rng``; its scalar loss and extra columns of its ``losses.csv`` row."""

    def validate(self) -> dict[str, float]:
        """Validation figures after an epoch (columns of ``metrics.csv``, after ``train_loss``)."""

    def checkpoint_entries(self) -> dict[str, Any]:
        """Task entries of a checkpoint (``model`` state_dict and whatever :meth:`restore` reads)."""

    def epoch_message(self, row: Mapping[str, Any]) -> str:
        """The line printed after an epoch (with progress) from its ``metrics.csv`` row."""

    def summary(self, history: list[dict[str, Any]], out: Path) -> dict[str, Any]:
        """The final figures (``summary.json``) from the metrics of every epoch."""


def epoch_batches(epoch: int, training: Mapping[str, Any], progress: bool) -> Any:
    """Progress bar over the batch indices of one epoch (tqdm; silent when ``progress`` is false)."""
    from tqdm import tqdm

    return tqdm(
        range(training["batches"]),
        desc=f"epoch {epoch}/{training['epochs']}",
        disable=not progress,
        leave=False,
    )


def optimizer_step(opt: torch.optim.Optimizer, loss: torch.Tensor) -> float:
    """One optimisation step on ``loss``; returns the loss as a float."""
    opt.zero_grad(set_to_none=True)
    loss.backward()
    opt.step()
    return float(loss.detach())


def epochs_since_best(history: list[Mapping[str, Any]], key: str, mode: str = "max") -> int:
    """Epochs after the best one (the first epoch with the largest ``key``, or the smallest with
    ``mode="min"``; NaN never counts as best; 0 when the last is best).

    Args:
        history: ``metrics.csv`` rows in epoch order (each with ``key``).
    """
    if mode not in ("max", "min"):
        raise ValueError(f"epochs_since_best: mode must be 'max' or 'min', got {mode!r}")
    if not history:
        return 0
    values = np.array([float(h[key]) for h in history]) * (1.0 if mode == "max" else -1.0)
    values = np.where(np.isnan(values), -np.inf, values)
    return len(history) - 1 - int(np.argmax(values))


BuildTask = Callable[[Mapping[str, Any], SplitImages, SplitImages, torch.device], FitTask]


def fit(
    build: BuildTask, cfg: Mapping[str, Any], dataset: str | Path, out: str | Path, *, device: str = "cpu",
    resume: bool = False, progress: bool = True,
) -> dict[str, Any]:  # fmt: skip
    """Train (or resume) the task that ``build`` makes; returns its summary (also ``summary.json``).

    Args:
        build: ``build(cfg, train, val, device)`` -> the :class:`FitTask` (creates the model; called
            after torch is seeded).
        cfg: the resolved training config (sections ``name``, ``format`` and ``training`` with
            ``epochs``, ``batches``, ``seed`` and ``threads`` are read here).
        dataset: dataset folder.
        out: run folder.
        device: ``"cpu"`` or ``"cuda[:N]"``.
        resume: continue the run in ``out`` from its ``last.pt`` (a run there without it raises).
        progress: progress bars and one line per epoch on stdout.

    Raises:
        ValueError: bad device, dataset content, an existing run without ``resume``, or a
            checkpoint of another model.
    """
    from vpr.evaluation.data import open_images

    dev = runs.check_device(device)
    out, t_cfg = Path(out), cfg["training"]
    rng = runs.start_run(out, resume, t_cfg)
    table = open_images(dataset, cfg["format"])
    task = build(cfg, load_split(table, "training"), load_split(table, "validation"), dev)
    history: list[dict[str, Any]] = []
    losses: list[dict[str, Any]] = []
    sign = 1.0 if task.best_mode == "max" else -1.0  # compare sign * value: larger is better
    start, best = 1, -sign * math.inf
    if resume and (out / "last.pt").exists():
        ckpt = runs.read_checkpoint(out, task.kind)
        task.restore(ckpt, out)  # a different model raises here
        changed = runs.config_changes(as_plain(ckpt.get("config", {})), as_plain(dict(cfg)))
        if changed:
            raise ValueError(f"--resume: the config differs from that of the run in {out} at "
                             f"{', '.join(changed)}; resume with the same config (only "
                             "training.epochs may change) or choose another --out")
        task.optimizer.load_state_dict(ckpt["optimizer"])
        runs.set_rng_state(rng, ckpt["rng"])
        history, losses = ckpt["metrics"], ckpt["losses"]
        best, start = float(ckpt.get("best", best)), int(ckpt["epoch"]) + 1
    out.mkdir(parents=True, exist_ok=True)
    runs.atomic_write_bytes(out / "config.yaml", yaml.safe_dump(dict(cfg), sort_keys=False).encode("utf-8"))
    task.prepare()
    patience = t_cfg.get("patience")
    for epoch in range(start, t_cfg["epochs"] + 1):
        if patience is not None and task.best_key is not None and history \
                and epochs_since_best(history, task.best_key, task.best_mode) >= patience:
            if progress:
                from tqdm import tqdm

                best_epoch = len(history) - epochs_since_best(history, task.best_key, task.best_mode)
                tqdm.write(f"early stop before epoch {epoch}: {task.best_key} has not improved for "
                           f"{patience} epochs (best: epoch {best_epoch})")
            break
        row = _epoch(task, epoch, t_cfg, rng, losses, progress)
        history.append(row)
        ckpt = {"kind": task.kind, "epoch": epoch, "config": cfg, **task.checkpoint_entries()}
        ckpt.update(optimizer=task.optimizer.state_dict(), rng=runs.rng_state(rng))
        ckpt.update(metrics=history, losses=losses)
        improved = False
        if task.best_key is not None:
            improved = sign * row[task.best_key] > sign * best
            best = ckpt["best"] = row[task.best_key] if improved else best
        _write_epoch(out, epoch, ckpt, improved, history, losses, task.curve_keys, cfg["name"])
        if progress:
            from tqdm import tqdm

            tqdm.write(task.epoch_message(row))
    summary = task.summary(history, out)
    runs.summary_json(out / "summary.json", summary)
    return summary


def _epoch(
    task: FitTask, epoch: int, t_cfg: Mapping[str, Any], rng: np.random.Generator,
    losses: list[dict[str, Any]], progress: bool,
) -> dict[str, Any]:  # fmt: skip
    """Train one epoch (appending its per-batch rows to ``losses``) and validate; its metrics row."""
    task.model.train()
    t0, ep_losses = time.perf_counter(), []
    bar = epoch_batches(epoch, t_cfg, progress)
    for b in bar:
        loss, extra = task.batch_loss(rng)
        ep_losses.append(optimizer_step(task.optimizer, loss))
        losses.append({"epoch": epoch, "batch": b, **extra, "loss": ep_losses[-1]})
        bar.set_postfix(loss=format(ep_losses[-1], task.loss_format))
    seconds = time.perf_counter() - t0
    return {
        "epoch": epoch, "train_loss": float(np.mean(ep_losses)), **task.validate(),
        task.rate_key: task.items_per_batch * t_cfg["batches"] / seconds, "train_seconds": seconds,
    }  # fmt: skip


def _write_epoch(
    out: Path, epoch: int, ckpt: Mapping[str, Any], improved: bool, history: list[dict[str, Any]],
    losses: list[dict[str, Any]], curve_keys: Iterable[str], title: str,
) -> None:  # fmt: skip
    """The files of one epoch, each atomically; ``last.pt`` after the epoch's own checkpoint."""
    runs.atomic_save(ckpt, out / "checkpoints" / f"epoch_{epoch:03d}.pt")
    if improved:
        runs.atomic_save(ckpt, out / "best.pt")
    runs.atomic_save(ckpt, out / "last.pt")
    runs.write_csv(out / "metrics.csv", history)
    runs.write_csv(out / "losses.csv", losses)
    runs.plot_curves(out / "curves.png", history, list(curve_keys), title)
