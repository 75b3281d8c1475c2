"""The homing matrix: closed-loop homing over settings x illumination x ground features x agents.

A *cell* is one setting (scene), one condition and one agent; :func:`run_cell` plays its episodes
with :func:`agents.homing_run.run_homing` (the code of ``panonav homing run``). Conditions:

- ``same``: the scene's first (constant) lighting variant for the snapshot and the current views;
- ``day-night``: snapshot under the first variant ("day"), current views under ``night``;
- ``night-day``: the other direction, snapshot under ``night``, current views under the first
  variant (``--illumination cross`` asks for both directions; scenes without a ``night``
  variant have neither cell);
- a ground feature (``ramp``, ``threshold``, ``carpet``, ``bump``): the same light, the robot
  driving in the world with that feature built in (scenes without it have no such cell).

:func:`run_matrix` runs the cells, one process each in a ``spawn`` pool of ``workers`` (or Ray
tasks with ``ray``), and writes into ``out``:

- ``cells/<setting>__<condition>__<agent>.json``: one cell's summary and episodes, written
  atomically (:mod:`vpr.data.atomic`) when the cell is done. A rerun skips every cell whose file
  holds the same run settings (episodes, seed, start radius, step limit, the hybrid agents'
  checkpoints): the matrix resumes per cell;
- ``matrix.md``, ``matrix.csv``: one row per cell (success, SPL, final distance, collisions,
  steps/s, every outcome class of :data:`agents.homing_run.OUTCOMES` with its count);
- ``matrix.png``: heat map of the success rate, settings x conditions, one panel per agent;
- ``trajectories/<cell>/episode_XXX.png`` with ``trajectories=True``.
"""

from __future__ import annotations

import csv
import io
import json
import math
import multiprocessing as mp
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from agents.homing import AGENTS, HYBRID_AGENTS
from agents.homing_run import OUTCOMES
from vpr.data.atomic import atomic_write_bytes

__all__ = ["ILLUMINATIONS", "GROUNDS", "MatrixCell", "plan_cells", "run_cell", "run_matrix",
           "matrix_table", "write_reports"]

#: ``--illumination`` choices: ``cross`` stands for both directions (:data:`CROSS_DIRECTIONS`)
ILLUMINATIONS = ("same", "cross", "day-night", "night-day")
CROSS_DIRECTIONS = ("day-night", "night-day")
GROUNDS = ("none", "ramp", "threshold", "carpet", "bump")
CROSS_VARIANT = "night"


@dataclass(frozen=True)
class MatrixCell:
    """One cell: ``setting`` (scene name), ``condition`` (``same``, ``day-night``, ``night-day`` or a
    ground feature),
    ``agent``; ``snapshot_variant`` / ``current_variant`` as passed to the environment."""

    setting: str
    condition: str
    agent: str
    snapshot_variant: str | None
    current_variant: str | None

    @property
    def key(self) -> str:
        """File-name stem of the cell: ``<setting>__<condition>__<agent>``."""
        return f"{self.setting}__{self.condition}__{self.agent}"


def _choices(name: str, values: list[str], valid: tuple[str, ...]) -> list[str]:
    if not values:
        raise ValueError(f"{name}: expected at least one of {', '.join(valid)}, got none")
    bad = [v for v in values if v not in valid]
    if bad:
        raise ValueError(f"{name}: unknown {', '.join(map(repr, bad))}; valid: {', '.join(valid)}")
    return list(dict.fromkeys(values))


def plan_cells(settings: list[str] | None = None, illumination: tuple[str, ...] | list[str] = ("same",),
               ground: tuple[str, ...] | list[str] = ("none",),
               agents: tuple[str, ...] | list[str] = ("minwarping",)) -> list[MatrixCell]:
    """The cells of a matrix, in order setting, condition, agent.

    Args:
        settings: scene names (None = every shipped setting).
        illumination: ``same``, ``day-night``, ``night-day`` and/or ``cross`` (both directions);
            cells on flat ground, i.e. with ground ``none``.
        ground: ``none`` and/or ground features; a feature gives same-light cells in the scenes
            that have it.
        agents: agent names (:data:`agents.homing.AGENTS`).

    Raises:
        ValueError: an unknown setting, illumination, ground feature or agent.
    """
    from scenes import scene_names
    from sim.world.spec import load_spec

    names = scene_names()
    settings = names if settings is None else _choices("settings", list(settings), tuple(names))
    illumination = _choices("illumination", list(illumination), ILLUMINATIONS)
    if "cross" in illumination:
        at = illumination.index("cross")
        illumination = list(dict.fromkeys(illumination[:at] + list(CROSS_DIRECTIONS) + illumination[at + 1:]))
    ground = _choices("ground", list(ground), GROUNDS)
    agents = _choices("agents", list(agents), AGENTS)
    cells = []
    for setting in settings:
        variants = list(load_spec(setting).variants)
        first = variants[0]
        conditions: list[tuple[str, str | None, str | None]] = []
        if "none" in ground:
            if "same" in illumination:
                conditions.append(("same", None, None))
            if CROSS_VARIANT in variants:
                directions = {"day-night": (first, CROSS_VARIANT), "night-day": (CROSS_VARIANT, first)}
                conditions += [(c, *directions[c]) for c in illumination if c in directions]
        conditions += [(g, first, g) for g in ground if g != "none" and g in variants]
        cells += [MatrixCell(setting, c, a, s, v) for c, s, v in conditions for a in agents]
    return cells


def run_cell(cell: MatrixCell, run: dict[str, Any], trajectories: Path | None = None) -> dict[str, Any]:
    """Play one cell's episodes; return ``{"cell": ..., "run": run, **summary, "episodes": [...]}``.

    ``run`` holds ``episodes``, ``seed`` and optionally ``start_radius`` (m, m), ``max_steps`` and
    ``checkpoints`` (``{agent: run folder}`` of the hybrid agents).
    """
    from agents.homing_run import run_homing

    env_params = {k: run[k] for k in ("start_radius", "max_steps") if run.get(k) is not None}
    if "start_radius" in env_params:
        env_params["start_radius"] = tuple(env_params["start_radius"])
    res = run_homing(scene=cell.setting, snapshot_variant=cell.snapshot_variant,
                     current_variant=cell.current_variant, agent=cell.agent,
                     episodes=int(run["episodes"]), seed=int(run["seed"]), out=trajectories,
                     env_params=env_params, checkpoint=(run.get("checkpoints") or {}).get(cell.agent))
    return {"cell": asdict(cell), "run": dict(run), **res.to_json()}


def _cell_worker(cell: MatrixCell, run: dict[str, Any], trajectories: str | None) -> dict[str, Any]:
    """Process-pool / Ray task body: one core per cell, then :func:`run_cell`."""
    from sim.capture.engine import single_thread_worker

    single_thread_worker()
    return run_cell(cell, run, Path(trajectories) if trajectories else None)


def _load_done(path: Path, run: dict[str, Any]) -> dict[str, Any] | None:
    """A finished cell's result, if ``path`` holds one made with the same ``run`` settings."""
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    return data if data.get("run") == json.loads(json.dumps(run)) else None


def run_matrix(out: str | Path, cells: list[MatrixCell], episodes: int, seed: int = 0,
               start_radius: tuple[float, float] | None = None, max_steps: int | None = None,
               workers: int = 1, ray: str | None = None, trajectories: bool = False,
               progress: bool = False, checkpoints: dict[str, str] | None = None) -> list[dict[str, Any]]:
    """Run (or resume) the cells and write the reports; return the cell results in cell order.

    Args:
        out: output folder (see the module docstring).
        cells: from :func:`plan_cells`.
        episodes: episodes per cell (>= 1); episode ``i`` resets with ``seed + i``.
        start_radius, max_steps: environment settings (None = the defaults, 0.5-2 m, 400 steps).
        workers: cells in parallel (processes, or Ray tasks in flight); 1 = in this process.
        ray: a Ray address, or ``"local"`` for a loopback-only local Ray (None = no Ray).
        trajectories: write each episode's trajectory PNG.
        progress: print a line per finished cell.
        checkpoints: ``{agent: checkpoint}`` of the hybrid agents among the cells (each loaded once
            here first, so a wrong or missing one fails before any cell runs).
    """
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes must be an integer >= 1, got {episodes!r}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    if not cells:
        raise ValueError("cells: expected at least one cell, got none")
    checkpoints = _check_checkpoints(cells, checkpoints or {})
    out = Path(out)
    cell_dir = out / "cells"
    cell_dir.mkdir(parents=True, exist_ok=True)
    run = {"episodes": episodes, "seed": seed,
           "start_radius": list(start_radius) if start_radius is not None else None,
           "max_steps": max_steps}
    if checkpoints:
        run["checkpoints"] = checkpoints
    results: dict[str, dict[str, Any]] = {}
    todo = []
    for cell in cells:
        done = _load_done(cell_dir / f"{cell.key}.json", run)
        if done is not None:
            results[cell.key] = done
        else:
            todo.append(cell)
    if progress and results:
        print(f"resuming: {len(results)} of {len(cells)} cells done", flush=True)

    def finish(cell: MatrixCell, res: dict[str, Any]) -> None:
        atomic_write_bytes(cell_dir / f"{cell.key}.json", (json.dumps(res, indent=1) + "\n").encode())
        results[cell.key] = res
        if progress:
            print(f"{cell.key}: success {res['success_rate']:.2f}  SPL {res['spl']:.2f}  "
                  f"outcomes {_outcome_text(res)}  ({len(results)}/{len(cells)})", flush=True)

    traj = (lambda c: str(out / "trajectories" / c.key)) if trajectories else (lambda c: None)
    if ray is not None and todo:
        _run_ray(todo, run, traj, workers, ray, out, finish)
    elif workers == 1 or len(todo) <= 1:
        for cell in todo:
            t = traj(cell)
            finish(cell, run_cell(cell, run, Path(t) if t else None))
    elif todo:
        with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
            futures = {pool.submit(_cell_worker, c, run, traj(c)): c for c in todo}
            for fut in as_completed(futures):
                finish(futures[fut], fut.result())
    ordered = [results[c.key] for c in cells]
    write_reports(out, ordered)
    return ordered


def _check_checkpoints(cells: list[MatrixCell], checkpoints: dict[str, str]) -> dict[str, str]:
    """``checkpoints`` as absolute paths, after loading each hybrid agent of ``cells`` once."""
    from agents.homing import make_agent

    agents = list(dict.fromkeys(c.agent for c in cells))
    extra = sorted(set(checkpoints) - {a for a in agents if a in HYBRID_AGENTS})
    if extra:
        raise ValueError(f"checkpoints: given for {', '.join(extra)}, which are not hybrid agents of this "
                         f"matrix (its agents: {', '.join(agents)})")
    out = {a: str(Path(checkpoints[a]).resolve()) if a in checkpoints else None
           for a in agents if a in HYBRID_AGENTS}  # fmt: skip
    for agent, path in out.items():
        make_agent(agent, checkpoint=path)  # loads it: a wrong or missing checkpoint raises here
    return {a: p for a, p in out.items() if p is not None}


def _run_ray(todo: list[MatrixCell], run: dict[str, Any], traj: Any, workers: int, address: str,
             out: Path, finish: Any) -> None:
    """Cells as Ray tasks (at most ``workers`` in flight); ``local`` starts a loopback-only Ray
    (DESIGN.md "Third-party facts") with its session files in ``out/.ray``."""
    from sim.capture.ray_engine import connect_ray

    ray, started, _ = connect_ray(address, lambda: out.resolve() / ".ray", workers)
    try:
        task = ray.remote(num_cpus=1, max_retries=1)(_cell_worker)
        pending = list(reversed(todo))
        running: dict[Any, MatrixCell] = {}
        while pending or running:
            while pending and len(running) < workers:
                c = pending.pop()
                running[task.remote(c, run, traj(c))] = c
            done, _ = ray.wait(list(running), num_returns=1)
            finish(running.pop(done[0]), ray.get(done[0]))
    finally:
        if started:
            ray.shutdown()


def _outcome_text(res: dict[str, Any]) -> str:
    return ", ".join(f"{k} {v}" for k, v in res["outcomes"].items())


_COLUMNS = ("setting", "condition", "agent", "episodes", "success_rate", "spl", "final_distance_mean_m",
            "final_distance_median_m", "collision_rate", "steps_per_s") + OUTCOMES


def matrix_table(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per cell: the :data:`_COLUMNS` (outcome classes as counts, 0 where none)."""
    rows = []
    for r in results:
        c = r["cell"]
        row = {"setting": c["setting"], "condition": c["condition"], "agent": c["agent"]}
        row["episodes"] = len(r["episodes"])  # the summary's count; the JSON's "episodes" are records
        row.update({k: r[k] for k in _COLUMNS[4:10]})
        row.update({k: int(r["outcomes"].get(k, 0)) for k in OUTCOMES})
        rows.append(row)
    return rows


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return "nan" if not math.isfinite(v) else f"{v:.3f}" if abs(v) < 10 else f"{v:.1f}"
    return str(v)


def _markdown(rows: list[dict[str, Any]]) -> str:
    lines = ["# Homing matrix", "",
             "Success: within the success radius and stopped. Outcome classes (counts of episodes): "
             + ", ".join(OUTCOMES) + " (see `agents.homing_run`).", "",
             "| " + " | ".join(_COLUMNS) + " |", "|" + "---|" * len(_COLUMNS)]
    lines += ["| " + " | ".join(_fmt(r[k]) for k in _COLUMNS) + " |" for r in rows]
    totals = {k: sum(r[k] for r in rows) for k in OUTCOMES}
    n = sum(r["episodes"] for r in rows)
    lines += ["", f"All cells: {n} episodes; " + ", ".join(f"{k} {v}" for k, v in totals.items()) + "."]
    return "\n".join(lines) + "\n"


def _csv(rows: list[dict[str, Any]]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(_COLUMNS), lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    return buf.getvalue()


def write_reports(out: str | Path, results: list[dict[str, Any]]) -> list[Path]:
    """Write ``matrix.md``, ``matrix.csv`` and ``matrix.png`` of ``results`` into ``out``."""
    from agents.homing_heatmap import plot_success_heatmap

    out = Path(out)
    rows = matrix_table(results)
    md, cs, png = out / "matrix.md", out / "matrix.csv", out / "matrix.png"
    atomic_write_bytes(md, _markdown(rows).encode())
    atomic_write_bytes(cs, _csv(rows).encode())
    atomic_write_bytes(png, plot_success_heatmap(rows))
    return [md, cs, png]
