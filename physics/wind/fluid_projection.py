"""The fluid step's pressure projection: make the face velocities divergence-free over the fluid
cells, ∇·(∇p) = ∇·u, u ← u − ∇p, with red-black SOR or a sparse LU (physics.wind.fluid).

Because the discrete divergence and gradient of a MAC grid are adjoint, the projection is exact up
to the pressure solver's tolerance: ``solver="exact"`` (sparse LU, factorised once per grid)
leaves |∇·u| at round-off; ``solver="sor"`` (red-black SOR warm-started from the last step, for
play) stops at ``tol``·U/h or ``max_iter`` sweeps.

Pure numerics: numbers in, numbers out.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from physics.wind.fluid_grid import JIT, FluidParams, FluidState, Grid, buffer

# ---------------------------------------------------------------------------------------------
# Kernels


@nb.njit(**JIT)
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


@nb.njit(**JIT)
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


@nb.njit(**JIT)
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


@nb.njit(**JIT)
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


# ---------------------------------------------------------------------------------------------
# Phases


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
    b = buffer(state, "rhs", grid.idiag)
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


def divergence(grid: Grid, state: FluidState) -> np.ndarray:
    """∇·u (nx, ny, nz) 1/s in fluid cells (0 in solid cells)."""
    b = np.empty_like(grid.idiag)
    hx, hy, hz = grid.domain.spacing
    _neg_divergence(state.u, state.v, state.w, grid.idiag, hx, hy, hz, b)
    return -b
