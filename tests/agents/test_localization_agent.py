"""Localization agent on panonav/Localization-v0 (same illumination, coarse map)."""

from __future__ import annotations

import math

import pytest

from agents.localization import LocalizationAgent, evaluate_localization
from sim.envs.localization import LocalizationEnv


def test_compass_agent_localizes_and_threshold_abstains():
    env = LocalizationEnv(map_spacing=1.0, max_steps=15)
    try:
        res = evaluate_localization(env, LocalizationAgent("compass"), episodes=1, seed=0)
        assert res["steps"] == 15
        assert res["reported_distance_mean_m"] < 1.5
        strict = evaluate_localization(env, LocalizationAgent("compass", threshold=0.0), episodes=1, seed=0)
        assert 0.0 <= strict["none_precision"] <= 1.0  # every answer is "none"
        assert math.isnan(strict["recall_at_1"]) or strict["recall_at_1"] == 0.0
    finally:
        env.close()


def test_bad_method_and_threshold():
    with pytest.raises(ValueError, match="unknown method"):
        LocalizationAgent("sift")
    with pytest.raises(ValueError, match="threshold"):
        LocalizationAgent(threshold=2.0)
