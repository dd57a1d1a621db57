"""The classroom rule of who may fly, and what each browser is called.

The first browser controls the sky (wind, simulation, every kite); a browser that enters the host
code takes control; the controller can hand it to another browser, picked by the name its player
typed (a browser that gave no name is "browser N", N its viser client id).
"""

from __future__ import annotations

import secrets
import threading
import unicodedata
from collections.abc import Callable

NAME_MAX = 24
"""Characters of a browser's name that are kept (a projector row, not an essay)."""


def clean_name(text: str) -> str:
    """A player's name as shown to others: printable characters only, spaces collapsed, at most
    NAME_MAX characters ("" for nothing usable)."""
    keep = "".join(c for c in str(text) if unicodedata.category(c)[0] not in "CZ" or c == " ")
    return " ".join(keep.split())[:NAME_MAX]


class Classroom:
    """Who controls the shared world, and every browser's name.

    host_code: printed at start (6 digits; random if None). Thread-safe; ``listeners`` are called
    (no arguments) after every change of controller, membership or name.
    """

    def __init__(self, host_code: str | None = None) -> None:
        self.host_code = host_code or f"{secrets.randbelow(10**6):06d}"
        self._lock = threading.Lock()
        self.controller: int | None = None
        self._order: list[int] = []
        self._names: dict[int, str] = {}
        self.listeners: list[Callable[[], None]] = []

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
        self._changed()

    def may_control(self, client_id: int | None) -> bool:
        """None is the server itself (a programmatic change), which always may."""
        with self._lock:
            return client_id is None or client_id == self.controller

    def claim(self, client_id: int, code: str) -> bool:
        if code.strip() != self.host_code:
            return False
        with self._lock:
            self.controller = client_id
        self._changed()
        return True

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

    def name(self, client_id: int | None) -> str:
        """What others call browser ``client_id``: its name, or "browser N"."""
        if client_id is None:
            return "nobody"
        with self._lock:
            return self._names.get(client_id) or f"browser {client_id}"

    def find(self, label: str) -> int | None:
        """The client id of the browser shown as ``label`` (by :meth:`name`), or None."""
        for cid in self.clients():
            if self.name(cid) == label:
                return cid
        return None

    def _changed(self) -> None:
        for cb in list(self.listeners):
            try:
                cb()
            except Exception:
                pass
