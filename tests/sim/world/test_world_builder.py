"""World builder: determinism, free poses, the camera rig, the robot hook, ground features."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import yaml

from scenes import spec_path
from sim.robot import Robot, add_robot
from sim.world.builder import RIG_BODY, build_scene
from sim.world.ground import GROUND_PREFIX
from sim.world.spec import load_spec


def test_same_seed_same_model_other_seed_differs() -> None:
    a = build_scene("computer-lab", lighting="classic").to_xml()
    b = build_scene("computer-lab", lighting="classic").to_xml()
    c = build_scene("computer-lab", seed=999, lighting="classic").to_xml()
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


def _ground_geoms(model: mujoco.MjModel) -> list[int]:
    return [g for g in range(model.ngeom)
            if (mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or "").startswith(GROUND_PREFIX)]


def test_ground_variants_need_rebuild() -> None:
    scene = build_scene("computer-lab")
    assert {"ramp", "threshold", "carpet", "bump"} <= set(scene.rebuild_variants)
    assert not _ground_geoms(scene.model)
    with pytest.raises(ValueError, match="needs a rebuild"):
        scene.apply_variant(scene.model, "ramp")
    ramp = build_scene("computer-lab", variant="ramp")
    names = [mujoco.mj_id2name(ramp.model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in _ground_geoms(ramp.model)]
    assert names == ["ground/ramp0/up", "ground/ramp0/top", "ground/ramp0/down"]
    ramp.apply_variant(ramp.model, "ramp")  # the built-in one is fine
    custom = build_scene("computer-lab", ground=[{"type": "bump", "pos": [4.5, 2.5], "height": 0.02}])
    # the bump's top reaches its height above the floor, and it is ground for ray casts
    d = mujoco.MjData(custom.model)
    mujoco.mj_forward(custom.model, d)
    (g,) = _ground_geoms(custom.model)
    assert custom.model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH
    geomid = np.zeros(1, np.int32)
    dist = mujoco.mj_ray(custom.model, d, np.array([4.5, 2.5, 1.0]), np.array([0, 0, -1.0]),
                         np.array([1, 1, 0, 1, 1, 1], np.uint8), 1, -1, geomid)
    assert int(geomid[0]) == g and 1.0 - dist == pytest.approx(0.02, abs=1e-4)


@pytest.mark.parametrize(("feature", "key", "match"), [
    ({"type": "ramp", "height": 0.5}, "height", "slope <= 8 deg"),
    ({"type": "ramp", "height": 0.05, "angle_deg": 12.0}, "angle_deg", "slope <= 8 deg"),
    ({"type": "ramp", "height": 0.04, "angle_deg": 2.0}, "angle_deg", "size"),
    ({"type": "threshold", "height": 0.02}, "height", "at most 0.018"),
    ({"type": "threshold", "height": 0.015, "bevel": 0.005, "size": [0.05, 0.9]}, "bevel", "40 deg"),
    ({"type": "threshold", "size": [0.05, 0.9]}, "size", "flat top"),
    ({"type": "carpet", "height": 0.02}, "height", "at most 0.015"),
    ({"type": "bump", "height": 0.02, "size": [0.05, 0.9]}, "size", "chord"),
    ({"type": "bump", "bevel": 0.02}, "bevel", "only a threshold"),
    ({"type": "carpet", "height": 0.05, "allow_steep": True}, "height", "thickness must lie in"),
])
def test_bad_ground_features_name_the_file_and_key(tmp_path, feature: dict, key: str, match: str) -> None:
    raw = yaml.safe_load(spec_path("computer-lab").read_text())
    raw["ground"] = [{"pos": [4.5, 2.5], **feature}]
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(ValueError, match=match) as err:
        load_spec(path)
    assert str(err.value).startswith(f"{path}: ground[0].{key}: ")
    with pytest.raises(ValueError, match=rf"build_scene\(ground=\.\.\.\): ground\[0\]\.{key}: "):
        build_scene("computer-lab", ground=[{"pos": [4.5, 2.5], **feature}])


def test_allow_steep_builds_what_the_robot_may_not_cross() -> None:
    scene = build_scene("computer-lab", ground=[
        {"type": "threshold", "pos": [4.5, 2.5], "height": 0.03, "allow_steep": True},
        {"type": "ramp", "pos": [4.5, 4.0], "height": 0.1, "allow_steep": True}])
    names = {mujoco.mj_id2name(scene.model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in _ground_geoms(scene.model)}
    assert {"ground/threshold0/bar", "ground/ramp1/up"} <= names


def test_ramp_top_surface_reaches_height() -> None:
    # centred on pos, 1.0 m long: 0.35 m up (7.8 deg), a 0.3 m plateau, 0.35 m down
    scene = build_scene(
        "lab", ground=[{"type": "ramp", "pos": [3.0, 3.0], "size": [1.0, 0.8], "height": 0.048}]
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
    assert hits[2] == pytest.approx(0.048, abs=1e-6)
    assert hits[0] < 0.01 and hits[-1] < 0.01
    assert hits[1] == pytest.approx(0.024, abs=2e-3) and hits[3] == pytest.approx(0.024, abs=2e-3)


@pytest.mark.parametrize("variant", ["ramp", "threshold", "carpet", "bump"])
def test_robot_drives_across_each_ground_variant_and_tilts(variant: str) -> None:
    """The robot, driven straight (0.25 m/s) across the variant's feature as the environments
    build it (batched visuals, robot hook), gets across without a collision and tilts on it."""
    holder = []
    scene = build_scene("computer-lab", variant=variant,
                        robot=lambda spec: holder.append(add_robot(spec, "robot", cameras=False)))
    model = scene.model
    data = mujoco.MjData(model)
    robot = Robot(model, data, holder[0])
    mujoco.mj_forward(model, data)
    geoms = _ground_geoms(model)
    assert geoms
    # batching leaves the features alone: colliding meshes in group 0, in no merged mesh
    assert all(model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH and model.geom_group[g] == 0
               and model.geom_contype[g] for g in geoms)
    assert not {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in geoms} & set(scene.batched)
    lo, hi = [], []
    for g in geoms:
        centre = data.geom_xpos[g] + data.geom_xmat[g].reshape(3, 3) @ model.geom_aabb[g, :3]
        half = np.abs(data.geom_xmat[g].reshape(3, 3)) @ model.geom_aabb[g, 3:]
        lo.append(centre - half)
        hi.append(centre + half)
    x0, x1 = min(p[0] for p in lo), max(p[0] for p in hi)
    top = max(p[2] for p in hi)
    y = scene.default_pose[1]
    assert robot.ground_height((x0 + x1) / 2, y) == pytest.approx(top, abs=1e-3)  # ground, not obstacle
    robot.set_pose(x0 - 0.3, y, 0.0)
    pitch, collided = [], False
    while robot.pose()[0] < x1 + 0.3 and data.time < 20.0:
        robot.step_command(0.25, 0.0, 5)
        if x0 - 0.2 < robot.pose()[0] < x1 + 0.2:
            pitch.append(abs(robot.tilt()[1]))
        collided |= robot.in_collision()
    assert robot.pose()[0] >= x1 + 0.3, f"stuck at x = {robot.pose()[0]:.3f} m ({x0:.2f} .. {x1:.2f})"
    assert not collided
    assert max(pitch) > np.deg2rad(3.0)
    assert abs(robot.pose()[1] - y) < 0.05
    robot.stop(0.3)
    assert max(abs(t) for t in robot.tilt()) < np.deg2rad(0.3)  # level again beyond it
