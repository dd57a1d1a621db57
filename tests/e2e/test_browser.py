"""The app in headless Chromium: the page loads, the WebGL canvas shows the painted kite, a wind
slider moved in the browser changes the simulated wind; a screenshot is kept for the README."""

from __future__ import annotations

import io
import os
import shutil
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from app.server import App
from app.world import Settings

pytestmark = [pytest.mark.e2e, pytest.mark.timeout(400)]

ROOT = Path(__file__).resolve().parents[2]
ARTIFACTS = ROOT / "tests" / "artifacts"
CHROMIUM = "/usr/bin/chromium"
ARGS = [
    "--no-sandbox",
    "--use-gl=angle",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
]


@pytest.fixture
def app() -> Iterator[App]:
    a = App(Settings(kite="rectangular"), host="127.0.0.1", port=0).start()
    try:
        yield a
    finally:
        a.stop()


def _wait(cond, timeout: float = 20.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.1)
    return cond()


def _red_fraction(img: np.ndarray) -> float:
    r, g, b = (img[..., i].astype(int) for i in range(3))
    # Red to pink (lit and fogged), not the orange hand (whose green is far above its blue).
    return float(((r - g > 50) & (r - b > 50) & (abs(g - b) < 40)).mean())


def test_page_shows_the_kite_and_the_wind_slider_works(app: App) -> None:
    if not Path(CHROMIUM).exists():
        pytest.skip("Debian chromium is not installed (.ci/run installs it)")
    sync_api = pytest.importorskip("playwright.sync_api")
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    names = app.panel.handles["painting"]
    design = "rising_sun" if "rising_sun" in names.options else names.options[0]
    names.value = design
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        try:
            page = browser.new_page(viewport={"width": 1200, "height": 800})
            page.goto(f"http://127.0.0.1:{app.port}", timeout=60_000)
            page.wait_for_selector("canvas", timeout=60_000)
            assert _wait(lambda: len(app.panel._views) == 1)
            # An empty canvas for comparison, before the scene has been drawn much.
            view = next(iter(app.panel._views.values()))
            view["camera_handle"].value = "Follow kite"  # this browser's own camera preset
            time.sleep(5.0)
            shot = np.asarray(
                Image.open(io.BytesIO(page.screenshot(timeout=120_000))).convert("RGB")
            )
            Image.fromarray(shot).save(ARTIFACTS / "browser.png")
            scene = shot[100:760, 320:850]  # left of the panel, below the notification
            assert scene.reshape(-1, 3).std(axis=0).mean() > 10.0  # an empty canvas has ~0
            # The sky and the grass have none of the painting's red; a 0.5 m kite 4 m away covers
            # about 1 % of this region, its red disc a fraction of that.
            assert _red_fraction(scene) > 3e-4, "the painting's red is not on screen"

            # Move the wind-speed slider to its maximum with the keyboard, in the browser.
            thumb = page.locator('[role="slider"][aria-valuemax="15"]').first
            thumb.focus()
            thumb.press("End")
            assert _wait(lambda: getattr(app.world.wind, "speed", None) == 15.0)
            assert app.world.snapshot().settings.wind_speed == 15.0
            time.sleep(1.0)
            page.screenshot(path=str(ARTIFACTS / "browser_wind15.png"), timeout=120_000)
        finally:
            browser.close()
    # The README's picture: refreshed on request (`make screenshot`) or when missing, so an
    # ordinary test run leaves the working tree clean.
    keep = ROOT / "docs" / "screenshot.png"
    if os.environ.get("TAKOAGE_UPDATE_SCREENSHOT") == "1" or not keep.exists():
        shutil.copyfile(ARTIFACTS / "browser.png", keep)


def test_two_kites_are_drawn(app: App) -> None:
    """A second kite launched beside the first: both sails, strings and hand markers are drawn
    (tests/artifacts/browser_two_kites.png)."""
    if not Path(CHROMIUM).exists():
        pytest.skip("Debian chromium is not installed (.ci/run installs it)")
    sync_api = pytest.importorskip("playwright.sync_api")
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    names = app.panel.handles["painting"]
    names.value = "rising_sun" if "rising_sun" in names.options else names.options[0]
    index = app.world.add_kite("diamond", line_length=25.0, design="koi")
    assert index == 1
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        try:
            page = browser.new_page(viewport={"width": 1200, "height": 800})
            page.goto(f"http://127.0.0.1:{app.port}", timeout=60_000)
            page.wait_for_selector("canvas", timeout=60_000)
            assert _wait(lambda: len(app.panel._views) == 1)
            assert _wait(lambda: sorted(app.scene.kites) == [0, 1])
            view = next(iter(app.panel._views.values()))
            time.sleep(4.0)  # let both kites climb
            view["camera_handle"].value = "All kites"
            time.sleep(4.0)
            shot = np.asarray(
                Image.open(io.BytesIO(page.screenshot(timeout=120_000))).convert("RGB")
            )
            Image.fromarray(shot).save(ARTIFACTS / "browser_two_kites.png")
            snap = app.world.snapshot()
            assert len(snap.kites) == 2
            for k in snap.kites:
                assert k.pos[2] > 3.0 and np.all(np.isfinite(k.pos)), k.outcome
            scene = shot[60:780, 0:900]
            assert scene.reshape(-1, 3).std(axis=0).mean() > 10.0
            assert _red_fraction(scene) > 1e-4, "the first kite's red sun is not on screen"
        finally:
            browser.close()
