"""Markers at known 3D positions appear where the camera model / panorama format predicts."""

from __future__ import annotations

import cv2
import mujoco
import numpy as np
import pytest

from sim.camera.models import EquidistantFisheye
from sim.render.cube_rig import FACE_NAMES, add_cube_cameras, configure_visual, face_pixel
from sim.render.renderer import PanoramaRenderer
from vpr.data.formats import get_format

DIST = 3.0
RADIUS = 0.09  # ~1.7 deg angular radius at 3 m
# (azimuth, elevation) in degrees in the world frame: near the horizon, ~70 deg up, near seams.
MARKERS = [(10, 2), (45, 20), (90, 45), (135, 70), (200, 35), (270, 10), (315, 44), (160, 5),
           (30, 56), (240, 62), (100, 12), (350, 30)]
RING_ELEV = 20.0
RING = [(az, RING_ELEV) for az in range(0, 360, 30)]
TOL_DEG = 0.5


def _unit(az_deg: float, el_deg: float) -> np.ndarray:
    az, el = np.deg2rad(az_deg), np.deg2rad(el_deg)
    return np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])


def _world(markers: list[tuple[float, float]]) -> tuple[mujoco.MjModel, list[str]]:
    spec = mujoco.MjSpec()
    configure_visual(spec, 128)
    spec.visual.headlight.active = 0
    mat = spec.add_material(name="glow", emission=1.0, rgba=[1, 1, 1, 1])
    for k, (az, el) in enumerate(markers):
        spec.worldbody.add_geom(name=f"m{k}", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[RADIUS, 0, 0],
                                pos=DIST * _unit(az, el), material=mat.name, contype=0,
                                conaffinity=0)
    mount = spec.worldbody.add_body(name="mount", pos=[0, 0, 0], mocap=True)
    names = add_cube_cameras(mount, "cam_")
    return spec.compile(), names


def _tilt(tx_deg: float, ty_deg: float) -> np.ndarray:
    """Rotation about world x by tx, then about world y by ty."""
    tx, ty = np.deg2rad(tx_deg), np.deg2rad(ty_deg)
    rx = np.array([[1, 0, 0], [0, np.cos(tx), -np.sin(tx)], [0, np.sin(tx), np.cos(tx)]])
    ry = np.array([[np.cos(ty), 0, np.sin(ty)], [0, 1, 0], [-np.sin(ty), 0, np.cos(ty)]])
    return ry @ rx


def _blobs(img: np.ndarray) -> list[tuple[float, float]]:
    """Intensity-weighted centroids (x, y) of bright blobs; blobs touching column 0 and w-1 joined."""
    grey = img if img.ndim == 2 else img.max(axis=2)
    w = grey.shape[1]
    ext = np.concatenate([grey, grey], axis=1)  # two turns: every blob once whole
    n, lab = cv2.connectedComponents((ext > 40).astype(np.uint8))
    out = []
    for i in range(1, n):
        ys, xs = np.nonzero(lab == i)
        wts = ext[ys, xs].astype(np.float64)
        cx, cy = (xs * wts).sum() / wts.sum(), (ys * wts).sum() / wts.sum()
        if 1 <= xs.min() <= w and xs.max() < 2 * w - 1:  # each blob exactly once
            out.append((cx % w, cy))
    return out


def _pano_dirs(fmt, blobs) -> np.ndarray:
    el = np.interp([b[1] for b in blobs], np.arange(fmt.height), fmt.elevations)
    az = 2 * np.pi * np.array([b[0] for b in blobs]) / fmt.width
    return np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], axis=1)


def _match(found: np.ndarray, expected: np.ndarray) -> np.ndarray:
    """Angular error (deg) of each expected direction to the nearest found one."""
    cos = np.clip(expected @ found.T, -1, 1)
    return np.rad2deg(np.arccos(cos.max(axis=1)))


@pytest.fixture(scope="module")
def rig():
    model, names = _world(MARKERS + RING)
    data = mujoco.MjData(model)
    with PanoramaRenderer(model, names, face_size=128) as r:
        yield model, data, r


def _expected(rot: np.ndarray, markers) -> np.ndarray:
    return np.array([rot.T @ _unit(az, el) for az, el in markers])


@pytest.mark.parametrize("tilt", [(0, 0), (5, 0), (10, 0), (0, 5), (0, 10), (7, 7)])
@pytest.mark.parametrize("fmt_name", ["pano288", "pano384", "fisheye"])
def test_markers_at_predicted_directions(rig, tilt, fmt_name):
    model, data, r = rig
    rot = _tilt(*tilt)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rot.reshape(-1))
    data.mocap_quat[0] = quat
    mujoco.mj_forward(model, data)
    img = r.render(data, fmt_name)
    exp = _expected(rot, MARKERS + RING)
    margin = np.deg2rad(3.0)
    if fmt_name == "fisheye":
        cam = r.camera
        blobs = _fisheye_blobs(img)
        found = cam.unproject(np.array(blobs))
        theta = np.arccos(np.clip(exp[:, 2], -1, 1))
        keep = theta < np.deg2rad(cam.fov_deg / 2) - margin
    else:
        fmt = get_format(fmt_name)
        found = _pano_dirs(fmt, _blobs(img))
        el = np.arcsin(exp[:, 2])
        keep = (el < fmt.elevations[0] - margin) & (el > fmt.elevations[-1] + margin)
    assert keep.sum() >= 8
    err = _match(found, exp[keep])
    assert err.max() < TOL_DEG, f"{fmt_name} tilt {tilt}: errors {np.round(err, 3)}"


def _fisheye_blobs(img: np.ndarray) -> list[tuple[float, float]]:
    grey = img.max(axis=2)
    n, lab, _, _ = cv2.connectedComponentsWithStats((grey > 40).astype(np.uint8))
    out = []
    for i in range(1, n):
        ys, xs = np.nonzero(lab == i)
        wts = grey[ys, xs].astype(np.float64)
        out.append(((xs * wts).sum() / wts.sum(), (ys * wts).sum() / wts.sum()))
    return out


def test_upright_orientation(rig):
    """Row 0 = highest elevation; column 0 = forward; azimuth counter-clockwise (left = w/4)."""
    model, data, r = rig
    data.mocap_quat[0] = [1, 0, 0, 0]
    mujoco.mj_forward(model, data)
    fmt = get_format("pano288")
    blobs = _blobs(r.render(data, fmt))
    by_col = {round(b[0] / fmt.width * 360) % 360: b[1] for b in blobs}
    assert 90 in by_col and 270 in by_col  # markers (90, 45) and (270, 10)
    assert by_col[90] < by_col[270]  # the higher marker has the smaller row
    fish = r.render(data, "fisheye")
    left = EquidistantFisheye().project(_unit(90, 45)[None])[0]
    assert fish[int(round(left[1])), int(round(left[0]))].max() > 200
    assert left[0] > fish.shape[1] / 2  # robot left appears on the image's right


@pytest.mark.parametrize("tilt", [(5, 0), (10, 0), (0, 5), (0, 10), (-8, 6)])
def test_horizon_ring_follows_sinusoid(rig, tilt):
    """A ring at constant world elevation appears at e(az) = c + a sin(az) + b cos(az) (tilt)."""
    model, data, r = rig
    rot = _tilt(*tilt)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rot.reshape(-1))
    data.mocap_quat[0] = quat
    mujoco.mj_forward(model, data)
    fmt = get_format("pano288")
    found = _pano_dirs(fmt, _blobs(r.render(data, fmt)))
    exp = _expected(rot, RING)
    idx = np.argmax(exp @ found.T, axis=1)
    ring = found[idx]
    az = np.arctan2(ring[:, 1], ring[:, 0])
    el = np.rad2deg(np.arcsin(ring[:, 2]))
    a_mat = np.stack([np.ones_like(az), np.sin(az), np.cos(az)], axis=1)
    coef, *_ = np.linalg.lstsq(a_mat, el, rcond=None)
    assert np.abs(a_mat @ coef - el).max() < 0.6  # sinusoid (exact for small tilt, ~0.3 deg at 10)
    # First order: the mount's z axis becomes (sin ty, -sin tx, 1), so a world direction at
    # elevation e and azimuth az appears at e - tx sin(az) + ty cos(az): tilting about +x lifts
    # the right side (az = -90 deg), tilting about +y lifts the front.
    tx, ty = tilt
    assert coef[1] == pytest.approx(-tx, abs=0.35)
    assert coef[2] == pytest.approx(ty, abs=0.35)
    assert coef[0] == pytest.approx(RING_ELEV, abs=0.5)


def test_face_pixel_inside_faces():
    rng = np.random.default_rng(1)
    d = rng.normal(size=(5000, 3))
    d = d[d[:, 2] > -0.6 * np.linalg.norm(d, axis=1)]  # above about -37 deg (no bottom face)
    x, y, face = face_pixel(d, 64)
    assert set(np.unique(face)) <= set(range(len(FACE_NAMES)))
    assert np.all((x >= face * 64 - 0.5) & (x <= face * 64 + 63.5) & (y >= -0.5) & (y <= 63.5))


def test_depth_and_segmentation_ground_truth(rig):
    model, data, r = rig
    data.mocap_quat[0] = [1, 0, 0, 0]
    mujoco.mj_forward(model, data)
    fmt = get_format("pano384full")
    seg = r.render_segmentation(data, fmt)
    depth = r.render_depth(data, fmt)
    assert seg.dtype == np.int32 and depth.dtype == np.float32 and seg.shape == depth.shape
    ids = set(np.unique(seg)) - {-1}
    expected = {mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"m{k}")
                for k, (_, el) in enumerate(MARKERS + RING) if el < 88}
    assert ids <= expected and len(ids) >= len(expected) - 1
    hit = seg >= 0
    # sphere surface: DIST - RADIUS at its centre up to ~DIST at its rim
    assert np.all((depth[hit] > DIST - RADIUS - 0.01) & (depth[hit] < DIST + 0.01))
    assert np.all(depth[~hit] == 0)
    # segmentation must not disturb the colour render
    img = r.render(data, fmt)
    assert np.all(img[hit].max(axis=1) > 0)


def test_ocam_fisheye_markers(rig):
    """The raw image of an OCam camera also puts the markers where the model predicts."""
    from sim.camera import load_camera

    model, data, r = rig
    data.mocap_quat[0] = [1, 0, 0, 0]
    mujoco.mj_forward(model, data)
    cam = load_camera("ocam_example")
    img = r.render(data, cam)
    assert img.shape == (480, 640, 3)
    found = cam.unproject(np.array(_fisheye_blobs(img)))
    exp = _expected(np.eye(3), MARKERS + RING)
    # fully inside the image (its corners see further than the 176 deg inscribed circle)
    px = cam.project(exp)
    keep = (px[:, 0] > 8) & (px[:, 0] < 631) & (px[:, 1] > 8) & (px[:, 1] < 471)
    assert keep.sum() >= 10
    assert _match(found, exp[keep]).max() < TOL_DEG
