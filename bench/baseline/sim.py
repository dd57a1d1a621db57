"""One simulation step, as the paper's procedure (§3.5), vectorised over kites and chains.

``step(params, state, inputs, dt)`` advances every kite, its string and its tails by ``dt`` s; the
body of the compiled loop (:func:`_advance`) is the paper's list of phases:

1. move the end of the string (the hand) by the input; reel the line in or out;
2. string and tail tensions: gravity and drag on every mass; the tails' pull on the kite;
3. lift and drag on every pitch and roll strip of every kite, with the spar's bow shrinking S;
4. F = L + D + G + T_string + T_tail and the moment about the CG (with artificial yaw damping);
5. translate and rotate the kite; move the free masses;
6. move the joints of the string and tails with the kite;
7. shorten the string and tails (fast projection); the string's pull on the kite is the
   projection's constraint impulse, so a taut line cannot stretch.

``state`` arrays are updated in place and the same object is returned. Parameters are frozen; the
packed arrays the compiled loop needs are built once per :class:`SimParams`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numba as nb
import numpy as np

from bench.baseline import kite, tether, wind
from physics import aero
from physics.shapes import KiteParams

STATUS_OK = 0
_STATUS_NAMES = {
    1: "kite position",
    2: "kite velocity",
    3: "kite attitude (quaternion)",
    4: "kite angular velocity",
    5: "string or tail node position",
    6: "string or tail node velocity",
}


class SimulationDiverged(FloatingPointError):
    """The state went non-finite; the message names the quantity, kite and time."""


@dataclass(frozen=True)
class LineParams:
    """The kite string (one per kite).

    length: m, rest length at the start (5–200). diameter: m. mass_per_length: kg/m.
    segments: number of segments (≥ 10; ≥ 50 recommended at 30 m to look smooth).
    cd: drag coefficient of the line's cross-flow (cylinder ≈ 1.0).
    min_length, max_length: m, reeling limits.
    axial_stiffness: EA, N per unit strain (eq. 5's ks = EA / segment length). 1500 N: a 1 mm
        braided polyester kite line stretches ~0.3 % at 5 N. ``math.inf`` makes it inextensible.
    axial_damping: N s per unit strain rate (eq. 5's kd = this / segment length). Braided line
        has internal friction but no published kd; 450 N s is chosen (tuning, not a measurement)
        so that the kite's bounce on the elastic line (≈ 5 Hz at 30 m) dies out: at 45 N s the
        kaku-dako bounced at ±1 m/s indefinitely, at 450 N s it holds still to 2 cm/s.
    """

    length: float = 30.0
    diameter: float = 1.0e-3
    mass_per_length: float = 0.6e-3
    segments: int = 100
    cd: float = 1.0
    min_length: float = 5.0
    max_length: float = 200.0
    axial_stiffness: float = 1500.0
    axial_damping: float = 450.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.length) and self.min_length <= self.length <= self.max_length):
            raise ValueError(
                f"line length must be within {self.min_length}..{self.max_length} m, "
                f"got {self.length}"
            )
        for name in ("diameter", "mass_per_length", "cd", "axial_stiffness", "axial_damping"):
            v = getattr(self, name)
            if not (v > 0 and (math.isfinite(v) or name == "axial_stiffness")):
                raise ValueError(f"line {name} must be > 0, got {v}")
        if not isinstance(self.segments, int) or not 10 <= self.segments <= 1000:
            raise ValueError(f"line segments must be an integer 10..1000, got {self.segments}")


@dataclass(frozen=True)
class SimParams:
    """Static parameters of a simulated sky.

    kites: the kites (each with its own string and tails). line: string description (shared).
    rho: kg/m³ air density. gravity: m/s². aero_model: high-α model name (physics.aero.MODELS).
    projection_iterations: Gauss–Newton steps of the fast projection per step.
    projection_tol: relative strain below which the projection stops.
    hand_height: m above the ground where the flyer holds the line.
    hand_spacing: m between flyers along +Y when there are several kites.
    ground_friction: 0–1, fraction of horizontal speed a mass on the ground loses per step
        (a crude stand-in for grass; non-physical knob).
    terrain: the ground (physics.terrain.Heightfield); None is flat ground at z = 0. It should
        be the same heightfield the wind flows over (``FluidWind.grid.terrain``).
    terrain_heading_deg: direction (deg from +X toward +Y) the terrain's own +x axis points in
        the world, about the z axis through the origin (a fluid wind's ``heading_deg``).
    """

    kites: tuple[KiteParams, ...]
    line: LineParams = field(default_factory=LineParams)
    rho: float = 1.225
    gravity: float = 9.81
    aero_model: str = "paper"
    projection_iterations: int = 6
    projection_tol: float = 1e-6
    hand_height: float = 1.2
    hand_spacing: float = 10.0
    ground_friction: float = 0.05
    terrain: Any = None
    terrain_heading_deg: float = 0.0

    def __post_init__(self) -> None:
        if not self.kites:
            raise ValueError("a sky needs at least one kite")
        for k in self.kites:
            if not k.mass > 0:
                raise ValueError(f"kite {k.name!r} mass must be > 0 kg, got {k.mass}")
        if not self.rho > 0:
            raise ValueError(f"air density must be > 0 kg/m³, got {self.rho}")
        aero.model_code(self.aero_model)

    @cached_property
    def packed(self) -> Packed:
        return _pack(self)

    def max_dt(self) -> float:
        """Stability bound on dt (s), see :func:`check_dt`."""
        return self.packed.dt_max


@dataclass(frozen=True)
class Packed:
    """Flat arrays of SimParams for the compiled loop (shapes: K kites, S strips, C chains)."""

    k_mass: np.ndarray  # (K,) kg
    k_inertia: np.ndarray  # (K, 3, 3) kg m², body
    k_inv_inertia: np.ndarray  # (K, 3, 3)
    k_bridle: np.ndarray  # (K, 3) m, body
    k_yaw_damping: np.ndarray  # (K,) N m s/rad
    k_bow: np.ndarray  # (K, 2): spar length m, E·I N m²
    s_rect: np.ndarray  # (S, 4) m, body
    s_plane: np.ndarray  # (S,) int
    s_kite: np.ndarray  # (S,) int
    c_start: np.ndarray  # (C,) int
    c_count: np.ndarray  # (C,) int, nodes
    c_kind: np.ndarray  # (C,) int
    c_kite: np.ndarray  # (C,) int
    c_attach: np.ndarray  # (C, 3) m, body frame attach point on the kite
    c_string: np.ndarray  # (K,) int, index of each kite's string chain
    n_cd: np.ndarray  # (M,)
    consts: np.ndarray  # (12,) see _pack
    ground_h: np.ndarray  # (gx, gy) m ground heights
    ground_meta: np.ndarray  # (6,) x0, y0, dx, dy m, cos and sin of the terrain's heading
    n_nodes: int
    max_segments: int
    dt_max: float


def _pack(p: SimParams) -> Packed:
    kites = p.kites
    s_rect, s_plane, s_kite = [], [], []
    for i, k in enumerate(kites):
        for s in k.pitch_strips:
            s_rect.append(s)
            s_plane.append(aero.PLANE_PITCH)
            s_kite.append(i)
        for s in k.roll_strips:
            s_rect.append(s)
            s_plane.append(aero.PLANE_ROLL)
            s_kite.append(i)
    c_start, c_count, c_kind, c_kite, c_attach, n_cd = [], [], [], [], [], []
    c_string = []
    m = 0
    for i, k in enumerate(kites):
        c_string.append(len(c_start))
        c_start.append(m)
        c_count.append(p.line.segments + 1)
        c_kind.append(tether.KIND_STRING)
        c_kite.append(i)
        c_attach.append(k.bridle)
        n_cd += [p.line.cd] * (p.line.segments + 1)
        m += p.line.segments + 1
        for t in k.tails:
            c_start.append(m)
            c_count.append(t.segments + 1)
            c_kind.append(tether.KIND_TAIL)
            c_kite.append(i)
            c_attach.append(np.array([t.attach[0], t.attach[1], 0.0]))
            n_cd += [t.cd] * (t.segments + 1)
            m += t.segments + 1
    consts = np.array(
        [
            p.rho,
            p.gravity,
            float(aero.model_code(p.aero_model)),
            float(p.projection_iterations),
            p.projection_tol,
            p.line.mass_per_length,
            p.line.diameter,
            p.line.min_length,
            p.line.max_length,
            p.ground_friction,
            0.0 if math.isinf(p.line.axial_stiffness) else 4.0 / p.line.axial_stiffness,
            0.0
            if math.isinf(p.line.axial_stiffness)
            else p.line.axial_damping / p.line.axial_stiffness,
        ]
    )
    # Stability bound, measured: in a 15 m/s wind (the GUI's maximum) dt = 5 ms already makes
    # every preset wobble by 1–2.4° of elevation from the explicit kite and tail integration alone,
    # while 2 ms flies as steadily as 1 ms (elevation std < 0.003°). The line itself is implicit.
    dt_max = 2e-3
    heading = math.radians(p.terrain_heading_deg)
    if p.terrain is None:
        ground_h = np.zeros((2, 2))
        ground_meta = np.array([-1.0, -1.0, 2.0, 2.0, 1.0, 0.0])
    else:
        ground_h = np.ascontiguousarray(p.terrain.heights, dtype=float)
        dx, dy = p.terrain.spacing
        ground_meta = np.array(
            [p.terrain.extent[0], p.terrain.extent[2], dx, dy, math.cos(heading), math.sin(heading)]
        )
    return Packed(
        k_mass=np.array([k.mass for k in kites]),
        k_inertia=np.array([k.inertia for k in kites]),
        k_inv_inertia=np.array([np.linalg.inv(k.inertia) for k in kites]),
        k_bridle=np.array([k.bridle for k in kites]),
        k_yaw_damping=np.array([k.yaw_damping for k in kites]),
        k_bow=np.array([[k.bow_span, min(k.bow_ei, 1e308)] for k in kites]),
        s_rect=np.array(s_rect, dtype=float).reshape(-1, 4),
        s_plane=np.array(s_plane, dtype=np.int64),
        s_kite=np.array(s_kite, dtype=np.int64),
        c_start=np.array(c_start, dtype=np.int64),
        c_count=np.array(c_count, dtype=np.int64),
        c_kind=np.array(c_kind, dtype=np.int64),
        c_kite=np.array(c_kite, dtype=np.int64),
        c_attach=np.array(c_attach, dtype=float).reshape(-1, 3),
        c_string=np.array(c_string, dtype=np.int64),
        n_cd=np.array(n_cd, dtype=float),
        consts=consts,
        ground_h=ground_h,
        ground_meta=ground_meta,
        n_nodes=m,
        max_segments=int(max(c_count)) - 1,
        dt_max=dt_max,
    )


@dataclass
class SimState:
    """Dynamic state (updated in place by :func:`step`). K kites, C chains, M nodes.

    t: (1,) s. kite_pos: (K, 3) m CG, world. kite_vel: (K, 3) m/s. kite_quat: (K, 4) (w, x, y, z)
    body→world. kite_omega: (K, 3) rad/s body. node_pos, node_vel: (M, 3) m, m/s.
    node_mass: (M,) kg. node_area: (M,) m² drag area. seg_rest: (C,) m segment rest length.
    line_length: (K,) m string rest length. hand: (K, 3) m hand position.
    Read-outs of the last step: tension: (K,) N string tension at the bridle; tension_peak: (K,) N
    its highest value during the last advance() call (a one-step snatch shows here);
    hand_force: (K, 3) N
    the string's pull on the hand (F_spring); chain_pull: (C, 3) N each chain's pull on its kite;
    aero_force: (K, 3) N lift + drag; lift: (K, 3) N; alpha: (K,) rad centreline angle of attack;
    airspeed: (K,) m/s; area_ratio: (K,) S/S₀; bow: (K,) m spar centre deflection;
    crashed: (K,) bool, the kite has touched the ground.
    """

    t: np.ndarray
    kite_pos: np.ndarray
    kite_vel: np.ndarray
    kite_quat: np.ndarray
    kite_omega: np.ndarray
    node_pos: np.ndarray
    node_vel: np.ndarray
    node_mass: np.ndarray
    node_area: np.ndarray
    seg_rest: np.ndarray
    line_length: np.ndarray
    hand: np.ndarray
    tension: np.ndarray
    tension_peak: np.ndarray
    hand_force: np.ndarray
    chain_pull: np.ndarray
    aero_force: np.ndarray
    lift: np.ndarray
    alpha: np.ndarray
    airspeed: np.ndarray
    area_ratio: np.ndarray
    bow: np.ndarray
    crashed: np.ndarray

    def copy(self) -> SimState:
        return SimState(**{k: v.copy() for k, v in self.__dict__.items()})

    @property
    def time(self) -> float:
        """s"""
        return float(self.t[0])


@dataclass
class Inputs:
    """What a player (mouse, gamepad, haptic device, script) gives one step or a block of steps.

    hand: (K, 3) m, hand position at the end of the call (reached linearly over its steps).
    reel_rate: (K,) m/s, > 0 lets line out. beta_f: (K,) force-feedback gain βF (0–2).
    """

    hand: np.ndarray
    reel_rate: np.ndarray
    beta_f: np.ndarray

    @staticmethod
    def hold(state: SimState, beta_f: float = 1.0) -> Inputs:
        k = state.hand.shape[0]
        return Inputs(state.hand.copy(), np.zeros(k), np.full(k, beta_f))


def feedback(state: SimState, inputs: Inputs) -> np.ndarray:
    """Force (K, 3) N to render on the player's device: βF · F_spring (paper §4.2)."""
    return inputs.beta_f[:, None] * state.hand_force


# ----------------------------------------------------------------------------- set-up


def _attitude(wind_dir_deg: float, pitch_deg: float) -> np.ndarray:
    a = math.radians(wind_dir_deg)
    rw = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1.0]])
    th = -math.radians(pitch_deg)  # pitch is about −x (docs/conventions.md)
    rx = np.array([[1, 0, 0], [0, math.cos(th), -math.sin(th)], [0, math.sin(th), math.cos(th)]])
    return kite.matrix_to_quat(rw @ kite.UPRIGHT @ rx)


def initial_state(
    params: SimParams,
    wind_dir_deg: float = 0.0,
    elevation_deg: float = 45.0,
    pitch_deg: float = 60.0,
) -> SimState:
    """Kites launched downwind of their flyers, at rest, on straight lines just short of taut.

    wind_dir_deg: direction the wind blows toward (the kites start downwind). elevation_deg: of the
    hand→kite direction. pitch_deg: attitude (90° − α in a level wind).
    """
    pk = params.packed
    k_n = len(params.kites)
    m = pk.n_nodes
    c_n = len(pk.c_start)
    d = wind.direction_vector(wind_dir_deg)
    side = np.array([-d[1], d[0], 0.0])
    el = math.radians(elevation_deg)
    q0 = _attitude(wind_dir_deg, pitch_deg)
    rot = kite.quat_to_matrix(q0)
    st = SimState(
        t=np.zeros(1),
        kite_pos=np.zeros((k_n, 3)),
        kite_vel=np.zeros((k_n, 3)),
        kite_quat=np.tile(q0, (k_n, 1)),
        kite_omega=np.zeros((k_n, 3)),
        node_pos=np.zeros((m, 3)),
        node_vel=np.zeros((m, 3)),
        node_mass=np.zeros(m),
        node_area=np.zeros(m),
        seg_rest=np.zeros(c_n),
        line_length=np.full(k_n, params.line.length),
        hand=np.zeros((k_n, 3)),
        tension=np.zeros(k_n),
        tension_peak=np.zeros(k_n),
        hand_force=np.zeros((k_n, 3)),
        chain_pull=np.zeros((c_n, 3)),
        aero_force=np.zeros((k_n, 3)),
        lift=np.zeros((k_n, 3)),
        alpha=np.zeros(k_n),
        airspeed=np.zeros(k_n),
        area_ratio=np.ones(k_n),
        bow=np.zeros(k_n),
        crashed=np.zeros(k_n, dtype=np.bool_),
    )
    line = params.line
    for i, kp in enumerate(params.kites):
        hand = side * params.hand_spacing * (i - (k_n - 1) / 2)
        hand[2] = ground_height(params, hand[0], hand[1]) + params.hand_height
        st.hand[i] = hand
        # Nearly taut: a slack start lets the kite run downwind and snatch the line tight.
        reach = 0.999 * line.length
        bridle = hand + reach * (math.cos(el) * d + math.sin(el) * np.array([0, 0, 1.0]))
        st.kite_pos[i] = bridle - rot @ kp.bridle
    for c in range(c_n):
        s0, cnt, ki = pk.c_start[c], pk.c_count[c], pk.c_kite[c]
        nseg = cnt - 1
        if pk.c_kind[c] == tether.KIND_STRING:
            st.seg_rest[c] = line.length / nseg
            a = st.hand[ki]
            b = st.kite_pos[ki] + rot @ pk.c_attach[c]
            st.node_pos[s0 : s0 + cnt] = a + np.linspace(0, 1, cnt)[:, None] * (b - a)
        else:
            tl = params.kites[ki].tails[_tail_index(pk, c)]
            st.seg_rest[c] = tl.length / nseg
            a = st.kite_pos[ki] + rot @ pk.c_attach[c]
            st.node_pos[s0 : s0 + cnt] = a + np.linspace(0, tl.length, cnt)[:, None] * (
                0.7 * d - 0.7 * np.array([0, 0, 1.0])
            )
            st.node_mass[s0 : s0 + cnt] = tl.mass_per_length * st.seg_rest[c]
            st.node_area[s0 : s0 + cnt] = tl.width * st.seg_rest[c]
            # End masses carry half a segment.
            st.node_mass[s0 + cnt - 1] *= 0.5
            st.node_area[s0 + cnt - 1] *= 0.5
    _update_string_masses(params, st)
    return st


def ground_height(params: SimParams, x: float, y: float) -> float:
    """Ground height (m) under the world point (x, y) m."""
    pk = params.packed
    return float(_ground(pk.ground_h, pk.ground_meta, x, y))


@nb.njit(cache=True)
def _ground(h, meta, x, y):
    """Bilinear ground height (m) at world (x, y) m; the ground continues level past the map's
    edge. The map lies in its own frame, turned by its heading about the world z axis."""
    nx, ny = h.shape
    xl = meta[4] * x + meta[5] * y
    yl = -meta[5] * x + meta[4] * y
    fx = min(max((xl - meta[0]) / meta[2], 0.0), nx - 1.0)
    fy = min(max((yl - meta[1]) / meta[3], 0.0), ny - 1.0)
    i = min(int(fx), nx - 2)
    j = min(int(fy), ny - 2)
    tx = fx - i
    ty = fy - j
    return (
        h[i, j] * (1 - tx) * (1 - ty)
        + h[i + 1, j] * tx * (1 - ty)
        + h[i, j + 1] * (1 - tx) * ty
        + h[i + 1, j + 1] * tx * ty
    )


def _tail_index(pk: Packed, c: int) -> int:
    return int(c - pk.c_string[pk.c_kite[c]] - 1)


def _update_string_masses(params: SimParams, st: SimState) -> None:
    pk = params.packed
    for ki in range(len(params.kites)):
        c = pk.c_string[ki]
        _string_masses(
            pk.c_start[c],
            pk.c_count[c],
            st.line_length[ki],
            params.line.mass_per_length,
            params.line.diameter,
            st.node_mass,
            st.node_area,
        )
        st.seg_rest[c] = st.line_length[ki] / (pk.c_count[c] - 1)


@nb.njit(cache=True)
def _string_masses(s0, cnt, length, mu, diam, node_mass, node_area):
    seg = length / (cnt - 1)
    for i in range(cnt):
        f = 0.5 if (i == 0 or i == cnt - 1) else 1.0
        node_mass[s0 + i] = f * mu * seg
        node_area[s0 + i] = f * diam * seg


def check_dt(params: SimParams, dt: float) -> None:
    """Refuse a dt (s) that is non-positive or beyond the stability bound, naming the bound."""
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a positive number of seconds, got {dt}")
    bound = params.packed.dt_max
    if dt > bound:
        raise ValueError(
            f"dt = {dt:g} s is beyond the stability bound of {bound:g} s for this kite and line "
            "(measured: beyond it the kite and tails wobble numerically in strong wind); "
            "use a smaller dt"
        )


# ----------------------------------------------------------------------------- the step


def step(
    params: SimParams, state: SimState, inputs: Inputs, dt: float, wind_model: wind.Wind
) -> SimState:
    """Advance by one step of ``dt`` s (updates ``state`` in place and returns it)."""
    return advance(params, state, inputs, dt, wind_model, 1)


def advance(
    params: SimParams,
    state: SimState,
    inputs: Inputs,
    dt: float,
    wind_model: wind.Wind,
    n_steps: int,
) -> SimState:
    """Advance by ``n_steps`` steps of ``dt`` s in one compiled call; the hand moves linearly from
    where it is to ``inputs.hand`` over the block. The wind field is taken once for the block
    (analytic winds are exact; a grid wind blends its two snapshots in time inside).

    Raises SimulationDiverged, naming the quantity, if the state goes non-finite (the state is then
    left as it was at the failing step).
    """
    check_dt(params, dt)
    _check_state(state)
    pk = params.packed
    f = wind_model.field()
    status = np.zeros(2, dtype=np.int64)
    _advance(
        int(n_steps),
        float(dt),
        pk.consts,
        pk.k_mass,
        pk.k_inv_inertia,
        pk.k_inertia,
        pk.k_bridle,
        pk.k_yaw_damping,
        pk.k_bow,
        pk.s_rect,
        pk.s_plane,
        pk.s_kite,
        pk.c_start,
        pk.c_count,
        pk.c_kind,
        pk.c_kite,
        pk.c_attach,
        pk.c_string,
        pk.n_cd,
        pk.ground_h,
        pk.ground_meta,
        aero.TABLE,
        aero.R_TABLE,
        *f,
        np.ascontiguousarray(inputs.hand, dtype=float),
        np.ascontiguousarray(inputs.reel_rate, dtype=float),
        state.t,
        state.kite_pos,
        state.kite_vel,
        state.kite_quat,
        state.kite_omega,
        state.node_pos,
        state.node_vel,
        state.node_mass,
        state.node_area,
        state.seg_rest,
        state.line_length,
        state.hand,
        state.tension,
        state.tension_peak,
        state.hand_force,
        state.chain_pull,
        state.aero_force,
        state.lift,
        state.alpha,
        state.airspeed,
        state.area_ratio,
        state.bow,
        state.crashed,
        status,
    )
    if status[0] != STATUS_OK:
        raise SimulationDiverged(
            f"{_STATUS_NAMES.get(int(status[0]), 'state')} of kite {int(status[1])} became "
            f"non-finite at t = {state.time:.4f} s"
        )
    return state


def _check_state(state: SimState) -> None:
    for name in ("kite_pos", "kite_vel", "kite_quat", "kite_omega", "node_pos", "node_vel", "hand"):
        bad = ~np.isfinite(getattr(state, name))
        if bad.any():
            row = int(np.argwhere(bad)[0][0])
            raise SimulationDiverged(
                f"state.{name} is non-finite (row {row}) at t = {state.time} s"
            )


@nb.njit(cache=True)
def _kite_loads(
    ki,
    dt,
    rho,
    g,
    model,
    k_mass,
    k_bow,
    k_yaw_damping,
    s_rect,
    s_plane,
    s_kite,
    table,
    r_table,
    strip_wind,
    kite_pos,
    kite_vel,
    kite_quat,
    kite_omega,
    tension,
    chain_pull,
    c_kite,
    c_kind,
    c_attach,
    force,
    moment,
    aero_force,
    lift_out,
    area_ratio,
    bow_out,
):
    """Phases 3–4 for kite ``ki``: lift and drag of its strips, gravity, tails, yaw damping.

    force: (3,) N world out; moment: (3,) N m body out (about the CG).
    """
    q = kite_quat[ki]
    d0, ratio = kite.bow(tension[ki], k_bow[ki, 0], k_bow[ki, 1])
    area_ratio[ki] = ratio
    bow_out[ki] = d0
    vb = np.empty(3)
    kite.rotate_inv(q, kite_vel[ki, 0], kite_vel[ki, 1], kite_vel[ki, 2], vb)
    w = kite_omega[ki]
    fb = np.zeros(3)  # body-frame aero force
    mb = np.zeros(3)
    u = np.empty(3)
    wb = np.empty(3)
    f = np.empty(3)
    p = np.empty(3)
    for s in range(s_rect.shape[0]):
        if s_kite[s] != ki:
            continue
        x0, y0, x1, y1 = s_rect[s, 0], s_rect[s, 1], s_rect[s, 2], s_rect[s, 3]
        kite.rotate_inv(q, strip_wind[s, 0], strip_wind[s, 1], strip_wind[s, 2], wb)
        # First pass at the centroid finds the working point; the second takes the flow there,
        # so that pitch and roll rates change the local angle of attack (aerodynamic damping).
        px, py = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
        for _ in range(2):
            u[0] = wb[0] - vb[0] - (w[1] * 0.0 - w[2] * py)
            u[1] = wb[1] - vb[1] - (w[2] * px - w[0] * 0.0)
            u[2] = wb[2] - vb[2] - (w[0] * py - w[1] * px)
            aero.strip_force(u, s_plane[s], x0, y0, x1, y1, ratio, rho, model, table, r_table, f, p)
            px, py = p[0], p[1]
        if s_plane[s] == aero.PLANE_PITCH:
            fb[1] += f[1]
            fb[2] += f[2]
            # r × F with r = (px, py, 0), F = (0, f1, f2): keep pitch (x) and yaw (z) parts.
            mb[0] += py * f[2]
            mb[2] += px * f[1]
        else:
            fb[0] += f[0]  # side force from the roll plane
            mb[1] += -px * f[2]  # roll moment
            mb[2] += -py * f[0]
    # Lift part (for display): the force component normal to the centreline flow.
    kite.rotate(q, fb[0], fb[1], fb[2], f)
    aero_force[ki, 0] = f[0]
    aero_force[ki, 1] = f[1]
    aero_force[ki, 2] = f[2]
    force[0] = f[0]
    force[1] = f[1]
    force[2] = f[2] - k_mass[ki] * g
    # Tails pull at their attachment points (tension taken before their shortening).
    for c in range(c_kite.shape[0]):
        if c_kite[c] != ki or c_kind[c] != tether.KIND_TAIL:
            continue
        force[0] += chain_pull[c, 0]
        force[1] += chain_pull[c, 1]
        force[2] += chain_pull[c, 2]
        kite.rotate_inv(q, chain_pull[c, 0], chain_pull[c, 1], chain_pull[c, 2], f)
        a = c_attach[c]
        mb[0] += a[1] * f[2] - a[2] * f[1]
        mb[1] += a[2] * f[0] - a[0] * f[2]
        mb[2] += a[0] * f[1] - a[1] * f[0]
    # Artificial yaw damping (paper §3.3): a flat plate has no aerodynamic yaw moment.
    mb[2] -= k_yaw_damping[ki] * w[2]
    moment[0] = mb[0]
    moment[1] = mb[1]
    moment[2] = mb[2]


@nb.njit(cache=True, nogil=True)  # the GUI and network threads run while it steps
def _advance(
    n_steps,
    dt,
    consts,
    k_mass,
    k_inv_inertia,
    k_inertia,
    k_bridle,
    k_yaw_damping,
    k_bow,
    s_rect,
    s_plane,
    s_kite,
    c_start,
    c_count,
    c_kind,
    c_kite,
    c_attach,
    c_string,
    n_cd,
    ground_h,
    ground_meta,
    table,
    r_table,
    w_profile,
    w_base,
    w_grid0,
    w_grid1,
    w_grid_meta,
    w_gust,
    w_gust_meta,
    w_pulse,
    hand_end,
    reel_rate,
    t_arr,
    kite_pos,
    kite_vel,
    kite_quat,
    kite_omega,
    node_pos,
    node_vel,
    node_mass,
    node_area,
    seg_rest,
    line_length,
    hand,
    tension,
    tension_peak,
    hand_force,
    chain_pull,
    aero_force,
    lift,
    alpha,
    airspeed,
    area_ratio,
    bow,
    crashed,
    status,
):
    # The wind arrives as separate arrays (a tuple argument costs ~25 µs of dispatch a call) and
    # travels inside as one value.
    wf = wind.WindField(
        w_profile, w_base, w_grid0, w_grid1, w_grid_meta, w_gust, w_gust_meta, w_pulse
    )
    rho, g = consts[0], consts[1]
    model = int(consts[2])
    iters = int(consts[3])
    tol = consts[4]
    mu, diam = consts[5], consts[6]
    len_min, len_max = consts[7], consts[8]
    friction = consts[9]
    # Compliance per metre of segment: α̃ = 4 l / (EA dt²) (see tether.project).
    compliance_per_m = consts[10] / (dt * dt)
    # XPBD damping γ = kd / (ks dt) = (damping / EA) / dt, the same for every segment.
    gamma = consts[11] / dt
    k_n = kite_pos.shape[0]
    m_n = node_pos.shape[0]
    c_n = c_start.shape[0]
    s_n = s_rect.shape[0]

    hand_start = hand.copy()
    node_wind = np.zeros((m_n, 3))
    node_f = np.zeros((m_n, 3))
    strip_pts = np.zeros((s_n, 3))
    strip_wind = np.zeros((s_n, 3))
    x_start = np.zeros((m_n, 3))
    inv_m = np.zeros(m_n)
    max_seg = 1
    for c in range(c_n):
        max_seg = max(max_seg, c_count[c] - 1)
    lam = np.zeros(max_seg)
    force = np.zeros(3)
    moment = np.zeros(3)
    hand_vel = np.zeros((k_n, 3))
    for ki in range(k_n):
        tension_peak[ki] = 0.0
        for a in range(3):
            hand_vel[ki, a] = (hand_end[ki, a] - hand_start[ki, a]) / (n_steps * dt)

    # The loop reads as the paper's procedure, one call a phase: keep it compact.
    # fmt: off
    for it in range(n_steps):
        t = t_arr[0]
        # 1. Move the end of the string by the input; reel.
        _move_hand(
            (it + 1.0) / n_steps, dt, hand_start, hand_end, hand_vel, hand, reel_rate,
            line_length, len_min, len_max, mu, diam, c_string, c_start, c_count, seg_rest,
            node_mass, node_area, node_pos, node_vel,
        )
        # The wind at every mass and at every strip's centre (each mass sees its own wind).
        _sample_wind(
            wf, t, node_pos, node_wind, s_rect, s_kite, kite_pos, kite_quat, strip_pts, strip_wind,
        )
        # 2. String and tail masses: gravity and drag.
        for c in range(c_n):
            tether.node_forces(
                node_pos, node_vel, node_wind, node_mass, node_area, n_cd, c_start[c],
                c_count[c], c_kind[c], rho, g, node_f,
            )
        # 3–5. Lift and drag; F = L + D + G + T_tail and M; translate and rotate each kite.
        for ki in range(k_n):
            _kite_loads(
                ki, dt, rho, g, model, k_mass, k_bow, k_yaw_damping, s_rect, s_plane, s_kite,
                table, r_table, strip_wind, kite_pos, kite_vel, kite_quat, kite_omega, tension,
                chain_pull, c_kite, c_kind, c_attach, force, moment, aero_force, lift,
                area_ratio, bow,
            )
            kite.integrate(
                ki, force, moment, k_mass, k_inertia, k_inv_inertia, kite_pos, kite_vel,
                kite_quat, kite_omega, dt,
            )
        tether.integrate_free(node_pos, node_vel, node_f, node_mass, x_start, inv_m, dt)
        # 6. Move the joints of the string and tails with the kite.
        _move_joints(c_kind, c_kite, c_start, c_count, c_attach, kite_pos, kite_quat, hand,
                     node_pos, inv_m)
        # 7. Shorten: T_string is the shortening's constraint force, applied to the kite.
        for c in range(c_n):
            if c_kind[c] == tether.KIND_STRING:
                _shorten_string(
                    c, dt, iters, tol, compliance_per_m * seg_rest[c], gamma, c_start, c_count,
                    c_kite, seg_rest, k_bridle, k_mass, k_inv_inertia, node_pos, inv_m, x_start,
                    lam, kite_pos, kite_vel, kite_quat, kite_omega, chain_pull, tension,
                    tension_peak, hand_force,
                )
            else:
                s0 = c_start[c]
                tether.project(node_pos, inv_m, s0, c_count[c], seg_rest[c], iters, tol, lam)
                tether.end_pull(node_pos, lam, s0, seg_rest[c], dt, chain_pull[c])
        tether.velocities_from_positions(node_pos, node_vel, x_start, dt)
        _ground_contact(
            ground_h, ground_meta, friction, hand_vel, c_string, c_start, node_pos, node_vel,
            kite_pos, kite_vel, kite_omega, crashed,
        )
        _readouts(wf, t, kite_pos, kite_vel, kite_quat, aero_force, airspeed, alpha, lift)
        code, which = _check_finite(kite_pos, kite_vel, kite_quat, kite_omega, node_pos, node_vel)
        if code != 0:
            status[0] = code
            status[1] = which
            return
        t_arr[0] = t + dt
    # fmt: on


@nb.njit(cache=True, inline="always")
def _seg_len(pos, a):
    return math.sqrt(
        (pos[a + 1, 0] - pos[a, 0]) ** 2
        + (pos[a + 1, 1] - pos[a, 1]) ** 2
        + (pos[a + 1, 2] - pos[a, 2]) ** 2
    )


@nb.njit(cache=True)
def _check_finite(kite_pos, kite_vel, kite_quat, kite_omega, node_pos, node_vel):
    """(status code, kite index) of the first non-finite quantity; (0, 0) when all are finite."""
    for ki in range(kite_pos.shape[0]):
        for a in range(3):
            if not math.isfinite(kite_pos[ki, a]):
                return 1, ki
            if not math.isfinite(kite_vel[ki, a]):
                return 2, ki
            if not math.isfinite(kite_omega[ki, a]):
                return 4, ki
        for a in range(4):
            if not math.isfinite(kite_quat[ki, a]):
                return 3, ki
    for n in range(node_pos.shape[0]):
        for a in range(3):
            if not math.isfinite(node_pos[n, a]):
                return 5, 0
            if not math.isfinite(node_vel[n, a]):
                return 6, 0
    return 0, 0


@nb.njit(cache=True)
def _move_hand(
    frac,
    dt,
    hand_start,
    hand_end,
    hand_vel,
    hand,
    reel_rate,
    line_length,
    len_min,
    len_max,
    mu,
    diam,
    c_string,
    c_start,
    c_count,
    seg_rest,
    node_mass,
    node_area,
    node_pos,
    node_vel,
):
    """Phase 1: the hand moves linearly over the block (``frac`` of the way this step) and holds
    the string's first node; a reel rate lengthens or shortens every segment alike."""
    for ki in range(hand.shape[0]):
        for a in range(3):
            hand[ki, a] = hand_start[ki, a] + (hand_end[ki, a] - hand_start[ki, a]) * frac
        c = c_string[ki]
        if reel_rate[ki] != 0.0:
            line_length[ki] = min(max(line_length[ki] + reel_rate[ki] * dt, len_min), len_max)
            _string_masses(c_start[c], c_count[c], line_length[ki], mu, diam, node_mass, node_area)
            seg_rest[c] = line_length[ki] / (c_count[c] - 1)
        n0 = c_start[c]
        for a in range(3):
            node_pos[n0, a] = hand[ki, a]
            node_vel[n0, a] = hand_vel[ki, a]


@nb.njit(cache=True)
def _sample_wind(
    wf, t, node_pos, node_wind, s_rect, s_kite, kite_pos, kite_quat, strip_pts, strip_wind
):
    """The wind (m/s) at every mass and at every strip's centre (world frame)."""
    wind.sample_field_into(wf, node_pos, t, node_wind)
    tmp = np.empty(3)
    for s in range(s_rect.shape[0]):
        ki = s_kite[s]
        kite.rotate(
            kite_quat[ki],
            0.5 * (s_rect[s, 0] + s_rect[s, 2]),
            0.5 * (s_rect[s, 1] + s_rect[s, 3]),
            0.0,
            tmp,
        )
        for a in range(3):
            strip_pts[s, a] = kite_pos[ki, a] + tmp[a]
    wind.sample_field_into(wf, strip_pts, t, strip_wind)


@nb.njit(cache=True)
def _move_joints(
    c_kind, c_kite, c_start, c_count, c_attach, kite_pos, kite_quat, hand, node_pos, inv_m
):
    """Phase 6: the string's top node is the bridle, a tail's first node its attachment point;
    the hand holds the string's first node. Joints are pinned (inverse mass 0) for now."""
    tmp = np.empty(3)
    for c in range(c_kind.shape[0]):
        ki = c_kite[c]
        n = c_start[c] + c_count[c] - 1 if c_kind[c] == tether.KIND_STRING else c_start[c]
        a3 = c_attach[c]
        kite.rotate(kite_quat[ki], a3[0], a3[1], a3[2], tmp)
        for a in range(3):
            node_pos[n, a] = kite_pos[ki, a] + tmp[a]
        inv_m[n] = 0.0
        if c_kind[c] == tether.KIND_STRING:
            n0 = c_start[c]
            inv_m[n0] = 0.0
            for a in range(3):
                node_pos[n0, a] = hand[ki, a]


@nb.njit(cache=True)
def _shorten_string(
    c,
    dt,
    iters,
    tol,
    compliance,
    gamma,
    c_start,
    c_count,
    c_kite,
    seg_rest,
    k_bridle,
    k_mass,
    k_inv_inertia,
    node_pos,
    inv_m,
    x_start,
    lam,
    kite_pos,
    kite_vel,
    kite_quat,
    kite_omega,
    chain_pull,
    tension,
    tension_peak,
    hand_force,
):
    """Phase 7 for a string: the fast projection moves the bridle with the kite's effective mass
    along the top segment, and the bridle's displacement is applied to the kite as an impulse
    (action and reaction in one solve). Tensions at both ends come from the multipliers."""
    s0 = c_start[c]
    cnt = c_count[c]
    ki = c_kite[c]
    top = s0 + cnt - 1
    dx = node_pos[top - 1, 0] - node_pos[top, 0]
    dy = node_pos[top - 1, 1] - node_pos[top, 1]
    dz = node_pos[top - 1, 2] - node_pos[top, 2]
    ln = math.sqrt(dx * dx + dy * dy + dz * dz)
    if ln > 1e-12:
        dx /= ln
        dy /= ln
        dz /= ln
    rb = k_bridle[ki]
    w_eff = kite.inverse_mass_at(kite_quat[ki], rb, dx, dy, dz, k_mass[ki], k_inv_inertia[ki])
    inv_m[top] = w_eff
    px0, py0, pz0 = node_pos[top, 0], node_pos[top, 1], node_pos[top, 2]
    tether.project(
        node_pos, inv_m, s0, cnt, seg_rest[c], iters, tol, lam, compliance, gamma, x_start
    )
    jx = (node_pos[top, 0] - px0) / (w_eff * dt)
    jy = (node_pos[top, 1] - py0) / (w_eff * dt)
    jz = (node_pos[top, 2] - pz0) / (w_eff * dt)
    kite.apply_impulse(
        ki,
        jx,
        jy,
        jz,
        rb,
        k_mass[ki],
        k_inv_inertia[ki],
        kite_pos,
        kite_vel,
        kite_quat,
        kite_omega,
        dt,
    )
    chain_pull[c, 0] = jx / dt
    chain_pull[c, 1] = jy / dt
    chain_pull[c, 2] = jz / dt
    e = _seg_len(node_pos, top - 1)
    tension[ki] = tether.segment_tension(float(lam[cnt - 2]), seg_rest[c], e, dt)
    tension_peak[ki] = max(tension_peak[ki], tension[ki])
    tether.end_pull(node_pos, lam, s0, seg_rest[c], dt, hand_force[ki])


@nb.njit(cache=True)
def _ground_contact(
    ground_h,
    ground_meta,
    friction,
    hand_vel,
    c_string,
    c_start,
    node_pos,
    node_vel,
    kite_pos,
    kite_vel,
    kite_omega,
    crashed,
):
    """Masses below the ground go back onto it; a kite whose CG comes within 0.3 m of the ground
    (its lowest point is within half its size) has touched down and is held there."""
    for n in range(node_pos.shape[0]):
        ground = _ground(ground_h, ground_meta, node_pos[n, 0], node_pos[n, 1])
        if node_pos[n, 2] < ground:
            node_pos[n, 2] = ground
            if node_vel[n, 2] < 0.0:
                node_vel[n, 2] = 0.0
            node_vel[n, 0] *= 1.0 - friction
            node_vel[n, 1] *= 1.0 - friction
    for ki in range(kite_pos.shape[0]):
        n0 = c_start[c_string[ki]]
        for a in range(3):
            node_vel[n0, a] = hand_vel[ki, a]
        ground = _ground(ground_h, ground_meta, kite_pos[ki, 0], kite_pos[ki, 1])
        if kite_pos[ki, 2] < ground + 0.3:
            crashed[ki] = True
            kite_pos[ki, 2] = ground + 0.3
            if kite_vel[ki, 2] < 0.0:
                kite_vel[ki, 2] = 0.0
            for a in range(3):
                kite_vel[ki, a] *= 1.0 - friction
                kite_omega[ki, a] *= 1.0 - friction


@nb.njit(cache=True)
def _readouts(wf, t, kite_pos, kite_vel, kite_quat, aero_force, airspeed, alpha, lift):
    """Airspeed, centreline angle of attack and lift (the aerodynamic force normal to the flow)
    at each kite's CG."""
    tmp = np.empty(3)
    ub = np.empty(3)
    for ki in range(kite_pos.shape[0]):
        wind.sample_field_point(wf, kite_pos[ki, 0], kite_pos[ki, 1], kite_pos[ki, 2], t, tmp)
        for a in range(3):
            tmp[a] -= kite_vel[ki, a]
        kite.rotate_inv(kite_quat[ki], tmp[0], tmp[1], tmp[2], ub)
        airspeed[ki] = math.sqrt(ub[0] ** 2 + ub[1] ** 2 + ub[2] ** 2)
        alpha[ki] = math.atan2(ub[2], -ub[1])
        u2 = tmp[0] ** 2 + tmp[1] ** 2 + tmp[2] ** 2
        fu = aero_force[ki, 0] * tmp[0] + aero_force[ki, 1] * tmp[1] + aero_force[ki, 2] * tmp[2]
        for a in range(3):
            lift[ki, a] = aero_force[ki, a] - (fu / u2 * tmp[a] if u2 > 1e-18 else 0.0)
