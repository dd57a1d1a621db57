"""``physics.design.evaluate``: a design's figures and its steady-wind envelope, as physics.

Invariants first (a symmetric kite in steady wind does not roll, yaw or wander; the same seed
gives the same figures), then physics the evaluation must show (the lift bound under the lowest
wind, flights either side of it, tension growing with the wind, tails taming roll and yaw, the
fluid's slope lifting the kite, a tailless kaku-dako that cannot fly). Flights are short (12–15 s)
so that the whole file stays near half a minute on two cores; each tolerance says why it is safe.
"""

import dataclasses
import math
import tomllib
from typing import Any

import numpy as np
import pytest

from physics import flight, shapes, sim, states, wind
from physics.design import evaluate as ev
from physics.sail import spars as sail_spars

# One worker for the whole file (an xdist group): under --dist loadgroup each test is handed out
# on its own, and every worker that got one evaluated the kaku-dako (rect) again.
pytestmark = pytest.mark.xdist_group("physics/design/test_evaluate")

SHORT: dict[str, Any] = {"seconds": 15.0, "seeds": 2}


@pytest.fixture(scope="module")
def rect():
    """The kaku-dako at 5 m/s in 10 % gusts: two 15 s flights and its envelope."""
    return ev.evaluate(shapes.load("rectangular"), **SHORT)


def _params(k):
    return sim.SimParams(kites=(k,))


def _same(a: dict, b: dict) -> bool:
    return all((math.isnan(a[k]) and math.isnan(b[k])) or a[k] == b[k] for k in ev.METRIC_KEYS)


def test_a_flying_kite_reads_as_the_flight_tests_measure_it(rect):
    m = {k: s.mean for k, s in rect.metrics.items()}
    assert rect.status == "ok"
    assert m["airborne_fraction"] == 1.0
    # docs/physics.md: 57° and α ≈ 24° in steady 5 m/s; gusts of 10 % move the mean by a degree
    # or two (turbulence's mean square lowers the average trim), never by ten.
    assert 50.0 < m["elevation_deg"] < 62.0
    assert 20.0 < m["alpha_deg"] < 28.0
    assert m["lift_to_drag"] == pytest.approx(math.tan(math.radians(m["elevation_deg"])), 0.01)
    # Tension of the order of the dynamic pressure times the area (tests/physics/test_flight.py).
    q_s = 0.5 * 1.225 * 25 * shapes.load("rectangular").area
    assert 0.5 * q_s < m["tension_mean_N"] < 2.5 * q_s
    assert rect.metrics["pull_ratio"].min >= 1.0
    assert m["tension_peak_N"] >= m["tension_mean_N"]
    # The side gust moves it and it comes back within the 9 s the flight leaves it.
    assert 0.0 < rect.metrics["gust_recovery_s"].max < 9.0
    assert all(f.status == "ok" and f.flew for f in rect.flights)


def test_symmetric_kite_in_steady_wind_neither_rolls_nor_wanders():
    # 30 s: the window then starts at 10 s, when the launch has settled (at 4 s the pull still
    # swings by 20 %).
    e = ev.evaluate(
        shapes.load("rectangular"), gust_intensity=0.0, seconds=30.0, seeds=1, envelope=False
    )
    m = {k: s.mean for k, s in e.metrics.items()}
    # Round-off only (tests/physics/test_flight.py: < 0.1°, < 1 cm after the launch).
    assert m["roll_rms_deg"] < 0.1 and m["yaw_rms_deg"] < 0.1
    assert m["lateral_excursion_m"] < 0.01
    assert math.isnan(m["oscillation_hz"])  # nothing oscillates
    assert m["pull_ratio"] < 1.05  # a steady pull (1.02 measured)
    # The side gust is the only disturbance; a 2 m/s, 1 s gust is shrugged off within seconds.
    assert 0.0 < m["gust_recovery_s"] < 6.0


def test_in_still_air_nothing_flies_however_long_the_line():
    # Launched at 45° on a 200 m line, 141 m up, the kite glides down at ~1 m/s and stays above
    # 15° elevation for minutes: airborne, but not flying.
    cond = ev.Conditions(wind_speed=0.0, seconds=6, seeds=1, envelope=False, line_length=200.0)
    e = ev.evaluate(shapes.load("rectangular"), cond)
    assert e.metrics["airborne_fraction"].mean == 1.0 and not e.flights[0].flew
    assert e.status.startswith("cannot fly") and "sinking" in e.status


def test_a_breath_of_wind_on_a_long_line_does_not_stay_up():
    # The envelope's trial at 0.3 m/s settles in elevation while it glides down its slack line.
    k = shapes.load("rectangular")
    params = sim.SimParams(kites=(k,), line=sim.LineParams(length=200.0))
    air = ev.Air(ev.Conditions(wind_speed=0.3, line_length=200.0))
    t, _ = ev.trial(params, air, 0.3)
    assert not t.passed and t.reason == "does not stay up"


def test_same_seed_same_figures_other_seed_other_flight(rect):
    k = shapes.load("rectangular")
    again = ev.evaluate(k, seconds=SHORT["seconds"], seeds=1, first_seed=1, envelope=False)
    # Seed 1 flown alone gives seed 1's figures exactly, to the last bit.
    assert _same(again.flights[0].metrics, rect.flights[1].metrics)
    a, b = (f.metrics for f in rect.flights)
    assert a["tension_mean_N"] != b["tension_mean_N"]
    assert a["roll_rms_deg"] != b["roll_rms_deg"]


def test_the_lowest_wind_is_above_the_lift_bound_and_below_the_evaluation_wind(rect):
    p = _params(shapes.load("rectangular"))
    bound = states.min_wind(p, sim.initial_state(p), 0)  # best lift ½ρU²S·CL_max = weight
    assert bound < rect.min_wind_m_s < 5.0
    assert rect.low_limit in ev.TOO_LIGHT
    # The bisection ended on a bracket no wider than its resolution.
    trials = rect.envelope.trials
    failed_below = [t.wind_m_s for t in trials if not t.passed and t.wind_m_s < rect.min_wind_m_s]
    assert rect.min_wind_m_s - max(failed_below) <= ev.RESOLUTION_M_S + 1e-9


@pytest.mark.parametrize("offset", [-0.15, +0.15])
def test_a_flight_just_below_the_lowest_wind_comes_down_and_one_above_stays_up(rect, offset):
    # An independent flight: launched from the hand (the envelope lowers the wind on a flying
    # kite instead) and flown 45 s, longer than any envelope trial holds, so neither the
    # continuation nor the settle criterion decides it. ±0.15 m/s: the bisection's 0.1 m/s plus
    # the settle criterion's allowance (0.3° over 3 s, about 0.03 m/s of the elevation's slope).
    k = shapes.load("rectangular")
    p = _params(k)
    f = flight.fly(p, wind.AnalyticWind(rect.min_wind_m_s + offset), flight.FlightPlan(45.0))
    last = f.log[f.column("t") > 44.0]
    up = ev.airborne(last, p)
    if offset > 0:
        assert up.all(), f"at {rect.min_wind_m_s + offset:.2f} m/s it came down"
    else:
        assert not up.any(), f"at {rect.min_wind_m_s + offset:.2f} m/s it stayed up"


def test_the_top_of_the_envelope_is_the_overpowering_pull(rect):
    p = _params(shapes.load("rectangular"))
    over = ev.overpower_pull(p)
    # The pull at which its bowing spar's elastica stress is 80 % of its strength (17.4 N; the
    # straight beam's 80 % of 19.6 N, 15.7 N, overstates the stress of a 5 cm bow by 11 %).
    k = shapes.load("rectangular")
    strength = next(s.strength for s in k.spars if s.bows)
    assert over == pytest.approx(sail_spars.pull_at_stress(k, 0.8 * strength), rel=1e-6)
    assert 0.8 * 19.6 < over < 1.2 * 0.8 * 19.6
    assert 5.0 < rect.max_wind_m_s < ev.WIND_MAX_M_S
    assert rect.top_limit == "overpowered"
    passed = [t for t in rect.envelope.trials if t.passed]
    top = max(passed, key=lambda t: t.wind_m_s)
    assert top.wind_m_s == rect.max_wind_m_s and top.tension_peak_N < over
    # The pull grows roughly as the dynamic pressure: at the top it is near the overpowering
    # pull (within the 0.1 m/s step, about 2·0.1/9 = 2 % of it, plus the settling margin).
    assert top.tension_peak_N > 0.9 * over


def test_mean_tension_and_elevation_grow_with_the_wind(rect):
    k = shapes.load("rectangular")
    light, strong = (
        ev.evaluate(k, wind_speed=w, seconds=12.0, seeds=1, envelope=False) for w in (4.0, 7.0)
    )
    t = [e.metrics["tension_mean_N"].mean for e in (light, rect, strong)]
    assert t[0] < t[1] < t[2]
    # ~U²: 4 → 7 m/s is ×3.1; gusts and the climbing trim keep it within ×2..×4.
    assert 2.0 < t[2] / t[0] < 4.0
    el = [e.metrics["elevation_deg"].mean for e in (light, strong)]
    assert el[0] < el[1]  # docs/physics.md: 57° at 5 m/s, 60° at 10 m/s


def test_the_yakko_flies_steady_with_and_without_its_tails():
    # The yakko at 3 m/s flies with and without its tails (the kaku-dako without them cannot,
    # below). With the paper's flat strips its roll wagged at ~3 Hz by 4° RMS with tails and 6°
    # without; its bowed sail damps the wag (test_trim: the roll flutter decays), so both now
    # hold their roll within 1° RMS (measured 0.46° and 0.50°), the tails still no worse.
    k = shapes.load("yakko")
    kw: dict[str, Any] = {"wind_speed": 3.0, "seconds": 12.0, "seeds": 1, "envelope": False}
    tails = ev.evaluate(k, **kw)
    bare = ev.evaluate(dataclasses.replace(k, tails=()), **kw)
    assert tails.status == bare.status == "ok"
    assert bare.metrics["roll_rms_deg"].mean < 1.0
    assert tails.metrics["roll_rms_deg"].mean <= bare.metrics["roll_rms_deg"].mean


def test_a_longer_tail_tames_the_yaw(rect):
    # The kaku-dako's 1.6 m tails against 0.4 m ones: 3.7° against 7.6° RMS yaw in 20 s flights
    # of 3 seeds (±1.3°); half of the short tails' figure leaves room for the seeds.
    k = shapes.load("rectangular")
    short = dataclasses.replace(k, tails=tuple(dataclasses.replace(t, length=0.4) for t in k.tails))
    e = ev.evaluate(short, **SHORT, envelope=False)
    assert rect.metrics["yaw_rms_deg"].mean < 0.8 * e.metrics["yaw_rms_deg"].mean


def test_a_kaku_dako_without_tails_cannot_fly():
    k = dataclasses.replace(shapes.load("rectangular"), tails=())
    e = ev.evaluate(k, seconds=15.0, seeds=1, envelope=False)
    assert e.status.startswith("cannot fly: at 5 m/s it did not stay up")
    assert e.metrics["airborne_fraction"].mean < 0.8
    assert not e.flights[0].flew


def test_no_envelope_for_a_kite_bridled_at_its_foot():
    # A tow point at the bottom edge: it comes down in light wind and drags the line past the
    # overpowering pull in strong; the search says so instead of inventing a range.
    doc = (shapes.PRESETS / "rectangular.toml").read_text()
    doc = doc.replace("point = [0.0, 0.14, -0.175]", "point = [0.0, -0.34, -0.05]")
    k = shapes.from_dict(tomllib.loads(doc), "foot")
    env = ev.envelope(_params(k), ev.Air(ev.Conditions()), 5.0)
    assert math.isnan(env.min_wind_m_s) and math.isnan(env.max_wind_m_s)
    assert env.reason.startswith("no steady wind")
    assert {t.passed for t in env.trials} == {False}


def test_over_the_slope_the_kite_flies_higher():
    # docs/physics.md: over the fluid's slope the kaku-dako flies 2.6° higher than over flat
    # ground (the upward flow); in steady air the two are steady to 0.01°, so 1° is safe.
    k = shapes.load("rectangular")
    kw: dict[str, Any] = {"gust_intensity": 0.0, "seconds": 9.0, "seeds": 1, "envelope": False}
    flat = ev.evaluate(k, terrain="flat", wind_model="fluid", **kw)
    slope = ev.evaluate(k, terrain="slope", **kw)
    assert slope.conditions.model == "fluid"
    assert slope.metrics["elevation_deg"].mean > flat.metrics["elevation_deg"].mean + 1.0


def test_dominant_frequency_finds_a_sine_in_noise_and_trend():
    t = np.arange(0.0, 20.0, 0.01)
    rng = np.random.default_rng(0)
    roll = 3.0 * np.sin(2 * np.pi * 1.3 * t) + 0.5 * t + rng.normal(0.0, 0.5, t.size)
    # Zero-padded to 4× the record: bins of 0.0125 Hz.
    assert ev.dominant_frequency(t, [roll]) == pytest.approx(1.3, abs=0.0125)
    assert math.isnan(ev.dominant_frequency(t, [np.full(t.size, 2.0)]))


def test_recovery_time_is_when_the_azimuth_stays_back():
    t = np.arange(0.01, 10.0, 0.01)
    ref = np.zeros((t.size, len(flight.COLUMNS)))
    ref[:, flight.COLUMNS.index("t")] = t
    pushed = ref.copy()
    az = flight.COLUMNS.index("azimuth_deg")
    pushed[:, az] = np.where(t < 4.0, 5.0, 0.5)  # out of the 2° band until 4 s
    assert ev.recovery_time(ref, pushed, 1.0) == pytest.approx(3.0, abs=0.011)
    pushed[-1, az] = 5.0  # still out at the end: never
    assert ev.recovery_time(ref, pushed, 1.0) == math.inf
    assert ev.recovery_time(ref, ref, 1.0) == 0.0
    assert ev.recovery_time(ref, pushed[:10], 1.0) == math.inf  # the pushed flight tumbled


@pytest.mark.parametrize(
    "kw, word",
    [
        ({"wind_speed": 20.0}, "wind_speed must be a number within 0..15 m/s"),
        ({"seeds": 0}, "seeds must be an integer"),
        ({"seeds": 2.5}, "seeds must be an integer"),
        ({"seconds": 2.0}, "seconds"),
        ({"gust_intensity": -0.1}, "gust_intensity"),
        ({"wind_speed": math.nan}, "wind_speed"),
        ({"wind_model": "breeze"}, "wind_model"),
        ({"aero_model": "magic"}, "aerodynamic model"),
        ({"line_length": 1.0}, "line length"),
        ({"envelope": "yes"}, "envelope"),
    ],
)
def test_bad_conditions_name_the_value(kw, word):
    with pytest.raises(ValueError, match=word):
        ev.evaluate(shapes.load("rectangular"), **kw)
