"""Plain numpy reference of the scale-plane stack, the compass sums and the MinWarping search.

This is the contract every backend (native C++, torch) is tested against; it favours clarity but
is vectorised enough for one 288x48 pair in well under a second. Definitions (DESIGN.md
"Holistic methods"; ``w`` columns, ``K`` planes, ``i`` a column of the snapshot S, ``j`` of the
current view C):

- stack ``[K, w, w]``: ``stack[k, i, j] = D_k(i, j)``, the column distance after magnifying S
  (``side[k] == SIDE_SNAPSHOT``) or C (``SIDE_CURRENT``) by plane ``k``'s table.
- compass sums ``[w]``: ``c(s) = sum_i min_k stack[k, i, (i - s) mod w]``.
- score of a hypothesis in columns ``(ac, pc)``::

      score(ac, pc) = sum_i min_{e in T[(i - ac) mod w]} stack[plane[e], i, (i + shift[e] - pc) mod w]

  on the grid ``ac = a * w // n_alpha``, ``pc = p * w // n_psi``. A template column with no entry
  (possible only with ``rho_min > 0``) contributes 0: the same columns of ``T`` are empty for every
  hypothesis, so this only offsets all scores by a constant.
"""

from __future__ import annotations

import numpy as np

from vpr.holistic.distances import column_distances
from vpr.holistic.scale_planes import SIDE_CURRENT, SIDE_SNAPSHOT, MagnificationTables, magnify
from vpr.holistic.template import Template

__all__ = ["scale_plane_stack", "compass_sums", "search", "scores_at", "grid_columns"]


def scale_plane_stack(
    snapshot: np.ndarray, current: np.ndarray, tables: MagnificationTables, distance: str = "nsad"
) -> np.ndarray:
    """Scale-plane stack of two preprocessed panoramas.

    Args:
        snapshot, current: float ``[h, w, c]`` (preprocessed, e.g. edge filtered).
        tables: magnification tables for these rows (``row0``/``frac`` of shape ``[K, h]``).
        distance: ``"nsad"``, ``"nsada"`` or ``"mean"``.

    Returns:
        float64 ``[K, w, w]``: ``stack[k, i, j] = D_k(column i of S, column j of C)``.
    """
    s = np.asarray(snapshot, dtype=np.float64)
    c = np.asarray(current, dtype=np.float64)
    planes = []
    for k, side in enumerate(tables.side):
        a = magnify(s, tables, k) if side == SIDE_SNAPSHOT else s
        b = magnify(c, tables, k) if side == SIDE_CURRENT else c
        planes.append(column_distances(a, b, distance))
    return np.stack(planes)


def compass_sums(stack: np.ndarray) -> np.ndarray:
    """float64 ``[w]``: ``c(s) = sum_i min_k stack[k, i, (i - s) mod w]`` for every shift ``s``."""
    m = np.asarray(stack, dtype=np.float64).min(axis=0)  # [w, w]
    w = m.shape[0]
    i = np.arange(w)
    j = (i[None, :] - i[:, None]) % w  # row s: columns (i - s) mod w
    return m[i[None, :], j].sum(axis=1)


def grid_columns(w: int, n: int) -> np.ndarray:
    """int64 ``[n]``: the column of each grid step, ``step * w // n``."""
    return np.arange(n) * w // n


def search(
    stack: np.ndarray,
    template: Template,
    n_alpha: int,
    n_psi: int,
    keep_psi: int | None = None,
) -> tuple[int, int, float, np.ndarray]:
    """Exhaustive MinWarping search on the ``n_alpha x n_psi`` hypothesis grid.

    Args:
        stack: float ``[K, w, w]``.
        template: the template for width ``w``.
        n_alpha, n_psi: grid sizes; both must divide ``w``.
        keep_psi: compass acceleration: search only the ``keep_psi`` psi steps with the lowest compass
            sums ``c(p * w // n_psi)`` (stable ascending order: ties keep the lowest ``p``); the other
            grid cells are ``inf``. ``None`` searches all (``round(f * n_psi)`` for a fraction ``f``).

    Returns:
        ``(a, p, score, grid)``: the best grid step indices (ties: lowest ``a``, then lowest ``p``),
        its score (sum over columns, divide by ``w`` for d_min) and float64 ``[n_alpha, n_psi]``.

    How: with ``G_k[i, t] = stack[k, i, (i + t) mod w]`` an entry ``e`` of template column ``x``
    contributes ``G_k[(x + ac) mod w, (shift_e - pc) mod w]`` to hypothesis ``(ac, pc)``. Sampled on
    the grid (``ac = a * sa``, ``pc = p * sp``) this is a wrapped 2-D window of a per-residue
    sub-sampled ``G_k``, so one entry updates the whole grid with one ``np.minimum`` on a view.
    """
    st = np.asarray(stack, dtype=np.float64)
    k_planes, w, _ = st.shape
    if w % n_alpha or w % n_psi:
        raise ValueError(f"width {w} must be a multiple of n_alpha={n_alpha} and n_psi={n_psi}")
    sa, sp = w // n_alpha, w // n_psi
    i = np.arange(w)
    g = st[:, i[:, None], (i[:, None] + i[None, :]) % w]  # [K, w(i), w(t)]
    # tiles[k][ri][rt]: rows i = ri + sa*u, cols t = rt - sp*q (q increasing = psi step), doubled.
    tiles: dict[tuple[int, int, int], np.ndarray] = {}

    def tile(k: int, ri: int, rt: int) -> np.ndarray:
        key = (k, ri, rt)
        if key not in tiles:
            sub = g[k, ri::sa][:, (rt - sp * np.arange(n_psi)) % w]  # [n_alpha, n_psi]
            tiles[key] = np.tile(sub, (2, 2))
        return tiles[key]

    total = np.zeros((n_alpha, n_psi))
    best = np.empty((n_alpha, n_psi))
    for x in range(w):
        lo, hi = template.offsets[x], template.offsets[x + 1]
        if lo == hi:
            continue
        best.fill(np.inf)
        ri, u0 = x % sa, x // sa
        for y, k in zip(template.shift[lo:hi], template.plane[lo:hi], strict=True):
            t = int(y) % w
            rt, q0 = t % sp, t // sp
            # value at (a, p) = G_k[ri + sa*(u0 + a), rt + sp*(q0 - p)] = sub[u0 + a, p - q0]
            win = tile(int(k), ri, rt)
            c0 = (-q0) % n_psi
            np.minimum(best, win[u0 : u0 + n_alpha, c0 : c0 + n_psi], out=best)
        total += best
    if keep_psi is not None:
        if not 1 <= int(keep_psi) <= n_psi:
            raise ValueError(f"keep_psi must be None or in [1, n_psi={n_psi}], got {keep_psi}")
        coarse = compass_sums(st)[grid_columns(w, n_psi)]
        mask = np.ones(n_psi, dtype=bool)
        mask[np.argsort(coarse, kind="stable")[: int(keep_psi)]] = False
        total[:, mask] = np.inf
    flat = int(np.argmin(total))
    a, p = divmod(flat, n_psi)
    return a, p, float(total[a, p]), total


def scores_at(stack: np.ndarray, template: Template, pairs: np.ndarray) -> np.ndarray:
    """Scores at arbitrary full-resolution hypotheses (fine search; also a direct check of :func:`search`).

    Args:
        stack: float ``[K, w, w]``.
        template: the template for width ``w``.
        pairs: int ``[n, 2]`` of ``(alpha_col, psi_col)``, taken modulo ``w``.

    Returns:
        float64 ``[n]`` scores (sum over columns, as in :func:`search`).
    """
    st = np.asarray(stack, dtype=np.float64)
    w = st.shape[1]
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2) % w
    counts = np.diff(template.offsets)
    x_of_e = np.repeat(np.arange(w), counts)  # template column of each entry
    nonempty = np.flatnonzero(counts)
    starts = template.offsets[:-1][nonempty]
    shift = template.shift.astype(np.int64)
    plane = template.plane.astype(np.int64)
    out = np.empty(len(pairs))
    for n, (ac, pc) in enumerate(pairs):
        col = (x_of_e + ac) % w
        vals = st[plane, col, (col + shift - pc) % w]
        out[n] = np.minimum.reduceat(vals, starts).sum()
    return out
