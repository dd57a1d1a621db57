"""The device protocol: what a haptic daemon and the server say to each other over UDP.

Every datagram is one msgpack array (msgspec, ``array_like``): ``[type, version, ...fields]`` in
the field order of the Struct below. Compact (a ``state`` is about 120 bytes, a ``cmd`` about 150)
and easy to write from any language. ``docs/haptics.md`` is the spec for other backends.

Newest message wins: each side keeps the highest ``seq`` it accepted from the other and ignores
anything not newer (a duplicate or a late, reordered packet). Times are each sender's own
monotonic clock in seconds; a side compares only its own times (a ``cmd`` echoes the daemon's
``t`` of the ``state`` it answers, so the daemon measures the round trip and the age of a command
on its own clock — the two processes never need a common clock).

Device frame (OpenHaptics' for a Touch/Omni, and what every backend reports): millimetres, the
origin at the workspace centre, +x to the user's right, +y up, +z toward the user. Forces are in
newtons in the same axes.

Refusals: :func:`decode` raises :class:`Refused` naming one of :data:`REASONS`; both ends count
them (:class:`Counters`) and drop the packet. Nothing a packet holds can raise anything else.
"""

from __future__ import annotations

import math
from typing import Any

import msgspec
import numpy as np

VERSION = 1
"""The protocol version in every message; a message of another version is refused."""

MAX_PACKET = 512
"""bytes: the largest datagram either side accepts (a ``cmd`` is well under 200)."""

DEFAULT_PORT = 8765
"""UDP port of ``takoage serve``'s device endpoint (127.0.0.1 unless told otherwise)."""

# ``state.buttons`` bits: the actions a backend maps its own controls to.
REEL_IN = 1
"""held: reel the line in at the reel rate."""
REEL_OUT = 2
"""held: let line out."""
TUG = 4
"""rising edge: a quick tug (as the browser's Tug button)."""
RECENTRE = 8
"""rising edge: the device's present position becomes the flyer's home hand position."""

# ``state.flags`` bits: what limited or stopped the force this servo tick.
CLAMPED = 1
"""the force was cut to the cap (the user's child-safe cap or the device's peak force)."""
STIFFNESS = 2
"""the model was stiffer or more damped than the device renders stably, and softening it about
the reference changed the force (by more than 0.5 %)."""
SLEW = 4
"""the force's rate of change was limited."""
WATCHDOG = 8
"""no valid ``cmd`` within its time-to-live, or the server went away: force ramping to zero."""
DEVICE_ERROR = 16
"""the device reported an error (``state.error`` says which): force ramping to zero."""
PARKED = 32
"""the stylus is in its inkwell: no force."""
DEADMAN = 64
"""a dead-man button is required and released: no force."""
RAMPING = 128
"""the force is ramping back in after a fault (over ≥ 0.5 s)."""
THERMAL = 256
"""the continuous-force budget is spent: capped at the device's continuous force."""
OFF = 512
"""the server asked for no force (βF = 0). A paused sky keeps its line's last pull."""
FLAG_NAMES = {
    CLAMPED: "force cap",
    STIFFNESS: "stiffness limit",
    SLEW: "slew limit",
    WATCHDOG: "watchdog",
    DEVICE_ERROR: "device error",
    PARKED: "parked",
    DEADMAN: "dead-man released",
    RAMPING: "ramping in",
    THERMAL: "thermal limit",
    OFF: "force off",
}

REASONS = ("oversized", "malformed", "version", "non-finite", "range")
"""Why :func:`decode` refuses a packet."""

Vec = tuple[float, float, float]


class Hello(msgspec.Struct, array_like=True, tag="hello", tag_field="type", frozen=True):
    """Daemon → server, until a ``welcome`` (every 0.5 s): who the device is and what it can do.

    seq: message number (any value; the hello starts the daemon's count). t: s, daemon clock.
    backend: "sim", "omni", "gamepad" or another backend's name. model: the device's own name.
    max_force: N, the peak force it can render (3.3 for a Touch). continuous_force: N, what it
    holds indefinitely (0.88). max_stiffness: N/mm, the stiffest spring it renders without
    buzzing (0.5). max_damping: N·s/mm, the most damping it renders stably.
    workspace_min, workspace_max: (3,) mm, the usable box in the device frame.
    servo_hz: its force loop's rate. kite: the kite index asked for, −1 for any free kite.
    code: the pairing code the kite's GUI shows ("" on loopback, where a free kite pairs without).
    """

    v: int
    seq: int
    t: float
    backend: str
    model: str
    max_force: float
    continuous_force: float
    max_stiffness: float
    max_damping: float
    workspace_min: Vec
    workspace_max: Vec
    servo_hz: float
    kite: int = -1
    code: str = ""


class Welcome(msgspec.Struct, array_like=True, tag="welcome", tag_field="type", frozen=True):
    """Server → daemon: paired. session: the id every later message carries. kite: the index of
    the kite it now steers. ttl: s, the commands' time-to-live. state_hz: the ``state`` rate the
    server wants (≥ 250). message: words for the user."""

    v: int
    seq: int
    t: float
    session: int
    kite: int
    ttl: float
    state_hz: float
    message: str = ""


class Refuse(msgspec.Struct, array_like=True, tag="refuse", tag_field="type", frozen=True):
    """Server → daemon: not paired (or no longer: the server restarted, the kite was removed).
    reason: words for the user. The daemon's force ramps to zero; it says hello again."""

    v: int
    seq: int
    t: float
    reason: str


class State(msgspec.Struct, array_like=True, tag="state", tag_field="type", frozen=True):
    """Daemon → server, ≥ 250 Hz: the device now.

    session: from ``welcome``. seq: increases by one per state. t: s, daemon clock. pos: (3,) mm,
    device frame. vel: (3,) mm/s. buttons: bits REEL_IN | REEL_OUT | TUG | RECENTRE. reel: the
    analogue reel command in [−1, 1] (> 0 lets out; a gamepad's triggers), 0 without one.
    force: (3,) N the force applied this tick. flags: FLAG bits active this tick. error: the
    device's error in words ("" none). echo_t: s, server clock: the ``t`` of the newest command
    applied (0 before any). servo_hz: the force loop's measured rate.
    """

    v: int
    session: int
    seq: int
    t: float
    pos: Vec
    vel: Vec
    buttons: int
    reel: float
    force: Vec
    flags: int
    error: str
    echo_t: float
    servo_hz: float


class Cmd(msgspec.Struct, array_like=True, tag="cmd", tag_field="type", frozen=True):
    """Server → daemon at the physics block rate and in answer to each ``state``: the local
    spring model the daemon renders at 1 kHz until the next one (virtual coupling).

    The line's first segment, in the device frame: a spring from the hand to ``anchor`` (3,) mm
    (the next line node) of ``stiffness`` N/mm and ``rest`` mm; ``ref`` (3,) mm is the hand's
    position in the physics, where the model's force equals the server's F_spring;
    ``damping`` N·s/mm acts on the stylus's velocity relative to ``ref_vel`` (3,) mm/s (its
    velocity in the state the physics used) along the line. The daemon renders
    F = beta_f · F_spring(pos, vel), never pushing the hand toward the anchor (a line does not
    push). force_cap: N, the user's cap. slew: N/s, the largest rate of change of the force.
    ttl: s after its arrival the daemon may use it.
    enabled: False asks for no force.
    echo_seq, echo_t: the ``seq`` and ``t`` (daemon clock, s) of the newest state the server had.
    """

    v: int
    session: int
    seq: int
    t: float
    echo_seq: int
    echo_t: float
    ttl: float
    anchor: Vec
    ref: Vec
    ref_vel: Vec
    stiffness: float
    rest: float
    damping: float
    beta_f: float
    force_cap: float
    slew: float
    enabled: bool


class Bye(msgspec.Struct, array_like=True, tag="bye", tag_field="type", frozen=True):
    """Either way: this side is going (Ctrl-C, the server stopping). session: from ``welcome``
    (0 before one). reason: words for the user."""

    v: int
    session: int
    seq: int
    t: float
    reason: str


Message = Hello | Welcome | Refuse | State | Cmd | Bye


class Refused(ValueError):
    """A packet that was dropped. reason: one of REASONS; the message says what was wrong."""

    def __init__(self, reason: str, message: str) -> None:
        super().__init__(message)
        self.reason = reason


class _Head(msgspec.Struct, array_like=True):
    type: str
    v: int


_encoder = msgspec.msgpack.Encoder()
_head = msgspec.msgpack.Decoder(_Head)
_message = msgspec.msgpack.Decoder(Message)

# Plausible ranges, checked after decoding (a value outside is "range"): generous enough for any
# device, tight enough that a corrupt packet cannot make the servo do something absurd.
_POS_MM = 1e4  # |mm| of a position or anchor (10 m: no desk device reaches that)
_VEL_MM = 1e6  # |mm/s|
_FORCE_N = 100.0  # |N| of a reported or capped force, far above any desk device
_STIFF = 100.0  # N/mm
_TTL = (1e-3, 1.0)  # s


def vec(a: Any) -> Vec:
    """A message's 3-vector field from any (3,) array-like (numpy rows become plain floats)."""
    x = np.asarray(a, dtype=float).reshape(3)
    return (float(x[0]), float(x[1]), float(x[2]))


def encode(message: Message) -> bytes:
    """The datagram for ``message``."""
    return _encoder.encode(message)


def _finite(name: str, value: Any) -> None:
    if isinstance(value, tuple):
        for x in value:
            _finite(name, x)
    elif isinstance(value, float) and not math.isfinite(value):
        raise Refused("non-finite", f"{name} is not a finite number ({value})")


def _within(name: str, value: Any, bound: float) -> None:
    values = value if isinstance(value, tuple) else (value,)
    if any(abs(x) > bound for x in values):
        raise Refused("range", f"{name} = {value} is beyond ±{bound:g}")


def _check(m: Message) -> None:
    for name in m.__struct_fields__:
        _finite(name, getattr(m, name))
    if isinstance(m, Hello):
        for name in ("max_force", "continuous_force", "max_stiffness", "max_damping", "servo_hz"):
            v = getattr(m, name)
            if not 0 < v <= (1e5 if name == "servo_hz" else _FORCE_N):
                raise Refused("range", f"hello's {name} must be positive and plausible, got {v}")
        lo, hi = m.workspace_min, m.workspace_max
        _within("workspace", lo + hi, _POS_MM)
        if not all(a < b for a, b in zip(lo, hi, strict=True)):
            raise Refused("range", f"hello's workspace_min {lo} is not below workspace_max {hi}")
        if m.kite < -1 or len(m.code) > 32 or len(m.model) > 64 or len(m.backend) > 32:
            raise Refused("range", "hello's kite, code, model or backend is out of range")
    elif isinstance(m, State):
        _within("pos", m.pos, _POS_MM)
        _within("vel", m.vel, _VEL_MM)
        _within("force", m.force, _FORCE_N)
        _within("reel", m.reel, 1.0)
        if m.buttons < 0 or m.flags < 0 or m.seq < 0 or len(m.error) > 64:
            raise Refused("range", "state's buttons, flags, seq or error is out of range")
    elif isinstance(m, Cmd):
        _within("anchor", m.anchor, _POS_MM)
        _within("ref", m.ref, _POS_MM)
        _within("ref_vel", m.ref_vel, _VEL_MM)
        for name, hi in (
            ("stiffness", _STIFF),
            ("damping", _STIFF),
            ("beta_f", 10.0),
            ("force_cap", _FORCE_N),
            ("slew", 1e5),
        ):
            v = getattr(m, name)
            if not 0 <= v <= hi:
                raise Refused("range", f"cmd's {name} must be within 0..{hi:g}, got {v}")
        if not _TTL[0] <= m.ttl <= _TTL[1]:
            raise Refused("range", f"cmd's ttl must be within {_TTL[0]}..{_TTL[1]} s, got {m.ttl}")
        _within("rest", m.rest, _POS_MM)
        if m.seq < 0:
            raise Refused("range", "cmd's seq is negative")


def decode(data: bytes) -> Message:
    """The message in datagram ``data``, checked: Refused (with its reason) for a packet that is
    too big, not one of the messages, of another version, holds a non-finite number or a value
    out of range."""
    if len(data) > MAX_PACKET:
        raise Refused("oversized", f"{len(data)} bytes is more than the {MAX_PACKET} allowed")
    try:
        head = _head.decode(data)
    except (msgspec.DecodeError, msgspec.ValidationError) as e:
        raise Refused("malformed", f"not a takoage message: {e}") from None
    if head.v != VERSION:
        raise Refused("version", f"protocol version {head.v}; this side speaks {VERSION}")
    try:
        m = _message.decode(data)
    except (msgspec.DecodeError, msgspec.ValidationError) as e:
        raise Refused("malformed", f"bad {head.type!r} message: {e}") from None
    _check(m)
    return m


class Counters:
    """Packets dropped, by reason (REASONS, plus "stale" for a seq not newer than the last one
    accepted, "late" for a command older than its time-to-live on arrival, and "session" for a
    message of another session). Not thread-safe: one owner thread."""

    def __init__(self) -> None:
        self.counts: dict[str, int] = {}
        self.last: str = ""

    def add(self, reason: str, message: str = "") -> None:
        self.counts[reason] = self.counts.get(reason, 0) + 1
        self.last = message or reason

    @property
    def total(self) -> int:
        return sum(self.counts.values())

    def __repr__(self) -> str:
        return f"Counters({self.counts})"


def flag_words(flags: int) -> list[str]:
    """The names of the FLAG bits set in ``flags``."""
    return [name for bit, name in FLAG_NAMES.items() if flags & bit]
