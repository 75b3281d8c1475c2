"""Load camera models from ``configs/cameras/*.yaml`` (or any YAML file with the same keys).

A camera file holds ``model:`` plus that model's parameters::

    model: equidistant          # or: ocam
    size: [480, 480]            # width, height (equidistant)
    fov_deg: 185.0
    # ocam only: calib: <path to calib_results.txt, relative to this YAML file>

Unknown keys are rejected with the list of valid ones.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from sim.camera.models import CameraModel, EquidistantFisheye
from sim.camera.ocam import load_ocam_calib

__all__ = ["CAMERA_DIR", "DEFAULT_CAMERA", "camera_names", "load_camera", "camera_from_dict"]

CAMERA_DIR = Path(__file__).resolve().parents[2] / "configs" / "cameras"
DEFAULT_CAMERA = "equidistant185"

_KEYS = {
    "equidistant": {"model", "size", "fov_deg", "cx", "cy", "f", "description"},
    "ocam": {"model", "calib", "fov_deg", "description"},
}


def camera_names() -> list[str]:
    """Names of the camera files under ``configs/cameras/`` (file stem)."""
    return sorted(p.stem for p in CAMERA_DIR.glob("*.yaml"))


def camera_from_dict(conf: dict[str, Any], source: str = "<dict>",
                     base_dir: Path | None = None) -> CameraModel:
    """Build a camera model from a parsed camera file; ``source`` names it in error messages."""
    if not isinstance(conf, dict):
        raise ValueError(f"{source}: expected a mapping with key 'model', got {type(conf).__name__}")
    kind = conf.get("model")
    if kind not in _KEYS:
        raise ValueError(f"{source}: key 'model' must be one of {sorted(_KEYS)}, got {kind!r}")
    unknown = set(conf) - _KEYS[kind]
    if unknown:
        raise ValueError(f"{source}: unknown keys {sorted(unknown)} for model {kind!r}; "
                         f"valid keys: {sorted(_KEYS[kind])}")
    try:
        if kind == "equidistant":
            size = conf.get("size", [480, 480])
            if not (isinstance(size, list | tuple) and len(size) == 2):
                raise ValueError(f"key 'size' must be [width, height], got {size!r}")
            return EquidistantFisheye(size=(int(size[0]), int(size[1])),
                                      fov_deg=float(conf.get("fov_deg", 185.0)),
                                      cx=conf.get("cx"), cy=conf.get("cy"), f=conf.get("f"))
        if "calib" not in conf:
            raise ValueError("key 'calib' (path of an OCamCalib calib_results.txt) is required")
        calib = Path(str(conf["calib"]))
        if not calib.is_absolute():
            calib = (base_dir or Path.cwd()) / calib
        fov = conf.get("fov_deg")
        return load_ocam_calib(calib, fov_deg=None if fov is None else float(fov))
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
        p = CAMERA_DIR / f"{path_or_name}.yaml"
    try:
        conf = yaml.safe_load(p.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as err:
        raise ValueError(f"{p}: cannot read camera file: {err}") from None
    return camera_from_dict(conf, source=str(p), base_dir=p.parent)
