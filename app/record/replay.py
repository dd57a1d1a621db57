"""The sky's last minutes, frame by frame, for a replay: what the scene needs to draw them again.

:class:`Recorder` is fed every world snapshot the app publishes (``Recorder.feed``, from the
publishing thread, app.server) and keeps one :class:`Frame` at most ``rate_hz`` times per
simulated second, ``window_s`` seconds back, in a ring of fixed length: memory does not grow
with the session (:attr:`Recorder.nbytes`). Time is the *recording clock*, as in
:mod:`app.record.history`: the simulated time, carried on across a sky reset, so a replay's
times never run backwards; a paused sky adds no frames; in slow motion a frame is still every
1/rate_hz simulated seconds (a slow-motion flight replays at its real, simulated pace).

A frame keeps, per kite, what :class:`app.scene.KiteScene` draws and the camera rig frames: the
kite's pose and velocity, its hand and launch point, the line's and tails' node positions
(float32; the line resampled to the :data:`STRING_SEGMENTS` the scene draws), the bow, the
forces the overlays show and the few figures of its flight state. The kite's parameters and
settings are the world's own frozen objects, shared, not copied. What is packed into a frame's
one float32 vector is declared once, in :data:`VECTORS` and :data:`SCALARS`.

:class:`Timeline` is a replay's clock over a :class:`Clip` (the frames of a stretch of the
recording, fixed when the replay starts, so the recorder may go on recording): its position s,
speed (×) and pause, advanced by wall time; :meth:`Timeline.frame` is the frame at its position.

Pure numpy and the world's data types: no viser, no threads of its own, no wall clock (the
caller passes wall seconds to :meth:`Timeline.advance`).
"""

from __future__ import annotations

import bisect
import math
import threading
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from app.record.sampling import sampling
from app.world import KiteView, Snapshot

if TYPE_CHECKING:
    from app.world import KiteSettings, Settings
    from physics import shapes

WINDOW_S = 120.0
"""s of sky kept (the last 2 minutes)."""
RATE_HZ = 20.0
"""Frames per simulated second (the scene streams 30 per wall second; 20 keep a swoop smooth)."""
STRING_SEGMENTS = 32
"""Segments of a recorded line (app.scene.STRING_RENDER_SEGMENTS, what the scene draws)."""
SPEEDS = (0.25, 0.5, 1.0)
"""Replay speeds offered (× the recorded pace)."""

#: A frame's vectors per kite, (KiteView field, length), packed in this order.
VECTORS: tuple[tuple[str, int], ...] = (
    ("pos", 3),  # m, CG, world frame
    ("quat", 4),  # (w, x, y, z) body → world
    ("vel", 3),  # m/s (the camera rig leads a moving kite)
    ("hand", 3),  # m
    ("launch", 3),  # m, the flyer's launch point
    ("aero_force", 3),  # N (force overlay)
    ("lift", 3),  # N (force overlay)
    ("string_pull", 3),  # N (force overlay)
    ("feedback", 3),  # N, βF · the line's pull on the hand
)
#: A frame's scalars per kite (KiteView fields), packed after the vectors.
SCALARS: tuple[str, ...] = (
    "tension",  # N
    "bow",  # m, the sail's bow depth (the sail node's z scale)
    "area_ratio",  # S/S₀ (the sail node's x scale)
    "alpha",  # rad
    "airspeed",  # m/s
    "line_length",  # m
    "elevation_deg",  # deg
    "azimuth_deg",  # deg
)
PACKED = sum(n for _, n in VECTORS) + len(SCALARS)
"""Length of a kite frame's packed float32 vector."""


def _resample(nodes: np.ndarray, max_segments: int) -> np.ndarray:
    """(k, 3) float32: ``nodes`` (n, 3) m picked down to at most ``max_segments`` segments (the
    ends exact), as app.scene.segments draws them."""
    nodes = np.asarray(nodes, dtype=np.float32)
    if len(nodes) - 1 > max_segments:
        idx = np.unique(np.rint(np.linspace(0, len(nodes) - 1, max_segments + 1)).astype(int))
        nodes = nodes[idx]
    return np.ascontiguousarray(nodes)


@dataclass(frozen=True, slots=True)
class KiteFrame:
    """One kite at one recorded moment (world frame, SI).

    id, index: its slot id and its place in the sky's list then. kite, settings: the flown
    KiteParams and its KiteSettings (the world's objects). owner: the browser that flew it (None:
    nobody); source: what steered it. status, crashed, cut, flight, cue: its flight state then
    (KiteView's meanings). packed (PACKED,) float32: :data:`VECTORS` then :data:`SCALARS`.
    string: its line as (k, 3) float32 m polylines, hand first (two once cut), at most
    :data:`STRING_SEGMENTS` segments each; tails: (m, 3) float32 m node arrays, one per tail.
    """

    id: int
    index: int
    kite: shapes.KiteParams
    settings: KiteSettings
    owner: int | None
    source: str
    status: int
    crashed: bool
    cut: bool
    flight: str
    cue: str
    packed: np.ndarray
    string: tuple[np.ndarray, ...]
    tails: tuple[np.ndarray, ...]

    @classmethod
    def of(cls, view: KiteView) -> KiteFrame:
        """The recorded frame of ``view`` (an app.world.KiteView)."""
        parts = [
            np.asarray(getattr(view, name), dtype=np.float32).reshape(n) for name, n in VECTORS
        ]
        parts.append(np.array([float(getattr(view, name)) for name in SCALARS], dtype=np.float32))
        pieces = tuple(getattr(view, "string_pieces", ()) or (view.string,))
        return cls(
            id=int(view.id),
            index=int(view.index),
            kite=view.kite,
            settings=view.settings,
            owner=view.owner,
            source=str(view.source),
            status=int(view.status),
            crashed=bool(view.crashed),
            cut=bool(getattr(view, "cut", False)),
            flight=str(view.flight),
            cue=str(view.cue),
            packed=np.concatenate(parts),
            string=tuple(_resample(p, STRING_SEGMENTS) for p in pieces if len(p)),
            tails=tuple(np.asarray(n, dtype=np.float32).copy() for n in view.tails),
        )

    def vector(self, name: str) -> np.ndarray:
        """A packed vector of :data:`VECTORS` by its KiteView name, (n,) float64."""
        at = 0
        for field, n in VECTORS:
            if field == name:
                return self.packed[at : at + n].astype(float)
            at += n
        raise KeyError(f"{name!r} is not a recorded vector; those are {[v for v, _ in VECTORS]}")

    def scalar(self, name: str) -> float:
        """A packed scalar of :data:`SCALARS` by its KiteView name."""
        return float(self.packed[PACKED - len(SCALARS) + SCALARS.index(name)])

    @property
    def nbytes(self) -> int:
        """Bytes of its arrays."""
        return int(
            self.packed.nbytes
            + sum(p.nbytes for p in self.string)
            + sum(n.nbytes for n in self.tails)
        )

    def view(self) -> KiteView:
        """An app.world.KiteView of this frame for the scene and the camera: the recorded fields,
        zero or NaN for what is not recorded (hand force, wind at the kite, spar stress …)."""
        vec: dict[str, Any] = {name: self.vector(name) for name, _ in VECTORS}
        sca: dict[str, Any] = {name: self.scalar(name) for name in SCALARS}
        string = tuple(p.astype(float) for p in self.string) or (vec["hand"][None, :],)
        return KiteView(
            index=self.index,
            id=self.id,
            settings=self.settings,
            kite=self.kite,
            owner=self.owner,
            source=self.source,
            string=string[0],
            tails=tuple(n.astype(float) for n in self.tails),
            hand_force=np.zeros(3),
            wind_at_kite=np.zeros(3),
            status=self.status,
            outcome="replay",
            spar_broken=False,
            spar_stress=math.nan,
            crashed=self.crashed,
            touchdowns=0,
            landed_at=math.nan,
            reach_max=math.nan,
            reach_clamps=0,
            flight=self.flight,
            cue=self.cue,
            cut=self.cut,
            string_pieces=string,
            **vec,
            **sca,
        )


@dataclass(frozen=True, slots=True)
class Frame:
    """The sky at one recorded moment. t: s on the recording clock; sim_t: s, the world's time
    then; kites: one KiteFrame per kite; params, settings: the world's SimParams and Settings
    then (shared objects); resets: the sky's reset count then."""

    t: float
    sim_t: float
    kites: tuple[KiteFrame, ...]
    params: Any
    settings: Settings
    resets: int

    @classmethod
    def of(cls, snap: Snapshot, t: float) -> Frame:
        """The frame of ``snap`` at recording-clock time ``t`` s."""
        return cls(
            t=float(t),
            sim_t=float(snap.t),
            kites=tuple(KiteFrame.of(v) for v in snap.kites),
            params=snap.params,
            settings=snap.settings,
            resets=int(snap.resets),
        )

    @property
    def nbytes(self) -> int:
        return sum(k.nbytes for k in self.kites)

    def snapshot(self, serial: int = 0) -> Snapshot:
        """An app.world.Snapshot of this frame that app.scene.KiteScene.update draws and
        app.camera frames (no chain nodes: the scene draws each kite's own line and tails)."""
        return Snapshot(
            t=self.sim_t,
            serial=int(serial),
            kites=tuple(k.view() for k in self.kites),
            params=self.params,
            node_pos=np.zeros((0, 3)),
            chains=(),
            physics_rate=0.0,
            steps_per_s=0.0,
            paused=True,
            settings=self.settings,
            resets=self.resets,
            wind_dir_deg=self.settings.wind_dir_deg,  # as set then: a recording keeps no wind
        )


@dataclass(frozen=True)
class Clip:
    """A stretch of the recording: frames (oldest first, times increasing). start, end: s on the
    recording clock of its first and last frame; duration = end − start, s."""

    frames: tuple[Frame, ...]

    def __post_init__(self) -> None:
        if not self.frames:
            raise ValueError("a clip needs at least one frame")

    @property
    def start(self) -> float:
        return self.frames[0].t

    @property
    def end(self) -> float:
        return self.frames[-1].t

    @property
    def duration(self) -> float:
        return self.end - self.start

    def at(self, position: float) -> Frame:
        """The frame shown ``position`` s after the clip's start: the last one at or before it
        (clamped to the clip)."""
        times = [f.t for f in self.frames]
        i = bisect.bisect_right(times, self.start + float(position) + 1e-9) - 1
        return self.frames[min(max(i, 0), len(self.frames) - 1)]


class Recorder:
    """The sky's last ``window_s`` s at ``rate_hz`` frames per simulated second. Thread-safe:
    the publishing thread feeds, GUI callbacks read. ``recording`` False: :meth:`feed` keeps
    nothing (what was kept stays)."""

    def __init__(self, window_s: float = WINDOW_S, rate_hz: float = RATE_HZ) -> None:
        self.window_s, self.rate_hz, self.period, self.capacity = sampling(window_s, rate_hz)
        self.recording = True
        self._lock = threading.Lock()
        self._frames: deque[Frame] = deque(maxlen=self.capacity)
        self._clock = 0.0
        self._last_t: float | None = None
        self._offset = 0.0  # s added to the world's clock: the time before its resets
        self._next = -math.inf  # recording clock of the next frame

    @property
    def clock(self) -> float:
        """s: the recording clock of the last snapshot fed."""
        with self._lock:
            return self._clock

    def feed(self, snap: Snapshot) -> bool:
        """Keep a frame of ``snap`` if one is due (and recording is on); whether it kept one."""
        t = float(snap.t)
        with self._lock:
            if self._last_t is not None and t < self._last_t:
                self._offset += self._last_t - t  # the sky was reset: its clock restarted
            self._last_t = t
            clock = self._clock = t + self._offset
            if not self.recording or clock < self._next or not snap.kites:
                return False
            if self._frames and clock <= self._frames[-1].t:
                return False  # a paused sky: the same moment again
            # On the rate's grid while frames come faster; one per frame when they come slower.
            nxt = self._next + self.period
            self._next = nxt if nxt > clock else clock + self.period
            self._frames.append(Frame.of(snap, clock))
            return True

    def clear(self) -> None:
        """Forget every frame kept."""
        with self._lock:
            self._frames.clear()
            self._next = -math.inf

    def __len__(self) -> int:
        with self._lock:
            return len(self._frames)

    @property
    def duration(self) -> float:
        """s from the oldest frame kept to the newest (0 with fewer than two)."""
        with self._lock:
            return self._frames[-1].t - self._frames[0].t if len(self._frames) > 1 else 0.0

    @property
    def nbytes(self) -> int:
        """Bytes of the kept frames' arrays (bounded: capacity × kites × one kite frame)."""
        with self._lock:
            return sum(f.nbytes for f in self._frames)

    def clip(self, seconds: float | None = None) -> Clip | None:
        """The last ``seconds`` s kept (None: all) as a Clip, or None with nothing kept."""
        with self._lock:
            frames: Sequence[Frame] = tuple(self._frames)
        if not frames:
            return None
        if seconds is not None:
            if not (math.isfinite(seconds) and seconds > 0):
                raise ValueError(f"seconds must be > 0, got {seconds}")
            since = frames[-1].t - float(seconds) - 1e-9
            frames = tuple(f for f in frames if f.t >= since)
        return Clip(tuple(frames))


class Timeline:
    """A replay's clock over ``clip``: ``position`` s from its start (0..duration), ``speed`` ×
    the recorded pace, ``paused``. Not thread-safe (its owner holds a lock). At the end it
    stops (paused) on the last frame; :meth:`play` from there starts again from the beginning.
    """

    def __init__(self, clip: Clip, speed: float = 1.0) -> None:
        self.clip = clip
        self.position = 0.0
        self.speed = 1.0
        self.paused = False
        self.set_speed(speed)

    @property
    def duration(self) -> float:
        return self.clip.duration

    def set_speed(self, speed: float) -> None:
        """Replay at ``speed`` × (one of :data:`SPEEDS`)."""
        speed = float(speed)
        if not any(math.isclose(speed, s) for s in SPEEDS):
            raise ValueError(f"speed must be one of {SPEEDS}, got {speed}")
        self.speed = speed

    def seek(self, position: float) -> None:
        """Go to ``position`` s from the start (clamped) and pause there (a scrub)."""
        if not math.isfinite(position):
            raise ValueError(f"position must be finite, got {position}")
        self.position = min(max(float(position), 0.0), self.duration)
        self.paused = True

    def play(self) -> None:
        if self.position >= self.duration:
            self.position = 0.0
        self.paused = False

    def pause(self) -> None:
        self.paused = True

    def advance(self, wall_s: float) -> None:
        """``wall_s`` s of wall time went by: move on by speed × wall_s unless paused."""
        if self.paused or wall_s <= 0:
            return
        self.position += self.speed * float(wall_s)
        if self.position >= self.duration:
            self.position = self.duration
            self.paused = True

    def frame(self) -> Frame:
        """The frame at the position."""
        return self.clip.at(self.position)
