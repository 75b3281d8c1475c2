"""The one backend protocol of the holistic methods (Visual Compass and MinWarping).

A backend is built once per method from a :class:`BackendSetup` (image geometry, scale factors,
distance and, for MinWarping, the template and grid) and turns preprocessed float32 ``[h, w, c]``
images into results:

- :meth:`Backend.stack` ``(snapshot, current) -> Stack``: the scale-plane stack of one pair as an
  immutable handle; any number of stacks live at once and do not affect each other.
- :meth:`Stack.compass_sums`, :meth:`Stack.search` (-> :class:`SearchResult`) and
  :meth:`Stack.scores`: the Visual Compass sums, the MinWarping coarse search and full-resolution
  scores of given hypotheses.
- :meth:`Backend.search_batch` / :meth:`Backend.compass_batch` (-> :class:`BatchResult`): one
  query against N map images in one call.
- Optional, where a backend runs MinWarping's whole search itself (the native kernel):
  ``Stack.estimate(plan)`` and ``Backend.estimate_batch(query, maps, query_is_snapshot, plan,
  threads)`` with a :class:`SearchPlan` (the coarse, symmetric and fine search of
  :class:`vpr.holistic.minwarping.MinWarping`, same results), and ``Stack.swapped()`` where
  ``Stack.swappable`` (see :func:`swapped_stack`).

Units are the same on every backend (DESIGN.md "Holistic methods"): column distances ``D`` in
``[0, 1]`` (the mean over channels), scores are sums of ``w`` column minima, ``d_min = score / w``,
angles in columns ``0 .. w-1``. The backends are registered by name in
:mod:`vpr.holistic.backends` (numpy reference, torch, native).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar, Protocol, runtime_checkable

import numpy as np

from vpr.holistic.scale_planes import MagnificationTables, ScaleSet, magnification_tables
from vpr.holistic.template import Template

__all__ = [
    "Backend",
    "BackendSetup",
    "BatchResult",
    "ImageChecker",
    "SearchPlan",
    "SearchResult",
    "Stack",
    "batch_by_stacks",
    "check_keep",
    "check_pairs",
    "check_threads",
    "swapped_stack",
]


@dataclass(frozen=True)
class BackendSetup:
    """What a backend is built from (fixed for the method's lifetime).

    Attributes:
        elevations: float64 ``[h]`` row elevations (radians, decreasing) of the preprocessed images.
        width: image width ``w``; channels: ``c``.
        scales: the scale factors of the stack.
        distance: ``"nsad"``, ``"nsada"`` or ``"mean"``.
        template: MinWarping search template (None: a compass-only backend, no search).
        n_alpha, n_psi: search grid (divisors of ``w``; unused without a template).
        device: torch device of the torch backend (``"cpu"``, ``"cuda"``, ...).
    """

    elevations: np.ndarray
    width: int
    channels: int
    scales: ScaleSet
    distance: str = "nsad"
    template: Template | None = None
    n_alpha: int = 0
    n_psi: int = 0
    device: str = "cpu"
    tables: MagnificationTables = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "tables", magnification_tables(self.elevations, self.scales))

    @property
    def height(self) -> int:
        """Rows ``h`` of the preprocessed images."""
        return int(np.asarray(self.elevations).size)


@dataclass(frozen=True)
class SearchResult:
    """Coarse MinWarping search of one stack.

    Attributes:
        alpha_col, psi_col: the optimum in columns (``0 .. w-1``; ties: lowest grid step of alpha,
            then of psi).
        score: its score, the sum of ``w`` column minima (``d_min = score / w``).
        width: image width ``w``.
        grid: float64 ``[n_alpha, n_psi]`` of scores if requested (``inf``: not searched), else None.
    """

    alpha_col: int
    psi_col: int
    score: float
    width: int
    grid: np.ndarray | None = None

    @property
    def distance(self) -> float:
        """``d_min = score / w`` in [0, 1]."""
        return self.score / self.width


@dataclass(frozen=True)
class SearchPlan:
    """MinWarping's search after the stack, for backends that run it whole (``Stack.estimate``).

    Attributes:
        keep_psi: compass acceleration (psi steps searched, None = all).
        symmetric: also search the swapped pair and add its grid mapped through ``swap_index``.
        swap_index: int32 ``[n_alpha * n_psi]``: for each grid step (alpha-major) the flat index of the
            swapped pair's step (nearest) whose score is added.
        normals: float64 ``[2 * n_fine]``: the fine search's standard normal draws (alpha, then psi);
            empty: no fine search. Samples are ``rint(optimum + fine_std * z) mod w``.
        fine_std: standard deviation of the fine search in columns.
    """

    keep_psi: int | None
    symmetric: bool
    swap_index: np.ndarray
    normals: np.ndarray
    fine_std: float


@dataclass(frozen=True)
class BatchResult:
    """One query against N map images.

    Attributes:
        psi_col: int64 ``[N]`` orientation of each pair in columns.
        distance: float64 ``[N]`` ``d_min`` in [0, 1].
        alpha_col: int64 ``[N]`` bearing in columns (MinWarping), None for the compass.
    """

    psi_col: np.ndarray
    distance: np.ndarray
    alpha_col: np.ndarray | None = None


@runtime_checkable
class Stack(Protocol):
    """Immutable scale-plane stack of one (snapshot, current) pair."""

    def planes(self) -> np.ndarray:
        """float ``[K, w, w]``: ``D_k(i, j)`` (snapshot column i, current column j), in [0, 1]."""
        ...

    def compass_sums(self) -> np.ndarray:
        """float64 ``[w]``: ``c(psi) = sum_i min_k D_k(i, (i - psi) mod w)``, psi in columns."""
        ...

    def search(self, keep_psi: int | None = None, return_grid: bool = False) -> SearchResult:
        """Coarse search of the ``n_alpha x n_psi`` grid; ``keep_psi``: compass acceleration (search
        only the ``keep_psi`` psi steps with the lowest compass sums; None = all)."""
        ...

    def scores(self, pairs: np.ndarray) -> np.ndarray:
        """float64 ``[n]`` scores of int ``[n, 2]`` ``(alpha_col, psi_col)`` hypotheses (taken mod w)."""
        ...


@runtime_checkable
class Backend(Protocol):
    """A backend of the holistic methods (see the module docstring)."""

    name: ClassVar[str]

    def stack(self, snapshot: np.ndarray, current: np.ndarray) -> Stack:
        """The stack of one pair of preprocessed float32 ``[h, w, c]`` images."""
        ...

    def search_batch(
        self,
        query: np.ndarray,
        maps: np.ndarray,
        query_is_snapshot: bool = True,
        keep_psi: int | None = None,
        threads: int = 0,
    ) -> BatchResult:
        """Coarse search of one query ``[h, w, c]`` against float32 maps ``[N, h, w, c]``."""
        ...

    def compass_batch(
        self, query: np.ndarray, maps: np.ndarray, query_is_snapshot: bool = True, threads: int = 0
    ) -> BatchResult:
        """Visual Compass of one query against N maps (``alpha_col`` is None)."""
        ...


# ------------------------------------------------------------------------------ shared checks
class ImageChecker:
    """Validates float32 images ``[h, w]`` / ``[h, w, c]`` and returns ``[h, w, c]`` C-contiguous views."""

    def __init__(self, h: int, w: int, c: int) -> None:
        self.h, self.w, self.c = h, w, c

    def _expected(self, batch: bool) -> str:
        lead = "N, " if batch else ""
        grey = f" or ({lead}{self.h}, {self.w})" if self.c == 1 else ""
        return f"float32 ({lead}{self.h}, {self.w}, {self.c}){grey}"

    def image(self, name: str, a: np.ndarray) -> np.ndarray:
        """One image -> float32 ``[h, w, c]``."""
        return self._check(name, a, batch=False)

    def batch(self, name: str, a: np.ndarray) -> np.ndarray:
        """N images -> float32 ``[N, h, w, c]``."""
        return self._check(name, a, batch=True)

    def _check(self, name: str, a: np.ndarray, batch: bool) -> np.ndarray:
        if not isinstance(a, np.ndarray):
            want = self._expected(batch)
            raise ValueError(f"{name}: expected a numpy array {want}, got {type(a).__name__}")
        lead = a.shape[:1] if batch else ()
        body = a.shape[1:] if batch else a.shape
        ok_shape = body == (self.h, self.w, self.c) or (self.c == 1 and body == (self.h, self.w))
        if a.dtype != np.float32 or not ok_shape or (batch and a.ndim < 1):
            raise ValueError(f"{name}: expected {self._expected(batch)}, got {a.dtype} {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name}: expected finite values, got NaN or infinity")
        return np.ascontiguousarray(a.reshape(lead + (self.h, self.w, self.c)))


def check_keep(keep_psi: int | None, n_psi: int) -> int:
    """``keep_psi`` (None or an integer in ``[0, n_psi]``) -> int, 0 meaning all psi steps."""
    keep = 0 if keep_psi is None else keep_psi
    if isinstance(keep, bool) or int(keep) != keep or not 0 <= keep <= n_psi:
        raise ValueError(f"keep_psi: expected None or an integer in [0, {n_psi}], got {keep_psi!r}")
    return int(keep)


def check_pairs(pairs: np.ndarray, width: int) -> np.ndarray:
    """Integer ``[n, 2]`` hypotheses -> int64 ``[n, 2]`` taken mod ``width``."""
    pr = np.asarray(pairs)
    if pr.ndim != 2 or pr.shape[1] != 2 or not np.issubdtype(pr.dtype, np.integer):
        raise ValueError(f"pairs: expected an integer array (n, 2), got {pr.dtype} {pr.shape}")
    return np.mod(pr, width).astype(np.int64)


def check_threads(threads: int) -> int:
    """``threads`` (an integer >= 0, 0 = all cores) -> int."""
    if isinstance(threads, bool) or int(threads) != threads or threads < 0:
        raise ValueError(f"threads: expected an integer >= 0 (0 = all cores), got {threads!r}")
    return int(threads)


def swapped_stack(backend: Backend, stack: Stack, snapshot: np.ndarray, current: np.ndarray) -> Stack:
    """The stack of the swapped pair ``(current, snapshot)`` for the symmetric search.

    A stack that can transpose itself (``stack.swappable``: the native kernel with
    inversion-symmetric planes, bit-identical to a new stack) does so; otherwise the backend builds
    ``backend.stack(current, snapshot)`` from the images.
    """
    if getattr(stack, "swappable", False):
        return stack.swapped()
    return backend.stack(current, snapshot)


def batch_by_stacks(
    backend: Backend, query: np.ndarray, maps: np.ndarray, query_is_snapshot: bool, keep_psi: int | None,
    search: bool,
) -> BatchResult:
    """One stack per map: the batch of a backend without a batched kernel (``search``: MinWarping,
    else the compass). ``query`` ``[h, w, c]`` and ``maps`` ``[N, h, w, c]`` are float32."""
    n = len(maps)
    alpha, psi, dist = np.zeros(n, np.int64), np.zeros(n, np.int64), np.zeros(n, np.float64)
    for i, m in enumerate(maps):
        st = backend.stack(query, m) if query_is_snapshot else backend.stack(m, query)
        if search:
            r = st.search(keep_psi, False)
            alpha[i], psi[i], dist[i] = r.alpha_col, r.psi_col, r.distance
        else:
            sums = st.compass_sums()
            psi[i] = int(np.argmin(sums))
            dist[i] = sums[psi[i]] / len(sums)
    return BatchResult(psi, dist, alpha if search else None)
