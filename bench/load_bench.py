"""Load of the browser app: server CPU and delivered frame rate with 1, 8 and 30 headless
websocket clients (app.probe, no browsers) while the server streams the scene at 60 Hz.

The server runs in its own process (``python -m app.server --fps 60``) so its CPU can be measured
with psutil (percent of ONE core, averaged over the window, including the physics thread, the
publisher and viser's websocket loop). The clients run in this process on one asyncio loop and
count /kite pose updates: "delivered fps" is the mean per client (gusty wind keeps the kite moving,
since viser does not re-send an unchanged pose). Physics real-time factor is read
from the server's own read-out afterwards via a probe of its steps: we report simulated seconds per
wall second as the server measures it (printed to stdout at stop).
"""

from __future__ import annotations

import asyncio
import subprocess
import sys
import time

import psutil

from app import probe
from bench import serving

SERVER = (
    """
import sys, time
from app.server import App
from app.world import Settings
# Gusty wind keeps the kite moving: viser skips a pose that is allclose to the last one, so a kite
# hanging still in steady wind would send (and this benchmark would count) almost no frames.
app = App(Settings(gust_intensity=0.15), port=int(sys.argv[1]), fps=60.0).start()
"""
    + serving.RATE_LOOP
)


async def _clients(url: str, n: int, seconds: float) -> list[probe.ProbeStats]:
    return list(await asyncio.gather(*(probe.watch(url, seconds, warmup=2.0) for _ in range(n))))


def measure(n_clients: int, seconds: float, proc: subprocess.Popen[str], url: str) -> dict:
    ps = psutil.Process(proc.pid)
    assert proc.stdin is not None and proc.stdout is not None
    proc.stdin.write("RATE\n")
    proc.stdin.flush()
    proc.stdout.readline()
    me = psutil.Process()
    ps.cpu_percent(None)
    me.cpu_percent(None)
    t0 = time.perf_counter()
    stats = asyncio.run(_clients(url, n_clients, seconds))
    cpu = ps.cpu_percent(None)  # over the clients' whole connection, warm-up included
    # The clients decode every frame in one Python process on the same 2-core machine; when this
    # nears 100 % the delivered frame rate measures the clients, not the server.
    client_cpu = me.cpu_percent(None)
    wall = time.perf_counter() - t0
    proc.stdin.write("RATE\n")
    proc.stdin.flush()
    rate = float(proc.stdout.readline().split()[1])
    fps = sum(s.fps for s in stats) / len(stats)
    bw = sum(s.bytes_per_s for s in stats) / len(stats)
    return {
        "clients": n_clients,
        "server_cpu_percent_of_one_core": round(cpu, 1),
        "client_process_cpu_percent": round(client_cpu, 1),
        "delivered_fps_mean": round(fps, 1),
        "delivered_fps_min": round(min(s.fps for s in stats), 1),
        "bytes_per_s_per_client": round(bw),
        "physics_real_time_factor": round(rate, 3),
        "wall_s": round(wall, 1),
    }


def run(quick: bool = False) -> dict:
    seconds = 5.0 if quick else 12.0
    out: dict = {}
    with serving.server(SERVER) as (proc, url):
        idle = psutil.Process(proc.pid)
        idle.cpu_percent(None)
        time.sleep(2.0)
        out["load_server_cpu_percent_no_clients"] = round(idle.cpu_percent(None), 1)
        for n in (1, 8, 30):
            r = measure(n, seconds, proc, url)
            for k, v in r.items():
                if k != "clients":
                    out[f"load_{n}_clients_{k}"] = v
    return out


if __name__ == "__main__":
    import json

    print(json.dumps(run(quick="--quick" in sys.argv), indent=1))
