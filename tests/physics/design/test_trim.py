"""The static trim and the modes of the steady flight (physics.design.trim) against the time
simulation and against what can be derived by hand.

The flights here are the step as ``takoage fly`` runs it (default solver, inextensible
one-sided tails); the linearisation is taken in its own sky (converged projection, taut tails:
physics.design.trim.linear_sky), so each comparison below also checks that choice.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
import re
import tomllib

import numpy as np
import pytest
from scipy.optimize import curve_fit

from physics import flight, shapes, sim, wind
from physics.design import trim

# One worker for the whole file (an xdist group): under --dist loadgroup each test is handed out
# on its own, and every worker that got one flew and trimmed the presets (_preset) again.
pytestmark = pytest.mark.xdist_group("physics/design/test_trim")

PRESETS = ["rectangular", "diamond", "yakko"]
WIND = 5.0  # m/s: every preset flies steadily at 5 m/s (tests/physics/test_flight.py)
STEADY_S = 25.0  # s of flight to the steady state (elevation std < 0.003° over the last third)


def _design(name: str = "rectangular", **changes) -> shapes.KiteParams:
    """A preset's TOML with ``changes`` (``"bridle__point"`` sets bridle.point), validated."""
    doc = tomllib.loads((shapes.PRESETS / f"{name}.toml").read_text())
    doc = copy.deepcopy(doc)
    for path, value in changes.items():
        *keys, last = path.split("__")
        table = doc
        for key in keys:
            table = table[key]
        table[last] = value
    return shapes.from_dict(doc, name)


def _angles(state: sim.SimState) -> tuple[float, float]:
    """α (deg, the step's read-out) and elevation (deg, hand → CG) of kite 0."""
    rel = state.kite_pos[0] - state.hand[0]
    elevation = math.degrees(math.atan2(rel[2], math.hypot(rel[0], rel[1])))
    return math.degrees(float(state.alpha[0])), elevation


def _envelope_rate(t: np.ndarray, y: np.ndarray, t0: float, t1: float, period: float) -> float:
    """1/s: the log-linear slope of the peaks of |y| taken one ``period`` (s) apart in t0..t1."""
    tp, yp = [], []
    a = t0
    while a + period <= t1:
        m = (t >= a) & (t < a + period)
        i = int(np.argmax(np.abs(y[m])))
        tp.append(t[m][i])
        yp.append(abs(y[m][i]))
        a += period
    return float(np.polyfit(tp, np.log(yp), 1)[0])


def _omega_after_kick(
    params: sim.SimParams, start: sim.SimState, axis: int, kick: float, seconds: float
) -> tuple[np.ndarray, np.ndarray]:
    """Fly ``start`` with its angular velocity about body ``axis`` raised by ``kick`` rad/s;
    the times (s) and that angular velocity (rad/s) after every 1 ms step."""
    st = start.copy()
    st.kite_omega[0, axis] += kick
    hold = sim.Inputs.hold(st)
    n = round(seconds / 1e-3)
    om = np.empty(n)
    for i in range(n):
        sim.advance(params, st, hold, 1e-3, wind.AnalyticWind(WIND), 1)
        om[i] = st.kite_omega[0, axis]
    return np.arange(1, n + 1) * 1e-3, om


@functools.cache
def _preset(name: str) -> tuple[str, flight.Flight, trim.Trim]:
    """(name, its flight to the steady state over STEADY_S, its trim with the modes), once per
    test session."""
    kite = shapes.load(name)
    flown = flight.fly(trim.sky(kite), wind.AnalyticWind(WIND), flight.FlightPlan(seconds=STEADY_S))
    return name, flown, trim.trim(kite, WIND)


@pytest.fixture(params=PRESETS)
def preset(request):
    return _preset(request.param)


def _mode(t: trim.Trim, name: str, grows: bool | None = None) -> trim.Mode:
    """The least damped reported mode of class ``name`` (that grows, when asked)."""
    found = [m for m in t.modes if m.name == name and (grows is None or m.stable != grows)]
    assert found, f"no {name} mode among {t.modes}"
    return max(found, key=lambda m: m.eigenvalue.real)


# ----------------------------------------------------------------------------- static trim


def test_trim_agrees_with_the_flown_steady_state(preset):
    name, flown, t = preset
    assert t.can_fly and t.stable and t.reason == "", (name, t.reason)
    s = flown.summary
    # The criterion: α and elevation within 1°.
    assert abs(t.alpha_deg - s["alpha_deg_mean"]) < 1.0
    assert abs(t.elevation_deg - s["elevation_deg_mean"]) < 1.0
    # The statics is the step's own strips, tails and line at rest, so it should do far better:
    # measured 0.008° (α) and 0.004° (elevation). What is left is the flown state's residual
    # motion (elevation std 0.002° over the last third) and its tails' flicker; 0.05° guards it.
    assert abs(t.alpha_deg - s["alpha_deg_mean"]) < 0.05
    assert abs(t.elevation_deg - s["elevation_deg_mean"]) < 0.05
    # The flight's tension is the peak within each 10 ms row of the last third (0.1 % measured).
    assert t.tension_N == pytest.approx(s["tension_N_mean"], rel=0.01)
    assert t.height_m == pytest.approx(flown.column("z")[-1], abs=0.05)


def test_the_steady_state_of_the_full_step_is_the_flown_one(preset):
    name, flown, t = preset
    alpha, elevation = _angles(flown.state)
    # The fixed point is the step's (with taut tails, which stretch 1.6 mm): measured 1e-4° in α,
    # 0.003° in elevation, where the flown kite still relaxes on its slowest longitudinal mode.
    assert t.steady_alpha_deg == pytest.approx(alpha, abs=0.01), name
    assert t.steady_elevation_deg == pytest.approx(elevation, abs=0.02), name


def test_moment_about_the_bridle_falls_through_zero_at_the_trim():
    k = shapes.load("rectangular")
    st = trim.static_trim(k, WIND)
    above = trim.static_loads(k, st.alpha + math.radians(1.0), WIND).moment
    below = trim.static_loads(k, st.alpha - math.radians(1.0), WIND).moment
    assert below > 0.0 > above  # a nose-up disturbance is pushed back, and a nose-down one
    assert st.dM_dalpha < 0.0 and st.stable
    # dM/dα is the slope of the same curve: the secant over ±1° agrees to its curvature (5 %).
    assert (above - below) / math.radians(2.0) == pytest.approx(st.dM_dalpha, rel=0.05)
    loads = st.loads
    assert loads is not None
    assert abs(loads.moment) < 1e-9
    assert loads.aero[1] == 0.0 and loads.tails[1] == 0.0  # a symmetric kite: no side force


def test_without_gravity_the_trim_does_not_depend_on_the_wind():
    # With g = 0 and a rigid sail (no bow), every force is ½ρU²·S·f(α): the moment balance is the
    # same at any wind, and the pull grows as U² exactly.
    doc = tomllib.loads((shapes.PRESETS / "rectangular.toml").read_text())
    for spar in doc["spar"]:
        spar["bows"] = False
    k = shapes.from_dict(doc)
    air = trim.Air(gravity=0.0)
    slow = trim.trim(k, 3.0, air=air, with_modes=False)
    fast = trim.trim(k, 12.0, air=air, with_modes=False)
    assert fast.alpha_deg == pytest.approx(slow.alpha_deg, abs=1e-7)
    assert fast.tension_N / slow.tension_N == pytest.approx(16.0, rel=1e-9)
    assert fast.weight_N == slow.weight_N == 0.0
    # Without weight the line's angle at the bridle is set by L/D alone.
    assert math.tan(math.radians(slow.line_angle_deg)) == pytest.approx(
        slow.lift_N / slow.drag_N, rel=1e-9
    )


def test_a_hanging_line_matches_the_catenary():
    # No wind, an inextensible line: its shape under its own weight is the catenary. Going down
    # the arc s from the bridle with the pull (H, V) there, the tension is (H, V − w s), so the
    # hand lies at Δx = a (asinh(V/H) − asinh((V − wL)/H)),
    # Δz = a (√(1 + (V/H)²) − √(1 + ((V − wL)/H)²)) from the bridle, a = H / w.
    line = sim.LineParams(length=30.0, axial_stiffness=math.inf, mass_per_length=0.02)
    h, v = 3.0, 4.0
    shape = trim.line_shape(np.array([-h, 0.0, -v]), line, 0.0)
    w = line.mass_per_length * 9.81
    n = len(shape.tension)
    seg = shape.rest
    top = shape.nodes[-1]
    # The step's chain is the catenary lumped: each free mass carries one segment's weight at a
    # point, and the half segments at the ends are held by the hand and the kite. The k-th
    # segment from the bridle then pulls with (H, V − k w l), and that polygon is exact.
    polygon = np.sum(
        [seg * np.array([h, v - k * w * seg]) / math.hypot(h, v - k * w * seg) for k in range(n)],
        axis=0,
    )
    assert top[0] == pytest.approx(polygon[0], abs=1e-9)
    assert top[2] == pytest.approx(polygon[1], abs=1e-9)
    assert top[1] == 0.0
    assert shape.tension[0] == pytest.approx(math.hypot(h, v - w * seg * (n - 1)), rel=1e-9)
    assert np.allclose(np.linalg.norm(np.diff(shape.nodes, axis=0), axis=1), seg)

    # The polygon takes each segment's tension at its upper end, i.e. it is the midpoint rule
    # for the catenary whose pull at the bridle is half a segment's weight more (the half the
    # kite holds): then it is the continuous curve to O(l²), 1e-4 of the line here.
    def catenary(v_top: float) -> tuple[float, float]:
        a = h / w
        low = v_top - w * line.length
        return (
            a * (math.asinh(v_top / h) - math.asinh(low / h)),
            a * (math.sqrt(1 + (v_top / h) ** 2) - math.sqrt(1 + (low / h) ** 2)),
        )

    dx, dz = catenary(v + 0.5 * w * seg)
    assert top[0] == pytest.approx(dx, abs=1e-4 * line.length)
    assert top[2] == pytest.approx(dz, abs=1e-4 * line.length)
    # Against the catenary of the pull itself it is off by that half segment's weight: 0.2 m.
    assert abs(top[2] - catenary(v)[1]) > 0.1


# ----------------------------------------------------------------------------- cannot fly


def test_a_design_that_cannot_fly_is_a_result():
    heavy = _design(sail__areal_density=1.0)  # 0.35 kg of sail cloth
    t = trim.trim(heavy, 3.0)
    assert not t.can_fly and t.modes == ()
    assert t.reason.startswith("cannot fly: too heavy for this wind")
    assert t.lift_N < t.weight_N
    need = float(re.search(r"needs about ([0-9.]+) m/s", t.reason).group(1))  # type: ignore[union-attr]
    assert need > 3.0
    # The estimate is the wind whose trim lift carries the weight: a little more wind flies.
    assert trim.trim(heavy, need * 1.1, with_modes=False).can_fly
    assert not trim.trim(heavy, need * 0.9, with_modes=False).can_fly

    calm = trim.trim(shapes.load("rectangular"), 0.0)
    assert not calm.can_fly and calm.reason.startswith("cannot fly: there is no wind")

    low = trim.trim(_design(bridle__point=[0.0, -0.3, -0.1]), WIND)  # tow point below the CG
    assert not low.can_fly and not low.stable and low.dM_dalpha > 0.0
    assert "statically unstable" in low.reason

    # At 1 m/s no α lifts even the kaku-dako: its weight hangs it past 90°, so there is no
    # balance either; the reason is the weight.
    hanging = trim.trim(shapes.load("rectangular"), 1.0)
    assert not hanging.can_fly and hanging.reason.startswith("cannot fly: too heavy")
    assert "no α balances" in hanging.reason

    sagging = trim.trim(shapes.load("rectangular"), 1.5)  # too little wind for 30 m of line
    assert not sagging.can_fly and "line" in sagging.reason and "ground" in sagging.reason

    with pytest.raises(ValueError, match="wind speed"):
        trim.trim(shapes.load("rectangular"), -1.0)


def test_no_balance_of_the_moment_is_a_result():
    # A long bridle to a tow point below the CG: the weight hangs the kite nose-up, and the
    # pressure, above the tow point at every α, raises α further: no α balances it.
    k = _design(bridle__point=[0.0, -0.2, -0.5])
    a, m = trim.moment_curve(k, WIND)
    assert np.all(m > 0.0) and a[0] == 0.0 and a[-1] == trim.ALPHA_MAX_DEG
    t = trim.trim(k, WIND)
    assert not t.can_fly and t.modes == ()
    assert t.reason.startswith("cannot fly: no trim") and "further up" in t.reason
    assert math.isnan(t.alpha_deg)


# ----------------------------------------------------------------------------- modes


def test_modes_of_a_symmetric_kite_are_either_longitudinal_or_lateral(preset):
    _name, _flown, t = preset
    assert {m.name for m in t.modes} >= {"pitch", "roll/yaw", "line pendulum"}
    for m in t.modes:
        assert 0.0 <= m.share <= 1.0
        assert m.stable == (m.eigenvalue.real < 0.0)
        assert m.frequency_hz == pytest.approx(m.eigenvalue.imag / (2 * math.pi))
        assert m.damping_ratio == pytest.approx(-m.eigenvalue.real / abs(m.eigenvalue))
        assert m.time_to_half_or_double_s == pytest.approx(math.log(2) / abs(m.eigenvalue.real))
    lin = t.linearisation
    assert lin is not None and lin.converged
    # Left–right symmetry decouples the Jacobian: every eigenvector moves the kite either in its
    # plane of symmetry (pitch, the line's swing up and down) or out of it (roll, yaw, the swing
    # sideways), never both. The differences' noise (~1e-7 an entry) mixes two modes in
    # proportion to how close they are: the yakko's line pendulum (−0.39 1/s) and its slow yaw
    # (−0.22 ± 0.28i), 3e-4 apart in μ, by 1.3e-3; 1e-2 bounds that, a real coupling is O(1).
    # (An eigenvalue shared by several modes, as the line masses' relaxation at 3.3 1/s is, is
    # left out: any mix of those is an eigenvector too.)
    mu, vecs = lin.eigen
    slow = np.argsort(-np.abs(mu))[:40]
    for i in slow:
        if np.sort(np.abs(mu - mu[i]))[1] < 1e-7:
            continue
        v = vecs[:, i]
        longitudinal = np.linalg.norm(v[[0, 2, 3, 5, 6, 9]])
        lateral = np.linalg.norm(v[[1, 4, 7, 8, 10, 11]])
        assert min(longitudinal, lateral) < 1e-2 * max(longitudinal, lateral)


def test_an_unstable_mode_grows_in_the_time_simulation():
    # A kaku-dako without its tails: the trim predicts a pitch flutter that grows (5.3 Hz), and a
    # yawing divergence — kite makers add tails for exactly this.
    k = dataclasses.replace(shapes.load("rectangular"), tails=())
    line = sim.LineParams(length=10.0)  # a short line: 220 state variables, a fast Jacobian
    lin = trim.linearise(k, WIND, line)
    assert lin.converged
    found = trim.modes(lin)
    flutter = max((m for m in found if m.name == "pitch"), key=lambda m: m.eigenvalue.real)
    assert not flutter.stable and 4.0 < flutter.frequency_hz < 7.0
    assert any(m.name == "roll/yaw" and not m.stable for m in found)
    # Flown by the step itself from the steady state (which it cannot reach by flying: it is
    # unstable), a 1e-3 rad/s pitch kick grows at the predicted rate until it saturates at
    # ~1e-2 rad/s. Measured on the 30 m line 1.908 against 1.914 1/s (docs/design.md); 5 %
    # allows for the envelope's sampling (peaks one period apart).
    t, om = _omega_after_kick(trim.sky(k, line), lin.state, 0, 1e-3, 1.1)
    rate = _envelope_rate(t, om, 0.2, 1.0, 1.0 / flutter.frequency_hz)
    assert rate == pytest.approx(flutter.eigenvalue.real, rel=0.05)


def test_the_yakkos_roll_flutter_is_damped_by_its_bowed_sail():
    name, flown, t = _preset("yakko")
    # With the paper's flat strips the trim found a weakly unstable roll flutter at 5.1 Hz
    # (doubling in 1.5 s). The bowed sail's pitch panels give their moment about the centreline
    # (physics.sail.panels), which damps a rotation about it: every roll/yaw mode now decays, and
    # a roll kick dies out in the flown step too (to under a third in 5 s).
    assert all(m.stable for m in t.modes if m.name == "roll/yaw"), t.modes
    times, om = _omega_after_kick(trim.sky(shapes.load(name)), flown.state, 1, 0.01, 5.0)
    assert np.abs(om[times > 4.0]).max() < np.abs(om[times < 1.0]).max() / 3


def test_a_stable_preset_decays_at_the_predicted_rate():
    name, flown, t = _preset("rectangular")
    assert t.dynamically_stable
    # The slowest mode: the kite swings sideways and yaws back, once in 23 s, ζ ≈ 0.57. After a
    # yaw kick the azimuth is that mode alone once the faster ones are gone (the next is 4×
    # faster); fitted over 6–28 s: σ −0.195 and 0.0433 Hz against −0.191 and 0.0435 Hz. The
    # flown tails are one-sided, the linearisation's taut; 10 % is five times what that costs.
    slowest = _mode(t, "roll/yaw")
    assert slowest.frequency_hz < 0.1
    params = trim.sky(shapes.load(name))
    st = flown.state.copy()
    st.kite_omega[0, 2] += 0.05
    hold = sim.Inputs.hold(st)
    n = 2800
    az = np.empty(n)
    for i in range(n):
        sim.advance(params, st, hold, 1e-3, wind.AnalyticWind(WIND), 10)
        rel = st.kite_pos[0] - st.hand[0]
        az[i] = math.atan2(rel[1], rel[0])
    times = np.arange(1, n + 1) * 0.01
    late = times > 6.0

    def damped(x, a, sigma, omega, phase, offset):
        return a * np.exp(sigma * x) * np.cos(omega * x + phase) + offset

    fit, _ = curve_fit(damped, times[late], az[late], p0=[az[late][0], -0.3, 0.3, 0.0, 0.0])
    assert fit[1] == pytest.approx(slowest.eigenvalue.real, rel=0.1)
    assert abs(fit[2]) / (2 * math.pi) == pytest.approx(slowest.frequency_hz, rel=0.1)

    # The kaku-dako's pitch oscillation (5.5 Hz) decays at its predicted rate too, once it is
    # larger than the dead band of the flown tails' flicker: kicked by 0.3 rad/s, measured
    # −0.71..−0.79 against −0.73 1/s over 0.5–2.5 s; a 0.01 rad/s kick dies 4× faster, within
    # the dead band (docs/design.md).
    pitch = _mode(t, "pitch")
    assert pitch.frequency_hz > 4.0
    times, om = _omega_after_kick(params, flown.state, 0, 0.3, 2.6)
    period = 1.0 / pitch.frequency_hz
    wobble = om - np.convolve(om, np.ones(round(period / 1e-3)) / round(period / 1e-3), "same")
    rate = _envelope_rate(times, wobble, 0.5, 2.5, period)
    assert rate == pytest.approx(pitch.eigenvalue.real, rel=0.15)


def test_the_steps_line_has_no_flicker_mode():
    # Above ~9 m/s the step's line had an eigenvalue near −1 (its masses' velocities flipped
    # sign from one step to the next and grew: the fast projection's sideways pull was explicit
    # in the line's bend). The projection now solves for the closest point on the constraints
    # (tests/physics/test_line_flicker.py), so the step's Jacobian at 12 m/s has no eigenvalue
    # that flips and grows, the trim notes none, and the flown line's sideways velocities do
    # not cancel from one step to the next (they did to 0.1 % of 0.36 m/s).
    k = shapes.load("rectangular")
    line = sim.LineParams(length=10.0)
    t = trim.trim(k, 12.0, line)
    assert t.can_fly and not any("flickers" in note for note in t.notes)
    lin = t.linearisation
    assert lin is not None and not trim.flips(lin)
    params = trim.sky(k, line)
    st = sim.initial_state(params)
    sim.advance(params, st, sim.Inputs.hold(st), 1e-3, wind.AnalyticWind(12.0), 10_000)
    line = sim.chains(params, st)[0]
    rows = slice(line.start + 1, line.start + line.count - 1)
    before = st.node_vel[rows, 1].copy()
    sim.advance(params, st, sim.Inputs.hold(st), 1e-3, wind.AnalyticWind(12.0), 1)
    after = st.node_vel[rows, 1]
    assert np.abs(before).max() < 0.01
    assert np.abs(after - before).max() < 1e-3
