"""Contact with the ground: masses and rigid kites resting on it, sliding, and leaving it.

The ground pushes back, never pulls: a point in contact loses its velocity into the ground (no
bounce: paper, bamboo and line on grass keep none of it) and Coulomb friction takes at most
``mu`` times that normal impulse off its sliding velocity. A kite is a rigid body touching the
ground at a few points (the corners of its sail's convex hull, :func:`hull_points`); their
impulses are solved one after another, a few sweeps over the contacts (sequential impulses,
Catto 2005), so a kite on the ground rests there, tips over, is dragged along by its line, or
flies off as soon as its lift and the line's pull exceed its weight (a point moving away from
the ground gets no impulse).

Where the points are and which of them touch is the caller's (``physics.sim`` samples the
heightfield); this module only does the impulses. Everything here is compiled and updates its
arrays in place.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from physics import kite

#: Passes of sequential impulses over a kite's contacts per step. A numerical choice, not a
#: physical knob: with 4 a flat kite lying on its four corners settles without creeping
#: (each pass moves the impulses toward the simultaneous solution).
SWEEPS = 4


def hull_points(points: np.ndarray) -> np.ndarray:
    """The convex hull (H, 2) m, counter-clockwise, of planar points (N, 2) m (Andrew's monotone
    chain); collinear and repeated points are dropped."""
    pts = sorted({(round(float(x), 12), round(float(y), 12)) for x, y in np.asarray(points)})
    if len(pts) < 3:
        return np.array(pts, dtype=float).reshape(-1, 2)

    def cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1], dtype=float)


@nb.njit(cache=True, error_model="numpy", inline="always")
def node(pos, vel, n, ground, nx, ny, nz, mu):
    """Mass ``n`` (rows of pos, vel: (M, 3) m, m/s) below the ground height ``ground`` m goes
    back up onto it; its velocity into the ground (unit normal (nx, ny, nz)) is removed and
    friction takes up to ``mu`` × that off its sliding speed."""
    pos[n, 2] = ground
    vn = vel[n, 0] * nx + vel[n, 1] * ny + vel[n, 2] * nz
    if vn >= 0.0:
        return
    vel[n, 0] -= vn * nx
    vel[n, 1] -= vn * ny
    vel[n, 2] -= vn * nz
    # What is left is tangential; Coulomb: the friction impulse is at most mu × the normal one.
    s = math.sqrt(vel[n, 0] ** 2 + vel[n, 1] ** 2 + vel[n, 2] ** 2)
    if s > 0.0:
        keep = max(s + mu * vn, 0.0) / s
        for a in range(3):
            vel[n, a] *= keep


@nb.njit(cache=True, error_model="numpy", inline="always")
def _point_velocity(ki, r, quat, vel, omega, out):
    """World velocity (3,) m/s of the body point r (3,) m of kite ``ki``: v + R(ω × r)."""
    w = omega[ki]
    kite.rotate(
        quat[ki],
        w[1] * r[2] - w[2] * r[1],
        w[2] * r[0] - w[0] * r[2],
        w[0] * r[1] - w[1] * r[0],
        out,
    )
    for a in range(3):
        out[a] += vel[ki, a]


@nb.njit(cache=True, error_model="numpy", inline="always")
def _push(ki, jx, jy, jz, r, mass, inv_inertia, quat, vel, omega):
    """An impulse J (N s, world) at the body point r (3,) m: changes v and ω only (the contact
    acts within the step; positions follow next step)."""
    vel[ki, 0] += jx / mass
    vel[ki, 1] += jy / mass
    vel[ki, 2] += jz / mass
    b0, b1, b2 = kite.rotate_inv3(quat[ki], jx, jy, jz)
    m0 = r[1] * b2 - r[2] * b1
    m1 = r[2] * b0 - r[0] * b2
    m2 = r[0] * b1 - r[1] * b0
    ia = inv_inertia
    for a in range(3):
        omega[ki, a] += ia[a, 0] * m0 + ia[a, 1] * m1 + ia[a, 2] * m2


@nb.njit(cache=True, error_model="numpy")
def body(ki, levers, normals, count, mu, mass, inv_inertia, quat, vel, omega):
    """Contact impulses on kite ``ki`` at ``count`` touching points: ``levers`` (≥ count, 3) m
    body frame (from the CG), ``normals`` (≥ count, 3) unit, world, out of the ground. mass: kg;
    inv_inertia: (3, 3) 1/(kg m²) body. Updates vel (K, 3) m/s and omega (K, 3) rad/s body.

    Each point's normal impulse is accumulated and kept ≥ 0 (the ground only pushes); its
    friction impulse is kept within mu × the normal one (Coulomb)."""
    jn = np.zeros(count)
    jt = np.zeros((count, 3))
    v = np.empty(3)
    q = quat[ki]
    for _ in range(SWEEPS):
        for i in range(count):
            r = levers[i]
            n0, n1, n2 = normals[i, 0], normals[i, 1], normals[i, 2]
            _point_velocity(ki, r, quat, vel, omega, v)
            vn = v[0] * n0 + v[1] * n1 + v[2] * n2
            acc = max(jn[i] - vn / kite.inverse_mass_at(q, r, n0, n1, n2, mass, inv_inertia), 0.0)
            d = acc - jn[i]
            jn[i] = acc
            _push(ki, d * n0, d * n1, d * n2, r, mass, inv_inertia, quat, vel, omega)
            # Friction against the slip that is left, within the Coulomb cone.
            _point_velocity(ki, r, quat, vel, omega, v)
            vn = v[0] * n0 + v[1] * n1 + v[2] * n2
            t0, t1, t2 = v[0] - vn * n0, v[1] - vn * n1, v[2] - vn * n2
            s = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
            if s < 1e-12:
                continue
            k = s / kite.inverse_mass_at(q, r, t0 / s, t1 / s, t2 / s, mass, inv_inertia)
            w0 = jt[i, 0] - k * t0 / s
            w1 = jt[i, 1] - k * t1 / s
            w2 = jt[i, 2] - k * t2 / s
            mag = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
            cap = mu * jn[i]
            if mag > cap:
                w0 *= cap / mag
                w1 *= cap / mag
                w2 *= cap / mag
            d0, d1, d2 = w0 - jt[i, 0], w1 - jt[i, 1], w2 - jt[i, 2]
            jt[i, 0], jt[i, 1], jt[i, 2] = w0, w1, w2
            _push(ki, d0, d1, d2, r, mass, inv_inertia, quat, vel, omega)
