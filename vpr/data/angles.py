"""Angle conventions shared by producers and consumers of images (DESIGN.md "Conventions")."""

from __future__ import annotations

import numpy as np

__all__ = ["wrap_angle", "column_angle"]


def wrap_angle(angle: float | np.ndarray) -> float | np.ndarray:
    """Wrap radians to ``[-pi, pi)`` (float in, float out; arrays elementwise, float64)."""
    out = (np.asarray(angle, dtype=np.float64) + np.pi) % (2 * np.pi) - np.pi
    # mod can return 2*pi for tiny negative inputs through rounding; keep the half-open range
    out = np.where(out >= np.pi, out - 2 * np.pi, out)
    return float(out) if np.ndim(out) == 0 else out


def column_angle(col: int | np.ndarray, w: int) -> float | np.ndarray:
    """Column index (any integer, taken mod ``w``) -> angle ``2*pi*col/w`` wrapped to ``[-pi, pi)``."""
    return wrap_angle(2 * np.pi * (np.asarray(col) % w) / w)
