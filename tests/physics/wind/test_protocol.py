"""Every wind model answers the one Wind protocol; retune; the package imports in any order."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from physics import terrain, wind
from physics.wind import fluid, gusts

ROOT = Path(__file__).resolve().parents[3]
U = 6.0  # m/s


def _fluid(direction_deg: float = 0.0, name: str = "hill") -> fluid.FluidWind:
    d = fluid.domain_for_line(30.0, 8)
    return fluid.FluidWind(
        fluid.FluidParams(speed=U), d, terrain.make(name, d.extent_xy), direction_deg=direction_deg
    )


@pytest.fixture(scope="module")
def fluid90() -> fluid.FluidWind:
    return _fluid(90.0)


def _models(fw: fluid.FluidWind) -> dict[str, wind.Wind]:
    return {
        "uniform": wind.AnalyticWind(U, 30.0),
        "log": wind.AnalyticWind(U, 30.0, "log"),
        "fluid": fw,
        "gusty_analytic": gusts.GustyWind(wind.AnalyticWind(U, 30.0), 0.1, seed=1),
        "gusty_fluid": gusts.GustyWind(fw, 0.1, seed=1),
    }


@pytest.mark.parametrize("name", ["uniform", "log", "fluid", "gusty_analytic", "gusty_fluid"])
def test_every_model_satisfies_the_protocol(name, fluid90):
    m = _models(fluid90)[name]
    assert isinstance(m, wind.Wind)
    pts = np.array([[5.0, 1.0, 12.0], [10.0, -2.0, 20.0]])
    out = m.sample(pts, 0.0)
    assert out.shape == (2, 3) and np.all(np.isfinite(out))
    f = m.field()
    assert isinstance(f, wind.WindField)
    np.testing.assert_allclose(wind.sample_field(f, pts, 0.0), out)
    assert isinstance(m.heading_deg, float)
    assert m.mean_speed == U
    expected_dir = 90.0 if "fluid" in name else 30.0
    assert m.direction_deg == expected_dir
    hf = m.terrain()
    assert hf is None or isinstance(hf, terrain.Heightfield)
    # The helpers other code uses are the protocol, nothing more.
    assert wind.terrain_of(m) is hf and wind.terrain_heading_of(m) == m.heading_deg


def test_terrain_and_heading_of_each_model(fluid90):
    m = _models(fluid90)
    for name in ("uniform", "log", "gusty_analytic"):
        # No terrain of their own; heading 0 even though the wind blows toward 30°.
        assert m[name].terrain() is None and m[name].heading_deg == 0.0
    for name in ("fluid", "gusty_fluid"):
        hf = m[name].terrain()
        assert hf is fluid90.grid.terrain and hf is not None and hf.name == "hill"
        assert m[name].heading_deg == 90.0  # the grid is laid out along the wind


def test_analytic_retune_changes_the_sampled_wind():
    w = wind.AnalyticWind(U, 0.0, "log")
    assert w.retune(9.0, 120.0) is True
    assert (w.mean_speed, w.direction_deg) == (9.0, 120.0)
    v = w.sample(np.array([[3.0, 4.0, 10.0]]), 0.0)[0]  # z = z_ref: the reference speed
    np.testing.assert_allclose(v, 9.0 * wind.direction_vector(120.0), atol=1e-12)
    with pytest.raises(ValueError, match="speed"):
        w.retune(-1.0, 0.0)
    assert (w.speed, w.direction_deg) == (9.0, 120.0)  # a refused retune changes nothing


def _along_wind_series(w: wind.Wind) -> np.ndarray:
    """The wind at every gust node along the mean direction, one period, t = 0 → (M, 3)."""
    f = w.field()
    m, ds = f.gust.shape[0], f.gust_meta[wind.U_DS]
    d = wind.direction_vector(w.direction_deg)
    pts = np.arange(m)[:, None] * ds * d[None, :] + np.array([0.0, 0.0, 10.0])
    return wind.sample_field(f, pts, 0.0)


def test_gusty_retune_moves_the_mean_and_scales_the_gusts():
    w = gusts.GustyWind(wind.AnalyticWind(U, 0.0), 0.15, seed=4)
    assert w.retune(10.0, 90.0) is True
    assert (w.mean_speed, w.direction_deg) == (10.0, 90.0)
    assert (w.base.mean_speed, w.base.direction_deg) == (10.0, 90.0)
    s = _along_wind_series(w)
    d = wind.direction_vector(90.0)
    lateral = np.array([-d[1], d[0], 0.0])
    # The series has zero mean over its period: the sampled mean is the new mean wind.
    np.testing.assert_allclose(s.mean(axis=0), 10.0 * d, atol=1e-9)
    # σ follows the new speed (I·U) and the u′/v′ axes the new direction.
    sig = np.array([(s @ d).std(), (s @ lateral).std(), s[:, 2].std()])
    np.testing.assert_allclose(sig, 0.15 * 10.0 * np.array([1.0, 0.8, 0.5]), rtol=1e-9)
    assert w.field().gust_meta[wind.U_CONVECT] == 10.0  # convected at the new mean speed
    # Same seed, same phases: exactly the series a gusty wind built at the new values has.
    fresh = gusts.GustyWind(wind.AnalyticWind(10.0, 90.0), 0.15, seed=4)
    np.testing.assert_allclose(w.gust, fresh.gust, atol=1e-12)


def test_fluid_retune_is_refused_and_changes_nothing(fluid90):
    before = fluid90.field()
    arrays = [a.copy() for a in before[1:]]
    assert fluid90.retune(2.0, 10.0) is False
    after = fluid90.field()
    for a, b in zip(arrays, after[1:], strict=True):
        np.testing.assert_array_equal(a, b)
    assert (fluid90.mean_speed, fluid90.direction_deg, fluid90.heading_deg) == (U, 90.0, 90.0)
    g = gusts.GustyWind(fluid90, 0.1, seed=0)
    gust = g.gust.copy()
    assert g.retune(2.0, 10.0) is False  # the base refused: the series stays as it was
    np.testing.assert_array_equal(g.gust, gust)
    assert g.mean_speed == U


def _fresh(code: str) -> subprocess.CompletedProcess:
    """Run ``code`` in a new interpreter from the repository root (its modules come first)."""
    return subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120
    )


@pytest.mark.parametrize(
    "first",
    ["physics.wind", "physics.wind.fluid", "physics.wind.gusts", "physics.wind.analytic"],
)
def test_any_wind_module_imports_first(first):
    code = (
        f"import {first}\n"
        "import physics.wind as w\n"
        f"assert w.__file__.startswith({str(ROOT)!r}), w.__file__\n"
        "assert isinstance(w.fluid.FluidWind, type) and isinstance(w.gusts.GustyWind, type)\n"
        "assert isinstance(w.make('uniform'), w.Wind)\n"
    )
    r = _fresh(code)
    assert r.returncode == 0, r.stderr


def test_the_core_imports_no_wind_model():
    """physics/wind/field.py executed on its own pulls in no other wind module."""
    path = ROOT / "physics" / "wind" / "field.py"
    code = (
        "import importlib.util, sys\n"
        f"spec = importlib.util.spec_from_file_location('windfield_alone', {str(path)!r})\n"
        "mod = importlib.util.module_from_spec(spec)\n"
        "spec.loader.exec_module(mod)\n"
        "assert hasattr(mod, 'Wind') and hasattr(mod, 'sample_field_into')\n"
        "loaded = sorted(m for m in sys.modules if m.startswith('physics'))\n"
        "assert loaded == [], loaded\n"
    )
    r = _fresh(code)
    assert r.returncode == 0, r.stderr


def test_an_analytic_winds_field_follows_every_change() -> None:
    """The field is made once and kept (a step() per frame), and made again on any change."""
    w = wind.AnalyticWind(5.0)
    first = w.field()
    assert w.field() is first
    w.retune(6.0, 30.0)
    assert w.field().base[wind.B_SPEED] == 6.0
    w.speed = 7.0  # a dataclass field set directly
    assert w.field().base[wind.B_SPEED] == 7.0
    w.set_pulse(np.array([0.0, 2.0, 0.0]), 1.0, 2.0)
    assert w.field().pulse[1] == 2.0 and w.field().pulse[3] == 1.0
    w.profile = "log"
    assert w.field().profile == wind.PROFILE_LOG
