"""CosPlace-style retrieval network for panoramas (paper 000 "Image retrieval with CosPlace").

Architecture (gmberton/CosPlace ``GeoLocalizationNet``, same module names so that official CosPlace
state_dicts load): ``backbone`` = a torchvision ResNet-18/50 without its average pool and fc
(built with ``weights=None``: nothing is downloaded), ``aggregation`` = L2 normalisation, GeM pooling
(learned ``p``, init 3), flatten, a fully connected layer to ``fc_dim`` (512) and L2 normalisation.

Circular padding (paper 000): every ``Conv2d`` (and the stem's max pool) of the backbone pads its
input circularly along the width (a panorama wraps around) and with zeros (or reflection) along the
height. It is done with forward pre-hooks and the layers' own ``padding`` set to 0, so parameter names
and shapes stay those of torchvision; :meth:`RetrievalModel.set_circular` switches between circular
and the original zero padding at any time (the ablation of paper 000 Fig. 13). With circular padding,
rolling the input by a multiple of the backbone stride (32 columns) rolls every feature map and leaves
the descriptor unchanged.

Example:
    >>> import torch
    >>> m = RetrievalModel(backbone="resnet18")
    >>> m.eval()(torch.rand(2, 3, 64, 384)).shape
    torch.Size([2, 512])
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from torch import Tensor, nn

__all__ = ["MODEL_DEFAULTS", "GeM", "L2Norm", "RetrievalModel", "load_user_weights", "load_retrieval_model"]

MODEL_DEFAULTS: dict[str, Any] = {
    "backbone": "resnet18",  # "resnet18" (512 features) or "resnet50" (2048)
    "fc_dim": 512,
    "circular": True,
    "height_padding": "zeros",  # "zeros" or "reflect"
    "gem_p": 3.0,
}
_BACKBONES = {"resnet18": 512, "resnet50": 2048}
IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)


class L2Norm(nn.Module):
    """L2 normalisation along ``dim`` (``[B x D]`` -> unit rows)."""

    def __init__(self, dim: int = 1) -> None:
        super().__init__()
        self.dim = dim

    def forward(self, x: Tensor) -> Tensor:
        return F.normalize(x, p=2.0, dim=self.dim)


def gem(x: Tensor, p: Tensor, eps: float = 1e-6) -> Tensor:
    """Generalised mean pooling: ``[B x C x H x W]`` -> ``[B x C x 1 x 1]``, ``mean(x^p)^(1/p)``."""
    return F.avg_pool2d(x.clamp(min=eps).pow(p), (x.size(-2), x.size(-1))).pow(1.0 / p)


class GeM(nn.Module):
    """:func:`gem` with a learned exponent ``p`` (shape ``[1]``, CosPlace's parameter name)."""

    def __init__(self, p: float = 3.0, eps: float = 1e-6) -> None:
        super().__init__()
        self.p = nn.Parameter(torch.ones(1) * p)
        self.eps = eps

    def forward(self, x: Tensor) -> Tensor:
        return gem(x, self.p, self.eps)


def _pad_hook(module: nn.Module, args: tuple[Tensor, ...]) -> tuple[Tensor, ...] | None:
    """Forward pre-hook: circular width padding + height padding when the model is circular."""
    ph, pw = module._pano_padding  # type: ignore[attr-defined]
    if not module._pano_circular:  # type: ignore[attr-defined]
        return None
    x = args[0]
    if pw:
        x = torch.cat([x[..., -pw:], x, x[..., :pw]], dim=-1)
    if ph:
        is_pool = isinstance(module, nn.MaxPool2d)
        if module._pano_height == "reflect" and x.shape[-2] > ph:  # type: ignore[attr-defined]
            x = F.pad(x, (0, 0, ph, ph), mode="reflect")
        else:
            x = F.pad(x, (0, 0, ph, ph), value=float("-inf") if is_pool else 0.0)
    return (x,)


def _pair(v: int | tuple[int, ...]) -> tuple[int, int]:
    return (v, v) if isinstance(v, int) else (int(v[0]), int(v[1]))


class RetrievalModel(nn.Module):
    """Backbone + GeM + FC + L2 descriptor (see the module docstring).

    Args:
        backbone: ``"resnet18"`` or ``"resnet50"``; fc_dim: descriptor size; circular: circular width
        padding; height_padding: ``"zeros"`` / ``"reflect"``; gem_p: initial GeM exponent.

    Shape:
        - Input: float ``[B x 3 x H x W]``, ImageNet-normalised (:meth:`normalise`)
        - Output: ``[B x fc_dim]`` unit rows
    """

    def __init__(
        self,
        backbone: str = "resnet18",
        fc_dim: int = 512,
        circular: bool = True,
        height_padding: str = "zeros",
        gem_p: float = 3.0,
    ) -> None:
        super().__init__()
        import torchvision

        if backbone not in _BACKBONES:
            raise ValueError(f"retrieval backbone: expected one of {sorted(_BACKBONES)}, got {backbone!r}")
        if height_padding not in ("zeros", "reflect"):
            raise ValueError(f"height_padding: expected 'zeros' or 'reflect', got {height_padding!r}")
        net = getattr(torchvision.models, backbone)(weights=None)
        self.backbone = nn.Sequential(*list(net.children())[:-2])
        self.aggregation = nn.Sequential(
            L2Norm(), GeM(gem_p), nn.Flatten(), nn.Linear(_BACKBONES[backbone], fc_dim), L2Norm()
        )
        self.conf = {
            "backbone": backbone,
            "fc_dim": fc_dim,
            "circular": circular,
            "height_padding": height_padding,
            "gem_p": gem_p,
        }
        for m in self.backbone.modules():
            if isinstance(m, nn.Conv2d | nn.MaxPool2d):
                pad = _pair(m.padding)
                if pad != (0, 0):
                    m._pano_padding = pad
                    m._pano_height = height_padding
                    m._pano_circular = False
                    m.register_forward_pre_hook(_pad_hook)
        self.set_circular(circular)

    @property
    def circular(self) -> bool:
        """Whether the backbone pads circularly along the width."""
        return bool(self.conf["circular"])

    def set_circular(self, on: bool) -> RetrievalModel:
        """Switch circular width padding on (hooks, layer padding 0) or off (original zero padding)."""
        for m in self.backbone.modules():
            if hasattr(m, "_pano_padding"):
                m._pano_circular = bool(on)
                m.padding = (0, 0) if on else m._pano_padding
        self.conf["circular"] = bool(on)
        return self

    def forward(self, x: Tensor) -> Tensor:
        return self.aggregation(self.backbone(x))

    @staticmethod
    def normalise(images: Tensor) -> Tensor:
        """``[B x c x H x W]`` in [0, 1] -> ImageNet-normalised ``[B x 3 x H x W]`` (c = 1 is repeated)."""
        if images.shape[1] == 1:
            images = images.expand(-1, 3, -1, -1)
        mean = images.new_tensor(IMAGENET_MEAN)[None, :, None, None]
        std = images.new_tensor(IMAGENET_STD)[None, :, None, None]
        return (images - mean) / std

    @torch.no_grad()
    def describe(self, images: np.ndarray | Tensor, batch: int = 32) -> np.ndarray:
        """Descriptors of raw panoramas ``[N, h, w(, c)]`` (or a tensor ``[N x c x h x w]`` in [0, 1]):
        float32 ``[N, fc_dim]``, eval mode."""
        from vpr.learning.images import images_to_tensor

        was = self.training
        self.eval()
        x = images if isinstance(images, Tensor) else images_to_tensor(images)
        dev = next(self.parameters()).device
        out = [self(self.normalise(x[i : i + batch].to(dev))).cpu() for i in range(0, len(x), batch)]
        self.train(was)
        return torch.cat(out).numpy().astype(np.float32)

    def load_state_dict(self, state_dict: Mapping[str, Any], strict: bool = True, assign: bool = False):
        """``nn.Module.load_state_dict`` that raises ``ValueError`` listing missing / unexpected keys and
        shape mismatches (strict) instead of a long ``RuntimeError``."""
        own = self.state_dict()
        missing = sorted(set(own) - set(state_dict))
        unexpected = sorted(set(state_dict) - set(own))
        shapes = sorted(
            f"{k}: {tuple(state_dict[k].shape)} vs {tuple(own[k].shape)}"
            for k in set(own) & set(state_dict)
            if tuple(own[k].shape) != tuple(state_dict[k].shape)
        )
        if shapes or (strict and (missing or unexpected)):
            raise ValueError(
                f"state_dict does not fit RetrievalModel({self.conf['backbone']}, "
                f"fc_dim={self.conf['fc_dim']}): "
                f"{len(missing)} missing key(s) {missing[:10]}, {len(unexpected)} unexpected key(s) "
                f"{unexpected[:10]}, shape mismatches {shapes[:10]}"
            )
        return super().load_state_dict(state_dict, strict=strict, assign=assign)


def load_user_weights(model: RetrievalModel, path: str | Path) -> RetrievalModel:
    """Load a user's weights file (e.g. official CosPlace ``.pth``) into ``model``.

    Accepts a bare state_dict or a dict holding one under ``model_state_dict`` / ``state_dict`` /
    ``model``; a ``module.`` prefix (DataParallel) is stripped.

    Raises:
        FileNotFoundError: no file; ValueError: keys or shapes do not fit (listed).
    """
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"no weights file at {str(p)!r}")
    state = torch.load(p, map_location="cpu", weights_only=True)
    for key in ("model_state_dict", "state_dict", "model"):
        if isinstance(state, dict) and isinstance(state.get(key), dict):
            state = state[key]
            break
    if not isinstance(state, dict):
        raise ValueError(f"{p}: expected a state_dict (a mapping of tensors), got {type(state).__name__}")
    state = {k.removeprefix("module."): v for k, v in state.items()}
    model.load_state_dict(state)
    return model


def load_retrieval_model(path: str | Path, device: str = "cpu", which: str = "best") -> RetrievalModel:
    """A trained model from a run folder (``best.pt`` / ``last.pt``) or a checkpoint file (eval mode)."""
    from vpr.learning.runs import read_checkpoint

    p = Path(path)
    if p.is_dir() and (p / f"{which}.pt").is_file():
        p = p / f"{which}.pt"
    ckpt = read_checkpoint(p, "retrieval")
    model = RetrievalModel(**{k: v for k, v in ckpt["config"]["model"].items() if k in MODEL_DEFAULTS})
    model.load_state_dict(ckpt["model"])
    return model.to(device).eval()
