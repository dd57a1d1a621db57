"""A device pairing code cannot be guessed by trying (app.lockout through app.device.hub): wrong
codes from one sender address, or from many, are refused with a growing wait; the right code is
refused during a lock-out and pairs after it; the host is told. The hub's own method runs with the
test's clock (nothing sleeps), and a daemon's hellos over real 127.0.0.1 UDP hear the refusal."""

from __future__ import annotations

import re
import socket
from collections.abc import Iterator

import msgspec
import pytest

from app import lockout
from app.device import protocol
from app.device.hub import DeviceHub
from app.lockout import Alarm

pytestmark = pytest.mark.timeout(120)

HELLO = protocol.Hello(
    1, 1, 0.0, "sim", "x", 3.3, 0.88, 0.5, 0.002, (-1.0, -1.0, -1.0), (1.0, 1.0, 1.0), 1e3
)


class Clock:
    def __init__(self) -> None:
        self.t = 50.0

    def __call__(self) -> float:
        return self.t


def _with(code: str) -> protocol.Hello:
    return msgspec.structs.replace(HELLO, code=code)


def _wrong(hub: DeviceHub, i: int) -> str:
    code = f"{(i * 7919 + 3) % 10**6:06d}"
    return "999999" if code == hub.code(0) else code


@pytest.fixture
def quiet_hub(make_sky) -> Iterator[tuple[DeviceHub, Clock, list[Alarm]]]:
    """A hub (not started: its method is called directly) on the test's clock, and the alarms
    it raised."""
    sky = make_sky()
    clock = Clock()
    h = DeviceHub(sky.world, port=0, clock=clock)
    told: list[Alarm] = []
    h.alarms.append(told.append)
    try:
        yield h, clock, told
    finally:
        h.stop()


def test_a_thousand_wrong_codes_from_one_address_are_refused_and_the_right_one_waits(
    quiet_hub: tuple[DeviceHub, Clock, list[Alarm]],
) -> None:
    hub, clock, told = quiet_hub
    where = "10.1.2.3"
    refusals: list[str] = []
    for i in range(1000):  # any source port: the count is the sender host's
        with pytest.raises((ValueError, PermissionError)) as e:
            hub._pick_kite(_with(_wrong(hub, i)), (where, 40000 + i))
        refusals.append(str(e.value))
        clock.t += 0.05
    wrong = [r for r in refusals if r.startswith("no kite has that pairing code")]
    waits = [r for r in refusals if r.startswith(f"too many wrong pairing codes from {where}")]
    assert len(wrong) == 2 and len(wrong) + len(waits) == 1000
    assert [(a.who, a.tries) for a in told][:3] == [(where, 3), (where, 4), (where, 5)]
    assert [a.wait_s for a in told][:3] == [2.0, 4.0, 8.0]
    # The right code is refused while the lock-out stands, and says for how long.
    with pytest.raises(PermissionError, match=r"try again in \d+ s"):
        hub._pick_kite(_with(hub.code(0)), (where, 5))
    # Another address is not locked out by it.
    assert hub._pick_kite(_with(hub.code(0)), ("10.9.9.9", 5)) == 0
    clock.t += hub.guard.wait(where) + 0.01
    assert hub._pick_kite(_with(hub.code(0)), (where, 5)) == 0


def test_wrong_codes_from_many_addresses_lock_every_sender_out(
    quiet_hub: tuple[DeviceHub, Clock, list[Alarm]],
) -> None:
    hub, clock, told = quiet_hub
    for i in range(1000):
        with pytest.raises((ValueError, PermissionError)):
            hub._pick_kite(_with(_wrong(hub, i)), (f"10.0.{i // 250}.{i % 250}", 5))
        clock.t += 0.01
    assert [(a.who, a.tries) for a in told] == [(None, lockout.OVERALL_TRIES + 1)]
    with pytest.raises(PermissionError, match="no device pairs by code for"):
        hub._pick_kite(_with(hub.code(0)), ("10.200.0.1", 5))
    # A device on this computer needs no code and still pairs with a free kite.
    assert hub._pick_kite(HELLO, ("127.0.0.1", 5)) == 0
    clock.t += hub.guard.wait("10.200.0.1") + 0.01
    assert hub._pick_kite(_with(hub.code(0)), ("10.200.0.1", 5)) == 0


def test_a_daemon_guessing_over_loopback_is_refused_with_the_wait_and_the_host_told(
    make_sky,
) -> None:
    sky = make_sky()
    told: list[Alarm] = []
    sky.hub.alarms.append(told.append)
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.settimeout(5.0)
    try:
        reasons = []
        for code in ("000001", "000002", "000003", sky.hub.code(0)):  # three wrong, the right one
            s.sendto(protocol.encode(_with(code)), ("127.0.0.1", sky.hub.port))
            m = protocol.decode(s.recv(65536))
            assert isinstance(m, protocol.Refuse), m
            reasons.append(m.reason)
    finally:
        s.close()
    assert reasons[:2] == ["no kite has that pairing code (the kite's panel shows it)"] * 2
    assert reasons[2] == "too many wrong pairing codes from 127.0.0.1: try again in 2 s"
    # Even the right code waits now; the host was told who keeps trying.
    assert re.fullmatch(
        r"too many wrong pairing codes from 127\.0\.0\.1: try again in [12] s", reasons[3]
    )
    assert [(a.who, a.tries, a.wait_s) for a in told] == [("127.0.0.1", 3, 2.0)]
    assert sky.hub.devices() == []
