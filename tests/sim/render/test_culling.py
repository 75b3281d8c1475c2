"""Per-face frustum culling (sim.render.culling): same pixels as without it (for single-output
renders, culled to the pixels their map reads, the same output), and only geoms that truly lie
outside a face's frustum are skipped."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from sim.render.culling import CULLED_TYPES, FaceCuller, sampled_bounds
from sim.render.renderer import PanoramaRenderer
from sim.robot import Robot, add_robot
from sim.world.builder import build_scene

# Robot poses in computer-lab (x, y, yaw[, tilt about x, rad]): the room centre, close to a wall,
# facing a corner, tilted (as on a ramp: the faces' frusta tilt with the body).
POSES = [(4.5, 3.5, 0.3), (1.2, 2.0, 2.6), (6.8, 5.2, -0.9), (3.0, 4.0, 1.1, 0.2)]
FACE = 64


@pytest.fixture(scope="module")
def lab():
    """computer-lab with the robot (classic lighting: no bake), its model, data and camera names."""
    holder = []
    scene = build_scene("computer-lab", robot=lambda spec: holder.append(add_robot(spec, "robot")),
                        face_size=FACE, lighting="classic")
    data = mujoco.MjData(scene.model)
    return scene.model, data, Robot(scene.model, data, holder[0]), list(holder[0].camera_names)


def _place(robot: Robot, model, data, pose) -> None:
    robot.set_pose(*pose[:3], settle_s=0.0)
    if len(pose) > 3:  # tilt the free joint's orientation about the world x axis
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, robot.handles.free_joint)
        q = data.qpos[model.jnt_qposadr[jid] + 3:model.jnt_qposadr[jid] + 7]
        tilt = np.array([np.cos(pose[3] / 2), np.sin(pose[3] / 2), 0.0, 0.0])
        mujoco.mju_mulQuat(q, tilt, q.copy())
    mujoco.mj_forward(model, data)


SINGLE = [("pano288", {}), ("pano288", {"prefilter": True}), ("pano384", {"equalize": True}),
          ("pano384full", {"dtype": "float32"}), ("fisheye", {})]


def _renders(r: PanoramaRenderer, data) -> dict[str, np.ndarray]:
    """Every output kind: several formats from one cube, depth, ids, the cube itself, and the
    single-output renders (which cull to the pixels their map reads)."""
    out = r.render_many(data, ["pano288", "pano384", "fisheye"])
    out["depth"] = r.render_depth(data, "pano384")
    out["segmentation"] = r.render_segmentation(data, "pano288")
    out["cube"] = r.render_cube(data).copy()
    full = r.culled.copy()
    for fmt, kw in SINGLE:
        out[f"{fmt} {kw}"] = r.render(data, fmt, **kw)
        if fmt == "pano288" and not kw:
            out["culled"] = (full, r.culled.copy())
    return out


def test_culled_renders_are_bit_identical(lab):
    model, data, robot, names = lab
    with PanoramaRenderer(model, names, face_size=FACE, cull=False) as plain:
        ref = []
        for pose in POSES:
            _place(robot, model, data, pose)
            ref.append(_renders(plain, data))
        assert not plain.culled.any()
    with PanoramaRenderer(model, names, face_size=FACE, crop_faces=False) as culling:
        for pose, want in zip(POSES, ref, strict=True):
            _place(robot, model, data, pose)
            got = _renders(culling, data)
            full, region = got.pop("culled")
            # Every face skipped something (else this test would prove nothing), and a pano288
            # render (which reads no pixel below the horizon) skipped more than a full cube.
            assert (full > 0).all(), full
            assert (region >= full).all() and region.sum() > full.sum(), (full, region)
            want.pop("culled")
            for key in want:
                assert np.array_equal(got[key], want[key]), f"{key} differs at pose {pose}"


def test_cropped_faces_read_the_same_pixels_but_for_a_few_edges(lab):
    """``crop_faces``: each face drawn through the part of its frustum its map reads, into a
    viewport of those pixels. The pixels read match the full face's but for rasterisation
    rounding at a few edges; the panorama matches to within those; other outputs are unchanged."""
    model, data, robot, names = lab
    with PanoramaRenderer(model, names, face_size=FACE, crop_faces=False) as full, \
            PanoramaRenderer(model, names, face_size=FACE, crop_faces=True) as crop:
        rmap = full._target("pano288", 0)[0]
        rects = full._reads(rmap)[2]
        assert crop._reads(crop._target("pano288", 0)[0])[2].tolist() == rects.tolist()
        for pose in POSES:
            _place(robot, model, data, pose)
            want = full.render_cube(data, region=rmap).copy()
            got = crop.render_cube(data, region=crop._target("pano288", 0)[0]).copy()
            n = differ = 0
            for k, (c0, c1, r0, r1) in enumerate(rects.tolist()):
                a = want[r0:r1, k * FACE + c0:k * FACE + c1].astype(int)
                b = got[r0:r1, k * FACE + c0:k * FACE + c1].astype(int)
                n += a.shape[0] * a.shape[1]
                differ += int((a != b).any(axis=-1).sum())
            assert n > 0 and differ <= 0.005 * n, (pose, differ, n)
            pano_full, pano_crop = full.render(data, "pano288"), crop.render(data, "pano288")
            assert np.mean(np.abs(pano_full.astype(float) - pano_crop.astype(float))) < 0.2
            assert np.array_equal(crop.render_cube(data), full.render_cube(data))  # no region: whole faces
            assert np.array_equal(crop.render_depth(data, "pano384"), full.render_depth(data, "pano384"))


def test_shadowed_renderer_does_not_cull(lab):
    model, data, robot, names = lab
    _place(robot, model, data, POSES[0])
    with PanoramaRenderer(model, names, face_size=FACE, shadows=True) as r:
        r.render_cube(data)
        assert not r.culled.any()


def _drawn_points(model: mujoco.MjModel, data: mujoco.MjData, g: int) -> np.ndarray:
    """World points that bound what geom ``g`` draws: a mesh's vertices, or dense samples on the
    surface of a sphere, cylinder or box (float64 ``[n, 3]``)."""
    kind = int(model.geom_type[g])
    if kind == mujoco.mjtGeom.mjGEOM_MESH:
        m = int(model.geom_dataid[g])
        a, n = model.mesh_vertadr[m], model.mesh_vertnum[m]
        local = np.asarray(model.mesh_vert[a:a + n], dtype=np.float64)
    else:
        rng = np.random.default_rng(g)
        u = rng.normal(size=(400, 3))
        size = model.geom_size[g]
        if kind == mujoco.mjtGeom.mjGEOM_BOX:
            local = np.clip(u, -1, 1) * size
        elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
            u[:, :2] /= np.linalg.norm(u[:, :2], axis=1, keepdims=True)
            local = np.column_stack([u[:, :2] * size[0], np.clip(u[:, 2], -1, 1) * size[1]])
        else:  # sphere, ellipsoid
            u /= np.linalg.norm(u, axis=1, keepdims=True)
            local = u * (size if kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID else size[0])
    return data.geom_xpos[g] + local @ data.geom_xmat[g].reshape(3, 3).T


def test_culled_geoms_lie_outside_the_exact_frustum(lab):
    """Every geom reported outside a face has all its drawn points outside one plane of that
    face's exact frustum (no margin): the culling is conservative."""
    model, data, robot, names = lab
    cams = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, n) for n in names]
    fovy = float(model.cam_fovy[cams[0]])
    znear = model.vis.map.znear * model.stat.extent
    culler = FaceCuller(model, cams, fovy)
    ids = np.array([g for g in range(model.ngeom) if model.geom_type[g] in CULLED_TYPES
                    and model.geom_group[g] <= 2])
    t = math.tan(math.radians(fovy) / 2)
    n_out = 0
    for pose in POSES:
        _place(robot, model, data, pose)
        out = culler.outside(data, ids, znear)
        assert out.shape == (5, len(ids))
        for k, cid in enumerate(cams):
            for j in np.flatnonzero(out[k]):
                rel = _drawn_points(model, data, ids[j]) - data.cam_xpos[cid]
                p = rel @ data.cam_xmat[cid].reshape(3, 3)  # camera frame
                x, y, fwd = p[:, 0], p[:, 1], -p[:, 2]
                planes = [x > t * fwd, x < -t * fwd, y > t * fwd, y < -t * fwd, fwd < znear]
                assert any(np.all(side) for side in planes), (pose, k, ids[j])
                n_out += 1
    assert n_out > 100  # many geoms were culled


def test_sampled_bounds_cover_every_tap():
    """The bounds hold each read pixel (the map's top-left tap and its three neighbours), a tap
    across a face seam counts for the next face, and unread faces are NaN."""
    s, fovy = 16, 95.0
    t = math.tan(math.radians(fovy) / 2)
    map1 = np.array([[[2 * s + 3, 5], [2 * s + 10, 12]]], dtype=np.int16)  # [1, 2, (x, y)]
    b = sampled_bounds(map1, s, fovy)
    assert np.isnan(b[[0, 1, 3, 4]]).all()
    np.testing.assert_allclose(b[2], (np.array([3, 12, 5, 14]) / s * 2 - 1) * t)
    seam = sampled_bounds(np.array([[[3 * s - 1, 0]]], dtype=np.int16), s, fovy)
    np.testing.assert_allclose(seam[3], (np.array([0, 1, 0, 2]) / s * 2 - 1) * t)
    np.testing.assert_allclose(seam[2], (np.array([s - 1, s, 0, 2]) / s * 2 - 1) * t)
    assert np.isnan(sampled_bounds(np.full((2, 2, 2), -10, np.int16), s, fovy)).all()


def test_hiding_swaps_only_the_masked_geoms_and_restores_them(lab):
    model, data, robot, names = lab
    _place(robot, model, data, POSES[0])
    scn = mujoco.MjvScene(model, maxgeom=4 * model.ngeom + 100)
    mujoco.mjv_updateScene(model, data, mujoco.MjvOption(), mujoco.MjvPerturb(), mujoco.MjvCamera(),
                           mujoco.mjtCatBit.mjCAT_ALL, scn)
    geoms = scn.geoms[:scn.ngeom]
    types = [g.type for g in geoms]
    none = int(mujoco.mjtGeom.mjGEOM_NONE)
    rng = np.random.default_rng(0)
    with FaceCuller.hiding(geoms) as hide:
        for _ in range(4):
            mask = rng.random(len(geoms)) < 0.5
            hide(mask)
            assert [g.type for g in geoms] == [none if m else t for m, t in zip(mask, types, strict=True)]
        with pytest.raises(ValueError, match="mask must have shape"):
            hide(mask[:-1])
    assert [g.type for g in geoms] == types
