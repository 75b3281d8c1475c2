"""The ``panonav`` command line: a thin layer over the library.

Each package owns its commands in its own ``cli`` module and adds them to the parser here through
``register(commands, bench)``: ``commands`` is the top-level sub-parser action, ``bench`` the
sub-parser action of ``panonav bench``. A command's handler is stored as ``func`` on its parser
(``parser.set_defaults(func=...)``) and returns the process exit code.

Errors the library raises for bad input (``ValueError``, ``FileNotFoundError``, ``KeyError``)
become a one-line ``panonav: error: ...`` message with exit code 2, never a traceback.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence

EXIT_USAGE = 2


def _registrars() -> list[Callable[[argparse._SubParsersAction, argparse._SubParsersAction], None]]:
    from agents.commands import register_agent_commands
    from sim import cli as sim_cli
    from vpr import cli as vpr_cli

    def agents_register(commands: argparse._SubParsersAction, bench: argparse._SubParsersAction) -> None:
        register_agent_commands(commands, bench)

    return [sim_cli.register, vpr_cli.register, agents_register]


def build_parser() -> argparse.ArgumentParser:
    """Return the full ``panonav`` argument parser with every package's commands."""
    parser = argparse.ArgumentParser(
        prog="panonav",
        description="Visual place recognition and visual homing with panoramic images "
        "on simulated indoor robots.",
    )
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    commands.required = True
    bench_parser = commands.add_parser("bench", help="benchmarks that print their figures")
    bench = bench_parser.add_subparsers(dest="bench", metavar="BENCHMARK")
    bench.required = True
    for register in _registrars():
        register(commands, bench)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``panonav`` with ``argv`` (default: ``sys.argv[1:]``) and return the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, FileNotFoundError, KeyError, TypeError) as exc:
        message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"panonav: error: {message}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("panonav: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # Output piped into a command that stopped reading (e.g. `| head`): not an error.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
