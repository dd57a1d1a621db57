"""Words in the user's language: the message catalogues and the choice of language.

Every word a user sees comes from a catalogue: one TOML file per language and room,
``app/i18n/messages/<lang>/<room>.toml`` (``panel``, ``fight``, ``designer`` …), which a
translator edits without reading code. A file's tables nest; a message's key is the room and its
path, e.g. ``panel.kite.relaunch`` for ``[kite] relaunch = "…"`` in ``panel.toml``. Values are
``str.format`` templates: ``"Hand feels {force:.1f} N"``; every language has the same keys and
the same placeholders (tests/app/test_i18n.py).

A browser's language: ``?lang=ja|en`` in its address, else its own language (navigator.language),
else the server's (``takoage serve --lang``); it can switch in the panel (*Language / 言語*).
"""

from __future__ import annotations

import functools
import string
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

MESSAGES = Path(__file__).parent / "messages"
LANGUAGES: dict[str, str] = {"en": "English", "ja": "日本語"}
"""Language code -> its own name (how the switch shows it)."""
DEFAULT = "en"
"""The language of a server that is told none, and of a message a catalogue lacks."""


def _flatten(prefix: str, table: Mapping[str, Any], out: dict[str, str], where: Path) -> None:
    for k, v in table.items():
        key = f"{prefix}.{k}"
        if isinstance(v, Mapping):
            _flatten(key, v, out, where)
        elif isinstance(v, str):
            out[key] = v
        else:
            raise ValueError(f"{where}: {key} must be text, got {type(v).__name__}")


@functools.cache
def catalogue(lang: str) -> dict[str, str]:
    """Every message of language ``lang`` (a key of LANGUAGES): key -> template.
    ValueError names an unknown language or a file that does not parse."""
    if lang not in LANGUAGES:
        raise ValueError(f"unknown language {lang!r}; choose one of {', '.join(LANGUAGES)}")
    out: dict[str, str] = {}
    for path in sorted((MESSAGES / lang).glob("*.toml")):
        try:
            doc = tomllib.loads(path.read_text(encoding="utf-8"))
        except (OSError, tomllib.TOMLDecodeError) as e:
            raise ValueError(f"{path}: {e}") from e
        _flatten(path.stem, doc, out, path)
    return out


def fields(template: str) -> set[str]:
    """The placeholder names of a template ("{force:.1f} N" -> {"force"})."""
    return {f.split(".")[0].split("[")[0] for _, f, _, _ in string.Formatter().parse(template) if f}


def text(lang: str, key: str, **values: Any) -> str:
    """Message ``key`` in ``lang`` (the default language's when ``lang``'s catalogue lacks it),
    filled with ``values``. KeyError: no catalogue has the key (a programming error)."""
    template = catalogue(lang).get(key)
    if template is None:
        template = catalogue(DEFAULT)[key]
    return template.format(**values) if values else template


def pick(asked: str | None = None, browser: str | None = None, default: str = DEFAULT) -> str:
    """The language to use: ``asked`` (a link's ?lang), else the browser's own (a BCP 47 tag such
    as "ja-JP"), else ``default``; each only when it names a language we have."""
    for tag in (asked, browser):
        if tag:
            code = str(tag).strip().lower().replace("_", "-").split("-")[0]
            if code in LANGUAGES:
                return code
    return default if default in LANGUAGES else DEFAULT


class Words:
    """The messages of one language: ``words("panel.kite.relaunch")``, ``words(key, force=2.0)``.

    name(kind, name): the shown name of a thing with a catalogued name (``kind.<name>``, e.g. a
    kite preset ``kites.rectangular`` -> 角凧), else ``name`` itself (a user's kite file).
    """

    def __init__(self, lang: str = DEFAULT) -> None:
        self.lang = pick(lang)

    def __call__(self, key: str, **values: Any) -> str:
        return text(self.lang, key, **values)

    def has(self, key: str) -> bool:
        return key in catalogue(self.lang) or key in catalogue(DEFAULT)

    def name(self, kind: str, name: str) -> str:
        key = f"names.{kind}.{name}"
        return self(key) if self.has(key) else name


__all__ = ["DEFAULT", "LANGUAGES", "Words", "catalogue", "fields", "pick", "text"]
