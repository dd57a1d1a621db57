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

from physics import kite, limits, sim, wind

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
    disturb_deg: deg, the kite starts turned about its centreline (body y) by this much from
        the launch attitude, and about its normal by half of it: a steady symmetric flight never
        leaves an equilibrium, stable or not, so this is how a flight shows what the trim's
        modes say (0: the symmetric start).
    """

    seconds: float = 60.0
    dt: float | None = None
    record_every: float = limits.LOG_STEP_S
    pull_speed: float = 0.0
    pull_start: float = 20.0
    pull_duration: float = 2.5
    pull_ramp: float = 0.3
    reel_rate: float = 0.0
    beta_f: float = 1.0
    wind_dir_deg: float = 0.0
    disturb_deg: float = 0.0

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
        if not (math.isfinite(self.disturb_deg) and abs(self.disturb_deg) <= 30):
            raise ValueError(f"disturb_deg must be within ±30 deg, got {self.disturb_deg}")
        if not (math.isfinite(self.beta_f) and 0 <= self.beta_f <= 2):
            raise ValueError(f"beta_f must be within 0..2, got {self.beta_f}")
        if not math.isfinite(self.reel_rate) or abs(self.reel_rate) > 10:
            raise ValueError(f"reel rate must be within ±10 m/s, got {self.reel_rate}")
        if self.dt is not None:
            if not (math.isfinite(self.dt) and self.dt > 0):
                raise ValueError(f"dt must be a positive number of seconds, got {self.dt}")
            if not limits.divides(self.dt, self.record_every):
                raise ValueError("dt " + limits.dt_refusal(self.dt, self.record_every))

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
    sim.check_step(params, dt, wind_model)  # before any flying
    st = state if state is not None else sim.initial_state(params, plan.wind_dir_deg)
    if plan.disturb_deg:
        sim.tilt(st, 0, plan.disturb_deg)
    n_block = round(plan.record_every / dt)
    n_rows = math.floor(plan.seconds / plan.record_every + 1e-9)
    inputs = sim.Inputs(
        st.hand.copy(),
        np.full(len(params.kites), plan.reel_rate),
        np.full(len(params.kites), plan.beta_f),
    )
    raw = np.zeros((n_rows, 12))
    quats = np.zeros((n_rows, 4))
    if plan.pull_speed == 0.0 and not wind_model.evolves and n_rows > 0:
        # The hand held and a wind whose field holds: the same rows from one compiled call.
        rows = _held_rows(params, st, inputs, dt, wind_model, n_rows, n_block, plan, raw, quats)
    else:
        rows = _called_rows(params, st, inputs, dt, wind_model, n_block, plan, raw, quats)
    raw, quats = raw[:rows], quats[:rows]
    angles = kite.euler_angles_many(quats, plan.wind_dir_deg)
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
    summary.update(outcome(st, 0, log))
    summary["dt_s"] = dt
    return Flight(log, summary, st)


def _called_rows(
    params: sim.SimParams,
    st: sim.SimState,
    inputs: sim.Inputs,
    dt: float,
    wind_model: wind.Wind,
    n_block: int,
    plan: FlightPlan,
    raw: np.ndarray,
    quats: np.ndarray,
) -> int:
    """:func:`fly`'s rows (as many as ``raw`` has) from a call of advance per row: the hand
    follows the plan's pull, the wind advances every row. Returns how many rows it logged (fewer
    when kite 0 tumbled)."""
    upwind = -wind.direction_vector(plan.wind_dir_deg)
    hand0 = inputs.hand.copy()
    t_start = st.time
    rows = 0
    for r in range(len(raw)):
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
            *elevation_azimuth(rel, plan.wind_dir_deg),
            st.tension_peak[0],
            float(np.linalg.norm(fb)),
            st.airspeed[0],
            st.line_length[0],
            st.area_ratio[0],
        )
        quats[r] = st.kite_quat[0]
        rows = r + 1
    return rows


def _held_rows(
    params: sim.SimParams,
    st: sim.SimState,
    inputs: sim.Inputs,
    dt: float,
    wind_model: wind.Wind,
    n_rows: int,
    n_block: int,
    plan: FlightPlan,
    raw: np.ndarray,
    quats: np.ndarray,
) -> int:
    """:func:`fly`'s rows of a flight whose hand stays where it is, from
    :func:`physics.sim.advance_rows` (the same numbers as a call of advance per row, bit for
    bit); returns how many rows it logged."""
    log = sim.advance_rows(params, st, inputs, dt, wind_model, n_rows, n_block)
    n = len(log)
    col = {name: i for i, name in enumerate(sim.ROW_COLUMNS)}

    def cols(first: str, k: int = 1) -> np.ndarray:
        return log[:, col[first] : col[first] + k]

    pos = cols("x", 3)
    rel = pos - cols("hand_x", 3)
    fb = inputs.beta_f[0] * cols("hand_force_x", 3)
    raw[:n, 0] = cols("t")[:, 0]
    raw[:n, 1:4] = pos
    raw[:n, 4] = np.degrees(cols("alpha")[:, 0])
    raw[:n, 5], raw[:n, 6] = _elevation_azimuths(rel, plan.wind_dir_deg)
    raw[:n, 7] = cols("tension_peak")[:, 0]
    raw[:n, 8] = np.sqrt((fb * fb).sum(axis=1))
    raw[:n, 9] = cols("airspeed")[:, 0]
    raw[:n, 10] = cols("line_length")[:, 0]
    raw[:n, 11] = cols("area_ratio")[:, 0]
    quats[:n] = cols("qw", 4)
    return n


def _elevation_azimuths(rel: np.ndarray, wind_dir_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`elevation_azimuth` of each row of ``rel`` (N, 3) m: elevations and azimuths (deg),
    row by row (NumPy's hypot and degrees differ from math's in the last bit; ~1 µs a row)."""
    out = np.array([elevation_azimuth(r, wind_dir_deg) for r in rel.tolist()]).reshape(-1, 2)
    return out[:, 0], out[:, 1]


#: m/s: a kite whose height falls faster than this over the last third of its log (the
#: least-squares slope of z over t) is sinking. The convention physics.design.evaluate's
#: "does not stay up" uses too (its SINK_RATE_M_S is this number): in still air, launched at 45°
#: on a 200 m line, the rectangular kite glides down at 1.1-1.5 m/s.
SINK_RATE_M_S = 0.5
#: A sinking kite is falling once it has lost more than this fraction of the height it had at the
#: start of the last third, and ends it at its lowest. The fraction keeps a kite settling from its
#: 45° launch to a lower steady elevation from being called falling: measured on the presets, the
#: diamond at 5 m/s on 200 m settles 2.8 % in 20 s, the rectangular at 2 m/s on 30 m 4.5 % in 3 s;
#: the rectangular at 1.5 m/s on 100 m, which comes down, loses 16 % in 20 s.
FALL_FRACTION = 0.05
#: A kite that ends lower than this fraction of the highest it reached has come down, touching
#: the ground or not (on its line at the hand's height, the line's sag holding it off the grass).
DOWN_FRACTION = 0.25


def falling(log: np.ndarray) -> str:
    """Whether the kite of a flight log (rows of :data:`COLUMNS`) fell, in words ("" if not).

    Judged, like :func:`summarise`'s steadiness figures, over the log's last third (z is the
    height above z = 0, m; the flat ground's height):

    - it turned over: its pitch passes ±180° there (a jump of more than 180° between two rows).
      A kite held by its line keeps its face to the wind and its nose up; it turns nose over tail
      only when the line no longer holds it, as it tumbles down;
    - it is sinking: its height falls faster than SINK_RATE_M_S (least-squares slope), by more
      than FALL_FRACTION of its height at the window's start, and the window's last row is its
      lowest (to 1 % of that height): it never recovers within it;
    - it has come down: its last height is below DOWN_FRACTION of the highest it reached.

    The first that holds is the answer. A log of fewer than three rows is judged not falling.
    """
    n = len(log)
    if n < 3:
        return ""
    t, z = log[:, COLUMNS.index("t")], log[:, COLUMNS.index("z")]
    pitch = log[:, COLUMNS.index("pitch_deg")]
    tail = slice(2 * n // 3, n)
    wraps = np.flatnonzero(np.abs(np.diff(pitch[tail])) > 180.0)
    if len(wraps):
        at = float(t[tail][wraps[0] + 1])
        return (
            f"it is falling: it turned over (its pitch passed ±180° at t = {at:.2f} s) and is "
            f"at {z[-1]:.1f} m"
        )
    tt, zt = t[tail], z[tail]
    if len(zt) >= 2 and float(np.ptp(tt)) > 0:
        rate = -float(np.polyfit(tt, zt, 1)[0])
        start, end = float(zt[0]), float(zt[-1])
        lowest = end <= float(zt.min()) + 0.01 * abs(start)
        if rate > SINK_RATE_M_S and start - end > FALL_FRACTION * start and lowest:
            return (
                f"it is falling: {rate:.2f} m/s down over the last {tt[-1] - tt[0]:.1f} s, from "
                f"{start:.1f} m to {end:.1f} m"
            )
    top = float(z.max())
    if top > 0 and z[-1] < DOWN_FRACTION * top:
        return f"it came down: it is at {z[-1]:.1f} m, having reached {top:.1f} m"
    return ""


def outcome(
    st: sim.SimState, k: int = 0, log: np.ndarray | None = None
) -> dict[str, float | bool | str]:
    """What became of kite ``k``: ``status``, ``outcome`` in words, and the invariant figures.

    status, the first that holds: "tumbled" (the physics' tumble test ended the flight),
    "line parted" (its line was cut or broke under its own load: ``st.cut_seg[k] >= 0``; the kite
    then flies free, beyond its line's reach, legitimately), "invariant broken" (the kite went
    beyond its whole line's reach: this flight is not trustworthy), "spar broken", "crashed" (it
    came down on the ground at least once), "falling" (with ``log``, kite ``k``'s flight log:
    :func:`falling` says it turned over, is sinking or came down without touching the ground) or
    "ok". Figures: ``reach_max`` (largest bridle-to-hand distance over the line's length;
    ≤ 1 + sim.STRETCH_BOUND while the line is whole), ``reach_clamps`` (steps where the reach had
    to be enforced; 0 in a sound flight), ``spar_stress_MPa`` (last), ``spar_broken``,
    ``tumbled``, ``tumbled_at_s`` (NaN if it did not tumble), ``line_parted``,
    ``line_parted_at_s`` (NaN while whole).
    """
    parted = bool(st.cut_seg[k] >= 0)
    words = st.outcome(k)
    fell = ""
    if st.tumbled(k):
        status = "tumbled"
    elif parted:
        status = "line parted"
    elif st.reach_clamps[k] > 0 or st.reach_max[k] > 1.0 + sim.STRETCH_BOUND + 1e-9:
        status = "invariant broken"
        words = (
            f"the line's reach was exceeded (kite at {st.reach_max[k]:.3f} × the line's length, "
            f"bound {1 + sim.STRETCH_BOUND:g}; {int(st.reach_clamps[k])} steps enforced): "
            "this flight is not trustworthy"
        )
    elif st.spar_broken[k]:
        status = "spar broken"
    elif st.touchdowns[k] > 0:  # it came down at least once (it may have taken off again)
        status = "crashed"
    elif log is not None and (fell := falling(log)):
        status, words = "falling", fell
    else:
        status = "ok"
    if parted and st.tumbled(k):  # the tumble's words alone would hide why it fell
        by = int(st.cut_by[k])
        how = f"by kite {by}'s line" if by >= 0 else "under its own load"
        words = f"its line was cut at t = {st.cut_at[k]:.2f} s ({how}); then {words}"
    return {
        "status": status,
        "outcome": words,
        "reach_max": float(st.reach_max[k]),
        "reach_clamps": int(st.reach_clamps[k]),
        "spar_stress_MPa": float(st.spar_stress[k]) / 1e6,
        "spar_broken": bool(st.spar_broken[k]),
        "tumbled": bool(st.tumbled(k)),
        "tumbled_at_s": float(st.status_time[k]) if st.tumbled(k) else float("nan"),
        "line_parted": parted,
        "line_parted_at_s": float(st.cut_at[k]) if parted else float("nan"),
    }


def window(st: sim.SimState, k: int = 0) -> tuple[float, float, float]:
    """Kite ``k`` on its wind window: elevation and azimuth (deg) seen from its hand, and the
    direction its nose points on the window (deg: 0 up the window, 90 toward +azimuth)."""
    rel = st.kite_pos[k] - st.hand[k]
    el = math.atan2(rel[2], math.hypot(rel[0], rel[1]))
    az = math.atan2(rel[1], rel[0])
    nose = kite.quat_to_matrix(st.kite_quat[k])[:, 1]
    e_az = np.array([-math.sin(az), math.cos(az), 0.0])
    e_el = np.array([-math.sin(el) * math.cos(az), -math.sin(el) * math.sin(az), math.cos(el)])
    return math.degrees(el), math.degrees(az), math.degrees(math.atan2(nose @ e_az, nose @ e_el))


def elevation_azimuth(rel: np.ndarray, wind_dir_deg: float) -> tuple[float, float]:
    """Elevation and azimuth (deg) of the hand→kite vector ``rel`` (3,) m seen from the hand,
    the azimuth from the downwind direction ``wind_dir_deg`` (docs/conventions.md)."""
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
