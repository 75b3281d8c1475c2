"""World builder: determinism, free poses, the camera rig, the robot hook and ground rebuilds."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from sim.world.builder import RIG_BODY, build_scene


def test_same_seed_same_model_other_seed_differs() -> None:
    a = build_scene("computer-lab").to_xml()
    b = build_scene("computer-lab").to_xml()
    c = build_scene("computer-lab", seed=999).to_xml()
    assert a == b
    assert a != c


def test_extent_default_pose_and_is_free() -> None:
    scene = build_scene("computer-lab")
    assert scene.extent == (0.0, 9.0, 0.0, 7.0)
    x, y, yaw = scene.default_pose
    assert scene.is_free(x, y, 0.2)
    assert not scene.is_free(1.4, 1.1)  # on the first desk
    assert not scene.is_free(-0.5, 3.0)  # outside the room
    assert not scene.is_free(0.05, 3.0, 0.1)  # too close to the wall
    with pytest.raises(ValueError, match="outside the room"):
        scene.check_pose(20.0, 1.0)
    with pytest.raises(ValueError, match="inside furniture"):
        scene.check_pose(1.4, 1.1)


def test_rig_pose_and_tilt() -> None:
    scene = build_scene("gantry-lab")
    m = scene.model
    assert m.vis.global_.offwidth >= 5 * 128 and m.vis.global_.offheight >= 128
    assert m.vis.quality.offsamples == 0
    d = mujoco.MjData(m)
    scene.set_rig_pose(d, 3.0, 2.5, np.deg2rad(30.0), tilt_x=np.deg2rad(5.0))
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, RIG_BODY)
    np.testing.assert_allclose(d.xpos[body], [3.0, 2.5, 0.09])
    front = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, scene.camera_names[1])
    np.testing.assert_allclose(d.cam_xpos[front], [3.0, 2.5, 0.09], atol=1e-9)
    # mount z axis after Rx(5 deg) Rz(30 deg): tilted towards -y by 5 deg
    z = d.xmat[body].reshape(3, 3)[:, 2]
    np.testing.assert_allclose(z, [0.0, -np.sin(np.deg2rad(5)), np.cos(np.deg2rad(5))], atol=1e-9)
    with pytest.raises(ValueError, match="tilt"):
        scene.set_rig_pose(d, 3.0, 2.5, 0.0, tilt_y=np.deg2rad(20.0))


def test_robot_hook_runs_before_compile() -> None:
    seen = []

    def robot(spec: mujoco.MjSpec) -> None:
        seen.append(spec)
        spec.worldbody.add_body(name="robot_base", pos=[1, 1, 0.1]).add_geom(size=[0.1, 0, 0])

    scene = build_scene("home-office", robot=robot)
    assert seen and mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_BODY, "robot_base") >= 0


def test_ground_variants_need_rebuild() -> None:
    scene = build_scene("computer-lab")
    assert {"ramp", "threshold", "carpet", "bump"} <= set(scene.rebuild_variants)
    with pytest.raises(ValueError, match="needs a rebuild"):
        scene.apply_variant(scene.model, "ramp")
    ramp = build_scene("computer-lab", variant="ramp")
    assert mujoco.mj_name2id(ramp.model, mujoco.mjtObj.mjOBJ_BODY, "ground0") >= 0
    assert ramp.model.ngeom > scene.model.ngeom
    ramp.apply_variant(ramp.model, "ramp")  # the built-in one is fine
    custom = build_scene("computer-lab", ground=[{"type": "bump", "pos": [4.5, 2.5], "height": 0.03}])
    # the bump's top reaches its height above the floor
    d = mujoco.MjData(custom.model)
    mujoco.mj_forward(custom.model, d)
    b = mujoco.mj_name2id(custom.model, mujoco.mjtObj.mjOBJ_BODY, "ground0")
    g = np.flatnonzero(custom.model.geom_bodyid == b)[0]
    top = d.geom_xpos[g][2] + custom.model.geom_size[g][0]
    assert top == pytest.approx(0.03)
    with pytest.raises(ValueError, match="height"):
        build_scene("computer-lab", ground=[{"type": "ramp", "pos": [4.5, 2.5], "height": 0.5}])


def test_ramp_top_surface_reaches_height() -> None:
    scene = build_scene(
        "lab", ground=[{"type": "ramp", "pos": [3.0, 3.0], "size": [1.0, 0.8], "height": 0.05}]
    )
    d = mujoco.MjData(scene.model)
    mujoco.mj_forward(scene.model, d)
    # cast rays straight down onto the ramp: 0 at the ends, the full height on the plateau
    hits = []
    for x in (2.52, 2.675, 3.0, 3.325, 3.48):
        geomid = np.zeros(1, np.int32)
        dist = mujoco.mj_ray(
            scene.model, d, np.array([x, 3.0, 1.0]), np.array([0, 0, -1.0]), None, 1, -1, geomid
        )
        hits.append(1.0 - dist)
    assert hits[2] == pytest.approx(0.05, abs=1e-6)
    assert hits[0] < 0.01 and hits[-1] < 0.01
    assert hits[1] == pytest.approx(0.025, abs=2e-3) and hits[3] == pytest.approx(0.025, abs=2e-3)
