"""Line on line: where two kite lines touch, they push each other apart, rub and wear.

Each line is a chain of straight segments of radius r (half its diameter). After the step has
moved the masses and the fast projection has held the segments to length, :func:`collide` keeps
every pair of segments of *different* lines at least r_A + r_B apart, as a position-based
constraint (the step's velocities follow from the positions, Goldenthal et al. 2007):

- **Broad phase.** Each segment's box covers where it was at the start of the step and where it
  is now (a swept box, so a fast crossing is not missed), grown by its radius. Lines whose boxes
  overlap are paired; of each pair only the segments inside both lines' boxes are kept, sorted
  along the long axis of the common box and swept. The cost grows with the segments near a
  crossing, not with the square of all segments.
- **Narrow phase, continuous.** For a candidate pair the closest points (s on A, t on B, each
  0..1 along its segment) are found now; which side of B the point of A was on is taken from the
  same two material points at the start of the step. The gap along that normal,
  g = (p_A − p_B)·n − (r_A + r_B), is negative both when the lines are pressed into each other
  and when one has passed through the other within the step (the sign of (p_A − p_B)·n flipped),
  so at a relative speed of 20 m/s (2 cm in a 1 ms step, twenty line diameters) the lines
  still cannot pass through each other (a line sliding along the other by more than their
  separation within one step tilts that normal: see docs/fighting.md, known limits).
- **Normal response.** A negative gap is closed by moving the four nodes along n in proportion
  to their inverse masses and their barycentric weights (1 − s, s; 1 − t, t): the impulses on
  the two lines are equal and opposite by construction. Held nodes (the hand, the bridle) have
  inverse mass 0 here. A few Gauss–Seidel passes settle several contacts at once.
- **Friction (Coulomb).** The relative sliding of the two material points over the step,
  tangential to n, is taken off up to μ × the normal correction (μ = √(μ_A μ_B)); what is left
  is the slip.
- **Wear (Archard).** Each line's segment at the contact loses strength
  ΔD = k_other × F_N × slip, with F_N = λ_n / dt² the contact's normal force (N), slip the
  sliding distance (m) of that step and k_other the other line's abrasiveness (1/m). The wear
  stays with the material: a line held still is rubbed on one spot, a line paying out brings
  fresh line to the crossing and spreads its wear along itself.

Everything here is compiled and updates its arrays in place.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

#: Gauss–Seidel passes of the normal constraints per step (a numerical choice: the segments
#: beside a crossing share nodes; four passes settle them to well below a line's radius).
PASSES = 4
#: Box margin (m) beyond the radius: a numerical allowance, 0.1 mm.
MARGIN = 1e-4
#: Most candidate segment pairs kept in one step (past this, further pairs are dropped and
#: counted in the return value's overflow).
MAX_PAIRS = 4096


@nb.njit(cache=True, error_model="numpy", inline="always")
def closest(pos, a, b):
    """Closest points of segment a (rows a, a + 1 of ``pos`` (M, 3) m) and segment b: their
    parameters (s, t), each 0..1 along its segment (Ericson, Real-Time Collision Detection §5.1.9;
    parallel segments take s = 0 or the clamp)."""
    d1x = pos[a + 1, 0] - pos[a, 0]
    d1y = pos[a + 1, 1] - pos[a, 1]
    d1z = pos[a + 1, 2] - pos[a, 2]
    d2x = pos[b + 1, 0] - pos[b, 0]
    d2y = pos[b + 1, 1] - pos[b, 1]
    d2z = pos[b + 1, 2] - pos[b, 2]
    rx = pos[a, 0] - pos[b, 0]
    ry = pos[a, 1] - pos[b, 1]
    rz = pos[a, 2] - pos[b, 2]
    aa = d1x * d1x + d1y * d1y + d1z * d1z
    ee = d2x * d2x + d2y * d2y + d2z * d2z
    ff = d2x * rx + d2y * ry + d2z * rz
    eps = 1e-18
    if aa <= eps and ee <= eps:
        return 0.0, 0.0
    if aa <= eps:
        return 0.0, min(max(ff / ee, 0.0), 1.0)
    cc = d1x * rx + d1y * ry + d1z * rz
    if ee <= eps:
        return min(max(-cc / aa, 0.0), 1.0), 0.0
    bb = d1x * d2x + d1y * d2y + d1z * d2z
    denom = aa * ee - bb * bb
    s = min(max((bb * ff - cc * ee) / denom, 0.0), 1.0) if denom > 1e-12 * aa * ee else 0.0
    t = (bb * s + ff) / ee
    if t < 0.0:
        t = 0.0
        s = min(max(-cc / aa, 0.0), 1.0)
    elif t > 1.0:
        t = 1.0
        s = min(max((bb - cc) / aa, 0.0), 1.0)
    return s, t


@nb.njit(cache=True, error_model="numpy", inline="always")
def _point(pos, a, s, k):
    return pos[a, k] + s * (pos[a + 1, k] - pos[a, k])


@nb.njit(cache=True, error_model="numpy", inline="always")
def _normal(pos, x0, a, b, s, t):
    """The side normal (unit, from B toward A) of the contact at (s, t): from the two material
    points at the start of the step, else now, else across both segments."""
    nx = _point(x0, a, s, 0) - _point(x0, b, t, 0)
    ny = _point(x0, a, s, 1) - _point(x0, b, t, 1)
    nz = _point(x0, a, s, 2) - _point(x0, b, t, 2)
    d = math.sqrt(nx * nx + ny * ny + nz * nz)
    if d < 1e-9:
        nx = _point(pos, a, s, 0) - _point(pos, b, t, 0)
        ny = _point(pos, a, s, 1) - _point(pos, b, t, 1)
        nz = _point(pos, a, s, 2) - _point(pos, b, t, 2)
        d = math.sqrt(nx * nx + ny * ny + nz * nz)
    if d < 1e-9:
        ux = pos[a + 1, 0] - pos[a, 0]
        uy = pos[a + 1, 1] - pos[a, 1]
        uz = pos[a + 1, 2] - pos[a, 2]
        vx = pos[b + 1, 0] - pos[b, 0]
        vy = pos[b + 1, 1] - pos[b, 1]
        vz = pos[b + 1, 2] - pos[b, 2]
        nx = uy * vz - uz * vy
        ny = uz * vx - ux * vz
        nz = ux * vy - uy * vx
        d = math.sqrt(nx * nx + ny * ny + nz * nz)
        if d < 1e-12:
            return 0.0, 0.0, 1.0
    return nx / d, ny / d, nz / d


@nb.njit(cache=True, error_model="numpy", inline="always")
def _move(pos, w, a, s, b, t, lam, nx, ny, nz):
    """Move segment a's nodes by +λ·(their weight)·n and b's by −λ·(weight)·n."""
    ga0, ga1, gb0, gb1 = (1.0 - s) * w[a], s * w[a + 1], (1.0 - t) * w[b], t * w[b + 1]
    pos[a, 0] += ga0 * lam * nx
    pos[a, 1] += ga0 * lam * ny
    pos[a, 2] += ga0 * lam * nz
    pos[a + 1, 0] += ga1 * lam * nx
    pos[a + 1, 1] += ga1 * lam * ny
    pos[a + 1, 2] += ga1 * lam * nz
    pos[b, 0] -= gb0 * lam * nx
    pos[b, 1] -= gb0 * lam * ny
    pos[b, 2] -= gb0 * lam * nz
    pos[b + 1, 0] -= gb1 * lam * nx
    pos[b + 1, 1] -= gb1 * lam * ny
    pos[b + 1, 2] -= gb1 * lam * nz


@nb.njit(cache=True, error_model="numpy", inline="always")
def _weight(w, a, s, b, t):
    """The pair's generalised inverse mass along any direction (1/kg)."""
    return w[a] * (1.0 - s) ** 2 + w[a + 1] * s * s + w[b] * (1.0 - t) ** 2 + w[b + 1] * t * t


@nb.njit(cache=True, error_model="numpy")
def broad_phase(pos, x0, rows, seg0, radius, lo, hi, pairs):
    """Candidate pairs of segments of different lines whose swept boxes overlap.

    rows: (S,) int, the first node row of each segment (a segment joins rows i and i + 1); the
    segments of line l are rows[seg0[l]:seg0[l + 1]] (seg0 (L + 1,) int). radius: (L,) m.
    lo, hi: (≥ S, 3) m scratch (the swept boxes). pairs: (P, 2) int out, indices into ``rows``
    (the first from the lower-numbered line). Returns (pairs found, pairs dropped for want of
    room).
    """
    n_lines = seg0.shape[0] - 1
    for ln in range(n_lines):
        r = radius[ln] + MARGIN
        for k in range(seg0[ln], seg0[ln + 1]):
            i = rows[k]
            for a in range(3):
                v0 = min(x0[i, a], x0[i + 1, a])
                v1 = max(x0[i, a], x0[i + 1, a])
                lo[k, a] = min(v0, pos[i, a], pos[i + 1, a]) - r
                hi[k, a] = max(v1, pos[i, a], pos[i + 1, a]) + r
    box_lo = np.empty((n_lines, 3))
    box_hi = np.empty((n_lines, 3))
    for ln in range(n_lines):
        for a in range(3):
            box_lo[ln, a] = np.inf
            box_hi[ln, a] = -np.inf
        for k in range(seg0[ln], seg0[ln + 1]):
            for a in range(3):
                box_lo[ln, a] = min(box_lo[ln, a], lo[k, a])
                box_hi[ln, a] = max(box_hi[ln, a], hi[k, a])
    found = 0
    dropped = 0
    cand_a = np.empty(rows.shape[0], dtype=np.int64)
    cand_b = np.empty(rows.shape[0], dtype=np.int64)
    key_b = np.empty(rows.shape[0])
    for la in range(n_lines):
        for lb in range(la + 1, n_lines):
            # The common box of the two lines; none: they cannot touch this step.
            c_lo = np.empty(3)
            c_hi = np.empty(3)
            apart = False
            for a in range(3):
                c_lo[a] = max(box_lo[la, a], box_lo[lb, a])
                c_hi[a] = min(box_hi[la, a], box_hi[lb, a])
                apart = apart or c_lo[a] > c_hi[a]
            if apart:
                continue
            axis = 0
            for a in range(1, 3):
                if c_hi[a] - c_lo[a] > c_hi[axis] - c_lo[axis]:
                    axis = a
            na = 0
            for k in range(seg0[la], seg0[la + 1]):
                inside = True
                for a in range(3):
                    inside = inside and lo[k, a] <= c_hi[a] and hi[k, a] >= c_lo[a]
                if inside:
                    cand_a[na] = k
                    na += 1
            nb_ = 0
            for k in range(seg0[lb], seg0[lb + 1]):
                inside = True
                for a in range(3):
                    inside = inside and lo[k, a] <= c_hi[a] and hi[k, a] >= c_lo[a]
                if inside:
                    cand_b[nb_] = k
                    key_b[nb_] = lo[k, axis]
                    nb_ += 1
            if na == 0 or nb_ == 0:
                continue
            order = np.argsort(key_b[:nb_])
            for i in range(na):
                ka = cand_a[i]
                for j in range(nb_):
                    kb = cand_b[order[j]]
                    if lo[kb, axis] > hi[ka, axis]:
                        break  # sorted by lo: the rest start beyond this segment
                    if hi[kb, axis] < lo[ka, axis]:
                        continue
                    overlap = True
                    for a in range(3):
                        overlap = overlap and lo[kb, a] <= hi[ka, a] and hi[kb, a] >= lo[ka, a]
                    if not overlap:
                        continue
                    if found < pairs.shape[0]:
                        pairs[found, 0] = ka
                        pairs[found, 1] = kb
                        found += 1
                    else:
                        dropped += 1
    return found, dropped


@nb.njit(cache=True, error_model="numpy")
def settle(pos, x0, w, rows, seg0, radius, lo, hi, pairs, lam):
    """Find the candidate pairs (:func:`broad_phase`) and push apart every pair that overlaps or
    passed through the other within the step (continuous: the side is the one at the start of
    the step), a few Gauss–Seidel passes.

    pos, x0: (M, 3) m now (moved) and at the start of the step. w: (M,) 1/kg (0: held).
    rows, seg0, radius: see :func:`broad_phase`. lo, hi: (≥ S, 3) scratch; pairs (P, 2) int out;
    lam: (≥ P,) kg m out, each pair's accumulated push. Returns (pairs found, pairs dropped).
    """
    found, dropped = broad_phase(pos, x0, rows, seg0, radius, lo, hi, pairs)
    if found == 0:
        return 0, dropped
    line_of = _line_of(rows, seg0)
    for p in range(found):
        lam[p] = 0.0
    for _ in range(PASSES):
        for p in range(found):
            ka, kb = pairs[p, 0], pairs[p, 1]
            a, b = rows[ka], rows[kb]
            s, t = closest(pos, a, b)
            nx, ny, nz = _normal(pos, x0, a, b, s, t)
            gap = _gap(pos, a, s, b, t, nx, ny, nz) - radius[line_of[ka]] - radius[line_of[kb]]
            if gap >= 0.0:
                continue
            wsum = _weight(w, a, s, b, t)
            if wsum <= 0.0:
                continue  # both held at both ends: nothing can move
            d = -gap / wsum
            lam[p] += d
            _move(pos, w, a, s, b, t, d, nx, ny, nz)
    return found, dropped


@nb.njit(cache=True, error_model="numpy")
def collide(
    pos,
    x0,
    w,
    rows,
    seg0,
    radius,
    mu,
    abrasive,
    dt,
    wear,
    worn_by,
    push,
    line_force,
    pair_force,
    lo,
    hi,
    pairs,
    lam,
):
    """Line-on-line contact for one step (see the module's description), in place: push apart
    (:func:`settle`), then friction and wear at every pair that pushed.

    pos, x0, w, rows, seg0, radius: as :func:`settle`. mu (L,) Coulomb coefficients, abrasive
    (L,) 1/m abrasiveness of each line. dt: s. Out (added to): wear (M,) N strength lost by the
    segment from row i; worn_by (M,) int the line that last wore it; push (M, 3) N the contact
    force on each node this step; line_force (L,) N the total normal force on each line;
    pair_force (L, L) N the normal force between each two lines (both ways). lo, hi, pairs, lam:
    scratch. Returns (pairs that pushed, candidate pairs dropped for want of room).
    """
    found, dropped = settle(pos, x0, w, rows, seg0, radius, lo, hi, pairs, lam)
    line_of = _line_of(rows, seg0)
    pushed = 0
    dt2 = dt * dt
    for p in range(found):
        if lam[p] <= 0.0:
            continue
        pushed += 1
        ka, kb = pairs[p, 0], pairs[p, 1]
        la, lb = line_of[ka], line_of[kb]
        a, b = rows[ka], rows[kb]
        s, t = closest(pos, a, b)
        nx, ny, nz = _normal(pos, x0, a, b, s, t)
        wsum = _weight(w, a, s, b, t)
        # The two material points' relative sliding over the step, tangential to n.
        rx = (_point(pos, a, s, 0) - _point(x0, a, s, 0)) - (
            _point(pos, b, t, 0) - _point(x0, b, t, 0)
        )
        ry = (_point(pos, a, s, 1) - _point(x0, a, s, 1)) - (
            _point(pos, b, t, 1) - _point(x0, b, t, 1)
        )
        rz = (_point(pos, a, s, 2) - _point(x0, a, s, 2)) - (
            _point(pos, b, t, 2) - _point(x0, b, t, 2)
        )
        rn = rx * nx + ry * ny + rz * nz
        tx, ty, tz = rx - rn * nx, ry - rn * ny, rz - rn * nz
        slide = math.sqrt(tx * tx + ty * ty + tz * tz)
        lam_t = 0.0
        if slide > 1e-15 and wsum > 0.0:
            tx /= slide
            ty /= slide
            tz /= slide
            # Coulomb: the friction impulse is at most μ × the normal one.
            lam_t = min(slide / wsum, math.sqrt(mu[la] * mu[lb]) * lam[p])
            _move(pos, w, a, s, b, t, -lam_t, tx, ty, tz)
        slip = max(slide - lam_t * wsum, 0.0)
        f_n = lam[p] / dt2
        f_t = lam_t / dt2
        wear[a] += abrasive[lb] * f_n * slip
        worn_by[a] = lb
        wear[b] += abrasive[la] * f_n * slip
        worn_by[b] = la
        for k, g in ((a, 1.0 - s), (a + 1, s)):
            push[k, 0] += g * (f_n * nx - f_t * tx)
            push[k, 1] += g * (f_n * ny - f_t * ty)
            push[k, 2] += g * (f_n * nz - f_t * tz)
        for k, g in ((b, 1.0 - t), (b + 1, t)):
            push[k, 0] -= g * (f_n * nx - f_t * tx)
            push[k, 1] -= g * (f_n * ny - f_t * ty)
            push[k, 2] -= g * (f_n * nz - f_t * tz)
        line_force[la] += f_n
        line_force[lb] += f_n
        pair_force[la, lb] += f_n
        pair_force[lb, la] += f_n
    return pushed, dropped


@nb.njit(cache=True, error_model="numpy", inline="always")
def _line_of(rows, seg0):
    out = np.empty(rows.shape[0], dtype=np.int64)
    for ln in range(seg0.shape[0] - 1):
        for k in range(seg0[ln], seg0[ln + 1]):
            out[k] = ln
    return out


@nb.njit(cache=True, error_model="numpy", inline="always")
def _gap(pos, a, s, b, t, nx, ny, nz):
    return (
        (_point(pos, a, s, 0) - _point(pos, b, t, 0)) * nx
        + (_point(pos, a, s, 1) - _point(pos, b, t, 1)) * ny
        + (_point(pos, a, s, 2) - _point(pos, b, t, 2)) * nz
    )


@nb.njit(cache=True, error_model="numpy")
def weakest(strength, wear, tension, start, count):
    """The segment (index from ``start``) of rows start .. start + count that parts now, or −1:
    one whose strength (N) less its wear (N) is below its tension (N), or is gone; of several,
    the most overloaded. strength, wear, tension: (M,) by segment row."""
    best = -1
    worst = 0.0
    for i in range(count):
        r = start + i
        left = strength[r] - wear[r]
        over = tension[r] - left
        if (over > 0.0 or left <= 0.0) and (best < 0 or over > worst):
            best = i
            worst = over
    return best
