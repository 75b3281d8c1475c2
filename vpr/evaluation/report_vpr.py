"""Markdown + CSV + PNG report of the VPR protocol (paper 000 layout: Fig. 17, PR curves, Fig. 19).

Plug-in methods add their own sections through report hooks (:meth:`EvalMethod.report_extras`):
the trained models of :mod:`vpr.learning.hybrid.evaluation` add the Fig. 13-15 and Fig. 16/18 analogues and
the hybrid-against-baseline table (:func:`vpr.learning.hybrid.figures.report_sections`).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from vpr.evaluation.config import ExperimentConfig
from vpr.evaluation.findings import vpr_findings
from vpr.evaluation.intervals import interval_rows, intervals_markdown, method_groups
from vpr.evaluation.plots import plot_auc_heatmap, plot_pr_curves, plot_similarity_vs_distance
from vpr.evaluation.report import (
    findings_markdown,
    finite_or_none,
    load_reference,
    markdown_table,
    plugin_sections,
    warnings_markdown,
    write_csv,
)
from vpr.evaluation.vpr import VprResults

__all__ = ["vpr_headline", "write_vpr_report"]


def _spacing_label(cm: float) -> str:
    return f"{cm:g}cm"


def vpr_headline(results: VprResults) -> dict[str, dict[str, Any]]:
    """Per method: ``pr_auc`` -> subset -> ``"<spacing>cm"`` -> value, and ``recall_at_1`` alike."""
    out: dict[str, dict[str, Any]] = {}
    for method, per in results.auc.items():
        auc = {s: {_spacing_label(results.spacing_cm[f]): finite_or_none(v) for f, v in sorted(pf.items())}
               for s, pf in per.items()}
        r1 = {s: {_spacing_label(results.spacing_cm[f]): finite_or_none(float(v[0]))
                  for f, v in sorted(pf.items())} for s, pf in results.recall.get(method, {}).items()}
        out[method] = {"pr_auc": auc, "recall_at_1": r1,
                       "ms_per_distance": finite_or_none(results.ms_per_distance.get(method, float("nan")))}
    return out


def _cell(value: float, degenerate: bool) -> float | str:
    """A PR AUC table cell: the value, marked ``*`` when its (subset, spacing) is degenerate."""
    return f"{value:.2f}*" if degenerate and np.isfinite(value) else value


def _method_roles(cfg: ExperimentConfig) -> dict[str, str]:
    """Pick the compass / MinWarping methods with and without the edge filter for the findings."""
    roles: dict[str, str] = {}
    for m in cfg.methods:
        if m.method not in ("compass", "minwarping"):
            continue
        ef = bool(m.params.get("edge_filter", True))
        roles.setdefault(f"{m.method}_{'ef' if ef else 'raw'}", m.name)
    return roles


def write_vpr_report(cfg: ExperimentConfig, results: VprResults, out: Path, dataset: Path, fmt: str,
                     wall_s: float) -> dict[str, Any]:
    """Write the paper 000 style report into ``out``; return the headline JSON object."""
    out.mkdir(parents=True, exist_ok=True)
    ref = load_reference(cfg.name) or load_reference("offermann-vpr")
    p = cfg.vpr
    methods = list(results.auc)
    subsets = list(results.subset_kinds)
    factors = sorted(results.spacing_cm)
    labels = [_spacing_label(results.spacing_cm[f]) for f in factors]
    n_pairs = {s: sum(v.values()) for s, v in results.pair_counts.items()}
    kept = f", top {p.retrieval_k}" if p.retrieval_k else ", all map images"
    retrieval = f"`{p.retrieval.method}`{kept}"
    md = [f"# {cfg.name}: visual place recognition (paper 000 protocol)", "",
          f"Dataset `{dataset}`, format `{fmt}`, split `{p.split}`; retrieval {retrieval}; spatial "
          f"verification by every method; positives = same grid node; {p.n_thresholds} thresholds per "
          f"appearance subset, precision := 1 at zero recall, macro-averaged over variant pairs within a "
          f"setting, then over settings; wall time {wall_s:.0f} s.", "",
          "Variant pairs per subset: " + ", ".join(f"{s} {n_pairs.get(s, 0)}" for s in subsets) + ".", ""]
    md += warnings_markdown(results.warnings)
    values = np.full((len(methods), len(factors) * len(subsets)), np.nan)
    csv_rows = []
    for r, m in enumerate(methods):
        for g, f in enumerate(factors):
            for c, s in enumerate(subsets):
                v = results.auc[m].get(s, {}).get(f, float("nan"))
                values[r, g * len(subsets) + c] = v
                rec = results.recall.get(m, {}).get(s, {}).get(f)
                csv_rows.append([m, s, results.spacing_cm[f], v]
                                + (list(rec) if rec is not None else [float("nan")] * len(results.recall_ks)))
    write_csv(out / "pr_auc.csv", ["method", "subset", "spacing_cm", "pr_auc"]
              + [f"recall_at_{k}" for k in results.recall_ks], csv_rows)
    png = plot_auc_heatmap(values, methods, labels, subsets, f"{cfg.name}: PR AUC (Fig. 17 layout)",
                           out / "pr_auc.png")
    md += ["## Fig. 17 layout: PR AUC", "", f"![PR AUC]({png.name})", ""]
    for g, f in enumerate(factors):
        rows = [[m] + [_cell(values[r, g * len(subsets) + c], f in results.degenerate.get(s, {}))
                       for c, s in enumerate(subsets)] for r, m in enumerate(methods)]
        md += [f"**{labels[g]} spacing**", "", markdown_table(["Method"] + subsets, rows), ""]
    if results.degenerate:
        md += ["\\* degenerate: no query had a wrong candidate (see Warnings); 1 by construction.", ""]
    md += [f"Paper: {ref.get('pr_auc', {}).get('source', 'Fig. 17')}. "
           f"{ref.get('pr_auc', {}).get('note', '')}", ""]
    md += ["## Recall@K of each method's ranking of the whole map", "",
           "Recall@K = |TP| / |P| over image pairs (paper 000); with several map images per grid node "
           "it stays below 1 for K below that number even for a perfect ranking. Full table (K = "
           + ", ".join(map(str, results.recall_ks)) + ") in `pr_auc.csv`.", ""]
    for g, f in enumerate(factors):
        rows = [[m] + [float(results.recall[m].get(s, {}).get(f, [np.nan])[0]) for s in subsets]
                for m in methods]
        md += [f"Recall@1, {labels[g]}:", "", markdown_table(["Method"] + subsets, rows), ""]
    if results.bootstrap:
        groups = method_groups(cfg, methods)
        spacing = {f: _spacing_label(results.spacing_cm[f]) for f in factors}
        write_csv(out / "intervals.csv", ["group", "members", "subset", "spacing", "metric", "value",
                                          "low", "high", "member_min", "member_max", "replicates"],
                  interval_rows(results, groups, spacing))
        md += intervals_markdown(results, groups, spacing)
    if results.retrieval_recall and any(results.retrieval_recall.values()):
        rows = [[s] + [results.retrieval_recall.get(s, {}).get(f) for f in factors] for s in subsets]
        md += [f"## Recall@{p.retrieval_k} of the retrieval stage (`{p.retrieval.method}`)", "",
               markdown_table(["Subset"] + labels, rows), "",
               "The recall of spatial verification cannot exceed these values (paper 000).", ""]
    md += plugin_sections(cfg, results, out, dataset)
    md += ["## PR curves", ""]
    for g, f in enumerate(factors):
        png = plot_pr_curves(results.curves.get(f, {}), f"{cfg.name}: PR curves, {labels[g]} spacing",
                             out / f"pr_curves_{labels[g]}.png")
        md += [f"![PR curves {labels[g]}]({png.name})", ""]
    md += ["## Fig. 19 layout: similarity over capture distance", "",
           f"Finest spacing ({labels[0] if labels else '-'}), {100 * p.similarity_bin:.0f} cm bins, mean "
           f"(line) and standard deviation (band); each method's similarities scaled to [0, 1] over the "
           f"subset (like paper 000 Fig. 20) so that the methods share one axis; raw values in "
           f"`similarity_by_distance.csv`. "
           f"Paper: {ref.get('figures', {}).get('fig19', 'Fig. 19')}.", ""]
    sim_rows = []
    for s in subsets:
        series = results.similarity.get(s, {})
        if not series:
            continue
        scaled = {m: {"centers": v["centers"], "mean": v["normalized_mean"], "std": v["normalized_std"]}
                  for m, v in series.items()}
        png = plot_similarity_vs_distance(scaled, f"{cfg.name}: {s}", out / f"similarity_{s}.png",
                                          ylabel="similarity, min-max scaled per method")
        md += [f"![similarity {s}]({png.name})", ""]
        for m, v in series.items():
            sim_rows += [[m, s, round(float(c), 6), mu, sd, n] for c, mu, sd, n in
                         zip(v["centers"], v["mean"], v["std"], v["count"], strict=True)]
    write_csv(out / "similarity_by_distance.csv",
              ["method", "subset", "bin_center_m", "mean", "std", "count"], sim_rows)
    rows = [[m, results.ms_per_distance.get(m)] for m in methods]
    md += ["## Runtime", "", markdown_table(["Method", "ms per image distance (batched)"], rows, 3), ""]
    roles = _method_roles(cfg)
    pooled = _pooled_similarity(results)
    found = vpr_findings(results.auc, results.subset_kinds, pooled, roles, ref.get("findings", []))
    md += ["## Paper 000 findings on this data", "", findings_markdown(found), ""]
    (out / "report.md").write_text("\n".join(md), encoding="utf-8")
    degenerate = {s: [_spacing_label(results.spacing_cm[f]) for f in sorted(per)]
                  for s, per in results.degenerate.items()}
    doc = {"experiment": cfg.name, "dataset": str(dataset), "methods": vpr_headline(results),
           "findings": {f.id: f.holds for f in found}, "warnings": list(results.warnings),
           "degenerate": degenerate, "wall_s": round(wall_s, 1)}
    (out / "results.json").write_text(json.dumps(doc, indent=2), encoding="utf-8")
    (out / "experiment.json").write_text(json.dumps(cfg.to_dict(), indent=2, default=str), encoding="utf-8")
    return doc


def _pooled_similarity(results: VprResults) -> dict[str, dict[str, np.ndarray]]:
    """Per method, the similarity curve pooled over all subsets (count-weighted bin means)."""
    out = {}
    methods = {m for per in results.similarity.values() for m in per}
    for m in methods:
        acc: dict[float, list[float]] = {}
        for per in results.similarity.values():
            v = per.get(m)
            if v is None:
                continue
            for c, mu, n in zip(v["centers"], v["mean"], v["count"], strict=True):
                a = acc.setdefault(round(float(c), 6), [0.0, 0.0])
                a[0] += mu * n
                a[1] += n
        centers = np.array(sorted(acc))
        out[m] = {"centers": centers, "mean": np.array([acc[c][0] / acc[c][1] for c in centers]),
                  "std": np.zeros(centers.size)}
    return out
