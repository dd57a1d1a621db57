"""Stable-fluids wind over terrain: invariants first, then references (potential flow, log law).

Tolerances are stated with their reason. Grids are kept small (<= 16³ except the 2-D ridge) so
the file runs in seconds once numba's cache is warm.
"""

from __future__ import annotations

import copy
import math
import re
import warnings
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import trapezoid

from physics import terrain, wind
from physics.wind import fluid

LINE = 30.0  # m
U = 5.0  # m/s


def _setup(name="slope", grid=16, solver="exact", profile="log", **kw):
    d = fluid.domain_for_line(LINE, grid)
    hf = terrain.make(name, d.extent_xy, **kw)
    p = fluid.FluidParams(speed=U, solver=solver, profile=profile)
    g = fluid.make_grid(d, hf, p)
    return p, g, fluid.initial_state(g)


def _stir(g, s, seed=1):
    """A rough, strongly divergent field on the free faces (the projection's worst case)."""
    rng = np.random.default_rng(seed)
    s.u += rng.normal(0, U, s.u.shape) * g.free_u
    s.v += rng.normal(0, U, s.v.shape) * g.free_v
    s.w += rng.normal(0, U, s.w.shape) * g.free_w


def _rel_div(g, s, speed=U):
    return np.abs(fluid.divergence(g, s)).max() * min(g.domain.spacing) / speed


@pytest.fixture(scope="module")
def slope_exact():
    p, g, s = _setup("slope")
    _stir(g, s)
    assert _rel_div(g, s) > 0.1  # the test below starts from a truly divergent field
    fluid.project(p, g, s)
    return p, g, s


def test_exact_projection_is_divergence_free(slope_exact):
    _, g, s = slope_exact
    assert g.solid.any()  # the slope really puts terrain cells in the grid
    assert _rel_div(g, s) < 1e-10


def test_projecting_twice_changes_nothing(slope_exact):
    p, g, s = slope_exact
    before = (s.u.copy(), s.v.copy(), s.w.copy())
    fluid.project(p, g, s)
    for a, b in zip(before, (s.u, s.v, s.w), strict=True):
        assert np.abs(a - b).max() < 1e-10 * U


def test_no_flow_through_terrain_or_walls(slope_exact):
    _, g, s = slope_exact
    assert np.all(s.u[1:][g.free_u[1:] == 0] == 0.0)
    assert np.all(s.v[g.free_v == 0] == 0.0)
    assert np.all(s.w[g.free_w == 0] == 0.0)


def test_flux_through_every_cross_plane_equals_inflow(slope_exact):
    _, _, s = slope_exact
    flux = s.u.sum(axis=(1, 2))  # hy·hz factors cancel in the ratio
    np.testing.assert_allclose(flux / flux[0], 1.0, atol=1e-10)


@settings(max_examples=12, deadline=None)
@given(
    name=st.sampled_from(["flat", "slope", "hill", "ridge"]),
    cells=st.tuples(st.integers(8, 14), st.integers(8, 12), st.integers(8, 14)),
    seed=st.integers(0, 2**16),
)
def test_exact_projection_over_any_terrain_and_grid(name, cells, seed):
    """Divergence-free, idempotent and flux-conserving for every terrain and (anisotropic) grid."""
    p, g, s = _setup(name, cells)
    _stir(g, s, seed)
    fluid.project(p, g, s)
    assert _rel_div(g, s) < 1e-10
    u1 = s.u.copy()
    fluid.project(p, g, s)
    assert np.abs(s.u - u1).max() < 1e-10 * U
    flux = s.u.sum(axis=(1, 2))
    np.testing.assert_allclose(flux / flux[0], 1.0, atol=1e-10)


def test_play_mode_meets_its_stated_tolerance():
    """SOR warm-started from the last step: after spin-up each play step reaches tol·U/h
    (tol = 1e-3) well inside its sweep budget."""
    d = fluid.domain_for_line(LINE, 16)
    fw = fluid.FluidWind(fluid.FluidParams(speed=U), d, terrain.make("slope", d.extent_xy))
    fw.spin_up(10.0)
    for _ in range(5):
        fluid.step(fw.params, fw.grid, fw.state, fw.params.fluid_dt)
        assert fw.state.residual * min(d.spacing) / U <= fw.params.tol
        assert fw.state.iterations < fw.params.max_iter
    assert _rel_div(fw.grid, fw.state) <= fw.params.tol


@pytest.mark.parametrize("name", ["slope", "hill"])
def test_sor_converged_hard_matches_the_exact_projection(name):
    """One play-mode SOR projection, converged to tol = 1e-10, against the sparse-LU one.

    The bound: with r = b − A p_sor the SOR's residual (``state.residual`` = max|r|, the
    divergence it leaves), the pressure error is e = p_exact − p_sor = A⁻¹ r. A (−∇² over the
    fluid cells, outflow ghost p = 0) is an irreducibly diagonally dominant M-matrix, so A⁻¹ ≥ 0
    and ‖A⁻¹‖∞ = max(A⁻¹·1): ‖e‖∞ ≤ max(A⁻¹·1)·‖r‖∞. The velocities differ only by the
    gradient of e on free faces, so ‖Δu‖∞ ≤ 2‖e‖∞/h_min. Measured on 16³: ‖e‖ is ~1/8 of its
    bound and ‖Δu‖ ~1/170 of its; the bound itself is ~4e-8·U here.
    """
    _, g, s = _setup(name, 16)
    p = replace(fluid.play_params(16), speed=U)  # play settings: warm-started SOR
    _stir(g, s)
    s_exact, s_sor = copy.deepcopy(s), copy.deepcopy(s)
    fluid.project(p, g, s_exact, solver="exact")
    hard = replace(p, tol=1e-10, max_iter=5000)
    fluid.project(hard, g, s_sor)
    h = min(g.domain.spacing)
    assert s_sor.iterations < hard.max_iter  # converged, not cut off
    assert s_sor.residual <= hard.tol * U / h
    lu, fluid_cells = fluid._exact_factor(g)
    a_inv_1 = lu.solve(np.ones(int(fluid_cells.sum())))
    assert a_inv_1.min() > 0  # the M-matrix premise of the bound
    p_bound = a_inv_1.max() * s_sor.residual
    assert np.abs(s_sor.p - s_exact.p).max() <= p_bound
    u_bound = 2.0 * p_bound / h
    for a, b in ((s_sor.u, s_exact.u), (s_sor.v, s_exact.v), (s_sor.w, s_exact.w)):
        assert np.abs(a - b).max() <= u_bound
    assert u_bound < 1e-6 * U  # so "matches" means to a millionth of the wind speed


@pytest.mark.parametrize("advection", ["semi_lagrangian", "maccormack"])
def test_uniform_inflow_over_flat_stays_uniform(advection):
    d = fluid.domain_for_line(LINE, (16, 12, 10))
    p = fluid.FluidParams(speed=U, profile="uniform", advection=advection, viscosity=0.0)
    fw = fluid.FluidWind(p, d, terrain.make("flat", d.extent_xy))
    for _ in range(20):
        fluid.step(p, fw.grid, fw.state, 0.05)
    s = fw.state
    assert np.abs(s.u - U).max() < 1e-9 * U  # exact up to round-off: nothing to perturb it
    assert np.abs(s.v).max() < 1e-9 * U and np.abs(s.w).max() < 1e-9 * U


def test_log_law_inflow_and_profile_preserved_over_flat():
    d = fluid.domain_for_line(LINE, 16)
    p = fluid.FluidParams(speed=U, z_ref=10.0, z0=0.03)
    fw = fluid.FluidWind(p, d, terrain.make("flat", d.extent_xy))
    zc = d.cell_centres(2)
    expect = U * np.log(zc / 0.03) / math.log(10.0 / 0.03)
    np.testing.assert_allclose(fw.grid.u_in[3], expect, rtol=1e-12)
    fw.spin_up(5.0)
    # A parallel shear flow is a steady Euler solution and free slip keeps it: the profile stays
    # the formula everywhere downstream, and the sampled wind at cell-centre heights matches it.
    pts = np.array([[x, 3.0, z] for x in (0.0, 10.0, 25.0) for z in zc[:-1]])
    got = fw.sample(pts, 0.0)
    want = wind.log_law(pts[:, 2], U, 10.0, 0.03)
    np.testing.assert_allclose(got[:, 0], want, rtol=1e-9)
    assert np.abs(got[:, 1:]).max() < 1e-9


def test_symmetric_hill_gives_mirror_symmetric_field():
    d = fluid.domain_for_line(LINE, 16)
    hf = terrain.make("hill", d.extent_xy, samples=(129, 129), height=6.0, sigma=5.0, x_c=18.0)
    p = fluid.FluidParams(speed=U, solver="exact")
    fw = fluid.FluidWind(p, d, hf)
    assert fw.grid.solid.any()
    np.testing.assert_array_equal(fw.grid.solid, fw.grid.solid[:, ::-1])
    for _ in range(10):
        fluid.step(p, fw.grid, fw.state, 0.05)
    s = fw.state
    assert np.abs(s.w).max() > 0.05 * U  # the hill really deflects the flow
    # Mirror y → −y: u, w even, v odd. 1e-9·U: round-off of positions and of the LU solve.
    assert np.abs(s.u - s.u[:, ::-1]).max() < 1e-9 * U
    assert np.abs(s.w - s.w[:, ::-1]).max() < 1e-9 * U
    assert np.abs(s.v + s.v[:, ::-1]).max() < 1e-9 * U


def test_trilinear_sampling_reproduces_a_linear_field():
    d = fluid.Domain((-5.0, -7.0, 0.0), (20.0, 14.0, 9.0), (10, 8, 9))
    g = fluid.make_grid(d, terrain.make("flat", d.extent_xy), fluid.FluidParams())
    s = fluid.initial_state(g)
    a = np.array([[0.3, -0.2, 0.1], [0.05, 0.4, -0.3], [-0.1, 0.2, 0.25]])  # ∂v_c/∂x_d
    c0 = np.array([4.0, -1.0, 0.5])
    (x0, y0, z0), (hx, hy, hz) = d.origin, d.spacing

    def lin(c, x, y, z):
        return c0[c] + a[c, 0] * x + a[c, 1] * y + a[c, 2] * z

    X, Y, Z = np.meshgrid(
        x0 + hx * np.arange(11),
        y0 + hy * (np.arange(8) + 0.5),
        z0 + hz * (np.arange(9) + 0.5),
        indexing="ij",
    )
    s.u[...] = lin(0, X, Y, Z)
    X, Y, Z = np.meshgrid(
        x0 + hx * (np.arange(10) + 0.5),
        y0 + hy * np.arange(9),
        z0 + hz * (np.arange(9) + 0.5),
        indexing="ij",
    )
    s.v[...] = lin(1, X, Y, Z)
    X, Y, Z = np.meshgrid(
        x0 + hx * (np.arange(10) + 0.5),
        y0 + hy * (np.arange(8) + 0.5),
        z0 + hz * np.arange(10),
        indexing="ij",
    )
    s.w[...] = lin(2, X, Y, Z)
    nodes = fluid.node_velocities(g, s)
    f = wind.make_field(
        wind.PROFILE_GRID, 0.0, 0.0, grid0=nodes, grid_meta=fluid.grid_meta(g, 0, 1)
    )
    rng = np.random.default_rng(3)
    lo = np.array(d.origin) + 0.5 * np.array(d.spacing)
    hi = np.array(d.origin) + np.array(d.size) - 0.5 * np.array(d.spacing)
    pts = lo + rng.random((200, 3)) * (hi - lo)  # inside the node hull: no clamping
    got = wind.sample_field(f, pts, 0.5)
    want = np.stack([lin(c, pts[:, 0], pts[:, 1], pts[:, 2]) for c in range(3)], axis=1)
    np.testing.assert_allclose(got, want, atol=1e-12)


def _box_linear_theory(h, xi, length, depth, n_modes=1500):
    """Linear potential-flow speed-up Δu/U(z) at the box's middle x for ground h(ξ),
    ξ ∈ [0, length], in the simulated box: ∂p/∂ξ = 0 at the inflow, p = 0 at the outflow,
    free-slip lid at ``depth``. Cosine modes κ_n = (n + ½)π/length:
    Δu/U = Σ (2/length) κ_n S_n sin(κ_n ξ) cosh(κ_n(D − z))/sinh(κ_n D), S_n = ∫ h sin(κ_n ξ) dξ.
    """
    k = (np.arange(n_modes) + 0.5) * np.pi / length
    S = trapezoid(h[None, :] * np.sin(k[:, None] * xi[None, :]), xi, axis=1)
    coef = (2.0 / length) * k * S * np.sin(k * 0.5 * length)

    def speedup(z: float) -> float:
        ratio = (np.exp(-k * z) + np.exp(-k * (2 * depth - z))) / (-np.expm1(-2 * k * depth))
        return float(np.sum(coef * ratio))

    return speedup


def test_potential_flow_over_ridge_matches_linear_theory():
    """Uniform flow projected (exact, no advection) over h = H/(1 + (x/L)²), H/L = 0.1, H = 3 cells.

    Reference: linear theory, speed-up Δu/U = H·L/(z + L)² at height z above the crest. The box is
    4.3 L long and its lid 2.1 L up, so we also compare with linear theory for the box itself
    (the "channel correction"): the inflow face already meets a voxelised ridge tail one cell
    tall, which the box theory takes as its base (lowering H by one cell and the lid with it).
    """
    h_c, H, L, u0 = 1.0, 3.0, 30.0, 1.0
    d = fluid.Domain((-64.0, -4.0, 0.0), (128.0, 8.0, 64.0), (128, 8, 64))  # 1 m cells in x, z
    hf = terrain.make(
        "ridge", d.extent_xy, samples=(2049, 2), hand_height=H + 1, height=H, half_width=L, x_c=0.0
    )
    p = fluid.FluidParams(speed=u0, profile="uniform", solver="exact")
    g = fluid.make_grid(d, hf, p)
    s = fluid.initial_state(g)
    assert g.solid[64, 0].sum() == 3 and g.solid[0, 0].sum() == 1  # crest 3 cells, tail 1 cell
    s.u[...] = u0 * g.free_u
    s.u[0] = g.u_in
    fluid.project(p, g, s)
    assert _rel_div(g, s, u0) < 1e-10
    xi = np.linspace(0.0, 128.0, 8193)
    h_box = H / (1 + ((xi - 64.0) / L) ** 2) - h_c
    box_theory = _box_linear_theory(h_box, xi, 128.0, 64.0 - h_c)
    checked = 0
    for k in range(3, 64):
        z = (k + 0.5) * h_c - H  # above the crest; the face x = 0 is the crest's
        if not 0.3 * L <= z <= 1.0 * L:
            continue
        du = s.u[64, 0, k] - u0
        free = H * L / (z + L) ** 2
        box = box_theory(z)
        assert du == pytest.approx(free, rel=0.15), (z / L, du, free)
        assert du == pytest.approx(box, rel=0.15), (z / L, du, box)
        checked += 1
    assert checked >= 20


def test_slope_turns_the_flow_upward_and_flat_ground_does_not():
    flat = fluid.make_wind("flat", 16, U, LINE)
    assert np.abs(flat.state.w).max() < 1e-9 * U
    slope = fluid.make_wind("slope", 16, U, LINE)
    g, s = slope.grid, slope.state
    nodes = fluid.node_velocities(g, s)
    xc = g.domain.cell_centres(0)
    x_start, x_end = 0.3 * g.domain.extent_xy[1], 0.75 * g.domain.extent_xy[1]
    jc = g.domain.cells[1] // 2
    k_ground = np.rint(g.ground[:, jc] / g.domain.spacing[2]).astype(int)
    # w in the first two fluid cells above the ground along the centreline.
    w_low = np.array(
        [nodes[i, jc, k_ground[i] : k_ground[i] + 2, 2].mean() for i in range(len(xc))]
    )
    over = (xc > x_start + 2) & (xc < x_end - 2)
    upwind = xc < -0.1 * LINE  # flat ground near the inflow, a slope length upwind of the rise
    # The ramp is ~25 % steep; potential flow would follow it (w ≈ 0.25·u); the coarse
    # staircase and numerical diffusion keep less, but clearly upward.
    assert w_low[over].mean() > 0.1 * U
    assert np.abs(w_low[upwind]).max() < 0.2 * w_low[over].mean()


def test_steady_summary_reports_plain_numbers():
    out = fluid.steady_summary("slope", 16, U, LINE)
    assert out["grid"] == [16, 16, 16]
    assert out["w_max_m_s"] > 0.1 * U and out["speedup_crest"] > 1.0
    assert out["max_divergence_rel"] <= fluid.FluidParams().tol
    assert all(isinstance(v, (int, float, str, list)) for v in out.values())
    flat = fluid.steady_summary("flat", 16, U, LINE)
    assert abs(flat["w_max_m_s"]) < 1e-9 and flat["speedup_crest"] == pytest.approx(1.0)


def test_sampling_between_fluid_steps_is_smooth():
    d = fluid.domain_for_line(LINE, 16)
    fw = fluid.FluidWind(
        fluid.FluidParams(speed=U, fluid_dt=0.01), d, terrain.make("slope", d.extent_xy)
    )
    f = fw.field()
    assert f.profile == wind.PROFILE_GRID and f.grid0.shape == (16, 16, 16, 3)
    pt = np.array([[15.0, 0.0, 6.0]])
    dt, samples, snaps = 0.001, [], []
    for n in range(60):  # a transient, so consecutive snapshots differ
        fw.advance(n * dt, dt)
        samples.append(fw.sample(pt, (n + 1) * dt)[0])
        f = fw.field()
        snaps.append(
            np.abs(
                wind.sample_field(f, pt, f.grid_meta[wind.G_T1])
                - wind.sample_field(f, pt, f.grid_meta[wind.G_T0])
            )[0]
        )
    jumps = np.abs(np.diff(np.array(samples), axis=0)).max()
    per_snapshot = np.array(snaps).max()
    assert per_snapshot > 1e-4  # the field does change between fluid steps
    # Linear blending spreads each fluid step's change over its 10 kite steps.
    assert jumps <= 0.11 * per_snapshot + 1e-12


def test_fluid_runs_at_its_own_rate():
    d = fluid.domain_for_line(LINE, 8)
    fw = fluid.FluidWind(fluid.FluidParams(fluid_dt=0.01), d, terrain.make("flat", d.extent_xy))
    for n in range(100):
        fw.advance(n * 0.001, 0.001)
    assert fw.state.steps == 10
    assert fw.field().grid_meta[wind.G_T1] == pytest.approx(0.1)


def test_clock_reset_carries_the_flow_over():
    d = fluid.domain_for_line(LINE, 8)
    fw = fluid.FluidWind(fluid.FluidParams(fluid_dt=0.01), d, terrain.make("slope", d.extent_xy))
    for n in range(50):
        fw.advance(n * 0.001, 0.001)
    before = fw.field().grid1.copy()
    fw.advance(0.0, 0.001)  # the simulation restarted at t = 0
    meta = fw.field().grid_meta
    assert meta[wind.G_T0] <= 0.001 <= meta[wind.G_T1] + 1e-12
    assert fw.state.steps == 6
    assert np.abs(fw.field().grid0 - before).max() < 0.05 * U  # same flow, new clock


def test_a_step_records_its_cfl_number_and_never_warns():
    p, g, s = _setup("flat", 8, solver="sor")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fluid.step(p, g, s, 2.0)  # 6 m/s over 2 s on 4-5 m cells: CFL about 3
        big = s.cfl
        fluid.step(p, g, s, 0.01)
    assert big > 1 and s.cfl < 0.1 and s.cfl_peak == big


def test_fluid_wind_substeps_within_cfl_max_and_says_so_once():
    d = fluid.domain_for_line(LINE, 8)
    params = fluid.FluidParams(speed=U, fluid_dt=2.0)  # a fluid step three times too long
    fw = fluid.FluidWind(params, d, terrain.make("flat", d.extent_xy))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for n in range(3):
            fw.advance(2.0 * n, 2.0)
    s = fw.state
    assert s.cfl_peak <= params.cfl_max + 1e-9 and s.substeps_max == 3 and s.split_steps == 3
    assert s.t == pytest.approx(6.0) and fw.field().grid_meta[wind.G_T1] == pytest.approx(6.0)
    news = fw.notices()
    assert len(news) == 1 and re.search(r"CFL number [\d.]+ over 1 at fluid_dt = 2 s", news[0])
    fw.advance(6.0, 2.0)
    assert fw.notices() == []  # each kind once


def test_a_runaway_is_reset_to_the_spun_up_flow_and_told_once():
    d = fluid.domain_for_line(LINE, 8)
    params = fluid.FluidParams(speed=U, advection="maccormack")
    fw = fluid.FluidWind(params, d, terrain.make("hill", d.extent_xy))
    fw.spin_up(5.0)
    steady = fw.state.u.copy()
    fw.state.u[5, 3, 3] = np.nan  # what an overflow leaves
    fw.state.v[4, 4, 4] = 1e3
    fw.advance(0.0, 0.01)
    s = fw.state
    assert s.runaways == 1 and np.all(np.isfinite(s.u)) and np.abs(s.u - steady).max() < 0.05 * U
    assert fw.params.advection == "semi_lagrangian"
    assert _rel_div(fw.grid, s) < 2e-3  # the spun-up flow is a projected one
    (news,) = fw.notices()
    assert "ran away" in news and "semi-Lagrangian" in news


@pytest.mark.parametrize("cells", [7, 129, (16, 16, 4), (200, 16, 16)])
def test_grid_outside_8_to_128_is_refused(cells):
    with pytest.raises(ValueError, match=r"8\.\.128 cells"):
        fluid.domain_for_line(LINE, cells)


def test_line_longer_than_the_domain_is_refused():
    d = fluid.domain_for_line(LINE, 16)
    fluid.check_line_fits(d, LINE)  # its own line fits
    with pytest.raises(ValueError, match="does not fit the wind domain"):
        fluid.FluidWind(fluid.FluidParams(), d, terrain.make("flat", d.extent_xy), line_length_m=45)
    with pytest.raises(ValueError, match="line length"):
        fluid.domain_for_line(-1.0)
    with pytest.raises(ValueError, match="line length"):
        fluid.domain_for_line(float("nan"))


def test_bad_parameters_are_refused():
    with pytest.raises(ValueError, match="solver"):
        fluid.FluidParams(solver="multigrid")
    with pytest.raises(ValueError, match="fluid_dt"):
        fluid.FluidParams(fluid_dt=0.0)
    d = fluid.domain_for_line(LINE, 16)
    tall = terrain.make("hill", d.extent_xy, height=d.size[2])
    with pytest.raises(ValueError, match="lid"):
        fluid.make_grid(d, tall, fluid.FluidParams())
