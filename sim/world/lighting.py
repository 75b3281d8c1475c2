"""Light sources of a scene and the illumination part of variants.

Every scene gets the same set of MuJoCo lights (names fixed): the headlight carries only the
ambient term (diffuse and specular zero, so it does not depend on the camera; with the headlight
off, OpenGL's default global ambient of 0.2 would light everything), ``sun`` (directional
daylight), ``win0``/``win1`` (spot lights just inside the first two windows: daylight through the
windows), ``ceil0..3`` (ceiling lights, each with an emissive panel ``lamp{i}``), ``projector``
(spot on the projection screen), ``lamp_pt0..1`` (lamps) and ``night`` (one dim source). A variant
only toggles ``model.light_active`` and changes diffuse/ambient colours, the sun direction and
material emissions (lamp panels, sky, screen): no rebuild. MuJoCo renders at most 8 lights (the
headlight counts); :func:`apply_lighting` returns the count so variants with more are rejected.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from sim.world.room import RoomInfo
from sim.world.shapes import Palette, box, yaw_quat

MAX_ACTIVE_LIGHTS = 8
# mjLIGHT_POINT lights nothing in the classic renderer of MuJoCo 4.0.1 (checked): "point" sources
# are downward spot lights with a 90 deg cutoff and no falloff exponent.
SPOT, DIRECTIONAL = mujoco.mjtLightType.mjLIGHT_SPOT, mujoco.mjtLightType.mjLIGHT_DIRECTIONAL


@dataclass
class LightRig:
    """Names of the scene's lights and light-related materials, plus geometry for near/far."""

    ceiling: list[str] = field(default_factory=list)
    ceiling_xy: list[tuple[float, float]] = field(default_factory=list)
    panels: list[str] = field(default_factory=list)
    windows: list[str] = field(default_factory=list)
    lamps: list[str] = field(default_factory=list)
    projector: str | None = None
    screen_mats: list[str] = field(default_factory=list)
    sky_mats: list[str] = field(default_factory=list)
    sun_axis: tuple[float, float] = (1.0, 0.0)
    # Emitter geometry for the baked lighting (sim.light.emitters): window openings (centre on the
    # inner wall face, inward normal, (width, height)), lamp and night source positions, the
    # projector's position and unit direction, the ceiling height and the panel size (m).
    openings: list[tuple[tuple[float, float, float], tuple[float, float], tuple[float, float]]] = field(
        default_factory=list)
    lamp_pos: list[tuple[float, float, float]] = field(default_factory=list)
    night_pos: tuple[float, float, float] = (0.0, 0.0, 1.0)
    projector_pose: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None
    height: float = 2.5
    panel: tuple[float, float] = (1.2, 0.3)


def _light(
    world: mujoco.MjsBody,
    name: str,
    kind: mujoco.mjtLightType,
    pos: list[float],
    direction: list[float],
    cutoff: float = 80.0,
    exponent: float = 1.0,
    attenuation: tuple[float, float, float] = (1.0, 0.0, 0.0),
) -> None:
    light = world.add_light(name=name, type=kind, pos=pos, dir=direction, castshadow=False)
    light.cutoff = cutoff
    light.exponent = exponent
    light.attenuation = list(attenuation)
    light.diffuse = [0.0, 0.0, 0.0]
    light.ambient = [0.0, 0.0, 0.0]
    light.specular = [0.05, 0.05, 0.05]


def build_lights(spec: mujoco.MjSpec, data: dict, room: RoomInfo, pal: Palette) -> LightRig:
    """Add all lights and lamp panels of spec ``data``; return their :class:`LightRig`."""
    spec.visual.headlight.active = 1
    spec.visual.headlight.ambient = [0.0, 0.0, 0.0]
    spec.visual.headlight.diffuse = [0.0, 0.0, 0.0]
    spec.visual.headlight.specular = [0.0, 0.0, 0.0]
    world = spec.worldbody
    lx, ly = data["room"]["size"]
    h = data["room"]["height"]
    lights = data["lights"]
    rig = LightRig()
    _light(world, "sun", DIRECTIONAL, [lx / 2, ly / 2, h], [0.3, 0.0, -1.0])
    if room.windows:
        rig.sun_axis = room.windows[0].normal
    for i, w in enumerate(room.windows[:2]):
        nx, ny = w.normal
        pos = [w.centre[0] + nx * 0.05, w.centre[1] + ny * 0.05, w.centre[2] + w.size[1] * 0.3]
        _light(
            world,
            f"win{i}",
            SPOT,
            pos,
            [nx, ny, -0.45],
            cutoff=75.0,
            exponent=2.0,
            attenuation=(1.0, 0.05, 0.02),
        )
        rig.windows.append(f"win{i}")
    rig.sky_mats = [w.sky for w in room.windows]
    rig.openings = [(tuple(map(float, w.centre)), tuple(map(float, w.normal)), tuple(map(float, w.size)))
                    for w in room.windows]
    rig.height = float(h)
    pw, pd = lights["panel"]
    rig.panel = (float(pw), float(pd))
    for i, (x, y) in enumerate(lights["ceiling"]):
        _light(
            world,
            f"ceil{i}",
            SPOT,
            [x, y, h - 0.06],
            [0.0, 0.0, -1.0],
            cutoff=88.0,
            exponent=0.6,
            attenuation=(1.0, 0.0, 0.015),
        )
        mat = pal.surface(f"lamp{i}", np.array([1.0, 0.98, 0.94]), "flat", emission=1.0)
        body = world.add_body(name=f"lamp{i}", pos=[x, y, h - 0.02])
        box(body, (0, 0, 0), (pw + 0.06, pd + 0.06, 0.03), pal.mat("aluminium"))
        box(body, (0, 0, -0.016), (pw, pd, 0.002), mat)
        rig.ceiling.append(f"ceil{i}")
        rig.ceiling_xy.append((x, y))
        rig.panels.append(mat)
    proj = lights["projector"]
    if proj is not None:
        p, t = np.array(proj["pos"]), np.array(proj["target"])
        d = t - p
        _light(
            world,
            "projector",
            SPOT,
            [*map(float, p)],
            [*map(float, d / np.linalg.norm(d))],
            cutoff=18.0,
            exponent=4.0,
        )
        body = world.add_body(name="projector_body", pos=[*map(float, p + [0, 0, 0.08])])
        body.quat = yaw_quat(float(np.arctan2(d[1], d[0])))
        box(body, (0, 0, 0), (0.3, 0.25, 0.1), pal.mat("white"))
        box(body, (0, 0, 0.15), (0.04, 0.04, 0.2), pal.mat("metal"))
        rig.projector = "projector"
        rig.projector_pose = (tuple(map(float, p)), tuple(map(float, d / np.linalg.norm(d))))
    for i, lp in enumerate(lights["lamps"][:2]):
        _light(
            world,
            f"lamp_pt{i}",
            SPOT,
            list(lp),
            [0.0, 0.0, -1.0],
            cutoff=90.0,
            exponent=0.0,
            attenuation=(0.6, 0.4, 0.3),
        )
        rig.lamps.append(f"lamp_pt{i}")
        rig.lamp_pos.append(tuple(map(float, lp)))
    night = lights["night"] or (lights["lamps"][0] if lights["lamps"] else [lx * 0.25, ly * 0.25, 1.0])
    rig.night_pos = tuple(map(float, night))
    _light(
        world,
        "night",
        SPOT,
        list(night),
        [0.0, 0.0, -1.0],
        cutoff=90.0,
        exponent=0.0,
        attenuation=(1.0, 0.25, 0.08),
    )
    return rig


def _near_far(rig: LightRig, centre: tuple[float, float]) -> tuple[set[str], set[str]]:
    d = [np.hypot(x - centre[0], y - centre[1]) for x, y in rig.ceiling_xy]
    order = [rig.ceiling[i] for i in np.argsort(d, kind="stable")]
    half = (len(order) + 1) // 2
    return set(order[:half]), set(order[half:])


def light_state(
    rig: LightRig, v: dict, presets: dict, intensity: float, centre: tuple[float, float]
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Active lights of variant ``v``: ``{name: (diffuse rgb, ambient rgb)}``; absent = off."""
    day = presets["daylight"][v["daylight"]]
    src = presets["sources"]
    b = v["brightness"]
    block = 1.0
    if v["shutters"]:
        block = src["shutter_factor"]
    elif v["curtains"]:
        block = src["curtain_factor"]
    if v["night"]:
        day = presets["daylight"]["none"]
    out: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    out["headlight"] = (np.zeros(3), np.asarray(day["ambient"]) * (0.4 + 0.6 * block) * b)
    if max(day["sun"]) > 0:
        out["sun"] = (np.asarray(day["sun"]) * block * b, np.zeros(3))
        for name in rig.windows:
            out[name] = (np.asarray(day["window"]) * block * b, np.zeros(3))
    near, far = _near_far(rig, centre)
    on = {"all": set(rig.ceiling), "none": set(), "near": near, "far": far}[v["ceiling"]]
    for name in rig.ceiling:
        if name in on and not v["night"]:
            out[name] = (np.full(3, intensity * b), np.full(3, src["ceiling_ambient"] * b))
    if v["projector"] and rig.projector:
        out[rig.projector] = (np.asarray(src["projector"]) * b, np.zeros(3))
    if v["lamps"]:
        for name in rig.lamps:
            out[name] = (np.asarray(src["lamp"]) * b, np.full(3, 0.02 * b))
    if v["night"]:
        out = {
            "headlight": (np.zeros(3), np.asarray(day["ambient"]) * b),
            "night": (np.asarray(src["night"]) * b, np.zeros(3)),
        }
    return out


def sun_direction(rig: LightRig, day: dict) -> np.ndarray:
    """Unit direction the sunlight travels, entering through the first window."""
    nx, ny = rig.sun_axis
    az = np.deg2rad(day["azimuth_deg"]) + np.arctan2(ny, nx)
    el = np.deg2rad(day["elevation_deg"])
    return np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), -np.sin(el)])


def apply_lighting(
    model: mujoco.MjModel,
    rig: LightRig,
    v: dict,
    presets: dict,
    intensity: float,
    centre: tuple[float, float],
) -> int:
    """Set lights and emissive materials of ``model`` for variant ``v``; return the active count."""
    state = light_state(rig, v, presets, intensity, centre)
    for i in range(model.nlight):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_LIGHT, i)
        if name in state:
            model.light_active[i] = 1
            model.light_diffuse[i], model.light_ambient[i] = state[name]
        else:
            model.light_active[i] = 0
    model.vis.headlight.active = 1
    model.vis.headlight.ambient[:] = state["headlight"][1]
    model.vis.headlight.diffuse[:] = 0.0
    model.vis.headlight.specular[:] = 0.0
    day = presets["daylight"]["none" if v["night"] else v["daylight"]]
    sun = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_LIGHT, "sun")
    model.light_dir[sun] = sun_direction(rig, day)
    mat = lambda n: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_MATERIAL, n)  # noqa: E731
    for name, light in zip(rig.panels, rig.ceiling, strict=True):
        model.mat_emission[mat(name)] = 1.0 if light in state else 0.0
        model.mat_rgba[mat(name)] = [1.0, 0.98, 0.94, 1.0] if light in state else [0.75, 0.75, 0.75, 1.0]
    for name in rig.sky_mats:
        model.mat_emission[mat(name)] = day["sky_emission"] * v["brightness"]
        model.mat_rgba[mat(name)] = [*day["sky"], 1.0]
    for name in rig.screen_mats:
        on = v["projector"] and rig.projector is not None
        model.mat_emission[mat(name)] = presets["sources"]["screen_emission"] if on else 0.0
    return len(state)
