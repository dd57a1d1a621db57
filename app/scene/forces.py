"""The force arrows: lift, drag, weight and the line's pull at a kite's CG, their scale, colours
and legend, and the arrow nodes with a label at each tip.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from app.i18n import Words
from app.scene.sail import outline_bbox
from app.world import KiteView, Snapshot
from physics import shapes

FORCE_REFERENCE_N = 10.0
"""N drawn by a force arrow as long as the kite's diagonal (a visual-only scale: the cameras
frame the kite by its size, so the arrows read the same for every kite)."""


def force_scale(kite: shapes.KiteParams) -> float:
    """m per N of the force arrows: the kite's diagonal per :data:`FORCE_REFERENCE_N`."""
    x0, y0, x1, y1 = outline_bbox(kite)
    return math.hypot(x1 - x0, y1 - y0) / FORCE_REFERENCE_N


def force_scale_text(kite: shapes.KiteParams) -> str:
    """The arrows' scale in words, for a legend (e.g. "arrow as long as the kite = 10 N")."""
    return (
        f"arrow as long as the kite ({force_scale(kite) * FORCE_REFERENCE_N:.2f} m) = "
        f"{FORCE_REFERENCE_N:g} N"
    )


def force_arrows(view: KiteView | Snapshot, gravity: float = 9.81) -> np.ndarray:
    """Arrows (4, 2, 3) m at the CG of one kite, in :data:`FORCE_LEGEND` order: lift, drag,
    weight, line pull, :func:`force_scale` m/N (a KiteView, or a Snapshot for its kite 0)."""
    if isinstance(view, Snapshot):
        gravity = view.params.gravity
        view = view.kites[0]
    g = gravity * view.kite.mass
    drag = view.aero_force - view.lift
    vecs = [view.lift, drag, np.array([0.0, 0.0, -g]), view.string_pull]
    p = view.pos
    k = force_scale(view.kite)
    return np.array([[p, p + k * v] for v in vecs], dtype=np.float32)


FORCE_COLOURS = np.array([[40, 120, 230], [230, 140, 30], [90, 90, 90], [200, 30, 160]], np.uint8)
#: (name, colour "#rrggbb", meaning) of each force arrow, in the order of :func:`force_arrows`.
FORCE_LEGEND: tuple[tuple[str, str, str], ...] = tuple(
    (name, "#{:02x}{:02x}{:02x}".format(*(int(v) for v in FORCE_COLOURS[i])), meaning)
    for i, (name, meaning) in enumerate(
        (
            ("lift", "aerodynamic force across the airflow (holds the kite up)"),
            ("drag", "aerodynamic force along the airflow (pushes it downwind)"),
            ("weight", "gravity on the kite's mass"),
            ("line", "the string's pull at the bridle (toward the flyer)"),
        )
    )
)


def _force_nodes(
    sc: Any, name: str, view: KiteView, gravity: float, visible: bool, t: Any = None
) -> Any:
    """Force arrows of one kite at ``name`` in scene ``sc`` (the shared scene or one browser's),
    sized with the kite (the cameras frame it by its size), each named by a label at its tip in
    ``t``'s words (app.i18n.Words; English by default)."""
    t = t or Words("en")
    size = math.hypot(view.kite.span, view.kite.height)
    arrows = force_arrows(view, gravity)
    handle = sc.add_arrows(
        name,
        arrows,
        FORCE_COLOURS,
        shaft_radius=0.012 * size,
        head_radius=0.035 * size,
        head_length=0.09 * size,
        visible=visible,
    )
    labels = [
        sc.add_label(
            f"{name}/{legend[0]}",
            t(f"panel.legend.{legend[0]}"),
            position=tuple(float(v) for v in arrows[i, 1]),
            anchor="bottom-center",
            font_screen_scale=0.8,
        )
        for i, legend in enumerate(FORCE_LEGEND)
    ]
    return handle, labels


def _update_forces(nodes: tuple[Any, list[Any]], view: KiteView, gravity: float) -> None:
    arrows = force_arrows(view, gravity)
    nodes[0].points = arrows
    for i, label in enumerate(nodes[1]):
        label.position = tuple(float(v) for v in arrows[i, 1])
