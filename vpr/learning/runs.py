"""Run folders of the trainings (hybrid and retrieval): configs, checkpoints, metrics, curves.

:func:`vpr.learning.fit.fit`, the training loop of both trainers, writes them.

Layout of ``RUN_DIR``::

    config.yaml            the resolved training config (written at the start)
    checkpoints/epoch_NNN.pt   one per epoch: state_dicts, config, metrics, RNG states
    last.pt                the latest checkpoint (what ``--resume`` and the evaluation read)
    best.pt                the epoch with the best validation figure (retrieval: recall@10;
                           hybrid: PR AUC, with early stopping only); what the evaluation loads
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
import dataclasses
import io
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

import configs
from vpr.data.atomic import atomic_write_bytes
from vpr.data.config import as_plain, from_dict, load_yaml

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
    "kept_checkpoint",
    "check_device",
]

TRAINING_DIR = configs.kind_dir("training")


def preset_names(kind: str | None = None) -> list[str]:
    """Training presets (file stems of ``configs/training``), optionally only those of ``kind``."""
    names = configs.preset_names("training")
    if kind is None:
        return names
    return [n for n in names if (load_yaml(configs.preset_path("training", n)) or {}).get("kind") == kind]


def load_config(name_or_path: str | Path, kind: str) -> dict[str, Any]:
    """Read a training config (a YAML path or a preset name) and check its ``kind``.

    Raises:
        ValueError: unknown preset (the message lists the presets of ``kind``), malformed YAML or
            duplicate keys, not a mapping, or a config of another kind.
    """
    p = Path(name_or_path)
    if not (p.suffix in (".yaml", ".yml") or p.is_file()):
        if str(name_or_path) not in preset_names():
            raise ValueError(
                f"unknown {kind} training preset {str(name_or_path)!r}; presets: "
                f"{', '.join(preset_names(kind))} (or a path to a YAML file)"
            )
        p = configs.preset_path("training", str(name_or_path))
    if not p.is_file():
        raise ValueError(f"no such training config file: {str(p)!r}")
    data = load_yaml(p) or {}
    if not isinstance(data, dict):
        raise ValueError(f"{p}: expected a mapping at the top level, got {type(data).__name__}")
    got = data.get("kind", kind)
    if got != kind:
        raise ValueError(f"{p}: a {got!r} training config, expected kind {kind!r}")
    if not isinstance(data.get("model"), dict):
        raise ValueError(f"{p}: model: missing required section (a mapping naming the model, e.g. "
                         f"those of the presets {', '.join(preset_names(kind))})")
    data.setdefault("name", p.stem)
    return data


def _section_class(defaults: Mapping[str, Any], name: str) -> type:
    """A frozen dataclass whose fields are ``defaults`` (types from the default values): a
    non-empty dict default is a nested section, an empty dict any mapping, None anything."""
    specs = []
    for key, dflt in defaults.items():
        if isinstance(dflt, dict) and dflt:
            sub = _section_class(dflt, f"{name}.{key}")
            specs.append((key, sub, dataclasses.field(default_factory=sub)))
        elif isinstance(dflt, dict):
            specs.append((key, dict[str, Any], dataclasses.field(default_factory=dict)))
        else:
            tp = next((t for t in (bool, int, float, str) if type(dflt) is t), Any)
            specs.append((key, tp, dataclasses.field(default=dflt)))
    return dataclasses.make_dataclass(name.replace(".", "_") or "training", specs, frozen=True)


def merge_config(data: Mapping[str, Any], defaults: Mapping[str, Any], where: str = "",
                 source: str = "training config") -> dict[str, Any]:
    """``defaults`` overridden by ``data`` recursively, through :mod:`vpr.data.config`: unknown keys
    (the valid ones listed) and values of another type than the default raise ``ValueError``
    ``"<source>: <where><key path>: ..."``.

    A default that is a non-empty dict is a section (merged key by key); an empty dict default
    accepts any mapping (free-form overrides checked by their owner); a None default any value.
    """
    cls = _section_class(defaults, "training")
    return as_plain(from_dict(cls, data, source=source, path=where.rstrip(".")))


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
        ValueError: not a torch file, not a panonav checkpoint, or one of another kind.
    """
    p = Path(path)
    if p.is_dir():
        p = p / "last.pt"
    if not p.is_file():
        raise FileNotFoundError(f"no checkpoint at {str(p)!r} (expected a run folder or a .pt file)")
    try:
        ckpt = torch.load(p, map_location="cpu", weights_only=False)
    except OSError:
        raise
    except Exception as err:  # pickle / zip / torch errors of a file that is not a checkpoint
        raise ValueError(f"{p}: not a readable torch checkpoint ({type(err).__name__}: "
                         f"{str(err).splitlines()[0] if str(err) else 'no details'})") from None
    if not isinstance(ckpt, dict) or "kind" not in ckpt or "model" not in ckpt:
        raise ValueError(f"{p}: not a panonav training checkpoint (no 'kind'/'model' entries)")
    if ckpt["kind"] != kind:
        raise ValueError(f"{p}: a {ckpt['kind']!r} checkpoint, expected a {kind!r} one")
    return ckpt


def check_patience(value: Any) -> None:
    """``training.patience`` must be None (no early stopping) or a positive integer (``ValueError``)."""
    if value is not None and (not isinstance(value, int) or isinstance(value, bool) or value < 1):
        raise ValueError(f"training config training.patience: expected null (no early stopping) or a "
                         f"positive integer (epochs without improvement), got {value!r}")


def kept_checkpoint(path: str | Path) -> Path:
    """The checkpoint a run folder's result is: ``best.pt`` where the training kept one, else
    ``last.pt``; a file path is returned as it is."""
    p = Path(path)
    if p.is_dir():
        return p / "best.pt" if (p / "best.pt").is_file() else p / "last.pt"
    return p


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
    if resume and not (out / "last.pt").exists():
        raise ValueError(f"--resume: {out} holds no training run to continue (no last.pt); drop "
                         "--resume to start one")
    torch.set_num_threads(training["threads"])
    torch.manual_seed(training["seed"])
    return np.random.default_rng(training["seed"])


def config_changes(old: Mapping[str, Any], new: Mapping[str, Any], where: str = "") -> list[str]:
    """Dotted keys whose values differ between two configs (``training.epochs`` may change on a
    resume: training longer is what a resume is for)."""
    out = []
    for key in sorted(set(old) | set(new), key=str):
        path = f"{where}{key}"
        a, b = old.get(key), new.get(key)
        if isinstance(a, Mapping) and isinstance(b, Mapping):
            out += config_changes(a, b, f"{path}.")
        elif a != b and path != "training.epochs":
            out.append(path)
    return out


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
