"""Ground features that tilt a robot driving over them: ramps, thresholds, carpets and bumps.

Every feature is static geometry added to the world body of a :class:`mujoco.MjSpec` by
:func:`add_ground_feature`. All lengths are metres, angles radians. A feature stands on the floor
plane ``z = 0`` (or on ``z`` if given), is placed by ``pos = (x, y)`` and rotated by ``yaw`` about
world z; its local axes are: ``u`` = along the direction of travel (the ramp's ascent direction, the
threshold's and bump's crossing direction), ``v`` = across (left of ``u``).

Geometry (convex meshes, so contacts are exact and the edges are bevelled, never a vertical step):

- ``ramp``: a wedge rising from its foot line at ``pos`` along ``+u``, ``length`` horizontal run and
  either ``angle`` or ``rise`` (one of them); optional ``plateau`` (flat top of that length after the
  wedge) and ``descent`` (a mirrored wedge down after the plateau).
- ``threshold``: a low bar centred at ``pos``, ``height`` high, flat top ``top_width`` wide (along
  ``u``), bevels of horizontal run ``bevel`` on both sides, ``length`` long (across, ``v``).
- ``carpet``: a thin slab centred at ``pos``, ``thickness`` thick, ``size = (size_u, size_v)``,
  bevelled on all four edges by ``bevel``, with its own ``friction`` and ``rgba``.
- ``bump``: a circular segment (part of a horizontal cylinder whose axis runs along ``v``) centred at
  ``pos``, ``height`` high and ``width`` wide at the floor (the chord, along ``u``), ``length`` long.

The robot of :mod:`sim.robot` climbs ramps up to about 9 deg (steeper ones catch its underside at
the foot, as on a real robot) and crosses bevelled thresholds and bumps up to about 2 cm.

Geom names are ``f"{GROUND_PREFIX}{name}/..."``; :class:`sim.robot.Robot` treats geoms with that
prefix (and upward-facing world planes) as ground, not as obstacles.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np

__all__ = ["GROUND_PREFIX", "GROUND_FEATURE_DEFAULTS", "ground_feature_kinds", "add_ground_feature"]

GROUND_PREFIX = "ground/"

#: Defaults of every feature kind (metres, radians); keys not listed here are rejected.
GROUND_FEATURE_DEFAULTS: dict[str, dict[str, Any]] = {
    "ramp": {"angle": None, "rise": None, "length": 1.2, "width": 0.8, "plateau": 0.0,
             "descent": False, "friction": 1.0, "rgba": (0.55, 0.5, 0.45, 1.0)},
    "threshold": {"height": 0.015, "top_width": 0.03, "bevel": 0.03, "length": 0.9,
                  "friction": 1.0, "rgba": (0.45, 0.32, 0.2, 1.0)},
    "carpet": {"thickness": 0.008, "size": (2.0, 1.5), "bevel": 0.02, "friction": 1.3,
               "rgba": (0.5, 0.15, 0.15, 1.0)},
    "bump": {"height": 0.015, "width": 0.12, "length": 0.9, "friction": 1.0,
             "rgba": (0.3, 0.3, 0.32, 1.0)},
}

# Limits of the validated parameters: (min, max), both inclusive.
_LIMITS: dict[str, dict[str, tuple[float, float]]] = {
    "ramp": {"angle": (math.radians(0.5), math.radians(20.0)), "rise": (0.005, 1.0),
             "length": (0.05, 20.0), "width": (0.05, 20.0), "plateau": (0.0, 20.0)},
    "threshold": {"height": (0.002, 0.05), "top_width": (0.005, 0.5), "bevel": (0.0, 0.5),
                  "length": (0.05, 20.0)},
    "carpet": {"thickness": (0.002, 0.03), "bevel": (0.0, 0.5)},
    "bump": {"height": (0.002, 0.08), "width": (0.01, 1.0), "length": (0.05, 20.0)},
}


def ground_feature_kinds() -> list[str]:
    """Names of the feature kinds :func:`add_ground_feature` accepts."""
    return sorted(GROUND_FEATURE_DEFAULTS)


def _check_range(kind: str, key: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"{kind}: {key} must be a finite number, got {value!r}")
    lo, hi = _LIMITS[kind][key]
    if not lo <= value <= hi:
        raise ValueError(f"{kind}: {key} must lie in [{lo:g}, {hi:g}], got {value!r}")
    return float(value)


def _check_rgba(kind: str, rgba: Sequence[float]) -> list[float]:
    vals = np.asarray(rgba, dtype=np.float64).ravel()
    if vals.shape != (4,) or not np.all((vals >= 0) & (vals <= 1)):
        raise ValueError(f"{kind}: rgba must be 4 numbers in [0, 1], got {rgba!r}")
    return vals.tolist()


def _check_friction(kind: str, friction: float) -> float:
    if isinstance(friction, bool) or not isinstance(friction, int | float) or not 0 < friction <= 5:
        raise ValueError(f"{kind}: friction must be a number in (0, 5], got {friction!r}")
    return float(friction)


def _prism(profile: Sequence[tuple[float, float]], half_v: float) -> list[float]:
    """Vertices of a prism: a convex (u, z) profile extruded over v in [-half_v, half_v]."""
    verts: list[float] = []
    for u, z in profile:
        verts += [u, -half_v, z, u, half_v, z]
    return verts


def _frustum(half_u: float, half_v: float, height: float, bevel: float) -> list[float]:
    """Vertices of a slab whose top is inset by ``bevel`` on all four sides."""
    top_u, top_v = max(half_u - bevel, 1e-4), max(half_v - bevel, 1e-4)
    verts: list[float] = []
    for su in (-1.0, 1.0):
        for sv in (-1.0, 1.0):
            verts += [su * half_u, sv * half_v, 0.0, su * top_u, sv * top_v, height]
    return verts


class _Builder:
    """Adds meshes and geoms of one feature, naming them ``{GROUND_PREFIX}{name}/{part}``."""

    def __init__(self, spec: mujoco.MjSpec, name: str, pos: tuple[float, float], z: float,
                 yaw: float, friction: float, rgba: list[float]) -> None:
        self.spec, self.name, self.friction, self.rgba = spec, name, friction, rgba
        self.origin = np.array([pos[0], pos[1], z], dtype=np.float64)
        self.cy, self.sy = math.cos(yaw), math.sin(yaw)
        self.quat = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
        self.geoms: list[str] = []

    def world(self, u: float, v: float, dz: float = 0.0) -> list[float]:
        """World position of the local point (u, v, dz)."""
        return (self.origin + [self.cy * u - self.sy * v, self.sy * u + self.cy * v, dz]).tolist()

    def mesh(self, part: str, verts: list[float], u: float = 0.0) -> None:
        gname = f"{GROUND_PREFIX}{self.name}/{part}"
        self.spec.add_mesh(name=gname, uservert=verts)
        self._geom(gname, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=gname, pos=self.world(u, 0.0))

    def _geom(self, gname: str, **kw: Any) -> None:
        self.spec.worldbody.add_geom(
            name=gname, rgba=self.rgba, friction=[self.friction, 0.005, 0.0001], condim=3,
            quat=kw.pop("quat", self.quat), **kw)
        self.geoms.append(gname)


def _ramp(b: _Builder, p: dict[str, Any]) -> None:
    length = _check_range("ramp", "length", p["length"])
    half_v = _check_range("ramp", "width", p["width"]) / 2
    plateau = _check_range("ramp", "plateau", p["plateau"])
    if (p["angle"] is None) == (p["rise"] is None):
        raise ValueError(f"ramp: give exactly one of angle or rise, got angle={p['angle']!r}, "
                         f"rise={p['rise']!r}")
    if p["angle"] is not None:
        rise = length * math.tan(_check_range("ramp", "angle", p["angle"]))
    else:
        rise = _check_range("ramp", "rise", p["rise"])
        _check_range("ramp", "angle", math.atan2(rise, length))
    b.mesh("up", _prism([(0.0, 0.0), (length, 0.0), (length, rise)], half_v))
    if plateau > 0:
        b.mesh("top", _prism([(0.0, 0.0), (plateau, 0.0), (plateau, rise), (0.0, rise)], half_v),
               u=length)
    if p["descent"]:
        b.mesh("down", _prism([(0.0, 0.0), (length, 0.0), (0.0, rise)], half_v), u=length + plateau)


def _threshold(b: _Builder, p: dict[str, Any]) -> None:
    h = _check_range("threshold", "height", p["height"])
    top = _check_range("threshold", "top_width", p["top_width"]) / 2
    bevel = _check_range("threshold", "bevel", p["bevel"])
    half_v = _check_range("threshold", "length", p["length"]) / 2
    profile = [(-top - bevel, 0.0), (top + bevel, 0.0), (top, h), (-top, h)]
    if bevel == 0:
        profile = [(-top, 0.0), (top, 0.0), (top, h), (-top, h)]
    b.mesh("bar", _prism(profile, half_v))


def _carpet(b: _Builder, p: dict[str, Any]) -> None:
    t = _check_range("carpet", "thickness", p["thickness"])
    bevel = _check_range("carpet", "bevel", p["bevel"])
    size = np.asarray(p["size"], dtype=np.float64).ravel()
    if size.shape != (2,) or not np.all((size >= 0.05) & (size <= 20.0)):
        raise ValueError(f"carpet: size must be (size_u, size_v), each in [0.05, 20] m, got {p['size']!r}")
    if 2 * bevel >= size.min():
        raise ValueError(f"carpet: bevel must be below half the smaller side {size.min() / 2:g}, "
                         f"got {bevel!r}")
    b.mesh("slab", _frustum(size[0] / 2, size[1] / 2, t, bevel))


def _bump(b: _Builder, p: dict[str, Any]) -> None:
    h = _check_range("bump", "height", p["height"])
    w = _check_range("bump", "width", p["width"])
    half_v = _check_range("bump", "length", p["length"]) / 2
    if 2 * h > w:
        raise ValueError(f"bump: height must be at most half the width ({w / 2:g}), got {h!r}")
    radius = (h * h + (w / 2) ** 2) / (2 * h)
    n = 25  # polygon of the circular segment: chord at z = 0, apex at z = h
    half_angle = math.asin(min(1.0, (w / 2) / radius))
    profile = [(radius * math.sin(a), radius * math.cos(a) - (radius - h))
               for a in np.linspace(-half_angle, half_angle, n)]
    profile[0] = (profile[0][0], 0.0)
    profile[-1] = (profile[-1][0], 0.0)
    b.mesh("segment", _prism(profile, half_v))


_BUILDERS = {"ramp": _ramp, "threshold": _threshold, "carpet": _carpet, "bump": _bump}


def add_ground_feature(spec: mujoco.MjSpec, kind: str, *, name: str | None = None,
                       pos: tuple[float, float] = (0.0, 0.0), yaw: float = 0.0, z: float = 0.0,
                       **params: Any) -> list[str]:
    """Add one ground feature to ``spec.worldbody``; return the names of the geoms it added.

    Args:
        spec: the world being built.
        kind: ``"ramp"``, ``"threshold"``, ``"carpet"`` or ``"bump"`` (see the module docstring).
        name: unique feature name (default ``f"{kind}{k}"``, ``k`` counting features so far); geoms
            are named ``f"ground/{name}/{part}"``.
        pos: ``(x, y)`` world position, metres: the foot line centre of a ramp, the centre of the
            others.
        yaw: rotation about world z, radians: the direction of travel ``u`` is
            ``(cos yaw, sin yaw)`` (a ramp ascends along it).
        z: height of the feature's base, metres (0 = on the floor).
        **params: per-kind parameters, defaults in :data:`GROUND_FEATURE_DEFAULTS`:

            - ramp: ``angle`` (rad, 0.5-20 deg) or ``rise`` (m), ``length`` (horizontal run, m),
              ``width`` (m), ``plateau`` (m), ``descent`` (bool), ``friction``, ``rgba``.
            - threshold: ``height`` (m, 2-50 mm), ``top_width`` (m), ``bevel`` (horizontal run of
              each bevel, m), ``length`` (m), ``friction``, ``rgba``.
            - carpet: ``thickness`` (m, 2-30 mm), ``size`` ((size_u, size_v), m), ``bevel`` (m),
              ``friction`` (default 1.3), ``rgba``.
            - bump: ``height`` (m, 2-80 mm), ``width`` (chord at the floor, m), ``length`` (m),
              ``friction``, ``rgba``.

    Raises:
        ValueError: unknown ``kind`` or parameter (the valid ones are listed), a value out of range,
            or a duplicate ``name``.

    Example:
        >>> spec = mujoco.MjSpec()
        >>> add_ground_feature(spec, "ramp", pos=(1.0, 0.0), angle=math.radians(8), plateau=0.5)
        ['ground/ramp0/up', 'ground/ramp0/top']
    """
    if kind not in _BUILDERS:
        raise ValueError(f"kind must be one of {ground_feature_kinds()}, got {kind!r}")
    unknown = sorted(set(params) - set(GROUND_FEATURE_DEFAULTS[kind]))
    if unknown:
        raise ValueError(f"{kind}: unknown parameter(s) {unknown}; valid: "
                         f"{sorted(GROUND_FEATURE_DEFAULTS[kind])}")
    p = {**GROUND_FEATURE_DEFAULTS[kind], **params}
    pos_arr = np.asarray(pos, dtype=np.float64).ravel()
    if pos_arr.shape != (2,) or not np.all(np.isfinite(pos_arr)):
        raise ValueError(f"{kind}: pos must be (x, y) in metres, got {pos!r}")
    for key, val in (("yaw", yaw), ("z", z)):
        if isinstance(val, bool) or not isinstance(val, int | float) or not math.isfinite(val):
            raise ValueError(f"{kind}: {key} must be a finite number, got {val!r}")
    if name is None:
        taken = {g.name for g in spec.geoms}
        k = 0
        while any(t.startswith(f"{GROUND_PREFIX}{kind}{k}/") for t in taken):
            k += 1
        name = f"{kind}{k}"
    elif not isinstance(name, str) or not name or "/" in name:
        raise ValueError(f"{kind}: name must be a non-empty string without '/', got {name!r}")
    elif any(g.name.startswith(f"{GROUND_PREFIX}{name}/") for g in spec.geoms):
        raise ValueError(f"{kind}: name {name!r} is already used by another ground feature")
    b = _Builder(spec, name, (float(pos_arr[0]), float(pos_arr[1])), float(z), float(yaw),
                 _check_friction(kind, p["friction"]), _check_rgba(kind, p["rgba"]))
    _BUILDERS[kind](b, p)
    return b.geoms
