"""Large-margin cosine loss (CosFace / LMCL, Wang et al.) with one classifier head per setting.

Paper 000 fine-tunes CosPlace with one class per grid node and, because grid sizes differ between
settings, a separate classification layer per setting. A head holds class weights ``W [n x D]``; for
unit descriptors ``x [B x D]`` the logits are ``s * (cos(x, W_j) - m [j = label])`` with ``s = 30``,
``m = 0.4`` (CosPlace's defaults), and the loss is their cross-entropy. The heads are discarded after
training.
"""

from __future__ import annotations

from collections.abc import Mapping

import torch
import torch.nn.functional as F
from torch import Tensor, nn

__all__ = ["MarginCosineProduct", "lmcl_logits", "SettingHeads"]


def lmcl_logits(x: Tensor, weight: Tensor, labels: Tensor, s: float = 30.0, m: float = 0.4) -> Tensor:
    """Margin cosine logits ``[B x n]``.

    Args:
        x: descriptors ``[B x D]``; weight: class weights ``[n x D]``; labels: int64 ``[B]``.
    """
    if x.ndim != 2 or weight.ndim != 2 or x.shape[1] != weight.shape[1]:
        raise ValueError(
            f"lmcl_logits: expected x [B x D] and weight [n x D], got {tuple(x.shape)} "
            f"and {tuple(weight.shape)}"
        )
    cosine = F.linear(F.normalize(x), F.normalize(weight))
    one_hot = F.one_hot(labels, weight.shape[0]).to(cosine.dtype)
    return s * (cosine - one_hot * m)


class MarginCosineProduct(nn.Module):
    """One LMCL classifier head (CosPlace's ``MarginCosineProduct``: parameter ``weight [n x D]``).

    Shape:
        - Input: ``x [B x D]``, ``labels`` int64 ``[B]`` in ``[0, n)``
        - Output: logits ``[B x n]``
    """

    def __init__(self, in_features: int, out_features: int, s: float = 30.0, m: float = 0.4) -> None:
        super().__init__()
        self.s, self.m = float(s), float(m)
        self.weight = nn.Parameter(torch.empty(out_features, in_features))
        nn.init.xavier_uniform_(self.weight)

    def forward(self, x: Tensor, labels: Tensor) -> Tensor:
        return lmcl_logits(x, self.weight, labels, self.s, self.m)


class SettingHeads(nn.Module):
    """One :class:`MarginCosineProduct` per setting; ``loss(setting, x, labels)`` is the cross-entropy.

    Args:
        classes: number of classes (grid nodes) per setting name.
        dim: descriptor size; s, m: LMCL scale and margin.
    """

    def __init__(self, classes: Mapping[str, int], dim: int, s: float = 30.0, m: float = 0.4) -> None:
        super().__init__()
        self.names = list(classes)
        self.heads = nn.ModuleList(MarginCosineProduct(dim, int(classes[k]), s, m) for k in self.names)

    def loss(self, setting: str, x: Tensor, labels: Tensor) -> Tensor:
        """Mean LMCL cross-entropy of one batch from ``setting``."""
        if setting not in self.names:
            raise ValueError(f"no classifier head for setting {setting!r}; heads: {self.names}")
        return F.cross_entropy(self.heads[self.names.index(setting)](x, labels), labels)
