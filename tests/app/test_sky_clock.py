"""The sky's clock as a teacher reads it: a new kite type or terrain keeps it running; what does
restart it (Reset) is said to every browser in its language; paused, the read-out shows the
8 ms a single step advances."""

from __future__ import annotations

import time
from types import SimpleNamespace

import pytest

from app.gui import format as fmt
from app.i18n import Words
from app.server import App
from app.world import Settings, World
from tests.app.conftest import browser_sets, connect_browsers, wait_for

pytestmark = pytest.mark.timeout(120)


def test_a_new_kite_type_or_terrain_keeps_the_clock_and_a_reset_restarts_it() -> None:
    world = World(Settings())
    world.run_blocks(125)  # 1 s
    t = world.snapshot().t
    world.configure(kite="yakko")
    world.run_blocks(1)
    snap = world.snapshot()
    assert snap.kites[0].kite.name == "yakko" and snap.kites[0].flight == "launching"
    assert snap.t > t  # the new kite went up in the same sky: its clock ran on
    world.configure(terrain="hill")
    world.run_blocks(1)
    assert world.snapshot().t > snap.t
    world.reset()
    world.run_blocks(1)
    assert world.snapshot().t < 0.05  # Reset every kite: the clock starts again


def test_a_reset_is_told_to_every_browser_in_its_language(app: App) -> None:
    host, pupil = connect_browsers(app, 2)
    ph, pp = app.panel._views[host], app.panel._views[pupil]
    pp.set_language("ja")
    notes: dict[int, list[str]] = {host: [], pupil: []}
    for cid, panel in ((host, ph), (pupil, pp)):
        panel.client.add_notification = lambda title, body, cid=cid, **kw: notes[cid].append(title)
    assert wait_for(lambda: app.world.snapshot().t > 0.5)
    browser_sets(app, host, "kite", ph.t.name("kites", "yakko"))  # a new type: no restart
    assert wait_for(lambda: app.world.snapshot().kites[0].kite.name == "yakko")
    t = app.world.snapshot().t
    assert wait_for(lambda: app.world.snapshot().t > t + 0.3)
    said = ("The clock starts again", Words("ja")("panel.teacher.clock"))
    assert not {*notes[host], *notes[pupil]} & set(said)
    browser_sets(app, host, "reset", None)
    assert wait_for(lambda: said[0] in notes[host] and said[1] in notes[pupil])
    assert said[1] not in notes[host] and said[0] not in notes[pupil]


def _snap(t: float, paused: bool) -> SimpleNamespace:
    s = SimpleNamespace(wind_speed=5.0, wind_dir_deg=0.0, wind_model="uniform")
    return SimpleNamespace(settings=s, paused=paused, t=t, physics_rate=1.0, steps_per_s=1000.0)


def test_paused_the_time_reads_to_the_millisecond() -> None:
    assert "| simulated time | 1.6 s |" in fmt.sky_table(_snap(1.608, False), 30.0, None)
    assert "| simulated time | 1.608 s |" in fmt.sky_table(_snap(1.608, True), 30.0, None)
    assert "1.616 秒" in fmt.sky_table(_snap(1.616, True), 30.0, None, Words("ja"))


def test_a_single_step_shows_in_the_read_out(app: App) -> None:
    (cid,) = connect_browsers(app)
    panel = app.panel._views[cid]
    browser_sets(app, cid, "pause", True)
    assert wait_for(lambda: app.world.snapshot().paused)

    def still() -> bool:  # the block running as the pause came has been published
        t = app.world.snapshot().t
        time.sleep(0.1)
        return app.world.snapshot().t == t

    assert wait_for(still)
    t0 = app.world.snapshot().t
    browser_sets(app, cid, "step", None)
    assert wait_for(lambda: app.world.snapshot().t > t0)
    t1 = app.world.snapshot().t
    assert t1 - t0 == pytest.approx(0.008)
    assert wait_for(lambda: f"{t1:.3f} s" in panel.h["sky"].content, 5.0)
