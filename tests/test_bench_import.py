"""``takoage bench`` reaches ``bench`` as an installed package, not through a sys.path patch.

Whether an installed copy provides ``bench`` can only be seen after ``pip install -e .``; what is
checked here is what makes that true: the distribution's package list includes it, and the CLI
does not reach around the install.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from setuptools import find_packages

ROOT = Path(__file__).resolve().parents[1]


def test_bench_is_a_package_of_the_distribution():
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())
    include = cfg["tool"]["setuptools"]["packages"]["find"]["include"]
    found = find_packages(str(ROOT), include=include)
    assert "bench" in found
    assert {"physics", "physics.wind", "app"} <= set(found)


def test_the_cli_does_not_patch_sys_path():
    assert "sys.path" not in (ROOT / "app" / "cli.py").read_text()
