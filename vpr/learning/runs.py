"""Run folders of the trainings (hybrid and retrieval): configs, checkpoints, metrics, curves.

:func:`vpr.learning.fit.fit`, the training loop of both trainers, writes them.

Layout of ``RUN_DIR``::

    config.yaml            the resolved training config (written at the start)
    checkpoints/epoch_NNN.pt   one per epoch: state_dicts, config, metrics, RNG states
    last.pt                the latest checkpoint (what ``--resume`` and the evaluation read)
    best.pt                retrieval only: the epoch with the best validation recall@10
    metrics.csv            one row per epoch; losses.csv: one row per batch
    curves.png             metrics over epochs
    summary.json           the final figures (what ``--json`` prints)

Every file is written to a temporary file in the same folder and moved into place with
``os.replace``, so a run killed at any moment leaves complete files only. Training configs are YAML
files or preset names (``configs/training/<name>.yaml``); sections are merged over the trainer's
defaults and unknown keys are rejected with the valid ones.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml

from vpr.data.atomic import atomic_write_bytes

__all__ = [
    "start_run",
    "TRAINING_DIR",
    "preset_names",
    "load_config",
    "merge_config",
    "atomic_write_bytes",
    "atomic_save",
    "rng_state",
    "set_rng_state",
    "write_csv",
    "plot_curves",
    "read_checkpoint",
    "check_device",
]

TRAINING_DIR = Path(__file__).resolve().parents[2] / "configs" / "training"


def preset_names(kind: str | None = None) -> list[str]:
    """Training presets (file stems of ``configs/training``), optionally only those of ``kind``."""
    names = []
    for p in sorted(TRAINING_DIR.glob("*.yaml")):
        if kind is None or (yaml.safe_load(p.read_text(encoding="utf-8")) or {}).get("kind") == kind:
            names.append(p.stem)
    return names


def load_config(name_or_path: str | Path, kind: str) -> dict[str, Any]:
    """Read a training config (a YAML path or a preset name) and check its ``kind``.

    Raises:
        ValueError: unknown preset (the message lists the presets of ``kind``), not a mapping, or a
            config of another kind.
    """
    p = Path(name_or_path)
    if not (p.suffix in (".yaml", ".yml") or p.is_file()):
        p = TRAINING_DIR / f"{name_or_path}.yaml"
        if not p.is_file():
            raise ValueError(
                f"unknown {kind} training preset {str(name_or_path)!r}; presets: "
                f"{', '.join(preset_names(kind))} (or a path to a YAML file)"
            )
    if not p.is_file():
        raise ValueError(f"no such training config file: {str(p)!r}")
    data = yaml.safe_load(p.read_text(encoding="utf-8")) or {}
    if not isinstance(data, dict):
        raise ValueError(f"{p}: expected a mapping at the top level, got {type(data).__name__}")
    got = data.get("kind", kind)
    if got != kind:
        raise ValueError(f"{p}: a {got!r} training config, expected kind {kind!r}")
    data.setdefault("name", p.stem)
    return data


def merge_config(data: Mapping[str, Any], defaults: Mapping[str, Any], where: str = "") -> dict[str, Any]:
    """``defaults`` overridden by ``data`` recursively; unknown keys raise ``ValueError``.

    A default that is a non-empty dict is a section (merged key by key); an empty dict default
    accepts any mapping (free-form overrides checked by their owner).
    """
    unknown = sorted(set(data) - set(defaults))
    if unknown:
        raise ValueError(
            f"unknown training config key(s) {[f'{where}{k}' for k in unknown]}; "
            f"valid keys{' of ' + where.rstrip('.') if where else ''}: {sorted(defaults)}"
        )
    out: dict[str, Any] = {}
    for key, dflt in defaults.items():
        if key not in data:
            out[key] = dict(dflt) if isinstance(dflt, dict) else dflt
        elif isinstance(dflt, dict) and dflt:
            if not isinstance(data[key], Mapping):
                raise ValueError(f"training config {where}{key}: expected a mapping, got {data[key]!r}")
            out[key] = merge_config(data[key], dflt, f"{where}{key}.")
        else:
            out[key] = data[key]
    return out


def atomic_save(obj: Any, path: Path) -> None:
    """``torch.save`` atomically."""
    buf = io.BytesIO()
    torch.save(obj, buf)
    atomic_write_bytes(path, buf.getvalue())


def rng_state(rng: np.random.Generator) -> dict[str, Any]:
    """The numpy generator's and torch's (CPU, and CUDA where used) RNG states."""
    state = {"numpy": rng.bit_generator.state, "torch": torch.get_rng_state()}
    if torch.cuda.is_available() and torch.cuda.is_initialized():
        state["cuda"] = torch.cuda.get_rng_state_all()
    return state


def set_rng_state(rng: np.random.Generator, state: Mapping[str, Any]) -> None:
    """Restore what :func:`rng_state` saved."""
    rng.bit_generator.state = state["numpy"]
    torch.set_rng_state(state["torch"])
    if "cuda" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["cuda"])


def write_csv(path: Path, rows: Sequence[Mapping[str, Any]]) -> None:
    """Rows (same keys) as CSV, atomically."""
    buf = io.StringIO()
    if rows:
        w = csv.DictWriter(buf, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    atomic_write_bytes(path, buf.getvalue().encode("utf-8"))


def plot_curves(path: Path, rows: Sequence[Mapping[str, Any]], keys: Sequence[str], title: str) -> None:
    """One panel per key of ``rows`` over their ``epoch``, saved as PNG (atomically)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = [k for k in keys if rows and k in rows[0]]
    fig, axes = plt.subplots(1, max(1, len(keys)), figsize=(4 * max(1, len(keys)), 3), squeeze=False)
    ep = [r["epoch"] for r in rows]
    for ax, k in zip(axes[0], keys, strict=False):
        ax.plot(ep, [float(r[k]) for r in rows], marker="o")
        ax.set_xlabel("epoch")
        ax.set_title(k)
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())


def read_checkpoint(path: str | Path, kind: str) -> dict[str, Any]:
    """Load a checkpoint written by a training of ``kind`` (``"hybrid"`` / ``"retrieval"``).

    ``path`` may be a run folder (its ``last.pt``) or a ``.pt`` file.

    Raises:
        FileNotFoundError: nothing there.
        ValueError: not a panonav checkpoint, or one of another kind.
    """
    p = Path(path)
    if p.is_dir():
        p = p / "last.pt"
    if not p.is_file():
        raise FileNotFoundError(f"no checkpoint at {str(p)!r} (expected a run folder or a .pt file)")
    ckpt = torch.load(p, map_location="cpu", weights_only=False)
    if not isinstance(ckpt, dict) or "kind" not in ckpt or "model" not in ckpt:
        raise ValueError(f"{p}: not a panonav training checkpoint (no 'kind'/'model' entries)")
    if ckpt["kind"] != kind:
        raise ValueError(f"{p}: a {ckpt['kind']!r} checkpoint, expected a {kind!r} one")
    return ckpt


def start_run(out: Path, resume: bool, training: Mapping[str, Any]) -> np.random.Generator:
    """Refuse to overwrite a run unless resuming, apply the thread count and seed torch; returns
    the numpy generator (seeded with ``training["seed"]``) that drives sampling.

    Raises:
        ValueError: ``out`` already holds a run and ``resume`` is false.
    """
    if (out / "last.pt").exists() and not resume:
        raise ValueError(
            f"{out} already holds a training run; pass --resume to continue it or choose another --out"
        )
    torch.set_num_threads(training["threads"])
    torch.manual_seed(training["seed"])
    return np.random.default_rng(training["seed"])


def check_device(device: str) -> torch.device:
    """``"cpu"`` / ``"cuda"`` / ``"cuda:N"`` -> device; CUDA without a GPU raises ``ValueError``."""
    if not (device == "cpu" or device == "cuda" or device.startswith("cuda:")):
        raise ValueError(f"device: expected 'cpu' or 'cuda[:N]', got {device!r}")
    if device.startswith("cuda") and not torch.cuda.is_available():
        raise ValueError(
            f"device {device!r} requested but no CUDA GPU is available to torch "
            f"(torch {torch.__version__}, CUDA build {torch.version.cuda}); use --device cpu"
        )
    return torch.device(device)


def summary_json(path: Path, summary: Mapping[str, Any]) -> None:
    """Write the summary atomically (JSON)."""
    atomic_write_bytes(path, (json.dumps(dict(summary), indent=2) + "\n").encode("utf-8"))
