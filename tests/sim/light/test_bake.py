"""Baked lighting (sim.light): physics on rendered linear-radiance panoramas, determinism, the
cache and bad input. One small room (window south, one ceiling panel, one lamp) keeps it fast."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import asdict

import mujoco
import numpy as np
import pytest
import yaml

from sim.light import cache
from sim.light.display import DECODE, L_MAX, L_MIN, decode, encode, show_atlas
from sim.light.emitters import variant_emitters
from sim.light.geometry import extract_surfaces
from sim.light.transport import BakeParams
from sim.render.renderer import PanoramaRenderer
from sim.world.builder import RIG_HEIGHT, build_scene
from vpr.data.formats import get_format

pytestmark = pytest.mark.slow

ROOM = {
    "name": "tiny-bake-room",
    "title": "Tiny bake room",
    "seed": 3,
    "room": {"size": [4.0, 3.5], "height": 2.6},
    "windows": [{"wall": "south", "offset": 2.0, "width": 1.4, "height": 1.2, "sill": 0.8}],
    "lights": {"ceiling": [[2.0, 2.4]], "panel": [1.0, 0.3], "intensity": 0.5, "lamps": [[0.6, 3.0, 1.4]]},
    "furniture": [{"type": "cabinet", "pose": [3.6, 2.6, -90]}],
    "default_pose": [2.3, 2.9, 0.0],
    "variants": [
        "sunny", "cloudy", "night", "point-lights", "shutters", "chair-moved",
        {"name": "ceiling-night", "ceiling": "all", "daylight": "none"},
    ],
}
FMT = "pano384full"
PARAMS = BakeParams(texel=0.08, rays=48, area_samples=4)  # coarser than the default: fast


def _write(tmp, data: dict) -> str:
    path = tmp / f"{data['name']}.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("bake")
    mp = pytest.MonkeyPatch()
    mp.setenv("PANONAV_CACHE", str(tmp / "cache"))
    path = _write(tmp, ROOM)
    scene = build_scene(path, lighting="baked", bake_params=PARAMS, variant="cloudy")
    data = mujoco.MjData(scene.model)
    renderer = PanoramaRenderer(scene.model, list(scene.camera_names), face_size=96)
    yield scene, data, renderer, path, tmp
    renderer.close()
    mp.undo()


def _render(room, variant: str) -> np.ndarray:
    scene, data, renderer, *_ = room
    scene.apply_variant(data, variant)
    x, y, _ = scene.default_pose
    scene.set_rig_pose(data, x, y, 0.0)
    return renderer.render_linear(data, FMT)


def _at(room, img: np.ndarray, point) -> float:
    """Mean luminance of the 3x3 panorama pixels around the direction to world ``point``."""
    scene = room[0]
    x, y, _ = scene.default_pose
    d = np.asarray(point, dtype=float) - [x, y, RIG_HEIGHT]
    fmt = get_format(FMT)
    col = int(round(np.arctan2(d[1], d[0]) % (2 * np.pi) / (2 * np.pi) * fmt.width)) % fmt.width
    row = int(np.argmin(np.abs(fmt.elevations - np.arctan2(d[2], np.hypot(d[0], d[1])))))
    lum = img @ np.array([0.2126, 0.7152, 0.0722], dtype=np.float32) if img.ndim == 3 else img
    rows = slice(max(row - 1, 0), row + 2)
    cols = [(col + k) % fmt.width for k in (-1, 0, 1)]
    return float(lum[rows][:, cols].mean())


WINDOW = (1.65, 0.0, 1.7)  # centre of the upper left pane (opening 1.3 .. 2.7 x 0.8 .. 2.0 m)
PANE = (2.35, 0.0, 1.1)  # centre of the lower right pane
LAMP_FLOOR = (0.6, 3.0, 0.0)
FAR_FLOOR = (3.3, 1.0, 0.0)


def test_windows_bright_by_day_dark_at_night(room):
    day, night = _render(room, "cloudy"), _render(room, "night")
    assert day.dtype == np.float32 and day.shape == (*get_format(FMT).shape[:1], get_format(FMT).width, 3)
    assert _at(room, day, WINDOW) > 0.5
    assert _at(room, night, WINDOW) < 0.02
    assert _at(room, day, WINDOW) > 30 * _at(room, night, WINDOW)


def _sun_patch(room) -> tuple[float, float, float]:
    scene = room[0]
    em = variant_emitters(scene.index.lights, scene.variant_spec("sunny"), scene.index.presets,
                          scene.index.intensity, scene.index.centre)
    d = np.asarray(em.sun.direction)
    p = np.asarray(PANE) + d * (PANE[2] / -d[2])
    return (float(p[0]), float(p[1]), 0.0)


def test_sun_patch_only_under_sunny(room):
    patch = _sun_patch(room)
    sunny, cloudy, shut = _render(room, "sunny"), _render(room, "cloudy"), _render(room, "shutters")
    ratio = lambda img: _at(room, img, patch) / _at(room, img, FAR_FLOOR)  # noqa: E731
    assert ratio(sunny) > 4.0
    assert ratio(cloudy) < 2.5
    assert ratio(shut) < 2.5  # closed shutters block the sun (and the sky)


def test_lamp_cone_only_where_lamps_are_on(room):
    lamps, ceiling = _render(room, "point-lights"), _render(room, "ceiling-night")
    assert _at(room, lamps, LAMP_FLOOR) > 4 * _at(room, lamps, FAR_FLOOR)
    assert _at(room, ceiling, LAMP_FLOOR) < 2 * _at(room, ceiling, FAR_FLOOR)


def test_ceiling_lit_by_bounce_light(room):
    img = _render(room, "ceiling-night")
    ceiling = _at(room, img, (3.5, 0.6, 2.6))  # away from the panel, which shines downwards
    floor = _at(room, img, FAR_FLOOR)
    assert ceiling > 0.08 * floor > 0.0


def test_variant_switch_swaps_atlases_without_rebuild(room):
    a = _render(room, "cloudy")
    b = _render(room, "night")
    c = _render(room, "cloudy")
    assert not np.array_equal(a, b)
    np.testing.assert_array_equal(a, c)


def test_emission_is_exact(room):
    """A constant atlas renders as that radiance (no ambient or light term added)."""
    scene, data, renderer, *_ = room
    value = 0.37
    lay = scene.bake.layout
    show_atlas(scene.model, np.full((lay.height, lay.width, 3), value, dtype=np.float16))
    img = renderer.render_linear(data, FMT)
    seen = img[img.sum(axis=-1) > 0]
    step = 2.0 ** (16.0 / 254.0)
    assert seen.size and np.all(seen > value / step) and np.all(seen < value * step)
    scene.apply_variant(data, "cloudy")  # restore


def test_encoding_round_trip():
    r = np.array([0.0, L_MIN, 0.01, 0.5, 3.0, L_MAX, 10 * L_MAX])
    back = decode(encode(r))
    assert back[0] == 0.0 and back[-1] == DECODE[255]
    np.testing.assert_allclose(back[1:-1], r[1:-1], rtol=2.0 ** (8.0 / 254.0) - 1 + 1e-6)
    with pytest.raises(ValueError, match="radiance"):
        encode(np.array([-1.0]))


def test_cache_hit_renders_identical_and_corruption_rebakes(room):
    scene, data, renderer, path, tmp = room
    fresh = _render(room, "sunny")
    again = build_scene(path, lighting="baked", bake_params=PARAMS, variant="sunny")
    res = again.bake.atlases["sunny"]
    assert res.cached
    np.testing.assert_array_equal(res.atlas, scene.bake.atlases["sunny"].atlas)
    with PanoramaRenderer(again.model, list(again.camera_names), face_size=96) as r2:
        d2 = mujoco.MjData(again.model)
        x, y, _ = again.default_pose
        again.set_rig_pose(d2, x, y, 0.0)
        np.testing.assert_array_equal(r2.render_linear(d2, FMT), fresh)
    files = list(cache.cache_dir().glob("tiny-bake-room--sunny--*.atlas"))
    assert len(files) == 1
    raw = bytearray(files[0].read_bytes())
    raw[-100] ^= 0xFF
    files[0].write_bytes(bytes(raw))
    rebaked = build_scene(path, lighting="baked", bake_params=PARAMS, variant="sunny")
    assert not rebaked.bake.atlases["sunny"].cached
    np.testing.assert_array_equal(rebaked.bake.atlases["sunny"].atlas, scene.bake.atlases["sunny"].atlas)


def test_bake_identical_across_processes(room, tmp_path):
    scene, _, _, path, _ = room
    out = tmp_path / "atlas.npy"
    code = (
        "import numpy as np; from sim.world.builder import build_scene; "
        "from sim.light.transport import BakeParams; "
        f"s = build_scene({path!r}, lighting='baked', bake_params=BakeParams(**{asdict(PARAMS)!r}), "
        "variant='point-lights'); "
        f"np.save({str(out)!r}, s.bake.atlases['point-lights'].atlas)"
    )
    env = {"PANONAV_BAKE_NO_CACHE": "1", "OMP_NUM_THREADS": "2", "LP_NUM_THREADS": "1",
           "PATH": "/usr/bin:/bin"}
    subprocess.run([sys.executable, "-c", code], check=True, env=env, timeout=300)
    here = scene.bake.bake(scene, "point-lights").atlas
    np.testing.assert_array_equal(np.load(out), here)


def test_variant_without_emitter_is_an_error(tmp_path):
    dark = {**ROOM, "name": "tiny-dark-room",
            "variants": [{"name": "dark", "ceiling": "none", "daylight": "none"}]}
    with pytest.raises(ValueError, match="no light source"):
        build_scene(_write(tmp_path, dark), lighting="baked", bake_params=PARAMS)


def test_albedo_out_of_range_is_an_error(room):
    scene = room[0]
    model = scene.model
    mat = next(m for m in scene.bake.layout.mesh_material if m)
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_MATERIAL, mat)
    old = model.mat_rgba[i].copy()
    model.mat_rgba[i, 0] = 1.5
    try:
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
        with pytest.raises(ValueError, match="outside \\[0, 1\\]"):
            extract_surfaces(model, data, scene.bake.layout)
    finally:
        model.mat_rgba[i] = old


def test_classic_lighting_unchanged():
    scene = build_scene("lab", lighting="classic")
    assert scene.bake is None and scene.model.nlight > 0
    # baked is the default; an unmerged build (which baking cannot use) falls back to classic
    assert build_scene("lab", batch_static=False).bake is None
    with pytest.raises(ValueError, match="lighting"):
        build_scene("lab", lighting="glow")


def test_robot_shading_follows_the_robot_each_view(room):
    """The robot (outside the atlas) is re-shaded from the baked radiance where it is at every
    rendered view, and a view depends on the current state only."""
    from sim.envs.robot_world import RobotWorld

    w = RobotWorld(room[3], 0, "sunny", None, fmt="pano288", face_size=32)
    try:
        bake, dyn = w.scene.bake, w.scene.bake.dynamic
        bodies = {mujoco.mj_name2id(w.model, mujoco.mjtObj.mjOBJ_BODY, b) for b in w.robot.handles.bodies}
        robot_geoms = [g for g in dyn.geoms if w.model.geom_bodyid[g] in bodies]
        assert robot_geoms
        colours = []
        for x, y in ((2.0, 0.6), (0.6, 2.4), (2.0, 0.6)):  # in the window's light, a far corner
            w.reset(x, y, 0.0)
            w.render()
            colours.append(w.model.geom_rgba[robot_geoms, :3].copy())
        assert not np.array_equal(colours[0], colours[1])  # moved: shaded from other surroundings
        assert colours[0].mean() > colours[1].mean()
        assert np.array_equal(colours[0], colours[2])      # back again: the same shading
        assert not bake.shade_dynamic(w.scene, w.data)     # nothing moved: nothing recomputed
    finally:
        w.close()


@pytest.mark.parametrize("variant", ["point-lights", "sunny"])
def test_first_bounce_agrees_with_plain_hemisphere_gathering(room, variant):
    """The importance-sampled first bounce estimates the same irradiance as a plain (noisy)
    cosine-hemisphere gather with many rays, and is far less noisy under small sources."""
    from sim.light.atlas import texel_areas
    from sim.light.transport import Tracer, direct_irradiance, first_bounce, gather_hits, gather_set

    scene = room[0]
    bake = scene.bake
    lay = bake.layout
    data = mujoco.MjData(scene.model)
    scene.apply_variant(data, variant)
    surf = extract_surfaces(scene.model, data, lay)
    em = bake.emitters(scene, variant)
    emissive = np.zeros(len(surf.pos), dtype=bool)
    for k, mat in enumerate(surf.mesh_material):
        if mat in em.surfaces:
            emissive |= surf.texel_mesh == k
    sky = np.array([m is not None and m.startswith("sky") for m in surf.mesh_material])
    tr = Tracer(surf, sky[surf.tri_mesh])
    rng = np.random.default_rng(0)
    lit = surf.albedo / np.pi * direct_irradiance(tr, surf, em, PARAMS, rng)
    which, _ = gather_set(lay, 3)
    which = which[rng.permutation(len(which))[:300]]
    hits = gather_hits(tr, lay, surf, which, 16, rng)
    luma = np.array([0.2126, 0.7152, 0.0722])
    mis = first_bounce(tr, surf, which, lit, emissive, texel_areas(lay), hits, 16, rng) @ luma
    many = gather_hits(tr, lay, surf, which, 1024, rng)
    ok = (many >= 0) & ~emissive[np.maximum(many, 0)]
    ref = np.pi * np.where(ok, lit[np.maximum(many, 0)] @ [0.2126, 0.7152, 0.0722], 0.0).mean(axis=1)
    plain = gather_hits(tr, lay, surf, which, 32, rng)  # the old estimator at twice the rays
    ok = (plain >= 0) & ~emissive[np.maximum(plain, 0)]
    old = np.pi * np.where(ok, lit[np.maximum(plain, 0)] @ [0.2126, 0.7152, 0.0722], 0.0).mean(axis=1)
    assert mis.mean() == pytest.approx(ref.mean(), rel=0.1)  # unbiased over the room
    assert np.abs(mis - ref).mean() < np.abs(old - ref).mean()  # and closer per texel


def test_linear_renders_decode_exactly_what_their_map_reads(room):
    """render_linear (each face culled to what its map reads, only those buffer pixels decoded)
    and render_many_linear equal a full decode of a full, unculled cube render, remapped."""
    import cv2

    from sim.render.remap_maps import MapCache

    scene, data, renderer, *_ = room
    scene.apply_variant(data, "sunny")
    x, y, _ = scene.default_pose
    scene.set_rig_pose(data, x, y, 0.4)
    maps = MapCache(renderer.face_size, renderer.fovy_deg)
    with PanoramaRenderer(scene.model, list(scene.camera_names), face_size=96, cull=False) as plain:
        lin = DECODE[plain.render_cube(data)]
        want = {"fisheye": maps.fisheye(plain.camera).remap(lin)}
        for fmt in ("pano288", "pano384"):
            f = get_format(fmt)
            want[fmt] = maps.panorama(f).remap(cv2.cvtColor(lin, cv2.COLOR_RGB2GRAY) if f.channels == 1
                                               else lin)
        many = renderer.render_many_linear(data, list(want))
        for fmt, img in want.items():
            np.testing.assert_array_equal(renderer.render_linear(data, fmt), img, err_msg=fmt)
            np.testing.assert_array_equal(many[fmt], img, err_msg=fmt)
        for fmt in ("pano288", "pano384"):
            np.testing.assert_array_equal(renderer.render_linear(data, fmt, prefilter=True),
                                          plain.render_linear(data, fmt, prefilter=True), err_msg=fmt)
    assert renderer.culled.sum() > 0
