"""Analytic winds and the WindField sampler."""

import math

import numpy as np
import pytest

from physics import wind


def test_uniform_wind_everywhere_along_its_direction():
    w = wind.AnalyticWind(speed=4.0, direction_deg=90.0)
    pts = np.random.default_rng(1).uniform(-50, 50, (20, 3))
    np.testing.assert_allclose(w.sample(pts, 3.0), np.tile([0.0, 4.0, 0.0], (20, 1)), atol=1e-12)


def test_log_law_matches_its_formula():
    w = wind.AnalyticWind(speed=5.0, profile="log", z_ref=10.0, z0=0.03)
    z = np.array([0.01, 0.03, 0.5, 2.0, 10.0, 40.0])
    pts = np.column_stack([np.zeros_like(z), np.zeros_like(z), z])
    u = w.sample(pts, 0.0)[:, 0]
    expected = np.where(z > 0.03, 5.0 * np.log(z / 0.03) / math.log(10 / 0.03), 0.0)
    np.testing.assert_allclose(u, expected, rtol=1e-12)
    np.testing.assert_allclose(wind.log_law(z, 5.0, 10.0, 0.03), expected, rtol=1e-12)
    assert u[4] == pytest.approx(5.0)


def test_pulse_is_timed():
    w = wind.AnalyticWind(speed=5.0)
    w.set_pulse(np.array([0.0, 2.0, 0.0]), 1.0, 2.0)
    p = np.zeros((1, 3))
    assert w.sample(p, 0.5)[0, 1] == 0.0
    assert w.sample(p, 1.5)[0, 1] == 2.0
    assert w.sample(p, 2.0)[0, 1] == 0.0


def test_grid_sampling_reproduces_a_linear_field_and_blends_in_time():
    nx, ny, nz = 5, 4, 6
    h = np.array([2.0, 3.0, 1.5])
    o = np.array([-1.0, 2.0, 0.0])
    idx = np.stack(np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"), -1)
    x = o + idx * h
    a = np.array([[0.3, -0.2, 0.1], [0.05, 0.4, -0.3], [0.2, 0.1, 0.7]])
    g0 = x @ a.T + 1.0
    g1 = 2 * g0
    meta = np.array([*o, *h, 10.0, 11.0])
    f = wind.make_field(wind.PROFILE_GRID, 0.0, 0.0, grid0=g0, grid1=g1, grid_meta=meta)
    pts = o + np.random.default_rng(2).uniform(0, 1, (50, 3)) * h * (np.array([nx, ny, nz]) - 1)
    np.testing.assert_allclose(wind.sample_field(f, pts, 10.0), pts @ a.T + 1.0, atol=1e-12)
    np.testing.assert_allclose(wind.sample_field(f, pts, 10.5), 1.5 * (pts @ a.T + 1.0), atol=1e-12)


def test_bad_wind_parameters_are_named():
    with pytest.raises(ValueError, match="speed"):
        wind.AnalyticWind(speed=-1)
    with pytest.raises(ValueError, match="profile"):
        wind.AnalyticWind(profile="cubic")
    with pytest.raises(ValueError, match="z0"):
        wind.AnalyticWind(profile="log", z0=0)
    with pytest.raises(ValueError, match="unknown wind model"):
        wind.make("storm")


def test_grid_field_turns_with_the_wind_direction():
    # A grid in its own frame (+x downwind) sampled with the wind toward 90°: the world field is
    # the grid's field turned by 90° about z (points and velocities alike).
    rng = np.random.default_rng(4)
    g = rng.normal(size=(4, 5, 3, 3))
    meta = np.array([-3.0, -4.0, 0.0, 2.0, 2.0, 1.0, 0.0, 1.0])
    f0 = wind.make_field(wind.PROFILE_GRID, 5.0, 0.0, grid0=g, grid_meta=meta)
    f90 = wind.make_field(wind.PROFILE_GRID, 5.0, 90.0, grid0=g, grid_meta=meta)
    local = rng.uniform([-3, -4, 0], [3, 4, 2], (30, 3))
    rot = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    np.testing.assert_allclose(
        wind.sample_field(f90, local @ rot.T, 0.0),
        wind.sample_field(f0, local, 0.0) @ rot.T,
        atol=1e-12,
    )
