"""``panonav bench soak``: the leak check over many Homing-v0 steps (a short run here)."""

from __future__ import annotations

import json

import pytest

from agents.cli import main
from agents.soak import process_sample, run_soak


def test_the_sample_counts_gl_contexts_and_descriptors():
    from sim.render.gl_context import create_context

    rss, fds, gl = process_sample()
    ctx = create_context(64, 64)
    try:
        assert process_sample()[2] == gl + 1
    finally:
        ctx.free()
    assert process_sample()[2] == gl
    with open(__file__, encoding="utf-8"):
        assert process_sample()[1] == fds + 1
    assert rss > 0


@pytest.mark.slow
def test_short_soak_has_no_growth(capsys):
    """A short version of the issue-17 soak (the full one: ``panonav bench soak --steps 100000``):
    episodes of 40 steps, so the run spans several resets."""
    res = run_soak(steps=120, every=40, warmup=40, max_steps=40)
    assert res.episodes >= 3
    assert [s[0] for s in res.samples] == [40, 80, 120]
    assert res.fd_growth == 0 and res.gl_growth == 0
    assert all(s[3] == 1 for s in res.samples)  # the env's one renderer, nothing more
    assert res.rss_growth_mb < 50
    assert main(["bench", "soak", "--steps", "3", "--every", "1", "--warmup", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["steps"] == 3 and len(out["samples"]) == 3


def test_soak_arguments_are_checked():
    with pytest.raises(ValueError, match="warmup: expected fewer steps than steps=10"):
        run_soak(steps=10, warmup=10)
    assert main(["bench", "soak", "--steps", "0"]) == 2
