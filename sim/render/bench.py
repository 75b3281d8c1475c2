"""``panonav bench render``: panoramas per second on one core, per format and stage.

One core means: ``LP_NUM_THREADS=1`` (Mesa llvmpipe's render threads; set before the first GL
context of the process), ``cv2.setNumThreads(1)`` and ``torch.set_num_threads(1)``. The scene is the
built-in default scene (``scenes.DEFAULT_SCENE``) or any scene name / spec path, rendered from its
default pose through the gantry rig. :func:`build_test_room` is a small renderer-only world (no
scene spec) that the renderer's own tests use.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import time
from collections.abc import Iterator

import mujoco
import numpy as np

from sim.render.cube_rig import add_cube_cameras, configure_visual
from vpr.data.cli_args import finite_float, int_range

__all__ = ["build_test_room", "one_core", "test_room_rate", "run_render_benchmark", "add_bench_render_parser"]


@contextlib.contextmanager
def one_core() -> Iterator[None]:
    """Run the body on one thread: ``LP_NUM_THREADS=1`` (Mesa llvmpipe's render threads; it only
    takes effect if no GL context exists yet in this process, as in a fresh CLI process),
    ``cv2.setNumThreads(1)`` and ``torch.set_num_threads(1)``; the previous settings are restored
    afterwards (for library callers). Every benchmark here and its in-run reference run inside it,
    so that their ratio compares one core with one core."""
    import cv2
    import torch

    saved = (os.environ.get("LP_NUM_THREADS"), cv2.getNumThreads(), torch.get_num_threads())
    os.environ["LP_NUM_THREADS"] = "1"
    cv2.setNumThreads(1)
    torch.set_num_threads(1)
    try:
        yield
    finally:
        if saved[0] is None:
            os.environ.pop("LP_NUM_THREADS", None)
        else:
            os.environ["LP_NUM_THREADS"] = saved[0]
        cv2.setNumThreads(saved[1])
        torch.set_num_threads(saved[2])


def build_test_room(face_size: int = 128, seed: int = 0, n_boxes: int = 30,
                    camera_height: float = 0.09) -> tuple[mujoco.MjModel, list[str]]:
    """A 6 x 4 m furnished test room with the cube rig on a mocap body at ``(0, 0, height)``.

    Returns the compiled model and the five cube camera names (prefix ``"rig_"``).
    """
    rng = np.random.default_rng(seed)
    spec = mujoco.MjSpec()
    configure_visual(spec, face_size)
    # Headlight as uniform ambient only (spot cones also cut GL's per-light ambient term).
    spec.visual.headlight.active = 1
    spec.visual.headlight.ambient = [0.25, 0.25, 0.25]
    spec.visual.headlight.diffuse = [0, 0, 0]
    spec.visual.headlight.specular = [0, 0, 0]
    wb = spec.worldbody
    wb.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[3, 2, 0.1], rgba=[0.55, 0.45, 0.35, 1])
    hx, hy, hz = 3.0, 2.0, 1.3
    for pos, size, rgba in [
        ([hx, 0, hz], [0.02, hy, hz], [0.85, 0.85, 0.8, 1]),
        ([-hx, 0, hz], [0.02, hy, hz], [0.7, 0.8, 0.9, 1]),
        ([0, hy, hz], [hx, 0.02, hz], [0.9, 0.8, 0.7, 1]), ([0, -hy, hz], [hx, 0.02, hz], [0.8, 0.9, 0.8, 1]),
        ([0, 0, 2 * hz], [hx, hy, 0.02], [0.95, 0.95, 0.95, 1]),
    ]:
        wb.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, pos=pos, size=size, rgba=rgba)
    for _ in range(n_boxes):
        sx, sy, sz = rng.uniform(0.05, 0.4, 3)
        x = rng.uniform(-hx + 0.3, hx - 0.3)
        y = rng.uniform(-hy + 0.3, hy - 0.3)
        if abs(x) < 0.6 and abs(y) < 0.6:
            x += 1.2 * np.sign(x or 1.0)
        wb.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, pos=[x, y, sz], size=[sx, sy, sz],
                    euler=[0, 0, rng.uniform(0, np.pi)], rgba=[*rng.uniform(0.1, 1.0, 3), 1])
    for lx, ly in [(-1.5, -1), (1.5, -1), (-1.5, 1), (1.5, 1)]:
        # Spot lights: the native renderer supports only spot and directional lights.
        wb.add_light(pos=[lx, ly, 2.4], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_SPOT,
                     cutoff=85.0, exponent=1.0, diffuse=[0.45, 0.45, 0.42],
                     ambient=[0.0, 0.0, 0.0], castshadow=True)
    mount = wb.add_body(name="rig_mount", pos=[0, 0, camera_height], mocap=True)
    names = add_cube_cameras(mount, "rig_")
    return spec.compile(), names


def _rate(fn, seconds: float, cpu: dict | None = None) -> tuple[float, int]:
    """Calls per wall-clock second; with ``cpu``, ``cpu["per_s"]`` = calls per CPU second of this
    process (all its threads), which other load on the machine disturbs much less."""
    fn()  # warm-up: builds maps, first-frame GL work
    n, t0, c0 = 0, time.perf_counter(), time.process_time()
    while True:
        fn()
        n += 1
        dt = time.perf_counter() - t0
        if dt >= seconds:
            if cpu is not None:
                cpu["per_s"] = n / max(time.process_time() - c0, 1e-9)
            return n / dt, n


def test_room_rate(face_size: int = 128, seconds: float = 2.0) -> float:
    """pano384full panoramas per second of :func:`build_test_room`: the in-run reference of the
    benchmarks (a fixed renderer-only workload, to compare runs on a busy machine). It renders
    without frustum culling (``cull=False``), as before culling existed, so that the yardstick
    does not move with the renderer it measures."""
    from sim.render.renderer import PanoramaRenderer

    room, room_names = build_test_room(face_size)
    room_data = mujoco.MjData(room)
    mujoco.mj_forward(room, room_data)
    with PanoramaRenderer(room, room_names, face_size=face_size, cull=False) as r:
        return _rate(lambda: r.render(room_data, "pano384full"), seconds)[0]


def run_render_benchmark(seconds_per_case: float = 2.0, face_size: int = 128,
                         scene: str | None = None, batch_static: bool = True,
                         lighting: str = "classic") -> dict:
    """Measure panoramas per second on one core.

    Returns a dict with ``pano288_per_s``, ``pano384_per_s`` (384x64 crop of the 384x99 format),
    ``pano384full_per_s``, ``pano384_shadows_per_s``, ``fisheye_per_s`` and per-stage
    milliseconds ``cube_ms``, ``read_ms``, ``remap_pano288_ms``, ``remap_pano384_ms``,
    ``remap_fisheye_ms`` (+ ``backend``, ``face_size``, ``scene``, ``batch_static``),
    ``pano288_camera_per_s`` (pano288 through the photometric camera model, preset ``fleer``), and
    ``test_room_pano384full_per_s``: :func:`build_test_room` measured in the same process, a
    reference for comparing runs on a busy machine, and ``pano384full_cpu_per_s``: panoramas per
    CPU second of the process (less disturbed by other load than the wall-clock rates).
    ``batch_static`` is passed to :func:`~sim.world.builder.build_scene` (False: the scene's
    primitives unmerged). ``lighting="baked"`` builds the scene with baked lighting
    (:mod:`sim.light`; the bake comes from the cache or is made first: ``bake_s``/``bake_cpu_s``,
    0 on a cache hit): the format rates then include decoding to linear radiance and the quick-look
    tone map, ``linear_pano288_per_s`` is :meth:`render_linear` alone, ``classic_pano288_per_s``
    the same scene with classic lighting measured in the same run, and no shadow case is run (baked
    lighting has its shadows in the atlas). GL is asynchronous:
    ``cube_ms`` is the time to submit the five faces, ``read_ms`` includes waiting for the
    rasteriser, so their sum is the cube map's cost.
    """
    with one_core():
        out = _measure(seconds_per_case, face_size, scene, batch_static, lighting)
    return {k: (round(v, 3) if isinstance(v, float) else v) for k, v in out.items()}


def _measure(seconds_per_case: float, face_size: int, scene: str | None, batch_static: bool,
             lighting: str = "classic") -> dict:
    from scenes import DEFAULT_SCENE
    from sim.render.renderer import PanoramaRenderer
    from sim.world.builder import build_scene

    built = build_scene(scene or DEFAULT_SCENE, face_size=face_size, batch_static=batch_static,
                        lighting=lighting)
    model, names = built.model, list(built.camera_names)
    data = mujoco.MjData(model)
    x, y, yaw_deg = built.default_pose
    built.set_rig_pose(data, x, y, np.deg2rad(yaw_deg))
    out: dict = {"scene": built.name, "face_size": face_size, "batch_static": batch_static,
                 "lighting": lighting}
    if built.bake is not None:
        res = built.bake.atlases[built.variant]
        out.update(bake_s=res.seconds, bake_cpu_s=res.cpu_seconds, bake_cached=res.cached,
                   bake_texels=res.texels)
        classic = build_scene(scene or DEFAULT_SCENE, face_size=face_size, batch_static=batch_static,
                              lighting="classic")
        cdata = mujoco.MjData(classic.model)
        classic.set_rig_pose(cdata, x, y, np.deg2rad(yaw_deg))
        with PanoramaRenderer(classic.model, names, face_size=face_size) as r:
            out["classic_pano288_per_s"], _ = _rate(lambda: r.render(cdata, "pano288"), seconds_per_case)
    out["test_room_pano384full_per_s"] = test_room_rate(face_size, seconds_per_case)
    with PanoramaRenderer(model, names, face_size=face_size) as r:
        out["backend"] = r.backend
        cpu: dict = {}
        for fmt in ("pano288", "pano384", "pano384full", "fisheye"):
            out[f"{fmt}_per_s"], _ = _rate(lambda f=fmt: r.render(data, f), seconds_per_case,
                                           cpu if fmt == "pano384full" else None)
            out[f"remap_{fmt}_ms"] = r.timings["remap_ms"]
        cube, read = [], []
        for _ in range(20):
            r.render_cube(data)
            cube.append(r.timings["cube_ms"])
            read.append(r.timings["read_ms"])
        out["pano384full_cpu_per_s"] = cpu["per_s"]
        out["pano288_camera_per_s"] = _camera_rate(r, data, seconds_per_case)
        out["cube_ms"] = float(np.median(cube))
        out["read_ms"] = float(np.median(read))
        if built.bake is not None:
            out["linear_pano288_per_s"], _ = _rate(lambda: r.render_linear(data, "pano288"),
                                                   seconds_per_case)
            return out
    with PanoramaRenderer(model, names, face_size=face_size, shadows=True) as r:
        out["pano384_shadows_per_s"], _ = _rate(lambda: r.render(data, "pano384"), seconds_per_case)
        r.render_cube(data)
        out["cube_shadows_ms"] = r.timings["cube_ms"] + r.timings["read_ms"]
    return out


def _camera_rate(r, data: mujoco.MjData, seconds: float) -> float:
    """pano288 panoramas per second through the photometric camera (preset ``fleer``: per-frame
    auto exposure, noise, vignetting) on the renderer's radiance (classic: linearised stand-in)."""
    from sim.camera.photometric import photometric_preset
    from sim.render.radiance import PhotometricCapture, render_radiance

    cap = PhotometricCapture(photometric_preset("fleer"))
    seeds = iter(range(1 << 30))
    rate, _ = _rate(lambda: cap.frame(render_radiance(r, data, "pano288"), "pano288", next(seeds)),
                    seconds)
    return rate


def _print_table(res: dict) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"render benchmark, one core ({res['backend']}, {res['scene']}, "
                        f"{res['face_size']} px faces)")
    table.add_column("case")
    table.add_column("panoramas/s", justify="right")
    table.add_column("ms each", justify="right")
    for key, label in [("pano288", "pano288 288x48 grey"),
                       ("pano288_camera", "pano288 + camera model (fleer)"),
                       ("pano384", "pano384 384x64 colour"),
                       ("pano384full", "pano384full 384x99"), ("pano384_shadows", "pano384 + shadows"),
                       ("fisheye", "fisheye 480x480"), ("linear_pano288", "pano288 linear radiance"),
                       ("classic_pano288", "pano288, classic lighting")]:
        if f"{key}_per_s" not in res:
            continue
        rate = res[f"{key}_per_s"]
        table.add_row(label, f"{rate:.1f}", f"{1e3 / rate:.2f}")
    Console().print(table)
    ref = res["test_room_pano384full_per_s"]
    Console().print(f"pano384full per CPU second {res['pano384full_cpu_per_s']:.1f}; test room "
                    f"pano384full {ref:.1f}/s (scene / test room = {res['pano384full_per_s'] / ref:.3f}); "
                    f"static geometry batched: {res['batch_static']}")
    if "bake_s" in res:
        ratio = res["pano288_per_s"] / res["classic_pano288_per_s"]
        Console().print(f"lighting baked: bake {res['bake_s']:.1f} s wall, {res['bake_cpu_s']:.1f} s CPU "
                        f"({'cache hit' if res['bake_cached'] else 'fresh'}, {res['bake_texels']} texels); "
                        f"pano288 baked / classic = {ratio:.3f}")
    Console().print(f"stages: cube render {res['cube_ms']:.2f} ms, readPixels {res['read_ms']:.2f} ms, "
                    f"remap pano288 {res['remap_pano288_ms']:.3f} / pano384 "
                    f"{res['remap_pano384_ms']:.3f} / fisheye {res['remap_fisheye_ms']:.3f} ms")


def _main(args: argparse.Namespace) -> int:
    res = run_render_benchmark(args.seconds, face_size=args.face_size, scene=args.scene,
                               batch_static=not args.no_batch, lighting=args.lighting)
    if args.json:
        print(json.dumps(res))
    else:
        _print_table(res)
    return 0


def add_bench_render_parser(bench: argparse._SubParsersAction) -> None:
    """Add ``render`` to the ``panonav bench`` subcommands (handler in ``func``)."""
    p = bench.add_parser("render", help="panoramas per second on one core, per format",
                         description="Render benchmark: panoramas per second on one core "
                                     "(LP_NUM_THREADS=1) for each format, with and without shadows.")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--scene", default=None, help="scene name or spec path (default: the built-in "
                   "default scene)")
    p.add_argument("--seconds", type=finite_float(0.01, 600), default=2.0,
                   help="seconds per case, 0.01..600 (default 2)")
    p.add_argument("--face-size", type=int_range(8, 2048), default=128,
                   help="cube face edge in pixels, 8..2048 (default 128)")
    p.add_argument("--no-batch", action="store_true", help="build the scene without merging its "
                   "static geometry into meshes (build_scene(batch_static=False)), for comparison")
    p.add_argument("--lighting", default="classic", choices=("classic", "baked"),
                   help="scene lighting (baked: bakes first unless cached; also measures classic)")
    p.set_defaults(func=_main)
