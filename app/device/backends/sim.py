"""The ``sim`` backend: a virtual haptic device with a virtual hand holding it.

The stylus point is a mass on a spring-damper (the hand's grip) whose other end follows a
scripted trajectory, so the rendered force moves it as it would move a real, compliant hand:
m·a = k_grip·(x_script − x) − c_grip·v + F. It enforces a Touch's limits: the position stays in
the workspace box (a wall stops it there), a force above the peak is not rendered (cut to it and
counted in ``over_force``), and it measures the stiffness it is asked to render (the largest
dF/dx between ticks, ``stiffest``; a real device buzzes above its limit).

Scripts (device frame, mm; +x right, +y up, +z toward the user): "hold" stays at the centre,
"sweep" moves left and right (±50 mm, 8 s), "circle" (30 mm, 6 s), "tug" pulls 40 mm toward the
user over 0.2 s and back every 4 s (as a flyer tugs a line), "reel" holds still and lets line out
for 2 s every 6 s (REEL_OUT), "recentre" presses RECENTRE at 0.5 s. Or pass a function of the
time since ``open`` (s) returning (3,) mm, and ``buttons`` a function returning button bits.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from app.device import protocol, servo
from app.device.backends import DeviceInfo, Sample

Script = Callable[[float], np.ndarray]


def _hold(t: float) -> np.ndarray:
    return np.zeros(3)


def _sweep(t: float) -> np.ndarray:
    return np.array([50.0 * math.sin(2 * math.pi * t / 8.0), 0.0, 0.0])


def _circle(t: float) -> np.ndarray:
    a = 2 * math.pi * t / 6.0
    return np.array([30.0 * math.cos(a) - 30.0, 30.0 * math.sin(a), 0.0])


TUG_PERIOD = 4.0  # s between tugs of the "tug" script
TUG_MM = 40.0  # mm toward the user
TUG_S = 0.2  # s out and back


def _tug(t: float) -> np.ndarray:
    age = t % TUG_PERIOD - (TUG_PERIOD - TUG_S)  # the tug comes at the end of each period
    z = TUG_MM * math.sin(math.pi * age / TUG_S) if 0.0 <= age <= TUG_S else 0.0
    return np.array([0.0, 0.0, z])


SCRIPTS: dict[str, Script] = {
    "hold": _hold,
    "sweep": _sweep,
    "circle": _circle,
    "tug": _tug,
    "reel": _hold,
    "recentre": _hold,
}


def _no_buttons(t: float) -> int:
    return 0


BUTTON_SCRIPTS: dict[str, Callable[[float], int]] = {
    "reel": lambda t: protocol.REEL_OUT if (t % 6.0) < 2.0 else 0,
    "recentre": lambda t: protocol.RECENTRE if 0.5 <= t < 0.6 else 0,
}


class SimDevice:
    """A simulated Touch. script: a SCRIPTS name or a function (s → (3,) mm). buttons: a
    function (s → bits), default from the script. mass: kg at the stylus (hand and arm).
    grip: N/m, the hand's spring to the script. grip_damping: N·s/m (default: critical).
    limits: the device's (a Touch's by default). parked: a function (s → bool), the inkwell.
    error: a function (s → str), a device error to report ("" none)."""

    name = "sim"

    def __init__(
        self,
        script: str | Script = "hold",
        buttons: Callable[[float], int] | None = None,
        mass: float = 0.15,
        grip: float = 300.0,
        grip_damping: float | None = None,
        limits: servo.Limits | None = None,
        parked: Callable[[float], bool] | None = None,
        error: Callable[[float], str] | None = None,
    ) -> None:
        if isinstance(script, str):
            if script not in SCRIPTS:
                raise ValueError(
                    f"unknown sim script {script!r}; choose one of {', '.join(SCRIPTS)}"
                )
            buttons = buttons or BUTTON_SCRIPTS.get(script)
            script = SCRIPTS[script]
        if not (mass > 0 and grip > 0):
            raise ValueError(f"the sim hand needs a positive mass and grip, got {mass}, {grip}")
        self.script = script
        self.buttons = buttons or _no_buttons
        self.mass = float(mass)
        self.grip = float(grip)
        self.grip_damping = (
            2.0 * math.sqrt(grip * mass) if grip_damping is None else float(grip_damping)
        )
        self.limits = limits or servo.Limits()
        self.parked = parked
        self.error = error
        self.x = np.zeros(3)  # m, device frame
        self.v = np.zeros(3)  # m/s
        self.applied = np.zeros(3)  # N, what the device renders now
        self.over_force = 0  # ticks asked for more than the peak force
        self.stiffest = 0.0  # N/mm, the largest force slope asked for between ticks
        self.largest = 0.0  # N, the largest force asked for
        self._t0: float | None = None
        self._t = 0.0  # s since open, the state's time
        self._last_x = np.zeros(3)
        self._last_f = np.zeros(3)

    def open(self) -> DeviceInfo:
        return DeviceInfo("sim", "takoage simulated Touch", self.limits, 1000.0)

    def _advance(self, t: float) -> None:
        lo = np.asarray(self.limits.workspace_min) / 1000.0
        hi = np.asarray(self.limits.workspace_max) / 1000.0
        while self._t < t - 1e-12:
            h = min(1e-3, t - self._t)
            target = np.asarray(self.script(self._t), dtype=float) / 1000.0
            f = self.grip * (target - self.x) - self.grip_damping * self.v + self.applied
            self.v = self.v + h * f / self.mass
            self.x = self.x + h * self.v
            out = (self.x < lo) | (self.x > hi)
            if np.any(out):  # the workspace's wall: stop there
                self.x = np.clip(self.x, lo, hi)
                self.v[out] = 0.0
            self._t += h

    def read(self, now: float) -> Sample:
        if self._t0 is None:
            self._t0 = now
        t = now - self._t0
        self._advance(t)
        parked = bool(self.parked(t)) if self.parked else False
        error = str(self.error(t)) if self.error else ""
        reading = servo.Reading(self.x * 1000.0, self.v * 1000.0, parked, True, error)
        return Sample(reading, int(self.buttons(t)), 0.0)

    def write(self, force: np.ndarray, now: float) -> None:
        f = np.asarray(force, dtype=float)
        mag = float(np.linalg.norm(f))
        self.largest = max(self.largest, mag)
        if mag > self.limits.max_force * (1 + 1e-9):
            self.over_force += 1
            f = f * (self.limits.max_force / mag)
        dx = float(np.linalg.norm(self.x - self._last_x)) * 1000.0
        if dx > 0.05:  # mm: below that the slope is noise
            self.stiffest = max(self.stiffest, float(np.linalg.norm(f - self._last_f)) / dx)
        self._last_x, self._last_f = self.x.copy(), f.copy()
        self.applied = f

    def close(self) -> None:
        self.applied = np.zeros(3)
