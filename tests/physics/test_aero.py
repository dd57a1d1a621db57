"""Plate coefficients and eqs. (1)–(2): tables, the AR blend, the >45° extension, force geometry."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from physics import aero

TABLE = np.loadtxt(aero.DATA / "plate_coefficients.csv", delimiter=",", comments="#", skiprows=7)


@pytest.mark.parametrize("row", range(0, 46, 5))
def test_lookup_exact_at_table_points(row):
    a, cl68, cd68, cl148, cd148 = TABLE[row]
    assert aero.plate_coefficients(a, 0.68)[:2] == pytest.approx((cl68, cd68), abs=1e-12)
    assert aero.plate_coefficients(a, 1.48)[:2] == pytest.approx((cl148, cd148), abs=1e-12)


def test_aspect_ratio_blend_midway_is_the_mean():
    for a in (5.0, 21.0, 33.0, 45.0):
        lo = aero.plate_coefficients(a, 0.68)
        hi = aero.plate_coefficients(a, 1.48)
        mid = aero.plate_coefficients(a, 1.08)
        assert mid[0] == pytest.approx((lo[0] + hi[0]) / 2, abs=1e-12)
        assert mid[1] == pytest.approx((lo[1] + hi[1]) / 2, abs=1e-12)


def test_aspect_ratio_blend_weights_follow_the_spec_not_the_inverted_one():
    # Weight (AR − 0.68)/0.8 on the AR 1.48 table: at AR 0.88 a quarter of the way to it.
    a = 20.0
    lo, hi = aero.plate_coefficients(a, 0.68)[0], aero.plate_coefficients(a, 1.48)[0]
    assert aero.plate_coefficients(a, 0.88)[0] == pytest.approx(0.75 * lo + 0.25 * hi, abs=1e-12)


def test_aspect_ratio_outside_tables_is_clamped():
    assert aero.plate_coefficients(30, 0.2) == aero.plate_coefficients(30, 0.68)
    assert aero.plate_coefficients(30, 4.0) == aero.plate_coefficients(30, 1.48)


def test_linear_in_alpha_between_table_points():
    a0, a1 = aero.plate_coefficients(12, 0.68), aero.plate_coefficients(13, 0.68)
    m = aero.plate_coefficients(12.5, 0.68)
    assert m[0] == pytest.approx((a0[0] + a1[0]) / 2, abs=1e-12)


@pytest.mark.parametrize("model", aero.MODELS)
@pytest.mark.parametrize("ar", [0.68, 1.0, 1.48])
def test_extension_continuous_at_45_and_no_lift_at_90(model, ar):
    below = aero.plate_coefficients(45.0 - 1e-9, ar, model)
    above = aero.plate_coefficients(45.0 + 1e-9, ar, model)
    assert above[0] == pytest.approx(below[0], abs=1e-6)
    assert above[1] == pytest.approx(below[1], abs=1e-6)
    assert aero.plate_coefficients(90.0, ar, model)[0] == pytest.approx(0.0, abs=1e-12)


def test_paper_extension_formulas():
    cl45, cd45, _ = aero.plate_coefficients(45, 0.68)
    for a in (50.0, 60.0, 75.0, 90.0):
        cl, cd, _ = aero.plate_coefficients(a, 0.68)
        assert cl == pytest.approx(cl45 * math.sin(math.radians(2 * a)), rel=1e-12)
        assert cd == pytest.approx(cd45 * (1 - math.cos(math.radians(2 * a))), rel=1e-12)
    # The paper's known overestimate: twice CD(45°) broadside.
    assert aero.plate_coefficients(90, 0.68)[1] == pytest.approx(2 * 1.1915, rel=1e-9)


def test_flat_plate_model_gives_the_broadside_drag():
    assert aero.plate_coefficients(90, 0.68, "flat-plate")[1] == pytest.approx(1.17, rel=1e-9)


def test_centre_of_pressure_held_below_20_and_half_chord_broadside():
    r20 = aero.plate_coefficients(20, 1.0)[2]
    assert r20 == pytest.approx(0.2873)
    assert aero.plate_coefficients(5, 1.0)[2] == r20
    assert aero.plate_coefficients(90, 1.0)[2] == pytest.approx(0.5)


def test_unknown_model_is_named():
    with pytest.raises(ValueError, match="flat-plate"):
        aero.model_code("hoerner")


unit = st.floats(-1, 1, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(st.tuples(unit, unit, unit), st.tuples(unit, unit, unit), st.floats(0.01, 2))
def test_lift_perpendicular_and_drag_parallel_to_the_flow(u, n, cl):
    u, n = np.array(u) * 10, np.array(n)
    if np.linalg.norm(n) < 1e-3 or np.linalg.norm(u) < 1e-3:
        return
    n /= np.linalg.norm(n)
    lift, drag = aero.forces(u, n, area=0.35, cl=cl, cd=0.5)
    assert abs(lift @ u) <= 1e-9 * np.linalg.norm(lift) * np.linalg.norm(u) + 1e-12
    assert np.linalg.norm(np.cross(drag, u)) <= 1e-9 * np.linalg.norm(drag) * np.linalg.norm(u)
    assert drag @ u > 0
    if np.linalg.norm(lift) > 0:
        # The lift magnitude is ½ CL ρ S |U|² (the measured CL's definition).
        assert np.linalg.norm(lift) == pytest.approx(0.5 * cl * 1.225 * 0.35 * (u @ u), rel=1e-9)


def test_forces_vanish_in_still_air():
    lift, drag = aero.forces(np.zeros(3), np.array([0, 0, 1.0]), 0.35, 1.0, 1.0)
    assert not lift.any() and not drag.any()


def _strip(u, plane=aero.PLANE_PITCH, rect=(-0.25, -0.35, 0.25, 0.35)):
    f, p = np.zeros(3), np.zeros(3)
    a = aero.strip_force(
        np.asarray(u, float),
        plane,
        rect[0],
        rect[1],
        rect[2],
        rect[3],
        1.0,
        1.225,
        0,
        aero.TABLE,
        aero.R_TABLE,
        f,
        p,
    )
    return f, p, a


def test_strip_force_matches_eqs_1_2_in_its_plane():
    # Flow over the nose at 25°: U = |U| (0, −cos α, sin α) in body axes.
    a = math.radians(25)
    u = 5 * np.array([0, -math.cos(a), math.sin(a)])
    f, p, alpha = _strip(u)
    assert alpha == pytest.approx(a)
    cl, cd, r = aero.plate_coefficients(25, 0.5 / 0.7)
    lift, drag = aero.forces(u, np.array([0, 0, 1.0]), 0.35, cl, cd)
    np.testing.assert_allclose(f, lift + drag, rtol=1e-12, atol=1e-12)
    # Working point r·c below the leading (top) edge, on the centreline.
    assert p[1] == pytest.approx(0.35 - r * 0.7)
    assert p[0] == pytest.approx(0.0)


def test_flow_onto_the_back_reverses_the_normal_force():
    a = math.radians(20)
    front, _, _ = _strip(5 * np.array([0, -math.cos(a), math.sin(a)]))
    back, _, _ = _strip(5 * np.array([0, -math.cos(a), -math.sin(a)]))
    assert front[2] > 0 > back[2]
    assert back[2] == pytest.approx(-front[2])
    assert back[1] == pytest.approx(front[1])


def test_roll_strip_aspect_ratio_is_height_over_width_and_side_leading_edge():
    a = math.radians(30)
    u = 5 * np.array([-math.cos(a), 0, math.sin(a)])  # flow from the +x side
    f, p, _ = _strip(u, aero.PLANE_ROLL, (-0.25, -0.35, 0.25, 0.35))
    cl, cd, r = aero.plate_coefficients(30, 0.7 / 0.5)
    lift, drag = aero.forces(u, np.array([0, 0, 1.0]), 0.35, cl, cd)
    np.testing.assert_allclose(f, lift + drag, rtol=1e-12)
    assert p[0] == pytest.approx(0.25 - r * 0.5)
