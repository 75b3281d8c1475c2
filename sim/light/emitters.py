"""Physical light sources of a scene variant, for the bake.

Radiometric scale (linear, arbitrary but fixed units; a white wall in a normally lit room has a
radiance of roughly 0.1-1): a ceiling panel that is on emits :data:`PANEL_RADIANCE` times the
scene's ``lights.intensity`` (Lambertian, downwards); a window opening shows the sky,
:data:`SKY_RADIANCE` times the preset's ``sky`` colour and ``sky_emission``; the sun delivers
:data:`SUN_IRRADIANCE` times the preset's ``sun`` colour (irradiance at normal incidence) along
:func:`sim.world.lighting.sun_direction`; lamps, the night source and the projector are point
sources of intensity ``scale * rgb`` (per steradian) in a cone (half angle, axis). Every value
also scales by the variant's ``brightness``. Shutters and curtains are geometry: they block what
they block (no leak factors). Which sources are on follows
:func:`sim.world.lighting.light_state`, the same rules as the classic lights.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sim.world.lighting import LightRig, light_state, sun_direction

PANEL_RADIANCE = 12.0
SKY_RADIANCE = 2.5
SUN_IRRADIANCE = 30.0
LAMP_INTENSITY = 1.2
LAMP_CONE_DEG = 75.0
NIGHT_INTENSITY = 0.5
PROJECTOR_INTENSITY = 40.0
PROJECTOR_CONE_DEG = 16.0
PANEL_DROP = 0.039  # m: emitting face of a panel below the ceiling (sim.world.lighting panels)


@dataclass(frozen=True)
class AreaLight:
    """One-sided Lambertian rectangle ``corner + a e1 + b e2`` (a, b in [0, 1]) emitting radiance
    ``radiance`` (rgb) towards ``normal``; ``name`` is the source (``ceil0``, ``window0``)."""

    name: str
    corner: tuple[float, float, float]
    e1: tuple[float, float, float]
    e2: tuple[float, float, float]
    normal: tuple[float, float, float]
    radiance: tuple[float, float, float]


@dataclass(frozen=True)
class PointLight:
    """Point source at ``pos`` of intensity ``intensity`` (rgb per sr) inside a cone of half angle
    ``cone_deg`` about ``axis`` (smooth edge over the outer 20 % of the angle)."""

    name: str
    pos: tuple[float, float, float]
    intensity: tuple[float, float, float]
    axis: tuple[float, float, float]
    cone_deg: float


@dataclass(frozen=True)
class Sun:
    """Parallel light travelling along ``direction`` with irradiance ``irradiance`` (rgb)."""

    direction: tuple[float, float, float]
    irradiance: tuple[float, float, float]


@dataclass
class Emitters:
    """All sources of one variant, plus the radiance shown on emissive materials (lamp panels
    that are on, the sky behind the windows): ``surfaces`` maps material name -> rgb radiance."""

    areas: list[AreaLight] = field(default_factory=list)
    points: list[PointLight] = field(default_factory=list)
    sun: Sun | None = None
    surfaces: dict[str, tuple[float, float, float]] = field(default_factory=dict)

    def empty(self) -> bool:
        return not (self.areas or self.points or self.sun)


def _t(x: np.ndarray) -> tuple[float, float, float]:
    return tuple(float(v) for v in np.asarray(x, dtype=np.float64))  # type: ignore[return-value]


def variant_emitters(rig: LightRig, v: dict, presets: dict, intensity: float,
                     centre: tuple[float, float]) -> Emitters:
    """The sources of variant ``v`` (a validated variant mapping) for the scene of ``rig``.

    Raises ValueError when the variant has no source at all (its baked image would be black)."""
    state = light_state(rig, v, presets, intensity, centre)
    b = float(v["brightness"])
    day = presets["daylight"]["none" if v["night"] else v["daylight"]]
    src = presets["sources"]
    out = Emitters()
    pw, pd = rig.panel
    z = rig.height - PANEL_DROP
    for name, (x, y), mat in zip(rig.ceiling, rig.ceiling_xy, rig.panels, strict=True):
        if name in state:
            rad = np.full(3, PANEL_RADIANCE * intensity * b) * np.array([1.0, 0.98, 0.94])
            out.areas.append(AreaLight(name, (x - pw / 2, y - pd / 2, z), (pw, 0.0, 0.0), (0.0, pd, 0.0),
                                       (0.0, 0.0, -1.0), _t(rad)))
            out.surfaces[mat] = _t(rad)
    sky = np.asarray(day["sky"], dtype=np.float64) * float(day["sky_emission"]) * SKY_RADIANCE * b
    if sky.max() > 0:
        for i, ((cx, cy, cz), (nx, ny), (w, h)) in enumerate(rig.openings):
            u = np.array([-ny, nx, 0.0])
            corner = np.array([cx, cy, cz]) - u * w / 2 - np.array([0.0, 0.0, h / 2])
            out.areas.append(AreaLight(f"window{i}", _t(corner), _t(u * w), (0.0, 0.0, float(h)),
                                       (float(nx), float(ny), 0.0), _t(sky)))
        for mat in rig.sky_mats:
            out.surfaces[mat] = _t(sky)
    sun = np.asarray(day["sun"], dtype=np.float64) * SUN_IRRADIANCE * b
    if sun.max() > 0 and rig.openings:
        out.sun = Sun(_t(sun_direction(rig, day)), _t(sun))
    down = (0.0, 0.0, -1.0)
    if rig.projector is not None and rig.projector in state and rig.projector_pose is not None:
        pos, axis = rig.projector_pose
        power = _t(np.asarray(src["projector"]) * PROJECTOR_INTENSITY * b)
        out.points.append(PointLight("projector", pos, power, axis, PROJECTOR_CONE_DEG))
    for name, pos in zip(rig.lamps, rig.lamp_pos, strict=True):
        if name in state:
            out.points.append(PointLight(name, pos, _t(np.asarray(src["lamp"]) * LAMP_INTENSITY * b), down,
                                         LAMP_CONE_DEG))
    if "night" in state:
        power = _t(np.asarray(src["night"]) * NIGHT_INTENSITY * b)
        out.points.append(PointLight("night", rig.night_pos, power, down, 90.0))
    if out.empty():
        raise ValueError(
            f"variant {v.get('name', '?')!r} has no light source (ceiling lights, daylight, lamps, projector "
            "and night source all off): its baked image would be black"
        )
    return out
