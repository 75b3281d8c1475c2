"""Furniture library, part 1 (home and office): desk with monitor, table, chair, cabinet with hinged
doors, shelf, sofa, bed, TV, plant, rug, floor lamp; plus the registry of all prop types.

Prop frame: origin on the floor at the footprint centre, width along local x, depth along local y,
the front (where one sits, where doors open) towards local -y. ``PROP_PARAMS`` lists every prop
type with its parameters and defaults (sizes are full sizes in metres, ``size = [w, d, h]``);
scene specs may set any of them under ``params``.
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np

from sim.world import props_lab
from sim.world.shapes import X_AXIS_CYL, Y_AXIS_CYL, Palette, PropInfo, box, cyl, sphere

Body = mujoco.MjsBody
Rng = np.random.Generator


def desk(b: Body, p: dict, pal: Palette, rng: Rng) -> PropInfo:
    """Desk with legs or side panels, optional monitors, keyboard, PC tower and chair."""
    w, d, h = p["size"]
    top = pal.mat("laminate")
    box(b, (0, 0, h - 0.015), (w, d, 0.03), top)
    leg = pal.mat("metal")
    for sx in (-1, 1):
        if p["panels"]:
            box(b, (sx * (w / 2 - 0.02), 0, (h - 0.03) / 2), (0.03, d * 0.95, h - 0.03), top)
        else:
            for sy in (-1, 1):
                box(
                    b, (sx * (w / 2 - 0.04), sy * (d / 2 - 0.04), (h - 0.03) / 2), (0.04, 0.04, h - 0.03), leg
                )
    if p["panels"]:
        box(b, (0, d / 2 - 0.04, h * 0.55), (w - 0.06, 0.02, h * 0.45), top)
    n = p["monitors"]
    for i in range(n):
        mx = (i - (n - 1) / 2) * 0.58
        box(b, (mx, d * 0.2, h + 0.01), (0.22, 0.18, 0.02), pal.mat("black"))
        box(b, (mx, d * 0.22, h + 0.14), (0.04, 0.03, 0.26), pal.mat("black"))
        box(b, (mx, d * 0.18, h + 0.33), (0.55, 0.04, 0.34), pal.mat("black"))
        box(
            b,
            (mx, d * 0.18 - 0.021, h + 0.335),
            (0.51, 0.002, 0.3),
            pal.mat("screen_on" if p["screen_on"] else "screen"),
        )
    if p["keyboard"]:
        box(b, (0, -d * 0.15, h + 0.012), (0.45, 0.15, 0.025), pal.mat("dark"))
    if p["pc"]:
        box(b, (w / 2 - 0.2, 0.0, 0.23), (0.2, 0.45, 0.45), pal.mat("dark"))
    spawn = [("chair", (0.0, -d / 2 - 0.2, 0.0), {})] if p["chair"] else []
    return PropInfo((w / 2, d / 2), spawn=spawn)


def table(b: Body, p: dict, pal: Palette, rng: Rng) -> PropInfo:
    """Rectangular or round table (``round``: diameter = width)."""
    w, d, h = p["size"]
    mat = pal.mat(p["material"])
    if p["round"]:
        cyl(b, (0, 0, h - 0.02), w / 2, 0.04, mat)
        cyl(b, (0, 0, (h - 0.04) / 2), 0.04, h - 0.04, pal.mat("metal"))
        cyl(b, (0, 0, 0.015), 0.25, 0.03, pal.mat("metal"))
        return PropInfo((w / 2, w / 2))
    box(b, (0, 0, h - 0.02), (w, d, 0.04), mat)
    for sx in (-1, 1):
        for sy in (-1, 1):
            box(b, (sx * (w / 2 - 0.05), sy * (d / 2 - 0.05), (h - 0.04) / 2), (0.05, 0.05, h - 0.04), mat)
    return PropInfo((w / 2, d / 2))


def chair(b: Body, p: dict, pal: Palette, rng: Rng) -> PropInfo:
    """Office chair (5-star base, column) or four-legged chair; backrest at local -y."""
    s, sh = p["seat"], p["height"]
    fabric = pal.mat(p["material"])
    box(b, (0, 0, sh), (s, s, 0.07), fabric)
    if p["office"]:
        cyl(b, (0, 0, sh / 2), 0.03, sh - 0.08, pal.mat("metal"))
        for k in range(5):
            a = 2 * np.pi * k / 5
            box(
                b,
                (0.15 * np.cos(a), 0.15 * np.sin(a), 0.06),
                (0.32, 0.05, 0.04),
                pal.mat("black"),
                quat=(np.cos(a / 2), 0, 0, np.sin(a / 2)),
            )
            sphere(b, (0.3 * np.cos(a), 0.3 * np.sin(a), 0.03), 0.03, pal.mat("black"))
        box(b, (0, -s / 2 + 0.03, sh + 0.35), (s * 0.9, 0.06, 0.45), fabric)
        for sx in (-1, 1):
            box(b, (sx * (s / 2 + 0.02), 0.0, sh + 0.18), (0.04, s * 0.6, 0.04), pal.mat("black"))
    else:
        leg = pal.mat("wood" if p["material"] != "plastic" else "metal")
        for sx in (-1, 1):
            for sy in (-1, 1):
                box(b, (sx * (s / 2 - 0.03), sy * (s / 2 - 0.03), sh / 2), (0.035, 0.035, sh), leg)
        box(b, (0, -s / 2 + 0.02, sh + 0.25), (s, 0.04, 0.4), fabric)
    return PropInfo((s / 2 + 0.08, s / 2 + 0.08), chair=True)


def cabinet(b: Body, p: dict, pal: Palette, rng: Rng) -> PropInfo:
    """Cabinet carcass with shelves and ``doors`` (1 or 2) on vertical hinges at the front."""
    w, d, h = p["size"]
    mat = pal.mat(p["material"])
    t = 0.02
    box(b, (0, t / 2, h - t / 2), (w, d - t, t), mat)
    box(b, (0, t / 2, 0.05), (w, d - t, 0.1), mat)
    box(b, (0, d / 2 - t / 2, h / 2), (w, t, h), mat)
    for sx in (-1, 1):
        box(b, (sx * (w / 2 - t / 2), t / 2, h / 2), (t, d - t, h), mat)
    inner = pal.mat("dark")
    box(b, (0, d / 2 - t - 0.003, h / 2), (w - 2 * t, 0.004, h - 0.12), inner)
    for k in range(1, p["shelves"] + 1):
        z = 0.1 + k * (h - 0.12) / (p["shelves"] + 1)
        box(b, (0, t, z), (w - 2 * t, d - 2 * t, t), mat)
        for j in range(int(rng.integers(1, 4))):
            box(b, (-w / 3 + j * w / 4, t, z + 0.1), (0.12, d * 0.6, 0.18), pal.mat("paper", j + 1))
    door_mat = pal.mat(p["door_material"])
    n = p["doors"]
    dw = (w - 0.01) / n
    doors = []
    for i in range(n):
        left = i == 0
        hx = -w / 2 if left else w / 2
        sign = 1.0 if left else -1.0
        name = f"{b.name}_door{i}"
        door = b.add_body(name=name, pos=[hx, -d / 2, 0.0])
        cx = sign * dw / 2
        box(door, (cx, -t / 2, h / 2 + 0.05), (dw - 0.004, t, h - 0.11), door_mat)
        box(door, (sign * (dw - 0.06), -t - 0.015, h / 2 + 0.1), (0.02, 0.03, 0.18), pal.mat("metal"))
        doors.append((name, sign))
    return PropInfo((w / 2, d / 2), doors=doors)


def shelf(b: Body, p: dict, pal: Palette, rng: Rng) -> PropInfo:
    """Open shelf with ``boards`` and random boxes/files/books on them (``items``)."""
    w, d, h = p["size"]
    frame = pal.mat(p["material"])
    nb = p["boards"]
    for sx in (-1, 1):
        box(b, (sx * (w / 2 - 0.02), 0, h / 2), (0.04, d, h), frame)
    box(b, (0, d / 2 - 0.01, h / 2), (w, 0.02, h), pal.mat("dark") if p["back"] else frame)
    for k in range(nb):
        z = 0.08 + k * (h - 0.1) / max(nb - 1, 1)
        box(b, (0, 0, z), (w - 0.04, d, 0.025), frame)
        if not p["items"] or k == nb - 1:
            continue
        x = -w / 2 + 0.06
        gap = (h - 0.1) / max(nb - 1, 1)
        while x < w / 2 - 0.12:
            iw = float(rng.uniform(0.08, 0.35 if p["boxes"] else 0.12))
            ih = float(rng.uniform(0.4, 0.85)) * gap
            if x + iw > w / 2 - 0.05:
                break
            role = "cardboard" if p["boxes"] else "paper"
            box(
                b,
                (x + iw / 2, 0.0, z + 0.0125 + ih / 2),
                (iw - 0.01, d * float(rng.uniform(0.6, 0.9)), ih),
                pal.mat(role, int(rng.integers(0, 4))),
            )
            x += iw + float(rng.uniform(0.0, 0.1))
    return PropInfo((w / 2, d / 2))


def sofa(b: Body, p: dict, pal: Palette, rng: Rng) -> PropInfo:
    """Sofa with seat cushions, backrest (local +y) and armrests; ``size = [w, d, h]``."""
    w, d, h = p["size"]
    f = pal.mat(p["material"])
    box(b, (0, 0.05, 0.22), (w, d - 0.1, 0.3), f)
    n = max(1, round(w / 0.7))
    for i in range(n):
        cx = -w / 2 + 0.15 + (i + 0.5) * (w - 0.3) / n
        box(b, (cx, -0.05, 0.42), ((w - 0.3) / n - 0.02, d - 0.3, 0.12), f)
    box(b, (0, d / 2 - 0.1, h / 2 + 0.05), (w, 0.2, h - 0.1), f)
    for sx in (-1, 1):
        box(b, (sx * (w / 2 - 0.08), 0, 0.32), (0.16, d, 0.5), f)
    return PropInfo((w / 2, d / 2))


def bed(b: Body, p: dict, pal: Palette, rng: Rng) -> PropInfo:
    """Bed with frame, mattress, blanket, pillow and headboard at local +y."""
    w, d, h = p["size"]
    box(b, (0, 0, 0.15), (w, d, 0.3), pal.mat("wood"))
    box(b, (0, 0, 0.38), (w - 0.06, d - 0.06, 0.16), pal.mat("white"))
    box(b, (0, -0.2, 0.47), (w - 0.04, d - 0.5, 0.04), pal.mat("sheet"))
    box(b, (0, d / 2 - 0.25, 0.5), (w * 0.7, 0.35, 0.1), pal.mat("white"))
    box(b, (0, d / 2 - 0.03, 0.55), (w, 0.06, 1.1), pal.mat("wood"))
    return PropInfo((w / 2, d / 2))


def tv(b: Body, p: dict, pal: Palette, rng: Rng) -> PropInfo:
    """TV on a low sideboard; ``size = [w, h]`` of the screen."""
    w, h = p["size"]
    box(b, (0, 0, 0.25), (w + 0.4, 0.42, 0.5), pal.mat("wood"))
    box(b, (0, 0.05, 0.52), (0.3, 0.2, 0.04), pal.mat("black"))
    box(b, (0, 0.08, 0.55 + h / 2), (w, 0.05, h), pal.mat("black"))
    box(b, (0, 0.054, 0.55 + h / 2), (w - 0.04, 0.002, h - 0.04), pal.mat("screen"))
    return PropInfo(((w + 0.4) / 2, 0.21))


def plant(b: Body, p: dict, pal: Palette, rng: Rng) -> PropInfo:
    """Potted plant of total ``height``: pot, stem and a few foliage ellipsoids."""
    hgt = p["height"]
    pot = 0.18 + 0.1 * hgt
    cyl(b, (0, 0, pot * 0.6), pot * 0.5, pot * 1.2, pal.mat("pot"))
    cyl(b, (0, 0, hgt * 0.5), 0.015, hgt * 0.6, pal.mat("wood"))
    for k in range(4):
        a = rng.uniform(0, 2 * np.pi)
        r = hgt * 0.12
        sphere(
            b,
            (r * np.cos(a), r * np.sin(a), hgt * (0.65 + 0.1 * k)),
            hgt * 0.22,
            pal.mat("leaf", k % 2),
            scale=(1.0, 1.0, 0.8),
        )
    return PropInfo((pot * 0.6, pot * 0.6))


def rug(b: Body, p: dict, pal: Palette, rng: Rng) -> PropInfo:
    """Flat rug (drivable, no footprint); ``size = [w, d]``. Its geoms are named ``<body>/floor*``,
    so the robot counts them as ground (driving onto its 6 mm edge is no collision)."""
    w, d = p["size"]
    box(b, (0, 0, 0.003), (w, d, 0.006), pal.mat("rug"), name=f"{b.name}/floor")
    box(b, (0, 0, 0.0065), (w - 0.3, d - 0.3, 0.001), pal.mat("rug", 1), name=f"{b.name}/floor-inner")
    return PropInfo(None)


def floor_lamp(b: Body, p: dict, pal: Palette, rng: Rng) -> PropInfo:
    """Floor lamp with base, pole and shade of total ``height``."""
    hgt = p["height"]
    cyl(b, (0, 0, 0.015), 0.16, 0.03, pal.mat("black"))
    cyl(b, (0, 0, hgt / 2), 0.012, hgt, pal.mat("metal"))
    cyl(b, (0, 0, hgt), 0.2, 0.25, pal.mat("white"))
    return PropInfo((0.17, 0.17))


def radiator(b: Body, p: dict, pal: Palette, rng: Rng) -> PropInfo:
    """Wall radiator (ribbed panel) of ``size = [w, h]``, back at local +y."""
    w, h = p["size"]
    n = int(w / 0.06)
    for i in range(n):
        box(b, (-w / 2 + (i + 0.5) * w / n, 0, 0.15 + h / 2), (w / n * 0.7, 0.08, h), pal.mat("white"))
    cyl(b, (0, 0, 0.12), 0.015, w, pal.mat("white"), quat=X_AXIS_CYL)
    return PropInfo((w / 2, 0.05))


def stool(b: Body, p: dict, pal: Palette, rng: Rng) -> PropInfo:
    """Lab stool: round seat on a column with a foot ring (moved by the chairs variant)."""
    hgt = p["height"]
    cyl(b, (0, 0, hgt), 0.18, 0.06, pal.mat("black"))
    cyl(b, (0, 0, hgt / 2), 0.025, hgt, pal.mat("metal"))
    cyl(b, (0, 0, 0.02), 0.25, 0.04, pal.mat("metal"))
    cyl(b, (0, 0, 0.3), 0.02, 0.4, pal.mat("metal"), quat=Y_AXIS_CYL)
    return PropInfo((0.25, 0.25), chair=True)


PropFn = Callable[[Body, dict, Palette, Rng], PropInfo]
PROPS: dict[str, tuple[PropFn, dict]] = {
    "desk": (
        desk,
        {
            "size": [1.4, 0.75, 0.74],
            "monitors": 1,
            "keyboard": True,
            "pc": True,
            "chair": False,
            "panels": False,
            "screen_on": False,
        },
    ),
    "table": (table, {"size": [1.2, 0.8, 0.74], "round": False, "material": "wood"}),
    "chair": (chair, {"seat": 0.46, "height": 0.47, "office": True, "material": "fabric"}),
    "cabinet": (
        cabinet,
        {
            "size": [0.8, 0.45, 1.1],
            "doors": 2,
            "shelves": 2,
            "material": "laminate",
            "door_material": "laminate",
        },
    ),
    "shelf": (
        shelf,
        {
            "size": [1.0, 0.4, 1.9],
            "boards": 5,
            "items": True,
            "boxes": False,
            "back": True,
            "material": "wood_light",
        },
    ),
    "sofa": (sofa, {"size": [2.0, 0.9, 0.85], "material": "fabric"}),
    "bed": (bed, {"size": [1.6, 2.0, 0.5]}),
    "tv": (tv, {"size": [1.2, 0.7]}),
    "plant": (plant, {"height": 1.0}),
    "rug": (rug, {"size": [2.0, 1.4]}),
    "floor_lamp": (floor_lamp, {"height": 1.6}),
    "radiator": (radiator, {"size": [1.0, 0.6]}),
    "stool": (stool, {"height": 0.6}),
    **props_lab.PROPS,
}
PROP_PARAMS: dict[str, dict] = {k: v[1] for k, v in PROPS.items()}
MATERIAL_ROLES = (
    "wood",
    "wood_light",
    "laminate",
    "metal",
    "aluminium",
    "fabric",
    "fabric2",
    "plastic",
    "dark",
    "white",
    "equipment",
)


def build_prop(kind: str, body: Body, params: dict, pal: Palette, rng: Rng) -> PropInfo:
    """Build prop ``kind`` with (validated) ``params`` into ``body``; return its :class:`PropInfo`."""
    for key in ("material", "door_material"):
        if key in params and params[key] not in MATERIAL_ROLES:
            raise ValueError(
                f"{body.name}: params.{key}: expected one of {', '.join(MATERIAL_ROLES)}, got {params[key]!r}"
            )
    return PROPS[kind][0](body, params, pal, rng)
