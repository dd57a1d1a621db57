"""Kite string and tails: chains of point masses (paper §3.4) kept to length by fast projection.

All chains of all kites live in flat arrays: node ``i`` of chain ``c`` is row ``start[c] + i`` of
the node arrays. Each node carries its mass, gravity and the drag of the air flowing past it
(eq. 2): a thin line feels only the flow normal to it (cylinder, CD ≈ 1), a paper tail the whole
flow on its planform area (a fluttering ribbon).

Segment lengths are held by Goldenthal et al.'s (2007) fast projection reduced to one dimension:
one constraint per segment, C_j = |x_{j+1} − x_j|²/l_j − l_j, whose Gauss–Newton step is a
tridiagonal system solved in O(N). Constraints are one-sided (a string pulls, never pushes): a
segment shorter than its rest length is slack. The accumulated multipliers give each segment's
tension, T_j = λ_j |∇C_j| / dt², which is what a stiff spring (eq. 5) would have to pull with to
undo the same stretch in one step: the paper's "tension taken before the shortening".
"""

from __future__ import annotations

import math
from typing import Any

import numba as nb
import numpy as np

KIND_STRING = 0
KIND_TAIL = 1

# How a chain's masses feel the air (a chain property, see node_forces).
DRAG_CROSS = 0  # a thin line: only the flow normal to it (cylinder)
DRAG_FULL = 1  # a paper streamer: the whole relative flow on its planform area


@nb.njit(cache=True, error_model="numpy")
def node_forces(
    pos: np.ndarray,
    vel: np.ndarray,
    wind: np.ndarray,
    mass: np.ndarray,
    area: np.ndarray,
    cd: float,
    start: int,
    count: int,
    drag_mode: int,
    rho: float,
    g: float,
    out: np.ndarray,
):
    """Gravity and air drag (N) on the nodes of one chain, written into ``out`` rows.

    pos, vel: (M, 3) m, m/s world. wind: (M, 3) m/s at each node. mass: (M,) kg. area: (M,) m²
    (line: diameter × length; tail: width × length). cd: the chain's drag coefficient.
    start, count: the chain's rows. drag_mode: DRAG_CROSS (normal flow only) or DRAG_FULL.
    """
    for i in range(count):
        n = start + i
        ux = wind[n, 0] - vel[n, 0]
        uy = wind[n, 1] - vel[n, 1]
        uz = wind[n, 2] - vel[n, 2]
        if drag_mode == DRAG_CROSS:
            a = start + max(i - 1, 0)
            b = start + min(i + 1, count - 1)
            tx = pos[b, 0] - pos[a, 0]
            ty = pos[b, 1] - pos[a, 1]
            tz = pos[b, 2] - pos[a, 2]
            tn = math.sqrt(tx * tx + ty * ty + tz * tz)
            if tn > 1e-12:
                tx /= tn
                ty /= tn
                tz /= tn
                ut = ux * tx + uy * ty + uz * tz
                ux -= ut * tx
                uy -= ut * ty
                uz -= ut * tz
        s = math.sqrt(ux * ux + uy * uy + uz * uz)
        k = 0.5 * rho * cd * area[n] * s
        out[n, 0] = k * ux
        out[n, 1] = k * uy
        out[n, 2] = k * uz - mass[n] * g


@nb.njit(cache=True, error_model="numpy")
def project_chain(
    pos: np.ndarray,
    inv_mass: np.ndarray,
    start: int,
    count: int,
    rest: np.ndarray,
    iterations: int,
    tol: float,
    lam: np.ndarray,
    compliance_per_m: float,
    damping: float,
    prev: np.ndarray,
    work: np.ndarray,
    active: np.ndarray,
) -> int:
    """Fast projection of one chain onto its segment lengths (one-sided), in place.

    pos: (M, 3) m, node positions, moved in place. inv_mass: (M,) 1/kg (0 pins a node).
    start, count: the chain's rows (count nodes, count − 1 segments). rest: (M,) m, rest length
    of the segment from row i to row i + 1 (rows start .. start + count − 2 are read).
    iterations: at most this many Gauss–Newton steps. tol: stop when every constraint residual is
    below ``tol`` (relative strain). lam: (≥ count − 1,) accumulated multipliers (kg m) out;
    zeroed first.
    compliance_per_m: α̃/l = 4/(EA dt²) (1/(kg m)); segment j's compliance is this × rest_j, 0 for
        an inextensible chain. With α = 4 l/EA each segment behaves as a spring of stiffness
        ks = EA/l solved implicitly (XPBD, Macklin et al. 2016): (A + α̃ I) δλ = C − α̃ λ.
        It bounds the snatch of a line going taut, which an inextensible chain answers with an
        unbounded one-step impulse.
    damping: γ = kd/(ks dt) (dimensionless), eq. 5's damper in XPBD form:
        ((1 + γ) A + α̃ I) δλ = C − α̃ λ + γ ∇C·(x − prev). prev: (M, 3) m, the positions at the
        start of the step (read only when damping > 0).
    work: (≥ 6, ≥ count − 1) scratch; active: (≥ count − 1,) bool scratch (no allocation here).
    Returns the number of iterations taken.
    """
    nseg = count - 1
    for j in range(nseg):
        lam[j] = 0.0
    if nseg <= 0:
        return 0
    diag = work[0]
    off = work[1]
    rhs = work[2]
    gx = work[3]
    gy = work[4]
    gz = work[5]
    it = 0
    while it < iterations:
        worst = assemble(
            pos,
            inv_mass,
            rest,
            prev,
            lam,
            start,
            nseg,
            0,
            compliance_per_m,
            damping,
            diag,
            off,
            rhs,
            gx,
            gy,
            gz,
            active,
        )
        if worst < tol:
            break
        # Thomas algorithm (symmetric tridiagonal, diagonally dominant for a chain).
        for j in range(1, nseg):
            m = off[j - 1] / diag[j - 1]
            diag[j] -= m * off[j - 1]
            rhs[j] -= m * rhs[j - 1]
        rhs[nseg - 1] /= diag[nseg - 1]
        for j in range(nseg - 2, -1, -1):
            rhs[j] = (rhs[j] - off[j] * rhs[j + 1]) / diag[j]
        for j in range(nseg):
            dl = rhs[j]
            if lam[j] + dl < 0.0:  # never push
                dl = -lam[j]
            lam[j] += dl
            shorten(pos, inv_mass, start + j, gx[j], gy[j], gz[j], dl)
        it += 1
    return it


@nb.njit(cache=True, error_model="numpy", inline="always")
def assemble(
    pos,
    inv_mass,
    rest,
    prev,
    lam,
    start,
    nseg,
    at,
    compliance_per_m,
    damping,
    diag,
    off,
    rhs,
    gx,
    gy,
    gz,
    active,
):
    """One Gauss–Newton step of :func:`project_chain` for the segments of rows start .. start +
    nseg: each segment's gradient (gx, gy, gz), whether it holds (active: one-sided), its
    right-hand side and the tridiagonal matrix (diag, off: above the diagonal), written at
    ``at + j`` of those arrays (lam read there too). Returns the largest residual (strain)."""
    worst = 0.0
    for j in range(nseg):
        a = start + j
        k = at + j
        r = rest[a]
        ex = pos[a + 1, 0] - pos[a, 0]
        ey = pos[a + 1, 1] - pos[a, 1]
        ez = pos[a + 1, 2] - pos[a, 2]
        c = (ex * ex + ey * ey + ez * ez) / r - r
        gx[k] = 2.0 * ex / r
        gy[k] = 2.0 * ey / r
        gz[k] = 2.0 * ez / r
        comp = compliance_per_m * r
        # One-sided: only a stretched segment (or one already pulling) is held.
        act = c > 0.0 or lam[k] > 0.0
        active[k] = act
        if act:
            rj = c - comp * lam[k]
            if damping > 0.0:
                # γ ∇C·Δx: the constraint's change over the step, so the damper resists
                # stretching.
                dcx = (pos[a + 1, 0] - prev[a + 1, 0]) - (pos[a, 0] - prev[a, 0])
                dcy = (pos[a + 1, 1] - prev[a + 1, 1]) - (pos[a, 1] - prev[a, 1])
                dcz = (pos[a + 1, 2] - prev[a + 1, 2]) - (pos[a, 2] - prev[a, 2])
                rj += damping * (gx[k] * dcx + gy[k] * dcy + gz[k] * dcz)
            rhs[k] = rj
            worst = max(worst, abs(rj) / (2.0 * r))
        else:
            rhs[k] = 0.0
    for j in range(nseg):
        a = start + j
        k = at + j
        if active[k]:
            gg = gx[k] * gx[k] + gy[k] * gy[k] + gz[k] * gz[k]
            diag[k] = (1.0 + damping) * (inv_mass[a] + inv_mass[a + 1]) * gg + (
                compliance_per_m * rest[a]
            )
            if diag[k] <= 0.0:
                diag[k] = 1.0
                rhs[k] = 0.0
        else:
            diag[k] = 1.0
        if j < nseg - 1 and active[k] and active[k + 1]:
            off[k] = (
                -(1.0 + damping)
                * inv_mass[a + 1]
                * (gx[k] * gx[k + 1] + gy[k] * gy[k + 1] + gz[k] * gz[k + 1])
            )
        else:
            off[k] = 0.0
    return worst


@nb.njit(cache=True, error_model="numpy", inline="always")
def shorten(pos, inv_mass, a, gx, gy, gz, dl):
    """Move the two nodes of segment a (rows a, a + 1) by its multiplier step dl (kg m) along
    its gradient (gx, gy, gz), each by its inverse mass."""
    wa = inv_mass[a]
    wb = inv_mass[a + 1]
    pos[a, 0] += wa * gx * dl
    pos[a, 1] += wa * gy * dl
    pos[a, 2] += wa * gz * dl
    pos[a + 1, 0] -= wb * gx * dl
    pos[a + 1, 1] -= wb * gy * dl
    pos[a + 1, 2] -= wb * gz * dl


@nb.njit(cache=True, error_model="numpy")
def project(
    pos: np.ndarray,
    inv_mass: np.ndarray,
    start: int,
    count: int,
    rest: float,
    iterations: int,
    tol: float,
    lam: np.ndarray,
    compliance: float = 0.0,
    damping: float = 0.0,
    prev: np.ndarray | None = None,
) -> int:
    """:func:`project_chain` with one rest length ``rest`` (m) for every segment and the
    compliance α̃ (1/kg) of a segment of that length; allocates its scratch (tests, tools)."""
    n = pos.shape[0]
    rest_arr = np.full(n, rest)
    work = np.empty((6, max(count - 1, 1)))
    active = np.zeros(max(count - 1, 1), dtype=np.bool_)
    p = pos if prev is None else prev
    d = damping if prev is not None else 0.0
    return project_chain(
        pos,
        inv_mass,
        start,
        count,
        rest_arr,
        iterations,
        tol,
        lam,
        compliance / rest,
        d,
        p,
        work,
        active,
    )


@nb.njit(cache=True, error_model="numpy")
def segment_tension(lam: float, rest: float, length: float, dt: float) -> float:
    """Tension (N) of a segment from its multiplier ``lam`` (kg m): λ |∇C| / dt², |∇C| = 2|e|/l."""
    return max(lam, 0.0) * 2.0 * length / rest / (dt * dt)


def catenary(span: float, sag: float, weight_per_length: float) -> tuple[float, float, float]:
    """Horizontal tension H (N), end tension (N) and arc length (m) of a level catenary.

    span: m between the two supports. sag: m at mid-span. weight_per_length: N/m (μ·g).
    Solves sag = a (cosh(span / 2a) − 1) for a = H / w.
    """
    from scipy.optimize import brentq

    half = span / 2.0
    root: Any = brentq(lambda a: a * (math.cosh(half / a) - 1.0) - sag, 1e-3 * span, 1e6 * span)
    a = float(root)
    h = a * weight_per_length
    return h, h * math.cosh(half / a), 2.0 * a * math.sinh(half / a)


@nb.njit(cache=True, error_model="numpy")
def integrate_free(pos, vel, force, mass, start_pos, inv_mass, dt, start=0, count=-1):
    """Move the masses of rows ``start`` .. ``start + count`` (all rows if count < 0) by one
    semi-implicit Euler step under ``force`` (M, 3) N, in place.

    Keeps the start positions in ``start_pos`` (M, 3) m (the velocity update after the
    projection needs them) and writes each node's inverse mass (1/kg) into ``inv_mass`` (M,).
    """
    stop = pos.shape[0] if count < 0 else start + count
    for n in range(start, stop):
        for a in range(3):
            start_pos[n, a] = pos[n, a]
        if mass[n] > 0.0:
            im = 1.0 / mass[n]
            for a in range(3):
                vel[n, a] += force[n, a] * im * dt
                pos[n, a] += vel[n, a] * dt
            inv_mass[n] = im
        else:
            inv_mass[n] = 0.0


@nb.njit(cache=True, error_model="numpy")
def velocities_from_positions(pos, vel, start_pos, dt, start=0, count=-1):
    """v = (x_projected − x_start) / dt for rows ``start`` .. ``start + count`` (Goldenthal et
    al. 2007)."""
    stop = pos.shape[0] if count < 0 else start + count
    for n in range(start, stop):
        for a in range(3):
            vel[n, a] = (pos[n, a] - start_pos[n, a]) / dt


@nb.njit(cache=True, error_model="numpy")
def end_pull(pos, lam, start, rest, dt, out):
    """The pull (3,) N of a chain's first segment on its first node, from its multiplier: the
    tension along the segment, toward the second node."""
    e = math.sqrt(
        (pos[start + 1, 0] - pos[start, 0]) ** 2
        + (pos[start + 1, 1] - pos[start, 1]) ** 2
        + (pos[start + 1, 2] - pos[start, 2]) ** 2
    )
    t = segment_tension(float(lam[0]), rest, e, dt)
    for a in range(3):
        out[a] = t * (pos[start + 1, a] - pos[start, a]) / max(e, 1e-12)
