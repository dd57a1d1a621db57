"""The steady flight of a kite design linearised: the full simulation step's fixed point near the
static trim and its Jacobian there, which the modes (physics.design.trim_modes) come from.

The modes are those of the full simulation step (:func:`physics.sim.step`) about its steady
flight. The steady state is the step's fixed point: from the static trim (the kite, its line and
tails placed as the statics says, flown for one step) Newton's method on x = Φ(x), Φ
one step with the hand held still, refines every state variable; so an unstable equilibrium is
found as well as a stable one, which flying to rest could not do. The Jacobian J = ∂Φ/∂x is taken
by central differences over the *whole* state (:class:`StateLayout`: the kite's position,
velocity, attitude and angular velocity, every mass of the line and tails, and the two read-outs
the next step reads back — the line's tension, which bows the spar, and the tails' pull): about
760 numbers for a 30 m line, two steps a column, half a second. Perturbing only the kite and
letting the line follow would hang the kite on its top segment's stiffness instead of the whole
line's, and lose the line's own swing. The step is made differentiable there by two numerical
choices (:func:`linear_sky`): a converged projection and taut tails.

Pure numerics: no clocks, threads or prints. Units SI. Frames and signs: docs/conventions.md.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
import scipy.linalg

from physics import kite, sim, wind
from physics.design.trim_statics import (
    Air,
    LineShape,
    StaticTrim,
    line_shape,
    rest_frame,
    static_trim,
    stretched_length,
    tail_loads,
)
from physics.shapes import KiteParams
from physics.sim import table

#: Central-difference steps of the Jacobian, in each component's unit (m, m/s, rad, rad/s, N).
#: Measured (rectangular, yakko at 5 m/s): the slowest eigenvalues agree to 1e-3 1/s for steps
#: of 1e-5, 3e-5 and 1e-4, while steps of 1e-6 and below are swamped by the projection's
#: convergence noise (1e-11 of the strain: the slowest rate moves from −0.19 to −0.10 1/s at
#: 1e-7) and forward differences are 10 % off.
JACOBIAN_EPS = 1e-5
#: The tails' node positions take a smaller step, within their segments' stretch (below).
JACOBIAN_TAIL_EPS = 1e-6
#: The Jacobian's step is taken with the projection converged this tightly (relative strain): the
#: default 1e-6 stops after a variable number of iterations, and one iteration more or fewer
#: between +ε and −ε would be a jump of ~3e-7 m, far above the ε the differences resolve.
JACOBIAN_PROJECTION_TOL = 1e-11
JACOBIAN_PROJECTION_ITERATIONS = 60
#: For the Jacobian each tail stretches by this strain in its tip segment (see linear_sky): its
#: segments then stay taut by 1e-4 × their length (16 µm for the presets' 16 cm), beyond the
#: JACOBIAN_TAIL_EPS perturbations, while the whole tail stretches by ~1e-3 (1.6 mm of 1.6 m).
#: Stiffer still changes little: the yakko's fastest-growing rate is 0.474 1/s at 1e-4,
#: 0.485 at 1e-5, 0.49 at 1e-6 (at 1e-3, a soft tail, 0.27).
TAIL_TIP_STRAIN = 1e-4
#: The fixed point is accepted when no kinematic state variable changes by more than this over
#: a step (m, m/s, rad, rad/s: a kite accelerating by 1e-5 m/s² is at rest for every figure
#: reported) and the read-outs the step carries over (the tension, the tails' pull) by no more
#: than FIXED_POINT_FORCE_TOL (N): the projection, converged to 1e-11 of its strain, leaves them
#: 1e-7 N of noise.
FIXED_POINT_TOL = 1e-8
FIXED_POINT_FORCE_TOL = 1e-6
FIXED_POINT_ITERATIONS = 12
#: Newton moving the state by more than this (m, m/s, rad, ...) takes the Jacobian again at the
#: fixed point. From the settled static trim it moves ~1e-4, and the Jacobians there and at the
#: fixed point give the same eigenvalues to 0.004 1/s (rectangular, 5 m/s): one is enough.
JACOBIAN_REUSE = 1e-3
#: Jacobians Newton may take (each a few tenths of a second): the first at the settled static
#: trim, more where the chord iterations stall before FIXED_POINT_TOL.
NEWTON_JACOBIANS = 3
#: Steps flown from the placed static trim before Newton (see :func:`linearise`): one step puts a
#: tail's first mass where the step keeps it. Longer only drifts at high winds, where the step's
#: line flickers from step to step (trim_modes.FLIP_ANGLE): from 50 steps Newton did not converge
#: at 15 m/s.
SETTLE_STEPS = 1
#: Jacobians are taken up to this many state variables (a 90 m line: 2300; its eigenvalues take
#: ~10 s); a longer line gets the static trim and a note.
MAX_STATE = 2400


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Quaternion product a ⊗ b, (w, x, y, z)."""
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


def _qexp(v: np.ndarray) -> np.ndarray:
    """Unit quaternion of the rotation vector v (3,) rad."""
    th = float(np.linalg.norm(v))
    if th < 1e-300:
        return np.array([1.0, 0.0, 0.0, 0.0])
    return np.concatenate([[math.cos(th / 2)], math.sin(th / 2) * v / th])


def _qlog(q: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) rad of the unit quaternion q (the short way round)."""
    if q[0] < 0:
        q = -q
    s = float(np.linalg.norm(q[1:]))
    if s < 1e-300:
        return np.zeros(3)
    return 2.0 * math.atan2(s, float(q[0])) * q[1:] / s


@dataclass(frozen=True)
class StateLayout:
    """The state vector x that the Jacobian is taken over, (size,) mixed units, for kite 0.

    Its blocks are the state table's fields with a ``linear`` place (physics.sim.table), in that
    order: the kite's CG position (3) m and velocity (3) m/s, world; its attitude as the rotation
    vector δθ (3) rad, body frame, from ``q_ref`` (q = q_ref ⊗ exp δθ); its angular velocity (3)
    rad/s, body; the line's tension (1) N, which bows the spar in the next step; the pull of
    every chain on the kite (3 per chain, the line's first) N, of which the tails' is read back
    by the next step's force sum; then the positions (3 per node) m and the velocities (3 per
    node) m/s of every node in use (``rows``: the line's, hand first, then each tail's, as
    ``sim.chains``). Nodes the step holds (the hand's, those on the kite) are included: the step
    overwrites them, so their columns of the Jacobian vanish and they give structural eigenvalues
    μ = 0 that :func:`modes` drops. A KITE field takes kite 0's row, a CHAIN field every chain's,
    a NODE field the ``rows``; a (4,) field is an attitude (its rotation vector).
    """

    q_ref: np.ndarray
    rows: np.ndarray
    n_chains: int

    def width(self, f: table.Field) -> int:
        """Entries of field ``f`` in x."""
        per_row = 3 if f.shape == (4,) else int(np.prod(f.shape, dtype=np.int64))
        n = {table.KITE: 1, table.CHAIN: self.n_chains, table.NODE: len(self.rows)}[f.rows]
        return per_row * n

    @cached_property
    def blocks(self) -> dict[str, slice]:
        """Each linearised field's slice of x, by name."""
        out, at = {}, 0
        for f in table.linear():
            out[f.name] = slice(at, at + self.width(f))
            at += self.width(f)
        return out

    @property
    def kite(self) -> slice:
        """The kite's rigid-body blocks (position, velocity, attitude, angular velocity)."""
        return slice(self.blocks["kite_pos"].start, self.blocks["kite_omega"].stop)

    @property
    def forces(self) -> slice:
        """The read-outs the next step reads back (tension, pulls), N."""
        return slice(self.blocks["tension"].start, self.blocks["chain_pull"].stop)

    @property
    def node0(self) -> int:
        return self.blocks["node_pos"].start

    @property
    def vel0(self) -> int:
        return self.blocks["node_vel"].start

    @property
    def size(self) -> int:
        return max(b.stop for b in self.blocks.values())

    @staticmethod
    def of(params: sim.SimParams, state: sim.SimState) -> StateLayout:
        """The layout of ``state`` (kite 0), its attitude the reference."""
        rows = np.concatenate(
            [np.arange(c.start, c.start + c.count) for c in sim.chains(params, state)]
        )
        return StateLayout(state.kite_quat[0].copy(), rows, len(state.chain_pull))

    def _rows(self, f: table.Field) -> Any:
        return {table.KITE: 0, table.CHAIN: slice(None), table.NODE: self.rows}[f.rows]

    def pack(self, state: sim.SimState) -> np.ndarray:
        """x (size,) of ``state``."""
        parts = []
        for f in table.linear():
            v = getattr(state, f.name)[self._rows(f)]
            if f.shape == (4,):
                v = _qlog(_qmul(self.q_ref * np.array([1.0, -1.0, -1.0, -1.0]), v))
            parts.append(np.ravel(v))
        return np.concatenate(parts)

    def unpack(self, x: np.ndarray, template: sim.SimState) -> sim.SimState:
        """A copy of ``template`` holding x (size,)."""
        st = template.copy()
        for f in table.linear():
            v = x[self.blocks[f.name]]
            if f.shape == (4,):
                v = _qmul(self.q_ref, _qexp(v))
            arr = getattr(st, f.name)
            rows = self._rows(f)
            arr[rows] = v.reshape(np.shape(arr[rows]))
        return st


def sky(k: KiteParams, line: sim.LineParams | None = None, air: Air | None = None) -> sim.SimParams:
    """One kite's sky as the time simulation flies it (kite ``k`` on ``line`` in ``air``)."""
    air = air or Air()
    return sim.SimParams(
        kites=(k,),
        line=line or sim.LineParams(),
        rho=air.rho,
        gravity=air.gravity,
        aero_model=air.aero_model,
        hand_height=air.hand_height,
    )


def linear_sky(k: KiteParams, line: sim.LineParams, air: Air, wind_speed: float) -> sim.SimParams:
    """The sky the Jacobian is taken in: :func:`sky`'s, with two numerical differences.

    - The projection is converged to JACOBIAN_PROJECTION_TOL (see there).
    - Each tail is given an axial compliance — a paper streamer does stretch a little — so that
      its tip segment stretches by TAIL_TIP_STRAIN under its load. The step's tails are
      inextensible and one-sided: hanging in uniform flow every mass is pushed the same way in
      the step's predictor, so every segment but the first sits exactly at its rest length, on
      the edge between taut and slack, where the step is not differentiable (the flown steady
      state flickers there with a period of two steps, at 1e-5 m/s). Stretched, they are taut,
      as a tail under load is. Measured against the step's own tails (tests/physics/design):
      the kite's attitude after a kick follows the flown one to a few per cent, including the
      yakko's growing 5 Hz roll; a tail at rest relative to its kite instead damps it out.
    """
    params = sim.SimParams(
        kites=(k,),
        line=line,
        rho=air.rho,
        gravity=air.gravity,
        aero_model=air.aero_model,
        hand_height=air.hand_height,
        projection_tol=JACOBIAN_PROJECTION_TOL,
        projection_iterations=JACOBIAN_PROJECTION_ITERATIONS,
    )
    compliance = params.packed.model.c_compliance.copy()
    for c, (t, (_a, drag, w)) in enumerate(
        zip(k.tails, tail_loads(k, wind_speed, air), strict=True), start=1
    ):
        # The tip mass carries half a segment of the load of n − ½ segments.
        tip = math.hypot(drag, w * air.gravity) * 0.5 / (t.segments - 0.5)
        compliance[c] = 4.0 * TAIL_TIP_STRAIN / max(tip, 1e-12)  # 4 / EA with EA = tip / strain
    # Stretched tails are a numerical device of the linearisation, not a parameter of a kite.
    return params.with_model(c_compliance=compliance)


def placed_state(
    params: sim.SimParams, st: StaticTrim, shape: LineShape, wind_speed: float, air: Air
) -> sim.SimState:
    """The sky of ``params`` with its kite, line and tails where the static trim puts them, at
    rest: the kite at α, its bridle on the line's top node, each tail straight along its pull
    (its segments stretched as the sky's tails stretch), and the read-outs the next step reads
    back (the tension, which bows the spar, and the tails' pull) at their static values."""
    k = params.kites[0]
    loads = st.loads
    assert loads is not None
    state = sim.initial_state(params, 0.0, 45.0, 90.0 - math.degrees(st.alpha))
    rot, _, _ = rest_frame(st.alpha)
    state.kite_quat[0] = kite.matrix_to_quat(rot)
    hand = state.hand[0].copy()
    state.kite_pos[0] = hand + shape.nodes[-1] - rot @ k.bridle
    rows = sim.views.Layout(params, state)
    state.node_pos[rows.string_rows(0)] = hand + shape.nodes
    state.seg_rest[rows.segment_rows(0)] = shape.rest
    state.tension[0] = float(np.linalg.norm(loads.line_pull))
    state.chain_pull[0] = loads.line_pull
    md = params.packed.model
    for c, (t, (_a, drag, w)) in enumerate(
        zip(k.tails, tail_loads(k, wind_speed, air), strict=True), start=1
    ):
        pull = np.array([drag, 0.0, -w * air.gravity])
        size = float(np.linalg.norm(pull))
        # Segment j holds the masses beyond it: n − j − ½ of the n − ½ segments' load.
        n = t.segments
        ea = 4.0 / md.c_compliance[c] if md.c_compliance[c] > 0.0 else math.inf
        seg = [
            stretched_length(t.length / n, size * (n - j - 0.5) / (n - 0.5), ea) for j in range(n)
        ]
        along = np.concatenate([[0.0], np.cumsum(seg)])
        top = state.kite_pos[0] + rot @ md.c_attach[c]
        state.node_pos[rows.chain_rows(c)] = top + along[:, None] * pull / size
        state.chain_pull[c] = pull
    state.kite_vel[:] = 0.0
    state.kite_omega[:] = 0.0
    state.node_vel[:] = 0.0
    return state


@dataclass(frozen=True)
class Linearisation:
    """The step linearised about its fixed point (one kite in a steady level wind).

    params: the sky of :func:`linear_sky`. wind: the wind. dt: s, the step.
    state: the fixed point x* = Φ(x*) of one step with the hand held still. layout: how x is laid
    out (:class:`StateLayout`). x: (n,) the fixed point as a vector. jacobian: (n, n) ∂Φ/∂x at
    x*, central differences (:func:`_jacobian`). residual: |Φ(x*) − x*| over its tolerances
    (FIXED_POINT_TOL, FIXED_POINT_FORCE_TOL). converged: residual ≤ 1.
    """

    params: sim.SimParams
    wind: wind.AnalyticWind
    dt: float
    state: sim.SimState
    layout: StateLayout
    x: np.ndarray
    jacobian: np.ndarray = field(repr=False)
    residual: float
    converged: bool

    @cached_property
    def eigen(self) -> tuple[np.ndarray, np.ndarray]:
        """The Jacobian's eigenvalues μ (n,) and right eigenvectors (n, n), columns (computed
        once: a few tenths of a second for n ≈ 760)."""
        mu, vecs = np.linalg.eig(self.jacobian)
        return mu, vecs

    def step(self, x: np.ndarray, n_steps: int = 1) -> np.ndarray:
        """Φⁿ(x): ``n_steps`` steps of this sky from the state vector x (n,), hand held."""
        st = self.layout.unpack(x, self.state)
        sim.advance(self.params, st, sim.Inputs.hold(st), self.dt, self.wind, n_steps)
        return self.layout.pack(st)


def _jacobian(lin: Linearisation) -> tuple[np.ndarray, np.ndarray]:
    """∂Φ/∂x (n, n) at ``lin.x`` by central differences, and Φ(x) (n,).

    Steps: JACOBIAN_EPS, JACOBIAN_TAIL_EPS for the tails' node positions (see there).
    """
    lay = lin.layout
    x = lin.x
    n = len(x)
    eps = np.full(n, JACOBIAN_EPS)
    line_rows = int(sim.chains(lin.params, lin.state)[0].count)
    eps[lay.node0 + 3 * line_rows : lay.vel0] = JACOBIAN_TAIL_EPS
    jac = np.empty((n, n))
    for i in range(n):
        xp = x.copy()
        xp[i] += eps[i]
        jac[:, i] = lin.step(xp)
        xp[i] = x[i] - eps[i]
        jac[:, i] -= lin.step(xp)
    jac /= 2.0 * eps[None, :]
    return jac, lin.step(x)


def linearise(
    k: KiteParams,
    wind_speed: float,
    line: sim.LineParams | None = None,
    air: Air | None = None,
    static: StaticTrim | None = None,
) -> Linearisation:
    """The step's fixed point near the static trim and its Jacobian there.

    From the placed static trim (:func:`placed_state`) flown for SETTLE_STEPS, Newton's method
    on Φ(x) − x = 0 as a chord method: the Jacobian of the start serves every iteration (the
    statics put the kite within ~1e-4 of the fixed point, so it barely changes) until they stall;
    it is taken again where they have not converged or moved the state by more than
    JACOBIAN_REUSE, at most NEWTON_JACOBIANS times. An unstable equilibrium is found as well as a
    stable one. Raises ValueError when the static trim has no equilibrium to start from, the
    state would have more than MAX_STATE variables, or the placed kite does not fly a step.
    """
    line = line or sim.LineParams()
    air = air or Air()
    static = static or static_trim(k, wind_speed, air)
    if static.loads is None:
        raise ValueError("the static trim has no equilibrium to linearise about")
    params = linear_sky(k, line, air, wind_speed)
    wnd = wind.AnalyticWind(wind_speed)
    dt = sim.default_dt(params)
    shape = line_shape(static.loads.line_pull, line, wind_speed, air)
    state = placed_state(params, static, shape, wind_speed, air)
    # A step settles what the statics does not place: the step puts a tail's first mass where
    # its attachment is before the line's pull acts (1e-4 m off the statics).
    sim.advance(params, state, sim.Inputs.hold(state), dt, wnd, SETTLE_STEPS)
    if state.kite_status[0] != sim.KITE_FLYING:
        raise ValueError(f"the placed static trim does not fly: {state.outcome(0)}")
    layout = StateLayout.of(params, state)
    n = layout.size
    if n > MAX_STATE:
        raise ValueError(
            f"the {line.length:g} m line makes {n} state variables; the modes are computed up "
            f"to {MAX_STATE} (a line of about 90 m)"
        )
    lin = Linearisation(params, wnd, dt, state, layout, layout.pack(state), np.eye(n), 0.0, False)
    for _ in range(NEWTON_JACOBIANS):
        jac, fx = _jacobian(lin)
        lin = dataclasses.replace(lin, jacobian=jac)
        x = lin.x
        best = (_residual(layout, fx - x), x)
        if best[0] <= 1.0:
            break
        lu = scipy.linalg.lu_factor(jac - np.eye(n))
        misses = 0
        for _ in range(FIXED_POINT_ITERATIONS):  # the chord method on this Jacobian
            x = x - scipy.linalg.lu_solve(lu, fx - x)
            fx = lin.step(x)
            r = _residual(layout, fx - x)
            if r < best[0]:
                best, misses = (r, x), 0
            else:
                misses += 1
            if best[0] <= 1.0 or misses >= 2 or not math.isfinite(r):
                break
        x = best[1]
        state = layout.unpack(x, state)
        layout = StateLayout(state.kite_quat[0].copy(), layout.rows, layout.n_chains)
        moved = float(np.max(np.abs(x - lin.x)))
        lin = Linearisation(params, wnd, dt, state, layout, layout.pack(state), jac, best[0], False)
        if moved == 0.0 or (best[0] <= 1.0 and moved < JACOBIAN_REUSE):
            break  # converged, the Jacobian of the start serving here to its own accuracy
        # Not converged yet, or converged far from where the Jacobian was taken: take it again.
    return dataclasses.replace(lin, converged=lin.residual <= 1.0)


def _residual(layout: StateLayout, r: np.ndarray) -> float:
    """|Φ(x) − x| (n,) against its tolerances: the largest of the kinematic part over
    FIXED_POINT_TOL and the read-outs' (tension, pulls) over FIXED_POINT_FORCE_TOL."""
    kin = float(max(np.max(np.abs(r[layout.kite])), np.max(np.abs(r[layout.node0 :]))))
    return max(
        kin / FIXED_POINT_TOL, float(np.max(np.abs(r[layout.forces]))) / FIXED_POINT_FORCE_TOL
    )
