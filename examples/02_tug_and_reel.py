"""02 — a player's hand: tug the line at low wind, then let line out, step by step.

Shows the input side of the physics: each block of steps receives a hand position and a reel rate
(from a mouse, a gamepad or a haptic device alike) and returns the force the hand feels,
βF·F_spring. Run: ``python examples/02_tug_and_reel.py [--seconds S]``.
"""

from __future__ import annotations

import argparse

import numpy as np

from physics import shapes, sim, wind


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--seconds", type=float, default=30.0, help="total time, s")
    args = ap.parse_args()
    params = sim.SimParams(kites=(shapes.load("diamond"),))
    state = sim.initial_state(params)
    air = wind.AnalyticWind(speed=3.0)
    dt, block = 1e-3, 20  # 20 ms blocks, as a 50 Hz input device would send
    hand = state.hand.copy()
    for i in range(int(args.seconds / (dt * block))):
        t = state.time
        reel = 0.5 if t > 0.7 * args.seconds else 0.0  # let line out at the end
        if 0.4 * args.seconds < t < 0.4 * args.seconds + 2.0:
            hand[0, 0] -= 1.0 * dt * block  # walk back upwind at 1 m/s: a tug
        inputs = sim.Inputs(hand.copy(), np.array([reel]), np.array([0.5]))
        sim.advance(params, state, inputs, dt, air, block)
        if i % 100 == 0:
            felt = np.linalg.norm(sim.feedback(state, inputs)[0])
            print(
                f"t={state.time:5.1f} s  altitude {state.kite_pos[0, 2]:5.1f} m  "
                f"line {state.line_length[0]:5.1f} m  felt {felt:4.2f} N"
            )


if __name__ == "__main__":
    main()
