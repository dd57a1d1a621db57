"""Headless flights: a scripted hand (hold, tug, side gust) and the summary figures of a flight.

A flight advances the simulation in blocks of ``record_every`` seconds, moving the hand along a
scripted path, and records one row per block. Everything here is pure: no clocks or printing; the
caller may time it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from physics import kite, sim, wind

COLUMNS = (
    "t",
    "x",
    "y",
    "z",
    "roll_deg",
    "pitch_deg",
    "yaw_deg",
    "alpha_deg",
    "elevation_deg",
    "azimuth_deg",
    "tension_N",
    "feedback_N",
    "airspeed_m_s",
    "line_length_m",
    "area_ratio",
)


@dataclass(frozen=True)
class FlightPlan:
    """What happens during a headless flight (all times in s, speeds in m/s).

    seconds: flight duration. dt: physics step (None: :func:`physics.sim.default_dt`, 1 ms or
        less where the kite and line need it). record_every: s between log rows.
    pull_speed: the hand moves upwind at this speed (a tug) from pull_start for pull_duration,
        its speed ramped up and down over pull_ramp (0 for an instant step).
    reel_rate: m/s line let out (> 0) or reeled in (< 0) for the whole flight.
    beta_f: force-feedback gain βF.
    wind_dir_deg: direction the wind blows toward (for the tug direction and the read-outs).
    """

    seconds: float = 60.0
    dt: float | None = None
    record_every: float = 0.01
    pull_speed: float = 0.0
    pull_start: float = 20.0
    pull_duration: float = 2.5
    pull_ramp: float = 0.3
    reel_rate: float = 0.0
    beta_f: float = 1.0
    wind_dir_deg: float = 0.0

    def __post_init__(self) -> None:
        for name in ("seconds", "record_every"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive number of seconds, got {v}")
        for name in ("pull_start", "pull_duration", "pull_ramp"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be >= 0 s, got {v}")
        if not math.isfinite(self.pull_speed) or abs(self.pull_speed) > 10:
            raise ValueError(f"pull speed must be within ±10 m/s, got {self.pull_speed}")
        if not (math.isfinite(self.beta_f) and 0 <= self.beta_f <= 2):
            raise ValueError(f"beta_f must be within 0..2, got {self.beta_f}")
        if not math.isfinite(self.reel_rate) or abs(self.reel_rate) > 10:
            raise ValueError(f"reel rate must be within ±10 m/s, got {self.reel_rate}")
        if self.dt is not None:
            if not (math.isfinite(self.dt) and self.dt > 0):
                raise ValueError(f"dt must be a positive number of seconds, got {self.dt}")
            steps = self.record_every / self.dt
            if abs(steps - round(steps)) > 1e-6 or round(steps) < 1:
                raise ValueError(
                    f"record_every ({self.record_every} s) must be a whole number of steps of dt "
                    f"({self.dt} s)"
                )

    def hand_offset(self, t: float) -> float:
        """Distance (m) the hand has moved upwind by time ``t`` (trapezoidal speed profile)."""
        v, t0, dur = self.pull_speed, self.pull_start, self.pull_duration
        if v == 0.0 or t <= t0:
            return 0.0
        ramp = min(self.pull_ramp, dur / 2)
        s = min(t - t0, dur)

        def ramped(x: float) -> float:  # distance covered after x s of a profile ramped over r
            if ramp == 0.0:
                return v * x
            if x < ramp:
                return v * x * x / (2 * ramp)
            if x < dur - ramp:
                return v * (x - ramp / 2)
            y = dur - x
            return v * (dur - ramp) - v * y * y / (2 * ramp)

        return ramped(s)


@dataclass
class Flight:
    """A recorded flight. log: (R, len(COLUMNS)) rows; summary: the figures of :func:`summarise`."""

    log: np.ndarray
    summary: dict[str, Any]
    state: sim.SimState

    def column(self, name: str) -> np.ndarray:
        return self.log[:, COLUMNS.index(name)]


def step_for(params: sim.SimParams, plan: FlightPlan) -> float:
    """The dt (s) a flight uses: the plan's, or the default for these kites (a whole fraction of
    ``record_every``)."""
    if plan.dt is not None:
        return plan.dt
    dt = sim.default_dt(params)
    return plan.record_every / math.ceil(plan.record_every / dt - 1e-9)


def fly(
    params: sim.SimParams,
    wind_model: wind.Wind,
    plan: FlightPlan,
    state: sim.SimState | None = None,
) -> Flight:
    """Fly kite 0 of ``params`` in ``wind_model`` following ``plan``; returns the log and summary.

    The log's tension_N is the peak string tension at the bridle within each row's 10 ms, so a
    one-step snatch is not missed between rows. A kite that tumbles ends the flight there: the log
    stops at that row and the summary says so (``status`` "tumbled").
    """
    dt = step_for(params, plan)
    sim.check_dt(params, dt)
    st = state if state is not None else sim.initial_state(params, plan.wind_dir_deg)
    n_block = round(plan.record_every / dt)
    n_rows = math.floor(plan.seconds / plan.record_every + 1e-9)
    upwind = -wind.direction_vector(plan.wind_dir_deg)
    hand0 = st.hand.copy()
    inputs = sim.Inputs(
        hand0.copy(),
        np.full(len(params.kites), plan.reel_rate),
        np.full(len(params.kites), plan.beta_f),
    )
    raw = np.zeros((n_rows, 12))
    quats = np.zeros((n_rows, 4))
    t_start = st.time
    rows = 0
    for r in range(n_rows):
        t_end = st.time + plan.record_every
        inputs.hand[:] = hand0 + upwind * plan.hand_offset(t_end - t_start)
        sim.advance(params, st, inputs, dt, wind_model, n_block)
        wind_model.advance(st.time - plan.record_every, plan.record_every)
        if st.tumbled(0):
            break
        rel = st.kite_pos[0] - st.hand[0]
        fb = sim.feedback(st, inputs)[0]
        raw[r] = (
            st.time,
            *st.kite_pos[0],
            math.degrees(st.alpha[0]),
            *_elevation_azimuth(rel, plan.wind_dir_deg),
            st.tension_peak[0],
            float(np.linalg.norm(fb)),
            st.airspeed[0],
            st.line_length[0],
            st.area_ratio[0],
        )
        quats[r] = st.kite_quat[0]
        rows = r + 1
    raw, quats = raw[:rows], quats[:rows]
    angles = np.array([kite.euler_angles(q, plan.wind_dir_deg) for q in quats]).reshape(-1, 3)
    log = np.column_stack(
        [
            raw[:, 0:4],
            angles[:, 1],  # roll
            angles[:, 0],  # pitch
            angles[:, 2],  # yaw
            raw[:, 4:],
        ]
    )
    summary = summarise(log, bool(st.touchdowns[0] > 0))
    summary.update(outcome(st, 0))
    summary["dt_s"] = dt
    return Flight(log, summary, st)


def outcome(st: sim.SimState, k: int = 0) -> dict[str, float | bool | str]:
    """What became of kite ``k``: ``status`` ("ok", "crashed" — it came down on the ground at
    least once —, "spar broken", "tumbled" or "invariant broken"), ``outcome`` in words, and the
    invariant figures: ``reach_max`` (largest bridle-to-hand distance over the line's length;
    ≤ 1 + sim.STRETCH_BOUND), ``reach_clamps`` (steps where the reach had to be enforced; 0 in a
    sound flight), ``spar_stress_MPa`` (last), ``spar_broken``, ``tumbled``.
    """
    if st.tumbled(k):
        status = "tumbled"
    elif st.reach_clamps[k] > 0 or st.reach_max[k] > 1.0 + sim.STRETCH_BOUND + 1e-9:
        status = "invariant broken"
    elif st.spar_broken[k]:
        status = "spar broken"
    elif st.touchdowns[k] > 0:  # it came down at least once (it may have taken off again)
        status = "crashed"
    else:
        status = "ok"
    words = st.outcome(k)
    if status == "invariant broken":
        words = (
            f"the line's reach was exceeded (kite at {st.reach_max[k]:.3f} × the line's length, "
            f"bound {1 + sim.STRETCH_BOUND:g}; {int(st.reach_clamps[k])} steps enforced): "
            "this flight is not trustworthy"
        )
    return {
        "status": status,
        "outcome": words,
        "reach_max": float(st.reach_max[k]),
        "reach_clamps": int(st.reach_clamps[k]),
        "spar_stress_MPa": float(st.spar_stress[k]) / 1e6,
        "spar_broken": bool(st.spar_broken[k]),
        "tumbled": bool(st.tumbled(k)),
        "tumbled_at_s": float(st.status_time[k]) if st.tumbled(k) else float("nan"),
    }


def _elevation_azimuth(rel: np.ndarray, wind_dir_deg: float) -> tuple[float, float]:
    a = math.radians(wind_dir_deg)
    along = rel[0] * math.cos(a) + rel[1] * math.sin(a)
    across = -rel[0] * math.sin(a) + rel[1] * math.cos(a)
    el = math.degrees(math.atan2(rel[2], math.hypot(along, across)))
    az = math.degrees(math.atan2(across, along))
    return el, az


def summarise(log: np.ndarray, crashed: bool) -> dict[str, Any]:
    """Figures of a flight log; steadiness figures over its last third (NaN for an empty log).

    roll_deg_rms: RMS of roll about zero (a symmetric kite's trim); pitch_deg_rms: RMS of pitch
    about its mean (a flying kite's pitch is ≈ 90° − α, its wobble is what matters).
    """
    n = len(log)
    if n == 0:
        nan = float("nan")
        empty: dict[str, Any] = {k: nan for k in _SUMMARY_KEYS}
        empty["seconds"] = 0.0
        empty["crashed"] = bool(crashed)
        return empty
    col = {name: log[:, i] for i, name in enumerate(COLUMNS)}
    tail = slice(2 * n // 3, n)
    pitch = col["pitch_deg"][tail]
    return {
        "seconds": float(col["t"][-1]) if n else 0.0,
        "altitude_m_final": float(col["z"][-1]),
        "altitude_m_max": float(col["z"].max()),
        "elevation_deg_mean": float(col["elevation_deg"][tail].mean()),
        "elevation_deg_std": float(col["elevation_deg"][tail].std()),
        "azimuth_deg_mean": float(col["azimuth_deg"][tail].mean()),
        "azimuth_deg_std": float(col["azimuth_deg"][tail].std()),
        "tension_N_mean": float(col["tension_N"][tail].mean()),
        "tension_N_max": float(col["tension_N"].max()),
        "feedback_N_mean": float(col["feedback_N"][tail].mean()),
        "alpha_deg_mean": float(col["alpha_deg"][tail].mean()),
        "roll_deg_rms": float(np.sqrt(np.mean(col["roll_deg"][tail] ** 2))),
        "pitch_deg_rms": float(np.sqrt(np.mean((pitch - pitch.mean()) ** 2))),
        "crashed": bool(crashed),
    }


_SUMMARY_KEYS = (
    "seconds",
    "altitude_m_final",
    "altitude_m_max",
    "elevation_deg_mean",
    "elevation_deg_std",
    "azimuth_deg_mean",
    "azimuth_deg_std",
    "tension_N_mean",
    "tension_N_max",
    "feedback_N_mean",
    "alpha_deg_mean",
    "roll_deg_rms",
    "pitch_deg_rms",
)
