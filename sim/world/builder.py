"""Build a MuJoCo world from a scene spec: :func:`build_scene` returns a :class:`Scene`.

The world is assembled programmatically with ``mujoco.MjSpec`` (room shell, furniture, seeded
clutter, lights, the gantry/PTU camera rig as a mocap body carrying the five cube cameras) and
compiled to an ``MjModel``. Same spec + seed gives an identical model (and ``to_xml``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from sim.render.cube_rig import add_cube_cameras, configure_visual
from sim.world.batching import batch_visuals
from sim.world.ground import add_ground_feature
from sim.world.lighting import build_lights
from sim.world.props import build_prop
from sim.world.props_lab import clutter_item
from sim.world.room import build_room
from sim.world.shapes import Palette, PropInfo, axis_quat
from sim.world.spec import SceneSpec, check_ground_feature, ground_feature_args, load_spec, shared_variants
from sim.world.variants import SceneIndex, needs_rebuild

RIG_BODY = "rig"
RIG_PREFIX = "rig_"
RIG_HEIGHT = 0.09
MAX_TILT_DEG = 15.0
RobotHook = Callable[[mujoco.MjSpec], None]


@dataclass(frozen=True)
class Footprint:
    """Oriented floor rectangle an obstacle occupies: centre (m), yaw (rad), half extents (m)."""

    x: float
    y: float
    yaw: float
    hx: float
    hy: float

    def distance(self, x: float, y: float) -> float:
        """Distance (m) from the point (x, y) to the rectangle (0 inside)."""
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        dx, dy = x - self.x, y - self.y
        u, v = c * dx + s * dy, -s * dx + c * dy
        return float(np.hypot(max(abs(u) - self.hx, 0.0), max(abs(v) - self.hy, 0.0)))


@dataclass
class Scene:
    """A built scene: the compiled ``model`` plus what users of it need.

    ``extent``: [xmin, xmax, ymin, ymax] of the floor (m). ``default_pose``: [x, y, yaw_deg], a
    free pose. ``camera_names``: the rig's five cube cameras (up, front, left, back, right).
    ``variants``: variant names in spec order; ``variant``: the one the model is set to.
    ``batched``: names of the merged visual mesh geoms (:mod:`sim.world.batching`; empty when
    built with ``batch_static=False``). ``bake``: the baked lighting (:mod:`sim.light`) when
    built with ``lighting="baked"``, else None.
    """

    name: str
    spec: SceneSpec
    model: mujoco.MjModel
    mjspec: mujoco.MjSpec
    variants: tuple[str, ...]
    extent: tuple[float, float, float, float]
    default_pose: tuple[float, float, float]
    camera_names: tuple[str, ...]
    footprints: tuple[Footprint, ...]
    index: SceneIndex
    seed: int
    variant: str = ""
    built_variant: str = ""
    rebuild_variants: tuple[str, ...] = field(default=())
    batched: tuple[str, ...] = field(default=())
    bake: Any = None  # sim.light.bake.BakedLighting (imported lazily: sim.light uses sim.world)

    def variant_spec(self, name: str) -> dict:
        """The validated variant mapping ``name``; ValueError listing the valid names otherwise."""
        if name not in self.spec.variants:
            raise ValueError(
                f"unknown variant {name!r} of scene {self.name!r}; valid: {', '.join(self.variants)}"
            )
        return self.spec.variants[name]

    def apply_variant(self, data_or_model: mujoco.MjData | mujoco.MjModel, name: str) -> None:
        """Switch the model to variant ``name`` in place (no rebuild); with ``MjData``, also run
        ``mj_forward`` so the new body poses take effect. Ground variants raise (need a rebuild)."""
        v = self.variant_spec(name)
        if needs_rebuild(v) and name == self.built_variant:
            v = {**v, "ground": []}
        self.index.apply(self.model, v)
        self.variant = name
        if self.bake is not None:
            self.bake.show(self, name)
        if isinstance(data_or_model, mujoco.MjData):
            mujoco.mj_forward(self.model, data_or_model)

    def is_free(self, x: float, y: float, radius: float = 0.0) -> bool:
        """Whether a disc of ``radius`` (m) at (x, y) lies on the floor, clear of every footprint."""
        x0, x1, y0, y1 = self.extent
        if not (x0 + radius <= x <= x1 - radius and y0 + radius <= y <= y1 - radius):
            return False
        return all(f.distance(x, y) > radius for f in self.footprints)

    def check_pose(self, x: float, y: float, radius: float = 0.0) -> None:
        """Raise ValueError if (x, y) is outside the room or inside furniture."""
        x0, x1, y0, y1 = self.extent
        if not (x0 <= x <= x1 and y0 <= y <= y1):
            raise ValueError(
                f"pose ({x:.3f}, {y:.3f}) is outside the room of scene {self.name!r}: "
                f"x in [{x0}, {x1}], y in [{y0}, {y1}] m"
            )
        if not self.is_free(x, y, radius):
            raise ValueError(
                f"pose ({x:.3f}, {y:.3f}) is inside furniture or too close to a wall in scene "
                f"{self.name!r} (clearance {radius} m)"
            )

    def set_rig_pose(
        self,
        data: mujoco.MjData,
        x: float,
        y: float,
        yaw: float,
        tilt_x: float = 0.0,
        tilt_y: float = 0.0,
        height: float = RIG_HEIGHT,
    ) -> None:
        """Place the gantry/PTU camera mount: optical centre at (x, y, height) (m), orientation
        R = Ry(tilt_y) Rx(tilt_x) Rz(yaw) (radians; tilt about world x, then world y). Runs
        ``mj_kinematics``, ``mj_comPos`` and ``mj_camlight`` so ``data.cam_xpos/cam_xmat`` are current."""
        if max(abs(tilt_x), abs(tilt_y)) > np.deg2rad(MAX_TILT_DEG) + 1e-9:
            raise ValueError(
                f"tilt ({np.rad2deg(tilt_x):.1f}, {np.rad2deg(tilt_y):.1f}) deg is beyond the "
                f"rig's range of +-{MAX_TILT_DEG} deg"
            )
        q = np.zeros(4)
        mujoco.mju_mulQuat(q, np.asarray(axis_quat("x", tilt_x)), np.asarray(axis_quat("z", yaw)))
        out = np.zeros(4)
        mujoco.mju_mulQuat(out, np.asarray(axis_quat("y", tilt_y)), q)
        mid = self.model.body_mocapid[mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, RIG_BODY)]
        data.mocap_pos[mid] = [x, y, height]
        data.mocap_quat[mid] = out
        mujoco.mj_kinematics(self.model, data)
        mujoco.mj_comPos(self.model, data)
        mujoco.mj_camlight(self.model, data)

    def to_xml(self) -> str:
        """Standalone MJCF of the model in its current variant (builtin textures only: no files).

        Raises ValueError for a model built with baked lighting: its atlas is a buffer texture
        that MJCF cannot hold (build with ``lighting="classic"`` to export)."""
        if self.bake is not None:
            raise ValueError(f"scene {self.name!r} was built with baked lighting, which MJCF cannot "
                             "hold (the atlas is a buffer texture); build it with lighting='classic' "
                             "to export")
        self.mjspec.copy_back(self.model)
        for light in self.mjspec.lights:  # copy_back does not carry light_active
            i = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_LIGHT, light.name)
            light.active = bool(self.model.light_active[i])
        return self.mjspec.to_xml()


def _place(
    body: mujoco.MjsBody, info: PropInfo, x: float, y: float, yaw: float, out: list[Footprint]
) -> None:
    if info.footprint is not None:
        out.append(Footprint(x, y, yaw, *info.footprint))
    c, s = np.cos(yaw), np.sin(yaw)
    for px, py, hx, hy in [(px, py, h, h) for px, py, h in info.posts] + info.bars:
        out.append(Footprint(x + c * px - s * py, y + s * px + c * py, yaw, hx, hy))


def _furniture(
    spec: mujoco.MjSpec,
    data: dict,
    pal: Palette,
    rng: np.random.Generator,
    index: SceneIndex,
    prints: list[Footprint],
) -> None:
    queue: list[tuple[str, float, float, float, dict, str | None]] = []
    for item in data["furniture"]:
        rep = item["repeat"] or {"count": 1, "step": [0.0, 0.0]}
        x, y, yaw_deg = item["pose"]
        for k in range(rep["count"]):
            queue.append(
                (
                    item["type"],
                    x + k * rep["step"][0],
                    y + k * rep["step"][1],
                    np.deg2rad(yaw_deg),
                    item["params"],
                    item["name"] if rep["count"] == 1 else None,
                )
            )
    from sim.world.props import PROP_PARAMS

    n = 0
    while queue:
        kind, x, y, yaw, params, name = queue.pop(0)
        body = spec.worldbody.add_body(name=name or f"{kind}{n}", pos=[x, y, 0.0])
        body.quat = axis_quat("z", yaw)
        n += 1
        info = build_prop(kind, body, params, pal, rng)
        _place(body, info, x, y, yaw, prints)
        if info.chair:
            index.chairs.append(body.name)
        index.doors.extend(info.doors)
        c, s = np.cos(yaw), np.sin(yaw)
        for sub, (px, py, pyaw), sub_params in info.spawn:
            full = {**PROP_PARAMS[sub], **sub_params}
            queue.insert(0, (sub, x + c * px - s * py, y + s * px + c * py, yaw + pyaw, full, None))


def _clutter(
    spec: mujoco.MjSpec,
    data: dict,
    pal: Palette,
    index: SceneIndex,
    prints: list[Footprint],
    keep_clear: tuple[float, float, float, float] | None,
) -> None:
    cl = data["clutter"]
    total = cl["count"] + cl["extra"]
    if total == 0:
        return
    rng = np.random.default_rng(cl["seed"])
    lx, ly = data["room"]["size"]
    x0, x1, y0, y1 = cl["region"] or [0.0, lx, 0.0, ly]
    placed = 0
    for _ in range(total * 60):
        if placed == total:
            break
        x, y = float(rng.uniform(x0 + 0.25, x1 - 0.25)), float(rng.uniform(y0 + 0.25, y1 - 0.25))
        if any(f.distance(x, y) < 0.3 for f in prints):
            continue
        if (
            keep_clear
            and keep_clear[0] - 0.3 < x < keep_clear[1] + 0.3
            and keep_clear[2] - 0.3 < y < keep_clear[3] + 0.3
        ):
            continue
        kind = cl["types"][int(rng.integers(len(cl["types"])))]
        yaw = float(rng.uniform(0, 2 * np.pi))
        extra = placed >= cl["count"]
        body = spec.worldbody.add_body(name=f"{'extra' if extra else 'clutter'}{placed}", pos=[x, y, 0.0])
        body.quat = axis_quat("z", yaw)
        if kind == "plant":
            info = build_prop("plant", body, {"height": float(rng.uniform(0.5, 1.1))}, pal, rng)
        else:
            info = clutter_item(kind, body, pal, rng)
        if extra:
            index.extra.append(body.name)
        else:
            _place(body, info, x, y, yaw, prints)
        placed += 1


# Material role of each ground-feature kind (seeded palette colours and textures).
_GROUND_MATERIAL = {"ramp": ("metal", 1), "threshold": ("wood", 0), "carpet": ("rug", 0), "bump": ("dark", 0)}


def _add_ground(spec: mujoco.MjSpec, g: dict, path: str, file: str, pal: Palette, name: str,
                pose: tuple[float, float, float]) -> list[str]:
    """Build ground feature ``g`` (a checked :class:`~sim.world.spec.GroundFeature` mapping) with
    :func:`sim.world.ground.add_ground_feature` as geoms ``ground/{name}/...`` of the world body, in a
    palette material; ``relative`` positions are offsets (m) from ``pose``. Returns the geom names."""
    kind, kw = ground_feature_args(g, path, file)
    if g["relative"]:
        kw["pos"] = (pose[0] + kw["pos"][0], pose[1] + kw["pos"][1])
    geoms = add_ground_feature(spec, kind, name=name, **kw)
    mat = pal.mat(*_GROUND_MATERIAL[kind])
    for gname in geoms:
        geom = spec.geom(gname)
        geom.material = mat
        geom.rgba = [0.5, 0.5, 0.5, 1.0]  # MuJoCo's default: the material's colour shows
    return geoms


def _default_pose(data: dict, prints: list[Footprint]) -> tuple[float, float, float]:
    lx, ly = data["room"]["size"]
    if data["default_pose"] is not None:
        return tuple(data["default_pose"])  # type: ignore[return-value]
    area = data["capture_area"] or [0.0, lx, 0.0, ly]
    cx, cy = (area[0] + area[1]) / 2, (area[2] + area[3]) / 2
    for r in np.arange(0.0, max(lx, ly), 0.1):
        for a in np.linspace(0, 2 * np.pi, 16, endpoint=False):
            x, y = cx + r * np.cos(a), cy + r * np.sin(a)
            if 0.3 <= x <= lx - 0.3 and 0.3 <= y <= ly - 0.3 and all(f.distance(x, y) > 0.3 for f in prints):
                return (round(float(x), 3), round(float(y), 3), 0.0)
    raise ValueError(f"{data['name']}: no free default pose found")


def resolve_lighting(data: dict, lighting: str | None = None, batch_static: bool = True) -> str:
    """The lighting mode a scene is built with: ``lighting`` if given, else the scene spec's
    ``lighting`` (``data``: the loaded spec's mapping), which a build without ``batch_static``
    cannot use (classic then)."""
    if lighting is not None:
        return lighting
    return str(data["lighting"]) if batch_static else "classic"


def build_scene(
    name_or_path: str | Path,
    seed: int | None = None,
    *,
    variant: str | None = None,
    ground: list[dict] | None = None,
    robot: RobotHook | None = None,
    face_size: int = 256,
    batch_static: bool = True,
    lighting: str | None = None,
    bake_params: Any = None,
) -> Scene:
    """Build scene ``name_or_path`` (shipped name like ``"computer-lab"`` or a YAML path).

    Args:
        seed: overrides the spec's ``seed`` (colours, textures, shelf items; clutter has its own).
        variant: variant to set after compiling (default: the first); a ground variant is built in.
        ground: extra ground features (dicts as in the spec's ``ground`` list), built in.
        robot: hook called with the ``MjSpec`` before compiling (attach a robot there).
        face_size: cube-face size the offscreen buffer is sized for (5 * face_size x face_size).
        batch_static: merge the visual geometry of static bodies (and of each rigid body variants
            move) into a few mesh geoms, group 2, for fast rendering; the original primitives stay
            (collisions, ray casts, segmentation) in group 3. See :mod:`sim.world.batching`.
        lighting: ``"classic"`` (MuJoCo's lights) or ``"baked"`` (global illumination baked into a
            light-map atlas per variant, shown emission-only: :mod:`sim.light`; needs
            ``batch_static``); None = the spec's ``lighting`` key (default baked; classic when
            built with ``batch_static=False``, which baked lighting cannot use).
        bake_params: :class:`sim.light.transport.BakeParams` of the bake (texel size, samples);
            None = the quality named by ``PANONAV_BAKE_QUALITY`` (:func:`sim.light.transport.bake_params`;
            default ``"full"``).
    """
    sspec = load_spec(name_or_path)
    data = sspec.data
    seed = data["seed"] if seed is None else int(seed)
    rng = np.random.default_rng(seed)
    vname = variant or next(iter(sspec.variants))
    if vname not in sspec.variants:
        raise ValueError(
            f"unknown variant {vname!r} of scene {sspec.name!r}; valid: {', '.join(sspec.variants)}"
        )
    v = sspec.variants[vname]
    lighting = resolve_lighting(data, lighting, batch_static)
    if lighting not in ("classic", "baked"):
        raise ValueError(f"lighting must be 'classic' or 'baked', got {lighting!r}")
    if lighting == "baked" and not batch_static:
        raise ValueError("lighting='baked' needs batch_static=True (the atlas lives on the merged meshes)")
    spec = mujoco.MjSpec()
    spec.modelname = sspec.name
    spec.compiler.degree = False
    configure_visual(spec, face_size)
    spec.visual.map.znear = 0.002
    pal = Palette(spec, rng)
    room = build_room(spec, data, pal, rng)
    shared = shared_variants()
    lx, ly = data["room"]["size"]
    area = data["capture_area"] or [0.0, lx, 0.0, ly]
    index = SceneIndex(
        lights=None,
        presets=shared,
        intensity=data["lights"]["intensity"],  # type: ignore[arg-type]
        centre=((area[0] + area[1]) / 2, (area[2] + area[3]) / 2),
    )
    prints: list[Footprint] = []
    _furniture(spec, data, pal, rng, index, prints)
    _clutter(spec, data, pal, index, prints, data["capture_area"])
    pose = _default_pose(data, prints)
    feats = [
        *((g, f"ground[{i}]", sspec.path) for i, g in enumerate(data["ground"])),
        *((g, f"variants.{vname}.ground[{i}]", sspec.path) for i, g in enumerate(v["ground"])),
        *(
            (check_ground_feature(g, f"ground[{i}]", "build_scene(ground=...)"), f"ground[{i}]",
             "build_scene(ground=...)")
            for i, g in enumerate(ground or [])
        ),
    ]
    for i, (g, path, file) in enumerate(feats):
        _add_ground(spec, g, path, file, pal, f"{g['type']}{i}", pose)
    index.lights = build_lights(spec, data, room, pal)
    index.lights.screen_mats = [m.name for m in spec.materials if m.name.startswith("cloth_")]
    index.toggles = room.toggles
    rig = spec.worldbody.add_body(name=RIG_BODY, mocap=True, pos=[pose[0], pose[1], RIG_HEIGHT])
    cams = add_cube_cameras(rig, RIG_PREFIX)
    # Bodies whose geoms may merge: not the rig or a robot (added next). Ground features are mesh
    # geoms of the world body, which batching leaves as they are (it merges primitives only).
    eligible = {b.name for b in spec.bodies if b.name != RIG_BODY}
    clutter = {b.name for b in spec.bodies if b.name.startswith(("clutter", "extra"))}
    if robot is not None:
        robot(spec)
    batched: list[str] = []
    if batch_static:
        movable = {*index.chairs, *(d for d, _ in index.doors), *index.toggles, *clutter}
        batched = batch_visuals(spec, eligible, movable).meshes
    layout = None
    if lighting == "baked":
        from sim.light.atlas import layout_atlas, use_atlas_material
        from sim.light.bake import BakedLighting
        from sim.light.dynamic import DynamicShading
        from sim.light.transport import bake_params as quality_params

        bake_params = quality_params() if bake_params is None else bake_params
        layout = layout_atlas(spec, batched, bake_params.texel)
        use_atlas_material(spec, layout)
    model = spec.compile()
    index.record(model)
    scene = Scene(
        name=sspec.name,
        spec=sspec,
        model=model,
        mjspec=spec,
        variants=tuple(sspec.variants),
        extent=(0.0, float(lx), 0.0, float(ly)),
        default_pose=pose,
        camera_names=tuple(cams),
        footprints=tuple(prints),
        index=index,
        seed=seed,
        rebuild_variants=tuple(k for k, x in sspec.variants.items() if needs_rebuild(x)),
        batched=tuple(batched),
        bake=None if layout is None else BakedLighting(layout, bake_params,
                                                        dynamic=DynamicShading.of(model, layout)),
    )
    index.apply(model, {**v, "ground": []})
    scene.variant = scene.built_variant = vname
    for name, vv in sspec.variants.items():  # every variant must be possible and within the light budget
        for key, have in (("projector", index.lights.projector), ("lamps", index.lights.lamps)):
            if vv[key] and not have:
                raise ValueError(f"{sspec.path}: variants.{name}.{key}: the scene has no lights.{key}")
        index.apply(model, {**vv, "ground": []})
        if scene.bake is not None:
            scene.bake.emitters(scene, name)  # raises for a variant without any light source
    index.apply(model, {**v, "ground": []})
    if scene.bake is not None:
        scene.bake.show(scene, vname)
    return scene
