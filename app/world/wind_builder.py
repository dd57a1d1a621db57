"""The wind and the ground the sky flies in, and building a new wind off the physics thread.

A wind model that takes a while to build (a fluid spin-up, seconds) is built in its own thread,
``takoage-wind-build``, and handed over through the pending queue; the sky flies in the wind it
had meanwhile, over that wind's ground: while a fluid for a new direction builds, the physics
ground (and so the snapshot's, and the drawn one) stays the old fluid's. Analytic winds are built
or retuned at once.
"""

from __future__ import annotations

import dataclasses
import threading
from typing import Any

from app.world.core import WorldCore
from app.world.settings import Settings, gusts_available
from physics import wind


def make_wind(s: Settings) -> wind.Wind:
    """The wind model for settings ``s`` (physics.wind.make; a fluid spin-up may take seconds)."""
    gust = s.gust_intensity if gusts_available() else 0.0
    return wind.make(
        s.wind_model,
        speed=s.wind_speed,
        direction_deg=s.wind_dir_deg,
        terrain=s.terrain,
        grid=s.grid,
        line_length=max(s.line_length, 30.0),
        gust_intensity=gust,
        seed=s.seed,
    )


def heightfield_for(s: Settings) -> Any:
    """The ground for settings ``s`` (physics.terrain.Heightfield), None for flat ground.

    The same heightfield the fluid wind is built over (its domain follows the line length and
    grid), so the drawn ground, the ground contact and the wind agree.
    """
    if s.terrain == "flat":
        return None
    from physics import terrain
    from physics.wind import fluid

    dom = fluid.domain_for_line(max(s.line_length, 30.0), s.grid)
    return terrain.make(s.terrain, dom.extent_xy)


def wind_key(s: Settings) -> Settings:
    """What of ``s`` a wind model is built for (a change elsewhere needs no new wind)."""
    return dataclasses.replace(
        s, kite="", tails=True, beta_f=0.0, speed=1.0, line_length=0.0, dt=0.0
    )


class WindBuilder(WorldCore):
    """The World's wind layer: makes winds, builds them off the thread, gives the physics the
    ground under the current wind."""

    def _make_wind(self, s: Settings) -> wind.Wind:
        # A method, not the function itself: a test may replace it on one World.
        return make_wind(s)

    heightfield_for = staticmethod(heightfield_for)
    _wind_key = staticmethod(wind_key)

    def _ground(self, s: Settings) -> tuple[Any, float]:
        """The heightfield under the current wind (the fluid's own, or built for ``s``) and its
        heading (deg): the field is laid out along the wind direction."""
        hf = self.wind.terrain()
        if hf is not None:
            return hf, self.wind.heading_deg
        try:
            return self.heightfield_for(s), s.wind_dir_deg
        except Exception as e:  # a terrain that cannot be built falls back to flat ground
            self._on_event("error", f"terrain {s.terrain!r} unavailable, flying over flat: {e}")
            return None, 0.0

    def _retarget_ground(self, s: Settings) -> None:
        """Give the physics the ground of the current wind/terrain (the state carries over)."""
        hf, heading = self._ground(s)
        if hf is not self.params.terrain or heading != self.params.terrain_heading_deg:
            with self._lock:
                self.params = dataclasses.replace(
                    self.params, terrain=hf, terrain_heading_deg=heading
                )

    def _build_wind_async(self, s: Settings) -> None:
        """Build a wind model (a fluid spin-up may take seconds) off the physics thread and hand it
        over through the pending queue; analytic winds are built at once."""
        if s.wind_model in ("uniform", "log") and s.gust_intensity == 0.0:
            with self._lock:
                self._wind_want = self._wind_key(s)  # a fluid still being built is not wanted
            self._wind_building = False
            try:
                self.wind = self._make_wind(s)
            except Exception as e:
                self._on_event("error", f"wind model refused: {e}")
            return
        key = self._wind_key(s)
        with self._lock:
            self._wind_want = key
        self._wind_building = True
        self._on_event("info", f"preparing the {s.wind_model} wind…")

        def work() -> None:
            try:
                w = self._make_wind(s)
            except Exception as e:
                with self._lock:
                    if key != self._wind_want:
                        return  # superseded: a later build decides
                    self._settings = dataclasses.replace(
                        self._settings, wind_model="uniform", gust_intensity=0.0
                    )
                self._on_event("error", f"the {s.wind_model} wind is unavailable: {e}")
                self._wind_building = False
                return
            with self._lock:
                if key != self._wind_want:
                    return  # superseded by a later build (two spin-ups of the same field end
                    # within milliseconds: this one must not replace the later one)
                self._pending.wind = w
                self._pending.wind_for = key
            self._wake.set()

        threading.Thread(target=work, name="takoage-wind-build", daemon=True).start()
