"""Guessing a six-digit code: wrong tries are limited per guesser and overall, with a growing wait.

Six digits are a million codes; a script that may try as fast as it likes finds one in minutes.
A :class:`Guard` compares a code in constant time (``hmac.compare_digest``, against every code it
is given, so the time says neither how much of a code was right nor which one matched) and counts
wrong tries:

- per guesser (a browser's client id, a device's address): after :data:`TRIES` wrong tries in a
  row (two typos cost nothing) that guesser is locked out for :data:`FIRST_WAIT_S` s, and after
  each further wrong one for twice as long as before (2, 4, 8 … s, at most :data:`MAX_WAIT_S`);
  a right code clears its count;
- overall: more than :data:`OVERALL_TRIES` wrong tries within :data:`WINDOW_S` s (many browsers,
  or one reconnecting under new ids) lock *everyone* out for :data:`OVERALL_WAIT_S` s, doubled
  with each such lock-out in a row.

A try during a lock-out is refused without looking at the code, so even the right code waits; it
does not count as a wrong try, nor does an empty one (a button pressed before typing). Each
lock-out is told to the ``listeners`` (an :class:`Alarm`): the app tells the host that someone
keeps trying.

Pure: no viser, no sockets; the clock is injected (s, monotonic). Thread-safe.
"""

from __future__ import annotations

import hmac
import math
import threading
import time
import unicodedata
from collections import deque
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass

TRIES = 3
"""Wrong tries in a row after which a guesser is locked out (the third wrong one locks)."""
FIRST_WAIT_S = 2.0
"""s: a guesser's first lock-out (after its third wrong try), doubled with each wrong one after."""
MAX_WAIT_S = 900.0
"""s: the longest lock-out (a guesser's or everyone's): a class is never shut out for long."""
WINDOW_S = 60.0
"""s: the window over which wrong tries are counted overall."""
OVERALL_TRIES = 20
"""Wrong tries within WINDOW_S allowed overall; one more locks everyone out."""
OVERALL_WAIT_S = 60.0
"""s: everyone's first lock-out, doubled with each one that follows within MAX_WAIT_S of the
last one's end."""
FORGET_S = 3600.0
"""s after its last wrong try that a guesser's count is forgotten."""


def normalize(code: str) -> str:
    """A typed code as compared: NFKC (full-width digits from a Japanese input method become
    ASCII) and without surrounding spaces."""
    return unicodedata.normalize("NFKC", str(code)).strip()


@dataclass(frozen=True)
class Verdict:
    """The answer to one try. accepted: the code was right (and no lock-out stood). match: the
    index of the code given among the codes compared (None unless accepted). wait_s: s before
    this guesser may try again (0: at once). everyone: the wait is the overall lock-out.
    checked: the code was compared (False: refused unseen, during a lock-out). Truthy when
    accepted."""

    accepted: bool
    match: int | None = None
    wait_s: float = 0.0
    everyone: bool = False
    checked: bool = True

    def __bool__(self) -> bool:
        return self.accepted


@dataclass(frozen=True)
class Alarm:
    """A lock-out has just begun. who: the guesser (None: everyone, the overall limit). tries: its
    wrong tries in a row (overall: within WINDOW_S). wait_s: s the lock-out lasts."""

    who: Hashable | None
    tries: int
    wait_s: float


@dataclass
class _Guesser:
    wrong: int = 0
    until: float = -math.inf  # s clock: locked out before this
    last: float = -math.inf  # s clock: its last wrong try


class Guard:
    """Tries of codes, limited per guesser and overall (see the module docstring). clock: s,
    monotonic; the other arguments default to the module's constants. ``listeners`` are called
    with an :class:`Alarm` (outside the lock; an exception in one is ignored)."""

    def __init__(
        self,
        clock: Callable[[], float] = time.monotonic,
        tries: int = TRIES,
        first_wait_s: float = FIRST_WAIT_S,
        max_wait_s: float = MAX_WAIT_S,
        window_s: float = WINDOW_S,
        overall_tries: int = OVERALL_TRIES,
        overall_wait_s: float = OVERALL_WAIT_S,
    ) -> None:
        self.clock = clock
        self.tries = int(tries)
        self.first_wait_s = float(first_wait_s)
        self.max_wait_s = float(max_wait_s)
        self.window_s = float(window_s)
        self.overall_tries = int(overall_tries)
        self.overall_wait_s = float(overall_wait_s)
        self.listeners: list[Callable[[Alarm], None]] = []
        self._lock = threading.Lock()
        self._guessers: dict[Hashable, _Guesser] = {}
        self._recent: deque[float] = deque()  # s clock of the wrong tries within window_s
        self._until = -math.inf  # s clock: everyone is locked out before this
        self._level = 0  # overall lock-outs in a row

    def check(self, who: Hashable, code: str, codes: Sequence[str]) -> Verdict:
        """Guesser ``who`` tries ``code`` (normalized: :func:`normalize`) against ``codes``."""
        now = self.clock()
        given = normalize(code).encode("utf-8")
        alarm: Alarm | None = None
        with self._lock:
            if now < self._until:
                return Verdict(False, wait_s=self._until - now, everyone=True, checked=False)
            g = self._guessers.get(who)
            if g is not None and now < g.until:
                return Verdict(False, wait_s=g.until - now, checked=False)
            if not given:
                return Verdict(False)
            match = None
            for i, c in enumerate(codes):  # every code, right or not: no early way out
                if hmac.compare_digest(given, normalize(c).encode("utf-8")) and match is None:
                    match = i
            if match is not None:
                self._guessers.pop(who, None)
                return Verdict(True, match=match)
            verdict, alarm = self._wrong(who, now)
        if alarm is not None:
            for cb in list(self.listeners):
                try:
                    cb(alarm)
                except Exception:  # a listener's failure must not decide the try
                    pass
        return verdict

    def _wrong(self, who: Hashable, now: float) -> tuple[Verdict, Alarm | None]:
        """Count a wrong try of ``who`` at ``now`` (under the lock)."""
        self._forget(now)
        g = self._guessers.setdefault(who, _Guesser())
        g.wrong += 1
        g.last = now
        self._recent.append(now)
        if len(self._recent) > self.overall_tries:
            if now - self._until > self.max_wait_s:  # a quiet spell since the last one
                self._level = 0
            wait = min(self.overall_wait_s * 2.0**self._level, self.max_wait_s)
            self._level += 1
            self._until = now + wait
            tries = len(self._recent)
            self._recent.clear()  # after the wait, another OVERALL_TRIES + 1 lock again
            return Verdict(False, wait_s=wait, everyone=True), Alarm(None, tries, wait)
        if g.wrong >= self.tries:
            n = g.wrong - self.tries
            wait = min(self.first_wait_s * 2.0 ** min(n, 60), self.max_wait_s)
            g.until = now + wait
            return Verdict(False, wait_s=wait), Alarm(who, g.wrong, wait)
        return Verdict(False), None

    def _forget(self, now: float) -> None:
        """Drop wrong tries older than the window, and guessers quiet for FORGET_S."""
        while self._recent and now - self._recent[0] > self.window_s:
            self._recent.popleft()
        stale = [w for w, g in self._guessers.items() if now - g.last > FORGET_S]
        for w in stale:
            del self._guessers[w]

    def wait(self, who: Hashable) -> float:
        """s before ``who`` may try again (0: now)."""
        now = self.clock()
        with self._lock:
            g = self._guessers.get(who)
            mine = g.until - now if g is not None else 0.0
            return max(0.0, self._until - now, mine)

    def forget(self, who: Hashable) -> None:
        """Forget guesser ``who`` (it has gone: a browser that left). The overall count keeps
        its tries, so leaving and coming back under a new id gains nothing."""
        with self._lock:
            self._guessers.pop(who, None)


__all__ = ["Alarm", "Guard", "Verdict", "normalize"]
