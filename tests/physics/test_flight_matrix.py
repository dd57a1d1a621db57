"""The flight matrix of issue 7: every preset × wind {2, 5, 10, 15} m/s × line {5, 10, 30, 100,
200} m at the default dt either flies within its invariants or ends as a reported result
(falling, crashed, spar broken, tumbled); none leaves its line's reach, none raises. 3 s a
flight: the launch, where the reach, the snatch and the spar are loaded hardest; longer flights
of the same set-ups are in test_flight.py and test_robustness.py. The flights are flown side by
side (tests/pool.py)."""

from __future__ import annotations

import numpy as np
import pytest

from physics import flight, shapes, sim, wind
from tests import pool

# One worker for the whole file (an xdist group): under --dist loadgroup each test is handed out
# on its own, and every worker that got one flew all 60 flights again.
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("physics/test_flight_matrix")]


def _fly(name: str, speed: float, length: float) -> flight.Flight:
    p = sim.SimParams(kites=(shapes.load(name),), line=sim.LineParams(length=length))
    return flight.fly(p, wind.AnalyticWind(speed), flight.FlightPlan(seconds=3.0))


@pytest.fixture(scope="module")
def flights(request: pytest.FixtureRequest) -> dict:
    return pool.fly_all(_fly, pool.collected(request, "name", "speed", "length"))


@pytest.mark.parametrize("length", [5.0, 10.0, 30.0, 100.0, 200.0])
@pytest.mark.parametrize("speed", [2.0, 5.0, 10.0, 15.0])
@pytest.mark.parametrize("name", ["rectangular", "diamond", "yakko"])
def test_flight_matrix(flights, name, speed, length):
    f = flights[name, speed, length]
    s, st = f.summary, f.state
    assert s["status"] in ("ok", "falling", "crashed", "spar broken", "tumbled"), s["outcome"]
    assert st.reach_clamps[0] == 0 and s["reach_max"] <= 1.0 + sim.STRETCH_BOUND
    for a in (st.kite_pos, st.kite_quat, st.node_pos, st.node_vel):
        assert np.all(np.isfinite(a))
    if s["status"] == "ok":
        assert s["altitude_m_final"] > 1.0 and not s["crashed"]
    if s["status"] == "spar broken":
        assert s["spar_stress_MPa"] > 0 and "spar broke" in s["outcome"]
