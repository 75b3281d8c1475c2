"""Localization agent for ``panonav/Localization-v0``: nearest map image by an image distance.

:class:`LocalizationAgent` compares the current panorama with every map image and reports the best
node, or "none" (``n_nodes``) when even the best distance is above ``threshold``. The distance is
the Visual Compass or MinWarping ``d_min`` (one batched native call), or that of a trained model
loaded from a checkpoint through the evaluation plug-ins (:func:`agents.learned.load_learned_method`):
``hybrid-vc`` / ``hybrid-mw`` (``d_min`` of the holistic method on the CNN outputs; the map images'
CNN outputs are computed once and cached) and ``cosplace`` (the retrieval network's descriptor
distance ``(1 - cos) / 2``). Distances are in [0, 1];
``threshold=None`` never abstains. :func:`evaluate_localization` runs episodes and returns the
usual VPR figures (accuracy, recall of the best match, mean reported-node distance).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from vpr.holistic.compass import CompassParams
    from vpr.holistic.minwarping import MinWarpingParams

__all__ = ["LocalizationAgent", "METHODS", "evaluate_localization"]

HOLISTIC = ("compass", "minwarping")
METHODS = (*HOLISTIC, "hybrid-vc", "hybrid-mw", "cosplace")


class LocalizationAgent:
    """Best map node by an image distance (:data:`METHODS`), "none" above ``threshold``.

    Args:
        method: ``"compass"`` (fast), ``"minwarping"``, or a learned model: ``"hybrid-vc"``,
            ``"hybrid-mw"``, ``"cosplace"`` (these need ``checkpoint``).
        threshold: largest accepted distance (None = always report the best node).
        params: the holistic method's parameters (:class:`vpr.holistic.compass.CompassParams` /
            :class:`vpr.holistic.minwarping.MinWarpingParams`; None = its defaults).
        backend, threads: runtime options of the holistic method (backend name, batch threads).
        checkpoint: the learned model's training run folder or ``.pt`` file.
        fmt: the panorama format name of the env's images (the learned model must fit it).

    Raises:
        ValueError: an unknown method, a bad threshold, a learned method without a checkpoint (or
            a holistic one with one), a checkpoint of the wrong kind or format.
        FileNotFoundError: nothing at ``checkpoint``.
    """

    def __init__(
        self,
        method: str = "compass",
        threshold: float | None = None,
        params: CompassParams | MinWarpingParams | None = None,
        backend: str = "native",
        threads: int = 0,
        checkpoint: str | None = None,
        fmt: str = "pano288",
    ) -> None:
        if method not in METHODS:
            raise ValueError(f"unknown method {method!r}; valid: {', '.join(METHODS)}")
        if threshold is not None and not (isinstance(threshold, int | float) and 0 <= threshold <= 1):
            raise ValueError(f"threshold must be None or a distance in [0, 1], got {threshold!r}")
        self.method, self.threshold = method, threshold
        self._learned = method not in HOLISTIC
        if self._learned:
            from agents.learned import load_learned_method

            self._matcher = load_learned_method(method, checkpoint, fmt)
        elif checkpoint is not None:
            raise ValueError(f"method {method!r} takes no checkpoint (only {', '.join(METHODS[2:])} do)")
        elif method == "compass":
            from vpr.holistic.compass import VisualCompass

            self._matcher = VisualCompass(params, backend=backend, threads=threads)
        else:
            from vpr.holistic.minwarping import MinWarping

            self._matcher = MinWarping(params, backend=backend, threads=threads)
        self.diagnostics: dict[str, float] = {}

    def reset(self, obs: dict[str, np.ndarray], info: dict[str, Any]) -> None:
        """Start an episode (the agent keeps no state between steps)."""
        self.diagnostics = {}

    def distances(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        """float ``[n_nodes]`` distance of the current view to every map image."""
        if self._learned:
            return np.asarray(self._matcher.distances(obs["current"], obs["map"]))
        return np.asarray(self._matcher.distances(obs["current"], obs["map"], query_role="current"))

    def act(self, obs: dict[str, np.ndarray], info: dict[str, Any] | None = None) -> int:
        """The best node index, or ``n_nodes`` ("none")."""
        d = self.distances(obs)
        best = int(np.argmin(d))
        self.diagnostics = {"best": float(best), "d_min": float(d[best])}
        if self.threshold is not None and d[best] > self.threshold:
            return len(d)
        return best


def evaluate_localization(
    env: Any, agent: LocalizationAgent, episodes: int = 1, seed: int = 0
) -> dict[str, float | int]:
    """Run ``episodes`` episodes (seeds ``seed + i``) and return the figures.

    Returns:
        ``accuracy`` (fraction of correct answers, "none" included), ``recall_at_1`` (fraction of
        steps with a true node where the reported node is it), ``none_precision`` (fraction of
        "none" answers that were right; NaN without any), ``reported_distance_mean_m`` (over
        reported nodes), ``steps`` (an integer count), ``mean_reward``.
    """
    n = correct = with_true = hits = nones = nones_ok = 0
    rdist: list[float] = []
    reward = 0.0
    for ep in range(episodes):
        obs, info = env.reset(seed=seed + ep)
        agent.reset(obs, info)
        while True:
            action = agent.act(obs, info)
            obs, r, term, trunc, step_info = env.step(action)
            n += 1
            reward += float(r)
            correct += bool(step_info["correct"])
            n_nodes = len(obs["map"])
            if step_info["true_node"] < n_nodes:
                with_true += 1
                hits += step_info["reported_node"] == step_info["true_node"]
            if step_info["reported_node"] == n_nodes:
                nones += 1
                nones_ok += bool(step_info["correct"])
            elif not math.isnan(step_info["reported_distance"]):
                rdist.append(float(step_info["reported_distance"]))
            info = step_info
            if term or trunc:
                break
    return {
        "accuracy": correct / max(n, 1),
        "recall_at_1": hits / with_true if with_true else math.nan,
        "none_precision": nones_ok / nones if nones else math.nan,
        "reported_distance_mean_m": float(np.mean(rdist)) if rdist else math.nan,
        "steps": n,
        "mean_reward": reward / max(n, 1),
    }
