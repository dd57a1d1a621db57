"""Lift and drag of flat rectangular plates (paper §3.2–3.3), per strip and for a whole kite.

Coefficients come from measured tables (``physics/data/*.csv``) for plates of aspect ratio
AR = b/c = 0.68 and 1.48, blended linearly in AR and in α. Above 45° two models are offered:

- ``"paper"`` (default, paper eqs. 3–4, after Wang 2008): CL = CL(45°)·sin 2α,
  CD = CD(45°)·(1 − cos 2α). It overestimates broadside drag (CD(90°) = 2·CD(45°) ≈ 2.4).
- ``"flat-plate"``: a Hoerner-type normal-force model. The normal-force coefficient
  C_N = CL·cos α + CD·sin α is blended linearly in α from its measured 45° value to the broadside
  value of a low-aspect-ratio plate, C_N(90°) = 1.17 (Hoerner 1965, square plate), and the small
  chordwise coefficient C_C = CD·cos α − CL·sin α decays as cos α / cos 45°. Both are continuous at
  45° by construction.

Forces, eqs. (1)–(2): L = ½ CL ρ S |U|² l̂ with l̂ the direction of (U × n) × U taken toward the
leeward side, and D = ½ CD ρ S |U| U. CL and CD are read at the acute angle between the flow and the
plate, so one set of formulas serves every quadrant; the lift flips with the face the flow hits.

The resultant acts at r(α)·c from the leading edge (Ito & Komura 1979), r(α) = r(20°) below 20°.
Pitch strips see the flow projected on the kite's y–z plane, roll strips on its z–x plane, where the
chord runs along the span (so a roll strip's AR is its height over its width). See docs/physics.md
for how the two decompositions are combined.
"""

from __future__ import annotations

import math
from pathlib import Path

import numba as nb
import numpy as np

DATA = Path(__file__).parent / "data"
MODELS = ("paper", "flat-plate")
MODEL_PAPER = 0
MODEL_FLAT_PLATE = 1
AR_LOW = 0.68
AR_HIGH = 1.48
CN_BROADSIDE = 1.17  # Hoerner (1965): flat square plate normal to the flow.
PLANE_PITCH = 0
PLANE_ROLL = 1


def _load_tables() -> tuple[np.ndarray, np.ndarray]:
    coeff = np.loadtxt(DATA / "plate_coefficients.csv", delimiter=",", comments="#", skiprows=7)
    if coeff.shape != (46, 5) or not np.array_equal(coeff[:, 0], np.arange(46.0)):
        raise RuntimeError("plate_coefficients.csv must hold alpha 0..45 deg in 1 deg steps")
    cop = np.loadtxt(DATA / "centre_of_pressure.csv", delimiter=",", comments="#", skiprows=6)
    if cop.shape != (71, 2) or not np.array_equal(cop[:, 0], np.arange(20.0, 91.0)):
        raise RuntimeError("centre_of_pressure.csv must hold alpha 20..90 deg in 1 deg steps")
    # r on a 0..90 deg grid, held at r(20 deg) below 20 deg.
    r = np.concatenate([np.full(20, cop[0, 1]), cop[:, 1]])
    return np.ascontiguousarray(coeff[:, 1:]), r


#: (46, 4): CL(AR 0.68), CD(AR 0.68), CL(AR 1.48), CD(AR 1.48) at α = 0..45°, 1° steps.
TABLE, R_TABLE = _load_tables()
#: (91,): r(α) at α = 0..90°, 1° steps.


def model_code(name: str) -> int:
    """Index of a high-α model name in :data:`MODELS`; ValueError names the choices."""
    if name not in MODELS:
        raise ValueError(f"unknown aerodynamic model {name!r}; choose one of {', '.join(MODELS)}")
    return MODELS.index(name)


@nb.njit(cache=True, error_model="numpy", inline="always")
def _lerp_table(table: np.ndarray, col: int, alpha_deg: float) -> float:
    i = min(int(alpha_deg), table.shape[0] - 2)
    t = alpha_deg - i
    return table[i, col] * (1.0 - t) + table[i + 1, col] * t


@nb.njit(cache=True, error_model="numpy")
def measured(alpha_deg: float, aspect_ratio: float, table: np.ndarray) -> tuple[float, float]:
    """CL, CD at 0 <= α <= 45° (degrees) for a plate of ``aspect_ratio``, from the tables.

    Weights (1.48 − AR)/0.8 on the AR 0.68 table and (AR − 0.68)/0.8 on the AR 1.48 table;
    AR outside [0.68, 1.48] is clamped to the nearer table (no extrapolation of measured data).
    """
    w_high = (min(max(aspect_ratio, AR_LOW), AR_HIGH) - AR_LOW) / (AR_HIGH - AR_LOW)
    w_low = 1.0 - w_high
    cl = w_low * _lerp_table(table, 0, alpha_deg) + w_high * _lerp_table(table, 2, alpha_deg)
    cd = w_low * _lerp_table(table, 1, alpha_deg) + w_high * _lerp_table(table, 3, alpha_deg)
    return cl, cd


@nb.njit(cache=True, error_model="numpy")
def coefficients(
    alpha: float, aspect_ratio: float, model: int, table: np.ndarray, r_table: np.ndarray
) -> tuple[float, float, float]:
    """CL, CD and r at the acute angle of attack ``alpha`` (rad, 0..π/2) for ``aspect_ratio``."""
    a_deg = min(max(math.degrees(alpha), 0.0), 90.0)
    ri = min(int(a_deg), 89)
    rt = a_deg - ri
    r = r_table[ri] * (1.0 - rt) + r_table[ri + 1] * rt
    if a_deg <= 45.0:
        cl, cd = measured(a_deg, aspect_ratio, table)
        return cl, cd, r
    cl45, cd45 = measured(45.0, aspect_ratio, table)
    if model == MODEL_PAPER:
        return cl45 * math.sin(2.0 * alpha), cd45 * (1.0 - math.cos(2.0 * alpha)), r
    c45 = math.sqrt(0.5)
    cn45 = (cl45 + cd45) * c45
    cc45 = (cd45 - cl45) * c45
    frac = (a_deg - 45.0) / 45.0
    cn = cn45 + (CN_BROADSIDE - cn45) * frac
    cc = cc45 * math.cos(alpha) / c45
    sa, ca = math.sin(alpha), math.cos(alpha)
    return cn * ca - cc * sa, cn * sa + cc * ca, r


@nb.njit(cache=True, error_model="numpy")
def strip_force(
    u: np.ndarray,
    plane: int,
    x0: float,
    y0: float,
    x1: float,
    y1: float,
    area_scale: float,
    rho: float,
    model: int,
    table: np.ndarray,
    r_table: np.ndarray,
    force: np.ndarray,
    point: np.ndarray,
) -> float:
    """Lift + drag of one rectangular strip, body frame.

    u: (3,) m/s, airflow relative to the strip, body frame (not yet projected).
    plane: ``PLANE_PITCH`` (flow projected on y–z, chord along y) or ``PLANE_ROLL`` (z–x, chord
        along x).
    x0, y0, x1, y1: m, strip bounds in the body frame.
    area_scale: S/S₀ from the spar's bow (paper §3.6), dimensionless.
    rho: kg/m³ air density.
    force: (3,) N out, lift + drag in the body frame (in the chosen plane).
    point: (3,) m out, working point (r·c from the leading edge) in the body frame.
    Returns the signed angle of attack in that plane (rad): positive when the flow hits the front.
    """
    b = x1 - x0
    h = y1 - y0
    if plane == PLANE_PITCH:
        uc = u[1]  # chordwise component
        chord = h
        ar = b / h
    else:
        uc = u[0]
        chord = b
        ar = h / b
    un = u[2]
    speed2 = uc * uc + un * un
    force[0] = 0.0
    force[1] = 0.0
    force[2] = 0.0
    xm = 0.5 * (x0 + x1)
    ym = 0.5 * (y0 + y1)
    point[0] = xm
    point[1] = ym
    point[2] = 0.0
    if speed2 < 1e-18:
        return 0.0
    speed = math.sqrt(speed2)
    sin_a = abs(un) / speed
    alpha = math.asin(min(sin_a, 1.0))
    cl, cd, r = coefficients(alpha, ar, model, table, r_table)
    q_s = 0.5 * rho * b * h * area_scale * speed2
    # Drag along the projected flow.
    fd_c = q_s * cd * uc / speed
    fd_n = q_s * cd * un / speed
    # Lift: unit vector ⟂ U in the plane, toward the leeward side: sign(U·n)·(n − (n·Û)Û)/cos α.
    cos_a = math.sqrt(max(1.0 - sin_a * sin_a, 0.0))
    fl_c = 0.0
    fl_n = 0.0
    if cos_a > 1e-9:
        s = 1.0 if un >= 0.0 else -1.0
        # n = (0, 1) in (chord, normal) coordinates; n·Û = un/speed.
        lc = -(un / speed) * (uc / speed)
        ln = 1.0 - (un / speed) * (un / speed)
        fl_c = q_s * cl * s * lc / cos_a
        fl_n = q_s * cl * s * ln / cos_a
    fc = fd_c + fl_c
    fn = fd_n + fl_n
    # Leading edge: the edge the chordwise flow comes from.
    if plane == PLANE_PITCH:
        force[1] = fc
        force[2] = fn
        point[1] = (y1 - r * chord) if uc < 0.0 else (y0 + r * chord)
        return math.atan2(un, -uc)
    force[0] = fc
    force[2] = fn
    point[0] = (x1 - r * chord) if uc < 0.0 else (x0 + r * chord)
    return math.atan2(un, -uc)


def plate_coefficients(
    alpha_deg: float, aspect_ratio: float, model: str = "paper"
) -> tuple[float, float, float]:
    """Python-side CL, CD, r for |α| ≤ 90° (degrees) and an aspect ratio (b/c)."""
    if not math.isfinite(alpha_deg) or not 0.0 <= alpha_deg <= 90.0:
        raise ValueError(f"alpha must be within 0..90 deg, got {alpha_deg}")
    if not math.isfinite(aspect_ratio) or aspect_ratio <= 0:
        raise ValueError(f"aspect ratio must be a positive number, got {aspect_ratio}")
    cl, cd, r = coefficients(
        math.radians(alpha_deg), aspect_ratio, model_code(model), TABLE, R_TABLE
    )
    return float(cl), float(cd), float(r)


def forces(
    u: np.ndarray, normal: np.ndarray, area: float, cl: float, cd: float, rho: float = 1.225
) -> tuple[np.ndarray, np.ndarray]:
    """Eqs. (1)–(2) for one plate: lift and drag (3,) N from flow ``u`` (3,) m/s, unit ``normal``.

    ``cl`` and ``cd`` are the coefficients at the plate's acute angle of attack (CL ≥ 0); the
    lift's direction is that of (U × n) × U turned to the leeward side, its magnitude ½ CL ρ S |U|².
    """
    u = np.asarray(u, float)
    n = np.asarray(normal, float)
    speed = float(np.linalg.norm(u))
    if speed == 0.0:
        return np.zeros(3), np.zeros(3)
    drag = 0.5 * cd * rho * area * speed * u
    lvec = np.cross(np.cross(u, n), u)
    norm = float(np.linalg.norm(lvec))
    if norm < 1e-12 * speed * speed:
        return np.zeros(3), drag
    side = 1.0 if float(u @ n) >= 0.0 else -1.0
    lift = 0.5 * cl * rho * area * speed * speed * side * lvec / norm
    return lift, drag
