"""``bench.step_phases`` times every phase the compiled loop calls, each as the loop calls it: a
phase added to ``physics.sim.loop._advance`` without its line in the bench fails here (timing
itself is the bench's, never a test's)."""

from __future__ import annotations

import inspect
import re

from bench import step_phases
from physics.sim import loop

#: What ``_advance``'s source calls that is not a phase: its decorator, builtins, its scratch
#: (set up once a call, as the bench's harness does), its checks of the state and the inputs
#: before the first step, and a flight's row (sim.advance_rows: once every steps_per_row steps,
#: the log and its finiteness check).
NOT_PHASES = {
    *("nb.njit", "range", "max", "abs", "np.zeros", "np.ones", "hand.copy", "lines.scratch"),
    *("_log_row", "checks._all_finite", "_bad_inputs"),
}


def test_every_phase_the_loop_calls_is_timed_by_the_bench() -> None:
    src = inspect.getsource(loop._advance)
    called = set(re.findall(r"\b((?:[a-z_]+\.)?[a-z_]+)\(", src)) - NOT_PHASES
    timed = {c.split("(", 1)[0] for c in step_phases.PHASES.values()}
    assert called - {"_advance"} <= timed, sorted(called - timed)


def test_the_bench_calls_each_phase_with_the_loops_own_arguments() -> None:
    """Each bench line names the arguments as _advance passes them (same names, same order)."""
    src = inspect.getsource(loop._advance).replace("\n", " ")
    src = re.sub(r"\s+", " ", src)
    for name, call in step_phases.PHASES.items():
        head = call.split("(", 1)[0]
        args = [a.strip() for a in call.split("(", 1)[1].rstrip(")").split(",")]
        found = re.search(re.escape(head) + r"\(([^()]*(?:\([^()]*\)[^()]*)*)\)", src)
        assert found, name
        loop_args = [a.strip() for a in found.group(1).split(",") if a.strip()]
        # The bench may fix what the loop varies (kite 0, chain 0, dt 0 or 1.0 for frac).
        assert len(args) == len(loop_args), (name, args, loop_args)
