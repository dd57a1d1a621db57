"""What a kite is doing, in a word, and why, in a line: for the read-outs and for a teacher.

:func:`classify` takes the parameters and the state of a sky and names kite k's flight state:

- ``"tumbled"``: the physics stopped it (``physics.sim.KITE_TUMBLED``: its speed or spin passed
  what a kite on a line can reach, or its state went non-finite); it is frozen.
- ``"crashed"``: it is on the ground now (``state.crashed``), or touched it less than
  GROUND_MEMORY_S ago (a kite dragged along or bouncing touches it every few steps).
- ``"overpowered"``: its bowing spar is bent to OVERPOWER_FRACTION of its bending strength, or its
  line pulls OVERPOWER_FRACTION of what the line can take (:func:`line_capacity`).
- ``"stalled"``: airborne beyond the stall of the plate tables (|α| above :func:`stall_angle`),
  its lift's upward part below its weight (:func:`weight`) and sinking faster than SINK_SPEED.
- ``"launching"``: less than LAUNCH_SECONDS since its (re)launch, and none of the above.
- ``"flying"``: none of the above.

With it comes a cue, a short "why" for a teacher ("" while flying or launching normally): not
enough wind (below LIGHT_WIND_FACTOR × :func:`min_wind`: it comes first for a stalled or crashed
kite), tails taken off a kite made with them, a broken spar, a kite standing on its nose, lying
face down or on its back, a slack line.

Pure: numbers in, words out; no clocks, no printing. Thresholds are the named constants below.
"""

from __future__ import annotations

import math

import numpy as np

from physics import aero, kite, sim
from physics.shapes import KiteParams

FLYING = "flying"
LAUNCHING = "launching"
CRASHED = "crashed"
STALLED = "stalled"
OVERPOWERED = "overpowered"
TUMBLED = "tumbled"
STATES = (FLYING, LAUNCHING, CRASHED, STALLED, OVERPOWERED, TUMBLED)

#: s after a (re)launch during which a kite still climbing out of the flyer's hand is
#: "launching": on a 30 m line at 5 m/s the kaku-dako reaches its trim elevation in 2–3 s.
LAUNCH_SECONDS = 2.0
#: s a kite still counts as on the ground after its last contact, so that one crash — a kite
#: dragged along the grass, or bouncing on a corner — reads as one and does not flicker.
GROUND_MEMORY_S = 0.25
#: m/s downward: a kite beyond its stall sinking faster than this is stalled (a kite trimmed on
#: its line in steady wind moves by < 0.1 m/s).
SINK_SPEED = 0.3
#: Fraction of the spar's bending strength, or of the line's capacity, at which a kite counts as
#: overpowered: near its limit, where a flyer would let line out or land the kite.
OVERPOWER_FRACTION = 0.8
#: A kite's trim lift is below the plate's best (its α sits past or short of the stall), and
#: its line and tails take drag, so wind below this factor × :func:`min_wind` counts as too light.
LIGHT_WIND_FACTOR = 1.3
#: |body y · up| beyond which a kite on the ground stands on its nose (or its tail), and
#: |body z · up| beyond which it lies flat (cos 45°).
LYING = math.sqrt(0.5)
#: A line whose bridle is nearer the hand than this fraction of its length is slack.
SLACK_REACH = 0.97

_STALL: dict[int, tuple[KiteParams, int, float, float]] = {}


def _plate(k: KiteParams, model: int) -> tuple[float, float]:
    """(α rad, CL) of the best lift of the plate tables for the kite's aspect ratio span/height
    (cached per kite object)."""
    hit = _STALL.get(id(k))
    if hit is not None and hit[0] is k and hit[1] == model:
        return hit[2], hit[3]
    ar = k.span / k.height
    alphas = np.radians(np.arange(0.0, 90.25, 0.25))
    cl = [aero.coefficients(float(a), ar, model, aero.TABLE, aero.R_TABLE)[0] for a in alphas]
    i = int(np.argmax(cl))
    if len(_STALL) > 64:
        _STALL.clear()
    _STALL[id(k)] = (k, model, float(alphas[i]), float(cl[i]))
    return float(alphas[i]), float(cl[i])


def stall_angle(k: KiteParams, aero_model: str = "paper") -> float:
    """rad: the angle of attack of the plate's best lift for the kite's aspect ratio (span /
    height), beyond which its lift falls: 39° for the kaku-dako (AR 0.71), 21° for AR ≥ 1.48."""
    return _plate(k, aero.model_code(aero_model))[0]


def line_capacity(line: sim.LineParams) -> float:
    """N: what the line can take in this model, the pull that stretches it to the reach
    invariant's strain, EA × sim.STRETCH_BOUND (150 N for the default line); inf if inextensible."""
    return line.axial_stiffness * sim.STRETCH_BOUND


def weight(params: sim.SimParams, state: sim.SimState, k: int) -> float:
    """N: what kite ``k``'s lift has to carry: the kite, its tails and half its line (the
    flyer's hand holds the other half)."""
    kp = params.kites[k]
    tails = sum(t.length * t.mass_per_length for t in kp.tails)
    line = 0.5 * params.line_of(k).mass_per_length * float(state.line_length[k])
    return (kp.mass + tails + line) * params.gravity


def min_wind(params: sim.SimParams, state: sim.SimState, k: int) -> float:
    """m/s: the least wind in which kite ``k``'s best lift, ½ρU²S₀·CL_max, carries its
    :func:`weight` (inf in a vacuum)."""
    kp = params.kites[k]
    cl = _plate(kp, aero.model_code(params.aero_model))[1]
    if params.rho <= 0.0 or cl <= 0.0:
        return math.inf
    return math.sqrt(2.0 * weight(params, state, k) / (params.rho * kp.area * cl))


class Cue(str):
    """A "why" cue: its English words (the str itself, for the CLI and logs), ``code`` (a stable
    name, e.g. "overpowered.spar_bent") and ``values`` (the numbers and names in it: stress %,
    N, m/s, s, degrees; the kite's name), from which a browser says it in its own language
    (app.i18n, ``cues.<code>``)."""

    code: str
    values: dict[str, object]

    def __new__(cls, code: str, text: str, **values: object) -> Cue:
        c = super().__new__(cls, text)
        c.code = code
        c.values = values
        return c


NO_CUE = Cue("none", "")


def classify(
    params: sim.SimParams,
    state: sim.SimState,
    k: int,
    wind_speed: float,
    since_launch: float = math.inf,
    tails_removed: bool = False,
) -> tuple[str, Cue]:
    """Kite ``k``'s flight state (one of STATES) and its cue ("" while it flies normally).

    wind_speed: m/s, the mean wind (for "not enough wind"). since_launch: s since the kite was
    (re)launched. tails_removed: the kite was made with tails and flies without them.
    """
    kp = params.kites[k]
    name = kp.name
    t = state.time
    if state.kite_status[k] == sim.KITE_TUMBLED:
        return TUMBLED, _tumble_cue(params, state, k, tails_removed)
    down_since = t - float(state.ground_at[k])  # NaN before any contact: compares False
    if state.crashed[k] or down_since < GROUND_MEMORY_S:
        return CRASHED, _crash_cue(params, state, k, wind_speed, tails_removed)
    strength = float(params.packed.model.k_bow_strength[k])
    spar = float(state.spar_stress[k]) / strength if math.isfinite(strength) else 0.0
    line = float(state.tension[k]) / line_capacity(params.line_of(k))
    if spar >= OVERPOWER_FRACTION or line >= OVERPOWER_FRACTION:
        broke, tension = float(state.spar_broke_at[k]), float(state.tension[k])
        if state.spar_broken[k]:
            why = f"the spar broke at t = {broke:.1f} s and the sail sags"
            code = "overpowered.spar_broke"
        elif spar >= line:
            why = f"the spar is bent to {100 * spar:.0f} % of its strength"
            code = "overpowered.spar_bent"
        else:
            why = f"the line pulls {tension:.0f} N, {100 * line:.0f} % of what it takes"
            code = "overpowered.line"
        return OVERPOWERED, Cue(
            code,
            f"Too much wind: {why}; let line out or land it",
            broke_s=broke,
            spar_pct=100 * spar,
            tension_n=tension,
            line_pct=100 * line,
        )
    alpha = abs(float(state.alpha[k]))
    stall = stall_angle(kp, params.aero_model)
    w = weight(params, state, k)
    up = float(state.lift[k, 2])
    if alpha > stall and up < w and state.kite_vel[k, 2] < -SINK_SPEED:
        a_deg, s_deg, lift = math.degrees(alpha), math.degrees(stall), max(up, 0.0)
        return STALLED, _light_wind(params, state, k, wind_speed) or Cue(
            "stalled",
            f"Stalled: at α {a_deg:.0f}°, past the {name}'s stall at {s_deg:.0f}°, its lift "
            f"({lift:.2f} N up) is less than its weight ({w:.2f} N) and it sinks",
            alpha_deg=a_deg,
            kite=name,
            stall_deg=s_deg,
            lift_n=lift,
            weight_n=w,
        )
    if since_launch < LAUNCH_SECONDS:
        return LAUNCHING, NO_CUE
    return FLYING, NO_CUE


def _light_wind(params: sim.SimParams, state: sim.SimState, k: int, wind_speed: float) -> Cue:
    need = LIGHT_WIND_FACTOR * min_wind(params, state, k)
    if wind_speed < need:
        name, w = params.kites[k].name, weight(params, state, k)
        return Cue(
            "light_wind",
            f"Not enough wind: below ~{need:.1f} m/s a {name} cannot carry its weight "
            f"({w:.2f} N with its tails and line)",
            need_ms=need,
            kite=name,
            weight_n=w,
        )
    return NO_CUE


def _tails_cue(params: sim.SimParams, k: int) -> Cue:
    name = params.kites[k].name
    return Cue(
        "no_tails", f"A {name} without tails dives: the tails damp its roll and yaw", kite=name
    )


def _spar_cue(state: sim.SimState, k: int) -> Cue:
    t = float(state.spar_broke_at[k])
    return Cue(
        "spar_broke",
        f"Too much wind: the spar broke at t = {t:.1f} s and the sail lost its shape",
        broke_s=t,
    )


def _tumble_cue(params: sim.SimParams, state: sim.SimState, k: int, tails_removed: bool) -> Cue:
    if tails_removed:
        return _tails_cue(params, k)
    if state.spar_broken[k]:
        return _spar_cue(state, k)
    reason = int(state.status_reason[k])
    why = sim.TUMBLE_REASONS.get(reason, "it left any flight")
    return Cue(f"tumbled.{reason if reason in sim.TUMBLE_REASONS else 0}", f"Out of control: {why}")


def _crash_cue(
    params: sim.SimParams,
    state: sim.SimState,
    k: int,
    wind_speed: float,
    tails_removed: bool,
) -> Cue:
    light = _light_wind(params, state, k, wind_speed)
    if light:
        return light
    if tails_removed:
        return _tails_cue(params, k)
    if state.spar_broken[k]:
        return _spar_cue(state, k)
    r = kite.quat_to_matrix(state.kite_quat[k])
    nose_up, back_up = float(r[2, 1]), float(r[2, 2])  # body y and z (front → back) · world up
    if nose_up < -LYING:
        return Cue(
            "crashed.on_nose",
            "It stands on its nose: its lift presses it into the ground; relaunch it",
        )
    if back_up > LYING:
        return Cue(
            "crashed.face_down",
            (
                "It lies face down: the wind cannot get under its face; pull the line or walk back "
                "to stand it up, or relaunch"
            ),
        )
    if back_up < -LYING:
        return Cue(
            "crashed.on_back",
            "It lies on its back: the wind presses it flat and a tug only drags it; relaunch it",
        )
    if float(state.reach[k]) < SLACK_REACH:
        return Cue(
            "crashed.slack",
            "The line is slack: reel in or walk back so the wind can lift it off the grass",
        )
    return Cue(
        "crashed.grounded",
        "It is on the ground: tug the line to lift it into the wind, or relaunch",
    )
