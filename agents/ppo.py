"""Reinforcement-learning baseline: stable-baselines3 PPO on ``panonav/Homing-v0``, next to MinWarping.

``panonav homing ppo`` (:func:`train_and_compare`) trains PPO through gymnasium's own API: the env
comes from ``gymnasium.make("panonav/Homing-v0", ...)``, and gymnasium's own observation wrappers
turn its ``{"current", "snapshot"}`` uint8 panoramas into the one flat float vector in [0, 1]
that stable-baselines3's ``MlpPolicy`` takes (``FlattenObservation`` -> ``DtypeObservation`` ->
``RescaleObservation``: ``2 * h * w`` inputs, 27648 for ``pano288``). There is no adapter code
between the two libraries. After training, the deterministic policy and the MinWarping homing
agent (:class:`agents.homing.MinWarpingHomingAgent`) play the same evaluation episodes (the same
reset seeds, so the same start poses) with :func:`agents.homing_run.run_episode`, and
:func:`agents.homing_run.summarize` gives both the same figures (success rate, SPL, final
distance, outcome classes).

Outputs in ``out``: ``summary.json`` (budget, settings, both summaries and episode records, the
training episodes' returns and lengths), ``ppo_homing.zip`` (the policy: ``PPO.load``) and
``ppo_vs_minwarping.png`` (training returns over time steps; success rate and final distances of
both agents). Needs the optional extra ``rl`` (``pip install 'panonav[rl]'``:
stable-baselines3). Same seed, same machine and thread count: the same run.

Example (the documented one; ``--timesteps`` is the training budget in env steps)::

    panonav homing ppo --scene computer-lab --timesteps 20000 --episodes 20 --out runs/ppo
"""

from __future__ import annotations

import io
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from agents.homing import HomingAgent, make_agent
from agents.homing_run import EpisodeRecord, run_episode, summarize
from vpr.data.atomic import atomic_write_bytes

__all__ = ["make_training_env", "PolicyAgent", "train_and_compare", "json_ready"]


def _require_sb3() -> Any:
    try:
        import stable_baselines3
    except ModuleNotFoundError as err:
        if err.name != "stable_baselines3":
            raise
        raise ValueError("the PPO baseline needs stable-baselines3: pip install 'panonav[rl]' "
                         "(or pip install stable-baselines3)") from None
    return stable_baselines3


def make_training_env(env_kwargs: dict[str, Any], buffer_length: int = 100_000) -> Any:
    """``gymnasium.make("panonav/Homing-v0", **env_kwargs)`` with gymnasium's own wrappers:
    episode statistics, then the flat float32 observation in [0, 1] (``[2 * h * w]``)."""
    import gymnasium as gym
    from gymnasium.wrappers import (
        DtypeObservation,
        FlattenObservation,
        RecordEpisodeStatistics,
        RescaleObservation,
    )

    import sim  # noqa: F401  (registers the environments)

    env = RecordEpisodeStatistics(gym.make("panonav/Homing-v0", **env_kwargs), buffer_length=buffer_length)
    env = DtypeObservation(FlattenObservation(env), np.float32)
    return RescaleObservation(env, np.float32(0.0), np.float32(1.0))


class PolicyAgent(HomingAgent):
    """A trained stable-baselines3 policy as a homing agent (deterministic actions) on the
    observations of :func:`make_training_env`."""

    name = "ppo"

    def __init__(self, model: Any) -> None:
        super().__init__()
        self.model = model

    def act(self, obs: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        action, _ = self.model.predict(obs, deterministic=True)
        return np.asarray(action, dtype=np.float32)


def _evaluate(env: Any, agent: HomingAgent, seeds: list[int], success_radius: float,
              label: str, progress: bool) -> tuple[dict[str, Any], list[EpisodeRecord]]:
    records, wall = [], 0.0
    for seed in seeds:
        rec, dt = run_episode(env, agent, seed)
        records.append(rec)
        wall += dt
        if progress:
            print(f"{label} episode seed {seed}: {rec.reason} start {rec.start_distance_m:.2f} m final "
                  f"{rec.final_distance_m:.3f} m steps {rec.steps}", flush=True)
    return summarize(records, wall, success_radius), records


def _plot(returns: list[float], lengths: list[int], results: dict[str, dict[str, Any]],
          finals: dict[str, list[float]], title: str) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(13, 3.6))
    if returns:
        steps = np.cumsum(lengths)
        ax[0].plot(steps, returns, ".", alpha=0.4, label="episode")
        k = max(1, len(returns) // 20)
        if k > 1:
            smooth = np.convolve(returns, np.ones(k) / k, mode="valid")
            ax[0].plot(steps[k - 1:], smooth, "-", label=f"mean of {k}")
        ax[0].legend(fontsize=8)
    ax[0].set_xlabel("training env steps")
    ax[0].set_ylabel("episode return")
    ax[0].set_title("PPO training")
    names = list(results)
    bars = ax[1].bar(names, [results[n]["success_rate"] for n in names], color=["tab:orange", "tab:blue"])
    ax[1].bar_label(bars, fmt="%.2f")
    ax[1].set_ylim(0, 1)
    ax[1].set_ylabel("success rate")
    ax[1].set_title(f"evaluation ({results[names[0]]['episodes']} episodes, same starts)")
    ax[2].boxplot([finals[n] for n in names], tick_labels=names)
    ax[2].axhline(0.15, color="grey", ls="--", lw=1, label="success radius")
    ax[2].set_ylabel("final distance to home (m)")
    ax[2].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    return buf.getvalue()


def json_ready(x: Any) -> Any:
    """``x`` with every non-finite float (nested in dicts and lists) replaced by None (JSON has no NaN)."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: json_ready(v) for k, v in x.items()}
    if isinstance(x, list):
        return [json_ready(v) for v in x]
    return x


def train_and_compare(out: str | Path, scene: str = "computer-lab", timesteps: int = 20_000,
                      episodes: int = 20, seed: int = 0, n_steps: int = 512, batch_size: int = 64,
                      learning_rate: float = 3e-4, max_steps: int | None = None,
                      eval_seed: int = 10_000, device: str = "cpu", threads: int = 1,
                      progress: bool = False) -> dict[str, Any]:
    """Train PPO for ``timesteps`` env steps, evaluate it and MinWarping on ``episodes`` episodes.

    Args:
        out: output folder (see the module docstring).
        scene: the Homing-v0 scene (same light: the scene's first variant).
        timesteps: training budget, env steps (>= ``n_steps``).
        episodes: evaluation episodes per agent; episode ``i`` resets with ``eval_seed + i``
            (training resets come from ``seed``, so evaluation starts are not training starts).
        seed: seed of PPO (policy initialisation, sampling) and of the training resets.
        n_steps, batch_size, learning_rate: PPO's rollout length per update, minibatch size and
            learning rate (the other PPO parameters are stable-baselines3's defaults).
        max_steps: the env's step limit per episode (None = its default, 400).
        eval_seed: first evaluation reset seed.
        device: torch device of the policy.
        threads: torch threads of this process (default 1: the policy's small matrices gain
            nothing from more, and with the renderer on a busy 2-core machine two threads made
            training ~2.5x slower, measured 13 vs 35 env steps/s).
        progress: a progress bar while training and a line per evaluation episode.

    Returns:
        the summary written to ``summary.json``: ``ppo`` and ``minwarping`` (the figures of
        :func:`agents.homing_run.summarize`), ``budget_timesteps``, ``train_s``,
        ``train_steps_per_s``, ``training_episodes`` and the settings.

    Raises:
        ValueError: stable-baselines3 missing, or a bad budget, episode count or env setting.
    """
    for name, value, low in (("timesteps", timesteps, 1), ("episodes", episodes, 1), ("n_steps", n_steps, 2),
                             ("batch_size", batch_size, 2)):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    if timesteps < n_steps:
        raise ValueError(f"timesteps ({timesteps}) must be at least n_steps ({n_steps}): PPO updates "
                         f"after every n_steps env steps")
    _require_sb3()
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import Logger

    from vpr.learning.runs import check_device

    check_device(device)
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise ValueError(f"threads must be an integer >= 1, got {threads!r}")
    torch.set_num_threads(threads)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    env_kwargs: dict[str, Any] = {"scene": scene}
    if max_steps is not None:
        env_kwargs["max_steps"] = max_steps
    env = make_training_env(env_kwargs)
    try:
        env.reset(seed=seed)
        env.action_space.seed(seed)
        torch.manual_seed(seed)
        model = PPO("MlpPolicy", env, n_steps=n_steps, batch_size=batch_size, learning_rate=learning_rate,
                    seed=seed, device=device, verbose=0)
        # SB3's default logger makes an empty SB3-<date> folder in the system temp dir on every
        # learn(); a logger without outputs writes nothing anywhere
        model.set_logger(Logger(folder=None, output_formats=[]))
        t0 = time.perf_counter()
        model.learn(total_timesteps=timesteps, progress_bar=progress)
        train_s = time.perf_counter() - t0
        model.save(out / "ppo_homing.zip")
        stats = env.get_wrapper_attr("return_queue"), env.get_wrapper_attr("length_queue")
        returns, lengths = [float(r) for r in stats[0]], [int(n) for n in stats[1]]
        base = env.unwrapped
        cfg = base.config
        seeds = [eval_seed + i for i in range(episodes)]
        ppo, ppo_recs = _evaluate(env, PolicyAgent(model), seeds, cfg.success_radius, "ppo", progress)
        mw_agent = make_agent("minwarping", control_period=cfg.control_period)
        mw, mw_recs = _evaluate(base, mw_agent, seeds, cfg.success_radius, "minwarping", progress)
        setting = {"scene": base.world.scene.name, "snapshot_variant": base.world.reference_variant,
                   "current_variant": base.world.current_variant, "start_radius_m": list(cfg.start_radius),
                   "success_radius_m": cfg.success_radius, "max_steps": cfg.max_steps}  # fmt: skip
    finally:
        env.close()
    summary = {
        **setting,
        "budget_timesteps": timesteps,
        "seed": seed,
        "eval_seeds": [seeds[0], seeds[-1]],
        "threads": threads,
        "ppo_params": {"policy": "MlpPolicy", "n_steps": n_steps, "batch_size": batch_size,
                       "learning_rate": learning_rate, "observation": "flattened current+snapshot in [0, 1]"},
        "train_s": train_s,
        "train_steps_per_s": timesteps / train_s if train_s > 0 else math.nan,
        "training_episodes": len(returns),
        "ppo": ppo,
        "minwarping": mw,
    }
    title = (f"PPO ({timesteps} steps) vs MinWarping in {setting['scene']}: success "
             f"{ppo['success_rate']:.2f} vs {mw['success_rate']:.2f}")
    finals = {"ppo": [r.final_distance_m for r in ppo_recs],
              "minwarping": [r.final_distance_m for r in mw_recs]}
    atomic_write_bytes(out / "ppo_vs_minwarping.png",
                       _plot(returns, lengths, {"ppo": ppo, "minwarping": mw}, finals, title))
    from dataclasses import asdict

    full = {**summary, "training_returns": returns, "training_lengths": lengths,
            "episodes": {"ppo": [asdict(r) for r in ppo_recs], "minwarping": [asdict(r) for r in mw_recs]}}
    atomic_write_bytes(out / "summary.json", (json.dumps(json_ready(full), indent=1) + "\n").encode())
    return summary
