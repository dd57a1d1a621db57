"""One browser's control panel (viser ``client.gui``): every browser gets its own, so a spectator
sees the controls it may not use greyed out, toggles its own overlays and names itself.

Folders, top to bottom: *You* (role, name, host code, hand-over), *Fight* (lobby, scoreboard,
rounds, the fight's controls: app.gui.fight), *Your kite* (its state and
"why" cue, relaunch, tug, reel, line length, βF, kite type, tails, painting, the hand on a touch
screen), *Device* (a paired haptic device or gamepad: its rates, force and limits, the
child-safe force cap, the hand's scale, re-centre), *Wind*, *Simulation* (the controller's),
*Read-out*, *Overlays* (this browser's own), *Plots*, *Kites* (the sky's kites and who flies
them), *Designer* (this browser's draft kite: app.gui.designer), *View* (camera).

Values mirror the world: :meth:`BrowserPanel.sync` puts the world's settings into the widgets a few
times a second, except a widget this browser moved in the last ``TOUCH_HOLD`` seconds (its change
may still be on its way to the physics; overwriting it would make the slider jump back).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import viser
import viser.uplot

from app import camera, wind_range
from app.device.hub import DEFAULT_SCALE, FORCE_CAP_DEFAULT, SCALE_RANGE
from app.gui import format as fmt
from app.gui import plots
from app.gui.access import Narrator
from app.gui.classroom import refusal
from app.gui.data import DataFolder
from app.gui.designer import Designer
from app.gui.fight import FightFolder
from app.gui.lesson import LessonFolder
from app.gui.notes import notify
from app.gui.replay import ReplayFolder
from app.i18n import LANGUAGES, Words, pick
from app.world import HAND_REACH, gusts_available, terrain_names, wind_models
from physics import limits, shapes

if TYPE_CHECKING:
    from app.gui.panel import ControlPanel

DEVICE_FORCE_TOP = 3.3
"""N: the force-cap slider's top (a Touch's peak; a device never renders above its own)."""
FEEDBACK_BAR_FULL = 50.0
"""N at which the feedback-force bar is full."""
REEL_STEP = 5.0
"""m of line per reel button press."""
TOUCH_HOLD = 1.0
"""s a widget this browser moved is not overwritten by the world's value."""
HAND_ACROSS = 10.0
"""m either side of the launch point the touch hand slider reaches (within HAND_REACH)."""

#: The folders a simple panel shows (BrowserPanel.set_mode).
SIMPLE_FOLDERS = ("lesson", "kite", "data")
#: Sky-wide settings (the controller's), widget key = Settings field.
SKY_KEYS = ("wind_speed", "wind_dir_deg", "gust_intensity", "wind_model", "terrain", "speed")
#: The browser's own kite's settings, widget key = KiteSettings field.
KITE_KEYS = ("kite", "tails", "line_length", "beta_f")
#: Buttons and widgets only the controller may use.
HOST_ONLY = (*SKY_KEYS, "pause", "step", "reset")
#: Widgets that act on this browser's own kite.
KITE_ONLY = (
    *KITE_KEYS,
    "painting",
    "upload",
    "relaunch",
    "tug",
    "reel",
    "hand_across",
    "hand_height",
    "force_cap",
    "device_scale",
    "recentre",
)


class BrowserPanel:
    """The panel of browser ``client`` (a viser ClientHandle) for the shared world of ``owner``."""

    def __init__(self, owner: ControlPanel, client: Any, lang: str | None = None) -> None:
        self.owner = owner
        self.client = client
        self.cid: int = client.client_id
        #: This browser's words (app.i18n): the server's language until the browser's is known.
        self.t = Words(lang or getattr(owner, "lang", "en"))
        #: The kite said without looking (aria-live text, the tone): kept across rebuilds.
        self.narrator = Narrator(self)
        self.h: dict[str, Any] = {}
        #: This browser's camera: its preset and the framing that keeps its kite in view.
        self.rig = camera.CameraRig(camera.DEFAULT)
        self.drawn_fps: float | None = None  # measured in the browser (app.gui.panel)
        self._touched: dict[str, float] = {}
        self._shown: dict[tuple[str, str], Any] = {}
        #: The Kite type dropdown's label of a kite file ("design: <name>") -> its path.
        self._kite_paths: dict[str, str] = {}
        #: "full" (every folder) or "simple" (the lesson and the kite: set_mode).
        self.mode = "full"
        #: Light rendering (school laptops): asked for by a link (light=1) or by itself while
        #: the browser draws under 20 frames/s (app.gui.panel.light_by_itself).
        self.light_asked = False
        self.light_auto = False
        #: Whether this browser's default lights cast shadows now (None: as viser starts).
        self.shadows: bool | None = None
        #: What this browser was told of the link it opened (app.gui.lesson.apply_link).
        self.link_notes: list[str] = []
        self.folders: dict[str, Any] = {}
        #: Shown option -> the world's name, per dropdown whose options are translated names.
        self._names: dict[str, dict[str, str]] = {}
        #: What this browser chose itself that the world no longer offers ("new": a New kite).
        self._chosen: set[str] = set()
        self._build()
        self._wire()
        camera.watch(client, self.rig)

    # ------------------------------------------------------------------ layout

    def _build(self, draft: dict[str, Any] | None = None) -> None:
        """Every folder in this browser's language (``draft``: the Designer's kite to keep)."""
        g = self.client.gui
        h = self.h
        t = self.t
        world = self.owner.world
        s = world.settings
        self.folders = {}
        h["language"] = g.add_dropdown(
            t("panel.language.label"), tuple(LANGUAGES.values()), initial_value=LANGUAGES[t.lang]
        )
        h["mode"] = g.add_button(t("lesson.simple") if self.mode == "simple" else t("lesson.full"))
        taught = self.owner.lesson.lesson is not None
        with self._folder("lesson", t("lesson.folder"), expand_by_default=taught):
            self.lesson = LessonFolder(self)
        with self._folder("you", t("panel.you.folder")):
            h["role"] = g.add_markdown("")
            h["name"] = g.add_text(t("panel.you.name"), "", hint=t("panel.you.name_hint"))
            h["code"] = g.add_text(t("panel.you.code"), "", hint=t("panel.you.code_hint"))
            h["take_control"] = g.add_button(t("panel.you.take_control"))
            h["handover"] = g.add_dropdown(t("panel.you.handover"), ("—",))
            h["give_control"] = g.add_button(t("panel.you.give_control"))
        with self._folder(
            "fight", t("panel.fight.folder"), expand_by_default=self.owner.fight.open
        ):
            self.fight = FightFolder(self)
        with self._folder("kite", t("panel.kite.folder")):
            h["state"] = g.add_markdown("")
            h["relaunch"] = g.add_button(t("panel.kite.relaunch"), icon=viser.Icon.REFRESH)
            h["tug"] = g.add_button(t("panel.kite.tug"))
            h["reel"] = g.add_button_group(
                t("panel.kite.reel"), (t("panel.kite.reel_in"), t("panel.kite.let_out"))
            )
            h["line_length"] = g.add_slider(
                t("panel.kite.line_length"), *limits.get("line_length").range, 1.0, s.line_length
            )
            h["beta_f"] = g.add_slider(
                t("panel.kite.beta_f"),
                *limits.get("beta_f").range,
                0.01,
                s.beta_f,
                hint=t("panel.kite.beta_f_hint"),
            )
            h["feedback_bar"] = g.add_progress_bar(0.0, color="orange")
            h["feedback_text"] = g.add_markdown(t("panel.kite.feels", force=0.0))
            h["kite"] = g.add_dropdown(
                t("panel.kite.kite_type"),
                self._kite_choices(s.kite),
                initial_value=self._kite_label(s.kite),
            )
            h["tails"] = g.add_checkbox(t("panel.kite.tails"), s.tails)
            h["painting"] = g.add_dropdown(
                t("panel.kite.painting"),
                self._named("painting", "paintings", self.owner.painting_names()),
                initial_value=t.name("paintings", self.owner.scene.design),
            )
            h["upload"] = g.add_upload_button(
                t("panel.kite.upload"),
                icon=viser.Icon.UPLOAD,
                mime_type="image/png,image/jpeg",
                hint=t("panel.kite.upload_hint"),
            )
            h["hand_across"] = g.add_slider(
                t("panel.kite.hand_across"),
                -HAND_ACROSS,
                HAND_ACROSS,
                0.1,
                0.0,
                hint=t("panel.kite.hand_across_hint"),
            )
            h["hand_height"] = g.add_slider(
                t("panel.kite.hand_height"), *limits.get("hand_height").range, 0.05, 1.0
            )
        with self._folder("device", t("panel.device.folder"), expand_by_default=False):
            h["device"] = g.add_markdown("")
            h["force_cap"] = g.add_slider(
                t("panel.device.force_cap"),
                0.0,
                DEVICE_FORCE_TOP,
                0.1,
                FORCE_CAP_DEFAULT,
                hint=t("panel.device.force_cap_hint"),
            )
            h["device_scale"] = g.add_slider(
                t("panel.device.scale"),
                *SCALE_RANGE,
                0.1,
                DEFAULT_SCALE,
                hint=t("panel.device.scale_hint"),
            )
            h["recentre"] = g.add_button(
                t("panel.device.recentre"), hint=t("panel.device.recentre_hint")
            )
        with self._folder("wind", t("panel.wind.folder")):
            h["wind_speed"] = g.add_slider(
                t("panel.wind.speed"), *limits.get("wind_speed").range, 0.1, s.wind_speed
            )
            # One turn, ±180° (sync wraps the world's angle into it): the table's ±360° is for
            # setters and scripts that wind past the seam; a slider never needs to.
            h["wind_dir_deg"] = g.add_slider(
                t("panel.wind.direction"), -180.0, 180.0, 1.0, s.wind_dir_deg
            )
            h["gust_intensity"] = g.add_slider(
                t("panel.wind.gusts"),
                *limits.get("gust_intensity").range,
                0.01,
                s.gust_intensity,
                hint=None if gusts_available() else t("panel.wind.gusts_missing"),
            )
            h["wind_model"] = g.add_dropdown(
                t("panel.wind.model"),
                self._named("wind_model", "wind_models", wind_models()),
                initial_value=t.name("wind_models", s.wind_model),
            )
            h["terrain"] = g.add_dropdown(
                t("panel.wind.terrain"),
                self._named("terrain", "terrains", terrain_names()),
                initial_value=t.name("terrains", s.terrain),
                hint=t("panel.wind.terrain_hint"),
            )
        with self._folder("sim", t("panel.sim.folder")):
            h["pause"] = g.add_checkbox(t("panel.sim.pause"), world.paused)
            h["step"] = g.add_button(t("panel.sim.step"))
            h["reset"] = g.add_button(t("panel.sim.reset"), color="red")
            h["speed"] = g.add_slider(
                t("panel.sim.speed"), *limits.get("sim_speed").range, 0.05, s.speed
            )
        with self._folder("readout", t("panel.readout.folder")):
            h["readout"] = g.add_markdown("")
            h["sky"] = g.add_markdown("")
        with self._folder("overlays", t("panel.overlays.folder"), expand_by_default=False):
            h["show_forces"] = g.add_checkbox(t("panel.overlays.forces"), False)
            h["show_wind"] = g.add_checkbox(t("panel.overlays.wind"), False)
            h["show_strips"] = g.add_checkbox(t("panel.overlays.strips"), False)
            h["tone"] = g.add_checkbox(
                t("panel.overlays.tone"), self.narrator.tone, hint=t("panel.overlays.tone_hint")
            )
            h["legend"] = g.add_markdown(self.owner.force_legend(0, t))
        shown = plots.shown_index(world, self.cid, world.snapshot())
        plots_title = t("panel.teacher.plots_folder", index=shown, seconds=plots.SECONDS)
        with self._folder("plots", plots_title):
            x = np.array([-plots.SECONDS, 0.0])
            for key, title, label, colour in (
                ("plot_tension", t("panel.plots.tension"), t("panel.plots.tension_axis"), "#c02"),
                ("plot_alt", t("panel.plots.altitude"), t("panel.plots.altitude_axis"), "#06c"),
            ):
                h[key] = g.add_uplot(
                    (x, np.zeros(2)),
                    (
                        viser.uplot.Series(label=t("panel.plots.time_series")),
                        viser.uplot.Series(label=label, stroke=colour, width=2),
                    ),
                    title=title,
                    height=200,
                    padding=(12, 16, 0, 0),  # room above the top tick's label
                    scales=fmt.plot_scales(seconds=plots.SECONDS),  # type: ignore[arg-type]
                    axes=fmt.plot_axes(label, t),  # type: ignore[arg-type]
                )
        with self._folder("data", t("data.folder"), expand_by_default=False):
            self.data = DataFolder(self)
        with self._folder("replay", t("replay.folder"), expand_by_default=False):
            self.replay = ReplayFolder(self)
        with self._folder("kites", t("panel.kites.folder"), expand_by_default=False):
            h["own"] = g.add_markdown("")
            h["kites"] = g.add_dropdown(t("panel.kites.kite"), self.owner.kite_options(t))
            h["take_kite"] = g.add_button(t("panel.kites.take"))
            h["remove_kite"] = g.add_button(t("panel.kites.remove"), color="red")
            h["assign_to"] = g.add_dropdown(t("panel.kites.give_to"), (t("panel.kites.nobody"),))
            h["assign"] = g.add_button(t("panel.kites.give"))
            h["new_preset"] = g.add_dropdown(
                t("panel.kites.new"),
                self._named("new_preset", "kites", shapes.preset_names()),
                initial_value=t.name("kites", wind_range.suited(s.wind_speed)),
            )
            h["new_length"] = g.add_slider(
                t("panel.kites.new_line"), *limits.get("line_length").range, 1.0, 30.0
            )
            h["add_kite"] = g.add_button(t("panel.kites.launch"))
            h["kite_readout"] = g.add_markdown("")
        with self._folder("designer", t("panel.designer.folder"), expand_by_default=False):
            self.designer = Designer(self, doc=draft)
        with self._folder("view", t("panel.view.folder")):
            h["camera"] = g.add_dropdown(
                t("panel.view.camera"),
                self._named("camera", "cameras", self.owner.camera_presets),
                initial_value=t.name("cameras", self.rig.mode),
                hint=t("panel.view.camera_hint"),
            )

    def _folder(self, key: str, label: str, **kw: Any) -> Any:
        """A folder of this panel, kept under ``key`` for :meth:`set_mode`."""
        f = self.client.gui.add_folder(label, **kw)
        self.folders[key] = f
        return f

    def set_mode(self, mode: str) -> None:
        """``simple``: the lesson and the kite's own folder in large, high-contrast text (a pupil's
        panel, a projector); ``full``: every folder. Anything else: full."""
        self.mode = "simple" if mode == "simple" else "full"
        simple = self.mode == "simple"
        for key, folder in self.folders.items():
            folder.visible = not simple or key in SIMPLE_FOLDERS
        self._set("mode", self.t("lesson.simple") if simple else self.t("lesson.full"), "label")
        try:
            self.client.gui.configure_theme(
                control_width="large" if simple else "medium",
                show_share_button=False,
                brand_color=(0, 51, 153) if simple else None,
            )
        except Exception:  # an old viser: the look stays, the folders still change
            pass
        self.run_js("document.documentElement.style.fontSize='" + ("21px" if simple else "") + "';")

    @property
    def light(self) -> bool:
        """Whether this browser gets the light panel (fewer read-out and camera updates)."""
        return self.light_asked or self.light_auto

    def show_light(self) -> None:
        """This browser's own lights follow :attr:`light`: no shadows while light (the shadow
        maps are a school laptop's heaviest pass), viser's shadows again when not. Only this
        browser's scene is told (``client.scene``); the others keep theirs."""
        want = not self.light
        if self.shadows == want:
            return
        try:
            self.client.scene.configure_default_lights(enabled=True, cast_shadow=want)
        except Exception:  # the browser has gone: nothing to draw
            return
        self.shadows = want

    def ask_light(self, on: bool) -> None:
        """Light rendering on request (a link's light=1): fewer updates, no shadows, and the page
        reloads once with viser's own ?fixedDpr=0.5, drawing at half resolution."""
        self.light_asked = bool(on)
        self.show_light()
        if on:
            self.run_js(
                "(function(){var q=new URLSearchParams(location.search);"
                "if(!q.has('fixedDpr')){q.set('fixedDpr','0.5');location.search=q.toString();}})();"
            )

    def run_js(self, source: str) -> None:
        """Run ``source`` in this browser (nothing if it has gone)."""
        try:
            self.client._websock_connection.queue_message(
                viser._messages.RunJavascriptMessage(source=source)
            )
        except Exception:
            pass

    def _kite_choices(self, current: str, name: str = "") -> tuple[str, ...]:
        """The presets (by their names in this browser's language), then a kite file (a Designer
        test flight's temporary one) as its label."""
        names = tuple(shapes.preset_names())
        self._kite_paths = {self.t.name("kites", n): n for n in names}
        if current not in names:
            self._kite_paths[self._kite_label(current, name)] = current
        return tuple(self._kite_paths)

    def _kite_label(self, current: str, name: str = "") -> str:
        """What a person reads for a kite setting: a preset's name, or "design: <the kite's name>"
        for a file (its path means nothing to them)."""
        if current in shapes.preset_names():
            return self.t.name("kites", current)
        return self.t("panel.kite.design", name=name or Path(current).stem)

    def _named(self, key: str, kind: str, names: Any) -> tuple[str, ...]:
        """The shown options of dropdown ``key``: each of ``names`` in this browser's language
        (``names.<kind>.<name>`` in the catalogues), remembered so :meth:`_value` maps back."""
        shown = {self.t.name(kind, str(n)): str(n) for n in names}
        self._names[key] = shown
        return tuple(shown)

    def _value(self, key: str) -> Any:
        """Widget ``key``'s value as the world knows it (a shown name mapped back)."""
        v = self.h[key].value
        return self._names.get(key, {}).get(v, v)

    # ------------------------------------------------------------------ language

    def set_language(self, lang: str) -> None:
        """Build this browser's panel again in ``lang`` (an app.i18n code; unknown: English),
        keeping its Designer draft, camera and overlays; nothing if it already speaks it."""
        lang = pick(lang)
        if lang == self.t.lang:
            return
        draft = getattr(getattr(self, "designer", None), "doc", None)
        overlays = {k: bool(self.h[k].value) for k in ("show_forces", "show_wind", "show_strips")}
        self.t = Words(lang)
        self.client.gui.reset()
        self.h = {}
        self._shown = {}
        self._names = {}
        self._build(draft)
        for k, v in overlays.items():
            self.h[k].value = v
        self._wire()
        if self.mode == "simple":
            self.set_mode("simple")
        self.refresh_role()
        self.owner.refresh_kite_lists()
        self.sync(force=True)

    def _pick_language(self) -> None:
        code = next((c for c, n in LANGUAGES.items() if n == self.h["language"].value), None)
        if code is None or code == self.t.lang:
            return
        self.set_language(code)
        self.owner.remember_language(self, code)
        notify(self.client, self.t("panel.notes.language"), self.t("panel.notes.language_body"))

    # ------------------------------------------------------------------ callbacks

    def _wire(self) -> None:
        h = self.h
        world = self.owner.world
        for key in (*SKY_KEYS, *KITE_KEYS):
            h[key].on_update(self._setting(key))
        h["painting"].on_update(self._kite_action("painting", lambda i: self._pick_painting(i)))
        h["upload"].on_upload(self._kite_action("upload", lambda i: self._upload(i)))
        h["relaunch"].on_click(self._kite_action("relaunch", lambda i: self._relaunch(i)))
        h["tug"].on_click(self._kite_action("tug", lambda i: world.tug(i, by=self.cid)))
        h["reel"].on_click(
            self._kite_action(
                "reel",
                lambda i: world.reel(
                    -REEL_STEP if h["reel"].value == self.t("panel.kite.reel_in") else REEL_STEP,
                    i,
                    by=self.cid,
                ),
            )
        )
        for key in ("hand_across", "hand_height"):
            h[key].on_update(self._kite_action(key, lambda i: self._touch_hand(i)))
        h["force_cap"].on_update(
            self._kite_action("force_cap", lambda i: self._device_prefs(i, "force_cap"))
        )
        h["device_scale"].on_update(
            self._kite_action("device_scale", lambda i: self._device_prefs(i, "scale"))
        )
        h["recentre"].on_click(self._kite_action("recentre", lambda i: self._recentre(i)))
        h["pause"].on_update(self._host_action("pause", lambda: world.pause(h["pause"].value)))
        h["step"].on_click(self._host_action("step", lambda: world.single_step()))
        h["reset"].on_click(self._host_action("reset", lambda: world.reset()))
        for key in ("show_forces", "show_wind", "show_strips"):
            h[key].on_update(self._overlay(key))
        h["tone"].on_update(
            lambda e: None if self._quiet(e) else self.narrator.set_tone(bool(h["tone"].value))
        )
        h["name"].on_update(lambda e: None if self._quiet(e) else self._rename())
        h["take_control"].on_click(lambda _: self._take_control())
        h["give_control"].on_click(lambda _: self._give_control())
        h["camera"].on_update(lambda e: None if self._quiet(e) else self._pick_camera())
        h["language"].on_update(lambda e: None if self._quiet(e) else self._pick_language())
        h["mode"].on_click(
            lambda e: (
                None
                if self._quiet(e)
                else self.set_mode("full" if self.mode == "simple" else "simple")
            )
        )
        self._wire_kites()

    @staticmethod
    def _quiet(event: Any) -> bool:
        """True for a change the server itself made (viser calls on_update for those too, with no
        client id): only a browser's own changes are acted on."""
        return getattr(event, "client_id", None) is None

    def _setting(self, key: str) -> Callable[[Any], None]:
        if key in SKY_KEYS:
            return self._host_action(
                key, lambda: self.owner.world.configure(**{key: self._value(key)})
            )

        def apply(i: int) -> None:
            v = self.h[key].value
            if key == "kite":
                v = self._kite_paths.get(v, v)  # a design's label back to its file
            self.owner.world.configure(kite_index=i, by=self.cid, **{key: v})

        return self._kite_action(key, apply)

    def _host_action(self, key: str, fn: Callable[[], Any]) -> Callable[[Any], None]:
        """Run ``fn()`` if this browser controls the sky; refuse (and resync) otherwise."""

        def cb(event: Any) -> None:
            if self._quiet(event):
                return
            self._touched[key] = time.monotonic()
            if not self.owner.classroom.may_control(self.cid):
                boss = self.owner.classroom.name(self.owner.classroom.controller, self.t)
                notify(
                    self.client,
                    self.t("panel.notes.spectating"),
                    self.t("panel.notes.spectating_body", boss=boss),
                )
                self._touched.pop(key, None)
                self.sync(force=True)
                return
            try:
                fn()
                self.owner.nudge()
            except Exception as e:  # bad input must never crash a callback
                why = self.owner.error_text(e, self.t)
                notify(self.client, self.t("panel.notes.not_applied"), why, error=True)
                self._touched.pop(key, None)
                self.sync(force=True)

        return cb

    def _kite_action(self, key: str, fn: Callable[[int], Any]) -> Callable[[Any], None]:
        """Run ``fn(kite_index)`` on this browser's own kite; refuse if it flies none."""

        def cb(event: Any) -> None:
            if self._quiet(event):
                return
            self._touched[key] = time.monotonic()
            index = self.owner.world.own_kite(self.cid)
            if index is None:
                t = self.t
                notify(self.client, t("panel.notes.no_kite"), t("panel.notes.no_kite_body"))
                self._touched.pop(key, None)
                self.sync(force=True)
                return
            try:
                fn(index)
                self.owner.nudge()
            except Exception as e:  # a refused or bad input must never crash a callback
                why = self.owner.error_text(e, self.t)
                notify(self.client, self.t("panel.notes.not_applied"), why, error=True)
                self._touched.pop(key, None)
                self.sync(force=True)

        return cb

    def _overlay(self, key: str) -> Callable[[Any], None]:
        def cb(event: Any) -> None:
            if self._quiet(event):
                return
            self.owner.scene.set_overlays(client_id=self.cid, **{key[5:]: bool(self.h[key].value)})

        return cb

    def _relaunch(self, index: int) -> None:
        # A relaunch flies the kite afresh: say so when that mends a broken spar or a cut line.
        view = self.owner.world.snapshot().kites[index]
        body = (
            "panel.teacher.relaunch_new"
            if view.cut
            else "panel.teacher.relaunch_mended"
            if view.spar_broken
            else "panel.notes.relaunch_body"
        )
        relaunch = getattr(self.owner.world, "relaunch", None)
        if relaunch is not None:
            relaunch(index, by=self.cid)
        else:
            self.owner.world.reset(index)
        notify(self.client, self.t("panel.notes.relaunch"), self.t(body))

    def _device_prefs(self, index: int, name: str) -> None:
        hub = self.owner.devices
        if hub is None:
            raise ValueError(self.t("panel.device.refused"))
        key = "force_cap" if name == "force_cap" else "device_scale"
        hub.set_prefs(index, **{name: float(self.h[key].value)})

    def _recentre(self, index: int) -> None:
        hub = self.owner.devices
        if hub is None:
            raise ValueError(self.t("panel.device.refused"))
        hub.recentre(index)
        notify(self.client, self.t("panel.notes.device"), self.t("panel.notes.recentred"))

    def _touch_hand(self, index: int) -> None:
        """The hand from the two touch sliders: across the wind from the launch point, height."""
        snap = self.owner.world.snapshot()
        view = snap.kites[index]
        a = math.radians(snap.settings.wind_dir_deg)
        side = np.array([-math.sin(a), math.cos(a), 0.0])
        along = float(np.dot(view.hand[:2] - view.launch[:2], [math.cos(a), math.sin(a)]))
        along = max(-HAND_REACH, min(HAND_REACH, along))
        p = view.launch.copy()
        p[:2] += along * np.array([math.cos(a), math.sin(a)])
        p += float(self.h["hand_across"].value) * side
        p[2] = float(self.h["hand_height"].value)
        self.owner.world.set_hand(p, index, by=self.cid)

    def _pick_painting(self, index: int) -> None:
        name = self._value("painting")
        self.owner.scene.set_painting(self.owner.painting(name), name, kite_index=index)

    def _upload(self, index: int) -> None:
        from app import textures

        f = self.h["upload"].value
        try:
            rgb = textures.decode_upload(f.content, f.name)
        except textures.TextureError as e:
            why = self.owner.error_text(e, self.t)
            notify(self.client, self.t("panel.notes.painting_refused"), why, error=True)
            return
        name = self.owner.add_painting(f.name, rgb)
        self.owner.scene.set_painting(rgb, name, kite_index=index)
        options = self._named("painting", "paintings", self.owner.painting_names())
        self._set("painting", options, "options")
        self._set("painting", self.t.name("paintings", name))
        t = self.t
        notify(self.client, t("panel.notes.painting"), t("panel.notes.painting_body", name=name))

    def _rename(self) -> None:
        kept = self.owner.classroom.set_name(self.cid, str(self.h["name"].value))
        self.owner.remember_name(self, kept)
        if kept != self.h["name"].value:
            self._set("name", kept)

    def _take_control(self) -> None:
        verdict = self.owner.classroom.claim(self.cid, str(self.h["code"].value))
        if verdict:
            notify(self.client, self.t("panel.notes.classroom"), self.t("panel.notes.you_control"))
        else:
            notify(
                self.client,
                self.t("panel.notes.classroom"),
                refusal(verdict, self.t),
                error=True,
            )

    def _give_control(self) -> None:
        target = self.owner.classroom.find(str(self.h["handover"].value))
        if target is None or not self.owner.classroom.hand_over(self.cid, target):
            notify(
                self.client,
                self.t("panel.notes.classroom"),
                self.t("panel.notes.handover_refused"),
                error=True,
            )

    def _pick_camera(self) -> None:
        self.rig.set_mode(str(self._value("camera")))
        self.owner.place_camera(self)

    def _wire_kites(self) -> None:
        h = self.h
        panel = self.owner

        def selected() -> int | None:
            try:
                return int(str(h["kites"].value).split()[1])
            except (IndexError, ValueError):
                return None

        def report(fn: Callable[[], Any]) -> None:
            try:
                notify(self.client, self.t("panel.notes.kites"), str(fn()))
            except (PermissionError, ValueError, TimeoutError) as e:
                why = panel.error_text(e, self.t)
                notify(self.client, self.t("panel.notes.kites"), why, error=True)
            panel.refresh_roles()

        def give() -> str:
            to = str(h["assign_to"].value)
            nobody = to == self.t("panel.kites.nobody")
            target = None if nobody else panel.classroom.find(to)
            if not nobody and target is None:
                raise ValueError(self.t("panel.kites.not_connected", who=to))
            return panel.assign(self.cid, selected(), target, self.t)

        h["take_kite"].on_click(lambda _: report(lambda: panel.take(self.cid, selected(), self.t)))
        h["remove_kite"].on_click(
            lambda _: report(lambda: panel.remove(self.cid, selected(), self.t))
        )
        h["assign"].on_click(lambda _: report(give))

        def launch() -> str:
            index = panel.add(
                self.cid, self._value("new_preset"), float(h["new_length"].value), self.t
            )
            return self.t("panel.kites.up", index=index)

        h["add_kite"].on_click(lambda _: report(launch))
        # Until this browser picks a type itself, the New kite offer follows the wind (sync).
        h["new_preset"].on_update(lambda e: None if self._quiet(e) else self._chosen.add("new"))

    # ------------------------------------------------------------------ refresh

    def _set(self, key: str, value: Any, attr: str = "value") -> None:
        """Write a widget attribute (the callbacks it triggers carry no client id: ignored)."""
        setattr(self.h[key], attr, value)

    def _show(self, key: str, attr: str, value: Any) -> None:
        """Send ``value`` only when it differs from what this browser was last sent."""
        if self._shown.get((key, attr)) == value:
            return
        self._set(key, value, attr)
        self._shown[(key, attr)] = value

    def sync(self, force: bool = False) -> None:
        """The world's settings into the widgets (skipping those moved in the last TOUCH_HOLD s
        unless ``force``), and which widgets this browser may use."""
        world = self.owner.world
        snap = world.snapshot()
        s = snap.settings
        index = world.own_kite(self.cid)
        host = self.owner.classroom.may_control(self.cid)
        now = time.monotonic()
        values: dict[str, Any] = {k: getattr(s, k) for k in SKY_KEYS}
        values["wind_model"] = self.t.name("wind_models", s.wind_model)
        values["terrain"] = self.t.name("terrains", s.terrain)
        values["wind_dir_deg"] = (s.wind_dir_deg + 180.0) % 360.0 - 180.0
        values["pause"] = world.paused
        if "new" not in self._chosen:  # a kite that flies in this wind (app.wind_range)
            values["new_preset"] = self.t.name("kites", wind_range.suited(s.wind_speed))
        shown = index if index is not None and index < len(snap.kites) else 0
        if shown < len(snap.kites):  # a browser without a kite sees kite 0's (greyed out)
            view = snap.kites[shown]
            ks = view.settings
            values.update({k: getattr(ks, k) for k in KITE_KEYS})
            a = math.radians(s.wind_dir_deg)
            rel = view.hand - view.launch
            values["hand_across"] = max(
                -HAND_ACROSS, min(HAND_ACROSS, -rel[0] * math.sin(a) + rel[1] * math.cos(a))
            )
            values["hand_height"] = float(view.hand[2])
            design = self.owner.design_of(shown)
            if design is not None:
                values["painting"] = self.t.name("paintings", design)
        if "kite" in values:
            name = snap.kites[shown].kite.name
            self._show("kite", "options", self._kite_choices(values["kite"], name))
            values["kite"] = self._kite_label(values["kite"], name)
        painting_options = self._named("painting", "paintings", self.owner.painting_names())
        self._show("painting", "options", painting_options)
        for key, v in values.items():
            if not force and now - self._touched.get(key, -1e9) < TOUCH_HOLD:
                continue
            h = self.h[key]
            if isinstance(v, float):
                step = float(getattr(h, "step", 0.0) or 0.0)
                v = round(v / step) * step if step > 0 else v
                lo, hi = getattr(h, "min", None), getattr(h, "max", None)
                if lo is not None and hi is not None:
                    v = min(max(v, float(lo)), float(hi))
            if h.value != v:
                self._set(key, v)
        hub = self.owner.devices
        if hub is not None and shown < len(snap.kites):
            prefs = hub.prefs_for(snap.kites[shown].id)
            values["force_cap"] = prefs.force_cap
            values["device_scale"] = prefs.scale
            status = next((d for d in hub.devices() if d.kite == shown), None)
            code = hub.code(shown) if index is not None else ""
            text = fmt.device_text(status, code, prefs.force_cap, hub, self.t)
            self._show("device", "content", text)
        elif hub is None:
            self._show("device", "content", self.t("panel.device.none"))
        for key in ("force_cap", "device_scale"):
            if key in values and (force or now - self._touched.get(key, -1e9) >= TOUCH_HOLD):
                v = round(float(values[key]), 1)
                if self.h[key].value != v:
                    self._set(key, v)
        self._show("legend", "content", self.owner.force_legend(shown, self.t))
        # The sky's figures (rates, clock) change every frame but are read at a glance: 4 Hz.
        sky = fmt.sky_table(snap, self.owner.sent_fps, self.drawn_fps, self.t)
        self._show("sky", "content", sky)
        for key in HOST_ONLY:
            self._show(key, "disabled", not host)
        self._show("gust_intensity", "disabled", not host or not gusts_available())
        for key in KITE_ONLY:
            if key != "reel":
                self._show(key, "disabled", index is None)
        self._show("reel", "visible", index is not None)  # viser cannot grey a button group
        self._show("take_control", "visible", not host)
        self._show("code", "visible", not host)
        self._show("handover", "visible", host)
        self._show("give_control", "visible", host)
        self.lesson.refresh()
        self.data.refresh()
        self.replay.refresh()

    def refresh_role(self) -> None:
        """The You folder: role line and hand-over targets (names)."""
        room = self.owner.classroom
        host = room.may_control(self.cid)
        index = self.owner.world.own_kite(self.cid)
        t = self.t
        me = room.name(self.cid, t)
        flies = t("panel.you.flies", index=index) if index is not None else ""
        if host:
            role = t("panel.you.host", me=me, flies=flies or t("panel.you.no_kite"))
            others = tuple(room.name(c, t) for c in room.clients() if c != self.cid) or ("—",)
        else:
            boss = room.name(room.controller, t)
            rest = t("panel.you.flies_end", flies=flies) if flies else t("panel.you.take_free")
            role = t("panel.you.spectating", me=me, boss=boss, rest=rest)
            others = ("—",)
        self._show("role", "content", role)
        self._show("handover", "options", others)
        self.data.refresh()

    def refresh_readouts(self, snap: Any, tables: dict[int, str]) -> None:
        """The kite's read-outs (called with every scene frame): this browser's kite (or kite 0)."""
        index = self.owner.world.own_kite(self.cid)
        shown = index if index is not None and index < len(snap.kites) else 0
        view = snap.kites[shown]
        fb = float(np.linalg.norm(view.feedback))
        self._show("feedback_bar", "value", float(min(100.0, 100.0 * fb / FEEDBACK_BAR_FULL)))
        t = self.t
        self._show("feedback_text", "content", t("panel.kite.feels", force=fb))
        if index is None:
            self._show("state", "content", t("panel.kite.no_kite"))
        else:
            state = fmt.flight_line(view, t)
            self._show("state", "content", t("panel.kite.state", index=shown, state=state))
        self._show("readout", "content", tables[shown])
        self.narrator.frame(view)

    def refresh_plots(
        self, series: tuple[np.ndarray, np.ndarray, np.ndarray], index: int = 0
    ) -> None:
        """The plots of kite ``index`` (the one the read-out shows): ``series`` from
        app.gui.plots.series, on the fixed window of the last plots.SECONDS s."""
        t, tension, alt = series
        for key, y, kind in (("plot_tension", tension, "tension"), ("plot_alt", alt, "altitude")):
            plot = self.h[key]
            plot.data = (t, y)
            y_range = fmt.nice_range(y, fmt.MIN_SPAN[kind])
            self._show(key, "scales", fmt.plot_scales(y_range, seconds=plots.SECONDS))
        title = self.t("panel.teacher.plots_folder", index=index, seconds=plots.SECONDS)
        if self._shown.get(("plots", "label")) != title:
            self.folders["plots"].label = title
            self._shown[("plots", "label")] = title

    def refresh_kites(self, options: tuple[str, ...], browsers: tuple[str, ...]) -> None:
        """The Kites folder's lists (on change only)."""
        h = self.h
        if tuple(h["kites"].options) != options:
            keep = h["kites"].value
            index = self.owner.world.own_kite(self.cid)
            mine = next((o for o in options if o.split()[1:2] == [str(index)]), None)
            self._set("kites", options, "options")
            self._set("kites", keep if keep in options else (mine or options[0]))
        self._show("assign_to", "options", browsers)
        index = self.owner.world.own_kite(self.cid)
        own = (
            self.t("panel.kites.own", index=index)
            if index is not None
            else self.t("panel.kites.own_none")
        )
        self._show("own", "content", own)
        try:
            sel = int(str(h["kites"].value).split()[1])
        except (IndexError, ValueError):
            sel = 0
        snap = self.owner.world.snapshot()
        if sel < len(snap.kites):
            k = snap.kites[sel]
            who = self.owner.classroom.name(k.owner, self.t)
            self._show(
                "kite_readout",
                "content",
                self.t(
                    "panel.kites.readout",
                    index=k.index,
                    name=self.t.name("kites", k.kite.name),
                    who=who,
                    state=fmt.flight_line(k, self.t),
                ),
            )
