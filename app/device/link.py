"""The daemon's end of the UDP link, and the packet impairments the tests fly through.

:class:`Link` is a connected, non-blocking UDP socket to the server: ``send`` never blocks,
``receive`` hands back every datagram waiting (the servo loop drains it each tick and keeps the
newest). A connected UDP socket hears the kernel's "port unreachable": when the server process
dies, the next receive raises ConnectionRefusedError, which the daemon treats as "server gone".

:class:`Impairment` drops, duplicates, reorders and delays packets in both directions, seeded,
so a test can fly through 30 % loss without a network emulator.
"""

from __future__ import annotations

import heapq
import random
import socket
from dataclasses import dataclass, field


def parse_address(text: str, default_port: int) -> tuple[str, int]:
    """``HOST:PORT``, ``HOST`` or ``:PORT`` → (host, port); ValueError naming what is wrong."""
    host, sep, port_text = text.rpartition(":")
    if not sep:
        host, port_text = text, str(default_port)
    host = host.strip("[]") or "127.0.0.1"
    try:
        port = int(port_text)
    except ValueError:
        raise ValueError(f"--server {text!r}: the port must be a number") from None
    if not 1 <= port <= 65535:
        raise ValueError(f"--server {text!r}: the port must be within 1..65535")
    return host, port


@dataclass
class Impairment:
    """What happens to each packet, both ways. drop, duplicate, reorder: probabilities 0..1 (a
    reordered packet is held back ``reorder_s`` s so later ones overtake it); delay_s: s added to
    every packet, jitter_s: s of uniform extra delay; seed: the random stream."""

    drop: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    delay_s: float = 0.0
    jitter_s: float = 0.0
    reorder_s: float = 0.015
    seed: int = 0
    _rng: random.Random = field(init=False, repr=False)
    _queue: list[tuple[float, int, str, bytes]] = field(init=False, repr=False)
    _n: int = field(init=False, default=0, repr=False)

    def __post_init__(self) -> None:
        for name in ("drop", "duplicate", "reorder"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"--{name} must be a probability within 0..1, got {v}")
        for name in ("delay_s", "jitter_s", "reorder_s"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"{name} must be within 0..1 s, got {v}")
        self._rng = random.Random(self.seed)
        self._queue = []

    @property
    def active(self) -> bool:
        return any((self.drop, self.duplicate, self.reorder, self.delay_s, self.jitter_s))

    def push(self, way: str, data: bytes, now: float) -> None:
        """Queue ``data`` going ``way`` ("out" or "in") at ``now`` s (dropped, duplicated, ...)."""
        r = self._rng
        copies = 0 if r.random() < self.drop else (2 if r.random() < self.duplicate else 1)
        for _ in range(copies):
            at = now + self.delay_s + r.random() * self.jitter_s
            if r.random() < self.reorder:
                at += self.reorder_s
            self._n += 1
            heapq.heappush(self._queue, (at, self._n, way, data))

    def due(self, way: str, now: float) -> list[bytes]:
        """The packets going ``way`` whose time has come, in their (impaired) order."""
        out, keep = [], []
        while self._queue and self._queue[0][0] <= now:
            item = heapq.heappop(self._queue)
            (out if item[2] == way else keep).append(item)
        for item in keep:
            heapq.heappush(self._queue, item)
        return [item[3] for item in out]


class Link:
    """A UDP link to the server at ``address`` (host, port), optionally impaired."""

    def __init__(self, address: tuple[str, int], impairment: Impairment | None = None) -> None:
        self.address = address
        family = socket.AF_INET6 if ":" in address[0] else socket.AF_INET
        self.sock = socket.socket(family, socket.SOCK_DGRAM)
        self.sock.setblocking(False)
        try:
            self.sock.connect(address)
        except OSError as e:
            self.sock.close()
            raise OSError(f"cannot reach the server at {address[0]}:{address[1]}: {e}") from e
        self.impairment = impairment if impairment and impairment.active else None
        self.sent = 0  # datagrams handed to the socket (tests count the hellos)

    def send(self, data: bytes, now: float) -> None:
        """Send ``data`` (never blocks; a full buffer drops it, as the network would)."""
        if self.impairment is not None:
            self.impairment.push("out", data, now)
            return
        self._send(data)

    def _send(self, data: bytes) -> None:
        try:
            self.sock.send(data)
            self.sent += 1
        except (BlockingIOError, InterruptedError):
            pass
        except ConnectionRefusedError:
            raise
        except OSError:
            pass

    def receive(self, now: float) -> list[bytes]:
        """Every datagram waiting (oldest first). ConnectionRefusedError when the server's port
        is closed (it died)."""
        got: list[bytes] = []
        while True:
            try:
                data = self.sock.recv(65536)
            except (BlockingIOError, InterruptedError):
                break
            got.append(data)
        imp = self.impairment
        if imp is None:
            return got
        for data in got:
            imp.push("in", data, now)
        for data in imp.due("out", now):
            self._send(data)
        return imp.due("in", now)

    def close(self) -> None:
        self.sock.close()
