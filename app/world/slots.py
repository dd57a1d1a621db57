"""The sky's kite slots and the queue of callers' changes.

Kites: each kite is a :class:`Slot` with its own :class:`KiteSettings` (preset, tails, line
length, βF, painting), launch point (flyers stand ``LAUNCH_SPACING`` apart across the wind), owner
(a browser's client id or None) and input source. Callers' changes wait in a :class:`Pending`
queue (structural ones as an :class:`Op` a caller may wait for) until the physics thread applies
them at the next block boundary.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from app.world.settings import KiteSettings, Settings
from app.world.sources import HandMarker
from physics import shapes, states, wind

MAX_KITES = 8  # kites in one sky (each costs physics time and a GLB per browser)
LAUNCH_SPACING = 10.0  # m between flyers across the wind


@dataclass
class Tug:
    start: float  # s simulated
    direction: np.ndarray  # (3,) unit, upwind


@dataclass
class Slot:
    """One kite of the sky (touched by the physics thread; owner and source also by callers
    under the world's lock)."""

    id: int
    settings: KiteSettings
    kite: shapes.KiteParams  # the flown params (tails removed if off)
    launch: tuple[float, float]  # (x, y) m of the flyer
    owner: int | None = None
    marker: HandMarker = field(default_factory=HandMarker)
    source: Any = None  # InputSource; the marker when None
    tug: Tug | None = None
    told: set[str] = field(default_factory=set)  # outcomes already announced this launch
    relaunch_at: float | None = None  # s simulated
    launched_at: float = 0.0  # s simulated, its last (re)launch
    flight: str = states.LAUNCHING  # its flight state at the last block (physics.states)
    cue: str = ""
    airborne_since: float | None = 0.0  # s simulated; None while it is down
    reeled_by: Any = None  # the source whose reel rate the last block used (None: the target's)

    def steering(self) -> Any:
        return self.marker if self.source is None else self.source


def kite_params(ks: KiteSettings) -> shapes.KiteParams:
    k = shapes.load(ks.kite)
    return k if ks.tails else dataclasses.replace(k, tails=())


def tails_removed(sl: Slot) -> bool:
    """Whether the kite was made with tails and flies without them."""
    return not sl.settings.tails and bool(has_tails(sl.settings.kite))


@functools.lru_cache(maxsize=64)
def has_tails(preset: str) -> bool:
    return bool(shapes.load(preset).tails)


def free_launch(slots: list[Slot], wind_dir_deg: float) -> tuple[float, float]:
    """The nearest place (x, y) m across the wind (``wind_dir_deg``), LAUNCH_SPACING m from
    every flyer of ``slots``."""
    a = math.radians(wind_dir_deg)
    side = np.array([-math.sin(a), math.cos(a)])
    taken = [np.asarray(sl.launch) for sl in slots]
    for j in range(1, 4 * MAX_KITES):
        off = (j + 1) // 2 * (1 if j % 2 else -1) * LAUNCH_SPACING
        p = side * off
        if all(np.linalg.norm(p - q) > 0.5 * LAUNCH_SPACING for q in taken):
            return float(p[0]), float(p[1])
    return float(side[0] * 100.0), float(side[1] * 100.0)


@dataclass
class Op:
    """A structural change run on the physics thread; the caller may wait for it."""

    fn: Callable[[], Any]
    done: threading.Event = field(default_factory=threading.Event)
    result: Any = None
    error: BaseException | None = None

    def run(self) -> None:
        try:
            self.result = self.fn()
        except BaseException as e:  # handed back to the caller
            self.error = e
        finally:
            self.done.set()


@dataclass
class Pending:
    """Changes queued by callers, applied by the physics thread at the next block boundary."""

    settings: dict[str, Any] = field(default_factory=dict)  # sky-wide
    kites: dict[int, dict[str, Any]] = field(default_factory=dict)  # slot id -> KiteSettings
    ops: list[Op] = field(default_factory=list)
    reset: bool = False
    steps: int = 0  # single-step blocks requested while paused
    tugs: set[int] = field(default_factory=set)  # slot ids
    wind: wind.Wind | None = None  # a wind model built off the physics thread
    wind_for: Settings | None = None
