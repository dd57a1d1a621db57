"""The app in headless Chromium, as a class sees it: two pages at once (the host and a spectator).

The host's default view frames the painted kite (its share of the picture is measured on the
screenshot); the spectator's role heads its panel and the sky's controls are greyed out; a wind
slider moved in the host's page changes the simulated wind; reeling out with the O key moves the
line-length slider with the line. Screenshots are kept in tests/artifacts/ (and the README's
docs/screenshot.png is refreshed by ``make screenshot``).

Software WebGL on a loaded 2-core machine draws a frame every 0.3–40 s, so every wait here polls a
condition against a generous deadline instead of sleeping a fixed time.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from app.server import App
from app.world import Settings
from tests.e2e.chromium import ARGS, CHROMIUM, SLOW, VIEWPORT
from tests.e2e.chromium import shot as _shot
from tests.e2e.chromium import wait as _wait

pytestmark = [pytest.mark.e2e, pytest.mark.timeout(900), pytest.mark.xdist_group("browser")]

ROOT = Path(__file__).resolve().parents[2]
ARTIFACTS = ROOT / "tests" / "artifacts"
PANEL_LEFT = 930  # px: the control panel's left edge at 1280 px (medium width)
#: Share of the 3-D view (left of the panel) the painted kite must cover in the default view. The
#: old overview showed it as a 6–10 px blob: about 0.01 % of it.
MIN_KITE_SHARE = 0.01
#: Screenshots in a row that agree on the kite's share (to 2 %) show a camera at rest.
SETTLED_SHOTS = 3


@pytest.fixture
def app() -> Iterator[App]:
    a = App(Settings(kite="rectangular"), host="127.0.0.1", port=0).start()
    try:
        yield a
    finally:
        a.stop()


def kite_mask(img: np.ndarray) -> np.ndarray:
    """Pixels of the rising-sun painting (washi cream and red) and its bamboo spars: warm colours
    (red over blue) that neither the blue sky, the green grass nor the white line have. The
    orange hand marker (green far above blue, red saturated) is left out."""
    r, g, b = (img[..., i].astype(int) for i in range(3))
    warm = (r - b > 18) & (r >= g - 6)
    orange = (r > 200) & (g > 100) & (b < 90) & (g - b > 70)
    return warm & ~orange


def test_a_class_sees_the_kite_and_each_page_its_role(app: App) -> None:
    if not Path(CHROMIUM).exists():
        pytest.skip("Debian chromium is not installed (.ci/run installs it)")
    sync_api = pytest.importorskip("playwright.sync_api")
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    app.scene.set_painting(app.panel.painting("rising_sun"), "rising_sun")
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        try:
            host = browser.new_page(viewport=VIEWPORT)
            host.set_default_timeout(SLOW * 1000)  # every locator waits as long as a slow draw
            host.goto(f"http://127.0.0.1:{app.port}", timeout=SLOW * 1000)
            host.wait_for_selector("canvas", timeout=SLOW * 1000)
            assert _wait(lambda: len(app.panel._views) == 1)
            (host_id,) = app.panel._views
            spectator = browser.new_page(viewport=VIEWPORT)
            spectator.set_default_timeout(SLOW * 1000)
            spectator.goto(f"http://127.0.0.1:{app.port}", timeout=SLOW * 1000)
            spectator.wait_for_selector("canvas", timeout=SLOW * 1000)
            assert _wait(lambda: len(app.panel._views) == 2)
            assert app.classroom.controller == host_id

            # The default view: the painted kite covers a fair share of the picture.
            best: dict[str, object] = {"share": 0.0, "img": None}
            shares: list[float] = []

            def framed() -> bool:
                img = _shot(host)
                share = float(kite_mask(img[:, :PANEL_LEFT]).mean())
                if share >= float(best["share"]):  # type: ignore[arg-type]
                    best.update(share=share, img=img)
                shares.append(share)
                # The wait ends on a comfortable framing, or on one the camera has come to rest
                # at: the rig leaves a settled camera still while the kite bobs in its dead zone
                # (app/camera.py), and it settles at 2.7-4.1 % of the view (measured), either
                # side of 3 x MIN_KITE_SHARE, so below it the wait took the same picture again
                # until SLOW ran out. The assertion below reads the best share seen: it passes
                # or fails as before, since the wait stops early only on a share that passes.
                last = shares[-SETTLED_SHOTS:]
                settled = len(last) == SETTLED_SHOTS and max(last) - min(last) <= 0.02 * max(last)
                return share >= 3 * MIN_KITE_SHARE or (share >= MIN_KITE_SHARE and settled)

            _wait(framed, SLOW, every=1.0)
            img = best["img"]
            assert isinstance(img, np.ndarray)
            Image.fromarray(img).save(ARTIFACTS / "browser.png")
            share = float(best["share"])  # type: ignore[arg-type]
            print(f"kite covers {100 * share:.1f} % of the default view")
            assert share >= MIN_KITE_SHARE, f"the kite covers {100 * share:.2f} % of the view"
            assert img[:, :PANEL_LEFT].reshape(-1, 3).std(axis=0).mean() > 10.0

            # The spectator: role first, the sky's controls greyed out.
            # (By the role's own words: a refused click's "Spectating" toast may be up too, and
            # it sits at the bottom.)
            role = spectator.get_by_text("its controls are greyed out", exact=False).first
            role.wait_for(timeout=SLOW * 1000)
            boxes: list[object] = []

            def heads() -> bool:  # it was at the panel's very bottom (a clean-clone run once
                # read it at y = 509 px in a panel still being laid out: it is read until it rests)
                boxes.append(box := role.bounding_box(timeout=SLOW * 1000))
                return box is not None and box["y"] < 250

            top = _wait(heads, 60.0, every=1.0)
            spectator.screenshot(path=str(ARTIFACTS / "browser_spectator.png"), timeout=SLOW * 1000)
            assert top, f"the role line is not at the panel's top: {boxes[-3:]}"
            wind = spectator.locator('[role="slider"][aria-valuemax="15"]').first
            assert _wait(
                lambda: (
                    wind.get_attribute("aria-disabled") == "true"
                    or wind.get_attribute("data-disabled") is not None
                    or wind.locator("xpath=ancestor::*[@data-disabled]").count() > 0
                )
            )
            spectator.screenshot(path=str(ARTIFACTS / "browser_spectator.png"), timeout=SLOW * 1000)

            # The host moves the wind slider to its maximum with the keyboard.
            thumb = host.locator('[role="slider"][aria-valuemax="15"]').first
            thumb.focus()
            thumb.press("End")
            assert _wait(lambda: getattr(app.world.wind, "speed", None) == 15.0)
            # The snapshot is published with the next frame: on a loaded machine, a while later.
            assert _wait(lambda: app.world.snapshot().settings.wind_speed == 15.0)

            # Reeling out (O) moves the host's line slider with the line: it stayed at 30 before.
            line = host.locator('[role="slider"][aria-valuemax="200"]').first
            host.evaluate("document.activeElement && document.activeElement.blur()")
            host.keyboard.press("o")  # a hotkey: not while a widget has the keyboard
            assert _wait(lambda: app.world.kite_settings(0).line_length == 35.0)
            assert _wait(lambda: line.get_attribute("aria-valuenow") == "35")
            host.screenshot(path=str(ARTIFACTS / "browser_wind15.png"), timeout=SLOW * 1000)
        finally:
            browser.close()
    # The README's picture: refreshed on request (`make screenshot`) or when missing, so an
    # ordinary test run leaves the working tree clean.
    keep = ROOT / "docs" / "screenshot.png"
    if os.environ.get("TAKOAGE_UPDATE_SCREENSHOT") == "1" or not keep.exists():
        shutil.copyfile(ARTIFACTS / "browser.png", keep)


def test_the_kite_mask_finds_the_painting_not_the_sky_grass_or_hand() -> None:
    """The measure above, checked on known colours."""
    sky = np.array([[95, 150, 215], [222, 236, 246]])
    grass = np.array([[118, 164, 92], [150, 170, 120]])
    hand = np.array([[255, 150, 0], [240, 140, 20]])
    paper = np.array([[242, 232, 208], [200, 30, 40], [128, 88, 44], [180, 160, 130]])
    img = np.concatenate([sky, grass, hand, paper])[None].astype(np.uint8)
    assert kite_mask(img)[0].tolist() == [False] * 6 + [True] * 4
