"""Every control at its extremes keeps the world finite (or resets it cleanly); connecting and
disconnecting many browsers leaves nothing behind."""

from __future__ import annotations

import asyncio
import gc
import math
import time
from typing import Any

import msgspec
import numpy as np
import psutil
import pytest
import viser
import websockets

from app import probe, world
from app.server import App
from app.world import Settings, World

pytestmark = pytest.mark.timeout(240)

SLIDERS = {
    "wind_speed": world.WIND_SPEED_RANGE,
    "wind_dir_deg": (-180.0, 180.0),
    "gust_intensity": world.GUST_RANGE,
    "line_length": world.LINE_LENGTH_RANGE,
    "beta_f": world.BETA_F_RANGE,
    "speed": world.SPEED_RANGE,
}
SIM_SECONDS = 10.0


def _finite(s: world.Snapshot) -> bool:
    arrays = (s.kite_pos, s.kite_quat, s.node_pos, s.hand, s.feedback, s.aero_force)
    return all(np.all(np.isfinite(a)) for a in arrays) and math.isfinite(s.tension)


@pytest.mark.parametrize("key", sorted(SLIDERS))
@pytest.mark.parametrize("end", [0, 1])
def test_slider_extreme_for_10_simulated_seconds(key: str, end: int) -> None:
    events: list[tuple[str, str]] = []
    w = World(Settings(), on_event=lambda k, m: events.append((k, m)))
    change: dict[str, Any] = {key: SLIDERS[key][end]}
    w.configure(**change)
    blocks = round(SIM_SECONDS / w.block_span())
    w.run_blocks(blocks)
    s = w.snapshot()
    assert _finite(s)
    # Either it flew the whole time, or it reset cleanly and told everyone.
    resets = [m for k, m in events if k == "reset"]
    assert s.resets == len(resets)
    assert s.t > 0.0
    if not resets:
        assert s.t == pytest.approx(SIM_SECONDS, abs=2 * w.block_span())


@pytest.mark.parametrize("hand", [(25.0, 25.0, 10.0), (-30.0, 0.0, -5.0), (0.0, 0.0, 0.2)])
def test_hand_at_the_edge_of_reach(hand: tuple[float, float, float]) -> None:
    w = World(Settings(wind_speed=15.0))
    w.set_hand(hand)
    w.tug()
    w.run_blocks(round(5.0 / w.block_span()))
    s = w.snapshot()
    assert _finite(s)
    assert math.hypot(s.hand[0], s.hand[1]) <= world.HAND_REACH + 1e-9
    assert world.HAND_Z_RANGE[0] <= s.hand[2] <= world.HAND_Z_RANGE[1]


def test_divergence_resets_and_notifies() -> None:
    events: list[tuple[str, str]] = []
    w = World(Settings(), on_event=lambda k, m: events.append((k, m)))
    w.run_blocks(2)
    w.state.kite_vel[0] = np.nan  # what a blow-up would leave
    w.run_blocks(2)
    assert [k for k, _ in events] == ["reset"]
    assert _finite(w.snapshot()) and w.snapshot().resets == 1


def test_every_kite_and_tails_toggle_flies() -> None:
    from physics import shapes

    for name in shapes.preset_names():
        for tails in (True, False):
            w = World(Settings(kite=name, tails=tails, wind_speed=8.0))
            w.run_blocks(round(3.0 / w.block_span()))
            assert _finite(w.snapshot()), (name, tails)


async def _within(cond: Any, what: str, timeout: float = 30.0) -> None:
    end = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > end:
            raise TimeoutError(f"{what} within {timeout:g} s")
        await asyncio.sleep(0.005)


async def _visit(url: str, a: App) -> None:
    """One browser's visit: connect, report a camera (from then on viser counts it as a client and
    the panel gives it its own folders and a classroom seat), leave once it is seated; back when
    the server has let it go.

    It reads none of what the server sends, so its frames are buffered without a limit
    (max_queue=None): with websockets' default of 16 the client stops reading the socket, and its
    closing handshake then waits out the 10 s close timeout for the server's reply queued behind
    them (on a loaded machine, where more frames are in flight when it leaves, one visit in three
    took 10 s so, and the 150 visits ran past 480 s; now 0.1-0.2 s each, loaded or not)."""
    proto = websockets.Subprotocol(f"viser-v{viser.__version__}")
    async with websockets.connect(
        url, subprotocols=[proto], max_size=64 * 2**20, max_queue=None
    ) as ws:
        await ws.send(msgspec.msgpack.encode(probe.camera_message()))
        await _within(lambda: len(a.classroom.clients()) == 1, "a browser seated")
    await _within(
        lambda: not (a.classroom.clients() or a.panel._views or a.server.get_clients()),
        "a browser let go",
    )


# Its visits wait on the server's threads against the wall clock: in the wall-clock group. What it
# tests is memory, not time (16 s alone on a quiet 2-core machine).
@pytest.mark.xdist_group("wall_clock")
def test_50_connect_disconnect_cycles_leave_no_memory_behind() -> None:
    a = App(Settings(), port=0).start()
    try:
        url = f"ws://127.0.0.1:{a.port}"
        proc = psutil.Process()
        # Warm up caches, pools and the allocator's arenas first: on a cold start (a fresh clone,
        # no numba cache, a long-lived test process) the first 50 cycles grew RSS by 4-11 MB and
        # then it levels off (measured: +0.3-0.8 MB for each further 50). A leak keeps growing;
        # warm-up does not.
        for _ in range(50):
            asyncio.run(_visit(url, a))
        gc.collect()
        # Two windows of 50 visits: a leak grows in both; a one-off allocation after the warm-up
        # (a lazily loaded kernel or table, seen as 10-12 MB in one window of a full suite on a
        # loaded machine, the test passing alone) grows only one.
        growths = []
        for _window in range(2):
            rss0 = proc.memory_info().rss
            for _ in range(50):
                asyncio.run(_visit(url, a))
            # Disconnect teardown runs on viser's loop; give it a moment before counting (up to
            # 10 s on a loaded machine; the loop exits as soon as the last client is gone).
            for _ in range(200):
                if not a.server.get_clients() and not a.panel._views:
                    break
                time.sleep(0.05)
            gc.collect()
            growths.append(proc.memory_info().rss - rss0)
        growth = min(growths)
        assert not a.server.get_clients()
        assert not a.panel._views
        assert a.classroom.clients() == []
        assert growth < 10 * 2**20, f"RSS grew {[g / 2**20 for g in growths]} MB in two windows"
    finally:
        a.stop()
