"""On-disk cache of baked atlases, keyed by a hash of everything a bake depends on.

Folder: ``$PANONAV_CACHE/bake`` if the environment variable is set, else
``~/.cache/panonav/bake``. One file per (setting, variant): ``<scene>--<variant>--<key16>.atlas``
holding a small header (magic, version, shape, SHA-256 of the payload) and the float16 atlas.
Files are written atomically (:func:`vpr.data.atomic.atomic_write_bytes`); a file whose header or
checksum does not match is reported as missing (:func:`load` returns None) so the caller re-bakes.
"""

from __future__ import annotations

import hashlib
import json
import os
import struct
from pathlib import Path
from typing import Any

import numpy as np

from vpr.data.atomic import atomic_write_bytes

MAGIC = b"PNAVBAKE"
FORMAT_VERSION = 1
_HEADER = struct.Struct("<8sIII32s")  # magic, version, height, width, sha256 of the payload


def cache_dir() -> Path:
    """The bake cache folder (not created here)."""
    root = os.environ.get("PANONAV_CACHE")
    base = Path(root).expanduser() if root else Path.home() / ".cache" / "panonav"
    return base / "bake"


def bake_key(payload: dict[str, Any]) -> str:
    """Hex SHA-256 of ``payload`` (JSON with sorted keys; tuples as lists)."""
    text = json.dumps(payload, sort_keys=True, default=lambda o: list(o) if isinstance(o, tuple) else str(o))
    return hashlib.sha256(text.encode()).hexdigest()


def cache_path(scene: str, variant: str, key: str) -> Path:
    """File of the atlas of ``scene``/``variant`` with bake key ``key``."""
    safe = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in f"{scene}--{variant}")
    return cache_dir() / f"{safe}--{key[:16]}.atlas"


def save(path: Path, atlas: np.ndarray) -> None:
    """Write float16 ``atlas`` [H, W, 3] atomically with its checksum."""
    a = np.ascontiguousarray(atlas, dtype=np.float16)
    if a.ndim != 3 or a.shape[2] != 3:
        raise ValueError(f"atlas must be [H, W, 3], got {a.shape}")
    body = a.tobytes()
    head = _HEADER.pack(MAGIC, FORMAT_VERSION, a.shape[0], a.shape[1], hashlib.sha256(body).digest())
    atomic_write_bytes(path, head + body)


def load(path: Path, shape: tuple[int, int]) -> np.ndarray | None:
    """The float16 atlas [H, W, 3] in ``path``, or None if absent, of another shape or corrupt."""
    try:
        raw = path.read_bytes()
    except OSError:
        return None
    if len(raw) < _HEADER.size:
        return None
    magic, version, h, w, digest = _HEADER.unpack_from(raw)
    body = raw[_HEADER.size:]
    if magic != MAGIC or version != FORMAT_VERSION or (h, w) != tuple(shape) or len(body) != h * w * 6:
        return None
    if hashlib.sha256(body).digest() != digest:
        return None
    return np.frombuffer(body, dtype=np.float16).reshape(h, w, 3).copy()
