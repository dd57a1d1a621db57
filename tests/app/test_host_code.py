"""The host code cannot be guessed by trying: a thousand wrong codes from one browser, or from a
thousand browsers, are all refused; the right one is refused during a lock-out and accepted after
it; the refusal says the wait in words; the host is told (app.lockout, app.gui.classroom), also
when a browser guesses in its panel (app.gui.guards). The clock is the test's own: nothing
sleeps."""

from __future__ import annotations

from typing import Any

import pytest

from app import lockout
from app.gui.classroom import Classroom, alarm_note, refusal, wait_words
from app.i18n import Words
from app.lockout import Alarm
from app.server import App

CODE = "123456"


class Clock:
    """A monotonic clock the test moves (s)."""

    def __init__(self) -> None:
        self.t = 1000.0

    def __call__(self) -> float:
        return self.t


def _wrong(i: int) -> str:
    """The i-th of a spread of wrong six-digit codes."""
    code = f"{(i * 7919 + 1) % 10**6:06d}"
    return "000000" if code == CODE else code


def _room() -> tuple[Classroom, Clock, list[Alarm]]:
    clock = Clock()
    room = Classroom(CODE, clock=clock)
    told: list[Alarm] = []
    room.alarms.append(told.append)
    room.join(1)  # the host
    room.join(2)
    return room, clock, told


def test_a_thousand_wrong_codes_from_one_browser_lock_it_out_for_longer_and_longer() -> None:
    room, clock, told = _room()
    checked, waits = 0, []
    for i in range(1000):
        v = room.claim(2, _wrong(i))
        assert not v
        checked += v.checked
        if v.checked and v.wait_s > 0:
            waits.append(v.wait_s)
        clock.t += 0.05
    assert room.controller == 1
    # 50 s of hammering: three free tries, then 2 + 4 + 8 + 16 s of lock-out, each after one
    # more wrong code; the rest were refused without a look.
    assert waits == [2.0, 4.0, 8.0, 16.0, 32.0][: len(waits)] and len(waits) >= 4
    assert checked == 2 + len(waits) < 10
    # The right code during the lock-out is refused too, and the refusal says the wait.
    v = room.claim(2, CODE)
    assert not v and not v.checked and v.wait_s > 0 and room.controller == 1
    said = refusal(v, Words("en"))
    assert said.startswith("Too many wrong host codes from this browser: try again in ")
    assert said.endswith(("seconds.", "minutes.")), said
    assert "秒" in refusal(v, Words("ja")) or "分" in refusal(v, Words("ja"))
    # After it, the right code is accepted at once.
    clock.t += v.wait_s + 0.01
    assert room.claim(2, CODE) and room.controller == 2
    # Another browser was never locked out by it (below the class-wide limit).
    assert room.guard.wait(1) == 0.0
    # The host heard of each lock-out: who, how many wrong codes in a row, how long.
    assert [a.who for a in told] == [2] * len(waits)
    assert [a.tries for a in told] == list(range(3, 3 + len(waits)))
    title, body = alarm_note(told[0], Words("en"), room.name)
    assert title == "Someone keeps guessing a code"
    assert body == "browser 2 has typed 3 wrong host codes in a row and must wait 2 seconds."


def test_a_thousand_browsers_with_a_wrong_code_each_lock_everyone_out() -> None:
    room, clock, told = _room()
    verdicts = []
    for i in range(1000):  # a script reconnecting under a new client id for every try
        verdicts.append(room.claim(100 + i, _wrong(i)))
        clock.t += 0.01
    assert not any(verdicts) and room.controller == 1
    assert sum(v.checked for v in verdicts) == lockout.OVERALL_TRIES + 1
    assert all(v.everyone for v in verdicts[lockout.OVERALL_TRIES :])
    assert [(a.who, a.tries, a.wait_s) for a in told] == [
        (None, lockout.OVERALL_TRIES + 1, lockout.OVERALL_WAIT_S)
    ]
    # Everyone waits, the right code too, and is told so.
    v = room.claim(2, CODE)
    assert not v and v.everyone and room.controller == 1
    assert refusal(v, Words("en")) == (
        f"Too many wrong host codes in this class: nobody can take control for "
        f"{wait_words(v.wait_s, Words('en'))}."
    )
    clock.t += v.wait_s + 0.01
    assert room.claim(2, CODE) and room.controller == 2
    # Hammering again after the wait locks everyone out twice as long.
    for i in range(lockout.OVERALL_TRIES + 1):
        room.claim(5000 + i, _wrong(i))
    assert told[-1].who is None and told[-1].wait_s == 2 * lockout.OVERALL_WAIT_S
    _, body = alarm_note(told[-1], Words("en"), room.name)
    assert body == "21 wrong host codes within a minute: nobody can take control for 2 minutes."


def test_the_code_is_compared_in_constant_time_and_a_typed_code_is_forgiven(
    monkeypatch: Any,
) -> None:
    seen: list[tuple[bytes, bytes]] = []
    real = lockout.hmac.compare_digest

    def spy(a: bytes, b: bytes) -> bool:
        seen.append((a, b))
        return real(a, b)

    monkeypatch.setattr(lockout.hmac, "compare_digest", spy)
    room, _, _ = _room()
    assert not room.claim(2, "123457")
    assert seen == [(b"123457", CODE.encode())]
    # Spaces round it and full-width digits (a Japanese input method) are the same code.
    assert room.claim(2, " １２３４５６ ") and room.controller == 2
    # An empty box is no guess: refused, not counted.
    for _ in range(10):
        assert not room.claim(1, "")
    assert room.guard.wait(1) == 0.0 and room.claim(1, CODE)


def test_two_typos_cost_nothing_and_a_right_code_clears_the_count() -> None:
    room, _, told = _room()
    for _ in range(3):
        assert not room.claim(2, "000000") and not room.claim(2, "111111")
        assert room.claim(2, CODE).accepted
        room.hand_over(2, 1)
    assert told == []


@pytest.mark.parametrize(
    ("seconds", "en", "ja"),
    [
        (0.2, "1 second", "1秒"),
        (2.0, "2 seconds", "2秒"),
        (59.5, "60 seconds", "60秒"),
        (150.0, "3 minutes", "3分"),
        (900.0, "15 minutes", "15分"),
    ],
)
def test_a_wait_is_said_in_words(seconds: float, en: str, ja: str) -> None:
    assert wait_words(seconds, Words("en")) == en
    assert wait_words(seconds, Words("ja")) == ja


def test_a_browser_guessing_in_the_panel_is_locked_out_and_the_host_is_told(
    app: App, monkeypatch: Any
) -> None:
    from app.gui import guards
    from tests.app.conftest import browser_sets, connect_browsers

    shown: list[tuple[Any, str, str]] = []

    def note(client: Any, title: str, body: str, error: bool = False) -> None:
        shown.append((client, title, body))

    monkeypatch.setattr(guards, "notify", note)
    app.classroom.guard.clock = Clock()  # stands still: the lock-out lasts while the test runs
    host, pupil = connect_browsers(app, 2)
    for i in range(5):
        browser_sets(app, pupil, "code", _wrong(i))
        browser_sets(app, pupil, "take_control", True)
    assert app.classroom.controller == host
    assert app.classroom.guard.wait(pupil) > 0.0
    browser_sets(app, pupil, "code", app.classroom.host_code)
    browser_sets(app, pupil, "take_control", True)
    assert app.classroom.controller == host  # the right code waits too
    # The host's browser alone was told, once, in its words.
    assert [(c.client_id, t) for c, t, _ in shown] == [(host, "Someone keeps guessing a code")]
    assert shown[0][2].startswith(f"browser {pupil} has typed 3 wrong host codes in a row")
