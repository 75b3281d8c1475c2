"""Driver for the FLIR (Directed Perception) PTU-D46/E46 ASCII protocol, degrees in and out.

Protocol (manual v2.14; DESIGN.md "Third-party facts"): a command is a letter pair plus an
optional number, ended by a space or CR (``PP1000 ``). Replies are lines: ``*`` success,
``* <value>`` a query's answer, ``! <message>`` an error. ``!P`` / ``!T`` (no space) are
unsolicited limit hits and can arrive at any time, also glued in front of a reply
(``!T!T!P!P*`` after a reset). Ethernet units frame replies as ``<LF>* 23.14<CR><LF>``.

How this driver stays correct on a real link:

- **in step**: before each command it drops whatever already arrived (a late reply of an earlier
  command, the power-up banner). A command that was sent again after a timeout may still have
  replies on the way (the unit was slow, not deaf); the driver counts them and, before the next
  command, waits for them (at most ``timeout_s``) so that a late answer of ``PP`` is never taken
  for the answer of ``TP``. A query only accepts ``* <number>`` and a plain command only a
  bare ``*``, so a stray reply of the other kind is skipped; init values (resolution, limits) are
  read twice and must agree;
- **bounded**: every reply wait has a deadline (``timeout_s``; the await ``A`` gets one computed
  from the distance and speed, a reset ``reset_timeout_s``); a timed-out, garbled or disconnected
  exchange is retried ``retries`` times after the line has gone quiet (a dropped TCP link is
  reopened and terse mode / echo off restored), then :class:`PTUError` is raised: one line
  naming the device and the command;
- **limits**: the unit's limits (``PN PX TN TX``, found at reset) are read at start; a move
  beyond them raises ``ValueError`` and is never sent;
- **no float compare**: waits use the unit's ``A`` (await) command, not a loop comparing
  positions.
"""

from __future__ import annotations

import re
import time
from collections import deque
from dataclasses import dataclass

from sim.hil.transport import Transport, open_transport

__all__ = ["PTUError", "PanTilt", "AxisInfo", "open_ptu"]

_NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?")
_LINE_END = re.compile(rb"[\r\n]")


class PTUError(RuntimeError):
    """A command the unit refused or that failed after the retries: ``PTU <device>: <command>:
    <reason>`` (one line)."""

    def __init__(self, device: str, command: str, reason: str) -> None:
        self.device, self.command, self.reason = device, command, reason
        super().__init__(f"PTU {device}: {command}: {reason}")


@dataclass(frozen=True)
class AxisInfo:
    """One axis as the unit reported it: resolution (degrees per position) and limits
    (positions, inclusive)."""

    name: str
    resolution_deg: float
    min_pos: int
    max_pos: int

    @property
    def limits_deg(self) -> tuple[float, float]:
        """(min, max) in degrees."""
        return self.min_pos * self.resolution_deg, self.max_pos * self.resolution_deg

    def to_pos(self, deg: float) -> int:
        """Nearest position of ``deg`` degrees."""
        return int(round(float(deg) / self.resolution_deg))


class PanTilt:
    """A FLIR PTU on an open :class:`~sim.hil.transport.Transport`.

    Args:
        transport: the link (serial or TCP).
        timeout_s: deadline of one reply (seconds).
        retries: extra attempts after a timeout, garbled reply or lost link.
        quiet_s: how long the line must stay silent before a retry (drops late replies).
        banner_wait_s: at start, how long to wait for the power-up banner to finish.
        reset_timeout_s: deadline of a reset (the unit seeks both axes' limits).
        initialize: run :meth:`initialize` now (terse, echo off, resolutions, limits, speeds).

    Raises:
        PTUError: the unit does not answer the initialisation.
    """

    def __init__(self, transport: Transport, *, timeout_s: float = 2.0, retries: int = 2,
                 quiet_s: float = 0.15, banner_wait_s: float = 0.3, reset_timeout_s: float = 60.0,
                 initialize: bool = True) -> None:
        if not timeout_s > 0 or not isinstance(retries, int) or retries < 0:
            raise ValueError(f"timeout_s must be > 0 and retries an integer >= 0, got {timeout_s!r}, "
                             f"{retries!r}")
        self.transport = transport
        self.device = transport.name
        self.timeout_s, self.retries, self.quiet_s = float(timeout_s), retries, float(quiet_s)
        self.banner_wait_s, self.reset_timeout_s = float(banner_wait_s), float(reset_timeout_s)
        self.limit_hits: list[str] = []  # "P" / "T", every unsolicited limit message seen
        self.noise: deque[str] = deque(maxlen=200)  # latest lines that were no reply (banner, ...)
        self._buf = b""
        self._owed = 0  # replies still on the way for earlier sends that timed out
        self._terse = False
        self.pan: AxisInfo | None = None
        self.tilt: AxisInfo | None = None
        self._speed = {"P": 1000, "T": 1000}  # positions per second, refreshed at init
        self._target = {"P": 0, "T": 0}
        if initialize:
            self.initialize()

    # ------------------------------------------------------------------ low level
    def _note(self, text: str) -> None:
        for m in re.finditer(r"!([PT])(?! )", text):
            self.limit_hits.append(m.group(1))

    @staticmethod
    def _count_replies(text: str) -> int:
        """Number of complete reply lines (``*...`` or ``! message``) in dropped input ``text``;
        an echoed command in front and glued limit marks (``!P``) are skipped."""
        n = 0
        for line in re.split(r"[\r\n]", text)[:-1]:  # the last piece has no line end yet
            line = re.sub(r"^(?:[A-Z]{1,2}[-+]?\d*\s+)?(?:![PT](?! ))*", "", line.strip())
            n += line.startswith(("*", "! "))
        return n

    def _flush(self) -> int:
        """Drop what already arrived; returns how many replies it held."""
        stale = self._buf + self.transport.discard_input()
        self._buf = b""
        if not stale:
            return 0
        text = stale.decode("ascii", "replace")
        self._note(text)
        return self._count_replies(text)

    def _settle(self, max_s: float = 2.0) -> int:
        """Read and drop input until the line is quiet for ``quiet_s`` (at most ``max_s``);
        returns how many replies it dropped."""
        end = time.monotonic() + max_s
        dropped = self._buf
        while time.monotonic() < end:
            chunk = self.transport.read(self.quiet_s)
            if not chunk:
                break
            dropped += chunk
        self._buf = b""
        text = dropped.decode("ascii", "replace")
        self._note(text)
        return self._count_replies(text + "\n")

    def _drain_owed(self) -> None:
        """Wait (at most ``timeout_s``) for the replies still owed to earlier retried sends and
        drop them, so that none is taken for the reply of the next command."""
        deadline = time.monotonic() + self.timeout_s
        try:
            while self._owed > 0:
                line = self._line(deadline)
                self._note(line)
                self._owed -= self._count_replies(line + "\n")
        except TimeoutError:
            pass  # lost, not late (a dropped byte garbled it): nothing more will come
        self._owed = 0

    def _line(self, deadline: float) -> str:
        while True:
            m = _LINE_END.search(self._buf)
            if m:
                line, self._buf = self._buf[:m.start()], self._buf[m.end():]
                return line.decode("ascii", "replace")
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError
            self._buf += self.transport.read(min(left, 0.25))

    def _reply(self, cmd: str, query: bool, deadline: float) -> str:
        """Read lines until this command's reply; return the text after ``*``."""
        while True:
            line = self._line(deadline).strip()
            if line.startswith(cmd) and not line.startswith(("*", "!")):
                line = line[len(cmd):].strip()  # echo of the command (echo still on)
            while line[:2] in ("!P", "!T"):
                self.limit_hits.append(line[1])
                line = line[2:].lstrip()
            if not line:
                continue
            if line[0] == "*":
                value = line[1:].strip()
                has_number = _NUMBER.search(value) is not None
                if query and not has_number:
                    self.noise.append(line)  # a stray plain ack: not ours
                    continue
                if not query and has_number and self._terse:
                    self.noise.append(line)  # a stray query answer: not ours
                    continue
                return value
            if line[0] == "!":
                raise PTUError(self.device, cmd, f"unit replied {line!r}")
            self.noise.append(line)  # banner, garbage

    def _exchange(self, cmd: str, query: bool = False, timeout_s: float | None = None) -> str:
        """Send ``cmd`` and return its reply, with flush, deadline and bounded retries."""
        if self._owed:
            self._drain_owed()
        last = ""
        unanswered = 0  # sends of this command whose reply has not been seen
        for attempt in range(self.retries + 1):
            try:
                if attempt:
                    unanswered -= self._settle()
                unanswered = max(0, unanswered - self._flush())
                self.transport.write((cmd + " ").encode("ascii"))
                value = self._reply(cmd, query, time.monotonic() + (timeout_s or self.timeout_s))
                self._owed = unanswered  # the reply taken may be a late one of an earlier send
                return value
            except TimeoutError:
                last = f"no reply within {timeout_s or self.timeout_s:g} s"
                unanswered += 1
            except ConnectionError as err:
                last = str(err)
                unanswered = 0  # a new link: replies on the old one are gone
                self._reopen()
        self._owed = unanswered
        raise PTUError(self.device, cmd, f"{last} (after {self.retries + 1} attempts)")

    def _reopen(self) -> None:
        try:
            self.transport.reconnect()
        except ConnectionError:
            return  # the next attempt fails again and counts against the retries
        self._buf = b""
        try:
            self._settle(self.banner_wait_s + self.quiet_s)
            for c in ("FT", "ED"):
                self.transport.write((c + " ").encode("ascii"))
                self._reply(c, False, time.monotonic() + self.timeout_s)
        except (TimeoutError, ConnectionError, PTUError):
            pass  # the command's own retry reports what is still wrong

    def _query_number(self, cmd: str, confirm: bool = False) -> float:
        for _ in range(self.retries + 1):
            text = self._exchange(cmd, query=True)
            nums = _NUMBER.findall(text)
            value = float(nums[-1])
            if not confirm or float(_NUMBER.findall(self._exchange(cmd, query=True))[-1]) == value:
                return value
        raise PTUError(self.device, cmd, "replies disagree (garbled line?)")

    # ------------------------------------------------------------------ setup
    def initialize(self) -> None:
        """Tolerate the banner, set terse mode and echo off, read resolutions, limits, speeds."""
        self._settle(self.banner_wait_s)
        self.set_terse(True)
        self.set_echo(False)
        self.refresh_axes()

    def refresh_axes(self) -> None:
        """Read resolutions (``PR``/``TR``), limits (``PN PX TN TX``) and speeds (``PS``/``TS``)."""
        axes = []
        for a, name in (("P", "pan"), ("T", "tilt")):
            res = self._query_number(f"{a}R", confirm=True)
            if not res > 0:
                raise PTUError(self.device, f"{a}R", f"resolution must be > 0, got {res}")
            lo = int(self._query_number(f"{a}N", confirm=True))
            hi = int(self._query_number(f"{a}X", confirm=True))
            if lo >= hi:
                raise PTUError(self.device, f"{a}N/{a}X", f"limits out of order: {lo} >= {hi}")
            axes.append(AxisInfo(name, res / 3600.0, lo, hi))
            self._speed[a] = max(1, int(abs(self._query_number(f"{a}S"))))
            self._target[a] = int(self._query_number(f"{a}P"))
        self.pan, self.tilt = axes

    def set_terse(self, on: bool = True) -> None:
        """Terse (``FT``) or verbose (``FV``) replies."""
        self._exchange("FT" if on else "FV")
        self._terse = bool(on)

    def set_echo(self, on: bool) -> None:
        """Echo commands back (``EE``) or not (``ED``)."""
        self._exchange("EE" if on else "ED")

    def set_limits_enforced(self, on: bool) -> None:
        """Unit-side limit enforcement on (``LE``, the default) or off (``LD``). This driver
        refuses moves beyond the limits either way."""
        self._exchange("LE" if on else "LD")

    def version(self) -> str:
        """The firmware version string (``V``)."""
        return self._exchange("V", query=True)

    # ------------------------------------------------------------------ motion
    def _axes(self) -> dict[str, AxisInfo]:
        if self.pan is None or self.tilt is None:
            raise PTUError(self.device, "-", "not initialised (call initialize())")
        return {"P": self.pan, "T": self.tilt}

    def position(self) -> tuple[float, float]:
        """Current (pan, tilt) in degrees (``PP``/``TP`` queries, each read twice and compared, so
        a garbled digit cannot pass; call it at rest: :meth:`move_to` waits by default)."""
        ax = self._axes()
        return tuple(self._query_number(f"{a}P", confirm=True) * ax[a].resolution_deg for a in "PT")  # type: ignore[return-value]

    def speed(self) -> tuple[float, float]:
        """Target speeds (pan, tilt) in degrees per second (``PS``/``TS`` queries)."""
        ax = self._axes()
        return tuple(self._query_number(f"{a}S") * ax[a].resolution_deg for a in "PT")  # type: ignore[return-value]

    def set_speed(self, pan_deg_s: float | None = None, tilt_deg_s: float | None = None) -> None:
        """Set the axis speeds in degrees per second (``PS``/``TS``); ``None`` leaves one as is."""
        ax = self._axes()
        for a, v in (("P", pan_deg_s), ("T", tilt_deg_s)):
            if v is None:
                continue
            if not (isinstance(v, int | float) and v > 0):
                raise ValueError(f"{ax[a].name} speed must be > 0 deg/s, got {v!r}")
            pos = max(1, int(round(v / ax[a].resolution_deg)))
            self._exchange(f"{a}S{pos}")
            self._speed[a] = pos

    def _check(self, a: str, pos: int, deg: float) -> None:
        info = self._axes()[a]
        if not info.min_pos <= pos <= info.max_pos:
            lo, hi = info.limits_deg
            raise ValueError(f"PTU {self.device}: {info.name} {deg:g} deg is beyond the unit's "
                             f"limits [{lo:.4f}, {hi:.4f}] deg; not sent")

    def check_target(self, pan_deg: float | None = None, tilt_deg: float | None = None) -> dict[str, int]:
        """Positions ``{"P": n, "T": n}`` of a target in degrees (``None`` = axis not moved).

        Raises:
            TypeError: a non-number. ValueError: a target beyond the unit's reported limits.
        """
        ax = self._axes()
        moves = {}
        for a, v in (("P", pan_deg), ("T", tilt_deg)):
            if v is None:
                continue
            if not isinstance(v, int | float) or isinstance(v, bool) or v != v:
                raise TypeError(f"{ax[a].name} angle must be a number of degrees, got {v!r}")
            moves[a] = ax[a].to_pos(v)
            self._check(a, moves[a], float(v))
        return moves

    def move_to(self, pan_deg: float | None = None, tilt_deg: float | None = None,
                wait: bool = True) -> None:
        """Absolute move (``PP``/``TP``) in degrees; ``wait`` then awaits the end (``A``).

        Raises:
            ValueError: a target beyond the limits the unit reported (nothing is sent).
            PTUError: the unit refused, or a limit was hit during the move.
        """
        self._go(self.check_target(pan_deg, tilt_deg), wait)

    def move_by(self, pan_deg: float = 0.0, tilt_deg: float = 0.0, wait: bool = True) -> None:
        """Relative move in degrees from the current position, checked against the limits.

        Sent as an absolute move (``PP``/``TP``) to the queried position plus the offset, not as
        ``PO``/``TO``: a retried offset whose acknowledgement was lost would move twice.
        """
        pan, tilt = self.position()
        self.move_to(pan + float(pan_deg) if pan_deg else None,
                     tilt + float(tilt_deg) if tilt_deg else None, wait=wait)

    def _go(self, moves: dict[str, int], wait: bool) -> None:
        hits = len(self.limit_hits)
        travel = 0.0
        for a, n in moves.items():
            start = self._target[a]
            self._exchange(f"{a}P{n}")
            self._target[a] = n
            travel = max(travel, abs(self._target[a] - start) / self._speed[a])
        if wait and moves:
            self.await_motion(timeout_s=2.0 * travel + self.timeout_s)
        if len(self.limit_hits) > hits:
            axes = "".join(sorted(set(self.limit_hits[hits:])))
            raise PTUError(self.device, " ".join(f"{a}P{n}" for a, n in moves.items()),
                           f"limit hit on axis {axes} during the move")

    def await_motion(self, timeout_s: float | None = None) -> None:
        """Wait for both axes to stop (``A``), bounded by ``timeout_s`` (default ``timeout_s``)."""
        self._exchange("A", timeout_s=timeout_s)

    def reset(self) -> None:
        """Reset (``R``): the unit seeks its limits (``!T!T!P!P*``); limits are then re-read."""
        self._exchange("R", timeout_s=self.reset_timeout_s)
        self.limit_hits.clear()
        self.refresh_axes()

    def command(self, text: str, query: bool = False) -> str:
        """Send one raw command (for diagnostics); returns the reply text after ``*``."""
        if not re.fullmatch(r"[A-Za-z]{1,2}[-+]?\d*", text or ""):
            raise ValueError(f"command must be letters plus an optional integer, got {text!r}")
        text = text.upper()
        if re.match(r"[PT][PO][-+]?\d", text) or text == "R":
            raise ValueError(f"command {text!r} moves the unit: use move_to/move_by/reset, which "
                             "check the limits")
        return self._exchange(text, query=query)

    def close(self) -> None:
        """Close the link (idempotent)."""
        self.transport.close()

    def __enter__(self) -> PanTilt:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def open_ptu(spec: str, *, timeout_s: float = 2.0, retries: int = 2) -> PanTilt:
    """Connect to the PTU named by ``spec`` (``tcp://HOST:PORT`` or a serial device) and
    initialise it.

    Raises:
        ValueError: a malformed spec. PTUError: no connection or no valid answer.
    """
    try:
        transport = open_transport(spec, connect_timeout_s=timeout_s)
    except ConnectionError as err:
        raise PTUError(spec, "connect", str(err)) from None
    try:
        return PanTilt(transport, timeout_s=timeout_s, retries=retries)
    except BaseException:
        transport.close()
        raise
