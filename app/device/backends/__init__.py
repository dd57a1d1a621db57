"""Device backends: what turns a physical (or simulated) device into readings and forces.

A backend is any object with the :class:`Backend` methods. The daemon calls ``open`` once, then
``read`` and ``write`` every servo tick (1 kHz) from one thread, and ``close`` at the end, after
it has ramped the force to zero. A backend whose device has its own servo scheduler (OpenHaptics)
also has ``run(tick, stop)``: it calls ``tick(now)`` from that scheduler until ``stop`` is set.

``make(name, **options)`` builds one by name: "sim", "omni" or "gamepad". A backend imports its
library lazily, in ``open``, and raises :class:`DeviceUnavailable` with instructions when the
library or the device is missing — never an ImportError or OSError at import time.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from app.device import servo

NAMES = ("sim", "omni", "gamepad")


class DeviceUnavailable(RuntimeError):
    """The backend's library or device is missing or failed: the message says what to do."""


@dataclass(frozen=True)
class DeviceInfo:
    """What ``open`` reports. backend: its name. model: the device's own name. limits: its
    force, stiffness and workspace limits (mm, N). servo_hz: the rate its force loop runs at."""

    backend: str
    model: str
    limits: servo.Limits
    servo_hz: float = 1000.0


@dataclass
class Sample:
    """One tick's input. reading: position, velocity, parked, dead-man, error (servo.Reading).
    buttons: protocol button bits (REEL_IN | REEL_OUT | TUG | RECENTRE). reel: analogue reel
    command in [−1, 1] (> 0 lets out), 0 without one."""

    reading: servo.Reading
    buttons: int = 0
    reel: float = 0.0


@runtime_checkable
class Backend(Protocol):
    """A device. ``name`` is its backend name."""

    name: str

    def open(self) -> DeviceInfo: ...

    def read(self, now: float) -> Sample: ...

    def write(self, force: np.ndarray, now: float) -> None: ...

    def close(self) -> None: ...


def make(name: str, **options: Any) -> Backend:
    """The backend called ``name`` (one of NAMES) with its ``options``; ValueError for another."""
    if name == "sim":
        from app.device.backends.sim import SimDevice

        return SimDevice(**options)
    if name == "omni":
        from app.device.backends.omni import OmniDevice

        return OmniDevice(**options)
    if name == "gamepad":
        from app.device.backends.gamepad import GamepadDevice

        return GamepadDevice(**options)
    raise ValueError(f"unknown device backend {name!r}; choose one of {', '.join(NAMES)}")
