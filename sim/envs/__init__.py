"""Gymnasium environments of panonav, registered with string entry points on import.

- ``panonav/Homing-v0``: :class:`sim.envs.homing.HomingEnv` (parameters
  :class:`sim.envs.config.HomingConfig`).
- ``panonav/Localization-v0``: :class:`sim.envs.localization.LocalizationEnv` (parameters
  :class:`sim.envs.config.LocalizationConfig`).

``import sim`` registers both, so ``gym.make("panonav/Homing-v0", scene="office")`` works;
keyword arguments of ``gym.make`` are config fields (plus ``config=`` and ``render_mode=``).
Registration (:mod:`sim.envs.registration`) imports neither MuJoCo nor any GL library.

Vector envs: ``gym.vector.SyncVectorEnv`` works as usual. For ``AsyncVectorEnv`` make the envs
with ``gym.make("sim:panonav/Homing-v0", ...)`` (gymnasium then imports ``sim`` in each worker).
The envs create their GL context lazily (first reset or render), so a process that has not
rendered yet may fork workers (the default); once a process holds an EGL context, use
``AsyncVectorEnv(..., context="spawn")`` -- EGL contexts do not survive ``fork()``.
"""

from sim.envs.registration import HOMING_ID, LOCALIZATION_ID, register_envs

__all__ = ["HOMING_ID", "LOCALIZATION_ID", "register_envs"]
