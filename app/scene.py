"""The one adapter from physics state to viser scene nodes.

The kite is the paper's rendering model: a 12 × 12 grid of quads (13 × 13 vertices) over the
bounding box of the kite's outline, body frame, painted with a texture whose alpha is the outline
(so a diamond or a yakko is cut out of the same grid). The sail bends as a cylinder with the cross
spar's deflection d(x) (physics.kite.deflection_profile).

Design (measured limits of viser 1.1.1 in docs/rendering.md): a textured GLB is expensive to
re-send, a node's pose is cheap. The bow of eq. (6), scaled to keep the spar's length, is

    d(x) = ratio · k · f(|x| / ratio),   f(u) = (l − 2u)(l² + 2lu − 2u²),   k = P / (48 E I),

with ``ratio`` = l′/l and d(0) = ratio · k · l³. So the bowed sail is a *fixed* unit shape
z₁(x) = f(|x|)/l³ stretched by a per-axis scale (ratio, 1, d(0)): the vertex at x·ratio gets
z = d(0)·z₁(x) = d(x·ratio) exactly. The GLB holds the unit shape once; every frame streams the
kite frame's pose and the sail node's scale (a few hundred bytes), and the painting is re-sent
only when the player picks another one. The bow is therefore continuous, not quantised.

Scene tree (names; kite slot id 0 keeps the plain names, a further kite n adds ``_n``):
  /ground             terrain mesh (or a flat plane)      /grid   5 m grid on flat ground
  /kite[_n]           frame: pose = CG position, body→world quaternion, streamed every frame
  /kite[_n]/sail      textured GLB of the unit bow (each kite its own painting), scale
                      (ratio, 1, max(d0, ε)) streamed (the spars are painted into its texture)
  /kite[_n]/strips_*  pitch and roll strips (overlay; given the sail's scale while shown)
  /string[_n], /tails[_n]   line segments from that kite's chain nodes (physics.sim.chains)
  /hand[_n]           the kite's hand marker (draggable; the server refuses a non-owner's drag),
                      /hand[_n]/label "kite i · browser c"
  /overlay/forces[_n] lift, drag, gravity and string-tension arrows at the CG (overlay)
  /overlay/wind       wind arrows on the vertical slice through the launch point (overlay)
"""

from __future__ import annotations

import io
import math
from typing import Any

import numpy as np
import trimesh
from PIL import Image, ImageDraw

from app.world import KiteView, Snapshot
from physics import kite as kite_mod
from physics import shapes

GRID = 12
"""Quads per side of the sail grid (13 × 13 vertices)."""
TEXTURE_SIZE = 512
"""Texture side, pixels (the shipped designs are 512 × 512)."""
MIN_BOW_SCALE = 1e-4
"""m: the sail node's z scale never goes to zero (a singular scale would break its normals)."""
STRING_RENDER_SEGMENTS = 32
"""Rendered segments of the string (the physics has 100; 32 show the sag at a third the bytes)."""
FORCE_SCALE = 0.1
"""m per N of the force arrows (a visual-only scale)."""

_PAPER = (242, 232, 208)


# ----------------------------------------------------------------------------- the sail grid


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


def unit_bow(kite: shapes.KiteParams, x: np.ndarray) -> np.ndarray:
    """The bow's shape z₁(x) = f(|x|)/l³ (1 at the centre, 0 at the tips), x m body frame."""
    span = kite.bow_span
    u = np.clip(np.abs(np.asarray(x, dtype=float)), 0.0, span / 2)
    return (span - 2 * u) * (span**2 + 2 * span * u - 2 * u * u) / span**3


def bow_scale(kite: shapes.KiteParams, tension: float) -> tuple[float, float]:
    """(x scale = l′/l, z scale = d(0) m) of the sail node under line tension ``tension`` N."""
    if not math.isfinite(tension):
        return 1.0, 0.0
    d0, ratio = kite_mod.bow(float(tension), float(kite.bow_span), float(min(kite.bow_ei, 1e308)))
    return float(ratio), float(d0)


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


def tail_segments(view: KiteView) -> np.ndarray:
    """Every tail node of one kite as line segments (N, 2, 3) float32 m (one dummy if none)."""
    out = [segments(t) for t in view.tails]
    out = [o for o in out if len(o)]
    return np.concatenate(out) if out else np.zeros((1, 2, 3), np.float32)


def force_arrows(view: KiteView | Snapshot, gravity: float = 9.81) -> np.ndarray:
    """Arrows (4, 2, 3) m at the CG of one kite: lift, drag, gravity, string tension, FORCE_SCALE
    m/N (a KiteView, or a Snapshot for its kite 0)."""
    if isinstance(view, Snapshot):
        gravity = view.params.gravity
        view = view.kites[0]
    g = gravity * view.kite.mass
    drag = view.aero_force - view.lift
    vecs = [view.lift, drag, np.array([0.0, 0.0, -g]), view.string_pull]
    p = view.pos
    return np.array([[p, p + FORCE_SCALE * v] for v in vecs], dtype=np.float32)


FORCE_COLOURS = np.array([[40, 120, 230], [230, 140, 30], [90, 90, 90], [200, 30, 160]], np.uint8)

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


class KiteNodes:
    """The scene nodes of one kite (slot id ``kite_id``): its frame, sail GLB, strips, string,
    tails, hand marker (with a label) and force arrows. Made and driven by :class:`KiteScene`."""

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
        self._label_text = ""
        self.glb_bytes = 0
        self.frame = sc.add_frame(self.names["frame"], show_axes=False)
        self.sail: Any = None
        self.strips: list[Any] = []
        self._build_sail()
        self.string = sc.add_line_segments(
            self.names["string"],
            segments(view.string, STRING_RENDER_SEGMENTS),
            (250, 250, 250),
            thickness=2.0,
            thickness_units="screen",
        )
        self.tails = sc.add_line_segments(
            self.names["tails"],
            tail_segments(view),
            (40, 80, 170),
            thickness=4.0,
            thickness_units="screen",
        )
        colour = HAND_COLOURS[view.id % len(HAND_COLOURS)]
        self.hand = sc.add_icosphere(
            self.names["hand"], radius=0.25, color=colour, position=tuple(view.hand)
        )
        self.label = sc.add_label(
            f"{self.names['hand']}/label", "", position=(0.0, 0.0, 0.6), anchor="bottom-center"
        )
        self.hand.on_drag(lambda event: owner._dragged(self.id, event))
        self.forces = sc.add_arrows(
            self.names["forces"],
            force_arrows(view, gravity),
            FORCE_COLOURS,
            shaft_radius=0.02,
            head_radius=0.06,
            head_length=0.15,
            visible=owner.show_forces,
        )
        self.update(view)

    def _build_sail(self) -> None:
        sc = self.scene.server.scene
        rgba = paint_spars(compose(self._rgb, self.kite), self.kite)
        glb = sail_glb(self.kite, rgba)
        self.glb_bytes = len(glb)
        self.sail = sc.add_glb(f"{self.names['frame']}/sail", glb, scale=(1.0, 1.0, MIN_BOW_SCALE))
        self._last_scale = None  # a new sail starts unbowed: send the next bow
        pitch, roll = strip_outlines(self.kite)
        # Scene children do not inherit the sail node's scale: the strips get it themselves.
        self.strips = [
            sc.add_line_segments(
                f"{self.names['frame']}/strips_{name}",
                segs,
                colour,
                thickness=2.0,
                thickness_units="screen",
                visible=self.scene.show_strips,
            )
            for name, segs, colour in (
                ("pitch", pitch, (0, 90, 255)),
                ("roll", roll, (0, 180, 90)),
            )
        ]

    def set_painting(self, rgb: np.ndarray, name: str) -> None:
        self._rgb = rgb
        self.design = name
        self._build_sail()

    def update(self, view: KiteView) -> None:
        """Stream one frame of this kite: pose and bow, string, tails, hand (label on change)."""
        if view.kite is not self.kite:
            self.kite = view.kite
            self._build_sail()
        sx, sz = bow_scale(self.kite, view.tension)
        self.frame.position = tuple(float(v) for v in view.pos)
        self.frame.wxyz = tuple(float(v) for v in view.quat)
        scale = (sx, 1.0, max(sz, MIN_BOW_SCALE))
        # The bow moves slowly; re-send it only when it changed visibly (0.5 mm of bow or 0.1 % of
        # span), which saves one message per frame per browser most of the time.
        last = self._last_scale
        if last is None or abs(scale[0] - last[0]) > 1e-3 or abs(scale[2] - last[2]) > 5e-4:
            self.sail.scale = scale
            self._last_scale = scale
        if self.scene.show_strips:
            for h in self.strips:
                h.scale = scale
        self.string.points = segments(view.string, STRING_RENDER_SEGMENTS)
        if view.tails:
            self.tails.points = tail_segments(view)
        self.tails.visible = bool(view.tails)
        self.hand.position = tuple(float(v) for v in view.hand)
        who = "free" if view.owner is None else f"browser {view.owner}"
        text = f"kite {view.index} · {who}"
        if view.status != 0:
            text += " · tumbled"
        if text != self._label_text:
            self.label.text = text
            self._label_text = text
        if self.scene.show_forces:
            self.forces.points = force_arrows(view, self.gravity)

    def remove(self) -> None:
        for h in (self.frame, self.string, self.tails, self.hand, self.forces):
            try:
                h.remove()
            except Exception:
                pass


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
        self._index: dict[int, int] = {}  # slot id -> index in the last snapshot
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
        self.grid: Any = None
        self.set_terrain("flat", None)
        self.kites: dict[int, KiteNodes] = {}
        self.wind_arrows: Any = None
        self._wind_t = -1.0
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
        if view.settings.design in names:
            name = view.settings.design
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
        """Draw ``heightfield`` (physics.terrain.Heightfield) or, if None, a flat field; the map's
        own +x axis points ``heading_deg`` from world +X toward +Y (the wind direction)."""
        sc = self.server.scene
        with self._lock:
            if heightfield is None:
                v = np.array([[-200, -200, 0], [400, -200, 0], [400, 200, 0], [-200, 200, 0.0]])
                f = np.array([[0, 1, 2], [0, 2, 3]])
            else:
                from physics import terrain

                v, f = terrain.mesh(heightfield)
                c, s = math.cos(math.radians(heading_deg)), math.sin(math.radians(heading_deg))
                v = np.column_stack([c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1], v[:, 2]])
            self.ground = sc.add_mesh_simple(
                "/ground",
                v.astype(np.float32),
                f.astype(np.uint32),
                color=(118, 164, 92),
                flat_shading=False,
                position=(0.0, 0.0, -0.01),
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
        self, forces: bool | None = None, wind: bool | None = None, strips: bool | None = None
    ) -> None:
        with self._lock:
            if forces is not None:
                self.show_forces = forces
                for k in self.kites.values():
                    k.forces.visible = forces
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

    def update_wind(self, wind_model: Any, t: float, direction_deg: float) -> None:
        """Refresh the wind arrows (a 9 × 6 slice through the launch point along the wind)."""
        if not self.show_wind:
            return
        d = np.array([math.cos(math.radians(direction_deg)), math.sin(math.radians(direction_deg))])
        s, z = np.meshgrid(np.linspace(0, 48, 9), np.linspace(2, 32, 6), indexing="ij")
        pts = np.stack([s.ravel() * d[0], s.ravel() * d[1], z.ravel()], axis=1)
        try:
            v = np.asarray(wind_model.sample(pts, t), dtype=float)
        except Exception:
            return
        arrows = np.stack([pts, pts + 0.6 * v], axis=1).astype(np.float32)
        with self._lock:
            if self.wind_arrows is None:
                self.wind_arrows = self.server.scene.add_arrows(
                    "/overlay/wind",
                    arrows,
                    (70, 110, 250),
                    shaft_radius=0.05,
                    head_radius=0.15,
                    head_length=0.4,
                )
            else:
                self.wind_arrows.points = arrows

    # -------------------------------------------------------------- per frame

    def update(self, snap: Snapshot) -> None:
        """Stream one frame: every kite's pose and bow, string, tails and hand; nodes of a new
        kite are made (its GLB sent once), those of a removed kite removed."""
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


def _look_quat(direction: np.ndarray) -> tuple[float, float, float, float]:
    """(w, x, y, z) turning +z onto ``direction`` (3,) (for a directional light)."""
    d = direction / np.linalg.norm(direction)
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, d)
    s = float(np.linalg.norm(axis))
    c = float(np.dot(z, d))
    if s < 1e-9:
        return (1.0, 0.0, 0.0, 0.0) if c > 0 else (0.0, 1.0, 0.0, 0.0)
    ang = math.atan2(s, c)
    a = axis / s * math.sin(ang / 2)
    return (math.cos(ang / 2), float(a[0]), float(a[1]), float(a[2]))
