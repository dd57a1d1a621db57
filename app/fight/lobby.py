"""The fight's lobby: who plays (a name and a kite of their own) and who watches.

Pure over :class:`app.world.World` (no viser): a browser that joins as a player gives a name and
gets a kite — the one it already flies (the classroom's controller flies kite 0), else a free kite
nobody steers, else a new one launched for it (``World.add_kite(owner=…)``, whose flyer stands
``LAUNCH_SPACING`` m from the others across the wind). A spectator watches without a kite. Leaving
(Watch, or the browser going) removes a kite the lobby launched for the player and frees one it
took; the sky's last kite is never removed (``World.remove_kite`` refuses it), only freed.

Who may steer a kite is the world's rule (``World._may_steer``: every set_hand, reel, tug, relaunch
and configure carries ``by=client_id``); the lobby only decides who owns which kite.

Names: trimmed, inner spaces collapsed, at most :data:`NAME_MAX` characters, printable, and unique
among the players (case-insensitively); a bad one is refused with a message that says why.
"""

from __future__ import annotations

import threading
import unicodedata
from collections.abc import Iterable
from dataclasses import dataclass

from app.fight.said import Said
from app.world import MAX_KITES, HandMarker, World
from physics import message

NAME_MAX = 24
"""Characters in a fighter's name (a scoreboard row on a projector; the classroom's limit too)."""


class LobbyError(ValueError):
    """A join the lobby refuses: the message (a :class:`app.fight.said.Said`) is for the
    player."""


@dataclass(frozen=True)
class Player:
    """One player: client_id the browser's viser id; name as shown; kite_id the stable slot id of
    its kite (app.world.KiteView.id); launched: the lobby launched that kite for it (leaving
    removes it) rather than the player already flying it or taking a free one (leaving frees it).
    """

    client_id: int
    name: str
    kite_id: int
    launched: bool


def check_name(text: str, taken: Iterable[str] = ()) -> str:
    """A fighter's name as shown: ``text`` trimmed with inner spaces collapsed. LobbyError when it
    is empty, longer than NAME_MAX characters, holds control or invisible characters, or is one of
    ``taken`` (case-insensitively)."""
    name = " ".join(str(text).split())
    if not name:
        raise LobbyError(Said("fight.lobby.name_empty"))
    if len(name) > NAME_MAX:
        raise LobbyError(Said("fight.lobby.name_long", length=len(name), max=NAME_MAX))
    if any(unicodedata.category(c)[0] in "CZ" and c != " " for c in name):
        raise LobbyError(Said("fight.lobby.name_chars"))
    if name.casefold() in {t.casefold() for t in taken}:
        raise LobbyError(Said("fight.lobby.name_taken", name=name))
    return name


class Lobby:
    """Players and spectators of the fight in ``world``. New kites are ``preset`` on
    ``line_length`` m of line. Thread-safe."""

    def __init__(self, world: World, preset: str = "rectangular", line_length: float = 30.0):
        self.world = world
        self.preset = preset
        self.line_length = float(line_length)
        self._lock = threading.RLock()
        self._players: dict[int, Player] = {}
        self._spectators: set[int] = set()
        #: Kites the lobby must not hand to a joining player (slot id -> who steers it, e.g. a
        #: computer opponent: "computer 1 (hard)", a Said shown in each browser's language).
        self.reserved: dict[int, str] = {}

    # ------------------------------------------------------------------ who is who

    def player(self, client_id: int) -> Player | None:
        with self._lock:
            return self._players.get(client_id)

    def players(self) -> list[Player]:
        with self._lock:
            return list(self._players.values())

    def spectators(self) -> set[int]:
        with self._lock:
            return set(self._spectators)

    def name_of_kite(self, kite_id: int) -> str | None:
        """The player's (or reserved kite's) name for the kite with stable id ``kite_id``."""
        with self._lock:
            for p in self._players.values():
                if p.kite_id == kite_id:
                    return p.name
            return self.reserved.get(kite_id)

    def kite_index(self, client_id: int) -> int | None:
        """The index now of player ``client_id``'s kite, or None."""
        p = self.player(client_id)
        return None if p is None else self._index_of(p.kite_id)

    def _index_of(self, kite_id: int) -> int | None:
        return next((v.index for v in self.world.snapshot().kites if v.id == kite_id), None)

    # ------------------------------------------------------------------ joining and leaving

    def join(self, client_id: int, name: str, also_taken: Iterable[str] = ()) -> Player:
        """Browser ``client_id`` plays as ``name`` (checked: :func:`check_name`, unique among the
        players and ``also_taken``); returns its Player. A player joining again is renamed and
        keeps its kite. LobbyError for a bad name or a full sky (MAX_KITES kites)."""
        with self._lock:
            others = [p.name for c, p in self._players.items() if c != client_id]
            name = check_name(name, [*others, *also_taken, *self.reserved.values()])
            old = self._players.get(client_id)
            if old is not None and self._index_of(old.kite_id) is not None:
                player = Player(client_id, name, old.kite_id, old.launched)
            else:
                player = self._kite_for(client_id, name)
            self._players[client_id] = player
            self._spectators.discard(client_id)
            return player

    def _kite_for(self, client_id: int, name: str) -> Player:
        """A kite for a new player: the one it flies, a free one, or a new one."""
        w = self.world
        own = w.own_kite(client_id)
        snap = w.snapshot()
        if own is not None and own < len(snap.kites):
            return Player(client_id, name, snap.kites[own].id, launched=False)
        busy = {p.kite_id for p in self._players.values()} | set(self.reserved)
        for v in snap.kites:
            if v.owner is None and v.source == HandMarker.name and v.id not in busy:
                try:
                    w.take_kite(v.index, client_id)
                except (PermissionError, ValueError):  # taken or removed meanwhile: look on
                    continue
                return Player(client_id, name, v.id, launched=False)
        full = Said("fight.lobby.full", max=MAX_KITES)
        if w.n_kites >= MAX_KITES:
            raise LobbyError(full)
        try:
            index = w.add_kite(self.preset, line_length=self.line_length, owner=client_id)
        except ValueError as e:  # another browser filled the last place first
            raise LobbyError(full if w.n_kites >= MAX_KITES else message.of(e)) from e
        return Player(client_id, name, w.snapshot().kites[index].id, launched=True)

    def watch(self, client_id: int) -> str:
        """Browser ``client_id`` watches (leaving the fight first if it played); returns what
        became of its kite, in words (a Said)."""
        with self._lock:
            said = self.leave(client_id)
            self._spectators.add(client_id)
        return said or Said("fight.lobby.watch")

    def leave(self, client_id: int) -> str:
        """Browser ``client_id`` leaves the fight (it has gone, or watches now): a kite launched
        for it comes down, one it took is freed (the sky's last kite only freed). Returns what
        happened, in words (a Said; "" if it did not play)."""
        with self._lock:
            self._spectators.discard(client_id)
            p = self._players.pop(client_id, None)
            if p is None:
                return ""
            index = self._index_of(p.kite_id)
            if index is None:
                return Said("fight.lobby.gone")
            if p.launched:
                try:
                    self.world.remove_kite(index)
                    return Said("fight.lobby.came_down", index=index)
                except ValueError:  # the last kite stays in the sky
                    pass
            if self.world.owner(index) == client_id:
                self.world.set_owner(index, None)
            return Said("fight.lobby.freed", index=index)

    def forget_missing(self) -> list[int]:
        """Drop players whose kite is no longer in the sky (the host removed it) to spectators;
        returns their client ids."""
        ids = {v.id for v in self.world.snapshot().kites}
        with self._lock:
            gone = [c for c, p in self._players.items() if p.kite_id not in ids]
            for c in gone:
                del self._players[c]
                self._spectators.add(c)
            for kid in [k for k in self.reserved if k not in ids]:
                del self.reserved[kid]
        return gone
