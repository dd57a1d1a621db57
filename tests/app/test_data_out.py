"""Data out (app.record.history, app.gui.data): the recorder keeps its rate, its window and a fixed
memory; the CSV has every named column with its unit and parses back to what was recorded; the
host's file holds every kite; a mark is the kite's values at that moment; a pupil's marks survive
a language switch; a download goes to the browser that asked for it."""

from __future__ import annotations

import csv
import io
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
import viser

from app.i18n import Words
from app.record import history as rec
from app.server import App
from tests.app.conftest import browser_sets, connect_browsers, wait_for

pytestmark = pytest.mark.timeout(120)


def _view(index: int, kid: int, t: float, owner: int | None = None) -> Any:
    """A KiteView stand-in whose figures are known functions of ``t`` s and the kite."""
    return SimpleNamespace(
        index=index,
        id=kid,
        owner=owner,
        pos=np.array([1.0, 2.0, 20.0 + kid + 0.01 * t]),
        elevation_deg=45.0 + 0.1 * t,
        tension=5.0 + kid + 0.02 * t,
        feedback=np.array([3.0, 4.0, 0.0]) * (1.0 + kid),  # |.| = 5 (1 + kid) N
        airspeed=6.0 + 0.001 * t,
        wind_at_kite=np.array([0.0, 0.0, 2.0 + kid]),
        line_length=30.0 + kid,
    )


def _snap(t: float, kites: tuple[tuple[int, int | None], ...] = ((0, None),)) -> Any:
    """A Snapshot stand-in at world time ``t`` s with kites (id, owner), index = position."""
    views = tuple(_view(i, kid, t, owner) for i, (kid, owner) in enumerate(kites))
    return SimpleNamespace(t=t, kites=views, settings=SimpleNamespace(wind_speed=4.5))


def _feed(h: rec.KiteHistory, t0: float, t1: float, fps: float = 60.0, **kw: Any) -> float:
    t = t0
    while t < t1:
        h.add(_snap(t, **kw))
        t += 1.0 / fps
    return t


# ----------------------------------------------------------------------------- the recorder


def test_the_history_keeps_its_rate_its_window_and_a_fixed_memory() -> None:
    h = rec.KiteHistory(window_s=60.0, rate_hz=10.0)
    _feed(h, 0.0, 20.0)  # 60 frames per simulated second
    rows = h.samples(0)
    gaps = np.diff(rows[:, rec.TIME])
    assert len(rows) == pytest.approx(200, abs=2)  # 10 Hz, not every frame
    assert gaps.min() >= 0.1 - 1.0 / 60.0 - 1e-9 and gaps.mean() == pytest.approx(0.1, rel=0.01)
    # Frames slower than the rate: one sample per frame, never a burst to catch up.
    slow = rec.KiteHistory(window_s=60.0, rate_hz=10.0)
    _feed(slow, 0.0, 10.0, fps=4.0)
    assert len(slow.samples(0)) == pytest.approx(40, abs=1)
    # Past the window: the last 60 s only, in the same memory.
    t = _feed(h, 20.0, 100.0)
    full = h.nbytes
    assert full == h.capacity * len(rec.COLUMNS) * 8
    t = _feed(h, t, 400.0)
    rows = h.samples(0)
    assert h.nbytes == full and len(rows) <= h.capacity
    assert rows[-1, rec.TIME] - rows[0, rec.TIME] <= 60.0
    assert rows[0, rec.TIME] >= h.clock - 60.0 - 1e-9
    assert h.samples(0, seconds=10.0)[0, rec.TIME] >= h.clock - 10.0 - 1e-9
    # A paused sky (the same time again) adds nothing; a reset sky's clock runs on, never back.
    n = len(h.samples(0))
    for _ in range(5):
        h.add(_snap(t))
    assert len(h.samples(0)) <= n + 1
    _feed(h, 0.0, 5.0)
    assert np.all(np.diff(h.samples(0)[:, rec.TIME]) > 0)
    # A kite gone from the sky is forgotten once it leaves the window; new kites are bounded.
    _feed(h, 5.0, 10.0, kites=((0, None), (7, 3)))
    assert h.kite_ids() == [0, 7]
    _feed(h, 10.0, 75.0)
    assert h.kite_ids() == [0]
    many = tuple((k, None) for k in range(rec.MAX_KITES + 5))
    _feed(h, 75.0, 76.0, fps=10.0, kites=many)
    assert len(h.kite_ids()) <= rec.MAX_KITES
    assert h.nbytes <= rec.MAX_KITES * h.capacity * len(rec.COLUMNS) * 8


def test_the_csv_has_the_named_columns_with_units_and_parses_back() -> None:
    h = rec.KiteHistory()
    _feed(h, 0.0, 3.0, fps=30.0, kites=((0, 5), (1, None)))
    rows = h.samples()
    text = rec.samples_csv(rows, Words("en"), lambda cid: f"pupil {cid}")
    table = list(csv.reader(io.StringIO(text)))
    assert table[0] == [
        "time (s)",
        "kite",
        "flyer",
        "height (m)",
        "elevation (°)",
        "line tension (N)",
        "hand pull (N)",
        "airspeed (m/s)",
        "wind at kite (m/s)",
        "line length (m)",
    ]
    body = table[1:]
    assert len(body) == len(rows) > 50
    for r, want in zip(body, rows, strict=True):
        assert float(r[0]) == pytest.approx(want[rec.TIME], abs=5e-4)
        kite = int(r[1])
        assert kite == want[rec.KITE] and r[2] == ("pupil 5" if kite == 0 else "nobody")
        v = _view(kite, kite, float(want[rec.TIME]))  # what the kite's figures were then
        for x, q, got in zip(r[3:], rec.QUANTITIES, want[rec.FIRST :], strict=True):
            assert got == pytest.approx(q.of(v))
            assert float(x) == pytest.approx(got, abs=0.5 * 10.0**-q.digits + 1e-12)
    # Japanese headers, and the bytes a spreadsheet opens: UTF-8 with a byte-order mark.
    ja = rec.samples_csv(rows[:2], Words("ja"), str)
    head = next(csv.reader(io.StringIO(ja)))
    assert head[0] == "時間 (s)" and head[3] == "高さ (m)" and head[5] == "糸の張力 (N)"
    data = rec.csv_bytes(ja)
    assert data.startswith(b"\xef\xbb\xbf") and data.decode("utf-8-sig") == ja


def test_marks_are_the_values_at_that_moment_kept_per_browser_and_written_as_csv() -> None:
    h = rec.KiteHistory()
    h.add(_snap(12.0))
    m = h.mark(7, _snap(12.5, kites=((0, None), (4, 7))), 1, "wind\n3 m/s", "Aiko", by="Aiko")
    assert (m.number, m.note, m.kite, m.flyer, m.wind_speed) == (1, "wind 3 m/s", 1, "Aiko", 4.5)
    assert m.time == pytest.approx(12.5)
    assert m.value("tension") == pytest.approx(5.0 + 4 + 0.02 * 12.5)
    h.mark(8, _snap(13.0), 0, "=cmd()", "nobody", by="Ben")
    h.mark(7, _snap(14.0), 0, "6 m/s", "nobody", by="Aiko")
    assert [x.number for x in h.marks(7)] == [1, 2] and len(h.marks()) == 3
    table = list(csv.reader(io.StringIO(rec.marks_csv(h.marks(), Words("en")))))
    head = ["mark", "note", "marked by", "time (s)", "kite", "flyer", "wind speed setting (m/s)"]
    assert table[0][:7] == head and table[0][7:] == rec.samples_header(Words("en"))[3:]
    assert [r[2] for r in table[1:]] == ["Aiko", "Ben", "Aiko"]
    assert [r[1] for r in table[1:]] == ["wind 3 m/s", "'=cmd()", "6 m/s"]  # never a formula
    tension = 7 + [q.key for q in rec.QUANTITIES].index("tension")
    assert float(table[1][tension]) == pytest.approx(m.value("tension"), abs=1e-3)
    assert h.remove_last_mark(7) is not None and [x.note for x in h.marks(7)] == ["wind 3 m/s"]


# ----------------------------------------------------------------------------- in the app


def _downloads(panel: Any) -> list[tuple[str, bytes]]:
    """(file name, bytes) of every file download queued for ``panel``'s browser from now on."""
    got: list[tuple[str, bytes]] = []
    parts: dict[str, list[bytes]] = {}
    names: dict[str, str] = {}
    conn = panel.client._websock_connection
    queue = conn.queue_message

    def spy(message: Any) -> None:
        if isinstance(message, viser._messages.FileTransferStartDownload):
            names[message.transfer_uuid] = message.filename
            parts[message.transfer_uuid] = []
        elif isinstance(message, viser._messages.FileTransferPart):
            parts[message.transfer_uuid].append(message.content)
            got.append((names[message.transfer_uuid], b"".join(parts[message.transfer_uuid])))
        queue(message)

    conn.queue_message = spy
    return got


def _rows(data: bytes) -> list[list[str]]:
    return list(csv.reader(io.StringIO(data.decode("utf-8-sig"))))


def test_downloads_go_to_the_asking_browser_and_the_host_gets_every_kite(app: App) -> None:
    host, pupil = connect_browsers(app, 2, seconds=60.0)
    app.panel.classroom.set_name(pupil, "Aiko")
    index = app.panel.add(pupil, "diamond", 20.0)
    recorder = app.panel.history
    pid = app.world.snapshot().kites[index].id
    assert wait_for(lambda: len(recorder.samples(pid)) > 10, 30.0)
    to_host = _downloads(app.panel._views[host])
    to_pupil = _downloads(app.panel._views[pupil])
    browser_sets(app, pupil, "data_download", True)
    assert len(to_pupil) == 1 and to_host == []
    name, data = to_pupil[0]
    assert name.endswith(".csv") and data.startswith(b"\xef\xbb\xbf")
    table = _rows(data)
    assert table[0][:3] == ["time (s)", "kite", "flyer"] and "line tension (N)" in table[0]
    assert {r[1] for r in table[1:]} == {str(index)} and {r[2] for r in table[1:]} == {"Aiko"}
    browser_sets(app, host, "data_download", True)
    assert len(to_host) == 1 and len(to_pupil) == 1
    kites = {r[1] for r in _rows(to_host[0][1])[1:]}
    assert kites == {str(k.index) for k in app.world.snapshot().kites} and len(kites) >= 2


def test_a_mark_takes_the_kites_values_now_and_survives_a_language_switch(app: App) -> None:
    (cid,) = connect_browsers(app, 1, seconds=60.0)
    assert wait_for(lambda: len(app.panel.history.kite_ids()) > 0, 20.0)
    app.world.pause(True)
    assert wait_for(lambda: app.world.snapshot().paused, 10.0)
    panel = app.panel._views[cid]
    browser_sets(app, cid, "data_note", "3 m/s")
    browser_sets(app, cid, "data_mark", True)
    (m,) = app.panel.history.marks(cid)
    snap = app.world.snapshot()
    view = snap.kites[app.world.own_kite(cid) or 0]
    assert m.note == "3 m/s" and m.wind_speed == pytest.approx(snap.settings.wind_speed)
    assert m.values == pytest.approx([q.of(view) for q in rec.QUANTITIES])
    assert "3 m/s" in panel.h["data_marks"].content
    old = panel.data
    panel.set_language("ja")
    assert panel.data is not old and panel.t.lang == "ja"
    assert panel.h["data_mark"].label == "いまの値をきろくする（マーク）"
    assert "3 m/s" in panel.h["data_marks"].content and "張力" in panel.h["data_marks"].content
    assert app.panel.history.marks(cid) == [m]
    got = _downloads(panel)
    browser_sets(app, cid, "data_download_marks", True)
    (_, data), *_ = got
    table = _rows(data)
    assert table[0][1] == "メモ" and table[1][1] == "3 m/s" and len(table) == 2
