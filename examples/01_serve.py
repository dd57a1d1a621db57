"""01 — serve the kite to web browsers and watch it fly from a script.

Shows the browser app (takoage serve) driven from Python: start the server, print its address and
host code, change the wind half-way through as a teacher would from the panel, and print the
kite's altitude and line tension once a second. Open the printed URL to see it; drag the orange
hand to steer. Run: ``python examples/01_serve.py [--port 8080] [--seconds-limit S]``
(0 = until Ctrl-C).
"""

from __future__ import annotations

import argparse
import time

from app.server import App
from app.world import Settings


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--port", type=int, default=8080, help="port (0 = any free port)")
    ap.add_argument(
        "--seconds-limit",
        type=float,
        default=20.0,
        help="stop after this many seconds (0 = until Ctrl-C)",
    )
    args = ap.parse_args()
    app = App(Settings(kite="yakko", wind_speed=5.0), host="127.0.0.1", port=args.port).start()
    print(f"open {app.url}   host code {app.classroom.host_code}", flush=True)
    t0 = time.monotonic()
    gust_done = False
    try:
        while args.seconds_limit <= 0 or time.monotonic() - t0 < args.seconds_limit:
            time.sleep(1.0)
            s = app.world.snapshot()
            print(
                f"t = {s.t:5.1f} s  altitude {s.kite_pos[2]:5.1f} m  tension {s.tension:5.2f} N"
                f"  wind {s.settings.wind_speed:.1f} m/s",
                flush=True,
            )
            if not gust_done and time.monotonic() - t0 > 0.5 * max(args.seconds_limit, 10.0):
                app.world.configure(wind_speed=8.0)  # what the wind slider does
                gust_done = True
    except KeyboardInterrupt:
        pass
    finally:
        app.stop()


if __name__ == "__main__":
    main()
