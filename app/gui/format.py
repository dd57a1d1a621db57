"""What the panel shows, as text and plot ranges: pure functions of a snapshot (no viser), so each
read-out and axis rule is testable without a browser.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from app.i18n import Words

ENGLISH = Words("en")

#: Tick increments the plots may use (uPlot ``incrs``): 1-2-5 steps from 1 mm to 1 km, so a tick
#: label never needs more digits than the plotted range shows.
TICK_STEPS = tuple(m * 10.0**e for e in range(-3, 4) for m in (1.0, 2.0, 5.0))
#: Smallest span of a plot's y axis, in its unit (N for tension, m for altitude): steady flight with
#: 1 mN of noise must look steady, not like wild jitter on a 0.001 N scale.
MIN_SPAN = {"tension": 2.0, "altitude": 2.0}
#: CSS px of the y axis' values column: room for "1000.5" (50 px cut "30.718" to "0.718").
Y_AXIS_PX = 64

FLIGHT_STATES = ("flying", "launching", "crashed", "stalled", "overpowered", "tumbled")
"""Flight states with words in the catalogues (panel.flight.<state>)."""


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


def plot_axes(y_label: str, t: Words = ENGLISH) -> tuple[dict[str, Any], dict[str, Any]]:
    """uPlot axes: seconds before now on x (not dates), ``y_label`` on a y axis wide enough for
    its values, 1-2-5 ticks on both."""
    x = {"label": t("panel.plots.time_axis"), "incrs": TICK_STEPS, "space": 40}
    y = {"label": y_label, "size": Y_AXIS_PX, "incrs": TICK_STEPS, "space": 24}
    return x, y  # type: ignore[return-value]


def plot_scales(
    y_range: tuple[float, float] | None = None, seconds: float | None = None
) -> dict[str, Any]:
    """uPlot scales: x is plain seconds (uPlot's default would read it as a date), over the fixed
    window −``seconds``..0 when given (else uPlot's own range around the data)."""
    out: dict[str, Any] = {"x": {"time": False}}
    if seconds is not None:
        out["x"] = {"time": False, "auto": False, "range": (-float(seconds), 0.0)}
    if y_range is not None:
        out["y"] = {"auto": False, "range": (float(y_range[0]), float(y_range[1]))}
    return out


def force_legend(rows: Any, scale_text: str, t: Words = ENGLISH) -> str:
    """Markdown legend of the force arrows: ``rows`` of (name, colour "#rrggbb", meaning) as
    app.scene.FORCE_LEGEND (each name's words in panel.legend.<name>), and the arrows' scale in
    words."""
    body = "\n".join(
        f"| <span style='color:{c}'>■</span> {t(f'panel.legend.{name}')} | "
        f"{t(f'panel.legend.{name}_means')} |"
        for name, c, _ in rows
    )
    head = t("panel.legend.head")
    return f"{head}\n|---|---|\n{body}\n\n{t('panel.legend.scale', scale=scale_text)}"


def cue_text(cue: Any, t: Words = ENGLISH) -> str:
    """A "why" cue (physics.states.Cue) in ``t``'s language; its own English words when the
    catalogues do not know its code (or it is plain text)."""
    code = getattr(cue, "code", None)
    if not code or not t.has(f"panel.cues.{code}"):
        return str(cue or "")
    values = dict(getattr(cue, "values", {}))
    if "kite" in values:
        values["kite"] = t.name("kites", str(values["kite"]))
    return t(f"panel.cues.{code}", **values)


def flight_line(view: Any, t: Words = ENGLISH) -> str:
    """One line on how kite ``view`` (app.world.KiteView) flies, with the "why" cue if any."""
    state = str(getattr(view, "flight", "flying") or "flying")
    words = t(f"panel.flight.{state}") if state in FLIGHT_STATES else state
    cue = cue_text(getattr(view, "cue", ""), t)
    return t("panel.flight.line", words=words, cue=cue) if cue else words


def source(view: Any, t: Words = ENGLISH) -> str:
    """What steers kite ``view`` (its input source's name: "hand marker", "computer") in ``t``'s
    words; a source the catalogues do not name (a device backend) as it is."""
    name = str(getattr(view, "source", ""))
    key = f"panel.scene.{name.replace(' ', '_')}"
    if t.has(key):
        return t(key)
    if name.endswith(" device"):  # app.device.hub.DeviceSource: "<backend> device"
        return t("panel.scene.other_device", backend=name.removesuffix(" device"))
    return name


def kite_table(view: Any, who: str, t: Words = ENGLISH) -> str:
    """Markdown read-out of one kite (an app.world.KiteView) for the player and the kite maker."""
    fb = float(np.linalg.norm(view.feedback))
    k = view.kite
    hand = view.hand
    p = "panel.table."
    rows = [
        (t(p + "state"), flight_line(view, t)),
        (t(p + "altitude"), t(p + "altitude_value", value=view.pos[2])),
        (t(p + "elevation"), t(p + "elevation_value", value=view.elevation_deg)),
        (t(p + "tension"), t(p + "tension_value", value=view.tension)),
        (t(p + "feels"), t(p + "feels_value", value=fb, beta_f=view.settings.beta_f)),
        (t(p + "airspeed"), t(p + "airspeed_value", value=view.airspeed)),
        (t(p + "alpha"), t(p + "alpha_value", value=math.degrees(view.alpha))),
        (t(p + "line_out"), t(p + "line_out_value", value=view.line_length)),
        (t(p + "hand"), t(p + "hand_value", x=hand[0], y=hand[1], z=hand[2])),
        (t(p + "mass"), t(p + "mass_value", grams=k.mass * 1000, tails=len(k.tails))),
        (t(p + "area"), t(p + "area_value", value=k.area)),
        (t(p + "bridle"), t(p + "bridle_value", up=k.bridle[1] * 100, front=-k.bridle[2] * 100)),
        (t(p + "bow"), t(p + "bow_value", mm=view.bow * 1000, ratio=view.area_ratio)),
    ]
    body = "\n".join(f"| {a} | {b} |" for a, b in rows)
    head = t(
        p + "head", index=view.index, name=t.name("kites", k.name), who=who, source=source(view, t)
    )
    return f"{head}\n\n| | |\n|---|---|\n{body}"


def sky_table(snap: Any, sent_fps: float, drawn_fps: float | None, t: Words = ENGLISH) -> str:
    """Markdown read-out of the sky: wind, physics rate and what this browser gets. The simulated
    time to 0.1 s while the sky runs, to the millisecond while it is paused (a single step
    advances one 8 ms block, which 0.1 s would not show)."""
    s = snap.settings
    p = "panel.sky."
    clock = t("panel.teacher.time_paused", value=snap.t) if snap.paused else None
    status = t(p + "paused") if snap.paused else t(p + "rate", rate=snap.physics_rate)
    drawn = t(p + "measuring") if drawn_fps is None else t(p + "drawn", fps=drawn_fps)
    model = t.name("wind_models", s.wind_model)
    rows = [
        (t(p + "wind"), t(p + "wind_value", speed=s.wind_speed, dir=s.wind_dir_deg, model=model)),
        (t(p + "time"), clock or t(p + "time_value", value=snap.t)),
        (t(p + "physics"), t(p + "physics_value", steps=snap.steps_per_s, status=status)),
        (t(p + "sends"), t(p + "sends_value", fps=sent_fps)),
        (t(p + "draws"), drawn),
    ]
    body = "\n".join(f"| {a} | {b} |" for a, b in rows)
    return f"| | |\n|---|---|\n{body}"


def device_text(status: Any, code: str, cap: float, hub: Any, t: Words = ENGLISH) -> str:
    """The Device folder's text: the paired device's model, rates (Hz), round trip (ms), the
    force it renders (N) against the cap, its active limits, or how to pair one (``code``: this
    kite's pairing code, "" for a browser without a kite)."""
    p = "panel.device."
    if status is None:
        lines = [t(p + "unpaired", where=f"{hub.host}:{hub.port}")]
        if code:
            lines.append(t(p + "remote", port=hub.port, code=code))
        return "  \n".join(lines)
    if status.lost:
        return t(p + "lost", backend=status.backend)
    limits = ", ".join(status.limits) if status.limits else t(p + "limits_none")
    rtt = "—" if math.isnan(status.rtt_ms) else f"{status.rtt_ms:.1f} ms"
    lines = [
        t(p + "paired", backend=status.backend, model=status.model, address=status.address),
        t(
            p + "renders",
            force=status.force_n,
            cap=min(cap, status.max_force),
            peak=status.max_force,
        ),
        t(p + "limits", limits=limits),
        t(
            p + "rates",
            state_hz=status.state_hz,
            cmd_hz=status.cmd_hz,
            servo_hz=status.servo_hz,
            rtt=rtt,
        ),
    ]
    if status.error:
        lines.append(t(p + "error", error=status.error))
    dropped = sum(status.dropped.values())
    if dropped:
        lines.append(t(p + "dropped", dropped=dropped))
    return "  \n".join(lines)
