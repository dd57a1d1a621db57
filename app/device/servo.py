"""The daemon's force loop: what one 1 kHz tick renders, and every safety limit on it.

Pure and clock-free: the caller passes the time of each tick (s, its monotonic clock) and the
device's reading; the servo hands back the force to apply. The same object runs inside the sim
backend's loop, OpenHaptics' scheduler callback and the gamepad's loop.

The force law (virtual coupling, paper §4.2): the server sends the line's first segment as a
local spring model (:class:`app.device.protocol.Cmd`, device frame, mm and N); each tick renders

    F = βF · f · u,   f = max(0, k·(|a − x| − r) + c·u·(v_ref − v)),   u = (a − x)/|a − x|

at the freshest position x and velocity v — βF·F_spring, with F_spring the string's pull on the
hand, exact at the physics' own hand (x = ref, v = v_ref). Then, in order:

1. stiffness: when βF·k is stiffer than the device renders without buzzing, k is lowered to its
   limit about the reference point ``ref`` (where the physics evaluated the line), so the force
   there is still the physics' and only its slope is softened; βF·c is held to the device's
   damping limit likewise (flag STIFFNESS when this changed the force by more than 0.5 %);
2. cap: |F| ≤ min(the user's cap, the device's peak force) (CLAMPED), and ≤ its continuous
   force once the thermal budget (a peak held for ``thermal_seconds``) is spent (THERMAL);
3. gain: a fault — no valid command within its time-to-live or the server gone (WATCHDOG), a
   device error (DEVICE_ERROR), the stylus parked (PARKED), a released dead-man button (DEADMAN),
   the server asking for none (OFF) — sends the force to zero along a ramp of at most
   ``ramp_down_s``; once every fault clears it ramps back in over ``ramp_in_s`` (≥ 0.5 s, RAMPING);
4. slew: away from a fault, the output moves toward its target by at most ``slew`` N/s (SLEW);
   the cap then bounds the output itself, so a lowered cap cuts the force at once.

With no limit active the force equals βF·F_spring exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from app.device import protocol

LIMIT_TOLERANCE = 0.005
"""A limit's flag is set when it changed the force by more than this fraction."""

RAMP_IN_MIN = 0.5
"""s: the shortest ramp back in after a fault (the issue's rule: never a step)."""


@dataclass(frozen=True)
class Limits:
    """What the device can do (from its ``hello``).

    max_force: N peak (3.3 for a Touch). continuous_force: N held indefinitely (0.88).
    max_stiffness: N/mm, the stiffest rendered spring (0.5). max_damping: N·s/mm, the most
    damping rendered without buzzing (0.002: an estimate for a Touch; the omni backend reads
    HD_NOMINAL_MAX_DAMPING). workspace_min, workspace_max: (3,) mm.
    """

    max_force: float = 3.3
    continuous_force: float = 0.88
    max_stiffness: float = 0.5
    max_damping: float = 0.002
    workspace_min: tuple[float, float, float] = (-80.0, -60.0, -35.0)
    workspace_max: tuple[float, float, float] = (80.0, 60.0, 35.0)

    def __post_init__(self) -> None:
        for name in ("max_force", "continuous_force", "max_stiffness", "max_damping"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"device {name} must be a positive number, got {v}")
        if self.continuous_force > self.max_force:
            raise ValueError(
                f"continuous_force {self.continuous_force} N is above max_force {self.max_force} N"
            )


@dataclass(frozen=True)
class Config:
    """The daemon's own safety settings (the server cannot loosen them).

    ramp_down_s: s, the longest a fault takes to bring the force to zero (from the peak force).
    ramp_in_s: s, how long the force takes to come back after a fault (≥ RAMP_IN_MIN).
    slew_max: N/s, the fastest the force may change, whatever the command says.
    thermal_seconds: s a peak force may be held before the continuous limit applies.
    deadman: whether force needs the dead-man button held.
    """

    ramp_down_s: float = 0.01
    ramp_in_s: float = 0.6
    slew_max: float = 100.0
    thermal_seconds: float = 4.0
    deadman: bool = False

    def __post_init__(self) -> None:
        if not (math.isfinite(self.ramp_down_s) and 0 < self.ramp_down_s <= 0.05):
            raise ValueError(f"ramp_down_s must be within 0..0.05 s, got {self.ramp_down_s}")
        if not (math.isfinite(self.ramp_in_s) and self.ramp_in_s >= RAMP_IN_MIN):
            raise ValueError(f"ramp_in_s must be at least {RAMP_IN_MIN} s, got {self.ramp_in_s}")
        if not (math.isfinite(self.slew_max) and self.slew_max > 0):
            raise ValueError(f"slew_max must be a positive number of N/s, got {self.slew_max}")
        if not (math.isfinite(self.thermal_seconds) and self.thermal_seconds > 0):
            raise ValueError(f"thermal_seconds must be positive, got {self.thermal_seconds}")


@dataclass
class Reading:
    """One tick's device reading: pos (3,) mm and vel (3,) mm/s, device frame; parked: the stylus
    is in its inkwell; deadman: the dead-man button is held; error: the device's error in words
    ("" none)."""

    pos: np.ndarray
    vel: np.ndarray
    parked: bool = False
    deadman: bool = True
    error: str = ""


@dataclass
class Output:
    """What one tick renders: force (3,) N device frame; flags: protocol FLAG bits; spring (3,)
    N the unlimited βF·F_spring this tick (zero without a valid command)."""

    force: np.ndarray
    flags: int
    spring: np.ndarray = field(default_factory=lambda: np.zeros(3))


class Servo:
    """The force loop's state: the newest command, the fault gain, the thermal budget and the
    last output. Not thread-safe: one loop owns it (the daemon's)."""

    def __init__(self, limits: Limits | None = None, config: Config | None = None) -> None:
        self.limits = limits or Limits()
        self.config = config or Config()
        self.cmd: protocol.Cmd | None = None
        self.cmd_at = -math.inf  # s, when the newest valid command arrived
        self.cmd_seq = -1
        self.gain = 0.0  # 0..1, the fault envelope: starts at 0 (ramps in at the first command)
        self.heat = 0.0  # N² s spent of the thermal budget
        self.force = np.zeros(3)
        self.flags = 0
        self.gone = ""  # why the server is gone ("" while it is there)
        self.stopped = False  # for good: Ctrl-C, exit (no command undoes it)
        self._last: float | None = None
        self.dropped = protocol.Counters()

    # ------------------------------------------------------------------ commands

    def accept(self, cmd: protocol.Cmd, now: float) -> bool:
        """Take ``cmd`` (arrived at ``now`` s) if it is newer than the last and not stale: a
        command whose ``echo_t`` (our clock) is more than its ttl ago answers a state that old,
        and one of a lower seq was overtaken. Returns whether it was taken."""
        if cmd.seq <= self.cmd_seq:
            self.dropped.add("stale", f"cmd {cmd.seq} after {self.cmd_seq}")
            return False
        if now - cmd.echo_t > cmd.ttl:
            self.dropped.add("late", f"cmd {cmd.seq} answers a state {now - cmd.echo_t:.3f} s old")
            return False
        self.cmd, self.cmd_at, self.cmd_seq = cmd, now, cmd.seq
        self.gone = ""
        return True

    def server_gone(self, why: str) -> None:
        """The server went away (a refusal, a bye, the port closed): ramp down now."""
        self.gone = why or "server gone"

    def new_session(self) -> None:
        """A new pairing: commands count from scratch (the old session's are void)."""
        self.cmd, self.cmd_seq, self.cmd_at = None, -1, -math.inf

    # ------------------------------------------------------------------ the tick

    def spring(self, cmd: protocol.Cmd, x: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, int]:
        """βF·F_spring at position ``x`` (3,) mm and velocity ``v`` (3,) mm/s under ``cmd``, with
        the stiffness limit applied: force (3,) N, and STIFFNESS if it was."""
        a = np.asarray(cmd.anchor, dtype=float)
        d = a - x
        length = float(np.linalg.norm(d))
        if length < 1e-9 or cmd.beta_f <= 0.0:
            return np.zeros(3), 0
        u = d / length
        k, c = cmd.stiffness, cmd.damping
        relative = float(u @ (np.asarray(cmd.ref_vel, dtype=float) - v))
        exact = k * (length - cmd.rest) + c * relative
        f = exact
        k_top = self.limits.max_stiffness / cmd.beta_f
        c_top = self.limits.max_damping / cmd.beta_f
        if k > k_top or c > c_top:
            # Soften about the reference: the force at ref stays the physics' own.
            ref_len = float(np.linalg.norm(a - np.asarray(cmd.ref, dtype=float)))
            f = k * (ref_len - cmd.rest) + min(k, k_top) * (length - ref_len)
            f += min(c, c_top) * relative
        # A limit is active when it changed the force (by more than LIMIT_TOLERANCE).
        changed = abs(max(f, 0.0) - max(exact, 0.0)) > LIMIT_TOLERANCE * max(abs(exact), 1e-3)
        flags = protocol.STIFFNESS if changed else 0
        return cmd.beta_f * max(f, 0.0) * u, flags

    def faults(self, now: float, reading: Reading) -> int:
        """The FLAG bits of every fault present at ``now``."""
        flags = 0
        cmd = self.cmd
        if self.stopped or self.gone or cmd is None or now - self.cmd_at > cmd.ttl:
            flags |= protocol.WATCHDOG
        elif not cmd.enabled or cmd.beta_f <= 0.0:
            flags |= protocol.OFF
        if reading.error:
            flags |= protocol.DEVICE_ERROR
        if reading.parked:
            flags |= protocol.PARKED
        if self.config.deadman and not reading.deadman:
            flags |= protocol.DEADMAN
        return flags

    def tick(self, now: float, reading: Reading) -> Output:
        """The force to apply at ``now`` s for ``reading`` (finite values; a non-finite reading
        counts as a device error)."""
        lim, cfg = self.limits, self.config
        gap = 0.0 if self._last is None else max(0.0, now - self._last)
        self._last = now
        dt = min(gap, 0.01)  # a stalled loop does not make the ramp-in or slew jump
        x = np.asarray(reading.pos, dtype=float)
        v = np.asarray(reading.vel, dtype=float)
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(v))):
            reading = Reading(np.zeros(3), np.zeros(3), reading.parked, reading.deadman, "bad data")
            x = v = np.zeros(3)
        flags = self.faults(now, reading)
        spring = np.zeros(3)
        if flags:
            self.gain = 0.0
            # Toward zero along a ramp that takes at most ramp_down_s from the peak force: the
            # real elapsed time here (a stalled loop zeroes sooner, never later).
            drop = lim.max_force * gap / cfg.ramp_down_s
            mag = float(np.linalg.norm(self.force))
            keep = max(0.0, mag - drop)
            if self.cmd is not None:  # and never above the newest cap
                keep = min(keep, self.cmd.force_cap, lim.max_force)
            self.force = self.force * (keep / mag) if mag > 0 else np.zeros(3)
            self.heat = max(0.0, self.heat - lim.continuous_force**2 * gap)
            self.flags = flags
            return Output(self.force.copy(), flags, spring)
        cmd = self.cmd
        assert cmd is not None
        spring, flags = self.spring(cmd, x, v)
        target = spring
        cap_user = min(cmd.force_cap, lim.max_force)
        cap = cap_user
        budget = (lim.max_force**2 - lim.continuous_force**2) * cfg.thermal_seconds
        if self.heat >= budget:
            cap = min(cap, lim.continuous_force)
        mag = float(np.linalg.norm(target))
        if mag > cap:
            target = target * (cap / mag)
            flags |= protocol.THERMAL if cap < cap_user else protocol.CLAMPED
        if self.gain < 1.0:
            self.gain = min(1.0, self.gain + dt / cfg.ramp_in_s)
            target = target * self.gain
            flags |= protocol.RAMPING
        step = target - self.force
        most = min(cmd.slew, cfg.slew_max) * dt
        size = float(np.linalg.norm(step))
        if size > most:
            step = step * (most / size)
            flags |= protocol.SLEW
        self.force = self.force + step
        # The cap is a hard bound on what is rendered: a lowered cap cuts at once (a drop in
        # force is safe), the slew only shapes rises and changes of direction.
        mag = float(np.linalg.norm(self.force))
        if mag > cap:
            self.force = self.force * (cap / mag)
            flags |= protocol.CLAMPED
        f2 = float(self.force @ self.force)
        self.heat = min(budget, max(0.0, self.heat + (f2 - lim.continuous_force**2) * gap))
        self.flags = flags
        return Output(self.force.copy(), flags, spring)

    def stop(self) -> None:
        """No more force from here on (Ctrl-C, exit): every later tick ramps to zero, whatever
        commands still arrive."""
        self.stopped = True
