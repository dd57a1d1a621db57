"""The control panels of one shared world: a :class:`~app.gui.browser.BrowserPanel` per browser,
the classroom policy for kites (take, remove, launch, give), paintings (shipped and uploaded), the
hotkeys, the camera presets and the measurement of what each browser really draws.

Callbacks never touch the physics state: they call :class:`app.world.World` methods, which queue
the change for the next block boundary. A bad value or upload becomes a notification.

What a browser draws: the server streams scene updates at its own rate (``App.fps``), but a slow
browser (software WebGL on a school laptop) draws far fewer. Each browser runs a few lines of
JavaScript that count its animation frames and keep the rate in its localStorage; a thread here
reads it every ``VIEWER_POLL`` s, so the read-out shows both figures under their own names.
"""

from __future__ import annotations

import base64
import threading
from pathlib import Path
from typing import Any

import numpy as np
import viser

from app import camera
from app import scene as scene_mod
from app.gui import access, plots
from app.gui import format as fmt
from app.gui.browser import REEL_STEP, BrowserPanel
from app.gui.classroom import Classroom
from app.gui.fight import FightPanel
from app.gui.lesson import LessonRun, apply_link
from app.gui.notes import notify
from app.gui.replay import ClassReplay
from app.i18n import Words, pick
from app.i18n.errors import error_text
from app.lessons import Lesson
from app.record.history import KiteHistory
from app.world import World

LIGHT_FPS = (20.0, 30.0)
"""frames/s a browser draws below which its panel turns light by itself, and above which it turns
back (the gap keeps it from flickering between the two)."""
LIGHT_EVERY = 4
"""A light browser's read-outs and camera follow every LIGHT_EVERY-th scene frame."""
VIEWER_POLL = 2.0
"""s between readings of each browser's drawn frame rate."""
FPS_KEY = "takoage.fps"
NAME_KEY = "takoage.name"
QUERY_KEY = "takoage.query"
"""localStorage key of the query of the address a browser opened (a lesson link, app.lessons)."""
LANG_KEY = "takoage.lang"
"""localStorage key of the browser's language: ?lang in its address, its own choice in the panel,
else navigator.language (written by PAGE_SCRIPT; app.i18n.pick reads it)."""
FONT = Path(__file__).resolve().parents[2] / "assets" / "fonts" / "takoage-cjk.otf"
"""The CJK glyphs the page shows (the title's 凧揚げ and every character of the Japanese catalogues,
assets/fonts/make_font.py), for browsers without a CJK font; used for U+3000–U+FFEF only."""

#: Run once in each browser. (1) Counts requestAnimationFrame callbacks (one per drawn frame) over
#: about a second and keeps the rate in localStorage under viser's key prefix, where
#: ClientHandle.local_storage reads it. (2) Adds the shipped CJK glyphs as a font used only for
#: their code points (unicode-range), in front of the page's own font stack.
PAGE_SCRIPT = """
(function () {
  if (window.__takoage) return;
  window.__takoage = true;
  var KEY = "takoage.fps", n = 0, t0 = performance.now();
  function tick(t) {
    n += 1;
    if (t - t0 >= 1000) {
      try { localStorage.setItem("viser-user:" + KEY, String(n * 1000 / (t - t0))); } catch (e) {}
      n = 0; t0 = t;
    }
    requestAnimationFrame(tick);
  }
  requestAnimationFrame(tick);
  try {
    var asked = new URLSearchParams(window.location.search).get("lang");
    var kept = localStorage.getItem("viser-user:takoage.lang.chosen");
    var lang = asked || kept || navigator.language || "";
    localStorage.setItem("viser-user:takoage.lang", lang);
    localStorage.setItem("viser-user:takoage.query", window.location.search || "");
  } catch (e) {}
ACCESS_PART
  var font = "FONT_DATA";
  if (font) {
    var style = document.createElement("style");
    style.textContent = "@font-face { font-family: 'takoage-cjk'; src: url(data:font/otf;base64,"
      + font + ") format('opentype'); unicode-range: U+3000-FFEF; }";
    document.head.appendChild(style);
    var body = document.body, stack = getComputedStyle(body).fontFamily;
    body.style.fontFamily = "'takoage-cjk', " + stack;
  }
})();
"""


def browser_language(server: Any, client: Any) -> str | None:
    """The first language of browser ``client``'s Accept-Language header ("ja-JP,ja;q=0.9" ->
    "ja-JP"), read from viser's websocket connection; None when there is none or viser keeps it
    elsewhere."""
    try:
        conn = server._websock_server._live_connections[client.client_id]
        header = conn.request.headers.get("Accept-Language", "")
    except Exception:
        return None
    first = str(header).split(",")[0].split(";")[0].strip()
    return first or None


def light_by_itself(drawn_fps: float | None, light: bool) -> bool:
    """Whether a browser drawing ``drawn_fps`` frames/s (None: not measured yet) is light, given
    it was ``light`` (LIGHT_FPS: on below the first, off above the second)."""
    if drawn_fps is None:
        return light
    if drawn_fps < LIGHT_FPS[0]:
        return True
    if drawn_fps > LIGHT_FPS[1]:
        return False
    return light


def page_script() -> str:
    """PAGE_SCRIPT with the shipped font inlined (none if the file is missing)."""
    try:
        data = base64.b64encode(FONT.read_bytes()).decode("ascii")
    except OSError:
        data = ""
    return PAGE_SCRIPT.replace("ACCESS_PART", access.PAGE_PART).replace("FONT_DATA", data)


def send_page_script(client: Any, script: str) -> None:
    """Run :func:`page_script`'s ``script`` in browser ``client`` (nothing with an old viser
    that lacks the message: the browser keeps its own fonts)."""
    try:
        client._websock_connection.queue_message(
            viser._messages.RunJavascriptMessage(source=script)
        )
    except Exception:
        pass


class ControlPanel:
    """Every browser's panel for ``world`` on ``server``; ``classroom`` decides who controls the
    sky; ``scene`` (app.scene.KiteScene) owns paintings, overlays and the hand markers.

    Call :meth:`on_frame` from the publishing thread for every frame sent, :meth:`sync` a few
    times a second and :meth:`refresh_plots` about twice a second; :meth:`stop` ends the viewer
    thread.
    """

    camera_presets = camera.PRESETS

    def __init__(
        self,
        server: viser.ViserServer,
        world: World,
        classroom: Classroom,
        scene: scene_mod.KiteScene,
        fight: bool = False,
        lang: str = "en",
        lesson: Lesson | None = None,
    ) -> None:
        self.server = server
        #: The server's language (app.i18n code): a browser's panel starts in it.
        self.lang = lang
        #: The lesson file the class follows (takoage serve --lesson) and its step.
        self.lesson = LessonRun(lesson)
        self._frames = 0  # scene frames seen (a light browser follows every LIGHT_EVERY-th)
        self.world = world
        self.classroom = classroom
        self.scene = scene
        self._lock = threading.RLock()
        self._views: dict[int, BrowserPanel] = {}
        self._uploads: dict[str, np.ndarray] = {}
        self._last_controller: int | None = None
        self._script = page_script()
        #: Called after every player input (set by app.server.App to publish its effect at once).
        self.nudge: Any = lambda: None
        self.sent_fps = 0.0  # scene updates per second the publisher sends (set by App)
        #: The device endpoint (app.device.hub.DeviceHub), or None: set by app.server.App.
        self.devices: Any = None
        #: Every kite's last minutes and each browser's marks (app.record; the Data out folder).
        self.history = KiteHistory()
        self._sky_t = float("-inf")  # s: the sky's clock at the last frame (on_frame)
        #: The sky's last minutes and the replay every browser sees (app.gui.replay; fed by
        #: app.server.App, drawn by it instead of the world while a replay is on).
        self.replay = ClassReplay(self)
        #: (client id, kite index) of every refused hand drag (the last 100), for tests and logs.
        from collections import deque

        self.refused: deque[tuple[int | None, int]] = deque(maxlen=100)
        #: The fight (lobby, scoreboard, rounds) every browser's Fight folder shows; ``fight``
        #: opens that folder expanded (takoage serve --fight).
        self.fight = FightPanel(self, open=fight)
        gui = server.gui
        gui.configure_theme(control_width="medium", dark_mode=False, show_share_button=False)

        # Hotkeys (the command palette, one for the server: in its language): tug and reel act on
        # the asking browser's own kite.
        t = Words(lang)
        for label, hot, fn in (
            ("tug", "T", lambda i, by: world.tug(i, by=by)),
            ("reel_in", "I", lambda i, by: world.reel(-REEL_STEP, i, by=by)),
            ("let_out", "O", lambda i, by: world.reel(REEL_STEP, i, by=by)),
        ):
            cmd = gui.add_command(t(f"panel.commands.{label}"), hotkey=hot)  # type: ignore[arg-type]
            cmd.on_trigger(self._steer(fn))
        cmd = gui.add_command(t("panel.commands.reset"), hotkey="R")  # type: ignore[arg-type]
        cmd.on_trigger(self._host(lambda: world.reset()))
        access.add_keys(self, t)

        scene.on_hand_drag = self._hand_drag
        # The hand labels are one scene for every browser: in the scene's (the server's) words.
        scene.name_of = lambda cid: classroom.name(cid, scene.t)
        scene.words_of = self.words
        self.initial_camera()
        classroom.listeners.append(self.refresh_roles)
        server.on_client_connect(self._connect)
        server.on_client_disconnect(self._disconnect)
        self._stop = threading.Event()
        self._viewer_thread = threading.Thread(
            target=self._poll_viewers, name="takoage-viewers", daemon=True
        )
        self._viewer_thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._viewer_thread.join(VIEWER_POLL + 2.0)

    # ------------------------------------------------------------------ guards

    def _steer(self, fn: Any) -> Any:
        """Run ``fn(kite_index, by)`` on the asking browser's own kite (the server: kite 0)."""

        def cb(event: Any) -> None:
            cid = event.client_id
            index = 0 if cid is None else self.world.own_kite(cid)
            t = self.words(cid)
            if index is None:
                notify(event.client, t("panel.notes.no_kite"), t("panel.notes.no_kite_body"))
                return
            try:
                fn(index, cid)
                self.nudge()
            except Exception as e:  # a refused or bad input must never crash a callback
                notify(
                    event.client, t("panel.notes.not_applied"), self.error_text(e, t), error=True
                )

        return cb

    def _host(self, fn: Any) -> Any:
        def cb(event: Any) -> None:
            t = self.words(event.client_id)
            if not self.classroom.may_control(event.client_id):
                notify(event.client, t("panel.notes.spectating"), t("panel.notes.host_only"))
                return
            try:
                fn()
            except Exception as e:
                notify(
                    event.client, t("panel.notes.not_applied"), self.error_text(e, t), error=True
                )

        return cb

    def _hand_drag(self, index: int, event: Any) -> None:
        """A drag of kite ``index``'s hand marker: only its owner moves it (checked here and again
        by World.set_hand)."""
        cid = event.client_id
        t = self.words(cid)
        try:
            self.world.set_hand(np.asarray(event.end_position, dtype=float), index, by=cid)
            self.nudge()
        except PermissionError as e:
            self.refused.append((cid, index))
            if event.phase == "start":
                notify(event.client, t("panel.notes.not_your_kite"), self.error_text(e, t))
        except ValueError as e:
            notify(event.client, t("panel.notes.hand"), self.error_text(e, t), error=True)

    # ------------------------------------------------------------------ browsers

    def _connect(self, client: Any) -> None:
        # The browser's own language from its Accept-Language header, so its panel is built in
        # it at once (a link's ?lang, read from the page later, may still change it).
        panel = BrowserPanel(
            self, client, pick(None, browser_language(self.server, client), self.lang)
        )
        self.classroom.join(client.client_id)  # the first browser controls and flies kite 0
        with self._lock:
            self._views[client.client_id] = panel
        send_page_script(client, self._script)  # without it the read-out says "measuring…"
        self.refresh_roles()

    def _disconnect(self, client: Any) -> None:
        with self._lock:
            self._views.pop(client.client_id, None)
        forget = getattr(self.scene, "forget_client", None)
        if forget is not None:
            forget(client.client_id)
        try:  # its fighting kite (and computer opponents) leave with it
            self.fight.leave(client.client_id)
        except Exception:
            pass
        self.world.release(client.client_id)
        self.classroom.leave(client.client_id)

    def error_text(self, error: BaseException, t: Words) -> str:
        """A refusal's words (an exception's message) in ``t``'s language; a browser it names
        ("kite 1 is flown by browser 3") by the name the class knows it by, in those words."""
        return error_text(error, t, lambda cid: self.classroom.name(cid, t))

    def words(self, cid: int | None) -> Words:
        """Browser ``cid``'s words (the server's language for the server or a browser gone)."""
        with self._lock:
            panel = self._views.get(cid) if cid is not None else None
        return panel.t if panel is not None else Words(self.lang)

    def remember_language(self, panel: BrowserPanel, lang: str) -> None:
        """Keep a browser's own choice of language in its localStorage (a reload keeps it)."""
        try:
            panel.client.local_storage.set_item(LANG_KEY + ".chosen", lang)
        except Exception:
            pass

    def refresh_lessons(self) -> None:
        """Every browser's lesson folder (after the host moved the lesson on)."""
        for panel in self.panels():
            try:
                panel.lesson.refresh()
            except Exception:  # the browser may have just gone
                pass

    def panels(self) -> list[BrowserPanel]:
        with self._lock:
            return list(self._views.values())

    def remember_name(self, panel: BrowserPanel, name: str) -> None:
        """Keep a browser's name in its own localStorage, so a reload keeps it."""
        try:
            panel.client.local_storage.set_item(NAME_KEY, name)
        except Exception:
            pass

    def _poll_viewers(self) -> None:
        """Every VIEWER_POLL s: each browser's drawn frame rate (and once, the name it kept)."""
        asked_name: set[int] = set()
        asked_lang: set[int] = set()
        while not self._stop.wait(VIEWER_POLL):
            for panel in self.panels():
                if self._stop.is_set():
                    return
                try:
                    store = panel.client.local_storage
                    if panel.cid not in asked_lang:
                        # Both items before acting (a rebuild keeps a slow browser busy); a
                        # timeout asks again next time.
                        tag = store.get_item(LANG_KEY, timeout=1.0)
                        query = store.get_item(QUERY_KEY, timeout=1.0)
                        if tag is not None:  # the page script has run: its language is known
                            asked_lang.add(panel.cid)
                            panel.set_language(pick(str(tag), default=self.lang))
                            if query:
                                apply_link(panel, str(query))
                    v = store.get_item(FPS_KEY, timeout=1.0)
                    panel.drawn_fps = None if v is None else float(v)
                    panel.light_auto = light_by_itself(panel.drawn_fps, panel.light_auto)
                    panel.show_light()
                    if panel.cid not in asked_name:
                        asked_name.add(panel.cid)
                        name = store.get_item(NAME_KEY, timeout=1.0)
                        if name:
                            kept = self.classroom.set_name(panel.cid, name)
                            panel._set("name", kept)
                except Exception:  # gone, slow, or no localStorage: try again next time
                    continue

    # ------------------------------------------------------------------ paintings

    def painting_names(self) -> list[str]:
        """Shipped designs, then this session's uploads."""
        with self._lock:
            return [*scene_mod.design_names(), *self._uploads]

    def painting(self, name: str) -> np.ndarray:
        with self._lock:
            if name in self._uploads:
                return self._uploads[name]
        return scene_mod.load_painting(name)

    def add_painting(self, filename: str, rgb: np.ndarray) -> str:
        """Keep an uploaded painting under a unique name (its file name); returns the name."""
        base = str(filename).strip() or "upload"
        with self._lock:
            taken = set(scene_mod.design_names()) | set(self._uploads)
            name, k = base, 2
            while name in taken:
                name = f"{base} ({k})"
                k += 1
            self._uploads[name] = np.ascontiguousarray(rgb, dtype=np.uint8)
        return name

    def design_of(self, kite_index: int) -> str | None:
        """The painting name kite ``kite_index`` wears in the scene, or None."""
        try:
            for kid, index in dict(self.scene._index).items():
                if index == kite_index:
                    return str(self.scene.kites[kid].design)
        except Exception:
            pass
        return None

    def force_legend(self, kite_index: int = 0, t: Words | None = None) -> str:
        """The force arrows' legend and scale for kite ``kite_index`` (app.scene), in ``t``'s
        language (the server's by default)."""
        t = t or Words(self.lang)
        snap = self.world.snapshot()
        kite = snap.kites[min(kite_index, len(snap.kites) - 1)].kite
        ref = scene_mod.FORCE_REFERENCE_N
        scale = t("panel.legend.scale_text", length=scene_mod.force_scale(kite) * ref, force=ref)
        return fmt.force_legend(scene_mod.FORCE_LEGEND, scale, t)

    # ------------------------------------------------------------------ kite policy

    def take(self, cid: int, index: int | None, t: Words | None = None) -> str:
        """Browser ``cid`` takes kite ``index`` if nobody flies it (the host may take any); the
        answer in ``t``'s words."""
        t = t or Words(self.lang)
        if index is None:
            raise ValueError(t("panel.kites.pick_first"))
        if self.classroom.may_control(cid):
            self.world.set_owner(index, cid)
        else:
            self.world.take_kite(index, cid)
        return t("panel.kites.took", index=index)

    def remove(self, cid: int | None, index: int | None, t: Words | None = None) -> str:
        """The host removes any kite, a browser its own (never the last one)."""
        t = t or Words(self.lang)
        if index is None:
            raise ValueError(t("panel.kites.pick_first"))
        if not self.classroom.may_control(cid) and self.world.owner(index) != cid:
            raise PermissionError(t("panel.kites.not_yours", index=index))
        self.world.remove_kite(index)
        return t("panel.kites.removed", index=index)

    def add(self, cid: int | None, preset: str, line_length: float, t: Words | None = None) -> int:
        """Launch a kite: the host launches a free one; another browser one it then flies (if it
        flies none yet)."""
        t = t or Words(self.lang)
        host = self.classroom.may_control(cid)
        if not host and cid is not None and self.world.own_kite(cid) is not None:
            raise PermissionError(t("panel.kites.already"))
        owner = None if host else cid
        return self.world.add_kite(preset, line_length=line_length, owner=owner)

    def assign(
        self, cid: int | None, index: int | None, to: int | None, t: Words | None = None
    ) -> str:
        """The host gives kite ``index`` to browser ``to`` (None frees it)."""
        t = t or Words(self.lang)
        if index is None:
            raise ValueError(t("panel.kites.pick_first"))
        if not self.classroom.may_control(cid):
            raise PermissionError(t("panel.kites.host_only"))
        if to is not None and to not in self.classroom.clients():
            raise ValueError(t("panel.kites.not_connected", who=self.classroom.name(to, t)))
        self.world.set_owner(index, to)
        if to is None:
            return t("panel.kites.given_free", index=index)
        return t("panel.kites.given", index=index, who=self.classroom.name(to, t))

    def kite_options(self, t: Words | None = None) -> tuple[str, ...]:
        """The Kites dropdown's options in ``t``'s words ("kite 3 · rokkaku · Aiko"); the
        second word is the kite's index (BrowserPanel reads it back)."""
        t = t or Words(self.lang)
        out = []
        for k in self.world.snapshot().kites:
            who = t("panel.kites.free") if k.owner is None else self.classroom.name(k.owner, t)
            name = t.name("kites", k.kite.name)
            out.append(t("panel.kites.option", index=k.index, name=name, who=who))
        return tuple(out)

    def refresh_roles(self) -> None:
        """After a change of controller, browsers or names: owners, roles, lists, widgets."""
        ctrl = self.classroom.controller
        # Kite 0 is the controller's, as in the single-kite classroom, unless someone else was
        # given it or the controller flies another kite.
        try:
            if (
                ctrl is not None
                and self.world.own_kite(ctrl) is None
                and self.world.owner(0) in (None, self._last_controller)
            ):
                self.world.set_owner(0, ctrl)
        except Exception:
            pass
        self._last_controller = ctrl
        self.refresh_kite_lists()
        for panel in self.panels():
            try:
                panel.refresh_role()
                panel.sync(force=True)
            except Exception:  # the browser may have just gone
                pass

    def refresh_kite_lists(self) -> None:
        clients = self.classroom.clients()
        for panel in self.panels():
            try:  # the browsers' names in each viewer's words ("ブラウザ 3")
                names = tuple(self.classroom.name(c, panel.t) for c in clients)
                browsers = (panel.t("panel.kites.nobody"), *names)
                panel.refresh_kites(self.kite_options(panel.t), browsers)
            except Exception:
                pass

    # ------------------------------------------------------------------ cameras

    def initial_camera(self) -> None:
        """Every new browser starts from the framed default view of kite 0 (app.camera)."""
        camera.set_initial(self.server, self.world.snapshot())

    def place_camera(self, panel: BrowserPanel, force: bool = False) -> None:
        """Move ``panel``'s browser camera if its rig says the kite must be re-framed (a preset
        just picked: at once)."""
        if force:
            panel.rig.reframe()
        index = self.world.own_kite(panel.cid)
        snap = self.world.snapshot()
        camera.drive(panel.client, panel.rig, snap, 0 if index is None else index)

    # ------------------------------------------------------------------ periodic refresh

    def on_frame(self, snap: Any) -> None:
        """After each scene frame: every browser's read-outs (as fast as the scene) and camera."""
        tables: dict[str, dict[int, str]] = {}
        try:
            self.history.add(snap)
        except Exception:  # the recorder must never stop the stream
            pass
        if snap.t < self._sky_t:  # the sky's clock restarted (a Reset): every browser is told
            for panel in self.panels():
                t = panel.t
                notify(panel.client, t("panel.teacher.clock"), t("panel.teacher.clock_body"))
        self._sky_t = float(snap.t)
        try:
            self.fight.on_frame(snap)
        except Exception:  # the scoreboard must never stop the stream
            pass
        self._frames += 1
        for panel in self.panels():
            try:
                if panel.light and self._frames % LIGHT_EVERY:
                    continue  # a light browser: its read-outs and camera every LIGHT_EVERY frames
                lang = panel.t.lang
                if lang not in tables:  # each language's tables once per frame
                    tables[lang] = {
                        k.index: fmt.kite_table(k, self.classroom.name(k.owner, panel.t), panel.t)
                        for k in snap.kites
                    }
                panel.refresh_readouts(snap, tables[lang])
                index = self.world.own_kite(panel.cid)
                camera.drive(panel.client, panel.rig, snap, 0 if index is None else index)
            except Exception:  # the browser may have just gone
                pass

    def sync(self) -> None:
        """The world's settings into every browser's widgets (a few times a second)."""
        self.refresh_kite_lists()
        for panel in self.panels():
            try:
                panel.sync()
            except Exception:
                pass
        self.fight.refresh_all()

    def refresh_plots(self) -> None:
        """Every browser's plots: the kite its read-out shows, over the last plots.SECONDS s."""
        snap = self.world.snapshot()
        made: dict[int, Any] = {}  # kite index -> its series (once each, however many browse)
        for panel in self.panels():
            try:
                index = plots.shown_index(self.world, panel.cid, snap)
                if index not in made:
                    made[index] = plots.series(self.history, snap.kites[index].id)
                panel.refresh_plots(made[index], index)
            except Exception:
                pass
