"""Fighting kites: the shared sky's physics speed with line contact on and off, and the server's
CPU with 8 browsers connected to an 8-kite sky.

Physics: 8 kites on 15 m lines of 0.3 m segments (50 segments each), 6 m/s, four duels: in each,
a hard computer opponent (physics.fight.opponent) walks round a held kite's flyer and saws its
line. The same 25 s of simulated flight (the first hooks come after ~13 s) is stepped with
contact on and with it off (``SimParams.line_contact``), dt = 1 ms in blocks of 8 ms as the app
steps; only ``physics.sim.advance`` is timed (the controllers run between the blocks), the
compile is warmed up first. Reported: steps per second over the fight and over its part with
lines touching, the contacts held per step, the ratio on/off.

Server: ``python -m app.server`` in its own process with 8 kites in the sky, 8 headless
websocket clients (app.probe) streaming the scene; server CPU in percent of one core and the
physics' real-time factor, as bench.load_bench.
"""

from __future__ import annotations

import asyncio
import dataclasses
import sys
import time

import numpy as np
import psutil

from app import probe
from bench import serving
from physics import shapes, sim, wind
from physics.fight import opponent

KITES = 8
LINE = 15.0  # m: 50 segments of 0.3 m
SECONDS = 25.0
DT = 1e-3
BLOCK = 8


def _sky(contact: bool) -> tuple[sim.SimParams, sim.SimState, wind.Wind]:
    k = dataclasses.replace(shapes.load("rectangular"), tails=())
    ln = sim.LineParams.of_material("cotton", length=LINE)
    # Four duels 40 m apart across the wind; in each the opponent's flyer stands 10 m from the
    # target's.
    hands = tuple((0.0, 40.0 * (i // 2) + 10.0 * (i % 2)) for i in range(KITES))
    p = sim.SimParams(kites=(k,) * KITES, lines=(ln,) * KITES, hands=hands, line_contact=contact)
    return p, sim.initial_state(p), wind.make("uniform", speed=6.0)


def physics(seconds: float = SECONDS) -> dict:
    """Steps per second of the fight with contact on and off (see the module's description)."""
    out: dict = {}
    for contact in (True, False):
        p, st, w = _sky(contact)
        inp = sim.Inputs.hold(st)
        sim.advance(p, st, inp, DT, w, 2000)  # warm: compiled, kites up
        ctls = {2 * i + 1: opponent.Controller("hard", seed=i) for i in range(KITES // 2)}
        t_adv = 0.0
        t_touch = 0.0
        steps = steps_touch = contacts = 0
        t0 = st.time
        while st.time - t0 < seconds:
            for k, ctl in ctls.items():
                hand, reel = ctl.act(st.time + BLOCK * DT, opponent.observe(p, st, k, k - 1))
                inp.hand[k], inp.reel_rate[k] = hand, reel
            c0 = time.perf_counter()
            sim.advance(p, st, inp, DT, w, BLOCK)
            dt_wall = time.perf_counter() - c0
            t_adv += dt_wall
            steps += BLOCK
            touching = int(np.count_nonzero(st.contact_force > 0.0))
            if touching:
                t_touch += dt_wall
                steps_touch += BLOCK
                contacts += touching
        tag = "on" if contact else "off"
        out[f"fight_steps_per_s_contact_{tag}"] = round(steps / t_adv)
        if contact:
            out["fight_steps_per_s_while_touching"] = (
                round(steps_touch / t_touch) if t_touch > 0 else None
            )
            out["fight_share_of_blocks_touching"] = round(steps_touch / steps, 3)
            out["fight_lines_touching_per_block_touching"] = (
                round(contacts / (steps_touch / BLOCK), 2) if steps_touch else 0.0
            )
            out["fight_lines_cut"] = int(np.count_nonzero(st.cut_seg >= 0))
    out["fight_contact_on_over_off"] = round(
        out["fight_steps_per_s_contact_on"] / out["fight_steps_per_s_contact_off"], 3
    )
    return out


SERVER = (
    f"""
import sys
from app.server import App
from app.world import Settings
app = App(Settings(gust_intensity=0.15, line_length={LINE}), port=int(sys.argv[1]), fps=30.0)
for _ in range({KITES} - 1):
    app.world.add_kite("rectangular", line_length={LINE}, line_material="cotton")
app.start()
"""
    + serving.RATE_LOOP
)


def server(seconds: float) -> dict:
    """Server CPU and real-time factor with 8 clients on an 8-kite sky."""

    async def clients(url: str) -> list[probe.ProbeStats]:
        return list(
            await asyncio.gather(*(probe.watch(url, seconds, warmup=2.0) for _ in range(KITES)))
        )

    with serving.server(SERVER) as (proc, url):
        assert proc.stdin is not None and proc.stdout is not None
        ps = psutil.Process(proc.pid)
        proc.stdin.write("RATE\n")
        proc.stdin.flush()
        proc.stdout.readline()
        ps.cpu_percent(None)
        stats = asyncio.run(clients(url))
        cpu = ps.cpu_percent(None)
        proc.stdin.write("RATE\n")
        proc.stdin.flush()
        rate = float(proc.stdout.readline().split()[1])
    return {
        "fight_server_8_kites_8_clients_cpu_percent_of_one_core": round(cpu, 1),
        "fight_server_8_kites_8_clients_real_time_factor": round(rate, 3),
        "fight_server_8_kites_8_clients_delivered_fps_mean": round(
            sum(s.fps for s in stats) / len(stats), 1
        ),
    }


def run(quick: bool = False) -> dict:
    out = physics(10.0 if quick else SECONDS)
    out.update(server(5.0 if quick else 12.0))
    return out


if __name__ == "__main__":
    import json

    print(json.dumps(run(quick="--quick" in sys.argv), indent=1))
