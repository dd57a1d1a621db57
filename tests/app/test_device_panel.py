"""The browser's Device folder: a paired device's rates, force and limits; the cap and scale a
player sets reach the device; a lost device is told to every browser at once."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from app.device.backends.sim import SimDevice
from app.device.daemon import Daemon
from app.server import App
from tests.app.conftest import browser_sets, connect_browsers, wait_for

pytestmark = pytest.mark.timeout(120)


def test_the_device_folder_shows_the_device_and_its_settings_reach_it(app: App) -> None:
    assert app.devices is not None
    (cid,) = connect_browsers(app, 1)
    panel = app.panel._views[cid]
    assert app.world.own_kite(cid) == 0  # the first browser flies kite 0
    # Before any device: how to pair one, with this kite's code.
    assert wait_for(lambda: "No device" in panel.h["device"].content, 5.0)
    assert app.devices.code(0) in panel.h["device"].content
    d = Daemon(SimDevice("circle"), server=("127.0.0.1", app.devices.port), trace=True)
    th = threading.Thread(target=d.run, args=(6.0,), daemon=True)
    th.start()
    try:
        text = lambda: panel.h["device"].content  # noqa: E731
        assert wait_for(lambda: "Renders" in text() and "servo" in text(), 8.0), text()
        assert "sim" in text() and "Limits active" in text()
        # The player lowers the child-safe cap: the device never renders above it from then on.
        browser_sets(app, cid, "force_cap", 0.4)
        assert app.devices.prefs_for(app.world.snapshot().kites[0].id).force_cap == 0.4
        lowered = d.clock()
        browser_sets(app, cid, "device_scale", 5.0)
        assert app.devices.prefs_for(app.world.snapshot().kites[0].id).scale == 5.0
        th.join(10)
    finally:
        d.stop()
    assert d.trace is not None
    tr = d.trace.arrays()
    after = tr["t"] > lowered + 0.05  # the next command carries the new cap
    assert after.sum() > 100
    assert np.linalg.norm(tr["force"][after], axis=1).max() <= 0.4 + 1e-9


def test_a_spectator_cannot_change_another_kites_device_settings(app: App) -> None:
    _, b = connect_browsers(app, 2)
    assert app.world.own_kite(b) is None
    kid = app.world.snapshot().kites[0].id
    before = app.devices.prefs_for(kid).force_cap if app.devices else None
    browser_sets(app, b, "force_cap", 3.3)
    assert app.devices is not None and app.devices.prefs_for(kid).force_cap == before
