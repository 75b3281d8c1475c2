"""Commands of the ``sim`` package for the ``panonav`` command line (see :mod:`agents.cli`).

``panonav scenes [--json]``, ``panonav scenes export S [--variant V] --out DIR``,
``panonav scenes gallery --out FILE.png [--format F]``, ``panonav render ...`` and, from
:mod:`sim.render.bench`, ``panonav bench render``. Handlers are thin: they call the library and
return an exit code; the library's ValueErrors become ``panonav: error: ...`` (exit 2).
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import numpy as np

from vpr.data.cli_args import finite_float, int_range, out_dir, out_file

FORMATS = ("pano288", "pano384", "fisheye")


def _scene_list() -> list[dict]:
    import scenes
    from sim.world.builder import build_scene

    out = []
    for name in scenes.scene_names():
        s = build_scene(name, batch_static=False)  # geometry and variants only: no merge, no bake
        out.append(
            {
                "name": s.name,
                "title": s.spec["title"],
                "variants": list(s.variants),
                "rebuild_variants": list(s.rebuild_variants),
                "extent": list(s.extent),
                "default_pose": list(s.default_pose),
            }
        )
    return out


def _cmd_scenes(args: argparse.Namespace) -> int:
    items = _scene_list()
    if args.json:
        print(json.dumps(items))
        return 0
    for it in items:
        x0, x1, y0, y1 = it["extent"]
        print(
            f"{it['name']:<20} {it['title']:<20} {x1 - x0:.1f} x {y1 - y0:.1f} m  "
            f"default pose {it['default_pose']}"
        )
        print(f"    variants: {', '.join(it['variants'])}")
        if it["rebuild_variants"]:
            print(f"    (rebuild: {', '.join(it['rebuild_variants'])})")
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    from sim.world.builder import build_scene

    # MuJoCo's own lights: the exported MJCF is for MuJoCo users (no baked atlas in it)
    scene = build_scene(args.scene, variant=args.variant, lighting="classic")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{scene.name}{'-' + args.variant if args.variant else ''}.xml"
    path.write_text(scene.to_xml())
    print(path)
    return 0


def _cmd_gallery(args: argparse.Namespace) -> int:
    import cv2

    import scenes
    from sim.world.gallery import render_gallery

    names = args.scenes or scenes.scene_names()
    img = render_gallery(names, fmt=args.format, n_variants=args.variants, workers=args.workers,
                         progress=True)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(out), img[:, :, ::-1]):
        raise ValueError(f"--out: could not write image {out}")
    print(out)
    return 0


def _cmd_render(args: argparse.Namespace) -> int:
    import cv2
    import mujoco

    from sim.render.renderer import PanoramaRenderer
    from sim.world.builder import MAX_TILT_DEG, RIG_HEIGHT, build_scene

    for key in ("tilt_x", "tilt_y"):
        if abs(getattr(args, key)) > MAX_TILT_DEG:
            raise ValueError(
                f"--{key.replace('_', '-')} {getattr(args, key)}: beyond the rig's tilt range "
                f"of +-{MAX_TILT_DEG} deg"
            )
    scene = build_scene(args.scene, variant=args.variant)
    dx, dy, dyaw = scene.default_pose
    x = dx if args.x is None else args.x
    y = dy if args.y is None else args.y
    yaw = dyaw if args.yaw is None else args.yaw
    scene.check_pose(x, y)
    data = mujoco.MjData(scene.model)
    mujoco.mj_forward(scene.model, data)
    scene.set_rig_pose(data, x, y, np.deg2rad(yaw), np.deg2rad(args.tilt_x), np.deg2rad(args.tilt_y))
    with PanoramaRenderer(scene.model, list(scene.camera_names), face_size=args.face_size) as r:
        from sim.render.radiance import PhotometricCapture, render_radiance, yields_radiance

        if yields_radiance(r):  # baked lighting: through the default (paper 001) camera, seed 0
            from sim.camera.photometric import photometric_preset
            from sim.render.hdr import hdr_from_radiance

            cap = PhotometricCapture(photometric_preset())
            rad = render_radiance(r, data, args.format)
            if args.hdr:  # a real 5-exposure bracket, fused and tone-mapped to 8 bit
                img = hdr_from_radiance(rad, cap.params, 5, 0, zenith=cap.zenith(args.format), bits=8,
                                        pixel_area=cap.pixel_area(args.format))
            else:
                img = cap.frame(rad, args.format, 0)
        elif args.hdr:
            from sim.render.hdr import hdr_image

            images, times = r.render_exposures(data, args.format)
            img = hdr_image(images, times)
        else:
            img = r.render(data, args.format)
        camera = {
            "model": type(r.camera).__name__,
            "fov_deg": float(getattr(r.camera, "fov_deg", 185.0)),
            "face_size": r.face_size,
            "fovy_deg": float(r.fovy_deg),
        }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(out), img[:, :, ::-1] if img.ndim == 3 else img):
        raise ValueError(f"--out: could not write image {out}")
    if args.json:
        print(
            json.dumps(
                {
                    "scene": scene.name,
                    "variant": scene.variant,
                    "format": args.format,
                    "hdr": args.hdr,
                    "pose": {
                        "x": x,
                        "y": y,
                        "yaw_deg": yaw,
                        "tilt_x_deg": args.tilt_x,
                        "tilt_y_deg": args.tilt_y,
                        "height": RIG_HEIGHT,
                    },
                    "camera": camera,
                    "shape": list(img.shape),
                    "dtype": str(img.dtype),
                    "out": str(out),
                }
            )
        )
    else:
        print(out)
    return 0


def _cmd_bake(args: argparse.Namespace) -> int:
    import scenes
    from sim.light.cache import cache_dir
    from sim.light.prebake import jobs_for, prebake

    names = args.scenes or scenes.scene_names()
    jobs = jobs_for(names, args.variant)
    if args.no_cache:
        os.environ["PANONAV_BAKE_NO_CACHE"] = "1"
    rows = prebake(jobs, workers=args.workers, use_cache=not args.no_cache)
    print(f"{'setting':<20} {'variant':<16} {'wall s':>7} {'cpu s':>7} {'texels':>8} {'Mrays':>6} cache")
    for r in rows:
        print(f"{r.scene:<20} {r.variant:<16} {r.seconds:7.1f} {r.cpu_seconds:7.1f} {r.texels:8d} "
              f"{r.rays / 1e6:6.1f} {'hit' if r.cached else 'baked'}")
    fresh = [r for r in rows if not r.cached]
    if fresh:
        worst = max(fresh, key=lambda r: r.cpu_seconds)
        print(f"{len(fresh)} baked, {len(rows) - len(fresh)} from the cache; CPU s per variant: mean "
              f"{sum(r.cpu_seconds for r in fresh) / len(fresh):.1f}, max {worst.cpu_seconds:.1f} "
              f"({worst.scene}/{worst.variant})")
    else:
        print(f"all {len(rows)} from the cache")
    print(f"cache: {'off' if args.no_cache else cache_dir()}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``scenes``, ``render`` and (:mod:`sim.capture.cli`) ``dataset`` to the top-level
    ``subparsers``."""
    from sim.capture import cli as capture_cli
    from sim.hil import cli as hil_cli

    sc = subparsers.add_parser(
        "scenes",
        help="list the settings and their variants; export; gallery",
        description="List the shipped settings with their variants.",
    )
    sc.add_argument(
        "--json", action="store_true", help="print a JSON list of {name, variants, extent, default_pose}"
    )
    sc.set_defaults(func=_cmd_scenes)
    sub = sc.add_subparsers(dest="scenes_command", metavar="SUBCOMMAND")
    ex = sub.add_parser("export", help="write a scene as standalone MJCF (loads with MjModel.from_xml_path)")
    ex.add_argument("scene", help="scene name (see `panonav scenes`) or path to a scene YAML")
    ex.add_argument("--variant", default=None, help="variant to export (default: the first)")
    ex.add_argument("--out", required=True, type=out_dir, help="output folder")
    ex.set_defaults(func=_cmd_export)
    ga = sub.add_parser("gallery", help="render a grid image of every setting with a few variants")
    ga.add_argument("--out", required=True, type=out_file(), help="output PNG file")
    ga.add_argument("--format", default="pano384", choices=FORMATS[:2], help="panorama format")
    ga.add_argument("--variants", type=int_range(1, 64), default=4, help="variants per setting (default 4)")
    ga.add_argument("--scenes", nargs="*", default=None, help="settings to include (default: all)")
    ga.add_argument("--workers", type=int_range(1, 256), default=1,
                    help="processes that bake the shown variants first (baked lighting; default 1)")
    ga.set_defaults(func=_cmd_gallery)
    bk = sub.add_parser("bake", help="pre-bake the baked-lighting atlases into the cache")
    bk.add_argument("scenes", nargs="*", help="settings (default: all)")
    bk.add_argument("--variant", action="append", default=None, help="variant (repeatable; default: all)")
    bk.add_argument("--workers", type=int_range(1, 256), default=1,
                    help="parallel bake processes (default 1)")
    bk.add_argument("--no-cache", action="store_true",
                    help="bake fresh and do not touch the cache (for timing)")
    bk.set_defaults(func=_cmd_bake)

    rd = subparsers.add_parser(
        "render",
        help="render one image of a scene at a pose",
        description="Render one panorama or fisheye image from the gantry/PTU rig.",
    )
    rd.add_argument("--scene", required=True, help="scene name or path to a scene YAML")
    rd.add_argument("--variant", default=None, help="variant name (default: the scene's first)")
    rd.add_argument("--x", type=finite_float(-1000, 1000), default=None,
                    help="x in metres (default: the scene's default pose)")
    rd.add_argument("--y", type=finite_float(-1000, 1000), default=None,
                    help="y in metres (default: the scene's default pose)")
    rd.add_argument("--yaw", type=finite_float(-360, 360), default=None,
                    help="heading in degrees, in [-360, 360] (default: default pose)")
    rd.add_argument("--tilt-x", type=finite_float(-90, 90), default=0.0,
                    help="tilt about world x in degrees (|.| <= 15)")
    rd.add_argument("--tilt-y", type=finite_float(-90, 90), default=0.0,
                    help="tilt about world y in degrees (|.| <= 15)")
    rd.add_argument("--format", default="pano288", choices=FORMATS, help="output format (default pano288)")
    rd.add_argument(
        "--hdr", action="store_true", help="HDR: exposure series + Robertson fusion + log tone map"
    )
    rd.add_argument("--face-size", type=int_range(8, 2048), default=128,
                    help="cube face size in pixels, 8..2048 (default 128)")
    rd.add_argument("--out", required=True, type=out_file(), help="output PNG file")
    rd.add_argument("--json", action="store_true", help="print pose, camera model and image shape as JSON")
    rd.set_defaults(func=_cmd_render)
    capture_cli.register(subparsers)
    hil_cli.register(subparsers)


def register_bench(subparsers: argparse._SubParsersAction) -> None:
    """Add ``render`` (:mod:`sim.render.bench`) to the ``subparsers`` of ``panonav bench``."""
    from sim.render.bench import add_bench_render_parser

    add_bench_render_parser(subparsers)
