"""Lesson files: steps a teacher moves a class through (``takoage serve --lesson FILE``).

A lesson is a TOML file::

    [lesson]
    title = { en = "Wind and the line's pull", ja = "風の強さと糸の引く力" }
    grade = "小学3年 理科「風とゴムの力の働き」"   # optional: who it is for

    [[step]]
    title = { en = "A light wind", ja = "弱い風" }
    text = { en = "…", ja = "…" }                # what the class reads
    question = { en = "…", ja = "…" }            # optional: what to find out
    sky = { kite = "rectangular", wind = 3, line = 30 }  # lesson-link parameters

Every text is a table of languages (``en``, ``ja``; one is enough, the other falls back to it);
``sky`` takes the same names and values as a lesson link, checked when the file loads, so a bad
lesson is refused with the step and the value named before the class starts.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from app.lessons import link as link_mod

FILES = Path(__file__).parent / "files"
"""The shipped lessons (``takoage serve --lesson NAME`` takes their names)."""
LANGS = ("en", "ja")


def _texts(value: object, where: str, required: bool = True) -> dict[str, str]:
    """A {lang: text} table (a plain string counts as English)."""
    if value is None and not required:
        return {}
    if isinstance(value, str):
        value = {"en": value}
    if not isinstance(value, Mapping) or not value:
        raise ValueError(f'{where} must be a table of languages, e.g. {{ en = "…", ja = "…" }}')
    out: dict[str, str] = {}
    for lang, text in value.items():
        if lang not in LANGS:
            raise ValueError(f"{where}: unknown language {lang!r} (choose {', '.join(LANGS)})")
        if not isinstance(text, str) or not text.strip():
            raise ValueError(f"{where}.{lang} must be a non-empty text")
        out[lang] = text.strip()
    return out


def _say(texts: Mapping[str, str], lang: str) -> str:
    return texts.get(lang) or texts.get("en") or next(iter(texts.values()), "")


@dataclass(frozen=True)
class Step:
    """One step: title, text and question ({lang: text}), and the sky it sets (a Link)."""

    title: dict[str, str]
    text: dict[str, str]
    question: dict[str, str]
    sky: link_mod.Link

    def say(self, what: str, lang: str) -> str:
        """``what`` ("title", "text", "question") in ``lang`` (else English, else any)."""
        return _say(getattr(self, what), lang)


@dataclass(frozen=True)
class Lesson:
    """A loaded lesson: its title ({lang: text}), who it is for, its steps and its file."""

    title: dict[str, str]
    grade: str
    steps: tuple[Step, ...]
    path: Path

    def say(self, lang: str) -> str:
        """The lesson's title in ``lang``."""
        return _say(self.title, lang)


def parse(doc: Mapping[str, Any], path: Path) -> Lesson:
    """A lesson from its parsed TOML ``doc``; ValueError names the step and the value."""
    head = doc.get("lesson")
    if not isinstance(head, Mapping):
        raise ValueError(f"{path.name}: needs a [lesson] table with a title")
    unknown = set(doc) - {"lesson", "step"}
    if unknown:
        raise ValueError(f"{path.name}: unknown table(s) {', '.join(sorted(unknown))}")
    title = _texts(head.get("title"), "lesson.title")
    grade = str(head.get("grade", ""))
    raw = doc.get("step")
    if not isinstance(raw, list) or not raw:
        raise ValueError(f"{path.name}: needs at least one [[step]]")
    steps = []
    for i, s in enumerate(raw, start=1):
        where = f"step {i}"
        if not isinstance(s, Mapping):
            raise ValueError(f"{where} must be a table")
        extra = set(s) - {"title", "text", "question", "sky"}
        if extra:
            raise ValueError(f"{where}: unknown key(s) {', '.join(sorted(extra))}")
        sky_doc = s.get("sky", {})
        if not isinstance(sky_doc, Mapping):
            raise ValueError(f"{where}.sky must be a table of lesson-link parameters")
        sky = link_mod.parse({str(k): str(v).lower() if isinstance(v, bool) else str(v)
                              for k, v in sky_doc.items()})  # fmt: skip
        if sky.problems:
            raise ValueError(f"{where}.sky: " + "; ".join(str(p) for p in sky.problems))
        steps.append(
            Step(
                title=_texts(s.get("title"), f"{where}.title"),
                text=_texts(s.get("text"), f"{where}.text"),
                question=_texts(s.get("question"), f"{where}.question", required=False),
                sky=sky,
            )
        )
    return Lesson(title, grade, tuple(steps), path)


def resolve(name: str) -> Path:
    """A lesson file's path: a shipped lesson's name ("wind_and_tension") or a file path."""
    p = Path(name)
    if p.suffix != ".toml" and (FILES / f"{name}.toml").is_file():
        return FILES / f"{name}.toml"
    return p


def load(name: str | Path) -> Lesson:
    """The lesson in file ``name`` (a path, or a shipped lesson's name); ValueError names a
    missing file, bad TOML or a bad step."""
    path = resolve(str(name))
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise ValueError(f"cannot read the lesson {path}: {e.strerror or e}") from e
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{path.name} is not valid TOML: {e}") from e
    try:
        return parse(doc, path)
    except ValueError as e:
        raise ValueError(f"{path.name}: {e}") from e


def shipped() -> list[str]:
    """The names of the shipped lessons."""
    return sorted(p.stem for p in FILES.glob("*.toml"))
