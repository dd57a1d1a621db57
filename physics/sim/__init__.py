"""One simulation step, as the paper's procedure (§3.5), vectorised over kites and chains.

``step(params, state, inputs, dt, wind)`` advances every kite, its string and its tails by ``dt`` s;
the body of the compiled loop (:func:`_advance`) is the paper's list of phases:

1. move the end of the string (the hand) by the input; reel the line in or out (segments are
   added or removed at the hand, so the line keeps its segment length);
2. string and tail tensions: gravity and drag on every mass; the tails' pull on the kite;
3. lift and drag on every pitch and roll strip of every kite, with the spar's bow shrinking S;
4. F = L + D + G + T_string + T_tail and the moment about the CG (with artificial yaw damping);
5. translate and rotate the kite; move the free masses;
6. move the joints of the string and tails with the kite;
7. shorten the string and tails (fast projection); the string's pull on the kite is the
   projection's constraint impulse, so a taut line cannot stretch beyond its elastic strain;
   the ground holds up what touches it (:mod:`physics.contact`: the kite as a rigid body at the
   corners of its sail, the masses as points; no bounce, Coulomb friction);
8. check the invariants: every kite within its line's reach, the spar's stress below its
   strength, the kite's speed and spin within what a kite on a line can reach.

Chains are data (:class:`ChainTable`): each has its own rows, owner kite, ends, rest lengths,
mass and drag per metre, stiffness and damping, so more lines per kite (fighting lines) add rows,
not branches. The compiled loop takes its inputs as a few named structs (:class:`Model`,
:class:`KernelState`, the wind's :class:`physics.wind.WindField`).

``state`` arrays are updated in place and the same object is returned. Parameters are frozen; the
packed arrays the compiled loop needs are built once per :class:`SimParams`.
"""

from physics.sim import (
    checks,
    codes,
    ground,
    launch,
    limits,
    lines,
    loads,
    loop,
    masses,
    model,
    params,
    projection,
    reel,
    stability,
    state,
    views,
)
from physics.sim.checks import SimulationDiverged
from physics.sim.codes import (
    END_BRIDLE,
    END_FREE,
    END_HAND,
    END_KITE,
    KITE_FLYING,
    KITE_TUMBLED,
    TUMBLE_REASONS,
)
from physics.sim.ground import ground_height, ground_normal
from physics.sim.launch import HAND_LAUNCH_TILT_DEG, hand_positions, initial_state, tilt
from physics.sim.limits import (
    BOW_LIMIT,
    CONTACT_MARGIN,
    MIN_SEGMENTS,
    PART_SECONDS,
    REEL_RATE_LIMIT,
    SPEED_LIMIT_BASE,
    SPEED_LIMIT_PER_WIND,
    SPIN_LIMIT,
    STRETCH_BOUND,
    WIND_SPEED_MAX,
)
from physics.sim.loop import (
    EVALUATE_PASSES,
    ROW_COLUMNS,
    advance,
    advance_rows,
    check_step,
    evaluate,
    step,
)
from physics.sim.model import Model, Packed
from physics.sim.params import LineParams, SimParams
from physics.sim.stability import DtBound, check_dt, default_dt, dt_bound
from physics.sim.state import Inputs, KernelState, SimState, Trace
from physics.sim.views import Chain, LineEnd, chains, feedback, line_end, line_pieces

__all__ = [
    "BOW_LIMIT",
    "CONTACT_MARGIN",
    "END_BRIDLE",
    "END_FREE",
    "END_HAND",
    "END_KITE",
    "EVALUATE_PASSES",
    "HAND_LAUNCH_TILT_DEG",
    "KITE_FLYING",
    "KITE_TUMBLED",
    "MIN_SEGMENTS",
    "PART_SECONDS",
    "REEL_RATE_LIMIT",
    "ROW_COLUMNS",
    "SPEED_LIMIT_BASE",
    "SPEED_LIMIT_PER_WIND",
    "SPIN_LIMIT",
    "STRETCH_BOUND",
    "TUMBLE_REASONS",
    "WIND_SPEED_MAX",
    "Chain",
    "DtBound",
    "Inputs",
    "KernelState",
    "LineEnd",
    "LineParams",
    "Model",
    "Packed",
    "SimParams",
    "SimState",
    "SimulationDiverged",
    "Trace",
    "advance",
    "advance_rows",
    "chains",
    "check_dt",
    "check_step",
    "checks",
    "codes",
    "default_dt",
    "dt_bound",
    "evaluate",
    "feedback",
    "ground",
    "ground_height",
    "ground_normal",
    "hand_positions",
    "initial_state",
    "launch",
    "limits",
    "line_end",
    "line_pieces",
    "lines",
    "loads",
    "loop",
    "masses",
    "model",
    "params",
    "projection",
    "reel",
    "stability",
    "state",
    "step",
    "tilt",
    "views",
]
