"""The scene mapping without a browser: the 13 × 13 sail grid, its bow, its texture alpha."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from app import scene
from physics import kite as kite_mod
from physics import shapes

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
def test_rendered_bow_equals_the_physics_deflection(name: str, tension: float) -> None:
    k = shapes.load(name)
    v = scene.render_vertices(k, tension)
    expect = kite_mod.deflection_profile(v[..., 0], tension, k.bow_span, k.bow_ei)
    np.testing.assert_allclose(v[..., 2], expect, atol=1e-12, rtol=1e-9)
    # The centre deflection is the physics read-out d(0), and the span shrinks by S/S0.
    d0, ratio = kite_mod.bow(tension, k.bow_span, min(k.bow_ei, 1e308))
    sx, sz = scene.bow_scale(k, tension)
    assert sz == pytest.approx(d0) and sx == pytest.approx(ratio)


def test_bow_grows_with_tension() -> None:
    k = shapes.load("rectangular")
    z = [scene.render_vertices(k, t)[6, 6, 2] for t in (1.0, 10.0, 100.0)]
    assert 0 < z[0] < z[1] < z[2]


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
    if name != "rectangular":  # diamond and yakko are cut out of the square grid
        assert (alpha == 0).mean() > 0.1


def test_glb_is_small_enough_to_send_once() -> None:
    k = shapes.load("yakko")
    rgba = scene.compose(scene.load_painting(scene.design_names()[0]), k)
    assert len(scene.sail_glb(k, rgba)) < 1_000_000
