"""A wind held still: one snapshot of another wind's mean flow, scaled to any mean speed.

What it is for: many short flights over the same terrain at different wind speeds (a design's
wind envelope, ``physics.design.evaluate``). A fluid cannot change its speed in place (its grid is
spun up at one speed), and over the paper's terrains its own unsteadiness moves a kite by
thousandths to hundredths of a degree (docs/physics.md) while it triples a flight's cost. The
steady flow of the inviscid, free-slip fluid over a fixed terrain scales with its inflow speed
(the Euler equations' steady solutions are unchanged by u → s·u, p → s²·p, and the log-law inflow
is linear in its reference speed), so one spun-up snapshot, scaled by speed / speed₀, stands for
the steady flow at every speed. Uniform and log-law winds scale exactly.

Not kept: the source's gust series (put a :class:`physics.wind.gusts.GustyWind` on top instead)
and its pulse (set one with :meth:`FrozenWind.set_pulse`). The numerical diffusion of the fluid's
advection depends on U·dt/h, so a scaled snapshot differs slightly from a fluid spun up at the
new speed; that difference is a numerical one, not physics.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from physics.wind import field as wind  # the package's core (protocol, WindField, samplers)

if TYPE_CHECKING:
    from physics import terrain as terrain_mod


class FrozenWind(wind.Steady):
    """The mean flow of ``source`` as it is now, scaled to :attr:`speed` (m/s).

    source: any :class:`physics.wind.Wind` with a mean speed > 0 m/s; its field, terrain,
        heading and direction are copied (its gusts and pulse are not).
    A :class:`physics.wind.Wind`, steady (:class:`physics.wind.field.Steady`: ``advance`` does
    nothing); :meth:`retune` changes the speed (the direction is the snapshot's: another one
    returns False).
    """

    def __init__(self, source: wind.Wind) -> None:
        speed = float(source.mean_speed)
        if not (math.isfinite(speed) and speed > 0):
            raise ValueError(f"a frozen wind needs a source with a mean speed > 0 m/s, got {speed}")
        f = source.field()
        # The newer snapshot of a time-blended grid, held: t0 = t1 samples grid0 only.
        snap = np.ascontiguousarray(f.grid1, dtype=float).copy()
        meta = f.grid_meta.copy()
        meta[wind.G_T0] = meta[wind.G_T1] = 0.0
        self._source_speed = speed
        self._profile = int(f.profile)
        self._snapshot = snap
        self._meta = meta
        self._base = f.base.copy()
        self._terrain = source.terrain()
        self._heading_deg = float(source.heading_deg)
        self._direction_deg = float(source.direction_deg)
        self._pulse = wind.NO_PULSE.copy()
        self.speed = speed
        self._scaled = snap

    @property
    def scale(self) -> float:
        """speed / the source's speed: the factor on every velocity of the snapshot."""
        return self.speed / self._source_speed

    def set_pulse(self, velocity: np.ndarray, t_start: float, t_end: float) -> None:
        """Add a uniform ``velocity`` (3,) m/s for ``t_start <= t < t_end`` (s)."""
        self._pulse = np.array([*np.asarray(velocity, float), t_start, t_end])

    def field(self) -> wind.WindField:
        """The snapshot scaled to :attr:`speed`, with this wind's pulse (a new value each call)."""
        b = self._base
        return wind.make_field(
            self._profile,
            self.speed,
            self._direction_deg,
            float(b[wind.B_ZREF]),
            float(b[wind.B_Z0]),
            float(b[wind.B_GROUND]),
            grid0=self._scaled,
            grid1=self._scaled,
            grid_meta=self._meta,
            pulse=self._pulse,
        )

    def terrain(self) -> terrain_mod.Heightfield | None:
        """The source's ground."""
        return self._terrain

    @property
    def heading_deg(self) -> float:
        """The source's terrain heading, deg."""
        return self._heading_deg

    @property
    def mean_speed(self) -> float:
        """:attr:`speed`, m/s (at the source's reference height)."""
        return self.speed

    @property
    def direction_deg(self) -> float:
        """The source's direction, deg from +X toward +Y."""
        return self._direction_deg

    def retune(self, speed: float, direction_deg: float) -> bool:
        """Scale the snapshot to ``speed`` m/s (>= 0); True. A direction other than the
        snapshot's returns False and changes nothing (the terrain is laid out along it)."""
        if not (math.isfinite(speed) and speed >= 0):
            raise ValueError(f"wind speed must be finite and >= 0 m/s, got {speed}")
        if abs(direction_deg - self._direction_deg) > 1e-12:
            return False
        self.speed = float(speed)
        self._scaled = self._snapshot * self.scale if self.scale != 1.0 else self._snapshot
        return True
