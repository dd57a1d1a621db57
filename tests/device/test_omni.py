"""The omni backend against a fake OpenHaptics: pyOpenHaptics' modules replaced in sys.modules by
fakes that record every call, so no libHD, driver or device is needed."""

from __future__ import annotations

import ctypes
import socket
import sys
import threading
import time
import types
from collections.abc import Callable, Iterator
from typing import Any, TypeVar

import numpy as np
import pytest

from app.device import protocol, servo
from app.device.backends import Backend, DeviceUnavailable, omni
from app.device.backends.omni import OmniDevice, map_buttons

# pyOpenHaptics 1.0.1's hd_define values (those of OpenHaptics' hd.h).
HD = {
    "HD_SUCCESS": 0x000,
    "HD_INVALID_ENUM": 0x0100,
    "HD_INVALID_VALUE": 0x0101,
    "HD_INVALID_OPERATION": 0x0103,
    "HD_BAD_HANDLE": 0x0104,
    "HD_WARM_MOTORS": 0x0200,
    "HD_EXCEED_MAX_FORCE": 0x0201,
    "HD_EXCEEDED_MAX_FORCE_IMPULSE": 0x0202,
    "HD_EXCEEDED_MAX_VELOCITY": 0x0203,
    "HD_FORCE_ERROR": 0x0204,
    "HD_DEVICE_FAULT": 0x0300,
    "HD_DEVICE_ALREADY_INITIATED": 0x0301,
    "HD_COMM_ERROR": 0x0302,
    "HD_COMM_CONFIG_ERROR": 0x0303,
    "HD_TIMER_ERROR": 0x0304,
    "HD_ILLEGAL_BEGIN": 0x0400,
    "HD_ILLEGAL_END": 0x0401,
    "HD_FRAME_ERROR": 0x0402,
    "HD_INVALID_PRIORITY": 0x0500,
    "HD_SCHEDULER_FULL": 0x0501,
    "HD_INVALID_LICENSE": 0x0600,
    "HD_CURRENT_BUTTONS": 0x2000,
    "HD_CURRENT_INKWELL_SWITCH": 0x2002,
    "HD_CURRENT_POSITION": 0x2050,
    "HD_CURRENT_VELOCITY": 0x2051,
    "HD_USABLE_WORKSPACE_DIMENSIONS": 0x2551,
    "HD_CALIBRATION_STYLE": 0x2555,
    "HD_UPDATE_RATE": 0x2600,
    "HD_NOMINAL_MAX_STIFFNESS": 0x2602,
    "HD_NOMINAL_MAX_DAMPING": 0x2609,
    "HD_NOMINAL_MAX_FORCE": 0x2603,
    "HD_NOMINAL_MAX_CONTINUOUS_FORCE": 0x2604,
    "HD_SOFTWARE_VELOCITY_LIMIT": 0x2606,
    "HD_SOFTWARE_FORCE_IMPULSE_LIMIT": 0x2607,
    "HD_CURRENT_FORCE": 0x2700,
    "HD_FORCE_OUTPUT": 0x4000,
    "HD_MAX_FORCE_CLAMPING": 0x4001,
    "HD_FORCE_RAMPING": 0x4002,
    "HD_SOFTWARE_FORCE_LIMIT": 0x4003,
    "HD_CALLBACK_DONE": 0,
    "HD_CALLBACK_CONTINUE": 1,
    "HD_MAX_SCHEDULER_PRIORITY": (1 << 16) - 1,
    "HD_CALIBRATION_OK": 0x5000,
    "HD_CALIBRATION_NEEDS_UPDATE": 0x5001,
    "HD_CALIBRATION_NEEDS_MANUAL_INPUT": 0x5002,
    "HD_CALIBRATION_ENCODER_RESET": 1 << 0,
    "HD_CALIBRATION_AUTO": 1 << 1,
    "HD_CALIBRATION_INKWELL": 1 << 2,
    "HD_INVALID_HANDLE": 0xFFFFFFFF,
}
K = types.SimpleNamespace(**HD)
B = TypeVar("B", bound=Backend)

# A Touch whose usable box is off OpenHaptics' origin, so the centring shows.
BOX = (-80.0, -50.0, -90.0, 80.0, 70.0, -20.0)
CENTRE = np.array([0.0, 10.0, -55.0])


class HDErrorInfo(ctypes.Structure):
    _fields_ = [
        ("errorCode", ctypes.c_uint),
        ("internalErrorCode", ctypes.c_int),
        ("hHD", ctypes.c_uint),
    ]


class Fn:
    """One libHD function: records its calls; ctypes' argtypes and restype may be set on it."""

    def __init__(self, name: str, impl: Callable[..., Any], log: list[tuple[str, tuple]]) -> None:
        self.name, self.impl, self.log = name, impl, log
        self.argtypes: Any = None
        self.restype: Any = None

    def __call__(self, *args: Any) -> Any:
        self.log.append((self.name, args))
        return self.impl(*args)


class FakeOpenHaptics:
    """A Touch behind pyOpenHaptics: the device's state, every call made, and the modules."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, tuple]] = []
        self.handle: int | None = 3
        self.doubles: dict[int, Any] = {
            K.HD_CURRENT_POSITION: tuple(CENTRE),
            K.HD_CURRENT_VELOCITY: (0.0, 0.0, 0.0),
            K.HD_USABLE_WORKSPACE_DIMENSIONS: BOX,
            K.HD_NOMINAL_MAX_FORCE: 3.3,
            K.HD_NOMINAL_MAX_CONTINUOUS_FORCE: 0.88,
            K.HD_NOMINAL_MAX_STIFFNESS: 0.62,
            K.HD_NOMINAL_MAX_DAMPING: 0.0025,
        }
        self.ints = {
            K.HD_CURRENT_BUTTONS: 0,
            K.HD_CALIBRATION_STYLE: K.HD_CALIBRATION_INKWELL,
            K.HD_UPDATE_RATE: 1000,
        }
        self.inkwell_switch = 1  # 1: the stylus is out of its inkwell (OpenHaptics' sense)
        self.calibration = K.HD_CALIBRATION_OK
        self.calibrates = True  # hdUpdateCalibration fixes it
        self.stack: list[int] = []  # the HD error stack
        self.next_frame_errors: list[int] = []  # raised by the next frame's end
        self.set_values: dict[int, list[float]] = {}
        self.enabled: list[int] = []
        self.force_off: list[int] = []  # hdDisable calls
        self.forces: list[list[float]] = []
        self.in_frame = False
        self.frames = 0
        self.misuse: list[str] = []  # frames nested or forces outside a frame
        self.async_cbs: list[Any] = []
        self.priorities: list[int] = []
        self.running = False
        self.stopped = False
        self.disabled = False
        self._thread: threading.Thread | None = None
        self._lock = threading.Lock()
        self.modules = self._modules()

    # -- libHD, called directly through _lib_hd
    def hdEnable(self, cap: int) -> None:
        self.enabled.append(cap)

    def hdDisable(self, cap: int) -> None:
        self.force_off.append(cap)

    def hdGetBooleanv(self, code: int, out: Any) -> None:
        assert code == K.HD_CURRENT_INKWELL_SWITCH and self.in_frame
        out.value = self.inkwell_switch

    def hdCheckCalibration(self) -> int:
        if not self.in_frame:
            self.misuse.append("hdCheckCalibration outside a frame")
        return self.calibration

    def hdUpdateCalibration(self, style: int) -> None:
        if self.calibrates:
            self.calibration = K.HD_CALIBRATION_OK

    def hdScheduleSynchronous(self, cb: Any, data: Any, priority: int) -> None:
        cb(None)

    def hdScheduleAsynchronous(self, cb: Any, data: Any, priority: int) -> int:
        self.async_cbs.append(cb)
        self.priorities.append(priority)
        return 77

    def hdUnschedule(self, handle: int) -> None:
        with self._lock:
            self.async_cbs.clear()

    # -- pyOpenHaptics.hd's functions
    def init_device(self, name: str) -> int | None:
        return self.handle

    def start_scheduler(self) -> None:
        self.running = True
        self._thread = threading.Thread(target=self._servo_loop, daemon=True)
        self._thread.start()

    def stop_scheduler(self) -> None:
        self.running, self.stopped = False, True
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(1.0)

    def _servo_loop(self) -> None:
        while self.running:  # the HD servo thread: each async callback once a tick
            with self._lock:
                cbs = list(self.async_cbs)
            for cb in cbs:
                if cb(None) == K.HD_CALLBACK_DONE:
                    with self._lock:
                        self.async_cbs.remove(cb)
            time.sleep(0.0005)

    def tick(self) -> None:
        """One servo tick by hand (no thread): each async callback once."""
        for cb in list(self.async_cbs):
            if cb(None) == K.HD_CALLBACK_DONE:
                self.async_cbs.remove(cb)

    def begin_frame(self, handle: int) -> None:
        if self.in_frame:
            self.misuse.append("frame begun inside a frame")
        self.in_frame = True

    def end_frame(self, handle: int) -> None:
        if not self.in_frame:
            self.misuse.append("frame ended outside a frame")
        self.in_frame = False
        self.frames += 1
        self.stack += self.next_frame_errors
        self.next_frame_errors = []

    def set_force(self, f: list[float]) -> None:
        if not self.in_frame:
            self.misuse.append("force set outside a frame")
        self.forces.append(list(f))

    def get_buttons(self) -> int:
        return self.ints[K.HD_CURRENT_BUTTONS]

    def close_device(self, handle: int) -> None:
        self.disabled = True

    def get_model(self) -> str:
        return "Touch"

    def _get_doublev(self, code: int, dtype: Any) -> Any:
        v = self.doubles[code]
        return dtype(v) if dtype is ctypes.c_double else dtype(*v)

    def _get_integerv(self, code: int, dtype: Any) -> Any:
        return dtype(self.ints[code])

    def _set_doublev(self, code: int, value: list[float], dtype: Any) -> None:
        self.set_values[code] = list(dtype(*value))

    def _get_error(self) -> HDErrorInfo:
        return HDErrorInfo(self.stack.pop(0) if self.stack else 0, 0, 0)

    def _modules(self) -> dict[str, types.ModuleType]:
        define = types.ModuleType("pyOpenHaptics.hd_define")
        for name, value in HD.items():
            setattr(define, name, value)
        define.HDCallbackCode = ctypes.c_uint
        define.HDErrorInfo = HDErrorInfo
        lib = types.SimpleNamespace()
        for name in (
            "hdEnable",
            "hdDisable",
            "hdGetBooleanv",
            "hdCheckCalibration",
            "hdUpdateCalibration",
        ):
            setattr(lib, name, Fn(name, getattr(self, name), self.calls))
        for name in ("hdScheduleSynchronous", "hdScheduleAsynchronous", "hdUnschedule"):
            setattr(lib, name, Fn(name, getattr(self, name), self.calls))
        hd = types.ModuleType("pyOpenHaptics.hd")
        hd._lib_hd = lib
        for name in (
            "init_device",
            "start_scheduler",
            "stop_scheduler",
            "begin_frame",
            "end_frame",
            "set_force",
            "get_buttons",
            "close_device",
            "get_model",
            "_get_doublev",
            "_get_integerv",
            "_set_doublev",
            "_get_error",
        ):
            setattr(hd, name, Fn(name, getattr(self, name), self.calls))
        hd.get_current_device = lambda: self.handle
        callback = types.ModuleType("pyOpenHaptics.hd_callback")
        callback.hd_callback = lambda f: f
        callback.hdAsyncSheduler = lambda cb: self.hdScheduleAsynchronous(cb, None, 0)
        package = types.ModuleType("pyOpenHaptics")
        package.__path__ = []  # a package
        package.hd, package.hd_define, package.hd_callback = hd, define, callback
        return {
            "pyOpenHaptics": package,
            "pyOpenHaptics.hd": hd,
            "pyOpenHaptics.hd_define": define,
            "pyOpenHaptics.hd_callback": callback,
        }

    def names(self) -> list[str]:
        return [name for name, _ in self.calls]

    def hold(self, pos_mm: tuple[float, float, float], vel: tuple[float, float, float] = (0, 0, 0)):
        """The stylus at ``pos_mm`` in the protocol's device frame (centred)."""
        self.doubles[K.HD_CURRENT_POSITION] = tuple(CENTRE + np.asarray(pos_mm, dtype=float))
        self.doubles[K.HD_CURRENT_VELOCITY] = tuple(float(x) for x in vel)


@pytest.fixture
def fake(monkeypatch: pytest.MonkeyPatch) -> Iterator[FakeOpenHaptics]:
    f = FakeOpenHaptics()
    for name, module in f.modules.items():
        monkeypatch.setitem(sys.modules, name, module)
    yield f
    f.running = False  # no servo thread outlives its test


def opened(backend: B) -> Iterator[B]:
    """A fixture's body: ``backend`` opened, closed after the test."""
    backend.open()
    yield backend
    backend.close()


@pytest.fixture
def device(fake: FakeOpenHaptics) -> Iterator[OmniDevice]:
    yield from opened(OmniDevice())


def make_cmd(seq: int, now: float, **over: Any) -> protocol.Cmd:
    """A valid command: the line pulls the hand 1 N away from the user (−z), whatever the
    protocol's other fields are this week (velocities zero)."""
    values: dict[str, Any] = {
        "v": protocol.VERSION,
        "session": 1,
        "seq": seq,
        "t": now,
        "echo_seq": 0,
        "echo_t": now,
        "ttl": 0.5,
        "anchor": (0.0, 0.0, -100.0),
        "ref": (0.0, 0.0, 0.0),
        "stiffness": 0.02,
        "rest": 50.0,
        "damping": 0.0,
        "beta_f": 1.0,
        "force_cap": 3.0,
        "slew": 100.0,
        "enabled": True,
        **over,
    }
    fields = protocol.Cmd.__struct_fields__
    return protocol.Cmd(**{f: values.get(f, (0.0, 0.0, 0.0)) for f in fields})


# ---------------------------------------------------------------------- no library


def _clear_modules(monkeypatch: pytest.MonkeyPatch) -> None:
    for name in ("pyOpenHaptics", "pyOpenHaptics.hd", "pyOpenHaptics.hd_define"):
        monkeypatch.delitem(sys.modules, name, raising=False)
    monkeypatch.delitem(sys.modules, "pyOpenHaptics.hd_callback", raising=False)


def test_without_pyopenhaptics_it_says_how_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    _clear_modules(monkeypatch)
    monkeypatch.setitem(sys.modules, "pyOpenHaptics", None)  # an import of it raises ImportError
    with pytest.raises(DeviceUnavailable) as e:
        OmniDevice().open()
    text = str(e.value)
    assert "pip install pyOpenHaptics" in text
    assert "OpenHaptics for Linux Developer Edition" in text and "Touch_Setup" in text


def test_without_libhd_it_says_where_libhd_goes(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Any
) -> None:
    # The real package's import path: its hd module loads libHD.so by name as it is imported.
    pkg = tmp_path / "pyOpenHaptics"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("from .hd import *\n")
    (pkg / "hd_define.py").write_text("HD_SUCCESS = 0\n")
    (pkg / "hd.py").write_text(
        "from ctypes import CDLL\n_lib_hd = CDLL('libHD.so.takoage-test-absent')\n"
    )
    _clear_modules(monkeypatch)
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(DeviceUnavailable) as e:
        OmniDevice().open()
    text = str(e.value)
    assert "libHD.so" in text and "LD_LIBRARY_PATH" in text and "Touch device driver" in text


# ---------------------------------------------------------------------- open


def test_open_enables_force_output_with_every_safety_feature(
    fake: FakeOpenHaptics, device: OmniDevice
) -> None:
    safety = {
        K.HD_MAX_FORCE_CLAMPING,
        K.HD_FORCE_RAMPING,
        K.HD_SOFTWARE_FORCE_IMPULSE_LIMIT,
        K.HD_SOFTWARE_VELOCITY_LIMIT,
    }
    assert safety | {K.HD_FORCE_OUTPUT} <= set(fake.enabled)
    # Force output comes on last, with every limit already in place.
    assert fake.enabled.index(K.HD_FORCE_OUTPUT) > max(fake.enabled.index(c) for c in safety)
    assert fake.set_values[K.HD_SOFTWARE_VELOCITY_LIMIT] == [omni.VELOCITY_LIMIT]
    assert fake.set_values[K.HD_SOFTWARE_FORCE_IMPULSE_LIMIT] == [omni.IMPULSE_LIMIT]
    assert fake.running and device.calibration == "calibrated"
    assert not fake.misuse


def test_open_reads_the_device_limits_about_the_workspace_centre(fake: FakeOpenHaptics) -> None:
    info = OmniDevice().open()
    assert (info.backend, info.model, info.servo_hz) == ("omni", "Touch", 1000.0)
    lim = info.limits
    assert (lim.max_force, lim.continuous_force) == (3.3, 0.88)
    assert (lim.max_stiffness, lim.max_damping) == (0.62, 0.0025)
    assert lim.workspace_min == (-80.0, -60.0, -35.0)
    assert lim.workspace_max == (80.0, 60.0, 35.0)


def test_a_device_reporting_no_damping_limit_gets_a_touch_s(fake: FakeOpenHaptics) -> None:
    fake.doubles[K.HD_NOMINAL_MAX_DAMPING] = 0.0
    d = OmniDevice()
    info = d.open()
    assert info.limits.max_damping == servo.Limits().max_damping
    assert any("max_damping" in n for n in d.notes)


@pytest.mark.parametrize("handle", [None, HD["HD_INVALID_HANDLE"]])
def test_no_device_is_unavailable(fake: FakeOpenHaptics, handle: int | None) -> None:
    fake.handle = handle
    with pytest.raises(DeviceUnavailable, match=r"no Touch/Omni found.*cable"):
        OmniDevice().open()
    assert K.HD_FORCE_OUTPUT not in fake.enabled


def test_an_init_error_is_unavailable_in_words(fake: FakeOpenHaptics) -> None:
    def init(name: str) -> int:
        fake.stack.append(K.HD_COMM_ERROR)  # a handle, but the device did not answer
        return 3

    fake.modules["pyOpenHaptics.hd"].init_device = init
    with pytest.raises(DeviceUnavailable, match=r"no Touch/Omni found.*communication error"):
        OmniDevice().open()


def test_calibration_needing_an_update_is_updated(fake: FakeOpenHaptics) -> None:
    fake.calibration = K.HD_CALIBRATION_NEEDS_UPDATE
    fake.ints[K.HD_CALIBRATION_STYLE] = K.HD_CALIBRATION_AUTO | K.HD_CALIBRATION_ENCODER_RESET
    d = OmniDevice()
    d.open()
    updates = [args for name, args in fake.calls if name == "hdUpdateCalibration"]
    assert updates == [(K.HD_CALIBRATION_AUTO,)]
    assert d.calibration == "calibration updated automatically"
    assert not fake.misuse


@pytest.mark.parametrize(
    ("status", "calibrates", "words"),
    [
        ("HD_CALIBRATION_NEEDS_UPDATE", False, "put the stylus in its inkwell"),
        ("HD_CALIBRATION_NEEDS_MANUAL_INPUT", True, "Touch_Diagnostic"),
    ],
)
def test_an_uncalibrated_device_is_refused_and_released(
    fake: FakeOpenHaptics, status: str, calibrates: bool, words: str
) -> None:
    fake.calibration, fake.calibrates = HD[status], calibrates
    with pytest.raises(DeviceUnavailable, match=words):
        OmniDevice().open()
    assert fake.stopped and fake.disabled


# ---------------------------------------------------------------------- reading


def test_a_reading_is_centred_in_mm_with_its_velocity(
    fake: FakeOpenHaptics, device: OmniDevice
) -> None:
    fake.hold((5.0, -3.0, 2.0), (10.0, 0.0, -20.0))
    r = device.read(0.0).reading
    device.write(np.zeros(3), 0.0)
    np.testing.assert_allclose(r.pos, [5.0, -3.0, 2.0])
    np.testing.assert_allclose(r.vel, [10.0, 0.0, -20.0])
    assert (r.parked, r.deadman, r.error) == (False, True, "")


@pytest.mark.parametrize(
    ("raw", "bits"),
    [(0, 0), (1, protocol.REEL_IN), (2, protocol.REEL_OUT), (3, protocol.TUG)],
)
def test_buttons_map_to_reel_and_tug(
    fake: FakeOpenHaptics, device: OmniDevice, raw: int, bits: int
) -> None:
    fake.ints[K.HD_CURRENT_BUTTONS] = raw
    s = device.read(0.0)
    assert (s.buttons, s.reel, s.reading.deadman) == (bits, 0.0, True)


def test_the_inkwell_parks_the_stylus(fake: FakeOpenHaptics, device: OmniDevice) -> None:
    fake.inkwell_switch = 0  # OpenHaptics reads 0 while the stylus sits in the inkwell
    assert device.read(0.0).reading.parked
    fake.inkwell_switch = 1
    assert not device.read(0.001).reading.parked


def test_a_deadman_button_must_be_held_and_reels_nothing() -> None:
    assert map_buttons(0, 1) == (0, False)
    assert map_buttons(1, 1) == (0, True)  # held: force allowed, no reel
    assert map_buttons(3, 1) == (protocol.REEL_OUT, True)
    assert map_buttons(2, 1) == (protocol.REEL_OUT, False)
    assert map_buttons(1, 2) == (protocol.REEL_IN, False)
    for raw in range(4):  # without one the dead-man always reads held
        assert map_buttons(raw)[1]
    with pytest.raises(ValueError, match="deadman_button"):
        OmniDevice(deadman_button=5)


def test_daemon_driven_ticks_are_one_frame_each(fake: FakeOpenHaptics, device: OmniDevice) -> None:
    frames = fake.frames
    for i in range(5):
        device.read(i * 1e-3)
        assert fake.in_frame  # the write closes it
        device.write(np.array([0.0, 0.0, -0.5]), i * 1e-3)
        assert not fake.in_frame
    device.write(np.zeros(3), 0.01)  # a write alone (the daemon's ramp-down) makes its own
    device.read(0.011)
    device.read(0.012)  # a read after a read closes the first frame
    device.write(np.array([np.nan, 0.0, 0.0]), 0.012)  # never a NaN to the motors
    assert fake.frames - frames == 8 and not fake.misuse
    assert fake.forces[-1] == [0.0, 0.0, 0.0]


def test_close_writes_zero_and_disables_the_device(fake: FakeOpenHaptics) -> None:
    d = OmniDevice()
    d.open()
    d.read(0.0)
    d.write(np.array([0.0, 1.0, 0.0]), 0.0)
    d.close()
    assert fake.forces[-1] == [0.0, 0.0, 0.0]
    assert fake.stopped and fake.disabled and not fake.misuse
    assert fake.force_off == [K.HD_FORCE_OUTPUT]  # force output off before the device closes
    assert d.read(0.1).reading.error == "device closed"
    d.write(np.ones(3), 0.1)  # after close: recorded, nothing sent
    assert fake.forces[-1] == [0.0, 0.0, 0.0]
    d.close()


# ---------------------------------------------------------------------- errors through the servo


def fly(
    dev: Backend, sv: servo.Servo, t0: float, t1: float, dt: float
) -> list[tuple[float, servo.Reading, servo.Output]]:
    """Daemon-driven ticks of ``dev`` through ``sv`` from t0 to t1 s every dt s, a fresh command
    every 0.1 s: (t, reading, output) of each."""
    out = []
    t = t0
    while t < t1 - 1e-12:
        if sv.cmd is None or t - sv.cmd_at >= 0.1:
            assert sv.accept(make_cmd(sv.cmd_seq + 1, t), t)
        r = dev.read(t).reading
        o = sv.tick(t, r)
        dev.write(o.force, t)
        out.append((t, r, o))
        t += dt
    return out


ERRORS = [
    ("HD_WARM_MOTORS", "warm motors: let the device cool", omni.WARM_RECOVER_S),
    ("HD_EXCEEDED_MAX_FORCE_IMPULSE", "force impulse", omni.RECOVER_S),
    ("HD_EXCEEDED_MAX_VELOCITY", "velocity limit", omni.RECOVER_S),
    ("HD_EXCEED_MAX_FORCE", "peak", omni.RECOVER_S),
    ("HD_COMM_ERROR", "communication error", None),
    ("HD_DEVICE_FAULT", "device fault", None),
    ("HD_TIMER_ERROR", "timer", None),
    (0x0999, "OpenHaptics error 0x0999", None),  # a code nobody listed: not waited out
]


@pytest.mark.parametrize(("code", "words", "recover_s"), ERRORS)
def test_every_hd_error_reads_in_words_and_ramps_the_force_out(
    fake: FakeOpenHaptics, device: OmniDevice, code: Any, words: str, recover_s: float | None
) -> None:
    sv = servo.Servo(device.limits, servo.Config(ramp_in_s=0.5))
    fake.hold((0.0, 0.0, 0.0))
    ticks = fly(device, sv, 0.0, 0.6, 5e-3)
    assert float(np.linalg.norm(ticks[-1][2].force)) == pytest.approx(1.0, rel=1e-6)
    fake.next_frame_errors = [HD[code] if isinstance(code, str) else code]
    enables = fake.enabled.count(K.HD_FORCE_OUTPUT)
    t_err = 0.6
    ticks = fly(device, sv, t_err, t_err + 0.03, 1e-3)
    assert words in ticks[1][1].error  # the error of the frame before, in words
    zero_at = next(t for t, _, o in ticks if not np.any(o.force))
    assert zero_at - t_err <= sv.config.ramp_down_s + 2e-3
    assert all(o.flags & protocol.DEVICE_ERROR for _, _, o in ticks[1:])
    assert fake.forces[-1] == [0.0, 0.0, 0.0]
    ticks = fly(device, sv, t_err + 0.03, t_err + 8.0, 0.05)
    errors = [(t, r.error) for t, r, _ in ticks]
    if recover_s is None:  # latched until the daemon restarts
        assert all(words in e for _, e in errors)
        assert not any(np.any(o.force) for _, _, o in ticks)
    else:  # clears once the device reported nothing for a while, then ramps back in
        clear_at = next(t for t, e in errors if not e)
        assert clear_at == pytest.approx(t_err + recover_s, abs=0.06)
        assert fake.enabled.count(K.HD_FORCE_OUTPUT) == enables + 1  # force output on again
        assert float(np.linalg.norm(ticks[-1][2].force)) == pytest.approx(1.0, rel=1e-6)


def test_a_short_error_does_not_cut_a_longer_hold(
    fake: FakeOpenHaptics, device: OmniDevice
) -> None:
    def frame(t: float, errors: list[int]) -> str:
        fake.next_frame_errors = errors
        words = device.read(t).reading.error
        device.write(np.zeros(3), t)  # the frame's end collects its errors
        return words

    frame(0.0, [K.HD_WARM_MOTORS, K.HD_EXCEEDED_MAX_VELOCITY])  # two in one frame
    assert frame(2.0, []).startswith("warm motors")  # the velocity's 1 s did not clear it
    frame(4.5, [K.HD_WARM_MOTORS])  # again: the hold starts again
    assert frame(4.5 + omni.WARM_RECOVER_S - 0.1, []).startswith("warm motors")
    assert frame(4.5 + omni.WARM_RECOVER_S, []) == ""


# ---------------------------------------------------------------------- its own scheduler


def _servo_tick(
    dev: OmniDevice, stop: threading.Event, log: list[float]
) -> Callable[[float], None]:
    """A daemon's tick in miniature: read, the servo (ramping out once stop is set), write."""
    sv = servo.Servo(dev.limits, servo.Config(ramp_in_s=0.5))

    def tick(now: float) -> None:
        log.append(now)
        if sv.cmd is None or now - sv.cmd_at > 0.05:
            sv.accept(make_cmd(sv.cmd_seq + 1, now), now)
        if len(log) == 100:
            stop.set()
        if stop.is_set():
            sv.stop()
        s = dev.read(now)
        dev.write(sv.tick(now, s.reading).force, now)

    return tick


def test_run_ticks_from_the_scheduler_and_ends_at_zero_force(
    fake: FakeOpenHaptics, device: OmniDevice
) -> None:
    stop, log = threading.Event(), []
    device.run(_servo_tick(device, stop, log), stop)
    assert fake.priorities == [K.HD_MAX_SCHEDULER_PRIORITY]
    assert len(log) >= 100 and not fake.async_cbs  # the callback unscheduled itself
    assert max(abs(f[2]) for f in fake.forces) > 0.01  # it did push
    assert fake.forces[-1] == [0.0, 0.0, 0.0]
    assert len(log) - 100 <= 5  # the servo's ramp ended it within a tick or two, not the grace
    assert fake.stopped and fake.disabled and not fake.misuse
    device.write(np.ones(3), time.monotonic())  # the daemon's last write after run: nothing sent
    assert fake.forces[-1] == [0.0, 0.0, 0.0]


def test_run_ends_at_zero_even_if_the_tick_keeps_pushing(
    fake: FakeOpenHaptics, device: OmniDevice
) -> None:
    stop, log = threading.Event(), []

    def tick(now: float) -> None:
        log.append(now)
        device.read(now)
        device.write(np.array([0.0, 0.0, 2.0]), now)
        if len(log) == 20:
            stop.set()

    device.run(tick, stop)
    assert fake.forces[-1] == [0.0, 0.0, 0.0] and fake.forces[-2] == [0.0, 0.0, 2.0]
    assert omni.STOP_GRACE_S <= log[-1] - log[19] <= omni.STOP_GRACE_S + 0.25  # a loaded CI
    assert fake.stopped and fake.disabled


def test_a_failing_tick_stops_the_scheduler_at_zero_force(
    fake: FakeOpenHaptics, device: OmniDevice
) -> None:
    def tick(now: float) -> None:
        device.write(np.array([1.0, 0.0, 0.0]), now)
        raise ZeroDivisionError("a bug")

    with pytest.raises(RuntimeError, match=r"servo callback failed.*a bug"):
        device.run(tick, threading.Event())
    assert fake.forces[-1] == [0.0, 0.0, 0.0]
    assert fake.stopped and fake.disabled


def test_a_scheduler_that_never_calls_back_is_a_failure(
    fake: FakeOpenHaptics, device: OmniDevice
) -> None:
    fake.modules["pyOpenHaptics.hd"]._lib_hd.hdScheduleAsynchronous.impl = lambda *args: 0
    with pytest.raises(RuntimeError, match="never ran"):
        device.run(lambda now: None, threading.Event())
    assert fake.stopped and fake.disabled


def test_the_daemon_runs_the_omni_through_its_scheduler(fake: FakeOpenHaptics) -> None:
    from app.device.daemon import Daemon

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as server:  # hears hellos, says nothing
        server.bind(("127.0.0.1", 0))
        d = Daemon(OmniDevice(), server=server.getsockname())
        d.run(seconds=0.15)
    assert d.ticks > 20
    assert fake.forces[-1] == [0.0, 0.0, 0.0]
    assert fake.stopped and fake.disabled and not fake.misuse
