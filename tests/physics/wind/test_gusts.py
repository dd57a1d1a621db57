"""Seeded frozen turbulence: reproducibility, intensity, spectral shape, convection, errors."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.integrate import quad

from physics import terrain, wind
from physics.wind import fluid, gusts

U = 8.0  # m/s


def _fixed_point_series(w: wind.Wind, dt: float, n: int) -> np.ndarray:
    """Wind (n, 3) at one point, times 0, dt, ... (n − 1)·dt s."""
    f = w.field()
    pts = np.array([[3.0, -2.0, 20.0]])
    return np.array([wind.sample_field(f, pts, i * dt)[0] for i in range(n)])


@pytest.mark.parametrize("model", gusts.MODELS)
@pytest.mark.parametrize("component", [0, 1, 2])
def test_spectra_integrate_to_the_variance(model, component):
    sigma, length = 1.3, 25.0
    total = quad(
        lambda k: gusts.spectrum(model, np.array(k), sigma, length, component), 0, np.inf, limit=500
    )[0]
    # 3e-3: the published constants are rounded (188.4 for the exact (8/3)·70.8 = 188.8 gives
    # 0.998 σ² for the lateral von Kármán spectrum).
    assert total == pytest.approx(sigma**2, rel=3e-3)


def test_series_resolves_most_of_the_spectrum():
    """The periodic series holds the band 1/(M·ds) .. 1/(2ds); its share of σ² must be close to 1,
    so the rescaling that makes the std exact is a small correction, not the mechanism."""
    p = gusts.GustParams()
    m, ds = p.samples, p.spacing()
    k = np.arange(1, m // 2) / (m * ds)
    for c, model in enumerate(gusts.MODELS * 2):
        held = np.sum(gusts.spectrum(model, k, 1.0, p.length_scale, c % 3)) / (m * ds)
        assert 0.9 < held <= 1.0, (model, c, held)


def test_seeded_series_are_reproducible():
    base = wind.AnalyticWind(U)
    a = gusts.GustyWind(base, 0.15, seed=7)
    b = gusts.GustyWind(base, 0.15, seed=7)
    c = gusts.GustyWind(base, 0.15, seed=8)
    np.testing.assert_array_equal(a.gust, b.gust)
    assert np.abs(a.gust - c.gust).max() > 0.1
    pts = np.random.default_rng(0).random((5, 3)) * 30
    np.testing.assert_array_equal(a.sample(pts, 12.3), b.sample(pts, 12.3))


@pytest.mark.parametrize("model", gusts.MODELS)
def test_sampled_std_matches_intensity_over_a_long_run(model):
    intensity = 0.15
    w = gusts.GustyWind(wind.AnalyticWind(U), intensity, seed=3, model=model)
    period = w.params.samples * w.params.spacing() / U  # s of air passing before it repeats
    dt = 0.25
    v = _fixed_point_series(w, dt, int(period / dt))
    sig = v.std(axis=0)
    assert v[:, 0].mean() == pytest.approx(U, abs=0.02 * U)
    # Target: σ_u = I·U, σ_v = 0.8 σ_u, σ_w = 0.5 σ_u (IEC ratios). 10 %: the bound; the
    # linear interpolation between 1 m samples removes well under 1 % of the variance.
    np.testing.assert_allclose(sig, intensity * U * np.array([1.0, 0.8, 0.5]), rtol=0.1)


def test_iec_class_intensity():
    w = gusts.GustyWind(wind.AnalyticWind(U), "IEC-B", seed=1)
    sig = w.gust.std(axis=0)
    assert sig[0] == pytest.approx(0.14 * (0.75 * U + 5.6), rel=1e-9)
    assert gusts.iec_sigma(10.0, 0.16) == pytest.approx(2.096)


@pytest.mark.parametrize(("model", "slope"), [("von_karman", -5.0 / 3.0), ("dryden", -2.0)])
def test_felt_spectrum_follows_the_model_and_is_convected_at_the_mean_speed(model, slope):
    """Sample at one point for one full period and compare the frequency spectrum with the model
    mapped through Taylor's hypothesis, S_f(f) = S_k(f/U)/U. A wrong convection speed shifts the
    whole curve; a wrong model bends it."""
    p = gusts.GustParams(intensity=0.1, seed=5, model=model, samples=8192, ds=1.0)
    w = gusts.GustyWind(wind.AnalyticWind(U), params=p)
    dt = p.spacing() / U / 2  # two samples per grid spacing of air
    n = round(p.samples * p.spacing() / U / dt)  # exactly one period: periodic, no window
    x = _fixed_point_series(w, dt, n)[:, 0]
    x = x - x.mean()
    X = np.fft.rfft(x)
    df = 1.0 / (n * dt)
    f = np.arange(X.size) * df
    s_est = 2.0 * np.abs(X) ** 2 / (n**2 * df)
    lam = p.length_scale
    edges = np.geomspace(0.05 * U / lam, 0.1 * U / p.spacing(), 12)  # kΛ 0.05 .. 3
    ratios, centres, levels = [], [], []
    for lo, hi in itertools.pairwise(edges):
        m = (f >= lo) & (f < hi)
        model_f = gusts.spectrum(model, f[m] / U, 0.1 * U, lam, 0) / U
        ratios.append(s_est[m].mean() / model_f.mean())
        centres.append(math.sqrt(lo * hi))
        levels.append(s_est[m].mean())
    # Deterministic amplitudes: the only departures are linear interpolation (≤ 3 % up to
    # 0.1 U/ds) and the small variance rescaling.
    np.testing.assert_allclose(ratios, 1.0, rtol=0.1)
    hi_band = np.array(centres) > U / lam  # kΛ > 1: toward the inertial-range tail
    fit = np.polyfit(np.log(np.array(centres)[hi_band]), np.log(np.array(levels)[hi_band]), 1)[0]
    assert fit == pytest.approx(slope, abs=0.2)


def test_axes_follow_the_wind_direction():
    base = wind.AnalyticWind(U, direction_deg=90.0)  # blowing toward +Y
    w = gusts.GustyWind(base, 0.2, seed=2)
    sig = w.gust.std(axis=0)
    np.testing.assert_allclose(sig, 0.2 * U * np.array([0.8, 1.0, 0.5]), rtol=1e-6)
    f = w.field()
    assert f.gust_meta[gusts.wind.U_ON] == 1.0 and f.gust_meta[wind.U_CONVECT] == U


def test_gusts_on_the_fluid_wind():
    d = fluid.domain_for_line(30.0, 8)
    base = fluid.FluidWind(fluid.FluidParams(speed=5.0), d, terrain.make("flat", d.extent_xy))
    w = gusts.GustyWind(base, 0.1, seed=0)
    f = w.field()
    assert f.profile == wind.PROFILE_GRID and f.grid0 is base.field().grid0
    pts = np.array([[5.0, 0.0, 15.0]])
    calm = base.sample(pts, 0.0)
    assert np.abs(w.sample(pts, 0.0) - calm).max() > 0.0
    w.advance(0.0, 0.02)
    assert base.state.steps == 2


def test_bad_gust_input():
    with pytest.raises(ValueError, match="intensity"):
        gusts.GustParams(intensity=-0.1)
    with pytest.raises(ValueError, match="intensity"):
        gusts.GustParams(intensity="IEC-Z")
    with pytest.raises(ValueError, match="turbulence model"):
        gusts.GustParams(model="kaimal")
    with pytest.raises(ValueError, match="length scale"):
        gusts.GustParams(length_scale=0.0)
