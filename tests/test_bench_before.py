"""``bench.before``: the old step is built from its git commit in a worktree and run in a process
of its own that imports only that tree's physics; the worktree goes away afterwards, also on
Ctrl-C; where the history is not there, one line says why.

Most tests use a made-up repository whose commit holds a tiny stand-in ``physics`` (the same
calls as the old step's, no numba), so they take seconds; one slow test runs the real commit.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import psutil
import pytest

from bench import before

ROOT = Path(__file__).resolve().parents[1]

# The calls bench.before_worker makes, each advance taking a little wall time.
STAND_IN = {
    "physics/__init__.py": "",
    "physics/shapes.py": "def load(name):\n    return name\n",
    "physics/wind.py": "class AnalyticWind:\n    def __init__(self, speed):\n        pass\n",
    "physics/sim.py": textwrap.dedent(
        """
        import time
        from dataclasses import dataclass

        @dataclass
        class LineParams:
            segments: int

        @dataclass
        class SimParams:
            kites: tuple
            line: LineParams

        class Inputs:
            @staticmethod
            def hold(st):
                return None

        def initial_state(params):
            return {"steps": 0}

        def advance(params, st, inputs, dt, w, n):
            time.sleep(1e-6 * n)
            st["steps"] += n
        """
    ),
}


def _git(repo: Path, *args: str) -> str:
    return subprocess.run(
        ["git", "-C", str(repo), *args], capture_output=True, text=True, check=True
    ).stdout.strip()


def _repo(path: Path, files: dict[str, str]) -> str:
    """A git repository at ``path`` with one commit of ``files``; returns the commit."""
    path.mkdir(parents=True, exist_ok=True)
    _git(path, "init", "--quiet")
    for name, text in files.items():
        (path / name).parent.mkdir(parents=True, exist_ok=True)
        (path / name).write_text(text)
    _git(path, "add", ".")
    _git(path, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "--quiet", "-m", "one")
    return _git(path, "rev-parse", "HEAD")


def _worktrees(repo: Path) -> list[str]:
    lines = _git(repo, "worktree", "list", "--porcelain").splitlines()
    return [s.removeprefix("worktree ") for s in lines if s.startswith("worktree ")]


def test_the_old_step_runs_on_its_own_tree_and_the_tree_goes_away(tmp_path):
    repo = tmp_path / "repo"
    commit = _repo(repo, STAND_IN)
    with before.step(repo, commit) as old:
        tree = old.tree
        assert not tree.is_relative_to(repo)  # outside the checkout its package finder reads
        assert (tree / "physics" / "sim.py").exists()
        assert old.rate(1, 100) > 0 and old.rate(10, 1) > 0
        assert old.setup_s >= old.compile_s > 0
        assert len(_worktrees(repo)) == 2
    assert old.proc.returncode == 0  # ended by the end of its input
    assert not tree.exists() and not tree.parent.exists()
    assert _worktrees(repo) == [str(repo.resolve())]


def test_a_commit_without_physics_does_not_reach_todays(tmp_path):
    """The editable install maps ``physics`` to this checkout whatever sys.path says; the worker
    drops that finder, so the import fails instead of timing today's step as the old one."""
    repo = tmp_path / "repo"
    commit = _repo(repo, {"README": "no physics here\n"})
    with pytest.raises(before.Unavailable, match="ModuleNotFoundError: No module named 'physics'"):
        with before.step(repo, commit):
            pass
    assert _worktrees(repo) == [str(repo.resolve())]


def test_where_the_history_is_not_there_one_line_says_why(tmp_path):
    plain = tmp_path / "plain"
    plain.mkdir()
    with pytest.raises(before.Unavailable, match="is not a git checkout"):
        before.check(plain)
    inner = tmp_path / "repo" / "sub"
    commit = _repo(tmp_path / "repo", {"sub/a.txt": "a\n"})
    with pytest.raises(before.Unavailable, match="is not a git checkout"):
        before.check(inner, commit)  # a wheel installed in a venv inside some checkout
    with pytest.raises(before.Unavailable, match="not in this checkout's history"):
        before.check(tmp_path / "repo", "0" * 40)
    repo = tmp_path / "repo"
    (repo / "b.txt").write_text("b\n")
    _git(repo, "add", ".")
    _git(repo, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "--quiet", "-m", "two")
    shallow = tmp_path / "shallow"
    _git(tmp_path, "clone", "--quiet", "--depth", "1", f"file://{repo}", str(shallow))
    with pytest.raises(before.Unavailable, match="not in this shallow clone") as e:
        before.check(shallow, commit)
    assert "\n" not in str(e.value)


def test_the_bench_prints_its_other_figures_without_the_history(monkeypatch):
    from bench import bench_physics

    def unavailable(*a, **k):
        raise before.Unavailable("commit 190ef56 is not in this shallow clone")

    monkeypatch.setattr(before, "check", unavailable)
    monkeypatch.setattr(bench_physics, "rate", lambda *a: 1000.0)
    monkeypatch.setattr(bench_physics, "coupled_rate", lambda quick: 10.0)
    out = bench_physics.run(quick=True)
    assert out["physics_before_skipped (the step of 190ef56)"] == (
        "commit 190ef56 is not in this shallow clone"
    )
    assert [k.split(" (")[0] for k in out][1:] == [
        "physics_steps_per_s_block",
        "physics_steps_per_s_python_step",
        "physics_steps_per_s_python_step_10_segments",
        "physics_real_time_factor_dt_1ms",
        "physics_kite_steps_per_s_8_kites",
        "physics_steps_per_s_5m_line",
        "physics_steps_per_s_200m_line",
        "coupled_steps_per_s",
    ]


def _is_worker(p: psutil.Process) -> bool:
    try:
        return "before_worker.py" in " ".join(p.cmdline())
    except psutil.NoSuchProcess:  # a git command of the parent, ended meanwhile
        return False


CTRL_C = """
import sys
from pathlib import Path
from bench import before
with before.step(Path(sys.argv[1]), sys.argv[2]) as old:
    pass
"""


def test_ctrl_c_while_the_old_step_compiles_removes_the_worktree(tmp_path):
    repo = tmp_path / "repo"
    # A physics whose import takes a minute stands in for numba compiling the old kernels.
    commit = _repo(repo, {**STAND_IN, "physics/__init__.py": "import time\ntime.sleep(60)\n"})
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = {**os.environ, "TMPDIR": str(tmp)}
    proc = subprocess.Popen(
        [sys.executable, "-c", CTRL_C, str(repo), commit], env=env, stderr=subprocess.PIPE
    )
    try:
        deadline = time.monotonic() + 30
        workers: list[psutil.Process] = []
        while not workers and time.monotonic() < deadline:
            time.sleep(0.05)
            workers = [p for p in psutil.Process(proc.pid).children() if _is_worker(p)]
        (worker,) = workers
        assert len(_worktrees(repo)) == 2
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert b"KeyboardInterrupt" in err
    assert not worker.is_running()
    assert list(tmp.iterdir()) == []
    assert _worktrees(repo) == [str(repo.resolve())]


@pytest.mark.slow
def test_the_real_old_step_still_builds_and_runs():
    """The commit's own physics with today's numba and numpy (a numba upgrade could break it);
    its kernels compile afresh, about half a minute."""
    try:
        before.check()
    except before.Unavailable as e:
        pytest.skip(f"the old step cannot be built here: {e}")
    with before.step() as old:
        assert old.rate(1, 500) > 1000
