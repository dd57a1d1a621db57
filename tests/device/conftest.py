"""A running world with a device hub on a free 127.0.0.1 UDP port, and daemons flying into it."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import pytest

from app.device.backends.sim import SimDevice
from app.device.daemon import Daemon
from app.device.hub import DeviceHub
from app.world import Settings, World
from tests.app.conftest import wait_for as app_wait_for


@dataclass
class Sky:
    world: World
    hub: DeviceHub
    events: list[tuple[float, str, str]] = field(default_factory=list)

    def event(self, kind: str, message: str) -> None:
        self.events.append((time.monotonic(), kind, message))

    def fly(self, device: SimDevice, seconds: float, **options) -> tuple[Daemon, threading.Thread]:
        """A daemon for ``device`` flying for ``seconds`` s in a thread (started)."""
        d = Daemon(device, server=("127.0.0.1", self.hub.port), trace=True, **options)
        th = threading.Thread(target=d.run, args=(seconds,), daemon=True)
        th.start()
        return d, th


def wait_for(cond: Callable[[], bool], timeout: float = 10.0) -> bool:
    """tests.app.conftest.wait_for, looking every 5 ms: these tests time faults in ms."""
    return app_wait_for(cond, timeout, poll=0.005)


@pytest.fixture
def make_sky() -> Iterator[Callable[..., Sky]]:
    made: list[Sky] = []

    def make(**settings) -> Sky:
        w = World(Settings(**settings))
        w.run_blocks(1)  # compile (or load the cache) before anything times
        sky = Sky(w, None)  # type: ignore[arg-type]
        sky.hub = DeviceHub(w, port=0, on_event=sky.event)
        w.start()
        sky.hub.start()
        made.append(sky)
        return sky

    yield make
    for sky in made:
        sky.hub.stop()
        sky.world.stop()
