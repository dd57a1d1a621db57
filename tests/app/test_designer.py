"""The kite designer (app.gui.designer) in a live app, driven as a headless browser would: edits
update the validation line and the strips, a bad edit names its field and flies nothing, a test
flight flies the draft (and its painting follows the outline), files go out and come back."""

from __future__ import annotations

import random
import tomllib
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from app.gui import designer
from app.server import App
from physics import shapes
from tests.app.conftest import browser_sets, connect_browsers, wait_for

pytestmark = pytest.mark.timeout(90)


class Upload:
    def __init__(self, name: str, content: bytes) -> None:
        self.name, self.content = name, content


def _browser(app: App) -> tuple[int, Any, list[str]]:
    """One connected browser: its id, its panel and the notifications it is shown."""
    (cid,) = connect_browsers(app)
    panel = app.panel._views[cid]
    notes: list[str] = []
    panel.client.add_notification = lambda title, body, **kw: notes.append(f"{title}: {body}")
    return cid, panel, notes


def _start(app: App, cid: int, preset: str) -> None:
    browser_sets(app, cid, "designer_base", preset)
    browser_sets(app, cid, "designer_restart", None)


def _status(panel: Any) -> str:
    return str(panel.h["designer_status"].content)


def test_edits_update_the_strips_and_any_order_of_edits_is_survived(app: App) -> None:
    cid, panel, _ = _browser(app)
    _start(app, cid, "yakko")
    assert _status(panel).startswith("OK") and "3 pitch + 2 roll strips" in _status(panel)
    _start(app, cid, "diamond")
    assert "5 pitch + 5 roll strips" in _status(panel)
    assert "0.24 m² sail" in _status(panel)
    browser_sets(app, cid, "designer_rect", "rectangle 3")  # the cross band, x -0.3..0.3
    browser_sets(app, cid, "designer_x1", 0.4)
    assert _status(panel).startswith("OK") and "0.26 m² sail" in _status(panel)
    # the cross spar followed the sail's new box: it still spans it, on the sail
    spine, spar = panel.designer.doc["spar"]
    assert spar["p1"][0] == pytest.approx(0.4) and spar["p0"][0] == pytest.approx(-0.3)
    assert spine["p0"][0] == spine["p1"][0] == 0.0  # inside the sail: it stays
    browser_sets(app, cid, "designer_add_rect", None)
    assert "rectangle 4" in panel.h["designer_rect"].options
    assert _status(panel).startswith("OK")
    browser_sets(app, cid, "designer_remove_rect", None)
    assert tuple(panel.h["designer_rect"].options)[-1] == "rectangle 3"
    # Any edits in any order, bad ones among them: a line (OK or the error) and a drawing, always.
    rng = random.Random(3)
    keys = ["x0", "y0", "x1", "y1", "bridle_x", "bridle_y", "bridle_z", "tails", "tail_length"]
    keys += ["spar_width", "spar_e", "density"]
    for _ in range(40):
        key = rng.choice(keys)
        handle = panel.h[f"designer_{key}"]
        value = rng.uniform(float(handle.min), float(handle.max))
        browser_sets(app, cid, f"designer_{key}", round(value) if key == "tails" else value)
        if rng.random() < 0.2:
            which = rng.choice(("designer_add_rect", "designer_remove_rect"))
            browser_sets(app, cid, which, None)
        line = _status(panel)
        assert line.startswith(("OK: ", "**Not valid:** ")), line
        shape = panel.h["designer_drawing"].image.shape
        assert shape[1:] == (designer.DRAW_SIZE[0], 3) and shape[0] <= designer.DRAW_SIZE[1]


def test_a_bad_edit_names_its_field_and_flies_nothing(app: App) -> None:
    cid, panel, notes = _browser(app)
    flown = app.world.snapshot().kites[0]
    browser_sets(app, cid, "designer_x1", -0.5)  # the rectangular kite's x0 is -0.25
    assert "sail.rectangles[0]" in _status(panel) and "x1 > x0" in _status(panel)
    browser_sets(app, cid, "designer_x1", 0.25)
    browser_sets(app, cid, "designer_bridle_z", 0.0)
    assert "bridle.point z must be < 0" in _status(panel)
    browser_sets(app, cid, "designer_test_flight", None)
    assert notes and "bridle.point" in notes[-1]
    app.world.single_step()
    now = app.world.snapshot().kites[0]
    assert now.settings.kite == flown.settings.kite and now.kite.area == flown.kite.area


def test_a_test_flight_flies_the_draft_and_the_painting_follows(app: App) -> None:
    cid, panel, notes = _browser(app)
    assert wait_for(lambda: app.world.own_kite(cid) == 0)
    _start(app, cid, "diamond")
    browser_sets(app, cid, "designer_rect", "rectangle 3")
    browser_sets(app, cid, "designer_x1", 0.4)
    browser_sets(app, cid, "designer_name", "wide diamond")
    draft, _ = designer.validate(panel.designer.doc)
    assert draft is not None
    browser_sets(app, cid, "designer_test_flight", None)
    assert "Test flight" in notes[-1], notes
    assert wait_for(lambda: app.world.snapshot().kites[0].kite.name == "wide diamond")
    flown = app.world.snapshot().kites[0].kite
    assert flown.area == pytest.approx(draft.area) and flown.area != pytest.approx(0.24)
    np.testing.assert_allclose(flown.outline, draft.outline)
    # The sail's texture mask is made from the flown kite's outline (app.scene rebuilds the GLB).
    assert wait_for(lambda: app.scene.kite is flown, 5.0)


def test_a_bad_upload_is_refused_by_name_and_a_download_loads_back(app: App) -> None:
    cid, panel, notes = _browser(app)
    _start(app, cid, "yakko")
    before = designer.to_toml(panel.designer.doc)
    bad = before.replace("areal_density = 0.045", "areal_density = 45.0")
    browser_sets(app, cid, "designer_upload", Upload("heavy.toml", bad.encode()))
    assert "sail.areal_density" in notes[-1] and "heavy.toml" in notes[-1]
    assert "unchanged" in notes[-1] and "/tmp" not in notes[-1]
    browser_sets(app, cid, "designer_upload", Upload("junk.toml", b"\xff\xfe not toml"))
    assert "UTF-8" in notes[-1]
    assert designer.to_toml(panel.designer.doc) == before
    sent: list[tuple[str, bytes]] = []
    panel.client.send_file_download = lambda name, content, *a, **kw: sent.append((name, content))
    browser_sets(app, cid, "designer_download", None)
    ((name, content),) = sent
    assert name == "yakko.toml"
    doc = tomllib.loads(content.decode())
    assert doc == panel.designer.doc
    back, preset = shapes.from_dict(doc), shapes.load("yakko")
    assert back.area == preset.area and back.mass == preset.mass
    np.testing.assert_array_equal(back.pitch_strips, preset.pitch_strips)
    # The same file uploaded (as a maker would after editing it) becomes the draft.
    _start(app, cid, "diamond")
    browser_sets(app, cid, "designer_upload", Upload("mine.toml", content))
    assert "3 pitch + 2 roll strips" in _status(panel)


def test_evaluate_shows_the_figures_and_a_plot_without_blocking(app: App) -> None:
    cid, panel, notes = _browser(app)
    browser_sets(app, cid, "designer_evaluate", None)
    assert panel.h["designer_evaluate"].disabled
    browser_sets(app, cid, "designer_evaluate", None)  # one evaluation at a time
    assert "running" in notes[-1]
    assert wait_for(lambda: not panel.h["designer_evaluate"].disabled, 20.0)
    text = str(panel.h["designer_results"].content)
    assert "elevation angle" in text and "deg" in text and "**ok**" in text, text
    assert panel.h["designer_plot"].visible
    t, elev = panel.h["designer_plot"].data
    assert t[-1] == pytest.approx(designer.EVAL_SECONDS, abs=0.05) and 0.0 < elev[-1] < 90.0


def test_after_a_test_flight_kite_type_names_the_design_not_its_file(app: App) -> None:
    cid, panel, notes = _browser(app)
    assert wait_for(lambda: app.world.own_kite(cid) == 0)
    browser_sets(app, cid, "designer_name", "my kaku")
    browser_sets(app, cid, "designer_test_flight", None)
    assert wait_for(lambda: app.world.snapshot().kites[0].kite.name == "my kaku")
    panel.sync(force=True)
    assert panel.h["kite"].value == "design: my kaku"
    assert not any("/" in o or o.endswith(".toml") for o in panel.h["kite"].options)
    path = app.world.kite_settings(0).kite
    # Picking the label again maps back to the design's file (not an unknown kite "design: ...").
    browser_sets(app, cid, "kite", "design: my kaku")
    assert not any("Not applied" in n for n in notes), notes
    assert app.world.kite_settings(0).kite == path
    browser_sets(app, cid, "kite", "diamond")
    assert wait_for(lambda: app.world.kite_settings(0).kite == "diamond")


def test_fly_beside_flies_the_design_as_a_free_kite_next_to_yours(app: App) -> None:
    cid, panel, notes = _browser(app)
    assert wait_for(lambda: app.world.own_kite(cid) == 0)
    mine = app.world.kite_settings(0).kite
    browser_sets(app, cid, "designer_fly_as", panel.t("designer.fly.beside"))  # its shown label
    browser_sets(app, cid, "designer_name", "first")
    browser_sets(app, cid, "designer_test_flight", None)
    assert "beside yours" in notes[-1], notes
    kites = app.world.snapshot().kites
    assert len(kites) == 2 and kites[1].kite.name == "first" and kites[1].owner is None
    assert app.world.own_kite(cid) == 0 and app.world.kite_settings(0).kite == mine
    # Again: the same free kite flies the new draft (the sky does not fill up with drafts).
    browser_sets(app, cid, "designer_name", "second")
    browser_sets(app, cid, "designer_test_flight", None)
    assert wait_for(lambda: app.world.snapshot().kites[-1].kite.name == "second")
    assert app.world.n_kites == 2 and app.world.kite_settings(0).kite == mine


@given(st.text(), st.text(min_size=1))
def test_any_name_and_key_survive_the_toml_round_trip(name: str, key: str) -> None:
    # DEL (U+007F) among them: JSON leaves it raw, TOML forbids it raw (an uploaded file's escaped
    # name made every later test flight and download fail to parse).
    doc = {"name": name, "sail": {key: name, "n": [1, 2.5]}}
    assert tomllib.loads(designer.to_toml(doc)) == doc
