"""Expand a :class:`~sim.capture.spec.DatasetSpec` into the ordered list of capture jobs.

One job = one camera pose: a (setting, variant, grid node, heading); it produces one image per
format of the spec. The list is deterministic: settings and variants in spec order, then rows
``iy``, columns ``ix`` and headings ascending. Every job draws its random numbers from its own
counter-based RNG keyed by ``(spec.seed, setting, variant, ix, iy, heading)``
(:func:`job_randint`), so the poses (and therefore the images) do not depend on how many
workers run or in which order they take the jobs.

Grid geometry (positions relative to node (0, 0), metres):

- ``square``: ``x = ix*d``, ``y = iy*d``.
- ``triangle`` (equilateral, paper 000): ``x = ix*d + (iy % 2)*d/2``, ``y = iy*d*sqrt(3)/2``.

Random forward-direction shift (paper 000, ``random_shift: true``): the paper shifts each
panorama horizontally by a uniformly drawn integer number of columns. Here the shift is drawn as
an integer ``k`` uniform in ``[0, n)`` with ``n`` = the greatest common divisor of the spec's
panorama widths (288 for ``pano288`` alone, 96 for 288 and 384; 360 if only ``fisheye``), and the
camera is rendered at ``yaw = heading + 2*pi*k/n``: every panorama format sees a whole-column
shift, and the recorded yaw is the true one.

Continuous random yaw (``random_yaw: true``): the robot is rendered at ``yaw = heading + u``
with ``u`` uniform in ``[0, 2*pi)`` from the job's own RNG (:func:`job_uniform`), so relative
orientations between images are not multiples of the 90 deg headings (paper 001's robot headings
were only nominal). ``shift`` stays 0; the recorded yaw is the true one.

Random tilt per image (a variant's ``random_tilt_deg: r > 0``): every job of the variant draws its
own tilt of magnitude ``r * sqrt(u1)`` in the direction ``2*pi*u2`` (uniform over the disc of
radius ``r`` degrees; ``u1``, ``u2`` from the job's RNG, streams apart from the yaw's) and adds
``(m*cos(d), m*sin(d))`` to the variant's fixed ``tilt_x``/``tilt_y``. Two images of such a variant
are tilted differently, so their relative rotation is not a pure yaw (paper 001 Section 2.4.3:
tilts up to 3 deg from rough ground). The recorded ``tilt_x``/``tilt_y`` are the drawn ones.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from functools import reduce

import numpy as np

from sim.capture.spec import DatasetSpec, GridSpec, SettingSpec

__all__ = ["CaptureJob", "plan_jobs", "grid_positions", "grid_size", "shift_steps", "job_randint",
           "job_uniform", "random_tilt", "plan_table", "FORMAT_WIDTHS"]

FORMAT_WIDTHS = {"pano288": 288, "pano384": 384, "pano384full": 384}


@dataclass(frozen=True)
class CaptureJob:
    """One capture pose. Angles in radians; ``x``, ``y`` in metres relative to grid node (0, 0).

    Attributes:
        setting, variant: names from the spec.
        ix, iy: grid node (column along x, row along y).
        heading: nominal heading in whole degrees (file name part).
        x, y: node position relative to the grid origin, metres.
        yaw: heading plus the random shift, radians in [0, 2*pi).
        shift: the random shift in steps of ``2*pi/shift_steps(spec)`` (0 without shift).
        tilt_x, tilt_y: camera tilt about the world x then y axis, radians.
        scene_variant: scene variant to apply before rendering.
    """

    setting: str
    variant: str
    ix: int
    iy: int
    heading: int
    x: float
    y: float
    yaw: float
    shift: int
    tilt_x: float
    tilt_y: float
    scene_variant: str

    @property
    def key(self) -> str:
        """Unique job id ``setting/variant/ix_iy_heading`` (also its sidecar record's name)."""
        return f"{self.setting}/{self.variant}/{self.ix}_{self.iy}_{self.heading}"

    def image_path(self, fmt: str) -> str:
        """Relative path of this job's image in format ``fmt`` (POSIX separators)."""
        return f"images/{self.setting}/{self.variant}/{fmt}/{self.ix}_{self.iy}_{self.heading}.png"


def grid_positions(grid: GridSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Nodes of ``grid`` in row-major order (``iy`` outer, ``ix`` inner).

    Returns:
        ``(ix, iy, x, y)``: int64 ``[n]``, int64 ``[n]``, float64 ``[n]``, float64 ``[n]`` (metres,
        relative to node (0, 0)), ``n = nx*ny``.
    """
    iy, ix = np.meshgrid(np.arange(grid.ny), np.arange(grid.nx), indexing="ij")
    ix, iy = ix.ravel().astype(np.int64), iy.ravel().astype(np.int64)
    d = grid.spacing
    if grid.layout == "square":
        return ix, iy, ix * d, iy * d
    return ix, iy, ix * d + (iy % 2) * (d / 2.0), iy * (d * math.sqrt(3.0) / 2.0)


def grid_size(grid: GridSpec) -> tuple[float, float]:
    """Extent (width along x, depth along y) of the grid's nodes, metres."""
    _, _, x, y = grid_positions(grid)
    return float(x.max()), float(y.max())


def shift_steps(spec: DatasetSpec) -> int:
    """Number of distinct random-shift yaws: gcd of the panorama widths (360 for fisheye only)."""
    widths = [FORMAT_WIDTHS[f] for f in spec.formats if f in FORMAT_WIDTHS]
    return reduce(math.gcd, widths) if widths else 360


def job_randint(seed: int, setting: str, variant: str, ix: int, iy: int, heading: int, n: int) -> int:
    """Uniform integer in ``[0, n)`` from the job's own counter-based RNG: the 64-bit BLAKE2b
    digest ``h`` of (seed, setting, variant, ix, iy, heading) mapped to ``(h * n) >> 64``.
    Independent of job order and worker count, and cheap (about 1 us per job)."""
    key = f"{seed}|{setting}|{variant}|{ix}|{iy}|{heading}".encode()
    h = int.from_bytes(hashlib.blake2b(key, digest_size=8, person=b"panonav-shift").digest(), "little")
    return (h * n) >> 64


_STREAMS = {"yaw": b"panonav-yaw", "tilt-size": b"panonav-tilt-r", "tilt-direction": b"panonav-tilt-d"}


def job_uniform(seed: int, setting: str, variant: str, ix: int, iy: int, heading: int,
                stream: str = "yaw") -> float:
    """Uniform float in ``[0, 1)`` from the job's own counter-based RNG (53 bits of a BLAKE2b
    digest of the job, personalised apart from :func:`job_randint`); ``stream`` (``yaw``,
    ``tilt-size``, ``tilt-direction``) gives independent numbers for the same job."""
    if stream not in _STREAMS:
        raise ValueError(f"unknown random stream {stream!r}; valid: {sorted(_STREAMS)}")
    key = f"{seed}|{setting}|{variant}|{ix}|{iy}|{heading}".encode()
    h = int.from_bytes(hashlib.blake2b(key, digest_size=8, person=_STREAMS[stream]).digest(), "little")
    return (h >> 11) / float(1 << 53)


def random_tilt(seed: int, setting: str, variant: str, ix: int, iy: int, heading: int,
                max_deg: float) -> tuple[float, float]:
    """The job's random tilt ``(tilt_x, tilt_y)`` in radians, magnitude at most ``max_deg`` degrees
    (uniform over that disc; module docstring)."""
    args = (seed, setting, variant, ix, iy, heading)
    m = math.radians(max_deg) * math.sqrt(job_uniform(*args, stream="tilt-size"))
    d = 2.0 * math.pi * job_uniform(*args, stream="tilt-direction")
    return m * math.cos(d), m * math.sin(d)


def _setting_jobs(spec: DatasetSpec, s: SettingSpec, steps: int) -> list[CaptureJob]:
    ix, iy, x, y = grid_positions(s.grid)
    jobs = []
    for v in s.variants:
        tx, ty = math.radians(v.tilt_x_deg), math.radians(v.tilt_y_deg)
        for n in range(ix.size):
            for h in spec.headings_deg:
                heading = int(h)
                shift = 0
                if spec.random_shift:
                    shift = job_randint(spec.seed, s.name, v.name, int(ix[n]), int(iy[n]), heading, steps)
                yaw = math.fmod(math.radians(heading) + 2.0 * math.pi * shift / steps, 2.0 * math.pi)
                if spec.random_yaw:
                    u = job_uniform(spec.seed, s.name, v.name, int(ix[n]), int(iy[n]), heading)
                    yaw = math.fmod(math.radians(heading) + 2.0 * math.pi * u, 2.0 * math.pi)
                jx, jy = tx, ty
                if v.random_tilt_deg:
                    rx, ry = random_tilt(spec.seed, s.name, v.name, int(ix[n]), int(iy[n]), heading,
                                         v.random_tilt_deg)
                    jx, jy = tx + rx, ty + ry
                jobs.append(CaptureJob(s.name, v.name, int(ix[n]), int(iy[n]), heading,
                                       round(float(x[n]), 9), round(float(y[n]), 9), yaw, shift,
                                       jx, jy, v.scene_variant))
    return jobs


def plan_jobs(spec: DatasetSpec) -> list[CaptureJob]:
    """All capture jobs of ``spec`` in their canonical order (see the module docstring)."""
    steps = shift_steps(spec)
    return [job for s in spec.settings for job in _setting_jobs(spec, s, steps)]


def plan_table(spec: DatasetSpec, jobs: list[CaptureJob] | None = None) -> dict[str, np.ndarray]:
    """The index table the plan will produce, without rendering (no ``path`` hashes).

    Returns:
        Columns as arrays, one row per (job, format) in job order: ``setting``, ``variant``,
        ``format``, ``path`` (object/str), ``ix``, ``iy``, ``heading``, ``shift`` (int64), ``x``,
        ``y``, ``yaw``, ``tilt_x``, ``tilt_y`` (float64) and ``sha256`` (empty strings).
    """
    jobs = plan_jobs(spec) if jobs is None else jobs
    rows = [(j, f) for j in jobs for f in spec.formats]
    cols: dict[str, np.ndarray] = {
        "setting": np.array([j.setting for j, _ in rows], dtype=object),
        "variant": np.array([j.variant for j, _ in rows], dtype=object),
        "format": np.array([f for _, f in rows], dtype=object),
        "path": np.array([j.image_path(f) for j, f in rows], dtype=object),
        "sha256": np.array(["" for _ in rows], dtype=object),
    }
    for name in ("ix", "iy", "heading", "shift"):
        cols[name] = np.array([getattr(j, name) for j, _ in rows], dtype=np.int64)
    for name in ("x", "y", "yaw", "tilt_x", "tilt_y"):
        cols[name] = np.array([getattr(j, name) for j, _ in rows], dtype=np.float64)
    return cols
