"""A lesson link's query, parsed and checked: ``?kite=rokkaku&wind=6&direction=0&line=30&
terrain=hill&wind_model=fluid&gusts=0.1&speed=1&lang=ja&panel=simple``.

Parameters (units SI except degrees; ranges from physics.limits):

======================  ==========================  =========================================
name                    sets                        values
======================  ==========================  =========================================
``kite``                the host's kite             a preset name (physics/presets)
``tails``               its tails                   1/0, true/false, yes/no, on/off
``line``                its line length, m          5..200
``wind``                wind speed, m/s             0..15
``direction``           wind direction, deg         -360..360 (from +X toward +Y)
``gusts``               gust intensity σ/U          0..1
``wind_model``          the wind's model            uniform, log, fluid
``terrain``             the ground                  flat, hill, ridge, slope
``speed``               simulation speed            0.05..2
``lang``                the panel's language        en, ja
``panel``               which folders are shown     simple, full
``light``               light rendering             1/0 (a slow school laptop)
======================  ==========================  =========================================

viser's own parameters (``fixedDpr``, ``showStats``, ``darkMode`` …) are left to viser, silently.

A bad value (unknown name, not a number, out of range, unknown kite) is left out and named in a
:class:`Problem`; the rest still apply, so a typo never breaks the sky.
"""

from __future__ import annotations

import math
import urllib.parse
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from physics import limits, shapes

#: Link parameter -> (Settings field, physics.limits name) for the numbers of the sky.
SKY_NUMBERS = {
    "wind": ("wind_speed", "wind_speed"),
    "direction": ("wind_dir_deg", "wind_dir_deg"),
    "gusts": ("gust_intensity", "gust_intensity"),
    "speed": ("speed", "sim_speed"),
}
WIND_MODELS = ("uniform", "log", "fluid")
TERRAINS = ("flat", "hill", "ridge", "slope")
PANELS = ("simple", "full")
LANGS = ("en", "ja")
TRUE = ("1", "true", "yes", "on")
FALSE = ("0", "false", "no", "off")
KNOWN = (*SKY_NUMBERS, "kite", "tails", "line", "wind_model", "terrain", "lang", "panel", "light")
#: Parameters the viser client reads itself (viser/client/src: DevSettingsStore, App).
VISER = frozenset(
    {
        "darkMode",
        "dummyWindowDimensions",
        "dummyWindowTitle",
        "fixedDpr",
        "forceOrbitOriginTool",
        "hideViserLogo",
        "logCamera",
        "playbackPath",
        "showStats",
    }
)


@dataclass(frozen=True)
class Problem:
    """One refused parameter: ``code`` (``unknown``, ``number``, ``range``, ``choice``), the
    parameter's ``name`` and the ``value`` given, and what it may be (``allowed``: text such as
    "0..15 m/s" or "uniform, log, fluid"). app.gui says it in the browser's language
    (``lesson.problem.<code>``)."""

    code: str
    name: str
    value: str
    allowed: str = ""

    def __str__(self) -> str:
        what = {
            "unknown": "is not a lesson link parameter",
            "number": "is not a number",
            "range": "is out of range",
            "choice": "is not one of the choices",
        }[self.code]
        tail = f" ({self.allowed})" if self.allowed else ""
        return f"{self.name}={self.value!r} {what}{tail}"


@dataclass(frozen=True)
class Link:
    """What a link asks for. sky: Settings fields of the sky (wind_speed m/s, wind_dir_deg deg,
    gust_intensity, speed, wind_model, terrain). kite: the host's kite settings (kite, tails,
    line_length m). lang, panel: None when not given. problems: the parameters left out."""

    sky: dict[str, Any] = field(default_factory=dict)
    kite: dict[str, Any] = field(default_factory=dict)
    lang: str | None = None
    panel: str | None = None
    problems: tuple[Problem, ...] = ()
    light: bool | None = None

    @property
    def empty(self) -> bool:
        """Nothing to apply and nothing to say (a plain address)."""
        return (
            not (self.sky or self.kite or self.lang or self.panel or self.problems)
            and self.light is None
        )


def _range_text(name: str) -> str:
    lim = limits.get(name)
    lo, hi = lim.range
    unit = "" if lim.unit in ("1", "") else f" {lim.unit}"
    return f"{lo:g}..{hi:g}{unit}"


def _number(name: str, text: str, limit: str, problems: list[Problem]) -> float | None:
    try:
        v = float(text)
    except ValueError:
        problems.append(Problem("number", name, text, _range_text(limit)))
        return None
    lo, hi = limits.get(limit).range
    if not (math.isfinite(v) and lo <= v <= hi):
        problems.append(Problem("range", name, text, _range_text(limit)))
        return None
    return v


def _choice(name: str, text: str, choices: tuple[str, ...], problems: list[Problem]) -> str | None:
    v = text.strip().lower()
    if v in choices:
        return v
    problems.append(Problem("choice", name, text, ", ".join(choices)))
    return None


def parse(query: str | Mapping[str, str]) -> Link:
    """A lesson link's query (``"kite=rokkaku&wind=6"``, with or without the leading "?", or a
    mapping) as a :class:`Link`; never raises for a bad value (it becomes a Problem). A
    parameter given twice takes its last value."""
    if isinstance(query, str):
        pairs = urllib.parse.parse_qsl(query.lstrip("?"), keep_blank_values=True)
    else:
        pairs = list(query.items())
    problems: list[Problem] = []
    sky: dict[str, Any] = {}
    kite: dict[str, Any] = {}
    lang = panel = None
    light: bool | None = None
    for name, text in pairs:
        name = name.strip()
        if name in SKY_NUMBERS:
            key, limit = SKY_NUMBERS[name]
            v = _number(name, text, limit, problems)
            if v is not None:
                sky[key] = v
        elif name == "line":
            v = _number(name, text, "line_length", problems)
            if v is not None:
                kite["line_length"] = v
        elif name == "kite":
            v = _choice(name, text, tuple(shapes.preset_names()), problems)
            if v is not None:
                kite["kite"] = v
        elif name in ("tails", "light"):
            t = text.strip().lower()
            if t in TRUE or t in FALSE:
                if name == "tails":
                    kite["tails"] = t in TRUE
                else:
                    light = t in TRUE
            else:
                problems.append(Problem("choice", name, text, "1, 0"))
        elif name in VISER:
            continue
        elif name == "wind_model":
            v = _choice(name, text, WIND_MODELS, problems)
            if v is not None:
                sky["wind_model"] = v
        elif name == "terrain":
            v = _choice(name, text, TERRAINS, problems)
            if v is not None:
                sky["terrain"] = v
        elif name == "lang":
            lang = _choice(name, text.split("-")[0], LANGS, problems) or lang
        elif name == "panel":
            panel = _choice(name, text, PANELS, problems) or panel
        elif name:
            problems.append(Problem("unknown", name, text, ", ".join(KNOWN)))
    return Link(sky, kite, lang, panel, tuple(problems), light)


def link_query(sky: Any, kite: Any, lang: str | None = None, panel: str | None = None) -> str:
    """The query of a link to this sky: ``sky`` an app.world.Settings (or anything with its sky
    fields), ``kite`` a KiteSettings (kite, tails, line_length); a kite file that is not a preset
    is left out (a link cannot carry it). parse(link_query(...)) gives the same settings back."""
    q: dict[str, str] = {}
    if str(kite.kite) in shapes.preset_names():
        q["kite"] = str(kite.kite)
    q["tails"] = "1" if kite.tails else "0"
    q["line"] = f"{float(kite.line_length):g}"
    for name, (key, _) in SKY_NUMBERS.items():
        q[name] = f"{float(getattr(sky, key)):g}"
    q["wind_model"] = str(sky.wind_model)
    q["terrain"] = str(sky.terrain)
    if lang:
        q["lang"] = lang
    if panel:
        q["panel"] = panel
    return urllib.parse.urlencode(q)
