"""Parameters of the panonav gymnasium environments: frozen dataclasses with defaults and checks.

:class:`HomingConfig` configures ``panonav/Homing-v0``, :class:`LocalizationConfig`
``panonav/Localization-v0``. Both validate on construction (:func:`vpr.data.config.check_fields`)
and raise ``ValueError`` naming the field, the bad value and what is expected. Named presets live
in ``configs/envs/<name>.yaml`` (a mapping of field names to values, plus an optional
``env: homing|localization``); :func:`load_config` reads one and applies overrides.

Units: metres, radians (yaw in ``home_pose`` is degrees, as in the scene specs), seconds.
Importing this module does not import MuJoCo or any GL library.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import configs
from vpr.data.config import ConfigError, check_fields, from_dict, load_yaml, param

__all__ = ["HomingConfig", "LocalizationConfig", "preset_names", "load_config"]


def _check_format(name: str) -> None:
    from vpr.data.formats import format_names

    if name not in format_names():
        raise ValueError(f"expected one of {', '.join(format_names())}, got {name!r}")


def _check_photometric(name: str) -> None:
    from sim.camera.photometric import photometric_preset

    photometric_preset(name)  # "unknown photometric preset ..." with the valid names


def _variant(default: None = None) -> Any:
    return param(default, pattern=r".+", pattern_doc="a variant name")


@dataclass(frozen=True)
class _SceneConfig:
    """Fields shared by both environments (see the subclasses for their meaning)."""

    scene: str = param("computer-lab", pattern=r".+", pattern_doc="a scene name or a YAML path")
    scene_seed: int | None = param(None, ge=0)
    format: str = param("pano288", check=_check_format)  # noqa: A003  (the format's public name)
    face_size: int = param(128, ge=16)
    control_period: float = param(0.1, ge=0.002, le=2.0)
    max_steps: int = param(400, ge=1)
    photometric: str | None = param(None, check=_check_photometric)

    def replace(self, **changes: Any) -> Any:
        """A copy with ``changes`` applied (validated again); unknown names raise ValueError."""
        values = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        return from_dict(type(self), {**values, **changes}, source=None)


@dataclass(frozen=True)
class HomingConfig(_SceneConfig):
    """``panonav/Homing-v0`` parameters.

    Attributes:
        scene: shipped scene name (``"computer-lab"``) or a scene YAML path.
        scene_seed: overrides the scene spec's seed (None = the spec's).
        snapshot_variant: variant A under which the home snapshot is taken (None = the scene's
            first variant).
        current_variant: variant B of the current views (None = the same as A). Ground-feature
            variants (ramp, threshold, carpet, bump) are built into the world the robot drives in.
        home_pose: ``(x, y, yaw_deg)`` of home (None = the scene's default pose).
        start_radius: ``(min, max)`` distance of the random start from home, m.
        start_clearance: free space required around the robot's shell at the start, m.
        line_of_sight: require the straight path start -> home to be clear of furniture.
        format: panorama format of both observations (``pano288``: uint8 ``[48, 288]``).
        face_size: cube-face size of the renderer, pixels.
        photometric: photometric camera preset of the observations (``configs/photometric/``:
            radiance -> exposure, response, noise, vignetting; :mod:`sim.camera.photometric`);
            None = the renderer's images as they are (the default preset when it yields radiance).
        control_period: simulated time per env step, s (physics runs at 2 ms).
        max_steps: truncation limit, env steps.
        success_radius: success when home is nearer than this and the robot is stopped, m.
        stop_action: the robot counts as stopped when both commanded action components are below
            this (fraction of the limits) and ...
        stop_speed: ... its measured planar speed is below this, m/s.
        terminate_on_stop: end the episode when the robot stops after having moved (the agent's
            "I am home"): success if within ``success_radius``, else failure.
        progress_weight: reward per metre of progress towards home.
        time_penalty: reward subtracted every step.
        success_bonus, collision_penalty: terminal reward terms.
    """

    snapshot_variant: str | None = _variant()
    current_variant: str | None = _variant()
    home_pose: tuple[float, float, float] | None = None
    start_radius: tuple[float, float] = param((0.5, 2.0), ge=0)
    start_clearance: float = param(0.1, ge=0)
    line_of_sight: bool = True
    success_radius: float = param(0.15, gt=0)
    stop_action: float = param(0.02, gt=0, lt=1)
    stop_speed: float = param(0.02, ge=0)
    terminate_on_stop: bool = True
    progress_weight: float = param(1.0, ge=0)
    time_penalty: float = param(0.01, ge=0)
    success_bonus: float = param(1.0, ge=0)
    collision_penalty: float = param(1.0, ge=0)

    def __post_init__(self) -> None:
        check_fields(self)
        lo, hi = self.start_radius
        if lo > hi or hi <= 0:
            raise ConfigError(None, "start_radius",
                              f"expected (min, max) in metres with min <= max and max > 0, got {(lo, hi)}")


@dataclass(frozen=True)
class LocalizationConfig(_SceneConfig):
    """``panonav/Localization-v0`` parameters.

    Attributes:
        map_variant: variant A of the map images (None = the scene's first variant).
        current_variant: variant B of the robot's views (None = the same as A).
        map_area: ``(xmin, xmax, ymin, ymax)`` of the map grid, m (None = the scene's capture
            area, or the whole room).
        map_spacing: grid spacing of the map nodes, m.
        map_yaw_deg: heading of every map image, degrees.
        positive_radius: a map node is "correct" when the robot is nearer than this, m
            (None = ``map_spacing / sqrt(2)``: the nearest node of a robot inside the grid).
        drive_speed: the robot's forward speed on its random waypoint route, m/s.
        roam_margin: how far beyond the map area the robot's route may go, m.
        reward_correct, reward_wrong, reward_abstain: reward for a correct answer (a correct node,
            or "none" when no node is correct), a wrong node, and "none" when a node was correct.
        control_period, max_steps, format, face_size, photometric: as in :class:`HomingConfig` (default
            ``max_steps`` 200).
    """

    max_steps: int = param(200, ge=1)
    map_variant: str | None = _variant()
    current_variant: str | None = _variant()
    map_area: tuple[float, float, float, float] | None = None
    map_spacing: float = param(0.5, ge=0.02, le=10.0)
    map_yaw_deg: float = 0.0
    positive_radius: float | None = param(None, gt=0)
    drive_speed: float = param(0.2, gt=0)
    roam_margin: float = param(0.5, ge=0)
    reward_correct: float = 1.0
    reward_wrong: float = -1.0
    reward_abstain: float = 0.0

    def __post_init__(self) -> None:
        check_fields(self)
        a = self.map_area
        if a is not None and (a[0] >= a[1] or a[2] >= a[3]):
            raise ConfigError(None, "map_area",
                              f"expected (xmin, xmax, ymin, ymax) with xmin < xmax and ymin < ymax, got {a}")

    @property
    def positive_radius_m(self) -> float:
        """The effective ``positive_radius`` in metres."""
        return self.positive_radius if self.positive_radius is not None else self.map_spacing / math.sqrt(2)


_KINDS: dict[str, type[_SceneConfig]] = {"homing": HomingConfig, "localization": LocalizationConfig}


def _read(path: Path) -> tuple[type[_SceneConfig], dict[str, Any]]:
    """The config class (from the ``env`` key, default homing) and the fields of a preset file."""
    raw = load_yaml(path)
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ConfigError(str(path), "", f"expected a mapping of parameters, got {raw!r}")
    raw = dict(raw)
    kind = raw.pop("env", "homing")
    if not isinstance(kind, str) or kind not in _KINDS:
        raise ConfigError(str(path), "env", f"expected one of {', '.join(_KINDS)}, got {kind!r}")
    return _KINDS[kind], raw


def preset_names(kind: str | None = None) -> list[str]:
    """Names of the presets under ``configs/envs/`` (optionally only those of env ``kind``)."""
    names = configs.preset_names("envs")
    if kind is None:
        return names
    return [n for n in names if _read(configs.preset_path("envs", n))[0] is _KINDS.get(kind)]


def load_config(name_or_path: str | Path, **overrides: Any) -> HomingConfig | LocalizationConfig:
    """Read a preset (``configs/envs/<name>.yaml`` or a YAML path) and apply ``overrides`` (config
    fields).

    Raises:
        ValueError: unknown preset (listing the valid ones), bad YAML, or a bad parameter (naming
            the file and the key).
    """
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        if str(name_or_path) not in preset_names():
            raise ValueError(f"unknown env preset {str(name_or_path)!r}; valid: {', '.join(preset_names())}")
        path = configs.preset_path("envs", str(name_or_path))
    elif not path.is_file():
        raise ValueError(f"env preset file {str(path)!r} does not exist")
    cls, raw = _read(path)
    return from_dict(cls, {**raw, **overrides}, source=str(path))
