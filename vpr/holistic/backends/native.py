"""Native (C++/SIMD) backend of the Visual Compass and MinWarping (:mod:`vpr.holistic.backends.base`).

:class:`NativeWarp` and :class:`NativeCompass` are the backends; their :meth:`~NativeWarp.stack`
returns a :class:`NativeStack` that owns its planes (several live at once, independent).

This module owns the validation of inputs and builds the kernels from the shared tables
(:func:`vpr.holistic.scale_planes.magnification_tables`, :func:`vpr.holistic.template.build_template`);
the compiled
extension :mod:`vpr._native` is private. The kernels pick the best ISA at run time (AVX-512, AVX2 or a
portable scalar build, see :func:`cpu_features`); every ISA gives bit-identical results.

Quantisation (the native path is 8/16-bit integer arithmetic, like paper 001 Table B.19):

1. Per image pair, both float inputs share one scale ``s`` (NSAD is invariant to scaling both
   columns by the same factor, so no rescaling is needed afterwards). Signed inputs are stored as
   ``q = trunc(s * v + 128.5)`` (offset 128, clamped to [0, 255]); when both images are non-negative
   (raw, not edge-filtered) and for the NSADA set (absolute values) as ``q = trunc(s * v + 0.5)``.
   The scale: if all values lie on the grid of an 8-bit source (integer multiples of 1/255, or
   integers) and at most 1% of them exceed 127 (signed) / 255 grid steps, ``s`` = one quantum per grid
   step (lossless; the rare strongest edges saturate); otherwise ``s = 127 / m`` (signed) or
   ``255 / m`` with ``m = max(|S|, |C|)``. (A scale 127 / m that is not commensurate with the 1/255
   grid distorts small edge values systematically: on rendered scene pairs it changed the pose in
   2 of 12 pairs and lowered d_min by up to 4%; the grid scale agrees with the float reference on
   12/12 with d_min within 0.6%.) All-zero images give ``s = 0`` (all D = 0). Magnification
   (``row0``/``frac`` tables, float32) is applied to the float image before quantising.
2. Per column pair and channel, numerator ``sum_r |qa - qb|`` (``vpsadbw``) and denominator
   ``sum_r |qa - off| + |qb - off|`` are exact integers; ``D = sum_c num_c / max(den_c, 1)`` in
   float32 (the mean distance averages the signed and absolute sets), so D lies in ``[0, c]``.
3. The plane value is ``qD = trunc(D * qscale + 0.5)`` (uint8) with ``qscale = qmax / c`` and
   ``qmax = min(255, 65535 // w)`` (227 for w = 288, so a w-column sum of uint16 values cannot
   overflow). Dequantised values are ``qD / qscale``.

Error versus float NSAD: step 3 adds at most ``0.5 / qscale`` (``c / 454`` at w = 288); step 1 is exact
for grid inputs within range, otherwise it adds a relative error of about ``(h + D * h) / (s * den)``
(``h`` rows; ``den`` the float denominator): small for columns whose values are comparable to the pair
maximum, larger for very faint columns (a column that quantises to the offset counts as zero), plus
the saturation of the few values beyond the range. Values below about ``1e-7`` are treated exactly as
larger ones (the float reference's ``+1e-7`` in the denominator is not modelled). Channels: the
kernel's D sums the per-channel distances (``[0, c]``); this wrapper divides every value it returns
by ``c`` (the mean, as :mod:`vpr.holistic.distances` and the other backends).

Fine search (:meth:`NativeStack.scores`): hypotheses are grouped by psi and by alpha residue (alpha
mod ``w / n_alpha``); each group's alpha lanes are scored in windows of 32 consecutive lanes of the
vectorised search step, all windows of one psi in one pass over the template (exact: the same integer
sums as the coarse search). 1024 samples around an optimum need about 50 passes.

Search (exact on the quantised planes, integer arithmetic): the planes are stored sheared and
decimated so that, for one psi step, the values of all ``n_alpha`` hypotheses of a template entry are
contiguous bytes; the score is a uint8 vector min over the entries of each column offset, widened to
uint16 and summed over the ``w`` columns. Runs of consecutive template shifts on one plane are covered
by a precomputed level of minima over 4 consecutive rows (``ceil(L / 4)`` reads instead of ``L``;
5782 instead of 17322 reads per psi step for pano288); the columns are taken in blocks of 8 for all
psi steps (cache reuse) and two psi steps share each pass. The ISA-specific code is only
the vector traits (``vpr/_native/src/simd_*.hpp``); every ISA gives the same bits (tested against the
scalar build and against the previous kernel). Memory: about 3 MB of planes per live stack
and per batch thread (a kernel keeps up to 4 freed buffers for reuse). Ties go to the smallest
``(alpha, psi)`` as in :mod:`vpr.holistic.reference`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from vpr import _native
from vpr.data.formats import PanoramaFormat
from vpr.holistic.backends.base import (
    BackendSetup,
    BatchResult,
    ImageChecker,
    SearchPlan,
    SearchResult,
    check_keep,
    check_pairs,
    check_threads,
)
from vpr.holistic.scale_planes import ScaleSet, compass_scales, magnification_tables, minwarping_scales
from vpr.holistic.template import Template, build_template

__all__ = ["NativeWarp", "NativeCompass", "NativeStack", "cpu_features", "make_backend", "DISTANCES"]

DISTANCES = {"nsad": 0, "nsada": 1, "mean": 2}
_ISAS = ("avx512", "avx2", "scalar")


def cpu_features() -> str:
    """Kernel ISAs this CPU supports, best first, space-separated (e.g. ``"avx512 avx2 scalar"``)."""
    return str(_native.cpu_features())


def _elevations(fmt_or_elevations: PanoramaFormat | Sequence[float] | np.ndarray) -> np.ndarray:
    if isinstance(fmt_or_elevations, PanoramaFormat):
        return np.asarray(fmt_or_elevations.elevations, dtype=np.float64)
    elev = np.asarray(fmt_or_elevations, dtype=np.float64)
    if elev.ndim != 1 or elev.size < 2 or not np.all(np.isfinite(elev)) or not np.all(np.diff(elev) < 0):
        raise ValueError(
            f"fmt_or_elevations: expected a PanoramaFormat or a strictly decreasing 1-D array of >= 2 "
            f"finite elevations (radians), got shape {elev.shape}"
        )
    return elev


def _geometry(fmt_or_elevations, width, channels) -> tuple[np.ndarray, int, int]:
    elev = _elevations(fmt_or_elevations)
    if isinstance(fmt_or_elevations, PanoramaFormat):
        width = fmt_or_elevations.width if width is None else width
        channels = fmt_or_elevations.channels if channels is None else channels
    if width is None or int(width) != width or width < 4:
        raise ValueError(f"width: expected an integer >= 4, got {width!r}")
    if channels is None:
        channels = 1
    if int(channels) != channels or not 1 <= channels <= 64:
        raise ValueError(f"channels: expected an integer in [1, 64], got {channels!r}")
    return elev, int(width), int(channels)


def _distance_code(distance: str) -> int:
    if distance not in DISTANCES:
        raise ValueError(f"distance: expected one of {sorted(DISTANCES)}, got {distance!r}")
    return DISTANCES[distance]


def _isa_arg(isa: str | None) -> str:
    if isa is None:
        return ""
    supported = cpu_features().split()
    if isa not in _ISAS:
        raise ValueError(f"isa: expected one of {list(_ISAS)} or None, got {isa!r}")
    if isa not in supported:
        raise ValueError(f"isa: {isa!r} is not supported by this CPU (supported: {supported})")
    return isa


def _check_steps(width: int, n_alpha: int, n_psi: int) -> None:
    for name, n in (("n_alpha", n_alpha), ("n_psi", n_psi)):
        if int(n) != n or n < 1 or width % n:
            raise ValueError(f"{name}: expected a positive divisor of width {width}, got {n!r}")


class NativeStack:
    """Immutable scale-plane stack of one pair on the native kernel (:class:`~.base.Stack`).

    Made by :meth:`NativeWarp.stack` / :meth:`NativeCompass.stack`; owns its planes, so stacks of
    one kernel are independent. Values are divided by the channel count (the mean distance).
    """

    def __init__(self, raw: object, owner: _KernelBase) -> None:
        self._raw, self._owner = raw, owner
        self._norm = float(owner.channels)

    def planes(self) -> np.ndarray:
        """float32 ``[K, w, w]``: dequantised ``D_k(i, j)`` (snapshot column i, current column j)."""
        p = self._raw.planes()
        return p if self._norm == 1.0 else p / np.float32(self._norm)

    def compass_sums(self) -> np.ndarray:
        """float64 ``[w]``: ``c(psi) = sum_i min_k D_k(i, (i - psi) mod w)`` for psi in columns."""
        return np.asarray(self._raw.compass_sums(), np.float64) / self._norm

    @property
    def swappable(self) -> bool:
        """Whether :meth:`swapped` can transpose this stack (the kernel's planes are inversion-symmetric:
        plane ``K-1-k`` magnifies the other image with plane k's tables, as the default scale sets)."""
        return bool(self._owner._kernel.mirrored)

    def swapped(self) -> NativeStack:
        """The stack of the swapped pair ``(current, snapshot)``, bit-identical to building it from the
        images: plane k of the swapped pair is plane ``K-1-k`` transposed (same quantisation, symmetric
        SAD and denominators), so no second quantisation or SAD pass is needed (about a quarter of a
        stack's time)."""
        if not self.swappable:
            raise ValueError("swapped: needs inversion-symmetric scale planes (see swappable)")
        return NativeStack(self._raw.swapped(), self._owner)

    def search(self, keep_psi: int | None = None, return_grid: bool = False) -> SearchResult:
        """Coarse search (exact on the quantised planes; ties: lowest ``(alpha, psi)``).

        Args:
            keep_psi: search only the ``keep_psi`` psi steps with the lowest compass sums
                (None or 0: all ``n_psi``).
            return_grid: also return the float64 ``[n_alpha, n_psi]`` score grid (inf: not searched).
        """
        o = self._owner
        if not isinstance(o, NativeWarp):
            raise ValueError("search: needs a stack of a NativeWarp (a NativeCompass has no template)")
        a, p, score, grid = self._raw.search(check_keep(keep_psi, o.n_psi), bool(return_grid))
        grid = None if grid is None else np.asarray(grid, np.float64) / self._norm
        return SearchResult(int(a), int(p), float(score) / self._norm, o.width, grid)

    def estimate(self, plan: SearchPlan) -> tuple[int, int, float]:
        """``(alpha_col, psi_col, score)`` of MinWarping's search of this stack in one native call:
        the coarse search, with ``plan.symmetric`` the swapped stack's grid added (the swapped stack is
        this one transposed), then the fine search; ``score`` is the sum of ``w`` column minima (of both
        directions when symmetric). The same floating-point steps as
        :meth:`vpr.holistic.minwarping.MinWarping.search_stacks`, so the same result."""
        a, p, score, _ = self._estimate(plan, False)
        return a, p, score

    def estimate_with_grid(self, plan: SearchPlan) -> tuple[int, int, float, np.ndarray]:
        """:meth:`estimate` and the float64 ``[n_alpha, n_psi]`` symmetric coarse grid it took its
        minimum from (the sums of both directions' column minima; inf: not searched), as
        :meth:`vpr.holistic.minwarping.MinWarping.search_stacks` builds it (bit for bit), in one
        native call. Needs ``plan.symmetric``."""
        if not plan.symmetric:
            raise ValueError("estimate_with_grid: needs the symmetric search (plan.symmetric)")
        a, p, score, grid = self._estimate(plan, True)
        assert grid is not None
        return a, p, score, grid

    def _estimate(self, plan: SearchPlan, grid: bool) -> tuple[int, int, float, np.ndarray | None]:
        o = self._owner
        if not isinstance(o, NativeWarp):
            raise ValueError("estimate: needs a stack of a NativeWarp (a NativeCompass has no template)")
        a, p, score, g = self._raw.estimate(*o._plan_args(plan), grid)
        return int(a), int(p), float(score), None if g is None else np.asarray(g, np.float64)

    def scores(self, pairs: np.ndarray) -> np.ndarray:
        """float64 ``[n]`` scores of int ``[n, 2]`` ``(alpha_col, psi_col)`` pairs (mod w)."""
        o = self._owner
        if not isinstance(o, NativeWarp):
            raise ValueError("scores: needs a stack of a NativeWarp (a NativeCompass has no template)")
        pr = check_pairs(pairs, o.width).astype(np.int32)
        return np.asarray(self._raw.scores(pr), np.float64) / self._norm


class _KernelBase:
    """Shared parts of the two backends (tables, validation, ISA, stacks, compass batches)."""

    _kernel: object
    name = "native"

    def __init__(self, fmt_or_elevations, width, channels, scales: ScaleSet, distance: str) -> None:
        elev, self.width, self.channels = _geometry(fmt_or_elevations, width, channels)
        self.height = int(elev.size)
        self.scales = scales
        self.distance = distance
        self._code = _distance_code(distance)
        tables = magnification_tables(elev, scales)
        self._tables = (
            np.ascontiguousarray(tables.side, dtype=np.int8),
            np.ascontiguousarray(tables.row0, dtype=np.int32),
            np.ascontiguousarray(tables.frac, dtype=np.float32),
        )
        self._check = ImageChecker(self.height, self.width, self.channels)

    @property
    def isa(self) -> str:
        """ISA the kernel runs on: ``"avx512"``, ``"avx2"`` or ``"scalar"``."""
        return str(self._kernel.isa)

    @property
    def qscale(self) -> float:
        """Quantisation scale: plane value ``q = trunc(D * qscale + 0.5)`` with ``D`` the channel sum."""
        return float(self._kernel.qscale)

    def stack(self, snapshot: np.ndarray, current: np.ndarray) -> NativeStack:
        """A new stack of one pair (float32 ``[h, w]`` or ``[h, w, c]``, finite)."""
        s = self._check.image("snapshot", snapshot)
        c = self._check.image("current", current)
        return NativeStack(self._kernel.stack(s, c), self)

    def _batch_args(self, query: np.ndarray, maps: np.ndarray, threads: int) -> tuple[np.ndarray, np.ndarray]:
        q = self._check.image("query", query)
        m = self._check.batch("maps", maps)
        check_threads(threads)
        return q, m

    def compass_batch(
        self, query: np.ndarray, maps: np.ndarray, query_is_snapshot: bool = True, threads: int = 0
    ) -> BatchResult:
        """Visual Compass of one query against N maps (float32 ``[N, h, w(, c)]``), ``threads`` workers
        (0 = hardware concurrency)."""
        q, m = self._batch_args(query, maps, threads)
        p, d = self._kernel.compass_batch(q, m, bool(query_is_snapshot), int(threads))
        return BatchResult(np.asarray(p, np.int64), np.asarray(d, np.float64) / self.channels)


class NativeWarp(_KernelBase):
    """MinWarping on the native kernel.

    Args:
        fmt_or_elevations: the images' format, or float ``[h]`` row elevations in radians (decreasing);
            pass the format of the images given to :meth:`stack` (e.g. edge-filtered).
        width, channels: image width ``w`` and channels ``c`` (default: from the format; c = 1).
        scales: scale factors of the stack (default :func:`minwarping_scales`, 9 planes).
        template: search template for ``width`` (default :func:`build_template` with ``scales``).
        n_alpha, n_psi: search steps (divisors of ``w``).
        distance: ``"nsad"``, ``"nsada"`` or ``"mean"``.
        isa: force ``"avx512"``, ``"avx2"`` or ``"scalar"`` (default: best available).
    """

    def __init__(
        self,
        fmt_or_elevations: PanoramaFormat | Sequence[float] | np.ndarray,
        width: int | None = None,
        channels: int | None = None,
        scales: ScaleSet | None = None,
        template: Template | None = None,
        n_alpha: int = 96,
        n_psi: int = 96,
        distance: str = "nsad",
        isa: str | None = None,
    ) -> None:
        super().__init__(fmt_or_elevations, width, channels, scales or minwarping_scales(), distance)
        _check_steps(self.width, n_alpha, n_psi)
        self.n_alpha, self.n_psi = int(n_alpha), int(n_psi)
        if template is None:
            template = build_template(self.width, self.scales)
        if template.width != self.width:
            raise ValueError(
                f"template: expected a template of width {self.width}, got width {template.width}"
            )
        if template.n_entries and (template.plane.min() < 0 or template.plane.max() >= self.scales.n_planes):
            raise ValueError(f"template: plane indices must lie in [0, {self.scales.n_planes - 1}]")
        self.template = template
        side, row0, frac = self._tables
        self._kernel = _native.WarpKernel(
            self.height, self.width, self.channels, side, row0, frac,
            np.ascontiguousarray(template.offsets, dtype=np.int32),
            np.ascontiguousarray(template.shift, dtype=np.int32),
            np.ascontiguousarray(template.plane, dtype=np.int32),
            self.n_alpha, self.n_psi, self._code, _isa_arg(isa),
        )  # fmt: skip

    def search_batch(
        self,
        query: np.ndarray,
        maps: np.ndarray,
        query_is_snapshot: bool = True,
        keep_psi: int | None = None,
        threads: int = 0,
    ) -> BatchResult:
        """Search one query against N map images (float32 ``[N, h, w(, c)]``) in one call.

        ``threads``: worker threads (0 = hardware concurrency), one scratch each.
        """
        q, m = self._batch_args(query, maps, threads)
        keep = check_keep(keep_psi, self.n_psi)
        a, p, d = self._kernel.search_batch(q, m, bool(query_is_snapshot), keep, int(threads))
        return BatchResult(
            np.asarray(p, np.int64), np.asarray(d, np.float64) / self.channels, np.asarray(a, np.int64)
        )


    @property
    def mirrored(self) -> bool:
        """Whether the planes are inversion-symmetric (stacks are swappable; symmetric plans run natively)."""
        return bool(self._kernel.mirrored)

    def _plan_args(self, plan: SearchPlan) -> tuple:
        if plan.symmetric and not self.mirrored:
            raise ValueError("plan: the symmetric search needs inversion-symmetric scale planes")
        cells = self.n_alpha * self.n_psi
        swap = np.ascontiguousarray(plan.swap_index, dtype=np.int32).reshape(-1)
        if plan.symmetric and (swap.size != cells or swap.min() < 0 or swap.max() >= cells):
            raise ValueError(f"plan.swap_index: expected {cells} indices in [0, {cells}), got {swap.size}")
        normals = np.ascontiguousarray(plan.normals, dtype=np.float64).reshape(-1)
        if normals.size % 2 or not np.all(np.isfinite(normals)):
            raise ValueError(f"plan.normals: expected 2 * n finite draws, got {normals.size}")
        keep = check_keep(plan.keep_psi, self.n_psi)
        return keep, bool(plan.symmetric), swap, normals, float(plan.fine_std)

    def estimate_batch(
        self, query: np.ndarray, maps: np.ndarray, query_is_snapshot: bool, plan: SearchPlan, threads: int = 0
    ) -> BatchResult:
        """:meth:`NativeStack.estimate` of one query against N maps (float32 ``[N, h, w(, c)]``) on
        ``threads`` workers (0 = all cores). ``distance`` is ``score / w`` (``/ 2w`` when symmetric).
        Memory: one scratch per thread (two with the symmetric search, about 3.5 MB each) and the
        query's quantised variants, whatever N."""
        q, m = self._batch_args(query, maps, threads)
        args = self._plan_args(plan)
        a, p, score = self._kernel.estimate_batch(q, m, bool(query_is_snapshot), *args, int(threads))
        dist = np.asarray(score, np.float64) / (self.width * (2 if plan.symmetric else 1))
        return BatchResult(np.asarray(p, np.int64), dist, np.asarray(a, np.int64))


class NativeCompass(_KernelBase):
    """Visual Compass on the native kernel (arguments as :class:`NativeWarp`; 7 planes by default)."""

    def __init__(
        self,
        fmt_or_elevations: PanoramaFormat | Sequence[float] | np.ndarray,
        width: int | None = None,
        channels: int | None = None,
        scales: ScaleSet | None = None,
        distance: str = "nsad",
        isa: str | None = None,
    ) -> None:
        super().__init__(fmt_or_elevations, width, channels, scales or compass_scales(), distance)
        side, row0, frac = self._tables
        self._kernel = _native.CompassKernel(
            self.height, self.width, self.channels, side, row0, frac, self._code, _isa_arg(isa)
        )

    def search_batch(
        self,
        query: np.ndarray,
        maps: np.ndarray,
        query_is_snapshot: bool = True,
        keep_psi: int | None = None,
        threads: int = 0,
    ) -> BatchResult:
        """Not available: a compass kernel has no template (use :class:`NativeWarp`)."""
        raise ValueError("search_batch: needs a NativeWarp (a NativeCompass has no template)")


def make_backend(setup: BackendSetup) -> NativeWarp | NativeCompass:
    """The registry's factory: :class:`NativeWarp` with a template, :class:`NativeCompass` without."""
    elev = setup.elevations
    if setup.template is None:
        return NativeCompass(elev, setup.width, setup.channels, setup.scales, setup.distance)
    return NativeWarp(
        elev, setup.width, setup.channels, setup.scales, setup.template, setup.n_alpha, setup.n_psi,
        setup.distance,
    )  # fmt: skip
