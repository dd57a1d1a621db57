"""``bench.mujoco_peer``'s MuJoCo models are our tethered plate: the same masses, lengths, launch
geometry, timestep, plate, air and wind; they fly a short while; ``run`` gives its figures, or one
line saying how to install MuJoCo. No timing is asserted (speed belongs to the bench)."""

from __future__ import annotations

import math
import sys
from typing import Any

import numpy as np
import pytest

from bench import mujoco_peer as mp
from physics import sim

SEGMENTS = mp.SEGMENTS


@pytest.fixture(scope="module")
def mujoco() -> Any:
    return pytest.importorskip("mujoco")


@pytest.fixture(scope="module", params=SEGMENTS, ids=[f"{n}seg" for n in SEGMENTS])
def sky(request) -> tuple[sim.SimParams, mp.Plate]:
    params = mp.core_params(request.param)
    return params, mp.plate(params)


def _body(mujoco, m, name: str) -> int:
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)


def _site_pos(mujoco, m, d, name: str) -> np.ndarray:
    return d.site_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, name)]


def _full_inertia(m, b: int) -> np.ndarray:
    """A body's inertia tensor (3, 3) kg m² in its own frame, from MuJoCo's principal axes."""
    w, x, y, z = m.body_iquat[b]
    r = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    return r @ np.diag(m.body_inertia[b]) @ r.T


def test_the_plate_is_read_from_our_launch(sky) -> None:
    params, p = sky
    st = sim.initial_state(params)
    kite = params.kites[0]
    assert p.segments == params.line.segments_for(mp.LINE_LENGTH)
    assert p.rest.sum() == pytest.approx(mp.LINE_LENGTH)
    assert p.node_mass.sum() == pytest.approx(params.line.mass_per_length * mp.LINE_LENGTH)
    assert p.kite_mass == kite.mass and not kite.tails
    assert np.allclose(p.nodes[0], st.hand[0])
    assert p.dt == sim.default_dt(params)


@pytest.mark.parametrize("string", mp.STRINGS)
def test_the_model_has_our_masses_lengths_and_launch(mujoco, sky, string) -> None:
    _, p = sky
    n = p.segments
    m, d = mp.build(p, string)
    mujoco.mj_forward(m, d)
    kite = _body(mujoco, m, "kite")
    assert m.body_mass[kite] == pytest.approx(p.kite_mass, rel=1e-12)
    line_mass = m.body_mass.sum() - m.body_mass[kite]
    if string == "rope":
        # The free nodes 1 … N−1, each with its own mass; 3 translations each and the kite's 6.
        assert m.nv == 3 * (n - 1) + 6
        masses = [m.body_mass[_body(mujoco, m, f"n{i}")] for i in range(1, n)]
        assert np.allclose(masses, p.node_mass[1:n], rtol=1e-12)
        assert line_mass == pytest.approx(p.node_mass[1:n].sum(), rel=1e-12)
        assert m.ntendon == n
        assert np.allclose(m.tendon_range[:, 1], p.rest, rtol=1e-12)
        assert np.allclose(d.ten_length, p.rest, rtol=1e-9)  # launched straight, just taut
        for i in range(n):
            assert np.allclose(_site_pos(mujoco, m, d, f"n{i}"), p.nodes[i], atol=1e-9)
    else:
        # A ball joint per segment and the kite's at the bridle; the last link carries the
        # bridle's half segment of line.
        assert m.nv == 3 * (n + 1)
        assert line_mass == pytest.approx(p.node_mass[1:].sum(), rel=1e-12)
        for i in range(n):
            b = _body(mujoco, m, f"link{i}")
            assert np.allclose(d.xpos[b], p.nodes[i], atol=1e-9)
            assert np.allclose(d.xipos[b], p.nodes[i + 1], atol=1e-9)
    assert np.allclose(_site_pos(mujoco, m, d, "bridle"), p.nodes[n], atol=1e-9)
    assert np.allclose(d.xpos[kite], p.kite_pos, atol=1e-9)
    assert np.allclose(d.xquat[kite], p.kite_quat, atol=1e-9)


def test_the_kite_is_our_plate(mujoco, sky) -> None:
    params, p = sky
    kite = params.kites[0]
    m, _ = mp.build(p, "rope")
    b = _body(mujoco, m, "kite")
    g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "plate")
    assert np.allclose(m.geom_size[g], [kite.span / 2, kite.height / 2, mp.PLATE_THICKNESS / 2])
    assert np.allclose(m.geom_pos[g], p.plate_centre)
    assert m.geom_fluid[g, 0] == 1.0  # the ellipsoid fluid model
    assert np.allclose(m.body_ipos[b], 0.0)  # the body frame is ours: origin at the CG
    # Our inertia, but for the box's thickness (m t²/12 about the in-plane axes).
    thick = kite.mass * mp.PLATE_THICKNESS**2 / 12 * np.diag([1.0, 1.0, 0.0])
    assert np.allclose(_full_inertia(m, b), kite.inertia + thick, rtol=1e-6, atol=1e-12)
    assert np.allclose(thick, 0.0, atol=1e-4 * kite.inertia.max())


def test_the_step_air_and_wind_are_ours(mujoco, sky) -> None:
    params, p = sky
    for string in mp.STRINGS:
        m, _ = mp.build(p, string)
        assert m.opt.timestep == sim.default_dt(params) == 1e-3
        assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
        assert m.opt.density == params.rho
        assert np.allclose(m.opt.gravity, [0, 0, -params.gravity])
        assert np.allclose(m.opt.wind, mp.core_wind().speed * np.array([1.0, 0, 0]))


def test_each_node_drags_on_our_drag_area(mujoco, sky) -> None:
    """The inertia-box model's faces (2 r)², r = √(3/(2m)·(I_j + I_k − I_i)), are our node's
    drag area (line diameter × its half segments)."""
    _, p = sky
    m, _ = mp.build(p, "rope")
    for i in range(1, p.segments):
        b = _body(mujoco, m, f"n{i}")
        inertia, mass = m.body_inertia[b], m.body_mass[b]
        r = np.sqrt(1.5 / mass * (inertia.sum() - 2 * inertia))
        assert np.allclose((2 * r) ** 2, p.node_area[i], rtol=1e-9)


@pytest.mark.parametrize("string", mp.STRINGS)
def test_a_short_flight_stays_finite_and_aloft(mujoco, sky, string) -> None:
    """3 s from the launch (the bench times after 2 s): finite, the kite above the hand and
    downwind of it, the line within 10 % of its length (our reach bound)."""
    _, p = sky
    m, d = mp.build(p, string)
    kite = _body(mujoco, m, "kite")
    for _ in range(3):
        mujoco.mj_step(m, d, nstep=1000)
        assert np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()
        assert d.xpos[kite][2] > p.nodes[0][2] + 5.0
        assert d.xpos[kite][0] > p.nodes[0][0]
        reach = np.linalg.norm(_site_pos(mujoco, m, d, "bridle") - p.nodes[0])
        assert reach <= mp.LINE_LENGTH * (1 + sim.STRETCH_BOUND)


def test_run_gives_both_rates_and_their_ratio(mujoco) -> None:
    out = mp.run(quick=True)
    for n in SEGMENTS:
        core = out[f"core_steps_per_s_{n}_segments"]
        peer = out[f"mujoco_steps_per_s_{n}_segments"]
        ratio = out[f"core_vs_mujoco_{n}_segments"]
        for v in (core, peer, ratio):
            assert math.isfinite(v) and v > 0
        assert ratio == pytest.approx(core / peer, rel=0.01, abs=0.01)
        chain = out[f"mujoco_joint_chain_steps_per_s_{n}_segments"]
        assert out[f"core_vs_mujoco_joint_chain_{n}_segments"] == pytest.approx(
            core / chain, rel=0.01, abs=0.01
        )


def test_run_without_mujoco_says_how_to_install_it(monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "mujoco", None)  # `import mujoco` raises ImportError
    assert mp.run(quick=True) == mp.SKIPPED
    assert "pip install -e '.[bench]'" in mp.SKIPPED["mujoco_peer_skipped"]
