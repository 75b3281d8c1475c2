"""Scene spec schema and validation: YAML file -> checked, defaulted :class:`SceneSpec`.

A scene spec is plain data (see ``scenes/*.yaml``): the room (size, height, surfaces), doors,
windows, lights, a furniture list, procedural clutter and the variants. Lengths are metres,
angles degrees, colours RGB in [0, 1]. Every problem raises ``ValueError`` naming the file, the
key path (``furniture[3].pose``) and what was expected; unknown keys list the valid choices. The
schema is the dataclasses below (:class:`SceneFile` and its parts), read by :mod:`vpr.data.config`;
the checked spec is kept as plain data (:attr:`SceneSpec.data`, lists and dicts) for the builder.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import mujoco

from sim.world.ground import add_ground_feature
from sim.world.props import PROP_PARAMS
from vpr.data.config import as_plain, convert, from_dict, load_yaml, param

WALLS = ("south", "north", "west", "east")
TEXTURES = ("flat", "checker", "gradient", "noise")
DAYLIGHT = ("none", "sunny", "cloudy", "rainy", "morning")
CEILING = ("all", "none", "near", "far")
GROUND = ("ramp", "threshold", "carpet", "bump")
CLUTTER = ("box", "plant", "bin", "bag", "ball", "bottle", "crate")
PROP_TYPES = tuple(sorted(PROP_PARAMS))
MAX_CEILING_LIGHTS = 4
MAX_ROOM_SIZE = 50.0  # m: rooms of the papers are < 15 m; far beyond, rendering and physics degrade
MAX_PROP_LENGTH = 20.0  # m: any length parameter of a prop
MAX_COUNT = 200  # clutter objects, repeats, chairs, prop item counts
Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]
Vec4 = tuple[float, float, float, float]


# ------------------------------------------------------------------ the file schema (vpr.data.config)
@dataclass(frozen=True, kw_only=True)
class Surface:
    """A wall, floor or ceiling surface: RGB in [0, 1], texture repeats per metre."""

    color: Vec3 = (0.85, 0.84, 0.8)
    color2: Vec3 | None = None
    texture: Literal[TEXTURES] = "flat"
    repeat: Vec2 = (1.0, 1.0)
    reflectance: float = 0.0


@dataclass(frozen=True, kw_only=True)
class FloorSurface(Surface):
    color: Vec3 = (0.55, 0.5, 0.45)
    texture: Literal[TEXTURES] = "checker"


@dataclass(frozen=True, kw_only=True)
class CeilingSurface(Surface):
    color: Vec3 = (0.92, 0.92, 0.9)


@dataclass(frozen=True, kw_only=True)
class Room:
    size: Vec2 = param(ge=1.0, le=MAX_ROOM_SIZE)
    height: float = param(2.7, ge=1.0, le=10.0)
    wall: Surface = field(default_factory=Surface)
    floor: FloorSurface = field(default_factory=FloorSurface)
    ceiling: CeilingSurface = field(default_factory=CeilingSurface)


@dataclass(frozen=True, kw_only=True)
class Door:
    wall: Literal[WALLS]
    offset: float
    width: float = 0.9
    height: float = 2.05
    color: Vec3 = (0.6, 0.45, 0.3)


@dataclass(frozen=True, kw_only=True)
class Window:
    wall: Literal[WALLS]
    offset: float
    width: float = 1.4
    height: float = 1.3
    sill: float = 0.9
    curtain_color: Vec3 | None = None


@dataclass(frozen=True, kw_only=True)
class Projector:
    pos: Vec3
    target: Vec3


@dataclass(frozen=True, kw_only=True)
class Lights:
    ceiling: tuple[Vec2, ...] = ()
    panel: Vec2 = (1.2, 0.3)
    intensity: float = 0.45
    lamps: tuple[Vec3, ...] = ()
    projector: Projector | None = None
    night: Vec3 | None = None


@dataclass(frozen=True, kw_only=True)
class Repeat:
    count: int = param(1, ge=1, le=MAX_COUNT)
    step: Vec2


@dataclass(frozen=True, kw_only=True)
class Furniture:
    type: Literal[PROP_TYPES]
    pose: Vec3
    name: str | None = None
    params: dict[str, Any] = field(default_factory=dict)
    repeat: Repeat | None = None


@dataclass(frozen=True, kw_only=True)
class Clutter:
    count: int = param(0, ge=0, le=MAX_COUNT)
    extra: int = param(0, ge=0, le=MAX_COUNT)
    seed: int = 0
    types: tuple[Literal[CLUTTER], ...] = ("box", "bin", "plant")
    region: Vec4 | None = None


@dataclass(frozen=True, kw_only=True)
class GroundFeature:
    """A ground feature (see :func:`ground_feature_args`); lengths m, angles deg."""

    type: Literal[GROUND]
    pos: Vec2  # centre of the footprint, m
    yaw_deg: float = 0.0  # direction of travel (size[0]) from world +x, deg
    size: Vec2 | None = None  # [along travel, across] footprint, m (default per type)
    height: float | None = None  # rise / bar height / thickness, m (default per type)
    angle_deg: float | None = None  # ramps only: slope angle (default: run = 0.35 size[0])
    bevel: float | None = None  # thresholds and carpets only: run of each bevelled edge, m
    allow_steep: bool = False  # lift the robot-crossable limits (MAX_CROSSABLE_*)
    relative: bool = False  # pos is an offset from the scene's default pose


@dataclass(frozen=True, kw_only=True)
class Chairs:
    count: int = param(0, ge=0, le=MAX_COUNT)
    offset: Vec2 = (0.3, 0.2)
    yaw_deg: float = 25.0


@dataclass(frozen=True, kw_only=True)
class Variant:
    """One appearance / arrangement variant of a scene (``scenes/variants.yaml`` has the shared ones)."""

    name: str
    base: str | None = None
    description: str = ""
    ceiling: Literal[CEILING] = "all"
    daylight: Literal[DAYLIGHT] = "cloudy"
    shutters: bool = False
    curtains: bool = False
    projector: bool = False
    lamps: bool = False
    night: bool = False
    brightness: float = 1.0
    chairs: Chairs | None = None
    cabinets_open_deg: float = 0.0
    clutter: bool = False
    ground: tuple[GroundFeature, ...] = ()


@dataclass(frozen=True, kw_only=True)
class SceneFile:
    """A scene spec file as written (``variants`` are resolved against the shared ones after)."""

    name: str
    title: str
    description: str = ""
    seed: int = 0
    lighting: Literal["classic", "baked"] = "baked"
    room: Room
    capture_area: Vec4 | None = None
    default_pose: Vec3 | None = None
    doors: tuple[Door, ...] = ()
    windows: tuple[Window, ...] = ()
    lights: Lights = field(default_factory=Lights)
    furniture: tuple[Furniture, ...] = ()
    clutter: Clutter = field(default_factory=Clutter)
    variants: Any = ()
    ground: tuple[GroundFeature, ...] = ()


# Ground features: defaults per type (size [along, across] m, height m, bevel m), and the limits
# within which the robot of sim.robot drives across (measured driving straight at 0.25 m/s: it
# climbs 8 deg ramps; it crosses a 1.9 cm threshold but not a 2 cm one, whose front caster then
# pitches it onto its belly; a 1.5 cm carpet but not a 1.8 cm one; a 2 cm bump with a chord of
# 4 heights but not of 2; no vertical or 60 deg step edge). The limits hold for crossing along
# size[0]: the sides of ramps and the ends of thresholds and bumps are vertical (sim.world.ground), and
# the robot does not climb them. ``allow_steep: true`` lifts the limits to
# sim.world.ground's own limits (ramps 20 deg, thresholds 5 cm, carpets 3 cm, bumps 8 cm, any bevel):
# the robot may then get stuck on the feature.
GROUND_DEFAULTS: dict[str, dict[str, Any]] = {
    "ramp": {"size": [1.2, 0.8], "height": 0.04},
    "threshold": {"size": [0.09, 0.9], "height": 0.015, "bevel": 0.03},
    "carpet": {"size": [2.0, 1.5], "height": 0.01, "bevel": 0.02},
    "bump": {"size": [0.3, 0.9], "height": 0.015},
}
RAMP_RUN_FRACTION = 0.35  # default horizontal run of each ramp slope, fraction of size[0]
MAX_CROSSABLE_SLOPE_DEG = 8.0  # ramps
MAX_CROSSABLE_HEIGHT = {"threshold": 0.018, "carpet": 0.015, "bump": 0.02}  # m
MAX_CROSSABLE_EDGE_DEG = 40.0  # threshold and carpet bevels: atan(height / bevel)
MIN_CROSSABLE_BUMP_CHORD = 4.0  # bump chord (size[0]) in heights

@dataclass(frozen=True)
class SceneSpec:
    """A validated scene spec: ``data`` holds every key with defaults filled in."""

    name: str
    path: str
    data: dict[str, Any]
    variants: dict[str, dict[str, Any]]

    def __getitem__(self, key: str) -> Any:
        return self.data[key]


def _fail(file: str, path: str, msg: str) -> ValueError:
    return ValueError(f"{file}: {path or '<top>'}: {msg}")


def check_ground_feature(raw: Any, path: str, file: str) -> dict[str, Any]:
    """A ground-feature mapping checked against :class:`GroundFeature`, as plain data."""
    return as_plain(from_dict(GroundFeature, raw, source=file, path=path))


def _param_type(default: Any) -> Any:
    """The config type of a prop parameter, from its default value."""
    if isinstance(default, list):
        return tuple[(float,) * len(default)]
    return next(t for t in (bool, int, float, str) if isinstance(default, t))


def _check_params(item: dict[str, Any], path: str, file: str) -> dict[str, Any]:
    defaults = PROP_PARAMS[item["type"]]
    out = as_plain(defaults)
    for key, value in item["params"].items():
        if key not in defaults:
            raise _fail(
                file,
                f"{path}.params.{key}",
                f"unknown parameter of {item['type']}; valid: {', '.join(defaults)}",
            )
        out[key] = as_plain(convert(value, _param_type(defaults[key]), f"{path}.params.{key}", file))
        _check_param_range(out[key], f"{path}.params.{key}", file)
    return out


def _check_param_range(value: Any, path: str, file: str) -> None:
    """Prop parameters are counts (0 .. MAX_COUNT) and lengths (> 0, <= MAX_PROP_LENGTH m)."""
    if isinstance(value, bool) or isinstance(value, str):
        return
    if isinstance(value, int):
        if not 0 <= value <= MAX_COUNT:
            raise _fail(file, path, f"expected an integer in [0, {MAX_COUNT}], got {value}")
        return
    for v in value if isinstance(value, list) else [value]:
        if not 0.0 < v <= MAX_PROP_LENGTH:
            raise _fail(file, path, f"expected lengths in (0, {MAX_PROP_LENGTH:g}] m, got {value}")


# sim.world.ground parameter -> the spec key it comes from (for error messages)
_GROUND_KEY = {"angle": "height", "rise": "height", "thickness": "height", "height": "height",
               "length": "size", "width": "size", "plateau": "size", "top_width": "size",
               "size": "size", "bevel": "bevel"}


def ground_feature_args(g: dict[str, Any], path: str, file: str) -> tuple[str, dict[str, Any]]:
    """Map a checked ground-feature mapping ``g`` (:class:`GroundFeature`) onto
    :func:`sim.world.ground.add_ground_feature`: return ``(kind, kwargs)``.

    Every feature is centred on ``g["pos"]`` (m; still an offset if ``g["relative"]``), its
    direction of travel ``yaw_deg`` from world +x, its footprint ``size = [along, across]`` (m):

    - ramp: a slope up, a plateau and a slope down (a bridge over a cable duct or a door sill),
      rising ``height``; each slope's horizontal run is ``height / tan(angle_deg)`` or, without
      ``angle_deg``, 0.35 ``size[0]``; the plateau takes the rest of ``size[0]``.
    - threshold: a bar ``height`` high with bevels of horizontal run ``bevel`` on both sides and a
      flat top ``size[0] - 2 bevel`` wide, ``size[1]`` long.
    - carpet: a slab ``height`` thick, bevelled on all four edges by ``bevel``.
    - bump: a circular segment ``height`` high, chord ``size[0]``, ``size[1]`` long.

    Missing ``size``, ``height`` and ``bevel`` take :data:`GROUND_DEFAULTS`. Unless
    ``allow_steep``, features must be ones the robot crosses: ramps at most
    :data:`MAX_CROSSABLE_SLOPE_DEG` steep, the others at most :data:`MAX_CROSSABLE_HEIGHT` high,
    bevels no steeper than :data:`MAX_CROSSABLE_EDGE_DEG`, bump chords at least
    :data:`MIN_CROSSABLE_BUMP_CHORD` heights.

    Returns:
        ``kind`` and the keyword arguments ``pos`` (m; a ramp's foot line centre), ``yaw`` (rad)
        and the kind's parameters (m).

    Raises:
        ValueError: ``"{file}: {path}.{key}: ..."`` naming the offending key and what was expected.
    """
    kind = g["type"]
    d = GROUND_DEFAULTS[kind]
    size = g["size"] if g["size"] is not None else d["size"]
    height = g["height"] if g["height"] is not None else d["height"]
    if min(size) <= 0:
        raise _fail(file, f"{path}.size", f"expected two positive lengths [along, across] in m, got {size}")
    if height <= 0:
        raise _fail(file, f"{path}.height", f"expected a positive height in m, got {height}")
    for key, kinds in (("angle_deg", ("ramp",)), ("bevel", ("threshold", "carpet"))):
        if g[key] is not None and kind not in kinds:
            raise _fail(file, f"{path}.{key}", f"only a {' or a '.join(kinds)} has {key}, not a {kind}")
    hint = "; set allow_steep: true to build it anyway (the robot may get stuck on it)"
    length, width = size
    yaw = math.radians(g["yaw_deg"])
    pos = [float(g["pos"][0]), float(g["pos"][1])]
    params: dict[str, Any]
    if kind == "ramp":
        run = RAMP_RUN_FRACTION * length
        if g["angle_deg"] is not None:
            angle = g["angle_deg"]
            if not 0 < angle < 90:
                raise _fail(file, f"{path}.angle_deg", f"expected 0 < angle_deg < 90, got {angle}")
            run = height / math.tan(math.radians(angle))
            if 2 * run > length + 1e-9:
                raise _fail(file, f"{path}.angle_deg",
                            f"a {angle:g} deg slope rising {height:g} m runs {run:.3f} m, so both "
                            f"slopes need size[0] >= {2 * run:.3f} m, got {length:g}")
        slope = math.degrees(math.atan2(height, run))
        if not g["allow_steep"] and slope > MAX_CROSSABLE_SLOPE_DEG + 1e-9:
            key = "angle_deg" if g["angle_deg"] is not None else "height"
            raise _fail(file, f"{path}.{key}",
                        f"expected a ramp slope <= {MAX_CROSSABLE_SLOPE_DEG:g} deg (the robot climbs "
                        f"about 9 deg), got {slope:.1f} deg (rise {height:g} m over {run:.3f} m){hint}")
        pos = [pos[0] - math.cos(yaw) * length / 2, pos[1] - math.sin(yaw) * length / 2]
        params = {"rise": height, "length": run, "width": width,
                  "plateau": max(length - 2 * run, 0.0), "descent": True}
    else:
        steep = g["allow_steep"]
        limit = MAX_CROSSABLE_HEIGHT[kind]
        if not steep and height > limit + 1e-9:
            raise _fail(file, f"{path}.height",
                        f"expected a {kind} at most {limit:g} m high (what the robot crosses), got "
                        f"{height:g}{hint}")
        bevel = g["bevel"] if g["bevel"] is not None else d.get("bevel", 0.0)
        if bevel < 0:
            raise _fail(file, f"{path}.bevel", f"expected a horizontal run >= 0 m, got {bevel}")
        edge = math.degrees(math.atan2(height, bevel))
        if kind != "bump" and not steep and edge > MAX_CROSSABLE_EDGE_DEG + 1e-9:
            least = height / math.tan(math.radians(MAX_CROSSABLE_EDGE_DEG))
            raise _fail(file, f"{path}.bevel",
                        f"expected a bevel >= {least:.4f} m "
                        f"(edges at most {MAX_CROSSABLE_EDGE_DEG:g} deg steep), got {bevel:g} "
                        f"({edge:.0f} deg){hint}")
        if kind == "bump" and not steep and length < MIN_CROSSABLE_BUMP_CHORD * height - 1e-9:
            raise _fail(file, f"{path}.size",
                        f"expected a bump chord size[0] >= {MIN_CROSSABLE_BUMP_CHORD:g} x its height = "
                        f"{MIN_CROSSABLE_BUMP_CHORD * height:.3f} m, got {length:g}{hint}")
        if kind == "threshold":
            top = length - 2 * bevel
            if top < 0.005:
                raise _fail(file, f"{path}.size",
                            f"expected size[0] >= 2 bevel + 0.005 = {2 * bevel + 0.005:.3f} m (a flat top "
                            f"between the bevels), got {length:g}")
            params = {"height": height, "top_width": top, "bevel": bevel, "length": width}
        elif kind == "carpet":
            params = {"thickness": height, "size": (length, width), "bevel": bevel}
        else:
            params = {"height": height, "width": length, "length": width}
    try:  # sim.world.ground's own limits, on a throwaway spec
        add_ground_feature(mujoco.MjSpec(), kind, pos=tuple(pos), yaw=yaw, **params)
    except ValueError as exc:
        msg = str(exc)
        key = _GROUND_KEY.get(msg.split(":", 1)[-1].split()[0], "")
        raise _fail(file, f"{path}.{key}".rstrip("."), msg) from None
    return kind, {"pos": tuple(pos), "yaw": yaw, **params}


def shared_variants() -> dict[str, Any]:
    """The shared variant defaults and daylight presets of ``scenes/variants.yaml``."""
    path = resources.files("scenes").joinpath("variants.yaml")
    return load_yaml(str(path), path.read_text(encoding="utf-8"))


def _resolve_variants(raw: Any, file: str) -> dict[str, dict[str, Any]]:
    shared = shared_variants()["variants"]
    if not isinstance(raw, list) or not raw:
        raise _fail(file, "variants", f"expected a non-empty list of names or mappings, got {raw!r}")
    out: dict[str, dict[str, Any]] = {}
    for i, item in enumerate(raw):
        path = f"variants[{i}]"
        if isinstance(item, str):
            if item not in shared:
                raise _fail(file, path, f"unknown shared variant {item!r}; valid: {', '.join(shared)}")
            item = {"name": item, **shared[item]}
        if not isinstance(item, dict):
            raise _fail(file, path, f"expected a variant name or mapping, got {item!r}")
        merged = dict(item)
        base = item.get("base")
        if base is not None:
            if base not in out and base not in shared:
                raise _fail(file, f"{path}.base", f"unknown variant {base!r}; valid: {', '.join(out)}")
            parent = out.get(base) or {"name": base, **shared[base]}
            merged = {**{k: v for k, v in parent.items() if k != "name"}, **item}
            merged["base"] = None
        v = out[merged.get("name", f"#{i}")] = as_plain(from_dict(Variant, merged, source=file, path=path))
        for k, g in enumerate(v["ground"]):
            ground_feature_args(g, f"{path}.ground[{k}]", file)
    return out


def load_spec(name_or_path: str | Path) -> SceneSpec:
    """Load and validate a scene spec by shipped name (``computer-lab``) or YAML path."""
    from scenes import spec_path

    p = Path(name_or_path)
    if p.suffix not in (".yaml", ".yml"):
        p = spec_path(str(name_or_path))
    file = str(p)
    if not p.is_file():
        raise ValueError(f"{file}: scene spec file not found")
    return validate(load_yaml(p), file)


def validate(raw: Any, file: str = "<spec>") -> SceneSpec:
    """Validate raw spec data (parsed YAML) and return the :class:`SceneSpec`."""
    data = as_plain(from_dict(SceneFile, raw, source=file))
    if not re.fullmatch(r"[a-z0-9]+(-[a-z0-9]+)*", data["name"]):
        raise _fail(file, "name", f"expected a kebab-case name, got {data['name']!r}")
    lx, ly = data["room"]["size"]
    if lx <= 0.5 or ly <= 0.5 or data["room"]["height"] <= 1.0:
        raise _fail(file, "room", "expected size > 0.5 m and height > 1 m")
    for i, item in enumerate(data["furniture"]):
        item["params"] = _check_params(item, f"furniture[{i}]", file)
        x, y, _ = item["pose"]
        if not (0 <= x <= lx and 0 <= y <= ly):
            raise _fail(
                file,
                f"furniture[{i}].pose",
                f"expected [x, y, yaw_deg] inside the room [0, {lx}] x [0, {ly}], got {item['pose']}",
            )
    for key in ("doors", "windows"):
        for i, item in enumerate(data[key]):
            length = lx if item["wall"] in ("south", "north") else ly
            if not 0 < item["offset"] - item["width"] / 2 < item["offset"] + item["width"] / 2 < length:
                raise _fail(
                    file,
                    f"{key}[{i}].offset",
                    f"expected the opening inside the {item['wall']} wall "
                    f"(0 .. {length} m), got offset {item['offset']} width {item['width']}",
                )
    if len(data["lights"]["ceiling"]) > MAX_CEILING_LIGHTS:
        raise _fail(
            file,
            "lights.ceiling",
            f"expected at most {MAX_CEILING_LIGHTS} ceiling lights "
            "(MuJoCo renders 8 lights at once; use lights.panel for long panels)",
        )
    area, pose = data["capture_area"], data["default_pose"]
    if area is not None and not (0 <= area[0] < area[1] <= lx and 0 <= area[2] < area[3] <= ly):
        raise _fail(
            file,
            "capture_area",
            f"expected [xmin, xmax, ymin, ymax] inside [0, {lx}] x [0, {ly}], got {area}",
        )
    if pose is not None and not (0 < pose[0] < lx and 0 < pose[1] < ly):
        raise _fail(
            file, "default_pose", f"expected [x, y, yaw_deg] inside [0, {lx}] x [0, {ly}], got {pose}"
        )
    for i, g in enumerate(data["ground"]):
        ground_feature_args(g, f"ground[{i}]", file)
    variants = _resolve_variants(data["variants"], file)
    return SceneSpec(name=data["name"], path=file, data=data, variants=variants)
