"""Heat map of the homing matrix: success rate, settings (rows) x conditions (columns), one panel
per agent (matplotlib Agg canvas, no pyplot; PNG bytes)."""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["plot_success_heatmap"]


def _ordered(values: Sequence[str]) -> list[str]:
    return list(dict.fromkeys(values))


def plot_success_heatmap(rows: Sequence[Mapping[str, Any]]) -> bytes:
    """PNG bytes of the success-rate heat map of matrix rows.

    Args:
        rows: mappings with ``setting``, ``condition``, ``agent``, ``success_rate`` (in [0, 1]) and
            ``episodes`` (:func:`agents.homing_matrix.matrix_table`). Cells without a row (e.g. a
            ground feature a scene lacks) are left blank.
    """
    if not rows:
        raise ValueError("rows: expected at least one matrix row, got none")
    settings = _ordered(r["setting"] for r in rows)
    conditions = _ordered(r["condition"] for r in rows)
    agents = _ordered(r["agent"] for r in rows)
    grid = np.full((len(agents), len(settings), len(conditions)), np.nan)
    for r in rows:
        a, s, c = agents.index(r["agent"]), settings.index(r["setting"]), conditions.index(r["condition"])
        grid[a, s, c] = float(r["success_rate"])
    n_ep = sorted({int(r["episodes"]) for r in rows})
    fig = Figure(figsize=(3.2 + (0.6 * len(conditions) + 0.4) * len(agents), 1.6 + 0.3 * len(settings)),
                 layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(agents), squeeze=False)[0]
    image = None
    for a, ax in enumerate(axes):
        image = ax.imshow(np.ma.masked_invalid(grid[a]), cmap="RdYlGn", vmin=0, vmax=1, aspect="auto")
        for s in range(len(settings)):
            for c in range(len(conditions)):
                v = grid[a, s, c]
                ax.text(c, s, "-" if np.isnan(v) else f"{100 * v:.0f}", ha="center", va="center",
                        fontsize=7, color="k")
        ax.set_xticks(range(len(conditions)), conditions, rotation=45, ha="right", fontsize=7)
        ax.set_yticks(range(len(settings)), settings if a == 0 else [""] * len(settings), fontsize=7)
        ax.set_title(agents[a], fontsize=9)
    fig.colorbar(image, ax=list(axes), fraction=0.04, label="success rate")
    fig.suptitle(f"Homing success (%), {'/'.join(map(str, n_ep))} episodes per cell", fontsize=9)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=130)
    return buf.getvalue()
