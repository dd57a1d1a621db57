"""Line materials, line-on-line contact, wear and cutting (physics.fight, physics.sim)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from physics import shapes, sim, wind
from physics.fight import contact, materials

R = 5e-4  # m, the radius of a 1 mm line


def test_every_material_makes_a_valid_line() -> None:
    for name in materials.names():
        ln = sim.LineParams.of_material(name, length=30.0)
        m = materials.get(name)
        assert (ln.material, ln.strength, ln.abrasiveness, ln.friction) == (
            m.name,
            m.strength,
            m.abrasiveness,
            m.friction,
        )
    # Manja saws: it is the most abrasive of them.
    assert max(materials.names(), key=lambda n: materials.get(n).abrasiveness) == "manja"


def test_an_unknown_material_is_named_with_the_choices() -> None:
    with pytest.raises(ValueError, match=r"unknown line material 'silk'.*manja"):
        sim.LineParams.of_material("silk")


def _crossed(offset: float) -> tuple[np.ndarray, ...]:
    """Two 2 m lines of 20 segments crossing at 90°, B 5 mm above A; ``offset`` m shifts B's
    nodes along B (0: a node of each line at the crossing)."""
    n = 21
    xa = np.zeros((n, 3))
    xa[:, 0] = np.linspace(-1.0, 1.0, n)
    xb = np.zeros((n, 3))
    xb[:, 1] = np.linspace(-1.0, 1.0, n) + offset
    xb[:, 2] = 0.005
    pos = np.vstack([xa, xb])
    w = np.full(2 * n, 1.0 / 6e-5)
    w[[0, n - 1, n, 2 * n - 1]] = 0.0  # the ends are held
    rows = np.array(list(range(n - 1)) + list(range(n, 2 * n - 1)))
    seg0 = np.array([0, n - 1, 2 * (n - 1)])
    return pos, w, rows, seg0


def _collide(pos, x0, w, rows, seg0, mu=(0.2, 0.2), abrasive=(1.0, 1.0), dt=1e-3):
    m = len(pos)
    out = {
        "wear": np.zeros(m),
        "worn_by": np.full(m, -1, dtype=np.int64),
        "push": np.zeros((m, 3)),
        "line_force": np.zeros(2),
        "pair_force": np.zeros((2, 2)),
    }
    contact.collide(
        pos,
        x0,
        w,
        rows,
        seg0,
        np.array([R, R]),
        np.array(mu, float),
        np.array(abrasive, float),
        dt,
        out["wear"],
        out["worn_by"],
        out["push"],
        out["line_force"],
        out["pair_force"],
        np.zeros((m, 3)),
        np.zeros((m, 3)),
        np.zeros((contact.MAX_PAIRS, 2), dtype=np.int64),
        np.zeros(contact.MAX_PAIRS),
    )
    return out


def _drive_through(offset: float, touch: bool) -> list[float]:
    """B's free nodes driven down through A at 20 m/s for 50 steps of 1 ms; the signed height
    of B's middle above A's middle after each step."""
    pos, w, rows, seg0 = _crossed(offset)
    n = len(pos) // 2
    side = []
    for _ in range(50):
        x0 = pos.copy()
        pos[n + 1 : 2 * n - 1, 2] -= 20.0 * 1e-3
        if touch:
            _collide(pos, x0, w, rows, seg0)
        side.append(float(pos[n + n // 2, 2] - pos[n // 2, 2]))
    return side


def test_a_line_driven_through_another_at_20_m_s_stays_on_its_side() -> None:
    # 2 cm a step, twenty line diameters: a check at the step's end alone would miss it.
    side = _drive_through(0.0, touch=True)
    assert min(side) > 0.0
    # Without the contact the same motion does pass through (the check can fail).
    assert min(_drive_through(0.0, touch=False)) < -0.5


@pytest.mark.xfail(
    reason="known limit (docs/fighting.md): with the crossing inside a segment of each line "
    "the pushed line's nodes slide round the other within a few steps and it passes",
    strict=True,
)
def test_a_line_driven_through_another_mid_segment_stays_on_its_side() -> None:
    assert min(_drive_through(0.03, touch=True)) > 0.0


def test_the_contact_forces_on_the_two_lines_are_equal_and_opposite() -> None:
    pos, w, rows, seg0 = _crossed(0.0)
    n = len(pos) // 2
    x0 = pos.copy()
    pos[n + 1 : 2 * n - 1, 2] -= 0.01
    pos[n + 1 : 2 * n - 1, 0] += 0.003  # and sliding along A
    out = _collide(pos, x0, w, rows, seg0)
    on_a = out["push"][:n].sum(axis=0)
    on_b = out["push"][n:].sum(axis=0)
    assert np.linalg.norm(on_a) > 0.05  # N: they did press
    np.testing.assert_allclose(on_a, -on_b, atol=1e-9 * float(np.linalg.norm(on_a)))
    assert out["pair_force"][0, 1] == out["pair_force"][1, 0] > 0.0


def _one_rub(slide: float, mu: float) -> tuple[float, float, float]:
    """One step: B pressed 1 mm into A and slid ``slide`` m along A (x). Returns (wear on A N,
    wear on B N, normal force N)."""
    pos, w, rows, seg0 = _crossed(0.05)
    n = len(pos) // 2
    pos[:n, 0] += 0.05  # both crossings mid-segment: one pair of segments touches
    x0 = pos.copy()
    x0[n:, 2] = 2 * R + 1e-4  # touching at the start, just apart
    pos[:] = x0
    pos[n + 1 : 2 * n - 1, 2] -= 1e-3
    pos[n + 1 : 2 * n - 1, 0] += slide
    out = _collide(pos, x0, w, rows, seg0, mu=(mu, mu), abrasive=(2.0, 3.0))
    return float(out["wear"][:n].sum()), float(out["wear"][n:].sum()), out["pair_force"][0, 1]


def test_wear_grows_with_the_other_lines_abrasiveness_and_the_sliding() -> None:
    # Archard: each line loses k_other × F_N × slip. Both lines see the same F_N and slip, so
    # their wear is in the ratio of the other line's abrasiveness, exactly.
    s = 1e-4
    wa, wb, fn = _one_rub(s, 0.0)
    assert fn > 0.0 and wa > 0.0
    assert wa / wb == pytest.approx(3.0 / 2.0, rel=1e-9)
    # Twice the sliding at the same push: twice the wear (within 10 %: the slip the contact
    # leaves is less than the slide imposed, the normal being tilted by the slide,
    # docs/fighting.md known limits).
    wa2, _, fn2 = _one_rub(2 * s, 0.0)
    assert fn2 == pytest.approx(fn, rel=0.02)
    assert wa2 / wa == pytest.approx(2.0, rel=0.1)
    # Friction holds some of the sliding back: less slip, less wear; none without sliding.
    assert _one_rub(s, 0.5)[0] < wa
    assert _one_rub(0.0, 0.5)[0] < 1e-12


# ----------------------------------------------------------------------------- in the sky


def _sky(n_kites: int = 1, spacing: float = 10.0, material: str = "cotton", **kw):
    k = dataclasses.replace(shapes.load("rectangular"), tails=())
    ln = sim.LineParams.of_material(material, length=20.0)
    p = sim.SimParams(kites=(k,) * n_kites, lines=(ln,) * n_kites, hand_spacing=spacing, **kw)
    st = sim.initial_state(p, seed=1)
    return p, st, wind.make("uniform", speed=6.0), sim.Inputs.hold(st)


def test_a_line_parts_exactly_when_its_wear_leaves_less_strength_than_its_tension() -> None:
    p, st, w, inp = _sky()
    sim.advance(p, st, inp, 1e-3, w, 2000)  # settled on its line
    c = int(p.packed.model.k_string[0])
    row = int(p.packed.model.c_start[c]) + 10
    sim.advance(p, st, inp, 1e-3, w, 1)
    margin = 0.3  # N: the tension moves by far less than this in one step
    st.seg_wear[row] = st.seg_strength[row] - st.seg_tension[row] - margin
    sim.advance(p, st, inp, 1e-3, w, 1)
    assert not st.line_cut(0)
    st.seg_wear[row] = st.seg_strength[row] - st.seg_tension[row] + margin
    st.seg_worn_by[row] = -1
    sim.advance(p, st, inp, 1e-3, w, 1)
    assert st.line_cut(0) and st.cut_seg[0] == 10
    assert st.cut_at[0] == pytest.approx(st.time)
    assert "its line was cut" in st.outcome(0)
    assert len(sim.line_pieces(p, st, 0)) == 2


def test_a_cut_kite_flies_free_with_its_upper_line_and_both_come_down() -> None:
    p, st, w, inp = _sky()
    sim.advance(p, st, inp, 1e-3, w, 2000)
    c = int(p.packed.model.k_string[0])
    s0 = int(p.packed.model.c_start[c])
    z0 = float(st.kite_pos[0, 2])
    st.seg_wear[s0 + 20] = 1e9  # worn through
    sim.advance(p, st, inp, 1e-3, w, 1)
    assert st.line_cut(0)
    hand_piece, kite_piece = sim.line_pieces(p, st, 0)
    length = st.line_length[0]
    sim.advance(p, st, inp, 1e-3, w, 8000)
    hand_piece, kite_piece = sim.line_pieces(p, st, 0)
    # Nothing holds the kite: it has come down from ~z0 and drifted beyond its line's reach.
    assert st.kite_pos[0, 2] < 0.6 * z0
    assert np.linalg.norm(st.kite_pos[0, :2] - st.hand[0, :2]) > length
    # The upper piece went with the kite; the lower piece lies on the grass from the hand.
    assert np.linalg.norm(kite_piece[-1] - st.kite_pos[0]) < 1.0
    assert np.max(hand_piece[len(hand_piece) // 2 :, 2]) < 0.1
    # No more reeling on a cut line.
    n_before = int(st.chain_count[c])
    inp.reel_rate[0] = 2.0
    sim.advance(p, st, inp, 1e-3, w, 500)
    assert int(st.chain_count[c]) == n_before


def test_lines_that_never_cross_do_not_wear() -> None:
    p, st, w, inp = _sky(n_kites=3, spacing=8.0)
    sim.advance(p, st, inp, 1e-3, w, 6000)
    assert not np.any(st.seg_wear)
    assert not np.any(st.contact_force)
    assert np.all(st.contact_with == -1) and np.all(st.cut_seg == -1)


def test_reeling_out_carries_the_wear_up_the_line_with_its_material() -> None:
    p, st, w, inp = _sky()
    sim.advance(p, st, inp, 1e-3, w, 1000)
    c = int(p.packed.model.k_string[0])
    s0 = int(p.packed.model.c_start[c])
    st.seg_wear[s0 + 5] = 7.0
    strength = float(st.seg_strength[s0 + 5])
    n0 = int(st.chain_count[c])
    inp.reel_rate[0] = 1.0
    sim.advance(p, st, inp, 1e-3, w, 1500)  # 1.5 m: five new segments at the hand
    added = int(st.chain_count[c]) - n0
    assert added >= 4
    assert st.seg_wear[s0 + 5 + added] == 7.0
    assert st.seg_strength[s0 + 5 + added] == strength
    assert np.count_nonzero(st.seg_wear) == 1
    assert math.isfinite(st.seg_strength[s0])  # the fresh line at the hand has a strength
