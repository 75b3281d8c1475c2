"""``panonav evaluate EXPERIMENT --dataset DIR [--dataset DIR2 ...] --out REPORT_DIR [--json]``.

A thin CLI layer. With several ``--dataset`` the experiment runs on each (``REPORT_DIR/<label>/``)
and ``REPORT_DIR/comparison.md`` puts them side by side with the papers' numbers
(:mod:`vpr.evaluation.compare`; labels from ``--label`` or the datasets' lighting mode).

``--json`` prints one object keyed by method name: for ``fleer-pose`` (pose protocol) each method
has ``{same,cross}_{bearing,orientation}_{mean,median,p95}_deg`` and pair counts; for
``offermann-vpr`` (VPR protocol) ``pr_auc`` -> appearance subset -> ``"<spacing>cm"`` -> value.
"""

from __future__ import annotations

import argparse
import json

__all__ = ["register", "summary_console"]


def _cmd_evaluate(args: argparse.Namespace) -> int:
    from vpr.evaluation.runner import evaluate

    if len(args.dataset) > 1 or args.label:
        return _cmd_compare(args)
    doc = evaluate(args.experiment, args.dataset[0], args.out, progress=not args.json)
    if args.json:
        print(json.dumps(doc["methods"]))
        return 0
    _print_summary(doc, args.out)
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from vpr.evaluation.compare import compare_datasets

    doc = compare_datasets(args.experiment, args.dataset, args.out, labels=args.label or None,
                           progress=not args.json)
    if args.json:
        print(json.dumps({label: run["methods"] for label, run in doc["runs"].items()}))
        return 0
    for label, run in doc["runs"].items():
        print(f"[{label}] {doc['datasets'][label]}")
        _print_summary(run, f"{args.out}/{label}")
    print(f"side by side: {args.out}/comparison.md")
    return 0


def _pose_table(doc: dict):
    from rich.table import Table

    table = Table(title=f"{doc['experiment']}: errors in degrees ({doc['wall_s']:.0f} s)")
    for col in ("method", "pairs", "orient. mean", "median", "95%", "bearing mean", "median", "95%"):
        table.add_column(col, justify="left" if col in ("method", "pairs") else "right",
                         no_wrap=col == "method")
    for name, row in doc["methods"].items():
        for kind in ("same", "cross"):
            if not row.get(f"{kind}_orientation_count"):
                continue
            vals = [row.get(f"{kind}_{q}_{st}_deg") for q in ("orientation", "bearing")
                    for st in ("mean", "median", "p95")]
            table.add_row(name, kind, *("–" if v is None else f"{v:.2f}" for v in vals))
    return [table]


def _runtime_table(doc: dict):
    """Per-pair runtimes with their ratio to the in-run reference (empty without timings)."""
    from rich.table import Table

    rt = doc.get("runtimes") or {}
    if not rt.get("methods"):
        return []
    ref = rt.get("reference")
    title = (f"runtime per pair, ms (x = ratio to the in-run reference {ref}, "
             f"{rt['reference_ms']:.2f} ms)" if ref else "runtime per pair, ms (no in-run reference)")
    table = Table(title=title)
    for col in ("method", "median", "95%", "x reference"):
        table.add_column(col, justify="left" if col == "method" else "right", no_wrap=col == "method")
    for name, r in rt["methods"].items():
        x = r.get("x_reference")
        table.add_row(name, f"{r['median_ms']:.2f}", f"{r['p95_ms']:.2f}", "–" if x is None else f"{x:.2f}")
    return [table]


def _vpr_tables(doc: dict):
    from rich.table import Table

    tables = []
    methods = doc["methods"]
    subsets = list(dict.fromkeys(s for r in methods.values() for s in r["pr_auc"]))
    spacings = list(dict.fromkeys(sp for r in methods.values() for per in r["pr_auc"].values() for sp in per))
    degenerate = doc.get("degenerate", {})
    for sp in spacings:
        marked = [s for s in subsets if sp in degenerate.get(s, ())]
        table = Table(title=f"{doc['experiment']}: PR AUC, {sp} spacing ({doc['wall_s']:.0f} s)",
                      caption="* degenerate: no query had a wrong candidate (1 by construction)"
                      if marked else None)
        table.add_column("method", no_wrap=True)
        for s in subsets:
            table.add_column(s, justify="right")
        for name, r in methods.items():
            vals = [r["pr_auc"].get(s, {}).get(sp) for s in subsets]
            table.add_row(name, *("–" if v is None else f"{v:.2f}" + ("*" if s in marked else "")
                                  for s, v in zip(subsets, vals, strict=True)))
        tables.append(table)
    return tables


def summary_console(file=None):
    """The rich console of the summary tables: on a terminal its width; otherwise (a pipe, a
    file) wide enough that no table cuts or wraps a method name (rich's default is 80 columns)."""
    from rich.console import Console

    console = Console(file=file)
    return console if console.is_terminal else Console(file=file, width=_PIPE_WIDTH)


_PIPE_WIDTH = 400  # columns of the summary when stdout is not a terminal


def _print_summary(doc: dict, out: str) -> None:
    console = summary_console()
    vpr = any("pr_auc" in r for r in doc["methods"].values())
    for table in _vpr_tables(doc) if vpr else _pose_table(doc) + _runtime_table(doc):
        console.print(table)
    if doc.get("warnings"):
        console.print(f"{len(doc['warnings'])} warning(s) about degenerate subsets or databases: on "
                      "stderr and in the report's Warnings section")
    held = [k for k, v in doc["findings"].items() if v is True]
    console.print(f"paper findings holding on this data: {len(held)} of {len(doc['findings'])} "
                  f"({', '.join(held) or 'none'}); report: {out}/report.md")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``evaluate`` to the top-level ``subparsers`` of ``panonav``."""
    from vpr.data.cli_args import out_dir
    from vpr.evaluation.config import experiment_names

    p = subparsers.add_parser(
        "evaluate", help="run an evaluation experiment on a dataset and write a report",
        description="Run a paper's evaluation protocol on a grid dataset: tables, figures and a "
                    "Markdown report in REPORT_DIR. Built-in experiments: " + ", ".join(experiment_names()))
    p.add_argument("experiment", metavar="EXPERIMENT", help="built-in experiment name or YAML path")
    p.add_argument("--dataset", required=True, metavar="DIR", action="append",
                   help="dataset folder (from panonav dataset generate); repeat it to compare "
                        "datasets (e.g. two lighting modes) side by side in REPORT_DIR/comparison.md")
    p.add_argument("--label", action="append", metavar="NAME",
                   help="name of each --dataset in a comparison (default: its lighting mode)")
    p.add_argument("--out", required=True, type=out_dir, metavar="REPORT_DIR", help="report folder (created)")
    p.add_argument("--json", action="store_true",
                   help="print the headline figures as one JSON object {method name: {figure: value}} "
                        "(no progress bars; with several datasets {label: {method: ...}}); the full "
                        "results are in REPORT_DIR/results.json")
    p.set_defaults(func=_cmd_evaluate)
