"""Registration of the panonav gymnasium environments (string entry points, no heavy imports).

Importing this module registers ``panonav/Homing-v0`` and ``panonav/Localization-v0``; it imports
only gymnasium, never MuJoCo or GL (the environment modules load on ``gym.make``).
"""

from __future__ import annotations

import gymnasium as gym

__all__ = ["HOMING_ID", "LOCALIZATION_ID", "register_envs"]

HOMING_ID = "panonav/Homing-v0"
LOCALIZATION_ID = "panonav/Localization-v0"
_ENTRY_POINTS = {
    HOMING_ID: "sim.envs.homing:HomingEnv",
    LOCALIZATION_ID: "sim.envs.localization:LocalizationEnv",
}


def register_envs() -> None:
    """Register both environments with gymnasium (idempotent)."""
    for env_id, entry_point in _ENTRY_POINTS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry_point)


register_envs()
