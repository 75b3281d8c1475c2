"""Local-feature extractors from OpenCV, with paper 001's settings (Tables B.20-B.23).

``make_extractor(name)`` builds one of :data:`EXTRACTORS`: ``orb500`` / ``orb1500`` (ORB, Harris
scoring, 8 levels, scale 1.2, edge threshold and patch 31: the OpenCV defaults but the number of
features), ``sift`` (OpenCV defaults, unlimited features), ``brisk`` (threshold 30, 3 octaves,
pattern scale 1), ``akaze`` (OpenCV defaults) and ``surf`` (Hessian threshold 350, 4 octaves, 2
layers, 128-D, rotation invariant). Which of them exist depends on the installed OpenCV:
OpenCV 5 moved BRISK, AKAZE and (non-free) SURF out of the main wheel into ``opencv_contrib``;
:func:`available_extractors` lists those this OpenCV has, and asking for another one raises a
``ValueError`` that says so.

An extractor takes an 8-bit grey or RGB image plus an optional uint8 mask (detect where 255) and
returns :class:`Features`: keypoint pixel positions ``(u, v)`` (float64 ``[n, 2]``; for a fisheye
image OpenCV's ``(x, y)`` = column, row) and descriptors (uint8 ``[n, bytes]`` for binary
descriptors, float32 ``[n, d]`` otherwise). Zero features is a valid result (``n = 0``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import cv2
import numpy as np

__all__ = ["Features", "Extractor", "EXTRACTORS", "available_extractors", "make_extractor", "to_grey"]


@dataclass(frozen=True)
class Features:
    """Keypoints and descriptors of one image.

    Attributes:
        keypoints: float64 ``[n, 2]`` pixel positions ``(u, v)`` (column, row).
        descriptors: ``[n, d]`` uint8 (binary, ``binary=True``) or float32.
        binary: descriptors are bit strings compared by Hamming distance.
    """

    keypoints: np.ndarray
    descriptors: np.ndarray
    binary: bool

    def __len__(self) -> int:
        return int(self.keypoints.shape[0])


def to_grey(image: np.ndarray) -> np.ndarray:
    """uint8 ``[h, w]`` grey image of uint8 ``[h, w]`` / ``[h, w, 3]`` RGB or float in [0, 1]."""
    img = np.asarray(image)
    if img.ndim not in (2, 3) or (img.ndim == 3 and img.shape[2] != 3):
        raise ValueError(f"image must be [h, w] grey or [h, w, 3] RGB, got shape {img.shape}")
    if img.dtype != np.uint8:
        if not np.issubdtype(img.dtype, np.floating):
            raise TypeError(f"image must be uint8 or float in [0, 1], got dtype {img.dtype}")
        img = np.clip(np.rint(img * 255.0), 0, 255).astype(np.uint8)
    return cv2.cvtColor(img, cv2.COLOR_RGB2GRAY) if img.ndim == 3 else img


def _factory(name: str) -> Callable[[], cv2.Feature2D] | None:
    """OpenCV constructor of extractor ``name`` with the paper's settings; None if absent."""
    contrib = getattr(cv2, "xfeatures2d", None)

    def find(attr: str):
        return getattr(cv2, attr, None) or (getattr(contrib, attr, None) if contrib else None)

    if name in ("orb500", "orb1500"):
        n = 500 if name == "orb500" else 1500
        return lambda: cv2.ORB_create(nfeatures=n, scaleFactor=1.2, nlevels=8, edgeThreshold=31,
                                      scoreType=cv2.ORB_HARRIS_SCORE, patchSize=31)
    if name == "sift":
        return lambda: cv2.SIFT_create(nfeatures=0, nOctaveLayers=3, contrastThreshold=0.04,
                                       edgeThreshold=10, sigma=1.6)
    if name == "brisk":
        f = find("BRISK_create")
        return None if f is None else (lambda: f(thresh=30, octaves=3, patternScale=1.0))
    if name == "akaze":
        f = find("AKAZE_create")
        return None if f is None else (lambda: f())
    if name == "surf":
        f = getattr(contrib, "SURF_create", None) if contrib else None
        return None if f is None else (lambda: f(hessianThreshold=350, nOctaves=4, nOctaveLayers=2,
                                                 extended=True, upright=False))
    return None


#: extractor names (paper 001: ORB-500, ORB-1500, SIFT, SURF, BRISK; AKAZE added)
EXTRACTORS = ("orb500", "orb1500", "sift", "brisk", "akaze", "surf")
_BINARY = {"orb500", "orb1500", "brisk", "akaze"}


def _works(make: Callable[[], cv2.Feature2D]) -> bool:
    try:  # SURF is present but raises in builds without OPENCV_ENABLE_NONFREE
        make()
    except cv2.error:
        return False
    return True


def available_extractors() -> list[str]:
    """The names of :data:`EXTRACTORS` that the installed OpenCV provides."""
    return [n for n in EXTRACTORS if (f := _factory(n)) is not None and _works(f)]


class Extractor:
    """One OpenCV detector + descriptor (see the module docstring for the settings).

    Args:
        name: one of :func:`available_extractors`.

    Raises:
        ValueError: unknown name, or one this OpenCV does not have (the message says which exist).
    """

    def __init__(self, name: str) -> None:
        if name not in EXTRACTORS:
            raise ValueError(f"unknown extractor {name!r}; valid: {list(EXTRACTORS)}")
        make = _factory(name)
        if make is None or not _works(make):
            raise ValueError(
                f"extractor {name!r} is not in the installed OpenCV {cv2.__version__} (OpenCV 5 moved "
                f"BRISK, AKAZE and SURF to opencv_contrib; SURF also needs a non-free build); "
                f"available here: {available_extractors()}")
        self.name, self.binary, self._impl = name, name in _BINARY, make()

    def __call__(self, image: np.ndarray, mask: np.ndarray | None = None) -> Features:
        """Detect and describe; ``mask`` uint8 ``[h, w]`` (255 = detect) or None (whole image)."""
        grey = to_grey(image)
        if mask is not None:
            mask = np.asarray(mask)
            if mask.shape != grey.shape or mask.dtype != np.uint8:
                raise ValueError(f"mask must be uint8 of the image's shape {grey.shape}, got "
                                 f"{mask.dtype} {mask.shape}")
        kps, desc = self._impl.detectAndCompute(grey, mask)
        # KeyPoint.pt is float32 in OpenCV: one conversion call instead of a Python loop, same values
        kp = (cv2.KeyPoint_convert(kps).astype(np.float64).reshape(-1, 2) if len(kps)
              else np.zeros((0, 2)))
        if desc is None or kp.shape[0] == 0:
            width = self._impl.descriptorSize() if hasattr(self._impl, "descriptorSize") else 0
            desc = np.zeros((0, width), np.uint8 if self.binary else np.float32)
        return Features(kp, np.ascontiguousarray(desc), self.binary)


def make_extractor(name: str) -> Extractor:
    """The extractor ``name`` (see :class:`Extractor`)."""
    return Extractor(name)
