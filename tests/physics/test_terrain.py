"""Heightfields: shapes, bilinear sampling, PNG loading, validation, mesh."""

from __future__ import annotations

import struct
import zlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image

from physics import terrain

EXTENT = (-10.0, 40.0, -30.0, 30.0)


def test_flat_is_zero_everywhere():
    hf = terrain.make("flat", EXTENT)
    x = np.linspace(-20, 50, 17)
    assert np.all(hf.height_at(x, x) == 0.0)
    n = hf.normal_at(x, x)
    np.testing.assert_allclose(n, np.tile([0.0, 0.0, 1.0], (17, 1)))


def test_slope_rises_downwind_and_levels_off():
    hf = terrain.make("slope", EXTENT, height=8.0, x_start=10.0, x_end=30.0)
    h = hf.height_at(np.array([0.0, 10.0, 20.0, 30.0, 40.0]), np.zeros(5))
    # atol: bilinear between samples 0.39 m apart on a smoothstep of 8 m over 20 m.
    np.testing.assert_allclose(h, [0.0, 0.0, 4.0, 8.0, 8.0], atol=5e-3)
    xs = np.linspace(10.5, 29.5, 50)
    assert np.all(np.diff(hf.height_at(xs, 0 * xs)) > 0)  # monotone rise
    # The ground normal over the rise leans back toward the wind (−x): the flow is turned up.
    assert hf.normal_at(np.array([20.0]), np.array([0.0]))[0, 0] < -0.3


def test_ridge_matches_formula_and_is_uniform_in_y():
    hf = terrain.make("ridge", EXTENT, samples=(501, 5), height=3.0, half_width=6.0, x_c=15.0)
    x = np.linspace(-10, 40, 101)
    for y in (-30.0, 0.0, 17.0):
        np.testing.assert_allclose(
            hf.height_at(x, np.full_like(x, y)), 3.0 / (1 + ((x - 15.0) / 6.0) ** 2), atol=2e-3
        )


def test_hill_is_mirror_symmetric_in_y():
    hf = terrain.make("hill", EXTENT, samples=(101, 121), height=5.0, sigma=6.0, x_c=15.0)
    np.testing.assert_array_equal(hf.heights, hf.heights[:, ::-1])
    assert hf.max_height == pytest.approx(5.0, rel=1e-3)


@settings(max_examples=50, deadline=None)
@given(
    a=st.floats(-2, 2),
    b=st.floats(-2, 2),
    c=st.floats(0, 5),
    x=st.floats(-10 + 1e-9, 40 - 1e-9),
    y=st.floats(-30 + 1e-9, 30 - 1e-9),
)
def test_bilinear_reproduces_a_plane(a, b, c, x, y):
    # Within the map (its edge is where the slope ends: the ground continues level past it). A
    # point a few ulps inside the edge maps onto it in the map's own coordinates (y = 30 − 4e-15
    # gives (y + 30)/10 = 6.0 exactly), so the points stay a nanometre inside.
    xs, ys = np.linspace(-10, 40, 11), np.linspace(-30, 30, 7)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    heights = c + 200.0 + a * gx + b * gy  # + 200 keeps it >= 0
    hf = terrain.Heightfield(EXTENT, heights, hand_height=1000.0)
    assert hf.height_at(np.array([x]), np.array([y]))[0] == pytest.approx(
        c + 200.0 + a * x + b * y, abs=1e-9
    )
    n = hf.normal_at(np.array([x]), np.array([y]))[0]
    np.testing.assert_allclose(n, np.array([-a, -b, 1.0]) / np.sqrt(a * a + b * b + 1), atol=1e-9)


def test_past_the_maps_edge_the_ground_is_level_at_the_edges_height():
    xs, ys = np.linspace(-10, 40, 11), np.linspace(-30, 30, 7)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    hf = terrain.Heightfield(EXTENT, 200.0 + 0.5 * gx + 0.2 * gy, hand_height=1000.0)
    x, y = np.array([50.0, -20.0, 0.0]), np.array([0.0, 0.0, 45.0])
    edge = hf.height_at(np.clip(x, -10, 40), np.clip(y, -30, 30))
    np.testing.assert_array_equal(hf.height_at(x, y), edge)
    # The slope along the clamped axis is gone; along the other it stays.
    n = hf.normal_at(x, y)
    assert n[0, 0] == 0.0 and n[1, 0] == 0.0 and n[2, 1] == 0.0
    assert n[0, 1] < 0.0 and n[2, 0] < 0.0


def test_mesh_vertices_and_upward_faces():
    hf = terrain.make("hill", EXTENT, samples=(9, 7))
    v, f = terrain.mesh(hf)
    assert v.shape == (63, 3) and f.shape == (2 * 8 * 6, 3)
    assert f.min() == 0 and f.max() == 62
    np.testing.assert_allclose(v[:, 2], hf.height_at(v[:, 0], v[:, 1]), atol=1e-12)
    e1, e2 = v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]
    assert np.all(np.cross(e1, e2)[:, 2] > 0)  # counter-clockwise from above


def test_png_heightmap_orientation_and_scale(tmp_path):
    img = np.zeros((4, 6), np.uint8)  # rows: +Y top → bottom; columns: +X
    img[0, 5] = 255  # top-right pixel: x_max, y_max
    path = tmp_path / "map.png"
    Image.fromarray(img, mode="L").save(path)
    hf = terrain.make(str(path), EXTENT, height_scale=12.0)
    assert hf.shape == (6, 4)
    assert hf.height_at(np.array([40.0]), np.array([30.0]))[0] == pytest.approx(12.0)
    assert hf.height_at(np.array([-10.0]), np.array([-30.0]))[0] == 0.0


def test_png_16_bit(tmp_path):
    img = np.full((5, 5), 65535 // 2, np.uint16)
    img[2, 2] = 0  # keep the launch point at the middle low
    path = tmp_path / "map16.png"
    Image.fromarray(img).save(path)
    hf = terrain.load_png(path, (-10.0, 10.0, -10.0, 10.0), height_scale=1.0, hand_height=2.0)
    assert hf.heights.max() == pytest.approx(0.5, abs=1e-4)


def test_bad_png_inputs(tmp_path):
    rgb = tmp_path / "rgb.png"
    Image.fromarray(np.zeros((4, 4, 3), np.uint8), mode="RGB").save(rgb)
    with pytest.raises(ValueError, match="grayscale"):
        terrain.make(str(rgb), EXTENT)
    junk = tmp_path / "junk.png"
    junk.write_bytes(b"not a png at all")
    with pytest.raises(ValueError, match="cannot read"):
        terrain.make(str(junk), EXTENT)
    with pytest.raises(ValueError, match="cannot read"):
        terrain.make(str(tmp_path / "missing.png"), EXTENT)


def test_bad_heights_and_names():
    h = np.zeros((4, 4))
    h[1, 2] = np.nan
    with pytest.raises(ValueError, match=r"non-finite.*\[1, 2\]"):
        terrain.Heightfield(EXTENT, h)
    with pytest.raises(ValueError, match="2 x 2"):
        terrain.Heightfield(EXTENT, np.zeros((1, 4)))
    with pytest.raises(ValueError, match=">= 0"):
        terrain.Heightfield(EXTENT, -np.ones((3, 3)))
    with pytest.raises(ValueError, match="launch point"):
        terrain.Heightfield((1.0, 5.0, -1.0, 1.0), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="unknown terrain"):
        terrain.make("volcano", EXTENT)
    with pytest.raises(ValueError, match="bad parameters"):
        terrain.make("ridge", EXTENT, radius=3.0)


def test_buried_launch_point():
    with pytest.raises(ValueError, match="launch point buried"):
        terrain.make("hill", EXTENT, height=5.0, sigma=4.0, x_c=0.0)
    # The same hill is fine for a flyer standing higher (hand_height is above z = 0).
    terrain.make("hill", EXTENT, height=5.0, sigma=4.0, x_c=0.0, hand_height=6.0)


def test_heights_are_read_only():
    hf = terrain.make("flat", EXTENT)
    with pytest.raises(ValueError):
        hf.heights[0, 0] = 1.0


def _png_claiming(path, width, height, bit_depth=8, colour_type=0):
    """A PNG whose header claims width × height pixels but holds one row: decoding would fail,
    reading the header must not."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    ihdr = struct.pack(">IIBBBBB", width, height, bit_depth, colour_type, 0, 0, 0)
    idat = zlib.compress(b"\x00" * (width * max(bit_depth // 8, 1) + 1))
    path.write_bytes(
        b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", idat) + chunk(b"IEND", b"")
    )
    return path


@pytest.mark.parametrize(
    ("w", "h"), [(10_000, 10_000), (15_000, 15_000), (5000, 10), (10, 4097), (100_000, 100_000)]
)
def test_huge_png_is_refused_from_its_header(tmp_path, monkeypatch, w, h):
    from PIL import ImageFile

    def decoded(self: object) -> None:
        raise AssertionError("the pixels were decoded before the size was refused")

    monkeypatch.setattr(ImageFile.ImageFile, "load", decoded)  # refused before any pixel
    path = _png_claiming(tmp_path / "huge.png", w, h)
    with pytest.raises(ValueError, match=r"huge\.png.*limit is 4096 x 4096"):
        terrain.load_png(path, EXTENT, height_scale=10.0)


def test_png_just_over_the_limit_is_refused(tmp_path):
    path = tmp_path / "wide.png"
    Image.fromarray(np.zeros((2, 4097), np.uint8), mode="L").save(path)
    with pytest.raises(ValueError, match="4097 x 2 pixels; the limit is 4096 x 4096"):
        terrain.load_png(path, EXTENT, height_scale=10.0)


def test_png_one_row_and_truncated(tmp_path):
    row = tmp_path / "row.png"
    Image.fromarray(np.zeros((1, 5), np.uint8), mode="L").save(row)
    with pytest.raises(ValueError, match="2 x 2"):
        terrain.load_png(row, EXTENT, height_scale=10.0)
    cut = tmp_path / "cut.png"
    Image.fromarray(np.arange(64 * 64, dtype=np.uint16).reshape(64, 64)).save(cut)
    cut.write_bytes(cut.read_bytes()[:100])
    with pytest.raises(ValueError, match=r"cannot read heightmap PNG .*cut\.png"):
        terrain.load_png(cut, EXTENT, height_scale=10.0)


def test_heightfield_bounds():
    with pytest.raises(ValueError, match="heights must be <= 10000 m"):
        terrain.Heightfield(EXTENT, np.full((3, 3), 1e9), hand_height=2e9)
    with pytest.raises(ValueError, match="extent must be 4 numbers"):
        terrain.Heightfield(("a", 1, 2, 3), np.zeros((3, 3)))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="extent must lie within"):
        terrain.Heightfield((-1e300, 1e300, -1.0, 1.0), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="hand_height must be finite"):
        terrain.Heightfield(EXTENT, np.zeros((3, 3)), hand_height=float("nan"))
    with pytest.raises(ValueError, match="2-D"):
        terrain.Heightfield(EXTENT, np.zeros((3, 3, 3)))
    with pytest.raises(ValueError, match="array of numbers"):
        terrain.Heightfield(EXTENT, np.array([["a", "b"], ["c", "d"]]))
