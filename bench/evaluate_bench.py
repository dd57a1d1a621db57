"""Design evaluation's speed: ``physics.design.evaluate`` of the kaku-dako on its 30 m line, the
full model against the fast one (``Conditions(fast=True)``: a 10-segment line, coarse tails, the
largest stable step), in one run, the fast model first warmed (its kernels compiled, as the full
one's are by ``takoage warm``).

Each is timed over the same conditions (5 m/s, σ/U 0.1, seeds 0..; with the wind range's
bisections unless ``quick``); reported: simulated seconds per wall second (the real-time factor)
of each and their ratio. The figures the two models give are compared in
tests/physics/design/test_fast_mode.py (docs/design.md, "Fast mode").
"""

from __future__ import annotations

import dataclasses
import time

from physics import shapes
from physics.design import evaluate as ev

KITE = "rectangular"


def _rate(cond: ev.Conditions) -> tuple[float, float]:
    """(simulated s per wall s, simulated s) of one evaluation in ``cond``."""
    kite = shapes.load(KITE)
    t0 = time.perf_counter()
    e = ev.evaluate(kite, cond)
    return e.simulated_s / (time.perf_counter() - t0), e.simulated_s


def run(quick: bool = False) -> dict:
    cond = ev.Conditions(seeds=1 if quick else 3, envelope=not quick)
    fast_cond = dataclasses.replace(cond, fast=True)
    _rate(ev.Conditions(fast=True, seconds=6.0, seeds=1, envelope=False))  # warm
    fast, fast_s = _rate(fast_cond)
    full, full_s = _rate(cond)
    return {
        "evaluate_fast_real_time_factor": round(fast, 1),
        "evaluate_full_real_time_factor": round(full, 1),
        "evaluate_fast_vs_full": round(fast / full, 2),
        "evaluate_simulated_s (fast/full)": f"{fast_s:.0f}/{full_s:.0f}",
    }


if __name__ == "__main__":
    for k, v in run().items():
        print(f"{k}: {v}")
