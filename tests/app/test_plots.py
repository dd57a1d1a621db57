"""The Plots folder (app.gui.plots): each browser plots the kite its read-out shows, over the last
30 s on a fixed time axis that a crash, a relaunch or a Reset does not collapse, and its title
says which kite."""

from __future__ import annotations

import numpy as np
import pytest

from app.gui import plots
from app.record.history import KiteHistory
from app.server import App
from app.world import Settings, World
from tests.app.conftest import connect_browsers, wait_for

pytestmark = pytest.mark.timeout(120)


def _fly(world: World, recorder: KiteHistory, seconds: float) -> dict[float, object]:
    """Run ``world`` headless for ``seconds`` s, feeding ``recorder`` every block; the snapshots
    fed, by their recording-clock time."""
    fed: dict[float, object] = {}
    for _ in range(round(seconds / world.block_span())):
        world.run_blocks(1)
        snap = world.snapshot()
        recorder.add(snap)
        fed[round(recorder.clock, 6)] = snap
    return fed


def test_each_kite_has_its_own_curve_on_a_fixed_window_through_a_reset() -> None:
    world = World(Settings())
    world.add_kite("yakko", line_length=15.0)
    recorder = KiteHistory()
    fed = _fly(world, recorder, 3.0)
    ids = [k.id for k in world.snapshot().kites]
    (t0, _, alt0), (t1, ten1, alt1) = (plots.series(recorder, i) for i in ids)
    for t in (t0, t1):
        assert t[-1] <= 0.0 and t[0] >= -plots.SECONDS and np.all(np.diff(t) > 0)
    # Each curve is its own kite's: its last sample is that kite's height and pull then.
    last = fed[round(recorder.clock + float(t1[-1]), 6)]
    assert alt1[-1] == pytest.approx(last.kites[1].pos[2])  # type: ignore[attr-defined]
    assert ten1[-1] == pytest.approx(last.kites[1].tension)  # type: ignore[attr-defined]
    assert abs(alt1[-1] - alt0[-1]) > 1.0  # a 15 m line flies lower than kite 0's 30 m
    world.reset()  # the sky's clock restarts at 0 …
    _fly(world, recorder, 1.0)
    assert world.snapshot().t < 1.5
    t, _, alt = plots.series(recorder, ids[0])
    # … but the plot keeps the flight before it, on the same window (not one dot on 0–1 s).
    assert t[0] < -3.0 and t[-1] <= 0.0 and np.all(np.diff(t) > 0)
    assert len(t) > 30 and np.isfinite(alt).all()


def test_a_kite_without_samples_still_gets_the_whole_window() -> None:
    t, tension, alt = plots.series(KiteHistory(), kite_id=7)
    assert t.tolist() == [-plots.SECONDS, 0.0]
    assert np.isnan(tension).all() and np.isnan(alt).all()


def test_a_pupils_plots_show_the_pupils_kite(app: App) -> None:
    host, pupil = connect_browsers(app, 2)
    index = app.panel.add(pupil, "yakko", 15.0)
    hp, pp = app.panel._views[host], app.panel._views[pupil]
    pupil_id = app.world.snapshot().kites[index].id

    def last_height(panel: object) -> float:
        _, alt = panel.h["plot_alt"].data  # type: ignore[attr-defined]
        return float(np.asarray(alt)[-1])

    def shows(panel: object, kite_id: int) -> bool:
        want = plots.series(app.panel.history, kite_id)[2]
        return len(want) > 5 and last_height(panel) == pytest.approx(want[-1], abs=0.5)

    assert wait_for(lambda: shows(pp, pupil_id), 20.0)
    assert wait_for(lambda: shows(hp, app.world.snapshot().kites[0].id), 10.0)
    assert pp.folders["plots"].label == f"Plots (kite {index}, last 30 s)"
    assert hp.folders["plots"].label == "Plots (kite 0, last 30 s)"
    scales = pp.h["plot_alt"].scales
    assert scales["x"] == {"time": False, "auto": False, "range": (-30.0, 0.0)}
