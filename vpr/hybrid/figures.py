"""Figures of the trained models for the ``offermann-vpr`` report (paper 000 Fig. 13, 16, 18).

- :func:`preprocessing_figure` (Fig. 16 / 18): one grid node of a setting under several variants;
  rows = the raw panorama, the edge filter (scaled to [0, 1]) and the output of each hybrid model's
  CNN shown as RGB (its three channels as red, green, blue).
- :func:`retrieval_recall_figure` (Fig. 13): recall@K for K = 1..30 on the validation split
  (upright, 20 cm) of a trained retrieval run with and without circular padding (the same weights,
  padding switched), values at K = 10 in the legend.

Both return the figures' numbers as a dict and write a PNG (matplotlib, Agg backend).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from vpr.hybrid.runs import atomic_write_bytes
from vpr.hybrid.triplets import load_split

__all__ = ["preprocessing_figure", "retrieval_recall_figure"]


def _save(fig, path: Path) -> None:
    import io

    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    atomic_write_bytes(Path(path), buf.getvalue())


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def preprocessing_figure(
    dataset: str | Path,
    runs: Mapping[str, str | Path],
    out: str | Path,
    setting: str | None = None,
    variants: Sequence[str] | None = None,
    split: str = "test",
) -> dict[str, Any]:
    """Raw image, edge filter and CNN outputs (RGB) of one node under several upright variants.

    Args:
        dataset: dataset folder; runs: label -> hybrid run folder (or checkpoint).
        out: PNG path; setting: default the split's first setting; variants: default its upright ones.

    Returns:
        ``{"setting", "node", "variants", "rows"}``.
    """
    from vpr.hybrid.train import load_hybrid

    images = load_split(dataset, split)
    setting = setting or next(iter(images.spacing))
    sel = (images.setting == setting) & images.upright
    if not sel.any():
        raise ValueError(f"no upright images of setting {setting!r} in split {split!r}")
    names = list(dict.fromkeys(images.variant[sel])) if variants is None else list(variants)
    ix = int(np.median(images.ix[sel]))
    iy = int(np.median(images.iy[sel]))
    picks = []
    for v in names:
        hit = np.flatnonzero(sel & (images.variant == v) & (images.ix == ix) & (images.iy == iy))
        if hit.size:
            picks.append((v, int(hit[0])))
    raw = images.raw(np.array([i for _, i in picks]))
    rawf = raw.astype(np.float32) / (255.0 if raw.dtype == np.uint8 else 1.0)
    rows: list[tuple[str, np.ndarray]] = [("raw", rawf)]
    edge = np.abs(np.diff(rawf, axis=1))
    edge = edge.mean(-1) if edge.ndim == 4 else edge
    rows.append(("edge filter", edge / max(float(edge.max()), 1e-9)))
    for label, run in runs.items():
        rows.append((label, load_hybrid(run).feature_images(raw)))
    plt = _pyplot()
    fig, axes = plt.subplots(
        len(rows), len(picks), figsize=(3.2 * len(picks), 0.9 * len(rows) + 0.6), squeeze=False
    )
    for r, (label, imgs) in enumerate(rows):
        for c, img in enumerate(imgs):
            ax = axes[r][c]
            ax.imshow(
                np.clip(img, 0, 1),
                cmap="gray" if img.ndim == 2 else None,
                vmin=0,
                vmax=1,
                aspect="auto",
                interpolation="nearest",
            )
            ax.set_xticks([])
            ax.set_yticks([])
            if r == 0:
                ax.set_title(picks[c][0], fontsize=8)
            if c == 0:
                ax.set_ylabel(label, fontsize=8)
    fig.suptitle(f"{setting}, node ({ix}, {iy}): preprocessing (CNN outputs as RGB)", fontsize=9)
    fig.tight_layout()
    _save(fig, Path(out))
    return {
        "setting": setting,
        "node": [ix, iy],
        "variants": [v for v, _ in picks],
        "rows": [label for label, _ in rows],
    }


def retrieval_recall_figure(
    dataset: str | Path, run: str | Path, out: str | Path, max_k: int = 30
) -> dict[str, Any]:
    """Recall@K (K = 1..max_k) with and without circular padding on the validation split."""
    from vpr.retrieval.model import load_retrieval_model
    from vpr.retrieval.train import validation_recalls

    images = load_split(dataset, "validation")
    model = load_retrieval_model(run)
    ks = list(range(1, max_k + 1))
    curves = {
        "circular padding": validation_recalls(model.set_circular(True), images, ks),
        "zero padding": validation_recalls(model.set_circular(False), images, ks),
    }
    model.set_circular(True)
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5, 3.4))
    for label, rec in curves.items():
        k10 = rec[min(10, max_k) - 1]
        ax.plot(ks, rec, marker=".", label=f"{label} (R@10 = {k10:.2f})")
    ax.set_xlabel("K")
    ax.set_ylabel("recall@K")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("retrieval on the validation split (upright, 20 cm)", fontsize=9)
    fig.tight_layout()
    _save(fig, Path(out))
    return {"k": ks, **{label: rec.tolist() for label, rec in curves.items()}}
