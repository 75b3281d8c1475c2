"""Nearest-neighbour search of descriptors: exact numpy below a size threshold, faiss above.

Similarity is the inner product (cosine for the unit descriptors of :mod:`vpr.learning.retrieval.model`),
larger = more similar; the top ``k = 10`` map images are returned per query (paper 000). faiss-cpu
(``pip install faiss-cpu``) is used when installed and the map holds at least ``faiss_threshold``
descriptors (``IndexFlatIP``: exact as well, faster for large maps); the numpy path breaks ties by the
lower map index (like :func:`vpr.metrics.retrieval.top_k`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["DescriptorIndex", "faiss_available", "TOP_K", "FAISS_THRESHOLD"]

TOP_K = 10
FAISS_THRESHOLD = 5000


def faiss_available() -> bool:
    """Whether ``import faiss`` works."""
    try:
        import faiss  # noqa: F401
    except ImportError:
        return False
    return True


def _check(name: str, x: np.ndarray, dim: int | None = None) -> np.ndarray:
    arr = np.ascontiguousarray(np.asarray(x, dtype=np.float32))
    if arr.ndim != 2 or arr.shape[0] < 1 or (dim is not None and arr.shape[1] != dim):
        want = f"[N x {dim}]" if dim else "[N x D]"
        raise ValueError(f"{name}: expected a float array {want} with N >= 1, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: expected finite values")
    return arr


class DescriptorIndex:
    """Map descriptors ``[N x D]`` searchable by inner product.

    Args:
        maps: float ``[N x D]``.
        backend: ``"auto"`` (faiss if installed and ``N >= faiss_threshold``), ``"numpy"`` or
            ``"faiss"`` (``ImportError`` with the install command if missing).
    """

    def __init__(
        self, maps: np.ndarray, backend: str = "auto", faiss_threshold: int = FAISS_THRESHOLD
    ) -> None:
        self.maps = _check("maps", maps)
        if backend not in ("auto", "numpy", "faiss"):
            raise ValueError(f"backend: expected 'auto', 'numpy' or 'faiss', got {backend!r}")
        if backend == "auto":
            backend = "faiss" if len(self.maps) >= faiss_threshold and faiss_available() else "numpy"
        self.backend = backend
        self._index = None
        if backend == "faiss":
            try:
                import faiss
            except ImportError as exc:
                raise ImportError("the faiss backend needs faiss-cpu: pip install faiss-cpu") from exc
            self._index = faiss.IndexFlatIP(self.maps.shape[1])
            self._index.add(self.maps)

    def search(self, queries: np.ndarray, k: int = TOP_K) -> tuple[np.ndarray, np.ndarray]:
        """The ``k`` most similar map images of each query.

        Returns:
            ``(similarity float32 [Q x k'], index int64 [Q x k'])`` with ``k' = min(k, N)``, best first.
        """
        q = _check("queries", queries, self.maps.shape[1])
        if int(k) < 1:
            raise ValueError(f"k must be >= 1, got {k}")
        k = min(int(k), len(self.maps))
        if self._index is not None:
            sim, idx = self._index.search(q, k)
            return sim.astype(np.float32), idx.astype(np.int64)
        sim = q @ self.maps.T
        idx = np.argsort(-sim, axis=1, kind="stable")[:, :k]
        return np.take_along_axis(sim, idx, axis=1).astype(np.float32), idx.astype(np.int64)
