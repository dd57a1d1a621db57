"""What steers a kite: the input sources.

Every kite is steered by one :class:`InputSource` (the browser's :class:`HandMarker` by default;
:class:`ScriptedSource` for tests and examples; a device daemon through app.device.hub; the
computer opponent, app.fight.computer). A source gives a hand target (3,) m and optionally a reel
rate m/s once per block, and receives its kite's per-step hand force at the physics rate
(``physics.sim.Trace``). Only the kite's owner may move its marker, tug or reel it; a kite bound
to another source ignores the marker.

Data flows one way: the World calls a source and hands it what it may read of the sky (the
snapshot, the line's end); a source never calls back into the World from its own methods (the
World refuses such a call with RuntimeError: a change it asked for mid-block would land in the
middle of the block it is steering).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class InputSource(Protocol):
    """What steers one kite. Called on the physics thread once per block (keep it quick).

    hand_target(t): where the hand should be at simulated time ``t`` s (the block's end), (3,) m
        world frame, or None to keep it where it is. The world clamps it to the flyer's reach.
    reel_rate(t, line_length): m/s (> 0 lets line out) for the block ending at ``t``, given the
        line's current rest length m; None lets the kite's line-length target govern. When a
        source that gave a rate gives None, the line keeps the length it has then: the World
        makes that length the kite's target.
    on_feedback(t, hand_force, tension): the block's per-step rows at the physics rate: t (n,) s,
        hand_force (n, 3) N the string's pull on the hand, tension (n,) N at the bridle.

    A source may also have
    ``on_snapshot(snapshot, kite)``: before each block (before ``hand_target``), the newest
        app.world.Snapshot (the sky the block starts from, as :meth:`World.snapshot` gives it)
        and the index of the kite it steers in it: what a source reads of the sky;
    ``on_line_end(end, kite, kite_id, wind_dir_deg)``: after each block, the line's first
        segment (physics.sim.LineEnd), the kite's index and stable id, and the wind direction
        (deg) — what a haptic device renders between blocks (app.device.hub).

    None of these may call the World (it raises RuntimeError; module docstring).
    """

    def hand_target(self, t: float) -> np.ndarray | None: ...

    def reel_rate(self, t: float, line_length: float) -> float | None: ...

    def on_feedback(self, t: np.ndarray, hand_force: np.ndarray, tension: np.ndarray) -> None: ...


class HandMarker:
    """The browser's hand marker: a target set by :meth:`World.set_hand` (the default source of
    every kite). Thread-safe."""

    name = "hand marker"

    def __init__(self, target: np.ndarray | None = None) -> None:
        self._lock = threading.Lock()
        self._target = None if target is None else np.array(target, dtype=float)

    def set(self, position: np.ndarray) -> None:
        with self._lock:
            self._target = np.array(position, dtype=float)

    def hand_target(self, t: float) -> np.ndarray | None:
        with self._lock:
            return self._target

    def reel_rate(self, t: float, line_length: float) -> float | None:
        return None

    def on_feedback(self, t: np.ndarray, hand_force: np.ndarray, tension: np.ndarray) -> None:
        pass


class ScriptedSource:
    """A source from functions of simulated time, for tests and examples.

    hand: t s → (3,) m hand position. reel: t s → m/s, or None (the line target governs).
    Keeps every feedback row it receives: ``t`` (n,) s, ``hand_force`` (n, 3) N, ``tension`` (n,)
    N (at most ``keep`` rows, the latest).
    """

    name = "script"

    def __init__(
        self,
        hand: Callable[[float], Any],
        reel: Callable[[float], float] | None = None,
        keep: int = 200_000,
    ) -> None:
        self._hand = hand
        self._reel = reel
        self._keep = int(keep)
        self._lock = threading.Lock()
        self._rows: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self.blocks = 0

    def hand_target(self, t: float) -> np.ndarray | None:
        return np.asarray(self._hand(t), dtype=float).reshape(3)

    def reel_rate(self, t: float, line_length: float) -> float | None:
        return None if self._reel is None else float(self._reel(t))

    def on_feedback(self, t: np.ndarray, hand_force: np.ndarray, tension: np.ndarray) -> None:
        with self._lock:
            self._rows.append((t, hand_force, tension))
            self.blocks += 1
            while sum(len(r[0]) for r in self._rows) > self._keep and len(self._rows) > 1:
                self._rows.pop(0)

    def feedback(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """All kept rows: t (n,) s, hand_force (n, 3) N, tension (n,) N."""
        with self._lock:
            rows = list(self._rows)
        if not rows:
            return np.zeros(0), np.zeros((0, 3)), np.zeros(0)
        return (
            np.concatenate([r[0] for r in rows]),
            np.concatenate([r[1] for r in rows]),
            np.concatenate([r[2] for r in rows]),
        )


def source_name(source: Any) -> str:
    return str(getattr(source, "name", type(source).__name__))
