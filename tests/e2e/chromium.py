"""What the browser tests share: Debian's Chromium with software WebGL, a page's waits and its
screenshots. Software WebGL on a loaded 2-core machine draws a frame every 0.3–40 s, so a wait
polls a condition against a generous deadline instead of sleeping a fixed time."""

from __future__ import annotations

import io
import time
from collections.abc import Callable

import numpy as np
from PIL import Image

CHROMIUM = "/usr/bin/chromium"
ARGS = [
    "--no-sandbox",
    "--use-gl=angle",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
]
VIEWPORT = {"width": 1280, "height": 800}
SLOW = 240.0
"""s a loaded machine may take to load a page or draw a frame."""


def wait(cond: Callable[[], bool], timeout: float = SLOW, every: float = 0.25) -> bool:
    """Whether ``cond()`` came true within ``timeout`` s, looking every ``every`` s."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(every)
    return cond()


def shot(page: object) -> np.ndarray:
    """A screenshot of ``page`` (a Playwright page) as (H, W, 3) uint8 RGB."""
    raw = page.screenshot(timeout=SLOW * 1000)  # type: ignore[attr-defined]
    return np.asarray(Image.open(io.BytesIO(raw)).convert("RGB"))
