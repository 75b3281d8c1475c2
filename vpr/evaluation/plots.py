"""Figures of the evaluation reports (matplotlib Agg canvases, no pyplot; PNG files).

- :func:`plot_error_vs_distance`: paper 001 Figures 8 / 20 (median solid, 95th percentile dashed,
  orientation and bearing side by side, 10 cm bins).
- :func:`plot_vector_field`: paper 001 Figure 27 (estimated bearing towards a reference image).
- :func:`plot_pr_curves`: paper 000 PR curves per appearance subset and spacing.
- :func:`plot_similarity_vs_distance`: paper 000 Figures 19 / 20 (mean similarity and standard
  deviation per 5 cm distance bin).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import matplotlib
import matplotlib.patches
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from vpr.metrics.pose import DistanceBins
from vpr.metrics.retrieval import PRCurve

__all__ = ["plot_error_vs_distance", "plot_vector_field", "plot_pr_curves", "plot_similarity_vs_distance",
           "plot_auc_heatmap"]

_COLOURS = matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]


def _figure(**kwargs) -> Figure:
    """A figure on its own Agg canvas (no pyplot, no global backend switch)."""
    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig


_DPI = 110


def _fit_titles(fig: Figure, margin_px: float = 10.0, tries: int = 4) -> None:
    """Widen ``fig`` until every axes title lies inside it (``tight_layout`` places the axes but
    does not widen the figure for a title longer than the axes are wide: it was clipped)."""
    for _ in range(tries):
        fig.tight_layout()
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        width_px = fig.get_figwidth() * fig.dpi
        overflow = 0.0
        for ax in fig.axes:
            title = ax.title
            if not title.get_text():
                continue
            box = title.get_window_extent(renderer)
            overflow = max(overflow, margin_px - box.x0, box.x1 - (width_px - margin_px))
        if overflow <= 0:
            return
        fig.set_figwidth(fig.get_figwidth() + 2 * overflow / fig.dpi)
    fig.tight_layout()


def _save(fig: Figure, path: Path) -> Path:
    """Lay out ``fig`` (titles kept inside it) and write it as a PNG at 110 dpi."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.set_dpi(_DPI)
    _fit_titles(fig)
    fig.savefig(path, dpi=_DPI)
    return path


def plot_error_vs_distance(bins: Mapping[str, Mapping[str, DistanceBins]], title: str, path: Path,
                           ymax: float) -> Path:
    """Errors over capture distance.

    Args:
        bins: method name -> ``{"orientation": bins, "bearing": bins}`` in degrees.
        title: figure title.
        path: output PNG.
        ymax: upper limit of the error axis in degrees (paper: 30 same-database, 180 day/night).
    """
    fig = _figure(figsize=(10, 3.8))
    axes = fig.subplots(1, 2, sharex=True, sharey=True)
    for ax, quantity in zip(axes, ("orientation", "bearing"), strict=True):
        for n, (method, per) in enumerate(bins.items()):
            b = per.get(quantity)
            if b is None or b.centers.size == 0:
                continue
            col = _COLOURS[n % len(_COLOURS)]
            ax.plot(b.centers, b.median, "-o", color=col, ms=3, label=f"{method} median")
            ax.plot(b.centers, b.p95, "--", color=col, label=f"{method} 95%")
        ax.set_title(f"({'ab'[quantity == 'bearing']}) {quantity} error")
        ax.set_xlabel("capture distance (m)")
        ax.set_ylim(0, ymax)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("error (deg)")
    axes[0].legend(fontsize=7, loc="upper left")
    fig.suptitle(title, fontsize=10)
    return _save(fig, path)


def plot_vector_field(field: Mapping[str, np.ndarray], title: str, path: Path) -> Path:
    """Estimated bearings to a reference image (black cross) from every other capture position.

    Args:
        field: :func:`vpr.evaluation.pose.vector_field` output (metres, radians).
    """
    fig = _figure(figsize=(5.5, 5))
    ax = fig.subplots()
    x, y = field["x"], field["y"]
    span = max(float(np.ptp(x)), float(np.ptp(y)), 1e-3)
    length = 0.06 * span
    for d, colour, lw in ((field["true_direction"], "0.75", 2.5), (field["direction"], "k", 0.9)):
        ax.plot(np.stack([x, x + length * np.cos(d)]), np.stack([y, y + length * np.sin(d)]),
                color=colour, lw=lw)
    ax.plot(x, y, "o", mfc="none", mec="k", ms=4)
    ax.plot(*field["reference"], "kx", ms=10, mew=2)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title + "\n(black: estimated bearing, grey: true)", fontsize=9)
    return _save(fig, path)


def plot_pr_curves(curves: Mapping[str, Mapping[str, PRCurve]], title: str, path: Path) -> Path:
    """PR curves, one panel per appearance subset.

    Args:
        curves: subset -> method name -> macro-averaged curve.
    """
    n = max(len(curves), 1)
    cols = min(n, 4)
    rows = int(np.ceil(n / cols))
    fig = _figure(figsize=(3.2 * cols, 3.0 * rows))
    axes = fig.subplots(rows, cols, squeeze=False)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    for ax, (subset, per) in zip(axes.ravel(), curves.items(), strict=False):
        for k, (method, c) in enumerate(per.items()):
            order = np.argsort(c.recall, kind="stable")
            ax.plot(c.recall[order], c.precision[order], color=_COLOURS[k % len(_COLOURS)],
                    label=f"{method} ({c.auc():.2f})")
        ax.set_title(subset, fontsize=8)
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1.02)
        ax.set_xlabel("recall", fontsize=7)
        ax.set_ylabel("precision", fontsize=7)
        ax.legend(fontsize=6, loc="lower left")
        ax.grid(alpha=0.3)
    fig.suptitle(title, fontsize=10)
    return _save(fig, path)


def plot_similarity_vs_distance(series: Mapping[str, Mapping[str, np.ndarray]], title: str,
                                path: Path, ylabel: str = "similarity (-distance)") -> Path:
    """Mean similarity (line) and standard deviation (band) per capture-distance bin.

    Args:
        series: method name -> ``{"centers", "mean", "std"}`` float64 ``[B]`` (metres / similarity).
    """
    fig = _figure(figsize=(6, 3.8))
    ax = fig.subplots()
    for k, (method, s) in enumerate(series.items()):
        col = _COLOURS[k % len(_COLOURS)]
        ax.plot(s["centers"], s["mean"], "-", color=col, label=method)
        ax.fill_between(s["centers"], s["mean"] - s["std"], s["mean"] + s["std"], color=col, alpha=0.2)
    ax.set_xlabel("capture distance (m)")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(title, fontsize=9)
    return _save(fig, path)


def plot_auc_heatmap(values: np.ndarray, rows: list[str], groups: list[str], columns: list[str], title: str,
                     path: Path) -> Path:
    """PR AUC heat map in the layout of paper 000 Fig. 17 (best value per column boxed).

    Args:
        values: float ``[len(rows), len(groups) * len(columns)]`` (NaN = not evaluated), columns
            grouped by spacing: group g holds columns ``g * len(columns) ... (g + 1) * len(columns) - 1``.
        rows: method names; groups: spacing labels; columns: appearance subsets.
    """
    n_r, n_c = values.shape
    fig = _figure(figsize=(1.0 + 0.62 * n_c, 1.4 + 0.42 * n_r))
    ax = fig.subplots()
    ax.imshow(np.ma.masked_invalid(values), cmap="viridis", vmin=0, vmax=1, aspect="auto")
    for c in range(n_c):
        col = values[:, c]
        best = int(np.nanargmax(col)) if np.isfinite(col).any() else -1
        for r in range(n_r):
            v = values[r, c]
            if np.isfinite(v):
                ax.text(c, r, f"{v:.2f}", ha="center", va="center", fontsize=6,
                        color="w" if v < 0.6 else "k")
        if best >= 0:
            ax.add_patch(matplotlib.patches.Rectangle((c - 0.5, best - 0.5), 1, 1, fill=False, lw=1.5))
    ax.set_yticks(range(n_r), rows, fontsize=7)
    ax.set_xticks(range(n_c), columns * len(groups), rotation=70, fontsize=6)
    for g, label in enumerate(groups):
        ax.axvline(g * len(columns) - 0.5, color="w", lw=2)
        ax.text((g + 0.5) * len(columns) - 0.5, -0.8, label, ha="center", fontsize=8)
    ax.set_title(title, fontsize=9, pad=24)
    return _save(fig, path)
