"""Method registry: experiment configs name methods by kind, factories build them.

Two kinds of plug-ins, both registered by name so that later methods (hybrid models, sparse
features, learned retrieval) join an experiment through its YAML without touching the runners:

- **methods** (``register_method``): a factory ``(name, params, fmt) -> EvalMethod``; an
  :class:`EvalMethod` estimates relative poses (``estimate``) and/or image distances of one query to
  many map images (``distances``), and says which it can do.
- **retrieval stages** (``register_retrieval``): a factory ``(params, fmt) -> Retrieval``; a
  :class:`Retrieval` scores every (query, map) pair so the runner keeps the top K. ``exhaustive``
  keeps every map image (no retrieval); a learned retriever returns descriptor similarities.

Modules in :data:`PLUGIN_MODULES` (``vpr.learning.hybrid.evaluation``: hybrid models, CosPlace;
``vpr.features.evaluation``: the sparse-feature baselines) register
their kinds when imported; they are imported the first time a config names a kind not yet known. A
config may also name a factory directly as ``method: "package.module:factory"`` (imported when the
experiment runs), so a new method needs no change here at all.

Built-in methods: ``minwarping`` (:class:`vpr.holistic.minwarping.MinWarping`) and ``compass``
(:class:`vpr.holistic.compass.VisualCompass`); their ``params`` are the fields of
:class:`~vpr.holistic.minwarping.MinWarpingParams` / :class:`~vpr.holistic.compass.CompassParams`
(unknown keys are rejected with the valid list) plus the runtime options ``backend``, ``device``
and ``threads`` and, for MinWarping, ``preset``. ``format`` is filled in from the dataset.
``downsample: f`` (default 1) runs either method on ``f x f`` average-pooled panoramas, the pooling
a hybrid model with ``model.downsample: f`` applies before its CNN, so a half-resolution hybrid can
be compared with its baseline at the same resolution (``n_alpha`` / ``n_psi`` must then divide the
pooled width).
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from vpr.checks import check_panorama, check_panorama_batch
from vpr.data.angles import column_angle
from vpr.data.formats import FORMATS, PanoramaFormat
from vpr.evaluation.config import MethodConfig
from vpr.holistic.preprocessing import as_hwc, average_pool

__all__ = ["PoseEstimate", "EvalMethod", "Retrieval", "register_method", "register_retrieval",
           "method_kinds", "retrieval_kinds", "build_method", "build_retrieval", "import_hook"]


@dataclass(frozen=True)
class PoseEstimate:
    """One relative-pose estimate of a current view C w.r.t. a snapshot S (DESIGN.md conventions).

    Attributes:
        alpha: bearing of C in S's frame, radians (NaN if the method gives none, e.g. a compass).
        psi: relative orientation ``yaw_C - yaw_S``, radians.
        distance: the method's image distance in [0, 1].
        stage_ms: wall-clock milliseconds per stage (empty unless timed).
        failed: the method gave no estimate (e.g. too few feature matches); the metrics count the
            pair as a failure with the largest error (pi) instead of leaving it out.
    """

    alpha: float
    psi: float
    distance: float
    stage_ms: dict[str, float] = field(default_factory=dict)
    failed: bool = False


class EvalMethod:
    """A configured method as the runners see it. Subclasses override what they can do.

    Attributes:
        name: display name (from the config).
        gives_bearing: ``estimate`` returns a bearing ``alpha``.
        gives_pose: ``estimate`` is implemented.
        gives_distances: ``distances`` is implemented.
        stages: names of the stages ``estimate(..., timed=True)`` reports, in table order.
        input_format: the stored image format the method reads (e.g. ``"fisheye"``) when it is not
            the experiment's panorama format; the runners pass that format's image of each view.
    """

    gives_bearing = False
    gives_pose = False
    gives_distances = False
    stages: tuple[str, ...] = ()
    input_format: str | None = None

    def __init__(self, name: str) -> None:
        self.name = name

    def prepare(self, metadata: dict[str, Any]) -> None:
        """Called once with the dataset's ``metadata.json`` before any image (e.g. its camera)."""

    def estimate(self, snapshot: np.ndarray, current: np.ndarray, timed: bool = False) -> PoseEstimate:
        """Relative pose of ``current`` w.r.t. ``snapshot`` (raw panoramas of the dataset format)."""
        raise NotImplementedError(f"method {self.name!r} does not estimate poses")

    def report_extras(self) -> dict[str, Any] | None:
        """What this method adds to the report beyond the shared tables (None: nothing).

        A plug-in returns a mapping with ``"hook"`` (``"package.module:function"``) plus its own
        data; the report imports each distinct hook only then and calls it once with every item
        naming it (see :func:`vpr.evaluation.report_vpr.write_vpr_report`), so a report of built-in
        methods alone imports no plug-in code.
        """
        return None

    def distances(self, query: np.ndarray, maps: np.ndarray) -> np.ndarray:
        """float ``[N]`` distances of ``query [h, w(, c)]`` to ``maps [N, h, w(, c)]``.

        Smaller = more similar (the runners use ``similarity = -distance``); the holistic methods
        give values in [0, 1], a plug-in (e.g. a negated alignment score) may use any finite range.
        """
        raise NotImplementedError(f"method {self.name!r} does not compute image distances")


class Retrieval:
    """A retrieval stage: similarity of every query to every map image (larger = more similar)."""

    name = "retrieval"
    exhaustive = False

    def similarity(self, queries: np.ndarray, maps: np.ndarray) -> np.ndarray:
        """float ``[n_query, n_map]`` retrieval similarities of raw panoramas ``[n, h, w(, c)]``."""
        raise NotImplementedError

    def report_extras(self) -> dict[str, Any] | None:
        """Report contributions of the retrieval stage (see :meth:`EvalMethod.report_extras`)."""
        return None


MethodFactory = Callable[[str, dict[str, Any], PanoramaFormat], EvalMethod]
RetrievalFactory = Callable[[dict[str, Any], PanoramaFormat], Retrieval]
#: modules that register further kinds when imported (loaded on the first unknown kind)
PLUGIN_MODULES: tuple[str, ...] = ("vpr.learning.hybrid.evaluation", "vpr.features.evaluation")
_METHODS: dict[str, MethodFactory] = {}
_RETRIEVALS: dict[str, RetrievalFactory] = {}


def register_method(kind: str) -> Callable[[MethodFactory], MethodFactory]:
    """Decorator: register ``factory(name, params, fmt) -> EvalMethod`` under ``kind``."""
    def deco(factory: MethodFactory) -> MethodFactory:
        _METHODS[kind] = factory
        return factory
    return deco


def register_retrieval(kind: str) -> Callable[[RetrievalFactory], RetrievalFactory]:
    """Decorator: register ``factory(params, fmt) -> Retrieval`` under ``kind``."""
    def deco(factory: RetrievalFactory) -> RetrievalFactory:
        _RETRIEVALS[kind] = factory
        return factory
    return deco


def method_kinds() -> list[str]:
    """Registered method kinds (plug-in modules included)."""
    _load_plugins()
    return sorted(_METHODS)


def retrieval_kinds() -> list[str]:
    """Registered retrieval kinds (plug-in modules included)."""
    _load_plugins()
    return sorted(_RETRIEVALS)


def _import_factory(path: str, what: str) -> Callable[..., Any]:
    """The callable named by ``"package.module:factory"``."""
    module, _, attr = path.partition(":")
    try:
        factory = getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as err:
        raise ValueError(f"{what}: cannot load factory {path!r}: {err}") from None
    if not callable(factory):
        raise ValueError(f"{what}: {path!r} is not callable")
    return factory


def import_hook(path: str, what: str) -> Callable[..., Any]:
    """The callable named by ``"package.module:function"`` (e.g. a plug-in's report hook)."""
    return _import_factory(path, what)


def _load_plugins() -> None:
    """Import :data:`PLUGIN_MODULES` (each registers its kinds on import); missing ones are skipped."""
    for module in PLUGIN_MODULES:
        try:
            importlib.import_module(module)
        except ModuleNotFoundError as err:
            if err.name is None or not module.startswith(err.name):
                raise


def build_method(cfg: MethodConfig, fmt: PanoramaFormat) -> EvalMethod:
    """Build the method of ``cfg`` for panoramas of ``fmt``; unknown kinds list the valid ones."""
    if ":" in cfg.method:
        return _import_factory(cfg.method, f"method {cfg.name!r}")(cfg.name, dict(cfg.params), fmt)
    if cfg.method not in _METHODS:
        _load_plugins()
    if cfg.method not in _METHODS:
        raise ValueError(f"method {cfg.name!r}: unknown method kind {cfg.method!r}; registered kinds: "
                         f"{', '.join(method_kinds())} (or 'package.module:factory')")
    return _METHODS[cfg.method](cfg.name, dict(cfg.params), fmt)


def build_retrieval(cfg: MethodConfig, fmt: PanoramaFormat) -> Retrieval:
    """Build the retrieval stage of ``cfg``; unknown kinds list the valid ones."""
    if ":" in cfg.method:
        return _import_factory(cfg.method, f"retrieval {cfg.name!r}")(dict(cfg.params), fmt)
    if cfg.method not in _RETRIEVALS:
        _load_plugins()
    if cfg.method not in _RETRIEVALS:
        raise ValueError(f"retrieval {cfg.name!r}: unknown retrieval kind {cfg.method!r}; registered "
                         f"kinds: {', '.join(retrieval_kinds())} (or 'package.module:factory')")
    return _RETRIEVALS[cfg.method](dict(cfg.params), fmt)


# ------------------------------------------------------------------------------- built-ins
_RUNTIME_KEYS = ("backend", "device", "threads")  # runtime options of the holistic methods


def _geometry_params(params: dict[str, Any], fmt: PanoramaFormat) -> dict[str, Any]:
    """Fill in the dataset's format unless the config sets it: a built-in format by name, a
    dataset's own geometry (an imported database) as the format itself."""
    out = dict(params)
    out.setdefault("format", fmt.name if fmt.name in FORMATS else fmt)
    return out


def _ms(t0: float) -> float:
    return (time.perf_counter() - t0) * 1e3


class _HolisticMethod(EvalMethod):
    """Shared adapter of the Visual Compass and MinWarping (same geometry and batch API)."""

    gives_pose = True
    gives_distances = True

    def __init__(self, name: str, impl: Any) -> None:
        super().__init__(name)
        self.impl = impl

    def preprocess_ms(self, image: np.ndarray) -> float:
        """Wall-clock milliseconds to validate and preprocess one raw panorama."""
        t0 = time.perf_counter()
        self.impl.geometry.image("image", image)
        return _ms(t0)

    def distances(self, query: np.ndarray, maps: np.ndarray) -> np.ndarray:
        return np.asarray(self.impl.distances(query, maps), dtype=np.float64)


class CompassMethod(_HolisticMethod):
    """Visual Compass: orientation only (``alpha`` is NaN)."""

    stages = ("preprocessing", "compass")

    def estimate(self, snapshot: np.ndarray, current: np.ndarray, timed: bool = False) -> PoseEstimate:
        stage: dict[str, float] = {}
        if timed:
            stage["preprocessing"] = self.preprocess_ms(current)
        t0 = time.perf_counter()
        r = self.impl.estimate(snapshot, current)
        if timed:
            stage["compass"] = _ms(t0)
        return PoseEstimate(float("nan"), float(r.psi), float(r.distance), stage)


class MinWarpingMethod(_HolisticMethod):
    """MinWarping: bearing, orientation and distance.

    Timed estimates split the work like paper 001 Table 9: preprocessing of one image (the
    "unfolding / preprocessing" row), the scale-plane stack ("column distances") and the search.
    The split times the backend's ``stack`` and ``Stack.search``; with the symmetric or fine
    search on, everything after the preprocessing is timed together as "search".
    """

    gives_bearing = True
    stages = ("preprocessing", "column distances", "search")

    def estimate(self, snapshot: np.ndarray, current: np.ndarray, timed: bool = False) -> PoseEstimate:
        if not timed:
            r = self.impl.estimate(snapshot, current)
            return PoseEstimate(float(r.alpha), float(r.psi), float(r.distance))
        stage = {"preprocessing": self.preprocess_ms(current)}
        s, c = self.impl.geometry.pair(snapshot, current)
        prm = self.impl.params
        if prm.symmetric or prm.fine_search:
            t0 = time.perf_counter()
            r = self.impl.estimate_preprocessed(s, c)
            stage["column distances"], stage["search"] = float("nan"), _ms(t0)
            return PoseEstimate(float(r.alpha), float(r.psi), float(r.distance), stage)
        t0 = time.perf_counter()
        stack = self.impl.backend.stack(s, c)
        stage["column distances"] = _ms(t0)
        t0 = time.perf_counter()
        r = stack.search(self.impl.keep_psi, False)
        stage["search"] = _ms(t0)
        w = self.impl.width
        alpha, psi = float(column_angle(r.alpha_col, w)), float(column_angle(r.psi_col, w))
        return PoseEstimate(alpha, psi, r.distance, stage)


class PooledMethod(EvalMethod):
    """A holistic method run on ``factor x factor`` average-pooled panoramas (``params.downsample``).

    The raw panoramas (``raw`` format) are validated, pooled to float32 ``[h/f, w/f, c]`` with
    :func:`vpr.holistic.preprocessing.average_pool` and handed to ``inner``, which was built for
    ``raw.pooled(factor)``. Timed estimates add the pooling of one image to ``"preprocessing"``.
    """

    def __init__(self, inner: _HolisticMethod, raw: PanoramaFormat, factor: int) -> None:
        super().__init__(inner.name)
        self.inner, self.raw, self.factor = inner, raw, int(factor)
        self.gives_bearing, self.gives_pose = inner.gives_bearing, inner.gives_pose
        self.gives_distances, self.stages = inner.gives_distances, inner.stages

    def _check(self, name: str, image: object) -> np.ndarray:
        return check_panorama(name, image, height=self.raw.height, width=self.raw.width, unit_range=True)

    def estimate(self, snapshot: np.ndarray, current: np.ndarray, timed: bool = False) -> PoseEstimate:
        s = average_pool(as_hwc(self._check("snapshot", snapshot)), self.factor)
        t0 = time.perf_counter()
        c = average_pool(as_hwc(self._check("current", current)), self.factor)
        pool_ms = _ms(t0)
        r = self.inner.estimate(s, c, timed)
        if not timed:
            return r
        stage = dict(r.stage_ms)
        stage["preprocessing"] = stage.get("preprocessing", 0.0) + pool_ms
        return PoseEstimate(r.alpha, r.psi, r.distance, stage, r.failed)

    def distances(self, query: np.ndarray, maps: np.ndarray) -> np.ndarray:
        q = self._check("query", query)
        m = check_panorama_batch("maps", maps, like=q, unit_range=True)
        m = m if m.ndim == 4 else m[..., None]
        return self.inner.distances(average_pool(as_hwc(q), self.factor), average_pool(m, self.factor))


def _holistic(
    name: str, params: dict[str, Any], fmt: PanoramaFormat, build: Callable[[dict[str, Any]], _HolisticMethod]
) -> EvalMethod:
    """``build(params with the format filled in)``, on pooled panoramas when ``downsample`` > 1."""
    values = dict(params)
    factor = values.pop("downsample", 1)
    if isinstance(factor, bool) or not isinstance(factor, int) or factor < 1:
        raise ValueError(f"method {name!r}: 'downsample' must be a positive integer, got {factor!r}")
    if factor == 1:
        return build(_geometry_params(values, fmt))
    fixed = sorted({"format", "elevations"} & set(values))
    if fixed:
        raise ValueError(f"method {name!r}: 'downsample' pools the dataset's own format; drop {fixed}")
    try:
        pooled = fmt.pooled(factor)
    except ValueError as err:
        raise ValueError(f"method {name!r}: 'downsample': {err}") from None
    return PooledMethod(build({**values, "format": pooled}), fmt, factor)


def _split_runtime(params: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """A method's config ``params`` -> (method parameters, runtime options)."""
    runtime = {k: params[k] for k in _RUNTIME_KEYS if k in params}
    return {k: v for k, v in params.items() if k not in _RUNTIME_KEYS}, runtime


@register_method("minwarping")
def _minwarping(name: str, params: dict[str, Any], fmt: PanoramaFormat) -> EvalMethod:
    from vpr.holistic.geometry import params_from_dict
    from vpr.holistic.minwarping import PRESETS, MinWarping, MinWarpingParams

    def build(filled: dict[str, Any]) -> MinWarpingMethod:
        values, runtime = _split_runtime(filled)
        preset = values.pop("preset", "default")
        if preset not in PRESETS:
            raise ValueError(
                f"method {name!r}: unknown MinWarping preset {preset!r}; valid: {sorted(PRESETS)}"
            )
        p = params_from_dict(MinWarpingParams, values, base=PRESETS[preset])
        return MinWarpingMethod(name, MinWarping(p, **runtime))

    return _holistic(name, params, fmt, build)


@register_method("compass")
def _compass(name: str, params: dict[str, Any], fmt: PanoramaFormat) -> EvalMethod:
    from vpr.holistic.compass import CompassParams, VisualCompass
    from vpr.holistic.geometry import params_from_dict

    def build(filled: dict[str, Any]) -> CompassMethod:
        values, runtime = _split_runtime(filled)
        return CompassMethod(name, VisualCompass(params_from_dict(CompassParams, values), **runtime))

    return _holistic(name, params, fmt, build)


@register_retrieval("exhaustive")
def _exhaustive(params: dict[str, Any], fmt: PanoramaFormat) -> Retrieval:
    if params:
        raise ValueError(f"retrieval 'exhaustive' takes no parameters, got {sorted(params)}")
    return ExhaustiveRetrieval()


class ExhaustiveRetrieval(Retrieval):
    """No retrieval: every map image is a candidate (all similarities equal)."""

    name = "exhaustive"
    exhaustive = True

    def similarity(self, queries: np.ndarray, maps: np.ndarray) -> np.ndarray:
        return np.zeros((len(queries), len(maps)))
