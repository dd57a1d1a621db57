"""The ``omni`` backend: a Phantom Omni / 3D Systems Touch through OpenHaptics (pyOpenHaptics).

pyOpenHaptics (1.0.1) is a thin ctypes wrapper of OpenHaptics' HDAPI (``libHD.so``). It loads the
library by its bare name when imported, so it is imported here only in :meth:`OmniDevice.open`,
and a missing package (ImportError) or library (OSError) becomes :class:`DeviceUnavailable` with
the install steps (:data:`INSTALL`).

Frames. Every device read and force write happens between ``hdBeginFrame`` and ``hdEndFrame``.
:meth:`OmniDevice.run` schedules one asynchronous callback at the scheduler's highest priority;
each servo tick (1 kHz) it opens a frame, calls the daemon's ``tick(now)`` (which calls
:meth:`~OmniDevice.read` and :meth:`~OmniDevice.write` inside that frame), closes the frame and
collects HD errors. Without ``run`` (tests, tools) ``read`` opens a frame and the next ``write``
closes it, so a daemon-driven tick is one frame too. pyOpenHaptics' own ``hd_callback`` decorator
is not used: it answers the first HD error by unscheduling the callback for good (and raises
KeyError inside the C callback for codes missing from its table), which would stop the ticks, and
with them the servo's ramp to zero, at the moment force needs to go away.

Frame. OpenHaptics' positions are mm and its origin is not the centre of the usable workspace, so
positions are reported relative to that centre (:attr:`OmniDevice.centre`): the protocol's device
frame, +x right, +y up, +z toward the user; velocities mm/s, forces N, axes unchanged.

Safety (set in ``open``, before force output is enabled): HD_MAX_FORCE_CLAMPING (the device never
renders above its peak), HD_FORCE_RAMPING (force output comes back gently after it is enabled),
HD_SOFTWARE_FORCE_IMPULSE_LIMIT at :data:`IMPULSE_LIMIT` and HD_SOFTWARE_VELOCITY_LIMIT at
:data:`VELOCITY_LIMIT`; pyOpenHaptics' ``enable_force`` enables only HD_FORCE_OUTPUT.

Calibration: checked in ``open``. A device that needs an update is updated with the best style it
supports (auto, else inkwell: the stylus must sit in its inkwell) and checked again; a device that
still is not calibrated, or needs manual input, is refused with what to do — no force is ever
rendered on a bad calibration (a wrong origin would put the line's anchor in the wrong place).

Errors: every HD error becomes the reading's ``error`` in words (:data:`ERROR_WORDS`), so the
servo ramps the force to zero. Recoverable ones (warm motors, a force impulse, the velocity limit,
frame and call errors) clear once the device has reported none for :data:`RECOVER_S`
(:data:`WARM_RECOVER_S` for warm motors); a communication error, a device fault or an unknown code
stays until the daemon restarts.

Buttons: button 1 held → REEL_IN, button 2 → REEL_OUT, both → TUG (and no reel). The inkwell
switch → ``reading.parked``. ``deadman=True`` always, unless ``OmniDevice(deadman_button=N)``:
then button N must be held for force (run the daemon with ``servo.Config(deadman=True)``) and it
reels nothing — with N = 1 a two-button stylus then only lets line out (button 2) and has no TUG.
"""

from __future__ import annotations

import ctypes
import importlib
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from app.device import protocol, servo
from app.device.backends import DeviceInfo, DeviceUnavailable, Sample

INSTALL = (
    "the omni backend needs 3D Systems' OpenHaptics: install \"OpenHaptics for Linux Developer "
    'Edition" and the Touch device driver; set LD_LIBRARY_PATH to the folder that holds '
    "libHD.so (e.g. export LD_LIBRARY_PATH=/usr/lib64:$LD_LIBRARY_PATH); run Touch_Setup to pair "
    "the device and Touch_Diagnostic to calibrate it; then pip install pyOpenHaptics"
)
"""What to do when pyOpenHaptics or libHD.so is missing."""

SETUP = "check the cable, that the Touch driver is running and that Touch_Setup sees the device"

VELOCITY_LIMIT = 1500.0
"""mm/s: the device's software velocity limit (a safety knob, not physics). A flyer's deliberate
tug peaks near 600 mm/s (the sim's "tug" script); a coupling that has gone unstable flings the
stylus faster. Above it the device reports HD_EXCEEDED_MAX_VELOCITY and the force ramps out."""

IMPULSE_LIMIT = 1.0
"""N per servo tick (1 ms): the device's software force-impulse limit, the largest change of the
force between two ticks it accepts. The servo's own steepest change is its fault ramp-down, a
Touch's peak over ``ramp_down_s`` (3.3 N / 10 ms = 0.33 N a tick); this is three times that, so it
trips only on a force jump the servo could not have made (a bug, a corrupted write)."""

RECOVER_S = 1.0
"""s without an error after which a recoverable HD error clears (the servo then ramps back in)."""

WARM_RECOVER_S = 5.0
"""s without an error after which "warm motors" clears: the motors need a while to cool."""

STOP_GRACE_S = 0.06
"""s the callback keeps ticking after ``stop`` for the servo's ramp to reach zero (its ramp_down_s
is at most 0.05 s); then it writes zero itself."""

STOP_TIMEOUT_S = 0.5
"""s ``run`` waits after ``stop`` for the callback to finish before it stops the scheduler (and
for the first callback after scheduling it, before it gives up)."""

_VEC3 = ctypes.c_double * 3
_BOX = ctypes.c_double * 6
_ZERO = np.zeros(3)

# Frame owners: who opened the frame that is open now.
_CALLBACK = "callback"
_READ = "read"

_RECOVER, _WARM, _FATAL = "recover", "warm", "fatal"

ERROR_WORDS: dict[str, tuple[str, str]] = {
    "HD_WARM_MOTORS": ("warm motors: let the device cool", _WARM),
    "HD_EXCEEDED_MAX_FORCE_IMPULSE": ("force impulse limit: the force jumped", _RECOVER),
    "HD_EXCEEDED_MAX_VELOCITY": ("velocity limit: the stylus moved too fast", _RECOVER),
    "HD_EXCEED_MAX_FORCE": ("force above the device's peak", _RECOVER),
    "HD_FORCE_ERROR": ("force error", _RECOVER),
    "HD_ILLEGAL_BEGIN": ("servo frame error (begin)", _RECOVER),
    "HD_ILLEGAL_END": ("servo frame error (end)", _RECOVER),
    "HD_FRAME_ERROR": ("servo frame error", _RECOVER),
    "HD_INVALID_ENUM": ("OpenHaptics call error (enum)", _RECOVER),
    "HD_INVALID_VALUE": ("OpenHaptics call error (value)", _RECOVER),
    "HD_INVALID_OPERATION": ("OpenHaptics call error (operation)", _RECOVER),
    "HD_SCHEDULER_FULL": ("servo scheduler full", _RECOVER),
    "HD_INVALID_PRIORITY": ("servo scheduler priority error", _RECOVER),
    "HD_COMM_ERROR": ("communication error: check the cable, restart", _FATAL),
    "HD_COMM_CONFIG_ERROR": ("communication set-up error: check the driver, restart", _FATAL),
    "HD_DEVICE_FAULT": ("device fault: restart the device and the daemon", _FATAL),
    "HD_TIMER_ERROR": ("servo timer error: restart", _FATAL),
    "HD_BAD_HANDLE": ("bad device handle: restart", _FATAL),
    "HD_DEVICE_ALREADY_INITIATED": ("device already in use by another program", _FATAL),
    "HD_INVALID_LICENSE": ("OpenHaptics licence error", _FATAL),
}
"""HD error constant name → (the reading's error in words, recoverable | warm | fatal). A code
not listed reads "OpenHaptics error 0x…" and is fatal: an unknown fault is not waited out."""


def _load() -> tuple[Any, Any]:
    """pyOpenHaptics' ``hd`` and ``hd_define`` modules, or DeviceUnavailable saying how."""
    try:
        hd = importlib.import_module("pyOpenHaptics.hd")
        define = importlib.import_module("pyOpenHaptics.hd_define")
    except ImportError as e:
        raise DeviceUnavailable(f"pyOpenHaptics is not installed ({e}): {INSTALL}") from None
    except OSError as e:  # pyOpenHaptics loads libHD.so when imported
        raise DeviceUnavailable(f"cannot load OpenHaptics' libHD.so ({e}): {INSTALL}") from None
    return hd, define


def map_buttons(raw: int, deadman_button: int | None = None) -> tuple[int, bool]:
    """The protocol button bits and whether the dead-man is held, for ``raw`` HD_CURRENT_BUTTONS
    bits (button N is bit N−1). Without a dead-man button the dead-man always reads held."""
    deadman = True
    if deadman_button is not None:
        bit = 1 << (deadman_button - 1)
        deadman = bool(raw & bit)
        raw &= ~bit  # the dead-man button reels nothing
    b1, b2 = bool(raw & 1), bool(raw & 2)
    if b1 and b2:
        return protocol.TUG, deadman
    return (protocol.REEL_IN if b1 else 0) | (protocol.REEL_OUT if b2 else 0), deadman


class OmniDevice:
    """A Touch / Phantom Omni. device_name: the name Touch_Setup gave it ("Default Device").
    deadman_button: 1..4, the stylus button that must be held for force (None: no dead-man).
    velocity_limit: mm/s, the device's software velocity limit. impulse_limit: N per 1 ms tick,
    its software force-impulse limit. clock: s, monotonic, the time passed to ``tick``.

    After ``open``: model (the device's name), limits (servo.Limits, device frame, mm and N),
    centre ((3,) mm, OpenHaptics' coordinates of the usable workspace's centre), calibration (what
    ``open`` found or did), notes (anything else worth telling the user). Each read: pos (3,) mm
    and vel (3,) mm/s in the device frame, raw_buttons (HD bits), parked (stylus in its inkwell),
    force ((3,) N the last force written). failure: why the servo callback gave up ("" none)."""

    name = "omni"

    def __init__(
        self,
        device_name: str = "Default Device",
        deadman_button: int | None = None,
        velocity_limit: float = VELOCITY_LIMIT,
        impulse_limit: float = IMPULSE_LIMIT,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if deadman_button is not None and deadman_button not in (1, 2, 3, 4):
            raise ValueError(f"deadman_button must be 1..4 (a stylus button), got {deadman_button}")
        if not 0 < velocity_limit <= 1e4:
            raise ValueError(f"velocity_limit must be within 0..1e4 mm/s, got {velocity_limit}")
        if not 0 < impulse_limit <= 10.0:
            raise ValueError(f"impulse_limit must be within 0..10 N per tick, got {impulse_limit}")
        self.device_name = device_name
        self.deadman_button = deadman_button
        self.velocity_limit = float(velocity_limit)
        self.impulse_limit = float(impulse_limit)
        self.clock = clock
        self.model = ""
        self.limits = servo.Limits()
        self.centre = np.zeros(3)
        self.calibration = ""
        self.notes: list[str] = []
        self.pos = np.zeros(3)
        self.vel = np.zeros(3)
        self.raw_buttons = 0
        self.parked = False
        self.force = np.zeros(3)
        self.failure = ""
        self._hd: Any = None
        self._d: Any = None
        self._lib: Any = None
        self._cb_type: Any = None
        self._handle: int | None = None
        self._scheduler_on = False
        self._frame: str | None = None
        self._fatal = ""  # latched until restart
        self._held = ""  # a recoverable error, until _held_until
        self._held_until = 0.0
        self._reenable = False
        self._tick: Callable[[float], Any] | None = None
        self._stop: threading.Event | None = None
        self._stop_at: float | None = None
        self._done = threading.Event()
        self._ticks = 0  # servo callbacks run since ``run`` began
        self._callback: Any = None  # the ctypes callback: kept alive while C may call it

    # ------------------------------------------------------------------ HD helpers

    def _declare(self) -> None:
        """ctypes signatures of the HDAPI calls pyOpenHaptics does not wrap."""
        lib, d = self._lib, self._d
        self._cb_type = ctypes.CFUNCTYPE(
            getattr(d, "HDCallbackCode", ctypes.c_uint), ctypes.c_void_p
        )
        for fn, args, res in (
            ("hdEnable", [ctypes.c_uint], None),
            ("hdDisable", [ctypes.c_uint], None),
            ("hdGetBooleanv", [ctypes.c_uint, ctypes.POINTER(ctypes.c_ubyte)], None),
            ("hdCheckCalibration", [], ctypes.c_uint),
            ("hdUpdateCalibration", [ctypes.c_uint], None),
            (
                "hdScheduleAsynchronous",
                [self._cb_type, ctypes.c_void_p, ctypes.c_ushort],
                ctypes.c_ulong,
            ),
            ("hdScheduleSynchronous", [self._cb_type, ctypes.c_void_p, ctypes.c_ushort], None),
            ("hdUnschedule", [ctypes.c_ulong], None),
        ):
            f = getattr(lib, fn)
            f.argtypes, f.restype = args, res

    def _scalar(self, code: int) -> float:
        return float(self._hd._get_doublev(code, ctypes.c_double).value)

    def _integer(self, code: int) -> int:
        return int(self._hd._get_integerv(code, ctypes.c_int).value)

    def _boolean(self, code: int) -> bool:
        value = ctypes.c_ubyte(0)  # HDboolean is an unsigned char: hdGetIntegerv would overrun it
        self._lib.hdGetBooleanv(code, value)
        return bool(value.value)

    def _errors(self) -> list[int]:
        """Every HD error code waiting on the error stack (oldest first), which empties it."""
        codes = []
        for _ in range(16):  # the stack is short; a bound keeps a stuck library from hanging us
            code = int(self._hd._get_error().errorCode)
            if code == self._d.HD_SUCCESS:
                break
            codes.append(code)
        return codes

    def words(self, code: int) -> tuple[str, str]:
        """(the error in words, recover | warm | fatal) for HD error ``code``."""
        for name, entry in ERROR_WORDS.items():
            if getattr(self._d, name, None) == code:
                return entry
        return f"OpenHaptics error 0x{code:04x}: restart", _FATAL

    def _note_errors(self, now: float) -> None:
        for code in self._errors():
            words, kind = self.words(code)
            if kind == _FATAL:
                self._fatal = self._fatal or words
            else:  # held from its latest report; a shorter error never cuts a longer hold
                until = now + (WARM_RECOVER_S if kind == _WARM else RECOVER_S)
                if not self._held or until >= self._held_until:
                    self._held, self._held_until = words, until

    def error(self, now: float) -> str:
        """The device's error at ``now`` s in words ("" none)."""
        if self._fatal:
            return self._fatal
        if self._held and now >= self._held_until:
            self._held = ""
            # A safety trip may have switched force output off; on again (a no-op if it is on).
            self._reenable = True
        return self._held

    def _begin(self, owner: str) -> None:
        self._hd.begin_frame(self._handle)
        self._frame = owner

    def _end(self, now: float) -> None:
        self._frame = None
        self._hd.end_frame(self._handle)
        self._note_errors(now)

    def _set_force(self, f: np.ndarray) -> None:
        self._hd.set_force([float(f[0]), float(f[1]), float(f[2])])
        self.force = np.array(f, dtype=float)

    def _sync(self, body: Callable[[], Any]) -> Any:
        """``body()`` run once in the servo thread (hdScheduleSynchronous), its value returned."""
        out: dict[str, Any] = {}

        def call(_data: Any) -> int:
            try:
                out["value"] = body()
            except Exception as e:  # raised again below, in the caller's thread
                out["error"] = e
            return self._d.HD_CALLBACK_DONE

        cb = self._cb_type(call)
        self._lib.hdScheduleSynchronous(cb, None, self._d.HD_MAX_SCHEDULER_PRIORITY)
        if "error" in out:
            raise out["error"]
        return out.get("value")

    # ------------------------------------------------------------------ open

    def open(self) -> DeviceInfo:
        """Initialise the device, enable its force with every safety feature, check its
        calibration and read its limits; DeviceUnavailable (with what to do) when it cannot."""
        self._hd, self._d = _load()
        hd, d = self._hd, self._d
        self._lib = hd._lib_hd
        self._declare()
        self._errors()  # start from an empty error stack
        try:
            handle = hd.init_device(self.device_name)
        except Exception as e:  # pyOpenHaptics raises for some codes itself
            raise DeviceUnavailable(f"no Touch/Omni found: {SETUP} ({e})") from None
        failed = [self.words(c)[0] for c in self._errors()]
        if handle is None or int(handle) == d.HD_INVALID_HANDLE or failed:
            why = "; ".join(failed) or "no device answered"
            raise DeviceUnavailable(f"no Touch/Omni found as {self.device_name!r}: {SETUP} ({why})")
        self._handle = int(handle)
        try:
            self.model = self._model()
            self.limits, self.centre = self._read_limits()
            self._enable()
            hd.start_scheduler()
            self._scheduler_on = True
            self._refuse_on_errors("the servo scheduler did not start")
            self.calibration = self._calibrate()
            rate = self._integer(d.HD_UPDATE_RATE) if hasattr(d, "HD_UPDATE_RATE") else 0
        except BaseException:
            self._release()
            raise
        return DeviceInfo("omni", self.model, self.limits, float(rate) if rate > 0 else 1000.0)

    def _refuse_on_errors(self, what: str) -> None:
        failed = [self.words(c)[0] for c in self._errors()]
        if failed:
            raise DeviceUnavailable(f"{what}: {'; '.join(failed)}")

    def _model(self) -> str:
        try:
            model = str(self._hd.get_model()).strip()
        except Exception:  # hdGetString gave NULL: the name is cosmetic
            model = ""
        return model or "OpenHaptics device"

    def _read_limits(self) -> tuple[servo.Limits, np.ndarray]:
        """The device's limits (device frame, centred) and its workspace's centre (3,) mm."""
        d = self._d
        default = servo.Limits()
        box = np.array(self._hd._get_doublev(d.HD_USABLE_WORKSPACE_DIMENSIONS, _BOX)[:], float)
        lo, hi = box[:3], box[3:]
        if not (np.all(np.isfinite(box)) and np.all(lo < hi)):
            raise DeviceUnavailable(f"the device reports an empty usable workspace {box.tolist()}")
        centre = (lo + hi) / 2.0
        values = {
            "max_force": self._scalar(d.HD_NOMINAL_MAX_FORCE),
            "continuous_force": self._scalar(d.HD_NOMINAL_MAX_CONTINUOUS_FORCE),
            "max_stiffness": self._scalar(d.HD_NOMINAL_MAX_STIFFNESS),
            "max_damping": self._scalar(d.HD_NOMINAL_MAX_DAMPING),
        }
        for name in ("max_stiffness", "max_damping"):
            v = values[name]
            if not v > 0:  # some drivers report 0 for these: take a Touch's and say so
                values[name] = getattr(default, name)
                self.notes.append(f"the device reports {name} {v}; using a Touch's {values[name]}")
        try:
            limits = servo.Limits(
                workspace_min=(
                    float(lo[0] - centre[0]),
                    float(lo[1] - centre[1]),
                    float(lo[2] - centre[2]),
                ),
                workspace_max=(
                    float(hi[0] - centre[0]),
                    float(hi[1] - centre[1]),
                    float(hi[2] - centre[2]),
                ),
                **values,
            )
        except ValueError as e:
            raise DeviceUnavailable(f"the device reports impossible limits: {e}") from None
        return limits, centre

    def _enable(self) -> None:
        """Force output with every safety feature on: clamping, ramping and the software impulse
        and velocity limits first, force output last."""
        d, lib = self._d, self._lib
        self._hd._set_doublev(
            d.HD_SOFTWARE_VELOCITY_LIMIT, [self.velocity_limit], ctypes.c_double * 1
        )
        self._hd._set_doublev(
            d.HD_SOFTWARE_FORCE_IMPULSE_LIMIT, [self.impulse_limit], ctypes.c_double * 1
        )
        for cap in (
            d.HD_MAX_FORCE_CLAMPING,
            d.HD_FORCE_RAMPING,
            d.HD_SOFTWARE_FORCE_IMPULSE_LIMIT,
            d.HD_SOFTWARE_VELOCITY_LIMIT,
            d.HD_FORCE_OUTPUT,
        ):
            lib.hdEnable(cap)
        self._refuse_on_errors("could not enable force output with its safety limits")

    def _calibrate(self) -> str:
        """Check the calibration; update it once if it needs it; refuse what stays uncalibrated."""
        d, lib, hd = self._d, self._lib, self._hd

        def check() -> int:
            hd.begin_frame(self._handle)
            try:
                return int(lib.hdCheckCalibration())
            finally:
                hd.end_frame(self._handle)

        status = self._sync(check)
        if status == d.HD_CALIBRATION_OK:
            return "calibrated"
        if status == d.HD_CALIBRATION_NEEDS_MANUAL_INPUT:
            raise DeviceUnavailable(
                "the Touch needs manual calibration: run Touch_Diagnostic (or Touch_Setup) and "
                "calibrate it, then start again"
            )
        styles = self._integer(d.HD_CALIBRATION_STYLE)
        style, how = 0, ""
        if styles & d.HD_CALIBRATION_AUTO:
            style, how = d.HD_CALIBRATION_AUTO, "automatically"
        elif styles & d.HD_CALIBRATION_INKWELL:
            style, how = d.HD_CALIBRATION_INKWELL, "in its inkwell"
        if style:
            # hdUpdateCalibration takes no frame of its own (OpenHaptics' calibration example).
            self._sync(lambda: lib.hdUpdateCalibration(style))
            status = self._sync(check)
        self._errors()  # an update attempt may leave a calibration error: the check decides
        if status != d.HD_CALIBRATION_OK:
            raise DeviceUnavailable(
                "the Touch needs calibrating: put the stylus in its inkwell and start again "
                "(or run Touch_Diagnostic to calibrate it)"
            )
        return f"calibration updated {how}"

    # ------------------------------------------------------------------ the tick

    def read(self, now: float) -> Sample:
        """The device at ``now`` s: inside the servo callback's frame, or in a frame of its own
        that the next ``write`` closes."""
        if self._handle is None:
            reading = servo.Reading(
                self.pos.copy(), np.zeros(3), self.parked, False, "device closed"
            )
            return Sample(reading)
        if self._frame == _READ:  # a read without a write between: close that frame first
            self._end(now)
        if self._frame is None:
            self._begin(_READ)
        hd, d = self._hd, self._d
        error = self.error(now)
        if self._reenable:
            self._reenable = False
            self._lib.hdEnable(d.HD_FORCE_OUTPUT)
        self.pos = np.array(hd._get_doublev(d.HD_CURRENT_POSITION, _VEC3)[:], float) - self.centre
        self.vel = np.array(hd._get_doublev(d.HD_CURRENT_VELOCITY, _VEC3)[:], float)
        self.raw_buttons = int(hd.get_buttons())
        # HD_CURRENT_INKWELL_SWITCH is 0 while the stylus sits in the inkwell, 1 out of it.
        self.parked = not self._boolean(d.HD_CURRENT_INKWELL_SWITCH)
        buttons, deadman = map_buttons(self.raw_buttons, self.deadman_button)
        reading = servo.Reading(self.pos.copy(), self.vel.copy(), self.parked, deadman, error)
        return Sample(reading, buttons, 0.0)

    def write(self, force: np.ndarray, now: float) -> None:
        """Render ``force`` (3,) N, device frame (a non-finite force renders zero). Outside a
        servo callback it closes the frame ``read`` opened (or makes one of its own). After the
        device is released it only records the force."""
        f = np.asarray(force, dtype=float).reshape(3)
        if not np.all(np.isfinite(f)):
            f = np.zeros(3)
        if self._handle is None:
            self.force = f.copy()
            return
        if self._frame is None:
            self._begin(_READ)
        try:
            self._set_force(f)
        finally:
            if self._frame == _READ:
                self._end(now)

    # ------------------------------------------------------------------ the scheduler's loop

    def _servo(self, _data: Any) -> int:
        """The asynchronous servo callback: one frame, one daemon tick."""
        d = self._d
        finishing = False
        self._ticks += 1
        try:
            now = self.clock()
            self._begin(_CALLBACK)
            try:
                stop, tick = self._stop, self._tick
                if stop is not None and stop.is_set() and self._stop_at is None:
                    self._stop_at = now
                if tick is not None:
                    tick(now)
                if self._stop_at is not None and (
                    not np.any(self.force) or now - self._stop_at >= STOP_GRACE_S
                ):
                    self._set_force(_ZERO)  # the last force this device renders
                    finishing = True
            finally:
                self._end(now)
        except BaseException as e:  # an exception must not escape into C: stop, at zero force
            self.failure = self.failure or f"the servo callback failed: {e!r}"
            self._zero_quietly()
            finishing = True
        if finishing:
            self._done.set()
            return d.HD_CALLBACK_DONE
        return d.HD_CALLBACK_CONTINUE

    def _zero_quietly(self) -> None:
        try:
            if self._frame is None:
                self._hd.begin_frame(self._handle)
            self._set_force(_ZERO)
        except Exception:
            pass
        finally:
            self._frame = None
            try:
                self._hd.end_frame(self._handle)
            except Exception:
                pass

    def run(self, tick: Callable[[float], Any], stop: threading.Event) -> None:
        """Call ``tick(now)`` from OpenHaptics' servo scheduler (1 kHz, highest priority) until
        ``stop`` is set; then let the servo's ramp reach zero (at most STOP_GRACE_S), write zero,
        stop the scheduler and disable the device. RuntimeError if the callback failed."""
        if self._handle is None:
            raise RuntimeError("open the omni device before run()")
        d = self._d
        self._tick, self._stop, self._stop_at = tick, stop, None
        self._done.clear()
        self._ticks = 0
        self._callback = self._cb_type(self._servo)
        scheduled = self._lib.hdScheduleAsynchronous(
            self._callback, None, d.HD_MAX_SCHEDULER_PRIORITY
        )
        started, stopped_at = self.clock(), None
        try:
            while not self._done.wait(0.02):
                if self._ticks == 0 and self.clock() - started > STOP_TIMEOUT_S:
                    self.failure = "OpenHaptics' scheduler never ran the servo callback"
                    break
                if stop.is_set():
                    stopped_at = self.clock() if stopped_at is None else stopped_at
                    if self.clock() - stopped_at > STOP_TIMEOUT_S:
                        break  # the scheduler stalled: stopping it below cuts the force
        finally:
            if not self._done.is_set():
                self._lib.hdUnschedule(scheduled)
            self._release()
            self._callback = None  # only now: the stopped scheduler no longer calls it
        if self.failure:
            raise RuntimeError(self.failure)

    # ------------------------------------------------------------------ close

    def _release(self) -> None:
        """Stop the scheduler and disable the device (safe to call twice)."""
        handle, self._handle = self._handle, None
        if handle is None:
            return
        try:
            try:  # force output off first: whatever happens next, the motors get no command
                self._lib.hdDisable(self._d.HD_FORCE_OUTPUT)
            except Exception:
                pass
            if self._scheduler_on:
                self._scheduler_on = False
                self._hd.stop_scheduler()
        finally:
            self._frame = None
            self._hd.close_device(handle)

    def close(self) -> None:
        """Write zero force and release the device (after ``run`` it is already released)."""
        if self._handle is None:
            return
        try:
            if self._frame == _READ:
                self._end(self.clock())
            self.write(_ZERO, self.clock())
        finally:
            self._release()
