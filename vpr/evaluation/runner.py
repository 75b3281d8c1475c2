"""Library entry point of ``panonav evaluate``: run one experiment on one dataset, write the report."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

from vpr.evaluation.config import ExperimentConfig, load_experiment
from vpr.evaluation.data import open_images
from vpr.evaluation.methods import build_method

__all__ = ["evaluate"]


def evaluate(experiment: str | Path | ExperimentConfig, dataset: str | Path, out: str | Path,
             progress: bool = True) -> dict[str, Any]:
    """Run ``experiment`` (built-in name, YAML path or config) on ``dataset``; report into ``out``.

    Returns:
        The headline JSON object (also written to ``out/results.json``): ``experiment``,
        ``dataset``, ``methods`` (per method name the headline figures of the protocol),
        ``findings`` (id -> True / False / None), ``warnings`` (degenerate subsets or databases,
        also printed to stderr as ``panonav evaluate: warning: ...``; the VPR protocol adds
        ``degenerate``: subset -> spacing labels) and ``wall_s``.

    Raises:
        ValueError: unknown experiment (the message lists the built-in names), bad config, a
            dataset without the needed images.
        FileNotFoundError: no dataset at ``dataset``.
    """
    cfg = experiment if isinstance(experiment, ExperimentConfig) else load_experiment(experiment)
    dataset, out = Path(dataset), Path(out)
    t0 = time.perf_counter()
    images = open_images(dataset, cfg.format)
    methods = []
    for m in (build_method(c, images.fmt) for c in cfg.methods):
        if m.input_format is not None and m.input_format not in images.dataset.formats:
            print(f"panonav evaluate: method {m.name!r} skipped: {dataset} has no {m.input_format!r} "
                  f"images (add {m.input_format!r} to the dataset spec's formats)", file=sys.stderr)
            continue
        m.prepare(images.dataset.metadata)
        methods.append(m)
    if cfg.protocol == "pose":
        from vpr.evaluation.pose import evaluate_pose
        from vpr.evaluation.report import write_pose_report

        pose = evaluate_pose(images, methods, cfg.pose, cfg.seed, progress)
        doc = write_pose_report(cfg, pose, out, dataset, images.fmt.name, time.perf_counter() - t0)
    else:
        from vpr.evaluation.report_vpr import write_vpr_report
        from vpr.evaluation.vpr import evaluate_vpr

        vpr = evaluate_vpr(images, methods, cfg.vpr, progress, seed=cfg.seed)
        doc = write_vpr_report(cfg, vpr, out, dataset, images.fmt.name, time.perf_counter() - t0)
    for warning in doc["warnings"]:  # also in report.md and results.json
        print(f"panonav evaluate: warning: {warning}", file=sys.stderr)
    return doc
