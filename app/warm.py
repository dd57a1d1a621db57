"""Compile the physics kernels into numba's on-disk cache before their first use (``takoage warm``).

A fresh checkout compiles its numba kernels the first time each is called, and the sky's step
(``physics.sim.loop._advance`` with every kernel it calls) takes 85-90 s of one core to compile on a
2-core machine (measured). Every process that calls a kernel before it is cached compiles it
again: two pytest workers starting at once each spent 90 s on it, and a test with a 90 s timeout
failed. ``make test`` therefore runs this first: the groups below compile side by side, one process
each (the sky's step in one; the fluid wind, the static trim and the line bench in another), and
what they compile is loaded from the cache afterwards, in a second or two, by every process.

Each group calls the public physics API the way the app and the tests do, so the cached type
signatures are the ones they look up; a kernel called with new argument types still compiles on
first use, as before. Nothing here changes any result. Before compiling, a cache older than the
physics sources is dropped (:func:`clear_stale`: numba would keep a caller compiled against a
callee since edited in another file).
"""

from __future__ import annotations

import hashlib
import os
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

PHYSICS = Path(__file__).resolve().parents[1] / "physics"
"""The physics package, whose __pycache__ folders hold numba's cache (no NUMBA_CACHE_DIR)."""
STAMP = "takoage-sources.sha256"
"""File, in ``physics/__pycache__``, naming the sources the cached kernels were compiled from."""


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


def clear_stale(root: Path = PHYSICS) -> int:
    """Drop every cached kernel under ``root`` if any ``.py`` file under it changed since the
    last call; returns how many cache files were removed (0 when the sources are as stamped).

    Why: numba recompiles a kernel when its own file changes, but not when only a kernel it
    calls, in another file, does (the sky's step in physics/sim.py calls the line contact in
    physics/fight/contact.py). A stale caller would run the old callee's code, and a test run
    after editing the callee would pass or fail on code that is no longer there. A fresh
    checkout has nothing to clear."""
    now = digest(root)
    stamp = root / "__pycache__" / STAMP
    if stamp.exists() and stamp.read_text() == now:
        return 0
    gone = 0
    for cached in [*root.rglob("*.nbi"), *root.rglob("*.nbc")]:
        cached.unlink(missing_ok=True)
        gone += 1
    stamp.parent.mkdir(parents=True, exist_ok=True)
    stamp.write_text(now)
    return gone


def digest(root: Path = PHYSICS) -> str:
    """SHA-256 (hex) of every ``.py`` file under ``root``, names and bytes: the sources a cache
    was compiled from (:data:`STAMP`)."""
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes())
    return h.hexdigest()


def run(args: object) -> int:
    """``takoage warm``: clear a stale cache, compile, and say how long each group took."""
    del args
    t0 = time.perf_counter()
    gone = 0 if os.environ.get("NUMBA_CACHE_DIR") else clear_stale()
    print(
        "takoage: compiling the physics kernels into numba's cache (about 80 s after an install "
        "or an edit to physics/, a few seconds otherwise)…",
        flush=True,
    )
    took = warm()
    parts = ", ".join(f"{name} {s:.1f} s" for name, s in took.items())
    total = time.perf_counter() - t0
    cleared = f"; {gone} stale cache files dropped first" if gone else ""
    print(f"takoage: numba kernels compiled or loaded ({parts}; {total:.1f} s{cleared})")
    return 0
