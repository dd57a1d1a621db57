"""Kite textures: UV convention, outline masks vs. the physics outline, designs, uploads.

The mask checks use their own point-in-polygon test (crossing number on the body-frame outline),
independent of the coverage rasteriser in app/textures.py.
"""

from __future__ import annotations

import importlib.util
import io
import zlib
from dataclasses import dataclass
from types import ModuleType

import numpy as np
import pytest
from PIL import Image

from app import textures as tx
from physics import shapes
from tests import presets

SHIPPED = [
    "dragon",
    "hata",
    "kabuki",
    "koi",
    "mon",
    "musha_e",
    "rising_sun",
    "seigaiha",
    "washi",
    "yakko",
]
# Figures a kite painter would draw mirrored about the centreline (not the crest: a mitsudomoe
# is symmetric under rotation only; not washi: its fibres are random; not the kabuki face: its
# glare crosses its eyes).
MIRRORED = ["dragon", "hata", "koi", "musha_e", "rising_sun", "seigaiha", "yakko"]
# The presets that wear a painting of their own, laid out for their outline.
OWN_PAINTING = {"rokkaku": "musha_e", "edo": "kabuki", "hata": "hata", "yakko": "yakko"}


@dataclass(frozen=True)
class Outline:
    """A bare outline, (P, 2) m body frame: what app.textures needs of a kite."""

    outline: np.ndarray


@pytest.fixture(scope="module")
def script() -> ModuleType:
    spec = importlib.util.spec_from_file_location("make_textures", tx.ASSETS / "make_textures.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def inside_polygon(x: np.ndarray, y: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Even-odd crossing-number test of points (x, y) against poly (P, 2)."""
    inside = np.zeros(x.shape, dtype=bool)
    for (xi, yi), (xj, yj) in zip(poly, np.roll(poly, 1, axis=0), strict=True):
        if yi == yj:
            continue
        crosses = (yi > y) != (yj > y)
        xc = xi + (y - yi) * (xj - xi) / (yj - yi)
        inside ^= crosses & (x < xc)
    return inside


def distance_to_edges(x: np.ndarray, y: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Distance from points to the polygon's boundary, in the points' units."""
    d = np.full(x.shape, np.inf)
    for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        ab = b - a
        L2 = float(ab @ ab)
        t = (
            np.zeros_like(x)
            if L2 == 0
            else np.clip(((x - a[0]) * ab[0] + (y - a[1]) * ab[1]) / L2, 0, 1)
        )
        d = np.minimum(d, np.hypot(x - a[0] - t * ab[0], y - a[1] - t * ab[1]))
    return d


def pixel_centres(kite: Outline | shapes.KiteParams, size: int) -> tuple[np.ndarray, ...]:
    """Body-frame (x, y) of every pixel centre, m, and the outline in pixel units (column, row).

    Written out from the documented convention (u = 0 on the body +x side, row 0 at the top)
    rather than through tx.uv, so a mirrored mapping would fail here.
    """
    pts = np.asarray(kite.outline, dtype=float)
    x0, y0 = pts.min(axis=0)
    x1, y1 = pts.max(axis=0)
    c = (np.arange(size) + 0.5) / size
    u, v = np.meshgrid(c, c)
    poly_px = np.column_stack(((x1 - pts[:, 0]) / (x1 - x0), (y1 - pts[:, 1]) / (y1 - y0))) * size
    return x1 - u * (x1 - x0), y1 - v * (y1 - y0), u * size, v * size, poly_px


# ----------------------------------------------------------------------------- mapping


def test_uv_corners_follow_the_flyers_view() -> None:
    kite = shapes.load("yakko")
    x0, y0, x1, y1 = tx.bbox(kite)
    got = tx.uv(kite, np.array([[x1, y1], [x0, y1], [x0, y0], [x1, y0], [(x0 + x1) / 2, y0]]))
    # Body +x (the flyer's left) is the image's left column; the nose is the top row.
    np.testing.assert_allclose(got, [[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 1]], atol=1e-12)
    assert tx.uv(kite, kite.outline).min() >= 0 and tx.uv(kite, kite.outline).max() <= 1


def test_mask_is_not_mirrored() -> None:
    # A right triangle filling the body +x, top corner of its bbox: the image's top-left.
    tri = Outline(np.array([[1.0, 1.0], [0.0, 1.0], [1.0, 0.0]]))
    m = tx.outline_mask(tri, 64)
    assert m[2, 2] == 255 and m[1, 50] == 255 and m[50, 1] == 255
    assert m[61, 61] == 0 and m[40, 40] == 0


@pytest.mark.parametrize("name", shapes.preset_names())
def test_mask_matches_outline_polygon(name: str) -> None:
    kite = presets.load(name)
    size = 256
    m = tx.outline_mask(kite, size)
    assert m.shape == (size, size) and m.dtype == np.uint8
    x, y, px, py, poly_px = pixel_centres(kite, size)
    inside = inside_polygon(x, y, np.asarray(kite.outline))
    away = distance_to_edges(px, py, poly_px) > 1.0  # pixels not touched by an edge
    assert away.mean() > 0.9
    assert np.all(m[inside & away] == 255)
    assert np.all(m[~inside & away] == 0)
    # Covered fraction = polygon area / bbox area (shoelace on the physics outline).
    pts = np.asarray(kite.outline)
    area = 0.5 * abs(
        float(np.sum(pts[:, 0] * np.roll(pts[:, 1], -1) - np.roll(pts[:, 0], -1) * pts[:, 1]))
    )
    x0, y0, x1, y1 = tx.bbox(kite)
    assert m.mean() / 255 == pytest.approx(area / ((x1 - x0) * (y1 - y0)), abs=0.01)


@pytest.mark.parametrize("name", ["yakko", "rectangular"])
def test_mask_covers_the_union_of_rectangles(name: str) -> None:
    kite = shapes.load(name)
    size = 256
    m = tx.outline_mask(kite, size)
    x, y, *_ = pixel_centres(kite, size)
    x0, y0, x1, y1 = tx.bbox(kite)
    pad_x, pad_y = 1.0 * (x1 - x0) / size, 1.0 * (y1 - y0) / size  # one pixel, m
    in_any = np.zeros(x.shape, dtype=bool)
    near = np.zeros(x.shape, dtype=bool)
    for rx0, ry0, rx1, ry1 in kite.rectangles:
        in_any |= (x > rx0 + pad_x) & (x < rx1 - pad_x) & (y > ry0 + pad_y) & (y < ry1 - pad_y)
        near |= (x > rx0 - pad_x) & (x < rx1 + pad_x) & (y > ry0 - pad_y) & (y < ry1 + pad_y)
    assert in_any.mean() > 0.5
    assert np.all(m[in_any] == 255)
    assert np.all(m[~near] == 0)  # and the outline adds nothing beyond the sail


@pytest.mark.parametrize("name", shapes.preset_names())
def test_shipped_mask_is_the_computed_mask(name: str) -> None:
    with Image.open(tx.MASKS / f"{name}.png") as im:
        assert im.mode == "L" and im.size == (512, 512)
        shipped = np.asarray(im)
    np.testing.assert_array_equal(shipped, tx.outline_mask(presets.load(name), 512))


@pytest.mark.parametrize(("kite_name", "design"), sorted(OWN_PAINTING.items()))
def test_a_preset_with_its_own_painting_wears_it_cut_to_its_outline(
    kite_name: str, design: str
) -> None:
    assert tx.PRESET_DESIGNS == OWN_PAINTING
    assert tx.preset_design(kite_name) == design and (tx.DESIGNS / f"{design}.png").exists()
    kite = presets.load(kite_name)
    rgba = tx.compose(tx.load_design(design), kite, 512)
    np.testing.assert_array_equal(rgba[..., 3], tx.outline_mask(kite, 512))
    # The painting is laid out for the outline: inside it the paint differs from bare washi
    # almost everywhere (no unpainted corner shows on the kite).
    inside = rgba[..., 3] == 255
    bare = np.abs(rgba[..., :3].astype(int) - tx.PAPER_RGB).max(axis=-1) < 12
    assert inside.mean() > 0.4 and (bare & inside).mean() < 0.02
    assert tx.preset_design("rectangular") is None and tx.preset_design("nope") is None


def test_the_new_masks_are_their_outlines() -> None:
    # Covered fractions of the bbox: the hexagon 0.9216 / (0.96 x 1.2), the diamond one half,
    # the Edo-dako's rectangle all of it.
    for name, fraction in (("rokkaku", 0.8), ("hata", 0.5), ("edo", 1.0)):
        m = tx.outline_mask(presets.load(name), 512)
        assert m.mean() / 255 == pytest.approx(fraction, abs=2e-3), name


def test_compose_alpha_is_the_mask_and_colours_are_kept() -> None:
    kite = shapes.load("diamond")
    rgba = tx.compose(tx.load_design("koi"), kite, 128)
    assert rgba.shape == (128, 128, 4) and rgba.dtype == np.uint8
    np.testing.assert_array_equal(rgba[..., 3], tx.outline_mask(kite, 128))
    # Left half red, right half blue stays so (no flip in compose: the flip is in the UVs).
    two = np.zeros((40, 40, 3), np.uint8)
    two[:, :20] = (200, 0, 0)
    two[:, 20:] = (0, 0, 200)
    out = tx.compose(two, kite, 64)
    assert out[32, 5, 0] > 190 and out[32, 58, 2] > 190
    with pytest.raises(ValueError, match="RGB"):
        tx.compose(np.zeros((8, 8), np.uint8), kite)


# ----------------------------------------------------------------------------- designs


def test_design_names_and_unknown_design() -> None:
    assert tx.design_names() == SHIPPED
    with pytest.raises(ValueError, match=r"unknown design 'nope'.*koi"):
        tx.load_design("nope")


def test_painting_is_deterministic(script: ModuleType) -> None:
    a = script.paint("koi", 48)
    b = script.paint("koi", 48)
    assert a.shape == (48, 48, 3) and a.dtype == np.uint8
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, script.paint("dragon", 48))
    assert sorted(script.DESIGNS) == SHIPPED


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_design(name: str) -> None:
    path = tx.DESIGNS / f"{name}.png"
    assert path.stat().st_size < 250 * 1024
    with Image.open(path) as im:
        assert im.mode == "RGB" and im.size == (512, 512)
        hsv = np.asarray(im.convert("HSV")).astype(int)
    a = tx.load_design(name).astype(float)
    assert a.shape == (512, 512, 3)
    if name == "washi":
        # Plain paper: only the fibres and pulp vary, around cream.
        assert 3 < a.std() < 30
        assert np.allclose(a.reshape(-1, 3).mean(axis=0), tx.PAPER_RGB, atol=15)
        return
    assert a.std() > 40
    saturated = (hsv[..., 1] > 80) & (hsv[..., 2] > 60)
    hues = np.bincount(hsv[..., 0][saturated] * 12 // 256, minlength=12) / saturated.size
    assert (hues > 0.01).sum() >= 2, f"{name}: hue histogram {np.round(hues, 3)}"
    colours = np.unique((a // 64).astype(int).reshape(-1, 3), axis=0, return_counts=True)[1]
    assert (colours > 0.01 * saturated.size).sum() >= 4


@pytest.mark.parametrize("name", MIRRORED)
def test_symmetric_designs_are_mirrored(name: str) -> None:
    a = tx.load_design(name).astype(float)
    # Only the paper's random fibres (and a highlight or two) differ between the halves.
    assert np.abs(a - a[:, ::-1]).mean() < 3.0


# ----------------------------------------------------------------------------- uploads


def encode(a: np.ndarray | Image.Image, fmt: str, **kw: object) -> bytes:
    im = a if isinstance(a, Image.Image) else Image.fromarray(a)
    b = io.BytesIO()
    im.save(b, format=fmt, **kw)
    return b.getvalue()


def gradient(h: int = 24, w: int = 32) -> np.ndarray:
    yy, xx = np.mgrid[0:h, 0:w]
    return np.stack(
        [xx * 255 // max(1, w - 1), yy * 255 // max(1, h - 1), 128 + 0 * xx], -1
    ).astype(np.uint8)


def test_upload_png_and_jpeg_roundtrip() -> None:
    g = gradient()
    np.testing.assert_array_equal(tx.decode_upload(encode(g, "PNG"), "a.png"), g)
    j = tx.decode_upload(encode(g, "JPEG", quality=95), "a.jpg")
    assert j.shape == g.shape and j.dtype == np.uint8
    assert np.abs(j.astype(int) - g).mean() < 4
    # The name does not decide the type, the bytes do.
    assert tx.decode_upload(encode(g, "JPEG"), "painting.png").shape == g.shape


def test_upload_modes_become_rgb() -> None:
    g = gradient()
    grey = Image.fromarray(g[..., 0])
    out = tx.decode_upload(encode(grey, "PNG"))
    assert out.shape == (*g.shape[:2], 3) and np.array_equal(out[..., 0], g[..., 0])
    pal = Image.fromarray(g).convert("P", palette=Image.Palette.ADAPTIVE, colors=16)
    assert tx.decode_upload(encode(pal, "PNG")).shape == g.shape
    rgba = np.dstack([g, np.full(g.shape[:2], 255, np.uint8)])
    rgba[:, :8, 3] = 0  # transparent strip: shows bare paper
    out = tx.decode_upload(encode(rgba, "PNG"))
    assert np.all(out[:, :8] == tx.PAPER_RGB) and np.array_equal(out[:, 8:], g[:, 8:])
    la = Image.fromarray(np.dstack([g[..., 0], np.full(g.shape[:2], 255, np.uint8)]), "LA")
    assert tx.decode_upload(encode(la, "PNG")).shape == g.shape
    deep = Image.fromarray(g[..., 0].astype(np.uint16) * 257)
    assert deep.mode == "I;16"
    out = tx.decode_upload(encode(deep, "PNG"))
    assert np.abs(out[..., 0].astype(int) - g[..., 0]).max() <= 1


def test_upload_too_big() -> None:
    data = encode(gradient(), "PNG")
    data += b"\0" * (tx.MAX_UPLOAD_BYTES + 1 - len(data))
    with pytest.raises(tx.TextureError, match=r"too big: 4\.0 MB \(4194305 bytes\).*4 MB"):
        tx.decode_upload(data, "big.png")


@pytest.mark.parametrize("fmt", ["PNG", "JPEG"])
def test_upload_too_many_pixels(fmt: str) -> None:
    wide = Image.new("L", (tx.MAX_UPLOAD_SIDE + 1, 2), 128)
    with pytest.raises(tx.TextureError, match=r"too many pixels: 2049 × 2 px.*2048 px a side"):
        tx.decode_upload(encode(wide, fmt))
    assert tx.decode_upload(encode(Image.new("L", (2048, 1), 9), fmt)).shape == (1, 2048, 3)


def _png_claiming(w: int, h: int) -> bytes:
    """A small PNG whose header claims w × h pixels (a decompression bomb's header)."""
    data = bytearray(encode(gradient(4, 4), "PNG"))
    data[16:20] = w.to_bytes(4, "big")
    data[20:24] = h.to_bytes(4, "big")
    data[29:33] = zlib.crc32(bytes(data[12:29])).to_bytes(4, "big")
    return bytes(data)


def test_upload_bomb_headers_never_escape(monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(tx.TextureError, match="too many pixels: 100000 × 100000"):
        tx.decode_upload(_png_claiming(100_000, 100_000))
    jpeg = bytearray(encode(gradient(4, 4), "JPEG"))
    sof = jpeg.index(b"\xff\xc0")
    jpeg[sof + 5 : sof + 9] = (60000).to_bytes(2, "big") + (60000).to_bytes(2, "big")
    with pytest.raises(tx.TextureError, match="too many pixels: 60000 × 60000"):
        tx.decode_upload(bytes(jpeg))
    # Without the header pre-check, Pillow's own bomb guard fires; it still comes out as ours.
    monkeypatch.setattr(tx, "_header_size", lambda data: None)
    with pytest.raises(tx.TextureError, match="too many pixels"):
        tx.decode_upload(_png_claiming(100_000, 100_000))


def test_upload_wrong_type_empty_and_corrupt() -> None:
    with pytest.raises(
        tx.TextureError, match=r"'notes.png' is the wrong type: not a PNG or JPEG.*text"
    ):
        tx.decode_upload(b"just some notes, renamed\n" * 10, "notes.png")
    with pytest.raises(tx.TextureError, match="wrong type"):
        tx.decode_upload(encode(gradient(), "GIF"), "a.png")
    with pytest.raises(tx.TextureError, match="empty"):
        tx.decode_upload(b"", "a.png")
    with pytest.raises(tx.TextureError, match="not file data"):
        tx.decode_upload("a.png")  # type: ignore[arg-type]
    noisy = np.random.default_rng(0).integers(0, 255, (64, 64, 3), dtype=np.uint8)
    png = encode(noisy, "PNG")
    with pytest.raises(tx.TextureError, match="corrupt or truncated PNG"):
        tx.decode_upload(png[: len(png) // 2], "cut.png")
    jpg = encode(noisy, "JPEG")
    with pytest.raises(tx.TextureError, match="corrupt or truncated JPEG"):
        tx.decode_upload(jpg[:200], "cut.jpg")


def test_upload_mangled_files_only_raise_texture_error() -> None:
    rng = np.random.default_rng(1)
    good = [encode(gradient(16, 16), "PNG"), encode(gradient(16, 16), "JPEG")]
    for i in range(120):
        data = bytearray(good[i % 2])
        if i % 3 == 0:
            data = data[: int(rng.integers(1, len(data)))]
        else:
            for _ in range(int(rng.integers(1, 8))):
                data[int(rng.integers(0, len(data)))] = int(rng.integers(0, 256))
        try:
            out = tx.decode_upload(bytes(data))
        except tx.TextureError:
            continue
        assert out.ndim == 3 and out.shape[2] == 3 and out.dtype == np.uint8


@pytest.mark.parametrize(
    "junk",
    [b"this is not an image", b"%PDF-1.7\n", b"GIF89a\x01", b"\xff\x00\x13\x99", b"\xe9t\xe9"],
)
def test_a_refused_upload_is_described_in_words_not_python_bytes(junk: bytes) -> None:
    with pytest.raises(tx.TextureError) as e:
        tx.decode_upload(junk, "notes.png")
    msg = str(e.value)
    assert "b'" not in msg and 'b"' not in msg and "\\x" not in msg, msg
    assert "'notes.png'" in msg and "PNG or JPEG" in msg
