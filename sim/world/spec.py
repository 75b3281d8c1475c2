"""Scene spec schema and validation: YAML file -> checked, defaulted :class:`SceneSpec`.

A scene spec is plain data (see ``scenes/*.yaml``): the room (size, height, surfaces), doors,
windows, lights, a furniture list, procedural clutter and the variants. Lengths are metres,
angles degrees, colours RGB in [0, 1]. Every problem raises ``ValueError`` naming the file, the
key path (``furniture[3].pose``) and what was expected; unknown keys list the valid choices.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import mujoco
import yaml

from sim.world.ground import add_ground_feature
from sim.world.props import PROP_PARAMS

REQUIRED = object()
WALLS = ("south", "north", "west", "east")
TEXTURES = ("flat", "checker", "gradient", "noise")
DAYLIGHT = ("none", "sunny", "cloudy", "rainy", "morning")
CEILING = ("all", "none", "near", "far")
GROUND = ("ramp", "threshold", "carpet", "bump")
CLUTTER = ("box", "plant", "bin", "bag", "ball", "bottle", "crate")
MAX_CEILING_LIGHTS = 4


@dataclass(frozen=True)
class F:
    """One schema field: ``kind`` is number/int/bool/str/vec/enum/list/dict/any/strlist."""

    kind: str
    default: Any = REQUIRED
    n: int = 0
    choices: tuple[str, ...] = ()
    fields: dict[str, F] | None = None
    item: F | None = None


def _surface(color: tuple[float, float, float], texture: str = "flat") -> F:
    return F(
        "dict",
        {},
        fields={
            "color": F("vec", list(color), n=3),
            "color2": F("vec", None, n=3),
            "texture": F("enum", texture, choices=TEXTURES),
            "repeat": F("vec", [1.0, 1.0], n=2),
            "reflectance": F("number", 0.0),
        },
    )


GROUND_FEATURE = F(
    "dict",
    fields={
        "type": F("enum", choices=GROUND),
        "pos": F("vec", n=2),  # centre of the footprint, m
        "yaw_deg": F("number", 0.0),  # direction of travel (size[0]) from world +x, deg
        "size": F("vec", None, n=2),  # [along travel, across] footprint, m (default per type)
        "height": F("number", None),  # rise / bar height / thickness, m (default per type)
        "angle_deg": F("number", None),  # ramps only: slope angle (default: run = 0.35 size[0])
        "bevel": F("number", None),  # thresholds and carpets only: run of each bevelled edge, m
        "allow_steep": F("bool", False),  # lift the robot-crossable limits (MAX_CROSSABLE_*)
        "relative": F("bool", False),  # pos is an offset from the scene's default pose
    },
)

# Ground features: defaults per type (size [along, across] m, height m, bevel m), and the limits
# within which the robot of sim.robot.cleaning_robot drives across (measured driving straight at 0.25 m/s: it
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

VARIANT_FIELDS: dict[str, F] = {
    "name": F("str"),
    "base": F("str", None),
    "description": F("str", ""),
    "ceiling": F("enum", "all", choices=CEILING),
    "daylight": F("enum", "cloudy", choices=DAYLIGHT),
    "shutters": F("bool", False),
    "curtains": F("bool", False),
    "projector": F("bool", False),
    "lamps": F("bool", False),
    "night": F("bool", False),
    "brightness": F("number", 1.0),
    "chairs": F(
        "dict",
        None,
        fields={"count": F("int", 0), "offset": F("vec", [0.3, 0.2], n=2), "yaw_deg": F("number", 25.0)},
    ),
    "cabinets_open_deg": F("number", 0.0),
    "clutter": F("bool", False),
    "ground": F("list", [], item=GROUND_FEATURE),
}

SCHEMA = F(
    "dict",
    fields={
        "name": F("str"),
        "title": F("str"),
        "description": F("str", ""),
        "seed": F("int", 0),
        "lighting": F("enum", "classic", choices=("classic", "baked")),
        "room": F(
            "dict",
            fields={
                "size": F("vec", n=2),
                "height": F("number", 2.7),
                "wall": _surface((0.85, 0.84, 0.8)),
                "floor": _surface((0.55, 0.5, 0.45), "checker"),
                "ceiling": _surface((0.92, 0.92, 0.9)),
            },
        ),
        "capture_area": F("vec", None, n=4),
        "default_pose": F("vec", None, n=3),
        "doors": F(
            "list",
            [],
            item=F(
                "dict",
                fields={
                    "wall": F("enum", choices=WALLS),
                    "offset": F("number"),
                    "width": F("number", 0.9),
                    "height": F("number", 2.05),
                    "color": F("vec", [0.6, 0.45, 0.3], n=3),
                },
            ),
        ),
        "windows": F(
            "list",
            [],
            item=F(
                "dict",
                fields={
                    "wall": F("enum", choices=WALLS),
                    "offset": F("number"),
                    "width": F("number", 1.4),
                    "height": F("number", 1.3),
                    "sill": F("number", 0.9),
                    "curtain_color": F("vec", None, n=3),
                },
            ),
        ),
        "lights": F(
            "dict",
            {},
            fields={
                "ceiling": F("list", [], item=F("vec", n=2)),
                "panel": F("vec", [1.2, 0.3], n=2),
                "intensity": F("number", 0.45),
                "lamps": F("list", [], item=F("vec", n=3)),
                "projector": F("dict", None, fields={"pos": F("vec", n=3), "target": F("vec", n=3)}),
                "night": F("vec", None, n=3),
            },
        ),
        "furniture": F(
            "list",
            [],
            item=F(
                "dict",
                fields={
                    "type": F("enum", choices=tuple(sorted(PROP_PARAMS))),
                    "pose": F("vec", n=3),
                    "name": F("str", None),
                    "params": F("any", {}),
                    "repeat": F("dict", None, fields={"count": F("int", 1), "step": F("vec", n=2)}),
                },
            ),
        ),
        "clutter": F(
            "dict",
            {},
            fields={
                "count": F("int", 0),
                "extra": F("int", 0),
                "seed": F("int", 0),
                "types": F("list", ["box", "bin", "plant"], item=F("enum", choices=CLUTTER)),
                "region": F("vec", None, n=4),
            },
        ),
        "variants": F("any", []),
        "ground": F("list", [], item=GROUND_FEATURE),
    },
)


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


def check(value: Any, f: F, path: str, file: str) -> Any:
    """Return ``value`` checked against field ``f`` (defaults filled); raise ValueError otherwise."""
    got = f"got {value!r}"
    if f.kind == "any":
        return value
    if f.kind in ("number", "int"):
        ok = isinstance(value, int | float) and not isinstance(value, bool)
        if not ok or (f.kind == "int" and not isinstance(value, int)):
            raise _fail(file, path, f"expected {'an integer' if f.kind == 'int' else 'a number'}, {got}")
        return value if f.kind == "int" else float(value)
    if f.kind == "bool":
        if not isinstance(value, bool):
            raise _fail(file, path, f"expected true or false, {got}")
        return value
    if f.kind == "str":
        if not isinstance(value, str):
            raise _fail(file, path, f"expected a string, {got}")
        return value
    if f.kind == "enum":
        if value not in f.choices:
            raise _fail(file, path, f"expected one of {', '.join(f.choices)}, {got}")
        return value
    if f.kind == "vec":
        if (
            not isinstance(value, list | tuple)
            or len(value) != f.n
            or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
        ):
            raise _fail(file, path, f"expected a list of {f.n} numbers, {got}")
        return [float(v) for v in value]
    if f.kind == "list":
        if not isinstance(value, list):
            raise _fail(file, path, f"expected a list, {got}")
        return [check(v, f.item, f"{path}[{i}]", file) for i, v in enumerate(value)]
    if f.kind == "dict":
        return check_dict(value, f.fields or {}, path, file)
    raise AssertionError(f.kind)  # pragma: no cover


def check_dict(value: Any, fields: dict[str, F], path: str, file: str) -> dict[str, Any]:
    """Check a mapping against ``fields``: unknown keys rejected, required keys present."""
    if not isinstance(value, dict):
        raise _fail(file, path, f"expected a mapping, got {value!r}")
    unknown = sorted(set(value) - set(fields))
    if unknown:
        raise _fail(file, f"{path}.{unknown[0]}".lstrip("."), f"unknown key; valid keys: {', '.join(fields)}")
    out: dict[str, Any] = {}
    for key, sub in fields.items():
        sub_path = f"{path}.{key}".lstrip(".")
        if key in value and value[key] is not None:
            out[key] = check(value[key], sub, sub_path, file)
        elif sub.default is REQUIRED:
            raise _fail(file, sub_path, f"missing required key ({sub.kind})")
        elif sub.kind == "dict" and isinstance(sub.default, dict) and sub.fields is not None:
            out[key] = check_dict(dict(sub.default), sub.fields, sub_path, file)
        else:
            out[key] = _copy(sub.default)
    return out


def _copy(v: Any) -> Any:
    if isinstance(v, list):
        return [_copy(x) for x in v]
    if isinstance(v, dict):
        return {k: _copy(x) for k, x in v.items()}
    return v


def _check_params(item: dict[str, Any], path: str, file: str) -> dict[str, Any]:
    defaults = PROP_PARAMS[item["type"]]
    params = item["params"]
    if not isinstance(params, dict):
        raise _fail(file, f"{path}.params", f"expected a mapping, got {params!r}")
    out = _copy(defaults)
    for key, value in params.items():
        if key not in defaults:
            raise _fail(
                file,
                f"{path}.params.{key}",
                f"unknown parameter of {item['type']}; valid: {', '.join(defaults)}",
            )
        d = defaults[key]
        kind = (
            "bool"
            if isinstance(d, bool)
            else "int"
            if isinstance(d, int)
            else "number"
            if isinstance(d, float)
            else "vec"
            if isinstance(d, list)
            else "str"
        )
        out[key] = check(value, F(kind, n=len(d) if isinstance(d, list) else 0), f"{path}.params.{key}", file)
    return out


# sim.world.ground parameter -> the spec key it comes from (for error messages)
_GROUND_KEY = {"angle": "height", "rise": "height", "thickness": "height", "height": "height",
               "length": "size", "width": "size", "plateau": "size", "top_width": "size",
               "size": "size", "bevel": "bevel"}


def ground_feature_args(g: dict[str, Any], path: str, file: str) -> tuple[str, dict[str, Any]]:
    """Map a checked ground-feature mapping ``g`` (:data:`GROUND_FEATURE`) onto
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
    text = resources.files("scenes").joinpath("variants.yaml").read_text()
    return yaml.safe_load(text)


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
        v = out[merged.get("name", f"#{i}")] = check_dict(merged, VARIANT_FIELDS, path, file)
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
    try:
        raw = yaml.safe_load(p.read_text())
    except yaml.YAMLError as exc:
        where = getattr(exc, "problem_mark", None)
        line = f" (line {where.line + 1})" if where is not None else ""
        raise ValueError(f"{file}: malformed YAML{line}: {getattr(exc, 'problem', exc)}") from None
    return validate(raw, file)


def validate(raw: Any, file: str = "<spec>") -> SceneSpec:
    """Validate raw spec data (parsed YAML) and return the :class:`SceneSpec`."""
    data = check(raw, SCHEMA, "", file)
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
