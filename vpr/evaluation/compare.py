"""One experiment on several datasets (e.g. two lighting modes), side by side with the papers.

``panonav evaluate EXPERIMENT --dataset A --dataset B --out DIR`` runs the experiment on every
dataset into ``DIR/<label>/`` (the usual report each) and writes ``DIR/comparison.md`` and
``DIR/comparison.json``: the headline figures of every dataset next to each other and next to the
papers' numbers (``configs/experiments/paper_reference.yaml``), the paper findings per dataset,
and, for the pose protocol, the issue-11 targets (``targets`` in the reference file) per dataset.

A dataset's label is its lighting mode from ``metadata.json`` (``spec.lighting``, else the mode
its settings were rendered with: ``settings.<name>.lighting``, ``mixed`` if they differ;
``default`` for datasets written before that key existed) unless ``labels`` are given; repeated
labels get the dataset name appended.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

from vpr.evaluation.config import ExperimentConfig, load_experiment
from vpr.evaluation.report import load_reference, markdown_table

__all__ = ["dataset_label", "compare_datasets", "comparison_markdown"]

_STATS = ("median", "mean", "p95")


def dataset_label(dataset: str | Path) -> str:
    """``<lighting>`` of a dataset folder from its metadata.json: the spec's ``lighting``, else the
    settings' resolved ``lighting`` (``mixed`` if they differ), else ``default`` (older datasets)."""
    path = Path(dataset) / "metadata.json"
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise FileNotFoundError(f"{path}: cannot read dataset metadata: {err}") from None
    lighting = (meta.get("spec") or {}).get("lighting")
    if lighting:
        return str(lighting)
    modes = {s.get("lighting") for s in (meta.get("settings") or {}).values()}
    if not modes or None in modes:
        return "default"
    return modes.pop() if len(modes) == 1 else "mixed"


def _labels(datasets: list[Path], labels: list[str] | None) -> list[str]:
    if labels is not None and len(labels) != len(datasets):
        raise ValueError(f"labels: expected one per dataset ({len(datasets)}), got {len(labels)}")
    out = list(labels) if labels is not None else [dataset_label(d) for d in datasets]
    for i, lab in enumerate(out):
        if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9._+-]*", lab):
            raise ValueError(f"labels[{i}]: expected a folder-safe name, got {lab!r}")
    if len(set(out)) < len(out):
        out = [f"{lab}-{d.name}" if out.count(lab) > 1 else lab for lab, d in zip(out, datasets, strict=True)]
    if len(set(out)) < len(out):
        raise ValueError(f"labels: datasets must be told apart, got {out}")
    return out


def _pose_tables(docs: dict[str, dict], ref: dict[str, Any]) -> list[str]:
    md = []
    for kind, title in (("same", "same database (Table 1 layout)"), ("cross", "day/night (Table 13 layout)")):
        header = ["Method", "data"] + [f"{q} {s}" for q in ("orient.", "bearing") for s in _STATS]
        rows = []
        for method in dict.fromkeys(m for d in docs.values() for m in d["methods"]):
            for label, doc in docs.items():
                r = doc["methods"].get(method)
                if r and r.get(f"{kind}_orientation_count"):
                    rows.append([method, label] + [r.get(f"{kind}_{q}_{s}_deg")
                                                   for q in ("orientation", "bearing") for s in _STATS])
            paper = ref.get("errors", {}).get(kind, {}).get(method)
            if paper:
                rows.append([method, "*paper*"] + [paper.get(q, {}).get(s) for q in ("orientation", "bearing")
                                                   for s in _STATS])
        if rows:
            md += [f"### {title}", "", markdown_table(header, rows), "",
                   f"Paper rows: {ref.get('errors', {}).get(kind, {}).get('source', 'paper 001')}.", ""]
    return md


def _database_tables(docs: dict[str, dict]) -> list[str]:
    """Per database (and day/night pair) of each method, the datasets side by side: orientation
    median and bearing median / mean in degrees (kinds with more than one database only)."""
    md = []
    for kind, title in (("same", "same database"), ("cross", "day/night")):
        methods = dict.fromkeys(m for d in docs.values() for m in d.get("databases", {})
                                if kind in d["databases"][m])
        for method in methods:
            per = {lab: d.get("databases", {}).get(method, {}).get(kind, {}) for lab, d in docs.items()}
            dbs = list(dict.fromkeys(db for p in per.values() for db in p))
            if len(dbs) < 2:
                continue
            cols = [(key, name) for key, name in (("orientation_median_deg", "orient. median"),
                                                  ("bearing_median_deg", "bearing median"),
                                                  ("bearing_mean_deg", "bearing mean"))
                    if any(f.get(key) is not None for p in per.values() for f in p.values())]
            header = ["Database"] + [f"{name} {lab}" for _, name in cols for lab in per]
            rows = [[db] + [per[lab].get(db, {}).get(key) for key, _ in cols for lab in per] for db in dbs]
            md += [f"### Per database, {title}: {method}", "", markdown_table(header, rows), ""]
    return md


def _check(value: float | None, op: str, bound: float) -> str:
    if value is None:
        return "–"
    ok = value <= bound if op == "<=" else value >= bound
    return f"{value:.2f} ({'met' if ok else 'missed'})"


def _pose_targets(docs: dict[str, dict], ref: dict[str, Any]) -> list[str]:
    targets = ref.get("targets", {})
    method = targets.get("method", "minwarping")
    if not targets.get("checks"):
        return []
    header = ["Target", "paper"] + list(docs)
    rows = []
    for t in targets["checks"]:
        row = [f"{t['figure']} {t['op']} {t.get('bound', '')}{' x median' if t.get('relative') else ''}",
               t.get("paper")]
        for doc in docs.values():
            r = doc["methods"].get(method, {})
            v = r.get(t["figure"])
            bound = float(t["bound"])
            if t.get("relative"):  # mean >= k * median
                med = r.get(t["relative"])
                row.append("–" if v is None or not med else _check(v / med, t["op"], bound))
            else:
                row.append(_check(v, t["op"], bound))
        rows.append(row)
    return [f"### Targets ({method}; {targets.get('source', '')})", "", markdown_table(header, rows), ""]


def _vpr_tables(docs: dict[str, dict]) -> list[str]:
    md = []
    rows_of = [r for d in docs.values() for r in d["methods"].values()]
    subsets = list(dict.fromkeys(s for r in rows_of for s in r["pr_auc"]))
    spacings = list(dict.fromkeys(sp for r in rows_of for per in r["pr_auc"].values() for sp in per))
    for sp in spacings:
        rows = []
        for method in dict.fromkeys(m for d in docs.values() for m in d["methods"]):
            for label, doc in docs.items():
                r = doc["methods"].get(method)
                if r:
                    rows.append([method, label] + [r["pr_auc"].get(s, {}).get(sp) for s in subsets])
        md += [f"### PR AUC, {sp} spacing (Fig. 17 layout)", "",
               markdown_table(["Method", "data"] + subsets, rows), ""]
    return md


def comparison_markdown(cfg: ExperimentConfig, docs: dict[str, dict], datasets: dict[str, str]) -> str:
    """The ``comparison.md`` text for the evaluation docs of several datasets (label -> doc)."""
    ref = load_reference(cfg.name) or load_reference("fleer-pose" if cfg.protocol == "pose" else
                                                     "offermann-vpr")
    md = [f"# {cfg.name}: side by side ({', '.join(docs)})", "",
          "Datasets: " + "; ".join(f"`{lab}` = `{datasets[lab]}` (report: `{lab}/report.md`)"
                                   for lab in docs) + ".", ""]
    if cfg.protocol == "pose":
        md += (["## Errors in degrees", ""] + _pose_tables(docs, ref) + _pose_targets(docs, ref)
               + _database_tables(docs))
    else:
        md += ["## PR AUC", ""] + _vpr_tables(docs)
        note = ref.get("pr_auc", {}).get("note")
        if note:
            md += [f"Paper: {note}", ""]
    ids = list(dict.fromkeys(f for d in docs.values() for f in d.get("findings", {})))
    text = {f.get("id"): f.get("text", "") for f in ref.get("findings", [])}
    mark = {True: "holds", False: "does not hold", None: "undecided"}
    rows = [[f"{fid}: {text.get(fid, '')}"] + [mark[d.get("findings", {}).get(fid)] for d in docs.values()]
            for fid in ids]
    md += ["## Paper findings", "", markdown_table(["Finding"] + list(docs), rows), ""]
    return "\n".join(md)


def compare_datasets(experiment: str | Path | ExperimentConfig, datasets: list[str | Path],
                     out: str | Path, labels: list[str] | None = None,
                     progress: bool = True) -> dict[str, Any]:
    """Run ``experiment`` on every dataset and write the side-by-side comparison into ``out``.

    Returns:
        ``{"experiment", "datasets": {label: path}, "runs": {label: headline doc}}`` (also in
        ``out/comparison.json``).

    Raises:
        ValueError: fewer than 2 datasets, labels that do not match, bad experiment.
        FileNotFoundError: a dataset folder without metadata.
    """
    from vpr.evaluation.runner import evaluate

    if len(datasets) < 2:
        raise ValueError(f"datasets: a comparison needs at least 2 datasets, got {len(datasets)}")
    cfg = experiment if isinstance(experiment, ExperimentConfig) else load_experiment(experiment)
    paths = [Path(d) for d in datasets]
    names = _labels(paths, labels)
    out = Path(out)
    docs = {lab: evaluate(cfg, p, out / lab, progress) for lab, p in zip(names, paths, strict=True)}
    where = {lab: str(p) for lab, p in zip(names, paths, strict=True)}
    (out / "comparison.md").write_text(comparison_markdown(cfg, docs, where), encoding="utf-8")
    doc = {"experiment": cfg.name, "datasets": where, "runs": docs}
    (out / "comparison.json").write_text(json.dumps(doc, indent=2), encoding="utf-8")
    return doc
