"""The PPO baseline (stable-baselines3 on panonav/Homing-v0 through gymnasium's own wrappers)."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from agents.cli import main  # noqa: E402
from agents.ppo import make_training_env, train_and_compare  # noqa: E402


def test_training_env_is_a_flat_unit_box_of_both_panoramas():
    env = make_training_env({"scene": "computer-lab", "max_steps": 5})
    try:
        obs, info = env.reset(seed=0)
        assert env.observation_space.shape == (2 * 48 * 288,) and obs.dtype == np.float32
        assert 0.0 <= obs.min() and obs.max() <= 1.0 and obs.max() > 0.0
        assert "distance" in info  # the env's info passes through the wrappers
    finally:
        env.close()


@pytest.mark.slow
def test_short_ppo_run_is_reproducible_and_compared_with_minwarping(tmp_path, capsys, monkeypatch):
    import tempfile

    scratch = tmp_path / "systemp"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))  # SB3's default logger would make a folder here
    kw = {"timesteps": 200, "episodes": 2, "n_steps": 100, "batch_size": 50, "max_steps": 12}
    a = train_and_compare(tmp_path / "a", **kw)
    assert a["budget_timesteps"] == 200 and a["ppo"]["episodes"] == 2 and a["minwarping"]["episodes"] == 2
    assert a["training_episodes"] >= 200 // 12
    for name in ("ppo", "minwarping"):
        assert 0.0 <= a[name]["success_rate"] <= 1.0 and sum(a[name]["outcomes"].values()) == 2
    assert (tmp_path / "a" / "ppo_vs_minwarping.png").read_bytes()[:4] == b"\x89PNG"
    from stable_baselines3 import PPO

    PPO.load(tmp_path / "a" / "ppo_homing.zip")
    assert main(["homing", "ppo", "--timesteps", "200", "--n-steps", "100", "--batch-size", "50",
                 "--episodes", "2", "--max-steps", "12", "--out", str(tmp_path / "b"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["ppo"]["episodes"] == 2

    def outcome(run: str) -> tuple:
        full = json.loads((tmp_path / run / "summary.json").read_text())
        eps = full["episodes"]
        assert [e["seed"] for e in eps["ppo"]] == [e["seed"] for e in eps["minwarping"]]  # same starts
        keys = ("seed", "reason", "steps", "final_distance_m", "path_length_m")
        return full["training_returns"], [[e[k] for k in keys] for e in eps["ppo"] + eps["minwarping"]]

    assert outcome("a") == outcome("b")  # same seed, same run
    assert list(scratch.glob("SB3-*")) == []  # no empty log folders left in the system temp dir


def test_bad_budget_and_missing_library(tmp_path, monkeypatch, capsys):
    with pytest.raises(ValueError, match=r"timesteps \(10\) must be at least n_steps \(512\)"):
        train_and_compare(tmp_path, timesteps=10)
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)
    assert main(["homing", "ppo", "--timesteps", "600", "--out", str(tmp_path / "x")]) == 2
    assert "needs stable-baselines3: pip install 'panonav[rl]'" in capsys.readouterr().err
