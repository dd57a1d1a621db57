"""Line-on-line glue between the step and physics.fight: the strings as lines of segments, their
contacts, the rubbing's wear and read-outs, and a segment parting under its load."""

from __future__ import annotations

import math
from typing import Any

import numba as nb
import numpy as np
from numba.core import types
from numba.experimental import structref

from physics.fight import contact as fight_contact
from physics.fight import coupled as fight_coupled
from physics.fight import structs as fight_structs
from physics.sim.limits import CONTACT_MARGIN, PART_SECONDS


@structref.register
class FightScratchType(types.StructRef):
    """numba's type of :class:`FightScratch`."""

    def preprocess_fields(self, fields: Any) -> tuple[tuple[str, Any], ...]:
        return tuple((n, types.unliteral(t)) for n, t in fields)


class FightScratch(structref.StructRefProxy):
    """Line-on-line contact's arrays for one advance() call (K kites, M node rows, C chains), in
    physics.fight.structs' groups where a kernel of physics.fight reads them.

    lines: structs.Lines, room for K lines of M segments: the flying kites' strings (line_id:
    each line's kite), filled by :func:`find_contacts`.
    boxes: structs.Boxes, the broad phase's (M rows, physics.fight.contact.MAX_PAIRS pairs).
    contacts: structs.Contacts, room for physics.fight.coupled.MAX_CONTACTS.
    solve: structs.Solve over M rows, the coupled projection's multipliers and scratch.
    chains: structs.Chains, room for 2C pieces (a cut string is two) projected together.
    rubbed: structs.Rubbed, K lines over M rows: what :func:`rub` reads out.
    touched: (M,) bool, the node rows of this step's contacts.
    piece: (2C, 5) int, each piece's first row / nodes / holds the low end / holds the high end /
        chain (physics.sim.projection.add_piece).
    held: (2C, 4), each touching piece's bridle end: its inverse mass 1/kg and its position m
        before the projection (physics.sim.projection.piece_pre).

    A numba structref (built in compiled code by :func:`scratch`), held by one reference: as a
    tuple of its groups' ~60 arrays it cost ~1 µs a step in reference counts wherever the
    projection was entered (docs/physics.md, "The step's cost").
    """

    FIELDS = ("lines", "boxes", "contacts", "solve", "chains", "rubbed", "touched", "piece", "held")


structref.define_proxy(FightScratch, FightScratchType, list(FightScratch.FIELDS))


@nb.njit(cache=True, error_model="numpy")
def scratch(k_n, m_n, c_n):
    cap = fight_coupled.MAX_CONTACTS
    return FightScratch(
        fight_structs.lines(k_n, m_n),
        fight_structs.boxes(m_n, fight_contact.MAX_PAIRS),
        fight_structs.contacts(cap),
        fight_structs.solve(m_n, cap),
        fight_structs.chains(2 * c_n),
        fight_structs.rubbed(k_n, m_n),
        np.zeros(m_n, dtype=np.bool_),
        np.zeros((2 * c_n, 5), dtype=np.int64),
        np.zeros((2 * c_n, 4)),
    )


@nb.njit(cache=True, error_model="numpy", inline="always")
def find_contacts(md, st, x_start, inv_m, flying, fx):
    """The strings of the flying kites as lines of segments (a cut string without its parted
    segment), and the contacts between them now (physics.fight.contact.detect); marks the
    touched rows. Returns the number of contacts."""
    lns = fx.lines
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
        lns.seg0[n_lines] = k
        lns.line_id[n_lines] = ki
        lns.radius[n_lines] = 0.5 * md.c_width[c]
        lns.friction[n_lines] = md.c_friction[c]
        lns.abrasive[n_lines] = md.c_abrasive[c]
        for i in range(cnt - 1):
            if i != st.cut_seg[ki]:
                lns.rows[k] = s0 + i
                k += 1
        n_lines += 1
    lns.seg0[n_lines] = k
    if n_lines < 2:
        return 0
    sides = fight_structs.Sides(st.seg_side, st.seg_side_with, st.seg_side_at)
    n_ct, _ = fight_contact.detect(
        st.node_pos,
        x_start,
        inv_m,
        fight_structs.first(lns, n_lines, k),
        CONTACT_MARGIN,
        fx.boxes,
        fx.contacts,
        sides,
        st.t[0],
    )
    ct = fx.contacts
    for p in range(n_ct):
        la, lb = ct.line[p, 0], ct.line[p, 1]
        ct.friction[p] = math.sqrt(lns.friction[la] * lns.friction[lb])
        for q in range(4):
            fx.touched[ct.node[p, q]] = True
    return n_ct


@nb.njit(cache=True, error_model="numpy", inline="always")
def rub(md, st, x_start, dt, n_ct, fx):
    """Wear and the contact read-outs after the coupled projection (physics.fight.contact.rub)."""
    k_n = st.kite_pos.shape[0]
    ct = fx.contacts
    out = fx.rubbed
    line_kite = fx.lines.line_id
    for a in range(k_n):
        out.line_force[a] = 0.0
        for b in range(k_n):
            out.pair_force[a, b] = 0.0
    for p in range(n_ct):
        for q in range(4):
            out.worn_by[ct.node[p, q]] = -1
    fight_contact.rub(st.node_pos, x_start, fx.lines, ct, n_ct, dt, st.seg_wear, out)
    for p in range(n_ct):
        for q in (0, 2):
            r = ct.node[p, q]
            if out.worn_by[r] >= 0:
                st.seg_worn_by[r] = line_kite[out.worn_by[r]]
    for a in range(k_n):
        if out.line_force[a] <= 0.0:
            continue
        ki = line_kite[a]
        st.contact_force[ki] = out.line_force[a]
        best = 0.0
        for b in range(k_n):
            if out.pair_force[a, b] > best:
                best = out.pair_force[a, b]
                st.contact_with[ki] = line_kite[b]


@nb.njit(cache=True, error_model="numpy", inline="always")
def part_lines(md, st, flying, t, dt):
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
