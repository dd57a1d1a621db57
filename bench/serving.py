"""The app server in a subprocess for the benchmarks that measure it from outside (load, latency):
its own process, so its CPU is its own and the clients' work does not share its interpreter."""

from __future__ import annotations

import contextlib
import os
import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


#: Python run in a server script after ``app`` (an app.server.App) has started: prints READY,
#: then answers each RATE line on stdin with the physics' real-time factor since the last one,
#: and stops the app on STOP or end of input.
RATE_LOOP = """
import time
print("READY", flush=True)
t0 = time.perf_counter(); sim0 = app.world.snapshot().t
try:
    for line in sys.stdin:
        if line.strip() == "RATE":
            t1 = time.perf_counter(); sim1 = app.world.snapshot().t
            print(f"RATE {(sim1 - sim0) / (t1 - t0):.4f}", flush=True)
            t0, sim0 = t1, sim1
        elif line.strip() == "STOP":
            break
finally:
    app.stop()
"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def python(code: str, *args: str) -> subprocess.Popen[str]:
    """``python -c code args`` with this checkout first on the path (a worktree's code, not an
    installed copy's), stdin and stdout as text pipes, stderr discarded."""
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.Popen(
        [sys.executable, "-c", code, *args],
        cwd=ROOT,
        env=env,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )


def wait_ready(proc: subprocess.Popen[str], what: str) -> None:
    """Read ``proc``'s stdout up to its line ``READY`` (the viser banner comes first)."""
    assert proc.stdout is not None
    while True:
        line = proc.stdout.readline()
        if not line:
            raise RuntimeError(f"the {what} exited before it was ready")
        if line.startswith("READY"):
            return


def stop(proc: subprocess.Popen[str], timeout: float = 10.0) -> None:
    """Ask ``proc`` to end (a ``STOP`` line on its stdin); kill it if it does not."""
    try:
        if proc.stdin is not None:
            proc.stdin.write("STOP\n")
            proc.stdin.flush()
        proc.wait(timeout)
    except Exception:
        proc.kill()
        proc.wait(5)


@contextlib.contextmanager
def server(script: str, *args: str) -> Iterator[tuple[subprocess.Popen[str], str]]:
    """Run ``script`` (which takes the port as argv[1], then ``args``; prints ``READY`` once it
    serves; ends on a ``STOP`` line) on a free port; yields the process and its ws:// URL."""
    port = free_port()
    proc = python(script, str(port), *args)
    try:
        wait_ready(proc, "app server")
        yield proc, f"ws://127.0.0.1:{port}"
    finally:
        stop(proc)
