"""Applying variants to a compiled model without rebuilding it.

A variant (see ``scenes/variants.yaml``) sets lights (``model.light_active``, diffuse, ambient,
the sun direction), emissive materials (lamp panels, sky, projection screen), and moves bodies
(``model.body_pos`` / ``body_quat``): shutters and drawn curtains, chairs, cabinet door hinge
angles, and the extra clutter that the base hides below the floor. Every application starts from
the base state, so variants never accumulate.

Which variants need a rebuild: those with a non-empty ``ground`` list (ramps, thresholds,
carpets, bumps are colliding geometry): build them with ``build_scene(name, variant=V)``;
:meth:`SceneIndex.apply` raises for them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from sim.world.lighting import MAX_ACTIVE_LIGHTS, LightRig, apply_lighting
from sim.world.room import HIDE_DZ
from sim.world.shapes import axis_quat


def needs_rebuild(variant: dict) -> bool:
    """Whether ``variant`` changes geometry (ground features) and so needs ``build_scene``."""
    return bool(variant["ground"])


@dataclass
class SceneIndex:
    """Base state of everything variants touch, by MuJoCo name.

    ``toggles``: body name -> (shown pos, hidden pos) for shutters and drawn curtains (base: hidden).
    ``chairs``: chair body names in furniture order. ``doors``: (door body, hinge sign). ``extra``:
    extra clutter bodies (base: hidden below the floor).
    """

    lights: LightRig
    presets: dict
    intensity: float
    centre: tuple[float, float]
    toggles: dict[str, tuple[list[float], list[float]]] = field(default_factory=dict)
    chairs: list[str] = field(default_factory=list)
    doors: list[tuple[str, float]] = field(default_factory=list)
    extra: list[str] = field(default_factory=list)
    base_pos: dict[str, np.ndarray] = field(default_factory=dict)
    base_quat: dict[str, np.ndarray] = field(default_factory=dict)

    def record(self, model: mujoco.MjModel) -> None:
        """Remember the compiled base poses of all movable bodies."""
        names = [*self.chairs, *(d for d, _ in self.doors), *self.extra, *self.toggles]
        for n in names:
            i = _body(model, n)
            self.base_pos[n] = model.body_pos[i].copy()
            self.base_quat[n] = model.body_quat[i].copy()

    def apply(self, model: mujoco.MjModel, v: dict) -> int:
        """Set ``model`` to variant ``v`` (validated dict); return the number of active lights."""
        if needs_rebuild(v):
            raise ValueError(
                f"variant {v['name']!r} changes the ground geometry and needs a rebuild: "
                f"use build_scene(name, variant={v['name']!r})"
            )
        n = apply_lighting(model, self.lights, v, self.presets, self.intensity, self.centre)
        if n > MAX_ACTIVE_LIGHTS:
            raise ValueError(
                f"variant {v['name']!r} activates {n} lights; MuJoCo renders at most {MAX_ACTIVE_LIGHTS}"
            )
        for name, (shown, hidden) in self.toggles.items():
            on = v["shutters"] if name.startswith("shutter") else v["curtains"]
            model.body_pos[_body(model, name)] = shown if on else hidden
        for name in [*self.chairs, *self.extra]:
            i = _body(model, name)
            model.body_pos[i] = self.base_pos[name]
            model.body_quat[i] = self.base_quat[name]
        for name in self.extra:
            if not v["clutter"]:
                model.body_pos[_body(model, name)][2] = HIDE_DZ
        moved = v["chairs"]
        if moved is not None:
            count = moved["count"] or len(self.chairs)
            for name in self.chairs[:count]:
                i = _body(model, name)
                model.body_pos[i][:2] = self.base_pos[name][:2] + np.asarray(moved["offset"])
                q = np.zeros(4)
                mujoco.mju_mulQuat(
                    q, np.asarray(axis_quat("z", np.deg2rad(moved["yaw_deg"]))), self.base_quat[name]
                )
                model.body_quat[i] = q
        angle = np.deg2rad(v["cabinets_open_deg"])
        for name, sign in self.doors:
            model.body_quat[_body(model, name)] = axis_quat("z", -sign * angle)
        return n


def _body(model: mujoco.MjModel, name: str) -> int:
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    if i < 0:
        raise KeyError(f"body {name!r} not in the model")
    return i


def toggle_hidden_pos(shown: list[float]) -> list[float]:
    """Hidden position of a toggled body shown at ``shown``: straight below the floor."""
    return [shown[0], shown[1], HIDE_DZ]
