"""Markdown + CSV + PNG reports of the evaluation runs, with the papers' numbers alongside.

``write_pose_report`` (paper 001 layout: Tables 1/13, Figures 8/20/27, Table 9) and
``write_vpr_report`` (paper 000 layout: Fig. 17 table, PR curves, Fig. 19) write into REPORT_DIR:
``report.md``, CSV tables, PNG figures, ``results.json`` (the headline figures) and
``experiment.json`` (the config that produced them). Numbers from the papers come from
``configs/experiments/paper_reference.yaml``; findings are computed (:mod:`.findings`).
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from vpr.data.config import load_yaml
from vpr.evaluation.config import REFERENCE_FILE, ExperimentConfig
from vpr.evaluation.findings import Finding, pose_findings
from vpr.evaluation.plots import plot_error_vs_distance, plot_vector_field
from vpr.evaluation.pose import KINDS, PoseResults
from vpr.metrics.pose import bin_by_distance, call_totals, runtime_stats

__all__ = ["load_reference", "markdown_table", "write_csv", "pose_headline", "write_pose_report",
           "finite_or_none", "findings_markdown", "warnings_markdown", "runtime_reference",
           "runtime_headline"]

DEG = 180.0 / math.pi
_KIND_TITLE = {"same": "same database (constant illumination)", "cross": "day/night across databases"}


def load_reference(experiment: str) -> dict[str, Any]:
    """The papers' numbers for ``experiment`` (empty if the reference file has none)."""
    return dict((load_yaml(REFERENCE_FILE) or {}).get(experiment, {}))


def finite_or_none(x: float) -> float | None:
    """``x`` rounded to 4 decimals, or None for NaN / inf (JSON has no NaN)."""
    return round(float(x), 4) if x is not None and math.isfinite(float(x)) else None


def _fmt(x: Any, digits: int = 2) -> str:
    if x is None:
        return "–"
    if isinstance(x, float | np.floating):
        return f"{x:.{digits}f}" if math.isfinite(x) else "–"
    return str(x)


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[Any]], digits: int = 2) -> str:
    """A GitHub Markdown table (floats with ``digits`` decimals, NaN/None as a dash)."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_fmt(v, digits) for v in r) + " |" for r in rows]
    return "\n".join(lines)


def write_csv(path: Path, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> Path:
    """Write a CSV table (NaN written as empty)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(header)
        for r in rows:
            w.writerow(["" if isinstance(v, float) and not math.isfinite(v) else v for v in r])
    return path


def findings_markdown(findings: Sequence[Finding]) -> str:
    """Bullet list: holds / does not hold / undecided, the paper's statement and our numbers."""
    mark = {True: "**holds**", False: "**does not hold**", None: "**undecided**"}
    return "\n".join(f"- {mark[f.holds]}: {f.text} ({f.source}). Here: {f.evidence}." for f in findings)


def warnings_markdown(warnings: Sequence[str]) -> list[str]:
    """The report's ``## Warnings`` section (Markdown lines; none without warnings)."""
    if not warnings:
        return []
    return ["## Warnings", "", *(f"- **warning**: {w}." for w in warnings), ""]


# ------------------------------------------------------------------------------------- pose
def pose_headline(results: PoseResults) -> dict[str, dict[str, float | None]]:
    """Per method: ``{same,cross}_{bearing,orientation}_{mean,median,p95}_deg`` (None if absent)."""
    out: dict[str, dict[str, float | None]] = {}
    for method, per in results.runs.items():
        row: dict[str, float | None] = {}
        for kind in KINDS:
            s = per[kind].summary_deg() if kind in per else None
            for q in ("bearing", "orientation"):
                row |= _figures_deg(s, q, f"{kind}_")
                row[f"{kind}_{q}_count"] = int(s[q]["count"]) if s else 0
        out[method] = row
    return out


def _figures_deg(summary: dict[str, Any] | None, quantity: str, prefix: str = "") -> dict[str, float | None]:
    """``{prefix}{quantity}_{mean,median,p95}_deg`` of a ``summary_deg()`` dict (None where the
    figure is not finite or there is no summary)."""
    return {f"{prefix}{quantity}_{stat}_deg": finite_or_none(summary[quantity][stat]) if summary else None
            for stat in ("mean", "median", "p95")}


def _paper_error_row(ref: dict[str, Any], kind: str, method: str) -> list[Any] | None:
    e = ref.get("errors", {}).get(kind, {}).get(method)
    if not e:
        return None
    o, b = e.get("orientation", {}), e.get("bearing", {})
    src = ref["errors"][kind].get(f"{method}_source", ref["errors"][kind].get("source", "paper"))
    return [f"*{src}*", o.get("mean"), o.get("median"), o.get("p95"), b.get("mean"), b.get("median"),
            b.get("p95"), None]


def write_pose_report(cfg: ExperimentConfig, results: PoseResults, out: Path, dataset: Path,
                      fmt: str, wall_s: float) -> dict[str, Any]:
    """Write the paper 001 style report into ``out``; return the headline JSON object."""
    out.mkdir(parents=True, exist_ok=True)
    ref = load_reference(cfg.name) or load_reference("fleer-pose")
    p = cfg.pose
    kinds = {m.name: m.method for m in cfg.methods}
    md = [f"# {cfg.name}: relative-pose evaluation (paper 001 protocol)", "",
          f"Dataset `{dataset}`, format `{fmt}`; seed {cfg.seed}; "
          f"{p.same_pairs} random pairs per database, {p.cross_pairs} per day/night database pair "
          f"(paper: 10000 each); wall time {wall_s:.0f} s.", "",
          "Errors in degrees: orientation |wrap(psi_est - psi_true)|, bearing |wrap(alpha_est - "
          f"alpha_true)|, bearing left out below {100 * p.min_bearing_distance:.0f} cm.", ""]
    md += warnings_markdown(results.warnings)
    md += ["Databases: " + ", ".join(sorted({ps.database for ps in results.pairsets if ps.kind == "same"}))
           + "; day/night pairs: " + (", ".join(sorted({ps.database for ps in results.pairsets
                                                        if ps.kind == "cross"})) or "none"), ""]
    header = ["Method", "Orient. mean", "Orient. median", "Orient. 95%", "Bearing mean", "Bearing median",
              "Bearing 95%", "pairs"]
    err_rows, bin_rows = [], []
    for k_i, kind in enumerate(KINDS):
        table = f"Table {(1, 13)[k_i]}"
        rows = []
        for method, per in results.runs.items():
            if kind not in per:
                continue
            s = per[kind].summary_deg()
            o, b = s["orientation"], s["bearing"]
            rows.append([method, o["mean"], o["median"], o["p95"], b["mean"], b["median"], b["p95"],
                         o["count"]])
            err_rows += [[method, kind, q, s[q]["mean"], s[q]["median"], s[q]["p95"], s[q]["count"]]
                         for q in ("orientation", "bearing")]
        if not rows:
            md += [f"## {table} layout: {_KIND_TITLE[kind]}", "", "No such pairs in this dataset.", ""]
            continue
        for name in ("minwarping", "compass"):
            paper = _paper_error_row(ref, kind, name)
            if paper is not None:
                rows.append(paper)
        md += [f"## {table} layout: {_KIND_TITLE[kind]}", "", markdown_table(header, rows), ""]
        bins = {}
        for method, per in results.runs.items():
            if kind not in per:
                continue
            run = per[kind]
            bins[method] = {q: bin_by_distance(run.distance, getattr(run, f"{q}_error") * DEG,
                                               p.bin_width, p.min_bin_count)
                            for q in ("orientation", "bearing")}
            for q, bq in bins[method].items():
                bin_rows += [[method, kind, q, round(float(c), 6), n, mn, md_, p95] for c, n, mn, md_, p95 in
                             zip(bq.centers, bq.count, bq.mean, bq.median, bq.p95, strict=True)]
        fig = ("Figure 8", "Figure 20")[k_i]
        png = plot_error_vs_distance(bins, f"{cfg.name}: {_KIND_TITLE[kind]} ({fig} layout)",
                                     out / f"error_vs_distance_{kind}.png", ymax=(30.0, 180.0)[k_i])
        md += [f"![{fig} layout]({png.name})", "",
               f"Paper reference: {ref.get('figures', {}).get(('fig8', 'fig20')[k_i], fig)}. Bins of "
               f"{100 * p.bin_width:.0f} cm centred on multiples of {100 * p.bin_width:.0f} cm with at least "
               f"{p.min_bin_count} pairs (paper: 100); a distance on a bin edge (e.g. the 15 cm "
               f"neighbours of a 15 cm grid) falls into the upper bin.", ""]
    db_md, by_database = _database_section(results, out)
    md += db_md
    intervals = _interval_section(cfg, results, out)
    md += intervals.pop("markdown")
    write_csv(out / "pose_errors.csv", ["method", "kind", "quantity", "mean_deg", "median_deg", "p95_deg",
                                        "count"], err_rows)
    write_csv(out / "pose_errors_by_distance.csv", ["method", "kind", "quantity", "bin_center_m", "count",
                                                    "mean_deg", "median_deg", "p95_deg"], bin_rows)
    md += _runtime_section(results, ref, out)
    for method, vf in results.fields.items():
        png = plot_vector_field(vf, f"{method}: bearing vector field, {results.field_database}",
                                out / f"vector_field_{method}.png")
        md += [f"## Figure 27 layout: {method}", "", f"![vector field]({png.name})", "",
               f"Paper: {ref.get('figures', {}).get('fig27', 'Figure 27')}.", ""]
    md += plugin_sections(cfg, results, out, dataset)
    mw = next((m for m, k in kinds.items() if k == "minwarping"), None)
    cp = next((m for m, k in kinds.items() if k == "compass"), None)
    found = pose_findings(results.runs, mw, cp, ref.get("findings", []), p.bin_width, p.min_bin_count)
    md += [f"## Paper 001 findings on this data ({mw})", "", findings_markdown(found), ""]
    (out / "report.md").write_text("\n".join(md), encoding="utf-8")
    headline = pose_headline(results)
    doc = {"experiment": cfg.name, "dataset": str(dataset), "methods": headline,
           "runtimes": runtime_headline(cfg, results), "databases": by_database,
           "findings": {f.id: f.holds for f in found}, "warnings": list(results.warnings),
           **intervals, "wall_s": round(wall_s, 1)}
    (out / "results.json").write_text(json.dumps(doc, indent=2), encoding="utf-8")
    (out / "experiment.json").write_text(json.dumps(cfg.to_dict(), indent=2, default=str), encoding="utf-8")
    return doc


def _interval_section(cfg: ExperimentConfig, results: PoseResults, out: Path) -> dict[str, Any]:
    """Bootstrap intervals (``pose.bootstrap`` replicates, 0 = none): writes ``pose_intervals.csv``
    and ``pose_differences.csv``; returns ``markdown`` (the report lines) and, for ``results.json``,
    ``intervals`` (group -> kind -> metric -> value, low, high) and ``differences`` (group ->
    kind -> metric -> difference, low, high, verdict) against ``baseline``."""
    from vpr.evaluation.intervals import method_groups
    from vpr.evaluation.pose_intervals import (
        difference_rows,
        interval_rows,
        intervals_markdown,
        pose_bootstrap,
    )

    p = cfg.pose
    evaluated = list(results.runs)
    if p.bootstrap == 0 or not evaluated:
        return {"markdown": []}
    first = next(m.name for m in cfg.methods if m.name in evaluated)
    baseline = p.baseline if p.baseline in evaluated else first
    groups = method_groups(cfg, evaluated)
    boot = pose_bootstrap(results.runs, p.bootstrap, cfg.seed, p.confidence)
    rows = interval_rows(boot, groups)
    diffs = difference_rows(boot, groups, baseline)
    write_csv(out / "pose_intervals.csv", ["group", "members", "kind", "metric", "value_deg", "low_deg",
                                           "high_deg", "member_min_deg", "member_max_deg", "replicates"],
              rows)
    write_csv(out / "pose_differences.csv", ["group", "baseline", "kind", "metric", "difference_deg",
                                             "low_deg", "high_deg", "verdict"], diffs)
    nested: dict[str, Any] = {}
    for g, _, kind, metric, value, low, high, *_ in rows:
        nested.setdefault(g, {}).setdefault(kind, {})[metric] = {
            "value": finite_or_none(value), "low": finite_or_none(low), "high": finite_or_none(high)}
    vs: dict[str, Any] = {}
    for g, _, kind, metric, value, low, high, verdict in diffs:
        vs.setdefault(g, {}).setdefault(kind, {})[metric] = {
            "difference": finite_or_none(value), "low": finite_or_none(low), "high": finite_or_none(high),
            "verdict": verdict}
    return {"markdown": intervals_markdown(boot, groups, baseline, _KIND_TITLE), "intervals": nested,
            "baseline": next(g.label for g in groups if baseline in g.members), "differences": vs}


def runtime_reference(cfg: ExperimentConfig, results: PoseResults) -> str | None:
    """The in-run reference of the runtime ratios: the MinWarping method in paper 001's
    configuration (``preset: fleer``, compass acceleration 0.3: its 7.8 ms homing step) if the
    experiment has one, else its first MinWarping method; None without timed MinWarping."""
    timed = [m for m in cfg.methods if m.method == "minwarping" and results.runtimes.get(m.name)]
    fleer = [m for m in timed if m.params.get("preset") == "fleer"]
    return (fleer or timed)[0].name if timed else None


def runtime_headline(cfg: ExperimentConfig, results: PoseResults) -> dict[str, Any]:
    """Per-call runtimes for ``results.json`` and the console: ``reference`` (see
    :func:`runtime_reference`), ``reference_ms`` and per method ``median_ms``, ``p95_ms`` (the
    stages summed call by call) and ``x_reference`` (median over the reference's median; None
    without a reference)."""
    ref = runtime_reference(cfg, results)
    totals = {name: call_totals(times) for name, times in results.runtimes.items()}
    ref_ms = float(np.median(totals[ref])) if ref else None
    methods = {}
    for name, tot in totals.items():
        if tot.size == 0:
            continue
        st = runtime_stats({name: tot})[0]
        methods[name] = {"median_ms": round(st.median_ms, 4), "p95_ms": round(st.p95_ms, 4),
                         "x_reference": round(st.median_ms / ref_ms, 4) if ref_ms else None}
    return {"reference": ref, "reference_ms": None if ref_ms is None else round(ref_ms, 4),
            "methods": methods}


def _database_section(results: PoseResults, out: Path) -> tuple[list[str], dict[str, Any]]:
    """Per-database errors: ``pose_errors_by_database.csv``, one Markdown table per kind with more
    than one database (pooled figures hide a single database that fails, e.g. one setting's night
    with 180 deg orientation flips), and ``{method: {kind: {database: figures}}}`` for
    ``results.json`` (degrees; None where no pair was measured)."""
    header = ["Method", "Database", "Orient. median", "Orient. 95%", "Bearing mean", "Bearing median",
              "Bearing 95%", "pairs"]
    md: list[str] = []
    csv_rows: list[list[Any]] = []
    doc: dict[str, Any] = {}
    for kind in KINDS:
        rows = []
        for method, per in results.runs.items():
            if kind not in per:
                continue
            run = per[kind]
            for db in run.databases():
                s = run.summary_deg(db)
                o, b = s["orientation"], s["bearing"]
                rows.append([method, db, o["median"], o["p95"], b["mean"], b["median"], b["p95"], o["count"]])
                csv_rows += [[method, kind, db, q, s[q]["mean"], s[q]["median"], s[q]["p95"], s[q]["count"]]
                             for q in ("orientation", "bearing")]
                doc.setdefault(method, {}).setdefault(kind, {})[db] = (
                    _figures_deg(s, "orientation") | _figures_deg(s, "bearing") | {"pairs": int(o["count"])})
        if len({r[1] for r in rows}) > 1:
            md += [f"## Per database: {_KIND_TITLE[kind]}", "", markdown_table(header, rows), ""]
    write_csv(out / "pose_errors_by_database.csv", ["method", "kind", "database", "quantity", "mean_deg",
                                                    "median_deg", "p95_deg", "count"], csv_rows)
    return md, doc


def plugin_sections(cfg: ExperimentConfig, results: Any, out: Path, dataset: Path) -> list[str]:
    """Markdown of the plug-ins' report hooks (``EvalMethod.report_extras``), one call per hook.

    ``results`` is the pose or VPR results object; its ``extras`` name the hooks. A hook
    ``fn(items, *, cfg, results, out, dataset) -> list[str]`` gets every item naming it, may write
    figures into ``out`` and returns Markdown lines. Nothing is imported without items.
    """
    from vpr.evaluation.methods import import_hook

    hooks: dict[str, list[dict[str, Any]]] = {}
    for item in results.extras:
        hooks.setdefault(str(item["hook"]), []).append(item)
    md: list[str] = []
    for hook, items in hooks.items():
        fn = import_hook(hook, f"report hook of {', '.join(i['name'] for i in items)}")
        md += list(fn(items, cfg=cfg, results=results, out=out, dataset=dataset))
    return md


def _runtime_section(results: PoseResults, ref: dict[str, Any], out: Path) -> list[str]:
    """Table 9 layout: stages x (median, 95%) per method, the paper's desktop/embedded columns."""
    stats = {m: {r.stage: r for r in runtime_stats(t)} for m, t in results.runtimes.items() if t}
    stages = list(dict.fromkeys(s for per in stats.values() for s in per))
    paper = ref.get("runtime", {})
    header = ["Stage"] + [f"{m} {q}" for m in stats for q in ("median", "95%")]
    header += [f"paper {sys} {q}" for sys in ("desktop", "embedded") for q in ("median", "95%")]
    rows, csv_rows = [], []
    for stage in stages:
        row: list[Any] = [stage]
        for m, per in stats.items():
            r = per.get(stage)
            row += [r.median_ms, r.p95_ms] if r else [None, None]
            if r:
                csv_rows.append([m, stage, r.median_ms, r.p95_ms, r.count])
        for sys in ("desktop", "embedded"):
            v = paper.get(sys, {}).get(stage, {})
            row += [v.get("median"), v.get("p95")]
        rows.append(row)
    write_csv(out / "runtime.csv", ["method", "stage", "median_ms", "p95_ms", "count"], csv_rows)
    n = max((r.count for per in stats.values() for r in per.values()), default=0)
    return ["## Table 9 layout: runtimes (ms, wall clock, this machine)", "",
            markdown_table(header, rows), "",
            f"{n} timed pairs per method, one call at a time, the methods interleaved pair by pair. "
            f"Paper: {paper.get('source', 'Table 9')}; "
            f"its MinWarping homing step takes {paper.get('homing_desktop', {}).get('median', '–')} ms "
            f"median on the desktop ({paper.get('homing_source', '')}).", ""]
