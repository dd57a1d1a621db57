"""The chains' masses: how each node carries its segments, their free step (phase 5), the joints
held by the hand and the kite (phase 6), and their velocities after the projection."""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from physics import kite, tether
from physics.sim.codes import END_FREE, END_HAND


@nb.njit(cache=True, error_model="numpy", inline="always")
def chain_masses(md, c, seg_rest, chain_count, node_mass, node_area):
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


@nb.njit(cache=True, error_model="numpy", inline="always")
def integrate_chains(md, st, node_f, x_start, inv_m, dt, flying):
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
def move_joints(md, st, inv_m, flying):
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
def finish_chains(md, st, x_start, dt, hand_vel, flying):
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
def seg_len(pos, a):
    return math.sqrt(
        (pos[a + 1, 0] - pos[a, 0]) ** 2
        + (pos[a + 1, 1] - pos[a, 1]) ** 2
        + (pos[a + 1, 2] - pos[a, 2]) ** 2
    )
