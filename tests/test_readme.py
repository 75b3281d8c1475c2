"""The README cannot drift from the code: every ```python block runs, and every ``panonav ...``
command line it shows names real commands, options and choices (concrete examples parse in full).

Command lines are the inline code spans that start with ``panonav ``, in the synopsis style of the
README's tables: ``[...]`` optional, ``a\\|b`` alternatives, ``...`` more of the same, upper-case
words placeholders (``DIR``, ``N``). Nothing runs: only the argument parser is consulted.
"""

from __future__ import annotations

import argparse
import math
import re
from pathlib import Path

import numpy as np
import pytest

from agents.cli import build_parser

README = Path(__file__).resolve().parents[1] / "README.md"
TEXT = README.read_text(encoding="utf-8")
PYTHON_BLOCKS = re.findall(r"^```python\n(.*?)^```", TEXT, flags=re.S | re.M)
COMMANDS = sorted({" ".join(span.split()) for span in re.findall(r"`(panonav\s[^`]*)`", TEXT)})
_PLACEHOLDER = re.compile(r"^[A-Z][A-Z0-9_]*(\.[a-z]+)?$")  # DIR, SPEC_OR_PRESET, FILE.png


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def _options(parser: argparse.ArgumentParser) -> dict[str, argparse.Action]:
    return {s: a for a in parser._actions for s in a.option_strings}


def _resolve(tokens: list[str]) -> tuple[argparse.ArgumentParser, list[str], list[str]]:
    """The parser of the command that ``tokens`` (after ``panonav``) name, the command path and the
    remaining tokens; global options (``--debug``) before the command are skipped."""
    parser, path = build_parser(), []
    rest = list(tokens)
    while rest and rest[0] in _options(parser) and rest[0] != "-h":
        rest.pop(0)
    while rest and rest[0] in _subparsers(parser):
        path.append(rest[0])
        parser = _subparsers(parser)[rest.pop(0)]
    return parser, path, rest


def _synopsis_tokens(line: str) -> list[str]:
    return line.replace("\\|", "|").split()[1:]


@pytest.mark.parametrize("line", COMMANDS)
def test_readme_command_lines_match_the_cli(line: str) -> None:
    """Every option of a README command line exists on that command, every listed alternative is
    one of its choices, a synopsis shows the required options, and no command word is unknown."""
    parser, path, rest = _resolve(_synopsis_tokens(line))
    subs = _subparsers(parser)
    if subs and rest and not rest[0].startswith(("-", "[")):
        # a word after a command group: only a placeholder (`panonav --debug COMMAND ...`)
        assert _PLACEHOLDER.match(rest[0]), f"{line!r}: unknown command {rest[0]!r} " \
            f"(commands: {', '.join(subs)})"
        return
    if subs and "--help" not in rest:  # the group itself must run without one (`panonav scenes`)
        assert not any(isinstance(a, argparse._SubParsersAction) and a.required
                       for a in parser._actions), f"{line!r}: needs one of {', '.join(subs)}"
    assert path, f"{line!r} names no command"
    options = _options(parser)
    mentioned = set()
    for i, raw in enumerate(rest):
        tok = raw.strip("[]")
        if not tok.startswith("-"):
            continue
        assert tok in options, f"{line!r}: {' '.join(path)} has no option {tok} (has {sorted(options)})"
        mentioned.add(tok)
        action = options[tok]
        nxt = rest[i + 1].strip("[]") if i + 1 < len(rest) else ""
        if action.choices is not None and "|" in nxt:
            for alt in nxt.split("|"):
                assert alt in action.choices, f"{line!r}: {tok} {alt!r} is not one of {action.choices}"
    required = {a.option_strings[0] for a in parser._actions if a.required and a.option_strings}
    if mentioned and not line.rstrip().endswith("..."):
        missing = [o for o in required if not set(options[o].option_strings) & mentioned]
        assert not missing, f"{line!r}: the synopsis leaves out the required {missing}"


#: example command lines: options given, no placeholders, brackets, alternatives or ellipses (a
#: bare reference such as `panonav evaluate fleer-pose` in a sentence is not a whole command line)
CONCRETE = [c for c in COMMANDS if " --" in c and "--help" not in c and not re.search(r"[\[\]|]|\.\.\.", c)
            and not any(re.fullmatch(r"[A-Z][A-Z0-9_]*", t) for t in c.split()[1:])]  # F.png is a name


@pytest.mark.parametrize("line", CONCRETE)
def test_readme_examples_parse(line: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Example command lines parse in full: types, choices, required arguments (nothing runs)."""
    monkeypatch.chdir(tmp_path)
    args = build_parser().parse_args(line.split()[1:])
    assert callable(getattr(args, "func", None))


def test_readme_has_what_these_tests_check() -> None:
    assert len(PYTHON_BLOCKS) >= 2 and len(COMMANDS) >= 30 and len(CONCRETE) >= 4
    assert "panonav render --scene computer-lab --format pano384 --out F.png" in CONCRETE


def _run_block(index: int) -> dict:
    namespace: dict = {"__name__": f"readme_block_{index}"}
    exec(compile(PYTHON_BLOCKS[index], f"README.md python block {index}", "exec"), namespace)
    return namespace


def _block_index(marker: str) -> int:
    return next(i for i, b in enumerate(PYTHON_BLOCKS) if marker in b)


@pytest.mark.slow
def test_readme_gymnasium_block_runs() -> None:
    """The gymnasium example: one whole day -> night homing episode with the MinWarping agent."""
    ns = _run_block(_block_index("panonav/Homing-v0"))
    try:
        obs = ns["obs"]
        assert obs["current"].shape == (48, 288) and obs["current"].dtype == np.uint8  # as commented
        assert obs["snapshot"].shape == (48, 288)
        assert ns["done"] and math.isfinite(ns["info"]["distance"])
    finally:
        ns["env"].close()


@pytest.mark.slow
def test_readme_python_api_block_runs() -> None:
    """The Python API example: render two variants and a moved view, MinWarping between them."""
    ns = _run_block(_block_index("from vpr.holistic.minwarping import"))
    for pano in (*ns["panos"].values(), ns["moved"]):
        assert pano.shape == (48, 288) and pano.dtype == np.uint8  # the comment's [48, 288]
    r = ns["result"]
    assert abs(math.degrees(r.alpha)) <= 10 and abs(math.degrees(r.psi) - 20) <= 5  # "true: 0, 20"
    assert 0.0 <= r.distance <= 1.0
