"""A plain-numpy Stam (1999) stable-fluids step: the reference our numba MAC step is timed against.

Straightforward, vectorised numpy, as one would first write it: velocities collocated at cell
centres (3, nx, ny, nz), semi-Lagrangian advection with trilinear interpolation, a pressure
Poisson solve by a fixed number of Jacobi sweeps (Stam uses 20 Gauss-Seidel sweeps; Jacobi is the
vectorisable equivalent), gradient subtraction, and the same boundaries as
:mod:`physics.wind.fluid`: inflow profile on the x_min plane, zero-pressure outflow, free-slip
walls and lid, solid terrain cells zeroed. It is a timing reference, not a physics reference: it
is not exactly projected.
"""

from __future__ import annotations

import numpy as np


class StamNumpy:
    """solid: (nx, ny, nz) bool terrain cells. spacing: (3,) m. inflow: (ny, nz) m/s.
    iterations: Jacobi sweeps per projection."""

    def __init__(self, solid: np.ndarray, spacing, inflow: np.ndarray, iterations: int = 20):
        self.solid = solid
        self.fluid = ~solid
        self.h = np.asarray(spacing, dtype=np.float64)
        self.inflow = inflow
        self.iterations = iterations
        nx, ny, nz = solid.shape
        self.vel = np.zeros((3, nx, ny, nz))
        self.vel[0] = inflow[None]
        self.vel *= self.fluid
        self.idx = np.stack(
            np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
        ).astype(np.float64)
        self.p = np.zeros((nx, ny, nz))

    def _trilinear(self, q: np.ndarray, f: np.ndarray) -> np.ndarray:
        n = np.array(q.shape)[:, None, None, None]
        f = np.clip(f, 0, n - 1)
        i0 = np.minimum(f.astype(np.int64), n - 2)
        t = f - i0
        i, j, k = i0
        tx, ty, tz = t
        out = 0.0
        for di, wx in ((0, 1 - tx), (1, tx)):
            for dj, wy in ((0, 1 - ty), (1, ty)):
                for dk, wz in ((0, 1 - tz), (1, tz)):
                    out = out + q[i + di, j + dj, k + dk] * wx * wy * wz
        return out

    def _boundaries(self) -> None:
        v = self.vel
        v[0, 0] = self.inflow
        v[1, :, 0] = 0.0
        v[1, :, -1] = 0.0  # free-slip side walls
        v[2, :, :, -1] = 0.0  # lid
        v[2, :, :, 0] = 0.0  # floor
        v *= self.fluid

    def step(self, dt: float) -> None:
        """Advance by ``dt`` s: advect, project (Jacobi), boundaries."""
        back = self.idx - dt * self.vel / self.h[:, None, None, None]
        self.vel = np.stack([self._trilinear(self.vel[c], back) for c in range(3)])
        self._boundaries()
        hx, hy, hz = self.h
        v = np.pad(self.vel, ((0, 0), (1, 1), (1, 1), (1, 1)), mode="edge")
        div = (
            (v[0, 2:, 1:-1, 1:-1] - v[0, :-2, 1:-1, 1:-1]) / (2 * hx)
            + (v[1, 1:-1, 2:, 1:-1] - v[1, 1:-1, :-2, 1:-1]) / (2 * hy)
            + (v[2, 1:-1, 1:-1, 2:] - v[2, 1:-1, 1:-1, :-2]) / (2 * hz)
        ) * self.fluid
        cx, cy, cz = 1 / hx**2, 1 / hy**2, 1 / hz**2
        d = 2 * (cx + cy + cz)
        p = self.p
        for _ in range(self.iterations):
            q = np.pad(p, 1, mode="edge")
            q[-1] = 0.0  # outflow p = 0
            p = (
                cx * (q[2:, 1:-1, 1:-1] + q[:-2, 1:-1, 1:-1])
                + cy * (q[1:-1, 2:, 1:-1] + q[1:-1, :-2, 1:-1])
                + cz * (q[1:-1, 1:-1, 2:] + q[1:-1, 1:-1, :-2])
                - div
            ) / d
            p *= self.fluid
        self.p = p
        q = np.pad(p, 1, mode="edge")
        q[-1] = 0.0
        self.vel[0] -= (q[2:, 1:-1, 1:-1] - q[:-2, 1:-1, 1:-1]) / (2 * hx)
        self.vel[1] -= (q[1:-1, 2:, 1:-1] - q[1:-1, :-2, 1:-1]) / (2 * hy)
        self.vel[2] -= (q[1:-1, 1:-1, 2:] - q[1:-1, 1:-1, :-2]) / (2 * hz)
        self._boundaries()
