"""Experiment configs: YAML file or built-in name -> checked :class:`ExperimentConfig`.

An experiment (``configs/experiments/<name>.yaml``) names its protocol, the methods to run (each a
registered method kind plus its parameters, see :mod:`vpr.evaluation.methods`) and the protocol's
sample sizes. Every problem raises ``ValueError`` naming the file, the key path and what was
expected; unknown keys list the valid ones. Top-level keys (defaults in parentheses)::

    name: fleer-pose              # required, kebab-case
    protocol: pose                # required: pose (paper 001) | vpr (paper 000)
    description: ""
    seed: 0                       # drives the random image-pair samples
    format: auto                  # panorama format of the dataset to use (auto = the first one)
    methods:                      # required, non-empty
      - {name: minwarping, method: minwarping, params: {}}
    pose: {...}                   # PoseProtocol fields (protocol: pose)
    vpr: {...}                    # VprProtocol fields (protocol: vpr)

The papers' own numbers live in ``configs/experiments/paper_reference.yaml`` (not an experiment).
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

__all__ = ["EXPERIMENT_DIR", "REFERENCE_FILE", "MethodConfig", "PoseProtocol", "VprProtocol",
           "ExperimentConfig", "experiment_names", "load_experiment", "parse_experiment"]

EXPERIMENT_DIR = Path(__file__).resolve().parents[2] / "configs" / "experiments"
REFERENCE_FILE = EXPERIMENT_DIR / "paper_reference.yaml"
PROTOCOLS = ("pose", "vpr")
_NAME = re.compile(r"[a-z0-9]+([.+-][a-z0-9]+)*")
_FACTORY = re.compile(r"[A-Za-z_][\w.]*:[A-Za-z_]\w*")  # "package.module:factory" plug-ins


@dataclass(frozen=True)
class MethodConfig:
    """One method to evaluate: a registered ``method`` kind under a display ``name``.

    ``method`` is a kind registered in :mod:`vpr.evaluation.methods` or ``"package.module:factory"``
    (imported on use: a plug-in needs no registration). ``params`` are passed to the factory
    (checked there: unknown keys list the valid ones).
    """

    name: str
    method: str
    params: dict[str, Any] = field(default_factory=dict)
    description: str = ""


@dataclass(frozen=True)
class PoseProtocol:
    """Paper 001 protocol: random image pairs within each database and across day/night.

    A *database* is one (setting, variant) of the dataset. Lengths in metres.

    Attributes:
        same_pairs: random pairs per database (paper: 10000).
        cross_pairs: random pairs per day/night database pair, drawn from both directions
            (paper: 10000).
        day, night: variant names (or illumination labels) of the day and night databases.
        bin_width: capture-distance bin width (paper: 0.1 m).
        min_bin_count: bins with fewer pairs are left out of the plots (paper: 100).
        min_bearing_distance: no bearing error below this capture distance (paper: 0.05 m).
        runtime_pairs: pairs (of the same-database sample) timed stage by stage for the runtime table.
        vector_field_setting: setting of the bearing vector-field plot (null = the first).
    """

    same_pairs: int = 1000
    cross_pairs: int = 1000
    day: str = "day"
    night: str = "night"
    bin_width: float = 0.1
    min_bin_count: int = 20
    min_bearing_distance: float = 0.05
    runtime_pairs: int = 100
    vector_field_setting: str | None = None


@dataclass(frozen=True)
class VprProtocol:
    """Paper 000 protocol: retrieval, then spatial verification of the retrieved candidates.

    Attributes:
        split: only settings of this split (null = every setting of the dataset).
        subsets: appearance subsets to evaluate (null = all the dataset defines).
        subsampling: grid subsampling factors (paper: 2, 4, 8 = 10, 20, 40 cm on a 5 cm grid).
        retrieval: the retrieval stage (``method: exhaustive`` keeps every map image).
        retrieval_k: candidates kept per query (null = all; paper: 10 with CosPlace).
        n_thresholds: PR thresholds (paper: 100).
        recall_ks: K values of the Recall@K table.
        similarity_bin: capture-distance bin width of the similarity plots (paper: 0.05 m).
        max_pairs_per_setting: cap on the variant pairs per (subset, setting) (null = all, the
            paper), evenly spread over the dataset reader's pair order.
    """

    split: str | None = "test"
    subsets: tuple[str, ...] | None = None
    subsampling: tuple[int, ...] = (2, 4, 8)
    retrieval: MethodConfig = field(default_factory=lambda: MethodConfig("exhaustive", "exhaustive"))
    retrieval_k: int | None = None
    n_thresholds: int = 100
    recall_ks: tuple[int, ...] = (1, 5, 10)
    similarity_bin: float = 0.05
    max_pairs_per_setting: int | None = None


@dataclass(frozen=True)
class ExperimentConfig:
    """A validated experiment; ``source`` is the file it came from (for messages)."""

    name: str
    protocol: str
    methods: tuple[MethodConfig, ...]
    description: str = ""
    seed: int = 0
    format: str = "auto"
    pose: PoseProtocol = field(default_factory=PoseProtocol)
    vpr: VprProtocol = field(default_factory=VprProtocol)
    source: str = "<config>"

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able data (written next to the report)."""
        d = dataclasses.asdict(self)
        d.pop("source")
        d.pop("vpr" if self.protocol == "pose" else "pose")
        return d


def _fail(src: str, path: str, msg: str) -> ValueError:
    return ValueError(f"{src}: {path or '<top>'}: {msg}")


def _check_keys(raw: Any, valid: tuple[str, ...], src: str, path: str, required: tuple[str, ...] = ()
                ) -> dict[str, Any]:
    if not isinstance(raw, dict):
        raise _fail(src, path, f"expected a mapping, got {raw!r}")
    for key in raw:
        if key not in valid:
            where = f"{path}.{key}" if path else str(key)
            raise _fail(src, where, f"unknown key; valid keys: {', '.join(valid)}")
    for key in required:
        if raw.get(key) is None:
            raise _fail(src, f"{path}.{key}" if path else key, "missing required key")
    return raw


# value kinds of the protocol fields (``?`` = null allowed)
_KINDS: dict[str, str] = {
    "same_pairs": "int", "cross_pairs": "int", "day": "str", "night": "str", "bin_width": "float",
    "min_bin_count": "int", "min_bearing_distance": "float", "runtime_pairs": "int",
    "vector_field_setting": "str?", "split": "str?", "subsets": "strs?", "subsampling": "ints",
    "retrieval": "method", "retrieval_k": "int?", "n_thresholds": "int", "recall_ks": "ints",
    "similarity_bin": "float", "max_pairs_per_setting": "int?",
}


def _convert(value: Any, kind: str, src: str, path: str) -> Any:
    """Check one protocol value against its kind (see ``_KINDS``)."""
    if kind.endswith("?"):
        if value is None:
            return None
        kind = kind[:-1]
    if kind == "method":
        return _method(value, src, path)
    if kind in ("ints", "strs"):
        if not isinstance(value, list) or not value:
            raise _fail(src, path, f"expected a non-empty list, got {value!r}")
        return tuple(_convert(v, kind[:-1], src, f"{path}[{i}]") for i, v in enumerate(value))
    if kind == "int":
        if not isinstance(value, int) or isinstance(value, bool) or value < 1:
            raise _fail(src, path, f"expected a positive integer, got {value!r}")
        return value
    if kind == "float":
        if not isinstance(value, int | float) or isinstance(value, bool) or value <= 0:
            raise _fail(src, path, f"expected a positive number, got {value!r}")
        return float(value)
    if not isinstance(value, str):
        raise _fail(src, path, f"expected a string, got {value!r}")
    return value


def _method(raw: Any, src: str, path: str) -> MethodConfig:
    m = _check_keys(raw, ("name", "method", "params", "description"), src, path, ("name", "method"))
    if not isinstance(m["name"], str) or not _NAME.fullmatch(m["name"]):
        raise _fail(src, f"{path}.name", f"expected a lower-case kebab-case name, got {m['name']!r}")
    kind = m["method"]
    if not isinstance(kind, str) or not (_NAME.fullmatch(kind) or _FACTORY.fullmatch(kind)):
        raise _fail(src, f"{path}.method", f"expected a registered kind (kebab-case) or "
                                           f"'package.module:factory', got {m['method']!r}")
    params = m.get("params") or {}
    if not isinstance(params, dict):
        raise _fail(src, f"{path}.params", f"expected a mapping, got {params!r}")
    return MethodConfig(m["name"], m["method"], dict(params), str(m.get("description", "")))


def _protocol(cls: type, raw: Any, src: str, path: str) -> Any:
    names = tuple(f.name for f in dataclasses.fields(cls))
    values = _check_keys(raw or {}, names, src, path)
    return cls(**{k: _convert(v, _KINDS[k], src, f"{path}.{k}") for k, v in values.items()})


def parse_experiment(raw: Any, source: str = "<config>") -> ExperimentConfig:
    """Validate a parsed YAML mapping (see the module docstring) into an :class:`ExperimentConfig`."""
    top = ("name", "protocol", "description", "seed", "format", "methods", "pose", "vpr")
    d = _check_keys(raw, top, source, "", required=("name", "protocol", "methods"))
    if not isinstance(d["name"], str) or not _NAME.fullmatch(d["name"]):
        raise _fail(source, "name", f"expected a lower-case kebab-case name, got {d['name']!r}")
    if d["protocol"] not in PROTOCOLS:
        raise _fail(source, "protocol", f"expected one of {', '.join(PROTOCOLS)}, got {d['protocol']!r}")
    methods = d["methods"]
    if not isinstance(methods, list) or not methods:
        raise _fail(source, "methods", f"expected a non-empty list, got {methods!r}")
    parsed = tuple(_method(m, source, f"methods[{i}]") for i, m in enumerate(methods))
    names = [m.name for m in parsed]
    if len(set(names)) != len(names):
        raise _fail(source, "methods", f"method names must be unique, got {names}")
    seed = d.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise _fail(source, "seed", f"expected a non-negative integer, got {seed!r}")
    fmt = d.get("format", "auto")
    if not isinstance(fmt, str):
        raise _fail(source, "format", f"expected a format name or 'auto', got {fmt!r}")
    return ExperimentConfig(
        name=d["name"], protocol=d["protocol"], methods=parsed, description=str(d.get("description", "")),
        seed=seed, format=fmt, pose=_protocol(PoseProtocol, d.get("pose"), source, "pose"),
        vpr=_protocol(VprProtocol, d.get("vpr"), source, "vpr"), source=source)


def experiment_names() -> list[str]:
    """Names of the built-in experiments (``configs/experiments/*.yaml`` except the reference)."""
    return sorted(p.stem for p in EXPERIMENT_DIR.glob("*.yaml") if p != REFERENCE_FILE)


def load_experiment(name_or_path: str | Path) -> ExperimentConfig:
    """Load a built-in experiment by name, or an experiment YAML file by path.

    Raises:
        ValueError: unknown name (listing the built-in names) or an invalid config.
    """
    path = Path(name_or_path)
    if not (path.suffix in (".yaml", ".yml") and path.is_file()):
        if str(name_or_path) not in experiment_names():
            raise ValueError(f"unknown experiment {str(name_or_path)!r}; built-in experiments: "
                             f"{', '.join(experiment_names())} (or the path of an experiment YAML file)")
        path = EXPERIMENT_DIR / f"{name_or_path}.yaml"
    with open(path, encoding="utf-8") as fh:
        raw = yaml.safe_load(fh)
    return parse_experiment(raw, source=str(path))
