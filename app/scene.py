"""The one adapter from physics state to viser scene nodes.

The kite is the paper's rendering model: a 12 × 12 grid of quads (13 × 13 vertices) over the
bounding box of the kite's outline, body frame, painted with a texture whose alpha is the outline
(so a diamond or a yakko is cut out of the same grid). The sail bends as a cylinder with its
longest bowing spar's bow, the tips swept back (physics.sail.shape, the surface the step's panels
fly on).

Design (measured limits of viser 1.1.1 in docs/rendering.md): a textured GLB is expensive to
re-send, a node's pose is cheap. The bowed sail (physics.sail) puts the cloth point x at
x_c + (x − x_c)·λ and z = d·z₁(x), z₁ = (3u² − u³)/2 with u = |x − x_c|/(l/2), λ = l′/l its
chord ratio and d its depth. So it is a *fixed* unit shape z₁(x) stretched by a per-axis scale
(λ, 1, d) (exactly, for a spar centred on the body axis). The GLB holds the unit shape once;
every frame streams the kite frame's pose and the sail node's scale (a few hundred bytes), and
the painting is re-sent only when the player picks another one. The bow is therefore
continuous, not quantised.

Scene tree (names; kite slot id 0 keeps the plain names, a further kite n adds ``_n``):
  /ground             a flat field to the horizon, joined by a skirt to /terrain, the terrain
                      mesh (none on flat ground)          /grid   5 m grid on flat ground
  /kite[_n]           frame: pose = CG position, body→world quaternion, streamed every frame
  /kite[_n]/sail      textured GLB of the unit bow (each kite its own painting), scale
                      (ratio, 1, max(d0, ε)) streamed (the spars are painted into its texture)
  /kite[_n]/bridle    the bridle's two legs, tow point to the centreline (drawn only)
  /kite[_n]/strips_*  pitch and roll strips (overlay; given the sail's scale while shown)
  /string[_n]         line segments from that kite's string nodes (physics.sim.chains)
  /tails[_n]          paper streamers: one double-sided ribbon mesh of the tails' real width
                      along the tail nodes, its vertices streamed
  /hand[_n]           the kite's hand marker (draggable; the server refuses a non-owner's drag),
                      /hand[_n]/halo a larger translucent grab target (touch), /hand[_n]/label
                      "kite i · browser c"
  /overlay/forces[_n] lift, drag, weight and line-pull arrows at the CG, named at their tips
                      (overlay; :data:`FORCE_LEGEND`, :func:`force_scale_text`)
  /overlay/wind       wind arrows on the vertical slice through the launch point (overlay)
  /mine/...           the same overlays in one browser's own scene (``set_overlays(client_id=)``)
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import trimesh
from PIL import Image, ImageDraw

from app.i18n import Words
from app.world import KiteView, Snapshot
from physics import kite as kite_mod
from physics import shapes
from physics.sail import shape as sail_shape

GRID = 12
"""Quads per side of the sail grid (13 × 13 vertices)."""
TEXTURE_SIZE = 512
"""Texture side, pixels (the shipped designs are 512 × 512)."""
MIN_BOW_SCALE = 1e-4
"""m: the sail node's z scale never goes to zero (a singular scale would break its normals)."""
STRING_RENDER_SEGMENTS = 32
"""Rendered segments of the string (the physics has 100; 32 show the sag at a third the bytes)."""
FORCE_REFERENCE_N = 10.0
"""N drawn by a force arrow as long as the kite's diagonal (a visual-only scale: the cameras
frame the kite by its size, so the arrows read the same for every kite)."""
HORIZON_M = 5000.0
"""m: half-size of the flat field around the terrain (fogged long before its edge)."""
SKIRT_Z = -1.0
"""m: the terrain's edge skirt reaches down to this height, below the field at z = 0."""
CAMERA_FAR_M = 2.0 * HORIZON_M
"""m: far clipping distance asked of the browsers' cameras (viser's 1000 m would show sky under
the field seen from a high kite)."""
HALO_RADIUS = 0.7
"""m: radius of the hand marker's translucent grab halo (a finger-sized target on a tablet)."""
TAIL_COLOUR = (200, 40, 50)
"""Streamer colour when a painting has no clear accent colour (washi red)."""

_PAPER = (242, 232, 208)


# ----------------------------------------------------------------------------- the sail grid


#: Where the drawn bridle's two legs meet the sail: these fractions of its height up the centreline.
BRIDLE_LEGS = (0.2, 0.8)


def bridle_segments(kite: shapes.KiteParams) -> np.ndarray:
    """(2, 2, 3) m, body frame: the bridle's two legs, from the tow point to the sail's
    centreline at BRIDLE_LEGS of its outline's height (z = 0: the centreline does not move when
    the spars bow). Drawn only: the step holds the tow point as a point of the kite."""
    _, y0, _, y1 = outline_bbox(kite)
    b = np.asarray(kite.bridle, dtype=float)
    ends = [np.array([b[0], y0 + f * (y1 - y0), 0.0]) for f in BRIDLE_LEGS]
    return np.array([[b, e] for e in ends])


def outline_bbox(kite: shapes.KiteParams) -> tuple[float, float, float, float]:
    """(x_min, y_min, x_max, y_max) m of the kite's outline, body frame."""
    p = np.asarray(kite.outline, dtype=float).reshape(-1, 2)
    return float(p[:, 0].min()), float(p[:, 1].min()), float(p[:, 0].max()), float(p[:, 1].max())


def sail_grid(kite: shapes.KiteParams, n: int = GRID) -> np.ndarray:
    """Body-frame (x, y) m of the flat sail's vertices, (n+1, n+1, 2); [i, j] is row i from the
    top (nose) edge, column j from the body +x side (the flyer's left), as the texture's pixels."""
    x0, y0, x1, y1 = outline_bbox(kite)
    xs = np.linspace(x1, x0, n + 1)  # column 0 at +x: u = 0 (app.textures mapping)
    ys = np.linspace(y1, y0, n + 1)  # row 0 at the top: v = 0
    gx, gy = np.meshgrid(xs, ys, indexing="xy")
    return np.stack([gx, gy], axis=-1)


def _main_spar(kite: shapes.KiteParams) -> shapes.Spar | None:
    """The bowing spar the rendered sail follows (the longest; None for a flat kite)."""
    bowing = [s for s in kite.spars if s.bows]
    return max(bowing, key=lambda s: s.length) if bowing else None


def unit_bow(kite: shapes.KiteParams, x: np.ndarray) -> np.ndarray:
    """The bow's shape z₁(x) (0 at the centre, 1 at the tips: the tips swept back, +z), x m body
    frame, across the kite's longest bowing spar (physics.sail.shape.unit_bow); 0 for a flat
    kite."""
    spar = _main_spar(kite)
    x = np.asarray(x, dtype=float)
    if spar is None:
        return np.zeros_like(x)
    xc = 0.5 * (spar.p0[0] + spar.p1[0])
    return sail_shape.unit_bow((x - xc) / (0.5 * spar.length))


def bow_scale(kite: shapes.KiteParams, tension: float) -> tuple[float, float]:
    """(x scale = l′/l, z scale = the bow's depth m) of the sail node under line tension
    ``tension`` N: the physics' read-outs area_ratio and bow (physics.sail.shape)."""
    if not math.isfinite(tension):
        return 1.0, 0.0
    depth, chord = sail_shape.depth_and_chord(kite, max(float(tension), 0.0))
    return float(chord), float(depth)


def render_vertices(kite: shapes.KiteParams, tension: float, n: int = GRID) -> np.ndarray:
    """Where the rendered sail's vertices are, body frame, (n+1, n+1, 3) m: the unit shape under
    the node scale of :func:`bow_scale` (what the browser draws)."""
    xy = sail_grid(kite, n)
    sx, sz = bow_scale(kite, tension)
    z = unit_bow(kite, xy[..., 0]) * max(sz, 0.0)
    return np.stack([xy[..., 0] * sx, xy[..., 1], z], axis=-1)


# ----------------------------------------------------------------------------- paintings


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


# ----------------------------------------------------------------------------- the GLB


def sail_mesh(kite: shapes.KiteParams, rgba: np.ndarray, n: int = GRID) -> trimesh.Trimesh:
    """The unit-bow sail: (n+1)² vertices (x, y, z₁(x)) body frame, 2n² triangles, UVs over the
    bbox, a double-sided material with the RGBA texture and alpha-masked outline."""
    xy = sail_grid(kite, n)
    verts = np.concatenate([xy, unit_bow(kite, xy[..., 0])[..., None]], axis=-1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    a = (i * (n + 1) + j).ravel()
    b, c, d = a + 1, a + n + 2, a + n + 1
    # Column j runs toward −x and row i toward −y, so (a, b, c) winds with its normal along +z.
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    uvs = np.stack(
        [np.tile(np.linspace(0, 1, n + 1), n + 1), np.repeat(np.linspace(0, 1, n + 1), n + 1)], 1
    )
    uv_gl = np.column_stack([uvs[:, 0], 1.0 - uvs[:, 1]])  # trimesh flips v on glTF export
    material = trimesh.visual.material.PBRMaterial(
        baseColorTexture=Image.fromarray(np.ascontiguousarray(rgba), "RGBA"),
        metallicFactor=0.0,
        roughnessFactor=0.9,
        doubleSided=True,
        alphaMode="MASK",
        alphaCutoff=0.5,
    )
    visual = trimesh.visual.TextureVisuals(uv=uv_gl, material=material)
    return trimesh.Trimesh(vertices=verts, faces=faces, visual=visual, process=False)


def sail_glb(kite: shapes.KiteParams, rgba: np.ndarray) -> bytes:
    """Binary glTF of :func:`sail_mesh`."""
    data = trimesh.Scene(sail_mesh(kite, rgba)).export(file_type="glb")
    assert isinstance(data, bytes)
    return data


def glb_texture_alpha(glb: bytes) -> np.ndarray:
    """The alpha channel (H, W) uint8 of the texture inside a GLB made by :func:`sail_glb`."""
    scene = trimesh.load(io.BytesIO(glb), file_type="glb")
    geom: Any = next(iter(scene.geometry.values())) if hasattr(scene, "geometry") else scene
    img = geom.visual.material.baseColorTexture
    return np.asarray(img.convert("RGBA"))[..., 3]


def paint_spars(rgba: np.ndarray, kite: shapes.KiteParams) -> np.ndarray:
    """The painting with the bamboo spars drawn on it (so they bow with the sail exactly: a child
    node would not share the sail node's per-axis scale). rgba (S, S, 4) uint8 → a copy."""
    size = rgba.shape[0]
    x0, y0, x1, y1 = outline_bbox(kite)
    im = Image.fromarray(np.ascontiguousarray(rgba), "RGBA")
    draw = ImageDraw.Draw(im)

    def px(p: tuple[float, float]) -> tuple[float, float]:
        return ((x1 - p[0]) / (x1 - x0) * size, (y1 - p[1]) / (y1 - y0) * size)

    for sp in kite.spars:
        w = max(2, round(sp.width / (x1 - x0) * size))
        draw.line([px(sp.p0), px(sp.p1)], fill=(128, 88, 44, 255), width=w)
    out = np.asarray(im).copy()
    out[..., 3] = rgba[..., 3]  # the outline alone decides what is sail
    return out


def strip_outlines(kite: shapes.KiteParams) -> tuple[np.ndarray, np.ndarray]:
    """Rectangles of the pitch and roll strips as line segments, ((4P, 2, 3), (4R, 2, 3)) m."""

    def rects(s: np.ndarray, dz: float) -> np.ndarray:
        out = []
        for x0, y0, x1, y1 in s:
            c = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
            for k in range(4):
                a, b = c[k], c[(k + 1) % 4]
                out.append(
                    [
                        [a[0], a[1], unit_bow(kite, np.array(a[0])) + dz],
                        [b[0], b[1], unit_bow(kite, np.array(b[0])) + dz],
                    ]
                )
        return np.array(out, dtype=np.float32).reshape(-1, 2, 3)

    return rects(kite.pitch_strips, -0.002), rects(kite.roll_strips, -0.004)


# ----------------------------------------------------------------------------- chains


def segments(nodes: np.ndarray, max_segments: int | None = None) -> np.ndarray:
    """Line segments (N, 2, 3) float32 m along the chain ``nodes`` (n, 3) m, resampled to at most
    ``max_segments`` segments (by picking nodes, so the ends stay exact)."""
    cnt = len(nodes)
    if cnt < 2:
        return np.zeros((0, 2, 3), np.float32)
    if max_segments is not None and cnt - 1 > max_segments:
        idx = np.unique(np.rint(np.linspace(0, cnt - 1, max_segments + 1)).astype(int))
        nodes = nodes[idx]
    return np.stack([nodes[:-1], nodes[1:]], axis=1).astype(np.float32)


def string_segments(view: Any, max_segments: int | None = None) -> np.ndarray:
    """Line segments (N, 2, 3) float32 m of a kite's string (a KiteView): its pieces, each
    resampled as in :func:`segments`, so a cut line shows its gap."""
    pieces = getattr(view, "string_pieces", ()) or (view.string,)
    out = [segments(p, max_segments) for p in pieces]
    out = [o for o in out if len(o)]
    return np.concatenate(out) if out else np.zeros((1, 2, 3), np.float32)


def chain_segments(snap: Snapshot, kind: int, max_segments: int | None = None) -> np.ndarray:
    """Line segments (N, 2, 3) float32 m of every chain of ``kind`` (physics.tether.KIND_*) of
    every kite in ``snap``, each resampled as in :func:`segments`."""
    out = [
        segments(snap.node_pos[c.start : c.start + c.count], max_segments)
        for c in snap.chains
        if c.kind == kind
    ]
    out = [o for o in out if len(o)]
    return np.concatenate(out) if out else np.zeros((1, 2, 3), np.float32)


def ribbon_sides(nodes: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """(n, 3) unit width directions of a paper streamer along ``nodes`` (n, 3) m: perpendicular
    to the tail and horizontal (tangent × +Z), so the ribbon twists as the tail swings; where the
    tail hangs straight down the previous direction carries on, and the sign never flips along
    the tail. ref (3,): the direction the first one leans toward (the kite's span)."""
    n = len(nodes)
    t = np.empty_like(nodes, dtype=float)
    t[1:-1] = nodes[2:] - nodes[:-2]
    t[0] = nodes[1] - nodes[0]
    t[-1] = nodes[-1] - nodes[-2]
    t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-12)
    side = np.cross(t, [0.0, 0.0, 1.0])
    norm = np.linalg.norm(side, axis=1)
    out = np.empty_like(side)
    prev = np.asarray(ref, dtype=float)
    for j in range(n):
        s = side[j] / norm[j] if norm[j] > 0.2 else prev - (prev @ t[j]) * t[j]
        s /= max(float(np.linalg.norm(s)), 1e-12)
        if s @ prev < 0:
            s = -s
        out[j] = s
        prev = s
    return out


def tail_ribbons(view: KiteView) -> tuple[np.ndarray, np.ndarray]:
    """The kite's tails as paper ribbons of their real width (``shapes.Tail.width``): vertices
    (2·N, 3) float32 m (the two edges at every tail node) and faces (2·(N − tails), 3) uint32;
    one degenerate triangle when there are no tails."""
    span = kite_mod.quat_to_matrix(np.asarray(view.quat, dtype=float))[:, 0]
    verts, faces = [], []
    base = 0
    for i, nodes in enumerate(view.tails):
        nodes = np.asarray(nodes, dtype=float)
        if len(nodes) < 2:
            continue
        w = view.kite.tails[i].width if i < len(view.kite.tails) else 0.04
        side = ribbon_sides(nodes, span)
        edges = np.stack([nodes - 0.5 * w * side, nodes + 0.5 * w * side], axis=1).reshape(-1, 3)
        verts.append(edges)
        j = np.arange(len(nodes) - 1)
        a, b, c, d = base + 2 * j, base + 2 * j + 1, base + 2 * j + 2, base + 2 * j + 3
        faces.append(np.concatenate([np.stack([a, b, d], 1), np.stack([a, d, c], 1)]))
        base += len(edges)
    if not verts:
        return np.zeros((3, 3), np.float32), np.array([[0, 1, 2]], np.uint32)
    return (
        np.concatenate(verts).astype(np.float32),
        np.concatenate(faces).astype(np.uint32),
    )


def accent_colour(rgb: np.ndarray) -> tuple[int, int, int]:
    """The painting's most common strong colour (RGB), for its paper streamers; the washi red
    :data:`TAIL_COLOUR` when the painting has none. rgb (H, W, 3) uint8."""
    a = np.asarray(rgb, dtype=np.float64).reshape(-1, 3)[::7] / 255.0
    hi, lo = a.max(axis=1), a.min(axis=1)
    strong = ((hi - lo) / np.maximum(hi, 1e-6) > 0.45) & (hi > 0.35)
    if strong.sum() < 0.02 * len(a):
        return TAIL_COLOUR
    c = a[strong]
    r, g, b = c[:, 0], c[:, 1], c[:, 2]
    hue = np.arctan2(np.sqrt(3.0) * (g - b), 2 * r - g - b)  # angle on the colour wheel
    bins = np.floor((hue + np.pi) / (2 * np.pi) * 12).astype(int) % 12
    # Vivid and bright colours win over large dull areas (a red sun over ochre rays).
    sat = ((hi - lo) / np.maximum(hi, 1e-6))[strong]
    top = np.bincount(bins, weights=(sat**2 * hi[strong]) ** 4, minlength=12).argmax()
    med = np.median(c[bins == top], axis=0)
    return (int(med[0] * 255), int(med[1] * 255), int(med[2] * 255))


# ----------------------------------------------------------------------------- the ground


Mesh = tuple[np.ndarray, np.ndarray]


def _field(
    inner: tuple[float, float, float, float], horizon: float, hole: bool
) -> tuple[np.ndarray, np.ndarray]:
    """A level field at z = 0 over the square ±horizon m as a grid whose cells grow ×1.5 away
    from the rectangle ``inner`` (x0, x1, y0, y1) m, which is left out when ``hole``. Modest
    cells, not two huge triangles: the browser shades huge slivers seen at a grazing angle in
    wedges (measured with Chromium's software renderer). V (N, 3), F (M, 3)."""

    def axis(a0: float, a1: float) -> np.ndarray:
        step = (a1 - a0) / 8
        lo, hi, d = [], [], step
        x = a1
        while x < horizon:
            d *= 1.5
            x = min(x + d, horizon)
            hi.append(x)
        x, d = a0, step
        while x > -horizon:
            d *= 1.5
            x = max(x - d, -horizon)
            lo.append(x)
        return np.concatenate([lo[::-1], np.linspace(a0, a1, 9), hi])

    x0, x1, y0, y1 = inner
    xs, ys = axis(x0, x1), axis(y0, y1)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    v = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], axis=1)
    ny = len(ys)
    i, j = np.meshgrid(np.arange(len(xs) - 1), np.arange(ny - 1), indexing="ij")
    i, j = i.ravel(), j.ravel()
    if hole:
        mid_x, mid_y = 0.5 * (xs[i] + xs[i + 1]), 0.5 * (ys[j] + ys[j + 1])
        keep = ~((x0 < mid_x) & (mid_x < x1) & (y0 < mid_y) & (mid_y < y1))
        i, j = i[keep], j[keep]
    a = i * ny + j
    b, c, d = a + ny, a + ny + 1, a + 1
    return v, np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])


def ground_mesh(
    heightfield: Any = None, heading_deg: float = 0.0, horizon: float = HORIZON_M
) -> tuple[Mesh | None, Mesh]:
    """The ground, world frame, as (terrain, field) meshes of V (N, 3) float32 m and F (M, 3)
    uint32: the terrain (``physics.terrain.mesh``; None when ``heightfield`` is None), and a level
    field at z = 0 out to ``horizon`` m from the origin, with the terrain's footprint cut out
    and a skirt from the terrain's edge down to :data:`SKIRT_Z` (so from the side there is
    never sky under the ground). The map's +x points ``heading_deg`` from world +X toward +Y.
    Two meshes: the field and skirt are drawn flat-shaded, the terrain smooth."""
    if heightfield is None:
        v, f = _field((-100.0, 100.0, -100.0, 100.0), horizon, hole=False)
        return None, (v.astype(np.float32), f.astype(np.uint32))
    from physics import terrain

    v, f = terrain.mesh(heightfield)
    nx, ny = heightfield.shape
    # The edge of the map as a loop of vertex indices (vertex i·ny + j is sample [i, j]).
    loop = np.concatenate(
        [
            np.arange(nx) * ny,  # j = 0
            (nx - 1) * ny + np.arange(1, ny),  # i = nx − 1
            np.arange(nx - 2, -1, -1) * ny + (ny - 1),  # j = ny − 1
            np.arange(ny - 2, 0, -1),  # i = 0
        ]
    )
    n = len(loop)
    x0, x1, y0, y1 = heightfield.extent
    h = max(horizon, 2.0 * max(abs(x0), abs(x1), abs(y0), abs(y1)))
    field_v, field_f = _field((x0, x1, y0, y1), h, hole=True)
    # The skirt: from the map's edge down past the field, vertex for vertex along the edge.
    top = v[loop]
    foot = top.copy()
    foot[:, 2] = SKIRT_Z
    k = np.arange(n)
    k2 = (k + 1) % n
    m = len(field_v)
    skirt_f = np.concatenate(
        [np.stack([m + k, m + n + k, m + n + k2], 1), np.stack([m + k, m + n + k2, m + k2], 1)]
    )
    fv = np.concatenate([field_v, top, foot])
    ff = np.concatenate([field_f, skirt_f])
    c, s = math.cos(math.radians(heading_deg)), math.sin(math.radians(heading_deg))

    def turned(p: np.ndarray) -> np.ndarray:
        return np.column_stack([c * p[:, 0] - s * p[:, 1], s * p[:, 0] + c * p[:, 1], p[:, 2]])

    return (
        (turned(v).astype(np.float32), f.astype(np.uint32)),
        (turned(fv).astype(np.float32), ff.astype(np.uint32)),
    )


# ----------------------------------------------------------------------------- forces


def force_scale(kite: shapes.KiteParams) -> float:
    """m per N of the force arrows: the kite's diagonal per :data:`FORCE_REFERENCE_N`."""
    x0, y0, x1, y1 = outline_bbox(kite)
    return math.hypot(x1 - x0, y1 - y0) / FORCE_REFERENCE_N


def force_scale_text(kite: shapes.KiteParams) -> str:
    """The arrows' scale in words, for a legend (e.g. "arrow as long as the kite = 10 N")."""
    return (
        f"arrow as long as the kite ({force_scale(kite) * FORCE_REFERENCE_N:.2f} m) = "
        f"{FORCE_REFERENCE_N:g} N"
    )


def force_arrows(view: KiteView | Snapshot, gravity: float = 9.81) -> np.ndarray:
    """Arrows (4, 2, 3) m at the CG of one kite, in :data:`FORCE_LEGEND` order: lift, drag,
    weight, line pull, :func:`force_scale` m/N (a KiteView, or a Snapshot for its kite 0)."""
    if isinstance(view, Snapshot):
        gravity = view.params.gravity
        view = view.kites[0]
    g = gravity * view.kite.mass
    drag = view.aero_force - view.lift
    vecs = [view.lift, drag, np.array([0.0, 0.0, -g]), view.string_pull]
    p = view.pos
    k = force_scale(view.kite)
    return np.array([[p, p + k * v] for v in vecs], dtype=np.float32)


FORCE_COLOURS = np.array([[40, 120, 230], [230, 140, 30], [90, 90, 90], [200, 30, 160]], np.uint8)
#: (name, colour "#rrggbb", meaning) of each force arrow, in the order of :func:`force_arrows`.
FORCE_LEGEND: tuple[tuple[str, str, str], ...] = tuple(
    (name, "#{:02x}{:02x}{:02x}".format(*(int(v) for v in FORCE_COLOURS[i])), meaning)
    for i, (name, meaning) in enumerate(
        (
            ("lift", "aerodynamic force across the airflow (holds the kite up)"),
            ("drag", "aerodynamic force along the airflow (pushes it downwind)"),
            ("weight", "gravity on the kite's mass"),
            ("line", "the string's pull at the bridle (toward the flyer)"),
        )
    )
)

#: Hand-marker colours by kite slot id (kite 0 orange as before; the rest told apart by colour).
HAND_COLOURS = (
    (255, 150, 0),
    (30, 120, 255),
    (220, 40, 160),
    (40, 170, 70),
    (140, 70, 220),
    (0, 170, 190),
    (200, 60, 30),
    (120, 120, 120),
)


def node_names(kite_id: int) -> dict[str, str]:
    """Scene node names of the kite with slot id ``kite_id`` (id 0 keeps the single-kite names)."""
    sfx = "" if kite_id == 0 else f"_{kite_id}"
    return {
        "frame": f"/kite{sfx}",
        "string": f"/string{sfx}",
        "tails": f"/tails{sfx}",
        "hand": f"/hand{sfx}",
        "forces": f"/overlay/forces{sfx}",
    }


def _sky(height: int = 256) -> np.ndarray:
    t = np.linspace(0, 1, height)[:, None, None]
    top, bottom = np.array([95, 150, 215.0]), np.array([222, 236, 246.0])
    img = (top * (1 - t) + bottom * t).repeat(4, axis=1)
    return img.astype(np.uint8)


# ----------------------------------------------------------------------------- the adapter


def _force_nodes(
    sc: Any, name: str, view: KiteView, gravity: float, visible: bool, t: Any = None
) -> Any:
    """Force arrows of one kite at ``name`` in scene ``sc`` (the shared scene or one browser's),
    sized with the kite (the cameras frame it by its size), each named by a label at its tip in
    ``t``'s words (app.i18n.Words; English by default)."""
    t = t or Words("en")
    size = math.hypot(view.kite.span, view.kite.height)
    arrows = force_arrows(view, gravity)
    handle = sc.add_arrows(
        name,
        arrows,
        FORCE_COLOURS,
        shaft_radius=0.012 * size,
        head_radius=0.035 * size,
        head_length=0.09 * size,
        visible=visible,
    )
    labels = [
        sc.add_label(
            f"{name}/{legend[0]}",
            t(f"panel.legend.{legend[0]}"),
            position=tuple(float(v) for v in arrows[i, 1]),
            anchor="bottom-center",
            font_screen_scale=0.8,
        )
        for i, legend in enumerate(FORCE_LEGEND)
    ]
    return handle, labels


def _update_forces(nodes: tuple[Any, list[Any]], view: KiteView, gravity: float) -> None:
    arrows = force_arrows(view, gravity)
    nodes[0].points = arrows
    for i, label in enumerate(nodes[1]):
        label.position = tuple(float(v) for v in arrows[i, 1])


def _strip_nodes(sc: Any, frame: str, prefix: str, kite: shapes.KiteParams, visible: bool) -> list:
    pitch, roll = strip_outlines(kite)
    return [
        sc.add_line_segments(
            f"{frame}/{prefix}{name}",
            segs,
            colour,
            thickness=2.0,
            thickness_units="screen",
            visible=visible,
        )
        for name, segs, colour in (("pitch", pitch, (0, 90, 255)), ("roll", roll, (0, 180, 90)))
    ]


def _remove(handles: Any) -> None:
    for h in handles:
        try:
            h.remove()
        except Exception:  # already gone (a replaced node, a departed browser)
            pass


class KiteNodes:
    """The scene nodes of one kite (slot id ``kite_id``): its frame, sail GLB, strips, string,
    paper-streamer tails, hand marker (with a grab halo and a label) and force arrows. Made and
    driven by :class:`KiteScene`."""

    def __init__(
        self, owner: KiteScene, view: KiteView, rgb: np.ndarray, design: str, gravity: float
    ) -> None:
        sc = owner.server.scene
        self.scene = owner
        self.id = view.id
        self.names = node_names(view.id)
        self.kite = view.kite
        self.design = design
        self._rgb = rgb
        self.gravity = gravity
        self._last_scale: tuple[float, float, float] | None = None  # last bow scale sent
        self.scale: tuple[float, float, float] = (1.0, 1.0, MIN_BOW_SCALE)  # the sail's now
        self._label_text = ""
        self.glb_bytes = 0
        self.frame = sc.add_frame(self.names["frame"], show_axes=False)
        self.sail: Any = None
        self.bridle: Any = None
        self.strips: list[Any] = []
        self.tails: Any = None
        self._tail_faces: np.ndarray | None = None
        self._tail_verts: np.ndarray | None = None
        self._build_sail()
        self.string = sc.add_line_segments(
            self.names["string"],
            string_segments(view, STRING_RENDER_SEGMENTS),
            (250, 250, 250),
            thickness=2.0,
            thickness_units="screen",
        )
        colour = HAND_COLOURS[view.id % len(HAND_COLOURS)]
        self.hand_position = np.asarray(view.hand, dtype=float).copy()
        self.hand = sc.add_icosphere(
            self.names["hand"], radius=0.25, color=colour, position=tuple(view.hand)
        )
        # A finger-sized, translucent grab target around the marker (tablets): dragging it moves
        # the hand by the pointer's motion, not to the grab point on the halo's surface.
        self.halo = sc.add_icosphere(
            f"{self.names['hand']}/halo",
            radius=HALO_RADIUS,
            color=colour,
            opacity=0.28,
            cast_shadow=False,
            receive_shadow=False,
        )
        self.label = sc.add_label(
            f"{self.names['hand']}/label", "", position=(0.0, 0.0, 0.8), anchor="bottom-center"
        )
        self.hand.on_drag(lambda event: owner._dragged(self.id, event))
        self.halo.on_drag(lambda event: owner._dragged(self.id, self._by_motion(event)))
        self.forces = _force_nodes(
            sc, self.names["forces"], view, gravity, owner.show_forces, owner.t
        )
        self.update(view)

    def _by_motion(self, event: Any) -> Any:
        """A drag of the halo as a drag of the hand by the pointer's motion: viser keeps the
        grab point (``start_position``) moving with the node, so end − start is the offset."""
        import dataclasses

        try:
            moved = np.asarray(event.end_position, float) - np.asarray(event.start_position, float)
            to = tuple(float(v) for v in self.hand_position + moved)
            return dataclasses.replace(event, end_position=to)
        except Exception:
            return event

    def _build_sail(self) -> None:
        sc = self.scene.server.scene
        rgba = paint_spars(compose(self._rgb, self.kite), self.kite)
        glb = sail_glb(self.kite, rgba)
        self.glb_bytes = len(glb)
        self.sail = sc.add_glb(f"{self.names['frame']}/sail", glb, scale=(1.0, 1.0, MIN_BOW_SCALE))
        # The bridle's legs, so the line meets the sail (a kite's own: rebuilt with it).
        self.bridle = sc.add_line_segments(
            f"{self.names['frame']}/bridle",
            bridle_segments(self.kite),
            (250, 250, 250),
            thickness=1.5,
            thickness_units="screen",
        )
        self._last_scale = None  # a new sail starts unbowed: send the next bow
        # Scene children do not inherit the sail node's scale: the strips get it themselves.
        self.strips = _strip_nodes(
            sc, self.names["frame"], "strips_", self.kite, self.scene.show_strips
        )
        if self.tails is not None:  # a new painting: the streamers take its colour
            self.tails.color = accent_colour(self._rgb)

    def set_painting(self, rgb: np.ndarray, name: str) -> None:
        self._rgb = rgb
        self.design = name
        self._build_sail()

    def _update_tails(self, view: KiteView) -> None:
        verts, faces = tail_ribbons(view)
        sc = self.scene.server.scene
        if self.tails is None or self._tail_faces is None or faces.shape != self._tail_faces.shape:
            # New tails (or another kite): a new mesh; afterwards only its vertices stream.
            self.tails = sc.add_mesh_simple(
                self.names["tails"],
                verts,
                faces,
                color=accent_colour(self._rgb),
                side="double",
                flat_shading=False,
                cast_shadow=False,
                receive_shadow=False,
            )
            self._tail_faces, self._tail_verts = faces, verts
        elif self._tail_verts is None or np.abs(verts - self._tail_verts).max() > 1e-3:
            # Skip the frame when no edge moved a millimetre (a kite hanging still).
            self.tails.vertices = verts
            self._tail_verts = verts
        visible = bool(view.tails)
        if self.tails.visible != visible:
            self.tails.visible = visible

    def update(self, view: KiteView) -> None:
        """Stream one frame of this kite: pose and bow, string, tails, hand (label on change)."""
        if view.kite is not self.kite:
            self.kite = view.kite
            _remove(self.strips)
            if self.id not in self.scene._own_painting:
                # Not a painting the browser picked: the new kite wears its own (or the default).
                self._rgb, self.design = self.scene._painting_for(view)
            self._build_sail()
            _remove([self.forces[0]])
            self.forces = _force_nodes(
                self.scene.server.scene,
                self.names["forces"],
                view,
                self.gravity,
                self.scene.show_forces,
                self.scene.t,
            )
        # The sail follows the physics' own bow (its read-outs, so a broken spar's sag shows).
        sx, sz = (
            (float(view.area_ratio), float(view.bow))
            if math.isfinite(view.area_ratio) and math.isfinite(view.bow)
            else bow_scale(self.kite, view.tension)
        )
        self.frame.position = tuple(float(v) for v in view.pos)
        self.frame.wxyz = tuple(float(v) for v in view.quat)
        scale = (sx, 1.0, max(sz, MIN_BOW_SCALE))
        self.scale = scale
        # The bow moves slowly; re-send it only when it changed visibly (0.5 mm of bow or 0.1 % of
        # span), which saves one message per frame per browser most of the time.
        last = self._last_scale
        if last is None or abs(scale[0] - last[0]) > 1e-3 or abs(scale[2] - last[2]) > 5e-4:
            self.sail.scale = scale
            self._last_scale = scale
        if self.scene.show_strips:
            for h in self.strips:
                h.scale = scale
        self.string.points = string_segments(view, STRING_RENDER_SEGMENTS)
        self._update_tails(view)
        self.hand_position = np.asarray(view.hand, dtype=float).copy()
        self.hand.position = tuple(float(v) for v in view.hand)
        t = self.scene.t
        if view.owner is not None:
            who = str(self.scene.name_of(view.owner))
        elif view.source in ("computer", "hook assist"):
            who = t(f"panel.scene.{view.source.replace(' ', '_')}")  # flown by the app
        else:
            who = t("panel.kites.free")
        text = t("panel.scene.label", index=view.index, who=who)
        if view.status != 0:
            text = t("panel.scene.tumbled", label=text)
        if text != self._label_text:
            self.label.text = text
            self._label_text = text
        if self.scene.show_forces:
            _update_forces(self.forces, view, self.gravity)

    def remove(self) -> None:
        _remove([self.frame, self.string, self.tails, self.hand, self.forces[0]])


@dataclass
class _Mine:
    """One browser's own overlays (``KiteScene.set_overlays(client_id=...)``): the flags and the
    nodes made in that browser's scene, per kite slot id."""

    scene: Any
    forces: bool = False
    wind: bool = False
    strips: bool = False
    force_nodes: dict[int, tuple[Any, list[Any]]] = field(default_factory=dict)
    strip_nodes: dict[int, tuple[shapes.KiteParams, list[Any]]] = field(default_factory=dict)
    wind_arrows: Any = None


class KiteScene:
    """Owns the scene nodes of one shared world on a viser server (broadcast to every client):
    the sky, the ground, and one :class:`KiteNodes` per kite in the snapshot.

    server: a viser.ViserServer. snap: the first snapshot. design: kite 0's painting name (the
    other kites take their KiteSettings.design, or the next shipped design by slot id).
    Call :meth:`update` from one publishing thread at the frame rate; :meth:`set_painting`,
    :meth:`set_terrain` and the overlay toggles from any thread (they take the scene lock).

    on_hand_drag: set to ``fn(kite_index, event)`` to receive drags of any kite's hand marker
    (every marker is draggable in every browser: viser 1.1.1 has no per-client drag on a shared
    node, so the receiver must refuse drags of kites the browser does not own).
    name_of: ``fn(client_id) -> str``, what the hand's label calls the browser that flies a kite
    (app.gui.classroom.Classroom.name: a fighter's name once it joined; "browser N" by default).
    """

    def __init__(self, server: Any, snap: Snapshot, design: str | None = None) -> None:
        import threading

        self.server = server
        self._lock = threading.RLock()
        self.design = design or design_names()[0]
        self._paintings: dict[str, np.ndarray] = {}
        self._own_painting: dict[int, tuple[np.ndarray, str]] = {}  # slot id -> uploaded/picked
        self.show_forces = False
        self.show_wind = False
        self.show_strips = False
        self.on_hand_drag: Any = None
        self.name_of: Any = lambda cid: f"browser {cid}"
        #: The words of the labels in the 3-D view (app.i18n.Words): one scene for every browser,
        #: so they are in the server's language (App sets it: takoage serve --lang).
        self.t: Any = Words("en")
        #: ``fn(client_id) -> Words``: a browser's words, for its own overlays' labels (set by
        #: app.gui.panel; the shared scene's words by default).
        self.words_of: Any = lambda cid: self.t
        self._index: dict[int, int] = {}  # slot id -> index in the last snapshot
        self._mine: dict[int, _Mine] = {}  # client id -> that browser's own overlays
        self._last: Snapshot | None = None
        # Far enough that the field reaches the horizon even from a 200 m line's kite.
        server.initial_camera.far = CAMERA_FAR_M
        sc = server.scene
        sc.set_up_direction("+z")
        sc.set_background_image(_sky(), format="png")
        sc.configure_fog(60.0, 400.0, color=(222, 236, 246))
        # A sky-and-grass hemisphere so the kite's painted face reads from every side, plus a
        # sun behind the flyer for some shading.
        sc.add_light_hemisphere(
            "/sky_light", sky_color=(235, 242, 255), ground_color=(150, 170, 120), intensity=0.9
        )
        sc.add_light_directional(
            "/sun", color=(255, 248, 235), intensity=0.8, position=(-40.0, -20.0, 60.0)
        )
        self.ground: Any = None
        self.terrain: Any = None
        self.grid: Any = None
        self.set_terrain("flat", None)
        self.kites: dict[int, KiteNodes] = {}
        self.wind_arrows: Any = None
        self._wind_t = -1.0
        server.on_client_disconnect(lambda client: self.forget_client(client.client_id))
        self.update(snap)

    # -------------------------------------------------------------- kites

    @property
    def kite(self) -> shapes.KiteParams:
        """The first kite's params (the single-kite API)."""
        with self._lock:
            return next(iter(self.kites.values())).kite

    @property
    def glb_bytes(self) -> int:
        """Bytes of the first kite's sail GLB."""
        with self._lock:
            return next(iter(self.kites.values())).glb_bytes

    def _painting_for(self, view: KiteView) -> tuple[np.ndarray, str]:
        if view.id in self._own_painting:
            return self._own_painting[view.id]
        names = design_names()
        own = preset_painting(view.kite)
        if view.settings.design in names:
            name = view.settings.design
        elif own is not None:  # a kite with a painting of its own wears it
            name = own
        elif view.id == 0 or not names:
            name = self.design
        else:  # each further kite wears the next design, so kites are told apart
            name = names[(names.index(self.design) + view.id) % len(names)]
        if name not in self._paintings:
            self._paintings[name] = load_painting(name)
        return self._paintings[name], name

    def set_painting(self, rgb: np.ndarray, name: str, kite_index: int = 0) -> None:
        """A new painting (H, W, 3) uint8 for kite ``kite_index``: re-sends its GLB once."""
        with self._lock:
            rgb = np.ascontiguousarray(rgb, dtype=np.uint8)
            kid = next((i for i, k in self._index.items() if k == kite_index), None)
            if kid is None:
                raise ValueError(f"there is no kite {kite_index} in the scene")
            if kite_index == 0:
                self.design = name
            self._own_painting[kid] = (rgb, name)
            self.kites[kid].set_painting(rgb, name)

    def _dragged(self, kite_id: int, event: Any) -> None:
        fn = self.on_hand_drag
        index = self._index.get(kite_id)
        if fn is not None and index is not None:
            fn(index, event)

    def set_terrain(self, name: str, heightfield: Any, heading_deg: float = 0.0) -> None:
        """Draw ``heightfield`` (physics.terrain.Heightfield) with a skirt inside a flat field to
        the horizon or, if None, only the field (:func:`ground_mesh`); the map's own +x axis
        points ``heading_deg`` from world +X toward +Y (the wind direction)."""
        sc = self.server.scene
        with self._lock:
            ground, field = ground_mesh(heightfield, heading_deg)
            grass = (118, 164, 92)
            # 1 cm under the grid, which would otherwise fight the field for the same depth.
            self.ground = sc.add_mesh_simple(
                "/ground",
                *field,
                color=grass,
                flat_shading=True,
                side="double",
                position=(0.0, 0.0, -0.01),
            )
            if self.terrain is not None:
                self.terrain.remove()
                self.terrain = None
            if ground is not None:
                self.terrain = sc.add_mesh_simple(
                    "/terrain", *ground, color=grass, flat_shading=False, position=(0, 0, -0.01)
                )
            self.grid = sc.add_grid(
                "/grid",
                width=200.0,
                height=200.0,
                cell_size=5.0,
                section_size=25.0,
                position=(50.0, 0.0, 0.0),
                cell_color=(100, 140, 80),
                section_color=(80, 120, 60),
                visible=heightfield is None or name == "flat",
            )

    # -------------------------------------------------------------- overlays

    def set_overlays(
        self,
        forces: bool | None = None,
        wind: bool | None = None,
        strips: bool | None = None,
        client_id: int | None = None,
    ) -> None:
        """Show or hide the force arrows, the wind arrows and the strips (None: unchanged).

        client_id None: the shared overlays, seen by every browser. A browser's client id: that
        browser's own overlays, made in its own scene (viser ``ClientHandle.scene``) and
        streamed only to it while on; it sees an overlay when either is on. A browser that has
        gone is ignored (:meth:`forget_client` drops its state)."""
        with self._lock:
            if client_id is not None:
                self._set_mine(client_id, forces, wind, strips)
                return
            if forces is not None:
                self.show_forces = forces
                for k in self.kites.values():
                    k.forces[0].visible = forces
            if strips is not None:
                self.show_strips = strips
                for k in self.kites.values():
                    for s in k.strips:
                        s.visible = strips
            if wind is not None:
                self.show_wind = wind
                if self.wind_arrows is not None:
                    self.wind_arrows.visible = wind
                self._wind_t = -1.0

    def _set_mine(
        self, cid: int, forces: bool | None, wind: bool | None, strips: bool | None
    ) -> None:
        client = self.server.get_clients().get(cid)
        if client is None:
            self.forget_client(cid)
            return
        mine = self._mine.get(cid)
        if mine is None:
            mine = self._mine[cid] = _Mine(client.scene)
        if forces is not None:
            mine.forces = forces
            if not forces:
                _remove(h for h, _ in mine.force_nodes.values())
                mine.force_nodes.clear()
        if strips is not None:
            mine.strips = strips
            if not strips:
                _remove(h for _, hs in mine.strip_nodes.values() for h in hs)
                mine.strip_nodes.clear()
        if wind is not None:
            mine.wind = wind
            if not wind and mine.wind_arrows is not None:
                _remove([mine.wind_arrows])
                mine.wind_arrows = None
        if self._last is not None:
            self._update_mine(self._last)

    def _update_mine(self, snap: Snapshot) -> None:
        """Stream every browser's own force arrows and strips (the lock is held)."""
        ids = {v.id for v in snap.kites}
        for cid, mine in self._mine.items():
            for store in (mine.force_nodes, mine.strip_nodes):
                for kid in [k for k in store if k not in ids]:
                    item = store.pop(kid)
                    _remove([item[0]] if store is mine.force_nodes else item[1])
            for view in snap.kites:
                if mine.forces:
                    nodes = mine.force_nodes.get(view.id)
                    if nodes is None:
                        name = "/mine" + node_names(view.id)["forces"][len("/overlay") :]
                        g = snap.params.gravity
                        words = self.words_of(cid)  # this browser's own language
                        mine.force_nodes[view.id] = _force_nodes(
                            mine.scene, name, view, g, True, words
                        )
                    else:
                        _update_forces(nodes, view, snap.params.gravity)
                if mine.strips:
                    kn = self.kites.get(view.id)
                    got = mine.strip_nodes.get(view.id)
                    if got is None or got[0] is not view.kite:
                        if got is not None:
                            _remove(got[1])
                        frame = node_names(view.id)["frame"]
                        hs = _strip_nodes(mine.scene, frame, "my_strips_", view.kite, True)
                        got = mine.strip_nodes[view.id] = (view.kite, hs)
                    if kn is not None:
                        for h in got[1]:
                            h.scale = kn.scale

    def forget_client(self, client_id: int) -> None:
        """Drop a browser's own overlays (on disconnect; removing nodes of a gone browser is
        harmless)."""
        with self._lock:
            mine = self._mine.pop(client_id, None)
            if mine is None:
                return
            _remove(h for h, _ in mine.force_nodes.values())
            _remove(h for _, hs in mine.strip_nodes.values() for h in hs)
            if mine.wind_arrows is not None:
                _remove([mine.wind_arrows])

    def update_wind(self, snap: Snapshot) -> None:
        """Refresh the wind arrows from ``snap``: the wind the physics flies in, sampled by the
        physics thread where the arrows stand (``snap.wind_points``, a slice along the wind
        through kite 0's flyer; app.world.snapshot.wind_probe_points)."""
        with self._lock:
            wanted = [m for m in self._mine.values() if m.wind]
        if not (self.show_wind or wanted) or not len(snap.wind_points):
            return
        pts, v = snap.wind_points, snap.wind_at_points
        arrows = np.stack([pts, pts + 0.6 * v], axis=1).astype(np.float32)

        def draw(sc: Any, name: str, old: Any) -> Any:
            if old is not None:
                old.points = arrows
                return old
            return sc.add_arrows(
                name, arrows, (70, 110, 250), shaft_radius=0.05, head_radius=0.15, head_length=0.4
            )

        with self._lock:
            if self.show_wind:
                self.wind_arrows = draw(self.server.scene, "/overlay/wind", self.wind_arrows)
            for mine in wanted:
                if mine.wind:
                    mine.wind_arrows = draw(mine.scene, "/mine/wind", mine.wind_arrows)

    # -------------------------------------------------------------- per frame

    def update(self, snap: Snapshot) -> None:
        """Stream one frame: every kite's pose and bow, string, tails and hand; nodes of a new
        kite are made (its GLB sent once), those of a removed kite removed; then the browsers'
        own overlays."""
        with self._lock:
            seen = set()
            for view in snap.kites:
                seen.add(view.id)
                nodes = self.kites.get(view.id)
                if nodes is None:
                    rgb, name = self._painting_for(view)
                    self.kites[view.id] = KiteNodes(self, view, rgb, name, snap.params.gravity)
                else:
                    nodes.update(view)
            for kid in [k for k in self.kites if k not in seen]:
                self.kites.pop(kid).remove()
                self._own_painting.pop(kid, None)
            self._index = {v.id: v.index for v in snap.kites}
            self._last = snap
            if self._mine:
                self._update_mine(snap)
