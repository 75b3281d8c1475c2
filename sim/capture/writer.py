"""Atomic, resumable writing of a grid dataset; this docstring is the on-disk format.

The files themselves (PNGs, checksums, index tables, metadata.json) are written by
:mod:`vpr.data.store`, shared with the importers of published databases; this module adds the
capture jobs' sidecar records and resuming.

On-disk format (format version 1), readable without panonav::

    DIR/
      metadata.json            the dataset description (below)
      index.parquet            the index table (one row per image)
      index.csv                the same table as CSV (header row, UTF-8, ',' separated)
      images/<setting>/<variant>/<format>/<ix>_<iy>_<heading>.png
      records/<setting>/<variant>/<ix>_<iy>_<heading>.json     per-job sidecar records
      .ray/                    (``--ray local`` only) Ray's session files; not part of the data

Images: PNG. 8-bit grey (``pano288``) or 8-bit RGB (``pano384``, ``pano384full``, ``fisheye``);
16-bit (same channels) when the spec has ``hdr: true`` (log tone mapping to 0..65535). Panorama
conventions: row 0 = highest elevation (each format's row elevations are in ``metadata.json``),
column ``j`` = azimuth ``2*pi*j/w`` counter-clockwise seen from above, column 0 = camera forward.

Index columns (in this order; one row per image):

=========  =======  ===========================================================================
setting    string   setting name (a scene)
variant    string   appearance variant name (illumination / tilt / rearranged objects)
ix, iy     int64    grid node: column (along x) and row (along y); positives share (ix, iy)
heading    int64    nominal heading, whole degrees (file name part)
x, y       float64  node position relative to grid node (0, 0), metres (world = origin + (x, y),
                    the setting's ``origin`` in metadata.json)
yaw        float64  camera yaw in the world, radians in [0, 2*pi): heading + random shift
tilt_x     float64  camera tilt about the world x axis, radians (applied first)
tilt_y     float64  camera tilt about the world y axis, radians (applied second)
shift      int64    random forward-direction shift in steps of 2*pi/shift_steps (metadata.json)
format     string   image format name
path       string   image path relative to DIR, '/' separated
sha256     string   hex SHA-256 of the PNG file's bytes
=========  =======  ===========================================================================

``metadata.json`` keys: ``format`` (``"panonav-grid-dataset"``), ``format_version`` (1),
``panonav_version``, ``name``, ``seed``, ``spec`` (the fully expanded dataset spec, every
variant listed with its ``illumination``, ``arrangement``, ``tilt_x_deg``, ``tilt_y_deg``),
``camera`` (fisheye camera model and its parameters), ``formats`` (per format: ``width``,
``height``, ``channels``, ``bit_depth``, ``row_elevations_deg`` for panoramas, top row first),
``settings`` (per setting: ``scene``, ``split``, ``grid`` {``layout``, ``spacing``, ``nx``,
``ny``}, ``origin`` = world (x, y) of node (0, 0) in metres, ``variants``, ``lighting`` = the
lighting mode it was rendered with, ``classic`` or ``baked`` (the spec's, else the scene's
default), ``real`` for a camera capture; in spec order),
``shift_steps``, ``headings_deg``, ``hdr``, ``units``. Same spec and seed give byte-identical
``metadata.json``, ``index.*`` and images with the same software (scenes, renderer, Mesa,
OpenCV), whatever the number of workers or the engine: there are no time stamps anywhere.

Atomicity and resuming: every file is written to a temporary file in the same folder
(``.<name>.tmp-<pid>``), flushed, ``fsync``-ed and moved into place with ``os.replace``, so a
reader (or a rerun) only ever sees complete files. A job writes its images first and its sidecar
record (the job's index rows with checksums) last; a job counts as done when its record exists
and every image it lists exists with that checksum. ``index.parquet``/``index.csv`` are
assembled from the records at the end of a run, so a run killed at any moment (even by SIGKILL)
never leaves a corrupt index: the rerun re-renders only unfinished jobs, leaves finished files
untouched (an image whose bytes already match is not rewritten), removes stale temporary files
and writes the index again.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from sim.capture.plan import CaptureJob
from vpr.data.atomic import atomic_write_bytes
from vpr.data.store import (
    FORMAT_NAME,
    FORMAT_VERSION,
    INDEX_COLUMNS,
    PNG_PARAMS,
    encode_png,
    read_metadata,
    remove_stale_temp,
    sha256_bytes,
    sha256_file,
    write_index,
    write_metadata,
)

__all__ = ["INDEX_COLUMNS", "FORMAT_NAME", "FORMAT_VERSION", "PNG_PARAMS", "atomic_write_bytes",
           "encode_png", "sha256_bytes", "sha256_file", "record_path", "commit_job", "job_done",
           "remove_stale_temp", "read_records", "write_index", "write_metadata", "read_metadata"]


def record_path(out: Path, job: CaptureJob) -> Path:
    """Sidecar record of ``job``: ``records/<setting>/<variant>/<ix>_<iy>_<heading>.json``."""
    return out / "records" / f"{job.key}.json"


def job_rows(job: CaptureJob, hashes: dict[str, str]) -> list[dict[str, Any]]:
    """The job's index rows (one per format, in ``hashes`` order)."""
    return [{"setting": job.setting, "variant": job.variant, "ix": job.ix, "iy": job.iy,
             "heading": job.heading, "x": job.x, "y": job.y, "yaw": job.yaw,
             "tilt_x": job.tilt_x, "tilt_y": job.tilt_y, "shift": job.shift, "format": fmt,
             "path": job.image_path(fmt), "sha256": sha} for fmt, sha in hashes.items()]


def commit_job(out: Path, job: CaptureJob, pngs: dict[str, bytes]) -> list[dict[str, Any]]:
    """Write a job's PNGs (``{format: bytes}``), then its sidecar record; return its rows.

    An image file whose content already equals the new bytes is left untouched.
    """
    hashes = {}
    for fmt, data in pngs.items():
        sha = sha256_bytes(data)
        path = out / job.image_path(fmt)
        if not (path.is_file() and path.stat().st_size == len(data) and sha256_file(path) == sha):
            atomic_write_bytes(path, data)
        hashes[fmt] = sha
    rows = job_rows(job, hashes)
    atomic_write_bytes(record_path(out, job), json.dumps({"job": job.key, "rows": rows}).encode())
    return rows


def _load_record(out: Path, job: CaptureJob) -> list[dict[str, Any]] | None:
    try:
        rec = json.loads(record_path(out, job).read_bytes())
    except (OSError, ValueError):
        return None
    return rec.get("rows") if isinstance(rec, dict) and rec.get("job") == job.key else None


def job_done(out: Path, job: CaptureJob, formats: tuple[str, ...]) -> list[dict[str, Any]] | None:
    """The job's rows if it is complete and consistent (record matches the job, every image
    exists with its checksum), else ``None``."""
    rows = _load_record(out, job)
    if rows is None or [r.get("format") for r in rows] != list(formats):
        return None
    expected = job_rows(job, {r["format"]: r.get("sha256", "") for r in rows})
    if rows != expected:
        return None
    for r in rows:
        p = out / r["path"]
        if not p.is_file() or sha256_file(p) != r["sha256"]:
            return None
    return rows


def read_records(out: Path, jobs: list[CaptureJob]) -> list[dict[str, Any]]:
    """Index rows of ``jobs`` (plan order) from their sidecar records; raises if one is missing."""
    rows = []
    for job in jobs:
        rec = _load_record(out, job)
        if rec is None:
            raise ValueError(f"{record_path(out, job)}: missing or corrupt sidecar record")
        rows.extend(rec)
    return rows
