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
from pathlib import Path

from vpr.data.cli_args import int_range

__all__ = ["register", "register_bench", "read_panorama", "home"]


def read_panorama(path: str | Path, channels: int) -> object:
    """Read an image file with OpenCV: grey ``[h, w]`` uint8 for 1 channel, RGB ``[h, w, 3]`` for 3.

    Raises:
        FileNotFoundError: the file does not exist or OpenCV cannot decode it.
    """
    import cv2

    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"no such image file: {str(p)!r}")
    img = cv2.imread(str(p), cv2.IMREAD_GRAYSCALE if channels == 1 else cv2.IMREAD_COLOR)
    if img is None:
        raise FileNotFoundError(f"cannot read an image from {str(p)!r}")
    return img if channels == 1 else cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


def _deg(angle: float | None) -> float | None:
    return None if angle is None else math.degrees(angle)


def home(args: argparse.Namespace) -> int:
    """Handler of ``panonav home``."""
    from vpr.data.formats import get_format

    fmt = get_format(args.format)
    snapshot = read_panorama(args.snapshot, fmt.channels)
    current = read_panorama(args.current, fmt.channels)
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

    fig = run_benchmark(pairs=args.pairs, maps=args.maps, threads=args.threads, seed=args.seed)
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
    p.add_argument("--preset", default=None, help="MinWarping preset (default, fleer, offermann, fast)")
    p.add_argument("--format", choices=format_names(), default="pano288", help="panorama format")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=home)
    evaluation_cli.register(subparsers)
    learning_cli.register(subparsers)


def register_bench(subparsers: argparse._SubParsersAction) -> None:
    """Add ``minwarping`` to the ``subparsers`` of ``panonav bench``."""
    b = subparsers.add_parser("minwarping", help="MinWarping per-phase timings per backend")
    b.add_argument("--pairs", type=int_range(1, 100_000), default=10, help="image pairs timed per backend")
    b.add_argument("--maps", type=int_range(1, 10_000_000), default=1000,
                   help="map images in the batch measurement")
    b.add_argument("--threads", type=int_range(1, 256), default=2, help="threads of the batch measurement")
    b.add_argument("--seed", type=int_range(0, 2**31 - 1), default=0)
    b.add_argument("--json", action="store_true", help="print one JSON object")
    b.set_defaults(func=bench_minwarping)
