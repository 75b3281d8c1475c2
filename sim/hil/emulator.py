"""A FLIR PTU-D46/E46 emulator speaking the ASCII protocol on loopback TCP and on a pty.

It models what a driver can observe: commands (``PP TP PO TO PS TS PR TR PN PX TN TX LE LD FT FV
EE ED A R V``), replies in terse or verbose form, echo, unit-side limit enforcement
(``! Maximum allowable Pan position is 3090``), motion that takes time (positions move at the set
speed, scaled by ``time_scale``), ``A`` answering when motion ends, a reset that seeks the limits
and prints ``!T!T!P!P*``, and unsolicited ``!P``/``!T`` when a move hits a hard limit with
enforcement off.

Faults, for testing a driver (seeded, so a run repeats exactly):

- rates in :class:`Faults` (each reply independently): ``drop`` (one byte of the reply lost),
  ``garbage`` (a line of noise before the reply), ``delay`` (the reply held back ``delay_s``),
  ``limit`` (an unsolicited ``!P``/``!T`` before the reply); ``banner`` (the power-up banner at
  each connect) and ``disconnect_after`` (close the TCP link after N commands);
- one-shot faults queued with :meth:`PTUEmulator.inject` (``"drop"``, ``"garbage"``,
  ``"delay"``, ``"limit"``, ``"stale"`` -- an extra reply of an earlier command --,
  ``"disconnect"``, ``"silence"`` -- no reply at all), applied to the next reply.

Servers: :meth:`PTUEmulator.serve_tcp` binds 127.0.0.1 only (port 0 = a free port);
:meth:`PTUEmulator.serve_pty` opens a pseudo-terminal whose slave path a serial driver opens.
"""

from __future__ import annotations

import os
import random
import re
import select
import socket
import threading
import time
import tty
from collections import deque
from dataclasses import dataclass, field

__all__ = ["EmulatorConfig", "Faults", "PTUEmulator", "BANNER"]

BANNER = (b"\r\nPan-Tilt Controller v2.14.0, (C)2010 FLIR Systems, Inc., All Rights Reserved\r\n"
          b"Initializing...\r\n")
_CMD = re.compile(r"([A-Za-z]{1,2})([-+]?\d+)?$")


@dataclass(frozen=True)
class Faults:
    """Fault rates (probability per reply) and connection faults; see the module docstring."""

    drop: float = 0.0
    garbage: float = 0.0
    delay: float = 0.0
    limit: float = 0.0
    delay_s: float = 0.5
    banner: bool = False
    disconnect_after: int | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        for k in ("drop", "garbage", "delay", "limit"):
            v = getattr(self, k)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"Faults.{k} must be a probability in [0, 1], got {v!r}")
        if self.delay_s < 0:
            raise ValueError(f"Faults.delay_s must be >= 0 seconds, got {self.delay_s!r}")


@dataclass(frozen=True)
class EmulatorConfig:
    """The emulated unit: resolutions in arc-seconds per position, limits and speeds in
    positions (speeds per second), ``time_scale`` multiplies every motion and reset time
    (0 = instant), ``reset_s`` is the reset's duration before scaling; replies framed with a
    leading LF (``ethernet_framing``, as Ethernet units do) or not."""

    pan_resolution: float = 185.1428
    tilt_resolution: float = 185.1428
    pan_limits: tuple[int, int] = (-3090, 3090)
    tilt_limits: tuple[int, int] = (-907, 604)
    pan_speed: int = 1000
    tilt_speed: int = 1000
    max_speed: int = 2900
    time_scale: float = 1.0
    reset_s: float = 2.0
    ethernet_framing: bool = False
    faults: Faults = field(default_factory=Faults)

    def __post_init__(self) -> None:
        for k in ("pan_resolution", "tilt_resolution"):
            if not getattr(self, k) > 0:
                raise ValueError(f"{k} must be > 0 arc-seconds per position, got {getattr(self, k)!r}")
        for k in ("pan_limits", "tilt_limits"):
            lo, hi = getattr(self, k)
            if not lo < 0 < hi:
                raise ValueError(f"{k} must be (min < 0 < max) positions, got {getattr(self, k)!r}")
        if self.time_scale < 0 or self.reset_s < 0:
            raise ValueError("time_scale and reset_s must be >= 0")


class _Axis:
    def __init__(self, letter: str, name: str, res: float, limits: tuple[int, int], speed: int) -> None:
        self.letter, self.name, self.res = letter, name, res
        self.lo, self.hi = limits
        self.speed = speed
        self.start = self.target = 0
        self.t0 = self.t1 = 0.0
        self.hit = False

    def pos(self, now: float) -> int:
        if now >= self.t1 or self.t1 <= self.t0:
            return self.target
        f = (now - self.t0) / (self.t1 - self.t0)
        return int(round(self.start + f * (self.target - self.start)))

    def move(self, target: int, now: float, scale: float) -> None:
        self.start = self.pos(now)
        self.hit = target > self.hi or target < self.lo
        self.target = min(max(target, self.lo), self.hi)
        self.t0, self.t1 = now, now + abs(self.target - self.start) / self.speed * scale


class PTUEmulator:
    """The emulated unit and its servers (threads; :meth:`close` stops them all)."""

    def __init__(self, config: EmulatorConfig | None = None) -> None:
        self.config = config or EmulatorConfig()
        c = self.config
        self.axes = {"P": _Axis("P", "Pan", c.pan_resolution, c.pan_limits, c.pan_speed),
                     "T": _Axis("T", "Tilt", c.tilt_resolution, c.tilt_limits, c.tilt_speed)}
        self.terse, self.echo, self.enforce = False, True, True
        self.log: list[str] = []  # every command received, in order (tests read it)
        self._rng = random.Random(c.faults.seed)
        self._oneshot: deque[str] = deque()
        self._last_reply = b"*"
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._closers: list = []
        self._unit = threading.Lock()  # one unit: links take turns

    # ------------------------------------------------------------------ faults
    def inject(self, kind: str, count: int = 1) -> None:
        """Queue a one-shot fault for the next ``count`` replies."""
        kinds = ("drop", "garbage", "delay", "limit", "stale", "disconnect", "silence")
        if kind not in kinds:
            raise ValueError(f"unknown fault {kind!r}; valid: {', '.join(kinds)}")
        with self._lock:
            self._oneshot.extend([kind] * count)

    def _faults_now(self) -> set[str]:
        f = self.config.faults
        out = {k for k in ("drop", "garbage", "delay", "limit") if self._rng.random() < getattr(f, k)}
        with self._lock:
            if self._oneshot:
                out.add(self._oneshot.popleft())
        return out

    # ------------------------------------------------------------------ protocol
    def _ok(self, value: str | None = None, verbose: str = "") -> str:
        if value is None:
            return "*"
        return f"* {value}" if self.terse or not verbose else f"* {verbose} {value}"

    def _motion_wait(self) -> None:
        end = max(a.t1 for a in self.axes.values())
        while not self._stop.is_set():
            left = end - time.monotonic()
            if left <= 0:
                return
            self._stop.wait(min(left, 0.05))

    def handle(self, token: str) -> list[str]:
        """Execute one command token; return the reply lines (without line ends)."""
        self.log.append(token)
        m = _CMD.match(token)
        if not m:
            return ["! Illegal Command"]
        op, num = m.group(1).upper(), m.group(2)
        now, scale = time.monotonic(), self.config.time_scale
        ax = self.axes.get(op[0]) if len(op) == 2 else None
        if op in ("FT", "FV"):
            self.terse = op == "FT"
            return ["*"]
        if op in ("EE", "ED"):
            self.echo = op == "EE"
            return ["*"]
        if op in ("LE", "LD"):
            self.enforce = op == "LE"
            return ["*"]
        if op == "V":
            return [self._ok("Pan-Tilt Controller v2.14.0, (C)2010 FLIR Systems, Inc.")]
        if op == "A":
            self._motion_wait()
            hits = [f"!{a.letter}" for a in self.axes.values() if a.hit]
            for a in self.axes.values():
                a.hit = False
            return ["".join(hits) + "*"]
        if op == "R":
            for a in self.axes.values():
                a.start = a.target = 0
                a.t0, a.t1 = now, now + self.config.reset_s * scale
                a.hit = False
            self._motion_wait()
            return ["!T!T!P!P*"]
        if ax is None:
            return ["! Illegal Command"]
        kind = op[1]
        if kind == "R" and num is None:
            return [self._ok(f"{ax.res:.4f}", f"{ax.name} resolution is")]
        if kind == "N" and num is None:
            return [self._ok(str(ax.lo), f"Minimum {ax.name} position is")]
        if kind == "X" and num is None:
            return [self._ok(str(ax.hi), f"Maximum {ax.name} position is")]
        if kind == "S":
            if num is None:
                return [self._ok(str(ax.speed), f"Target {ax.name} speed is")]
            v = int(num)
            if not 0 < v <= self.config.max_speed:
                return [f"! Maximum allowable {ax.name} speed is {self.config.max_speed}"]
            ax.speed = v
            return ["*"]
        if kind in ("P", "O"):
            if num is None:
                if kind == "O":
                    return ["! Illegal Command Argument"]
                return [self._ok(str(ax.pos(now)), f"Current {ax.name} position is")]
            target = int(num) if kind == "P" else ax.target + int(num)
            if self.enforce and target > ax.hi:
                return [f"! Maximum allowable {ax.name} position is {ax.hi}"]
            if self.enforce and target < ax.lo:
                return [f"! Minimum allowable {ax.name} position is {ax.lo}"]
            ax.move(target, now, scale)
            return ["*"]
        return ["! Illegal Command"]

    def _frame(self, line: str) -> bytes:
        data = line.encode("ascii") + b"\r\n"
        return (b"\n" + data) if self.config.ethernet_framing else data

    def respond(self, token: str, link_commands: int = 0) -> tuple[bytes, float, bool]:
        """Reply bytes for ``token`` with faults applied: ``(bytes, delay_s, disconnect)``;
        ``link_commands`` counts the commands of this link so far (for ``disconnect_after``)."""
        with self._unit:
            lines = self.handle(token)
        faults = self._faults_now()
        out = (token.encode("ascii") + b" ") if self.echo else b""
        if "stale" in faults:
            out += self._frame(self._last_reply.decode("ascii"))
        if "garbage" in faults:
            out += self._frame("#%@ " + "".join(self._rng.choice("abcxyz0123!*") for _ in range(6)))
        if "limit" in faults:
            out += self._frame(self._rng.choice(["!P", "!T"]))
        body = b"".join(self._frame(ln) for ln in lines)
        self._last_reply = lines[-1].encode("ascii")
        if "drop" in faults and body:
            k = self._rng.randrange(len(body))
            body = body[:k] + body[k + 1:]
        if "silence" in faults:
            body = b""
        n = self.config.faults.disconnect_after
        disconnect = "disconnect" in faults or (n is not None and link_commands + 1 >= n)
        return out + body, self.config.faults.delay_s if "delay" in faults else 0.0, disconnect

    # ------------------------------------------------------------------ serving
    def _serve_stream(self, read, write, readable) -> bool:
        """Serve one link until it closes or a disconnect fault: read tokens, write replies.
        ``readable(t)`` waits up to t s for input. Returns True on a fault disconnect."""
        buf = b""
        count = 0
        if self.config.faults.banner:
            write(BANNER)
        while not self._stop.is_set():
            if not readable(0.05):
                continue
            chunk = read()
            if not chunk:
                return False
            buf += chunk
            while True:
                m = re.search(rb"[ \r\n]", buf)
                if not m:
                    break
                token, buf = buf[:m.start()].decode("ascii", "replace"), buf[m.end():]
                if not token:
                    continue
                reply, delay, disconnect = self.respond(token, count)
                count += 1
                if delay:
                    self._stop.wait(delay)
                write(reply)
                if disconnect:
                    return True
        return False

    def serve_tcp(self, port: int = 0) -> int:
        """Listen on 127.0.0.1:``port`` (0 = any free port) in a thread; returns the port. Each
        link is served in its own thread; they share the one emulated unit."""
        srv = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        srv.bind(("127.0.0.1", int(port)))
        srv.listen(2)
        srv.settimeout(0.1)
        self._closers.append(srv.close)

        def loop() -> None:
            while not self._stop.is_set():
                try:
                    conn, _ = srv.accept()
                except (TimeoutError, OSError):
                    continue
                self._start(lambda c=conn: self._serve_conn(c), "ptu-emulator-link")

        self._start(loop, "ptu-emulator-tcp")
        return int(srv.getsockname()[1])

    def _serve_conn(self, conn: socket.socket) -> None:
        conn.settimeout(2.0)
        try:
            self._serve_stream(lambda: conn.recv(4096), conn.sendall,
                               lambda t: bool(select.select([conn], [], [], t)[0]))
        except OSError:
            pass
        finally:
            conn.close()

    def serve_pty(self) -> str:
        """Open a pseudo-terminal served in a thread; returns the slave's path (a "serial port")."""
        master, slave = os.openpty()
        tty.setraw(slave)
        self._closers.extend([lambda: os.close(master), lambda: os.close(slave)])

        def read() -> bytes:
            try:
                return os.read(master, 4096)
            except OSError:
                return b""

        def write(data: bytes) -> None:
            if data:
                os.write(master, data)

        def loop() -> None:
            while not self._stop.is_set():
                # a pty cannot hang up; a disconnect fault becomes a pause, then service resumes
                if self._serve_stream(read, write, lambda t: bool(select.select([master], [], [], t)[0])):
                    self._stop.wait(0.3)
                    continue
                self._stop.wait(0.05)

        self._start(loop, "ptu-emulator-pty")
        return os.ttyname(slave)

    def _start(self, target, name: str) -> None:
        t = threading.Thread(target=target, name=name, daemon=True)
        t.start()
        self._threads.append(t)

    def close(self) -> None:
        """Stop every server thread (bounded join) and close the sockets and pty."""
        self._stop.set()
        for t in self._threads:
            t.join(timeout=2.0)
        for c in self._closers:
            try:
                c()
            except OSError:
                pass
        self._closers.clear()

    def __enter__(self) -> PTUEmulator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
