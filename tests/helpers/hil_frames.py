"""Rendered fisheye frames standing in for a real camera's (hardware-in-the-loop tests)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

GRID = {"layout": "square", "spacing": 0.3, "nx": 3, "ny": 2}
ORIGIN = (2.5, 2.5)
TILTS = (0.0, 5.0)  # the PTU tilts of the shared frames (capture order: node, then tilt)
OCAM = Path(__file__).resolve().parents[2] / "configs" / "cameras" / "ocam_example_calib_results.txt"


def render_fisheye_frames(folder: Path, tilts: tuple[float, ...], hdr: bool = False) -> None:
    """Fisheye frames of gantry-lab at the grid nodes, in capture order (node, tilt), through the
    OCam example calibration: what the real camera would deliver."""
    import mujoco

    from sim.camera.ocam import load_ocam_calib
    from sim.capture.plan import grid_positions
    from sim.capture.spec import GridSpec
    from sim.render.renderer import PanoramaRenderer
    from sim.world.builder import build_scene

    scene = build_scene("gantry-lab", face_size=64)
    data = mujoco.MjData(scene.model)
    mujoco.mj_forward(scene.model, data)
    ox, oy = ORIGIN
    _, _, xs, ys = grid_positions(GridSpec(**GRID))
    k = 0
    folder.mkdir(parents=True)
    with PanoramaRenderer(scene.model, list(scene.camera_names), camera=load_ocam_calib(OCAM),
                          face_size=64) as r:
        for x, y in zip(xs, ys, strict=True):
            for t in tilts:
                scene.set_rig_pose(data, ox + x, oy + y, 0.0, np.deg2rad(t), 0.0)
                if hdr:
                    images, factors = r.render_exposures(data, "fisheye", 3)
                    sub = folder / f"{k:04d}"
                    sub.mkdir()
                    for img, f in zip(images, factors, strict=True):
                        cv2.imwrite(str(sub / f"e_{int(round(f * 8000))}us.png"), img[:, :, ::-1])
                else:
                    cv2.imwrite(str(folder / f"{k:04d}.png"), r.render(data, "fisheye")[:, :, ::-1])
                k += 1
