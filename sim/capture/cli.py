"""The ``panonav dataset`` commands: ``generate``, ``info``, ``verify``, ``import`` and ``export``
(a thin CLI layer; ``import`` / ``export`` call :mod:`vpr.data.importers`).

``sim/cli.py`` adds them with one call, ``register(subparsers)``; the same parser
runs standalone as ``python -m sim.capture generate|info|verify ...``. Handlers return the exit
code: 0 OK, 1 ``verify`` found problems, 2 bad input (raised as ``ValueError`` and reported by
the top-level CLI as one line).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from sim.capture.engine import GenerateResult

__all__ = ["register", "main"]


def _generate(args: argparse.Namespace) -> int:
    from sim.capture.engine import generate
    from sim.capture.spec import load_spec

    spec = load_spec(args.spec)
    result = generate(spec, Path(args.out), workers=args.workers, ray_address=args.ray,
                      progress=not args.no_progress)
    if args.json:
        print(json.dumps(result.__dict__))
    else:
        _print_summary(result)
    return 0


def _print_summary(r: GenerateResult) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"dataset {Path(r.out).name}", show_header=False)
    for key, value in (("images", r.images), ("rendered", r.rendered), ("already there", r.skipped),
                       ("engine", f"{r.engine}, {r.workers} worker(s)"),
                       ("render time", f"{r.render_seconds:.1f} s"),
                       ("total time", f"{r.total_seconds:.1f} s"),
                       ("throughput", f"{r.images_per_s:.1f} images/s"),
                       ("CPU per image", "n/a (Ray)" if r.cpu_ms_per_image is None
                        else f"{r.cpu_ms_per_image:.1f} ms")):
        table.add_row(key, str(value))
    Console(file=sys.stdout, width=100).print(table)
    print(r.summary())


def _info(args: argparse.Namespace) -> int:
    from sim.capture.verify import dataset_info

    info = dataset_info(Path(args.dir))
    if info["missing_images"]:
        print(f"panonav: warning: {info['missing_images']} of the {info['images']} images in the index "
              f"are missing from {info['path']} (`panonav dataset verify` lists them)", file=sys.stderr)
    if args.json:
        print(json.dumps(info))
        return 0
    print(f"dataset {info['name']} at {info['path']}: {info['images']} images, "
          f"{info['bytes'] / 1e6:.1f} MB, formats {', '.join(info['formats'])}, "
          f"headings {info['headings_deg']} deg, hdr {'on' if info['hdr'] else 'off'}, seed {info['seed']}")
    if info.get("source"):
        print(f"  imported from {info['source']['layout']} {info['source']['path']}")
    for name, s in info["setting_details"].items():
        g = s["grid"]
        print(f"  {name} ({s['split']}): {g['layout']} grid {g['nx']}x{g['ny']} @ {g['spacing']} m, "
              f"{len(s['variants'])} variants, {s['images']} images")
        subsets = ", ".join(f"{k} {n}" for k, n in s["subsets"].items())
        print(f"    variant pairs: {subsets or 'none'}")
    return 0


def _import(args: argparse.Namespace) -> int:
    from vpr.data.importers import ImportOptions, import_dataset

    opts = ImportOptions(spacing=args.spacing, yaw_deg=args.yaw_deg, vert_res=args.vert_res,
                         horizon=args.horizon, setting=args.setting, split=args.split,
                         azimuth=args.azimuth, bw=args.bw, poses=args.poses and Path(args.poses),
                         name=args.name)
    result = import_dataset(args.layout, Path(args.src), Path(args.out), opts)
    print(json.dumps(result.__dict__) if args.json else result.summary())
    return 0


def _export(args: argparse.Namespace) -> int:
    from vpr.data.importers import export_dataset

    dbs = export_dataset(args.layout, Path(args.dir), Path(args.out), args.format, args.heading,
                         args.suffix, args.bw)
    print(f"exported {args.dir} as {args.layout} into {args.out}: {', '.join(p.name for p in dbs)}")
    return 0


def _add_import(sub: argparse._SubParsersAction) -> None:
    from vpr.data.importers import EXPORTS, layout_names

    imp = sub.add_parser("import", help="convert a published panoramic database into a dataset",
                         description="Convert a panoramic image database in a published layout into "
                                     "a panonav dataset (atomic: the output appears complete or not "
                                     "at all). Row elevations: (horizon - row) * vert-res.")
    imp.add_argument("layout", choices=layout_names(), metavar="LAYOUT",
                     help=f"source layout: {', '.join(layout_names())}")
    imp.add_argument("src", metavar="SRC", help="the database (a folder, or a moeller-db .db file)")
    imp.add_argument("--out", required=True, metavar="DIR", help="new dataset folder")
    imp.add_argument("--spacing", type=float, metavar="METRES", help="grid node spacing")
    imp.add_argument("--yaw-deg", type=float, default=0.0, metavar="DEG",
                     help="heading of every image (moeller-db, vardy); counter-clockwise, default 0")
    imp.add_argument("--vert-res", type=float, metavar="RAD",
                     help="radians per pixel row (layouts without it: vardy, bob-grid, folder)")
    imp.add_argument("--horizon", type=float, metavar="ROW", help="row index of the horizon (0 = top)")
    imp.add_argument("--setting", metavar="NAME", help="setting name (default: from the source)")
    imp.add_argument("--split", default="test", choices=("training", "validation", "test"),
                     help="the settings' split (default test)")
    imp.add_argument("--azimuth", choices=("ccw", "cw"),
                     help="direction the source's azimuth increases (default cw for moeller-db, "
                          "ccw otherwise); cw images are mirrored")
    imp.add_argument("--bw", type=int, metavar="N", help="moeller-db: take the cv_*_bw<N>.pgm images")
    imp.add_argument("--poses", metavar="CSV", help="folder: the CSV of poses (default SRC/poses.csv)")
    imp.add_argument("--name", metavar="NAME", help="dataset name (default: the output folder's name)")
    imp.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    imp.set_defaults(func=_import)
    exp = sub.add_parser("export", help="write a dataset in a published layout (moeller-db)",
                         description="Write a panonav dataset in a published layout, so tools made "
                                     "for it read panonav's images (atomic).")
    exp.add_argument("layout", choices=EXPORTS, metavar="LAYOUT", help=f"one of {', '.join(EXPORTS)}")
    exp.add_argument("dir", metavar="DIR", help="the panonav dataset")
    exp.add_argument("--out", required=True, metavar="OUT", help="new output folder")
    exp.add_argument("--format", metavar="FORMAT", help="panorama format (default: the only grey one)")
    exp.add_argument("--heading", type=int, metavar="DEG", help="nominal heading (default: the only one)")
    exp.add_argument("--suffix", default="unf", help="<suffix> of <setting>_<suffix>.db (default unf)")
    exp.add_argument("--bw", type=int, default=0, metavar="N", help="bw<N> file name part (default 0)")
    exp.set_defaults(func=_export)


def _verify(args: argparse.Namespace) -> int:
    from sim.capture.verify import verify_dataset

    rep = verify_dataset(Path(args.dir))
    if rep.ok:
        print(f"OK: {rep.images} images in {rep.out} verified (checksums, files, index)")
        return 0
    print(f"{len(rep.problems)} problem(s) in {rep.out}:")
    for p in rep.problems:
        print(f"  {p}")
    return 1


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``dataset generate|info|verify|import|export`` to the sub-parser action ``subparsers``."""
    from sim.capture.spec import preset_names
    from vpr.data.cli_args import int_range, out_dir

    ds = subparsers.add_parser("dataset", help="generate, describe, verify, import and export grid datasets",
                             description="Grid datasets of panoramic images (papers 000 and 001).")
    sub = ds.add_subparsers(dest="dataset_command", metavar="SUBCOMMAND")
    sub.required = True
    g = sub.add_parser("generate", help="render a dataset (resumable, deterministic)",
                       description="Render the grid dataset of a spec; a rerun resumes.")
    g.add_argument("spec", metavar="SPEC_OR_PRESET",
                   help=f"dataset spec YAML or a preset: {', '.join(preset_names())}")
    g.add_argument("--out", required=True, type=out_dir, metavar="DIR", help="output folder")
    g.add_argument("--workers", type=int_range(1, 256), default=1, metavar="N",
                   help="worker processes (or Ray tasks in flight with --ray); default 1")
    g.add_argument("--ray", metavar="ADDRESS", default=None,
                   help="run on Ray: a cluster address, or 'local' for a loopback-only local Ray")
    g.add_argument("--no-progress", action="store_true", help="no progress bar")
    g.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    g.set_defaults(func=_generate)
    i = sub.add_parser("info", help="summarise a dataset folder")
    i.add_argument("dir", metavar="DIR")
    i.add_argument("--json", action="store_true",
                   help="one JSON object (images, settings, variants, formats, ...)")
    i.set_defaults(func=_info)
    v = sub.add_parser("verify", help="check checksums, missing/extra files and the index "
                                      "(exit 1 listing the problems)")
    v.add_argument("dir", metavar="DIR")
    v.set_defaults(func=_verify)
    _add_import(sub)


def main(argv: Sequence[str] | None = None) -> int:
    """Standalone ``python -m sim.capture SUBCOMMAND ...`` (same errors and exit codes)."""
    from vpr.data.cli_args import CliParser, debug_requested, parse_args, run_command

    parser = CliParser(prog="python -m sim.capture")
    commands = parser.add_subparsers(dest="command")
    register(commands)
    args = parse_args(parser, ["dataset", *(sys.argv[1:] if argv is None else argv)])
    if isinstance(args, int):
        return args
    return run_command(args.func, args, debug=debug_requested())
