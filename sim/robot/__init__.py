"""The simulated cleaning robot: parameters, MJCF model, differential drive, pose and collisions."""

from sim.robot.cleaning_robot import (
    Robot,
    RobotHandles,
    RobotParams,
    add_robot,
    compose_rotation,
    decompose_rotation,
)

__all__ = ["Robot", "RobotHandles", "RobotParams", "add_robot", "compose_rotation", "decompose_rotation"]
