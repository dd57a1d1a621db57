"""``takoage serve``: the browser app. Wires the world (physics thread), the scene adapter, the
control panel and a publishing thread onto one viser server.

Threads: viser's own (websocket event loop, callback pool); ``takoage-physics`` (app.world);
``takoage-publish``, which every 1/fps s takes the latest snapshot and streams it through the
scene adapter, never from inside a physics step, and then every browser's read-outs (as fast as
the scene); widget values follow the world at 4 Hz, plots at 2 Hz, the wind-arrow overlay at 2 Hz.
Every published snapshot also feeds the replay recorder; while the host replays the sky to the
class (app.gui.replay) the publisher draws the replay's frames instead of the world's.
``takoage-viewers`` (app.gui.panel) reads each browser's drawn frame rate every 2 s.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import threading
import time
from typing import Any

from app.world import Settings, Snapshot, World
from physics import limits

EAGER_POLL = 0.004
"""s between looks for a new snapshot inside that window."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``serve`` flags (see README)."""
    parser.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to bind (default 127.0.0.1; 0.0.0.0 for a classroom network)",
    )
    parser.add_argument("--port", type=int, default=8080, help="port (default 8080; 0 = any free)")
    parser.add_argument(
        "--kite",
        default="rectangular",
        help="preset name (rectangular, diamond, yakko) or a kite .toml file",
    )
    parser.add_argument("--terrain", default="flat", help="terrain name (flat, slope, hill, ridge)")
    parser.add_argument(
        "--grid",
        type=int,
        choices=limits.get("fluid_grid").choices,
        default=16,
        help="fluid grid cells per axis (default 16)",
    )
    wind = limits.get("wind_speed")
    # A plain float: run() refuses a wind out of range (exit 2), also for a namespace of a script.
    parser.add_argument("--wind", type=float, default=5.0, help=f"wind speed ({wind.span()})")
    parser.add_argument("--wind-model", default="uniform", help="uniform, log or fluid")
    parser.add_argument(
        "--fps",
        type=float,
        default=30.0,
        help="scene frames streamed per second (default 30; 10..60)",
    )
    parser.add_argument("--host-code", default=None, help="classroom host code (default random)")
    parser.add_argument(
        "--device-port",
        type=int,
        default=None,
        help="UDP port for haptic-device daemons (default 8765, or any free one if it is taken; "
        "0 = any free; -1 = none)",
    )
    parser.add_argument(
        "--device-host",
        default="127.0.0.1",
        help="address devices connect to (default 127.0.0.1; off loopback they need a code)",
    )
    parser.add_argument(
        "--fight",
        action="store_true",
        help="a kite fight: every browser's Fight folder opens expanded and rounds run from the "
        "start (without it, only while someone plays; docs/fighting.md)",
    )
    parser.add_argument(
        "--lang",
        choices=("en", "ja"),
        default="en",
        help="the panel's language before a browser's own is known (each browser then uses "
        "?lang=ja|en in its address, or its own language, and can switch in the panel)",
    )
    parser.add_argument(
        "--lesson",
        default=None,
        metavar="FILE",
        help="a lesson file the class steps through, or a shipped lesson's name "
        "(wind_and_tension, tails_and_bow, wind_over_hill; docs/teaching.md)",
    )
    parser.add_argument(
        "--seconds-limit",
        type=float,
        default=0.0,
        help="stop after this many seconds (for tests; 0 = run until Ctrl-C)",
    )


class App:
    """One running app. ``App(settings, host, port).start()``; ``.stop()`` ends every thread.

    fps: scene frames per second. host_code: classroom code (random if None).
    device_host, device_port: the UDP endpoint for haptic-device daemons (port 0: any free one,
    see ``.devices.port``; None or < 0: no devices). device_port_or_any: when device_port is
    taken, any free one instead. fight: open every browser's Fight folder and run the fight's
    rounds from the start (a fighting lesson; without it rounds run only while someone plays).
    """

    def __init__(
        self,
        settings: Settings | None = None,
        host: str = "127.0.0.1",
        port: int = 8080,
        fps: float = 30.0,
        host_code: str | None = None,
        verbose: bool = False,
        device_host: str = "127.0.0.1",
        device_port: int | None = 0,
        device_port_or_any: bool = False,
        fight: bool = False,
        lang: str = "en",
        lesson: Any = None,
    ) -> None:
        import viser

        from app import gui, scene

        if not (math.isfinite(fps) and 1.0 <= fps <= 120.0):
            raise ValueError(f"fps must be within 1..120, got {fps}")
        self.fps = float(fps)
        self.world = World(settings, on_event=self._on_event)
        # Compile (or load the numba cache of) the step before anyone watches: a first compile
        # takes seconds and would otherwise stall the stream.
        self.world.run_blocks(1)
        self.server = viser.ViserServer(
            host=host, port=port, label="takoage 凧揚げ", verbose=verbose
        )
        self.host = host
        self.port = self.server.get_port()
        from app.device.hub import DeviceHub

        self.devices = (
            None
            if device_port is None or device_port < 0
            else DeviceHub(
                self.world,
                device_host,
                device_port,
                on_event=self._on_event,
                or_any=device_port_or_any,
            )
        )
        self.classroom = gui.Classroom(host_code)
        self.scene = scene.KiteScene(self.server, self.world.snapshot())
        from app.i18n import Words

        self.scene.t = Words(lang)
        self.panel = gui.ControlPanel(
            self.server,
            self.world,
            self.classroom,
            self.scene,
            fight=fight,
            lang=lang,
            lesson=lesson,
        )
        self._stop = threading.Event()
        self._nudged = threading.Event()
        self._eager_serial: int | None = None  # publish the first snapshot from this serial on
        self.panel.nudge = self.nudge
        self.panel.devices = self.devices
        #: The recorder and the class replay (app.gui.replay): fed every frame; while a replay is
        #: on the scene draws its frames instead of the world's.
        self.replay = self.panel.replay
        from app.gui import guards

        #: Client ids whose (forged) share requests were refused: no public address for a class.
        self.share_refused: list[int] = guards.install(self)
        self._thread: threading.Thread | None = None
        self.frames = 0
        #: The ground drawn last: (heightfield or None, heading deg), from a snapshot.
        self._last_terrain: tuple[Any, float] | None = None

    @property
    def url(self) -> str:
        host = "localhost" if self.host in ("127.0.0.1", "localhost") else self.host
        return f"http://{host}:{self.port}"

    def _on_event(self, kind: str, message: str) -> None:
        if not hasattr(self, "server"):
            return
        from app.gui import notify

        for client in list(self.server.get_clients().values()):
            notify(
                client,
                {"reset": "Reset", "error": "Problem"}.get(kind, "takoage"),
                message,
                error=kind in ("reset", "error"),
            )

    def nudge(self) -> None:
        """A player's input arrived (a drag, a widget, a key): publish its effect at once."""
        self._nudged.set()

    def start(self) -> App:
        self.world.start()
        if self.devices is not None:
            self.devices.start()
        self._thread = threading.Thread(target=self._publish, name="takoage-publish", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._nudged.set()
        if self._thread is not None:
            self._thread.join(5.0)
            self._thread = None
        self.panel.stop()
        if self.devices is not None:
            self.devices.stop()  # every device hears "bye" and ramps its force to zero
        self.world.stop()
        self.server.stop()

    def _terrain(self, snap: Snapshot) -> None:
        """Draw the ground the physics flies over in ``snap`` when it is not the one drawn: the
        snapshot's, never one made from the settings (while a fluid for a new wind direction or
        terrain is built, the physics keeps the old ground, and so does the drawing)."""
        key = (snap.ground, snap.ground_heading_deg)
        last = self._last_terrain
        if last is not None and last[0] is key[0] and last[1] == key[1]:
            return
        self._last_terrain = key
        self.scene.set_terrain(snap.ground_name, snap.ground, snap.ground_heading_deg)

    def _publish(self) -> None:
        """Stream a frame every 1/fps s, and as soon as a player's input shows in a snapshot
        (at most twice the frame rate), so the effect of an input goes out within about two
        physics blocks instead of waiting for the next tick."""
        period = 1.0 / self.fps
        next_t = time.perf_counter()
        last_read = last_plot = last_wind = 0.0
        count_t, count = time.perf_counter(), 0
        serial = -1
        last_frame = -1.0
        while not self._stop.is_set():
            now = time.perf_counter()
            try:
                snap = self.world.snapshot()
                due = now >= next_t
                eager = (
                    self._eager_serial is not None
                    and snap.serial >= self._eager_serial
                    and now - last_frame >= 0.5 * period
                )
                if due:
                    next_t = max(next_t + period, now - period)  # fell behind: skip, not burst
                if (due or eager) and snap.serial != serial:
                    if eager:
                        self._eager_serial = None
                        next_t = now + period  # the frame clock restarts from this frame
                    last_frame = now
                    serial = snap.serial
                    self.replay.feed(snap)
                    if not self.replay.active:
                        self.scene.update(snap)
                        self.panel.on_frame(snap)
                        self.frames += 1
                        count += 1
                if due and self.replay.draw():  # a replay on every screen (app.gui.replay)
                    self.frames += 1
                    count += 1
                if now - last_read > 0.25:
                    last_read = now
                    self._terrain(snap)
                    self.panel.sync()
                if now - last_plot > 0.5:
                    last_plot = now
                    self.panel.refresh_plots()
                if now - last_wind > 0.5:
                    last_wind = now
                    self.scene.update_wind(snap)
                if now - count_t >= 1.0:
                    self.panel.sent_fps = count / (now - count_t)
                    count_t, count = now, 0
            except Exception as e:  # a renderer hiccup must not stop the stream
                self._on_event("error", f"scene update failed: {e}")
                time.sleep(0.2)
            delay = next_t - time.perf_counter()
            if self._eager_serial is not None:
                # A player just acted: look for the snapshot that shows it every EAGER_POLL s.
                delay = min(delay, EAGER_POLL)
            if self._nudged.wait(max(delay, 0.0)):
                self._nudged.clear()
                # A block may be running as the input arrives (its snapshot misses it): the
                # second snapshot from now is the first that surely carries it.
                self._eager_serial = self.world.snapshot().serial + 2


def run(args: argparse.Namespace) -> int:
    """Start the app, print its address and host code, serve until Ctrl-C or --seconds-limit."""
    import sys

    try:
        wind = limits.check("wind_speed", float(args.wind))
    except ValueError as e:
        print(f"takoage serve: error: --wind: {e}", file=sys.stderr)
        return 2
    settings = Settings(
        kite=args.kite,
        terrain=args.terrain,
        grid=args.grid,
        wind_speed=wind,
        wind_model=args.wind_model,
    )
    from app.device.protocol import DEFAULT_PORT

    port = DEFAULT_PORT if args.device_port is None else args.device_port
    if not -1 <= port <= 65535:
        print(f"takoage serve: error: --device-port must be -1..65535, got {port}", file=sys.stderr)
        return 2
    lesson = None
    if getattr(args, "lesson", None):
        from app import lessons

        try:
            lesson = lessons.load(args.lesson)
        except ValueError as e:
            print(f"takoage serve: error: --lesson: {e}", file=sys.stderr)
            return 2
        # The sky starts at the lesson's first step.
        first = lesson.steps[0].sky
        settings = dataclasses.replace(settings, **first.sky, **first.kite)
    where = (
        "this computer only"
        if args.host in ("127.0.0.1", "localhost")
        else f"the network ({args.host})"
    )
    lang = str(getattr(args, "lang", "en"))
    try:
        serve_port = _first_start(args.host, args.port, lang, where)
    except (ValueError, OSError) as e:
        print(f"takoage serve: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("takoage serve: stopped", flush=True)
        return 0
    try:
        app = App(
            settings,
            host=args.host,
            port=serve_port,
            fps=args.fps,
            host_code=args.host_code,
            device_host=args.device_host,
            device_port=port,
            # Another server has the default: take any free port (printed below).
            device_port_or_any=args.device_port is None,
            fight=bool(getattr(args, "fight", False)),
            lang=lang,
            lesson=lesson,
        )
    except (ValueError, OSError) as e:
        print(f"takoage serve: error: {e}", file=sys.stderr)
        return 1
    app.start()
    print(f"takoage serve: open {app.url}  (listening on {where})", flush=True)
    print(f"takoage serve: host code {app.classroom.host_code}", flush=True)
    if app.devices is not None:
        print(
            f"takoage serve: devices on UDP {app.devices.host}:{app.devices.port} "
            f"(takoage device --backend sim|omni|gamepad"
            + ("" if app.devices.port == DEFAULT_PORT else f" --server :{app.devices.port}")
            + ")",
            flush=True,
        )
    t0 = time.monotonic()
    try:
        while args.seconds_limit <= 0 or time.monotonic() - t0 < args.seconds_limit:
            time.sleep(0.1)
    except KeyboardInterrupt:
        pass
    finally:
        app.stop()
    print("takoage serve: stopped", flush=True)
    return 0


def _first_start(host: str, port: int, lang: str, where: str) -> int:
    """The port to serve the app on: ``port``, or, when the physics kernels are not compiled
    yet (app.startup), the port of the page served while they compile, its address printed at
    once."""
    from app import startup, warm

    if not startup.needs_compile():
        return port
    warm.clear_stale()
    print(
        "takoage serve: the first start after an install or an update compiles the physics "
        f"(about {startup.EXPECTED_S:.0f} s); the page says when it is ready",
        flush=True,
    )

    def shown(url: str) -> None:
        print(f"takoage serve: open {url}  (listening on {where}; compiling first)", flush=True)

    return startup.serve_while_compiling(host, port, lang, shown)


def _main(argv: Any = None) -> int:
    ap = argparse.ArgumentParser(prog="takoage-serve")
    add_arguments(ap)
    return run(ap.parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(_main())
