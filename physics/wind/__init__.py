"""Wind models behind one :class:`Wind` protocol.

- :mod:`physics.wind.field`: the protocol, the :class:`WindField` arrays compiled code samples,
  and the samplers (uniform, log-law and gridded profiles, gust series, pulse).
- :mod:`physics.wind.analytic`: :class:`AnalyticWind`, uniform or log-law over flat ground.
- :mod:`physics.wind.fluid`: stable fluids over terrain, :class:`~physics.wind.fluid.FluidWind`;
  its set-up and state in :mod:`~physics.wind.fluid_grid`, its phases in
  :mod:`~physics.wind.fluid_advect` and :mod:`~physics.wind.fluid_projection`.
- :mod:`physics.wind.gusts`: seeded frozen turbulence on top of any wind,
  :class:`~physics.wind.gusts.GustyWind`.
- :mod:`physics.wind.frozen`: a snapshot of any wind held still and scaled to any speed,
  :class:`~physics.wind.frozen.FrozenWind` (many short flights over one terrain).

The submodules import only :mod:`physics.wind.field` and each other (never this package's
names), so any of them may be imported first. ``from physics import wind`` gives the core's
names, the models and :func:`make`; see docs/conventions.md for the frame (+Z up, direction 0
blows toward +X).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from physics.wind import fluid, gusts
from physics.wind.analytic import AnalyticWind
from physics.wind.field import (
    B_DX,
    B_DY,
    B_DZ,
    B_GROUND,
    B_SPEED,
    B_Z0,
    B_ZREF,
    G_HX,
    G_HY,
    G_HZ,
    G_OX,
    G_OY,
    G_OZ,
    G_T0,
    G_T1,
    NO_PULSE,
    P_T0,
    P_T1,
    P_VX,
    P_VY,
    P_VZ,
    PROFILE_GRID,
    PROFILE_LOG,
    PROFILE_UNIFORM,
    U_CONVECT,
    U_DS,
    U_ON,
    Wind,
    WindField,
    direction_vector,
    log_law,
    make_field,
    sample_field,
    sample_field_into,
    sample_field_point,
    sample_into,
    sample_point,
    top_speed,
)

if TYPE_CHECKING:
    from physics.terrain import Heightfield

__all__ = [
    "B_DX",
    "B_DY",
    "B_DZ",
    "B_GROUND",
    "B_SPEED",
    "B_Z0",
    "B_ZREF",
    "G_HX",
    "G_HY",
    "G_HZ",
    "G_OX",
    "G_OY",
    "G_OZ",
    "G_T0",
    "G_T1",
    "NO_PULSE",
    "PROFILE_GRID",
    "PROFILE_LOG",
    "PROFILE_UNIFORM",
    "P_T0",
    "P_T1",
    "P_VX",
    "P_VY",
    "P_VZ",
    "U_CONVECT",
    "U_DS",
    "U_ON",
    "AnalyticWind",
    "Wind",
    "WindField",
    "direction_vector",
    "fluid",
    "gusts",
    "log_law",
    "make",
    "make_field",
    "sample_field",
    "sample_field_into",
    "sample_field_point",
    "sample_into",
    "sample_point",
    "terrain_heading_of",
    "terrain_of",
    "top_speed",
]


def make(
    model: str,
    speed: float = 5.0,
    direction_deg: float = 0.0,
    z0: float = 0.03,
    z_ref: float = 10.0,
    terrain: str = "flat",
    grid: int = 16,
    line_length: float = 30.0,
    gust_intensity: float = 0.0,
    seed: int = 0,
) -> Wind:
    """A wind model by name: ``uniform``, ``log`` or ``fluid`` (stable fluids over ``terrain``),
    with seeded gusts of ``gust_intensity`` (σ/U) on top when > 0. Speeds m/s, lengths m."""
    if model in ("uniform", "log"):
        base: Wind = AnalyticWind(speed, direction_deg, model, z_ref, z0)
    elif model == "fluid":
        base = fluid.make_wind(
            terrain,
            grid=grid,
            params=fluid.play_params(grid),
            speed=speed,
            direction_deg=direction_deg,
            z0=z0,
            line_length=line_length,
        )
    else:
        raise ValueError(f"unknown wind model {model!r}; choose uniform, log or fluid")
    if gust_intensity > 0:
        return gusts.GustyWind(base, intensity=gust_intensity, seed=seed)
    return base


def terrain_of(model: Wind) -> Heightfield | None:
    """``model.terrain()``: the heightfield the wind flows over, None for open flat ground.

    The simulation's ground contact should use the same ground: ``SimParams(terrain=...)``.
    """
    return model.terrain()


def terrain_heading_of(model: Wind) -> float:
    """``model.heading_deg``: direction (deg from +X toward +Y) of the terrain's +x axis (a
    fluid's wind direction; the fluid lays its grid out along the wind), 0 for an analytic wind."""
    return float(model.heading_deg)
