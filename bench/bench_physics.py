"""Physics-core speed: steps per second of one kite, its 100-segment line and two 10-segment tails.

Run with ``takoage bench`` or ``make bench``. Warm-up (numba compile or cache load) is excluded.
One core: the compiled loop is single-threaded.
"""

from __future__ import annotations

import time

from physics import shapes, sim, wind


def _rate(params: sim.SimParams, n_call: int, repeats: int, per_call: int) -> float:
    w = wind.AnalyticWind(speed=5.0)
    st = sim.initial_state(params)
    inp = sim.Inputs.hold(st)
    sim.advance(params, st, inp, 1e-3, w, 10)  # warm-up
    best = 0.0
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n_call):
            sim.advance(params, st, inp, 1e-3, w, per_call)
        best = max(best, n_call * per_call / (time.perf_counter() - t0))
    return best


def coupled_rate(quick: bool = False) -> float:
    """Steps/s: kite, 100-segment line and tails with a 16³ fluid (slope) stepped every step."""
    from dataclasses import replace

    from physics.wind import fluid

    fw = fluid.make_wind("slope", grid=16, speed=5.0, line_length=30.0, spin_up_s=5.0)
    fw.params = replace(fw.params, fluid_dt=1e-3)  # the fluid at the kite's rate, as the issue asks
    params = sim.SimParams(kites=(shapes.load("rectangular"),), terrain=wind.terrain_of(fw))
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
    params = sim.SimParams(kites=(kite,), line=sim.LineParams())
    n = 2 if quick else 5
    block = _rate(params, 1, n, 5000 if quick else 20000)
    single = _rate(params, 500 if quick else 2000, n, 1)
    many = sim.SimParams(kites=(kite,) * 8, line=sim.LineParams())
    eight = _rate(many, 1, n, 1000 if quick else 4000)
    return {
        "physics_steps_per_s_block (1 kite, 100-seg line, 2x10-seg tails)": round(block),
        "physics_steps_per_s_python_step (one step() call per step)": round(single),
        "physics_real_time_factor_dt_1ms": round(block / 1000.0, 1),
        "physics_kite_steps_per_s_8_kites": round(eight * 8),
        "coupled_steps_per_s (kite + line + tails + 16^3 fluid every step)": round(
            coupled_rate(quick)
        ),
    }
