"""Phase 1: the hand moves and the line is reeled; segments split and merge at the hand, and a
segment's material (rest length, wear, strength, side memory) moves with its row."""

from __future__ import annotations

import math

import numba as nb

from physics.sim import masses


@nb.njit(cache=True, error_model="numpy", inline="always")
def move_hands(md, st, frac, dt, hand_start, hand_end, hand_vel, reel_rate, flying, reeled):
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
            reeled[ki] = reel_line(md, st, ki, reel_rate[ki] * dt)
        for a in range(3):
            st.node_pos[n0, a] = st.hand[ki, a]
            st.node_vel[n0, a] = hand_vel[ki, a]


@nb.njit(cache=True, error_model="numpy", inline="always")
def reel_line(md, st, ki, change):
    """Let out (``change`` > 0, m) or take in kite ``ki``'s line at the hand; returns the length
    reeled (m: less than asked where the reel's limits or the fewest segments stop it).

    Not inlined: a loop that calls out of a phase keeps the compiled loop from dropping the
    reference counts of every array in ``md`` and ``st`` (~2 µs a step; docs/physics.md)."""
    c = md.k_string[ki]
    n0 = md.c_start[c]
    new_len = min(max(st.line_length[ki] + change, md.c_len_min[c]), md.c_len_max[c])
    # The hand's segment takes the change, a segment length at most per call of resegment, so
    # a fast reel splits or merges as often as it needs.
    left = new_len - st.line_length[ki]
    asked = left
    while left != 0.0:
        piece = max(min(left, 0.4 * md.c_seg[c]), -0.4 * md.c_seg[c])
        if st.seg_rest[n0] + piece <= 0.05 * md.c_seg[c]:
            break  # fewest segments reached: the reel stops
        st.seg_rest[n0] += piece
        st.line_length[ki] += piece
        left -= piece
        resegment(md, st, c)
    return asked - left


@nb.njit(cache=True, error_model="numpy", inline="always")
def resegment(md, st, c):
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
            move_segment(st, i - 1, i)
        # The far part of the old hand segment is the line that was out (it keeps its wear and
        # strength); the part at the hand is fresh line off the reel.
        move_segment(st, n0, n0 + 1)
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
        masses.chain_masses(md, c, st.seg_rest, st.chain_count, st.node_mass, st.node_area)
    elif r0 < 0.5 * seg and cnt - 1 > md.c_min_seg[c]:
        # Line goes onto the reel: the node next to the hand goes with it. The merged segment is
        # as weak as the weaker of the two.
        r1 = st.seg_rest[n0 + 1]
        if st.seg_strength[n0 + 1] - st.seg_wear[n0 + 1] < st.seg_strength[n0] - st.seg_wear[n0]:
            move_segment(st, n0 + 1, n0)
        for i in range(n0 + 1, n0 + cnt - 1):
            for a in range(3):
                st.node_pos[i, a] = st.node_pos[i + 1, a]
                st.node_vel[i, a] = st.node_vel[i + 1, a]
            move_segment(st, i + 1, i)
        st.seg_rest[n0] = r0 + r1
        st.chain_count[c] = cnt - 1
        masses.chain_masses(md, c, st.seg_rest, st.chain_count, st.node_mass, st.node_area)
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
def move_segment(st, src, dst):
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
def reel_reference(md, st, x_start, reeled):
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
