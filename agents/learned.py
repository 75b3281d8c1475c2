"""Trained models in the loop: the hybrid homing agents and the loader of every learned agent.

Checkpoints are the run folders (or ``.pt`` files) that ``panonav train hybrid`` / ``panonav train
retrieval`` write. They load through the evaluation plug-ins of
:mod:`vpr.learning.hybrid.evaluation` (:func:`load_learned_method` builds the registered method
``hybrid-mw``, ``hybrid-vc`` or ``cosplace`` with :func:`vpr.evaluation.methods.build_method`),
i.e. the same code, checks and error messages as ``panonav evaluate``: a missing checkpoint, one of
another kind (a compass run for ``hybrid-mw``, a retrieval run for a hybrid agent) or one trained
on another panorama format is one ``ValueError`` / ``FileNotFoundError`` naming the file and what
was expected.

Homing agents (``panonav homing run --agent hybrid-mw|hybrid-vc --checkpoint RUN_DIR``):

- ``hybrid-mw``: the MinWarping homing controller (:class:`agents.homing.MinWarpingHomingAgent`:
  line approach, minimum search, back-up) with the estimates of the hybrid MinWarping model (CNN
  outputs of snapshot and current view, MinWarping with the symmetric search), via
  :class:`HybridEstimator`.
- ``hybrid-vc``: the Visual Compass gives the rotation ``psi`` and the image distance ``d_min``,
  but no bearing. :class:`CompassDescentAgent` descends ``d_min``: it integrates its own commands
  into a position in the snapshot's frame (the compass keeps that frame), fits a plane
  ``d ~ a + g . p`` to the last ``window`` (position, distance) samples by least squares, and
  steers along ``-g`` while weaving (a sinusoidal heading offset, so that the samples span both
  directions and the fit is determined). When ``d_min`` has not improved for ``patience`` steps
  it drives back to where it was lowest and stops. Units: radians, metres, seconds.

Localization agents for the retrieval network and the hybrid models are
:class:`agents.localization.LocalizationAgent` with a ``checkpoint``; they load through
:func:`load_learned_method` too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.homing import STOP, DriveParams, HomingAgent, MinWarpingHomingAgent, MinWarpingHomingParams, steer
from vpr.data.angles import wrap_angle
from vpr.data.config import from_dict, param

__all__ = ["LEARNED_KINDS", "load_learned_method", "HybridEstimator", "CompassDescentParams",
           "CompassDescentAgent", "make_hybrid_agent"]

#: evaluation plug-in kinds an agent can load (``panonav train hybrid`` / ``train retrieval`` runs)
LEARNED_KINDS = ("hybrid-mw", "hybrid-vc", "cosplace")
DESCENT_PHASES = ("descend", "return", "stop")


def load_learned_method(kind: str, checkpoint: str | Path | None, fmt: str = "pano288",
                        **params: Any) -> Any:
    """The evaluation method ``kind`` of ``checkpoint`` for panoramas of the format ``fmt``.

    Args:
        kind: one of :data:`LEARNED_KINDS`.
        checkpoint: a training run folder or checkpoint file (required).
        fmt: the panorama format name of the images the agent will see (the env's ``format``).
        params: further plug-in parameters (e.g. ``symmetric=True``, ``device="cuda"``).

    Returns:
        the plug-in's :class:`vpr.evaluation.methods.EvalMethod` (``distances``; ``estimate`` for
        the hybrids).

    Raises:
        ValueError: no checkpoint given, an unknown kind, or what the plug-in rejects (a
            checkpoint of another kind or format, unreadable weights).
        FileNotFoundError: nothing at ``checkpoint``.
    """
    if kind not in LEARNED_KINDS:
        raise ValueError(f"unknown learned model kind {kind!r}; valid: {', '.join(LEARNED_KINDS)}")
    if checkpoint is None or not str(checkpoint):
        what = "panonav train retrieval" if kind == "cosplace" else "panonav train hybrid"
        raise ValueError(f"agent {kind!r} needs --checkpoint RUN_DIR (a `{what}` run folder or .pt file)")
    from vpr.data.formats import get_format
    from vpr.evaluation.config import MethodConfig
    from vpr.evaluation.methods import build_method

    return build_method(MethodConfig(kind, kind, {"run": str(checkpoint), **params}), get_format(fmt))


class HybridEstimator:
    """:class:`agents.homing.PoseEstimator` of a hybrid evaluation method (``hybrid-mw`` or
    ``hybrid-vc``): ``(d_min, home_vector, psi)``; the home vector ``alpha + pi - psi`` is NaN for the
    compass (no bearing). ``reset`` drops the cached CNN outputs of the last episode.

    The CNN runs on one torch thread (restored afterwards): one image per step is far too small
    for intra-op parallelism, and on a shared machine extra threads made it ~100x slower (measured:
    0.5 ms on one thread, 80-100 ms on two busy cores)."""

    def __init__(self, method: Any) -> None:
        self.method = method

    def estimate(self, snapshot: np.ndarray, current: np.ndarray) -> tuple[float, float, float]:
        import torch

        threads = torch.get_num_threads()
        torch.set_num_threads(1)
        try:
            e = self.method.estimate(snapshot, current)
        finally:
            torch.set_num_threads(threads)
        home = wrap_angle(e.alpha + math.pi - e.psi) if math.isfinite(e.alpha) else math.nan
        return float(e.distance), float(home), float(e.psi)

    def reset(self) -> None:
        self.method.clear_cache()


@dataclass(frozen=True)
class CompassDescentParams(DriveParams):
    """Parameters of :class:`CompassDescentAgent` (angles rad, distances m, speeds as fractions of
    ``v_max``).

    Attributes:
        (the drive fields of :class:`agents.homing.DriveParams`: ``approach`` is the speed on the
        way back to the lowest distance)
        speed: forward speed while descending.
        window: (position, distance) samples of the plane fit.
        min_samples: samples before the first fit.
        spread_m: the fit is used only when the samples' positions spread at least this much (the
            square root of the smaller eigenvalue of their covariance) in both directions.
        gain: weight of a new descent direction in the filtered one (0-1).
        weave, weave_period: amplitude (rad) and period (steps) of the heading offset.
        improve: relative decrease of the smoothed distance that counts as an improvement.
        patience: steps without an improvement before it returns to the lowest point.
        arrive_m: the return ends this near the lowest point.
        max_return_steps: the return ends after this many steps anyway.
    """

    speed: float = param(0.6, gt=0, le=1)
    window: int = param(20, ge=3)
    min_samples: int = param(8, ge=3)
    spread_m: float = param(0.006, ge=0)
    gain: float = param(0.5, gt=0, le=1)
    weave: float = param(math.radians(60.0), ge=0)
    weave_period: int = param(16, ge=2)
    improve: float = param(0.02, ge=0)
    patience: int = param(60, ge=1)
    arrive_m: float = param(0.03, gt=0)
    max_return_steps: int = param(80, ge=1)


class CompassDescentAgent(HomingAgent):
    """Homing by descent of a compass's image distance (see the module docstring).

    Args:
        estimator: an :class:`agents.homing.PoseEstimator` giving ``d_min`` and ``psi`` (the home
            vector is not used), e.g. :class:`HybridEstimator` of a ``hybrid-vc`` model.
        params: :class:`CompassDescentParams` (default: the defaults).
        name: the agent's name in reports.
    """

    name = "hybrid-vc"

    def __init__(self, estimator: Any, params: CompassDescentParams | None = None,
                 name: str | None = None) -> None:
        super().__init__()
        self.estimator = estimator
        self.params = params or CompassDescentParams()
        if name is not None:
            self.name = name
        self._reset_state()

    def _reset_state(self) -> None:
        self._p = np.zeros(2)  # odometry position in the snapshot's frame (m), from the commands
        self._pos: list[np.ndarray] = []
        self._dist: list[float] = []
        self._theta: float | None = None  # filtered descent direction in the snapshot frame
        self._d_low, self._p_low, self._since_low = math.inf, np.zeros(2), 0
        self._d_ref = math.inf  # the distance the last improvement reached
        self._t, self._return_steps, self._phase = 0, 0, "descend"

    def reset(self, obs: dict[str, np.ndarray], info: dict[str, Any]) -> None:
        super().reset(obs, info)
        self.estimator.reset()
        self._reset_state()

    def _descent_direction(self) -> tuple[float | None, float]:
        """Direction of ``-g`` of the plane fit (snapshot frame; None if undetermined) and ``|g|``."""
        p = self.params
        if len(self._dist) < p.min_samples:
            return None, math.nan
        x = np.asarray(self._pos)
        x = x - x.mean(0)
        if math.sqrt(max(float(np.linalg.eigvalsh(x.T @ x / len(x))[0]), 0.0)) < p.spread_m:
            return None, math.nan
        d = np.asarray(self._dist)
        g = np.linalg.lstsq(x, d - d.mean(), rcond=None)[0]
        norm = float(np.hypot(g[0], g[1]))
        return (math.atan2(-g[1], -g[0]) if norm > 0 else None), norm

    def act(self, obs: dict[str, np.ndarray], info: dict[str, Any]) -> np.ndarray:
        p = self.params
        if self.stopped:
            return STOP.copy()
        d, _, psi = self.estimator.estimate(obs["snapshot"], obs["current"])
        self._pos.append(self._p.copy())
        self._dist.append(d)
        del self._pos[: -p.window], self._dist[: -p.window]
        d_smooth = float(np.mean(self._dist[-p.smooth:]))
        self._since_low += 1
        if d_smooth < self._d_ref * (1.0 - p.improve):  # a real improvement, not the noise
            self._d_ref, self._since_low = d_smooth, 0
        if d_smooth < self._d_low:
            self._d_low, self._p_low = d_smooth, np.mean(self._pos[-p.smooth:], axis=0)
        if self._phase == "descend" and self._since_low > p.patience:
            self._phase = "return"
        direction, grad = self._descent_direction()
        if self._theta is None:
            self._theta = psi  # drive on as it stands until the fit says otherwise
        if direction is not None:
            self._theta = wrap_angle(self._theta + p.gain * wrap_angle(direction - self._theta))
        to_low = self._p_low - self._p
        if self._phase == "return":
            self._return_steps += 1
            if float(np.hypot(*to_low)) < p.arrive_m or self._return_steps > p.max_return_steps:
                self._phase = "stop"
        self.diagnostics = {"d_min": d, "d_smooth": d_smooth, "d_low": self._d_low, "psi": psi,
                            "theta": self._theta, "gradient": grad, "odometry_x_m": float(self._p[0]),
                            "odometry_y_m": float(self._p[1]),
                            "phase": float(DESCENT_PHASES.index(self._phase))}  # fmt: skip
        if self._phase == "stop":
            self.stopped = True
            return STOP.copy()
        if self._phase == "return":
            action = steer(wrap_angle(math.atan2(to_low[1], to_low[0]) - psi), p.approach, p.turn_gain,
                           p.turn_in_place)
        else:
            offset = p.weave * math.sin(2.0 * math.pi * self._t / p.weave_period)
            action = steer(wrap_angle(self._theta + offset - psi), p.speed, p.turn_gain, p.turn_in_place)
        step = float(action[0]) * p.v_max * p.control_period
        self._p = self._p + step * np.array([math.cos(psi), math.sin(psi)])
        self._t += 1
        return action


def make_hybrid_agent(name: str, checkpoint: str | Path | None, fmt: str = "pano288",
                      control_period: float = 0.1, params: dict[str, Any] | None = None) -> HomingAgent:
    """The ``hybrid-mw`` or ``hybrid-vc`` homing agent of ``checkpoint`` (see the module docstring).

    ``params``: :class:`agents.homing.MinWarpingHomingParams` fields (``hybrid-mw``; its
    ``minwarping`` comes from the checkpoint) or :class:`CompassDescentParams` fields
    (``hybrid-vc``).
    """
    params = dict(params or {})
    values = {"control_period": control_period, **params}
    if name == "hybrid-mw":
        if "minwarping" in params:
            raise ValueError("agent params: 'minwarping' is not a parameter of the hybrid-mw agent (its "
                             "MinWarping comes from the checkpoint)")
        prm = from_dict(MinWarpingHomingParams, values, source="agent params")
        method = load_learned_method(name, checkpoint, fmt, symmetric=True)
        return MinWarpingHomingAgent(prm, HybridEstimator(method), name=name, fmt=fmt)
    if name == "hybrid-vc":
        prm = from_dict(CompassDescentParams, values, source="agent params")
        return CompassDescentAgent(HybridEstimator(load_learned_method(name, checkpoint, fmt)), prm, name)
    raise ValueError(f"unknown hybrid agent {name!r}; valid: hybrid-mw, hybrid-vc")
