"""The server on a free port: start, a websocket client receives scene updates, GUI changes reach
the physics, everything stops."""

from __future__ import annotations

import socket
import threading

import numpy as np
import pytest

from app import probe
from app.gui import Classroom
from app.server import App
from tests.app.conftest import browser_sets, connect_browsers, wait_for

pytestmark = pytest.mark.timeout(120)


def test_client_receives_streamed_frames(app: App) -> None:
    stats = probe.watch_sync(f"ws://127.0.0.1:{app.port}", 3.0)
    assert stats.types.get("GlbMessage", 0) >= 1  # the painted kite
    assert stats.types.get("LineSegmentsMessage", 0) >= 2  # string and tails
    assert stats.fps > 15.0, stats
    assert stats.bytes_per_s < 200 * 1024  # the per-client budget for one kite
    assert stats.last_kite_position is not None
    snap = app.world.snapshot()
    assert np.linalg.norm(np.array(stats.last_kite_position) - snap.kite_pos) < 5.0
    assert snap.physics_rate == pytest.approx(1.0, abs=0.25)


def test_gui_changes_reach_the_physics(app: App) -> None:
    (cid,) = connect_browsers(app)  # the first browser controls the sky and flies kite 0
    browser_sets(app, cid, "wind_speed", 9.5)
    assert wait_for(lambda: getattr(app.world.wind, "speed", None) == 9.5)
    assert wait_for(lambda: app.world.snapshot().settings.wind_speed == 9.5)

    browser_sets(app, cid, "beta_f", 1.7)
    assert wait_for(lambda: app.world.inputs.beta_f[0] == 1.7)
    assert wait_for(lambda: app.world.snapshot().settings.beta_f == 1.7)
    snap = app.world.snapshot()
    np.testing.assert_allclose(
        snap.feedback, 1.7 * app.world.state.hand_force[0], rtol=0.2, atol=0.5
    )

    browser_sets(app, cid, "kite", "yakko")
    assert wait_for(lambda: app.world.snapshot().kite.name == "yakko")
    assert wait_for(lambda: app.scene.kite.name == "yakko")

    browser_sets(app, cid, "line_length", 40.0)
    assert wait_for(lambda: app.world.snapshot().line_length > 31.0)


def test_bad_values_are_refused_with_a_message_not_a_crash(app: App) -> None:
    with pytest.raises(ValueError):
        app.world.configure(wind_speed=float("nan"))
    with pytest.raises(ValueError):
        app.world.configure(kite="no-such-kite")
    with pytest.raises(ValueError):
        app.world.set_hand((np.inf, 0.0, 1.0))
    app.world.configure(wind_speed=1e9)  # clamped to 15 m/s
    assert wait_for(lambda: app.world.snapshot().settings.wind_speed == 15.0)


def test_stop_ends_every_thread_and_frees_the_port() -> None:
    before = {t.name for t in threading.enumerate()}
    a = App(port=0).start()
    port = a.port
    probe.watch_sync(f"ws://127.0.0.1:{port}", 0.5)
    a.stop()
    assert wait_for(
        lambda: (
            not any(
                t.name.startswith("takoage") for t in threading.enumerate() if t.name not in before
            )
        ),
        5.0,
    )
    with socket.socket() as s, pytest.raises(OSError):
        s.settimeout(1.0)
        s.connect(("127.0.0.1", port))


def test_classroom_first_controls_code_claims_and_hand_over() -> None:
    c = Classroom("123456")
    c.join(1)
    c.join(2)
    assert c.may_control(1) and not c.may_control(2) and c.may_control(None)
    assert not c.claim(2, "000000")
    assert c.claim(2, " 123456 ")
    assert c.controller == 2
    assert not c.hand_over(1, 2)  # only the controller hands over
    assert c.hand_over(2, 1) and c.controller == 1
    c.leave(1)
    assert c.controller == 2


def test_spectator_changes_are_undone_and_its_controls_are_greyed(app: App) -> None:
    host, spectator = connect_browsers(app, 2)
    assert app.classroom.controller == host
    panel = app.panel._views[spectator]
    assert wait_for(lambda: panel.h["wind_speed"].disabled and panel.h["pause"].disabled)
    assert not app.panel._views[host].h["wind_speed"].disabled
    browser_sets(app, spectator, "wind_speed", 12.0)  # a crafted message past the grey slider
    assert panel.h["wind_speed"].value == app.world.settings.wind_speed == 5.0
    # Its role is the first thing in its panel, and names the controller.
    assert "Spectating" in panel.h["role"].content
