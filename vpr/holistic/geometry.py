"""What the Visual Compass and MinWarping share: image geometry, runtime options, parameter tables.

- :class:`MethodGeometry`: the raw panoramas' format, the row elevations and the preprocessing a
  method applies before its backend (validation of raw images included).
- :class:`RuntimeOptions`: where and how a method runs (backend name, torch device, batch threads),
  kept apart from the method's parameters (:class:`vpr.holistic.minwarping.MinWarpingParams`,
  :class:`vpr.holistic.compass.CompassParams`), which decide its results.
- :func:`params_from_dict`: a parameter dataclass from a plain dict (configs), unknown keys
  rejected with the valid ones listed.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Any, TypeVar

import numpy as np

from vpr.checks import check_informative, check_panorama, check_panorama_batch, check_same_geometry
from vpr.data.formats import PanoramaFormat, get_format
from vpr.holistic.backends import check_backend
from vpr.holistic.backends.base import check_threads
from vpr.holistic.distances import check_distance
from vpr.holistic.preprocessing import Preprocessing

__all__ = ["MethodGeometry", "RuntimeOptions", "QUERY_ROLES", "params_from_dict"]

QUERY_ROLES: tuple[str, ...] = ("current", "snapshot")

P = TypeVar("P")


@dataclass(frozen=True)
class RuntimeOptions:
    """Where a method runs; never changes its results beyond the backend's documented precision.

    Attributes:
        backend: a registered backend name (:func:`vpr.holistic.backends.backend_names`).
        device: torch device of the torch backend (``"cpu"``, ``"cuda"``, ...).
        threads: worker threads of batched native calls (0 = all cores).
    """

    backend: str = "native"
    device: str = "cpu"
    threads: int = 0

    def __post_init__(self) -> None:
        check_backend(self.backend)
        if not isinstance(self.device, str) or not self.device:
            raise TypeError(f"device: expected a torch device name (str), got {self.device!r}")
        if self.device.startswith("cuda"):
            import torch

            if not torch.cuda.is_available():
                raise ValueError(f"device {self.device!r}: no CUDA GPU is available to torch "
                                 f"(torch {torch.__version__}); expected device='cpu'")
        check_threads(self.threads)


def params_from_dict(cls: type[P], values: dict[str, Any], base: P | None = None) -> P:
    """``base`` (default ``cls()``) with the fields in ``values`` replaced.

    Raises:
        ValueError: a key of ``values`` is not a field of ``cls`` (the message lists the fields).
    """
    valid = [f.name for f in fields(cls)]
    unknown = sorted(set(values) - set(valid))
    if unknown:
        raise ValueError(f"unknown {cls.__name__} parameter(s) {unknown}; valid parameters are {valid}")
    return replace(cls() if base is None else base, **values)


@dataclass(frozen=True)
class MethodGeometry:
    """Raw image geometry of a method and what it does to images before the distances.

    Attributes:
        fmt: the raw panoramas' format (width, channels, row elevations).
        prep: the preprocessing (edge filter by default).
    """

    fmt: PanoramaFormat
    prep: Preprocessing

    @classmethod
    def build(
        cls,
        format: str | PanoramaFormat,  # noqa: A002  (the parameter's public name)
        elevations: tuple[float, ...] | np.ndarray | None,
        prep: Preprocessing,
    ) -> MethodGeometry:
        """Resolve a format name (or object) and optional custom row elevations (radians)."""
        fmt = get_format(format) if isinstance(format, str) else format
        if not isinstance(fmt, PanoramaFormat):
            raise TypeError(f"format: got {type(format).__name__}; expected a format name or PanoramaFormat")
        if elevations is not None:
            fmt = fmt.with_height(np.asarray(elevations, dtype=np.float64))
        if prep.edge_filter and fmt.height < 3:
            raise ValueError(f"format {fmt.name!r}: need >= 3 rows for the edge filter, got {fmt.height}")
        return cls(fmt=fmt, prep=prep)

    @classmethod
    def from_params(cls, p: Any) -> MethodGeometry:
        """Check a method's ``distance`` and build its geometry from ``format``, ``elevations``,
        ``equalize``, ``prefilter``, ``edge_filter`` and ``edge_clip``."""
        check_distance(p.distance)
        prep = Preprocessing(equalize=p.equalize, prefilter=p.prefilter, edge_filter=p.edge_filter,
                             edge_clip=p.edge_clip)
        return cls.build(p.format, p.elevations, prep)

    @property
    def elevations(self) -> np.ndarray:
        """float64 ``[h']``: row elevations of the preprocessed images (what the tables use)."""
        return self.prep.output_elevations(self.fmt.elevations)

    def image(self, name: str, image: object) -> np.ndarray:
        """Validate one raw panorama against the format and preprocess it -> float32 ``[h', w, c]``."""
        arr = check_panorama(name, image, height=self.fmt.height, width=self.fmt.width, unit_range=True)
        n_ch = 1 if arr.ndim == 2 else arr.shape[2]
        if n_ch != self.fmt.channels:
            raise ValueError(f"argument {name!r}: got shape {tuple(arr.shape)}, dtype {arr.dtype}; "
                             f"expected {self.fmt.channels} channel(s) for format {self.fmt.name!r}")
        return self.prep(arr, name)

    def pair(self, snapshot: object, current: object) -> tuple[np.ndarray, np.ndarray]:
        """Validate and preprocess a snapshot / current pair."""
        s = self.image("snapshot", snapshot)
        c = self.image("current", current)
        check_informative("snapshot", np.asarray(snapshot))
        check_informative("current", np.asarray(current))
        return s, c

    def batch(self, query: object, maps: object) -> tuple[np.ndarray, np.ndarray]:
        """Validate and preprocess a query and ``[N, h, w(, c)]`` maps (-> ``[h', w, c]``, ``[N, ...]``)."""
        q_raw = check_panorama("query", query, height=self.fmt.height, width=self.fmt.width,
                               unit_range=True)
        m_raw = check_panorama_batch("maps", maps, like=q_raw, unit_range=True)
        q = self.image("query", q_raw)
        check_same_geometry("query", q_raw, "maps[0]", m_raw[0])
        return q, self.prep.batch(m_raw)
