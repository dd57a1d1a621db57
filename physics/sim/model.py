"""Packing: the compiled loop's view of :class:`~physics.sim.params.SimParams`, one struct of arrays
(:class:`Model`: kites, strips, chains, ground, air), built once per sky."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numba.core import types
from numba.experimental import structref

from physics import aero, contact, tether
from physics.sail import spars as sail_spars
from physics.shapes import KiteParams
from physics.sim import stability
from physics.sim.codes import END_BRIDLE, END_FREE, END_HAND, END_KITE
from physics.sim.limits import MIN_SEGMENTS, STRETCH_BOUND, WIND_SPEED_MAX

if TYPE_CHECKING:
    from physics.sim.params import SimParams


class Model(NamedTuple):
    """Everything static the compiled loop reads (shapes: K kites, S strips, C chains).

    Kites: k_mass (K,) kg; k_inertia, k_inv_inertia (K, 3, 3) kg m², body; k_bridle (K, 3) m,
    body; k_yaw_damping (K,) N m s/rad; k_bow_strength (K,) Pa, the weakest bowing spar's
    strength (inf: none bows); spars: the bowing spars (:class:`physics.sail.spars.Spars`);
    k_spin_drag (K, 2) N m s², the strips' own rotational drag coefficient about body x (pitch
    strips) and y (roll strips), Σ ρ C_N(90°) b c⁴/64 (:func:`_spin_drag`);
    k_strip0, k_strip1 (K,) the kite's rows of the strip table;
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
    k_bow_strength: np.ndarray
    spars: sail_spars.Spars
    k_spin_drag: np.ndarray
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


@structref.register
class ModelRefType(types.StructRef):
    """numba's type of :class:`ModelRef`."""

    def preprocess_fields(self, fields: Any) -> tuple[tuple[str, Any], ...]:
        return tuple((n, types.unliteral(t)) for n, t in fields)


class ModelRef(structref.StructRefProxy):
    """The :class:`Model` as the compiled loop takes it: the same arrays and values, its fields by
    the same names, held by one reference (a tuple of ~50 arrays cost 100 reference-count
    operations each time a phase was entered; docs/physics.md, "The step's cost")."""

    FIELDS = Model._fields


structref.define_proxy(ModelRef, ModelRefType, list(Model._fields))


def kernel_of(model: Model) -> ModelRef:
    """The compiled loop's :class:`ModelRef` of ``model`` (its arrays shared, not copied)."""
    return ModelRef(*model)


@dataclass(frozen=True)
class Packed:
    """The compiled loop's view of SimParams: the :class:`Model` and the node layout.

    model: the static struct (read from Python). kernel: the same as the compiled loop takes it
    (:class:`ModelRef`). n_nodes: rows of the node arrays. dt_max: s, the default bound
    (:func:`dt_bound` at WIND_SPEED_MAX).
    """

    model: Model
    kernel: ModelRef
    n_nodes: int
    dt_max: float

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        # Pickled and copied without its kernel (numba's structref is neither), rebuilt after.
        return (_unpickle_packed, (self.model, self.n_nodes, self.dt_max))


def _unpickle_packed(model: Model, n_nodes: int, dt_max: float) -> Packed:
    return Packed(model=model, kernel=kernel_of(model), n_nodes=n_nodes, dt_max=dt_max)


def _spin_drag(k: KiteParams, rho: float) -> tuple[float, float]:
    """N m s²: Σ ρ C_N b c⁴/64 over kite ``k``'s pitch strips (rotation about x, chord along y)
    and over its roll strips (about y, chord along x): a plate of span b and chord c spinning at
    ω about its span axis meets a normal flow ω·s across its chord, whose drag (C_N of a
    broadside plate) gives M = −ρ C_N b ω|ω| c⁴/64."""
    p = np.asarray(k.pitch_strips, dtype=float).reshape(-1, 4)
    r = np.asarray(k.roll_strips, dtype=float).reshape(-1, 4)
    c = rho * aero.CN_BROADSIDE / 64.0
    about_x = c * float(np.sum((p[:, 2] - p[:, 0]) * (p[:, 3] - p[:, 1]) ** 4))
    about_y = c * float(np.sum((r[:, 3] - r[:, 1]) * (r[:, 2] - r[:, 0]) ** 4))
    return about_x, about_y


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


def pack(p: SimParams) -> Packed:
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
    spars = sail_spars.pack(kites)
    weakest = [min((s.strength for s in k.spars if s.bows), default=math.inf) for k in kites]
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
        k_bow_strength=floats(weakest),
        spars=spars,
        k_spin_drag=floats([_spin_drag(k, p.rho) for k in kites]).reshape(-1, 2),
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
    packed = Packed(model=model, kernel=kernel_of(model), n_nodes=m, dt_max=0.0)
    object.__setattr__(packed, "dt_max", stability.bound(p, model, WIND_SPEED_MAX).dt)
    return packed
