"""Refusals in a browser's language.

The checks of the physics and of the world (a kite file, a setting, a painting) raise their
errors with a :class:`physics.message.Message`: English words for the command line and logs, a
code and the values in them. A browser's panel says them from the catalogue room ``errors``
(``app/i18n/messages/<lang>/errors.toml``, key ``errors.<code>``), whose English templates are
the Messages' own (tests/app/test_i18n_errors.py). A message the catalogues do not know is shown
in its own English words.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from physics.message import Message

NameOf = Callable[[int], str]
"""``name_of(client_id) -> str``: what the viewer calls a browser (its player's typed name)."""

BROWSER = "world.browser"
"""The code of a browser named in a refusal (app.world: "browser N", value ``n`` its client id)."""


def said(message: Message, t: Any, name_of: NameOf | None = None) -> str:
    """``message`` in ``t``'s words (an app.i18n.Words, or any ``t(key, **values)``):
    ``errors.<code>`` filled with its values, each value that is a Message said the same way; a
    browser (:data:`BROWSER`) by ``name_of`` when given. Its own English words when the
    catalogues lack the code."""
    if message.code == BROWSER and name_of is not None:
        return name_of(int(str(message.values["n"])))
    values = {
        k: said(v, t, name_of) if isinstance(v, Message) else v for k, v in message.values.items()
    }
    try:
        return t(f"errors.{message.code}", **values)
    except KeyError:  # no catalogue has the code: the Message's own words
        return str(message)


def error_text(error: BaseException, t: Any, name_of: NameOf | None = None) -> str:
    """Exception ``error``'s message in ``t``'s words: its Message (:func:`said`), or an
    app.fight.said.Said it was raised with (rendered), else ``str(error)`` as it is."""
    arg = error.args[0] if len(error.args) == 1 else None
    if isinstance(arg, Message):
        return said(arg, t, name_of)
    render = getattr(arg, "render", None)
    if isinstance(arg, str) and callable(render):  # an app.fight.said.Said
        return str(render(t))
    return str(error)


def text_of(words: str, t: Any, name_of: NameOf | None = None) -> str:
    """A message that may be a Message (a kite's warning, a caught error's words) in ``t``'s
    words; plain text as it is."""
    return said(words, t, name_of) if isinstance(words, Message) else str(words)


__all__ = ["BROWSER", "NameOf", "error_text", "said", "text_of"]
