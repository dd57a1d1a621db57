"""The physics thread: blocks of steps paced to real time, the sources' inputs, the outcomes.

Time: the physics advances in blocks of ``block_s`` simulated seconds (``block_s / dt`` steps per
compiled call). The thread keeps ``simulated time = speed × wall time`` (speed 1 = real time, 0.1
= slow motion for teaching); when it falls behind by more than ``max_lag_s`` it drops the debt
rather than racing to catch up (a paused debugger or a swamped machine must not make the kite
fast-forward).

Outcomes: every kite has a flight state (``KiteView.flight``: flying, launching, crashed, stalled,
overpowered or tumbled, from ``physics.states.classify``) and a cue, a short "why" for a teacher.
A kite coming down on the ground (crashed) or tumbling is announced once each time, with its cue
(``on_event("kite", "kite 2 crashed: Not enough wind: …")``). A kite on the ground flies off again
when its lift and the line's pull allow (a tug helps); :meth:`World.relaunch` puts it back up at
once. A tumbled kite (``physics.sim.KITE_TUMBLED``: the physics freezes it, the others fly on) is
relaunched ``RELAUNCH_PAUSE`` simulated seconds later (or at once on Reset); a broken spar is
announced once per launch. After any (re)launch the read-outs are the physics' forces for the
launch state (``physics.sim.evaluate``), paused or not.

Failure: the physics thread never dies silently. Any exception in its loop is reported to every
viewer (``on_event("reset", …)``) and the sky is rebuilt from the last settings that worked.
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from app.world.settings import (
    LINE_LENGTH_RANGE,
    REEL_RATE_MAX,
    KiteSettings,
    Settings,
    mirror,
    reach,
)
from app.world.sky import Sky
from app.world.slots import Op, Pending, Slot, kite_params
from app.world.sources import source_name
from physics import sim, states
from physics.message import Message

TUG_DISTANCE = 1.0  # m, how far a quick tug moves the hand upwind
TUG_SECONDS = 0.4  # s, out and back
RUNAWAY_DISTANCE = 1.0e4  # m: a kite further than this from its flyer counts as diverged
RELAUNCH_PAUSE = 3.0  # s simulated between a kite tumbling and its relaunch
REARM_SECONDS = 1.0  # s simulated in the air before a kite's next crash is announced again
APPLY_TIMEOUT = 10.0  # s a caller waits for the physics thread to add or remove a kite


class Runner(Sky):
    """The World's thread layer: runs blocks, in its thread or the caller's (run_blocks)."""

    def _submit(self, fn: Callable[[], Any], wait: bool = True) -> Any:
        """Run ``fn`` on the physics thread at the next block boundary (at once when the thread is
        not running) and hand back its result or exception."""
        op = Op(fn)
        running = self._thread is not None and self._thread.is_alive()
        if not running:
            with self._lock:
                op.run()
        else:
            with self._lock:
                self._pending.ops.append(op)
            self._wake.set()
            if not wait:
                return None
            if not op.done.wait(APPLY_TIMEOUT):
                raise TimeoutError(
                    Message("world.timeout", "the physics thread did not apply the change in time")
                )
        if op.error is not None:
            raise op.error
        return op.result

    def start(self) -> None:
        self._lock.refuse_source()
        if self._thread is not None:
            return
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="takoage-physics", daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 5.0) -> None:
        self._lock.refuse_source()
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout)
            self._thread = None

    @property
    def alive(self) -> bool:
        """Whether the physics thread runs."""
        return self._thread is not None and self._thread.is_alive()

    def run_blocks(self, n: int) -> None:
        """Advance ``n`` blocks synchronously in the caller's thread (tests, headless use; do not
        call while the thread runs). Failures recover as in the thread."""
        self._lock.refuse_source()
        for _ in range(n):
            try:
                self._apply_pending()
                self._block()
            except Exception as e:
                self._recover(e)

    def _run(self) -> None:
        wall0 = time.perf_counter()
        sim_done = 0.0  # simulated seconds owed to the wall clock since wall0, at speed
        max_lag_s = 0.25
        while not self._stop.is_set():
            try:
                self._apply_pending()
                with self._lock:
                    paused = self._paused
                    steps = self._pending.steps
                    self._pending.steps = 0
                    speed = self._settings.speed
                if paused:
                    for _ in range(steps):
                        self._block()
                    self._publish_idle()
                    self._wake.wait(0.05)
                    self._wake.clear()
                    wall0, sim_done = time.perf_counter(), 0.0
                    continue
                now = time.perf_counter()
                span = self.block_span()
                owed = (now - wall0) * speed - sim_done
                if owed > max_lag_s:  # fell behind: drop the debt instead of fast-forwarding
                    sim_done += owed - span
                    owed = span
                if owed >= span:
                    self._block()
                    sim_done += span
                else:
                    self._wake.wait((span - owed) / max(speed, 1e-3))
                    self._wake.clear()
                if now - wall0 > 60.0:  # keep the float sums small
                    wall0 += now - wall0
                    sim_done = 0.0
            except Exception as e:  # the thread must never die silently
                self._recover(e)
                self._stop.wait(0.05)
                wall0, sim_done = time.perf_counter(), 0.0

    def _recover(self, e: BaseException) -> None:
        """After a failure anywhere in the loop: tell every viewer, rebuild the sky from the last
        settings that worked (a fresh wind too), keep the owners and sources."""
        self.failures += 1
        msg = f"{type(e).__name__}: {e}"
        try:
            self._on_event(
                "reset", f"The physics failed ({msg}); the sky was rebuilt from the last settings."
            )
        except Exception:
            pass
        s, kites = self._good
        owners = {sl.id: (sl.owner, sl.source) for sl in self._slots}
        for attempt in (s, Settings()):
            try:
                slots = []
                for sid, ks, launch in kites if attempt is s else [(0, KiteSettings(), (0, 0))]:
                    sl = Slot(id=sid, settings=ks, kite=kite_params(ks), launch=launch)
                    sl.owner, sl.source = owners.get(sid, (None, None))
                    slots.append(sl)
                self.wind = self._make_wind(attempt)
                self._relaunch(slots, {}, attempt)
                with self._lock:
                    self._pending = Pending()
                    self._resets += 1
                self._good = self._config()
                self._publish_idle()
                return
            except Exception as e2:  # even the last good settings fail: try the defaults
                msg = f"{type(e2).__name__}: {e2}"
        try:
            self._on_event("error", f"could not rebuild the sky ({msg})")
        except Exception:
            pass

    def _inputs_for_block(self, span: float) -> None:
        """Each kite's hand and reel rate for the next block, from its source, which is handed
        the newest snapshot first (``on_snapshot``, if it has one). A source that stops reeling
        (a rate, then None) leaves the line at the length it has: that becomes its target."""
        st = self.state
        t_end = st.time + span
        with self._lock:
            snap = self._snapshot
        for k, sl in enumerate(self._slots):
            src = sl.steering()
            try:
                with self._lock.source_call():
                    seen = getattr(src, "on_snapshot", None)
                    if seen is not None:
                        seen(snap, k)
                    target = src.hand_target(t_end)
                    rate = src.reel_rate(t_end, float(st.line_length[k]))
            except Exception as e:  # a failing source lets go of its kite, the sky flies on
                self._on_event("error", f"kite {k}'s {source_name(src)} failed ({e}); released")
                with self._lock:
                    sl.source = None
                    sl.marker.set(st.hand[k].copy())
                target, rate = None, None
            hand = st.hand[k].copy() if target is None else np.asarray(target, dtype=float)
            if not np.all(np.isfinite(hand)):
                hand = st.hand[k].copy()
            hand = reach(hand, sl.launch)
            if sl.tug is not None:
                age = t_end - sl.tug.start
                if age >= TUG_SECONDS:
                    sl.tug = None
                else:
                    hand = hand + sl.tug.direction * TUG_DISTANCE * math.sin(
                        math.pi * age / TUG_SECONDS
                    )
            self.inputs.hand[k] = hand
            if rate is None or not math.isfinite(rate):
                if sl.reeled_by is src:
                    self._hold_line(k, sl)
                sl.reeled_by = None
                gap = sl.settings.line_length - float(st.line_length[k])
                rate = 0.0 if abs(gap) < 1e-6 else gap / span
            else:
                sl.reeled_by = src
            self.inputs.reel_rate[k] = max(-REEL_RATE_MAX, min(REEL_RATE_MAX, rate))

    def _hold_line(self, k: int, sl: Slot) -> None:
        """Make kite ``k``'s line length now its target (its source reeled it there)."""
        lo, hi = LINE_LENGTH_RANGE
        length = min(max(float(self.state.line_length[k]), lo), hi)
        with self._lock:
            sl.settings = dataclasses.replace(sl.settings, line_length=length)
            if k == 0:
                self._settings = mirror(self._settings, sl.settings)

    def _block(self) -> None:
        s = self._settings
        st = self.state
        n = max(1, round(self.block_s / s.dt))
        span = n * s.dt
        self._inputs_for_block(span)
        slots = self._slots
        listeners = [(k, sl.source) for k, sl in enumerate(slots) if sl.source is not None]
        trace = sim.Trace.empty(n, len(slots)) if listeners else None
        t0 = st.time
        try:
            sim.advance(self.params, st, self.inputs, s.dt, self.wind, n, trace=trace)
            self.wind.advance(t0, span)
            for note in self.wind.notices():  # the wind tells each kind once: pass it on once
                self._on_event("info", note)
            far = np.linalg.norm(st.kite_pos - st.hand, axis=1)
            if not np.all(np.isfinite(far)) or float(far.max()) > RUNAWAY_DISTANCE:
                raise sim.SimulationDiverged(f"a kite ran away to {far.max():.3g} m from its flyer")
        except (sim.SimulationDiverged, FloatingPointError) as e:
            self._relaunch(slots, {}, s)
            self._resets += 1
            self._on_event("reset", f"The simulation went unstable and was reset ({e}).")
            trace = None
        if trace is not None:
            for k, src in listeners:
                try:
                    with self._lock.source_call():
                        src.on_feedback(
                            trace.t[:n].copy(),
                            trace.hand_force[:n, k].copy(),
                            trace.tension[:n, k].copy(),
                        )
                except Exception as e:
                    self._on_event("error", f"kite {k}'s {source_name(src)} feedback failed: {e}")
        for k, src in listeners:
            hook = getattr(src, "on_line_end", None)
            if hook is None:
                continue
            try:  # a device renders the line's first segment until the next block
                end = sim.line_end(self.params, self.state, self.inputs, k)
                with self._lock.source_call():
                    hook(end, k, slots[k].id, s.wind_dir_deg)
            except Exception as e:
                self._on_event("error", f"kite {k}'s {source_name(src)} line model failed: {e}")
        self._outcomes()
        self._rate_window.append((time.perf_counter(), span, n))
        self._publish(*self._rates())

    def _outcomes(self) -> None:
        """Each kite's flight state; announce a kite coming down (crashed) or tumbling once each
        time, with its cue, and a broken spar once per launch; relaunch a tumbled kite after
        RELAUNCH_PAUSE."""
        st = self.state
        due: set[int] = set()
        for k, sl in enumerate(self._slots):
            flight, cue = self._flight(k, sl)
            sl.flight, sl.cue = flight, cue
            if flight != states.CRASHED:
                if sl.airborne_since is None:
                    sl.airborne_since = st.time
            elif sl.airborne_since is not None:
                # One message a crash: a kite bouncing or dragged along the grass comes down
                # again and again; it is news again only after REARM_SECONDS in the air.
                if st.time - sl.airborne_since >= REARM_SECONDS or "crash" not in sl.told:
                    sl.told.add("crash")
                    self._on_event("kite", f"kite {k} crashed: {cue}")
                sl.airborne_since = None
            if st.tumbled(k) and "tumble" not in sl.told:
                sl.told.add("tumble")
                sl.relaunch_at = st.time + RELAUNCH_PAUSE
                self._on_event(
                    "kite",
                    f"kite {k} tumbled at t = {st.status_time[k]:.2f} s: {cue}; relaunching in "
                    f"{RELAUNCH_PAUSE:g} s",
                )
            if st.spar_broken[k] and "spar" not in sl.told:
                sl.told.add("spar")
                self._on_event(
                    "kite", f"kite {k}: its spar broke at t = {st.spar_broke_at[k]:.2f} s"
                )
            if st.line_cut(k) and "cut" not in sl.told:
                sl.told.add("cut")
                by = int(st.cut_by[k])
                how = f"by kite {by}" if by >= 0 else "under its own pull"
                self._on_event("kite", f"kite {k}'s line was cut {how} at t = {st.cut_at[k]:.2f} s")
            if sl.relaunch_at is not None and st.time >= sl.relaunch_at:
                due.add(sl.id)
        if due:
            self._relaunch_ids(due)
            self._on_event("kite", f"relaunched {len(due)} kite(s)")
