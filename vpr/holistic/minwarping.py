"""MinWarping: relative pose ``(alpha, psi)`` and image distance of two panoramas.

The method of DESIGN.md "Holistic methods": edge filter, 9-plane scale-plane stack of NSAD column
distances, then the template search over ``n_alpha x n_psi`` hypotheses (full search by default;
compass acceleration, Offermann's fine search and the symmetric search are options). Defaults are
paper 001 Table B.19 except where DESIGN.md says otherwise (NSAD, full search). Angles follow
DESIGN.md "Conventions": ``psi = yaw_C - yaw_S``, ``alpha`` the direction S -> C in S's frame, the
home vector ``alpha + pi - psi`` (C's frame), all radians in ``[-pi, pi)``.

Backends (one interface, tested against each other): ``"native"`` (C++ SIMD, 8/16-bit, see
:mod:`vpr.holistic.backends.native`), ``"torch"`` (:mod:`vpr.holistic.backends.torch_planes`, float32),
``"numpy"`` (the
float64 reference :mod:`vpr.holistic.reference`).

Example:
    >>> from vpr.holistic.synthetic import random_scene, render
    >>> scene = random_scene(0)
    >>> mw = MinWarping(backend="numpy")
    >>> r = mw.estimate(render(scene, 0.0, 0.0, 0.0), render(scene, 0.3, 0.0, 0.0))
    >>> abs(round(float(np.degrees(r.alpha)))) <= 8, abs(round(float(np.degrees(r.psi)))) <= 4
    (True, True)
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from vpr.checks import check_choice, check_divisible
from vpr.data.formats import PanoramaFormat
from vpr.holistic.compass import (
    QUERY_ROLES,
    MethodGeometry,
    column_angle,
    make_params,
    native_backend,
    wrap_angle,
)
from vpr.holistic.scale_planes import magnification_tables, minwarping_scales
from vpr.holistic.template import build_template

__all__ = ["MinWarpingParams", "MinWarping", "WarpResult", "PRESETS"]

_TORCH_BATCH = 8  # map images per torch stack in batched distances


@dataclass(frozen=True)
class MinWarpingParams:
    """Defaults of :class:`MinWarping` (paper 001 Table B.19, DESIGN.md deviations noted).

    Attributes:
        n_alpha, n_psi: search steps (Table B.19: 96 each; both must divide the width).
        n_planes, max_factor, max_threshold: scale planes (9 planes 0.5 .. 2.0, max threshold 2.5).
        rho_min, rho_max: admissible ``d/r`` range of the template (0 - 100 = off).
        distance: ``"nsad"`` (DESIGN.md; Table B.19's text averages: ``"mean"``), ``"nsada"``.
        edge_filter, equalize, prefilter: preprocessing (:class:`vpr.holistic.preprocessing.Preprocessing`).
        compass_fraction: compass acceleration, fraction of psi steps searched (None = full
            search, the DESIGN.md default; Table B.19: 0.3).
        fine_search, fine_samples, fine_std, seed: Offermann's fine search (1024 normal samples,
            std ``0.03 * w`` columns, seeded numpy Generator; off as in Table B.19).
        symmetric: also search with the roles swapped and add the score grids.
        format, elevations: the raw panoramas' format and optional custom row elevations (radians).
        backend: ``"native"``, ``"torch"`` or ``"numpy"``; threads: batch threads (0 = all cores);
        device: torch device for the torch backend.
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
    compass_fraction: float | None = None
    fine_search: bool = False
    fine_samples: int = 1024
    fine_std: float = 0.03
    seed: int = 0
    symmetric: bool = False
    format: str | PanoramaFormat = "pano288"
    elevations: tuple[float, ...] | None = None
    backend: str = "native"
    threads: int = 0
    device: str = "cpu"


#: named configurations: overrides of :class:`MinWarpingParams`
PRESETS: dict[str, dict] = {
    "default": {},
    "fleer": {"compass_fraction": 0.3},  # paper 001 Table B.19 as published (NSAD, see DESIGN.md)
    "offermann": {"fine_search": True, "symmetric": True},  # paper 000 / reference defaults
    "fast": {"compass_fraction": 0.3},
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
    """MinWarping with defaults :class:`MinWarpingParams`; ``**params`` override them.

    Unknown parameter names raise ``ValueError`` listing the valid ones.
    """

    def __init__(self, **params) -> None:
        self.params: MinWarpingParams = make_params(MinWarpingParams, params)
        p = self.params
        self.geometry = MethodGeometry.from_params(p)
        w = self.geometry.fmt.width
        check_divisible("image width", w, "n_alpha", p.n_alpha)
        check_divisible("image width", w, "n_psi", p.n_psi)
        if p.compass_fraction is not None and not 0.0 < p.compass_fraction <= 1.0:
            raise ValueError(f"compass_fraction must be None or in (0, 1], got {p.compass_fraction}")
        if p.fine_samples < 0 or p.fine_std < 0:
            raise ValueError(f"fine_samples and fine_std must be >= 0, got {p.fine_samples}, {p.fine_std}")
        self.scales = minwarping_scales(p.n_planes, p.max_factor, p.max_threshold)
        self.tables = magnification_tables(self.geometry.elevations, self.scales)
        self.template = build_template(w, self.scales, p.rho_min, p.rho_max)
        self.engine = _make_engine(self)

    @classmethod
    def preset(cls, name: str, **overrides) -> MinWarping:
        """A named configuration (:data:`PRESETS`), optionally with further overrides."""
        check_choice("preset", name, sorted(PRESETS))
        return cls(**{**PRESETS[name], **overrides})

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
        """The parameters as a plain dict."""
        return asdict(self.params)

    # ------------------------------------------------------------------------------ one pair
    def _grid_pose(self, a: int, p: int) -> tuple[int, int]:
        w, prm = self.width, self.params
        return a * w // prm.n_alpha, p * w // prm.n_psi

    def _swap_cols(self, ac: np.ndarray, pc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Hypothesis of the swapped roles: ``(alpha + pi - psi, -psi)`` in columns."""
        w = self.width
        return (ac + w // 2 - pc) % w, (-pc) % w

    def _symmetric_grid(self, g1: np.ndarray, g2: np.ndarray) -> np.ndarray:
        """Add the swapped-role grid ``g2`` mapped onto the original grid ``g1`` (nearest step)."""
        prm, w = self.params, self.width
        a, p = np.meshgrid(np.arange(prm.n_alpha), np.arange(prm.n_psi), indexing="ij")
        ac, pc = self._grid_pose(a, p)
        ac2, pc2 = self._swap_cols(ac, pc)
        a2 = np.rint(ac2 * prm.n_alpha / w).astype(np.int64) % prm.n_alpha
        p2 = np.rint(pc2 * prm.n_psi / w).astype(np.int64) % prm.n_psi
        total = g1 + g2[a2, p2]
        return total if np.isfinite(total).any() else 2 * g1  # compass-pruned sets may not overlap

    def _estimate_pre(self, s: np.ndarray, c: np.ndarray, return_grid: bool) -> WarpResult:
        prm, w = self.params, self.width
        need_grid = return_grid or prm.symmetric
        fwd = self.engine.pair(s, c)
        a, p, score, grid = fwd.search(self.keep_psi, need_grid)
        bwd = None
        if prm.symmetric:
            bwd = self.engine.pair(c, s)
            _, _, _, grid2 = bwd.search(self.keep_psi, True)
            grid = self._symmetric_grid(np.asarray(grid, np.float64), np.asarray(grid2, np.float64))
            a, p = divmod(int(np.argmin(grid)), prm.n_psi)
            score = float(grid[a, p])
        ac, pc = self._grid_pose(a, p)
        if prm.fine_search and prm.fine_samples > 0:
            rng = np.random.default_rng(prm.seed)
            std = prm.fine_std * w
            n = prm.fine_samples
            extra = np.stack([np.rint(rng.normal(ac, std, n)), np.rint(rng.normal(pc, std, n))], axis=1)
            extra = extra.astype(np.int64) % w
            if bwd is not None and self.engine.stateful:
                fwd = self.engine.pair(s, c)  # the native kernel holds one stack at a time
            sc = np.asarray(fwd.scores(extra), np.float64)
            if bwd is not None:
                ac2, pc2 = self._swap_cols(extra[:, 0], extra[:, 1])
                bwd = self.engine.pair(c, s) if self.engine.stateful else bwd
                sc = sc + np.asarray(bwd.scores(np.stack([ac2, pc2], axis=1)), np.float64)
            best = int(np.argmin(sc))
            if sc[best] < score:
                ac, pc, score = int(extra[best, 0]), int(extra[best, 1]), float(sc[best])
        norm = w * (2 if prm.symmetric else 1)
        alpha, psi = column_angle(ac, w), column_angle(pc, w)
        return WarpResult(
            alpha=alpha,
            psi=psi,
            distance=float(score / norm),
            alpha_col=int(ac),
            psi_col=int(pc),
            home_vector=wrap_angle(alpha + np.pi - psi),
            grid=np.asarray(grid, np.float64) / norm if return_grid else None,
        )

    def estimate(self, snapshot: np.ndarray, current: np.ndarray, return_grid: bool = False) -> WarpResult:
        """Relative pose of ``current`` w.r.t. ``snapshot`` and their distance.

        Args:
            snapshot, current: raw panoramas of the format (``pano288``: uint8 ``[48, 288]``), uint8
                or float32 in [0, 1]; the preprocessing (edge filter) is applied here.
            return_grid: also return the ``[n_alpha, n_psi]`` grid of ``score / w``.
        """
        s, c = self.geometry.pair(snapshot, current)
        return self._estimate_pre(s, c, return_grid)

    # ------------------------------------------------------------------------------ batches
    def distances(
        self, query: np.ndarray, maps: np.ndarray, query_role: str = "current", return_pose: bool = False
    ):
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
            ac, pc, d = self.engine.batch(q, m, q_snap, self.keep_psi, prm.threads)
        else:
            res = [self._estimate_pre(q, x, False) if q_snap else self._estimate_pre(x, q, False) for x in m]
            ac = np.array([r.alpha_col for r in res])
            pc = np.array([r.psi_col for r in res])
            d = np.array([r.distance for r in res])
        d = np.asarray(d, np.float32)
        if not return_pose:
            return d
        return d, column_angle(np.asarray(ac), w), column_angle(np.asarray(pc), w)


# ---------------------------------------------------------------------------------- backends
# An engine turns preprocessed float32 [h', w, c] pairs into a "pair" object with
# search(keep_psi, return_grid) -> (a, p, score, grid) in grid steps and score = column sum,
# and scores(pairs int [n, 2]) -> [n]; batch(...) -> (alpha_col [N], psi_col [N], d_min [N]).


class _NumpyPair:
    def __init__(self, mw: MinWarping, s: np.ndarray, c: np.ndarray) -> None:
        from vpr.holistic import reference as ref

        self._ref, self._mw = ref, mw
        self.stack = ref.scale_plane_stack(s, c, mw.tables, mw.params.distance)

    def search(self, keep_psi: int | None, return_grid: bool):
        prm = self._mw.params
        return self._ref.search(self.stack, self._mw.template, prm.n_alpha, prm.n_psi, keep_psi)

    def scores(self, pairs: np.ndarray) -> np.ndarray:
        return self._ref.scores_at(self.stack, self._mw.template, pairs)


class _TorchPair:
    def __init__(self, mw: MinWarping, s: np.ndarray, c: np.ndarray) -> None:
        import torch

        from vpr.holistic.backends import torch_planes as wt

        self._wt, self._torch, self._mw = wt, torch, mw
        dev = torch.device(mw.params.device)
        st = torch.from_numpy(np.ascontiguousarray(s)).permute(2, 0, 1)[None].to(dev)
        ct = torch.from_numpy(np.ascontiguousarray(c)).permute(2, 0, 1)[None].to(dev)
        with torch.no_grad():
            self.stack = wt.scale_plane_stack(st, ct, mw.tables, mw.params.distance)

    def search(self, keep_psi: int | None, return_grid: bool):
        prm = self._mw.params
        with self._torch.no_grad():
            a, p, score, grid = self._wt.search(
                self.stack, self._mw.template, prm.n_alpha, prm.n_psi, keep_psi
            )
        return int(a[0]), int(p[0]), float(score[0]), grid[0].double().cpu().numpy()

    def scores(self, pairs: np.ndarray) -> np.ndarray:
        pr = self._torch.from_numpy(np.asarray(pairs, np.int64))
        with self._torch.no_grad():
            return self._wt.scores_at(self.stack, self._mw.template, pr)[0].double().cpu().numpy()


class _NativePair:
    def __init__(self, mw: MinWarping, s: np.ndarray, c: np.ndarray) -> None:
        self._k, self._norm = mw.engine.kernel, mw.engine.norm
        self._sa, self._sp = mw.width // mw.params.n_alpha, mw.width // mw.params.n_psi
        self._k.stack(s, c)

    def search(self, keep_psi: int | None, return_grid: bool):
        ac, pc, score, grid = self._k.search(keep_psi, return_grid)  # the kernel answers in columns
        grid = None if grid is None else np.asarray(grid, np.float64) / self._norm
        return int(ac) // self._sa, int(pc) // self._sp, float(score) / self._norm, grid

    def scores(self, pairs: np.ndarray) -> np.ndarray:
        return np.asarray(self._k.scores(np.asarray(pairs, np.int64)), np.float64) / self._norm


class _Engine:
    """Backend dispatch of one :class:`MinWarping` (see the comment above)."""

    def __init__(self, mw: MinWarping) -> None:
        self.mw, self.backend = mw, mw.params.backend
        self.kernel = None
        self.stateful = self.backend == "native"  # pair objects share the kernel's one stack
        # The native kernel sums the per-channel distances (D in [0, c]); the contract averages them.
        self.norm = float(mw.geometry.fmt.channels)
        if self.backend == "native":
            g, prm = mw.geometry, mw.params
            self.kernel = native_backend().NativeWarp(
                g.elevations, g.fmt.width, g.fmt.channels, mw.scales, mw.template,
                prm.n_alpha, prm.n_psi, prm.distance,
            )  # fmt: skip

    def pair(self, s: np.ndarray, c: np.ndarray):
        cls = {"numpy": _NumpyPair, "torch": _TorchPair, "native": _NativePair}[self.backend]
        return cls(self.mw, s, c)

    def batch(self, q: np.ndarray, maps: np.ndarray, q_snap: bool, keep_psi: int | None, threads: int):
        prm, w = self.mw.params, self.mw.width
        if self.backend == "native":
            ac, pc, d = self.kernel.search_batch(q, maps, q_snap, keep_psi, threads)
            return np.asarray(ac, np.int64), np.asarray(pc, np.int64), np.asarray(d, np.float64) / self.norm
        if self.backend == "torch":
            return self._torch_batch(q, maps, q_snap, keep_psi)
        res = np.array(
            [(self.pair(q, m) if q_snap else self.pair(m, q)).search(keep_psi, False)[:3] for m in maps],
            dtype=np.float64,
        ).reshape(-1, 3)
        a, p = res[:, 0].astype(np.int64), res[:, 1].astype(np.int64)
        return a * w // prm.n_alpha, p * w // prm.n_psi, res[:, 2] / w

    def _torch_batch(self, q: np.ndarray, maps: np.ndarray, q_snap: bool, keep_psi: int | None):
        import torch

        from vpr.holistic.backends import torch_planes as wt

        mw, prm, w = self.mw, self.mw.params, self.mw.width
        dev = torch.device(prm.device)
        qt = torch.from_numpy(q).permute(2, 0, 1)[None].to(dev)
        a_all, p_all, d_all = [], [], []
        with torch.no_grad():
            for lo in range(0, len(maps), _TORCH_BATCH):
                mt = torch.from_numpy(maps[lo : lo + _TORCH_BATCH]).permute(0, 3, 1, 2).to(dev)
                qb = qt.expand(mt.shape[0], -1, -1, -1)
                s, c = (qb, mt) if q_snap else (mt, qb)
                stack = wt.scale_plane_stack(s, c, mw.tables, prm.distance)
                a, p, score, _ = wt.search(stack, mw.template, prm.n_alpha, prm.n_psi, keep_psi)
                a_all.append(a.cpu().numpy())
                p_all.append(p.cpu().numpy())
                d_all.append(score.double().cpu().numpy() / w)
        a, p = np.concatenate(a_all).astype(np.int64), np.concatenate(p_all).astype(np.int64)
        return a * w // prm.n_alpha, p * w // prm.n_psi, np.concatenate(d_all)


def _make_engine(mw: MinWarping) -> _Engine:
    return _Engine(mw)
