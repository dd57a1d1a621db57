"""The ``gamepad`` backend: fly with a game controller through pygame (SDL2); the line's pull
becomes rumble.

The left stick moves a virtual hand: its deflection (past a dead zone, :data:`DEAD_ZONE`) is a
velocity, :data:`SPEED` mm/s at full tilt, integrated into a position that stays inside a virtual
workspace box (a Touch's by default: ±80 × ±60 × ±35 mm), in the protocol's device frame: stick
right → +x right, stick up (a negative SDL axis value) → +y up. The right stick's vertical axis
moves the hand in z: pulled back (toward the player, a positive SDL value) → +z toward the user,
so a quick pull back on it is a tug on the line. The right trigger lets line out and the left
reels in: ``Sample.reel`` = right − left in [−1, 1] (> 0 lets out; SDL triggers rest at −1 and go
to +1). Button A → TUG, Y or Start → RECENTRE. Which axis and button is which depends on the
driver: :data:`LAYOUTS` has SDL's game-controller order ("default") and the Linux xpad driver's
("xbox360", triggers on axes 2 and 5).

A gamepad cannot push, so the force rumbles (:meth:`GamepadDevice.write`): the low-frequency motor
follows the steady pull, |F| / :data:`FULL_RUMBLE` (10 N of line tension is full rumble, the
``max_force`` of its limits), and the high-frequency motor follows quick changes of the pull,
|(|F| − its 0.1 s running mean)| / :data:`JOLT_FULL` (a 1 N jolt is a full buzz). Each
``Joystick.rumble`` replaces the effect before it, so it is called only when a strength changed by
more than :data:`RUMBLE_STEP` (at most every :data:`RUMBLE_GAP` s) or before the effect's
:data:`RUMBLE_MS` run out (less than :data:`RUMBLE_MARGIN` s left), never every tick;
``stop_rumble`` when the force is zero and on close. A pad that cannot rumble (``rumble`` returns
False) is asked no more, and says so once in ``rumble_supported``.

SDL only updates a joystick's state when its events are pumped, and pygame's event functions
refuse to run without SDL's video subsystem ("video system not initialized"), so ``open``
initialises pygame.display as well as pygame.joystick, with SDL's "dummy" video driver unless
SDL_VIDEODRIVER says otherwise: no window is opened and no display is needed. Events are drained
(``pygame.event.get``, which pumps) at most every :data:`PUMP_S` s; a JOYDEVICEREMOVED for this pad
or a pygame.error reads as the error "gamepad disconnected" (the servo's force, so the rumble,
goes to zero), and the pad is taken back when it is plugged in again.
"""

from __future__ import annotations

import importlib
import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from app.device import protocol, servo
from app.device.backends import DeviceInfo, DeviceUnavailable, Sample

SPEED = 150.0
"""mm/s: the virtual hand's speed at full stick deflection."""

DEAD_ZONE = 0.12
"""stick deflection (0..1) below which a stick reads zero: a resting stick is never exactly
centred, and its drift must not walk the hand away."""

TRIGGER_DEAD_ZONE = 0.05
"""trigger travel (0..1) below which a trigger reads released (its rest is a little noisy)."""

FULL_RUMBLE = 10.0
"""N of line tension that is full low-frequency rumble: the notional max_force of a gamepad."""

JOLT_FULL = 1.0
"""N: a change of the pull from its recent mean that is a full high-frequency buzz."""

JOLT_TAU = 0.1
"""s: the time constant of the pull's running mean the jolt is measured from."""

RUMBLE_MS = 200
"""ms: the length of each rumble effect (the pad stops by itself if the daemon dies)."""

RUMBLE_MARGIN = 0.06
"""s: an effect with less than this left is renewed."""

RUMBLE_STEP = 0.03
"""a change of either strength (0..1) bigger than this is sent."""

RUMBLE_GAP = 0.01
"""s: the shortest time between two rumble calls for a change (a stop is never delayed)."""

RUMBLE_MIN = 0.02
"""strength (0..1) below which the motors are stopped rather than driven (they cannot spin)."""

PUMP_S = 0.004
"""s between event pumps: the pad reports at 125..1000 Hz, the hand need not see every report."""

MAX_DT = 0.05
"""s: the longest step the hand integrates at once (a stalled loop does not make it jump)."""

DISCONNECTED = "gamepad disconnected"
"""The reading's error while the pad is gone."""


@dataclass(frozen=True)
class Layout:
    """Which SDL joystick axis and button does what (indices as pygame numbers them).

    left_x, left_y: the left stick's axes. right_y: the right stick's vertical axis (z).
    trigger_left, trigger_right: the triggers' axes (−1 at rest, +1 pressed). tug, recentre:
    the buttons that send TUG and RECENTRE. An index the pad does not have reads at rest."""

    left_x: int = 0
    left_y: int = 1
    right_y: int = 3
    trigger_left: int = 4
    trigger_right: int = 5
    tug: tuple[int, ...] = (0,)  # A
    recentre: tuple[int, ...] = (3, 7)  # Y, Start


LAYOUTS = {
    "default": Layout(),
    "xbox360": Layout(right_y=4, trigger_left=2, trigger_right=5),
}
"""Named layouts: "default" is SDL's game-controller axis order (its HIDAPI drivers: Xbox One and
Series, PlayStation, Switch Pro), "xbox360" the Linux xpad driver's (an Xbox 360 pad)."""


def dead_zone(v: np.ndarray, zone: float) -> np.ndarray:
    """A stick's deflection ``v`` (n,) in −1..1 with a radial dead zone of ``zone``: zero inside,
    rescaled so the edge of the zone is zero and full deflection is still 1 (no jump)."""
    v = np.asarray(v, dtype=float)
    mag = float(np.linalg.norm(v))
    if not math.isfinite(mag) or mag <= zone:
        return np.zeros_like(v)
    return v * (min(1.0, (mag - zone) / (1.0 - zone)) / mag)


def trigger(value: float, zone: float = TRIGGER_DEAD_ZONE) -> float:
    """A trigger's SDL axis ``value`` (−1 at rest .. +1 pressed) as travel 0..1, past ``zone``."""
    t = (float(value) + 1.0) / 2.0
    if not math.isfinite(t) or t <= zone:
        return 0.0
    return min(1.0, (t - zone) / (1.0 - zone))


class GamepadDevice:
    """A game controller. index: pygame's joystick number. layout: a LAYOUTS name or a Layout.
    speed: mm/s at full stick. dead_zone: stick deflection 0..1 read as zero. workspace_min,
    workspace_max: (3,) mm, the virtual hand's box (device frame). full_rumble: N of line tension
    that is full rumble.

    After ``open``: model (the pad's name), limits (notional: see the module). Each read: pos
    (3,) mm and vel (3,) mm/s of the virtual hand, buttons (protocol bits), reel (−1..1), error
    ("" or DISCONNECTED). Each write: low, high (0..1) the rumble strengths wanted;
    rumble_supported: False once the pad said it cannot rumble; rumble_calls: rumbles sent."""

    name = "gamepad"

    def __init__(
        self,
        index: int = 0,
        layout: str | Layout = "default",
        speed: float = SPEED,
        dead_zone: float = DEAD_ZONE,
        workspace_min: tuple[float, float, float] = (-80.0, -60.0, -35.0),
        workspace_max: tuple[float, float, float] = (80.0, 60.0, 35.0),
        full_rumble: float = FULL_RUMBLE,
    ) -> None:
        if isinstance(layout, str):
            if layout not in LAYOUTS:
                raise ValueError(
                    f"unknown gamepad layout {layout!r}; choose one of {', '.join(LAYOUTS)}"
                )
            layout = LAYOUTS[layout]
        if index < 0:
            raise ValueError(f"the gamepad index must be 0 or more, got {index}")
        if not 0 < speed <= 1e4:
            raise ValueError(f"the hand's speed must be within 0..1e4 mm/s, got {speed}")
        if not 0 <= dead_zone < 1:
            raise ValueError(f"the dead zone must be within 0..1, got {dead_zone}")
        if not 0 < full_rumble <= 100:
            raise ValueError(f"full_rumble must be within 0..100 N, got {full_rumble}")
        self.index = int(index)
        self.layout = layout
        self.speed = float(speed)
        self.dead_zone = float(dead_zone)
        # Notional limits: the virtual hand does not move under the force, so nothing buzzes;
        # the stiffness and damping limits only keep the servo's softening out of the way.
        self.limits = servo.Limits(
            max_force=float(full_rumble),
            continuous_force=float(full_rumble),
            max_stiffness=1.0,
            max_damping=0.01,
            workspace_min=workspace_min,
            workspace_max=workspace_max,
        )
        self.lo = np.asarray(workspace_min, dtype=float)
        self.hi = np.asarray(workspace_max, dtype=float)
        if not np.all(self.lo < self.hi) or not np.all((self.lo <= 0) & (self.hi >= 0)):
            raise ValueError(
                f"the workspace {workspace_min}..{workspace_max} must hold the centre (0, 0, 0)"
            )
        self.model = ""
        self.pos = np.zeros(3)
        self.vel = np.zeros(3)
        self.buttons = 0
        self.reel = 0.0
        self.error = ""
        self.low = 0.0
        self.high = 0.0
        self.rumble_supported = True
        self.rumble_calls = 0
        self.notes: list[str] = []
        self._pg: Any = None
        self._js: Any = None
        self._instance: int | None = None
        self._naxes = 0
        self._nbuttons = 0
        self._stick = np.zeros(3)  # mm/s the sticks ask for
        self._read_at: float | None = None
        self._pumped_at = -math.inf
        self._wrote_at: float | None = None
        self._mean = 0.0  # N, the pull's running mean
        self._rumbling = False
        self._sent = (0.0, 0.0)
        self._sent_at = -math.inf

    # ------------------------------------------------------------------ open

    def open(self) -> DeviceInfo:
        """Start SDL's joystick support and take pad ``index``; DeviceUnavailable when pygame or
        a pad is missing."""
        # Read the pad while another window has the focus (the browser flying the kite).
        os.environ.setdefault("SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS", "1")
        os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # the event pump needs video: no window
        os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
        try:
            pg = importlib.import_module("pygame")
        except ImportError as e:
            raise DeviceUnavailable(
                f"the gamepad backend needs pygame ({e}): pip install pygame"
            ) from None
        try:
            pg.display.init()
            pg.joystick.init()
            count = int(pg.joystick.get_count())
        except pg.error as e:
            raise DeviceUnavailable(
                f"SDL could not start its joystick support ({e}); with SDL_VIDEODRIVER set, try "
                "SDL_VIDEODRIVER=dummy"
            ) from None
        if count == 0:
            pg.joystick.quit()
            pg.display.quit()
            raise DeviceUnavailable(
                "no gamepad found: plug one in (or pair it over Bluetooth) and check that you "
                "may read /dev/input (e.g. that it shows in `ls /dev/input/js*`)"
            )
        if self.index >= count:
            pg.joystick.quit()
            pg.display.quit()
            raise DeviceUnavailable(f"no gamepad {self.index}: {count} found (0..{count - 1})")
        self._pg = pg
        try:
            self._attach(self.index)
        except pg.error as e:
            self.close()
            raise DeviceUnavailable(f"cannot open gamepad {self.index}: {e}") from None
        return DeviceInfo("gamepad", self.model, self.limits, 1000.0)

    def _attach(self, index: int) -> None:
        js = self._pg.joystick.Joystick(index)
        js.init()
        self._js = js
        self._instance = int(js.get_instance_id())
        self._naxes = int(js.get_numaxes())
        self._nbuttons = int(js.get_numbuttons())
        self.model = str(js.get_name()) or f"gamepad {index}"
        self.error = ""
        self.rumble_supported = True  # a pad plugged in again gets another chance
        self._rumbling, self._sent, self._sent_at = False, (0.0, 0.0), -math.inf

    def _lose(self) -> None:
        """The pad is gone: no input, no rumble, the error until it comes back."""
        self._js = None
        self.error = DISCONNECTED
        self._stick = np.zeros(3)
        self.buttons, self.reel = 0, 0.0
        self._rumbling = False

    # ------------------------------------------------------------------ the tick

    def _poll(self) -> None:
        """Drain SDL's events (which updates the pad's state) and read the pad."""
        pg = self._pg
        try:
            for event in pg.event.get():
                gone = getattr(event, "instance_id", None) == self._instance
                if event.type == pg.JOYDEVICEREMOVED and gone and self._js is not None:
                    self._lose()
                elif event.type == pg.JOYDEVICEADDED and self._js is None:
                    self._attach(int(getattr(event, "device_index", self.index)))
            if self._js is not None:
                self._sense()
        except pg.error:
            self._lose()

    def _sense(self) -> None:
        js, lay = self._js, self.layout

        def axis(i: int, rest: float = 0.0) -> float:
            return float(js.get_axis(i)) if 0 <= i < self._naxes else rest

        def pressed(buttons: tuple[int, ...]) -> bool:
            return any(0 <= i < self._nbuttons and js.get_button(i) for i in buttons)

        stick = dead_zone(np.array([axis(lay.left_x), -axis(lay.left_y)]), self.dead_zone)
        z = dead_zone(np.array([axis(lay.right_y)]), self.dead_zone)
        self._stick = self.speed * np.array([stick[0], stick[1], z[0]])
        out = trigger(axis(lay.trigger_right, -1.0))
        reel_in = trigger(axis(lay.trigger_left, -1.0))
        self.reel = min(1.0, max(-1.0, out - reel_in))
        self.buttons = (protocol.TUG if pressed(lay.tug) else 0) | (
            protocol.RECENTRE if pressed(lay.recentre) else 0
        )

    def read(self, now: float) -> Sample:
        """The virtual hand at ``now`` s (the pad is polled at most every PUMP_S)."""
        if self._pg is None:
            reading = servo.Reading(self.pos.copy(), np.zeros(3), False, True, "gamepad not open")
            return Sample(reading)
        dt = 0.0 if self._read_at is None else min(max(now - self._read_at, 0.0), MAX_DT)
        self._read_at = now
        if now - self._pumped_at >= PUMP_S - 1e-9:  # the tolerance: ticks' float times
            self._pumped_at = now
            self._poll()
        wanted = self.pos + self._stick * dt
        new = np.clip(wanted, self.lo, self.hi)
        # At a wall the hand stops: no velocity into it.
        self.vel = np.where(new != wanted, 0.0, self._stick)
        self.pos = new
        reading = servo.Reading(self.pos.copy(), self.vel.copy(), False, True, self.error)
        return Sample(reading, self.buttons, self.reel)

    def write(self, force: np.ndarray, now: float) -> None:
        """Rumble for ``force`` (3,) N: the strengths follow |F| (see the module); the pad is
        told only of a change or before its effect runs out."""
        f = np.asarray(force, dtype=float).reshape(3)
        mag = float(np.linalg.norm(f))
        if not math.isfinite(mag):
            mag = 0.0
        dt = 0.0 if self._wrote_at is None else min(max(now - self._wrote_at, 0.0), MAX_DT)
        self._wrote_at = now
        self._mean += (1.0 - math.exp(-dt / JOLT_TAU)) * (mag - self._mean)
        self.low = min(1.0, mag / self.limits.max_force)
        self.high = min(1.0, abs(mag - self._mean) / JOLT_FULL)
        js = self._js
        if js is None or not self.rumble_supported:
            return
        try:
            if mag <= 0.0 or max(self.low, self.high) < RUMBLE_MIN:
                if self._rumbling:
                    js.stop_rumble()
                    self._rumbling, self._sent = False, (0.0, 0.0)
                return
            changed = (
                max(abs(self.low - self._sent[0]), abs(self.high - self._sent[1])) > RUMBLE_STEP
                and now - self._sent_at >= RUMBLE_GAP
            )
            expiring = now >= self._sent_at + RUMBLE_MS / 1000.0 - RUMBLE_MARGIN
            if self._rumbling and not (changed or expiring):
                return
            self.rumble_calls += 1
            if not js.rumble(self.low, self.high, RUMBLE_MS):
                self.rumble_supported = self._rumbling = False
                self.notes.append(f"{self.model} cannot rumble: the line's pull is not felt")
                return
            self._rumbling, self._sent, self._sent_at = True, (self.low, self.high), now
        except self._pg.error:
            self._lose()

    # ------------------------------------------------------------------ close

    def close(self) -> None:
        """Stop the rumble and SDL's joystick and video subsystems (safe to call twice)."""
        pg, js = self._pg, self._js
        if pg is None:
            return
        self._pg = self._js = None
        try:
            if js is not None and self.rumble_supported:
                js.stop_rumble()
        except pg.error:
            pass
        finally:
            self._rumbling = False
            pg.joystick.quit()
            pg.display.quit()
