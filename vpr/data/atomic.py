"""Atomic file writes: what a crash leaves behind is the old file or the new one, never a part.

Used by everything that writes results people keep (datasets, checkpoints, reports): the data go
to a temporary file in the same folder (``.<name>.tmp-<pid>``), are flushed and fsync-ed, and the
file is moved into place with ``os.replace``.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["TMP_MARK", "atomic_write_bytes", "is_temporary"]

#: marks the temporary files of :func:`atomic_write_bytes` (``.<name>.tmp-<pid>``)
TMP_MARK = ".tmp-"


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (parent folders are created)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}{TMP_MARK}{os.getpid()}")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def is_temporary(name: str) -> bool:
    """Whether a file name is a (possibly stale) temporary file of :func:`atomic_write_bytes`."""
    return name.startswith(".") and TMP_MARK in name
