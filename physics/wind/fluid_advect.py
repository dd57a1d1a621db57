"""The fluid step's momentum phases: advection (semi-Lagrangian or MacCormack) and the optional
viscous diffusion of the face velocities u, v, w, with their compiled kernels (physics.wind.fluid).

Stability: the semi-Lagrangian advection is unconditionally stable, and MacCormack is limited by
reverting to it where it would overshoot (:func:`_maccormack_combine`); what made the flow run
away was the boundaries' treatment in the advection (see :func:`_sample_to`).

Pure numerics: numbers in, numbers out.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from physics.wind.fluid_grid import JIT, FluidParams, FluidState, Grid, buffer

# ---------------------------------------------------------------------------------------------
# Kernels


@nb.njit(inline="always", **JIT)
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


@nb.njit(inline="always", **JIT)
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


@nb.njit(**JIT)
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


@nb.njit(**JIT)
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


@nb.njit(**JIT)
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


@nb.njit(**JIT)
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


@nb.njit(**JIT)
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


# ---------------------------------------------------------------------------------------------
# Phases


def advect(params: FluidParams, grid: Grid, state: FluidState, dt: float) -> float:
    """Advect u, v, w by themselves over ``dt`` s (in place). Returns the CFL number."""
    hx, hy, hz = grid.domain.spacing
    sx, sy, sz = dt / hx, dt / hy, dt / hz
    frees = (grid.free_u, grid.free_v, grid.free_w)
    fields = (state.u, state.v, state.w)
    outs = [buffer(state, f"adv{a}", q) for a, q in enumerate(fields)]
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
            lo, hi = buffer(state, f"lo{a}", q), buffer(state, f"hi{a}", q)
            bwd = buffer(state, f"bwd{a}", q)
            fwd = buffer(state, f"fwd{a}", q)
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
            buffer(state, f"dif{a}", q),
        )
