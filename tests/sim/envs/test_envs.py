"""panonav/Homing-v0 and panonav/Localization-v0: gymnasium API, vector envs, determinism, errors."""

from __future__ import annotations

import math
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import sim  # noqa: F401  (registers the environments)
from sim.envs import HOMING_ID, LOCALIZATION_ID
from sim.envs.config import HomingConfig, LocalizationConfig, load_config, preset_names

# Small, fast settings: few map nodes, short episodes.
HOMING_KW = {"max_steps": 20}
LOCAL_KW = {"map_spacing": 1.0, "max_steps": 20}


def _no_warnings(caught: list[warnings.WarningMessage]) -> None:
    msgs = [str(w.message) for w in caught]
    assert not msgs, f"check_env warned: {msgs}"


@pytest.fixture(scope="module")
def homing_env():
    env = gym.make(HOMING_ID, **HOMING_KW)
    yield env
    env.close()


def test_registration_is_light():
    code = (
        "import sys, gymnasium as gym, sim; "
        "assert 'panonav/Homing-v0' in gym.registry and 'panonav/Localization-v0' in gym.registry; "
        "heavy = [m for m in ('mujoco', 'OpenGL', 'cv2', 'torch') if m in sys.modules]; "
        "assert not heavy, heavy"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize(("env_id", "kwargs"), [(HOMING_ID, HOMING_KW), (LOCALIZATION_ID, LOCAL_KW)])
def test_check_env_passes_without_warnings(env_id, kwargs):
    env = gym.make(env_id, **kwargs)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_env(env.unwrapped)
        _no_warnings(caught)
    finally:
        env.close()


def test_homing_spaces_and_info(homing_env):
    obs, info = homing_env.reset(seed=3)
    assert homing_env.observation_space.contains(obs)
    assert obs["current"].shape == obs["snapshot"].shape == (48, 288)
    assert homing_env.action_space.shape == (2,)
    lo, hi = homing_env.unwrapped.config.start_radius
    assert lo - 0.05 <= info["distance"] <= hi + 0.05
    obs, reward, terminated, truncated, info = homing_env.step(np.array([1.0, 0.0], np.float32))
    terms = sum(info[k] for k in ("reward_progress", "reward_time", "reward_success", "reward_collision"))
    assert reward == pytest.approx(terms)
    assert info["path_length"] > 0.01  # 0.1 s at 0.3 m/s
    keys = {"pose", "home_pose", "heading_error", "tilt", "up", "snapshot_up", "success", "collision"}
    assert keys <= set(info)
    for key in ("up", "snapshot_up"):  # the accelerometer: unit vectors, near +z on the flat floor
        assert info[key].shape == (3,) and np.linalg.norm(info[key]) == pytest.approx(1.0)
        assert info[key][2] > math.cos(math.radians(1.0)), info[key]


def test_homing_info_has_the_wheel_encoders(homing_env):
    # from rest, a turn on the spot: opposite signs; then forward: both about the path driven
    _, info = homing_env.reset(seed=3)
    start = info["wheel_travel"].copy()
    assert start.shape == (2,) and np.all(np.abs(start) < 1e-3)
    _, _, _, _, info = homing_env.step(np.array([0.0, 1.0], np.float32))
    left, right = info["wheel_travel"] - start
    assert left < -0.005 and right > 0.005
    _, info = homing_env.reset(seed=3)
    start = info["wheel_travel"].copy()
    _, _, _, _, info = homing_env.step(np.array([1.0, 0.0], np.float32))
    rolled = info["wheel_travel"] - start
    assert rolled == pytest.approx([info["path_length"]] * 2, rel=0.1)


def test_same_seed_same_episode():
    actions = [np.array([0.8, 0.3], np.float32), np.array([0.5, -1.0], np.float32), np.zeros(2, np.float32)]
    runs = []
    for _ in range(2):
        env = gym.make(HOMING_ID, **HOMING_KW)
        obs, info = env.reset(seed=11)
        trace = [(obs["current"], info["pose"])]
        for a in actions:
            obs, r, *_, info = env.step(a)
            trace.append((obs["current"], info["pose"], r))
        env.close()
        runs.append(trace)
    for a, b in zip(*runs, strict=True):
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_array_equal(a[1], b[1])
        assert a[2:] == b[2:]


def test_rgb_array_render():
    env = gym.make(HOMING_ID, render_mode="rgb_array", **HOMING_KW)
    try:
        env.reset(seed=0)
        env.step(np.array([1.0, 0.5], np.float32))
        img = env.render()
        assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    finally:
        env.close()


def _async(fns):
    # This test process already holds EGL contexts, which do not survive fork(): spawn workers.
    # (A process that has not rendered yet may use the default fork: envs create GL lazily.)
    return gym.vector.AsyncVectorEnv(fns, context="spawn")


@pytest.mark.parametrize("vector_cls", [gym.vector.SyncVectorEnv, _async])
def test_vector_envs(vector_cls):
    # "sim:<id>" makes gymnasium import sim (the registration) first, also in spawned workers.
    venv = vector_cls([lambda: gym.make(f"sim:{HOMING_ID}", **HOMING_KW) for _ in range(2)])
    try:
        obs, info = venv.reset(seed=[1, 2])
        assert obs["current"].shape == (2, 48, 288)
        assert not np.array_equal(info["pose"][0], info["pose"][1])
        for _ in range(2):
            obs, reward, terminated, truncated, info = venv.step(
                np.tile([[0.5, 0.2]], (2, 1)).astype(np.float32)
            )
        assert reward.shape == (2,) and info["distance"].shape == (2,)
    finally:
        venv.close()


def test_ground_variant_builds_its_own_snapshot_world():
    env = gym.make(HOMING_ID, current_variant="carpet", max_steps=5)
    try:
        world = env.unwrapped.world
        assert world._ref is not world._main  # flat-floor snapshot world beside the carpeted one
        assert world.ground_geoms()
        env.reset(seed=0)
        _, _, _, _, info = env.step(np.array([1.0, 0.0], np.float32))
        assert not info["collision"]
    finally:
        env.close()


# ---------------------------------------------------------------------------- bad input
def test_unknown_scene_is_a_clear_error():
    with pytest.raises(ValueError, match="unknown scene 'no-such-room'"):
        gym.make(HOMING_ID, scene="no-such-room")


def test_unknown_variant_and_parameter():
    with pytest.raises(ValueError, match="unknown variant 'dusk'"):
        gym.make(HOMING_ID, current_variant="dusk")
    with pytest.raises(TypeError, match="unexpected keyword argument 'radius'"):
        gym.make(HOMING_ID, radius=1.0)
    with pytest.raises(ValueError, match=r"homing-default\.yaml: radius: unknown key; valid keys: scene, "):
        load_config("homing-default", radius=1.0)


@pytest.mark.parametrize(
    ("radius", "match"),
    [((2.0, 1.0), "min <= max"), ((-1.0, 1.0), r"start_radius\[0\]"), ((30.0, 40.0), "no free start pose")],
)
def test_impossible_start_radius(radius, match):
    with pytest.raises(ValueError, match=match):
        gym.make(HOMING_ID, start_radius=radius)


@pytest.mark.parametrize("action", [np.zeros(3), np.zeros((1, 2)), np.float32(0.5)])
def test_wrong_action_shape(homing_env, action):
    homing_env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action must have shape \(2,\)"):
        homing_env.unwrapped.step(action)


def test_localization_env_and_bad_action():
    env = gym.make(LOCALIZATION_ID, **LOCAL_KW)
    try:
        u = env.unwrapped
        obs, info = env.reset(seed=0)
        assert obs["map"].shape == (u.n_nodes, 48, 288)
        assert env.action_space.n == u.n_nodes + 1
        _, r, _, _, info = env.step(info["true_node"])
        assert info["correct"] and r == u.config.reward_correct
        with pytest.raises(ValueError, match="action must be one integer"):
            u.step(u.n_nodes + 1)
        with pytest.raises(ValueError, match="action must be one integer"):
            u.step(np.array([0.5]))
    finally:
        env.close()


def test_config_validation_and_presets():
    with pytest.raises(ValueError, match="success_radius"):
        HomingConfig(success_radius=0.0)
    with pytest.raises(ValueError, match="format: expected one of pano288"):
        HomingConfig(format="pano999")
    with pytest.raises(ValueError, match="map_area"):
        LocalizationConfig(map_area=(1.0, 0.0, 0.0, 1.0))
    assert {"homing-default", "homing-day-night", "homing-ground"} <= set(preset_names("homing"))
    assert "localization-default" in preset_names("localization")
    cfg = load_config("homing-day-night", max_steps=50)
    assert isinstance(cfg, HomingConfig) and cfg.current_variant == "night" and cfg.max_steps == 50
    assert isinstance(load_config("localization-default"), LocalizationConfig)
    with pytest.raises(ValueError, match="unknown env preset"):
        load_config("no-such-preset")


def test_home_inside_furniture_and_preset_config():
    with pytest.raises(ValueError, match="home_pose .* does not fit"):
        gym.make(HOMING_ID, home_pose=(1.4, 1.1, 0.0))  # a desk of the computer lab
    env = gym.make(HOMING_ID, config=load_config("homing-default", max_steps=3))
    try:
        assert env.unwrapped.config.max_steps == 3
        env.reset(seed=0)
        for _ in range(3):
            *_, truncated, info = env.step(np.array([0.2, 0.0], np.float32))
        assert truncated and info["step"] == 3
    finally:
        env.close()


@pytest.mark.parametrize(
    ("env_cls", "config_cls"), [("HomingEnv", HomingConfig), ("LocalizationEnv", LocalizationConfig)]
)
def test_env_signature_spells_out_every_config_field(env_cls, config_cls):
    """No **kwargs: the constructor names config, render_mode, exactly the config's fields and the
    hardware backend (sim.hil)."""
    import inspect

    from sim.envs.homing import HomingEnv
    from sim.envs.localization import LocalizationEnv
    from vpr.data.config import config_keys

    env = {"HomingEnv": HomingEnv, "LocalizationEnv": LocalizationEnv}[env_cls]
    params = inspect.signature(env.__init__).parameters
    assert all(p.kind is not inspect.Parameter.VAR_KEYWORD for p in params.values())
    keyword = [n for n, p in params.items() if p.kind is inspect.Parameter.KEYWORD_ONLY]
    assert keyword == [*config_keys(config_cls), "hardware"]
    assert list(params)[:3] == ["self", "config", "render_mode"]


def test_photometric_camera_observations():
    runs = []
    for photometric in ("fleer", "fleer", "ideal"):
        env = gym.make(HOMING_ID, photometric=photometric, **HOMING_KW)
        try:
            obs, _ = env.reset(seed=5)
            assert env.observation_space.contains(obs)
            obs2, *_ = env.step(np.array([0.5, 0.0], np.float32))
            runs.append((obs["snapshot"], obs["current"], obs2["current"]))
        finally:
            env.close()
    (a, b, plain) = runs
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))  # same calls, same noise
    assert not np.array_equal(a[0], plain[0])  # the camera model changed the image
    # auto exposure: the mean grey level sits at the preset's target (0.45 of full scale)
    assert abs(a[1].mean() / 255 - 0.45) < 0.05
    with pytest.raises(ValueError, match="photometric: unknown photometric preset 'dusk'"):
        HomingConfig(photometric="dusk")


def test_action_outside_the_box_is_clipped_with_a_warning_and_info(homing_env):
    """Issue 17: the documented behaviour (clip to [-1, 1]^2), said once and flagged in info."""
    u = homing_env.unwrapped
    u._warned_clip = False
    homing_env.reset(seed=1)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        _, _, _, _, info = u.step(np.array([5.0, 5.0]))
        _, _, _, _, info2 = u.step(np.array([5.0, 5.0]))
    assert info["action_clipped"] and info2["action_clipped"]
    assert sum("outside the action space" in str(w.message) for w in caught) == 1
    _, _, _, _, info = u.step(np.array([0.5, -0.5]))
    assert info["action_clipped"] is False


def test_unknown_reset_options_are_an_error(homing_env):
    with pytest.raises(ValueError, match="unknown key 'start'; valid keys: 'start_pose'"):
        homing_env.reset(seed=0, options={"start": (1.0, 1.0, 0.0)})
    with pytest.raises(TypeError, match="expected a dict"):
        homing_env.reset(seed=0, options=[1, 2])


def test_localization_reset_takes_no_options():
    env = gym.make(LOCALIZATION_ID, **LOCAL_KW)
    try:
        with pytest.raises(ValueError, match="unknown key 'x'; valid keys: none"):
            env.reset(seed=0, options={"x": 1})
    finally:
        env.close()


@pytest.mark.parametrize("steps", [0, -3])
def test_max_steps_must_be_positive(steps):
    """``max_episode_steps=-1`` is gymnasium's documented "no TimeLimit wrapper"; the env's own
    step limit ``max_steps`` is validated."""
    with pytest.raises(ValueError, match="max_steps: expected a positive integer"):
        gym.make(HOMING_ID, max_steps=steps)


def test_robot_renderer_crops_faces_unless_switched_off(monkeypatch):
    """The closed loop's renderer draws each face only where the panorama reads it; the
    environment's ``PANONAV_CROP_FACES=0`` restores whole faces (the renders of earlier figures)."""
    from sim.envs.robot_world import CROP_ENV

    views = {}
    for flag in ("1", "0"):
        monkeypatch.setenv(CROP_ENV, flag)
        env = gym.make(HOMING_ID, scene="office")
        try:
            obs, _ = env.reset(seed=3)
            assert env.unwrapped.world._main.renderer.crop_faces is (flag == "1")
            views[flag] = obs["current"].astype(float)
        finally:
            env.close()
    diff = np.abs(views["1"] - views["0"])
    assert diff.mean() < 0.5 and (diff > 0).mean() < 0.05  # edge pixels only (and the noise draw)
