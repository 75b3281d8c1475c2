"""``panonav homing run`` end to end."""

from __future__ import annotations

import json

from agents.cli import main


def test_homing_run_json(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(
        [
            "homing",
            "run",
            "--scene",
            "computer-lab",
            "--agent",
            "oracle",
            "--episodes",
            "2",
            "--seed",
            "3",
            "--start-radius",
            "0.5",
            "1.0",
            "--out",
            str(out),
            "--json",
        ]
    )
    assert code == 0
    captured = capsys.readouterr()
    summary = json.loads(captured.out)  # stdout holds the JSON object alone
    # progress went to stderr while it ran: the build line, one line per episode, the bar
    assert "homing: building computer-lab" in captured.err
    assert "episode 0 seed 3:" in captured.err and "episode 1 seed 4:" in captured.err
    assert "2/2" in captured.err
    for key in ("success_rate", "final_distance_median_m", "final_distance_mean_m", "spl", "steps_per_s"):
        assert isinstance(summary[key], float | int), key
    assert summary["episodes"] == 2 and summary["success_rate"] == 1.0
    assert sorted(p.name for p in out.glob("episode_*.png")) == ["episode_000.png", "episode_001.png"]
    assert json.loads((out / "summary.json").read_text())["episodes"][0]["seed"] == 3


def test_homing_run_text_and_bad_scene(capsys):
    assert main(["homing", "run", "--agent", "random", "--episodes", "1", "--max-steps", "3"]) == 0
    assert "success rate" in capsys.readouterr().out
    assert main(["homing", "run", "--scene", "no-such-room", "--episodes", "1"]) == 2
    assert "panonav: error: unknown scene 'no-such-room'" in capsys.readouterr().err


def test_bench_homing_reports_the_in_run_reference(capsys):
    assert main(["bench", "homing", "--steps", "3", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    for key in ("physics_ms", "render_ms", "agent_ms", "env_step_ms", "steps_per_s", "steps_per_cpu_s",
                "test_room_pano384full_per_s"):
        assert res[key] > 0, key
    assert main(["bench", "homing", "--steps", "3"]) == 0
    assert "steps/s / reference" in capsys.readouterr().out
