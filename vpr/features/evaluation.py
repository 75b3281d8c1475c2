"""The sparse-feature baselines as ``panonav evaluate`` methods (registered on import).

Method kinds: ``features`` (every :class:`~vpr.features.pipeline.FeatureParams` key as a param,
plus ``preset``) and one kind per preset name (``orb500-2pt``, ``orb1500-2pt``, ``sift-2pt``,
``sift-5pt``, ``brisk-2pt``, ``akaze-2pt``, ``surf-2pt``, ``aliked-lg-5pt``, ...; see
:data:`~vpr.features.pipeline.PRESETS`) whose params override the preset. Extra params:

- ``input``: ``fisheye`` (the raw image through the dataset's camera model, paper 001; the default
  of the OpenCV presets) or ``panorama`` (the experiment's unfolded format; the default of the
  learned presets: paper 000 matches on the unfolded sphere section, and ALIKED's deformable
  convolutions take about 10 s per 480 x 480 fisheye image on one core here);
- ``score``: ``alignment`` (default) or ``inliers`` -- the VPR distance is minus the score
  (paper 000 Fig. 17 / 20).

Example::

    methods:
      - {name: sift-2pt, method: sift-2pt}
      - {name: aliked-lg-5pt-inliers, method: aliked-lg-5pt, params: {score: inliers}}

Features of each image are computed once and cached (keyed by the pixels' hash and the extractor
settings, shared by the methods that use the same extractor); pair results are cached too, so that
an inlier-scored and an alignment-scored entry of the same pipeline share the work. Timed
estimates (the runtime tables) re-extract the current image, paper 001's "homing" scenario:
extraction of one image (the snapshot's features are stored) + matching + RANSAC. They run on one
core as the paper's (Section 2.4.2): OpenCV's and the BLAS library's thread pools are limited to
one thread for the call (:func:`one_core`).
"""

from __future__ import annotations

import hashlib
from collections import Counter
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import cv2
import numpy as np
from threadpoolctl import threadpool_limits

from vpr.data.camera_models import camera_from_metadata
from vpr.data.formats import PanoramaFormat
from vpr.evaluation.methods import EvalMethod, PoseEstimate, register_method
from vpr.features.pipeline import PRESETS, FeatureParams, FeaturePipeline, ImageFeatures, PairResult
from vpr.features.scores import SCORES, inlier_score

__all__ = ["FeatureEvalMethod", "REPORT_HOOK", "STAGES", "one_core"]

REPORT_HOOK = "vpr.features.report:report_sections"
STAGES = ("detection/extraction", "matching", "RANSAC")
INPUTS = ("fisheye", "panorama")
_PAIR_CACHE: dict[tuple, PairResult] = {}
_PAIR_CACHE_LIMIT = 200_000
_FEATURE_CACHE: dict[tuple, ImageFeatures] = {}   # shared by methods with the same extractor
_FEATURE_CACHE_LIMIT = 20_000


@contextmanager
def one_core() -> Iterator[None]:
    """Run the body with OpenCV and BLAS (numpy's matrix products) on one thread each; the
    previous thread counts come back afterwards."""
    before = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        with threadpool_limits(limits=1):
            yield
    finally:
        cv2.setNumThreads(before)


def _key(img: np.ndarray) -> bytes:
    return hashlib.blake2b(np.ascontiguousarray(img).tobytes(), digest_size=16).digest()


class FeatureEvalMethod(EvalMethod):
    """A feature pipeline as an evaluation method (poses, distances, report extras)."""

    gives_pose = True
    gives_bearing = True
    gives_distances = True
    stages = STAGES

    def __init__(self, name: str, preset: str | None, params: dict[str, Any], fmt: PanoramaFormat) -> None:
        super().__init__(name)
        p = dict(params)
        learned = "lightglue" in (PRESETS.get(preset or "", {}).get("matcher"), p.get("matcher"))
        source = p.pop("input", "panorama" if learned else "fisheye")
        score = p.pop("score", "alignment")
        if source not in INPUTS:
            raise ValueError(f"method {name!r}: params.input must be one of {list(INPUTS)}, got {source!r}")
        if score not in SCORES:
            raise ValueError(f"method {name!r}: params.score must be one of {list(SCORES)}, got {score!r}")
        self.params = FeatureParams.from_dict({**PRESETS.get(preset or "", {}), **p}, f"method {name!r}")
        self.preset, self.score, self.fmt = preset, score, fmt
        self.input_format = "fisheye" if source == "fisheye" else None
        self.pipeline: FeaturePipeline | None = None
        if source == "panorama":
            self.pipeline = FeaturePipeline(self.params, fmt=fmt)
        self.n_features: dict[bytes, int] = {}
        self.pair_stats: list[tuple[int, int, bool]] = []   # (matches, inliers, ok) per estimate
        self.reasons: Counter[str] = Counter()

    def prepare(self, metadata: dict[str, Any]) -> None:
        """Build the pipeline with the dataset's camera model (raw fisheye input)."""
        if self.input_format is None:
            return
        self.pipeline = FeaturePipeline(self.params, camera=camera_from_metadata(metadata.get("camera")))

    def _pipe(self) -> FeaturePipeline:
        if self.pipeline is None:
            raise ValueError(f"method {self.name!r}: the fisheye camera is unknown; the runner calls "
                             f"prepare(metadata) with the dataset's metadata.json first")
        return self.pipeline

    def image_features(self, image: np.ndarray, fresh: bool = False) -> tuple[bytes, ImageFeatures]:
        """``(key, features)`` of one image (cached unless ``fresh``)."""
        k = _key(image)
        p = self.params
        ck = (p.extractor, p.max_keypoints, p.min_elevation_deg, self.input_format or self.fmt.name, k)
        f = None if fresh else _FEATURE_CACHE.get(ck)
        if f is None:
            f = self._pipe().image_features(image)
            if not fresh:
                if len(_FEATURE_CACHE) > _FEATURE_CACHE_LIMIT:
                    _FEATURE_CACHE.clear()
                _FEATURE_CACHE[ck] = f
        self.n_features[k] = len(f.features)
        return k, f

    def pair(self, snapshot: np.ndarray, current: np.ndarray, fresh: bool = False
             ) -> tuple[PairResult, float]:
        """Pair result of two images and the current image's extraction ms."""
        ks, fs = self.image_features(snapshot)
        kc, fc = self.image_features(current, fresh)
        ck = (self.params, id(self._pipe()) if fresh else 0, ks, kc)
        r = None if fresh else _PAIR_CACHE.get(ck)
        if r is None:
            r = self._pipe().pair(fs, fc)
            if not fresh:
                if len(_PAIR_CACHE) > _PAIR_CACHE_LIMIT:
                    _PAIR_CACHE.clear()
                _PAIR_CACHE[ck] = r
        return r, fc.ms

    def _score(self, r: PairResult) -> float:
        return r.alignment if self.score == "alignment" else inlier_score(r.pose)

    def estimate(self, snapshot: np.ndarray, current: np.ndarray, timed: bool = False) -> PoseEstimate:
        if timed:
            self.image_features(snapshot)   # stored beforehand (homing), outside the timed calls
            with one_core():
                r, ms = self.pair(snapshot, current, fresh=True)
        else:
            r, ms = self.pair(snapshot, current)
        if not timed:
            self.pair_stats.append((r.n_matches, r.n_inliers, r.ok))
            if not r.ok:
                self.reasons[r.reason] += 1
        stage = {"detection/extraction": ms, **r.stage_ms} if timed else {}
        return PoseEstimate(r.pose.alpha, r.pose.psi, -self._score(r), stage, failed=not r.ok)

    def distances(self, query: np.ndarray, maps: np.ndarray) -> np.ndarray:
        return np.array([-self._score(self.pair(m, query)[0]) for m in maps], dtype=np.float64)

    def report_extras(self) -> dict[str, Any]:
        stats = np.array(self.pair_stats, dtype=np.float64).reshape(-1, 3)
        feats = np.array(list(self.n_features.values()), dtype=np.float64)
        return {"hook": REPORT_HOOK, "preset": self.preset, "params": self.params.to_dict(),
                "input": self.input_format or self.fmt.name, "score": self.score,
                "features": feats.tolist(), "matches": stats[:, 0].tolist(),
                "inliers": stats[:, 1].tolist(), "failures": dict(self.reasons),
                "pairs": int(stats.shape[0])}


def _factory(preset: str | None):
    def build(name: str, params: dict[str, Any], fmt: PanoramaFormat) -> EvalMethod:
        p = dict(params)
        pre = p.pop("preset", preset)
        if pre is not None and pre not in PRESETS:
            raise ValueError(f"method {name!r}: unknown feature preset {pre!r}; valid: {sorted(PRESETS)}")
        return FeatureEvalMethod(name, pre, p, fmt)
    return build


register_method("features")(_factory(None))
for _preset in PRESETS:
    register_method(_preset)(_factory(_preset))
