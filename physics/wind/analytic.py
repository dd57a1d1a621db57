"""Analytic winds: uniform or log-law mean flow over open flat ground, with an optional pulse."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from physics.wind import field as wind  # the package's core (protocol, WindField, samplers)


def _check(speed: float, direction_deg: float) -> None:
    if not math.isfinite(speed) or speed < 0:
        raise ValueError(f"wind speed must be finite and >= 0 m/s, got {speed}")
    if not math.isfinite(direction_deg):
        raise ValueError(f"wind direction must be finite, got {direction_deg}")


@dataclass
class AnalyticWind(wind.Steady):
    """Uniform or log-law wind, optionally with a timed uniform pulse (a side gust, say).

    speed: m/s at ``z_ref`` (for the log law) or everywhere (uniform).
    direction_deg: degrees from +X toward +Y, the direction the wind blows toward.
    profile: ``"uniform"`` or ``"log"``.
    z_ref: m, reference height of ``speed`` for the log law.
    z0: m, aerodynamic roughness length (short grass ≈ 0.03 m).

    A :class:`physics.wind.Wind`: steady (:class:`physics.wind.field.Steady`: ``sample`` reads
    :meth:`field`, ``advance`` and ``notices`` do nothing), no terrain of its own (``terrain()``
    is None, ``heading_deg`` 0.0), and :meth:`retune` changes speed and direction in place.
    """

    speed: float = 5.0
    direction_deg: float = 0.0
    profile: str = "uniform"
    z_ref: float = 10.0
    z0: float = 0.03

    def __post_init__(self) -> None:
        _check(self.speed, self.direction_deg)
        if self.profile not in ("uniform", "log"):
            raise ValueError(f"wind profile must be 'uniform' or 'log', got {self.profile!r}")
        if not (self.z0 > 0 and self.z_ref > self.z0):
            raise ValueError(
                f"log law needs 0 < z0 < z_ref, got z0={self.z0} m, z_ref={self.z_ref} m"
            )
        self._pulse = wind.NO_PULSE.copy()
        self._field: tuple[tuple, wind.WindField] | None = None

    def set_pulse(self, velocity: np.ndarray, t_start: float, t_end: float) -> None:
        """Add a uniform ``velocity`` (3,) m/s for ``t_start <= t < t_end`` (s)."""
        self._pulse = np.array([*np.asarray(velocity, float), t_start, t_end])
        self._field = None

    def field(self) -> wind.WindField:
        """PROFILE_UNIFORM or PROFILE_LOG field, made again only when a field of this wind has
        changed since the last call (a step() per frame would spend ~5 µs a call making it)."""
        key = (self.speed, self.direction_deg, self.profile, self.z_ref, self.z0)
        if self._field is not None and self._field[0] == key:
            return self._field[1]
        prof = wind.PROFILE_UNIFORM if self.profile == "uniform" else wind.PROFILE_LOG
        made = wind.make_field(
            prof, self.speed, self.direction_deg, self.z_ref, self.z0, pulse=self._pulse
        )
        self._field = (key, made)
        return made

    def terrain(self) -> None:
        """Open flat ground: no heightfield."""
        return None

    @property
    def heading_deg(self) -> float:
        """0.0: there is no terrain of this wind's own to turn (see :class:`Wind`)."""
        return 0.0

    @property
    def mean_speed(self) -> float:
        """``speed``, m/s."""
        return self.speed

    def retune(self, speed: float, direction_deg: float) -> bool:
        """Set ``speed`` (m/s) and ``direction_deg`` (deg) in place; always True.

        Raises ValueError (and changes nothing) for a negative or non-finite value.
        """
        _check(speed, direction_deg)
        self.speed = float(speed)
        self.direction_deg = float(direction_deg)
        return True
