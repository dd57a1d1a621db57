"""The fluid stays a bounded, divergence-free flow whatever step pattern its caller uses.

The app hands the fluid irregular steps: 8 ms blocks, bigger ones when a caller batches, clock
jumps when the sky is reset or the caller seeks, and winds built with short spin-ups when a
setting changes mid-build. Issue 8: at the play settings (16³, MacCormack, 10 ms) the flow over
the hill ran away after about 110 s (slope 150 s, ridge 180 s): the first column of cells kept
whatever cross-flow the projection left there (its back-traces copied it instead of seeing the
inflow's v = w = 0), MacCormack's low dissipation let it grow (0.3 → 8.5 m/s in 100 s, then
×6 every 10 s), and its clamped limiter added energy at every clipped extreme. Each run here is
10 s of simulated time, seconds of wall time.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from physics.wind import fluid

U = 5.0  # m/s at 10 m, the app's default


def _irregular_run(fw: fluid.FluidWind, seconds: float, seed: int) -> dict[str, float]:
    """Advance ``fw`` by ``seconds`` s of its caller's time in random spans (2-50 ms), with
    clock jumps forward (0.3-3 s: a seek) and back to 0 (a reset); the worst of each figure."""
    rng = np.random.default_rng(seed)
    g, s = fw.grid, fw.state
    h = min(g.domain.spacing)
    worst = {"speed": 0.0, "inflow_cross": 0.0, "divergence": 0.0}
    t, done = 0.0, 0.0
    while done < seconds:
        span = float(rng.uniform(0.002, 0.05))
        r = rng.random()
        if r < 0.01:
            t += float(rng.uniform(0.3, 3.0))
        elif r < 0.012:
            t = 0.0
        fw.advance(t, span)
        t += span
        done += span
        worst["speed"] = max(worst["speed"], *(float(np.abs(q).max()) for q in (s.u, s.v, s.w)))
        # The first column of cells, half a cell downstream of the inflow face.
        cross = max(float(np.abs(s.v[0]).max()), float(np.abs(s.w[0]).max()))
        worst["inflow_cross"] = max(worst["inflow_cross"], cross)
        worst["divergence"] = max(worst["divergence"], s.residual * h / U)
    return worst


@pytest.mark.parametrize(
    ("terrain", "spin_up_s", "seed"),
    [
        ("flat", None, 0),
        ("slope", None, 1),
        ("hill", None, 2),
        ("ridge", None, 3),
        ("hill", 1.0, 4),
    ],
)
def test_play_fluid_stays_bounded_under_irregular_steps(terrain, spin_up_s, seed):
    # spin_up_s=1: a wind handed over barely spun up, still in its start-up transient.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fw = fluid.make_wind(
            terrain, grid=16, params=fluid.play_params(16), speed=U, spin_up_s=spin_up_s
        )
        top_in = float(np.abs(fw.grid.u_in).max())  # the inflow's fastest, at the lid
        worst = _irregular_run(fw, 10.0, seed)
    s = fw.state
    # No terrain here speeds the flow up by more than ~1.2x at this resolution (measured over 60
    # s: slope 1.18, ridge 1.17, hill 1.02, flat 1.00); 1.5x leaves room for the eddies.
    assert worst["speed"] <= 1.5 * top_in
    # The inflow brings no cross-flow and the terrain starts 15 m downstream: the first column's
    # v, w stay small (measured <= 0.016 U over 60 s; the old code reached 0.09-0.25 U in 10 s).
    assert worst["inflow_cross"] <= 0.05 * U
    # Play mode's own projection tolerance (tol = 1e-3) after every step.
    assert worst["divergence"] <= 1.1 * fw.params.tol
    # The safety nets were not needed: no substeps at 10 ms, no reset, nothing to tell.
    assert s.runaways == 0 and s.split_steps == 0 and s.cfl_peak <= fw.params.cfl_max
    assert fw.notices() == []


def test_fine_grid_in_strong_wind_substeps_and_tells_once():
    # 64³ steps the fluid every 50 ms: at 15 m/s (the app's top speed, 18 m/s at the lid) a step
    # spans 1.7 cells; the old code warned on every step, hundreds of times a minute.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fw = fluid.make_wind(
            "hill", grid=64, params=fluid.play_params(64), speed=15.0, spin_up_s=0.1
        )
        t = 0.0
        for _ in range(4):
            fw.advance(t, 0.05)
            t += 0.05
    s = fw.state
    assert s.split_steps > 0 and s.substeps_max >= 2 and s.cfl_peak <= fw.params.cfl_max + 1e-9
    news = fw.notices()
    assert len(news) == 1 and "substeps" in news[0]
    assert fw.notices() == []
    assert s.runaways == 0 and s.residual * min(fw.grid.domain.spacing) / 15.0 <= 1.1e-3
