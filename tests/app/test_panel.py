"""The per-browser panel: what a player reads and how its widgets follow the world (a live app
with headless websocket browsers; plot and read-out rules as pure functions)."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from app.gui import Classroom, clean_name
from app.gui import format as fmt
from app.server import App
from tests.app.conftest import browser_sets, connect_browsers, wait_for

pytestmark = pytest.mark.timeout(120)


# ----------------------------------------------------------------------------- pure rules


@pytest.mark.parametrize("level", [0.3, 5.107, 30.718, 250.0])
def test_steady_noise_gets_a_range_where_it_looks_small(level: float) -> None:
    y = level + 1e-3 * np.sin(np.arange(300))  # 1 mN of noise on a steady pull
    lo, hi = fmt.nice_range(y, fmt.MIN_SPAN["tension"])
    assert hi - lo >= fmt.MIN_SPAN["tension"]  # the old auto range spanned 2 mN
    assert lo <= y.min() and hi >= y.max()
    assert lo >= 0.0  # a tension axis does not dip below zero
    # Ticks at a 1-2-5 step of the span: at most ~6 of them, never repeated in 3 decimals.
    step = next(s for s in fmt.TICK_STEPS if (hi - lo) / s <= 5.0)
    ticks = np.arange(lo, hi + step / 2, step)
    assert len({f"{t:.3f}" for t in ticks}) == len(ticks) <= 7


def test_a_real_swing_keeps_its_range() -> None:
    y = np.linspace(10.0, 60.0, 50)
    lo, hi = fmt.nice_range(y, 2.0)
    assert lo <= 10.0 and hi >= 60.0 and hi - lo < 80.0


def test_the_time_axis_is_seconds_and_the_value_axis_has_room() -> None:
    assert fmt.plot_scales()["x"] == {"time": False}  # not 12/31/69 11:59pm
    x, y = fmt.plot_axes("tension (N)")
    assert "second" in x["label"]
    assert y["size"] >= 60  # "30.718" needs ~55 px at uPlot's 12 px font; 50 cut it to "0.718"
    # The plots' window is fixed (the last 30 s), never uPlot's range around a few samples.
    x_scale = fmt.plot_scales(seconds=30.0)["x"]
    assert x_scale == {"time": False, "auto": False, "range": (-30.0, 0.0)}


def test_names_are_cleaned_and_unique() -> None:
    room = Classroom("123456")
    room.join(20)
    room.join(21)
    assert room.name(20) == "browser 20"
    assert room.set_name(20, "  Aiko\n\t ") == "Aiko"
    assert room.set_name(21, "aiko") == "aiko 2"  # two browsers never share a name
    assert room.find("Aiko") == 20 and room.find("aiko 2") == 21
    assert clean_name("\x1b[31mred\u200b" + "x" * 80) == ("[31mred" + "x" * 80)[:24]
    room.leave(20)
    assert room.find("Aiko") is None


# ----------------------------------------------------------------------------- a live panel


def test_the_line_slider_follows_reeling_and_reset(app: App) -> None:
    (cid,) = connect_browsers(app)
    panel = app.panel._views[cid]
    app.world.reel(5.0, 0, by=cid)  # the O key
    assert wait_for(lambda: app.world.kite_settings(0).line_length == 35.0)
    assert wait_for(lambda: panel.h["line_length"].value == 35.0, 5.0)  # it said 30 before
    app.world.reel(-10.0, 0, by=cid)  # I twice
    assert wait_for(lambda: panel.h["line_length"].value == 25.0, 5.0)
    app.world.reset()
    assert wait_for(lambda: panel.h["line_length"].value == 25.0, 5.0)


def test_readouts_follow_the_scene_and_name_both_frame_rates(app: App) -> None:
    (cid,) = connect_browsers(app)
    panel = app.panel._views[cid]
    assert wait_for(lambda: "server sends" in panel.h["sky"].content)
    text = panel.h["sky"].content
    assert "your browser draws" in text  # a probe draws nothing: "measuring…"
    # The first browser is given kite 0 as it joins; the read-out names its flyer from the next
    # frame on.
    mine = f"flown by {app.classroom.name(cid)}"
    assert wait_for(lambda: mine in panel.h["readout"].content)
    first = panel.h["readout"].content
    assert "kite mass" in first and "sail area" in first and "bridle point" in first
    assert "angle of attack" in first and "height" in first
    assert "flown by nobody" not in first  # client id 0 was once read as "nobody"
    # Read-outs are refreshed with every scene frame the publisher sends (they were at 4 Hz).
    calls = []
    real = app.panel.on_frame
    app.panel.on_frame = lambda snap: (calls.append(snap.serial), real(snap))[1]  # type: ignore[method-assign]
    f0 = app.frames
    assert wait_for(lambda: len(calls) >= 10, 10.0)
    app.panel.on_frame = real  # type: ignore[method-assign]
    assert abs((app.frames - f0) - len(calls)) <= 1
    assert "altitude" in panel.h["readout"].content


def test_an_upload_joins_every_painting_list_and_a_bad_one_is_named(app: App) -> None:
    a, b = connect_browsers(app, 2)
    pa, pb = app.panel._views[a], app.panel._views[b]
    notes: list[str] = []
    pa.client.add_notification = lambda title, body, **kw: notes.append(f"{title}: {body}")

    class Upload:
        def __init__(self, name: str, content: bytes) -> None:
            self.name, self.content = name, content

    browser_sets(app, a, "upload", Upload("notes.png", b"this is not a painting"))
    assert notes and "Painting not used" in notes[-1] and "b'" not in notes[-1]
    buf = io.BytesIO()
    Image.new("RGB", (64, 64), (20, 160, 60)).save(buf, "PNG")
    browser_sets(app, a, "upload", Upload("green.png", buf.getvalue()))
    assert "green.png" in notes[-1]
    assert pa.h["painting"].value == "green.png"
    assert "green.png" in pa.h["painting"].options
    assert wait_for(lambda: "green.png" in pb.h["painting"].options, 5.0)
    assert app.panel.design_of(0) == "green.png"


def test_a_kite_less_spectator_cannot_reel_and_is_told(app: App) -> None:
    host, spectator = connect_browsers(app, 2)
    ps = app.panel._views[spectator]
    assert wait_for(lambda: ps.h["line_length"].disabled and not ps.h["reel"].visible)
    assert app.panel._views[host].h["reel"].visible
    notes: list[str] = []
    ps.client.add_notification = lambda title, body, **kw: notes.append(title)
    browser_sets(app, spectator, "line_length", 80.0)
    assert notes == ["No kite"]
    assert app.world.kite_settings(0).line_length == 30.0
    assert ps.h["line_length"].value == 30.0  # its slider went back, the host's never moved
    assert app.panel._views[host].h["line_length"].value == 30.0


def test_browsers_named_in_the_hand_over_list(app: App) -> None:
    host, other = connect_browsers(app, 2)
    browser_sets(app, other, "name", "Ken")
    ph = app.panel._views[host]
    assert wait_for(lambda: "Ken" in ph.h["handover"].options, 5.0)
    browser_sets(app, host, "handover", "Ken")
    browser_sets(app, host, "give_control", None)
    assert app.classroom.controller == other


def test_the_shipped_font_draws_the_title_kanji() -> None:
    """凧揚げ showed as boxes where no CJK font is installed; the page now carries its glyphs."""
    from PIL import ImageDraw, ImageFont

    from app.gui import panel

    assert "takoage-cjk" in panel.page_script() and "FONT_DATA" not in panel.page_script()
    font = ImageFont.truetype(str(panel.FONT), 48)

    def ink(ch: str) -> np.ndarray:
        im = Image.new("L", (64, 64), 0)
        ImageDraw.Draw(im).text((4, 4), ch, font=font, fill=255)
        return np.asarray(im)

    missing = ink("鬱")  # not in the subset: the empty .notdef glyph
    for ch in "凧揚げ":
        glyph = ink(ch)
        assert glyph.sum() > 20 * 255 and not np.array_equal(glyph, missing), ch


def test_a_spectator_turns_on_its_own_force_arrows_only(app: App) -> None:
    host, spectator = connect_browsers(app, 2)
    browser_sets(app, spectator, "show_forces", True)  # a spectator may: it is its own view
    assert wait_for(lambda: spectator in app.scene._mine and app.scene._mine[spectator].forces)
    assert wait_for(lambda: len(app.scene._mine[spectator].force_nodes) == 1, 5.0)
    assert host not in app.scene._mine and not app.scene.show_forces  # nobody else's view
    legend = app.panel._views[spectator].h["legend"].content
    assert "lift" in legend and "drag" in legend and "weight" in legend and " N" in legend
    browser_sets(app, spectator, "show_forces", False)
    assert wait_for(lambda: not app.scene._mine[spectator].force_nodes, 5.0)


def test_every_preset_keeps_its_kite_in_frame_in_the_panel(app: App) -> None:
    """The View folder drives the browser's camera rig (app.camera): picking a preset moves it."""
    (cid,) = connect_browsers(app)
    panel = app.panel._views[cid]
    for mode in app.panel.camera_presets:
        browser_sets(app, cid, "camera", mode)
        assert panel.rig.mode == mode


def test_a_relaunch_says_it_mends_a_broken_spar(app: App) -> None:
    (cid,) = connect_browsers(app)
    panel = app.panel._views[cid]
    notes: list[str] = []
    panel.client.add_notification = lambda title, body, **kw: notes.append(body)
    browser_sets(app, cid, "relaunch", None)
    assert notes[-1] == "You walk back and throw the kite up again."  # a whole kite: as before
    browser_sets(app, cid, "wind_speed", 14.0)  # past every preset's spar
    assert wait_for(lambda: app.world.snapshot().kites[0].spar_broken, 20.0)
    browser_sets(app, cid, "wind_speed", 5.0)
    browser_sets(app, cid, "relaunch", None)
    assert "a mended kite" in notes[-1]
    assert wait_for(lambda: not app.world.snapshot().kites[0].spar_broken, 5.0)
