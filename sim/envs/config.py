"""Parameters of the panonav gymnasium environments: frozen dataclasses with defaults and checks.

:class:`HomingConfig` configures ``panonav/Homing-v0``, :class:`LocalizationConfig`
``panonav/Localization-v0``. Both validate on construction and raise ``ValueError`` naming the
field, the bad value and what is expected. Named presets live in ``configs/envs/<name>.yaml``
(a mapping of field names to values, plus an optional ``env: homing|localization``);
:func:`load_config` reads one and applies overrides.

Units: metres, radians (yaw in ``home_pose`` is degrees, as in the scene specs), seconds.
Importing this module does not import MuJoCo or any GL library.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import yaml

__all__ = ["HomingConfig", "LocalizationConfig", "PRESET_DIR", "preset_names", "load_config", "make_config"]

PRESET_DIR = Path(__file__).resolve().parents[2] / "configs" / "envs"


def _positive(name: str, value: Any, allow_zero: bool = False) -> None:
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or value < 0 or (value == 0 and not allow_zero):
        what = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be a finite number {what}, got {value!r}")


def _int_at_least(name: str, value: Any, low: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")


def _variant(name: str, value: Any) -> None:
    if value is not None and (not isinstance(value, str) or not value):
        raise ValueError(f"{name} must be a variant name (str) or None, got {value!r}")


@dataclass(frozen=True)
class _SceneConfig:
    """Fields shared by both environments (see the subclasses for their meaning)."""

    scene: str = "computer-lab"
    scene_seed: int | None = None
    format: str = "pano288"  # noqa: A003  (the panorama format's public name)
    face_size: int = 128
    control_period: float = 0.1
    max_steps: int = 400
    photometric: str | None = None

    def _check_common(self) -> None:
        if not isinstance(self.scene, str) or not self.scene:
            raise ValueError(f"scene must be a scene name or a YAML path, got {self.scene!r}")
        if self.scene_seed is not None:
            _int_at_least("scene_seed", self.scene_seed, 0)
        from vpr.data.formats import format_names

        if self.format not in format_names():
            raise ValueError(f"format must be one of {', '.join(format_names())}, got {self.format!r}")
        _int_at_least("face_size", self.face_size, 16)
        _positive("control_period", self.control_period)
        if not 0.002 <= self.control_period <= 2.0:
            raise ValueError(f"control_period must lie in [0.002, 2] s, got {self.control_period!r}")
        _int_at_least("max_steps", self.max_steps, 1)
        if self.photometric is not None:
            from sim.camera.photometric import photometric_preset

            if not isinstance(self.photometric, str):
                raise ValueError(f"photometric must be a photometric preset name or None, "
                                 f"got {self.photometric!r}")
            photometric_preset(self.photometric)  # "photometric: unknown ... preset" if bad

    def replace(self, **changes: Any) -> Any:
        """A copy with ``changes`` applied (validated again); unknown names raise ValueError."""
        _check_names(type(self), changes)
        return dataclasses.replace(self, **changes)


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

    snapshot_variant: str | None = None
    current_variant: str | None = None
    home_pose: tuple[float, float, float] | None = None
    start_radius: tuple[float, float] = (0.5, 2.0)
    start_clearance: float = 0.1
    line_of_sight: bool = True
    success_radius: float = 0.15
    stop_action: float = 0.02
    stop_speed: float = 0.02
    terminate_on_stop: bool = True
    progress_weight: float = 1.0
    time_penalty: float = 0.01
    success_bonus: float = 1.0
    collision_penalty: float = 1.0

    def __post_init__(self) -> None:
        self._check_common()
        _variant("snapshot_variant", self.snapshot_variant)
        _variant("current_variant", self.current_variant)
        if self.home_pose is not None:
            hp = tuple(self.home_pose)
            if len(hp) != 3 or not all(isinstance(v, int | float) and math.isfinite(v) for v in hp):
                raise ValueError(f"home_pose must be (x, y, yaw_deg) finite numbers, got {self.home_pose!r}")
            object.__setattr__(self, "home_pose", tuple(float(v) for v in hp))
        sr = tuple(self.start_radius) if isinstance(self.start_radius, list | tuple) else ()
        if len(sr) != 2:
            raise ValueError(f"start_radius must be (min, max) in metres, got {self.start_radius!r}")
        _positive("start_radius[0]", sr[0], allow_zero=True)
        _positive("start_radius[1]", sr[1])
        if sr[0] > sr[1]:
            raise ValueError(f"start_radius must have min <= max, got {self.start_radius!r}")
        object.__setattr__(self, "start_radius", (float(sr[0]), float(sr[1])))
        for name in (
            "start_clearance",
            "stop_speed",
            "time_penalty",
            "success_bonus",
            "collision_penalty",
            "progress_weight",
        ):
            _positive(name, getattr(self, name), allow_zero=True)
        _positive("success_radius", self.success_radius)
        _positive("stop_action", self.stop_action)
        if self.stop_action >= 1:
            raise ValueError(
                f"stop_action must be below 1 (a fraction of the limits), got {self.stop_action!r}"
            )
        for name in ("line_of_sight", "terminate_on_stop"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be true or false, got {getattr(self, name)!r}")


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

    max_steps: int = 200
    map_variant: str | None = None
    current_variant: str | None = None
    map_area: tuple[float, float, float, float] | None = None
    map_spacing: float = 0.5
    map_yaw_deg: float = 0.0
    positive_radius: float | None = None
    drive_speed: float = 0.2
    roam_margin: float = 0.5
    reward_correct: float = 1.0
    reward_wrong: float = -1.0
    reward_abstain: float = 0.0

    def __post_init__(self) -> None:
        self._check_common()
        _variant("map_variant", self.map_variant)
        _variant("current_variant", self.current_variant)
        if self.map_area is not None:
            area = tuple(self.map_area)
            if (
                len(area) != 4
                or not all(isinstance(v, int | float) and math.isfinite(v) for v in area)
                or area[0] >= area[1]
                or area[2] >= area[3]
            ):
                raise ValueError(
                    f"map_area must be (xmin, xmax, ymin, ymax) with xmin < xmax and ymin < ymax, "
                    f"got {self.map_area!r}"
                )
            object.__setattr__(self, "map_area", tuple(float(v) for v in area))
        _positive("map_spacing", self.map_spacing)
        if not 0.02 <= self.map_spacing <= 10:
            raise ValueError(f"map_spacing must lie in [0.02, 10] m, got {self.map_spacing!r}")
        if not (isinstance(self.map_yaw_deg, int | float) and math.isfinite(self.map_yaw_deg)):
            raise ValueError(f"map_yaw_deg must be a finite number, got {self.map_yaw_deg!r}")
        if self.positive_radius is not None:
            _positive("positive_radius", self.positive_radius)
        _positive("drive_speed", self.drive_speed)
        _positive("roam_margin", self.roam_margin, allow_zero=True)
        for name in ("reward_correct", "reward_wrong", "reward_abstain"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise ValueError(f"{name} must be a finite number, got {v!r}")

    @property
    def positive_radius_m(self) -> float:
        """The effective ``positive_radius`` in metres."""
        return self.positive_radius if self.positive_radius is not None else self.map_spacing / math.sqrt(2)


_KINDS: dict[str, type[_SceneConfig]] = {"homing": HomingConfig, "localization": LocalizationConfig}


def _check_names(cls: type, values: dict[str, Any]) -> None:
    valid = [f.name for f in fields(cls)]
    bad = sorted(set(values) - set(valid))
    if bad:
        raise ValueError(
            f"unknown {cls.__name__} parameter(s) {', '.join(map(repr, bad))}; valid: {', '.join(valid)}"
        )


def make_config(cls: type[_SceneConfig], values: dict[str, Any]) -> Any:
    """``cls(**values)`` after checking the names (YAML lists become tuples)."""
    _check_names(cls, values)
    conv = {k: tuple(v) if isinstance(v, list) else v for k, v in values.items()}
    return cls(**conv)


def preset_names(kind: str | None = None) -> list[str]:
    """Names of the presets under ``configs/envs/`` (optionally only those of env ``kind``)."""
    if not PRESET_DIR.is_dir():
        return []
    out = []
    for p in sorted(PRESET_DIR.glob("*.yaml")):
        if kind is None or _read(p).get("env", "homing") == kind:
            out.append(p.stem)
    return out


def _read(path: Path) -> dict[str, Any]:
    try:
        raw = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise ValueError(f"{path}: not valid YAML: {exc}") from exc
    if not isinstance(raw, dict):
        raise ValueError(f"{path}: an env preset must be a mapping of parameters, got {type(raw).__name__}")
    return raw


def load_config(name_or_path: str | Path, **overrides: Any) -> HomingConfig | LocalizationConfig:
    """Read a preset (``configs/envs/<name>.yaml`` or a YAML path) and apply ``overrides``.

    Raises:
        ValueError: unknown preset (listing the valid ones), bad YAML, or a bad parameter.
    """
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        path = PRESET_DIR / f"{name_or_path}.yaml"
        if not path.is_file():
            raise ValueError(f"unknown env preset {str(name_or_path)!r}; valid: {', '.join(preset_names())}")
    elif not path.is_file():
        raise ValueError(f"env preset file {str(path)!r} does not exist")
    raw = _read(path)
    kind = raw.pop("env", "homing")
    if kind not in _KINDS:
        raise ValueError(f"{path}: env must be one of {', '.join(_KINDS)}, got {kind!r}")
    return make_config(_KINDS[kind], {**raw, **overrides})
