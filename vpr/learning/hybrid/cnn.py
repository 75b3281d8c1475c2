"""The preprocessing CNN of the hybrid models (paper 000 Fig. 11, DESIGN.md "Learning").

Six convolution layers of 40 filters, kernel ``7 x K`` (rows x columns; ``K = 3`` with the Visual
Compass, ``K = 5`` with MinWarping), stride 1, ELU, batch norm after each layer (TensorFlow
momentum 0.99 = torch momentum 0.01, eps 1e-3, learned affine), then a 1x1 convolution to 3 channels
and a sigmoid, so the output lies in ``[0, 1]`` like the images the holistic methods expect.
Padding keeps the image size: circular along the width (a panorama wraps around), reflection along
the height. Weights are Xavier-uniform, biases zero.

Configuration follows the ``default_conf`` + presets pattern: :data:`DEFAULT_CONF` lists every key,
:data:`PRESETS` name the papers' variants, unknown keys or presets raise ``ValueError`` listing the
valid ones.

Example:
    >>> import torch
    >>> net = PreprocessingCNN.from_preset("vc")
    >>> net(torch.rand(2, 3, 16, 32)).shape
    torch.Size([2, 3, 16, 32])
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from vpr.holistic.backends.torch_planes import compile_enabled, run_compiled

__all__ = [
    "DEFAULT_CONF",
    "PRESETS",
    "resolve_conf",
    "PanoramaConv2d",
    "ExpELU",
    "PreprocessingCNN",
    "recalibrate_batch_norm",
]

#: every configuration key of :class:`PreprocessingCNN` with its default
DEFAULT_CONF: dict[str, Any] = {
    "in_channels": 3,  # RGB input (raw, not edge-filtered)
    "out_channels": 3,  # channels of the 1x1 output layer (sigmoid)
    "layers": 6,  # hidden conv layers
    "filters": 40,  # filters per hidden layer
    "kernel_height": 7,  # kernel rows
    "kernel_width": 5,  # kernel columns (K): 3 with the compass, 5 with MinWarping
    "bn_momentum": 0.01,  # torch convention (TensorFlow 0.99)
    "bn_eps": 1e-3,
    "height_padding": "reflect",  # "reflect" or "zeros" along the rows
}

#: named configurations: overrides of :data:`DEFAULT_CONF`
PRESETS: dict[str, dict[str, Any]] = {
    "vc": {"kernel_width": 3},
    "mw": {"kernel_width": 5},
}

_HEIGHT_PADDINGS = ("reflect", "zeros")


def resolve_conf(conf: Mapping[str, Any] | None = None, preset: str | None = None) -> dict[str, Any]:
    """Defaults, then the preset's overrides, then ``conf``; unknown keys/presets raise ``ValueError``."""
    if preset is not None and preset not in PRESETS:
        raise ValueError(f"unknown CNN preset {preset!r}; valid presets: {sorted(PRESETS)}")
    conf = dict(conf or {})
    unknown = sorted(set(conf) - set(DEFAULT_CONF))
    if unknown:
        raise ValueError(f"unknown CNN config key(s) {unknown}; valid keys: {sorted(DEFAULT_CONF)}")
    out = {**DEFAULT_CONF, **(PRESETS[preset] if preset else {}), **conf}
    for key in ("in_channels", "out_channels", "layers", "filters", "kernel_height", "kernel_width"):
        if not isinstance(out[key], int) or out[key] < 1:
            raise ValueError(f"CNN config {key!r}: expected a positive integer, got {out[key]!r}")
    for key in ("kernel_height", "kernel_width"):
        if out[key] % 2 == 0:
            raise ValueError(
                f"CNN config {key!r}: expected an odd kernel size (same-size output), got {out[key]}"
            )
    if out["height_padding"] not in _HEIGHT_PADDINGS:
        raise ValueError(
            f"CNN config 'height_padding': expected one of {list(_HEIGHT_PADDINGS)}, "
            f"got {out['height_padding']!r}"
        )
    return out


def pad_panorama(x: Tensor, pad_h: int, pad_w: int, height_mode: str = "reflect") -> Tensor:
    """Pad ``[B x C x H x W]`` circularly along the width and by ``height_mode`` along the height.

    Returns:
        ``[B x C x (H + 2 pad_h) x (W + 2 pad_w)]``.
    """
    if pad_w:
        x = torch.cat([x[..., -pad_w:], x, x[..., :pad_w]], dim=-1)
    if pad_h:
        x = F.pad(x, (0, 0, pad_h, pad_h), mode="reflect" if height_mode == "reflect" else "constant")
    return x


class PanoramaConv2d(nn.Conv2d):
    """``nn.Conv2d`` (stride 1, odd kernel) with circular padding along the width.

    Shape:
        - Input: ``[B x C_in x H x W]``
        - Output: ``[B x C_out x H x W]``
    """

    def __init__(
        self,
        in_channels: int,
        out_channels: int,
        kernel_size: tuple[int, int],
        height_padding: str = "reflect",
    ) -> None:
        super().__init__(in_channels, out_channels, kernel_size, padding=0)
        self.height_padding = height_padding

    def forward(self, x: Tensor) -> Tensor:
        kh, kw = self.kernel_size
        return super().forward(pad_panorama(x, kh // 2, kw // 2, self.height_padding))


def _elu_forward(x: Tensor) -> Tensor:
    """ELU (alpha 1) as ``exp(x) - 1`` below zero (the compiled kernel of :class:`ExpELU`)."""
    return torch.where(x > 0, x, torch.exp(x) - 1)


def _elu_backward(y: Tensor, grad: Tensor) -> Tensor:
    """Gradient of ELU from its output ``y``: 1 above zero, ``exp(x) = y + 1`` below."""
    return torch.where(y > 0, grad, grad * (y + 1))


class _ExpELUFunction(torch.autograd.Function):
    """ELU whose forward and backward run as one compiled loop each on the CPU."""

    @staticmethod
    def forward(ctx: Any, x: Tensor) -> Tensor:
        y = run_compiled("elu", _elu_forward, (x,), lambda: F.elu(x), "eager F.elu")
        ctx.save_for_backward(y)
        return y

    @staticmethod
    def backward(ctx: Any, grad: Tensor) -> Tensor:
        (y,) = ctx.saved_tensors
        return run_compiled("elu_backward", _elu_backward, (y, grad.contiguous(memory_format=_layout(y))),
                            lambda: _elu_backward(y, grad), "eager torch")  # fmt: skip


def _layout(t: Tensor) -> torch.memory_format:
    """channels-last if ``t`` (4-d) is stored that way, else contiguous."""
    cl = t.ndim == 4 and t.is_contiguous(memory_format=torch.channels_last)
    return torch.channels_last if cl else torch.contiguous_format


class ExpELU(nn.ELU):
    """``nn.ELU`` (alpha 1) computed as ``exp(x) - 1`` below zero, fused by ``torch.compile`` on the CPU.

    torch's CPU ELU evaluates ``expm1`` about 5x slower than ``exp``; a fused ``exp(x) - 1`` loop is
    5x faster (16 x 40 x 64 x 384 floats on one thread: 0.24 -> 0.05 s) and differs from ``expm1``
    by about 2^-24 at most (absolute, about 6e-8: the rounding of ``exp``). With compilation off
    (``PANONAV_TORCH_COMPILE=0``), after a failed compilation (one warning) and on other devices it is
    ``F.elu``. No parameters: state dicts are those of ``nn.ELU``.

    Shape: any; output like the input.
    """

    def __init__(self) -> None:
        super().__init__(alpha=1.0)

    def forward(self, x: Tensor) -> Tensor:
        if x.device.type != "cpu" or not compile_enabled():
            return F.elu(x)
        return _ExpELUFunction.apply(x)


class PreprocessingCNN(nn.Module):
    """Hybrid preprocessing network: raw panoramas -> ``out_channels`` maps in ``[0, 1]``.

    Args:
        conf: overrides of :data:`DEFAULT_CONF` (unknown keys raise ``ValueError``).
        preset: ``"vc"`` (kernel 7 x 3) or ``"mw"`` (kernel 7 x 5), applied before ``conf``.

    Shape:
        - Input: float ``[B x in_channels x H x W]`` in ``[0, 1]`` (``H > kernel_height // 2``)
        - Output: float ``[B x out_channels x H x W]`` in ``(0, 1)`` (channels-last memory layout)
    """

    def __init__(self, conf: Mapping[str, Any] | None = None, preset: str | None = None) -> None:
        super().__init__()
        self.conf = resolve_conf(conf, preset)
        c = self.conf
        layers: list[nn.Module] = []
        ch = c["in_channels"]
        for _ in range(c["layers"]):
            layers += [
                PanoramaConv2d(
                    ch, c["filters"], (c["kernel_height"], c["kernel_width"]), c["height_padding"]
                ),
                ExpELU(),
                nn.BatchNorm2d(c["filters"], eps=c["bn_eps"], momentum=c["bn_momentum"]),
            ]
            ch = c["filters"]
        self.body = nn.Sequential(*layers)
        self.head = nn.Conv2d(ch, c["out_channels"], 1)
        self.reset_parameters()
        # NHWC: oneDNN's convolutions run without layout reorders, about 1.5x faster on the CPU
        # (forward + backward of the paper network at 384 x 64); the values are the same to ~1e-5.
        self.to(memory_format=torch.channels_last)

    @classmethod
    def from_preset(cls, preset: str, **overrides: Any) -> PreprocessingCNN:
        """The named configuration with optional overrides."""
        return cls(overrides, preset=preset)

    def reset_parameters(self) -> None:
        """Xavier-uniform weights and zero biases for every convolution (the paper's init)."""
        for m in self.modules():
            if isinstance(m, nn.Conv2d):
                nn.init.xavier_uniform_(m.weight)
                nn.init.zeros_(m.bias)

    def forward(self, x: Tensor) -> Tensor:
        if x.ndim != 4 or x.shape[1] != self.conf["in_channels"]:
            raise ValueError(
                f"PreprocessingCNN: expected [B x {self.conf['in_channels']} x H x W], got {tuple(x.shape)}"
            )
        if x.shape[2] <= self.conf["kernel_height"] // 2:
            raise ValueError(
                f"PreprocessingCNN: reflection padding needs H > {self.conf['kernel_height'] // 2}, "
                f"got H = {x.shape[2]}"
            )
        return torch.sigmoid(self.head(self.body(x.contiguous(memory_format=torch.channels_last))))


@torch.no_grad()
def recalibrate_batch_norm(model: nn.Module, batches: Iterable[Tensor]) -> int:
    """Replace the running statistics of every batch norm in ``model`` by exact averages over ``batches``.

    A batch norm with momentum 0.01 (the paper's TensorFlow 0.99) keeps ``0.99 ** b`` of its initial
    statistics (mean 0, variance 1) after ``b`` training batches: 79 % after 24 batches, 30 % after
    120. The first layer's activations have a variance near 0.01, so an eval-mode network of a short
    training normalises with statistics far from those it was trained with (README "Medium
    presets"). This resets them and sets each running mean / variance to the mean of the batch means
    / unbiased batch variances of ``batches`` (torch's cumulative average, ``momentum=None``).
    Weights, the gradient path and training-mode outputs are untouched; the momenta and the
    train/eval mode are restored.

    Args:
        model: any module (e.g. :class:`PreprocessingCNN` or a hybrid model).
        batches: inputs ``[B x ...]`` that ``model`` accepts, as in training.

    Returns:
        The number of batches seen.

    Raises:
        ValueError: ``model`` has no batch norm, or ``batches`` is empty.
    """
    bns = [m for m in model.modules() if isinstance(m, nn.modules.batchnorm._BatchNorm)]
    if not bns:
        raise ValueError(f"recalibrate_batch_norm: {type(model).__name__} has no batch norm layer")
    momenta, was = [b.momentum for b in bns], model.training
    for b in bns:
        b.reset_running_stats()
        b.momentum = None
    model.train()
    n = 0
    try:
        for x in batches:
            model(x)
            n += 1
    finally:
        for b, mom in zip(bns, momenta, strict=True):
            b.momentum = mom
        model.train(was)
    if n == 0:
        raise ValueError("recalibrate_batch_norm: no batches given")
    return n
