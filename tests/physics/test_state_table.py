"""The state table (physics.sim.table) is the one declaration of the state: SimState, the compiled
view, the launch's arrays, the carry-over, reeling and trim's layout all follow it."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from physics import shapes, sim, wind
from physics.design import trim
from physics.sim import carry, reel, table


def _sky(n: int = 3) -> tuple[sim.SimParams, sim.SimState]:
    kites = tuple(shapes.load(k) for k in ("rectangular", "diamond", "yakko")[:n])
    p = sim.SimParams(kites=kites, line=sim.LineParams(length=12.0))
    return p, sim.initial_state(p)


def _fill(state: sim.SimState, seed: int) -> None:
    """Every field of ``state`` to distinct values (kite-index fields to valid kite indices)."""
    rng = np.random.default_rng(seed)
    k_n = state.kite_pos.shape[0]
    for f in table.FIELDS:
        a = getattr(state, f.name)
        if f.kite_index:
            a[...] = rng.integers(-1, k_n, a.shape)
        elif a.dtype == np.bool_:
            a[...] = rng.random(a.shape) < 0.5
        elif a.dtype.kind == "i" and f.name != "chain_count":
            a[...] = rng.integers(0, 1000, a.shape)
        elif a.dtype.kind == "f":
            a[...] = rng.random(a.shape) + np.arange(a.size).reshape(a.shape)


def test_simstate_and_the_compiled_view_have_the_tables_fields_in_its_order() -> None:
    assert tuple(f.name for f in dataclasses.fields(sim.SimState)) == table.NAMES
    assert tuple(sim.KernelState.FIELDS) == table.NAMES
    assert len(set(table.NAMES)) == len(table.NAMES)


def test_the_launch_allocates_every_field_as_the_table_declares_it() -> None:
    p, st = _sky()
    k_n, c_n, m = len(p.kites), len(p.packed.model.c_start), p.packed.n_nodes
    for f in table.FIELDS:
        a = getattr(st, f.name)
        assert a.shape == (table.row_count(f, k_n, c_n, m), *f.shape), f.name
        assert a.dtype == f.dtype, f.name
        assert a.flags.c_contiguous and a.flags.writeable, f.name
    # Rows the launch does not place hold the table's initial value: the string's spare rows
    # (beyond its nodes, up to its capacity for reeling out).
    c = sim.views.Layout(p, st).string_chain(0)
    spare = slice(sim.views.Layout(p, st).string_rows(0).stop, int(p.packed.model.c_cap[c]))
    for f in table.of_rows(table.NODE, table.SEGMENT):
        if f.name == "seg_strength":
            continue  # drawn for every row of the string's capacity (its weak spots)
        rows = getattr(st, f.name)[spare]
        assert np.all((rows == f.initial) | (np.isnan(rows) & np.isnan(f.initial))), f.name


def test_every_field_has_a_role_rows_and_a_kite_index_only_on_integers() -> None:
    for f in table.FIELDS:
        assert f.role in (table.STATE, table.CARRIED, table.READOUT, table.OUTCOME), f.name
        assert f.rows in (table.GLOBAL, table.KITE, table.CHAIN, table.NODE, table.SEGMENT)
        if f.kite_index:
            assert np.dtype(f.dtype).kind == "i" and f.initial == -1, f.name
    assert [f.name for f in table.linear()] == [
        "kite_pos",
        "kite_vel",
        "kite_quat",
        "kite_omega",
        "tension",
        "chain_pull",
        "node_pos",
        "node_vel",
    ]


def _string(p: sim.SimParams, st: sim.SimState, k: int = 0) -> tuple[int, int, int]:
    c = sim.views.Layout(p, st).string_chain(k)
    r = sim.views.Layout(p, st).string_rows(k)
    return c, r.start, r.stop - r.start


@pytest.mark.parametrize("way", ["split", "merge"])
def test_reeling_moves_every_per_segment_field_with_its_row(way: str) -> None:
    # Line off the reel splits the hand's segment (every row above moves up one); line onto the
    # reel merges it with the next (every row above moves down one). Each SEGMENT field of the
    # table must move: one that reel.move_segment forgets stays behind and fails here.
    p, st = _sky(1)
    c, s0, cnt = _string(p, st)
    _fill(st, 1)
    seg = float(p.packed.model.c_seg[c])
    st.seg_rest[s0 : s0 + cnt] = seg
    st.seg_strength[s0 : s0 + cnt] = 1e6 + np.arange(cnt)  # merging keeps the weaker: row 1
    st.seg_wear[s0 : s0 + cnt] = 0.0
    before = {f.name: getattr(st, f.name).copy() for f in table.of_rows(table.SEGMENT)}
    st.seg_rest[s0] = 1.6 * seg if way == "split" else 0.4 * seg
    reel.resegment(p.packed.kernel, st.kernel(), c)
    moved = 1 if way == "split" else -1
    assert st.chain_count[c] == cnt + moved
    # Rows well above the hand, each from where it was.
    for name, old in before.items():
        new = getattr(st, name)
        for r in range(s0 + 3, s0 + cnt - 2):
            assert np.array_equal(new[r + moved], old[r], equal_nan=True), (name, r)


def test_carry_over_keeps_every_field_of_the_kites_it_keeps() -> None:
    p_old, old = _sky(3)
    _fill(old, 2)
    for c in range(len(old.chain_count)):  # counts within each chain's capacity
        old.chain_count[c] = int(p_old.packed.model.c_cap[c]) - 2 - c
    # Kite 1 goes: kites 0 and 2 become 0 and 1.
    p_new = sim.SimParams(kites=(p_old.kites[0], p_old.kites[2]), line=p_old.line)
    new = sim.initial_state(p_new)
    keep = {0: 0, 1: 2}
    carry.carry_over(p_old, old, p_new, new, keep)
    where = {0: 0, 2: 1}
    old_ch, new_ch = sim.chains(p_old, old), sim.chains(p_new, new)
    for f in table.FIELDS:
        a, b = getattr(old, f.name), getattr(new, f.name)

        def same(x: np.ndarray, y: np.ndarray, f: table.Field = f) -> bool:
            if f.kite_index:
                x = np.vectorize(lambda v: where.get(int(v), -1))(x)
            return np.array_equal(x, y, equal_nan=True)

        if f.rows == table.GLOBAL:
            assert same(a, b), f.name
        elif f.rows == table.KITE:
            for nb_, ob in keep.items():
                assert same(a[ob], b[nb_]), f.name
        else:
            for nb_, ob in keep.items():
                src = [(i, ch) for i, ch in enumerate(old_ch) if ch.kite == ob]
                dst = [(i, ch) for i, ch in enumerate(new_ch) if ch.kite == nb_]
                for (co, o), (cn, n) in zip(src, dst, strict=True):
                    if f.rows == table.CHAIN:
                        assert same(a[co], b[cn]), f.name
                    else:
                        rows = slice(o.start, o.start + o.count)
                        assert same(a[rows], b[n.start : n.start + o.count]), f.name


def test_carry_over_refuses_a_changed_kite() -> None:
    p_old, old = _sky(2)
    p_new = sim.SimParams(kites=(shapes.load("yakko"),), line=p_old.line)
    with pytest.raises(ValueError, match="changed kite"):
        carry.carry_over(p_old, old, p_new, sim.initial_state(p_new), {0: 0})


def test_trims_layout_round_trips_and_holds_the_linear_fields() -> None:
    p, st = _sky(1)
    sim.advance(p, st, sim.Inputs.hold(st), 1e-3, wind.make("uniform", speed=5.0), 50)
    lay = trim.StateLayout.of(p, st)
    x = lay.pack(st)
    assert x.shape == (lay.size,)
    base = lay.unpack(x, st)  # the attitude round-trips through exp and log: to round-off
    assert np.allclose(lay.pack(base), x, rtol=0.0, atol=1e-12)
    # A change to any block lands in its field alone.
    for f in table.linear():
        y = x.copy()
        y[lay.blocks[f.name].start] += 1e-3
        moved = lay.unpack(y, st)
        for g in table.FIELDS:
            differs = not np.array_equal(
                getattr(moved, g.name), getattr(base, g.name), equal_nan=True
            )
            assert differs == (g.name == f.name), (f.name, g.name)


def test_a_sky_with_a_modified_model_leaves_the_original_alone() -> None:
    p, _ = _sky(1)
    comp = p.packed.model.c_compliance.copy()
    comp[1:] = 1e-3
    q = p.with_model(c_compliance=comp)
    assert np.array_equal(q.packed.model.c_compliance, comp)
    assert not np.array_equal(p.packed.model.c_compliance, comp)
    assert q.kites == p.kites and q.packed.n_nodes == p.packed.n_nodes
    with pytest.raises(ValueError, match="no field 'c_nothing'"):
        p.with_model(c_nothing=comp)
    with pytest.raises(ValueError, match="shape and dtype"):
        p.with_model(c_compliance=comp[:1])


def test_the_layout_names_each_kites_rows() -> None:
    p, st = _sky(3)
    lay = sim.views.Layout(p, st)
    for k in range(3):
        chains = [ch for ch in sim.chains(p, st) if ch.kite == k]
        line = chains[0]
        assert lay.string_rows(k) == slice(line.start, line.start + line.count)
        assert lay.segment_rows(k) == slice(line.start, line.start + line.count - 1)
        assert [(r.start, r.stop) for r in lay.tail_rows(k)] == [
            (ch.start, ch.start + ch.count) for ch in chains[1:]
        ]
        assert np.array_equal(lay.string(k), st.node_pos[line.start : line.start + line.count])
    assert lay.wear(0) == 0.0
    r = lay.segment_rows(1)
    st.seg_wear[r.start + 2] = 0.25 * st.seg_strength[r.start + 2]
    assert lay.wear(1) == pytest.approx(0.25) and lay.wear(0) == 0.0


def test_the_compiled_view_follows_a_field_given_a_new_array() -> None:
    """KernelState is built once per state and shares its arrays; a field given a new array
    gets a new view, so the step moves the new array and not the old one."""
    p, st = _sky(1)
    w = wind.AnalyticWind(5.0)
    sim.advance(p, st, sim.Inputs.hold(st), 1e-3, w, 5)
    assert st.kernel() is st.kernel()
    old = st.kite_pos
    st.kite_pos = old.copy()
    before = st.kite_pos.copy()
    sim.advance(p, st, sim.Inputs.hold(st), 1e-3, w, 5)
    assert not np.array_equal(st.kite_pos, before)  # the new array moved
    assert np.array_equal(old, before)  # the old one was left alone


def test_a_sky_and_a_state_survive_pickling_and_copying_with_their_flight() -> None:
    """A sweep's workers receive pickled skies and states; the compiled views (numba
    structrefs, which do not pickle) are rebuilt, and the copy flies exactly as the original."""
    import copy
    import pickle

    p, st = _sky(2)
    w = wind.AnalyticWind(5.0)
    sim.advance(p, st, sim.Inputs.hold(st), 1e-3, w, 50)
    st.kernel()
    for q, s2 in (pickle.loads(pickle.dumps((p, st))), copy.deepcopy((p, st))):
        sim.advance(q, s2, sim.Inputs.hold(s2), 1e-3, w, 200)
        sim.advance(p, st0 := st.copy(), sim.Inputs.hold(st), 1e-3, w, 200)
        assert np.array_equal(s2.kite_pos, st0.kite_pos)
        assert np.array_equal(s2.node_pos, st0.node_pos)
