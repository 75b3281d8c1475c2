"""Capture a grid dataset with a real camera and PTU, in the format of ``dataset generate``.

:func:`capture` is the library behind ``panonav capture``. It builds an ordinary
:class:`~sim.capture.spec.DatasetSpec` (one setting on ``scene: hardware``, one variant per PTU
tilt, named like the spec's tilt expansion: ``day``, ``day-tiltx-p5``, ...), writes the same
``metadata.json`` (:func:`sim.capture.engine.build_metadata`), commits every job with the same
atomic writer (:func:`sim.capture.writer.commit_job`: images first, sidecar record last) and
assembles the same index, so ``dataset verify``, ``dataset info`` and ``evaluate`` read it like a
rendered dataset. The index's ``x``/``y`` are the measured node positions (poses file or
operator), ``yaw`` the heading, ``tilt_x``/``tilt_y`` the commanded PTU tilt.

Order: node by node (the operator moves the camera once per node); at each node, for each
heading (PTU pan) and each tilt (PTU tilt), the PTU moves, the camera grabs (one frame or an
exposure series) and the frame is unfolded with the calibrated camera model
(:mod:`sim.hil.unfold`). A rerun in the same folder skips finished jobs (and their nodes'
prompts); an interrupted run never leaves a corrupt file or index.

Camera calibration: a camera name or YAML from ``configs/cameras`` or an OCamCalib
``calib_results.txt``; the latter is copied into the dataset with a ``camera.yaml`` beside it, so
the dataset names the calibration it was unfolded with.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from sim.capture import writer
from sim.capture.engine import build_metadata
from sim.capture.plan import CaptureJob, plan_jobs
from sim.capture.spec import MAX_TILT_DEG, DatasetSpec, validate_spec
from sim.hil.poses import NodePositions, PoseFile
from sim.hil.unfold import FisheyeUnfolder, observe

__all__ = ["CaptureResult", "capture", "capture_spec", "resolve_calibration", "write_calibration",
           "pan_for_heading"]

HARDWARE_SCENE = "hardware"


@dataclass(frozen=True)
class CaptureResult:
    """Outcome of :func:`capture`: images in the dataset, captured now, already there."""

    out: str
    images: int
    captured: int
    skipped: int

    def summary(self) -> str:
        return (f"{self.images} images in {self.out}: {self.captured} captured, {self.skipped} "
                "already there")


def resolve_calibration(calib: str | Path | None, out: Path) -> str:
    """The dataset's ``camera`` entry, validated, nothing written: a ``configs/cameras`` name or
    YAML path as given, or, for an OCamCalib ``calib_results.txt``, ``out/camera.yaml`` (written
    by :func:`write_calibration`). Raises ``ValueError`` for an unreadable calibration."""
    from sim.camera.config import DEFAULT_CAMERA, load_camera
    from sim.camera.ocam import load_ocam_calib

    if calib is None:
        return DEFAULT_CAMERA
    p = Path(calib)
    if p.suffix in (".yaml", ".yml") or not p.suffix:
        load_camera(calib)  # validates (a name or a YAML path)
        return str(p.resolve()) if p.suffix else str(calib)
    load_ocam_calib(p)
    return str((out / "camera.yaml").resolve())


def write_calibration(calib: str | Path | None, out: Path) -> None:
    """Copy an OCamCalib ``calib_results.txt`` into ``out`` with a ``camera.yaml`` naming it (no-op
    for camera names and YAML files)."""
    if calib is None or Path(calib).suffix in (".yaml", ".yml", ""):
        return
    data = Path(calib).read_bytes()
    target = out / "calib_results.txt"
    if not target.exists() or target.read_bytes() != data:
        writer.atomic_write_bytes(target, data)
    writer.atomic_write_bytes(out / "camera.yaml", b"# OCamCalib calibration this dataset was unfolded "
                              b"with\nmodel: ocam\ncalib: calib_results.txt\n")


def _tilt_variant(base: str, axis: str, tilt: float) -> dict:
    if tilt == 0:
        return {"name": base}
    tag = f"{'p' if tilt > 0 else 'm'}{abs(tilt):g}"
    return {"name": f"{base}-tilt{axis}-{tag}", "illumination": base,
            f"tilt_{axis}_deg": float(tilt), "description": f"{base} tilted {tilt:+g} deg about {axis} "
                                                            "(PTU)"}


def capture_spec(poses: PoseFile, tilts_deg: Sequence[float], *, name: str, camera: str,
                 formats: Sequence[str] = ("pano288",), hdr: bool = False, hdr_exposures: int = 5,
                 tilt_axis: str = "x") -> DatasetSpec:
    """The dataset spec of a capture (validated with the generation rules).

    Raises:
        ValueError: bad name, formats, tilts (distinct, within +-15 deg) or tilt axis.
    """
    if tilt_axis not in ("x", "y"):
        raise ValueError(f"tilt_axis must be 'x' or 'y', got {tilt_axis!r}")
    tilts = [float(t) for t in tilts_deg]
    if not tilts or len(set(tilts)) != len(tilts) or any(abs(t) > MAX_TILT_DEG for t in tilts):
        raise ValueError(f"tilts must be distinct angles within +-{MAX_TILT_DEG:g} deg, got {tilts}")
    g = poses.grid
    raw = {"name": name, "seed": 0, "camera": camera, "formats": list(formats), "hdr": bool(hdr),
           "hdr_exposures": int(hdr_exposures), "headings_deg": list(poses.headings_deg),
           "description": f"captured with hardware ({poses.source})",
           "settings": [{"name": poses.setting, "scene": HARDWARE_SCENE, "split": poses.split,
                         "grid": {"layout": g.layout, "spacing": g.spacing, "nx": g.nx, "ny": g.ny,
                                  "origin": list(poses.origin)},
                         "variants": [_tilt_variant(poses.variant, tilt_axis, t) for t in tilts]}]}
    return validate_spec(raw, "<capture>")


def pan_for_heading(heading_deg: float) -> float:
    """PTU pan angle (degrees in [-180, 180)) that turns the camera to ``heading_deg``."""
    return (float(heading_deg) + 180.0) % 360.0 - 180.0


def _check_out(spec: DatasetSpec, out: Path) -> bool:
    """Whether ``out`` already holds this capture (``True``) or nothing (``False``); raises
    ``ValueError`` for another dataset or orphaned files (before anything is written)."""
    meta = writer.read_metadata(out) if out.is_dir() else None
    if meta is not None:
        if meta.get("spec") != json.loads(json.dumps(spec.to_dict())):
            raise ValueError(f"{out}: holds a dataset of another capture ({meta.get('name')!r}); "
                             "choose an empty --out folder or the same options")
        return True
    if (out / "images").exists() or (out / "records").exists():
        raise ValueError(f"{out}: holds dataset files but no metadata.json; choose an empty --out folder")
    return False


def capture(camera, ptu, poses: PoseFile, out: str | Path, *, tilts_deg: Sequence[float] = (0.0,),
            formats: Sequence[str] = ("pano288",), hdr: bool = False,
            exposure_times_s: Sequence[float] | None = None, calib: str | Path | None = None,
            name: str = "hil-capture", tilt_axis: str = "x",
            ask: Callable[[str], str] | None = input,
            progress: Callable[[str], None] | None = None) -> CaptureResult:
    """Capture the grid of ``poses`` into ``out`` (see the module docstring).

    Args:
        camera: a :class:`sim.hil.camera.CameraSource`.
        ptu: a :class:`sim.hil.ptu.PanTilt`, or ``None`` for a fixed camera (tilts must be
            ``[0]``, headings ``[0]``).
        poses: grid, headings and positions.
        out: dataset folder (an earlier run of the same capture is resumed).
        tilts_deg: PTU tilt angles, one variant each.
        formats: dataset formats (``pano288``, ``pano384``, ``pano384full``, ``fisheye``).
        hdr: exposure series, fused to 16-bit PNGs; ``exposure_times_s`` gives the series.
        calib: camera name / YAML / OCamCalib ``calib_results.txt`` (default ``equidistant185``).
        name: dataset name.
        tilt_axis: world axis the PTU tilt turns the camera about (``x`` or ``y``).
        ask: operator prompt for node positions not in ``poses``.
        progress: called with one line per captured job.

    Raises:
        ValueError: bad options; a heading or tilt beyond the PTU's limits (checked before any
            motion); a frame that does not match the calibration's size.
    """
    from sim.camera.config import load_camera
    from sim.capture.writer import encode_png

    out = Path(out)
    n_exp = len(exposure_times_s) if (hdr and exposure_times_s is not None) else 5
    cam_entry = resolve_calibration(calib, out)
    spec = capture_spec(poses, tilts_deg, name=name, camera=cam_entry, formats=formats, hdr=hdr,
                        hdr_exposures=n_exp, tilt_axis=tilt_axis)
    if hdr and (exposure_times_s is None or len(exposure_times_s) < 2):
        raise ValueError("hdr needs exposure_times_s with >= 2 exposure times")
    setting = spec.settings[0]
    tilt_of = {v.name: (v.tilt_x_deg if tilt_axis == "x" else v.tilt_y_deg) for v in setting.variants}
    if ptu is None:
        if any(tilt_of.values()) or any(h for h in spec.headings_deg):
            raise ValueError("without a PTU only tilt 0 and heading 0 can be captured")
    else:
        for h in spec.headings_deg:  # every target checked before anything moves
            for t in tilt_of.values():
                ptu.check_target(pan_for_heading(h), t)
    nodes = NodePositions(poses, out, ask)
    missing = [n for n in poses.planned() if nodes.known(n) is None]
    if ask is None and missing:
        raise ValueError(f"{poses.source}: no position for nodes {missing[:4]}"
                         f"{' ...' if len(missing) > 4 else ''} and no operator to ask (list them "
                         "under 'positions' or allow prompts)")
    resumed = _check_out(spec, out)
    out.mkdir(parents=True, exist_ok=True)
    writer.remove_stale_temp(out)
    write_calibration(calib, out)
    if not resumed:
        writer.write_metadata(out, build_metadata(spec, {setting.name: poses.origin}, lighting="real"))
    unfolder = FisheyeUnfolder(load_camera(cam_entry), spec.formats)
    jobs = plan_jobs(spec)
    by_node: dict[tuple[int, int], list[CaptureJob]] = {}
    for j in jobs:
        by_node.setdefault((j.ix, j.iy), []).append(j)
    final: list[CaptureJob] = []
    captured = 0
    for node, node_jobs in by_node.items():
        xy = nodes.known(node)
        planned = [replace(j, x=xy[0], y=xy[1]) if xy else j for j in node_jobs]
        pending = [j for j in planned if writer.job_done(out, j, spec.formats) is None]
        if pending:
            xy = nodes.get(node)
            planned = [replace(j, x=xy[0], y=xy[1]) for j in node_jobs]
            pending = [j for j in planned if writer.job_done(out, j, spec.formats) is None]
        final.extend(planned)
        todo = {j.key for j in pending}
        # headings outer, tilts inner: the PTU pans once per heading
        for job in sorted(planned, key=lambda j: (j.heading, list(tilt_of).index(j.variant))):
            if job.key not in todo:
                continue
            if ptu is not None:
                ptu.move_to(pan_for_heading(job.heading), tilt_of[job.variant])
            images = observe(camera, unfolder, hdr=hdr, exposure_times_s=exposure_times_s)
            writer.commit_job(out, job, {f: encode_png(images[f]) for f in spec.formats})
            captured += len(spec.formats)
            if progress is not None:
                progress(f"{job.key}: captured ({math.degrees(job.tilt_x + job.tilt_y):+.0f} deg tilt)")
    order = {j.key: k for k, j in enumerate(jobs)}
    final.sort(key=lambda j: order[j.key])
    writer.write_index(out, writer.read_records(out, final))
    total = len(jobs) * len(spec.formats)
    return CaptureResult(str(out), total, captured, total - captured)

