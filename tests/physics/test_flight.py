"""Whole flights: the paper's observed behaviour and the issue's stability criteria.

Tolerances come from the issue (elevation std < 3°, azimuth std < 2°, recovery within 3°) and from
the paper's observation that a tug makes a kite climb; each flight is a deterministic run.
"""

import math

import numpy as np
import pytest

from physics import flight, shapes, sim, tether, wind
from tests import pool

# One worker for the whole file (an xdist group): under --dist loadgroup each test is handed out
# on its own, and every worker that got one flew the module fixtures' flights (16 of 30 s, 3 of
# 51 s) again.
pytestmark = pytest.mark.xdist_group("physics/test_flight")

PRESETS = ["rectangular", "diamond", "yakko"]
GUST_AT = 40.0
"""s: the side gust starts when the level flight the stability tests read ends."""


def _params(name="rectangular", **kw):
    return sim.SimParams(kites=(shapes.load(name),), **kw)


def _until(f, t_end):
    """The first ``t_end`` s of flight ``f``, with its summary as if it had ended there (a crash
    later on counts: the state's flag is the flight's end's)."""
    log = f.log[f.column("t") <= t_end + 1e-9]
    return flight.Flight(log, flight.summarise(log, f.summary["crashed"]), f.state)


def _joined(a, b):
    """Flight ``a`` continued by flight ``b`` (flown from ``a``'s end state) as one flight."""
    log = np.vstack([a.log, b.log])
    return flight.Flight(log, flight.summarise(log, b.summary["crashed"]), b.state)


def _fly_gusty(name):
    p = _params(name)
    w = wind.AnalyticWind(5.0)
    w.set_pulse(np.array([0.0, 2.0, 0.0]), GUST_AT, GUST_AT + 1.0)
    return flight.fly(p, w, flight.FlightPlan(seconds=GUST_AT + 11.0))


@pytest.fixture(scope="module")
def gusty_flights(request):
    """The presets' gusty flights (below), flown side by side (tests/pool.py)."""
    return pool.fly_all(_fly_gusty, pool.collected(request, "gusty_flight"))


@pytest.fixture(scope="module", params=PRESETS)
def gusty_flight(request, gusty_flights):
    """40 s in level 5 m/s wind, a 1 s side gust of 2 m/s, 10 s to recover: one flight for the
    level-flight tests (its first 40 s, which the gust cannot reach) and the gust test."""
    return request.param, gusty_flights[request.param]


@pytest.fixture
def level_flight(gusty_flight):
    name, f = gusty_flight
    return name, _until(f, GUST_AT)


def _window(f, t0, t1):
    t = f.column("t")
    return (t > t0) & (t <= t1)


def test_each_preset_flies_stably_in_level_wind(level_flight):
    name, f = level_flight
    last10 = _window(f, 30.0, 40.0)
    assert f.column("z")[f.column("t") >= 30.0].min() > 10.0, f"{name} is not airborne after 30 s"
    assert f.summary["elevation_deg_mean"] > 40.0
    assert f.column("elevation_deg")[last10].std() < 3.0
    assert f.column("azimuth_deg")[last10].std() < 2.0
    assert not f.summary["crashed"]
    # The tension is of the order of the dynamic pressure times the area.
    q_s = 0.5 * 1.225 * 25 * shapes.load(name).area
    assert 0.5 * q_s < f.summary["tension_N_mean"] < 2.5 * q_s


def test_symmetric_kite_stays_in_the_symmetry_plane(level_flight):
    _name, f = level_flight
    # Only round-off (1e-16) breaks the symmetry; the launch transient amplifies it to ~1 mm at
    # most. A real lateral asymmetry (a wrong sign, a one-sided force) shows up as metres.
    assert np.abs(f.column("y")).max() < 1e-2
    assert np.abs(f.column("roll_deg")).max() < 0.1
    assert np.abs(f.column("yaw_deg")).max() < 0.1


def test_recovers_from_a_side_gust(gusty_flight):
    name, f = gusty_flight
    az = f.column("azimuth_deg")
    before = az[_window(f, GUST_AT - 1.0, GUST_AT)].mean()
    # The gust must have pushed the kite sideways for the test to mean anything.
    assert np.abs(az[_window(f, GUST_AT, GUST_AT + 11.0)] - before).max() > 2.0
    assert abs(az[-1] - before) < 3.0, f"{name} azimuth {az[-1]:.2f}° vs {before:.2f}° before"
    assert not f.summary["crashed"]


def test_a_tug_makes_the_kite_climb():
    p = _params()
    w = wind.AnalyticWind(3.0)
    # Both flights are the same until the tug at 20 s: that part is flown once.
    calm = flight.fly(p, w, flight.FlightPlan(seconds=20.0))
    plain = _joined(calm, flight.fly(p, w, flight.FlightPlan(seconds=10.0), calm.state.copy()))
    pull = flight.FlightPlan(seconds=10.0, pull_speed=1.0, pull_start=0.0, pull_duration=2.5)
    tug = _joined(calm, flight.fly(p, w, pull, calm.state.copy()))
    gain = tug.summary["altitude_m_max"] - plain.summary["altitude_m_max"]
    assert gain >= 0.5, f"climb from the tug was only {gain:.2f} m"
    # While the hand pulls, the line pulls harder.
    pulling = _window(tug, 20.3, 22.5)
    assert tug.column("tension_N")[pulling].mean() > 1.2 * plain.column("tension_N")[pulling].mean()


@pytest.fixture(scope="module")
def held_20_s() -> sim.SimState:
    """The rectangular kite held 20 s in level 5 m/s wind from its launch (1 ms steps): the steady
    flight four tests below start from, flown once; each test takes its own copy."""
    p = _params()
    st = sim.initial_state(p)
    sim.advance(p, st, sim.Inputs.hold(st), 1e-3, wind.AnalyticWind(5.0), 20000)
    return st


def test_the_line_stretches_as_its_axial_stiffness_says(held_20_s):
    p = _params()
    st = held_20_s.copy()
    string = next(c for c in sim.chains(p, st) if c.kind == tether.KIND_STRING)
    s0, n = string.start, string.count
    rest = st.seg_rest[s0 : s0 + n - 1]
    strain = np.linalg.norm(np.diff(st.node_pos[s0 : s0 + n], axis=0), axis=1) / rest - 1
    # Steady flight: the top segment's strain is T / EA (eq. 5's ks = EA / l, solved implicitly).
    assert strain[-1] == pytest.approx(st.tension[0] / p.line.axial_stiffness, rel=0.05)
    assert strain.min() > 0  # a flying line is taut end to end


# The launch snatch and a line snapping taut: tests/physics/test_robustness.py (the launch is
# now on an exactly taut line, so the old slack-launch comparison no longer applies).


def test_feedback_is_exactly_beta_f_times_the_string_force_at_the_hand():
    p = _params()
    st = sim.initial_state(p)
    w = wind.AnalyticWind(5.0)
    inputs = sim.Inputs(st.hand.copy(), np.zeros(1), np.array([0.4]))
    sim.advance(p, st, inputs, 1e-3, w, 3000)
    fb = sim.feedback(st, inputs)
    np.testing.assert_array_equal(fb, 0.4 * st.hand_force)
    # F_spring points from the hand along the line, toward the kite, and is the line's tension.
    assert st.hand_force[0] @ (st.kite_pos[0] - st.hand[0]) > 0
    assert np.linalg.norm(st.hand_force[0]) == pytest.approx(st.tension[0], rel=0.2)


def test_line_weight_makes_the_hand_feel_less_than_the_kite(held_20_s):
    p = _params()
    st = held_20_s.copy()
    hand = np.linalg.norm(st.hand_force[0])
    weight = p.line.mass_per_length * p.line.length * 9.81
    # Vertical balance of the whole line (drag aside): the kite end carries more by ~the weight.
    assert 0 < st.tension[0] - hand < 2 * weight


def test_a_yaw_rate_decays(held_20_s):
    p = _params()
    st = held_20_s.copy()
    w = wind.AnalyticWind(5.0)
    st.kite_omega[0, 2] = 2.0
    sim.advance(p, st, sim.Inputs.hold(st), 1e-3, w, 5000)
    assert abs(st.kite_omega[0, 2]) < 0.2
    assert not st.crashed[0]


def _hold_30_s(speed):
    p = _params()
    st = sim.initial_state(p)
    sim.advance(p, st, sim.Inputs.hold(st), 1e-3, wind.AnalyticWind(float(speed)), 30000)
    return st


@pytest.fixture(scope="module")
def held_30_s(request):
    """The state after 30 s at each wind speed below, flown side by side (tests/pool.py)."""
    return pool.fly_all(_hold_30_s, pool.collected(request, "speed"))


@pytest.mark.parametrize("speed", list(range(0, 16)))
def test_state_stays_finite_at_every_wind(held_30_s, speed):
    # 30 s at every whole wind speed the app offers: finite, within the line's reach, and never
    # tumbling (a frozen tumbled kite would be finite too, so that is asserted separately).
    st = held_30_s[speed]
    for name in ("kite_pos", "kite_vel", "kite_quat", "kite_omega", "node_pos", "tension"):
        assert np.all(np.isfinite(getattr(st, name))), name
    assert st.kite_status[0] == sim.KITE_FLYING, st.outcome(0)
    assert st.reach_clamps[0] == 0 and st.reach_max[0] <= 1 + sim.STRETCH_BOUND
    if speed == 0:
        assert st.crashed[0]  # no wind, no flight


def test_reeling_changes_the_line_length():
    p = _params()
    st = sim.initial_state(p)
    w = wind.AnalyticWind(5.0)
    sim.advance(p, st, sim.Inputs.hold(st), 1e-3, w, 10000)
    sim.advance(p, st, sim.Inputs(st.hand.copy(), np.array([1.0]), np.ones(1)), 1e-3, w, 5000)
    assert st.line_length[0] == pytest.approx(35.0, abs=1e-6)
    dist = np.linalg.norm(st.kite_pos[0] - st.hand[0])
    assert dist < 35.5
    sim.advance(p, st, sim.Inputs(st.hand.copy(), np.array([-10.0]), np.ones(1)), 1e-3, w, 3500)
    assert st.line_length[0] == pytest.approx(p.line.min_length)
    assert st.kite_status[0] == sim.KITE_FLYING and st.reach_clamps[0] == 0
    with pytest.raises(ValueError, match="reel_rate must be within"):
        sim.advance(p, st, sim.Inputs(st.hand.copy(), np.array([-50.0]), np.ones(1)), 1e-3, w, 1)


def test_too_large_dt_is_refused_with_the_bound():
    p = _params()
    with pytest.raises(ValueError, match=r"stability bound of 0\.002 s .*tail segment length"):
        sim.check_dt(p, 0.02)
    with pytest.raises(ValueError, match="positive"):
        sim.check_dt(p, -1e-3)


def test_non_finite_state_is_reported_by_name():
    p = _params()
    st = sim.initial_state(p)
    st.kite_omega[0, 0] = math.nan
    with pytest.raises(sim.SimulationDiverged, match="kite_omega"):
        sim.advance(p, st, sim.Inputs.hold(st), 1e-3, wind.AnalyticWind(5.0), 10)
    # A blow-up inside the step is a result, not an exception: an absurd hand jump throws the
    # kite beyond any flight; it is flagged as tumbled, frozen, and the state stays finite.
    st = sim.initial_state(p)
    far = sim.Inputs(st.hand + 1e300, np.zeros(1), np.ones(1))
    sim.advance(p, st, far, 1e-3, wind.AnalyticWind(5.0), 1)
    assert st.kite_status[0] == sim.KITE_TUMBLED and "tumbled" in st.outcome(0)
    assert np.all(np.isfinite(st.kite_pos)) and np.all(np.isfinite(st.node_pos))


def test_several_kites_fly_side_by_side(held_20_s):
    k = shapes.load("rectangular")
    p = sim.SimParams(kites=(k, k))
    st = sim.initial_state(p)
    sim.advance(p, st, sim.Inputs.hold(st), 1e-3, wind.AnalyticWind(5.0), 20000)
    one = held_20_s  # the same kite alone, the same 20 s (read only)
    # Independent kites in a uniform wind behave identically, offset by the flyers' spacing.
    np.testing.assert_allclose(st.kite_pos[0, [0, 2]], one.kite_pos[0, [0, 2]], atol=1e-9)
    assert st.kite_pos[1, 1] - st.kite_pos[0, 1] == pytest.approx(p.hand_spacing, abs=1e-9)
