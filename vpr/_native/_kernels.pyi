"""
panonav private native kernels (Visual Compass / MinWarping), runtime ISA dispatch
"""

from typing import Annotated

import numpy
from numpy.typing import NDArray


def cpu_features() -> str:
    """Kernel ISAs this CPU supports, best first (e.g. 'avx512 avx2 scalar')."""

def opengv_errors(R: Annotated[NDArray[numpy.float64], dict(shape=(None, None, None), order='C', device='cpu', writable=False)], t: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C', device='cpu', writable=False)], x1: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C', device='cpu', writable=False)], x2: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C', device='cpu', writable=False)]) -> NDArray[numpy.float64]:
    """
    float64 [k, n] OpenGV reprojection errors (1 - f1.r1) + (1 - f2.r2) of n unit bearing pairs x1, x2 (float64 [n, 3]) under k poses x2 = R x1 + t (R float64 [k, 3, 3], t float64 [k, 3]); inf where the rays do not triangulate.
    """

def planar_two_point(x1: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C', device='cpu', writable=False)], x2: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C', device='cpu', writable=False)]) -> tuple:
    """
    (R float64 [k, 3, 3], t float64 [k, 3]), k <= 2: planar poses (rotation about z, |t| = 1, t_z = 0) of 2 bearing pairs float64 [2, 3], each with both points in front of both cameras.
    """

def ransac_two_point(x1: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C', device='cpu', writable=False)], x2: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C', device='cpu', writable=False)], samples: Annotated[NDArray[numpy.int32], dict(shape=(None, None), order='C', device='cpu', writable=False)], epsilon: float, log_fail: float, every: int) -> tuple:
    """
    Planar two-point RANSAC over int32 [m, 2] samples in order, stopping at the confidence given by log_fail = log(1 - confidence), checked after every `every`-th sample: (found, R float64 [3, 3], t float64 [3], inliers bool [n], iterations, inlier count, summed inlier error).
    """

def hamming_match(a: Annotated[NDArray[numpy.uint8], dict(shape=(None, None), order='C', device='cpu', writable=False)], b: Annotated[NDArray[numpy.uint8], dict(shape=(None, None), order='C', device='cpu', writable=False)]) -> tuple:
    """
    Exact Hamming nearest neighbours of uint8 [n, B] and [m, B] bit strings: int32 [n] nearest column, int32 [n] its distance, int32 [n] second smallest distance (INT32_MAX if none), int32 [m] nearest row of every column (ties: lowest index).
    """

def nsad_planes(a: Annotated[NDArray[numpy.float32], dict(shape=(None, None, None), order='C', device='cpu', writable=False)], b: Annotated[NDArray[numpy.float32], dict(shape=(None, None, None), order='C', device='cpu', writable=False)], channels: int, eps: float, threads: int = 1) -> NDArray[numpy.float32]:
    """
    float32 [N / channels, w, w] NSAD between every column i of a and j of b (float32 [N, w, h], planes in groups of `channels` whose NSADs are averaged): sum_r |a - b| / (sum_r |a| + sum_r |b| + eps) (the torch backend's CPU stack).
    """

def nonzero_positions(x: Annotated[NDArray[numpy.float32], dict(shape=(None,), order='C', device='cpu', writable=False)]) -> NDArray[numpy.int64]:
    """
    int64 [n] ascending positions of the nonzero entries of float32 [N] (NaN counts; +-0 do not), one vector pass (the torch backend's sparse stack backward).
    """

def grid_min_scores(stack: Annotated[NDArray[numpy.float32], dict(shape=(None, None, None, None), order='C', device='cpu', writable=False)], offsets: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], level: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], plane: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], shift: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], n_alpha: int, n_psi: int, threads: int = 1) -> NDArray[numpy.float32]:
    """
    float32 [B, n_alpha, n_psi] hard-min MinWarping grid scores of a float32 [B, K, w, w] stack for a template of sliding-min windows (int32 CSR offsets [w + 1]; level, plane, first shift [E]); grid steps w / n_alpha and w / n_psi; batch items on `threads` threads (the torch backend's CPU forward).
    """

def pair_min_scores(stack: Annotated[NDArray[numpy.float32], dict(shape=(None, None, None, None), order='C', device='cpu', writable=False)], offsets: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], level: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], plane: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], shift: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], alpha_col: Annotated[NDArray[numpy.int64], dict(shape=(None, None), order='C', device='cpu', writable=False)], psi_col: Annotated[NDArray[numpy.int64], dict(shape=(None, None), order='C', device='cpu', writable=False)], threads: int = 1) -> NDArray[numpy.float32]:
    """
    float32 [B, H] hard-min MinWarping scores of H (alpha_col, psi_col) hypotheses (int64 [B, H], or [1, H] shared by the batch; taken mod w) of a float32 [B, K, w, w] stack, template as for grid_min_scores (the torch backend's CPU fine search).
    """

def grid_softmin_scores(stack: Annotated[NDArray[numpy.float32], dict(shape=(None, None, None, None), order='C', device='cpu', writable=False)], offsets: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], level: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], plane: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], shift: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], n_alpha: int, n_psi: int, temperature: float, threads: int = 1) -> NDArray[numpy.float32]:
    """
    float32 [B, n_alpha, n_psi] soft-min MinWarping grid scores (sum over column offsets of -T log sum exp(-v / T) over their raw entries) of a float32 [B, K, w, w] stack, for a template of disjoint sliding-sum windows (int32 CSR offsets [w + 1]; level, plane, first shift [E]) that hold every raw entry once (the torch backend's CPU soft-min forward).
    """

def grid_softmin_grad(stack: Annotated[NDArray[numpy.float32], dict(shape=(None, None, None, None), order='C', device='cpu', writable=False)], offsets: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], level: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], plane: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], shift: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], n_alpha: int, n_psi: int, temperature: float, grad: Annotated[NDArray[numpy.float32], dict(shape=(None, None, None), order='C', device='cpu', writable=False)], threads: int = 1) -> NDArray[numpy.float32]:
    """
    float32 [B, K, w, w]: the gradient of sum(grad * grid_softmin_scores(...)) with respect to the stack, for grad float32 [B, n_alpha, n_psi] (the torch backend's CPU soft-min backward).
    """

def grid_winners(stack: Annotated[NDArray[numpy.float32], dict(shape=(None, None, None, None), order='C', device='cpu', writable=False)], offsets: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], plane: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], shift: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], alpha_col: Annotated[NDArray[numpy.int64], dict(shape=(None, None), order='C', device='cpu', writable=False)], psi_col: Annotated[NDArray[numpy.int64], dict(shape=(None, None), order='C', device='cpu', writable=False)]) -> NDArray[numpy.int64]:
    """
    int64 [B, H, w] flat index k*w*w + i*w + j into each float32 [K, w, w] stack of the first smallest raw template entry (int32 CSR offsets [w + 1]; plane, shift [E]) of every column offset for the hypotheses int64 [B, H] (alpha_col, psi_col); -1 where an offset has no entries (the torch backend's backward).
    """

class Stack:
    """Immutable scale-plane stack of one pair (made by a kernel's stack())."""

    def planes(self) -> NDArray[numpy.float32]:
        """float32 [K, w, w] dequantised D_k(i, j) (channel sums)."""

    def swapped(self) -> Stack:
        """
        The stack of the swapped pair (current, snapshot), bit-identical to stack(current, snapshot), built by transposing these planes.
        """

    def estimate(self, keep_psi: int, symmetric: bool, swap_index: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], normals: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], fine_std: float, return_grid: bool = False) -> tuple:
        """
        (alpha_col, psi_col, score, grid or None) of MinWarping's coarse, symmetric and fine search on this stack (WarpKernel stacks; score in channel-mean units, summed over both directions if symmetric; return_grid, symmetric only: the float64 [n_alpha, n_psi] symmetric coarse grid).
        """

    def compass_sums(self) -> NDArray[numpy.float32]:
        """float32 [w] compass sums (channel sums)."""

    def search(self, keep_psi: int = 0, return_grid: bool = False) -> tuple:
        """
        (alpha_col, psi_col, score, grid or None) of the coarse search (WarpKernel stacks).
        """

    def scores(self, pairs: Annotated[NDArray[numpy.int32], dict(shape=(None, None), order='C', device='cpu', writable=False)]) -> NDArray[numpy.float32]:
        """
        float32 [n] scores of int32 [n, 2] (alpha_col, psi_col) pairs (WarpKernel stacks).
        """

class WarpKernel:
    """MinWarping kernel: tables, template, search steps."""

    def __init__(self, h: int, w: int, c: int, side: Annotated[NDArray[numpy.int8], dict(shape=(None,), order='C', device='cpu', writable=False)], row0: Annotated[NDArray[numpy.int32], dict(shape=(None, None), order='C', device='cpu', writable=False)], frac: Annotated[NDArray[numpy.float32], dict(shape=(None, None), order='C', device='cpu', writable=False)], tmpl_offsets: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], tmpl_shift: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], tmpl_plane: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], n_alpha: int, n_psi: int, distance: int, isa: str = '') -> None: ...

    def search_batch(self, query: Annotated[NDArray[numpy.float32], dict(shape=(None, None, None), order='C', device='cpu', writable=False)], maps: Annotated[NDArray[numpy.float32], dict(shape=(None, None, None, None), order='C', device='cpu', writable=False)], query_is_snapshot: bool, keep_psi: int = 0, threads: int = 0) -> tuple:
        """
        int32 [N] alpha columns, int32 [N] psi columns, float32 [N] d_min of one query against N maps.
        """

    def estimate_batch(self, query: Annotated[NDArray[numpy.float32], dict(shape=(None, None, None), order='C', device='cpu', writable=False)], maps: Annotated[NDArray[numpy.float32], dict(shape=(None, None, None, None), order='C', device='cpu', writable=False)], query_is_snapshot: bool, keep_psi: int, symmetric: bool, swap_index: Annotated[NDArray[numpy.int32], dict(shape=(None,), order='C', device='cpu', writable=False)], normals: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C', device='cpu', writable=False)], fine_std: float, threads: int = 0) -> tuple:
        """
        int32 [N] alpha columns, int32 [N] psi columns, float64 [N] scores of Stack.estimate for one query against N maps on all threads (one or two scratch buffers per thread).
        """

    def stack(self, snapshot: Annotated[NDArray[numpy.float32], dict(shape=(None, None, None), order='C', device='cpu', writable=False)], current: Annotated[NDArray[numpy.float32], dict(shape=(None, None, None), order='C', device='cpu', writable=False)]) -> Stack:
        """
        A new, independent scale-plane stack of one pair (float32 [h, w, c] each).
        """

    def compass_batch(self, query: Annotated[NDArray[numpy.float32], dict(shape=(None, None, None), order='C', device='cpu', writable=False)], maps: Annotated[NDArray[numpy.float32], dict(shape=(None, None, None, None), order='C', device='cpu', writable=False)], query_is_snapshot: bool, threads: int = 0) -> tuple:
        """
        int32 [N] psi columns and float32 [N] d_min of one query against N maps.
        """

    @property
    def isa(self) -> str: ...

    @property
    def qscale(self) -> float: ...

    @property
    def qmax(self) -> int: ...

    @property
    def mirrored(self) -> bool:
        """
        Whether plane K-1-k magnifies the other image with plane k's tables (Stack.swapped works).
        """

class CompassKernel:
    """Visual Compass kernel: tables only."""

    def __init__(self, h: int, w: int, c: int, side: Annotated[NDArray[numpy.int8], dict(shape=(None,), order='C', device='cpu', writable=False)], row0: Annotated[NDArray[numpy.int32], dict(shape=(None, None), order='C', device='cpu', writable=False)], frac: Annotated[NDArray[numpy.float32], dict(shape=(None, None), order='C', device='cpu', writable=False)], distance: int, isa: str = '') -> None: ...

    def stack(self, snapshot: Annotated[NDArray[numpy.float32], dict(shape=(None, None, None), order='C', device='cpu', writable=False)], current: Annotated[NDArray[numpy.float32], dict(shape=(None, None, None), order='C', device='cpu', writable=False)]) -> Stack:
        """
        A new, independent scale-plane stack of one pair (float32 [h, w, c] each).
        """

    def compass_batch(self, query: Annotated[NDArray[numpy.float32], dict(shape=(None, None, None), order='C', device='cpu', writable=False)], maps: Annotated[NDArray[numpy.float32], dict(shape=(None, None, None, None), order='C', device='cpu', writable=False)], query_is_snapshot: bool, threads: int = 0) -> tuple:
        """
        int32 [N] psi columns and float32 [N] d_min of one query against N maps.
        """

    @property
    def isa(self) -> str: ...

    @property
    def qscale(self) -> float: ...

    @property
    def qmax(self) -> int: ...

    @property
    def mirrored(self) -> bool:
        """
        Whether plane K-1-k magnifies the other image with plane k's tables (Stack.swapped works).
        """
