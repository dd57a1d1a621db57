"""Latency of the browser app (issue 8): from a GUI event reaching the server to the first scene
message that reflects it going out, with 1 and 30 connected clients. Target: p99 ≤ 50 ms.

The server runs in its own process (``App`` at 30 fps, gusty wind so the kite moves every frame),
as in bench.load_bench. The first client to connect is the controller (it flies kite 0:
app.gui.Classroom); it is alone in this process, on its own event loop, so nothing else holds up
its clock. With 30 clients the other 29 are spectators in a second process; every client decodes
every window it gets.

The controller sends events after random gaps (uniform over many frame periods), so they fall at
random phases of the physics block and of the publisher's period:

- ``drag``: a SceneNodeDragMessage moving ``/hand`` 5–15 cm from home. Reflected by the first
  ``/hand`` SetPositionMessage at that point (within 0.1 mm: the physics puts the hand exactly on
  its target at the end of the next block, and every target differs from the last by ≥ 5 cm).
- ``resume``: the Pause checkbox set to False (a GuiUpdateMessage from the browser) after
  0.35-0.5 s paused. Reflected by the first ``/kite`` pose update: while paused the kite does not
  move and viser does not re-send an unchanged pose, so nothing else can be it (a resume after
  less than 0.1 s without a pose, the pause not yet in effect, is counted and left out).
- ``readout`` (for reference): the main read-out markdown saying "paused" after a pause.

"never reflected" counts events whose reflection never came: for a drag, a later drag reached the
physics before any block had used it (the server fell behind by more than the gap).

The events start once every client has its scene (three ping round trips in a row under 10 ms).
Printed with the table: the server's and the spectators' CPU (% of one core, psutil), the kite
frames per second the controller got, and the machine's load average: on a shared machine a
starved server shows as a low frame rate at a modest CPU figure, and its latencies are the
machine's, not the design's.

Clocks: viser stamps each window with the server's ``time.perf_counter()`` as it encodes it
(``timestampSec``). On Linux that is CLOCK_MONOTONIC, one clock for every process, so ``out`` =
server stamp − client send time is the latency to the message going out of the server, and
``recv`` adds the transit to this client and its decoding; ``all out`` is the slowest of all
connected clients (the last browser served). The send → server leg is not in any stamp: websocket
ping round trips, taken throughout, bound it.

Structural part: what the server's clocks alone add, drawn from their model (no compute): a drag
waits for the next physics block (uniform 0..8 ms) and then the next publisher tick (uniform
0..1/fps); a resume waits one block (the physics thread restarts its clock on resume) and the next
tick; the read-out refreshes on every tick that is > 0.25 s after the last one.
"""

from __future__ import annotations

import asyncio
import json
import math
import os
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import msgspec
import numpy as np
import psutil
import viser
import websockets
import zstandard

from app import probe
from bench import serving

FPS = 30.0
"""Frames per second the server streams (app.server's default)."""
BLOCK_S = 0.008
"""s of simulated time per physics block (app.world.World's default block_s)."""
READOUT_S = 0.25
"""s between read-out refreshes (app.server.App._publish)."""
HIT_M = 1e-4
"""m: a /hand position this close to a drag's target reflects it."""
TARGET = 0.050
"""s: the issue's bound for p99."""
QUIET_S = 0.1
"""s without a /kite pose before a resume for it to count (the stream had stopped: 3 frames)."""

SERVER = """
import sys
from app.server import App
from app.world import Settings
# Gusty wind keeps the kite moving, so a pose update follows every block while it runs.
app = App(Settings(gust_intensity=0.15), port=int(sys.argv[1]), fps=float(sys.argv[2])).start()
print("READY", flush=True)
try:
    for line in sys.stdin:
        if line.strip() == "STOP":
            break
finally:
    app.stop()
"""

SPECTATORS = """
import sys
from bench.latency_bench import spectate
spectate(sys.argv[1], int(sys.argv[2]))
"""


@dataclass
class Log:
    """What one client received. Times are time.perf_counter() s (this machine's monotonic clock):
    ``recv`` when the window arrived here, ``out`` the server's stamp as it sent it.

    hand: (recv, out, x, y, z) per /hand position (m, world frame). kite: (recv, out) per /kite
    position update (its orientation comes in the same frame). readout: (recv, out, says
    "paused") per change of the main read-out."""

    hand: list[tuple[float, float, float, float, float]] = field(default_factory=list)
    kite: list[tuple[float, float]] = field(default_factory=list)
    readout: list[tuple[float, float, bool]] = field(default_factory=list)
    pause_uuid: str | None = None
    flying: bool = False
    replayed: bool = False

    def record(self, raw: bytes, recv: float, dctx: Any) -> None:
        """Log one window (the wire format of app.probe.decode, with the server's stamp)."""
        n_inner = int.from_bytes(raw[0:8], "little")
        n_comp = int.from_bytes(raw[8:16], "little")
        doc = msgspec.msgpack.decode(
            dctx.decompress(raw[16 : 16 + n_comp], max_output_size=n_inner)
        )
        out = float(doc.get("timestampSec", math.nan))
        for m in doc.get("messages", ()):
            kind = m.get("type")
            if kind == "SetPositionMessage":
                if m.get("name") == "/kite":
                    self.kite.append((recv, out))
                elif m.get("name") == "/hand":
                    x, y, z = m["position"]
                    self.hand.append((recv, out, float(x), float(y), float(z)))
            elif kind == "GuiCheckboxMessage" and m["props"].get("label") == "Pause":
                self.pause_uuid = str(m["uuid"])
            elif kind in ("GuiUpdateMessage", "GuiMarkdownMessage"):
                text = (m.get("updates") or m.get("props") or {}).get("_markdown")
                if not isinstance(text, str):
                    continue
                if "| physics |" in text:  # the sky read-out (app.gui.format.sky_table)
                    self.readout.append((recv, out, "paused" in text))
                elif "You control the sky" in text:  # this browser's role line (app.gui.browser)
                    self.flying = True
            elif kind == "ReplayDoneMessage":
                self.replayed = True

    def as_json(self) -> dict[str, Any]:
        return {"hand": self.hand, "kite": self.kite, "readout": self.readout}

    @staticmethod
    def from_json(d: dict[str, Any]) -> Log:
        return Log(
            hand=[tuple(r) for r in d["hand"]],
            kite=[tuple(r) for r in d["kite"]],
            readout=[tuple(r) for r in d["readout"]],
        )


def _connect(url: str) -> Any:
    return websockets.connect(
        url,
        subprotocols=[websockets.Subprotocol(f"viser-v{viser.__version__}")],
        max_size=64 * 2**20,
        open_timeout=20,
        close_timeout=2,
    )


async def _receive(ws: Any, log: Log) -> None:
    dctx = zstandard.ZstdDecompressor()
    try:
        async for raw in ws:
            log.record(raw, time.perf_counter(), dctx)
    except websockets.ConnectionClosed:
        pass


async def _until(cond: Any, timeout: float, what: str) -> None:
    end = time.perf_counter() + timeout
    while not cond():
        if time.perf_counter() > end:
            raise TimeoutError(f"latency bench: {what} within {timeout:g} s")
        await asyncio.sleep(0.01)


# ----------------------------------------------------------------------------- spectators


def spectate(url: str, n: int) -> None:
    """``n`` viewers of ``url`` logging what they get; ``READY`` once all have the scene, their
    logs as one JSON line after a ``STOP`` line on stdin (run in a process of its own)."""

    async def main() -> list[Log]:
        stop = asyncio.Event()
        loop = asyncio.get_running_loop()

        def wait_stop() -> None:
            for line in sys.stdin:
                if line.strip() == "STOP":
                    break
            loop.call_soon_threadsafe(stop.set)

        threading.Thread(target=wait_stop, daemon=True).start()
        logs = [Log() for _ in range(n)]

        async def one(log: Log) -> None:
            async with _connect(url) as ws:
                await ws.send(msgspec.msgpack.encode(probe.camera_message()))
                task = asyncio.create_task(_receive(ws, log))
                await stop.wait()
                task.cancel()

        tasks = [asyncio.create_task(one(log)) for log in logs]
        await _until(lambda: all(g.replayed for g in logs), 60.0, "spectators connected")
        await asyncio.sleep(0.5)  # their per-browser GUI folders
        print("READY", flush=True)
        await asyncio.gather(*tasks, return_exceptions=True)
        return logs

    logs = asyncio.run(main())
    print(json.dumps([g.as_json() for g in logs]), flush=True)


# ----------------------------------------------------------------------------- the controller


@dataclass
class Session:
    """One run's events (client send times, perf_counter s) and every client's log."""

    drags: list[tuple[float, tuple[float, float, float]]] = field(default_factory=list)
    pauses: list[tuple[float, float]] = field(default_factory=list)  # (pause sent, resume sent)
    pings: list[float] = field(default_factory=list)  # round trips, s
    started: float = 0.0  # s, when the events began (every client connected and settled)
    controller: Log = field(default_factory=Log)
    spectators: list[Log] = field(default_factory=list)


def _xyz(p: Any) -> tuple[float, float, float]:
    return (float(p[0]), float(p[1]), float(p[2]))


def _targets(home: np.ndarray, n: int, rng: np.random.Generator) -> list[np.ndarray]:
    """``n`` hand targets 5–15 cm from ``home`` (3,) m, each ≥ 5 cm from the one before."""
    out: list[np.ndarray] = []
    prev = home
    while len(out) < n:
        a = rng.uniform(0.0, 2.0 * math.pi)
        p = home + rng.uniform(0.05, 0.15) * np.array([math.cos(a), math.sin(a), 0.0])
        p[2] += rng.uniform(-0.05, 0.05)
        if np.linalg.norm(p - prev) >= 0.05:
            out.append(p)
            prev = p
    return out


async def _control(
    url: str,
    n_drags: int,
    n_pauses: int,
    rng: np.random.Generator,
    spectators: Any,
    on_start: Any = lambda: None,
) -> Session:
    """Connect first (the controller), start the spectators, call ``on_start()`` once all are
    settled, send the events; returns the controller's log and the events."""
    s = Session()
    log = s.controller
    async with _connect(url) as ws:
        await ws.send(msgspec.msgpack.encode(probe.camera_message()))
        rx = asyncio.create_task(_receive(ws, log))
        await _until(lambda: log.flying and log.hand and log.pause_uuid, 30.0, "controller up")
        await asyncio.to_thread(spectators.start)

        async def rtt() -> float:
            t0 = time.perf_counter()
            await (await ws.ping())
            return time.perf_counter() - t0

        # Settled: the new browsers' scenes are sent (3 round trips in a row under 10 ms), or 10 s.
        end, quick = time.perf_counter() + 10.0, 0
        while quick < 3 and time.perf_counter() < end:
            quick = quick + 1 if await rtt() < 0.01 else 0
            await asyncio.sleep(0.05)
        s.started = time.perf_counter()
        on_start()

        async def ping() -> None:
            while True:
                s.pings.append(await rtt())
                await asyncio.sleep(rng.uniform(0.05, 0.15))

        pinger = asyncio.create_task(ping())

        async def send(msg: dict[str, Any]) -> float:
            t = time.perf_counter()
            await ws.send(msgspec.msgpack.encode(msg))
            return t

        def pause(on: bool) -> dict[str, Any]:
            """The browser's message for a click on the Pause checkbox."""
            return {"type": "GuiUpdateMessage", "uuid": log.pause_uuid, "updates": {"value": on}}

        home = np.array(log.hand[-1][2:])
        try:
            await send(probe.drag_message("/hand", "start", _xyz(home)))
            for p in _targets(home, n_drags, rng):
                await asyncio.sleep(rng.uniform(0.08, 0.2))
                to = _xyz(p)
                s.drags.append((await send(probe.drag_message("/hand", "update", to)), to))
            await asyncio.sleep(0.3)
            await send(probe.drag_message("/hand", "end", _xyz(home)))
            await asyncio.sleep(0.5)
            for _ in range(n_pauses):
                t_pause = await send(pause(True))
                await asyncio.sleep(rng.uniform(0.35, 0.5))
                s.pauses.append((t_pause, await send(pause(False))))
                await asyncio.sleep(rng.uniform(0.3, 0.45))
        finally:
            pinger.cancel()
            rx.cancel()
    return s


class _Spectators:
    """The spectators' process (none for ``n`` = 0): started from the controller once it flies."""

    def __init__(self, url: str, n: int) -> None:
        self.url, self.n = url, n
        self.proc: Any = None

    def start(self) -> None:
        if self.n > 0:
            self.proc = serving.python(SPECTATORS, self.url, str(self.n))
            serving.wait_ready(self.proc, "spectators' process")

    def logs(self) -> list[Log]:
        if self.proc is None:
            return []
        assert self.proc.stdin is not None and self.proc.stdout is not None
        self.proc.stdin.write("STOP\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        self.proc.wait(10)
        return [Log.from_json(d) for d in json.loads(line)]

    def kill(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(5)


# ----------------------------------------------------------------------------- analysis


def _first_hand(log: Log, after: float, to: tuple[float, float, float]) -> tuple[float, float]:
    for recv, out, x, y, z in log.hand:
        if recv > after and max(abs(x - to[0]), abs(y - to[1]), abs(z - to[2])) < HIT_M:
            return recv, out
    return math.nan, math.nan


def _first_kite(log: Log, after: float) -> tuple[float, float]:
    for recv, out in log.kite:
        if recv > after:
            return recv, out
    return math.nan, math.nan


def _first_readout(log: Log, after: float, until: float, paused: bool) -> tuple[float, float]:
    for recv, out, says in log.readout:
        if after < recv < until and says == paused:
            return recv, out
    return math.nan, math.nan


def latencies(s: Session) -> dict[str, dict[str, np.ndarray]]:
    """Per event kind: ``recv`` and ``out`` at the controller, ``all_out`` the slowest client's
    ``out`` (arrays of s; NaN where the reflection never came)."""
    logs = [s.controller, *s.spectators]
    res: dict[str, dict[str, list[float]]] = {
        k: {"recv": [], "out": [], "all_out": []} for k in ("drag", "resume", "readout")
    }

    def add(kind: str, sent: float, found: list[tuple[float, float]]) -> None:
        r = res[kind]
        r["recv"].append(found[0][0] - sent)
        r["out"].append(found[0][1] - sent)
        r["all_out"].append(float(np.max([f[1] for f in found])) - sent)  # NaN: one missed

    for sent, to in s.drags:
        add("drag", sent, [_first_hand(g, sent, to) for g in logs])
    skipped = 0
    for t_pause, t_resume in s.pauses:
        if any(t_resume - QUIET_S < recv < t_resume for g in logs for recv, _ in g.kite):
            skipped += 1  # the stream had not stopped yet: no unambiguous resume
            continue
        add("resume", t_resume, [_first_kite(g, t_resume) for g in logs])
        add("readout", t_pause, [_first_readout(g, t_pause, t_resume, True) for g in logs])
    out = {k: {q: np.array(v) for q, v in r.items()} for k, r in res.items()}
    out["resume"]["skipped"] = np.array([skipped])
    return out


def structural(kind: str, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` draws of the clocks' share of ``kind``'s latency, s (see the module docstring)."""
    period = 1.0 / FPS
    tick = rng.uniform(0.0, period, n)
    if kind == "drag":
        return rng.uniform(0.0, BLOCK_S, n) + tick
    if kind == "resume":
        return BLOCK_S + tick
    return rng.uniform(0.0, math.ceil(READOUT_S / period + 1e-9) * period, n)


def _q(a: np.ndarray) -> dict[str, float]:
    ok = a[np.isfinite(a)]
    if ok.size == 0:
        return {"p50": math.nan, "p90": math.nan, "p99": math.nan, "max": math.nan}
    p50, p90, p99 = np.percentile(ok, [50, 90, 99])
    return {"p50": p50, "p90": p90, "p99": p99, "max": float(ok.max())}


def measure(
    n_clients: int, n_drags: int, n_pauses: int, seed: int = 0, script: str = SERVER
) -> dict[str, Any]:
    """One server (``script``, as :data:`SERVER`), ``n_clients`` clients (the controller and
    ``n_clients - 1`` spectators)."""
    rng = np.random.default_rng(seed)
    with serving.server(script, str(FPS)) as (proc, url):
        spectators = _Spectators(url, n_clients - 1)
        procs = [psutil.Process(proc.pid)]

        def started() -> None:
            if spectators.proc is not None:
                procs.append(psutil.Process(spectators.proc.pid))
            for ps in procs:
                ps.cpu_percent(None)

        try:
            s = asyncio.run(_control(url, n_drags, n_pauses, rng, spectators, started))
            cpu = [ps.cpu_percent(None) for ps in procs]  # % of one core during the events
            s.spectators = spectators.logs()
        finally:
            spectators.kill()
    lat = latencies(s)
    t_drags = [t for t, _ in s.drags]
    frames = sum(t_drags[0] < r < t_drags[-1] for r, _ in s.controller.kite)
    out: dict[str, Any] = {
        "clients": n_clients,
        "ping_ms": _q(np.array(s.pings) * 1e3),
        "server_cpu_percent": cpu[0],
        "spectators_cpu_percent": cpu[1] if len(cpu) > 1 else 0.0,
        "fps_delivered": frames / max(t_drags[-1] - t_drags[0], 1e-9),
        "load_average": os.getloadavg()[0],
    }
    for kind, r in lat.items():
        row: dict[str, Any] = {q: _q(v * 1e3) for q, v in r.items() if q != "skipped"}
        row["n"] = int(np.isfinite(r["out"]).sum())
        row["missed"] = int(np.isnan(r["out"]).sum())
        row["structural"] = _q(structural(kind, 100_000, rng) * 1e3)
        if "skipped" in r:
            row["skipped"] = int(r["skipped"][0])
        out[kind] = row
    return out


def table(rows: list[dict[str, Any]]) -> str:
    """The measured figures as a text table (ms)."""
    lines = [
        f"latency, GUI event -> first scene message reflecting it (ms; {FPS:g} fps, "
        f"{BLOCK_S * 1e3:g} ms physics block, read-out every {READOUT_S:g} s; target p99 <= "
        f"{TARGET * 1e3:g} ms)",
        f"{'clients':>7} {'event':8} {'what':10} {'n':>4} {'p50':>6} {'p90':>6} {'p99':>6} "
        f"{'max':>6}",
    ]

    def line(n: Any, ev: str, what: str, k: Any, q: dict[str, float]) -> str:
        return (
            f"{n!s:>7} {ev:8} {what:10} {k!s:>4} {q['p50']:6.1f} {q['p90']:6.1f} "
            f"{q['p99']:6.1f} {q['max']:6.1f}"
        )

    for r in rows:
        c = r["clients"]
        for kind in ("drag", "resume", "readout"):
            e = r[kind]
            lines.append(line(c, kind, "out", e["n"], e["out"]))
            lines.append(line("", "", "recv", "", e["recv"]))
            if c > 1:
                lines.append(line("", "", "all out", "", e["all_out"]))
            lines.append(line("", "", "structural", "", e["structural"]))
        lines.append(line("", "ping", "round trip", "", r["ping_ms"]))
        notes = [f"{r[k]['missed']} {k} never reflected" for k in ("drag", "resume", "readout")]
        notes.append(f"{r['resume'].get('skipped', 0)} resumes before the stream stopped")
        lines.append(f"{'':>7} ({', '.join(notes)})")
        lines.append(
            f"{'':>7} (server {r['server_cpu_percent']:.0f} % of one core, spectators' process "
            f"{r['spectators_cpu_percent']:.0f} %, {r['fps_delivered']:.1f} fps to the "
            f"controller, load average {r['load_average']:.1f} on {os.cpu_count()} cores)"
        )
    return "\n".join(lines)


def run(quick: bool = False) -> dict:
    """The figures for ``takoage bench`` (ms); the table goes to stderr as it is made."""
    n_drags, n_pauses = (50, 25) if quick else (200, 80)
    rows = [measure(n, n_drags, n_pauses, seed=n) for n in (1, 30)]
    print(table(rows), file=sys.stderr, flush=True)
    out: dict = {}
    for r in rows:
        c = r["clients"]
        for kind in ("drag", "resume", "readout"):
            for what in ("out", "all_out", "structural"):
                if what == "all_out" and c == 1:
                    continue
                q = r[kind][what]
                out[f"latency_{c}_clients_{kind}_{what}_ms (p50/p90/p99/max)"] = "/".join(
                    f"{q[k]:.1f}" for k in ("p50", "p90", "p99", "max")
                )
        out[f"latency_{c}_clients_ping_ms (p50/p99)"] = (
            f"{r['ping_ms']['p50']:.2f}/{r['ping_ms']['p99']:.2f}"
        )
        out[f"latency_{c}_clients_server_cpu_percent_of_one_core"] = round(
            r["server_cpu_percent"], 1
        )
        out[f"latency_{c}_clients_fps_delivered"] = round(r["fps_delivered"], 1)
    return out


if __name__ == "__main__":
    res = run(quick="--quick" in sys.argv)
    if "--json" in sys.argv:
        print(json.dumps(res))
