"""The simulated differential-drive cleaning robot: its parameters and its MJCF model.

:func:`add_robot` adds a Roomba-class vacuum to a :class:`mujoco.MjSpec`: a 33 cm wide
cylindrical shell (top at 8 cm; its underside steps in to a 28 cm belly 2.2 cm above the floor, so
it can pitch about 9 deg on flat ground before scraping) on a free joint, two driven wheels
(hinge joints with velocity actuators, 3.5 cm radius, 23 cm apart) and one frictionless front
caster sphere (a three-point stance, centre of mass between the axle and the
caster, as on a Roomba), so it rests level on flat ground and tilts physically on ramps,
thresholds, carpets and bumps (:mod:`sim.world.ground`). A fixed camera mount body on top carries the
five cube-face cameras (:func:`sim.render.cube_rig.add_cube_cameras`) with the optical centre
9 cm above the floor; the mount frame is x forward, y left, z up. :class:`RobotParams` holds the
dimensions and limits, :class:`RobotHandles` the names of the parts that
:class:`sim.robot.controller.Robot` drives and senses.

Units: metres, kilograms, radians, seconds, m/s, rad/s, N m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco

from sim.robot.rotations import check_pose, yaw_quat

__all__ = ["RobotParams", "RobotHandles", "add_robot"]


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
    x, y, yaw = check_pose(pose)
    if configure_solver:
        spec.option.timestep = 0.002
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
        spec.option.impratio = max(float(spec.option.impratio), 10.0)   # stiff friction: little creep
        spec.option.noslip_iterations = max(int(spec.option.noslip_iterations), 3)

    solref = [0.008, 1.0]
    root = spec.worldbody.add_body(name=name, pos=[x, y, 0.0], quat=yaw_quat(yaw))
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
