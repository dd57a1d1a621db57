"""Kite-line materials: what a line is made of decides how strong it is, how hard it saws another
line and how it slides on one (``physics/data/line_materials.csv``, with its provenance).

A material is data: ``MATERIALS[name]`` is a :class:`Material`;
``physics.sim.LineParams.of_material`` makes a line of it.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

from physics.message import Message

DATA = Path(__file__).resolve().parents[1] / "data" / "line_materials.csv"


@dataclass(frozen=True)
class Material:
    """One line material (units SI).

    name: as in the table. diameter: m. mass_per_length: kg/m. strength: N, the breaking load of
    fresh line. abrasiveness: 1/m, the strength (N) it takes off a line it rubs per newton of
    normal force and metre of sliding (Archard). friction: Coulomb coefficient, line on line.
    strength_cv: coefficient of variation of the strength from segment to segment (weak spots).
    """

    name: str
    diameter: float
    mass_per_length: float
    strength: float
    abrasiveness: float
    friction: float
    strength_cv: float


def _load() -> dict[str, Material]:
    rows = [ln for ln in DATA.read_text().splitlines() if ln and not ln.startswith("#")]
    out: dict[str, Material] = {}
    for r in csv.DictReader(rows):
        m = Material(
            name=r["name"],
            diameter=float(r["diameter_m"]),
            mass_per_length=float(r["mass_per_length"]),
            strength=float(r["strength"]),
            abrasiveness=float(r["abrasiveness"]),
            friction=float(r["friction"]),
            strength_cv=float(r["strength_cv"]),
        )
        values = (m.diameter, m.mass_per_length, m.strength, m.abrasiveness, m.friction)
        if not all(math.isfinite(v) and v >= 0 for v in values) or m.strength <= 0:
            raise RuntimeError(f"{DATA.name}: row {m.name!r} has a negative or missing value")
        out[m.name] = m
    return out


MATERIALS: dict[str, Material] = _load()


def names() -> list[str]:
    """The materials' names, in the table's order."""
    return list(MATERIALS)


def get(name: str) -> Material:
    """The material called ``name``; ValueError naming the choices otherwise."""
    try:
        return MATERIALS[name]
    except KeyError:
        raise ValueError(
            Message(
                "line.material",
                "unknown line material {name!r}: choose one of {materials}",
                name=name,
                materials=", ".join(MATERIALS),
            )
        ) from None
