"""The simulated cleaning robot, by job.

- :mod:`sim.robot.model`: :class:`RobotParams` (dimensions, masses, limits), :func:`add_robot`
  (the MJCF model added to a spec) and the :class:`RobotHandles` naming its parts;
- :mod:`sim.robot.controller`: :class:`Robot`, the runtime handle (differential drive, pose, tilt,
  camera pose, placing on the ground, collisions; the one definition of ground);
- :mod:`sim.robot.rotations`: the pose and tilt conventions (:func:`compose_rotation`,
  :func:`decompose_rotation`).
"""

from sim.robot.controller import Robot
from sim.robot.model import RobotHandles, RobotParams, add_robot
from sim.robot.rotations import compose_rotation, decompose_rotation

__all__ = ["Robot", "RobotHandles", "RobotParams", "add_robot", "compose_rotation", "decompose_rotation"]
