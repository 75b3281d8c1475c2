"""Visual Compass: the relative orientation of two panoramas from the scale-plane stack.

For every column shift ``s`` the compass sum is ``c(s) = sum_i min_k D_k(i, (i - s) mod w)``
(column ``i`` of the snapshot S against column ``i - s`` of the current view C, minimum over the
scale planes); ``psi_col = argmin_s c(s)``, ``psi = 2*pi*psi_col/w`` wrapped to ``[-pi, pi)`` and
the distance is ``c(psi_col) / w`` in [0, 1] (DESIGN.md "Holistic methods"). Defaults: 7 scale
factors 0.5 .. 2.0, NSAD on edge-filtered images, format ``pano288``, native backend.

This module also holds what the compass and :mod:`vpr.holistic.minwarping` share: the image geometry of a
method (:class:`MethodGeometry`: format, row elevations, preprocessing) and :func:`wrap_angle`.

Example:
    >>> import numpy as np
    >>> from vpr.holistic.synthetic import random_scene, render
    >>> img = render(random_scene(0), 0.0, 0.0, 0.0)
    >>> r = VisualCompass(backend="numpy").estimate(img, np.roll(img, 10, axis=1))
    >>> r.psi_col
    278
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from vpr.checks import check_choice, check_panorama, check_panorama_batch, check_same_geometry
from vpr.data.formats import PanoramaFormat, get_format
from vpr.holistic.distances import check_distance
from vpr.holistic.preprocessing import Preprocessing
from vpr.holistic.scale_planes import compass_scales, magnification_tables

__all__ = ["BACKENDS", "QUERY_ROLES", "CompassResult", "MethodGeometry", "VisualCompass", "wrap_angle"]

BACKENDS: tuple[str, ...] = ("native", "torch", "numpy")
QUERY_ROLES: tuple[str, ...] = ("current", "snapshot")


def wrap_angle(angle: float | np.ndarray) -> float | np.ndarray:
    """Wrap radians to ``[-pi, pi)``."""
    out = (np.asarray(angle, dtype=np.float64) + np.pi) % (2 * np.pi) - np.pi
    return float(out) if np.ndim(out) == 0 else out


def column_angle(col: int | np.ndarray, w: int) -> float | np.ndarray:
    """Column index (any integer, taken mod ``w``) -> angle ``2*pi*col/w`` wrapped to ``[-pi, pi)``."""
    return wrap_angle(2 * np.pi * (np.asarray(col) % w) / w)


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
        """Check a method's shared parameters (``distance``, ``backend``) and build its geometry
        from ``format``, ``elevations``, ``equalize``, ``prefilter`` and ``edge_filter``."""
        check_distance(p.distance)
        check_choice("backend", p.backend, BACKENDS)
        prep = Preprocessing(equalize=p.equalize, prefilter=p.prefilter, edge_filter=p.edge_filter)
        return cls.build(p.format, p.elevations, prep)

    @property
    def elevations(self) -> np.ndarray:
        """float64 ``[h']``: row elevations of the preprocessed images (what the tables use)."""
        return self.prep.output_elevations(self.fmt.elevations)

    def image(self, name: str, image: object) -> np.ndarray:
        """Validate one raw panorama against the format and preprocess it -> float32 ``[h', w, c]``."""
        arr = check_panorama(name, image, height=self.fmt.height, width=self.fmt.width)
        n_ch = 1 if arr.ndim == 2 else arr.shape[2]
        if n_ch != self.fmt.channels:
            raise ValueError(f"argument {name!r}: got shape {tuple(arr.shape)}, dtype {arr.dtype}; "
                             f"expected {self.fmt.channels} channel(s) for format {self.fmt.name!r}")
        return self.prep(arr, name)

    def pair(self, snapshot: object, current: object) -> tuple[np.ndarray, np.ndarray]:
        """Validate and preprocess a snapshot / current pair."""
        s = self.image("snapshot", snapshot)
        c = self.image("current", current)
        return s, c

    def batch(self, query: object, maps: object) -> tuple[np.ndarray, np.ndarray]:
        """Validate and preprocess a query and ``[N, h, w(, c)]`` maps (-> ``[h', w, c]``, ``[N, ...]``)."""
        q_raw = check_panorama("query", query, height=self.fmt.height, width=self.fmt.width)
        m_raw = check_panorama_batch("maps", maps, like=q_raw)
        q = self.image("query", q_raw)
        check_same_geometry("query", q_raw, "maps[0]", m_raw[0])
        return q, self.prep.batch(m_raw)


@dataclass(frozen=True)
class CompassResult:
    """Visual Compass estimate.

    Attributes:
        psi: relative orientation ``yaw_C - yaw_S`` in radians, ``[-pi, pi)``.
        psi_col: the same in columns, ``0 .. w-1``.
        distance: ``c(psi_col) / w`` in [0, 1].
    """

    psi: float
    psi_col: int
    distance: float


@dataclass(frozen=True)
class CompassParams:
    """Defaults of :class:`VisualCompass` (unknown keys are rejected with this list)."""

    n_planes: int = 7
    max_factor: float = 2.0
    distance: str = "nsad"
    edge_filter: bool = True
    equalize: bool = False
    prefilter: int = 0
    format: str | PanoramaFormat = "pano288"
    elevations: tuple[float, ...] | None = None
    backend: str = "native"
    threads: int = 0
    device: str = "cpu"


def native_backend():
    """Import :mod:`vpr.holistic.backends.native`; ``ValueError`` with the fix if the extension is not
    built."""
    try:
        native = importlib.import_module("vpr.holistic.backends.native")
    except ImportError as exc:
        raise ValueError(
            f"backend 'native' is unavailable ({exc}); build the extension with "
            "`pip install --no-build-isolation -e .` or pass backend='torch' or backend='numpy'"
        ) from exc
    return native


def make_params(cls, params: dict):
    """Instantiate the frozen dataclass ``cls`` from ``params``, rejecting unknown keys."""
    valid = [f.name for f in fields(cls)]
    unknown = sorted(set(params) - set(valid))
    if unknown:
        raise ValueError(f"unknown parameter(s) {unknown}; valid parameters are {valid}")
    return cls(**params)


class VisualCompass:
    """Visual Compass with scale planes (see the module docstring); ``**params``: :class:`CompassParams`."""

    def __init__(self, **params) -> None:
        self.params: CompassParams = make_params(CompassParams, params)
        p = self.params
        self.geometry = MethodGeometry.from_params(p)
        self.scales = compass_scales(p.n_planes, p.max_factor)
        self.tables = magnification_tables(self.geometry.elevations, self.scales)
        self._native = None
        if p.backend == "native":
            g = self.geometry
            self._native = native_backend().NativeCompass(
                g.elevations, g.fmt.width, g.fmt.channels, self.scales, p.distance
            )

    @property
    def width(self) -> int:
        """Image width ``w``."""
        return self.geometry.fmt.width

    def _sums(self, s: np.ndarray, c: np.ndarray) -> np.ndarray:
        """float64 ``[w]`` compass sums of one preprocessed pair (per-channel mean distances)."""
        backend = self.params.backend
        if backend == "numpy":
            from vpr.holistic import reference as ref

            return ref.compass_sums(ref.scale_plane_stack(s, c, self.tables, self.params.distance))
        if backend == "torch":
            import torch

            from vpr.holistic.backends import torch_planes as wt

            dev = torch.device(self.params.device)
            st = torch.from_numpy(s).permute(2, 0, 1)[None].to(dev)
            ct = torch.from_numpy(c).permute(2, 0, 1)[None].to(dev)
            with torch.no_grad():
                stack = wt.scale_plane_stack(st, ct, self.tables, self.params.distance)
                return wt.compass_sums(stack)[0].double().cpu().numpy()
        self._native.stack(s, c)
        return np.asarray(self._native.compass_sums(), np.float64) / self._channel_norm

    @property
    def _channel_norm(self) -> float:
        # The native kernel sums the per-channel distances (D in [0, c]); the contract averages them.
        return float(self.geometry.fmt.channels)

    def estimate(self, snapshot: np.ndarray, current: np.ndarray) -> CompassResult:
        """Relative orientation of ``current`` w.r.t. ``snapshot``.

        Args:
            snapshot, current: raw panoramas ``[h, w]`` / ``[h, w, c]`` of the format, uint8 or
                float32 in [0, 1]; preprocessing is applied here.
        """
        s, c = self.geometry.pair(snapshot, current)
        sums = self._sums(s, c)
        col = int(np.argmin(sums))
        dist = float(sums[col] / self.width)
        return CompassResult(psi=column_angle(col, self.width), psi_col=col, distance=dist)

    def distances(
        self, query: np.ndarray, maps: np.ndarray, query_role: str = "current", return_psi: bool = False
    ):
        """Compass distance of one query to each of N map images.

        Args:
            query: raw panorama ``[h, w(, c)]``.
            maps: raw panoramas ``[N, h, w(, c)]`` (or a list), same dtype kinds as ``estimate``.
            query_role: ``"current"`` (maps are the snapshots) or ``"snapshot"``.
            return_psi: also return psi per map.

        Returns:
            float32 ``[N]`` distances in [0, 1]; with ``return_psi`` also float64 ``[N]`` psi (rad,
            the orientation of the current view w.r.t. the snapshot in each pair).
        """
        check_choice("query_role", query_role, QUERY_ROLES)
        q, m = self.geometry.batch(query, maps)
        q_snap = query_role == "snapshot"
        if self._native is not None:
            cols, dist = self._native.compass_batch(q, m, q_snap, self.params.threads)
            cols = np.asarray(cols, np.int64)
            dist = np.asarray(dist, np.float32) / np.float32(self._channel_norm)
        else:
            cols = np.empty(len(m), np.int64)
            dist = np.empty(len(m), np.float32)
            for n, img in enumerate(m):
                sums = self._sums(q, img) if q_snap else self._sums(img, q)
                cols[n] = int(np.argmin(sums))
                dist[n] = sums[cols[n]] / self.width
        return (dist, column_angle(cols, self.width)) if return_psi else dist
