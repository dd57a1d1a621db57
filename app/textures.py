"""Kite paintings: shipped designs, outline alpha masks, the UV mapping and checked uploads.

Texture coordinates (also in docs/conventions.md, "Texture coordinates"):

- The painting covers the bounding box of ``kite.outline`` in the kite **body frame**
  (x along the span, y up the centreline, metres; origin at the CG).
- It is seen from the front, by the flyer, for whom body +x is on the **left**. So image column
  ``u = (x_max - x) / (x_max - x_min)``: u = 0 is the left edge of the image = the body +x side.
- Image row 0 is the top: ``v = (y_max - y) / (y_max - y_min)``; v = 0 is the top row (the nose).
- A square ``size × size`` image is stretched over the bbox (a 0.9 m × 0.75 m yakko gets a 512 × 512
  image), so pixels are generally not square in metres. Pixel (row i, column j) has its centre at
  ``u = (j + 0.5) / size, v = (i + 0.5) / size``.
- glTF uses this same origin (top-left). trimesh does not: ``TextureVisuals(uv=...)`` takes
  OpenGL-style coordinates (v up from the bottom row) and its GLB exporter writes ``1 - v``, so
  pass ``np.column_stack([u, 1 - v])`` to trimesh.

Images are numpy arrays of uint8, (H, W, 3) RGB or (H, W, 4) RGBA, row 0 at the top; masks are
(H, W) uint8 with 255 inside the outline. Shipped assets live in ``assets/textures`` beside the
packages: ``designs/<name>.png`` (made by ``assets/textures/make_textures.py``) and
``masks/<kite>.png`` (the same masks :func:`outline_mask` computes, for tools that want files).
"""

from __future__ import annotations

import io
from functools import lru_cache
from pathlib import Path
from typing import Protocol

import numpy as np
from PIL import Image, ImageOps

from physics.message import Message

ASSETS = Path(__file__).resolve().parent.parent / "assets" / "textures"
DESIGNS = ASSETS / "designs"
MASKS = ASSETS / "masks"

MAX_UPLOAD_BYTES = 4 * 1024 * 1024
"""Largest accepted upload, bytes (4 MiB)."""
MAX_UPLOAD_SIDE = 2048
"""Largest accepted upload width or height, pixels."""

# Transparent parts of an uploaded painting show bare paper rather than whatever RGB the file
# happens to store under alpha 0 (often black); this is the washi cream of make_textures.py.
PAPER_RGB = (242, 232, 208)

_PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
_JPEG_MAGIC = b"\xff\xd8\xff"


class HasOutline(Protocol):
    """Anything with a render outline, e.g. ``physics.shapes.KiteParams``.

    outline: (P, 2) m polygon in the body frame (P ≥ 3, either winding).
    """

    @property
    def outline(self) -> np.ndarray: ...


class TextureError(ValueError):
    """An uploaded painting was refused; the message says why, for showing to the player (a
    physics.message.Message, said in the player's language: ``errors.painting.*``)."""


# ----------------------------------------------------------------------------- mapping


def bbox(kite: HasOutline) -> tuple[float, float, float, float]:
    """Bounding box of ``kite.outline``: (x_min, y_min, x_max, y_max), m, body frame."""
    pts = np.asarray(kite.outline, dtype=float).reshape(-1, 2)
    x0, y0 = pts.min(axis=0)
    x1, y1 = pts.max(axis=0)
    if not (x1 > x0 and y1 > y0):
        raise ValueError(f"kite outline has no area: bbox x [{x0}, {x1}] m, y [{y0}, {y1}] m")
    return float(x0), float(y0), float(x1), float(y1)


def uv(kite: HasOutline, points_xy: np.ndarray) -> np.ndarray:
    """Texture coordinates of body-frame points.

    points_xy: (N, 2) m, body frame (x, y); z, if a bowed vertex has one, does not matter.
    Returns (N, 2) float (u, v): u = 0 at the image's left column (body +x side), v = 0 at its top
    row. Points inside the outline's bbox land in [0, 1]; points outside are extrapolated linearly,
    not clipped, so a caller can see they are off the painting.
    """
    x0, y0, x1, y1 = bbox(kite)
    p = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    return np.column_stack(((x1 - p[:, 0]) / (x1 - x0), (y1 - p[:, 1]) / (y1 - y0)))


def rasterise(poly: np.ndarray, size: int, sub_rows: int = 8) -> np.ndarray:
    """Coverage of a polygon on a size × size pixel grid, (size, size) float in [0, 1].

    poly: (P, 2) vertices in pixel units (column, row); pixel (i, j) is the unit square
    [j, j + 1] × [i, i + 1]. Even-odd fill. Coverage is exact across each row of samples (the
    intervals between edge crossings are integrated over every pixel's width) and sampled at
    ``sub_rows`` heights per pixel, which is the antialiasing of horizontal edges.
    """
    p = np.asarray(poly, dtype=float).reshape(-1, 2)
    a, b = p, np.roll(p, -1, axis=0)
    ys = (np.arange(size * sub_rows) + 0.5) / sub_rows  # (Y,) sample heights, pixels
    y = ys[:, None]
    # Half-open test [min, max) so a crossing through a shared vertex counts once.
    hit = ((a[:, 1] <= y) & (y < b[:, 1])) | ((b[:, 1] <= y) & (y < a[:, 1]))
    dy = np.where(a[:, 1] == b[:, 1], 1.0, b[:, 1] - a[:, 1])
    xc = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / dy
    # A far sentinel for "no crossing": pairs of sentinels add zero coverage below.
    far = 4.0 * size + 10.0
    xs = np.sort(np.where(hit, xc, far), axis=1)  # (Y, P)
    cols = np.arange(size, dtype=float)
    cover = np.zeros((len(ys), size))
    for k in range(0, xs.shape[1] - 1, 2):
        lo, hi = xs[:, k : k + 1], xs[:, k + 1 : k + 2]
        cover += np.clip(hi - cols, 0.0, 1.0) - np.clip(lo - cols, 0.0, 1.0)
    return cover.reshape(size, sub_rows, size).mean(axis=1)


@lru_cache(maxsize=32)
def _mask_cached(outline_bytes: bytes, n_points: int, size: int) -> np.ndarray:
    # Keyed on the outline's bytes (KiteParams holds arrays, so it is not hashable itself).
    outline = np.frombuffer(outline_bytes, dtype=float).reshape(n_points, 2)
    x0, y0 = outline.min(axis=0)
    x1, y1 = outline.max(axis=0)
    px = np.column_stack(((x1 - outline[:, 0]) / (x1 - x0), (y1 - outline[:, 1]) / (y1 - y0)))
    m = np.rint(rasterise(px * size, size) * 255.0).astype(np.uint8)
    m.setflags(write=False)
    return m


def outline_mask(kite: HasOutline, size: int) -> np.ndarray:
    """Alpha mask of the kite's outline on a size × size image in the UV mapping above.

    Returns (size, size) uint8: 255 inside ``kite.outline``, 0 outside, partial coverage on the
    edge pixels (antialiased). The array is a fresh writable copy.
    """
    if not (isinstance(size, int) and 1 <= size <= 8192):
        raise ValueError(f"mask size must be an integer 1..8192 px, got {size!r}")
    outline = np.ascontiguousarray(np.asarray(kite.outline, dtype=float).reshape(-1, 2))
    if len(outline) < 3:
        raise ValueError(f"kite outline needs at least 3 points, got {len(outline)}")
    bbox(kite)  # refuses an outline with no area, with its extent in the message
    return _mask_cached(outline.tobytes(), len(outline), size).copy()


# ----------------------------------------------------------------------------- designs

#: The painting a preset wears unless its flyer picks another: kite name (``KiteParams.name``) ->
#: design name. Each of these designs is laid out for that kite's outline (make_textures.py). A
#: kite not listed wears the scene's choice (app.scene.KiteScene: kite 0 the scene's design, each
#: further kite the next shipped design). A kite changed to another type puts on the new type's
#: own painting (or the scene's choice) unless its flyer picked or uploaded one for it.
PRESET_DESIGNS = {"rokkaku": "musha_e", "edo": "kabuki", "hata": "hata", "yakko": "yakko"}


def preset_design(kite_name: str) -> str | None:
    """The design a kite of this name wears by default (:data:`PRESET_DESIGNS`), if it is
    shipped; None for a kite without one."""
    name = PRESET_DESIGNS.get(kite_name)
    return name if name is not None and name in design_names() else None


def design_names() -> list[str]:
    """Names of the shipped paintings (``assets/textures/designs/<name>.png``), sorted."""
    return sorted(p.stem for p in DESIGNS.glob("*.png"))


def load_design(name: str) -> np.ndarray:
    """A shipped painting as (H, W, 3) uint8 RGB (512 × 512 for the shipped set)."""
    names = design_names()
    if name not in names:
        raise ValueError(f"unknown design {name!r}; choices: {', '.join(names) or '(none found)'}")
    with Image.open(DESIGNS / f"{name}.png") as im:
        return np.asarray(im.convert("RGB"), dtype=np.uint8).copy()


def compose(rgb: np.ndarray, kite: HasOutline, size: int = 512) -> np.ndarray:
    """The texture for a kite: the painting stretched over the kite's bbox, alpha = its outline.

    rgb: (H, W, 3) uint8 painting, row 0 at the top (any size; it is resampled).
    Returns (size, size, 4) uint8 RGBA in the UV mapping of this module; the alpha channel equals
    :func:`outline_mask` (kite, size) exactly.
    """
    a = np.asarray(rgb)
    if a.ndim != 3 or a.shape[2] != 3 or a.shape[0] < 1 or a.shape[1] < 1:
        raise ValueError(f"painting must be an (H, W, 3) RGB array, got shape {a.shape}")
    if a.dtype != np.uint8:
        raise ValueError(f"painting must be uint8, got {a.dtype}")
    im = Image.fromarray(np.ascontiguousarray(a), "RGB")
    if im.size != (size, size):
        im = im.resize((size, size), Image.Resampling.LANCZOS)
    out = np.empty((size, size, 4), dtype=np.uint8)
    out[..., :3] = np.asarray(im)
    out[..., 3] = outline_mask(kite, size)
    return out


# ----------------------------------------------------------------------------- uploads


def _header_size(data: bytes) -> tuple[int, int] | None:
    """(width, height) px from a PNG IHDR or a JPEG SOF marker, or None if not found.

    Read before Pillow sees the file so a huge-dimension file is refused by its header alone,
    without Pillow's decompression-bomb warning or error. Pillow's own size is checked after.
    """
    if data.startswith(_PNG_MAGIC):
        if len(data) >= 24 and data[12:16] == b"IHDR":
            return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
        return None
    i = 2
    n = len(data)
    while i + 4 <= n:
        if data[i] != 0xFF:
            return None
        marker = data[i + 1]
        if marker == 0xFF:  # fill byte before a marker
            i += 1
            continue
        if marker in (0x01, *range(0xD0, 0xD8)):  # markers without a length
            i += 2
            continue
        seg = int.from_bytes(data[i + 2 : i + 4], "big")
        if marker in (*range(0xC0, 0xC4), *range(0xC5, 0xC8), *range(0xC9, 0xCC), 0xCD, 0xCE, 0xCF):
            if i + 9 > n:
                return None
            h = int.from_bytes(data[i + 5 : i + 7], "big")
            w = int.from_bytes(data[i + 7 : i + 9], "big")
            return w, h
        if marker == 0xDA or seg < 2:  # scan data before any frame header: not a JPEG we read
            return None
        i += 2 + seg
    return None


def _check_side(w: int, h: int, what: str) -> None:
    """Refuse a painting with no pixels or more than MAX_UPLOAD_SIDE px a side."""
    if w < 1 or h < 1:
        raise TextureError(
            Message(
                "painting.no_pixels", "{what} has no pixels ({w} × {h} px)", what=what, w=w, h=h
            )
        )
    if w > MAX_UPLOAD_SIDE or h > MAX_UPLOAD_SIDE:
        raise TextureError(
            Message(
                "painting.too_many_pixels",
                "{what} is too many pixels: {w} × {h} px; the limit is {most} px a side",
                what=what,
                w=w,
                h=h,
                most=MAX_UPLOAD_SIDE,
            )
        )


def _to_rgb(im: Image.Image) -> Image.Image:
    """Any Pillow mode from a PNG or JPEG → RGB; transparency is laid over bare paper."""
    if im.mode in ("I", "I;16", "I;16B", "I;16L"):
        # 16-bit grey: Pillow's convert("L") clips instead of scaling, so scale by hand.
        a = np.asarray(im, dtype=np.float64)
        im = Image.fromarray(np.clip(a / 257.0, 0, 255).astype(np.uint8), "L")
    if im.mode == "P":
        im = im.convert("RGBA" if "transparency" in im.info else "RGB")
    elif im.mode in ("L", "1") and "transparency" in im.info:
        im = im.convert("LA")
    elif im.mode == "RGB" and "transparency" in im.info:
        im = im.convert("RGBA")
    if im.mode in ("LA", "La", "RGBa", "PA"):
        im = im.convert("RGBA")
    if im.mode == "RGBA":
        paper = Image.new("RGB", im.size, PAPER_RGB)
        paper.paste(im, mask=im.getchannel("A"))
        return paper
    return im.convert("RGB")


#: What common non-image files start with, named for a player (not as Python bytes).
_KNOWN_STARTS = (
    (b"GIF8", Message("painting.kind.gif", "a GIF image")),
    (b"RIFF", Message("painting.kind.riff", "a WebP image or another RIFF file")),
    (b"BM", Message("painting.kind.bmp", "a BMP image")),
    (b"%PDF", Message("painting.kind.pdf", "a PDF document")),
    (b"PK\x03\x04", Message("painting.kind.zip", "a ZIP archive or an office document")),
    (b"<svg", Message("painting.kind.svg", "an SVG drawing")),
    (b"<?xml", Message("painting.kind.xml", "an XML or SVG file")),
    (b"\x00\x00\x00", Message("painting.kind.media", "a HEIC/MP4 or other media file")),
)


def _looks_like(data: bytes) -> str:
    """What a refused upload seems to be, in words: "it looks like a PDF document", or for text
    "it is text, beginning "this is a…"" (printable, at most 20 characters)."""
    for magic, name in _KNOWN_STARTS:
        if data.startswith(magic):
            return Message("painting.looks_like", "it looks like {kind}", kind=name)
    unknown = Message("painting.unknown_kind", "it is not a file type takoage knows")
    head = data[:64]
    try:
        text = head.decode("utf-8")
    except UnicodeDecodeError:
        return unknown
    words = " ".join(text.split())
    if words and all(c.isprintable() for c in words):
        cut = words[:20] + ("…" if len(words) > 20 else "")
        return Message("painting.text", 'it is text, beginning "{start}"', start=cut)
    return unknown


def decode_upload(data: bytes, filename: str = "") -> np.ndarray:
    """Check and decode a player's painting.

    data: the file's bytes (PNG or JPEG, recognised by their magic bytes, whatever the name says;
    at most :data:`MAX_UPLOAD_BYTES`, at most :data:`MAX_UPLOAD_SIDE` px a side).
    filename: only used in messages.
    Returns (H, W, 3) uint8 RGB, row 0 at the top, EXIF orientation applied (phone photos upright),
    transparency composited over paper cream. Raises :class:`TextureError` — and only that — with
    a message naming the problem: empty, too big, not PNG/JPEG, too many pixels, corrupt.
    """
    what = repr(filename) if filename else Message("painting.the_upload", "the upload")
    if not isinstance(data, bytes | bytearray | memoryview):
        raise TextureError(
            Message(
                "painting.not_data",
                "{what} is not file data (got {type})",
                what=what,
                type=type(data).__name__,
            )
        )
    data = bytes(data)
    n = len(data)
    if n == 0:
        raise TextureError(Message("painting.empty", "{what} is empty (0 bytes)", what=what))
    if n > MAX_UPLOAD_BYTES:
        raise TextureError(
            Message(
                "painting.too_big",
                "{what} is too big: {mb:.1f} MB ({n} bytes); the limit is {most_mb:.0f} MB "
                "({most} bytes)",
                what=what,
                mb=n / 2**20,
                n=n,
                most_mb=MAX_UPLOAD_BYTES / 2**20,
                most=MAX_UPLOAD_BYTES,
            )
        )
    if data.startswith(_PNG_MAGIC):
        fmt = "PNG"
    elif data.startswith(_JPEG_MAGIC):
        fmt = "JPEG"
    else:
        raise TextureError(
            Message(
                "painting.wrong_type",
                "{what} is the wrong type: not a PNG or JPEG image ({looks}). Paintings must be "
                "PNG or JPEG files.",
                what=what,
                looks=_looks_like(data),
            )
        )
    dims = _header_size(data)
    if dims is not None:
        _check_side(dims[0], dims[1], what)
    try:
        with Image.open(io.BytesIO(data), formats=[fmt]) as im:
            _check_side(im.size[0], im.size[1], what)
            im.load()
            im = ImageOps.exif_transpose(im) or im
            rgb = _to_rgb(im)
            out = np.asarray(rgb, dtype=np.uint8).copy()
    except TextureError:
        raise
    except Image.DecompressionBombError as e:
        raise TextureError(
            Message(
                "painting.bomb",
                "{what} is too many pixels for a painting ({error})",
                what=what,
                error=str(e),
            )
        ) from e
    except Exception as e:  # any decoder failure (truncated, bad CRC, bad Huffman table...)
        raise TextureError(
            Message(
                "painting.corrupt",
                "{what} is a corrupt or truncated {format} file ({error})",
                what=what,
                format=fmt,
                error=str(e),
            )
        ) from e
    if out.ndim != 3 or out.shape[2] != 3:
        raise TextureError(
            Message(
                "painting.shape",
                "{what} decoded to an unexpected shape {shape}",
                what=what,
                shape=out.shape,
            )
        )
    return out
