"""The server's end of the device protocol: a UDP endpoint that pairs daemons with kites.

``DeviceHub(world).start()`` binds 127.0.0.1 (by default) and runs a thread,
``takoage-devices``, that answers each daemon: a ``hello`` pairs it with a kite (on loopback a
free kite pairs without a code; beyond loopback the daemon must present the code the kite's panel
shows), every ``state`` moves that kite's hand and is answered at once with the newest line model
(a ``cmd``), and a device silent for LOST_AFTER s is *lost*: its kite's hand stands still and
every browser is told. Pairing codes are guessed no faster than app.lockout allows, per sender
address and overall (a lock-out is told to ``alarms``: the app tells the host). After each
physics block the world hands each device its line's first segment
(:class:`physics.sim.LineEnd`) and the hub sends the fresh model.

Device frame → world: the flyer faces downwind; device +x (the user's right) is the flyer's
right, +y up, +z toward the user (upwind). A device position p (mm) puts the hand at
``home + R·(p − centre)·scale/1000`` m, where home is the kite's hand home, R turns the device's
axes into the flyer's for the present wind direction, and centre is set by re-centring.
"""

from __future__ import annotations

import math
import random
import secrets
import select
import socket
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from app import lockout
from app.device import protocol

LOST_AFTER = 0.1
"""s without a ``state`` after which a device is lost: its kite's hand freezes."""

FORGET_AFTER = 30.0
"""s after which a lost device is unpaired and its kite is free again."""

MODEL_STALE = 0.25
"""s: a line model older than this (the physics stopped or stalled) is not sent: the device's
watchdog then ramps its force to zero instead of holding a stale pull."""

NOTICE_EVERY = 10.0
"""s: the shortest time between two "device lost" notices for one device."""

TTL = 0.04
"""s a command may be used after it arrives (the daemon ramps to zero after it)."""

STATE_HZ = 500.0
"""The state rate the hub asks for."""

REEL_SPEED = 2.0
"""m/s a reel button or a full trigger moves the line."""

SCALE_RANGE = (0.2, 50.0)
"""m of hand travel per m of device travel the GUI offers."""

DEFAULT_SCALE = 10.0
"""A Touch's 160 mm across moves the hand 1.6 m: a flyer's arm."""

FORCE_CAP_DEFAULT = 2.0
"""N: a child-safe default cap (below a Touch's 3.3 N peak)."""

SLEW = 40.0
"""N/s: how fast the rendered force may change (3.3 N takes 80 ms: a tug, not a knock)."""


def _flyer_axes(wind_dir_deg: float) -> np.ndarray:
    """(3, 3): device axes (x right, y up, z toward the user) → world, for a flyer facing the
    wind's direction."""
    a = math.radians(wind_dir_deg)
    down = np.array([math.cos(a), math.sin(a), 0.0])  # downwind: the flyer faces it
    left = np.array([-math.sin(a), math.cos(a), 0.0])
    up = np.array([0.0, 0.0, 1.0])
    return np.column_stack([-left, up, -down])  # x right, y up, z toward the user (upwind)


@dataclass
class Prefs:
    """One kite's device settings (kept while the kite exists, whichever device pairs).
    force_cap: N, the child-safe cap. scale: m of hand travel per m of device travel.
    centre: (3,) mm, the device position that maps to the hand's home."""

    force_cap: float = FORCE_CAP_DEFAULT
    scale: float = DEFAULT_SCALE
    centre: np.ndarray = field(default_factory=lambda: np.zeros(3))


@dataclass
class DeviceStatus:
    """What the panel shows of one paired device. All rates in Hz, times in ms, forces in N.

    kite: its kite index. backend, model: from its hello. address: "host:port". lost: no state for
    LOST_AFTER s. state_hz, cmd_hz: messages a second over the last second. servo_hz: its loop's
    rate. rtt_ms: p50 of state → cmd round trips measured by the server (echo). force: (3,) N the
    device renders, device frame; force_n its magnitude. limits: names of the limits active now.
    dropped: packets refused by reason. max_force: N, its peak.
    """

    session: int
    kite: int
    backend: str
    model: str
    address: str
    lost: bool
    state_hz: float
    cmd_hz: float
    servo_hz: float
    rtt_ms: float
    force: tuple[float, float, float]
    force_n: float
    limits: tuple[str, ...]
    error: str
    dropped: dict[str, int]
    max_force: float


class DeviceSource:
    """One paired device as the world's input source for its kite (app.world.InputSource)."""

    def __init__(self, hub: DeviceHub, session: int, hello: protocol.Hello, address: Any) -> None:
        self.hub = hub
        self.session = session
        self.hello = hello
        self.address = address
        self.name = f"{hello.backend} device"
        self.lock = threading.Lock()
        self.state: protocol.State | None = None
        self.state_at = time.monotonic()  # s, hub clock: the newest state's arrival
        self.state_seq = -1
        self.lost = False
        self.told_lost = False  # the browsers were told it is lost (and not yet that it is back)
        self.told_lost_at = -math.inf  # s hub clock
        self.cmd_seq = 0
        self.model: tuple[Any, ...] | None = None  # the newest line model, device frame
        self.model_at = -math.inf  # s hub clock, when it was made
        self.prefs = Prefs()
        self.kite_id = -1
        self.kite = -1
        self.wind_dir = 0.0
        self.home = np.zeros(3)
        self.paused = False  # the sky was paused at the last block
        self.buttons = 0
        self.states_in: deque[float] = deque(maxlen=2000)
        self.cmds_out: deque[float] = deque(maxlen=2000)
        self.rtt: deque[float] = deque(maxlen=500)
        # (cmd seq, βF·F_spring (3,) N device frame) of the commands sent: what the device
        # should render under each (the panel's and the tests' reference).
        self.sent: deque[tuple[int, np.ndarray]] = deque(maxlen=20_000)
        self.dropped = protocol.Counters()

    # ------------------------------------------------------------------ mapping

    def to_world(self, pos_mm: Any) -> np.ndarray:
        """(3,) m world of a device position (3,) mm."""
        r = _flyer_axes(self.wind_dir)
        d = (np.asarray(pos_mm, dtype=float) - self.prefs.centre) * (self.prefs.scale / 1000.0)
        return self.home + r @ d

    def to_device(self, world: np.ndarray) -> np.ndarray:
        """(3,) mm device frame of a world point (3,) m."""
        r = _flyer_axes(self.wind_dir)
        return self.prefs.centre + r.T @ (np.asarray(world) - self.home) * (
            1000.0 / self.prefs.scale
        )

    # ------------------------------------------------------------------ InputSource

    def hand_target(self, t: float) -> np.ndarray | None:
        with self.lock:
            if self.lost or self.state is None:
                return None  # a lost device: the hand stands still
            return self.to_world(self.state.pos)

    def reel_rate(self, t: float, line_length: float) -> float | None:
        with self.lock:
            s = self.state
            rate = 0.0
            if s is not None and not self.lost:
                rate = s.reel * REEL_SPEED
                if s.buttons & protocol.REEL_IN:
                    rate = -REEL_SPEED
                elif s.buttons & protocol.REEL_OUT:
                    rate = REEL_SPEED
        # None once the reel stops: the world then keeps the line at the length it has.
        return rate if rate != 0.0 else None

    def on_feedback(self, t: np.ndarray, hand_force: np.ndarray, tension: np.ndarray) -> None:
        pass

    def on_snapshot(self, snap: Any, kite: int) -> None:
        """Before each block (physics thread): the sky (an app.world.Snapshot) and which kite
        this is now; its hand's home and the wind direction map the device to the world."""
        view = snap.kites[kite]
        with self.lock:
            self.kite, self.kite_id = kite, int(view.id)
            self.wind_dir = float(snap.settings.wind_dir_deg)
            self.home = np.array(view.launch, dtype=float)
            self.paused = bool(snap.paused)

    def on_line_end(self, end: Any, kite: int, kite_id: int, wind_dir_deg: float) -> None:
        """After each block (physics thread): the line's first segment (physics.sim.LineEnd),
        which kite this is now; builds the model and sends it."""
        with self.lock:
            self.kite, self.kite_id, self.wind_dir = kite, kite_id, wind_dir_deg
            self.prefs = self.hub.prefs_for(kite_id)
            self.model = self._model(end)
            self.model_at = self.hub.clock()
            paused = self.paused
        self.hub.send_cmd(self, paused)

    def _model(self, end: Any) -> tuple[Any, ...]:
        """(anchor, ref, ref_vel, stiffness, rest, beta_f, damping, feedback) in the device frame:
        mm, mm, mm/s, N/mm, mm, 1, N·s/mm, (3,) N βF·F_spring; rest is set so that the model's
        force at ref is the physics' |F_spring| exactly."""
        k_mm = self.prefs.scale / 1000.0  # m of world per mm of device
        r = _flyer_axes(self.wind_dir)
        anchor = self.to_device(end.anchor)
        ref = self.to_device(end.hand)
        # The damping acts on the stylus's velocity relative to its own in the newest state,
        # not to the physics hand's: that one moves block by block (a piecewise-linear path),
        # and its zigzag would come through the damping as a buzz.
        ref_vel = (
            np.asarray(self.state.vel, dtype=float)
            if self.state is not None
            else r.T @ np.asarray(end.hand_vel) / k_mm
        )
        # N/mm: an inextensible line gets the protocol's top (the daemon softens it anyway).
        stiffness = min(float(end.stiffness) * k_mm, 100.0)
        damping = min(float(end.damping) * k_mm, 100.0)  # N·s/mm
        length = float(np.linalg.norm(anchor - ref))
        pull = float(np.linalg.norm(end.force))
        rest = length - pull / stiffness if stiffness > 0 else length
        return (
            protocol.vec(anchor),
            protocol.vec(ref),
            protocol.vec(np.clip(ref_vel, -1e5, 1e5)),
            stiffness,
            float(np.clip(rest, -1e4, 1e4)),
            float(end.beta_f),
            damping,
            end.beta_f * (r.T @ np.asarray(end.force, dtype=float)),
        )


def _is_loopback(address: Any) -> bool:
    host = str(address[0])
    return host.startswith("127.") or host in ("::1", "localhost")


class DeviceHub:
    """The device endpoint for ``world`` (app.world.World). host, port: where to listen (port 0:
    any free one; see ``.port``). or_any: when ``port`` is taken, listen on any free one
    instead (``takoage serve``'s default port, so that a second server on one computer still
    starts: deciding at bind time, not by a probe seconds before it, leaves no race between two
    servers starting together). on_event(kind, message): told of pairings and lost devices
    (the app shows them to every browser). clock: s, monotonic (also the pairing codes'
    lock-outs'). ``alarms``: called with an app.lockout.Alarm when a sender (``who``: its host
    address) or every sender (``who`` None) is locked out of trying pairing codes."""

    def __init__(
        self,
        world: Any,
        host: str = "127.0.0.1",
        port: int = protocol.DEFAULT_PORT,
        on_event: Callable[[str, str], None] | None = None,
        clock: Callable[[], float] = time.monotonic,
        or_any: bool = False,
    ) -> None:
        self.world = world
        self.host = host
        self.on_event = on_event or (lambda kind, message: None)
        self.clock = clock
        family = socket.AF_INET6 if ":" in host else socket.AF_INET
        self.sock = socket.socket(family, socket.SOCK_DGRAM)
        try:
            try:
                self.sock.bind((host, int(port)))
            except OSError:
                if not or_any or int(port) == 0:
                    raise
                self.sock.bind((host, 0))
        except OSError as e:
            self.sock.close()
            raise OSError(
                f"cannot listen for devices on UDP {host}:{port} ({e.strerror or e}); "
                "pass --device-port with a free port, or 0 for any"
            ) from e
        self.sock.setblocking(False)
        self.port = int(self.sock.getsockname()[1])
        self.dropped = protocol.Counters()
        self._lock = threading.Lock()
        self._devices: dict[int, DeviceSource] = {}  # session -> device
        self._prefs: dict[int, Prefs] = {}  # kite slot id -> prefs
        self._codes: dict[int, str] = {}  # kite slot id -> pairing code
        self._seq = 0
        self._stop = threading.Event()
        self._next_bound_check = 0.0
        self._thread: threading.Thread | None = None
        self._rng = random.Random(secrets.randbits(64))
        #: Tries of pairing codes, by sender host (a daemon picks any source port it likes).
        self.guard = lockout.Guard(lambda: self.clock())
        self.alarms: list[Callable[[lockout.Alarm], None]] = self.guard.listeners

    # ------------------------------------------------------------------ lifecycle

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name="takoage-devices", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Say bye to every device (its force ramps to zero), unbind them and close."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        for dev in list(self._devices.values()):
            self._send(
                protocol.Bye(
                    protocol.VERSION, dev.session, self._next(), self.clock(), "the server stopped"
                ),
                dev.address,
            )
            self._unpair(dev, tell=False)
        self.sock.close()

    # ------------------------------------------------------------------ settings

    def prefs_for(self, kite_id: int) -> Prefs:
        with self._lock:
            return self._prefs.setdefault(kite_id, Prefs())

    def _kite_id(self, kite: int) -> int:
        kites = self.world.snapshot().kites
        if not 0 <= kite < len(kites):  # a negative index must not wrap to the last kite
            raise IndexError(f"there is no kite {kite} (the sky has {len(kites)})")
        return int(kites[kite].id)

    def code(self, kite: int) -> str:
        """The pairing code kite ``kite``'s panel shows (six digits, stable while it exists)."""
        kid = self._kite_id(kite)
        with self._lock:
            if kid not in self._codes:
                taken = set(self._codes.values())
                code = f"{self._rng.randrange(10**6):06d}"
                while code in taken:
                    code = f"{self._rng.randrange(10**6):06d}"
                self._codes[kid] = code
            return self._codes[kid]

    def set_prefs(
        self, kite: int, force_cap: float | None = None, scale: float | None = None
    ) -> None:
        """Kite ``kite``'s child-safe force cap (N, 0..3.3... up to 10) and hand scale (m per m,
        SCALE_RANGE); ValueError naming a bad value."""
        p = self.prefs_for(self._kite_id(kite))
        if force_cap is not None:
            if not (math.isfinite(force_cap) and 0.0 <= force_cap <= 10.0):
                raise ValueError(f"force cap must be within 0..10 N, got {force_cap}")
            p.force_cap = float(force_cap)
        if scale is not None:
            if not (math.isfinite(scale) and SCALE_RANGE[0] <= scale <= SCALE_RANGE[1]):
                raise ValueError(
                    f"device scale must be within {SCALE_RANGE[0]}..{SCALE_RANGE[1]}, got {scale}"
                )
            # Keep the hand where it is: the centre moves so the device's present position
            # maps to the same world point under the new scale.
            dev = self.device_for(kite)
            if dev is not None and dev.state is not None:
                with dev.lock:
                    here = dev.to_world(dev.state.pos)
                    p.scale = float(scale)
                    dev.prefs = p
                    r = _flyer_axes(dev.wind_dir)
                    p.centre = np.asarray(dev.state.pos) - r.T @ (here - dev.home) * (
                        1000.0 / p.scale
                    )
            else:
                p.scale = float(scale)

    def recentre(self, kite: int) -> None:
        """The device's present position becomes the hand's home for kite ``kite``."""
        dev = self.device_for(kite)
        if dev is None or dev.state is None:
            raise ValueError(f"no device steers kite {kite}")
        with dev.lock:
            dev.prefs.centre = np.asarray(dev.state.pos, dtype=float).copy()

    def device_for(self, kite: int) -> DeviceSource | None:
        with self._lock:
            devs = list(self._devices.values())
        return next((d for d in devs if d.kite == kite), None)

    def devices(self) -> list[DeviceStatus]:
        """Every paired device's status now."""
        now = self.clock()
        with self._lock:
            devs = list(self._devices.values())
        out = []
        for d in devs:
            with d.lock:
                s = d.state
                force = s.force if s is not None else (0.0, 0.0, 0.0)
                out.append(
                    DeviceStatus(
                        session=d.session,
                        kite=d.kite,
                        backend=d.hello.backend,
                        model=d.hello.model,
                        address=f"{d.address[0]}:{d.address[1]}",
                        lost=d.lost,
                        state_hz=_rate(d.states_in, now),
                        cmd_hz=_rate(d.cmds_out, now),
                        servo_hz=s.servo_hz if s is not None else 0.0,
                        rtt_ms=float(np.median(d.rtt)) * 1000.0 if d.rtt else math.nan,
                        force=force,
                        force_n=float(np.linalg.norm(force)),
                        limits=tuple(protocol.flag_words(s.flags)) if s is not None else (),
                        error=s.error if s is not None else "",
                        dropped=dict(d.dropped.counts),
                        max_force=d.hello.max_force,
                    )
                )
        return out

    # ------------------------------------------------------------------ the thread

    def _next(self) -> int:
        self._seq += 1
        return self._seq

    def _send(self, m: protocol.Message, address: Any) -> None:
        try:
            self.sock.sendto(protocol.encode(m), address)
        except (BlockingIOError, InterruptedError, OSError):
            pass  # a full buffer or a vanished peer: the newest message will follow

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                ready, _, _ = select.select([self.sock], [], [], 0.005)
            except (OSError, ValueError):
                break
            now = self.clock()
            if ready:
                for _ in range(256):
                    try:
                        data, address = self.sock.recvfrom(65536)
                    except (BlockingIOError, InterruptedError):
                        break
                    except OSError:
                        break  # e.g. an ICMP error from a daemon that went away
                    try:
                        self._handle(data, address, now)
                    except Exception as e:  # nothing a packet does stops the endpoint
                        self.dropped.add("malformed", f"handling failed: {e}")
            self._watch(now)

    def _handle(self, data: bytes, address: Any, now: float) -> None:
        try:
            m = protocol.decode(data)
        except protocol.Refused as e:
            dev = self._by_address(address)
            (dev.dropped if dev else self.dropped).add(e.reason, str(e))
            return
        if isinstance(m, protocol.Hello):
            self._hello(m, address, now)
        elif isinstance(m, protocol.State):
            dev = self._devices.get(m.session)
            if dev is None or dev.address != address:
                self.dropped.add("session", f"state of unknown session {m.session}")
                self._send(
                    protocol.Refuse(
                        protocol.VERSION,
                        self._next(),
                        now,
                        "not paired (the server restarted?): say hello again",
                    ),
                    address,
                )
                return
            self._state(dev, m, now)
        elif isinstance(m, protocol.Bye):
            dev = self._devices.get(m.session)
            if dev is not None and dev.address == address:
                self._unpair(dev, tell=True, why="it stopped")
        else:
            self.dropped.add("malformed", f"unexpected {type(m).__name__} from a device")

    def _by_address(self, address: Any) -> DeviceSource | None:
        with self._lock:
            return next((d for d in self._devices.values() if d.address == address), None)

    def _hello(self, m: protocol.Hello, address: Any, now: float) -> None:
        dev = self._by_address(address)
        if dev is not None:  # a repeated hello (our welcome was lost): welcome again
            self._welcome(dev, now)
            return
        try:
            kite = self._pick_kite(m, address)
            session = self._rng.randrange(1, 2**31)
            dev = DeviceSource(self, session, m, address)
            dev.state_at = now
            snap = self.world.snapshot()
            dev.kite, dev.kite_id = kite, int(snap.kites[kite].id)
            dev.wind_dir = snap.settings.wind_dir_deg
            dev.home = self.world.hand_home(kite)
            dev.prefs = self.prefs_for(dev.kite_id)
            self.world.register_source(dev, kite)
        except (ValueError, PermissionError, IndexError) as e:
            self._send(protocol.Refuse(protocol.VERSION, self._next(), now, str(e)), address)
            return
        with self._lock:
            self._devices[session] = dev
        self._welcome(dev, now)
        self.on_event("device", f"A {m.backend} device ({m.model}) now steers kite {kite}.")

    def _pick_kite(self, m: protocol.Hello, address: Any) -> int:
        snap = self.world.snapshot()
        steered = {d.kite for d in self._devices.values()}
        free = [k for k in range(len(snap.kites)) if k not in steered]
        if m.code:
            codes = [self.code(k) for k in range(len(snap.kites))]
            verdict = self.guard.check(str(address[0]), m.code, codes)
            if verdict.match is not None:
                if verdict.match not in free:
                    raise ValueError(f"kite {verdict.match} already has a device")
                return verdict.match
            if verdict.wait_s > 0.0:
                wait = math.ceil(verdict.wait_s)
                if verdict.everyone:
                    raise PermissionError(
                        f"too many wrong pairing codes: no device pairs by code for {wait} s"
                    )
                raise PermissionError(
                    f"too many wrong pairing codes from {address[0]}: try again in {wait} s"
                )
            raise ValueError("no kite has that pairing code (the kite's panel shows it)")
        if not _is_loopback(address):
            raise PermissionError(
                "a device beyond this computer needs the pairing code its kite's panel shows "
                "(takoage device --code CODE)"
            )
        if m.kite >= 0:
            if m.kite >= len(snap.kites):
                raise ValueError(f"there is no kite {m.kite} (the sky has {len(snap.kites)})")
            if m.kite not in free:
                raise ValueError(f"kite {m.kite} already has a device")
            return m.kite
        if not free:
            raise ValueError("every kite already has a device")
        return free[0]

    def _welcome(self, dev: DeviceSource, now: float) -> None:
        self._send(
            protocol.Welcome(
                protocol.VERSION,
                self._next(),
                now,
                dev.session,
                dev.kite,
                TTL,
                STATE_HZ,
                f"Kite {dev.kite}: move the device to fly it.",
            ),
            dev.address,
        )

    def _state(self, dev: DeviceSource, m: protocol.State, now: float) -> None:
        if m.seq <= dev.state_seq:
            dev.dropped.add("stale", f"state {m.seq} after {dev.state_seq}")
            return
        was_lost = dev.lost
        with dev.lock:
            pressed = m.buttons & ~dev.buttons
            dev.buttons = m.buttons
            dev.state, dev.state_seq, dev.state_at = m, m.seq, now
            dev.lost = False
            dev.states_in.append(now)
            if m.echo_t > 0:
                dev.rtt.append(now - m.echo_t)
        if was_lost and dev.told_lost:
            dev.told_lost = False
            self.on_event("device", f"Device on kite {dev.kite} is back.")
        self.send_cmd(dev)
        if pressed & protocol.TUG:
            try:
                self.world.tug(dev.kite)
            except (ValueError, PermissionError, IndexError):
                pass
        if pressed & protocol.RECENTRE:
            with dev.lock:
                dev.prefs.centre = np.asarray(m.pos, dtype=float).copy()

    def send_cmd(self, dev: DeviceSource, paused: bool | None = None) -> None:
        """Send ``dev`` the newest line model (any thread). paused: whether the sky is paused
        (None: ask the world; the physics thread, which may not, says it)."""
        now = self.clock()
        if paused is None:
            paused = bool(self.world.paused)
        with dev.lock:
            model, s = dev.model, dev.state
            if model is None or s is None:
                return
            if now - dev.model_at > MODEL_STALE and not (paused and self.world.alive):
                return  # the physics has stopped: silence, and the device's watchdog acts
            dev.cmd_seq += 1
            seq = dev.cmd_seq
            cap = min(dev.prefs.force_cap, dev.hello.max_force)
        anchor, ref, ref_vel, k, rest, beta, c, feedback = model
        cmd = protocol.Cmd(
            v=protocol.VERSION,
            session=dev.session,
            seq=seq,
            t=now,
            echo_seq=s.seq,
            echo_t=s.t,
            ttl=TTL,
            anchor=anchor,
            ref=ref,
            ref_vel=(0.0, 0.0, 0.0) if paused else ref_vel,
            stiffness=k,
            rest=rest,
            damping=c,
            beta_f=min(max(beta, 0.0), 10.0),
            force_cap=cap,
            slew=SLEW,
            enabled=beta > 0 and dev.kite >= 0,
        )
        self._send(cmd, dev.address)
        with dev.lock:
            dev.cmds_out.append(now)
            dev.sent.append((seq, feedback))

    def _watch(self, now: float) -> None:
        with self._lock:
            devs = list(self._devices.values())
        if now >= self._next_bound_check:
            self._next_bound_check = now + 0.05
            for dev in devs:
                if self.world.steered_kite(dev) is None:  # its kite was removed
                    self._send(
                        protocol.Refuse(
                            protocol.VERSION, self._next(), now, "its kite was removed"
                        ),
                        dev.address,
                    )
                    self._unpair(dev, tell=True, why="its kite was removed")
            devs = [d for d in devs if d.session in self._devices]
        for dev in devs:
            quiet = now - dev.state_at
            if quiet > LOST_AFTER and not dev.lost:
                with dev.lock:
                    dev.lost = True
                # A device that drops out again and again (a loaded machine) is told once per
                # NOTICE_EVERY s; its panel shows every drop-out.
                if now - dev.told_lost_at >= NOTICE_EVERY:
                    dev.told_lost_at = now
                    dev.told_lost = True
                    self.on_event(
                        "error", f"Device on kite {dev.kite} lost: its hand stands still."
                    )
            if quiet > FORGET_AFTER:
                self._unpair(dev, tell=True, why=f"silent for {FORGET_AFTER:.0f} s")

    def _unpair(self, dev: DeviceSource, tell: bool, why: str = "") -> None:
        with self._lock:
            self._devices.pop(dev.session, None)
        try:
            self.world.unregister_source(dev)
        except Exception:
            pass
        if tell:
            self.on_event("device", f"The device on kite {dev.kite} left ({why}).")


def _rate(times: deque[float], now: float) -> float:
    """Events a second over the last second of ``times`` (s)."""
    n = sum(1 for t in times if now - t <= 1.0)
    return float(n)
