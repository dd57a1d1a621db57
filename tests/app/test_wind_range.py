"""The kite offered for the sky's wind (app.wind_range): the Kites folder's *New kite* type, which a
pupil launches as their first kite, flies in 2, 5 and 9 m/s without breaking its spar; above every
preset's range (13 m/s) it is the kite that copes best and still stays up."""

from __future__ import annotations

import pytest

from app import wind_range
from app.server import App
from app.world import Settings, World
from physics import shapes
from tests.app.conftest import browser_sets, connect_browsers, wait_for

pytestmark = pytest.mark.timeout(180)


def test_every_preset_has_a_range_and_the_offer_sits_inside_one() -> None:
    assert set(wind_range.RANGES) == set(shapes.preset_names())
    for u in (2.0, 3.0, 5.0, 7.0, 9.0):
        lo, hi = wind_range.RANGES[wind_range.suited(u)]
        assert lo <= u <= hi, u
    # Outside every range: the one whose range comes nearest (the widest top here).
    top = max(wind_range.RANGES, key=lambda p: wind_range.RANGES[p][1])
    assert wind_range.suited(13.0) == top
    assert wind_range.suited(5.0, ["edo", "yakko"]) == "yakko"
    with pytest.raises(ValueError, match="finite"):
        wind_range.suited(float("nan"))


@pytest.mark.parametrize("wind", [2.0, 5.0, 9.0, 13.0])
def test_the_offered_kite_flies_in_that_wind(wind: float) -> None:
    # As a pupil launches it: a second kite, 10 m across the wind, into the sky's steady wind.
    world = World(Settings(wind_speed=wind))
    index = world.add_kite(wind_range.suited(wind), line_length=30.0, owner=1)
    world.run_blocks(round(10.0 / world.block_span()))  # 10 s
    view = world.snapshot().kites[index]
    assert not view.crashed and not view.cut and view.pos[2] > 10.0, (view.flight, view.pos)
    if wind <= 9.0:
        assert not view.spar_broken and view.flight == "flying", view.flight
    else:  # no preset flies 13 m/s unbroken; this one stays up (overpowered, as it says)
        assert view.flight == "overpowered"


def test_the_new_kite_offer_follows_the_wind_until_the_browser_picks(app: App) -> None:
    host, pupil = connect_browsers(app, 2)
    pp = app.panel._views[pupil]
    name = pp.t.name
    assert pp.h["new_preset"].value == name("kites", wind_range.suited(5.0))
    browser_sets(app, host, "wind_speed", 9.0)
    assert wait_for(lambda: pp.h["new_preset"].value == name("kites", wind_range.suited(9.0)))
    browser_sets(app, pupil, "new_preset", name("kites", "diamond"))
    browser_sets(app, host, "wind_speed", 2.0)
    assert wait_for(lambda: app.world.settings.wind_speed == 2.0)
    pp.sync(force=True)
    assert pp.h["new_preset"].value == name("kites", "diamond")  # the pupil's own pick stays
