"""``panonav localization run``: its help (a description and a default for every option) and its
output (integer counts printed as integers, the figures explained)."""

from __future__ import annotations

import json
import re

from agents.cli import LOCALIZATION_FIGURES, main


def _option_blocks(help_text: str) -> dict[str, str]:
    """``{"--option": its help text}`` from argparse's ``options:`` section."""
    section = help_text.split("options:", 1)[1].split("\n\n", 1)[0]
    blocks: dict[str, str] = {}
    current = None
    for line in section.splitlines():
        m = re.match(r"\s{2}(-\S+)", line)
        if m and not line.startswith(" " * 6):
            current = m.group(1).rstrip(",")
            blocks[current] = line
        elif current is not None:
            blocks[current] += " " + line.strip()
    return blocks


def test_help_describes_every_option_with_its_default(capsys):
    assert main(["localization", "run", "--help"]) == 0
    text = capsys.readouterr().out
    blocks = _option_blocks(text)
    assert {"--scene", "--map-variant", "--current-variant", "--agent", "--checkpoint", "--threshold",
            "--spacing",
            "--episodes", "--max-steps", "--seed", "--json"} <= set(blocks)
    for opt, block in blocks.items():
        if opt in ("-h", "--help"):
            continue
        assert "default" in block, f"{opt} has no default in its help: {block!r}"
    flat = " ".join(text.split())
    assert "recall_at_1 = over the steps whose view has a true map node" in flat
    assert "accuracy = right answers / all steps" in flat


def test_output_counts_are_integers_and_figures_explained(capsys):
    argv = ["localization", "run", "--scene", "home-office", "--spacing", "1.0", "--max-steps", "3"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    table = out.split("figures:", 1)[0]
    rows = dict(re.findall(r"^  (\w+)\s+(.+)$", table, flags=re.M))
    assert rows["steps"] == "3" and re.fullmatch(r"\d+", rows["n_nodes"])
    assert re.fullmatch(r"\d\.\d{3}", rows["accuracy"]) and re.fullmatch(r"\d\.\d{3}", rows["recall_at_1"])
    assert "nan" not in table
    assert " ".join(LOCALIZATION_FIGURES.split()) in " ".join(out.split())
    assert main([*argv, "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert isinstance(res["steps"], int) and res["steps"] == 3 and isinstance(res["n_nodes"], int)
    assert res["none_precision"] is None  # no 'none' answers: null, not NaN
