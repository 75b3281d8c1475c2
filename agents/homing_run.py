"""Closed-loop homing runs: episodes of ``panonav/Homing-v0`` with an agent, and their metrics.

:func:`run_homing` plays ``episodes`` seeded episodes (episode ``i`` resets with ``seed + i``, so
every episode can be replayed alone) and returns a :class:`HomingRunResult`: per-episode records
and the summary

- ``success_rate``: fraction of episodes ending within the success radius and stopped;
- ``final_distance_mean_m`` / ``final_distance_median_m``: distance to home at the end, m;
- ``spl``: success weighted by path length, ``mean(S_i * l_i / max(p_i, l_i))`` with ``l_i`` the
  straight start-home distance (the start has a clear straight path home) and ``p_i`` the path
  driven, m;
- ``steps_per_s``: env steps per second of wall time in the loop (env step with physics and one
  render, plus the agent), and ``agent_ms`` / ``env_ms``: median time per step of each;
- ``outcomes``: the number of episodes of each class of :data:`OUTCOMES` (:func:`classify`).

Outcome classes, from how an episode ended (``near`` = within twice the success radius):
``success``; ``collision`` (touched a wall or furniture: the episode ends); ``stopped_short``
(stopped near home but outside the success radius); ``stopped_far`` (stopped early, far from
home); ``timeout_near`` (the step limit, near home: circling about it); ``timeout_stuck`` (the
step limit after driving less than ``STUCK_PATH_M``: stuck or turning on the spot);
``timeout_far`` (the step limit elsewhere: lost).

With ``out`` set, each episode's top-down trajectory is written to ``out/episode_XXX.png`` and
the summary plus records to ``out/summary.json``.
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from agents.homing import HomingAgent, make_agent
from vpr.data.atomic import atomic_write_bytes

__all__ = ["EpisodeRecord", "HomingRunResult", "OUTCOMES", "classify", "run_homing", "summarize"]

OUTCOMES = ("success", "collision", "stopped_short", "stopped_far", "timeout_near", "timeout_stuck",
            "timeout_far")
STUCK_PATH_M = 0.25


@dataclass
class EpisodeRecord:
    """One episode: seed, outcome, distances (m), path length (m), steps and the end reason."""

    seed: int
    success: bool
    collision: bool
    start_distance_m: float
    final_distance_m: float
    path_length_m: float
    steps: int
    reason: str
    agent_ms: float
    env_ms: float


@dataclass
class HomingRunResult:
    """Summary (see the module docstring) plus the episode records and the run's settings."""

    summary: dict[str, Any]
    episodes: list[EpisodeRecord] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        """Plain JSON-ready dict: ``{**summary, "episodes": [...]}``."""
        return {**self.summary, "episodes": [asdict(e) for e in self.episodes]}


def classify(record: EpisodeRecord, success_radius: float) -> str:
    """The outcome class of an episode (one of :data:`OUTCOMES`; see the module docstring)."""
    near = record.final_distance_m < 2.0 * success_radius
    if record.success:
        return "success"
    if record.collision:
        return "collision"
    if record.reason == "stopped":
        return "stopped_short" if near else "stopped_far"
    if near:
        return "timeout_near"
    return "timeout_stuck" if record.path_length_m < STUCK_PATH_M else "timeout_far"


def summarize(records: list[EpisodeRecord], wall_s: float, success_radius: float = 0.15) -> dict[str, Any]:
    """The summary figures of ``records`` (``wall_s``: seconds spent in the stepping loops;
    ``success_radius``, m, separates the ``near`` outcome classes)."""
    n = len(records)
    if n == 0:
        raise ValueError("no episodes to summarize")
    classes = [classify(r, success_radius) for r in records]
    final = np.array([r.final_distance_m for r in records])
    spl = [
        float(r.success) * r.start_distance_m / max(r.path_length_m, r.start_distance_m, 1e-9)
        for r in records
    ]
    steps = sum(r.steps for r in records)
    return {
        "episodes": n,
        "success_rate": sum(r.success for r in records) / n,
        "collision_rate": sum(r.collision for r in records) / n,
        "final_distance_mean_m": float(final.mean()),
        "final_distance_median_m": float(np.median(final)),
        "spl": float(np.mean(spl)),
        "steps": int(steps),
        "steps_per_s": steps / wall_s if wall_s > 0 else math.nan,
        "agent_ms": float(np.median([r.agent_ms for r in records])),
        "env_ms": float(np.median([r.env_ms for r in records])),
        "outcomes": {c: classes.count(c) for c in OUTCOMES if c in classes},
    }


def _reason(info: dict[str, Any], truncated: bool) -> str:
    if info["success"]:
        return "success"
    if info["collision"]:
        return "collision"
    if info["stopped"]:
        return "stopped"
    return "truncated" if truncated else "running"


def run_episode(env: Any, agent: HomingAgent, seed: int) -> tuple[EpisodeRecord, float]:
    """Play one episode; return its record and the wall time of the stepping loop (s)."""
    obs, info = env.reset(seed=seed)
    agent.reset(obs, info)
    t_agent = t_env = 0.0
    t_start = time.perf_counter()
    agent_ms, env_ms = [], []
    while True:
        t0 = time.perf_counter()
        action = agent.act(obs, info)
        t1 = time.perf_counter()
        obs, _, terminated, truncated, info = env.step(action)
        t2 = time.perf_counter()
        agent_ms.append((t1 - t0) * 1e3)
        env_ms.append((t2 - t1) * 1e3)
        t_agent, t_env = t_agent + t1 - t0, t_env + t2 - t1
        if terminated or truncated:
            break
    wall = time.perf_counter() - t_start
    rec = EpisodeRecord(
        seed=seed,
        success=bool(info["success"]),
        collision=bool(info["collision"]),
        start_distance_m=float(info["start_distance"]),
        final_distance_m=float(info["distance"]),
        path_length_m=float(info["path_length"]),
        steps=int(info["step"]),
        reason=_reason(info, truncated),
        agent_ms=float(np.median(agent_ms)),
        env_ms=float(np.median(env_ms)),
    )
    return rec, wall


def run_homing(
    scene: str = "computer-lab",
    snapshot_variant: str | None = None,
    current_variant: str | None = None,
    agent: str = "minwarping",
    episodes: int = 10,
    seed: int = 0,
    out: str | Path | None = None,
    progress: bool = False,
    env_params: dict[str, Any] | None = None,
    agent_params: dict[str, Any] | None = None,
    checkpoint: str | Path | None = None,
) -> HomingRunResult:
    """Run ``episodes`` closed-loop homing episodes and return the metrics.

    Args:
        scene, snapshot_variant, current_variant: the setting (see :class:`sim.envs.config.HomingConfig`).
        agent: a name of :data:`agents.homing.AGENTS` (``minwarping``, ``oracle``, ``random``,
            ``hybrid-mw``, ``hybrid-vc``).
        episodes: number of episodes (>= 1); episode ``i`` uses seed ``seed + i``.
        out: folder for ``episode_XXX.png`` trajectory images and ``summary.json`` (None = none).
        progress: progress on stderr (stdout stays free for results, e.g. ``--json``): a line when
            the scene is being built (it bakes uncached lighting first), a tqdm bar over the
            episodes and one line per finished episode.
        env_params: further :class:`~sim.envs.config.HomingConfig` fields.
        agent_params: parameters of the agent's constructor.
        checkpoint: the hybrid agents' ``panonav train hybrid`` run folder or ``.pt`` file (loaded,
            and rejected if wrong, before the scene is built).
    """
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"episodes must be an integer >= 1, got {episodes!r}")
    from sim.envs.config import HomingConfig
    from sim.envs.homing import HomingEnv

    config = HomingConfig().replace(scene=scene, snapshot_variant=snapshot_variant,
                                    current_variant=current_variant, **(env_params or {}))
    ag = make_agent(agent, seed=seed, control_period=config.control_period, params=agent_params,
                    checkpoint=checkpoint, fmt=config.format)
    out_dir = Path(out) if out is not None else None
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
    if progress:
        print(f"homing: building {scene} (lighting is baked first unless cached) ...", file=sys.stderr,
              flush=True)
    env = HomingEnv(config, render_mode="rgb_array" if out_dir is not None else None)
    try:
        records: list[EpisodeRecord] = []
        wall = 0.0
        bar = tqdm(total=episodes, desc="homing", unit="episode", file=sys.stderr, disable=not progress,
                   dynamic_ncols=True)
        for i in range(episodes):
            rec, dt = run_episode(env, ag, seed + i)
            records.append(rec)
            wall += dt
            if out_dir is not None:
                import cv2

                cv2.imwrite(str(out_dir / f"episode_{i:03d}.png"), env.render()[:, :, ::-1])
            if progress:
                bar.write(
                    f"episode {i} seed {rec.seed}: {rec.reason} start {rec.start_distance_m:.2f} m final "
                    f"{rec.final_distance_m:.3f} m path {rec.path_length_m:.2f} m steps {rec.steps}",
                    file=sys.stderr,
                )
                bar.update()
        bar.close()
        summary = {
            "scene": env.world.scene.name,
            "snapshot_variant": env.world.reference_variant,
            "current_variant": env.world.current_variant,
            "agent": agent,
            "checkpoint": str(checkpoint) if checkpoint is not None else None,
            "seed": seed,
            "start_radius_m": list(env.config.start_radius),
            "success_radius_m": env.config.success_radius,
            **summarize(records, wall, env.config.success_radius),
        }
    finally:
        env.close()
    result = HomingRunResult(summary=summary, episodes=records)
    if out_dir is not None:
        text = json.dumps(result.to_json(), indent=2) + "\n"
        atomic_write_bytes(out_dir / "summary.json", text.encode())
    return result


def bench_homing(scene: str = "computer-lab", steps: int = 100, seed: int = 0) -> dict[str, float]:
    """Time the closed loop (env step with physics and one render, plus the MinWarping agent).

    Runs ``steps`` env steps (resetting when an episode ends) and returns milliseconds per step of
    ``physics`` (one control period of MuJoCo), ``render`` (one panorama), ``agent`` (one
    MinWarping estimate and the controller), ``env_step`` (the whole ``env.step``) and
    ``steps_per_s`` of the loop, ``steps_per_cpu_s`` (per CPU second of this process, which other
    load disturbs less) and ``test_room_pano384full_per_s``, the render benchmark's in-run reference
    (:func:`sim.render.bench.test_room_rate`) measured in the same process, so that runs on busy
    machines compare as ratios. The loop and the reference both run on one thread
    (:func:`sim.render.bench.one_core`: llvmpipe, OpenCV and torch pinned to one thread; llvmpipe
    only if this process has no GL context yet, as in a fresh ``panonav bench homing``).
    """
    from sim.render.bench import one_core

    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
        raise ValueError(f"steps must be an integer >= 1, got {steps!r}")
    with one_core():
        return _bench_homing(scene, steps, seed)


def _bench_homing(scene: str, steps: int, seed: int) -> dict[str, float]:
    from sim.envs.homing import HomingEnv
    from sim.render.bench import test_room_rate

    env = HomingEnv(scene=scene)
    try:
        agent = make_agent("minwarping", control_period=env.config.control_period)
        obs, info = env.reset(seed=seed)
        agent.reset(obs, info)
        t_agent, t_env = [], []
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(steps):
            a = time.perf_counter()
            action = agent.act(obs, info)
            b = time.perf_counter()
            obs, _, term, trunc, info = env.step(action)
            c = time.perf_counter()
            t_agent.append(b - a)
            t_env.append(c - b)
            if term or trunc:
                obs, info = env.reset()
                agent.reset(obs, info)
        loop, loop_cpu = time.perf_counter() - t0, time.process_time() - c0
        world, n = env.world, min(steps, 30)
        a = time.perf_counter()
        for _ in range(n):
            world.step(0.1, 0.2, env.config.control_period)
        b = time.perf_counter()
        for _ in range(n):
            world.render()
        c = time.perf_counter()
    finally:
        env.close()
    return {
        "scene": env.world.scene.name,
        "steps": steps,
        "physics_ms": (b - a) / n * 1e3,
        "render_ms": (c - b) / n * 1e3,
        "agent_ms": float(np.median(t_agent)) * 1e3,
        "env_step_ms": float(np.median(t_env)) * 1e3,
        "steps_per_s": steps / loop,
        "steps_per_cpu_s": steps / max(loop_cpu, 1e-9),
        "test_room_pano384full_per_s": test_room_rate(),
    }
