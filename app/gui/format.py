"""What the panel shows, as text and plot ranges: pure functions of a snapshot (no viser), so each
read-out and axis rule is testable without a browser.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

#: Tick increments the plots may use (uPlot ``incrs``): 1-2-5 steps from 1 mm to 1 km, so a tick
#: label never needs more digits than the plotted range shows.
TICK_STEPS = tuple(m * 10.0**e for e in range(-3, 4) for m in (1.0, 2.0, 5.0))
#: Smallest span of a plot's y axis, in its unit (N for tension, m for altitude): steady flight with
#: 1 mN of noise must look steady, not like wild jitter on a 0.001 N scale.
MIN_SPAN = {"tension": 2.0, "altitude": 2.0}
#: CSS px of the y axis' values column: room for "1000.5" (50 px cut "30.718" to "0.718").
Y_AXIS_PX = 64

FLIGHT_WORDS = {
    "flying": "flying",
    "launching": "launching",
    "crashed": "**crashed** — on the ground",
    "stalled": "**stalled**",
    "overpowered": "**overpowered**",
    "tumbled": "**tumbled**",
}


def nice_range(values: np.ndarray, min_span: float) -> tuple[float, float]:
    """A y range (lo, hi) covering ``values`` with 10 % headroom, at least ``min_span`` wide and
    snapped to a 1-2-5 tick step, so small noise on a large value reads as small."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return 0.0, float(min_span)
    lo, hi = float(v.min()), float(v.max())
    span = max(hi - lo, float(min_span))
    mid = 0.5 * (lo + hi)
    lo, hi = mid - 0.55 * span, mid + 0.55 * span
    step = next((s for s in TICK_STEPS if span / s <= 5.0), TICK_STEPS[-1])
    lo = math.floor(lo / step) * step
    hi = math.ceil(hi / step) * step
    if v.min() >= 0.0 and lo < 0.0:  # tension and altitude do not go below zero
        lo, hi = 0.0, hi - lo
    return lo, hi


def plot_axes(y_label: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """uPlot axes: seconds before now on x (not dates), ``y_label`` on a y axis wide enough for
    its values, 1-2-5 ticks on both."""
    x = {"label": "seconds before now", "incrs": TICK_STEPS, "space": 40}
    y = {"label": y_label, "size": Y_AXIS_PX, "incrs": TICK_STEPS, "space": 24}
    return x, y  # type: ignore[return-value]


def plot_scales(y_range: tuple[float, float] | None = None) -> dict[str, Any]:
    """uPlot scales: x is plain seconds (uPlot's default would read it as a date)."""
    out: dict[str, Any] = {"x": {"time": False}}
    if y_range is not None:
        out["y"] = {"auto": False, "range": (float(y_range[0]), float(y_range[1]))}
    return out


def history_series(history: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(t s before now ≤ 0, tension N, altitude m) from World.history rows (t, tension, z), or
    None while there are fewer than two rows."""
    rows = list(history)
    if len(rows) < 2:
        return None
    a = np.asarray(rows, dtype=np.float64)
    return a[:, 0] - a[-1, 0], a[:, 1], a[:, 2]


def force_legend(rows: Any, scale_text: str) -> str:
    """Markdown legend of the force arrows: ``rows`` of (name, colour "#rrggbb", meaning) as
    app.scene.FORCE_LEGEND, and the arrows' scale in words."""
    body = "\n".join(
        f"| <span style='color:{c}'>■</span> {name} | {what} |" for name, c, what in rows
    )
    return f"| arrow | force |\n|---|---|\n{body}\n\nScale: {scale_text}."


def flight_line(view: Any) -> str:
    """One line on how kite ``view`` (app.world.KiteView) flies, with the "why" cue if any."""
    state = str(getattr(view, "flight", "flying") or "flying")
    words = FLIGHT_WORDS.get(state, state)
    cue = str(getattr(view, "cue", "") or "")
    return f"{words}. {cue}" if cue else words


def kite_table(view: Any, who: str) -> str:
    """Markdown read-out of one kite (an app.world.KiteView) for the player and the kite maker."""
    fb = float(np.linalg.norm(view.feedback))
    k = view.kite
    hand = view.hand
    rows = [
        ("state", flight_line(view)),
        ("altitude", f"{view.pos[2]:.1f} m"),
        ("elevation", f"{view.elevation_deg:.0f}°"),
        ("line tension", f"{view.tension:.1f} N"),
        ("hand feels", f"{fb:.1f} N (βF {view.settings.beta_f:.2f})"),
        ("airspeed", f"{view.airspeed:.1f} m/s"),
        ("angle of attack α", f"{math.degrees(view.alpha):.1f}°"),
        ("line out", f"{view.line_length:.1f} m"),
        ("hand", f"{hand[0]:.1f}, {hand[1]:.1f} m; height {hand[2]:.2f} m"),
        ("kite mass", f"{k.mass * 1000:.0f} g, {len(k.tails)} tail(s)"),
        ("sail area S₀", f"{k.area:.3f} m²"),
        (
            "bridle point",
            f"{k.bridle[1] * 100:+.1f} cm up the centreline, {-k.bridle[2] * 100:.0f} cm in front",
        ),
        ("bow", f"{view.bow * 1000:.0f} mm, S/S₀ {view.area_ratio:.3f}"),
    ]
    body = "\n".join(f"| {a} | {b} |" for a, b in rows)
    head = f"**kite {view.index}** · {k.name} · flown by {who} ({view.source})"
    return f"{head}\n\n| | |\n|---|---|\n{body}"


def sky_table(snap: Any, sent_fps: float, drawn_fps: float | None) -> str:
    """Markdown read-out of the sky: wind, physics rate and what this browser gets."""
    s = snap.settings
    status = "paused" if snap.paused else f"{snap.physics_rate:.2f}× real time"
    drawn = "measuring…" if drawn_fps is None else f"{drawn_fps:.1f} frames/s"
    rows = [
        ("wind", f"{s.wind_speed:.1f} m/s toward {s.wind_dir_deg:.0f}° ({s.wind_model})"),
        ("simulated time", f"{snap.t:.1f} s"),
        ("physics", f"{snap.steps_per_s:.0f} steps/s, {status}"),
        ("server sends", f"{sent_fps:.0f} scene updates/s"),
        ("your browser draws", drawn),
    ]
    body = "\n".join(f"| {a} | {b} |" for a, b in rows)
    return f"| | |\n|---|---|\n{body}"


def device_text(status: Any, code: str, cap: float, hub: Any) -> str:
    """The Device folder's text: the paired device's model, rates (Hz), round trip (ms), the
    force it renders (N) against the cap, its active limits, or how to pair one (``code``: this
    kite's pairing code, "" for a browser without a kite)."""
    if status is None:
        where = f"{hub.host}:{hub.port}"
        lines = [
            "No device. On this computer run `takoage device --backend sim` (or `omni`, "
            f"`gamepad`); it pairs with a free kite through UDP {where}."
        ]
        if code:
            lines.append(f"From another computer: `--server HOST:{hub.port} --code {code}`.")
        return "  \n".join(lines)
    if status.lost:
        return (
            f"**{status.backend} device lost** (no word for over 100 ms): the hand stands still "
            "until it is back."
        )
    limits = ", ".join(status.limits) if status.limits else "none"
    rtt = "—" if math.isnan(status.rtt_ms) else f"{status.rtt_ms:.1f} ms"
    lines = [
        f"**{status.backend}**: {status.model} ({status.address})",
        f"Renders **{status.force_n:.2f} N** (cap {min(cap, status.max_force):.1f} N, "
        f"peak {status.max_force:.1f} N)",
        f"Limits active: {limits}",
        f"State {status.state_hz:.0f} Hz · commands {status.cmd_hz:.0f} Hz · servo "
        f"{status.servo_hz:.0f} Hz · round trip {rtt}",
    ]
    if status.error:
        lines.append(f"Device error: **{status.error}**")
    dropped = sum(status.dropped.values())
    if dropped:
        lines.append(f"Packets dropped: {dropped}")
    return "  \n".join(lines)
