"""Relative-pose variant of hybrid MinWarping ("hybrid MW RPE", paper 000 Fig. 17 / paper 001).

Instead of the triplet loss, the CNN is trained so that MinWarping's pose estimate is right. The hard
argmin over the hypothesis grid has no useful gradient, so the estimate is a **soft-argmin**: with the
coarse grid ``G[a, p]`` of column sums (:func:`vpr.holistic.backends.torch_search.search`), the weights
``W = softmax(-G / T)`` over all ``n_alpha x n_psi`` cells give the expected angles as circular means
(:func:`vpr.holistic.backends.torch_search.soft_argmin_pose`)::

    alpha_hat = atan2(sum W sin(alpha_a), sum W cos(alpha_a)),   psi_hat likewise over psi_p.

The loss of a batch of pairs (snapshot S, current C) with true ``(alpha, psi)`` (DESIGN.md
conventions, from the dataset poses) is the mean over pairs of::

    (1 - cos(psi_hat - psi)) + [|SC| >= min_bearing_distance] * (1 - cos(alpha_hat - alpha))

i.e. ``2 sin^2(error / 2)``: smooth, periodic, about ``error^2 / 2`` for small errors and bounded for
large ones, so a few hopeless pairs do not dominate. The bearing term is left out for pairs closer
than ``min_bearing_distance`` (paper 001 excludes bearings below 5 cm). ``T`` (``pose.temperature``)
is in the grid's units (column sums, range ``[0, w]``); smaller ``T`` approaches the hard argmin.

Pairs: both images from one training setting, C at a node at most ``max_node_distance`` grid
spacings from S's node (the same node included), any upright variant (so illumination changes and
rearrangements are part of the task), ``pose.pairs`` per batch. Tilted images join only with
``pose.tilted_pairs: true``: MinWarping assumes planar motion, so a pair with a tilted image has a
bearing no method here recovers well (MinWarping with the edge filter on ``offermann-medium``'s
training pairs: median bearing error 2.8 deg for upright pairs, 27.7 deg with a tilted image), and
such pairs, more than half of those drawn from a split with tilted variants, make the loss and the
validation figure mostly noise. Paper 000 trains on upright images only.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch import Tensor

from vpr.data.angles import wrap_angle
from vpr.holistic.backends import torch_search as wts
from vpr.learning.images import SplitImages

__all__ = [
    "PoseBatch",
    "PosePairs",
    "PoseObjective",
    "PoseValidation",
    "pose_loss",
    "true_pose",
    "angular_error_deg",
]


@dataclass(frozen=True)
class PoseBatch:
    """Image indices ``snapshot``, ``current`` int64 ``[B]`` and their true ``alpha``, ``psi``,
    ``distance`` float64 ``[B]`` (radians, metres)."""

    snapshot: np.ndarray
    current: np.ndarray
    alpha: np.ndarray
    psi: np.ndarray
    distance: np.ndarray


def true_pose(xy_s: np.ndarray, yaw_s: np.ndarray, xy_c: np.ndarray, yaw_c: np.ndarray):
    """Relative pose of C w.r.t. S: ``alpha`` (S -> C in S's frame), ``psi = yaw_C - yaw_S`` wrapped to
    ``[-pi, pi)``, and the distance; inputs ``[B x 2]`` metres and ``[B]`` radians."""
    d = np.asarray(xy_c, np.float64) - np.asarray(xy_s, np.float64)
    alpha = np.arctan2(d[:, 1], d[:, 0]) - yaw_s
    return wrap_angle(alpha), wrap_angle(np.asarray(yaw_c) - yaw_s), np.linalg.norm(d, axis=1)


def pose_loss(alpha_hat: Tensor, psi_hat: Tensor, alpha: Tensor, psi: Tensor, use_bearing: Tensor) -> Tensor:
    """Mean of ``(1 - cos(psi error)) + use_bearing * (1 - cos(alpha error))``; all ``[B]``."""
    orient = 1 - torch.cos(psi_hat - psi)
    bearing = (1 - torch.cos(alpha_hat - alpha)) * use_bearing
    return (orient + bearing).mean()


class PosePairs:
    """The pairs of the pose objective on one split: a snapshot image and a current image of the same
    setting whose nodes lie at most ``max_node_distance`` grid spacings apart (the same node
    included, the same image not), any variant; both upright unless ``tilted`` (the module docstring).

    Raises:
        ValueError: no image of the split has such a partner.
    """

    def __init__(
        self, images: SplitImages, max_node_distance: float, where: str = "pose training",
        tilted: bool = False,
    ) -> None:  # fmt: skip
        t = images.table
        self.xy = np.stack([t["x"][images.rows], t["y"][images.rows]], axis=1)  # [n x 2] metres
        self.yaw = t["yaw"][images.rows]  # [n] radians
        usable = np.ones(len(images), dtype=bool) if tilted else np.asarray(images.upright, dtype=bool)
        self.partners: list[np.ndarray] = []
        for i in range(len(images)):
            if not usable[i]:
                self.partners.append(np.zeros(0, dtype=np.int64))
                continue
            near = np.linalg.norm(images.node - images.node[i], axis=1) <= float(max_node_distance) + 1e-9
            self.partners.append(np.flatnonzero(
                near & usable & (images.setting == images.setting[i]) & (np.arange(len(images)) != i)
            ))
        self.snapshots = np.flatnonzero([q.size > 0 for q in self.partners])
        if not self.snapshots.size:
            kind = "image" if tilted else "upright image"
            raise ValueError(
                f"{where}: no {kind} of the split has a partner within {max_node_distance} grid spacings"
            )

    def sample(self, rng: np.random.Generator, n: int) -> PoseBatch:
        """``n`` pairs: snapshots uniformly over the images with a partner, then a partner of each."""
        s = rng.choice(self.snapshots, size=n)
        c = np.array([rng.choice(self.partners[i]) for i in s], dtype=np.int64)
        alpha, psi, dist = true_pose(self.xy[s], self.yaw[s], self.xy[c], self.yaw[c])
        return PoseBatch(s.astype(np.int64), c, alpha, psi, dist)


class PoseObjective:
    """Sampling and loss of the relative-pose variant (the module docstring)."""

    def __init__(self, cfg: Mapping[str, Any], images: SplitImages, device: torch.device) -> None:
        p = cfg["pose"]
        self.images, self.device = images, device
        self.items_per_batch = int(p["pairs"])
        self.temperature = float(p["temperature"])
        self.min_bearing = float(p["min_bearing_distance"])
        self.pairs = PosePairs(images, p["max_node_distance"], tilted=bool(p["tilted_pairs"]))

    def sample(self, rng: np.random.Generator) -> PoseBatch:
        return self.pairs.sample(rng, self.items_per_batch)

    def loss(self, model, batch: PoseBatch) -> Tensor:
        uniq, inv = np.unique(np.concatenate([batch.snapshot, batch.current]), return_inverse=True)
        feats = model.features(self.images.images(uniq).to(self.device))
        b = batch.snapshot.size
        st = model.stack(feats[torch.from_numpy(inv[:b])], feats[torch.from_numpy(inv[b:])])
        c = model.conf
        _, _, _, grid = wts.search(st, model.template, c["n_alpha"], c["n_psi"])
        a_hat, p_hat = wts.soft_argmin_pose(grid, self.temperature, st.shape[-1])
        t = lambda v: torch.as_tensor(v, dtype=a_hat.dtype, device=a_hat.device)  # noqa: E731
        use = t((batch.distance >= self.min_bearing).astype(np.float64))
        return pose_loss(a_hat, p_hat, t(batch.alpha), t(batch.psi), use)


def angular_error_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``|wrap(a - b)|`` in degrees."""
    return np.degrees(np.abs(wrap_angle(np.asarray(a) - np.asarray(b))))


class PoseValidation:
    """The per-epoch validation of the pose objective: MinWarping's pose estimates (hard argmin of the
    native kernel, as ``panonav evaluate`` computes them) on ``positions`` fixed pairs of the validation
    split, drawn once like the training pairs (:class:`PosePairs`, ``validation.seed``).

    Figures (degrees): ``rotation`` = median ``|psi error|`` over the pairs, ``bearing`` = median
    ``|alpha error|`` over the pairs at least ``pose.min_bearing_distance`` apart, and ``pose`` = their
    mean, the figure early stopping minimises (``val_pose_error_deg``).

    Raises:
        ValueError: no validation image has a partner, or no drawn pair is far enough apart for a bearing.
    """

    def __init__(self, cfg: Mapping[str, Any], images: SplitImages) -> None:
        p, v = cfg["pose"], cfg["validation"]
        pairs = PosePairs(images, p["max_node_distance"], "pose validation", bool(p["tilted_pairs"]))
        self.batch = pairs.sample(np.random.default_rng(int(v["seed"])), int(v["positions"]))
        self.with_bearing = self.batch.distance >= float(p["min_bearing_distance"])
        if not self.with_bearing.any():
            raise ValueError(
                f"pose validation: none of the {self.batch.distance.size} drawn validation pairs is "
                f"{p['min_bearing_distance']} m or more apart (pose.min_bearing_distance): no bearing "
                "to score"
            )

    def errors(self, method: Any, images: Mapping[int, np.ndarray]) -> dict[str, float]:
        """The figures of ``method`` (``estimate(snapshot, current)`` with ``alpha``, ``psi`` in radians)
        on the drawn pairs, ``images[i]`` being what it is given for validation image ``i``."""
        b = self.batch
        pairs = zip(b.snapshot.tolist(), b.current.tolist(), strict=True)
        est = [method.estimate(images[s], images[c]) for s, c in pairs]
        rot = angular_error_deg(np.array([float(e.psi) for e in est]), b.psi)
        bear = angular_error_deg(np.array([float(e.alpha) for e in est]), b.alpha)[self.with_bearing]
        r, a = float(np.median(rot)), float(np.median(bear))
        return {"rotation": r, "bearing": a, "pose": 0.5 * (r + a)}

    def image_indices(self) -> np.ndarray:
        """int64 ``[U]``: every validation image of the drawn pairs."""
        return np.unique(np.concatenate([self.batch.snapshot, self.batch.current]))
