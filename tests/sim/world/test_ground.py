"""Ground features: geometry (heights by ray casting), validation, and a robot driving over each."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from sim.robot import Robot, add_robot
from sim.world.ground import GROUND_FEATURE_DEFAULTS, add_ground_feature, ground_feature_kinds


def _compile(*features: tuple[str, dict]) -> tuple[mujoco.MjModel, mujoco.MjData, list[list[str]]]:
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.1])
    names = [add_ground_feature(spec, kind, **params) for kind, params in features]
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data, names


def _height(model: mujoco.MjModel, data: mujoco.MjData, x: float, y: float) -> float:
    # Off by 0.1 mm: a ray exactly along a mesh triangle's edge (a face diagonal) can miss it.
    x, y = x + 1.1e-4, y + 0.9e-4
    geomid = np.zeros(1, dtype=np.int32)
    dist = mujoco.mj_ray(model, data, np.array([x, y, 2.0]), np.array([0.0, 0.0, -1.0]), None, 1, -1,
                         geomid)
    return 2.0 - dist


def test_kinds_and_defaults() -> None:
    assert ground_feature_kinds() == ["bump", "carpet", "ramp", "threshold"]
    assert set(GROUND_FEATURE_DEFAULTS) == set(ground_feature_kinds())


def test_ramp_profile_with_plateau_and_descent() -> None:
    ang = math.radians(6.0)
    model, data, names = _compile(("ramp", {"pos": (1.0, 0.5), "angle": ang, "length": 1.0,
                                            "plateau": 0.4, "descent": True}))
    assert names[0] == ["ground/ramp0/up", "ground/ramp0/top", "ground/ramp0/down"]
    rise = math.tan(ang)
    for u, expect in ((0.25, 0.25 * rise), (0.5, 0.5 * rise), (0.9, 0.9 * rise), (1.2, rise),
                      (1.4 + 0.3, 0.7 * rise), (2.5, 0.0)):
        assert _height(model, data, 1.0 + u, 0.5) == pytest.approx(expect, abs=1e-4), u
    assert _height(model, data, 1.5, 0.5 + 0.45) == pytest.approx(0.0)   # outside the 0.8 m width


def test_ramp_by_rise_and_rotated_by_yaw() -> None:
    model, data, _ = _compile(("ramp", {"pos": (0.0, 0.0), "rise": 0.1, "length": 1.0,
                                        "yaw": math.pi / 2}))
    assert _height(model, data, 0.0, 0.5) == pytest.approx(0.05, abs=1e-4)   # ascends along +y
    assert _height(model, data, 0.5, 0.0) == pytest.approx(0.0)


def test_threshold_carpet_bump_heights() -> None:
    model, data, _ = _compile(
        ("threshold", {"pos": (0.0, 1.0), "height": 0.015, "top_width": 0.03, "bevel": 0.03}),
        ("carpet", {"pos": (-2.0, 0.0), "thickness": 0.008, "size": (1.0, 0.6), "yaw": 0.3}),
        ("bump", {"pos": (2.0, 0.0), "height": 0.02, "width": 0.12}))
    assert _height(model, data, 0.0, 1.0) == pytest.approx(0.015, abs=1e-4)
    assert _height(model, data, 0.015 + 0.015, 1.0) == pytest.approx(0.0075, abs=1e-4)  # mid-bevel
    assert _height(model, data, 0.05, 1.0) == pytest.approx(0.0)
    assert _height(model, data, -2.0, 0.0) == pytest.approx(0.008, abs=1e-4)
    assert _height(model, data, -2.0 + 0.45 * math.cos(0.3), 0.45 * math.sin(0.3)) == pytest.approx(0.008)
    assert _height(model, data, 2.0, 0.0) == pytest.approx(0.02, abs=1e-4)
    assert 0.0 < _height(model, data, 2.04, 0.0) < 0.02
    assert _height(model, data, 2.07, 0.0) == pytest.approx(0.0)


def test_carpet_friction_and_colour() -> None:
    model, _, names = _compile(("carpet", {"friction": 1.6, "rgba": (0.2, 0.3, 0.4, 1.0)}))
    g = model.geom(names[0][0])
    assert g.friction[0] == pytest.approx(1.6)
    np.testing.assert_allclose(g.rgba, [0.2, 0.3, 0.4, 1.0], rtol=1e-6)


@pytest.mark.parametrize(("kind", "params", "match"), [
    ("stairs", {}, "kind must be one of"),
    ("ramp", {"slope": 0.1}, r"unknown parameter.*valid"),
    ("ramp", {"angle": 0.1, "rise": 0.1}, "exactly one of angle or rise"),
    ("ramp", {}, "exactly one of angle or rise"),
    ("ramp", {"angle": math.radians(40)}, "angle must lie in"),
    ("threshold", {"height": 0.2}, "height must lie in"),
    ("threshold", {"height": float("nan")}, "height must be a finite number"),
    ("carpet", {"thickness": 0.05}, "thickness must lie in"),
    ("carpet", {"size": (1.0,)}, "size must be"),
    ("bump", {"height": 0.04, "width": 0.05}, "at most half the width"),
    ("bump", {"rgba": (1, 1, 1)}, "rgba must be"),
    ("bump", {"friction": -1}, "friction must be"),
    ("bump", {"pos": (1, 2, 3)}, "pos must be"),
])
def test_bad_parameters_raise(kind: str, params: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        add_ground_feature(mujoco.MjSpec(), kind, **params)


def test_names_are_unique() -> None:
    spec = mujoco.MjSpec()
    assert add_ground_feature(spec, "bump") == ["ground/bump0/segment"]
    assert add_ground_feature(spec, "bump") == ["ground/bump1/segment"]
    add_ground_feature(spec, "carpet", name="rug")
    with pytest.raises(ValueError, match="already used"):
        add_ground_feature(spec, "carpet", name="rug")
    with pytest.raises(ValueError, match="name must be"):
        add_ground_feature(spec, "carpet", name="a/b")


@pytest.mark.parametrize(("kind", "params", "min_tilt_deg"), [
    ("threshold", {"height": 0.012}, 3.0),
    ("carpet", {"thickness": 0.008, "size": (0.8, 1.5)}, 1.5),
    ("bump", {"height": 0.015, "width": 0.12}, 3.0),
    ("ramp", {"angle": math.radians(5.0), "length": 0.8, "plateau": 0.4, "descent": True}, 4.5),
])
def test_robot_drives_over_each_feature_and_tilts(kind: str, params: dict, min_tilt_deg: float) -> None:
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.1])
    x0 = 0.6 if kind == "ramp" else 0.8
    add_ground_feature(spec, kind, pos=(x0, 0.0), **params)
    handles = add_robot(spec, cameras=False)
    model = spec.compile()
    data = mujoco.MjData(model)
    robot = Robot(model, data, handles)
    robot.set_pose(0.0, 0.0, 0.0)
    pitch, collided = [], False
    end = 3.2 if kind == "ramp" else 1.8
    while robot.pose()[0] < end and data.time < 20.0:
        robot.step_command(0.25, 0.0, 5)
        pitch.append(abs(robot.tilt()[1]))
        collided |= robot.in_collision()
    assert robot.pose()[0] >= end, f"stuck at x = {robot.pose()[0]:.3f} m"
    assert not collided
    assert max(pitch) > math.radians(min_tilt_deg)
    assert max(abs(t) for t in robot.tilt()) < math.radians(0.3)    # level again beyond it
