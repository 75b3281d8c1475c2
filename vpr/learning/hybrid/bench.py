"""``panonav bench hybrid``: training throughput of hybrid presets on the CPU, and where it goes.

One training step of :mod:`vpr.learning.hybrid.train` is: distinct images of a batch of ``m``
triplets -> :meth:`HybridModel.features <vpr.learning.hybrid.models.HybridModel.features>` (the
CNN) -> :func:`vpr.learning.triplets.batch_distances` (the compass / MinWarping layer, with the
fine search) -> :func:`vpr.learning.triplets.triplet_loss` -> backward -> Adam step. This module
runs exactly those calls on a seeded pool of synthetic panoramas (landmark scenes of
:mod:`vpr.holistic.synthetic` in the preset's image format, no dataset needed; the images are in
memory, as training holds them after its first epoch) and times each phase per batch:

- ``cnn_forward_s``: the CNN on the batch's distinct images (forward hooks on the CNN);
- ``distance_forward_s``: the holistic layer (stack, search, fine search) and the loss;
- ``distance_backward_s`` / ``cnn_backward_s``: backward, split where the gradient reaches the
  CNN's output (a tensor hook);
- ``optimizer_s``: the Adam step; ``sample_s``: triplet sampling and image lookup.

``triplets_per_s`` = ``m`` / seconds per batch, the figure ``panonav train hybrid`` reports as
``triplets_per_s`` (medians over the timed batches, after one warm-up batch). Figures depend on the
machine and its load; tests never assert on them.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
import torch

from vpr.data.formats import get_format
from vpr.holistic.synthetic import random_scene, render
from vpr.learning.hybrid.models import HybridModel
from vpr.learning.hybrid.train import resolve_config
from vpr.learning.runs import load_config
from vpr.learning.triplets import Batch, batch_distances, triplet_loss

__all__ = ["PRESETS", "PHASES", "bench_training", "run_benchmark", "format_report"]

PRESETS = ("hybrid-mw", "hybrid-vc")  # the paper presets
PHASES = ("sample_s", "cnn_forward_s", "distance_forward_s", "distance_backward_s", "cnn_backward_s",
          "optimizer_s")  # fmt: skip


def _pool(fmt_name: str, n: int, seed: int) -> torch.Tensor:
    """``n`` seeded panoramas ``[n x c x h x w]`` in [0, 1]: a few landmark scenes, several poses each."""
    fmt = get_format(fmt_name)
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        if k % 4 == 0:
            scene = random_scene(seed=int(rng.integers(1 << 30)))
        x, y = rng.uniform(-0.4, 0.4, 2)
        img = render(scene, float(x), float(y), float(rng.uniform(-np.pi, np.pi)), fmt=fmt, supersample=1)
        out.append(torch.from_numpy(img.astype(np.float32) / 255.0).reshape(fmt.height, fmt.width, -1))
    return torch.stack(out).permute(0, 3, 1, 2).contiguous()


def _batch(rng: np.random.Generator, pool: int, m: int, n: int) -> Batch:
    """``m`` triplets of random pool images (positives and negatives distinct from their query)."""
    idx = np.stack([rng.choice(pool, size=2 + n, replace=False) for _ in range(m)])
    return Batch(idx[:, 0].astype(np.int64), idx[:, 1].astype(np.int64), idx[:, 2:].astype(np.int64))


def bench_training(
    preset: str, fmt: str = "pano384", batches: int = 3, threads: int | None = None, seed: int = 0,
    pool: int = 24,
) -> dict[str, Any]:  # fmt: skip
    """Time ``batches`` training steps (after one warm-up step) of ``preset`` on the CPU.

    Args:
        preset: a hybrid training preset or YAML path (``objective: triplet``).
        fmt: image format of the synthetic pool (the paper presets train on ``pano384``).
        batches: timed batches (medians are reported).
        threads: torch threads (default: the preset's ``training.threads``).
        seed: seed of the pool, the model and the triplet draws.
        pool: synthetic images to draw triplets from.

    Returns:
        ``preset``, ``format``, ``threads``, ``triplets`` per batch, ``batch_s``, ``triplets_per_s``
        and the seconds of every phase of :data:`PHASES`.
    """
    cfg = resolve_config(load_config(preset, "hybrid"))
    if cfg["objective"] != "triplet":
        raise ValueError(
            f"bench hybrid: preset {preset!r} has objective {cfg['objective']!r}, expected 'triplet'"
        )
    if batches < 1 or pool < 4:
        raise ValueError(f"batches must be >= 1 and pool >= 4, got {batches} and {pool}")
    s = cfg["sampling"]
    n_threads = int(threads or cfg["training"]["threads"])
    old_threads = torch.get_num_threads()
    torch.set_num_threads(n_threads)
    try:
        torch.manual_seed(seed)
        images = _pool(fmt, pool, seed)
        model = HybridModel(cfg["model"], get_format(fmt)).train()
        opt = torch.optim.Adam(model.parameters(), lr=float(cfg["training"]["lr"]))
        marks: dict[str, float] = {}

        def stamp(name: str) -> None:
            marks[name] = time.perf_counter()

        def on_features(_module, _inputs, out: torch.Tensor) -> None:
            stamp("cnn_done")
            if out.requires_grad:
                out.register_hook(lambda g: stamp("grad_at_features"))

        model.cnn.register_forward_pre_hook(lambda *_: stamp("cnn_start"))
        model.cnn.register_forward_hook(on_features)
        rng = np.random.default_rng(seed)
        rows = []
        for step in range(batches + 1):
            stamp("start")
            batch = _batch(rng, pool, int(s["triplets"]), int(s["negatives"]))
            uniq, q, p, n = batch.unique()
            imgs = images[torch.from_numpy(uniq)]
            d_pos, d_neg = batch_distances(model, imgs, batch, q, p, n)
            loss = triplet_loss(d_pos, d_neg, float(cfg["loss"]["margin"]))
            stamp("forward_done")
            opt.zero_grad(set_to_none=True)
            loss.backward()
            stamp("backward_done")
            opt.step()
            stamp("end")
            grad_at = marks.get("grad_at_features", marks["backward_done"])
            if step:  # the first batch warms up caches and allocations
                rows.append({
                    "sample_s": marks["cnn_start"] - marks["start"],
                    "cnn_forward_s": marks["cnn_done"] - marks["cnn_start"],
                    "distance_forward_s": marks["forward_done"] - marks["cnn_done"],
                    "distance_backward_s": grad_at - marks["forward_done"],
                    "cnn_backward_s": marks["backward_done"] - grad_at,
                    "optimizer_s": marks["end"] - marks["backward_done"],
                    "batch_s": marks["end"] - marks["start"],
                })  # fmt: skip
            marks.pop("grad_at_features", None)
    finally:
        torch.set_num_threads(old_threads)
    med = {key: float(np.median([r[key] for r in rows])) for key in rows[0]}
    m = int(s["triplets"])
    return {"preset": preset, "format": fmt, "threads": n_threads, "triplets": m, "batches": batches,
            **med, "triplets_per_s": m / med["batch_s"]}  # fmt: skip


def run_benchmark(
    presets: Sequence[str] = PRESETS, fmt: str = "pano384", batches: int = 3, threads: int | None = None,
    seed: int = 0, progress: bool = True,
) -> dict[str, Any]:  # fmt: skip
    """:func:`bench_training` for every preset; ``{"presets": [figures, ...]}``."""
    out = []
    for name in presets:
        if progress:
            print(f"bench hybrid: {name} ({batches} batches + 1 warm-up) ...", file=sys.stderr, flush=True)
        out.append(bench_training(name, fmt, batches, threads, seed))
    return {"presets": out}


def format_report(fig: dict[str, Any]) -> str:
    """Human-readable table of :func:`run_benchmark`'s figures."""
    head = f"{'preset':<16}{'triplets/s':>11}{'s/batch':>9}" + "".join(f"{p[:-2]:>18}" for p in PHASES)
    lines = ["hybrid training on the CPU (synthetic images in memory; seconds per batch by phase)", head]
    for r in fig["presets"]:
        lines.append(f"{r['preset']:<16}{r['triplets_per_s']:>11.3f}{r['batch_s']:>9.2f}"
                     + "".join(f"{r[p]:>18.3f}" for p in PHASES))  # fmt: skip
    r0 = fig["presets"][0] if fig["presets"] else None
    if r0:
        lines.append(f"format {r0['format']}, {r0['threads']} torch threads, {r0['triplets']} triplets per "
                     f"batch, medians of {r0['batches']} batches after one warm-up")  # fmt: skip
    return "\n".join(lines)
