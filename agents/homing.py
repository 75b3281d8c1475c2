"""Homing agents for ``panonav/Homing-v0``: MinWarping (visual), oracle (ground truth), random,
and the trained hybrid models (``hybrid-mw``, ``hybrid-vc``: :mod:`agents.learned`).

Every agent has ``reset(obs, info)`` at the start of an episode and ``act(obs, info) -> action``
(float32 ``[2]`` = forward speed, turn rate in [-1, 1]); ``diagnostics`` holds what it last
computed. Only :class:`OracleHomingAgent` reads ``info`` (the true pose): it is the upper bound.

Steering (:func:`steer`, shared by the visual and the oracle agent): the turn rate is proportional
to the home-vector angle ``h`` (rad, robot frame, 0 = ahead); the forward speed is
``speed * cos(h)^2`` while ``|h|`` is below ``turn_in_place`` and zero otherwise (turn first).

:class:`MinWarpingHomingAgent` estimates the home vector ``h`` and the rotation ``psi`` with
MinWarping (snapshot vs current view, symmetric search) every step. Far from home the estimates
are accurate (a few degrees) but the image distance ``d_min`` is flat and noisy; within about 0.3 m
it is the other way round: ``d_min`` falls steeply towards home while the home vector scatters by
tens of degrees. So the agent

1. folds every estimate into a filtered home direction in the snapshot frame, ``beta = h + psi``
   (outliers beyond ``gate`` are ignored), and steers along ``beta - psi`` (the compass keeps the
   line as the robot turns) at ``cruise`` speed;
2. once the estimates scatter (running mean deviation above ``near_scatter``) it is near home: it
   freezes ``beta``, slows to ``approach`` and drives straight on along the line, through home;
3. it tracks the smoothed ``d_min`` along the line with its odometry (from its commands); when
   ``d_min`` has risen by ``rise`` over its minimum, ``overshoot_m`` past it, while the raw home
   vector points behind (``behind_votes`` of the last ``votes_of``), it has passed home: it backs
   up to where ``d_min`` was lowest (at most ``max_back_m``) and stops ("I am home").

A stop rule on ``d_min`` alone fires on its noise far from home (low-texture rooms), and a home
vector followed step by step near home makes the robot circle; both were the failures of the
earlier controller. ``give_up_steps`` after "near" it stops anyway. The estimates come from a
:class:`PoseEstimator`: MinWarping on the raw panoramas by default, a trained hybrid MinWarping
model for the ``hybrid-mw`` agent (:class:`agents.learned.HybridEstimator`).
Units: radians, metres, seconds.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from vpr.data.angles import wrap_angle
from vpr.data.config import ConfigError, check_fields, from_dict, param
from vpr.holistic.minwarping import MinWarpingParams

__all__ = [
    "steer",
    "HomingAgent",
    "PoseEstimator",
    "DriveParams",
    "MinWarpingEstimator",
    "HYBRID_AGENTS",
    "MinWarpingHomingParams",
    "MinWarpingHomingAgent",
    "OracleHomingAgent",
    "RandomAgent",
    "make_agent",
    "AGENTS",
]

#: agents that run a trained hybrid model (``--checkpoint RUN_DIR`` of ``panonav train hybrid``)
HYBRID_AGENTS = ("hybrid-mw", "hybrid-vc")
AGENTS = ("minwarping", "oracle", "random", *HYBRID_AGENTS)
STOP = np.zeros(2, dtype=np.float32)
PHASES = ("approach", "back", "stop")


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


class PoseEstimator(Protocol):
    """What :class:`MinWarpingHomingAgent` asks every step: ``estimate(snapshot, current)`` ->
    ``(d_min in [0, 1], home_vector rad in C's frame, psi = yaw_C - yaw_S rad)`` of two raw
    panoramas of the env's format; ``reset()`` at the start of an episode."""

    def estimate(self, snapshot: np.ndarray, current: np.ndarray) -> tuple[float, float, float]: ...

    def reset(self) -> None: ...


class MinWarpingEstimator:
    """:class:`PoseEstimator` of MinWarping on the raw panoramas (``params``: its parameters)."""

    def __init__(self, params: MinWarpingParams) -> None:
        from vpr.holistic.minwarping import MinWarping

        self.minwarping = MinWarping(params)

    def estimate(self, snapshot: np.ndarray, current: np.ndarray) -> tuple[float, float, float]:
        r = self.minwarping.estimate(snapshot, current)
        return float(r.distance), float(r.home_vector), float(r.psi)

    def reset(self) -> None:
        """Nothing to forget between episodes."""


def _symmetric_minwarping() -> MinWarpingParams:
    return MinWarpingParams(symmetric=True)


@dataclass(frozen=True)
class DriveParams:
    """The drive fields every homing controller here shares (speeds as fractions of ``v_max``,
    angles in radians); :class:`MinWarpingHomingParams` and
    :class:`agents.learned.CompassDescentParams` extend it.

    Attributes:
        approach: the slow forward speed: near home and on the way back to the lowest image
            distance.
        smooth: number of image distances averaged (``d_min`` along the path is noisy).
        turn_gain, turn_in_place: steering (see :func:`steer`).
        v_max, control_period: the robot's speed limit (m/s) and the env step (s), for odometry.
    """

    approach: float = param(0.35, gt=0, le=1)
    smooth: int = param(3, ge=1)
    turn_gain: float = param(1.2, ge=0)
    turn_in_place: float = param(math.radians(60.0), ge=0)
    v_max: float = param(0.3, ge=0)
    control_period: float = param(0.1, ge=0)

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True)
class MinWarpingHomingParams(DriveParams):
    """Parameters of :class:`MinWarpingHomingAgent` (angles in radians, distances in metres,
    speeds as fractions of ``v_max``).

    Attributes:
        (the drive fields of :class:`DriveParams`: ``approach`` is the speed once the estimates
        scatter (near home) and while backing up)
        cruise: forward speed while the home-vector estimates agree (far from home).
        gate: an estimate of the home direction (snapshot frame) further than this from the
            filtered one is an outlier and does not update it.
        gain: weight of a new estimate in the filtered home direction (0-1).
        near_scatter: the agent counts as near home once the running mean of the estimates'
            deviation from the filtered direction exceeds this (rad).
        scatter_gain: weight of a new deviation in that running mean (0-1).
        rise: relative increase of the smoothed ``d_min`` above its minimum along the path that,
            with ``overshoot_m`` driven past that minimum and the raw home vector pointing behind,
            counts as "passed home".
        overshoot_m: path driven past the minimum before "passed home" can hold.
        behind, behind_votes, votes_of: a raw home vector beyond ``behind`` points behind;
            ``behind_votes`` of the last ``votes_of`` such estimates are part of "passed home".
        max_back_m: the longest way it backs up to the minimum.
        give_up_steps: steps after "near" before it stops anyway.
        minwarping: the :class:`vpr.holistic.minwarping.MinWarpingParams` of the estimates (default:
            the defaults with the symmetric search; unused with another ``estimator``).
    """

    cruise: float = param(0.8, gt=0, le=1)
    gate: float = param(math.radians(35.0), gt=0)
    gain: float = param(0.2, gt=0, le=1)
    near_scatter: float = param(math.radians(7.0), gt=0)
    scatter_gain: float = param(0.3, gt=0, le=1)
    rise: float = param(0.03, ge=0)
    overshoot_m: float = param(0.04, ge=0)
    behind: float = param(math.radians(100.0), ge=0)
    behind_votes: int = param(3, ge=1)
    votes_of: int = param(5, ge=1)
    max_back_m: float = param(0.4, ge=0)
    give_up_steps: int = param(200, ge=1)
    minwarping: MinWarpingParams = field(default_factory=_symmetric_minwarping)

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.votes_of < self.behind_votes:
            msg = f"expected at least behind_votes = {self.behind_votes}, got {self.votes_of}"
            raise ConfigError(None, "votes_of", msg)


class MinWarpingHomingAgent(HomingAgent):
    """Visual homing with MinWarping: line approach, minimum search, back-up; see the module
    docstring.

    Args:
        params: controller parameters (default :class:`MinWarpingHomingParams`; from a mapping:
            ``vpr.data.config.from_dict(MinWarpingHomingParams, {...})`` or :func:`make_agent`).
        estimator: where the estimates come from (default: :class:`MinWarpingEstimator` with
            ``params.minwarping``).
        name: the agent's name in reports (default ``"minwarping"``).
    """

    name = "minwarping"

    def __init__(self, params: MinWarpingHomingParams | None = None,
                 estimator: PoseEstimator | None = None, name: str | None = None) -> None:
        super().__init__()
        if params is not None and not isinstance(params, MinWarpingHomingParams):
            raise TypeError(f"params: expected a MinWarpingHomingParams, got {type(params).__name__}")
        self.params = params or MinWarpingHomingParams()
        self.estimator = estimator if estimator is not None else MinWarpingEstimator(self.params.minwarping)
        if name is not None:
            self.name = name
        self._reset_state()

    def _reset_state(self) -> None:
        self._beta: float | None = None  # filtered home direction in the snapshot frame
        self._scatter = 0.0
        self._near = False
        self._near_steps = 0
        self._recent: list[float] = []
        self._votes: list[bool] = []
        self._s = 0.0  # signed odometry along the path (m), from the commands
        self._d_low = math.inf
        self._s_low = 0.0
        self._phase = "approach"

    def reset(self, obs: dict[str, np.ndarray], info: dict[str, Any]) -> None:
        super().reset(obs, info)
        self.estimator.reset()
        self._reset_state()

    def _update_direction(self, h: float, psi: float) -> float:
        """Fold the estimate ``h`` (C's frame) into the filtered snapshot-frame direction; return
        the deviation of this estimate from it (rad)."""
        p = self.params
        beta = wrap_angle(h + psi)
        if self._beta is None:
            self._beta = beta
            return 0.0
        dev = wrap_angle(beta - self._beta)
        if abs(dev) < p.gate and not self._near:
            self._beta = wrap_angle(self._beta + p.gain * dev)
        self._scatter += p.scatter_gain * (min(abs(dev), p.gate) - self._scatter)
        return dev

    def _passed_home(self, d_smooth: float) -> bool:
        p = self.params
        rising = d_smooth > self._d_low * (1.0 + p.rise) and self._s - self._s_low > p.overshoot_m
        return rising and sum(self._votes[-p.votes_of:]) >= p.behind_votes

    def act(self, obs: dict[str, np.ndarray], info: dict[str, Any]) -> np.ndarray:
        p = self.params
        if self.stopped:
            return STOP.copy()
        d, h, psi = self.estimator.estimate(obs["snapshot"], obs["current"])
        dev = self._update_direction(h, psi)
        self._near = self._near or self._scatter > p.near_scatter
        self._near_steps += int(self._near)
        self._recent.append(d)
        del self._recent[: -p.smooth]
        d_smooth = float(np.mean(self._recent))
        self._votes.append(abs(h) > p.behind)
        del self._votes[: -p.votes_of]
        if self._phase == "approach" and d_smooth < self._d_low:
            self._d_low, self._s_low = d_smooth, self._s
        if self._phase == "approach" and self._passed_home(d_smooth):
            self._phase = "back"
            self._s_back = max(self._s_low, self._s - p.max_back_m)
        if self._phase == "back" and self._s <= self._s_back:
            self._phase = "stop"
        if self._near_steps > p.give_up_steps:
            self._phase = "stop"
        assert self._beta is not None
        target = wrap_angle(self._beta - psi)  # the filtered home direction in C's frame
        speed = p.approach if self._near else p.cruise
        self.diagnostics = {
            "d_min": d,
            "d_smooth": d_smooth,
            "d_low": self._d_low,
            "home_vector": h,
            "target": target,
            "deviation": dev,
            "scatter": self._scatter,
            "psi": psi,
            "odometry_m": self._s,
            "near": float(self._near),
            "phase": float(PHASES.index(self._phase)),
        }
        if self._phase == "stop":
            self.stopped = True
            return STOP.copy()
        action = steer(target, speed, p.turn_gain, p.turn_in_place)
        if self._phase == "back":
            action[0] = -p.approach
        self._s += float(action[0]) * p.v_max * p.control_period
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
               params: Mapping[str, Any] | None = None, checkpoint: str | Path | None = None,
               fmt: str = "pano288") -> HomingAgent:
    """Agent by name (:data:`AGENTS`); ``params`` (a mapping) are its parameters:
    :class:`MinWarpingHomingParams` fields (``minwarping``, ``hybrid-mw``; checked by
    :mod:`vpr.data.config`), :class:`agents.learned.CompassDescentParams` fields
    (``hybrid-vc``), the keyword arguments of :class:`OracleHomingAgent`; the random agent takes
    none. The hybrid agents load ``checkpoint`` (a ``panonav train hybrid`` run folder or ``.pt``
    file) for panoramas of ``fmt`` (the env's format); the others take no checkpoint.

    Raises:
        ValueError: an unknown agent or parameter, a hybrid agent without a checkpoint (or another
            agent with one), a checkpoint of the wrong kind or format.
        FileNotFoundError: no checkpoint there.
    """
    params = dict(params or {})
    if name not in AGENTS:
        raise ValueError(f"unknown agent {name!r}; valid: {', '.join(AGENTS)}")
    if name in HYBRID_AGENTS:
        from agents.learned import make_hybrid_agent

        return make_hybrid_agent(name, checkpoint, fmt, control_period, params)
    if checkpoint is not None:
        raise ValueError(f"agent {name!r} takes no checkpoint (only {', '.join(HYBRID_AGENTS)} do)")
    if name == "minwarping":
        values = {"control_period": control_period, **params}
        return MinWarpingHomingAgent(from_dict(MinWarpingHomingParams, values, source="agent params"))
    if name == "oracle":
        return OracleHomingAgent(**params)
    if params:
        raise ValueError(f"agent params: the random agent takes none, got {sorted(params)}")
    return RandomAgent(seed=seed)
