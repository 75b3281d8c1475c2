"""The MinWarping search template: admissible landmark shifts per column offset.

A column of the snapshot S at azimuth ``theta`` is a landmark at unknown distance ``r``. For a
hypothesis ``(alpha, psi)`` let ``x = theta - alpha``. Moving towards ``alpha`` the landmark's
azimuth moves away from ``alpha`` by ``y`` (towards ``alpha + pi``): ``y > 0`` for ``x`` in
``(0, pi)``, ``y < 0`` for ``x`` in ``(pi, 2*pi)``. The law of sines in the triangle S, C, L gives

    sigma = r'/r = sin(x) / sin(x + y),     rho = d/r = sin(y) / sin(x + y).

The landmark then appears in C at column azimuth ``theta + y - psi``, vertically scaled by
``1/sigma``. For each column offset ``x`` (``w`` values) the template lists the admissible shifts
``y`` (one column per step, from 0 towards the anti-direction) with ``rho`` in
``[rho_min, rho_max]`` and ``sigma`` not above the largest threshold, each with its scale-plane
index. At ``x = 0`` and ``x = pi`` (0/0) the single entry is ``y = 0`` on the plane of sigma = 1.

The template is the same for every hypothesis; a hypothesis only rotates indices::

    score(a, p) = sum_i  min_{e in T[(i - a) mod w]}  D_{plane[e]}(i, (i + y[e] - p) mod w)

with ``a``, ``p`` the hypothesis in columns.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vpr.holistic.scale_planes import ScaleSet

__all__ = ["Template", "build_template"]


@dataclass(frozen=True)
class Template:
    """Flattened template (CSR layout).

    Attributes:
        width: image width ``w``.
        offsets: int32 ``[w + 1]``; entries of column offset ``x`` are ``offsets[x]:offsets[x+1]``.
        shift: int32 ``[E]``, the shift ``y`` in columns (signed).
        plane: int32 ``[E]``, scale-plane index of each entry.
        sigma: float64 ``[E]``, the continuous scale ``r'/r`` of each entry (for inspection).
        rho: float64 ``[E]``, the relative distance ``d/r`` of each entry (for inspection).
    """

    width: int
    offsets: np.ndarray = field(repr=False)
    shift: np.ndarray = field(repr=False)
    plane: np.ndarray = field(repr=False)
    sigma: np.ndarray = field(repr=False)
    rho: np.ndarray = field(repr=False)

    @property
    def n_entries(self) -> int:
        """Total number of entries ``E``."""
        return int(self.shift.size)

    def entries(self, x: int) -> tuple[np.ndarray, np.ndarray]:
        """``(shift, plane)`` arrays of column offset ``x``."""
        lo, hi = self.offsets[x], self.offsets[x + 1]
        return self.shift[lo:hi], self.plane[lo:hi]


def build_template(
    width: int,
    scales: ScaleSet,
    rho_min: float = 0.0,
    rho_max: float = 100.0,
) -> Template:
    """Build the template for images of ``width`` columns.

    Args:
        width: number of columns ``w`` (>= 4, even so that ``x = pi`` is a column).
        scales: scale factors; entries with ``sigma > scales.max_threshold`` are left out.
        rho_min, rho_max: admissible range of ``rho = d/r`` (paper 001 Table B.19: 0-100 = off).
    """
    if width < 4 or width % 2:
        raise ValueError(f"width must be an even number >= 4, got {width}")
    if not 0.0 <= rho_min <= rho_max:
        raise ValueError(f"need 0 <= rho_min <= rho_max, got rho_min={rho_min}, rho_max={rho_max}")
    step = 2.0 * np.pi / width
    half = width // 2
    ident = scales.identity_plane
    offsets = [0]
    shifts: list[np.ndarray] = []
    planes: list[np.ndarray] = []
    sigmas: list[np.ndarray] = []
    rhos: list[np.ndarray] = []
    for x in range(width):
        if x in (0, half):
            ys = np.zeros(1, dtype=np.int64)
            sig = np.ones(1)
            rho = np.zeros(1)
            pl = np.array([ident])
        else:
            direction = 1 if x < half else -1
            n_steps = (half - x) if x < half else (x - half)
            ys = direction * np.arange(n_steps)  # from 0 up to (not including) the anti-direction
            xa = x * step
            s_xy = np.sin(xa + ys * step)
            sig = np.sin(xa) / s_xy
            rho = np.sin(ys * step) / s_xy
            pl = scales.plane_of(sig)
            keep = (pl >= 0) & (rho >= rho_min) & (rho <= rho_max)
            ys, sig, rho, pl = ys[keep], sig[keep], rho[keep], pl[keep]
        shifts.append(ys)
        planes.append(pl)
        sigmas.append(sig)
        rhos.append(rho)
        offsets.append(offsets[-1] + ys.size)
    return Template(
        width=width,
        offsets=np.asarray(offsets, dtype=np.int32),
        shift=np.concatenate(shifts).astype(np.int32),
        plane=np.concatenate(planes).astype(np.int32),
        sigma=np.concatenate(sigmas),
        rho=np.concatenate(rhos),
    )
