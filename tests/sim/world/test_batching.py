"""Batching static visual geometry (sim.world.batching): fewer draws, same images, same ids."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from sim.render.renderer import PanoramaRenderer
from sim.world.batching import (
    BATCH_GROUP,
    ORIGINAL_GROUP,
    box_part,
    cylinder_part,
    primitive_part,
    sphere_part,
)
from sim.world.builder import build_scene

FACE = 64
SCENE = "computer-lab"


@pytest.fixture(scope="module")
def scenes():
    return {b: build_scene(SCENE, face_size=FACE, batch_static=b, lighting="classic") for b in (True, False)}


def _render(scene, variant: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    data = mujoco.MjData(scene.model)
    if variant is not None:
        scene.apply_variant(data, variant)
    x, y, yaw = scene.default_pose
    scene.set_rig_pose(data, x, y, np.deg2rad(yaw))
    with PanoramaRenderer(scene.model, list(scene.camera_names), face_size=FACE) as r:
        return r.render(data, "pano384full"), r.render_segmentation(data, "pano384full")


def _keys(model: mujoco.MjModel, seg: np.ndarray) -> np.ndarray:
    """Segmentation as (body name / geom index within the body): comparable across models."""
    names = [
        f"{mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b)}/{g - model.body_geomadr[b]}"
        for g, b in enumerate(model.geom_bodyid)
    ]
    return np.array([*names, "none"])[seg]


def _outward(part) -> None:
    tri = part.vert[part.face]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert np.all(np.linalg.norm(n, axis=1) > 0)
    assert np.all(np.einsum("ij,ij->i", n, tri.mean(axis=1)) > 0)  # convex, centred: faces outward
    stored = part.normal[part.face].mean(axis=1)
    assert np.all(np.einsum("ij,ij->i", n, stored) > 0)  # winding agrees with the normals
    assert np.allclose(np.linalg.norm(part.normal, axis=1), 1.0)


def test_tessellations_are_closed_and_outward() -> None:
    vis = mujoco.MjModel.from_xml_string("<mujoco/>").vis
    box = box_part(np.array([1.0, 0.3, 0.1]), 4, edge=0.5)
    _outward(box)
    assert len(box.face) == 2 * (16 + 16 + 4 + 4 + 4 + 4)  # 4 cells along edges > 0.5 m
    _outward(sphere_part(np.array([0.3, 0.2, 0.25]), vis))
    _outward(cylinder_part(0.03, 0.3, vis))
    capsule, ref = primitive_part(int(mujoco.mjtGeom.mjGEOM_CAPSULE), np.array([0.1, 0.2, 0.0]), vis)
    _outward(capsule)
    assert np.allclose(ref, [0.1, 0.1, 0.2])
    assert capsule.vert[:, 2].max() == pytest.approx(0.3)
    top = box.normal[:, 2] == 1.0  # MuJoCo's box list: u = (x + 1) / 2, v = (1 - y) / 2 (unit)
    expect = np.stack([(box.vert[top, 0] + 1) / 2, (1 - box.vert[top, 1] / 0.3) / 2], -1)
    assert np.allclose(box.uv[top], expect)


def test_few_meshes_and_originals_kept(scenes) -> None:
    batched, plain = scenes[True].model, scenes[False].model
    meshes = [mujoco.mj_name2id(batched, mujoco.mjtObj.mjOBJ_GEOM, n) for n in scenes[True].batched]
    assert 0 < len(meshes) < plain.ngeom / 4
    assert batched.ngeom == plain.ngeom + len(meshes)
    assert np.all(batched.geom_type[meshes] == mujoco.mjtGeom.mjGEOM_MESH)
    assert np.all(batched.geom_contype[meshes] == 0) and np.all(batched.geom_conaffinity[meshes] == 0)
    assert np.all(batched.geom_group[meshes] == BATCH_GROUP)
    # every original geom is still there, colliding as before, only moved to group 3 if merged
    originals = np.setdiff1d(np.arange(batched.ngeom), meshes)
    assert np.sum(batched.geom_group[originals] == ORIGINAL_GROUP) > 0.9 * plain.ngeom
    for key in ("geom_type", "geom_size", "geom_contype", "geom_conaffinity", "geom_bodyid", "geom_matid"):
        assert np.array_equal(getattr(batched, key)[originals], getattr(plain, key)), key
    assert np.allclose(batched.body_mass, plain.body_mass)
    d0, d1 = mujoco.MjData(plain), mujoco.MjData(batched)
    mujoco.mj_forward(plain, d0)
    mujoco.mj_forward(batched, d1)
    assert np.allclose(d1.geom_xpos[originals], d0.geom_xpos)
    assert scenes[True].footprints == scenes[False].footprints
    assert scenes[True].is_free(*scenes[True].default_pose[:2], 0.2)


def test_chair_meshes_move_with_their_chair(scenes) -> None:
    model = scenes[True].model
    chair = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, scenes[True].index.chairs[0])
    own = [g for g in range(model.geom_bodyid.size) if model.geom_bodyid[g] == chair]
    assert any(model.geom_group[g] == BATCH_GROUP for g in own)
    assert all(model.geom_group[g] in (BATCH_GROUP, ORIGINAL_GROUP) for g in own)


@pytest.mark.parametrize("variant", [None, "chairs-moved", "night"])
def test_renders_equivalent_and_segmentation_ids_unchanged(scenes, variant) -> None:
    img1, seg1 = _render(scenes[True], variant)
    img0, seg0 = _render(scenes[False], variant)
    diff = np.abs(img1.astype(int) - img0.astype(int))
    assert diff.mean() < 2.0
    limit = 0.02 if variant == "night" else 0.01  # night: a spot light's cone edge across faces
    assert np.mean(diff.max(axis=-1) > 8) < limit
    model = scenes[True].model
    mesh_ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in scenes[True].batched]
    assert not np.isin(seg1, mesh_ids).any()
    agree = _keys(scenes[True].model, seg1) == _keys(scenes[False].model, seg0)
    assert agree.mean() > 0.995


def test_seeded_determinism_xml_and_bit_identical_renders(tmp_path) -> None:
    first, again = (build_scene(SCENE, face_size=FACE, lighting="classic") for _ in range(2))
    xml = again.to_xml()
    assert xml == first.to_xml()
    assert np.array_equal(_render(again)[0], _render(first)[0])
    path = tmp_path / "scene.xml"
    path.write_text(xml)
    loaded = mujoco.MjModel.from_xml_path(str(path))
    assert loaded.ngeom == again.model.ngeom and loaded.nmesh == len(again.batched)


def test_test_room_unchanged_groups() -> None:
    from sim.render.bench import build_test_room

    model, _ = build_test_room(32)
    assert np.all(model.geom_group == 0)
