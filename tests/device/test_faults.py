"""Faults outside the tuned envelope, each checked cheaply (no physics where none is needed)."""

from __future__ import annotations

import socket

from app.device.backends.sim import SimDevice
from app.device.daemon import HELLO_EVERY, Daemon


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
