"""The gamepad backend against a fake pygame: ``pygame`` and its submodules replaced in
sys.modules by fakes that record every call, so neither SDL nor a controller is needed."""

from __future__ import annotations

import os
import sys
import types
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from app.device import protocol, servo
from app.device.backends import DeviceUnavailable, gamepad
from app.device.backends.gamepad import GamepadDevice
from tests.device.test_omni import fly, opened

DT = 1e-3
REST = [0.0, 0.0, 0.0, 0.0, -1.0, -1.0]  # sticks centred, triggers released


class PygameError(RuntimeError):
    """pygame.error."""


class FakePad:
    """One controller: its axes and buttons, and every rumble asked of it."""

    def __init__(self) -> None:
        self.axes = list(REST)
        self.buttons = [0] * 11
        self.rumble_ok = True
        self.gone = False  # reading it raises pygame.error
        self.rumbles: list[tuple[float, float, float, int]] = []  # (t, low, high, ms)
        self.stops: list[float] = []
        self.now = 0.0  # the test's clock, stamped on each call

    def joystick(self, index: int) -> Any:
        pad = self

        class Joystick:
            def init(self) -> None:
                pass

            def get_instance_id(self) -> int:
                return 40 + index

            def get_name(self) -> str:
                return "Xbox Series X Controller"

            def get_numaxes(self) -> int:
                return len(pad.axes)

            def get_numbuttons(self) -> int:
                return len(pad.buttons)

            def get_axis(self, i: int) -> float:
                if pad.gone:
                    raise PygameError("Joystick not initialized")
                return pad.axes[i]

            def get_button(self, i: int) -> int:
                if pad.gone:
                    raise PygameError("Joystick not initialized")
                return pad.buttons[i]

            def rumble(self, low: float, high: float, duration: int) -> bool:
                pad.rumbles.append((pad.now, low, high, duration))
                return pad.rumble_ok

            def stop_rumble(self) -> None:
                pad.stops.append(pad.now)

        return Joystick()


class FakePygame:
    """pygame with ``count`` pads plugged in (pad 0 is ``pad``)."""

    def __init__(self, count: int = 1) -> None:
        self.pad = FakePad()
        self.count = count
        self.events: list[Any] = []
        self.calls: list[str] = []
        pg = types.ModuleType("pygame")
        pg.error = PygameError
        pg.JOYDEVICEADDED, pg.JOYDEVICEREMOVED = 1541, 1542
        joystick = types.ModuleType("pygame.joystick")
        joystick.init = lambda: self.calls.append("joystick.init")
        joystick.quit = lambda: self.calls.append("joystick.quit")
        joystick.get_count = lambda: self.count
        joystick.Joystick = self.pad.joystick
        event = types.ModuleType("pygame.event")
        event.get = self._get
        event.pump = lambda: self.calls.append("event.pump")
        display = types.ModuleType("pygame.display")
        display.init = lambda: self.calls.append("display.init")
        display.quit = lambda: self.calls.append("display.quit")
        pg.joystick, pg.event, pg.display = joystick, event, display
        self.modules = {
            "pygame": pg,
            "pygame.joystick": joystick,
            "pygame.event": event,
            "pygame.display": display,
        }

    def _get(self) -> list[Any]:
        self.calls.append("event.get")
        events, self.events = self.events, []
        return events

    def unplug(self) -> None:
        self.pad.gone = True
        self.events.append(types.SimpleNamespace(type=1542, instance_id=40))

    def plug(self) -> None:
        self.pad.gone = False
        self.events.append(types.SimpleNamespace(type=1541, device_index=0))


def _install(monkeypatch: pytest.MonkeyPatch, fake: FakePygame) -> None:
    for name, module in fake.modules.items():
        monkeypatch.setitem(sys.modules, name, module)


@pytest.fixture
def fake(monkeypatch: pytest.MonkeyPatch) -> FakePygame:
    f = FakePygame()
    _install(monkeypatch, f)
    return f


@pytest.fixture
def pad(fake: FakePygame) -> Iterator[GamepadDevice]:
    yield from opened(GamepadDevice())


def hold(dev: GamepadDevice, t0: float, seconds: float) -> list[Any]:
    """Read every DT s from t0 for ``seconds``: the samples."""
    n = round(seconds / DT)
    return [dev.read(t0 + i * DT) for i in range(n + 1)]


# ---------------------------------------------------------------------- open


def test_without_pygame_it_says_pip_install(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "pygame", None)  # an import of it raises ImportError
    with pytest.raises(DeviceUnavailable, match="pip install pygame"):
        GamepadDevice().open()


def test_no_gamepad_is_unavailable(monkeypatch: pytest.MonkeyPatch) -> None:
    fake = FakePygame(count=0)
    _install(monkeypatch, fake)
    with pytest.raises(DeviceUnavailable, match="no gamepad found"):
        GamepadDevice().open()
    assert fake.calls[-2:] == ["joystick.quit", "display.quit"]


def test_open_reads_in_the_background_without_a_window(
    monkeypatch: pytest.MonkeyPatch, fake: FakePygame
) -> None:
    monkeypatch.delenv("SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS", raising=False)
    monkeypatch.delenv("SDL_VIDEODRIVER", raising=False)
    info = GamepadDevice().open()
    assert os.environ["SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS"] == "1"
    assert os.environ["SDL_VIDEODRIVER"] == "dummy"
    assert "joystick.init" in fake.calls
    assert (info.backend, info.model, info.servo_hz) == (
        "gamepad",
        "Xbox Series X Controller",
        1000.0,
    )
    assert info.limits.max_force == gamepad.FULL_RUMBLE == 10.0
    assert (info.limits.workspace_min, info.limits.workspace_max) == (
        (-80.0, -60.0, -35.0),
        (80.0, 60.0, 35.0),
    )


# ---------------------------------------------------------------------- the hand


def test_the_left_stick_is_a_velocity_in_the_device_frame(
    fake: FakePygame, pad: GamepadDevice
) -> None:
    fake.pad.axes[0], fake.pad.axes[1] = 1.0, 0.0  # full right
    s = hold(pad, 0.0, 0.2)[-1]
    np.testing.assert_allclose(s.reading.pos, [gamepad.SPEED * 0.2, 0.0, 0.0], atol=1.0)
    np.testing.assert_allclose(s.reading.vel, [gamepad.SPEED, 0.0, 0.0])
    fake.pad.axes[0], fake.pad.axes[1] = 0.0, -1.0  # up is a negative SDL value: +y up
    s = hold(pad, 0.2, 0.2)[-1]
    assert s.reading.vel[1] == pytest.approx(gamepad.SPEED) and s.reading.pos[1] > 25.0
    fake.pad.axes[1], fake.pad.axes[3] = 0.0, 1.0  # the right stick pulled back: toward the user
    s = hold(pad, 0.4, 0.1)[-1]
    assert s.reading.vel[2] == pytest.approx(gamepad.SPEED) and s.reading.pos[2] > 10.0


def test_the_hand_stays_in_its_box(fake: FakePygame, pad: GamepadDevice) -> None:
    fake.pad.axes[:4] = [-1.0, 1.0, 0.0, -1.0]  # left, down, away: toward the box's corner
    samples = hold(pad, 0.0, 2.0)
    for s in samples:
        assert np.all(s.reading.pos >= pad.lo) and np.all(s.reading.pos <= pad.hi)
    end = samples[-1].reading
    np.testing.assert_allclose(end.pos, [-80.0, -60.0, -35.0])
    np.testing.assert_allclose(end.vel, 0.0)  # at the wall: no velocity into it


def test_a_resting_stick_does_not_walk_the_hand(fake: FakePygame, pad: GamepadDevice) -> None:
    fake.pad.axes[:4] = [0.08, -0.07, 0.0, 0.1]  # drift inside the dead zone
    s = hold(pad, 0.0, 1.0)[-1]
    np.testing.assert_allclose(s.reading.pos, 0.0)
    fake.pad.axes[0] = gamepad.DEAD_ZONE + 0.05  # just past it: slow, not a jump
    s = hold(pad, 1.0, 0.1)[-1]
    assert 0.0 < s.reading.vel[0] < 0.1 * gamepad.SPEED


@given(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0))
def test_the_dead_zone_keeps_direction_and_full_scale(x: float, y: float) -> None:
    v = np.array([x, y])
    out = gamepad.dead_zone(v, gamepad.DEAD_ZONE)
    mag = float(np.linalg.norm(v))
    assert float(np.linalg.norm(out)) <= 1.0 + 1e-12
    if mag <= gamepad.DEAD_ZONE:
        assert not np.any(out)
    else:  # same direction, continuous at the zone's edge
        np.testing.assert_allclose(out * mag, v * float(np.linalg.norm(out)), atol=1e-12)
        assert (
            float(np.linalg.norm(out))
            <= (mag - gamepad.DEAD_ZONE) / (1 - gamepad.DEAD_ZONE) + 1e-12
        )


@pytest.mark.parametrize(
    ("left", "right", "reel"),
    [(-1.0, -1.0, 0.0), (-1.0, 1.0, 1.0), (1.0, -1.0, -1.0), (1.0, 1.0, 0.0), (-1.0, -0.96, 0.0)],
)
def test_the_triggers_reel(
    fake: FakePygame, pad: GamepadDevice, left: float, right: float, reel: float
) -> None:
    fake.pad.axes[4], fake.pad.axes[5] = left, right
    assert pad.read(0.0).reel == pytest.approx(reel)


def test_half_a_trigger_is_half_the_reel(fake: FakePygame, pad: GamepadDevice) -> None:
    fake.pad.axes[5] = 0.0  # the right trigger half in: let out at about half the rate
    assert 0.4 < pad.read(0.0).reel < 0.5


@pytest.mark.parametrize(
    ("button", "bits"), [(0, protocol.TUG), (3, protocol.RECENTRE), (7, protocol.RECENTRE), (1, 0)]
)
def test_buttons(fake: FakePygame, pad: GamepadDevice, button: int, bits: int) -> None:
    fake.pad.buttons[button] = 1
    assert pad.read(0.0).buttons == bits


def test_events_are_pumped_every_few_ms_not_every_tick(
    fake: FakePygame, pad: GamepadDevice
) -> None:
    hold(pad, 0.0, 1.0)
    pumps = fake.calls.count("event.get")
    assert 1.0 / (gamepad.PUMP_S + DT) <= pumps <= 1.0 / gamepad.PUMP_S + 1


def test_an_unknown_layout_is_refused() -> None:
    with pytest.raises(ValueError, match="xbox360"):
        GamepadDevice(layout="n64")


def test_the_xbox360_layout_reads_its_triggers_elsewhere(fake: FakePygame) -> None:
    fake.pad.axes = [0.0, 0.0, -1.0, 0.0, 0.0, 1.0]  # xpad: LT on 2, RT on 5
    d = GamepadDevice(layout="xbox360")
    d.open()
    assert d.read(0.0).reel == pytest.approx(1.0)
    d.close()


# ---------------------------------------------------------------------- rumble


def pull(dev: GamepadDevice, fake: FakePygame, t0: float, seconds: float, newtons: float) -> None:
    """Write a steady pull of ``newtons`` every DT s from t0 for ``seconds``."""
    for i in range(round(seconds / DT)):
        fake.pad.now = t0 + i * DT
        dev.write(np.array([0.0, 0.0, -newtons]), fake.pad.now)


def test_a_steady_pull_only_refreshes_the_rumble(fake: FakePygame, pad: GamepadDevice) -> None:
    pull(pad, fake, 0.0, 1.0, 3.0)  # the line goes taut: a jolt that fades
    before = len(fake.pad.rumbles)
    assert before < 1.0 / gamepad.RUMBLE_GAP  # even the jolt is not a call a tick
    pull(pad, fake, 1.0, 2.0, 3.0)  # 2000 ticks of the same pull
    calls = fake.pad.rumbles[before:]
    refresh = gamepad.RUMBLE_MS / 1000.0 - gamepad.RUMBLE_MARGIN
    assert 2.0 / (gamepad.RUMBLE_MS / 1000.0) <= len(calls) <= 2.0 / refresh + 1
    for _, low, high, ms in calls:
        assert (low, high, ms) == (pytest.approx(0.3), pytest.approx(0.0, abs=0.03), 200)
    times = [t for t, *_ in fake.pad.rumbles]
    # Each effect is renewed before it runs out: the motors never stop under a steady pull.
    assert max(np.diff(times)) < gamepad.RUMBLE_MS / 1000.0
    assert not fake.pad.stops


def test_a_change_of_pull_is_sent_at_once(fake: FakePygame, pad: GamepadDevice) -> None:
    pull(pad, fake, 0.0, 1.0, 3.0)
    n = len(fake.pad.rumbles)
    pull(pad, fake, 1.0, 0.02, 6.0)  # a gust: twice the pull
    t, low, high, _ = fake.pad.rumbles[n]
    assert t - 1.0 <= gamepad.RUMBLE_GAP + 1e-9  # at once, or after the shortest gap
    assert low == pytest.approx(0.6) and high > 0.5
    pull(pad, fake, 1.005, 0.2, 15.0)  # above full rumble: clipped
    assert all(0.0 <= lo <= 1.0 and 0.0 <= hi <= 1.0 for _, lo, hi, _ in fake.pad.rumbles)
    assert fake.pad.rumbles[-1][1] == 1.0


def test_no_force_stops_the_rumble_once(fake: FakePygame, pad: GamepadDevice) -> None:
    pull(pad, fake, 0.0, 0.5, 2.0)
    n = len(fake.pad.rumbles)
    pull(pad, fake, 0.5, 0.5, 0.0)
    assert fake.pad.stops == [0.5] and len(fake.pad.rumbles) == n
    pull(pad, fake, 1.0, DT, 2.0)  # and back: at once
    assert len(fake.pad.rumbles) == n + 1


def test_close_stops_the_rumble(fake: FakePygame) -> None:
    d = GamepadDevice()
    d.open()
    pull(d, fake, 0.0, 0.1, 2.0)
    fake.pad.now = 0.2
    d.close()
    assert fake.pad.stops == [0.2]
    assert fake.calls[-2:] == ["joystick.quit", "display.quit"]
    d.close()  # twice is fine
    assert fake.pad.stops == [0.2]


def test_a_pad_that_cannot_rumble_is_asked_once(fake: FakePygame, pad: GamepadDevice) -> None:
    fake.pad.rumble_ok = False
    for i in range(2000):
        fake.pad.now = i * DT
        pad.write(np.array([0.0, 3.0 * (1 + np.sin(i / 50.0)), 0.0]), fake.pad.now)
    assert len(fake.pad.rumbles) == 1 and not pad.rumble_supported
    assert len(pad.notes) == 1 and "cannot rumble" in pad.notes[0]
    pad.close()
    assert not fake.pad.stops


# ---------------------------------------------------------------------- disconnection


@pytest.mark.parametrize("how", ["removed", "read fails"])
def test_a_disconnected_pad_is_a_device_error(
    fake: FakePygame, pad: GamepadDevice, how: str
) -> None:
    sv = servo.Servo(pad.limits, servo.Config(ramp_in_s=0.5))
    ticks = fly(pad, sv, 0.0, 0.6, 5e-3)
    assert float(np.linalg.norm(ticks[-1][2].force)) == pytest.approx(1.0, rel=1e-6)
    fake.pad.axes[0] = 1.0
    if how == "removed":
        fake.unplug()
    else:
        fake.pad.gone = True  # no event: the next read raises pygame.error
    rumbles = len(fake.pad.rumbles)
    ticks = fly(pad, sv, 0.6, 0.7, DT)
    assert all(r.error == gamepad.DISCONNECTED for _, r, _ in ticks[5:])
    assert not np.any(ticks[-1][2].force)  # the servo ramped the force out
    assert not np.any(ticks[-1][1].vel)  # and the hand stands still
    assert len(fake.pad.rumbles) == rumbles  # nothing is sent to a pad that is gone
    fake.plug()
    ticks = fly(pad, sv, 0.7, 0.72, DT)
    assert ticks[-1][1].error == ""  # plugged in again: taken back
