"""The classroom rule of who may fly, and what each browser is called.

The first browser controls the sky (wind, simulation, every kite); a browser that enters the host
code takes control; the controller can hand it to another browser, picked by the name its player
typed (a browser that gave no name is "browser N", N its viser client id, said in each viewer's
language: ブラウザ N for a Japanese one).

The host code is guessed no faster than app.lockout allows: compared in constant time, three
wrong tries lock a browser out for a growing wait, and more than twenty wrong in a minute lock
everyone out. The refusal says how long to wait (:func:`refusal`); each lock-out is told to the
``alarms`` listeners, which the app turns into a notification for the host (:func:`alarm_note`).
"""

from __future__ import annotations

import math
import secrets
import threading
import time
import unicodedata
from collections.abc import Callable
from typing import Any

from app.fight.said import Said
from app.i18n import LANGUAGES, Words, text
from app.lockout import Alarm, Guard, Verdict

NAME_MAX = 24
"""Characters of a browser's name that are kept (a projector row, not an essay)."""


def clean_name(text: str) -> str:
    """A player's name as shown to others: printable characters only, spaces collapsed, at most
    NAME_MAX characters ("" for nothing usable)."""
    keep = "".join(c for c in str(text) if unicodedata.category(c)[0] not in "CZ" or c == " ")
    return " ".join(keep.split())[:NAME_MAX]


class Classroom:
    """Who controls the shared world, and every browser's name.

    host_code: printed at start (6 digits; random if None). clock: s, monotonic (the lock-outs'
    clock; tests pass their own). Thread-safe; ``listeners`` are called (no arguments) after
    every change of controller, membership or name; ``alarms`` with an app.lockout.Alarm when a
    browser (``who``: its client id) or the whole class (``who`` None) is locked out of trying
    host codes.
    """

    def __init__(
        self, host_code: str | None = None, clock: Callable[[], float] = time.monotonic
    ) -> None:
        self.host_code = host_code or f"{secrets.randbelow(10**6):06d}"
        self._lock = threading.Lock()
        self.controller: int | None = None
        self._order: list[int] = []
        self._names: dict[int, str] = {}
        self.listeners: list[Callable[[], None]] = []
        self.guard = Guard(clock)
        self.alarms: list[Callable[[Alarm], None]] = self.guard.listeners

    def join(self, client_id: int) -> None:
        with self._lock:
            self._order.append(client_id)
            if self.controller is None:
                self.controller = client_id
        self._changed()

    def leave(self, client_id: int) -> None:
        with self._lock:
            if client_id in self._order:
                self._order.remove(client_id)
            self._names.pop(client_id, None)
            if self.controller == client_id:
                self.controller = self._order[0] if self._order else None
        self.guard.forget(client_id)
        self._changed()

    def may_control(self, client_id: int | None) -> bool:
        """None is the server itself (a programmatic change), which always may."""
        with self._lock:
            return client_id is None or client_id == self.controller

    def claim(self, client_id: int, code: str) -> Verdict:
        """Browser ``client_id`` enters ``code``: it controls the sky if that is the host code and
        no lock-out stands. The answer is truthy when accepted; a refusal's ``wait_s`` says how
        long this browser must wait (:func:`refusal` says it in words)."""
        verdict = self.guard.check(client_id, code, (self.host_code,))
        if not verdict:
            return verdict
        with self._lock:
            self.controller = client_id
        self._changed()
        return verdict

    def hand_over(self, from_id: int | None, to_id: int) -> bool:
        with self._lock:
            if from_id is not None and from_id != self.controller:
                return False
            if to_id not in self._order:
                return False
            self.controller = to_id
        self._changed()
        return True

    def clients(self) -> list[int]:
        with self._lock:
            return list(self._order)

    # -- names

    def set_name(self, client_id: int, name: str) -> str:
        """Name browser ``client_id`` (cleaned, see :func:`clean_name`); returns the name kept.
        Two browsers may not share a name: a taken one gets " 2", " 3", ... appended."""
        name = clean_name(name)
        with self._lock:
            taken = {n.casefold() for c, n in self._names.items() if c != client_id}
            base, k = name, 2
            while name and name.casefold() in taken:
                suffix = f" {k}"
                name = base[: NAME_MAX - len(suffix)] + suffix
                k += 1
            if name:
                self._names[client_id] = name
            else:
                self._names.pop(client_id, None)
        self._changed()
        return name

    def name(self, client_id: int | None, t: Words | None = None) -> str:
        """What others call browser ``client_id``: the name its player typed, else its default
        name "browser N" (``panel.you.default_name``), or "nobody" for None.

        With ``t`` (app.i18n.Words, the viewer's): in ``t``'s words ("ブラウザ 3"). Without: a
        typed name as it is and a default name as an app.fight.said.Said, whose str is the
        English words and which a caller speaking to several browsers renders for each (the
        fight's scoreboard, app.fight.said.render)."""
        if client_id is None:
            said = Said("panel.you.nobody")
        else:
            with self._lock:
                typed = self._names.get(client_id)
            if typed:
                return typed
            said = Said("panel.you.default_name", n=client_id)
        return said if t is None else said.render(t)

    def find(self, label: str) -> int | None:
        """The client id of the browser shown as ``label`` (by :meth:`name`), or None: a typed
        name first, then a default name in any language ("browser 3", "ブラウザ 3")."""
        ids = self.clients()
        with self._lock:
            typed = {cid: self._names.get(cid) for cid in ids}
        for cid in ids:
            if typed[cid] == label:
                return cid
        for cid in ids:
            if not typed[cid] and any(
                label == text(lang, "panel.you.default_name", n=cid) for lang in LANGUAGES
            ):
                return cid
        return None

    def _changed(self) -> None:
        for cb in list(self.listeners):
            try:
                cb()
            except Exception:
                pass


# --------------------------------------------------------------------------- words


def wait_words(seconds: float, t: Words) -> str:
    """A wait in ``t``'s words: "8 seconds" up to two minutes, then whole minutes (rounded up)."""
    s = max(1, math.ceil(seconds - 1e-9))
    if s < 120:
        return t("classroom.wait.second" if s == 1 else "classroom.wait.seconds", n=s)
    m = math.ceil(s / 60)
    return t("classroom.wait.minutes", n=m)


def refusal(verdict: Verdict, t: Words) -> str:
    """Why a host code was refused, in ``t``'s words, with the wait if there is one."""
    if verdict.wait_s <= 0.0:
        return t("classroom.claim.wrong")
    key = "classroom.claim.wait_everyone" if verdict.everyone else "classroom.claim.wait_browser"
    return t(key, wait=wait_words(verdict.wait_s, t))


def alarm_note(
    alarm: Alarm, t: Words, name_of: Callable[[Any], str], device: bool = False
) -> tuple[str, str]:
    """(title, body) of the host's notification that someone keeps trying codes: the host code
    (``who`` a browser, named by ``name_of``) or, with ``device``, a device pairing code (``who``
    the sender's address)."""
    wait = wait_words(alarm.wait_s, t)
    if alarm.who is None:
        key = "classroom.alarm.devices" if device else "classroom.alarm.everyone"
        return t("classroom.alarm.title"), t(key, tries=alarm.tries, wait=wait)
    key = "classroom.alarm.device" if device else "classroom.alarm.browser"
    who = str(alarm.who) if device else name_of(alarm.who)
    return t("classroom.alarm.title"), t(key, who=who, tries=alarm.tries, wait=wait)
