"""The static trim of a kite design, KiteModeler's (NASA Glenn) method on our strip model, and the
shape of its line at rest (physics.design.trim puts the figures together).

A kite at rest in a level, uniform wind of speed U (toward +X) at the angle of attack α, held at
its bridle point. For each α the pitch strips' lift and drag (:func:`physics.aero.strip_force`,
the spar's bow included), the weight at the CG and each tail's pull at its attachment (its drag
and weight: a tail at rest in uniform wind hangs straight) give the moment about the bridle M(α)
(N·m, about the body +x axis, positive when it raises α). α is swept from 0° to 90° in
KiteModeler's 0.125° steps; the trim is the first crossing where M falls through zero (dM/dα < 0:
a disturbance in α is pushed back), refined by root finding (:func:`static_trim`). The line then
pulls with the sum of everything else; its shape — a chain of the simulation's own masses under
weight and cross-flow drag, its segments stretched as the elastic line is — is marched from the
bridle down to the hand (:func:`line_shape`), which gives the kite's elevation and height.

Pure numerics: no clocks, threads or prints. Units SI (angles in radians inside, ``*_deg`` at the
edges). Frames and signs: docs/conventions.md; every reported figure: docs/design.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np
from scipy.optimize import brentq

from physics import aero, sim
from physics.sail import panels
from physics.sail import spars as sail_spars
from physics.shapes import KiteParams

#: KiteModeler's α sweep step (deg).
ALPHA_STEP_DEG = 0.125
#: End of the α sweep (deg). KiteModeler stops at 50°; our plate tables and r(α) reach 90°, and
#: a kite bridled far forward trims above 50°, so the sweep goes on to broadside.
ALPHA_MAX_DEG = 90.0
#: Most passes of (loads → pull → bow → loads) per α, stopping once the area ratio moves by
#: < BOW_TOL: the flown step's bow takes the last step's pull, so at rest it is this fixed point.
#: Each pass takes ~0.1 of the error off (the kaku-dako at 8 m/s: 8e-5 after three, 1e-12 after
#: twelve); a spar that breaks or reaches its bow limit is settled after one.
BOW_PASSES = 50
BOW_TOL = 1e-12


@dataclass(frozen=True)
class StaticLoads:
    """The loads on a kite held at rest at its bridle at one α (world: x downwind, z up).

    alpha: rad. aero: (3,) N the sail's lift + drag. tails: (3,) N the tails' pull (their drag
    and weight). weight: N, kite + tails (positive). moment: N·m about the bridle, body +x
    (raises α when > 0).
    area_ratio: S/S₀ of the bowed sail. spar_breaks: the line's pull bends the bowing spar past its
    strength (the sail then sags to the bow limit, as in the step).
    """

    alpha: float
    aero: np.ndarray
    tails: np.ndarray
    weight: float
    moment: float
    area_ratio: float
    spar_breaks: bool

    @property
    def line_pull(self) -> np.ndarray:
        """(3,) N: the pull the line must hold at the bridle (toward the hand)."""
        return -(self.aero + np.array([self.tails[0], self.tails[1], -self.weight]))


@dataclass(frozen=True)
class Air:
    """The sky a trim is taken in: air density rho kg/m³, gravity m/s², the high-α model name
    (physics.aero.MODELS), the hand's height above flat ground (m)."""

    rho: float = 1.225
    gravity: float = 9.81
    aero_model: str = "paper"
    hand_height: float = 1.2


# ----------------------------------------------------------------------------- statics


def rest_frame(alpha: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Body→world rotation (3, 3) of the symmetric kite at rest at α (rad) in wind toward +X, and
    the downwind and up unit vectors in the body frame (3,) each."""
    ca, sa = math.cos(alpha), math.sin(alpha)
    down_b = np.array([0.0, -ca, sa])
    up_b = np.array([0.0, sa, ca])
    rot = np.array([down_b, [1.0, 0.0, 0.0], up_b])  # rows: world X, Y, Z in the body frame
    return rot, down_b, up_b


def tail_loads(k: KiteParams, wind_speed: float, air: Air) -> list[tuple[np.ndarray, float, float]]:
    """Each tail's (attachment (3,) m body, drag N downwind, mass kg) at rest in the wind.

    A tail's masses all feel the same flow (its drag takes the whole relative flow, not only the
    cross-flow), so at rest it hangs straight along its pull. Its first mass sits on the kite and
    the step passes on only the pull of its first segment, the load of the masses beyond: the
    tail's length less half a segment.
    """
    out = []
    for t in k.tails:
        length = t.length * (1.0 - 0.5 / t.segments)
        drag = 0.5 * air.rho * t.cd * t.width * length * wind_speed**2
        out.append((np.array([t.attach[0], t.attach[1], 0.0]), drag, t.mass_per_length * length))
    return out


@nb.njit(cache=True, error_model="numpy")
def _loads_at(
    alpha, wind_speed, strips, planes, bridle, mass, attach, tail_drag, tail_weight, sp, air, out
):
    """The static loads at ``alpha`` (rad) in ``wind_speed`` m/s, compiled (the sweep calls it
    721 times a trim). strips: (S, 4) m body; planes: (S,) aero.PLANE_*; bridle: (3,) m body;
    mass: kg; attach: (T, 3) m body; tail_drag, tail_weight: (T,) N; sp: the kite's bowing spars
    (:class:`physics.sail.spars.Spars` of this one kite; none: a flat sail); air: (4,) ρ kg/m³,
    g m/s², the aero model code, BOW_PASSES. out (6,): the sail's force, world X, Y, Z (N); the
    moment about the bridle about body +x (N·m); the narrowest chord ratio l′/l of the bowed
    spars (the loads are those of the bow before the last pass's update, < BOW_TOL from it);
    1.0 if the pull breaks a bowing spar."""
    ca, sa = math.cos(alpha), math.sin(alpha)
    u = np.array([0.0, -ca * wind_speed, sa * wind_speed])  # the wind in the body frame
    still = np.zeros(3)
    f = np.empty(3)
    p = np.empty(3)
    ul = np.empty(3)
    acc = np.empty(6)
    rho, g, model = air[0], air[1], int(air[2])
    bowed = sp.stop[0] > sp.start[0]
    depth = np.zeros(sp.y.shape[0])
    chord = np.ones(sp.y.shape[0])
    ratio, breaks = 1.0, 0.0
    fx = fy = fz = moment = 0.0
    for _ in range(int(air[3])):
        last = ratio
        acc[:] = 0.0
        for s in range(strips.shape[0]):
            if bowed:
                panels.strip_loads(
                    sp, 0, depth, chord, u, still, planes[s], strips[s], rho, model,
                    aero.TABLE, aero.R_TABLE, f, p, ul, acc,
                )  # fmt: skip
                continue
            r = strips[s]
            aero.strip_force(
                u, planes[s], r[0], r[1], r[2], r[3], 1.0, rho, model, aero.TABLE,
                aero.R_TABLE, f, p,
            )  # fmt: skip
            if planes[s] == aero.PLANE_PITCH:
                acc[1] += f[1]
                acc[2] += f[2]
                acc[3] += p[1] * f[2]
            else:
                acc[0] += f[0]  # the step keeps only a roll strip's side force (no x-moment)
        fb0, fb1, fb2 = acc[0], acc[1], acc[2]
        # The x-moment about the bridle: about the CG less b × F (the step keeps a pitch
        # strip's y–z force and its x-moment).
        moment = acc[3] - (bridle[1] * fb2 - bridle[2] * fb1)
        # Body → world: world X is the body's downwind (0, −cos α, sin α), Z its up
        # (0, sin α, cos α), Y its x.
        fx = -ca * fb1 + sa * fb2
        fy = fb0
        fz = sa * fb1 + ca * fb2
        # Weight at the CG (the body origin, r − b = −b): F = −m g up.
        moment += -bridle[1] * (-mass * g * ca) + bridle[2] * (-mass * g * sa)
        px, pz = fx, fz - mass * g
        for t in range(attach.shape[0]):
            d, w = tail_drag[t], tail_weight[t]
            # The tail's pull in the body frame: d·downwind − w·up.
            ty = -ca * d - sa * w
            tz = sa * d - ca * w
            moment += (attach[t, 1] - bridle[1]) * tz + bridle[2] * ty
            px += d
            pz -= w
        pull = math.sqrt(px * px + fy * fy + pz * pz)
        ratio, breaks = 1.0, 0.0
        if bowed:
            stress, weakest = sail_spars.bend(sp, 0, pull, False, depth, chord)
            if stress > weakest:
                breaks = 1.0
                sail_spars.bend(sp, 0, pull, True, depth, chord)  # the broken spar's sag
            for b in range(sp.start[0], sp.stop[0]):
                ratio = min(ratio, chord[b])
        if abs(ratio - last) < BOW_TOL:
            break
    out[0], out[1], out[2], out[3], out[4], out[5] = fx, fy, fz, moment, ratio, breaks


@nb.njit(cache=True, error_model="numpy")
def _sweep(alphas, wind_speed, strips, planes, bridle, mass, attach, drag, weight, sp, air):
    """M(α) N·m and the sail's lift N at ``alphas`` (A,) rad, (A, 2): :func:`_loads_at`'s."""
    out = np.empty(6)
    m = np.empty((alphas.shape[0], 2))
    for i in range(alphas.shape[0]):
        _loads_at(
            alphas[i], wind_speed, strips, planes, bridle, mass, attach, drag, weight, sp, air, out
        )
        m[i, 0] = out[3]
        m[i, 1] = out[2]
    return m


_KernelArgs = tuple[
    np.ndarray, np.ndarray, np.ndarray, float, np.ndarray, np.ndarray, np.ndarray,
    sail_spars.Spars, np.ndarray,
]  # fmt: skip


def _kernel_args(k: KiteParams, wind_speed: float, air: Air) -> _KernelArgs:
    """:func:`_loads_at`'s arguments after α and the wind, for kite ``k`` in ``air``."""
    tails = tail_loads(k, wind_speed, air)
    strips = np.concatenate([k.pitch_strips, k.roll_strips]).reshape(-1, 4)
    planes = np.array(
        [aero.PLANE_PITCH] * len(k.pitch_strips) + [aero.PLANE_ROLL] * len(k.roll_strips),
        dtype=np.int64,
    )
    sp = sail_spars.pack([k])
    return (
        np.ascontiguousarray(strips, dtype=float),
        planes,
        np.asarray(k.bridle, dtype=float),
        float(k.mass),
        np.array([a for a, _, _ in tails], dtype=float).reshape(-1, 3),
        np.array([d for _, d, _ in tails], dtype=float),
        np.array([w * air.gravity for _, _, w in tails], dtype=float),
        sp,
        np.array([air.rho, air.gravity, float(aero.model_code(air.aero_model)), BOW_PASSES]),
    )


def static_loads(
    k: KiteParams, alpha: float, wind_speed: float, air: Air | None = None
) -> StaticLoads:
    """The loads on kite ``k`` held at its bridle, at rest at ``alpha`` (rad) in a level uniform
    wind of ``wind_speed`` m/s: pitch strips (and roll strips' side force, 0 in symmetric flow),
    weight, tails; the bow follows the pull it makes (BOW_PASSES)."""
    air = air or Air()
    args = _kernel_args(k, wind_speed, air)
    out = np.empty(6)
    _loads_at(float(alpha), float(wind_speed), *args, out)
    drag, weight = float(np.sum(args[5])), float(np.sum(args[6]))
    return StaticLoads(
        float(alpha),
        np.array([out[0], out[1], out[2]]),
        np.array([drag, 0.0, -weight]),
        k.mass * air.gravity + weight,
        float(out[3]),
        float(out[4]),
        bool(out[5] > 0.0),
    )


def moment_curve(
    k: KiteParams, wind_speed: float, air: Air | None = None, alphas_deg: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The moment about the bridle M(α) (N·m, (A,)) at ``alphas_deg`` (A,) (default: 0..90° in
    KiteModeler's 0.125° steps), in a level wind of ``wind_speed`` m/s."""
    a = np.arange(0.0, ALPHA_MAX_DEG + 1e-9, ALPHA_STEP_DEG) if alphas_deg is None else alphas_deg
    a = np.asarray(a, dtype=float)
    air = air or Air()
    return a, _sweep(np.radians(a), float(wind_speed), *_kernel_args(k, wind_speed, air))[:, 0]


@dataclass(frozen=True)
class StaticTrim:
    """Where the moment about the bridle balances (see :func:`static_trim`).

    alpha: rad (NaN when there is no crossing). stable: dM/dα < 0 there. dM_dalpha: N·m/rad.
    loads: the loads there (None without a crossing). crossings: every α (rad) where M changes
    sign in the sweep, in order. moment_at_ends: N·m, M at the sweep's first and last α.
    best_lift: N, the sail's largest lift over the sweep.
    """

    alpha: float
    stable: bool
    dM_dalpha: float
    loads: StaticLoads | None
    crossings: tuple[float, ...]
    moment_at_ends: tuple[float, float]
    best_lift: float = math.nan


def static_trim(k: KiteParams, wind_speed: float, air: Air | None = None) -> StaticTrim:
    """KiteModeler's trim on the strip model: sweep α over 0..ALPHA_MAX_DEG in ALPHA_STEP_DEG
    steps, take the first crossing where M(α) falls through zero (statically stable), refine it
    by Brent's method; without one, the first crossing at all (statically unstable)."""
    air = air or Air()
    a = np.radians(np.arange(0.0, ALPHA_MAX_DEG + 1e-9, ALPHA_STEP_DEG))
    curves = _sweep(a, float(wind_speed), *_kernel_args(k, wind_speed, air))
    m = curves[:, 0]
    best_lift = float(np.max(curves[:, 1]))
    down = [i for i in range(len(m) - 1) if m[i] > 0.0 >= m[i + 1]]
    up = [i for i in range(len(m) - 1) if m[i] < 0.0 <= m[i + 1]]
    crossings = tuple(float(a[i]) for i in sorted(down + up))
    ends = (float(m[0]), float(m[-1]))
    picks = down or up
    if not picks:
        return StaticTrim(math.nan, False, math.nan, None, crossings, ends, best_lift)
    i = picks[0]

    def moment(x: float) -> float:
        return static_loads(k, x, wind_speed, air).moment

    root = float(brentq(moment, float(a[i]), float(a[i + 1]), xtol=1e-10))  # type: ignore[arg-type]
    h = math.radians(0.01)
    slope = (moment(root + h) - moment(root - h)) / (2.0 * h)
    return StaticTrim(
        root,
        bool(slope < 0.0),
        float(slope),
        static_loads(k, root, wind_speed, air),
        crossings,
        ends,
        best_lift,
    )


# ----------------------------------------------------------------------------- the line at rest


@dataclass(frozen=True)
class LineShape:
    """The line at rest under a pull at its top (world frame, the hand at the origin).

    nodes: (N + 1, 3) m, node 0 the hand, node N the bridle. rest: m, each segment's rest
    length. tension: (N,) N, each segment's pull (segment j joins nodes j and j + 1).
    """

    nodes: np.ndarray
    rest: float
    tension: np.ndarray


def stretched_length(rest: float, tension: float, ea: float) -> float:
    """Length (m) of a segment of rest length ``rest`` m that the step's elastic chain holds at a
    pull ``tension`` N at rest: the XPBD spring's equilibrium |e|(|e|² − l²) = 2 l³ T / EA."""
    if not math.isfinite(ea) or tension <= 0.0:
        return rest
    e = rest * (1.0 + tension / ea)
    for _ in range(4):  # Newton on e³ − l² e − 2 l³ T / EA = 0, from the linear guess
        e -= (e**3 - rest * rest * e - 2.0 * rest**3 * tension / ea) / (3.0 * e * e - rest * rest)
    return e


def line_shape(
    pull: np.ndarray, line: sim.LineParams, wind_speed: float, air: Air | None = None
) -> LineShape:
    """The line's shape at rest when the kite needs ``pull`` (3,) N (toward the hand) at its top.

    The line is the step's chain: ``line.segments_for(length)`` segments, each node carrying half
    of each segment beside it, its weight and the drag of the flow normal to the chord of its two
    neighbours (tether.node_forces, DRAG_CROSS); the hand's and the bridle's nodes are held. Each
    segment is stretched as the step's elastic line holds a pull T at rest, |e|(|e|² − l²) =
    2 l³ T / EA (the XPBD spring's equilibrium). Marched from the bridle down, each free node's
    balance gives the pull of the segment below; the drag's direction depends on the shape, so the
    march is repeated until the nodes move by < 1e-10 m.
    """
    air = air or Air()
    n = line.segments_for(line.length)
    rest = line.length / n
    mass = line.mass_per_length * rest  # every free node carries two half segments
    area = line.diameter * rest
    wind_v = np.array([wind_speed, 0.0, 0.0])
    ea = line.axial_stiffness

    # x[j] relative to the bridle; first guess: straight along the pull.
    unit = np.asarray(pull, dtype=float) / max(float(np.linalg.norm(pull)), 1e-300)
    x = np.array([unit * rest * (n - j) for j in range(n + 1)])
    tension = np.zeros(n)
    for _ in range(200):
        new = np.zeros_like(x)
        g_vec = np.asarray(pull, dtype=float).copy()  # G_j, segment j's pull on its upper node
        for j in range(n - 1, -1, -1):
            t = float(np.linalg.norm(g_vec))
            tension[j] = t
            d = g_vec / t if t > 0 else unit
            new[j] = new[j + 1] + d * stretched_length(
                rest, t, ea
            )  # the pull points down the line, to the hand
            if j == 0:
                break
            # Node j's own load, with the tangent of its neighbours in the last iterate.
            tan = x[j + 1] - x[j - 1]
            tan = tan / max(float(np.linalg.norm(tan)), 1e-300)
            u_perp = wind_v - float(wind_v @ tan) * tan
            drag = 0.5 * air.rho * line.cd * area * float(np.linalg.norm(u_perp)) * u_perp
            load = drag + np.array([0.0, 0.0, -mass * air.gravity])
            g_vec = g_vec - load  # node j: −G_j + G_(j−1) + load = 0
        moved = float(np.max(np.abs(new - x)))
        x = new
        if moved < 1e-10:
            break
    return LineShape(x - x[0], rest, tension.copy())
