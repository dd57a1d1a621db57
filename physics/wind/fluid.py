"""Wind over terrain: Stam's stable fluids on a staggered (MAC) grid covering the flying field.

The paper (§4.1, Fig. 12) drives a 16³ stable-fluids grid with a force on a plane and samples it at
the bridle. Here the wind *enters* through the upwind face (x = x_min) with a log-law (or uniform)
profile, leaves through the downwind face, slides along free-slip side walls, lid and floor, and
flows around solid terrain cells voxelised from a :class:`physics.terrain.Heightfield`.

One fluid step (:func:`step`), the method as named phases::

    advect      u* = u(x − u·dt)            semi-Lagrangian (or MacCormack), on the MAC faces
    diffuse     (1 − ν dt ∇²) u** = u*      optional, Jacobi; ν = 0 by default
    project     ∇·(∇p) = ∇·u**,  u = u** − ∇p    pressure solve over fluid cells (SOR or exact)

Boundary values (inflow profile, zero normal velocity on walls and terrain faces) are fixed in
time: faces that are not "free" are never changed by any phase, so they are imposed once.

Grid layout (cells (nx, ny, nz), spacing (hx, hy, hz) m, origin at the domain's min corner):

- ``u`` (nx+1, ny, nz) m/s at x-faces x0 + i·hx, cell-centred in y and z; likewise
  ``v`` (nx, ny+1, nz) and ``w`` (nx, ny, nz+1).
- ``p`` (nx+2, ny+2, nz+2): pressure·dt/ρ (m²/s) at cell centres with one ghost layer all round
  (cell (i, j, k) is ``p[i+1, j+1, k+1]``); ghosts stay 0, which is the outflow's p = 0.

Because the discrete divergence and gradient of a MAC grid are adjoint, the projection is exact up
to the pressure solver's tolerance: ``solver="exact"`` (sparse LU, factorised once per grid)
leaves |∇·u| at round-off; ``solver="sor"`` (red-black SOR warm-started from the last step, for
play) stops at ``tol``·U/h or ``max_iter`` sweeps.

Stability: the advection is unconditionally stable (semi-Lagrangian; MacCormack limited by
reverting to it) and the projection is exact up to the solver's tolerance; what made the flow run
away was the boundaries' treatment in the advection (see :func:`_sample_to`). On top,
:class:`FluidWind` keeps every step within ``cfl_max`` by substeps and resets a flow that passes
a guard; what it did is recorded in the state and told once through :meth:`FluidWind.notices`.

This module is pure: numbers in, numbers out. It never warns, prints, sleeps or reads a clock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numba as nb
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


def _cells(grid: int | tuple[int, int, int]) -> tuple[int, int, int]:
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
    return Domain(origin, size, _cells(grid))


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


# ---------------------------------------------------------------------------------------------
# Kernels

# fastmath: the kernels have no NaN/inf to preserve and reassociation only moves round-off.
# nogil: the app's GUI and network threads keep running while the fluid steps.
_JIT = {"cache": True, "fastmath": True, "error_model": "numpy", "nogil": True}


@nb.njit(inline="always", **_JIT)
def _trilerp(q, fx, fy, fz):
    mx, my, mz = q.shape
    fx = min(max(fx, 0.0), mx - 1.0)
    fy = min(max(fy, 0.0), my - 1.0)
    fz = min(max(fz, 0.0), mz - 1.0)
    i = min(int(fx), mx - 2)
    j = min(int(fy), my - 2)
    k = min(int(fz), mz - 2)
    tx = fx - i
    ty = fy - j
    tz = fz - k
    c00 = q[i, j, k] + tx * (q[i + 1, j, k] - q[i, j, k])
    c10 = q[i, j + 1, k] + tx * (q[i + 1, j + 1, k] - q[i, j + 1, k])
    c01 = q[i, j, k + 1] + tx * (q[i + 1, j, k + 1] - q[i, j, k + 1])
    c11 = q[i, j + 1, k + 1] + tx * (q[i + 1, j + 1, k + 1] - q[i, j + 1, k + 1])
    c0 = c00 + ty * (c10 - c00)
    c1 = c01 + ty * (c11 - c01)
    return c0 + tz * (c1 - c0), i, j, k


@nb.njit(inline="always", **_JIT)
def _sample_to(q, fx, fy, fz, out, lo, hi, bounds, inflow, forward, i, j, k):
    """out[i, j, k] = trilinear q at index coordinates (fx, fy, fz); limiter bounds if asked.

    Along x the clamped interpolation would copy the edge value for a back-trace that leaves the
    grid. Two edges need the air beyond them instead, or the edge cells keep whatever the
    projection leaves in them, never washed out, and the flow runs away (about 100 s at 16³ over
    the hill, with MacCormack's low dissipation):

    - upstream, with ``inflow`` (q is v or w, cell-centred in x): the inflow face at fx = −0.5
      carries no cross-flow, so the value blends toward 0 there (u's own inflow face is q[0]);
    - downstream, past the last index (a trace lands there only where the flow runs back in
      through the outflow face): the air re-entering comes from rest, blending toward 0 one
      cell out. This is a backflow condition, a modelling choice: with a copied edge a backflow
      feeds itself, since the outflow's p = 0 does not resist it.
    """
    val, ii, jj, kk = _trilerp(q, fx, fy, fz)
    top = q.shape[0] - 1.0
    keep = 1.0
    if inflow and fx < 0.0:
        keep = max(1.0 + 2.0 * fx, 0.0)
    elif forward and fx > top:
        keep = max(1.0 - (fx - top), 0.0)
    out[i, j, k] = val * keep
    if bounds:
        m0 = q[ii, jj, kk]
        m1 = m0
        for di in range(2):
            for dj in range(2):
                for dk in range(2):
                    s = q[ii + di, jj + dj, kk + dk]
                    m0 = min(m0, s)
                    m1 = max(m1, s)
        if keep < 1.0:
            m0 = min(m0, 0.0)
            m1 = max(m1, 0.0)
        lo[i, j, k] = m0
        hi[i, j, k] = m1


# Semi-Lagrangian advection of a face field q (staggered like u, v or w) by the velocity (u, v, w):
# one kernel per staggering so the inner loop has no axis branch. sx, sy, sz = dt/h_d (s/m).
# Non-free faces copy q. With ``bounds``, the min/max of the 8 samples go to lo/hi (MacCormack's
# limiter). Each returns the CFL number max |vel_d|·|dt|/h_d over its free faces. Past the y and
# z edges the clamped interpolation copies the edge (zero gradient: free slip on walls, lid and
# floor); along x see _sample_to (inflow and backflow conditions).


@nb.njit(**_JIT)
def _advect_x(q, u, v, w, free, sx, sy, sz, out, lo, hi, bounds, forward):
    mx, my, mz = q.shape
    nx = v.shape[0]
    cfl = 0.0
    for i in range(mx):
        i0 = max(i - 1, 0)
        i1 = min(i, nx - 1)
        for j in range(my):
            for k in range(mz):
                if free[i, j, k] == 0:
                    out[i, j, k] = q[i, j, k]
                    continue
                dx = sx * u[i, j, k]
                dy = sy * 0.25 * (v[i0, j, k] + v[i0, j + 1, k] + v[i1, j, k] + v[i1, j + 1, k])
                dz = sz * 0.25 * (w[i0, j, k] + w[i0, j, k + 1] + w[i1, j, k] + w[i1, j, k + 1])
                cfl = max(cfl, abs(dx), abs(dy), abs(dz))
                _sample_to(q, i - dx, j - dy, k - dz, out, lo, hi, bounds, False, forward, i, j, k)
    return cfl


@nb.njit(**_JIT)
def _advect_y(q, u, v, w, free, sx, sy, sz, out, lo, hi, bounds, forward):
    mx, my, mz = q.shape
    ny = u.shape[1]
    cfl = 0.0
    for i in range(mx):
        for j in range(my):
            j0 = max(j - 1, 0)
            j1 = min(j, ny - 1)
            for k in range(mz):
                if free[i, j, k] == 0:
                    out[i, j, k] = q[i, j, k]
                    continue
                dx = sx * 0.25 * (u[i, j0, k] + u[i + 1, j0, k] + u[i, j1, k] + u[i + 1, j1, k])
                dy = sy * v[i, j, k]
                dz = sz * 0.25 * (w[i, j0, k] + w[i, j0, k + 1] + w[i, j1, k] + w[i, j1, k + 1])
                cfl = max(cfl, abs(dx), abs(dy), abs(dz))
                _sample_to(q, i - dx, j - dy, k - dz, out, lo, hi, bounds, True, forward, i, j, k)
    return cfl


@nb.njit(**_JIT)
def _advect_z(q, u, v, w, free, sx, sy, sz, out, lo, hi, bounds, forward):
    mx, my, mz = q.shape
    nz = u.shape[2]
    cfl = 0.0
    for i in range(mx):
        for j in range(my):
            for k in range(mz):
                if free[i, j, k] == 0:
                    out[i, j, k] = q[i, j, k]
                    continue
                k0 = max(k - 1, 0)
                k1 = min(k, nz - 1)
                dx = sx * 0.25 * (u[i, j, k0] + u[i + 1, j, k0] + u[i, j, k1] + u[i + 1, j, k1])
                dy = sy * 0.25 * (v[i, j, k0] + v[i, j + 1, k0] + v[i, j, k1] + v[i, j + 1, k1])
                dz = sz * w[i, j, k]
                cfl = max(cfl, abs(dx), abs(dy), abs(dz))
                _sample_to(q, i - dx, j - dy, k - dz, out, lo, hi, bounds, True, forward, i, j, k)
    return cfl


_ADVECT = (_advect_x, _advect_y, _advect_z)


@nb.njit(**_JIT)
def _maccormack_combine(q, fwd, bwd, lo, hi, free, out):
    """MacCormack's corrected value where it lies within the forward trace's 8 samples, else the
    semi-Lagrangian value ``fwd`` (Selle et al.'s revert rule). Clamping onto the range instead
    flattens every overshoot into a plateau at the extreme, which adds a little energy each step;
    at 100 fluid steps a second over the hill that alone ran the flow away within minutes."""
    mx, my, mz = q.shape
    for i in range(mx):
        for j in range(my):
            for k in range(mz):
                if free[i, j, k] == 0:
                    out[i, j, k] = q[i, j, k]
                    continue
                x = fwd[i, j, k] + 0.5 * (q[i, j, k] - bwd[i, j, k])
                out[i, j, k] = fwd[i, j, k] if (x < lo[i, j, k] or x > hi[i, j, k]) else x


@nb.njit(**_JIT)
def _diffuse(q, q0, free, alpha_x, alpha_y, alpha_z, iters, tmp):
    """Jacobi sweeps of (1 − ν dt ∇²) q = q0 on free faces; zero-gradient at the array edges.
    alpha_d = ν dt / h_d²."""
    mx, my, mz = q.shape
    denom = 1.0 + 2.0 * (alpha_x + alpha_y + alpha_z)
    for _ in range(iters):
        for i in range(mx):
            for j in range(my):
                for k in range(mz):
                    if free[i, j, k] == 0:
                        tmp[i, j, k] = q[i, j, k]
                        continue
                    c = q[i, j, k]
                    s = alpha_x * (
                        (q[i - 1, j, k] if i > 0 else c) + (q[i + 1, j, k] if i < mx - 1 else c)
                    )
                    s += alpha_y * (
                        (q[i, j - 1, k] if j > 0 else c) + (q[i, j + 1, k] if j < my - 1 else c)
                    )
                    s += alpha_z * (
                        (q[i, j, k - 1] if k > 0 else c) + (q[i, j, k + 1] if k < mz - 1 else c)
                    )
                    tmp[i, j, k] = (q0[i, j, k] + s) / denom
        q[:] = tmp


@nb.njit(**_JIT)
def _neg_divergence(u, v, w, idiag, hx, hy, hz, b):
    """b = −∇·u (1/s) in fluid cells, 0 in solid ones; returns max |∇·u|."""
    nx, ny, nz = b.shape
    m = 0.0
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                if idiag[i, j, k] == 0.0:
                    b[i, j, k] = 0.0
                    continue
                d = (
                    (u[i + 1, j, k] - u[i, j, k]) / hx
                    + (v[i, j + 1, k] - v[i, j, k]) / hy
                    + (w[i, j, k + 1] - w[i, j, k]) / hz
                )
                b[i, j, k] = -d
                m = max(m, abs(d))
    return m


@nb.njit(**_JIT)
def _sor(p, b, ax, ay, az, idiag, omega, sweeps):
    """Red-black SOR sweeps on A p = b (A = −∇² over fluid cells, p padded with zero ghosts)."""
    nx, ny, nz = b.shape
    for _ in range(sweeps):
        for color in range(2):
            for i in range(nx):
                for j in range(ny):
                    k0 = (i + j + color) & 1
                    for k in range(k0, nz, 2):
                        d = idiag[i, j, k]
                        if d == 0.0:
                            continue
                        I, J, K = i + 1, j + 1, k + 1
                        s = (
                            b[i, j, k]
                            + ax[i + 1, j, k] * p[I + 1, J, K]
                            + ax[i, j, k] * p[I - 1, J, K]
                            + ay[i, j + 1, k] * p[I, J + 1, K]
                            + ay[i, j, k] * p[I, J - 1, K]
                            + az[i, j, k + 1] * p[I, J, K + 1]
                            + az[i, j, k] * p[I, J, K - 1]
                        )
                        pc = p[I, J, K]
                        p[I, J, K] = pc + omega * (s * d - pc)


@nb.njit(**_JIT)
def _residual(p, b, ax, ay, az, idiag):
    """max |b − A p| over fluid cells: the divergence the gradient step would leave (1/s)."""
    nx, ny, nz = b.shape
    m = 0.0
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                d = idiag[i, j, k]
                if d == 0.0:
                    continue
                I, J, K = i + 1, j + 1, k + 1
                s = (
                    b[i, j, k]
                    + ax[i + 1, j, k] * p[I + 1, J, K]
                    + ax[i, j, k] * p[I - 1, J, K]
                    + ay[i, j + 1, k] * p[I, J + 1, K]
                    + ay[i, j, k] * p[I, J - 1, K]
                    + az[i, j, k + 1] * p[I, J, K + 1]
                    + az[i, j, k] * p[I, J, K - 1]
                )
                m = max(m, abs(s - p[I, J, K] / d))
    return m


@nb.njit(**_JIT)
def _subtract_gradient(u, v, w, p, free_u, free_v, free_w, hx, hy, hz):
    """u −= ∇p on free faces (the outflow face sees the zero ghost beyond it)."""
    nx, ny, nz = p.shape[0] - 2, p.shape[1] - 2, p.shape[2] - 2
    for i in range(nx + 1):
        for j in range(ny):
            for k in range(nz):
                if free_u[i, j, k]:
                    u[i, j, k] -= (p[i + 1, j + 1, k + 1] - p[i, j + 1, k + 1]) / hx
    for i in range(nx):
        for j in range(ny + 1):
            for k in range(nz):
                if free_v[i, j, k]:
                    v[i, j, k] -= (p[i + 1, j + 1, k + 1] - p[i + 1, j, k + 1]) / hy
    for i in range(nx):
        for j in range(ny):
            for k in range(nz + 1):
                if free_w[i, j, k]:
                    w[i, j, k] -= (p[i + 1, j + 1, k + 1] - p[i + 1, j + 1, k]) / hz


@nb.njit(**_JIT)
def _to_nodes(u, v, w, out):
    """Cell-centred velocities (nx, ny, nz, 3) from the faces (mean of the two faces)."""
    nx, ny, nz = out.shape[0], out.shape[1], out.shape[2]
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                out[i, j, k, 0] = 0.5 * (u[i, j, k] + u[i + 1, j, k])
                out[i, j, k, 1] = 0.5 * (v[i, j, k] + v[i, j + 1, k])
                out[i, j, k, 2] = 0.5 * (w[i, j, k] + w[i, j, k + 1])


# No fastmath here: the guard must see NaN and inf.
@nb.njit(cache=True, error_model="numpy", nogil=True)
def _absmax(q):
    """max |q| (inf if any element is not finite)."""
    m = 0.0
    for x in q.ravel():
        if not math.isfinite(x):
            return math.inf
        m = max(m, abs(x))
    return m


@nb.njit(cache=True, error_model="numpy", nogil=True)
def _speeds(u, v, w, hx, hy, hz):
    """(max_d max|u_d|/h_d 1/s, max_d max|u_d| m/s) over all faces, inf if any is not finite:
    dt times the first is the CFL number of a step of dt."""
    mu, mv, mw = _absmax(u), _absmax(v), _absmax(w)
    return max(mu / hx, mv / hy, mw / hz), max(mu, mv, mw)


# ---------------------------------------------------------------------------------------------
# Phases


def _buf(state: FluidState, name: str, like: np.ndarray) -> np.ndarray:
    b = state.scratch.get(name)
    if b is None or b.shape != like.shape:
        b = np.empty_like(like)
        state.scratch[name] = b
    return b


def advect(params: FluidParams, grid: Grid, state: FluidState, dt: float) -> float:
    """Advect u, v, w by themselves over ``dt`` s (in place). Returns the CFL number."""
    hx, hy, hz = grid.domain.spacing
    sx, sy, sz = dt / hx, dt / hy, dt / hz
    frees = (grid.free_u, grid.free_v, grid.free_w)
    fields = (state.u, state.v, state.w)
    outs = [_buf(state, f"adv{a}", q) for a, q in enumerate(fields)]
    cfl = 0.0
    if params.advection == "semi_lagrangian":
        dummy = state.scratch.setdefault("dummy", np.zeros((1, 1, 1)))
        for a in range(3):
            kern = _ADVECT[a]
            c = kern(fields[a], *fields, frees[a], sx, sy, sz, outs[a], dummy, dummy, False, True)
            cfl = max(cfl, c)
    else:
        for a in range(3):
            kern = _ADVECT[a]
            q = fields[a]
            lo, hi = _buf(state, f"lo{a}", q), _buf(state, f"hi{a}", q)
            bwd = _buf(state, f"bwd{a}", q)
            fwd = _buf(state, f"fwd{a}", q)
            c = kern(q, *fields, frees[a], sx, sy, sz, fwd, lo, hi, True, True)
            kern(fwd, *fields, frees[a], -sx, -sy, -sz, bwd, lo, hi, False, False)
            _maccormack_combine(q, fwd, bwd, lo, hi, frees[a], outs[a])
            cfl = max(cfl, c)
    # Swap buffers rather than copy: the old arrays become next step's scratch.
    state.scratch["adv0"], state.u = state.u, outs[0]
    state.scratch["adv1"], state.v = state.v, outs[1]
    state.scratch["adv2"], state.w = state.w, outs[2]
    return cfl


def diffuse(params: FluidParams, grid: Grid, state: FluidState, dt: float) -> None:
    """Implicit viscous diffusion (ν = ``params.viscosity``) of u, v, w over ``dt`` s, in place."""
    if params.viscosity <= 0:
        return
    hx, hy, hz = grid.domain.spacing
    nu_dt = params.viscosity * dt
    for a, (q, free) in enumerate(
        ((state.u, grid.free_u), (state.v, grid.free_v), (state.w, grid.free_w))
    ):
        q0 = q.copy()
        _diffuse(
            q,
            q0,
            free,
            nu_dt / hx**2,
            nu_dt / hy**2,
            nu_dt / hz**2,
            params.diffuse_iter,
            _buf(state, f"dif{a}", q),
        )


def _exact_factor(grid: Grid):
    """Sparse LU of A = −∇² over the fluid cells, cached on the grid (built once)."""
    if "lu" in grid.cache:
        return grid.cache["lu"]
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    nx, ny, nz = grid.domain.cells
    fluid = grid.idiag > 0
    index = -np.ones((nx, ny, nz), np.int64)
    index[fluid] = np.arange(int(fluid.sum()))
    rows, cols, vals = [], [], []
    diag = np.zeros(int(fluid.sum()))

    def couple(coef: np.ndarray, a_idx: np.ndarray, b_idx: np.ndarray) -> None:
        # coef on the face between cell a and cell b (b = −1: ghost or wall)
        m = coef > 0
        a, b, c = a_idx[m], b_idx[m], coef[m]
        np.add.at(diag, a[a >= 0], c[a >= 0])
        np.add.at(diag, b[b >= 0], c[b >= 0])
        both = (a >= 0) & (b >= 0)
        rows.extend([a[both], b[both]])
        cols.extend([b[both], a[both]])
        vals.extend([-c[both], -c[both]])

    pad = -np.ones((1, ny, nz), np.int64)
    couple(grid.ax, np.concatenate([pad, index]), np.concatenate([index, pad]))
    pad = -np.ones((nx, 1, nz), np.int64)
    couple(grid.ay, np.concatenate([pad, index], 1), np.concatenate([index, pad], 1))
    pad = -np.ones((nx, ny, 1), np.int64)
    couple(grid.az, np.concatenate([pad, index], 2), np.concatenate([index, pad], 2))
    n = diag.size
    r = np.concatenate([*rows, np.arange(n)])
    c = np.concatenate([*cols, np.arange(n)])
    val = np.concatenate([*vals, diag])
    A = sp.csc_matrix((val, (r, c)), shape=(n, n))
    # Minimum-degree ordering on A + Aᵀ suits this symmetric matrix: ~3× faster than COLAMD.
    lu = spla.splu(A, permc_spec="MMD_AT_PLUS_A", options={"SymmetricMode": True})
    grid.cache["lu"] = (lu, fluid)
    return grid.cache["lu"]


def project(params: FluidParams, grid: Grid, state: FluidState, solver: str | None = None) -> None:
    """Make (u, v, w) divergence-free over the fluid cells, in place.

    solver: ``"sor"`` or ``"exact"``; None uses ``params.solver``. Sets ``state.residual``
    (max |∇·u| after, 1/s) and ``state.iterations`` (SOR sweeps; 0 for exact).
    """
    solver = params.solver if solver is None else solver
    hx, hy, hz = grid.domain.spacing
    nx, ny, nz = grid.domain.cells
    b = _buf(state, "rhs", grid.idiag)
    _neg_divergence(state.u, state.v, state.w, grid.idiag, hx, hy, hz, b)
    if solver == "exact":
        lu, fluid = _exact_factor(grid)
        state.p[1:-1, 1:-1, 1:-1][fluid] = lu.solve(b[fluid])
        state.iterations = 0
    elif solver == "sor":
        omega = params.omega
        if omega is None:
            omega = 2.0 / (1.0 + math.sin(math.pi / max(nx, ny, nz)))
        target = params.tol * max(params.speed, 1e-6) / min(hx, hy, hz)
        # A residual check costs about one sweep: start checking a batch short of what the
        # last (warm) solve needed, so a steady flow pays for one or two checks, not many.
        n = max(params.check_every, state.iterations - params.check_every)
        done, res = 0, math.inf
        if state.cfl < 0.1 and state.iterations <= params.check_every:
            # A small step (CFL < 0.1: the fluid stepped at the kite's rate) after a quick solve:
            # the warm start may already be within tolerance, and one residual costs a fifth of
            # a batch. (At larger CFL the check rarely pays and skipping costs later sweeps.)
            res = _residual(state.p, b, grid.ax, grid.ay, grid.az, grid.idiag)
            if res <= target:
                n = 0
        while n > 0 and done < params.max_iter:
            n = min(n, params.max_iter - done)
            _sor(state.p, b, grid.ax, grid.ay, grid.az, grid.idiag, omega, n)
            done += n
            res = _residual(state.p, b, grid.ax, grid.ay, grid.az, grid.idiag)
            if res <= target:
                break
            n = params.check_every
        state.iterations = done
    else:
        raise ValueError(f"solver must be 'sor' or 'exact', got {solver!r}")
    _subtract_gradient(
        state.u, state.v, state.w, state.p, grid.free_u, grid.free_v, grid.free_w, hx, hy, hz
    )
    if solver == "sor":
        state.residual = res  # b − A p is exactly the divergence the gradient step leaves
    else:
        state.residual = _neg_divergence(state.u, state.v, state.w, grid.idiag, hx, hy, hz, b)


def step(params: FluidParams, grid: Grid, state: FluidState, dt: float) -> FluidState:
    """Advance the fluid by ``dt`` s: advect, diffuse, project. Mutates and returns ``state``.

    Records the step's CFL number in ``state.cfl`` (and ``state.cfl_peak``); it does not limit
    it: :class:`FluidWind` picks steps within ``params.cfl_max``.
    """
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"fluid dt must be finite and > 0 s, got {dt}")
    state.cfl = advect(params, grid, state, dt)
    state.cfl_peak = max(state.cfl_peak, state.cfl)
    diffuse(params, grid, state, dt)
    if state.p_dt > 0 and state.p_dt != dt:
        state.p *= dt / state.p_dt  # p ≈ dt·pressure/ρ: keep the warm start a good guess
    state.p_dt = dt
    project(params, grid, state)
    state.t += dt
    state.steps += 1
    return state


def divergence(grid: Grid, state: FluidState) -> np.ndarray:
    """∇·u (nx, ny, nz) 1/s in fluid cells (0 in solid cells)."""
    b = np.empty_like(grid.idiag)
    hx, hy, hz = grid.domain.spacing
    _neg_divergence(state.u, state.v, state.w, grid.idiag, hx, hy, hz, b)
    return -b


def node_velocities(grid: Grid, state: FluidState, out: np.ndarray | None = None) -> np.ndarray:
    """Cell-centred velocities (nx, ny, nz, 3) m/s, the nodes of the sampled wind field (their
    grid origin is the first cell centre, see :func:`grid_meta`)."""
    nx, ny, nz = grid.domain.cells
    if out is None:
        out = np.empty((nx, ny, nz, 3))
    _to_nodes(state.u, state.v, state.w, out)
    return out


def grid_meta(grid: Grid, t0: float, t1: float) -> np.ndarray:
    """WindField.grid_meta (8,): node origin (first cell centre) m, spacing m, t0 s, t1 s."""
    h = np.array(grid.domain.spacing)
    o = np.array(grid.domain.origin) + 0.5 * h
    return np.array([*o, *h, t0, t1])


# ---------------------------------------------------------------------------------------------
# The Wind model


class FluidWind:
    """The fluid as a :class:`physics.wind.Wind`.

    The fluid runs at its own rate, ``params.fluid_dt`` (default 10 ms), while the kite steps at
    its own (1 ms by default). ``advance(t, dt)`` steps the fluid until its time reaches ``t + dt``,
    so the fluid runs at most one fluid step ahead of the kite; :meth:`field` hands out the last
    two snapshots (``grid0`` at ``t0``, ``grid1`` at ``t1``) and :func:`physics.wind.sample_into`
    blends them linearly in time, so the wind a mass sees is continuous in t between fluid steps.

    Stability in use, whatever the caller's step pattern: every fluid step is split into as many
    substeps as keep its CFL number within ``params.cfl_max`` (from the flow's current top
    speed), and after every step a guard checks the flow against ``params.guard_factor`` times the
    inflow's top speed; past it (or not finite) the flow is reset to the spun-up one, which is
    divergence-free. Neither happens in a healthy flow at the play settings; each is recorded in
    :attr:`state` and told once through :meth:`notices`.

    params, domain, heightfield: the set-up. t0: s, the start time.
    line_length_m: if given, checked to fit (see :func:`check_line_fits`) with the hand at
        (0, 0, ``heightfield.hand_height``).
    direction_deg: the wind direction (deg from +X toward +Y): the grid, its terrain and its flow
        are laid out in their own frame, +x downwind, turned by this angle about the world z axis
        through the origin; :attr:`heading_deg` tells the simulation and the renderer.
    """

    # Substeps per fluid step at most; the guard keeps the need far below (at 3× the inflow's
    # speed a 64³ step of 50 ms at 15 m/s needs 6). Past it the step runs over cfl_max.
    MAX_SUBSTEPS = 32

    def __init__(
        self,
        params: FluidParams,
        domain: Domain,
        heightfield: terrain_mod.Heightfield,
        t0: float = 0.0,
        line_length_m: float | None = None,
        direction_deg: float = 0.0,
    ) -> None:
        self._heading_deg = float(direction_deg)
        if line_length_m is not None:
            check_line_fits(domain, line_length_m, (0.0, 0.0, heightfield.hand_height))
        self.params = params
        self.grid = make_grid(domain, heightfield, params)
        self.state = initial_state(self.grid, t0)
        # A first projection converged harder than a play step, so the warm start starts sane.
        project(replace(params, max_iter=max(params.max_iter, 400)), self.grid, self.state)
        self.state.p[...] = 0.0  # that p undid the initial guess, not a time step's divergence
        self._g0 = node_velocities(self.grid, self.state)
        self._g1 = self._g0.copy()
        self._meta = grid_meta(self.grid, t0, t0)
        # m/s: the guard's bound (speed 0 still allows the projection's round-off).
        self._guard = params.guard_factor * max(float(np.abs(self.grid.u_in).max()), 1.0)
        self._keep_steady()
        self._said: set[str] = set()
        self._news: list[str] = []

    def _keep_steady(self) -> None:
        """Remember the current (divergence-free) flow as the one a runaway returns to."""
        s = self.state
        self._steady = (s.u.copy(), s.v.copy(), s.w.copy())
        self._rate = _speeds(s.u, s.v, s.w, *self.grid.domain.spacing)[0]

    def _notice(self, kind: str, message: str) -> None:
        if kind not in self._said:
            self._said.add(kind)
            self._news.append(message)

    def notices(self) -> list[str]:
        """Human-readable notices raised since the last call, each kind once in this wind's life:
        ``cfl`` (a fluid step needed substeps to stay within ``cfl_max``) and ``runaway`` (the
        guard reset the flow)."""
        news, self._news = self._news, []
        return news

    def _fluid_step(self, dt: float) -> None:
        """One fluid step of ``dt`` s, split into substeps within ``cfl_max``, then the guard."""
        s, p = self.state, self.params
        need = dt * self._rate / p.cfl_max
        n = max(1, math.ceil(need - 1e-9)) if need < self.MAX_SUBSTEPS else self.MAX_SUBSTEPS
        if n > 1:
            s.split_steps += 1
            s.substeps_max = max(s.substeps_max, n)
            self._notice(
                "cfl",
                f"fluid CFL number {dt * self._rate:.3g} over {p.cfl_max:g} at fluid_dt = {dt:g} s "
                f"on {min(self.grid.domain.spacing):.3g} m cells: the fluid now takes substeps "
                f"({n} here) to stay within it",
            )
        for _ in range(n):
            step(p, self.grid, s, dt / n)
        rate, top = _speeds(s.u, s.v, s.w, *self.grid.domain.spacing)
        if not top <= self._guard:
            self._runaway(top)
            rate = _speeds(s.u, s.v, s.w, *self.grid.domain.spacing)[0]
        self._rate = rate

    def _runaway(self, top: float) -> None:
        """Put the spun-up flow back (the fluid's clock runs on) and fall back to the more
        dissipative semi-Lagrangian advection, so the same runaway is not grown again."""
        s = self.state
        for q, keep in zip((s.u, s.v, s.w), self._steady, strict=True):
            q[...] = keep
        s.p[...] = 0.0
        s.p_dt = 0.0
        s.iterations = 0
        s.runaways += 1
        was = self.params.advection
        self.params = replace(self.params, advection="semi_lagrangian")
        self._notice(
            "runaway",
            f"the fluid wind ran away (a velocity of {top:.3g} m/s, over the guard of "
            f"{self._guard:.3g} m/s = {self.params.guard_factor:g}× the inflow): reset to its "
            f"spun-up flow"
            + (", now with semi-Lagrangian advection" if was != "semi_lagrangian" else ""),
        )

    def _snapshot_reset(self) -> None:
        node_velocities(self.grid, self.state, self._g1)
        self._g0[...] = self._g1
        self._meta = grid_meta(self.grid, self.state.t, self.state.t)

    def spin_up(self, seconds: float, dt: float | None = None) -> None:
        """Run the fluid for ``seconds`` s of pre-history toward its steady state.

        dt: s per spin-up step; None takes the larger of ``fluid_dt`` and a CFL-0.5 step (the
        transient is thrown away, only the end state matters). Steps are split like play steps if
        the flow turns out faster than that guess. The clock is left where it was, both snapshots
        are set to the spun-up field, and it becomes the flow a runaway is reset to.
        """
        if not (math.isfinite(seconds) and seconds >= 0):
            raise ValueError(f"spin-up time must be finite and >= 0 s, got {seconds}")
        t_keep = self.state.t
        if dt is None:
            umax = max(float(np.abs(self.grid.u_in).max()), 1.3 * self.params.speed, 1e-3)
            dt = max(self.params.fluid_dt, 0.5 * min(self.grid.domain.spacing) / umax)
        n = math.ceil(seconds / dt - 1e-9)
        for _ in range(n):
            self._fluid_step(dt)
        self.state.t = t_keep
        self._snapshot_reset()
        self._keep_steady()

    def advance(self, t: float, dt: float) -> None:
        """Step the fluid (at ``fluid_dt``, in CFL-bounded substeps) until its time reaches
        ``t + dt`` s. A clock more than two fluid steps off (a reset, a seek) is taken over, with
        the current flow, instead of replayed or waited for."""
        target = t + dt
        fdt = self.params.fluid_dt
        if self.state.t < t - 2 * fdt or self.state.t > target + 2 * fdt:
            # The caller's clock jumped (a reset or a seek): carry the current flow over to the
            # new time instead of replaying or freezing until the clock catches up.
            self.state.t = t
            self._snapshot_reset()
        while self.state.t < target - 1e-12:
            t_prev = self.state.t
            self._fluid_step(fdt)
            self.state.t = t_prev + fdt  # not the substeps' float sum: the clock stays on its grid
            self._g0, self._g1 = self._g1, self._g0
            node_velocities(self.grid, self.state, self._g1)
            self._meta = grid_meta(self.grid, t_prev, self.state.t)

    def field(self) -> wind.WindField:
        """PROFILE_GRID field: node-centred (nx, ny, nz, 3) m/s snapshots at t0 and t1."""
        return wind.make_field(
            wind.PROFILE_GRID,
            self.params.speed,
            self.heading_deg,
            self.params.z_ref,
            self.params.z0,
            grid0=self._g0,
            grid1=self._g1,
            grid_meta=self._meta,
        )

    def sample(self, points: np.ndarray, t: float) -> np.ndarray:
        """Wind (N, 3) m/s at ``points`` (N, 3) m, time ``t`` s (trilinear, time-blended)."""
        return wind.sample_field(self.field(), points, t)

    def terrain(self) -> terrain_mod.Heightfield:
        """The heightfield the grid was voxelised from (laid out along :attr:`heading_deg`)."""
        return self.grid.terrain

    @property
    def heading_deg(self) -> float:
        """The wind direction, deg: the grid's and the terrain's +x axis in the world."""
        return self._heading_deg

    @property
    def mean_speed(self) -> float:
        """The inflow speed at ``params.z_ref``, m/s."""
        return self.params.speed

    @property
    def direction_deg(self) -> float:
        """The wind direction, deg from +X toward +Y (the same as :attr:`heading_deg`)."""
        return self._heading_deg

    def retune(self, speed: float, direction_deg: float) -> bool:
        """False, changing nothing: the grid is laid out along the wind and spun up at its
        speed, so a new speed or direction needs a new FluidWind (see :func:`make_wind`)."""
        return False


def play_params(grid: int | tuple[int, int, int] = 16) -> FluidParams:
    """Fluid settings for flying (the app and ``takoage fly``) on a grid of ``grid`` cells.

    - advection: MacCormack up to 16³ (0.38 ms a step here, affordable at 100 Hz), the least
      numerical diffusion; plain semi-Lagrangian above, where MacCormack would cost 3.6 ms (32³)
      and 30 ms (64³) a step.
    - fluid_dt: 10 ms up to 32³; 50 ms at 64³ (16.5 ms a step: at 10 ms the fluid alone would
      need 1.6 cores; 50 ms keeps the CFL number at 7 m/s near 0.7 on 0.53 m cells; in stronger
      wind :class:`FluidWind` splits the step into substeps).
    """
    n = max(_cells(grid))
    return FluidParams(
        advection="maccormack" if n <= 16 else "semi_lagrangian",
        fluid_dt=0.01 if n <= 32 else 0.05,
    )


def make_wind(
    terrain_name: str = "flat",
    grid: int | tuple[int, int, int] = 16,
    speed: float = 5.0,
    line_length: float = 30.0,
    direction_deg: float = 0.0,
    z0: float = 0.03,
    z_ref: float = 10.0,
    params: FluidParams | None = None,
    spin_up_s: float | None = None,
    **terrain_params: Any,
) -> FluidWind:
    """A spun-up :class:`FluidWind` over a named terrain or PNG for a line of ``line_length`` m.

    grid: cells per axis (8..128). speed: m/s at ``z_ref`` m (log-law inflow, roughness ``z0`` m).
    direction_deg: the direction the wind blows toward (deg from +X toward +Y). The grid and its
        terrain lie in their own frame, +x downwind, turned by this angle about the world z axis
        through the flyer's launch point: the field is laid out along the wind.
    params: other fluid settings (speed, z0, z_ref are taken
        from the arguments). spin_up_s: s of spin-up; None = two flow-through times of the domain.
    terrain_params: shape parameters for :func:`physics.terrain.make` (m).
    """
    if not math.isfinite(direction_deg):
        raise ValueError(f"wind direction must be finite, got {direction_deg} deg")
    base = FluidParams() if params is None else params
    p = replace(base, speed=speed, z0=z0, z_ref=z_ref)
    domain = domain_for_line(line_length, grid)
    hf = terrain_mod.make(terrain_name, domain.extent_xy, **terrain_params)
    fw = FluidWind(p, domain, hf, line_length_m=line_length, direction_deg=direction_deg)
    if spin_up_s is None:
        spin_up_s = 2.0 * domain.size[0] / max(speed, 0.5)
    fw.spin_up(spin_up_s)
    return fw


def steady_summary(
    terrain_name: str, grid: int = 16, wind_speed: float = 5.0, line_length: float = 30.0
) -> dict[str, Any]:
    """Summary of the steady field for ``takoage wind --terrain NAME --grid N --json``.

    Spins up a play-mode fluid (two flow-through times), then reports plain numbers:
    ``w_max_m_s`` / ``w_min_m_s`` (vertical velocity over fluid cells), ``speedup_crest``
    (horizontal speed at the first fluid cell above the highest ground on the centreline, over
    the inflow speed at the same height above its ground; 1 over flat ground),
    ``max_divergence_rel`` (max |∇·u|·h_min/U after the last play projection), plus the set-up.
    """
    fw = make_wind(terrain_name, grid, speed=wind_speed, line_length=line_length)
    g, s = fw.grid, fw.state
    nodes = node_velocities(g, s)
    fluid = ~g.solid
    wz = nodes[..., 2][fluid]
    nx, ny, nz = g.domain.cells
    jc = ny // 2
    hz = g.domain.spacing[2]
    tops = np.rint((g.ground[:, jc] - g.domain.origin[2]) / hz).astype(int)
    ic = int(np.argmax(tops)) if tops.max() > tops[0] else nx // 2
    k_c = min(int(tops[ic]), nz - 1)
    k_in = min(int(tops[0]), nz - 1)
    speed_c = float(np.hypot(nodes[ic, jc, k_c, 0], nodes[ic, jc, k_c, 1]))
    speed_in = float(np.hypot(nodes[0, jc, k_in, 0], nodes[0, jc, k_in, 1]))
    div = divergence(g, s)
    hmin = min(g.domain.spacing)
    return {
        "terrain": str(terrain_name),
        "grid": list(g.domain.cells),
        "wind_speed_m_s": float(wind_speed),
        "line_length_m": float(line_length),
        "domain_origin_m": list(g.domain.origin),
        "domain_size_m": list(g.domain.size),
        "cell_m": list(g.domain.spacing),
        "terrain_max_m": g.terrain.max_height,
        "w_max_m_s": float(wz.max()),
        "w_min_m_s": float(wz.min()),
        "speedup_crest": speed_c / speed_in if speed_in > 0 else float("nan"),
        "crest_x_m": float(g.domain.cell_centres(0)[ic]),
        "max_divergence_rel": float(np.abs(div).max() * hmin / max(wind_speed, 1e-6)),
        "solver": fw.params.solver,
        "fluid_steps": s.steps,
    }
