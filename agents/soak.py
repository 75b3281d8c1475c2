"""Soak benchmark: many steps of ``panonav/Homing-v0`` with the MinWarping agent, watching the
process for leaks (``panonav bench soak``).

The loop resets the environment whenever an episode ends (seed ``seed + episode``), so a long run
covers many resets. Every ``every`` steps it samples the resident set size (``VmRSS`` of
``/proc/self/status``), the open file descriptors (``/proc/self/fd``) and the open GL contexts
(live :class:`sim.render.gl_context.GLContext` objects not yet freed). Growth is measured from the
sample at the end of the warm-up (the first ``warmup`` steps: caches, lazily built tables and the
allocator's first pages fill there) to the last sample.
"""

from __future__ import annotations

import gc
import os
import time
from dataclasses import asdict, dataclass, field
from typing import Any

__all__ = ["SoakResult", "run_soak", "process_sample"]


@dataclass(frozen=True)
class SoakResult:
    """Figures of a soak run (MB = 1e6 bytes).

    Attributes:
        steps, episodes: env steps run and episodes started.
        warmup: steps before the reference sample.
        samples: ``(step, rss_mb, open_fds, gl_contexts)`` every ``every`` steps (and at the ends).
        rss_growth_mb, fd_growth, gl_growth: last sample minus the reference sample.
        rss_max_mb: the largest sampled RSS.
        wall_s: seconds of the whole run.
    """

    steps: int
    episodes: int
    warmup: int
    rss_growth_mb: float
    rss_max_mb: float
    fd_growth: int
    gl_growth: int
    wall_s: float
    samples: list[tuple[int, float, int, int]] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _rss_mb() -> float:
    with open("/proc/self/status", encoding="ascii") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024 / 1e6
    raise OSError("no VmRSS in /proc/self/status (the soak benchmark needs Linux)")


def _gl_contexts() -> int:
    from sim.render.gl_context import GLContext

    # type(), not isinstance(): isinstance() on a weakref proxy whose referent died (left in the
    # heap by other libraries) raises ReferenceError
    return sum(1 for o in gc.get_objects() if issubclass(type(o), GLContext) and o._inner is not None)


def process_sample() -> tuple[float, int, int]:
    """``(rss_mb, open_fds, gl_contexts)`` of this process now."""
    return _rss_mb(), len(os.listdir("/proc/self/fd")), _gl_contexts()


def run_soak(scene: str = "computer-lab", steps: int = 100_000, every: int = 1000, warmup: int = 500,
             seed: int = 0, max_steps: int = 200, progress: bool = False) -> SoakResult:
    """Step Homing-v0 with the MinWarping agent ``steps`` times and sample the process.

    Args:
        scene: scene name or spec path.
        steps: env steps in all (>= 1).
        every: steps between samples (>= 1).
        warmup: steps before the reference sample (0 <= warmup < steps).
        seed: episode ``i`` resets with ``seed + i``.
        max_steps: the env's step limit per episode (short episodes: many resets).
        progress: print one line per sample to stderr.

    Raises:
        ValueError: a count out of range.
    """
    import sys

    from agents.homing_run import make_agent
    from sim.envs.homing import HomingEnv
    from vpr.checks import check_int

    check_int("steps", steps, 1)
    check_int("every", every, 1)
    check_int("warmup", warmup, 0)
    check_int("max_steps", max_steps, 1)
    if warmup >= steps:
        raise ValueError(f"warmup: expected fewer steps than steps={steps}, got {warmup}")
    t0 = time.perf_counter()
    env = HomingEnv(scene=scene, max_steps=max_steps)
    episodes, samples, ref = 0, [], None
    try:
        agent = make_agent("minwarping", control_period=env.config.control_period)
        obs, info = env.reset(seed=seed)
        agent.reset(obs, info)
        episodes = 1
        for step in range(1, steps + 1):
            obs, _, term, trunc, info = env.step(agent.act(obs, info))
            if term or trunc:
                obs, info = env.reset(seed=seed + episodes)
                agent.reset(obs, info)
                episodes += 1
            if step == warmup or step % every == 0 or step == steps:
                sample = (step, *process_sample())
                samples.append(sample)
                if step >= warmup and ref is None:
                    ref = sample
                if progress:
                    print(f"soak: step {step}: RSS {sample[1]:.1f} MB, {sample[2]} fds, "
                          f"{sample[3]} GL contexts", file=sys.stderr, flush=True)
    finally:
        env.close()
    assert ref is not None  # warmup < steps: the sample at `warmup` (or later) exists
    last = samples[-1]
    return SoakResult(steps=steps, episodes=episodes, warmup=warmup,
                      rss_growth_mb=last[1] - ref[1], rss_max_mb=max(s[1] for s in samples),
                      fd_growth=last[2] - ref[2], gl_growth=last[3] - ref[3],
                      wall_s=time.perf_counter() - t0, samples=samples)
