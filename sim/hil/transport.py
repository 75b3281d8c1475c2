"""Byte transports for the PTU driver: a serial port (pyserial) and a TCP socket.

Both give the driver the same four operations, every one of them bounded in time:

- ``write(data)``: send bytes (a write that cannot finish within the timeout raises);
- ``read(timeout_s)``: the bytes that arrive within ``timeout_s`` (``b""`` if none);
  ``ConnectionError`` when the peer closed the connection;
- ``discard_input()``: drop (and return) whatever already arrived, without waiting;
- ``reconnect()``: close and open again (a TCP unit that dropped the link, a USB adapter that
  re-enumerated under the same name).

Device specs (:func:`open_transport`): ``tcp://HOST:PORT`` (Ethernet models listen on port 4000),
``serial:///dev/ttyUSB0`` or a bare device path such as ``/dev/ttyUSB0`` (9600 baud 8N1 by
default; ``?baud=19200`` picks another rate).
"""

from __future__ import annotations

import select
import socket
import time
from typing import Protocol
from urllib.parse import parse_qs, urlsplit

__all__ = ["Transport", "SerialTransport", "TcpTransport", "open_transport", "DEFAULT_BAUD",
           "DEFAULT_TCP_PORT"]

DEFAULT_BAUD = 9600
DEFAULT_TCP_PORT = 4000


class Transport(Protocol):
    """What the driver needs from a link to the unit (see the module docstring)."""

    name: str

    def write(self, data: bytes) -> None: ...

    def read(self, timeout_s: float) -> bytes: ...

    def discard_input(self) -> bytes: ...

    def reconnect(self) -> None: ...

    def close(self) -> None: ...


class TcpTransport:
    """A TCP connection to ``host:port`` (Ethernet PTU models: port 4000).

    Args:
        host, port: the unit's address.
        connect_timeout_s: bound on connecting (and on each write).
    """

    def __init__(self, host: str, port: int, connect_timeout_s: float = 3.0) -> None:
        if not isinstance(port, int) or not 0 < port < 65536:
            raise ValueError(f"port must be an integer in 1..65535, got {port!r}")
        self.host, self.port = host, port
        self.connect_timeout_s = float(connect_timeout_s)
        self.name = f"tcp://{host}:{port}"
        self._sock: socket.socket | None = None
        self._open()

    def _open(self) -> None:
        try:
            self._sock = socket.create_connection((self.host, self.port), self.connect_timeout_s)
        except OSError as err:
            self._sock = None
            raise ConnectionError(f"cannot connect to {self.name}: {err}") from None
        self._sock.settimeout(self.connect_timeout_s)
        self._sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)

    def _live(self) -> socket.socket:
        if self._sock is None:
            raise ConnectionError(f"{self.name}: not connected")
        return self._sock

    def write(self, data: bytes) -> None:
        try:
            self._live().sendall(data)
        except OSError as err:
            raise ConnectionError(f"{self.name}: write failed: {err}") from None

    def read(self, timeout_s: float) -> bytes:
        sock = self._live()
        try:
            ready, _, _ = select.select([sock], [], [], max(0.0, timeout_s))
            if not ready:
                return b""
            data = sock.recv(4096)
        except OSError as err:
            raise ConnectionError(f"{self.name}: read failed: {err}") from None
        if not data:
            raise ConnectionError(f"{self.name}: connection closed by the unit")
        return data

    def discard_input(self) -> bytes:
        out = b""
        while True:
            chunk = self.read(0.0)
            if not chunk:
                return out
            out += chunk

    def reconnect(self) -> None:
        self.close()
        self._open()

    def close(self) -> None:
        if self._sock is not None:
            try:
                self._sock.close()
            finally:
                self._sock = None


class SerialTransport:
    """A serial port through pyserial (default 9600 baud, 8 data bits, no parity, 1 stop bit).

    Args:
        port: device path (``/dev/ttyUSB0``, a pty's slave path, ...).
        baud: baud rate.
        write_timeout_s: bound on each write.
    """

    def __init__(self, port: str, baud: int = DEFAULT_BAUD, write_timeout_s: float = 3.0) -> None:
        if not isinstance(baud, int) or baud <= 0:
            raise ValueError(f"baud must be a positive integer, got {baud!r}")
        self.port, self.baud, self.write_timeout_s = port, baud, float(write_timeout_s)
        self.name = f"serial://{port}"
        self._ser = None
        self._open()

    def _open(self) -> None:
        import serial

        try:
            self._ser = serial.Serial(self.port, baudrate=self.baud, bytesize=serial.EIGHTBITS,
                                      parity=serial.PARITY_NONE, stopbits=serial.STOPBITS_ONE,
                                      timeout=0, write_timeout=self.write_timeout_s)
        except (serial.SerialException, OSError) as err:
            self._ser = None
            hint = " (is the user in the dialout group?)" if "ermission" in str(err) else ""
            raise ConnectionError(f"cannot open {self.name}: {err}{hint}") from None

    def _live(self):
        if self._ser is None:
            raise ConnectionError(f"{self.name}: not open")
        return self._ser

    def write(self, data: bytes) -> None:
        import serial

        try:
            self._live().write(data)
        except (serial.SerialException, OSError) as err:
            raise ConnectionError(f"{self.name}: write failed: {err}") from None

    def read(self, timeout_s: float) -> bytes:
        import serial

        ser = self._live()
        try:
            ser.timeout = max(0.0, timeout_s)
            first = ser.read(1)
            if not first:
                return b""
            ser.timeout = 0
            return first + ser.read(ser.in_waiting or 0)
        except (serial.SerialException, OSError) as err:
            raise ConnectionError(f"{self.name}: read failed: {err}") from None

    def discard_input(self) -> bytes:
        out = b""
        deadline = time.monotonic() + 1.0  # a unit that streams garbage cannot hold us here
        while time.monotonic() < deadline:
            chunk = self.read(0.0)
            if not chunk:
                break
            out += chunk
        return out

    def reconnect(self) -> None:
        self.close()
        self._open()

    def close(self) -> None:
        if self._ser is not None:
            try:
                self._ser.close()
            finally:
                self._ser = None


def open_transport(spec: str, connect_timeout_s: float = 3.0) -> Transport:
    """Open the link named by ``spec`` (``tcp://HOST:PORT``, ``serial:///dev/X[?baud=N]`` or a
    device path).

    Raises:
        ValueError: a malformed spec. ConnectionError: the link cannot be opened.
    """
    if not isinstance(spec, str) or not spec:
        raise ValueError(f"PTU spec must be 'tcp://HOST:PORT' or a serial device path, got {spec!r}")
    if spec.startswith("tcp://"):
        u = urlsplit(spec)
        try:
            port = u.port or DEFAULT_TCP_PORT
        except ValueError:
            raise ValueError(f"PTU spec {spec!r}: bad port; expected tcp://HOST:PORT") from None
        if not u.hostname:
            raise ValueError(f"PTU spec {spec!r}: no host; expected tcp://HOST:PORT")
        return TcpTransport(u.hostname, port, connect_timeout_s)
    path, baud = spec, DEFAULT_BAUD
    if spec.startswith("serial://"):
        u = urlsplit(spec)
        path = u.path
        q = parse_qs(u.query)
        if "baud" in q:
            try:
                baud = int(q["baud"][0])
            except ValueError:
                raise ValueError(f"PTU spec {spec!r}: baud must be an integer") from None
    if not path.startswith("/"):
        raise ValueError(f"PTU spec {spec!r}: expected 'tcp://HOST:PORT', 'serial:///dev/...' or an "
                         "absolute device path such as /dev/ttyUSB0")
    return SerialTransport(path, baud, connect_timeout_s)
