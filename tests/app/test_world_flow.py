"""Data flows one way through the world (app.world): callers queue changes, sources are handed
what they read and never call back during their block, and readers (the publisher, the scene)
draw only what the snapshot carries: the ground the physics flies over and the wind it flies in,
not the settings' (while a fluid for a new wind direction builds, those differ)."""

from __future__ import annotations

import dataclasses
import threading
import time
from typing import Any

import numpy as np
import pytest

from app.server import App
from app.world import ScriptedSource, Settings, World, wind_builder
from tests.app.conftest import wait_for

pytestmark = pytest.mark.timeout(300)


class _GroundedWind:
    """A stand-in for a fluid, quick to build: a uniform wind that, like a fluid, has its own
    ground laid out along its direction and cannot be retuned (a new direction is a new build)."""

    def __init__(self, base: Any, s: Settings) -> None:
        self._base = base
        self._ground = World.heightfield_for(s)
        self._heading = float(s.wind_dir_deg)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._base, name)

    def terrain(self) -> Any:
        return self._ground

    @property
    def heading_deg(self) -> float:
        return self._heading

    def retune(self, speed: float, direction_deg: float) -> bool:
        return False


class _Builds:
    """``wind_builder.make_wind`` for the test: a fluid for a direction other than 0° waits for
    :meth:`finish` (it is being built meanwhile); ``made`` holds each by its direction."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.real = wind_builder.make_wind
        self.gate = threading.Event()
        self.made: dict[float, _GroundedWind] = {}
        monkeypatch.setattr(wind_builder, "make_wind", self.make)

    def make(self, s: Settings) -> Any:
        if s.wind_model != "fluid":
            return self.real(s)
        if s.wind_dir_deg != 0.0:
            assert self.gate.wait(60.0)
        w = _GroundedWind(self.real(dataclasses.replace(s, wind_model="uniform")), s)
        self.made[s.wind_dir_deg] = w
        return w

    def finish(self) -> None:
        self.gate.set()


HILL = Settings(wind_model="fluid", terrain="hill")


def test_while_a_fluid_for_a_new_direction_builds_the_snapshot_keeps_the_physics_ground(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    builds = _Builds(monkeypatch)
    w = World(HILL)
    old = builds.made[0.0]
    w.run_blocks(2)
    snap = w.snapshot()
    assert snap.ground is old.terrain() is not None and snap.ground_name == "hill"
    assert snap.ground_heading_deg == 0.0 and snap.wind_dir_deg == 0.0

    w.configure(wind_dir_deg=40.0)
    w.run_blocks(3)
    snap = w.snapshot()
    assert snap.settings.wind_dir_deg == 40.0  # asked for
    # ... but the physics still flies in the old fluid over its ground, and so does the snapshot.
    assert w.wind is old and 40.0 not in builds.made
    assert snap.ground is old.terrain() and snap.ground_heading_deg == 0.0
    assert snap.params.terrain is snap.ground and w.params.terrain is snap.ground
    assert snap.wind_dir_deg == 0.0
    # A ground made from the settings (what the publisher drew before) is turned to 40°: it is
    # not the ground the physics flies over.
    assert World.heightfield_for(snap.settings) is not snap.ground
    assert snap.settings.wind_dir_deg != snap.ground_heading_deg
    # The wind arrows stand along the wind the physics flies in and show it there.
    launch = snap.kites[0].launch
    np.testing.assert_allclose(snap.wind_points[:, 1], launch[1], atol=1e-9)
    np.testing.assert_allclose(
        snap.wind_at_points, old.sample(snap.wind_points, snap.t), rtol=1e-12, atol=1e-12
    )

    builds.finish()  # the new fluid lands: the physics, and the snapshot, turn with it
    assert wait_for(lambda: 40.0 in builds.made, 30.0)
    end = time.monotonic() + 30.0
    while w.snapshot().wind_dir_deg != 40.0:
        assert time.monotonic() < end, "the fluid for 40° never landed"
        w.run_blocks(1)
    snap = w.snapshot()
    new = builds.made[40.0]
    assert w.wind is new and snap.ground is new.terrain() and snap.ground_heading_deg == 40.0
    assert snap.params.terrain is snap.ground


def test_the_publisher_draws_the_snapshots_ground_not_the_settings(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    builds = _Builds(monkeypatch)
    app = App(HILL, host="127.0.0.1", port=0, fps=30.0)
    drawn: list[tuple[str, Any, float]] = []
    draw = app.scene.set_terrain

    def set_terrain(name: str, heightfield: Any, heading_deg: float = 0.0) -> None:
        drawn.append((name, heightfield, heading_deg))
        draw(name, heightfield, heading_deg)

    monkeypatch.setattr(app.scene, "set_terrain", set_terrain)
    app.start()
    try:
        old = builds.made[0.0]
        assert wait_for(lambda: bool(drawn) and drawn[-1][1] is old.terrain(), 20.0)
        assert drawn[-1] == ("hill", old.terrain(), 0.0)
        app.world.configure(wind_dir_deg=40.0)
        assert wait_for(lambda: app.world.snapshot().settings.wind_dir_deg == 40.0, 10.0)
        time.sleep(1.0)  # the publisher looks at the ground 4 times a second
        assert drawn[-1] == ("hill", old.terrain(), 0.0), "the drawn ground turned alone"
        builds.finish()
        assert wait_for(lambda: 40.0 in builds.made, 30.0)
        new = builds.made[40.0]
        assert wait_for(lambda: drawn[-1][1] is new.terrain(), 30.0)
        assert drawn[-1] == ("hill", new.terrain(), 40.0)
        assert app.world.snapshot().ground is new.terrain()
    finally:
        app.stop()


class _CallsBack(ScriptedSource):
    """A source that calls its world from its own methods (``when``: which one), as a source
    must not."""

    def __init__(self, world: World, call: str, when: str = "hand_target") -> None:
        super().__init__(lambda t: np.array([0.0, 0.0, 1.2]))
        self.world, self.call, self.when = world, call, when
        self.refused: list[str] = []

    def _call_back(self) -> None:
        try:
            {
                "configure": lambda: self.world.configure(wind_speed=9.0),
                "relaunch": lambda: self.world.relaunch(0),
                "snapshot": lambda: self.world.snapshot(),
                "add_kite": lambda: self.world.add_kite(),
                "run_blocks": lambda: self.world.run_blocks(1),
            }[self.call]()
        except RuntimeError as e:
            self.refused.append(str(e))
            raise

    def hand_target(self, t: float) -> np.ndarray | None:
        if self.when == "hand_target":
            self._call_back()
        return super().hand_target(t)

    def on_line_end(self, end: Any, kite: int, kite_id: int, wind_dir_deg: float) -> None:
        if self.when == "on_line_end":
            self._call_back()


@pytest.mark.parametrize("call", ["configure", "relaunch", "snapshot", "add_kite", "run_blocks"])
def test_a_source_cannot_call_the_world_during_its_block(call: str) -> None:
    events: list[tuple[str, str]] = []
    w = World(Settings(), on_event=lambda k, m: events.append((k, m)))
    w.run_blocks(5)
    src = _CallsBack(w, call)
    w.register_source(src, 0)
    t0, n0 = w.snapshot().t, w.n_kites
    w.run_blocks(3)
    assert src.refused and "during its own block" in src.refused[0]
    # A source that calls back has a bug: it lets go of its kite, and nothing it asked for
    # happened, mid-block or after.
    assert w.steered_kite(src) is None
    assert any(k == "error" and "during its own block" in m for k, m in events), events
    w.run_blocks(2)
    s = w.snapshot()
    assert s.settings.wind_speed == 5.0 and w.n_kites == n0 == 1
    assert s.t == pytest.approx(t0 + 5 * w.block_span())  # no relaunch: the clock ran on


def test_a_source_calling_the_world_from_on_line_end_is_refused_and_keeps_its_kite() -> None:
    events: list[tuple[str, str]] = []
    w = World(Settings(), on_event=lambda k, m: events.append((k, m)))
    src = _CallsBack(w, "configure", when="on_line_end")
    w.register_source(src, 0)
    w.run_blocks(3)
    assert len(src.refused) == 3 and w.steered_kite(src) == 0
    assert w.settings.wind_speed == 5.0
    assert sum("line model failed" in m for _, m in events) == 3


def test_a_sources_own_thread_may_call_the_world_and_its_change_waits_for_the_next_block() -> None:
    w = World(Settings())
    seen: list[float] = []

    class Asks(ScriptedSource):
        def hand_target(self, t: float) -> np.ndarray | None:
            if not seen:  # another thread of the source's asks; it is queued, not applied
                th = threading.Thread(target=lambda: w.configure(wind_speed=9.0))
                th.start()
                th.join()
            return super().hand_target(t)

        def on_feedback(self, t: np.ndarray, hand_force: np.ndarray, tension: np.ndarray) -> None:
            seen.append(w._settings.wind_speed)  # a peek, not a call: the block's own wind
            super().on_feedback(t, hand_force, tension)

    w.register_source(Asks(lambda t: np.array([0.0, 0.0, 1.2])), 0)
    w.run_blocks(2)
    assert seen == [5.0, 9.0]


class _Reels(ScriptedSource):
    """Lets line out at 2 m/s until ``until`` s, then stops (reel rate None)."""

    def __init__(self, until: float) -> None:
        super().__init__(lambda t: np.array([0.0, 0.0, 1.2]))
        self.until = until

    def reel_rate(self, t: float, line_length: float) -> float | None:
        return 2.0 if t <= self.until else None


def test_a_source_that_stops_reeling_leaves_the_line_at_its_length() -> None:
    """What a device's reel button does: the world makes the length the new target (the source
    does not have to ask the world for it)."""
    w = World(Settings())
    w.register_source(_Reels(until=1.0), 0)
    w.run_blocks(round(2.0 / w.block_span()))
    length = w.snapshot().kites[0].line_length
    assert length == pytest.approx(32.0, abs=0.1)
    assert w.kite_settings(0).line_length == pytest.approx(length, abs=1e-9)
    assert w.settings.line_length == w.kite_settings(0).line_length  # kite 0's, mirrored
    w.run_blocks(round(1.0 / w.block_span()))
    assert w.snapshot().kites[0].line_length == pytest.approx(length, abs=1e-6)


def test_a_source_is_handed_the_snapshot_its_block_starts_from() -> None:
    w = World(Settings())
    handed: list[tuple[int, int, float]] = []

    class Watches(ScriptedSource):
        def on_snapshot(self, snap: Any, kite: int) -> None:
            handed.append((snap.serial, kite, snap.settings.wind_dir_deg))

    w.register_source(Watches(lambda t: np.array([0.0, 0.0, 1.2])), 0)
    w.run_blocks(1)
    w.configure(wind_dir_deg=30.0)
    w.run_blocks(1)
    serials = [h[0] for h in handed]
    assert serials[1] > serials[0] and [h[1] for h in handed] == [0, 0]
    assert handed[1][2] == 30.0  # the change applied before the block is in what it is handed
