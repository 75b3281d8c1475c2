"""HDR (Offermann): exposure series, Robertson fusion, saturated-pixel fix, log tone mapping.

Series from linear radiance (:func:`radiance_exposure_series`, :func:`hdr_from_radiance`): real
brackets. Each exposure is ``radiance * exposure_k`` taken through the photometric camera model
(:mod:`sim.camera.photometric`: vignetting, noise, response, 8 bit each), with no 8-bit clipping
before the sensor; the fusion undoes the model's response curve (:func:`fusion_response`). This is
the path for renderers that return radiance (baked lighting) and for a real camera's series.

Classic-renderer series: MuJoCo renders 8-bit images directly, so an exposure change is simulated by
scaling all light sources -- ``light_ambient/diffuse/specular``, the headlight's three colours and
material emission ``mat_emission`` -- by the exposure factor before rendering (the GL lighting is
linear in them until the 8-bit clip, like a sensor's exposure). Textured skyboxes are not lit and do
not scale. The default series has ``n = 5`` factors halving from ``2**(n//2)`` (4, 2, 1, 1/2, 1/4):
the middle one is the normal render. Everything is restored afterwards.

Real series: :func:`fuse_exposures` / :func:`hdr_image` take any list of uint8 images (grey or RGB,
same size) and their exposure times in seconds, e.g. from a real camera.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import cv2
import mujoco
import numpy as np

if TYPE_CHECKING:
    from sim.camera.photometric import Exposure, PhotometricParams
    from sim.render.renderer import PanoramaRenderer
    from vpr.data.formats import PanoramaFormat

__all__ = ["TONEMAPS", "exposure_factors", "render_exposure_series", "linear_response",
           "fuse_exposures", "fix_saturation", "bracket_range", "tonemap_log", "hdr_image",
           "radiance_exposure_series", "hdr_from_radiance"]

#: How the log tone map normalises: ``"bracket"`` maps the radiance range the exposure series can
#: record (code 0 at the longest exposure .. code 255 at the shortest, :func:`bracket_range`) to
#: the output range, the same for every image taken with the same bracket (a fixed camera gives a
#: fixed mapping); ``"image"`` maps each image's own darkest .. brightest fused pixel, which moves
#: with sensor noise in the shadows and with whatever is in view.
TONEMAPS = ("bracket", "image")


def exposure_factors(n: int = 5) -> np.ndarray:
    """float32 ``[n]`` relative exposures, halving: ``2**(n//2 - k)`` for ``k = 0..n-1``."""
    if n < 2:
        raise ValueError(f"n must be >= 2 exposures, got {n}")
    return (2.0 ** (n // 2 - np.arange(n))).astype(np.float32)


def render_exposure_series(renderer: PanoramaRenderer, data: mujoco.MjData,
                           fmt: str | PanoramaFormat = "pano384",
                           n: int = 5, prefilter: bool = False) -> tuple[list[np.ndarray], np.ndarray]:
    """Render ``n`` exposures; returns (uint8 images, float32 ``[n]`` relative exposure times).

    ``prefilter`` applies the renderer's 7x7 unfolding prefilter to every exposure (as a camera
    whose images are unfolded with the filter before fusion would deliver them).
    """
    m = renderer.model
    factors = exposure_factors(n)
    saved = [m.light_ambient.copy(), m.light_diffuse.copy(), m.light_specular.copy(),
             m.mat_emission.copy()]
    hl = m.vis.headlight
    saved_hl = [np.array(hl.ambient), np.array(hl.diffuse), np.array(hl.specular)]
    images = []
    try:
        for f in factors:
            m.light_ambient[:] = saved[0] * f
            m.light_diffuse[:] = saved[1] * f
            m.light_specular[:] = saved[2] * f
            m.mat_emission[:] = saved[3] * f
            hl.ambient, hl.diffuse, hl.specular = (v * f for v in saved_hl)
            images.append(renderer.render(data, fmt, prefilter=prefilter))
    finally:
        m.light_ambient[:], m.light_diffuse[:], m.light_specular[:], m.mat_emission[:] = saved
        hl.ambient, hl.diffuse, hl.specular = saved_hl
    return images, factors


def linear_response() -> np.ndarray:
    """float32 ``[256, 1, 3]`` linear camera response ``(z + 1) / 256`` (never zero)."""
    r = (np.arange(256, dtype=np.float32) + 1.0) / 256.0
    return np.repeat(r[:, None, None], 3, axis=2)


def _as_rgb(images: list[np.ndarray]) -> tuple[list[np.ndarray], bool]:
    if not images:
        raise ValueError("images must hold at least 2 exposures, got 0")
    shape = images[0].shape
    for k, im in enumerate(images):
        if im.dtype != np.uint8 or im.shape != shape or im.ndim not in (2, 3):
            raise ValueError(f"images[{k}]: expected uint8 [h, w] or [h, w, 3] like images[0] "
                             f"{shape}, got {im.dtype} {im.shape}")
    grey = len(shape) == 2
    if grey:
        return [np.ascontiguousarray(cv2.cvtColor(im, cv2.COLOR_GRAY2RGB)) for im in images], True
    return [np.ascontiguousarray(im) for im in images], False


def fuse_exposures(images: list[np.ndarray], times: np.ndarray | list[float],
                   response: str | np.ndarray = "linear") -> np.ndarray:
    """Robertson fusion (OpenCV) of an exposure series into relative radiance.

    Args:
        images: ``n >= 2`` uint8 images, all ``[h, w]`` or all ``[h, w, 3]``.
        times: ``n`` exposure times (seconds or relative), positive.
        response: ``"linear"``, ``"calibrate"`` (``cv2.createCalibrateRobertson`` on this series)
            or a float32 ``[256, 1, 3]`` response curve.

    Returns:
        float32 ``[h, w]`` or ``[h, w, 3]`` radiance (arbitrary linear units), saturation fixed.
    """
    rgb, grey = _as_rgb(images)
    t = _check_times(times, len(rgb))
    return _merge(rgb, grey, t, _response_curve(rgb, t, response))


def _merge(rgb: list[np.ndarray], grey: bool, t: np.ndarray, resp: np.ndarray) -> np.ndarray:
    rad = fix_saturation(cv2.createMergeRobertson().process(rgb, t, resp), rgb, t)
    return rad[..., 0].copy() if grey else rad


def _check_times(times: np.ndarray | list[float], n: int) -> np.ndarray:
    t = np.asarray(times, dtype=np.float32).reshape(-1)
    if t.size != n or n < 2 or np.any(t <= 0):
        raise ValueError(f"times must hold {n} positive exposure times (>= 2 images), got {t}")
    return t


def _response_curve(rgb: list[np.ndarray], t: np.ndarray, response: str | np.ndarray) -> np.ndarray:
    """float32 ``[256, 1, 3]`` inverse response for the fusion (see :func:`fuse_exposures`)."""
    if isinstance(response, str):
        if response == "linear":
            resp = linear_response()
        elif response == "calibrate":
            resp = cv2.createCalibrateRobertson().process(rgb, t)
        else:
            raise ValueError(f"response must be 'linear', 'calibrate' or an array, got {response!r}")
    else:
        resp = np.asarray(response, dtype=np.float32)
        if resp.shape != (256, 1, 3):
            raise ValueError(f"response must have shape [256, 1, 3], got {resp.shape}")
    return resp


def fix_saturation(radiance: np.ndarray, images: list[np.ndarray], times: np.ndarray,
                   low: int = 3, high: int = 252) -> np.ndarray:
    """Repair pixels the fusion cannot estimate.

    Pixels saturated (``>= high``) even in the shortest exposure get at least the image's
    largest valid radiance (they are the brightest in the scene); pixels dark (``<= low``) even
    in the longest exposure get at most the smallest; non-finite values are replaced the same way.
    ``radiance`` float32 ``[h, w, 3]``, ``images`` uint8 ``[h, w, 3]``; returns a new array.
    """
    rad = np.array(radiance, dtype=np.float32)
    order = np.argsort(times)
    shortest, longest = images[order[0]], images[order[-1]]
    bad = ~np.isfinite(rad) | (rad <= 0)
    sat = (shortest >= high) | (bad & (longest > low))
    dark = (longest <= low) | (bad & ~sat)
    valid = ~(sat | dark | bad)
    if np.any(valid):
        hi, lo = float(rad[valid].max()), float(rad[valid].min())
    else:
        hi, lo = 1.0, 1e-6
    rad[sat] = np.maximum(np.where(np.isfinite(rad[sat]), rad[sat], hi), hi)
    rad[dark] = np.minimum(np.where(np.isfinite(rad[dark]) & (rad[dark] > 0), rad[dark], lo), lo)
    return np.maximum(rad, np.float32(lo * 0.5 if lo > 0 else 1e-9))


def bracket_range(times: np.ndarray | list[float], response: np.ndarray) -> tuple[float, float]:
    """The fused radiance an exposure series can record, ``(E_min, E_max)``: the inverse response
    of code 0 over the longest exposure time, and of code 255 over the shortest (the units of
    :func:`fuse_exposures`' output). ``response`` float32 ``[256, 1, 3]`` (the fusion's)."""
    resp = np.asarray(response, dtype=np.float64).reshape(256, -1)
    t = np.asarray(times, dtype=np.float64).reshape(-1)
    if t.size < 1 or np.any(~np.isfinite(t)) or np.any(t <= 0):
        raise ValueError(f"times must be positive exposure times, got {t}")
    return float(resp[0].min() / t.max()), float(resp[255].max() / t.min())


def tonemap_log(radiance: np.ndarray, bits: int = 8,
                bounds: tuple[float, float] | None = None) -> np.ndarray:
    """Natural-log tone mapping: ``(ln E - ln E_min) / (ln E_max - ln E_min)`` to 8 or 16 bit.

    ``bounds``: ``(E_min, E_max)`` (e.g. :func:`bracket_range`); radiance outside is clipped.
    None: the image's own smallest and largest positive finite value.

    Returns uint8 (``bits = 8``) or uint16 (``bits = 16``) with the input's shape.
    """
    if bits not in (8, 16):
        raise ValueError(f"bits must be 8 or 16, got {bits}")
    rad = np.asarray(radiance, dtype=np.float64)
    pos = rad[np.isfinite(rad) & (rad > 0)]
    if pos.size == 0:
        raise ValueError("radiance holds no positive finite value")
    if bounds is None:
        e_min, e_max = float(pos.min()), float(pos.max())
    else:
        e_min, e_max = (float(b) for b in bounds)
        if not (np.isfinite(e_min) and np.isfinite(e_max) and 0 < e_min < e_max):
            raise ValueError(f"bounds must be 0 < E_min < E_max (finite), got {bounds}")
    lo, hi = np.log(e_min), np.log(e_max)
    log = np.log(np.clip(np.nan_to_num(rad, nan=e_min), e_min, e_max))
    scale = (2**bits - 1) / max(hi - lo, 1e-12)
    out = np.rint((log - lo) * scale)
    return out.astype(np.uint8 if bits == 8 else np.uint16)


def _check_tonemap(tonemap: str) -> None:
    if tonemap not in TONEMAPS:
        raise ValueError(f"tonemap must be one of {', '.join(TONEMAPS)}, got {tonemap!r}")


def hdr_image(images: list[np.ndarray], times: np.ndarray | list[float], bits: int = 8,
              response: str | np.ndarray = "linear", tonemap: str = "bracket") -> np.ndarray:
    """Full HDR path: fuse -> saturation fix -> log tone mapping (uint8 or uint16, input shape).
    ``tonemap``: the normalisation, one of :data:`TONEMAPS`."""
    _check_tonemap(tonemap)
    rgb, grey = _as_rgb(images)
    t = _check_times(times, len(rgb))
    resp = _response_curve(rgb, t, response)
    bounds = bracket_range(t, resp) if tonemap == "bracket" else None
    return tonemap_log(_merge(rgb, grey, t, resp), bits, bounds)


def radiance_exposure_series(radiance: np.ndarray, params: PhotometricParams, n: int = 5,
                             rng: np.random.Generator | int | None = None, *,
                             zenith: np.ndarray | None = None, exposure: Exposure | None = None,
                             pixel_area: np.ndarray | float = 1.0) -> tuple[list[np.ndarray], np.ndarray]:
    """An exposure bracket of a linear radiance image through the camera model.

    The centre exposure is ``exposure`` or the model's own (fixed, or auto exposure settled on
    this radiance); bracket ``k`` multiplies its time by :func:`exposure_factors` ``[k]`` at the
    same gain. Every bracket is an 8-bit frame (``params.bits`` is ignored) with its own noise,
    drawn in bracket order from ``rng`` (a Generator, a seed, or None for no noise).

    Args:
        radiance: float32 ``[h, w]`` or ``[h, w, 3]`` linear radiance (>= 0).
        zenith: angle off the optical axis per pixel (radians), see
            :func:`sim.camera.photometric.panorama_zenith`.
        pixel_area: sensor pixels averaged per output pixel (noise), see
            :func:`sim.camera.photometric.panorama_pixel_area`.

    Returns:
        (``n`` uint8 images shaped like ``radiance``, float32 ``[n]`` exposure times, relative).
    """
    from sim.camera.photometric import as_rng, check_radiance, expose, frame_exposure

    rad = check_radiance(radiance)
    p8 = params if params.bits == 8 else params.replace(bits=8)
    centre = frame_exposure(rad, p8, zenith, exposure)
    gen = as_rng(rng)
    factors = exposure_factors(n)
    images = [expose(rad, p8, gen, zenith=zenith, exposure=centre.scaled(float(f)), pixel_area=pixel_area)
              for f in factors]
    return images, (factors * np.float32(centre.time)).astype(np.float32)


def hdr_from_radiance(radiance: np.ndarray, params: PhotometricParams, n: int = 5,
                      rng: np.random.Generator | int | None = None, *,
                      zenith: np.ndarray | None = None, exposure: Exposure | None = None,
                      bits: int = 16, pixel_area: np.ndarray | float = 1.0,
                      frame_filter: Callable[[np.ndarray], np.ndarray] | None = None,
                      tonemap: str = "bracket") -> np.ndarray:
    """Bracket (:func:`radiance_exposure_series`) -> Robertson fusion with the model's inverse
    response -> saturation fix -> log tone mapping; uint8 or uint16 shaped like ``radiance``.
    ``frame_filter`` (e.g. the unfolding prefilter) is applied to every 8-bit bracket frame
    before the fusion, as to a real camera's frames. ``tonemap``: one of :data:`TONEMAPS`."""
    from sim.camera.photometric import fusion_response

    _check_tonemap(tonemap)
    images, times = radiance_exposure_series(radiance, params, n, rng, zenith=zenith,
                                             exposure=exposure, pixel_area=pixel_area)
    if frame_filter is not None:
        images = [frame_filter(im) for im in images]
    return hdr_image(images, times, bits, fusion_response(params), tonemap)
