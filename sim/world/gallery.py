"""Gallery image: every setting with a few variants, rendered as panoramas (and a fisheye view).

Used by ``panonav scenes gallery`` and ``make demo``; looking at it is how one checks that rooms
look like what they are named after.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import mujoco
import numpy as np

from sim.world.builder import build_scene
from sim.world.spec import load_spec
from sim.world.variants import needs_rebuild

LABEL_H = 14
DEFAULT_VARIANTS = ("lights-on", "day", "lights-off", "sunny", "night", "chairs-moved", "cabinets-open")


def _label(img: np.ndarray, text: str) -> None:
    cv2.putText(img, text, (4, 12), cv2.FONT_HERSHEY_SIMPLEX, 0.38, (0, 0, 0), 2, cv2.LINE_AA)
    cv2.putText(img, text, (4, 12), cv2.FONT_HERSHEY_SIMPLEX, 0.38, (255, 255, 255), 1, cv2.LINE_AA)


def pick_variants(available: Sequence[str], wanted: Sequence[str], n: int) -> list[str]:
    """Up to ``n`` of ``wanted`` that ``available`` has, topped up from ``available`` (no rebuild ones)."""
    out = [v for v in wanted if v in available][:n]
    for v in available:
        if len(out) >= n:
            break
        if v not in out:
            out.append(v)
    return out


def render_gallery(
    names: Sequence[str],
    fmt: str = "pano384",
    n_variants: int = 4,
    variants: Sequence[str] = DEFAULT_VARIANTS,
    fisheye: bool = True,
    workers: int = 1,
    progress: bool = False,
) -> np.ndarray:
    """uint8 ``[H, W, 3]`` RGB grid: one row per scene: a fisheye view of the first variant (if
    ``fisheye``), then ``fmt`` panoramas of up to ``n_variants`` variants in two rows, labelled.
    Scenes with baked lighting are shown through the default photometric camera (paper 001's:
    auto exposure per frame), as datasets record them; their shown variants are baked first (on
    ``workers`` processes; cached bakes are reused). ``progress``: progress bars on stderr, one
    step per baked variant (``bake``), then one per setting (``gallery``)."""
    from tqdm import tqdm

    from sim.camera.photometric import photometric_preset
    from sim.render.radiance import PhotometricCapture, render_radiance, yields_radiance
    from sim.render.renderer import PanoramaRenderer

    def shot(r: PanoramaRenderer, data: mujoco.MjData, f: str, cap: PhotometricCapture | None) -> np.ndarray:
        if cap is None:
            return r.render(data, f)
        return cap.frame(render_radiance(r, data, f), f, seed=0)

    specs = {name: load_spec(name) for name in names}
    plans = {name: pick_variants([v for v, spec in s.variants.items() if not needs_rebuild(spec)],
                                 variants, n_variants) for name, s in specs.items()}
    baked = [(n, v) for n in names if specs[n].data["lighting"] == "baked" for v in plans[n]]
    if baked:
        from sim.light.prebake import prebake

        prebake(baked, workers=min(workers, len(baked)), progress=progress)
    rows = []
    for name in tqdm(names, desc="gallery", unit="setting", disable=not progress, dynamic_ncols=True):
        scene = build_scene(name)
        data = mujoco.MjData(scene.model)
        chosen = plans[name]
        x, y, yaw = scene.default_pose
        tiles, fe = [], None
        with PanoramaRenderer(scene.model, list(scene.camera_names), face_size=128) as r:
            cap = PhotometricCapture(photometric_preset()) if yields_radiance(r) else None
            for k, v in enumerate(chosen):
                scene.apply_variant(data, v)
                scene.set_rig_pose(data, x, y, np.deg2rad(yaw))
                img = shot(r, data, fmt, cap)
                if img.ndim == 2:
                    img = np.repeat(img[:, :, None], 3, axis=2)
                if k == 0 and fisheye:
                    fe = shot(r, data, "fisheye", cap)
                tile = np.zeros((img.shape[0] + LABEL_H, img.shape[1], 3), np.uint8)
                tile[LABEL_H:] = img
                _label(tile, v)
                tiles.append(tile)
        if len(tiles) % 2:
            tiles.append(np.zeros_like(tiles[0]))
        top = np.concatenate(tiles[0::2], axis=1)
        bottom = np.concatenate(tiles[1::2], axis=1)
        block = np.concatenate([top, bottom], axis=0)
        if fe is not None:
            side = block.shape[0]
            fe = cv2.resize(fe, (side, side), interpolation=cv2.INTER_AREA)
            block = np.concatenate([fe, np.zeros((side, 2, 3), np.uint8), block], axis=1)
        title = np.zeros((LABEL_H + 2, block.shape[1], 3), np.uint8)
        _label(title, f"{scene.spec['title']} ({name}), default pose {list(scene.default_pose)}")
        rows.append(np.concatenate([title, block], axis=0))
    w = max(r.shape[1] for r in rows)
    return np.concatenate([np.pad(r, ((0, 4), (0, w - r.shape[1]), (0, 0))) for r in rows], axis=0)
