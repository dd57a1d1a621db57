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


@nb.njit(cache=True, inline="always")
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


@nb.njit(cache=True, inline="always")
def rotate_inv(q: np.ndarray, v0: float, v1: float, v2: float, out: np.ndarray):
    """out (3,) = R(q)ᵀ v."""
    qc = np.empty(4)
    qc[0] = q[0]
    qc[1] = -q[1]
    qc[2] = -q[2]
    qc[3] = -q[3]
    rotate(qc, v0, v1, v2, out)


@nb.njit(cache=True)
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


@nb.njit(cache=True)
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
    """(3, 3) rotation matrix of a unit quaternion (w, x, y, z)."""
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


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
    from scipy.spatial.transform import Rotation

    a = math.radians(wind_dir_deg)
    rw = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1.0]])
    rel = (rw @ UPRIGHT).T @ quat_to_matrix(np.asarray(q, float))
    pitch, roll, yaw = Rotation.from_matrix(rel).as_euler("XYZ", degrees=True)
    return float(-pitch), float(roll), float(yaw)
