"""Which kite to offer for the sky's wind: the presets' measured wind ranges and the rule that picks
the one with the most room on both sides of the wind.

A pupil who launches the Kites folder's first choice into 9 m/s should not see its spar break at
once, nor a kite sink in 2 m/s. Each preset flies between a lowest and a highest steady wind (its
*envelope*, docs/design.md "The wind range"); :func:`suited` offers the preset whose range
reaches furthest past the wind on its nearer side (the largest *margin*, m/s), so the offer sits
well inside a range, not on its edge. A wind outside every range (13 m/s: every preset is
overpowered) gets the kite whose range comes closest, the one that copes best.

The ranges are figures, not a run: an evaluation takes 10–20 s a kite, too long for a click.
"""

from __future__ import annotations

import math

#: Preset name -> (lowest, highest) steady wind it flies in, m/s, on a 30 m braided polyester line
#: over flat ground: the envelope of ``takoage evaluate <preset> --json --seeds 1 --seconds 6``
#: (physics.design.evaluate; steady wind, each edge to 0.1 m/s; above the top each is
#: overpowered, below the bottom it does not stay up). A launch from rest snatches its line to
#: ~1.7× the steady pull, so a launch close under the top may still break a spar: hence the rule
#: picks the widest margin, not any range that holds the wind.
RANGES: dict[str, tuple[float, float]] = {
    "diamond": (1.9, 10.2),
    "edo": (3.7, 5.9),
    "hata": (2.2, 9.7),
    "rectangular": (1.8, 9.8),
    "rokkaku": (2.7, 10.1),
    "yakko": (2.1, 10.5),
}

PREFERRED = ("rectangular", "diamond", "yakko", "rokkaku", "hata", "edo")
"""Which of two presets with the same margin is offered: the classroom's first kites first."""


def margin(preset: str, wind_speed: float) -> float:
    """m/s from ``wind_speed`` to the nearer edge of ``preset``'s range (negative outside it);
    -inf for a kite without a measured range."""
    lo_hi = RANGES.get(preset)
    if lo_hi is None:
        return -math.inf
    lo, hi = lo_hi
    return min(wind_speed - lo, hi - wind_speed)


def suited(wind_speed: float, presets: tuple[str, ...] | list[str] | None = None) -> str:
    """The preset (of ``presets``, default every ranged one) to offer in ``wind_speed`` m/s: the
    largest :func:`margin`, ties to the earlier of :data:`PREFERRED`. ValueError for a wind that
    is not a finite number."""
    u = float(wind_speed)
    if not math.isfinite(u):
        raise ValueError(f"wind speed must be a finite number of m/s, got {wind_speed!r}")
    names = [p for p in (presets if presets is not None else RANGES) if p in RANGES]
    if not names:
        names = list(RANGES)
    rank = {p: i for i, p in enumerate(PREFERRED)}
    return max(names, key=lambda p: (round(margin(p, u), 6), -rank.get(p, len(rank))))


__all__ = ["PREFERRED", "RANGES", "margin", "suited"]
