"""Set-up: the flyers' hands, and the kites launched downwind of them on straight lines
(:func:`initial_state`), and a launch's small tilt (:func:`tilt`)."""

from __future__ import annotations

import math

import numpy as np

from physics import kite, wind
from physics.sim import checks, ground, masses, table
from physics.sim.codes import END_HAND
from physics.sim.params import SimParams
from physics.sim.state import SimState


def attitude(wind_dir_deg: float, pitch_deg: float) -> np.ndarray:
    """The quaternion (4,) (w, x, y, z) of a kite facing the wind that blows toward
    ``wind_dir_deg`` (deg from +X toward +Y), pitched ``pitch_deg`` deg from upright about its −x
    axis (docs/conventions.md)."""
    a = math.radians(wind_dir_deg)
    rw = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1.0]])
    th = -math.radians(pitch_deg)  # pitch is about −x (docs/conventions.md)
    rx = np.array([[1, 0, 0], [0, math.cos(th), -math.sin(th)], [0, math.sin(th), math.cos(th)]])
    return kite.matrix_to_quat(rw @ kite.UPRIGHT @ rx)


def hand_positions(params: SimParams, wind_dir_deg: float = 0.0) -> np.ndarray:
    """Launch positions (K, 3) m of the flyers' hands (on the ground + hand_height)."""
    k_n = len(params.kites)
    d = wind.direction_vector(wind_dir_deg)
    side = np.array([-d[1], d[0], 0.0])
    out = np.zeros((k_n, 3))
    for i in range(k_n):
        if params.hands:
            out[i, :2] = params.hands[i]
        else:
            out[i] = side * params.hand_spacing * (i - (k_n - 1) / 2)
        out[i, 2] = ground.ground_height(params, out[i, 0], out[i, 1]) + params.hand_height
    return out


def initial_state(
    params: SimParams,
    wind_dir_deg: float = 0.0,
    elevation_deg: float = 45.0,
    pitch_deg: float = 60.0,
    seed: int = 0,
) -> SimState:
    """Kites launched downwind of their flyers, at rest, on straight lines just short of taut.

    wind_dir_deg: direction the wind blows toward (the kites start downwind). elevation_deg: of the
    hand→kite direction. pitch_deg: attitude (90° − α in a level wind). seed: draws the lines'
    weak spots (each segment's strength, LineParams.strength_cv).
    """
    pk = params.packed
    md = pk.model
    k_n = len(params.kites)
    m = pk.n_nodes
    c_n = len(md.c_start)
    d = wind.direction_vector(wind_dir_deg)
    el = math.radians(elevation_deg)
    q0 = attitude(wind_dir_deg, pitch_deg)
    rot = kite.quat_to_matrix(q0)
    # Every field at its initial value (physics.sim.table), then the launch's own values.
    arrays = table.allocate(k_n, c_n, m)
    arrays["kite_quat"][:] = q0
    arrays["line_length"][:] = [params.line_of(i).length for i in range(k_n)]
    arrays["hand"][:] = hand_positions(params, wind_dir_deg)
    st = SimState(**arrays)
    rng = np.random.default_rng(seed)
    for i, kp in enumerate(params.kites):
        length = params.line_of(i).length
        # Nearly taut: a slack start lets the kite run downwind and snatch the line tight.
        reach = 1.0 * length
        bridle = st.hand[i] + reach * (math.cos(el) * d + math.sin(el) * np.array([0, 0, 1.0]))
        st.kite_pos[i] = bridle - rot @ kp.bridle
    for c in range(c_n):
        s0, ki = int(md.c_start[c]), int(md.c_kite[c])
        if md.c_end0[c] == END_HAND:
            length = params.line_of(ki).length
            nseg = params.line_of(ki).segments_for(length)
            cnt = nseg + 1
            a = st.hand[ki]
            b = st.kite_pos[ki] + rot @ md.c_attach[c]
            st.node_pos[s0 : s0 + cnt] = a + np.linspace(0, 1, cnt)[:, None] * (b - a)
            st.seg_rest[s0 : s0 + cnt] = length / nseg
            ln = params.line_of(ki)
            # Weak spots: each segment's strength drawn about the line's (at least a fifth of it).
            st.seg_strength[s0 : s0 + md.c_cap[c]] = ln.strength * np.maximum(
                0.2, 1.0 + ln.strength_cv * rng.standard_normal(md.c_cap[c])
            )
        else:
            cnt = int(md.c_cap[c])
            seg = float(md.c_seg[c])
            a = st.kite_pos[ki] + rot @ md.c_attach[c]
            st.node_pos[s0 : s0 + cnt] = a + np.linspace(0, seg * (cnt - 1), cnt)[:, None] * (
                0.7 * d - 0.7 * np.array([0, 0, 1.0])
            )
            st.seg_rest[s0 : s0 + cnt] = seg
        st.chain_count[c] = cnt
        masses.chain_masses(pk.kernel, c, st.seg_rest, st.chain_count, st.node_mass, st.node_area)
    checks.invariants(pk.kernel, st.kernel(), 0)
    return st


#: deg: a hand launch is never perfectly square to the wind. The app tilts every fresh kite by
#: this much (:func:`tilt`), so a sky shows what the kite's modes say: a symmetric launch of a
#: symmetric kite would hold an unstable equilibrium forever (a tailless kaku-dako would fly).
HAND_LAUNCH_TILT_DEG = 1.0


def tilt(state: SimState, k: int, degrees: float) -> None:
    """Turn kite ``k`` about its centreline (body y) by ``degrees`` and about its normal (body
    z) by half of it, in place (the rotation composed on the body side of its quaternion)."""
    q = state.kite_quat[k]
    for axis, angle in ((1, degrees), (2, 0.5 * degrees)):
        h = 0.5 * math.radians(angle)
        w1, x1, y1, z1 = math.cos(h), 0.0, 0.0, 0.0
        if axis == 1:
            y1 = math.sin(h)
        else:
            z1 = math.sin(h)
        w0, x0, y0, z0 = (float(v) for v in q)
        q[:] = (
            w0 * w1 - x0 * x1 - y0 * y1 - z0 * z1,
            w0 * x1 + x0 * w1 + y0 * z1 - z0 * y1,
            w0 * y1 - x0 * z1 + y0 * w1 + z0 * x1,
            w0 * z1 + x0 * y1 - y0 * x1 + z0 * w1,
        )
    q /= np.linalg.norm(q)
