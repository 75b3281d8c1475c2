"""``panonav homing matrix``: cells, outcome classes, reports, resume per cell."""

from __future__ import annotations

import csv
import json

import cv2
import pytest

from agents.cli import main
from agents.homing_matrix import MatrixCell, matrix_table, plan_cells, run_matrix
from agents.homing_run import OUTCOMES, EpisodeRecord, classify, summarize


def _rec(success=False, collision=False, final=1.0, path=1.0, reason="stopped") -> EpisodeRecord:
    return EpisodeRecord(0, success, collision, 1.5, final, path, 50, reason, 3.0, 10.0)


def test_outcome_classes_from_the_episode_end():
    cases = {
        "success": _rec(success=True, final=0.05, reason="success"),
        "collision": _rec(collision=True, final=0.6, reason="collision"),
        "stopped_short": _rec(final=0.2),
        "stopped_far": _rec(final=0.31),
        "timeout_near": _rec(final=0.29, reason="truncated"),
        "timeout_stuck": _rec(final=1.4, path=0.1, reason="truncated"),
        "timeout_far": _rec(final=1.4, path=3.0, reason="truncated"),
    }
    assert set(cases) == set(OUTCOMES)
    for name, rec in cases.items():
        assert classify(rec, success_radius=0.15) == name
    assert classify(_rec(final=0.2), success_radius=0.05) == "stopped_far"  # "near" follows the radius
    s = summarize(list(cases.values()) + [_rec(final=0.2)], wall_s=1.0)
    assert s["outcomes"]["stopped_short"] == 2 and sum(s["outcomes"].values()) == 8


def test_plan_cells_conditions_and_bad_names():
    cells = plan_cells(["lab", "home-office"], ["same", "cross"], ["none", "ramp", "threshold"], ["oracle"])
    keys = [c.key for c in cells]
    # lab has night and a threshold but no ramp; home-office has night and a threshold
    # cross = both directions
    assert keys == ["lab__same__oracle", "lab__day-night__oracle", "lab__night-day__oracle",
                    "lab__threshold__oracle", "home-office__same__oracle", "home-office__day-night__oracle",
                    "home-office__night-day__oracle", "home-office__threshold__oracle"]
    assert cells[1].snapshot_variant == "day" and cells[1].current_variant == "night"
    assert cells[2].snapshot_variant == "night" and cells[2].current_variant == "day"
    one = plan_cells(["lab"], ["night-day"], ["none"], ["oracle"])
    assert [c.key for c in one] == ["lab__night-day__oracle"]
    assert plan_cells(["lab"], ["cross", "night-day"]) == plan_cells(["lab"], ["cross"])
    assert cells[0].snapshot_variant is None and cells[3].current_variant == "threshold"
    with pytest.raises(ValueError, match=r"ground: unknown 'stairs'; valid: none, ramp"):
        plan_cells(["lab"], ground=["stairs"])
    with pytest.raises(ValueError, match=r"settings: unknown 'moon'; valid: .*computer-lab"):
        plan_cells(["moon"])
    with pytest.raises(ValueError, match=r"agents: expected at least one of minwarping"):
        plan_cells(["lab"], agents=[])


def test_matrix_command_end_to_end_and_resume(tmp_path, capsys):
    out = tmp_path / "m"
    args = ["homing", "matrix", "--settings", "home-office", "--agents", "oracle", "--episodes", "2",
            "--max-steps", "12", "--start-radius", "0.5", "0.8", "--out", str(out)]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "home-office" in text and "all cells: success" in text
    cell_file = out / "cells" / "home-office__same__oracle.json"
    result = json.loads(cell_file.read_text())
    assert len(result["episodes"]) == 2 and result["run"]["max_steps"] == 12
    rows = list(csv.DictReader((out / "matrix.csv").open()))
    assert len(rows) == 1 and rows[0]["setting"] == "home-office" and rows[0]["episodes"] == "2"
    assert sum(int(rows[0][k]) for k in OUTCOMES) == 2  # every episode has a named class
    assert "| home-office | same | oracle | 2 |" in (out / "matrix.md").read_text()
    png = cv2.imread(str(out / "matrix.png"))
    assert png is not None and png.shape[0] > 100

    # the same run again: the finished cell is read back, not played again
    result["marker"] = "kept"
    cell_file.write_text(json.dumps(result))
    assert main(args) == 0
    assert "resuming: 1 of 1 cells done" in capsys.readouterr().out
    assert json.loads(cell_file.read_text())["marker"] == "kept"
    # other run settings: the cell is played again
    assert main(args[:-2] + ["--seed", "5", "--out", str(out)]) == 0
    assert "marker" not in json.loads(cell_file.read_text())


def test_resume_runs_only_the_missing_cell(tmp_path):
    a = MatrixCell("home-office", "same", "oracle", None, None)
    b = MatrixCell("home-office", "same", "random", None, None)
    kw = {"episodes": 1, "max_steps": 5, "start_radius": (0.5, 0.8)}
    first = run_matrix(tmp_path, [a], **kw)
    stamp = (tmp_path / "cells" / f"{a.key}.json").stat().st_mtime_ns
    both = run_matrix(tmp_path, [a, b], **kw)
    assert (tmp_path / "cells" / f"{a.key}.json").stat().st_mtime_ns == stamp
    assert both[0] == first[0] and both[1]["cell"]["agent"] == "random"
    assert [r["agent"] for r in matrix_table(both)] == ["oracle", "random"]
    assert not [p for p in (tmp_path / "cells").iterdir() if p.name.startswith(".")]  # no temp files
    with pytest.raises(ValueError, match="episodes must be an integer >= 1, got 0"):
        run_matrix(tmp_path, [a], episodes=0)
