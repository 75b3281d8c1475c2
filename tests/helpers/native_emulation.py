"""Helpers for the native-kernel tests: an exact numpy emulation of the kernel's quantisation.

:func:`emulate_planes` repeats the kernel's integer/float32 arithmetic step by step (see the module
docstring of :mod:`vpr.holistic.backends.native`), so the kernel's planes must match it exactly; the float
reference :mod:`vpr.holistic.reference` is then matched within the documented quantisation error.
"""

from __future__ import annotations

import numpy as np

from vpr.holistic.scale_planes import SIDE_CURRENT, SIDE_SNAPSHOT, MagnificationTables, magnification_tables
from vpr.holistic.scale_planes import minwarping_scales as _mw_scales

F = np.float32


def tables_for(h: int, scales=None) -> MagnificationTables:
    """Magnification tables of ``h`` rows evenly spaced from 70 to -5 degrees."""
    return magnification_tables(np.deg2rad(np.linspace(70.0, -5.0, h)), scales or _mw_scales())


def _magnify32(img: np.ndarray, tables: MagnificationTables, k: int) -> np.ndarray:
    r0 = tables.row0[k]
    f = tables.frac[k].astype(F)[:, None, None]
    f1 = F(1.0) - f
    return img[r0] * f1 + img[r0 + 1] * f  # float32, same order as the kernel


def _quantise(v: np.ndarray, absval: bool, scale: float, off: int) -> np.ndarray:
    x = np.abs(v) if absval else v
    if scale == 0.0 or 1e-30 < scale < 1e30:
        t = x * F(scale) + F(off + 0.5)
    else:
        t = x.astype(np.float64) * scale + (off + 0.5)
    return np.clip(np.trunc(t), 0, 255).astype(np.int64)


def _on_grid(t: np.ndarray) -> bool:
    return bool(np.all(np.abs(t - np.rint(t)) <= F(1e-4)))


def _grid(s: np.ndarray, c: np.ndarray, mx: float) -> tuple[float, int, int]:
    """Grid step (1, 1/255 or 0) and counts of values beyond 127.5 / 255.5 steps, as the kernel."""
    if not (mx > 0) or mx > 1e6:
        return 0.0, 0, 0
    v = np.concatenate([s.ravel(), c.ravel()]).astype(F)
    if _on_grid(v) and mx >= 1.0:
        step = 1.0
    elif _on_grid(v * F(255.0)) and F(mx) * F(255.0) >= 1.0:
        step = 1.0 / 255.0
    else:
        step = 0.0
    x = np.abs(v)
    return step, int((x > F(127.5 * step)).sum()), int((x > F(255.5 * step)).sum())


def _scale(grid: tuple[float, int, int], mx: float, nonneg: bool, n_values: int) -> float:
    step, over127, over255 = grid
    if not mx > 0:
        return 0.0
    if step > 0 and (over255 if nonneg else over127) * 100 <= n_values:
        return 1.0 / step
    return (255.0 if nonneg else 127.0) / float(mx)


def emulate_planes(
    snap: np.ndarray, cur: np.ndarray, tables: MagnificationTables, distance: str
) -> np.ndarray:
    """Dequantised float32 ``[K, w, w]`` planes exactly as the native kernel computes them.

    Args:
        snap, cur: float32 ``[h, w, c]``.
        tables: the magnification tables the kernel was built from.
        distance: ``"nsad"``, ``"nsada"`` or ``"mean"``.
    """
    s, c = snap.astype(F), cur.astype(F)
    h, w, ch = s.shape
    qmax = min(255, 65535 // w)
    qscale = F(qmax) / F(ch)
    mx = F(max(np.abs(s).max(), np.abs(c).max()))
    mn = min(F(0.0), s.min(), c.min())
    sets = {"nsad": [False], "nsada": [True], "mean": [False, True]}[distance]
    grid = _grid(s, c, float(mx))
    out = np.zeros((tables.side.size, w, w), dtype=F)
    for k, side in enumerate(tables.side):
        a = _magnify32(s, tables, k) if side == SIDE_SNAPSHOT else s
        b = _magnify32(c, tables, k) if side == SIDE_CURRENT else c
        d = np.zeros((w, w), dtype=F)
        for absval in sets:
            nonneg = absval or mn >= 0
            off = 0 if nonneg else 128
            scale = _scale(grid, float(mx), nonneg, 2 * s.size)
            qa, qb = _quantise(a, absval, scale, off), _quantise(b, absval, scale, off)
            for cc in range(ch):
                num = np.abs(qa[:, :, None, cc] - qb[:, None, :, cc]).sum(0).astype(F)
                da = np.abs(qa[:, :, cc] - off).sum(0).astype(F)
                den = da[:, None] + np.abs(qb[:, :, cc] - off).sum(0).astype(F)
                d = d + num / np.maximum(den, F(1.0))
        d = d * F(0.5 if distance == "mean" else 1.0)
        q = np.trunc(d * qscale + F(0.5))
        out[k] = q.astype(F) / qscale
    return out


def normalised(snap: np.ndarray, cur: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Both images divided by their common max |value| (NSAD is scale-invariant; avoids the 1e-7)."""
    m = float(max(np.abs(snap).max(), np.abs(cur).max()))
    if m == 0.0:
        return snap.astype(np.float64), cur.astype(np.float64)
    return snap.astype(np.float64) / m, cur.astype(np.float64) / m
