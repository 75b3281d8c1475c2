"""Hardware backend of ``panonav/Localization-v0`` and ``panonav/Homing-v0``.

``gym.make("panonav/Localization-v0", hardware=HardwareBackend(...))`` swaps the simulated robot
world for a :class:`HardwareWorld` with the same interface (what the environments call on
:class:`sim.envs.robot_world.RobotWorld`):

- ``render()``: a camera grab, unfolded with the calibration into the env's format (uint8);
- ``render_at(poses)``: reference views (the localization map, the homing snapshot) from a
  dataset captured earlier with ``panonav capture`` (or generated): the image of the node at
  each pose, under the env's reference variant (``map_variant`` / ``snapshot_variant``) or, if
  that is ``None``, the dataset's first variant;
- ``step(v, omega, dt)``: with a robot driver, the drive command goes to it; without one, the
  camera sits on the PTU at a fixed ``position`` and ``omega`` turns the PTU's pan axis (the
  heading), clipped to the unit's pan limits; ``v`` then has no effect (nor ``omega`` without a
  PTU: a fixed camera keeps heading 0);
- ``reset(x, y, yaw)``: the PTU pans to ``yaw`` (a rig cannot jump to ``(x, y)``; the pose
  reports where the camera really is);
- ``pose()``: ``(x, y)`` from the robot driver or the fixed position, yaw = the PTU pan
  (``pan_sign`` = +1: positive pan turns the camera counter-clockwise seen from above);
- ``in_collision()`` is False (no bump sensor is read), the free space is the dataset grid's
  bounding box widened by ``margin``.

Everything else about the environments (spaces, rewards, info) is unchanged.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

__all__ = ["HardwareBackend", "HardwareWorld", "RobotDriver"]


class RobotDriver(Protocol):
    """A real robot's drive: ``drive(v m/s, omega rad/s, duration_s)`` and its odometry pose."""

    def drive(self, v: float, omega: float, duration_s: float) -> None: ...

    def pose(self) -> tuple[float, float, float]: ...


@dataclass(frozen=True)
class _Params:
    radius: float = 0.165
    v_max: float = 0.3
    omega_max: float = 2.0


@dataclass
class _SceneInfo:
    """The scene-like description the environments read (name, extent, capture area, pose)."""

    name: str
    extent: tuple[float, float, float, float]
    default_pose: tuple[float, float, float]
    data: dict[str, Any]
    footprints: tuple = ()

    @property
    def spec(self) -> _SceneInfo:
        return self


@dataclass(frozen=True)
class HardwareBackend:
    """What the hardware world is built from (pass as ``hardware=`` to ``gym.make``).

    Args:
        camera: a :class:`sim.hil.camera.CameraSource` or a spec (``folder:...``, ``opencv:0``).
        ptu: a :class:`sim.hil.ptu.PanTilt`, a spec (``tcp://...``, ``/dev/ttyUSB0``) or ``None``.
            Give specs (strings) where the env is copied (``check_env`` re-makes it from its
            kwargs): each world then opens its own connection.
        map_dataset: folder of the dataset that holds the reference views.
        position: world ``(x, y)`` of the camera in metres (needed without a robot driver).
        setting: the dataset's setting (default: its only one).
        calib: camera calibration (default: the dataset's ``camera``).
        robot: a :class:`RobotDriver`, or ``None`` (PTU rig).
        pan_sign: +1 if a positive PTU pan turns the camera counter-clockwise seen from above.
        margin: free space around the grid's nodes, metres.
    """

    camera: Any
    ptu: Any
    map_dataset: str
    position: tuple[float, float] | None = None
    setting: str | None = None
    calib: str | None = None
    robot: Any = None
    pan_sign: float = 1.0
    margin: float = 0.5

    def build_world(self, fmt: str, reference_variant: str | None) -> HardwareWorld:
        """The world for an environment rendering format ``fmt``."""
        return HardwareWorld(self, fmt, reference_variant)


class _Robot:
    def __init__(self, world: HardwareWorld) -> None:
        self.params = _Params()
        self._world = world

    def tilt(self) -> tuple[float, float]:
        """Camera tilt (about world x, y) in radians: the PTU tilt, about x."""
        return self._world.tilt()


class HardwareWorld:
    """The hardware counterpart of :class:`sim.envs.robot_world.RobotWorld` (module docstring).

    Raises:
        ValueError: a dataset without the format or setting, a 16-bit (HDR) dataset, no
            position for a PTU rig, a camera frame that does not match the calibration.
    """

    def __init__(self, backend: HardwareBackend, fmt: str, reference_variant: str | None) -> None:
        from sim.camera.config import load_camera
        from sim.hil.camera import open_camera
        from sim.hil.ptu import open_ptu
        from sim.hil.unfold import FisheyeUnfolder
        from vpr.data.dataset import open_dataset

        self.fmt = fmt
        self.backend = backend
        self.ds = open_dataset(backend.map_dataset)
        meta = self.ds.metadata
        setting = backend.setting or (self.ds.settings[0] if len(self.ds.settings) == 1 else None)
        if setting not in self.ds.settings:
            raise ValueError(f"hardware map_dataset {backend.map_dataset}: setting {setting!r}; valid: "
                             f"{', '.join(self.ds.settings)}")
        if fmt not in self.ds.formats:
            raise ValueError(f"hardware map_dataset {backend.map_dataset} has no {fmt!r} images; "
                             f"formats: {', '.join(self.ds.formats)}")
        if meta["formats"][fmt]["bit_depth"] != 8:
            raise ValueError(f"hardware map_dataset {backend.map_dataset}: 16-bit (HDR) images; the "
                             "environments observe 8-bit panoramas")
        self.setting = setting
        variants = [v.name for v in self.ds.variants(setting)]
        self.reference_variant = reference_variant or variants[0]
        if self.reference_variant not in variants:
            raise ValueError(f"reference variant {self.reference_variant!r} is not in the hardware "
                             f"map_dataset; valid: {', '.join(variants)}")
        self.current_variant = self.reference_variant
        self._rows = self.ds.select(setting, self.reference_variant, fmt)
        origin = meta["settings"][setting]["origin"]
        self._xy = np.stack([origin[0] + self.ds.index["x"][self._rows],
                             origin[1] + self.ds.index["y"][self._rows]], axis=1)
        self._yaw = self.ds.index["yaw"][self._rows]
        lo, hi = self._xy.min(axis=0), self._xy.max(axis=0)
        eps = 1e-6
        area = (float(lo[0] - eps), float(hi[0] + eps), float(lo[1] - eps), float(hi[1] + eps))
        m = backend.margin
        extent = (area[0] - m, area[1] + m, area[2] - m, area[3] + m)
        if backend.robot is None and backend.position is None:
            raise ValueError("hardware: a PTU rig needs position=(x, y), the camera's place in metres")
        here = backend.position if backend.robot is None else backend.robot.pose()[:2]
        self.scene = _SceneInfo(f"hardware:{setting}", extent, (float(here[0]), float(here[1]), 0.0),
                                {"capture_area": list(area)})
        self.robot = _Robot(self)
        self._own: list[Any] = []
        self.camera = backend.camera
        if isinstance(self.camera, str):
            self.camera = open_camera(self.camera)
            self._own.append(self.camera)
        self.ptu = backend.ptu
        if isinstance(self.ptu, str):
            self.ptu = open_ptu(self.ptu)
            self._own.append(self.ptu)
        calib = backend.calib or meta["spec"]["camera"]
        self.unfolder = FisheyeUnfolder(load_camera(calib), (fmt,))
        self._pan = 0.0  # commanded heading, rad
        self._v = 0.0

    # ------------------------------------------------------------------ geometry
    @property
    def robot_radius(self) -> float:
        return self.robot.params.radius

    def ground_geoms(self) -> list:
        return []

    def is_free(self, x: float, y: float, clearance: float = 0.0) -> bool:
        x0, x1, y0, y1 = self.scene.extent
        return x0 <= x <= x1 and y0 <= y <= y1

    def segment_free(self, a: Sequence[float], b: Sequence[float], step: float = 0.05) -> bool:
        return self.is_free(a[0], a[1]) and self.is_free(b[0], b[1])

    # ------------------------------------------------------------------ state
    def _turn_to(self, yaw: float) -> None:
        if self.ptu is None:
            return  # a fixed camera cannot turn: the pose keeps its heading
        yaw = (yaw + math.pi) % (2 * math.pi) - math.pi
        lo, hi = self.ptu.pan.limits_deg
        pan = float(np.clip(self.backend.pan_sign * math.degrees(yaw), lo, hi))
        self.ptu.move_to(pan, None)
        self._pan = math.radians(pan) * self.backend.pan_sign

    def reset(self, x: float, y: float, yaw: float, settle_s: float = 0.2,
              noise_seed: int | None = None) -> None:
        """Turn to ``yaw`` (``noise_seed`` is the simulator's; a real camera has its own noise)."""
        self._v = 0.0
        self._turn_to(float(yaw))

    def step(self, v: float, omega: float, duration_s: float) -> None:
        if self.backend.robot is not None:
            self.backend.robot.drive(float(v), float(omega), float(duration_s))
            self._v = abs(float(v))
            return
        self._v = abs(float(omega)) * self.robot_radius
        self._turn_to(self._pan + float(omega) * float(duration_s))

    def pose(self) -> np.ndarray:
        if self.backend.robot is not None:
            return np.array(self.backend.robot.pose(), dtype=np.float64)
        x, y = self.backend.position
        return np.array([x, y, self._pan], dtype=np.float64)

    def tilt(self) -> tuple[float, float]:
        if self.ptu is None:
            return (0.0, 0.0)
        return (math.radians(self.ptu.position()[1]), 0.0)

    def speed(self) -> float:
        return self._v

    def in_collision(self) -> bool:
        return False

    # ------------------------------------------------------------------ views
    def render(self) -> np.ndarray:
        """The camera's current view in the env's format (uint8, a new array)."""
        from sim.hil.unfold import observe

        return observe(self.camera, self.unfolder)[self.fmt].copy()

    def render_at(self, poses: Sequence[tuple[float, float, float]], settle_s: float = 0.2) -> np.ndarray:
        """Dataset images at ``poses`` (the nearest node within 5 cm, nearest heading)."""
        out = []
        for x, y, yaw in poses:
            d = np.hypot(self._xy[:, 0] - x, self._xy[:, 1] - y)
            near = d <= d.min() + 1e-9
            if d.min() > 0.05:
                raise ValueError(f"hardware map_dataset has no node within 5 cm of ({x:.3f}, {y:.3f}) m "
                                 f"(nearest {d.min():.3f} m): set map_spacing / home_pose to its grid")
            cand = np.flatnonzero(near)
            dyaw = np.abs((self._yaw[cand] - yaw + math.pi) % (2 * math.pi) - math.pi)
            out.append(self.ds.image(int(self._rows[cand[int(np.argmin(dyaw))]])))
        return np.stack(out)

    def close(self) -> None:
        for obj in self._own:
            obj.close()
        self._own.clear()
