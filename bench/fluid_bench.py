"""Fluid wind benchmark: ms per fluid step at 16³, 32³, 64³ (terrain ``slope``, play mode), and
the speed ratio against a plain-numpy Stam step of the same 16³ grid, timed in the same run.

Each grid is spun up first (warm-up and numba compilation excluded), then steps of the default
``fluid_dt`` are timed; the figure is the best of several batches: the machine is shared, and
other processes only ever add time (as ``timeit`` advises, the minimum is the least noisy).
"""

from __future__ import annotations

import time

from bench.stam_numpy import StamNumpy
from physics import terrain
from physics.wind import fluid

LINE_M = 30.0
SPEED = 5.0
TARGET_MS = {16: 0.4, 32: 3.0, 64: 25.0}


def _best_ms(step, n_steps: int, batches: int) -> float:
    out = []
    for _ in range(batches):
        t = time.perf_counter()
        for _ in range(n_steps):
            step()
        out.append((time.perf_counter() - t) / n_steps * 1e3)
    return min(out)


def run(quick: bool = False) -> dict:
    """Figures as a flat dict: ``fluid_ms_per_step_{16,32,64}``, mean SOR sweeps per step,
    ``stam_numpy_ms_per_step_16`` and ``fluid_speedup_vs_numpy_16``."""
    res: dict = {}
    for n in (16, 32, 64):
        d = fluid.domain_for_line(LINE_M, n)
        hf = terrain.make("slope", d.extent_xy)
        p = fluid.FluidParams(speed=SPEED)
        fw = fluid.FluidWind(p, d, hf)
        fw.spin_up((3.0 if quick else 10.0) if n == 64 else (5.0 if quick else 20.0))
        g, s = fw.grid, fw.state
        fluid.step(p, g, s, p.fluid_dt)  # any remaining compilation
        sweeps0, steps0 = 0, 0
        n_steps = {16: 200, 32: 40, 64: 8}[n] // (4 if quick else 1)

        def one(p=p, g=g, s=s):
            fluid.step(p, g, s, p.fluid_dt)

        res[f"fluid_ms_per_step_{n}"] = round(_best_ms(one, n_steps, 3 if quick else 5), 4)
        for _ in range(10):
            fluid.step(p, g, s, p.fluid_dt)
            sweeps0 += s.iterations
            steps0 += 1
        res[f"fluid_sor_sweeps_{n}"] = sweeps0 / steps0
        res[f"fluid_target_met_{n}"] = res[f"fluid_ms_per_step_{n}"] <= TARGET_MS[n]
        if n == 16:
            ref = StamNumpy(g.solid, d.spacing, g.u_in)
            for _ in range(5):
                ref.step(p.fluid_dt)
            res["stam_numpy_ms_per_step_16"] = round(
                _best_ms(lambda ref=ref, dt=p.fluid_dt: ref.step(dt), 20 if quick else 60, 3), 4
            )
    res["fluid_speedup_vs_numpy_16"] = round(
        res["stam_numpy_ms_per_step_16"] / res["fluid_ms_per_step_16"], 2
    )
    return res


if __name__ == "__main__":
    import json

    print(json.dumps(run()))
