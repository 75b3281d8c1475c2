"""The command-line boundary shared by every ``panonav`` command: argument types, output-path
checks and the one error path.

Every package's ``cli`` module builds its options with these types, so a number given on the
command line is finite and in range, and an ``--out`` path can be written, before any work starts.
:func:`run_command` is the single place where an exception becomes what the user sees:

- bad input (``ValueError``, ``TypeError``, ``KeyError``, ``OSError``, OpenCV's ``cv2.error``)
  -> one line ``panonav: error: <message>`` on stderr, exit code :data:`EXIT_USAGE` (2);
- any other exception (a bug) -> one line ``panonav: error: internal error ...``, exit code
  :data:`EXIT_INTERNAL` (3);
- ``--debug`` (or ``PANONAV_DEBUG=1``) re-raises instead, so the traceback is shown.

A handler that ran and found problems (``dataset verify``) returns exit code 1 itself. Argument
errors (:class:`CliParser`) are one ``panonav: error: ...`` line with exit code 2 as well.

It lives in ``vpr.data`` because ``sim`` may import only ``vpr.data`` from ``vpr``.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NoReturn

__all__ = [
    "EXIT_INTERNAL", "EXIT_USAGE", "CliParser", "finite_float", "int_range", "out_dir", "out_file",
    "parse_args", "run_command",
]

EXIT_USAGE = 2
EXIT_INTERNAL = 3
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp")


def error_line(message: object) -> str:
    """``panonav: error: <message>`` on one line (newlines of a library message become ``; ``)."""
    text = "; ".join(s.strip() for s in str(message).splitlines() if s.strip())
    return f"panonav: error: {text}"


class CliParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors are one ``panonav: error: ...`` line (exit code 2).

    The command is named (``render: argument --yaw: ...``) and ``--help`` is pointed to; the usage
    block argparse prints by default is left out. Sub-parsers inherit the class."""

    def error(self, message: str) -> NoReturn:
        command = self.prog.partition(" ")[2]
        where = f"{command}: " if command else ""
        hint = f" (see `{self.prog} --help`)"
        self.exit(EXIT_USAGE, error_line(f"{where}{message}{hint}") + "\n")


def _number(text: str, kind: type) -> float | int:
    try:
        value = kind(text)
    except (TypeError, ValueError):
        what = "an integer" if kind is int else "a number"
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
    if kind is float and not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def _range_text(lo: float | None, hi: float | None) -> str:
    if lo is not None and hi is not None:
        return f"in [{lo}, {hi}]"
    return f">= {lo}" if lo is not None else f"<= {hi}"


def _ranged(kind: type, lo: float | None, hi: float | None, name: str) -> Callable[[str], float | int]:
    def parse(text: str) -> float | int:
        value = _number(text, kind)
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            what = "an integer" if kind is int else "a number"
            raise argparse.ArgumentTypeError(f"expected {what} {_range_text(lo, hi)}, got {text!r}")
        return value

    parse.__name__ = name  # argparse names the type in its messages
    return parse


def finite_float(lo: float | None = None, hi: float | None = None) -> Callable[[str], float]:
    """argparse ``type=``: a finite float (no ``nan``/``inf``), optionally in ``[lo, hi]``."""
    return _ranged(float, lo, hi, "finite_float")  # type: ignore[return-value]


def int_range(lo: int | None = None, hi: int | None = None) -> Callable[[str], int]:
    """argparse ``type=``: an integer, optionally in ``[lo, hi]``."""
    return _ranged(int, lo, hi, "int_range")  # type: ignore[return-value]


def _blocking_file(path: Path) -> Path | None:
    """The first existing ancestor of ``path`` (itself excluded) that is not a folder, if any."""
    for parent in path.absolute().parents:
        if parent.exists():
            return None if parent.is_dir() else parent
    return None


def out_dir(text: str) -> str:
    """argparse ``type=`` of an output folder: it may exist (as a folder) or not; a file in the
    way (the path itself or one of its parents) is an error before any work starts."""
    path = Path(text)
    if not text:
        raise argparse.ArgumentTypeError("expected a folder path, got ''")
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is an existing file; expected a folder")
    blocker = _blocking_file(path)
    if blocker is not None:
        raise argparse.ArgumentTypeError(f"cannot create folder {text!r}: {str(blocker)!r} is a file")
    return text


def out_file(suffixes: Sequence[str] = IMAGE_SUFFIXES) -> Callable[[str], str]:
    """argparse ``type=`` of an output file with one of ``suffixes`` (e.g. ``.png``): not an
    existing folder, no file in place of a parent folder."""

    def parse(text: str) -> str:
        path = Path(text)
        if path.suffix.lower() not in suffixes:
            raise argparse.ArgumentTypeError(
                f"{text!r}: expected a file name ending in {', '.join(suffixes)}")
        if path.is_dir():
            raise argparse.ArgumentTypeError(f"{text!r} is a folder; expected a file path")
        blocker = _blocking_file(path)
        if blocker is not None:
            raise argparse.ArgumentTypeError(f"cannot write {text!r}: {str(blocker)!r} is a file")
        return text

    parse.__name__ = "out_file"
    return parse


def _message(exc: BaseException) -> str:
    if isinstance(exc, KeyError) and exc.args:
        return str(exc.args[0])
    if isinstance(exc, OSError) and exc.strerror:
        name = exc.filename if exc.filename is not None else ""
        return f"{name}: {exc.strerror}" if name else exc.strerror
    return str(exc) or type(exc).__name__


def _usage_errors() -> tuple[type[BaseException], ...]:
    errors: list[type[BaseException]] = [ValueError, TypeError, KeyError, OSError]
    cv2 = sys.modules.get("cv2")  # only if a command imported it
    if cv2 is not None:
        errors.append(cv2.error)
    return tuple(errors)


def debug_requested(flag: bool = False) -> bool:
    """``--debug`` given, or ``PANONAV_DEBUG`` set to a non-empty value other than ``0``."""
    return flag or os.environ.get("PANONAV_DEBUG", "0") not in ("", "0")


def parse_args(parser: argparse.ArgumentParser, argv: Sequence[str] | None) -> argparse.Namespace | int:
    """``parser.parse_args(argv)``, or the exit code where argparse would end the process
    (``--help``: 0, an argument error: 2), so that ``main(argv)`` can return it."""
    try:
        return parser.parse_args(argv)
    except SystemExit as stop:
        return stop.code if isinstance(stop.code, int) else 0 if stop.code is None else EXIT_USAGE


def run_command(handler: Callable[[argparse.Namespace], int | None], args: argparse.Namespace,
                debug: bool = False) -> int:
    """Run a command ``handler(args)`` and return the process exit code; the one error path.

    ``debug`` re-raises every exception (the traceback reaches the user)."""
    try:
        return int(handler(args) or 0)
    except KeyboardInterrupt:
        if debug:
            raise
        print("panonav: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # Output piped into a command that stopped reading (e.g. `| head`): not an error.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except Exception as exc:
        if debug:
            raise
        if isinstance(exc, _usage_errors()):
            print(error_line(_message(exc)), file=sys.stderr)
            return EXIT_USAGE
        print(error_line(f"internal error {type(exc).__name__}: {_message(exc)} (a bug: please "
                         "report it; --debug shows the traceback)"), file=sys.stderr)
        return EXIT_INTERNAL
