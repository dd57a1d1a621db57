"""Static trim of a kite design and the linearised modes of its steady flight.

:func:`trim` takes a design through three parts, each in its own module (every name is also
reachable from here, as ``trim.<name>``):

1. :mod:`physics.design.trim_statics`: the static trim, KiteModeler's (NASA Glenn) method on our
   strip model. The moment about the bridle M(α) of the kite held at rest in a level, uniform
   wind is swept over α from 0° to 90°; the trim is the first crossing where M falls through zero
   (statically stable). The line's shape at rest under the kite's pull then gives its elevation
   and height (:func:`static_trim`, :func:`static_loads`, :func:`moment_curve`,
   :func:`line_shape`, :class:`Air`).
2. :mod:`physics.design.trim_linearise`: the full simulation step's fixed point near the static
   trim (Newton's method on x = Φ(x), Φ one step with the hand held still) and its Jacobian by
   central differences over the whole state (:func:`linearise`, :class:`StateLayout`,
   :func:`sky`, :func:`linear_sky`).
3. :mod:`physics.design.trim_modes`: the modes from the Jacobian's eigenvalues μ, λ = ln μ / dt,
   each named by what moves most in it: pitch, roll/yaw, line pendulum or other (:func:`modes`,
   :func:`flips`, :class:`Mode`).

This module puts the figures together (:class:`Trim`) and says why a design cannot fly when it
cannot.

Pure numerics: no clocks, threads or prints. Units SI (angles in radians inside, ``*_deg`` at the
edges). Frames and signs: docs/conventions.md; every reported figure: docs/design.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from physics import sim

# The parts live in their own modules; their names are this module's too, as they were before
# the split (trim.static_trim, trim.linearise, ...). tests/app/test_warm.py reads the private
# kernel trim._sweep's cache statistics from here (the same dispatcher, not a copy).
from physics.design.trim_linearise import (
    FIXED_POINT_FORCE_TOL,
    FIXED_POINT_ITERATIONS,
    FIXED_POINT_TOL,
    JACOBIAN_EPS,
    JACOBIAN_PROJECTION_ITERATIONS,
    JACOBIAN_PROJECTION_TOL,
    JACOBIAN_REUSE,
    JACOBIAN_TAIL_EPS,
    MAX_STATE,
    NEWTON_JACOBIANS,
    SETTLE_STEPS,
    TAIL_TIP_STRAIN,
    Linearisation,
    StateLayout,
    linear_sky,
    linearise,
    placed_state,
    sky,
)
from physics.design.trim_modes import (
    FLIP_ANGLE,
    MODE_NAMES,
    MODES_PER_CLASS,
    OTHER_FACTOR,
    STRUCTURAL_MU,
    Mode,
    flips,
    modes,
    steady_angles,
)
from physics.design.trim_statics import (
    ALPHA_MAX_DEG,
    ALPHA_STEP_DEG,
    BOW_PASSES,
    BOW_TOL,
    Air,
    LineShape,
    StaticLoads,
    StaticTrim,
    line_shape,
    moment_curve,
    rest_frame,
    static_loads,
    static_trim,
)
from physics.design.trim_statics import _sweep as _sweep
from physics.shapes import KiteParams

__all__ = [
    "ALPHA_MAX_DEG",
    "ALPHA_STEP_DEG",
    "BOW_PASSES",
    "BOW_TOL",
    "FIXED_POINT_FORCE_TOL",
    "FIXED_POINT_ITERATIONS",
    "FIXED_POINT_TOL",
    "FLIP_ANGLE",
    "JACOBIAN_EPS",
    "JACOBIAN_PROJECTION_ITERATIONS",
    "JACOBIAN_PROJECTION_TOL",
    "JACOBIAN_REUSE",
    "JACOBIAN_TAIL_EPS",
    "MAX_STATE",
    "MODES_PER_CLASS",
    "MODE_NAMES",
    "NEWTON_JACOBIANS",
    "OTHER_FACTOR",
    "SETTLE_STEPS",
    "STRUCTURAL_MU",
    "TAIL_TIP_STRAIN",
    "Air",
    "LineShape",
    "Linearisation",
    "Mode",
    "StateLayout",
    "StaticLoads",
    "StaticTrim",
    "Trim",
    "flips",
    "line_shape",
    "linear_sky",
    "linearise",
    "modes",
    "moment_curve",
    "placed_state",
    "sky",
    "static_loads",
    "static_trim",
    "steady_angles",
    "trim",
]


@dataclass(frozen=True)
class Trim:
    """A design's static trim in a level wind and the modes of its steady flight.

    wind_speed: m/s. alpha_deg: trim angle of attack of the centreline (deg; NaN without one).
    stable: the trim is statically stable in pitch (dM/dα < 0). dM_dalpha: N·m/rad, the slope of
    the moment about the bridle at the trim. lift_N: the sail's aerodynamic lift (vertical).
    drag_N: the horizontal drag the line holds, the sail's plus the tails'. tail_drag_N: the
    tails' part of it. weight_N: kite and tails (the line's own weight is carried by the line
    and shows in elevation and tension). line_angle_deg: the line's angle above the horizontal
    at the bridle, atan2(L − W, D). elevation_deg: of the hand→kite (CG) chord above the
    horizontal, after the line's sag. tension_N: at the bridle. hand_tension_N: at the hand.
    height_m: the kite's CG above the ground. area_ratio: S/S₀ of the bowed sail.
    can_fly: a steady flight exists (see ``reason`` otherwise). reason: "" or why not
    ("cannot fly: …"). notes: warnings that do not stop it flying (a spar that breaks, tails on
    the ground, a mode that grows).
    steady_alpha_deg, steady_elevation_deg: α and elevation of the full step's fixed point (NaN
    when the modes were not computed). modes: least damped modes per class (:class:`Mode`).
    linearisation: the step's fixed point and Jacobian the modes come from (None without them),
    for a caller that wants the eigenvectors or to fly from the steady state.
    """

    wind_speed: float
    alpha_deg: float
    stable: bool
    dM_dalpha: float
    lift_N: float
    drag_N: float
    tail_drag_N: float
    weight_N: float
    line_angle_deg: float
    elevation_deg: float
    tension_N: float
    hand_tension_N: float
    height_m: float
    area_ratio: float
    can_fly: bool
    reason: str
    notes: tuple[str, ...] = ()
    steady_alpha_deg: float = math.nan
    steady_elevation_deg: float = math.nan
    modes: tuple[Mode, ...] = ()
    linearisation: Linearisation | None = field(default=None, repr=False, compare=False)

    @property
    def dynamically_stable(self) -> bool:
        """Every reported mode decays (False when none were computed)."""
        return bool(self.modes) and all(m.stable for m in self.modes)

    def as_dict(self) -> dict[str, object]:
        """Plain numbers and strings (eigenvalues as [re, im]), for JSON; ``dynamically_stable`` is
        None when no modes were computed."""
        out: dict[str, object] = {
            k: getattr(self, k)
            for k in self.__dataclass_fields__
            if k not in ("modes", "notes", "linearisation")
        }
        out["notes"] = list(self.notes)
        # No modes computed (with_modes off, or too many states): not known, rather than False.
        out["dynamically_stable"] = self.dynamically_stable if self.modes else None
        out["modes"] = [
            {
                "name": m.name,
                "eigenvalue": [m.eigenvalue.real, m.eigenvalue.imag],
                "frequency_hz": m.frequency_hz,
                "damping_ratio": m.damping_ratio,
                "time_to_half_or_double_s": m.time_to_half_or_double_s,
                "stable": m.stable,
                "share": m.share,
            }
            for m in self.modes
        ]
        return out


# ----------------------------------------------------------------------------- the trim


def _dynamics(lin: Linearisation) -> tuple[dict[str, object], list[str]]:
    """The Trim fields and notes of a linearisation: its modes, its fixed point's angles."""
    found = modes(lin)
    a_deg, e_deg = steady_angles(lin)
    fields: dict[str, object] = {
        "modes": found,
        "steady_alpha_deg": a_deg,
        "steady_elevation_deg": e_deg,
        "linearisation": lin,
    }
    notes = []
    if not lin.converged:
        notes.append(
            f"the full step's steady state was found only to {lin.residual:.2g} × its "
            "tolerance: the modes are those of the nearest state"
        )
    for name in MODE_NAMES:
        growing = [m for m in found if m.name == name and not m.stable]
        if growing:
            m = max(growing, key=lambda m: m.eigenvalue.real)
            more = f" (and {len(growing) - 1} more)" if len(growing) > 1 else ""
            notes.append(
                f"a {name} mode grows ({m.frequency_hz:.2f} Hz, doubling in "
                f"{m.time_to_half_or_double_s:.2g} s){more}: the flight does not stay at the "
                "trim, it wobbles away from it (to a limit cycle or a tumble)"
            )
    flip = flips(lin)
    if flip:
        rate = math.log(abs(flip[0])) / lin.dt
        notes.append(
            f"the step's line flickers from one step to the next, growing at {rate:.3g} 1/s: a "
            "mode of the integrator, not of the kite's flight (not listed)"
        )
    return fields, notes


def _lift_off_wind(k: KiteParams, wind_speed: float, air: Air) -> float:
    """m/s: about the least wind whose trim lift carries the kite and its tails (NaN without a
    trim). Lift grows as U² while the weight stays, and the trim α moves little with U, so
    U ← U·√(W/L) converges in a few trims."""
    u = wind_speed
    for _ in range(4):
        st = static_trim(k, u, air)
        if st.loads is None or st.loads.aero[2] <= 0.0:
            return math.nan
        u_new = u * math.sqrt(st.loads.weight / st.loads.aero[2])
        if abs(u_new - u) < 0.01:
            return u_new
        u = u_new
    return u


def trim(
    k: KiteParams,
    wind_speed: float,
    line: sim.LineParams | None = None,
    air: Air | None = None,
    with_modes: bool = True,
) -> Trim:
    """The static trim of kite ``k`` in a level uniform wind of ``wind_speed`` m/s on ``line``
    (default: sim.LineParams(), 30 m) and, when it can fly and ``with_modes``, the modes of its
    steady flight (:func:`linearise`, :func:`modes`; about a second more).

    A design that cannot fly is a result (``can_fly`` False, ``reason`` "cannot fly: …"): no wind,
    no balance of the moment about the bridle, a statically unstable balance, lift below the
    weight at the trim, or a line that its own weight and drag bring to the ground. Raises
    ValueError only for a wind speed that is not a finite number ≥ 0.
    """
    if not (math.isfinite(wind_speed) and wind_speed >= 0.0):
        raise ValueError(f"wind speed must be finite and >= 0 m/s, got {wind_speed}")
    line = line or sim.LineParams()
    air = air or Air()
    tail_weight = sum(t.mass_per_length * t.length * (1.0 - 0.5 / t.segments) for t in k.tails)
    weight = (k.mass + tail_weight) * air.gravity
    nan = math.nan
    empty = {
        "wind_speed": wind_speed,
        "alpha_deg": nan,
        "stable": False,
        "dM_dalpha": nan,
        "lift_N": 0.0,
        "drag_N": 0.0,
        "tail_drag_N": 0.0,
        "weight_N": weight,
        "line_angle_deg": nan,
        "elevation_deg": nan,
        "tension_N": 0.0,
        "hand_tension_N": 0.0,
        "height_m": nan,
        "area_ratio": 1.0,
        "can_fly": False,
    }
    if wind_speed == 0.0 or air.rho <= 0.0:
        return Trim(**empty, reason="cannot fly: there is no wind (or no air) to lift it")
    st = static_trim(k, wind_speed, air)
    if st.loads is None and st.best_lift <= weight:
        # KiteModeler's "no lift" without a trim: no α lifts it, the weight hangs it past 90°.
        need = wind_speed * math.sqrt(weight / max(st.best_lift, 1e-300))
        return Trim(
            **empty,
            reason=(
                f"cannot fly: too heavy for this wind: its best lift at any α, "
                f"{st.best_lift:.3g} N, is below its weight W = {weight:.3g} N (kite and tails) "
                f"and no α balances the moment about the bridle; it needs more than "
                f"{need:.1f} m/s"
            ),
        )
    if st.loads is None:
        m0, m1 = st.moment_at_ends
        if m0 < 0.0 and m1 < 0.0:
            why = (
                f"the moment about the bridle lowers α at every α from 0° to {ALPHA_MAX_DEG:g}° "
                f"(M = {m0:.3g} N·m at 0°): the wind pushes the kite flat and it dives; a bridle "
                "point further down (toward the tail) balances it"
            )
        else:
            why = (
                f"the moment about the bridle raises α at every α from 0° to {ALPHA_MAX_DEG:g}° "
                f"(M = {m1:.3g} N·m at {ALPHA_MAX_DEG:g}°): the wind turns the kite broadside and "
                "over; a bridle point further up (toward the nose) balances it"
            )
        return Trim(**empty, reason=f"cannot fly: no trim: {why}")
    loads = st.loads
    lift = float(loads.aero[2])
    drag = float(loads.aero[0] + loads.tails[0])
    pull = loads.line_pull
    figures = {
        **empty,
        "alpha_deg": math.degrees(st.alpha),
        "stable": st.stable,
        "dM_dalpha": st.dM_dalpha,
        "lift_N": lift,
        "drag_N": drag,
        "tail_drag_N": float(loads.tails[0]),
        "weight_N": loads.weight,
        "line_angle_deg": math.degrees(math.atan2(lift - loads.weight, drag)),
        "tension_N": float(np.linalg.norm(pull)),
        "area_ratio": loads.area_ratio,
    }
    if not st.stable:
        return Trim(
            **figures,
            reason=(
                f"cannot fly: the moment about the bridle balances only at α = "
                f"{math.degrees(st.alpha):.1f}°, where it is statically unstable (dM/dα = "
                f"{st.dM_dalpha:+.3g} N·m/rad > 0): the kite turns away from it"
            ),
        )
    if lift <= loads.weight:
        need = _lift_off_wind(k, wind_speed, air)
        more = f"; it needs about {need:.1f} m/s" if math.isfinite(need) else ""
        return Trim(
            **figures,
            reason=(
                f"cannot fly: too heavy for this wind: at its trim α = "
                f"{math.degrees(st.alpha):.1f}° the lift L = {lift:.3g} N is below the weight "
                f"W = {loads.weight:.3g} N (kite and tails; KiteModeler's 'no lift'){more}"
            ),
        )
    shape = line_shape(pull, line, wind_speed, air)
    rot, _, _ = rest_frame(st.alpha)
    cg = shape.nodes[-1] - rot @ np.asarray(k.bridle, dtype=float)  # from the hand
    low = float(np.min(shape.nodes[1:, 2])) + air.hand_height
    figures.update(
        elevation_deg=math.degrees(math.atan2(cg[2], math.hypot(cg[0], cg[1]))),
        height_m=air.hand_height + float(cg[2]),
        hand_tension_N=float(shape.tension[0]),
    )
    if low <= 0.0:
        return Trim(
            **figures,
            reason=(
                f"cannot fly: the line's own weight and drag bring it down to the ground "
                f"({low:.2f} m at its lowest): the kite's pull {figures['tension_N']:.3g} N at "
                f"{figures['line_angle_deg']:.0f}° above the horizontal cannot hold up "
                f"{line.length:g} m of it"
            ),
        )
    notes: list[str] = []
    if loads.spar_breaks:
        notes.append(
            f"the line's pull ({figures['tension_N']:.3g} N) bends the bowing spar past its "
            f"strength ({k.bow_strength / 1e6:.0f} MPa): it breaks and the sail sags to the bow "
            "limit (the trim is the broken kite's)"
        )
    for t in k.tails:
        pull_t = np.array(
            [0.5 * air.rho * t.cd * t.width * wind_speed**2, -t.mass_per_length * air.gravity]
        )
        drop = t.length * -pull_t[1] / float(np.linalg.norm(pull_t))
        if figures["height_m"] - drop <= 0.0:
            notes.append("a tail reaches the ground (the trim takes it hanging free)")
            break
    fields: dict[str, object] = {}
    if with_modes:
        try:
            lin = linearise(k, wind_speed, line, air, st)
        except (ValueError, FloatingPointError) as e:  # a result, never a crash (see linearise)
            notes.append(f"no modes: {e}")
        else:
            fields, more = _dynamics(lin)
            notes += more
    figures["can_fly"] = True
    return Trim(**figures, reason="", notes=tuple(notes), **fields)  # type: ignore[arg-type]
