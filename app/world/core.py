"""The World's state, declared once with its role, and how it is published as snapshots.

The World is one object in layers, each in its own module and each calling only the layers
below it: :class:`WorldCore` (this module: every field, the snapshots), the wind builder
(app.world.wind_builder), the sky (app.world.sky: kites, SimParams, applying queued changes),
the runner (app.world.runner: the physics thread and its blocks) and the public API
(app.world.world). Callers talk to the top layer only.
"""

from __future__ import annotations

import contextlib
import dataclasses
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator

from app.world import snapshot
from app.world.settings import KiteSettings, Settings
from app.world.slots import Pending, Slot, tails_removed
from app.world.snapshot import Snapshot
from app.world.sources import source_name
from physics import shapes, sim, states, wind


class WorldLock:
    """The World's lock (re-entrant), closed to the physics thread while it runs one of an input
    source's methods: a source is handed what it reads (app.world.sources) and never calls back
    into the World during its block, where a change would land mid-block or, waiting for the
    physics thread, never. Such a call raises RuntimeError; a source's own threads may call."""

    def __init__(self) -> None:
        self._lock = threading.RLock()
        self._source_thread: int | None = None  # the thread running a source's method now

    def refuse_source(self) -> None:
        """RuntimeError if the calling thread is running a source's method for the World."""
        if self._source_thread is not None and self._source_thread == threading.get_ident():
            raise RuntimeError(
                "an input source called the World during its own block; a source reads what "
                "the World hands it (on_snapshot, on_line_end) and changes nothing else"
            )

    def __enter__(self) -> WorldLock:
        self.refuse_source()
        self._lock.acquire()
        return self

    def __exit__(self, *exc: object) -> None:
        self._lock.release()

    @contextlib.contextmanager
    def source_call(self) -> Iterator[None]:
        """Around the physics thread's call of a source's method."""
        self._source_thread = threading.get_ident()
        try:
            yield
        finally:
            self._source_thread = None


class WorldCore:
    """Every field of the World, with its role. Roles: *config* (set once), *shared* (read and
    written by callers and the physics thread under ``_lock``), *physics* (written by the
    physics thread only; callers read it under ``_lock``, or not at all).

    on_event: called as ``on_event(kind, message)`` from the physics thread (see World).
    """

    def __init__(
        self, settings: Settings, block_s: float, on_event: Callable[[str, str], None] | None
    ) -> None:
        self.block_s = float(block_s)  # config: s of simulated time per compiled call
        self._on_event = on_event or (lambda kind, msg: None)  # config
        self._lock = WorldLock()  # guards every shared field
        self._pending = Pending()  # shared: callers queue, the physics thread applies
        self._stop = threading.Event()  # shared: ends the physics thread
        self._wake = threading.Event()  # shared: a caller queued something
        self._paused = False  # shared
        self._thread: threading.Thread | None = None  # the physics thread (start, stop)
        self._resets = 0  # physics: sky resets so far (divergence, failure or requested)
        self._serial = 0  # shared: the last snapshot's serial
        self._next_id = 0  # physics: the next slot id
        # physics: (wall s, simulated s, steps) of the last blocks, for the rates
        self._rate_window: deque[tuple[float, float, int]] = deque(maxlen=240)
        self._wind_building = False  # physics (and a failed build): a wind build runs off it
        #: shared: the settings key of the last wind build started: only it may land (an
        #: earlier build finishing after it would otherwise replace it in the pending queue).
        self._wind_want: Settings | None = None
        self.failures = 0  # physics: exceptions the physics thread recovered from
        self._settings = settings  # shared: the sky's Settings (kite fields: kite 0's)
        self._slots: list[Slot] = []  # shared: the kites, in index order
        # Set by Sky._relaunch (and the wind by World.__init__):
        self.state: sim.SimState  # physics: the sky's state
        self.params: sim.SimParams  # physics: its parameters, the ground among them (terrain)
        self.inputs: sim.Inputs  # physics: the hands, reel rates and βF of the next block
        self.wind: wind.Wind  # physics: the wind the sky flies in
        self.kite: shapes.KiteParams  # physics: kite 0's flown params
        #: physics: the last settings that worked, to rebuild from after a failure
        self._good: tuple[Settings, list[tuple[int, KiteSettings, tuple[float, float]]]]
        self._snapshot: Snapshot  # shared: the newest snapshot

    def _config(self) -> tuple[Settings, list[tuple[int, KiteSettings, tuple[float, float]]]]:
        return self._settings, [(sl.id, sl.settings, sl.launch) for sl in self._slots]

    def _flight(self, k: int, sl: Slot) -> tuple[str, str]:
        """Kite ``k``'s flight state and cue now (physics.states.classify)."""
        st = self.state
        return states.classify(
            self.params,
            st,
            k,
            self._settings.wind_speed,
            since_launch=st.time - sl.launched_at,
            tails_removed=tails_removed(sl),
        )

    def _publish(self, rate: float, steps: float) -> None:
        """Make the sky now the newest snapshot (``rate``, ``steps``: as :meth:`_make_snapshot`)."""
        snap = self._make_snapshot(rate, steps)
        with self._lock:
            self._snapshot = snap

    def _publish_idle(self) -> None:
        """Publish the sky after a change made between blocks (no rates: nothing was stepped)."""
        self._publish(0.0, 0.0)

    def _refresh_snapshot(self) -> None:
        """A new snapshot with the current owners (the state object is not touched)."""
        with self._lock:
            old = self._snapshot
            owners = {sl.id: sl.owner for sl in self._slots}
            sources = {sl.id: source_name(sl.steering()) for sl in self._slots}
            kites = tuple(
                dataclasses.replace(
                    kv, owner=owners.get(kv.id, kv.owner), source=sources.get(kv.id, kv.source)
                )
                for kv in old.kites
            )
            self._serial += 1
            self._snapshot = dataclasses.replace(old, kites=kites, serial=self._serial)

    def _rates(self) -> tuple[float, float]:
        w = self._rate_window
        now = time.perf_counter()
        while w and now - w[0][0] > 1.0:
            w.popleft()
        if len(w) < 2:
            return 0.0, 0.0
        elapsed = w[-1][0] - w[0][0]
        if elapsed <= 0:
            return 0.0, 0.0
        sim_s = sum(x[1] for x in list(w)[1:])
        steps = sum(x[2] for x in list(w)[1:])
        return sim_s / elapsed, steps / elapsed

    def _make_snapshot(self, rate: float, steps: float) -> Snapshot:
        """A snapshot of the sky now (``rate`` simulated s per wall s, ``steps`` per wall s)."""
        with self._lock:
            self._serial += 1
            serial = self._serial
            paused = self._paused
        flights = [self._flight(k, sl) for k, sl in enumerate(self._slots)]
        return snapshot.take(
            self.params,
            self.state,
            self.inputs,
            self.wind,
            self._slots,
            self._settings,
            flights,
            serial,
            paused,
            self._resets,
            rate,
            steps,
        )
