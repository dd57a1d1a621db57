"""Physics-core speed, old step against new in the same run.

- one kite, its 30 m line (100 segments of 0.3 m) and two 10-segment tails: the step before the
  many-kites refactor (``bench.baseline``, frozen at commit 190ef56, 100 fixed segments) and now;
- one ``step()`` call per step (the Python-side cost of a call);
- 8 kites with 50-segment lines in one sky (kite-steps per second);
- a 5 m line (17 segments) and a 200 m line (667 segments).

Run with ``takoage bench`` or ``make bench``. Warm-up (numba compile or cache load) is excluded;
each figure is the best of several batches, old and new interleaved so a busy machine slows both
alike. One core: the compiled loop is single-threaded.
"""

from __future__ import annotations

import time
from typing import Any

from bench.baseline import sim as old_sim
from bench.baseline import wind as old_wind
from physics import shapes, sim, wind


def _rate(mod: Any, params: Any, w: Any, n_call: int, per_call: int) -> float:
    """Steps per second of one batch (the state is warmed up first)."""
    st = mod.initial_state(params)
    inp = mod.Inputs.hold(st)
    mod.advance(params, st, inp, 1e-3, w, 2000)  # compile or load the cache; settle the launch
    t0 = time.perf_counter()
    for _ in range(n_call):
        mod.advance(params, st, inp, 1e-3, w, per_call)
    return n_call * per_call / (time.perf_counter() - t0)


def _best(jobs: dict[str, tuple[Any, Any, Any, int, int]], repeats: int) -> dict[str, float]:
    best = {k: 0.0 for k in jobs}
    for _ in range(repeats):
        for k, job in jobs.items():
            best[k] = max(best[k], _rate(*job))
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
    new_w, old_w = wind.AnalyticWind(5.0), old_wind.AnalyticWind(5.0)
    one = sim.SimParams(kites=(kite,))
    one_old = old_sim.SimParams(kites=(kite,), line=old_sim.LineParams(segments=100))
    eight = sim.SimParams(kites=(kite,) * 8, line=sim.LineParams(segment_length=0.6))
    short = sim.SimParams(kites=(kite,), line=sim.LineParams(length=5.0))
    long = sim.SimParams(kites=(kite,), line=sim.LineParams(length=200.0))
    best = _best(
        {
            "old": (old_sim, one_old, old_w, 1, steps),
            "new": (sim, one, new_w, 1, steps),
            "old_call": (old_sim, one_old, old_w, steps // 4, 1),
            "new_call": (sim, one, new_w, steps // 4, 1),
            "eight": (sim, eight, new_w, 1, steps // 4),
            "short": (sim, short, new_w, 1, steps),
            "long": (sim, long, new_w, 1, steps // 2),
        },
        reps,
    )
    return {
        "physics_steps_per_s_block_before (the same, the step of 190ef56)": round(best["old"]),
        "physics_steps_per_s_block (1 kite, 100-seg line, 2x10-seg tails)": round(best["new"]),
        "physics_speedup_vs_before": round(best["new"] / best["old"], 2),
        "physics_steps_per_s_python_step_before (one step() call per step)": round(
            best["old_call"]
        ),
        "physics_steps_per_s_python_step (one step() call per step)": round(best["new_call"]),
        "physics_real_time_factor_dt_1ms": round(best["new"] / 1000.0, 1),
        "physics_kite_steps_per_s_8_kites (50-seg lines)": round(best["eight"] * 8),
        "physics_steps_per_s_5m_line (17 segments)": round(best["short"]),
        "physics_steps_per_s_200m_line (667 segments)": round(best["long"]),
        "coupled_steps_per_s (kite + line + tails + 16^3 fluid every step)": round(
            coupled_rate(quick)
        ),
    }
