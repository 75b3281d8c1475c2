"""Boundary checks for arrays entering :mod:`vpr` (kornia ``core/check`` style).

Every public entry point validates its arguments here once; inside, the code trusts the types.
The helpers raise ``TypeError`` when an argument is not an array at all and ``ValueError`` when its
shape, dtype or values are wrong, always in the form::

    argument 'snapshot': got shape (48, 287), dtype uint8; expected [h, w] or [h, w, c] ...

Example:
    >>> import numpy as np
    >>> check_panorama("snapshot", np.zeros((48, 288), np.uint8)).shape
    (48, 288)
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np

__all__ = [
    "PANORAMA_DTYPES",
    "describe",
    "check_array",
    "check_panorama",
    "check_panorama_batch",
    "check_informative",
    "ConstantImageWarning",
    "check_same_geometry",
    "check_divisible",
    "check_choice",
    "check_int",
    "check_number",
]

#: dtypes accepted for panoramas: raw 8-bit images or float32 in [0, 1] (or preprocessed, signed).
PANORAMA_DTYPES: tuple[np.dtype, ...] = (np.dtype(np.uint8), np.dtype(np.float32))


def describe(array: np.ndarray) -> str:
    """``"shape (h, w), dtype float32"`` for error messages."""
    return f"shape {tuple(array.shape)}, dtype {array.dtype}"


def check_array(name: str, value: object) -> np.ndarray:
    """Return ``value`` as a numpy array; ``TypeError`` if it is not array-like numbers."""
    if isinstance(value, np.ndarray):
        return value
    if hasattr(value, "detach") and hasattr(value, "cpu"):  # a torch tensor
        return value.detach().cpu().numpy()
    if isinstance(value, (list, tuple)):
        arr = np.asarray(value)
        if arr.dtype.kind in "biuf":
            return arr
    raise TypeError(f"argument {name!r}: got {type(value).__name__}; expected a numpy array")


def _check_values(name: str, arr: np.ndarray, finite: bool, unit_range: bool = False) -> None:
    if finite and arr.dtype.kind == "f" and not np.all(np.isfinite(arr)):
        bad = int(np.count_nonzero(~np.isfinite(arr)))
        raise ValueError(f"argument {name!r}: got {describe(arr)} with {bad} NaN/inf values; "
                         "expected finite values")
    if unit_range and arr.dtype.kind == "f" and arr.size:
        lo, hi = float(arr.min()), float(arr.max())
        if lo < -1e-6 or hi > 1.0 + 1e-6:
            raise ValueError(f"argument {name!r}: got {describe(arr)} with values in [{lo:.4g}, "
                             f"{hi:.4g}]; expected float values in [0, 1] (or uint8)")


class ConstantImageWarning(UserWarning):
    """A panorama has one value everywhere: it carries no information (any estimate is arbitrary)."""


def check_informative(name: str, arr: np.ndarray, *, strict: bool = False) -> None:
    """Warn (:class:`ConstantImageWarning`), or with ``strict`` raise ``ValueError``, when the
    panorama ``arr`` is constant (e.g. an all-black image)."""
    if arr.size and float(arr.min()) == float(arr.max()):
        msg = (f"argument {name!r}: every pixel is {arr.flat[0].item()!r} ({describe(arr)}); a constant "
               "image carries no information, so the estimate would be arbitrary")
        if strict:
            raise ValueError(msg)
        warnings.warn(msg, ConstantImageWarning, stacklevel=3)


def check_panorama(
    name: str,
    value: object,
    *,
    dtypes: Sequence[np.dtype] = PANORAMA_DTYPES,
    height: int | None = None,
    width: int | None = None,
    channels: int | None = None,
    finite: bool = True,
    unit_range: bool = False,
) -> np.ndarray:
    """Validate one panorama ``[h, w]`` or ``[h, w, c]`` and return it as an array.

    Args:
        name: the argument's name, quoted in the error.
        value: the array.
        dtypes: accepted dtypes (default uint8 and float32).
        height, width, channels: required sizes (``None`` = any; grey ``[h, w]`` has 1 channel).
        finite: reject NaN / inf in float input.
        unit_range: float input must lie in [0, 1] (raw panoramas; not edge-filtered ones).

    Raises:
        TypeError: ``value`` is not an array.
        ValueError: wrong number of dimensions, size, dtype, or non-finite values.
    """
    arr = check_array(name, value)
    want = "[h, w] or [h, w, c]"
    if height is not None or width is not None:
        want = f"[{height or 'h'}, {width or 'w'}] or [{height or 'h'}, {width or 'w'}, c]"
    if arr.ndim not in (2, 3) or arr.shape[0] < 2 or arr.shape[1] < 2 or (arr.ndim == 3 and arr.shape[2] < 1):
        raise ValueError(f"argument {name!r}: got {describe(arr)}; expected {want}")
    if height is not None and arr.shape[0] != height or width is not None and arr.shape[1] != width:
        raise ValueError(f"argument {name!r}: got {describe(arr)}; expected {want}")
    n_ch = 1 if arr.ndim == 2 else arr.shape[2]
    if channels is not None and n_ch != channels:
        raise ValueError(f"argument {name!r}: got {describe(arr)}; expected {channels} channel(s)")
    if arr.dtype not in tuple(np.dtype(d) for d in dtypes):
        names = ", ".join(str(np.dtype(d)) for d in dtypes)
        raise ValueError(f"argument {name!r}: got {describe(arr)}; expected dtype {names}")
    _check_values(name, arr, finite, unit_range)
    return arr


def check_panorama_batch(
    name: str,
    value: object,
    *,
    like: np.ndarray,
    dtypes: Sequence[np.dtype] = PANORAMA_DTYPES,
    finite: bool = True,
    unit_range: bool = False,
) -> np.ndarray:
    """Validate a batch of panoramas ``[N, h, w]`` / ``[N, h, w, c]`` matching one image ``like``.

    A list of panoramas is stacked. ``like`` is an already validated panorama; the batch must have
    its ``h, w`` and channel count (``[h, w]`` and ``[h, w, 1]`` count as the same).
    """
    if isinstance(value, (list, tuple)) and value and isinstance(value[0], np.ndarray):
        value = np.stack(value)
    arr = check_array(name, value)
    n_ch = 1 if like.ndim == 2 else like.shape[2]
    ok_nd = arr.ndim in (3, 4) and arr.shape[1:3] == like.shape[:2]
    if ok_nd:
        ok_nd = (arr.ndim == 3 and n_ch == 1) or (arr.ndim == 4 and arr.shape[3] == n_ch)
    if not ok_nd or arr.shape[0] < 1:
        h, w = like.shape[:2]
        want = f"[N, {h}, {w}]" if n_ch == 1 else f"[N, {h}, {w}, {n_ch}]"
        raise ValueError(f"argument {name!r}: got {describe(arr)}; expected {want} (N >= 1)")
    if arr.dtype not in tuple(np.dtype(d) for d in dtypes):
        names = ", ".join(str(np.dtype(d)) for d in dtypes)
        raise ValueError(f"argument {name!r}: got {describe(arr)}; expected dtype {names}")
    _check_values(name, arr, finite, unit_range)
    return arr


def check_same_geometry(name_a: str, a: np.ndarray, name_b: str, b: np.ndarray) -> None:
    """``ValueError`` unless panoramas ``a`` and ``b`` have the same ``h, w`` and channel count."""
    ca = 1 if a.ndim == 2 else a.shape[2]
    cb = 1 if b.ndim == 2 else b.shape[2]
    if a.shape[:2] != b.shape[:2] or ca != cb:
        raise ValueError(f"arguments {name_a!r} and {name_b!r} differ: got {describe(a)} and "
                         f"{describe(b)}; expected the same height, width and channels")


def check_divisible(name: str, width: int, divisor_name: str, divisor: int) -> None:
    """``ValueError`` unless ``width`` is a positive multiple of ``divisor``."""
    if divisor < 1 or width % divisor:
        raise ValueError(f"{name} {width} is not a multiple of {divisor_name}={divisor}; "
                         f"expected {divisor_name} to divide the image width")


def check_int(name: str, value: object, lo: int | None = None) -> int:
    """``value`` if it is an ``int`` (not a bool) ``>= lo``; ``TypeError`` / ``ValueError`` naming it."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name}: expected an integer, got {value!r} ({type(value).__name__})")
    if lo is not None and value < lo:
        raise ValueError(f"{name}: expected an integer >= {lo}, got {value!r}")
    return int(value)


def check_number(name: str, value: object, lo: float | None = None, hi: float | None = None) -> float:
    """``value`` if it is a finite real number in ``[lo, hi]``; ``TypeError`` / ``ValueError``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name}: expected a number, got {value!r} ({type(value).__name__})")
    v = float(value)
    if not np.isfinite(v) or (lo is not None and v < lo) or (hi is not None and v > hi):
        rng = (f" in [{lo}, {hi}]" if lo is not None and hi is not None else f" >= {lo}" if lo is not None
               else f" <= {hi}" if hi is not None else "")
        raise ValueError(f"{name}: expected a finite number{rng}, got {value!r}")
    return v


def check_choice(name: str, value: str, choices: Sequence[str]) -> str:
    """``ValueError`` listing ``choices`` unless ``value`` is one of them."""
    if value not in choices:
        raise ValueError(f"unknown {name} {value!r}; expected one of {list(choices)}")
    return value
