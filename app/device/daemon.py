"""``takoage device``: the local haptic-device daemon.

One process per device. Its servo loop (1 kHz) does, every tick: take every datagram waiting from
the server (newest command wins), read the device, compute the force (:mod:`app.device.servo`),
write it, and every ``1/state_hz`` s tell the server the device's state. Until it is paired it
says ``hello`` every 0.5 s. The loop is the daemon's own for the sim and gamepad backends, and
OpenHaptics' scheduler for the omni.

On Ctrl-C, SIGTERM or the end of ``--seconds`` the loop ramps the force to zero (at most
``ramp_down_s``), writes zero, says ``bye`` and closes the device: no exit path leaves a force.

Timing: the daemon's own loop (sim, gamepad) asks the OS for real-time scheduling (SCHED_FIFO
at :data:`REALTIME_PRIORITY`, Linux) and sleeps to each tick. Where that is not allowed it says
so once and runs at normal priority, sleeping to just before each tick and spinning to it
(:data:`SPIN_S`).
"""

from __future__ import annotations

import math
import os
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from app.device import protocol, servo
from app.device.backends import Backend, DeviceInfo, Sample
from app.device.link import Impairment, Link

HELLO_EVERY = 0.5
"""s between hellos until the server answers."""

TRACE_SECONDS = 600.0
"""s of 1 kHz ticks a trace keeps (the latest)."""


class Trace:
    """Every tick's record, for tests and ``--trace``: t (n,) s, force (n, 3) N applied, spring
    (n, 3) N the unlimited βF·F_spring, pos (n, 3) mm, flags (n,), cmd (n,) the seq of the
    command in force (−1 none). A ring of ``capacity`` ticks."""

    FIELDS = ("t", "force", "spring", "pos", "flags", "cmd")

    def __init__(self, capacity: int) -> None:
        self.capacity = int(capacity)
        self.n = 0
        self.t = np.zeros(self.capacity)
        self.force = np.zeros((self.capacity, 3))
        self.spring = np.zeros((self.capacity, 3))
        self.pos = np.zeros((self.capacity, 3))
        self.flags = np.zeros(self.capacity, dtype=np.int64)
        self.cmd = np.zeros(self.capacity, dtype=np.int64)

    def add(self, t: float, out: servo.Output, pos: np.ndarray, cmd: int) -> None:
        i = self.n % self.capacity
        self.t[i] = t
        self.force[i] = out.force
        self.spring[i] = out.spring
        self.pos[i] = pos
        self.flags[i] = out.flags
        self.cmd[i] = cmd
        self.n += 1

    def arrays(self) -> dict[str, np.ndarray]:
        """The kept rows, oldest first."""
        k = min(self.n, self.capacity)
        order = np.arange(self.n - k, self.n) % self.capacity
        return {name: getattr(self, name)[order].copy() for name in self.FIELDS}


def _percentiles(values: list[float] | np.ndarray) -> tuple[float, float]:
    if len(values) == 0:
        return math.nan, math.nan
    p50, p99 = np.percentile(np.asarray(values), [50, 99])
    return float(p50), float(p99)


class Daemon:
    """A device's daemon. backend: an opened-on-start Backend. server: (host, port) of the
    server's device endpoint. kite: the kite index to ask for (−1 any free). code: the pairing
    code. config: the servo's safety settings. impairment: packet faults for tests.
    state_hz: how often to send ``state`` (≥ 250; the server's welcome may ask for more).
    clock: s, monotonic. log: called with a line for the user. trace: keep a Trace."""

    def __init__(
        self,
        backend: Backend,
        server: tuple[str, int] = ("127.0.0.1", protocol.DEFAULT_PORT),
        kite: int = -1,
        code: str = "",
        config: servo.Config | None = None,
        impairment: Impairment | None = None,
        state_hz: float = 500.0,
        clock: Callable[[], float] = time.monotonic,
        log: Callable[[str], None] | None = None,
        trace: bool = False,
    ) -> None:
        if not 250.0 <= state_hz <= 1000.0:
            raise ValueError(f"state rate must be within 250..1000 Hz, got {state_hz}")
        self.backend = backend
        self.server = server
        self.kite = int(kite)
        self.code = str(code)
        self.config = config or servo.Config()
        self.impairment = impairment
        self.state_every = 1.0 / state_hz
        self.clock = clock
        self.log = log or (lambda line: None)
        self.info: DeviceInfo | None = None
        self.servo: servo.Servo | None = None
        self.link: Link | None = None
        self.session = 0
        self.paired_kite: int | None = None
        self.seq = 0
        self.trace = Trace(int(TRACE_SECONDS * 1000)) if trace else None
        self.dropped = protocol.Counters()
        self.ticks = 0
        self.cmds = 0
        self.states = 0
        self.told: set[str] = set()
        self.rtt: list[float] = []  # s, state → the command answering it
        self.periods: list[float] = []  # s between ticks
        self._last_tick: float | None = None
        self._next_state = 0.0
        self._next_hello = 0.0
        self._sample = Sample(servo.Reading(np.zeros(3), np.zeros(3)))
        self._stop = threading.Event()
        self._closed = False

    # ------------------------------------------------------------------ lifecycle

    def open(self) -> DeviceInfo:
        """Open the device and the link (DeviceUnavailable / OSError with instructions)."""
        self.info = self.backend.open()
        self.servo = servo.Servo(self.info.limits, self.config)
        self.link = Link(self.server, self.impairment)
        return self.info

    def stop(self) -> None:
        """Ask the loop to ramp down and end (thread-safe, signal-safe)."""
        self._stop.set()

    @property
    def stopping(self) -> bool:
        return self._stop.is_set()

    def _say(self, key: str, line: str) -> None:
        if key not in self.told:
            self.told.add(key)
            self.log(line)

    # ------------------------------------------------------------------ one tick

    def _handle(self, data: bytes, now: float) -> None:
        sv = self.servo
        assert sv is not None
        try:
            m = protocol.decode(data)
        except protocol.Refused as e:
            self.dropped.add(e.reason, str(e))
            return
        if isinstance(m, protocol.Welcome):
            if m.session != self.session:
                self.session, self.paired_kite = m.session, m.kite
                sv.new_session()
                self.state_every = min(self.state_every, 1.0 / max(m.state_hz, 250.0))
                self.told.discard("refused")
                self.log(f"paired with kite {m.kite} (session {m.session}). {m.message}".strip())
        elif isinstance(m, protocol.Cmd):
            if m.session != self.session or self.session == 0:
                self.dropped.add("session", f"cmd of session {m.session}")
                return
            if sv.accept(m, now):
                self.cmds += 1
                if m.echo_t > 0:
                    self.rtt.append(now - m.echo_t)
        elif isinstance(m, protocol.Refuse):
            self._unpair(f"the server refused: {m.reason}")
        elif isinstance(m, protocol.Bye):
            if m.session in (0, self.session):
                self._unpair(f"the server left: {m.reason}")
        else:
            self.dropped.add("malformed", f"unexpected {type(m).__name__} from the server")

    def _unpair(self, why: str) -> None:
        assert self.servo is not None
        self.servo.server_gone(why)
        if self.session:
            self.log(f"unpaired: {why}")
            self._next_hello = 0.0  # just lost: say hello at once
        else:
            # Already unpaired (a refused or unanswered hello): keep the HELLO_EVERY schedule.
            # Saying hello at once here would answer each "port unreachable" with another hello,
            # one every tick while no server listens.
            self._say("refused", why)
        self.session, self.paired_kite = 0, None

    def _send(self, m: protocol.Message, now: float) -> None:
        assert self.link is not None
        try:
            self.link.send(protocol.encode(m), now)
        except ConnectionRefusedError:
            self._unpair("the server is not answering (its port is closed)")

    def _hello(self, now: float) -> None:
        info = self.info
        assert info is not None
        lim = info.limits
        self._send(
            protocol.Hello(
                v=protocol.VERSION,
                seq=self._next_seq(),
                t=now,
                backend=info.backend,
                model=info.model[:64],
                max_force=lim.max_force,
                continuous_force=lim.continuous_force,
                max_stiffness=lim.max_stiffness,
                max_damping=lim.max_damping,
                workspace_min=lim.workspace_min,
                workspace_max=lim.workspace_max,
                servo_hz=info.servo_hz,
                kite=self.kite,
                code=self.code,
            ),
            now,
        )

    def _next_seq(self) -> int:
        self.seq += 1
        return self.seq

    def servo_rate(self) -> float:
        """Hz, the loop's rate over its last second of ticks."""
        recent = self.periods[-1000:]
        return 1.0 / float(np.mean(recent)) if recent else 0.0

    def tick(self, now: float | None = None) -> servo.Output:
        """One servo tick at ``now`` s (the clock's now by default): what every loop calls."""
        now = self.clock() if now is None else now
        sv, link, backend = self.servo, self.link, self.backend
        assert sv is not None and link is not None
        if self._last_tick is not None:
            self.periods.append(now - self._last_tick)
            if len(self.periods) > 200_000:
                del self.periods[:100_000]
        self._last_tick = now
        try:
            for data in link.receive(now):
                self._handle(data, now)
        except ConnectionRefusedError:
            self._unpair("the server is not answering (its port is closed)")
        try:
            sample = backend.read(now)
            self._sample = sample
        except Exception as e:  # a failing device reads as a device error: no force
            sample = Sample(
                servo.Reading(self._sample.reading.pos, np.zeros(3), error=f"read failed: {e}")
            )
        if self.stopping:
            sv.stop()
        out = sv.tick(now, sample.reading)
        try:
            backend.write(out.force, now)
        except Exception as e:
            self._say("write", f"the device refused a force ({e}); stopping the force")
            sv.server_gone("device write failed")
        if self.trace is not None:
            self.trace.add(now, out, np.asarray(sample.reading.pos, dtype=float), sv.cmd_seq)
        self.ticks += 1
        if self.session == 0:
            if now >= self._next_hello and not self.stopping:
                self._next_hello = now + HELLO_EVERY
                self._hello(now)
        elif now >= self._next_state:
            self._next_state = max(self._next_state + self.state_every, now)
            r = sample.reading
            self._send(
                protocol.State(
                    v=protocol.VERSION,
                    session=self.session,
                    seq=self._next_seq(),
                    t=now,
                    pos=protocol.vec(r.pos),
                    vel=protocol.vec(r.vel),
                    buttons=int(sample.buttons),
                    reel=float(min(max(sample.reel, -1.0), 1.0)),
                    force=protocol.vec(out.force),
                    flags=int(out.flags),
                    error=r.error[:64],
                    echo_t=sv.cmd.t if sv.cmd is not None else 0.0,
                    servo_hz=self.servo_rate(),
                ),
                now,
            )
            self.states += 1
        return out

    # ------------------------------------------------------------------ the loop

    def run(self, seconds: float | None = None) -> None:
        """Open (if not yet), run the servo loop until :meth:`stop` or ``seconds``, then ramp
        down and close. The omni backend's own scheduler drives the ticks when it has one."""
        if self.info is None:
            self.open()
        assert self.info is not None
        end = math.inf if seconds is None else self.clock() + float(seconds)
        try:
            runner = getattr(self.backend, "run", None)
            if callable(runner):
                watcher = threading.Thread(
                    target=self._watch_end, args=(end,), name="takoage-device-end", daemon=True
                )
                watcher.start()
                runner(self.tick, self._stop)
            else:
                self._loop(end)
        finally:
            self.close()

    def _watch_end(self, end: float) -> None:
        while not self._stop.wait(0.05):
            if self.clock() >= end:
                self._stop.set()

    def _loop(self, end: float) -> None:
        assert self.info is not None
        period = 1.0 / self.info.servo_hz
        priority = _Priority(REALTIME_PRIORITY)
        if not priority.raised and REALTIME_PRIORITY > 0:
            self._say(
                "priority",
                f"the servo loop runs at normal priority ({priority.why}): on a busy computer "
                "its ticks may come late (docs/haptics.md, Timing)",
            )
        spin = SPIN_RT_S if priority.raised else SPIN_S
        try:
            nxt = self.clock()
            while True:
                now = self.clock()
                if now >= end:
                    self._stop.set()
                if self._stop.is_set():
                    break
                self.tick(now)
                nxt += period
                late = self.clock() - nxt
                if late > 10 * period:  # a stall (a suspended process): start the schedule again
                    if priority.raised:
                        # At real-time priority a loop this far behind cannot keep up (its ticks
                        # take longer than a period): it would hold its core and never sleep.
                        priority.restore()
                        spin = SPIN_S
                        self._say(
                            "priority-dropped",
                            "the servo loop fell behind at real-time priority; it runs at normal "
                            "priority from now on",
                        )
                    nxt = self.clock()
                    continue
                _sleep_until(nxt, self.clock, spin)
        finally:
            priority.restore()

    def close(self) -> None:
        """Ramp the force to zero, write zero, say bye, close the device and the link. Safe to
        call twice."""
        if self._closed:
            return
        self._closed = True
        sv = self.servo
        if sv is not None:
            sv.stop()
            end = self.clock() + self.config.ramp_down_s + 0.005
            while self.clock() < end:  # the ramp, at the servo rate
                now = self.clock()
                try:
                    self.backend.write(sv.tick(now, self._sample.reading).force, now)
                except Exception:
                    break
                _sleep_until(now + 1e-3, self.clock)
        try:
            self.backend.write(np.zeros(3), self.clock())
        except Exception:
            pass
        if self.link is not None:
            if self.session:
                try:
                    self.link._send(
                        protocol.encode(
                            protocol.Bye(
                                v=protocol.VERSION,
                                session=self.session,
                                seq=self._next_seq(),
                                t=self.clock(),
                                reason="the daemon stopped",
                            )
                        )
                    )
                except OSError:
                    pass
            self.link.close()
        try:
            self.backend.close()
        except Exception:
            pass

    # ------------------------------------------------------------------ figures

    def stats(self) -> dict[str, Any]:
        """The daemon's figures: ticks, rates (Hz), tick jitter and round trip p50/p99 (ms),
        commands accepted, states sent, packets dropped by reason."""
        periods = np.asarray(self.periods[1:])
        period = 1.0 / (self.info.servo_hz if self.info else 1000.0)
        jit = np.abs(periods - period) * 1000.0 if len(periods) else np.zeros(0)
        j50, j99 = _percentiles(jit)
        r50, r99 = _percentiles(np.asarray(self.rtt) * 1000.0)
        sv = self.servo
        dropped = dict(self.dropped.counts)
        if sv is not None:
            for k, v in sv.dropped.counts.items():
                dropped[k] = dropped.get(k, 0) + v
        return {
            "backend": self.info.backend if self.info else self.backend.name,
            "ticks": self.ticks,
            "servo_hz": (1.0 / float(periods.mean())) if len(periods) else 0.0,
            "jitter_ms_p50": j50,
            "jitter_ms_p99": j99,
            "rtt_ms_p50": r50,
            "rtt_ms_p99": r99,
            "cmds": self.cmds,
            "states": self.states,
            "dropped": dropped,
            "kite": self.paired_kite,
        }


SPIN_S = 3e-4
"""s before a deadline the loop stops sleeping and spins, at normal priority (the OS's sleep
overshoots ~0.1 ms)."""

SPIN_RT_S = 0.0
"""s of spin at real-time priority: none. A SCHED_FIFO thread's sleep overshoots little (timer
slack does not apply to it: p50 0.04 ms, p99 0.25 ms on the machine below), and a spinning
real-time thread takes its core from the server on the same computer. Five alternated 5 s
flights on a loaded 2-core machine (bench/haptics_bench.py's set-up): p99 jitter 0.06–0.24 ms
with no spin, 0.005–0.05 ms with 0.3 ms of it (one flight 1.4 ms); the daemon 17–22 % of a core
against 44–46 %; the round trip's p99 4–7 ms against 5–10 ms."""

REALTIME_PRIORITY = 10
"""The SCHED_FIFO priority (1..99) the daemon's own servo loop (sim, gamepad) asks for; 0 asks
for none. A knob for timing, not physics: in three runs of bench/haptics_bench.py on a loaded
2-core machine the p99 tick jitter was 3.2–4.4 ms at normal priority and 0.06–0.78 ms at
SCHED_FIFO (docs/haptics.md, Timing). Low among real-time priorities: above every ordinary
process, below the kernel's interrupt threads. The loop sleeps most of each period, so it leaves
its core to others between ticks; if it falls 10 periods behind it goes back to normal priority
rather than hold the core. The omni's ticks come from OpenHaptics' servo thread, which this does
not touch."""


class _Priority:
    """The calling thread's scheduling, raised to SCHED_FIFO at ``priority`` where the OS allows
    it (Linux, with CAP_SYS_NICE or an rtprio limit); ``restore`` puts the old one back.
    raised: whether it is raised now. why: words for why it was not ("" when it was)."""

    def __init__(self, priority: int) -> None:
        self.raised = False
        self.why = ""
        self._old: tuple[int, Any] | None = None
        if priority <= 0:
            self.why = "real-time priority not asked for"
            return
        if not hasattr(os, "sched_setscheduler"):
            self.why = "this system has no SCHED_FIFO"
            return
        try:
            old = (os.sched_getscheduler(0), os.sched_getparam(0))
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        except (OSError, ValueError) as e:  # EPERM: no rtprio limit or CAP_SYS_NICE
            self.why = f"SCHED_FIFO refused: {getattr(e, 'strerror', None) or e}"
            return
        self._old, self.raised = old, True

    def restore(self) -> None:
        if not self.raised or self._old is None:
            return
        self.raised = False
        try:
            os.sched_setscheduler(0, self._old[0], self._old[1])
        except OSError:  # lowering one's own priority is always allowed; nothing to do if not
            pass


def _sleep_until(deadline: float, clock: Callable[[], float], spin: float = SPIN_S) -> None:
    left = deadline - clock()
    if left > spin:
        time.sleep(left - spin)
    while clock() < deadline:
        pass
