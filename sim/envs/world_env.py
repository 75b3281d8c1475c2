"""The common base of the panonav environments: config, render mode, robot world, top-down view.

Each environment names its config dataclass (``config_class``) and the config field holding the
variant of its reference images (``reference_variant_field``: the homing snapshot, the
localization map), implements ``_setup`` (called once the robot world exists) and spells out its
config fields as keyword arguments of its constructor (``None``: the value of ``config``).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from sim.envs.robot_world import RobotWorld

__all__ = ["WorldEnv", "overrides"]


def overrides(arguments: dict[str, Any]) -> dict[str, Any]:
    """The config-field arguments of an environment constructor (its ``locals()``)."""
    skip = ("self", "config", "render_mode", "hardware", "__class__")
    return {k: v for k, v in arguments.items() if k not in skip}


class WorldEnv(gym.Env):
    """Builds ``self.config`` (a ``config_class``: ``config`` with the non-None ``overrides``
    applied) and ``self.world`` (:class:`RobotWorld`), and frees the world if ``_setup`` fails.

    ``hardware`` (a :class:`sim.hil.env_backend.HardwareBackend`) replaces the simulated robot
    world with a camera / PTU world of the same interface (see :mod:`sim.hil.env_backend`).

    Raises:
        ValueError: ``config`` of the wrong type, an invalid config field, or a ``render_mode``
            other than None / ``"rgb_array"``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}
    config_class: type
    reference_variant_field: str

    def __init__(self, config: Any, render_mode: str | None, overrides: dict[str, Any],
                 hardware: Any = None) -> None:
        cls = self.config_class
        if config is not None and not isinstance(config, cls):
            raise ValueError(f"config must be a {cls.__name__}, got {type(config).__name__}")
        cfg = (config or cls()).replace(**{k: v for k, v in overrides.items() if v is not None})
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}"
            )
        self.config, self.render_mode = cfg, render_mode
        self.metadata = {**self.metadata, "render_fps": max(1, int(round(1.0 / cfg.control_period)))}
        self._view = None
        if hardware is not None:
            from sim.hil.env_backend import HardwareBackend

            if not isinstance(hardware, HardwareBackend):
                raise TypeError(f"hardware must be a HardwareBackend, got {type(hardware).__name__}")
            self.world = hardware.build_world(cfg.format, getattr(cfg, self.reference_variant_field))
        else:
            self.world = RobotWorld(
                cfg.scene,
                cfg.scene_seed,
                cfg.current_variant,
                getattr(cfg, self.reference_variant_field),
                cfg.format,
                cfg.face_size,
                photometric=cfg.photometric,
            )
        try:
            self._setup()
        except BaseException:
            self.world.close()
            raise

    def _setup(self) -> None:
        raise NotImplementedError

    #: the keys ``reset(options=...)`` understands (others raise ``ValueError``)
    reset_options: tuple[str, ...] = ()

    def _check_options(self, options: dict[str, Any] | None) -> dict[str, Any]:
        """``options`` of ``reset`` as a dict; ``TypeError`` if not a mapping, ``ValueError`` naming
        an unknown key and listing the valid ones (gymnasium leaves the keys to the environment)."""
        if options is None:
            return {}
        if not isinstance(options, dict):
            raise TypeError(f"reset(options=...): expected a dict or None, got {type(options).__name__}")
        unknown = [k for k in options if k not in self.reset_options]
        if unknown:
            valid = ", ".join(repr(k) for k in self.reset_options) or "none"
            raise ValueError(f"reset(options=...): unknown key {unknown[0]!r}; valid keys: {valid}")
        return options

    def _top_down_view(self) -> Any:
        """The lazily built :class:`sim.envs.topdown.TopDownView` of this scene."""
        if self._view is None:
            from sim.envs.topdown import TopDownView

            sc = self.world.scene
            self._view = TopDownView(
                sc.extent, sc.footprints, self.world.ground_geoms(), self.world.robot_radius
            )
        return self._view

    def close(self) -> None:
        """Free the renderers (idempotent)."""
        world = getattr(self, "world", None)
        if world is not None:
            world.close()
