"""Without a mouse, without sight (app.gui.access): keys move the hand, a screen reader is told
how the kite flies (in the browser's language, on change and every few seconds), and a tone
follows the line's pull."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from app.gui import access
from app.i18n import Words
from app.server import App
from tests.app.conftest import connect_browsers, wait_for


def _view(state: str = "flying", z: float = 25.0, tension: float = 5.0) -> SimpleNamespace:
    return SimpleNamespace(index=0, flight=state, pos=np.array([0.0, 0.0, z]), tension=tension)


def test_the_tone_rises_with_the_pull_and_stays_audible() -> None:
    hz = [access.tone_hz(t) for t in (0.0, 1.0, 5.0, 20.0, 50.0, 1e6)]
    assert hz == sorted(hz) and hz[0] == 220.0 and 500 < hz[2] < 600
    assert hz[-1] == access.tone_hz(100.0) < 2300.0  # clamped: no shriek from a wild number
    assert access.tone_hz(-3.0) == 220.0


def test_the_description_says_height_pull_and_state_in_each_language() -> None:
    en = access.describe(_view(), Words("en"))
    assert en == "Kite 0 is 25 m up, the line pulls 5.0 N, flying steadily."
    ja = access.describe(_view("crashed", z=-0.2), Words("ja"))
    assert "0番の凧は高さ 0 m" in ja and "地面に落ちています" in ja


class _Panel:
    def __init__(self) -> None:
        self.t = Words("en")
        self.sent: list[str] = []

    def run_js(self, source: str) -> None:
        self.sent.append(source)


def test_the_reader_is_told_on_change_and_every_few_seconds_not_every_frame() -> None:
    p = _Panel()
    n = access.Narrator(p)  # type: ignore[arg-type]
    for i in range(100):  # 100 frames in 3.3 s of steady flight: said once
        n.frame(_view(z=25.0 + 0.001 * i), now=i / 30.0)
    assert len(p.sent) == 1 and "__takoageSay" in p.sent[0]
    n.frame(_view("crashed", z=0.0), now=3.4)  # a new state is said at once
    assert len(p.sent) == 2 and "on the ground" in p.sent[1]
    n.frame(_view("crashed", z=0.0), now=3.5)
    n.frame(_view("crashed", z=0.0), now=9.0)  # same words after 5 s: not said again
    assert len(p.sent) == 2
    n.set_tone(True)
    n.frame(_view(tension=8.0), now=10.0)
    assert any("__takoageTone(" + f"{access.tone_hz(8.0):.1f}" in s for s in p.sent)
    n.set_tone(False)
    assert p.sent[-1].endswith("__takoageTone(0);")


def test_arrow_keys_move_the_hand_across_and_back(app: App) -> None:
    (cid,) = connect_browsers(app, 1, seconds=30.0)
    world = app.world
    before = world.snapshot().kites[0].hand.copy()
    access._move_hand(app.panel, cid, access.HAND_STEP, 0.0)
    assert wait_for(lambda: not np.allclose(world.snapshot().kites[0].hand, before), 10.0)
    after = world.snapshot().kites[0].hand
    a = math.radians(world.snapshot().settings.wind_dir_deg)
    side = np.array([-math.sin(a), math.cos(a), 0.0])
    assert abs(float((after - before) @ side) - access.HAND_STEP) < 1e-6
    access._move_hand(app.panel, cid, 0.0, access.HAND_STEP)  # walk back: upwind
    assert wait_for(
        lambda: (
            float((world.snapshot().kites[0].hand - after) @ [math.cos(a), math.sin(a), 0]) < -0.4
        ),
        10.0,
    )


def test_the_page_has_the_live_region_and_the_tone() -> None:
    from app.gui import panel

    script = panel.page_script()
    assert 'aria-live", "polite"' in script and "__takoageTone" in script
    assert "ACCESS_PART" not in script
