"""``sim.advance_rows``: a flight's log from one compiled call is the log of a call of
``sim.advance`` per row, bit for bit; and a time step is judged by the fastest wind it meets."""

from __future__ import annotations

import math

import numpy as np
import pytest

from physics import flight, shapes, sim, wind
from physics.wind import gusts


class _Evolving(wind.AnalyticWind):
    """The same wind, said to evolve: physics.flight.fly then calls advance once a row."""

    evolves = True


def _both(
    name: str, w: type[wind.AnalyticWind], plan: flight.FlightPlan, speed: float, gust: float
):
    params = sim.SimParams(kites=(shapes.load(name),))
    base = w(speed)
    air = gusts.GustyWind(base, intensity=gust, seed=4) if gust else base
    return flight.fly(params, air, plan)


@pytest.mark.parametrize(
    ("name", "speed", "gust", "reel"),
    [("rectangular", 5.0, 0.1, 0.0), ("hata", 6.0, 0.05, 0.5), ("diamond", 3.0, 0.0, -0.3)],
)
def test_one_call_logs_what_a_call_per_row_does(name, speed, gust, reel) -> None:
    plan = flight.FlightPlan(seconds=4.0, reel_rate=reel)
    one = _both(name, wind.AnalyticWind, plan, speed, gust)
    rows = _both(name, _Evolving, plan, speed, gust)
    assert one.log.shape == rows.log.shape == (400, len(flight.COLUMNS))
    np.testing.assert_array_equal(one.log, rows.log)
    for f in ("kite_pos", "kite_quat", "node_pos", "node_vel", "tension_peak", "projection_iters"):
        np.testing.assert_array_equal(getattr(one.state, f), getattr(rows.state, f), err_msg=f)
    _same_summary(one.summary, rows.summary)


def test_a_tumble_ends_both_logs_at_the_same_row() -> None:
    # Flung into a spin in its own plane at 1.5 × the spin limit (tests/physics/test_robustness.py):
    # it tumbles at once; the log ends before the row it tumbled in.
    params = sim.SimParams(kites=(shapes.load("rectangular"),))
    logs = []
    for w in (wind.AnalyticWind(5.0), _Evolving(5.0)):
        st = sim.initial_state(params)
        st.kite_omega[0, 2] = 1.5 * sim.SPIN_LIMIT
        logs.append(flight.fly(params, w, flight.FlightPlan(seconds=2.0), st))
    one, rows = logs
    assert one.summary["status"] == rows.summary["status"] == "tumbled"
    assert len(one.log) == len(rows.log) < 200
    np.testing.assert_array_equal(one.log, rows.log)
    _same_summary(one.summary, rows.summary)


def _same_summary(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for k in a:
        same = a[k] == b[k] or (isinstance(a[k], float) and math.isnan(a[k]) and math.isnan(b[k]))
        assert same, (k, a[k], b[k])


def test_advance_rows_refuses_what_it_cannot_do() -> None:
    params = sim.SimParams(kites=(shapes.load("rectangular"),))
    st = sim.initial_state(params)
    hold = sim.Inputs.hold(st)
    w = wind.AnalyticWind(5.0)
    with pytest.raises(ValueError, match="rows and steps_per_row"):
        sim.advance_rows(params, st, hold, 1e-3, w, 0, 10)
    with pytest.raises(ValueError, match="there is no kite 1"):
        sim.advance_rows(params, st, hold, 1e-3, w, 1, 10, kite_index=1)
    bad = sim.Inputs.hold(st)
    bad.reel_rate[:] = math.nan
    with pytest.raises(ValueError, match="finite"):
        sim.advance_rows(params, st, bad, 1e-3, w, 1, 10)
    assert st.time == 0.0  # nothing was flown


def test_a_step_is_judged_by_the_fastest_wind_it_meets() -> None:
    params = sim.SimParams(kites=(shapes.load("rectangular"),))
    light = sim.dt_bound(params, 5.0).dt
    strong = sim.dt_bound(params, sim.WIND_SPEED_MAX).dt
    assert light > 1.5 * strong  # the aerodynamic rates grow with the airspeed
    dt = 0.5 * (light + strong)
    st = sim.initial_state(params)
    sim.advance(params, st, sim.Inputs.hold(st), dt, wind.AnalyticWind(4.0), 5)
    with pytest.raises(ValueError, match="stability bound"):
        sim.advance(params, st, sim.Inputs.hold(st), dt, wind.AnalyticWind(12.0), 5)
    gusty = gusts.GustyWind(wind.AnalyticWind(4.0), intensity=1.0, seed=1)  # gusts past 12 m/s
    assert wind.top_speed(gusty.field()) > 12.0
    with pytest.raises(ValueError, match="stability bound"):
        sim.advance(params, st, sim.Inputs.hold(st), dt, gusty, 5)


def test_top_speed_bounds_every_point_of_the_wind() -> None:
    uniform = wind.AnalyticWind(6.0)
    assert wind.top_speed(uniform.field()) == pytest.approx(6.0)
    log = wind.AnalyticWind(6.0, 0.0, "log", 10.0, 0.03)
    top = wind.top_speed(log.field())
    assert top == pytest.approx(6.0 * math.log(250.0 / 0.03) / math.log(10.0 / 0.03))
    gusty = gusts.GustyWind(log, intensity=0.2, seed=2)
    pts = np.random.default_rng(0).uniform([-50, -50, 0], [250, 50, 250], size=(4000, 3))
    for t in (0.0, 7.0, 31.0):
        assert np.linalg.norm(gusty.sample(pts, t), axis=1).max() <= wind.top_speed(gusty.field())
    uniform.set_pulse(np.array([0.0, 3.0, 4.0]), 1.0, 2.0)
    assert wind.top_speed(uniform.field()) == pytest.approx(11.0)
