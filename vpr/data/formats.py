"""Unfolded panorama formats: image size, channels and the elevation of every row.

A panorama is an array ``[h, w, c]`` (or ``[h, w]`` for grey): row 0 is the highest elevation,
column ``j`` is azimuth ``2*pi*j/w`` in the robot frame, counter-clockwise seen from above, column 0
= robot forward (+x). Every format states the elevation of each of its rows; consumers (edge filter,
scale planes) look elevations up here, producers (the renderer) sample the camera along them.

Built-in formats (DESIGN.md "Camera and panorama pipeline"):

- ``pano288``: 288 x 48 grey, row ``r`` at elevation ``75 deg * (1 - r/47)`` (row 47 = horizon).
- ``pano384``: 384 x 64 colour, the bottom 64 rows of a 384 x 99 image whose rows are linear in
  zenith angle from 0 to 92.5 deg (about 57 deg elevation down to -2.5 deg).
- ``pano384full``: the uncropped 384 x 99 colour image.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["PanoramaFormat", "FORMATS", "get_format", "format_names", "format_info",
           "format_from_info", "builtin_match"]


@dataclass(frozen=True)
class PanoramaFormat:
    """Geometry of an unfolded panorama.

    Attributes:
        name: format name (e.g. ``"pano288"``).
        width: number of columns ``w`` (azimuth step ``2*pi/w``).
        channels: 1 (grey) or 3 (RGB).
        elevations: float64 ``[h]``, elevation of each row in radians, strictly decreasing
            (row 0 highest).
    """

    name: str
    width: int
    channels: int
    elevations: np.ndarray = field(repr=False)

    def __post_init__(self) -> None:
        elev = np.asarray(self.elevations, dtype=np.float64)
        if elev.ndim != 1 or elev.size < 2:
            raise ValueError(f"format {self.name!r}: elevations must be a 1-D array of >= 2 rows, "
                             f"got shape {elev.shape}")
        if not np.all(np.diff(elev) < 0):
            raise ValueError(f"format {self.name!r}: elevations must decrease strictly from row 0")
        if np.any(np.abs(elev) >= np.pi / 2):
            raise ValueError(f"format {self.name!r}: elevations must lie in (-90, 90) degrees")
        if self.width < 2:
            raise ValueError(f"format {self.name!r}: width must be >= 2, got {self.width}")
        if self.channels not in (1, 3):
            raise ValueError(f"format {self.name!r}: channels must be 1 or 3, got {self.channels}")
        elev.setflags(write=False)
        object.__setattr__(self, "elevations", elev)

    @property
    def height(self) -> int:
        """Number of rows ``h``."""
        return int(self.elevations.size)

    @property
    def shape(self) -> tuple[int, ...]:
        """Array shape of one panorama: ``(h, w)`` for grey, ``(h, w, 3)`` for colour."""
        return (self.height, self.width) if self.channels == 1 else (self.height, self.width, 3)

    @property
    def azimuths(self) -> np.ndarray:
        """float64 ``[w]``: azimuth of each column in radians, ``2*pi*j/w``."""
        return 2.0 * np.pi * np.arange(self.width) / self.width

    def directions(self) -> np.ndarray:
        """float64 ``[h, w, 3]`` unit vectors (camera / mount frame: x forward, y left, z up) of the
        pixel centres."""
        el = self.elevations[:, None]
        az = self.azimuths[None, :]
        return np.stack(np.broadcast_arrays(np.cos(el) * np.cos(az), np.cos(el) * np.sin(az),
                                            np.sin(el)), axis=-1)

    def edge_filtered(self) -> PanoramaFormat:
        """The format after the vertical edge filter: one row fewer, each row midway between two."""
        mid = 0.5 * (self.elevations[:-1] + self.elevations[1:])
        return PanoramaFormat(f"{self.name}-edge", self.width, self.channels, mid)

    def pooled(self, factor: int, channels: int | None = None, name: str | None = None) -> PanoramaFormat:
        """The format of ``factor x factor`` block means (:func:`vpr.holistic.preprocessing.average_pool`):
        ``width / factor`` columns, each row the mean elevation of its ``factor`` raw rows.

        Args:
            factor: block side, a positive integer dividing the height and the width.
            channels: channels of the pooled images (default: this format's).
            name: format name (default ``"<name>-pool<factor>"``).
        """
        f = int(factor)
        if f < 1 or self.height % f or self.width % f:
            raise ValueError(f"format {self.name!r}: pooling factor {factor!r} must be a positive integer "
                             f"dividing the image size {self.height} x {self.width}")
        elev = self.elevations.reshape(-1, f).mean(1)
        return PanoramaFormat(name or f"{self.name}-pool{f}", self.width // f,
                              self.channels if channels is None else channels, elev)

    def with_height(self, elevations: np.ndarray, name: str | None = None) -> PanoramaFormat:
        """The same width and channels with other row elevations (radians, decreasing)."""
        return PanoramaFormat(name or f"{self.name}-custom", self.width, self.channels, elevations)


def _pano288() -> PanoramaFormat:
    rows = np.arange(48)
    return PanoramaFormat("pano288", 288, 1, np.deg2rad(75.0 * (1.0 - rows / 47.0)))


def _pano384(crop: bool) -> PanoramaFormat:
    zenith = np.deg2rad(92.5 * np.arange(99) / 98.0)
    elev = np.pi / 2 - zenith
    if crop:
        return PanoramaFormat("pano384", 384, 3, elev[-64:])
    # Row 0 of the full image is the zenith (90 deg), outside the open interval: nudge it inside.
    elev[0] = np.deg2rad(89.999)
    return PanoramaFormat("pano384full", 384, 3, elev)


FORMATS: dict[str, PanoramaFormat] = {
    f.name: f for f in (_pano288(), _pano384(crop=True), _pano384(crop=False))
}


def format_names() -> list[str]:
    """Names of the built-in panorama formats."""
    return sorted(FORMATS)


def get_format(name: str) -> PanoramaFormat:
    """Return the built-in format ``name``; raise ``ValueError`` listing the valid names."""
    try:
        return FORMATS[name]
    except KeyError:
        raise ValueError(f"unknown panorama format {name!r}; expected one of {format_names()}") from None


def format_info(fmt: PanoramaFormat, bit_depth: int) -> dict:
    """The ``metadata.json`` entry of a panorama format: ``width``, ``height``, ``channels``,
    ``bit_depth`` (8 or 16), ``kind`` (``"panorama"``) and ``row_elevations_deg`` (top row first,
    rounded to 1e-9 degrees)."""
    return {"width": fmt.width, "height": fmt.height, "channels": fmt.channels,
            "bit_depth": int(bit_depth), "kind": "panorama",
            "row_elevations_deg": [round(float(e), 9) for e in np.degrees(fmt.elevations)]}


def builtin_match(width: int, channels: int, elevations: np.ndarray, tol: float = 1e-9) -> str | None:
    """Name of the built-in format with this width, channels and row elevations (radians, within
    ``tol``), or ``None``: an imported database in a built-in geometry gets the built-in name."""
    elev = np.asarray(elevations, dtype=np.float64)
    for f in FORMATS.values():
        if (f.width, f.channels, f.height) == (width, channels, elev.size) and \
                np.max(np.abs(f.elevations - elev)) <= tol:
            return f.name
    return None


def format_from_info(name: str, info: object, source: str = "metadata.json") -> PanoramaFormat:
    """The panorama format ``name`` of a dataset from its ``metadata.json`` entry ``info``.

    Built-in names give the built-in format; any other name (an imported database's own geometry)
    is built from the entry's ``width``, ``channels`` and ``row_elevations_deg``.

    Raises:
        ValueError: an unknown name whose entry lacks those keys or holds invalid values.
    """
    if name in FORMATS:
        return FORMATS[name]
    try:
        width, channels = int(info["width"]), int(info["channels"])  # type: ignore[index]
        elev = np.deg2rad(np.asarray(info["row_elevations_deg"], dtype=np.float64))  # type: ignore[index]
    except (KeyError, TypeError, ValueError) as err:
        raise ValueError(f"{source}: formats.{name}: expected width, channels and "
                         f"row_elevations_deg of a panorama format ({type(err).__name__}: {err})") from None
    try:
        return PanoramaFormat(name, width, channels, elev)
    except ValueError as err:
        raise ValueError(f"{source}: formats.{name}: {err}") from None
