"""Commands of the ``vpr`` package for the ``panonav`` command line (see :mod:`agents.cli`).

- ``panonav home SNAPSHOT.png CURRENT.png [--method minwarping|compass] [--backend ...]
  [--preset NAME] [--format NAME] [--json]``: relative pose and home vector of two panoramas.
- ``panonav bench minwarping [--json] [--pairs N] [--maps N] [--threads N]``: backend timings.

Handlers return the exit code; library ``ValueError``/``FileNotFoundError`` become
``panonav: error: ...`` with exit code 2 in :func:`agents.cli.main`.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from vpr.checks import check_informative, check_panorama
from vpr.data.cli_args import int_range

__all__ = ["register", "register_bench", "read_panorama", "home"]


def read_panorama(path: str | Path, channels: int) -> object:
    """Read an 8-bit image file with OpenCV: grey ``[h, w]`` uint8 for 1 channel, RGB ``[h, w, 3]``
    for 3 (colour files are converted to grey and back as needed).

    Raises:
        FileNotFoundError: the file does not exist or OpenCV cannot decode it.
        ValueError: the image is not 8-bit (e.g. a float32 TIFF) or has 2 or more than 4 channels.
    """
    import cv2

    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"no such image file: {str(p)!r}")
    raw = cv2.imread(str(p), cv2.IMREAD_UNCHANGED)
    if raw is None:
        raise FileNotFoundError(f"cannot read an image from {str(p)!r} (not an image file OpenCV decodes)")
    if raw.dtype != np.uint8:
        raise ValueError(f"{str(p)!r}: images of dtype {raw.dtype} are not supported; expected an "
                         "8-bit image (uint8 PNG/JPEG/TIFF)")
    if raw.ndim == 3 and raw.shape[2] == 4:
        raw = cv2.cvtColor(raw, cv2.COLOR_BGRA2BGR)  # alpha dropped
    if raw.ndim == 3 and raw.shape[2] not in (1, 3):
        raise ValueError(f"{str(p)!r}: {raw.shape[2]} channels not supported; expected grey or RGB")
    grey = raw.ndim == 2 or raw.shape[2] == 1
    if channels == 1:
        return raw.reshape(raw.shape[:2]) if grey else cv2.cvtColor(raw, cv2.COLOR_BGR2GRAY)
    return cv2.cvtColor(raw.reshape(raw.shape[:2]), cv2.COLOR_GRAY2RGB) if grey else \
        cv2.cvtColor(raw, cv2.COLOR_BGR2RGB)


def _deg(angle: float | None) -> float | None:
    return None if angle is None else math.degrees(angle)


def home(args: argparse.Namespace) -> int:
    """Handler of ``panonav home``."""
    from vpr.data.formats import get_format

    fmt = get_format(args.format)
    snapshot = read_panorama(args.snapshot, fmt.channels)
    current = read_panorama(args.current, fmt.channels)
    for name, img in ((args.snapshot, snapshot), (args.current, current)):
        check_panorama(name, img, height=fmt.height, width=fmt.width)
        check_informative(name, img, strict=True)
    if args.method == "compass":
        if args.preset is not None:
            raise ValueError("--preset applies to --method minwarping only")
        from vpr.holistic.compass import CompassParams, VisualCompass

        vc = VisualCompass(CompassParams(format=args.format), backend=args.backend)
        r = vc.estimate(snapshot, current)
        alpha, psi, home_vec, dist = None, r.psi, None, r.distance
    else:
        from vpr.holistic.minwarping import MinWarping

        mw = MinWarping.preset(args.preset or "default", backend=args.backend, format=args.format)
        r = mw.estimate(snapshot, current)
        alpha, psi, home_vec, dist = r.alpha, r.psi, r.home_vector, r.distance
    out = {
        "alpha_deg": _deg(alpha),
        "psi_deg": _deg(psi),
        "home_vector_deg": _deg(home_vec),
        "distance": dist,
        "method": args.method,
        "backend": args.backend,
    }
    if args.json:
        print(json.dumps(out))
        return 0

    def fmt_deg(v: float | None) -> str:
        return "n/a (compass gives the orientation only)" if v is None else f"{v:8.2f} deg"

    print(f"method:      {args.method} ({args.backend})")
    print(f"alpha:       {fmt_deg(out['alpha_deg'])}")
    print(f"psi:         {fmt_deg(out['psi_deg'])}")
    print(f"home vector: {fmt_deg(out['home_vector_deg'])}")
    print(f"distance:    {dist:.6f}")
    return 0


def bench_minwarping(args: argparse.Namespace) -> int:
    """Handler of ``panonav bench minwarping``."""
    from vpr.holistic.bench import format_report, run_benchmark

    def progress(line: str) -> None:
        print(line, file=sys.stderr, flush=True)

    fig = run_benchmark(pairs=args.pairs, maps=args.maps, threads=args.threads, seed=args.seed,
                        progress=progress)
    print(json.dumps(fig) if args.json else format_report(fig))
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``home``, (:mod:`vpr.evaluation.cli`) ``evaluate`` and (:mod:`vpr.learning.cli`)
    ``train`` to the top-level ``subparsers``."""
    from vpr.data.formats import format_names
    from vpr.evaluation import cli as evaluation_cli
    from vpr.holistic.backends import backend_names  # the registry's names (imports no backend)
    from vpr.learning import cli as learning_cli

    p = subparsers.add_parser("home", help="relative pose and home vector of two panoramas")
    p.add_argument("snapshot", help="snapshot panorama image (e.g. PNG)")
    p.add_argument("current", help="current-view panorama image")
    p.add_argument("--method", choices=("minwarping", "compass"), default="minwarping")
    p.add_argument("--backend", choices=backend_names(), default="native")
    p.add_argument("--preset", default=None,
                   help="MinWarping preset: default (no edge saturation), fleer (paper 001 as "
                   "published: edge saturation, equalisation; the best on rendered pairs, README), "
                   "offermann, fast (default: default)")
    p.add_argument("--format", choices=format_names(), default="pano288", help="panorama format")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=home)
    evaluation_cli.register(subparsers)
    learning_cli.register(subparsers)


def register_bench(subparsers: argparse._SubParsersAction) -> None:
    """Add ``minwarping`` and (:mod:`vpr.learning.cli`) ``hybrid`` to the ``subparsers`` of
    ``panonav bench``."""
    b = subparsers.add_parser("minwarping", help="MinWarping per-phase timings per backend")
    b.add_argument("--pairs", type=int_range(1, 100_000), default=10, help="image pairs timed per backend")
    b.add_argument("--maps", type=int_range(1, 10_000_000), default=1000,
                   help="map images in the batch measurement")
    b.add_argument("--threads", type=int_range(1, 256), default=2, help="threads of the batch measurement")
    b.add_argument("--seed", type=int_range(0, 2**31 - 1), default=0)
    b.add_argument("--json", action="store_true", help="print one JSON object")
    b.set_defaults(func=bench_minwarping)
    from vpr.learning import cli as learning_cli

    learning_cli.register_bench(subparsers)  # ``hybrid``
