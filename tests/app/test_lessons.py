"""Lesson links and lesson files (app.lessons, app.gui.lesson): parsed, checked, applied."""

from __future__ import annotations

from pathlib import Path

import pytest

from app import i18n, lessons
from app.gui import lesson as lesson_gui
from app.lessons import link as link_mod
from app.server import App
from app.world import KiteSettings, Settings, World
from tests.app.conftest import browser_sets, connect_browsers, wait_for


def test_a_link_sets_the_sky_and_the_kite() -> None:
    q = "?kite=rokkaku&tails=0&wind=6.5&direction=-30&line=45&terrain=hill&wind_model=fluid"
    q += "&gusts=0.1&speed=0.5&lang=ja-JP&panel=simple"
    link = lessons.parse(q)
    assert link.problems == ()
    assert link.sky == {
        "wind_speed": 6.5,
        "wind_dir_deg": -30.0,
        "terrain": "hill",
        "wind_model": "fluid",
        "gust_intensity": 0.1,
        "speed": 0.5,
    }
    assert link.kite == {"kite": "rokkaku", "tails": False, "line_length": 45.0}
    assert (link.lang, link.panel) == ("ja", "simple")


@pytest.mark.parametrize(
    ("query", "code", "name"),
    [
        ("wind=fast", "number", "wind"),
        ("wind=30", "range", "wind"),
        ("wind=nan", "range", "wind"),
        ("line=2", "range", "line"),
        ("kite=dragonfly", "choice", "kite"),
        ("terrain=mountain", "choice", "terrain"),
        ("panel=huge", "choice", "panel"),
        ("lang=fr", "choice", "lang"),
        ("tails=maybe", "choice", "tails"),
        ("colour=red", "unknown", "colour"),
    ],
)
def test_a_bad_value_is_named_and_the_rest_still_apply(query: str, code: str, name: str) -> None:
    link = lessons.parse(query + "&wind_model=log&speed=2")
    (p,) = link.problems
    assert (p.code, p.name) == (code, name)
    assert link.sky["wind_model"] == "log" and link.sky["speed"] == 2.0
    for lang in i18n.LANGUAGES:  # said in both languages, with the value and what it may be
        said = lesson_gui.problem_text(i18n.Words(lang), p)
        assert p.value in said and name in said


def test_the_link_of_a_sky_gives_the_same_sky_back() -> None:
    sky = Settings(wind_speed=7.25, wind_dir_deg=15.0, gust_intensity=0.2, terrain="ridge")
    kite = KiteSettings(kite="hata", tails=False, line_length=60.0)
    link = lessons.parse(link_mod.link_query(sky, kite, "ja", "simple"))
    assert link.problems == ()
    assert link.sky["wind_speed"] == 7.25 and link.sky["terrain"] == "ridge"
    assert link.kite == {"kite": "hata", "tails": False, "line_length": 60.0}
    assert (link.lang, link.panel) == ("ja", "simple")


@pytest.mark.parametrize("name", lessons.shipped())
def test_every_shipped_lesson_loads_speaks_both_languages_and_its_steps_apply(name: str) -> None:
    lesson = lessons.load(name)
    assert set(lesson.title) == {"en", "ja"} and len(lesson.steps) >= 3
    world = World(Settings())
    try:
        for step in lesson.steps:
            assert set(step.title) == set(step.text) == {"en", "ja"}
            assert not step.question or set(step.question) == {"en", "ja"}
            for key, value in step.sky.sky.items():
                world.configure(**{key: value})  # raises for a value the sky refuses
            if step.sky.kite:
                world.configure(kite_index=0, **step.sky.kite)
    finally:
        world.stop()
    assert len(lessons.shipped()) >= 3


def test_a_bad_lesson_file_is_refused_naming_the_step(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(
        '[lesson]\ntitle = { en = "x" }\n[[step]]\ntitle = "a"\ntext = "b"\n'
        '[[step]]\ntitle = "c"\ntext = "d"\nsky = { wind = 40 }\n'
    )
    with pytest.raises(ValueError, match=r"step 2\.sky: wind='40' is out of range"):
        lessons.load(bad)
    with pytest.raises(ValueError, match="cannot read the lesson"):
        lessons.load(tmp_path / "none.toml")
    (tmp_path / "broken.toml").write_text("[lesson\n")
    with pytest.raises(ValueError, match="not valid TOML"):
        lessons.load(tmp_path / "broken.toml")


def test_serve_refuses_a_lesson_it_cannot_read(capsys: pytest.CaptureFixture[str]) -> None:
    from app import cli

    assert cli.main(["serve", "--lesson", "no_such_lesson", "--seconds-limit", "0.1"]) == 2
    assert "--lesson" in capsys.readouterr().err


def test_the_host_s_link_sets_the_sky_and_a_pupil_s_does_not(app: App) -> None:
    host, pupil = connect_browsers(app, 2, seconds=30.0)
    lesson_gui.apply_link(app.panel._views[pupil], "wind=9&terrain=slope")
    assert app.world.settings.wind_speed == 5.0  # a pupil cannot change the class's sky
    lesson_gui.apply_link(app.panel._views[host], "wind=3.5&terrain=hill&wind=oops&lang=ja")
    assert wait_for(lambda: app.world.settings.wind_speed == 3.5, 10.0)
    assert app.world.settings.terrain == "hill"
    assert app.panel._views[host].t.lang == "ja"  # its panel now speaks Japanese


def test_a_simple_panel_shows_the_lesson_and_the_kite_and_the_full_one_is_a_click_away(
    app: App,
) -> None:
    (cid,) = connect_browsers(app, 1, seconds=30.0)
    panel = app.panel._views[cid]
    lesson_gui.apply_link(panel, "panel=simple")
    shown = {k for k, f in panel.folders.items() if f.visible}
    assert shown == {"lesson", "kite", "data"}  # the lesson, the kite and its data
    browser_sets(app, cid, "mode", True)
    assert all(f.visible for f in panel.folders.values())


def test_the_host_moves_the_lesson_and_every_browser_follows(tmp_path: Path) -> None:
    a = App(Settings(), host="127.0.0.1", port=0, fps=30.0, lesson=lessons.load("wind_and_tension"))
    a.start()
    try:
        host, pupil = connect_browsers(a, 2, seconds=30.0)
        p = a.panel._views[pupil]
        a.panel._views[host].sync(force=True)
        p.sync(force=True)
        assert "1 of 5" in p.h["lesson_text"].content or "1 / 5" in p.h["lesson_text"].content
        assert not p.h["lesson_moves"].visible  # only the host moves the lesson
        h = a.panel._views[host]
        browser_sets(a, host, "lesson_moves", h.t("lesson.next"))
        assert wait_for(lambda: a.world.settings.wind_speed == 3.0, 10.0)
        assert "2 of 5" in p.h["lesson_text"].content
        browser_sets(a, host, "lesson_moves", h.t("lesson.next"))
        assert wait_for(lambda: a.world.settings.wind_speed == 5.0, 10.0)
        browser_sets(a, host, "lesson_moves", h.t("lesson.back"))
        assert wait_for(lambda: a.world.settings.wind_speed == 3.0, 10.0)
        browser_sets(a, host, "lesson_copy", True)
        link = lessons.parse(str(h.h["lesson_link"].value))
        assert link.problems == () and link.sky["wind_speed"] == 3.0
    finally:
        a.stop()


def test_a_light_link_and_viser_s_own_parameters() -> None:
    link = lessons.parse("light=1&fixedDpr=0.5&showStats&wind=3")
    assert link.problems == () and link.light is True and link.sky == {"wind_speed": 3.0}
    assert lessons.parse("light=off").light is False
    assert lessons.parse("fixedDpr=0.5").empty  # viser's own: nothing for us to do or say
    (p,) = lessons.parse("light=dim").problems
    assert p.name == "light"


def test_a_slow_browser_turns_light_by_itself_and_back_without_flicker() -> None:
    from app.gui.panel import light_by_itself

    assert light_by_itself(None, False) is False  # not measured yet
    assert light_by_itself(12.0, False) is True
    assert light_by_itself(25.0, True) is True  # between the two: stays as it was
    assert light_by_itself(25.0, False) is False
    assert light_by_itself(45.0, True) is False


def test_a_light_browser_gets_its_read_outs_every_few_frames(app: App) -> None:
    from app.gui import panel as panel_mod

    slow, quick = connect_browsers(app, 2, seconds=30.0)
    counts = {slow: 0, quick: 0}
    for cid in counts:
        p = app.panel._views[cid]
        p.refresh_readouts = lambda snap, tables, c=cid: counts.__setitem__(c, counts[c] + 1)
    app.panel._views[slow].light_auto = True
    snap = app.world.snapshot()
    for _ in range(4 * panel_mod.LIGHT_EVERY):
        app.panel.on_frame(snap)
    assert counts[quick] >= 4 * panel_mod.LIGHT_EVERY  # (the app's own frames count too)
    assert counts[slow] <= counts[quick] / panel_mod.LIGHT_EVERY + 1


def test_a_light_browser_draws_without_shadows_and_the_others_keep_theirs(app: App) -> None:
    """Light mode turns the shadows off in that browser's own scene only (viser's per-client
    scene API), and on again when it draws quickly once more."""
    slow, quick = connect_browsers(app, 2, seconds=30.0)
    told: dict[int, list[bool]] = {slow: [], quick: []}
    for cid in told:
        p = app.panel._views[cid]
        scene = p.client.scene
        scene.configure_default_lights = lambda enabled=True, cast_shadow=True, c=cid: told[
            c
        ].append(cast_shadow)
        p.shadows = None
    views = app.panel._views
    views[slow].light_auto = True
    views[slow].show_light()
    views[quick].show_light()
    assert told == {slow: [False], quick: [True]}
    views[slow].show_light()  # unchanged: not sent again
    assert told[slow] == [False]
    views[slow].light_auto = False
    views[slow].show_light()
    assert told[slow] == [False, True]
    views[quick].ask_light(True)  # a link's light=1
    assert told[quick] == [True, False]
