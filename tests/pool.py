"""Independent work of one test module run side by side on the machine's cores.

Flights: a module-scoped fixture hands the flights its tests read to :func:`fly_all` (one call per
flight, with the flight's parameters); they run in worker processes (the log-recording loop of
:func:`physics.flight.fly` holds the GIL between its 10 ms blocks, so threads would take turns),
and each test asserts on its own flight's result, the same numbers to the bit as flown in the test
process: the same compiled kernels (the workers load the numba cache) on the same inputs. Only
pure physics goes here: nothing that reads the wall clock, spawns a CPU load or serves a browser,
which the suite runs one at a time.

Commands: :func:`run_side_by_side` starts a test's subprocesses together, where what is asserted
of each (its exit code and output) does not depend on how fast it ran.
"""

from __future__ import annotations

import multiprocessing
import os
import subprocess
from collections.abc import Callable, Hashable, Iterable, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

import pytest

#: Worker processes: the CI machine's two cores.
WORKERS = max(1, min(2, os.cpu_count() or 1))

_pool: ProcessPoolExecutor | None = None


def executor() -> Executor:
    """The session's pool (started on first use; :func:`shutdown` stops it). Spawned, not forked:
    the test process may hold threads (an app's, a builder's) whose locks a fork would copy."""
    global _pool
    if _pool is None:
        _pool = ProcessPoolExecutor(WORKERS, mp_context=multiprocessing.get_context("spawn"))
    return _pool


def shutdown() -> None:
    """Stop the pool's workers, if it was started."""
    global _pool
    if _pool is not None:
        _pool.shutdown(wait=True, cancel_futures=True)
        _pool = None


def fly_all(fly: Callable[..., Any], cases: Iterable[Hashable]) -> dict[Any, Any]:
    """``{case: fly(*case)}`` for each case (a tuple of arguments, or one argument), flown side by
    side. ``fly`` must be a module-level function (the workers import it by name)."""
    cases = list(dict.fromkeys(cases))
    args = [c if isinstance(c, tuple) else (c,) for c in cases]
    if WORKERS == 1 or len(cases) < 2:
        return {c: fly(*a) for c, a in zip(cases, args, strict=True)}
    try:
        futures = [executor().submit(fly, *a) for a in args]
        return {c: f.result() for c, f in zip(cases, futures, strict=True)}
    except BrokenProcessPool:
        shutdown()  # a worker died: the next module starts a fresh pool
        raise


def collected(request: pytest.FixtureRequest, *argnames: str) -> list[Any]:
    """The values of parameter ``argnames`` (a tuple of them for several) of this module's tests
    collected in this session, in collection order: a run of one test flies that test's only."""
    out: list[Any] = []
    for item in request.session.items:
        params = getattr(getattr(item, "callspec", None), "params", {})
        if item.module is request.module and all(a in params for a in argnames):
            values = tuple(params[a] for a in argnames)
            out.append(values if len(argnames) > 1 else values[0])
    return list(dict.fromkeys(out))


def run_side_by_side(
    commands: Iterable[Sequence[str]], cwd: Path, timeout: float
) -> list[subprocess.CompletedProcess]:
    """``subprocess.run(command, capture_output=True, text=True)`` of each command, the processes
    started together; ``timeout`` s for each to end after the ones before it. On a timeout the
    others are stopped too."""
    procs = [
        subprocess.Popen(
            list(c), cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        for c in commands
    ]
    done = []
    try:
        for p in procs:
            out, err = p.communicate(timeout=timeout)
            done.append(subprocess.CompletedProcess(p.args, p.returncode, out, err))
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait(10)
    return done
