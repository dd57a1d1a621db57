"""Record and replay (app.record.replay, app.record.html, app.gui.replay): the recorder keeps its
rate, its window and a bounded memory; a frame redraws what the scene needs; a scrub gives the
frame at that time and the speeds run at their pace; only the host starts and steers the replay
every screen sees; back to live draws the live sky again; the saved page holds the recording and
fetches nothing. (The page playing in Chromium from a file:// address: tests/e2e.)"""

from __future__ import annotations

import base64
import dataclasses
import gc
import re
import threading
from typing import Any

import msgspec
import numpy as np
import pytest
import viser
import zstandard

from app.i18n import Words
from app.record import html as page
from app.record import replay as rp
from app.server import App
from app.world import Settings, Snapshot, World
from tests.app.conftest import browser_sets, connect_browsers, wait_for

pytestmark = pytest.mark.timeout(180)


@pytest.fixture(scope="module")
def sky() -> Snapshot:
    """One real snapshot of a kite in the air (its views are copied and moved below)."""
    w = World(Settings())
    w.run_blocks(20)
    return w.snapshot()


def _at(snap: Snapshot, t: float, x: float | None = None) -> Snapshot:
    """``snap`` at world time ``t`` s, its kite's CG moved to x = ``x`` m (default: t)."""
    view = snap.kites[0]
    pos = np.array([t if x is None else x, 0.0, 20.0])
    return dataclasses.replace(snap, t=t, kites=(dataclasses.replace(view, pos=pos),))


def _feed(r: rp.Recorder, sky: Snapshot, t0: float, t1: float, fps: float = 60.0) -> float:
    t = t0
    while t < t1:
        r.feed(_at(sky, t))
        t += 1.0 / fps
    return t


# ----------------------------------------------------------------------------- the recorder


def test_the_recorder_keeps_its_rate_its_window_and_a_bounded_memory(sky: Snapshot) -> None:
    r = rp.Recorder(window_s=10.0, rate_hz=20.0)
    t = _feed(r, sky, 0.0, 5.0)  # 60 frames per simulated second
    clip = r.clip()
    assert clip is not None
    times = np.array([f.t for f in clip.frames])
    assert len(times) == pytest.approx(100, abs=2)  # 20 Hz, not every frame
    assert np.diff(times).min() >= 0.05 - 1.0 / 60.0 - 1e-9
    assert np.diff(times).mean() == pytest.approx(0.05, rel=0.02)
    # Past the window: the last 10 s only, in the same memory.
    t = _feed(r, sky, t, 30.0)
    full, n = r.nbytes, len(r)
    assert n == r.capacity and r.duration <= 10.0 + r.period
    t = _feed(r, sky, t, 90.0)
    assert len(r) == n and r.nbytes == full
    assert full < r.capacity * 2_000  # one kite's frame is about a kilobyte of arrays
    last = r.clip(2.0)
    assert last is not None and 2.0 - 0.05 <= last.duration <= 2.0 + 1e-9
    # A paused sky (the same time again) adds nothing; a reset sky's clock runs on, never back.
    for _ in range(10):
        r.feed(_at(sky, t))
    assert len(r) == n and r.clip() is not None
    before = r.clock
    r.feed(_at(sky, 0.5))
    r.feed(_at(sky, 0.6))
    assert r.clock == pytest.approx(before + 0.1)
    got = r.clip()
    assert got is not None and np.all(np.diff([f.t for f in got.frames]) > 0)
    # Stopped: what was kept stays and nothing is added.
    r.recording = False
    kept = r.clip()
    _feed(r, sky, 0.7, 5.0)
    assert r.clip() == kept
    with pytest.raises(ValueError, match="window_s"):
        rp.Recorder(window_s=0.0)


def test_a_frame_keeps_what_the_scene_draws(sky: Snapshot) -> None:
    view = sky.kites[0]
    frame = rp.Frame.of(sky, 3.0)
    back = frame.snapshot(serial=7)
    assert isinstance(back, Snapshot) and back.serial == 7 and back.t == sky.t
    v = back.kites[0]
    for name in ("pos", "quat", "hand", "vel", "launch", "lift", "aero_force", "string_pull"):
        np.testing.assert_allclose(getattr(v, name), getattr(view, name), rtol=1e-5, atol=1e-5)
    for name in ("tension", "bow", "area_ratio", "airspeed", "line_length"):
        assert getattr(v, name) == pytest.approx(getattr(view, name), rel=1e-5, abs=1e-6)
    assert v.kite is view.kite and v.settings is view.settings and v.id == view.id
    # The line as the scene draws it (resampled to its 32 segments, the ends exact); the tails
    # node for node.
    (line,) = v.string_pieces
    assert len(line) == rp.STRING_SEGMENTS + 1 < len(view.string)
    np.testing.assert_allclose(line[[0, -1]], view.string[[0, -1]], atol=1e-5)
    assert len(v.tails) == len(view.tails) > 0
    for a, b in zip(v.tails, view.tails, strict=True):
        np.testing.assert_allclose(a, b, atol=1e-5)
    from app import scene

    assert scene.STRING_RENDER_SEGMENTS == rp.STRING_SEGMENTS


# ----------------------------------------------------------------------------- the timeline


def test_a_scrub_gives_the_frame_at_that_time_and_the_speeds_their_pace(sky: Snapshot) -> None:
    r = rp.Recorder(window_s=20.0, rate_hz=20.0)
    _feed(r, sky, 100.0, 110.0)  # the kite's x is the world time
    clip = r.clip(8.0)
    assert clip is not None
    tl = rp.Timeline(clip)
    assert not tl.paused and tl.frame() is clip.frames[0]
    for at in (0.0, 1.0, 3.33, 7.9):
        tl.seek(at)
        f = tl.frame()
        assert tl.paused and at - 0.05 - 1e-9 <= f.t - clip.start <= at + 1e-9
        assert float(f.kites[0].vector("pos")[0]) == pytest.approx(f.sim_t, abs=1e-4)
    tl.seek(-5.0)
    assert tl.position == 0.0
    tl.seek(99.0)
    assert tl.position == clip.duration
    tl.advance(1.0)  # paused: no move
    assert tl.position == clip.duration
    tl.play()  # from the end: from the start again
    assert tl.position == 0.0 and not tl.paused
    for speed in rp.SPEEDS:
        tl.seek(1.0)
        tl.set_speed(speed)
        tl.play()
        tl.advance(2.0)  # wall seconds
        assert tl.position == pytest.approx(1.0 + 2.0 * speed)
    tl.advance(100.0)  # the end: stops there
    assert tl.position == clip.duration and tl.paused and tl.frame() is clip.frames[-1]
    with pytest.raises(ValueError, match="speed"):
        tl.set_speed(2.0)


# ----------------------------------------------------------------------------- in the app


def _notes(panel: Any) -> list[str]:
    """Catch the notifications shown on ``panel``'s browser (title: text)."""
    seen: list[str] = []
    panel.client.add_notification = lambda title, body, **kw: seen.append(f"{title}: {body}")
    return seen


def _drawn(app: App) -> np.ndarray:
    return np.asarray(app.scene.kites[0].frame.position, dtype=float)


def test_only_the_host_replays_to_every_screen_and_live_comes_back(app: App) -> None:
    host, pupil = connect_browsers(app, 2)
    replay = app.replay
    assert wait_for(lambda: replay.recorder.duration >= 3.0, 60.0)
    hp, pp = app.panel._views[host], app.panel._views[pupil]
    heard = _notes(pp)
    en = Words("en")
    # A pupil may not start, steer or end it: refused on the server, whatever the page sends.
    for call in (
        lambda: replay.last(2.0, by=pupil),
        lambda: replay.set_recording(False, by=pupil),
        lambda: replay.live(by=pupil),
    ):
        with pytest.raises(PermissionError):
            call()
    browser_sets(app, pupil, "replay_replay", None)
    assert not replay.active and heard[-1].endswith(en("replay.notes.host_only"))
    assert pp.h["replay_replay"].disabled and pp.h["replay_host_only"].visible
    assert not hp.h["replay_replay"].disabled and not hp.h["replay_host_only"].visible

    # The host replays the last 2 s: the sky pauses, every screen is told, the scene draws the
    # recording and the pupil's folder shows its state (its controls greyed out).
    browser_sets(app, host, "replay_seconds", 2.0)
    browser_sets(app, host, "replay_replay", None)
    assert replay.active and app.world.paused
    assert any(en("replay.notes.title") in h for h in heard)
    clip = replay._timeline.clip  # type: ignore[union-attr]
    assert 2.0 - 0.1 <= clip.duration <= 2.0 + 1e-9
    for key in ("replay_timeline", "replay_pause", "replay_speed", "replay_live"):
        assert pp.h[key].disabled and not hp.h[key].disabled, key
    with pytest.raises(PermissionError):
        replay.seek(1.0, by=pupil)
    # A scrub: the replay pauses there and the scene shows the frame of that moment.
    browser_sets(app, host, "replay_timeline", 1.0)
    st = replay.state()
    assert st.active and st.paused and st.position == pytest.approx(1.0)
    want = np.asarray(clip.at(1.0).kites[0].vector("pos"))
    assert wait_for(lambda: np.allclose(_drawn(app), want, atol=1e-4), 10.0)
    assert wait_for(lambda: "1.0 s" in str(pp.h["replay_state"].content), 5.0)
    # Slow: 0.5 × from there.
    browser_sets(app, host, "replay_speed", en("replay.speed_option", speed=0.5))
    browser_sets(app, host, "replay_pause", None)  # play
    st = replay.state()
    assert st.speed == 0.5 and not st.paused
    assert wait_for(lambda: replay.state().position >= 1.3, 10.0)
    assert not np.allclose(_drawn(app), want, atol=1e-4)
    # Back to live: the sky goes on and the scene follows the world again.
    browser_sets(app, host, "replay_live", None)
    assert not replay.active and not app.world.paused

    def follows() -> bool:
        return bool(np.allclose(_drawn(app), app.world.snapshot().kites[0].pos, atol=0.05))

    assert wait_for(follows, 10.0)
    assert heard[-1].endswith(en("replay.notes.ended"))

    # A program's replay (the API a fight's "last 10 s before the cut" uses); resuming the sky
    # in the Simulation folder ends it.
    replay.last(1.0)
    assert replay.active and app.world.paused
    app.world.pause(False)
    assert wait_for(lambda: not replay.active, 5.0)
    assert wait_for(follows, 10.0)


def _recording(html: str) -> dict[str, Any]:
    """The recording inlined in a saved page (viser's embed format: base64 of an 8-byte size
    and zstd of an 8-byte msgpack length, msgpack, binary buffers)."""
    m = re.search(r'window\.__VISER_EMBED_DATA__="([A-Za-z0-9+/=]+)"', html)
    assert m is not None, "no inlined recording"
    raw = base64.b64decode(m.group(1))
    size = int.from_bytes(raw[:8], "little")
    inner = zstandard.ZstdDecompressor().decompress(raw[8:], max_output_size=size)
    n = int.from_bytes(inner[:8], "little")
    return msgspec.msgpack.decode(inner[8 : 8 + n])


def test_the_saved_page_holds_the_recording_and_fetches_nothing(app: App) -> None:
    (cid,) = connect_browsers(app, 1)
    panel = app.panel._views[cid]
    assert wait_for(lambda: app.replay.recorder.duration >= 2.5, 60.0)
    sent: list[tuple[str, bytes]] = []
    panel.client.send_file_download = lambda name, content, *a, **kw: sent.append((name, content))
    browser_sets(app, cid, "replay_seconds", 5.0)
    app.replay.recorder.recording = False  # the file's clip is what is kept now
    clip = app.replay.recorder.clip(5.0)
    assert clip is not None

    def servers() -> int:
        gc.collect()
        return sum(isinstance(o, viser.ViserServer) for o in gc.get_objects())

    threads, before = threading.active_count(), servers()
    browser_sets(app, cid, "replay_save", None)
    ((name, content),) = sent
    # The private server that drew the file is gone: its threads and itself.
    assert wait_for(lambda: threading.active_count() <= threads, 10.0)
    assert servers() == before
    assert name.startswith("takoage-replay-") and name.endswith(".html")
    text = content.decode("utf-8")
    assert f"<title>{Words('en')('replay.html.title')}</title>" in text
    # Nothing to fetch: no http(s) or ws(s) address but the SVG namespace of viser's icon.
    urls = set(re.findall(r"(?:https?|wss?)://[^\s\"'<>)`]*", text))
    assert urls <= {"http://www.w3.org/2000/svg"}, urls
    doc = _recording(text)
    assert doc["durationSeconds"] == pytest.approx(clip.duration, abs=0.2)
    moves = [
        m[1]["position"]
        for m in doc["messages"]
        if m[1]["type"] == "SetPositionMessage" and m[1]["name"] == "/kite"
    ]
    assert len(moves) >= len(clip.frames) - 2
    np.testing.assert_allclose(moves[-1], clip.frames[-1].kites[0].vector("pos"), atol=1e-4)
    assert any(m[1]["type"] == "GlbMessage" for m in doc["messages"])  # the painted sail


def test_the_camera_of_the_page_frames_every_position_of_the_clip(sky: Snapshot) -> None:
    r = rp.Recorder(window_s=20.0, rate_hz=20.0)
    t = 0.0
    for i in range(100):  # a kite that swoops 20 m across
        view = sky.kites[0]
        x = view.pos + np.array([0.0, 20.0 * i / 99.0, 0.0])
        r.feed(dataclasses.replace(sky, t=t, kites=(dataclasses.replace(view, pos=x),)))
        t += 0.05
    clip = r.clip()
    assert clip is not None
    pos, look = page.fit_camera(clip, 75.0, 1.6)
    axis = (look - pos) / np.linalg.norm(look - pos)
    for f in clip.frames:
        p = np.asarray(f.kites[0].vector("pos")) - pos
        angle = np.degrees(np.arccos(p @ axis / np.linalg.norm(p)))
        assert angle <= 0.5 * 75.0, angle
    assert pos[2] >= 1.0
