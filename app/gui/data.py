"""The *Data out* folder of one browser's panel: the class's measurements as spreadsheet files.

What it reads is the recording room (:class:`app.record.history.KiteHistory`, the
``ControlPanel.history`` fed with every published frame): every kite's flight over the last
minutes and each browser's marks.

- *Download data (CSV)*: the flight of this browser's kite (the kite its read-out shows: its own,
  else kite 0) over the last *Minutes* — time, kite, flyer, height, elevation, line tension, hand
  pull, airspeed, wind at the kite, line length, each header with its unit. The host (the browser
  that controls the sky) gets every kite of the class in the same columns, kite after kite: the
  kite and flyer columns tell them apart, and a pupil's file and the teacher's read alike.
- *Mark*: one measurement row now — the kite's figures, the sky's wind speed setting and the
  typed *Note* ("3 m/s") — into the table below and the marks file. *Download marks (CSV)* sends
  this browser's marks (the host: every browser's, with the flyer's name). The marks are a file
  of their own, not a "marked" column in the flight data: a teacher charts them at once (tension
  against wind speed, a handful of rows), where a column would leave 3,000 rows of flight to
  filter first; their time column finds them in the flight file when wanted.

Marks live in the recorder keyed by client id, not in this folder, so a panel rebuilt in another
language (BrowserPanel.set_language) shows the same table. Files are UTF-8 with a byte-order mark
and commas (Excel opens the Japanese headers); headers are in the panel's language. Every word
comes from the ``data`` catalogue (app/i18n/messages/<lang>/data.toml) in ``panel.t``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import viser

from app.gui.folder import PanelFolder
from app.gui.notes import notify
from app.i18n import Words
from app.record import history as rec

if TYPE_CHECKING:
    pass

KEY = "data_"
"""Prefix of this folder's widget keys in the browser panel's handle dict."""
SHOWN_MARKS = 10
"""Marks the on-screen table shows (the newest; the file has them all)."""
#: The on-screen table's figures beside the number, note and wind speed (the file has every one).
TABLE_KEYS = ("tension", "height", "elevation")


def _md(text: str) -> str:
    """A typed text shown literally inside a markdown table cell."""
    out = text.replace("\\", "\\\\")
    for c in "|*_`<>[]#":
        out = out.replace(c, "\\" + c)
    return out


def marks_table(marks: list[rec.Mark], words: Words) -> str:
    """Markdown table of the newest SHOWN_MARKS of ``marks`` (a browser's, in order), in
    ``words``' language; a hint to mark when there are none."""
    if not marks:
        return words("data.table.empty")
    units = {q.key: q for q in rec.QUANTITIES}
    cols = [
        words("data.table.number"),
        words("data.table.note"),
        words("data.csv.header", name=words("data.table.wind"), unit="m/s"),
        *(
            words("data.csv.header", name=words(f"data.table.{k}"), unit=units[k].unit)
            for k in TABLE_KEYS
        ),
    ]
    rows = [
        [
            str(m.number),
            _md(m.note) or "—",
            f"{m.wind_speed:.1f}",
            *(f"{m.value(k):.1f}" for k in TABLE_KEYS),
        ]
        for m in marks[-SHOWN_MARKS:]
    ]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    more = len(marks) - SHOWN_MARKS
    if more > 0:
        lines += ["", words("data.table.more", n=more)]
    return "\n".join(lines)


def stamp() -> str:
    """The local date and time for a file name (20250314-0930)."""
    return time.strftime("%Y%m%d-%H%M%S")


class DataFolder(PanelFolder):
    """The Data out folder of ``panel`` (build it inside that folder), in the panel's language.

    :meth:`refresh` shows the marks table and what a download holds (this browser's kite, or
    every kite for the host); the folder's own buttons call it, and calling it a few times a
    second (BrowserPanel.sync) keeps the "what" line current after a hand-over; it sends only
    what changed.
    """

    KEY = KEY

    def setup(self) -> None:
        owner = self.panel.owner
        self.world = owner.world
        self.classroom = owner.classroom
        self.recorder: rec.KiteHistory = owner.history

    # ------------------------------------------------------------------ layout

    def _build(self) -> None:
        g = self.client.gui
        h = self.h
        t = self.t
        r = self.recorder
        minutes = r.window_s / 60.0
        h["about"] = g.add_markdown(t("data.about", minutes=minutes, rate=r.rate_hz))
        h["what"] = g.add_markdown("")
        h["minutes"] = g.add_slider(
            t("data.minutes"), 1.0, max(1.0, minutes), 1.0, max(1.0, minutes)
        )
        h["download"] = g.add_button(
            t("data.download"), icon=viser.Icon.DOWNLOAD, hint=t("data.download_hint")
        )
        h["note"] = g.add_text(t("data.note"), "", hint=t("data.note_hint"))
        h["mark"] = g.add_button(t("data.mark"), icon=viser.Icon.MAP_PIN, hint=t("data.mark_hint"))
        h["marks"] = g.add_markdown("")
        h["download_marks"] = g.add_button(
            t("data.download_marks"),
            icon=viser.Icon.TABLE_EXPORT,
            hint=t("data.download_marks_hint"),
        )
        h["remove_mark"] = g.add_button(t("data.remove_mark"), icon=viser.Icon.ARROW_BACK_UP)

    def _wire(self) -> None:
        h = self.h
        h["download"].on_click(self._guard(self.download))
        h["mark"].on_click(self._guard(self.mark))
        h["download_marks"].on_click(self._guard(self.download_marks))
        h["remove_mark"].on_click(self._guard(self.remove_mark))

    def _guard(self, fn: Callable[[], Any]) -> Callable[[Any], None]:
        """A callback running ``fn()`` for this browser's own events; an error is a notification."""

        def cb(event: Any) -> None:
            if getattr(event, "client_id", None) is None:
                return  # the server set the widget: not a press
            try:
                fn()
            except Exception as e:  # a callback must never crash viser's pool
                words = self.panel.owner.error_text(e, self.t)
                notify(self.client, self.t("data.note_title"), words, error=True)

        return cb

    # ------------------------------------------------------------------ what it reads

    @property
    def host(self) -> bool:
        """Whether this browser controls the sky (its downloads hold the whole class)."""
        return self.classroom.may_control(self.cid)

    def shown_kite(self) -> int:
        """The index of the kite this browser's read-out shows: its own, else kite 0."""
        index = self.world.own_kite(self.cid)
        n = len(self.world.snapshot().kites)
        return index if index is not None and index < n else 0

    def _name(self, cid: int | None) -> str:
        """What this browser calls browser ``cid`` (a default name in its language)."""
        return self.classroom.name(cid, self.t)

    # ------------------------------------------------------------------ actions

    def flight_csv(self) -> tuple[str, str] | None:
        """(file name, CSV text) of what *Download data* sends now; None if nothing is recorded
        yet."""
        seconds = float(self.h["minutes"].value) * 60.0
        if self.host:
            rows = self.recorder.samples(None, seconds)
            name = f"takoage-class-{stamp()}.csv"
        else:
            index = self.shown_kite()
            view = self.world.snapshot().kites[index]
            rows = self.recorder.samples(view.id, seconds)
            name = f"takoage-kite{index}-{stamp()}.csv"
        if len(rows) == 0:
            return None
        return name, rec.samples_csv(rows, self.t, self._name)

    def download(self) -> None:
        """Send the flight data file to this browser (a notification if there is none yet)."""
        made = self.flight_csv()
        if made is None:
            notify(self.client, self.t("data.note_title"), self.t("data.nothing_yet"))
            return
        name, text = made
        self.client.send_file_download(name, rec.csv_bytes(text), save_immediately=True)

    def mark(self) -> rec.Mark:
        """Mark the shown kite's figures now, with the typed note; returns the mark."""
        snap = self.world.snapshot()
        index = self.shown_kite()
        flyer = self._name(snap.kites[index].owner)
        note = str(self.h["note"].value)
        m = self.recorder.mark(self.cid, snap, index, note, flyer, by=self._name(self.cid))
        self.refresh()
        return m

    def download_marks(self) -> None:
        """Send the marks file (the host's: every browser's marks) to this browser."""
        marks = self.recorder.marks(None if self.host else self.cid)
        if not marks:
            notify(self.client, self.t("data.note_title"), self.t("data.no_marks"))
            return
        name = f"takoage-{'class-' if self.host else ''}marks-{stamp()}.csv"
        self.client.send_file_download(
            name, rec.csv_bytes(rec.marks_csv(marks, self.t)), save_immediately=True
        )

    def remove_mark(self) -> None:
        """Take back this browser's last mark."""
        if self.recorder.remove_last_mark(self.cid) is None:
            notify(self.client, self.t("data.note_title"), self.t("data.no_marks"))
        self.refresh()

    # ------------------------------------------------------------------ refresh

    def refresh(self) -> None:
        """The marks table from the recorder and the line saying what a download holds."""
        t = self.t
        if self.host:
            what = t("data.what_host")
        elif self.world.own_kite(self.cid) is None:
            what = t("data.what_none")
        else:
            what = t("data.what_kite", index=self.shown_kite())
        self._show("what", "content", what)
        self._show("marks", "content", marks_table(self.recorder.marks(self.cid), t))
