"""One limits table (physics.limits), read by every layer: the table's own rules, its checks,
and the command line, the world and the browser's sliders agreeing with it.

The table's rules need no app; they sit here, beside the layers that read it, while
``tests/physics/`` is being rearranged with ``physics/sim/`` (issue 18)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from app import cli, world
from app.server import App
from physics import limits
from tests.app.conftest import connect_browsers, wait_for

UNITS = {"m/s", "m", "s", "deg", "cells", "1"}


# ----------------------------------------------------------------------------- the table


def test_every_limit_has_a_range_a_unit_and_words() -> None:
    names = [lim.name for lim in limits.LIMITS]
    assert len(names) == len(set(names)), "a limit is declared twice"
    for lim in limits.LIMITS:
        assert math.isfinite(lim.low) and math.isfinite(lim.high), lim
        assert lim.low < lim.high, lim
        assert lim.unit in UNITS, lim
        assert lim.words and lim.words == lim.words.strip(), lim
        assert all(lim.low <= c <= lim.high for c in lim.choices), lim
        assert limits.get(lim.name) is lim


def test_the_table_holds_the_numbers_every_layer_stated_before() -> None:
    # Moving them here changes no result (physics.sim.WIND_SPEED_MAX, REEL_RATE_LIMIT and
    # LineParams' min_length/max_length are these numbers; physics/sim.py reads them next).
    assert limits.get("wind_speed").range == (0.0, 15.0)
    assert limits.get("reel_rate").range == (-10.0, 10.0)
    assert limits.get("line_length").range == (5.0, 200.0)
    assert limits.get("fluid_grid").choices == (16, 32, 64)


def test_physics_limits_is_a_leaf() -> None:
    import ast
    from pathlib import Path

    tree = ast.parse(Path(limits.__file__).read_text(encoding="utf-8"))
    imported = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    imported |= {n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert imported <= {"__future__", "math", "numbers", "dataclasses"}, imported


def test_a_refusal_names_the_value_its_unit_and_the_range() -> None:
    with pytest.raises(ValueError, match=r"wind speed must be within 0\.\.15 m/s, got 30 m/s"):
        limits.check("wind_speed", 30.0)
    with pytest.raises(ValueError, match="fluid grid must be 16, 32 or 64 cells, got 20 cells"):
        limits.check("fluid_grid", 20)
    with pytest.raises(ValueError, match=r"gust intensity must be a number within 0\.\.1"):
        limits.check("gust_intensity", "0.5")  # text is not a number: the parser's job
    with pytest.raises(ValueError, match="wind speed must be a number"):
        limits.check("wind_speed", True)
    with pytest.raises(KeyError, match=r"no limit 'wind'.*wind_speed"):
        limits.get("wind")
    assert limits.check("fluid_grid", 32) == 32.0


@given(
    name=st.sampled_from([lim.name for lim in limits.LIMITS if not lim.choices]),
    v=st.floats(allow_nan=True, allow_infinity=True),
)
def test_check_takes_exactly_the_range_and_clamp_lands_in_it(name: str, v: float) -> None:
    lim = limits.get(name)
    inside = math.isfinite(v) and lim.low <= v <= lim.high
    if inside:
        assert limits.check(name, v) == v
    else:
        with pytest.raises(ValueError, match=lim.words):
            limits.check(name, v)
    if math.isfinite(v):
        c = limits.clamp(name, v)
        assert lim.low <= c <= lim.high and limits.clamp(name, c) == c
        assert (c == v) == inside
    else:
        with pytest.raises(ValueError, match="finite"):
            limits.clamp(name, v)


# ----------------------------------------------------------------------------- the layers


def _refused(argv: list[str]) -> bool:
    try:
        cli.build_parser().parse_args(argv)
    except SystemExit as e:
        assert e.code == 2
        return True
    return False


# (sub-command and its required arguments, flag, limit): every flag that reads the table.
FLAGS = [
    (["fly"], "--wind", "wind_speed"),
    (["fly"], "--wind-dir", "wind_dir_deg"),
    (["fly"], "--gust-intensity", "gust_intensity"),
    (["fly"], "--line-length", "line_length"),
    (["fly"], "--pull-speed", "pull_speed"),
    (["fly"], "--beta-f", "beta_f"),
    (["fly"], "--seconds", "seconds"),
    (["fly"], "--dt", "dt"),
    (["fly"], "--z0", "roughness"),
    (["aero"], "--alpha", "angle_of_attack"),
    (["aero"], "--aspect-ratio", "aspect_ratio"),
    (["wind"], "--wind", "wind_speed"),
    (["wind"], "--line-length", "line_length"),
    (["trim", "rectangular"], "--wind", "wind_speed"),
    (["trim", "rectangular"], "--line-length", "line_length"),
    (["evaluate", "rectangular"], "--wind", "wind_speed"),
    (["evaluate", "rectangular"], "--gust-intensity", "gust_intensity"),
    (["evaluate", "rectangular"], "--line-length", "line_length"),
    (["fly"], "--line-diameter", "line_diameter"),
    (["trim", "rectangular"], "--line-diameter", "line_diameter"),
    (["evaluate", "rectangular"], "--line-diameter", "line_diameter"),
]


@pytest.mark.parametrize(("head", "flag", "name"), FLAGS)
def test_each_flag_takes_its_limits_ends_and_refuses_beyond(head, flag, name, capsys) -> None:
    lim = limits.get(name)
    for v in (lim.low, lim.high):
        assert not _refused([*head, flag, repr(v)]), (flag, v)
    step = max(abs(lim.high - lim.low) * 1e-3, 1e-9)
    for v in (lim.low - step, lim.high + step):
        assert _refused([*head, flag, repr(v)]), (flag, v)
        assert lim.span() in capsys.readouterr().err


def test_every_grid_flag_offers_the_tables_sizes(capsys) -> None:
    for head in (["fly"], ["wind"]):
        for g in limits.get("fluid_grid").choices:
            assert not _refused([*head, "--grid", str(g)])
        assert _refused([*head, "--grid", "20"])
        assert "choose from 16, 32, 64" in capsys.readouterr().err


def test_the_world_clamps_to_the_table() -> None:
    # app/world/settings.py still states its ranges itself (it is being changed by the move of
    # issue 18); until it reads physics.limits, they must be the table's.
    assert world.WIND_SPEED_RANGE == limits.get("wind_speed").range
    assert world.GUST_RANGE == limits.get("gust_intensity").range
    assert world.BETA_F_RANGE == limits.get("beta_f").range
    assert world.LINE_LENGTH_RANGE == limits.get("line_length").range
    assert world.SPEED_RANGE == limits.get("sim_speed").range
    assert world.HAND_Z_RANGE == limits.get("hand_height").range
    assert world.REEL_RATE_MAX <= limits.get("reel_rate").high  # the app reels slower


@pytest.mark.timeout(120)
def test_the_browsers_sliders_span_the_tables_ranges() -> None:
    app = App(port=0).start()
    try:
        (cid,) = connect_browsers(app)
        h = app.panel._views[cid].h
        for key, name in (
            ("wind_speed", "wind_speed"),
            ("gust_intensity", "gust_intensity"),
            ("line_length", "line_length"),
            ("new_length", "line_length"),
            ("beta_f", "beta_f"),
            ("speed", "sim_speed"),
            ("hand_height", "hand_height"),
        ):
            assert (h[key].min, h[key].max) == limits.get(name).range, key
        # A world set to the top shows the slider at its top (not beyond, not short of it).
        app.world.configure(wind_speed=1e9)
        top = limits.get("wind_speed").high
        assert wait_for(lambda: h["wind_speed"].value == top == h["wind_speed"].max)
    finally:
        app.stop()
