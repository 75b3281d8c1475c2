"""Camera sources for hardware in the loop, behind one small interface.

Every source returns raw fisheye frames as uint8 ``[H, W, 3]`` RGB arrays (a grey camera's
frames are repeated to three channels) and, where it can, exposure series for HDR:

- :class:`FolderCamera`: replays an image folder (sorted by file name). A frame is an image file
  (``.png .jpg .jpeg .pgm .ppm .bmp .tif``) or a sub-folder holding one exposure series, files
  named ``<anything>_<microseconds>us.<ext>`` (e.g. ``e_8000us.png``);
- :class:`OpenCVCamera`: ``cv2.VideoCapture`` (V4L2 / UVC webcams, or a video file / image
  sequence pattern), with manual exposure where the driver supports it (V4L2: ``CAP_PROP_EXPOSURE``
  in units of 100 us);
- :class:`IDSPeakCamera`: IDS industrial cameras through the IDS peak SDK (optional extra
  ``pip install 'panonav[ids]'``; the IDS peak drivers must be installed on the machine).

Specs for :func:`open_camera`: ``folder:PATH`` (``folder-loop:PATH`` starts again after the
last frame), ``opencv:INDEX`` / ``opencv:/dev/videoN`` /
``opencv:FILE``, ``ids:INDEX``. HDR series go through the simulator's fusion and tone mapping
(:func:`sim.hil.unfold.observe` -> :func:`sim.render.hdr.hdr_image`).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import Protocol

import cv2
import numpy as np

__all__ = ["CameraSource", "FolderCamera", "OpenCVCamera", "IDSPeakCamera", "open_camera",
           "exposure_series_times", "IMAGE_SUFFIXES"]

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".pgm", ".ppm", ".bmp", ".tif", ".tiff")
_EXPOSURE_NAME = re.compile(r".*_(\d+(?:\.\d+)?)us$")


class CameraSource(Protocol):
    """What capture and the hardware env need from a camera.

    Attributes:
        name: the spec it was opened with (for messages).
        supports_exposure: :meth:`grab_exposures` can deliver a series.
    """

    name: str
    supports_exposure: bool

    def grab(self) -> np.ndarray:
        """One frame: uint8 ``[H, W, 3]`` RGB."""
        ...

    def grab_exposures(self, times_s: Sequence[float]) -> tuple[list[np.ndarray], np.ndarray]:
        """An exposure series: (uint8 ``[H, W, 3]`` frames, float32 ``[n]`` exposure times in s)."""
        ...

    def close(self) -> None: ...


def exposure_series_times(base_s: float, n: int = 5) -> np.ndarray:
    """float32 ``[n]`` exposure times halving around ``base_s`` seconds (4x .. 1/4x for n = 5),
    the factors of the simulator's series (:func:`sim.render.hdr.exposure_factors`)."""
    from sim.render.hdr import exposure_factors

    if not base_s > 0:
        raise ValueError(f"base exposure must be > 0 seconds, got {base_s!r}")
    return (exposure_factors(n) * np.float32(base_s)).astype(np.float32)


def _rgb(img: np.ndarray, source: str) -> np.ndarray:
    """uint8 RGB ``[H, W, 3]`` from an OpenCV BGR/grey/16-bit frame."""
    if img is None:
        raise ValueError(f"{source}: not a readable image")
    if img.dtype == np.uint16:
        img = (img >> 8).astype(np.uint8)
    if img.dtype != np.uint8:
        raise ValueError(f"{source}: expected an 8- or 16-bit image, got {img.dtype}")
    if img.ndim == 2:
        return cv2.cvtColor(img, cv2.COLOR_GRAY2RGB)
    if img.shape[2] == 4:
        return cv2.cvtColor(img, cv2.COLOR_BGRA2RGB)
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


def _read(path: Path) -> np.ndarray:
    return _rgb(cv2.imread(str(path), cv2.IMREAD_UNCHANGED), str(path))


class FolderCamera:
    """Replay of an image folder: each :meth:`grab` returns the next frame (see module doc).

    Args:
        folder: the folder.
        loop: start again after the last frame (else ``grab`` raises ``ValueError``).

    Raises:
        ValueError: no such folder, or no frame in it.
    """

    def __init__(self, folder: str | Path, loop: bool = False) -> None:
        self.folder = Path(folder)
        self.name = f"folder:{self.folder}"
        if not self.folder.is_dir():
            raise ValueError(f"camera {self.name}: not a folder")
        self.frames = sorted(p for p in self.folder.iterdir()
                             if p.is_dir() or p.suffix.lower() in IMAGE_SUFFIXES)
        if not self.frames:
            raise ValueError(f"camera {self.name}: no images (expected {', '.join(IMAGE_SUFFIXES)} "
                             "files or exposure-series sub-folders)")
        self.loop = loop
        self.index = 0
        self.supports_exposure = any(p.is_dir() for p in self.frames)

    def _next(self) -> Path:
        if self.index >= len(self.frames):
            if not self.loop:
                raise ValueError(f"camera {self.name}: all {len(self.frames)} frames replayed")
            self.index = 0
        p = self.frames[self.index]
        self.index += 1
        return p

    def _series(self, folder: Path) -> tuple[list[np.ndarray], np.ndarray]:
        items = []
        for p in sorted(folder.iterdir()):
            m = _EXPOSURE_NAME.fullmatch(p.stem)
            if p.suffix.lower() in IMAGE_SUFFIXES and m:
                items.append((float(m.group(1)) * 1e-6, p))
        if len(items) < 2:
            raise ValueError(f"camera {self.name}: {folder} holds {len(items)} exposure images; "
                             "expected >= 2 named <name>_<microseconds>us.<ext>")
        items.sort(reverse=True)  # longest first, like the simulator's series
        return [_read(p) for _, p in items], np.array([t for t, _ in items], dtype=np.float32)

    def grab(self) -> np.ndarray:
        p = self._next()
        if p.is_dir():
            images, times = self._series(p)
            return images[len(images) // 2]
        return _read(p)

    def grab_exposures(self, times_s: Sequence[float]) -> tuple[list[np.ndarray], np.ndarray]:
        """The next frame's recorded series (its own times; ``times_s`` only sets the count)."""
        p = self._next()
        if not p.is_dir():
            raise ValueError(f"camera {self.name}: frame {p.name} is a single image, not an exposure "
                             "series folder")
        images, times = self._series(p)
        if len(images) != len(times_s):
            raise ValueError(f"camera {self.name}: {p.name} holds {len(images)} exposures, "
                             f"{len(times_s)} requested")
        return images, times

    def close(self) -> None:
        pass


class OpenCVCamera:
    """A ``cv2.VideoCapture`` device or file.

    Args:
        device: camera index (``0``), device path (``/dev/video0``) or a video / image sequence.
        size: requested ``(width, height)``; ``None`` keeps the device's.
        settle_frames: frames dropped after an exposure change (the sensor applies it late).
        read_retries: failed reads tolerated per grab before it raises.

    Raises:
        ValueError: the device cannot be opened.
    """

    def __init__(self, device: int | str, size: tuple[int, int] | None = None,
                 settle_frames: int = 3, read_retries: int = 5) -> None:
        self.name = f"opencv:{device}"
        dev = int(device) if isinstance(device, int) or str(device).isdigit() else str(device)
        live = isinstance(dev, int) or str(dev).startswith("/dev/")
        self.cap = cv2.VideoCapture(dev, cv2.CAP_V4L2) if live else cv2.VideoCapture(dev)
        if not self.cap.isOpened():
            raise ValueError(f"camera {self.name}: cannot open (is it connected, and is the user in "
                             "the video group?)")
        if size is not None:
            self.cap.set(cv2.CAP_PROP_FRAME_WIDTH, int(size[0]))
            self.cap.set(cv2.CAP_PROP_FRAME_HEIGHT, int(size[1]))
        self.settle_frames, self.read_retries = int(settle_frames), int(read_retries)
        # V4L2 manual exposure: auto-exposure mode 1 = manual; a device that refuses keeps auto.
        self.supports_exposure = bool(live and self.cap.set(cv2.CAP_PROP_AUTO_EXPOSURE, 1)
                                      and self.cap.get(cv2.CAP_PROP_EXPOSURE) > 0)

    def grab(self) -> np.ndarray:
        for _ in range(self.read_retries + 1):
            ok, frame = self.cap.read()
            if ok and frame is not None:
                return _rgb(frame, self.name)
        raise ValueError(f"camera {self.name}: no frame after {self.read_retries + 1} reads")

    def grab_exposures(self, times_s: Sequence[float]) -> tuple[list[np.ndarray], np.ndarray]:
        if not self.supports_exposure:
            raise ValueError(f"camera {self.name}: the device does not support manual exposure; "
                             "capture without --hdr")
        images = []
        for t in times_s:
            self.cap.set(cv2.CAP_PROP_EXPOSURE, float(t) * 1e4)  # V4L2 unit: 100 us
            for _ in range(self.settle_frames):
                self.cap.read()
            images.append(self.grab())
        return images, np.asarray(times_s, dtype=np.float32)

    def close(self) -> None:
        self.cap.release()


def _import_ids():
    try:
        from ids_peak import ids_peak, ids_peak_ipl_extension
        from ids_peak_ipl import ids_peak_ipl
    except ImportError:
        raise ImportError("the IDS peak camera needs the optional extra: pip install 'panonav[ids]' "
                          "(and the IDS peak SDK drivers from ids-imaging.com on this machine)") from None
    return ids_peak, ids_peak_ipl_extension, ids_peak_ipl


class IDSPeakCamera:
    """An IDS camera through the IDS peak SDK (GenICam nodes ``ExposureTime`` in microseconds).

    Needs the device and the SDK; not exercised by the test suite (see README "Hardware").

    Args:
        index: device number in the SDK's device list.
        timeout_ms: bound on waiting for one frame.
    """

    def __init__(self, index: int = 0, timeout_ms: int = 2000) -> None:
        peak, ext, ipl = _import_ids()
        self._peak, self._ext, self._ipl = peak, ext, ipl
        self.name = f"ids:{index}"
        self.timeout_ms = int(timeout_ms)
        peak.Library.Initialize()
        manager = peak.DeviceManager.Instance()
        manager.Update()
        devices = manager.Devices()
        if len(devices) <= index:
            raise ValueError(f"camera {self.name}: {len(devices)} IDS device(s) found")
        self.device = devices[index].OpenDevice(peak.DeviceAccessType_Control)
        self.nodes = self.device.RemoteDevice().NodeMaps()[0]
        self.stream = self.device.DataStreams()[0].OpenDataStream()
        payload = self.nodes.FindNode("PayloadSize").Value()
        for _ in range(self.stream.NumBuffersAnnouncedMinRequired()):
            self.stream.QueueBuffer(self.stream.AllocAndAnnounceBuffer(payload))
        self.nodes.FindNode("TLParamsLocked").SetValue(1)
        self.stream.StartAcquisition()
        self.nodes.FindNode("AcquisitionStart").Execute()
        self.supports_exposure = True

    def grab(self) -> np.ndarray:
        buf = self.stream.WaitForFinishedBuffer(self.timeout_ms)
        try:
            img = self._ext.BufferToImage(buf).ConvertTo(self._ipl.PixelFormatName_RGB8)
            return np.array(img.get_numpy_3D(), dtype=np.uint8, copy=True)
        finally:
            self.stream.QueueBuffer(buf)

    def grab_exposures(self, times_s: Sequence[float]) -> tuple[list[np.ndarray], np.ndarray]:
        images = []
        for t in times_s:
            self.nodes.FindNode("ExposureTime").SetValue(float(t) * 1e6)
            self.grab()  # a frame exposed before the change may still be queued
            images.append(self.grab())
        return images, np.asarray(times_s, dtype=np.float32)

    def close(self) -> None:
        try:
            self.nodes.FindNode("AcquisitionStop").Execute()
            self.stream.StopAcquisition()
        finally:
            self._peak.Library.Close()


def open_camera(spec: str) -> CameraSource:
    """Open the camera named by ``spec`` (``folder:PATH``, ``folder-loop:PATH``, ``opencv:DEV``,
    ``ids:INDEX``).

    Raises:
        ValueError: a malformed spec or a camera that cannot be opened. ImportError: ``ids:``
            without the optional extra (with the install command).
    """
    kind, _, rest = str(spec).partition(":")
    if kind in ("folder", "folder-loop") and rest:
        return FolderCamera(rest, loop=kind == "folder-loop")
    if kind == "opencv" and rest:
        return OpenCVCamera(rest)
    if kind == "ids":
        if rest and not rest.isdigit():
            raise ValueError(f"camera spec {spec!r}: expected ids:INDEX (an integer)")
        return IDSPeakCamera(int(rest or 0))
    raise ValueError(f"camera spec {spec!r}: expected folder:PATH, folder-loop:PATH, "
                     "opencv:INDEX|/dev/videoN|FILE or ids:INDEX")
