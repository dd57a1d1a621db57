"""The sky's static parameters: each kite's string (:class:`LineParams`) and the sky
(:class:`SimParams`), validated once; frozen."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from physics import aero, limits
from physics.shapes import KiteParams
from physics.sim import model, stability
from physics.sim.limits import MIN_SEGMENTS, WIND_SPEED_MAX
from physics.sim.model import Packed


@dataclass(frozen=True)
class LineParams:
    """A kite string: its length, how it is cut into masses, and its material.

    length: m, rest length at the start (``min_length`` .. ``max_length``).
    segment_length: m, the rest length of each segment (the discretisation follows the line's
        length: a 5 m line has 17 segments, a 200 m line 667 at the default 0.3 m; at least
        MIN_SEGMENTS). Reeling adds and removes segments at the hand.
    diameter: m. mass_per_length: kg/m. cd: drag coefficient of the line's cross-flow (cylinder
        ≈ 1.0). min_length, max_length: m, reeling limits.
    axial_stiffness: EA, N per unit strain (eq. 5's ks = EA / segment length). 1500 N: a 1 mm
        braided polyester kite line stretches ~0.3 % at 5 N. ``math.inf`` makes it inextensible.
    axial_damping: N s per unit strain rate (eq. 5's kd = this / segment length). Braided line
        has internal friction but no published kd; 450 N s is chosen (tuning, not a measurement)
        so that the kite's bounce on the elastic line (≈ 5 Hz at 30 m) dies out.
    material: the line's material (physics.fight.materials; ``of_material`` fills the fields below
        from it).
    strength: N, breaking load of fresh line; a segment parts when its strength less its wear
        falls below its tension. strength_cv: the strength's coefficient of variation from
        segment to segment (weak spots; drawn with initial_state's seed).
    abrasiveness: 1/m, the strength (N) this line takes off a line it rubs, per newton of normal
        force and metre of sliding (Archard). friction: Coulomb coefficient of line on line.
    """

    length: float = 30.0
    segment_length: float = 0.3
    diameter: float = 1.0e-3
    mass_per_length: float = 0.6e-3
    cd: float = 1.0
    min_length: float = limits.get("line_length").low
    max_length: float = limits.get("line_length").high
    axial_stiffness: float = 1500.0
    axial_damping: float = 450.0
    material: str = "braided polyester"
    strength: float = 200.0
    strength_cv: float = 0.04
    abrasiveness: float = 0.5
    friction: float = 0.2

    @classmethod
    def of_material(
        cls, material: str, diameter: float | None = None, **overrides: Any
    ) -> LineParams:
        """A line of ``material`` (physics.fight.materials: its diameter, mass, strength,
        abrasiveness and friction); ``overrides`` set any other field (length, …).

        diameter: m, a line of the same material made thinner or thicker (None: the material's
        own; within physics.limits' ``line_diameter``). What scales with the cross-section,
        (d / d_material)², does: the mass per length, the breaking strength and the axial
        stiffness and damping (EA and its damper are the material's modulus times the area);
        the drag width is d itself. The material's own diameter changes nothing. An explicit
        override of any of those fields wins over the scaling.
        """
        from physics.fight import materials

        m = materials.get(material)
        d = m.diameter if diameter is None else limits.check("line_diameter", diameter)
        area = (d / m.diameter) ** 2
        fields = {
            "material": m.name,
            "diameter": d,
            "mass_per_length": m.mass_per_length * area,
            "strength": m.strength * area,
            "strength_cv": m.strength_cv,
            "abrasiveness": m.abrasiveness,
            "friction": m.friction,
        }
        if area != 1.0:
            base = cls()
            fields["axial_stiffness"] = base.axial_stiffness * area
            fields["axial_damping"] = base.axial_damping * area
        return cls(**(fields | overrides))

    def __post_init__(self) -> None:
        if not (math.isfinite(self.min_length) and 0.5 <= self.min_length):
            raise ValueError(f"line min_length must be >= 0.5 m, got {self.min_length}")
        if not (math.isfinite(self.max_length) and self.min_length <= self.max_length <= 2000):
            raise ValueError(
                f"line max_length must be within min_length..2000 m, got {self.max_length}"
            )
        if not (math.isfinite(self.length) and self.min_length <= self.length <= self.max_length):
            raise ValueError(
                f"line length must be within {self.min_length:g}..{self.max_length:g} m, "
                f"got {self.length}"
            )
        if not (math.isfinite(self.segment_length) and 0.05 <= self.segment_length <= 10.0):
            raise ValueError(
                f"line segment_length must be within 0.05..10 m, got {self.segment_length}"
            )
        if self.segments_for(self.max_length) > 5000:
            raise ValueError(
                f"a {self.max_length:g} m line of {self.segment_length:g} m segments would need "
                f"{self.segments_for(self.max_length)} segments (at most 5000): use longer ones"
            )
        for name in (
            "diameter",
            "mass_per_length",
            "cd",
            "axial_stiffness",
            "axial_damping",
            "strength",
        ):
            v = getattr(self, name)
            if not (v > 0 and (math.isfinite(v) or name in ("axial_stiffness", "strength"))):
                raise ValueError(f"line {name} must be > 0, got {v}")
        limits.check("line_diameter", self.diameter)  # the ValueError names the value
        for name, hi in (("abrasiveness", 1e3), ("friction", 2.0), ("strength_cv", 0.5)):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0 <= v <= hi):
                raise ValueError(f"line {name} must be within 0..{hi:g}, got {v}")

    def segments_for(self, length: float) -> int:
        """Number of segments of a line of ``length`` m (≥ MIN_SEGMENTS)."""
        return max(MIN_SEGMENTS, round(length / self.segment_length))

    @property
    def capacity(self) -> int:
        """Nodes reserved for this line: enough for ``max_length`` plus the reeling margin."""
        return self.segments_for(self.max_length) + 3


@dataclass(frozen=True)
class SimParams:
    """Static parameters of a simulated sky.

    kites: the kites (each with its own string and tails).
    line: the string of every kite that ``lines`` does not name.
    lines: one LineParams per kite (empty: every kite flies ``line``).
    hands: (x, y) m ground position of each kite's flyer (empty: flyers stand ``hand_spacing``
        apart across the wind, centred on the origin).
    rho: kg/m³ air density (0 = vacuum, for tests). gravity: m/s².
    aero_model: high-α model name (physics.aero.MODELS).
    projection_iterations: most Gauss–Newton steps of the fast projection per chain and step (it
        stops as soon as every segment is within ``projection_tol``; a steady line needs 1–3).
    projection_tol: relative strain residual at which the projection stops.
    hand_height: m above the ground where the flyer holds the line.
    hand_spacing: m between flyers along the cross-wind axis when ``hands`` is empty.
    ground_mu: Coulomb friction coefficient of a kite, line or tail sliding on the ground
        (physics.contact). 0.5 is an estimate for paper, bamboo and braided line on grass, not a
        measurement (dry paper on paper is 0.2–0.4, on rough surfaces up to 0.6).
    terrain: the ground (physics.terrain.Heightfield); None is flat ground at z = 0. It should
        be the same heightfield the wind flows over (``wind_model.terrain()``).
    terrain_heading_deg: direction (deg from +X toward +Y) the terrain's own +x axis points in
        the world, about the z axis through the origin (a fluid wind's ``heading_deg``).
    line_contact: lines of different kites touch, rub, wear and part (physics.fight.contact);
        False lets them pass through each other (nothing wears; a line still parts under a load
        beyond its strength).
    """

    kites: tuple[KiteParams, ...]
    line: LineParams = field(default_factory=LineParams)
    lines: tuple[LineParams, ...] = ()
    hands: tuple[tuple[float, float], ...] = ()
    rho: float = 1.225
    gravity: float = 9.81
    aero_model: str = "paper"
    projection_iterations: int = 24
    projection_tol: float = 1e-6
    hand_height: float = 1.2
    hand_spacing: float = 10.0
    ground_mu: float = 0.5
    terrain: Any = None
    terrain_heading_deg: float = 0.0
    line_contact: bool = True

    def __post_init__(self) -> None:
        if not self.kites:
            raise ValueError("a sky needs at least one kite")
        for k in self.kites:
            if not k.mass > 0:
                raise ValueError(f"kite {k.name!r} mass must be > 0 kg, got {k.mass}")
        if self.lines and len(self.lines) != len(self.kites):
            raise ValueError(
                f"lines must name one LineParams per kite: {len(self.lines)} lines for "
                f"{len(self.kites)} kites"
            )
        if self.hands and len(self.hands) != len(self.kites):
            raise ValueError(
                f"hands must give one (x, y) per kite: {len(self.hands)} for {len(self.kites)}"
            )
        for h in self.hands:
            if len(h) != 2 or not all(math.isfinite(v) for v in h):
                raise ValueError(f"each hand position must be two finite numbers (m), got {h}")
        if not (math.isfinite(self.rho) and self.rho >= 0):
            raise ValueError(f"air density must be >= 0 kg/m³, got {self.rho}")
        if not (math.isfinite(self.gravity) and self.gravity >= 0):
            raise ValueError(f"gravity must be >= 0 m/s², got {self.gravity}")
        if not (isinstance(self.projection_iterations, int) and self.projection_iterations >= 1):
            raise ValueError(
                f"projection_iterations must be an integer >= 1, got {self.projection_iterations}"
            )
        if not (math.isfinite(self.ground_mu) and 0 <= self.ground_mu <= 2):
            raise ValueError(f"ground_mu must be within 0..2, got {self.ground_mu}")
        aero.model_code(self.aero_model)

    def line_of(self, kite_index: int) -> LineParams:
        """The string of kite ``kite_index``."""
        return self.lines[kite_index] if self.lines else self.line

    @cached_property
    def packed(self) -> Packed:
        """The compiled loop's view of these parameters (physics.sim.model), built once."""
        return model.pack(self)

    def with_model(self, **arrays: Any) -> SimParams:
        """A copy of this sky whose packed model has ``arrays`` in place of its own fields (by
        :class:`~physics.sim.model.Model` field name; each the same shape and dtype as the one
        it replaces), for numerical studies that change what no parameter states — trim's
        linearisation gives its tails a compliance. The copy is a new SimParams that nothing
        else shares; this one is unchanged. Raises ValueError naming a field that does not fit.
        """
        md = self.packed.model
        for name, v in arrays.items():
            if name not in md._fields:
                raise ValueError(f"the packed model has no field {name!r}")
            old = getattr(md, name)
            v = np.asarray(v)
            if not isinstance(old, np.ndarray) or v.shape != old.shape or v.dtype != old.dtype:
                raise ValueError(
                    f"model field {name!r} must keep its shape and dtype "
                    f"({np.shape(old)}, {np.asarray(old).dtype}), got ({v.shape}, {v.dtype})"
                )
        new = dataclasses.replace(self)
        m2 = md._replace(**{n: np.array(v, order="C") for n, v in arrays.items()})
        # The one place a packed model is set by hand: cached_property keeps its value in the
        # instance's __dict__, and the copy is new, so no flight has read its own yet.
        new.__dict__["packed"] = dataclasses.replace(
            self.packed,
            model=m2,
            kernel=model.kernel_of(m2),
            dt_max=stability.bound(new, m2, WIND_SPEED_MAX).dt,
        )
        return new

    def max_dt(self, wind_speed: float = WIND_SPEED_MAX) -> float:
        """Stability bound on dt (s) in winds up to ``wind_speed`` m/s, see :func:`dt_bound`."""
        return stability.dt_bound(self, wind_speed).dt
