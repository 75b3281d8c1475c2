"""Hardware commands: ``panonav hil ptu-emulator`` and ``panonav capture`` (a thin CLI layer).

``sim/cli.py`` adds them with ``register(commands)``. Handlers return the exit code; the
library's ``ValueError``/``PTUError`` become one ``panonav: error: ...`` line (exit 2).
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import time

from vpr.data.cli_args import finite_float, int_range, out_dir

__all__ = ["register"]


def _floats(text: str) -> list[float]:
    """``--tilts``: comma-separated finite angles within +-90 degrees (a PTU tilts far less)."""
    try:
        values = [float(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None
    if not values or not all(math.isfinite(v) and abs(v) <= 90.0 for v in values):
        raise argparse.ArgumentTypeError(
            f"expected comma-separated finite angles in degrees within [-90, 90], got {text!r}")
    return values


def _emulator(args: argparse.Namespace) -> int:
    from sim.hil.emulator import EmulatorConfig, Faults, PTUEmulator

    faults = Faults(drop=args.drop, garbage=args.garbage, delay=args.delay, limit=args.limit,
                    banner=args.banner, disconnect_after=args.disconnect_after, seed=args.seed)
    cfg = EmulatorConfig(time_scale=args.time_scale, ethernet_framing=not args.serial_framing,
                         faults=faults)
    stop = {"flag": False}

    def _stop(*_: object) -> None:
        stop["flag"] = True

    signal.signal(signal.SIGTERM, _stop)
    with PTUEmulator(cfg) as emu:
        info = {"tcp": f"tcp://127.0.0.1:{emu.serve_tcp(args.port)}"}
        if args.pty:
            info["serial"] = emu.serve_pty()
        print(json.dumps(info) if args.json else
              "PTU emulator listening on " + " and ".join(info.values()) + " (Ctrl-C to stop)",
              flush=True)
        end = time.monotonic() + args.duration if args.duration else None
        try:
            while not stop["flag"] and (end is None or time.monotonic() < end):
                time.sleep(0.1)
        except KeyboardInterrupt:
            pass
    return 0


def _capture(args: argparse.Namespace) -> int:
    from sim.hil.camera import exposure_series_times, open_camera
    from sim.hil.capture import capture
    from sim.hil.poses import load_poses
    from sim.hil.ptu import PTUError, open_ptu

    poses = load_poses(args.poses)
    times = None
    if args.hdr:
        times = [float(t) for t in exposure_series_times(args.exposure_ms / 1e3, args.exposures)]
    camera = open_camera(args.camera)
    ptu = None
    try:
        if args.ptu != "none":
            ptu = open_ptu(args.ptu, timeout_s=args.ptu_timeout)
        ask = None if args.no_prompt else (lambda text: input(text))
        result = capture(camera, ptu, poses, args.out, tilts_deg=args.tilts, formats=args.formats,
                         hdr=args.hdr, exposure_times_s=times, calib=args.calib, name=args.name,
                         tilt_axis=args.tilt_axis, ask=ask,
                         progress=None if args.json else (lambda s: print(s, file=sys.stderr)))
    except PTUError as err:
        raise ValueError(str(err)) from None
    finally:
        camera.close()
        if ptu is not None:
            ptu.close()
    print(json.dumps(result.__dict__) if args.json else result.summary())
    return 0


def register(commands: argparse._SubParsersAction) -> None:
    """Add ``hil`` (``ptu-emulator``) and ``capture`` to the top-level sub-parsers."""
    hil = commands.add_parser("hil", help="hardware in the loop: PTU emulator")
    sub = hil.add_subparsers(dest="hil_command", metavar="SUBCOMMAND")
    sub.required = True
    e = sub.add_parser("ptu-emulator", help="run a FLIR PTU emulator on 127.0.0.1 (and a pty)",
                       description="Serve the FLIR PTU ASCII protocol on 127.0.0.1:PORT so the "
                       "driver (and `panonav capture --ptu tcp://127.0.0.1:PORT`) can be tried "
                       "without the device.")
    e.add_argument("--port", type=int_range(0, 65535), default=4000,
                   help="TCP port on 127.0.0.1 (default 4000; 0 = free)")
    e.add_argument("--pty", action="store_true", help="also serve a pseudo-terminal (serial path)")
    e.add_argument("--time-scale", type=finite_float(0, 1000), default=1.0,
                   help="motion time factor (0 = instant)")
    e.add_argument("--serial-framing", action="store_true",
                   help="reply lines without the leading LF of Ethernet units")
    e.add_argument("--banner", action="store_true", help="send the power-up banner at each connect")
    for name in ("drop", "garbage", "delay", "limit"):
        e.add_argument(f"--{name}", type=finite_float(0, 1), default=0.0, metavar="P",
                       help=f"fault: probability of a {name} per reply")
    e.add_argument("--disconnect-after", type=int_range(1, 10**9), default=None, metavar="N",
                   help="fault: drop the TCP link after N commands")
    e.add_argument("--seed", type=int_range(0, 2**31 - 1), default=0, help="fault random seed")
    e.add_argument("--duration", type=finite_float(0, 10**7), default=None,
                   help="stop after this many seconds")
    e.add_argument("--json", action="store_true", help="print the addresses as one JSON line")
    e.set_defaults(func=_emulator)

    c = commands.add_parser("capture", help="capture a grid dataset with a camera and a PTU",
                            description="Capture nodes with a real camera (and PTU tilts) into the "
                            "format of `panonav dataset generate` (resumable, atomic).")
    c.add_argument("--camera", required=True, metavar="SPEC",
                   help="folder:PATH | opencv:INDEX|/dev/videoN|FILE | ids:INDEX")
    c.add_argument("--ptu", required=True, metavar="SPEC",
                   help="tcp://HOST:PORT | /dev/ttyUSB0 | serial:///dev/ttyUSB0?baud=9600 | none")
    c.add_argument("--poses", required=True, metavar="FILE", help="poses YAML (grid, positions)")
    c.add_argument("--out", required=True, type=out_dir, metavar="DIR",
                   help="dataset folder (resumed if present)")
    c.add_argument("--tilts", type=_floats, default=[0.0], metavar="DEG,...",
                   help="PTU tilt angles, one variant each (default 0)")
    c.add_argument("--tilt-axis", choices=("x", "y"), default="x",
                   help="world axis the PTU tilt turns the camera about (default x)")
    c.add_argument("--hdr", action="store_true", help="exposure series + Robertson fusion (16-bit)")
    c.add_argument("--exposure-ms", type=finite_float(0.001, 60000), default=8.0,
                   help="middle exposure of the series (ms)")
    c.add_argument("--exposures", type=int_range(1, 32), default=5, help="exposures per series (default 5)")
    c.add_argument("--calib", default=None, metavar="FILE",
                   help="OCamCalib calib_results.txt, or a camera YAML / name (default equidistant185)")
    c.add_argument("--formats", type=lambda s: [t for t in s.split(",") if t], default=["pano288"],
                   help="comma-separated formats (default pano288)")
    c.add_argument("--name", default="hil-capture", help="dataset name (default hil-capture)")
    c.add_argument("--no-prompt", action="store_true",
                   help="never ask the operator (every position must be in the poses file)")
    c.add_argument("--ptu-timeout", type=finite_float(0.01, 600), default=2.0,
                   help="PTU reply timeout in seconds")
    c.add_argument("--json", action="store_true", help="print the result as one JSON object")
    c.set_defaults(func=_capture)
