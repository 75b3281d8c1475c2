"""The ``panonav train`` commands (a thin layer over :mod:`vpr.learning.hybrid.train` and
:mod:`vpr.learning.retrieval.train`).

- ``panonav train hybrid CONFIG_OR_PRESET --dataset DIR --out RUN_DIR [--device cpu|cuda]
  [--seed N] [--init RUN_OR_CHECKPOINT] [--resume] [--json]``: ``--seed`` replaces ``training.seed``
  (one run per training seed, e.g. for the seed groups of ``offermann-vpr-hybrid-medium``; the
  validation draw stays); ``--init`` replaces ``training.init`` (the CNN of a fresh run starts from
  that run's CNN, stored as an absolute path);
  ``--json`` prints one object with ``val_pr_auc``, ``baseline_val_pr_auc`` (edge filtering, same
  validation draw) -- for the pose variant ``val_pose_error_deg``, ``baseline_val_pose_error_deg``
  instead --, ``triplets_per_s`` (pairs/s for the pose variant) and ``epochs``. A config with a
  ``sweep`` section (``{key: loss.margin, values: [...]}``, e.g. the preset
  ``hybrid-vc-margin-sweep``) trains one run per value into ``RUN_DIR/<key>-<value>`` and prints
  ``{"sweep": key, "runs": [...]}``.
- ``panonav train retrieval CONFIG_OR_PRESET --dataset DIR --out RUN_DIR [--device] [--seed N]
  [--resume] [--json]``: ``--json`` prints ``val_recall_at_10``, ``val_recall_at_10_no_circular_padding`` and
  ``images_per_s``.
- ``panonav train recalibrate CHECKPOINT_OR_RUN --dataset DIR --out FILE.pt [--images N]``: a copy of
  a hybrid checkpoint with the CNN's batch-norm statistics recomputed over ``N`` (default 64)
  training images (:func:`vpr.learning.hybrid.train.recalibrate_checkpoint`; what
  ``training.bn_recalibration: N`` stores after each epoch); prints the output path.

Presets are the YAML files of ``configs/training`` (``hybrid-vc``, ``hybrid-mw``, ``hybrid-mw-rpe``,
``retrieval`` and their ``*-small`` CPU versions). ``vpr/cli.py`` adds the commands with one call,
``register(subparsers)``. Handlers return the exit code; ``ValueError`` /
``FileNotFoundError`` are reported by the top-level CLI as one line (exit code 2).
"""

from __future__ import annotations

import argparse
import copy
import json
from pathlib import Path
from typing import Any

__all__ = [
    "preset_lines",
    "register",
    "register_bench",
    "train_hybrid_command",
    "train_retrieval_command",
    "recalibrate_command",
]


def _set_key(cfg: dict[str, Any], dotted: str, value: Any) -> dict[str, Any]:
    out = copy.deepcopy(cfg)
    node = out
    parts = dotted.split(".")
    for p in parts[:-1]:
        node = node.setdefault(p, {})
        if not isinstance(node, dict):
            raise ValueError(f"sweep key {dotted!r}: {p!r} is not a section")
    node[parts[-1]] = value
    return out


def _with_seed(cfg: dict[str, Any], seed: int | None) -> dict[str, Any]:
    """``cfg`` with ``training.seed`` replaced by ``seed`` (unchanged when None)."""
    return cfg if seed is None else _set_key(cfg, "training.seed", int(seed))


def _print(summary: dict[str, Any], as_json: bool) -> None:
    if as_json:
        print(json.dumps(summary))
        return
    for key, value in summary.items():
        print(f"{key:40s} {value}")


def train_hybrid_command(args: argparse.Namespace) -> int:
    """Handler of ``panonav train hybrid``."""
    from vpr.learning.hybrid.train import train_hybrid
    from vpr.learning.runs import kept_checkpoint, load_config

    cfg = _with_seed(load_config(args.config, "hybrid"), args.seed)
    if args.init is not None:
        init = Path(args.init).resolve()
        source = kept_checkpoint(init)
        if not args.resume and not source.is_file():
            raise FileNotFoundError(f"--init: no checkpoint at {str(source)!r} "
                                    "(expected a hybrid run folder or a .pt file)")
        cfg = _set_key(cfg, "training.init", str(init))
    sweep = cfg.pop("sweep", None) or {}
    progress = not args.json
    if not sweep:
        _print(train_hybrid(cfg, args.dataset, args.out, args.device, args.resume, progress), args.json)
        return 0
    if set(sweep) != {"key", "values"} or not isinstance(sweep["values"], list) or not sweep["values"]:
        raise ValueError(f"sweep: expected {{key: SECTION.KEY, values: [..]}}, got {sweep!r}")
    results = []
    for value in sweep["values"]:
        sub = _set_key(cfg, sweep["key"], value)
        sub["name"] = f"{cfg.get('name', 'hybrid')}-{sweep['key'].split('.')[-1]}-{value}"
        run_dir = Path(args.out) / f"{sweep['key'].split('.')[-1]}-{value}"
        results.append(
            {"value": value, **train_hybrid(sub, args.dataset, run_dir, args.device, args.resume, progress)}
        )
    _print({"sweep": sweep["key"], "runs": results}, args.json)
    return 0


def recalibrate_command(args: argparse.Namespace) -> int:
    """Handler of ``panonav train recalibrate``."""
    from vpr.learning.hybrid.train import recalibrate_checkpoint

    print(recalibrate_checkpoint(args.checkpoint, args.dataset, args.out, args.images, args.device))
    return 0


def train_retrieval_command(args: argparse.Namespace) -> int:
    """Handler of ``panonav train retrieval``."""
    from vpr.learning.retrieval.train import train_retrieval
    from vpr.learning.runs import load_config

    cfg = _with_seed(load_config(args.config, "retrieval"), args.seed)
    summary = train_retrieval(cfg, args.dataset, args.out, args.device, args.resume, not args.json)
    _print(summary, args.json)
    return 0


def _common(p: argparse.ArgumentParser) -> None:
    from vpr.data.cli_args import int_range, out_dir

    p.add_argument("config", metavar="CONFIG_OR_PRESET", help="a training YAML file or a preset name")
    p.add_argument(
        "--dataset", required=True, metavar="DIR", help="dataset folder (panonav dataset generate)"
    )
    p.add_argument(
        "--out", required=True, type=out_dir, metavar="RUN_DIR",
        help="run folder (checkpoints, metrics, curves)"
    )
    p.add_argument("--device", default="cpu", help="cpu (default) or cuda[:N]")
    p.add_argument("--seed", type=int_range(0, 2**31 - 1), default=None, metavar="N",
                   help="training seed (replaces the config's training.seed)")
    p.add_argument("--resume", action="store_true", help="continue the run in RUN_DIR from its last epoch")
    p.add_argument("--json", action="store_true", help="print one JSON object (no progress bars)")


def preset_lines(kind: str | None = None) -> list[str]:
    """One help line per shipped training preset (``configs/training``), optionally only those of
    ``kind`` (``"hybrid"``, ``"retrieval"``): ``"  NAME  (KIND) DESCRIPTION"``, sorted by name."""
    import configs
    from vpr.data.config import load_yaml

    rows = []
    for name in configs.preset_names("training"):
        data = load_yaml(configs.preset_path("training", name)) or {}
        if kind is None or data.get("kind") == kind:
            rows.append((name, str(data.get("kind", "?")), str(data.get("description", "")).strip()))
    width = max((len(n) for n, _, _ in rows), default=0)
    return [f"  {n:<{width}}  ({k}) {d}" if kind is None else f"  {n:<{width}}  {d}" for n, k, d in rows]


def _epilog(kind: str | None) -> str:
    what = "training presets" if kind is None else f"{kind} presets"
    return f"{what} (CONFIG_OR_PRESET; the YAML files of configs/training):\n" + "\n".join(preset_lines(kind))


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``panonav train hybrid|retrieval`` to the top-level ``subparsers``; their ``--help``
    (and that of ``panonav train``) lists the presets with one line each."""
    raw = argparse.RawDescriptionHelpFormatter
    train = subparsers.add_parser("train", help="train hybrid models and the retrieval network",
                                  epilog=_epilog(None), formatter_class=raw)
    sub = train.add_subparsers(dest="train_command", metavar="MODEL", required=True)
    h = sub.add_parser("hybrid", help="CNN + Visual Compass / MinWarping (triplet or relative-pose loss)",
                       epilog=_epilog("hybrid"), formatter_class=raw)
    _common(h)
    h.add_argument("--init", default=None, metavar="RUN_OR_CHECKPOINT",
                   help="start the CNN from another hybrid run's CNN (replaces the config's training.init; "
                        "give it again with --resume)")  # fmt: skip
    h.set_defaults(func=train_hybrid_command)
    r = sub.add_parser("retrieval", help="CosPlace-style retrieval network (large-margin cosine loss)",
                       epilog=_epilog("retrieval"), formatter_class=raw)
    _common(r)
    r.set_defaults(func=train_retrieval_command)
    from vpr.data.cli_args import int_range

    c = sub.add_parser("recalibrate", help="recompute a hybrid checkpoint's batch-norm statistics "
                       "over training images (writes a copy)")  # fmt: skip
    c.add_argument("checkpoint", metavar="CHECKPOINT_OR_RUN", help="a hybrid .pt file or run folder")
    c.add_argument("--dataset", required=True, metavar="DIR", help="the dataset it was trained on")
    c.add_argument("--out", required=True, metavar="FILE", help="the new checkpoint (.pt)")
    c.add_argument("--images", type=int_range(1, 100000), default=64, metavar="N",
                   help="training images (default 64, as the medium presets)")  # fmt: skip
    c.add_argument("--device", default="cpu", help="cpu (default) or cuda[:N]")
    c.set_defaults(func=recalibrate_command)


def bench_hybrid_command(args: argparse.Namespace) -> int:
    """Handler of ``panonav bench hybrid``."""
    from vpr.learning.hybrid.bench import format_report, run_benchmark

    presets = [p.strip() for p in args.presets.split(",") if p.strip()]
    if not presets:
        raise ValueError("--presets: expected a comma-separated list of hybrid presets, got an empty list")
    fig = run_benchmark(presets, args.format, args.batches, args.threads, args.seed, progress=not args.json,
                        cnn_precision=args.cnn_precision)  # fmt: skip
    print(json.dumps(fig) if args.json else format_report(fig))
    return 0


def register_bench(subparsers: argparse._SubParsersAction) -> None:
    """Add ``hybrid`` (training throughput by phase) to the ``subparsers`` of ``panonav bench``."""
    from vpr.data.cli_args import int_range

    b = subparsers.add_parser("hybrid", help="hybrid training throughput (triplets/s) and time per phase")
    b.add_argument("--presets", default="hybrid-mw,hybrid-vc", help="comma-separated presets or YAML paths")
    b.add_argument("--format", default="pano384", choices=("pano288", "pano384"), help="image format")
    b.add_argument("--batches", type=int_range(1, 1000), default=3, help="timed batches per preset")
    b.add_argument(
        "--threads", type=int_range(1, 256), default=None, help="torch threads (default: the preset's)"
    )
    b.add_argument("--seed", type=int_range(0, 2**31 - 1), default=0)
    b.add_argument("--cnn-precision", choices=("float32", "bfloat16"), default=None,
                   help="arithmetic of the CNN (default: the preset's model.cnn_precision)")  # fmt: skip
    b.add_argument("--json", action="store_true", help="print one JSON object")
    b.set_defaults(func=bench_hybrid_command)
