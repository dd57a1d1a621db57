"""The fluid wind's set-up and state: the box it covers, its parameters, the static grid voxelised
from the terrain, and the velocity and pressure arrays one fluid step updates (:func:`step`,
:class:`FluidWind` and the method's overview: physics.wind.fluid).

Grid layout (cells (nx, ny, nz), spacing (hx, hy, hz) m, origin at the domain's min corner):

- ``u`` (nx+1, ny, nz) m/s at x-faces x0 + i·hx, cell-centred in y and z; likewise
  ``v`` (nx, ny+1, nz) and ``w`` (nx, ny, nz+1).
- ``p`` (nx+2, ny+2, nz+2): pressure·dt/ρ (m²/s) at cell centres with one ghost layer all round
  (cell (i, j, k) is ``p[i+1, j+1, k+1]``); ghosts stay 0, which is the outflow's p = 0.

Boundary values (inflow profile, zero normal velocity on walls and terrain faces) are fixed in
time: faces that are not "free" (:class:`Grid`'s masks) are never changed by any phase, so they
are imposed once, here.

Pure numerics: numbers in, numbers out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from physics import terrain as terrain_mod
from physics.wind import field as wind  # the package's core (protocol, WindField, samplers)

MIN_CELLS = 8
MAX_CELLS = 128


# ---------------------------------------------------------------------------------------------
# Parameters and static grid


@dataclass(frozen=True)
class Domain:
    """The box the fluid covers; extent is separate from resolution.

    origin: (3,) m, world position of the min corner (x_min, y_min, z_min = 0: the floor).
    size: (3,) m, box lengths (Lx, Ly, Lz).
    cells: (nx, ny, nz), each in [8, 128].
    """

    origin: tuple[float, float, float]
    size: tuple[float, float, float]
    cells: tuple[int, int, int]

    def __post_init__(self) -> None:
        cells = tuple(int(c) for c in self.cells)
        if len(cells) != 3 or any(c != c0 for c, c0 in zip(cells, self.cells, strict=True)):
            raise ValueError(f"cells must be three integers, got {self.cells}")
        for axis, c in zip("xyz", cells, strict=True):
            if not MIN_CELLS <= c <= MAX_CELLS:
                raise ValueError(
                    f"grid must have {MIN_CELLS}..{MAX_CELLS} cells per axis, got {c} along {axis}"
                )
        if not all(math.isfinite(s) and s > 0 for s in self.size):
            raise ValueError(f"domain size must be finite and > 0 m, got {self.size}")
        if not all(math.isfinite(o) for o in self.origin):
            raise ValueError(f"domain origin must be finite, got {self.origin}")
        object.__setattr__(self, "cells", cells)

    @property
    def spacing(self) -> tuple[float, float, float]:
        """(hx, hy, hz) m, cell sizes."""
        return tuple(s / c for s, c in zip(self.size, self.cells, strict=True))  # type: ignore[return-value]

    @property
    def extent_xy(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) m, the footprint (what the terrain must cover)."""
        (x0, y0, _), (lx, ly, _) = self.origin, self.size
        return (x0, x0 + lx, y0, y0 + ly)

    def cell_centres(self, axis: int) -> np.ndarray:
        """Cell-centre coordinates along ``axis`` (0, 1, 2): (n,) m."""
        h = self.spacing[axis]
        return self.origin[axis] + (np.arange(self.cells[axis]) + 0.5) * h


def cells_of(grid: int | tuple[int, int, int]) -> tuple[int, int, int]:
    """(nx, ny, nz) cells of ``grid``: an int for all three axes, or three ints."""
    if isinstance(grid, int | np.integer):
        return (int(grid),) * 3  # type: ignore[return-value]
    g = tuple(int(c) for c in grid)
    if len(g) != 3:
        raise ValueError(f"grid must be an int or three ints, got {grid}")
    return g  # type: ignore[return-value]


def domain_for_line(
    line_length_m: float,
    grid: int | tuple[int, int, int] = 16,
    hand_height_m: float = 1.0,
    upwind_frac: float = 0.25,
    margin_frac: float = 0.1,
) -> Domain:
    """A domain that always holds the kite and its whole line.

    The kite can reach any point of the downwind half-ball of radius ``line_length_m`` around the
    hand at (0, 0, ``hand_height_m``): x ∈ [0, L], y ∈ [−L, L], z ≤ hand + L. The box adds a
    margin of ``margin_frac``·L on every side of that and ``upwind_frac``·L upwind of the hand, so
    the inflow has room to adjust before it reaches the flyer.

    line_length_m: m, > 0. grid: cells per axis (int) or (nx, ny, nz), each 8..128.
    Returns a :class:`Domain` with z_min = 0.
    """
    L = float(line_length_m)
    if not (math.isfinite(L) and L > 0):
        raise ValueError(f"line length must be finite and > 0 m, got {line_length_m}")
    if not (upwind_frac > 0 and margin_frac > 0):
        raise ValueError(f"margins must be > 0, got upwind {upwind_frac}, margin {margin_frac}")
    m = margin_frac * L
    origin = (-upwind_frac * L, -(L + m), 0.0)
    size = ((upwind_frac + 1.0) * L + m, 2.0 * (L + m), hand_height_m + L + m)
    return Domain(origin, size, cells_of(grid))


def check_line_fits(
    domain: Domain, line_length_m: float, hand: tuple[float, float, float] = (0.0, 0.0, 1.0)
) -> None:
    """Raise ValueError unless the downwind half-ball of the line (radius m) around ``hand`` (m)
    lies inside ``domain``: the kite must never leave the wind grid."""
    L = float(line_length_m)
    if not (math.isfinite(L) and L > 0):
        raise ValueError(f"line length must be finite and > 0 m, got {line_length_m}")
    (x0, y0, z0), (lx, ly, lz) = domain.origin, domain.size
    hx, hy, hz = hand
    need = {
        "upwind face x_min": (x0, hx, "below"),
        "downwind face x_max": (x0 + lx, hx + L, "above"),
        "side y_min": (y0, hy - L, "below"),
        "side y_max": (y0 + ly, hy + L, "above"),
        "lid z_max": (z0 + lz, hz + L, "above"),
    }
    for name, (have, want, side) in need.items():
        # The hand must be strictly inside upwind (the inflow face is no place to stand).
        ok = have < want if side == "below" else have >= want
        if not ok:
            raise ValueError(
                f"a {L:.4g} m line from the hand at {hand} does not fit the wind domain: "
                f"{name} is at {have:.4g} m, needs to be {side} {want:.4g} m "
                f"(use fluid.domain_for_line)"
            )


@dataclass(frozen=True)
class FluidParams:
    """Static parameters of the fluid wind.

    speed: m/s, inflow speed at ``z_ref`` (log law) or everywhere (uniform). >= 0.
    profile: ``"log"`` (U(z) = speed·ln(z/z0)/ln(z_ref/z0), z above the inflow column's ground)
        or ``"uniform"``.
    z_ref: m, reference height of ``speed``. z0: m, roughness length (short grass ≈ 0.03).
    fluid_dt: s, the fluid's own time step (:class:`FluidWind` steps it when due).
    viscosity: m²/s, kinematic viscosity of an implicit diffusion phase. Default 0: air's 1.5e-5
        is negligible at metre cells and the semi-Lagrangian step's numerical diffusion dominates;
        a larger value is an eddy-viscosity knob, not air.
    advection: ``"semi_lagrangian"`` (Stam 1999) or ``"maccormack"`` (Selle et al. 2008, less
        numerical diffusion, about 3× the advection cost; reverts to semi-Lagrangian where it
        would overshoot the values it interpolates).
    solver: ``"sor"`` (red-black SOR warm-started from the last step, for play) or ``"exact"``
        (sparse LU factorised once per grid; divergence at round-off, for tests and summaries).
    tol: dimensionless, SOR stops when max|∇·u| ≤ tol·speed/h_min (checked every ``check_every``
        sweeps). max_iter: SOR sweeps per projection at most (bounds the cost of a play step).
    omega: SOR over-relaxation in (0, 2); None picks 2/(1 + sin(π/n_max)) for the grid.
    diffuse_iter: Jacobi sweeps of the diffusion phase.
    cfl_max: :class:`FluidWind` splits a fluid step into substeps so that max|u_d|·dt/h_d stays
        within this (semi-Lagrangian advection stays stable past 1, but back-traces then jump
        over terrain cells).
    guard_factor: a safety net, not physics: :class:`FluidWind` resets the flow to its spun-up
        state (and turns to semi-Lagrangian advection) if any velocity component exceeds this
        times the inflow's top speed (at least 1 m/s). No terrain here speeds the flow up by more
        than 1.3×; a runaway passes 3× within seconds of leaving the physical range.
    """

    speed: float = 5.0
    profile: str = "log"
    z_ref: float = 10.0
    z0: float = 0.03
    fluid_dt: float = 0.01
    viscosity: float = 0.0
    advection: str = "semi_lagrangian"
    solver: str = "sor"
    tol: float = 1e-3
    max_iter: int = 40
    omega: float | None = None
    check_every: int = 5
    diffuse_iter: int = 10
    cfl_max: float = 1.0
    guard_factor: float = 3.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.speed) and self.speed >= 0):
            raise ValueError(f"wind speed must be finite and >= 0 m/s, got {self.speed}")
        if self.profile not in ("log", "uniform"):
            raise ValueError(f"inflow profile must be 'log' or 'uniform', got {self.profile!r}")
        if not (self.z0 > 0 and self.z_ref > self.z0):
            raise ValueError(f"log law needs 0 < z0 < z_ref, got z0={self.z0}, z_ref={self.z_ref}")
        if not (math.isfinite(self.fluid_dt) and self.fluid_dt > 0):
            raise ValueError(f"fluid_dt must be finite and > 0 s, got {self.fluid_dt}")
        if not self.viscosity >= 0:
            raise ValueError(f"viscosity must be >= 0 m²/s, got {self.viscosity}")
        if self.advection not in ("semi_lagrangian", "maccormack"):
            raise ValueError(f"advection must be semi_lagrangian or maccormack: {self.advection!r}")
        if self.solver not in ("sor", "exact"):
            raise ValueError(f"solver must be 'sor' or 'exact', got {self.solver!r}")
        if not (self.tol > 0 and self.max_iter >= 1 and self.check_every >= 1):
            raise ValueError(
                f"need tol > 0, max_iter >= 1, check_every >= 1: {self.tol}, {self.max_iter}, "
                f"{self.check_every}"
            )
        if self.omega is not None and not 0 < self.omega < 2:
            raise ValueError(f"SOR omega must be in (0, 2), got {self.omega}")
        if not (self.cfl_max > 0 and self.guard_factor > 1):
            raise ValueError(
                f"need cfl_max > 0 and guard_factor > 1, got {self.cfl_max}, {self.guard_factor}"
            )


@dataclass(frozen=True)
class Grid:
    """Static geometry of one fluid set-up (built by :func:`make_grid`; do not mutate).

    domain: the box. terrain: the heightfield it was voxelised from. params: the inflow's.
    solid: (nx, ny, nz) bool, cells whose centre lies below the ground.
    free_u, free_v, free_w: uint8 face masks (shapes of u, v, w): 1 where the velocity evolves
        (faces between two fluid cells, and the outflow face of a fluid cell); others keep their
        boundary value for ever.
    ax, ay, az: float64 face coefficients 1/h_d² on pressure-coupled faces, 0 elsewhere (shapes
        of u, v, w). idiag: (nx, ny, nz) 1/Σ coefficients for fluid cells, 0 for solid.
    u_in: (ny, nz) m/s, inflow profile on the upwind face (0 against terrain).
    ground: (nx, ny) m, top of the voxelised ground per column.
    """

    domain: Domain
    terrain: terrain_mod.Heightfield
    params: FluidParams
    solid: np.ndarray
    free_u: np.ndarray
    free_v: np.ndarray
    free_w: np.ndarray
    ax: np.ndarray
    ay: np.ndarray
    az: np.ndarray
    idiag: np.ndarray
    u_in: np.ndarray
    ground: np.ndarray
    cache: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)


def inflow_profile(params: FluidParams, domain: Domain, ground_top: np.ndarray) -> np.ndarray:
    """Inflow speed (ny, nz) m/s at the upwind face's cell centres.

    ground_top: (ny,) m, voxelised ground height of the first column. Log law per
    :func:`physics.wind.log_law`, with z the height above that ground; 0 inside the ground.
    """
    zc = domain.cell_centres(2)
    return _profile(params, zc[None, :] - ground_top[:, None])


def _profile(params: FluidParams, above: np.ndarray) -> np.ndarray:
    """Inflow-profile speed (m/s) at heights ``above`` (any shape, m above the ground)."""
    if params.profile == "uniform":
        prof = np.full_like(above, params.speed)
    else:
        prof = wind.log_law(above, params.speed, params.z_ref, params.z0)
    return np.where(above > 0, prof, 0.0)


def make_grid(domain: Domain, heightfield: terrain_mod.Heightfield, params: FluidParams) -> Grid:
    """Voxelise ``heightfield`` into ``domain`` and build the static masks and coefficients.

    Raises ValueError if the terrain reaches within two cells of the lid (the flow would be cut
    off) or if the terrain at the launch point is buried (checked by the Heightfield itself).
    """
    nx, ny, nz = domain.cells
    hx, hy, hz = domain.spacing
    xc, yc, zc = (domain.cell_centres(a) for a in range(3))
    h = heightfield.height_at(xc[:, None], yc[None, :])
    top = domain.origin[2] + domain.size[2]
    if h.max() > top - 2 * hz:
        raise ValueError(
            f"terrain {heightfield.name!r} reaches {h.max():.4g} m, within two cells of the lid at "
            f"{top:.4g} m: raise the domain or lower the terrain"
        )
    solid = zc[None, None, :] < h[:, :, None]
    fluid = ~solid
    ground = domain.origin[2] + solid.sum(axis=2) * hz

    fu = np.zeros((nx + 1, ny, nz), np.uint8)
    fu[1:nx] = fluid[:-1] & fluid[1:]
    fu[nx] = fluid[-1]  # outflow face
    fv = np.zeros((nx, ny + 1, nz), np.uint8)
    fv[:, 1:ny] = fluid[:, :-1] & fluid[:, 1:]  # j = 0, ny: free-slip walls, v = 0
    fw = np.zeros((nx, ny, nz + 1), np.uint8)
    fw[:, :, 1:nz] = fluid[:, :, :-1] & fluid[:, :, 1:]  # k = 0 floor, k = nz lid
    ax = fu * (1.0 / hx**2)
    ay = fv * (1.0 / hy**2)
    az = fw * (1.0 / hz**2)
    diag = ax[:-1] + ax[1:] + ay[:, :-1] + ay[:, 1:] + az[:, :, :-1] + az[:, :, 1:]
    if np.any(fluid & (diag == 0)):
        raise ValueError("terrain leaves fluid cells with no open face (enclosed pockets)")
    idiag = np.where(fluid, 1.0 / np.where(diag > 0, diag, 1.0), 0.0)
    u_in = inflow_profile(params, domain, ground[0] - domain.origin[2])
    u_in = np.where(fluid[0], u_in, 0.0)
    return Grid(domain, heightfield, params, solid, fu, fv, fw, ax, ay, az, idiag, u_in, ground)


# ---------------------------------------------------------------------------------------------
# State


@dataclass
class FluidState:
    """Dynamic state; :func:`step` updates these arrays in place.

    u (nx+1, ny, nz), v (nx, ny+1, nz), w (nx, ny, nz+1): face velocities m/s.
    p: (nx+2, ny+2, nz+2) m²/s, pressure·dt/ρ with ghosts (warm start of the next solve).
    t: s, fluid time. steps: fluid steps taken.
    residual: 1/s, max |∇·u| after the last projection. iterations: SOR sweeps it took (0: exact).
    cfl: the last step's CFL number max|u_d|·dt/h_d. cfl_peak: the largest of any step.
    p_dt: s, the dt ``p`` was solved for (p scales with dt; rescaled when dt changes).
    split_steps: fluid steps :class:`FluidWind` split into substeps to keep the CFL number within
        ``cfl_max``; substeps_max: the most substeps one of them took (1: none split).
    runaways: times :class:`FluidWind` found the flow past its guard and reset it.
    """

    u: np.ndarray
    v: np.ndarray
    w: np.ndarray
    p: np.ndarray
    t: float = 0.0
    steps: int = 0
    residual: float = 0.0
    iterations: int = 0
    cfl: float = 0.0
    cfl_peak: float = 0.0
    p_dt: float = 0.0
    split_steps: int = 0
    substeps_max: int = 1
    runaways: int = 0
    scratch: dict[str, np.ndarray] = field(default_factory=dict, repr=False)


def initial_state(grid: Grid, t: float = 0.0) -> FluidState:
    """The inflow profile copied downstream over every column (by height above its own ground),
    not yet divergence-free: a projection or a spin-up makes it a flow."""
    nx, ny, nz = grid.domain.cells
    # Each column gets the inflow profile by height above its own ground: a good first guess
    # that the projection then corrects.
    cols = np.minimum(np.arange(nx + 1), nx - 1)
    above = (
        grid.domain.cell_centres(2)[None, None, :]
        - (grid.ground[cols] - grid.domain.origin[2])[:, :, None]
    )
    u = _profile(grid.params, above) * grid.free_u
    u[0] = grid.u_in
    v = np.zeros((nx, ny + 1, nz))
    w = np.zeros((nx, ny, nz + 1))
    p = np.zeros((nx + 2, ny + 2, nz + 2))
    return FluidState(u, v, w, p, t=t)


def buffer(state: FluidState, name: str, like: np.ndarray) -> np.ndarray:
    """The state's scratch array ``name``, shaped like ``like`` (made on first use, kept after)."""
    b = state.scratch.get(name)
    if b is None or b.shape != like.shape:
        b = np.empty_like(like)
        state.scratch[name] = b
    return b


# fastmath: the kernels have no NaN/inf to preserve and reassociation only moves round-off.
# nogil: the app's GUI and network threads keep running while the fluid steps.
JIT = {"cache": True, "fastmath": True, "error_model": "numpy", "nogil": True}
"""The numba options of the fluid's kernels (physics.wind.fluid_advect, fluid_projection, fluid)."""
