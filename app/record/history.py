"""Every kite's flight over the last minutes, each browser's marked measurements, and their CSV.

:class:`KiteHistory` is fed every world snapshot the app publishes (``KiteHistory.add``, from
``ControlPanel.on_frame``) and keeps one sample of every kite at most ``rate_hz`` times per
simulated second (not every frame: a frame rate is the browser's business, a sample rate is the
measurement's), ``window_s`` seconds back, in one fixed numpy ring per kite: memory does not grow
with the session. Time is the *recording clock*: the simulated time, carried on across a sky
reset (which restarts the world's clock at 0), so a file's times never run backwards. A paused
sky adds no samples; in slow motion a sample is still every 1/rate_hz simulated seconds.

A *mark* is one measurement row a pupil asks for (the tension at 3, 6, 9 m/s): the current values
of a kite, the sky's wind speed setting and the pupil's note, kept per browser (client id) here,
outside any panel, so a panel rebuilt in another language shows the same marks.

:func:`samples_csv` and :func:`marks_csv` write them as CSV text with the headers in a browser's
language and units in every header ("line tension (N)", "糸の張力 (N)"); :func:`csv_bytes` makes
the file a spreadsheet opens: UTF-8 with a byte-order mark (Excel reads Japanese headers then),
commas, CRLF rows, a point as the decimal sign whatever the language.

What is recorded is declared once, in :data:`QUANTITIES` (column, unit, digits, how it is read off
an :class:`app.world.KiteView`); the ring's columns, the marks and both files follow that table.
"""

from __future__ import annotations

import csv
import io
import math
import threading
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from app.i18n import Words
from app.record.sampling import sampling

if TYPE_CHECKING:
    from app.world import KiteView, Snapshot

WINDOW_S = 300.0
"""s of flight kept per kite (the last 5 minutes)."""
RATE_HZ = 10.0
"""Samples per simulated second."""
MAX_KITES = 32
"""Kites with a history at once: more than a sky holds (app.world.MAX_KITES), so a removed kite's
flight stays downloadable until it leaves the window or this many newer kites push it out."""
MAX_MARKS = 200
"""Marks kept per browser (the oldest go first)."""
MAX_BROWSERS = 100
"""Browsers whose marks are kept (a reload is a new browser: the longest silent go first)."""
NOTE_MAX = 60
"""Characters of a mark's note that are kept."""


@dataclass(frozen=True)
class Quantity:
    """One recorded figure of a kite. key: its column (and catalogue key ``data.csv.<key>``);
    unit: SI symbol written in the header; digits: decimals written; of: its value from a
    KiteView."""

    key: str
    unit: str
    digits: int
    of: Callable[[KiteView], float]


QUANTITIES: tuple[Quantity, ...] = (
    Quantity("height", "m", 3, lambda v: float(v.pos[2])),
    Quantity("elevation", "°", 2, lambda v: float(v.elevation_deg)),
    Quantity("tension", "N", 3, lambda v: float(v.tension)),
    Quantity("hand_pull", "N", 3, lambda v: float(np.linalg.norm(v.feedback))),
    Quantity("airspeed", "m/s", 3, lambda v: float(v.airspeed)),
    Quantity("wind", "m/s", 3, lambda v: float(np.linalg.norm(v.wind_at_kite))),
    Quantity("line_length", "m", 3, lambda v: float(v.line_length)),
)
"""What is recorded of each kite: height (m, the CG's z), elevation (°), line tension (N), hand
pull (N, |feedback| = βF·line pull on the hand), airspeed (m/s), wind at the kite (m/s, its
speed), line length (m, the line out)."""

COLUMNS: tuple[str, ...] = ("time", "kite", "owner", *(q.key for q in QUANTITIES))
"""The columns of :meth:`KiteHistory.samples`: time s (recording clock), kite (its index in the
sky at that time), owner (client id of its flyer then, -1 for none), then QUANTITIES."""
TIME, KITE, OWNER = 0, 1, 2
FIRST = 3
"""Column of QUANTITIES[0] in a samples array."""
TIME_DIGITS = 3


@dataclass(frozen=True)
class Mark:
    """One marked measurement of browser ``cid``.

    number: 1, 2, … in that browser's marks. time s: the recording clock. note: the pupil's label
    ("3 m/s"); by: the marking browser's name. kite: the kite's index; flyer: its flyer's name,
    both when marked (a spectator may mark another's kite). wind_speed m/s: the sky's wind speed
    setting. values: the kite's QUANTITIES, in that order.
    """

    cid: int
    number: int
    time: float
    note: str
    by: str
    kite: int
    flyer: str
    wind_speed: float
    values: tuple[float, ...]

    def value(self, key: str) -> float:
        """The recorded figure ``key`` (a Quantity key: "tension" …) in its unit."""
        return self.values[[q.key for q in QUANTITIES].index(key)]


class _Ring:
    """One kite's samples: a fixed (capacity, len(COLUMNS)) array written round."""

    __slots__ = ("count", "data")

    def __init__(self, capacity: int) -> None:
        self.data = np.full((capacity, len(COLUMNS)), np.nan)
        self.count = 0  # samples ever written

    def append(self, row: np.ndarray) -> None:
        self.data[self.count % len(self.data)] = row
        self.count += 1

    @property
    def last_time(self) -> float:
        return float(self.data[(self.count - 1) % len(self.data), TIME])

    def rows(self) -> np.ndarray:
        """Its samples, oldest first: a (n, len(COLUMNS)) copy."""
        cap = len(self.data)
        if self.count <= cap:
            return self.data[: self.count].copy()
        k = self.count % cap
        return np.concatenate((self.data[k:], self.data[:k]))


class KiteHistory:
    """Every kite's last ``window_s`` s at ``rate_hz`` samples per simulated second, by kite id,
    and each browser's marks. Thread-safe: the publishing thread adds, GUI callbacks read."""

    def __init__(self, window_s: float = WINDOW_S, rate_hz: float = RATE_HZ) -> None:
        self.window_s, self.rate_hz, self.period, self.capacity = sampling(window_s, rate_hz)
        self._lock = threading.Lock()
        self._rings: dict[int, _Ring] = {}
        self._clock = 0.0
        self._last_t: float | None = None
        self._offset = 0.0  # s added to the world's clock: the time before its resets
        self._next = -math.inf  # recording clock of the next sample
        self._marks: dict[int, list[Mark]] = {}

    # ------------------------------------------------------------------ samples

    @property
    def clock(self) -> float:
        """s: the recording clock of the last snapshot added."""
        with self._lock:
            return self._clock

    def _clock_of(self, t: float) -> float:
        """The recording clock of world time ``t`` s (lock held)."""
        return t + self._offset

    def add(self, snap: Snapshot) -> bool:
        """Take a sample of every kite of ``snap`` if one is due; whether it took one."""
        t = float(snap.t)
        with self._lock:
            if self._last_t is not None and t < self._last_t:
                self._offset += self._last_t - t  # the sky was reset: its clock restarted
            self._last_t = t
            clock = self._clock = self._clock_of(t)
            if clock < self._next:
                return False
            # On the rate's grid while frames come faster; one sample per frame when they come
            # slower (never a burst to catch up).
            nxt = self._next + self.period
            self._next = nxt if nxt > clock else clock + self.period
            for view in snap.kites:
                row = np.empty(len(COLUMNS))
                row[TIME] = clock
                row[KITE] = view.index
                row[OWNER] = -1 if view.owner is None else view.owner
                row[FIRST:] = [q.of(view) for q in QUANTITIES]
                ring = self._rings.get(view.id)
                if ring is None:
                    ring = self._rings[view.id] = self._new_ring()
                ring.append(row)
            # A kite gone from the sky is forgotten once its last sample leaves the window.
            for kid in [k for k, r in self._rings.items() if r.last_time < clock - self.window_s]:
                del self._rings[kid]
            return True

    def _new_ring(self) -> _Ring:
        if len(self._rings) >= MAX_KITES:  # the kite heard from longest ago makes room
            del self._rings[min(self._rings, key=lambda k: self._rings[k].last_time)]
        return _Ring(self.capacity)

    def kite_ids(self) -> list[int]:
        """The ids (KiteView.id) of the kites with samples, in increasing order."""
        with self._lock:
            return sorted(self._rings)

    def samples(self, kite_id: int | None = None, seconds: float | None = None) -> np.ndarray:
        """(n, len(COLUMNS)) samples (COLUMNS' order) of kite ``kite_id`` (None: every kite's,
        kite by kite in id order), oldest first, of the last ``seconds`` s (None: the window).
        An unknown kite has none: shape (0, len(COLUMNS))."""
        with self._lock:
            ids = sorted(self._rings) if kite_id is None else [kite_id]
            parts = [self._rings[k].rows() for k in ids if k in self._rings]
            span = self.window_s if seconds is None else min(float(seconds), self.window_s)
            since = self._clock - span
        rows = np.concatenate(parts) if parts else np.empty((0, len(COLUMNS)))
        return rows[rows[:, TIME] >= since - 1e-9]

    def seconds_recorded(self, kite_id: int) -> float:
        """s of kite ``kite_id``'s flight held now (0 for none)."""
        rows = self.samples(kite_id)
        return float(rows[-1, TIME] - rows[0, TIME]) if len(rows) else 0.0

    @property
    def nbytes(self) -> int:
        """Bytes the sample rings hold (at most MAX_KITES × capacity × len(COLUMNS) × 8)."""
        with self._lock:
            return sum(r.data.nbytes for r in self._rings.values())

    # ------------------------------------------------------------------ marks

    def mark(
        self, cid: int, snap: Snapshot, index: int, note: str, flyer: str, by: str = ""
    ) -> Mark:
        """Browser ``cid`` (called ``by``) marks kite ``index`` of ``snap`` now, with its
        ``note`` (cleaned, at most NOTE_MAX characters) and the kite's flyer's name; returns the
        new mark. IndexError: no such kite."""
        view = snap.kites[index]
        with self._lock:
            kept = self._marks.pop(cid, [])
            self._marks[cid] = kept  # the browser heard from last goes to the end
            m = Mark(
                cid=cid,
                number=kept[-1].number + 1 if kept else 1,
                time=self._clock_of(float(snap.t)),
                note=clean_note(note),
                by=str(by),
                kite=int(view.index),
                flyer=str(flyer),
                wind_speed=float(snap.settings.wind_speed),
                values=tuple(q.of(view) for q in QUANTITIES),
            )
            kept.append(m)
            del kept[:-MAX_MARKS]
            while len(self._marks) > MAX_BROWSERS:
                del self._marks[next(iter(self._marks))]
            return m

    def marks(self, cid: int | None = None) -> list[Mark]:
        """Browser ``cid``'s marks in order (None: every browser's, by time)."""
        with self._lock:
            if cid is not None:
                return list(self._marks.get(cid, ()))
            every = [m for kept in self._marks.values() for m in kept]
        return sorted(every, key=lambda m: (m.time, m.cid, m.number))

    def remove_last_mark(self, cid: int) -> Mark | None:
        """Take back browser ``cid``'s last mark; the mark removed, or None if it had none."""
        with self._lock:
            kept = self._marks.get(cid)
            return kept.pop() if kept else None


def clean_note(text: str) -> str:
    """A note as kept: printable characters, spaces collapsed, at most NOTE_MAX characters."""
    return " ".join("".join(c if c.isprintable() else " " for c in str(text)).split())[:NOTE_MAX]


# ---------------------------------------------------------------------------- CSV


def _header(words: Words, key: str, unit: str | None = None) -> str:
    name = words(f"data.csv.{key}")
    return name if unit is None else words("data.csv.header", name=name, unit=unit)


def _number(x: float, digits: int) -> str:
    """A figure as a spreadsheet reads it (a point as decimal sign; an empty cell if unknown)."""
    return f"{x:.{digits}f}" if math.isfinite(x) else ""


def _text(s: str) -> str:
    """A typed text (a note, a name) that a spreadsheet shows as text, never runs as a formula."""
    return "'" + s if s[:1] in ("=", "+", "-", "@") else s


def _write(header: Sequence[str], rows: Iterable[Sequence[str]]) -> str:
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\r\n")
    w.writerow(header)
    w.writerows(rows)
    return out.getvalue()


def samples_header(words: Words) -> list[str]:
    """The header of :func:`samples_csv` in ``words``' language."""
    return [
        _header(words, "time", "s"),
        _header(words, "kite"),
        _header(words, "flyer"),
        *(_header(words, q.key, q.unit) for q in QUANTITIES),
    ]


def samples_csv(rows: np.ndarray, words: Words, name_of: Callable[[int | None], str]) -> str:
    """CSV text of ``rows`` (samples, (n, len(COLUMNS)), as :meth:`KiteHistory.samples` gives
    them): time (s), kite, flyer (``name_of(client id)``, the catalogue's word for nobody),
    then every QUANTITIES figure with its unit; headers in ``words``' language."""
    nobody = words("data.csv.nobody")
    names: dict[int, str] = {}

    def flyer(owner: float) -> str:
        cid = int(owner)
        if cid not in names:
            names[cid] = nobody if cid < 0 else _text(str(name_of(cid)))
        return names[cid]

    body = (
        [
            _number(r[TIME], TIME_DIGITS),
            str(int(r[KITE])),
            flyer(r[OWNER]),
            *(_number(r[FIRST + i], q.digits) for i, q in enumerate(QUANTITIES)),
        ]
        for r in rows
    )
    return _write(samples_header(words), body)


def marks_header(words: Words) -> list[str]:
    """The header of :func:`marks_csv` in ``words``' language."""
    return [
        _header(words, "mark"),
        _header(words, "note"),
        _header(words, "by"),
        _header(words, "time", "s"),
        _header(words, "kite"),
        _header(words, "flyer"),
        _header(words, "wind_speed", "m/s"),
        *(_header(words, q.key, q.unit) for q in QUANTITIES),
    ]


def marks_csv(marks: Sequence[Mark], words: Words) -> str:
    """CSV text of ``marks``, one row each: its number, note, who marked it, time (s), kite,
    flyer, the sky's wind speed (m/s), then every QUANTITIES figure with its unit; headers in
    ``words``' language."""
    body = (
        [
            str(m.number),
            _text(m.note),
            _text(m.by),
            _number(m.time, TIME_DIGITS),
            str(m.kite),
            _text(m.flyer),
            _number(m.wind_speed, 2),
            *(_number(v, q.digits) for v, q in zip(m.values, QUANTITIES, strict=True)),
        ]
        for m in marks
    )
    return _write(marks_header(words), body)


def csv_bytes(text: str) -> bytes:
    """A CSV file's bytes: UTF-8 with a byte-order mark, which Excel needs to read UTF-8."""
    return text.encode("utf-8-sig")


__all__ = [
    "COLUMNS",
    "QUANTITIES",
    "KiteHistory",
    "Mark",
    "Quantity",
    "clean_note",
    "csv_bytes",
    "marks_csv",
    "marks_header",
    "samples_csv",
    "samples_header",
]
