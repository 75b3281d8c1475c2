"""Homing agents for ``panonav/Homing-v0``: MinWarping (visual), oracle (ground truth), random.

Every agent has ``reset(obs, info)`` at the start of an episode and ``act(obs, info) -> action``
(float32 ``[2]`` = forward speed, turn rate in [-1, 1]); ``diagnostics`` holds what it last
computed. Only :class:`OracleHomingAgent` reads ``info`` (the true pose): it is the upper bound.

Steering (:func:`steer`, shared by the visual and the oracle agent): the turn rate is proportional
to the home-vector angle ``h`` (rad, robot frame, 0 = ahead); the forward speed is
``speed * cos(h)^2`` while ``|h|`` is below ``turn_in_place`` and zero otherwise (turn first).

:class:`MinWarpingHomingAgent` estimates the home vector with MinWarping (snapshot vs current
view, symmetric search) every step and steers along it. Its speed falls with the image distance
``d_min`` below ``d_slow`` towards the lowest distance seen so far. Once it has driven
``min_travel_m`` (estimated from its commands) a home vector pointing backwards (beyond ``behind``)
means it has passed home or is close to it: from then on it drives at ``min_speed`` and keeps
creeping forward while turning. It stops ("I am home", zero action) when ``d_min`` drops below
``d_stop`` (if set); when, near home, ``d_min`` exceeds the minimum of its last ``window`` values
by more than ``rise`` (relative) for ``patience`` consecutive steps (it has just passed the
image-distance minimum); or ``near_steps`` steps after the home vector first pointed backwards (the
image distance can be too flat to show its minimum, e.g. across a day/night change).
Units: radians, metres, seconds.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from vpr.data.angles import wrap_angle
from vpr.data.config import ConfigError, check_fields, from_dict, param
from vpr.holistic.minwarping import MinWarpingParams

__all__ = [
    "steer",
    "HomingAgent",
    "MinWarpingHomingParams",
    "MinWarpingHomingAgent",
    "OracleHomingAgent",
    "RandomAgent",
    "make_agent",
    "AGENTS",
]

AGENTS = ("minwarping", "oracle", "random")
STOP = np.zeros(2, dtype=np.float32)


def steer(
    home_vector: float, speed: float, turn_gain: float = 1.2, turn_in_place: float = math.radians(60.0)
) -> np.ndarray:
    """Action towards the direction ``home_vector`` (rad, robot frame) at ``speed`` in [0, 1].

    Returns:
        float32 ``[2]``: forward ``speed * cos(h)^2`` (0 beyond ``turn_in_place``), turn
        ``clip(turn_gain * h, -1, 1)`` (fraction of the robot's turn-rate limit).
    """
    h = wrap_angle(float(home_vector))
    fwd = 0.0 if abs(h) > turn_in_place else float(speed) * math.cos(h) ** 2
    return np.array([min(max(fwd, 0.0), 1.0), min(max(turn_gain * h, -1.0), 1.0)], dtype=np.float32)


class HomingAgent:
    """Base class: ``reset(obs, info)``, ``act(obs, info) -> action``; ``stopped`` once it has
    decided it is home; ``diagnostics`` (dict of floats) of the last step."""

    name = "agent"

    def __init__(self) -> None:
        self.stopped = False
        self.diagnostics: dict[str, float] = {}

    def reset(self, obs: dict[str, np.ndarray], info: dict[str, Any]) -> None:
        """Start an episode."""
        self.stopped = False
        self.diagnostics = {}

    def act(self, obs: dict[str, np.ndarray], info: dict[str, Any]) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError


def _symmetric_minwarping() -> MinWarpingParams:
    return MinWarpingParams(symmetric=True)


@dataclass(frozen=True)
class MinWarpingHomingParams:
    """Parameters of :class:`MinWarpingHomingAgent` (image distances are ``d_min`` in [0, 1]).

    Attributes:
        d_stop: stop as soon as ``d_min < d_stop`` (0 = never: rely on the minimum detection).
        d_slow: full speed above this distance; below it the speed falls linearly towards
            ``min_speed`` at the running minimum of ``d_min``.
        min_speed: slowest forward speed while homing (fraction of ``v_max``).
        rise: relative increase of ``d_min`` over its running minimum that counts as "passed".
        patience: consecutive rising steps before stopping.
        window: the rise is measured against the minimum of the last ``window`` steps (so an
            earlier, farther dip of a non-monotonic image distance does not count).
        behind: a home vector beyond this angle (rad), once armed, means "home is behind": the
            agent has passed home or is close to it; from then on it drives at ``min_speed``.
        creep: fraction of ``min_speed`` it keeps driving forward while turning near home (so
            heading-dependent home-vector errors cannot hold it turning on the spot).
        near_steps: steps after that before it stops anyway (the image distance may be too flat
            to show the minimum, e.g. across a day/night change).
        min_travel_m: estimated travel (m) before the minimum detection is armed.
        turn_gain, turn_in_place: steering (see :func:`steer`).
        v_max, control_period: the robot's speed limit (m/s) and the env step (s), for odometry.
        minwarping: the :class:`vpr.holistic.minwarping.MinWarpingParams` of the estimates (default:
            the defaults with the symmetric search).
    """

    d_stop: float = param(0.0, ge=0)
    d_slow: float = param(0.35, ge=0)
    min_speed: float = param(0.3, gt=0, le=1)
    rise: float = param(0.04, ge=0)
    patience: int = param(3, ge=1)
    window: int = param(8, ge=0)
    behind: float = param(math.radians(150.0), ge=0)
    near_steps: int = param(80, ge=0)
    creep: float = param(0.5, ge=0)
    min_travel_m: float = param(0.15, ge=0)
    turn_gain: float = param(1.2, ge=0)
    turn_in_place: float = param(math.radians(60.0), ge=0)
    v_max: float = param(0.3, ge=0)
    control_period: float = param(0.1, ge=0)
    minwarping: MinWarpingParams = field(default_factory=_symmetric_minwarping)

    def __post_init__(self) -> None:
        check_fields(self)
        if self.window < self.patience + 1:
            msg = f"expected more than patience = {self.patience}, got {self.window}"
            raise ConfigError(None, "window", msg)


class MinWarpingHomingAgent(HomingAgent):
    """Visual homing with MinWarping; see the module docstring.

    Args:
        params: controller parameters (default :class:`MinWarpingHomingParams`; from a mapping:
            ``vpr.data.config.from_dict(MinWarpingHomingParams, {...})`` or :func:`make_agent`).
    """

    name = "minwarping"

    def __init__(self, params: MinWarpingHomingParams | None = None) -> None:
        super().__init__()
        if params is not None and not isinstance(params, MinWarpingHomingParams):
            raise TypeError(f"params: expected a MinWarpingHomingParams, got {type(params).__name__}")
        self.params = params or MinWarpingHomingParams()
        from vpr.holistic.minwarping import MinWarping

        self.minwarping = MinWarping(self.params.minwarping)
        self._reset_state()

    def _reset_state(self) -> None:
        self._d_best = math.inf
        self._rising = 0
        self._recent: list[float] = []
        self._travel = 0.0
        self._flipped = False
        self._near_steps = 0

    def reset(self, obs: dict[str, np.ndarray], info: dict[str, Any]) -> None:
        super().reset(obs, info)
        self._reset_state()

    def act(self, obs: dict[str, np.ndarray], info: dict[str, Any]) -> np.ndarray:
        p = self.params
        if self.stopped:
            return STOP.copy()
        r = self.minwarping.estimate(obs["snapshot"], obs["current"])
        d, h = float(r.distance), float(r.home_vector)
        self._d_best = min(self._d_best, d)
        armed = self._travel >= p.min_travel_m
        if armed and abs(h) > p.behind:
            self._flipped = True  # home behind after driving towards it: passed it or nearly there
        near = self._flipped or d < p.d_slow
        self._near_steps += int(self._flipped)
        self._recent.append(d)
        del self._recent[: -p.window]
        self._rising = self._rising + 1 if d > min(self._recent) * (1.0 + p.rise) else 0
        reason = 0.0
        if p.d_stop > 0 and d < p.d_stop:
            reason = 1.0
        elif armed and near and self._rising >= p.patience:
            reason = 2.0
        elif self._near_steps > p.near_steps:
            reason = 3.0
        if self._flipped:
            speed = p.min_speed
        elif p.d_slow > self._d_best:
            frac = (d - self._d_best) / (p.d_slow - self._d_best)
            speed = p.min_speed + (1 - p.min_speed) * min(max(frac, 0.0), 1.0)
        else:
            speed = 1.0
        self.diagnostics = {
            "d_min": d,
            "home_vector": h,
            "psi": float(r.psi),
            "d_best": self._d_best,
            "speed": speed,
            "stop_reason": reason,
        }
        if reason:
            self.stopped = True
            return STOP.copy()
        action = steer(h, speed, p.turn_gain, p.turn_in_place)
        if self._flipped:  # near home: keep creeping while turning (no turn-in-place limit cycles)
            action[0] = max(float(action[0]), p.creep * speed)
        self._travel += float(action[0]) * p.v_max * p.control_period
        return action


class OracleHomingAgent(HomingAgent):
    """Ground-truth homing (upper bound): steers along ``info["heading_error"]`` and stops when
    ``info["distance"]`` is below ``stop_distance`` (m); slows down within ``slow_distance``."""

    name = "oracle"

    def __init__(
        self, stop_distance: float = 0.05, slow_distance: float = 0.4, min_speed: float = 0.2
    ) -> None:
        super().__init__()
        if not 0 < stop_distance < slow_distance:
            raise ValueError(f"need 0 < stop_distance < slow_distance, got {stop_distance}, {slow_distance}")
        self.stop_distance, self.slow_distance, self.min_speed = stop_distance, slow_distance, min_speed

    def act(self, obs: dict[str, np.ndarray], info: dict[str, Any]) -> np.ndarray:
        dist, h = float(info["distance"]), float(info["heading_error"])
        self.diagnostics = {"distance": dist, "home_vector": h}
        if self.stopped or dist < self.stop_distance:
            self.stopped = True
            return STOP.copy()
        speed = min(max(dist / self.slow_distance, self.min_speed), 1.0)
        return steer(h, speed)


class RandomAgent(HomingAgent):
    """Uniformly random actions in [-1, 1]^2 from a seeded generator (a lower bound)."""

    name = "random"

    def __init__(self, seed: int | None = None) -> None:
        super().__init__()
        self.rng = np.random.default_rng(seed)

    def act(self, obs: dict[str, np.ndarray], info: dict[str, Any]) -> np.ndarray:
        return self.rng.uniform(-1.0, 1.0, 2).astype(np.float32)


def make_agent(name: str, seed: int | None = None, control_period: float = 0.1,
               params: Mapping[str, Any] | None = None) -> HomingAgent:
    """Agent by name (``minwarping``, ``oracle``, ``random``); ``params`` (a mapping) are its
    parameters: :class:`MinWarpingHomingParams` fields (checked by :mod:`vpr.data.config`), the
    keyword arguments of :class:`OracleHomingAgent`; the random agent takes none."""
    params = dict(params or {})
    if name == "minwarping":
        values = {"control_period": control_period, **params}
        return MinWarpingHomingAgent(from_dict(MinWarpingHomingParams, values, source="agent params"))
    if name == "oracle":
        return OracleHomingAgent(**params)
    if name == "random":
        if params:
            raise ValueError(f"agent params: the random agent takes none, got {sorted(params)}")
        return RandomAgent(seed=seed)
    raise ValueError(f"unknown agent {name!r}; valid: {', '.join(AGENTS)}")
