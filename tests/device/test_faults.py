"""Faults outside the tuned envelope, each checked cheaply (no physics where none is needed)."""

from __future__ import annotations

import socket
from types import SimpleNamespace

import numpy as np
import pytest

from app.device import protocol
from app.device.backends.sim import SimDevice
from app.device.daemon import HELLO_EVERY, Daemon
from app.device.hub import DeviceHub, DeviceSource


def _closed_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_a_daemon_with_no_server_says_hello_every_half_second_not_every_tick() -> None:
    """Each hello to a closed port comes back as "port unreachable"; that must not bring the
    next hello forward (it did: a hello every 1 ms tick while the server was down)."""
    d = Daemon(SimDevice("hold"), server=("127.0.0.1", _closed_udp_port()))
    d.open()
    try:
        for i in range(1000):  # 1 s of ticks on the daemon's own clock
            out = d.tick(i * 1e-3)
            assert not out.force.any()
    finally:
        d.close()
    assert d.link is not None
    assert d.link.sent <= 1.0 / HELLO_EVERY + 1, f"{d.link.sent} hellos in 1 s"


class _PausedWorld:
    """What the hub asks of a world that is paused with its physics thread running."""

    paused = True
    alive = True


def test_a_paused_world_still_gets_its_device_commands() -> None:
    """Paused, no block refreshes the line model, yet the physics is alive: the hub keeps
    serving the frozen model (the line held still) rather than failing on each state (it
    called ``world.alive``, a property, and counted every state as malformed)."""
    hub = DeviceHub(_PausedWorld(), port=0)
    try:
        hello = protocol.Hello(
            1, 1, 0.0, "sim", "x", 3.3, 0.88, 0.5, 0.002, (-1.0, -1.0, -1.0), (1.0, 1.0, 1.0), 1e3
        )
        dev = DeviceSource(hub, 7, hello, ("127.0.0.1", 9))
        dev.kite = 0
        z = (0.0, 0.0, 0.0)
        dev.model = ((0.0, 0.0, -100.0), z, z, 0.1, 90.0, 1.0, 0.0, np.zeros(3))
        dev.model_at = hub.clock() - 10.0  # made long ago: the pause began 10 s back
        dev.state = protocol.State(1, 7, 1, 0.0, z, z, 0, 0.0, z, 0, "", 0.0, 1e3)
        hub.send_cmd(dev)
        assert [seq for seq, _ in dev.sent] == [1]
    finally:
        hub.sock.close()


class _OneKiteWorld:
    def snapshot(self) -> SimpleNamespace:
        return SimpleNamespace(kites=[SimpleNamespace(id=4)])


@pytest.mark.parametrize("kite", [1, -1])
def test_settings_for_a_kite_that_is_not_there_say_so(kite: int) -> None:
    """The panel shows the error's words: they name the kite (it said "tuple index out of
    range"), and −1 is not quietly the last kite."""
    hub = DeviceHub(_OneKiteWorld(), port=0)
    try:
        with pytest.raises(IndexError, match=f"no kite {kite} .the sky has 1"):
            hub.set_prefs(kite, scale=2.0)
        with pytest.raises(IndexError, match="no kite"):
            hub.code(kite)
        hub.set_prefs(0, scale=2.0, force_cap=0.0)  # a kite that is there takes them
        assert hub.prefs_for(4).scale == 2.0 and hub.prefs_for(4).force_cap == 0.0
    finally:
        hub.sock.close()


def test_a_second_server_takes_a_free_device_port_when_the_first_has_it() -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as first:
        first.bind(("127.0.0.1", 0))
        taken = int(first.getsockname()[1])
        with pytest.raises(OSError, match="--device-port"):
            DeviceHub(_OneKiteWorld(), port=taken)
        hub = DeviceHub(_OneKiteWorld(), port=taken, or_any=True)
        try:
            assert hub.port not in (0, taken)
        finally:
            hub.sock.close()
