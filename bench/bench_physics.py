"""Physics-core speed, old step against new in the same run.

- one kite, its 30 m line (100 segments of 0.3 m) and two 10-segment tails: the step before the
  many-kites refactor (commit 190ef56, 100 fixed segments, built from git by ``bench.before`` in
  a worktree and a process of its own) and now; where the checkout has no such history, one line
  says so and the other figures are printed;
- one ``step()`` call per step (the Python-side cost of a call), on that line and on a
  10-segment one without tails (where the call, not the step, is most of it);
- 8 kites with 50-segment lines in one sky (kite-steps per second);
- a 5 m line (17 segments) and a 200 m line (667 segments).

Run with ``takoage bench`` or ``make bench``. Warm-up (numba compile or cache load) is excluded;
each figure is the best of several batches, old and new interleaved so a busy machine slows both
alike. One core: the compiled loop is single-threaded. The old step's checkout and compile (about
half a minute, every run: a fresh worktree has no numba cache) is printed as a figure of its own.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import time
from collections.abc import Callable

from bench import before
from bench.before_worker import WIND_SPEED, rate
from physics import shapes, sim, wind

BEFORE = f"the step of {before.COMMIT[:7]}"


def _best(jobs: dict[str, Callable[[], float]], repeats: int) -> dict[str, float]:
    """The best of ``repeats`` rates of each job, the jobs taken in turn each round."""
    best = {k: 0.0 for k in jobs}
    for _ in range(repeats):
        for k, job in jobs.items():
            best[k] = max(best[k], job())
    return best


def coupled_rate(quick: bool = False) -> float:
    """Steps/s: kite, 100-segment line and tails with a 16³ fluid (slope) stepped every step."""
    from dataclasses import replace

    from physics.wind import fluid

    fw = fluid.make_wind("slope", grid=16, speed=5.0, line_length=30.0, spin_up_s=5.0)
    fw.params = replace(fw.params, fluid_dt=1e-3)  # the fluid at the kite's rate, as the issue asks
    params = sim.SimParams(kites=(shapes.load("rectangular"),), terrain=fw.terrain())
    st = sim.initial_state(params)
    inp = sim.Inputs.hold(st)
    dt = 1e-3
    for _ in range(20):  # warm-up: compile or load the cache of both loops
        t = st.time
        sim.advance(params, st, inp, dt, fw, 1)
        fw.advance(t, dt)
    n = 1000 if quick else 4000
    t0 = time.perf_counter()
    for _ in range(n):
        t = st.time
        sim.advance(params, st, inp, dt, fw, 1)
        fw.advance(t, dt)
    return n / (time.perf_counter() - t0)


def run(quick: bool = False) -> dict:
    kite = shapes.load("rectangular")
    steps = 2000 if quick else 8000
    reps = 2 if quick else 5
    w = wind.AnalyticWind(WIND_SPEED)
    one = sim.SimParams(kites=(kite,))  # 30 m in 0.3 m segments: as the old step's
    eight = sim.SimParams(kites=(kite,) * 8, line=sim.LineParams(segment_length=0.6))
    short = sim.SimParams(kites=(kite,), line=sim.LineParams(length=5.0))
    long = sim.SimParams(kites=(kite,), line=sim.LineParams(length=200.0))
    bare = dataclasses.replace(kite, tails=())
    ten = sim.SimParams(kites=(bare,), line=sim.LineParams(segment_length=3.0))
    out: dict = {}
    with contextlib.ExitStack() as stack:
        try:
            old: before.OldStep | None = stack.enter_context(before.step())
        except before.Unavailable as e:
            old = None
            out[f"physics_before_skipped ({BEFORE})"] = str(e)
        jobs: dict[str, Callable[[], float]] = {}
        if old is not None:
            jobs["old"] = lambda: old.rate(1, steps)
        jobs["new"] = lambda: rate(sim, one, w, 1, steps)
        if old is not None:
            jobs["old_call"] = lambda: old.rate(steps // 4, 1)
        jobs["new_call"] = lambda: rate(sim, one, w, steps // 4, 1)
        jobs["eight"] = lambda: rate(sim, eight, w, 1, steps // 4)
        jobs["short"] = lambda: rate(sim, short, w, 1, steps)
        jobs["long"] = lambda: rate(sim, long, w, 1, steps // 2)
        jobs["ten_call"] = lambda: rate(sim, ten, w, steps // 4, 1)
        best = _best(jobs, reps)
        setup_s = old.setup_s if old is not None else math.nan
    if "old" in best:
        out[f"physics_steps_per_s_block_before (the same, {BEFORE})"] = round(best["old"])
    out["physics_steps_per_s_block (1 kite, 100-seg line, 2x10-seg tails)"] = round(best["new"])
    if "old" in best:
        out["physics_speedup_vs_before"] = round(best["new"] / best["old"], 2)
        out["physics_steps_per_s_python_step_before (one step() call per step)"] = round(
            best["old_call"]
        )
        out[f"physics_before_setup_s (git worktree + compiling {BEFORE}, each run)"] = round(
            setup_s, 1
        )
    out["physics_steps_per_s_python_step (one step() call per step)"] = round(best["new_call"])
    out["physics_steps_per_s_python_step_10_segments (no tails, one step() call per step)"] = round(
        best["ten_call"]
    )
    out["physics_real_time_factor_dt_1ms"] = round(best["new"] / 1000.0, 1)
    out["physics_kite_steps_per_s_8_kites (50-seg lines)"] = round(best["eight"] * 8)
    out["physics_steps_per_s_5m_line (17 segments)"] = round(best["short"])
    out["physics_steps_per_s_200m_line (667 segments)"] = round(best["long"])
    out["coupled_steps_per_s (kite + line + tails + 16^3 fluid every step)"] = round(
        coupled_rate(quick)
    )
    return out
