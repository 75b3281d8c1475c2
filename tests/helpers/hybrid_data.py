"""Tiny datasets for the hybrid / retrieval training tests, in the on-disk dataset format.

Self-contained (no renderer, no ``sim``): ``vpr.holistic.synthetic`` landmark scenes rendered as ``pano288``
on 20 cm square grids; two training settings and one validation setting. A variant's illumination
label is its name; ``night`` darkens the image and brightens the background. ``metadata.json`` and
``index.csv`` carry what ``vpr.evaluation.data.open_images`` reads (``sim/capture/writer.py``).
"""

from __future__ import annotations

import csv
import hashlib
import json
from pathlib import Path

import cv2
import numpy as np

from vpr.data.formats import get_format
from vpr.holistic.synthetic import random_scene, render

__all__ = ["write_training_dataset", "tiny_hybrid_config"]

COLUMNS = (
    "setting",
    "variant",
    "ix",
    "iy",
    "heading",
    "x",
    "y",
    "yaw",
    "tilt_x",
    "tilt_y",
    "shift",
    "format",
    "path",
    "sha256",
)
SPLITS = {"train-a": "training", "train-b": "training", "val-a": "validation"}


def _appearance(img: np.ndarray, variant: str) -> np.ndarray:
    f = img.astype(np.float32) / 255.0
    if variant.startswith("night"):
        f = 0.4 * f + 0.25 * np.linspace(0.4, 0.0, f.shape[0], dtype=np.float32)[:, None]
    return np.clip(np.rint(f * 255.0), 0, 255).astype(np.uint8)


def write_training_dataset(
    root: Path, variants: tuple[str, ...] = ("day", "night"), nx: int = 4, ny: int = 4, spacing: float = 0.2
) -> Path:
    """Write the dataset into ``root`` (created); returns ``root``. A variant named ``tilt...`` is
    recorded as tilted about x by 5 deg under the ``day`` illumination (its pixels are the day
    image's: only the labels matter to the sampler)."""
    root = Path(root)
    pf = get_format("pano288")
    rows, settings = [], {}
    rng = np.random.default_rng(0)
    for s_i, (setting, split) in enumerate(SPLITS.items()):
        scene = random_scene(seed=20 + s_i, distance=(1.2, 2.5))
        settings[setting] = {
            "scene": setting, "split": split, "origin": [0.0, 0.0],
            "grid": {"layout": "square", "spacing": spacing, "nx": nx, "ny": ny},
            "variants": [{"name": v, "illumination": "day" if v.startswith("tilt") else v,
                          "arrangement": "default", "tilt_x_deg": 5.0 if v.startswith("tilt") else 0.0,
                          "tilt_y_deg": 0.0} for v in variants],
        }  # fmt: skip
        for variant in variants:
            for iy in range(ny):
                for ix in range(nx):
                    x, y = ix * spacing, iy * spacing
                    shift = int(rng.integers(pf.width))
                    yaw = 2 * np.pi * shift / pf.width
                    img = render(scene, x - 0.3, y - 0.3, yaw, fmt=pf, supersample=2)
                    img = _appearance(img, variant)
                    rel = f"images/{setting}/{variant}/pano288/{ix}_{iy}_0.png"
                    (root / rel).parent.mkdir(parents=True, exist_ok=True)
                    cv2.imwrite(str(root / rel), img)
                    sha = hashlib.sha256((root / rel).read_bytes()).hexdigest()
                    rows.append(
                        [
                            setting,
                            variant,
                            ix,
                            iy,
                            0,
                            repr(x),
                            repr(y),
                            repr(yaw),
                            "0.0",
                            "0.0",
                            shift,
                            "pano288",
                            rel,
                            sha,
                        ]
                    )
    with open(root / "index.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(COLUMNS)
        w.writerows(rows)
    meta = {
        "format": "panonav-grid-dataset",
        "format_version": 1,
        "name": "tiny-training",
        "seed": 0,
        "formats": {
            "pano288": {
                "width": pf.width,
                "height": pf.height,
                "channels": 1,
                "bit_depth": 8,
                "row_elevations_deg": np.rad2deg(pf.elevations).tolist(),
            }
        },
        "settings": settings,
        "headings_deg": [0],
        "shift_steps": pf.width,
        "spec": {"name": "tiny-training", "settings": [{"name": k, **v} for k, v in settings.items()]},
    }
    (root / "metadata.json").write_text(json.dumps(meta), encoding="utf-8")
    return root


def tiny_hybrid_config(method: str = "compass", epochs: int = 2, batches: int = 3, **model) -> dict:
    """A hybrid training config small enough for a unit test (12 x 72 features, 2 x 8 filters)."""
    mdl = {
        "method": method,
        "downsample": 4,
        "cnn": {"filters": 8, "layers": 2},
        "n_alpha": 24,
        "n_psi": 24,
        "fine_samples": 32,
        **model,
    }
    return {
        "name": f"tiny-{method}",
        "model": mdl,
        "training": {"epochs": epochs, "batches": batches, "lr": 0.01, "seed": 3, "threads": 1},
        "validation": {"positions": 8, "top_k": 10, "seed": 0},
    }
