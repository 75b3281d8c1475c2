"""Geometry building blocks for props and rooms: seeded material palette and primitive geoms.

Sizes passed to the helpers are full sizes in metres (MuJoCo wants half sizes; the helpers halve).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

# Base colours (RGB in [0, 1]) per material role; the seed picks one candidate and jitters it.
ROLE_COLOURS: dict[str, list[tuple[float, float, float]]] = {
    "wood": [(0.62, 0.45, 0.28), (0.75, 0.6, 0.42), (0.5, 0.34, 0.2)],
    "wood_light": [(0.85, 0.75, 0.58), (0.8, 0.7, 0.55)],
    "laminate": [(0.88, 0.87, 0.82), (0.7, 0.66, 0.6), (0.45, 0.45, 0.47)],
    "metal": [(0.62, 0.64, 0.66), (0.5, 0.52, 0.55)],
    "aluminium": [(0.78, 0.79, 0.8)],
    "black": [(0.06, 0.06, 0.07)],
    "dark": [(0.18, 0.18, 0.2), (0.22, 0.2, 0.19)],
    "white": [(0.93, 0.93, 0.92)],
    "fabric": [(0.25, 0.32, 0.5), (0.5, 0.22, 0.2), (0.35, 0.42, 0.3), (0.55, 0.52, 0.48)],
    "fabric2": [(0.7, 0.62, 0.5), (0.3, 0.3, 0.33), (0.6, 0.35, 0.25)],
    "plastic": [(0.15, 0.35, 0.6), (0.7, 0.2, 0.15), (0.2, 0.5, 0.3), (0.85, 0.65, 0.15)],
    "screen": [(0.04, 0.05, 0.07)],
    "screen_on": [(0.25, 0.4, 0.65), (0.3, 0.5, 0.45)],
    "leaf": [(0.18, 0.42, 0.16), (0.25, 0.5, 0.2)],
    "pot": [(0.62, 0.32, 0.2), (0.85, 0.85, 0.82)],
    "cardboard": [(0.66, 0.5, 0.32), (0.6, 0.46, 0.3)],
    "paper": [(0.9, 0.9, 0.86), (0.8, 0.3, 0.25), (0.25, 0.4, 0.7), (0.85, 0.75, 0.3)],
    "rug": [(0.55, 0.25, 0.2), (0.3, 0.35, 0.5), (0.6, 0.55, 0.4)],
    "equipment": [(0.7, 0.72, 0.7), (0.3, 0.32, 0.34), (0.85, 0.83, 0.75)],
    "accent": [(0.8, 0.15, 0.1), (0.1, 0.45, 0.75), (0.95, 0.6, 0.1)],
    "sheet": [(0.92, 0.9, 0.85), (0.7, 0.78, 0.88)],
}
ROLE_TEXTURE: dict[str, str] = {
    "wood": "gradient",
    "fabric": "noise",
    "rug": "checker",
    "cardboard": "noise",
    "fabric2": "noise",
}
BOX, CYL, SPHERE, CAPSULE = (
    mujoco.mjtGeom.mjGEOM_BOX,
    mujoco.mjtGeom.mjGEOM_CYLINDER,
    mujoco.mjtGeom.mjGEOM_SPHERE,
    mujoco.mjtGeom.mjGEOM_CAPSULE,
)


@dataclass
class PropInfo:
    """What the builder needs to know about a built prop.

    ``footprint``: (hx, hy) half extents on the floor in the prop frame, or None if the robot can
    drive over it (rugs). ``doors``: (body name, hinge sign) of cabinet doors, whose body frame sits
    on the vertical hinge axis. ``chair``: whether the "chairs moved" variant moves it. ``spawn``:
    further props (type, (x, y, yaw radians) in this prop's frame, params) built as own bodies.
    """

    footprint: tuple[float, float] | None
    doors: list[tuple[str, float]] = field(default_factory=list)
    chair: bool = False
    spawn: list[tuple[str, tuple[float, float, float], dict]] = field(default_factory=list)
    posts: list[tuple[float, float, float]] = field(default_factory=list)  # (x, y, half side) obstacles
    bars: list[tuple[float, float, float, float]] = field(default_factory=list)  # (x, y, hx, hy) obstacles


class Palette:
    """Seeded materials by role: ``mat("wood")`` returns a material name, creating it on first use."""

    def __init__(self, spec: mujoco.MjSpec, rng: np.random.Generator) -> None:
        self.spec, self.rng, self._made = spec, rng, {}
        self._colour = {role: np.array(c[int(rng.integers(len(c)))]) for role, c in ROLE_COLOURS.items()}

    def mat(self, role: str, variant: int = 0) -> str:
        """Material for ``role``; different ``variant`` numbers give differently jittered colours."""
        key = f"{role}_{variant}"
        if key not in self._made:
            base = (
                self._colour[role]
                if variant == 0
                else np.array(ROLE_COLOURS[role][variant % len(ROLE_COLOURS[role])])
            )
            rgb = np.clip(base + self.rng.normal(0.0, 0.03, 3), 0.0, 1.0)
            self._made[key] = self.surface(key, rgb, ROLE_TEXTURE.get(role, "flat"))
        return self._made[key]

    def colour(self, rgb: list[float] | tuple[float, ...], texture: str = "flat") -> str:
        """Material of an explicit colour (shared between props of the same colour)."""
        key = "c_" + "_".join(f"{v:.3f}" for v in rgb) + texture
        if key not in self._made:
            self._made[key] = self.surface(f"col{len(self._made)}", np.asarray(rgb, float), texture)
        return self._made[key]

    def surface(
        self,
        name: str,
        rgb: np.ndarray,
        texture: str,
        rgb2: np.ndarray | None = None,
        repeat: tuple[float, float] = (1.0, 1.0),
        reflectance: float = 0.0,
        emission: float = 0.0,
    ) -> str:
        """Create material ``name`` (with a builtin texture unless ``flat``) and return its name."""
        mat = self.spec.add_material(
            name=name, rgba=[1.0, 1.0, 1.0, 1.0], reflectance=reflectance, emission=emission
        )
        if texture == "flat":
            mat.rgba = [*map(float, rgb), 1.0]
            return name
        second = rgb2 if rgb2 is not None else np.clip(rgb * (0.8 if texture != "gradient" else 0.65), 0, 1)
        builtin = {
            "checker": mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
            "gradient": mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
            "noise": mujoco.mjtBuiltin.mjBUILTIN_FLAT,
        }[texture]
        if texture == "noise":
            second = rgb
        self.spec.add_texture(
            name=f"tex_{name}",
            type=mujoco.mjtTexture.mjTEXTURE_2D,
            builtin=builtin,
            rgb1=[*map(float, rgb)],
            rgb2=[*map(float, second)],
            width=128,
            height=128,
            mark=mujoco.mjtMark.mjMARK_RANDOM,
            random=0.04 if texture == "noise" else 0.01,
            markrgb=[*map(float, np.clip(rgb * 0.7, 0, 1))],
        )
        mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = f"tex_{name}"
        mat.texrepeat = [float(repeat[0]), float(repeat[1])]
        mat.texuniform = texture != "gradient"
        return name


def box(
    body: mujoco.MjsBody,
    pos: tuple[float, ...],
    size: tuple[float, ...],
    mat: str,
    quat: tuple[float, ...] | None = None,
    name: str = "",
) -> mujoco.MjsGeom:
    """Add a box of full ``size`` (sx, sy, sz) centred at ``pos`` in ``body``'s frame."""
    g = body.add_geom(type=BOX, pos=list(pos), size=[s / 2 for s in size], material=mat)
    if quat is not None:
        g.quat = list(quat)
    if name:
        g.name = name
    return g


def cyl(
    body: mujoco.MjsBody,
    pos: tuple[float, ...],
    radius: float,
    height: float,
    mat: str,
    quat: tuple[float, ...] | None = None,
) -> mujoco.MjsGeom:
    """Add a cylinder (vertical unless ``quat``) of ``radius`` and full ``height`` at ``pos``."""
    g = body.add_geom(type=CYL, pos=list(pos), size=[radius, height / 2, 0], material=mat)
    if quat is not None:
        g.quat = list(quat)
    return g


def sphere(
    body: mujoco.MjsBody,
    pos: tuple[float, ...],
    radius: float,
    mat: str,
    scale: tuple[float, float, float] | None = None,
) -> mujoco.MjsGeom:
    """Add a sphere, or an ellipsoid with semi-axes ``radius * scale``."""
    if scale is None:
        return body.add_geom(type=SPHERE, pos=list(pos), size=[radius, 0, 0], material=mat)
    return body.add_geom(
        type=mujoco.mjtGeom.mjGEOM_ELLIPSOID, pos=list(pos), size=[radius * s for s in scale], material=mat
    )


def yaw_quat(yaw: float) -> list[float]:
    """Unit quaternion (w, x, y, z) of a rotation by ``yaw`` radians about +z."""
    return [float(np.cos(yaw / 2)), 0.0, 0.0, float(np.sin(yaw / 2))]


def axis_quat(axis: str, angle: float) -> list[float]:
    """Unit quaternion of a rotation by ``angle`` radians about the x, y or z axis."""
    q = [float(np.cos(angle / 2)), 0.0, 0.0, 0.0]
    q["xyz".index(axis) + 1] = float(np.sin(angle / 2))
    return q


X_AXIS_CYL = axis_quat("y", np.pi / 2)  # cylinder axis along x
Y_AXIS_CYL = axis_quat("x", np.pi / 2)  # cylinder axis along y
