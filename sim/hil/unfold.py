"""Unfold real fisheye frames into the dataset's formats, with the simulator's HDR path.

:class:`FisheyeUnfolder` precomputes, per panorama format, one ``cv2.remap`` map from the
panorama's pixel directions (:meth:`vpr.data.formats.PanoramaFormat.directions`: row elevations of
the format, column ``j`` at azimuth ``2*pi*j/w`` counter-clockwise from the camera's forward) to
fisheye pixels through the calibrated camera model (``CameraModel.project``: equidistant or
OCamCalib). Directions outside the lens's field of view come out black. ``fisheye`` passes the
raw frame through (its size must match the calibration). Grey formats convert RGB to grey
before remapping, as the renderer does.

:func:`observe` turns one camera grab (or, with HDR, one exposure series) into ``{format: image}``:
an HDR series is unfolded exposure by exposure and each format fused and tone-mapped with
:func:`sim.render.hdr.hdr_image`, the same call the simulator's dataset generation makes.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from sim.camera.models import CameraModel
from vpr.data.formats import get_format

__all__ = ["FisheyeUnfolder", "observe"]

FISHEYE = "fisheye"


class FisheyeUnfolder:
    """Remap maps from one calibrated fisheye camera to the given formats.

    Args:
        camera: the calibrated model; its ``size`` is the frame size ``(width, height)``.
        formats: ``pano288``, ``pano384``, ``pano384full`` and/or ``fisheye``.

    Raises:
        ValueError: an unknown format.
    """

    def __init__(self, camera: CameraModel, formats: Sequence[str]) -> None:
        self.camera = camera
        self.formats = tuple(formats)
        self._maps: dict[str, tuple[np.ndarray, np.ndarray, int]] = {}
        for fmt in self.formats:
            if fmt == FISHEYE:
                continue
            pf = get_format(fmt)
            dirs = pf.directions().reshape(-1, 3)
            px = camera.project(dirs)
            ok = camera.in_fov(dirs) & np.all(np.isfinite(px), axis=1)
            px[~ok] = -10.0
            x = px[:, 0].reshape(pf.height, pf.width).astype(np.float32)
            y = px[:, 1].reshape(pf.height, pf.width).astype(np.float32)
            m1, m2 = cv2.convertMaps(x, y, cv2.CV_16SC2)
            self._maps[fmt] = (m1, m2, pf.channels)

    def _check(self, frame: np.ndarray) -> None:
        w, h = self.camera.size
        if not (isinstance(frame, np.ndarray) and frame.dtype in (np.uint8, np.uint16)
                and frame.shape == (h, w, 3)):
            got = f"{frame.dtype} {frame.shape}" if isinstance(frame, np.ndarray) else type(frame).__name__
            raise ValueError(f"frame must be uint8/uint16 [{h}, {w}, 3] RGB (the calibration's size), "
                             f"got {got}")

    def unfold(self, frame: np.ndarray) -> dict[str, np.ndarray]:
        """``{format: image}`` of one RGB frame (uint8 or uint16 ``[H, W, 3]``): panoramas
        ``[h, w]`` (grey) or ``[h, w, 3]``, the fisheye frame itself; same dtype as the frame."""
        self._check(frame)
        out: dict[str, np.ndarray] = {}
        grey = None
        for fmt in self.formats:
            if fmt == FISHEYE:
                out[fmt] = frame
                continue
            m1, m2, channels = self._maps[fmt]
            src = frame
            if channels == 1:
                if grey is None:
                    grey = cv2.cvtColor(frame, cv2.COLOR_RGB2GRAY)
                src = grey
            out[fmt] = cv2.remap(src, m1, m2, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                                 borderValue=0)
        return out


def observe(camera, unfolder: FisheyeUnfolder, hdr: bool = False,
            exposure_times_s: Sequence[float] | None = None) -> dict[str, np.ndarray]:
    """Grab from ``camera`` (a :class:`sim.hil.camera.CameraSource`) and unfold.

    Args:
        camera: the source.
        unfolder: maps for the wanted formats.
        hdr: grab an exposure series and fuse it (Robertson, saturation fix, log tone map to
            16 bit, as ``dataset generate`` with ``hdr: true``).
        exposure_times_s: the series' exposure times (seconds; required with ``hdr``).

    Returns:
        ``{format: uint8 image}`` (``uint16`` with ``hdr``), shapes as :meth:`FisheyeUnfolder.unfold`.
    """
    if not hdr:
        return unfolder.unfold(camera.grab())
    if exposure_times_s is None or len(exposure_times_s) < 2:
        raise ValueError(f"hdr needs >= 2 exposure times, got {exposure_times_s!r}")
    from sim.render.hdr import hdr_image

    frames, times = camera.grab_exposures(exposure_times_s)
    unfolded = [unfolder.unfold(f) for f in frames]
    return {fmt: hdr_image([u[fmt] for u in unfolded], times, bits=16) for fmt in unfolder.formats}
