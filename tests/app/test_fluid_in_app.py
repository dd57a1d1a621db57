"""Acceptance for issue 8: the served world's fluid wind never runs away, on a loaded machine.

The bug: in the app, terrain "hill" then wind model "fluid" at 5 m/s, the wind blew up (airspeed
20-72 m/s at the kite, tension 200-700 N) and the terminal filled with hundreds of CFL warnings.
Here the world is the app's own (:class:`app.world.World`), driven block by block while a
CPU-burning subprocess competes for the cores, with the GUI's orders: the sky starts with the
uniform wind over the terrain and the fluid is chosen after (the issue's order), or, for the
hill, starts with the fluid over flat ground, then the terrain is chosen and the wind speed
changed while that fluid is still being built. The world's builder thread builds the fluid, so
the handover lands on a block the load decides. Then 60 s of simulated time are flown.
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import threading
import time
import warnings
from collections.abc import Iterator

import numpy as np
import pytest

from app.world import Settings, World, terrain_names
from physics.wind import fluid
from tests.app.conftest import wait_for

# The tests under load load the machine themselves: in the wall-clock group (the device loopback's
# group), so their burner never runs beside a test that times faults in milliseconds.
UNDER_LOAD = pytest.mark.xdist_group("wall_clock")

# N, the steady pull of the default kite (rectangular, 30 m line) at 5 m/s: measured over flat
# ground in the fluid wind, mean of the flight's last 30 s: 6.9 N. Pull scales with U².
PULL_5 = 7.0
FLIGHT_S = 60.0  # s simulated per terrain
# s of simulated time per block: the app's 8 ms for the hill (the case, with its GUI
# order), three of them for the other terrains so the suite stays within its time (the fluid
# takes its own 10 ms steps whatever the span; irregular spans are covered by
# tests/physics/wind/test_fluid_stability.py).
BLOCK_S = {"hill": 0.008}
OTHER_BLOCK_S = 0.024
BUILD_TIMEOUT_S = 300.0  # s wall for the builder thread under load (and a cold numba cache)


@pytest.fixture
def cpu_load() -> Iterator[subprocess.Popen]:
    """A busy-looping subprocess for the test's length (killed by its own pid)."""
    p = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        yield p
    finally:
        p.kill()
        p.wait(10)


def _fluid_notices(events: list[tuple[str, str]]) -> list[str]:
    return [m for k, m in events if k == "info" and ("fluid CFL" in m or "ran away" in m)]


@UNDER_LOAD
@pytest.mark.parametrize("terrain", terrain_names())
def test_served_fluid_stays_bounded_over_every_terrain_under_load(terrain, cpu_load):
    events: list[tuple[str, str]] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        speed = 5.0
        if terrain == "hill":
            w = World(
                Settings(wind_model="fluid"),
                block_s=BLOCK_S.get(terrain, OTHER_BLOCK_S),
                on_event=lambda k, m: events.append((k, m)),
            )
            w.configure(terrain=terrain)
            w.run_blocks(3)
            speed = 6.0  # while the hill's fluid spins up: rebuilt, and only that one kept
            w.configure(wind_speed=speed)
        else:
            w = World(
                Settings(terrain=terrain),
                block_s=BLOCK_S.get(terrain, OTHER_BLOCK_S),
                on_event=lambda k, m: events.append((k, m)),
            )
            w.configure(wind_model="fluid")
        end = time.monotonic() + BUILD_TIMEOUT_S

        def adopted() -> bool:  # the fluid for these settings (an earlier build may land first)
            hf = w.wind.terrain()
            ok = isinstance(w.wind, fluid.FluidWind) and hf is not None and hf.name == terrain
            return ok and w.wind.mean_speed == speed

        while not adopted():
            assert time.monotonic() < end, f"the fluid was not built in time: {events}"
            w.run_blocks(1)  # the kite flies on the wind it has meanwhile
        assert w.settings.wind_model == "fluid" and ("info", "fluid wind ready") in events
        top_in = float(np.abs(w.wind.grid.u_in).max())  # type: ignore[attr-defined]
        t_end = w.snapshot().t + FLIGHT_S
        air, tension, wind_k = 0.0, 0.0, 0.0
        while (snap := w.snapshot()).t < t_end:
            w.run_blocks(1)
            k = snap.kites[0]
            air = max(air, k.airspeed)
            tension = max(tension, k.tension)
            wind_k = max(wind_k, float(np.linalg.norm(k.wind_at_kite)))
    assert cpu_load.poll() is None  # the load ran all along
    # The wind at the kite: the inflow's fastest (at the lid) times the terrain's speed-up, at
    # most ~1.2 here (measured: slope 1.07 of the lid speed at the kite); 1.5 allows for eddies.
    assert wind_k <= 1.5 * top_in
    # Airspeed: that wind plus the kite's own motion, which on a line in a steady wind stays
    # below the wind speed (measured 9.2 m/s at most, slope). The blow-up gave 20-72 m/s.
    assert air <= 2.0 * top_in
    # Tension: the pull grows with airspeed², so twice the airspeed is four times the steady
    # pull (measured at most 15.6 N, slope). The blow-up gave 200-700 N.
    assert tension <= 4.0 * PULL_5 * (speed / 5.0) ** 2
    # The runaway's seed: cross-flow in the first column of cells, which the inflow (v = w = 0)
    # should wash out (now <= 0.016 U; before the fix 0.15-0.9 U after a minute, and the flow ran
    # away after 110-180 s, beyond this flight).
    s = w.wind.state  # type: ignore[attr-defined]
    assert max(float(np.abs(s.v[0]).max()), float(np.abs(s.w[0]).max())) <= 0.05 * speed
    assert not [e for e in events if e[0] in ("reset", "error")]
    assert w.snapshot().resets == 0 and w.wind.notices() == []
    # Nothing in the terminal; a fluid notice, if any, was told once (none are due here).
    assert not caught, [str(c.message) for c in caught]
    assert len(_fluid_notices(events)) <= 1


@UNDER_LOAD
def test_threaded_world_under_load_hands_the_fluid_contiguous_time(cpu_load):
    """The thread paces simulated time to the wall clock and drops a debt of over 0.25 s rather
    than catch up; the fluid must still see one contiguous clock (the debt is wall time, not
    simulated time), so a loaded machine changes how fast the sky runs, not what the fluid does."""
    w = World(Settings(wind_model="fluid", terrain="hill", speed=2.0))
    calls: list[tuple[float, float]] = []
    fluid_advance = w.wind.advance

    def advance(t: float, dt: float) -> None:
        calls.append((t, dt))
        fluid_advance(t, dt)

    w.wind.advance = advance  # type: ignore[method-assign]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        w.start()
        try:
            time.sleep(4.0)
        finally:
            w.stop()
    assert len(calls) > 10  # blocks run (about 125 a simulated second)
    t = np.array([c[0] for c in calls])
    dt = np.array([c[1] for c in calls])
    np.testing.assert_allclose(t[1:], t[:-1] + dt[:-1], atol=1e-9)
    k = w.snapshot().kites[0]
    assert k.airspeed < 12.0 and k.tension < 4.0 * PULL_5
    assert not caught, [str(c.message) for c in caught]


def test_the_world_passes_each_wind_notice_on_once_as_an_event():
    events: list[tuple[str, str]] = []
    w = World(Settings(), on_event=lambda k, m: events.append((k, m)))
    said = ["fluid CFL number 1.7 over 1 at fluid_dt = 0.05 s: substeps"]
    w.wind.notices = lambda: [said.pop()] if said else []  # type: ignore[method-assign]
    w.run_blocks(5)
    assert events == [("info", "fluid CFL number 1.7 over 1 at fluid_dt = 0.05 s: substeps")]


def test_a_speed_change_while_the_fluid_is_built_keeps_the_fluid():
    """Choosing the fluid and then moving the speed slider before it is ready: the sky must end
    on the fluid at the new speed (it used to stay on the uniform stand-in, the settings saying
    fluid)."""
    events: list[tuple[str, str]] = []
    w = World(Settings(), on_event=lambda k, m: events.append((k, m)))
    w.configure(wind_model="fluid")
    w.run_blocks(1)
    w.configure(wind_speed=7.0)
    end = time.monotonic() + BUILD_TIMEOUT_S
    while not (type(w.wind).__name__ == "FluidWind" and w.wind.mean_speed == 7.0):
        assert time.monotonic() < end, f"the sky never got the fluid at 7 m/s: {events}"
        w.run_blocks(1)
    assert w.settings.wind_model == "fluid" and w.settings.wind_speed == 7.0


class _Builds:
    """Fluid builds whose ends the test decides: ``w._make_wind`` for a fluid waits for
    :meth:`finish` of its speed, then returns a stand-in field (a uniform wind that, like a
    fluid, cannot be retuned) named by that speed in ``made``."""

    def __init__(self, w: World) -> None:
        self.w, self.real = w, w._make_wind
        self.gates: dict[float, threading.Event] = {}
        self.made: dict[float, object] = {}
        self.ended = 0
        w._make_wind = self.make  # type: ignore[method-assign]

    def make(self, s: Settings) -> object:
        if s.wind_model != "fluid":
            return self.real(s)
        assert self.gates.setdefault(s.wind_speed, threading.Event()).wait(30.0)
        field = self.real(dataclasses.replace(s, wind_model="uniform"))
        field.retune = lambda *_: False  # type: ignore[method-assign]
        self.made[s.wind_speed] = field
        self.ended += 1
        return field

    def finish(self, speed: float, ended: int) -> None:
        """Let the build at ``speed`` m/s end and wait until ``ended`` builds have."""
        assert wait_for(lambda: speed in self.gates, 30.0, poll=0.005)
        self.gates[speed].set()
        assert wait_for(lambda: self.ended >= ended, 30.0, poll=0.005)
        time.sleep(0.05)  # past the hand-over into the pending queue


def test_an_earlier_fluid_build_ending_after_a_later_one_does_not_replace_it():
    """Two spin-ups of the same field (5 m/s, then 6 m/s chosen while it built) end within
    milliseconds of each other in either order; the sky must take the 6 m/s one. The 5 m/s one
    ending second used to replace it in the hand-over queue, and the sky stayed on its uniform
    stand-in for good (a clean-clone CI run waited 300 s for the hill's fluid)."""
    w = World(Settings())
    builds = _Builds(w)
    w.configure(wind_model="fluid")
    w.run_blocks(1)
    w.configure(wind_speed=6.0)
    w.run_blocks(1)
    builds.finish(6.0, 1)
    builds.finish(5.0, 2)
    w.run_blocks(2)
    assert w.wind is builds.made[6.0]
    assert w.settings.wind_model == "fluid" and w.settings.wind_speed == 6.0


def test_a_fluid_build_ending_with_a_speed_change_leads_to_the_new_speeds_fluid():
    """The 5 m/s fluid lands in the same hand-over as a change to 6 m/s: it flies until the 6 m/s
    one is built, and then that one does (it used to be dropped with no build for 6 m/s started,
    the sky left on the uniform stand-in)."""
    w = World(Settings())
    builds = _Builds(w)
    w.configure(wind_model="fluid")
    w.run_blocks(1)
    builds.finish(5.0, 1)
    w.configure(wind_speed=6.0)
    w.run_blocks(1)
    assert w.wind is builds.made[5.0], "the field for the settings until now flies meanwhile"
    builds.finish(6.0, 2)
    w.run_blocks(2)
    assert w.wind is builds.made[6.0]
