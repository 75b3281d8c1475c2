"""Visual Compass: the relative orientation of two panoramas from the scale-plane stack.

For every column shift ``s`` the compass sum is ``c(s) = sum_i min_k D_k(i, (i - s) mod w)``
(column ``i`` of the snapshot S against column ``i - s`` of the current view C, minimum over the
scale planes); ``psi_col = argmin_s c(s)``, ``psi = 2*pi*psi_col/w`` wrapped to ``[-pi, pi)`` and
the distance is ``c(psi_col) / w`` in [0, 1] (DESIGN.md "Holistic methods"). Defaults
(:class:`CompassParams`): 7 scale factors 0.5 .. 2.0, NSAD on edge-filtered images, format
``pano288``; runtime options (backend, device, threads) are separate constructor arguments.

Example:
    >>> import numpy as np
    >>> from vpr.holistic.synthetic import random_scene, render
    >>> img = render(random_scene(0), 0.0, 0.0, 0.0)
    >>> r = VisualCompass(backend="numpy").estimate(img, np.roll(img, 10, axis=1))
    >>> r.psi_col
    278
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vpr.checks import check_choice, check_int, check_number
from vpr.data.angles import column_angle
from vpr.data.formats import PanoramaFormat
from vpr.holistic.backends import make_backend
from vpr.holistic.backends.base import BackendSetup
from vpr.holistic.geometry import QUERY_ROLES, MethodGeometry, RuntimeOptions
from vpr.holistic.scale_planes import compass_scales

__all__ = ["CompassParams", "CompassResult", "VisualCompass"]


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
    """Parameters of :class:`VisualCompass` (they decide its results).

    Attributes:
        n_planes, max_factor: scale planes (7 factors 0.5 .. ``max_factor``).
        distance: ``"nsad"`` (default), ``"nsada"`` or ``"mean"``.
        edge_filter, equalize, prefilter, edge_clip: preprocessing
            (:class:`vpr.holistic.preprocessing.Preprocessing`).
        format, elevations: the raw panoramas' format and optional custom row elevations (radians).
    """

    n_planes: int = 7
    max_factor: float = 2.0
    distance: str = "nsad"
    edge_filter: bool = True
    equalize: bool = False
    prefilter: int = 0
    edge_clip: float | None = None
    format: str | PanoramaFormat = "pano288"
    elevations: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        check_int("CompassParams.n_planes", self.n_planes, 1)
        check_int("CompassParams.prefilter", self.prefilter, 0)
        check_number("CompassParams.max_factor", self.max_factor, lo=1.0)


class VisualCompass:
    """Visual Compass with scale planes (see the module docstring).

    Args:
        params: the method's parameters (default :class:`CompassParams`).
        backend: a registered backend (``"native"``, ``"torch"``, ``"numpy"``).
        device: torch device for the torch backend.
        threads: worker threads of batched native calls (0 = all cores).
    """

    def __init__(
        self,
        params: CompassParams | None = None,
        backend: str = "native",
        device: str = "cpu",
        threads: int = 0,
    ) -> None:
        p = CompassParams() if params is None else params
        if not isinstance(p, CompassParams):
            raise TypeError(f"params: expected CompassParams, got {type(p).__name__}")
        self.params = p
        self.options = RuntimeOptions(backend=backend, device=device, threads=threads)
        self.geometry = MethodGeometry.from_params(p)
        self.scales = compass_scales(p.n_planes, p.max_factor)
        g = self.geometry
        setup = BackendSetup(g.elevations, g.fmt.width, g.fmt.channels, self.scales, p.distance,
                             device=device)  # fmt: skip
        self.tables = setup.tables
        self.backend = make_backend(backend, setup)

    @property
    def width(self) -> int:
        """Image width ``w``."""
        return self.geometry.fmt.width

    def estimate(self, snapshot: np.ndarray, current: np.ndarray) -> CompassResult:
        """Relative orientation of ``current`` w.r.t. ``snapshot``.

        Args:
            snapshot, current: raw panoramas ``[h, w]`` / ``[h, w, c]`` of the format, uint8 or
                float32 in [0, 1]; preprocessing is applied here.
        """
        s, c = self.geometry.pair(snapshot, current)
        sums = self.backend.stack(s, c).compass_sums()
        col = int(np.argmin(sums))
        dist = float(sums[col] / self.width)
        return CompassResult(psi=column_angle(col, self.width), psi_col=col, distance=dist)

    def distances(
        self, query: np.ndarray, maps: np.ndarray, query_role: str = "current", return_psi: bool = False
    ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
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
        r = self.backend.compass_batch(q, m, query_role == "snapshot", self.options.threads)
        dist = r.distance.astype(np.float32)
        return (dist, column_angle(r.psi_col, self.width)) if return_psi else dist
