"""Many kites in one sky: they fly independently, adding or removing one leaves the others
untouched, input sources steer their own kite and hear its per-step force, only a kite's owner
steers it, and the physics thread survives a refused dt and a failure inside the physics."""

from __future__ import annotations

import math
import threading
from typing import Any

import numpy as np
import pytest

from app import probe
from app import world as world_mod
from app.server import App
from app.world import ScriptedSource, Settings, World
from physics import sim
from tests.app.conftest import wait_for

pytestmark = pytest.mark.timeout(300)


def _blocks(w: World, seconds: float) -> int:
    return round(seconds / w.block_span())


def test_two_kites_fly_on_independent_lines() -> None:
    w = World(Settings(wind_speed=6.0))
    i = w.add_kite("diamond", line_length=25.0)
    assert i == 1
    w.run_blocks(_blocks(w, 20.0))
    s = w.snapshot()
    assert len(s.kites) == 2
    for k in s.kites:
        assert np.all(np.isfinite(k.pos)) and np.all(np.isfinite(k.string))
        assert k.pos[2] > 5.0, (k.index, k.pos, k.outcome)  # airborne after 20 s
        assert k.status == sim.KITE_FLYING
        # Each line runs from its own flyer's hand to its own kite.
        np.testing.assert_allclose(k.string[0], k.hand, atol=1e-9)
        assert np.linalg.norm(k.string[-1] - k.pos) < 1.0
    a, b = s.kites
    assert np.linalg.norm(a.launch[:2] - b.launch[:2]) == pytest.approx(world_mod.LAUNCH_SPACING)
    assert a.line_length == pytest.approx(30.0, abs=0.05)
    assert b.line_length == pytest.approx(25.0, abs=0.05)
    assert b.kite.name != a.kite.name


def test_adding_and_removing_a_kite_leaves_kite_0_flying_as_if_alone() -> None:
    alone = World(Settings())
    shared = World(Settings())
    for w in (alone, shared):
        w.run_blocks(_blocks(w, 1.0))
    before = shared.snapshot().kite_pos.copy()
    shared.add_kite("yakko", line_length=20.0)
    # The rows are copied, not relaunched: not a millimetre of jump.
    np.testing.assert_array_equal(shared.snapshot().kite_pos, before)
    assert shared.snapshot().t == alone.snapshot().t
    for w in (alone, shared):
        w.run_blocks(_blocks(w, 1.0))
    np.testing.assert_allclose(shared.snapshot().kite_pos, alone.snapshot().kite_pos, atol=1e-6)
    mid = shared.snapshot().kite_pos.copy()
    shared.remove_kite(1)
    assert len(shared.snapshot().kites) == 1
    np.testing.assert_array_equal(shared.snapshot().kite_pos, mid)
    for w in (alone, shared):
        w.run_blocks(_blocks(w, 1.0))
    np.testing.assert_allclose(shared.snapshot().kite_pos, alone.snapshot().kite_pos, atol=1e-6)
    with pytest.raises(ValueError):
        shared.remove_kite(0)  # the last kite stays


def test_removing_kite_0_keeps_kite_1_continuous() -> None:
    w = World(Settings())
    w.add_kite("diamond")
    w.run_blocks(_blocks(w, 1.0))
    k1 = w.snapshot().kites[1]
    w.remove_kite(0)
    k = w.snapshot().kites[0]
    assert k.id == k1.id and k.kite.name == "diamond"
    np.testing.assert_array_equal(k.pos, k1.pos)
    np.testing.assert_array_equal(k.string, k1.string)


def test_scripted_source_steers_its_kite_and_hears_every_step() -> None:
    w = World(Settings())
    w.add_kite("rectangular")
    home = w.hand_home(1)

    def hand(t: float) -> np.ndarray:
        return home + np.array([0.0, 2.0 * math.sin(t), 0.0])

    src = ScriptedSource(hand)
    w.register_source(src, 1)
    with pytest.raises(PermissionError):
        w.set_hand(home, 1)  # the marker does not steer a kite bound to a source
    n = 50
    w.run_blocks(n)
    s = w.snapshot()
    np.testing.assert_allclose(s.kites[1].hand, hand(s.t), atol=1e-9)
    np.testing.assert_allclose(s.kites[0].hand, w.hand_home(0), atol=1e-9)  # kite 0 untouched
    assert s.kites[1].source == "script"
    t, force, tension = src.feedback()
    steps = n * round(w.block_s / w.settings.dt)
    assert len(t) == len(force) == len(tension) == steps == src.blocks * (steps // n)
    np.testing.assert_allclose(np.diff(t), w.settings.dt, rtol=1e-6)
    assert t[-1] == pytest.approx(s.t)
    np.testing.assert_allclose(force[-1], w.state.hand_force[1])
    assert tension[-1] == pytest.approx(float(w.state.tension[1]))
    w.unregister_source(src)
    w.set_hand(home, 1)  # the marker steers again


def test_only_the_owner_steers_a_kite() -> None:
    w = World(Settings())
    w.add_kite("diamond", owner=7)
    assert w.own_kite(7) == 1 and w.owner(0) is None
    with pytest.raises(PermissionError):
        w.set_hand((0.0, 10.0, 1.5), 1, by=8)
    with pytest.raises(PermissionError):
        w.tug(1, by=8)
    with pytest.raises(PermissionError):
        w.reel(5.0, 1, by=8)
    with pytest.raises(PermissionError):
        w.configure(kite_index=1, by=8, line_length=50.0)
    with pytest.raises(PermissionError):
        w.take_kite(1, 8)
    w.set_hand((2.0, 10.0, 1.5), 1, by=7)
    w.reel(5.0, 1, by=7)
    w.run_blocks(2)
    assert w.kite_settings(1).line_length == 35.0
    assert w.kite_settings(0).line_length == 30.0
    w.release(7)
    w.take_kite(1, 8)
    assert w.own_kite(8) == 1 and w.own_kite(7) is None


def test_a_tumbled_kite_is_announced_and_relaunched_the_others_fly_on() -> None:
    events: list[tuple[str, str]] = []
    w = World(Settings(), on_event=lambda k, m: events.append((k, m)))
    w.add_kite("diamond")
    w.run_blocks(_blocks(w, 1.0))
    w.state.kite_status[1] = sim.KITE_TUMBLED  # what the physics flags (and freezes)
    w.run_blocks(1)
    told = [m for k, m in events if k == "kite" and "tumbled" in m]
    assert len(told) == 1 and told[0].startswith("kite 1 tumbled")
    assert w.snapshot().kites[1].status == sim.KITE_TUMBLED
    k0 = w.snapshot().kite_pos.copy()
    w.run_blocks(_blocks(w, world_mod.RELAUNCH_PAUSE + 0.1))
    s = w.snapshot()
    assert s.kites[1].status == sim.KITE_FLYING  # relaunched
    assert len([m for k, m in events if "tumbled" in m]) == 1
    assert np.linalg.norm(s.kite_pos - k0) < 20.0 and s.resets == 0


def test_a_dt_beyond_the_bound_is_refused_and_the_thread_lives() -> None:
    events: list[tuple[str, str]] = []
    w = World(Settings(), on_event=lambda k, m: events.append((k, m)))
    w.start()
    try:
        assert wait_for(lambda: w.snapshot().serial > 5)
        with pytest.raises(ValueError, match="stability bound"):
            w.configure(dt=0.003)
        # Even one that slipped past the check is never committed: the physics thread refuses it,
        # says so and flies on with the old dt.
        with w._lock:
            w._pending.settings["dt"] = 0.003
        w._wake.set()
        assert wait_for(lambda: any(k == "error" and "dt" in m for k, m in events))
        serial = w.snapshot().serial
        assert wait_for(lambda: w.snapshot().serial > serial + 10)
        assert w.alive
        assert w.settings.dt == 1e-3 and w.snapshot().settings.dt == 1e-3
        w.configure(dt=5e-4)  # a good one still applies
        assert wait_for(lambda: w.settings.dt == 5e-4)
        assert np.all(np.isfinite(w.snapshot().kite_pos))
    finally:
        w.stop()


def test_an_exception_inside_the_physics_leaves_the_thread_alive(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    events: list[tuple[str, str]] = []
    w = World(Settings(), on_event=lambda k, m: events.append((k, m)))
    real = sim.advance
    failed = threading.Event()

    def flaky(*args: Any, **kw: Any) -> Any:
        if not failed.is_set():
            failed.set()
            raise RuntimeError("injected fault")
        return real(*args, **kw)

    w.start()
    try:
        assert wait_for(lambda: w.snapshot().serial > 5)
        monkeypatch.setattr(world_mod.sim, "advance", flaky)
        assert wait_for(failed.is_set)
        assert wait_for(lambda: w.failures == 1)
        serial = w.snapshot().serial
        assert wait_for(lambda: w.snapshot().serial > serial + 10)
        assert w.alive
        resets = [m for k, m in events if k == "reset"]
        assert len(resets) == 1 and "injected fault" in resets[0]
        s = w.snapshot()
        assert s.resets == 1 and np.all(np.isfinite(s.kite_pos)) and s.t > 0
    finally:
        w.stop()


class _Leave(Exception):
    """Raised from a probe's script to end its watch when the test is done (app.probe.watch
    otherwise runs for its whole ``seconds``)."""


def test_browsers_steer_only_their_own_kite(app: App) -> None:
    """Two websocket clients that report a camera (so viser counts them as browsers): the first
    (the controller) flies kite 0, the second launches kite 1; each one's drags of the other's hand
    marker arrive at the server and are refused there, a drag of its own moves its hand."""
    url = f"ws://127.0.0.1:{app.port}"
    batches: dict[str, list[list[tuple[float, dict[str, Any]]]]] = {"a": [], "b": []}
    lock = threading.Lock()
    done = threading.Event()

    def script(who: str) -> Any:
        def poll() -> list[tuple[float, dict[str, Any]]]:
            if done.is_set():
                raise _Leave
            with lock:
                return batches[who].pop(0) if batches[who] else []

        return poll

    def browse(who: str) -> None:
        # 60 s only bounds a slow machine: each browser leaves as soon as the test is done.
        try:
            probe.watch_sync(url, 60.0, viewer=True, script=script(who))
        except _Leave:
            pass

    def drag(name: str, to: tuple[float, float, float]) -> list[tuple[float, dict[str, Any]]]:
        return [(0.0, probe.drag_message(name, ph, to)) for ph in ("start", "update", "end")]

    watchers = [threading.Thread(target=browse, args=(w,)) for w in ("a", "b")]
    watchers[0].start()
    assert wait_for(lambda: len(app.panel._views) == 1)
    watchers[1].start()
    assert wait_for(lambda: len(app.panel._views) == 2)
    a, b = list(app.panel._views)
    assert wait_for(lambda: app.world.owner(0) == a)  # the controller flies kite 0
    assert app.panel.add(b, "diamond", 25.0) == 1  # a spectator launches its own kite
    assert app.world.own_kite(b) == 1
    with pytest.raises(PermissionError):
        app.panel.add(b, "yakko", 25.0)  # one kite per browser
    assert wait_for(lambda: sorted(app.scene.kites) == [0, 1])

    def hand(i: int) -> np.ndarray:
        return app.world.snapshot().kites[i].hand

    home0, home1 = hand(0).copy(), hand(1).copy()
    seen = len(app.panel.refused)
    with lock:
        batches["b"].append(drag("/hand", (3.0, 3.0, 2.0)))  # b drags a's kite
        batches["a"].append(drag("/hand_1", (3.0, 13.0, 2.0)))  # a drags b's kite
    assert wait_for(lambda: len(app.panel.refused) >= seen + 6)  # 2 × start, update, end
    assert set(list(app.panel.refused)[seen:]) == {(b, 0), (a, 1)}
    np.testing.assert_allclose(hand(0), home0, atol=1e-9)
    np.testing.assert_allclose(hand(1), home1, atol=1e-9)
    with lock:
        batches["b"].append(drag("/hand_1", (2.0, 12.0, 2.0)))  # b drags its own
    assert wait_for(lambda: bool(np.linalg.norm(hand(1) - np.array([2.0, 12.0, 2.0])) < 1e-6))
    np.testing.assert_allclose(hand(0), home0, atol=1e-9)
    with pytest.raises(PermissionError):
        app.panel.remove(b, 0)
    app.panel.remove(b, 1)
    assert wait_for(lambda: sorted(app.scene.kites) == [0])
    done.set()
    for t in watchers:
        t.join(10.0)
