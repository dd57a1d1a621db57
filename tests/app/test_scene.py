"""The scene mapping without a browser: the 13 × 13 sail grid, its bow, its texture alpha; the
paper-streamer tails, the ground to the horizon, the force legend, per-browser overlays."""

from __future__ import annotations

import dataclasses
import functools
import math
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from app import scene
from app.world import KiteView, Settings, World
from physics import shapes
from physics.sail import shape as sail_shape
from physics.sail import spars as sail_spars

PRESETS = shapes.preset_names()


@pytest.mark.parametrize("name", PRESETS)
def test_sail_is_a_12_by_12_grid_of_quads(name: str) -> None:
    k = shapes.load(name)
    verts = scene.render_vertices(k, 10.0)
    assert verts.shape == (13, 13, 3)
    mesh = scene.sail_mesh(k, np.zeros((8, 8, 4), np.uint8))
    assert mesh.vertices.shape == (169, 3)
    assert mesh.faces.shape == (2 * 12 * 12, 3)
    # Normals of the flat sail point along +z (the back face, docs/conventions.md).
    flat = scene.render_vertices(k, 0.0).reshape(-1, 3)
    n = np.cross(
        flat[mesh.faces[:, 1]] - flat[mesh.faces[:, 0]],
        flat[mesh.faces[:, 2]] - flat[mesh.faces[:, 0]],
    )
    assert np.all(n[:, 2] > 0)


@pytest.mark.parametrize("name", PRESETS)
@pytest.mark.parametrize("tension", [0.0, 2.0, 15.0, 60.0, 400.0])
def test_rendered_bow_is_the_physics_surface(name: str, tension: float) -> None:
    # The browser draws the sail the step flies (physics.sail): a kite with one bowing spar
    # exactly; with several, the cylinder of its deepest one, within the spars' difference.
    k = shapes.load(name)
    v = scene.render_vertices(k, tension)
    xy = scene.sail_grid(k)
    expect = sail_shape.points(k, tension, xy)
    bowing = [s for s in k.spars if s.bows]
    depth, chord = sail_shape.depth_and_chord(k, tension)
    sx, sz = scene.bow_scale(k, tension)
    assert sz == pytest.approx(depth) and sx == pytest.approx(chord)
    if len(bowing) == 1:
        np.testing.assert_allclose(v, expect, atol=1e-12)
    else:
        spread = float(np.ptp(sail_spars.bend_kite(k, tension)[0]))
        assert np.abs(v[..., 2] - expect[..., 2]).max() <= spread + 1e-12
        np.testing.assert_allclose(v[..., 1], expect[..., 1], atol=1e-12)


@pytest.mark.parametrize("name", PRESETS)
def test_the_bridle_runs_from_the_tow_point_to_the_sails_centreline(name: str) -> None:
    # The line ends at the tow point, in front of the sail (0.9 m for the rokkaku): the legs
    # join it to the sail, so the line does not stop in mid-air.
    k = shapes.load(name)
    legs = scene.bridle_segments(k)
    _, y0, _, y1 = scene.outline_bbox(k)
    assert legs.shape == (2, 2, 3)
    np.testing.assert_array_equal(legs[:, 0], [k.bridle, k.bridle])
    assert np.all(legs[:, 1, 2] == 0.0) and np.all(legs[:, 1, 0] == k.bridle[0])
    assert np.all((y0 < legs[:, 1, 1]) & (legs[:, 1, 1] < y1))
    assert legs[0, 1, 1] < k.bridle[1] < legs[1, 1, 1]


def test_bow_sweeps_the_tips_back_more_with_tension() -> None:
    k = shapes.load("rectangular")
    centre = [scene.render_vertices(k, t)[6, 6, 2] for t in (1.0, 10.0, 100.0)]
    tips = [scene.render_vertices(k, t)[6, 0, 2] for t in (1.0, 10.0, 100.0)]
    assert centre == [0.0, 0.0, 0.0]  # the centre, where the bridle pulls, stays put
    assert 0 < tips[0] < tips[1] < tips[2]  # the tips go back (+z, downwind)


@pytest.mark.parametrize("name", PRESETS)
def test_uvs_follow_the_texture_mapping(name: str) -> None:
    textures = pytest.importorskip("app.textures")
    k = shapes.load(name)
    mesh = scene.sail_mesh(k, np.zeros((8, 8, 4), np.uint8))
    visual: Any = mesh.visual
    uv_gl = np.asarray(visual.uv)
    uv = np.column_stack([uv_gl[:, 0], 1.0 - uv_gl[:, 1]])  # back to image rows (v = 0 at top)
    np.testing.assert_allclose(uv, textures.uv(k, mesh.vertices[:, :2]), atol=1e-12)


@pytest.mark.parametrize("name", PRESETS)
def test_texture_alpha_matches_the_outline(name: str) -> None:
    textures = pytest.importorskip("app.textures")
    k = shapes.load(name)
    rgba = scene.paint_spars(scene.compose(scene.load_painting(scene.design_names()[0]), k), k)
    alpha = scene.glb_texture_alpha(scene.sail_glb(k, rgba))
    np.testing.assert_array_equal(alpha, textures.outline_mask(k, scene.TEXTURE_SIZE))
    if name not in ("rectangular", "edo"):  # the others are cut out of the square grid
        assert (alpha == 0).mean() > 0.1


def test_glb_is_small_enough_to_send_once() -> None:
    k = shapes.load("yakko")
    rgba = scene.compose(scene.load_painting(scene.design_names()[0]), k)
    assert len(scene.sail_glb(k, rgba)) < 1_000_000


# ----------------------------------------------------------------------------- tails, ground


@functools.cache
def flying(name: str) -> KiteView:
    """A launched kite of preset ``name`` with its tails (the world's first snapshot)."""
    return World(Settings(kite=name)).snapshot().kites[0]


@pytest.mark.parametrize("name", PRESETS)
def test_tails_are_paper_ribbons_of_their_real_width(name: str) -> None:
    view = flying(name)
    verts, faces = scene.tail_ribbons(view)
    assert verts.dtype == np.float32 and faces.dtype == np.uint32
    if not view.kite.tails:  # a tailless preset (rokkaku, hata, edo): the degenerate mesh below
        assert faces.shape == (1, 3)
        return
    assert len(verts) == 2 * sum(len(t) for t in view.tails)
    assert len(faces) == 2 * sum(len(t) - 1 for t in view.tails)
    assert faces.max() < len(verts)
    start = 0
    for tail, nodes in zip(view.kite.tails, view.tails, strict=True):
        edges = verts[start : start + 2 * len(nodes)].reshape(-1, 2, 3).astype(float)
        start += 2 * len(nodes)
        np.testing.assert_allclose(edges.mean(axis=1), nodes, atol=1e-5)  # along the nodes
        across = edges[:, 1] - edges[:, 0]
        np.testing.assert_allclose(np.linalg.norm(across, axis=1), tail.width, rtol=1e-4)
        side = across / tail.width
        tangent = np.gradient(nodes, axis=0)
        tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
        assert np.abs((side * tangent).sum(axis=1)).max() < 1e-3  # across the tail
        assert np.abs(side[:, 2]).max() < 1e-3  # the width lies level
        assert ((side[1:] * side[:-1]).sum(axis=1) > 0).all()  # it never flips along the tail
    # A tail-less kite: one degenerate triangle, so the mesh node can stay.
    bare = dataclasses.replace(view, tails=())
    assert scene.tail_ribbons(bare)[1].shape == (1, 3)


def test_ribbon_twists_smoothly_through_a_tail_hanging_straight_down() -> None:
    z = np.linspace(0.0, -2.0, 11)
    nodes = np.column_stack([0.3 * np.maximum(-z - 1.0, 0.0) ** 2, 0.0 * z, z])  # down, then out
    side = scene.ribbon_sides(nodes, np.array([0.0, 1.0, 0.0]))
    assert np.all(np.isfinite(side))
    np.testing.assert_allclose(np.linalg.norm(side, axis=1), 1.0)
    assert ((side[1:] * side[:-1]).sum(axis=1) > 0.5).all()


def test_streamers_cost_about_what_the_old_tail_lines_did() -> None:
    view = flying("yakko")  # two 10-segment tails
    verts, _ = scene.tail_ribbons(view)
    old = sum(len(t) - 1 for t in view.tails) * 2 * 3 * 4  # float32 segment endpoints
    assert verts.nbytes <= 1.2 * old


def test_streamers_take_the_paintings_accent_colour() -> None:
    img = np.full((64, 64, 3), 235, np.uint8)
    img[20:40, 20:40] = (210, 30, 40)
    r, g, b = scene.accent_colour(img)
    assert r > 150 and g < 80 and b < 80
    assert scene.accent_colour(np.full((8, 8, 3), 128, np.uint8)) == scene.TAIL_COLOUR


def _area(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Areas (M,) m² of triangles F of V seen from above."""
    a, b, c = (v[f[:, i], :2].astype(float) for i in range(3))
    return 0.5 * np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])


@pytest.mark.parametrize("heading", [0.0, 90.0])
def test_ground_has_a_skirt_and_a_field_to_the_horizon(heading: float) -> None:
    from physics import terrain

    hf = terrain.make("slope", (-20.0, 80.0, -40.0, 40.0), samples=(21, 17))
    land, (fv, ff) = scene.ground_mesh(hf, heading)
    assert land is not None
    h = scene.HORIZON_M
    np.testing.assert_allclose(np.abs(fv[:, :2]).max(axis=0), h)  # out to the horizon
    # Seen from above, terrain and field tile the whole square: no hole, no overlap.
    level = np.abs(fv[ff][:, :, 2]).max(axis=1) < 1e-6
    total = _area(*land).sum() + _area(fv, ff[level]).sum()
    assert total == pytest.approx((2 * h) ** 2, rel=1e-6)
    # The skirt hangs from every edge vertex of the terrain to below the field.
    skirt = fv[ff[~level].ravel()]
    assert skirt[:, 2].min() == pytest.approx(scene.SKIRT_Z)
    edge = land[0][np.isin(np.arange(len(land[0])), land[1]) & (land[0][:, 2] >= 0)]
    x0, x1, y0, y1 = hf.extent
    turn = np.radians(heading)
    back = np.column_stack(
        [
            np.cos(turn) * edge[:, 0] + np.sin(turn) * edge[:, 1],
            -np.sin(turn) * edge[:, 0] + np.cos(turn) * edge[:, 1],
        ]
    )
    on_edge = edge[
        np.isclose(back[:, 0], x0, atol=1e-3)
        | np.isclose(back[:, 0], x1, atol=1e-3)
        | np.isclose(back[:, 1], y0, atol=1e-3)
        | np.isclose(back[:, 1], y1, atol=1e-3)
    ]
    hung = {tuple(np.round(p, 3)) for p in skirt}
    assert all(tuple(np.round(p, 3)) in hung for p in on_edge)
    land, (flat_v, flat_f) = scene.ground_mesh(None)
    assert land is None
    assert _area(flat_v, flat_f).sum() == pytest.approx((2 * h) ** 2, rel=1e-6)


def test_force_legend_and_scale() -> None:
    names = [n for n, _, _ in scene.FORCE_LEGEND]
    assert names == ["lift", "drag", "weight", "line"]
    for (_, hex_colour, meaning), rgb in zip(scene.FORCE_LEGEND, scene.FORCE_COLOURS, strict=True):
        assert hex_colour == "#" + bytes(int(c) for c in rgb).hex() and meaning
    view = flying("yakko")
    k = scene.force_scale(view.kite)
    assert k == pytest.approx(math.hypot(view.kite.span, view.kite.height) / 10.0, rel=0.05)
    arrows = scene.force_arrows(view)
    np.testing.assert_allclose(
        np.linalg.norm(arrows[3, 1] - arrows[3, 0]), k * np.linalg.norm(view.string_pull), rtol=1e-5
    )
    assert "10 N" in scene.force_scale_text(view.kite)


def test_dragging_the_halo_moves_the_hand_by_the_pointer_motion() -> None:
    @dataclasses.dataclass(frozen=True)
    class Drag:
        start_position: tuple[float, float, float]
        end_position: tuple[float, float, float]

    me = SimpleNamespace(hand_position=np.array([0.0, 0.0, 1.2]))
    ev = scene.KiteNodes._by_motion(me, Drag((0.5, 0.3, 1.6), (1.5, 0.3, 1.1)))  # type: ignore[arg-type]
    np.testing.assert_allclose(ev.end_position, (1.0, 0.0, 0.7))


def test_overlays_per_browser_reach_only_that_browser() -> None:
    import threading

    import viser

    from app import probe
    from tests.app.conftest import wait_for

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        snap = World(Settings()).snapshot()
        sc = scene.KiteScene(server, snap)
        url = f"ws://127.0.0.1:{server.get_port()}"
        stats: dict[str, probe.ProbeStats] = {}

        def watch(name: str, seconds: float) -> None:
            stats[name] = probe.watch_sync(url, seconds, viewer=True)

        threads = [threading.Thread(target=watch, args=(n, s)) for n, s in (("a", 5.0), ("b", 3.0))]
        threads[0].start()  # one after the other, so that browser a is the first client
        assert wait_for(lambda: len(server.get_clients()) == 1)
        threads[1].start()
        assert wait_for(lambda: len(server.get_clients()) == 2)
        a, b = sorted(server.get_clients())
        sc.set_overlays(forces=True, strips=True, wind=True, client_id=a)
        sc.update(snap)
        sc.update_wind(snap)
        mine = server.get_clients()[a].scene._handle_from_node_name
        assert {"/mine/forces", "/mine/wind", "/kite/my_strips_pitch"} <= set(mine)
        assert "/mine/forces" not in server.get_clients()[b].scene._handle_from_node_name
        assert "/mine/forces" not in server.scene._handle_from_node_name
        assert not sc.show_forces  # the shared overlays stay off
        for t in threads:
            t.join()
        # Browser a got its own arrows (forces, wind) besides the shared hidden ones; b did not.
        assert stats["a"].types.get("ArrowMessage", 0) >= stats["b"].types["ArrowMessage"] + 2
        assert wait_for(lambda: a not in sc._mine)  # forgotten when it disconnected
    finally:
        server.stop()


def test_a_preset_with_its_own_painting_wears_it_unless_one_was_picked() -> None:
    from tests import presets

    rokkaku = presets.load("rokkaku")
    assert scene.preset_painting(rokkaku) == "musha_e"
    assert scene.preset_painting(shapes.load("rectangular")) is None
    owner = SimpleNamespace(_own_painting={}, _paintings={}, design="dragon")

    def view(kite: shapes.KiteParams, slot: int, design: str = "") -> Any:
        return SimpleNamespace(id=slot, kite=kite, settings=SimpleNamespace(design=design))

    def worn(v: Any) -> str:
        return scene.KiteScene._painting_for(owner, v)[1]  # type: ignore[arg-type]

    assert worn(view(rokkaku, 0)) == "musha_e" and worn(view(rokkaku, 3)) == "musha_e"
    assert worn(view(rokkaku, 0, design="koi")) == "koi"  # a launch that names its painting
    assert worn(view(shapes.load("rectangular"), 0)) == "dragon"  # the scene's design, as before
    owner._own_painting[0] = (np.zeros((2, 2, 3), np.uint8), "seigaiha")  # picked in a browser
    assert worn(view(rokkaku, 0)) == "seigaiha"


def test_a_new_kite_type_puts_on_its_own_painting_unless_one_was_picked(app: Any) -> None:
    from tests.app.conftest import browser_sets, connect_browsers, wait_for

    (cid,) = connect_browsers(app)
    t = app.panel._views[cid].t
    kid = app.world.snapshot().kites[0].id
    worn = lambda: app.scene.kites[kid].design  # noqa: E731
    assert worn() == "dragon"  # the kaku-dako wears the scene's design
    browser_sets(app, cid, "kite", t.name("kites", "yakko"))
    assert wait_for(lambda: worn() == "yakko")  # the yakko its own footman, not the dragon
    browser_sets(app, cid, "kite", t.name("kites", "rectangular"))
    assert wait_for(lambda: worn() == "dragon")
    browser_sets(app, cid, "painting", t.name("paintings", "koi"))  # picked for this kite …
    assert worn() == "koi"
    browser_sets(app, cid, "kite", t.name("kites", "yakko"))
    assert wait_for(lambda: app.world.snapshot().kites[0].kite.name == "yakko")
    app.scene.update(app.world.snapshot())
    assert worn() == "koi"  # … stays on it whatever its type
