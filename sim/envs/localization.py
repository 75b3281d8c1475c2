"""``panonav/Localization-v0``: say which map node the robot is at, or "none".

The map is a grid of panoramas (spacing ``map_spacing``, all with heading ``map_yaw_deg``) over
``map_area`` (default: the scene's capture area), rendered under variant A when the env is made.
The robot drives by itself under variant B along random waypoints with a clear straight path (at
``drive_speed``) over the map area widened by ``roam_margin``, so it is sometimes far from every
node.

- Observation: ``{"current": panorama, "map": [n_nodes, *panorama shape]}`` (uint8; the map is
  the same every step).
- Action: ``Discrete(n_nodes + 1)``: a node index, or ``n_nodes`` for "none".
- Ground truth: the nearest node if it is within ``positive_radius`` (default
  ``map_spacing / sqrt(2)``), else "none".
- Reward: ``reward_correct`` for the correct node (or "none" when no node is correct),
  ``reward_wrong`` for a wrong node, ``reward_abstain`` for "none" when a node was correct.
- ``info``: ``pose``, ``true_node`` (index or ``n_nodes``), ``nearest_node``,
  ``nearest_distance`` (m), ``reported_node``, ``reported_distance`` (m from the robot to the
  reported node, NaN for "none"), ``correct``, ``step``, ``collision``.
- Termination on a collision of the autonomous drive (rare); truncation after ``max_steps``.
- ``render_mode="rgb_array"``: top-down view with the map nodes (the reported one ringed), the
  trajectory and the robot, beside the current panorama and the reported node's image.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from gymnasium import spaces

from sim.envs.config import LocalizationConfig
from sim.envs.world_env import WorldEnv, overrides
from vpr.data.angles import wrap_angle

__all__ = ["LocalizationEnv", "grid_nodes"]

_WAYPOINT_TRIES = 200


def grid_nodes(area: tuple[float, float, float, float], spacing: float) -> np.ndarray:
    """float64 ``[n, 2]`` grid points (m) covering ``area`` at ``spacing``, centred in it."""
    x0, x1, y0, y1 = area
    nx, ny = int(math.floor((x1 - x0) / spacing)) + 1, int(math.floor((y1 - y0) / spacing)) + 1
    ox, oy = x0 + (x1 - x0 - (nx - 1) * spacing) / 2, y0 + (y1 - y0 - (ny - 1) * spacing) / 2
    gx, gy = np.meshgrid(ox + spacing * np.arange(nx), oy + spacing * np.arange(ny), indexing="xy")
    return np.stack([gx.ravel(), gy.ravel()], axis=1)


class LocalizationEnv(WorldEnv):
    """Visual localization against a grid map (see the module docstring).

    Args:
        config: the parameters (default :class:`LocalizationConfig`).
        render_mode: ``None`` or ``"rgb_array"``.
        scene ... reward_abstain: :class:`LocalizationConfig` fields replacing those of ``config``;
            None keeps the value of ``config`` (or the default).
        hardware: a :class:`sim.hil.env_backend.HardwareBackend` (camera + PTU) instead of the
            simulated robot world; None = simulation.

    Raises:
        ValueError: an unknown scene, variant or parameter, or a map area without free nodes.
    """

    config_class = LocalizationConfig
    reference_variant_field = "map_variant"

    def __init__(
        self,
        config: LocalizationConfig | None = None,
        render_mode: str | None = None,
        *,
        scene: str | None = None,
        scene_seed: int | None = None,
        format: str | None = None,  # noqa: A002  (the config field's name)
        face_size: int | None = None,
        control_period: float | None = None,
        max_steps: int | None = None,
        photometric: str | None = None,
        map_variant: str | None = None,
        current_variant: str | None = None,
        map_area: tuple[float, float, float, float] | None = None,
        map_spacing: float | None = None,
        map_yaw_deg: float | None = None,
        positive_radius: float | None = None,
        drive_speed: float | None = None,
        roam_margin: float | None = None,
        reward_correct: float | None = None,
        reward_wrong: float | None = None,
        reward_abstain: float | None = None,
        hardware: Any = None,
    ) -> None:
        super().__init__(config, render_mode, overrides(locals()), hardware=hardware)

    def _setup(self) -> None:
        cfg, world = self.config, self.world
        sc = world.scene
        area = cfg.map_area or tuple(sc.spec.data.get("capture_area") or sc.extent)
        nodes = grid_nodes(area, cfg.map_spacing)
        nodes = nodes[[world.is_free(x, y) for x, y in nodes]]
        if len(nodes) == 0:
            raise ValueError(
                f"map_area {area}: no free map node at spacing {cfg.map_spacing} m in scene {sc.name!r}"
            )
        self.nodes = nodes
        self.n_nodes = len(nodes)
        m, (ex0, ex1, ey0, ey1) = cfg.roam_margin, sc.extent
        self.roam_area = (
            max(ex0, area[0] - m),
            min(ex1, area[1] + m),
            max(ey0, area[2] - m),
            min(ey1, area[3] + m),
        )
        from vpr.data.formats import get_format

        self._map: np.ndarray | None = None  # rendered on first use (no GL context before)
        shape = get_format(cfg.format).shape
        self.observation_space = spaces.Dict(
            {
                "current": spaces.Box(0, 255, shape, dtype=np.uint8),
                "map": spaces.Box(0, 255, (self.n_nodes, *shape), dtype=np.uint8),
            }
        )
        self.action_space = spaces.Discrete(self.n_nodes + 1)
        self.none_action = self.n_nodes
        self._trajectory: list[tuple[float, float, float]] = []
        self._current: np.ndarray | None = None
        self._waypoint = np.zeros(2)
        self._step = 0
        self._reported = self.n_nodes

    @property
    def map_images(self) -> np.ndarray:
        """uint8 ``[n_nodes, *shape]`` map panoramas under the map variant (read-only)."""
        if self._map is None:
            yaw = wrap_angle(math.radians(self.config.map_yaw_deg))
            self._map = self.world.render_at([(x, y, yaw) for x, y in self.nodes])
            self._map.setflags(write=False)
        return self._map

    # ------------------------------------------------------------------ driving
    def _new_waypoint(self) -> None:
        x0, x1, y0, y1 = self.roam_area
        here = self.world.pose()[:2]
        for _ in range(_WAYPOINT_TRIES):
            p = self.np_random.uniform((x0, y0), (x1, y1))
            if (
                math.dist(p, here) > 0.5
                and self.world.is_free(p[0], p[1], 0.05)
                and self.world.segment_free(here, p)
            ):
                self._waypoint = p
                return
        self._waypoint = self.nodes[int(self.np_random.integers(self.n_nodes))].copy()

    def _drive(self) -> None:
        pose = self.world.pose()
        dx, dy = self._waypoint[0] - pose[0], self._waypoint[1] - pose[1]
        if math.hypot(dx, dy) < 0.1:
            self._new_waypoint()
            dx, dy = self._waypoint[0] - pose[0], self._waypoint[1] - pose[1]
        p = self.world.robot.params
        h = wrap_angle(math.atan2(dy, dx) - pose[2])
        v = 0.0 if abs(h) > math.radians(45) else self.config.drive_speed * math.cos(h)
        self.world.step(v, float(np.clip(2.0 * h, -p.omega_max, p.omega_max)), self.config.control_period)

    # ------------------------------------------------------------------ api
    def _truth(self, pose: np.ndarray) -> tuple[int, int, float]:
        d = np.hypot(self.nodes[:, 0] - pose[0], self.nodes[:, 1] - pose[1])
        k = int(np.argmin(d))
        true = k if d[k] <= self.config.positive_radius_m else self.n_nodes
        return true, k, float(d[k])

    def _get_obs(self) -> dict[str, np.ndarray]:
        assert self._current is not None
        return {"current": self._current.copy(), "map": self.map_images.copy()}

    def _get_info(self, reported: int, correct: bool, collision: bool) -> dict[str, Any]:
        pose = self.world.pose()
        true, near, near_d = self._truth(pose)
        rd = math.nan if reported == self.n_nodes else float(math.dist(pose[:2], self.nodes[reported]))
        return {
            "pose": pose,
            "true_node": true,
            "nearest_node": near,
            "nearest_distance": near_d,
            "reported_node": int(reported),
            "reported_distance": rd,
            "correct": bool(correct),
            "collision": bool(collision),
            "step": self._step,
        }

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start at a random free pose in the room and drive from there."""
        super().reset(seed=seed)
        self._check_options(options)
        _ = self.map_images  # render them first: render_at resets the simulation state
        x0, x1, y0, y1 = self.roam_area
        for _ in range(10 * _WAYPOINT_TRIES):
            x, y = self.np_random.uniform((x0, y0), (x1, y1))
            if self.world.is_free(x, y, 0.05):
                break
        else:  # pragma: no cover - every scene has free floor
            x, y = self.nodes[0]
        self.world.reset(float(x), float(y), float(self.np_random.uniform(-math.pi, math.pi)),
                         noise_seed=int(self.np_random.integers(2**62)))
        self._new_waypoint()
        self._step = 0
        self._reported = self.n_nodes
        self._trajectory = [tuple(self.world.pose())]
        self._current = self.world.render()
        return self._get_obs(), self._get_info(self.n_nodes, False, False)

    def step(self, action: Any):
        """Report node ``action`` for the current view, then drive one control period."""
        a = np.asarray(action)
        if (
            a.shape not in ((), (1,))
            or not np.issubdtype(a.dtype, np.integer)
            or not 0 <= int(a.reshape(-1)[0]) <= self.n_nodes
        ):
            raise ValueError(
                f"action must be one integer in [0, {self.n_nodes}] (a map node, {self.n_nodes} = "
                f"none), got {action!r}"
            )
        if self._current is None:
            raise RuntimeError("call reset() before step()")
        reported = int(a.reshape(-1)[0])
        cfg = self.config
        true, _, _ = self._truth(self.world.pose())
        correct = reported == true
        if correct:
            reward = cfg.reward_correct
        elif reported == self.n_nodes:
            reward = cfg.reward_abstain
        else:
            reward = cfg.reward_wrong
        info = self._get_info(reported, correct, False)  # judged at the pose of the observation
        self._reported = reported
        self._drive()
        self._step += 1
        info["step"] = self._step
        collision = self.world.in_collision()
        info["collision"] = collision
        self._trajectory.append(tuple(self.world.pose()))
        self._current = self.world.render()
        truncated = bool(not collision and self._step >= cfg.max_steps)
        return self._get_obs(), float(reward), bool(collision), truncated, info

    def render(self) -> np.ndarray | None:
        """``rgb_array``: uint8 ``[H, W, 3]`` top-down view beside the panoramas (None otherwise)."""
        if self.render_mode != "rgb_array":
            return None
        current = self._current if self._current is not None else np.zeros_like(self.map_images[0])
        panos = [("current", current)]
        hl: tuple[int, ...] = ()
        if self._reported < self.n_nodes:
            panos.append((f"reported node {self._reported}", self.map_images[self._reported]))
            hl = (self._reported,)
        pose = self._trajectory[-1] if self._trajectory else None
        return self._top_down_view().draw(
            panos,
            text=f"step {self._step}",
            pose=pose,
            trajectory=self._trajectory,
            nodes=self.nodes,
            highlight=hl,
        )
