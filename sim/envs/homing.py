"""``panonav/Homing-v0``: drive the robot back to the place where a snapshot panorama was taken.

The robot starts at a random free pose between ``start_radius[0]`` and ``start_radius[1]`` metres
from home (uniform distance and direction, uniform heading, with a clear straight path home by
default). The snapshot was rendered at home under variant A, the current views come from variant B
(:class:`~sim.envs.config.HomingConfig`).

- Observation: ``{"current": panorama, "snapshot": panorama}``, uint8 Boxes of the format's shape
  (``pano288``: ``[48, 288]``).
- Action: ``Box([-1, -1], [1, 1])`` = (forward speed, turn rate), scaled to the robot's limits
  (``v_max`` 0.3 m/s, ``omega_max`` 2 rad/s), held for ``control_period`` seconds of MuJoCo
  physics (2 ms steps); one panorama is rendered per env step.
- Reward: ``progress_weight * (previous distance - distance)`` (m) ``- time_penalty``, plus
  ``success_bonus`` on success and minus ``collision_penalty`` on a collision; the terms are in
  ``info`` (``reward_progress``, ``reward_time``, ``reward_success``, ``reward_collision``).
- Termination: success (within ``success_radius`` of home and stopped), a collision with a wall or
  furniture, or (``terminate_on_stop``) stopping anywhere else. Truncation after ``max_steps``.
- ``info``: ``pose`` (x, y, yaw), ``home_pose``, ``distance`` (m), ``heading_error`` (rad: the
  direction home in the robot frame, 0 = straight ahead, CCW positive), ``yaw_error`` (yaw - home
  yaw), ``tilt`` (true ``(tilt_x, tilt_y)``, rad), ``up`` and ``snapshot_up`` (the robot's
  accelerometer: world up in its body frame, float64 ``[3]``, now and when the snapshot was taken;
  ``snapshot_up`` is absent for a hardware map image), ``wheel_travel`` (the wheel encoders: the
  distance each wheel has rolled since the reset, ``(left, right)`` float64 ``[2]``, m; absent on
  hardware; a wheel stalled against an obstacle stops counting), ``speed``, ``path_length``,
  ``start_distance``, ``success``, ``collision``, ``stopped``, ``step`` and the reward terms.
- ``render_mode="rgb_array"``: :class:`~sim.envs.topdown.TopDownView` of the room with the
  trajectory, home and robot, beside the current panorama and the snapshot.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sim.envs.config import HomingConfig
from sim.envs.world_env import WorldEnv, overrides
from sim.robot.rotations import up_in_body
from vpr.data.angles import wrap_angle

__all__ = ["HomingEnv"]

_FEASIBILITY_TRIES = 4000
_RESET_TRIES = 20000


class HomingEnv(WorldEnv):
    """Visual homing with panoramic images (see the module docstring).

    Args:
        config: the parameters (default :class:`HomingConfig`).
        render_mode: ``None`` or ``"rgb_array"``.
        scene ... collision_penalty: :class:`HomingConfig` fields replacing those of ``config``
            (``gym.make("panonav/Homing-v0", scene="office", current_variant="night")``); None
            keeps the value of ``config`` (or the default).
        hardware: a :class:`sim.hil.env_backend.HardwareBackend` (camera + PTU) instead of the
            simulated robot world; None = simulation.

    Raises:
        ValueError: an unknown scene, variant or parameter; a home pose inside furniture; a
            start radius for which no free start pose exists.
    """

    config_class = HomingConfig
    reference_variant_field = "snapshot_variant"
    reset_options = ("start_pose",)

    def __init__(
        self,
        config: HomingConfig | None = None,
        render_mode: str | None = None,
        *,
        scene: str | None = None,
        scene_seed: int | None = None,
        format: str | None = None,  # noqa: A002  (the config field's name)
        face_size: int | None = None,
        control_period: float | None = None,
        max_steps: int | None = None,
        photometric: str | None = None,
        snapshot_variant: str | None = None,
        current_variant: str | None = None,
        home_pose: tuple[float, float, float] | None = None,
        start_radius: tuple[float, float] | None = None,
        start_clearance: float | None = None,
        line_of_sight: bool | None = None,
        success_radius: float | None = None,
        stop_action: float | None = None,
        stop_speed: float | None = None,
        terminate_on_stop: bool | None = None,
        progress_weight: float | None = None,
        time_penalty: float | None = None,
        success_bonus: float | None = None,
        collision_penalty: float | None = None,
        hardware: Any = None,
    ) -> None:
        super().__init__(config, render_mode, overrides(locals()), hardware=hardware)

    def _setup(self) -> None:
        cfg, world = self.config, self.world
        sc = world.scene
        hx, hy, hyaw_deg = cfg.home_pose if cfg.home_pose is not None else sc.default_pose
        self.home = np.array([hx, hy, wrap_angle(math.radians(hyaw_deg))], dtype=np.float64)
        if not world.is_free(hx, hy):
            raise ValueError(
                f"home_pose ({hx:.3f}, {hy:.3f}) m: the robot (radius {world.robot_radius} m) "
                f"does not fit there in scene {sc.name!r} (walls or furniture)"
            )
        from vpr.data.formats import get_format

        self._snapshot: np.ndarray | None = None  # rendered on first use (no GL context before)
        self._snapshot_up: np.ndarray | None = None
        shape = get_format(cfg.format).shape
        img = spaces.Box(0, 255, shape, dtype=np.uint8)
        self.observation_space = spaces.Dict({"current": img, "snapshot": img})
        self.action_space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
        rng = np.random.default_rng(0)
        if not any(self._start_candidate(rng) is not None for _ in range(_FEASIBILITY_TRIES)):
            lo, hi = cfg.start_radius
            raise ValueError(
                f"start_radius ({lo}, {hi}) m: no free start pose (clearance {cfg.start_clearance} m"
                f"{', clear path home' if cfg.line_of_sight else ''}) within that distance of "
                f"home ({hx:.2f}, {hy:.2f}) in scene {sc.name!r} (floor "
                f"{sc.extent[1] - sc.extent[0]:.1f} x {sc.extent[3] - sc.extent[2]:.1f} m)"
            )
        self._trajectory: list[tuple[float, float, float]] = []
        self._warned_clip = False
        self._current: np.ndarray | None = None
        self._state: dict[str, Any] = {}

    @property
    def snapshot(self) -> np.ndarray:
        """The home panorama under the snapshot variant (read-only uint8 array)."""
        if self._snapshot is None:
            self._snapshot = self.world.render_at([tuple(self.home)])[0]
            self._snapshot.setflags(write=False)
            ups = getattr(self.world, "reference_up", None)  # a hardware map image has none
            self._snapshot_up = None if ups is None else np.array(ups[0], dtype=np.float64)
        return self._snapshot

    # ------------------------------------------------------------------ episode
    def _start_candidate(self, rng: np.random.Generator) -> tuple[float, float, float] | None:
        cfg = self.config
        lo, hi = cfg.start_radius
        r, a = rng.uniform(lo, hi), rng.uniform(-math.pi, math.pi)
        x, y = self.home[0] + r * math.cos(a), self.home[1] + r * math.sin(a)
        yaw = float(rng.uniform(-math.pi, math.pi))
        if not self.world.is_free(x, y, cfg.start_clearance):
            return None
        if cfg.line_of_sight and not self.world.segment_free((x, y), self.home[:2]):
            return None
        return float(x), float(y), yaw

    def _get_obs(self) -> dict[str, np.ndarray]:
        assert self._current is not None
        return {"current": self._current.copy(), "snapshot": self.snapshot.copy()}

    def _get_info(self, **terms: float) -> dict[str, Any]:
        s = self._state
        pose = self.world.pose()
        dx, dy = self.home[0] - pose[0], self.home[1] - pose[1]
        info: dict[str, Any] = {
            "pose": pose,
            "home_pose": self.home.copy(),
            "distance": float(math.hypot(dx, dy)),
            "heading_error": wrap_angle(math.atan2(dy, dx) - pose[2]),
            "yaw_error": wrap_angle(pose[2] - self.home[2]),
            "tilt": np.array(self.world.robot.tilt(), dtype=np.float64),
            "up": up_in_body(float(pose[2]), *self.world.robot.tilt()),
            "speed": self.world.speed(),
            "path_length": s["path_length"],
            "start_distance": s["start_distance"],
            "success": s["success"],
            "collision": s["collision"],
            "stopped": s["stopped"],
            "step": s["step"],
        }
        if self._snapshot_up is not None:
            info["snapshot_up"] = self._snapshot_up.copy()
        encoders = getattr(self.world, "wheel_travel", None)  # a hardware world has none
        if encoders is not None:
            info["wheel_travel"] = encoders()
        for key in ("reward_progress", "reward_time", "reward_success", "reward_collision"):
            info[key] = float(terms.get(key, 0.0))
        return info

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start a new episode at a random start pose (``options={"start_pose": (x, y, yaw)}``
        places the robot there instead; yaw in radians)."""
        super().reset(seed=seed)
        start = self._check_options(options).get("start_pose")
        if start is not None:
            x, y, yaw = (float(v) for v in start)
            if not self.world.is_free(x, y):
                raise ValueError(f"options['start_pose'] ({x:.3f}, {y:.3f}): the robot does not fit there")
            start = (x, y, yaw)
        for _ in range(_RESET_TRIES):
            if start is not None:
                break
            start = self._start_candidate(self.np_random)
        if start is None:
            raise RuntimeError("no free start pose found; try a wider start_radius")
        _ = self.snapshot  # render it first: render_at resets the simulation state
        self.world.reset(*start, noise_seed=int(self.np_random.integers(2**62)))
        pose = self.world.pose()
        dist = float(math.hypot(self.home[0] - pose[0], self.home[1] - pose[1]))
        self._state = {
            "path_length": 0.0,
            "start_distance": dist,
            "distance": dist,
            "success": False,
            "collision": False,
            "stopped": False,
            "step": 0,
        }
        self._trajectory = [tuple(pose)]
        self._current = self.world.render()
        return self._get_obs(), self._get_info()

    def step(self, action: Any):
        """Drive one control period with ``action = (forward speed, turn rate)`` in ``[-1, 1]``
        (fractions of ``v_max`` / ``omega_max``). An action outside the Box is clipped to it, with a
        one-time gymnasium warning and ``info["action_clipped"] = True``; a wrong shape or a
        non-finite value raises ``ValueError``."""
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (2,):
            raise ValueError(
                f"action must have shape (2,) = (forward speed, turn rate) in [-1, 1], got shape {a.shape}"
            )
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {action!r}")
        if not self._state:
            raise RuntimeError("call reset() before step()")
        clipped = bool(np.any(np.abs(a) > 1.0))
        if clipped and not self._warned_clip:
            # the documented behaviour (gymnasium leaves it to the env): clip to the Box, say so once
            gym.logger.warn(f"HomingEnv.step: action {a.tolist()} outside the action space [-1, 1]^2; "
                            "clipped (info['action_clipped'] is True for such steps)")
            self._warned_clip = True
        a = np.clip(a, -1.0, 1.0)
        cfg, world, s = self.config, self.world, self._state
        p = world.robot.params
        before = world.pose()
        world.step(float(a[0]) * p.v_max, float(a[1]) * p.omega_max, cfg.control_period)
        pose = world.pose()
        s["step"] += 1
        s["path_length"] += float(math.hypot(pose[0] - before[0], pose[1] - before[1]))
        self._trajectory.append(tuple(pose))
        dist = float(math.hypot(self.home[0] - pose[0], self.home[1] - pose[1]))
        s["collision"] = world.in_collision()
        s["stopped"] = bool(np.max(np.abs(a)) < cfg.stop_action and world.speed() < cfg.stop_speed)
        s["success"] = s["stopped"] and dist < cfg.success_radius and not s["collision"]
        terms = {
            "reward_progress": cfg.progress_weight * (s["distance"] - dist),
            "reward_time": -cfg.time_penalty,
            "reward_success": cfg.success_bonus if s["success"] else 0.0,
            "reward_collision": -cfg.collision_penalty if s["collision"] else 0.0,
        }
        s["distance"] = dist
        terminated = bool(s["success"] or s["collision"] or (cfg.terminate_on_stop and s["stopped"]))
        truncated = bool(not terminated and s["step"] >= cfg.max_steps)
        self._current = world.render()
        info = self._get_info(**terms)
        info["action_clipped"] = clipped
        return self._get_obs(), float(sum(terms.values())), terminated, truncated, info

    # ------------------------------------------------------------------ render / close
    def render(self) -> np.ndarray | None:
        """``rgb_array``: uint8 ``[H, W, 3]`` top-down view beside the panoramas (None otherwise)."""
        if self.render_mode != "rgb_array":
            return None
        pose = self._trajectory[-1] if self._trajectory else None
        current = self._current if self._current is not None else np.zeros_like(self.snapshot)
        s = self._state
        text = (
            f"step {s.get('step', 0)}  d={s.get('distance', float('nan')):.2f} m"
            f"{'  SUCCESS' if s.get('success') else ''}{'  COLLISION' if s.get('collision') else ''}"
        )
        return self._top_down_view().draw(
            [("current", current), ("snapshot", self.snapshot)],
            text=text,
            pose=pose,
            trajectory=self._trajectory,
            home=self.home,
            goal_radius=self.config.success_radius,
        )

    @property
    def trajectory(self) -> np.ndarray:
        """float64 ``[n, 3]`` poses ``(x, y, yaw)`` of the episode so far (start included)."""
        return np.array(self._trajectory, dtype=np.float64).reshape(-1, 3)
