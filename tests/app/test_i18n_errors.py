"""Refusals in a browser's language (app.i18n.errors): every physics.message.Message the physics
and the app make has its English words in the English catalogue and Japanese ones in the Japanese;
real bad input (a kite file, a Designer edit, a painting, a setting, another's kite) is refused in
Japanese to a Japanese browser, with its numbers and names, and in the same English words as the
command line to an English one."""

from __future__ import annotations

import ast
import copy
import math
import re
import tomllib
from collections.abc import Callable, Iterator
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

from app import i18n, textures, world
from app.gui import designer
from app.i18n.errors import BROWSER, error_text
from app.server import App
from app.world import Settings
from physics import shapes
from physics.message import Message
from tests.app.conftest import browser_sets, connect_browsers

pytestmark = pytest.mark.timeout(120)

ROOT = Path(__file__).resolve().parents[2]
KANA = re.compile(r"[\u3040-\u30ff\u4e00-\u9fff]")  # kana or kanji
EN, JA = i18n.Words("en"), i18n.Words("ja")


def _messages() -> dict[str, tuple[str, str]]:
    """Every ``Message(code, template, ...)`` in physics/ and app/: code -> (template, file)."""
    out: dict[str, tuple[str, str]] = {}
    for root in ("physics", "app"):
        for path in sorted((ROOT / root).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if not (isinstance(node, ast.Call) and getattr(node.func, "id", "") == "Message"):
                    continue
                where = f"{path.relative_to(ROOT)}:{node.lineno}"
                code, template = (getattr(a, "value", None) for a in node.args[:2])
                # A code and a template a translator can find: literal text, not built.
                assert isinstance(code, str) and isinstance(template, str), where
                assert code not in out or out[code][0] == template, where
                out[code] = (template, where)
    return out


def test_every_refusal_reads_the_same_in_english_and_has_japanese_words() -> None:
    messages = _messages()
    assert len(messages) > 80
    en, ja = i18n.catalogue("en"), i18n.catalogue("ja")
    for code, (template, where) in messages.items():
        key = f"errors.{code}"
        assert en.get(key) == template, (where, code)  # the command line's words, word for word
        assert i18n.fields(ja[key]) == i18n.fields(template), (where, code)
        assert "key" not in i18n.fields(template), where  # Words(key, **values) takes it
        if re.search(r"[A-Za-z]{3,}", template):  # words, not a symbol such as βF
            assert KANA.search(ja[key]), (code, ja[key])
    # No catalogued refusal is left that nothing makes.
    assert {k for k in en if k.startswith("errors.")} == {f"errors.{c}" for c in messages}
    assert world._flyer(3).code == BROWSER


# --------------------------------------------------------------------------- real bad input


def _preset(name: str = "rokkaku") -> dict[str, Any]:
    return tomllib.loads((shapes.PRESETS / f"{name}.toml").read_text(encoding="utf-8"))


def _edited(doc: dict[str, Any], path: tuple[Any, ...], value: Any) -> dict[str, Any]:
    doc = copy.deepcopy(doc)
    table = doc
    for k in path[:-1]:
        table = table[k]
    table[path[-1]] = value
    return doc


def _refusal(fn: Callable[[], Any]) -> BaseException:
    try:
        fn()
    except Exception as e:
        return e
    raise AssertionError("not refused")


def _real_refusals(tmp: Path) -> Iterator[tuple[BaseException, tuple[str, ...]]]:
    """Errors raised by real bad input, each with words its Japanese text must hold."""
    doc = _preset()
    bad = [
        (("sail", "areal_density"), 45.0, ("sail.areal_density", "0.005..2 kg/m²", "いまは 45")),
        (("spar", 0, "width"), "thin", ("spar[0].width", "文字列 'thin'", "有限の数")),
        (("sail", "colour"), "red", ("sail.colour", "というキーは使えません")),
        (("bridle", "point"), [0.0, 0.3, 0.2], ("bridle.point", "いまは 0.2")),
        (("spar", 1, "bow_depth"), 0.5, ("spar[1].bow_depth", "長さの 0.25 倍", "いまは 0.5")),
        (("spar", 1, "bow_string"), 0.9, ("spar[1]: bow_depth と bow_string はどちらか一つ",)),
        (("sail", "rectangles", 0), [0.3, 0.0, 0.1, 0.5], ("sail.rectangles[0]", "x1 > x0")),
    ]
    for path, value, said in bad:
        yield _refusal(lambda p=path, v=value: shapes.from_dict(_edited(doc, p, v))), said
    files = {
        "empty.toml": (b"", ("empty.toml", "空です", "[sail]")),
        "junk.toml": (b"\xff\xfe not toml", ("junk.toml", "UTF-8", "0xff")),
        "typo.toml": (b"[sail\n", ("typo.toml", "正しい TOML ではありません")),
    }
    for name, (content, said) in files.items():
        (tmp / name).write_bytes(content)
        yield _refusal(lambda n=name: shapes.load(tmp / n)), said
    heavy = (shapes.PRESETS / "yakko.toml").read_text(encoding="utf-8")
    heavy = re.sub(r"areal_density = [0-9.]+", "areal_density = 4.5", heavy)
    (tmp / "heavy.toml").write_text(heavy, encoding="utf-8")
    yield _refusal(lambda: shapes.load(tmp / "heavy.toml")), ("heavy.toml", "0.005..2", "4.5")
    yield _refusal(lambda: shapes.load("dragon")), ("'dragon' という凧はありません", "rokkaku")
    w = world.World(Settings())
    w.set_owner(0, 5)
    yield _refusal(lambda: w.configure(wind_speed=math.nan)), ("風の速さ (m/s)", "nan")
    yield _refusal(lambda: w.configure(terrain="moon")), ("'moon' という地形", "ridge")
    yield _refusal(lambda: w.configure(grid=17)), ("流体の格子", "17")
    yield _refusal(lambda: w.configure(line_material="silk")), ("'silk'", "manja")
    yield _refusal(lambda: w.set_hand((1.0, 2.0, 1.0), 0, by=7)), ("0番の凧", "ブラウザ 5")
    yield _refusal(lambda: w.remove_kite(0)), ("最後の凧は降ろせません",)
    yield _refusal(lambda: w.configure(dt=0.009)), ("dt = 0.009 s", "0.002 s", "15 m/s")
    pdf = b"%PDF-1.4 a worksheet"
    yield _refusal(lambda: textures.decode_upload(pdf, "kite.png")), ("'kite.png'", "PDF 文書")
    empty = _refusal(lambda: textures.decode_upload(b"", ""))
    yield empty, ("アップロードしたファイル", "0 バイト")


def test_real_refusals_read_in_japanese_with_their_numbers_and_in_english_as_before(
    tmp_path: Path,
) -> None:
    seen = set()
    for error, said in _real_refusals(tmp_path):
        message = error.args[0]
        assert isinstance(message, Message), error
        seen.add(message.code)
        assert error_text(error, EN) == str(error)  # an English browser: the CLI's words
        ja = error_text(error, JA)
        assert KANA.search(ja), ja
        for words in said:
            assert words in ja, (words, ja)
        # No English sentence left inside the Japanese one (field names, units and a TOML
        # parser's own detail are not sentences).
        assert not re.search(r"\b(must|missing|unknown|cannot|choose|got)\b", ja), ja
    assert len(seen) >= 15


def test_a_browser_named_in_a_refusal_is_called_what_the_class_calls_it() -> None:
    w = world.World(Settings())
    w.set_owner(0, 5)
    e = _refusal(lambda: w.take_kite(0, 7))
    assert str(e) == "kite 0 is flown by browser 5"
    assert error_text(e, JA) == "0番の凧はほかの人が揚げています（揚げる人: ブラウザ 5）"
    names = {5: "あいこ"}
    assert "揚げる人: あいこ" in error_text(e, JA, names.__getitem__)
    assert error_text(e, EN, names.__getitem__) == "kite 0 is flown by あいこ"


def test_the_designer_s_warnings_are_said_in_japanese_too() -> None:
    doc = _edited(_preset("rectangular"), ("bridle", "point"), [0.1, 0.2, -0.3])
    kite, line = designer.validate(doc, JA)
    assert kite is not None and kite.warnings
    assert "左右がちがう凧" in line and "asymmetric" not in line
    assert designer.validate(doc, EN)[1].count("asymmetric kite: bridle.point x = 0.1 m") == 1


# --------------------------------------------------------------------------- in a Japanese panel


@pytest.fixture
def ja_app() -> Iterator[App]:
    a = App(Settings(), host="127.0.0.1", port=0, fps=30.0, lang="ja").start()
    try:
        yield a
    finally:
        a.stop()


class Upload:
    def __init__(self, name: str, content: bytes) -> None:
        self.name, self.content = name, content


def _notes(app: App, cid: int) -> list[str]:
    panel = app.panel._views[cid]
    assert panel.t.lang == "ja"
    notes: list[str] = []
    panel.client.add_notification = lambda title, body, **kw: notes.append(f"{title}: {body}")
    return notes


def test_the_designer_refuses_a_bad_kite_file_and_edit_in_japanese(ja_app: App) -> None:
    (cid,) = connect_browsers(ja_app, 1)
    notes = _notes(ja_app, cid)
    panel = ja_app.panel._views[cid]
    before = designer.to_toml(panel.designer.doc)
    bad = re.sub(r"areal_density = [0-9.]+", "areal_density = 45.0", before)
    browser_sets(ja_app, cid, "designer_upload", Upload("heavy.toml", bad.encode()))
    assert "凧のファイル heavy.toml: sail.areal_density は 0.005..2 kg/m² の間" in notes[-1], notes
    assert "いまは 45" in notes[-1] and "/tmp" not in notes[-1] and "must" not in notes[-1]
    browser_sets(ja_app, cid, "designer_upload", Upload("junk.toml", b"\xff\xfe not toml"))
    assert "junk.toml は UTF-8 の文字ではありません" in notes[-1] and "0xff" in notes[-1]
    assert designer.to_toml(panel.designer.doc) == before  # the draft is kept
    # A bad edit: the status line says why, and a test flight is refused with the same words.
    browser_sets(ja_app, cid, "designer_bridle_z", 0.0)
    status = str(panel.h["designer_status"].content)
    assert "bridle.point の z は 0 より小さく" in status and "いまは 0.0" in status, status
    browser_sets(ja_app, cid, "designer_test_flight", None)
    assert "bridle.point の z は 0 より小さく" in notes[-1] and "must" not in notes[-1], notes


def test_a_refused_setting_a_painting_and_another_s_kite_are_told_in_japanese(
    ja_app: App,
) -> None:
    host, pupil = connect_browsers(ja_app, 2)
    told, pupil_told = _notes(ja_app, host), _notes(ja_app, pupil)
    # A value the world refuses (a forged slider value: the widget sends no NaN itself).
    browser_sets(ja_app, host, "wind_speed", math.nan)
    title = JA("panel.notes.not_applied")
    assert told[-1] == f"{title}: 風の速さ (m/s) は有限の数にしてください。いまは nan", told
    # The host's only kite cannot be removed.
    kite0 = next(o for o in ja_app.panel._views[host].h["kites"].options if o.split()[1] == "0")
    browser_sets(ja_app, host, "kites", kite0)
    browser_sets(ja_app, host, "remove_kite", None)
    assert told[-1].endswith("最後の凧は降ろせません"), told
    # A painting that is not one.
    browser_sets(ja_app, host, "upload", Upload("notes.png", b"this is not a painting"))
    assert "'notes.png' は種類がちがいます" in told[-1] and "「this is not a painti…」" in told[-1]
    # The pupil drags the host's hand marker: refused, naming its flyer as the class calls it.
    panel = ja_app.panel
    drag = SimpleNamespace(
        client_id=pupil, client=panel._views[pupil].client, end_position=(1, 2, 1), phase="start"
    )
    panel._hand_drag(0, drag)
    mine = f"0番の凧はあなたの凧ではありません（揚げる人: ブラウザ {host}）"
    assert pupil_told[-1].endswith(mine), pupil_told
    browser_sets(ja_app, host, "name", "あいこ")
    panel._hand_drag(0, drag)
    assert pupil_told[-1].endswith("（揚げる人: あいこ）"), pupil_told
