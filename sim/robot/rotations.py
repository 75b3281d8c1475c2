"""Orientation and planar-pose conventions of the robot (DESIGN.md "Conventions").

Robot pose ``(x, y, yaw)`` plus tilt = rotation about world x, then about world y: the body's world
rotation is

    ``R = Ry(tilt_y) @ Rx(tilt_x) @ Rz(yaw)``

i.e. yaw the robot about z, then tilt it about the world x axis, then about the world y axis
(rotations about fixed world axes compose by left multiplication). :func:`compose_rotation` and
:func:`decompose_rotation` convert; a robot driving up a ramp that ascends along world +x pitches
nose-up, which is ``tilt_y < 0`` (a negative rotation about world y lifts +x).

Units: metres, radians.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["compose_rotation", "decompose_rotation", "up_in_body", "check_pose", "yaw_quat"]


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


def up_in_body(yaw: float, tilt_x: float = 0.0, tilt_y: float = 0.0) -> np.ndarray:
    """World up ``+z`` in the body frame (x forward, y left, z up) of a body at ``yaw`` tilted by
    ``tilt_x``, ``tilt_y`` (radians, :func:`compose_rotation`): float64 ``[3]`` unit vector, what an
    accelerometer at rest on the body measures; ``(0, 0, 1)`` on level ground."""
    return compose_rotation(yaw, tilt_x, tilt_y)[2].copy()


def check_pose(pose: tuple[float, float, float], arg: str = "pose") -> tuple[float, float, float]:
    """``pose`` as three finite floats ``(x, y, yaw)`` (m, m, rad); ``ValueError`` naming ``arg``."""
    vals = np.asarray(pose, dtype=np.float64).ravel()
    if vals.shape != (3,) or not np.all(np.isfinite(vals)):
        raise ValueError(f"{arg} must be (x, y, yaw) finite numbers (m, m, rad), got {pose!r}")
    return float(vals[0]), float(vals[1]), float(vals[2])


def yaw_quat(yaw: float) -> list[float]:
    """MuJoCo quaternion ``[w, x, y, z]`` of a rotation by ``yaw`` (rad) about z."""
    return [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
