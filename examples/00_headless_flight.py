"""00 — fly the rectangular kite headless for 20 s and print where it settles.

Shows the physics core on its own: load a preset, build the sky, fly a scripted flight in a
uniform 5 m/s wind, and read the summary (no browser, no threads, no clock).
Run: ``python examples/00_headless_flight.py [--seconds S]``.
"""

from __future__ import annotations

import argparse

from physics import flight, shapes, sim, wind


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="flight duration, s")
    args = ap.parse_args()
    params = sim.SimParams(kites=(shapes.load("rectangular"),))
    result = flight.fly(
        params, wind.AnalyticWind(speed=5.0), flight.FlightPlan(seconds=args.seconds)
    )
    s = result.summary
    print(
        f"after {s['seconds']:.0f} s: altitude {s['altitude_m_final']:.1f} m, "
        f"elevation {s['elevation_deg_mean']:.1f}°, tension {s['tension_N_mean']:.2f} N, "
        f"angle of attack {s['alpha_deg_mean']:.1f}°"
    )


if __name__ == "__main__":
    main()
