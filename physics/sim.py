"""One simulation step, as the paper's procedure (§3.5), vectorised over kites and chains.

``step(params, state, inputs, dt, wind)`` advances every kite, its string and its tails by ``dt`` s;
the body of the compiled loop (:func:`_advance`) is the paper's list of phases:

1. move the end of the string (the hand) by the input; reel the line in or out (segments are
   added or removed at the hand, so the line keeps its segment length);
2. string and tail tensions: gravity and drag on every mass; the tails' pull on the kite;
3. lift and drag on every pitch and roll strip of every kite, with the spar's bow shrinking S;
4. F = L + D + G + T_string + T_tail and the moment about the CG (with artificial yaw damping);
5. translate and rotate the kite; move the free masses;
6. move the joints of the string and tails with the kite;
7. shorten the string and tails (fast projection); the string's pull on the kite is the
   projection's constraint impulse, so a taut line cannot stretch beyond its elastic strain;
   the ground holds up what touches it (:mod:`physics.contact`: the kite as a rigid body at the
   corners of its sail, the masses as points; no bounce, Coulomb friction);
8. check the invariants: every kite within its line's reach, the spar's stress below its
   strength, the kite's speed and spin within what a kite on a line can reach.

Chains are data (:class:`ChainTable`): each has its own rows, owner kite, ends, rest lengths,
mass and drag per metre, stiffness and damping, so more lines per kite (fighting lines) add rows,
not branches. The compiled loop takes its inputs as a few named structs (:class:`Model`,
:class:`KernelState`, the wind's :class:`physics.wind.WindField`).

``state`` arrays are updated in place and the same object is returned. Parameters are frozen; the
packed arrays the compiled loop needs are built once per :class:`SimParams`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, NamedTuple

import numba as nb
import numpy as np

from physics import aero, contact, kite, tether, wind
from physics.fight import contact as fight_contact
from physics.fight import coupled as fight_coupled
from physics.shapes import KiteParams

#: The reach invariant: no kite's bridle is ever farther from its hand than its line's rest
#: length × (1 + STRETCH_BOUND). 10 % is the elastic strain of the default line (EA = 1500 N) at
#: 150 N, five times the pull of the biggest preset at 15 m/s; braided polyester parts at 10–15 %.
STRETCH_BOUND = 0.10
#: A kite whose speed exceeds SPEED_LIMIT_BASE + SPEED_LIMIT_PER_WIND × wind speed (m/s) or whose
#: spin exceeds SPIN_LIMIT (rad/s) has stopped flying: it tumbled (a single-line kite on its line
#: moves at most a few times the wind speed; 100 rad/s is 16 turns a second).
SPEED_LIMIT_BASE = 30.0
SPEED_LIMIT_PER_WIND = 4.0
SPIN_LIMIT = 100.0
#: Fastest a line may be reeled in or let out, m/s (a running flyer or a fast winch: 8–10 m/s).
REEL_RATE_LIMIT = 10.0
#: Fewest segments of a string, whatever its length and segment length.
MIN_SEGMENTS = 4
#: Eq. 6 is small-deflection beam theory; beyond a centre deflection of BOW_LIMIT × span it
#: overstates the bow (the elastica stiffens and the sail, tied to the spar's tips, holds it), so
#: the deflection is clamped there. A broken spar sits at the limit.
BOW_LIMIT = 0.2
#: s over which a line segment's tension is averaged for parting (SimState.seg_load).
PART_SECONDS = 0.02
#: Line pairs closer than this (m) beyond their radii join a step's contacts (they may meet
#: within the projection: a line moves at most a few mm in a 1 ms step).
CONTACT_MARGIN = 2e-3
#: The gust/wind speed the default dt bound is stated for (the app's maximum), m/s.
WIND_SPEED_MAX = 15.0

# Chain ends (ChainTable.end0 / end1): what holds a chain's first and last node.
END_FREE = 0  # nothing: a tail's tip
END_HAND = 1  # the flyer's hand (the string's node 0)
END_BRIDLE = 2  # the kite's bridle, coupled in the projection (action and reaction in one solve)
END_KITE = 3  # a point on the kite, pinned; its pull acts on the kite in the next step

# Kite status (SimState.kite_status).
KITE_FLYING = 0
KITE_TUMBLED = 1  # speed or spin beyond a kite's reach, or non-finite: it cannot fly
_TUMBLE_SPEED, _TUMBLE_SPIN, _TUMBLE_NAN = 1, 2, 3
TUMBLE_REASONS = {
    _TUMBLE_SPEED: "its speed passed what a kite on a line can reach",
    _TUMBLE_SPIN: f"it spun faster than {SPIN_LIMIT:g} rad/s",
    _TUMBLE_NAN: "its state became non-finite",
}


class SimulationDiverged(FloatingPointError):
    """The state went non-finite; the message names the quantity, kite and time."""


@dataclass(frozen=True)
class LineParams:
    """A kite string: its length, how it is cut into masses, and its material.

    length: m, rest length at the start (``min_length`` .. ``max_length``).
    segment_length: m, the rest length of each segment (the discretisation follows the line's
        length: a 5 m line has 17 segments, a 200 m line 667 at the default 0.3 m; at least
        MIN_SEGMENTS). Reeling adds and removes segments at the hand.
    diameter: m. mass_per_length: kg/m. cd: drag coefficient of the line's cross-flow (cylinder
        ≈ 1.0). min_length, max_length: m, reeling limits.
    axial_stiffness: EA, N per unit strain (eq. 5's ks = EA / segment length). 1500 N: a 1 mm
        braided polyester kite line stretches ~0.3 % at 5 N. ``math.inf`` makes it inextensible.
    axial_damping: N s per unit strain rate (eq. 5's kd = this / segment length). Braided line
        has internal friction but no published kd; 450 N s is chosen (tuning, not a measurement)
        so that the kite's bounce on the elastic line (≈ 5 Hz at 30 m) dies out.
    material: the line's material (physics.fight.materials; ``of_material`` fills the fields below
        from it).
    strength: N, breaking load of fresh line; a segment parts when its strength less its wear
        falls below its tension. strength_cv: the strength's coefficient of variation from
        segment to segment (weak spots; drawn with initial_state's seed).
    abrasiveness: 1/m, the strength (N) this line takes off a line it rubs, per newton of normal
        force and metre of sliding (Archard). friction: Coulomb coefficient of line on line.
    """

    length: float = 30.0
    segment_length: float = 0.3
    diameter: float = 1.0e-3
    mass_per_length: float = 0.6e-3
    cd: float = 1.0
    min_length: float = 5.0
    max_length: float = 200.0
    axial_stiffness: float = 1500.0
    axial_damping: float = 450.0
    material: str = "braided polyester"
    strength: float = 200.0
    strength_cv: float = 0.04
    abrasiveness: float = 0.5
    friction: float = 0.2

    @classmethod
    def of_material(cls, material: str, **overrides: Any) -> LineParams:
        """A line of ``material`` (physics.fight.materials: its diameter, mass, strength,
        abrasiveness and friction); ``overrides`` set any other field (length, …)."""
        from physics.fight import materials

        m = materials.get(material)
        fields = {
            "material": m.name,
            "diameter": m.diameter,
            "mass_per_length": m.mass_per_length,
            "strength": m.strength,
            "strength_cv": m.strength_cv,
            "abrasiveness": m.abrasiveness,
            "friction": m.friction,
        }
        return cls(**(fields | overrides))

    def __post_init__(self) -> None:
        if not (math.isfinite(self.min_length) and 0.5 <= self.min_length):
            raise ValueError(f"line min_length must be >= 0.5 m, got {self.min_length}")
        if not (math.isfinite(self.max_length) and self.min_length <= self.max_length <= 2000):
            raise ValueError(
                f"line max_length must be within min_length..2000 m, got {self.max_length}"
            )
        if not (math.isfinite(self.length) and self.min_length <= self.length <= self.max_length):
            raise ValueError(
                f"line length must be within {self.min_length:g}..{self.max_length:g} m, "
                f"got {self.length}"
            )
        if not (math.isfinite(self.segment_length) and 0.05 <= self.segment_length <= 10.0):
            raise ValueError(
                f"line segment_length must be within 0.05..10 m, got {self.segment_length}"
            )
        if self.segments_for(self.max_length) > 5000:
            raise ValueError(
                f"a {self.max_length:g} m line of {self.segment_length:g} m segments would need "
                f"{self.segments_for(self.max_length)} segments (at most 5000): use longer ones"
            )
        for name in (
            "diameter",
            "mass_per_length",
            "cd",
            "axial_stiffness",
            "axial_damping",
            "strength",
        ):
            v = getattr(self, name)
            if not (v > 0 and (math.isfinite(v) or name in ("axial_stiffness", "strength"))):
                raise ValueError(f"line {name} must be > 0, got {v}")
        for name, hi in (("abrasiveness", 1e3), ("friction", 2.0), ("strength_cv", 0.5)):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0 <= v <= hi):
                raise ValueError(f"line {name} must be within 0..{hi:g}, got {v}")

    def segments_for(self, length: float) -> int:
        """Number of segments of a line of ``length`` m (≥ MIN_SEGMENTS)."""
        return max(MIN_SEGMENTS, round(length / self.segment_length))

    @property
    def capacity(self) -> int:
        """Nodes reserved for this line: enough for ``max_length`` plus the reeling margin."""
        return self.segments_for(self.max_length) + 3


@dataclass(frozen=True)
class SimParams:
    """Static parameters of a simulated sky.

    kites: the kites (each with its own string and tails).
    line: the string of every kite that ``lines`` does not name.
    lines: one LineParams per kite (empty: every kite flies ``line``).
    hands: (x, y) m ground position of each kite's flyer (empty: flyers stand ``hand_spacing``
        apart across the wind, centred on the origin).
    rho: kg/m³ air density (0 = vacuum, for tests). gravity: m/s².
    aero_model: high-α model name (physics.aero.MODELS).
    projection_iterations: most Gauss–Newton steps of the fast projection per chain and step (it
        stops as soon as every segment is within ``projection_tol``; a steady line needs 1–3).
    projection_tol: relative strain residual at which the projection stops.
    hand_height: m above the ground where the flyer holds the line.
    hand_spacing: m between flyers along the cross-wind axis when ``hands`` is empty.
    ground_mu: Coulomb friction coefficient of a kite, line or tail sliding on the ground
        (physics.contact). 0.5 is an estimate for paper, bamboo and braided line on grass, not a
        measurement (dry paper on paper is 0.2–0.4, on rough surfaces up to 0.6).
    terrain: the ground (physics.terrain.Heightfield); None is flat ground at z = 0. It should
        be the same heightfield the wind flows over (``wind_model.terrain()``).
    terrain_heading_deg: direction (deg from +X toward +Y) the terrain's own +x axis points in
        the world, about the z axis through the origin (a fluid wind's ``heading_deg``).
    line_contact: lines of different kites touch, rub, wear and part (physics.fight.contact);
        False lets them pass through each other (nothing wears; a line still parts under a load
        beyond its strength).
    """

    kites: tuple[KiteParams, ...]
    line: LineParams = field(default_factory=LineParams)
    lines: tuple[LineParams, ...] = ()
    hands: tuple[tuple[float, float], ...] = ()
    rho: float = 1.225
    gravity: float = 9.81
    aero_model: str = "paper"
    projection_iterations: int = 24
    projection_tol: float = 1e-6
    hand_height: float = 1.2
    hand_spacing: float = 10.0
    ground_mu: float = 0.5
    terrain: Any = None
    terrain_heading_deg: float = 0.0
    line_contact: bool = True

    def __post_init__(self) -> None:
        if not self.kites:
            raise ValueError("a sky needs at least one kite")
        for k in self.kites:
            if not k.mass > 0:
                raise ValueError(f"kite {k.name!r} mass must be > 0 kg, got {k.mass}")
        if self.lines and len(self.lines) != len(self.kites):
            raise ValueError(
                f"lines must name one LineParams per kite: {len(self.lines)} lines for "
                f"{len(self.kites)} kites"
            )
        if self.hands and len(self.hands) != len(self.kites):
            raise ValueError(
                f"hands must give one (x, y) per kite: {len(self.hands)} for {len(self.kites)}"
            )
        for h in self.hands:
            if len(h) != 2 or not all(math.isfinite(v) for v in h):
                raise ValueError(f"each hand position must be two finite numbers (m), got {h}")
        if not (math.isfinite(self.rho) and self.rho >= 0):
            raise ValueError(f"air density must be >= 0 kg/m³, got {self.rho}")
        if not (math.isfinite(self.gravity) and self.gravity >= 0):
            raise ValueError(f"gravity must be >= 0 m/s², got {self.gravity}")
        if not (isinstance(self.projection_iterations, int) and self.projection_iterations >= 1):
            raise ValueError(
                f"projection_iterations must be an integer >= 1, got {self.projection_iterations}"
            )
        if not (math.isfinite(self.ground_mu) and 0 <= self.ground_mu <= 2):
            raise ValueError(f"ground_mu must be within 0..2, got {self.ground_mu}")
        aero.model_code(self.aero_model)

    def line_of(self, kite_index: int) -> LineParams:
        """The string of kite ``kite_index``."""
        return self.lines[kite_index] if self.lines else self.line

    @cached_property
    def packed(self) -> Packed:
        return _pack(self)

    def max_dt(self, wind_speed: float = WIND_SPEED_MAX) -> float:
        """Stability bound on dt (s) in winds up to ``wind_speed`` m/s, see :func:`dt_bound`."""
        return dt_bound(self, wind_speed).dt


class Model(NamedTuple):
    """Everything static the compiled loop reads (shapes: K kites, S strips, C chains).

    Kites: k_mass (K,) kg; k_inertia, k_inv_inertia (K, 3, 3) kg m², body; k_bridle (K, 3) m,
    body; k_yaw_damping (K,) N m s/rad; k_bow_span (K,) m, k_bow_ei (K,) N m² (1e308 = rigid),
    k_bow_z (K,) m⁻¹ the bowing spar's h/(2I)·l/4 so that stress = k_bow_z × P (Pa per N),
    k_bow_strength (K,) Pa; k_strip0, k_strip1 (K,) the kite's rows of the strip table;
    k_string (K,) its string's chain; k_contact0, k_contact1 (K,) the kite's rows of contact_pts
    (P, 3) m body, the points where it can touch the ground (its sail's convex hull);
    k_contact_reach (K,) m the farthest of them from the CG.
    Strips: s_rect (S, 4) m body; s_plane (S,) PLANE_PITCH / PLANE_ROLL.
    Chains: c_start (C,) first row; c_cap (C,) rows reserved; c_kind (C,) KIND_STRING / KIND_TAIL
    (for renderers); c_kite (C,) owner; c_end0, c_end1 (C,) END_*; c_attach (C, 3) m body point
    of a kite-held end; c_seg (C,) m target segment length; c_min_seg (C,) fewest segments;
    c_mu (C,) kg/m; c_width (C,) m drag width (line diameter, tail width); c_cd (C,);
    c_drag (C,) DRAG_CROSS / DRAG_FULL; c_compliance (C,) 1/N = 4/EA (0 inextensible);
    c_damping (C,) s = D/EA; c_len_min, c_len_max (C,) m reeling limits; c_strength (C,) N,
    c_abrasive (C,) 1/m, c_friction (C,) line-on-line Coulomb coefficient (strings).
    Ground: ground_h (gx, gy) m heights; ground_meta (6,) x0, y0, dx, dy m, cos and sin of the
    terrain's heading; ground_top m the highest ground. Air: rho kg/m³, g m/s², model (aero
    model code). Projection: iterations, tol. mu: Coulomb friction on the ground.
    stretch_bound: the reach invariant's strain. line_contact: 1 when lines touch (physics.fight).
    """

    k_mass: np.ndarray
    k_inertia: np.ndarray
    k_inv_inertia: np.ndarray
    k_bridle: np.ndarray
    k_yaw_damping: np.ndarray
    k_bow_span: np.ndarray
    k_bow_ei: np.ndarray
    k_bow_z: np.ndarray
    k_bow_strength: np.ndarray
    k_strip0: np.ndarray
    k_strip1: np.ndarray
    k_string: np.ndarray
    k_contact0: np.ndarray
    k_contact1: np.ndarray
    k_contact_reach: np.ndarray
    contact_pts: np.ndarray
    s_rect: np.ndarray
    s_plane: np.ndarray
    c_start: np.ndarray
    c_cap: np.ndarray
    c_kind: np.ndarray
    c_kite: np.ndarray
    c_end0: np.ndarray
    c_end1: np.ndarray
    c_attach: np.ndarray
    c_seg: np.ndarray
    c_min_seg: np.ndarray
    c_mu: np.ndarray
    c_width: np.ndarray
    c_cd: np.ndarray
    c_drag: np.ndarray
    c_compliance: np.ndarray
    c_damping: np.ndarray
    c_len_min: np.ndarray
    c_len_max: np.ndarray
    c_strength: np.ndarray
    c_abrasive: np.ndarray
    c_friction: np.ndarray
    ground_h: np.ndarray
    ground_meta: np.ndarray
    ground_top: float
    table: np.ndarray
    r_table: np.ndarray
    rho: float
    g: float
    model: int
    iterations: int
    tol: float
    mu: float
    stretch_bound: float
    line_contact: int


class KernelState(NamedTuple):
    """The SimState arrays the compiled loop reads and writes (see :class:`SimState`)."""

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
    chain_count: np.ndarray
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
    touchdowns: np.ndarray
    landed_at: np.ndarray
    ground_at: np.ndarray
    kite_status: np.ndarray
    status_time: np.ndarray
    status_reason: np.ndarray
    spar_stress: np.ndarray
    spar_broken: np.ndarray
    spar_broke_at: np.ndarray
    reach: np.ndarray
    reach_max: np.ndarray
    reach_clamps: np.ndarray
    projection_iters: np.ndarray
    cut_seg: np.ndarray
    cut_at: np.ndarray
    cut_by: np.ndarray
    contact_force: np.ndarray
    contact_with: np.ndarray
    seg_wear: np.ndarray
    seg_strength: np.ndarray
    seg_tension: np.ndarray
    seg_load: np.ndarray
    seg_worn_by: np.ndarray
    seg_side: np.ndarray
    seg_side_with: np.ndarray
    seg_side_at: np.ndarray


@dataclass(frozen=True)
class Packed:
    """The compiled loop's view of SimParams: the :class:`Model` and the node layout.

    model: the static struct. n_nodes: rows of the node arrays. dt_max: s, the default bound
    (:func:`dt_bound` at WIND_SPEED_MAX).
    """

    model: Model
    n_nodes: int
    dt_max: float


def _bow_numbers(k: KiteParams) -> tuple[float, float, float, float]:
    """Span (m), E·I (N m²), stress per newton of line pull (Pa/N) and strength (Pa) of the kite's
    bowing spar; a kite with none is rigid and unbreakable."""
    bowing = [s for s in k.spars if s.bows]
    if not bowing:
        return k.bow_span, min(k.bow_ei, 1e308), 0.0, math.inf
    s = bowing[0]
    i2 = s.second_moment
    # A simply supported beam under a central load P: M = P l / 4 at the centre; σ = M (h/2) / I.
    return s.length, s.youngs_modulus * i2, (s.length / 4.0) * (s.thickness / 2.0) / i2, s.strength


def _contact_points(k: KiteParams) -> np.ndarray:
    """(H, 2) m body: where kite ``k`` can touch the ground, the convex hull of its sail's
    rectangles, its drawn outline and its spars' ends (the sail is flat: z = 0)."""
    r = np.asarray(k.rectangles, dtype=float).reshape(-1, 4)
    corners = np.concatenate([r[:, [0, 1]], r[:, [2, 1]], r[:, [2, 3]], r[:, [0, 3]]])
    ends = [s.p0 for s in k.spars] + [s.p1 for s in k.spars]
    pts = np.concatenate(
        [corners, np.asarray(k.outline, dtype=float).reshape(-1, 2), np.reshape(ends, (-1, 2))]
    )
    return contact.hull_points(pts)


def _pack(p: SimParams) -> Packed:
    kites = p.kites
    s_rect: list[np.ndarray] = []
    s_plane: list[int] = []
    k_strip0, k_strip1 = [], []
    for k in kites:
        k_strip0.append(len(s_rect))
        for s in k.pitch_strips:
            s_rect.append(s)
            s_plane.append(aero.PLANE_PITCH)
        for s in k.roll_strips:
            s_rect.append(s)
            s_plane.append(aero.PLANE_ROLL)
        k_strip1.append(len(s_rect))
    ch: dict[str, list[Any]] = {
        n: []
        for n in (
            "start cap kind kite end0 end1 attach seg min_seg mu width cd drag compliance "
            "damping len_min len_max strength abrasive friction"
        ).split()
    }
    k_string = []
    m = 0

    def add(**kw: Any) -> None:
        nonlocal m
        ch["start"].append(m)
        for key, v in kw.items():
            ch[key].append(v)
        m += kw["cap"]

    for i, k in enumerate(kites):
        ln = p.line_of(i)
        k_string.append(len(ch["start"]))
        ea = ln.axial_stiffness
        add(
            cap=ln.capacity,
            kind=tether.KIND_STRING,
            kite=i,
            end0=END_HAND,
            end1=END_BRIDLE,
            attach=np.asarray(k.bridle, float),
            seg=ln.segment_length,
            min_seg=MIN_SEGMENTS,
            mu=ln.mass_per_length,
            width=ln.diameter,
            cd=ln.cd,
            drag=tether.DRAG_CROSS,
            compliance=0.0 if math.isinf(ea) else 4.0 / ea,
            damping=0.0 if math.isinf(ea) else ln.axial_damping / ea,
            len_min=ln.min_length,
            len_max=ln.max_length,
            strength=ln.strength,
            abrasive=ln.abrasiveness,
            friction=ln.friction,
        )
        for t in k.tails:
            add(
                cap=t.segments + 1,
                kind=tether.KIND_TAIL,
                kite=i,
                end0=END_KITE,
                end1=END_FREE,
                attach=np.array([t.attach[0], t.attach[1], 0.0]),
                seg=t.length / t.segments,
                min_seg=t.segments,
                mu=t.mass_per_length,
                width=t.width,
                cd=t.cd,
                drag=tether.DRAG_FULL,
                compliance=0.0,
                damping=0.0,
                len_min=t.length,
                len_max=t.length,
                strength=math.inf,
                abrasive=0.0,
                friction=0.0,
            )
    heading = math.radians(p.terrain_heading_deg)
    if p.terrain is None:
        ground_h = np.zeros((2, 2))
        ground_meta = np.array([-1.0, -1.0, 2.0, 2.0, 1.0, 0.0])
    else:
        # A writable copy: a read-only array is another numba type, and would compile the whole
        # step a second time (~20 s cold) the first time a kite flies over terrain.
        ground_h = np.array(p.terrain.heights, dtype=float, order="C", copy=True)
        dx, dy = p.terrain.spacing
        ground_meta = np.array(
            [p.terrain.extent[0], p.terrain.extent[2], dx, dy, math.cos(heading), math.sin(heading)]
        )
    bows = np.array([_bow_numbers(k) for k in kites], dtype=float).reshape(-1, 4)
    hulls = [_contact_points(k) for k in kites]
    c1 = list(np.cumsum([len(h) for h in hulls]))
    c0 = [0, *c1[:-1]]

    def ints(v: list[Any]) -> np.ndarray:
        return np.array(v, dtype=np.int64)

    def floats(v: list[Any]) -> np.ndarray:
        return np.array(v, dtype=np.float64)

    model = Model(
        k_mass=floats([k.mass for k in kites]),
        k_inertia=floats([k.inertia for k in kites]).reshape(-1, 3, 3),
        k_inv_inertia=floats([np.linalg.inv(k.inertia) for k in kites]).reshape(-1, 3, 3),
        k_bridle=floats([k.bridle for k in kites]).reshape(-1, 3),
        k_yaw_damping=floats([k.yaw_damping for k in kites]),
        k_bow_span=np.ascontiguousarray(bows[:, 0]),
        k_bow_ei=np.ascontiguousarray(bows[:, 1]),
        k_bow_z=np.ascontiguousarray(bows[:, 2]),
        k_bow_strength=np.ascontiguousarray(bows[:, 3]),
        k_strip0=ints(k_strip0),
        k_strip1=ints(k_strip1),
        k_string=ints(k_string),
        k_contact0=ints(c0),
        k_contact1=ints(c1),
        k_contact_reach=floats([float(np.max(np.linalg.norm(h, axis=1))) for h in hulls]),
        contact_pts=floats([[x, y, 0.0] for h in hulls for x, y in h]).reshape(-1, 3),
        s_rect=floats(s_rect).reshape(-1, 4),
        s_plane=ints(s_plane),
        c_start=ints(ch["start"]),
        c_cap=ints(ch["cap"]),
        c_kind=ints(ch["kind"]),
        c_kite=ints(ch["kite"]),
        c_end0=ints(ch["end0"]),
        c_end1=ints(ch["end1"]),
        c_attach=floats(ch["attach"]).reshape(-1, 3),
        c_seg=floats(ch["seg"]),
        c_min_seg=ints(ch["min_seg"]),
        c_mu=floats(ch["mu"]),
        c_width=floats(ch["width"]),
        c_cd=floats(ch["cd"]),
        c_drag=ints(ch["drag"]),
        c_compliance=floats(ch["compliance"]),
        c_damping=floats(ch["damping"]),
        c_len_min=floats(ch["len_min"]),
        c_len_max=floats(ch["len_max"]),
        c_strength=floats(ch["strength"]),
        c_abrasive=floats(ch["abrasive"]),
        c_friction=floats(ch["friction"]),
        ground_h=ground_h,
        ground_meta=ground_meta,
        ground_top=float(ground_h.max()),
        table=aero.TABLE,
        r_table=aero.R_TABLE,
        rho=float(p.rho),
        g=float(p.gravity),
        model=int(aero.model_code(p.aero_model)),
        iterations=int(p.projection_iterations),
        tol=float(p.projection_tol),
        mu=float(p.ground_mu),
        stretch_bound=STRETCH_BOUND,
        line_contact=int(p.line_contact),
    )
    packed = Packed(model=model, n_nodes=m, dt_max=0.0)
    object.__setattr__(packed, "dt_max", _dt_bound(p, model, WIND_SPEED_MAX).dt)
    return packed


# ----------------------------------------------------------------------------- dt bound


@dataclass(frozen=True)
class DtBound:
    """The largest stable dt (s) and what sets it.

    dt: s. limit: the term that sets it, in words. terms: every term's bound (s), by name.
    """

    dt: float
    limit: str
    terms: dict[str, float]


def _normal_force_slope() -> float:
    """Largest |dC_N/dα| (per rad) of the plate tables over 0..90° and both models."""
    best = 0.0
    alphas = np.radians(np.linspace(0.0, 90.0, 181))
    for model in range(len(aero.MODELS)):
        for ar in (aero.AR_LOW, aero.AR_HIGH):
            cn = []
            for a in alphas:
                cl, cd, _ = aero.coefficients(float(a), ar, model, aero.TABLE, aero.R_TABLE)
                cn.append(cl * math.cos(a) + cd * math.sin(a))
            best = max(best, float(np.max(np.abs(np.gradient(cn, alphas)))))
    return best


_CN_SLOPE: list[float] = []


def _dt_bound(p: SimParams, m: Model, wind_speed: float) -> DtBound:
    """The explicit parts of the step and the projection's linearisation each bound dt; the line's
    spring and damper are implicit (no bound) and so is the yaw damping.

    - chain masses' drag (explicit): a mass's drag relaxes its relative velocity at the rate
      λ = ρ c_d w |u| / μ (w drag width m, μ kg/m); explicit Euler needs λ dt < 2, we keep
      λ dt ≤ 1.
    - the kite's translation: λ = ρ S C_N,max |u| / (2 m).
    - the kite's rotation: a pitch or roll rate ω changes each strip's flow by ω r at its working
      point (r at most the strip centre's distance plus (½ − r_min)·c), so the strips damp it at
      λ = ½ ρ |u| (dC_N/dα)max Σ S r² / I about that axis.
    - the projection: a node should move less than half a segment per step at the speed a line
      can reach (twice the wind plus 10 m/s), or the Gauss–Newton linearisation fails to converge
      (the 10 cm segments of a 10 m, 100-segment line at dt = 2 ms did).
    |u| is taken as 1.5 × wind_speed + 5 m/s (the kite's own motion adds to the wind).
    """
    if not _CN_SLOPE:
        _CN_SLOPE.append(_normal_force_slope())
    u = 1.5 * max(wind_speed, 0.0) + 5.0
    rho = p.rho
    terms: dict[str, float] = {}

    def put(name: str, rate: float) -> None:
        if rate > 0:
            terms[name] = min(terms.get(name, math.inf), 1.0 / rate)

    for c in range(len(m.c_start)):
        ki = int(m.c_kite[c])
        what = "line" if m.c_kind[c] == tether.KIND_STRING else "tail"
        put(
            f"{what} drag of kite {ki}'s masses",
            rho * m.c_cd[c] * m.c_width[c] * u / m.c_mu[c],
        )
        v_line = 2.0 * max(wind_speed, 0.0) + 10.0
        put(f"{what} segment length of kite {ki}", v_line / (0.5 * m.c_seg[c]))
    for ki, k in enumerate(p.kites):
        put(f"kite {ki}'s translational drag", rho * k.area * 2.4 * u / (2.0 * k.mass))
        # A strip's force acts at its working point, r(α)·c from the leading edge: at most
        # |strip centre| + (½ − r_min)·c from the CG along the chord.
        lever = 0.5 - float(np.min(aero.R_TABLE))
        for axis, strips, lo, name in (
            (0, k.pitch_strips, 1, "pitch"),
            (1, k.roll_strips, 0, "roll"),
        ):
            chord = strips[:, lo + 2] - strips[:, lo]
            area = (strips[:, 2] - strips[:, 0]) * (strips[:, 3] - strips[:, 1])
            r = np.abs(0.5 * (strips[:, lo] + strips[:, lo + 2])) + lever * chord
            damping = 0.5 * rho * u * _CN_SLOPE[0] * float(np.sum(area * r * r))
            put(f"kite {ki}'s aerodynamic {name} damping", damping / k.inertia[axis, axis])
    if not terms:
        return DtBound(1e-2, "no explicit term", {})
    limit = min(terms, key=lambda n: terms[n])
    return DtBound(min(terms[limit], 1e-2), limit, terms)


def dt_bound(params: SimParams, wind_speed: float = WIND_SPEED_MAX) -> DtBound:
    """The stability bound on dt for ``params`` in winds up to ``wind_speed`` m/s."""
    if not (math.isfinite(wind_speed) and wind_speed >= 0):
        raise ValueError(f"wind speed must be finite and >= 0 m/s, got {wind_speed}")
    return _dt_bound(params, params.packed.model, wind_speed)


def default_dt(params: SimParams, wind_speed: float = WIND_SPEED_MAX) -> float:
    """1 ms, or less where :func:`dt_bound` asks for it (s)."""
    return min(1e-3, dt_bound(params, wind_speed).dt)


def check_dt(params: SimParams, dt: float, wind_speed: float = WIND_SPEED_MAX) -> None:
    """Refuse a dt (s) that is non-positive or beyond the stability bound, naming what sets it."""
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a positive number of seconds, got {dt}")
    b = dt_bound(params, wind_speed)
    if dt > b.dt:
        raise ValueError(
            f"dt = {dt:g} s is beyond the stability bound of {b.dt:.3g} s for these kites and "
            f"lines in winds up to {wind_speed:g} m/s (set by the {b.limit}); use a smaller dt"
        )


# ----------------------------------------------------------------------------- state


@dataclass
class SimState:
    """Dynamic state (updated in place by :func:`step`). K kites, C chains, M node rows.

    t: (1,) s. kite_pos: (K, 3) m CG, world. kite_vel: (K, 3) m/s. kite_quat: (K, 4) (w, x, y, z)
    body→world. kite_omega: (K, 3) rad/s body. node_pos, node_vel: (M, 3) m, m/s (rows beyond a
    chain's ``chain_count`` are unused). node_mass: (M,) kg. node_area: (M,) m² drag area.
    seg_rest: (M,) m rest length of the segment from row i to row i + 1.
    chain_count: (C,) int, nodes in use by each chain. line_length: (K,) m string rest length.
    hand: (K, 3) m hand position.
    Read-outs of the last step: tension: (K,) N string tension at the bridle; tension_peak: (K,) N
    its highest value during the last advance() call (a one-step snatch shows here);
    hand_force: (K, 3) N the string's pull on the hand (F_spring); chain_pull: (C, 3) N each
    chain's pull on its kite; aero_force: (K, 3) N lift + drag; lift: (K, 3) N; alpha: (K,) rad
    centreline angle of attack; airspeed: (K,) m/s; area_ratio: (K,) S/S₀; bow: (K,) m spar
    centre deflection.
    Ground: crashed: (K,) bool, the kite is on the ground now (it touched it in the last step);
    touchdowns: (K,) int, how often it has come down since its launch (airborne → on the
    ground); landed_at: (K,) s, when it last came down (NaN before any); ground_at: (K,) s, the
    end of the last step in which it touched the ground (NaN before any).
    Invariants and outcomes: kite_status: (K,) int KITE_FLYING / KITE_TUMBLED (a tumbled kite is
    frozen where it stopped flying); status_time: (K,) s when it tumbled; status_reason: (K,) int
    (TUMBLE_REASONS); spar_stress: (K,) Pa bending stress of the bowing spar; spar_broken: (K,)
    bool; spar_broke_at: (K,) s; reach: (K,) bridle-to-hand distance over the line's rest length;
    reach_max: (K,) its largest value so far; reach_clamps: (K,) int, steps in which the reach
    invariant had to be enforced (0 in a sound flight); projection_iters: (1,) int, the most
    Gauss–Newton iterations any projection took in the last advance() call.
    Fights (physics.fight, docs/fighting.md): cut_seg: (K,) int, −1 while the kite's line is
    whole, else the index from the hand (0 = the hand's segment) of the segment that parted (the
    line is then two pieces: nodes 0..cut_seg held by the hand, the rest on the kite); cut_at:
    (K,) s when it parted (NaN while whole); cut_by: (K,) int the kite whose line last wore the
    parted segment (−1: it parted under its own load); contact_force: (K,) N the normal force
    other lines put on the kite's line in the last step; contact_with: (K,) int the kite whose
    line pressed hardest (−1: none). seg_wear: (M,) N strength the segment from row i to i + 1
    has lost (Archard wear); seg_strength: (M,) N its fresh strength; seg_tension: (M,) N its
    tension in the last step (strings); seg_worn_by: (M,) int the kite whose line last wore it
    (−1: none); seg_load: (M,) N its tension averaged over PART_SECONDS (what it parts under);
    seg_side: (M, 3) the unit normal from the other line toward the segment's at its last
    contact, seg_side_with: (M,) int that line's kite (−1: none), seg_side_at: (M,) s when
    (physics.fight.contact.remember: which side of another line a line is on, kept a moment).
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
    chain_count: np.ndarray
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
    touchdowns: np.ndarray
    landed_at: np.ndarray
    ground_at: np.ndarray
    kite_status: np.ndarray
    status_time: np.ndarray
    status_reason: np.ndarray
    spar_stress: np.ndarray
    spar_broken: np.ndarray
    spar_broke_at: np.ndarray
    reach: np.ndarray
    reach_max: np.ndarray
    reach_clamps: np.ndarray
    projection_iters: np.ndarray
    cut_seg: np.ndarray
    cut_at: np.ndarray
    cut_by: np.ndarray
    contact_force: np.ndarray
    contact_with: np.ndarray
    seg_wear: np.ndarray
    seg_strength: np.ndarray
    seg_tension: np.ndarray
    seg_load: np.ndarray
    seg_worn_by: np.ndarray
    seg_side: np.ndarray
    seg_side_with: np.ndarray
    seg_side_at: np.ndarray

    def copy(self) -> SimState:
        return SimState(**{k: v.copy() for k, v in self.__dict__.items()})

    @property
    def time(self) -> float:
        """s"""
        return float(self.t[0])

    def kernel(self) -> KernelState:
        return KernelState(**self.__dict__)

    def tumbled(self, kite_index: int = 0) -> bool:
        return bool(self.kite_status[kite_index] == KITE_TUMBLED)

    def line_cut(self, kite_index: int = 0) -> bool:
        """Whether kite ``kite_index``'s line has parted."""
        return bool(self.cut_seg[kite_index] >= 0)

    def outcome(self, kite_index: int = 0) -> str:
        """What became of kite ``kite_index`` in words ("flying", "crashed at ...", ...)."""
        k = kite_index
        if self.kite_status[k] == KITE_TUMBLED:
            why = TUMBLE_REASONS.get(int(self.status_reason[k]), "it left any flight")
            return f"this kite cannot fly: it tumbled at t = {self.status_time[k]:.2f} s ({why})"
        parts = []
        if self.cut_seg[k] >= 0:
            by = int(self.cut_by[k])
            how = f"by kite {by}'s line" if by >= 0 else "under its own load"
            parts.append(f"its line was cut at t = {self.cut_at[k]:.2f} s ({how})")
        if self.spar_broken[k]:
            parts.append(f"its spar broke at t = {self.spar_broke_at[k]:.2f} s")
        if self.crashed[k]:
            parts.append(f"it is on the ground (since t = {self.landed_at[k]:.2f} s)")
        elif self.touchdowns[k]:
            n = int(self.touchdowns[k])
            parts.append(
                f"it touched the ground {n} time{'s' if n > 1 else ''} "
                f"(last at t = {self.landed_at[k]:.2f} s) and flies again"
            )
        return "; ".join(parts) if parts else "flying"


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


@dataclass
class Trace:
    """Per-step read-outs of one advance() call, for sources that need the physics rate (a
    haptic device's 1 kHz loop). Rows beyond the call's step count are left as they were.

    t: (n,) s at the end of each step. hand_force: (n, K, 3) N the string's pull on each hand.
    tension: (n, K) N string tension at each bridle.
    """

    t: np.ndarray
    hand_force: np.ndarray
    tension: np.ndarray

    @staticmethod
    def empty(n_steps: int, n_kites: int) -> Trace:
        return Trace(
            np.zeros(n_steps), np.zeros((n_steps, n_kites, 3)), np.zeros((n_steps, n_kites))
        )


class Chain(NamedTuple):
    """One chain's rows of the node arrays: kind (KIND_STRING / KIND_TAIL), owner kite, first row,
    nodes in use."""

    kind: int
    kite: int
    start: int
    count: int


def chains(params: SimParams, state: SimState) -> tuple[Chain, ...]:
    """Every chain's layout in ``state`` (it changes as lines are reeled)."""
    m = params.packed.model
    return tuple(
        Chain(int(m.c_kind[c]), int(m.c_kite[c]), int(m.c_start[c]), int(state.chain_count[c]))
        for c in range(len(m.c_start))
    )


def line_pieces(params: SimParams, state: SimState, k: int) -> tuple[np.ndarray, ...]:
    """Kite ``k``'s string as polylines (n, 3) m, hand first: one while whole; two once cut (the
    hand's piece, then the kite's)."""
    m = params.packed.model
    c = int(m.k_string[k])
    s0, cnt = int(m.c_start[c]), int(state.chain_count[c])
    nodes = state.node_pos[s0 : s0 + cnt]
    cut = int(state.cut_seg[k])
    if cut < 0:
        return (nodes.copy(),)
    return nodes[: cut + 1].copy(), nodes[cut + 1 :].copy()


def feedback(state: SimState, inputs: Inputs) -> np.ndarray:
    """Force (K, 3) N to render on the player's device: βF · F_spring (paper §4.2)."""
    return inputs.beta_f[:, None] * state.hand_force


class LineEnd(NamedTuple):
    """The string's first segment for kite ``k`` after a step: the local spring a haptic device
    renders between physics updates (virtual coupling). World frame, SI.

    hand, hand_vel: (3,) m, m/s, the string's node 0. anchor, anchor_vel: (3,) m, m/s, its
    node 1. rest: m, the segment's rest length. stiffness: N/m, EA / rest (inf for an
    inextensible line). damping: N·s/m on its rate of stretch (D / rest). force: (3,) N, F_spring
    the segment's pull on the hand now. beta_f: the kite's force-feedback gain.
    """

    hand: np.ndarray
    hand_vel: np.ndarray
    anchor: np.ndarray
    anchor_vel: np.ndarray
    rest: float
    stiffness: float
    damping: float
    force: np.ndarray
    beta_f: float


def line_end(params: SimParams, state: SimState, inputs: Inputs, k: int) -> LineEnd:
    """Kite ``k``'s :class:`LineEnd` in ``state``."""
    m = params.packed.model
    c = int(m.k_string[k])
    s0 = int(m.c_start[c])
    rest = float(state.seg_rest[s0])
    compliance = float(m.c_compliance[c])
    ea = math.inf if compliance <= 0.0 else 4.0 / compliance
    return LineEnd(
        hand=state.node_pos[s0].copy(),
        hand_vel=state.node_vel[s0].copy(),
        anchor=state.node_pos[s0 + 1].copy(),
        anchor_vel=state.node_vel[s0 + 1].copy(),
        rest=rest,
        stiffness=ea / max(rest, 1e-9),
        damping=float(m.c_damping[c]) * ea / max(rest, 1e-9) if math.isfinite(ea) else 0.0,
        force=state.hand_force[k].copy(),
        beta_f=float(inputs.beta_f[k]),
    )


# ----------------------------------------------------------------------------- set-up


def _attitude(wind_dir_deg: float, pitch_deg: float) -> np.ndarray:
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
        out[i, 2] = ground_height(params, out[i, 0], out[i, 1]) + params.hand_height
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
        seg_rest=np.ones(m),
        chain_count=np.zeros(c_n, dtype=np.int64),
        line_length=np.array([params.line_of(i).length for i in range(k_n)], dtype=float),
        hand=hand_positions(params, wind_dir_deg),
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
        touchdowns=np.zeros(k_n, dtype=np.int64),
        landed_at=np.full(k_n, np.nan),
        ground_at=np.full(k_n, np.nan),
        kite_status=np.zeros(k_n, dtype=np.int64),
        status_time=np.zeros(k_n),
        status_reason=np.zeros(k_n, dtype=np.int64),
        spar_stress=np.zeros(k_n),
        spar_broken=np.zeros(k_n, dtype=np.bool_),
        spar_broke_at=np.zeros(k_n),
        reach=np.zeros(k_n),
        reach_max=np.zeros(k_n),
        reach_clamps=np.zeros(k_n, dtype=np.int64),
        projection_iters=np.zeros(1, dtype=np.int64),
        cut_seg=np.full(k_n, -1, dtype=np.int64),
        cut_at=np.full(k_n, np.nan),
        cut_by=np.full(k_n, -1, dtype=np.int64),
        contact_force=np.zeros(k_n),
        contact_with=np.full(k_n, -1, dtype=np.int64),
        seg_wear=np.zeros(m),
        seg_strength=np.full(m, np.inf),
        seg_tension=np.zeros(m),
        seg_load=np.zeros(m),
        seg_worn_by=np.full(m, -1, dtype=np.int64),
        seg_side=np.zeros((m, 3)),
        seg_side_with=np.full(m, -1, dtype=np.int64),
        seg_side_at=np.full(m, -np.inf),
    )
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
        _chain_masses(md, c, st.seg_rest, st.chain_count, st.node_mass, st.node_area)
    _invariants(md, st.kernel(), 0)
    return st


def ground_height(params: SimParams, x: float, y: float) -> float:
    """Ground height (m) under the world point (x, y) m."""
    md = params.packed.model
    return float(_ground(md.ground_h, md.ground_meta, x, y))


def ground_normal(params: SimParams, x: float, y: float) -> np.ndarray:
    """Unit normal (3,) out of the ground at the world point (x, y) m, as the ground contact
    takes it (the bilinear map's slope; level past the map's edge)."""
    md = params.packed.model
    return np.array(_ground_normal(md.ground_h, md.ground_meta, float(x), float(y))[1:])


@nb.njit(cache=True, error_model="numpy")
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


@nb.njit(cache=True, error_model="numpy")
def _chain_masses(md, c, seg_rest, chain_count, node_mass, node_area):
    """Each node of chain ``c`` carries half of each segment beside it (mass kg, drag area m²)."""
    s0 = md.c_start[c]
    cnt = chain_count[c]
    for i in range(cnt):
        half = 0.0
        if i > 0:
            half += 0.5 * seg_rest[s0 + i - 1]
        if i < cnt - 1:
            half += 0.5 * seg_rest[s0 + i]
        node_mass[s0 + i] = md.c_mu[c] * half
        node_area[s0 + i] = md.c_width[c] * half


# ----------------------------------------------------------------------------- the step


def step(
    params: SimParams, state: SimState, inputs: Inputs, dt: float, wind_model: wind.Wind
) -> SimState:
    """Advance by one step of ``dt`` s (updates ``state`` in place and returns it)."""
    return advance(params, state, inputs, dt, wind_model, 1)


_NO_TRACE = Trace.empty(1, 1)


def advance(
    params: SimParams,
    state: SimState,
    inputs: Inputs,
    dt: float,
    wind_model: wind.Wind,
    n_steps: int,
    trace: Trace | None = None,
) -> SimState:
    """Advance by ``n_steps`` steps of ``dt`` s in one compiled call; the hand moves linearly from
    where it is to ``inputs.hand`` over the block. The wind field is taken once for the block
    (analytic winds are exact; a grid wind blends its two snapshots in time inside).

    trace: if given (rows ≥ n_steps, columns = kites), receives every step's hand force, tension
    and time. A kite that tumbles is frozen and flagged (``state.kite_status``), the others fly on.
    Raises SimulationDiverged, naming the quantity, if the state given is non-finite.
    """
    if not (0.0 < dt <= params.packed.dt_max):  # the bound at WIND_SPEED_MAX, cached
        check_dt(params, dt)
    _check_state(state)
    n = int(n_steps)
    if n < 1:
        raise ValueError(f"n_steps must be >= 1, got {n_steps}")
    k_n = len(params.kites)
    if trace is None:
        tr, record = _NO_TRACE, False
    else:
        if trace.hand_force.shape[0] < n or trace.hand_force.shape[1] != k_n:
            raise ValueError(
                f"trace holds {trace.hand_force.shape[:2]} (steps, kites), need ({n}, {k_n})"
            )
        tr, record = trace, True
    hand_end = np.ascontiguousarray(inputs.hand, dtype=float).reshape(k_n, 3)
    reel = np.ascontiguousarray(inputs.reel_rate, dtype=float).reshape(k_n)
    if not (np.all(np.isfinite(hand_end)) and np.all(np.isfinite(reel))):
        raise ValueError("inputs.hand and inputs.reel_rate must be finite (m, m/s)")
    if np.any(np.abs(reel) > REEL_RATE_LIMIT):
        raise ValueError(
            f"inputs.reel_rate must be within ±{REEL_RATE_LIMIT:g} m/s (a running flyer or a fast "
            f"winch), got {reel.tolist()}"
        )
    _advance(
        n,
        float(dt),
        params.packed.model,
        wind_model.field(),
        hand_end,
        reel,
        state.kernel(),
        record,
        tr.t,
        tr.hand_force,
        tr.tension,
    )
    return state


def evaluate(
    params: SimParams,
    state: SimState,
    wind_model: wind.Wind,
    kites: Any = None,
) -> SimState:
    """The forces and read-outs of ``state`` as it stands, without advancing time (in place;
    returns ``state``): the step's own phases for the wind at every strip, lift and drag with the
    spar's bow and the tails' pull, then the pull a taut line must hold against them.

    What the step reports as tension is the elastic line's spring-and-damper force, which is 0 in
    a state that has not moved yet (a launch: at rest on a line exactly at its rest length); here
    it is the constraint force of a rigid line on the kite at rest: the pull T ≥ 0 along the line
    that keeps the bridle from accelerating outward (T = a_out / w_eff, a_out the bridle's outward
    acceleration under the loads alone, w_eff its inverse mass along the line), which is what the
    elastic line takes up within its first milliseconds. A slack line (the bridle nearer the hand
    than the line's length) holds nothing. A tail at rest passes the weight and drag of its
    masses to its attachment. The velocity terms of a moving kite (its centripetal pull) are left
    out: this is for states at rest, such as a (re)launch.

    kites: indices of the kites to evaluate (default: every flying kite); the others are untouched.
    Mutates only those kites' read-outs: tension, tension_peak, hand_force, chain_pull (their
    chains), aero_force, lift, alpha, airspeed, area_ratio, bow and spar_stress. Positions,
    velocities, the clock and the outcomes are not changed (a spar loaded beyond its strength is
    not flagged broken here; the next step does that).
    """
    k_n = len(params.kites)
    which = np.zeros(k_n, dtype=np.bool_)
    if kites is None:
        which[:] = state.kite_status == KITE_FLYING
    else:
        for k in np.atleast_1d(np.asarray(kites, dtype=np.int64)):
            if not 0 <= k < k_n:
                raise ValueError(f"there is no kite {k} (the sky has {k_n})")
            which[k] = state.kite_status[k] == KITE_FLYING
    _check_state(state)
    if which.any():
        _evaluate(params.packed.model, wind_model.field(), state.kernel(), which)
    return state


def _check_state(state: SimState) -> None:
    names = ("kite_pos", "kite_vel", "kite_quat", "kite_omega", "node_pos", "node_vel", "hand")
    with np.errstate(over="ignore", invalid="ignore"):
        # One reduction an array: a NaN or inf anywhere makes the sum non-finite.
        sums = [float(getattr(state, n).sum()) for n in names]
    for name, total in zip(names, sums, strict=True):
        if math.isfinite(total):
            continue
        bad = ~np.isfinite(getattr(state, name))
        if bad.any():  # (else finite values whose sum overflowed)
            row = int(np.argwhere(bad)[0][0])
            raise SimulationDiverged(
                f"state.{name} is non-finite (row {row}) at t = {state.time} s"
            )


@nb.njit(
    cache=True, error_model="numpy", nogil=True
)  # the GUI and network threads run while it steps
def _advance(n_steps, dt, md, wf, hand_end, reel_rate, st, record, tr_t, tr_force, tr_tension):
    k_n = st.kite_pos.shape[0]
    m_n = st.node_pos.shape[0]
    c_n = md.c_start.shape[0]
    s_n = md.s_rect.shape[0]
    hand_start = st.hand.copy()
    node_wind = np.zeros((m_n, 3))
    node_f = np.zeros((m_n, 3))
    strip_wind = np.zeros((s_n, 3))
    strip_pts = np.zeros((s_n, 3))
    x_start = np.zeros((m_n, 3))
    inv_m = np.zeros(m_n)
    max_cap = 2
    for c in range(c_n):
        max_cap = max(max_cap, md.c_cap[c])
    lam = np.zeros(max_cap)
    work = np.zeros((6, max_cap))
    active = np.zeros(max_cap, dtype=np.bool_)
    force = np.zeros(3)
    moment = np.zeros(3)
    hand_vel = np.zeros((k_n, 3))
    reeled = np.zeros(k_n)
    flying = np.ones(k_n, dtype=np.bool_)
    every = np.ones(k_n, dtype=np.bool_)
    # Line-on-line contact's scratch (physics.fight).
    fx = _fight_scratch(k_n, m_n, c_n)
    # Speed beyond which a kite has tumbled, from the wind's mean speed.
    v_limit = SPEED_LIMIT_BASE + SPEED_LIMIT_PER_WIND * abs(wf.base[wind.B_SPEED])
    for ki in range(k_n):
        st.tension_peak[ki] = 0.0
        flying[ki] = st.kite_status[ki] == KITE_FLYING
        for a in range(3):
            hand_vel[ki, a] = (hand_end[ki, a] - hand_start[ki, a]) / (n_steps * dt)
    st.projection_iters[0] = 0

    # The loop reads as the paper's procedure, one call a phase: keep it compact.
    # fmt: off
    for it in range(n_steps):
        t = st.t[0]
        # 1. Move the end of the string by the input; reel (segments come and go at the hand).
        _move_hands(md, st, (it + 1.0) / n_steps, dt, hand_start, hand_end, hand_vel, reel_rate,
                    flying, reeled)
        # The wind at every mass and at every strip's centre (each mass sees its own wind).
        _sample_wind(md, st, wf, t, node_wind, strip_pts, strip_wind, flying)
        # 2. String and tail masses: gravity and drag.
        for c in range(c_n):
            if flying[md.c_kite[c]]:
                tether.node_forces(
                    st.node_pos, st.node_vel, node_wind, st.node_mass, st.node_area, md.c_cd[c],
                    md.c_start[c], st.chain_count[c], md.c_drag[c], md.rho, md.g, node_f,
                )
        # 3–5. Lift and drag; F = L + D + G + T_tail and M; translate and rotate each kite.
        for ki in range(k_n):
            if flying[ki]:
                _kite_loads(md, st, ki, dt, strip_wind, force, moment)
                kite.integrate(
                    ki, force, moment, md.k_mass, md.k_inertia, md.k_inv_inertia, st.kite_pos,
                    st.kite_vel, st.kite_quat, st.kite_omega, dt,
                )
        _integrate_chains(md, st, node_f, x_start, inv_m, dt, flying)
        # 6. Move the joints of the string and tails with the kite.
        _move_joints(md, st, inv_m, flying)
        _reel_reference(md, st, x_start, reeled)
        # 7. Shorten: T_string is the shortening's constraint force, applied to the kite. Lines
        # that touch are shortened together, held apart, and rub (physics.fight).
        _shorten(md, st, dt, inv_m, x_start, lam, work, active, flying, fx)
        # A segment weaker than its pull parts.
        _part_lines(md, st, flying, t + dt, dt)
        _finish_chains(md, st, x_start, dt, hand_vel, flying)
        _ground_contact(md, st, flying, t + dt)
        # 8. The invariants: reach, spar stress, a kite's speed and spin.
        _readouts(md, st, wf, t, every, True)
        st.t[0] = t + dt
        _invariants(md, st, 1)
        _check_flying(md, st, flying, v_limit, t + dt)
        if record:
            tr_t[it] = t + dt
            for ki in range(k_n):
                tr_tension[it, ki] = st.tension[ki]
                for a in range(3):
                    tr_force[it, ki, a] = st.hand_force[ki, a]
    # fmt: on


#: Passes of (loads → line pull) in :func:`evaluate`: the bow, and so the loads, depend on the
#: pull; the area ratio moves by < 1e-4 after the third pass at 15 m/s (a numerical choice).
EVALUATE_PASSES = 3


@nb.njit(cache=True, error_model="numpy")
def _evaluate(md, wf, st, which):
    """:func:`evaluate`'s compiled part, for the kites in ``which`` (K,) bool."""
    t = st.t[0]
    m_n = st.node_pos.shape[0]
    s_n = md.s_rect.shape[0]
    node_wind = np.zeros((m_n, 3))
    node_f = np.zeros((m_n, 3))
    strip_wind = np.zeros((s_n, 3))
    strip_pts = np.zeros((s_n, 3))
    _sample_wind(md, st, wf, t, node_wind, strip_pts, strip_wind, which)
    for c in range(md.c_start.shape[0]):
        if not which[md.c_kite[c]] or md.c_end0[c] != END_KITE:
            continue
        s0 = md.c_start[c]
        cnt = st.chain_count[c]
        tether.node_forces(
            st.node_pos,
            st.node_vel,
            node_wind,
            st.node_mass,
            st.node_area,
            md.c_cd[c],
            s0,
            cnt,
            md.c_drag[c],
            md.rho,
            md.g,
            node_f,
        )
        for a in range(3):
            st.chain_pull[c, a] = node_f[s0 : s0 + cnt, a].sum()
    force = np.zeros(3)
    moment = np.zeros(3)
    for ki in range(st.kite_pos.shape[0]):
        if not which[ki]:
            continue
        c = md.k_string[ki]
        s0 = md.c_start[c]
        top = s0 + st.chain_count[c] - 1
        ux = uy = uz = 0.0
        for _ in range(EVALUATE_PASSES):
            # dt = 0: the yaw damping's instantaneous moment (ω_z is 0 at a launch anyway).
            _kite_loads(md, st, ki, 0.0, strip_wind, force, moment)
            pull, ux, uy, uz = _held_pull(md, st, ki, top, force, moment)
            st.tension[ki] = pull
        pull = st.tension[ki]
        st.tension_peak[ki] = pull
        st.chain_pull[c, 0] = -pull * ux
        st.chain_pull[c, 1] = -pull * uy
        st.chain_pull[c, 2] = -pull * uz
        e = max(_seg_len(st.node_pos, s0), 1e-12)
        for a in range(3):
            st.hand_force[ki, a] = pull * (st.node_pos[s0 + 1, a] - st.node_pos[s0, a]) / e
    _readouts(md, st, wf, t, which, False)


@nb.njit(cache=True, error_model="numpy", inline="always")
def _held_pull(md, st, ki, top, force, moment):
    """The pull (N) of a rigid, taut line on kite ``ki`` at rest under ``force`` (3,) N world
    and ``moment`` (3,) N m body, and the line's outward unit vector at the bridle (toward the
    kite): what keeps the bridle from accelerating away from the hand. 0 for a slack line."""
    q = st.kite_quat[ki]
    b = md.k_bridle[ki]
    rw = np.empty(3)
    kite.rotate(q, b[0], b[1], b[2], rw)
    ux = st.kite_pos[ki, 0] + rw[0] - st.node_pos[top - 1, 0]
    uy = st.kite_pos[ki, 1] + rw[1] - st.node_pos[top - 1, 1]
    uz = st.kite_pos[ki, 2] + rw[2] - st.node_pos[top - 1, 2]
    e = math.sqrt(ux * ux + uy * uy + uz * uz)
    if e < 1e-12:
        return 0.0, 0.0, 0.0, 0.0
    ux /= e
    uy /= e
    uz /= e
    dx = st.kite_pos[ki, 0] + rw[0] - st.hand[ki, 0]
    dy = st.kite_pos[ki, 1] + rw[1] - st.hand[ki, 1]
    dz = st.kite_pos[ki, 2] + rw[2] - st.hand[ki, 2]
    if math.sqrt(dx * dx + dy * dy + dz * dz) < st.line_length[ki] * (1.0 - 1e-6):
        return 0.0, ux, uy, uz  # slack: a line does not push, and holds nothing until taut
    if st.cut_seg[ki] >= 0:
        return 0.0, ux, uy, uz  # a cut line holds nothing
    # The bridle's acceleration under the loads alone (at rest: no centripetal term).
    ia = md.k_inv_inertia[ki]
    w0 = ia[0, 0] * moment[0] + ia[0, 1] * moment[1] + ia[0, 2] * moment[2]
    w1 = ia[1, 0] * moment[0] + ia[1, 1] * moment[1] + ia[1, 2] * moment[2]
    w2 = ia[2, 0] * moment[0] + ia[2, 1] * moment[1] + ia[2, 2] * moment[2]
    a0, a1, a2 = kite.rotate3(
        q, w1 * b[2] - w2 * b[1], w2 * b[0] - w0 * b[2], w0 * b[1] - w1 * b[0]
    )
    m = md.k_mass[ki]
    out = (force[0] / m + a0) * ux + (force[1] / m + a1) * uy + (force[2] / m + a2) * uz
    if out <= 0.0:
        return 0.0, ux, uy, uz
    return out / kite.inverse_mass_at(q, b, ux, uy, uz, m, ia), ux, uy, uz


@nb.njit(cache=True, error_model="numpy", inline="always")
def _move_hands(md, st, frac, dt, hand_start, hand_end, hand_vel, reel_rate, flying, reeled):
    """Phase 1: the hand moves linearly over the block (``frac`` of the way this step) and holds
    the string's first node; a reel rate changes the segment at the hand, which splits in two when
    it grows past 1.5 segment lengths and merges with its neighbour below half of one.
    reeled: (K,) m out, the line let out (> 0) or taken in this step."""
    for ki in range(st.hand.shape[0]):
        reeled[ki] = 0.0
        for a in range(3):
            st.hand[ki, a] = hand_start[ki, a] + (hand_end[ki, a] - hand_start[ki, a]) * frac
        c = md.k_string[ki]
        n0 = md.c_start[c]
        if reel_rate[ki] != 0.0 and flying[ki] and st.cut_seg[ki] < 0:
            new_len = min(
                max(st.line_length[ki] + reel_rate[ki] * dt, md.c_len_min[c]), md.c_len_max[c]
            )
            # The hand's segment takes the change, a segment length at most per call of
            # _resegment, so a fast reel splits or merges as often as it needs.
            left = new_len - st.line_length[ki]
            reeled[ki] = left
            while left != 0.0:
                piece = max(min(left, 0.4 * md.c_seg[c]), -0.4 * md.c_seg[c])
                if st.seg_rest[n0] + piece <= 0.05 * md.c_seg[c]:
                    break  # fewest segments reached: the reel stops
                st.seg_rest[n0] += piece
                st.line_length[ki] += piece
                left -= piece
                _resegment(md, st, c)
            reeled[ki] -= left
        for a in range(3):
            st.node_pos[n0, a] = st.hand[ki, a]
            st.node_vel[n0, a] = hand_vel[ki, a]


@nb.njit(cache=True, error_model="numpy")
def _resegment(md, st, c):
    """Split or merge the hand segment of string ``c`` so every segment stays within half and one
    and a half segment lengths; node masses follow the rest lengths."""
    n0 = md.c_start[c]
    seg = md.c_seg[c]
    cnt = st.chain_count[c]
    r0 = st.seg_rest[n0]
    if r0 > 1.5 * seg and cnt < md.c_cap[c]:
        # New line leaves the reel: a node appears on the hand segment, seg from its far end.
        for i in range(n0 + cnt, n0 + 1, -1):
            for a in range(3):
                st.node_pos[i, a] = st.node_pos[i - 1, a]
                st.node_vel[i, a] = st.node_vel[i - 1, a]
            _move_segment(st, i - 1, i)
        # The far part of the old hand segment is the line that was out (it keeps its wear and
        # strength); the part at the hand is fresh line off the reel.
        _move_segment(st, n0, n0 + 1)
        st.seg_wear[n0] = 0.0
        st.seg_worn_by[n0] = -1
        st.seg_side_with[n0] = -1
        st.seg_strength[n0] = md.c_strength[c]
        f = (r0 - seg) / r0
        for a in range(3):
            st.node_pos[n0 + 1, a] = st.node_pos[n0, a] + f * (
                st.node_pos[n0 + 2, a] - st.node_pos[n0, a]
            )
            st.node_vel[n0 + 1, a] = st.node_vel[n0, a] + f * (
                st.node_vel[n0 + 2, a] - st.node_vel[n0, a]
            )
        st.seg_rest[n0] = r0 - seg
        st.seg_rest[n0 + 1] = seg
        st.chain_count[c] = cnt + 1
        _chain_masses(md, c, st.seg_rest, st.chain_count, st.node_mass, st.node_area)
    elif r0 < 0.5 * seg and cnt - 1 > md.c_min_seg[c]:
        # Line goes onto the reel: the node next to the hand goes with it. The merged segment is
        # as weak as the weaker of the two.
        r1 = st.seg_rest[n0 + 1]
        if st.seg_strength[n0 + 1] - st.seg_wear[n0 + 1] < st.seg_strength[n0] - st.seg_wear[n0]:
            _move_segment(st, n0 + 1, n0)
        for i in range(n0 + 1, n0 + cnt - 1):
            for a in range(3):
                st.node_pos[i, a] = st.node_pos[i + 1, a]
                st.node_vel[i, a] = st.node_vel[i + 1, a]
            _move_segment(st, i + 1, i)
        st.seg_rest[n0] = r0 + r1
        st.chain_count[c] = cnt - 1
        _chain_masses(md, c, st.seg_rest, st.chain_count, st.node_mass, st.node_area)
    else:
        # Only the two nodes beside the hand segment change mass.
        mu, w = md.c_mu[c], md.c_width[c]
        h0 = 0.5 * r0
        h1 = 0.5 * (r0 + st.seg_rest[n0 + 1]) if cnt > 2 else 0.5 * r0
        st.node_mass[n0] = mu * h0
        st.node_area[n0] = w * h0
        st.node_mass[n0 + 1] = mu * h1
        st.node_area[n0 + 1] = w * h1


@nb.njit(cache=True, error_model="numpy", inline="always")
def _move_segment(st, src, dst):
    """Segment row ``src``'s rest length, wear and strength to row ``dst`` (the line's material
    moves with its rows as line comes off or goes onto the reel)."""
    st.seg_rest[dst] = st.seg_rest[src]
    st.seg_wear[dst] = st.seg_wear[src]
    st.seg_worn_by[dst] = st.seg_worn_by[src]
    st.seg_strength[dst] = st.seg_strength[src]
    st.seg_tension[dst] = st.seg_tension[src]
    st.seg_load[dst] = st.seg_load[src]
    st.seg_side_with[dst] = st.seg_side_with[src]
    st.seg_side_at[dst] = st.seg_side_at[src]
    for a in range(3):
        st.seg_side[dst, a] = st.seg_side[src, a]


@nb.njit(cache=True, error_model="numpy", inline="always")
def _sample_wind(md, st, wf, t, node_wind, strip_pts, strip_wind, flying):
    """The wind (m/s) at every mass in use and at every strip's centre (world frame), sampled a
    chain (or a kite's strips) at a time."""
    p = np.empty(3)
    for c in range(md.c_start.shape[0]):
        if not flying[md.c_kite[c]]:
            continue
        s0 = md.c_start[c]
        s1 = s0 + st.chain_count[c]
        wind.sample_field_into(wf, st.node_pos[s0:s1], t, node_wind[s0:s1])
    for ki in range(st.kite_pos.shape[0]):
        if not flying[ki]:
            continue
        q = st.kite_quat[ki]
        a0, a1 = md.k_strip0[ki], md.k_strip1[ki]
        for s in range(a0, a1):
            r = md.s_rect[s]
            kite.rotate(q, 0.5 * (r[0] + r[2]), 0.5 * (r[1] + r[3]), 0.0, p)
            for a in range(3):
                strip_pts[s, a] = st.kite_pos[ki, a] + p[a]
        wind.sample_field_into(wf, strip_pts[a0:a1], t, strip_wind[a0:a1])


@nb.njit(cache=True, error_model="numpy", inline="always")
def _kite_loads(md, st, ki, dt, strip_wind, force, moment):
    """Phases 3–4 for kite ``ki``: lift and drag of its strips, gravity, tails, yaw damping.

    force: (3,) N world out; moment: (3,) N m body out (about the CG).
    """
    q = st.kite_quat[ki]
    ei = md.k_bow_ei[ki]
    span = md.k_bow_span[ki]
    p_line = st.tension[ki]
    # Eq. 6's centre deflection P l³/(48 E I), clamped at BOW_LIMIT·l where small-deflection
    # theory stops holding; a broken spar no longer holds the sail and sags to that limit.
    if st.spar_broken[ki] or p_line * span**3 > BOW_LIMIT * span * 48.0 * ei:
        d0, ratio = kite.bow(1.0, span, span**3 / (48.0 * BOW_LIMIT * span))
    else:
        d0, ratio = kite.bow(p_line, span, ei)
    st.area_ratio[ki] = ratio
    st.bow[ki] = d0
    vb0, vb1, vb2 = kite.rotate_inv3(q, st.kite_vel[ki, 0], st.kite_vel[ki, 1], st.kite_vel[ki, 2])
    w = st.kite_omega[ki]
    fb0 = fb1 = fb2 = 0.0  # body-frame aero force
    mb0 = mb1 = mb2 = 0.0
    u = np.empty(3)
    f = np.empty(3)
    p = np.empty(3)
    for s in range(md.k_strip0[ki], md.k_strip1[ki]):
        x0, y0, x1, y1 = md.s_rect[s, 0], md.s_rect[s, 1], md.s_rect[s, 2], md.s_rect[s, 3]
        wb0, wb1, wb2 = kite.rotate_inv3(q, strip_wind[s, 0], strip_wind[s, 1], strip_wind[s, 2])
        # First pass at the centroid finds the working point; the second takes the flow there,
        # so that pitch and roll rates change the local angle of attack (aerodynamic damping).
        px, py = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
        for _ in range(2):
            u[0] = wb0 - vb0 + w[2] * py
            u[1] = wb1 - vb1 - w[2] * px
            u[2] = wb2 - vb2 - (w[0] * py - w[1] * px)
            aero.strip_force(
                u,
                md.s_plane[s],
                x0,
                y0,
                x1,
                y1,
                ratio,
                md.rho,
                md.model,
                md.table,
                md.r_table,
                f,
                p,
            )
            px, py = p[0], p[1]
        if md.s_plane[s] == aero.PLANE_PITCH:
            fb1 += f[1]
            fb2 += f[2]
            # r × F with r = (px, py, 0), F = (0, f1, f2): keep pitch (x) and yaw (z) parts.
            mb0 += py * f[2]
            mb2 += px * f[1]
        else:
            fb0 += f[0]  # side force from the roll plane
            mb1 += -px * f[2]  # roll moment
            mb2 += -py * f[0]
    f0, f1, f2 = kite.rotate3(q, fb0, fb1, fb2)
    st.aero_force[ki, 0] = f0
    st.aero_force[ki, 1] = f1
    st.aero_force[ki, 2] = f2
    force[0] = f0
    force[1] = f1
    force[2] = f2 - md.k_mass[ki] * md.g
    # Kite-held chain ends (tails) pull at their attachment points (tension taken before their
    # shortening, last step).
    for c in range(md.c_start.shape[0]):
        if md.c_kite[c] != ki or md.c_end0[c] != END_KITE:
            continue
        cp = st.chain_pull[c]
        force[0] += cp[0]
        force[1] += cp[1]
        force[2] += cp[2]
        g0, g1, g2 = kite.rotate_inv3(q, cp[0], cp[1], cp[2])
        a = md.c_attach[c]
        mb0 += a[1] * g2 - a[2] * g1
        mb1 += a[2] * g0 - a[0] * g2
        mb2 += a[0] * g1 - a[1] * g0
    # Artificial yaw damping (paper §3.3): a flat plate has no aerodynamic yaw moment. Taken
    # implicitly in ω_z (z is a principal axis of any flat kite), so no damping value can make
    # the step unstable: M = −c ω_z / (1 + c dt / I_zz).
    c_psi = md.k_yaw_damping[ki]
    mb2 -= c_psi * w[2] / (1.0 + c_psi * dt / md.k_inertia[ki, 2, 2])
    moment[0] = mb0
    moment[1] = mb1
    moment[2] = mb2


@nb.njit(cache=True, error_model="numpy", inline="always")
def _integrate_chains(md, st, node_f, x_start, inv_m, dt, flying):
    """Phase 5 for the chains' masses: one semi-implicit Euler step each (tether.integrate_free),
    chain by chain over the rows in use."""
    for c in range(md.c_start.shape[0]):
        if flying[md.c_kite[c]]:
            tether.integrate_free(
                st.node_pos,
                st.node_vel,
                node_f,
                st.node_mass,
                x_start,
                inv_m,
                dt,
                md.c_start[c],
                st.chain_count[c],
            )


@nb.njit(cache=True, error_model="numpy", inline="always")
def _move_joints(md, st, inv_m, flying):
    """Phase 6: a kite-held end sits on its point of the kite (the string's top node on the
    bridle, a tail's first node on its attachment), the hand holds the string's first node.
    Held nodes are pinned (inverse mass 0); the bridle gets the kite's in the projection."""
    tmp = np.empty(3)
    for c in range(md.c_start.shape[0]):
        ki = md.c_kite[c]
        if not flying[ki]:
            continue
        s0 = md.c_start[c]
        top = s0 + st.chain_count[c] - 1
        for end, n in ((md.c_end0[c], s0), (md.c_end1[c], top)):
            if end == END_FREE:
                continue
            inv_m[n] = 0.0
            if end == END_HAND:
                for a in range(3):
                    st.node_pos[n, a] = st.hand[ki, a]
            else:
                a3 = md.c_attach[c]
                kite.rotate(st.kite_quat[ki], a3[0], a3[1], a3[2], tmp)
                for a in range(3):
                    st.node_pos[n, a] = st.kite_pos[ki, a] + tmp[a]


@nb.njit(cache=True, error_model="numpy", inline="always")
def _reel_reference(md, st, x_start, reeled):
    """Line that goes through the hand onto the reel (or off it) is not stretched: the damper of
    the hand's segment acts on the material's strain rate, so its reference motion moves the
    hand's start point by the reeled length along the segment (only the damping term reads it;
    the hand's node takes the hand's velocity)."""
    for ki in range(st.hand.shape[0]):
        if reeled[ki] == 0.0:
            continue
        n0 = md.c_start[md.k_string[ki]]
        ex = st.node_pos[n0 + 1, 0] - st.node_pos[n0, 0]
        ey = st.node_pos[n0 + 1, 1] - st.node_pos[n0, 1]
        ez = st.node_pos[n0 + 1, 2] - st.node_pos[n0, 2]
        e = math.sqrt(ex * ex + ey * ey + ez * ez)
        if e > 1e-12:
            x_start[n0, 0] = st.node_pos[n0, 0] - reeled[ki] * ex / e
            x_start[n0, 1] = st.node_pos[n0, 1] - reeled[ki] * ey / e
            x_start[n0, 2] = st.node_pos[n0, 2] - reeled[ki] * ez / e


class FightScratch(NamedTuple):
    """Line-on-line contact's scratch for one advance() call (K kites, M node rows, C chains,
    P = physics.fight.coupled.MAX_CONTACTS). Lines: rows (M,) segment rows, seg0 (K + 1,),
    line_kite (K,), props (3, K) radius m / friction / abrasiveness 1/m, box (2, M, 3), pairs.
    Contacts: node (P, 4), s, t, r, fric (P,), n (P, 3), line (P, 2), dirs (3P, 3), mu (3P,).
    Coupled solve: lam_rows (M,), work (8, M), active (M,), ycol (3P, M), touched (M,) bool,
    ch_of (M,) int.
    Pieces: piece (2C, 5) int start / count / low end / high end / chain, held (2C, 4) w_eff and
    the bridle's start position, ch (2, 2C) int, chp (2, 2C) compliance / damping. Read-outs:
    push (M, 3) N, force (K,) N, pair_force (K, K) N, worn (M,) int, rubbing (K, K) N m."""

    rows: np.ndarray
    seg0: np.ndarray
    line_kite: np.ndarray
    props: np.ndarray
    box: np.ndarray
    pairs: np.ndarray
    node: np.ndarray
    s: np.ndarray
    t: np.ndarray
    r: np.ndarray
    fric: np.ndarray
    n: np.ndarray
    line: np.ndarray
    dirs: np.ndarray
    mu: np.ndarray
    lam_rows: np.ndarray
    work: np.ndarray
    active: np.ndarray
    ycol: np.ndarray
    touched: np.ndarray
    ch_of: np.ndarray
    piece: np.ndarray
    held: np.ndarray
    ch: np.ndarray
    chp: np.ndarray
    push: np.ndarray
    force: np.ndarray
    pair_force: np.ndarray
    worn: np.ndarray
    rubbing: np.ndarray


@nb.njit(cache=True, error_model="numpy")
def _fight_scratch(k_n, m_n, c_n):
    cap = fight_coupled.MAX_CONTACTS
    return FightScratch(
        np.zeros(m_n, dtype=np.int64),
        np.zeros(k_n + 1, dtype=np.int64),
        np.zeros(k_n, dtype=np.int64),
        np.zeros((3, k_n)),
        np.zeros((2, m_n, 3)),
        np.zeros((fight_contact.MAX_PAIRS, 2), dtype=np.int64),
        np.zeros((cap, 4), dtype=np.int64),
        np.zeros(cap),
        np.zeros(cap),
        np.zeros(cap),
        np.zeros(cap),
        np.zeros((cap, 3)),
        np.zeros((cap, 2), dtype=np.int64),
        np.zeros((3 * cap, 3)),
        np.zeros(3 * cap),
        np.zeros(m_n),
        np.zeros((8, m_n)),
        np.zeros(m_n, dtype=np.bool_),
        np.empty((3 * cap, m_n)),
        np.zeros(m_n, dtype=np.bool_),
        np.zeros(m_n, dtype=np.int64),
        np.zeros((2 * c_n, 5), dtype=np.int64),
        np.zeros((2 * c_n, 4)),
        np.zeros((2, 2 * c_n), dtype=np.int64),
        np.zeros((2, 2 * c_n)),
        np.zeros((m_n, 3)),
        np.zeros(k_n),
        np.zeros((k_n, k_n)),
        np.full(m_n, -1, dtype=np.int64),
        np.zeros((k_n, k_n)),
    )


@nb.njit(cache=True, error_model="numpy", inline="always")
def _shorten(md, st, dt, inv_m, x_start, lam, work, active, flying, fx):
    """Phase 7: every chain of a flying kite, or each piece of a cut string (the hand's piece, up
    to the parted segment, and the kite's), is projected onto its segment lengths. A bridle end
    moves in the projection with the kite's effective mass along the top segment, and its
    displacement is applied to the kite as an impulse (action and reaction in one solve); a
    pinned kite end's pull acts next step. Tensions at both ends come from the multipliers.

    Lines of different kites that touch (physics.fight.contact.detect, on the masses' new
    positions) are projected together with their contacts (physics.fight.coupled), and rub
    (physics.fight.contact.rub: wear, contact_force, contact_with)."""
    n_ct = _find_contacts(md, st, x_start, inv_m, flying, fx) if md.line_contact else 0
    n_pc = 0
    for c in range(md.c_start.shape[0]):
        ki = md.c_kite[c]
        if not flying[ki]:
            continue
        s0 = md.c_start[c]
        cnt = st.chain_count[c]
        cut = st.cut_seg[ki] if md.c_kind[c] == tether.KIND_STRING else -1
        if cut < 0:
            n_pc = _add_piece(fx.piece, n_pc, s0, cnt, 1, 1, c)
        else:
            st.seg_tension[s0 + cut] = 0.0
            n_pc = _add_piece(fx.piece, n_pc, s0, cut + 1, 1, 0, c)
            n_pc = _add_piece(fx.piece, n_pc, s0 + cut + 1, cnt - cut - 1, 0, 1, c)
    m = 0
    for i in range(n_pc):
        s0, cnt, low, high, c = _piece(fx.piece, i)
        involved = False
        if n_ct > 0:
            for r in range(s0, s0 + cnt):
                involved = involved or fx.touched[r]
        if not involved:
            _project_piece(md, st, c, s0, cnt, low, high, dt, inv_m, x_start, lam, work, active)
            continue
        # Touching: projected below, with the others it touches and the contacts.
        fx.piece[m, :] = fx.piece[i, :]
        _piece_pre(md, st, c, s0, cnt, high, inv_m, fx.held[m])
        fx.ch[0, m] = s0
        fx.ch[1, m] = cnt
        fx.chp[0, m] = md.c_compliance[c] / (dt * dt)
        fx.chp[1, m] = md.c_damping[c] / dt
        m += 1
    if m > 0:
        iters = fight_coupled.project(
            st.node_pos,
            inv_m,
            st.seg_rest,
            x_start,
            fx.ch[0, :m],
            fx.ch[1, :m],
            fx.chp[0, :m],
            fx.chp[1, :m],
            min(md.iterations, fight_coupled.MAX_ITERATIONS),
            md.tol,
            fx.node,
            fx.s,
            fx.t,
            fx.n,
            fx.r,
            fx.fric,
            n_ct,
            fx.dirs,
            fx.lam_rows,
            fx.mu,
            fx.work,
            fx.active,
            fx.ycol,
            fx.ch_of,
        )
        st.projection_iters[0] = max(st.projection_iters[0], iters)
        for i in range(m):
            s0, cnt, low, high, c = _piece(fx.piece, i)
            _piece_post(md, st, c, s0, cnt, low, high, dt, fx.lam_rows[s0:], fx.held[i])
    if n_ct > 0:
        _rub(md, st, x_start, dt, n_ct, fx)
    for p in range(n_ct):
        for q in range(4):
            fx.touched[fx.node[p, q]] = False


@nb.njit(cache=True, error_model="numpy", inline="always")
def _piece(piece, i):
    """Piece i's (first row, nodes, holds the low end, holds the high end, chain)."""
    return piece[i, 0], piece[i, 1], piece[i, 2] == 1, piece[i, 3] == 1, piece[i, 4]


@nb.njit(cache=True, error_model="numpy", inline="always")
def _add_piece(piece, n, s0, cnt, low, high, c):
    piece[n, 0] = s0
    piece[n, 1] = cnt
    piece[n, 2] = low
    piece[n, 3] = high
    piece[n, 4] = c
    return n + 1


@nb.njit(cache=True, error_model="numpy", inline="always")
def _find_contacts(md, st, x_start, inv_m, flying, fx):
    """The strings of the flying kites as lines of segments (a cut string without its parted
    segment), and the contacts between them now (physics.fight.contact.detect); marks the
    touched rows. Returns the number of contacts."""
    n_lines = 0
    k = 0
    for ki in range(st.kite_pos.shape[0]):
        st.contact_force[ki] = 0.0
        st.contact_with[ki] = -1
        if not flying[ki]:
            continue
        c = md.k_string[ki]
        s0 = md.c_start[c]
        cnt = st.chain_count[c]
        fx.seg0[n_lines] = k
        fx.line_kite[n_lines] = ki
        fx.props[0, n_lines] = 0.5 * md.c_width[c]
        fx.props[1, n_lines] = md.c_friction[c]
        fx.props[2, n_lines] = md.c_abrasive[c]
        for i in range(cnt - 1):
            if i != st.cut_seg[ki]:
                fx.rows[k] = s0 + i
                k += 1
        n_lines += 1
    fx.seg0[n_lines] = k
    if n_lines < 2:
        return 0
    n_ct, _ = fight_contact.detect(
        st.node_pos,
        x_start,
        inv_m,
        fx.rows[:k],
        fx.seg0[: n_lines + 1],
        fx.props[0, :n_lines],
        CONTACT_MARGIN,
        fx.box[0],
        fx.box[1],
        fx.pairs,
        fx.node,
        fx.s,
        fx.t,
        fx.n,
        fx.r,
        fx.line,
        st.seg_side,
        st.seg_side_with,
        st.seg_side_at,
        fx.line_kite[:n_lines],
        st.t[0],
    )
    for p in range(n_ct):
        la, lb = fx.line[p, 0], fx.line[p, 1]
        fx.fric[p] = math.sqrt(fx.props[1, la] * fx.props[1, lb])
        for q in range(4):
            fx.touched[fx.node[p, q]] = True
    return n_ct


@nb.njit(cache=True, error_model="numpy", inline="always")
def _rub(md, st, x_start, dt, n_ct, fx):
    """Wear and the contact read-outs after the coupled projection (physics.fight.contact.rub)."""
    k_n = st.kite_pos.shape[0]
    for a in range(k_n):
        fx.force[a] = 0.0
        for b in range(k_n):
            fx.pair_force[a, b] = 0.0
    for p in range(n_ct):
        for q in range(4):
            fx.worn[fx.node[p, q]] = -1
    fight_contact.rub(
        st.node_pos,
        x_start,
        fx.node,
        fx.s,
        fx.t,
        fx.n,
        fx.line,
        fx.mu,
        fx.dirs,
        n_ct,
        fx.props[2],
        dt,
        st.seg_wear,
        fx.worn,
        fx.push,
        fx.force,
        fx.pair_force,
        fx.rubbing,
    )
    for p in range(n_ct):
        for q in (0, 2):
            r = fx.node[p, q]
            if fx.worn[r] >= 0:
                st.seg_worn_by[r] = fx.line_kite[fx.worn[r]]
    for a in range(k_n):
        if fx.force[a] <= 0.0:
            continue
        ki = fx.line_kite[a]
        st.contact_force[ki] = fx.force[a]
        best = 0.0
        for b in range(k_n):
            if fx.pair_force[a, b] > best:
                best = fx.pair_force[a, b]
                st.contact_with[ki] = fx.line_kite[b]


@nb.njit(cache=True, error_model="numpy", inline="always")
def _project_piece(md, st, c, s0, cnt, low_end, high_end, dt, inv_m, x_start, lam, work, active):
    """Project rows s0 .. s0 + cnt of chain ``c`` (all of it, or one piece of a cut string) on
    its own; ``low_end`` / ``high_end``: the piece holds the chain's first / last node and so
    its end's coupling (hand or kite end below, bridle above)."""
    held = np.zeros(4)
    _piece_pre(md, st, c, s0, cnt, high_end, inv_m, held)
    if cnt >= 2:
        iters = tether.project_chain(
            st.node_pos,
            inv_m,
            s0,
            cnt,
            st.seg_rest,
            md.iterations,
            md.tol,
            lam,
            md.c_compliance[c] / (dt * dt),
            md.c_damping[c] / dt,
            x_start,
            work,
            active,
        )
        st.projection_iters[0] = max(st.projection_iters[0], iters)
    _piece_post(md, st, c, s0, cnt, low_end, high_end, dt, lam, held)


@nb.njit(cache=True, error_model="numpy", inline="always")
def _piece_pre(md, st, c, s0, cnt, high_end, inv_m, held):
    """Before a piece's projection: its bridle end (if it holds it) moves with the kite's
    effective mass along the top segment. held (4,) out: that inverse mass (1/kg; 0 for none)
    and the bridle node's position (m) before the projection."""
    held[0] = 0.0
    if not (high_end and md.c_end1[c] == END_BRIDLE) or cnt < 2:
        return
    ki = md.c_kite[c]
    top = s0 + cnt - 1
    ux = st.node_pos[top - 1, 0] - st.node_pos[top, 0]
    uy = st.node_pos[top - 1, 1] - st.node_pos[top, 1]
    uz = st.node_pos[top - 1, 2] - st.node_pos[top, 2]
    ln = math.sqrt(ux * ux + uy * uy + uz * uz)
    if ln > 1e-12:
        ux /= ln
        uy /= ln
        uz /= ln
    w_eff = kite.inverse_mass_at(
        st.kite_quat[ki], md.c_attach[c], ux, uy, uz, md.k_mass[ki], md.k_inv_inertia[ki]
    )
    inv_m[top] = w_eff
    held[0] = w_eff
    held[1] = st.node_pos[top, 0]
    held[2] = st.node_pos[top, 1]
    held[3] = st.node_pos[top, 2]


@nb.njit(cache=True, error_model="numpy", inline="always")
def _piece_post(md, st, c, s0, cnt, low_end, high_end, dt, lam, held):
    """After a piece's projection (its multipliers ``lam`` from the piece's first segment): the
    segments' tensions, the bridle's impulse on the kite and the string's tension there, the
    pull on the hand or on a kite-held end."""
    ki = md.c_kite[c]
    top = s0 + cnt - 1
    bridle = high_end and md.c_end1[c] == END_BRIDLE
    if cnt < 2:
        # A piece of one node holds no segment: nothing pulls on what holds it.
        if bridle:
            st.tension[ki] = 0.0
            for a in range(3):
                st.chain_pull[c, a] = 0.0
        if low_end and md.c_end0[c] == END_HAND:
            for a in range(3):
                st.hand_force[ki, a] = 0.0
        return
    if md.c_kind[c] == tether.KIND_STRING:
        for j in range(cnt - 1):
            st.seg_tension[s0 + j] = tether.segment_tension(
                float(lam[j]), st.seg_rest[s0 + j], _seg_len(st.node_pos, s0 + j), dt
            )
    if bridle:
        w_eff = held[0]
        jx = (st.node_pos[top, 0] - held[1]) / (w_eff * dt)
        jy = (st.node_pos[top, 1] - held[2]) / (w_eff * dt)
        jz = (st.node_pos[top, 2] - held[3]) / (w_eff * dt)
        kite.apply_impulse(
            ki,
            jx,
            jy,
            jz,
            md.c_attach[c],
            md.k_mass[ki],
            md.k_inv_inertia[ki],
            st.kite_pos,
            st.kite_vel,
            st.kite_quat,
            st.kite_omega,
            dt,
        )
        st.chain_pull[c, 0] = jx / dt
        st.chain_pull[c, 1] = jy / dt
        st.chain_pull[c, 2] = jz / dt
        e = _seg_len(st.node_pos, top - 1)
        st.tension[ki] = tether.segment_tension(float(lam[cnt - 2]), st.seg_rest[top - 1], e, dt)
        st.tension_peak[ki] = max(st.tension_peak[ki], st.tension[ki])
    if low_end and md.c_end0[c] == END_HAND:
        tether.end_pull(st.node_pos, lam, s0, st.seg_rest[s0], dt, st.hand_force[ki])
    elif low_end and md.c_end0[c] == END_KITE:
        tether.end_pull(st.node_pos, lam, s0, st.seg_rest[s0], dt, st.chain_pull[c])


@nb.njit(cache=True, error_model="numpy", inline="always")
def _part_lines(md, st, flying, t, dt):
    """A string segment whose strength less its wear is below the load it carries (or is gone)
    parts: the line is cut there at ``t`` s (the most overloaded segment, if several). The load
    is the segment's tension averaged over PART_SECONDS (seg_load): a line parts under a pull
    it carries, not under one step's spike (a line going taut round another line's crossing
    answers with one; fibres take milliseconds to fail)."""
    keep = math.exp(-dt / PART_SECONDS)
    for ki in range(st.kite_pos.shape[0]):
        if not flying[ki]:
            continue
        c = md.k_string[ki]
        s0 = md.c_start[c]
        for r in range(s0, s0 + st.chain_count[c] - 1):
            st.seg_load[r] = keep * st.seg_load[r] + (1.0 - keep) * st.seg_tension[r]
    for ki in range(st.kite_pos.shape[0]):
        if not flying[ki] or st.cut_seg[ki] >= 0:
            continue
        c = md.k_string[ki]
        s0 = md.c_start[c]
        best = fight_contact.weakest(
            st.seg_strength, st.seg_wear, st.seg_load, s0, st.chain_count[c] - 1
        )
        if best >= 0:
            st.cut_seg[ki] = best
            st.cut_at[ki] = t
            r = s0 + best
            st.cut_by[ki] = st.seg_worn_by[r] if st.seg_wear[r] > 0.0 else -1


@nb.njit(cache=True, error_model="numpy", inline="always")
def _finish_chains(md, st, x_start, dt, hand_vel, flying):
    """Velocities from the projected positions (Goldenthal et al.); the hand's node moves with
    the hand."""
    for c in range(md.c_start.shape[0]):
        ki = md.c_kite[c]
        if not flying[ki]:
            continue
        s0 = md.c_start[c]
        tether.velocities_from_positions(
            st.node_pos, st.node_vel, x_start, dt, s0, st.chain_count[c]
        )
        if md.c_end0[c] == END_HAND:
            for a in range(3):
                st.node_vel[s0, a] = hand_vel[ki, a]


@nb.njit(cache=True, error_model="numpy", inline="always")
def _seg_len(pos, a):
    return math.sqrt(
        (pos[a + 1, 0] - pos[a, 0]) ** 2
        + (pos[a + 1, 1] - pos[a, 1]) ** 2
        + (pos[a + 1, 2] - pos[a, 2]) ** 2
    )


@nb.njit(cache=True, error_model="numpy", inline="always")
def _ground_normal(h, meta, x, y):
    """Ground height (m) at world (x, y) m and the unit normal out of it there: the bilinear
    map's own slope (the normal is (0, 0, 1) on flat ground and past the map's edge, where the
    ground continues level), as :func:`_ground`."""
    nx, ny = h.shape
    c, s = meta[4], meta[5]
    ux = (c * x + s * y - meta[0]) / meta[2]
    uy = (-s * x + c * y - meta[1]) / meta[3]
    fx = min(max(ux, 0.0), nx - 1.0)
    fy = min(max(uy, 0.0), ny - 1.0)
    i = min(int(fx), nx - 2)
    j = min(int(fy), ny - 2)
    tx = fx - i
    ty = fy - j
    h00, h10, h01, h11 = h[i, j], h[i + 1, j], h[i, j + 1], h[i + 1, j + 1]
    z = h00 * (1 - tx) * (1 - ty) + h10 * tx * (1 - ty) + h01 * (1 - tx) * ty + h11 * tx * ty
    # The slope in the map's frame (0 where the map is clamped), turned back into the world.
    gx = ((h10 - h00) * (1 - ty) + (h11 - h01) * ty) / meta[2] if 0.0 < ux < nx - 1.0 else 0.0
    gy = ((h01 - h00) * (1 - tx) + (h11 - h10) * tx) / meta[3] if 0.0 < uy < ny - 1.0 else 0.0
    wx = c * gx - s * gy
    wy = s * gx + c * gy
    n = math.sqrt(wx * wx + wy * wy + 1.0)
    return z, -wx / n, -wy / n, 1.0 / n


@nb.njit(cache=True, error_model="numpy", inline="always")
def _ground_contact(md, st, flying, t):
    """The ground holds up what lies on it (physics.contact): a string or tail mass below it goes
    back onto it; a kite touches it at the corners of its sail's hull, is lifted out by its
    deepest point and gets the ground's impulses there (no bounce, Coulomb friction), so it rests,
    slides, tips or takes off as its loads decide. ``state.crashed`` says whether the kite touches
    the ground at the end of this step (``t`` s); a touchdown is counted when it did not before.
    Ends held by the hand or a kite move with them and are left alone."""
    for c in range(md.c_start.shape[0]):
        if not flying[md.c_kite[c]]:
            continue
        s0 = md.c_start[c]
        lo = s0 + (0 if md.c_end0[c] == END_FREE else 1)
        hi = s0 + st.chain_count[c] - (0 if md.c_end1[c] == END_FREE else 1)
        for n in range(lo, hi):
            if st.node_pos[n, 2] >= md.ground_top:
                continue  # above the highest ground: no contact, no interpolation
            x, y = st.node_pos[n, 0], st.node_pos[n, 1]
            ground, nx, ny, nz = _ground_normal(md.ground_h, md.ground_meta, x, y)
            if st.node_pos[n, 2] < ground:
                contact.node(st.node_pos, st.node_vel, n, ground, nx, ny, nz, md.mu)
    tmp = np.empty(3)
    for ki in range(st.kite_pos.shape[0]):
        if not flying[ki]:
            continue  # a tumbled kite is frozen as it was
        was = st.crashed[ki]
        st.crashed[ki] = False
        if st.kite_pos[ki, 2] - md.k_contact_reach[ki] >= md.ground_top:
            continue
        q = st.kite_quat[ki]
        a0, a1 = md.k_contact0[ki], md.k_contact1[ki]
        touching = np.zeros(a1 - a0, dtype=np.bool_)
        rise = 0.0
        for j in range(a0, a1):
            r = md.contact_pts[j]
            kite.rotate(q, r[0], r[1], r[2], tmp)
            z = st.kite_pos[ki, 2] + tmp[2]
            if z >= md.ground_top:
                continue
            depth = (
                _ground(
                    md.ground_h,
                    md.ground_meta,
                    st.kite_pos[ki, 0] + tmp[0],
                    st.kite_pos[ki, 1] + tmp[1],
                )
                - z
            )
            if depth > 0.0:
                touching[j - a0] = True
                rise = max(rise, depth)
        count = 0
        for i in range(a1 - a0):
            if touching[i]:
                count += 1
        if count == 0:
            continue
        # Out of the ground by the deepest point (straight up; the velocity is not changed, so
        # the correction adds no energy beyond undoing the step's sinking).
        st.kite_pos[ki, 2] += rise
        levers = np.empty((count, 3))
        normals = np.empty((count, 3))
        i = 0
        for j in range(a0, a1):
            if not touching[j - a0]:
                continue
            r = md.contact_pts[j]
            kite.rotate(q, r[0], r[1], r[2], tmp)
            for a in range(3):
                levers[i, a] = r[a]
            _, normals[i, 0], normals[i, 1], normals[i, 2] = _ground_normal(
                md.ground_h,
                md.ground_meta,
                st.kite_pos[ki, 0] + tmp[0],
                st.kite_pos[ki, 1] + tmp[1],
            )
            i += 1
        contact.body(
            ki,
            levers,
            normals,
            count,
            md.mu,
            md.k_mass[ki],
            md.k_inv_inertia[ki],
            st.kite_quat,
            st.kite_vel,
            st.kite_omega,
        )
        st.crashed[ki] = True
        st.ground_at[ki] = t
        if not was:
            st.touchdowns[ki] += 1
            st.landed_at[ki] = t


@nb.njit(cache=True, error_model="numpy", inline="always")
def _readouts(md, st, wf, t, which, judge):
    """Airspeed, centreline angle of attack and lift (the aerodynamic force normal to the flow)
    at the CG of each kite in ``which`` (K,) bool; the bowing spar's bending stress, which breaks
    it when ``judge``. A tumbled kite is frozen and feels no force, but its airspeed and α are
    still those of the wind on it now."""
    tmp = np.empty(3)
    for ki in range(st.kite_pos.shape[0]):
        if not which[ki]:
            continue
        wind.sample_field_point(
            wf, st.kite_pos[ki, 0], st.kite_pos[ki, 1], st.kite_pos[ki, 2], t, tmp
        )
        for a in range(3):
            tmp[a] -= st.kite_vel[ki, a]
        u0, u1, u2 = kite.rotate_inv3(st.kite_quat[ki], tmp[0], tmp[1], tmp[2])
        st.airspeed[ki] = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
        # In still air there is no angle of attack; read 0 rather than atan2(0, -0) = 180°.
        st.alpha[ki] = math.atan2(u2, -u1) if st.airspeed[ki] > 1e-9 else 0.0
        if st.kite_status[ki] != KITE_FLYING:
            continue
        uu = tmp[0] ** 2 + tmp[1] ** 2 + tmp[2] ** 2
        fa = st.aero_force[ki]
        fu = fa[0] * tmp[0] + fa[1] * tmp[1] + fa[2] * tmp[2]
        for a in range(3):
            st.lift[ki, a] = fa[a] - (fu / uu * tmp[a] if uu > 1e-18 else 0.0)
        st.spar_stress[ki] = md.k_bow_z[ki] * st.tension[ki]
        if judge and not st.spar_broken[ki] and st.spar_stress[ki] > md.k_bow_strength[ki]:
            st.spar_broken[ki] = True
            st.spar_broke_at[ki] = t + 0.0


@nb.njit(cache=True, error_model="numpy", inline="always")
def _invariants(md, st, enforce):
    """Each kite's reach (bridle-to-hand distance over the line's rest length). With ``enforce``,
    a kite beyond (1 + stretch_bound) is moved back onto that sphere and its outward speed removed;
    every such step is counted (a sound flight has none)."""
    tmp = np.empty(3)
    for ki in range(st.kite_pos.shape[0]):
        b = md.k_bridle[ki]
        kite.rotate(st.kite_quat[ki], b[0], b[1], b[2], tmp)
        dx = st.kite_pos[ki, 0] + tmp[0] - st.hand[ki, 0]
        dy = st.kite_pos[ki, 1] + tmp[1] - st.hand[ki, 1]
        dz = st.kite_pos[ki, 2] + tmp[2] - st.hand[ki, 2]
        d = math.sqrt(dx * dx + dy * dy + dz * dz)
        length = st.line_length[ki]
        r = d / length
        limit = 1.0 + md.stretch_bound
        free = st.cut_seg[ki] >= 0  # a cut line holds the kite no longer
        if enforce and r > limit and st.kite_status[ki] == KITE_FLYING and d > 0.0 and not free:
            st.reach_clamps[ki] += 1
            shift = (d - limit * length) / d
            ux, uy, uz = dx / d, dy / d, dz / d
            st.kite_pos[ki, 0] -= shift * dx
            st.kite_pos[ki, 1] -= shift * dy
            st.kite_pos[ki, 2] -= shift * dz
            vr = st.kite_vel[ki, 0] * ux + st.kite_vel[ki, 1] * uy + st.kite_vel[ki, 2] * uz
            if vr > 0.0:
                st.kite_vel[ki, 0] -= vr * ux
                st.kite_vel[ki, 1] -= vr * uy
                st.kite_vel[ki, 2] -= vr * uz
            r = limit
        st.reach[ki] = r
        st.reach_max[ki] = max(st.reach_max[ki], r)


@nb.njit(cache=True, error_model="numpy", inline="always")
def _check_flying(md, st, flying, v_limit, t):
    """A kite whose state is non-finite, whose speed passes ``v_limit`` m/s or whose spin passes
    SPIN_LIMIT has tumbled: it is flagged with the time and frozen (its chains too), so the other
    kites of the sky fly on and the caller reports a result rather than a NaN."""
    for ki in range(st.kite_pos.shape[0]):
        if not flying[ki]:
            continue
        reason = 0
        v2 = 0.0
        w2 = 0.0
        for a in range(3):
            v2 += st.kite_vel[ki, a] ** 2
            w2 += st.kite_omega[ki, a] ** 2
        if not (math.isfinite(v2) and math.isfinite(w2)):
            reason = _TUMBLE_NAN
        else:
            for a in range(4):
                if not math.isfinite(st.kite_quat[ki, a]):
                    reason = _TUMBLE_NAN
            for a in range(3):
                if not math.isfinite(st.kite_pos[ki, a]):
                    reason = _TUMBLE_NAN
        if reason == 0:
            # A sum is non-finite exactly when one of its terms is: one test per chain.
            acc = 0.0
            for c in range(md.c_start.shape[0]):
                if md.c_kite[c] != ki:
                    continue
                s0 = md.c_start[c]
                for n in range(s0, s0 + st.chain_count[c]):
                    acc += (st.node_pos[n, 0] + st.node_pos[n, 1] + st.node_pos[n, 2]) * 0.0
                    acc += (st.node_vel[n, 0] + st.node_vel[n, 1] + st.node_vel[n, 2]) * 0.0
            if not math.isfinite(acc):
                reason = _TUMBLE_NAN

        if reason == 0 and v2 > v_limit * v_limit:
            reason = _TUMBLE_SPEED
        if reason == 0 and w2 > SPIN_LIMIT * SPIN_LIMIT:
            reason = _TUMBLE_SPIN
        if reason != 0:
            flying[ki] = False
            st.kite_status[ki] = KITE_TUMBLED
            st.status_time[ki] = t
            st.status_reason[ki] = reason
            _freeze(md, st, ki)


@nb.njit(cache=True, error_model="numpy")
def _freeze(md, st, ki):
    """Stop kite ``ki`` and its chains where they are (non-finite values become the last finite
    picture of the kite: its hand and a straight line)."""
    ok = True
    for a in range(3):
        ok = ok and math.isfinite(st.kite_pos[ki, a])
    if not ok:
        for a in range(3):
            st.kite_pos[ki, a] = st.hand[ki, a]
        st.kite_quat[ki, 0] = 1.0
        for a in range(1, 4):
            st.kite_quat[ki, a] = 0.0
    for a in range(3):
        st.kite_vel[ki, a] = 0.0
        st.kite_omega[ki, a] = 0.0
        st.aero_force[ki, a] = 0.0
        st.lift[ki, a] = 0.0
        st.hand_force[ki, a] = 0.0
    st.tension[ki] = 0.0
    for c in range(md.c_start.shape[0]):
        if md.c_kite[c] != ki:
            continue
        s0 = md.c_start[c]
        cnt = st.chain_count[c]
        for a in range(3):
            st.chain_pull[c, a] = 0.0
        for n in range(s0, s0 + cnt):
            for a in range(3):
                if not (math.isfinite(st.node_pos[n, a])):
                    st.node_pos[n, a] = st.hand[ki, a]
                st.node_vel[n, a] = 0.0
