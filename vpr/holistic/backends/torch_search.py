"""Batched, differentiable torch backend: the MinWarping search over a scale-plane stack.

``score(alpha_col, psi_col) = sum_i min_{e in T[(i - alpha_col) mod w]}
stack[plane[e], i, (i + shift[e] - psi_col) mod w]`` (DESIGN.md "Holistic methods").

How it is computed: the stack is sheared once, ``Q[b, k, i, delta] = stack[b, k, i, (i + delta) mod
w]``, so that a template entry of column offset ``x`` reads ``Q[plane[e], (x + alpha_col) mod w,
(shift[e] - psi_col) mod w]``. The entries of a column offset form runs of consecutive shifts on one
plane; for the hard min a run is the min of two power-of-two windows of sliding minima (a sparse
table of ``Q`` along its last axis), so a column offset reads ~11 window entries instead of ~60
(w = 288).

- Grid steps dividing ``w`` with psi shared by the batch (the usual search; :func:`_grid_hard`,
  :class:`_SoftGridMin`): the sliding minima are built in a grid layout (rows split by
  ``alpha_col`` residue, columns by ``psi_col`` residue, twice round the circle), in which every
  entry's ``[n_alpha x n_psi]`` block is one window of a flat bank. The entries are dealt into
  slots (slot ``s`` = the ``s``-th entry of every column offset that has one, offsets sorted by
  entry count, so a slot is a prefix); per slot one ``index_select`` copies the blocks of all its
  offsets and one ``minimum`` folds them in (about 25 slots instead of ~3000 small operations).
  The per-offset minima are then rotated back by their offset and summed along a strided
  diagonal. The soft min runs the slots over the raw entries: a hard-min pass for the stabiliser,
  then ``sum exp``. Large buffers are reused between calls of a thread.
- The hard-min grid of a CPU float32 stack (training and the backend on the CPU;
  :class:`_NativeTemplateMin`): the native float kernel ``vpr._native.grid_min_scores`` reads the
  unsheared stack row by row, builds that row's sliding minima in a cache-sized buffer and adds
  each grid row's min over its column offset's windows (vectors along psi); its backward asks
  ``grid_winners`` for the winning entry of every column offset of the cells that carry a
  gradient. ``PANONAV_TORCH_NATIVE=0`` (or an unbuilt extension) selects the eager slot gathers,
  which compute the same values up to float32 summation order.
- The soft-min grid of a CPU float32 stack (:class:`_NativeSoftGridMin`): the native
  ``grid_softmin_scores`` walks the stack rows the same way with sliding *sums* of
  ``exp((M_i - v) / T)`` (``M_i`` the row's smallest value) over disjoint power-of-two windows that
  hold every raw entry once (``_native_csr(template, "sum")``), and adds ``M_i - T ln S`` per
  column offset; ``grid_softmin_grad`` runs the window sums backwards. Other stacks take
  :class:`_SoftGridMin`.
- Other grids and arbitrary pairs (the fine search; :func:`_pairs_hard`): column offsets sorted by
  their number of entries and grouped into chunks; one flat gather of ``[X x E x hypotheses]``
  window entries per chunk (the indices computed once when the batch shares the pairs), padded
  entries pointing at an extra all-``+inf`` plane. Empty template columns contribute 0 (as in the
  numpy reference). On a CPU float32 stack the native ``pair_min_scores`` scores the pairs
  instead: per stack row it builds that row's sliding minima (sheared layout) and adds every
  pair's min over its column offset's windows (:class:`_NativeTemplateMin`, the same backward).

Backward (custom autograd functions, memory ~ one chunk): the hard min recomputes each chunk's
winning entry and scatters the gradient to it (the subgradient of the min; ties go to one entry);
when only a few hypotheses carry a gradient (the usual ``score`` of the best cell, the best
fine-search pair), only those are recomputed. The soft min recomputes each slot's (chunk's)
softmax weights and scatters ``weights * grad``.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import numpy as np
import torch
from torch import Tensor

from vpr.holistic.backends.torch_planes import (
    Temperature,
    cached,
    check_stack,
    compass_sums,
    native_enabled,
    shear,
    softmin,
    temperatures,
)
from vpr.holistic.template import Template

__all__ = ["search", "scores_at", "scores_around", "soft_argmin_pose", "hypothesis_columns"]

_CHUNK_ELEMENTS = 1 << 23  # gathered values per chunk (32 MB in float32)


@dataclass(frozen=True)
class _Chunk:
    """Column offsets ``xs`` (int64 ``[X]``) and their padded entries (int64 ``[X x E]``): ``bank``
    (plane of the bank read; padding = the last, all-``+inf`` plane) and ``shift`` (columns)."""

    xs: Tensor
    bank: Tensor
    shift: Tensor


@dataclass(frozen=True)
class _Windows:
    """The template as min-windows: per column offset, runs of consecutive shifts on one plane.

    A run ``[y0, y1]`` on plane ``k`` is the min of two windows of length ``2^j <= y1 - y0 + 1``
    starting at ``y0`` and ``y1 - 2^j + 1`` (one if the length is a power of two), read from the
    sliding-min level ``j`` of plane ``k``. ``levels``: int64 ``[N x 2]`` of ``(j, k)`` per bank plane;
    ``bank``, ``shift``: per column offset, int64 arrays of the window entries.
    """

    levels: np.ndarray
    bank: list[np.ndarray]
    shift: list[np.ndarray]


def _runs(template: Template) -> list[list[tuple[int, int, int]]]:
    """Per column offset, its entries as runs ``(plane, y0, y1)`` of consecutive shifts ``y0..y1``
    on one plane, in entry order (every raw entry in exactly one run)."""

    def build() -> list[list[tuple[int, int, int]]]:
        out = []
        for x in range(template.width):
            sh, pl = (np.asarray(v, dtype=np.int64) for v in template.entries(x))
            runs = []
            i = 0
            while i < sh.size:
                j = i
                while j + 1 < sh.size and pl[j + 1] == pl[i] and abs(sh[j + 1] - sh[j]) == 1:
                    j += 1
                runs.append((int(pl[i]), int(min(sh[i], sh[j])), int(max(sh[i], sh[j]))))
                i = j + 1
            out.append(runs)
        return out

    return cached(template, ("runs",), build)


def _windows(template: Template) -> _Windows:
    def build() -> _Windows:
        keys: dict[tuple[int, int], int] = {}
        banks, shifts = [], []
        for runs in _runs(template):
            ents: list[tuple[int, int]] = []
            for k, y0, y1 in runs:
                lev = int(np.log2(y1 - y0 + 1))
                n = keys.setdefault((lev, k), len(keys))
                ents.append((n, y0))
                if y1 - y0 + 1 != 1 << lev:
                    ents.append((n, y1 - (1 << lev) + 1))
            banks.append(np.array([e[0] for e in ents], dtype=np.int64))
            shifts.append(np.array([e[1] for e in ents], dtype=np.int64))
        levels = np.array(sorted(keys, key=keys.get), dtype=np.int64).reshape(-1, 2)
        return _Windows(levels, banks, shifts)

    return cached(template, ("windows",), build)


def _chunks(template: Template, windowed: bool, entries_per_chunk: int, device: torch.device) -> list[_Chunk]:
    """Column offsets sorted by entry count, grouped into chunks of ~``entries_per_chunk`` entries."""

    def build() -> list[_Chunk]:
        if windowed:
            win = _windows(template)
            banks, shifts, pad = win.bank, win.shift, len(win.levels)
        else:
            banks = [np.asarray(template.entries(x)[1], dtype=np.int64) for x in range(template.width)]
            shifts = [np.asarray(template.entries(x)[0], dtype=np.int64) for x in range(template.width)]
            pad = int(np.max(template.plane)) + 1 if template.n_entries else 0
        counts = np.array([b.size for b in banks])
        groups: list[list[int]] = [[]]
        for x in np.argsort(counts, kind="stable"):
            if counts[x] == 0:
                continue  # an empty template column contributes 0 (as in the numpy reference)
            if groups[-1] and (len(groups[-1]) + 1) * max(int(counts[x]), 1) > entries_per_chunk:
                groups.append([])
            groups[-1].append(int(x))
        out = []
        for xs in groups:
            e = max(1, int(counts[xs].max()))
            bank = np.full((len(xs), e), pad, dtype=np.int64)
            shift = np.zeros((len(xs), e), dtype=np.int64)
            for row, x in enumerate(xs):
                bank[row, : counts[x]] = banks[x]
                shift[row, : counts[x]] = shifts[x]
            out.append(_Chunk(*(torch.as_tensor(v, device=device) for v in (np.array(xs), bank, shift))))
        return out

    return cached(template, ("chunks", windowed, entries_per_chunk, str(device)), build)


def _chunk_size(batch: int, n_hyp: int) -> int:
    """Padded entries per chunk so that one chunk gathers about ``_CHUNK_ELEMENTS`` values (power of 2)."""
    target = max(1, _CHUNK_ELEMENTS // max(1, batch * n_hyp))
    return 1 << int(math.floor(math.log2(target)))


def _levels(q: Tensor, n_levels: int, with_arg: bool) -> tuple[list[Tensor], list[Tensor]]:
    """Sliding minima along the last axis: ``m[j][..., d] = min_{s < 2^j} q[..., (d + s) mod w]``,
    and (``with_arg``) the int16 offsets ``s`` of the first minimum."""
    mins, args = [q], [torch.zeros(q.shape, dtype=torch.int16, device=q.device)] if with_arg else []
    w = q.shape[-1]
    for j in range(n_levels - 1):
        m, s = mins[-1], (1 << j) % w
        if not with_arg:  # two slices instead of a rolled copy
            out = torch.empty_like(m)
            torch.minimum(m[..., : w - s], m[..., s:], out=out[..., : w - s])
            torch.minimum(m[..., w - s :], m[..., :s], out=out[..., w - s :])
            mins.append(out)
            continue
        right = m.roll(-(1 << j), -1)
        mins.append(torch.minimum(m, right))
        if with_arg:
            a = args[-1]
            args.append(torch.where(right < m, a.roll(-(1 << j), -1) + (1 << j), a))
    return mins, args


class _Hyp:
    """Hypotheses in columns: a ``grid`` of ``alpha`` int64 ``[Ha]`` x ``psi`` int64 ``[Bp x Hp]``
    (``Bp`` 1 or B), or ``H`` pairs of ``alpha`` ``[Ba x H]`` and ``psi`` ``[Bp x H]`` (``Ba``, ``Bp``
    1 or B). ``fast``: grid steps divide ``w`` and psi is shared, so every entry's ``[Ha x Hp]`` block
    is a window of a rearranged bank (see :func:`_blocks`, :func:`_grid_bank`)."""

    def __init__(self, alpha: Tensor, psi: Tensor, grid: bool, w: int):
        self.alpha, self.psi, self.grid, self.w = alpha, psi, grid, w
        self.shape = (alpha.numel(), psi.shape[1]) if grid else (alpha.shape[-1],)
        na, npsi = alpha.shape[-1], psi.shape[1]
        self.fast = grid and psi.shape[0] == 1 and w % na == 0 and w % npsi == 0
        if self.fast:
            sa, sp = w // na, w // npsi
            self.fast = bool(
                torch.equal(alpha, torch.arange(na, device=alpha.device) * sa)
                and torch.equal(psi[0], torch.arange(npsi, device=psi.device) * sp)
            )

    def unperm(self, t: Tensor) -> Tensor:
        """Put the last axis of a fast-path result (``[..., p~]``, ``p~ = -p mod n_psi``) in p order."""
        if not self.fast:
            return t
        n = self.shape[1]
        return t.index_select(-1, (-torch.arange(n, device=t.device)) % n)

    def rows(self, xs: Tensor) -> Tensor:
        """Stack rows ``(x + alpha) mod w``: ``[X x Ha x 1]`` (grid) or ``[Ba x X x H]``."""
        if self.grid:
            return ((xs[:, None] + self.alpha[None, :]) % self.w)[:, :, None]
        return (xs[None, :, None] + self.alpha[:, None, :]) % self.w

    def entry_rows(self, xs: Tensor) -> Tensor:
        """:meth:`rows` with an entry axis: ``[X x 1 x Ha x 1]`` (grid) or ``[Ba x X x 1 x H]``."""
        return self.rows(xs)[:, None] if self.grid else self.rows(xs)[:, :, None]

    def cols(self, shift: Tensor) -> Tensor:
        """Sheared columns ``shift - psi`` (not yet mod ``w``) for shifts ``[B' x X x E']``:
        ``[B x X x E' x 1 x Hp]`` (grid) or ``[B x X x E' x H]``."""
        psi = self.psi[:, None, None, None, :] if self.grid else self.psi[:, None, None, :]
        return (shift[..., None, None] if self.grid else shift[..., None]) - psi


def _blocks(bank: Tensor, hyp: _Hyp) -> Tensor:
    """Rearrange ``[B x N x w x w]`` into a view whose element ``[b, n, x % sa, y % sp, x // sa,
    y // sp]`` is the ``[n_alpha x n_psi]`` block of entry ``(n, shift y)`` at column offset ``x``,
    its psi axis in the order of :meth:`_Hyp.unperm` (``p~ = -p mod n_psi``)."""
    b, n, w, _ = bank.shape
    na, npsi = hyp.shape
    z = bank.view(b, n, na, w // na, npsi, w // npsi).permute(0, 1, 3, 5, 2, 4).repeat(1, 1, 1, 1, 2, 2)
    return z.unfold(4, na, 1).unfold(5, npsi, 1)  # [B, N, sa, sp, na + 1, npsi + 1, na, npsi]


def _gather(bank: Tensor, blocks: Tensor | None, ch: _Chunk, hyp: _Hyp) -> Tensor:
    """Values ``[B x X x E x hypotheses]`` of one chunk's entries (psi axis as :meth:`_Hyp.unperm`)."""
    if blocks is not None:
        w = hyp.w
        sa, sp = w // hyp.shape[0], w // hyp.shape[1]
        y = ch.shift % w
        xs = ch.xs[:, None]
        return blocks[:, ch.bank, xs % sa, y % sp, xs // sa, y // sp]
    extra = [1] * len(hyp.shape)
    bidx = torch.arange(bank.shape[0], device=bank.device).view(-1, 1, 1, *extra)
    return bank[
        bidx, ch.bank.view(*ch.bank.shape, *extra), hyp.entry_rows(ch.xs), hyp.cols(ch.shift[None]) % hyp.w
    ]


def _window_bank(q: Tensor, win: _Windows, with_arg: bool) -> tuple[Tensor, Tensor | None]:
    """``[B x (N+1) x w x w]``: the sliding-min levels the windows read, plus the ``+inf`` plane;
    and (``with_arg``) all levels' argmin offsets ``[L x B x K x w x w]``."""
    n_levels = int(win.levels[:, 0].max()) + 1 if len(win.levels) else 1
    mins, args = _levels(q, n_levels, with_arg)
    planes = [mins[j][:, k] for j, k in win.levels.tolist()]
    planes.append(torch.full_like(q[:, 0], math.inf))
    return torch.stack(planes, 1), (torch.stack(args) if with_arg else None)


@dataclass(frozen=True)
class _GridPlan:
    """Entries of every column offset laid out for the fast grid path (steps ``sa = w // n_alpha``,
    ``sp = w // n_psi``; see :func:`_grid_bank`).

    Attributes:
        planes: int64 ``[P]``, the stack planes the entries read, highest level needed first.
        per_level: ``per_level[j]``: how many of ``planes`` (a prefix) need sliding level ``j``;
            the bank holds level ``j`` of those at channels ``sum(per_level[:j]) + [0, per_level[j])``.
        u: int64 ``[X]``, ``x // sa`` of the column offsets with entries, most entries first.
        perm: int64 ``[w]``: for each column offset ``x``, its row in that order (``X`` for an
            offset without entries: a row of zeros appended to the per-offset minima).
        slots: per slot ``s``: the number ``X_s`` of those offsets with more than ``s`` entries (a
            prefix) and int64 ``[X_s]`` offsets of their ``s``-th entry's ``[n_alpha x n_psi]`` block
            in the flattened bank of one pair.
        width: bank columns ``V`` per row (``2 n_psi - 1``).
    """

    planes: np.ndarray
    per_level: list[int]
    u: Tensor
    perm: Tensor
    slots: list[tuple[int, Tensor]]
    width: int


def _grid_plan(template: Template, na: int, npsi: int, windowed: bool, device: torch.device) -> _GridPlan:
    """The plan of ``template``'s window entries (``windowed``) or raw entries on an ``na x npsi`` grid."""

    def build() -> _GridPlan:
        w = template.width
        sa, sp = w // na, w // npsi
        if windowed:
            win = _windows(template)
            keys, banks, shifts = win.levels.reshape(-1, 2), win.bank, win.shift
        else:
            used = np.unique(template.plane).astype(np.int64)
            keys = np.stack([np.zeros_like(used), used], 1)
            pos = np.zeros(int(used.max()) + 1 if used.size else 1, dtype=np.int64)
            pos[used] = np.arange(used.size)
            banks = [pos[np.asarray(template.entries(x)[1], dtype=np.int64)] for x in range(w)]
            shifts = [np.asarray(template.entries(x)[0], dtype=np.int64) for x in range(w)]
        top: dict[int, int] = {}  # highest level each plane needs
        for j, k in keys.tolist():
            top[k] = max(top.get(k, -1), j)
        planes = np.array(sorted(top, key=lambda k: (-top[k], k)), dtype=np.int64)
        n_levels = max(top.values()) + 1 if top else 0
        per_level = [int(sum(t >= j for t in top.values())) for j in range(n_levels)]
        first = np.cumsum([0, *per_level])
        where = {int(k): i for i, k in enumerate(planes)}
        rank = np.array([first[j] + where[k] for j, k in keys.tolist()], dtype=np.int64)
        counts = np.array([bk.size for bk in banks])
        order = np.argsort(-counts, kind="stable")
        order = order[counts[order] > 0]  # an empty template column contributes 0
        v_width = 2 * npsi - 1
        block = na * v_width  # values per (channel, r_a, r_p) in the bank
        n_slots = int(counts.max()) if order.size else 0
        slots = []
        for i in range(n_slots):
            xs = order[counts[order] > i]
            n = rank[np.array([banks[x][i] for x in xs], dtype=np.int64)]
            y = np.array([shifts[x][i] for x in xs], dtype=np.int64) % w
            chan = (n * sa + xs % sa) * sp + y % sp
            slots.append((int(xs.size), torch.as_tensor(chan * block + y // sp, device=device)))
        u = torch.as_tensor(order // sa, device=device)
        perm = np.full(w, order.size, dtype=np.int64)
        perm[order] = np.arange(order.size)
        return _GridPlan(planes, per_level, u, torch.as_tensor(perm, device=device), slots, v_width)

    return cached(template, ("grid_plan", na, npsi, windowed, str(device)), build)


_WORKSPACE = threading.local()


def _workspace(name: str, shape: tuple[int, ...], like: Tensor) -> Tensor:
    """An uninitialised buffer reused between calls of this thread (large fresh allocations are
    page-faulted in on every call); never handed out twice under one ``name``."""
    bufs = _WORKSPACE.__dict__.setdefault("bufs", {})
    key = (name, shape, like.dtype, like.device)
    buf = bufs.get(key)
    if buf is None:
        if len(bufs) >= 16:  # shapes keep changing: drop the old buffers rather than accumulate them
            bufs.clear()
        buf = bufs[key] = like.new_empty(shape)
    return buf


def _grid_bank(q: Tensor, plan: _GridPlan, na: int, npsi: int, out: Tensor | None = None) -> Tensor:
    """The bank ``[B x N x sa x sp x n_alpha x V]`` of ``plan``'s channels in grid layout.

    ``bank[b, n, ra, rp, u, v] = m_j[b, k, sa u + ra, (sp v + rp) mod w]`` for channel ``n`` =
    level ``j`` of plane ``k`` (see :class:`_GridPlan`), ``m_j`` the sliding minimum of the sheared
    stack ``q`` over ``2^j`` columns (``m_0 = q``); ``v < V = 2 n_psi - 1`` runs twice round the
    circle, so that every block of :func:`_blocks_view` is a window. The level recursion runs once
    round, in place in the bank: a shift by ``s`` columns moves residue ``rp`` to ``(rp + s) mod sp``
    and ``v`` by ``(rp + s) // sp`` (mod ``n_psi``). ``out``: a buffer of that shape to fill.
    """
    b, _, w, _ = q.shape
    sa, sp = w // na, w // npsi
    n_chan = sum(plan.per_level)
    shape = (b, n_chan, sa, sp, na, plan.width)
    bank = q.new_empty(shape) if out is None else out
    if not n_chan:
        return bank
    planes = torch.as_tensor(plan.planes, device=q.device)
    p0 = plan.per_level[0]
    src = q.index_select(1, planes).view(b, p0, na, sa, npsi, sp).permute(0, 1, 3, 5, 2, 4)
    bank[:, :p0, ..., :npsi] = src
    lo = 0
    for j, n in enumerate(plan.per_level[1:], 1):
        prev, cur = bank[:, lo : lo + n, ..., :npsi], bank[:, lo + plan.per_level[j - 1] :][:, :n, ..., :npsi]
        shift = 1 << (j - 1)
        for rp in range(sp):
            r2, dv = (rp + shift) % sp, ((rp + shift) // sp) % npsi
            a, c = prev[:, :, :, rp], prev[:, :, :, r2]
            torch.minimum(a[..., : npsi - dv], c[..., dv:], out=cur[:, :, :, rp, :, : npsi - dv])
            torch.minimum(a[..., npsi - dv :], c[..., :dv], out=cur[:, :, :, rp, :, npsi - dv :])
        lo += plan.per_level[j - 1]
    bank[..., npsi:] = bank[..., : npsi - 1]
    return bank


def _blocks_view(bank_b: Tensor, na: int, npsi: int, v_width: int) -> Tensor:
    """``[M x n_alpha x n_psi]`` view of one pair's flattened bank: element ``[o, u, t]`` is
    ``flat[o + u V + t]``, so entry offset ``o`` of a plan slot selects its block."""
    flat = bank_b.reshape(-1)
    m = flat.numel() - (na - 1) * v_width - (npsi - 1)
    return flat.as_strided((m, na, npsi), (1, v_width, 1))


def _rotate_sum(h: Tensor, plan: _GridPlan, na: int) -> Tensor:
    """``out[a, t] = sum_x h[x, (x // sa + a) mod na, t]`` for the per-offset minima ``h``
    ``[(X + 1) x n_alpha x n_psi]`` in plan order (last row zeros): rows back in offset order
    ``x = sa u + r``, summed over ``r`` (contiguous), doubled along the alpha axis and summed along
    the diagonal ``(u, u + a)`` (a strided view).
    """
    w, npsi = plan.perm.numel(), h.shape[-1]
    g = h.index_select(0, plan.perm).view(na, w // na, na, npsi).sum(1)  # [u, a', t]
    gd = torch.cat([g, g[:, : na - 1]], 1)  # [na, 2 na - 1, n_psi]
    s0, s1, s2 = gd.stride()
    return gd.as_strided((na, na, npsi), (s0 + s1, s1, s2)).sum(0)


def _grid_hard(q: Tensor, template: Template, na: int, npsi: int) -> Tensor:
    """Hard-min scores ``[B x n_alpha x n_psi~]`` (psi axis as :meth:`_Hyp.unperm`) of the fast grid
    in eager ops: per pair and slot one ``index_select`` of ``[X_s x n_alpha x n_psi]`` window blocks
    and one ``minimum`` (:func:`_grid_hard_eager`). CPU float32 stacks take the native kernel
    instead (:class:`_NativeTemplateMin`)."""
    plan = _grid_plan(template, na, npsi, True, q.device)
    if not plan.slots:
        return q.new_zeros((q.shape[0], na, npsi))
    return torch.cat([_grid_hard_eager(q[i : i + 1], plan, na, npsi) for i in range(q.shape[0])])


def _grid_hard_eager(q: Tensor, plan: _GridPlan, na: int, npsi: int) -> Tensor:
    """:func:`_grid_hard` of one pair ``q`` ``[1 x K x w x w]`` in eager ops: ``[1 x n_alpha x n_psi~]``."""
    x_max, w = plan.slots[0][0], q.shape[-1]
    h, scratch = (_workspace(name, (x_max + 1, na, npsi), q) for name in ("h", "scratch"))
    h[x_max] = 0.0
    bank = _workspace("bank", (1, sum(plan.per_level), w // na, w // npsi, na, plan.width), q)
    # one pair at a time: its bank (tens of MB) stays in cache
    view = _blocks_view(_grid_bank(q, plan, na, npsi, bank), na, npsi, plan.width)
    _slot_min(view, plan, h[:x_max], scratch)
    return _rotate_sum(h, plan, na)[None]


def _slot_min(view: Tensor, plan: _GridPlan, out: Tensor, scratch: Tensor) -> None:
    """``out[x] = min`` over the slots of offset ``x``'s blocks (``out``, ``scratch``: ``[X x n_alpha x
    n_psi]``, reused between pairs so that no large buffer is allocated per slot)."""
    torch.index_select(view, 0, plan.slots[0][1], out=out)
    for n, off in plan.slots[1:]:
        torch.index_select(view, 0, off, out=scratch[:n])
        torch.minimum(out[:n], scratch[:n], out=out[:n])


def _block_positions(off: Tensor, na: int, npsi: int, v_width: int) -> Tensor:
    """int64 ``[X_s x n_alpha x n_psi]``: flat bank positions of the blocks at offsets ``off``."""
    u = torch.arange(na, device=off.device) * v_width
    return off[:, None, None] + u[None, :, None] + torch.arange(npsi, device=off.device)[None, None, :]


class _SoftGridMin(torch.autograd.Function):
    """Soft-min scores ``[B x n_alpha x n_psi~]`` of the fast grid over the raw template entries.

    Input: the raw bank of :func:`_grid_bank` (level 0 only; autograd carries its gradient back to
    the stack). Per column offset and hypothesis: the hard min ``m`` over the entries (one pass of
    slot gathers), then ``m - T log sum exp(-(v - m) / T)`` (a second pass), so every exponent is
    ``<= 0`` and one of them is 0. Backward recomputes each slot's blocks and adds
    ``softmax * grad`` to their bank positions (``scatter_add_``); per pair only the per-offset soft
    minima ``[X x n_alpha x n_psi]`` are kept from the forward.
    """

    @staticmethod
    def forward(ctx, bank: Tensor, plan: _GridPlan, t: float) -> Tensor:
        b, na, npsi = bank.shape[0], bank.shape[4], (plan.width + 1) // 2
        total = bank.new_zeros((b, na, npsi))
        softs = []
        for i in range(b):
            view = _blocks_view(bank[i], na, npsi, plan.width)
            m, scratch = (bank.new_empty((plan.slots[0][0], na, npsi)) for _ in range(2))
            _slot_min(view, plan, m, scratch)
            acc = torch.zeros_like(m)
            for n, off in plan.slots:
                torch.index_select(view, 0, off, out=scratch[:n])
                acc[:n] += torch.exp((m[:n] - scratch[:n]) / t)
            soft = m - t * torch.log(acc)
            softs.append(soft)
            total[i] = _rotate_sum(torch.cat([soft, soft.new_zeros((1, na, npsi))]), plan, na)
        ctx.save_for_backward(bank, torch.stack(softs))
        ctx.plan, ctx.t = plan, t
        return total

    @staticmethod
    def backward(ctx, grad: Tensor):
        bank, softs = ctx.saved_tensors
        plan, t = ctx.plan, ctx.t
        b, na, npsi = bank.shape[0], bank.shape[4], grad.shape[-1]
        rows = (torch.arange(na, device=grad.device)[None, :] - plan.u[:, None]) % na  # [X, na]
        gbank = torch.zeros_like(bank)
        for i in range(b):
            view = _blocks_view(bank[i], na, npsi, plan.width)
            gh = grad[i][rows]  # [X, na, npsi]: the grad of each offset's block cell
            flat = gbank[i].view(-1)
            for n, off in plan.slots:
                wgt = torch.exp((softs[i, :n] - view.index_select(0, off)) / t) * gh[:n]
                flat.scatter_add_(0, _block_positions(off, na, npsi, plan.width).view(-1), wgt.reshape(-1))
        return gbank, None, None


def _grid_soft(q: Tensor, template: Template, na: int, npsi: int, t: float) -> Tensor:
    """Soft-min scores of the fast grid (psi axis as :meth:`_Hyp.unperm`), see :class:`_SoftGridMin`."""
    plan = _grid_plan(template, na, npsi, False, q.device)
    if not plan.slots:
        return q.new_zeros((q.shape[0], na, npsi))
    return _SoftGridMin.apply(_grid_bank(q, plan, na, npsi), plan, t)


def _pairs_hard(q: Tensor, template: Template, hyp: _Hyp) -> Tensor:
    """Hard-min scores ``[B x H]`` of ``H`` pairs (the fine search): per pair of images its window
    bank (:func:`_window_bank`, ``[N + 1 x w x w]``) and, per chunk of column offsets, one flat
    gather of ``[X x E x H]`` window entries, a min over entries and a sum over offsets. Pairs
    shared by the batch compute their gather indices once."""
    b, w = q.shape[0], hyp.w
    win = _windows(template)
    total = q.new_zeros((b, hyp.shape[0]))
    chunks = _chunks(template, True, _chunk_size(1, hyp.shape[0]), q.device)
    shared = hyp.alpha.shape[0] == 1 and hyp.psi.shape[0] == 1
    indices: dict[int, Tensor] = {}
    for i in range(b):
        flat = _window_bank(q[i : i + 1], win, False)[0].reshape(-1)
        alpha = hyp.alpha[min(i, hyp.alpha.shape[0] - 1)]
        psi = hyp.psi[min(i, hyp.psi.shape[0] - 1)]
        for c, ch in enumerate(chunks):
            idx = indices.get(c)
            if idx is None:
                row = (ch.xs[:, None] + alpha[None, :]) % w  # [X, H]
                col = (ch.shift[:, :, None] - psi[None, None, :]) % w  # [X, E, H]
                idx = (ch.bank[:, :, None] * w + row[:, None, :]) * w + col
                if shared:
                    indices[c] = idx
            total[i] += flat[idx].amin(1).sum(0)
    return total

class _HardTemplateMin(torch.autograd.Function):
    """Sum over column offsets of the min over template entries; gradient to the winning entries.

    Forward reads sliding-window minima (one or two reads per run of entries instead of one per
    entry); backward recomputes each chunk's winners and scatters the gradient to them.
    """

    @staticmethod
    def forward(ctx, q: Tensor, template: Template, hyp: _Hyp) -> Tensor:
        if hyp.fast:
            total = _grid_hard(q, template, *hyp.shape)
        elif not hyp.grid:
            total = _pairs_hard(q, template, hyp)
        else:
            bank, _ = _window_bank(q, _windows(template), False)
            total = q.new_zeros((q.shape[0], *hyp.shape))
            for ch in _chunks(template, True, _chunk_size(q.shape[0], math.prod(hyp.shape)), q.device):
                total += _gather(bank, None, ch, hyp).amin(2).sum(1)
        ctx.save_for_backward(q)
        ctx.template, ctx.hyp = template, hyp
        return hyp.unperm(total)

    @staticmethod
    def backward(ctx, grad: Tensor):
        (q,) = ctx.saved_tensors
        template, hyp = ctx.template, ctx.hyp
        b = q.shape[0]
        flat_grad = grad.reshape(b, -1)
        cells = torch.nonzero(flat_grad.ne(0).any(0))[:, 0]
        if cells.numel() <= _SPARSE_CELLS and (hyp.grid or cells.numel() < hyp.shape[0]):
            # Typical training: only the best cells (the best fine-search pairs) carry a gradient;
            # redo just those as pairs.
            if hyp.grid:
                a_idx, p_idx = cells // hyp.shape[1], cells % hyp.shape[1]
                sub = _Hyp(hyp.alpha[a_idx][None], hyp.psi[:, p_idx], False, hyp.w)
            else:
                sub = _Hyp(hyp.alpha[:, cells], hyp.psi[:, cells], False, hyp.w)
            return _winner_grad_raw(q, template, sub, flat_grad[:, cells]), None, None
        return _winner_grad(q, template, hyp, grad), None, None


_SPARSE_CELLS = 512  # grid cells with a gradient up to which backward re-evaluates only those


def _winner_grad_raw(q: Tensor, template: Template, hyp: _Hyp, grad: Tensor) -> Tensor:
    """As :func:`_winner_grad` for a few hypotheses: reads the raw template entries, no window levels."""
    b, k, w, _ = q.shape
    bank, _, chunks = _raw_bank(q, template, hyp)
    n_pad = bank.shape[1] - 1
    gq = grad.new_zeros((b, k * w * w))
    extra = [1] * len(hyp.shape)
    for ch in chunks:
        arg = _gather(bank, None, ch, hyp).min(2).indices  # [B, X, *hyp]
        xr = torch.arange(ch.xs.numel(), device=q.device).view(1, -1, *extra)
        n_sel, y_sel = ch.bank[xr, arg], ch.shift[xr, arg]
        row = hyp.rows(ch.xs)  # [Ba, X, H]
        col = (y_sel - (hyp.psi[:, None, None, :] if hyp.grid else hyp.psi[:, None, :])) % w
        flat = (n_sel.clamp(max=k - 1) * w + row) * w + col
        src = torch.where(n_sel < n_pad, grad[:, None], 0.0).expand(flat.shape)
        gq.scatter_add_(1, flat.reshape(b, -1), src.reshape(b, -1))
    return gq.view(b, k, w, w)


def _winner_grad(q: Tensor, template: Template, hyp: _Hyp, grad: Tensor) -> Tensor:
    """Gradient ``[B x K x w x w]`` w.r.t. the sheared stack: ``grad`` ``[B x hypotheses]`` scattered
    to the winning entry of every ``(column offset, hypothesis)``."""
    b, k, w, _ = q.shape
    win = _windows(template)
    bank, args = _window_bank(q, win, True)
    blocks = _blocks(bank, hyp) if hyp.fast else None
    lev = torch.as_tensor(np.vstack([win.levels, [[0, 0]]]), device=q.device)  # pad -> level 0, plane 0
    n_pad = len(win.levels)
    gq = grad.new_zeros((b, k * w * w))
    extra = [1] * len(hyp.shape)
    bidx = torch.arange(b, device=q.device).view(-1, 1, *extra)
    for ch in _chunks(template, True, _chunk_size(b, math.prod(hyp.shape)), q.device):
        arg = hyp.unperm(_gather(bank, blocks, ch, hyp).min(2).indices)  # [B, X, *hyp]
        xr = torch.arange(ch.xs.numel(), device=q.device).view(1, -1, *extra)
        n_sel, y_sel = ch.bank[xr, arg], ch.shift[xr, arg]
        j_sel, k_sel = lev[n_sel, 0], lev[n_sel, 1]
        row = hyp.rows(ch.xs)[None]
        d0 = (y_sel - (hyp.psi[:, None, None, :] if hyp.grid else hyp.psi[:, None, :])) % w
        col = (d0 + args[j_sel, bidx, k_sel, row, d0].long()) % w
        flat = (k_sel * w + row) * w + col
        src = torch.where(n_sel < n_pad, grad[:, None], 0.0).expand(flat.shape)
        gq.scatter_add_(1, flat.reshape(b, -1), src.reshape(b, -1))
    return gq.view(b, k, w, w)


class _SoftTemplateMin(torch.autograd.Function):
    """Sum over column offsets of ``-T * logsumexp(-v / T)`` over template entries.

    Backward recomputes each chunk and scatters ``softmax(-v / T) * grad`` to every entry, so no
    ``[B x E x hypotheses]`` tensor outlives its chunk.
    """

    @staticmethod
    def forward(ctx, q: Tensor, template: Template, hyp: _Hyp, t: float) -> Tensor:
        bank, blocks, chunks = _raw_bank(q, template, hyp)
        total = q.new_zeros((q.shape[0], *hyp.shape))
        for ch in chunks:
            total += softmin(_gather(bank, blocks, ch, hyp), t, 2).sum(1)
        ctx.save_for_backward(q)
        ctx.template, ctx.hyp, ctx.t = template, hyp, t
        return hyp.unperm(total)

    @staticmethod
    def backward(ctx, grad: Tensor):
        (q,) = ctx.saved_tensors
        hyp, t = ctx.hyp, ctx.t
        b, k, w, _ = q.shape
        bank, blocks, chunks = _raw_bank(q, ctx.template, hyp)
        g = hyp.unperm(grad)  # the fast path's psi order is an involution of p
        psi = hyp.unperm(hyp.psi)
        extra = [1] * len(hyp.shape)
        gq = grad.new_zeros((b, k * w * w))
        for ch in chunks:
            v = _gather(bank, blocks, ch, hyp)  # [B, X, E, *hyp]
            m = softmin(v, t, 2).unsqueeze(2)
            src = torch.exp((m - v) / t) * g[:, None, None]
            plane = ch.bank.clamp(max=k - 1).view(*ch.bank.shape, *extra)
            shift = ch.shift[None].view(1, *ch.shift.shape, *([1] * len(extra)))
            col = (shift - (psi[:, None, None, None, :] if hyp.grid else psi[:, None, None, :])) % w
            flat = ((plane * w + hyp.entry_rows(ch.xs)) * w + col).expand(src.shape)
            gq.scatter_add_(1, flat.reshape(b, -1), src.reshape(b, -1))
        return gq.view(b, k, w, w), None, None, None


def _raw_bank(q: Tensor, template: Template, hyp: _Hyp) -> tuple[Tensor, Tensor | None, list[_Chunk]]:
    """The sheared stack plus the ``+inf`` padding plane, its fast-path blocks and the raw chunks."""
    b, _, w, _ = q.shape
    n_used = int(np.max(template.plane)) + 1 if template.n_entries else 0
    bank = torch.cat([q[:, :n_used], q.new_full((b, 1, w, w), math.inf)], 1)
    blocks = _blocks(bank, hyp) if hyp.fast else None
    return bank, blocks, _chunks(template, False, _chunk_size(b, math.prod(hyp.shape)), q.device)


def _native_csr(template: Template, kind: str) -> tuple[np.ndarray, ...]:
    """int32 CSR of the template for the native kernels: ``offsets [w + 1]`` and per entry ``level``,
    ``plane``, ``shift`` ``[E]``. ``kind``: ``"min"``, the sliding-min windows of :func:`_windows`
    (two overlapping ones per run); ``"sum"``, disjoint sliding-sum windows (each run split by the
    binary digits of its length, longest first); ``"raw"``, the raw entries (level 0)."""

    def build() -> tuple[np.ndarray, ...]:
        w = template.width
        if kind == "min":
            win = _windows(template)
            n = [win.levels[b] for b in win.bank]
            level = [v[:, 0] for v in n]
            plane = [v[:, 1] for v in n]
            shift = list(win.shift)
        elif kind == "sum":
            level, plane, shift = [], [], []
            for runs in _runs(template):
                parts = []  # (level, plane, first shift)
                for k, y0, y1 in runs:
                    y, length = y0, y1 - y0 + 1
                    for j in range(length.bit_length() - 1, -1, -1):
                        if length >> j & 1:
                            parts.append((j, k, y))
                            y += 1 << j
                arr = np.array(parts, np.int64).reshape(-1, 3)
                level.append(arr[:, 0])
                plane.append(arr[:, 1])
                shift.append(arr[:, 2])
        elif kind == "raw":
            shift = [np.asarray(template.entries(x)[0]) for x in range(w)]
            plane = [np.asarray(template.entries(x)[1]) for x in range(w)]
            level = [np.zeros(len(v), np.int64) for v in shift]
        else:
            raise ValueError(f"kind: expected 'min', 'sum' or 'raw', got {kind!r}")
        offsets = np.concatenate([[0], np.cumsum([len(v) for v in shift])]).astype(np.int32)

        def cat(parts: list[np.ndarray]) -> np.ndarray:
            return np.concatenate([np.zeros(0, np.int64), *parts]).astype(np.int32)

        return offsets, cat(level), cat(plane), cat(shift) % w  # shifts may be negative: mod w

    return cached(template, ("native_csr", kind), build)


class _NativeTemplateMin(torch.autograd.Function):
    """Hard-min scores of a CPU float32 stack ``[B x K x w x w]`` by the native float kernels, which
    read the stack itself (no shear): the fast grid (``[B x n_alpha x n_psi]``, natural psi order;
    ``grid_min_scores``) or ``H`` pairs (``[B x H]``, the fine search; ``pair_min_scores``).

    Backward: the native kernel returns, for the hypotheses that carry a gradient (usually the best
    cell or pair only), the stack entry that wins each column offset (the first smallest raw
    template entry: the subgradient of the min); the gradient is scattered to those ``w`` entries
    per hypothesis.
    """

    @staticmethod
    def forward(ctx, stack: Tensor, template: Template, hyp: _Hyp) -> Tensor:
        from vpr import _native  # built: native_enabled() checked it

        s = stack.detach().contiguous()
        offsets, level, plane, shift = _native_csr(template, "min")
        threads = torch.get_num_threads()
        if hyp.grid:
            out = _native.grid_min_scores(s, offsets, level, plane, shift, *hyp.shape, threads)
        else:
            alpha, psi = hyp.alpha, hyp.psi
            if alpha.shape[0] != psi.shape[0]:
                alpha, psi = alpha.expand(s.shape[0], -1), psi.expand(s.shape[0], -1)
            alpha, psi = alpha.contiguous(), psi.contiguous()
            out = _native.pair_min_scores(s, offsets, level, plane, shift, alpha, psi, threads)
        ctx.save_for_backward(s)
        ctx.template, ctx.hyp = template, hyp
        return torch.from_numpy(out)

    @staticmethod
    def backward(ctx, grad: Tensor):
        from vpr import _native

        (s,) = ctx.saved_tensors
        hyp = ctx.hyp
        b, k, w, _ = s.shape
        flat_grad = grad.reshape(b, -1)
        cells = torch.nonzero(flat_grad.ne(0).any(0))[:, 0]
        gs = torch.zeros((b, k * w * w), dtype=s.dtype)
        if cells.numel():
            if hyp.grid:
                na, npsi = hyp.shape
                alpha, psi = ((cells // npsi) * (w // na))[None], ((cells % npsi) * (w // npsi))[None]
            else:
                alpha, psi = hyp.alpha[:, cells], hyp.psi[:, cells]
            alpha, psi = (v.expand(b, -1).contiguous() for v in (alpha, psi))
            offsets, _, plane, shift = _native_csr(ctx.template, "raw")
            idx = torch.from_numpy(_native.grid_winners(s, offsets, plane, shift, alpha, psi))  # [B, H, w]
            src = flat_grad[:, cells, None].expand(idx.shape)
            empty = idx < 0
            if bool(empty.any()):
                idx, src = idx.clamp(min=0), src.masked_fill(empty, 0.0)
            gs.scatter_add_(1, idx.reshape(b, -1), src.reshape(b, -1))
        return gs.view(b, k, w, w), None, None


class _NativeSoftGridMin(torch.autograd.Function):
    """Soft-min scores ``[B x n_alpha x n_psi]`` (natural psi order) of the fast grid of a CPU float32
    stack ``[B x K x w x w]`` by the native ``grid_softmin_scores``: per stack row, sliding sums of
    ``exp`` (stabilised by the row's smallest value) over disjoint windows that hold every raw
    template entry once. Backward: ``grid_softmin_grad`` (the softmax weights of every entry times
    the cell's gradient, through the transposed window sums)."""

    @staticmethod
    def forward(ctx, stack: Tensor, template: Template, hyp: _Hyp, t: float) -> Tensor:
        from vpr import _native  # built: native_enabled() checked it

        s = stack.detach().contiguous()
        offsets, level, plane, shift = _native_csr(template, "sum")
        threads = torch.get_num_threads()
        out = _native.grid_softmin_scores(s, offsets, level, plane, shift, *hyp.shape, t, threads)
        ctx.save_for_backward(s)
        ctx.template, ctx.hyp, ctx.t = template, hyp, t
        return torch.from_numpy(out)

    @staticmethod
    def backward(ctx, grad: Tensor):
        from vpr import _native

        (s,) = ctx.saved_tensors
        offsets, level, plane, shift = _native_csr(ctx.template, "sum")
        g = grad.detach().to(torch.float32).contiguous()
        gs = _native.grid_softmin_grad(s, offsets, level, plane, shift, *ctx.hyp.shape, ctx.t, g,
                                       torch.get_num_threads())
        return torch.from_numpy(gs), None, None, None


def _native_search(stack: Tensor, hyp: _Hyp) -> bool:
    """Whether the native float kernels serve these hypotheses: CPU float32, the kernels enabled,
    and the fast grid or pairs (other grids take the eager chunks); :class:`_NativeTemplateMin`
    (hard min) or, for the fast grid, :class:`_NativeSoftGridMin` (soft min over the entries)."""
    native = (hyp.fast or not hyp.grid) and stack.device.type == "cpu" and stack.dtype == torch.float32
    return native and native_enabled()


def _template_scores(stack: Tensor, template: Template, hyp: _Hyp, t_entries: float | None) -> Tensor:
    """Scores ``[B x Ha x Hp]`` (grid) or ``[B x H]`` (pairs) of hypotheses in columns."""
    b, k, w, _ = stack.shape
    if template.width != w:
        raise ValueError(f"template: built for width {template.width}, the stack has width {w}")
    if template.n_entries and int(np.max(template.plane)) >= k:
        raise ValueError(f"template: uses plane {int(np.max(template.plane))}, the stack has {k} planes")
    if t_entries is None and _native_search(stack, hyp):
        return _NativeTemplateMin.apply(stack, template, hyp)
    if t_entries is not None and hyp.fast and _native_search(stack, hyp):
        return _NativeSoftGridMin.apply(stack, template, hyp, t_entries)
    q = shear(stack)
    if t_entries is None:
        return _HardTemplateMin.apply(q, template, hyp)
    if hyp.fast:
        return hyp.unperm(_grid_soft(q, template, *hyp.shape, t_entries))
    return _SoftTemplateMin.apply(q, template, hyp, t_entries)


def hypothesis_columns(n: int, w: int, device: torch.device | None = None) -> Tensor:
    """int64 ``[n]``: the column of each coarse step, ``step * w // n``."""
    return torch.arange(n, device=device) * w // n


def search(
    stack: Tensor,
    template: Template,
    n_alpha: int,
    n_psi: int,
    keep_psi: int | None = None,
    temperature: Temperature = None,
) -> tuple[Tensor, Tensor, Tensor, Tensor]:
    """MinWarping coarse search over the ``n_alpha x n_psi`` hypothesis grid.

    Args:
        stack: float ``[B x K x w x w]`` from ``scale_plane_stack`` (the template's planes).
        template: search template for width ``w`` (``build_template``).
        n_alpha, n_psi: grid steps in ``1..w``; step ``a`` is column ``a * w // n_alpha``.
        keep_psi: compass acceleration: search only the ``keep_psi`` steps of psi with the lowest
            compass sums of ``stack`` (ties: lowest step first; ``round(f * n_psi)`` for a fraction
            ``f``); the other grid cells are ``+inf``. ``None`` = all.
        temperature: ``None`` = hard minima (forward value and its subgradient); ``T`` or
            ``(T_entries, T_grid)``: soft-min over the template entries (on per-column distances)
            and, for ``score``, over the grid (on column sums).

    Returns:
        ``a``, ``p``: int64 ``[B]``, the argmin of ``grid`` (first in row-major order on ties);
        ``score``: ``[B]``, ``grid[a, p]`` (or the grid's soft-min), ``d_min = score / w``;
        ``grid``: ``[B x n_alpha x n_psi]`` column sums (range ``[0, w]``).
    """
    check_stack(stack)
    b, _, w, _ = stack.shape
    for name, n in (("n_alpha", n_alpha), ("n_psi", n_psi)):
        if not isinstance(n, int | np.integer) or not 1 <= n <= w:
            raise ValueError(f"{name}: expected an integer in [1, {w}] (the stack width), got {n!r}")
    if keep_psi is not None and not (isinstance(keep_psi, int | np.integer) and 1 <= keep_psi <= n_psi):
        raise ValueError(f"keep_psi: expected None or an integer in [1, n_psi={n_psi}], got {keep_psi!r}")
    t_entries, t_grid = temperatures(temperature)
    dev = stack.device
    alpha = hypothesis_columns(int(n_alpha), w, dev)
    psi_all = hypothesis_columns(int(n_psi), w, dev)
    if keep_psi is None or keep_psi == n_psi:
        grid = _template_scores(stack, template, _Hyp(alpha, psi_all[None], True, w), t_entries)
    else:
        with torch.no_grad():
            coarse = compass_sums(stack.detach())[:, psi_all]  # [B, n_psi]
            kept = torch.argsort(coarse, dim=1, stable=True)[:, : int(keep_psi)]
        if t_entries is None and w % n_alpha == 0 and w % n_psi == 0:
            # The blocked full grid is cheaper than gathering the kept columns one batch item at a time.
            full = _template_scores(stack, template, _Hyp(alpha, psi_all[None], True, w), None)
            mask = torch.zeros((b, int(n_psi)), dtype=torch.bool, device=dev).scatter_(1, kept, True)
            grid = torch.where(mask[:, None, :], full, math.inf)
        else:
            part = _template_scores(stack, template, _Hyp(alpha, psi_all[kept], True, w), t_entries)
            grid = stack.new_full((b, int(n_alpha), int(n_psi)), math.inf)
            grid = grid.scatter(2, kept[:, None, :].expand(-1, int(n_alpha), -1), part)
    flat = grid.reshape(b, -1)
    best = flat.detach().argmin(1)
    score = flat.gather(1, best[:, None])[:, 0] if t_grid is None else softmin(flat, t_grid, 1)
    return best // n_psi, best % n_psi, score, grid


def scores_at(stack: Tensor, template: Template, pairs: Tensor, temperature: float | None = None) -> Tensor:
    """Scores of arbitrary full-resolution hypotheses (the fine search).

    Args:
        stack: float ``[B x K x w x w]``.
        template: search template for width ``w``.
        pairs: int ``[n x 2]`` of ``(alpha_col, psi_col)`` for every batch item, or ``[B x n x 2]``
            with each item's own ``n`` pairs (e.g. the fine search around each item's optimum);
            taken modulo ``w`` (any device).
        temperature: ``None`` = hard min over template entries, else its soft-min temperature.

    Returns:
        ``[B x n]`` column sums (``d = score / w``), differentiable with respect to ``stack``.
    """
    check_stack(stack)
    b = stack.shape[0]
    ok = isinstance(pairs, Tensor) and not pairs.is_floating_point() and pairs.shape[-1:] == (2,)
    if not ok or not (pairs.ndim == 2 or (pairs.ndim == 3 and pairs.shape[0] == b)):
        got = tuple(pairs.shape) if isinstance(pairs, Tensor) else type(pairs).__name__
        raise ValueError(
            f"pairs: expected an integer tensor [n x 2] or [B={b} x n x 2] of (alpha_col, psi_col), got {got}"
        )
    w = stack.shape[-1]
    p = pairs.to(device=stack.device, dtype=torch.int64) % w
    if p.ndim == 2:
        p = p[None]
    if p.shape[1] == 0:
        return stack.new_zeros((b, 0))
    t_entries, _ = temperatures(temperature)
    return _template_scores(stack, template, _Hyp(p[..., 0], p[..., 1], False, w), t_entries)


def scores_around(stack: Tensor, template: Template, centres: Tensor, offsets: Tensor) -> Tensor:
    """Hard-min scores of ``offsets`` around each batch item's own centre (the fine search of a
    training batch): ``out[b, n] = score_b(centres[b] + offsets[n])`` (modulo ``w``).

    On a CPU float32 stack the native pair kernel scores each item's pairs directly. Elsewhere each
    stack is rolled to its centre (rows by ``-alpha_c``, columns by ``psi_c - alpha_c``: the score
    of an offset of the rolled stack is the score of centre + offset) so that the batch shares one
    set of pairs and the chunked gathers build their indices once.

    Args:
        stack: float ``[B x K x w x w]``.
        template: search template for width ``w``.
        centres: int ``[B x 2]`` of ``(alpha_col, psi_col)`` (e.g. the coarse optimum in columns).
        offsets: int ``[n x 2]`` of ``(d_alpha, d_psi)`` columns.

    Returns:
        ``[B x n]`` column sums, differentiable with respect to ``stack``.
    """
    check_stack(stack)
    b, _, w, _ = stack.shape
    if not (isinstance(centres, Tensor) and centres.shape == (b, 2) and not centres.is_floating_point()):
        got = tuple(centres.shape) if isinstance(centres, Tensor) else type(centres).__name__
        raise ValueError(f"centres: expected an integer tensor [B={b} x 2] (alpha_col, psi_col), got {got}")
    if not (isinstance(offsets, Tensor) and offsets.ndim == 2 and offsets.shape[1] == 2
            and not offsets.is_floating_point()):  # fmt: skip
        got = tuple(offsets.shape) if isinstance(offsets, Tensor) else type(offsets).__name__
        raise ValueError(f"offsets: expected an integer tensor [n x 2] of (d_alpha, d_psi), got {got}")
    c = centres.to(device=stack.device, dtype=torch.int64) % w
    o = offsets.to(device=stack.device, dtype=torch.int64)
    if stack.device.type == "cpu" and stack.dtype == torch.float32 and native_enabled():
        return scores_at(stack, template, c[:, None, :] + o[None])
    return scores_at(_roll_items(stack, c[:, 0], c[:, 1]), template, o % w)


def _roll_items(stack: Tensor, ac: Tensor, pc: Tensor) -> Tensor:
    """``out[b] = stack[b].roll((-ac[b], pc[b] - ac[b]), (1, 2))`` for ``[B x K x w x w]`` and int64
    column shifts ``ac``, ``pc`` ``[B]``, as two gathers (one stack-sized gradient each in the
    backward, where a per-item ``stack[b]`` fills a zero stack per item)."""
    b, k, w, _ = stack.shape
    ar = torch.arange(w, device=stack.device)
    rows = (ar[None, :] + ac[:, None]) % w  # out row i reads row i + ac
    cols = (ar[None, :] - (pc - ac)[:, None]) % w  # out column j reads column j - (pc - ac)
    out = stack.gather(2, rows[:, None, :, None].expand(b, k, w, w))
    return out.gather(3, cols[:, None, None, :].expand(b, k, w, w))


def soft_argmin_pose(grid: Tensor, temperature: float, width: int | None = None) -> tuple[Tensor, Tensor]:
    """Expected hypothesis angles under ``softmax(-grid / T)`` over the whole grid (circular means).

    Args:
        grid: float ``[B x n_alpha x n_psi]`` (from :func:`search`; ``+inf`` cells get weight 0).
        temperature: positive softmax temperature, in the grid's units (column sums).
        width: image width ``w``; step ``a`` is at column ``a * w // n_alpha`` as in the search.
            ``None``: angle ``2*pi*a/n_alpha`` (the same when ``n_alpha`` divides ``w``).

    Returns:
        ``alpha`` in ``[0, 2*pi)`` and ``psi`` in ``[-pi, pi)``, float ``[B]`` radians:
        ``atan2`` of the weighted sums of unit vectors.
    """
    if not isinstance(grid, Tensor) or grid.ndim != 3 or not grid.is_floating_point():
        got = tuple(grid.shape) if isinstance(grid, Tensor) else type(grid).__name__
        raise ValueError(f"grid: expected a float tensor [B x n_alpha x n_psi], got {got}")
    if not isinstance(temperature, int | float) or not math.isfinite(temperature) or temperature <= 0:
        raise ValueError(f"temperature: expected a positive finite float, got {temperature!r}")
    b, n_a, n_p = grid.shape
    weights = torch.softmax(-grid.reshape(b, -1) / float(temperature), 1).view(b, n_a, n_p)

    def angles(n: int) -> Tensor:
        steps = torch.arange(n, device=grid.device)
        if width is not None:
            return 2 * math.pi * (steps * width // n).to(grid.dtype) / width
        return 2 * math.pi * steps.to(grid.dtype) / n

    wa, wp = weights.sum(2), weights.sum(1)
    ang_a, ang_p = angles(n_a), angles(n_p)
    alpha = torch.atan2((wa * ang_a.sin()).sum(1), (wa * ang_a.cos()).sum(1))
    psi = torch.atan2((wp * ang_p.sin()).sum(1), (wp * ang_p.cos()).sum(1))
    alpha = torch.where(alpha < 0, alpha + 2 * math.pi, alpha)
    alpha = torch.where(alpha >= 2 * math.pi, alpha - 2 * math.pi, alpha)
    psi = torch.where(psi >= math.pi, psi - 2 * math.pi, psi)
    return alpha, psi
