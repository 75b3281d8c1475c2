"""Furniture library, part 2 (labs, walls, clutter): lab table with equipment, instrument rack,
robot arm, gantry frame, whiteboard, projection screen, stacked crates and small clutter items.

Same prop-frame convention as :mod:`sim.world.props` (front towards local -y). Wall-mounted props
(whiteboard, projection screen) have their back at local +y: place them with the back on a wall.
"""

from __future__ import annotations

import mujoco
import numpy as np

from sim.world.shapes import X_AXIS_CYL, Y_AXIS_CYL, Palette, PropInfo, box, cyl, sphere

Body = mujoco.MjsBody
Rng = np.random.Generator


def _instrument(
    b: Body, pos: tuple[float, float, float], size: tuple[float, float, float], pal: Palette, rng: Rng
) -> None:
    """A bench instrument: housing, front panel with a display and knobs (front at -y)."""
    x, y, z = pos
    w, d, h = size
    box(b, (x, y, z + h / 2), size, pal.mat("equipment", int(rng.integers(0, 3))))
    box(
        b,
        (x - w * 0.2, y - d / 2 - 0.003, z + h * 0.6),
        (w * 0.45, 0.006, h * 0.5),
        pal.mat("screen_on" if rng.random() < 0.5 else "screen"),
    )
    for k in range(3):
        cyl(
            b,
            (x + w * (0.15 + 0.1 * k), y - d / 2 - 0.01, z + h * 0.4),
            0.015,
            0.02,
            pal.mat("black"),
            quat=Y_AXIS_CYL,
        )


def lab_table(b: Body, p: dict, pal: Palette, rng: Rng) -> PropInfo:
    """Heavy lab table (steel frame, thick top, lower shelf) with ``equipment`` instruments on top."""
    w, d, h = p["size"]
    box(b, (0, 0, h - 0.025), (w, d, 0.05), pal.mat("laminate"))
    frame = pal.mat("metal")
    for sx in (-1, 1):
        for sy in (-1, 1):
            box(b, (sx * (w / 2 - 0.04), sy * (d / 2 - 0.04), (h - 0.05) / 2), (0.05, 0.05, h - 0.05), frame)
    box(b, (0, 0, 0.2), (w - 0.1, d - 0.1, 0.03), frame)
    n = p["equipment"]
    for i in range(n):
        cx = -w / 2 + (i + 0.5) * w / max(n, 1)
        size = (float(rng.uniform(0.25, 0.45)), float(rng.uniform(0.25, 0.4)), float(rng.uniform(0.12, 0.35)))
        _instrument(b, (cx, d * 0.1, h), size, pal, rng)
    if p["lower_boxes"]:
        box(b, (-w / 4, 0, 0.35), (0.4, 0.35, 0.27), pal.mat("cardboard"))
    return PropInfo((w / 2, d / 2))


def rack(b: Body, p: dict, pal: Palette, rng: Rng) -> PropInfo:
    """19-inch instrument rack of ``size`` with stacked instruments and a dark frame."""
    w, d, h = p["size"]
    frame = pal.mat("dark")
    for sx in (-1, 1):
        box(b, (sx * (w / 2 - 0.02), 0, h / 2), (0.04, d, h), frame)
    box(b, (0, 0, h - 0.02), (w, d, 0.04), frame)
    box(b, (0, d / 2 - 0.01, h / 2), (w, 0.02, h), frame)
    z = 0.05
    while z < h - 0.3:
        ih = float(rng.uniform(0.12, 0.3))
        _instrument(b, (0, 0.0, z), (w - 0.08, d - 0.06, ih - 0.01), pal, rng)
        z += ih
    return PropInfo((w / 2, d / 2))


def robot_arm(b: Body, p: dict, pal: Palette, rng: Rng) -> PropInfo:
    """Industrial robot arm on a pedestal: base, two links and a gripper (``height`` of the pedestal)."""
    hp = p["height"]
    accent = pal.mat("accent")
    box(b, (0, 0, hp / 2), (0.5, 0.5, hp), pal.mat("metal"))
    cyl(b, (0, 0, hp + 0.1), 0.14, 0.2, accent)
    b.add_geom(
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[0, 0, hp + 0.2, 0.25, 0, hp + 0.75],
        size=[0.07, 0, 0],
        material=accent,
    )
    b.add_geom(
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[0.25, 0, hp + 0.75, 0.6, 0, hp + 0.55],
        size=[0.055, 0, 0],
        material=accent,
    )
    box(b, (0.65, 0, hp + 0.48), (0.08, 0.12, 0.12), pal.mat("black"))
    return PropInfo((0.35, 0.3))


def gantry(b: Body, p: dict, pal: Palette, rng: Rng) -> PropInfo:
    """Gantry frame of ``size`` (four aluminium posts, top beams, a moving bridge and a carriage).

    The footprint covers the posts and the two floor rails along ``d`` (12 cm wide, 8-12 cm
    above the floor: the robot cannot pass them); the inside of the frame is free (the capture
    area).
    """
    w, d, h = p["size"]
    alu = pal.mat("aluminium")
    s = 0.08
    for sx in (-1, 1):
        for sy in (-1, 1):
            box(b, (sx * w / 2, sy * d / 2, h / 2), (s, s, h), alu)
        box(b, (sx * w / 2, 0, h), (s, d + s, s), alu)
    box(b, (0, 0.0, h - 0.1), (w, 0.12, 0.1), alu)
    box(b, (0.2, 0.0, h - 0.25), (0.2, 0.2, 0.2), pal.mat("dark"))
    box(b, (0.2, 0.0, h * 0.55), (0.04, 0.04, h * 0.8), alu)
    for sx in (-1, 1):
        box(b, (sx * w / 2, 0, 0.1), (0.12, d, 0.04), pal.mat("accent"))
        cyl(b, (sx * w / 2, 0, h + 0.08), 0.02, d, pal.mat("black"), quat=Y_AXIS_CYL)
    return PropInfo(None, posts=[(sx * w / 2, sy * d / 2, s) for sx in (-1, 1) for sy in (-1, 1)],
                    bars=[(sx * w / 2, 0.0, 0.06, d / 2) for sx in (-1, 1)])


def whiteboard(b: Body, p: dict, pal: Palette, rng: Rng) -> PropInfo:
    """Wall whiteboard of ``size = [w, h]`` with frame, tray and a few coloured strokes."""
    w, h = p["size"]
    z0 = p["bottom"]
    box(b, (0, 0, z0 + h / 2), (w + 0.04, 0.03, h + 0.04), pal.mat("aluminium"))
    box(b, (0, -0.016, z0 + h / 2), (w, 0.002, h), pal.mat("white"))
    box(b, (0, -0.04, z0 - 0.01), (w * 0.8, 0.06, 0.02), pal.mat("aluminium"))
    for k in range(int(rng.integers(2, 6))):
        x, z = float(rng.uniform(-w / 2.6, w / 2.6)), float(rng.uniform(0.15, h - 0.15))
        box(
            b, (x, -0.018, z0 + z), (float(rng.uniform(0.15, 0.5)), 0.001, 0.015), pal.mat("paper", k % 3 + 1)
        )
    return PropInfo((w / 2, 0.05))


def projection_screen(b: Body, p: dict, pal: Palette, rng: Rng) -> PropInfo:
    """Pull-down projection screen of ``size = [w, h]`` with a roller case; its cloth material is
    ``cloth_<body>`` (the projector variant raises its emission)."""
    w, h = p["size"]
    top = p["top"]
    cyl(b, (0, 0, top), 0.05, w + 0.1, pal.mat("white"), quat=X_AXIS_CYL)
    cloth = pal.surface(f"cloth_{b.name}", np.array([0.92, 0.93, 0.95]), "flat")
    box(b, (0, -0.01, top - h / 2 - 0.05), (w, 0.004, h), cloth)
    box(b, (0, -0.01, top - h - 0.06), (w, 0.02, 0.02), pal.mat("black"))
    return PropInfo((w / 2, 0.06))


def crates(b: Body, p: dict, pal: Palette, rng: Rng) -> PropInfo:
    """A stack of ``count`` cardboard boxes/crates on a ``size = [w, d]`` pallet area."""
    w, d = p["size"]
    z = 0.0
    for i in range(p["count"]):
        bw, bd = w * float(rng.uniform(0.7, 1.0)), d * float(rng.uniform(0.7, 1.0))
        bh = float(rng.uniform(0.2, 0.45))
        box(
            b,
            (float(rng.uniform(-0.04, 0.04)), float(rng.uniform(-0.04, 0.04)), z + bh / 2),
            (bw, bd, bh),
            pal.mat("cardboard", i % 2),
        )
        z += bh
    return PropInfo((w / 2, d / 2))


def clutter_item(kind: str, b: Body, pal: Palette, rng: Rng) -> PropInfo:
    """A small random object of ``kind`` (box, bin, bag, ball, bottle, crate) for procedural clutter."""
    s = float(rng.uniform(0.7, 1.3))
    if kind == "box":
        w, d, h = 0.3 * s, 0.25 * s, 0.22 * s
        box(b, (0, 0, h / 2), (w, d, h), pal.mat("cardboard", int(rng.integers(0, 2))))
        return PropInfo((w / 2, d / 2))
    if kind == "crate":
        w, h = 0.45 * s, 0.3 * s
        box(b, (0, 0, h / 2), (w, w * 0.7, h), pal.mat("plastic", int(rng.integers(0, 4))))
        return PropInfo((w / 2, w * 0.35))
    if kind == "bin":
        cyl(b, (0, 0, 0.2 * s), 0.15 * s, 0.4 * s, pal.mat("plastic", int(rng.integers(0, 4))))
        return PropInfo((0.15 * s, 0.15 * s))
    if kind == "bag":
        sphere(
            b, (0, 0, 0.15 * s), 0.2 * s, pal.mat("fabric2", int(rng.integers(0, 3))), scale=(1.0, 0.6, 0.8)
        )
        return PropInfo((0.2 * s, 0.12 * s))
    if kind == "ball":
        sphere(b, (0, 0, 0.12 * s), 0.12 * s, pal.mat("accent", int(rng.integers(0, 3))))
        return PropInfo((0.12 * s, 0.12 * s))
    if kind == "bottle":
        cyl(b, (0, 0, 0.12 * s), 0.04 * s, 0.24 * s, pal.mat("plastic", int(rng.integers(0, 4))))
        cyl(b, (0, 0, 0.27 * s), 0.015 * s, 0.06 * s, pal.mat("white"))
        return PropInfo((0.05, 0.05))
    raise ValueError(f"unknown clutter type {kind!r}")


PROPS = {
    "lab_table": (lab_table, {"size": [1.6, 0.8, 0.9], "equipment": 2, "lower_boxes": True}),
    "rack": (rack, {"size": [0.6, 0.6, 1.7]}),
    "robot_arm": (robot_arm, {"height": 0.8}),
    "gantry": (gantry, {"size": [2.4, 3.2, 2.2]}),
    "whiteboard": (whiteboard, {"size": [1.8, 1.2], "bottom": 0.9}),
    "projection_screen": (projection_screen, {"size": [2.0, 1.5], "top": 2.5}),
    "crates": (crates, {"size": [0.6, 0.5], "count": 3}),
}
