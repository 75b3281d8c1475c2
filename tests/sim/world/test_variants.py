"""Variants do what they say: on the model (lights, bodies) and in rendered panoramas."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from sim.world.builder import Scene, build_scene
from sim.world.room import HIDE_DZ


def _light(scene: Scene, name: str) -> bool:
    return bool(scene.model.light_active[mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_LIGHT, name)])


def _body(scene: Scene, name: str) -> int:
    return mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_BODY, name)


def test_illumination_variants_on_the_model() -> None:
    scene = build_scene("computer-lab", lighting="classic")  # MuJoCo's lights
    m = scene.model
    scene.apply_variant(m, "night")
    assert [n for n in ("sun", "win0", "ceil0", "projector", "lamp_pt0", "night") if _light(scene, n)] == [
        "night"
    ]
    assert max(m.vis.headlight.ambient) < 0.05
    scene.apply_variant(m, "lights-off")
    assert not any(_light(scene, f"ceil{i}") for i in range(4)) and _light(scene, "sun")
    scene.apply_variant(m, "lights-near")
    near = {i for i in range(4) if _light(scene, f"ceil{i}")}
    scene.apply_variant(m, "lights-far")
    far = {i for i in range(4) if _light(scene, f"ceil{i}")}
    assert near and far and not near & far and near | far == {0, 1, 2, 3}
    scene.apply_variant(m, "projector")
    assert _light(scene, "projector") and not _light(scene, "ceil0")
    scene.apply_variant(m, "sunny")
    sunny = m.light_diffuse[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_LIGHT, "sun")].copy()
    scene.apply_variant(m, "shutters")
    assert m.body_pos[_body(scene, "shutter0")][2] < 2.0  # rolled down over the window
    shut = m.light_diffuse[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_LIGHT, "sun")]
    assert shut.sum() < 0.1 * sunny.sum()
    scene.apply_variant(m, "curtains")
    assert m.body_pos[_body(scene, "curtain0")][2] > 0.0
    scene.apply_variant(m, "lights-on")
    assert m.body_pos[_body(scene, "curtain0")][2] == HIDE_DZ


def test_rearrangement_variants_on_the_model_do_not_accumulate() -> None:
    scene = build_scene("gantry-lab", lighting="classic")  # MuJoCo's lights
    m = scene.model
    chair = _body(scene, scene.index.chairs[0])
    door = _body(scene, scene.index.doors[0][0])
    extra = _body(scene, scene.index.extra[0])
    base_chair, base_door = m.body_pos[chair].copy(), m.body_quat[door].copy()
    assert m.body_pos[extra][2] == HIDE_DZ
    scene.apply_variant(m, "rearranged")
    assert np.linalg.norm(m.body_pos[chair] - base_chair) > 0.2
    assert abs(m.body_quat[door][0]) < 0.9 and m.body_pos[extra][2] == 0.0
    scene.apply_variant(m, "chairs-moved")
    scene.apply_variant(m, "lights-on")
    np.testing.assert_allclose(m.body_pos[chair], base_chair)
    np.testing.assert_allclose(m.body_quat[door], base_door)
    assert m.body_pos[extra][2] == HIDE_DZ


# ----------------------------------------------------------------------------- rendered
@pytest.fixture(scope="module")
def office() -> tuple[Scene, mujoco.MjData, object]:
    from sim.render.renderer import PanoramaRenderer

    scene = build_scene("uni-office", lighting="classic")  # MuJoCo's lights
    data = mujoco.MjData(scene.model)
    renderer = PanoramaRenderer(scene.model, list(scene.camera_names), face_size=64)
    yield scene, data, renderer
    renderer.close()


def _render(office, variant: str) -> np.ndarray:
    scene, data, renderer = office
    scene.apply_variant(data, variant)
    x, y, _ = scene.default_pose
    scene.set_rig_pose(data, x, y, 0.0)
    return renderer.render(data, "pano384").astype(np.int16)


def _azimuth_mask(
    scene: Scene, data: mujoco.MjData, bodies: list[str], width: int, margin: int = 3
) -> np.ndarray:
    """Columns (yaw 0) covered by the bounding spheres of the bodies' geoms (incl. child bodies)."""
    m = scene.model
    ids = {_body(scene, b) for b in bodies}
    ids |= {i for i in range(m.nbody) if m.body_parentid[i] in ids}
    x, y, _ = scene.default_pose
    mask = np.zeros(width, bool)
    for g in np.flatnonzero(np.isin(m.geom_bodyid, list(ids))):
        d = data.geom_xpos[g][:2] - [x, y]
        dist = np.hypot(*d)
        half = np.arcsin(min(1.0, m.geom_rbound[g] / max(dist, 1e-6)))
        az = np.arctan2(d[1], d[0])
        cols = np.arange(width)
        delta = np.angle(np.exp(1j * (2 * np.pi * cols / width - az)))
        mask |= np.abs(delta) <= half + 2 * np.pi * margin / width
    return mask


def test_lights_off_renders_darker(office) -> None:
    on, off, night = (_render(office, v).mean() for v in ("lights-on", "lights-off", "night"))
    assert off < 0.8 * on
    assert night < 0.5 * off


def test_moved_chair_changes_only_its_azimuth_range(office) -> None:
    scene, data, _ = office
    base = _render(office, "lights-on")
    chair = scene.index.chairs[0]
    mask = _azimuth_mask(scene, data, [chair], base.shape[1])
    moved = _render(office, "chair-moved")
    mask |= _azimuth_mask(scene, data, [chair], base.shape[1])
    changed = (np.abs(moved - base).max(axis=2) > 8).any(axis=0)
    assert changed.sum() >= 5, "the chair must be visible"
    assert not (changed & ~mask).any(), np.flatnonzero(changed & ~mask)


def test_open_cabinet_differs_from_closed(office) -> None:
    scene, data, _ = office
    closed = _render(office, "lights-on")
    opened = _render(office, "cabinets-open")
    diff = np.abs(opened - closed).max(axis=2) > 8
    assert diff.sum() > 50
    cabinets = sorted({d.rsplit("_door", 1)[0] for d, _ in scene.index.doors})
    mask = _azimuth_mask(scene, data, cabinets, closed.shape[1], margin=6)
    assert not (diff.any(axis=0) & ~mask).any()


def test_clutter_and_daylight_change_the_image(office) -> None:
    base = _render(office, "lights-on")
    assert np.abs(_render(office, "clutter-added") - base).max() > 30
    sunny, rainy = _render(office, "sunny").mean(), _render(office, "rainy").mean()
    assert sunny > rainy
    assert np.abs(_render(office, "curtains") - _render(office, "sunny")).max() > 30
