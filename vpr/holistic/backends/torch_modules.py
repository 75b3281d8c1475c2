"""Thin ``nn.Module`` wrappers of the torch Visual Compass and MinWarping
(``vpr.holistic.backends.torch_planes``).

For hybrid models: a CNN's output ``[B x c x h x w]`` (the preprocessed snapshot and current view)
goes through the module, whose distance is differentiable with respect to both images. Lookup
tables and templates default to the ``pano288`` edge-filtered geometry (47 rows, 288 columns).

Example:
    >>> mw = MinWarpingDistance(n_alpha=96, n_psi=96)
    >>> out = mw(torch.rand(2, 1, 47, 288) - 0.5, torch.rand(2, 1, 47, 288) - 0.5)
    >>> out.distance.shape, out.grid.shape
    (torch.Size([2]), torch.Size([2, 96, 96]))
"""

from __future__ import annotations

from typing import NamedTuple

from torch import Tensor, nn

from vpr.data.formats import get_format
from vpr.holistic.backends.torch_planes import (
    DISTANCES,
    Temperature,
    compass,
    scale_plane_stack,
    temperatures,
)
from vpr.holistic.backends.torch_search import hypothesis_columns, search
from vpr.holistic.scale_planes import (
    MagnificationTables,
    compass_scales,
    magnification_tables,
    minwarping_scales,
)
from vpr.holistic.template import Template, build_template

__all__ = ["CompassOutput", "MinWarpingOutput", "CompassDistance", "MinWarpingDistance"]


class CompassOutput(NamedTuple):
    """``psi_col``: int64 ``[B]`` best column shift; ``distance``: ``[B]`` in ``[0, 1]``."""

    psi_col: Tensor
    distance: Tensor


class MinWarpingOutput(NamedTuple):
    """``a``, ``p``: int64 ``[B]`` grid steps (columns ``a * w // n_alpha``, ``p * w // n_psi``);
    ``alpha_col``, ``psi_col``: int64 ``[B]`` those columns; ``distance``: ``[B]`` = score / w;
    ``grid``: ``[B x n_alpha x n_psi]`` column sums."""

    a: Tensor
    p: Tensor
    alpha_col: Tensor
    psi_col: Tensor
    distance: Tensor
    grid: Tensor


def _check(distance: str, temperature: Temperature) -> None:
    if distance not in DISTANCES:
        raise ValueError(f"distance: unknown {distance!r}; expected one of {list(DISTANCES)}")
    temperatures(temperature)


class CompassDistance(nn.Module):
    """Visual Compass as a module: ``forward(snapshot, current) -> CompassOutput``.

    Args:
        tables: magnification tables; default ``compass_scales()`` (7 planes) on ``pano288``'s
            edge-filtered rows.
        distance: ``"nsad"`` (default), ``"nsada"`` or ``"mean"``.
        temperature: ``None`` (hard minima), ``T`` or ``(T_planes, T_shifts)``.

    Shape:
        - snapshot, current: ``[B x c x h x w]`` float.
        - output: ``psi_col`` ``[B]`` int64, ``distance`` ``[B]``.
    """

    def __init__(
        self,
        tables: MagnificationTables | None = None,
        distance: str = "nsad",
        temperature: Temperature = None,
    ) -> None:
        super().__init__()
        _check(distance, temperature)
        if tables is None:
            tables = magnification_tables(get_format("pano288").edge_filtered().elevations, compass_scales())
        self.tables, self.distance, self.temperature = tables, distance, temperature

    def forward(self, snapshot: Tensor, current: Tensor) -> CompassOutput:
        return CompassOutput(*compass(snapshot, current, self.tables, self.distance, self.temperature))

    def extra_repr(self) -> str:
        return f"planes={len(self.tables.side)}, distance={self.distance!r}, temperature={self.temperature}"


class MinWarpingDistance(nn.Module):
    """MinWarping coarse search as a module: ``forward(snapshot, current) -> MinWarpingOutput``.

    Args:
        tables: magnification tables; default ``minwarping_scales()`` (9 planes) on ``pano288``'s
            edge-filtered rows.
        template: search template; default ``build_template(288, minwarping_scales())``.
        n_alpha, n_psi: hypothesis grid (default 96 x 96).
        keep_psi: compass acceleration (psi steps kept), ``None`` = full search.
        distance: ``"nsad"`` (default), ``"nsada"`` or ``"mean"``.
        temperature: ``None`` (hard minima), ``T`` or ``(T_entries, T_grid)``.

    Shape:
        - snapshot, current: ``[B x c x h x w]`` float, ``w`` the template's width.
        - output: see :class:`MinWarpingOutput`.
    """

    def __init__(
        self,
        tables: MagnificationTables | None = None,
        template: Template | None = None,
        n_alpha: int = 96,
        n_psi: int = 96,
        keep_psi: int | None = None,
        distance: str = "nsad",
        temperature: Temperature = None,
    ) -> None:
        super().__init__()
        _check(distance, temperature)
        if tables is None:
            tables = magnification_tables(
                get_format("pano288").edge_filtered().elevations, minwarping_scales()
            )
        if template is None:
            template = build_template(288, minwarping_scales())
        self.tables, self.template = tables, template
        self.n_alpha, self.n_psi, self.keep_psi = n_alpha, n_psi, keep_psi
        self.distance, self.temperature = distance, temperature

    def forward(self, snapshot: Tensor, current: Tensor) -> MinWarpingOutput:
        stack = scale_plane_stack(snapshot, current, self.tables, self.distance)
        a, p, score, grid = search(
            stack, self.template, self.n_alpha, self.n_psi, self.keep_psi, self.temperature
        )
        w = stack.shape[-1]
        alpha_col = hypothesis_columns(self.n_alpha, w, a.device)[a]
        psi_col = hypothesis_columns(self.n_psi, w, p.device)[p]
        return MinWarpingOutput(a, p, alpha_col, psi_col, score / w, grid)

    def extra_repr(self) -> str:
        return (
            f"width={self.template.width}, planes={len(self.tables.side)}, grid={self.n_alpha}x{self.n_psi}, "
            f"keep_psi={self.keep_psi}, distance={self.distance!r}, temperature={self.temperature}"
        )
