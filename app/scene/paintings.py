"""The kites' paintings: the shipped designs (``app.textures``, or a built-in rising sun when
none are installed), the design a preset wears, and a painting composed over a kite's outline.
"""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw

from app.scene.sail import outline_bbox
from physics import shapes

TEXTURE_SIZE = 512
"""Texture side, pixels (the shipped designs are 512 × 512)."""

_PAPER = (242, 232, 208)


def _fallback_mask(kite: shapes.KiteParams, size: int) -> np.ndarray:
    x0, y0, x1, y1 = outline_bbox(kite)
    p = np.asarray(kite.outline, dtype=float)
    px = [((x1 - x) / (x1 - x0) * size, (y1 - y) / (y1 - y0) * size) for x, y in p]
    im = Image.new("L", (size, size), 0)
    ImageDraw.Draw(im).polygon(px, fill=255)
    return np.asarray(im, dtype=np.uint8)


def _hinomaru(size: int) -> np.ndarray:
    """A plain rising sun on washi, for when no painted designs are installed."""
    yy, xx = np.mgrid[0:size, 0:size]
    r = np.hypot(xx - size / 2, yy - size / 2)
    img = np.empty((size, size, 3), dtype=np.uint8)
    img[:] = _PAPER
    img[r < size * 0.3] = (200, 30, 40)
    return img


def design_names() -> list[str]:
    """Shipped paintings (``app.textures``), or the built-in ``hinomaru`` if there are none."""
    try:
        from app import textures

        names = textures.design_names()
    except Exception:
        names = []
    return names or ["hinomaru"]


def load_painting(name: str) -> np.ndarray:
    """(H, W, 3) uint8 RGB of a design name (see :func:`design_names`)."""
    if name == "hinomaru" and "hinomaru" not in _shipped():
        return _hinomaru(TEXTURE_SIZE)
    from app import textures

    return textures.load_design(name)


def preset_painting(kite: shapes.KiteParams) -> str | None:
    """The design a preset wears by default (``app.textures.PRESET_DESIGNS``), or None."""
    try:
        from app import textures

        return textures.preset_design(kite.name)
    except Exception:
        return None


def _shipped() -> list[str]:
    try:
        from app import textures

        return textures.design_names()
    except Exception:
        return []


def compose(rgb: np.ndarray, kite: shapes.KiteParams, size: int = TEXTURE_SIZE) -> np.ndarray:
    """RGBA (size, size, 4) uint8: the painting over the kite's bbox, alpha = its outline
    (``app.textures.compose`` when installed)."""
    try:
        from app import textures
    except Exception:
        im = Image.fromarray(np.ascontiguousarray(rgb, dtype=np.uint8), "RGB")
        im = im.resize((size, size), Image.Resampling.LANCZOS)
        out = np.empty((size, size, 4), dtype=np.uint8)
        out[..., :3] = np.asarray(im)
        out[..., 3] = _fallback_mask(kite, size)
        return out
    return textures.compose(rgb, kite, size)
