"""MinWarping: relative pose ``(alpha, psi)`` and image distance of two panoramas.

The method of DESIGN.md "Holistic methods": edge filter, 9-plane scale-plane stack of NSAD column
distances, then the template search over ``n_alpha x n_psi`` hypotheses (full search by default;
compass acceleration, Offermann's fine search and the symmetric search are options). Angles follow
DESIGN.md "Conventions": ``psi = yaw_C - yaw_S``, ``alpha`` the direction S -> C in S's frame, the
home vector ``alpha + pi - psi`` (C's frame), all radians in ``[-pi, pi)``.

Parameters (:class:`MinWarpingParams`, which decide the results) are apart from the runtime
options (``backend``, ``device``, ``threads``). Named configurations (:data:`PRESETS`):

- ``default``: paper 001 Table B.19 with the two DESIGN.md deviations: NSAD alone (the paper's text
  averages NSAD and NSADA) and the full search (no compass acceleration; it inflates the error
  tails on realistic pairs); also without Table B.19's edge saturation (``edge_clip`` None, as
  the library defaults). On rendered same-light pairs that saturation matters: without it the
  bearing often snaps to a room axis (README "MinWarping presets on rendered pairs"; with it, or
  with ``fleer``, far less).
- ``fleer``: paper 001's pipeline as published: histogram equalisation of the unfolded image
  (Sec. 2.2.1), Table B.19's edge saturation (its integer "pixel scale": ``edge_clip`` =
  :data:`~vpr.holistic.preprocessing.FLEER_EDGE_CLIP`), compass acceleration 0.3 and the distance
  of the paper's text, the mean of NSAD and NSADA (``distance="mean"``); 96 x 96 steps, 9 planes
  up to factor 2.0 / threshold 2.5, rho 0 - 100 (off), no fine search. (The 7 x 7 prefilter
  belongs to the unfolding: datasets with ``prefilter: true``.)
- ``offermann``: paper 000 / the reference implementation: Offermann's fine search and the
  symmetric search on top of the defaults (slowest, most accurate).
- ``fast``: the speed-oriented choice: NSAD (one value set, where ``fleer``'s mean distance builds
  two) with compass acceleration 0.3, so only 29 of 96 psi steps are searched; the native stack +
  search is about 1.4x faster than ``default`` (``native_compass_total_ms`` against
  ``native_total_ms`` of ``panonav bench minwarping``), with heavier error tails.

Backends (one protocol, :mod:`vpr.holistic.backends.base`, tested against each other): ``"native"``
(C++ SIMD, 8/16-bit, :mod:`vpr.holistic.backends.native`), ``"torch"`` (float32,
:mod:`vpr.holistic.backends.torch_backend`), ``"numpy"`` (the float64 reference
:mod:`vpr.holistic.reference`).

Example:
    >>> from vpr.holistic.synthetic import random_scene, render
    >>> scene = random_scene(0)
    >>> mw = MinWarping(backend="numpy")
    >>> r = mw.estimate(render(scene, 0.0, 0.0, 0.0), render(scene, 0.3, 0.0, 0.0))
    >>> abs(round(float(np.degrees(r.alpha)))) <= 8, abs(round(float(np.degrees(r.psi)))) <= 4
    (True, True)
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

from vpr.checks import check_choice, check_divisible, check_int, check_number
from vpr.data.angles import column_angle, wrap_angle
from vpr.data.formats import PanoramaFormat
from vpr.holistic.backends import make_backend
from vpr.holistic.backends.base import BackendSetup, SearchPlan, Stack, swapped_stack
from vpr.holistic.geometry import QUERY_ROLES, MethodGeometry, RuntimeOptions
from vpr.holistic.preprocessing import FLEER_EDGE_CLIP
from vpr.holistic.scale_planes import minwarping_scales
from vpr.holistic.template import build_template

__all__ = ["MinWarpingParams", "MinWarping", "WarpResult", "PRESETS"]


@dataclass(frozen=True)
class MinWarpingParams:
    """Parameters of :class:`MinWarping` (paper 001 Table B.19, DESIGN.md deviations noted).

    Attributes:
        n_alpha, n_psi: search steps (Table B.19: 96 each; both must divide the width).
        n_planes, max_factor, max_threshold: scale planes (9 planes 0.5 .. 2.0, max threshold 2.5).
        rho_min, rho_max: admissible ``d/r`` range of the template (0 - 100 = off).
        distance: ``"nsad"`` (DESIGN.md; the paper's text averages: ``"mean"``), ``"nsada"``.
        edge_filter, equalize, prefilter, edge_clip: preprocessing
            (:class:`vpr.holistic.preprocessing.Preprocessing`).
        compass_fraction: compass acceleration, fraction of psi steps searched (None = full
            search, the DESIGN.md default; Table B.19: 0.3).
        fine_search, fine_samples, fine_std, seed: Offermann's fine search (1024 normal samples,
            std ``0.03 * w`` columns, seeded numpy Generator; off as in Table B.19).
        symmetric: also search with the roles swapped and add the score grids.
        format, elevations: the raw panoramas' format and optional custom row elevations (radians).
    """

    n_alpha: int = 96
    n_psi: int = 96
    n_planes: int = 9
    max_factor: float = 2.0
    max_threshold: float = 2.5
    rho_min: float = 0.0
    rho_max: float = 100.0
    distance: str = "nsad"
    edge_filter: bool = True
    equalize: bool = False
    prefilter: int = 0
    edge_clip: float | None = None
    compass_fraction: float | None = None
    fine_search: bool = False
    fine_samples: int = 1024
    fine_std: float = 0.03
    seed: int = 0
    symmetric: bool = False
    format: str | PanoramaFormat = "pano288"
    elevations: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        for key, lo in (("n_alpha", 1), ("n_psi", 1), ("n_planes", 1), ("prefilter", 0),
                        ("fine_samples", 1), ("seed", 0)):
            check_int(f"MinWarpingParams.{key}", getattr(self, key), lo)
        for key in ("max_factor", "max_threshold", "rho_min", "rho_max", "fine_std"):
            check_number(f"MinWarpingParams.{key}", getattr(self, key), lo=0.0)
        if self.compass_fraction is not None:
            check_number("MinWarpingParams.compass_fraction", self.compass_fraction, 0.0, 1.0)

    @classmethod
    def preset(cls, name: str) -> MinWarpingParams:
        """The named configuration ``name`` of :data:`PRESETS` (``ValueError`` listing the names)."""
        return PRESETS[check_choice("preset", name, sorted(PRESETS))]


#: named configurations (see the module docstring); vary one with ``dataclasses.replace``
PRESETS: dict[str, MinWarpingParams] = {
    "default": MinWarpingParams(),
    "fleer": MinWarpingParams(distance="mean", compass_fraction=0.3, equalize=True,
                              edge_clip=FLEER_EDGE_CLIP),
    "offermann": MinWarpingParams(fine_search=True, symmetric=True),
    "fast": MinWarpingParams(compass_fraction=0.3),
}


@dataclass(frozen=True)
class WarpResult:
    """MinWarping estimate (radians in ``[-pi, pi)``; columns in ``0 .. w-1``).

    Attributes:
        alpha: direction of S -> C in S's frame.
        psi: ``yaw_C - yaw_S``.
        distance: ``d_min = score / w`` in [0, 1] (symmetric: the mean of both directions).
        alpha_col, psi_col: the optimum in columns (full resolution after a fine search).
        home_vector: ``alpha + pi - psi``, the direction home seen from C in C's frame.
        grid: float64 ``[n_alpha, n_psi]`` of ``score / w`` if requested (``inf``: not searched).
    """

    alpha: float
    psi: float
    distance: float
    alpha_col: int
    psi_col: int
    home_vector: float
    grid: np.ndarray | None = None


class MinWarping:
    """MinWarping (see the module docstring).

    Args:
        params: the method's parameters (default :class:`MinWarpingParams`; named ones:
            :meth:`preset`).
        backend: a registered backend (``"native"``, ``"torch"``, ``"numpy"``).
        device: torch device for the torch backend.
        threads: worker threads of batched native calls (0 = all cores).

    Raises:
        ValueError: an invalid parameter (the message names it), an unknown backend (listing the
            valid ones) or an unavailable one.
    """

    def __init__(
        self,
        params: MinWarpingParams | None = None,
        backend: str = "native",
        device: str = "cpu",
        threads: int = 0,
    ) -> None:
        p = MinWarpingParams() if params is None else params
        if not isinstance(p, MinWarpingParams):
            raise TypeError(f"params: expected MinWarpingParams, got {type(p).__name__}")
        self.params = p
        self.options = RuntimeOptions(backend=backend, device=device, threads=threads)
        self.geometry = MethodGeometry.from_params(p)
        w = self.geometry.fmt.width
        check_divisible("image width", w, "n_alpha", p.n_alpha)
        check_divisible("image width", w, "n_psi", p.n_psi)
        if p.compass_fraction is not None and not 0.0 < p.compass_fraction <= 1.0:
            raise ValueError(f"compass_fraction must be None or in (0, 1], got {p.compass_fraction}")
        if p.fine_samples < 0 or p.fine_std < 0:
            raise ValueError(f"fine_samples and fine_std must be >= 0, got {p.fine_samples}, {p.fine_std}")
        self.scales = minwarping_scales(p.n_planes, p.max_factor, p.max_threshold)
        self.template = build_template(w, self.scales, p.rho_min, p.rho_max)
        g = self.geometry
        setup = BackendSetup(g.elevations, w, g.fmt.channels, self.scales, p.distance, self.template,
                             p.n_alpha, p.n_psi, device)  # fmt: skip
        self.tables = setup.tables
        self.backend = make_backend(backend, setup)
        self._swap_index: tuple[np.ndarray, np.ndarray] | None = None
        self._normals: tuple[np.ndarray, np.ndarray] | None = None
        self._plan: SearchPlan | None = None

    @classmethod
    def preset(
        cls,
        name: str,
        backend: str = "native",
        device: str = "cpu",
        threads: int = 0,
        format: str | PanoramaFormat | None = None,  # noqa: A002  (the parameter's public name)
    ) -> MinWarping:
        """The named configuration ``name`` (:data:`PRESETS`), optionally for another ``format``."""
        p = MinWarpingParams.preset(name)
        if format is not None:
            p = replace(p, format=format)
        return cls(p, backend=backend, device=device, threads=threads)

    @property
    def width(self) -> int:
        """Image width ``w``."""
        return self.geometry.fmt.width

    @property
    def keep_psi(self) -> int | None:
        """Number of psi steps searched with compass acceleration (None = all)."""
        f = self.params.compass_fraction
        return None if f is None else max(1, int(round(f * self.params.n_psi)))

    def config(self) -> dict:
        """The parameters and runtime options as a plain dict."""
        return {**asdict(self.params), **asdict(self.options)}

    # ------------------------------------------------------------------------------ one pair
    def _grid_pose(self, a: int, p: int) -> tuple[int, int]:
        w, prm = self.width, self.params
        return a * w // prm.n_alpha, p * w // prm.n_psi

    def _swap_cols(self, ac: np.ndarray, pc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Hypothesis of the swapped roles: ``(alpha + pi - psi, -psi)`` in columns."""
        w = self.width
        return (ac + w // 2 - pc) % w, (-pc) % w

    def _symmetric_index(self) -> tuple[np.ndarray, np.ndarray]:
        """int64 ``[n_alpha, n_psi]`` grid indices of each step's swapped-role hypothesis (nearest step)."""
        if self._swap_index is None:
            prm, w = self.params, self.width
            a, p = np.meshgrid(np.arange(prm.n_alpha), np.arange(prm.n_psi), indexing="ij")
            ac, pc = self._grid_pose(a, p)
            ac2, pc2 = self._swap_cols(ac, pc)
            a2 = np.rint(ac2 * prm.n_alpha / w).astype(np.int64) % prm.n_alpha
            p2 = np.rint(pc2 * prm.n_psi / w).astype(np.int64) % prm.n_psi
            self._swap_index = (a2, p2)
        return self._swap_index

    def _symmetric_grid(self, g1: np.ndarray, g2: np.ndarray) -> np.ndarray:
        """Add the swapped-role grid ``g2`` mapped onto the original grid ``g1`` (nearest step)."""
        a2, p2 = self._symmetric_index()
        total = g1 + g2[a2, p2]
        return total if np.isfinite(total).any() else 2 * g1  # compass-pruned sets may not overlap

    def _fine_normals(self) -> tuple[np.ndarray, np.ndarray]:
        """float64 ``[fine_samples]`` x 2: the standard normal draws of the fine search, drawn once.

        ``rng.normal(loc, std, n)`` of a fresh ``default_rng(seed)`` is ``loc + std * z`` with these
        draws (bit for bit), so the samples equal drawing anew at every estimate."""
        if self._normals is None:
            z = np.random.default_rng(self.params.seed).standard_normal(2 * self.params.fine_samples)
            self._normals = (z[: self.params.fine_samples], z[self.params.fine_samples :])
        return self._normals

    def search_plan(self) -> SearchPlan:
        """The search after the stack as a :class:`~vpr.holistic.backends.base.SearchPlan`, for backends
        that run it whole (the native kernel: ``Stack.estimate`` / ``estimate_batch``)."""
        if self._plan is None:
            prm = self.params
            a2, p2 = self._symmetric_index()
            fine = prm.fine_search and prm.fine_samples > 0
            normals = np.concatenate(self._fine_normals()) if fine else np.zeros(0)
            self._plan = SearchPlan(self.keep_psi, prm.symmetric, (a2 * prm.n_psi + p2).reshape(-1), normals,
                                    prm.fine_std * self.width)  # fmt: skip
        return self._plan

    def _native_plan(self) -> bool:
        """Whether the backend runs the whole search (:meth:`search_plan`) itself."""
        return hasattr(self.backend, "estimate_batch") and (
            not self.params.symmetric or getattr(self.backend, "mirrored", False)
        )

    def _result(self, ac: int, pc: int, score: float, grid: np.ndarray | None = None) -> WarpResult:
        w = self.width
        norm = w * (2 if self.params.symmetric else 1)
        alpha, psi = column_angle(ac, w), column_angle(pc, w)
        return WarpResult(
            alpha=alpha,
            psi=psi,
            distance=float(score / norm),
            alpha_col=int(ac),
            psi_col=int(pc),
            home_vector=wrap_angle(alpha + np.pi - psi),
            grid=None if grid is None else np.asarray(grid, np.float64) / norm,
        )

    def search_stacks(self, fwd: Stack, bwd: Stack | None, return_grid: bool = False) -> WarpResult:
        """The estimate from the stack of (snapshot, current) and, for the symmetric search, the
        stack of (current, snapshot): coarse search, symmetric grid and fine search as configured."""
        prm, w = self.params, self.width
        if prm.symmetric and bwd is None:
            raise ValueError("bwd: the symmetric search needs the stack of the swapped pair")
        r = fwd.search(self.keep_psi, return_grid or prm.symmetric)
        ac, pc, score, grid = r.alpha_col, r.psi_col, r.score, r.grid
        if prm.symmetric:
            grid = self._symmetric_grid(grid, bwd.search(self.keep_psi, True).grid)
            a, p = divmod(int(np.argmin(grid)), prm.n_psi)
            score = float(grid[a, p])
            ac, pc = self._grid_pose(a, p)
        if prm.fine_search and prm.fine_samples > 0:
            std = prm.fine_std * w
            za, zp = self._fine_normals()
            extra = np.stack([np.rint(ac + std * za), np.rint(pc + std * zp)], axis=1)
            extra = extra.astype(np.int64) % w
            sc = fwd.scores(extra)
            if prm.symmetric:
                ac2, pc2 = self._swap_cols(extra[:, 0], extra[:, 1])
                sc = sc + bwd.scores(np.stack([ac2, pc2], axis=1))
            best = int(np.argmin(sc))
            if sc[best] < score:
                ac, pc, score = int(extra[best, 0]), int(extra[best, 1]), float(sc[best])
        return self._result(ac, pc, score, grid if return_grid else None)

    def estimate_preprocessed(self, s: np.ndarray, c: np.ndarray, return_grid: bool = False) -> WarpResult:
        """:meth:`estimate` of an already preprocessed pair (float32 ``[h', w, c]``, e.g. from
        ``self.geometry.pair``)."""
        fwd = self.backend.stack(s, c)
        if self._native_plan() and (self.params.symmetric or self.params.fine_search):
            if not return_grid:
                return self._result(*fwd.estimate(self.search_plan()))
            if self.params.symmetric:  # one native call
                return self._result(*fwd.estimate_with_grid(self.search_plan()))
        bwd = swapped_stack(self.backend, fwd, s, c) if self.params.symmetric else None
        return self.search_stacks(fwd, bwd, return_grid)

    def estimate(self, snapshot: np.ndarray, current: np.ndarray, return_grid: bool = False) -> WarpResult:
        """Relative pose of ``current`` w.r.t. ``snapshot`` and their distance.

        Args:
            snapshot, current: raw panoramas of the format (``pano288``: uint8 ``[48, 288]``), uint8
                or float32 in [0, 1]; the preprocessing (edge filter) is applied here.
            return_grid: also return the ``[n_alpha, n_psi]`` grid of ``score / w``.
        """
        s, c = self.geometry.pair(snapshot, current)
        return self.estimate_preprocessed(s, c, return_grid)

    # ------------------------------------------------------------------------------ batches
    def distances(
        self, query: np.ndarray, maps: np.ndarray, query_role: str = "current", return_pose: bool = False
    ) -> np.ndarray | tuple[np.ndarray, np.ndarray, np.ndarray]:
        """MinWarping distance of one query to each of N map images.

        Args:
            query: raw panorama ``[h, w(, c)]``.
            maps: raw panoramas ``[N, h, w(, c)]`` (or a list).
            query_role: ``"current"`` (the maps are the snapshots, the usual VPR case) or ``"snapshot"``.
            return_pose: also return ``alpha`` and ``psi`` per pair (radians, C w.r.t. S).

        Returns:
            float32 ``[N]`` d_min; with ``return_pose`` a tuple ``(d, alpha [N], psi [N])``.
        """
        check_choice("query_role", query_role, QUERY_ROLES)
        q, m = self.geometry.batch(query, maps)
        q_snap = query_role == "snapshot"
        prm, w = self.params, self.width
        if not (prm.symmetric or prm.fine_search):
            r = self.backend.search_batch(q, m, q_snap, self.keep_psi, self.options.threads)
            ac, pc, d = r.alpha_col, r.psi_col, r.distance
        elif self._native_plan():
            r = self.backend.estimate_batch(q, m, q_snap, self.search_plan(), self.options.threads)
            ac, pc, d = r.alpha_col, r.psi_col, r.distance
        else:
            one = self.estimate_preprocessed
            res = [one(q, x) if q_snap else one(x, q) for x in m]
            ac = np.array([r.alpha_col for r in res], np.int64)
            pc = np.array([r.psi_col for r in res], np.int64)
            d = np.array([r.distance for r in res])
        d = np.asarray(d, np.float32)
        if not return_pose:
            return d
        return d, column_angle(ac, w), column_angle(pc, w)
