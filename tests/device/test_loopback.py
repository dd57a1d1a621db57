"""A sim device flying a kite over real loopback UDP: it steers, it feels the line, and every
limit and fault rule holds end to end."""

from __future__ import annotations

import math
import os
import random
import signal
import socket
import subprocess
import sys
import time

import msgspec
import numpy as np
import pytest

from app.device import protocol
from app.device.backends.sim import SimDevice
from app.device.link import Impairment
from tests.device.conftest import wait_for

pytestmark = [pytest.mark.timeout(120), pytest.mark.xdist_group("wall_clock")]
ZERO = (0.0, 0.0, 0.0)


def paired(sky, n: int = 1) -> bool:
    return len(sky.hub.devices()) >= n and all(d.state_hz > 0 for d in sky.hub.devices())


def test_the_hand_and_the_kite_follow_the_device(make_sky) -> None:
    sky = make_sky(line_length=15.0, wind_speed=5.0)
    sky.hub.set_prefs(0, scale=40.0)
    home = sky.world.hand_home(0)

    def right(t: float) -> np.ndarray:  # 60 mm to the user's right, smoothly, from 0.5 s
        s = min(max((t - 0.5) / 1.0, 0.0), 1.0)
        return np.array([60.0 * (3 * s * s - 2 * s**3), 0.0, 0.0])

    y0 = float(sky.world.snapshot().kites[0].pos[1])
    device = SimDevice(right, grip=3000.0)
    _, th = sky.fly(device, 7.0)
    th.join()
    k = sky.world.snapshot().kites[0]
    # The hand stands where the device put it (held after the daemon left): 60 mm × 40 to the
    # flyer's right, which for a wind toward +x is −y. The grip's compliance and the line's
    # pull move the stylus by a few mm: compare with where the stylus was.
    expect = home + np.array([0.0, -1.0, 0.0]) * float(device.x[0]) * 1000.0 * 40.0 / 1000.0
    assert k.hand[1] == pytest.approx(expect[1], abs=0.15)
    assert k.hand[1] < home[1] - 2.0
    # The kite followed its flyer's hand across the wind.
    assert k.pos[1] - y0 < -0.3 * 2.4, f"kite moved {k.pos[1] - y0:.2f} m across the wind"


def test_a_tug_with_the_device_raises_the_kite_as_a_mouse_tug_does(make_sky) -> None:
    """Three kites in one 3 m/s sky: kite 0's flyer pulls the stylus 40 mm toward themself in
    0.4 s (×25: 1 m upwind), kite 1's drags the hand marker 1 m upwind with the mouse in the
    same 0.4 s, kite 2's does nothing. The two pulled kites climb alike, well above the third."""
    sky = make_sky(line_length=15.0, wind_speed=3.0)
    sky.world.add_kite()
    sky.world.add_kite()
    sky.hub.set_prefs(0, scale=25.0)
    pull_at = [math.inf]

    def pull(t: float) -> np.ndarray:
        s = min(max((t - pull_at[0]) / 0.4, 0.0), 1.0)
        return np.array([0.0, 0.0, 40.0 * s])

    device = SimDevice(pull, grip=3000.0)
    _, th = sky.fly(device, 13.0)
    assert wait_for(lambda: paired(sky), 5.0)
    sky.world.reset()  # all three launch together
    time.sleep(8.0)  # and settle
    snap = sky.world.snapshot()
    z0 = np.array([k.pos[2] for k in snap.kites])
    mouse = snap.kites[1].hand.copy()
    pull_at[0] = device._t  # the device's script clock
    top = z0.copy()
    start = time.monotonic()
    while (age := time.monotonic() - start) < 2.5:
        if age <= 0.45:  # the mouse drag, as the browser sends it (about 50 moves a second)
            sky.world.set_hand(mouse - np.array([min(age / 0.4, 1.0), 0.0, 0.0]), 1)
        top = np.maximum(top, [k.pos[2] for k in sky.world.snapshot().kites])
        time.sleep(0.02)
    th.join()
    gain = top - z0
    assert min(gain[0], gain[1]) > gain[2] + 0.15, f"climbs {np.round(gain, 3)}"
    assert gain[0] == pytest.approx(gain[1], rel=0.4), f"device {gain[0]:.3f}, mouse {gain[1]:.3f}"


def test_the_device_feels_beta_f_times_the_line_pull_within_1_percent(make_sky) -> None:
    """No limit active: βF 0.4 and 0.2 m per m of stylus make the line's first segment 0.4
    N/mm, under the Touch's 0.5 (its damping, held to the Touch's, changes the force on a tick
    by more than 0.5 % only when the stylus moves: those ticks are flagged and left out). Every
    other tick's force is βF·F_spring of the physics block its command came from, within 1 %."""
    # Under load a late command lets the slew limit or the watchdog act on some ticks; the rule
    # is about the rest. A machine too loaded to leave 300 of them (a clean-clone run with a
    # browser test beside it left none of 2065 ticks) is flown again, on a fresh sky.
    counts = []
    for _ in range(3):
        sky = make_sky(wind_speed=4.0, beta_f=0.4)
        sky.hub.set_prefs(0, scale=0.2, force_cap=3.3)
        device = SimDevice("hold", grip=3000.0)
        d, th = sky.fly(device, 4.0)
        assert wait_for(lambda sky=sky: paired(sky), 5.0)
        source = sky.hub.device_for(0)
        assert source is not None
        th.join()
        sent = dict(source.sent)
        tr = d.trace.arrays()
        ok = (tr["flags"] == 0) & (tr["t"] > tr["t"][0] + 1.5) & np.isin(tr["cmd"], list(sent))
        counts.append(int(ok.sum()))
        if counts[-1] > 300:
            break
    assert counts[-1] > 300, f"unlimited ticks in each flight: {counts}"
    want = np.array([sent[int(s)] for s in tr["cmd"][ok]])
    got = tr["force"][ok]
    assert np.linalg.norm(want, axis=1).min() > 0.5  # a real pull, not a slack line
    err = np.linalg.norm(got - want, axis=1) / np.linalg.norm(want, axis=1)
    assert err.max() < 0.01, f"worst {err.max():.4f}, p99 {np.percentile(err, 99):.4f}"


@pytest.mark.parametrize("cap", [1.5, 9.0])
def test_the_clamps_hold_in_a_strong_wind(make_sky, cap: float) -> None:
    sky = make_sky(wind_speed=12.0, beta_f=1.0)
    sky.hub.set_prefs(0, force_cap=cap)
    device = SimDevice("sweep")
    d, th = sky.fly(device, 3.0)
    th.join()
    tr = d.trace.arrays()
    mags = np.linalg.norm(tr["force"], axis=1)
    top = min(cap, 3.3)
    assert mags.max() <= top + 1e-9
    assert mags.max() > 0.9 * top  # the line pulled hard enough to meet the cap
    assert device.over_force == 0
    steps = np.linalg.norm(np.diff(tr["force"], axis=0), axis=1)
    dts = np.diff(tr["t"])
    calm = (tr["flags"][1:] & (protocol.WATCHDOG | protocol.CLAMPED)) == 0
    assert np.all(steps[calm] <= 40.0 * np.minimum(dts[calm], 0.01) + 1e-9)
    assert (tr["flags"] & protocol.CLAMPED).any()


def test_loss_duplicates_reordering_and_delay_never_spike_the_force(make_sky) -> None:
    sky = make_sky(wind_speed=8.0)
    sky.hub.set_prefs(0, force_cap=2.0)
    imp = Impairment(drop=0.3, duplicate=0.2, reorder=0.2, delay_s=0.005, jitter_s=0.005, seed=3)
    device = SimDevice("circle")
    d, th = sky.fly(device, 4.0, impairment=imp)
    th.join()
    tr = d.trace.arrays()
    mags = np.linalg.norm(tr["force"], axis=1)
    assert mags.max() <= 2.0 + 1e-9
    assert device.over_force == 0
    stats = d.stats()
    assert stats["dropped"].get("stale", 0) > 10  # overtaken and duplicated commands ignored
    later = tr["t"] > tr["t"][0] + 1.5
    # Through all that the line is still felt: the watchdog trips now and then (a run of lost
    # or late commands), not most of the time.
    assert (tr["flags"][later] & protocol.WATCHDOG == 0).mean() > 0.7
    assert mags[later].max() > 1.0
    steps = np.linalg.norm(np.diff(tr["force"], axis=0), axis=1)
    dts = np.diff(tr["t"])
    calm = (tr["flags"][1:] & (protocol.WATCHDOG | protocol.CLAMPED)) == 0
    assert np.all(steps[calm] <= 40.0 * np.minimum(dts[calm], 0.01) + 1e-9)


def _daemon_process(port: int, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "app.cli", "device", "--backend", "sim",
         "--server", f"127.0.0.1:{port}", "--seconds", "60", *extra],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )  # fmt: skip


def test_a_killed_daemon_is_shown_lost_within_150_ms_and_the_hand_freezes(make_sky) -> None:
    sky = make_sky()
    proc = _daemon_process(sky.hub.port, "--script", "circle")
    try:
        assert wait_for(lambda: paired(sky), 20.0)
        time.sleep(0.5)
        moving = [sky.world.snapshot().kites[0].hand.copy()]
        time.sleep(0.2)
        moving.append(sky.world.snapshot().kites[0].hand.copy())
        assert np.linalg.norm(moving[1] - moving[0]) > 1e-3  # it was steering
        proc.send_signal(signal.SIGKILL)
        killed = time.monotonic()
        proc.wait(5)
        assert wait_for(lambda: sky.hub.devices()[0].lost, 1.0)
        seen = time.monotonic() - killed
        told = [t for t, kind, m in sky.events if "lost" in m]
        assert told and told[0] - killed <= 0.15, f"told {told[0] - killed:.3f} s after"
        assert seen <= 0.2
        time.sleep(0.05)
        a = sky.world.snapshot().kites[0].hand.copy()
        time.sleep(0.5)
        b = sky.world.snapshot().kites[0].hand.copy()
        assert np.array_equal(a, b)
    finally:
        proc.kill()
        proc.wait(5)


SERVER = """
import sys, time
from app.world import World, Settings
from app.device.hub import DeviceHub
w = World(Settings(wind_speed=6.0)); w.run_blocks(1); w.start()
hub = DeviceHub(w, port=int(sys.argv[1])); hub.start()
print("ready", flush=True)
time.sleep(60)
"""


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_a_killed_server_leaves_the_device_without_force_within_50_ms() -> None:
    from app.device.daemon import Daemon

    port = _free_udp_port()
    server = subprocess.Popen(
        [sys.executable, "-c", SERVER, str(port)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert server.stdout is not None and server.stdout.readline().strip() == "ready"
        d = Daemon(SimDevice("hold"), server=("127.0.0.1", port), trace=True)
        import threading

        th = threading.Thread(target=d.run, args=(6.0,), daemon=True)
        th.start()
        assert wait_for(
            lambda: d.servo is not None and bool(np.linalg.norm(d.servo.force) > 1.0), 10.0
        )
        time.sleep(0.3)
        server.send_signal(signal.SIGKILL)
        killed = time.monotonic()
        server.wait(5)
        time.sleep(0.3)
        d.stop()
        th.join(5)
        assert d.trace is not None
        tr = d.trace.arrays()
        mags = np.linalg.norm(tr["force"], axis=1)
        assert mags[tr["t"] < killed].max() > 1.0
        after = tr["t"] >= killed + 0.05
        assert after.sum() > 100
        assert mags[after].max() < 0.01, f"{mags[after].max():.3f} N 50 ms after the kill"
    finally:
        server.kill()
        server.wait(5)


def test_bad_packets_are_counted_and_the_hub_flies_on(make_sky) -> None:
    sky = make_sky()
    d, th = sky.fly(SimDevice("hold"), 4.0)
    assert wait_for(lambda: paired(sky), 5.0)
    rng = random.Random(11)
    good = protocol.encode(protocol.State(1, 1, 1, 0.0, ZERO, ZERO, 0, 0.0, ZERO, 0, "", 0.0, 1e3))
    raw = msgspec.msgpack.decode(good)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        for i in range(1200):
            kind = i % 6
            if kind == 0:
                data = bytes(rng.randrange(256) for _ in range(rng.randrange(0, 80)))
            elif kind == 1:
                data = b"\x00" * (protocol.MAX_PACKET + rng.randrange(1, 900))
            elif kind == 2:
                data = msgspec.msgpack.encode(["state", 99, *raw[2:]])
            elif kind == 3:
                bad = list(raw)
                bad[5] = [math.nan, 0.0, 0.0]
                data = msgspec.msgpack.encode(bad)
            elif kind == 4:
                data = good[: rng.randrange(1, len(good))]
            else:  # a state for the paired device's session, from another address: spoofed
                bad = list(raw)
                bad[2] = sky.hub.devices()[0].session
                data = msgspec.msgpack.encode(bad)
            s.sendto(data, ("127.0.0.1", sky.hub.port))
            if i % 100 == 0:
                time.sleep(0.01)
    cmds_before = d.cmds
    time.sleep(0.5)
    assert sky.hub._thread is not None and sky.hub._thread.is_alive()
    assert d.cmds > cmds_before  # still served
    counts = sky.hub.dropped.counts
    assert sum(counts.values()) >= 1200 * 0.95  # loopback may drop a few under load
    for reason in ("malformed", "oversized", "version", "non-finite", "session"):
        assert counts.get(reason, 0) > 0, counts
    th.join()


def test_pairing_rules(make_sky) -> None:
    sky = make_sky()
    sky.world.add_kite()
    _, th1 = sky.fly(SimDevice("hold"), 3.0, kite=1)
    assert wait_for(lambda: paired(sky), 5.0)
    assert sky.hub.devices()[0].kite == 1
    lines: list[str] = []
    d2, th2 = sky.fly(SimDevice("hold"), 1.5, kite=1, log=lines.append)
    th2.join()
    assert d2.paired_kite is None and any("already has a device" in x for x in lines)
    # A free kite pairs without a code on loopback; a code pairs its kite; off loopback a code
    # is needed (the hub's rule, asked with a made-up remote address).
    hello = protocol.Hello(
        1, 1, 0.0, "sim", "x", 3.3, 0.88, 0.5, 0.002, (-1.0, -1.0, -1.0), (1.0, 1.0, 1.0), 1e3
    )
    assert sky.hub._pick_kite(hello, ("127.0.0.1", 5)) == 0
    with pytest.raises(PermissionError, match="pairing code"):
        sky.hub._pick_kite(hello, ("10.1.2.3", 5))
    coded = msgspec.structs.replace(hello, code=sky.hub.code(0))
    assert sky.hub._pick_kite(coded, ("10.1.2.3", 5)) == 0
    with pytest.raises(ValueError, match="pairing code"):
        sky.hub._pick_kite(msgspec.structs.replace(hello, code="000000x"), ("10.1.2.3", 5))
    th1.join()


def test_the_reel_buttons_move_the_line_and_it_keeps_its_length(make_sky) -> None:
    sky = make_sky(line_length=20.0)
    _, th = sky.fly(SimDevice("reel"), 4.0)  # REEL_OUT for 2 s of every 6
    th.join()
    time.sleep(0.3)
    k = sky.world.snapshot().kites[0]
    assert k.line_length == pytest.approx(20.0 + 2.0 * 2.0, abs=0.6)
    assert sky.world.kite_settings(0).line_length == pytest.approx(k.line_length, abs=0.05)


def test_recentre_makes_the_present_position_home(make_sky) -> None:
    sky = make_sky()
    _, th = sky.fly(SimDevice(lambda t: np.array([30.0, 0.0, 0.0]), grip=3000.0), 2.5)
    assert wait_for(lambda: paired(sky), 5.0)
    time.sleep(0.8)
    sky.hub.recentre(0)
    time.sleep(0.5)
    hand = sky.world.snapshot().kites[0].hand
    assert np.linalg.norm(hand[:2] - sky.world.hand_home(0)[:2]) < 0.05
    th.join()


def test_ctrl_c_ramps_down_and_says_bye(make_sky) -> None:
    sky = make_sky(wind_speed=6.0)
    proc = _daemon_process(sky.hub.port)
    try:
        assert wait_for(lambda: paired(sky) and sky.hub.devices()[0].force_n > 0.5, 20.0)
        proc.send_signal(signal.SIGINT)
        assert proc.wait(5) == 0
        assert wait_for(lambda: not sky.hub.devices(), 1.0)  # its bye unpaired it at once
        assert any("left" in m for _, _, m in sky.events)
    finally:
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait(5)


def test_a_stopped_physics_silences_the_device_instead_of_holding_a_stale_pull(make_sky) -> None:
    sky = make_sky(wind_speed=6.0)
    d, th = sky.fly(SimDevice("hold"), 4.0)
    assert wait_for(lambda: d.servo is not None and bool(np.linalg.norm(d.servo.force) > 0.5), 8.0)
    sky.world.stop()  # the physics thread ends (a crash would look the same to the hub)
    stopped = time.monotonic()
    th.join()
    assert d.trace is not None
    tr = d.trace.arrays()
    mags = np.linalg.norm(tr["force"], axis=1)
    late = tr["t"] > stopped + 0.25 + 0.04 + 0.02  # MODEL_STALE + ttl + the ramp-down
    assert late.sum() > 100 and mags[late].max() == 0.0


def test_removing_the_kite_unpairs_its_device(make_sky) -> None:
    sky = make_sky(wind_speed=6.0)
    sky.world.add_kite()
    lines: list[str] = []
    d, th = sky.fly(SimDevice("hold"), 4.0, kite=1, log=lines.append)
    assert wait_for(lambda: d.servo is not None and bool(np.linalg.norm(d.servo.force) > 0.3), 8.0)
    sky.world.remove_kite(1)
    removed = time.monotonic()
    assert wait_for(lambda: not sky.hub.devices(), 2.0)
    th.join()
    assert any("kite was removed" in x for x in lines)
    assert d.trace is not None
    tr = d.trace.arrays()
    late = tr["t"] > removed + 0.2
    assert np.linalg.norm(tr["force"][late], axis=1).max() == 0.0


def test_the_tug_button_tugs_and_only_the_device_steers_its_kite(make_sky) -> None:
    sky = make_sky()
    tug_at = [math.inf]
    device = SimDevice("hold", buttons=lambda t: protocol.TUG if t >= tug_at[0] else 0)
    _, th = sky.fly(device, 3.0)
    assert wait_for(lambda: paired(sky), 5.0)
    with pytest.raises(PermissionError, match="device"):
        sky.world.set_hand((0.0, 0.0, 1.5), 0)  # a browser's drag is refused
    home_x = float(sky.world.snapshot().kites[0].hand[0])
    tug_at[0] = device._t
    upwind = 0.0
    end = time.monotonic() + 1.0
    while time.monotonic() < end:
        upwind = max(upwind, home_x - float(sky.world.snapshot().kites[0].hand[0]))
        time.sleep(0.005)
    th.join()
    assert upwind > 0.5  # TUG_DISTANCE (1 m) upwind at the tug's height
