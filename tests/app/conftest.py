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


def wait_for(cond: Callable[[], bool], timeout: float = 10.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.02)
    return cond()
