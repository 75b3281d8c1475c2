"""Relative-pose evaluation, paper 001 protocol (Section 2.4, 3.1, 3.3).

- A *database* is one (setting, variant) of the dataset (paper: LabD, LabN, OfficeD, OfficeN).
- **same**: ``same_pairs`` random ordered image pairs (snapshot, current), distinct images, within
  each database (paper: 10000 of 768 * 767 per database).
- **cross**: ``cross_pairs`` random pairs between the day and the night database of each setting,
  drawn from both directions (paper: 10000 of 2 * 768 * 768 per setting).
- Every method sees the same pairs. Errors, bins and runtimes come from :mod:`vpr.metrics.pose`.
- Bearing vector field (paper Fig. 27): the estimated bearing of every image of one database to a
  reference image at the node nearest to the grid centre (heading 0).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from tqdm import tqdm

from vpr.evaluation.config import PoseProtocol
from vpr.evaluation.data import ImageTable
from vpr.evaluation.methods import EvalMethod
from vpr.metrics.pose import angular_error, bearing_errors, runtime_stats, summarize, wrap_angle

__all__ = ["degenerate_databases", "pose_settings",
           "PairSet", "PoseRun", "PoseResults", "evaluate_pose", "sample_pairs", "ground_truth",
           "run_pairs", "time_stages", "vector_field", "KINDS"]

KINDS = ("same", "cross")


@dataclass(frozen=True)
class PairSet:
    """Image pairs of one database (``same``) or day/night database pair (``cross``).

    Attributes:
        kind: ``"same"`` or ``"cross"``.
        setting: the setting.
        database: label, e.g. ``"lab/day"`` or ``"lab/day+night"``.
        snapshot, current: int64 ``[n]`` image rows of the snapshot S and the current view C.
    """

    kind: str
    setting: str
    database: str
    snapshot: np.ndarray
    current: np.ndarray


def _match_variant(images: ImageTable, setting: str, label: str) -> list[str]:
    """The variant of ``setting`` named ``label`` if there is one, else its variants with
    illumination ``label`` (so a tilted copy of the ``day`` variant, lit alike, stays out of the
    day/night pairs when ``day`` itself exists)."""
    names = images.variants(setting)
    if label in names:
        return [label]
    return [v for v in names if images.info(setting, v).illumination == label]


def pose_settings(images: ImageTable, protocol: PoseProtocol) -> list[str]:
    """The settings the protocol evaluates: those of ``pose.split`` (every one when null) that have
    images of the format, in metadata order; ``ValueError`` when none is left."""
    settings = images.split_settings(protocol.split)
    if not settings and protocol.split is not None:
        splits = sorted({sp for sp in ("training", "validation", "test") if images.dataset.split(sp)})
        raise ValueError(f"pose.split {protocol.split!r}: no setting of {images.root} with "
                         f"{images.fmt.name} images is in it; the dataset's splits: {', '.join(splits)}")
    return settings


def _same_variants(images: ImageTable, settings: Sequence[str], protocol: PoseProtocol
                   ) -> dict[str, list[str]]:
    """Per setting, the variants of its ``same`` databases in metadata order: every variant, or
    those that ``pose.variants`` selects (each label as in :func:`_match_variant`; a label that
    selects nothing in any evaluated setting is a ``ValueError``)."""
    if protocol.variants is None:
        return {s: images.variants(s) for s in settings}
    for label in protocol.variants:
        if not any(_match_variant(images, s, label) for s in settings):
            raise ValueError(f"pose.variants: {label!r} names no variant and no illumination of the "
                             f"evaluated settings; expected some of {', '.join(_labels(images, settings))}")
    out = {}
    for s in settings:
        chosen = {v for label in protocol.variants for v in _match_variant(images, s, label)}
        out[s] = [v for v in images.variants(s) if v in chosen]
    return out


def _labels(images: ImageTable, settings: Sequence[str]) -> list[str]:
    """Every variant name and illumination label of ``settings``, sorted."""
    return sorted({v for s in settings for v in images.variants(s)}
                  | {images.info(s, v).illumination for s in settings for v in images.variants(s)})


def _check_labels(images: ImageTable, settings: Sequence[str], protocol: PoseProtocol) -> None:
    """``pose.day`` / ``pose.night`` matching no variant of any setting: a ``ValueError`` when the
    config set the label (a typo such as ``sunday``), a warning when it is the default (a dataset
    without night images): the day/night tables stay empty, never silently."""
    defaults = PoseProtocol()
    for key in ("day", "night"):
        label = getattr(protocol, key)
        if any(_match_variant(images, s, label) for s in settings):
            continue
        where = "" if protocol.split is None else f" in split {protocol.split!r}"
        msg = f"pose.{key} {label!r}: no variant of the dataset{where} is named or lit {label!r}"
        if label != getattr(defaults, key):
            raise ValueError(f"{msg}; expected one of {', '.join(_labels(images, settings))}")
        warnings.warn(f"{msg}: the day/night (cross) tables stay empty", UserWarning, stacklevel=3)


def _draw(rng: np.random.Generator, total: int, n: int) -> np.ndarray:
    """``min(n, total)`` distinct integers from ``[0, total)``, sorted (int64)."""
    return np.sort(rng.choice(total, size=min(n, total), replace=False)).astype(np.int64)


def sample_pairs(images: ImageTable, protocol: PoseProtocol, seed: int) -> list[PairSet]:
    """The random pair samples of the protocol (same for every method: seeded).

    Returns:
        One :class:`PairSet` per database (``same``) and per setting with day and night (``cross``).
    """
    settings = pose_settings(images, protocol)
    _check_labels(images, settings, protocol)
    same = _same_variants(images, settings, protocol)
    rng = np.random.default_rng(seed)
    out: list[PairSet] = []
    for setting in settings:
        for variant in same[setting]:
            idx = images.indices(setting, variant)
            n = idx.size
            if n < 2:
                continue
            k = _draw(rng, n * (n - 1), protocol.same_pairs)
            i, j = np.divmod(k, n - 1)
            j = j + (j >= i)  # skip the image itself
            out.append(PairSet("same", setting, f"{setting}/{variant}", idx[i], idx[j]))
        days = _match_variant(images, setting, protocol.day)
        nights = _match_variant(images, setting, protocol.night)
        if not days or not nights:
            continue
        d_idx = np.concatenate([images.indices(setting, v) for v in days])
        n_idx = np.concatenate([images.indices(setting, v) for v in nights])
        nd, nn = d_idx.size, n_idx.size
        k = _draw(rng, 2 * nd * nn, protocol.cross_pairs)
        night_first, rest = np.divmod(k, nd * nn)
        a, b = np.divmod(rest, nn)
        snap = np.where(night_first == 1, n_idx[b], d_idx[a])
        cur = np.where(night_first == 1, d_idx[a], n_idx[b])
        label = f"{setting}/{'+'.join(days)}+{'+'.join(nights)}"
        out.append(PairSet("cross", setting, label, snap, cur))
    return out


def ground_truth(images: ImageTable, snapshot: np.ndarray, current: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """True ``(alpha, psi, distance)`` of C w.r.t. S (DESIGN.md conventions).

    Returns:
        float64 ``[n]`` each: ``alpha`` = direction S -> C in S's frame (radians), ``psi`` =
        ``yaw_C - yaw_S`` (radians), both in ``[-pi, pi)``; capture distance in metres.
    """
    x, y, yaw = images["x"], images["y"], images["yaw"]
    dx, dy = x[current] - x[snapshot], y[current] - y[snapshot]
    alpha = wrap_angle(np.arctan2(dy, dx) - yaw[snapshot])
    psi = wrap_angle(yaw[current] - yaw[snapshot])
    return alpha, psi, np.hypot(dx, dy)


@dataclass
class PoseRun:
    """Estimates and errors of one method on one kind of pairs (all databases pooled).

    Arrays are float64 ``[n]`` (radians / metres) except ``database`` (str ``[n]``) and ``failed``
    (bool ``[n]``: the method gave no estimate; such pairs get the largest error, pi);
    ``bearing_error`` is NaN below the protocol's minimum distance and for methods without bearing.
    """

    method: str
    kind: str
    database: np.ndarray
    snapshot: np.ndarray
    current: np.ndarray
    alpha: np.ndarray
    psi: np.ndarray
    distance_est: np.ndarray
    alpha_true: np.ndarray
    psi_true: np.ndarray
    distance: np.ndarray
    orientation_error: np.ndarray = field(init=False)
    bearing_error: np.ndarray = field(init=False)
    min_bearing_distance: float = 0.05
    failed: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.orientation_error = angular_error(self.psi, self.psi_true)
        self.bearing_error = bearing_errors(self.alpha, self.alpha_true, self.distance,
                                            self.min_bearing_distance)
        if self.failed is None:
            self.failed = np.zeros(self.psi.shape, dtype=bool)
        self.orientation_error[self.failed] = np.pi
        counted = self.failed & np.isfinite(bearing_errors(np.zeros_like(self.alpha), self.alpha_true,
                                                           self.distance, self.min_bearing_distance))
        self.bearing_error[counted] = np.pi

    def summary_deg(self, database: str | None = None) -> dict[str, dict[str, float | int]]:
        """``{"orientation": {...}, "bearing": {...}}`` mean/median/p95/count in degrees, over all
        pairs or over the pairs of one ``database`` label (e.g. ``"lab/night"``)."""
        deg = 180.0 / np.pi
        keep = slice(None) if database is None else self.database == database
        return {"orientation": summarize(self.orientation_error[keep]).scaled(deg).as_dict(),
                "bearing": summarize(self.bearing_error[keep]).scaled(deg).as_dict()}

    def databases(self) -> list[str]:
        """The database labels of the pairs, in first-seen (sampling) order."""
        return list(dict.fromkeys(self.database.tolist()))


def run_pairs(images: ImageTable, method: EvalMethod, pairsets: Sequence[PairSet], kind: str,
              protocol: PoseProtocol, progress: bool = True) -> PoseRun | None:
    """Estimate every pair of ``kind`` with ``method``; None when there are no such pairs."""
    sets = [p for p in pairsets if p.kind == kind]
    if not sets:
        return None
    snap = np.concatenate([p.snapshot for p in sets])
    cur = np.concatenate([p.current for p in sets])
    db = np.concatenate([np.full(p.snapshot.size, p.database, dtype=object) for p in sets])
    est = np.empty((snap.size, 3))
    failed = np.zeros(snap.size, dtype=bool)
    source = images.aligned(method.input_format)
    for n in tqdm(range(snap.size), desc=f"{method.name} {kind}", unit="pair", disable=not progress,
                  leave=False, mininterval=1.0):
        r = method.estimate(source.load(snap[n]), source.load(cur[n]))
        est[n] = (r.alpha, r.psi, r.distance)
        failed[n] = r.failed
    alpha_t, psi_t, dist = ground_truth(images, snap, cur)
    return PoseRun(method.name, kind, db, snap, cur, est[:, 0], est[:, 1], est[:, 2], alpha_t, psi_t,
                   dist, min_bearing_distance=protocol.min_bearing_distance, failed=failed)


def time_stages(images: ImageTable, methods: Sequence[EvalMethod], pairset: PairSet, n_pairs: int
                ) -> dict[str, dict[str, list[float]]]:
    """Per-stage wall-clock milliseconds of every method on the first ``n_pairs`` pairs of a set.

    The timed calls are interleaved (pair 1 with every method, then pair 2, ...), so that the
    methods share the machine's load over time and their ratios (the report's in-run reference)
    do not depend on when each method happened to run on a shared machine.

    Returns:
        method name -> stage -> milliseconds per timed call.
    """
    times: dict[str, dict[str, list[float]]] = {m.name: {s: [] for s in m.stages} for m in methods}
    n = min(n_pairs, pairset.snapshot.size)
    sources = {m.name: images.aligned(m.input_format) for m in methods}
    for k in range(n):
        for m in methods:
            src = sources[m.name]
            r = m.estimate(src.load(pairset.snapshot[k]), src.load(pairset.current[k]), timed=True)
            for stage, ms in r.stage_ms.items():
                if np.isfinite(ms):
                    times[m.name].setdefault(stage, []).append(ms)
    out = {}
    for name, per in times.items():
        out[name] = {k: v for k, v in per.items() if v}
        runtime_stats(out[name])  # validates
    return out


def vector_field(images: ImageTable, method: EvalMethod, setting: str, variant: str
                 ) -> dict[str, np.ndarray] | None:
    """Estimated bearings of all images of one database to a central reference image.

    Returns:
        ``{"x", "y"}`` (metres, float64 ``[m]``) of every other image, ``"direction"`` the estimated
        world direction from it towards the reference (``yaw_S + alpha_est + pi``, radians),
        ``"true_direction"``, and ``"reference"`` (float64 ``[2]``); None if the method gives no
        bearing or the database has no image at another position than the reference (fewer than
        2 images, or a single grid node).
    """
    idx = images.indices(setting, variant)
    if not method.gives_bearing or idx.size < 2:
        return None
    x, y, heading = images["x"][idx], images["y"][idx], images["heading"][idx]
    cx, cy = 0.5 * (x.min() + x.max()), 0.5 * (y.min() + y.max())
    order = np.lexsort((heading != heading.min(), np.hypot(x - cx, y - cy)))
    ref = int(idx[order[0]])
    others = idx[idx != ref]
    others = others[np.hypot(images["x"][others] - images["x"][ref],
                             images["y"][others] - images["y"][ref]) > 1e-9]
    if others.size == 0:
        return None
    source = images.aligned(method.input_format)
    alpha = np.array([method.estimate(source.load(ref), source.load(i)).alpha for i in others])
    snap = np.full(others.size, ref)
    alpha_t, _, _ = ground_truth(images, snap, others)
    yaw_ref = images["yaw"][ref]
    return {"x": images["x"][others], "y": images["y"][others],
            "direction": wrap_angle(yaw_ref + alpha + np.pi),
            "true_direction": wrap_angle(yaw_ref + alpha_t + np.pi),
            "reference": np.array([images["x"][ref], images["y"][ref]])}


@dataclass
class PoseResults:
    """Everything the pose report needs.

    Attributes:
        runs: method name -> kind (``same``/``cross``) -> :class:`PoseRun`.
        runtimes: method name -> stage -> milliseconds per call.
        fields: method name -> :func:`vector_field` output (methods with a bearing only).
        field_database: ``"setting/variant"`` of the vector fields.
        pairsets: the sampled pairs.
        extras: the methods' report contributions (:meth:`EvalMethod.report_extras`, each with
            ``"name"`` and ``"hook"``), collected after the runs.
        warnings: one sentence per degenerate database (every pair closer than the bearing's
            minimum distance, e.g. a single grid node: no bearing error is measured there); the
            report and the console show them.
    """

    runs: dict[str, dict[str, PoseRun]]
    runtimes: dict[str, dict[str, list[float]]]
    fields: dict[str, dict[str, np.ndarray]]
    field_database: str
    pairsets: list[PairSet]
    extras: list[dict] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)


def degenerate_databases(images: ImageTable, pairsets: Sequence[PairSet], min_distance: float) -> list[str]:
    """Warnings for the pair sets whose pairs all lie closer than ``min_distance`` (m), e.g. a
    database of a single grid node: their bearing errors are all left out (orientation only)."""
    out = []
    for ps in pairsets:
        if ps.snapshot.size == 0:
            continue
        dist = ground_truth(images, ps.snapshot, ps.current)[2]
        if np.all(dist < min_distance):
            nodes = {(int(a), int(b)) for a, b in zip(images["ix"][ps.snapshot], images["iy"][ps.snapshot],
                                                       strict=True)}
            what = "a single grid node" if len(nodes) == 1 else f"{len(nodes)} grid nodes"
            out.append(f"database {ps.database!r} ({ps.kind} pairs) is degenerate: its {ps.snapshot.size} "
                       f"pairs ({what}) all lie closer than {100 * min_distance:g} cm, so no bearing "
                       f"error is measured there (orientation only)")
    return out


def evaluate_pose(images: ImageTable, methods: Sequence[EvalMethod], protocol: PoseProtocol, seed: int,
                  progress: bool = True) -> PoseResults:
    """Run the paper 001 protocol for every method (same pairs for all)."""
    pairsets = sample_pairs(images, protocol, seed)
    if not any(p.kind == "same" for p in pairsets):
        raise ValueError(f"{images.root}: no database has two or more images of format {images.fmt.name}")
    settings = pose_settings(images, protocol)
    field_setting = protocol.vector_field_setting or settings[0]
    if field_setting not in settings:
        raise ValueError(f"pose.vector_field_setting: unknown setting {field_setting!r}; "
                         f"valid: {', '.join(settings)}")
    days = _match_variant(images, field_setting, protocol.day)
    field_variant = days[0] if days else images.variants(field_setting)[0]
    runs: dict[str, dict[str, PoseRun]] = {}
    runtimes: dict[str, dict[str, list[float]]] = {}
    fields: dict[str, dict[str, np.ndarray]] = {}
    first_same = next(p for p in pairsets if p.kind == "same")
    for m in methods:
        if not m.gives_pose:
            raise ValueError(f"method {m.name!r} does not estimate poses (needed by the pose protocol)")
        runs[m.name] = {}
        for kind in KINDS:
            run = run_pairs(images, m, pairsets, kind, protocol, progress)
            if run is not None:
                runs[m.name][kind] = run
        vf = vector_field(images, m, field_setting, field_variant)
        if vf is not None:
            fields[m.name] = vf
    runtimes = time_stages(images, methods, first_same, protocol.runtime_pairs)
    extras = [{"name": m.name, **x} for m in methods if (x := m.report_extras()) is not None]
    warnings = degenerate_databases(images, pairsets, protocol.min_bearing_distance)
    return PoseResults(runs, runtimes, fields, f"{field_setting}/{field_variant}", pairsets, extras,
                       warnings)
