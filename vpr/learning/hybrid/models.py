"""Hybrid models: the preprocessing CNN fused with the Visual Compass or MinWarping (paper 000).

A :class:`HybridModel` maps a pair of raw panoramas ``(snapshot S, current C)`` to the image
distance ``d_min`` of the holistic method run on the CNN outputs, differentiably through the torch
backend (:mod:`vpr.holistic.backends.torch_planes`). For VPR the map image is the snapshot and the query
the current
view. ``d_min`` is the contract distance (per-channel mean NSAD, column sum / ``w``), which equals the
paper's normalisation "divide the distance image by three times the image width" for 3 channels, so
``d_min`` and the triplet margin share the range ``[0, 1]``.

Optional input downsampling (``downsample = f``): an ``f x f`` average pool before the CNN (row
elevations: the mean of each block's rows). It is off in the paper presets and on in the ``*-small``
CPU presets.

Inference on the native backend (:meth:`HybridModel.native_method`): the CNN outputs (float32
``[h, w, 3]`` in ``[0, 1]``) feed :class:`vpr.holistic.minwarping.MinWarping` /
:class:`vpr.holistic.compass.VisualCompass`
with the edge filter off. Quantisation there (see :mod:`vpr.holistic.backends.native`): each pair is scaled to
8 bit with ``q = trunc(255 v / max + 0.5)`` and plane values to ``qD = trunc(D qscale + 0.5)``,
``qscale = min(255, 65535 // w) / 3``. The distance differs from the float (torch) path by at most
``0.5 / qscale`` (guaranteed by the plane rounding; 0.0059 at w = 96, 0.0088 at w = 384 with
``qscale`` 85 / 56); the errors of the ``w`` columns largely cancel, so measured differences are
~1e-4 to 5e-4. Rankings agree with the torch path except among candidates whose torch distances
lie within ``2e-3`` of each other (tested in ``tests/vpr/test_hybrid_models.py``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from torch import Tensor, nn

from vpr.data.formats import PanoramaFormat
from vpr.holistic.backends import torch_planes as wt
from vpr.holistic.backends import torch_search as wts
from vpr.holistic.scale_planes import compass_scales, magnification_tables, minwarping_scales
from vpr.holistic.template import build_template
from vpr.learning.hybrid.cnn import PreprocessingCNN, recalibrate_batch_norm
from vpr.learning.images import images_to_tensor

__all__ = [
    "MODEL_DEFAULTS", "METHODS", "CNN_PRECISIONS", "resolve_model_conf", "HybridModel", "feature_format",
]  # fmt: skip

METHODS = ("compass", "minwarping")

#: every key of a hybrid model config (``model:`` section of a training config)
MODEL_DEFAULTS: dict[str, Any] = {
    "method": "compass",  # "compass" (hybrid VC) or "minwarping" (hybrid MW)
    "cnn_preset": None,  # "vc" / "mw"; None = by method
    "cnn": {},  # overrides of vpr.learning.hybrid.cnn.DEFAULT_CONF
    "downsample": 1,  # average-pool factor before the CNN
    "distance": "nsad",
    "n_planes": None,  # None = the method's default (7 compass, 9 MinWarping)
    "n_alpha": 96,
    "n_psi": 96,
    "fine_search": True,  # paper 000: fine search on during training (MinWarping)
    "fine_samples": 1024,
    "fine_std": 0.03,
    "cnn_precision": "float32",  # "float32", or "bfloat16": the CNN under autocast (see HybridModel.features)
}

#: arithmetic of the CNN (``model.cnn_precision``); the compass / MinWarping always run in float32
CNN_PRECISIONS = {"float32": None, "bfloat16": torch.bfloat16}


def resolve_model_conf(conf: Mapping[str, Any] | None) -> dict[str, Any]:
    """Defaults + ``conf``; unknown keys and bad values raise ``ValueError`` naming the valid ones."""
    conf = dict(conf or {})
    unknown = sorted(set(conf) - set(MODEL_DEFAULTS))
    if unknown:
        raise ValueError(f"unknown hybrid model key(s) {unknown}; valid keys: {sorted(MODEL_DEFAULTS)}")
    out = {**MODEL_DEFAULTS, **conf}
    if out["method"] not in METHODS:
        raise ValueError(f"hybrid model 'method': expected one of {list(METHODS)}, got {out['method']!r}")
    if out["cnn_preset"] is None:
        out["cnn_preset"] = "vc" if out["method"] == "compass" else "mw"
    if not isinstance(out["downsample"], int) or out["downsample"] < 1:
        raise ValueError(f"hybrid model 'downsample': expected a positive integer, got {out['downsample']!r}")
    if out["cnn_precision"] not in CNN_PRECISIONS:
        raise ValueError(
            f"hybrid model 'cnn_precision': expected one of {list(CNN_PRECISIONS)}, "
            f"got {out['cnn_precision']!r}"
        )
    out["cnn"] = dict(out["cnn"] or {})
    return out


def feature_format(fmt: PanoramaFormat, downsample: int, channels: int = 3) -> PanoramaFormat:
    """Format of the CNN outputs for raw panoramas of ``fmt``: ``downsample`` blocks, ``channels``."""
    f = int(downsample)
    try:
        return fmt.pooled(f, channels, name=f"{fmt.name}-hybrid{f}")
    except ValueError as err:
        raise ValueError(f"hybrid model 'downsample': {err}") from None


class HybridModel(nn.Module):
    """CNN + Visual Compass or MinWarping, differentiable end to end.

    Args:
        conf: model config (:data:`MODEL_DEFAULTS`).
        fmt: format of the raw input panoramas (width, channels, row elevations).

    Attributes:
        cnn: the :class:`PreprocessingCNN`.
        feat_fmt: format of the CNN outputs (what the holistic method sees).
    """

    def __init__(self, conf: Mapping[str, Any] | None, fmt: PanoramaFormat) -> None:
        super().__init__()
        self.conf = resolve_model_conf(conf)
        c = self.conf
        self.in_fmt = fmt
        cnn_conf = {"in_channels": fmt.channels, **c["cnn"]}
        self.cnn = PreprocessingCNN(cnn_conf, preset=c["cnn_preset"])
        self.feat_fmt = feature_format(fmt, c["downsample"], self.cnn.conf["out_channels"])
        w = self.feat_fmt.width
        if c["method"] == "compass":
            self.scales = compass_scales(c["n_planes"] or 7)
            self.template = None
        else:
            for key in ("n_alpha", "n_psi"):
                if w % c[key]:
                    raise ValueError(f"hybrid model {key!r}={c[key]} must divide the feature width {w}")
            self.scales = minwarping_scales(c["n_planes"] or 9)
            self.template = build_template(w, self.scales, 0.0, 100.0)
        self.tables = magnification_tables(self.feat_fmt.elevations, self.scales)

    @property
    def method(self) -> str:
        """``"compass"`` or ``"minwarping"``."""
        return self.conf["method"]

    def features(self, images: Tensor) -> Tensor:
        """Raw ``[B x c x h x w]`` in [0, 1] -> CNN outputs float32 ``[B x 3 x h/f x w/f]`` in (0, 1).

        With ``cnn_precision: bfloat16`` the CNN runs under ``torch.autocast`` (convolutions in
        bfloat16 with float32 weights and gradients kept by the optimiser; on CPUs with AVX-512 BF16
        about 1.6x faster forward + backward than float32 at 384 x 64); its outputs are cast back to
        float32, so the compass / MinWarping and the loss stay in float32. The outputs then differ
        from the float32 CNN's by a few 1e-3 on average and up to a few 1e-2 (bfloat16 keeps 8
        significant bits).
        """
        f = self.conf["downsample"]
        if f > 1:
            images = F.avg_pool2d(images, f)
        low = CNN_PRECISIONS[self.conf["cnn_precision"]]
        if low is None:
            return self.cnn(images)
        with torch.autocast(images.device.type, dtype=low):
            out = self.cnn(images)
        return out.float()

    def stack(self, snap_feat: Tensor, curr_feat: Tensor) -> Tensor:
        """Scale-plane stack ``[B x K x w x w]`` of feature pairs ``[B x 3 x h x w]``."""
        return wt.scale_plane_stack(snap_feat, curr_feat, self.tables, self.conf["distance"])

    def feature_distance(
        self, snap_feat: Tensor, curr_feat: Tensor, generator: torch.Generator | None = None
    ) -> Tensor:
        """``d_min`` ``[B]`` in [0, 1] of feature pairs (``[B x 3 x h x w]`` each).

        MinWarping with ``fine_search`` adds ``fine_samples`` full-resolution hypotheses drawn from
        normals (std ``fine_std * w``) around the coarse optimum (one draw per call from
        ``generator``, or the global torch RNG; the rounded offsets are shared by the batch) and
        keeps the minimum.
        """
        st = self.stack(snap_feat, curr_feat)
        w = st.shape[-1]
        if self.method == "compass":
            return wt.compass_sums(st).amin(1) / w
        c = self.conf
        a, p, score, _ = wts.search(st, self.template, c["n_alpha"], c["n_psi"])
        if c["fine_search"] and c["fine_samples"] > 0 and self.training:
            noise = torch.randn((2, c["fine_samples"]), generator=generator, dtype=torch.float64)
            offsets = torch.round(noise.to(st.device) * (c["fine_std"] * w)).long().T  # [samples, 2]
            # rounded normal draws repeat (about 780 distinct of 1024 at w = 384): score each once
            # (the min is the same; so is its gradient, which amin splits among equal copies)
            pairs = torch.unique(offsets % w, dim=0)
            centres = torch.stack([a * w // c["n_alpha"], p * w // c["n_psi"]], 1)
            score = torch.minimum(score, wts.scores_around(st, self.template, centres, pairs).amin(1))
        return score / w

    def forward(self, snapshot: Tensor, current: Tensor) -> Tensor:
        """``d_min`` ``[B]`` of raw panorama pairs ``[B x c x h x w]`` (snapshot = map image)."""
        return self.feature_distance(self.features(snapshot), self.features(current))

    def recalibrate_batch_norm(self, images: Tensor, batch: int = 16) -> int:
        """Exact batch-norm statistics of the CNN over raw ``images`` ``[N x c x h x w]`` in [0, 1]
        (:func:`vpr.learning.hybrid.cnn.recalibrate_batch_norm`, in chunks of ``batch`` images, each
        moved to the model's device); returns the number of chunks."""
        if batch < 1:
            raise ValueError(f"recalibrate_batch_norm: batch must be >= 1, got {batch}")
        f, dev = self.conf["downsample"], next(self.parameters()).device

        def chunks():
            for i in range(0, len(images), batch):
                x = images[i : i + batch].to(dev)
                yield F.avg_pool2d(x, f) if f > 1 else x

        return recalibrate_batch_norm(self.cnn, chunks())

    # ------------------------------------------------------------------------------- inference
    @torch.no_grad()
    def feature_images(self, images: np.ndarray | Tensor, batch: int = 16) -> np.ndarray:
        """CNN outputs of raw panoramas as float32 ``[N, h', w', 3]`` (eval mode, no gradient)."""
        was = self.training
        self.eval()
        x = images if isinstance(images, Tensor) else images_to_tensor(images)
        dev = next(self.parameters()).device
        out = [
            self.features(x[i : i + batch].to(dev)).permute(0, 2, 3, 1).cpu() for i in range(0, len(x), batch)
        ]
        self.train(was)
        return np.ascontiguousarray(torch.cat(out).numpy(), dtype=np.float32)

    def native_method(self, backend: str = "native", threads: int = 0, fine_search: bool = False,
                      symmetric: bool = False):
        """The holistic method configured for this model's CNN outputs (edge filter off).

        ``fine_search`` (MinWarping): Offermann's fine search with the numpy-seeded draws of
        :class:`vpr.holistic.minwarping.MinWarping` (off by default: the batched kernel path is much faster).
        ``symmetric`` (MinWarping): the symmetric search (both images as snapshot; what the homing
        agents use).
        """
        c = self.conf
        if self.method == "compass":
            from vpr.holistic.compass import CompassParams, VisualCompass

            p = CompassParams(n_planes=c["n_planes"] or 7, distance=c["distance"], edge_filter=False,
                              format=self.feat_fmt)  # fmt: skip
            return VisualCompass(p, backend=backend, threads=threads)
        from vpr.holistic.minwarping import MinWarping, MinWarpingParams

        p = MinWarpingParams(
            n_planes=c["n_planes"] or 9,
            n_alpha=c["n_alpha"],
            n_psi=c["n_psi"],
            fine_search=fine_search,
            symmetric=symmetric,
            fine_samples=c["fine_samples"],
            fine_std=c["fine_std"],
            distance=c["distance"],
            edge_filter=False,
            format=self.feat_fmt,
        )
        return MinWarping(p, backend=backend, threads=threads)
