"""The torch implementation as a backend (:mod:`vpr.holistic.backends.base`): float32, any device.

The arithmetic is :mod:`vpr.holistic.backends.torch_planes` (stack, compass) and
:mod:`vpr.holistic.backends.torch_search` (search, scores); this module adapts them to the
protocol (no gradients: for training use those modules or :mod:`~.torch_modules` directly).
Batched searches run ``BATCH`` map images per stack.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
import torch

from vpr.holistic.backends import torch_planes as tp
from vpr.holistic.backends import torch_search as ts
from vpr.holistic.backends.base import (
    BackendSetup,
    BatchResult,
    ImageChecker,
    SearchResult,
    batch_by_stacks,
    check_keep,
    check_pairs,
)

__all__ = ["TorchBackend", "TorchStack", "BATCH"]

BATCH = 8  # map images per torch stack in batched searches


class TorchStack:
    """Immutable torch stack ``[1 x K x w x w]`` of one pair on the backend's device."""

    def __init__(self, planes: torch.Tensor, setup: BackendSetup) -> None:
        self._planes, self._setup = planes, setup

    def planes(self) -> np.ndarray:
        """float32 ``[K, w, w]`` (a copy on the host)."""
        return self._planes[0].cpu().numpy()

    def compass_sums(self) -> np.ndarray:
        """float64 ``[w]`` compass sums."""
        with torch.no_grad():
            return tp.compass_sums(self._planes)[0].double().cpu().numpy()

    def search(self, keep_psi: int | None = None, return_grid: bool = False) -> SearchResult:
        """Coarse search (see :func:`vpr.holistic.backends.torch_search.search`)."""
        su = self._setup
        if su.template is None:
            raise ValueError("search: needs a backend built with a template (MinWarping)")
        keep = check_keep(keep_psi, su.n_psi) or None
        with torch.no_grad():
            a, p, score, grid = ts.search(self._planes, su.template, su.n_alpha, su.n_psi, keep)
        w = su.width
        g = grid[0].double().cpu().numpy() if return_grid else None
        return SearchResult(int(a[0]) * w // su.n_alpha, int(p[0]) * w // su.n_psi, float(score[0]), w, g)

    def scores(self, pairs: np.ndarray) -> np.ndarray:
        """float64 ``[n]`` scores of ``(alpha_col, psi_col)`` pairs."""
        su = self._setup
        if su.template is None:
            raise ValueError("scores: needs a backend built with a template (MinWarping)")
        pr = torch.from_numpy(check_pairs(pairs, su.width))
        with torch.no_grad():
            return ts.scores_at(self._planes, su.template, pr)[0].double().cpu().numpy()


class TorchBackend:
    """Backend ``"torch"``: float32 on ``setup.device``."""

    name: ClassVar[str] = "torch"

    def __init__(self, setup: BackendSetup) -> None:
        self.setup = setup
        self.device = torch.device(setup.device)
        self._check = ImageChecker(setup.height, setup.width, setup.channels)

    def _images(self, x: np.ndarray) -> torch.Tensor:
        """float32 ``[N, h, w, c]`` -> ``[N x c x h x w]`` on the device."""
        return torch.from_numpy(np.ascontiguousarray(x)).permute(0, 3, 1, 2).to(self.device)

    def _stack(self, s: torch.Tensor, c: torch.Tensor) -> torch.Tensor:
        with torch.no_grad():
            return tp.scale_plane_stack(s, c, self.setup.tables, self.setup.distance)

    def stack(self, snapshot: np.ndarray, current: np.ndarray) -> TorchStack:
        """The stack of one pair of float32 ``[h, w(, c)]`` images."""
        s = self._images(self._check.image("snapshot", snapshot)[None])
        c = self._images(self._check.image("current", current)[None])
        return TorchStack(self._stack(s, c), self.setup)

    def search_batch(
        self,
        query: np.ndarray,
        maps: np.ndarray,
        query_is_snapshot: bool = True,
        keep_psi: int | None = None,
        threads: int = 0,
    ) -> BatchResult:
        """Batched search, :data:`BATCH` maps per stack (``threads`` is ignored)."""
        su = self.setup
        if su.template is None:
            raise ValueError("search_batch: needs a backend built with a template (MinWarping)")
        keep = check_keep(keep_psi, su.n_psi) or None
        qt = self._images(self._check.image("query", query)[None])
        m = self._check.batch("maps", maps)
        a_all, p_all, d_all = [np.zeros(0, np.int64)], [np.zeros(0, np.int64)], [np.zeros(0)]
        with torch.no_grad():
            for lo in range(0, len(m), BATCH):
                mt = self._images(m[lo : lo + BATCH])
                qb = qt.expand(mt.shape[0], -1, -1, -1)
                stack = self._stack(qb, mt) if query_is_snapshot else self._stack(mt, qb)
                a, p, score, _ = ts.search(stack, su.template, su.n_alpha, su.n_psi, keep)
                a_all.append(a.cpu().numpy().astype(np.int64) * su.width // su.n_alpha)
                p_all.append(p.cpu().numpy().astype(np.int64) * su.width // su.n_psi)
                d_all.append(score.double().cpu().numpy() / su.width)
        return BatchResult(np.concatenate(p_all), np.concatenate(d_all), np.concatenate(a_all))

    def compass_batch(
        self, query: np.ndarray, maps: np.ndarray, query_is_snapshot: bool = True, threads: int = 0
    ) -> BatchResult:
        """One stack and compass per map (``threads`` is ignored)."""
        m = self._check.batch("maps", maps)
        return batch_by_stacks(self, self._check.image("query", query), m, query_is_snapshot, None, False)
