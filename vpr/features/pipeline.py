"""One sparse-feature relative-pose pipeline: detect, match, bearings, RANSAC, score.

:class:`FeatureParams` holds every setting (defaults: paper 001, Tables B.20-B.23 and Section
2.3); :data:`PRESETS` names the papers' combinations (``orb500-2pt`` ... ``aliked-lg-5pt``).
:class:`FeaturePipeline` runs them on raw fisheye images (bearings through the dataset's camera
model, the paper's detection mask: the disc above the horizon) or on unfolded panoramas.

Bad input never raises inside :meth:`FeaturePipeline.pair`: an image that does not fit the camera
mask, zero features or fewer matches than a minimal sample give a :class:`PairResult` with
``ok=False`` and a ``reason`` (the evaluation counts it as a failure).
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, fields

import numpy as np

from vpr.data.camera_models import CameraModel
from vpr.data.formats import PanoramaFormat
from vpr.features.extractors import EXTRACTORS, Extractor, Features
from vpr.features.geometry import fisheye_bearings, fisheye_mask, mask_roi, panorama_bearings
from vpr.features.learned import LEARNED, LearnedExtractor, LightGlueMatcher
from vpr.features.matching import MATCHERS, match_features
from vpr.features.ransac import RansacParams, RelativePose, estimate_relative_pose
from vpr.features.scores import alignment_score

__all__ = ["FeatureParams", "PRESETS", "FeaturePipeline", "ImageFeatures", "PairResult"]


@dataclass(frozen=True)
class FeatureParams:
    """Settings of one feature pipeline.

    Attributes:
        extractor: an OpenCV extractor (``orb500``, ``orb1500``, ``sift``, ``brisk``, ``akaze``,
            ``surf``) or a learned one (``aliked``, ``disk``).
        matcher: ``cross`` (mutual nearest neighbours, paper 001), ``ratio`` (Lowe) or
            ``lightglue`` (learned extractors only).
        ratio: Lowe ratio for ``matcher="ratio"``.
        solver, max_iterations, confidence, epsilon, refine: RANSAC (:class:`RansacParams`).
        min_elevation_deg: fisheye detection mask: pixels seeing below this elevation are left out
            (0 = the horizon, paper 001).
        max_keypoints: limit of the learned extractors.
        seed: RANSAC sampling seed.
    """

    extractor: str = "sift"
    matcher: str = "cross"
    ratio: float = 0.8
    solver: str = "2pt"
    max_iterations: int = 1000
    confidence: float = 0.99
    epsilon: float = 3e-5
    refine: bool = False
    min_elevation_deg: float = 0.0
    max_keypoints: int = 2048
    seed: int = 0

    def __post_init__(self) -> None:
        if self.extractor not in EXTRACTORS and self.extractor not in LEARNED:
            raise ValueError(f"extractor must be one of {list(EXTRACTORS) + sorted(LEARNED)}, got "
                             f"{self.extractor!r}")
        valid = (*MATCHERS, "lightglue")
        if self.matcher not in valid:
            raise ValueError(f"matcher must be one of {list(valid)}, got {self.matcher!r}")
        if (self.matcher == "lightglue") != (self.extractor in LEARNED):
            raise ValueError(f"matcher 'lightglue' goes with the learned extractors {sorted(LEARNED)} "
                             f"and only with them; got extractor {self.extractor!r} with matcher "
                             f"{self.matcher!r}")
        if not -90.0 < self.min_elevation_deg < 90.0:
            raise ValueError(f"min_elevation_deg must lie in (-90, 90), got {self.min_elevation_deg}")
        self.ransac()  # validates

    def ransac(self) -> RansacParams:
        """The RANSAC part of the settings."""
        return RansacParams(solver=self.solver, max_iterations=self.max_iterations,
                            confidence=self.confidence, epsilon=self.epsilon, refine=self.refine)

    @classmethod
    def from_dict(cls, params: dict, what: str = "feature params") -> FeatureParams:
        """Build from a mapping; unknown keys raise ``ValueError`` listing the valid ones."""
        valid = {f.name for f in fields(cls)}
        unknown = sorted(set(params) - valid)
        if unknown:
            raise ValueError(f"{what}: unknown parameter(s) {unknown}; valid: {sorted(valid)}")
        return cls(**params)

    def to_dict(self) -> dict:
        """Plain dict of the settings."""
        return asdict(self)


#: the papers' combinations (paper 001: ORB-500/1500, SIFT, SURF, BRISK with two-point and
#: five-point RANSAC; AKAZE added; paper 000's SuperPoint + SphereGlue -> ALIKED + LightGlue)
PRESETS: dict[str, dict] = {
    **{f"{e}-{s}": {"extractor": e, "solver": s}
       for e in ("orb500", "orb1500", "sift", "brisk", "akaze", "surf") for s in ("2pt", "5pt")},
    **{f"{e}-lg-{s}": {"extractor": e, "matcher": "lightglue", "solver": s}
       for e in ("aliked", "disk") for s in ("2pt", "5pt")},
}


@dataclass(frozen=True)
class ImageFeatures:
    """Features of one image with their bearings (float64 ``[n, 3]``) and extraction time (ms)."""

    features: Features
    bearings: np.ndarray
    ms: float
    reason: str = ""


@dataclass(frozen=True)
class PairResult:
    """Result of one image pair.

    Attributes:
        pose: the RANSAC result (``pose.ok`` False: no estimate).
        n_matches: matched features.
        alignment: paper 000's alignment score (larger = more similar; the worst value without an
            estimate).
        reason: why there is no estimate ('' if there is one).
        stage_ms: ``{"matching", "RANSAC"}`` wall-clock milliseconds.
    """

    pose: RelativePose
    n_matches: int
    alignment: float
    reason: str
    stage_ms: dict[str, float]

    @property
    def ok(self) -> bool:
        return self.pose.ok

    @property
    def n_inliers(self) -> int:
        return self.pose.n_inliers


class FeaturePipeline:
    """Detect, describe, match and estimate with the settings of :class:`FeatureParams`.

    Args:
        params: the settings.
        camera: the fisheye model of raw images (bearings and mask), or None with ``fmt``.
        fmt: the panorama format of unfolded images (used when ``camera`` is None).
        threads: torch threads of the learned extractors (0: torch's setting).

    Raises:
        ValueError: neither ``camera`` nor ``fmt``, or an extractor / weights that are not installed.
    """

    def __init__(self, params: FeatureParams, camera: CameraModel | None = None,
                 fmt: PanoramaFormat | None = None, threads: int = 0) -> None:
        if camera is None and fmt is None:
            raise ValueError("FeaturePipeline needs a camera model (raw fisheye images) or a panorama format")
        self.params, self.camera, self.fmt = params, camera, fmt
        if params.extractor in LEARNED:
            self.extract = LearnedExtractor(params.extractor, params.max_keypoints, threads)
            self.lightglue = LightGlueMatcher(self.extract.lightglue_features)
        else:
            self.extract, self.lightglue = Extractor(params.extractor), None
        self.mask = None if camera is None else fisheye_mask(camera, params.min_elevation_deg)
        self.shape = (self.mask.shape if camera is not None else (fmt.height, fmt.width))
        # raw fisheye images: detect inside the mask's bounding box only (see mask_roi)
        self.roi = None if self.mask is None or not self.mask.any() else mask_roi(self.mask)
        self._roi_mask = None if self.roi is None else np.ascontiguousarray(self.mask[self.roi])
        self._ransac = params.ransac()

    def image_features(self, image: np.ndarray) -> ImageFeatures:
        """Features and bearings of one image; a wrong-sized image gives none (with a reason)."""
        img = np.asarray(image)
        t0 = time.perf_counter()
        if img.shape[:2] != self.shape:
            empty = Features(np.zeros((0, 2)), np.zeros((0, 0), np.float32), False)
            return ImageFeatures(empty, np.zeros((0, 3)), 0.0,
                                 f"image {img.shape[:2]} does not fit the {self.shape} mask/format")
        if self.roi is None:
            f = self.extract(img, self.mask)
        else:  # keypoints back in full-frame pixels
            rows, cols = self.roi
            f = self.extract(img[rows, cols], self._roi_mask)
            f = Features(f.keypoints + [cols.start, rows.start], f.descriptors, f.binary)
        b = (fisheye_bearings(self.camera, f.keypoints) if self.camera is not None
             else panorama_bearings(self.fmt, f.keypoints))
        return ImageFeatures(f, b, (time.perf_counter() - t0) * 1e3, "" if len(f) else "no features")

    def pair(self, snapshot: ImageFeatures, current: ImageFeatures) -> PairResult:
        """Match two images' features and estimate C's pose w.r.t. S (never raises on bad data)."""
        t0 = time.perf_counter()
        if snapshot.reason or current.reason:
            m = np.zeros((0, 2), np.int64)
        elif self.lightglue is not None:
            w, h = self.shape[1], self.shape[0]
            m = self.lightglue(snapshot.features, current.features, (w, h))
        else:
            m = match_features(snapshot.features, current.features, self.params.matcher, self.params.ratio)
        t1 = time.perf_counter()
        x1, x2 = snapshot.bearings[m[:, 0]], current.bearings[m[:, 1]]
        pose = estimate_relative_pose(x1, x2, self._ransac, self.params.seed)
        t2 = time.perf_counter()
        reason = snapshot.reason or current.reason or pose.reason
        score = alignment_score(x1, x2, pose)
        return PairResult(pose, int(m.shape[0]), score, reason,
                          {"matching": (t1 - t0) * 1e3, "RANSAC": (t2 - t1) * 1e3})
