"""Named presets shipped as package data: one YAML file per preset, one folder per kind.

Kinds: ``cameras``, ``datasets``, ``envs``, ``experiments``, ``training``. Every reader finds its
presets here (with :mod:`importlib.resources`, so a wheel install finds them too); the files are
parsed by :mod:`vpr.data.config`. ``experiments/paper_reference.yaml`` holds the papers' numbers,
not an experiment.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = ["KINDS", "NOT_PRESETS", "data_path", "kind_dir", "preset_names", "preset_path"]

KINDS = ("cameras", "datasets", "envs", "experiments", "training")
#: files of a kind's folder that are not presets
NOT_PRESETS = {"experiments": ("paper_reference",)}


def kind_dir(kind: str) -> Path:
    """The folder of the presets of ``kind``; ValueError listing the kinds otherwise."""
    if kind not in KINDS:
        raise ValueError(f"unknown preset kind {kind!r}; valid: {', '.join(KINDS)}")
    return Path(str(resources.files("configs").joinpath(kind)))


def preset_names(kind: str) -> list[str]:
    """Names (file stems) of the shipped presets of ``kind``, sorted."""
    skip = NOT_PRESETS.get(kind, ())
    return sorted(p.stem for p in kind_dir(kind).glob("*.yaml") if p.stem not in skip)


def preset_path(kind: str, name: str) -> Path:
    """Path of the shipped preset ``name`` of ``kind``; ValueError listing the valid names otherwise."""
    if name not in preset_names(kind):
        raise ValueError(f"unknown {kind} preset {name!r}; valid: {', '.join(preset_names(kind))}")
    return kind_dir(kind) / f"{name}.yaml"


def data_path(kind: str, file: str) -> Path:
    """Path of a shipped non-preset file of ``kind`` (``experiments``, ``paper_reference.yaml``)."""
    path = kind_dir(kind) / file
    if not path.is_file():
        raise ValueError(f"no shipped file {file!r} in configs/{kind}")
    return path
