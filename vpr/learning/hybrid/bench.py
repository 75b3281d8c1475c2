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
``triplets_per_s`` (medians over the timed batches, after one warm-up batch).

Every figure is also given as a ratio to an in-run reference (the machines are shared and noisy):
:func:`reference_conv_s`, the forward + backward of one hidden layer of the paper CNN (40 -> 40
filters, kernel 7 x 5) on a fixed 384 x 64 input, timed on the same threads before and after each
preset (the mean is used). ``*_refs`` = seconds / reference seconds, ``triplets_per_ref`` = triplets per
reference time. The CNN's arithmetic is counted too (``cnn_gflop``: forward + backward of the
batch's distinct images, 3 x the forward multiply-adds x 2), with the rate it reached and the rate
of the reference, whose ratio says how far the CNN is from the speed of a plain large convolution;
``cnn_bound_triplets_per_s`` is the throughput if the CNN ran at the reference's rate and nothing
else took time (what the arithmetic allows at that rate). Figures depend on the machine and its
load; tests never assert on them.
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
from vpr.learning.hybrid.models import HybridModel, resolve_model_conf
from vpr.learning.hybrid.train import resolve_config
from vpr.learning.runs import load_config
from vpr.learning.triplets import Batch, batch_distances, triplet_loss

__all__ = ["PRESETS", "PHASES", "bench_training", "run_benchmark", "format_report", "reference_conv_s",
           "conv_gflop"]

PRESETS = ("hybrid-mw", "hybrid-vc")  # the paper presets
PHASES = ("sample_s", "cnn_forward_s", "distance_forward_s", "distance_backward_s", "cnn_backward_s",
          "optimizer_s")  # fmt: skip


#: the in-run reference: one hidden layer of the paper CNN on one pano384-sized input ``[1 x 40 x 64 x
#: 384]`` (large enough that two threads on a loaded machine see the load as the CNN's layers do; a
#: quarter of that size ran up to 9x slower on 2 threads than on one)
REFERENCE_SHAPE = (1, 40, 64, 384)
REFERENCE_KERNEL = (7, 5)


def conv_gflop(net: torch.nn.Module, height: int, width: int, images: int = 1) -> float:
    """Forward + backward GFLOP of every ``nn.Conv2d`` in ``net`` on ``images`` inputs of ``height x
    width`` whose outputs keep that size (stride 1, same-size padding, as the hybrid CNN's):
    3 x the forward's 2 x multiply-adds (backward = input gradient + weight gradient)."""
    flop = 0.0
    for m in net.modules():
        if isinstance(m, torch.nn.Conv2d):
            kh, kw = m.kernel_size
            flop += 2.0 * height * width * m.in_channels * m.out_channels * kh * kw / m.groups
    return 3.0 * flop * images / 1e9


def reference_conv_s(threads: int, repeat: int = 3, seed: int = 0) -> float:
    """Wall-clock seconds of the in-run reference on ``threads`` torch threads: forward + backward
    (input and weight gradients) of a 40 -> 40 convolution, kernel 7 x 5, same-size padding, on a
    seeded channels-last input :data:`REFERENCE_SHAPE` (the fastest of ``repeat`` calls after one
    warm-up; the caller's thread setting is restored)."""
    if threads < 1 or repeat < 1:
        raise ValueError(f"threads and repeat must be >= 1, got {threads} and {repeat}")
    old = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        gen = torch.Generator().manual_seed(seed)
        c = REFERENCE_SHAPE[1]
        kh, kw = REFERENCE_KERNEL
        conv = torch.nn.Conv2d(c, c, REFERENCE_KERNEL, padding=(kh // 2, kw // 2))
        with torch.no_grad():
            conv.weight.copy_(torch.rand(conv.weight.shape, generator=gen) - 0.5)
        conv = conv.to(memory_format=torch.channels_last)
        x = torch.rand(REFERENCE_SHAPE, generator=gen).contiguous(memory_format=torch.channels_last)
        x.requires_grad_(True)
        best = np.inf
        for i in range(repeat + 1):
            t0 = time.perf_counter()
            conv(x).sum().backward()
            if i:
                best = min(best, time.perf_counter() - t0)
            conv.zero_grad(set_to_none=True)
            x.grad = None
        return float(best)
    finally:
        torch.set_num_threads(old)


def _reference_gflop() -> float:
    """Forward + backward GFLOP of :func:`reference_conv_s`'s workload."""
    c = REFERENCE_SHAPE[1]
    conv = torch.nn.Conv2d(c, c, REFERENCE_KERNEL)
    return conv_gflop(conv, REFERENCE_SHAPE[2], REFERENCE_SHAPE[3], REFERENCE_SHAPE[0])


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
    pool: int = 24, cnn_precision: str | None = None,
) -> dict[str, Any]:  # fmt: skip
    """Time ``batches`` training steps (after one warm-up step) of ``preset`` on the CPU.

    Args:
        preset: a hybrid training preset or YAML path (``objective: triplet``).
        fmt: image format of the synthetic pool (the paper presets train on ``pano384``).
        batches: timed batches (medians are reported).
        threads: torch threads (default: the preset's ``training.threads``).
        seed: seed of the pool, the model and the triplet draws.
        pool: synthetic images to draw triplets from.
        cnn_precision: ``model.cnn_precision`` to time instead of the preset's (``"float32"`` or
            ``"bfloat16"``; :data:`vpr.learning.hybrid.models.CNN_PRECISIONS`).

    Returns:
        ``preset``, ``format``, ``cnn_precision``, ``threads``, ``triplets`` per batch, ``batch_s``,
        ``triplets_per_s``,
        the seconds of every phase of :data:`PHASES`, and against the in-run reference
        (:func:`reference_conv_s`, module docstring): ``reference_s``, ``batch_refs`` and
        ``<phase>_refs``, ``triplets_per_ref``, ``cnn_gflop``, ``cnn_gflop_per_s``,
        ``reference_gflop_per_s``, ``cnn_vs_reference_rate``, ``cnn_bound_triplets_per_s``.
    """
    cfg = resolve_config(load_config(preset, "hybrid"))
    if cnn_precision is not None:
        cfg["model"] = resolve_model_conf({**cfg["model"], "cnn_precision": cnn_precision})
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
        ref_before = reference_conv_s(n_threads, seed=seed)
        torch.manual_seed(seed)
        images = _pool(fmt, pool, seed)
        model = HybridModel(cfg["model"], get_format(fmt)).train()
        down = int(model.conf["downsample"])  # the CNN sees the average-pooled images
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
                    "cnn_gflop": conv_gflop(model.cnn, imgs.shape[2] // down, imgs.shape[3] // down,
                                            len(uniq)),
                })  # fmt: skip
            marks.pop("grad_at_features", None)
        ref = 0.5 * (ref_before + reference_conv_s(n_threads, seed=seed))
    finally:
        torch.set_num_threads(old_threads)
    med = {key: float(np.median([r[key] for r in rows])) for key in rows[0]}
    m = int(s["triplets"])
    out = {"preset": preset, "format": fmt, "cnn_precision": cfg["model"]["cnn_precision"],
           "threads": n_threads, "triplets": m, "batches": batches,
           **med, "triplets_per_s": m / med["batch_s"], "reference_s": ref}  # fmt: skip
    for key in (*PHASES, "batch_s"):
        out[key[:-2] + "_refs"] = med[key] / ref
    out["triplets_per_ref"] = m * ref / med["batch_s"]
    cnn_s = med["cnn_forward_s"] + med["cnn_backward_s"]
    out["cnn_gflop_per_s"] = med["cnn_gflop"] / cnn_s if cnn_s > 0 else float("inf")
    out["reference_gflop_per_s"] = _reference_gflop() / ref
    out["cnn_vs_reference_rate"] = out["cnn_gflop_per_s"] / out["reference_gflop_per_s"]
    out["cnn_bound_triplets_per_s"] = m * out["reference_gflop_per_s"] / med["cnn_gflop"]
    return out


def run_benchmark(
    presets: Sequence[str] = PRESETS, fmt: str = "pano384", batches: int = 3, threads: int | None = None,
    seed: int = 0, progress: bool = True, cnn_precision: str | None = None,
) -> dict[str, Any]:  # fmt: skip
    """:func:`bench_training` for every preset; ``{"presets": [figures, ...]}``."""
    out = []
    for name in presets:
        if progress:
            print(f"bench hybrid: {name} ({batches} batches + 1 warm-up) ...", file=sys.stderr, flush=True)
        out.append(bench_training(name, fmt, batches, threads, seed, cnn_precision=cnn_precision))
    return {"presets": out}


def format_report(fig: dict[str, Any]) -> str:
    """Human-readable table of :func:`run_benchmark`'s figures: each time in seconds and, in
    brackets, in reference times (``x ref``)."""
    head = (f"{'preset':<16}{'triplets/s':>11}{'per ref':>9}{'s/batch':>16}"
            + "".join(f"{p[:-2]:>22}" for p in PHASES))  # fmt: skip
    lines = ["hybrid training on the CPU (synthetic images in memory; seconds per batch by phase, "
             "[x ref] = in reference times)", head]  # fmt: skip

    def cell(r: dict[str, Any], key: str, width: int) -> str:
        return f"{r[key]:.3f} [{r[key[:-2] + '_refs']:.1f}]".rjust(width)

    for r in fig["presets"]:
        lines.append(f"{r['preset']:<16}{r['triplets_per_s']:>11.3f}{r['triplets_per_ref']:>9.4f}"
                     + cell(r, "batch_s", 16) + "".join(cell(r, p, 22) for p in PHASES))  # fmt: skip
    for r in fig["presets"]:
        lines.append(f"{r['preset']}: reference {r['reference_s'] * 1e3:.1f} ms "
                     f"({r['reference_gflop_per_s']:.1f} GFLOP/s); CNN {r['cnn_gflop']:.0f} GFLOP per batch "
                     f"at {r['cnn_gflop_per_s']:.1f} GFLOP/s = {r['cnn_vs_reference_rate']:.2f}x the "
                     f"reference's rate; at the reference's rate with all else free: "
                     f"{r['cnn_bound_triplets_per_s']:.3f} triplets/s")  # fmt: skip
    r0 = fig["presets"][0] if fig["presets"] else None
    if r0:
        lines.append(f"format {r0['format']}, {r0['threads']} torch threads, {r0['triplets']} triplets per "
                     f"batch, medians of {r0['batches']} batches after one warm-up")  # fmt: skip
    return "\n".join(lines)
