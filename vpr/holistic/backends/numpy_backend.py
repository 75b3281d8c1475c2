"""The numpy reference as a backend (:mod:`vpr.holistic.backends.base`): float64, one pair at a time.

The arithmetic is :mod:`vpr.holistic.reference` (the contract the other backends are tested
against); this module only adapts it to the protocol.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from vpr.holistic import reference as ref
from vpr.holistic.backends.base import (
    BackendSetup,
    BatchResult,
    ImageChecker,
    SearchResult,
    batch_by_stacks,
    check_keep,
    check_pairs,
)

__all__ = ["NumpyBackend", "NumpyStack"]


class NumpyStack:
    """Immutable float64 stack ``[K, w, w]`` of one pair (:class:`~.base.Stack`)."""

    def __init__(self, planes: np.ndarray, setup: BackendSetup) -> None:
        self._planes, self._setup = planes, setup
        planes.flags.writeable = False

    def planes(self) -> np.ndarray:
        """float64 ``[K, w, w]`` (read-only)."""
        return self._planes

    def compass_sums(self) -> np.ndarray:
        """float64 ``[w]`` compass sums."""
        return ref.compass_sums(self._planes)

    def search(self, keep_psi: int | None = None, return_grid: bool = False) -> SearchResult:
        """Coarse search (see :func:`vpr.holistic.reference.search`)."""
        su = self._setup
        if su.template is None:
            raise ValueError("search: needs a backend built with a template (MinWarping)")
        keep = check_keep(keep_psi, su.n_psi) or None
        a, p, score, grid = ref.search(self._planes, su.template, su.n_alpha, su.n_psi, keep)
        w = su.width
        return SearchResult(a * w // su.n_alpha, p * w // su.n_psi, float(score), w,
                            grid if return_grid else None)  # fmt: skip

    def scores(self, pairs: np.ndarray) -> np.ndarray:
        """float64 ``[n]`` scores of ``(alpha_col, psi_col)`` pairs."""
        su = self._setup
        if su.template is None:
            raise ValueError("scores: needs a backend built with a template (MinWarping)")
        return ref.scores_at(self._planes, su.template, check_pairs(pairs, su.width))


class NumpyBackend:
    """Backend ``"numpy"``: :mod:`vpr.holistic.reference` (float64)."""

    name: ClassVar[str] = "numpy"

    def __init__(self, setup: BackendSetup) -> None:
        self.setup = setup
        self._check = ImageChecker(setup.height, setup.width, setup.channels)

    def stack(self, snapshot: np.ndarray, current: np.ndarray) -> NumpyStack:
        """The float64 stack of one pair of float32 ``[h, w(, c)]`` images."""
        s = self._check.image("snapshot", snapshot)
        c = self._check.image("current", current)
        return NumpyStack(ref.scale_plane_stack(s, c, self.setup.tables, self.setup.distance), self.setup)

    def search_batch(
        self,
        query: np.ndarray,
        maps: np.ndarray,
        query_is_snapshot: bool = True,
        keep_psi: int | None = None,
        threads: int = 0,
    ) -> BatchResult:
        """One stack and search per map (``threads`` is ignored)."""
        if self.setup.template is None:
            raise ValueError("search_batch: needs a backend built with a template (MinWarping)")
        m = self._check.batch("maps", maps)
        return batch_by_stacks(self, self._check.image("query", query), m, query_is_snapshot, keep_psi, True)

    def compass_batch(
        self, query: np.ndarray, maps: np.ndarray, query_is_snapshot: bool = True, threads: int = 0
    ) -> BatchResult:
        """One stack and compass per map (``threads`` is ignored)."""
        m = self._check.batch("maps", maps)
        return batch_by_stacks(self, self._check.image("query", query), m, query_is_snapshot, None, False)
