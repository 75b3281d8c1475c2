"""Trained models in the loop: hybrid homing agents and learned localization agents from
checkpoints of ``panonav train``, end to end through the command line, and their errors."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from agents.cli import main
from agents.homing import MinWarpingHomingAgent, make_agent
from agents.homing_matrix import plan_cells, run_matrix
from agents.learned import CompassDescentAgent, CompassDescentParams, HybridEstimator
from agents.localization import LocalizationAgent


def _last_json(capsys) -> dict:
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


@pytest.mark.parametrize("agent", ["hybrid-mw", "hybrid-vc"])
def test_hybrid_agent_runs_homing_episodes_from_a_checkpoint(agent, learned_runs, tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["homing", "run", "--agent", agent, "--checkpoint", str(learned_runs[agent]),
                 "--episodes", "2", "--max-steps", "25", "--start-radius", "0.5", "1.0",
                 "--out", str(out), "--json"])
    assert code == 0
    s = _last_json(capsys)
    assert s["agent"] == agent and s["checkpoint"] == str(learned_runs[agent])
    assert s["episodes"] == 2 and 2 <= s["steps"] <= 50 and 0.0 <= s["success_rate"] <= 1.0
    assert sum(s["outcomes"].values()) == 2
    assert sorted(p.name for p in out.glob("episode_*.png")) == ["episode_000.png", "episode_001.png"]


def test_hybrid_agents_are_built_from_their_checkpoints(learned_runs):
    mw = make_agent("hybrid-mw", checkpoint=learned_runs["hybrid-mw"])
    assert isinstance(mw, MinWarpingHomingAgent) and mw.name == "hybrid-mw"
    assert isinstance(mw.estimator, HybridEstimator)
    assert mw.estimator.method.impl.params.symmetric  # the homing agents use the symmetric search
    vc = make_agent("hybrid-vc", checkpoint=learned_runs["hybrid-vc"], params={"patience": 12})
    assert isinstance(vc, CompassDescentAgent) and vc.params.patience == 12
    rng = np.random.default_rng(0)
    snap, cur = rng.integers(0, 256, (2, 48, 288), dtype=np.uint8)
    d, home, psi = mw.estimator.estimate(snap, cur)
    assert 0.0 <= d <= 1.0 and -math.pi <= home < math.pi and -math.pi <= psi < math.pi
    d0, home0, _ = vc.estimator.estimate(snap, snap)
    assert math.isnan(home0) and d0 < d  # the compass gives no bearing; identical images are closest
    assert mw.estimator.method.features.store
    mw.estimator.reset()
    assert not mw.estimator.method.features.store  # the CNN outputs of an episode are dropped


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--agent", "hybrid-mw"], "agent 'hybrid-mw' needs --checkpoint RUN_DIR"),
        (["--agent", "hybrid-mw", "--checkpoint", "no/such/run"], "no checkpoint at 'no/such/run'"),
        (["--agent", "minwarping", "--checkpoint", "RUN"], "agent 'minwarping' takes no checkpoint"),
    ],
)
def test_missing_or_misplaced_checkpoint_is_one_clear_error(argv, message, capsys):
    assert main(["homing", "run", *argv, "--episodes", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("panonav: error: ") and message in err[0]


def test_wrong_checkpoint_is_one_clear_error(learned_runs, tmp_path, capsys):
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a checkpoint")
    cases = [
        (["--agent", "hybrid-mw", "--checkpoint", str(learned_runs["hybrid-vc"])],
         "is a compass model trained with the 'triplet' objective; 'hybrid-mw' needs minwarping"),
        (["--agent", "hybrid-vc", "--checkpoint", str(learned_runs["cosplace"] / "best.pt")],
         "a 'retrieval' checkpoint, expected a 'hybrid' one"),
        (["--agent", "hybrid-vc", "--checkpoint", str(junk)], "not a readable torch checkpoint"),
    ]
    for argv, message in cases:
        assert main(["homing", "run", *argv, "--episodes", "1"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("panonav: error: ") and message in err[0], err


class _DistanceField:
    """A kinematic robot (unicycle, the env's limits) and an estimator of it: ``d_min`` grows
    with the distance from home (plus seeded noise), ``psi`` is the true yaw."""

    def __init__(self, start: tuple[float, float, float], noise: float, seed: int) -> None:
        self.x, self.y, self.yaw = start
        self.noise, self.rng = noise, np.random.default_rng(seed)

    def estimate(self, snapshot, current) -> tuple[float, float, float]:
        r = math.hypot(self.x, self.y)
        return min(1.0, 0.05 + 0.1 * r + self.noise * float(self.rng.normal())), math.nan, self.yaw

    def reset(self) -> None:
        pass

    def move(self, action: np.ndarray, dt: float = 0.1) -> None:
        self.yaw = (self.yaw + float(action[1]) * 2.0 * dt + math.pi) % (2 * math.pi) - math.pi
        self.x += float(action[0]) * 0.3 * dt * math.cos(self.yaw)
        self.y += float(action[0]) * 0.3 * dt * math.sin(self.yaw)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_compass_descent_reaches_the_minimum_and_stops(seed):
    rng = np.random.default_rng(seed)
    a, r = rng.uniform(-math.pi, math.pi), rng.uniform(0.5, 1.5)
    field = _DistanceField((r * math.cos(a), r * math.sin(a), rng.uniform(-math.pi, math.pi)), 0.003, seed)
    agent = CompassDescentAgent(field, CompassDescentParams())
    obs = {"snapshot": None, "current": None}
    agent.reset(obs, {})
    for _ in range(1000):
        action = agent.act(obs, {})
        if agent.stopped:
            break
        field.move(action)
    assert agent.stopped
    assert math.hypot(field.x, field.y) < 0.15


def test_learned_localization_agents(learned_runs, capsys):
    for agent in ("hybrid-mw", "hybrid-vc", "cosplace"):
        assert main(["localization", "run", "--agent", agent, "--checkpoint", str(learned_runs[agent]),
                     "--episodes", "1", "--max-steps", "3", "--spacing", "1.0", "--json"]) == 0
        res = _last_json(capsys)
        assert res["agent"] == agent and res["steps"] == 3 and 0.0 <= res["accuracy"] <= 1.0
    loc = LocalizationAgent("cosplace", checkpoint=str(learned_runs["cosplace"]))
    maps = np.random.default_rng(0).integers(0, 256, (4, 48, 288), dtype=np.uint8)
    assert loc.act({"current": maps[2], "map": maps}) == 2  # the map image itself is the nearest
    assert main(["localization", "run", "--agent", "cosplace", "--checkpoint",
                 str(learned_runs["hybrid-vc"]), "--episodes", "1"]) == 2
    assert "a 'hybrid' checkpoint, expected a 'retrieval' one" in capsys.readouterr().err
    assert main(["localization", "run", "--agent", "hybrid-vc", "--episodes", "1"]) == 2
    assert "agent 'hybrid-vc' needs --checkpoint" in capsys.readouterr().err
    with pytest.raises(ValueError, match="method 'compass' takes no checkpoint"):
        LocalizationAgent("compass", checkpoint="RUN")


def test_matrix_with_a_hybrid_agent_resumes_per_checkpoint(learned_runs, tmp_path, capsys):
    out = tmp_path / "matrix"
    argv = ["homing", "matrix", "--settings", "computer-lab", "--agents", "minwarping,hybrid-vc",
            "--checkpoint", f"hybrid-vc={learned_runs['hybrid-vc']}", "--episodes", "1",
            "--max-steps", "5", "--out", str(out)]
    assert main(argv) == 0
    cell = json.loads((out / "cells" / "computer-lab__same__hybrid-vc.json").read_text())
    assert cell["run"]["checkpoints"] == {"hybrid-vc": str(learned_runs["hybrid-vc"].resolve())}
    assert "hybrid-vc" in (out / "matrix.md").read_text()
    capsys.readouterr()
    assert main(argv) == 0
    assert "resuming: 2 of 2 cells done" in capsys.readouterr().out
    cells = plan_cells(["computer-lab"], agents=["hybrid-mw"])
    with pytest.raises(ValueError, match="agent 'hybrid-mw' needs --checkpoint"):
        run_matrix(tmp_path / "m2", cells, episodes=1)
    with pytest.raises(ValueError, match="given for hybrid-vc, which are not hybrid agents of this matrix"):
        run_matrix(tmp_path / "m2", cells, episodes=1, checkpoints={"hybrid-vc": "x"})


def test_demo_presets_fit_the_homing_env():
    """``make demo`` trains hybrid-mw-tiny on homing-tiny and runs it in Homing-v0: the dataset
    must have the env's observation format (no prefilter, no HDR) and both splits."""
    from sim.capture.spec import load_spec
    from sim.envs.config import HomingConfig
    from vpr.learning.hybrid.train import resolve_config
    from vpr.learning.runs import load_config

    spec = load_spec("homing-tiny")
    assert spec.formats == (HomingConfig().format,) and not spec.prefilter and not spec.hdr
    assert {s.split for s in spec.settings} == {"training", "validation"}
    for name, method in (("hybrid-mw-tiny", "minwarping"), ("hybrid-vc-tiny", "compass")):
        assert resolve_config(load_config(name, "hybrid"))["model"]["method"] == method
