"""The paper's Fig. 12 result: over a slope the kite flies less steadily than over flat ground.

Both flights: the rectangular preset on a 30 m line in the same 5 m/s log-law inflow over a 16³
fluid grid with the settings the app and CLI fly with (``fluid.play_params``: MacCormack
advection, the least numerical diffusion of the two), 60 s, the steadiness figures over the last
third. The three flights are flown side by side (tests/pool.py).
"""

import math

import numpy as np
import pytest

from physics import flight, shapes, sim, wind
from physics.wind import fluid
from tests import pool

# One worker for the whole file (an xdist group): under --dist loadgroup each test is handed out
# on its own, and every worker that got one flew the three fluid flights again.
pytestmark = pytest.mark.xdist_group("physics/test_terrain_flight")

FIGURES = ("elevation_deg_std", "roll_deg_rms", "pitch_deg_rms")


def _fly(terrain: str) -> dict:
    """The flight's summary, plus ``upflow_deg``: the angle of the wind above the horizontal at
    the kite's mean position over the last third (where the summary's figures come from)."""
    fw = wind.make("fluid", speed=5.0, terrain=terrain, grid=16, line_length=30.0)
    p = sim.SimParams(kites=(shapes.load("rectangular"),), terrain=wind.terrain_of(fw))
    f = flight.fly(p, fw, flight.FlightPlan(seconds=60.0))
    t = f.column("t")
    last = t >= 40.0
    pos = np.array([[f.column(c)[last].mean() for c in ("x", "y", "z")]])
    u = fw.sample(pos, float(t[-1]))[0]
    return {**f.summary, "upflow_deg": math.degrees(math.atan2(u[2], math.hypot(u[0], u[1])))}


@pytest.fixture(scope="module")
def flights(request):
    """The flights over flat ground (every test here compares with it) and over each terrain
    asked for, flown side by side (tests/pool.py)."""
    return pool.fly_all(_fly, ["flat", *pool.collected(request, "terrain")])


@pytest.fixture(scope="module")
def flat(flights):
    return flights["flat"]


def test_level_flow_over_flat_ground_is_steady(flat):
    # Uniform-in-x inflow over flat ground is a steady field: the kite hangs still to round-off.
    assert not flat["crashed"]
    assert sum(flat[k] for k in FIGURES) < 1e-3


@pytest.mark.parametrize(("terrain", "margin_deg"), [("slope", 5e-4), ("hill", 5e-3)])
def test_terrain_makes_the_kite_fly_less_steadily(flights, flat, terrain, margin_deg):
    rough = flights[terrain]
    assert not rough["crashed"]
    # Measured (this grid, deterministic run): slope 0.0010° elevation std, 0.0003° roll and
    # 0.0008° pitch RMS (0.002° together), hill 0.014° and 0.0007°/0.013° (0.027°); flat < 1e-5°
    # (a steady field). The paper's claim is qualitative — less steady than over flat ground — and
    # the eddies' strength on a 16³ grid is no number the physics predicts: an inviscid, free-slip
    # flow over these smooth shapes sheds only weak eddies. The bars sit 4-5x below the
    # measurements. (Before issue 8's fix the figures were 0.056° and 15°: that unsteadiness was
    # the onset of the runaway, cross-flow growing in the first column of cells.)
    total = sum(rough[k] for k in FIGURES)
    assert total > margin_deg
    assert total > 50 * sum(flat[k] for k in FIGURES)
    if terrain == "slope":
        # The ramp's upward flow lifts the kite. A weightless kite on a weightless line rotates
        # with the flow: a flow tilted up by φ raises the elevation by φ; the ramp's flow is also
        # faster at the kite (6.6 against 5.9 m/s), which lifts a heavy kite further. Half of φ
        # allows for the flow being tilted less along the lower line. Measured φ = 2.0° at the
        # kite and a 2.6° rise.
        assert rough["upflow_deg"] > 1.0
        assert rough["elevation_deg_mean"] > flat["elevation_deg_mean"] + 0.5 * rough["upflow_deg"]


def test_the_field_is_laid_out_along_the_wind():
    # The same slope with the wind toward 90°: wind and ground are the 0° case turned about z.
    import math

    import numpy as np

    w0 = fluid.make_wind("slope", grid=16, speed=5.0, line_length=30.0, spin_up_s=5.0)
    w90 = fluid.make_wind(
        "slope", grid=16, speed=5.0, line_length=30.0, spin_up_s=5.0, direction_deg=90.0
    )
    pts = np.array([[15.0, 0.0, 8.0], [20.0, 3.0, 12.0], [5.0, -2.0, 3.0]])
    rot = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    np.testing.assert_allclose(w90.sample(pts @ rot.T, 0.0), w0.sample(pts, 0.0) @ rot.T, atol=1e-9)
    assert wind.terrain_heading_of(w90) == 90.0
    p = sim.SimParams(
        kites=(shapes.load("rectangular"),), terrain=wind.terrain_of(w90), terrain_heading_deg=90.0
    )
    hf = wind.terrain_of(w90)
    assert hf is not None
    for x in (5.0, 15.0, 22.0):
        # Downwind is +Y now: the ground at world (0, x) is the map's height at (x, 0).
        expected = float(hf.height_at(np.array([x]), np.array([0.0]))[0])
        assert sim.ground_height(p, 0.0, x) == pytest.approx(expected, abs=1e-12)
    assert math.isfinite(sim.ground_height(p, -50.0, 300.0))  # level beyond the map's edge
