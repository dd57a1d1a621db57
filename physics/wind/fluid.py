"""Wind over terrain: Stam's stable fluids on a staggered (MAC) grid covering the flying field.

The paper (§4.1, Fig. 12) drives a 16³ stable-fluids grid with a force on a plane and samples it at
the bridle. Here the wind *enters* through the upwind face (x = x_min) with a log-law (or uniform)
profile, leaves through the downwind face, slides along free-slip side walls, lid and floor, and
flows around solid terrain cells voxelised from a :class:`physics.terrain.Heightfield`.

One fluid step (:func:`step`), the method as named phases::

    advect      u* = u(x − u·dt)            semi-Lagrangian (or MacCormack), on the MAC faces
    diffuse     (1 − ν dt ∇²) u** = u*      optional, Jacobi; ν = 0 by default
    project     ∇·(∇p) = ∇·u**,  u = u** − ∇p    pressure solve over fluid cells (SOR or exact)

Where each part lives (every name is also reachable from here, as ``fluid.<name>``):

- :mod:`physics.wind.fluid_grid`: the domain, :class:`FluidParams`, the static :class:`Grid`
  (terrain voxelised, boundary masks, inflow profile) and the :class:`FluidState` arrays, with
  their layout on the MAC grid;
- :mod:`physics.wind.fluid_advect`: the advect and diffuse phases and their kernels;
- :mod:`physics.wind.fluid_projection`: the pressure projection (SOR or sparse LU) and the
  divergence;
- this module: the step, the node velocities the kite samples, and :class:`FluidWind`, the fluid
  as a :class:`physics.wind.Wind` (with :func:`make_wind`, :func:`play_params` and
  :func:`steady_summary`).

Stability: the advection is unconditionally stable (semi-Lagrangian; MacCormack limited by
reverting to it) and the projection is exact up to the solver's tolerance; what made the flow run
away was the boundaries' treatment in the advection (``fluid_advect._sample_to``). On top,
:class:`FluidWind` keeps every step within ``cfl_max`` by substeps and resets a flow that passes
a guard; what it did is recorded in the state and told once through :meth:`FluidWind.notices`.

This module is pure: numbers in, numbers out. It never warns, prints, sleeps or reads a clock.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numba as nb
import numpy as np

from physics import terrain as terrain_mod
from physics.wind import field as wind  # the package's core (protocol, WindField, samplers)

# The phases and the set-up live in their own modules; their names are this module's too, as
# they were before the split (fluid.FluidParams, fluid.project, ...). The two private kernels
# are read from here by name: tests/app/test_warm.py reads fluid._advect_x's cache statistics
# and tests/physics/wind/test_fluid.py fluid._exact_factor (the same objects, not copies).
from physics.wind.fluid_advect import _advect_x as _advect_x
from physics.wind.fluid_advect import advect, diffuse
from physics.wind.fluid_grid import (
    JIT,
    MAX_CELLS,
    MIN_CELLS,
    Domain,
    FluidParams,
    FluidState,
    Grid,
    cells_of,
    check_line_fits,
    domain_for_line,
    inflow_profile,
    initial_state,
    make_grid,
)
from physics.wind.fluid_projection import _exact_factor as _exact_factor
from physics.wind.fluid_projection import divergence, project

__all__ = [
    "MAX_CELLS",
    "MIN_CELLS",
    "Domain",
    "FluidParams",
    "FluidState",
    "FluidWind",
    "Grid",
    "advect",
    "check_line_fits",
    "diffuse",
    "divergence",
    "domain_for_line",
    "grid_meta",
    "inflow_profile",
    "initial_state",
    "make_grid",
    "make_wind",
    "node_velocities",
    "play_params",
    "project",
    "steady_summary",
    "step",
]


# ---------------------------------------------------------------------------------------------
# Kernels


@nb.njit(**JIT)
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
# The step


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

    evolves = True  # advance() steps the fluid: a flight takes its field for each row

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
    n = max(cells_of(grid))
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
