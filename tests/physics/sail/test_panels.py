"""The bowed sail's surface and its strips as tilted panels (physics/sail/panels.py): the flat
limit is the paper's strip, a symmetric sail in symmetric flow has no lateral loads, and in a
sideslip the bow acts as a keel and as dihedral. The surface matches the renderers' (shape.py)."""

import numpy as np
import pytest

from physics import aero, shapes
from physics.sail import panels, shape
from physics.sail import spars as sail_spars
from tests.physics.sail import kites

RHO = 1.225


def _strip_loads(k, sp, depth, chord, u, w, plane, rect) -> np.ndarray:
    acc = np.zeros(6)
    panels.strip_loads(
        sp, 0, np.asarray(depth, float), np.asarray(chord, float), np.asarray(u, float),
        np.asarray(w, float), plane, np.asarray(rect, float), RHO, aero.MODEL_PAPER, aero.TABLE,
        aero.R_TABLE, np.zeros(3), np.zeros(3), np.zeros(3), acc,
    )  # fmt: skip
    return acc


def _flat_strip(u, w, plane, rect) -> np.ndarray:
    """The flat kite's strip in the step (physics/sim/loads.py, kite_loads' flat branch), as
    (force (3,) N, moment (3,) N m) body frame: two passes, the second at the working point."""
    x0, y0, x1, y1 = rect
    f, p, ul = np.zeros(3), np.zeros(3), np.zeros(3)
    px, py = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    for _ in range(2):
        ul[0] = u[0] + w[2] * py
        ul[1] = u[1] - w[2] * px
        ul[2] = u[2] - (w[0] * py - w[1] * px)
        aero.strip_force(
            ul, plane, x0, y0, x1, y1, 1.0, RHO, aero.MODEL_PAPER, aero.TABLE, aero.R_TABLE, f, p
        )
        px, py = p[0], p[1]
    out = np.zeros(6)
    if plane == aero.PLANE_PITCH:
        out[1], out[2] = f[1], f[2]
        out[3] = py * f[2]
        out[5] = px * f[1]
    else:
        out[0] = f[0]
        out[4] = -px * f[2]
        out[5] = -py * f[0]
    return out


def _whole_sail(k, depth, chord, u, w=(0.0, 0.0, 0.0)) -> np.ndarray:
    sp = sail_spars.pack([k])
    acc = np.zeros(6)
    for plane, strips in ((aero.PLANE_PITCH, k.pitch_strips), (aero.PLANE_ROLL, k.roll_strips)):
        for rect in strips:
            acc += _strip_loads(k, sp, depth, chord, u, w, plane, rect)
    return acc


# ------------------------------------------------------------------ the flat limit

# Strips in the body frame of the one-spar test kite (its spars' centre is x_c = 0 there, the kite
# being mirror-symmetric): pitch columns and roll rows, across the centre or to one side.
PITCH_ACROSS = (-0.25, -0.30, 0.25, 0.32)
PITCH_SIDE = (0.05, -0.30, 0.25, 0.32)
ROLL_ACROSS = (-0.25, 0.10, 0.25, 0.25)
ROLL_SIDE = (-0.25, -0.20, -0.10, -0.05)
FLOWS = [(0.0, -6.0, 4.0), (1.3, -5.0, 3.5), (-2.0, 4.0, 1.0), (0.5, -1.0, -6.0)]


@pytest.fixture(scope="module")
def one_spar():
    k = shapes.from_dict(kites.kaku())
    sp = sail_spars.pack([k])
    assert sp.xc.tolist() == pytest.approx([0.0], abs=1e-12)
    return k, sp


def _same(a: np.ndarray, b: np.ndarray, idx: list[int], u, rect) -> None:
    """a == b in ``idx`` to 1e-12 of the strip's dynamic pressure force ½ρ|U|²S (N; the moments'
    arms are under 1 m, so N m to the same bound): rounding, not a missing term."""
    q_s = 0.5 * RHO * float(np.dot(u, u)) * (rect[2] - rect[0]) * (rect[3] - rect[1])
    np.testing.assert_allclose(a[idx], b[idx], rtol=0, atol=1e-12 * q_s)


@pytest.mark.parametrize("u", FLOWS)
@pytest.mark.parametrize(
    ("rect", "w"),
    [
        (PITCH_SIDE, (0.7, -0.4, 0.9)),
        # Across the centre the two panels sample the rotation's flow at their own x; with ω about
        # x alone that flow is the same across the span, so the panels sum to the strip exactly.
        (PITCH_ACROSS, (0.7, 0.0, 0.0)),
    ],
)
def test_unbowed_pitch_strip_is_the_papers(one_spar, u, rect, w):
    k, sp = one_spar
    got = _strip_loads(k, sp, [0.0], [1.0], u, w, aero.PLANE_PITCH, rect)
    flat = _flat_strip(u, w, aero.PLANE_PITCH, rect)
    # Force and the pitch (x) and yaw (z) moments are the paper's (its flat pitch strip drops
    # the moment about the centreline; the panels keep it, module docstring).
    _same(got, flat, [0, 1, 2, 3, 5], u, rect)
    # The kept moment about y is the normal force at the panels' centres: −x_s F_z in all.
    assert got[4] == pytest.approx(-0.5 * (rect[0] + rect[2]) * flat[2], rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("u", FLOWS)
@pytest.mark.parametrize(
    ("rect", "w"), [(ROLL_SIDE, (0.7, -0.4, 0.9)), (ROLL_ACROSS, (0.7, 0.0, 0.0))]
)
def test_unbowed_roll_strip_is_the_papers(one_spar, u, rect, w):
    k, sp = one_spar
    got = _strip_loads(k, sp, [0.0], [1.0], u, w, aero.PLANE_ROLL, rect)
    flat = _flat_strip(u, w, aero.PLANE_ROLL, rect)
    # Side force, roll and yaw moments; nothing else. (A centred row with no sideslip has none at
    # all: its normal force acts on the centreline.)
    _same(got, flat, [0, 1, 2, 3, 4, 5], u, rect)
    if u[0] != 0.0:
        assert abs(flat[0]) > 0.0 and abs(flat[4]) > 0.0


def test_unbowed_whole_sail_symmetric_flow_has_no_extra_roll_moment(one_spar):
    # The pitch panels' kept moment about y cancels over a mirror-symmetric flat sail.
    k, _ = one_spar
    acc = _whole_sail(k, [0.0], [1.0], (0.0, -6.0, 4.0))
    assert abs(acc[4]) <= 1e-12 * abs(acc[2]) * k.span


# ------------------------------------------------------------------ symmetry


@pytest.mark.parametrize(
    ("name", "pull"), [("rectangular", 20.0), ("rokkaku", 0.0), ("rokkaku", 20.0), ("edo", 20.0)]
)
def test_bowed_sail_in_symmetric_flow_has_no_lateral_loads(name, pull):
    # A mirror-symmetric sail (about its centreline x = 0, body frame) in a flow with no sideslip
    # (U_x = 0) and no yaw or roll rate: no side force, no roll (about y) or yaw (about z) moment.
    k = shapes.load(name)
    depth, chord, _ = sail_spars.bend_kite(k, pull)
    assert depth.max() > 0.005 * k.span  # it is bowed (rokkaku at rest, all under load)
    acc = _whole_sail(k, depth, chord, (0.0, -6.0, 4.0), w=(0.8, 0.0, 0.0))
    normal = abs(acc[2])
    # Round-off only: the CG's x in the body frame is 0 to ~1e-17 m.
    assert abs(acc[0]) <= 1e-9 * normal
    assert abs(acc[4]) <= 1e-9 * normal * k.span
    assert abs(acc[5]) <= 1e-9 * normal * k.span


# ------------------------------------------------------------------ sideslip: keel and dihedral


def test_sideslip_bow_gives_a_keel_and_dihedral_that_face_the_wind():
    """Sign, from docs/conventions.md and the code: body x runs along the span, z = x × y is the
    sail normal from the front (windward) face to the back, and U is the air relative to the
    kite. U_x > 0 is a sideslip β > 0: the air comes from the kite's −x side. The bow sweeps the
    tips back (+z), so the −x half's normal n = (+sin θ, 0, cos θ) takes more of the flow and the
    +x half's less: the windward (−x) half pushes harder toward +z, and at x < 0 a push F_z > 0
    gives M_y = z F_x − x F_z > 0. A positive M_y turns body x toward −z, i.e. the normal
    z toward +x: toward the relative wind's direction. So the bow's moment about the centreline
    has the sign of U_x (of β), the sense that turns the sail to face the relative wind, and
    grows with the bow; the tilted panels' side area (the keel) pushes with the sideslip, +x."""
    k = shapes.from_dict(kites.kaku())
    l_spar = next(s.length for s in k.spars if s.bows)
    u = np.array([1.2, -6.0, 4.0])
    mirrored = u * np.array([-1.0, 1.0, 1.0])
    rows = []
    for frac in (0.0, 0.02, 0.06, 0.12):
        acc = _whole_sail(k, [frac * l_spar], [1.0], u)
        back = _whole_sail(k, [frac * l_spar], [1.0], mirrored)
        # Mirror symmetry: the opposite sideslip gives the opposite lateral loads.
        np.testing.assert_allclose(back[[0, 4, 5]], -acc[[0, 4, 5]], atol=1e-12 * abs(acc[2]))
        rows.append(acc)
    rows = np.array(rows)
    side, m_y = rows[:, 0], rows[:, 4]
    assert np.all(np.diff(side) > 0.0)  # the keel: more side force along U_x with more bow
    assert side[-1] > 0.0
    assert np.all(np.diff(m_y) > 0.0)  # dihedral: more moment about the centreline, of U_x's sign
    assert np.all(m_y > 0.0)
    # The bow's share is not a rounding effect: at 12 % of the span it more than doubles M_y.
    assert m_y[-1] > 2.0 * m_y[0]


def test_dihedral_moment_vanishes_without_sideslip_and_flips_with_it():
    k = shapes.from_dict(kites.kaku())
    depth = [0.05]
    m = [_whole_sail(k, depth, [1.0], (ux, -6.0, 4.0))[4] for ux in (-1.0, -0.3, 0.0, 0.3, 1.0)]
    assert m[0] < m[1] < 0.0 < m[3] < m[4]
    assert abs(m[2]) <= 1e-12 * max(abs(v) for v in m)


# ------------------------------------------------------------------ surface


def _surface_grid(k: shapes.KiteParams) -> np.ndarray:
    x0, y0 = k.rectangles[:, :2].min(axis=0)
    x1, y1 = k.rectangles[:, 2:].max(axis=0)
    # Past the sail in y too: beyond the outermost spars the bow is held.
    xs = np.linspace(x0, x1, 13)
    ys = np.linspace(y0 - 0.05, y1 + 0.05, 17)
    return np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1)


@pytest.mark.parametrize(
    "doc",
    [
        pytest.param(kites.kaku(), id="one-spar"),
        pytest.param(kites.rokkaku(), id="rokkaku-like"),
        pytest.param(kites.rokkaku(upper={"bow_string": 0.93}, y_lower=0.3), id="rokkaku-string"),
    ],
)
@pytest.mark.parametrize("pull", [0.0, 8.0, 40.0])
def test_surface_matches_shape_points(doc, pull):
    k = shapes.from_dict(doc)
    sp = sail_spars.pack([k])
    depth, chord, _ = sail_spars.bend_kite(k, pull)
    grid = _surface_grid(k)
    pts = shape.points(k, pull, grid)
    for idx in np.ndindex(grid.shape[:-1]):
        s, y = grid[idx]
        x_b, z_b = panels.surface(sp, 0, depth, chord, float(s), float(y))
        assert x_b == pytest.approx(pts[idx][0], abs=1e-12)
        assert z_b == pytest.approx(pts[idx][2], abs=1e-12)
        assert pts[idx][1] == y
    # The tips are swept back by each spar's depth, the centre stays put.
    for b, sy in enumerate(sp.y):
        xc, half = sp.xc[b], 0.5 * sp.length[b]
        assert panels.surface(sp, 0, depth, chord, xc, sy) == pytest.approx((xc, 0.0), abs=1e-15)
        x_tip, z_tip = panels.surface(sp, 0, depth, chord, xc + half, sy)
        assert z_tip == pytest.approx(depth[b], rel=1e-12)
        assert x_tip == pytest.approx(xc + half * chord[b], rel=1e-12)


def test_surface_of_two_spars_interpolates_between_them():
    k = shapes.from_dict(kites.rokkaku())
    sp = sail_spars.pack([k])
    depth, chord, _ = sail_spars.bend_kite(k, 10.0)
    assert depth[0] != depth[1]
    tip = 0.48 - float(sp.xc[0])
    y_mid = 0.25 * sp.y[0] + 0.75 * sp.y[1]
    _, z = panels.surface(sp, 0, depth, chord, tip, y_mid)
    assert z == pytest.approx(0.25 * depth[0] + 0.75 * depth[1], rel=1e-12)
    # Beyond the outermost spar the bow is held, not extrapolated.
    assert panels.surface(sp, 0, depth, chord, tip, sp.y[1] + 0.2)[1] == pytest.approx(depth[1])
    assert panels.surface(sp, 0, depth, chord, tip, sp.y[0] - 0.2)[1] == pytest.approx(depth[0])


def test_unit_bow_is_eq6s_curve_from_the_centre():
    # Eq. (6)'s d(x) = d0 (l − 2x)(l² + 2lx − 2x²)/l³ (x from the centre, d(l/2) = 0) seen from
    # the centre, (d0 − d)/d0 with u = 2x/l, is (3u² − u³)/2. Here l = 1 m.
    x = np.linspace(0.0, 0.5, 11)
    eq6 = (1.0 - 2 * x) * (1.0 + 2 * x - 2 * x**2)
    u = 2.0 * x
    np.testing.assert_allclose(shape.unit_bow(u), 1.0 - eq6, atol=1e-15)
    assert shape.unit_bow(np.array([1.5, -2.0])).tolist() == [1.0, 1.0]


def test_flat_kite_points_stay_in_the_plane():
    k = shapes.from_dict(kites.kaku(kites.spar()))
    xy = _surface_grid(k)
    pts = shape.points(k, 30.0, xy)
    np.testing.assert_array_equal(pts[..., :2], xy)
    assert not pts[..., 2].any()
    assert shape.depth_and_chord(k, 30.0) == (0.0, 1.0)


def test_depth_and_chord_are_the_deepest_and_narrowest():
    k = shapes.from_dict(kites.rokkaku())
    depth, chord, _ = sail_spars.bend_kite(k, 12.0)
    assert shape.depth_and_chord(k, 12.0) == (float(depth.max()), float(chord.min()))
