"""Phase 7, shortening (fast projection, Goldenthal et al. 2007): each chain or piece of a cut
string projected onto its segment lengths, the bridle coupled to the kite, tensions from the
multipliers; touching lines projected together (physics.fight.coupled)."""

from __future__ import annotations

import math

import numba as nb

from physics import kite, tether
from physics.fight import coupled as fight_coupled
from physics.fight import structs as fight_structs
from physics.sim import lines, masses
from physics.sim.codes import END_BRIDLE, END_HAND, END_KITE


@nb.njit(cache=True, error_model="numpy", inline="always")
def shorten(md, st, dt, inv_m, x_start, lam, work, active, held, flying, fx):
    """Phase 7: every chain of a flying kite, or each piece of a cut string (the hand's piece, up
    to the parted segment, and the kite's), is projected onto its segment lengths. A bridle end
    moves in the projection with the kite's effective mass along the top segment, and its
    displacement is applied to the kite as an impulse (action and reaction in one solve); a
    pinned kite end's pull acts next step. Tensions at both ends come from the multipliers.

    Lines of different kites that touch (physics.fight.contact.detect, on the masses' new
    positions) are projected together with their contacts (physics.fight.coupled), and rub
    (physics.fight.contact.rub: wear, contact_force, contact_with).

    lam, work, active: the chain solve's scratch; held: (4,) a piece's bridle scratch
    (:func:`piece_pre`). Given, not allocated: an allocation in the compiled loop's phases costs
    more than a short line's projection (docs/physics.md, "The step's cost")."""
    n_ct = lines.find_contacts(md, st, x_start, inv_m, flying, fx) if md.line_contact else 0
    n_pc = 0
    for c in range(md.c_start.shape[0]):
        ki = md.c_kite[c]
        if not flying[ki]:
            continue
        s0 = md.c_start[c]
        cnt = st.chain_count[c]
        cut = st.cut_seg[ki] if md.c_kind[c] == tether.KIND_STRING else -1
        if cut < 0:
            n_pc = add_piece(fx.piece, n_pc, s0, cnt, 1, 1, c)
        else:
            st.seg_tension[s0 + cut] = 0.0
            n_pc = add_piece(fx.piece, n_pc, s0, cut + 1, 1, 0, c)
            n_pc = add_piece(fx.piece, n_pc, s0 + cut + 1, cnt - cut - 1, 0, 1, c)
    m = 0
    for i in range(n_pc):
        s0, cnt, low, high, c = piece(fx.piece, i)
        involved = False
        if n_ct > 0:
            for r in range(s0, s0 + cnt):
                involved = involved or fx.touched[r]
        if not involved:
            project_piece(
                md, st, c, s0, cnt, low, high, dt, inv_m, x_start, lam, work, active, held
            )
            continue
        # Touching: projected below, with the others it touches and the contacts.
        fx.piece[m, :] = fx.piece[i, :]
        piece_pre(md, st, c, s0, cnt, high, inv_m, fx.held[m])
        fx.chains.start[m] = s0
        fx.chains.count[m] = cnt
        fx.chains.compliance[m] = md.c_compliance[c] / (dt * dt)
        fx.chains.damping[m] = md.c_damping[c] / dt
        m += 1
    if m > 0:
        iters = fight_coupled.project(
            st.node_pos,
            inv_m,
            st.seg_rest,
            x_start,
            fight_structs.first_chains(fx.chains, m),
            min(md.iterations, fight_coupled.MAX_ITERATIONS),
            md.tol,
            fx.contacts,
            n_ct,
            fx.solve,
        )
        st.projection_iters[0] = max(st.projection_iters[0], iters)
        for i in range(m):
            s0, cnt, low, high, c = piece(fx.piece, i)
            piece_post(md, st, c, s0, cnt, low, high, dt, fx.solve.lam[s0:], fx.held[i])
    if n_ct > 0:
        lines.rub(md, st, x_start, dt, n_ct, fx)
    for p in range(n_ct):
        for q in range(4):
            fx.touched[fx.contacts.node[p, q]] = False


@nb.njit(cache=True, error_model="numpy", inline="always")
def piece(piece, i):
    """Piece i's (first row, nodes, holds the low end, holds the high end, chain)."""
    return piece[i, 0], piece[i, 1], piece[i, 2] == 1, piece[i, 3] == 1, piece[i, 4]


@nb.njit(cache=True, error_model="numpy", inline="always")
def add_piece(piece, n, s0, cnt, low, high, c):
    piece[n, 0] = s0
    piece[n, 1] = cnt
    piece[n, 2] = low
    piece[n, 3] = high
    piece[n, 4] = c
    return n + 1


@nb.njit(cache=True, error_model="numpy", inline="always")
def project_piece(
    md, st, c, s0, cnt, low_end, high_end, dt, inv_m, x_start, lam, work, active, held
):
    """Project rows s0 .. s0 + cnt of chain ``c`` (all of it, or one piece of a cut string) on
    its own; ``low_end`` / ``high_end``: the piece holds the chain's first / last node and so
    its end's coupling (hand or kite end below, bridle above). held: (4,) scratch."""
    piece_pre(md, st, c, s0, cnt, high_end, inv_m, held)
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
    piece_post(md, st, c, s0, cnt, low_end, high_end, dt, lam, held)


@nb.njit(cache=True, error_model="numpy", inline="always")
def piece_pre(md, st, c, s0, cnt, high_end, inv_m, held):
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
def piece_post(md, st, c, s0, cnt, low_end, high_end, dt, lam, held):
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
                float(lam[j]), st.seg_rest[s0 + j], masses.seg_len(st.node_pos, s0 + j), dt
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
        e = masses.seg_len(st.node_pos, top - 1)
        st.tension[ki] = tether.segment_tension(float(lam[cnt - 2]), st.seg_rest[top - 1], e, dt)
        st.tension_peak[ki] = max(st.tension_peak[ki], st.tension[ki])
    if low_end and md.c_end0[c] == END_HAND:
        tether.end_pull(st.node_pos, lam, s0, st.seg_rest[s0], dt, st.hand_force[ki])
    elif low_end and md.c_end0[c] == END_KITE:
        tether.end_pull(st.node_pos, lam, s0, st.seg_rest[s0], dt, st.chain_pull[c])
