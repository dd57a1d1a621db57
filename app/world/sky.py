"""The sky the physics flies: its kites as SimParams, (re)launches, and queued changes applied.

Kites: adding, removing or relaunching one kite rebuilds the physics parameters and carries every
other kite's rows (rigid state, string and tail nodes, line length, outcomes) over unchanged, so
the others fly on without a jump. Queued changes are applied by the physics thread at a block
boundary, to a copy first: a change the physics refuses is never committed.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from app.world.settings import KiteSettings, Settings, mirror
from app.world.slots import Pending, Slot, Tug, kite_params
from app.world.wind_builder import WindBuilder
from physics import shapes, sim, states, wind
from physics.sim import carry


class Sky(WindBuilder):
    """The World's sky layer (physics thread, or the constructor)."""

    def _new_slot(self, ks: KiteSettings, launch: tuple[float, float]) -> Slot:
        slot = Slot(id=self._next_id, settings=ks, kite=kite_params(ks), launch=launch)
        self._next_id += 1
        return slot

    def _sim_params(
        self,
        kites: list[shapes.KiteParams],
        slots: list[Slot],
        s: Settings,
        ground: Any = None,
        lengths: dict[int, float] | None = None,
    ) -> sim.SimParams:
        """lengths: slot id -> m, the line a kite is launched on (default: its target length)."""
        hf, heading = (
            ground if ground is not None else (self.params.terrain, self.params.terrain_heading_deg)
        )
        at = {sl.id: sl.settings.line_length for sl in slots} | (lengths or {})
        return sim.SimParams(
            kites=tuple(kites),
            line=sim.LineParams.of_material(
                slots[0].settings.line_material, length=at[slots[0].id]
            ),
            lines=tuple(
                sim.LineParams.of_material(sl.settings.line_material, length=at[sl.id])
                for sl in slots
            ),
            hands=tuple(sl.launch for sl in slots),
            terrain=hf,
            terrain_heading_deg=heading,
        )

    def _relaunch(
        self,
        slots: list[Slot],
        keep: dict[int, int],
        s: Settings,
        lengths: dict[int, float] | None = None,
        keep_clock: bool = False,
    ) -> None:
        """Make ``slots`` the sky: new SimParams, kites ``keep`` (new index -> old index) carried
        over from the current state, the others launched afresh (on ``lengths[slot id]`` m of
        line if given, else their target length) with the physics' forces of their launch state
        (sim.evaluate), so a paused sky shows them too. The clock restarts at 0 when no kite is
        kept, unless ``keep_clock``. Nothing is committed unless the physics accepts the
        parameters (check_dt)."""
        ground = self._ground(s)
        params = self._sim_params([sl.kite for sl in slots], slots, s, ground, lengths)
        sim.check_dt(params, s.dt)
        state = sim.initial_state(params, s.wind_dir_deg)
        old_inputs = getattr(self, "inputs", None)
        old = getattr(self, "state", None)
        if keep and old is not None:
            carry.carry_over(self.params, old, params, state, keep)
        elif keep_clock and old is not None:
            state.t[:] = old.t
        fresh = [b for b in range(len(slots)) if b not in keep]
        for b in fresh:  # a hand launch is never square to the wind (sim.HAND_LAUNCH_TILT_DEG)
            sim.tilt(state, b, sim.HAND_LAUNCH_TILT_DEG)
        if fresh:
            sim.evaluate(params, state, self.wind, fresh)
        inputs = sim.Inputs.hold(state)
        for b, sl in enumerate(slots):
            inputs.beta_f[b] = sl.settings.beta_f
            if b in keep and old_inputs is not None:
                inputs.hand[b] = old_inputs.hand[keep[b]]
            else:
                sl.marker.set(state.hand[b])
                sl.tug = None
                sl.told = set()
                sl.relaunch_at = None
                sl.launched_at = state.time
                sl.flight, sl.cue = states.LAUNCHING, ""
                sl.airborne_since = state.time
        with self._lock:
            self.params = params
            self.state = state
            self.inputs = inputs
            self._slots = slots
            self.kite = slots[0].kite
            self._settings = mirror(s, slots[0].settings)

    def _relaunch_ids(self, ids: set[int], lengths: dict[int, float] | None = None) -> None:
        """Relaunch the kites with slot ids ``ids`` (on ``lengths[slot id]`` m of line if given);
        the others carry over and the clock runs on."""
        slots = list(self._slots)
        keep = {i: i for i, sl in enumerate(slots) if sl.id not in ids}
        self._relaunch(slots, keep, self._settings, lengths, keep_clock=True)

    def _apply_pending(self) -> None:
        """Run the callers' queued operations and commit their queued changes (a block boundary)."""
        with self._lock:
            p = self._pending
            self._pending = Pending(steps=p.steps)
            old = self._settings
        for op in p.ops:
            op.run()
        try:
            self._commit(p, old)
        except Exception as e:  # a refused change: the old settings stay, the viewers are told
            self._on_event("error", f"could not apply the change: {e}")
        with self._lock:
            slots = list(self._slots)
        for sid in p.tugs:
            for sl in slots:
                if sl.id == sid:
                    d = -wind.direction_vector(self._settings.wind_dir_deg)
                    sl.tug = Tug(self.state.time, d)
        if p.settings or p.kites or p.reset or p.wind is not None:
            # The changed sky is the newest snapshot before the next block: what a source is
            # handed then (and a reader sees) is never a sky the physics has left behind.
            self._publish(*self._rates())

    def _commit(self, p: Pending, old: Settings) -> None:
        """Apply the queued settings ``p`` to a copy, build, and only then make them current."""
        new = dataclasses.replace(old, **p.settings) if p.settings else old
        slots = list(self._slots)
        changed_kites: dict[int, KiteSettings] = {}
        for sl in slots:
            ch = p.kites.get(sl.id)
            if ch:
                changed_kites[sl.id] = dataclasses.replace(sl.settings, **ch)
        relaunch: set[int] = set()
        if p.reset:
            relaunch = {sl.id for sl in slots}
        for sl in slots:
            ks = changed_kites.get(sl.id)
            if ks is not None and (
                ks.kite != sl.settings.kite
                or ks.tails != sl.settings.tails
                or ks.line_material != sl.settings.line_material
            ):
                relaunch.add(sl.id)
        if new.dt != old.dt or relaunch:
            # Build the new sky first: a dt or kite the physics refuses raises here, before
            # anything is committed.
            kites = [
                kite_params(changed_kites[sl.id])
                if sl.id in relaunch and sl.id in changed_kites
                else sl.kite
                for sl in slots
            ]
            sim.check_dt(self._sim_params(kites, slots, new), new.dt)
        wind_changed = any(
            getattr(new, k) != getattr(old, k)
            for k in ("wind_model", "terrain", "grid", "gust_intensity", "seed")
        )
        if p.wind is not None and p.wind_for is not None:
            self._wind_building = False
            # The build for these settings, or for those until this change (a speed or
            # direction change below then retunes it or builds anew): dropping the latter left
            # the sky on its stand-in when the build landed with the change.
            if p.wind_for in (self._wind_key(new), self._wind_key(old)):
                self.wind = p.wind
                self._on_event("info", f"{new.wind_model} wind ready")
        if wind_changed:
            self._build_wind_async(new)
        elif new.wind_speed != old.wind_speed or new.wind_dir_deg != old.wind_dir_deg:
            # While a fluid is being built the current wind is a stand-in: retuning it would
            # leave the build for the old speed to be thrown away (its key no longer matches)
            # and the sky on the stand-in. Build for the new settings instead.
            if self._wind_building or not self.wind.retune(new.wind_speed, new.wind_dir_deg):
                self._build_wind_async(new)
        new_slots = []
        for sl in slots:
            ks = changed_kites.get(sl.id)
            if ks is None:
                new_slots.append(sl)
                continue
            if sl.id in relaunch:
                sl = dataclasses.replace(sl, settings=ks, kite=kite_params(ks))
            else:
                sl.settings = ks
            new_slots.append(sl)
        if relaunch:
            keep = {i: i for i, sl in enumerate(new_slots) if sl.id not in relaunch}
            # Another kite is launched into the same sky: its clock runs on (a Reset restarts it).
            self._relaunch(new_slots, keep, new, keep_clock=not p.reset)
            if p.reset:
                self._resets += 1
        else:
            with self._lock:
                self._settings = mirror(new, new_slots[0].settings)
                self._slots = new_slots
            if wind_changed or p.wind is not None or new.wind_dir_deg != old.wind_dir_deg:
                self._retarget_ground(new)
        for i, sl in enumerate(self._slots):
            self.inputs.beta_f[i] = sl.settings.beta_f
        self.kite = self._slots[0].kite
        self._good = self._config()
