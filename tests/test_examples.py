"""Every numbered example runs to completion (quickly) and prints something."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = sorted((ROOT / "examples").glob("[0-9][0-9]_*.py"))
FAST_ARGS = {
    "00_headless_flight.py": ["--seconds", "3"],
    "02_tug_and_reel.py": ["--seconds", "6"],
    "01_serve.py": ["--seconds-limit", "3", "--port", "0"],
    "03_haptic_device.py": ["--seconds", "3"],
}


def test_examples_exist_and_say_what_they_show():
    assert EXAMPLES
    for ex in EXAMPLES:
        text = ex.read_text(encoding="utf-8")
        assert text.startswith('"""'), f"{ex.name} lacks its opening docstring"


@pytest.mark.parametrize("example", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(example):
    args = FAST_ARGS.get(example.name, [])
    out = subprocess.run(
        [sys.executable, str(example), *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip()
