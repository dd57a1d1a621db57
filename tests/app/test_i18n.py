"""The message catalogues (app.i18n) and a panel in Japanese: every key in every language with the
same placeholders, every template fills, the language a browser gets, physics cues said in both
languages, and no English left in a Japanese panel."""

from __future__ import annotations

import re
import threading

import pytest

from app import i18n, probe
from app.gui import format as fmt
from app.server import App
from app.world import Settings
from physics import shapes, sim, states
from tests.app.conftest import browser_sets, connect_browsers, wait_for


class _Any:
    """A stand-in for any placeholder value: formats under any spec ("{x:.1f}", "{x:+.0f}")."""

    def __format__(self, spec: str) -> str:
        return "0"


def test_every_language_has_every_key_and_the_same_placeholders() -> None:
    en, ja = i18n.catalogue("en"), i18n.catalogue("ja")
    assert len(en) > 300
    assert set(en) == set(ja), sorted(set(en) ^ set(ja))[:20]
    differ = [k for k in en if i18n.fields(en[k]) != i18n.fields(ja[k])]
    assert not differ, differ[:20]


@pytest.mark.parametrize("lang", sorted(i18n.LANGUAGES))
def test_every_template_fills_and_no_japanese_is_left_empty(lang: str) -> None:
    for key, template in i18n.catalogue(lang).items():
        values = {f: _Any() for f in i18n.fields(template)}
        template.format(**values)  # a stray brace or a bad spec raises here
        assert template.strip() or key.endswith(".empty"), key


def test_the_japanese_catalogue_is_japanese() -> None:
    # Each Japanese message that has English words in it must have kana or kanji too (units,
    # names of commands and specialist terms beside a pupil's word are fine).
    kana = re.compile(r"[\u3040-\u30ff\u4e00-\u9fff]")
    english_only = [
        k
        for k, v in i18n.catalogue("ja").items()
        if re.search(r"[A-Za-z]{4,}", re.sub(r"\{[^}]*\}", "", v))
        and not kana.search(v)
        and k != "panel.language.label"
    ]
    assert english_only == [], english_only


def test_a_link_beats_the_browser_which_beats_the_server() -> None:
    assert i18n.pick("ja", "en-US", "en") == "ja"
    assert i18n.pick(None, "ja-JP", "en") == "ja"
    assert i18n.pick("", "en-GB", "ja") == "en"
    assert i18n.pick("fr", "de-DE", "ja") == "ja"  # neither is ours: the server's
    assert i18n.pick("xx", None, "zz") == "en"
    with pytest.raises(ValueError, match="unknown language"):
        i18n.catalogue("fr")


def test_a_missing_key_is_a_programming_error_and_a_missing_name_shows_as_it_is() -> None:
    t = i18n.Words("ja")
    with pytest.raises(KeyError):
        t("panel.no.such.key")
    assert t.name("kites", "rectangular") == "角凧"
    assert t.name("kites", "my own kite") == "my own kite"


def _cues() -> list[states.Cue]:
    """Cues of every kind physics.states makes, from a placed kite's state."""
    k = shapes.load("rectangular")
    params = sim.SimParams(kites=(k,))
    st = sim.initial_state(params)
    st.spar_broke_at[0] = 3.25
    out = [states._tails_cue(params, 0), states._spar_cue(st, 0)]
    out.append(states._light_wind(params, st, 0, 0.5))
    st.tension[0] = 1e4
    out.append(states.classify(params, st, 0, 5.0)[1])
    for reason in (0, 1, 2):
        st.status_reason[0] = reason
        out.append(states._tumble_cue(params, st, 0, False))
    return out


def test_the_physics_cues_read_the_same_in_the_english_catalogue_and_have_japanese() -> None:
    en, ja = i18n.Words("en"), i18n.Words("ja")
    cues = _cues()
    assert {c.code for c in cues} >= {"no_tails", "spar_broke", "light_wind", "overpowered.line"}
    for cue in cues:
        assert cue and en.has(f"panel.cues.{cue.code}"), cue.code
        assert fmt.cue_text(cue, en) == str(cue)
        said = fmt.cue_text(cue, ja)
        assert said != str(cue) and re.search(r"[\u3040-\u30ff]", said), said
    assert "角凧" in fmt.cue_text(cues[0], ja)  # the kite's name said in Japanese too


# --------------------------------------------------------------------------- a panel in Japanese

#: ASCII words a Japanese panel may show beside its Japanese ones: units, file types, the terms
#: the catalogue itself gives, numbers' letters, and names people type.
ASCII_OK = re.compile(r"^(?:[0-9.,:+\-−×%°/()]*|[A-Za-z]{1,2}\d*)$")


def _ascii_vocabulary(lang: str) -> set[str]:
    words: set[str] = set()
    for v in i18n.catalogue(lang).values():
        words |= set(re.findall(r"[A-Za-z][A-Za-z_\-']*", v))
    return words


@pytest.fixture
def ja_app():
    a = App(Settings(), host="127.0.0.1", port=0, fps=30.0, lang="ja").start()
    try:
        yield a
    finally:
        a.stop()


def test_a_japanese_panel_shows_no_english_word_the_catalogue_does_not_have(ja_app: App) -> None:
    got: dict[str, probe.ProbeStats] = {}

    def browse() -> None:
        got["stats"] = probe.watch_sync(
            f"ws://127.0.0.1:{ja_app.port}", 6.0, viewer=True, collect_texts=True
        )

    th = threading.Thread(target=browse, daemon=True)
    th.start()
    th.join(30.0)
    texts = got["stats"].texts
    assert any("あなたの凧" in x for x in texts)
    assert any("風の速さ" in x for x in texts)
    # The switch's own "English" (a browser without a name is ブラウザ N, not "browser N").
    allowed = _ascii_vocabulary("ja") | set(i18n.LANGUAGES.values())
    stray = set()
    for text in texts:
        plain = re.sub(r"<[^>]+>|`[^`]*`|\*\*", " ", text)  # markup and typed commands
        for word in re.findall(r"[A-Za-z][A-Za-z_\-']*", plain):
            if word not in allowed and not ASCII_OK.match(word):
                stray.add((word, text[:60]))
    assert not stray, sorted(stray)[:15]


def test_what_steers_a_kite_is_named_in_the_viewer_s_language() -> None:
    """The device backends (app.device.hub.DeviceSource names them "<backend> device"), the
    hand marker and the computer; a backend the catalogues do not know keeps its own name."""
    from types import SimpleNamespace

    ja, en = i18n.Words("ja"), i18n.Words("en")
    for name, ja_word, en_word in (
        ("omni device", "力覚装置", "haptic device"),
        ("gamepad device", "ゲームパッド", "gamepad"),
        ("sim device", "シミュレーション", "simulated"),
        ("hand marker", "手の印", "hand marker"),
        ("computer", "コンピューター", "computer"),
    ):
        view = SimpleNamespace(source=name)
        assert ja_word in fmt.source(view, ja) and en_word in fmt.source(view, en), name
    odd = SimpleNamespace(source="falcon device")
    assert fmt.source(odd, ja) == "装置（falcon）" and fmt.source(odd, en) == "device (falcon)"


def test_a_browser_without_a_name_is_named_in_each_viewer_s_language() -> None:
    from app.fight.said import render
    from app.gui.classroom import Classroom

    room = Classroom("123456")
    room.join(3)
    room.join(4)
    ja, en = i18n.Words("ja"), i18n.Words("en")
    assert room.name(3, ja) == "ブラウザ 3" and room.name(3, en) == "browser 3"
    assert room.name(3) == "browser 3" and render(room.name(3), ja) == "ブラウザ 3"  # as data
    assert room.name(None, ja) == "なし" and room.name(None, en) == "nobody"
    assert room.find("ブラウザ 3") == 3 and room.find("browser 3") == 3
    assert room.find("ブラウザ 5") is None  # no such browser
    room.set_name(3, "あいこ")
    assert room.name(3, ja) == room.name(3, en) == "あいこ"  # a typed name is the same for all
    assert room.find("あいこ") == 3 and room.find("ブラウザ 3") is None
    room.set_name(4, "browser 3")  # a name typed like another's default one: the typed one wins
    room.set_name(3, "")
    assert room.find("browser 3") == 4 and room.find("ブラウザ 3") == 3


def test_a_japanese_and_an_english_viewer_name_the_same_browser_each_their_way(app: App) -> None:
    host, pupil, other = connect_browsers(app, 3, seconds=60.0)
    browser_sets(app, host, "language", "日本語")
    assert wait_for(lambda: app.panel._views[host].t.lang == "ja")
    ja, en = app.panel._views[host], app.panel._views[other]
    notes: list[str] = []
    ja.client.add_notification = lambda title, body, **kw: notes.append(f"{title}: {body}")
    # The same unnamed browser in both lists: ブラウザ N for the one, browser N for the other.
    assert wait_for(lambda: f"ブラウザ {pupil}" in ja.h["assign_to"].options, 5.0)
    assert f"ブラウザ {pupil}" in ja.h["handover"].options
    assert not any("browser" in o for o in ja.h["assign_to"].options)
    assert f"browser {pupil}" in en.h["assign_to"].options
    assert f"（ブラウザ {host}）" in ja.h["role"].content
    assert f"browser {host} controls the sky" in en.h["role"].content
    assert f"凧 0 · 角凧 · ブラウザ {host}" in ja.h["kites"].options
    assert f"kite 0 · rectangular · browser {host}" in en.h["kites"].options
    # The host picks the pupil by its Japanese name: kite 0 goes to that browser ...
    browser_sets(app, host, "kites", f"凧 0 · 角凧 · ブラウザ {host}")
    browser_sets(app, host, "assign_to", f"ブラウザ {pupil}")
    browser_sets(app, host, "assign", None)
    assert wait_for(lambda: app.world.owner(0) == pupil, 5.0)
    assert f"ブラウザ {pupil} さんにわたしました" in notes[-1], notes
    assert wait_for(lambda: f"揚げる人: ブラウザ {pupil}" in ja.h["kite_readout"].content, 5.0)
    assert wait_for(lambda: f"flown by browser {pupil}" in en.h["kite_readout"].content, 5.0)
    # ... and so does control.
    browser_sets(app, host, "handover", f"ブラウザ {pupil}")
    browser_sets(app, host, "give_control", None)
    assert app.classroom.controller == pupil
    # The fight's scoreboard names a flyer as data, said in each viewer's words.
    from app.fight.said import render

    flyer = app.panel.fight.name_of(app.world.snapshot().kites[0])
    assert render(flyer, ja.t) == f"ブラウザ {pupil}" and render(flyer, en.t) == f"browser {pupil}"


def test_switching_language_rebuilds_the_panel_and_keeps_the_draft(app: App) -> None:
    (cid,) = connect_browsers(app, 1, seconds=30.0)
    panel = app.panel._views[cid]
    assert panel.h["wind_speed"].label == "Wind speed (m/s)"
    panel.designer.doc["name"] = "my test kite"
    browser_sets(app, cid, "language", "日本語")
    assert wait_for(lambda: app.panel._views[cid].t.lang == "ja")
    assert panel.h["wind_speed"].label == "風の速さ (m/s)"
    assert panel.designer.doc["name"] == "my test kite"
    assert "角凧" in panel.h["kite"].options
    # A shown Japanese name maps back to the world's: pick the diamond by its Japanese name.
    browser_sets(app, cid, "kite", "菱凧")
    assert wait_for(lambda: app.world.snapshot().kites[0].settings.kite == "diamond", 10.0)
    browser_sets(app, cid, "wind_model", "一様な風")
    assert app.world.settings.wind_model == "uniform"
    browser_sets(app, cid, "language", "English")
    assert wait_for(lambda: panel.h["wind_speed"].label == "Wind speed (m/s)")


def test_the_shipped_font_draws_every_japanese_character_of_the_catalogues() -> None:
    # A browser without a CJK font draws the panel from assets/fonts/takoage-cjk.otf: a new word
    # in a catalogue needs the font cut again (assets/fonts/make_font.py), or it shows as a box.
    from PIL import ImageFont

    from app.gui import panel

    font = ImageFont.truetype(str(panel.FONT), 24)
    chars = sorted({c for v in i18n.catalogue("ja").values() for c in v if ord(c) >= 0x3000})
    assert len(chars) > 200
    missing = [c for c in chars if font.getmask(c).getbbox() is None and not c.isspace()]
    assert missing == [], "".join(missing)


def test_a_browser_s_accept_language_header_picks_its_panel_at_once() -> None:
    from types import SimpleNamespace

    from app.gui.panel import browser_language

    def server(header: str | None) -> SimpleNamespace:
        headers = {} if header is None else {"Accept-Language": header}
        conn = SimpleNamespace(request=SimpleNamespace(headers=headers))
        return SimpleNamespace(_websock_server=SimpleNamespace(_live_connections={7: conn}))

    client = SimpleNamespace(client_id=7)
    assert browser_language(server("ja-JP,ja;q=0.9,en;q=0.8"), client) == "ja-JP"
    assert i18n.pick(None, browser_language(server("ja-JP,ja;q=0.9"), client), "en") == "ja"
    assert browser_language(server(None), client) is None
    assert browser_language(SimpleNamespace(), client) is None  # a viser without it: no error
