"""Benchmarks: each module has ``run(quick) -> dict`` of printed figures; ``run_all`` merges
them."""

from __future__ import annotations

import importlib

MODULES = (
    "bench_physics",
    "mujoco_peer",
    "step_phases",
    "fluid_bench",
    "load_bench",
    "latency_bench",
    "haptics_bench",
    "fight_bench",
    "evaluate_bench",
)
"""The benchmarks ``run_all`` runs, in order."""


def run_all(quick: bool = False) -> dict:
    out: dict = {}
    for name in MODULES:
        try:
            mod = importlib.import_module(f"bench.{name}")
        except ImportError as e:
            out[f"{name}_skipped"] = str(e)
            continue
        out.update(mod.run(quick=quick))
    return out
