"""Analytic test scenes: panoramas of vertical landmark columns with known geometry.

A scene is a set of upright cylinders ("landmark columns") on the floor at known 2-D positions
with known radii, heights and grey-value textures, in front of a far-away background. A
panorama is rendered analytically for a camera at ``(x, y, yaw)`` (height ``camera_height`` above
the floor) with any panorama format's row elevations (default ``pano288``): for every column
azimuth (``2*pi*j/w`` counter-clockwise from the robot's forward axis, DESIGN.md "Conventions")
the nearest cylinder along the ray is found; a pixel at elevation ``e`` sees that cylinder if the
ray's height there, ``camera_height + t * tan(e)``, is below the cylinder's top, else the
background. Columns and rows are supersampled for anti-aliasing.

Cylinder textures are horizontal bands fixed in world height, so a landmark's appearance scales
vertically with its distance exactly as MinWarping's scale planes assume.

Example:
    >>> scene = random_scene(seed=0)
    >>> render(scene, 0.0, 0.0, 0.0).shape
    (48, 288)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vpr.data.angles import wrap_angle
from vpr.data.formats import PanoramaFormat, get_format
from vpr.holistic.preprocessing import to_uint8

__all__ = ["LandmarkScene", "random_scene", "render", "relative_pose", "smooth_noise_panorama"]


@dataclass(frozen=True)
class LandmarkScene:
    """Upright cylinders on the floor.

    Attributes:
        positions: float64 ``[n, 2]`` centres (metres, world x, y).
        radii: float64 ``[n]`` radii (metres).
        heights: float64 ``[n]`` top heights above the floor (metres).
        base: float64 ``[n]`` mean grey value in [0, 1].
        band_period: float64 ``[n]`` period of the horizontal texture bands (metres).
        band_amplitude: float64 ``[n]`` amplitude of the bands (grey value).
        camera_height: camera height above the floor (metres).
        background: grey value of the far background at elevation 0; it brightens linearly by
            ``background_gradient`` per radian of elevation.
    """

    positions: np.ndarray = field(repr=False)
    radii: np.ndarray = field(repr=False)
    heights: np.ndarray = field(repr=False)
    base: np.ndarray = field(repr=False)
    band_period: np.ndarray = field(repr=False)
    band_amplitude: np.ndarray = field(repr=False)
    camera_height: float = 0.1
    background: float = 0.55
    background_gradient: float = 0.25

    @property
    def n_landmarks(self) -> int:
        """Number of cylinders."""
        return int(self.radii.size)


def random_scene(
    seed: int = 0,
    n_landmarks: int = 24,
    distance: tuple[float, float] = (1.5, 3.0),
    radius: tuple[float, float] = (0.08, 0.2),
    height: tuple[float, float] = (0.8, 2.5),
) -> LandmarkScene:
    """A seeded ring of cylinders all around the origin (well-conditioned for homing near it).

    Landmarks are spread evenly in azimuth (with jitter) at distances drawn from ``distance``.
    """
    rng = np.random.default_rng(seed)
    az = (np.arange(n_landmarks) + rng.uniform(-0.3, 0.3, n_landmarks)) * 2 * np.pi / n_landmarks
    dist = rng.uniform(*distance, n_landmarks)
    return LandmarkScene(
        positions=np.stack([dist * np.cos(az), dist * np.sin(az)], axis=1),
        radii=rng.uniform(*radius, n_landmarks),
        heights=rng.uniform(*height, n_landmarks),
        base=rng.uniform(0.05, 0.45, n_landmarks) + 0.5 * (np.arange(n_landmarks) % 2),
        band_period=rng.uniform(0.15, 0.5, n_landmarks),
        band_amplitude=rng.uniform(0.05, 0.2, n_landmarks),
    )


def _ray_hits(scene: LandmarkScene, x: float, y: float, az: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Nearest cylinder along each world azimuth: (index int64 ``[m]``, -1 = none; distance ``[m]``)."""
    d = np.stack([np.cos(az), np.sin(az)], axis=1)  # [m, 2]
    f = scene.positions - np.array([x, y])  # [n, 2]
    b = d @ f.T  # [m, n]
    disc = b**2 - ((f**2).sum(axis=1) - scene.radii**2)[None, :]
    t = np.where(disc >= 0, b - np.sqrt(np.maximum(disc, 0.0)), np.inf)
    t = np.where(t > 1e-6, t, np.inf)
    idx = np.argmin(t, axis=1)
    dist = t[np.arange(az.size), idx]
    return np.where(np.isfinite(dist), idx, -1), dist


def render(
    scene: LandmarkScene,
    x: float,
    y: float,
    yaw: float,
    fmt: PanoramaFormat | str = "pano288",
    supersample: int = 4,
    as_uint8: bool = True,
) -> np.ndarray:
    """Render the panorama seen from ``(x, y, yaw)`` (metres, radians).

    Args:
        scene: the landmarks.
        x, y, yaw: camera pose in the world frame.
        fmt: panorama format (its row elevations and width; colour formats get 3 equal channels).
        supersample: sub-samples per column and per row (anti-aliasing).
        as_uint8: return uint8 (default) or float32 in [0, 1].

    Returns:
        ``fmt.shape``: ``[h, w]`` for grey formats, ``[h, w, 3]`` for colour.
    """
    fmt = get_format(fmt) if isinstance(fmt, str) else fmt
    w, elev = fmt.width, fmt.elevations
    ss = max(int(supersample), 1)
    sub = (np.arange(ss) + 0.5) / ss - 0.5  # sub-sample offsets in pixels
    col_az = (np.arange(w)[:, None] + sub[None, :]).ravel() * 2 * np.pi / w  # [w*ss] robot frame
    idx, dist = _ray_hits(scene, x, y, col_az + yaw)
    # row sub-samples: interpolate elevations between neighbouring rows
    rows = np.arange(elev.size, dtype=np.float64)
    sub_rows = (rows[:, None] + sub[None, :]).ravel()
    sub_elev = np.interp(sub_rows, rows, elev, left=None, right=None)
    edge = sub_rows < 0
    sub_elev[edge] = elev[0] + (elev[0] - elev[1]) * (-sub_rows[edge])
    edge = sub_rows > rows[-1]
    sub_elev[edge] = elev[-1] - (elev[-2] - elev[-1]) * (sub_rows[edge] - rows[-1])
    # heights where each ray meets its cylinder, [h*ss, w*ss]
    safe = np.where(idx >= 0, idx, 0)
    t = np.where(idx >= 0, dist, 1.0)
    z = scene.camera_height + t[None, :] * np.tan(sub_elev)[:, None]
    hit = (idx >= 0)[None, :] & (z <= scene.heights[safe][None, :])
    tex = scene.base[safe][None, :] + scene.band_amplitude[safe][None, :] * np.sin(
        2 * np.pi * z / scene.band_period[safe][None, :]
    )
    bg = scene.background + scene.background_gradient * sub_elev[:, None]
    img = np.where(hit, tex, bg)
    img = img.reshape(elev.size, ss, w, ss).mean(axis=(1, 3))
    img = np.clip(img, 0.0, 1.0).astype(np.float32)
    if fmt.channels == 3:
        img = np.repeat(img[:, :, None], 3, axis=2)
    return to_uint8(img) if as_uint8 else img


def relative_pose(snapshot_pose: tuple[float, float, float], current_pose: tuple[float, float, float]):
    """Ground truth ``(alpha, psi)`` of C w.r.t. S (radians, wrapped to ``[-pi, pi)``, DESIGN.md).

    ``psi = yaw_C - yaw_S``; ``alpha`` is the direction of S -> C in S's frame.
    """
    xs, ys, yaws = snapshot_pose
    xc, yc, yawc = current_pose
    alpha = np.arctan2(yc - ys, xc - xs) - yaws
    psi = yawc - yaws
    return float(wrap_angle(alpha)), float(wrap_angle(psi))


def smooth_noise_panorama(
    rng: np.random.Generator, height: int = 48, width: int = 288, smooth: tuple[float, float] = (2.0, 3.0)
) -> np.ndarray:
    """A realistic-looking random panorama: low-pass filtered noise (wrapping in azimuth), uint8 ``[h, w]``.

    Args:
        rng: seeded generator.
        height, width: image size.
        smooth: Gaussian sigma (rows, columns) in pixels.
    """
    from scipy.ndimage import gaussian_filter

    noise = gaussian_filter(rng.random((height, width)), smooth, mode=("nearest", "wrap"))
    noise = (noise - noise.min()) / max(float(np.ptp(noise)), 1e-12)
    return to_uint8(noise)
