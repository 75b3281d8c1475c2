"""Camera models: map unit bearing vectors in the camera mount frame to fisheye pixels and back.

Pure numpy, part of the data contract: the renderer (``sim.camera``) projects with these models and
stores the model in a dataset's ``metadata.json`` (key ``camera``: ``model``, ``class``,
``parameters``); consumers rebuild it with :func:`camera_from_metadata`.

Mount frame (shared with :mod:`sim.render.cube_rig`): origin = optical centre, x = robot forward,
y = robot left, z = up = optical axis of the upward fisheye.

Image convention (physical sensor seen from behind, OpenCV style): pixel ``(u, v)`` with u to the
right, v down, pixel centres at integer coordinates. Robot forward (+x) is at the TOP of the image
(v < cy), robot left (+y) on the RIGHT (u > cx) -- the view of a camera that looks up at the
ceiling with its top edge towards the robot's front. In camera (OpenCV) axes this is
``x_c = +y_mount``, ``y_c = -x_mount``, ``z_c = +z_mount``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

__all__ = ["CameraModel", "EquidistantFisheye", "OCamModel", "mount_to_optical", "optical_to_mount",
           "camera_from_metadata"]


def mount_to_optical(directions: np.ndarray) -> np.ndarray:
    """Rotate float64 ``[N, 3]`` mount-frame vectors into OpenCV camera axes ``(x_c, y_c, z_c)``."""
    d = np.asarray(directions, dtype=np.float64)
    return np.stack([d[:, 1], -d[:, 0], d[:, 2]], axis=1)


def optical_to_mount(vectors: np.ndarray) -> np.ndarray:
    """Inverse of :func:`mount_to_optical`: float64 ``[N, 3]`` camera axes to mount frame."""
    c = np.asarray(vectors, dtype=np.float64)
    return np.stack([-c[:, 1], c[:, 0], c[:, 2]], axis=1)


def _check_directions(directions: np.ndarray) -> np.ndarray:
    d = np.asarray(directions, dtype=np.float64)
    if d.ndim != 2 or d.shape[1] != 3:
        raise ValueError(f"directions must have shape [N, 3], got {d.shape}")
    return d


def _check_pixels(pixels: np.ndarray) -> np.ndarray:
    p = np.asarray(pixels, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"pixels must have shape [N, 2], got {p.shape}")
    return p


@runtime_checkable
class CameraModel(Protocol):
    """What the renderer and the feature baselines need from a camera.

    Attributes:
        size: image size ``(width, height)`` in pixels.
        fov_deg: full field of view in degrees (a cone about the optical axis +z).
        name: short name of the model, e.g. ``"equidistant"``.
    """

    size: tuple[int, int]
    fov_deg: float

    @property
    def name(self) -> str: ...

    def project(self, directions: np.ndarray) -> np.ndarray:
        """float64 ``[N, 3]`` unit vectors (mount frame) -> float64 ``[N, 2]`` pixels ``(u, v)``."""
        ...

    def unproject(self, pixels: np.ndarray) -> np.ndarray:
        """float64 ``[N, 2]`` pixels ``(u, v)`` -> float64 ``[N, 3]`` unit vectors (mount frame)."""
        ...

    def in_fov(self, directions: np.ndarray) -> np.ndarray:
        """bool ``[N]``: the direction lies inside the field of view cone."""
        ...


def _in_cone(directions: np.ndarray, fov_deg: float) -> np.ndarray:
    d = _check_directions(directions)
    theta = np.arctan2(np.hypot(d[:, 0], d[:, 1]), d[:, 2])
    return theta <= np.deg2rad(fov_deg) / 2.0 + 1e-12


@dataclass(frozen=True)
class EquidistantFisheye:
    """Ideal equidistant fisheye: image radius ``r = f * theta`` (theta = angle from the +z axis).

    Args:
        size: image ``(width, height)`` in pixels.
        fov_deg: full field of view in degrees (0, 360).
        cx, cy: principal point in pixels; ``None`` = image centre ``((w-1)/2, (h-1)/2)``.
        f: pixels per radian; ``None`` = the image circle of ``fov_deg`` just fills the shorter
            image side (``f = min(w, h) / 2 / (fov/2)``).
    """

    size: tuple[int, int] = (480, 480)
    fov_deg: float = 185.0
    cx: float | None = None
    cy: float | None = None
    f: float | None = None

    def __post_init__(self) -> None:
        w, h = (int(s) for s in self.size)
        if w < 2 or h < 2:
            raise ValueError(f"size must be (width, height) >= 2 pixels, got {self.size}")
        if not 0.0 < float(self.fov_deg) < 360.0:
            raise ValueError(f"fov_deg must lie in (0, 360), got {self.fov_deg}")
        object.__setattr__(self, "size", (w, h))
        if self.cx is None:
            object.__setattr__(self, "cx", (w - 1) / 2.0)
        if self.cy is None:
            object.__setattr__(self, "cy", (h - 1) / 2.0)
        if self.f is None:
            object.__setattr__(self, "f", min(w, h) / 2.0 / np.deg2rad(self.fov_deg / 2.0))
        if not float(self.f) > 0.0:
            raise ValueError(f"f must be > 0 pixels per radian, got {self.f}")

    @property
    def name(self) -> str:
        return "equidistant"

    def project(self, directions: np.ndarray) -> np.ndarray:
        """float64 ``[N, 3]`` unit vectors (mount frame) -> float64 ``[N, 2]`` pixels ``(u, v)``.

        Directions need not be normalised. Directions outside the field of view still get a
        pixel (``r = f * theta`` continues); use :meth:`in_fov` to mask them.
        """
        c = mount_to_optical(_check_directions(directions))
        rxy = np.hypot(c[:, 0], c[:, 1])
        theta = np.arctan2(rxy, c[:, 2])
        scale = np.where(rxy > 0, self.f * theta / np.where(rxy > 0, rxy, 1.0), 0.0)
        return np.stack([self.cx + scale * c[:, 0], self.cy + scale * c[:, 1]], axis=1)

    def unproject(self, pixels: np.ndarray) -> np.ndarray:
        """float64 ``[N, 2]`` pixels -> float64 ``[N, 3]`` unit vectors (mount frame)."""
        p = _check_pixels(pixels)
        du, dv = p[:, 0] - self.cx, p[:, 1] - self.cy
        r = np.hypot(du, dv)
        theta = r / self.f
        s = np.where(r > 0, np.sin(theta) / np.where(r > 0, r, 1.0), 0.0)
        c = np.stack([s * du, s * dv, np.cos(theta)], axis=1)
        return optical_to_mount(c)

    def in_fov(self, directions: np.ndarray) -> np.ndarray:
        """bool ``[N]``: angle from the optical axis is at most ``fov_deg / 2``."""
        return _in_cone(directions, self.fov_deg)


@dataclass(frozen=True)
class OCamModel:
    """Scaramuzza omnidirectional model as the OCamCalib toolbox writes it (``calib_results.txt``).

    OCam's own frame has x along image rows (down), y along columns (right) and z = -optical axis;
    a sensor point at distance ``rho`` from the centre sees the ray ``(x, y, poly(rho))`` with
    ``poly(rho) = ss[0] + ss[1] rho + ...`` (``ss[0] < 0``). Pixel = affine ``[[c, d], [e, 1]]``
    applied to ``(x, y)`` plus the centre ``(xc, yc)`` = (row, column).

    Args:
        ss: direct polynomial coefficients, ascending powers (``cam2world``; used by ``unproject``).
        invpol: inverse polynomial, ascending powers of ``theta = atan2(z, rho)`` (``world2cam``;
            used by ``project``).
        xc, yc: distortion centre, row and column, 0-based (C convention).
        c, d, e: affine parameters.
        size: image ``(width, height)``.
        fov_deg: full field of view in degrees; ``None`` = the angle at the largest radius that
            fits inside the image, from ``ss``.
    """

    ss: tuple[float, ...]
    invpol: tuple[float, ...]
    xc: float
    yc: float
    c: float
    d: float
    e: float
    size: tuple[int, int]
    fov_deg: float | None = None

    def __post_init__(self) -> None:
        if len(self.ss) < 2 or len(self.invpol) < 2:
            raise ValueError("ss and invpol need at least 2 coefficients each, "
                             f"got {len(self.ss)} and {len(self.invpol)}")
        if abs(self.c - self.d * self.e) < 1e-12:
            raise ValueError(f"affine matrix [[c, d], [e, 1]] is singular: c={self.c}, d={self.d}, "
                             f"e={self.e}")
        w, h = (int(s) for s in self.size)
        if w < 2 or h < 2:
            raise ValueError(f"size must be (width, height) >= 2 pixels, got {self.size}")
        object.__setattr__(self, "size", (w, h))
        object.__setattr__(self, "ss", tuple(float(x) for x in self.ss))
        object.__setattr__(self, "invpol", tuple(float(x) for x in self.invpol))
        if self.fov_deg is None:
            rho = min(self.xc, self.yc, h - 1 - self.xc, w - 1 - self.yc)
            z = np.polynomial.polynomial.polyval(rho, self.ss)
            theta = np.arctan2(rho, -z)  # angle from the optical axis (-z in OCam's frame)
            object.__setattr__(self, "fov_deg", float(np.rad2deg(2.0 * theta)))

    @property
    def name(self) -> str:
        return "ocam"

    def project(self, directions: np.ndarray) -> np.ndarray:
        """float64 ``[N, 3]`` vectors (mount frame) -> float64 ``[N, 2]`` pixels ``(u, v)``."""
        m = _check_directions(directions)
        # OCam axes: x = image down = -x_mount, y = image right = +y_mount, z = -z_mount.
        xo, yo, zo = -m[:, 0], m[:, 1], -m[:, 2]
        norm = np.hypot(xo, yo)
        theta = np.arctan2(zo, norm)
        rho = np.polynomial.polynomial.polyval(theta, self.invpol)
        safe = np.where(norm > 0, norm, 1.0)
        x = np.where(norm > 0, xo / safe * rho, 0.0)
        y = np.where(norm > 0, yo / safe * rho, 0.0)
        row = x * self.c + y * self.d + self.xc
        col = x * self.e + y + self.yc
        return np.stack([col, row], axis=1)

    def unproject(self, pixels: np.ndarray) -> np.ndarray:
        """float64 ``[N, 2]`` pixels ``(u, v)`` -> float64 ``[N, 3]`` unit vectors (mount frame)."""
        p = _check_pixels(pixels)
        dr, dc = p[:, 1] - self.xc, p[:, 0] - self.yc
        inv = 1.0 / (self.c - self.d * self.e)
        x = inv * (dr - self.d * dc)
        y = inv * (-self.e * dr + self.c * dc)
        z = np.polynomial.polynomial.polyval(np.hypot(x, y), self.ss)
        v = np.stack([-x, y, -z], axis=1)
        return v / np.linalg.norm(v, axis=1, keepdims=True)

    def in_fov(self, directions: np.ndarray) -> np.ndarray:
        """bool ``[N]``: angle from the optical axis is at most ``fov_deg / 2``."""
        return _in_cone(directions, float(self.fov_deg))


_CLASSES = {"EquidistantFisheye": EquidistantFisheye, "OCamModel": OCamModel}


def camera_from_metadata(camera: dict[str, Any], source: str = "metadata.json") -> CameraModel:
    """Rebuild the camera model stored under ``camera`` in a dataset's ``metadata.json``.

    Args:
        camera: ``{"class": "EquidistantFisheye" | "OCamModel", "parameters": {...}}`` as the
            capture writes it (the dataclass fields of the model).
        source: names the file in error messages.

    Raises:
        ValueError: not a mapping, unknown class (listing the valid ones) or bad parameters.
    """
    if not isinstance(camera, dict) or not isinstance(camera.get("parameters"), dict):
        raise ValueError(f"{source}: key 'camera' must be a mapping with 'class' and 'parameters', "
                         f"got {camera!r}")
    cls = _CLASSES.get(camera.get("class"))
    if cls is None:
        raise ValueError(f"{source}: camera class {camera.get('class')!r} is unknown; valid: "
                         f"{sorted(_CLASSES)}")
    prm = dict(camera["parameters"])
    for key in ("size", "ss", "invpol"):
        if key in prm:
            prm[key] = tuple(prm[key])
    try:
        return cls(**prm)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{source}: camera parameters {prm!r} do not build a {cls.__name__}: "
                         f"{err}") from None
