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
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import configs
from vpr.data.config import KEBAB, KEBAB_DOC, ConfigError, from_dict, load_yaml, param

__all__ = ["EXPERIMENT_DIR", "REFERENCE_FILE", "MethodConfig", "PoseProtocol", "VprProtocol",
           "ExperimentConfig", "experiment_names", "load_experiment", "parse_experiment"]

EXPERIMENT_DIR = configs.kind_dir("experiments")
REFERENCE_FILE = configs.data_path("experiments", "paper_reference.yaml")
PROTOCOLS = ("pose", "vpr")
_FACTORY = r"[A-Za-z_][\w.]*:[A-Za-z_]\w*"  # "package.module:factory" plug-ins


def _unique_names(methods: tuple[MethodConfig, ...]) -> None:
    names = [m.name for m in methods]
    if len(set(names)) != len(names):
        raise ValueError(f"method names must be unique, got {names}")


@dataclass(frozen=True)
class MethodConfig:
    """One method to evaluate: a registered ``method`` kind under a display ``name``.

    ``method`` is a kind registered in :mod:`vpr.evaluation.methods` or ``"package.module:factory"``
    (imported on use: a plug-in needs no registration). ``params`` are passed to the factory
    (checked there: unknown keys list the valid ones). Methods with the same ``group`` are runs of
    one model (e.g. training seeds): the VPR report gives their mean with the bootstrap interval
    of the mean (:mod:`vpr.evaluation.intervals`); empty = a group of its own.
    """

    name: str = param(pattern=KEBAB, pattern_doc=KEBAB_DOC)
    method: str = param(pattern=f"(?:{KEBAB})|(?:{_FACTORY})",
                        pattern_doc="a registered kind (kebab-case) or 'package.module:factory'")
    params: dict[str, Any] = param(default_factory=dict)
    description: str = ""
    group: str = param("", pattern=f"(?:{KEBAB})?", pattern_doc="empty or " + KEBAB_DOC)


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
        split: only settings of this split (null = every setting of the dataset), e.g. ``test``.
        variants: the ``same`` databases only for these variants, each a variant name or an
            illumination label (null = every variant); the day/night pairs are unaffected.
        bootstrap: replicates of the bootstrap over pairs behind the intervals of the error means
            and medians (:mod:`vpr.evaluation.pose_intervals`; 0 = no intervals), seeded by the
            experiment's ``seed``.
        confidence: the intervals' confidence level.
        baseline: the method the others are compared with, difference by difference (null = the
            experiment's first method).
    """

    same_pairs: int = param(1000, ge=1)
    cross_pairs: int = param(1000, ge=1)
    day: str = "day"
    night: str = "night"
    bin_width: float = param(0.1, gt=0)
    min_bin_count: int = param(20, ge=1)
    min_bearing_distance: float = param(0.05, gt=0)
    runtime_pairs: int = param(100, ge=1)
    vector_field_setting: str | None = None
    split: str | None = None
    variants: tuple[str, ...] | None = param(None, nonempty=True)
    bootstrap: int = param(1000, ge=0)
    confidence: float = param(0.95, gt=0, lt=1)
    baseline: str | None = None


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
        bootstrap: replicates of the bootstrap over queries behind the confidence intervals of PR
            AUC and Recall@K (:mod:`vpr.metrics.bootstrap`; 0 = no intervals), seeded by the
            experiment's ``seed``.
        confidence: the intervals' confidence level.
    """

    split: str | None = "test"
    subsets: tuple[str, ...] | None = param(None, nonempty=True)
    subsampling: tuple[int, ...] = param((2, 4, 8), nonempty=True, ge=1)
    retrieval: MethodConfig = param(default_factory=lambda: MethodConfig("exhaustive", "exhaustive"))
    retrieval_k: int | None = param(None, ge=1)
    n_thresholds: int = param(100, ge=1)
    recall_ks: tuple[int, ...] = param((1, 5, 10), nonempty=True, ge=1)
    similarity_bin: float = param(0.05, gt=0)
    max_pairs_per_setting: int | None = param(None, ge=1)
    bootstrap: int = param(1000, ge=0)
    confidence: float = param(0.95, gt=0, lt=1)


@dataclass(frozen=True)
class ExperimentConfig:
    """A validated experiment; ``source`` is the file it came from (for messages)."""

    name: str = param(pattern=KEBAB, pattern_doc=KEBAB_DOC)
    protocol: Literal[PROTOCOLS] = param()
    methods: tuple[MethodConfig, ...] = param(nonempty=True, check=_unique_names)
    description: str = ""
    seed: int = param(0, ge=0)
    format: str = "auto"  # noqa: A003  (a panorama format name, or auto = the dataset's first)
    pose: PoseProtocol = param(default_factory=PoseProtocol)
    vpr: VprProtocol = param(default_factory=VprProtocol)
    source: str = param("<config>", internal=True)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able data (written next to the report)."""
        d = dataclasses.asdict(self)
        d.pop("source")
        d.pop("vpr" if self.protocol == "pose" else "pose")
        return d


def parse_experiment(raw: Any, source: str = "<config>") -> ExperimentConfig:
    """Validate a parsed YAML mapping (see the module docstring) into an :class:`ExperimentConfig`."""
    cfg = dataclasses.replace(from_dict(ExperimentConfig, raw, source=source), source=source)
    names = [m.name for m in cfg.methods]
    if cfg.protocol == "pose" and cfg.pose.baseline is not None and cfg.pose.baseline not in names:
        raise ConfigError(source, "pose.baseline", f"{cfg.pose.baseline!r} is not a method of the "
                          f"experiment; expected one of {', '.join(names)}")
    return cfg


def experiment_names() -> list[str]:
    """Names of the built-in experiments (``configs/experiments/*.yaml`` except the reference)."""
    return configs.preset_names("experiments")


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
        path = configs.preset_path("experiments", str(name_or_path))
    return parse_experiment(load_yaml(path), source=str(path))
