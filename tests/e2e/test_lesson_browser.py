"""A lesson in headless Chromium, in Japanese and English: a ja-JP teacher opens a lesson link
(the sky is set, the simple panel speaks Japanese), an en-US pupil's page speaks English and its
link does not change the class's sky, the CSV downloads with its named columns, the keyboard
alone moves the hand and pauses, and the screen-reader text follows the kite.

Software WebGL on a loaded 2-core machine is slow: every wait polls against a generous deadline.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from app.server import App
from app.world import Settings
from tests.e2e.chromium import ARGS, CHROMIUM, SLOW, VIEWPORT, wait

pytestmark = [pytest.mark.e2e, pytest.mark.timeout(900), pytest.mark.xdist_group("browser")]

ROOT = Path(__file__).resolve().parents[2]
ARTIFACTS = ROOT / "tests" / "artifacts"


@pytest.fixture
def app() -> Iterator[App]:
    a = App(Settings(kite="rectangular"), host="127.0.0.1", port=0, device_port=None).start()
    try:
        yield a
    finally:
        a.stop()


def _text(page: object) -> str:
    return str(page.inner_text("body"))  # type: ignore[attr-defined]


def test_a_japanese_lesson_link_and_an_english_pupil(app: App) -> None:
    if not Path(CHROMIUM).exists():
        pytest.skip("Debian chromium is not installed (.ci/run installs it)")
    sync_api = pytest.importorskip("playwright.sync_api")
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        try:
            ja = browser.new_context(viewport=VIEWPORT, locale="ja-JP", accept_downloads=True)
            teacher = ja.new_page()
            teacher.set_default_timeout(SLOW * 1000)
            teacher.goto(
                f"http://127.0.0.1:{app.port}/?kite=diamond&wind=4&line=40&panel=simple",
                timeout=SLOW * 1000,
            )
            teacher.wait_for_selector("canvas", timeout=SLOW * 1000)
            # The link set the sky (the first page controls it) and the panel speaks Japanese.
            assert wait(lambda: app.world.settings.wind_speed == 4.0)
            assert wait(lambda: app.world.snapshot().kites[0].settings.kite == "diamond")
            assert wait(lambda: "あなたの凧" in _text(teacher))
            # simple (the link, read from the page a moment after it loads): the full panel is a
            # click away
            assert wait(lambda: "すべての操作を表示" in _text(teacher))
            assert "Your kite" not in _text(teacher)
            teacher.screenshot(path=str(ARTIFACTS / "lesson_ja_simple.png"))

            en = browser.new_context(viewport=VIEWPORT, locale="en-US")
            pupil = en.new_page()
            pupil.set_default_timeout(SLOW * 1000)
            pupil.goto(f"http://127.0.0.1:{app.port}/?wind=12", timeout=SLOW * 1000)
            pupil.wait_for_selector("canvas", timeout=SLOW * 1000)
            assert wait(lambda: "Your kite" in _text(pupil))
            # Told why in a note (which closes by itself after 6 s: read what was sent, so a
            # page drawing slowly on a loaded machine cannot miss it).
            (pupil_id,) = (c for c in app.panel._views if c != app.classroom.controller)
            notes = lambda: app.panel._views[pupil_id].link_notes  # noqa: E731
            assert wait(lambda: any("only the host may change it" in n for n in notes()))
            assert app.world.settings.wind_speed == 4.0  # a pupil's link leaves the sky alone
            pupil.screenshot(path=str(ARTIFACTS / "lesson_en_pupil.png"))

            # The teacher's data: a CSV with its Japanese headers and units.
            teacher.get_by_text("データを取り出す", exact=True).first.click()  # open its folder
            with teacher.expect_download(timeout=SLOW * 1000) as info:
                teacher.get_by_text("データをダウンロード（CSV）").first.click()
            raw = Path(info.value.path()).read_bytes()
            assert raw.startswith(b"\xef\xbb\xbf")  # the BOM a spreadsheet needs
            rows = list(csv.reader(io.StringIO(raw.decode("utf-8-sig"))))
            head = rows[0]
            assert "時間 (s)" in head and "糸の張力 (N)" in head and "高さ (m)" in head
            assert len(rows) > 2

            # Keyboard only: the arrow keys move the hand, Space pauses.
            teacher.mouse.move(300, 300)  # over the 3-D view, no click
            before = app.world.snapshot().kites[0].hand.copy()
            teacher.keyboard.press("ArrowLeft")
            assert wait(
                lambda: float(np.abs(app.world.snapshot().kites[0].hand - before).max()) > 0.3
            )
            teacher.keyboard.press("Space")
            assert wait(lambda: app.world.paused)
            teacher.keyboard.press("Space")
            assert wait(lambda: not app.world.paused)

            # The screen-reader text says the kite, and changes as it flies.
            live = teacher.locator("#takoage-live")
            assert wait(lambda: "番の凧は高さ" in live.inner_text())
            first = live.inner_text()
            app.world.configure(wind_speed=0.0)  # the kite comes down: its words change
            assert wait(lambda: live.inner_text() != first)
        finally:
            browser.close()
