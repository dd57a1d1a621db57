"""Compile the physics kernels into numba's on-disk cache before their first use (``takoage warm``).

A fresh checkout compiles its numba kernels the first time each is called, and the sky's step
(``physics.sim._advance`` with every kernel it calls) takes 85-90 s of one core to compile on a
2-core machine (measured). Every process that calls a kernel before it is cached compiles it
again: two pytest workers starting at once each spent 90 s on it, and a test with a 90 s timeout
failed. ``make test`` therefore runs this first: the groups below compile side by side, one process
each (the sky's step in one; the fluid wind, the static trim and the line bench in another), and
what they compile is loaded from the cache afterwards, in a second or two, by every process.

Each group calls the public physics API the way the app and the tests do, so the cached type
signatures are the ones they look up; a kernel called with new argument types still compiles on
first use, as before. Nothing here changes any result.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context


def _sky() -> None:
    """The sky's step as the server and the flights run it (one kite, then a fight of two), and
    the design tools' linearised modes, which fly the sky's step too."""
    from app.fight import computer
    from app.world import Settings, World
    from physics import shapes
    from physics.design import trim

    w = World(Settings())
    w.run_blocks(2)
    computer.add_computer(w, "hard", seed=0)
    w.run_blocks(2)
    trim.trim(shapes.load("rectangular"), 5.0)


def _fluid_and_design() -> None:
    """The kernels the sky's step does not call: the fluid wind's solver over terrain, the
    static trim's sweep and the fight's line bench."""
    from physics import shapes
    from physics.design import trim
    from physics.fight import bench
    from physics.wind import fluid

    fluid.make_wind("hill", grid=8, spin_up_s=0.2)
    trim.static_trim(shapes.load("rectangular"), 5.0)
    bench.run(bench.Bench(), 0.01)


GROUPS: dict[str, Callable[[], None]] = {"sky": _sky, "fluid, bench": _fluid_and_design}
"""What each warm-up process compiles, by name."""


def _timed(name: str) -> tuple[str, float]:
    t0 = time.perf_counter()
    GROUPS[name]()
    return name, time.perf_counter() - t0


def warm(workers: int | None = None) -> dict[str, float]:
    """Compile every group of :data:`GROUPS` (in ``workers`` processes; default one per group,
    at most one per core). Returns s of wall time each group took (a second or two each once
    cached). An error in a group is raised: a kernel that cannot compile is a bug to see."""
    n = workers or max(1, min(len(GROUPS), os.cpu_count() or 1))
    # "spawn": a fresh interpreter per group (a forked parent's numba or thread state is not
    # carried into the child).
    with ProcessPoolExecutor(max_workers=n, mp_context=get_context("spawn")) as pool:
        return dict(pool.map(_timed, GROUPS))


def run(args: object) -> int:
    """``takoage warm``: compile and say how long each group took."""
    del args
    t0 = time.perf_counter()
    took = warm()
    parts = ", ".join(f"{name} {s:.1f} s" for name, s in took.items())
    total = time.perf_counter() - t0
    print(f"takoage: numba kernels compiled or loaded from its cache ({parts}; {total:.1f} s)")
    return 0
