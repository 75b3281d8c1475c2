"""Load camera models from ``configs/cameras/*.yaml`` (or any YAML file with the same keys).

A camera file holds ``model:`` plus that model's parameters::

    model: equidistant          # or: ocam
    size: [480, 480]            # width, height (equidistant)
    fov_deg: 185.0
    # ocam only: calib: <path to calib_results.txt, relative to this YAML file>

Unknown keys are rejected with the list of valid ones.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import configs
from sim.camera.models import CameraModel, EquidistantFisheye
from sim.camera.ocam import load_ocam_calib
from vpr.data.config import ConfigError, from_dict, load_yaml, param

__all__ = ["CAMERA_DIR", "DEFAULT_CAMERA", "camera_names", "load_camera", "camera_from_dict"]

CAMERA_DIR = configs.kind_dir("cameras")
DEFAULT_CAMERA = "equidistant185"


@dataclass(frozen=True, kw_only=True)
class EquidistantFile:
    """An equidistant fisheye (pixels; ``cx``, ``cy``, ``f`` default to the image centre / the fov)."""

    model: Literal["equidistant"]
    size: tuple[int, int] = param((480, 480), ge=1)
    fov_deg: float = 185.0
    cx: float | None = None
    cy: float | None = None
    f: float | None = None
    description: str = ""


@dataclass(frozen=True, kw_only=True)
class OcamFile:
    """An OCamCalib model: ``calib`` is a calib_results.txt path (relative to the YAML file)."""

    model: Literal["ocam"]
    calib: str
    fov_deg: float | None = None
    description: str = ""


_MODELS = {"equidistant": EquidistantFile, "ocam": OcamFile}


def camera_names() -> list[str]:
    """Names of the camera files under ``configs/cameras/`` (file stem)."""
    return configs.preset_names("cameras")


def camera_from_dict(conf: dict[str, Any], source: str = "<dict>",
                     base_dir: Path | None = None) -> CameraModel:
    """Build a camera model from a parsed camera file; ``source`` names it in error messages."""
    if not isinstance(conf, dict):
        raise ConfigError(source, "", f"expected a mapping with key 'model', got {conf!r}")
    kind = conf.get("model")
    if kind not in _MODELS:
        raise ConfigError(source, "model", f"expected one of {', '.join(_MODELS)}, got {kind!r}")
    c = from_dict(_MODELS[kind], conf, source=source)
    try:
        if isinstance(c, EquidistantFile):
            return EquidistantFisheye(size=c.size, fov_deg=c.fov_deg, cx=c.cx, cy=c.cy, f=c.f)
        calib = Path(c.calib)
        if not calib.is_absolute():
            calib = (base_dir or Path.cwd()) / calib
        return load_ocam_calib(calib, fov_deg=c.fov_deg)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{source}: {err}") from None


def load_camera(path_or_name: str | Path = DEFAULT_CAMERA) -> CameraModel:
    """Load a camera by file path or by name of a file in ``configs/cameras/``.

    Raises:
        ValueError: unknown name (listing the valid ones), unreadable or malformed file.
    """
    p = Path(path_or_name)
    if p.suffix not in (".yaml", ".yml"):
        if str(path_or_name) not in camera_names():
            raise ValueError(f"unknown camera {str(path_or_name)!r}; expected a YAML path or one of "
                             f"{camera_names()}")
        p = configs.preset_path("cameras", str(path_or_name))
    return camera_from_dict(load_yaml(p), source=str(p), base_dir=p.parent)
