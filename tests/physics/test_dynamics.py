"""Dynamics of the whole step against mechanics: free fall, torque-free rotation, momentum and
energy balances, step/advance equivalence, convergence in dt and in line stiffness, side force.

Written against the public API only (SimParams, initial_state, step, advance, Inputs, the SimState
read-outs, kite.integrate, shapes.load), so that the kernel's internals may change under it. Rows
of the node arrays are found by what they do (node 0 is held by the hand, joints sit on the kite's
attachment points, free masses move), not by the kernel's layout.
"""

import dataclasses
import math

import numpy as np
import pytest

from physics import aero, kite, shapes, sim, wind

STILL = wind.AnalyticWind(0.0)


def _vacuum(**kw) -> sim.SimParams:
    """No air. SimParams may refuse rho = 0; 1e-12 kg/m³ then, whose forces (~1e-12 N at
    20 m/s) are far below every tolerance here."""
    try:
        return sim.SimParams(rho=0.0, **kw)
    except ValueError:
        return sim.SimParams(rho=1e-12, **kw)


def _dt(p: sim.SimParams, want: float) -> float:
    """``want`` s, or the stability bound if that is smaller (a tighter kernel may ask for it)."""
    return min(want, p.max_dt())


def _bare(name: str = "rectangular") -> shapes.KiteParams:
    return dataclasses.replace(shapes.load(name), tails=())


def _hold(st: sim.SimState, hand: np.ndarray) -> sim.Inputs:
    k = st.hand.shape[0]
    return sim.Inputs(np.asarray(hand, float).reshape(k, 3), np.zeros(k), np.ones(k))


def _bridle(k: shapes.KiteParams, st: sim.SimState) -> np.ndarray:
    return st.kite_pos[0] + kite.quat_to_matrix(st.kite_quat[0]) @ k.bridle


# ----------------------------------------------------------------------------- 1–2. free flight


def _slack_flight(dt: float, v0=(0.0, 0.0, 0.0), seconds: float = 2.0):
    """A bare kite and its line thrown in vacuum, the hand moving on the exact ballistic path.

    The line is laid straight from the hand to the bridle at 80 % of its length (every segment
    20 % slack), and every mass starts with the same velocity: all masses then follow the same
    (discrete) ballistic path, and the hand, which follows the exact one, trails them by at most
    g·dt·t/2 (2 cm at dt = 2 ms, t = 2 s) — far less than a segment's 6 cm of slack. So the line
    must stay slack: zero tension, zero pull on the hand.
    """
    k = _bare()
    p = _vacuum(kites=(k,), hand_height=100.0)  # the kite falls ~20 m: no ground in reach
    st = sim.initial_state(p)
    hand0 = st.hand[0].copy()
    top = _bridle(k, st)
    # Shrink the whole layout toward the hand: every row (the string's, and any unused ones).
    st.node_pos[:] = hand0 + 0.8 * (st.node_pos - hand0)
    st.kite_pos[0] += hand0 + 0.8 * (top - hand0) - top
    v0 = np.asarray(v0, float)
    st.kite_vel[0] = v0
    st.node_vel[:] = v0
    x0 = st.kite_pos[0].copy()
    q0 = st.kite_quat[0].copy()
    g = p.gravity
    n = round(seconds / dt)
    pull = 0.0
    for i in range(1, n + 1):
        t = i * dt
        sim.step(p, st, _hold(st, hand0 + v0 * t + [0.0, 0.0, -0.5 * g * t * t]), dt, STILL)
        pull = max(pull, float(st.tension[0]), float(np.abs(st.hand_force).max()))
    exact = x0 + v0 * seconds + [0.0, 0.0, -0.5 * g * seconds**2]
    return st.kite_pos[0] - exact, pull, g, q0, st


def _free_fall_dts():
    p = _vacuum(kites=(_bare(),))
    top = _dt(p, 2e-3)
    return [top, top / 2, top / 4]


def test_free_fall_in_vacuum_is_the_parabola_with_euler_s_first_order_error():
    seconds = 0.5
    errors = []
    for dt in _free_fall_dts():
        err, pull, g, _, st = _slack_flight(dt, seconds=seconds)
        assert pull == 0.0, "the line went taut: the fall was not free"
        assert not st.crashed[0]
        # Semi-implicit Euler's exact error for constant g: z_n = z0 − g t_n²/2 − g dt t_n/2.
        # 1 µm: round-off and the 1e-12 kg/m³ stand-in for vacuum; a missing or doubled gravity
        # term, or an explicit-Euler position update (error +g dt t/2), is off by centimetres.
        assert err[2] == pytest.approx(-0.5 * g * dt * seconds, abs=1e-6)
        assert np.abs(err[:2]).max() < 1e-6
        errors.append(abs(err[2]))
    # First order: the error halves with dt (exactly, for this scheme; > 1.8x for any first-
    # order scheme's leading term).
    assert errors[0] / errors[1] > 1.8 and errors[1] / errors[2] > 1.8


def test_projectile_in_vacuum_flies_straight_in_x_and_parabolic_in_z():
    dt = _free_fall_dts()[1]
    seconds = 2.0
    err, pull, g, q0, st = _slack_flight(dt, v0=(3.0, 0.0, 4.0), seconds=seconds)
    assert pull == 0.0
    # x = x0 + vx t is integrated exactly by any consistent scheme (no force along x); 1 µm as
    # above. No lateral drift at all: nothing acts along y.
    assert abs(err[0]) < 1e-6
    assert abs(err[1]) < 1e-9
    assert err[2] == pytest.approx(-0.5 * g * dt * seconds, abs=1e-6)
    # No torque, no spin: the attitude stays the launch attitude (1e-6: exact in rho = 0; the
    # 1e-12 kg/m³ stand-in's moments spin the kite up to 1e-9 rad/s).
    np.testing.assert_allclose(st.kite_quat[0], q0, atol=1e-6)
    np.testing.assert_allclose(st.kite_omega[0], 0.0, atol=1e-6)


# ----------------------------------------------------------------------------- 3. rigid body


def _spin(inertia: np.ndarray, w0, dt: float, seconds: float):
    """Torque-free rotation with kite.integrate: ω (N+1, 3) body and L_world (N+1, 3) histories."""
    mass = np.ones(1)
    ii = np.asarray(inertia, float)[None].copy()
    inv = np.linalg.inv(ii[0])[None].copy()
    pos, vel = np.zeros((1, 3)), np.zeros((1, 3))
    quat = np.array([[1.0, 0.0, 0.0, 0.0]])
    om = np.array([w0], dtype=float)
    zero = np.zeros(3)
    n = round(seconds / dt)
    ws = np.empty((n + 1, 3))
    lw = np.empty((n + 1, 3))
    ws[0] = om[0]
    lw[0] = ii[0] @ om[0]
    for i in range(n):
        kite.integrate(0, zero, zero, mass, ii, inv, pos, vel, quat, om, dt)
        ws[i + 1] = om[0]
        lw[i + 1] = kite.quat_to_matrix(quat[0]) @ ii[0] @ om[0]
    return ws, lw


ASYMMETRIC = np.diag([1.0, 2.0, 3.0]) * 1e-2  # kg m², three distinct principal moments


@pytest.mark.parametrize(
    "inertia", [ASYMMETRIC, shapes.load("rectangular").inertia], ids=["diag123", "rectangular"]
)
def test_torque_free_rotation_conserves_energy_and_world_angular_momentum(inertia):
    w0 = np.array([0.9, 3.0, 0.6])  # rad/s, off every principal axis: the body precesses
    seconds = 5.0
    errs = []
    for dt in (1e-3, 5e-4):
        ws, lw = _spin(inertia, w0, dt, seconds)
        lb = ws @ inertia  # body angular momentum I ω (I symmetric)
        energy = 0.5 * np.einsum("ni,ni->n", ws, lb)
        wdot = np.linalg.solve(inertia, -np.cross(ws, lb).T).T
        # Energy: an explicit Euler step of I ω̇ = −ω × Iω changes E by exactly
        # ½ dt² ω̇ᵀ I ω̇ (the first-order term ω·(ω × Iω) vanishes), so over T the drift is at
        # most ½ dt T max(ω̇ᵀ I ω̇): first order in dt. (Measured 0.4 % at 1 ms for diag123.)
        gain = 0.5 * dt * seconds * np.einsum("ni,ij,nj->n", wdot, inertia, wdot).max()
        assert abs(energy[-1] - energy[0]) <= gain * (1 + 1e-9) + 1e-15
        # World angular momentum R(q) I ω: per step R_n(dt² ω̇ × L − ½dt² ω × (ω × L)) + O(dt³),
        # so |ΔL|/|L| ≤ dt T max(|ω̇| + ½|ω|²) (measured 25x below this bound). Without the
        # gyroscopic term ω stays fixed in the body and L_world turns with the body: O(1) error.
        rel = np.linalg.norm(lw - lw[0], axis=1).max() / np.linalg.norm(lw[0])
        bound = dt * seconds * (np.linalg.norm(wdot, axis=1) + 0.5 * (ws**2).sum(1)).max()
        assert rel < bound
        errs.append(rel)
    assert errs[0] / errs[1] > 1.8  # first order (2.0 measured)


def _flip_setup(axis: int, w_main: float = 5.0, rel_eps: float = 1e-3):
    w = np.full(3, rel_eps * w_main)
    w[axis] = w_main
    return w


def test_rotation_about_the_intermediate_axis_flips():
    # Dzhanibekov effect. Linearised about ω = (0, W, 0): the perturbation grows as e^{λt} with
    # λ = W √((I2 − I1)(I3 − I2)/(I1 I3)) = W/√3 here, so it needs at least t* = ln(W/ε)/λ to
    # reach O(W); the flip (ω_y through zero) follows soon after. Measured 2.98 s vs t* = 2.39 s.
    big, eps = 5.0, 5e-3
    dt = 1e-3
    lam = big * math.sqrt((2 - 1) * (3 - 2) / (1 * 3))
    t_star = math.log(big / eps) / lam
    ws, _ = _spin(ASYMMETRIC, _flip_setup(1, big, eps / big), dt, 6.0)
    assert (ws[:, 1] < 0).any(), "no flip: rotation about the intermediate axis stayed put"
    t_flip = int(np.argmax(ws[:, 1] < 0)) * dt
    assert t_star < t_flip < 2 * t_star
    assert ws[:, 1].min() < -0.99 * big  # a full reversal (energy and |L| are conserved)
    # Reference: Euler's equations to 1e-11 by scipy. The scheme is first order: the flip time
    # is off by 3.8 dt at dt = 1 ms, 3.6 dt at 0.5 ms; 10 dt allows for that.
    from scipy.integrate import solve_ivp

    def rhs(_t, w):
        return np.linalg.solve(ASYMMETRIC, -np.cross(w, ASYMMETRIC @ w))

    def crossing(_t, w):
        return w[1]

    ref = solve_ivp(rhs, (0.0, 6.0), ws[0], rtol=1e-11, atol=1e-13, events=crossing)
    assert abs(t_flip - ref.t_events[0][0]) < 10 * dt


@pytest.mark.parametrize("axis", [0, 2], ids=["smallest", "largest"])
def test_rotation_about_the_smallest_and_largest_axes_is_stable(axis):
    big, eps = 5.0, 5e-3
    ws, _ = _spin(ASYMMETRIC, _flip_setup(axis, big, eps / big), 1e-3, 10.0)
    # Linearised, the perturbation circles on an ellipse through its start: at most
    # ε·√(ratio of the moments' differences) ≈ 2ε here (2.1ε and 1.6ε measured); an unstable
    # axis would let it grow to W = 1000ε.
    assert np.abs(np.delete(ws, axis, axis=1)).max() < 5 * eps
    assert ws[:, axis].min() > 0.99 * big


# ----------------------------------------------------------------------------- 4. balances


def _pinned_rows(p: sim.SimParams, st: sim.SimState) -> list[int]:
    """Rows held by the hand (node 0) or by the kite (the bridle, each tail's attachment)."""
    rows = [0]
    rot = kite.quat_to_matrix(st.kite_quat[0])
    k = p.kites[0]
    for a in [k.bridle] + [np.array([t.attach[0], t.attach[1], 0.0]) for t in k.tails]:
        d = np.linalg.norm(st.node_pos - (st.kite_pos[0] + rot @ a), axis=1)
        assert d.min() < 1e-9, "a joint is not on its attachment point"
        rows.append(int(np.argmin(d)))
    return rows


@pytest.fixture(scope="module")
def pendulum():
    """The rectangular kite with its tails swinging on its line in vacuum from 20° elevation.

    Sampled every step: the impulse of the external forces on kite + free masses (gravity and
    the hand's force on the line, −hand_force), energy, reach, tension. In vacuum and with no
    aerodynamic damping the kite tumbles (~13 rad/s) and its tails snatch taut (3.15 s), so the
    internal forces are large and abrupt.
    """
    p = _vacuum(kites=(shapes.load("rectangular"),), hand_height=40.0)  # lowest mass > 10 m up
    k = p.kites[0]
    st = sim.initial_state(p, elevation_deg=20.0)
    dt = _dt(p, 1e-3)
    sim.step(p, st, sim.Inputs.hold(st), dt, STILL)
    before = st.node_pos.copy()
    sim.step(p, st, sim.Inputs.hold(st), dt, STILL)
    pinned = _pinned_rows(p, st)
    moving = np.linalg.norm(st.node_pos - before, axis=1) > 0
    free = np.flatnonzero(moving & (st.node_mass > 0))
    free = np.setdiff1d(free, pinned)
    m = st.node_mass[free]
    total_mass = k.mass + m.sum()
    g = p.gravity

    def momentum():
        return k.mass * st.kite_vel[0] + (m[:, None] * st.node_vel[free]).sum(0)

    def energy():
        w = st.kite_omega[0]
        kin = 0.5 * k.mass * st.kite_vel[0] @ st.kite_vel[0] + 0.5 * w @ k.inertia @ w
        kin += 0.5 * (m * (st.node_vel[free] ** 2).sum(1)).sum()
        return kin + g * (k.mass * st.kite_pos[0, 2] + (m * st.node_pos[free, 2]).sum())

    p0, e0 = momentum(), energy()
    impulse = np.zeros(3)
    energies, reach, tension = [], [], []
    n = round(4.0 / dt)
    for _ in range(n):
        sim.step(p, st, sim.Inputs.hold(st), dt, STILL)
        impulse += (-st.hand_force[0] - [0.0, 0.0, total_mass * g]) * dt
        energies.append(energy())
        reach.append(np.linalg.norm(_bridle(k, st) - st.hand[0]))
        tension.append(float(st.tension[0]))
    return {
        "p": p,
        "st": st,
        "dp": momentum() - p0,
        "impulse": impulse,
        "mg_t": total_mass * g * n * dt,
        "e0": e0,
        "energy": np.array(energies),
        "reach": np.array(reach),
        "tension": np.array(tension),
        "weight": k.mass * g,
    }


def test_internal_forces_cancel_momentum_of_kite_line_and_tails(pendulum):
    r = pendulum
    assert not r["st"].crashed[0]
    assert r["tension"].max() > 5 * r["weight"]  # the line did pull hard (a taut swing)
    # Δ(momentum of kite + free masses) = ∫ (gravity − hand_force) dt: the string's pull on the
    # kite and the tails' pulls are internal. Residual measured 1.1e-3 N s (x) over 4 s: the tails'
    # pull reaches the kite one step late, (F_tail(0) − F_tail(T))·dt ≈ 2 × 0.6 N × 1 ms, plus
    # ~7e-4 N s where the snatches' read-out (final-position direction) differs from the
    # iterations' impulse. 3e-3 N s is 0.1 % of M g T; dropping the string's reaction on the kite
    # or a tail's pull misses ~1 N s.
    err = r["dp"] - r["impulse"]
    assert np.abs(err).max() < 3e-3, err
    assert abs(r["dp"][2]) > 0.3  # the balance is not trivially 0 = 0


def test_vacuum_pendulum_stays_on_its_line_and_only_loses_energy(pendulum):
    r = pendulum
    line = r["p"].line
    # Reach: the bridle is never farther than the rest length plus the elastic stretch. 1 %
    # strain needs EA/100 = 15 N, above the 9 N snatch (measured max reach 29.997 m).
    assert r["reach"].max() < line.length * 1.01
    # Energy of kite (translation, rotation, height) and free masses: the projection's inelastic
    # snatches, the line's damper and the (artificial) yaw damping only dissipate; semi-implicit
    # Euler's own error in gravity is −½ m g² dt² a step. 1e-4 J (3e-6 of E) for round-off and the
    # gyroscopic term's ½dt² ω̇ᵀIω̇ gain; measured max E − E0 = −3e-6 J, and 1.5 J lost by 4 s.
    assert r["energy"].max() < r["e0"] + 1e-4
    assert r["energy"][-1] < r["e0"] - 0.1  # the snatches did dissipate


# ----------------------------------------------------------------------------- 5. advance = step


def _flying(name="rectangular", seconds=0.5):
    p = sim.SimParams(kites=(shapes.load(name),))
    dt = _dt(p, 1e-3)
    st = sim.initial_state(p)
    sim.advance(p, st, sim.Inputs.hold(st), dt, wind.AnalyticWind(5.0), round(seconds / dt))
    return p, st, dt


FIELDS = ("kite_pos", "kite_vel", "kite_quat", "kite_omega", "node_pos", "node_vel", "tension")


def test_advance_of_n_steps_is_n_steps_with_a_held_hand():
    p, a, dt = _flying()
    b = a.copy()
    w = wind.AnalyticWind(5.0)
    sim.advance(p, a, sim.Inputs.hold(a), dt, w, 200)
    for _ in range(200):
        sim.step(p, b, sim.Inputs.hold(b), dt, w)
    # The same arithmetic in the same order: equal to round-off (measured bit-identical).
    for f in FIELDS:
        np.testing.assert_allclose(getattr(a, f), getattr(b, f), rtol=0, atol=1e-9, err_msg=f)
    assert a.time == pytest.approx(b.time, abs=1e-12)


def test_advance_moves_the_hand_as_steps_along_the_interpolated_path():
    p, a, dt = _flying()
    b = a.copy()
    w = wind.AnalyticWind(5.0)
    n = 200
    h0 = a.hand.copy()
    h1 = h0 + np.array([[-0.5, 0.3, 0.2]])  # a 0.6 m tug over 0.2 s
    sim.advance(p, a, _hold(a, h1), dt, w, n)
    for i in range(1, n + 1):
        sim.step(p, b, _hold(b, h0 + (h1 - h0) * i / n), dt, w)
    np.testing.assert_array_equal(a.hand, b.hand)
    # The targets agree to round-off (h0 + (h1 − h0)·i/n computed in two places): measured
    # 4e-13 m on positions, 2e-11 m/s on velocities (the hand's velocity is a difference / dt).
    for f in ("kite_pos", "node_pos"):
        np.testing.assert_allclose(getattr(a, f), getattr(b, f), rtol=0, atol=1e-9, err_msg=f)
    for f in ("kite_vel", "node_vel"):
        np.testing.assert_allclose(getattr(a, f), getattr(b, f), rtol=0, atol=1e-7, err_msg=f)


# ----------------------------------------------------------------------------- 6. dt convergence


@pytest.mark.slow
def test_flight_converges_at_first_order_in_dt():
    # From steady flight (10 s in 5 m/s), a 1 m/s sideways kick, then 2 s: smooth dynamics with
    # the line taut throughout (a launch from rest snatches the line and converges erratically;
    # the vacuum pendulum's slack/taut events give p ≈ 0.8). Semi-implicit Euler with the
    # projection is first order: measured p = 1.01, 0.91 for dt = 1, 0.5, 0.25, 0.125 ms. At
    # 2 ms the error is 8x the 1 ms one (near the stability bound), so it is left out.
    w = wind.AnalyticWind(5.0)
    p, st0, _ = _flying(seconds=10.0)
    st0.kite_vel[0, 1] += 1.0
    top = _dt(p, 1e-3)
    ends = []
    for dt in (top, top / 2, top / 4, top / 8):
        st = st0.copy()
        sim.advance(p, st, sim.Inputs.hold(st), dt, w, round(2.0 / dt))
        ends.append(st.kite_pos[0].copy())
    d = [np.linalg.norm(ends[i] - ends[i + 1]) for i in range(3)]
    orders = [math.log2(d[i] / d[i + 1]) for i in range(2)]
    assert all(0.6 < o < 1.6 for o in orders), orders
    assert d[-1] < 1e-3  # m: the finest pair agrees to 0.3 mm (measured)


# ----------------------------------------------------------------------------- 7. stiff line


@pytest.mark.slow
def test_stiff_line_approaches_the_inextensible_limit():
    # 10 s in 5 m/s wind. The projection's stopping tolerance is tightened to 1e-10: at the
    # default 1e-6 (relative strain) a 1e7 N line's strain (5e-7) is below what the solver
    # resolves. EA stops at 1e6 N: the kite's bounce on a 1e7 N line, √(EA/(L m))/2π ≈ 430 Hz,
    # is beyond what dt = 1 ms resolves (Nyquist 500 Hz), so that flight is not the limit's.
    w = wind.AnalyticWind(5.0)
    k = shapes.load("rectangular")
    out = {}
    for ea in (1e4, 1e5, 1e6, math.inf):
        p = sim.SimParams(
            kites=(k,),
            line=sim.LineParams(axial_stiffness=ea),
            projection_iterations=50,
            projection_tol=1e-10,
        )
        dt = _dt(p, 1e-3)
        st = sim.initial_state(p)
        sim.advance(p, st, sim.Inputs.hold(st), dt, w, round(10.0 / dt))
        assert not st.crashed[0]
        out[ea] = (np.linalg.norm(_bridle(k, st) - st.hand[0]), float(st.tension[0]), st)
    length = sim.LineParams().length
    reach_inf, t_inf, st_inf = out[math.inf]
    assert reach_inf <= length  # an inextensible line only sags
    prev_dx, prev_dt = math.inf, math.inf
    for ea in (1e4, 1e5, 1e6):
        reach, tension, st = out[ea]
        # Each segment stretches by T_j/EA of its length: the reach exceeds the inextensible
        # one by L·T̄/EA, T̄ the mean tension along the line, between T − W (W = the line's
        # 0.18 N weight, 3.4 % of T) and T. Measured ratio 0.985 at every EA.
        ratio = (reach - reach_inf) * ea / (length * tension)
        assert 0.95 < ratio < 1.0, (ea, ratio)
        # The state and the tension converge to the inextensible flight's, monotonically, ~1/EA
        # (measured 1.6e-3, 1.6e-4, 1.5e-5 m; 1.8e-3, 2.2e-4, 3.0e-5 N).
        dx = np.linalg.norm(st.kite_pos[0] - st_inf.kite_pos[0])
        dtn = abs(tension - t_inf)
        assert dx < 0.3 * prev_dx and dtn < 0.3 * prev_dt, (ea, dx, dtn)
        assert dx < 3 * length * tension / ea  # within 3x the stretch L T/EA (1.0x measured)
        prev_dx, prev_dt = dx, dtn
    assert prev_dx < 1e-3 and prev_dt < 1e-3 * t_inf


# ----------------------------------------------------------------------------- side force


@pytest.mark.parametrize("name", ["rectangular", "diamond"])
@pytest.mark.parametrize("alpha_deg", [5.0, 20.0, 45.0])
def test_roll_strips_give_the_side_force_of_a_sideslip(name, alpha_deg):
    # A kite at rest in still air but moving sideways (along body x) and slightly into its face:
    # the relative flow is u = (−U cos α, 0, U sin α) in the body frame. The pitch strips see no
    # chordwise flow (u_y = 0), so any body-x force is the roll strips' side force: the chordwise
    # part of each roll strip's lift + drag, sign(u_x)·½ρ S U²·(CD cos α − CL sin α). For a flat
    # plate with a normal force only this is the skin-friction drag; the paper's table gives
    # (CD cos α − CL sin α) = +0.007 at 5°, +0.010 at 20° for the rectangle's one roll strip (the
    # force points downstream: it opposes the sideslip) and −0.016 at 45° (the lift, tilted
    # forward, wins: it points toward the leading edge); area-weighted over the diamond's five
    # strips +0.007, −0.006, −0.022 (it crosses zero near 10°, which is why 10° is not used). So
    # the sign is the table's, and the test checks it through the formula.
    p = sim.SimParams(kites=(_bare(name),))
    k = p.kites[0]
    st = sim.initial_state(p)
    speed = 5.0
    a = math.radians(alpha_deg)
    u = np.array([-speed * math.cos(a), 0.0, speed * math.sin(a)])
    rot = kite.quat_to_matrix(st.kite_quat[0])
    st.kite_vel[0] = rot @ -u
    st.kite_omega[0] = 0.0
    sim.step(p, st, sim.Inputs.hold(st), _dt(p, 1e-3), STILL)
    fb = rot.T @ st.aero_force[0]  # the loads are taken at the step's start attitude
    q = 0.5 * p.rho * speed**2
    expected = 0.0
    for x0, y0, x1, y1 in k.roll_strips:
        cl, cd, _ = aero.plate_coefficients(alpha_deg, (y1 - y0) / (x1 - x0))
        expected += q * (x1 - x0) * (y1 - y0) * (cd * math.cos(a) - cl * math.sin(a))
    expected *= math.copysign(1.0, u[0])
    # Order of magnitude: ~1 % of ½ρSU² (5.4 N for the rectangle), 0.03–0.09 N: small, but with
    # the roll strips' force removed it is exactly 0. 1e-6 relative: the same formula, summed in
    # another order; the line's tension is 0 in the launch state, so the spar's bow (S/S₀) is 1.
    assert abs(expected) > 5e-3 * q * k.area
    assert fb[0] == pytest.approx(expected, rel=1e-6)
