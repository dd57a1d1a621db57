"""Haptics: the sim daemon's servo loop and the device → server → device round trip, while the
server also streams the scene to a browser. Targets (the haptics issue): a 1 kHz servo loop with
p99 tick jitter ≤ 0.5 ms, and a round trip p99 ≤ 5 ms on loopback.

The server is the real app, in this process: ``App(Settings(gust_intensity=0.15), port=0,
device_port=0)`` (gusty wind keeps the kite moving, so the scene streams every frame). One
headless browser (app.probe, reporting a camera, decoding every window) watches it from a
process of its own, as a real browser would. The daemon is what a user runs, in its own process:
``python -m app.cli device --backend sim --script circle --json --seconds S`` (plus ``--trace``,
a ring write per tick, for the model age below). It flies twice against the same server: as
shipped (SCHED_FIFO when the OS allows it, app.device.daemon.REALTIME_PRIORITY) and at normal
priority (REALTIME_PRIORITY = 0), so the two columns of the table are the remedy's before and
after in one run, under the same load.

Figures, all on CLOCK_MONOTONIC (Python's time.monotonic, one clock for every process on Linux):

- servo rate and tick jitter: the daemon's own ``servo_hz`` and ``jitter_ms_p50/p99``, jitter =
  |tick period − 1 ms| over every tick of the flight;
- round trip: the daemon's ``rtt_ms_p50/p99``, a ``state`` sent → the first ``cmd`` echoing it
  taken, on the daemon's clock (so it includes waiting for the next tick: up to 1 ms). Split on
  the server: "up" = the state's ``t`` → the hub thread handling it (transit and the hub
  thread's wake-up, GIL included), "turnaround" = handling it → its answer sent;
- model age: from a state to the first ``cmd`` whose line model came from a physics block that
  used it, taken by the daemon. The hub's handlers are wrapped here (the app is not changed): the
  device's ``hand_target`` (called at the start of each block) notes the newest state, which is
  the one the block uses, and ``on_line_end`` (its end) notes the seq of the command that sends
  the block's model; the daemon's trace gives the tick at which a command of that seq or later
  was in force. "used" counts the states a block used (one in four at 500 states/s and 125
  blocks/s); "any" counts every state the hub received, to the first model from a block that
  used it or a newer one (what a movement of the stylus waits for before the line it feels
  reflects it). Both are slight overestimates: the state is read just before the block reads it,
  and a command sent by the hub thread may carry the new model one seq earlier.

Printed with the table: the daemon's and this (server) process's CPU (% of one core, psutil),
the frames per second the browser got, and the load average. This benchmark runs on shared
machines: the load average says how much else ran.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import psutil

from app.device import protocol
from bench import serving

JITTER_TARGET_MS = 0.5
"""ms: the p99 tick jitter the issue asks for."""
RTT_TARGET_MS = 5.0
"""ms: the p99 round trip the issue asks for."""
SERVO_HZ = 1000.0
"""The sim backend's servo rate."""

NORMAL_PRIORITY = """
import runpy, sys
from app.device import daemon
daemon.REALTIME_PRIORITY = 0  # the loop as it was before it asked for SCHED_FIFO
sys.argv[0] = "takoage"
runpy.run_module("app.cli", run_name="__main__")
"""

BROWSER = """
import sys
from app import probe
probe.watch_sync(sys.argv[1], float(sys.argv[2]), viewer=True)
"""


@dataclass
class Recorder:
    """What the server saw, from the hub's wrapped handlers (hub clock, s; daemon fields as sent).

    states: (seq, t daemon, handled, answered) per state the hub took. blocks: (seq, t of the
    newest state when the block began, the seq of the command that sent its model) per block."""

    states: list[tuple[int, float, float, float]] = field(default_factory=list)
    blocks: list[tuple[int, float, int]] = field(default_factory=list)
    _used: tuple[int, float] | None = None

    def attach_hub(self, hub: Any) -> None:
        handle = hub._state

        def state(dev: Any, m: protocol.State, now: float) -> None:
            handle(dev, m, now)
            self.states.append((m.seq, m.t, now, hub.clock()))

        hub._state = state

    def attach_source(self, source: Any) -> None:
        target, line_end = source.hand_target, source.on_line_end

        def hand_target(t: float) -> Any:
            s = source.state  # read first: the block uses this state or a newer one
            self._used = (s.seq, s.t) if s is not None else None
            return target(t)

        def on_line_end(*args: Any) -> None:
            line_end(*args)
            if self._used is not None:
                self.blocks.append((*self._used, source.cmd_seq))

        source.hand_target, source.on_line_end = hand_target, on_line_end


def _q(values: Any) -> tuple[float, float]:
    a = np.asarray(values, dtype=float)
    a = a[np.isfinite(a)]
    if a.size == 0:
        return math.nan, math.nan
    p50, p99 = np.percentile(a, [50, 99])
    return float(p50), float(p99)


def model_ages(rec: Recorder, tick_t: np.ndarray, tick_cmd: np.ndarray) -> dict[str, Any]:
    """Model ages (s) from the recorder and the daemon's trace (tick times, s daemon clock, and
    the seq of the command in force each tick): ``used`` per state a block used, ``any`` per
    state the hub received (see the module docstring)."""
    if not rec.blocks or tick_t.size == 0:
        return {"used": np.zeros(0), "any": np.zeros(0)}
    in_force = np.maximum.accumulate(tick_cmd)
    blocks = np.array(rec.blocks, dtype=float)
    used_seq, used_t, cmd_seq = blocks[:, 0], blocks[:, 1], blocks[:, 2]
    first = np.searchsorted(in_force, cmd_seq, side="left")  # the first tick with it in force
    ok = first < tick_t.size
    arrival = np.full(len(blocks), math.nan)
    arrival[ok] = tick_t[first[ok]]
    ages: dict[str, Any] = {"used": arrival - used_t}
    states = np.array([(s[0], s[1]) for s in rec.states], dtype=float).reshape(-1, 2)
    order = np.maximum.accumulate(used_seq)  # blocks in time order use ever newer states
    k = np.searchsorted(order, states[:, 0], side="left")  # the first block using it or newer
    # States from before the first block was noted (the source is wrapped once paired) are out.
    fine = (k < len(blocks)) & (states[:, 0] >= used_seq[0])
    ages["any"] = np.full(len(states), math.nan)
    ages["any"][fine] = arrival[k[fine]] - states[fine, 1]
    return ages


def _daemon(port: int, seconds: float, trace: Path, realtime: bool) -> subprocess.Popen[str]:
    args = ["device", "--backend", "sim", "--script", "circle", "--json"]
    args += ["--seconds", f"{seconds:g}", "--server", f"127.0.0.1:{port}", "--trace", str(trace)]
    head = ["-m", "app.cli"] if realtime else ["-c", NORMAL_PRIORITY]
    env = dict(
        os.environ, PYTHONPATH=str(serving.ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")
    )
    return subprocess.Popen(
        [sys.executable, *head, *args],
        cwd=serving.ROOT,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _policy(pid: int) -> str:
    try:
        return "SCHED_FIFO" if os.sched_getscheduler(pid) == os.SCHED_FIFO else "normal"
    except (OSError, AttributeError):
        return "unknown"


def _wait(cond: Any, timeout: float, what: str, proc: subprocess.Popen[str]) -> None:
    end = time.monotonic() + timeout
    while not cond():
        if proc.poll() is not None or time.monotonic() > end:
            err = proc.stderr.read() if proc.stderr is not None and proc.poll() is not None else ""
            raise RuntimeError(f"haptics bench: {what} within {timeout:g} s. {err.strip()}")
        time.sleep(0.01)


def fly(app: Any, seconds: float, realtime: bool, folder: Path) -> dict[str, Any]:
    """One daemon flight of ``seconds`` s against ``app`` (started, its browser watching): the
    daemon's figures, the server's split of the round trip, the model ages and the CPU."""
    hub = app.devices
    rec = Recorder()
    rec.attach_hub(hub)
    trace = folder / f"trace_{'rt' if realtime else 'normal'}.npz"
    before = {d.session for d in hub.devices()}  # a device still leaving is not this one

    def paired() -> Any:
        source = hub.device_for(0)
        return source if source is not None and source.session not in before else None

    proc = _daemon(hub.port, seconds, trace, realtime)
    try:
        _wait(paired, 20.0, "the daemon paired", proc)
        source = paired()
        rec.attach_source(source)
        daemon_ps, server_ps = psutil.Process(proc.pid), psutil.Process()
        daemon_ps.cpu_percent(None)
        server_ps.cpu_percent(None)
        policy = _policy(proc.pid)
        time.sleep(max(0.5, seconds - 1.5))  # the flight, less start-up and the ramp-down
        cpu = (daemon_ps.cpu_percent(None), server_ps.cpu_percent(None))
        load = os.getloadavg()[0]
        out, err = proc.communicate(timeout=seconds + 30.0)
        if proc.returncode != 0:
            raise RuntimeError(f"haptics bench: the daemon failed ({proc.returncode}): {err}")
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)
        del hub._state  # unwrapped: the next flight wraps it again
    stats = json.loads(out.strip().splitlines()[-1])
    with np.load(trace) as tr:
        ages = model_ages(rec, tr["t"], tr["cmd"])
    states = np.array(rec.states, dtype=float).reshape(-1, 4)
    span = (rec.states[-1][2] - rec.states[0][2]) if len(rec.states) > 1 else math.nan
    return {
        "priority": policy,
        "servo_hz": stats["servo_hz"],
        "jitter_ms": (stats["jitter_ms_p50"], stats["jitter_ms_p99"]),
        "rtt_ms": (stats["rtt_ms_p50"], stats["rtt_ms_p99"]),
        "up_ms": _q((states[:, 2] - states[:, 1]) * 1e3),
        "turnaround_ms": _q((states[:, 3] - states[:, 2]) * 1e3),
        "age_used_ms": _q(ages["used"] * 1e3),
        "age_any_ms": _q(ages["any"] * 1e3),
        "blocks_per_s": len(rec.blocks) / span if span > 0 else math.nan,
        "states": len(rec.states),
        "cmds": stats["cmds"],
        "dropped": stats["dropped"],
        "daemon_cpu_percent": cpu[0],
        "server_cpu_percent": cpu[1],
        "load_average": load,
        "seconds": seconds,
    }


def measure(seconds: float, compare_seconds: float) -> dict[str, Any]:
    """The app, its browser, and the two flights (as shipped, then at normal priority)."""
    from app.server import App
    from app.world import Settings

    with contextlib.redirect_stdout(sys.stderr):  # viser's banner: stdout is for the figures
        app = App(Settings(gust_intensity=0.15), port=0, device_port=0).start()
    browser: subprocess.Popen[str] | None = None
    try:
        assert app.devices is not None
        watch = seconds + compare_seconds + 60.0  # outlives both flights; killed after them
        browser = serving.python(BROWSER, f"ws://127.0.0.1:{app.port}", f"{watch:g}")
        _wait(lambda: len(app.server.get_clients()) > 0, 30.0, "the browser connected", browser)
        time.sleep(1.0)  # its scene and panel
        frames0, t0 = app.frames, time.monotonic()
        with tempfile.TemporaryDirectory() as tmp:
            flights = [fly(app, seconds, True, Path(tmp))]
            flights.append(fly(app, compare_seconds, False, Path(tmp)))
        fps = (app.frames - frames0) / (time.monotonic() - t0)
        alive = browser.poll() is None
    finally:
        with contextlib.redirect_stdout(sys.stderr):
            app.stop()  # first: a browser gone before the app leaves its camera handles dangling
        if browser is not None and browser.poll() is None:
            browser.kill()
            browser.wait(5)
    return {
        "flights": flights,
        "server_fps": fps,
        "browser_connected": alive,
        "cores": os.cpu_count(),
        "when": time.strftime("%Y-%m-%d %H:%M"),
        "cpu": _cpu_name(),
    }


def _cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown CPU"


def table(res: dict[str, Any]) -> str:
    """The figures as a text table."""
    a, b = res["flights"]
    heads = (f"as shipped ({a['priority']})", f"normal priority ({b['priority']})")
    lines = [
        f"haptics: sim daemon (own process) on kite 0 of the app, one browser streaming; "
        f"{res['when']}, {res['cores']} cores ({res['cpu']})",
        f"{'what (ms unless said)':40} {heads[0]:>22} {heads[1]:>22}   target",
    ]

    def row(name: str, key: str, target: str = "", fmt: str = "{:.3f}") -> None:
        cells = []
        for f in (a, b):
            v = f[key]
            cells.append(
                " / ".join(fmt.format(x) for x in v) if isinstance(v, tuple) else fmt.format(v)
            )
        lines.append(f"{name:40} {cells[0]:>22} {cells[1]:>22}   {target}")

    row("servo loop rate (Hz)", "servo_hz", f"{SERVO_HZ:g}", "{:.1f}")
    row("tick jitter |period - 1 ms| p50 / p99", "jitter_ms", f"p99 <= {JITTER_TARGET_MS:g}")
    row("round trip state -> cmd p50 / p99", "rtt_ms", f"p99 <= {RTT_TARGET_MS:g}", "{:.2f}")
    row("  up: state sent -> hub handles it", "up_ms", "", "{:.2f}")
    row("  hub turnaround: handled -> cmd sent", "turnaround_ms", "", "{:.2f}")
    row("model age, states a block used", "age_used_ms", "", "{:.2f}")
    row("model age, any state", "age_any_ms", "", "{:.2f}")
    row("physics blocks per second", "blocks_per_s", "", "{:.1f}")
    row("daemon CPU (% of one core)", "daemon_cpu_percent", "", "{:.0f}")
    row("server process CPU (% of one core)", "server_cpu_percent", "", "{:.0f}")
    row("load average (1 min) after the flight", "load_average", "", "{:.1f}")
    row("flight (s)", "seconds", "", "{:g}")
    for f, h in zip((a, b), heads, strict=True):
        met = f["jitter_ms"][1] <= JITTER_TARGET_MS, f["rtt_ms"][1] <= RTT_TARGET_MS
        lines.append(
            f"  {h}: jitter target {'met' if met[0] else 'MISSED'}, round-trip target "
            f"{'met' if met[1] else 'MISSED'}; {f['states']} states, {f['cmds']} commands taken, "
            f"dropped {f['dropped'] or 'none'}"
        )
    lines.append(
        f"  server streamed {res['server_fps']:.1f} scene frames/s to the browser "
        f"({'connected throughout' if res['browser_connected'] else 'BROWSER GONE'})"
    )
    return "\n".join(lines)


def run(quick: bool = False, stream: TextIO | None = None) -> dict:
    """The figures for ``takoage bench``; the table goes to ``stream`` (stderr by default)."""
    res = measure(*((5.0, 4.0) if quick else (12.0, 8.0)))
    print(table(res), file=stream or sys.stderr, flush=True)
    out: dict = {}
    for f, name in zip(res["flights"], ("haptics", "haptics_normal_priority"), strict=True):
        out[f"{name}_priority"] = f["priority"]
        out[f"{name}_servo_hz"] = round(f["servo_hz"], 1)
        for key in ("jitter_ms", "rtt_ms", "age_used_ms", "age_any_ms"):
            out[f"{name}_{key} (p50/p99)"] = "/".join(f"{x:.3f}" for x in f[key])
    return out


def main(argv: list[str] | None = None) -> int:
    """``python -m bench.haptics_bench [--quick] [--json]``: the table, and the figures as JSON."""
    args = sys.argv[1:] if argv is None else argv
    as_json = "--json" in args
    res = run(quick="--quick" in args, stream=sys.stderr if as_json else sys.stdout)
    if as_json:
        print(json.dumps(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
