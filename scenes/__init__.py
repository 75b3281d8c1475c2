"""Declarative scene specs shipped as package data (one YAML file per setting).

File names are snake_case (``computer_lab.yaml``), scene names kebab-case (``computer-lab``).
``variants.yaml`` holds the shared variant defaults and daylight presets, not a scene.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

NOT_SCENES = ("variants.yaml",)

#: the built-in default scene: used by `make demo`, `panonav bench render` and examples
DEFAULT_SCENE = "computer-lab"


def spec_files() -> list[Path]:
    """Paths of all shipped scene spec files, sorted by name."""
    root = resources.files("scenes")
    return sorted(
        Path(str(p)) for p in root.iterdir() if p.name.endswith(".yaml") and p.name not in NOT_SCENES
    )


def scene_names() -> list[str]:
    """Kebab-case names of all shipped scenes, in file order."""
    return [p.stem.replace("_", "-") for p in spec_files()]


def spec_path(name: str) -> Path:
    """Path of the shipped spec of scene ``name``; ValueError listing the valid names otherwise."""
    path = Path(str(resources.files("scenes").joinpath(name.replace("-", "_") + ".yaml")))
    if name.endswith(".yaml") or not path.is_file() or path.name in NOT_SCENES:
        raise ValueError(f"unknown scene {name!r}; valid: {', '.join(scene_names())}")
    return path
