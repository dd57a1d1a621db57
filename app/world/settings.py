"""What a player or teacher can change, and the limits every change is held to.

:class:`Settings` is the sky's (its kite fields are kite 0's, the single-kite API),
:class:`KiteSettings` one kite's. :func:`clean` checks a caller's changes in the caller's thread:
a number outside its range is clamped, never refused, so a GUI at its extremes always gives the
physics something it accepts; an unknown name, a non-finite number, an unknown kite, wind model,
terrain or grid raises ValueError naming it. A dt is the exception: one the physics cannot run is
refused with the bound (by the World, which knows the kites).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from physics import limits, shapes
from physics.fight import materials
from physics.message import Message

# Limits every setter clamps to (SI units). A value outside is clamped, never refused, so a GUI
# at its extremes always gives the physics something it accepts (dt is the exception: a dt the
# physics cannot run is refused with the bound).
# The ranges are the one limits table's (physics.limits).
WIND_SPEED_RANGE = limits.get("wind_speed").range  # m/s
GUST_RANGE = limits.get("gust_intensity").range  # σ/U
BETA_F_RANGE = limits.get("beta_f").range
LINE_LENGTH_RANGE = limits.get("line_length").range  # m (physics.sim.LineParams limits)
SPEED_RANGE = limits.get("sim_speed").range  # simulated seconds per wall second
DT_MIN = 1e-4  # s; a smaller dt is clamped up (the physics could not keep real time)
REEL_RATE_MAX = 5.0  # m/s, how fast the line follows a new target length
HAND_REACH = 25.0  # m, the hand stays within this horizontal radius of its launch point
# m, a flyer's hand height above z = 0 (a stool to a raised arm)
HAND_Z_RANGE = limits.get("hand_height").range

#: Settings that belong to one kite (KiteSettings); the rest of Settings is sky-wide.
KITE_FIELDS = ("kite", "tails", "line_length", "beta_f")


def wind_models() -> list[str]:
    """Wind models this installation can run (``fluid`` when ``physics.wind.fluid`` imports)."""
    out = ["uniform", "log"]
    try:
        from physics.wind import fluid  # noqa: F401
    except Exception:
        return out
    return [*out, "fluid"]


def gusts_available() -> bool:
    """Whether ``physics.wind.gusts`` (seeded turbulence) is installed."""
    try:
        from physics.wind import gusts  # noqa: F401
    except Exception:
        return False
    return True


def terrain_names() -> list[str]:
    """Named terrains (``physics.terrain.SHAPES``), or just ``flat`` without that module."""
    try:
        from physics import terrain
    except Exception:
        return ["flat"]
    names = list(getattr(terrain, "SHAPES", {"flat": None}))
    return sorted(names, key=lambda n: (n != "flat", n))


@dataclass(frozen=True)
class Settings:
    """Everything a player or teacher can change. Units SI except the ``*_deg`` angle.

    Sky-wide: wind_speed: m/s. wind_dir_deg: deg from +X toward +Y. gust_intensity: σ/U (0 =
    steady). wind_model: ``uniform``, ``log`` or ``fluid``. terrain: terrain name (shapes the
    fluid wind; drawn always). grid: fluid cells per axis. speed: simulated s per wall s.
    dt: physics step, s (within ``physics.sim.dt_bound`` of every kite). seed: gust seed.

    Kite 0's (the single-kite API; every kite has its own :class:`KiteSettings`): kite: preset
    name or .toml path. tails: fly with the preset's tails. line_length: m (target; the line reels
    toward it). beta_f: force-feedback gain βF. ``World.settings`` reports kite 0's current values
    here.
    """

    kite: str = "rectangular"
    tails: bool = True
    line_length: float = 30.0
    wind_speed: float = 5.0
    wind_dir_deg: float = 0.0
    gust_intensity: float = 0.0
    wind_model: str = "uniform"
    terrain: str = "flat"
    grid: int = 16
    beta_f: float = 1.0
    speed: float = 1.0
    dt: float = 1e-3
    seed: int = 0


@dataclass(frozen=True)
class KiteSettings:
    """One kite's settings. kite: preset name or .toml path. tails: fly with the preset's tails.
    line_length: m, the target the line reels toward. beta_f: force-feedback gain βF (0–2).
    design: painting name for the scene ("" = the scene's default). line_material: what its line
    is made of (physics.fight.materials: strength, abrasiveness, friction)."""

    kite: str = "rectangular"
    tails: bool = True
    line_length: float = 30.0
    beta_f: float = 1.0
    design: str = ""
    line_material: str = "braided polyester"


def clamp(v: float, lo_hi: tuple[float, float], what: Message) -> float:
    """``v`` within ``lo_hi``; ValueError naming ``what`` when it is not a finite number."""
    v = float(v)
    if not math.isfinite(v):
        raise ValueError(
            Message("world.finite", "{what} must be a finite number, got {got}", what=what, got=v)
        )
    return min(max(v, lo_hi[0]), lo_hi[1])


def flyer(client_id: int | None) -> Message:
    """Who flies a kite, in a refusal: "browser N" (a client id) or "nobody"."""
    if client_id is None:
        return Message("world.nobody", "nobody")
    return Message("world.browser", "browser {n}", n=client_id)  # app.i18n.errors.BROWSER


_WHAT = {
    "wind_speed": Message("world.what.wind_speed", "wind speed (m/s)"),
    "gust_intensity": Message("world.what.gust_intensity", "gust intensity"),
    "beta_f": Message("world.what.beta_f", "βF"),
    "line_length": Message("world.what.line_length", "line length (m)"),
    "speed": Message("world.what.speed", "simulation speed"),
    "wind_dir_deg": Message("world.what.wind_dir_deg", "wind direction (deg)"),
}
"""A clamped setting's words in a refusal ("wind speed (m/s)"), said in a browser's language."""


def clean(changes: dict[str, Any]) -> dict[str, Any]:
    """``changes`` (names of :class:`Settings`, plus ``design`` and ``line_material``) checked
    and clamped to their ranges; ValueError for an unknown name or a bad value, naming it."""
    names = {f.name for f in dataclasses.fields(Settings)} | {"design", "line_material"}
    out: dict[str, Any] = {}
    for k, v in changes.items():
        if k not in names:
            raise ValueError(Message("world.setting", "unknown setting {name!r}", name=k))
        if k == "wind_speed":
            v = clamp(v, WIND_SPEED_RANGE, _WHAT[k])
        elif k == "gust_intensity":
            v = clamp(v, GUST_RANGE, _WHAT[k])
        elif k == "beta_f":
            v = clamp(v, BETA_F_RANGE, _WHAT[k])
        elif k == "line_length":
            v = clamp(v, LINE_LENGTH_RANGE, _WHAT[k])
        elif k == "speed":
            v = clamp(v, SPEED_RANGE, _WHAT[k])
        elif k == "wind_dir_deg":
            v = clamp(v, limits.get("wind_dir_deg").range, _WHAT[k])
        elif k == "wind_model" and v not in wind_models():
            raise ValueError(
                Message(
                    "world.wind_model",
                    "wind model {model!r} is not available here: {models}",
                    model=v,
                    models=wind_models(),
                )
            )
        elif k == "kite":
            shapes.load(v)  # validate now; the message names the problem
        elif k == "terrain" and v not in terrain_names():
            raise ValueError(
                Message(
                    "world.terrain",
                    "unknown terrain {terrain!r}; choose one of {terrains}",
                    terrain=v,
                    terrains=terrain_names(),
                )
            )
        elif k == "grid" and v not in (16, 32, 64):
            raise ValueError(
                Message("world.grid", "fluid grid must be 16, 32 or 64 cells, got {got!r}", got=v)
            )
        elif k == "dt":
            v = float(v)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(
                    Message("world.dt", "dt must be a positive number of seconds, got {got}", got=v)
                )
            v = max(v, DT_MIN)
        elif k == "tails":
            v = bool(v)
        elif k == "design":
            v = str(v)
        elif k == "line_material":
            v = materials.get(str(v)).name  # the message names the choices
        out[k] = v
    return out


def mirror(s: Settings, k0: KiteSettings) -> Settings:
    """``s`` with kite 0's settings ``k0`` in its kite fields."""
    return dataclasses.replace(
        s, kite=k0.kite, tails=k0.tails, line_length=k0.line_length, beta_f=k0.beta_f
    )


def reach(p: np.ndarray, launch: tuple[float, float]) -> np.ndarray:
    """Hand position ``p`` (3,) m held within HAND_REACH m (horizontally) of the flyer's
    ``launch`` (x, y) m and HAND_Z_RANGE m above z = 0."""
    p = np.array(p, dtype=float)
    d = p[:2] - np.asarray(launch)
    r = math.hypot(d[0], d[1])
    if r > HAND_REACH:
        p[:2] = np.asarray(launch) + d * (HAND_REACH / r)
    p[2] = min(max(p[2], HAND_Z_RANGE[0]), HAND_Z_RANGE[1])
    return p
