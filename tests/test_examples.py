"""Every numbered example runs to completion (quickly) and prints something."""

import subprocess
import sys
from pathlib import Path

import pytest

from tests import pool

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = sorted((ROOT / "examples").glob("[0-9][0-9]_*.py"))
FAST_ARGS = {
    "00_headless_flight.py": ["--seconds", "3"],
    "02_tug_and_reel.py": ["--seconds", "6"],
    "01_serve.py": ["--seconds-limit", "3", "--port", "0"],
    "03_haptic_device.py": ["--seconds", "3"],
}
TIMEOUT_S = 180
# One worker for the whole file (an xdist group): under --dist loadgroup each test is handed out
# on its own, and every worker that got one ran all the examples (runs) again.
pytestmark = pytest.mark.xdist_group("test_examples")


def test_examples_exist_and_say_what_they_show():
    assert EXAMPLES
    for ex in EXAMPLES:
        text = ex.read_text(encoding="utf-8")
        assert text.startswith('"""'), f"{ex.name} lacks its opening docstring"


@pytest.fixture(scope="module")
def runs(request: pytest.FixtureRequest) -> dict[Path, subprocess.CompletedProcess]:
    """The examples this session runs, all started at once (each is its own process, and what
    is asserted of it, its exit code and output, does not depend on how fast it ran)."""
    examples = pool.collected(request, "example")
    commands = ([sys.executable, str(ex), *FAST_ARGS.get(ex.name, [])] for ex in examples)
    return dict(zip(examples, pool.run_side_by_side(commands, ROOT, TIMEOUT_S), strict=True))


@pytest.mark.parametrize("example", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(runs, example):
    out = runs[example]
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip()
