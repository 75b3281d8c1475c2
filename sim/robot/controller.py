"""The runtime handle of a compiled robot: drive, pose and tilt sensing, placing, collisions.

:class:`Robot` wraps a model with a robot built by :func:`sim.robot.model.add_robot`: place it
(:meth:`Robot.set_pose`), drive it with ``(v, omega)`` commands, read its planar pose, its tilt
(:mod:`sim.robot.rotations`), the camera pose and whether it touches an obstacle.

Ground (the one definition, used for placing and for collisions; :meth:`Robot.is_ground`): a
geom that is not part of the robot and is named ``ground/...`` (:mod:`sim.world.ground` features:
ramps, thresholds, carpets, bumps), has "floor" in its name, is one of the ``ground_geoms`` given
to :class:`Robot`, or is a plane whose normal points up (within about 25 deg). A contact with
anything else is a collision unless its normal points up at the robot within about 45 deg (the
robot standing on it).

Units: metres, radians, seconds, m/s, rad/s.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from sim.robot.model import RobotHandles
from sim.robot.rotations import check_pose, decompose_rotation, yaw_quat
from sim.world.ground import GROUND_PREFIX

__all__ = ["Robot"]


# Ray casts skip geom group 2: the visual-only meshes that sim.world.batching merges static
# geometry into; they coincide with the original primitives (group 3), which the rays do hit.
_RAY_GROUPS = np.array([1, 1, 0, 1, 1, 1], dtype=np.uint8)


class Robot:
    """Controller for a robot built by :func:`sim.robot.model.add_robot` in a compiled model.

    Args:
        model: the compiled model.
        data: its data (stepped in place).
        handles: what :func:`~sim.robot.model.add_robot` returned.
        ground_geoms: extra geom names that count as ground (:meth:`is_ground`) besides
            upward-facing planes, "floor" geoms and ``ground/...`` feature geoms.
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
        wheel_ids = [ident(mujoco.mjtObj.mjOBJ_JOINT, j) for j in handles.wheel_joints]
        self._wheel_vadr = [int(model.jnt_dofadr[j]) for j in wheel_ids]
        self._wheel_qadr = [int(model.jnt_qposadr[j]) for j in wheel_ids]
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

    def wheel_travel(self) -> np.ndarray:
        """What the wheel encoders measure: the distance each wheel has rolled, ``(left, right)``,
        float64 ``[2]`` in metres (wheel angle times wheel radius; positive forward), counted from
        the last :func:`mujoco.mj_resetData` (placing the robot does not reset it). A wheel that
        stalls against an obstacle (the motors are torque-limited) stops counting; a wheel that
        spins without grip counts on."""
        return self.data.qpos[self._wheel_qadr].astype(np.float64) * self.params.wheel_radius

    def camera_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Mount (optical centre) world position ``[3]`` (m) and rotation ``[3, 3]`` (mount to world;
        columns = mount x forward, y left, z up in world coordinates)."""
        return (self.data.xpos[self._mount].copy(), self.data.xmat[self._mount].reshape(3, 3).copy())

    def in_collision(self) -> bool:
        """True if any robot geom touches something other than the ground (:meth:`is_ground`) or
        the robot itself: a wall or furniture. A contact whose normal points up at the robot
        within about 45 deg of vertical (the robot standing on it) is no collision either."""
        d = self.data
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom1), int(c.geom2)
            r1, r2 = self._robot_geom[g1], self._robot_geom[g2]
            if r1 == r2 or c.dist > 0:
                continue
            other = g2 if r1 else g1
            if self.is_ground(other):
                continue
            # Normal from the other geom towards the robot: pointing up = standing on it.
            up = c.frame[2] if r2 else -c.frame[2]
            if up > 0.7:
                continue
            return True
        return False

    def is_ground(self, g: int) -> bool:
        """Whether geom ``g`` is ground (the module docstring's definition), with the planes'
        orientation of the current ``data``."""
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
            if self.is_ground(int(geomid[0])):
                return top - dist
            top -= dist + 1e-6
        return 0.0

    def set_pose(self, x: float, y: float, yaw: float, settle_s: float = 0.5) -> None:
        """Place the robot at ``(x, y, yaw)`` (m, m, rad) on whatever ground lies there, level, at
        rest, just above the highest surface under its footprint, then let it settle for
        ``settle_s`` seconds with the wheels held (so it comes to rest, tilted if the ground is)."""
        x, y, yaw = check_pose((x, y, yaw), "(x, y, yaw)")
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
        d.qpos[self._qadr + 3:self._qadr + 7] = yaw_quat(yaw)
        d.qvel[self._vadr:self._vadr + 6] = 0.0
        for adr in self._wheel_vadr:
            d.qvel[adr] = 0.0
        d.ctrl[self._act] = 0.0
        mujoco.mj_forward(m, d)
        self.stop(settle_s)
