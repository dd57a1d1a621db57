"""The stability bound on dt: what each explicit term of the step allows, and which sets it."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from physics import aero, tether
from physics.message import Message
from physics.sim.limits import WIND_SPEED_MAX

if TYPE_CHECKING:
    from physics.sim.model import Model
    from physics.sim.params import SimParams


@dataclass(frozen=True)
class DtBound:
    """The largest stable dt (s) and what sets it.

    dt: s. limit: the term that sets it, in words. terms: every term's bound (s), by name.
    """

    dt: float
    limit: str
    terms: dict[str, float]


def _normal_force_slope() -> float:
    """Largest |dC_N/dα| (per rad) of the plate tables over 0..90° and both models."""
    best = 0.0
    alphas = np.radians(np.linspace(0.0, 90.0, 181))
    for model in range(len(aero.MODELS)):
        for ar in (aero.AR_LOW, aero.AR_HIGH):
            cn = []
            for a in alphas:
                cl, cd, _ = aero.coefficients(float(a), ar, model, aero.TABLE, aero.R_TABLE)
                cn.append(cl * math.cos(a) + cd * math.sin(a))
            best = max(best, float(np.max(np.abs(np.gradient(cn, alphas)))))
    return best


_CN_SLOPE: list[float] = []


def bound(p: SimParams, m: Model, wind_speed: float) -> DtBound:
    """The explicit parts of the step and the projection's linearisation each bound dt; the line's
    spring and damper are implicit (no bound) and so is the yaw damping.

    - chain masses' drag (explicit): a mass's drag relaxes its relative velocity at the rate
      λ = ρ c_d w |u| / μ (w drag width m, μ kg/m); explicit Euler needs λ dt < 2, we keep
      λ dt ≤ 1.
    - the kite's translation: λ = ρ S C_N,max |u| / (2 m).
    - the kite's rotation: a pitch or roll rate ω changes each strip's flow by ω r at its working
      point (r at most the strip centre's distance plus (½ − r_min)·c), so the strips damp it at
      λ = ½ ρ |u| (dC_N/dα)max Σ S r² / I about that axis.
    - the projection: a node should move less than half a segment per step at the speed a line
      can reach (twice the wind plus 10 m/s), or the Gauss–Newton linearisation fails to converge
      (the 10 cm segments of a 10 m, 100-segment line at dt = 2 ms did).
    |u| is taken as 1.5 × wind_speed + 5 m/s (the kite's own motion adds to the wind).
    """
    if not _CN_SLOPE:
        _CN_SLOPE.append(_normal_force_slope())
    u = 1.5 * max(wind_speed, 0.0) + 5.0
    rho = p.rho
    terms: dict[str, float] = {}

    def put(name: str, rate: float) -> None:
        if rate > 0:
            terms[name] = min(terms.get(name, math.inf), 1.0 / rate)

    for c in range(len(m.c_start)):
        ki = int(m.c_kite[c])
        what = "line" if m.c_kind[c] == tether.KIND_STRING else "tail"
        put(
            f"{what} drag of kite {ki}'s masses",
            rho * m.c_cd[c] * m.c_width[c] * u / m.c_mu[c],
        )
        v_line = 2.0 * max(wind_speed, 0.0) + 10.0
        put(f"{what} segment length of kite {ki}", v_line / (0.5 * m.c_seg[c]))
    for ki, k in enumerate(p.kites):
        put(f"kite {ki}'s translational drag", rho * k.area * 2.4 * u / (2.0 * k.mass))
        # A strip's force acts at its working point, r(α)·c from the leading edge: at most
        # |strip centre| + (½ − r_min)·c from the CG along the chord.
        lever = 0.5 - float(np.min(aero.R_TABLE))
        for axis, strips, lo, name in (
            (0, k.pitch_strips, 1, "pitch"),
            (1, k.roll_strips, 0, "roll"),
        ):
            chord = strips[:, lo + 2] - strips[:, lo]
            area = (strips[:, 2] - strips[:, 0]) * (strips[:, 3] - strips[:, 1])
            r = np.abs(0.5 * (strips[:, lo] + strips[:, lo + 2])) + lever * chord
            damping = 0.5 * rho * u * _CN_SLOPE[0] * float(np.sum(area * r * r))
            put(f"kite {ki}'s aerodynamic {name} damping", damping / k.inertia[axis, axis])
    if not terms:
        return DtBound(1e-2, "no explicit term", {})
    limit = min(terms, key=lambda n: terms[n])
    return DtBound(min(terms[limit], 1e-2), limit, terms)


def dt_bound(params: SimParams, wind_speed: float = WIND_SPEED_MAX) -> DtBound:
    """The stability bound on dt for ``params`` in winds up to ``wind_speed`` m/s."""
    if not (math.isfinite(wind_speed) and wind_speed >= 0):
        raise ValueError(f"wind speed must be finite and >= 0 m/s, got {wind_speed}")
    return bound(params, params.packed.model, wind_speed)


def default_dt(params: SimParams, wind_speed: float = WIND_SPEED_MAX) -> float:
    """1 ms, or less where :func:`dt_bound` asks for it (s)."""
    return min(1e-3, dt_bound(params, wind_speed).dt)


def check_dt(params: SimParams, dt: float, wind_speed: float = WIND_SPEED_MAX) -> None:
    """Refuse a dt (s) that is non-positive or beyond the stability bound, naming what sets it."""
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(
            Message("sim.dt", "dt must be a positive number of seconds, got {got}", got=dt)
        )
    b = dt_bound(params, wind_speed)
    if dt > b.dt:
        raise ValueError(
            Message(
                "sim.dt_unstable",
                "dt = {dt:g} s is beyond the stability bound of {bound:.3g} s for these kites and "
                "lines in winds up to {wind:g} m/s (set by the {limit}); use a smaller dt",
                dt=dt,
                bound=b.dt,
                wind=wind_speed,
                limit=b.limit,
            )
        )
