"""The ``panonav`` command line (a thin layer over the library) and the ``agents`` commands.

Every package owns its commands in its ``cli`` module, which has the same two functions:
``register(subparsers)`` adds the package's commands to ``subparsers`` (the top-level sub-parser
action) and ``register_bench(subparsers)``, where the package has benchmarks, adds them to the
sub-parser action of ``panonav bench``. A package's ``register`` calls those of its sub-packages
(``sim.capture.cli``, ``vpr.evaluation.cli``, ``vpr.learning.cli``). A command's handler is stored
as ``func`` on its parser (``parser.set_defaults(func=...)``) and returns the process exit code.

Errors go through one path, :func:`vpr.data.cli_args.run_command`: bad input (``ValueError``,
``TypeError``, ``KeyError``, ``OSError``, ``cv2.error``) and bad arguments become a one-line
``panonav: error: ...`` message with exit code 2, never a traceback; exit code 1 means a command
ran and found problems (``dataset verify``); ``panonav --debug COMMAND ...`` shows tracebacks.

The ``agents`` commands: ``panonav homing run --scene S [--snapshot-variant A] [--current-variant B]
[--agent minwarping|oracle|random|hybrid-mw|hybrid-vc] [--checkpoint RUN_DIR] --episodes N [--seed K]
[--out DIR] [--json]`` runs closed-loop homing episodes (:func:`agents.homing_run.run_homing`) and
prints success rate, final distance (mean, median), SPL and steps/s; ``--json`` prints the summary
as one JSON object. The hybrid agents need ``--checkpoint`` (a ``panonav train hybrid`` run,
:mod:`agents.learned`). ``panonav homing matrix [--settings all|S,S] [--illumination same,cross,...]
[--ground none,ramp,...] [--agents minwarping,...] [--checkpoint [AGENT=]RUN_DIR ...] --episodes N
--out DIR [--workers K] [--ray ADDRESS|local]`` runs the homing matrix (:mod:`agents.homing_matrix`,
resumable per cell) and prints its table. ``panonav localization run --scene S [--agent
compass|minwarping|hybrid-vc|hybrid-mw|cosplace] [--checkpoint RUN_DIR] ...`` does the same for
``panonav/Localization-v0``; ``panonav homing ppo --scene S --timesteps N --episodes E --out DIR``
trains the stable-baselines3 PPO baseline and evaluates it next to MinWarping (:mod:`agents.ppo`,
the optional extra ``rl``); ``panonav bench homing`` times the homing closed loop.
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import sys
from collections.abc import Sequence
from types import ModuleType

from agents.homing import AGENTS, HYBRID_AGENTS
from agents.homing_run import OUTCOMES
from agents.localization import METHODS as LOCALIZATION_AGENTS
from vpr.data.cli_args import (
    CliParser,
    debug_requested,
    finite_float,
    int_range,
    out_dir,
    parse_args,
    run_command,
)

__all__ = ["build_parser", "main", "register", "register_bench"]


def _packages() -> list[ModuleType]:
    """The ``cli`` modules of the packages, in the order their commands are listed."""
    from sim import cli as sim_cli
    from vpr import cli as vpr_cli

    return [sim_cli, vpr_cli, sys.modules[__name__]]


def build_parser() -> argparse.ArgumentParser:
    """Return the full ``panonav`` argument parser with every package's commands."""
    parser = CliParser(
        prog="panonav",
        description="Visual place recognition and visual homing with panoramic images "
        "on simulated indoor robots.",
    )
    parser.add_argument("--debug", action="store_true",
                        help="show the traceback of an error (also: PANONAV_DEBUG=1)")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    commands.required = True
    bench_parser = commands.add_parser("bench", help="benchmarks that print their figures")
    bench = bench_parser.add_subparsers(dest="bench", metavar="BENCHMARK")
    bench.required = True
    for package in _packages():
        package.register(commands)
        package.register_bench(bench)
    return parser


@functools.cache
def _parser() -> argparse.ArgumentParser:
    """The parser of :func:`main`, built once per process (argparse parsers are reusable)."""
    return build_parser()


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``panonav`` with ``argv`` (default: ``sys.argv[1:]``) and return the exit code (also for
    ``--help`` and argument errors, which argparse ends with ``SystemExit``)."""
    args = parse_args(_parser(), argv)
    if isinstance(args, int):
        return args
    return run_command(args.func, args, debug=debug_requested(args.debug))


def _finite(x: object) -> object:
    """JSON has no NaN: NaN/inf become None."""
    return None if isinstance(x, float) and not math.isfinite(x) else x


def _cmd_homing_run(args: argparse.Namespace) -> int:
    from agents.homing_run import run_homing

    env_params = {}
    if args.start_radius is not None:
        env_params["start_radius"] = tuple(args.start_radius)
    if args.max_steps is not None:
        env_params["max_steps"] = args.max_steps
    if args.control_period is not None:
        env_params["control_period"] = args.control_period
    res = run_homing(
        scene=args.scene,
        snapshot_variant=args.snapshot_variant,
        current_variant=args.current_variant,
        agent=args.agent,
        episodes=args.episodes,
        seed=args.seed,
        out=args.out,
        progress=True,  # on stderr: stdout holds the results (one JSON object with --json)
        env_params=env_params,
        checkpoint=args.checkpoint,
    )
    s = res.summary
    if args.json:
        print(json.dumps({k: _finite(v) for k, v in s.items()}))
        return 0
    print(
        f"{s['scene']}  snapshot {s['snapshot_variant']}  current {s['current_variant']}  "
        f"agent {s['agent']}  {s['episodes']} episodes (seed {s['seed']})"
    )
    print(
        f"  success rate   {s['success_rate']:.3f}   (within {s['success_radius_m']} m and stopped; "
        f"collisions {s['collision_rate']:.3f})"
    )
    print(
        f"  final distance mean {s['final_distance_mean_m']:.3f} m   "
        f"median {s['final_distance_median_m']:.3f} m"
    )
    print(f"  SPL            {s['spl']:.3f}")
    print(
        f"  steps/s        {s['steps_per_s']:.1f}   "
        f"(per step: env {s['env_ms']:.1f} ms, agent {s['agent_ms']:.1f} ms)"
    )
    if args.out:
        print(f"  trajectories and summary.json in {args.out}")
    return 0


def _csv_list(text: str) -> list[str]:
    return [t.strip() for t in text.split(",") if t.strip()]


def _matrix_checkpoints(specs: list[str], agents: list[str]) -> dict[str, str]:
    """``--checkpoint [AGENT=]RUN_DIR`` values -> ``{agent: RUN_DIR}``; a bare RUN_DIR is for every
    hybrid agent of ``agents``."""
    out: dict[str, str] = {}
    for spec in specs:
        agent, sep, path = spec.partition("=")
        if sep and agent in AGENTS:
            out[agent] = path
        elif sep and "/" not in agent:
            raise ValueError(f"--checkpoint {spec!r}: unknown agent {agent!r}; expected "
                             f"[{'|'.join(HYBRID_AGENTS)}=]RUN_DIR")
        else:
            out.update({a: spec for a in agents if a in HYBRID_AGENTS})
    return out


def _cmd_homing_matrix(args: argparse.Namespace) -> int:
    from agents.homing_matrix import matrix_table, plan_cells, run_matrix

    settings = None if args.settings == "all" else _csv_list(args.settings)
    agents = _csv_list(args.agents)
    cells = plan_cells(settings, _csv_list(args.illumination), _csv_list(args.ground), agents)
    results = run_matrix(args.out, cells, episodes=args.episodes, seed=args.seed,
                         start_radius=tuple(args.start_radius) if args.start_radius else None,
                         max_steps=args.max_steps, workers=args.workers, ray=args.ray,
                         trajectories=args.trajectories, progress=True,
                         checkpoints=_matrix_checkpoints(args.checkpoint, agents))
    rows = matrix_table(results)
    print(f"{'setting':<20} {'condition':<10} {'agent':<11} {'success':>7} {'SPL':>6} {'final m':>7} "
          f"{'coll.':>6} {'steps/s':>7}  failures")
    for r in rows:
        fails = ", ".join(f"{k} {r[k]}" for k in OUTCOMES[1:] if r[k])
        print(f"{r['setting']:<20} {r['condition']:<10} {r['agent']:<11} {r['success_rate']:7.2f} "
              f"{r['spl']:6.2f} {r['final_distance_mean_m']:7.3f} {r['collision_rate']:6.2f} "
              f"{r['steps_per_s']:7.1f}  {fails or '-'}")
    totals = {k: sum(r[k] for r in rows) for k in OUTCOMES}
    print("all cells: " + ", ".join(f"{k} {v}" for k, v in totals.items()))
    print(f"matrix.md, matrix.csv, matrix.png and cells/ in {args.out}")
    return 0


#: what ``panonav localization run`` prints (its ``--help`` and its output end with this)
LOCALIZATION_FIGURES = """\
figures: accuracy = right answers / all steps ('none' is right where no map node lies within
spacing / sqrt(2) of the robot); recall_at_1 = over the steps whose view has a true map node, the
fraction answered with that node; none_precision = right 'none' answers / all 'none' answers;
reported_distance_mean_m = mean distance (m) from the robot to the node it reported; steps and
n_nodes are counts; mean_reward = mean env reward per step."""


def _cmd_homing_ppo(args: argparse.Namespace) -> int:
    from agents.ppo import json_ready, train_and_compare

    s = train_and_compare(args.out, scene=args.scene, timesteps=args.timesteps, episodes=args.episodes,
                          seed=args.seed, n_steps=args.n_steps, batch_size=args.batch_size,
                          learning_rate=args.learning_rate, max_steps=args.max_steps, device=args.device,
                          threads=args.threads, progress=not args.json)
    if args.json:
        print(json.dumps(json_ready(s)))
        return 0
    print(f"PPO baseline in {s['scene']} ({s['snapshot_variant']}): {s['budget_timesteps']} training steps "
          f"in {s['train_s']:.0f} s ({s['train_steps_per_s']:.1f} steps/s, {s['training_episodes']} "
          f"training episodes); {s['ppo']['episodes']} evaluation episodes per agent, same starts")
    print(f"  {'agent':<11} {'success':>7} {'SPL':>6} {'final m':>8} {'coll.':>6}  outcomes")
    for name in ("ppo", "minwarping"):
        r = s[name]
        outcomes = ", ".join(f"{k} {v}" for k, v in r["outcomes"].items())
        print(f"  {name:<11} {r['success_rate']:7.2f} {r['spl']:6.2f} {r['final_distance_mean_m']:8.3f} "
              f"{r['collision_rate']:6.2f}  {outcomes}")
    print(f"  summary.json, ppo_homing.zip and ppo_vs_minwarping.png in {args.out}")
    return 0


def _cmd_localization_run(args: argparse.Namespace) -> int:
    from agents.localization import LocalizationAgent, evaluate_localization
    from sim.envs.config import LocalizationConfig
    from sim.envs.localization import LocalizationEnv

    fmt = LocalizationConfig().format
    agent = LocalizationAgent(args.agent, threshold=args.threshold, checkpoint=args.checkpoint, fmt=fmt)
    env = LocalizationEnv(
        format=fmt,
        scene=args.scene,
        map_variant=args.map_variant,
        current_variant=args.current_variant,
        map_spacing=args.spacing,
        max_steps=args.max_steps,
    )
    try:
        res = evaluate_localization(env, agent, episodes=args.episodes, seed=args.seed)
        res = {
            "scene": env.world.scene.name,
            "map_variant": env.world.reference_variant,
            "current_variant": env.world.current_variant,
            "agent": args.agent,
            "checkpoint": args.checkpoint,
            "n_nodes": env.n_nodes,
            **res,
        }
    finally:
        env.close()
    if args.json:
        print(json.dumps({k: _finite(v) for k, v in res.items()}))
    else:
        for k, v in res.items():
            if isinstance(v, float):
                text = f"{v:.3f}" if math.isfinite(v) else "n/a (no 'none' answers)" \
                    if k == "none_precision" else "n/a"
            else:
                text = str(v)
            print(f"  {k:<26} {text}")
        print("\n".join("  " + line for line in LOCALIZATION_FIGURES.splitlines()))
    return 0


def _cmd_bench_homing(args: argparse.Namespace) -> int:
    from agents.homing_run import bench_homing

    res = bench_homing(scene=args.scene, steps=args.steps, seed=args.seed)
    if args.json:
        print(json.dumps(res))
        return 0
    print(
        f"homing closed loop in {res['scene']} ({res['steps']} steps, MinWarping agent, one render per step)"
    )
    for key in ("physics_ms", "render_ms", "agent_ms", "env_step_ms"):
        print(f"  {key:<12} {res[key]:7.2f} ms per step")
    print(f"  steps/s      {res['steps_per_s']:7.1f}  ({res['steps_per_cpu_s']:.1f} per CPU second)")
    ref = res["test_room_pano384full_per_s"]
    print(f"  reference    {ref:7.1f} test-room pano384full/s in this run; steps/s / reference = "
          f"{res['steps_per_s'] / ref:.3f}")
    return 0


def _cmd_bench_soak(args: argparse.Namespace) -> int:
    from agents.soak import run_soak

    res = run_soak(scene=args.scene, steps=args.steps, every=args.every, warmup=args.warmup,
                   seed=args.seed, progress=not args.json)
    if args.json:
        print(json.dumps(res.as_dict()))
        return 0
    print(f"soak: {res.steps} steps of Homing-v0 with the MinWarping agent in {args.scene} "
          f"({res.episodes} episodes, {res.wall_s:.0f} s)")
    print(f"  RSS growth     {res.rss_growth_mb:+.1f} MB after the first {res.warmup} steps "
          f"(max {res.rss_max_mb:.1f} MB)")
    print(f"  descriptors    {res.fd_growth:+d}")
    print(f"  GL contexts    {res.gl_growth:+d}")
    print(f"  {'step':>8} {'RSS MB':>8} {'fds':>5} {'GL':>3}")
    for step, rss, fds, gl in res.samples:
        print(f"  {step:>8} {rss:>8.1f} {fds:>5} {gl:>3}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``panonav homing run`` and ``panonav localization run`` to the top-level ``subparsers``."""
    homing = subparsers.add_parser("homing", help="closed-loop visual homing (panonav/Homing-v0)")
    hsub = homing.add_subparsers(dest="homing_command", metavar="COMMAND")
    hsub.required = True
    run = hsub.add_parser("run", help="run homing episodes with an agent and print the metrics")
    run.add_argument("--scene", default="computer-lab", help="scene name or spec path (default computer-lab)")
    run.add_argument(
        "--snapshot-variant", default=None, help="variant A of the home snapshot (default: first)"
    )
    run.add_argument("--current-variant", default=None, help="variant B of the current views (default: A)")
    run.add_argument("--agent", choices=AGENTS, default="minwarping", help="agent (default minwarping)")
    run.add_argument("--checkpoint", metavar="RUN_DIR", default=None,
                     help="hybrid-mw / hybrid-vc: a `panonav train hybrid` run folder or .pt file")
    run.add_argument("--episodes", type=int_range(1, 100_000), default=10,
                     help="number of episodes (default 10)")
    run.add_argument("--seed", type=int_range(0, 2**31 - 1), default=0,
                     help="episode i resets with seed + i (default 0)")
    run.add_argument(
        "--start-radius",
        type=finite_float(0, 100),
        nargs=2,
        metavar=("MIN", "MAX"),
        default=None,
        help="start distance range from home, m (default 0.5 2.0)",
    )
    run.add_argument("--max-steps", type=int_range(1, 1_000_000), default=None,
                     help="step limit per episode (default 400)")
    run.add_argument("--control-period", type=finite_float(0.001, 10), default=None,
                     help="seconds per env step (default 0.1)")
    run.add_argument("--out", default=None, type=out_dir, help="folder for trajectory PNGs and summary.json")
    run.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    run.set_defaults(func=_cmd_homing_run)

    mx = hsub.add_parser("matrix", help="homing over settings x illumination x ground x agents (resumable)")
    mx.add_argument("--settings", default="all", help="'all' or comma-separated scene names (default all)")
    mx.add_argument("--illumination", default="same",
                    help="same, day-night (snapshot under the first variant, current views at "
                         "night), night-day (the reverse) and/or cross (both directions), "
                         "comma-separated")
    mx.add_argument("--ground", default="none",
                    help="none and/or ramp, threshold, carpet, bump (comma-separated; default none)")
    mx.add_argument("--agents", default="minwarping", help=f"comma-separated, of {', '.join(AGENTS)}")
    mx.add_argument("--checkpoint", metavar="[AGENT=]RUN_DIR", action="append", default=[],
                    help="checkpoint of the hybrid agents (repeat as hybrid-mw=DIR, hybrid-vc=DIR; "
                         "a bare RUN_DIR is for every hybrid agent)")
    mx.add_argument("--episodes", type=int_range(1, 100_000), required=True, help="episodes per cell")
    mx.add_argument("--seed", type=int_range(0, 2**31 - 1), default=0,
                    help="episode i resets with seed + i (default 0)")
    mx.add_argument("--start-radius", type=finite_float(0.0, 100.0), nargs=2, metavar=("MIN", "MAX"),
                    default=None, help="start distance range from home, m (default 0.5 2.0)")
    mx.add_argument("--max-steps", type=int_range(1, 1_000_000), default=None,
                    help="step limit per episode (default 400)")
    mx.add_argument("--workers", type=int_range(1, 256), default=1,
                    help="cells in parallel (processes; default 1)")
    mx.add_argument("--ray", metavar="ADDRESS", default=None,
                    help="run the cells as Ray tasks: a cluster address, or 'local' (loopback only)")
    mx.add_argument("--trajectories", action="store_true", help="write every episode's trajectory PNG")
    mx.add_argument("--out", required=True, type=out_dir,
                    help="output folder (cells/, matrix.md, matrix.csv, matrix.png)")
    mx.set_defaults(func=_cmd_homing_matrix)

    ppo = hsub.add_parser("ppo", help="train the stable-baselines3 PPO baseline and compare it with "
                          "MinWarping (needs the extra 'rl')")
    ppo.add_argument("--scene", default="computer-lab", help="scene name or spec path (default computer-lab)")
    ppo.add_argument("--timesteps", type=int_range(2, 100_000_000), default=20_000,
                     help="training budget in env steps (default 20000)")
    ppo.add_argument("--episodes", type=int_range(1, 100_000), default=20,
                     help="evaluation episodes per agent (default 20)")
    ppo.add_argument("--seed", type=int_range(0, 2**31 - 1), default=0, help="PPO and training seed")
    ppo.add_argument("--n-steps", type=int_range(2, 1_000_000), default=512,
                     help="env steps per PPO update (default 512)")
    ppo.add_argument("--batch-size", type=int_range(2, 1_000_000), default=64,
                     help="PPO minibatch size (default 64)")
    ppo.add_argument("--learning-rate", type=finite_float(1e-8, 1.0), default=3e-4,
                     help="PPO learning rate (default 3e-4)")
    ppo.add_argument("--max-steps", type=int_range(1, 1_000_000), default=None,
                     help="step limit per episode (default 400)")
    ppo.add_argument("--device", default="cpu", help="torch device of the policy (default cpu)")
    ppo.add_argument("--threads", type=int_range(1, 1024), default=1, help="torch threads (default 1)")
    ppo.add_argument("--out", required=True, type=out_dir,
                     help="output folder (summary.json, ppo_homing.zip, ppo_vs_minwarping.png)")
    ppo.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    ppo.set_defaults(func=_cmd_homing_ppo)

    loc = subparsers.add_parser(
        "localization", help="visual localization against a map (panonav/Localization-v0)"
    )
    lsub = loc.add_subparsers(dest="localization_command", metavar="COMMAND")
    lsub.required = True
    lrun = lsub.add_parser(
        "run", help="run localization episodes and print accuracy and recall",
        description="Localize the robot's views against a map of grid images "
        "(panonav/Localization-v0): each step the agent answers the map node with the smallest image "
        "distance, or 'none'.", epilog=LOCALIZATION_FIGURES,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    lrun.add_argument("--scene", default="computer-lab",
                      help="scene name or spec path (default computer-lab)")
    lrun.add_argument("--map-variant", default=None,
                      help="variant A of the map images (default: the scene's first variant)")
    lrun.add_argument("--current-variant", default=None,
                      help="variant B of the robot's views (default: the map variant)")
    lrun.add_argument("--agent", "--method", dest="agent", choices=LOCALIZATION_AGENTS, default="compass",
                      help="image distance of the map lookup (default compass); the learned ones "
                           "need --checkpoint")
    lrun.add_argument("--checkpoint", metavar="RUN_DIR", default=None,
                      help="hybrid-vc / hybrid-mw: a `panonav train hybrid` run; cosplace: a `panonav "
                           "train retrieval` run (folder or .pt file; default: none)")
    lrun.add_argument("--threshold", type=finite_float(0, 1), default=None,
                      help="answer 'none' when the best image distance d_min (in [0, 1]) is above "
                      "this (default: no threshold, always the best node)")
    lrun.add_argument("--spacing", type=finite_float(0.05, 10), default=0.5,
                      help="map grid spacing, m (default 0.5)")
    lrun.add_argument("--episodes", type=int_range(1, 100_000), default=1,
                      help="number of episodes (default 1)")
    lrun.add_argument("--max-steps", type=int_range(1, 1_000_000), default=100,
                      help="step limit per episode (default 100)")
    lrun.add_argument("--seed", type=int_range(0, 2**31 - 1), default=0,
                      help="episode i resets with seed + i (default 0)")
    lrun.add_argument("--json", action="store_true",
                      help="print the figures as one JSON object (NaN as null; default: a table)")
    lrun.set_defaults(func=_cmd_localization_run)



def register_bench(subparsers: argparse._SubParsersAction) -> None:
    """Add ``panonav bench homing`` and ``panonav bench soak`` to the ``subparsers`` of
    ``panonav bench``."""
    b = subparsers.add_parser("homing", help="steps/s of the homing closed loop (env + MinWarping agent)")
    b.add_argument("--scene", default="computer-lab")
    b.add_argument("--steps", type=int_range(1, 10_000_000), default=100,
                   help="env steps timed (default 100)")
    b.add_argument("--seed", type=int_range(0, 2**31 - 1), default=0)
    b.add_argument("--json", action="store_true")
    b.set_defaults(func=_cmd_bench_homing)
    s = subparsers.add_parser("soak", help="leak check: RSS, descriptors and GL contexts over many "
                              "Homing-v0 steps with the MinWarping agent")
    s.add_argument("--scene", default="computer-lab", help="scene name or spec path (default computer-lab)")
    s.add_argument("--steps", type=int_range(1, 10_000_000), default=100_000,
                   help="env steps (default 100000)")
    s.add_argument("--every", type=int_range(1, 10_000_000), default=1000,
                   help="steps between samples (default 1000)")
    s.add_argument("--warmup", type=int_range(0, 10_000_000), default=500,
                   help="steps before the reference sample (default 500)")
    s.add_argument("--seed", type=int_range(0, 2**31 - 1), default=0)
    s.add_argument("--json", action="store_true", help="print one JSON object (no progress lines)")
    s.set_defaults(func=_cmd_bench_soak)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
