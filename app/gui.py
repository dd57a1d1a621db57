"""The control panel (viser GUI) and the classroom rule of who may fly.

One shared panel (``server.gui``) for every browser: its values mirror the world's settings, so a
spectator sees what the flyer does. Only the *controller* changes the world: a change from any
other browser is undone and that browser is told why. Each browser also gets its own "View" folder
(camera presets, its role, the host code box, and for the controller a hand-over list).

Callbacks never touch the physics state: they call :class:`app.world.World` methods, which queue
the change for the next step boundary. A bad value or upload becomes a notification.
"""

from __future__ import annotations

import math
import secrets
import threading
from collections import deque
from collections.abc import Callable
from typing import Any

import numpy as np
import viser
import viser.uplot

from app import scene as scene_mod
from app.world import (
    BETA_F_RANGE,
    GUST_RANGE,
    LINE_LENGTH_RANGE,
    SPEED_RANGE,
    WIND_SPEED_RANGE,
    World,
    gusts_available,
    terrain_names,
    wind_models,
)
from physics import shapes

FEEDBACK_BAR_FULL = 50.0
"""N at which the feedback-force bar is full."""
REEL_STEP = 5.0
"""m of line per reel button press."""

CAMERA_PRESETS = ("Overview", "Flyer's eye", "Side view", "Follow kite", "All kites")


#: Settings whose GUI control mirrors World.settings one to one (same name, same value).
SYNCED_SETTINGS = (
    "wind_speed",
    "wind_dir_deg",
    "gust_intensity",
    "line_length",
    "beta_f",
    "speed",
    "tails",
    "wind_model",
    "terrain",
)


class Classroom:
    """Who controls the shared world. The first browser controls; a browser that enters the host
    code takes control; the controller can hand it to another browser.

    host_code: printed at start (6 digits). Thread-safe.
    """

    def __init__(self, host_code: str | None = None) -> None:
        self.host_code = host_code or f"{secrets.randbelow(10**6):06d}"
        self._lock = threading.Lock()
        self.controller: int | None = None
        self._order: list[int] = []
        self.listeners: list[Callable[[], None]] = []

    def join(self, client_id: int) -> None:
        with self._lock:
            self._order.append(client_id)
            if self.controller is None:
                self.controller = client_id
        self._changed()

    def leave(self, client_id: int) -> None:
        with self._lock:
            if client_id in self._order:
                self._order.remove(client_id)
            if self.controller == client_id:
                self.controller = self._order[0] if self._order else None
        self._changed()

    def may_control(self, client_id: int | None) -> bool:
        """None is the server itself (a programmatic change), which always may."""
        with self._lock:
            return client_id is None or client_id == self.controller

    def claim(self, client_id: int, code: str) -> bool:
        if code.strip() != self.host_code:
            return False
        with self._lock:
            self.controller = client_id
        self._changed()
        return True

    def hand_over(self, from_id: int | None, to_id: int) -> bool:
        with self._lock:
            if from_id is not None and from_id != self.controller:
                return False
            if to_id not in self._order:
                return False
            self.controller = to_id
        self._changed()
        return True

    def clients(self) -> list[int]:
        with self._lock:
            return list(self._order)

    def _changed(self) -> None:
        for cb in list(self.listeners):
            try:
                cb()
            except Exception:
                pass


def notify(client: Any, title: str, body: str, error: bool = False) -> None:
    """A notification on one browser (never raises: the browser may have just gone)."""
    if client is None:
        return
    try:
        client.add_notification(title, body, auto_close_seconds=6.0, color="red" if error else None)
    except Exception:
        pass


class ControlPanel:
    """The shared GUI of one world. ``on_painting(rgb, name)`` and ``on_overlay(**flags)`` are
    called when the player picks a painting or toggles an overlay (the scene owns those)."""

    def __init__(
        self,
        server: viser.ViserServer,
        world: World,
        classroom: Classroom,
        scene: scene_mod.KiteScene,
    ) -> None:
        self.server = server
        self.world = world
        self.classroom = classroom
        self.scene = scene
        self._syncing = threading.local()
        self._views: dict[int, dict[str, Any]] = {}
        gui = server.gui
        s = world.settings
        gui.configure_theme(control_width="medium", dark_mode=False)
        self.handles: dict[str, Any] = {}
        h = self.handles

        with gui.add_folder("Kite 0"):
            h["kite"] = gui.add_dropdown(
                "Kite type", shapes.preset_names(), initial_value=_preset_or_first(s.kite)
            )
            h["painting"] = gui.add_dropdown(
                "Painting", scene_mod.design_names(), initial_value=scene.design
            )
            h["upload"] = gui.add_upload_button(
                "Upload painting",
                icon=viser.Icon.UPLOAD,
                mime_type="image/png,image/jpeg",
                hint="PNG or JPEG, ≤ 4 MB, ≤ 2048 px a side",
            )
            h["tails"] = gui.add_checkbox("Tails", s.tails)
        with gui.add_folder("Wind"):
            h["wind_speed"] = gui.add_slider(
                "Wind speed (m/s)", *WIND_SPEED_RANGE, 0.1, s.wind_speed
            )
            h["wind_dir_deg"] = gui.add_slider(
                "Direction (deg)", -180.0, 180.0, 1.0, s.wind_dir_deg
            )
            h["gust_intensity"] = gui.add_slider(
                "Gust intensity",
                *GUST_RANGE,
                0.01,
                s.gust_intensity,
                disabled=not gusts_available(),
                hint=None if gusts_available() else "gusts arrive with physics.wind.gusts",
            )
            h["wind_model"] = gui.add_dropdown(
                "Wind model", wind_models(), initial_value=s.wind_model
            )
            h["terrain"] = gui.add_dropdown(
                "Terrain",
                terrain_names(),
                initial_value=s.terrain,
                hint="shapes the wind in the fluid model",
            )
        with gui.add_folder("Line"):
            h["line_length"] = gui.add_slider(
                "Line length (m)", *LINE_LENGTH_RANGE, 1.0, s.line_length
            )
            reel = gui.add_button_group("Reel", ("Reel in 5 m", "Let out 5 m"))
            h["tug"] = gui.add_button("Quick tug (T)")
            h["beta_f"] = gui.add_slider("βF feedback gain", *BETA_F_RANGE, 0.01, s.beta_f)
            self.feedback_bar = gui.add_progress_bar(0.0, color="orange")
            self.feedback_text = gui.add_markdown("Hand feels 0.0 N")
        with gui.add_folder("Simulation"):
            h["pause"] = gui.add_checkbox("Pause", False)
            step = gui.add_button("Single step")
            reset = gui.add_button("Reset", color="red")
            h["speed"] = gui.add_slider("Simulation speed", *SPEED_RANGE, 0.05, s.speed)
        with gui.add_folder("Overlays", expand_by_default=False):
            h["show_forces"] = gui.add_checkbox("Force vectors", False)
            h["show_wind"] = gui.add_checkbox("Wind arrows", False)
            h["show_strips"] = gui.add_checkbox("Pitch / roll strips", False)
        with gui.add_folder("Read-out (kite 0)"):
            self.readout = gui.add_markdown("")
        with gui.add_folder("Plots (last 30 s)"):
            x = np.zeros(2)
            self.plot_tension = gui.add_uplot(
                (x, x),
                (
                    viser.uplot.Series(label="t (s)"),
                    viser.uplot.Series(label="tension (N)", stroke="#c02", width=2),
                ),
                title="Line tension",
                height=140,
            )
            self.plot_alt = gui.add_uplot(
                (x, x),
                (
                    viser.uplot.Series(label="t (s)"),
                    viser.uplot.Series(label="altitude (m)", stroke="#06c", width=2),
                ),
                title="Altitude",
                height=140,
            )

        # ---------------------------------------------------------------- callbacks
        for key in SYNCED_SETTINGS:
            h[key].on_update(self._setting(key))
        h["kite"].on_update(self._guarded(lambda e: world.configure(kite=h["kite"].value)))
        h["painting"].on_update(self._guarded(lambda e: self._pick_painting(e)))
        h["upload"].on_upload(self._guarded(lambda e: self._upload(e)))
        h["tug"].on_click(self._steer(lambda i, by: world.tug(i, by=by)))
        reel.on_click(
            self._steer(
                lambda i, by: world.reel(
                    -REEL_STEP if reel.value.startswith("Reel in") else REEL_STEP, i, by=by
                )
            )
        )
        h["pause"].on_update(self._guarded(lambda e: world.pause(h["pause"].value)))
        step.on_click(self._guarded(lambda e: world.single_step()))
        reset.on_click(self._guarded(lambda e: world.reset()))
        for key in ("show_forces", "show_wind", "show_strips"):
            h[key].on_update(self._overlay(key))

        # Hotkeys (the command palette): the same actions as the buttons.
        # Tug and reel act on the kite of the browser that asks (its own kite).
        for label, hot, fn in (
            ("Quick tug", "T", lambda i, by: world.tug(i, by=by)),
            ("Reel in 5 m", "I", lambda i, by: world.reel(-REEL_STEP, i, by=by)),
            ("Let out 5 m", "O", lambda i, by: world.reel(REEL_STEP, i, by=by)),
        ):
            cmd = gui.add_command(label, hotkey=hot)  # type: ignore[arg-type]
            cmd.on_trigger(self._steer(fn))
        cmd = gui.add_command("Reset the kites", hotkey="R")  # type: ignore[arg-type]
        cmd.on_trigger(self._guarded(lambda e: world.reset()))

        scene.on_hand_drag = self._hand_drag
        self._last_controller: int | None = None
        #: (client id, kite index) of every refused hand drag (the last 100), for tests and logs.
        self.refused: deque[tuple[int | None, int]] = deque(maxlen=100)

        self.initial_camera()
        classroom.listeners.append(self._refresh_roles)
        server.on_client_connect(self._connect)
        server.on_client_disconnect(self._disconnect)

    # ------------------------------------------------------------------ guards

    def _guarded(self, fn: Callable[[Any], Any]) -> Callable[[Any], None]:
        """Run ``fn(event)`` for the controller (or the server); refuse others; never raise."""

        def cb(event: Any) -> None:
            if getattr(self._syncing, "on", False):
                return
            if not self.classroom.may_control(event.client_id):
                notify(
                    event.client,
                    "Spectating",
                    "Another browser is flying. Enter the host code in View to take over.",
                )
                self.sync_from_world()
                return
            try:
                fn(event)
            except Exception as e:  # bad input must never crash a callback
                notify(event.client, "Not applied", str(e), error=True)
                self.sync_from_world()

        return cb

    def _steer(self, fn: Callable[[int, int | None], Any]) -> Callable[[Any], None]:
        """Run ``fn(kite_index, by)`` on the asking browser's own kite (the server: kite 0)."""

        def cb(event: Any) -> None:
            cid = event.client_id
            index = 0 if cid is None else self.world.own_kite(cid)
            if index is None:
                notify(event.client, "No kite", "You fly no kite: take or add one under Kites.")
                return
            try:
                fn(index, cid)
            except Exception as e:  # a refused or bad input must never crash a callback
                notify(event.client, "Not applied", str(e), error=True)

        return cb

    def _hand_drag(self, index: int, event: Any) -> None:
        """A drag of kite ``index``'s hand marker: only its owner moves it (checked here and again
        by World.set_hand)."""
        cid = event.client_id
        try:
            self.world.set_hand(np.asarray(event.end_position, dtype=float), index, by=cid)
        except PermissionError as e:
            self.refused.append((cid, index))
            if event.phase == "start":
                notify(event.client, "Not your kite", str(e))
        except ValueError as e:
            notify(event.client, "Hand", str(e), error=True)

    def _setting(self, key: str) -> Callable[[Any], None]:
        return self._guarded(lambda e: self.world.configure(**{key: self.handles[key].value}))

    def _overlay(self, key: str) -> Callable[[Any], None]:
        def fn(e: Any) -> None:
            self.scene.set_overlays(**{key[5:]: bool(self.handles[key].value)})

        return self._guarded(fn)

    def _pick_painting(self, event: Any) -> None:
        name = self.handles["painting"].value
        self.scene.set_painting(scene_mod.load_painting(name), name)

    def _upload(self, event: Any) -> None:
        f = self.handles["upload"].value
        from app import textures

        try:
            rgb = textures.decode_upload(f.content, f.name)
        except textures.TextureError as e:
            notify(event.client, "Painting refused", str(e), error=True)
            return
        self.scene.set_painting(rgb, f.name)
        notify(event.client, "Painting", f"{f.name} is on the kite.")

    def sync_from_world(self) -> None:
        """Put the world's settings back into the shared widgets (undoing a refused change)."""
        s = self.world.settings
        self._syncing.on = True
        try:
            h = self.handles
            for key in SYNCED_SETTINGS:
                v = getattr(s, key)
                if key == "wind_dir_deg":
                    v = (v + 180.0) % 360.0 - 180.0
                h[key].value = v
            if s.kite in shapes.preset_names():
                h["kite"].value = s.kite
            h["pause"].value = self.world.paused
        finally:
            self._syncing.on = False

    # ------------------------------------------------------------------ per-browser views

    def _connect(self, client: Any) -> None:
        cid = client.client_id
        # A new browser starts at server.initial_camera (the overview); a preset picked later
        # is placed at once, or retried by the publisher until the browser has a camera.
        view: dict[str, Any] = {"client": client, "camera": "Overview", "placed": True}
        self._views[cid] = view
        with client.gui.add_folder("View"):
            view["role"] = client.gui.add_markdown("")
            cam = client.gui.add_dropdown("Camera", CAMERA_PRESETS, initial_value="Overview")
            view["camera_handle"] = cam
            code = client.gui.add_text("Host code", "")
            take = client.gui.add_button("Take control")
            view["handover"] = client.gui.add_dropdown("Hand control to", ("—",))
            give = client.gui.add_button("Hand over")

        @cam.on_update
        def _(_: Any) -> None:
            view["camera"] = cam.value
            self.place_camera(cid, force=True)

        @take.on_click
        def _(_: Any) -> None:
            if self.classroom.claim(cid, code.value):
                notify(client, "Classroom", "You are flying the kite.")
            else:
                notify(client, "Classroom", "That is not the host code.", error=True)

        @give.on_click
        def _(_: Any) -> None:
            target = view["handover"].value
            if target == "—" or not self.classroom.hand_over(cid, int(target.split()[-1])):
                notify(
                    client,
                    "Classroom",
                    "Only the flyer can hand over, to a connected browser.",
                    error=True,
                )

        self._kites_folder(client, view)
        self.classroom.join(cid)

    def _kites_folder(self, client: Any, view: dict[str, Any]) -> None:
        """This browser's "Kites" folder: the kites in the sky with their flyers, take / remove /
        assign one, launch a new one, and the read-out of its own (or the selected) kite."""
        cid = client.client_id
        g = client.gui
        with g.add_folder("Kites"):
            view["own"] = g.add_markdown("")
            view["kites"] = g.add_dropdown("Kite", self._kite_options())
            take = g.add_button("Take this kite")
            remove = g.add_button("Remove this kite", color="red")
            view["assign_to"] = g.add_dropdown("Give it to", ("nobody",))
            assign = g.add_button("Give (host)")
            preset = g.add_dropdown("New kite", shapes.preset_names())
            length = g.add_slider("New line (m)", *LINE_LENGTH_RANGE, 1.0, 30.0)
            add = g.add_button("Launch a new kite")
            view["kite_readout"] = g.add_markdown("")
        view["kite_options"] = view["kites"].options

        def selected() -> int | None:
            v = view["kites"].value
            try:
                return int(str(v).split()[1])
            except (IndexError, ValueError):
                return None

        def report(title: str, fn: Callable[[], Any]) -> None:
            try:
                notify(client, title, str(fn()))
            except (PermissionError, ValueError, TimeoutError) as e:
                notify(client, title, str(e), error=True)
            self.refresh_kite_lists()

        take.on_click(lambda _: report("Kites", lambda: self.take(cid, selected())))
        remove.on_click(lambda _: report("Kites", lambda: self.remove(cid, selected())))
        add.on_click(
            lambda _: report(
                "Kites",
                lambda: f"kite {self.add(cid, preset.value, float(length.value))} is up",
            )
        )

        def give() -> str:
            to = str(view["assign_to"].value)
            return self.assign(cid, selected(), None if to == "nobody" else int(to.split()[-1]))

        assign.on_click(lambda _: report("Kites", give))

    # -- kite actions (the policy, callable without a browser)

    def take(self, cid: int, index: int | None) -> str:
        """Browser ``cid`` takes kite ``index`` if nobody flies it (the host may take any)."""
        if index is None:
            raise ValueError("pick a kite first")
        if self.classroom.may_control(cid):
            self.world.set_owner(index, cid)
        else:
            self.world.take_kite(index, cid)
        return f"You fly kite {index}. Drag its hand marker; T tugs, I / O reel."

    def remove(self, cid: int | None, index: int | None) -> str:
        """The host removes any kite, a browser its own (never the last one)."""
        if index is None:
            raise ValueError("pick a kite first")
        if not self.classroom.may_control(cid) and self.world.owner(index) != cid:
            raise PermissionError(f"kite {index} is not yours to remove")
        self.world.remove_kite(index)
        return f"kite {index} is down"

    def add(self, cid: int | None, preset: str, line_length: float) -> int:
        """Launch a kite: the host launches a free one; another browser one it then flies (if it
        flies none yet)."""
        host = self.classroom.may_control(cid)
        if not host and cid is not None and self.world.own_kite(cid) is not None:
            raise PermissionError("you already fly a kite: remove it or let it go first")
        owner = None if host else cid
        return self.world.add_kite(preset, line_length=line_length, owner=owner)

    def assign(self, cid: int | None, index: int | None, to: int | None) -> str:
        """The host gives kite ``index`` to browser ``to`` (None frees it)."""
        if index is None:
            raise ValueError("pick a kite first")
        if not self.classroom.may_control(cid):
            raise PermissionError("only the host gives kites to browsers")
        if to is not None and to not in self.classroom.clients():
            raise ValueError(f"browser {to} is not connected")
        self.world.set_owner(index, to)
        return f"kite {index} goes to {'nobody' if to is None else f'browser {to}'}"

    def _kite_options(self) -> tuple[str, ...]:
        out = []
        for k in self.world.snapshot().kites:
            who = "free" if k.owner is None else f"browser {k.owner}"
            out.append(f"kite {k.index} · {k.kite.name} · {who}")
        return tuple(out)

    def refresh_kite_lists(self) -> None:
        """Every browser's kite list, "give to" list and own-kite line (on change only)."""
        opts = self._kite_options()
        browsers = ("nobody", *(f"browser {c}" for c in self.classroom.clients()))
        for cid, view in list(self._views.items()):
            try:
                if view.get("kite_options") != opts:
                    keep = view["kites"].value
                    view["kites"].options = opts
                    index = self.world.own_kite(cid)
                    mine = next((o for o in opts if o.startswith(f"kite {index} ")), None)
                    pick = keep if keep in opts else (mine or opts[0])
                    view["kites"].value = pick
                    view["kite_options"] = opts
                if tuple(view["assign_to"].options) != browsers:
                    view["assign_to"].options = browsers
                index = self.world.own_kite(cid)
                own = (
                    f"**You fly kite {index}.**"
                    if index is not None
                    else "You fly no kite: take a free one or launch one."
                )
                if view.get("own_text") != own:
                    view["own"].content = own
                    view["own_text"] = own
            except Exception:  # the browser may have just gone
                pass

    def _disconnect(self, client: Any) -> None:
        self._views.pop(client.client_id, None)
        self.world.release(client.client_id)
        self.classroom.leave(client.client_id)

    def _refresh_roles(self) -> None:
        ctrl = self.classroom.controller
        others = self.classroom.clients()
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
        for cid, view in list(self._views.items()):
            try:
                if cid == ctrl:
                    view["role"].content = "**You are flying.** Drag the orange hand."
                    opts = tuple(f"browser {c}" for c in others if c != cid) or ("—",)
                else:
                    view["role"].content = "**Spectating.** Enter the host code to fly."
                    opts = ("—",)
                view["handover"].options = opts
            except Exception:
                pass

    def initial_camera(self) -> None:
        """Every new browser starts from the side view of the launch."""
        pos, look = self._preset("Overview")
        ic = self.server.initial_camera
        ic.up = (0.0, 0.0, 1.0)
        ic.position = tuple(float(v) for v in pos)
        ic.look_at = tuple(float(v) for v in look)

    def _preset(self, mode: str) -> tuple[np.ndarray, np.ndarray]:
        snap = self.world.snapshot()
        k, hand = snap.kite_pos, snap.hand
        d = np.array(
            [
                math.cos(math.radians(snap.settings.wind_dir_deg)),
                math.sin(math.radians(snap.settings.wind_dir_deg)),
                0.0,
            ]
        )
        side = np.array([-d[1], d[0], 0.0])
        if mode == "All kites":  # just behind the row of flyers, looking up at every kite
            hands = np.array([kv.hand for kv in snap.kites])
            kites = np.array([kv.pos for kv in snap.kites])
            return hands.mean(axis=0) - 6.0 * d + np.array([0.0, 0.0, 1.5]), kites.mean(axis=0)
        if mode == "Flyer's eye":
            return hand - 1.5 * d + np.array([0, 0, 0.5]), k
        if mode == "Follow kite":
            return k - 4.0 * d + 1.5 * side + np.array([0, 0, 0.5]), k
        mid = 0.5 * (k + hand)
        reach = float(np.linalg.norm(k - hand))
        if mode == "Side view":
            return mid + (0.9 * reach + 6.0) * side + np.array([0, 0, 2.0]), mid
        # Overview: behind and beside the flyer, seeing the kite's painted face at an angle.
        return hand - 0.35 * reach * d + 0.3 * reach * side + np.array([0, 0, 3.0]), mid

    def place_camera(self, cid: int, force: bool = False) -> None:
        """Put browser ``cid``'s camera at its preset (follow-kite moves every frame)."""
        view = self._views.get(cid)
        if view is None:
            return
        mode = view["camera"]
        if mode != "Follow kite" and not force and view["placed"]:
            return
        pos, look = self._preset(mode)
        try:
            cam = view["client"].camera
            with view["client"].atomic():
                cam.up_direction = (0.0, 0.0, 1.0)
                cam.position = tuple(float(v) for v in pos)
                cam.look_at = tuple(float(v) for v in look)
            view["placed"] = True
        except Exception:  # the browser has not reported its camera yet, or has gone
            view["placed"] = False

    # ------------------------------------------------------------------ periodic refresh

    def refresh_readouts(self) -> None:
        """Read-out text and the feedback bar (call a few times a second)."""
        snap = self.world.snapshot()
        fb = float(np.linalg.norm(snap.feedback))
        self.feedback_bar.value = float(min(100.0, 100.0 * fb / FEEDBACK_BAR_FULL))
        self.feedback_text.content = f"Hand feels **{fb:.1f} N** (βF · string pull)"
        status = "paused" if snap.paused else f"{snap.physics_rate:.2f}× real time"
        self.readout.content = (
            f"| | |\n|---|---|\n"
            f"| altitude | {snap.kite_pos[2]:.1f} m |\n"
            f"| elevation | {snap.elevation_deg:.0f}° |\n"
            f"| line tension | {snap.tension:.1f} N |\n"
            f"| airspeed | {snap.airspeed:.1f} m/s |\n"
            f"| angle of attack | {math.degrees(snap.alpha):.0f}° |\n"
            f"| line out | {snap.line_length:.1f} m |\n"
            f"| physics | {snap.steps_per_s:.0f} steps/s, {status} |\n"
            f"| frames | {self.frame_rate:.0f} fps |"
        )
        self.refresh_kite_lists()
        for cid, view in list(self._views.items()):
            index = self.world.own_kite(cid)
            if index is None:
                v = str(view["kites"].value).split()
                index = int(v[1]) if len(v) > 1 and v[1].isdigit() else 0
            if index >= len(snap.kites):
                continue
            text = kite_readout(snap.kites[index])
            if view.get("readout_text") != text:
                try:
                    view["kite_readout"].content = text
                    view["readout_text"] = text
                except Exception:
                    pass

    frame_rate: float = 0.0

    def refresh_plots(self) -> None:
        hist = list(self.world.history)
        if len(hist) < 2:
            return
        a = np.array(hist, dtype=np.float64)
        t = a[:, 0] - a[-1, 0]
        self.plot_tension.data = (t, a[:, 1])
        self.plot_alt.data = (t, a[:, 2])

    def follow_cameras(self) -> None:
        for cid in list(self._views):
            self.place_camera(cid)


def kite_readout(k: Any) -> str:
    """Markdown read-out of one kite (an app.world.KiteView)."""
    fb = float(np.linalg.norm(k.feedback))
    who = "nobody" if k.owner is None else f"browser {k.owner}"
    return (
        f"**kite {k.index}** ({k.kite.name}), flown by {who} ({k.source})\n\n"
        f"| | |\n|---|---|\n"
        f"| altitude | {k.pos[2]:.1f} m |\n"
        f"| elevation | {k.elevation_deg:.0f}° |\n"
        f"| line tension | {k.tension:.1f} N |\n"
        f"| hand feels | {fb:.1f} N |\n"
        f"| airspeed | {k.airspeed:.1f} m/s |\n"
        f"| line out | {k.line_length:.1f} m |\n"
        f"| state | {k.outcome} |"
    )


def _preset_or_first(name: str) -> str:
    names = shapes.preset_names()
    return name if name in names else names[0]
