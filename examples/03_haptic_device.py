"""03 — fly a kite with a (simulated) haptic device and read the force it renders.

Shows the device daemon's side of the product: a server's world with its device endpoint, and a
sim device (a Touch's limits, a virtual hand holding it) paired over loopback UDP; the device
sweeps the hand across the wind and renders βF·F_spring within its limits (the child-safe cap,
its stiffness limit). The same daemon runs a real Touch (``--backend omni``) or a gamepad.
Run: ``python examples/03_haptic_device.py [--seconds S]`` (see docs/haptics.md).
"""

from __future__ import annotations

import argparse
import threading
import time

import numpy as np

from app.device.backends.sim import SimDevice
from app.device.daemon import Daemon
from app.device.hub import DeviceHub
from app.world import Settings, World


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="how long to fly, s")
    args = ap.parse_args()
    world = World(Settings(wind_speed=6.0, beta_f=0.5))
    world.run_blocks(1)  # compile (or load the cache) first
    hub = DeviceHub(world, port=0)  # takoage serve listens on 8765; any free port here
    world.start()
    hub.start()
    daemon = Daemon(SimDevice("sweep"), server=("127.0.0.1", hub.port), log=print)
    thread = threading.Thread(target=daemon.run, args=(args.seconds,), daemon=True)
    thread.start()
    try:
        end = time.monotonic() + args.seconds
        while time.monotonic() < end:
            time.sleep(1.0)
            kite = world.snapshot().kites[0]
            for d in hub.devices():
                print(
                    f"hand y {kite.hand[1]:+5.2f} m  kite y {kite.pos[1]:+5.2f} m  "
                    f"line pull {np.linalg.norm(kite.hand_force):4.1f} N  device renders "
                    f"{d.force_n:4.2f} N  limits: {', '.join(d.limits) or 'none'}"
                )
        thread.join()
    finally:
        daemon.stop()
        hub.stop()
        world.stop()
    s = daemon.stats()
    print(
        f"servo {s['servo_hz']:.0f} Hz, round trip p50 {s['rtt_ms_p50']:.1f} ms, "
        f"{s['cmds']} commands, packets dropped: {s['dropped'] or 'none'}"
    )


if __name__ == "__main__":
    main()
