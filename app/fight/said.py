"""What the fight says, as data: a message's catalogue key and its values (app.i18n), put into
words for each browser in that browser's language when it is shown.

The lobby and the scoreboard speak to every browser at once (a cut, a round's winner, a kite's
status), so they return a :class:`Said` rather than words in one language. A Said is a ``str``
too — its English text — so logs, the CLI and tests read it as before; ``render(words)`` gives it
in a browser's language (``words``: an app.i18n.Words, or any ``words(key, **values)``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from app.i18n import DEFAULT, Words
from app.i18n.errors import error_text, said
from physics.message import Message

Render = Callable[..., str]
"""``words(key, **values) -> str``: an app.i18n.Words."""

LIST_SEP = "fight.list.comma"
"""The key of the separator between the items of a list value (", " / "、")."""

_ENGLISH = Words(DEFAULT)


def _fill(value: Any, words: Render) -> Any:
    if isinstance(value, Said):
        return value.render(words)
    if isinstance(value, Message):  # a refusal of the physics or the world (app.i18n.errors)
        return said(value, words)
    if isinstance(value, list | tuple):
        return words(LIST_SEP).join(str(_fill(v, words)) for v in value)
    return value


class Said(str):
    """Message ``key`` (e.g. ``"fight.lobby.freed"``) with its placeholders' ``values``; as a str,
    its English text. A value may itself be a Said (rendered in the same language), a list or
    tuple (its items rendered and joined by :data:`LIST_SEP`), a physics.message.Message (said
    from the ``errors`` catalogue) or anything str.format takes."""

    key: str
    values: dict[str, Any]

    def __new__(cls, key: str, **values: Any) -> Said:
        self = super().__new__(cls, _render(key, values, _ENGLISH))
        self.key = key
        self.values = values
        return self

    def __getnewargs_ex__(self) -> tuple[tuple[str], dict[str, Any]]:  # copy and pickle
        return (self.key,), dict(self.values)

    def render(self, words: Render) -> str:
        """The message in ``words``' language."""
        return _render(self.key, self.values, words)


def _render(key: str, values: dict[str, Any], words: Render) -> str:
    return words(key, **{k: _fill(v, words) for k, v in values.items()})


def render(text: Any, words: Render) -> str:
    """``text`` in ``words``' language: a Said rendered, anything else (a player's name, a
    physics error's text) as it is."""
    return text.render(words) if isinstance(text, Said) else str(text)


def render_error(e: BaseException, words: Render) -> str:
    """An exception's message in ``words``' language: its Said if it was raised with one (e.g.
    ``LobbyError(Said(...))``) or its physics.message.Message (a refusal of the world: "kite 0
    is flown by browser 3"), else ``str(e)`` as it is."""
    return error_text(e, words)


__all__ = ["LIST_SEP", "Render", "Said", "render", "render_error"]
