"""Confidence intervals of the VPR report: per method, per group of runs (training seeds), and of
differences between two methods, all from the paired bootstrap replicates of
:attr:`vpr.evaluation.vpr.VprResults.bootstrap` (:mod:`vpr.metrics.bootstrap`).

A *group* is the methods of an experiment sharing ``group`` (:class:`~vpr.evaluation.config.MethodConfig`),
e.g. one hybrid model trained with three seeds: its value is the mean of the members' values and
its interval the percentile interval of the members' mean over the same replicates (the query
resampling; the spread over seeds is reported beside it as the members' minimum and maximum).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from vpr.evaluation.config import ExperimentConfig
from vpr.metrics.bootstrap import Interval, mean_interval

__all__ = ["MethodGroup", "method_groups", "metrics", "members_interval", "members_difference",
           "metric_interval", "difference_interval",
           "interval_rows", "intervals_markdown"]


@dataclass(frozen=True)
class MethodGroup:
    """A label and its member methods (one member: a method on its own)."""

    label: str
    members: tuple[str, ...]


def method_groups(cfg: ExperimentConfig, evaluated: Sequence[str]) -> list[MethodGroup]:
    """The experiment's methods grouped by ``group`` (config order; methods not evaluated left out)."""
    groups: dict[str, list[str]] = {}
    for m in cfg.methods:
        if m.name in evaluated:
            groups.setdefault(m.group or m.name, []).append(m.name)
    return [MethodGroup(k, tuple(v)) for k, v in groups.items()]


def metrics(recall_ks: Sequence[int]) -> list[str]:
    """Metric names: ``pr_auc`` and ``recall_at_<k>`` for every K."""
    return ["pr_auc"] + [f"recall_at_{k}" for k in recall_ks]


def members_interval(got: Sequence[tuple[float, np.ndarray]], level: float) -> tuple[Interval, float, float]:
    """The mean of the members' values with its interval over their paired replicates, and the
    members' minimum and maximum; ``got``: per member ``(value, replicates [B])``."""
    values = [g[0] for g in got]
    return mean_interval(values, [g[1] for g in got], level), min(values), max(values)


def members_difference(ga: Sequence[tuple[float, np.ndarray]], gb: Sequence[tuple[float, np.ndarray]],
                       level: float) -> Interval:
    """``mean(a) - mean(b)`` of two groups of ``(value, replicates [B])`` with the interval of the
    paired replicate differences."""
    value = float(np.mean([g[0] for g in ga]) - np.mean([g[0] for g in gb]))
    samples = np.mean([g[1] for g in ga], axis=0) - np.mean([g[1] for g in gb], axis=0)
    return mean_interval([value], [samples], level)


def _value_and_samples(results, method: str, subset: str, factor: int, metric: str
                       ) -> tuple[float, np.ndarray] | None:
    boot = results.bootstrap.get(method, {}).get(subset, {}).get(factor)
    if boot is None:
        return None
    if metric == "pr_auc":
        return float(results.auc[method][subset][factor]), boot["pr_auc"]
    k = list(results.recall_ks).index(int(metric.removeprefix("recall_at_")))
    return float(results.recall[method][subset][factor][k]), boot["recall"][:, k]


def metric_interval(results, members: Sequence[str], subset: str, factor: int, metric: str
                    ) -> tuple[Interval, float, float] | None:
    """Mean over ``members`` with its interval, and the members' minimum and maximum value.

    Args:
        results: :class:`vpr.evaluation.vpr.VprResults` with bootstrap replicates.
        members: method names (one for a single run).
        metric: ``pr_auc`` or ``recall_at_<k>`` (a K of ``results.recall_ks``).

    Returns:
        ``(interval, min, max)``, or None where a member has no value in this cell.
    """
    got = [_value_and_samples(results, m, subset, factor, metric) for m in members]
    if not got or any(g is None for g in got):
        return None
    return members_interval(got, results.confidence)


def difference_interval(results, a: Sequence[str], b: Sequence[str], subset: str, factor: int,
                        metric: str = "pr_auc") -> Interval | None:
    """``mean(a) - mean(b)`` with the interval over paired replicates (None where a value is missing)."""
    ga = [_value_and_samples(results, m, subset, factor, metric) for m in a]
    gb = [_value_and_samples(results, m, subset, factor, metric) for m in b]
    if not ga or not gb or any(g is None for g in ga + gb):
        return None
    return members_difference(ga, gb, results.confidence)


def interval_rows(results, groups: Sequence[MethodGroup], spacing_label: Mapping[int, str]
                  ) -> list[list]:
    """CSV rows ``[group, members, subset, spacing, metric, value, low, high, member_min, member_max,
    replicates]`` of every group, subset, spacing and metric."""
    rows = []
    for g in groups:
        for subset in results.subset_kinds:
            for f in sorted(results.spacing_cm):
                for metric in metrics(results.recall_ks):
                    got = metric_interval(results, g.members, subset, f, metric)
                    if got is None:
                        continue
                    iv, lo, hi = got
                    rows.append([g.label, " ".join(g.members), subset, spacing_label[f], metric, iv.value,
                                 iv.low, iv.high, lo, hi, iv.replicates])
    return rows


def intervals_markdown(results, groups: Sequence[MethodGroup], spacing_label: Mapping[int, str]) -> list[str]:
    """The report section: PR AUC, Recall@1 and Recall@(largest K) with intervals, one table per
    metric and spacing (groups of several runs as ``label (n runs)``, their min-max beside)."""
    from vpr.evaluation.report import markdown_table

    if not results.bootstrap:
        return []
    ks = list(results.recall_ks)
    shown = ["pr_auc", f"recall_at_{ks[0]}"] + ([f"recall_at_{ks[-1]}"] if len(ks) > 1 else [])
    subsets = list(results.subset_kinds)
    n_boot = next(boot["pr_auc"].size for per in results.bootstrap.values() for cell in per.values()
                  for boot in cell.values())
    md = [f"## Confidence intervals (bootstrap over queries, {100 * results.confidence:g} %)", "",
          f"{n_boot} replicates: every variant pair's queries drawn with replacement, the metric "
          "recomputed as defined above (thresholds, macro-averaging); the same resampled queries for "
          "every method (paired), so differences have intervals too. A group of runs (e.g. training "
          "seeds) shows the mean of its runs with the interval of that mean and, in braces, the "
          "runs' minimum and maximum. Every row is in `intervals.csv`.", ""]
    for metric in shown:
        for f in sorted(results.spacing_cm):
            rows = []
            for g in groups:
                cells = []
                for s in subsets:
                    got = metric_interval(results, g.members, s, f, metric)
                    if got is None:
                        cells.append("-")
                        continue
                    iv, lo, hi = got
                    spread = f" {{{lo:.2f}-{hi:.2f}}}" if len(g.members) > 1 else ""
                    cells.append(iv.format() + spread)
                label = g.label if len(g.members) == 1 else f"{g.label} ({len(g.members)} runs)"
                rows.append([label, *cells])
            md += [f"{metric.replace('_', ' ')}, {spacing_label[f]}:", "",
                   markdown_table(["Method"] + subsets, rows), ""]
    return md
