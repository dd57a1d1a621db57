"""The shared world: one simulated sky with any number of kites, stepped in its own thread at a
fixed dt, paced to real time.

Nothing here knows about viser. The GUI, the hand markers, a script or a device daemon talk to the
world only through :class:`World`'s methods, which *queue* a change; the physics thread applies
queued changes at the next block boundary, so the physics never sees a half-made change and no
callback ever runs inside a step. Readers take :meth:`World.snapshot` (app.world.snapshot).

Settings are validated in the caller's thread (a dt beyond ``physics.sim.dt_bound`` raises
ValueError naming the bound) before they are queued.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np

from app.world.runner import Runner
from app.world.settings import KITE_FIELDS, KiteSettings, Settings, clean, flyer, reach
from app.world.slots import MAX_KITES, Slot, free_launch, kite_params
from app.world.snapshot import Snapshot
from app.world.sources import InputSource, source_name
from physics import sim
from physics.message import Message


class World(Runner):
    """One shared sky with one or more kites, stepped by a background thread.

    settings: the initial Settings (validated: an unknown kite raises ValueError here); its kite
        fields make kite 0.
    block_s: s of simulated time per compiled call (rounded to a whole number of dt, see
        :meth:`block_span`; 8 ms = 125 blocks per simulated second by default).
    on_event: called as ``on_event(kind, message)`` from the physics thread for things every viewer
        should be told about (kind: ``"reset"``, ``"error"``, ``"info"``, ``"kite"`` for one
        kite's news: tumbled, spar broken, relaunched); keep it quick.

    Kites are addressed by index (``kite_index``, 0 = the first); ``by`` is the client id of the
    browser asking (None = the server itself, which always may). Thread safety: every public
    method may be called from any thread, but not by an input source from its own methods while
    the physics thread runs them (RuntimeError; app.world.sources).
    """

    def __init__(
        self,
        settings: Settings | None = None,
        block_s: float = 0.008,
        on_event: Callable[[str, str], None] | None = None,
    ) -> None:
        s = settings or Settings()
        super().__init__(s, block_s, on_event)
        ks = KiteSettings(s.kite, s.tails, s.line_length, s.beta_f)
        self._slots = [self._new_slot(ks, (0.0, 0.0))]
        self.wind = self._make_wind(s)
        self._relaunch(self._slots, {}, s)  # raises on a bad kite or dt, before any thread
        self._good = self._config()
        self._snapshot = self._make_snapshot(0.0, 0.0)

    # ------------------------------------------------------------------ public API (any thread)

    @property
    def settings(self) -> Settings:
        """The sky's settings (kite fields: kite 0's)."""
        with self._lock:
            return self._settings

    @property
    def n_kites(self) -> int:
        with self._lock:
            return len(self._slots)

    def kite_settings(self, kite_index: int = 0) -> KiteSettings:
        with self._lock:
            return self._slot(kite_index).settings

    def _slot(self, kite_index: int) -> Slot:
        slots = self._slots
        if not (isinstance(kite_index, int | np.integer) and 0 <= kite_index < len(slots)):
            raise ValueError(
                Message(
                    "world.no_kite",
                    "there is no kite {index} (the sky has {n})",
                    index=kite_index,
                    n=len(slots),
                )
            )
        return slots[int(kite_index)]

    def _prospective(
        self,
        sky: dict[str, Any],
        kite_changes: dict[int, dict[str, Any]],
        extra: KiteSettings | None = None,
    ) -> None:
        """Check that the sky with queued changes plus ``sky`` / ``kite_changes`` (slot id ->
        changes), and an ``extra`` kite, is one the physics accepts (raises ValueError)."""
        with self._lock:
            s = dataclasses.replace(self._settings, **self._pending.settings, **sky)
            slots = list(self._slots)
            pend = {i: dict(c) for i, c in self._pending.kites.items()}
        kites, fake = [], []
        for sl in slots:
            ch = {**pend.get(sl.id, {}), **kite_changes.get(sl.id, {})}
            ks = dataclasses.replace(sl.settings, **ch) if ch else sl.settings
            kites.append(sl.kite if ks == sl.settings else kite_params(ks))
            fake.append(dataclasses.replace(sl, settings=ks))
        if extra is not None:
            kites.append(kite_params(extra))
            fake.append(dataclasses.replace(fake[0], settings=extra, launch=(0.0, 1e3)))
        sim.check_dt(self._sim_params(kites, fake, s), s.dt)

    def configure(
        self, kite_index: int | None = None, by: int | None = None, **changes: Any
    ) -> None:
        """Queue new settings (the names of :class:`Settings`, plus ``design``); numbers are
        clamped to their ranges. Kite settings (kite, tails, line_length, beta_f, design) go to
        kite ``kite_index`` (default 0), the rest to the sky. Raises ValueError at once, in the
        caller's thread, for an unknown name, a non-finite number, an unknown kite or wind model,
        or a dt beyond the physics' stability bound for these kites (the message names it);
        PermissionError if ``by`` (a client id) does not own that kite and asks to change it."""
        checked = clean(changes)
        kite = {k: v for k, v in checked.items() if k in (*KITE_FIELDS, "design", "line_material")}
        sky = {k: v for k, v in checked.items() if k not in kite}
        with self._lock:
            slot = self._slot(0 if kite_index is None else kite_index)
            if kite and by is not None and slot.owner != by:
                raise PermissionError(
                    Message(
                        "world.not_yours",
                        "kite {index} is not yours to change",
                        index=kite_index or 0,
                    )
                )
            sid = slot.id
        if "dt" in sky or "kite" in kite or "tails" in kite:
            self._prospective(sky, {sid: kite})
        with self._lock:
            self._pending.settings.update(sky)
            if kite:
                self._pending.kites.setdefault(sid, {}).update(kite)
        self._wake.set()

    def _may_steer(self, slot: Slot, index: int, by: int | None) -> None:
        if by is not None and slot.owner != by:
            raise PermissionError(
                Message(
                    "world.flown_by",
                    "kite {index} is flown by {who}, not by you",
                    index=index,
                    who=flyer(slot.owner),
                )
            )

    def set_hand(
        self,
        position: np.ndarray | tuple[float, float, float],
        kite_index: int = 0,
        by: int | None = None,
    ) -> None:
        """Move kite ``kite_index``'s hand marker to ``position`` (3,) m, world frame; clamped to
        the flyer's reach. PermissionError if ``by`` does not own the kite or another source
        steers it."""
        p = np.asarray(position, dtype=float).reshape(3)
        if not np.all(np.isfinite(p)):
            raise ValueError(
                Message("world.hand", "hand position must be finite, got {got}", got=p)
            )
        with self._lock:
            slot = self._slot(kite_index)
            self._may_steer(slot, kite_index, by)
            if slot.source is not None:
                raise PermissionError(
                    Message(
                        "world.steered",
                        "kite {index} is steered by its {source}",
                        index=kite_index,
                        source=source_name(slot.source),
                    )
                )
            slot.marker.set(reach(p, slot.launch))
        self._wake.set()

    def reel(self, metres: float, kite_index: int = 0, by: int | None = None) -> None:
        """Let out (> 0) or reel in (< 0) ``metres`` of kite ``kite_index``'s line: moves its
        target line length."""
        with self._lock:
            slot = self._slot(kite_index)
            self._may_steer(slot, kite_index, by)
            cur = self._pending.kites.get(slot.id, {}).get("line_length", slot.settings.line_length)
        self.configure(kite_index=kite_index, line_length=float(cur) + float(metres))

    def tug(self, kite_index: int = 0, by: int | None = None) -> None:
        """A quick tug: the hand moves TUG_DISTANCE upwind and back over TUG_SECONDS."""
        with self._lock:
            slot = self._slot(kite_index)
            self._may_steer(slot, kite_index, by)
            self._pending.tugs.add(slot.id)
        self._wake.set()

    def relaunch(self, kite_index: int = 0, by: int | None = None) -> None:
        """Put kite ``kite_index`` back up, as a flyer relaunches a kite that came down: at its
        launch attitude, downwind of its flyer on a taut line of its current length, at rest
        (the flyer's hand goes back home); the other kites fly on untouched. PermissionError if
        ``by`` does not own the kite (as :meth:`tug`)."""
        with self._lock:
            slot = self._slot(kite_index)
            self._may_steer(slot, kite_index, by)
            sid = slot.id

        def op() -> None:
            k = next((i for i, sl in enumerate(self._slots) if sl.id == sid), None)
            if k is None:
                return  # removed meanwhile
            self._relaunch_ids({sid}, {sid: float(self.state.line_length[k])})
            self._on_event("kite", f"kite {k} relaunched")
            self._publish_idle()

        self._submit(op, wait=False)

    def reset(self, kite_index: int | None = None) -> None:
        """Relaunch every kite with the current settings (or only kite ``kite_index``)."""
        if kite_index is None:
            with self._lock:
                self._pending.reset = True
            self._wake.set()
            return
        with self._lock:
            sid = self._slot(kite_index).id
        self._submit(lambda: self._relaunch_ids({sid}), wait=False)

    def pause(self, paused: bool = True) -> None:
        with self._lock:
            self._paused = bool(paused)
        self._wake.set()

    @property
    def paused(self) -> bool:
        with self._lock:
            return self._paused

    def single_step(self, blocks: int = 1) -> None:
        """While paused, advance by ``blocks`` blocks (``block_s`` each)."""
        with self._lock:
            self._pending.steps += max(1, int(blocks))
        self._wake.set()

    def snapshot(self) -> Snapshot:
        with self._lock:
            return self._snapshot

    def block_span(self) -> float:
        """Simulated seconds one block advances: a whole number of dt."""
        dt = self.settings.dt
        return max(1, round(self.block_s / dt)) * dt

    def hand_home(self, kite_index: int = 0) -> np.ndarray:
        """The launch position of kite ``kite_index``'s hand (3,) m."""
        with self._lock:
            return sim.hand_positions(self.params, self._settings.wind_dir_deg)[kite_index].copy()

    # -- kites

    def add_kite(
        self,
        preset: str = "rectangular",
        line_length: float = 30.0,
        owner: int | None = None,
        tails: bool = True,
        beta_f: float = 1.0,
        design: str = "",
        line_material: str = "braided polyester",
    ) -> int:
        """Launch one more kite; returns its index. Its flyer stands LAUNCH_SPACING m from the
        others across the wind (the nearest free place). The other kites fly on undisturbed.
        Raises ValueError for a bad preset, a full sky (MAX_KITES) or a dt the new kite cannot
        run at."""
        c = clean(
            {
                "kite": preset,
                "line_length": line_length,
                "beta_f": beta_f,
                "tails": tails,
                "line_material": line_material,
            }
        )
        ks = KiteSettings(
            c["kite"], c["tails"], c["line_length"], c["beta_f"], str(design), c["line_material"]
        )
        full = Message("world.full", "the sky holds at most {most} kites", most=MAX_KITES)
        if self.n_kites >= MAX_KITES:
            raise ValueError(full)
        self._prospective({}, {}, extra=ks)

        def op() -> int:
            if len(self._slots) >= MAX_KITES:
                raise ValueError(full)
            slot = self._new_slot(ks, free_launch(self._slots, self._settings.wind_dir_deg))
            slot.owner = owner
            slots = [*self._slots, slot]
            self._relaunch(slots, {i: i for i in range(len(slots) - 1)}, self._settings)
            self._publish_idle()
            return len(slots) - 1

        return int(self._submit(op))

    def remove_kite(self, kite_index: int) -> None:
        """Take kite ``kite_index`` out of the sky (the others keep flying; indices after it shift
        down by one). ValueError for the last kite."""
        with self._lock:
            sid = self._slot(kite_index).id
            if len(self._slots) == 1:
                raise ValueError(Message("world.last_kite", "the last kite cannot be removed"))

        def op() -> None:
            old = self._slots
            idx = next(i for i, sl in enumerate(old) if sl.id == sid)
            slots = [sl for sl in old if sl.id != sid]
            keep = {b: (b if b < idx else b + 1) for b in range(len(slots))}
            self._relaunch(slots, keep, self._settings)
            self._publish_idle()

        self._submit(op)

    def owner(self, kite_index: int) -> int | None:
        with self._lock:
            return self._slot(kite_index).owner

    def own_kite(self, client_id: int) -> int | None:
        """The index of the kite browser ``client_id`` flies, or None."""
        with self._lock:
            for i, sl in enumerate(self._slots):
                if sl.owner == client_id:
                    return i
        return None

    def set_owner(self, kite_index: int, client_id: int | None) -> None:
        """Give kite ``kite_index`` to browser ``client_id`` (None frees it). A browser flies one
        kite: any other it owned becomes free."""
        with self._lock:
            slot = self._slot(kite_index)
            if client_id is not None:
                for sl in self._slots:
                    if sl.owner == client_id and sl is not slot:
                        sl.owner = None
            slot.owner = client_id
        self._refresh_snapshot()

    def take_kite(self, kite_index: int, client_id: int) -> None:
        """Browser ``client_id`` takes kite ``kite_index`` if nobody flies it (PermissionError)."""
        with self._lock:
            slot = self._slot(kite_index)
            if slot.owner not in (None, client_id):
                raise PermissionError(
                    Message(
                        "world.taken",
                        "kite {index} is flown by {who}",
                        index=kite_index,
                        who=flyer(slot.owner),
                    )
                )
            self.set_owner(kite_index, client_id)

    def release(self, client_id: int) -> None:
        """Free every kite browser ``client_id`` flies (it has gone)."""
        with self._lock:
            for sl in self._slots:
                if sl.owner == client_id:
                    sl.owner = None
        self._refresh_snapshot()

    def register_source(self, source: InputSource, kite_index: int) -> None:
        """Bind ``source`` to kite ``kite_index``: from the next block it steers that kite and
        receives its per-step feedback. A source steers one kite; a kite has one source
        (ValueError if either is already bound)."""
        for name in ("hand_target", "reel_rate", "on_feedback"):
            if not callable(getattr(source, name, None)):
                raise TypeError(f"an input source needs a {name}() method")
        with self._lock:
            slot = self._slot(kite_index)
            if any(sl.source is source for sl in self._slots):
                raise ValueError("this source already steers a kite; unregister it first")
            if slot.source is not None:
                raise ValueError(
                    f"kite {kite_index} is already steered by its {source_name(slot.source)}"
                )
            slot.source = source

    def steered_kite(self, source: InputSource) -> int | None:
        """The index of the kite ``source`` steers now, or None (never bound, unbound, or its
        kite was removed)."""
        with self._lock:
            return next((i for i, sl in enumerate(self._slots) if sl.source is source), None)

    def unregister_source(self, source: InputSource) -> None:
        """Unbind ``source``; its kite goes back to its hand marker (left where the hand is)."""
        with self._lock:
            for i, sl in enumerate(self._slots):
                if sl.source is source:
                    sl.marker.set(self.inputs.hand[i].copy())
                    sl.source = None
