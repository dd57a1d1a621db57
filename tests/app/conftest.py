"""A running app on a free 127.0.0.1 port, stopped (every thread) after the test."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator

import pytest

from app.server import App
from app.world import Settings


@pytest.fixture
def app() -> Iterator[App]:
    a = App(Settings(), host="127.0.0.1", port=0, fps=30.0).start()
    try:
        yield a
    finally:
        a.stop()


def wait_for(cond: Callable[[], bool], timeout: float = 10.0, poll: float = 0.02) -> bool:
    """Whether ``cond()`` came true within ``timeout`` s, looking every ``poll`` s."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(poll)
    return cond()


def connect_browsers(app: App, n: int = 1, seconds: float = 60.0) -> list[int]:
    """Connect ``n`` headless websocket browsers (app.probe, each reporting a camera) for up to
    ``seconds`` s (they end with the app); returns their client ids in the order they connected,
    once each has its panel."""
    import threading

    from app import probe

    def browse() -> None:
        try:
            probe.watch_sync(f"ws://127.0.0.1:{app.port}", seconds, viewer=True)
        except Exception:  # the app stopped first: the browser's tab closes with it
            pass

    ids: list[int] = []
    for _ in range(n):  # one after another: the first to connect controls the sky
        before = set(app.panel._views)
        threading.Thread(target=browse, daemon=True).start()
        assert wait_for(lambda b=before: len(set(app.panel._views) - b) >= 1, 20.0)
        ids.extend(c for c in app.panel._views if c not in before)
    return ids


def browser_sets(app: App, client_id: int, key: str, value: object) -> None:
    """What viser does when browser ``client_id`` changes widget ``key`` of its panel: the new
    value, then its update callbacks with that browser's id."""
    from viser import GuiEvent

    panel = app.panel._views[client_id]
    handle = panel.h[key]
    handle._impl.value = value
    for cb in list(handle._impl.update_cb):
        cb(GuiEvent(client_id=client_id, client=panel.client, target=handle))
