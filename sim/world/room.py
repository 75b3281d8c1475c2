"""Room shell: floor, ceiling, four walls with door and window openings, doors, windows with frames,
an emissive sky outside each window (daylight), roller shutters and curtains. (Ground features
are built by :func:`sim.world.ground.add_ground_feature`, see :mod:`sim.world.builder`.)

Room frame: the floor spans [0, Lx] x [0, Ly] with its top at z = 0; walls stand outside that
rectangle. A wall opening's ``offset`` is the distance of its centre along the wall from the wall's
start corner (south/north walls run along +x from x = 0, west/east walls along +y from y = 0).
Toggled geometry (shutters, drawn curtains) lives in own bodies that variants move (``body_pos``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from sim.world.shapes import Palette, axis_quat, box, cyl

WALL_T = 0.12
HIDE_DZ = -60.0  # hidden toggles sit this far below the floor


@dataclass
class WindowInfo:
    """A built window: centre of the opening on the inner wall face, inward normal, size,
    its sky material and the names of its shutter and drawn-curtain bodies."""

    centre: tuple[float, float, float]
    normal: tuple[float, float]
    size: tuple[float, float]
    sky: str
    shutter: str
    curtain: str


@dataclass
class RoomInfo:
    """What variants need from the room shell."""

    windows: list[WindowInfo] = field(default_factory=list)
    toggles: dict[str, tuple[list[float], list[float]]] = field(
        default_factory=dict
    )  # name -> (shown, hidden)


def _wall_frame(wall: str, lx: float, ly: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """(origin, along-wall unit u, inward normal n, length) of ``wall``."""
    table = {
        "south": ((0, 0), (1, 0), (0, 1), lx),
        "north": ((0, ly), (1, 0), (0, -1), lx),
        "west": ((0, 0), (0, 1), (1, 0), ly),
        "east": ((lx, 0), (0, 1), (-1, 0), ly),
    }
    o, u, n, length = table[wall]
    return np.array(o, float), np.array(u, float), np.array(n, float), float(length)


def _panel(
    body: mujoco.MjsBody,
    o: np.ndarray,
    u: np.ndarray,
    n: np.ndarray,
    u0: float,
    u1: float,
    z0: float,
    z1: float,
    depth: float,
    t: float,
    mat: str,
) -> None:
    """Box spanning [u0, u1] along the wall, [z0, z1] in height, centred ``depth`` along n."""
    if u1 - u0 < 1e-4 or z1 - z0 < 1e-4:
        return
    c = o + u * (u0 + u1) / 2 + n * depth
    along_x = abs(u[0]) > 0.5
    size = (u1 - u0, t, z1 - z0) if along_x else (t, u1 - u0, z1 - z0)
    box(body, (c[0], c[1], (z0 + z1) / 2), size, mat)


def build_room(spec: mujoco.MjSpec, data: dict, pal: Palette, rng: np.random.Generator) -> RoomInfo:
    """Add the room shell of spec ``data`` to ``spec.worldbody``; return the :class:`RoomInfo`."""
    room = data["room"]
    lx, ly = room["size"]
    h = room["height"]
    world = spec.worldbody
    mats = {}
    for part in ("wall", "floor", "ceiling"):
        s = room[part]
        rgb = np.clip(np.array(s["color"]) + rng.normal(0, 0.02, 3), 0, 1)
        rgb2 = None if s["color2"] is None else np.array(s["color2"])
        mats[part] = pal.surface(f"{part}_mat", rgb, s["texture"], rgb2, tuple(s["repeat"]), s["reflectance"])
    box(world, (lx / 2, ly / 2, -0.05), (lx + 2 * WALL_T, ly + 2 * WALL_T, 0.1), mats["floor"], name="floor")
    box(world, (lx / 2, ly / 2, h + 0.05), (lx + 2 * WALL_T, ly + 2 * WALL_T, 0.1), mats["ceiling"])
    skirting = pal.mat("dark")
    openings: dict[str, list[tuple[float, float, float, float, str, dict]]] = {
        w: [] for w in ("south", "north", "west", "east")
    }
    for d in data["doors"]:
        openings[d["wall"]].append(
            (d["offset"] - d["width"] / 2, d["offset"] + d["width"] / 2, 0.0, d["height"], "door", d)
        )
    for w in data["windows"]:
        openings[w["wall"]].append(
            (
                w["offset"] - w["width"] / 2,
                w["offset"] + w["width"] / 2,
                w["sill"],
                w["sill"] + w["height"],
                "window",
                w,
            )
        )
    info = RoomInfo()
    for wall, ops in openings.items():
        o, u, n, length = _wall_frame(wall, lx, ly)
        ops.sort(key=lambda op: op[0])
        cursor = -WALL_T
        for u0, u1, z0, z1, kind, item in ops:
            if u0 < cursor + 1e-6 or u1 > length - 0.05 or z1 > h - 0.05:
                raise ValueError(
                    f"{data['name']}: {kind} at {wall} wall offset {item['offset']} overlaps "
                    f"another opening or leaves the wall (length {length:.2f} m, height {h} m)"
                )
            _panel(world, o, u, n, cursor, u0, 0.0, h, -WALL_T / 2, WALL_T, mats["wall"])
            _panel(world, o, u, n, u0, u1, 0.0, z0, -WALL_T / 2, WALL_T, mats["wall"])
            _panel(world, o, u, n, u0, u1, z1, h, -WALL_T / 2, WALL_T, mats["wall"])
            _panel(
                world,
                o,
                u,
                n,
                cursor + WALL_T if cursor < 0 else cursor,
                u0,
                0.0,
                0.08,
                0.005,
                0.01,
                skirting,
            )
            if kind == "door":
                _door(world, o, u, n, u0, u1, z1, item, pal)
            else:
                info.windows.append(
                    _window(spec, o, u, n, u0, u1, z0, z1, item, pal, len(info.windows), info)
                )
            cursor = u1
        _panel(world, o, u, n, cursor, length + WALL_T, 0.0, h, -WALL_T / 2, WALL_T, mats["wall"])
        _panel(world, o, u, n, max(cursor, 0.0), length, 0.0, 0.08, 0.005, 0.01, skirting)
    return info


def _door(
    world: mujoco.MjsBody,
    o: np.ndarray,
    u: np.ndarray,
    n: np.ndarray,
    u0: float,
    u1: float,
    z1: float,
    item: dict,
    pal: Palette,
) -> None:
    """Closed door leaf with handle and frame in the opening [u0, u1] x [0, z1]."""
    leaf = pal.colour(item["color"], "gradient")
    _panel(world, o, u, n, u0, u1, 0.0, z1, -WALL_T / 2, 0.04, leaf)
    frame = pal.mat("white")
    _panel(world, o, u, n, u0 - 0.06, u0, 0.0, z1 + 0.06, 0.01, 0.02, frame)
    _panel(world, o, u, n, u1, u1 + 0.06, 0.0, z1 + 0.06, 0.01, 0.02, frame)
    _panel(world, o, u, n, u0, u1, z1, z1 + 0.06, 0.01, 0.02, frame)
    hp = o + u * (u1 - 0.1) + n * (-WALL_T / 2 + 0.04)
    box(
        world,
        (hp[0], hp[1], 1.0),
        (0.12, 0.12, 0.03) if abs(u[0]) > 0.5 else (0.12, 0.12, 0.03),
        pal.mat("metal"),
    )


def _window(
    spec: mujoco.MjSpec,
    o: np.ndarray,
    u: np.ndarray,
    n: np.ndarray,
    u0: float,
    u1: float,
    z0: float,
    z1: float,
    item: dict,
    pal: Palette,
    i: int,
    info: RoomInfo,
) -> WindowInfo:
    """Window frame, sill, sky, shutter and curtains in opening [u0, u1] x [z0, z1]."""
    world = spec.worldbody
    frame = pal.mat("white")
    for a, b in ((u0, u0 + 0.05), (u1 - 0.05, u1)):
        _panel(world, o, u, n, a, b, z0, z1, -WALL_T / 2, 0.06, frame)
    _panel(world, o, u, n, u0, u1, z0, z0 + 0.05, -WALL_T / 2, 0.06, frame)
    _panel(world, o, u, n, u0, u1, z1 - 0.05, z1, -WALL_T / 2, 0.06, frame)
    um = (u0 + u1) / 2
    _panel(world, o, u, n, um - 0.025, um + 0.025, z0, z1, -WALL_T / 2, 0.05, frame)
    _panel(world, o, u, n, u0 - 0.05, u1 + 0.05, z0 - 0.03, z0, 0.05, 0.1, frame)
    sky = pal.surface(
        f"sky{i}", np.array([0.75, 0.82, 0.92]), "gradient", np.array([0.95, 0.97, 1.0]), emission=1.0
    )
    _panel(world, o, u, n, u0 - 0.4, u1 + 0.4, z0 - 0.4, z1 + 0.6, -WALL_T - 0.8, 0.05, sky)
    # ground outside (a lawn / courtyard strip seen through the window)
    _panel(world, o, u, n, u0 - 0.4, u1 + 0.4, z0 - 0.4, z0 - 0.1, -WALL_T - 0.6, 0.4, pal.mat("leaf", 1))
    c = o + u * um
    yaw = float(np.arctan2(u[1], u[0]))
    shutter = world.add_body(name=f"shutter{i}", pos=[*(c - n * (WALL_T + 0.04)), z0 + (z1 - z0) / 2])
    shutter.quat = axis_quat("z", yaw)
    slat = pal.mat("metal", 1)
    nslat = max(2, int((z1 - z0) / 0.08))
    for k in range(nslat):
        box(
            shutter,
            (0, 0, -(z1 - z0) / 2 + (k + 0.5) * (z1 - z0) / nslat),
            (u1 - u0 + 0.1, 0.02, (z1 - z0) / nslat * 0.9),
            slat,
        )
    shown = [*map(float, shutter.pos)]
    info.toggles[f"shutter{i}"] = (shown, [shown[0], shown[1], shown[2] + (z1 - z0) + 0.3])
    cloth = pal.colour(item["curtain_color"], "flat") if item["curtain_color"] else pal.mat("fabric2")
    ctop = z1 + 0.12
    curtain = world.add_body(name=f"curtain{i}", pos=[*(c + n * 0.1), (z0 - 0.1 + ctop) / 2])
    curtain.quat = axis_quat("z", yaw)
    box(curtain, (0, 0, 0), (u1 - u0 + 0.2, 0.02, ctop - z0 + 0.1), cloth)
    shown = [*map(float, curtain.pos)]
    info.toggles[f"curtain{i}"] = (shown, [shown[0], shown[1], HIDE_DZ])
    for uu in (u0 - 0.1, u1 + 0.1):
        _panel(world, o, u, n, uu - 0.1, uu + 0.1, z0 - 0.1, ctop, 0.1, 0.05, cloth)
    rod = o + u * um + n * 0.12
    cyl(
        world,
        (rod[0], rod[1], ctop + 0.03),
        0.012,
        u1 - u0 + 0.6,
        pal.mat("metal"),
        quat=axis_quat("y" if abs(u[0]) > 0.5 else "x", np.pi / 2),
    )
    cz = (z0 + z1) / 2
    centre = (float(c[0]), float(c[1]), cz)
    return WindowInfo(
        centre, (float(n[0]), float(n[1])), (u1 - u0, z1 - z0), sky, f"shutter{i}", f"curtain{i}"
    )

