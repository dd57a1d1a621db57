"""Phases 2–4 for the kite: the wind at every mass and strip, lift and drag of the strips (a
bowed sail's as panels, physics.sail), gravity, the tails' pull and the yaw damping; and the pull
a taut line holds at rest."""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from physics import aero, kite, wind
from physics.sail import panels
from physics.sail import spars as sail_spars
from physics.sim.codes import END_KITE


@nb.njit(cache=True, error_model="numpy", inline="always")
def held_pull(md, st, ki, top, force, moment):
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
def sample_wind(md, st, wf, t, node_wind, strip_pts, strip_wind, flying):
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
def kite_loads(md, st, ki, dt, strip_wind, force, moment):
    """Phases 3–4 for kite ``ki``: lift and drag of its strips, gravity, tails, yaw damping.

    force: (3,) N world out; moment: (3,) N m body out (about the CG).
    """
    q = st.kite_quat[ki]
    vb0, vb1, vb2 = kite.rotate_inv3(q, st.kite_vel[ki, 0], st.kite_vel[ki, 1], st.kite_vel[ki, 2])
    w = st.kite_omega[ki]
    fb0 = fb1 = fb2 = 0.0  # body-frame aero force
    mb0 = mb1 = mb2 = 0.0
    u = np.empty(3)
    f = np.empty(3)
    p = np.empty(3)
    ul = np.empty(3)
    sp = md.spars
    if sp.stop[ki] > sp.start[ki]:
        # A bowed sail (physics.sail): its spars bend under the line's pull (taken before the
        # shortening, last step) and its strips are tilted panels on their surface.
        depth = np.zeros(sp.y.shape[0])
        chord = np.ones(sp.y.shape[0])
        sail_spars.bend(sp, ki, st.tension[ki], st.spar_broken[ki], depth, chord)
        deepest = 0.0
        narrowest = 1.0
        for b in range(sp.start[ki], sp.stop[ki]):
            deepest = max(deepest, depth[b])
            narrowest = min(narrowest, chord[b])
        st.area_ratio[ki] = narrowest
        st.bow[ki] = deepest
        acc = np.zeros(6)
        for s in range(md.k_strip0[ki], md.k_strip1[ki]):
            wb0, wb1, wb2 = kite.rotate_inv3(
                q, strip_wind[s, 0], strip_wind[s, 1], strip_wind[s, 2]
            )
            u[0] = wb0 - vb0
            u[1] = wb1 - vb1
            u[2] = wb2 - vb2
            panels.strip_loads(
                sp, ki, depth, chord, u, w, md.s_plane[s], md.s_rect[s], md.rho, md.model,
                md.table, md.r_table, f, p, ul, acc,
            )  # fmt: skip
        fb0, fb1, fb2 = acc[0], acc[1], acc[2]
        mb0, mb1, mb2 = acc[3], acc[4], acc[5]
    else:
        # A flat kite: the paper's strips (S = S₀, no bow).
        st.area_ratio[ki] = 1.0
        st.bow[ki] = 0.0
        ratio = 1.0
        for s in range(md.k_strip0[ki], md.k_strip1[ki]):
            x0, y0, x1, y1 = md.s_rect[s, 0], md.s_rect[s, 1], md.s_rect[s, 2], md.s_rect[s, 3]
            wb0, wb1, wb2 = kite.rotate_inv3(
                q, strip_wind[s, 0], strip_wind[s, 1], strip_wind[s, 2]
            )
            # First pass at the centroid finds the working point; the second takes the flow
            # there, so that pitch and roll rates change the local angle of attack
            # (aerodynamic damping).
            px, py = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
            for _ in range(2):
                u[0] = wb0 - vb0 + w[2] * py
                u[1] = wb1 - vb1 - w[2] * px
                u[2] = wb2 - vb2 - (w[0] * py - w[1] * px)
                aero.strip_force(
                    u, md.s_plane[s], x0, y0, x1, y1, ratio, md.rho, md.model, md.table,
                    md.r_table, f, p,
                )  # fmt: skip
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
    # A strip's own rotational drag about its span axis (the one working point misses it): the
    # normal flow ω·s across the chord gives M = −ρ C_N b ω|ω| c⁴/64 per strip, summed in
    # k_spin_drag; applied implicitly, so a fast tumble is braked, never overshot.
    for a in range(2):
        cd = md.k_spin_drag[ki, a]
        wa = w[a]
        m_spin = -cd * wa * abs(wa) / (1.0 + cd * abs(wa) * dt / md.k_inertia[ki, a, a])
        if a == 0:
            mb0 += m_spin
        else:
            mb1 += m_spin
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
