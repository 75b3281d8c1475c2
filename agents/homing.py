"""Homing agents for ``panonav/Homing-v0``: MinWarping (visual), oracle (ground truth), random,
and the trained hybrid models (``hybrid-mw``, ``hybrid-vc``: :mod:`agents.learned`).

Every agent has ``reset(obs, info)`` at the start of an episode and ``act(obs, info) -> action``
(float32 ``[2]`` = forward speed, turn rate in [-1, 1]); ``diagnostics`` holds what it last
computed. Only :class:`OracleHomingAgent` reads the true pose in ``info`` (it is the upper bound); the
MinWarping agents read the robot's accelerometer there (``up``, ``snapshot_up``: tilt compensation)
and its wheel encoders (``wheel_travel``: stall detection).

Steering (:func:`steer`, shared by the visual and the oracle agent): the turn rate is proportional
to the home-vector angle ``h`` (rad, robot frame, 0 = ahead); the forward speed is
``speed * cos(h)^2`` while ``|h|`` is below ``turn_in_place`` and zero otherwise (turn first).

:class:`MinWarpingHomingAgent` estimates the home vector ``h`` and the rotation ``psi`` with
MinWarping (snapshot vs current view, symmetric search; no prefilter, see :data:`HOMING_PREFILTER`)
every step. Far from home the estimates are accurate (a few degrees) but the image distance
``d_min`` is flat and noisy; within about 0.3 m it is the other way round: ``d_min`` falls steeply
towards home while the home vector scatters by tens of degrees (and is often biased by 20-30 deg,
so a line towards it misses home sideways). In rooms with a near-symmetric layout the rotation
estimate also flips by about pi for stretches of the way (a second minimum of the search), with a
home vector to match, and in some episodes at every step: there a second search without the edge
filter rules the mirrored rotation out (``mirror_ratio``, :class:`MinWarpingEstimator`). So the agent

0. compensates the body tilt (``level``): a robot standing on a rug's edge or a ramp tilts by a
   few degrees, differently at every heading, and the views then match worst at home; both
   panoramas are resampled upright (:class:`vpr.holistic.levelling.Leveller`) from the robot's
   accelerometer reading when each was taken (``info["snapshot_up"]``, ``info["up"]``), unless
   the tilt is under ``level_min_tilt``;
1. tracks the rotation: it adds the turn it commanded (``omega_max``) to the last rotation and
   takes a new estimate only within ``psi_gate`` of that (weight ``psi_gain``); an estimate
   outside is an outlier and neither it nor its home vector is used; ``relock`` consecutive
   outliers that agree with each other (their offsets from the tracked rotation, so the turns
   commanded in between do not spread them) replace the tracked rotation (the first one was
   wrong), and ``relock_small`` suffice when their offset is small (under
   ``relock_small_max``: no mirrored minimum, a wrong first estimate); since everything below
   was built on the wrong rotation, the approach starts again there;
2. folds every accepted estimate into a filtered home direction in the snapshot frame,
   ``beta = h + psi`` (outliers beyond ``gate`` are ignored), and steers along ``beta - psi`` at
   ``cruise`` speed;
3. once the estimates scatter (the median of the last ``scatter_window`` deviations from
   ``beta`` above ``near_scatter``; a median, so one outlier does not count) it is near home: it
   freezes ``beta``, slows to ``approach`` and drives straight on along the line, through home;
4. it tracks the smoothed ``d_min`` along the line with its odometry (from its commands; the
   minimum's place is where the averaged distances were taken, not where the average is known);
   when the raw home vector points behind (``behind_votes`` of the last ``votes_of``) and
   ``d_min`` has risen by ``rise`` over its minimum, ``overshoot_m`` past it, or the robot is
   ``pass_m`` past the place where the home vectors turned abeam (``abeam``; under other light
   ``d_min`` hardly rises past home), it has passed home: it backs up to where ``d_min`` was
   lowest, or to that place if the minimum lies further back than ``max_back_m`` (then
   ``d_min`` did not show home);
5. side search (``side_search``): a biased line passes home at its closest point, abeam. From
   there it turns a quarter turn towards the side the home vectors pointed to when it passed and
   searches that line for the minimum of ``d_min`` the same way (at most ``max_side_m``, no
   behind votes), backs up to it, and if the minimum stayed where the search started it searches
   the other side driving in reverse; then it stops ("I am home");
6. stalls (``stall``): a ramp's or a bump's side is a step of up to 4 cm that the robot cannot
   climb, and pushing against ground geometry is no collision. From what the robot measures, a
   stall is a wheel rolling far less than commanded (the wheel encoders, ``info["wheel_travel"]``;
   one wheel often stalls while the other spins on) or the rotation estimates not following a
   commanded turn (hung on an edge, both wheels spinning). It then re-anchors the tracked
   rotation (the commanded turns did not happen), reverses ``stall_back_m``, drives ``detour_m``
   a quarter turn off the filtered home direction (away from the side the accelerometer shows
   raised) and starts the approach again from there (the line through home was blocked).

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
from dataclasses import dataclass, field, replace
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
#: home vectors kept along the line home (for the place where it passed home)
LINE_MEMORY = 200
PHASES = ("approach", "back", "side", "side_back", "stop")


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


def grid_min_near(grid: np.ndarray, psi: float, half_width: float) -> float:
    """Smallest entry of a MinWarping score grid (float64 ``[n_alpha, n_psi]``, psi step ``p``
    at ``2 pi p / n_psi`` rad) over the psi steps within ``half_width`` rad of ``psi`` (rad)."""
    n = grid.shape[1]
    off = np.abs(wrap_angle(np.arange(n) * (2 * math.pi / n) - psi))
    return float(grid[:, off <= half_width].min())


class MinWarpingEstimator:
    """:class:`PoseEstimator` of MinWarping on the raw panoramas (``params``: its parameters).

    ``mirror_ratio`` (None = off) cross-checks the rotation with a second search on the
    panoramas without the edge filter: the edge-filtered search sometimes takes the mirrored
    solution of a near-symmetric room (``psi`` and the home vector about pi off, at every step of
    an episode). When the two searches' ``psi`` differ by more than pi / 2 and the unfiltered
    grid's best within :data:`MIRROR_HALF_WIDTH` of the edge-filtered ``psi`` exceeds
    ``mirror_ratio`` times its own minimum (the unfiltered search rules the edge-filtered
    rotation out clearly), the estimate is the unfiltered search's ``psi`` and home vector, with
    ``d_min`` the edge-filtered grid's best within :data:`MIRROR_HALF_WIDTH` of that ``psi`` (so
    ``d_min`` keeps the edge-filtered scale). Under other light the unfiltered search is often
    wrong, but then it does not rule the edge-filtered rotation out (ratio at most 1.08 on the
    lab and office day -> night start views, 1.29-1.39 on the mirrored same-light ones).
    ``mirrored`` counts the estimates it replaced.

    ``mirror_gate`` (None = check every step) runs the check only where the edge-filtered grid
    itself leaves the mirrored rotation open: its best within :data:`MIRROR_HALF_WIDTH` of
    ``psi + pi`` lies below ``mirror_gate`` times its minimum. Over 6914 steps of robotics-lab-ii
    and computer-lab-ii (same light) and lab day -> night (the default agent, 20 episodes each)
    the check replaced estimates only where that ratio was at most 1.11 and the rotations
    disagreed only where it was at most 1.14, while it exceeded 1.2 at 77-86 % of the same-light
    steps (at none by night): the default 1.2 skips the second search there. ``checked`` counts
    the steps that ran it.
    """

    def __init__(self, params: MinWarpingParams, mirror_ratio: float | None = None,
                 mirror_gate: float | None = None) -> None:
        from vpr.holistic.minwarping import MinWarping

        self.minwarping = MinWarping(params)
        self.mirror_ratio = mirror_ratio
        self.mirror_gate = mirror_gate
        self.unfiltered = MinWarping(replace(params, edge_filter=False)) if mirror_ratio is not None else None
        self.mirrored = 0
        self.checked = 0

    def estimate(self, snapshot: np.ndarray, current: np.ndarray) -> tuple[float, float, float]:
        gated = self.unfiltered is not None and self.mirror_gate is not None
        r = self.minwarping.estimate(snapshot, current, return_grid=gated)
        if gated:
            assert r.grid is not None
            if grid_min_near(r.grid, r.psi + math.pi, MIRROR_HALF_WIDTH) > self.mirror_gate * r.distance:
                return float(r.distance), float(r.home_vector), float(r.psi)
        if self.unfiltered is not None and self.mirror_ratio is not None:
            self.checked += 1
            # the fused native search first (no grid, about 0.8 ms cheaper); its grid only when the
            # rotations disagree (the grid path returns the same estimate, bit for bit)
            u = self.unfiltered.estimate(snapshot, current)
            if abs(wrap_angle(r.psi - u.psi)) <= math.pi / 2:
                return float(r.distance), float(r.home_vector), float(r.psi)
            u = self.unfiltered.estimate(snapshot, current, return_grid=True)
            assert u.grid is not None
            if grid_min_near(u.grid, r.psi, MIRROR_HALF_WIDTH) > self.mirror_ratio * u.distance:
                grid = r.grid if r.grid is not None else self.minwarping.estimate(
                    snapshot, current, return_grid=True).grid
                assert grid is not None
                self.mirrored += 1
                return grid_min_near(grid, u.psi, MIRROR_HALF_WIDTH), float(u.home_vector), float(u.psi)
        return float(r.distance), float(r.home_vector), float(r.psi)

    def reset(self) -> None:
        """Zero the counts of replaced estimates (``mirrored``) and of checks run (``checked``)."""
        self.mirrored = self.checked = 0


#: prefilter of the agent's MinWarping (0 = none). Paper 001's 7 x 7 box (``minwarping:
#: {prefilter: 7}``) makes ``d_min`` near home steadier under the same light (without it a turn
#: of under a degree at home raises ``d_min`` from about 0.04 to 0.2-0.3: only the snapshot's own
#: pose reproduces the rendered pixels) and took lab from 18 to 20 of 20 episodes, but day -> night
#: lab fell from 9 of 10 to 1 of 20 with it (3 x 3: 20 of 20 and 7 of 10), so the default is none
HOMING_PREFILTER = 0

#: half width (rad) of the psi window around the other search's rotation in
#: :class:`MinWarpingEstimator`'s mirror check
MIRROR_HALF_WIDTH = math.radians(20.0)


def _symmetric_minwarping() -> MinWarpingParams:
    return MinWarpingParams(symmetric=True, prefilter=HOMING_PREFILTER)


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
        scatter (near home), while backing up and on the side searches)
        cruise: forward speed while the home-vector estimates agree (far from home).
        gate: an estimate of the home direction (snapshot frame) further than this from the
            filtered one is an outlier and does not update it.
        gain: weight of a new estimate in the filtered home direction (0-1).
        near_scatter: the agent counts as near home once the median of the last
            ``scatter_window`` deviations of the estimates from the filtered direction exceeds
            this (rad; a median, so one outlier does not count).
        scatter_window: number of deviations in that median.
        psi_gate: a rotation estimate further than this from the tracked rotation (the last one
            plus the turn commanded since) is an outlier: neither it nor its home vector is used.
        psi_gain: weight of an accepted rotation estimate in the tracked rotation (0-1).
        relock: this many consecutive rotation outliers that agree with each other (their
            offsets from the tracked rotation, which holds the turns commanded in between,
            within ``psi_gate`` of the last one's) replace the tracked rotation; the approach
            then starts again (filtered direction, "near", line searches).
        relock_small, relock_small_max: this many consecutive rotation outliers whose offsets
            from the tracked rotation are all under ``relock_small_max`` and spread by less than
            ``psi_gate / 2`` relock it sooner, to the tracked rotation plus their median offset:
            so close to the tracked rotation they are no mirrored minimum (those lie near pi and
            come in stretches, hence ``relock``), the tracked rotation was off (lab day -> night
            seed 10: the first estimates 25 deg off, the correct ones outliers while it drove
            0.6 m the wrong way, into a table).
        omega_max: the robot's turn-rate limit (rad/s), for the rotation odometry.
        rise: relative increase of the smoothed ``d_min`` above its minimum along the path that,
            with ``overshoot_m`` driven past that minimum (and, on the line home, the raw home
            vector pointing behind), counts as "passed the minimum".
        overshoot_m: path driven past the minimum before "passed the minimum" can hold.
        behind, behind_votes, votes_of: a raw home vector beyond ``behind`` points behind;
            ``behind_votes`` of the last ``votes_of`` such estimates are part of "passed home".
        max_back_m: the longest way it backs up to the minimum of the line home.
        pass_m, abeam: on the line home, once "near" and a behind majority of the raw home
            vectors holds, it passed home where the run of home vectors at least ``abeam`` off
            the line that ends there began; ``pass_m`` beyond that place also counts as
            "passed" without a rise of ``d_min`` (under other light ``d_min`` hardly rises past
            home: lab day -> night seed 1 drove on 1.1 m).
        side_search: after the line home, search the line across it through its minimum (first
            towards the side the home vectors pointed to when passing, then the other side if
            the minimum stays where the search started).
        max_side_m: the farthest a side search drives from where it started.
        give_up_steps: steps after "near" before it stops anyway.
        level: compensate the body tilt: both panoramas are resampled upright
            (:class:`vpr.holistic.levelling.Leveller`) from the robot's accelerometer reading when
            each was taken (``info["snapshot_up"]``, ``info["up"]``; an image without one is used
            as it is) before they are compared.
        level_min_tilt: a view tilted less than this (rad) is used as it is: the resampling
            smooths by up to a pixel, more than such a tilt moves the pixels (a degree of tilt
            moves ``pano288`` pixels by up to 0.6 rows), and on flat floors it changed day ->
            night outcomes in lab for the worse.
        stall: detect a stall from the wheel encoders (``info["wheel_travel"]``; without them,
            e.g. on hardware, only from the rotation estimates, and the recovery measures its
            travel by the commands) and go round what blocks the robot: a
            ramp's or a bump's side is a step of up to 4 cm that the robot cannot climb, and
            contact with ground geometry is no collision, so it would push against it until the
            step limit.
        wheel_base: the robot's distance between its wheels (m), for the wheel travel a command
            asks for.
        stall_window, stall_ratio, stall_min_m: stalled = over the last ``stall_window`` steps
            a wheel rolled less than ``stall_ratio`` of the travel commanded to it (in its
            direction), and that was at least ``stall_min_m``. Per wheel: against a step one
            wheel often stalls while the other spins on, lifted or without grip.
        stall_turn: also stalled = the raw rotation estimates turned by less than
            ``stall_ratio`` of the rotation commanded over the window (their median step), that
            was at least ``stall_turn`` (rad), and no step of the estimates was above
            ``stall_turn / stall_window``: hung on an edge, the wheels spin and the view stays
            (this needs no encoders). Without the last condition, scattered night estimates
            under a table passed for a stall while the robot turned.
        stall_back_m: after a stall it reverses this far (wheel travel; less if that stalls too).
        detour_turn, detour_m: then it drives ``detour_m`` (wheel travel) along the filtered home
            direction turned by ``detour_turn`` to one side, and homes on from there. The side
            turns away from the side the accelerometer shows raised at the stall (the robot
            leans off what it pushes against); on level ground, towards the home vector.
            Further stalls keep the side and the direction (the home direction turns towards
            the step as the robot moves along it). The detours are driven blind: a
            detour growing by half ``detour_m`` per further stall ran into furniture beside
            robotics-lab-ii's ramp (2 of 20 episodes).
        detour_switch: after this many stalls on one side the next detour goes to the other.
        minwarping: the :class:`vpr.holistic.minwarping.MinWarpingParams` of the estimates (default:
            the defaults with the symmetric search and the prefilter :data:`HOMING_PREFILTER`;
            unused with another ``estimator``).
        mirror_ratio: the mirror check of :class:`MinWarpingEstimator` (None = off; it doubles
            the MinWarping searches per step): a second search without the edge filter replaces
            the estimate when its rotation differs by over pi / 2 and its grid's best near the
            edge-filtered rotation is above this multiple of its minimum (unused with another
            ``estimator``).
        mirror_gate: the check runs only where the edge-filtered grid's best near the mirrored
            rotation (``psi + pi``) is below this multiple of its minimum (None = every step;
            :class:`MinWarpingEstimator`): about 80 % of the same-light steps skip it.
    """

    cruise: float = param(0.8, gt=0, le=1)
    gate: float = param(math.radians(35.0), gt=0)
    gain: float = param(0.2, gt=0, le=1)
    near_scatter: float = param(math.radians(10.0), gt=0)
    scatter_window: int = param(7, ge=1)
    psi_gate: float = param(math.radians(20.0), gt=0)
    psi_gain: float = param(0.5, gt=0, le=1)
    relock: int = param(25, ge=1)
    relock_small: int = param(6, ge=1)
    relock_small_max: float = param(math.radians(60.0), gt=0)
    omega_max: float = param(2.0, ge=0)
    rise: float = param(0.03, ge=0)
    overshoot_m: float = param(0.04, ge=0)
    behind: float = param(math.radians(100.0), ge=0)
    behind_votes: int = param(3, ge=1)
    votes_of: int = param(5, ge=1)
    max_back_m: float = param(0.4, ge=0)
    pass_m: float = param(0.15, gt=0)
    abeam: float = param(math.radians(70.0), gt=0)
    side_search: bool = True
    max_side_m: float = param(0.3, gt=0)
    give_up_steps: int = param(250, ge=1)
    level: bool = True
    level_min_tilt: float = param(math.radians(0.5), ge=0)
    stall: bool = True
    wheel_base: float = param(0.23, gt=0)
    stall_window: int = param(5, ge=1)
    stall_ratio: float = param(0.3, ge=0, le=1)
    stall_min_m: float = param(0.03, gt=0)
    stall_turn: float = param(0.5, gt=0)
    stall_back_m: float = param(0.1, ge=0)
    detour_turn: float = param(math.radians(90.0), gt=0, le=math.pi)
    detour_m: float = param(0.3, gt=0)
    detour_switch: int = param(3, ge=1)
    minwarping: MinWarpingParams = field(default_factory=_symmetric_minwarping)
    mirror_ratio: float | None = param(1.2, gt=1)
    mirror_gate: float | None = param(1.2, gt=1)

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.stall and self.stall_window < 2:
            raise ConfigError(None, "stall_window", f"expected at least 2 steps, got {self.stall_window}")
        if self.relock_small > self.relock:
            msg = f"expected at most relock = {self.relock}, got {self.relock_small}"
            raise ConfigError(None, "relock_small", msg)
        if self.votes_of < self.behind_votes:
            msg = f"expected at least behind_votes = {self.behind_votes}, got {self.votes_of}"
            raise ConfigError(None, "votes_of", msg)


class MinWarpingHomingAgent(HomingAgent):
    """Visual homing with MinWarping: rotation tracking, line approach, minimum search, back-up,
    side search; see the module docstring.

    Args:
        params: controller parameters (default :class:`MinWarpingHomingParams`; from a mapping:
            ``vpr.data.config.from_dict(MinWarpingHomingParams, {...})`` or :func:`make_agent`).
        estimator: where the estimates come from (default: :class:`MinWarpingEstimator` with
            ``params.minwarping``).
        name: the agent's name in reports (default ``"minwarping"``).
        fmt: the panorama format of the observations (the env's ``format``), for the tilt
            compensation.
    """

    name = "minwarping"

    def __init__(self, params: MinWarpingHomingParams | None = None,
                 estimator: PoseEstimator | None = None, name: str | None = None,
                 fmt: str = "pano288") -> None:
        super().__init__()
        from vpr.holistic.levelling import Leveller

        self.leveller = Leveller(fmt)
        if params is not None and not isinstance(params, MinWarpingHomingParams):
            raise TypeError(f"params: expected a MinWarpingHomingParams, got {type(params).__name__}")
        self.params = params or MinWarpingHomingParams()
        self.estimator = estimator if estimator is not None else MinWarpingEstimator(
            self.params.minwarping, self.params.mirror_ratio, self.params.mirror_gate)
        if name is not None:
            self.name = name
        self._reset_state()
        self._reset_stall()

    def _reset_state(self) -> None:
        self._beta: float | None = None  # filtered home direction in the snapshot frame
        self._psi: float | None = None  # tracked rotation yaw_C - yaw_S
        self._psi_out: list[float] = []  # consecutive rotation outliers
        self._psi_innov: list[float] = []  # their offsets from the tracked rotation (rad)
        self._devs: list[float] = []
        self._scatter = 0.0
        self._near = False
        self._near_steps = 0
        self._recent: list[float] = []
        self._recent_s: list[float] = []
        self._votes: list[bool] = []
        self._line_h: list[tuple[float, float]] = []  # (odometry m, |home vector| rad) on the line home
        self._s_pass: float | None = None  # where the home vectors turned behind on the line home (m)
        self._sides: list[float] = []
        self._leg = 0  # 0: the line home; 1, 2: the side search (2 drives it in reverse)
        self._line = 0.0  # the side search's line in the snapshot frame
        self._side = 1.0
        self._s = 0.0  # signed odometry along the current line (m), from the commands
        self._d_low = math.inf
        self._s_low = 0.0
        self._s_back = 0.0
        self._phase = "approach"
        self._relocks = 0
        self._level_snap: tuple[tuple[float, ...], np.ndarray] | None = None  # (up, upright snapshot)

    def _reset_stall(self) -> None:
        """The stall detector and the detours (they outlive a restart of the approach)."""
        self._wheels: np.ndarray | None = None  # last encoder reading (m)
        self._cmd_m: list[tuple[float, float]] = []  # wheel travel commanded per step (m; left, right)
        self._rolled_m: list[tuple[float, float]] = []  # wheel travel the encoders measured per step
        self._last_cmd_m = (0.0, 0.0)  # wheel travel the last action commands (m)
        self._last_turn = 0.0  # rotation the last action commands (rad)
        self._turns: list[float] = []  # rotation commanded per step (rad)
        self._psi_seen: list[float] = []  # the raw rotation estimates at those steps (rad)
        self._psi_kept: list[float] = []  # the tracked rotation after those estimates (rad)
        self._recover: str | None = None  # None, "back" or "detour"
        self._rec_left = 0.0  # travel left in the recovery stage (m)
        self._detour_dir = 0.0  # detour heading in the snapshot frame (rad)
        self._stall_side = 0.0  # +1 left, -1 right, 0 not chosen yet
        self._side_stalls = 0  # stalls on the current side
        self._stalls = 0

    def reset(self, obs: dict[str, np.ndarray], info: dict[str, Any]) -> None:
        super().reset(obs, info)
        self.estimator.reset()
        self._reset_state()
        self._reset_stall()
        self._wheels = self._encoders(info)

    @staticmethod
    def _encoders(info: dict[str, Any]) -> np.ndarray | None:
        """The wheel encoder reading ``info["wheel_travel"]`` (float64 ``[2]``, m) or None."""
        w = info.get("wheel_travel")
        if w is None:
            return None
        arr = np.asarray(w, dtype=np.float64).ravel()
        if arr.shape != (2,) or not np.all(np.isfinite(arr)):
            raise ValueError(f"info['wheel_travel']: expected 2 finite distances (left, right) in m, "
                             f"got {w!r}")
        return arr

    def _odometry(self, info: dict[str, Any]) -> float | None:
        """Forward travel the wheels measured since the last step (m, the mean of both wheels),
        each wheel's travel recorded with what was commanded; None without encoders."""
        w = self._encoders(info)
        if w is None or self._wheels is None:
            self._wheels = w
            return None
        rolled = w - self._wheels
        self._wheels = w
        n = self.params.stall_window
        self._cmd_m.append(self._last_cmd_m)
        self._rolled_m.append((float(rolled[0]), float(rolled[1])))
        del self._cmd_m[:-n], self._rolled_m[:-n]
        return float(np.mean(rolled))

    def _watch_turn(self, psi_raw: float) -> None:
        """Record the rotation the last action commanded and the raw rotation estimate now."""
        n = self.params.stall_window
        self._turns.append(self._last_turn)
        self._psi_seen.append(psi_raw)
        del self._turns[:-n], self._psi_seen[: -(n + 1)]

    def _turn_seen(self) -> tuple[float, float] | None:
        """The rotation the raw estimates saw over the last ``stall_window`` steps (rad): the
        window times the median step (one wrong estimate spoils two steps, not the sum), and the
        largest step (rad); None before the window is full."""
        n = self.params.stall_window
        if len(self._psi_seen) <= n:
            return None
        seen = self._psi_seen[-1 - n:]
        steps = [wrap_angle(b - a) for a, b in zip(seen[:-1], seen[1:], strict=True)]
        return n * float(np.median(steps)), max(abs(x) for x in steps)

    def _blocked(self) -> bool:
        """Whether the robot is stalled: over the last ``stall_window`` steps a wheel rolled far
        less than commanded (in the commanded direction: reversing into something is a stall
        too; per wheel: against a step one wheel often stalls while the other spins on, lifted
        or without grip), or the rotation estimates turned far less than the turn commanded
        (the robot hung on an edge with its wheels spinning)."""
        p = self.params
        seen = self._turn_seen()
        if seen is not None:
            commanded = sum(self._turns[-p.stall_window:])
            along = seen[0] * math.copysign(1.0, commanded)
            steady = seen[1] < p.stall_turn / p.stall_window  # the view stays: no step jumps
            if abs(commanded) >= p.stall_turn and along < p.stall_ratio * abs(commanded) and steady:
                return True
        if len(self._cmd_m) < p.stall_window:
            return False
        for k in (0, 1):
            commanded = sum(abs(c[k]) for c in self._cmd_m)
            along = sum(r[k] * math.copysign(1.0, c[k])
                        for c, r in zip(self._cmd_m, self._rolled_m, strict=True) if c[k] != 0.0)
            if commanded >= p.stall_min_m and along < p.stall_ratio * commanded:
                return True
        return False

    def _start_recovery(self, info: dict[str, Any], home_dir: float) -> None:
        """A stall: re-anchor the tracked rotation, choose the detour (side, heading) and start
        reversing; ``home_dir`` is the filtered home direction in the robot frame (rad)."""
        p = self.params
        assert self._psi is not None
        self._stalls += 1
        n = p.stall_window
        seen = self._turn_seen()
        if len(self._psi_kept) > n and seen is not None:
            # the turns commanded in the window did not all happen: the tracked rotation from
            # before it plus what the estimates saw turn since
            self._psi = wrap_angle(self._psi_kept[-1 - n] + seen[0])
        if self._stall_side == 0.0 or self._side_stalls >= p.detour_switch:
            if self._stall_side != 0.0:
                side = -self._stall_side
            else:
                side = 1.0 if home_dir >= 0 else -1.0
                up = info.get("up")
                if self._tilted(up):
                    u = np.asarray(up, dtype=np.float64).ravel()
                    side = -1.0 if math.atan2(u[1], u[0]) >= 0 else 1.0  # away from the raised side
            self._stall_side, self._side_stalls = side, 0
            assert self._beta is not None
            # kept for the further stalls on this side: the home direction turns towards the
            # step as the robot moves along it, the step's own direction does not
            self._detour_dir = wrap_angle(self._beta + side * p.detour_turn)
        self._side_stalls += 1
        self._recover, self._rec_left = "back", p.stall_back_m
        self._clear_stall_windows()
        beta = self._beta  # the rotation was right: keep the filtered home direction
        self._restart()  # the straight line (the minimum search along it) ends: a new one after
        self._beta = beta  # the detour

    def _clear_stall_windows(self) -> None:
        """Forget the commands and measurements of the stall detector (a new stage starts)."""
        self._cmd_m, self._rolled_m, self._turns, self._psi_seen, self._psi_kept = [], [], [], [], []

    def _recovery_action(self, rolled: float) -> np.ndarray | None:
        """The action of the current recovery stage (``rolled``: the forward travel of the last
        step, m), or None once the detour is done."""
        p = self.params
        assert self._psi is not None
        if self._recover == "back":
            self._rec_left -= max(-rolled, 0.0)
            if self._rec_left <= 0.0 or self._blocked():
                self._recover, self._rec_left = "detour", p.detour_m
                self._clear_stall_windows()
            else:
                return np.array([-p.approach, 0.0], dtype=np.float32)
        else:
            self._rec_left -= max(rolled, 0.0)
        if self._rec_left <= 0.0:
            self._recover = None
            self._clear_stall_windows()
            return None
        return steer(wrap_angle(self._detour_dir - self._psi), p.cruise, p.turn_gain, p.turn_in_place)

    def _views(self, obs: dict[str, np.ndarray], info: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
        """Snapshot and current view, each resampled upright from its accelerometer reading if
        ``params.level``, ``info`` has one and it is tilted by at least ``params.level_min_tilt``
        (the upright snapshot is computed once per episode)."""
        snap, cur = obs["snapshot"], obs["current"]
        if not self.params.level:
            return snap, cur
        up_s = info.get("snapshot_up")
        if self._tilted(up_s):
            key = tuple(float(v) for v in np.ravel(up_s))
            if self._level_snap is None or self._level_snap[0] != key:
                self._level_snap = (key, self.leveller.level(snap, up_s))
            snap = self._level_snap[1]
        up = info.get("up")
        return snap, (self.leveller.level(cur, up) if self._tilted(up) else cur)

    def _tilted(self, up: Any) -> bool:
        """Whether the accelerometer reading ``up`` (``[3]`` or None) calls for levelling."""
        if up is None:
            return False
        u = np.asarray(up, dtype=np.float64).ravel()
        return math.acos(min(1.0, abs(float(u[2])) / float(np.linalg.norm(u)))) >= self.params.level_min_tilt

    def _track_psi(self, psi: float) -> bool:
        """Fold the rotation estimate ``psi`` into the tracked rotation (which already holds the
        turn commanded since the last step); False if it is an outlier."""
        p = self.params
        if self._psi is None:
            self._psi = psi
            return True
        innovation = wrap_angle(psi - self._psi)
        if abs(innovation) < p.psi_gate:
            self._psi = wrap_angle(self._psi + p.psi_gain * innovation)
            self._psi_out, self._psi_innov = [], []
            return True
        self._psi_out.append(psi)
        self._psi_innov.append(innovation)
        del self._psi_out[: -p.relock], self._psi_innov[: -p.relock]
        # agreeing with each other: their offsets from the tracked rotation (which holds the turns
        # commanded in between), not their raw values (a turn of the side search in the
        # window hid a persistent other rotation: robotics-lab-ii seed 18)
        if len(self._psi_out) >= p.relock and all(abs(wrap_angle(x - innovation)) < p.psi_gate
                                                  for x in self._psi_innov):
            return self._relock_psi(psi)
        # a small offset: the outliers against the tracked rotation (the turns commanded since
        # are in it) agree with each other and lie too close to it for a mirrored minimum
        # (which lies near pi): the tracked rotation itself was off (a wrong first estimate)
        near = self._psi_innov[-p.relock_small:]
        if (len(self._psi_out) >= p.relock_small and all(abs(x) < p.relock_small_max for x in near)
                and max(near) - min(near) < p.psi_gate / 2):
            return self._relock_psi(wrap_angle(self._psi + float(np.median(near))))
        return False

    def _relock_psi(self, psi: float) -> bool:
        """Replace the tracked rotation by ``psi`` and start the approach again (see
        :meth:`_track_psi`); returns True (the estimate that relocked it is used)."""
        self._psi, self._psi_out, self._psi_innov = psi, [], []
        self._restart()
        self._relocks += 1
        return True

    def _restart(self) -> None:
        """Start the approach again from here (after a relock: the filtered home direction, the
        scatter ("near") and the line searches all came from the wrong rotation; after a stall:
        the line through home was blocked); the tracked rotation and the relock count stay."""
        psi, relocks = self._psi, self._relocks
        self._reset_state()
        self._psi, self._relocks = psi, relocks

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
        self._devs.append(min(abs(dev), p.gate))
        del self._devs[: -p.scatter_window]
        if len(self._devs) == p.scatter_window:
            self._scatter = float(np.median(self._devs))
        return dev

    def _passed_minimum(self, d_smooth: float) -> bool:
        """On the current line: the minimum of ``d_min`` lies behind (see the module docstring)."""
        p = self.params
        past = (self._s_low - self._s) if self._leg == 2 else (self._s - self._s_low)
        rising = d_smooth > self._d_low * (1.0 + p.rise) and past > p.overshoot_m
        if self._leg > 0:
            return rising or abs(self._s) > p.max_side_m
        behind = sum(self._votes[-p.votes_of:]) >= p.behind_votes
        flipped = self._s_pass is not None and self._s - self._s_pass > p.pass_m
        return behind and (rising or flipped)

    def _abeam_place(self) -> float:
        """Where the robot passed home on the line home (odometry, m): the start of the last
        unbroken run of home vectors at least ``abeam`` off the line (passing home sideways
        they point abeam before they point behind, by up to 0.3 m in blank-living-room)."""
        p = self.params
        place = self._s
        for s, h in reversed(self._line_h):
            if h < p.abeam:
                break
            place = s
        return place

    def _back_target(self) -> float:
        """Where to back up to on the line home (odometry, m): the minimum of ``d_min``, or, if
        that lies further back than ``max_back_m`` (``d_min`` did not show home: under other
        light it hardly falls there), the place where it passed home by the home vectors."""
        p = self.params
        target = self._s_low
        if self._s_pass is not None and self._s_low < self._s - p.max_back_m:
            target = self._s_pass
        return max(target, self._s - p.max_back_m)

    def _start_side_leg(self) -> None:
        """Begin a side search at the current place: leg 1 a quarter turn off the line home
        towards the side the home vectors pointed to, leg 2 the same line in reverse."""
        assert self._beta is not None
        if self._leg == 0:
            self._side = 1.0 if sum(self._sides) >= 0 else -1.0
            self._line = wrap_angle(self._beta + self._side * math.pi / 2)
        self._leg += 1
        self._s = self._s_low = 0.0
        self._recent, self._recent_s = self._recent[-1:], [0.0]
        self._d_low = self._recent[0]
        self._phase = "side"

    def _after_back(self) -> None:
        """At the minimum of the current line: the next leg or stop."""
        p = self.params
        if self._leg == 0 and p.side_search:
            self._start_side_leg()
        elif self._leg == 1 and abs(self._s_low) <= p.overshoot_m:
            self._start_side_leg()  # the minimum stayed at the start: the other side
        else:
            self._phase = "stop"

    def act(self, obs: dict[str, np.ndarray], info: dict[str, Any]) -> np.ndarray:
        p = self.params
        if self.stopped:
            return STOP.copy()
        rolled = self._odometry(info) if p.stall else None
        if rolled is None:  # no encoders: the forward travel the last action commanded
            rolled = float(np.mean(self._last_cmd_m))
        d, h, psi_raw = self.estimator.estimate(*self._views(obs, info))
        if p.stall:
            self._watch_turn(psi_raw)
        accepted = self._track_psi(psi_raw)
        assert self._psi is not None
        if p.stall:
            self._psi_kept.append(self._psi)
            del self._psi_kept[: -(p.stall_window + 1)]
        psi = self._psi
        dev = self._update_direction(h, psi) if accepted else math.nan
        # (a stall while reversing ends the reversing instead: _recovery_action)
        if p.stall and self._recover != "back" and self._blocked():
            assert self._beta is not None
            self._start_recovery(info, wrap_angle(self._beta - psi))
        if self._recover is not None:
            action = self._recovery_action(rolled)
            if action is not None:
                return self._recovery_step(action, d, h, psi_raw, accepted)
            psi = self._psi
        self._near = self._near or self._scatter > p.near_scatter
        self._near_steps += int(self._near)
        self._recent.append(d)
        self._recent_s.append(self._s)
        del self._recent[: -p.smooth], self._recent_s[: -p.smooth]
        d_smooth = float(np.mean(self._recent))
        s_smooth = float(np.mean(self._recent_s))  # where the averaged distances were taken
        if accepted:
            self._votes.append(abs(h) > p.behind)
            self._sides.append(math.sin(h))
            del self._votes[: -p.votes_of], self._sides[: -p.votes_of]
        if self._leg == 0 and self._phase == "approach":
            if accepted:
                self._line_h.append((self._s, abs(h)))
                del self._line_h[: -LINE_MEMORY]
            if not self._near or sum(self._votes) < p.behind_votes:
                self._s_pass = None
            elif self._s_pass is None:
                self._s_pass = self._abeam_place()
        reverse = self._leg == 2
        if self._phase in ("approach", "side"):
            if d_smooth < self._d_low:
                self._d_low, self._s_low = d_smooth, s_smooth
            if self._passed_minimum(d_smooth):
                self._phase = "back" if self._phase == "approach" else "side_back"
                self._s_back = self._back_target() if self._leg == 0 else self._s_low
        if self._phase in ("back", "side_back") and (self._s >= self._s_back if reverse
                                                     else self._s <= self._s_back):
            self._after_back()
            reverse = self._leg == 2
        if self._near_steps > p.give_up_steps:
            self._phase = "stop"
        assert self._beta is not None
        line = self._beta if self._leg == 0 else self._line
        target = wrap_angle(line - psi)  # the line's direction in C's frame
        self.diagnostics = {
            "d_min": d,
            "d_smooth": d_smooth,
            "d_low": self._d_low,
            "s_pass": math.nan if self._s_pass is None else self._s_pass,
            "home_vector": h,
            "target": target,
            "deviation": dev,
            "scatter": self._scatter,
            "psi_raw": psi_raw,
            "psi": psi,
            **self._state_diagnostics(accepted),
            "recovering": 0.0,
        }
        if self._phase == "stop":
            self.stopped = True
            self._last_cmd_m, self._last_turn = (0.0, 0.0), 0.0
            return STOP.copy()
        speed = p.approach if self._near or self._leg > 0 else p.cruise
        action = steer(target, speed, p.turn_gain, p.turn_in_place)
        backing = self._phase in ("back", "side_back")
        if backing != reverse:  # drive backwards along the line, keeping its heading
            action[0] = -p.approach
        self._s += float(action[0]) * p.v_max * p.control_period
        return self._commit(action)

    def _commit(self, action: np.ndarray) -> np.ndarray:
        """Book the action's commanded motion (rotation odometry, the stall detector's
        commanded travel) and return it."""
        p = self.params
        assert self._psi is not None
        v, half = float(action[0]) * p.v_max, float(action[1]) * p.omega_max * p.wheel_base / 2
        self._last_cmd_m = ((v - half) * p.control_period, (v + half) * p.control_period)
        self._last_turn = float(action[1]) * p.omega_max * p.control_period
        self._psi = wrap_angle(self._psi + float(action[1]) * p.omega_max * p.control_period)
        return action

    def _recovery_step(self, action: np.ndarray, d: float, h: float, psi_raw: float,
                       accepted: bool) -> np.ndarray:
        """A step of a stall recovery: its diagnostics, then :meth:`_commit`."""
        self.diagnostics = {
            "d_min": d,
            "home_vector": h,
            "psi_raw": psi_raw,
            "psi": float(self._psi if self._psi is not None else math.nan),
            **self._state_diagnostics(accepted),
            "recovering": 1.0 if self._recover == "back" else 2.0,
        }
        return self._commit(action)

    def _state_diagnostics(self, accepted: bool) -> dict[str, float]:
        """The diagnostics of the agent's state that every step reports (floats)."""
        return {
            "psi_outlier": float(not accepted),
            "relocks": float(self._relocks),
            "odometry_m": self._s,
            "near": float(self._near),
            "leg": float(self._leg),
            "phase": float(PHASES.index(self._phase)),
            "stalls": float(self._stalls),
        }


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
        prm = from_dict(MinWarpingHomingParams, values, source="agent params")
        return MinWarpingHomingAgent(prm, fmt=fmt)
    if name == "oracle":
        return OracleHomingAgent(**params)
    if params:
        raise ValueError(f"agent params: the random agent takes none, got {sorted(params)}")
    return RandomAgent(seed=seed)
