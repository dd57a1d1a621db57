"""A refusal's words as data, so that a browser can say it in its own language.

A :class:`Message` is a ``str``: its English sentence, which the command line, logs and tests read
as before. It also keeps a stable ``code`` (``"kite.range"``), the English ``template`` it was
made from and the ``values`` that fill it (names of fields, numbers, units, other Messages); the
app's catalogues hold the same template under ``errors.<code>`` in every language
(app/i18n/messages/*/errors.toml, app.i18n.errors). Raise one as an exception's only argument:
``raise KiteFileError(Message("kite.missing", "{name} is missing ({unit})", name=n, unit="m"))``;
``str(e)`` is the English sentence.

A leaf module: the physics core and the app both import it; it imports nothing.
"""

from __future__ import annotations


class Message(str):
    """``template.format(**values)``, with its ``code``, ``template`` and ``values`` kept.

    code: a stable name, the catalogues' key under ``errors.``. template: the English
    ``str.format`` template (the English catalogue holds the same text). values: what fills it;
    a value may be a Message itself (said in the same language) or anything str.format takes.
    """

    code: str
    template: str
    values: dict[str, object]

    def __new__(cls, code: str, template: str, **values: object) -> Message:
        m = super().__new__(cls, template.format(**values))
        m.code = code
        m.template = template
        m.values = values
        return m

    def __getnewargs_ex__(self) -> tuple[tuple[str, str], dict[str, object]]:  # copy and pickle
        return (self.code, self.template), dict(self.values)


def of(error: BaseException) -> str:
    """An exception's message: its Message if it was raised with one, else its ``str``."""
    if len(error.args) == 1 and isinstance(error.args[0], Message):
        return error.args[0]
    return str(error)


__all__ = ["Message", "of"]
