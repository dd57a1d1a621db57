"""Strings and tails: the hanging line against the catenary, the projection's invariants."""

import math

import numpy as np
import pytest

from physics import tether


def _hang(span=30.0, sag=1.0, mu=2e-3, n_seg=100, steps=12000, dt=1e-3, g=9.81):
    """Settle a line pinned at both ends (no air) and read its tensions from the projection.

    12 s is settled: measured, every figure the test reads (H, its spread along the line, the end
    tensions, the sag) is the same to 1e-5 relative as after 30 s."""
    _, _, arc = tether.catenary(span, sag, mu * g)
    n = n_seg + 1
    rest = arc / n_seg
    pos = np.zeros((n, 3))
    pos[:, 0] = np.linspace(0, span, n)
    # Start on a parabola of the right sag, slightly slack, so the settling is short.
    x = pos[:, 0] - span / 2
    pos[:, 2] = 100.0 - sag * (1 - (2 * x / span) ** 2)
    vel = np.zeros_like(pos)
    mass = np.full(n, mu * rest)
    inv = 1.0 / mass
    inv[0] = inv[-1] = 0.0
    lam = np.zeros(n_seg)
    for _ in range(steps):
        start = pos.copy()
        vel[1:-1, 2] -= g * dt
        vel *= 0.999  # settling only (non-physical damping, test-local)
        pos[1:-1] += vel[1:-1] * dt
        tether.project(pos, inv, 0, n, rest, 20, 1e-12, lam)
        vel = (pos - start) / dt
    lengths = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    tension = np.array([tether.segment_tension(lam[j], rest, lengths[j], dt) for j in range(n_seg)])
    seg = np.diff(pos, axis=0) / lengths[:, None]
    return pos, tension, seg


def test_hanging_line_matches_the_catenary():
    h_ref, end_ref, _ = tether.catenary(30.0, 1.0, 2e-3 * 9.81)
    assert h_ref == pytest.approx(2.2105, abs=5e-4)
    assert end_ref == pytest.approx(2.2301, abs=5e-4)
    pos, tension, seg = _hang()
    horizontal = tension * seg[:, 0]
    # 0.5 %: the tolerance; the 100-segment discretisation error is ~1e-4.
    assert np.median(horizontal) == pytest.approx(h_ref, rel=5e-3)
    assert np.ptp(horizontal) < 5e-3 * h_ref  # H is constant along a static catenary
    assert tension[0] == pytest.approx(end_ref, rel=5e-3)
    assert tension[-1] == pytest.approx(end_ref, rel=5e-3)
    assert 100.0 - pos[50, 2] == pytest.approx(1.0, rel=5e-3)


def test_projection_conserves_momentum_internal_forces_sum_to_zero():
    rng = np.random.default_rng(3)
    n = 40
    pos = np.cumsum(rng.normal(size=(n, 3)), axis=0)
    mass = rng.uniform(0.5, 2.0, n)
    before = (mass[:, None] * pos).sum(axis=0)
    lam = np.zeros(n - 1)
    tether.project(pos, 1 / mass, 0, n, 0.5, 50, 1e-12, lam)
    after = (mass[:, None] * pos).sum(axis=0)
    np.testing.assert_allclose(after, before, atol=1e-9)
    lengths = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    assert np.all(lengths <= 0.5 * (1 + 1e-9))


def test_projection_is_idempotent():
    rng = np.random.default_rng(5)
    pos = np.cumsum(rng.normal(size=(30, 3)), axis=0)
    inv = np.ones(30)
    lam = np.zeros(29)
    tether.project(pos, inv, 0, 30, 0.4, 50, 1e-13, lam)
    again = pos.copy()
    tether.project(again, inv, 0, 30, 0.4, 50, 1e-13, lam)
    np.testing.assert_allclose(again, pos, atol=1e-12)
    assert not lam.any()  # nothing left to pull


def test_slack_line_does_not_push():
    pos = np.zeros((11, 3))
    pos[:, 0] = np.linspace(0, 5, 11)  # segments of 0.5 m, rest length 1 m: slack
    lam = np.zeros(10)
    moved = pos.copy()
    tether.project(moved, np.ones(11), 0, 11, 1.0, 10, 1e-12, lam)
    np.testing.assert_array_equal(moved, pos)
    assert np.all(lam == 0)


def test_line_drag_only_from_the_cross_flow():
    n = 5
    pos = np.zeros((n, 3))
    pos[:, 0] = np.arange(n)  # a line along x
    vel = np.zeros_like(pos)
    wind = np.tile([3.0, 0.0, 0.0], (n, 1))  # flow along the line
    out = np.zeros_like(pos)
    ones = np.ones(n)
    tether.node_forces(
        pos, vel, wind, ones * 0, ones * 1e-3, 1.0, 0, n, tether.DRAG_CROSS, 1.225, 9.81, out
    )
    np.testing.assert_allclose(out, 0, atol=1e-15)
    wind[:] = [0.0, 3.0, 0.0]  # across the line
    tether.node_forces(
        pos, vel, wind, ones * 0, ones * 1e-3, 1.0, 0, n, tether.DRAG_CROSS, 1.225, 9.81, out
    )
    np.testing.assert_allclose(out[:, 1], 0.5 * 1.225 * 1e-3 * 9.0, rtol=1e-12)


def test_tail_drag_sees_the_whole_flow_and_gravity():
    pos = np.zeros((3, 3))
    pos[:, 0] = [0, 1, 2]
    out = np.zeros_like(pos)
    wind = np.tile([2.0, 0.0, 0.0], (3, 1))
    m = np.full(3, 0.01)
    tether.node_forces(
        pos,
        np.zeros_like(pos),
        wind,
        m,
        np.full(3, 0.04),
        0.25,
        0,
        3,
        tether.DRAG_FULL,
        1.2,
        9.81,
        out,
    )
    np.testing.assert_allclose(out[:, 0], 0.5 * 1.2 * 0.25 * 0.04 * 4.0)
    np.testing.assert_allclose(out[:, 2], -0.01 * 9.81)


def test_catenary_helper_shallow_limit():
    # Shallow sag: H ≈ w L² / (8 s).
    h, _, _ = tether.catenary(100.0, 0.1, 1.0)
    assert h == pytest.approx(100.0**2 / 0.8, rel=1e-3)
    assert math.isfinite(h)
