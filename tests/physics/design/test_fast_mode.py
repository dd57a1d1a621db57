"""The evaluation's fast mode (``Conditions(fast=True)``: a 10-segment line, coarse tails, the
largest stable step) against the full model, on every preset.

The full model's figures take minutes to fly for all presets, so they are recorded
(``golden/fast_mode.json``, the default conditions of ``takoage evaluate``) and each test flies
only the fast model against them; a short full-model flight per preset, recorded beside them,
proves the records are of today's physics (a change of the full model's results fails there
first: re-record with ``TAKOAGE_GOLDEN_RECORD=1 python -m pytest
tests/physics/design/test_fast_mode.py``, the reason in the commit).

Tolerances (docs/design.md, "Fast mode"): what the coarse line and the larger step may move
without changing what a kite maker reads from a figure. Measured on the presets (recorded
figures): elevation within 0.8°, mean pull 1.5 %, α 0.4°, roll RMS 0.05°, gust recovery 0.25 s,
the wind range's edges 0.3 m/s; each tolerance is about twice the largest difference seen.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from pathlib import Path

import pytest

from physics import shapes, sim, wind
from physics.design import evaluate as ev
from physics.wind import gusts

RECORDS = Path(__file__).parent / "golden" / "fast_mode.json"
PRESETS = shapes.preset_names()
#: figure: (absolute, relative) tolerance of fast against full.
TOLERANCE = {
    "elevation_deg": (1.5, 0.0),
    "tension_mean_N": (0.0, 0.03),
    "alpha_deg": (0.75, 0.0),
    "roll_rms_deg": (0.3, 0.0),
    "gust_recovery_s": (0.75, 0.0),
}
WIND_EDGE_M_S = 0.6  # the envelope's bisection resolves 0.1 m/s; the coarse line moves an edge
GUARD = ev.Conditions(seconds=6.0, seeds=1, envelope=False)
"""The short full-model flight whose figures prove the records current."""


def _figures(e: ev.Evaluation) -> dict:
    return {
        "status": e.status,
        "metrics": {k: e.metrics[k].mean for k in TOLERANCE},
        "min_wind_m_s": e.min_wind_m_s,
        "max_wind_m_s": e.max_wind_m_s,
        "top_limit": e.top_limit,
        "simulated_s": e.simulated_s,
    }


def _guard(name: str) -> dict[str, float]:
    e = ev.evaluate(shapes.load(name), GUARD)
    return {k: e.metrics[k].mean for k in TOLERANCE}


@pytest.fixture(scope="module")
def records() -> dict:
    if os.environ.get("TAKOAGE_GOLDEN_RECORD"):
        out = {
            name: {"full": _figures(ev.evaluate(shapes.load(name))), "guard": _guard(name)}
            for name in PRESETS
        }
        RECORDS.write_text(json.dumps(out, indent=1, sort_keys=True) + "\n")
    return json.loads(RECORDS.read_text())


def test_every_preset_is_recorded(records) -> None:
    assert sorted(records) == sorted(PRESETS)


@pytest.mark.parametrize("name", PRESETS)
def test_the_records_are_of_todays_full_model(name, records) -> None:
    got = _guard(name)
    for k, v in records[name]["guard"].items():
        assert got[k] == pytest.approx(v, rel=1e-6, abs=1e-9), (k, "re-record: see the docstring")


@pytest.mark.parametrize("name", PRESETS)
def test_the_fast_model_agrees_with_the_full_one(name, records) -> None:
    full = records[name]["full"]
    fast = ev.evaluate(shapes.load(name), ev.Conditions(fast=True))
    assert fast.status == full["status"]
    for k, (atol, rtol) in TOLERANCE.items():
        a, b = fast.metrics[k].mean, full["metrics"][k]
        assert math.isfinite(a) == math.isfinite(b), k
        if math.isfinite(b):
            assert a == pytest.approx(b, abs=atol, rel=rtol), (k, a, b)
    for edge in ("min_wind_m_s", "max_wind_m_s"):
        assert abs(getattr(fast, edge) - full[edge]) <= WIND_EDGE_M_S, edge
    assert fast.top_limit == full["top_limit"]


def test_the_fast_model_is_coarse_where_it_says() -> None:
    cond = ev.Conditions(fast=True)
    assert cond.line.length / cond.line.segment_length == pytest.approx(ev.FAST_LINE_SEGMENTS)
    for length, n in ((5.0, 10), (100.0, 10), (200.0, 20)):  # segments of 10 m at most
        line = ev.Conditions(fast=True, line_length=length).line
        assert line.segments_for(length) == n
    kite = cond.kite(shapes.load("rectangular"))
    for t in kite.tails:
        assert t.segments == max(2, math.ceil(t.length / ev.FAST_TAIL_SEGMENT_M))
    full = shapes.load("rectangular")
    assert ev.Conditions().kite(full) is full
    assert ev.Conditions().line.segment_length == sim.LineParams().segment_length


@pytest.mark.parametrize("speed", [0.0, 3.0, 8.0, 15.0])
def test_its_step_divides_the_log_and_keeps_within_the_bound_of_its_wind(speed) -> None:
    cond = ev.Conditions(fast=True, gust_intensity=0.2)
    for name in PRESETS:
        params = sim.SimParams(kites=(cond.kite(shapes.load(name)),), line=cond.line)
        w = (
            gusts.GustyWind(wind.AnalyticWind(speed), intensity=0.2, seed=1)
            if speed
            else (wind.AnalyticWind(speed))
        )
        dt = cond.step(params, w)
        assert dt is not None and dt <= ev.FAST_DT_MAX_S
        rows = 0.01 / dt
        assert rows == pytest.approx(round(rows), abs=1e-9)
        assert dt <= sim.dt_bound(params, min(wind.top_speed(w.field()), 15.0)).dt
    assert ev.Conditions().step(params, w) is None  # the full model: physics.flight's default


def test_fast_is_a_yes_or_no() -> None:
    with pytest.raises(ValueError, match="fast must be true or false"):
        ev.Conditions(fast="yes")  # type: ignore[arg-type]


def test_a_sweep_file_may_ask_for_the_fast_model() -> None:
    from physics.design import sweep

    doc = {"base": "rectangular", "evaluate": {"fast": True, "seeds": 1}}
    doc["parameter"] = [{"path": "wind", "values": [4.0, 6.0]}]
    assert sweep.from_dict(doc).conditions["fast"] is True
    doc["evaluate"] = {"fast": "yes"}
    with pytest.raises(sweep.SweepFileError, match=r"evaluate\.fast"):
        sweep.from_dict(doc)


@pytest.mark.parametrize(
    ("name", "kw"),
    [
        ("rectangular", {"wind_speed": 15.0}),  # the spar breaks in both
        ("rectangular", {"wind_speed": 12.0, "gust_intensity": 1.0}),  # the line parts in both
        ("hata", {"line_length": 200.0}),  # it sinks on the long line in both
        ("rectangular", {"line_length": 5.0}),
    ],
)
def test_at_the_edges_the_fast_model_ends_each_flight_as_the_full_one(name, kw) -> None:
    cond = ev.Conditions(seconds=9.0, seeds=1, envelope=False, **kw)
    full = ev.evaluate(shapes.load(name), cond)
    fast = ev.evaluate(shapes.load(name), dataclasses.replace(cond, fast=True))
    assert [f.status for f in fast.flights] == [f.status for f in full.flights]
    assert fast.status.split(":")[0] == full.status.split(":")[0]
    a, b = fast.metrics["elevation_deg"].mean, full.metrics["elevation_deg"].mean
    assert a == pytest.approx(b, abs=TOLERANCE["elevation_deg"][0])
