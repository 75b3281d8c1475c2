"""Tiny grid datasets for the evaluation tests, written through the real dataset writer.

The spec goes through ``sim.capture`` (validation, job plan, metadata, atomic writer), so the files
are exactly what ``panonav dataset generate`` writes; only the images are rendered analytically
with ``vpr.holistic.synthetic`` (landmark columns, no MuJoCo). A variant's appearance follows its spec:
illumination ``night*`` darkens the image and brightens the background, ``lights-off`` lowers the
contrast, a rearranged variant moves four landmarks, and a camera tilt about x shifts the rows by
``tilt * sin(azimuth)`` (an approximation of a tilted panorama).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from sim.capture import writer
from sim.capture.engine import build_metadata
from sim.capture.plan import grid_size, plan_jobs
from sim.capture.spec import validate_spec
from vpr.data.formats import get_format
from vpr.holistic.synthetic import random_scene, render


def pose_spec(nx: int = 4, ny: int = 3) -> dict[str, Any]:
    """Two settings, day and night, a square 15 cm grid, two headings (the fleer design, tiny)."""
    grid = {"layout": "square", "spacing": 0.15, "nx": nx, "ny": ny}
    return {"name": "tiny-pose", "seed": 1, "formats": ["pano288"], "headings_deg": [0, 180],
            "settings": [{"name": "lab", "split": "test", "grid": grid, "variants": ["day", "night"]},
                         {"name": "office", "split": "test", "grid": grid, "variants": ["day", "night"]}]}


def vpr_spec(n: int = 5) -> dict[str, Any]:
    """One test setting on a 5 cm triangle grid: three illuminations, a rearranged variant, 5 deg tilt."""
    return {"name": "tiny-vpr", "seed": 2, "formats": ["pano288"], "headings_deg": [0],
            "settings": [{"name": "gantry-lab", "split": "test",
                          "grid": {"layout": "triangle", "spacing": 0.05, "nx": n, "ny": n},
                          "variants": ["lights-on", "lights-off", "night",
                                       {"name": "chairs", "scene_variant": "chairs-moved",
                                        "illumination": "lights-on", "arrangement": "chairs-moved"}],
                          "tilt": {"of": ["lights-on", "lights-off"], "axes": ["x"], "angles_deg": [5]}},
                         {"name": "robotics-lab", "split": "validation",
                          "grid": {"layout": "square", "spacing": 0.2, "nx": 2, "ny": 2},
                          "variants": ["lights-on", "lights-off"]}]}


def _appearance(img: np.ndarray, illumination: str) -> np.ndarray:
    f = img.astype(np.float32) / 255.0
    if illumination.startswith("night"):
        ramp = np.linspace(0.4, 0.0, f.shape[0], dtype=np.float32).reshape((-1,) + (1,) * (f.ndim - 1))
        f = 0.35 * f + 0.25 * ramp
    elif illumination == "lights-off":
        f = 0.6 * f + 0.1
    return np.clip(np.rint(f * 255.0), 0, 255).astype(np.uint8)


def _tilt(img: np.ndarray, tilt_rad: float, elev: np.ndarray) -> np.ndarray:
    if tilt_rad == 0:
        return img
    rows = np.arange(img.shape[0], dtype=np.float64)
    step = float(elev[0] - elev[-1]) / (elev.size - 1)
    src = img.reshape(img.shape[0], img.shape[1], -1).astype(np.float64)
    out = np.empty_like(src)
    for j in range(img.shape[1]):
        shift = tilt_rad * np.sin(2 * np.pi * j / img.shape[1]) / step
        for ch in range(src.shape[2]):
            out[:, j, ch] = np.interp(rows + shift, rows, src[:, j, ch])
    return np.rint(out).astype(img.dtype).reshape(img.shape)


def write_dataset(root: Path, raw_spec: dict[str, Any]) -> Path:
    """Validate ``raw_spec``, render every job analytically and write the dataset into ``root``."""
    spec = validate_spec(raw_spec)
    jobs = plan_jobs(spec)
    writer.write_metadata(root, build_metadata(spec, {s.name: (0.0, 0.0) for s in spec.settings}))
    fmt = get_format(spec.formats[0])
    scenes = {}
    for k, s in enumerate(spec.settings):
        scene = random_scene(seed=10 + k, distance=(1.2, 2.5))
        moved = dataclasses.replace(scene, positions=scene.positions + np.where(
            np.arange(scene.n_landmarks)[:, None] < 4, 0.4, 0.0))
        w, d = grid_size(s.grid)
        scenes[s.name] = (scene, moved, 0.5 * w, 0.5 * d, {v.name: v for v in s.variants})
    for job in jobs:
        scene, moved, cx, cy, variants = scenes[job.setting]
        v = variants[job.variant]
        img = render(moved if v.arrangement != "default" else scene, job.x - cx, job.y - cy, job.yaw,
                     fmt=fmt, supersample=2)
        img = _tilt(_appearance(img, v.illumination), job.tilt_x, fmt.elevations)
        if spec.hdr:  # 16-bit PNGs, as the HDR pipeline writes them
            img = img.astype(np.uint16) * np.uint16(257)
        writer.commit_job(root, job, {fmt.name: writer.encode_png(img)})
    writer.write_index(root, writer.read_records(root, jobs))
    return root


def mean_grey_method(name: str, params: dict[str, Any], fmt: Any):
    """A plug-in factory named in a config as ``evaluation_data:mean_grey_method``."""
    from vpr.evaluation.methods import EvalMethod

    class MeanGrey(EvalMethod):
        gives_distances = True

        def distances(self, query, maps):
            m = np.asarray(maps, np.float64).reshape(len(maps), -1).mean(axis=1)
            return np.abs(m - float(np.mean(query))) / 255.0

    return MeanGrey(name)
