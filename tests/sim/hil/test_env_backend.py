"""The hardware backend of the environments on the emulator PTU and an image-folder camera."""

from __future__ import annotations

import shutil
import warnings

import gymnasium as gym
import numpy as np
import pytest
import yaml
from gymnasium.utils.env_checker import check_env
from hil_frames import GRID, OCAM, ORIGIN

import sim  # noqa: F401  (registers the environments)
from agents.localization import LocalizationAgent
from sim.envs import HOMING_ID, LOCALIZATION_ID
from sim.hil.camera import FolderCamera
from sim.hil.capture import capture
from sim.hil.emulator import EmulatorConfig, PTUEmulator
from sim.hil.env_backend import HardwareBackend
from sim.hil.poses import load_poses
from sim.hil.ptu import open_ptu

NODE = 4  # frame of node (1, 1) in capture order (row-major, one tilt)


@pytest.fixture(scope="module")
def rig(tmp_path_factory, frames):
    """A captured map dataset, the frame seen at node (1, 1), an emulator PTU."""
    base = tmp_path_factory.mktemp("hwenv")
    (base / "frames").mkdir()
    for k, f in enumerate(sorted(frames.iterdir())[::2]):  # the untilted frame of each node
        shutil.copy(f, base / "frames" / f"{k:04d}.png")
    (base / "poses.yaml").write_text(yaml.safe_dump(
        {"setting": "gantry-hw", "variant": "day", "grid": GRID, "origin": list(ORIGIN)}))
    emu = PTUEmulator(EmulatorConfig(time_scale=0.0))
    port = emu.serve_tcp(0)
    with open_ptu(f"tcp://127.0.0.1:{port}", timeout_s=0.5) as ptu:
        capture(FolderCamera(base / "frames"), ptu, load_poses(base / "poses.yaml"), base / "map",
                calib=OCAM, ask=lambda _: "")
    live = base / "live"
    live.mkdir()
    shutil.copy(sorted((base / "frames").iterdir())[NODE], live / "frame.png")
    yield {"map": base / "map", "live": live, "port": port, "emu": emu}
    emu.close()


def _backend(rig, ptu) -> HardwareBackend:
    x, y = ORIGIN[0] + 0.3, ORIGIN[1] + 0.3  # node (1, 1)
    return HardwareBackend(camera=FolderCamera(rig["live"], loop=True), ptu=ptu,
                           map_dataset=str(rig["map"]), position=(x, y))


@pytest.mark.timeout(120)
def test_localization_episode_on_emulator(rig):
    with open_ptu(f"tcp://127.0.0.1:{rig['port']}", timeout_s=0.5) as ptu:
        env = gym.make(LOCALIZATION_ID, hardware=_backend(rig, ptu), map_spacing=0.3, max_steps=5)
        try:
            n = len(rig["emu"].log)
            obs, info = env.reset(seed=0)
            assert obs["map"].shape == (6, 48, 288) and obs["current"].shape == (48, 288)
            node = int(np.argmin(np.hypot(*(env.unwrapped.nodes - (ORIGIN[0] + 0.3, ORIGIN[1] + 0.3)).T)))
            assert info["true_node"] == node
            agent = LocalizationAgent("compass")
            agent.reset(obs, info)
            correct, done, steps = [], False, 0
            while not done:
                obs, reward, term, trunc, info = env.step(agent.act(obs, info))
                correct.append(info["correct"])
                done, steps = term or trunc, steps + 1
            assert steps == 5 and all(correct)  # the camera's view matches its own map node
            pans = [c for c in rig["emu"].log[n:] if c.startswith("PP") and len(c) > 2]
            assert len(pans) >= 5  # reset and every step turned the PTU
            assert info["pose"][2] == pytest.approx(np.deg2rad(ptu.position()[0]), abs=1e-3)
        finally:
            env.close()


@pytest.mark.timeout(120)
@pytest.mark.parametrize("env_id", [LOCALIZATION_ID, HOMING_ID])
def test_check_env_on_emulator_backed_env(rig, env_id):
    """Specs, not objects: check_env re-makes the env from deep-copied kwargs."""
    hw = HardwareBackend(camera=f"folder-loop:{rig['live']}", ptu=f"tcp://127.0.0.1:{rig['port']}",
                         map_dataset=str(rig["map"]), position=(ORIGIN[0] + 0.3, ORIGIN[1] + 0.3))
    kw = {"map_spacing": 0.3} if env_id == LOCALIZATION_ID else {"start_radius": (0.1, 0.4)}
    env = gym.make(env_id, hardware=hw, max_steps=5, **kw)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_env(env.unwrapped)
        assert not [str(w.message) for w in caught]
    finally:
        env.close()


def test_backend_errors(rig, tmp_path):
    with pytest.raises(TypeError, match="HardwareBackend"):
        gym.make(LOCALIZATION_ID, hardware="tcp://127.0.0.1:4000")
    bad = HardwareBackend(camera=FolderCamera(rig["live"]), ptu=None, map_dataset=str(rig["map"]))
    with pytest.raises(ValueError, match="position"):
        gym.make(LOCALIZATION_ID, hardware=bad)
    with pytest.raises(ValueError, match="no 'pano384' images"):
        gym.make(LOCALIZATION_ID, hardware=_backend(rig, None), format="pano384")
    with pytest.raises(ValueError, match="no node within 5 cm"):
        env = gym.make(LOCALIZATION_ID, hardware=_backend(rig, None), map_spacing=0.2)
        env.reset(seed=0)
