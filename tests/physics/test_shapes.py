"""Planforms, strip decompositions (paper §3.7, Fig. 11), mass properties and preset validation."""

import itertools
import math

import numpy as np
import pytest

from physics import shapes


@pytest.mark.parametrize(
    ("name", "n_pitch", "n_roll", "n_tails"),
    [("rectangular", 1, 1, 2), ("diamond", 5, 5, 1), ("yakko", 3, 2, 2)],
)
def test_presets_have_the_papers_decompositions(name, n_pitch, n_roll, n_tails):
    k = shapes.load(name)
    assert len(k.pitch_strips) == n_pitch
    assert len(k.roll_strips) == n_roll
    assert len(k.tails) == n_tails


@pytest.mark.parametrize("name", ["rectangular", "diamond", "yakko"])
def test_strip_areas_sum_to_the_planform_area(name):
    k = shapes.load(name)
    for strips in (k.pitch_strips, k.roll_strips):
        area = np.sum((strips[:, 2] - strips[:, 0]) * (strips[:, 3] - strips[:, 1]))
        assert area == pytest.approx(k.area, rel=1e-12)
    # Pitch strips have constant height: no two adjacent ones share the same y-interval.
    p = k.pitch_strips
    for a, b in itertools.pairwise(p):
        assert (a[1], a[3]) != (b[1], b[3])


def test_pitch_and_roll_strips_are_columns_and_rows():
    k = shapes.load("yakko")
    # Columns: sleeve, body, sleeve; the body runs the full height.
    heights = sorted(k.pitch_strips[:, 3] - k.pitch_strips[:, 1])
    assert heights == pytest.approx([0.3, 0.3, 0.75])
    widths = sorted(k.roll_strips[:, 2] - k.roll_strips[:, 0])
    assert widths == pytest.approx([0.36, 0.9])


def test_overlapping_rectangles_count_once():
    rects = np.array([[0, 0, 2, 1], [1, 0, 3, 1]], float)
    assert shapes.union_area(rects) == pytest.approx(3.0)


def test_plate_inertia_matches_the_analytic_formula():
    b, c, rho = 0.5, 0.7, 0.045
    m, cg, inertia = shapes.plate_inertia(np.array([[-b / 2, -c / 2, b / 2, c / 2]]), rho)
    assert m == pytest.approx(rho * b * c)
    np.testing.assert_allclose(cg, 0, atol=1e-15)
    expected = np.diag([m * c**2 / 12, m * b**2 / 12, m * (b**2 + c**2) / 12])
    np.testing.assert_allclose(inertia, expected, rtol=1e-12, atol=1e-15)


def test_plate_inertia_independent_of_how_the_plate_is_cut():
    whole = shapes.plate_inertia(np.array([[0, 0, 1, 2]], float), 1.0)
    cut = shapes.plate_inertia(np.array([[0, 0, 0.3, 2], [0.3, 0, 1, 2]], float), 1.0)
    np.testing.assert_allclose(cut[2], whole[2], rtol=1e-12)


def test_preset_mass_cg_and_bridle_are_realistic():
    k = shapes.load("rectangular")
    assert 0.040 < k.mass < 0.050  # a 0.5 × 0.7 m washi-and-bamboo kaku-dako, about 45 g
    assert k.bridle[2] < 0
    # Body frame: the planform is given about the CG.
    assert np.allclose(k.inertia, k.inertia.T)
    assert np.all(np.linalg.eigvalsh(k.inertia) > 0)


def test_rod_inertia_thin_rod():
    s = shapes.Spar((0.0, -0.5), (0.0, 0.5), 0.01, 0.01, 1000.0, 1e9)
    m, _c, inertia = shapes.rod_inertia(s)
    assert m == pytest.approx(0.1)
    assert inertia[0, 0] == pytest.approx(m / 12) and inertia[1, 1] == pytest.approx(0.0)


def _doc(**over):
    doc = {
        "sail": {"rectangles": [[-0.25, -0.35, 0.25, 0.35]], "areal_density": 0.045},
        "bridle": {"point": [0.0, 0.1, -0.2]},
        "tail": [
            {
                "attach": [0, -0.35],
                "length": 1.0,
                "width": 0.04,
                "mass_per_length": 0.002,
                "segments": 8,
                "cd": 0.3,
            }
        ],
    }
    for k, v in over.items():
        doc[k] = v
    return doc


def test_valid_document_loads():
    k = shapes.from_dict(_doc())
    assert k.area == pytest.approx(0.35)


@pytest.mark.parametrize(
    ("doc", "field"),
    [
        (
            _doc(sail={"rectangles": [[0.25, -0.35, -0.25, 0.35]], "areal_density": 0.045}),
            "sail.rectangles[0]",
        ),
        (
            _doc(sail={"rectangles": [[-0.25, -0.35, 0.25, 0.35]], "areal_density": 0.0}),
            "sail.areal_density",
        ),
        (
            _doc(
                sail={
                    "rectangles": [[-0.25, -0.35, 0.25, 0.35]],
                    "areal_density": 0.045,
                    "colour": "red",
                }
            ),
            "sail.colour",
        ),
        (_doc(wings=3), "wings"),
        (
            _doc(sail={"rectangles": [[[0, 0], [1, 0], [1.2, 1], [0, 1]]], "areal_density": 0.04}),
            "not an axis-aligned rectangle",
        ),
        (_doc(bridle={"point": [0.0, 0.1, 0.2]}), "bridle.point"),
        (
            _doc(
                tail=[
                    {
                        "attach": [0, 0],
                        "length": -1.0,
                        "width": 0.04,
                        "mass_per_length": 0.002,
                        "segments": 8,
                        "cd": 0.3,
                    }
                ]
            ),
            "tail[0].length",
        ),
    ],
)
def test_bad_kite_files_name_the_field(doc, field):
    with pytest.raises(shapes.KiteFileError, match=field.replace("[", r"\[").replace("]", r"\]")):
        shapes.from_dict(doc)


def test_polygon_rectangles_are_accepted():
    doc = _doc(
        sail={
            "rectangles": [[[-0.25, -0.35], [0.25, -0.35], [0.25, 0.35], [-0.25, 0.35]]],
            "areal_density": 0.045,
        }
    )
    assert shapes.from_dict(doc).area == pytest.approx(0.35)


def test_unknown_preset_lists_the_choices(tmp_path):
    with pytest.raises(shapes.KiteFileError, match="rectangular"):
        shapes.load("box")
    bad = tmp_path / "k.toml"
    bad.write_text("sail = [")
    with pytest.raises(shapes.KiteFileError, match="not valid TOML"):
        shapes.load(bad)
    with pytest.raises(shapes.KiteFileError, match="cannot read"):
        shapes.load(tmp_path / "missing.toml")


def test_zero_mass_kite_is_refused():
    doc = _doc(sail={"rectangles": [[-0.25, -0.35, 0.25, 0.35]], "areal_density": 1e-300})
    doc["sail"]["areal_density"] = 0
    with pytest.raises(shapes.KiteFileError, match="areal_density"):
        shapes.from_dict(doc)
    assert math.isfinite(shapes.load("diamond").mass)
