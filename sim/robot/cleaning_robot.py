"""The simulated differential-drive cleaning robot: MJCF construction and a small controller.

:func:`add_robot` adds a Roomba-class vacuum to a :class:`mujoco.MjSpec`: a 33 cm wide
cylindrical shell (top at 8 cm; its underside steps in to a 28 cm belly 2.2 cm above the floor, so
it can pitch about 9 deg on flat ground before scraping) on a free joint, two driven wheels
(hinge joints with velocity actuators, 3.5 cm radius, 23 cm apart) and one frictionless front
caster sphere (a three-point stance, centre of mass between the axle and the
caster, as on a Roomba), so it rests level on flat ground and tilts physically on ramps,
thresholds, carpets and bumps (:mod:`sim.world.ground`). A fixed camera mount body on top carries the
five cube-face cameras (:func:`sim.render.cube_rig.add_cube_cameras`) with the optical centre
9 cm above the floor; the mount frame is x forward, y left, z up.

:class:`Robot` wraps a compiled model: place it (:meth:`Robot.set_pose`), drive it with
``(v, omega)`` commands, read its planar pose, its tilt, the camera pose and whether it touches an
obstacle.

Orientation convention (DESIGN.md: robot pose ``(x, y, yaw)`` plus tilt = rotation about world x,
then about world y): the body's world rotation is

    ``R = Ry(tilt_y) @ Rx(tilt_x) @ Rz(yaw)``

i.e. yaw the robot about z, then tilt it about the world x axis, then about the world y axis
(rotations about fixed world axes compose by left multiplication). :func:`compose_rotation` and
:func:`decompose_rotation` convert; a robot driving up a ramp that ascends along world +x pitches
nose-up, which is ``tilt_y < 0`` (a negative rotation about world y lifts +x).

Units: metres, radians, seconds, m/s, rad/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from sim.world.ground import GROUND_PREFIX

__all__ = ["RobotParams", "RobotHandles", "Robot", "add_robot", "compose_rotation",
           "decompose_rotation"]


@dataclass(frozen=True)
class RobotParams:
    """Dimensions, masses and limits of the robot (metres, kilograms, m/s, rad/s, N m)."""

    radius: float = 0.165                 # shell radius (33 cm diameter)
    clearance: float = 0.022              # floor to the bottom of the belly
    belly_radius: float = 0.14            # the underside steps in (a chamfer): the belly is
    rim_height: float = 0.035             # narrower; the full-radius rim starts at rim_height
    shell_top: float = 0.08               # floor to the top of the shell (below the camera's
    #                                       -2.5 deg lowest ray, so the robot never sees itself)
    camera_height: float = 0.09           # floor to the optical centre
    wheel_radius: float = 0.035
    wheel_width: float = 0.012
    wheel_base: float = 0.23              # distance between the wheel contact lines
    caster_radius: float = 0.015
    caster_offset: float = 0.12           # front caster at x = caster_offset
    shell_mass: float = 3.0
    wheel_mass: float = 0.15
    caster_mass: float = 0.02
    com_forward: float = 0.03             # shell centre of mass ahead of the wheel axle
    v_max: float = 0.3                    # m/s
    omega_max: float = 2.0                # rad/s
    wheel_kv: float = 3.0                 # velocity actuator gain, N m s/rad
    wheel_torque: float = 0.25            # per-wheel torque limit, N m (no wheelies)
    wheel_friction: float = 1.2
    fovy_deg: float = 95.0                # cube-face field of view

    def __post_init__(self) -> None:
        for key, val in vars(self).items():
            if not (isinstance(val, int | float) and math.isfinite(val) and val > 0):
                raise ValueError(f"RobotParams.{key} must be a positive finite number, got {val!r}")
        if not self.clearance < self.shell_top < self.camera_height:
            raise ValueError("RobotParams: need clearance < shell_top < camera_height, got "
                             f"{self.clearance}, {self.shell_top}, {self.camera_height}")
        if not (self.belly_radius <= self.radius and self.clearance <= self.rim_height < self.shell_top):
            raise ValueError("RobotParams: need belly_radius <= radius and clearance <= rim_height "
                             "< shell_top")
        if self.caster_offset + self.caster_radius > self.belly_radius \
                or (self.wheel_base + self.wheel_width) / 2 > self.radius:
            raise ValueError(f"RobotParams: wheels and caster must fit inside radius {self.radius}")
        if self.clearance >= 2 * self.wheel_radius or self.clearance >= 2 * self.caster_radius:
            raise ValueError("RobotParams: clearance must be below the wheel and caster diameters")

    @property
    def mass(self) -> float:
        """Total mass, kg."""
        return self.shell_mass + 2 * self.wheel_mass + self.caster_mass

    @property
    def wheel_speed_max(self) -> float:
        """Largest wheel angular speed the command limits can ask for, rad/s."""
        return (self.v_max + self.omega_max * self.wheel_base / 2) / self.wheel_radius


@dataclass(frozen=True)
class RobotHandles:
    """Names of the robot's elements in the compiled model (what :class:`Robot` looks up)."""

    name: str
    root_body: str
    free_joint: str
    wheel_joints: tuple[str, str]          # (left, right)
    actuators: tuple[str, str]             # (left, right)
    mount_body: str
    camera_names: tuple[str, ...]
    bodies: tuple[str, ...]
    params: RobotParams = field(default_factory=RobotParams)


def _rot(axis: int, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    r = np.eye(3)
    r[i, i] = r[j, j] = c
    r[i, j], r[j, i] = -s, s
    return r


def compose_rotation(yaw: float, tilt_x: float = 0.0, tilt_y: float = 0.0) -> np.ndarray:
    """Body-to-world rotation ``Ry(tilt_y) @ Rx(tilt_x) @ Rz(yaw)``, float64 ``[3, 3]`` (radians)."""
    return _rot(1, tilt_y) @ _rot(0, tilt_x) @ _rot(2, yaw)


def decompose_rotation(rot: np.ndarray) -> tuple[float, float, float]:
    """Inverse of :func:`compose_rotation`: ``(yaw, tilt_x, tilt_y)`` in radians.

    ``yaw`` in (-pi, pi], ``tilt_x`` in [-pi/2, pi/2], ``tilt_y`` in (-pi, pi]; unique while
    ``|tilt_x| < pi/2`` and ``|tilt_y| < pi/2`` (every physical tilt of a robot on the floor).

    Args:
        rot: float ``[3, 3]`` rotation matrix (or a flat ``[9]`` as ``MjData.xmat`` stores it).
    """
    r = np.asarray(rot, dtype=np.float64).reshape(3, 3)
    # R = Ry(b) Rx(a) Rz(c): R[1] = (cos a sin c, cos a cos c, -sin a); R[0,2] = sin b cos a;
    # R[2,2] = cos b cos a.
    tilt_x = math.atan2(-r[1, 2], math.hypot(r[0, 2], r[2, 2]))
    tilt_y = math.atan2(r[0, 2], r[2, 2])
    yaw = math.atan2(r[1, 0], r[1, 1])
    return yaw, tilt_x, tilt_y


def _check_pose(pose: tuple[float, float, float], arg: str = "pose") -> tuple[float, float, float]:
    vals = np.asarray(pose, dtype=np.float64).ravel()
    if vals.shape != (3,) or not np.all(np.isfinite(vals)):
        raise ValueError(f"{arg} must be (x, y, yaw) finite numbers (m, m, rad), got {pose!r}")
    return float(vals[0]), float(vals[1]), float(vals[2])


def _yaw_quat(yaw: float) -> list[float]:
    return [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]


def add_robot(spec: mujoco.MjSpec, name: str = "robot", pose: tuple[float, float, float] = (0, 0, 0),
              params: RobotParams | None = None, cameras: bool = True,
              configure_solver: bool = True) -> RobotHandles:
    """Add the cleaning robot to ``spec.worldbody`` and return the names of its parts.

    Args:
        spec: the world being built (not yet compiled).
        name: element name prefix: bodies, joints, geoms and actuators are ``f"{name}/..."``,
            cameras ``f"{name}/cam_{face}"``.
        pose: initial ``(x, y, yaw)`` (m, m, rad), wheels on the plane ``z = 0``; use
            :meth:`Robot.set_pose` to place it on other ground.
        params: dimensions and limits (default :class:`RobotParams`).
        cameras: add the five cube-face cameras to the mount (False for physics-only worlds).
        configure_solver: set ``spec.option`` for contact-rich driving: timestep 2 ms, implicitfast
            integrator, elliptic friction cone with ``impratio`` 10, 3 noslip iterations (these
            are world-wide options; wheel slip on turns is then about 1-2 %).

    Raises:
        ValueError: bad ``name`` or ``pose``, or a robot of that name already exists.
    """
    p = params or RobotParams()
    if not isinstance(name, str) or not name or "/" in name:
        raise ValueError(f"name must be a non-empty string without '/', got {name!r}")
    if any(b.name == name for b in spec.bodies):
        raise ValueError(f"name {name!r}: a body of that name already exists in the spec")
    x, y, yaw = _check_pose(pose)
    if configure_solver:
        spec.option.timestep = 0.002
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
        spec.option.impratio = max(float(spec.option.impratio), 10.0)   # stiff friction: little creep
        spec.option.noslip_iterations = max(int(spec.option.noslip_iterations), 3)

    solref = [0.008, 1.0]
    root = spec.worldbody.add_body(name=name, pos=[x, y, 0.0], quat=_yaw_quat(yaw))
    root.add_freejoint(name=f"{name}/root")
    half_h = (p.shell_top - p.rim_height) / 2
    root.add_geom(name=f"{name}/shell", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                  size=[p.radius, half_h, 0.0], pos=[0.0, 0.0, p.rim_height + half_h],
                  mass=p.shell_mass * 0.35, rgba=[0.2, 0.22, 0.25, 1.0],
                  friction=[0.4, 0.005, 0.0001], solref=solref)
    # Belly: narrower, so the robot can pitch ~9 deg before its underside touches flat ground.
    half_b = (p.rim_height - p.clearance) / 2 + 0.002
    root.add_geom(name=f"{name}/belly", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                  size=[p.belly_radius, half_b, 0.0], pos=[0.0, 0.0, p.clearance + half_b],
                  mass=p.shell_mass * 0.15, rgba=[0.12, 0.12, 0.13, 1.0],
                  friction=[0.4, 0.005, 0.0001], solref=solref)
    # Ballast (battery, motors; no contacts, hidden) moving the centre of mass ahead of the axle.
    root.add_geom(name=f"{name}/ballast", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.04, 0.08, 0.02],
                  pos=[2 * p.com_forward, 0.0, p.rim_height], mass=p.shell_mass / 2,
                  contype=0, conaffinity=0, group=3)
    # Passive caster: frictionless (condim 1) whatever it rolls on (priority 1 wins the mix).
    root.add_geom(name=f"{name}/caster", type=mujoco.mjtGeom.mjGEOM_SPHERE,
                  size=[p.caster_radius, 0, 0], pos=[p.caster_offset, 0.0, p.caster_radius],
                  mass=p.caster_mass, condim=1, priority=1, friction=[0.0, 0.0, 0.0], solref=solref,
                  rgba=[0.6, 0.6, 0.6, 1.0])
    wheel_joints, actuators = [], []
    wheel_quat = [math.cos(-math.pi / 4), math.sin(-math.pi / 4), 0.0, 0.0]  # cylinder axis -> y
    for side, sy in (("left", 1.0), ("right", -1.0)):
        wb = root.add_body(name=f"{name}/wheel_{side}", pos=[0.0, sy * p.wheel_base / 2, p.wheel_radius])
        jname = f"{name}/wheel_{side}"
        wb.add_joint(name=jname, type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 1.0, 0.0],
                     damping=0.001, armature=0.0005)
        wb.add_geom(name=f"{name}/wheel_{side}", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                    size=[p.wheel_radius, p.wheel_width / 2, 0.0], quat=wheel_quat,
                    mass=p.wheel_mass, friction=[p.wheel_friction, 0.005, 0.0001], condim=3,
                    solref=solref, rgba=[0.05, 0.05, 0.05, 1.0])
        act = spec.add_actuator(name=f"{name}/motor_{side}", target=jname,
                                trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_velocity(kv=p.wheel_kv)
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = [-p.wheel_speed_max, p.wheel_speed_max]
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-p.wheel_torque, p.wheel_torque]
        wheel_joints.append(jname)
        actuators.append(act.name)
    mount = root.add_body(name=f"{name}/camera_mount", pos=[0.0, 0.0, p.camera_height])
    mount.add_site(name=f"{name}/optical_centre", size=[0.005, 0, 0], group=3)
    cam_names: tuple[str, ...] = ()
    if cameras:
        from sim.render.cube_rig import add_cube_cameras

        cam_names = tuple(add_cube_cameras(mount, prefix=f"{name}/cam_", fovy_deg=p.fovy_deg))
    return RobotHandles(
        name=name, root_body=name, free_joint=f"{name}/root",
        wheel_joints=(wheel_joints[0], wheel_joints[1]), actuators=(actuators[0], actuators[1]),
        mount_body=mount.name, camera_names=cam_names,
        bodies=(name, f"{name}/wheel_left", f"{name}/wheel_right", mount.name), params=p)


# Ray casts skip geom group 2: the visual-only meshes that sim.world.batching merges static
# geometry into; they coincide with the original primitives (group 3), which the rays do hit.
_RAY_GROUPS = np.array([1, 1, 0, 1, 1, 1], dtype=np.uint8)


class Robot:
    """Controller for a robot built by :func:`add_robot` in a compiled model.

    Args:
        model: the compiled model.
        data: its data (stepped in place).
        handles: what :func:`add_robot` returned.
        ground_geoms: extra geom names that count as ground for :meth:`in_collision` (besides
            upward-facing world planes and ``ground/...`` feature geoms).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, handles: RobotHandles,
                 ground_geoms: tuple[str, ...] = ()) -> None:
        self.model, self.data, self.handles, self.params = model, data, handles, handles.params

        def ident(obj: mujoco.mjtObj, nm: str) -> int:
            i = mujoco.mj_name2id(model, obj, nm)
            if i < 0:
                raise ValueError(f"handles: {obj.name} {nm!r} not found in the model")
            return i

        jid = ident(mujoco.mjtObj.mjOBJ_JOINT, handles.free_joint)
        self._qadr = int(model.jnt_qposadr[jid])
        self._vadr = int(model.jnt_dofadr[jid])
        self._wheel_vadr = [int(model.jnt_dofadr[ident(mujoco.mjtObj.mjOBJ_JOINT, j)])
                            for j in handles.wheel_joints]
        self._act = [ident(mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in handles.actuators]
        self._root = ident(mujoco.mjtObj.mjOBJ_BODY, handles.root_body)
        self._mount = ident(mujoco.mjtObj.mjOBJ_BODY, handles.mount_body)
        self._bodies = {ident(mujoco.mjtObj.mjOBJ_BODY, b) for b in handles.bodies}
        extra = {ident(mujoco.mjtObj.mjOBJ_GEOM, g) for g in ground_geoms}
        self._robot_geom = np.isin(model.geom_bodyid, sorted(self._bodies))
        self._ground = np.zeros(model.ngeom, dtype=bool)
        for g in range(model.ngeom):
            gname = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
            self._ground[g] = (g in extra or gname.startswith(GROUND_PREFIX)
                               or "floor" in gname.lower()) and not self._robot_geom[g]

    # ----------------------------------------------------------------------------- state
    def pose(self) -> tuple[float, float, float]:
        """Planar pose ``(x, y, yaw)``: body origin (floor level under the axle centre) and yaw
        from :func:`decompose_rotation`, m, m, rad."""
        q = self.data.qpos[self._qadr:self._qadr + 3]
        yaw, _, _ = decompose_rotation(self.data.xmat[self._root])
        return float(q[0]), float(q[1]), yaw

    def tilt(self) -> tuple[float, float]:
        """Body tilt ``(tilt_x, tilt_y)`` in radians, as in ``R = Ry(tilt_y) Rx(tilt_x) Rz(yaw)``."""
        _, tx, ty = decompose_rotation(self.data.xmat[self._root])
        return tx, ty

    def camera_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Mount (optical centre) world position ``[3]`` (m) and rotation ``[3, 3]`` (mount to world;
        columns = mount x forward, y left, z up in world coordinates)."""
        return (self.data.xpos[self._mount].copy(), self.data.xmat[self._mount].reshape(3, 3).copy())

    def in_collision(self) -> bool:
        """True if any robot geom touches something other than the ground or the robot itself: a
        wall or furniture. Ground = upward-facing planes, ``ground/...`` feature geoms, geoms whose
        name contains "floor", ``ground_geoms``, and any contact whose normal points up at the robot
        within about 45 deg of vertical (the robot standing on it)."""
        d = self.data
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            r1, r2 = self._robot_geom[g1], self._robot_geom[g2]
            if r1 == r2 or c.dist > 0:
                continue
            other = g2 if r1 else g1
            if self._is_ground(other):
                continue
            # Normal from the other geom towards the robot: pointing up = standing on it.
            up = c.frame[2] if r2 else -c.frame[2]
            if up > 0.7:
                continue
            return True
        return False

    def _is_ground(self, g: int) -> bool:
        if self._ground[g]:
            return True
        return bool(self.model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE
                    and self.data.geom_xmat[g][8] > 0.9)

    # --------------------------------------------------------------------------- commands
    def wheel_speeds(self, v: float, omega: float) -> tuple[float, float]:
        """Wheel angular speeds ``(left, right)`` in rad/s for a command, after clipping ``v`` to
        +-``v_max`` (m/s) and ``omega`` to +-``omega_max`` (rad/s, CCW positive)."""
        for arg, val in (("v", v), ("omega", omega)):
            if isinstance(val, bool) or not isinstance(val, int | float) or not math.isfinite(val):
                raise ValueError(f"{arg} must be a finite number, got {val!r}")
        p = self.params
        v = min(max(float(v), -p.v_max), p.v_max)
        omega = min(max(float(omega), -p.omega_max), p.omega_max)
        half = omega * p.wheel_base / 2
        return (v - half) / p.wheel_radius, (v + half) / p.wheel_radius

    def step_command(self, v: float, omega: float, n_substeps: int) -> None:
        """Hold the command ``(v m/s, omega rad/s)`` for ``n_substeps`` physics steps."""
        if isinstance(n_substeps, bool) or not isinstance(n_substeps, int | np.integer) or n_substeps < 0:
            raise ValueError(f"n_substeps must be a non-negative integer, got {n_substeps!r}")
        left, right = self.wheel_speeds(v, omega)
        self.data.ctrl[self._act[0]] = left
        self.data.ctrl[self._act[1]] = right
        for _ in range(int(n_substeps)):
            mujoco.mj_step(self.model, self.data)

    def drive(self, v: float, omega: float, duration_s: float) -> None:
        """Hold the command ``(v m/s, omega rad/s)`` for ``duration_s`` seconds (rounded to steps)."""
        if isinstance(duration_s, bool) or not isinstance(duration_s, int | float) \
                or not math.isfinite(duration_s) or duration_s < 0:
            raise ValueError(f"duration_s must be a finite number >= 0, got {duration_s!r}")
        self.step_command(v, omega, int(round(duration_s / self.model.opt.timestep)))

    def stop(self, settle_s: float = 0.0) -> None:
        """Command zero wheel speed and optionally let it settle for ``settle_s`` seconds."""
        self.drive(0.0, 0.0, settle_s)

    # ---------------------------------------------------------------------------- placing
    def ground_height(self, x: float, y: float) -> float:
        """Height of the highest ground surface below ``(x, y)``, m (0 if none is hit); other geoms
        (the robot, a ceiling, a table top) are looked through."""
        geomid = np.zeros(1, dtype=np.int32)
        top, down = 20.0, np.array([0.0, 0.0, -1.0])
        for _ in range(64):
            dist = mujoco.mj_ray(self.model, self.data, np.array([x, y, top]), down, _RAY_GROUPS, 1,
                                 -1, geomid)
            if dist < 0:
                return 0.0
            if self._is_ground(int(geomid[0])):
                return top - dist
            top -= dist + 1e-6
        return 0.0

    def set_pose(self, x: float, y: float, yaw: float, settle_s: float = 0.5) -> None:
        """Place the robot at ``(x, y, yaw)`` (m, m, rad) on whatever ground lies there, level, at
        rest, just above the highest surface under its footprint, then let it settle for
        ``settle_s`` seconds with the wheels held (so it comes to rest, tilted if the ground is)."""
        x, y, yaw = _check_pose((x, y, yaw), "(x, y, yaw)")
        if not math.isfinite(settle_s) or settle_s < 0:
            raise ValueError(f"settle_s must be a finite number >= 0, got {settle_s!r}")
        m, d, p = self.model, self.data, self.params
        d.qpos[self._qadr:self._qadr + 3] = [x, y, 40.0]   # out of the way of the rays
        mujoco.mj_kinematics(m, d)
        c, s = math.cos(yaw), math.sin(yaw)
        pts = [(0.0, 0.0), (p.caster_offset, 0.0),
               (0.0, p.wheel_base / 2), (0.0, -p.wheel_base / 2)]
        pts += [(p.radius * math.cos(a), p.radius * math.sin(a)) for a in np.linspace(0, 2 * math.pi, 12)]
        z = max(self.ground_height(x + c * u - s * v, y + s * u + c * v) for u, v in pts)
        d.qpos[self._qadr:self._qadr + 3] = [x, y, z + 0.001]
        d.qpos[self._qadr + 3:self._qadr + 7] = _yaw_quat(yaw)
        d.qvel[self._vadr:self._vadr + 6] = 0.0
        for adr in self._wheel_vadr:
            d.qvel[adr] = 0.0
        d.ctrl[self._act] = 0.0
        mujoco.mj_forward(m, d)
        self.stop(settle_s)
