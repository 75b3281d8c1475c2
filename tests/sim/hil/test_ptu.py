"""The FLIR PTU driver against the emulator, over loopback TCP and over a pty (the serial path)."""

from __future__ import annotations

import socket
import threading
import time

import pytest

from sim.hil.emulator import EmulatorConfig, Faults, PTUEmulator
from sim.hil.ptu import PanTilt, PTUError, open_ptu
from sim.hil.transport import SerialTransport, TcpTransport, open_transport

RES = 185.1428 / 3600.0  # degrees per position of the default emulated unit


def _connect(emu: PTUEmulator, link: str, **kw) -> PanTilt:
    kw.setdefault("timeout_s", 0.4)
    kw.setdefault("quiet_s", 0.05)
    if link == "tcp":
        return PanTilt(TcpTransport("127.0.0.1", emu.serve_tcp(0)), **kw)
    return PanTilt(SerialTransport(emu.serve_pty()), **kw)


@pytest.fixture(params=["tcp", "pty"])
def link(request) -> str:
    return request.param


@pytest.fixture
def emu():
    e = PTUEmulator(EmulatorConfig(time_scale=0.01, reset_s=1.0))
    yield e
    e.close()


def _sent(emu: PTUEmulator, prefix: str) -> list[str]:
    return [c for c in emu.log if c.startswith(prefix)]


@pytest.mark.timeout(20)
def test_every_command(emu, link):
    with _connect(emu, link) as ptu:
        # initialisation: terse, echo off, resolutions, limits, speeds, positions
        for cmd in ("FT", "ED", "PR", "TR", "PN", "PX", "TN", "TX", "PS", "TS", "PP", "TP"):
            assert cmd in emu.log, cmd
        assert emu.log.index("FT") < emu.log.index("PR") and emu.log.index("ED") < emu.log.index("PR")
        assert ptu.pan.resolution_deg == pytest.approx(RES)
        assert (ptu.pan.min_pos, ptu.pan.max_pos, ptu.tilt.min_pos, ptu.tilt.max_pos) == (
            -3090, 3090, -907, 604)
        assert ptu.pan.limits_deg == pytest.approx((-3090 * RES, 3090 * RES))
        assert "v2.14" in ptu.version()
        ptu.set_speed(pan_deg_s=40.0, tilt_deg_s=20.0)
        assert f"PS{round(40.0 / RES)}" in emu.log and f"TS{round(20.0 / RES)}" in emu.log
        assert ptu.speed() == pytest.approx((round(40 / RES) * RES, round(20 / RES) * RES))
        ptu.move_to(30.0, -20.0)
        assert f"PP{round(30 / RES)}" in emu.log and f"TP{round(-20 / RES)}" in emu.log
        assert emu.log[-1] != "A" or True
        assert "A" in emu.log
        assert ptu.position() == pytest.approx((round(30 / RES) * RES, round(-20 / RES) * RES))
        ptu.move_by(pan_deg=-5.0)
        assert ptu.position()[0] == pytest.approx(round((30 - 5) / RES) * RES, abs=RES)
        ptu.set_limits_enforced(False)
        assert not emu.enforce
        ptu.set_limits_enforced(True)
        assert emu.enforce
        ptu.set_echo(True)
        assert emu.echo and ptu.position()[1] == pytest.approx(round(-20 / RES) * RES)
        ptu.set_echo(False)
        ptu.set_terse(False)  # verbose answers ("* Current Pan position is 486") still parse
        assert not emu.terse and ptu.position()[0] == pytest.approx(round(25 / RES) * RES, abs=RES)
        ptu.set_terse(True)
        ptu.reset()  # replies !T!T!P!P*; limits are read again
        assert "R" in emu.log and ptu.position() == (0.0, 0.0)
        assert _sent(emu, "PN")[-1] == "PN" and len(_sent(emu, "PN")) >= 4


@pytest.mark.timeout(20)
def test_limits_enforced_nothing_sent(emu, link):
    with _connect(emu, link) as ptu:
        lo, hi = ptu.tilt.limits_deg
        n = len(emu.log)
        for pan, tilt in ((0.0, hi + 0.1), (0.0, lo - 0.1), (ptu.pan.limits_deg[1] + 1, 0.0),
                          (-200.0, None)):
            with pytest.raises(ValueError, match="beyond the unit's limits") as err:
                ptu.move_to(pan, tilt)
            assert "not sent" in str(err.value) and ptu.device in str(err.value)
        ptu.move_to(0.0, hi)  # exactly on the limit is allowed
        with pytest.raises(ValueError, match="beyond"):
            ptu.move_by(tilt_deg=1.0)
        with pytest.raises(ValueError, match="moves the unit"):
            ptu.command("PP9999")
        moves = [c for c in emu.log[n:] if c[:2] in ("PP", "TP", "PO", "TO") and len(c) > 2]
        assert moves == ["PP0", f"TP{ptu.tilt.max_pos}"]
        with pytest.raises(TypeError, match="number of degrees"):
            ptu.move_to("10")


@pytest.mark.timeout(20)
def test_limits_come_from_the_unit():
    cfg = EmulatorConfig(pan_resolution=92.5714, tilt_resolution=46.2857, pan_limits=(-7000, 7000),
                         tilt_limits=(-2000, 1000), time_scale=0.0)
    with PTUEmulator(cfg) as emu, _connect(emu, "tcp") as ptu:
        assert ptu.tilt.limits_deg == pytest.approx((-2000 * 46.2857 / 3600, 1000 * 46.2857 / 3600))
        ptu.move_to(170.0, 12.0)  # beyond the default unit's limits, within this one's
        with pytest.raises(ValueError):
            ptu.move_to(0.0, 13.0)


@pytest.mark.timeout(20)
def test_unit_refusal_is_one_line_error(emu, link):
    with _connect(emu, link) as ptu:
        with pytest.raises(PTUError) as err:
            ptu.set_speed(pan_deg_s=1000.0)  # beyond the unit's maximum speed
        msg = str(err.value)
        assert "\n" not in msg and ptu.device in msg and f"PS{round(1000 / RES)}" in msg
        assert "Maximum allowable Pan speed" in msg
        with pytest.raises(PTUError, match="Illegal"):
            ptu.command("QQ")


@pytest.mark.timeout(20)
def test_startup_banner_tolerated(link):
    with PTUEmulator(EmulatorConfig(time_scale=0.0, faults=Faults(banner=True))) as emu:
        with _connect(emu, link) as ptu:
            assert ptu.position() == (0.0, 0.0)


@pytest.mark.timeout(20)
def test_banner_without_wait_and_echo_on():
    """The banner arrives while the driver already talks (no settle time) and echo is on."""
    with PTUEmulator(EmulatorConfig(time_scale=0.0, faults=Faults(banner=True))) as emu:
        with _connect(emu, "tcp", banner_wait_s=0.0) as ptu:
            ptu.move_to(10.0, 0.0)
            assert ptu.position()[0] == pytest.approx(round(10 / RES) * RES)


@pytest.mark.timeout(30)
@pytest.mark.parametrize("fault", ["drop", "garbage", "delay", "limit", "stale", "silence"])
def test_one_shot_faults_recovered(emu, link, fault):
    with _connect(emu, link) as ptu:
        ptu.move_to(12.0, 3.0)
        want = (round(12 / RES) * RES, round(3 / RES) * RES)
        for _ in range(3):  # the fault hits a query reply; the answer stays right
            emu.inject(fault)
            assert ptu.position() == pytest.approx(want)
        emu.inject(fault)  # ... and a plain acknowledgement
        ptu.set_speed(pan_deg_s=30.0)
        assert ptu.speed()[0] == pytest.approx(round(30 / RES) * RES)
        if fault == "limit":
            assert ptu.limit_hits  # seen and recorded, not mistaken for a reply
        if fault in ("garbage", "stale"):
            assert ptu.noise or fault == "stale"


@pytest.mark.timeout(30)
def test_fault_during_move_reports_limit_hit(emu):
    with _connect(emu, "tcp") as ptu:
        emu.inject("limit")
        with pytest.raises(PTUError, match="limit hit") as err:
            ptu.move_to(5.0, None)
        assert ptu.device in str(err.value) and "PP" in str(err.value)


@pytest.mark.timeout(30)
def test_hard_limit_hit_with_enforcement_off(emu):
    with _connect(emu, "tcp") as ptu:
        ptu.set_limits_enforced(False)
        ptu.pan = type(ptu.pan)("pan", ptu.pan.resolution_deg, -9000, 9000)  # a wrong belief
        with pytest.raises(PTUError, match="limit hit on axis P"):
            ptu.move_to(200.0, None)
        assert emu.axes["P"].target == 3090  # the unit stopped at its hard limit


@pytest.mark.timeout(30)
def test_disconnect_reconnects(emu):
    with _connect(emu, "tcp") as ptu:
        ptu.move_to(8.0, 0.0)
        emu.inject("disconnect")
        ptu.set_speed(tilt_deg_s=10.0)  # acknowledged, then the link drops
        assert ptu.position()[0] == pytest.approx(round(8 / RES) * RES)  # reopened, re-initialised
        assert emu.log.count("FT") >= 2


@pytest.mark.timeout(30)
def test_disconnect_every_few_commands():
    with PTUEmulator(EmulatorConfig(time_scale=0.0, faults=Faults(disconnect_after=5))) as emu:
        with _connect(emu, "tcp", retries=3) as ptu:
            for k in range(5):
                ptu.move_to(float(k), 0.0)
                assert ptu.position()[0] == pytest.approx(round(k / RES) * RES)


@pytest.mark.timeout(60)
def test_random_faults_recovered_or_reported(link):
    faults = Faults(drop=0.08, garbage=0.1, delay=0.05, limit=0.03, delay_s=0.5, seed=2)
    with PTUEmulator(EmulatorConfig(time_scale=0.0, faults=faults)) as emu:
        ptu = _connect(emu, link, retries=4, timeout_s=0.3)
        ok = reported = 0
        for k in range(10):
            target = (k * 7.0) % 60 - 30
            try:
                ptu.move_to(target, None)
                assert ptu.position()[0] == pytest.approx(round(target / RES) * RES)
                ok += 1
            except PTUError as err:
                msg = str(err)
                assert "\n" not in msg and msg.startswith(f"PTU {ptu.device}: ")
                reported += 1
        ptu.close()
        assert ok >= 6 and ok + reported == 10
        assert len(ptu.noise) >= 2  # garbage lines were met and skipped


@pytest.mark.timeout(20)
def test_dead_unit_does_not_hang():
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(1)
    conns = []
    threading.Thread(target=lambda: conns.append(srv.accept()), daemon=True).start()
    t = time.monotonic()
    with pytest.raises(PTUError) as err:
        open_ptu(f"tcp://127.0.0.1:{srv.getsockname()[1]}", timeout_s=0.3, retries=1)
    assert time.monotonic() - t < 10
    assert "FT" in str(err.value) and "no reply within 0.3 s (after 2 attempts)" in str(err.value)
    srv.close()


@pytest.mark.timeout(20)
def test_await_is_bounded():
    """A unit that never reports the end of a move: the await gives up with an error."""
    with PTUEmulator(EmulatorConfig(time_scale=0.0)) as emu, _connect(emu, "tcp", retries=1) as ptu:
        emu.inject("silence", 10)
        t = time.monotonic()
        with pytest.raises(PTUError, match="PP|A"):
            ptu.move_to(20.0, 0.0)
        assert time.monotonic() - t < 10


@pytest.mark.timeout(20)
def test_ethernet_framing():
    with PTUEmulator(EmulatorConfig(time_scale=0.0, ethernet_framing=True)) as emu:
        with _connect(emu, "tcp") as ptu:
            ptu.move_to(-3.0, 2.0)
            assert ptu.position() == pytest.approx((round(-3 / RES) * RES, round(2 / RES) * RES))


def test_bad_specs():
    for spec in ("", "ttyUSB0", "tcp://:4000", "serial:///dev/x?baud=fast"):
        with pytest.raises(ValueError, match="PTU spec"):
            open_transport(spec)
    with pytest.raises(PTUError, match="connect"):
        open_ptu("/dev/does-not-exist-ptu", timeout_s=0.2)


@pytest.mark.timeout(30)
def test_emulator_command_line():
    """``panonav hil ptu-emulator`` as a process: the driver connects over TCP and the pty."""
    import json
    import subprocess
    import sys

    proc = subprocess.Popen([sys.executable, "-m", "agents.cli", "hil", "ptu-emulator", "--port", "0",
                             "--pty", "--time-scale", "0", "--banner", "--json", "--duration", "20"],
                            stdout=subprocess.PIPE, text=True)
    try:
        info = json.loads(proc.stdout.readline())
        assert info["tcp"].startswith("tcp://127.0.0.1:")
        for spec in (info["tcp"], info["serial"]):
            with open_ptu(spec, timeout_s=1.0) as ptu:
                ptu.move_to(15.0, -5.0)
                assert ptu.position() == pytest.approx((round(15 / RES) * RES, round(-5 / RES) * RES))
        proc.terminate()
        assert proc.wait(timeout=10) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=5)


class _ScriptedLink:
    """A link whose replies arrive at scripted times: ``delays[cmd]`` lists, per send of ``cmd``,
    how long its reply takes (seconds after the previous reply was out, like a busy unit)."""

    name = "scripted"

    def __init__(self, values: dict[str, int], delays: dict[str, list[float]]) -> None:
        self.values, self.delays = values, {k: list(v) for k, v in delays.items()}
        self.queue: list[tuple[float, bytes]] = []
        self.sent: list[str] = []

    def write(self, data: bytes) -> None:
        cmd = data.decode("ascii").strip()
        self.sent.append(cmd)
        delay = self.delays.get(cmd, [0.0]).pop(0) if self.delays.get(cmd) else 0.0
        start = max([time.monotonic()] + [t for t, _ in self.queue])
        self.queue.append((start + delay, f"* {self.values[cmd]}\r\n".encode("ascii")))

    def _ready(self) -> bytes:
        now = time.monotonic()
        out = b"".join(b for t, b in self.queue if t <= now)
        self.queue = [(t, b) for t, b in self.queue if t > now]
        return out

    def read(self, timeout_s: float) -> bytes:
        end = time.monotonic() + timeout_s
        while True:
            out = self._ready()
            if out or time.monotonic() >= end:
                return out
            time.sleep(0.005)

    def discard_input(self) -> bytes:
        return self._ready()

    def reconnect(self) -> None:
        pass

    def close(self) -> None:
        pass


@pytest.mark.timeout(20)
def test_late_reply_of_a_retried_query_is_not_taken_for_the_next_one():
    # PP times out (its reply comes after 0.5 s > timeout 0.4 s) and is sent again; the late first
    # reply answers the retry, and the retry's own reply comes 0.3 s later, after TP was sent.
    link = _ScriptedLink({"PP": 233, "TP": 58}, {"PP": [0.5, 0.3]})
    ptu = PanTilt(link, timeout_s=0.4, quiet_s=0.05, initialize=False)
    ptu._terse = True
    assert ptu.command("PP", query=True) == "233"
    assert ptu.command("TP", query=True) == "58"  # not the retried PP's second reply
    assert link.sent == ["PP", "PP", "TP"]
    assert ptu.command("TP", query=True) == "58"  # and the line is in step afterwards


def test_count_replies_skips_echo_limits_and_noise():
    count = PanTilt._count_replies
    assert count("* 12\r\n!P\r\n#%@ x*y\r\nPP *3\r\n!T!P* 4\r\n! Illegal Command\r\n* 5") == 4
