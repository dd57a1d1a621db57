"""Record and replay for a class: the sky's last minutes replayed on every screen, and saved as a
web page that plays anywhere.

One :class:`ClassReplay` per world (made by app.gui.panel.ControlPanel, fed by the publishing
thread of app.server) holds the recorder (app.record.replay.Recorder, always on unless the host
stops it) and the replay every browser sees; each browser's :class:`ReplayFolder` (the *Record
and replay* folder) shows its state and calls it. The API a program uses (a later issue replays
"the last 10 s before a line was cut" to everyone)::

    replay = control.replay
    replay.last(10.0)            # every screen replays the last 10 s (by=None: the server)
    replay.set_speed(0.5); replay.seek(3.0); replay.play(); replay.pause()
    replay.live()                # back to the live sky

While a replay runs the publisher draws its frames instead of the world's (:meth:`draw`, which
also drives every browser's camera rig, so the camera follows the recorded kite), and **the
physics is paused** (World.pause): a class watching a replay flies no kite it cannot see, and
*Back to live* goes on from the very moment the replay began, as a teacher who stopped the
class expects. A sky that was already paused stays paused after it. Resuming the sky during a
replay (the host's *Pause* box in *Simulation*) ends the replay: the live sky is what is moving.
The read-outs, plots and Data out keep the live (paused) sky's figures.

Who may do what: only the host (``Classroom.may_control``) starts, scrubs, pauses, speeds, stops
and ends a replay or the recording (a PermissionError otherwise, checked here, whatever a page
sends); every browser sees the replay's state in its folder. Anyone may *Save replay (HTML)*:
one file (app.record.html) sent to the asking browser only: the replay running now, else the
last *Replay length* seconds. One file is made at a time (a few seconds of one core).

Every word comes from the ``replay`` catalogue (app/i18n/messages/<lang>/replay.toml) in each
browser's own ``panel.t``.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import viser

from app import camera
from app.gui.folder import PanelFolder
from app.gui.notes import notify
from app.i18n import Words
from app.record.replay import RATE_HZ, SPEEDS, WINDOW_S, Clip, Recorder, Timeline

if TYPE_CHECKING:
    from app.gui.panel import ControlPanel
    from app.world import Snapshot

KEY = "replay_"
"""Prefix of this folder's widget keys in the browser panel's handle dict."""
DEFAULT_SECONDS = 20.0
"""s the *Replay length* slider starts at."""
SECONDS_STEP = 1.0
"""s per step of the *Replay length* slider (it starts at one step)."""
BANNER_ABOVE = 0.7
"""The scene's "replay" label stands this many of the first kite's sizes (its larger side)
above its CG: just over the kite, where every camera preset that frames it shows it."""
TOUCH_HOLD = 1.0
"""s the timeline slider this browser moved is not overwritten by the replay's position."""


class BusyError(RuntimeError):
    """Another replay file is being made."""


@dataclass(frozen=True)
class ReplayState:
    """What every folder shows. active: a replay is on every screen; position, duration: s into
    it and its length; speed: ×; paused; recording: the recorder is on; kept: s recorded."""

    active: bool
    position: float
    duration: float
    speed: float
    paused: bool
    recording: bool
    kept: float


class ClassReplay:
    """The recorder and the replay every browser of ``control``'s world sees (module
    docstring). Thread-safe: :meth:`feed` and :meth:`draw` from the publishing thread, the rest
    from viser's callbacks or a program. ``by``: the asking browser's client id (None: the
    server, which always may). clock: wall seconds (monotonic; tests pass their own)."""

    def __init__(
        self,
        control: ControlPanel,
        recorder: Recorder | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.control = control
        self.world = control.world
        self.recorder = recorder or Recorder(WINDOW_S, RATE_HZ)
        self._clock = clock
        self._lock = threading.RLock()
        self._saving = threading.Lock()
        self._timeline: Timeline | None = None
        self._wall = 0.0  # clock at the last draw
        self._was_paused = False  # the sky's pause before the replay paused it
        self._serial = 0
        self._paintings: dict[int, tuple[Any, str]] = {}  # kite id -> the scene's own painting
        self._label: Any = None  # the scene's "replay" label while a replay is on
        self._label_text = ""

    # ------------------------------------------------------------------ the recording

    def feed(self, snap: Snapshot) -> bool:
        """A published snapshot (every frame): a frame of it is kept if one is due."""
        return self.recorder.feed(snap)

    def set_recording(self, on: bool, by: int | None = None) -> None:
        """Stop the recorder (what it kept stays: nothing new pushes it out) or start it again."""
        self._may(by)
        self.recorder.recording = bool(on)
        self._changed()

    # ------------------------------------------------------------------ the class replay

    def _may(self, by: int | None) -> None:
        if not self.control.classroom.may_control(by):
            raise PermissionError("only the host controls the replay")

    @property
    def active(self) -> bool:
        """Whether every screen shows a replay now."""
        with self._lock:
            return self._timeline is not None

    def state(self) -> ReplayState:
        with self._lock:
            tl = self._timeline
            r = self.recorder
            if tl is None:
                return ReplayState(False, 0.0, 0.0, 1.0, False, r.recording, r.duration)
            return ReplayState(
                True, tl.position, tl.duration, tl.speed, tl.paused, r.recording, r.duration
            )

    def last(self, seconds: float, by: int | None = None, speed: float = 1.0) -> Clip:
        """Every screen replays the sky's last ``seconds`` s from its start at ``speed`` ×; the
        sky pauses until :meth:`live`. Returns the clip. LookupError: nothing recorded yet."""
        self._may(by)
        clip = self.recorder.clip(seconds)
        if clip is None:
            raise LookupError("nothing recorded yet")
        timeline = Timeline(clip, speed)
        with self._lock:
            if self._timeline is None:
                self._was_paused = self.world.paused
                self._paintings = self._own_paintings()
            self.world.pause(True)
            self._timeline = timeline
            self._wall = self._clock()
        self.control.nudge()
        self._tell("replay.notes.started", seconds=clip.duration)
        self._changed()
        return clip

    def _own_paintings(self) -> dict[int, tuple[Any, str]]:
        """The paintings browsers picked or uploaded for the live kites (KiteScene keeps them
        by kite id and forgets one whose kite leaves its drawing, as a replayed frame without
        that kite does): restored by :meth:`live`."""
        own = getattr(self.control.scene, "_own_painting", None)
        return dict(own) if isinstance(own, dict) else {}

    def _edit(self, by: int | None, fn: Callable[[Timeline], None]) -> None:
        self._may(by)
        with self._lock:
            tl = self._timeline
            if tl is None:
                raise LookupError("no replay is on")
            tl.advance(self._clock() - self._wall)
            self._wall = self._clock()
            fn(tl)
        self.control.nudge()
        self._changed()

    def pause(self, by: int | None = None) -> None:
        self._edit(by, lambda tl: tl.pause())

    def play(self, by: int | None = None) -> None:
        self._edit(by, lambda tl: tl.play())

    def seek(self, position: float, by: int | None = None) -> None:
        """Go to ``position`` s into the replay and pause there (a scrub)."""
        self._edit(by, lambda tl: tl.seek(position))

    def set_speed(self, speed: float, by: int | None = None) -> None:
        """Replay at ``speed`` × (one of app.record.replay.SPEEDS)."""
        if not any(math.isclose(float(speed), s) for s in SPEEDS):
            raise ValueError(f"speed must be one of {SPEEDS}, got {speed}")
        self._edit(by, lambda tl: tl.set_speed(speed))

    def live(self, by: int | None = None) -> None:
        """Every screen shows the live sky again; the sky goes on (unless it was paused before
        the replay). Nothing if no replay is on."""
        self._may(by)
        if not self._end(resume=True):
            return
        self._tell("replay.notes.ended")

    def _end(self, resume: bool) -> bool:
        """End the replay (``resume``: the sky's pause as it was before it); whether one was on.
        The live sky is drawn at once and the browsers' own paintings put back."""
        with self._lock:
            if self._timeline is None:
                return False
            self._timeline = None
            if resume:
                self.world.pause(self._was_paused)
            paintings, self._paintings = self._paintings, {}
            self._banner(None, 0.0, 0.0)
        scene = self.control.scene
        snap = self.world.snapshot()
        try:
            scene.update(snap)
            now = self._own_paintings()
            for view in snap.kites:
                if view.id in paintings and view.id not in now:
                    rgb, name = paintings[view.id]
                    scene.set_painting(rgb, name, view.index)
        except Exception:  # the next published frame draws the live sky anyway
            pass
        self.control.nudge()
        self._changed()
        return True

    def draw(self) -> bool:
        """One frame of the replay (from the publishing thread, at the frame rate): the scene
        draws the frame at the replay's position and every browser's camera follows its kite.
        False (nothing drawn) when no replay is on; a sky resumed meanwhile ends it."""
        with self._lock:
            tl = self._timeline
            if tl is None:
                return False
            if not self.world.paused:
                resumed = True
            else:
                resumed = False
                now = self._clock()
                tl.advance(now - self._wall)
                self._wall = now
                self._serial += 1
                snap = tl.frame().snapshot(self._serial)
                at, duration = tl.position, tl.duration
        if resumed:
            self._end(resume=False)
            self._tell("replay.notes.ended")
            return False
        self.control.scene.update(snap)
        self._banner(snap, at, duration)
        live = self.world.snapshot()
        for panel in self.control.panels():
            try:
                own = self.world.own_kite(panel.cid)
                kid = live.kites[own].id if own is not None and own < len(live.kites) else None
                index = next((v.index for v in snap.kites if v.id == kid), 0)
                camera.drive(panel.client, panel.rig, snap, index)
            except Exception:  # the browser may have just gone
                pass
        return True

    def _banner(self, snap: Snapshot | None, at: float, duration: float) -> None:
        """The label over the first kite that says every screen shows a replay (in the
        server's language: the scene is one for every browser), or none (``snap`` None)."""
        label = self._label
        if snap is None or not snap.kites:
            self._label = None
            if label is not None:
                try:
                    label.remove()
                except Exception:  # already gone
                    pass
            return
        # The scene's own words (one scene for every browser: the server's language).
        t = getattr(self.control.scene, "t", None) or Words(getattr(self.control, "lang", "en"))
        text = t("replay.scene.label", at=at, duration=duration)
        kite = snap.kites[0]
        above = BANNER_ABOVE * max(float(kite.kite.span), float(kite.kite.height))
        x, y, z = (float(v) for v in kite.pos + np.array([0.0, 0.0, above]))
        where = (x, y, z)
        if label is None:
            self._label = self.control.server.scene.add_label(
                "/replay/label", text, position=where, anchor="bottom-center"
            )
            self._label_text = text
            return
        label.position = where
        if text != self._label_text:
            label.text = text
            self._label_text = text

    # ------------------------------------------------------------------ the file

    def save(self, seconds: float | None, t: Words) -> tuple[str, bytes]:
        """(file name, UTF-8 HTML) of the replay running now, else of the last ``seconds`` s
        (None: all kept), in ``t``'s words. LookupError: nothing recorded; BusyError: another
        file is being made."""
        with self._lock:
            clip = self._timeline.clip if self._timeline is not None else None
        if clip is None:
            clip = self.recorder.clip(seconds)
        if clip is None:
            raise LookupError("nothing recorded yet")
        if not self._saving.acquire(blocking=False):
            raise BusyError("a replay file is being made")
        try:
            from app.record.html import replay_html

            when = time.strftime("%Y-%m-%d %H:%M")
            text = replay_html(
                clip,
                t("replay.html.title"),
                t("replay.html.caption", seconds=clip.duration, when=when),
                paintings=self._paintings_of(clip),
                terrain=self._terrain_of(clip),
                words=t,
                name_of=lambda cid: self.control.classroom.name(cid, t),
            )
        finally:
            self._saving.release()
        return f"takoage-replay-{time.strftime('%Y%m%d-%H%M%S')}.html", text.encode("utf-8")

    def _paintings_of(self, clip: Clip) -> dict[int, tuple[Any, str]]:
        """kite id -> (RGB, name) of what each kite of the live sky wears now."""
        out: dict[int, tuple[Any, str]] = {}
        for view in self.world.snapshot().kites:
            name = self.control.design_of(view.index)
            if name is None:
                continue
            try:
                out[view.id] = (self.control.painting(name), name)
            except Exception:  # a painting gone: the kite wears the scene's default
                continue
        return out

    def _terrain_of(self, clip: Clip) -> tuple[str, Any, float]:
        """The ground the physics flew over at the clip's start, as its snapshot carries it."""
        snap = clip.frames[0].snapshot()
        return snap.ground_name, snap.ground, snap.ground_heading_deg

    # ------------------------------------------------------------------ every browser

    def _tell(self, key: str, **values: Any) -> None:
        for panel in self.control.panels():
            notify(panel.client, panel.t("replay.notes.title"), panel.t(key, **values))

    def _changed(self) -> None:
        for panel in self.control.panels():
            folder = getattr(panel, "replay", None)
            if folder is not None:
                try:
                    folder.refresh()
                except Exception:  # the browser may have just gone
                    pass


def speed_label(speed: float, t: Words) -> str:
    return t("replay.speed_option", speed=speed)


class ReplayFolder(PanelFolder):
    """The *Record and replay* folder of ``panel`` (build it inside that folder), in the
    panel's language. :meth:`refresh` (from BrowserPanel.sync, and after every change) shows
    the replay's state and greys out what this browser may not use; it sends only what
    changed."""

    KEY = KEY

    def setup(self) -> None:
        self.replay: ClassReplay = self.panel.owner.replay
        self._touched = -math.inf  # when this browser last moved the timeline

    # ------------------------------------------------------------------ layout

    def _build(self) -> None:
        g = self.client.gui
        h = self.h
        t = self.t
        r = self.replay.recorder
        h["about"] = g.add_markdown(t("replay.about", window=r.window_s, rate=r.rate_hz))
        h["state"] = g.add_markdown("")
        h["host_only"] = g.add_markdown(t("replay.host_only"))
        h["record"] = g.add_button(
            t("replay.stop"), icon=viser.Icon.PLAYER_RECORD, hint=t("replay.record_hint")
        )
        top = max(SECONDS_STEP, r.window_s)
        h["seconds"] = g.add_slider(
            t("replay.seconds"), SECONDS_STEP, top, SECONDS_STEP, min(DEFAULT_SECONDS, top)
        )
        h["replay"] = g.add_button(
            t("replay.replay", seconds=min(DEFAULT_SECONDS, top)),
            icon=viser.Icon.HISTORY,
            hint=t("replay.replay_hint"),
        )
        h["timeline"] = g.add_slider(
            t("replay.timeline"), 0.0, 1.0, 0.05, 0.0, hint=t("replay.timeline_hint")
        )
        h["pause"] = g.add_button(t("replay.pause"), icon=viser.Icon.PLAYER_PAUSE)
        self._speeds = {speed_label(s, t): s for s in SPEEDS}
        h["speed"] = g.add_dropdown(
            t("replay.speed"), tuple(self._speeds), initial_value=speed_label(1.0, t)
        )
        h["live"] = g.add_button(
            t("replay.live"), icon=viser.Icon.PLAYER_TRACK_NEXT, hint=t("replay.live_hint")
        )
        h["save"] = g.add_button(
            t("replay.save"), icon=viser.Icon.DOWNLOAD, hint=t("replay.save_hint")
        )

    def _wire(self) -> None:
        h = self.h
        rp = self.replay
        h["record"].on_click(
            self._guard(lambda: rp.set_recording(not rp.recorder.recording, self.cid))
        )
        h["replay"].on_click(self._guard(lambda: rp.last(self.seconds, self.cid)))
        h["pause"].on_click(self._guard(self._toggle_pause))
        h["timeline"].on_update(self._guard(self._scrub))
        h["speed"].on_update(self._guard(self._speed))
        h["live"].on_click(self._guard(lambda: rp.live(self.cid)))
        h["save"].on_click(self._guard(self.save))
        h["seconds"].on_update(self._guard(self.refresh))

    def _guard(self, fn: Callable[[], Any]) -> Callable[[Any], None]:
        """A callback running ``fn()`` for this browser's own events; a refusal or an error is a
        notification in its words."""

        def cb(event: Any) -> None:
            if getattr(event, "client_id", None) is None:
                return  # the server set the widget: not this browser's doing
            t = self.t
            try:
                fn()
            except PermissionError:
                notify(self.client, t("replay.notes.title"), t("replay.notes.host_only"))
                self.refresh()
            except LookupError:
                notify(self.client, t("replay.notes.title"), t("replay.notes.nothing"))
            except BusyError:
                notify(self.client, t("replay.notes.title"), t("replay.notes.busy"))
            except Exception as e:  # a callback must never crash viser's pool
                notify(
                    self.client,
                    t("replay.notes.title"),
                    t("replay.notes.failed", reason=self.panel.owner.error_text(e, t)),
                    error=True,
                )

        return cb

    @property
    def seconds(self) -> float:
        """s the *Replay length* slider asks for."""
        return float(self.h["seconds"].value)

    # ------------------------------------------------------------------ actions

    def _toggle_pause(self) -> None:
        st = self.replay.state()
        if not st.active:
            raise LookupError("no replay is on")
        if st.paused:
            self.replay.play(self.cid)
        else:
            self.replay.pause(self.cid)

    def _scrub(self) -> None:
        self._touched = time.monotonic()
        st = self.replay.state()
        if st.active:
            self.replay.seek(float(self.h["timeline"].value), self.cid)

    def _speed(self) -> None:
        speed = self._speeds.get(str(self.h["speed"].value))
        if speed is not None and self.replay.state().active:
            self.replay.set_speed(speed, self.cid)

    def save(self) -> None:
        """Send the replay file to this browser."""
        name, data = self.replay.save(self.seconds, self.t)
        self.client.send_file_download(name, data, save_immediately=True)

    # ------------------------------------------------------------------ refresh

    def refresh(self) -> None:
        """The replay's state, the timeline and which buttons this browser may use."""
        t = self.t
        st = self.replay.state()
        host = self.panel.owner.classroom.may_control(self.cid)
        if st.active:
            how = t("replay.state.paused") if st.paused else t("replay.state.playing")
            text = t(
                "replay.state.replaying",
                at=st.position,
                duration=st.duration,
                speed=speed_label(st.speed, t),
                how=how,
            )
        elif st.kept <= 0:
            text = t("replay.state.nothing")
        elif st.recording:
            text = t("replay.state.recording", kept=st.kept, window=self.replay.recorder.window_s)
        else:
            text = t("replay.state.stopped", kept=st.kept)
        self._show("state", "content", text)
        self._show("host_only", "visible", not host)
        self._show("record", "label", t("replay.stop") if st.recording else t("replay.record"))
        self._show("replay", "label", t("replay.replay", seconds=self.seconds))
        self._show("pause", "label", t("replay.play") if st.paused else t("replay.pause"))
        icon = viser.Icon.PLAYER_PLAY if st.paused else viser.Icon.PLAYER_PAUSE
        self._show("pause", "icon", icon)
        top = max(round(st.duration, 2), 0.05)
        self._show("timeline", "max", top)
        if time.monotonic() - self._touched >= TOUCH_HOLD:
            at = min(round(st.position / 0.05) * 0.05, top)
            if self.h["timeline"].value != at:
                self.h["timeline"].value = at
        self._show("speed", "value", speed_label(st.speed, t))
        for key in ("record", "replay"):
            self._show(key, "disabled", not host)
        for key in ("timeline", "pause", "speed", "live"):
            self._show(key, "disabled", not host or not st.active)
