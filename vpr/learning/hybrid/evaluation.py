"""Evaluation plug-ins: trained hybrid models and the retrieval network in ``panonav evaluate``.

Registered with :mod:`vpr.evaluation.methods` when this module is imported:

- methods ``hybrid-vc``, ``hybrid-mw``, ``hybrid-mw-rpe``: params ``run`` (a hybrid run folder or
  checkpoint, required), ``backend`` (``native`` default: the CNN output feeds the native kernel,
  see the quantisation note in :mod:`vpr.learning.hybrid.models`; ``torch``: the float path), ``device``,
  ``threads``, ``fine_search`` (MinWarping: Offermann's fine search at inference, default off),
  ``symmetric`` (MinWarping: the symmetric search, default off; the homing agents turn it on). The
  kind must match the run (a compass run for ``hybrid-vc``, a triplet MinWarping run for
  ``hybrid-mw``, a pose-trained one for ``hybrid-mw-rpe``).
- method ``cosplace`` (CosPlace without spatial verification: distance ``(1 - cos) / 2``) and
  retrieval stage ``cosplace`` (descriptor similarity, the runner keeps the top K = 10): params
  ``run`` (a retrieval run folder, its best epoch, or checkpoint) or ``weights`` (a user state_dict
  file, with ``backbone``, ``fc_dim``, ``circular``), plus ``device`` and ``circular`` (override).

Each of them contributes report sections through :data:`REPORT_HOOK`
(:func:`vpr.learning.hybrid.figures.report_sections`: paper 000 Fig. 13-15 and 16/18 analogues and the table
of the hybrids against their edge-filtering baselines).

Example experiment entry::

    methods:
      - {name: hybrid-vc, method: hybrid-vc, params: {run: runs/hybrid-vc-small}}
    vpr: {retrieval: {name: cosplace, method: cosplace, params: {run: runs/retrieval-small}}}
"""

from __future__ import annotations

import hashlib
from typing import Any

import numpy as np

from vpr.data.formats import PanoramaFormat
from vpr.evaluation.methods import EvalMethod, PoseEstimate, Retrieval, register_method, register_retrieval

__all__ = ["HybridEvalMethod", "CosPlaceMethod", "CosPlaceRetrieval", "REPORT_HOOK", "retrieval_model"]

#: report hook of every plug-in here (imported by the report only when one of them is evaluated)
REPORT_HOOK = "vpr.learning.hybrid.figures:report_sections"
_KINDS = {
    "hybrid-vc": ("compass", "triplet"),
    "hybrid-mw": ("minwarping", "triplet"),
    "hybrid-mw-rpe": ("minwarping", "pose"),
}


def _check_params(kind: str, params: dict[str, Any], valid: dict[str, Any]) -> dict[str, Any]:
    unknown = sorted(set(params) - set(valid))
    if unknown:
        raise ValueError(
            f"method {kind!r}: unknown parameter(s) {unknown}; valid parameters are {sorted(valid)}"
        )
    return {**valid, **params}


def _key(img: np.ndarray) -> bytes:
    return hashlib.blake2b(np.ascontiguousarray(img).tobytes(), digest_size=16).digest()


class _FeatureCache:
    """Per-image cache of a function of raw panoramas (keyed by the pixels' hash)."""

    def __init__(self, fn, limit: int = 20000) -> None:
        self.fn, self.limit, self.store = fn, limit, {}

    def __call__(self, images: np.ndarray) -> np.ndarray:
        keys = [_key(i) for i in images]
        miss = [n for n, k in enumerate(keys) if k not in self.store]
        if miss:
            if len(self.store) + len(miss) > self.limit:
                self.store.clear()
            for n, f in zip(miss, self.fn(np.stack([images[n] for n in miss])), strict=True):
                self.store[keys[n]] = f
        return np.stack([self.store[k] for k in keys])


class HybridEvalMethod(EvalMethod):
    """A trained hybrid model as an evaluation method (distances and, for MinWarping, poses)."""

    gives_distances = True
    gives_pose = True

    def __init__(self, name: str, kind: str, params: dict[str, Any], fmt: PanoramaFormat) -> None:
        super().__init__(name)
        import torch

        from vpr.learning.hybrid.train import load_hybrid
        from vpr.learning.runs import read_checkpoint

        p = _check_params(
            kind,
            params,
            {"run": None, "backend": "native", "device": "cpu", "threads": 0, "fine_search": False,
             "symmetric": False},
        )
        if not p["run"]:
            raise ValueError(
                f"method {name!r} ({kind}): params.run (a hybrid run folder or checkpoint) is required"
            )
        cfg = read_checkpoint(p["run"], "hybrid")["config"]
        method, objective = _KINDS[kind]
        if (cfg["model"]["method"], cfg["objective"]) != (method, objective):
            raise ValueError(
                f"method {name!r}: {p['run']} is a {cfg['model']['method']} model trained with "
                f"the {cfg['objective']!r} objective; {kind!r} needs {method} / {objective!r}"
            )
        self.model = load_hybrid(p["run"], p["device"])
        if self.model.in_fmt.width != fmt.width or self.model.in_fmt.channels != fmt.channels:
            raise ValueError(
                f"method {name!r}: the model was trained on {self.model.in_fmt.name} panoramas, "
                f"the dataset has {fmt.name}"
            )
        self.gives_bearing = method == "minwarping"
        self.backend, self._torch = p["backend"], torch
        self.impl = self.model.native_method(
            p["backend"] if p["backend"] != "torch" else "torch", p["threads"], p["fine_search"],
            bool(p["symmetric"]),
        )
        self.features = _FeatureCache(self.model.feature_images)
        self.kind, self.run = kind, str(p["run"])

    def clear_cache(self) -> None:
        """Forget the cached CNN outputs (e.g. between homing episodes: every current view is new)."""
        self.features.store.clear()

    def report_extras(self) -> dict[str, Any]:
        """Fig. 16/18 (CNN outputs as RGB) and the table against the edge-filtering baseline."""
        return {"hook": REPORT_HOOK, "type": "hybrid", "kind": self.kind, "run": self.run,
                "baseline": _KINDS[self.kind][0]}  # fmt: skip

    def distances(self, query: np.ndarray, maps: np.ndarray) -> np.ndarray:
        f = self.features(np.concatenate([np.asarray(query)[None], np.asarray(maps)]))
        return np.asarray(self.impl.distances(f[0], f[1:]), dtype=np.float64)

    def estimate(self, snapshot: np.ndarray, current: np.ndarray, timed: bool = False) -> PoseEstimate:
        f = self.features(np.stack([snapshot, current]))
        r = self.impl.estimate(f[0], f[1])
        alpha = float(r.alpha) if self.gives_bearing else float("nan")
        return PoseEstimate(alpha, float(r.psi), float(r.distance))


def retrieval_model(kind: str, params: dict[str, Any]):
    """The retrieval network of a ``cosplace`` method's / stage's params (eval mode)."""
    from vpr.learning.retrieval.model import RetrievalModel, load_retrieval_model, load_user_weights

    p = _check_params(
        kind,
        params,
        {
            "run": None,
            "weights": None,
            "backbone": "resnet18",
            "fc_dim": 512,
            "circular": None,
            "device": "cpu",
        },
    )
    if bool(p["run"]) == bool(p["weights"]):
        raise ValueError(
            f"{kind!r}: give exactly one of params.run (a retrieval run) or params.weights "
            f"(a state_dict file)"
        )
    if p["run"]:
        model = load_retrieval_model(p["run"], p["device"])
    else:
        circ = True if p["circular"] is None else bool(p["circular"])
        model = load_user_weights(RetrievalModel(p["backbone"], p["fc_dim"], circ), p["weights"]).to(
            p["device"]
        )
    if p["circular"] is not None:
        model.set_circular(bool(p["circular"]))
    return model.eval()


class CosPlaceMethod(EvalMethod):
    """CosPlace alone: distance ``(1 - cosine similarity) / 2`` in [0, 1]."""

    gives_distances = True

    def __init__(self, name: str, params: dict[str, Any]) -> None:
        super().__init__(name)
        self.describe = _FeatureCache(retrieval_model("cosplace", params).describe)
        self.params = dict(params)

    def report_extras(self) -> dict[str, Any]:
        """Fig. 13-15: recall@K of the network with and without circular padding."""
        return {"hook": REPORT_HOOK, "type": "retrieval", "params": dict(self.params)}

    def distances(self, query: np.ndarray, maps: np.ndarray) -> np.ndarray:
        d = self.describe(np.concatenate([np.asarray(query)[None], np.asarray(maps)]))
        return np.clip((1.0 - d[1:] @ d[0]) / 2.0, 0.0, 1.0).astype(np.float64)


class CosPlaceRetrieval(Retrieval):
    """Retrieval stage: cosine similarity of the descriptors of every (query, map) pair."""

    name = "cosplace"

    def __init__(self, params: dict[str, Any]) -> None:
        self.describe = _FeatureCache(retrieval_model("cosplace", params).describe)
        self.params = dict(params)

    def report_extras(self) -> dict[str, Any]:
        """Fig. 13-15: recall@K of the network with and without circular padding."""
        return {"hook": REPORT_HOOK, "type": "retrieval", "params": dict(self.params)}

    def similarity(self, queries: np.ndarray, maps: np.ndarray) -> np.ndarray:
        return self.describe(np.asarray(queries)) @ self.describe(np.asarray(maps)).T


def _hybrid_factory(kind: str):
    def factory(name: str, params: dict[str, Any], fmt: PanoramaFormat) -> EvalMethod:
        return HybridEvalMethod(name, kind, params, fmt)

    return factory


for _kind in _KINDS:
    register_method(_kind)(_hybrid_factory(_kind))


@register_method("cosplace")
def _cosplace_method(name: str, params: dict[str, Any], fmt: PanoramaFormat) -> EvalMethod:
    return CosPlaceMethod(name, params)


@register_retrieval("cosplace")
def _cosplace_retrieval(params: dict[str, Any], fmt: PanoramaFormat) -> Retrieval:
    return CosPlaceRetrieval(params)
