"""Suite-wide: the flight pool (tests/pool.py) stops with the session; under ``--dist loadgroup``
(``make pytest``) the groups against the wall clock start first and the rest yields to them."""

import os
from collections.abc import Iterator

import pytest

from tests import pool

FIRST_GROUPS = ("browser", "wall_clock")
"""The xdist groups whose tests run one at a time against the wall clock (Makefile), longest
first: they start at once, one on each of two workers, and the rest of the suite fills in beside
them."""
LONG_SINGLES = (
    "tests/app/test_warm.py::test_after_warm",
    "tests/test_bench_before.py::test_the_real_old_step",
    "tests/app/test_cli.py::test_help_for_every_subcommand",
)
"""Tests outside any group that take 15-90 s (a cold numba compile, the old step's worktree, ten
CLI processes): handed out right after those groups, so that none of them ends the run alone
(in collection order the old step's came last, 20 s after the rest)."""
NICE = 5
"""Niceness the rest of the suite takes on beside those groups (a worker's own, so also its
flight pool's and subprocesses'): it uses the cores they leave idle, and their clocks run as if
alone (a browser test took 97 s beside flights against 42 s alone). Results do not depend on it:
nothing there reads the wall clock but its bounded waits."""


@pytest.fixture(scope="session", autouse=True)
def _flight_pool() -> Iterator[None]:
    yield
    pool.shutdown()


def _loadgroup(config: pytest.Config) -> bool:
    return config.getoption("dist", None) == "loadgroup"


def _group(item: pytest.Item) -> str | None:
    mark = item.get_closest_marker("xdist_group")
    if mark is None:
        return None
    return str(mark.args[0] if mark.args else mark.kwargs.get("name", "default"))


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_auto_num_workers(config: pytest.Config) -> int | None:
    """``-n auto``: one worker per core (as xdist counts them), and one more for the groups
    against the wall clock, which mostly wait (a browser drawing, a device's clock) while the
    others compute. PYTEST_XDIST_AUTO_NUM_WORKERS, if set, still says how many."""
    if not _loadgroup(config) or "PYTEST_XDIST_AUTO_NUM_WORKERS" in os.environ:
        return None
    from xdist.plugin import pytest_xdist_auto_num_workers as cores

    return cores(config) + 1


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_make_scheduler(config: pytest.Config, log: object) -> object:
    """xdist's loadgroup scheduling with :data:`FIRST_GROUPS` handed out first, then
    :data:`LONG_SINGLES`. Its own order is by the number of tests in a unit, which put modules of
    short flights (one group each, so that their module fixtures fly once) ahead of the five
    browser tests: the browsers, the longest unit, then started late and ended the run alone."""
    if not _loadgroup(config):
        return None
    from xdist.scheduler import LoadGroupScheduling

    class WallClockFirst(LoadGroupScheduling):
        def _assign_work_unit(self, node: object) -> None:
            queue = self.workqueue
            long = [u for u in queue if u.startswith(LONG_SINGLES)]
            for unit in [*reversed(long), *reversed(FIRST_GROUPS)]:
                if unit in queue:
                    queue.move_to_end(unit, last=False)
            super()._assign_work_unit(node)  # type: ignore[arg-type]

    return WallClockFirst(config, log)  # type: ignore[arg-type]


_niced = False


def pytest_runtest_setup(item: pytest.Item) -> None:
    """A loadgroup worker's first test outside :data:`FIRST_GROUPS` lowers the worker's priority
    by :data:`NICE` for good: each worker is handed its group first (above), so it runs no test
    of those groups after this one."""
    global _niced
    worker = hasattr(item.config, "workerinput")  # xdist tells its workers "loadgroup" so:
    if _niced or not (worker and getattr(item.config.option, "loadgroup", False)):
        return
    if _group(item) in FIRST_GROUPS:
        return
    _niced = True
    try:
        os.nice(NICE)
    except OSError:
        pass
