"""Confidence intervals of the pose report: the mean and median orientation and bearing errors per
method, per group of runs (training seeds), and their differences against a baseline method.

The bootstrap is over pairs and stratified by database: a replicate draws, within every database
(``same``) or day/night database pair (``cross``), as many pairs as it has, uniformly with
replacement (:func:`vpr.metrics.bootstrap.draw_counts`), and recomputes every statistic on that
multiset (:func:`vpr.metrics.bootstrap.statistic_replicates`). Every method is evaluated on the same
pairs (:func:`vpr.evaluation.pose.sample_pairs`), so the replicates are paired: a difference, or a
group's mean over its runs, has the percentile interval of that difference (mean) over the same
replicates. Groups are the experiment's methods that share ``group``
(:func:`vpr.evaluation.intervals.method_groups`). The seed of the experiment gives the same
intervals bit for bit.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from vpr.evaluation.intervals import MethodGroup, members_difference, members_interval
from vpr.evaluation.pose import KINDS, PoseRun
from vpr.metrics.bootstrap import Interval, draw_counts, statistic_replicates
from vpr.metrics.pose import summarize

__all__ = ["METRICS", "PoseBootstrap", "pose_bootstrap", "group_interval", "difference_interval",
           "interval_rows", "difference_rows", "intervals_markdown"]

#: (quantity, statistic) pairs with intervals, in report order; errors in degrees
METRICS: tuple[tuple[str, str], ...] = (("orientation", "median"), ("orientation", "mean"),
                                        ("bearing", "median"), ("bearing", "mean"))
_DEG = 180.0 / np.pi


@dataclass(frozen=True)
class PoseBootstrap:
    """Measured statistics and their replicates (degrees).

    Attributes:
        values: method -> kind -> ``"quantity_statistic"`` -> the statistic over every pair.
        samples: the same keys -> float64 ``[replicates]`` (NaN: the replicate drew no finite error).
            A statistic not measured (no finite error of that quantity) has no entry.
        replicates: ``B``.
        level: confidence level of the intervals.
    """

    values: dict[str, dict[str, dict[str, float]]]
    samples: dict[str, dict[str, dict[str, np.ndarray]]]
    replicates: int
    level: float


def _metric(quantity: str, statistic: str) -> str:
    return f"{quantity}_{statistic}"


def _stratified_counts(run: PoseRun, replicates: int, seed: int) -> np.ndarray:
    """int64 ``[B, n]``: pair multiplicities drawn within every database of ``run``."""
    dbs = run.databases()
    masks = [run.database == d for d in dbs]
    counts = np.zeros((replicates, run.database.size), dtype=np.int64)
    for mask, c in zip(masks, draw_counts([int(m.sum()) for m in masks], replicates, seed), strict=True):
        counts[:, mask] = c
    return counts


def pose_bootstrap(runs: Mapping[str, Mapping[str, PoseRun]], replicates: int, seed: int,
                   level: float = 0.95) -> PoseBootstrap:
    """Replicates of every :data:`METRICS` statistic of every method and kind of pairs.

    Args:
        runs: method -> kind -> :class:`~vpr.evaluation.pose.PoseRun` (:attr:`PoseResults.runs`).
        replicates: ``B >= 1``.
        seed: bootstrap seed (kind ``k`` draws with ``seed + k``).
        level: confidence level in (0, 1).

    Raises:
        ValueError: runs of one kind that were not made on the same pairs (no pairing possible).
    """
    values: dict[str, dict[str, dict[str, float]]] = {m: {} for m in runs}
    samples: dict[str, dict[str, dict[str, np.ndarray]]] = {m: {} for m in runs}
    for k_i, kind in enumerate(KINDS):
        members = [(m, per[kind]) for m, per in runs.items() if kind in per]
        if not members:
            continue
        first = members[0][1]
        for name, run in members[1:]:
            same = np.array_equal(run.snapshot, first.snapshot) and np.array_equal(run.current, first.current)
            if not same:
                raise ValueError(f"pose bootstrap: method {name!r} was not evaluated on the same {kind} "
                                 f"pairs as {members[0][0]!r}")
        counts = _stratified_counts(first, int(replicates), int(seed) + k_i)
        for name, run in members:
            values[name][kind], samples[name][kind] = {}, {}
            for quantity, statistic in METRICS:
                err = getattr(run, f"{quantity}_error") * _DEG
                summary = summarize(err)
                if summary.count == 0:  # not measured (a compass's bearing, pairs all too close)
                    continue
                key = _metric(quantity, statistic)
                values[name][kind][key] = float(getattr(summary, statistic))
                samples[name][kind][key] = statistic_replicates(err, counts, statistic)
    return PoseBootstrap(values, samples, int(replicates), float(level))


def _got(boot: PoseBootstrap, members: Sequence[str], kind: str, metric: str
         ) -> list[tuple[float, np.ndarray]] | None:
    got = [(boot.values[m][kind][metric], boot.samples[m][kind][metric]) for m in members
           if metric in boot.values.get(m, {}).get(kind, {})]
    return got if got and len(got) == len(members) else None


def group_interval(boot: PoseBootstrap, members: Sequence[str], kind: str, metric: str
                   ) -> tuple[Interval, float, float] | None:
    """Mean of ``metric`` over ``members`` with its interval, and the members' min and max
    (None where a member has no such pairs)."""
    got = _got(boot, members, kind, metric)
    return None if got is None else members_interval(got, boot.level)


def difference_interval(boot: PoseBootstrap, a: Sequence[str], b: Sequence[str], kind: str, metric: str
                        ) -> Interval | None:
    """``mean(a) - mean(b)`` of ``metric`` with the interval over paired replicates."""
    ga, gb = _got(boot, a, kind, metric), _got(boot, b, kind, metric)
    return None if ga is None or gb is None else members_difference(ga, gb, boot.level)


def _verdict(iv: Interval) -> str:
    if iv.high < 0:
        return "lower"
    if iv.low > 0:
        return "higher"
    return "not separated"


def _baseline_group(groups: Sequence[MethodGroup], baseline: str) -> MethodGroup:
    return next(g for g in groups if baseline in g.members)


def interval_rows(boot: PoseBootstrap, groups: Sequence[MethodGroup]) -> list[list]:
    """CSV rows ``[group, members, kind, metric, value_deg, low, high, member_min, member_max,
    replicates]``."""
    rows = []
    for g in groups:
        for kind in KINDS:
            for quantity, statistic in METRICS:
                metric = _metric(quantity, statistic)
                got = group_interval(boot, g.members, kind, metric)
                if got is not None:
                    iv, lo, hi = got
                    rows.append([g.label, " ".join(g.members), kind, metric, iv.value, iv.low, iv.high,
                                 lo, hi, iv.replicates])
    return rows


def difference_rows(boot: PoseBootstrap, groups: Sequence[MethodGroup], baseline: str) -> list[list]:
    """CSV rows ``[group, baseline, kind, metric, difference_deg, low, high, verdict]`` of every group
    but the baseline's (verdict: ``lower`` / ``higher`` when the interval excludes 0)."""
    base = _baseline_group(groups, baseline)
    rows = []
    for g in groups:
        if g == base:
            continue
        for kind in KINDS:
            for quantity, statistic in METRICS:
                metric = _metric(quantity, statistic)
                iv = difference_interval(boot, g.members, base.members, kind, metric)
                if iv is not None:
                    rows.append([g.label, base.label, kind, metric, iv.value, iv.low, iv.high, _verdict(iv)])
    return rows


def intervals_markdown(boot: PoseBootstrap, groups: Sequence[MethodGroup], baseline: str,
                       kind_titles: Mapping[str, str]) -> list[str]:
    """The report section: per kind of pairs, every group's errors with intervals, then the
    differences against the baseline's group."""
    from vpr.evaluation.report import markdown_table

    header = ["Method"] + [f"{q.capitalize()} {s}" for q, s in METRICS]
    base = _baseline_group(groups, baseline)
    md = [f"## Confidence intervals (bootstrap over pairs, {100 * boot.level:g} %)", "",
          f"{boot.replicates} replicates: within every database (day/night database pair) as many "
          "pairs as it has, drawn with replacement, and every statistic recomputed; the same "
          "resampled pairs for every method (paired), so differences have intervals too. Errors in "
          "degrees. A group of runs (e.g. training seeds) shows the mean of its runs with the "
          "interval of that mean and, in braces, the runs' minimum and maximum. Differences are "
          f"against `{base.label}`: negative = smaller error; *lower* / *higher* where the interval "
          "excludes 0. Every row is in `pose_intervals.csv` and `pose_differences.csv`.", ""]
    for kind in KINDS:
        rows, diffs = [], []
        for g in groups:
            cells = []
            for quantity, statistic in METRICS:
                got = group_interval(boot, g.members, kind, _metric(quantity, statistic))
                if got is None:
                    cells.append("-")
                    continue
                iv, lo, hi = got
                cells.append(iv.format(1) + (f" {{{lo:.1f}-{hi:.1f}}}" if len(g.members) > 1 else ""))
            if all(c == "-" for c in cells):
                continue
            label = g.label if len(g.members) == 1 else f"{g.label} ({len(g.members)} runs)"
            rows.append([label, *cells])
            if g != base:
                ivs = [difference_interval(boot, g.members, base.members, kind, _metric(q, s))
                       for q, s in METRICS]
                diffs.append([f"{label} - {base.label}",
                              *("-" if iv is None else f"{iv.value:+.1f} [{iv.low:+.1f}, {iv.high:+.1f}] "
                                f"{_verdict(iv)}" for iv in ivs)])
        if not rows:
            continue
        md += [f"{kind_titles.get(kind, kind)}:", "", markdown_table(header, rows), ""]
        if diffs:
            md += [markdown_table(["Difference"] + header[1:], diffs), ""]
    return md
