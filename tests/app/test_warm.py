"""``takoage warm`` fills numba's cache with what the app and the tools call: afterwards a new
process loads those kernels from the cache instead of compiling them (app/warm.py).

Each check runs in its own empty cache directory (NUMBA_CACHE_DIR), so nothing the rest of the
suite compiled can stand in for the warm-up. The sky's group compiles for about 80 s cold; it is
left to ``make test``, which runs ``takoage warm`` before the suite and would stop on its error.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

# A cold compile (~100 s of one core) in a subprocess: on a loaded 2-core machine one took past
# 240 s (a full `make test` beside other work). It tests the cache, not time.
pytestmark = pytest.mark.timeout(1500)

STATS = """
import json
from physics.design import trim
from physics.fight import bench
from physics.wind import fluid

out = {}
for name, f in (("fluid._advect_x", fluid._advect_x), ("trim._sweep", trim._sweep),
                ("bench._run", bench._run)):
    out[name] = [sum(f.stats.cache_hits.values()), sum(f.stats.cache_misses.values())]
print(json.dumps(out))
"""
"""Prints the process's cache hits and misses (compiles) of one kernel of each kind warmed."""
WARM = "from app import warm; warm._timed('fluid, bench')\n" + STATS
PROBE = (
    """
from physics import shapes
from physics.design import trim
from physics.fight import bench
from physics.wind import fluid

fluid.make_wind("flat", grid=8, spin_up_s=0.05)
trim.static_trim(shapes.load("diamond"), 6.0)
bench.run(bench.Bench(), 0.005)
"""
    + STATS
)


def _python(code: str, cache: Path) -> str:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=600, env=env
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


def _stats(code: str, cache: Path) -> dict[str, list[int]]:
    return json.loads(_python(code, cache).strip().splitlines()[-1])


def test_after_warm_a_new_process_loads_the_kernels_instead_of_compiling(tmp_path) -> None:
    # The warm-up in an empty cache compiles each kernel on first use, as any process would that
    # finds no cache (a cold process: one compile serves as the check that misses are counted and
    # as the warm-up the probe then reads).
    cold = _stats(WARM, tmp_path / "cache")
    assert all(misses >= 1 for _, misses in cold.values()), cold
    warm = _stats(PROBE, tmp_path / "cache")  # a new process, after the warm-up
    for name, (hits, misses) in warm.items():
        assert hits >= 1 and misses == 0, f"{name} was compiled again after the warm-up: {warm}"


def test_a_cache_older_than_any_source_is_dropped_and_a_current_one_kept(tmp_path) -> None:
    """numba recompiles a kernel when its own file changes, not when a kernel it calls from
    another file does; so a change to any source drops every cached kernel, and nothing else."""
    from app import warm

    root = tmp_path / "physics"
    (root / "fight" / "__pycache__").mkdir(parents=True)
    (root / "__pycache__").mkdir()
    (root / "sim.py").write_text("def advance(): ...\n")
    (root / "fight" / "contact.py").write_text("def detect(): ...\n")

    def cache() -> list[Path]:
        files = [root / "__pycache__" / "sim.advance-1.py311.nbi"]
        files += [root / "__pycache__" / "sim.advance-1.py311.1.nbc"]
        files += [root / "fight" / "__pycache__" / "contact.detect-1.py311.1.nbc"]
        for f in files:
            f.write_bytes(b"compiled")
        return files

    files = cache()
    assert warm.clear_stale(root) == 3, "no stamp yet: what is cached cannot be vouched for"
    assert not any(f.exists() for f in files)
    files = cache()
    assert warm.clear_stale(root) == 0 and all(f.exists() for f in files), "sources unchanged"
    (root / "fight" / "contact.py").write_text("def detect(): return 1\n")  # the callee only
    assert warm.clear_stale(root) == 3 and not any(f.exists() for f in files)
    files = cache()
    (root / "fight" / "notes.txt").write_text("not a source")
    assert warm.clear_stale(root) == 0 and all(f.exists() for f in files)
