"""Camera response curves: sensor level in [0, 1] -> output level in [0, 1], and back.

- ``srgb``: the IEC 61966-2-1 transfer function (linear toe below 0.0031308, then
  ``1.055 v^(1/2.4) - 0.055``);
- ``gamma``: ``v ** (1 / gamma)``;
- ``linear``: identity;
- ``crf``: a measured inverse response ``g[z]`` (exposure that yields pixel value ``z``, 256
  entries), as ``cv2.createCalibrateDebevec/Robertson().process`` return it (``[256, 1, 3]``
  float32) or as a ``[256]`` / ``[256, 3]`` table in a ``.npy`` or text file. The table is
  normalised so that ``g[255] = 1`` (full scale) and made non-decreasing; the forward curve is
  its linear interpolation (``z(v) = interp(v, g, 0..255) / 255``).

:func:`fusion_response` gives the table Robertson fusion needs to undo a curve
(``[256, 1, 3]``, ``(z + 0.5) / 256`` passed through the inverse curve).
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np

from sim.camera.photometric.params import PhotometricParams

__all__ = ["apply_response", "invert_response", "load_crf", "fusion_response", "srgb_to_linear",
           "linear_to_srgb"]


def _srgb_encode(v: np.ndarray) -> np.ndarray:
    """sRGB encoding of float32 ``v`` already in [0, 1] (float32, same shape)."""
    return np.where(v <= 0.0031308, 12.92 * v,
                    1.055 * np.power(v, np.float32(1 / 2.4)) - 0.055).astype(np.float32, copy=False)


def linear_to_srgb(v: np.ndarray) -> np.ndarray:
    """sRGB encoding of linear values in [0, 1] (float32 in, float32 out, same shape)."""
    return _srgb_encode(np.clip(np.asarray(v, dtype=np.float32), 0.0, 1.0))


def srgb_to_linear(v: np.ndarray) -> np.ndarray:
    """Inverse of :func:`linear_to_srgb` (float32 in [0, 1] in and out)."""
    v = np.clip(np.asarray(v, dtype=np.float32), 0.0, 1.0)
    return np.where(v <= 0.04045, v / 12.92,
                    np.power((v + 0.055) / 1.055, np.float32(2.4))).astype(np.float32)


@lru_cache(maxsize=16)
def _crf_table(path: str) -> np.ndarray:
    p = Path(path)
    try:
        raw = np.load(p) if p.suffix == ".npy" else np.loadtxt(p, delimiter=None if p.suffix != ".csv"
                                                               else ",")
    except (OSError, ValueError) as err:
        raise ValueError(f"crf_file {path!r}: cannot read a response table: {err}") from None
    t = np.asarray(raw, dtype=np.float64)
    if t.shape == (256, 1, 3):
        t = t[:, 0, :]
    if t.ndim == 1:
        t = t[:, None]
    if t.shape not in ((256, 1), (256, 3)):
        raise ValueError(f"crf_file {path!r}: expected 256 entries ([256], [256, 3] or [256, 1, 3]), "
                         f"got shape {tuple(np.shape(raw))}")
    if not np.all(np.isfinite(t)) or np.any(t < 0) or np.any(t[-1] <= 0):
        raise ValueError(f"crf_file {path!r}: entries must be finite, >= 0, with a positive last entry")
    t = np.maximum.accumulate(t / t[-1], axis=0)
    if np.any(t[0] >= 1.0):
        raise ValueError(f"crf_file {path!r}: the response is flat (first entry equals the last)")
    t.setflags(write=False)
    return t


def load_crf(path: str | Path) -> np.ndarray:
    """float64 ``[256, c]`` (c = 1 or 3) normalised, non-decreasing inverse response of a file."""
    return _crf_table(str(path))


def _crf_forward(v: np.ndarray, table: np.ndarray) -> np.ndarray:
    z = np.arange(256, dtype=np.float64) / 255.0
    if table.shape[1] == 1 or v.ndim < 3 or v.shape[-1] != 3:
        g = table.mean(axis=1)
        return np.interp(v, g, z).astype(np.float32)
    return np.stack([np.interp(v[..., c], table[:, c], z) for c in range(3)],
                    axis=-1).astype(np.float32)


def _crf_inverse(y: np.ndarray, table: np.ndarray) -> np.ndarray:
    z = np.arange(256, dtype=np.float64) / 255.0
    if table.shape[1] == 1 or y.ndim < 3 or y.shape[-1] != 3:
        return np.interp(y, z, table.mean(axis=1)).astype(np.float32)
    return np.stack([np.interp(y[..., c], z, table[:, c]) for c in range(3)],
                    axis=-1).astype(np.float32)


def apply_response(level: np.ndarray, params: PhotometricParams) -> np.ndarray:
    """Sensor level float32 ``[h, w]`` / ``[h, w, 3]`` in [0, 1] -> output level in [0, 1]."""
    v = np.clip(np.asarray(level, dtype=np.float32), 0.0, 1.0)
    if params.response == "srgb":
        return _srgb_encode(v)
    if params.response == "gamma":
        return np.power(v, np.float32(1.0 / params.gamma))
    if params.response == "linear":
        return v
    return _crf_forward(v, load_crf(params.crf_file))


def invert_response(output: np.ndarray, params: PhotometricParams) -> np.ndarray:
    """Output level in [0, 1] -> sensor level in [0, 1] (inverse of :func:`apply_response`)."""
    y = np.clip(np.asarray(output, dtype=np.float32), 0.0, 1.0)
    if params.response == "srgb":
        return srgb_to_linear(y)
    if params.response == "gamma":
        return np.power(y, np.float32(params.gamma))
    if params.response == "linear":
        return y
    return _crf_inverse(y, load_crf(params.crf_file))


def fusion_response(params: PhotometricParams) -> np.ndarray:
    """float32 ``[256, 1, 3]`` inverse response of 8-bit codes for ``cv2.createMergeRobertson``:
    code ``z`` -> relative sensor exposure of the bin centre ``(z + 0.5) / 256`` (never zero)."""
    centres = (np.arange(256, dtype=np.float32) + 0.5) / 256.0
    lin = invert_response(np.repeat(centres[:, None], 3, axis=1)[:, None, :], params)
    return np.maximum(lin, np.float32(1e-6)).astype(np.float32)
