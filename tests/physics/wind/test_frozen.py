"""``FrozenWind``: a held snapshot of a wind, scaled to any speed, answers the Wind protocol."""

from __future__ import annotations

import numpy as np
import pytest

from physics import terrain, wind
from physics.wind import fluid, frozen

PTS = np.array([[5.0, 1.0, 12.0], [20.0, -3.0, 4.0], [-2.0, 0.0, 30.0]])


@pytest.fixture(scope="module")
def hill() -> fluid.FluidWind:
    d = fluid.domain_for_line(30.0, 8)
    fw = fluid.FluidWind(fluid.FluidParams(speed=4.0), d, terrain.make("hill", d.extent_xy))
    fw.spin_up(5.0)
    return fw


def test_a_frozen_fluid_is_the_fluid_now_and_scales_with_its_speed(hill):
    held = frozen.FrozenWind(hill)
    assert isinstance(held, wind.Wind)
    now = hill.sample(PTS, hill.state.t)
    np.testing.assert_allclose(held.sample(PTS, 0.0), now, atol=1e-12)
    np.testing.assert_allclose(held.sample(PTS, 123.0), now, atol=1e-12)  # it does not evolve
    assert held.retune(10.0, hill.direction_deg) and held.mean_speed == 10.0
    np.testing.assert_allclose(held.sample(PTS, 0.0), 2.5 * now, atol=1e-12)
    assert held.terrain() is hill.terrain() and held.heading_deg == hill.heading_deg
    assert not held.retune(5.0, 90.0) and held.mean_speed == 10.0  # the terrain's direction
    held.advance(0.0, 1.0)
    assert held.notices() == []


def test_a_frozen_analytic_wind_is_the_same_wind_and_takes_a_pulse():
    src = wind.AnalyticWind(6.0, 30.0, "log")
    held = frozen.FrozenWind(src)
    np.testing.assert_allclose(held.sample(PTS, 0.0), src.sample(PTS, 0.0), atol=1e-12)
    held.set_pulse(np.array([0.0, 2.0, 0.0]), 1.0, 2.0)
    gust = held.sample(PTS, 1.5) - held.sample(PTS, 0.5)
    np.testing.assert_allclose(gust, np.tile([0.0, 2.0, 0.0], (3, 1)), atol=1e-12)


def test_a_frozen_wind_needs_a_moving_source_and_a_real_speed():
    with pytest.raises(ValueError, match="mean speed > 0"):
        frozen.FrozenWind(wind.AnalyticWind(0.0))
    held = frozen.FrozenWind(wind.AnalyticWind(3.0))
    with pytest.raises(ValueError, match="wind speed"):
        held.retune(-1.0, 0.0)
