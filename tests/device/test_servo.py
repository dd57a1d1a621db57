"""The servo's force law and its safety limits, tick by tick on a synthetic clock."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from msgspec.structs import replace

from app.device import protocol, servo

DT = 1e-3
FAULTS = protocol.WATCHDOG | protocol.OFF | protocol.DEVICE_ERROR | protocol.PARKED


def cmd(
    seq: int = 1,
    t_echo: float = 0.0,
    anchor: tuple[float, float, float] = (0.0, 0.0, -30.0),
    ref: tuple[float, float, float] = (0.0, 0.0, 0.0),
    stiffness: float = 0.2,
    rest: float = 25.0,
    damping: float = 0.0,
    beta_f: float = 1.0,
    force_cap: float = 3.3,
    slew: float = 1e4,
    ttl: float = 0.04,
    enabled: bool = True,
    ref_vel: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> protocol.Cmd:
    return protocol.Cmd(
        v=1,
        session=1,
        seq=seq,
        t=0.0,
        echo_seq=0,
        echo_t=t_echo,
        ttl=ttl,
        anchor=anchor,
        ref=ref,
        ref_vel=ref_vel,
        stiffness=stiffness,
        rest=rest,
        damping=damping,
        beta_f=beta_f,
        force_cap=force_cap,
        slew=slew,
        enabled=enabled,
    )


def still(pos: tuple[float, float, float] = (0.0, 0.0, 0.0), **kw) -> servo.Reading:
    return servo.Reading(np.asarray(pos, dtype=float), np.zeros(3), **kw)


def run(
    sv: servo.Servo,
    seconds: float,
    t0: float,
    reading: servo.Reading,
    feed: protocol.Cmd | None = None,
) -> tuple[float, np.ndarray, np.ndarray]:
    """Tick for ``seconds`` from t0, feeding a fresh copy of ``feed`` every tick (a live server):
    the end time, forces (n, 3) N and flags (n,)."""
    n = round(seconds / DT)
    forces, flags = np.zeros((n, 3)), np.zeros(n, dtype=int)
    t = t0
    for i in range(n):
        t = t0 + (i + 1) * DT
        if feed is not None:
            sv.accept(replace(feed, seq=sv.cmd_seq + 1, echo_t=t), t)
        out = sv.tick(t, reading)
        forces[i], flags[i] = out.force, out.flags
    return t, forces, flags


def ramped(config: servo.Config | None = None, feed: protocol.Cmd | None = None) -> servo.Servo:
    """A servo past its first ramp-in under ``feed``."""
    sv = servo.Servo(config=config)
    run(sv, 1.2, 0.0, still(), feed or cmd())
    return sv


def test_no_limit_renders_beta_f_times_the_spring_exactly() -> None:
    # k (|a - x| - r) = 0.2 N/mm × (30 - 25) mm = 1 N toward the anchor (−z), times βF.
    for beta in (0.3, 1.0, 1.7):
        c = cmd(beta_f=beta, stiffness=0.2)
        sv = ramped(feed=c)
        _, f, flags = run(sv, 0.1, 1.2, still(), c)
        assert np.allclose(f[-1], [0.0, 0.0, -beta * 1.0], rtol=1e-12, atol=1e-12)
        assert flags[-1] == 0


def test_the_force_follows_the_position_through_the_spring_and_damping() -> None:
    # x = (0, 0, -2): length 28 mm → 0.2 × 3 = 0.6 N; moving away from the anchor at 10 mm/s
    # (v_z = +10) adds c × 10 = 0.02 N at c = 0.002 N·s/mm, the Touch's damping limit.
    r = servo.Reading(np.array([0.0, 0.0, -2.0]), np.array([0.0, 0.0, 10.0]))
    c = cmd(damping=0.002)
    _, f, flags = run(ramped(feed=c), 0.2, 1.2, r, c)
    assert f[-1] == pytest.approx([0.0, 0.0, -0.62], abs=1e-9)
    assert flags[-1] == 0
    # Twice the limit renders the limit, flagged.
    c = cmd(damping=0.004)
    _, f, flags = run(ramped(feed=c), 0.2, 1.2, r, c)
    assert f[-1] == pytest.approx([0.0, 0.0, -0.62], abs=1e-9)
    assert flags[-1] & protocol.STIFFNESS


def test_a_slack_line_does_not_push() -> None:
    c = cmd(rest=40.0)  # 30 mm from the anchor, rest 40: slack
    sv = ramped(feed=c)
    _, f, _ = run(sv, 0.1, 1.2, still(), c)
    assert np.all(f == 0.0)


def test_the_cap_holds_and_is_flagged() -> None:
    big = cmd(stiffness=0.4, rest=10.0)  # 8 N asked
    for cap, expect in ((1.0, 1.0), (3.3, 3.3), (9.0, 3.3)):  # never above the device's 3.3 N
        c = replace(big, force_cap=cap)
        sv = ramped(feed=c)
        _, f, flags = run(sv, 0.2, 1.2, still(), c)
        mags = np.linalg.norm(f, axis=1)
        assert mags.max() <= expect + 1e-12
        assert mags[-1] == pytest.approx(expect)
        assert flags[-1] & protocol.CLAMPED


def test_the_stiffness_limit_keeps_the_physics_force_at_the_reference() -> None:
    # 5 N/mm × βF 1 is 10× the Touch's 0.5 N/mm: at ref the force is still k (30 - r) = 1 N,
    # and 1 mm away it changes by 0.5 N, not 5 N.
    c = cmd(stiffness=5.0, rest=29.8)
    sv = ramped(feed=c)
    _, f, flags = run(sv, 0.2, 1.2, still(), c)
    assert np.linalg.norm(f[-1]) == pytest.approx(1.0)
    assert flags[-1] == 0  # there the limit changes nothing
    _, f, flags = run(sv, 0.3, 1.4, still((0.0, 0.0, 1.0)), c)  # 1 mm farther from the anchor
    assert np.linalg.norm(f[-1]) == pytest.approx(1.5)  # the unlimited spring: 6 N
    assert flags[-1] & protocol.STIFFNESS


def test_the_slew_limit_bounds_every_change() -> None:
    c0 = cmd(slew=20.0, rest=30.0)  # no force
    sv = ramped(feed=c0)
    c1 = replace(c0, rest=20.0)  # 2 N at once
    _, f, flags = run(sv, 0.2, 1.2, still(), c1)
    steps = np.linalg.norm(np.diff(f, axis=0), axis=1)
    assert steps.max() <= 20.0 * DT + 1e-12
    assert flags[0] & protocol.SLEW
    assert np.linalg.norm(f[-1]) == pytest.approx(2.0)  # it gets there (100 ms at 20 N/s)


@pytest.mark.parametrize(
    "fault",
    ["silence", "gone", "error", "parked", "deadman", "off"],
)
def test_every_fault_ramps_the_force_to_zero_fast_and_back_in_slowly(fault: str) -> None:
    c = cmd(stiffness=0.4, rest=22.0)  # 3.2 N
    cfg = servo.Config(deadman=True)
    sv = ramped(cfg, c)
    assert np.linalg.norm(sv.force) == pytest.approx(3.2)
    reading, feed = still(), c
    if fault == "silence":
        feed = None  # the server stops talking: the command's ttl runs out
    elif fault == "gone":
        sv.server_gone("port closed")
        feed = None
    elif fault == "error":
        reading = still(error="warm motors")
    elif fault == "parked":
        reading = still(parked=True)
    elif fault == "deadman":
        reading = still(deadman=False)
    else:
        feed = replace(c, enabled=False)
    t, f, flags = run(sv, 0.1, 1.2, reading, feed)
    mags = np.linalg.norm(f, axis=1)
    ttl = c.ttl if fault == "silence" else 0.0
    zero_by = ttl + cfg.ramp_down_s + 2 * DT
    assert mags[round(zero_by / DT) :].max() < 0.01
    assert mags[-1] == 0.0
    bit = {
        "silence": protocol.WATCHDOG,
        "gone": protocol.WATCHDOG,
        "error": protocol.DEVICE_ERROR,
        "parked": protocol.PARKED,
        "deadman": protocol.DEADMAN,
        "off": protocol.OFF,
    }[fault]
    assert flags[-1] & bit
    # The fault clears: the force comes back over the ramp-in, never as a step.
    _, f, flags = run(sv, 1.5, t, still(), c)
    mags = np.linalg.norm(f, axis=1)
    back = int(np.argmax(mags >= 3.2 * 0.999))
    assert back * DT >= servo.RAMP_IN_MIN
    assert np.diff(mags).max() <= 3.2 * DT / cfg.ramp_in_s * 1.001 + 1e-12
    assert flags[back + 5] & protocol.RAMPING == 0


def test_stale_duplicate_and_late_commands_are_ignored() -> None:
    sv = servo.Servo()
    assert sv.accept(cmd(seq=5, t_echo=1.0), 1.0)
    assert not sv.accept(cmd(seq=5, t_echo=1.0), 1.001)  # a duplicate
    assert not sv.accept(cmd(seq=4, t_echo=1.0), 1.001)  # overtaken (reordered)
    assert not sv.accept(cmd(seq=6, t_echo=0.9), 1.0)  # answers a state 100 ms old (delayed)
    assert sv.dropped.counts == {"stale": 2, "late": 1}
    assert sv.cmd_seq == 5


def test_the_thermal_budget_falls_back_to_the_continuous_force() -> None:
    c = cmd(stiffness=0.4, rest=20.0)  # 4 N asked: 3.3 N peak
    cfg = servo.Config(thermal_seconds=0.5)
    sv = ramped(cfg, c)
    _, f, flags = run(sv, 3.0, 1.2, still(), c)
    mags = np.linalg.norm(f, axis=1)
    assert mags[-1] == pytest.approx(0.88)
    assert flags[-1] & protocol.THERMAL
    assert np.abs(np.diff(mags)).max() <= c.slew * DT + 1e-9


def test_a_stop_ramps_down_and_stays_down() -> None:
    c = cmd(stiffness=0.4, rest=22.0)
    sv = ramped(feed=c)
    sv.stop()
    _, f, _ = run(sv, 0.5, 1.2, still(), c)  # commands keep coming: still no force
    assert np.linalg.norm(f[round(0.012 / DT) :], axis=1).max() == 0.0


def test_non_finite_readings_count_as_a_device_error() -> None:
    c = cmd()
    sv = ramped(feed=c)
    out = sv.tick(1.3, servo.Reading(np.array([math.nan, 0, 0]), np.zeros(3)))
    assert out.flags & protocol.DEVICE_ERROR
    assert np.all(np.isfinite(out.force))


commands = st.builds(
    lambda k, rest, cap, slew, beta, ax, ay, az: cmd(
        anchor=(ax, ay, az), stiffness=k, rest=rest, force_cap=cap, slew=slew, beta_f=beta
    ),
    st.floats(0.0, 100.0),
    st.floats(-200.0, 200.0),
    st.floats(0.0, 20.0),
    st.floats(1.0, 1e4),
    st.floats(0.0, 10.0),
    st.floats(-100, 100),
    st.floats(-100, 100),
    st.floats(-100, 100),
)


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(commands, st.integers(1, 60)), min_size=1, max_size=6))
def test_random_commands_never_break_the_limits(plan: list[tuple[protocol.Cmd, int]]) -> None:
    """Whatever the server says: |F| ≤ min(cap, 3.3 N), and away from a ramp-down each tick
    changes the force by at most the slew limit."""
    sv = servo.Servo()
    t = 0.0
    last = np.zeros(3)
    for c, ticks in plan:
        for _ in range(ticks):
            t += DT
            sv.accept(replace(c, seq=sv.cmd_seq + 1, echo_t=t), t)
            out = sv.tick(t, still((0.0, 0.0, 0.0)))
            mag = float(np.linalg.norm(out.force))
            assert mag <= min(c.force_cap, 3.3) + 1e-9
            slew = min(c.slew, servo.Config().slew_max)
            if not out.flags & (FAULTS | protocol.CLAMPED):
                # A fault's ramp-down and a lowered cap may cut faster than the slew.
                assert float(np.linalg.norm(out.force - last)) <= slew * DT + 1e-9
            last = out.force
