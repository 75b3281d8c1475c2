"""The photometric camera: linear radiance -> vignetting -> exposure -> noise -> response -> bits.

One frame (:func:`expose`), for a radiance image ``L`` (float32 ``[h, w]`` or ``[h, w, 3]``,
arbitrary positive linear units) and the angle ``theta`` of each pixel's ray off the optical axis:

1. vignetting ``V(theta)`` (``1`` on the axis, radially symmetric);
2. exposure time ``t`` and gain ``g`` (:func:`settle_exposure` for auto exposure);
3. electrons ``n ~ Poisson(L V t * full_well) + Normal(0, read_noise)`` (Poisson drawn exactly
   below 64 electrons, as its normal approximation with the same mean and variance above);
4. sensor level ``s = clip(n g / full_well, 0, 1)`` (noise-free: ``clip(L V t g, 0, 1)``);
5. output ``round(response(s) * (2^bits - 1))`` as uint8 or uint16.

Noise is drawn from ``numpy.random.Generator(PCG64(seed))``: the same seed gives the same image
bit for bit. ``full_well`` and ``read_noise`` are per *sensor* pixel; an output pixel that averages
``A`` sensor pixels (``pixel_area``: a panorama pixel unfolded from a fisheye image, more with the
7x7 prefilter; :func:`panorama_pixel_area`) has an ``A`` times larger well and ``A`` times the
read-noise variance, so its relative noise falls like ``1 / sqrt(A)``.

Panoramas: the angle off the (upward) optical axis of row ``r`` is the zenith angle
``pi/2 - fmt.elevations[r]`` (:func:`panorama_zenith`); raw fisheye images use the camera model's
ray of each pixel (:func:`fisheye_zenith`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sim.camera.models import CameraModel
from sim.camera.photometric.params import PhotometricParams
from sim.camera.photometric.response import apply_response, invert_response
from sim.camera.prefilter import camera_pixels
from vpr.data.formats import PanoramaFormat

__all__ = ["Exposure", "panorama_zenith", "panorama_pixel_area", "fisheye_zenith", "vignetting_factor",
           "settle_exposure", "frame_exposure", "sensor_level", "expose", "as_rng", "check_radiance"]

_METER_PIXELS = 1024  # auto exposure meters on at most this many (evenly strided) pixels
_METER_STEPS = 16
_METER_AHEAD = 2  # bisection steps evaluated per call (2**AHEAD - 1 exposures at once)
_POISSON_MAX = 64.0  # electrons: exact Poisson shot noise below, its normal approximation above


@dataclass(frozen=True)
class Exposure:
    """Exposure time ``time`` and analog gain ``gain`` (relative units, see ``params``)."""

    time: float
    gain: float = 1.0

    def __post_init__(self) -> None:
        for key in ("time", "gain"):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v <= 0:
                raise ValueError(f"Exposure.{key} must be a finite number > 0, got {v!r}")

    @property
    def total(self) -> float:
        """``time * gain``: the factor from radiance to full-scale sensor level."""
        return self.time * self.gain

    def scaled(self, factor: float) -> Exposure:
        """The same gain with the exposure time multiplied by ``factor`` (an HDR bracket)."""
        return Exposure(self.time * float(factor), self.gain)


def panorama_zenith(fmt: PanoramaFormat) -> np.ndarray:
    """float32 ``[h, 1]``: angle off the upward optical axis of each panorama row, radians."""
    return (np.pi / 2 - fmt.elevations).astype(np.float32)[:, None]


def panorama_pixel_area(fmt: PanoramaFormat, camera: CameraModel, prefilter: bool = False) -> np.ndarray:
    """float32 ``[h, 1]``: sensor pixels of ``camera`` that one pixel of row ``r`` of ``fmt``
    averages when a real fisheye image is unfolded (the row's mean area of its pixel footprint
    on the sensor), times 49 with the 7x7 ``prefilter``. Noise applied to a panorama with this
    area is that of the sensor noise after unfolding (and filtering)."""
    el, az = fmt.elevations, fmt.azimuths
    d_el = np.abs(np.gradient(el)) if el.size > 1 else np.array([0.01])
    d_az = 2 * np.pi / fmt.width

    def pix(e: np.ndarray, a: np.ndarray) -> np.ndarray:
        return camera_pixels(camera, e, a)

    e, a = el[:, None], az[None, :]
    du = pix(e, a + d_az / 2) - pix(e, a - d_az / 2)
    dv = pix(e + d_el[:, None] / 2, a) - pix(e - d_el[:, None] / 2, a)
    area = np.abs(du[..., 0] * dv[..., 1] - du[..., 1] * dv[..., 0])
    area = np.nan_to_num(area.mean(axis=1), nan=1.0) * (49.0 if prefilter else 1.0)
    return area.astype(np.float32)[:, None]


def fisheye_zenith(camera: CameraModel) -> np.ndarray:
    """float32 ``[H, W]``: angle off the optical axis of each fisheye pixel's ray, radians
    (NaN outside the field of view, where vignetting is 0)."""
    w, h = camera.size
    u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    d = camera.unproject(np.stack([u.ravel(), v.ravel()], axis=1))
    theta = np.arctan2(np.hypot(d[:, 0], d[:, 1]), d[:, 2])
    theta[~(camera.in_fov(d) & np.all(np.isfinite(d), axis=1))] = np.nan
    return theta.reshape(h, w).astype(np.float32)


def vignetting_factor(theta: np.ndarray, params: PhotometricParams) -> np.ndarray:
    """float32 relative illumination ``V(theta)`` (same shape as ``theta``, radians): 1 on the
    axis, 0 for NaN (outside the field of view), clipped to [0, 1]."""
    t = np.asarray(theta, dtype=np.float32)
    if params.vignetting == "none":
        v = np.ones_like(t)
    elif params.vignetting == "cos4":
        v = np.cos(np.minimum(np.abs(t) * np.float32(params.vignetting_scale),
                              np.float32(np.pi / 2))) ** 4
    else:
        t2 = t.astype(np.float64) ** 2
        v = np.ones_like(t2)
        for k, a in enumerate(params.vignetting_coeffs, start=1):
            v = v + a * t2 ** k
    return np.clip(np.nan_to_num(np.asarray(v, dtype=np.float32), nan=0.0), 0.0, 1.0)


def check_radiance(radiance: np.ndarray) -> np.ndarray:
    """float32 view of a radiance image; ``ValueError``/``TypeError`` unless float ``[h, w]`` or
    ``[h, w, 3]``, finite and >= 0."""
    r = np.asarray(radiance)
    if r.ndim not in (2, 3) or (r.ndim == 3 and r.shape[2] != 3) or r.size == 0:
        raise ValueError(f"radiance must be float [h, w] or [h, w, 3], got shape {r.shape}")
    if not np.issubdtype(r.dtype, np.floating):
        raise TypeError(f"radiance must be a float array (linear units), got {r.dtype}")
    r = r.astype(np.float32, copy=False)
    if not np.all(np.isfinite(r)) or np.any(r < 0):
        raise ValueError("radiance must be finite and >= 0 everywhere")
    return r


def _vignette(radiance: np.ndarray, zenith: np.ndarray | None,
              params: PhotometricParams) -> tuple[np.ndarray, np.ndarray]:
    """(vignetted radiance, float32 [h, w] zenith or NaN-free zeros when ``zenith`` is None)."""
    h, w = radiance.shape[:2]
    if zenith is None:
        if params.vignetting != "none":
            raise ValueError("zenith (angle off the optical axis per pixel) is required with "
                             f"vignetting {params.vignetting!r}; use panorama_zenith/fisheye_zenith")
        return radiance, np.full((h, w), np.pi / 2, dtype=np.float32)
    z = np.asarray(zenith, dtype=np.float32)
    try:
        full = np.broadcast_to(z, (h, w))
    except ValueError:
        raise ValueError(f"zenith of shape {z.shape} does not broadcast to the image {(h, w)}") from None
    if params.vignetting == "none":
        return radiance, full
    v = vignetting_factor(z, params)  # on the un-broadcast angles (a panorama's [h, 1] rows)
    return radiance * (v[..., None] if radiance.ndim == 3 else v), full


def sensor_level(radiance: np.ndarray, exposure: Exposure, params: PhotometricParams,
                 rng: np.random.Generator | None = None,
                 pixel_area: np.ndarray | float = 1.0) -> np.ndarray:
    """float32 sensor level in [0, 1] of (already vignetted) radiance; noise-free if ``rng`` is
    None or the model has no noise. ``pixel_area``: sensor pixels averaged into each output
    pixel (broadcastable to the image; values below 1 count as 1): the well and the read noise
    variance add up over them."""
    x = radiance * np.float32(exposure.time)
    if rng is None or (params.full_well == 0 and params.read_noise == 0):
        return np.clip(x * np.float32(exposure.gain), 0.0, 1.0)
    area = np.maximum(np.asarray(pixel_area, dtype=np.float64), 1.0)
    if area.ndim > 2:
        raise ValueError(f"pixel_area must broadcast to [h, w], got shape {area.shape}")
    if x.ndim == 3 and area.ndim == 2:
        area = area[..., None]
    fw = (params.full_well if params.full_well > 0 else 1e4) * area
    lam = x.astype(np.float64)  # float64 electrons (in place below: the same operations)
    lam *= fw
    np.minimum(lam, 4.0 * fw, out=lam)
    read = float(params.read_noise) * np.sqrt(area)
    if params.full_well == 0:
        electrons = lam + rng.normal(0.0, read, size=lam.shape)
    else:
        # Shot noise: Poisson below _POISSON_MAX electrons, above it its normal approximation
        # (same mean and variance), drawn together with the read noise.
        electrons = lam + read * read
        np.sqrt(electrons, out=electrons)
        electrons *= rng.standard_normal(lam.shape)
        electrons += lam
        small = lam < _POISSON_MAX
        if small.any():
            r_small = np.broadcast_to(read, lam.shape)[small]
            electrons[small] = rng.poisson(lam[small]) + r_small * rng.standard_normal(int(small.sum()))
    electrons *= exposure.gain / fw
    return np.clip(electrons, 0.0, 1.0, out=electrons).astype(np.float32)


def settle_exposure(radiance: np.ndarray, params: PhotometricParams,
                    zenith: np.ndarray | None = None) -> Exposure:
    """The exposure an auto-exposure controller settles to on this (noise-free) view.

    The target: mean output level (after the response) over the metered pixels (angle off the
    axis >= ``meter_exclude_zenith_deg``; luminance for colour) equals ``target_mean``. The time
    is raised first, up to ``exposure_max``; beyond it the gain, up to ``gain_max``; a scene too
    dark for both stays darker than the target (a real camera's limit). A scene with no light in
    the metered area gets the longest exposure at the largest gain.

    Args:
        radiance: float32 ``[h, w]`` or ``[h, w, 3]`` linear radiance (>= 0).
        zenith: angle off the optical axis per pixel (radians, broadcastable to ``[h, w]``).
    """
    return _settle(*_vignette(check_radiance(radiance), zenith, params), params)


def _settle(lit: np.ndarray, z: np.ndarray, params: PhotometricParams) -> Exposure:
    """:func:`settle_exposure` of vignetted radiance ``lit`` with its ``[h, w]`` zenith ``z``."""
    lum = lit.mean(axis=2) if lit.ndim == 3 else lit
    keep = ~(z < np.float32(np.deg2rad(params.meter_exclude_zenith_deg)))
    sample = lum[keep]
    if sample.size > _METER_PIXELS:
        sample = sample[:: sample.size // _METER_PIXELS]
    sample = sample.astype(np.float64)
    mean = float(sample.mean()) if sample.size else 0.0
    longest = Exposure(params.exposure_max, params.gain_max)
    if mean <= 0:
        return longest

    def levels(logs: list[float]) -> list[float]:
        """Mean output level at each exposure factor ``exp(logs[i])``: one row per factor, the
        same elementwise arithmetic and per-row mean as one factor at a time."""
        k = np.array([math.exp(v) for v in logs], dtype=np.float64)
        return apply_response(np.minimum(sample[None, :] * k[:, None], 1.0), params).mean(axis=1).tolist()

    # Bisection on log k: the mean output is non-decreasing in k; start where the mean linear
    # level equals the inverse response of the target (exact without clipping).
    # Clipping and a concave response only lower the mean, so k* >= k0 for those; the bracket
    # grows until it holds the target.
    target = params.target_mean
    k0 = float(invert_response(np.float32(target), params)) / mean
    lo, hi = math.log(k0) - 1.0, math.log(k0) + 6.0
    at_lo, at_hi = levels([lo, hi])
    while at_lo > target and lo > math.log(k0) - 40:
        lo -= 6.0
        at_lo = levels([lo])[0]
    while at_hi < target and hi < math.log(k0) + 40:
        hi += 6.0
        at_hi = levels([hi])[0]
    # _METER_STEPS halvings, _METER_AHEAD at a time: the midpoints of every interval those steps
    # can reach are evaluated in one call, then the path is followed (the same midpoints, the
    # same decisions as one step at a time).
    steps = _METER_STEPS
    while steps:
        depth = min(_METER_AHEAD, steps)
        tree = [[(lo, hi)]]
        for _ in range(depth - 1):
            tree.append([half for a, b in tree[-1] for half in ((a, 0.5 * (a + b)), (0.5 * (a + b), b))])
        flat = [0.5 * (a + b) for row in tree for a, b in row]
        values = levels(flat)
        i = 0
        for d in range(depth):
            mid = 0.5 * (lo + hi)
            go_up = values[(1 << d) - 1 + i] < target
            lo, hi = (mid, hi) if go_up else (lo, mid)
            i = 2 * i + int(go_up)
        steps -= depth
    k = math.exp(0.5 * (lo + hi))
    t = min(max(k, params.exposure_min), params.exposure_max)
    gain = min(max(k / t, 1.0), params.gain_max)
    return Exposure(t, gain)


def as_rng(rng: np.random.Generator | int | None) -> np.random.Generator | None:
    """``rng`` itself, a PCG64 generator seeded with an int, or None (no noise)."""
    if rng is None or isinstance(rng, np.random.Generator):
        return rng
    if isinstance(rng, bool) or not isinstance(rng, int | np.integer) or rng < 0:
        raise TypeError(f"rng must be a numpy Generator, a seed int >= 0 or None, got {rng!r}")
    return np.random.Generator(np.random.PCG64(int(rng)))


def frame_exposure(radiance: np.ndarray, params: PhotometricParams, zenith: np.ndarray | None,
                   exposure: Exposure | None) -> Exposure:
    """The exposure of a frame: ``exposure`` if given, else by ``params.exposure_mode``
    (``"fixed"``: ``params.exposure`` at gain 1; ``"auto"``: :func:`settle_exposure` on this
    radiance; ``"variant"`` / ``"setting"``: ``ValueError``, the caller meters once)."""
    return _frame_exposure(params, exposure, lambda: settle_exposure(radiance, params, zenith))


def _frame_exposure(params: PhotometricParams, exposure: Exposure | None,
                    settle: Callable[[], Exposure]) -> Exposure:
    """:func:`frame_exposure` with the auto exposure from ``settle()``."""
    if exposure is not None:
        if not isinstance(exposure, Exposure):
            raise TypeError(f"exposure must be an Exposure or None, got {type(exposure).__name__}")
        return exposure
    if params.exposure_mode == "fixed":
        return Exposure(params.exposure)
    if params.exposure_mode == "auto":
        return settle()
    raise ValueError(f"exposure_mode {params.exposure_mode!r} needs the metered exposure "
                     "(settle_exposure on its reference view) passed as exposure=")


def expose(radiance: np.ndarray, params: PhotometricParams,
           rng: np.random.Generator | int | None, *, zenith: np.ndarray | None = None,
           exposure: Exposure | None = None, pixel_area: np.ndarray | float = 1.0) -> np.ndarray:
    """One camera frame of a linear radiance image.

    Args:
        radiance: float32 ``[h, w]`` or ``[h, w, 3]`` linear radiance (>= 0, arbitrary scale).
        params: the camera's photometric parameters.
        rng: noise source: a Generator, a seed (same seed -> same image bit for bit) or None
            (noise-free).
        zenith: angle off the optical axis per pixel, radians, broadcastable to ``[h, w]``
            (:func:`panorama_zenith`, :func:`fisheye_zenith`); required unless vignetting is
            ``"none"``; also used to leave the image centre out of auto exposure metering.
        exposure: the exposure to use. Default: ``params.exposure`` at gain 1 in ``"fixed"``
            mode, :func:`settle_exposure` on this frame in ``"auto"`` mode; ``"variant"`` mode
            needs it (metered once per lighting variant by the caller).
        pixel_area: sensor pixels averaged into each output pixel (float or an array
            broadcastable to ``[h, w]``, e.g. :func:`panorama_pixel_area`): noise falls with it.

    Returns:
        uint8 (8 bit) or uint16 (12 bit, values <= 4095) image with the shape of ``radiance``.
    """
    lit, z = _vignette(check_radiance(radiance), zenith, params)
    exposure = _frame_exposure(params, exposure, lambda: _settle(lit, z, params))
    level = sensor_level(lit, exposure, params, as_rng(rng), pixel_area)
    out = apply_response(level, params)
    out *= np.float32(params.max_level)
    return np.rint(out, out=out).astype(params.dtype)
