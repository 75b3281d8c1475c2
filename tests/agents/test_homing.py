"""Closed-loop homing in panonav/Homing-v0: oracle and MinWarping agents reach home."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents.homing import (
    MinWarpingEstimator,
    MinWarpingHomingAgent,
    MinWarpingHomingParams,
    RandomAgent,
    grid_min_near,
    make_agent,
    steer,
)
from agents.homing_run import EpisodeRecord, run_homing, summarize
from vpr.data.angles import wrap_angle
from vpr.holistic.minwarping import MinWarpingParams


def test_steer_turns_first_then_drives():
    ahead = steer(0.0, 1.0)
    assert ahead[0] == pytest.approx(1.0) and ahead[1] == 0.0
    left = steer(math.radians(90), 1.0)
    assert left[0] == 0.0 and left[1] == 1.0  # turn in place, counter-clockwise
    right = steer(math.radians(-20), 0.5)
    assert 0 < right[0] < 0.5 and right[1] < 0
    assert steer(3 * math.pi, 1.0)[1] != 0  # angles wrap


def test_agent_parameters_are_checked():
    with pytest.raises(TypeError, match="unexpected keyword argument 'speed'"):
        MinWarpingHomingAgent(speed=1.0)
    with pytest.raises(ValueError, match=r"agent params: speed: unknown key; valid keys: approach, smooth"):
        make_agent("minwarping", params={"speed": 1.0})
    with pytest.raises(ValueError, match=r"approach: expected a number > 0 and <= 1, got 0\.0"):
        MinWarpingHomingParams(approach=0.0)
    with pytest.raises(ValueError, match=r"votes_of: expected at least behind_votes = 3, got 2"):
        make_agent("minwarping", params={"votes_of": 2})
    with pytest.raises(ValueError, match=r"relock_small: expected at most relock = 25, got 30"):
        make_agent("minwarping", params={"relock_small": 30})
    assert make_agent("minwarping", params={"cruise": 0.5}, control_period=0.2).params.control_period == 0.2
    with pytest.raises(ValueError, match="unknown agent 'greedy'"):
        make_agent("greedy")
    with pytest.raises(ValueError, match=r"minwarping: expected a mapping, got \(\('symmetric', True\),\)"):
        MinWarpingHomingParams(minwarping=(("symmetric", True),))
    agent = MinWarpingHomingAgent(MinWarpingHomingParams(minwarping=MinWarpingParams(compass_fraction=0.3)))
    assert agent.estimator.minwarping.keep_psi == 29 and not agent.estimator.minwarping.params.symmetric
    assert MinWarpingHomingAgent().estimator.minwarping.params.symmetric  # the default


def test_random_agent_is_seeded():
    a, b = RandomAgent(seed=4), RandomAgent(seed=4)
    np.testing.assert_array_equal(a.act({}, {}), b.act({}, {}))


def test_summary_metrics():
    recs = [
        EpisodeRecord(0, True, False, 1.0, 0.05, 1.25, 50, "success", 3.0, 10.0),
        EpisodeRecord(1, False, True, 2.0, 0.8, 1.5, 30, "collision", 3.0, 10.0),
    ]
    s = summarize(recs, wall_s=8.0)
    assert s["success_rate"] == 0.5 and s["collision_rate"] == 0.5
    assert s["spl"] == pytest.approx(0.5 * 1.0 / 1.25)
    assert s["final_distance_median_m"] == pytest.approx(0.425)
    assert s["steps_per_s"] == pytest.approx(10.0)


def test_oracle_reaches_home():
    res = run_homing(agent="oracle", episodes=2, seed=0)
    assert res.summary["success_rate"] == 1.0
    assert all(e.final_distance_m < 0.15 for e in res.episodes)
    assert res.summary["spl"] > 0.8


def test_minwarping_agent_reaches_home_in_default_scene():
    # Seeded short episodes (0.5-1.0 m) in the default scene under constant illumination.
    res = run_homing(agent="minwarping", episodes=2, seed=100, env_params={"start_radius": (0.5, 1.0)})
    assert res.summary["success_rate"] == 1.0, res.to_json()
    assert res.summary["final_distance_median_m"] < 0.15


def test_minwarping_agent_homes_in_a_low_texture_room():
    # blank-living-room seed 3 (0.63 m start): the image distance is flat and noisy there; the
    # earlier controller (stop on a rise of d_min) stopped 0.35 m short.
    res = run_homing(scene="blank-living-room", agent="minwarping", episodes=1, seed=3)
    assert res.summary["success_rate"] == 1.0, res.to_json()
    assert res.episodes[0].path_length_m > res.episodes[0].start_distance_m  # it went through home and back


class _HomingField:
    """A kinematic robot (unicycle, the env's limits) and a MinWarping-like estimator of it, with
    the two faults seen in the rendered rooms: within 0.6 m of home the home vector is biased by
    ``bias`` (rad), so the line home misses home sideways; between 0.6 and 0.9 m most rotation
    estimates flip by pi (a symmetric room), with a home vector off by up to a radian. ``d_min``
    grows with the distance from home; the home-vector noise grows near home. Seeded."""

    def __init__(self, start: tuple[float, float, float], bias: float, flip: float, seed: int) -> None:
        self.x, self.y, self.yaw = start
        self.bias, self.flip, self.rng = bias, flip, np.random.default_rng(seed)

    def estimate(self, snapshot, current) -> tuple[float, float, float]:
        r = math.hypot(self.x, self.y)
        h = math.atan2(-self.y, -self.x) - self.yaw + (self.bias if r < 0.6 else 0.0)
        h += self.rng.normal(0.0, 0.02 + 0.03 / max(r, 0.02))
        psi = self.yaw
        if 0.6 < r < 0.9 and self.rng.random() < self.flip:
            psi, h = psi + math.pi, h + self.rng.uniform(-1.0, 1.0)
        d = min(1.0, 0.05 + 0.3 * r + 0.003 * float(self.rng.normal()))
        return d, wrap_angle(h), wrap_angle(psi)

    def reset(self) -> None:
        pass

    def move(self, action: np.ndarray, dt: float = 0.1) -> None:
        self.yaw = wrap_angle(self.yaw + float(action[1]) * 2.0 * dt)
        self.x += float(action[0]) * 0.3 * dt * math.cos(self.yaw)
        self.y += float(action[0]) * 0.3 * dt * math.sin(self.yaw)


def _drive(agent: MinWarpingHomingAgent, field, steps: int = 600) -> None:
    """Reset ``agent`` and let it drive ``field`` (``move(action)``; its ``info()``, where it has one,
    is the env info the agent sees) until it stops or ``steps`` end."""
    obs = {"snapshot": None, "current": None}

    def info() -> dict:
        return field.info() if hasattr(field, "info") else {}

    agent.reset(obs, info())
    for _ in range(steps):
        action = agent.act(obs, info())
        if agent.stopped:
            break
        field.move(action)


def _field_episode(seed: int, **params) -> float:
    """Final distance (m) of the MinWarping controller on a :class:`_HomingField` episode."""
    rng = np.random.default_rng(seed)
    a, r = rng.uniform(-math.pi, math.pi), rng.uniform(0.8, 1.8)
    field = _HomingField((r * math.cos(a), r * math.sin(a), rng.uniform(-math.pi, math.pi)), 0.4, 0.6, seed)
    agent = MinWarpingHomingAgent(MinWarpingHomingParams(**params), estimator=field)
    _drive(agent, field)
    assert agent.stopped
    return math.hypot(field.x, field.y)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_rotation_tracking_and_side_search_bring_the_controller_home(seed):
    assert _field_episode(seed) < 0.08


def test_without_rotation_tracking_or_side_search_the_controller_misses():
    # the same episode: rotation flips turn it away (no gate), the biased line passes home sideways
    assert _field_episode(0, psi_gate=4.0) > 0.3
    assert _field_episode(0, side_search=False) > 0.09


class _FarFlipField(_HomingField):
    """:class:`_HomingField` without bias or flips near home, but beyond ``far`` metres every
    rotation estimate is off by pi with the home vector unchanged (the start region of a
    near-symmetric room, where a second minimum of MinWarping wins): the first estimates lock the
    rotation tracker onto the wrong rotation, and the correct ones closer in are outliers until
    they relock it."""

    def __init__(self, start: tuple[float, float, float], far: float, seed: int) -> None:
        super().__init__(start, 0.0, 0.0, seed)
        self.far = far

    def estimate(self, snapshot, current) -> tuple[float, float, float]:
        d, h, psi = super().estimate(snapshot, current)
        return d, h, wrap_angle(psi + (math.pi if math.hypot(self.x, self.y) > self.far else 0.0))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_relock_restarts_the_approach(seed):
    # The filtered home direction built on the wrong rotation points away from home once the
    # rotation relocks; the earlier controller then took the scatter for "near home" and stopped
    # 0.3-1.0 m away (computer-lab-ii's stopped_far episodes).
    rng = np.random.default_rng(seed)
    a = rng.uniform(-math.pi, math.pi)
    field = _FarFlipField((1.6 * math.cos(a), 1.6 * math.sin(a), rng.uniform(-math.pi, math.pi)), 1.2, seed)
    agent = MinWarpingHomingAgent(estimator=field)
    obs = {"snapshot": None, "current": None}
    agent.reset(obs, {})
    relocks = 0.0
    for _ in range(600):
        action = agent.act(obs, {})
        relocks = max(relocks, agent.diagnostics["relocks"])
        if agent.stopped:
            break
        field.move(action)
    assert agent.stopped and relocks >= 1
    assert math.hypot(field.x, field.y) < 0.08


class _StepField(_HomingField):
    """:class:`_HomingField` without bias or flips, with a step across the straight way home that
    the robot cannot climb (a ramp's side): the robot's centre never enters the rectangle
    ``block`` (x0, x1, y0, y1; m, the step grown by the robot's radius). Against it the wheels
    stall (they stop counting, a turn on the spot still counts) and the robot stays where it is.
    ``info()`` holds the wheel encoders (``wheel_travel``, m), as the env's."""

    wheel_base = 0.23

    def __init__(self, start: tuple[float, float, float], block: tuple[float, float, float, float],
                 seed: int) -> None:
        super().__init__(start, 0.0, 0.0, seed)
        self.block = block
        self.travel = np.zeros(2)
        self.stalled_steps = 0

    def info(self) -> dict:
        return {"wheel_travel": self.travel.copy()}

    def move(self, action: np.ndarray, dt: float = 0.1) -> None:
        v, omega = float(action[0]) * 0.3, float(action[1]) * 2.0
        yaw = wrap_angle(self.yaw + omega * dt)
        x, y = self.x + v * dt * math.cos(yaw), self.y + v * dt * math.sin(yaw)
        x0, x1, y0, y1 = self.block
        half = omega * self.wheel_base / 2 * dt
        self.yaw = yaw
        if x0 < x < x1 and y0 < y < y1:
            self.travel += (-half, half)  # only the turn happens
            self.stalled_steps += 1
            return
        self.x, self.y = x, y
        self.travel += (v * dt - half, v * dt + half)


def _step_episode(seed: int, **params) -> tuple[float, _StepField, dict[str, float]]:
    """Final distance (m), the field and the agent's last diagnostics (``stalls``, ``relocks``), of an episode
    that starts beyond the step, facing away from home."""
    rng = np.random.default_rng(seed)
    start = (1.3, float(rng.uniform(-0.15, 0.15)), float(rng.uniform(-0.5, 0.5)))
    field = _StepField(start, (0.23, 0.77, -0.57, 0.57), seed)
    agent = MinWarpingHomingAgent(MinWarpingHomingParams(**params), estimator=field)
    _drive(agent, field)
    return math.hypot(field.x, field.y), field, agent.diagnostics


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_stall_against_a_step_is_detected_and_driven_round(seed):
    final, field, diag = _step_episode(seed)
    assert field.stalled_steps > 0 and diag["stalls"] >= 1
    assert diag["relocks"] == 0  # a stall restarts the approach, but is no relock of the rotation
    assert final < 0.08


def test_without_stall_detection_the_robot_pushes_against_the_step():
    final, field, _ = _step_episode(0, stall=False)
    assert final > 0.6 and field.stalled_steps > 300


def test_no_stall_is_detected_on_an_open_floor():
    # the same start with the step moved out of the way: the wheels roll as commanded
    field = _StepField((1.3, 0.0, 0.3), (5.0, 6.0, 5.0, 6.0), 0)
    agent = MinWarpingHomingAgent(estimator=field)
    _drive(agent, field)
    assert agent.diagnostics["stalls"] == 0.0
    assert math.hypot(field.x, field.y) < 0.08


class _TurnScript:
    """A robot that is told to turn on the spot (home vector ``h`` 1.5 rad to the left) and
    whose wheels roll as commanded; ``psi(turned)`` gives the rotation estimates from the
    rotation commanded up to each step so far (a list, rad)."""

    def __init__(self, psi) -> None:
        self.psi, self.step, self.turned, self.history = psi, 0, 0.0, [0.0]

    def estimate(self, snapshot, current) -> tuple[float, float, float]:
        return 0.6, wrap_angle(1.5 - self.turned), wrap_angle(self.psi(self.history))

    def reset(self) -> None:
        pass


def _stalls_while_turning(psi, steps: int = 12, encoders: bool = True,
                          stages: list | None = None) -> float:
    """Stalls the agent counted; ``stages`` collects its ``recovering`` diagnostic per step."""
    script = _TurnScript(psi)
    agent = MinWarpingHomingAgent(estimator=script)
    travel = np.zeros(2)
    obs = {"snapshot": None, "current": None}
    agent.reset(obs, {"wheel_travel": travel.copy()} if encoders else {})
    for _ in range(steps):
        action = agent.act(obs, {"wheel_travel": travel.copy()} if encoders else {})
        if stages is not None:
            stages.append(agent.diagnostics["recovering"])
        v, half = float(action[0]) * 0.3, float(action[1]) * 2.0 * 0.23 / 2
        travel += ((v - half) * 0.1, (v + half) * 0.1)  # the wheels spin as commanded
        script.turned += float(action[1]) * 2.0 * 0.1
        script.history.append(script.turned)
    return agent.diagnostics["stalls"]


def test_a_robot_hung_on_an_edge_is_a_stall_by_its_rotation_estimates():
    # the wheels spin as commanded, the view stays: the estimates do not turn
    assert _stalls_while_turning(lambda turned: 0.3) >= 1


def test_without_encoders_a_rotation_stall_still_reverses_and_detours():
    # hardware has no wheel encoders: the recovery measures its travel by the commands
    stages: list = []
    assert _stalls_while_turning(lambda turned: 0.3, steps=40, encoders=False, stages=stages) >= 1
    assert 1.0 in stages and 2.0 in stages


def test_turning_or_jumpy_rotation_estimates_are_no_stall():
    assert _stalls_while_turning(lambda turned: 0.3 + turned[-1]) == 0
    # estimates that stick for three steps and then catch up (scattered night estimates under
    # lab's table did so): the median step is 0, but the view did not stay
    assert _stalls_while_turning(lambda turned: 0.3 + turned[(len(turned) - 1) // 4 * 4], steps=20) == 0


class _FlatDistanceField(_HomingField):
    """:class:`_HomingField` without bias or flips whose image distance hardly falls towards
    home (a night view against a day snapshot): ``d_min`` 0.65 + 0.005 per m, noise 0.003."""

    def __init__(self, start: tuple[float, float, float], seed: int) -> None:
        super().__init__(start, 0.0, 0.0, seed)

    def estimate(self, snapshot, current) -> tuple[float, float, float]:
        _, h, psi = super().estimate(snapshot, current)
        r = math.hypot(self.x, self.y)
        return 0.65 + 0.005 * r + 0.003 * float(self.rng.normal()), h, psi


class _StartFaultField(_FlatDistanceField):
    """:class:`_FlatDistanceField` (or, unless ``flat``, :class:`_HomingField`) whose estimates
    are wrong while the robot is within ``radius`` m of its start (the night view beside lab's
    table): the rotation by ``psi_off`` and the home vector by ``h_off`` (rad); further on they
    are right."""

    def __init__(self, start: tuple[float, float, float], psi_off: float, h_off: float,
                 radius: float, seed: int, flat: bool) -> None:
        super().__init__(start, seed)
        self.start, self.psi_off, self.h_off, self.radius, self.flat = start, psi_off, h_off, radius, flat

    def estimate(self, snapshot, current) -> tuple[float, float, float]:
        if self.flat:
            d, h, psi = super().estimate(snapshot, current)
        else:
            d, h, psi = _HomingField.estimate(self, snapshot, current)
        if math.hypot(self.x - self.start[0], self.y - self.start[1]) < self.radius:
            return d, wrap_angle(h + self.h_off), wrap_angle(psi + self.psi_off)
        return d, h, psi


def _fault_episode(seed: int, psi_off: float, h_off: float, radius: float, flat: bool = False,
                   **params) -> tuple[float, float, dict[str, float]]:
    """Final distance and path (m) and the last diagnostics of a :class:`_StartFaultField`
    episode from 1.4 m."""
    rng = np.random.default_rng(seed)
    a = rng.uniform(-math.pi, math.pi)
    field = _StartFaultField((1.4 * math.cos(a), 1.4 * math.sin(a), rng.uniform(-math.pi, math.pi)),
                             psi_off, h_off, radius, seed, flat)
    agent = MinWarpingHomingAgent(MinWarpingHomingParams(**params), estimator=field)
    obs = {"snapshot": None, "current": None}
    agent.reset(obs, {})
    path = 0.0
    for _ in range(600):
        action = agent.act(obs, {})
        if agent.stopped:
            break
        x, y = field.x, field.y
        field.move(action)
        path += math.hypot(field.x - x, field.y - y)
    return math.hypot(field.x, field.y), path, agent.diagnostics


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_rotation_a_little_off_from_the_start_relocks_soon(seed):
    # lab day -> night seed 10: the first estimates 25 deg off in rotation (2 rad in the home
    # vector), the correct ones outliers of the tracker until (25 of them) it had driven on
    # towards a table
    final, path, diag = _fault_episode(seed, math.radians(25.0), 2.0, 0.2)
    assert final < 0.08 and diag["relocks"] >= 1
    _, slow_path, _ = _fault_episode(seed, math.radians(25.0), 2.0, 0.2, relock_small=25)
    assert path < slow_path - 0.1


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_with_a_flat_image_distance_home_is_where_the_home_vectors_turned(seed):
    # lab day -> night seed 1: d_min did not rise past home, the robot drove on 1.1 m
    def run(**params) -> float:
        rng = np.random.default_rng(seed)
        a = rng.uniform(-math.pi, math.pi)
        field = _FlatDistanceField((1.2 * math.cos(a), 1.2 * math.sin(a), rng.uniform(-math.pi, math.pi)),
                                   seed)
        agent = MinWarpingHomingAgent(MinWarpingHomingParams(side_search=False, **params), estimator=field)
        _drive(agent, field)
        return math.hypot(field.x, field.y)

    assert run() < 0.15
    assert run(pass_m=5.0) > 0.3


class _SpinScript:
    """A robot whose home vector starts 1.5 rad to the left (it turns on the spot first) and
    whose first ``mirrored`` rotation estimates are off by pi (a mirrored minimum locks the
    tracker), the rest right: the turn commanded since is in every one of them (rad)."""

    def __init__(self, mirrored: int) -> None:
        self.mirrored, self.steps, self.turned = mirrored, 0, 0.0

    def estimate(self, snapshot, current) -> tuple[float, float, float]:
        self.steps += 1
        mirror = math.pi if self.steps <= self.mirrored else 0.0
        return 0.6, wrap_angle(1.5 - self.turned), wrap_angle(self.turned + mirror)

    def reset(self) -> None:
        pass


def test_a_relock_counts_the_outliers_offsets_not_their_raw_values():
    # robotics-lab-ii seed 18: the right rotation came back during a turn of the side search;
    # the raw estimates spread by the turn (1.5 rad here), their offsets from the tracked
    # rotation do not: it relocks after relock = 25 of them, not 25 after the turn
    script = _SpinScript(mirrored=1)
    agent = MinWarpingHomingAgent(estimator=script)
    obs = {"snapshot": None, "current": None}
    agent.reset(obs, {})
    for _ in range(27):
        seen = script.turned  # what the estimate of this step saw
        action = agent.act(obs, {})
        script.turned += float(action[1]) * 2.0 * 0.1
    assert agent.diagnostics["relocks"] >= 1
    assert abs(wrap_angle(agent.diagnostics["psi"] - seen)) < 0.1


def test_grid_min_near_takes_the_psi_window_only():
    grid = np.full((4, 8), 5.0)
    grid[1, 0] = 1.0  # psi 0
    grid[2, 4] = 0.5  # psi pi
    grid[3, 7] = 2.0  # psi -pi / 4
    assert grid_min_near(grid, 0.0, math.radians(20)) == 1.0
    assert grid_min_near(grid, -math.pi, math.radians(20)) == 0.5
    assert grid_min_near(grid, 0.0, math.radians(50)) == 1.0
    assert grid_min_near(grid, -math.pi / 4, math.radians(20)) == 2.0


def test_mirror_check_parameter():
    assert make_agent("minwarping").estimator.mirror_ratio == 1.2  # the default
    agent = make_agent("minwarping", params={"mirror_ratio": None})
    assert agent.estimator.mirror_ratio is None and agent.estimator.unfiltered is None
    with pytest.raises(ValueError, match=r"mirror_ratio: expected a number > 1"):
        make_agent("minwarping", params={"mirror_ratio": 1.0})
    assert make_agent("minwarping").estimator.mirror_gate == 1.2
    assert make_agent("minwarping", params={"mirror_gate": None}).estimator.mirror_gate is None
    with pytest.raises(ValueError, match=r"mirror_gate: expected a number > 1"):
        make_agent("minwarping", params={"mirror_gate": 0.9})


@pytest.mark.slow
def test_the_mirror_check_takes_the_unfiltered_rotation_only_where_it_rules_the_mirror_out():
    # robotics-lab-ii start views (draft bake): seeds 15 and 18, the edge-filtered search takes
    # the mirrored rotation (about pi off); seeds 0-2 it is right and the check keeps it.
    from sim.envs.config import HomingConfig
    from sim.envs.homing import HomingEnv

    env = HomingEnv(HomingConfig().replace(scene="robotics-lab-ii"), render_mode=None)
    plain = MinWarpingEstimator(MinWarpingHomingParams().minwarping)
    checked = MinWarpingEstimator(MinWarpingHomingParams().minwarping, mirror_ratio=1.2)
    gated = MinWarpingEstimator(MinWarpingHomingParams().minwarping, mirror_ratio=1.2, mirror_gate=1.2)
    try:
        for seed, mirrored in [(15, True), (18, True), (0, False), (1, False), (2, False)]:
            obs, info = env.reset(seed=seed)
            true_psi = wrap_angle(info["pose"][2] - info["home_pose"][2])
            before = checked.mirrored
            d0, _, psi0 = plain.estimate(obs["snapshot"], obs["current"])
            d1, h1, psi1 = checked.estimate(obs["snapshot"], obs["current"])
            assert (abs(wrap_angle(psi0 - true_psi)) > math.radians(150)) == mirrored, seed
            assert abs(wrap_angle(psi1 - true_psi)) < math.radians(10), seed
            assert checked.mirrored - before == int(mirrored), seed
            if not mirrored:
                assert d1 == d0
            # the gate: a mirrored estimate leaves the mirror open in its own grid, so the check
            # runs there, and the gated estimator gives the checked one's estimate
            ran = gated.checked
            assert gated.estimate(obs["snapshot"], obs["current"]) == (d1, h1, psi1), seed
            if mirrored:
                assert gated.checked == ran + 1, seed
        assert gated.checked < checked.checked  # some start views skip the second search
    finally:
        env.close()
