"""Static trim of a kite design and the linearised modes of its steady flight.

The static trim is KiteModeler's (NASA Glenn) method on our strip model: a kite at rest in a
level, uniform wind of speed U (toward +X) at the angle of attack α, held at its bridle point. For
each α the pitch strips' lift and drag (:func:`physics.aero.strip_force`, the spar's bow
included), the weight at the CG and each tail's pull at its attachment (its drag and weight: a
tail at rest in uniform wind hangs straight) give the moment about the bridle M(α) (N·m, about
the body +x axis, positive when it raises α). α is swept from 0° to 90° in KiteModeler's 0.125°
steps; the trim is the first crossing where M falls through zero (dM/dα < 0: a disturbance in α
is pushed back), refined by root finding. The line then pulls with the sum of everything else;
its shape — a chain of the simulation's own masses under weight and cross-flow drag, its
segments stretched as the elastic line is — is marched from the bridle down to the hand, which
gives the kite's elevation and height.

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
choices (:func:`linear_sky`): a converged projection and taut tails. The eigenvalues μ of J give
λ = ln μ / dt (1/s); each eigenvector is named
by what moves most in it, in angles (rad) so that the parts compare: the kite's pitch relative to
its line ("pitch"), its roll and yaw relative to its line ("roll/yaw"), the swing of the straight
line about the hand ("line pendulum"), or the line's and tails' own bending ("other").

Pure numerics: no clocks, threads or prints. Units SI (angles in radians inside, ``*_deg`` at the
edges). Frames and signs: docs/conventions.md; every reported figure: docs/design.md.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numba as nb
import numpy as np
import scipy.linalg
from scipy.optimize import brentq

from physics import aero, kite, sim, wind
from physics.sail import panels
from physics.sail import spars as sail_spars
from physics.shapes import KiteParams
from physics.sim import table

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
#: line flickers from step to step (below): from 50 steps Newton did not converge at 15 m/s.
SETTLE_STEPS = 1
#: An eigenvalue μ within this angle (rad) of the negative real axis flips from one step to the
#: next (a frequency near the step's Nyquist frequency 1/(2 dt)): a mode of the integrator, not of
#: the kite's flight. The step's line has one that grows above ~9 m/s (its masses' velocities
#: flicker by 0.1 m/s at 10 m/s, 1.6 m/s at 15 m/s in flight); it is noted, not listed.
FLIP_ANGLE = 0.1 * math.pi
#: Jacobians are taken up to this many state variables (a 90 m line: 2300; its eigenvalues take
#: ~10 s); a longer line gets the static trim and a note.
MAX_STATE = 2400
#: |μ| below this is a state the step overwrites rather than evolves (the hand's node, the
#: velocity of a node pinned to the kite): not a mode.
STRUCTURAL_MU = 1e-6
#: Modes reported per named class (pitch, roll/yaw, line pendulum), least damped first; every
#: unstable mode is reported whatever its class, and the least damped "other" mode.
MODES_PER_CLASS = 2
MODE_NAMES = ("pitch", "roll/yaw", "line pendulum", "other")
#: A mode is "other" when the line's or tails' bending is more than this many times any of the
#: kite's parts: the kite barely takes part (a line's own wave, a tail's own swing).
OTHER_FACTOR = 10.0


# ----------------------------------------------------------------------------- results


@dataclass(frozen=True)
class Mode:
    """One linearised mode of the steady flight (a complex pair counted once).

    name: "pitch", "roll/yaw", "line pendulum" or "other" (the line's and tails' own bending).
    eigenvalue: 1/s, λ = ln μ / dt of the step's Jacobian (the one with Im λ ≥ 0 of a pair).
    frequency_hz: |Im λ| / 2π (0 for a real mode). damping_ratio: −Re λ / |λ| (1 for a real
    decaying mode, < 0 when it grows). time_to_half_or_double_s: ln 2 / |Re λ|, the time its
    amplitude takes to halve (stable) or double (unstable). stable: Re λ < 0.
    share: the part of the eigenvector's motion (in angles) that its name stands for, 0..1.
    """

    name: str
    eigenvalue: complex
    frequency_hz: float
    damping_ratio: float
    time_to_half_or_double_s: float
    stable: bool
    share: float


@dataclass(frozen=True)
class Trim:
    """A design's static trim in a level wind and the modes of its steady flight.

    wind_speed: m/s. alpha_deg: trim angle of attack of the centreline (deg; NaN without one).
    stable: the trim is statically stable in pitch (dM/dα < 0). dM_dalpha: N·m/rad, the slope of
    the moment about the bridle at the trim. lift_N: the sail's aerodynamic lift (vertical).
    drag_N: the horizontal drag the line holds, the sail's plus the tails'. tail_drag_N: the
    tails' part of it. weight_N: kite and tails (the line's own weight is carried by the line
    and shows in elevation and tension). line_angle_deg: the line's angle above the horizontal
    at the bridle, atan2(L − W, D). elevation_deg: of the hand→kite (CG) chord above the
    horizontal, after the line's sag. tension_N: at the bridle. hand_tension_N: at the hand.
    height_m: the kite's CG above the ground. area_ratio: S/S₀ of the bowed sail.
    can_fly: a steady flight exists (see ``reason`` otherwise). reason: "" or why not
    ("cannot fly: …"). notes: warnings that do not stop it flying (a spar that breaks, tails on
    the ground, a mode that grows).
    steady_alpha_deg, steady_elevation_deg: α and elevation of the full step's fixed point (NaN
    when the modes were not computed). modes: least damped modes per class (:class:`Mode`).
    linearisation: the step's fixed point and Jacobian the modes come from (None without them),
    for a caller that wants the eigenvectors or to fly from the steady state.
    """

    wind_speed: float
    alpha_deg: float
    stable: bool
    dM_dalpha: float
    lift_N: float
    drag_N: float
    tail_drag_N: float
    weight_N: float
    line_angle_deg: float
    elevation_deg: float
    tension_N: float
    hand_tension_N: float
    height_m: float
    area_ratio: float
    can_fly: bool
    reason: str
    notes: tuple[str, ...] = ()
    steady_alpha_deg: float = math.nan
    steady_elevation_deg: float = math.nan
    modes: tuple[Mode, ...] = ()
    linearisation: Linearisation | None = field(default=None, repr=False, compare=False)

    @property
    def dynamically_stable(self) -> bool:
        """Every reported mode decays (False when none were computed)."""
        return bool(self.modes) and all(m.stable for m in self.modes)

    def as_dict(self) -> dict[str, object]:
        """Plain numbers and strings (eigenvalues as [re, im]), for JSON; ``dynamically_stable`` is
        None when no modes were computed."""
        out: dict[str, object] = {
            k: getattr(self, k)
            for k in self.__dataclass_fields__
            if k not in ("modes", "notes", "linearisation")
        }
        out["notes"] = list(self.notes)
        # No modes computed (with_modes off, or too many states): not known, rather than False.
        out["dynamically_stable"] = self.dynamically_stable if self.modes else None
        out["modes"] = [
            {
                "name": m.name,
                "eigenvalue": [m.eigenvalue.real, m.eigenvalue.imag],
                "frequency_hz": m.frequency_hz,
                "damping_ratio": m.damping_ratio,
                "time_to_half_or_double_s": m.time_to_half_or_double_s,
                "stable": m.stable,
                "share": m.share,
            }
            for m in self.modes
        ]
        return out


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


def _frame(alpha: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Body→world rotation (3, 3) of the symmetric kite at rest at α (rad) in wind toward +X, and
    the downwind and up unit vectors in the body frame (3,) each."""
    ca, sa = math.cos(alpha), math.sin(alpha)
    down_b = np.array([0.0, -ca, sa])
    up_b = np.array([0.0, sa, ca])
    rot = np.array([down_b, [1.0, 0.0, 0.0], up_b])  # rows: world X, Y, Z in the body frame
    return rot, down_b, up_b


def _tail_loads(
    k: KiteParams, wind_speed: float, air: Air
) -> list[tuple[np.ndarray, float, float]]:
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
    tails = _tail_loads(k, wind_speed, air)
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


@dataclass(frozen=True)
class LineShape:
    """The line at rest under a pull at its top (world frame, the hand at the origin).

    nodes: (N + 1, 3) m, node 0 the hand, node N the bridle. rest: m, each segment's rest
    length. tension: (N,) N, each segment's pull (segment j joins nodes j and j + 1).
    """

    nodes: np.ndarray
    rest: float
    tension: np.ndarray


def _stretched(rest: float, tension: float, ea: float) -> float:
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
            new[j] = new[j + 1] + d * _stretched(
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


# ----------------------------------------------------------------------------- the steady flight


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
        zip(k.tails, _tail_loads(k, wind_speed, air), strict=True), start=1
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
    rot, _, _ = _frame(st.alpha)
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
        zip(k.tails, _tail_loads(k, wind_speed, air), strict=True), start=1
    ):
        pull = np.array([drag, 0.0, -w * air.gravity])
        size = float(np.linalg.norm(pull))
        # Segment j holds the masses beyond it: n − j − ½ of the n − ½ segments' load.
        n = t.segments
        ea = 4.0 / md.c_compliance[c] if md.c_compliance[c] > 0.0 else math.inf
        seg = [_stretched(t.length / n, size * (n - j - 0.5) / (n - 0.5), ea) for j in range(n)]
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


# ----------------------------------------------------------------------------- modes


def _mode_amplitudes(lin: Linearisation, v: np.ndarray) -> np.ndarray:
    """What moves in the eigenvector ``v`` (n,) complex, as angles (rad) that compare:
    (pitch, roll/yaw, line pendulum, line and tails' bending).

    The line pendulum is the swing of the hand→bridle chord, |δê| (its direction's change); the
    kite's pitch and its roll and yaw are its attitude change less that swing (a kite swinging on
    its line turns with it); the bending is the largest change of direction of any segment of
    the line (beyond the straight swing) or of a tail.
    """
    lay = lin.layout
    st = lin.state
    rot = kite.quat_to_matrix(st.kite_quat[0])
    b = np.asarray(lin.params.kites[0].bridle, dtype=float)
    hand = st.hand[0]
    chord = st.kite_pos[0] + rot @ b - hand
    length = float(np.linalg.norm(chord))
    e = chord / length
    d_att = v[6:9]
    d_bridle = v[0:3] + rot @ np.cross(d_att, b)
    d_e = (d_bridle - (d_bridle @ e) * e) / length  # complex (3,)
    swing_b = rot.T @ np.cross(e, d_e)  # the chord's rotation, body frame
    rel = d_att - swing_b
    pitch = abs(rel[0])
    roll_yaw = math.sqrt(abs(rel[1]) ** 2 + abs(rel[2]) ** 2)
    swing = float(np.linalg.norm(d_e))
    nodes = v[lay.node0 : lay.vel0].reshape(-1, 3)
    bend = 0.0
    offset = 0
    for c in sim.chains(lin.params, st):
        pos = st.node_pos[c.start : c.start + c.count]
        d = nodes[offset : offset + c.count]
        offset += c.count
        if c.kind == 0:  # the line: its bending beyond the straight swing about the hand
            d = d - (np.linalg.norm(pos - hand, axis=1) / length)[:, None] * d_bridle[None, :]
        seg = np.linalg.norm(np.diff(pos, axis=0), axis=1)
        turn = np.linalg.norm(np.diff(d, axis=0), axis=1) / np.maximum(seg, 1e-12)
        bend = max(bend, float(np.max(turn)) if len(turn) else 0.0)
    return np.array([pitch, roll_yaw, swing, bend])


def modes(lin: Linearisation, per_class: int = MODES_PER_CLASS) -> tuple[Mode, ...]:
    """The modes of the steady flight from the Jacobian's eigenvalues μ (λ = ln μ / dt).

    Each eigenvector is named by :func:`_mode_amplitudes`: the largest of the kite's pitch, roll/
    yaw and line-pendulum parts, or "other" when the line's or tails' bending is more than
    OTHER_FACTOR times all of them (the kite barely takes part). Reported: the ``per_class``
    least damped modes of each named class and every one of them that grows, and the least
    damped (or fastest growing) "other"; classes in MODE_NAMES order, least damped first. A
    complex pair is one mode (Im λ > 0); an eigenvalue that flips from step to step
    (:func:`flips`) is the integrator's and is not listed.
    """
    mu, vecs = lin.eigen
    found: list[Mode] = []
    for i in range(len(mu)):
        m = complex(mu[i])
        if abs(m) < STRUCTURAL_MU or m.imag < 0.0 or abs(np.angle(m)) > math.pi - FLIP_ANGLE:
            continue  # a state the step overwrites, the other member of a pair, or a flip
        lam = complex(np.log(m)) / lin.dt
        amp = _mode_amplitudes(lin, vecs[:, i])
        j = int(np.argmax(amp[:3]))
        if amp[3] > OTHER_FACTOR * amp[j]:
            j = 3
        total = float(amp.sum())
        rate = abs(lam.real)
        found.append(
            Mode(
                name=MODE_NAMES[j],
                eigenvalue=lam,
                frequency_hz=abs(lam.imag) / (2.0 * math.pi),
                damping_ratio=-lam.real / abs(lam) if abs(lam) > 0 else 0.0,
                time_to_half_or_double_s=math.log(2.0) / rate if rate > 0 else math.inf,
                stable=lam.real < 0.0,
                share=float(amp[j] / total) if total > 0 else 0.0,
            )
        )
    out: list[Mode] = []
    for name in MODE_NAMES:
        group = sorted((m for m in found if m.name == name), key=lambda m: -m.eigenvalue.real)
        if name == "other":
            out += group[:1]  # the line's own waves: the least damped (or fastest growing) one
        else:
            out += [m for i, m in enumerate(group) if i < per_class or not m.stable]
    return tuple(out)


def flips(lin: Linearisation) -> tuple[complex, ...]:
    """The Jacobian's eigenvalues μ that flip from step to step (within FLIP_ANGLE of the
    negative real axis) and grow (|μ| > 1): the integrator's, not the flight's; largest first."""
    mu, _ = lin.eigen
    bad = [complex(m) for m in mu if abs(np.angle(m)) > math.pi - FLIP_ANGLE and abs(m) > 1.0]
    return tuple(sorted(bad, key=lambda m: -abs(m)))


def steady_angles(lin: Linearisation) -> tuple[float, float]:
    """α (deg, the centreline's, as the step reads it at the CG) and elevation (deg, hand→CG)
    of the linearisation's fixed point."""
    st = lin.state
    u = kite.quat_to_matrix(st.kite_quat[0]).T @ np.array([lin.wind.speed, 0.0, 0.0])
    rel = st.kite_pos[0] - st.hand[0]
    return (
        math.degrees(math.atan2(u[2], -u[1])),
        math.degrees(math.atan2(rel[2], math.hypot(rel[0], rel[1]))),
    )


# ----------------------------------------------------------------------------- the trim


def _dynamics(lin: Linearisation) -> tuple[dict[str, object], list[str]]:
    """The Trim fields and notes of a linearisation: its modes, its fixed point's angles."""
    found = modes(lin)
    a_deg, e_deg = steady_angles(lin)
    fields: dict[str, object] = {
        "modes": found,
        "steady_alpha_deg": a_deg,
        "steady_elevation_deg": e_deg,
        "linearisation": lin,
    }
    notes = []
    if not lin.converged:
        notes.append(
            f"the full step's steady state was found only to {lin.residual:.2g} × its "
            "tolerance: the modes are those of the nearest state"
        )
    for name in MODE_NAMES:
        growing = [m for m in found if m.name == name and not m.stable]
        if growing:
            m = max(growing, key=lambda m: m.eigenvalue.real)
            more = f" (and {len(growing) - 1} more)" if len(growing) > 1 else ""
            notes.append(
                f"a {name} mode grows ({m.frequency_hz:.2f} Hz, doubling in "
                f"{m.time_to_half_or_double_s:.2g} s){more}: the flight does not stay at the "
                "trim, it wobbles away from it (to a limit cycle or a tumble)"
            )
    flip = flips(lin)
    if flip:
        rate = math.log(abs(flip[0])) / lin.dt
        notes.append(
            f"the step's line flickers from one step to the next, growing at {rate:.3g} 1/s: a "
            "mode of the integrator, not of the kite's flight (not listed)"
        )
    return fields, notes


def _lift_off_wind(k: KiteParams, wind_speed: float, air: Air) -> float:
    """m/s: about the least wind whose trim lift carries the kite and its tails (NaN without a
    trim). Lift grows as U² while the weight stays, and the trim α moves little with U, so
    U ← U·√(W/L) converges in a few trims."""
    u = wind_speed
    for _ in range(4):
        st = static_trim(k, u, air)
        if st.loads is None or st.loads.aero[2] <= 0.0:
            return math.nan
        u_new = u * math.sqrt(st.loads.weight / st.loads.aero[2])
        if abs(u_new - u) < 0.01:
            return u_new
        u = u_new
    return u


def trim(
    k: KiteParams,
    wind_speed: float,
    line: sim.LineParams | None = None,
    air: Air | None = None,
    with_modes: bool = True,
) -> Trim:
    """The static trim of kite ``k`` in a level uniform wind of ``wind_speed`` m/s on ``line``
    (default: sim.LineParams(), 30 m) and, when it can fly and ``with_modes``, the modes of its
    steady flight (:func:`linearise`, :func:`modes`; about a second more).

    A design that cannot fly is a result (``can_fly`` False, ``reason`` "cannot fly: …"): no wind,
    no balance of the moment about the bridle, a statically unstable balance, lift below the
    weight at the trim, or a line that its own weight and drag bring to the ground. Raises
    ValueError only for a wind speed that is not a finite number ≥ 0.
    """
    if not (math.isfinite(wind_speed) and wind_speed >= 0.0):
        raise ValueError(f"wind speed must be finite and >= 0 m/s, got {wind_speed}")
    line = line or sim.LineParams()
    air = air or Air()
    tail_weight = sum(t.mass_per_length * t.length * (1.0 - 0.5 / t.segments) for t in k.tails)
    weight = (k.mass + tail_weight) * air.gravity
    nan = math.nan
    empty = {
        "wind_speed": wind_speed,
        "alpha_deg": nan,
        "stable": False,
        "dM_dalpha": nan,
        "lift_N": 0.0,
        "drag_N": 0.0,
        "tail_drag_N": 0.0,
        "weight_N": weight,
        "line_angle_deg": nan,
        "elevation_deg": nan,
        "tension_N": 0.0,
        "hand_tension_N": 0.0,
        "height_m": nan,
        "area_ratio": 1.0,
        "can_fly": False,
    }
    if wind_speed == 0.0 or air.rho <= 0.0:
        return Trim(**empty, reason="cannot fly: there is no wind (or no air) to lift it")
    st = static_trim(k, wind_speed, air)
    if st.loads is None and st.best_lift <= weight:
        # KiteModeler's "no lift" without a trim: no α lifts it, the weight hangs it past 90°.
        need = wind_speed * math.sqrt(weight / max(st.best_lift, 1e-300))
        return Trim(
            **empty,
            reason=(
                f"cannot fly: too heavy for this wind: its best lift at any α, "
                f"{st.best_lift:.3g} N, is below its weight W = {weight:.3g} N (kite and tails) "
                f"and no α balances the moment about the bridle; it needs more than "
                f"{need:.1f} m/s"
            ),
        )
    if st.loads is None:
        m0, m1 = st.moment_at_ends
        if m0 < 0.0 and m1 < 0.0:
            why = (
                f"the moment about the bridle lowers α at every α from 0° to {ALPHA_MAX_DEG:g}° "
                f"(M = {m0:.3g} N·m at 0°): the wind pushes the kite flat and it dives; a bridle "
                "point further down (toward the tail) balances it"
            )
        else:
            why = (
                f"the moment about the bridle raises α at every α from 0° to {ALPHA_MAX_DEG:g}° "
                f"(M = {m1:.3g} N·m at {ALPHA_MAX_DEG:g}°): the wind turns the kite broadside and "
                "over; a bridle point further up (toward the nose) balances it"
            )
        return Trim(**empty, reason=f"cannot fly: no trim: {why}")
    loads = st.loads
    lift = float(loads.aero[2])
    drag = float(loads.aero[0] + loads.tails[0])
    pull = loads.line_pull
    figures = {
        **empty,
        "alpha_deg": math.degrees(st.alpha),
        "stable": st.stable,
        "dM_dalpha": st.dM_dalpha,
        "lift_N": lift,
        "drag_N": drag,
        "tail_drag_N": float(loads.tails[0]),
        "weight_N": loads.weight,
        "line_angle_deg": math.degrees(math.atan2(lift - loads.weight, drag)),
        "tension_N": float(np.linalg.norm(pull)),
        "area_ratio": loads.area_ratio,
    }
    if not st.stable:
        return Trim(
            **figures,
            reason=(
                f"cannot fly: the moment about the bridle balances only at α = "
                f"{math.degrees(st.alpha):.1f}°, where it is statically unstable (dM/dα = "
                f"{st.dM_dalpha:+.3g} N·m/rad > 0): the kite turns away from it"
            ),
        )
    if lift <= loads.weight:
        need = _lift_off_wind(k, wind_speed, air)
        more = f"; it needs about {need:.1f} m/s" if math.isfinite(need) else ""
        return Trim(
            **figures,
            reason=(
                f"cannot fly: too heavy for this wind: at its trim α = "
                f"{math.degrees(st.alpha):.1f}° the lift L = {lift:.3g} N is below the weight "
                f"W = {loads.weight:.3g} N (kite and tails; KiteModeler's 'no lift'){more}"
            ),
        )
    shape = line_shape(pull, line, wind_speed, air)
    rot, _, _ = _frame(st.alpha)
    cg = shape.nodes[-1] - rot @ np.asarray(k.bridle, dtype=float)  # from the hand
    low = float(np.min(shape.nodes[1:, 2])) + air.hand_height
    figures.update(
        elevation_deg=math.degrees(math.atan2(cg[2], math.hypot(cg[0], cg[1]))),
        height_m=air.hand_height + float(cg[2]),
        hand_tension_N=float(shape.tension[0]),
    )
    if low <= 0.0:
        return Trim(
            **figures,
            reason=(
                f"cannot fly: the line's own weight and drag bring it down to the ground "
                f"({low:.2f} m at its lowest): the kite's pull {figures['tension_N']:.3g} N at "
                f"{figures['line_angle_deg']:.0f}° above the horizontal cannot hold up "
                f"{line.length:g} m of it"
            ),
        )
    notes: list[str] = []
    if loads.spar_breaks:
        notes.append(
            f"the line's pull ({figures['tension_N']:.3g} N) bends the bowing spar past its "
            f"strength ({k.bow_strength / 1e6:.0f} MPa): it breaks and the sail sags to the bow "
            "limit (the trim is the broken kite's)"
        )
    for t in k.tails:
        pull_t = np.array(
            [0.5 * air.rho * t.cd * t.width * wind_speed**2, -t.mass_per_length * air.gravity]
        )
        drop = t.length * -pull_t[1] / float(np.linalg.norm(pull_t))
        if figures["height_m"] - drop <= 0.0:
            notes.append("a tail reaches the ground (the trim takes it hanging free)")
            break
    fields: dict[str, object] = {}
    if with_modes:
        try:
            lin = linearise(k, wind_speed, line, air, st)
        except (ValueError, FloatingPointError) as e:  # a result, never a crash (see linearise)
            notes.append(f"no modes: {e}")
        else:
            fields, more = _dynamics(lin)
            notes += more
    figures["can_fly"] = True
    return Trim(**figures, reason="", notes=tuple(notes), **fields)  # type: ignore[arg-type]
