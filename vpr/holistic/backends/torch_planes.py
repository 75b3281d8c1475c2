"""Batched, differentiable torch backend: scale-plane stack and Visual Compass.

Torch counterpart of the numpy reference (``vpr.holistic.reference``) and the native kernel, with
the same definitions (DESIGN.md "Holistic methods"). Images are ``[B x c x h x w]`` float tensors
(edge-filtered for the default method; row elevations those of the tables), one snapshot/current
pair per batch item. Every function runs on the inputs' device and dtype (CPU or CUDA, float32 or
float64) and is differentiable with respect to both images:

- :func:`scale_plane_stack`: the distances ``D_k(i, j)`` of all column pairs on every scale plane.
  CPU float32 (when :func:`native_enabled`): one native pass (``vpr._native.nsad_planes``:
  numerators, denominators, channel mean). Otherwise the numerator by ``torch.cdist(p=1)`` or, on
  the CPU for images at least ``COMPILE_MIN_WIDTH`` wide, by a ``torch.compile``d kernel
  (:func:`l1_numerators`; ``PANONAV_TORCH_COMPILE=0`` switches it off, a failed compilation falls
  back to ``cdist`` with one warning); exact in float32 to ~1e-6 of ``D``. The gradient is
  ``sign(difference)``, i.e. the subgradient 0 at equal values; when only a few entries of the
  stack receive a gradient (hard minima: about one per column) it is computed for those entries
  alone (:class:`_NSAD`; their positions from one native vector pass on CPU float32). The
  separable denominator comes from per-column sums.
- :func:`compass_sums`, :func:`compass`: the Visual Compass; hard minima by default (forward value
  and its subgradient), soft minima ``-T * logsumexp(-x / T)`` with a ``temperature``.
- The MinWarping search (``search``, ``scores_at``, ``soft_argmin_pose``) is
  :mod:`vpr.holistic.backends.torch_search`, which builds on this module (one direction: this
  module imports nothing from it).

Temperatures: ``None`` = hard minima; a float ``T`` applies to both levels of minimisation; a pair
``(T_inner, T_outer)`` sets them apart. The inner level minimises per-column distances (in
``[0, 1]``: over planes for the compass, over template entries for MinWarping); the outer level
minimises column *sums* (over shifts / over the hypothesis grid), whose differences are ``w``
times larger, so useful outer temperatures are larger too.

Lookup tables (magnification rows, shear indices, template chunks) are converted to tensors once
and cached per object, device and dtype.
"""

from __future__ import annotations

import logging
import os
import warnings
import weakref
from collections import OrderedDict
from collections.abc import Callable
from typing import Any

import numpy as np
import torch
from torch import Tensor

from vpr.holistic.scale_planes import SIDE_CURRENT, SIDE_SNAPSHOT, MagnificationTables

try:
    from vpr import _native
except ImportError:  # the extension is not built: the eager paths
    _native = None

__all__ = [
    "DISTANCES",
    "Temperature",
    "scale_plane_stack",
    "compass_sums",
    "compass",
    "softmin",
]

DISTANCES = ("nsad", "nsada", "mean")
EPS = 1e-7
Temperature = float | tuple[float, float] | None

# ---------------------------------------------------------------------------------------- cache

_CACHE: OrderedDict[tuple, tuple[weakref.ref, Any]] = OrderedDict()
_CACHE_SIZE = 64


def cached(owner: object, key: tuple, build: Callable[[], Any]) -> Any:
    """Return ``build()`` memoised per ``(owner, key)``; entries die with ``owner`` (LRU, 64 slots)."""
    full = (id(owner), *key)
    hit = _CACHE.get(full)
    if hit is not None and hit[0]() is owner:
        _CACHE.move_to_end(full)
        return hit[1]
    value = build()
    _CACHE[full] = (weakref.ref(owner), value)
    while len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)
    return value


# ------------------------------------------------------------------------------------ validation


def check_images(name: str, x: object) -> Tensor:
    """Raise unless ``x`` is a floating tensor ``[B x c x h x w]`` with ``B, c >= 1``, ``h, w >= 2``."""
    if not isinstance(x, Tensor):
        raise TypeError(f"{name}: expected a torch.Tensor [B x c x h x w], got {type(x).__name__}")
    if x.ndim != 4 or min(x.shape[:2]) < 1 or min(x.shape[2:]) < 2:
        raise ValueError(f"{name}: expected shape [B x c x h x w] with h, w >= 2, got {tuple(x.shape)}")
    if not x.is_floating_point():
        raise ValueError(f"{name}: expected a floating-point tensor (float32/float64), got {x.dtype}")
    return x


def check_stack(stack: object) -> Tensor:
    """Raise unless ``stack`` is a floating tensor ``[B x K x w x w]``."""
    if not isinstance(stack, Tensor):
        raise TypeError(f"stack: expected a torch.Tensor [B x K x w x w], got {type(stack).__name__}")
    if stack.ndim != 4 or stack.shape[2] != stack.shape[3] or min(stack.shape) < 1:
        raise ValueError(f"stack: expected shape [B x K x w x w], got {tuple(stack.shape)}")
    if not stack.is_floating_point():
        raise ValueError(f"stack: expected a floating-point tensor, got {stack.dtype}")
    return stack


def temperatures(temperature: Temperature) -> tuple[float | None, float | None]:
    """Split ``temperature`` into ``(inner, outer)``; each ``None`` (hard) or a positive float."""
    if temperature is None:
        return None, None
    pair = temperature if isinstance(temperature, tuple) else (temperature, temperature)
    if len(pair) != 2:
        raise ValueError(f"temperature: expected a float or a pair of floats, got {temperature!r}")
    out = []
    for t in pair:
        if t is not None and not (isinstance(t, int | float) and np.isfinite(t) and t > 0):
            raise ValueError(f"temperature: expected positive finite values or None, got {temperature!r}")
        out.append(None if t is None else float(t))
    return out[0], out[1]


def softmin(x: Tensor, temperature: float | None, dim: int) -> Tensor:
    """``-T * logsumexp(-x / T)`` along ``dim``; the hard ``amin`` when ``temperature`` is None."""
    if temperature is None:
        return x.amin(dim)
    return -temperature * torch.logsumexp(-x / temperature, dim)


# ------------------------------------------------------------------------------ scale-plane stack


def _magnify_tensors(tables: MagnificationTables, h: int, device: torch.device, dtype: torch.dtype):
    """Per side (snapshot, current): planes using it, and their rows ``row0``, ``row0 + 1``, ``frac``."""
    row0 = np.asarray(tables.row0)
    if row0.ndim != 2 or row0.shape[1] != h:
        raise ValueError(f"tables: row0 has shape {row0.shape}, expected [K, h] with h = {h} image rows")

    def build():
        side = np.asarray(tables.side)
        out = []
        for which in (SIDE_SNAPSHOT, SIDE_CURRENT):
            planes = np.flatnonzero(side == which)
            # select[k]: 0 = the image itself, 1 + n = the n-th magnified copy.
            select = np.zeros(side.size, dtype=np.int64)
            select[planes] = 1 + np.arange(planes.size)
            r0 = row0[planes].astype(np.int64)
            f = np.asarray(tables.frac, dtype=np.float64)[planes]
            out.append(
                (
                    planes.size,
                    torch.as_tensor(select, device=device),
                    torch.as_tensor(r0.reshape(-1), device=device),
                    torch.as_tensor((r0 + 1).reshape(-1), device=device),
                    torch.as_tensor(f.astype(np.float32), device=device).to(dtype)[None, None, :, :, None],
                )
            )
        return out

    return cached(tables, ("magnify", h, str(device), dtype), build)


def _planes(image: Tensor, spec) -> Tensor:
    """``[B x c x h x w]`` -> ``[B x K x c x w x h]``: the image (magnified where ``spec`` says)."""
    n, select, r0, r1, frac = spec
    b, c, h, w = image.shape
    copies = [image.unsqueeze(2)]
    if n:
        lo = image.index_select(2, r0).view(b, c, n, h, w)
        hi = image.index_select(2, r1).view(b, c, n, h, w)
        copies.append(lo * (1 - frac) + hi * frac)
    allp = torch.cat(copies, 2).index_select(2, select)  # [B, c, K, h, w]
    return allp.permute(0, 2, 1, 4, 3).contiguous()


def _nsad_dense(a: Tensor, b: Tensor, num: Tensor | None = None) -> Tensor:
    """``[B x K x c x w x h]`` twice -> NSAD ``[B x K x w x w]`` averaged over channels (autograd ops;
    ``num``: the numerators ``[B x K x c x w x w]`` if already computed)."""
    bs, k, c, w, h = a.shape
    if num is None:
        num = torch.cdist(a.reshape(-1, w, h), b.reshape(-1, w, h), p=1).view(bs, k, c, w, w)
    den = a.abs().sum(-1).unsqueeze(-1) + b.abs().sum(-1).unsqueeze(-2) + EPS
    return (num / den).mean(2)


# --------------------------------------------------------------------------- torch.compile (CPU)

COMPILE_ENV = "PANONAV_TORCH_COMPILE"
COMPILE_MIN_WIDTH = 64  # narrower images: eager cdist (compiling would cost more than it saves)
_COMPILED: dict[str, Any] = {}


def compile_enabled() -> bool:
    """Whether the CPU kernels may use ``torch.compile`` (environment ``PANONAV_TORCH_COMPILE``:
    ``0`` switches it off; on by default). A compilation that fails switches it off for the process,
    with one warning, and the eager path computes the same values."""
    return os.environ.get(COMPILE_ENV, "1").strip() != "0" and not _COMPILED.get("failed", False)


def _l1_columns(at: Tensor, bt: Tensor) -> Tensor:
    """``[N x h x w]`` twice -> ``[N x w x w]``: L1 distances between columns (the compiled kernel:
    inductor fuses the broadcast difference and the sum over rows into one vectorised loop)."""
    return (at[:, :, :, None] - bt[:, :, None, :]).abs().sum(1)


def run_compiled(name: str, fn: Callable[..., Tensor], args: tuple[Any, ...], eager: Callable[[], Tensor],
                 eager_name: str = "eager torch") -> Tensor:  # fmt: skip
    """``fn(*args)`` without gradient through ``torch.compile`` (compiled once per ``name`` and
    process, shapes dynamic; ``args``: tensors and Python scalars) when :func:`compile_enabled`, else
    ``eager()``. A compilation or run that fails switches compilation off for the process with one
    ``RuntimeWarning`` (naming ``eager_name``, what runs instead) and returns ``eager()``."""
    if compile_enabled():
        try:
            compiled = _COMPILED.get(name)
            if compiled is None:
                # inductor's CPU build logs "No CUDA runtime is found" on CPU-only machines: noise here
                logging.getLogger("torch.utils.cpp_extension").setLevel(logging.ERROR)
                compiled = _COMPILED[name] = torch.compile(fn, dynamic=True)
            with torch.no_grad():
                return compiled(*args)
        except Exception as err:  # no compiler, unsupported platform, ...: the eager path
            _COMPILED["failed"] = True
            warnings.warn(
                f"torch.compile failed ({type(err).__name__}: {str(err)[:200]}); using {eager_name} "
                f"(set {COMPILE_ENV}=0 to skip the attempt)",
                RuntimeWarning,
                stacklevel=3,
            )
    return eager()


def l1_numerators(a: Tensor, b: Tensor) -> Tensor:
    """``[N x w x h]`` twice -> ``[N x w x w]`` with ``out[n, i, j] = sum_r |a[n, i, r] - b[n, j, r]|``.

    ``torch.cdist(p=1)``, or on the CPU for ``w >= COMPILE_MIN_WIDTH`` (when :func:`compile_enabled`)
    the compiled :func:`_l1_columns`, about 6x faster at 288 x 47 (one compilation per process,
    shapes dynamic; results equal to ~1e-6). No gradient: callers differentiate the eager form.
    """
    if a.device.type == "cpu" and a.shape[1] >= COMPILE_MIN_WIDTH and compile_enabled():
        args = (a.transpose(1, 2).contiguous(), b.transpose(1, 2).contiguous())
        return run_compiled("l1", _l1_columns, args, lambda: torch.cdist(a, b, p=1), "eager torch.cdist")
    return torch.cdist(a, b, p=1)


NATIVE_ENV = "PANONAV_TORCH_NATIVE"


def native_enabled() -> bool:
    """Whether CPU float32 tensors may use the native float kernels of ``vpr._native`` (the NSAD
    planes of :func:`scale_plane_stack`, the MinWarping hard-min grid search of
    :mod:`~vpr.holistic.backends.torch_search`). Environment ``PANONAV_TORCH_NATIVE=0`` switches them
    off (e.g. to compare with the eager torch ops, which compute the same values up to float32
    rounding); so does an unbuilt extension."""
    return os.environ.get(NATIVE_ENV, "1").strip() != "0" and _native is not None


_SPARSE_GRAD = 1 / 64  # backward of the stack goes entry by entry below this fraction of nonzero grads


class _NSAD(torch.autograd.Function):
    """:func:`_nsad_dense` with a backward that skips the zeros of the incoming gradient.

    Training through hard minima sends a gradient to about ``w`` of the ``K w^2`` stack entries per
    pair (one winner per column); then the gradient is computed for just those entries, from
    ``dD/da_r = (sign(a_r - b_r) - D sign(a_r)) / (c den)`` (and the same for ``b`` with
    ``-sign(a_r - b_r)``), the subgradient 0 at equal values as ``cdist`` has. A denser gradient
    (soft minima) is differentiated through :func:`_nsad_dense` again.
    """

    @staticmethod
    def forward(ctx, a: Tensor, b: Tensor) -> Tensor:
        ctx.save_for_backward(a, b)
        bs, k, c, w, h = a.shape
        if a.device.type == "cpu" and a.dtype == torch.float32 and native_enabled():
            # numerators, denominators and the channel mean in one native pass
            d = _native.nsad_planes(a.reshape(-1, w, h), b.reshape(-1, w, h), c, EPS, torch.get_num_threads())
            return torch.from_numpy(d).view(bs, k, w, w)
        num = l1_numerators(a.reshape(-1, w, h), b.reshape(-1, w, h)).view(bs, k, c, w, w)
        return _nsad_dense(a, b, num)

    @staticmethod
    def backward(ctx, grad: Tensor):
        a, b = ctx.saved_tensors
        nz = _nonzero(grad)
        if nz.shape[0] > _SPARSE_GRAD * grad.numel():
            with torch.enable_grad():
                ad, bd = a.detach().requires_grad_(True), b.detach().requires_grad_(True)
                return torch.autograd.grad(_nsad_dense(ad, bd), (ad, bd), grad)
        bb, kk, ii, jj = nz.unbind(1)
        g = grad[bb, kk, ii, jj]
        ca, cb = a[bb, kk, :, ii], b[bb, kk, :, jj]  # [n x c x h]
        den = ca.abs().sum(-1) + cb.abs().sum(-1) + EPS  # [n x c]
        diff = torch.sign(ca - cb)
        dist = ((ca - cb).abs().sum(-1) / den).unsqueeze(-1)
        scale = (g[:, None] / (a.shape[2] * den)).unsqueeze(-1)
        ga = torch.zeros_like(a).permute(0, 1, 3, 2, 4)  # [B, K, w, c, h] view
        gb = torch.zeros_like(b).permute(0, 1, 3, 2, 4)
        ga.index_put_((bb, kk, ii), scale * (diff - dist * torch.sign(ca)), accumulate=True)
        gb.index_put_((bb, kk, jj), scale * (-diff - dist * torch.sign(cb)), accumulate=True)
        return ga.permute(0, 1, 3, 2, 4), gb.permute(0, 1, 3, 2, 4)


def _nonzero(x: Tensor) -> Tensor:
    """``torch.nonzero(x)`` (int64 ``[n x ndim]``, row-major order); for a CPU float32 tensor one native
    vector pass over it (``torch.nonzero`` takes about 1 ms for a 288-column stack)."""
    if x.device.type == "cpu" and x.dtype == torch.float32 and native_enabled():
        flat = torch.from_numpy(_native.nonzero_positions(x.contiguous().view(-1)))
        return torch.stack(torch.unravel_index(flat, x.shape), 1)
    return torch.nonzero(x)


def _nsad(a: Tensor, b: Tensor) -> Tensor:
    """``[B x K x c x w x h]`` twice -> NSAD ``[B x K x w x w]`` averaged over channels."""
    return _NSAD.apply(a, b)


def scale_plane_stack(
    snapshot: Tensor, current: Tensor, tables: MagnificationTables, distance: str = "nsad"
) -> Tensor:
    """Distances between all column pairs on every scale plane.

    Args:
        snapshot: float ``[B x c x h x w]``, the snapshots S (edge-filtered for the default method).
        current: float ``[B x c x h x w]``, the current views C; same shape, dtype and device.
        tables: magnification lookups for rows of height ``h`` (``row0``: int ``[K x h]``).
        distance: ``"nsad"``, ``"nsada"`` (NSAD of absolute values) or ``"mean"`` (their average).

    Returns:
        ``[B x K x w x w]`` in ``[0, 1]``, dtype of the inputs: ``stack[b, k, i, j] = D_k`` between
        column ``i`` of S and column ``j`` of C after plane ``k``'s magnification.

    Example:
        >>> from vpr.data.formats import get_format
        >>> from vpr.holistic.scale_planes import magnification_tables, minwarping_scales
        >>> tab = magnification_tables(get_format("pano288").edge_filtered().elevations, minwarping_scales())
        >>> scale_plane_stack(torch.rand(2, 1, 47, 16), torch.rand(2, 1, 47, 16), tab).shape
        torch.Size([2, 9, 16, 16])
    """
    check_images("snapshot", snapshot)
    check_images("current", current)
    if (
        current.shape != snapshot.shape
        or current.dtype != snapshot.dtype
        or current.device != snapshot.device
    ):
        raise ValueError(
            f"current: expected the snapshot's shape {tuple(snapshot.shape)}, dtype {snapshot.dtype} and "
            f"device {snapshot.device}, got {tuple(current.shape)}, {current.dtype}, {current.device}"
        )
    if distance not in DISTANCES:
        raise ValueError(f"distance: unknown {distance!r}; expected one of {list(DISTANCES)}")
    spec_s, spec_c = _magnify_tensors(tables, snapshot.shape[2], snapshot.device, snapshot.dtype)
    a, b = _planes(snapshot, spec_s), _planes(current, spec_c)
    if distance == "nsad":
        return _nsad(a, b)
    if distance == "nsada":
        return _nsad(a.abs(), b.abs())
    return 0.5 * (_nsad(a, b) + _nsad(a.abs(), b.abs()))


# ---------------------------------------------------------------------------------- Visual Compass


def shear_index(w: int, device: torch.device) -> Tensor:
    """int64 ``[w x w]``: ``(i + delta) mod w`` at ``[i, delta]`` (cached)."""
    key = ("shear", w, str(device))
    hit = _SHEARS.get(key)
    if hit is None:
        ar = torch.arange(w, device=device)
        hit = _SHEARS[key] = (ar[:, None] + ar[None, :]) % w
    return hit


_SHEARS: dict[tuple, Tensor] = {}


def shear(x: Tensor) -> Tensor:
    """``[... x w x w]`` -> ``[... x w x w]`` with ``out[..., i, delta] = x[..., i, (i + delta) mod w]``."""
    w = x.shape[-1]
    return torch.gather(x, -1, shear_index(w, x.device).expand(x.shape))  # in range: no wrapping


def compass_sums(stack: Tensor, temperature: float | None = None) -> Tensor:
    """Compass sums ``c(s) = sum_i min_k D_k(i, (i - s) mod w)`` for every column shift ``s``.

    Args:
        stack: float ``[B x K x w x w]`` from :func:`scale_plane_stack`.
        temperature: ``None`` for the hard min over planes, else the soft-min temperature.

    Returns:
        ``[B x w]``, entry ``s`` the sum over the ``w`` columns (range ``[0, w]``).
    """
    check_stack(stack)
    w = stack.shape[-1]
    per_delta = shear(softmin(stack, temperature, 1)).sum(1)  # [B, w] indexed by delta = -s
    return per_delta[:, (-torch.arange(w, device=stack.device)) % w]


def compass(
    snapshot: Tensor,
    current: Tensor,
    tables: MagnificationTables,
    distance: str = "nsad",
    temperature: Temperature = None,
) -> tuple[Tensor, Tensor]:
    """Visual Compass: best column shift and its normalised distance, per batch item.

    Args:
        snapshot, current: float ``[B x c x h x w]`` (see :func:`scale_plane_stack`).
        tables: magnification lookups (the compass default: ``compass_scales()``, 7 planes).
        distance: ``"nsad"``, ``"nsada"`` or ``"mean"``.
        temperature: ``None`` (hard minima), ``T`` or ``(T_planes, T_shifts)``; with a shift
            temperature the distance is ``softmin_s(c(s)) / w``.

    Returns:
        ``psi_col``: int64 ``[B]``, ``argmin_s c(s)`` (lowest ``s`` on ties; the angle is
        ``2*pi*psi_col/w`` wrapped to ``[-pi, pi)``); ``distance``: ``[B]``, ``c(psi_col) / w``.
    """
    t_planes, t_shifts = temperatures(temperature)
    sums = compass_sums(scale_plane_stack(snapshot, current, tables, distance), t_planes)
    w = sums.shape[1]
    psi_col = sums.detach().argmin(1)
    if t_shifts is None:
        dist = sums.gather(1, psi_col[:, None])[:, 0]
    else:
        dist = softmin(sums, t_shifts, 1)
    return psi_col, dist / w
