"""The kite as a 6-DOF rigid body (paper §3.3, §3.6).

State per kite: CG position (3,) m and velocity (3,) m/s in the world frame, unit quaternion
(w, x, y, z) body→world, angular velocity (3,) rad/s in the body frame.

Integration is semi-implicit (symplectic) Euler: forces at the step's start give the new velocity,
which moves the body; the rotation is applied as the exact exponential of ω·dt on the quaternion
and renormalised, so the quaternion stays unit to round-off. At dt = 1 ms the kite's fastest
rotational mode (pitch against the bridle, ~10 Hz) is resolved with a wide margin.

The spar's bow (eq. 6): d(x) = P/(48 E I)·(l − 2x)(l² + 2lx − 2x²) for 0 ≤ x ≤ l/2, with P the
line tension. The bowed spar keeps its length, so its projected length is l′ = l·l/arc(d), and the
sail's area is S = S₀·l′/l.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

BOW_SAMPLES = 16


@nb.njit(cache=True, error_model="numpy", inline="always")
def rotate(q: np.ndarray, v0: float, v1: float, v2: float, out: np.ndarray):
    """out (3,) = R(q) v, q = (w, x, y, z)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    # t = 2 q_vec × v
    tx = 2.0 * (y * v2 - z * v1)
    ty = 2.0 * (z * v0 - x * v2)
    tz = 2.0 * (x * v1 - y * v0)
    out[0] = v0 + w * tx + (y * tz - z * ty)
    out[1] = v1 + w * ty + (z * tx - x * tz)
    out[2] = v2 + w * tz + (x * ty - y * tx)


@nb.njit(cache=True, error_model="numpy", inline="always")
def rotate_inv(q: np.ndarray, v0: float, v1: float, v2: float, out: np.ndarray):
    """out (3,) = R(q)ᵀ v (no allocation: this runs for every strip of every step)."""
    w, x, y, z = q[0], -q[1], -q[2], -q[3]
    tx = 2.0 * (y * v2 - z * v1)
    ty = 2.0 * (z * v0 - x * v2)
    tz = 2.0 * (x * v1 - y * v0)
    out[0] = v0 + w * tx + (y * tz - z * ty)
    out[1] = v1 + w * ty + (z * tx - x * tz)
    out[2] = v2 + w * tz + (x * ty - y * tx)


@nb.njit(cache=True, error_model="numpy", inline="always")
def rotate3(q: np.ndarray, v0: float, v1: float, v2: float) -> tuple[float, float, float]:
    """R(q) v as three floats (no output array)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    tx = 2.0 * (y * v2 - z * v1)
    ty = 2.0 * (z * v0 - x * v2)
    tz = 2.0 * (x * v1 - y * v0)
    return (
        v0 + w * tx + (y * tz - z * ty),
        v1 + w * ty + (z * tx - x * tz),
        v2 + w * tz + (x * ty - y * tx),
    )


@nb.njit(cache=True, error_model="numpy", inline="always")
def rotate_inv3(q: np.ndarray, v0: float, v1: float, v2: float) -> tuple[float, float, float]:
    """R(q)ᵀ v as three floats (no output array)."""
    w, x, y, z = q[0], -q[1], -q[2], -q[3]
    tx = 2.0 * (y * v2 - z * v1)
    ty = 2.0 * (z * v0 - x * v2)
    tz = 2.0 * (x * v1 - y * v0)
    return (
        v0 + w * tx + (y * tz - z * ty),
        v1 + w * ty + (z * tx - x * tz),
        v2 + w * tz + (x * ty - y * tx),
    )


@nb.njit(cache=True, error_model="numpy")
def integrate_rotation(q: np.ndarray, w0: float, w1: float, w2: float, dt: float):
    """q ← q ⊗ exp(½ ω dt), ω body frame rad/s; renormalised."""
    wn = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    th = 0.5 * wn * dt
    if wn > 1e-12:
        s = math.sin(th) / wn
        dw, dx, dy, dz = math.cos(th), w0 * s, w1 * s, w2 * s
    else:
        dw, dx, dy, dz = 1.0, 0.5 * w0 * dt, 0.5 * w1 * dt, 0.5 * w2 * dt
    a, b, c, d = q[0], q[1], q[2], q[3]
    q[0] = a * dw - b * dx - c * dy - d * dz
    q[1] = a * dx + b * dw + c * dz - d * dy
    q[2] = a * dy - b * dz + c * dw + d * dx
    q[3] = a * dz + b * dy - c * dx + d * dw
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    for i in range(4):
        q[i] /= n


@nb.njit(cache=True, error_model="numpy")
def bow(tension: float, span: float, ei: float) -> tuple[float, float]:
    """Centre deflection d(0) (m) and area ratio S/S₀ = l′/l of the bowed cross spar (eq. 6).

    tension: N, line pull P. span: m, spar length l. ei: N m², E·I (inf → rigid).
    """
    if not (ei < 1e300) or tension <= 0.0:
        return 0.0, 1.0
    k = tension / (48.0 * ei)
    half = 0.5 * span
    arc = 0.0
    xp = 0.0
    dp = k * span**3
    for i in range(1, BOW_SAMPLES + 1):
        x = half * i / BOW_SAMPLES
        d = k * (span - 2 * x) * (span * span + 2 * span * x - 2 * x * x)
        arc += math.sqrt((x - xp) ** 2 + (d - dp) ** 2)
        xp = x
        dp = d
    # The spar keeps its length: scale the curve so its arc is l/2; the projection shrinks.
    return k * span**3 * (half / arc), half / arc


def spar_deflection(x: np.ndarray, tension: float, span: float, ei: float) -> np.ndarray:
    """Eq. (6) as written: d(x) = P/(48EI)·(l − 2x)(l² + 2lx − 2x²), m, for 0 ≤ |x| ≤ l/2 (m).

    The deflection of a simply supported beam of length l under a central load P (N), measured
    from the line through its ends; d(0) = P l³ / (48 E I).
    """
    u = np.clip(np.abs(np.asarray(x, dtype=float)), 0.0, span / 2)
    return tension / (48.0 * ei) * (span - 2 * u) * (span**2 + 2 * span * u - 2 * u * u)


def deflection_profile(x: np.ndarray, tension: float, span: float, ei: float) -> np.ndarray:
    """Bow d(x) (m) of the cross spar at span positions ``x`` (m from the centre, |x| ≤ l′/2).

    The curve is eq. (6) scaled so that the spar keeps its length (paper Fig. 9(b)); d is measured
    toward the back of the sail (+z) relative to the tips: the centre is at d(0), the tips at 0.
    """
    x = np.asarray(x, dtype=float)
    d0, ratio = bow(float(tension), float(span), float(ei))
    if d0 == 0.0:
        return np.zeros_like(x)
    k = tension / (48.0 * ei)
    u = np.clip(np.abs(x) / ratio, 0.0, span / 2)
    return ratio * k * (span - 2 * u) * (span**2 + 2 * span * u - 2 * u * u)


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """(3, 3) rotation matrix of a unit quaternion (w, x, y, z); (..., 3, 3) of quaternions
    (..., 4)."""
    w, x, y, z = np.moveaxis(np.asarray(q, float), -1, 0)
    rows = (
        (1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
        (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
        (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)),
    )
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def matrix_to_quat(m: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix (3, 3)."""
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(m).as_quat()
    return np.array([w, x, y, z])


#: Reference attitude for read-outs: upright, facing the flyer who looks downwind (+X):
#: body x → world +Y, body y → world +Z, body z → world +X.
UPRIGHT = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def euler_angles(q: np.ndarray, wind_dir_deg: float = 0.0) -> tuple[float, float, float]:
    """Pitch, roll, yaw (deg): intrinsic rotations about the body x (span), y (centreline) and
    z (normal) axes, in that order, from the upright attitude facing the flyer (``UPRIGHT``, turned
    to the wind direction). Pitch is positive when the nose tips upwind, toward the flyer, as a
    climbing kite does (in level wind a flying kite sits at pitch ≈ 90° − α); it is the rotation
    about −x. Roll and yaw follow the right-hand rule about +y and +z.
    """
    pitch, roll, yaw = euler_angles_many(q, wind_dir_deg)[0]
    return float(pitch), float(roll), float(yaw)


def euler_angles_many(q: np.ndarray, wind_dir_deg: float = 0.0) -> np.ndarray:
    """:func:`euler_angles` of each quaternion of ``q`` (N, 4): (N, 3) pitch, roll, yaw (deg),
    in one vectorised pass (a flight's log of thousands of rows)."""
    from scipy.spatial.transform import Rotation

    q = np.asarray(q, float).reshape(-1, 4)
    if not len(q):
        return np.zeros((0, 3))
    a = math.radians(wind_dir_deg)
    rw = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1.0]])
    m = quat_to_matrix(q)
    rel = (rw @ UPRIGHT).T @ m
    out = Rotation.from_matrix(rel).as_euler("XYZ", degrees=True)
    out[:, 0] = -out[:, 0]
    return out


@nb.njit(cache=True, error_model="numpy")
def integrate(ki, force, moment, mass, inertia, inv_inertia, pos, vel, quat, omega, dt):
    """Translate and rotate kite ``ki`` by one step (semi-implicit Euler), in place.

    force: (3,) N world; moment: (3,) N m body, about the CG. mass: (K,) kg; inertia,
    inv_inertia: (K, 3, 3) body. pos, vel: (K, 3) m, m/s; quat: (K, 4); omega: (K, 3) rad/s body.
    Euler's equations with the gyroscopic term: I ω̇ = M − ω × I ω.
    """
    inv_mass = 1.0 / mass[ki]
    for a in range(3):
        vel[ki, a] += force[a] * inv_mass * dt
        pos[ki, a] += vel[ki, a] * dt
    w = omega[ki]
    ii = inertia[ki]
    iw0 = ii[0, 0] * w[0] + ii[0, 1] * w[1] + ii[0, 2] * w[2]
    iw1 = ii[1, 0] * w[0] + ii[1, 1] * w[1] + ii[1, 2] * w[2]
    iw2 = ii[2, 0] * w[0] + ii[2, 1] * w[1] + ii[2, 2] * w[2]
    m0 = moment[0] - (w[1] * iw2 - w[2] * iw1)
    m1 = moment[1] - (w[2] * iw0 - w[0] * iw2)
    m2 = moment[2] - (w[0] * iw1 - w[1] * iw0)
    inv_i = inv_inertia[ki]
    for a in range(3):
        w[a] += dt * (inv_i[a, 0] * m0 + inv_i[a, 1] * m1 + inv_i[a, 2] * m2)
    integrate_rotation(quat[ki], w[0], w[1], w[2], dt)


@nb.njit(cache=True, error_model="numpy")
def inverse_mass_at(q, r, d0, d1, d2, mass, inv_inertia):
    """Effective inverse mass (1/kg) of the body point ``r`` (3,) m body for a push along the
    world unit vector d: 1/m + (r × d_b)ᵀ I⁻¹ (r × d_b), d_b the direction in the body frame."""
    db = np.empty(3)
    rotate_inv(q, d0, d1, d2, db)
    cx = r[1] * db[2] - r[2] * db[1]
    cy = r[2] * db[0] - r[0] * db[2]
    cz = r[0] * db[1] - r[1] * db[0]
    ia = inv_inertia
    w = 1.0 / mass
    w += cx * (ia[0, 0] * cx + ia[0, 1] * cy + ia[0, 2] * cz)
    w += cy * (ia[1, 0] * cx + ia[1, 1] * cy + ia[1, 2] * cz)
    w += cz * (ia[2, 0] * cx + ia[2, 1] * cy + ia[2, 2] * cz)
    return w


@nb.njit(cache=True, error_model="numpy")
def apply_impulse(ki, jx, jy, jz, r, mass, inv_inertia, pos, vel, quat, omega, dt):
    """An impulse J (N s, world) at the body point ``r`` (3,) m of kite ``ki``, as a velocity
    change and the position and attitude change it makes over dt (the shortening's reaction)."""
    inv_mass = 1.0 / mass
    vel[ki, 0] += jx * inv_mass
    vel[ki, 1] += jy * inv_mass
    vel[ki, 2] += jz * inv_mass
    pos[ki, 0] += jx * inv_mass * dt
    pos[ki, 1] += jy * inv_mass * dt
    pos[ki, 2] += jz * inv_mass * dt
    jb = np.empty(3)
    rotate_inv(quat[ki], jx, jy, jz, jb)
    mx = r[1] * jb[2] - r[2] * jb[1]
    my = r[2] * jb[0] - r[0] * jb[2]
    mz = r[0] * jb[1] - r[1] * jb[0]
    ia = inv_inertia
    dw0 = ia[0, 0] * mx + ia[0, 1] * my + ia[0, 2] * mz
    dw1 = ia[1, 0] * mx + ia[1, 1] * my + ia[1, 2] * mz
    dw2 = ia[2, 0] * mx + ia[2, 1] * my + ia[2, 2] * mz
    omega[ki, 0] += dw0
    omega[ki, 1] += dw1
    omega[ki, 2] += dw2
    integrate_rotation(quat[ki], dw0, dw1, dw2, dt)
