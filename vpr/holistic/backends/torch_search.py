"""Batched, differentiable torch backend: the MinWarping search over a scale-plane stack.

``score(alpha_col, psi_col) = sum_i min_{e in T[(i - alpha_col) mod w]}
stack[plane[e], i, (i + shift[e] - psi_col) mod w]`` (DESIGN.md "Holistic methods").

How it is computed: the stack is sheared once, ``Q[b, k, i, delta] = stack[b, k, i, (i + delta) mod
w]``, so that a template entry of column offset ``x`` reads ``Q[plane[e], (x + alpha_col) mod w,
(shift[e] - psi_col) mod w]``. Column offsets are sorted by their number of entries and grouped
into chunks of about 8M gathered values; a chunk gathers ``[B x X x E x hypotheses]`` values with
small broadcast index tensors (``[X x E]`` planes, ``[X x 1 x n_alpha x 1]`` rows, ``[X x E x 1 x
n_psi]`` columns), padded entries pointing at an extra all-``+inf`` plane, takes the min over
entries and adds the partial sums. No index tensor of the full ``[w x E x n_alpha x n_psi]`` size
exists at any time. Empty template columns contribute 0 (as in the numpy reference).

Two accelerations, both exact:

- Hard min: the entries of a column offset form runs of consecutive shifts on one plane; a run is
  the min of two power-of-two windows of sliding minima (a sparse table of ``Q`` along its last
  axis), so a column offset reads ~11 window entries instead of ~60 entries (w = 288).
- Grid steps dividing ``w`` with psi shared by the batch: every entry's ``[n_alpha x n_psi]`` block
  is a window of a rearranged, doubled copy of the bank (an ``unfold`` view), so the gather copies
  blocks instead of computing four indices per element.

Backward (custom autograd functions, memory ~ one chunk): the hard min recomputes each chunk's
winning entry and scatters the gradient to it (the subgradient of the min; ties go to one entry);
when only a few grid cells carry a gradient (the usual ``score`` of the best cell), only those
cells are recomputed. The soft min recomputes each chunk's softmax weights and scatters
``weights * grad``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
from torch import Tensor

from vpr.holistic.backends.torch_planes import (
    Temperature,
    cached,
    check_stack,
    compass_sums,
    shear,
    softmin,
    temperatures,
)
from vpr.holistic.template import Template

__all__ = ["search", "scores_at", "soft_argmin_pose", "hypothesis_columns"]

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


def _windows(template: Template) -> _Windows:
    def build() -> _Windows:
        keys: dict[tuple[int, int], int] = {}
        banks, shifts = [], []
        for x in range(template.width):
            sh, pl = (np.asarray(v, dtype=np.int64) for v in template.entries(x))
            ents: list[tuple[int, int]] = []
            i = 0
            while i < sh.size:
                j = i
                while j + 1 < sh.size and pl[j + 1] == pl[i] and abs(sh[j + 1] - sh[j]) == 1:
                    j += 1
                y0, y1 = min(sh[i], sh[j]), max(sh[i], sh[j])
                lev = int(np.log2(y1 - y0 + 1))
                n = keys.setdefault((lev, int(pl[i])), len(keys))
                ents.append((n, int(y0)))
                if y1 - y0 + 1 != 1 << lev:
                    ents.append((n, int(y1) - (1 << lev) + 1))
                i = j + 1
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
    for j in range(n_levels - 1):
        m = mins[-1]
        right = m.roll(-(1 << j), -1)
        mins.append(torch.minimum(m, right))
        if with_arg:
            a = args[-1]
            args.append(torch.where(right < m, a.roll(-(1 << j), -1) + (1 << j), a))
    return mins, args


class _Hyp:
    """Hypotheses in columns: ``alpha`` int64 ``[Ha]``, ``psi`` int64 ``[Bp x Hp]`` (``Bp`` 1 or B);
    a ``grid`` (``Ha x Hp``) or ``Ha = Hp`` pairs. ``fast``: grid steps divide ``w`` and psi is shared,
    so every entry's ``[Ha x Hp]`` block is a window of a rearranged bank (see :func:`_blocks`)."""

    def __init__(self, alpha: Tensor, psi: Tensor, grid: bool, w: int):
        self.alpha, self.psi, self.grid, self.w = alpha, psi, grid, w
        self.shape = (alpha.numel(), psi.shape[1]) if grid else (alpha.numel(),)
        na, npsi = alpha.numel(), psi.shape[1]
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
        """Stack rows ``(x + alpha) mod w``: ``[X x Ha x 1]`` (grid) or ``[X x H]``."""
        r = (xs[:, None] + self.alpha[None, :]) % self.w
        return r[:, :, None] if self.grid else r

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
        bidx, ch.bank.view(*ch.bank.shape, *extra), hyp.rows(ch.xs)[:, None], hyp.cols(ch.shift[None]) % hyp.w
    ]


def _window_bank(q: Tensor, win: _Windows, with_arg: bool) -> tuple[Tensor, Tensor | None]:
    """``[B x (N+1) x w x w]``: the sliding-min levels the windows read, plus the ``+inf`` plane;
    and (``with_arg``) all levels' argmin offsets ``[L x B x K x w x w]``."""
    n_levels = int(win.levels[:, 0].max()) + 1 if len(win.levels) else 1
    mins, args = _levels(q, n_levels, with_arg)
    planes = [mins[j][:, k] for j, k in win.levels.tolist()]
    planes.append(torch.full_like(q[:, 0], math.inf))
    return torch.stack(planes, 1), (torch.stack(args) if with_arg else None)


def _block_entries(template: Template, hyp: _Hyp) -> list[list[tuple[int, int, int, int, int]]]:
    """Per column offset, the window entries as block coordinates ``(n, x % sa, y % sp, x // sa,
    y // sp)`` of :func:`_blocks` (cached per template and grid)."""
    w, (na, npsi) = hyp.w, hyp.shape
    sa, sp = w // na, w // npsi

    def build():
        win = _windows(template)
        out = []
        for x in range(w):
            ys = win.shift[x] % w
            out.append(
                [
                    (int(n), x % sa, int(y) % sp, x // sa, int(y) // sp)
                    for n, y in zip(win.bank[x], ys, strict=True)
                ]
            )
        return out

    return cached(template, ("block_entries", na, npsi), build)


def _blocked_min_sum(
    blocks: Tensor, entries: list[list[tuple[int, int, int, int, int]]], total: Tensor
) -> None:
    """``total += sum_x min_e block(e)``, one in-place ``minimum`` per window entry on ``[B x Ha x Hp]``
    views (cheaper than a gather for ~10 entries per column offset)."""
    best = torch.empty_like(total)
    for ents in entries:
        if not ents:
            continue
        n, r, r2, q0, t0 = ents[0]
        if len(ents) == 1:
            total += blocks[:, n, r, r2, q0, t0]
            continue
        n1, r1, r21, q1, t1 = ents[1]
        torch.minimum(blocks[:, n, r, r2, q0, t0], blocks[:, n1, r1, r21, q1, t1], out=best)
        for n, r, r2, q0, t0 in ents[2:]:
            torch.minimum(best, blocks[:, n, r, r2, q0, t0], out=best)
        total += best


class _HardTemplateMin(torch.autograd.Function):
    """Sum over column offsets of the min over template entries; gradient to the winning entries.

    Forward reads sliding-window minima (one or two reads per run of entries instead of one per
    entry); backward recomputes each chunk's winners and scatters the gradient to them.
    """

    @staticmethod
    def forward(ctx, q: Tensor, template: Template, hyp: _Hyp) -> Tensor:
        win = _windows(template)
        bank, _ = _window_bank(q, win, False)
        blocks = _blocks(bank, hyp) if hyp.fast else None
        chunks = _chunks(template, True, _chunk_size(q.shape[0], math.prod(hyp.shape)), q.device)
        total = q.new_zeros((q.shape[0], *hyp.shape))
        if blocks is not None:
            _blocked_min_sum(blocks, _block_entries(template, hyp), total)
        else:
            for ch in chunks:
                total += _gather(bank, blocks, ch, hyp).amin(2).sum(1)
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
        if hyp.grid and cells.numel() <= _SPARSE_CELLS:
            # Typical training: only the best cells carry a gradient; redo just those as pairs.
            a_idx, p_idx = cells // hyp.shape[1], cells % hyp.shape[1]
            sub = _Hyp(hyp.alpha[a_idx], hyp.psi[:, p_idx], False, hyp.w)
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
        row = hyp.rows(ch.xs)[None]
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
            flat = ((plane * w + hyp.rows(ch.xs)[:, None]) * w + col).expand(src.shape)
            gq.scatter_add_(1, flat.reshape(b, -1), src.reshape(b, -1))
        return gq.view(b, k, w, w), None, None, None


def _raw_bank(q: Tensor, template: Template, hyp: _Hyp) -> tuple[Tensor, Tensor | None, list[_Chunk]]:
    """The sheared stack plus the ``+inf`` padding plane, its fast-path blocks and the raw chunks."""
    b, _, w, _ = q.shape
    n_used = int(np.max(template.plane)) + 1 if template.n_entries else 0
    bank = torch.cat([q[:, :n_used], q.new_full((b, 1, w, w), math.inf)], 1)
    blocks = _blocks(bank, hyp) if hyp.fast else None
    return bank, blocks, _chunks(template, False, _chunk_size(b, math.prod(hyp.shape)), q.device)


def _template_scores(stack: Tensor, template: Template, hyp: _Hyp, t_entries: float | None) -> Tensor:
    """Scores ``[B x Ha x Hp]`` (grid) or ``[B x H]`` (pairs) of hypotheses in columns."""
    b, k, w, _ = stack.shape
    if template.width != w:
        raise ValueError(f"template: built for width {template.width}, the stack has width {w}")
    if template.n_entries and int(np.max(template.plane)) >= k:
        raise ValueError(f"template: uses plane {int(np.max(template.plane))}, the stack has {k} planes")
    q = shear(stack)
    if t_entries is None:
        return _HardTemplateMin.apply(q, template, hyp)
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
        pairs: int ``[n x 2]`` of ``(alpha_col, psi_col)``, taken modulo ``w`` (any device).
        temperature: ``None`` = hard min over template entries, else its soft-min temperature.

    Returns:
        ``[B x n]`` column sums (``d = score / w``), differentiable with respect to ``stack``.
    """
    check_stack(stack)
    if not isinstance(pairs, Tensor) or pairs.ndim != 2 or pairs.shape[1] != 2 or pairs.is_floating_point():
        got = tuple(pairs.shape) if isinstance(pairs, Tensor) else type(pairs).__name__
        raise ValueError(f"pairs: expected an integer tensor [n x 2] of (alpha_col, psi_col), got {got}")
    w = stack.shape[-1]
    p = pairs.to(device=stack.device, dtype=torch.int64) % w
    if p.shape[0] == 0:
        return stack.new_zeros((stack.shape[0], 0))
    t_entries, _ = temperatures(temperature)
    return _template_scores(stack, template, _Hyp(p[:, 0], p[None, :, 1], False, w), t_entries)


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
