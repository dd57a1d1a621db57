"""A saved replay plays offline: the page *Save replay (HTML)* makes opens from a file:// address
in headless Chromium with the app's server stopped, asks for nothing but itself (no http, no
websocket), and shows the painted kite moving (two screenshots a second apart differ where the
kite is). The screenshots are kept in tests/artifacts/replay_*.png."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from app.i18n import Words
from app.server import App
from app.world import Settings
from tests.e2e.chromium import SLOW
from tests.e2e.chromium import shot as _shot
from tests.e2e.chromium import wait as _wait
from tests.e2e.test_browser import ARGS, ARTIFACTS, CHROMIUM, kite_mask

pytestmark = [pytest.mark.e2e, pytest.mark.timeout(600), pytest.mark.xdist_group("browser")]

VIEWPORT = {"width": 1000, "height": 700}
RECORD_S = 4.0  # s of flight recorded (a kite launching: it climbs and its tails stream)
MIN_CHANGE = 0.02
"""Share of the kite's pixels (those it covers in either shot) that must change between shots."""
MIN_COLOUR = 30.0
"""Mean saturation of a shot of the drawn scene (see _colour)."""


def _saved_replay(where: Path) -> Path:
    """Fly a painted kite for RECORD_S simulated seconds, save its replay page as the class's
    browsers would, stop the app; the page's path."""
    app = App(Settings(kite="rectangular"), host="127.0.0.1", port=0).start()
    try:
        app.scene.set_painting(app.panel.painting("rising_sun"), "rising_sun")
        end = time.monotonic() + SLOW
        while app.replay.recorder.duration < RECORD_S and time.monotonic() < end:
            time.sleep(0.2)
        assert app.replay.recorder.duration >= RECORD_S
        name, data = app.replay.save(RECORD_S, Words("en"))
    finally:
        app.stop()  # the page must play with no server at all
    path = where / name
    path.write_bytes(data)
    return path


def _colour(img: np.ndarray) -> float:
    """Mean saturation (max − min channel, 0–255) of a shot: about 50 for the sky and grass,
    under 10 for viser's white page fading in."""
    return float((img.max(axis=-1).astype(int) - img.min(axis=-1)).mean())


def test_a_saved_replay_plays_from_a_file_with_no_server(tmp_path: Path) -> None:
    if not Path(CHROMIUM).exists():
        pytest.skip("Debian chromium is not installed (.ci/run installs it)")
    sync_api = pytest.importorskip("playwright.sync_api")
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    path = _saved_replay(tmp_path)
    asked: list[str] = []
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        try:
            page = browser.new_page(viewport=VIEWPORT)
            page.set_default_timeout(SLOW * 1000)
            page.on("request", lambda r: asked.append(r.url))
            page.on("websocket", lambda ws: asked.append(ws.url))
            page.goto(path.as_uri(), timeout=SLOW * 1000)
            page.wait_for_selector("canvas", timeout=SLOW * 1000)
            page.get_by_text(Words("en")("replay.html.title")).first.wait_for()
            # viser's page fades in from white as it starts: a fading page differs everywhere
            # from one shot to the next, so the shots start once the sky and grass show colour.
            assert _wait(lambda: _colour(_shot(page)) >= MIN_COLOUR), "the page stayed blank"
            # Two shots a second apart until the kite shows in both and has moved (software
            # WebGL on a loaded machine may take a while to draw its first frames).
            found: dict[str, object] = {}

            def moved() -> bool:
                a = _shot(page)
                time.sleep(1.0)
                b = _shot(page)
                ka, kb = kite_mask(a[:-60]), kite_mask(b[:-60])  # above the playback bar
                if ka.sum() < 200 or kb.sum() < 200:
                    return False
                where = ka | kb
                diff = np.abs(a[:-60].astype(int) - b[:-60].astype(int)).sum(axis=-1) > 30
                share = float(diff[where].mean())
                found.update(a=a, b=b, share=share)
                return share >= MIN_CHANGE

            ok = _wait(moved, SLOW, every=0.0)
            if "a" in found:
                Image.fromarray(found["a"]).save(ARTIFACTS / "replay_1.png")  # type: ignore[arg-type]
                Image.fromarray(found["b"]).save(ARTIFACTS / "replay_2.png")  # type: ignore[arg-type]
            assert ok, f"the kite did not move on screen: {found.get('share')}"
        finally:
            browser.close()
    others = [u for u in asked if not u.startswith(("file:", "data:", "blob:"))]
    assert others == [], others
