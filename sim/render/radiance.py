"""Camera images from linear radiance: the renderer's radiance through the photometric camera.

:func:`render_radiance` is the ONE place that asks a renderer for linear radiance:

- a renderer of a baked model (``renderer.baked``: :mod:`sim.light`) renders linear radiance
  itself with ``render_linear(data, fmt, *, prefilter=False)``: float32 ``[h, w]`` (grey formats,
  Rec.709 luminance) or ``[h, w, 3]`` (colour formats, raw fisheye images), used as it is;
- the classic renderer has none; its uint8 image is linearised with the inverse sRGB curve as a
  stand-in radiance source (:data:`STAND_IN`), so the camera model can run on today's lighting.

:class:`PhotometricCapture` turns such radiance into camera frames (one frame or an HDR bracket)
per panorama format: it knows each format's per-pixel zenith angles (vignetting, metering) and,
in ``"variant"`` exposure mode, the exposure metered once per (setting, variant, format) on a
reference view that the caller renders.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sim.camera.models import CameraModel, EquidistantFisheye
from sim.camera.photometric import (
    METERED_MODES,
    Exposure,
    PhotometricParams,
    expose,
    fisheye_zenith,
    panorama_pixel_area,
    panorama_zenith,
    settle_exposure,
    srgb_to_linear,
)
from vpr.data.formats import PanoramaFormat, get_format

__all__ = ["STAND_IN", "yields_radiance", "render_radiance", "PhotometricCapture"]

STAND_IN = "srgb-linearised"  # name of the stand-in radiance source (classic renderer)


def yields_radiance(renderer: Any) -> bool:
    """True when ``renderer`` renders linear radiance itself (a model with baked lighting)."""
    return bool(getattr(renderer, "baked", False))


def render_radiance(renderer: Any, data: Any, fmt: str | PanoramaFormat | CameraModel,
                    prefilter: bool = False) -> np.ndarray:
    """float32 linear radiance ``[h, w]`` / ``[h, w, 3]`` of one view (>= 0).

    With a radiance renderer (baked lighting) its own ``render_linear``; otherwise the classic
    renderer's uint8 image with the inverse sRGB curve (:data:`STAND_IN`, values in [0, 1]).
    """
    if yields_radiance(renderer):
        rad = np.asarray(renderer.render_linear(data, fmt, prefilter=prefilter), dtype=np.float32)
        return np.maximum(rad, np.float32(0.0))
    img = renderer.render(data, fmt, prefilter=prefilter)
    return srgb_to_linear(img.astype(np.float32) * np.float32(1.0 / 255.0))


class PhotometricCapture:
    """Camera frames from radiance for one camera model (one per renderer / worker).

    Args:
        params: the photometric parameters.
        fisheye: the geometric camera (``None``: the 185 deg equidistant default): its rays give
            the vignetting of ``"fisheye"`` outputs, its pixel density the sensor pixels that one
            panorama pixel averages (the noise of an unfolded real image).
        prefilter: paper 001's 7x7 unfolding prefilter for panorama outputs, applied to the
            quantised frames (after exposure, response, noise and clipping, as on the real
            camera's 8-bit image; :meth:`sim.render.renderer.PanoramaRenderer.prefilter`), with
            ``renderer`` doing the filtering. The radiance given to :meth:`frame` / :meth:`hdr`
            is then unfiltered. Fisheye outputs stay raw.
        renderer: the renderer whose :meth:`prefilter` filters (required with ``prefilter``).
    """

    def __init__(self, params: PhotometricParams, fisheye: CameraModel | None = None,
                 prefilter: bool = False, renderer: Any = None) -> None:
        self.params = params
        self.fisheye = fisheye if fisheye is not None else EquidistantFisheye()
        self.prefilter = bool(prefilter)
        if self.prefilter and renderer is None:
            raise ValueError("PhotometricCapture(prefilter=True) needs the renderer that filters")
        self.renderer = renderer
        self._zenith: dict[str, np.ndarray] = {}
        self._area: dict[str, np.ndarray | float] = {}
        self._exposure: dict[tuple, Exposure] = {}

    def zenith(self, fmt: str | PanoramaFormat) -> np.ndarray:
        """Angle off the optical axis per pixel of ``fmt`` (``[h, 1]`` panoramas, ``[H, W]``
        fisheye), radians."""
        name = fmt.name if isinstance(fmt, PanoramaFormat) else str(fmt)
        if name not in self._zenith:
            if name == "fisheye":
                self._zenith[name] = fisheye_zenith(self.fisheye)
            else:
                self._zenith[name] = panorama_zenith(fmt if isinstance(fmt, PanoramaFormat)
                                                     else get_format(name))
        return self._zenith[name]

    def pixel_area(self, fmt: str | PanoramaFormat) -> np.ndarray | float:
        """Sensor pixels averaged per output pixel before any prefilter: ``[h, 1]`` for
        panoramas (:func:`~sim.camera.photometric.panorama_pixel_area`), 1 for fisheye. (The
        prefilter then averages the noisy frame, as on the real camera.)"""
        name = fmt.name if isinstance(fmt, PanoramaFormat) else str(fmt)
        if name not in self._area:
            if name == "fisheye":
                self._area[name] = 1.0
            else:
                f = fmt if isinstance(fmt, PanoramaFormat) else get_format(name)
                self._area[name] = panorama_pixel_area(f, self.fisheye)
        return self._area[name]

    def needs_reference(self, key: tuple) -> bool:
        """True in a metered mode (``"variant"``, ``"setting"``) while ``key`` (setting, metering
        variant, format) is not metered."""
        return self.params.exposure_mode in METERED_MODES and key not in self._exposure

    def meter(self, key: tuple, fmt: str | PanoramaFormat, radiance: np.ndarray) -> Exposure:
        """Meter the reference view of ``key`` once (settle_exposure) and keep its exposure."""
        if key not in self._exposure:
            self._exposure[key] = settle_exposure(radiance, self.params, self.zenith(fmt))
        return self._exposure[key]

    def exposure(self, key: tuple) -> Exposure | None:
        """The metered exposure of ``key`` (``"variant"``/``"setting"`` mode), else None
        (per-frame rule)."""
        return self._exposure.get(key) if self.params.exposure_mode in METERED_MODES else None

    def _filter(self, fmt: str | PanoramaFormat):
        name = fmt.name if isinstance(fmt, PanoramaFormat) else str(fmt)
        if not self.prefilter or name == "fisheye":
            return None
        return lambda img: self.renderer.prefilter(img, fmt)

    def frame(self, radiance: np.ndarray, fmt: str | PanoramaFormat, seed: np.random.Generator | int | None,
              key: tuple = ()) -> np.ndarray:
        """One camera frame (uint8, or uint16 with codes <= 4095 at 12 bit) of unfiltered
        ``radiance``; prefiltered after quantisation when the capture has ``prefilter``."""
        img = expose(radiance, self.params, seed, zenith=self.zenith(fmt), exposure=self.exposure(key),
                     pixel_area=self.pixel_area(fmt))
        filt = self._filter(fmt)
        return img if filt is None else filt(img)

    def hdr(self, radiance: np.ndarray, fmt: str | PanoramaFormat, seed: int, n: int,
            key: tuple = (), tonemap: str = "bracket") -> np.ndarray:
        """uint16 HDR image: an ``n``-exposure bracket around the frame's exposure, fused and
        log tone-mapped (``tonemap``: :data:`sim.render.hdr.TONEMAPS`)."""
        from sim.render.hdr import hdr_from_radiance

        return hdr_from_radiance(radiance, self.params, n, seed, zenith=self.zenith(fmt),
                                 exposure=self.exposure(key), bits=16,
                                 pixel_area=self.pixel_area(fmt), frame_filter=self._filter(fmt),
                                 tonemap=tonemap)
